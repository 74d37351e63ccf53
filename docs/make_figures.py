#!/usr/bin/env python3
"""Make the documentation's figures again, from the package's own commands.

    python docs/make_figures.py [--only NAME ...] [--quick]

Each figure comes from a ``gear-sim`` command run in a temporary folder; its PNG
is copied into ``docs/img/`` and ``docs/img/figures.md`` says, for every figure,
the command, the machine and the date. ``--quick`` runs the sweeps' quick variant
(its numbers are not the full sweeps'). DDS stays on this machine.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
IMG = ROOT / "docs" / "img"
GEAR_SIM = [sys.executable, "-m", "gear_sim_ros.cli"]


def machine() -> str:
    model = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{platform.system()} {platform.machine()}, {os.cpu_count()} cores {model}".strip()


def run(args: list[str], cwd: Path) -> str:
    """One gear-sim command; its command line as the figures' table shows it."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    print("+ gear-sim " + " ".join(args), flush=True)
    subprocess.run(GEAR_SIM + args, cwd=cwd, env=env, check=True)
    # the table shows the command as typed from the project's root
    return "gear-sim " + " ".join(args).replace(f"{ROOT}{os.sep}", "")


def demo(tmp: Path, quick: bool) -> dict[str, tuple[Path, str]]:
    scen = ROOT / "config" / "demo_scenario.yaml"
    rec = run(["pipeline", "--ros-args", "-p", "duration_s:=30.0", "-p",
               f"scenario_file:={scen}", "-p", "output:=demo.mcap", "-p", "overwrite:=true",
               "-p", "real_time_factor:=0.0"], tmp)
    ana = run(["analyze", "demo.mcap", "--out", "demo_report"], tmp)
    return {"demo_trends.png": (tmp / "demo_report" / "trends.png", f"{rec}; {ana}")}


def runup(tmp: Path, quick: bool) -> dict[str, tuple[Path, str]]:
    scen = ROOT / "config" / "runup_scenario.yaml"
    rec = run(["pipeline", "--ros-args", "-p", "duration_s:=30.0", "-p",
               f"scenario_file:={scen}", "-p", "output:=runup.mcap", "-p", "overwrite:=true",
               "-p", "real_time_factor:=0.0"], tmp)
    ana = run(["analyze", "runup.mcap", "--out", "runup_report", "--window-s", "0"], tmp)
    return {"runup_spectrogram.png": (tmp / "runup_report" / "spectrogram.png",
                                      f"{rec}; {ana}")}


def study(tmp: Path, quick: bool) -> dict[str, tuple[Path, str]]:
    cmd = run(["study", "--out", "study_out"], tmp)
    names = ("fig1_mesh_stiffness", "fig2_friction_coefficient", "fig4_time_and_spectrum",
             "fig5_mesh_harmonics", "fig6_sidebands")
    out = {f"{n}.png": (tmp / "study_out" / f"{n}.png", cmd) for n in names}
    sweeps = ["study", "--sweeps", "--out", "sweeps_out"] + (["--quick"] if quick else [])
    cmd = run(sweeps, tmp)
    out["claim_map.png"] = (tmp / "sweeps_out" / "claim_map.png", cmd)
    return out


def score(tmp: Path, quick: bool) -> dict[str, tuple[Path, str]]:
    spec = ROOT / "config" / "score_example_spec.yaml"
    ds = run(["dataset", str(spec), "--out", "ds"], tmp)
    sc = run(["score", "ds", "--out", "score_out"], tmp)
    return {"score_baselines.png": (tmp / "score_out" / "scores.png", f"{ds}; {sc}"),
            "score_roc_by_severity.png": (tmp / "score_out" / "roc_by_severity.png",
                                          f"{ds}; {sc}")}


STEPS = {"demo": demo, "runup": runup, "study": study, "score": score}


def write_table(made: dict[str, str], when: str, where: str) -> None:
    """``docs/img/figures.md``: each figure's command, machine and date (kept for the
    figures not made again this time)."""
    table = IMG / "figures.md"
    rows: dict[str, str] = {}
    if table.is_file():
        for line in table.read_text().splitlines():
            if line.startswith("| `") and line.count("|") >= 5:
                rows[line.split("`")[1]] = line
    for name, cmd in made.items():
        rows[name] = f"| `{name}` | `{cmd}` | {where} | {when} |"
    text = ["# The figures of these pages", "",
            "Made by `python docs/make_figures.py`; a figure not made again keeps its row.",
            "", "| figure | command | machine | date |", "|---|---|---|---|"]
    table.write_text("\n".join(text + [rows[k] for k in sorted(rows)]) + "\n")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", nargs="+", choices=list(STEPS), help="only these figure groups")
    p.add_argument("--quick", action="store_true", help="the sweeps' quick variant")
    args = p.parse_args()
    when = datetime.date.today().isoformat()
    made: dict[str, str] = {}
    with tempfile.TemporaryDirectory(prefix="gear_sim_figures_") as tmp:
        for name in args.only or list(STEPS):
            folder = Path(tmp) / name
            folder.mkdir()
            for png, (src, cmd) in STEPS[name](folder, args.quick).items():
                shutil.copyfile(src, IMG / png)
                made[png] = cmd
    write_table(made, when, machine())
    print(f"{len(made)} figure(s) into {IMG}: " + ", ".join(sorted(made)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
