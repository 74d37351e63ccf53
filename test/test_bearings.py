"""Rolling-element bearings: geometry, localized defects and their signature
(:mod:`gear_sim_ros.physics.bearings`).

Each test checks the model against a reference written here: the textbook defect
frequencies, a squared envelope spectrum computed with scipy, the jitter's statistics,
the healthy model bitwise, the lever rule.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import butter, hilbert, sosfiltfilt

from gear_sim_ros.errors import ParameterError
from gear_sim_ros.faults import fault_code, fault_type
from gear_sim_ros.physics.bearings import (
    BearingDefect,
    BearingDefects,
    BearingGeometry,
    DefectTrack,
    load_share,
)
from gear_sim_ros.physics.model import Condition
from gear_sim_ros.physics.simulator import GearboxSimulator
from gear_sim_ros.physics.stream import condition_columns

FS = 51200.0


def textbook(n: int, d: float, D: float, phi: float, fr: float) -> dict:
    """Harris's kinematic frequencies, outer race fixed, inner race at fr."""
    r = d / D * math.cos(phi)
    return {"ftf": fr / 2 * (1 - r), "bpfo": n * fr / 2 * (1 - r),
            "bpfi": n * fr / 2 * (1 + r), "bsf": D * fr / (2 * d) * (1 - r * r)}


def test_the_shipped_geometry_is_a_6205_and_its_frequencies_are_the_textbooks(cfg):
    g = cfg.params.bearing_geometry
    # the 6205 of the CWRU bearing data: 9 balls of 0.3126 in on a 1.537 in pitch circle
    assert g.elements == 9
    assert g.element_diameter == pytest.approx(0.3126 * 25.4e-3, abs=2e-6)
    assert g.pitch_diameter == pytest.approx(1.537 * 25.4e-3, abs=2e-6)
    for fr in (25.0, 25.0 * 58 / 47, 3.7):
        want = textbook(9, g.element_diameter, g.pitch_diameter, 0.0, fr)
        got = g.frequencies(fr)
        for k in want:
            assert got[k] == pytest.approx(want[k], rel=1e-12), k
    # a contact angle enters through d cos(phi)
    h = BearingGeometry(12, 10e-3, 60e-3, math.radians(25), 40e-3)
    want = textbook(12, 10e-3, 60e-3, math.radians(25), 10.0)
    assert h.frequencies(10.0)["bpfi"] == pytest.approx(want["bpfi"], rel=1e-12)
    # slip slows the cage: BPFO by (1 - s), BPFI = n (fr - FTF (1 - s))
    s = g.frequencies(25.0, 0.02)
    assert s["bpfo"] == pytest.approx(g.frequencies(25.0)["bpfo"] * 0.98, rel=1e-12)
    assert s["bpfi"] == pytest.approx(9 * (25.0 - g.frequencies(25.0)["ftf"] * 0.98), rel=1e-12)


def test_impossible_geometry_is_refused_with_the_allowed_range():
    with pytest.raises(ParameterError, match="model.bearing_element_diameter_mm"):
        BearingGeometry(9, 40e-3, 39e-3)
    with pytest.raises(ParameterError, match=r"model.bearing_bore_mm.*must be < 31.1"):
        BearingGeometry(9, 7.94e-3, 39.04e-3, 0.0, 35e-3)
    with pytest.raises(ParameterError, match=r"model.bearing_elements.*must be < 16"):
        BearingGeometry(16, 7.94e-3, 39.04e-3)


def test_the_lever_rule_shares_each_shaft_between_its_bearings():
    # bearings at 30 and 90 mm from the gear: the near one carries 3/4 of the load
    assert load_share("pinion_a", 0.03, 0.09) == pytest.approx(0.75)
    assert load_share("pinion_b", 0.03, 0.09) == pytest.approx(0.25)
    b = BearingDefects(BearingGeometry(), 1.0, 0.03, 0.09, {"pinion": 2e8, "gear": 1e8})
    # k_e = 4 k_share / n: the lumped stiffness is k_e n / 4 over a half load zone
    assert b.element_stiffness("pinion_a") == pytest.approx(4 * 2e8 * 0.75 / 9)
    assert b.element_stiffness("gear_b") == pytest.approx(4 * 1e8 * 0.25 / 9)


def test_the_jitter_has_zero_mean_and_the_asked_standard_deviation():
    g = BearingGeometry()
    t = DefectTrack(BearingDefect("outer_race", "pinion_a", 1e-3, 1e-4), g, 0.01, 0.0, 7,
                    0.0)
    turns = np.linspace(0.0, 2000.0, 1000)       # about 7000 events
    t.rows(turns[:2])
    t._extend(float(t.per_turn * turns[-1]))
    steps = np.diff(t.event_positions()[2:])
    n = steps.size
    assert n > 5000
    # mean within 4 standard errors of 1, standard deviation within 5 % of 0.01
    assert abs(steps.mean() - 1.0) < 4 * 0.01 / math.sqrt(n)
    assert steps.std(ddof=1) == pytest.approx(0.01, rel=0.05)
    # successive intervals are independent
    assert abs(np.corrcoef(steps[:-1], steps[1:])[0, 1]) < 4 / math.sqrt(n)
    # seeded: the same seed, the same events; another seed, others
    u = DefectTrack(BearingDefect("outer_race", "pinion_a", 1e-3, 1e-4), g, 0.01, 0.0, 7,
                    0.0)
    u._extend(float(t.per_turn * turns[-1]))
    assert np.array_equal(u.event_positions()[:n], t.event_positions()[:n])


def _run(cfg, seconds: float = 2.0, **cond) -> np.ndarray:
    sim = GearboxSimulator(cfg.params, Condition(**cond), fast_path=False)
    return sim.advance(int(seconds * FS)).acc


def squared_envelope_spectrum(x: np.ndarray, band: tuple[float, float]):
    """Band-pass (4th-order Butterworth, zero phase), |analytic signal|^2, its spectrum."""
    sos = butter(4, band, btype="band", fs=FS, output="sos")
    e = np.abs(hilbert(sosfiltfilt(sos, x))) ** 2
    e = e - e.mean()
    return np.fft.rfftfreq(e.size, 1 / FS), np.abs(np.fft.rfft(e)) / e.size


def _peak(f, S, at: float, half: float) -> tuple[float, float]:
    """The largest line within ``at`` +- ``half`` and its height against the median
    of the envelope spectrum from 5 Hz to 500 Hz."""
    m = (f > at - half) & (f < at + half)
    i = np.argmax(S[m])
    floor = np.median(S[(f > 5) & (f < 500)])
    return float(f[m][i]), float(S[m][i] / floor)


@pytest.mark.parametrize("slip", [0.0, 0.015])
def test_an_outer_race_defect_peaks_at_bpfo_and_its_harmonics(cfg, slip):
    fr = 25.0
    x = _run(cfg, 4.0, outer_race_width=0.5e-3, bearing_slip=slip)[:, 1]
    f, S = squared_envelope_spectrum(x, (5000.0, 15000.0))
    bpfo = cfg.params.bearing_geometry.frequencies(fr, slip)["bpfo"]
    nominal = cfg.params.bearing_geometry.frequencies(fr)["bpfo"]
    tol = max(f[1], nominal - bpfo)         # one bin, or the mean slip
    for k in (1, 2, 3):
        where, height = _peak(f, S, k * bpfo, 0.1 * bpfo)
        assert abs(where - k * bpfo) <= k * tol + f[1], (k, where, k * bpfo)
        assert height > 10, (k, height)


def test_an_inner_race_defect_is_modulated_by_the_load_zone_at_the_shaft_rate(cfg):
    fr = 25.0
    x = _run(cfg, 4.0, inner_race_width=0.5e-3)[:, 1]
    f, S = squared_envelope_spectrum(x, (5000.0, 15000.0))
    bpfi = cfg.params.bearing_geometry.frequencies(fr)["bpfi"]
    for at in (fr, bpfi - fr, bpfi, bpfi + fr):
        where, height = _peak(f, S, at, 3.0)
        assert abs(where - at) <= 2 * f[1], (at, where)
        assert height > 5, (at, height)


def test_an_element_defect_strikes_at_twice_bsf_modulated_at_the_cage_rate(cfg):
    g = cfg.params.bearing_geometry.frequencies(25.0)
    x = _run(cfg, 4.0, element_defect_width=0.5e-3)[:, 1]
    f, S = squared_envelope_spectrum(x, (5000.0, 15000.0))
    for at in (g["ftf"], 2 * g["bsf"]):
        where, height = _peak(f, S, at, 2.0)
        assert abs(where - at) <= 2 * f[1], (at, where)
        assert height > 5, (at, height)


def test_no_defect_size_is_the_healthy_model_bitwise(cfg):
    healthy = _run(cfg, 0.5)
    for kw in ({"outer_race_width": 0.0, "outer_race_depth": 3e-4},
               {"inner_race_width": 0.0, "inner_race_bearing": "gear_b"},
               {"element_defect_width": 0.0, "bearing_jitter": 0.05}):
        assert np.array_equal(_run(cfg, 0.5, **kw), healthy), kw


def test_a_defect_opposite_the_load_zone_is_never_pressed(cfg):
    """An outer-race defect 180 deg from the load zone's centre meets unloaded elements
    only: the model is bitwise the healthy one; at the centre it is not."""
    healthy = _run(cfg, 0.5)
    away = _run(cfg, 0.5, outer_race_width=1e-3, outer_race_angle=math.pi)
    assert np.array_equal(away, healthy)
    at = _run(cfg, 0.5, outer_race_width=1e-3)
    assert not np.allclose(at, healthy)


def test_a_defect_on_the_gear_shaft_moves_the_gear_first(cfg):
    healthy = _run(cfg, 0.5)
    x = _run(cfg, 0.5, outer_race_width=1e-3, outer_race_bearing="gear_a") - healthy
    # columns: pinion x, y, z, gear x, y, z
    assert np.abs(x[:, 4]).max() > 2 * np.abs(x[:, 1]).max()


def test_blocks_of_any_size_join_into_one_run(cfg):
    kw = dict(outer_race_width=0.7e-3, inner_race_width=0.3e-3, element_defect_width=0.4e-3,
              bearing_slip=0.01)
    one = GearboxSimulator(cfg.params, Condition(**kw), fast_path=True)
    assert one.path_reason.startswith("a bearing defect")
    whole = one.advance(9000).acc
    parts = GearboxSimulator(cfg.params, Condition(**kw))
    pieces = [parts.advance(n).acc for n in (1, 2047, 2049, 4903)]
    assert np.array_equal(np.concatenate(pieces), whole)


def test_a_defect_wider_than_half_the_element_pitch_is_refused(cfg):
    g = cfg.params.bearing_geometry
    # half an element pitch on the outer race's contact circle, in mm
    half = math.pi * (g.pitch_diameter + g.element_diameter) * 1e3 / g.elements / 2
    sim = GearboxSimulator(cfg.params, Condition())
    with pytest.raises(ParameterError, match=rf"outer_race_width_mm = 8.3 .*must be <= "
                                             rf"{math.floor(half * 100) / 100:g}"):
        sim.set_condition(outer_race_width=8.3e-3)
    assert sim.condition.outer_race_width == 0.0        # nothing changed
    sim.set_condition(outer_race_width=8.1e-3)
    with pytest.raises(ParameterError, match="inner_race_bearing"):
        Condition.from_engineering(inner_race_bearing="motor")


def test_the_catalogue_and_the_ground_truth_carry_the_defects(cfg):
    cond = Condition(outer_race_width=0.5e-3, element_defect_width=0.2e-3,
                     element_defect_bearing="gear_b", bearing_slip=0.01, severity=0.2)
    d = cond.describe()
    assert fault_type(d) == "breakage+outer_race+rolling_element"
    assert fault_code(d) == 1 + 16 + 64
    cols = condition_columns(cond, 0, FS, 0.0, (58, 47), bearing=cfg.params.bearing_geometry)
    g = cfg.params.bearing_geometry
    assert cols["outer_race_hz"][0] == pytest.approx(g.frequencies(25.0, 0.01)["bpfo"])
    assert cols["element_defect_hz"][0] == pytest.approx(
        g.frequencies(25.0 * 58 / 47, 0.01)["bsf"])
    assert math.isnan(cols["inner_race_hz"][0])
    assert cols["element_defect_bearing"][0] == 3


def test_a_change_of_slip_keeps_the_events_and_the_cage_continuous():
    g = BearingGeometry()
    d = BearingDefect("rolling_element", "pinion_a", 0.4e-3, 1e-4)
    t = DefectTrack(d, g, 0.0, 0.0, 3, 0.0)
    before = t.rows(np.array([9.999, 10.0]))
    p_before = t.per_turn * 10.0 + t.offset
    t.retune(d, 0.02, 10.0)
    after = t.rows(np.array([10.0, 10.001]))
    assert t.per_turn * 10.0 + t.offset == pytest.approx(p_before, abs=1e-9)
    # the element's direction at 10 turns is the same before and after the change
    np.testing.assert_allclose(after[0, :2], before[1, :2], atol=1e-12)
