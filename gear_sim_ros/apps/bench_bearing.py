"""What a bearing defect costs (issue 25): the integrator and the monitoring pipeline at the
default operating point, with a defect against healthy, in one run.

A bearing defect is not periodic with the gears (its impacts are jittered, and the defect
frequencies are not whole orders of the shaft), so the fast path (the replayed steady
state) does not apply: the simulator integrates with RK4 throughout, and the rows of the
defects' kinematics are computed per call. The integrator's figures are real-time factors
(best of three interleaved rounds); the pipeline's are the process's CPU share at 1 x (the
README's command, the demo scenario's first 20 s, with ``-p outer_race_width_mm:=0.5``
against without), two pipelines side by side in DDS domains of their own per round
(:mod:`.bench_sensors`), the median of the rounds' ratios judged.
"""

from __future__ import annotations

import functools
import tempfile
from collections.abc import Callable

from ..config import load_config
from ..physics.simulator import GearboxSimulator
from .bench import _interleaved_rtf
from .bench_sensors import domains, median_of, start_pipeline, summary

DEFECTS = {"outer race 0.5 mm": {"outer_race_width_mm": 0.5},
           "inner race 0.5 mm": {"inner_race_width_mm": 0.5},
           "rolling element 0.5 mm": {"element_defect_width_mm": 0.5}}


def integrator_cost(seconds: float = 3.0) -> dict[str, float]:
    """Real-time factors of RK4 healthy, the default healthy (fast path on), and each
    defect; printed with the CPU share each needs at 1 x."""
    cfg = load_config()
    p, cond = cfg.params, cfg.condition.with_(sensor_noise=0.0)
    makers: dict[str, Callable[[], GearboxSimulator]] = {
        "healthy, RK4 throughout": lambda: GearboxSimulator(p, cond, fast_path=False),
        "healthy, fast path": lambda: GearboxSimulator(p, cond)}
    for name, ch in DEFECTS.items():
        makers[name] = functools.partial(GearboxSimulator, p, cond.with_engineering(**ch))
    rates = _interleaved_rtf(makers, seconds)
    print(f"integrator at the default operating point (1500 rpm, 20 N m, EHL), {seconds:g} s "
          "per candidate, best of three interleaved rounds, one core:")
    base = rates["healthy, RK4 throughout"]
    for name, r in rates.items():
        print(f"  {name:<24}: {r:8.1f} x real time, {100 / r:5.1f} % of a core at 1 x, "
              f"{base / r:4.2f} x the healthy RK4's time")
    worst = min(rates[n] for n in DEFECTS)
    print(f"  target: a defect integrates at >= 1 x real time -> "
          f"{'met' if worst >= 1 else 'NOT met'} ({worst:.1f} x)")
    return rates


def pipeline_cost(seconds: float = 20.0, rounds: int = 3) -> float:
    """The pipeline's CPU at 1 x with an outer-race defect and healthy, side by side;
    returns the median of the rounds' ratios."""
    print(f"pipeline (README command, demo scenario) at real_time_factor 1, {seconds:g} s, "
          f"with a 0.5 mm outer-race defect and healthy side by side, {rounds} round(s):")
    ratios, best = [], {"defect": float("inf"), "healthy": float("inf")}
    with tempfile.TemporaryDirectory(prefix="gear_sim_bench_") as folder:
        for _ in range(rounds):
            pair = domains()
            procs = {"defect": start_pipeline(seconds, folder, pair[0], "defect",
                                              ros=("-p", "outer_race_width_mm:=0.5")),
                     "healthy": start_pipeline(seconds, folder, pair[1], "healthy")}
            cpu = {}
            for name, proc in procs.items():
                out = summary(proc, seconds)
                cpu[name] = out["cpu"]
                best[name] = min(best[name], out["cpu"])
                print(f"  {name:<7}: process CPU {out['cpu'] * 100:5.1f} % of one core, "
                      f"{out['rtf']:.2f} x real time, {out.get('gaps', 0):g} gap(s)",
                      flush=True)
            ratios.append(cpu["defect"] / cpu["healthy"])
    median = median_of(ratios)
    print(f"  a bearing defect: {best['defect'] * 100:.1f} % against {best['healthy'] * 100:.1f}"
          f" % of a core (best of each); per round " + ", ".join(f"{r:.2f}" for r in ratios)
          + f" x, median {median:.2f} x the healthy pipeline's CPU")
    return median


def run_bearing_cost(quick: bool = False) -> None:
    integrator_cost(1.5 if quick else 3.0)
    pipeline_cost(5.0 if quick else 20.0, 1 if quick else 3)
