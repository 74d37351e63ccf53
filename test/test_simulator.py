import math

import numpy as np
import pytest

from gear_sim_ros.analysis.spectrum import line_amplitudes, synchronous_length
from gear_sim_ros.errors import ParameterError
from gear_sim_ros.physics.model import Condition, nominal_normal_load
from gear_sim_ros.physics.simulator import GearboxSimulator, SimBlock

FS = 51200.0


@pytest.fixture(scope="module")
def params(cfg):
    return cfg.params


def settled(params, settle=0.3, **cond):
    sim = GearboxSimulator(params, Condition(**cond))
    sim.advance(int(settle * FS))
    return sim


def sync_n(params):
    return synchronous_length(FS, 25.0, params.geometry.teeth_pinion,
                              params.geometry.teeth_gear)


def test_oloa_response_is_exactly_zero_without_friction(params):
    sim = GearboxSimulator(params, Condition(friction_model="none", severity=1.0))
    b = sim.advance(20000)
    assert not np.any(b.column("pinion_x")) and not np.any(b.column("gear_x"))
    assert not np.any(b.column("friction_force"))


@pytest.mark.parametrize("model", ["coulomb", "ehl"])
def test_oloa_response_is_driven_by_friction(params, model):
    b = settled(params, friction_model=model, severity=0.0).advance(20000)
    px, gx = b.column("pinion_x"), b.column("gear_x")
    assert np.std(px) > 1e-3 and np.std(gx) > 1e-3
    # equal and opposite friction on the two wheels: the x motions are opposite in sign
    assert np.corrcoef(px, gx)[0, 1] < -0.5


def test_mean_speed_ratio_is_z1_over_z2(params):
    sim = settled(params, severity=1.0)
    b = sim.advance(sync_n(params))
    ratio = b.column("gear_speed").mean() / b.column("pinion_speed").mean()
    assert ratio == pytest.approx(58 / 47, rel=1e-6)
    assert b.column("pinion_speed").mean() == pytest.approx(1500 * 2 * math.pi / 60, rel=1e-5)


def test_static_deflection_is_load_over_stiffness(params):
    cond = Condition(friction_model="none")
    sim = GearboxSimulator(params, cond)
    sim.advance(int(0.3 * FS))
    b = sim.advance(sync_n(params))
    fn0 = nominal_normal_load(params, cond)
    fn = b.column("mesh_force")
    assert fn.mean() == pytest.approx(fn0, rel=2e-3)
    # the mean normal deflection is F_n0 / K_m (K_m swings only ~1 %)
    delta = fn / b.column("mesh_stiffness")     # = K delta / K, damping part averages out
    assert delta.mean() == pytest.approx(fn0 / np.mean(sim.table.mesh_stiffness), rel=2e-3)
    assert 1e-6 < delta.mean() < 2e-6           # about 1.5 um for 725 N on 4.9e8 N/m


def test_spectrum_has_mesh_line_and_sidebands_only_with_breakage(params):
    n = sync_n(params)
    fr, fm = 25.0, 58 * 25.0
    freqs = [fm - fr, fm, fm + fr, 2 * fm, 3 * fm]
    out = {}
    for sev in (0.0, 1.0):
        b = settled(params, friction_model="ehl", severity=sev).advance(n)
        out[sev] = line_amplitudes(b.column("pinion_y"), FS, freqs)
        if sev == 0.0:
            # a healthy pair vibrates at the mesh harmonics only: every line above
            # 1 % of the largest sits at a multiple of z1 f_r
            from gear_sim_ros.analysis.spectrum import amplitude_spectrum
            f, a = amplitude_spectrum(b.column("pinion_y"), FS, win="rect")
            strong = f[a > 0.01 * a.max()]
            assert strong.size >= 3
            assert np.allclose(strong / fm, np.round(strong / fm), atol=1e-9)
    healthy, broken = out[0.0], out[1.0]
    assert healthy[1] > 0.1
    assert max(healthy[0], healthy[2]) < 1e-6 * healthy[1]
    assert min(broken[0], broken[2]) > 3e-3 * broken[1]


def test_joined_blocks_equal_one_run_bit_for_bit(params):
    cond = Condition(friction_model="ehl", severity=0.5, sensor_noise=0.2)
    a = GearboxSimulator(params, cond, seed=7)
    b = GearboxSimulator(params, cond, seed=7)
    one = a.advance(6000)
    parts = SimBlock.concatenate([b.advance(n) for n in (1, 999, 1024, 3976)])
    assert np.array_equal(one.acc, parts.acc)
    assert np.array_equal(one.truth, parts.truth)
    assert parts.start_index == 0 and b.sample_index == 6000


def test_noise_is_seeded(params):
    cond = Condition(sensor_noise=0.5)
    a = GearboxSimulator(params, cond, seed=1).advance(4000).acc
    b = GearboxSimulator(params, cond, seed=1).advance(4000).acc
    c = GearboxSimulator(params, cond, seed=2).advance(4000).acc
    clean = GearboxSimulator(params, cond.with_(sensor_noise=0.0), seed=1).advance(4000).acc
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.std(a - clean) == pytest.approx(0.5, rel=0.03)


def test_condition_change_keeps_state_continuous(params):
    sim = settled(params, 0.2, friction_model="ehl", severity=0.0)
    before = sim.advance(2000)
    y0 = sim.state
    sim.set_condition(severity=1.0, friction_model="coulomb", viscosity=0.08)
    assert np.array_equal(sim.state, y0)        # nothing jumps at the boundary
    after = sim.advance(4000)
    # the new condition acts from the next sample: stiffness dips appear
    k_before, k_after = before.column("mesh_stiffness"), after.column("mesh_stiffness")
    assert k_after.min() < 0.8 * k_before.min()
    # velocities are continuous: the last step before and the first after are alike
    w = np.concatenate([before.column("pinion_speed"), after.column("pinion_speed")])
    jumps = np.abs(np.diff(w))
    assert jumps[1999] < 5 * np.median(jumps[:1999]) + 1e-9


def test_speed_change_keeps_actual_speed_and_converges(params):
    sim = settled(params, 0.2)
    w_old = sim.advance(100).column("pinion_speed")[-1]
    sim.set_condition(speed=1200 * 2 * math.pi / 60)
    w_new = sim.advance(1).column("pinion_speed")[0]
    assert w_new == pytest.approx(w_old, rel=1e-3)          # no jump in actual speed
    sim.advance(int(2.0 * FS))                              # the drive brings it down
    w = sim.advance(int(0.2 * FS)).column("pinion_speed").mean()
    assert w == pytest.approx(1200 * 2 * math.pi / 60, rel=1e-3)


def test_invalid_condition_is_rejected_and_nothing_changes(params):
    sim = GearboxSimulator(params, Condition())
    before = sim.condition
    table = sim.table
    for bad in (dict(severity=1.5), dict(friction_model="wet"), dict(speed=-1.0),
                dict(broken_tooth=58), dict(viscosity=0.0)):
        with pytest.raises(ParameterError):
            sim.set_condition(**bad)
        assert sim.condition is before and sim.table is table


def test_too_few_substeps_is_refused_with_the_minimum(params):
    stiff = params.with_(bearing_stiffness_pinion=(1e11, 1e11, 1e11), substeps=1)
    with pytest.raises(ParameterError, match=r"substeps = 1 .*at least \d+ RK4 steps"):
        GearboxSimulator(stiff, Condition())


def test_table_rebuild_is_fast_enough_to_switch_between_blocks(params):
    import time
    sim = GearboxSimulator(params, Condition())
    sim.set_condition(severity=0.5)          # warm
    t = time.perf_counter()
    for s in (1.0, 0.25, 0.75):
        sim.set_condition(severity=s)
    per = (time.perf_counter() - t) / 3
    # target 50 ms; generous bound here, the benchmark prints the real figure
    assert per < 0.5


def test_each_condition_change_is_labelled_with_its_own_coulomb_mu(cfg, tmp_path):
    """Two changes inside one block: each row carries the mu of its own tables (v0.1
    labelled both with the block's last one)."""
    from gear_sim_ros.config.scenario import Scenario
    from gear_sim_ros.physics.simulator import GearboxSimulator
    from gear_sim_ros.physics.stream import VibrationStream
    f = tmp_path / "s.yaml"
    f.write_text("scenario:\n  - {time: 0.001, friction_model: coulomb, coulomb_mu_mode: fixed, "
                 "coulomb_mu: 0.03}\n"
                 "  - {time: 0.002, coulomb_mu: 0.05}\n")
    sim = GearboxSimulator(cfg.params, cfg.condition)
    stream = VibrationStream(sim, Scenario.load(f, cfg.condition).steps)
    changes = stream.next_block(512).changes          # 10 ms: both changes inside
    assert [round(c[0] / sim.params.sample_rate, 4) for c in changes] == [0.0, 0.001, 0.002]
    assert [c[1].friction_model for c in changes] == ["ehl", "coulomb", "coulomb"]
    assert changes[1][2] == pytest.approx(0.03) and changes[2][2] == pytest.approx(0.05)


# --- contact loss, breakage shape, per-direction bearing damping, the drive's mode -----------
def test_contact_loss_is_counted_and_the_default_has_none(params):
    rpm = 2 * math.pi / 60
    sim = GearboxSimulator(params, Condition())
    sim.advance(int(0.5 * FS))
    sim.set_condition(speed=1000 * rpm)          # the drive brakes the train
    sim.advance(int(0.5 * FS))
    assert sim.contact_loss_samples == 0 and sim.first_contact_loss_index is None
    # the same braking at 0.5 N m: the gear side's inertia needs more braking torque
    # than the load gives (about (I_g + I_l) r alpha = 4.9 N m at the PI loop's
    # initial deceleration), so the mesh would have to pull: F_n < 0
    sim = GearboxSimulator(params, Condition(load_torque=0.5))
    sim.advance(int(0.5 * FS))
    assert sim.contact_loss_samples == 0
    sim.set_condition(speed=1000 * rpm)
    b = sim.advance(int(0.5 * FS))
    negative = np.flatnonzero(b.column("mesh_force") < 0)
    assert negative.size > 0
    assert sim.contact_loss_samples == negative.size
    assert sim.first_contact_loss_index == b.start_index + negative[0]


@pytest.mark.parametrize("shape", ["leaving", "tip", "uniform"])
def test_breakage_shape_switches_live_and_builds_its_table(params, shape):
    from gear_sim_ros.physics.mesh import build_mesh_table
    sim = settled(params, severity=0.5)
    before = sim.table.mesh_stiffness.copy()
    sim.set_condition(breakage_shape=shape)
    cond = sim.condition
    want = build_mesh_table(params.geometry, k0=params.k0, friction_model=cond.friction_model,
                            lubricant=cond.lubricant, pinion_speed=cond.speed,
                            normal_load=nominal_normal_load(params, cond), severity=0.5,
                            breakage_shape=shape, per_mesh=params.table_per_mesh)
    assert np.array_equal(sim.table.mesh_stiffness, want.mesh_stiffness)
    assert not np.allclose(sim.table.mesh_stiffness, before)
    b = sim.advance(2000)
    assert np.all(np.isfinite(b.acc))
    with pytest.raises(ParameterError, match="breakage_shape"):
        sim.set_condition(breakage_shape="chipped")
    assert sim.condition.breakage_shape == shape


def test_bearing_damping_is_per_direction(params):
    from gear_sim_ros.physics import kernel as K
    from gear_sim_ros.physics.model import parameter_vector
    zp, zg = (0.02, 0.05, 0.08), (0.03, 0.06, 0.11)
    kp, kg = (1.3e8, 2.1e8, 0.7e8), (0.9e8, 1.6e8, 2.7e8)
    p = params.with_(bearing_damping_ratio_pinion=list(zp), bearing_damping_ratio_gear=zg,
                     bearing_stiffness_pinion=kp, bearing_stiffness_gear=kg)
    assert p.bearing_damping_ratio_pinion == zp          # lists are stored as tuples
    P = parameter_vector(p, Condition(), 4.9e8)
    mp, mg = params.geometry.mass_pinion, params.geometry.mass_gear
    for i, (_ik, ic) in enumerate(((K.P_KX1, K.P_CX1), (K.P_KY1, K.P_CY1), (K.P_KZ1, K.P_CZ1))):
        assert P[ic] == pytest.approx(2 * zp[i] * math.sqrt(kp[i] * mp), rel=1e-12)
    for i, (_ik, ic) in enumerate(((K.P_KX2, K.P_CX2), (K.P_KY2, K.P_CY2), (K.P_KZ2, K.P_CZ2))):
        assert P[ic] == pytest.approx(2 * zg[i] * math.sqrt(kg[i] * mg), rel=1e-12)
    # without friction the x (OLOA) bearings are single oscillators:
    # f = sqrt(k/m) sqrt(1 - zeta^2) / (2 pi), each with its own zeta
    f = GearboxSimulator(p, Condition(friction_model="none")).natural_frequencies()
    for k, m, z in ((kp[0], mp, zp[0]), (kg[0], mg, zg[0])):
        fx = math.sqrt(k / m) * math.sqrt(1 - z * z) / (2 * math.pi)
        assert np.min(np.abs(f - fx)) < 1e-6 * fx
    for bad in ([0.05, 0.05], [0.05, 0.05, 1.5]):
        with pytest.raises(ParameterError, match="bearing_damping_ratio_gear"):
            params.with_(bearing_damping_ratio_gear=bad)


def test_the_lowest_mode_is_the_speed_controller(params):
    sim = GearboxSimulator(params, Condition())
    # the PI loop on the rigid train, tuned to damping 0.7 at its bandwidth: the
    # closed loop J s^2 + KP s + KI has the damped frequency f_c sqrt(1 - 0.7^2)
    want = params.speed_control_bandwidth_hz * math.sqrt(1 - 0.7 ** 2)
    assert sim.speed_controller_mode() == pytest.approx(want, rel=0.01)
    every = sim.natural_frequencies()
    structural = sim.natural_frequencies(speed_controller=False)
    assert every[0] == pytest.approx(want, rel=0.01)
    assert structural.size == every.size - 1 and structural.min() > 100.0
