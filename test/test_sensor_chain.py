"""The sensor chain: housing path, accelerometer, DAQ and tachometer.

Every reference is written here from the definitions: the housing's modal sum
phi_j phi_i (-w^2) / (w_m^2 - w^2 + 2 i zeta w_m w) evaluated in the test, the
seismic sensor's resonance w_r^2 / (s^2 + (w_r / Q) s + w_r^2) with its half-power
bandwidth, the anti-alias filter's attenuation from its own taps (numpy's FFT),
the ADC's step 2 range / 2^bits, the tacho edges from the shaft's exact angle, and
the noise floor's density from Welch's estimate (scipy).
"""

import math

import numpy as np
import pytest
from scipy.signal import welch

from gear_sim_ros.errors import ParameterError
from gear_sim_ros.physics import kernel as K
from gear_sim_ros.physics.sensors import (
    Accelerometer,
    Background,
    Daq,
    ElectricalTones,
    G,
    Housing,
    HousingMode,
    SensorChain,
    SensorChainParams,
    Tacho,
)
from gear_sim_ros.physics.simulator import GearboxSimulator

FS, SS = 51200.0, 4
FSUB = FS * SS
TAPS = K.antialias_taps(SS, 8)


def _chain(**kw):
    return SensorChain(SensorChainParams(**kw), FS, SS, TAPS)


def _tone_phasor(x, f, fs):
    """Complex amplitude of the tone f in x (whole periods of x assumed)."""
    t = np.arange(x.shape[0]) / fs
    return 2 * np.mean(x * np.exp(-2j * np.pi * f * t))


@pytest.mark.parametrize("f_hz", [700.0, 1710.0, 5000.0])
def test_housing_response_is_the_modal_sum(f_hz):
    """A sinusoidal force on each bearing in turn gives at every channel the modal sum
    (amplitude and phase) at three frequencies: below, at and above the modes."""
    h = SensorChainParams().housing
    n = int(FSUB * 0.4)                       # 0.4 s: whole periods of each tone
    t = np.arange(n) / FSUB
    settle = int(FSUB * 0.2)                  # 2 % damping at 1.7 kHz: e^-43 by then
    for i in range(6):
        chain = _chain()
        forces = np.zeros((n, 6))
        forces[:, i] = 100.0 * np.sin(2 * np.pi * f_hz * t)
        acc = chain.housing_acceleration(forces)
        got = np.array([_tone_phasor(acc[settle:, j], f_hz, FSUB)
                        * np.exp(-2j * np.pi * f_hz * settle / FSUB)
                        for j in range(acc.shape[1])]) / (100.0 / 1j)
        ref = np.zeros(len(h.channels), dtype=complex)
        w = 2 * np.pi * f_hz
        for m in h.modes:
            wm = 2 * np.pi * m.frequency_hz
            ref += np.array(m.at_sensors) * m.at_bearings[i] * (-w * w) / (
                wm * wm - w * w + 2j * m.damping * wm * w)
        assert np.allclose(got, ref, rtol=5e-3, atol=1e-4 * np.abs(ref).max()), (i, got, ref)
        assert np.allclose(h.accelerance(np.array([f_hz]))[0, :, i], ref, rtol=1e-12)


def test_the_sensor_resonance_lies_at_its_frequency_with_its_q():
    """The accelerometer's stage alone: the peak of its response at the mounted
    resonance (within 0.2 %) and the half-power bandwidth f_r / Q (within 3 %),
    measured on a swept set of tones through the discrete filter."""
    acc = Accelerometer(noise_ug_per_rthz=0.0, sensitivity_tolerance=0.0)
    f = np.linspace(23000, 27000, 801)
    n = 40000
    t = np.arange(n) / FSUB
    gains = []
    for fk in f[::8]:
        chain = _chain(accelerometer=acc)
        x = np.sin(2 * np.pi * fk * t)[:, None].repeat(3, axis=1)
        v = chain.sensor_voltage(x)[:, 0] / chain._v_per_ms2
        gains.append(abs(_tone_phasor(v[n // 2:], fk, FSUB)))
    gains = np.array(gains)
    fk = f[::8]
    peak = fk[np.argmax(gains)]
    assert abs(peak / 25000.0 - 1) < 2e-3
    # the half-power points, interpolated on the measured gains
    half = gains.max() / math.sqrt(2)
    above = np.flatnonzero(gains >= half)
    lo = np.interp(half, gains[above[0] - 1:above[0] + 1], fk[above[0] - 1:above[0] + 1])
    hi = np.interp(half, gains[above[-1]:above[-1] + 2][::-1],
                   fk[above[-1]:above[-1] + 2][::-1])
    assert abs(25000.0 / (hi - lo) / 30.0 - 1) < 0.03
    assert abs(gains.max() / 30.0 - 1) < 0.03           # the peak gain is Q


def test_a_tone_above_half_the_sample_rate_is_attenuated_as_the_filter_says():
    """A 40 kHz tone at the substep rate would fold to 11.2 kHz when sampled at
    51.2 kHz; through the DAQ it is there at most at the anti-alias filter's own
    attenuation at 40 kHz (from its taps), which the simulator states as -66 dB or
    less beyond 0.65 fs; point sampling would give it at full amplitude."""
    chain = _chain(daq=Daq(range_v=10.0, bits=24))
    n = 51200 * SS // 4
    t = np.arange(n) / FSUB
    x = np.sin(2 * np.pi * 40000.0 * t)
    out, clipped = chain.daq(x[:, None])
    alias = abs(_tone_phasor(out[200:, 0], 11200.0, FS))
    spectrum = np.abs(np.fft.rfft(TAPS, 1 << 16))
    fgrid = np.fft.rfftfreq(1 << 16, 1 / FSUB)
    stated = spectrum[np.argmin(np.abs(fgrid - 40000.0))]
    assert stated < 10 ** (-66 / 20)
    assert alias < 1.5 * stated + 2 * chain.params.daq.lsb_v
    assert abs(_tone_phasor(x[::SS][200:], 11200.0, FS)) > 0.99      # folded if not filtered
    assert clipped == 0


def test_adc_steps_and_clipping():
    """An 8-bit ADC on +-1 V: every output is a multiple of 2 / 256 V, and a ramp to
    +-1.5 V is held at the range, each output sample with a clipped substep counted."""
    daq = Daq(range_v=1.0, bits=8)
    chain = _chain(daq=daq, tacho=Tacho(level_v=0.5))
    n = 4096
    x = np.linspace(-1.5, 1.5, n * SS)[:, None]
    out, clipped = chain.daq(x)
    lsb = 2.0 / 256
    assert np.allclose(out / lsb, np.round(out / lsb), atol=1e-9)
    assert out.max() <= 1.0 - lsb + 1e-12 and out.min() >= -1.0 - 1e-12
    over = np.abs(x[:, 0]) > 1.0
    expected = int(np.count_nonzero(over.reshape(n, SS).any(axis=1)))
    assert clipped == expected and 0.3 * n < clipped < 0.35 * n
    # the per-sample flag (the ground truth's daq_clipped) marks exactly those samples
    np.testing.assert_array_equal(chain.last_clipped, over.reshape(n, SS).any(axis=1))


def test_the_noise_floor_is_its_density():
    """No force: the housing channels hold the accelerometer's noise; Welch's PSD in
    the flat band equals the stated density (squared, in (m/s^2)^2/Hz) within 5 %."""
    acc = Accelerometer(noise_ug_per_rthz=30.0)
    chain = _chain(accelerometer=acc)
    n = int(FS * 4)
    forces = np.zeros((n * SS, 6))
    turns = np.zeros(n * SS)
    out = chain.process(forces, turns, turns)
    f, pxx = welch(out[:, :3], fs=FS, nperseg=4096, axis=0)
    band = (f > 200) & (f < 12000)
    density = (30e-6 * G) ** 2
    assert np.allclose(pxx[band].mean(axis=0) / density, 1.0, atol=0.05)


def test_block_splits_are_bit_for_bit(cfg):
    """The simulator with the chain cut into blocks of 1, 317 and 5000 samples gives the
    same sensor channels, bit for bit, as one block (noise and jitter included)."""
    p = SensorChainParams(tacho=Tacho(jitter_us=3.0), background=Background(50.0),
                          tones=ElectricalTones(amplitudes_ms2=(0.0, 0.2)))
    one = GearboxSimulator(cfg.params, cfg.condition, sensors=p).advance(8000)
    sim = GearboxSimulator(cfg.params, cfg.condition, sensors=p)
    parts = [sim.advance(k) for k in (1, 317, 5000, 2682)]
    got = np.concatenate([b.sensors for b in parts])
    assert np.array_equal(got, one.sensors)
    assert np.array_equal(np.concatenate([b.acc for b in parts]), one.acc)


def _edges(x, level, fs):
    """Rising edges of a pulse train of ``level`` [s], from the area: for a step through
    any filter of unit DC gain, T sum x[n] / level over a window around it equals the
    window's end less the edge's time (exact for a band-limited step; interpolating the
    crossing is off by up to 1 us on an edge that rises within about one sample)."""
    i = np.flatnonzero((x[:-1] < 0.5 * level) & (x[1:] >= 0.5 * level)) + 1
    i = i[(i >= 20) & (i + 20 < x.size)]
    return np.array([(k + 20 + 0.5 - x[k - 20:k + 21].sum() / level) / fs for k in i])


def test_tacho_edges_follow_the_exact_angle_within_the_jitter(cfg):
    """Rising edges in the tacho channel, less the stated delay, against the times at
    which the pinion's exact angle (ground truth) passes k/10 of a turn: without
    jitter within 1 ns (the edges' areas); with 4 us of jitter the differences have
    that standard deviation (within 15 %: 500 edges) and no mean."""
    spread = {}
    for jitter in (0.0, 4.0):
        p = SensorChainParams(tacho=Tacho(jitter_us=jitter, pulses_per_rev=10))
        sim = GearboxSimulator(cfg.params, cfg.condition, sensors=p)
        b = sim.advance(int(FS * 2))
        tach = b.column("tacho")
        seen = _edges(tach, p.tacho.level_v, FS) - sim.sensor_chain.tacho_delay
        turns = np.unwrap(b.column("pinion_angle")) / (2 * np.pi)
        c = turns * 10
        k = np.arange(math.ceil(c[0]), math.floor(c[-1]) + 1)
        exact = np.interp(k, c, np.arange(c.size) / FS)      # the angle is smooth
        seen = seen[seen > 0.01]
        idx = np.searchsorted(exact, seen)
        near = np.where(np.abs(exact[np.clip(idx, 0, exact.size - 1)] - seen)
                        < np.abs(exact[np.clip(idx - 1, 0, exact.size - 1)] - seen),
                        np.clip(idx, 0, exact.size - 1), np.clip(idx - 1, 0, exact.size - 1))
        d = seen - exact[near]
        assert d.size > 400
        spread[jitter] = (float(np.mean(d)), float(np.std(d)), float(np.max(np.abs(d))))
    assert spread[0.0][2] < 1e-9, spread
    mean, std, _ = spread[4.0]
    assert abs(std / 4e-6 - 1) < 0.15 and abs(mean) < 4e-6 * 3 / math.sqrt(400), spread


@pytest.mark.parametrize("shaft", ["pinion", "gear"])
def test_the_fast_path_replays_the_chain_as_rk4_gives_it(cfg, shaft):
    """At a constant operating point the fast path replays the bearing forces with the
    rest, so the chain's channels equal RK4's throughout to the ADC's step (the replayed
    orbit differs from RK4 by its stated change, ~1e-9; noise and jitter are the same
    draws). A tacho on the gear needs the gear's turns moved on by each replayed
    period's share of a revolution."""
    p = SensorChainParams(tacho=Tacho(shaft=shaft))
    n = int(FS * 3)
    fast = GearboxSimulator(cfg.params, cfg.condition, sensors=p)
    a = SimBlock_concat([fast.advance(int(FS / 2)) for _ in range(6)])
    assert fast.replay_from is not None and fast.replay_from < n - FS, fast.path_reason
    slow = GearboxSimulator(cfg.params, cfg.condition, sensors=p, fast_path=False)
    b = slow.advance(n)
    assert a.sensor_columns == b.sensor_columns == (
        "housing_input_y", "housing_output_y", "housing_output_z", "tacho", "daq_clipped")
    lsb_ms2 = p.daq.lsb_v / (p.accelerometer.sensitivity_mv_per_g * 1e-3 / G)
    d = np.abs(a.sensors - b.sensors)
    assert d[:, :3].max() <= 2 * lsb_ms2 + 1e-6 * np.abs(b.sensors[:, :3]).max()
    assert d[:, 3].max() <= 2 * p.daq.lsb_v
    assert GearboxSimulator(cfg.params, cfg.condition).advance(10).sensors is None


def SimBlock_concat(blocks):
    from gear_sim_ros.physics.block import SimBlock
    return SimBlock.concatenate(blocks)


@pytest.mark.parametrize("make, name", [
    (lambda: SensorChainParams(accelerometer=Accelerometer(resonance_hz=float("nan"))),
     "sensors.accelerometer.resonance_hz"),
    (lambda: SensorChainParams(daq=Daq(bits=40)), "sensors.daq.bits"),
    (lambda: SensorChainParams(tacho=Tacho(shaft="motor")), "sensors.tacho.shaft"),
    (lambda: SensorChainParams(housing=Housing(("housing_a",), (
        HousingMode(1000.0, 0.02, (0.1,) * 5, (0.1,)),))),
     "sensors.housing.mode_shapes_bearings (mode 0)"),
    (lambda: SensorChainParams(housing=Housing(("housing_a",), (
        HousingMode(200000.0, 0.02, (0.1,) * 6, (0.1,)),))),
     "sensors.housing.mode_frequencies_hz[0]"),
])
def test_bad_chain_parameters_name_themselves(make, name):
    with pytest.raises(ParameterError) as e:
        _chain(**vars(make()))
    assert str(e.value).startswith(name + " = ") and "\n" not in str(e.value)


def _chirp_tacho(jitter_us=0.0, seconds=4.0, f0=20.0, rate=5.0):
    """A shaft speeding up from f0 at ``rate`` Hz/s: its exact angle theta(t) [rad], and
    its tacho of 10 pulses per revolution through the chain's tacho and DAQ stages."""
    chain = _chain(tacho=Tacho(jitter_us=jitter_us))
    n = int(FS * seconds)
    t_sub = np.arange(n * SS) / FSUB

    def theta(t):
        return 2 * np.pi * (f0 * t + 0.5 * rate * t * t)

    tach = chain.tacho_signal(theta(t_sub) / (2 * np.pi) % 1.0)
    out, _ = chain.daq(tach[:, None])
    return theta, out[:, 0], chain.tacho_delay


def test_order_tracking_of_a_chirp_from_its_tacho():
    """Computed order tracking against the exact angle of a run-up from 20 to 40 Hz: the
    angle estimated from the tacho's edges within 1 mrad of the exact one (delayed as
    the tacho is); orders 17 and 34 of a signal with those orders, resampled at equal
    angle steps, come out at their amplitudes within 0.5 % and every other order below
    1e-3, while the plain time spectrum smears order 17 over 340 to 680 Hz."""
    from gear_sim_ros.analysis.order_tracking import angle_from_tacho, order_resample
    theta, tach, delay = _chirp_tacho()
    est = angle_from_tacho(tach, FS, 10)
    t = np.arange(est.start, est.stop) / FS
    exact = theta(t - delay)
    k0 = np.round(theta(est.edges[0] - delay) * 10 / (2 * np.pi))
    err = est.angle + 2 * np.pi * k0 / 10 - exact
    assert np.abs(err).max() < 1e-3, np.abs(err).max()
    ts = np.arange(tach.size) / FS
    x = np.cos(17 * theta(ts - delay)) + 0.3 * np.cos(34 * theta(ts - delay) + 0.5)
    xr, revs = order_resample(x[est.start:est.stop], FS, est.angle, 256)
    assert revs > 100
    spec = 2 * np.abs(np.fft.rfft(xr)) / xr.size
    orders = np.arange(spec.size) / revs
    for o, amp in ((17, 1.0), (34, 0.3)):
        k = int(round(o * revs))
        assert abs(spec[k] / amp - 1) < 5e-3, (o, spec[k])
    rest = np.ones(spec.size, bool)
    rest[[int(round(17 * revs)), int(round(34 * revs))]] = False
    assert spec[rest & (orders > 0.5)].max() < 1e-3
    time_spec = 2 * np.abs(np.fft.rfft(x)) / x.size
    assert time_spec.max() < 0.2                  # a smeared line: no single bin holds it


def test_tsa_from_the_tacho_matches_tsa_from_the_exact_angle(cfg):
    """The simulator with the chain: the TSA of a housing channel on the angle estimated
    from the tacho (10 pulses, 1 us jitter) differs from the TSA on the exact angle
    (delayed as the tacho is) by less than 2 % of its RMS (0.9 % measured), and its FM4
    by less than 2 % (0.1 % measured)."""
    from gear_sim_ros.analysis.indicators import tsa, tsa_metrics
    from gear_sim_ros.analysis.order_tracking import angle_from_tacho
    sim = GearboxSimulator(cfg.params, cfg.condition.with_(severity=0.3),
                           sensors=SensorChainParams(tacho=Tacho(jitter_us=1.0)))
    sim.advance(int(FS))
    b = sim.advance(int(2 * FS))
    est = angle_from_tacho(b.column("tacho"), FS, 10)
    x = b.column("housing_output_y")[est.start:est.stop]
    z1 = cfg.params.geometry.teeth_pinion
    a, _ = tsa(x, est.angle, 16 * z1)
    shift = int(round(sim.sensor_chain.tacho_delay * FS))
    exact = np.unwrap(b.column("pinion_angle"))
    # the exact angle of the sample that the DAQ delayed to each output sample
    ref_angle = np.interp(np.arange(b.n) - sim.sensor_chain.tacho_delay * FS,
                          np.arange(b.n), exact)[est.start:est.stop]
    k0 = np.round((ref_angle[0] - est.angle[0]) / (2 * np.pi / 10))
    r, _ = tsa(x, ref_angle - 2 * np.pi * k0 / 10, 16 * z1)
    assert shift >= 0
    rms = np.sqrt(np.mean(r ** 2))
    fa, fr = tsa_metrics(a, z1)["fm4"], tsa_metrics(r, z1)["fm4"]
    assert np.sqrt(np.mean((a - r) ** 2)) < 0.02 * rms
    assert abs(fa / fr - 1) < 0.02, (fa, fr)


def _sensor_gain(f, fr=25000.0, q=30.0, fc=0.5):
    """The accelerometer's closed form, written here: w_r^2 / (s^2 + w_r s / Q + w_r^2)
    times s / (s + w_c)."""
    s_ = 2j * np.pi * f
    wr, wc = 2 * np.pi * fr, 2 * np.pi * fc
    return np.abs(wr * wr / (s_ * s_ + wr / q * s_ + wr * wr) * s_ / (s_ + wc))


@pytest.mark.parametrize("exponent", [1.0, 0.0, 2.0])
def test_the_background_has_its_density_and_slope(exponent):
    """No force, no noise floor: the housing channels hold the background; Welch's PSD at
    100 Hz, 1 kHz and 5 kHz equals density^2 (f / 1 kHz)^-exponent through the sensor and
    the anti-alias filter (both computed here) within 10 %."""
    bg = Background(density_ug_per_rthz=200.0, exponent=exponent)
    chain = _chain(background=bg, accelerometer=Accelerometer(noise_ug_per_rthz=0.0,
                                                              sensitivity_tolerance=0.0))
    n = int(FS * 8)
    out = chain.process(np.zeros((n * SS, 6)), np.zeros(n * SS), np.zeros(n * SS))
    f, pxx = welch(out[:, :3], fs=FS, nperseg=8192, axis=0)
    aa = np.abs(np.fft.rfft(TAPS, 1 << 18))
    faa = np.fft.rfftfreq(1 << 18, 1 / FSUB)
    for f0 in (100.0, 1000.0, 5000.0):
        band = (f > f0 * 0.9) & (f < f0 * 1.1)
        want = (200e-6 * G) ** 2 * (f[band] / 1000.0) ** -exponent \
            * _sensor_gain(f[band]) ** 2 * np.interp(f[band], faa, aa) ** 2
        ratio = pxx[band].mean(axis=0) / want.mean()
        assert np.allclose(ratio, 1.0, atol=0.10), (f0, ratio)


def test_electrical_tones_follow_the_motor(cfg):
    """Tones of 0.3 and 0.5 m/s^2 at 1 and 2 x f_e, f_e = 2 pole pairs x 25 Hz: the
    difference from the same run without them holds 0.3 at 50 Hz and 0.5 at 100 Hz
    (within 1 %, the sensor's gain there within 0.1 % of 1) and nothing else."""
    base = SensorChainParams()
    tones = SensorChainParams(tones=ElectricalTones(pole_pairs=2, amplitudes_ms2=(0.3, 0.5)))
    n = int(FS * 2)
    a = GearboxSimulator(cfg.params, cfg.condition, sensors=tones).advance(n)
    b = GearboxSimulator(cfg.params, cfg.condition, sensors=base).advance(n)
    d = (a.sensors - b.sensors)[int(FS):, 1]
    f_r = cfg.condition.speed / (2 * np.pi)
    assert abs(f_r - 25.0) < 1e-9
    for f, amp in ((50.0, 0.3), (100.0, 0.5)):
        assert abs(abs(_tone_phasor(d, f, FS)) / amp - 1) < 0.01
    t = np.arange(d.size) / FS
    rest = d - sum(np.real(_tone_phasor(d, f, FS) * np.exp(2j * np.pi * f * t))
                   for f in (50.0, 100.0))
    assert np.sqrt(np.mean(rest ** 2)) < 0.01


# --- the parameters file's sensors section ---------------------------------------------------
def _user_file(tmp_path, body):
    f = tmp_path / "p.yaml"
    f.write_text("gear_simulator:\n  ros__parameters:\n    sensors:\n" + body)
    return f


def test_the_shipped_file_gives_the_documented_chain():
    """The shipped parameters file and the chain's own defaults (the docs' table) are one
    set of values: a change to either without the other fails here."""
    from gear_sim_ros.config import load_config
    cfg = load_config(None)
    assert cfg.sensors == SensorChainParams()


def test_a_users_housing_replaces_the_shipped_one(tmp_path):
    """Two modes at two channels, given as the flat lists of the parameters file: the
    chain's housing response is the modal sum of exactly those values (written here)."""
    from gear_sim_ros.config import load_config
    f = _user_file(tmp_path, (
        "      housing:\n"
        "        channels: [housing_a_y, housing_b_z]\n"
        "        mode_frequencies_hz: [900.0, 2000.0]\n"
        "        mode_damping: [0.05, 0.01]\n"
        "        mode_shapes_bearings: [0, 1, 0, 0, 0, 0,  0, 0, 0, 0, 0, 2]\n"
        "        mode_shapes_sensors: [0.5, 0.0,  0.0, 0.25]\n"
        "      tacho: {shaft: gear, pulses_per_rev: 1}\n"))
    cfg = load_config(f)
    chain = SensorChain(cfg.sensors, FS, SS, TAPS)
    assert chain.columns == ("housing_a_y", "housing_b_z", "tacho")
    assert cfg.sensors.tacho.shaft == "gear" and cfg.sensors.tacho.pulses_per_rev == 1
    assert cfg.sensors.accelerometer == Accelerometer()        # the rest: shipped
    f_hz = np.array([900.0, 2000.0])
    w = 2 * np.pi * f_hz
    h = cfg.sensors.housing.accelerance(f_hz)
    # channel a sees only mode 1 (driven by the pinion's y), channel b only mode 2
    # (driven by the gear's z)
    w1, w2 = 2 * np.pi * 900.0, 2 * np.pi * 2000.0
    want_a = 0.5 * 1.0 * (-w * w) / (w1 * w1 - w * w + 2j * 0.05 * w1 * w)
    want_b = 0.25 * 2.0 * (-w * w) / (w2 * w2 - w * w + 2j * 0.01 * w2 * w)
    np.testing.assert_allclose(h[:, 0, 1], want_a, rtol=1e-12)
    np.testing.assert_allclose(h[:, 1, 5], want_b, rtol=1e-12)
    assert np.all(h[:, 0, [0, 2, 3, 4, 5]] == 0) and np.all(h[:, 1, :5] == 0)


def test_the_section_reads_back_what_it_gives():
    from gear_sim_ros.config.sensors import section_of, sensor_chain
    p = SensorChainParams(tones=ElectricalTones(3, (0.1, 0.0, 0.2)),
                          background=Background(5.0, 2.0, 20.0), seed=7)
    assert sensor_chain(section_of(p, True), FSUB) == (True, p)
    # all-zero harmonics are no tones (a ROS parameters file cannot type an empty list)
    assert sensor_chain(section_of(SensorChainParams(), False), FSUB) == \
        (False, SensorChainParams())


def test_a_disabled_chain_is_none(tmp_path):
    from gear_sim_ros.config import load_config
    assert load_config(_user_file(tmp_path, "      enabled: false\n")).sensors is None


@pytest.mark.parametrize("body, words", [
    ("      housing:\n        mode_shapes_bearings: [0.1, 0.2]\n",
     ("sensors.housing.mode_shapes_bearings", "24 values: 6")),
    ("      housing:\n        mode_damping: [0.02]\n",
     ("sensors.housing.mode_damping", "4 values, one per mode")),
    ("      tacho:\n        jitter: 1.0\n",
     ("unknown parameter sensors.tacho.jitter", "jitter_us")),
    ("      daq: 5\n", ("'sensors.daq' must be a mapping",)),
    ("      tacho:\n        level_v: 4.5\n", ("sensors.tacho.level_v = 4.5", "[0.1, 4.16667]")),
    ("      accelerometer:\n        resonance_hz: 150000.0\n",
     ("sensors.accelerometer.resonance_hz = 150000", "92160")),
    ("      housing:\n        channels: [pinion_y]\n",
     ("sensors.housing.channels = 'pinion_y'", "housing_")),
])
def test_a_bad_sensors_section_is_one_line_naming_the_value(tmp_path, body, words):
    from gear_sim_ros.config import ConfigError, load_config
    with pytest.raises(ConfigError) as e:
        load_config(_user_file(tmp_path, body))
    msg = str(e.value)
    assert "\n" not in msg and all(w in msg for w in words), msg


def test_warm_up_changes_nothing(cfg):
    """GearboxSimulator.warm_up (a node calls it before its stream) compiles on copies:
    the samples after it are bit for bit those without it, the random load, the sensor
    noise and the chain's own draws included."""
    cond = cfg.condition.with_(load_noise=0.2, sensor_noise=0.1)
    a = GearboxSimulator(cfg.params, cond, sensors=SensorChainParams(), fast_path=False)
    b = GearboxSimulator(cfg.params, cond, sensors=SensorChainParams(), fast_path=False)
    a.warm_up()
    x, y = a.advance(3000), b.advance(3000)
    assert np.array_equal(x.acc, y.acc) and np.array_equal(x.truth, y.truth)
    assert np.array_equal(x.sensors, y.sensors)
