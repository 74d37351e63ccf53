"""Stress the clean stop: every signal pattern at every phase, many times, with counts.

    python test/stress_signals.py [--runs 30] [--patterns sigint launch sigterm]
                                  [--phases startup settling stream]

30 runs of a pattern see a crash that happens once in 10 stops with 95 %
probability (1 - 0.9^30 = 0.96). Prints one line per (pattern, phase) and
the first problem of each kind; exit 1 if any stop was not clean.
Sets ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (DDS stays on this machine).
"""

from __future__ import annotations

import argparse
import collections
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))

from signals_harness import PATTERNS, PHASES, stop_once  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=30, help="stops per pattern and phase")
    ap.add_argument("--patterns", nargs="+", choices=PATTERNS, default=list(PATTERNS))
    ap.add_argument("--phases", nargs="+", choices=PHASES, default=list(PHASES))
    args = ap.parse_args()
    if args.runs < 1:
        ap.error(f"--runs {args.runs}: must be >= 1")
    bad = 0
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "stress.mcap"
        print(f"{'pattern':<8} {'phase':<9} {'clean':>6} {'exit!=0':>8} {'traceback':>9} "
              f"{'crash':>6} {'unfinished':>10}  files", flush=True)
        for pattern in args.patterns:
            for phase in args.phases:
                counts = collections.Counter()
                files = collections.Counter()
                first = {}
                for _ in range(args.runs):
                    r = stop_once(pattern, phase, out)
                    counts["clean"] += r["clean"]
                    counts["exit"] += r["code"] != 0
                    counts["crash"] += r["code"] is not None and r["code"] < 0
                    counts["traceback"] += "Traceback" in r["stderr"]
                    counts["unfinished"] += r["file"] == "unfinished"
                    files[r["file"]] += 1
                    for p in r["problems"]:
                        first.setdefault(p.split(":")[0], r["stderr"][-1500:])
                bad += args.runs - counts["clean"]
                print(f"{pattern:<8} {phase:<9} {counts['clean']:>3}/{args.runs:<2} "
                      f"{counts['exit']:>8} {counts['traceback']:>9} {counts['crash']:>6} "
                      f"{counts['unfinished']:>10}  "
                      + ", ".join(f"{k} {v}" for k, v in sorted(files.items())), flush=True)
                for kind, tail in first.items():
                    print(f"    first '{kind}':\n" + "\n".join("      " + x for x in
                                                              tail.splitlines()[-12:]))
    print(f"{bad} stop(s) not clean; {time.monotonic() - t0:.0f} s")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
