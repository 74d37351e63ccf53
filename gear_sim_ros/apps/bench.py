"""Integrator benchmark: speed against baselines measured in the same run, and convergence.

Prints
* the real-time factor (simulated seconds per wall second) of our integrator
  with the default model, best of three runs;
* the same kernel at 8 RK4 substeps per sample (what a plain compiled RK4 at
  8 substeps reaches: the physics notes' reference point);
* ``scipy.integrate.solve_ivp`` (RK45 and LSODA, rtol 1e-6) on the same
  equations, the right-hand side being our compiled one, so the comparison
  is of integration schemes, not of Python against machine code;
* their ratios;
* the time to rebuild the tables on a condition change;
* convergence: amplitudes at the first three mesh harmonics and their first
  sidebands with the step halved (4 -> 8 substeps), for all nine study cases.

Run: ``gear-sim bench`` (or ``python -m gear_sim_ros.apps.bench``).
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable

import numpy as np

from .. import topics as T
from ..analysis.spectrum import line_amplitudes, synchronous_length
from ..config import SimConfig, load_config
from ..physics import kernel as K
from ..physics.friction import FRICTION_MODELS
from ..physics.simulator import ACC_COLUMNS, GearboxSimulator, SimBlock
from .study import SEVERITIES, line_frequencies


def _rtf(sim: GearboxSimulator, seconds: float, repeats: int = 3) -> float:
    n = int(seconds * sim.params.sample_rate / repeats)
    sim.advance(1000)                                    # compile / warm caches
    best = math.inf
    for _ in range(repeats):
        t = time.perf_counter()
        sim.advance(n)
        best = min(best, time.perf_counter() - t)
    return n / sim.params.sample_rate / best


def _scipy_rtf(sim: GearboxSimulator, seconds: float, method: str,
               compiled: bool = True) -> tuple[float, int]:
    """solve_ivp on the model's equations; ``compiled=False`` runs the same
    right-hand side as plain Python (numba keeps the source as ``py_func``)."""
    from scipy.integrate import solve_ivp
    P, table, n_tab = sim._P, sim._karr, sim._karr.shape[0]
    omega = sim.condition.speed
    dy = np.empty(20)
    rhs = K._rhs if compiled else K._rhs.py_func

    def fun(t: float, y: np.ndarray) -> np.ndarray:
        frac = (omega * t / (2 * math.pi)) % 1.0
        rhs(y, dy, frac, P, table, n_tab)
        return dy.copy()

    y0 = sim.state
    fs = sim.params.sample_rate
    t_eval = np.arange(int(seconds * fs)) / fs
    t = time.perf_counter()
    sol = solve_ivp(fun, (0.0, seconds), y0, method=method, rtol=1e-6, atol=1e-12,
                    t_eval=t_eval)
    wall = time.perf_counter() - t
    if not sol.success:
        raise RuntimeError(f"solve_ivp({method}) failed: {sol.message}")
    return seconds / wall, sol.nfev


def convergence(cfg: SimConfig, settle_s: float = 0.5, coarse: int = 4,
                fine: int = 8) -> list[tuple[str, float, float, str, np.intp, str, float]]:
    """Max relative change of the line amplitudes when the step is halved, per case."""
    fs = cfg.params.sample_rate
    g = cfg.params.geometry
    rows = []
    for m in FRICTION_MODELS:
        for s in SEVERITIES:
            amps = {}
            for sub in (coarse, fine):
                sim = GearboxSimulator(cfg.params.with_(substeps=sub),
                                       cfg.condition.with_(friction_model=m, severity=s,
                                                           sensor_noise=0.0), fast_path=False)
                n = synchronous_length(fs, sim.shaft_frequency, g.teeth_pinion, g.teeth_gear)
                sim.advance(int(settle_s * fs))
                x = sim.advance(n).acc.T
                f = line_frequencies(sim.mesh_frequency, sim.shaft_frequency)
                amps[sub] = line_amplitudes(x, fs, f.ravel()).reshape(6, 3, 3)
            a, b = amps[coarse], amps[fine]
            # compare the lines that exist: x channels only with friction,
            # sidebands only with a broken tooth
            channels = [c for c, name in enumerate(ACC_COLUMNS)
                        if m != "none" or not name.endswith("_x")]
            cols = [0, 1, 2] if s > 0 else [1]
            sel = np.ix_(channels, range(3), cols)
            rel = np.abs(a[sel] / b[sel] - 1)
            worst = np.unravel_index(np.argmax(rel), rel.shape)
            rows.append((m, s, float(rel.max()), ACC_COLUMNS[channels[worst[0]]],
                         worst[1] + 1, ("lower", "mesh", "upper")[cols[worst[2]]],
                         float(b[sel][worst])))
    return rows


def fast_path_table(cfg: SimConfig, case_s: float = 20.0) -> list:
    """Both paths side by side on cases of ``case_s`` from the start (the static
    equilibrium, as a dataset case starts): wall time of each, the ratio, where the
    fast path took over, and how far its mesh lines and first sidebands (last second,
    six channels, 1-3 x f_m and f_m -/+ f_r) lie from RK4's."""
    p, fs, g = cfg.params, cfg.params.sample_rate, cfg.params.geometry
    n = int(round(case_s * fs))
    chunk = int(fs)
    print(f"  fast path (replayed periodic steady state) against RK4 throughout, cases of "
          f"{case_s:g} s from rest in blocks of 1 s, best of two, one core:")
    rows = []
    GearboxSimulator(p, cfg.condition).advance(4096)           # compiled and warm
    for m in FRICTION_MODELS:
        for sev in SEVERITIES:
            cond = cfg.condition.with_(friction_model=m, severity=sev, sensor_noise=0.0)
            out = {}
            for fast in (False, True):
                best = math.inf
                for _ in range(2):                      # best of two: a shared machine
                    sim = GearboxSimulator(p, cond, fast_path=fast)
                    t = time.perf_counter()
                    # in blocks of 1 s, as a dataset case or a stream asks for them
                    blocks = [sim.advance(min(chunk, n - i)) for i in range(0, n, chunk)]
                    best = min(best, time.perf_counter() - t)
                b = SimBlock.concatenate(blocks)
                out[fast] = (best, b, sim.replay_from)
            (t_rk, b_rk, _), (t_fp, b_fp, start) = out[False], out[True]
            k = synchronous_length(fs, sim.shaft_frequency, g.teeth_pinion, g.teeth_gear)
            f = line_frequencies(sim.mesh_frequency, sim.shaft_frequency).ravel()
            a = line_amplitudes(b_rk.acc[-k:].T, fs, f).reshape(6, 3, 3)
            c = line_amplitudes(b_fp.acc[-k:].T, fs, f).reshape(6, 3, 3)
            channels = [i for i, name in enumerate(ACC_COLUMNS)
                        if m != "none" or not name.endswith("_x")]
            cols = [0, 1, 2] if sev > 0 else [1]
            sel = np.ix_(channels, range(3), cols)
            rel = float(np.max(np.abs(c[sel] / a[sel] - 1)))
            rows.append((m, sev, case_s / t_rk, case_s / t_fp, t_rk / t_fp,
                         None if start is None else start / fs, rel))
            took = "never" if start is None else f"{start / fs:.2f} s"
            print(f"    {m:<7} severity {sev:4.0%}: RK4 {case_s / t_rk:7.1f} x, fast path "
                  f"{case_s / t_fp:7.1f} x real time, ratio {t_rk / t_fp:5.1f} "
                  f"(replay from {took}); lines differ by {rel * 100:.1e} %")
    default = [r for r in rows if r[0] == cfg.condition.friction_model
               and r[1] == cfg.condition.severity]
    worst = min(rows, key=lambda r: r[4])
    for label, r in (("default case", default[0] if default else rows[0]),
                     ("worst case of the study matrix", worst)):
        print(f"  fast path, {label} ({r[0]}, {r[1]:.0%}): {r[4]:.1f} x RK4's speed "
              f"(target >= 2 x -> {'met' if r[4] >= 2 else 'NOT met'})")
    worst_rel = max(r[6] for r in rows)            # a fraction: printed in per cent
    print(f"  fast path agreement with RK4 (target < 1 %): worst {worst_rel * 100:.1e} "
          f"% -> {'met' if worst_rel < 0.01 else 'NOT met'}")
    return rows


def _interleaved_rtf(makers: dict[str, Callable[[], GearboxSimulator]],
                     seconds: float) -> dict[str, float]:
    """Each simulator's best real-time factor (RK4 throughout) over three rounds of
    ``seconds / 3``, the candidates interleaved: a shared machine drifts."""
    rates: dict[str, list[float]] = {name: [] for name in makers}
    for _ in range(3):
        for name, make in makers.items():
            rates[name].append(_rtf(make(), seconds / 3, repeats=1))
    return {name: max(r) for name, r in rates.items()}


def real_gears_table(cfg: SimConfig, grade: str = "6", case_s: float = 20.0,
                     seconds: float = 4.0) -> dict:
    """Tooth deviations (docs: real gears) against ideal gears in one run: RK4's speed
    with load sharing against RK4 with the ideal table (target >= 0.5 x), and the fast
    path on cases of ``case_s`` at that grade against RK4 throughout (target >= 2 x),
    with the agreement of their mesh lines and sidebands."""
    p, fs, g = cfg.params, cfg.params.sample_rate, cfg.params.geometry
    real = p.with_(accuracy_grade=grade)
    cond = cfg.condition.with_(sensor_noise=0.0)
    print(f"  real gears (ISO 1328-1:1995 grade {grade}, gear_seed {p.gear_seed}) against "
          "ideal gears, one core:")
    rates = _interleaved_rtf({
        "ideal": lambda: GearboxSimulator(p, cond, fast_path=False),
        grade: lambda: GearboxSimulator(real, cond, fast_path=False)}, seconds)
    ideal, dev = rates["ideal"], rates[grade]
    print(f"    RK4, ideal gears                 : {ideal:8.2f} x real time")
    print(f"    RK4, load sharing with deviations: {dev:8.2f} x real time, ratio "
          f"{dev / ideal:.2f} (target >= 0.5 -> {'met' if dev / ideal >= 0.5 else 'NOT met'})")
    if dev / ideal < 0.5:
        print("      (the exact per-line evaluation's floor is below the target: "
              "python docs/mesh_cost_floor.py)")
    n, chunk = int(round(case_s * fs)), int(fs)
    out = {}
    for fast in (False, True):
        sim = GearboxSimulator(real, cond, fast_path=fast)
        t = time.perf_counter()
        blocks = [sim.advance(min(chunk, n - i)) for i in range(0, n, chunk)]
        out[fast] = (time.perf_counter() - t, SimBlock.concatenate(blocks), sim.replay_from,
                     sim.path_reason)
    (t_rk, b_rk, _, _), (t_fp, b_fp, start, why) = out[False], out[True]
    k = synchronous_length(fs, sim.shaft_frequency, g.teeth_pinion, g.teeth_gear)
    f = line_frequencies(sim.mesh_frequency, sim.shaft_frequency).ravel()
    a = line_amplitudes(b_rk.acc[-k:].T, fs, f)
    c = line_amplitudes(b_fp.acc[-k:].T, fs, f)
    rel = float(np.max(np.abs(c / a - 1)))
    took = "never: " + why if start is None else f"{start / fs:.2f} s"
    print(f"    {case_s:g} s case: RK4 {case_s / t_rk:.1f} x, fast path {case_s / t_fp:.1f} x "
          f"real time, ratio {t_rk / t_fp:.1f} (replay from {took}; target >= 2 -> "
          f"{'met' if t_rk / t_fp >= 2 else 'NOT met'}); lines differ by {rel * 100:.1e} %")
    return {"rk4_ratio": dev / ideal, "fast_ratio": t_rk / t_fp, "lines_rel": rel}


def sensor_chain_cost(cfg: SimConfig, seconds: float = 3.0) -> float:
    """The sensor chain's cost (docs: sensor chain): RK4 with the chain against RK4
    alone, interleaved in one run; returns the extra time as a fraction of RK4's."""
    from ..physics.sensors import SensorChainParams
    p, cond = cfg.params, cfg.condition.with_(sensor_noise=0.0)
    rates = _interleaved_rtf({
        "off": lambda: GearboxSimulator(p, cond, fast_path=False),
        "on": lambda: GearboxSimulator(p, cond, fast_path=False,
                                       sensors=SensorChainParams())}, seconds)
    off, on = rates["off"], rates["on"]
    extra = off / on - 1.0
    print(f"  sensor chain (housing, accelerometers, DAQ, tacho), RK4 throughout: "
          f"{on:.2f} x real time against {off:.2f} x without, {extra * 100:.0f} % more "
          "time")
    # at a constant operating point the fast path replays the chain's input: what is
    # left is the chain itself
    fast = {}
    for name, chain in (("off", None), ("on", SensorChainParams())):
        sim = GearboxSimulator(p, cond, sensors=chain)
        n, t0 = int(2 * seconds * p.sample_rate), time.perf_counter()
        for _ in range(0, n, 25600):
            sim.advance(25600)
        fast[name] = (2 * seconds / (time.perf_counter() - t0), sim.replay_from)
    print(f"    with the fast path, {2 * seconds:g} s from the start: {fast['on'][0]:.1f} x "
          f"real time with the chain (replayed from sample {fast['on'][1]}) against "
          f"{fast['off'][0]:.1f} x without (the pipeline's target of <= 20 % more CPU "
          "at 1 x: gear-sim bench node)")
    return extra


def run_benchmark(config: str | os.PathLike[str] | None = None, seconds: float = 10.0,
                  scipy_seconds: float = 0.01, quick: bool = False) -> None:
    cfg = load_config(config)
    if quick:
        seconds, scipy_seconds = min(seconds, 1.5), min(scipy_seconds, 0.002)
    p = cfg.params
    print(f"gear_sim_ros integrator benchmark: {p.sample_rate:g} Hz output, "
          f"friction={cfg.condition.friction_model}, severity={cfg.condition.severity:g}, "
          f"{cfg.condition.speed * 60 / 2 / math.pi:g} rpm (one core)")
    # RK4 throughout: the fast path (a replayed steady state) is measured on its own below
    sim = GearboxSimulator(p, cfg.condition, fast_path=False)
    print("  natural frequencies [Hz]: "
          + ", ".join(f"{f:.0f}" for f in sim.natural_frequencies(speed_controller=False))
          + f" (and the drive's speed-controller mode at {sim.speed_controller_mode():.2f} Hz)")
    ours = _rtf(sim, seconds)
    print(f"  ours, RK4 x{p.substeps} substeps + anti-alias FIR : {ours:8.2f} x real time")
    plain = _rtf(GearboxSimulator(p.with_(substeps=8), cfg.condition, fast_path=False),
                 seconds / 2)
    print(f"  same kernel, RK4 x8 substeps             : {plain:8.2f} x real time")
    base = {}
    _scipy_rtf(sim, 1e-4, "RK45")                          # warm up
    for method in ("RK45", "LSODA"):
        rtf, nfev = _scipy_rtf(sim, scipy_seconds, method)
        base[method] = rtf
        print(f"  scipy solve_ivp {method:<5} (rtol 1e-6)       : {rtf:8.5f} x real time "
              f"({nfev} evaluations for {scipy_seconds * 1e3:g} ms)")
    _scipy_rtf(sim, 1e-4, "RK45", compiled=False)          # warm up
    py_rtf, nfev = _scipy_rtf(sim, scipy_seconds, "RK45", compiled=False)
    print(f"  scipy solve_ivp RK45, pure-Python rhs   : {py_rtf:8.5f} x real time "
          f"({nfev} evaluations for {scipy_seconds * 1e3:g} ms)")
    print(f"  ratio ours / RK4 x8        : {ours / plain:8.2f}")
    for method, rtf in base.items():
        print(f"  ratio ours / solve_ivp {method:<5}: {ours / rtf:8.0f}   (compiled rhs)")
    print(f"  ratio ours / solve_ivp RK45 : {ours / py_rtf:8.0f}   (pure-Python rhs)")
    print(f"  target: >= 20 x real time -> {'met' if ours >= 20 else 'NOT met'}")

    t = []
    for s in (0.5, 1.0, 0.25, 0.75, 0.0):
        t0 = time.perf_counter()
        sim.set_condition(severity=s, friction_model="ehl")
        t.append(time.perf_counter() - t0)
    print(f"  condition change (table rebuild): median {np.median(t) * 1e3:.1f} ms, "
          f"max {max(t) * 1e3:.1f} ms (target < 50 ms)")

    fast_path_table(cfg, 2.0 if quick else 20.0)
    real_gears_table(cfg, case_s=2.0 if quick else 20.0, seconds=1.5 if quick else 4.0)
    sensor_chain_cost(cfg, 1.5 if quick else 3.0)
    if quick:
        print("  convergence: skipped (--quick)")
        return
    print("  convergence, step halved (4 -> 8 substeps): max relative change of the "
          "amplitudes at 1-3 x f_m and f_m -/+ f_r")
    rows = convergence(cfg)
    for m, s, rel, ch, k, side, amp in rows:
        print(f"    {m:<7} severity {s:4.0%}: {rel * 100:6.3f} %   "
              f"(worst: {ch}, harmonic {k}, {side}, {amp:.2e} m/s^2)")
    worst = max(r[2] for r in rows)
    print(f"  convergence target < 1 %: worst {worst * 100:.3f} % -> "
          f"{'met' if worst < 0.01 else 'NOT met'}")


def run_node_benchmark(seconds: float = 20.0) -> None:
    """CPU share of a simulator node process at real_time_factor 1 (target < 25 %)."""
    import signal
    import subprocess
    import sys
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    print(f"simulator node at real_time_factor 1, {seconds:g} s, 51.2 kHz, 512-sample blocks")
    p = subprocess.Popen([sys.executable, "-m", "gear_sim_ros.cli", "simulator"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, text=True)
    # wait for start-up (imports, numba cache load), then measure a steady interval
    assert p.stderr is not None                 # stderr=PIPE
    line = p.stderr.readline()
    t0 = time.monotonic()
    cpu0 = _proc_cpu(p.pid)
    time.sleep(seconds)
    cpu1, t1 = _proc_cpu(p.pid), time.monotonic()
    p.send_signal(signal.SIGINT)
    p.wait(timeout=30)
    share = (cpu1 - cpu0) / (t1 - t0)
    # baselines in this process: the bare integration of the same blocks
    cfg = load_config()
    per_s = cfg.params.sample_rate / 512
    tight, paced = _bare_block_s(paced_s=min(seconds, 10.0))
    assert paced is not None                    # measured: paced_s > 0
    bare, bare_tight = paced * per_s, tight * per_s
    print(f"  node process CPU           : {share * 100:6.1f} % of one core  (target < 25 %)"
          f" -> {'met' if share < 0.25 else 'NOT met'}")
    print(f"  bare integration, paced    : {bare * 100:6.1f} % of one core  (tight loop: "
          f"{bare_tight * 100:.1f} %)")
    # the ratio was a target (<= 2) while the integration cost 5-8 % of a core; the fast
    # path's replay now costs about 2 %, so the node's fixed cost per block (messages,
    # DDS, executor) makes any ratio large: the node is judged by its own share
    print(f"  ratio node / bare (paced)  : {share / bare:6.2f}  (no target since the fast "
          f"path's replay made the integration nearly free; against the tight loop "
          f"{share / bare_tight:.2f})")
    print(f"  beyond the integration     : {(share - bare) / per_s * 1e6:6.0f} us per block "
          "(messages, DDS, executor)")
    if "simulating" not in line:
        print(f"  (node said: {line.strip()})")


def _proc_cpu(pid: int) -> float:
    """User + system CPU seconds of a process, from /proc."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    tick = os.sysconf("SC_CLK_TCK")
    return (int(fields[11]) + int(fields[12])) / tick


def run_diagnostics_benchmark(window_s: float = 1.0, windows: int = 20) -> None:
    """Time to process one window of six channels, against the window's duration."""
    from ..analysis.indicators import GearSpec, IndicatorEngine
    cfg = load_config()
    fs = cfg.params.sample_rate
    sim = GearboxSimulator(cfg.params, cfg.condition.with_(severity=0.5, sensor_noise=0.2))
    n = int(window_s * fs)
    b = sim.advance(n)
    x, angle = b.acc.T.copy(), b.column("pinion_angle")
    eng = IndicatorEngine(GearSpec(cfg.params.geometry.teeth_pinion,
                                   cfg.params.geometry.teeth_gear))
    eng.compute(x, fs, 25.0, angle)
    t = time.perf_counter()
    for _ in range(windows):
        eng.compute(x, fs, 25.0, angle)
    per = (time.perf_counter() - t) / windows
    t = time.perf_counter()
    for _ in range(windows):
        np.fft.rfft(x, axis=-1)
    fft = (time.perf_counter() - t) / windows
    print(f"diagnostics: one {window_s:g} s window, 6 channels at {fs:g} Hz")
    print(f"  all indicators (spectral + TSA metrics): {per * 1e3:7.2f} ms = "
          f"{per / window_s * 100:.2f} % of the window (target < 2 %) -> "
          f"{'met' if per / window_s < 0.02 else 'NOT met'}")
    print(f"  baseline: one bare rfft of the window  : {fft * 1e3:7.2f} ms; ratio {per / fft:.1f} "
          f"(target <= 3 -> {'met' if per / fft <= 3 else 'NOT met'})")
    # the envelope indicators (with the bearings' orders): a kurtogram and a squared
    # envelope spectrum per channel on top; their own figure, against the window
    env = IndicatorEngine(GearSpec(cfg.params.geometry.teeth_pinion,
                                   cfg.params.geometry.teeth_gear,
                                   cfg.params.bearing_geometry.order_tuple()))
    env.compute(x, fs, 25.0, angle)
    t = time.perf_counter()
    for _ in range(windows):
        env.compute(x, fs, 25.0, angle)
    full = (time.perf_counter() - t) / windows
    print(f"  with the envelope indicators (kurtogram, SES, bearing lines per channel): "
          f"{full * 1e3:7.2f} ms = {full / window_s * 100:.2f} % of the window, "
          f"{(full - per) * 1e3:.2f} ms of it the envelope's ({(full - per) / fft:.1f} rffts)")


def run_recording_benchmark(seconds: float = 600.0, out: str | None = None) -> None:
    """The pipeline at real time for ``seconds``: blocks lost, and drift from the wall clock.

    Counts the vibration blocks in the recording against ``seconds * fs /
    block`` and checks contiguity from the stamps; the drift is how far the
    stream's simulated time moves from the recorder's wall-clock reception
    times over the run (median of the first and last 100 blocks, so delivery
    jitter does not count), in blocks. Target: nothing lost, drift < 1 block.
    """
    import subprocess
    import sys
    import tempfile

    from ..analysis.gaps import GapDetector
    from ..recording.reader import iter_messages, topics
    from ..table import stamp_to_ns
    fs, block = 51200.0, 512
    path = out or os.path.join(tempfile.mkdtemp(prefix="gear_bench_"), "bench.mcap")
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    print(f"pipeline at real time for {seconds:g} s, recording to {path}")
    t = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "gear_sim_ros.cli", "pipeline", "--ros-args",
                        "-p", f"duration_s:={seconds}", "-p", f"output:={path}"],
                       env=env, capture_output=True, text=True)
    wall = time.monotonic() - t
    if r.returncode != 0:
        print(r.stderr)
        raise RuntimeError("the pipeline failed")
    expected = int(round(seconds * fs / block))
    n = topics(path)[T.VIBRATION.absolute].count
    gd = GapDetector(fs)
    offsets = []
    for _t, _ty, log, _pub, msg in iter_messages(path, [T.VIBRATION.absolute]):
        gd.check(stamp_to_ns(msg.header.stamp), msg.width)
        offsets.append(log - stamp_to_ns(msg.header.stamp))
    k = min(100, len(offsets) // 4)
    drift_ns = float(np.median(offsets[-k:]) - np.median(offsets[:k]))
    print(f"  blocks recorded : {n} of {expected} published ({expected - n} lost), "
          f"{gd.gaps} gap(s) in the stamps -> "
          f"{'met' if n == expected and not gd.gaps else 'NOT met'}")
    print(f"  drift from wall : {drift_ns / 1e6:+.2f} ms over {seconds:g} s = "
          f"{drift_ns / 1e9 * fs / block:+.3f} blocks (target < 1) -> "
          f"{'met' if abs(drift_ns) < block / fs * 1e9 else 'NOT met'}")
    print(f"  wall time       : {wall:.1f} s (start-up and settling included)")
    if out is None:
        import shutil
        shutil.rmtree(os.path.dirname(path), ignore_errors=True)


def _bare_block_s(block: int = 512, blocks: int = 600, paced_s: float = 0.0,
                  tick_s: float = 0.05) -> tuple[float, float | None]:
    """CPU seconds per block of the bare integration (today's kernel), this process:
    in a tight loop, and (``paced_s`` > 0) paced like the node at real time, a
    burst of blocks every ``tick_s``. A process that sleeps between bursts pays
    more per block (caches and clock speed drop while it sleeps: +50 % measured
    here), so the paced figure is the like-for-like baseline of a node at 1 x."""
    cfg = load_config()
    fs = cfg.params.sample_rate
    sim = GearboxSimulator(cfg.params, cfg.condition, sensors=cfg.sensors)  # as the node
    # a second of work first: after the sleep of a measurement the core needs a
    # moment to reach its clock speed (the first 0.2 s ran 1.7 times slower here)
    t0 = time.monotonic()
    while time.monotonic() - t0 < 1.0:
        sim.advance(block)
    c = time.process_time()
    for _ in range(blocks):
        sim.advance(block)
    tight = (time.process_time() - c) / blocks
    if paced_s <= 0:
        return tight, None
    per_tick = max(1, round(tick_s * fs / block))
    c, t0, k = time.process_time(), time.monotonic(), 0
    while time.monotonic() - t0 < paced_s:
        wait = t0 + k * per_tick * block / fs - time.monotonic()
        if wait > 0:
            time.sleep(wait)
        for _ in range(per_tick):
            sim.advance(block)
        k += 1
    return tight, (time.process_time() - c) / (k * per_tick)


def _parse_summary(stderr: str) -> dict:
    """The simulator's and the recorder's final lines, as numbers."""
    import re
    out: dict[str, float] = {}
    m = re.search(r"streamed (\d+) blocks \(([\d.]+) s\) in ([\d.]+) s of wall time: "
                  r"([\d.]+) x real time.*?process CPU ([\d.]+) %", stderr)
    if m:
        out.update(blocks=int(m[1]), stream_s=float(m[2]), wall_s=float(m[3]),
                   rtf=float(m[4]), cpu=float(m[5]) / 100)
    m = re.search(r"recorder: (\d+) blocks, (\d+) gap\(s\) \((\d+) samples missing\)", stderr)
    if m:
        out.update(recorded=int(m[1]), gaps=int(m[2]), missing=int(m[3]))
    return out


def run_overload_benchmark(seconds: float = 30.0) -> None:
    """The pipeline (simulator, diagnostics, recorder in one process) for ``seconds`` of
    stream: at 1 x on a quiet machine (its cost against the bare integration), at 1 x
    with two busy processes beside it, and at real_time_factor 3, 10 and 0.

    For each: blocks in the file (counted and checked from the stamps, not taken from
    the node's word) against blocks published, the achieved real-time factor, and the
    process CPU while streaming (from the simulator's final line).
    """
    import shutil
    import subprocess
    import sys
    import tempfile

    from ..analysis.gaps import GapDetector
    from ..recording.reader import iter_messages
    from ..table import stamp_to_ns
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    fs, block = 51200.0, 512
    tight, bare = _bare_block_s(block, paced_s=10.0)
    assert bare is not None                     # measured: paced_s > 0
    print(f"pipeline for {seconds:g} s of stream, 512-sample blocks, 1 s windows every 0.5 s, "
          f"zstd; bare integration (RK4 x4) here: {bare * 1e6:.0f} us per block paced as at "
          f"1 x ({bare * fs / block * 100:.1f} % of a core), {tight * 1e6:.0f} us in a tight loop")
    print(f"  {'setting':<30} {'recorded / published':>21} {'gaps':>5} {'achieved':>9} "
          f"{'CPU':>7} {'CPU / bare':>10}")
    settings = [("1 x, quiet", 1.0, 0), ("1 x, two busy processes beside", 1.0, 2),
                ("real_time_factor 3", 3.0, 0), ("real_time_factor 10", 10.0, 0),
                ("real_time_factor 0 (max)", 0.0, 0)]
    d = tempfile.mkdtemp(prefix="gear_overload_")
    all_ok = True
    cost = None
    try:
        for label, rtf, busy in settings:
            hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"])
                    for _ in range(busy)]
            out = os.path.join(d, "run.mcap")
            try:
                r = subprocess.run([sys.executable, "-m", "gear_sim_ros.cli", "pipeline",
                                    "--ros-args", "-p", f"duration_s:={seconds}", "-p",
                                    f"real_time_factor:={rtf}", "-p", f"output:={out}", "-p",
                                    "overwrite:=true"], env=env, capture_output=True, text=True)
            finally:
                for h in hogs:
                    h.kill()
                    h.wait()
            s = _parse_summary(r.stderr)
            gd = GapDetector(fs)
            n = 0
            for _t, _ty, _l, _p, msg in iter_messages(out, [T.VIBRATION.absolute]):
                gd.check(stamp_to_ns(msg.header.stamp), msg.width)
                n += 1
            published = s.get("blocks", -1)
            ok = r.returncode == 0 and n == published and gd.gaps == 0
            all_ok &= ok
            per_s = s.get("rtf", float("nan")) * fs / block
            # paced baseline at 1 x; above 1 x the pipeline runs nearly flat out
            ratio = s.get("cpu", float("nan")) / ((bare if rtf == 1.0 else tight) * per_s)
            if rtf == 1.0 and not busy:
                cost = (s.get("cpu", float("nan")), ratio, per_s)
            print(f"  {label:<30} {n:>10} / {published:<10} {gd.gaps:>5} "
                  f"{s.get('rtf', float('nan')):>8.2f}x {s.get('cpu', float('nan')) * 100:>6.1f}% "
                  f"{ratio:>10.2f}" + ("" if ok else f"   <- exit {r.returncode}"))
            os.remove(out)
    finally:
        shutil.rmtree(d, ignore_errors=True)
    print(f"  every block recorded with no gap in every setting: {'yes' if all_ok else 'NO'}")
    if cost:
        cpu, ratio, per_s = cost
        overhead_us = (cpu / per_s - bare) * 1e6
        print(f"  pipeline at 1 x: {ratio:.2f} x the bare integration (target <= 3) -> "
              f"{'met' if ratio <= 3 else 'NOT met'}; {overhead_us:.0f} us per block beyond "
              "the integration (messages, diagnostics, recording, executor)")
    print("  (CPU / bare: the process's CPU while streaming over the bare integration of the "
          "same blocks, paced at 1 x, tight above; beside busy processes a core stays awake "
          "and the same work costs less CPU)")


if __name__ == "__main__":
    run_benchmark()

