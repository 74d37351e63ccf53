"""``gear-sim bench dataset``: the dataset's throughput on 1 and 2 Dask workers and in this
process against a plain loop integrating the same cases, and its files' size and cost
per chunk compression (no rclpy)."""

from __future__ import annotations

import time
from typing import Any

#: the benchmark's cases: a fault onset in each, random friction model, severity,
#: speed, load and noise
DATASET_BENCH_DESIGN = {
    "friction_model": {"choice": ["none", "coulomb", "ehl"]},
    "severity": {"uniform": [0.2, 1.0]}, "speed_rpm": {"uniform": [900.0, 2400.0]},
    "load_torque_nm": {"uniform": [10.0, 60.0]}, "sensor_noise_ms2": {"uniform": [0.0, 0.5]}}
DATASET_ENGINES = {0: "gear-sim dataset --workers 0 (this process)",
                   1: "gear-sim dataset, Dask LocalCluster, 1 worker",
                   2: "gear-sim dataset, Dask LocalCluster, 2 workers"}


def run_dataset_benchmark(cases: int = 16, seconds: float = 5.0, quick: bool = False,
                          repeats: int = 3) -> dict:
    """``gear-sim bench dataset``: simulated seconds per wall second of ``gear-sim
    dataset`` in this process and on 1 and 2 Dask workers, against a plain loop
    integrating the same cases in this process (the same physics calls, no files),
    in the same run; then the case files' size and cost with each chunk compression
    the mcap library offers (zstd, lz4, none; the dataset's default is lz4).

    The three engines are started first; their start-up (and the kernel's warm-up
    in each worker) is reported apart and not counted. Then ``repeats`` rounds run
    the plain loop and each engine in turn, so that every run is paired with a loop
    measured just before it: the cores may be shared and the machine's speed drifts,
    and a ratio within a round cancels most of that. The figures are the medians of
    the rounds. The overhead is what a run costs beyond the loop's integration:
    encoding, MCAP writing and its compression, sha256, the journal and the manifest, and with
    Dask the scheduling; as a share of the integration time and in ms per simulated
    second (so that a faster kernel cannot hide it)."""
    import os

    from ..dataset import parse_spec
    if quick:
        cases, seconds, repeats = 4, 1.0, 1
    doc = {"seed": 12, "duration_s": seconds, "settle_s": 0.5,
           "random": {"cases": cases, "params": DATASET_BENCH_DESIGN},
           "scenario": {"kind": "onset"}}
    spec = parse_spec(doc, "<bench>")
    print(f"gear_sim_ros dataset benchmark: {cases} cases of {seconds:g} s (random friction "
          f"model, severity, speed, load, noise; a fault onset in each), "
          f"{spec.settings['sample_rate_hz']:g} Hz, MCAP with {spec.settings['compression']}; "
          f"{os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.2f} before; medians of {repeats} rounds")
    # (this process is warmed up by the in-process engine, before the plain loops)
    record = measure_dataset(spec, repeats)
    record["compression"] = measure_compressions(doc, repeats)
    print_dataset_benchmark(record, cases * seconds)
    return record


def measure_dataset(spec: Any, repeats: int) -> dict:
    """``repeats`` rounds of: the plain loop (fast path, and RK4 throughout), then the
    dataset on each engine; each run's (wall, time in the cases, integration, bytes)."""
    import contextlib
    import json
    import shutil
    import tempfile
    from pathlib import Path

    from ..dataset import integrate_only, load, plan_dataset, run_plan, warm_up
    from .engine import Engine
    loops: list[float] = []
    rk4_loops: list[float] = []
    runs: dict[int, list] = {w: [] for w in DATASET_ENGINES}
    with contextlib.ExitStack() as stack, \
            tempfile.TemporaryDirectory(prefix="gear_sim_bench_") as tmp:
        engines = {w: stack.enter_context(Engine(w, warm=warm_up)) for w in DATASET_ENGINES}
        for r in range(repeats):
            loops.append(sum(integrate_only(row) for row in spec.rows))
            rk4_loops.append(sum(integrate_only(row, fast_path=False) for row in spec.rows))
            for w, engine in engines.items():
                out = Path(tmp) / f"w{w}_{r}"
                plan = plan_dataset(spec, out)
                t = time.perf_counter()
                s = run_plan(plan, engine=engine, progress=False, say=lambda m: None)
                wall = time.perf_counter() - t
                if s.failed:
                    raise RuntimeError(f"benchmark case failed: {s.failed[0]}")
                results = [json.loads(x["result"]) for x in load(out).rows()]
                runs[w].append((wall, sum(x["case_s"] for x in results),
                                sum(x["integrate_s"] for x in results),
                                sum(x["files"]["mcap"]["bytes"] for x in results)))
                shutil.rmtree(out)
        started = {w: (e.startup_s, e.warm_s) for w, e in engines.items()}
    return {"loops": loops, "rk4_loops": rk4_loops, "runs": runs, "started": started}


def measure_compressions(doc: dict, repeats: int) -> dict:
    """Per chunk compression of the mcap library: the median time spent in the cases
    beyond their integration, and the files' bytes (this process, the same cases)."""
    import json
    import statistics
    import tempfile
    from pathlib import Path

    from ..dataset import load, parse_spec, run_dataset
    from ..parameters import COMPRESSIONS
    out: dict[str, dict] = {}
    with tempfile.TemporaryDirectory(prefix="gear_sim_bench_") as tmp:
        for comp in COMPRESSIONS:
            extra, size = [], 0
            spec = parse_spec({**doc, "compression": comp}, "<bench>")
            for r in range(repeats):
                run_dataset(spec, Path(tmp) / f"{comp}{r}", workers=0)
                res = [json.loads(x["result"]) for x in load(Path(tmp) / f"{comp}{r}").rows()]
                extra.append(sum(x["case_s"] - x["integrate_s"] for x in res))
                size = sum(x["files"]["mcap"]["bytes"] for x in res)
            out[comp] = {"in_cases_s": statistics.median(extra), "bytes": size}
    return out


def print_dataset_benchmark(rec: dict, sim_s: float) -> None:
    """The dataset benchmark's lines (its figures, their targets, and what they mean)."""
    import os
    import statistics
    med = statistics.median
    loops, runs = rec["loops"], rec["runs"]
    t_loop = med(loops)
    print(f"  plain loop in this process, integration only : {sim_s / t_loop:7.1f} simulated s "
          f"per wall s ({sim_s:g} s in {t_loop:.2f} s; rounds {min(loops):.2f} to "
          f"{max(loops):.2f} s)")
    for w, label in DATASET_ENGINES.items():
        wall = med(x[0] for x in runs[w])
        up, warm = rec["started"][w]
        started = f" (start-up {up:.1f} s + warm-up {warm:.1f} s, not counted)" if w else ""
        print(f"  {label:<46}: {sim_s / wall:7.1f} simulated s per wall s ({wall:.2f} s)"
              + started)
    ratio = med(a[0] / b[0] for a, b in zip(runs[1], runs[2], strict=True))
    print(f"  2 workers / 1 worker : {ratio:.2f} x (target >= 1.8 -> "
          f"{'met' if ratio >= 1.8 else 'NOT met'})")

    def ms(x: float) -> float:
        return 1000 * x / sim_s
    for w, label in ((1, "1 Dask worker "), (0, "this process  ")):
        share = med(x[0] / t - 1 for x, t in zip(runs[w], loops, strict=True))
        over = med(x[0] - t for x, t in zip(runs[w], loops, strict=True))
        inside = med(x[1] - x[2] for x in runs[w])
        slower = med(x[2] - t for x, t in zip(runs[w], loops, strict=True))
        outside = med(x[0] - x[1] for x in runs[w])
        target = (" (target <= 30 % -> " + ("met" if share <= 0.3 else "NOT met") + ")") \
            if w else ""
        print(f"  overhead, {label}: {100 * share:5.1f} % of the integration time{target}, "
              f"{ms(over):.1f} ms per simulated s: in the cases (encoding, MCAP, compression, "
              f"sha256) "
              f"{ms(inside):.1f}, the integration slower beside them {ms(slower):+.1f}, "
              "outside the cases (" + ("scheduling, " if w else "")
              + f"journal, manifest) {ms(outside):.1f}")
    # the yardstick: the same cases integrated by RK4 throughout (the kernel as
    # it was before the fast path), so a faster kernel does not make the files look dear
    t_rk4 = med(rec["rk4_loops"])
    share_rk4 = med(x[0] - t for x, t in zip(runs[1], loops, strict=True)) / t_rk4
    print(f"  plain loop, RK4 throughout (no fast path)     : {sim_s / t_rk4:7.1f} simulated s "
          f"per wall s; overhead of 1 Dask worker against it: {100 * share_rk4:5.1f} % "
          f"(target <= 30 % -> {'met' if share_rk4 <= 0.3 else 'NOT met'})")
    print(f"  files: {runs[1][0][3] / sim_s / 1e6:.2f} MB per simulated second (MCAP, the "
          "spec's compression)")
    for comp, c in rec["compression"].items():
        print(f"  compression {comp:<5}: {ms(c['in_cases_s']):5.1f} ms per simulated s in the "
              f"cases beyond the integration, {c['bytes'] / sim_s / 1e6:.2f} MB per simulated "
              "s")
    print(f"  load average after: {os.getloadavg()[0]:.2f} (this benchmark's own processes "
          "count in it; more than that: others shared the cores, and the figures suffer)")
