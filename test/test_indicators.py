import math

import numpy as np
import pytest

from gear_sim_ros.analysis.indicators import (
    MIN_SIDEBAND_BINS,
    GearSpec,
    IndicatorEngine,
    NA4History,
    kurtosis,
    minimum_window,
    normalised_moment,
    synchronous_window,
    tsa,
    tsa_metrics,
)
from gear_sim_ros.analysis.spectrum import (
    amplitude_spectrum,
    interpolated_peak,
    welch_amplitude_spectrum,
)

FS = 51200.0
GEAR = GearSpec(58, 47)


@pytest.mark.parametrize("win", ["hann", "rect", "flattop"])
@pytest.mark.parametrize("offset_bins", [0.0, 0.25, 0.5])
def test_interpolated_peak_reads_a_tone_between_bins(win, offset_bins):
    n = 8192
    f0 = (300 + offset_bins) * FS / n
    t = np.arange(n) / FS
    _, amp = amplitude_spectrum(2.5 * np.sin(2 * np.pi * f0 * t + 0.4), FS, win)
    f, a = interpolated_peak(np.fft.rfftfreq(n, 1 / FS), amp, f0, win)
    tol = 2e-3 if win != "flattop" else 2e-3
    assert a == pytest.approx(2.5, rel=tol)
    if win != "flattop":
        assert f == pytest.approx(f0, abs=0.01 * FS / n)


@pytest.mark.parametrize("f_offset", [0.0, 0.37, 0.5])
@pytest.mark.parametrize("m", [0.1, 0.5])
def test_am_tone_sidebands_are_a_m_over_2(f_offset, m):
    # window at the documented minimum: 10 bins between line and sideband
    fr = 25.0
    window_s = minimum_window(fr)
    n = int(round(window_s * FS))
    fm = 1450.0 + f_offset * FS / n          # on a bin, or between two
    t = np.arange(n) / FS
    A = 1.7
    x = A * (1 + m * np.cos(2 * np.pi * fr * t)) * np.cos(2 * np.pi * fm * t + 0.3)
    eng = IndicatorEngine(GEAR, n_harmonics=1, n_sidebands=1)
    r = eng.compute(x, FS, fm / 58)
    assert r["mesh_1"][0] == pytest.approx(A, rel=5e-3)
    assert r["lsb_1_1"][0] == pytest.approx(A * m / 2, rel=5e-3)
    assert r["usb_1_1"][0] == pytest.approx(A * m / 2, rel=5e-3)
    assert r["si_1"][0] == pytest.approx(A * m / 2, rel=5e-3)


def test_window_too_short_is_rejected_with_its_minimum():
    eng = IndicatorEngine(GEAR)
    with pytest.raises(ValueError, match=r"needs at least 0\.400 s"):
        eng.compute(np.zeros((1, int(0.3 * FS))), FS, 25.0)
    assert pytest.approx(0.4) == MIN_SIDEBAND_BINS / 25.0


def test_gaussian_noise_moments():
    rng = np.random.default_rng(3)
    n = 1 << 16
    avg = rng.standard_normal(n)[None, :]           # a long "TSA" of white noise
    m = tsa_metrics(avg, 58, history=NA4History())
    # 4-sigma of the estimators at this length: 0.15, 1.6, 22
    assert m["fm4"][0] == pytest.approx(3.0, abs=0.15)
    assert m["m6a"][0] == pytest.approx(15.0, abs=1.6)
    assert m["m8a"][0] == pytest.approx(105.0, abs=22)
    assert m["na4"][0] == pytest.approx(3.0, abs=0.15)   # first record: its own variance


def test_pure_sine_kurtosis_and_crest_factor():
    t = np.arange(51200) / FS
    x = np.sin(2 * np.pi * 1450 * t)
    assert kurtosis(x) == pytest.approx(1.5, rel=1e-3)
    r = IndicatorEngine(GEAR).compute(x, FS, 25.0)
    assert r["crest_factor"][0] == pytest.approx(math.sqrt(2), rel=1e-3)
    assert r["rms"][0] == pytest.approx(1 / math.sqrt(2), rel=1e-4)
    with pytest.raises(ValueError):
        normalised_moment(x, 3)


def test_tsa_recovers_a_shaft_locked_signal_and_averages_noise_away():
    fr, revs = 25.0, 40
    n = int(revs * FS / fr)
    t = np.arange(n) / FS
    angle = (2 * np.pi * fr * t) % (2 * np.pi)
    clean = np.sin(58 * 2 * np.pi * fr * t) + 0.3 * np.cos(3 * 2 * np.pi * fr * t)
    noise = np.random.default_rng(0).standard_normal(n)
    avg, k = tsa(clean + noise, angle, 2048)
    grid = np.arange(2048) / 2048 * 2 * np.pi
    expected = np.sin(58 * grid) + 0.3 * np.cos(3 * grid)
    assert k == revs - 1 or k == revs
    # noise RMS falls as 1/sqrt(revolutions)
    assert np.std(avg - expected) == pytest.approx(1 / math.sqrt(k), rel=0.15)


def test_na4_keeps_its_history():
    rng = np.random.default_rng(1)
    h = NA4History()
    base = [tsa_metrics(rng.standard_normal((1, 4096)), 58, history=h)["na4"][0]
            for _ in range(5)]
    assert np.allclose(base, 3.0, atol=0.4)
    # a record with twice the amplitude: 4th moment 3 * 2^4, normalised by the
    # squared mean variance of all six records (5 x 1 and 1 x 4): NA4 rises
    # instead of adapting (a fresh history would give 3 again)
    loud = tsa_metrics(2 * rng.standard_normal((1, 4096)), 58, history=h)["na4"][0]
    assert loud == pytest.approx(3 * 2 ** 4 / ((5 + 4) / 6) ** 2, rel=0.2)


def test_welch_keeps_tone_amplitude_and_smooths_noise():
    rng = np.random.default_rng(2)
    t = np.arange(1 << 16) / FS
    x = 0.8 * np.sin(2 * np.pi * 1000 * t) + rng.standard_normal(t.size)
    f, a = welch_amplitude_spectrum(x, FS, 8192, 0.5, "flattop")
    _, peak = interpolated_peak(f, a, 1000.0, "flattop")
    assert peak == pytest.approx(0.8, rel=0.03)


def test_synchronous_window_holds_whole_turns_of_both_shafts():
    n = synchronous_window(FS, 25.0, 58, 47, at_least=0.4)
    assert n == 96256                              # 47 pinion turns = 58 gear turns
    assert synchronous_window(FS, 24.9, 58, 47, 0.4) is None


def test_indicators_rise_from_healthy_to_broken_on_the_simulator(cfg):
    from gear_sim_ros.physics.simulator import GearboxSimulator
    out = {}
    for sev in (0.0, 1.0):
        sim = GearboxSimulator(cfg.params, cfg.condition.with_(severity=sev, sensor_noise=0.3))
        sim.advance(int(0.25 * FS))
        b = sim.advance(int(FS))
        eng = IndicatorEngine(GEAR)
        out[sev] = eng.compute(b.acc.T, FS, 25.0, b.column("pinion_angle"))
    y = 1                                          # pinion_y
    for name in ("ser_1", "ser_2", "si_2", "fm4", "fm0", "energy_ratio", "kurtosis",
                 "crest_factor"):
        assert out[1.0][name][y] > 1.3 * out[0.0][name][y], name


@pytest.mark.parametrize("win", ["hann", "rect", "flattop"])
@pytest.mark.parametrize("synchronous", [False, True])
def test_fast_engine_equals_the_reference_formulation(win, synchronous):
    """The shortcuts (one rect rfft read through the window, compiled moments and
    TSA) give what the full windowed spectrum, interpolated peaks one at a time,
    np.unwrap and np.interp give, on a broken-tooth window with noise."""
    from gear_sim_ros.analysis.indicators import GearSpec, IndicatorEngine
    from gear_sim_ros.config import load_config
    from gear_sim_ros.physics.simulator import GearboxSimulator
    cfg = load_config()
    fs = cfg.params.sample_rate
    sim = GearboxSimulator(cfg.params, cfg.condition.with_(severity=0.5, sensor_noise=0.3))
    sim.advance(int(0.2 * fs))
    n = 96256 if synchronous else 51200        # 1.88 s: whole turns of both shafts
    b = sim.advance(n)
    x, angle = b.acc.T, b.column("pinion_angle")
    eng = IndicatorEngine(GearSpec(58, 47), n_harmonics=3, n_sidebands=6, window=win)
    for _ in range(2):                         # twice: the NA4 history too
        fast = eng.compute(x, fs, 25.0, angle, synchronous=synchronous)
        ref = eng.compute_reference(x, fs, 25.0, angle, synchronous=synchronous)
    assert set(fast) == set(ref)
    for k in ref:
        np.testing.assert_allclose(fast[k], ref[k], rtol=1e-9, atol=1e-12, err_msg=k)
