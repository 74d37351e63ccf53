"""The paper's study: friction none / coulomb / ehl x breakage 0, 50, 100 %.

Computes the nine cases and every number Figures 1, 2, 4, 5, 6 of the paper plot,
with the operating point and the paper's conclusions checked against what our
model gives; :func:`gear_sim_ros.apps.reports.study.run_study` writes them (PNG
figures, CSV and JSON tables, ``conclusions.json``).

Every case starts from static equilibrium, settles, and is then analysed on a
synchronous record (a whole number of revolutions of both shafts: 47 pinion
turns = 58 gear turns = 1.88 s at 1500 rpm), so every mesh harmonic and
sideband falls on a DFT bin and is read without leakage.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..analysis.spectrum import amplitude_spectrum, line_amplitudes, synchronous_length
from ..config import SimConfig
from ..errors import ParameterError, check_range
from ..physics.friction import FRICTION_MODELS, operating_range
from ..physics.mesh import tooth_in_mesh
from ..physics.model import nominal_normal_load
from ..physics.simulator import ACC_COLUMNS, GearboxSimulator

SEVERITIES = (0.0, 0.5, 1.0)
HARMONICS = (1, 2, 3)
#: sideband orders read around each harmonic (k f_m + n f_r); the paper's
#: figures use n = -1, 0, +1, the sideband energy uses |n| = 1..6
ORDERS = np.arange(-6, 7)
#: upper end of the band of the residual (non-mesh) RMS
RESIDUAL_BAND_HZ = 6000.0


@dataclass
class CaseResult:
    friction_model: str
    severity: float
    lines: np.ndarray          # (6 channels, 3 harmonics, 3: lower, mesh, upper) m/s^2
    sideband_energy: np.ndarray  # (6, 3) RMS sum of the 12 sidebands |n| = 1..6, m/s^2
    time: np.ndarray           # one pinion revolution, s
    signal: np.ndarray         # (6, n) accelerations over that revolution
    freqs: np.ndarray
    spectrum: np.ndarray       # (6, nf) amplitude spectrum of the synchronous record
    min_mesh_force: float
    wall_seconds: float
    # run_case sets both arrays below; None is only the dataclass's default
    # (n,) bool: broken tooth in mesh, on signal's time
    broken_in_mesh: np.ndarray = None  # type: ignore[assignment]
    contact_loss_samples: int = 0      # samples of the record with F_n < 0 (not modelled)
    # (6,) RMS below RESIDUAL_BAND_HZ without the mesh lines
    residual_rms: np.ndarray = None  # type: ignore[assignment]


def line_frequencies(mesh_hz: float, shaft_hz: float,
                     orders: Iterable[float] = (-1, 0, 1)) -> np.ndarray:
    """(3 harmonics, len(orders)) frequencies k f_m + n f_r (default: lower, mesh, upper)."""
    return np.array([[k * mesh_hz + n * shaft_hz for n in orders] for k in HARMONICS])


def run_case(cfg: SimConfig, friction_model: str, severity: float,
             settle_s: float = 0.5, record_turns: int | None = None) -> CaseResult:
    """One case of ``cfg``'s operating point at this friction model and severity.

    ``record_turns``: None (the study) analyses the synchronous record (whole
    turns of both shafts); a number analyses that many pinion revolutions
    instead (shorter, for quick runs): every line read here (k f_m + n f_r) is a
    multiple of the pinion rate, so it stays on a DFT bin (at a constant
    operating point the steady state repeats every pinion revolution: nothing
    depends on the gear's angle)."""
    t0 = time.perf_counter()
    cond = cfg.condition.with_(friction_model=friction_model, severity=severity,
                               sensor_noise=0.0)
    sim = GearboxSimulator(cfg.params, cond, seed=cfg.seed)
    fs = cfg.params.sample_rate
    g = cfg.params.geometry
    if record_turns is None:
        n_sync = synchronous_length(fs, sim.shaft_frequency, g.teeth_pinion, g.teeth_gear)
    else:
        turns = int(check_range("record_turns", record_turns, 1, 1000, integer=True))
        n = turns * fs / sim.shaft_frequency
        if abs(n - round(n)) > 1e-6 * n:
            raise ParameterError("record_turns", record_turns, f"{turns} pinion revolutions "
                                 f"are {n:.4f} samples, not a whole number")
        n_sync = int(round(n))
    sim.advance(int(round(settle_s * fs)))
    lost_before = sim.contact_loss_samples         # count the analysed record only
    block = sim.advance(n_sync)
    x = block.acc.T
    f_lines = line_frequencies(sim.mesh_frequency, sim.shaft_frequency, ORDERS)
    amps = line_amplitudes(x, fs, f_lines.ravel(), win="rect").reshape(6, 3, ORDERS.size)
    side = amps[:, :, ORDERS != 0]
    energy = np.sqrt(np.sum(side ** 2, axis=-1))
    first = amps[:, :, [6 - 1, 6, 6 + 1]]
    freqs, spec = amplitude_spectrum(x, fs, win="rect")
    n_rev = int(round(fs / sim.shaft_frequency))
    # the accelerations lag the state by the DAQ filter's delay: mark the broken
    # tooth's mesh where the accelerometers show it
    angle = block.column("pinion_angle")[:n_rev] - sim.sensor_delay * cond.speed
    in_mesh = tooth_in_mesh(g, angle, int(cond.broken_tooth))
    # residual: everything below the band but DC and the mesh harmonics (on bins:
    # the record is synchronous)
    harmonic = np.round(freqs / sim.mesh_frequency)
    on_mesh = (harmonic > 0) & np.isclose(freqs, harmonic * sim.mesh_frequency,
                                           rtol=0, atol=0.25 * (freqs[1] - freqs[0]))
    keep = (freqs > 0) & (freqs < RESIDUAL_BAND_HZ) & ~on_mesh
    residual = np.sqrt(np.sum(spec[:, keep] ** 2 / 2, axis=-1))
    return CaseResult(friction_model, severity, first, energy,
                      block.time[:n_rev] - block.time[0],
                      x[:, :n_rev].copy(), freqs, spec,
                      float(block.column("mesh_force").min()), time.perf_counter() - t0,
                      in_mesh, sim.contact_loss_samples - lost_before, residual)


def run_cases(cfg: SimConfig, settle_s: float = 0.5,
              progress: Callable[[str], object] | None = None) -> list[CaseResult]:
    """The nine cases (friction model x severity), in order, each said when done."""
    say = progress or (lambda msg: None)
    cases = [(m, s) for m in FRICTION_MODELS for s in SEVERITIES]
    results = []
    for i, (m, s) in enumerate(cases, 1):
        r = run_case(cfg, m, s, settle_s)
        results.append(r)
        lost = (f"; CONTACT LOSS (F_n < 0) in {r.contact_loss_samples} samples: outside the "
                "model" if r.contact_loss_samples else "")
        say(f"[{i}/{len(cases)}] friction={m:<7} severity={s:.0%}  "
            f"{r.wall_seconds:.1f} s wall{lost}")
    return results


def operating_point_text(cfg: SimConfig) -> str:
    """The operating point in Xu et al.'s inputs over the path of contact, in words."""
    op = study_operating_range(cfg)
    return ("operating point in Xu et al.'s inputs, over the path of contact: P_h "
            f"{op['hertz_pressure_gpa'][0]:.3f}-{op['hertz_pressure_gpa'][1]:.3f} GPa, SR "
            f"{op['slide_roll'][0]:+.3f} to {op['slide_roll'][1]:+.3f}, V_e "
            f"{op['entrain_speed_ms'][0]:.2f}-{op['entrain_speed_ms'][1]:.2f} m/s, R "
            f"{op['radius_m'][0] * 1e3:.2f}-{op['radius_m'][1] * 1e3:.2f} mm, nu0 "
            f"{op['viscosity_mpas']:g} mPa s, S {op['roughness_um']:g} um (their fitted "
            "ranges are not known here: see the docs)")


# --- tables and conclusions -------------------------------------------------------------

def summarize(cfg: SimConfig, results: Sequence[CaseResult], channel: str) -> dict:
    """Every number the figures plot (``rows``: a line per case, channel and harmonic),
    the operating point, the natural frequencies, and the paper's conclusions checked."""
    rows = []
    for r in results:
        for c, name in enumerate(ACC_COLUMNS):
            for h, k in enumerate(HARMONICS):
                lo, mesh, up = r.lines[c, h]
                rows.append({"friction_model": r.friction_model, "severity": r.severity,
                             "channel": name, "harmonic": k, "lower_sideband": lo,
                             "mesh_line": mesh, "upper_sideband": up,
                             "sideband_energy_6": r.sideband_energy[c, h]})
    cond = cfg.condition.describe()
    g = cfg.params.geometry
    sim = GearboxSimulator(cfg.params, cfg.condition.with_(friction_model="coulomb"))
    summary = {
        "operating_point": {**cond, "sample_rate_hz": cfg.params.sample_rate,
                            "substeps": cfg.params.substeps,
                            "shaft_hz": sim.shaft_frequency, "mesh_hz": sim.mesh_frequency,
                            "coulomb_mu_used": sim.table.coulomb_mu,
                            "nominal_normal_load_n": nominal_normal_load(cfg.params,
                                                                         cfg.condition)},
        "geometry": g.summary(),
        # the drive's speed loop adds a mode near its bandwidth: not the gearbox's
        "natural_frequencies_hz": [round(float(f), 1)
                                   for f in sim.natural_frequencies(speed_controller=False)],
        "speed_controller_mode_hz": round(sim.speed_controller_mode(), 2),
        "operating_range": study_operating_range(cfg),
        "channel": channel,
        "units": "peak amplitude, m/s^2",
        "min_mesh_force_n": {f"{r.friction_model}/{r.severity:g}": r.min_mesh_force
                             for r in results},
        # F_n < 0 would separate the teeth, which the model does not do: such
        # a case is outside its validity
        "contact_loss_samples": {f"{r.friction_model}/{r.severity:g}": r.contact_loss_samples
                                 for r in results},
        "residual_rms_below_6khz_ms2": {
            f"{r.friction_model}/{r.severity:g}": dict(zip(
                ACC_COLUMNS, r.residual_rms.round(6).tolist(), strict=True))
            for r in results},
        "rows": rows,
    }
    summary["conclusions"] = conclusions(results, ACC_COLUMNS.index(channel))
    return summary


def study_operating_range(cfg: SimConfig) -> dict:
    """:func:`~gear_sim_ros.physics.friction.operating_range` at the config's operating
    point, at the mean load per contact-line length."""
    g, cond = cfg.params.geometry, cfg.condition
    w = nominal_normal_load(cfg.params, cond) / g.mean_contact_length
    return operating_range(g, cond.lubricant, cond.speed, w)


def conclusions(results: Sequence[CaseResult], ch: int) -> dict:
    """The paper's claims, each checked on our numbers, per harmonic, with the figures."""
    by = {(r.friction_model, r.severity): r for r in results}
    sb = lambda m, s: by[(m, s)].lines[ch][:, [0, 2]]     # (3 harmonics, 2 sides)  # noqa: E731
    energy = lambda m, s: by[(m, s)].sideband_energy[ch]   # (3 harmonics,)  # noqa: E731
    mesh = lambda m, s: by[(m, s)].lines[ch][:, 1]         # noqa: E731
    out: dict[str, Any] = {}

    def rising(f: Callable[[str, float], np.ndarray]) -> dict[str, list[bool]]:
        return {m: [bool(f(m, 0.5)[h].min() > f(m, 0.0)[h].max()
                         and np.all(f(m, 1.0)[h] > f(m, 0.5)[h])) for h in range(3)]
                for m in FRICTION_MODELS}
    r1 = rising(sb)
    out["first_sidebands_rise_with_severity"] = {
        "claim": "sidebands k f_m -/+ f_r rise with breakage severity (paper, 5.3)",
        "holds": all(all(v) for v in r1.values()),
        "per_model_per_harmonic": r1}
    re = rising(lambda m, s: energy(m, s)[:, None])
    out["sideband_energy_rises_with_severity"] = {
        "claim": "(not in the paper) RMS of the sidebands |n| = 1..6 rises with severity",
        "holds": all(all(v) for v in re.values()),
        "per_model_per_harmonic": re}
    ratio = {f"severity {s:g}": (sb("ehl", s)[2] / sb("none", s)[2]).round(4).tolist()
             for s in SEVERITIES[1:]}
    out["ehl_raises_3rd_harmonic_sidebands_over_50pct"] = {
        "claim": "EHL raises the 3rd-harmonic sidebands by > 50 % over friction-free (5.3)",
        "holds": all(min(v) > 1.5 for v in ratio.values()),
        "ehl_over_none_lower_upper": ratio}
    raised = {m: [bool(all(mesh(m, s)[h] > mesh("none", s)[h] for s in SEVERITIES))
                  for h in range(3)] for m in ("coulomb", "ehl")}
    out["friction_raises_mesh_harmonics"] = {
        "claim": "friction raises the amplitudes at the mesh harmonics (5.1, 5.2)",
        "holds": all(all(v) for v in raised.values()),
        "per_model_per_harmonic": raised,
        "ratio_to_none_per_severity_per_harmonic": {
            m: [(mesh(m, s) / mesh("none", s)).round(4).tolist() for s in SEVERITIES]
            for m in ("coulomb", "ehl")}}
    return out
