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
