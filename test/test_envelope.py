"""Envelope analysis (:mod:`gear_sim_ros.analysis.envelope`) against closed forms and
synthetic signals of known content, and the envelope indicators of the engine."""

from __future__ import annotations

import numpy as np
import pytest

from gear_sim_ros.analysis.envelope import (
    defect_indicators,
    kurtogram,
    squared_envelope_spectrum,
)
from gear_sim_ros.analysis.errors import AnalysisError
from gear_sim_ros.analysis.indicators import ENVELOPE_INDICATORS, GearSpec, IndicatorEngine
from gear_sim_ros.physics.model import Condition
from gear_sim_ros.physics.simulator import GearboxSimulator

FS = 51200.0


def test_the_squared_envelope_of_an_am_tone_is_its_closed_form():
    """x = (1 + m cos(2 pi fa t)) cos(2 pi fc t): the squared envelope is
    1 + m^2/2 + 2 m cos(2 pi fa t) + (m^2/2) cos(4 pi fa t)."""
    n = 51200
    t = np.arange(n) / FS
    m, fa, fc = 0.4, 90.0, 6000.0
    x = (1 + m * np.cos(2 * np.pi * fa * t)) * np.cos(2 * np.pi * fc * t)
    f, S = squared_envelope_spectrum(x, FS, (5000.0, 7000.0))
    assert S[np.argmin(abs(f - fa))] == pytest.approx(2 * m, rel=1e-6)
    assert S[np.argmin(abs(f - 2 * fa))] == pytest.approx(m * m / 2, rel=1e-6)
    others = np.ones(f.size, bool)
    others[[0, np.argmin(abs(f - fa)), np.argmin(abs(f - 2 * fa))]] = False
    assert S[others].max() < 1e-9
    # a band that misses the carrier holds nothing
    _, S2 = squared_envelope_spectrum(x, FS, (8000.0, 9000.0))
    assert S2.max() < 1e-9


def test_a_bad_band_is_refused_with_the_allowed_range():
    with pytest.raises(AnalysisError, match=r"band = \(5000, 30000\) Hz.*<= 25600"):
        squared_envelope_spectrum(np.zeros(1024), FS, (5000.0, 30000.0))


def _impacts(resonance: float, rate: float, seconds: float = 1.0, seed: int = 0,
             noise: float = 1.0) -> np.ndarray:
    """White noise plus decaying rings at ``resonance`` Hz (2 % damping), ``rate`` per s."""
    rng = np.random.default_rng(seed)
    n = int(seconds * FS)
    x = noise * rng.standard_normal(n)
    t = np.arange(int(0.01 * FS)) / FS
    w = 2 * np.pi * resonance
    ring = 8.0 * np.exp(-0.02 * w * t) * np.sin(w * t)
    for k in np.arange(0.005, seconds - 0.01, 1.0 / rate):
        i = int(k * FS)
        x[i:i + ring.size] += ring
    return x


@pytest.mark.parametrize("resonance", [3500.0, 7000.0, 12500.0])
def test_the_kurtogram_finds_the_band_where_impacts_ring(resonance):
    b = kurtogram(_impacts(resonance, 90.0), FS, low_hz=1000.0)
    assert b.low <= resonance <= b.high, b
    assert b.kurtosis > 1.0
    # white noise alone: no band stands out (the SK of a Gaussian is 0)
    rng = np.random.default_rng(1)
    assert kurtogram(rng.standard_normal(51200), FS).kurtosis < 0.5


def test_defect_indicators_stand_out_at_their_lines_only():
    x = _impacts(7000.0, 90.0, seconds=2.0)
    f, S = squared_envelope_spectrum(x, FS, (6000.0, 8000.0))
    ind = defect_indicators(f, S, {"bpfo": 90.0, "other": 61.7}, 25.0, sidebands=())
    assert ind["bpfo"] > 10
    assert ind["other"] < 3


def test_the_engine_gives_envelope_indicators_with_the_bearings_orders(cfg):
    g = cfg.params.bearing_geometry.orders()
    orders = (g["ftf"], g["bpfo"], g["bpfi"], g["bsf"])
    eng = IndicatorEngine(GearSpec(58, 47, orders))
    assert set(ENVELOPE_INDICATORS) <= set(eng.names())
    assert not set(ENVELOPE_INDICATORS) & set(IndicatorEngine(GearSpec(58, 47)).names())
    out = {}
    for name, kw in (("healthy", {}), ("outer", {"outer_race_width": 0.5e-3})):
        sim = GearboxSimulator(cfg.params, Condition(sensor_noise=1.0, **kw))
        b = sim.advance(int(FS))
        out[name] = eng.compute(b.acc.T, FS, 25.0)
    y = 1            # pinion_y
    assert out["outer"]["bpfo_pinion"][y] > 12          # the diagnostics' ERROR level
    assert out["healthy"]["bpfo_pinion"][y] < 6          # below its WARN level
    assert out["outer"]["bpfo_pinion"][y] > 3 * out["outer"]["bpfi_pinion"][y]
    assert out["outer"]["sk"][y] > 3 * out["healthy"]["sk"][y]


def test_the_synchronous_part_is_what_the_tsa_averaged():
    """A signal periodic in the angle (the mesh's 58th order and the 3rd) is its own
    synchronous part, to the TSA grid's linear interpolation."""
    from gear_sim_ros.analysis.indicators import synchronous_part
    from gear_sim_ros.analysis.kernels import tsa_resample
    n = 51200
    angle = np.mod(2 * np.pi * 25.0 * np.arange(n) / FS + 0.3, 2 * np.pi)
    x = np.stack([np.sin(58 * angle), np.cos(3 * angle) + 0.5])
    avg, revs = tsa_resample(x, angle, 2048)
    assert revs == 24
    rest = x - synchronous_part(avg, angle)
    # two linear interpolations (the samples onto the TSA's grid, the grid back onto the
    # samples), each off by at most (2 pi 58 / 2048)^2 / 8 of the 58th order here (both
    # grids 2048 points a turn)
    one = (2 * np.pi * 58 / 2048) ** 2 / 8
    assert np.abs(rest[0]).max() < 2 * one
    assert np.abs(rest[0]).max() > 0.5 * one        # the bound is not loose
    assert np.abs(rest[1]).max() < 1e-4


def test_a_healthy_gearbox_without_noise_stays_below_the_warn_level(cfg):
    """Noise-free, the healthy gears' envelope is a comb of gear lines; with the
    pinion-synchronous part taken off first, no channel reaches the diagnostics' WARN
    level (6) on any bearing indicator; without it, some do."""
    g = cfg.params.bearing_geometry.orders()
    eng = IndicatorEngine(GearSpec(58, 47, (g["ftf"], g["bpfo"], g["bpfi"], g["bsf"])))
    sim = GearboxSimulator(cfg.params, Condition())
    sim.advance(int(3 * FS))                 # into the periodic steady state
    b = sim.advance(int(FS))
    v = eng.compute(b.acc.T, FS, 25.0, b.column("pinion_angle"))
    names = [f"{k}_{s}" for k in ("bpfo", "bpfi", "bsf") for s in ("pinion", "gear")]
    assert max(float(v[k].max()) for k in names) < 6, {k: v[k] for k in names}
    raw = eng.compute(b.acc.T, FS, 25.0)
    assert max(float(raw[k].max()) for k in names) >= 6


def test_a_given_envelope_band_replaces_the_kurtogram(cfg):
    """``IndicatorEngine.envelope_band`` set: every channel's envelope is taken there (its
    centre reported), and no kurtosis is claimed for a band nobody measured."""
    eng = IndicatorEngine(GearSpec(58, 47, cfg.params.bearing_geometry.order_tuple()))
    eng.envelope_band = (3000.0, 6000.0)
    sim = GearboxSimulator(cfg.params, Condition(sensor_noise=1.0, outer_race_width=0.5e-3))
    b = sim.advance(int(FS))
    v = eng.compute(b.acc.T, FS, 25.0)
    assert np.all(v["envelope_hz"] == 4500.0)
    assert np.all(np.isnan(v["sk"]))
    assert v["bpfo_pinion"][1] > 12
