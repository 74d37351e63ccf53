"""The leaderboard of docs/guide/suites.md: every shipped suite built and scored.

Run from the project root: ``python docs/leaderboard.py [--smoke] [--keep DIR] [--only
NAME ...]``. For
each suite it runs ``gear-sim score --suite NAME`` (the built-in baselines, the suite's
protocol) in DIR (default ``leaderboard_runs``: the suites' data under DIR/suites,
6.6 to 12 GB a suite; a second run reuses and verifies them), and writes the tables between
the markers of docs/guide/suites.md, with each suite's size, hash and command, and the
wall time it took on this machine. ``--smoke`` scores the small subsets instead and
prints the tables without writing them (a check of this script). ``--only`` builds and
scores the suites named and replaces only their tables (a suite whose version rose; the
others' data did not change).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

DOCS = Path(__file__).resolve().parent
PAGE = DOCS / "guide" / "suites.md"
START, END = "<!-- leaderboard: start -->", "<!-- leaderboard: end -->"


def _fmt(v, spec=".3f"):
    return "–" if v is None else format(v, spec)


def table(name: str, summary: dict, wall_s: float, smoke: bool) -> list[str]:
    data = summary["dataset"]
    cmd = f"gear-sim score --suite {name}" + (" --smoke" if smoke else "")
    lines = [f"### `{name}` (version {data['suite']['version']})", "",
             f"`{cmd}`: {data['complete']} cases, dataset hash `{data['hash'][:16]}`, "
             f"{wall_s / 60:.1f} min on this 2-core VM (build and score)."
             + _supplement_text(data, summary), "",
             "| rank | detector | AUC (± 95 %) | delay median (s) | missed | "
             "false alarms / h (95 % CI) | NAB standard |",
             "|---|---|---|---|---|---|---|"]
    ranked = sorted(summary["detectors"].items(),
                    key=lambda kv: -(kv[1]["auc"] if kv[1]["auc"] is not None else -1))
    for i, (det, d) in enumerate(ranked, 1):
        se = d.get("auc_standard_error")
        auc = _fmt(d["auc"]) + (f" ± {1.96 * se:.3f}" if se is not None else "")
        lo, hi = d["false_alarms_per_hour_95ci"]
        lines.append(f"| {i} | `{det}` | {auc} | {_fmt(d['delay_median_s'], '.2f')} | "
                     f"{d['missed']}/{d['faulty_cases']} | "
                     f"{_fmt(d['false_alarms_per_hour'], '.1f')} ({_fmt(lo, '.1f')}–"
                     f"{_fmt(hi, '.1f')}) | {_fmt(d['nab']['standard'], '.1f')} |")
    return lines + [""]


def _supplement_text(data: dict, summary: dict) -> str:
    """The healthy supplement's line: its cases, hours and hash, and the false alarms'
    exposure it joins."""
    sup = data.get("healthy_supplement")
    if not sup:
        return ""
    hours = next(iter(summary["detectors"].values()))["healthy_hours"]
    return (f" Healthy supplement: {sup['cases']} cases simulated as scored "
            f"({sup['healthy_hours']:.2f} h of windows), hash `{sup['hash'][:16]}`; the "
            f"false alarms are over its and the evaluation split's healthy windows, "
            f"{hours:.2f} h.")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--keep", default="leaderboard_runs", metavar="DIR")
    ap.add_argument("--only", nargs="+", metavar="NAME", help="these suites only")
    args = ap.parse_args()
    runs = Path(args.keep)
    names = sorted(p.stem for p in (DOCS.parent / "config" / "benchmarks").glob("*.yaml"))
    order = ("paper", "realistic", "nonstationary") + tuple(
        n for n in names if n not in ("paper", "realistic", "nonstationary"))
    unknown = sorted(set(args.only or ()) - set(order))
    if unknown:
        ap.error(f"--only {' '.join(unknown)}: no such suite; the suites are "
                 + ", ".join(order))
    runs.mkdir(parents=True, exist_ok=True)
    out = {}
    for name in (n for n in order if not args.only or n in args.only):
        report = f"score_{name}" + ("_smoke" if args.smoke else "")
        t0 = time.perf_counter()
        cmd = [sys.executable, "-m", "gear_sim_ros.cli", "score", "--suite", name,
               "--out", report] + (["--smoke"] if args.smoke else [])
        print("$", " ".join(cmd[2:]), file=sys.stderr, flush=True)
        r = subprocess.run(cmd, cwd=runs, stdout=subprocess.DEVNULL)
        if r.returncode != 0:
            print(f"{name}: exit {r.returncode}", file=sys.stderr)
            return r.returncode
        summary = json.loads((runs / report / "summary.json").read_text())
        out[name] = "\n".join(table(name, summary, time.perf_counter() - t0, args.smoke))
    print("\n".join(out.values()))
    if not args.smoke:
        page = PAGE.read_text()
        head, rest = page.split(START, 1)
        body, tail = rest.split(END, 1)
        tables = {**sections(body), **out}
        text = "\n".join(tables[n] for n in order if n in tables)
        PAGE.write_text(f"{head}{START}\n\n{text}\n{END}{tail}")
    return 0


def sections(body: str) -> dict[str, str]:
    """The leaderboard's tables on the page by suite (each from its ``### `name``` heading
    to the next)."""
    out: dict[str, str] = {}
    for part in body.split("\n### `")[1:]:
        name = part.split("`", 1)[0]
        out[name] = ("### `" + part).rstrip("\n") + "\n"
    return out


if __name__ == "__main__":
    sys.exit(main())
