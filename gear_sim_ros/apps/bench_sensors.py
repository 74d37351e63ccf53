"""What the sensor chain costs the monitoring pipeline at real time (issue target: at most
20 % more of the pipeline process's CPU at 1 x than the same command with the chain off).

The README's pipeline command (simulator, diagnostics and recorder in one process, the
demo scenario, recording to MCAP) runs for ``seconds`` of stream, alternately with the
shipped chain and with ``-p sensors.enabled:=false``, ``rounds`` times each; each run's
process CPU share is the simulator's own summary line (the whole process: the three
nodes share it). Two estimates are printed: the best of each setting (a shared
machine only ever adds time) and the median over the rounds of each round's ratio (its
two runs are neighbours in time, so the machine's drift between rounds cancels); the
target is judged by the median.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile

from ..config import config_dir
from .bench import _parse_summary

#: the issue's bound on the chain's extra pipeline CPU at 1 x
TARGET = 0.20


def _pipeline_cpu(seconds: float, chain: bool, folder: str) -> dict:
    """One pipeline run at 1 x; its summary (``cpu``: the process's share of one core)."""
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    argv = [sys.executable, "-m", "gear_sim_ros.cli", "pipeline", "--ros-args",
            "-p", f"duration_s:={seconds:g}",
            "-p", f"scenario_file:={config_dir() / 'demo_scenario.yaml'}",
            "-p", f"output:={os.path.join(folder, 'bench.mcap')}", "-p", "overwrite:=true"]
    if not chain:
        argv += ["-p", "sensors.enabled:=false"]
    r = subprocess.run(argv, env=env, capture_output=True, text=True,
                       timeout=seconds * 4 + 120, stdin=subprocess.DEVNULL)
    out = _parse_summary(r.stderr)
    if r.returncode != 0 or "cpu" not in out:
        raise RuntimeError(f"the pipeline failed (exit {r.returncode}): "
                           + (r.stderr.strip().splitlines() or ["no output"])[-1])
    return out


def run_pipeline_sensor_cost(seconds: float = 20.0, rounds: int = 2) -> float:
    """Print the pipeline's CPU at 1 x with and without the sensor chain; returns the
    relative increase of the best runs."""
    print(f"pipeline (README command, demo scenario) at real_time_factor 1, {seconds:g} s, "
          f"with the sensor chain and without, {rounds} interleaved runs each:")
    best = {True: float("inf"), False: float("inf")}
    pairs = []
    with tempfile.TemporaryDirectory(prefix="gear_sim_bench_") as folder:
        for _ in range(rounds):
            cpu = {}
            for chain in (True, False):
                out = _pipeline_cpu(seconds, chain, folder)
                print(f"  {'with' if chain else 'without':7s} the chain: process CPU "
                      f"{out['cpu'] * 100:5.1f} % of one core, {out['rtf']:.2f} x real time, "
                      f"{out.get('gaps', 0):g} gap(s)", flush=True)
                best[chain] = min(best[chain], out["cpu"])
                cpu[chain] = out["cpu"]
            pairs.append(cpu[True] / cpu[False] - 1.0)
    more = best[True] / best[False] - 1.0
    # each round's two runs are neighbours in time: their ratio does not see the drift
    # of a shared machine between rounds, which moved single runs by 3 % of a core
    median = sorted(pairs)[len(pairs) // 2] if len(pairs) % 2 else \
        0.5 * sum(sorted(pairs)[len(pairs) // 2 - 1:len(pairs) // 2 + 1])
    print(f"  sensor chain: {more * 100:+.1f} % pipeline CPU, best against best "
          f"({best[True] * 100:.1f} % against {best[False] * 100:.1f} %); per round "
          + ", ".join(f"{p * 100:+.0f} %" for p in pairs)
          + f", median {median * 100:+.1f} % (target <= {TARGET * 100:.0f} % -> "
          f"{'met' if median <= TARGET else 'NOT met'} by the median)")
    return median
