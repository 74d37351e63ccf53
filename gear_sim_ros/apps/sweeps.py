"""``gear-sim study --sweeps``: the paper's claims mapped over the parameters that decide them.

The plain study (:mod:`.study`) runs the paper's 3 x 3 (friction none / coulomb /
ehl x breakage 0, 50, 100 %) at one operating point. The sweeps run the same
cases (:func:`.study.run_case`: the same records, the same mesh lines, first
sidebands, residual RMS and contact-loss count) over

* severity in 10 % steps, 0 to 100 %, for every breakage shape and friction model;
* bearing stiffness (both bearings, x, y and z alike; the damping ratio stays,
  so c = 2 zeta sqrt(k m) follows the stiffness);
* load torque (with the Hertz pressure range over the path of contact of each);
* inlet viscosity;
* pinion speed;

each of the last four for the three friction models at 0, 50 and 100 % (the
paper's severities; 0 % is needed by the claims "only with a fault" and "rise
with severity"), every other parameter at the config's operating point. A case
that two sweeps share (the default operating point) is run once.

**The claims** (:data:`CLAIMS`), each a function of a series of cases -- a
mapping (friction model, severity) -> the (3 harmonics, lower sideband / mesh
line / upper sideband) peak amplitudes on one channel (pinion_y by default) --
returning whether it holds and the one number that decides it:

``sidebands_only_with_fault``
    every first sideband k f_m -/+ f_r (k = 1, 2, 3, both sides, every friction
    model) is below :data:`PRESENCE` (1e-5) of its mesh line without a fault,
    and above it with one. Measure: the smallest faulty sideband / mesh line.
``sidebands_rise_with_severity``
    every first sideband (k = 1, 2, 3, both sides, every friction model) is
    strictly increasing from each severity of the series to the next (the
    plain study's test, on 10 % steps here). Measure: the smallest ratio of a
    sideband to itself one step lower; holds if > 1.
``ehl_raises_3rd_harmonic_sidebands``
    at 3 f_m -/+ f_r, EHL over friction-free is > 1.5 at every faulty severity
    of the series, both sides. Measure: the smallest such ratio.
``friction_raises_mesh_harmonics``
    the mesh line at k f_m (k = 1, 2, 3) with Coulomb and with EHL friction is
    above friction-free at every severity of the series. Measure: the smallest
    ratio; holds if > 1.

**The claim map** has one column per swept value, and the series of each:

* ``severity`` s (the config's breakage shape): "only with a fault" on {0, s};
  "rise" on the step into s, {s - 10 %, s}; the two friction claims on {s};
* ``breakage_shape``: all eleven severities of that shape;
* ``bearing_stiffness_n_per_m``, ``load_torque_nm``, ``viscosity_mpas``,
  ``speed_rpm``: {0, 50, 100 %} at that value.

Every claim uses all three friction models. ``claim_map_by_shape`` repeats the
severity columns for each breakage shape.

**Validity.** Every case counts its samples with F_n < 0 (contact loss: the
teeth would separate, which the model does not do); a claim-map cell built on
such a case is flagged. At the stiffest bearings and the fastest speed swept,
the nine cases are run again with the step halved (twice the config's
substeps) and the largest relative change of every mesh line and (with a
fault) first sideband, over the six channels, is reported; above
:data:`CONVERGENCE_LIMIT` (1 %) the case is flagged. Nothing here is tuned:
every threshold is the claim's own wording or stated above.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from ..config import SimConfig, load_config
from ..errors import ParameterError, check_range
from ..jsonfile import json_ready
from ..parameters import FRICTION_MODELS
from ..physics.simulator import ACC_COLUMNS
from .claims import CLAIMS, PRESENCE, fmt_measure, line_name
from .engine import Engine
from .study import HARMONICS, run_case, study_operating_range

#: severity steps of the severity sweep (0 to 100 % in 10 % steps)
SEVERITY_STEPS = tuple(round(i / 10, 10) for i in range(11))
#: the paper's severities: the series at every other swept value
PAPER_SEVERITIES = (0.0, 0.5, 1.0)
BEARING_STIFFNESS_N_PER_M = (1e8, 2e8, 5e8, 1e9)
LOAD_TORQUES_NM = (5.0, 20.0, 50.0, 100.0, 200.0)
VISCOSITIES_MPAS = (10.0, 50.0, 100.0, 300.0)
SPEEDS_RPM = (600.0, 1500.0, 3000.0)
#: --quick: fewer steps and values (and shorter records, below)
QUICK_VALUES = {"severity": (0.0, 0.5, 1.0), "bearing_stiffness_n_per_m": (1e8, 1e9),
                "load_torque_nm": (20.0, 100.0), "viscosity_mpas": (50.0, 300.0),
                "speed_rpm": (1500.0, 3000.0)}
QUICK_SETTLE_S = 0.2
#: --quick analyses this many pinion revolutions instead of the synchronous 47
QUICK_RECORD_TURNS = 5
#: largest relative change of a line with the step halved before a case is flagged
CONVERGENCE_LIMIT = 0.01
#: the swept parameters other than severity, in the claim map's order
PARAMETERS = ("bearing_stiffness_n_per_m", "load_torque_nm", "viscosity_mpas", "speed_rpm")
UNITS = {"severity": "", "breakage_shape": "", "bearing_stiffness_n_per_m": "N/m",
         "load_torque_nm": "N m", "viscosity_mpas": "mPa s", "speed_rpm": "rpm"}
#: how the map names them
DISPLAY = {"severity": "severity", "breakage_shape": "breakage shape",
           "bearing_stiffness_n_per_m": "bearing stiffness [N/m]", "load_torque_nm": "load [N m]",
           "viscosity_mpas": "viscosity [mPa s]", "speed_rpm": "speed [rpm]"}

# --- the cases --------------------------------------------------------------------------

@dataclass(frozen=True)
class Case:
    """One simulation: the condition and the two model changes the sweeps make."""

    friction_model: str
    severity: float
    breakage_shape: str
    load_torque_nm: float
    viscosity_mpas: float
    speed_rpm: float
    bearing_stiffness_n_per_m: float | None   # both bearings, x, y, z; None: the config's
    substeps: int

    @property
    def key(self) -> str:
        kb = "cfg" if self.bearing_stiffness_n_per_m is None else \
            f"{self.bearing_stiffness_n_per_m:.0e}"
        return (f"{self.friction_model}/{self.breakage_shape}/{self.severity:.0%}/kb={kb}/"
                f"T={self.load_torque_nm:g}/nu={self.viscosity_mpas:g}/n={self.speed_rpm:g}/"
                f"ss={self.substeps}")

    def record_s(self, record_turns: int | None) -> float:
        """Simulated seconds of the analysed record (a cost estimate)."""
        return (record_turns or 47) * 60.0 / self.speed_rpm


def case_config(cfg: SimConfig, case: Case) -> SimConfig:
    """``cfg`` with the case's condition and model changes (validated)."""
    params = cfg.params.with_(substeps=int(case.substeps))
    if case.bearing_stiffness_n_per_m is not None:
        k = (float(case.bearing_stiffness_n_per_m),) * 3
        params = params.with_(bearing_stiffness_pinion=k, bearing_stiffness_gear=k)
    cond = cfg.condition.with_engineering(
        breakage_shape=case.breakage_shape, load_torque_nm=case.load_torque_nm,
        viscosity_mpas=case.viscosity_mpas, speed_rpm=case.speed_rpm)
    return replace(cfg, params=params, condition=cond)


def run_sweep_case(case: Case, cfg: SimConfig, settle_s: float,
                   record_turns: int | None) -> dict:
    """Run one case (on a worker: module level, plain results); the study's metrics."""
    r = run_case(case_config(cfg, case), case.friction_model, case.severity, settle_s,
                 record_turns)
    return {"lines": r.lines.tolist(), "residual_rms": r.residual_rms.tolist(),
            "contact_loss_samples": int(r.contact_loss_samples),
            "min_mesh_force_n": float(r.min_mesh_force), "wall_s": float(r.wall_seconds)}


def warm_up() -> None:
    """Load the compiled integrator in this process before the first case."""
    from ..physics.simulator import GearboxSimulator
    GearboxSimulator(load_config().params).advance(64)


@dataclass
class Cell:
    """One column of the claim map: a swept value and the cases of its series."""

    parameter: str
    value: Any
    label: str
    series: dict                 # (friction model, severity) -> case key
    prev: float | None = None    # severity cells: the step below (for "rise")
    default: bool = False        # the config's operating point

    def subset(self, claim: str) -> dict:
        """The part of the series a claim is evaluated on (see the module text)."""
        if not self.parameter.startswith("severity"):
            return self.series
        s = float(self.value)
        keep: set[float | None] = {s}
        if claim == "sidebands_only_with_fault":
            keep = {0.0, s}
        elif claim == "sidebands_rise_with_severity":
            keep = {self.prev, s}
        return {k: v for k, v in self.series.items() if k[1] in keep}


@dataclass
class SweepPlan:
    cfg: SimConfig
    quick: bool
    settle_s: float
    record_turns: int | None
    cases: dict                  # key -> Case, each once
    cells: list                  # the claim map's columns
    shape_cells: dict            # shape -> its severity cells
    sweeps: dict                 # parameter -> [(value, series)]
    convergence: list            # (coarse key, fine key)
    fine_cells: list             # the extreme cells again, on the cases with the step halved
    defaults: dict


def _default_point(cfg: SimConfig) -> dict:
    d = cfg.condition.describe()
    r = lambda v: float(f"{float(v):.12g}")  # noqa: E731
    kb = cfg.params.bearing_stiffness_pinion + cfg.params.bearing_stiffness_gear
    return {"breakage_shape": d["breakage_shape"], "load_torque_nm": r(d["load_torque_nm"]),
            "viscosity_mpas": r(d["viscosity_mpas"]), "speed_rpm": r(d["speed_rpm"]),
            "bearing_stiffness_n_per_m": r(kb[0]) if len(set(kb)) == 1 else None,
            "substeps": int(cfg.params.substeps)}


def plan_sweeps(cfg: SimConfig | None = None, quick: bool = False,
                settle_s: float | None = None) -> SweepPlan:
    """Every case of the sweeps (each once), the claim map's cells and the
    convergence pairs. Nothing runs."""
    cfg = cfg or load_config()
    d = _default_point(cfg)
    settle = check_range("settle_s", QUICK_SETTLE_S if quick and settle_s is None
                         else 0.5 if settle_s is None else settle_s, 0)
    vals: dict[str, Sequence[float]] = dict(QUICK_VALUES) if quick else {
        "severity": SEVERITY_STEPS, "bearing_stiffness_n_per_m": BEARING_STIFFNESS_N_PER_M,
        "load_torque_nm": LOAD_TORQUES_NM, "viscosity_mpas": VISCOSITIES_MPAS,
        "speed_rpm": SPEEDS_RPM}
    cases: dict[str, Case] = {}

    def case(m: str, s: float, **changes: Any) -> str:
        kw = {k: d[k] for k in ("breakage_shape", "load_torque_nm", "viscosity_mpas",
                                "speed_rpm", "bearing_stiffness_n_per_m", "substeps")}
        kw.update(changes)
        if s == 0.0:
            kw["breakage_shape"] = d["breakage_shape"]    # healthy: every shape is the same
        c = Case(friction_model=m, severity=float(s), **kw)
        cases.setdefault(c.key, c)
        return c.key

    from ..parameters import BREAKAGE_SHAPES
    sev = tuple(vals["severity"])
    by_shape = {shape: {(m, s): case(m, s, breakage_shape=shape)
                        for m in FRICTION_MODELS for s in sev} for shape in BREAKAGE_SHAPES}
    sweeps: dict[str, list] = {"breakage_shape": [(shape, by_shape[shape])
                                                  for shape in BREAKAGE_SHAPES]}
    for p in PARAMETERS:
        sweeps[p] = [(v, {(m, s): case(m, s, **{p: float(v)}) for m in FRICTION_MODELS
                          for s in PAPER_SEVERITIES}) for v in vals[p]]

    def severity_cells(shape: str) -> list[Cell]:
        return [Cell("severity" if shape == d["breakage_shape"] else f"severity[{shape}]", s,
                     f"{s:.0%}", by_shape[shape], prev=sev[i], default=False)
                for i, s in enumerate(sev[1:])]
    shape_cells = {shape: severity_cells(shape) for shape in BREAKAGE_SHAPES}
    cells = list(shape_cells[d["breakage_shape"]])
    cells += [Cell("breakage_shape", shape, shape, series,
                   default=shape == d["breakage_shape"]) for shape, series in
              sweeps["breakage_shape"]]
    for p in PARAMETERS:
        cells += [Cell(p, v, value_label(p, v), series, default=float(v) == d[p])
                  for v, series in sweeps[p]]
    # convergence: the stiffest bearings and the fastest speed, step halved
    conv: list[tuple[str, str]] = []
    fine_cells = []
    for p in ("bearing_stiffness_n_per_m", "speed_rpm"):
        v = max(vals[p])
        fine_series = {}
        for m in FRICTION_MODELS:
            for s in PAPER_SEVERITIES:
                coarse = case(m, s, **{p: float(v)})
                fine = case(m, s, **{p: float(v), "substeps": 2 * d["substeps"]})
                fine_series[(m, s)] = fine
                if (coarse, fine) not in conv:
                    conv.append((coarse, fine))
        fine_cells.append(Cell(p, v, value_label(p, v), fine_series))
    return SweepPlan(cfg, quick, float(settle), QUICK_RECORD_TURNS if quick else None, cases,
                     cells, shape_cells, sweeps, conv, fine_cells, d)


def value_label(p: str, v: Any) -> str:
    if p == "bearing_stiffness_n_per_m":
        return f"{float(v):.0e}".replace("e+0", "e")
    return f"{float(v):g}"


# --- evaluating ---------------------------------------------------------------------------

def series_lines(series: Mapping, metrics: Mapping[str, dict], ch: int) -> dict:
    """(friction, severity) -> (3, 3) lines on channel ``ch``, for the cases that ran."""
    return {k: np.asarray(metrics[key]["lines"])[ch] for k, key in series.items()
            if key in metrics}


def evaluate_cell(cell: Cell, metrics: Mapping[str, dict], ch: int,
                  flagged: Mapping[str, float] | None = None) -> list[dict]:
    """One row per claim for this cell (None measure if a case of it failed)."""
    rows = []
    for claim in CLAIMS:
        sub = cell.subset(claim.name)
        missing = [key for key in sub.values() if key not in metrics]
        lost = sum(int(metrics[key]["contact_loss_samples"]) for key in sub.values()
                   if key in metrics)
        conv = [flagged[key] for key in sub.values() if flagged and key in flagged]
        row = {"claim": claim.name, "parameter": cell.parameter, "value": cell.value,
               "label": cell.label, "default_point": cell.default, "cases": len(sub),
               "holds": None, "measure": None, "measure_text": "", "where": "",
               "contact_loss_samples": lost,
               "convergence_change": max(conv) if conv else None, "failed_cases": len(missing),
               "detail": ""}
        if not missing:
            r = claim.fn(series_lines(sub, metrics, ch))
            row.update(holds=r.holds, measure=r.measure, where=r.where,
                       measure_text=fmt_measure(claim, r.measure),
                       detail=json.dumps(json_ready(r.detail)))
        rows.append(row)
    return rows


def line_change(coarse: np.ndarray, fine: np.ndarray, faulty: bool) -> dict:
    """Largest relative change |coarse - fine| / |fine| of the mesh lines and (with a
    fault) the first sidebands, over all channels; exact zeros (x without friction,
    healthy sidebands) are not lines and are left out."""
    c, f = np.asarray(coarse, float), np.asarray(fine, float)
    out: dict[str, Any] = {}
    for name, idx in (("mesh", [1]), ("sidebands", [0, 2] if faulty else [])):
        best, where = 0.0, ""
        for ch in range(f.shape[0]):
            for h in range(f.shape[1]):
                for j in idx:
                    if f[ch, h, j] == 0.0 or (name == "sidebands"
                                              and f[ch, h, j] < PRESENCE * f[ch, h, 1]):
                        continue
                    r = abs(c[ch, h, j] - f[ch, h, j]) / abs(f[ch, h, j])
                    if r > best:
                        line = f"{HARMONICS[h]}f_m" if j == 1 else line_name(h, j)
                        best, where = float(r), f"{ACC_COLUMNS[ch]} {line}"
        out[f"max_change_{name}"], out[f"worst_{name}"] = best, where
    out["max_change"] = max(out["max_change_mesh"], out["max_change_sidebands"])
    out["flagged"] = bool(out["max_change"] > CONVERGENCE_LIMIT)
    return out


def convergence_rows(plan_cases: Mapping[str, Case], pairs: Iterable[tuple[str, str]],
                     metrics: Mapping[str, dict]) -> list[dict]:
    """One row per (case, case with the step halved) pair that both ran."""
    rows = []
    for coarse, fine in pairs:
        if coarse not in metrics or fine not in metrics:
            continue
        c = plan_cases[coarse]
        ch = line_change(np.asarray(metrics[coarse]["lines"]),
                         np.asarray(metrics[fine]["lines"]), c.severity > 0)
        rows.append({"case": coarse, "fine_case": fine, "friction_model": c.friction_model,
                     "severity": c.severity, "bearing_stiffness_n_per_m":
                     c.bearing_stiffness_n_per_m, "speed_rpm": c.speed_rpm,
                     "substeps": c.substeps, "fine_substeps": plan_cases[fine].substeps,
                     **ch})
    return rows


# --- running ----------------------------------------------------------------------------

def run_cases(plan: SweepPlan, workers: int | None,
              say: Callable[[str], object]) -> tuple[dict, dict, dict]:
    """Every case of the plan on the engine, longest first (the slow cases do not end up
    last on one worker): ``(metrics, failed, run)`` by case key, and how it ran."""
    t0 = time.perf_counter()
    items = sorted(plan.cases.values(), key=lambda c: -c.record_s(plan.record_turns)
                   * c.substeps)
    metrics: dict[str, dict] = {}
    failed: dict[str, str] = {}
    with Engine(workers=workers, warm=warm_up) as engine:
        say(f"sweeps: {len(items)} cases ({'quick' if plan.quick else 'full'}) on "
            f"{engine.describe()}, started in {engine.startup_s + engine.warm_s:.1f} s")
        for done, o in enumerate(engine.map(run_sweep_case, items, keys=[c.key for c in items],
                                            args=(plan.cfg, plan.settle_s,
                                                  plan.record_turns)), 1):
            if o.ok:
                assert isinstance(o.result, dict)
                metrics[o.key] = o.result
                lost = o.result["contact_loss_samples"]
                note = f"  CONTACT LOSS in {lost} samples" if lost else ""
                say(f"[{done}/{len(items)}] {o.key}  {o.result['wall_s']:.1f} s "
                    f"(elapsed {o.wall_s:.0f} s){note}")
            else:
                failed[o.key] = str(o.error)
                say(f"[{done}/{len(items)}] {o.key}  FAILED: {o.error}")
        startup = engine.startup_s + engine.warm_s
        described = engine.describe()
    run = {"wall_s": round(time.perf_counter() - t0, 2), "engine": described,
           "startup_s": round(startup, 2), "cases": len(items), "failed": len(failed),
           "quick": plan.quick, "settle_s": plan.settle_s,
           "record_turns": plan.record_turns or "synchronous (47 pinion turns)"}
    return metrics, failed, run


def check_arguments(channel: str, workers: int | None) -> None:
    """ParameterError for a channel the claims cannot use, or negative workers."""
    if channel not in ACC_COLUMNS:
        raise ParameterError("channel", channel, "one of " + ", ".join(ACC_COLUMNS))
    if channel.endswith("_x"):
        raise ParameterError("channel", channel, "the claims compare with friction-free, "
                             "which leaves x at rest: a y or z channel is needed")
    if workers is not None and int(workers) < 0:
        raise ParameterError("workers", workers, "must be >= 0 (0: in this process)")


# --- tables -----------------------------------------------------------------------------

def tables(plan: SweepPlan, metrics: dict, failed: dict, ch: int, channel: str
           ) -> tuple[dict, dict[str, list[dict]]]:
    """The sweeps' summary (the claim map, by shape, convergence, validity) and the rows of
    their CSV tables (``sweep_cases``, ``convergence``, ``claim_map``,
    ``claim_map_by_shape``)."""
    cfg = plan.cfg
    hertz: dict[str, tuple] = {}
    case_rows = []
    for key, c in plan.cases.items():
        op = study_operating_range(case_config(cfg, c))
        hertz[key] = op["hertz_pressure_gpa"]
        m = metrics.get(key)
        if m is None:
            continue
        lines = np.asarray(m["lines"])
        for ci, name in enumerate(ACC_COLUMNS):
            for h, k in enumerate(HARMONICS):
                lo, mesh, up = lines[ci, h]
                case_rows.append({
                    "case": key, **{f: v for f, v in asdict(c).items()},
                    "channel": name, "harmonic": k, "lower_sideband": lo, "mesh_line": mesh,
                    "upper_sideband": up, "residual_rms_below_6khz": m["residual_rms"][ci],
                    "contact_loss_samples": m["contact_loss_samples"],
                    "min_mesh_force_n": m["min_mesh_force_n"],
                    "hertz_pressure_min_gpa": op["hertz_pressure_gpa"][0],
                    "hertz_pressure_max_gpa": op["hertz_pressure_gpa"][1],
                    "wall_s": m["wall_s"]})
    conv = convergence_rows(plan.cases, plan.convergence, metrics)
    flagged = {r["case"]: r["max_change"] for r in conv}
    claim_rows = [row for cell in plan.cells for row in evaluate_cell(cell, metrics, ch,
                                                                      flagged)]
    # do the verdicts at the extremes survive the halved step?
    coarse_rows = {(r["parameter"], r["label"], r["claim"]): r for r in claim_rows}
    verdicts = []
    for cell in plan.fine_cells:
        for r in evaluate_cell(cell, metrics, ch):
            c = coarse_rows[(r["parameter"], r["label"], r["claim"])]
            verdicts.append({"parameter": r["parameter"], "value": r["value"],
                             "claim": r["claim"], "holds": c["holds"],
                             "holds_step_halved": r["holds"], "measure": c["measure"],
                             "measure_step_halved": r["measure"],
                             "same_verdict": c["holds"] == r["holds"]})
    by_shape = {shape: [row for cell in cells for row in evaluate_cell(cell, metrics, ch)]
                for shape, cells in plan.shape_cells.items()}
    load_hertz = {}
    for v, series in plan.sweeps["load_torque_nm"]:
        load_hertz[f"{v:g}"] = hertz[next(iter(series.values()))]
    lost = {k: m["contact_loss_samples"] for k, m in metrics.items()
            if m["contact_loss_samples"]}
    summary = {
        "channel": channel, "defaults": plan.defaults,
        "claims": {c.name: {"claim": c.text, "test": c.test, "measure": c.measure}
                   for c in CLAIMS},
        "series": "severity s: 'only with a fault' on {0, s}, 'rise' on {s - step, s}, the "
                  "friction claims on {s}; breakage_shape: all severities of the shape; every "
                  "other parameter: {0, 50, 100 %} at its value; all three friction models",
        "claim_map": claim_rows, "claim_map_by_shape": by_shape,
        "hertz_pressure_gpa_by_load_nm": load_hertz,
        "contact_loss_cases": lost, "convergence": conv,
        "convergence_verdicts": verdicts,
        "convergence_limit": CONVERGENCE_LIMIT,
        "convergence_flagged": [r["case"] for r in conv if r["flagged"]],
        "failed": failed,
        "cases": {k: {**asdict(plan.cases[k]), **metrics[k]} for k in plan.cases
                  if k in metrics},
    }
    csv_rows = {"sweep_cases": case_rows, "convergence": conv, "claim_map": claim_rows,
                "claim_map_by_shape": [{"breakage_shape": s, **r}
                                       for s, rows in by_shape.items() for r in rows]}
    return summary, csv_rows
