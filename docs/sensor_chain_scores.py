"""The housing-channel score table of docs/model/sensor-chain.md: the built-in detectors'
AUC on the body channel with the exact angle against the housing channels with the
angle estimated from the tacho, on one dataset.

Run from the project root: ``python docs/sensor_chain_scores.py [WORKDIR]`` (the shipped
``config/score_housing_spec.yaml``: the shipped score spec's 40 cases of 20 s with the
sensor chain's channels; then ``gear-sim score`` with its five baselines once per row of
the table; about 3 minutes on a 2-core VM). Prints a markdown table; the dataset and
reports stay in WORKDIR (default ``sensor_chain_scores/``). Nothing is tuned: the spec
and the chain are the shipped ones. ``sensor_noise_ms2`` (0 to 1 m/s^2 per case) is
added to the bodies' channels only; the housing channels carry the chain's own noise
floor (10 ug/sqrt(Hz)).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: (label, channel, angle source)
ROWS = (("body pinion_y, exact angle", "pinion_y", "exact"),
        ("housing_output_y, exact angle", "housing_output_y", "exact"),
        ("housing_output_y, tacho", "housing_output_y", "tacho"),
        ("housing_output_z, tacho", "housing_output_z", "tacho"),
        ("housing_input_y, tacho", "housing_input_y", "tacho"))


def main() -> None:
    work = Path(sys.argv[1] if len(sys.argv) > 1 else "sensor_chain_scores")
    work.mkdir(parents=True, exist_ok=True)
    gear_sim = [sys.executable, "-m", "gear_sim_ros.cli"]
    ds = work / "ds"
    subprocess.run(gear_sim + ["dataset", str(ROOT / "config" / "score_housing_spec.yaml"),
                               "--out", str(ds)], check=True)
    reports = {}
    for label, channel, angle in ROWS:
        out = work / f"report_{channel}_{angle}"
        subprocess.run(gear_sim + ["score", str(ds), "--channel", channel, "--angle", angle,
                                   "--out", str(out)], check=True,
                       stdout=subprocess.DEVNULL)                 # the report: in out
        reports[label] = json.loads((out / "summary.json").read_text())["detectors"]
    names = list(reports[ROWS[0][0]])
    print("| channel, angle | split | " + " | ".join(names) + " |")
    print("|---|---|" + "---|" * len(names))
    for label, _c, _a in ROWS:
        det = reports[label]
        print(f"| {label} | all | " + " | ".join(_f(det[n]["auc"]) for n in names) + " |")
        for val in det[names[0]]["auc_by"].get("severity", {}):
            cells = [_f(det[n]["auc_by"]["severity"].get(val)) for n in names]
            print(f"| {label} | severity {val} | " + " | ".join(cells) + " |")


def _f(v: float | None) -> str:
    return "n/a" if v is None else f"{v:.3f}"


if __name__ == "__main__":
    main()
