"""Non-stationary operation: speed profiles, load ripple and random load (issue 13).

What each test compares with:

* a ramp: the measured speeds (ground truth, and the tacho from the angle
  column) against the set-point profile, within 0.5 rpm;
* the set point itself at every sample, against the closed-form profile: a ramp
  of any length, a new target during a ramp, another change during a ramp or
  a fluctuation (to round-off; a fluctuation within its chord error);
* a load ripple: its line in the mesh force against the closed form of the
  rigid train under the drive's PI loop (and the mean against the quasi-static
  F_n = T_L / (r_b2 cos beta_b)), within 0.2 %;
* the angle columns against the integral of the speed columns;
* continuity: the sample-to-sample differences at every segment start against
  those around it; blocks joined end to end against one long run, bit for bit;
* the random load: its RMS against the stated RMS, its -3 dB point against the
  stated bandwidth, the filter's scale against its impulse-response energy;
* the table rebuild threshold (1 %) against rebuilding at every knot: the mesh
  lines' amplitudes during a ramp;
* the analysis: the speed variation of a window against its closed form, and
  the ``nonstationary`` flag;
* validation: one line naming the value and the allowed range.
"""

import math

import numpy as np
import pytest

from gear_sim_ros.config import ConfigError, Scenario
from gear_sim_ros.errors import ParameterError
from gear_sim_ros.parameters import RPM
from gear_sim_ros.physics import kernel as K
from gear_sim_ros.physics.load import LoadNoise, butterworth_unit, impulse_energy
from gear_sim_ros.physics.model import Condition
from gear_sim_ros.physics.simulator import (
    ACC_COLUMNS,
    BLOCK_TRUTH_COLUMNS,
    GearboxSimulator,
    SimBlock,
)
from gear_sim_ros.physics.stream import ScheduledChange, VibrationStream

FS = 51200


def _profile(t, t0, w0, w1, ramp):
    """Set point [rpm] of a linear ramp w0 -> w1 starting at t0 over ``ramp`` s."""
    return np.where(t < t0, w0, np.where(t < t0 + ramp, w0 + (w1 - w0) * (t - t0) / ramp, w1))


# --- speed profiles ----------------------------------------------------------------------
@pytest.mark.parametrize("w0, w1", [(1500.0, 3000.0), (3000.0, 1500.0)], ids=["up", "down"])
def test_a_ramp_is_followed_within_half_an_rpm(cfg, w0, w1):
    """Run-up and coast-down over 2 s (750 rpm/s): the drive's feed-forward J_eq alpha
    carries the acceleration, the PI loop corrects the rest. Measured here: at most
    0.22 rpm off the profile (ground truth), the tacho (angle column over 64 samples)
    the same; the set point of the simulator is the profile to 1e-9."""
    sim = GearboxSimulator(cfg.params, cfg.condition.with_(speed=w0 * RPM))
    sim.advance(int(0.5 * FS))
    sim.set_condition(speed=w1 * RPM, speed_ramp=2.0)
    assert sim.ramping and "speed ramp in progress" in sim.path_reason
    b = sim.advance(3 * FS)
    t = np.arange(b.n) / FS
    want = _profile(t, 0.0, w0, w1, 2.0)
    got = b.column("pinion_speed") / RPM
    assert np.max(np.abs(got - want)) < 0.5
    gear = b.column("gear_speed") / RPM
    assert np.max(np.abs(gear - want * cfg.params.geometry.ratio)) < 0.5
    # the tacho: the speed from the angle column, as an order-tracking user gets it
    theta = np.unwrap(b.column("pinion_angle"))
    k = 64
    tacho = (theta[k:] - theta[:-k]) * FS / k / RPM
    mid = _profile(t[:-k] + 0.5 * k / FS, 0.0, w0, w1, 2.0)
    assert np.max(np.abs(tacho - mid)) < 0.5
    assert not sim.ramping and sim.nominal_speed == w1 * RPM


def test_after_a_ramp_the_fast_path_takes_over(cfg):
    sim = GearboxSimulator(cfg.params, cfg.condition)
    sim.advance(FS // 10)
    sim.set_condition(speed=1000 * RPM, speed_ramp=0.5)
    sim.advance(FS // 4)
    assert sim.path == "rk4" and "speed ramp" in sim.path_reason
    sim.advance(4 * FS)
    assert sim.path == "periodic"
    # the tables were rebuilt along the ramp, and at its end at the target exactly
    assert sim.table_rebuilds >= 30
    ref = GearboxSimulator(cfg.params, cfg.condition.with_(speed=1000 * RPM)).table
    assert np.array_equal(sim.table.phi_f, ref.phi_f)


@pytest.mark.parametrize("change, why", [
    ({"speed_fluctuation": 20 * RPM}, "speed fluctuation"),
    ({"load_ripple": 2.0}, "load ripple"),
    ({"load_noise": 1.0}, "load noise")])
def test_the_fast_path_applies_only_at_a_constant_operating_point(cfg, change, why):
    sim = GearboxSimulator(cfg.params, cfg.condition.with_(**change))
    sim.advance(3 * FS)
    assert sim.path == "rk4" and why in sim.path_reason


def test_speed_fluctuation_follows_the_sinusoid(cfg):
    """20 rpm at 0.5 s: the set point is the chord of the sinusoid between knots
    (here every 256 samples: 1.2e-3 of the amplitude at most); the actual speed
    follows it within 0.5 rpm."""
    cond = cfg.condition.with_(speed_fluctuation=20 * RPM, speed_fluctuation_period=0.5)
    sim = GearboxSimulator(cfg.params, cond)
    b = sim.advance(2 * FS)
    t = np.arange(b.n) / FS
    want = 1500 + 20 * np.sin(2 * math.pi * t / 0.5)
    assert np.max(np.abs(b.column("pinion_speed") / RPM - want)) < 0.5


def _set_points(sim, at):
    """The simulator's set point [rpm] at the samples ``at`` (ascending), read between
    advance() calls (blocks joined end to end are one long run, so reading does not
    change the run)."""
    out = []
    for i in at:
        sim.advance(int(i) - sim.sample_index)
        out.append(sim.nominal_speed / RPM)
    return np.array(out)


#: the set point between knots is the integral of a constant acceleration: exact for a
#: ramp to round-off
RAMP_TOL = 1e-9


def test_a_ramp_of_any_length_reaches_its_target_on_its_last_sample(cfg):
    """A ramp whose length is not a multiple of the knot spacing (0.2 s + 77
    samples): the set point is the straight line to the target and then the
    target, at every sample, including those just before and after its end."""
    i0, n = 3000, int(0.2 * FS) + 77
    sim = GearboxSimulator(cfg.params, cfg.condition)
    sim.advance(i0)
    sim.set_condition(speed=3000 * RPM, speed_ramp=n / FS)
    end = i0 + n
    at = np.unique(np.r_[np.arange(i0 + 1, end + 600, 97), np.arange(end - 300, end + 300)])
    want = _profile((at - i0) / FS, 0.0, 1500.0, 3000.0, n / FS)
    assert np.max(np.abs(_set_points(sim, at) - want)) < RAMP_TOL * 3000


def test_a_new_target_during_a_ramp_ramps_from_where_the_set_point_is(cfg):
    """1500 -> 3000 rpm over 1 s, retargeted to 2000 rpm (over 0.5 s) after 0.3 s,
    at 1950 rpm: the new ramp is the line from 1950 to 2000, not from 3000."""
    sim = GearboxSimulator(cfg.params, cfg.condition)
    sim.set_condition(speed=3000 * RPM, speed_ramp=1.0)
    t1 = int(0.3 * FS)
    sim.advance(t1)
    here = sim.nominal_speed / RPM
    assert abs(here - (1500 + 1500 * 0.3)) < RAMP_TOL * 3000
    sim.set_condition(speed=2000 * RPM, speed_ramp=0.5)
    at = np.arange(t1 + 1, t1 + int(0.7 * FS), 211)
    want = _profile((at - t1) / FS, 0.0, here, 2000.0, 0.5)
    assert np.max(np.abs(_set_points(sim, at) - want)) < RAMP_TOL * 3000


def test_a_change_of_something_else_during_a_ramp_leaves_the_ramp_as_it_was(cfg):
    """A fault and friction change 0.4 s into a 1 s ramp: the set point goes on along
    the same line (the same ramp start, base and end)."""
    sim = GearboxSimulator(cfg.params, cfg.condition)
    sim.set_condition(speed=2500 * RPM, speed_ramp=1.0)
    sim.advance(int(0.4 * FS) + 13)
    sim.set_condition(severity=0.8, friction_model="coulomb")
    assert sim.ramping
    at = np.arange(sim.sample_index + 1, int(1.2 * FS), 389)
    want = _profile(at / FS, 0.0, 1500.0, 2500.0, 1.0)
    assert np.max(np.abs(_set_points(sim, at) - want)) < RAMP_TOL * 2500


def test_a_change_during_a_fluctuation_keeps_its_phase(cfg):
    """20 rpm at 0.5 s; a severity change at a quarter period (the sinusoid at its
    crest): the set point goes on along the same sinusoid (within its chord error
    between knots, 1.2e-3 of the amplitude; a restarted phase would be 20 rpm off)."""
    cond = cfg.condition.with_(speed_fluctuation=20 * RPM, speed_fluctuation_period=0.5)
    sim = GearboxSimulator(cfg.params, cond)
    sim.advance(int(0.125 * FS) + 5)
    sim.set_condition(severity=0.5)
    at = np.arange(sim.sample_index + 1, FS, 173)
    want = 1500 + 20 * np.sin(2 * math.pi * (at / FS) / 0.5)
    assert np.max(np.abs(_set_points(sim, at) - want)) < 1.3e-3 * 20


# --- load ripple ---------------------------------------------------------------------------
def _rigid_train_mesh_force(sim, torque, freq):
    """Amplitude of the mesh-force line of a load-torque line ``torque`` at ``freq`` [Hz]:
    the train rigid (the line far below its torsional modes), the drive's PI on the
    speed. With theta the pinion's deviation, J theta'' = -r T (PI: J s^2 + KP s + KI),
    and the gear and load (J_gl) take T - J_gl r theta'' from the mesh:
    F_n = T / (r_b2 cos beta_b) (1 - J_gl r^2 s^2 / (J s^2 + KP s + KI)). Below the
    speed loop's bandwidth it is the quasi-static F_n = T / (r_b2 cos beta_b)."""
    P, g = sim._P, sim.params.geometry
    r = g.ratio
    j_gl = 1.0 / P[K.P_IG] + 1.0 / P[K.P_IL]
    s = 2j * math.pi * freq
    h = 1 - j_gl * r * r * s * s / (P[K.P_JEQ] * s * s + P[K.P_KP] * s + P[K.P_KI])
    return torque / (g.base_radius_gear * math.cos(g.base_helix_angle)) * abs(h)


@pytest.mark.parametrize("order, tol", [(0.1, 2e-4), (0.5, 2e-3)])
def test_a_torque_ripple_appears_in_the_mesh_force_at_its_order(cfg, order, tol):
    """2 N m at load-shaft order 0.1 (3.1 Hz) and 0.5 (15.4 Hz), far below the
    lowest torsional mode (644 Hz): measured 3e-5 and 6e-4 off the closed form (the
    rest is the shafts' compliance, (f / 644 Hz)^2)."""
    cond = cfg.condition.with_(friction_model="none", load_ripple=2.0,
                               load_ripple_order=order)
    sim = GearboxSimulator(cfg.params, cond)
    sim.advance(2 * FS)
    b = sim.advance(4 * FS)
    fn, t = b.column("mesh_force"), b.time
    f = order * cond.speed * cfg.params.geometry.ratio / (2 * math.pi)
    X = np.stack([np.ones_like(t), np.sin(2 * math.pi * f * t), np.cos(2 * math.pi * f * t)], 1)
    c, *_ = np.linalg.lstsq(X, fn, rcond=None)
    amp = math.hypot(c[1], c[2])
    assert amp == pytest.approx(_rigid_train_mesh_force(sim, 2.0, f), rel=tol)
    g = cfg.params.geometry
    assert c[0] == pytest.approx(cond.load_torque / (g.base_radius_gear
                                                     * math.cos(g.base_helix_angle)), rel=1e-6)


def test_the_ripple_phase_follows_the_load_shaft_angle(cfg):
    """Order 3: the ripple repeats every third of a load-shaft revolution, locked to
    the nominal angle: the mesh force's ripple line has that phase."""
    cond = cfg.condition.with_(friction_model="none", load_ripple=5.0, load_ripple_order=3.0)
    sim = GearboxSimulator(cfg.params, cond)
    sim.advance(FS)
    b = sim.advance(2 * FS)
    phi = 3.0 * np.unwrap(b.column("gear_angle"))
    X = np.stack([np.ones_like(phi), np.sin(phi), np.cos(phi)], 1)
    c, *_ = np.linalg.lstsq(X, b.column("mesh_force"), rcond=None)
    f = 3.0 * cond.speed * cfg.params.geometry.ratio / (2 * math.pi)
    assert math.hypot(c[1], c[2]) == pytest.approx(_rigid_train_mesh_force(sim, 5.0, f),
                                                   rel=0.02)


# --- the angle columns -----------------------------------------------------------------------
def test_the_angle_columns_integrate_the_speed_columns(cfg):
    """Across a ramp with a fluctuation and a ripple: the unwrapped angle minus the
    trapezoidal integral of the speed column stays below 1e-6 rad over 3 s (110 turns;
    measured 1.0e-7 pinion, 1.7e-7 gear: the trapezoid's own error on the
    mesh-frequency speed ripple)."""
    cond = cfg.condition.with_(speed_fluctuation=15 * RPM, speed_fluctuation_period=0.3,
                               load_ripple=3.0, load_ripple_order=1.7)
    sim = GearboxSimulator(cfg.params, cond)
    sim.advance(FS // 5)
    sim.set_condition(speed=2500 * RPM, speed_ramp=1.5)
    b = sim.advance(3 * FS)
    for angle, speed in (("pinion_angle", "pinion_speed"), ("gear_angle", "gear_speed")):
        theta = np.unwrap(b.column(angle))
        w = b.column(speed)
        integral = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1])) / FS])
        assert np.max(np.abs(theta - theta[0] - integral)) < 1e-6, angle


# --- continuity -------------------------------------------------------------------------------
SEGMENTS = (
    ScheduledChange(0.10, {"speed_rpm": 2000.0, "speed_ramp_s": 0.3}),
    ScheduledChange(0.50, {"speed_fluctuation_rpm": 30.0, "speed_fluctuation_period_s": 0.2}),
    ScheduledChange(0.70, {"load_ripple_nm": 3.0, "load_ripple_order": 2.5}),
    ScheduledChange(0.90, {"load_noise_nm": 1.0, "load_noise_bandwidth_hz": 50.0}),
    ScheduledChange(1.00, {"speed_fluctuation_period_s": 0.13, "load_noise_bandwidth_hz": 20.0,
                           "load_ripple_order": 0.7}),
    ScheduledChange(1.10, {"speed_rpm": 1500.0}),                 # a coast-down (0.3 s)
    ScheduledChange(1.30, {"speed_fluctuation_rpm": 0.0}),        # fades out over 0.3 s
    ScheduledChange(1.50, {"speed_rpm": 1600.0, "speed_ramp_s": 0.0}),   # a step: asked for
    ScheduledChange(1.65, {"load_ripple_nm": 0.0, "load_noise_nm": 0.0}),
)
#: the segments whose set point is continuous (all but the asked-for step)
CONTINUOUS = tuple(s for s in SEGMENTS if s.time != 1.50)


def _run(cfg, sizes, sensor_noise=0.0, seed=5):
    sim = GearboxSimulator(cfg.params, cfg.condition.with_(sensor_noise=sensor_noise),
                           seed=seed)
    stream = VibrationStream(sim, SEGMENTS)
    blocks, total = [], int(1.8 * FS)
    i = 0
    while sim.sample_index < total:
        n = min(sizes[i % len(sizes)], total - sim.sample_index)
        blocks.append(stream.next_block(n).block)
        i += 1
    return SimBlock.concatenate(blocks)


def test_no_step_in_state_or_stream_where_a_segment_begins(cfg):
    b = _run(cfg, [4096])
    cols = np.concatenate([b.acc, b.truth], axis=1)
    names = ACC_COLUMNS + BLOCK_TRUTH_COLUMNS
    d = np.abs(np.diff(cols, axis=0))
    for c, name in enumerate(names):
        if name.endswith("_angle"):      # wrapped: the step across 2 pi is not one
            d[:, c] = np.abs(np.angle(np.exp(1j * np.diff(cols[:, c]))))
    w = 256
    # a step of the set point that is asked for (speed_ramp_s 0) keeps the state and
    # the actual speeds continuous; the tables follow the new set point at once, so
    # the friction (and through it the accelerations) may step by the tables' change
    state_only = [i for i, n in enumerate(names) if n not in ACC_COLUMNS + ("friction_force",)]
    for step in SEGMENTS:
        k = step.sample_index(FS)       # first sample of the new segment
        at = d[k - 1]                    # from the last sample before it to the first in it
        around = np.concatenate([d[k - 1 - w:k - 1], d[k:k + w]])
        for c in range(len(names)) if step in CONTINUOUS else state_only:
            assert at[c] <= around[:, c].max(), (step.time, names[c], at[c],
                                                  around[:, c].max())


def test_blocks_joined_end_to_end_are_one_long_run_across_the_profile(cfg):
    one = _run(cfg, [int(1.8 * FS)], sensor_noise=0.3)
    parts = _run(cfg, [1, 999, 4096, 37, 512, 10007], sensor_noise=0.3)
    assert np.array_equal(one.acc, parts.acc)
    assert np.array_equal(one.truth, parts.truth)


def test_a_ramp_split_anywhere_is_the_same_ramp(cfg):
    """The simulator's own API, no stream: a ramp set between two advance() calls,
    the samples taken in odd pieces."""
    def run(pieces):
        sim = GearboxSimulator(cfg.params, cfg.condition, seed=1)
        sim.advance(1000)
        sim.set_condition(speed=2100 * RPM, speed_ramp=0.25)
        return np.concatenate([sim.advance(n).truth for n in pieces])
    assert np.array_equal(run([20000]), run([255, 1, 257, 7000, 12487]))


# --- the random load --------------------------------------------------------------------------
def test_the_noise_filter_is_scaled_by_its_impulse_response_energy():
    """The unit filter's impulse response has unit energy; the raw Butterworth's energy
    is the analog prototype's, pi / sqrt(2) f_w / fs (f_w the pre-warped cut-off: the
    noise bandwidth pi / (2 sqrt 2) f_w, both sides), within the bilinear transform's
    warping (1e-5 at 50 Hz)."""
    from scipy.signal import butter, lfilter
    for bw, fs in ((0.1, 51200.0), (5.0, 51200.0), (50.0, 51200.0), (400.0, 1000.0)):
        b, a = butterworth_unit(bw, fs)
        x = np.zeros(int(40 * fs / bw))
        x[0] = 1.0
        h = lfilter(b, a, x)
        assert np.sum(h * h) == pytest.approx(1.0, rel=1e-9), (bw, fs)
        if bw <= 50:
            fw = math.tan(math.pi * bw / fs) * fs / math.pi
            raw = impulse_energy(*butter(2, bw, fs=fs))
            assert raw == pytest.approx(math.pi / math.sqrt(2) * fw / fs, rel=2e-5), bw


def test_the_random_load_has_the_stated_rms_and_bandwidth():
    """50 Hz, 2 N m RMS at 51.2 kHz over 40 s (2000 bandwidth-seconds: 1 % statistical
    spread of the RMS): the RMS within 3 %; the power spectrum at 50 Hz half of its
    low-frequency level (the -3 dB point), within 10 %."""
    from scipy.signal import welch
    gen = LoadNoise(11, FS)
    gen.configure(2.0, 50.0)
    x = gen.take(40 * FS)
    assert x[0] == 0.0                             # switched on from rest: no step
    assert np.sqrt(np.mean(x[FS:] ** 2)) == pytest.approx(2.0, rel=0.03)
    f, p = welch(x, FS, nperseg=FS // 2)            # 2 Hz bins
    low = np.mean(p[(f >= 2) & (f <= 10)])
    at = np.mean(p[(f >= 48) & (f <= 52)])
    assert at / low == pytest.approx(0.5, rel=0.1)
    assert np.mean(p[(f >= 400) & (f <= 500)]) / low < 0.03 ** 2    # -40 dB/decade


def test_the_random_load_in_pieces_is_one_long_run_and_seeded():
    def run(pieces, seed=3):
        gen = LoadNoise(seed, FS)
        gen.configure(1.0, 20.0)
        out = [gen.take(n)[1:] for n in pieces]
        return np.concatenate(out)
    one = run([30000])
    assert np.array_equal(one, run([1, 2, 9997, 20000]))
    assert not np.array_equal(one, run([30000], seed=4))


def test_a_new_bandwidth_goes_on_from_where_the_load_was():
    gen = LoadNoise(3, FS)
    gen.configure(1.0, 20.0)
    a = gen.take(20000)
    gen.configure(1.0, 200.0)
    b = gen.take(2000)
    assert b[0] == a[-1]
    typical = np.median(np.abs(np.diff(b[1:])))
    assert abs(b[1] - b[0]) < 10 * typical


def test_the_random_load_reaches_the_mesh_force(cfg):
    cond = cfg.condition.with_(friction_model="none", load_noise=1.0, load_noise_bandwidth=5.0)
    a = GearboxSimulator(cfg.params, cond, seed=2).advance(FS // 2)
    b = GearboxSimulator(cfg.params, cond, seed=2).advance(FS // 2)
    c = GearboxSimulator(cfg.params, cond, seed=3).advance(FS // 2)
    clean = GearboxSimulator(cfg.params, cond.with_(load_noise=0.0), seed=2).advance(FS // 2)
    assert np.array_equal(a.truth, b.truth) and not np.array_equal(a.truth, c.truth)
    # the sensor noise's stream is another: the accelerometers' noise is unchanged
    dev = a.column("mesh_force") - clean.column("mesh_force")
    g = cfg.params.geometry
    # quasi-static scale: 1 N m RMS is 36 N RMS of mesh force; the rigid train with the
    # PI loop takes it down to about half at 5 Hz; a 0.5 s run is a few bandwidths
    assert 2.0 < np.std(dev) < 1.0 / (g.base_radius_gear * math.cos(g.base_helix_angle))


# --- the tables follow the operating point ----------------------------------------------------
def _order_lines(b, channel, orders, revs=4):
    """Amplitudes of ``orders`` of the pinion in windows of ``revs`` revolutions
    (order-domain resampling on the angle column): (windows, orders)."""
    theta = np.unwrap(b.column("pinion_angle"))
    x = b.column(channel)
    per = 512
    grid = np.arange(theta[0], theta[-1], 2 * math.pi / per)
    xr = np.interp(grid, theta, x)
    n = revs * per
    out = []
    for k in range(0, xr.size - n, n):
        spec = np.abs(np.fft.rfft(xr[k:k + n])) * 2 / n
        out.append([spec[revs * o] for o in orders])
    return np.array(out)


def test_the_table_threshold_against_rebuilding_at_every_knot(cfg):
    """A ramp 1500 -> 1800 rpm in 1 s (EHL friction): tables rebuilt at 1 % of set-point
    movement (17 rebuilds) against at every knot of 256 samples (199). The first two
    mesh orders' amplitudes per 4 revolutions (order tracking on the angle column),
    measured: mesh order 1 within 0.07 % (pinion_y), 0.05 % (pinion_x), 0.39 %
    (gear_y); order 2 within 0.82 %, 0.05 %, 0.66 % (the small second line of pinion_y
    is where friction and stiffness excitation nearly cancel). The error scales with
    the threshold: at 0.2 % it is 0.19 % at most."""
    runs = []
    for tol in (0.01, 0.0):
        sim = GearboxSimulator(cfg.params, cfg.condition, table_tolerance=tol)
        sim.advance(FS // 5)
        sim.set_condition(speed=1800 * RPM, speed_ramp=1.0)
        runs.append((sim.advance(FS), sim.table_rebuilds))
    (a, na), (b, nb) = runs
    assert na < 25 and nb >= 199
    for channel, bounds in (("pinion_y", (2e-3, 1.2e-2)), ("pinion_x", (2e-3, 2e-3)),
                            ("gear_y", (6e-3, 1e-2))):
        la = _order_lines(a, channel, (58, 116))
        lb = _order_lines(b, channel, (58, 116))
        err = np.max(np.abs(la / lb - 1), axis=0)
        assert np.all(err < bounds), (channel, err)


# --- analysis under varying speed -------------------------------------------------------------
def _ramp_stream(f0, rate, seconds, fs=FS):
    """Angle column of a pinion at f0 + rate t [Hz], and a mesh-order signal."""
    t = np.arange(int(seconds * fs)) / fs
    phase = 2 * math.pi * (f0 * t + 0.5 * rate * t * t)
    cols = {c: np.sin(58 * phase) for c in ACC_COLUMNS}
    cols["pinion_angle"] = np.mod(phase, 2 * math.pi)
    return cols


def test_the_speed_variation_of_a_window_and_its_flag():
    from gear_sim_ros.analysis.indicators import GearSpec
    from gear_sim_ros.analysis.monitor import (
        NONSTATIONARY_FRACTION,
        WindowedMonitor,
        speed_variation,
    )
    # a ramp of 1 Hz/s at 25 Hz: the rates over the first and last fifths of a 1 s
    # window are 0.8 s apart: 0.8 Hz of 25.5 Hz, 3.1 %
    cols = _ramp_stream(25.0, 1.0, 1.0)
    n = FS
    k = n // 5
    want = (1.0 * (n - k) / FS) / (25.0 + 0.5 * (n - 1) / FS)
    assert speed_variation(cols["pinion_angle"]) == pytest.approx(want, rel=1e-4)
    mon = WindowedMonitor(GearSpec(58, 47), FS, window_s=1.0, hop_s=0.5)
    fast = _ramp_stream(25.0, 1.0, 3.0)
    slow = _ramp_stream(25.0, 0.01, 3.0)
    for cols, flagged in ((fast, True), (slow, False)):
        mon.reset()
        res = []
        for i in range(0, 3 * FS, 4096):
            blk = {c: v[i:i + 4096] for c, v in cols.items()}
            res += mon.feed(int(round(i * 1e9 / FS)) + (0 if flagged else 10 ** 10), blk).results
        assert res and all(r.nonstationary == flagged for r in res)
        assert all(abs(r.speed_variation) > NONSTATIONARY_FRACTION for r in res) == flagged


def test_a_steady_simulated_stream_is_not_flagged(cfg):
    from gear_sim_ros.analysis.indicators import GearSpec
    from gear_sim_ros.analysis.monitor import WindowedMonitor
    sim = GearboxSimulator(cfg.params, cfg.condition.with_(load_noise=0.1))
    sim.advance(FS)
    b = sim.advance(2 * FS)
    mon = WindowedMonitor(GearSpec(58, 47), FS, window_s=1.0, hop_s=0.5)
    cols = {c: b.column(c) for c in ACC_COLUMNS + ("pinion_angle",)}
    res = mon.feed(0, cols).results
    assert res and not any(r.nonstationary for r in res)
    assert all(abs(r.speed_variation) < 1e-2 for r in res)


# --- validation -------------------------------------------------------------------------------
@pytest.mark.parametrize("changes, text", [
    ({"speed_ramp_s": -1}, "speed_ramp_s = -1 is not allowed: must lie in [0, 3600]"),
    ({"speed_fluctuation_period_s": 0.01},
     "speed_fluctuation_period_s = 0.01 is not allowed: must lie in [0.05, 3600]"),
    ({"load_ripple_order": 0}, "load_ripple_order = 0 is not allowed: must lie in [0.1, 100]"),
    ({"load_noise_nm": 600}, "load_noise_nm = 600 is not allowed: must lie in [0, 500]"),
    ({"load_noise_bandwidth_hz": 2000},
     "load_noise_bandwidth_hz = 2000 is not allowed: must lie in [0.1, 1000]"),
    ({"speed_rpm": 100, "speed_fluctuation_rpm": 95},
     "speed_fluctuation_rpm = 95.0 is not allowed: must be <= speed_rpm - 10 = 90"),
])
def test_bad_values_give_one_line_naming_the_value_and_the_range(changes, text):
    with pytest.raises(ParameterError) as e:
        Condition().with_engineering(**changes)
    assert str(e.value).startswith(text) and "\n" not in str(e.value)


def test_a_fluctuation_the_running_ramp_cannot_hold_is_refused(cfg):
    sim = GearboxSimulator(cfg.params, cfg.condition.with_(speed=100 * RPM))
    before = sim.condition
    with pytest.raises(ParameterError, match=r"^speed_fluctuation_rpm = 95.0 is not allowed: "
                                             r"must be <= 90 during this ramp"):
        sim.set_condition(speed=3000 * RPM, speed_ramp=10.0, speed_fluctuation=95 * RPM)
    assert sim.condition == before and not sim.ramping


def test_a_bandwidth_beyond_the_sample_rate_is_refused(cfg):
    params = cfg.params.with_(sample_rate=2000.0)
    with pytest.raises(ParameterError, match=r"^load_noise_bandwidth_hz = 950.0 is not "
                                             r"allowed: must be below 0.45 x the sample rate"):
        GearboxSimulator(params, Condition(load_noise=1.0, load_noise_bandwidth=950.0))


def test_a_scenario_step_with_a_bad_value_is_one_line(cfg, tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("scenario:\n  - {time: 1.0, speed_rpm: 3000, speed_ramp_s: -2}\n")
    with pytest.raises(ConfigError) as e:
        Scenario.load(f, cfg.condition)
    assert str(e.value) == (f"{f}: step 1: speed_ramp_s = -2 is not allowed: must lie in "
                            "[0, 3600]")


def test_the_shipped_run_up_scenario_is_valid(cfg):
    from gear_sim_ros.config import config_dir
    sc = Scenario.load(config_dir() / "runup_scenario.yaml", cfg.condition)
    assert any("speed_ramp_s" in s.changes for s in sc.steps)
    assert any(s.changes.get("load_ripple_nm") for s in sc.steps)


def test_the_stream_refuses_what_the_simulator_would_refuse(cfg):
    """A live change (ROS parameter) is checked by the simulator too, before it is
    accepted: the noise filter at this sample rate, the fluctuation on this ramp."""
    sim = GearboxSimulator(cfg.params.with_(sample_rate=2000.0, substeps=32), cfg.condition)
    stream = VibrationStream(sim)
    with pytest.raises(ParameterError, match=r"^load_noise_bandwidth_hz = 950.0 is not "):
        stream.propose(load_noise_nm=1.0, load_noise_bandwidth_hz=950.0)
    stream.propose(load_noise_nm=1.0, load_noise_bandwidth_hz=850.0)
    assert sim.condition.load_noise == 0.0            # proposing changes nothing
