"""``gear-sim study --sweeps``: the claim tests on hand-made inputs, the plan, the
convergence flag, and the quick sweeps end to end (in this process)."""

import csv
import json
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from gear_sim_ros.apps import claims as C
from gear_sim_ros.apps import sweeps as S
from gear_sim_ros.apps.reports import sweeps as R
from gear_sim_ros.parameters import BREAKAGE_SHAPES, FRICTION_MODELS


def lines_of(mesh=(1.0, 0.5, 0.1), side=(0.0, 0.0, 0.0)):
    """(3 harmonics, lower / mesh / upper) with the same sideband on both sides."""
    return np.array([[s, m, s] for m, s in zip(mesh, side, strict=True)], dtype=float)


def series(fn, models=FRICTION_MODELS, severities=(0.0, 0.5, 1.0)):
    return {(m, s): fn(m, s) for m in models for s in severities}


# --- the claims on inputs whose answer is known ---------------------------------------

def test_only_with_fault_holds_and_fails_as_defined():
    ok = series(lambda m, s: lines_of(side=(1e-9, 1e-9, 1e-9) if s == 0 else (s * 1e-2,) * 3))
    r = C.sidebands_only_with_fault(ok)
    assert r.holds and r.measure == pytest.approx(0.5e-2 / 1.0)      # 1st harmonic, 50 %
    assert "50%" in r.where and "1f_m" in r.where
    assert r.detail["healthy_max_over_mesh"] == pytest.approx(1e-9 / 0.1)
    # a healthy sideband at 1e-4 of its mesh line is a sideband without a fault
    bad = dict(ok)
    bad[("ehl", 0.0)] = lines_of(side=(1e-4, 0, 0))
    assert not C.sidebands_only_with_fault(bad).holds
    # a fault whose sideband stays under 1e-5 of the mesh line: no sideband with a fault
    weak = dict(ok)
    weak[("none", 0.5)] = lines_of(side=(1e-7, 1e-2, 1e-2))
    r = C.sidebands_only_with_fault(weak)
    assert not r.holds and r.measure == pytest.approx(1e-7) and r.where.startswith("none 50%")
    with pytest.raises(ValueError):
        C.sidebands_only_with_fault({k: v for k, v in ok.items() if k[1] > 0})


def test_rise_with_severity_monotonic_and_not():
    sev = S.SEVERITY_STEPS
    rising = series(lambda m, s: lines_of(side=(1e-12 + s, 2e-12 + 2 * s, 1e-12 + s * s)),
                    severities=sev)
    r = C.sidebands_rise_with_severity(rising)
    assert r.holds
    # the smallest step ratio of s, 2s and s^2 over the 10 % steps: 1.0 / 0.9 (s from 90 %)
    assert r.measure == pytest.approx(1.0 / 0.9, rel=1e-9)
    assert r.detail["steps"] == 3 * 10 * 3 * 2
    # the issue's 2nd-harmonic series (25/50/75/100 %): 0.0110, 0.0094, 0.0234, 0.0148
    dips = {0.0: 1e-12, 0.25: 0.0110, 0.5: 0.0094, 0.75: 0.0234, 1.0: 0.0148}
    bad = series(lambda m, s: lines_of(side=(1e-12 + s, dips[s], 1e-12 + s)),
                 severities=tuple(dips))
    r = C.sidebands_rise_with_severity(bad)
    assert not r.holds
    assert r.measure == pytest.approx(0.0148 / 0.0234)       # the deeper of the two dips
    assert r.where.endswith("75%->100% 2f_m-f_r")
    # one model, one dip: enough to fail
    one = dict(rising)
    one[("coulomb", 0.7)] = one[("coulomb", 0.6)] * 0.999
    assert not C.sidebands_rise_with_severity(one).holds
    with pytest.raises(ValueError):
        C.sidebands_rise_with_severity({("ehl", 0.5): lines_of()})


def test_ehl_over_none_at_the_third_harmonic():
    side = {"none": 1.0, "coulomb": 1.2, "ehl": 1.6}
    up = series(lambda m, s: lines_of(side=(s, s, s * side[m])))
    r = C.ehl_raises_3rd_harmonic_sidebands(up)
    assert r.holds and r.measure == pytest.approx(1.6)
    side["ehl"] = 1.5                                     # "by more than 50 %": not at 50 %
    assert not C.ehl_raises_3rd_harmonic_sidebands(
        series(lambda m, s: lines_of(side=(s, s, s * side[m])))).holds
    # lower and upper apart: the smaller decides, and names its side
    mixed = series(lambda m, s: np.array([[s, 1, s], [s, 1, s],
                                          [s * (2.0 if m == "ehl" else 1), 1,
                                           s * (1.2 if m == "ehl" else 1)]]))
    r = C.ehl_raises_3rd_harmonic_sidebands(mixed)
    assert not r.holds and r.measure == pytest.approx(1.2) and r.where.endswith("3f_m+f_r")


def test_friction_raises_mesh_harmonics_every_harmonic():
    gain = {"none": 1.0, "coulomb": 1.01, "ehl": 1.02}
    r = C.friction_raises_mesh_harmonics(series(lambda m, s: lines_of(
        mesh=(gain[m], 0.5 * gain[m], 0.1 * gain[m]))))
    assert r.holds and r.measure == pytest.approx(1.01)
    # the paper's study: the 1st harmonic with Coulomb 0.1 % below friction-free
    low = series(lambda m, s: lines_of(mesh=(0.999 if m == "coulomb" else 1.0,
                                             0.5 * gain[m], 0.1 * gain[m])))
    r = C.friction_raises_mesh_harmonics(low)
    assert not r.holds and r.measure == pytest.approx(0.999)
    assert r.where.startswith("coulomb") and r.where.endswith("1f_m")
    assert r.detail["min_ratio_per_harmonic"][1:] == pytest.approx([1.01, 1.01])


def test_a_measure_rounded_onto_its_bound_gets_more_digits():
    mesh = next(c for c in C.CLAIMS if c.name == "friction_raises_mesh_harmonics")
    assert C.fmt_measure(mesh, 0.99998) == "0.999980"       # not "1.0000", which holds
    assert C.fmt_measure(mesh, 1.00002) == "1.000020"
    assert C.fmt_measure(mesh, 0.9791) == "0.9791"
    ehl = next(c for c in C.CLAIMS if c.name == "ehl_raises_3rd_harmonic_sidebands")
    assert C.fmt_measure(ehl, 1.498) == "1.498000" and C.fmt_measure(ehl, 2.37) == "2.37"


def test_severity_cells_evaluate_each_claim_on_its_part_of_the_series():
    cell = S.Cell("severity", 0.3, "30%", {(m, s): f"{m}{s}" for m in FRICTION_MODELS
                                          for s in S.SEVERITY_STEPS}, prev=0.2)
    assert {k[1] for k in cell.subset("sidebands_only_with_fault")} == {0.0, 0.3}
    assert {k[1] for k in cell.subset("sidebands_rise_with_severity")} == {0.2, 0.3}
    assert {k[1] for k in cell.subset("ehl_raises_3rd_harmonic_sidebands")} == {0.3}
    assert {k[1] for k in cell.subset("friction_raises_mesh_harmonics")} == {0.3}
    other = S.Cell("speed_rpm", 3000.0, "3000", cell.series)
    assert other.subset("friction_raises_mesh_harmonics") == cell.series


def test_line_change_flags_above_one_percent_and_skips_what_is_not_a_line():
    fine = np.zeros((6, 3, 3))
    fine[1] = lines_of(side=(0.01, 0.005, 0.001))
    coarse = fine.copy()
    coarse[1, 0, 1] *= 1.005                                 # mesh line: 0.5 %
    assert S.line_change(coarse, fine, faulty=True)["flagged"] is False
    coarse[1, 2, 2] *= 1.02                                  # a sideband: 2 %
    r = S.line_change(coarse, fine, faulty=True)
    assert r["flagged"] and r["max_change_sidebands"] == pytest.approx(0.02)
    assert r["worst_sidebands"] == "pinion_y 3f_m+f_r" and r["worst_mesh"] == "pinion_y 1f_m"
    # healthy: its sidebands are round-off, not lines
    assert not S.line_change(coarse, fine, faulty=False)["flagged"]
    coarse[0, 0, 0] = 1.0                                    # x without friction: exact zeros
    assert S.line_change(coarse, fine, faulty=True)["max_change"] == pytest.approx(0.02)


# --- the plan ---------------------------------------------------------------------------

def test_full_plan_sweeps_what_the_issue_asks(cfg):
    p = S.plan_sweeps(cfg)
    assert pytest.approx([i / 10 for i in range(11)]) == S.SEVERITY_STEPS
    cases = p.cases.values()
    for shape in BREAKAGE_SHAPES:
        for m in FRICTION_MODELS:
            got = sorted(c.severity for c in cases if c.friction_model == m and c.severity > 0
                         and c.breakage_shape == shape and c.substeps == 4
                         and c.speed_rpm == 1500 and c.load_torque_nm == 20
                         and c.viscosity_mpas == 50 and c.bearing_stiffness_n_per_m == 1e8)
            assert got == pytest.approx(S.SEVERITY_STEPS[1:])
    # one column per swept value: 10 severities, 4 shapes, 4 + 5 + 4 + 3 values
    assert len(p.cells) == 10 + 4 + 4 + 5 + 4 + 3
    assert [c.value for c in p.cells if c.parameter == "bearing_stiffness_n_per_m"] == \
        [1e8, 2e8, 5e8, 1e9]
    assert sum(c.default for c in p.cells) == 5       # one default value per parameter
    # the shared cases run once: severity 0 of every shape is one case per model
    assert len({c.key for c in cases}) == len(p.cases)
    assert sum(c.severity == 0 and c.substeps == 4 and c.speed_rpm == 1500
               and c.bearing_stiffness_n_per_m == 1e8 and c.load_torque_nm == 20
               and c.viscosity_mpas == 50 for c in cases) == 3
    # convergence: the nine cases at 1e9 N/m and at 3000 rpm, step halved
    assert len(p.convergence) == 18
    for coarse, fine in p.convergence:
        a, b = p.cases[coarse], p.cases[fine]
        assert (a.substeps, b.substeps) == (4, 8) and replace(a, substeps=8) == b
        assert a.bearing_stiffness_n_per_m == 1e9 or a.speed_rpm == 3000


def test_convergence_check_flags_a_case_integrated_too_coarsely(cfg):
    # one RK4 step per sample (and so no anti-alias filter: nothing to filter) at the
    # stiffest bearings is far from converged; four steps at the default point are not
    base = S.Case("ehl", 1.0, "entering", 20.0, 50.0, 1500.0, 1e9, 1)
    pairs = {"coarse": (base, replace(base, substeps=2)),
             "default": (replace(base, bearing_stiffness_n_per_m=1e8, substeps=4),
                         replace(base, bearing_stiffness_n_per_m=1e8, substeps=8))}
    out = {}
    for name, (a, b) in pairs.items():
        m = {c.key: S.run_sweep_case(c, cfg, S.QUICK_SETTLE_S, S.QUICK_RECORD_TURNS)
             for c in (a, b)}
        (row,) = S.convergence_rows({a.key: a, b.key: b}, [(a.key, b.key)], m)
        out[name] = row
    assert out["coarse"]["flagged"] and out["coarse"]["max_change"] > 0.1
    assert not out["default"]["flagged"] and out["default"]["max_change"] < S.CONVERGENCE_LIMIT


def test_study_options_need_sweeps(tmp_path, capsys):
    from gear_sim_ros.cli import main
    assert main(["study", "--quick", "--out", str(tmp_path / "o")]) == 2
    assert "--quick = True" in capsys.readouterr().err
    assert main(["study", "--sweeps", "--workers", "-1", "--out", str(tmp_path / "o")]) == 2
    assert "--workers = -1" in capsys.readouterr().err
    assert main(["study", "--sweeps", "--channel", "gear_x", "--out", str(tmp_path / "o")]) == 2
    assert "--channel = 'gear_x'" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


# --- the quick sweeps end to end ----------------------------------------------------------

@pytest.fixture(scope="module")
def quick(tmp_path_factory, cfg):
    out = tmp_path_factory.mktemp("sweeps")
    messages = []
    summary = R.run_sweeps(out, cfg, quick=True, workers=0, progress=messages.append)
    return out, summary, messages


@pytest.mark.system
def test_quick_sweeps_write_every_file_and_one_row_per_claim_and_value(quick):
    out, summary, messages = quick
    for name in ("claim_map.png", "claim_map_by_shape.png", "sweep_severity.png",
                 "sweep_parameters_sidebands.png", "sweep_parameters_mesh.png"):
        assert (out / name).stat().st_size > 10000, name
    plan = S.plan_sweeps(quick=True)
    n = len(plan.cases)
    assert sum(m.startswith("[") for m in messages) == n          # a line per case
    assert summary["run"]["cases"] == n and not summary["failed"]
    rows = list(csv.DictReader((out / "sweep_cases.csv").read_text().splitlines()))
    assert len(rows) == n * 6 * 3
    assert {r["breakage_shape"] for r in rows} == set(BREAKAGE_SHAPES)
    claims = list(csv.DictReader((out / "claim_map.csv").read_text().splitlines()))
    assert len(claims) == len(C.CLAIMS) * len(plan.cells)
    assert {(r["claim"], r["parameter"], r["label"]) for r in claims} == \
        {(c.name, cell.parameter, cell.label) for c in C.CLAIMS for cell in plan.cells}
    assert {r["holds"] for r in claims} <= {"True", "False"}
    md = (out / "claim_map.md").read_text().splitlines()
    assert len(md) == 2 + len(plan.cells) and all(c.text in md[0] for c in C.CLAIMS)
    conv = list(csv.DictReader((out / "convergence.csv").read_text().splitlines()))
    assert len(conv) == 18 and {r["fine_substeps"] for r in conv} == {"8"}
    # the claims at both extremes judged again on the cases with the step halved
    verdicts = summary["convergence_verdicts"]
    assert {(v["parameter"], v["claim"]) for v in verdicts} == \
        {(p, c) for p in ("bearing_stiffness_n_per_m", "speed_rpm") for c in C.CLAIM_NAMES}
    assert all(isinstance(v["holds_step_halved"], bool) for v in verdicts)
    data = json.loads((out / "sweeps.json").read_text())
    assert set(data["claims"]) == set(C.CLAIM_NAMES)
    assert set(data["hertz_pressure_gpa_by_load_nm"]) == {"20", "100"}
    lo, hi = data["hertz_pressure_gpa_by_load_nm"]["20"]
    assert 0.2 < lo < hi < 0.35                                  # the README's 0.27-0.29
    assert len(data["cases"]) == n
    by_shape = list(csv.DictReader((out / "claim_map_by_shape.csv").read_text().splitlines()))
    assert len(by_shape) == len(C.CLAIMS) * len(BREAKAGE_SHAPES) * 2   # 50 and 100 %


@pytest.mark.system
def test_quick_sweeps_agree_with_the_plain_studys_conclusions(quick):
    # the default operating point's 3 x 3, judged by the study's own conclusions():
    # the sweeps' tests are the study's, on the same numbers
    from gear_sim_ros.apps.study import conclusions
    out, summary, _ = quick
    cell = next(c for c in S.plan_sweeps(quick=True).cells
                if c.parameter == "breakage_shape" and c.default)
    ch = 1                                                        # pinion_y
    results = [SimpleNamespace(friction_model=m, severity=s,
                               lines=np.asarray(summary["cases"][key]["lines"]),
                               sideband_energy=np.zeros((6, 3)))
               for (m, s), key in cell.series.items()]
    study = conclusions(results, ch)
    ours = {r["claim"]: r["holds"] for r in summary["claim_map"]
            if r["parameter"] == "breakage_shape" and r["default_point"]}
    assert ours["sidebands_rise_with_severity"] == \
        study["first_sidebands_rise_with_severity"]["holds"]
    assert ours["ehl_raises_3rd_harmonic_sidebands"] == \
        study["ehl_raises_3rd_harmonic_sidebands_over_50pct"]["holds"]
    assert ours["friction_raises_mesh_harmonics"] == \
        study["friction_raises_mesh_harmonics"]["holds"]


def test_a_cell_with_contact_loss_or_an_unconverged_case_is_flagged():
    ok = series(lambda m, s: lines_of(side=(1e-9,) * 3 if s == 0 else (s * 1e-2,) * 3))
    keys = {k: f"{k[0]}/{k[1]}" for k in ok}
    metrics = {keys[k]: {"lines": np.tile(v, (6, 1, 1)).tolist(), "contact_loss_samples": 0}
               for k, v in ok.items()}
    metrics[keys[("ehl", 1.0)]]["contact_loss_samples"] = 7
    cell = S.Cell("load_torque_nm", 5.0, "5", keys)
    rows = S.evaluate_cell(cell, metrics, ch=1, flagged={keys[("none", 0.5)]: 0.03})
    assert [r["claim"] for r in rows] == list(C.CLAIM_NAMES)
    assert all(r["contact_loss_samples"] == 7 and r["convergence_change"] == 0.03
               for r in rows)
    assert rows[0]["holds"] is True and json.loads(rows[0]["detail"])["presence"] == C.PRESENCE
    md = R.claim_table_markdown(rows, {"5": (0.14, 0.15)})
    assert "contact loss (7 samples)" in md and "3.00% > 1 %" in md and "P_h 0.14-0.15" in md
    # a case that failed: its cells say so, they are not judged
    del metrics[keys[("none", 0.0)]]
    rows = S.evaluate_cell(cell, metrics, ch=1)
    assert rows[0]["holds"] is None and rows[0]["failed_cases"] == 1
