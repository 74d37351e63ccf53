"""What the sensor chain costs the monitoring pipeline at real time (issue target: at most
20 % more of the pipeline process's CPU at 1 x than the same command with the chain off).

The README's pipeline command (simulator, diagnostics and recorder in one process, the
demo scenario, recording to MCAP) runs for ``seconds`` of stream, with the shipped chain
and with ``-p sensors.enabled:=false``, ``rounds`` times each; each run's process CPU
share is the simulator's own summary line (the whole process: the three nodes share
it). A round runs its two pipelines side by side, each in a DDS domain of its own (at
1 x each needs about a fifth of a core, so two cores hold both): whatever the shared
machine does meanwhile, both see it. Sequential runs did not cancel it: the same
command's CPU moved from 17.5 % to 25.5 % of a core between neighbouring runs on an
idle VM. Two estimates are printed: the best of each setting (a shared machine only
ever adds time) and the median over the rounds of each round's ratio; the target is
judged by the median.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from collections.abc import Sequence

from ..config import config_dir
from .bench import _parse_summary

#: the issue's bound on the chain's extra pipeline CPU at 1 x
TARGET = 0.20


def start_pipeline(seconds: float, folder: str, domain: int, name: str,
                   own: Sequence[str] = (), ros: Sequence[str] = ()) -> subprocess.Popen:
    """One run of the README's pipeline command (the demo scenario) at 1 x in DDS domain
    ``domain``, started; ``own`` options before ``--ros-args``, ``ros`` after them."""
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["ROS_DOMAIN_ID"] = str(domain)
    argv = [sys.executable, "-m", "gear_sim_ros.cli", "pipeline", *own, "--ros-args",
            "-p", f"duration_s:={seconds:g}",
            "-p", f"scenario_file:={config_dir() / 'demo_scenario.yaml'}",
            "-p", f"output:={os.path.join(folder, f'bench_{name}.mcap')}",
            "-p", "overwrite:=true", *ros]
    return subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL, text=True)


def _start_pipeline(seconds: float, chain: bool, folder: str, domain: int) -> subprocess.Popen:
    """One pipeline run at 1 x in DDS domain ``domain``, with the chain or without."""
    return start_pipeline(seconds, folder, domain, "with" if chain else "without",
                          ros=() if chain else ("-p", "sensors.enabled:=false"))


def summary(proc: subprocess.Popen, seconds: float) -> dict:
    """A started run's summary (``cpu``: the process's share of one core)."""
    try:
        _, err = proc.communicate(timeout=seconds * 4 + 120)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
    out = _parse_summary(err)
    if proc.returncode != 0 or "cpu" not in out:
        raise RuntimeError(f"the pipeline failed (exit {proc.returncode}): "
                           + (err.strip().splitlines() or ["no output"])[-1])
    return out


def median_of(values: Sequence[float]) -> float:
    v = sorted(values)
    return v[len(v) // 2] if len(v) % 2 else 0.5 * (v[len(v) // 2 - 1] + v[len(v) // 2])


def domains() -> tuple[int, int]:
    """Two DDS domains for a round's pipelines, apart from this process's (and from a
    parallel benchmark's, by the process id)."""
    base = 160 + 2 * (os.getpid() % 30)
    return base, base + 1


def run_pipeline_sensor_cost(seconds: float = 20.0, rounds: int = 2) -> float:
    """Print the pipeline's CPU at 1 x with and without the sensor chain; returns the
    median over the rounds of the relative increase."""
    print(f"pipeline (README command, demo scenario) at real_time_factor 1, {seconds:g} s, "
          f"with the sensor chain and without side by side, {rounds} round(s):")
    best = {True: float("inf"), False: float("inf")}
    pairs = []
    with tempfile.TemporaryDirectory(prefix="gear_sim_bench_") as folder:
        for _ in range(rounds):
            pair = domains()
            procs = {chain: _start_pipeline(seconds, chain, folder, pair[chain])
                     for chain in (True, False)}
            cpu = {}
            for chain in (True, False):
                out = summary(procs[chain], seconds)
                print(f"  {'with' if chain else 'without':7s} the chain: process CPU "
                      f"{out['cpu'] * 100:5.1f} % of one core, {out['rtf']:.2f} x real time, "
                      f"{out.get('gaps', 0):g} gap(s)", flush=True)
                best[chain] = min(best[chain], out["cpu"])
                cpu[chain] = out["cpu"]
            pairs.append(cpu[True] / cpu[False] - 1.0)
    more = best[True] / best[False] - 1.0
    # each round's two runs share the machine's state: their ratio does not see its drift
    median = median_of(pairs)
    print(f"  sensor chain: {more * 100:+.1f} % pipeline CPU, best against best "
          f"({best[True] * 100:.1f} % against {best[False] * 100:.1f} %); per round "
          + ", ".join(f"{p * 100:+.0f} %" for p in pairs)
          + f", median {median * 100:+.1f} % (target <= {TARGET * 100:.0f} % -> "
          f"{'met' if median <= TARGET else 'NOT met'} by the median)")
    return median
