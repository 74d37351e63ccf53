"""Real gears: tooth deviations by accuracy grade, runout and load sharing.

Every reference is written here from the definitions, not from the package's
algebra: ISO 1328-1:1995's formulas for the tolerances; a slice-by-slice sum of
k0 (delta - e)^+ dl along every contact line, with the gap e computed point by
point from each tooth's deviations (the package integrates a quadratic gap in
closed form from a pair table); the quasi-static transmission error of an
eccentric wheel; the friction dissipation from the sliding speed.
"""

import math
import re
from pathlib import Path

import numpy as np
import pytest

from gear_sim_ros.physics import kernel as K
from gear_sim_ros.physics import loadshare
from gear_sim_ros.physics.deviations import (
    GearErrors,
    ToothDeviations,
    draw,
    hunting_turns,
    pair_table,
)
from gear_sim_ros.physics.geometry import GearGeometry
from gear_sim_ros.physics.mesh import contact_length_table
from gear_sim_ros.physics.model import Condition, nominal_normal_load, parameter_vector
from gear_sim_ros.physics.simulator import GearboxSimulator

FS = 51200.0
RPM = 2 * math.pi / 60


# --- ISO 1328-1:1995, written from the standard's grade-5 formulas -----------------
def _round_iso(v):
    if v > 10:
        return float(round(v))
    if v >= 5:
        return round(2 * v) / 2
    return round(10 * v) / 10


def iso_tolerances(q, mn, d, b):
    k = math.sqrt(2.0) ** (q - 5)
    fp = (0.3 * mn + 1.25 * math.sqrt(d) + 7) * k
    return {
        "f_pt": _round_iso((0.3 * (mn + 0.4 * math.sqrt(d)) + 4) * k),
        "F_p": _round_iso(fp),
        "F_a": _round_iso((3.2 * math.sqrt(mn) + 0.22 * math.sqrt(d) + 0.7) * k),
        "f_fa": _round_iso((2.5 * math.sqrt(mn) + 0.17 * math.sqrt(d) + 0.5) * k),
        "f_Ha": _round_iso((2 * math.sqrt(mn) + 0.14 * math.sqrt(d) + 0.5) * k),
        "F_b": _round_iso((0.1 * math.sqrt(d) + 0.63 * math.sqrt(b) + 4.2) * k),
        "f_b": _round_iso((0.07 * math.sqrt(d) + 0.45 * math.sqrt(b) + 3) * k),
        "F_r": _round_iso(0.8 * fp),
    }


def _geometry(z1, z2, mn, beta, b, eps=1.5):
    return GearGeometry.from_table(teeth_pinion=z1, teeth_gear=z2, normal_module_mm=mn,
                                   normal_pressure_angle_deg=20.0, helix_angle_deg=beta,
                                   face_width_mm=b, eps_alpha=eps, mass_pinion_kg=1.0,
                                   mass_gear_kg=1.0)


def _shape_range(slope, form):
    xi = np.linspace(-1, 1, 4001)
    return np.ptp(slope * xi / 2 + form * (xi ** 2 - 1 / 3))


@pytest.mark.parametrize("z1,z2,mn,beta,b", [
    (58, 47, 1.25, 27.0, 25.0),        # the paper's pair
    (21, 73, 4.0, 15.0, 60.0),         # an industrial reducer stage
    (90, 31, 0.8, 20.0, 8.0)])         # a small fine-module pair
@pytest.mark.parametrize("grade", [3, 6, 9])
def test_drawn_deviations_lie_within_the_grade_tolerances(z1, z2, mn, beta, b, grade):
    geom = _geometry(z1, z2, mn, beta, b)
    beyond, total, sd = 0, 0, []
    for seed in range(4):
        e = draw(geom, grade, seed)
        for wheel, z in ((e.pinion, z1), (e.gear, z2)):
            d = mn * z / math.cos(math.radians(beta))
            t = iso_tolerances(grade, mn, d, b)
            eps = 1e-9
            fpt = np.abs(wheel.single_pitch) * 1e6
            assert fpt.max() <= t["f_pt"] + eps
            assert np.ptp(wheel.cumulative_pitch) * 1e6 <= t["F_p"] + eps
            assert np.abs(wheel.profile_slope).max() * 1e6 <= t["f_Ha"] + eps
            assert np.abs(wheel.profile_form).max() * 1e6 <= t["f_fa"] + eps
            assert np.abs(wheel.helix_slope).max() * 1e6 <= t["f_b"] + eps
            assert np.abs(wheel.helix_form).max() * 1e6 <= t["f_b"] + eps
            for s, f in zip(wheel.profile_slope * 1e6, wheel.profile_form * 1e6, strict=True):
                assert _shape_range(s, f) <= t["F_a"] * (1 + 1e-3)
            for s, f in zip(wheel.helix_slope * 1e6, wheel.helix_form * 1e6, strict=True):
                assert _shape_range(s, f) <= t["F_b"] * (1 + 1e-3)
            # a pure eccentricity e gives a radial runout of 2 e
            assert 2 * wheel.eccentricity * 1e6 <= t["F_r"] + eps
            # the cumulative pitch closes over the revolution
            assert abs(wheel.single_pitch.sum()) < 1e-15
            beyond += int(np.count_nonzero(fpt > 0.75 * t["f_pt"]))
            total += z
            sd.append(np.std(wheel.profile_form * 1e6) / t["f_fa"])
    # mostly well inside: a quarter of the tolerance is the standard deviation drawn
    assert beyond / total < 0.05
    assert 0.15 < float(np.mean(sd)) < 0.3


def test_each_seed_is_an_individual_and_the_same_seed_the_same(cfg):
    g = cfg.params.geometry
    a, b, c = draw(g, 6, 1), draw(g, 6, 1), draw(g, 6, 2)
    assert np.array_equal(a.pinion.cumulative_pitch, b.pinion.cumulative_pitch)
    assert not np.allclose(a.pinion.cumulative_pitch, c.pinion.cumulative_pitch)
    assert hunting_turns(g) == 47


# --- load sharing: slice by slice, from the deviations' definitions -----------------
def _material(slope, form, xi):
    return slope * xi / 2 + form * (xi * xi - 1 / 3)


def _ref_lines(geom, errors, u, theta_p, theta_g, n):
    """Every contact line touching the path at mesh count u, sliced into n points across
    the face: (x, inside, gap [m] from the deviations' definitions, dl) per line."""
    z1, z2 = geom.teeth_pinion, geom.teeth_gear
    pbt, lp, b = geom.base_pitch, geom.path_length, geom.face_width
    bb, at = geom.base_helix_angle, geom.transverse_pressure_angle
    w = (np.arange(n) + 0.5) * b / n
    dl = b / n / math.cos(bb)
    p, g = errors.pinion, errors.gear
    for m in range(int(math.floor(u)) - 6, int(math.floor(u)) + 1):
        X = (u - m) * pbt
        x = X - w * math.tan(bb)
        inside = (x >= 0) & (x <= lp)
        if not inside.any():
            continue
        i, j = m % z1, m % z2
        mat = ((p.cumulative_pitch[i] - g.cumulative_pitch[j]) * math.cos(at)
               + _material(p.profile_slope[i], p.profile_form[i], 2 * x / lp - 1)
               + _material(g.profile_slope[j], g.profile_form[j], 1 - 2 * x / lp)
               + _material(p.helix_slope[i], p.helix_form[i], 2 * w / b - 1)
               + _material(g.helix_slope[j], g.helix_form[j], 2 * w / b - 1)
               + p.eccentricity * math.sin(theta_p + p.eccentricity_phase)
               + g.eccentricity * math.sin(theta_g + g.eccentricity_phase))
        yield x, inside, -math.cos(bb) * mat, dl


def ref_mesh(geom, errors, u, theta_p, theta_g, delta, k0, mu=0.0, n=20000):
    """(F, contact length, friction force on the pinion along +x) by slicing every line
    into n points across the face."""
    F = length = ff = 0.0
    for x, inside, gap, dl in _ref_lines(geom, errors, u, theta_p, theta_g, n):
        load = np.where(inside, k0 * np.maximum(delta - gap, 0.0), 0.0)
        F += load.sum() * dl
        length += np.count_nonzero(inside & (delta > gap)) * dl
        # sliding: V_s = w1 rho1 - w2 rho2 changes sign at the pitch point
        rho1 = geom.rho1_start + x
        rho2 = geom.line_of_action_length - rho1
        vs = rho1 - geom.teeth_pinion / geom.teeth_gear * rho2
        ff += -(mu * np.sign(vs) * load).sum() * dl
    return F, length, ff


@pytest.fixture(scope="module")
def grade8(cfg):
    return draw(cfg.params.geometry, 8, 3)


def _kernel_inputs(cfg, errors, friction="coulomb", mu=0.05):
    p = cfg.params
    cond = Condition(friction_model=friction, coulomb_mu_mode="fixed", coulomb_mu=mu)
    P = parameter_vector(p, cond, 4.9e8)
    loadshare.set_parameters(P, p.geometry, p.k0, errors, 0, 0.0, "entering")
    mom, _ = loadshare.friction_moments(p.geometry, friction, cond.lubricant, cond.speed,
                                        nominal_normal_load(p, cond), mu)
    return P, pair_table(p.geometry, errors), mom


def test_load_sharing_matches_the_slice_by_slice_reference(cfg, grade8):
    geom, k0 = cfg.params.geometry, cfg.params.k0
    P, dev, mom = _kernel_inputs(cfg, grade8)
    rng = np.random.default_rng(7)
    h = geom.teeth_pinion * hunting_turns(geom)
    partial = 0
    for _ in range(60):
        u = rng.uniform(0, h)
        tp, tg = rng.uniform(0, 2 * math.pi, 2)
        delta = rng.uniform(-10e-6, 25e-6)
        force, kc, ffr, _, _, loss = K._mesh_shared(u, tp, tg, delta, P, dev, mom)
        rF, rlen, rff = ref_mesh(geom, grade8, u, tp, tg, delta, k0, mu=0.05)
        scale = k0 * geom.mean_contact_length * 1e-6      # the force of 1 um on every line
        assert force == pytest.approx(rF, abs=2e-3 * scale + 1e-3 * rF)
        assert kc / k0 == pytest.approx(rlen, abs=2e-3 * geom.mean_contact_length)
        # friction reverses at the pitch line, so its net is a difference of large parts:
        # its tolerance is a fraction of mu F (the friction if it all pushed one way)
        assert ffr == pytest.approx(rff, abs=3e-3 * 0.05 * max(rF, scale))
        partial += 0.02 < loss < 0.98
    assert partial >= 10             # the draw tests partial contact, not only all or none


def test_without_deviations_the_contact_length_is_the_closed_form(cfg):
    geom, k0 = cfg.params.geometry, cfg.params.k0
    ideal = GearErrors(ToothDeviations.ideal(58), ToothDeviations.ideal(47))
    P, dev, mom = _kernel_inputs(cfg, ideal, friction="none")
    angle, length = contact_length_table(geom, per_mesh=64)
    for a, L in zip(angle[::37], length[::37], strict=True):
        u = a * 58 / (2 * math.pi)
        force, kc, *_ = K._mesh_shared(u, 0.0, 0.0, 2e-6, P, dev, mom)
        assert kc == pytest.approx(k0 * L, rel=1e-9)
        assert force == pytest.approx(k0 * L * 2e-6, rel=1e-9)


def _one_low_tooth(tooth=20, pitch_um=-6.0):
    pin = ToothDeviations.ideal(58)
    cum = np.zeros(58)
    cum[tooth] = pitch_um * 1e-6
    pin = ToothDeviations(cum, pin.profile_slope, pin.profile_form, pin.helix_slope,
                          pin.helix_form)
    return GearErrors(pin, ToothDeviations.ideal(47))


def _static_deflection(p, F, TE):
    """delta_n from the transmission error with the bearings' static deflections."""
    g = p.geometry
    cb, sb = math.cos(g.base_helix_angle), math.sin(g.base_helix_angle)
    ky = 1 / p.bearing_stiffness_pinion[1] + 1 / p.bearing_stiffness_gear[1]
    kz = 1 / p.bearing_stiffness_pinion[2] + 1 / p.bearing_stiffness_gear[2]
    return cb * TE - cb * cb * F * ky - sb * sb * F * kz


def test_a_low_tooth_leaves_contact_and_the_quasi_static_force_is_the_reference(cfg):
    """Pinion tooth 20 stands 6 um behind (its gap, 5.0 um on the normal, is over three
    times the 1.5 um static deflection at 20 N m): over its whole mesh cycle at 30 rpm
    (quasi-static: 29 Hz mesh against kHz modes) the simulated mesh force equals the
    reference's at the simulated deflection within 1 %, and the tooth is out of contact."""
    errors = _one_low_tooth()
    p = cfg.params.with_(deviations=errors)
    cond = Condition(friction_model="none", speed=30 * RPM)
    sim = GearboxSimulator(p, cond, fast_path=False)
    n = int(1.0 * FS)
    b = sim.advance(n)
    theta = np.unwrap(b.column("pinion_angle"))
    theta -= 2 * math.pi * round(theta[0] / (2 * math.pi))      # from 0, not 2 pi - 0
    u = theta * 58 / (2 * math.pi)
    F, TE = b.column("mesh_force"), b.column("transmission_error")
    delta = _static_deflection(p, F, TE)
    cycle = np.flatnonzero((u > 20.05) & (u < 20 + 4.5))      # tooth 20's lines in the path
    assert cycle.size > 5000
    worst = 0.0
    out_of_contact = 0
    for k in cycle[::97]:
        rF, rlen, _ = ref_mesh(p.geometry, errors, u[k], 0.0, 0.0, delta[k], p.k0)
        worst = max(worst, abs(F[k] - rF) / F[k])
        # the low tooth's own line carries nothing
        alone = ref_mesh(p.geometry, _one_low_tooth(pitch_um=0.0), u[k], 0, 0, delta[k], p.k0)
        out_of_contact += rlen < alone[1] - 1e-3
    assert worst < 0.01
    assert out_of_contact > 0.8 * len(cycle[::97])
    assert b.column("contact_loss")[cycle].max() > 0.1


def test_an_eccentricity_is_the_quasi_static_transmission_error_at_its_shaft_rate(cfg):
    """Eccentricities of 10 um (pinion) and 6 um (gear): at 120 rpm the transmission
    error (rb1 theta_p - rb2 theta_g, on the line of action) has a component at each
    wheel's shaft rate equal to its eccentricity (its projection on the line of action
    swings by +-E) within 2 %."""
    # ideal teeth, the runout given as a parameters file gives it
    p = cfg.params.with_(eccentricity_pinion_um=10.0, eccentricity_gear_um=6.0,
                         eccentricity_pinion_phase_deg=math.degrees(0.4),
                         eccentricity_gear_phase_deg=math.degrees(2.1))
    assert p.accuracy_grade == "ideal" and not p.gear_errors.pinion.profile_slope.any()
    sim = GearboxSimulator(p, Condition(friction_model="none", speed=120 * RPM),
                           fast_path=False)
    sim.advance(int(0.3 * FS))
    b = sim.advance(int(1.5 * FS))              # three pinion revolutions
    tp, tg = b.column("pinion_angle"), b.column("gear_angle")
    te = b.column("transmission_error")
    A = np.stack([np.sin(tp), np.cos(tp), np.sin(tg), np.cos(tg), np.ones_like(tp)], axis=1)
    c, *_ = np.linalg.lstsq(A, te, rcond=None)
    assert math.hypot(c[0], c[1]) == pytest.approx(10e-6, rel=0.02)
    assert math.hypot(c[2], c[3]) == pytest.approx(6e-6, rel=0.02)



def _friction_power(geom, errors, u, theta_p, theta_g, delta, k0, mu, speed, n=20000):
    """Friction loss [W]: mu times each point's load times its sliding speed
    |w1 rho1 - w2 rho2|, summed over the lines by slices (as ref_mesh)."""
    total = 0.0
    for x, inside, gap, dl in _ref_lines(geom, errors, u, theta_p, theta_g, n):
        load = np.where(inside, k0 * np.maximum(delta - gap, 0.0), 0.0)
        rho1 = geom.rho1_start + x
        rho2 = geom.line_of_action_length - rho1
        vs = speed * (rho1 - geom.teeth_pinion / geom.teeth_gear * rho2)
        total += (mu * load * np.abs(vs)).sum() * dl
    return total


def test_the_power_balance_closes_with_deviations_and_friction(cfg):
    """Motor power minus load power (the PI drive's integral state holds the surplus
    torque) equals the friction loss, computed here point by point from each line's load
    at the simulated deflection times mu |V_s|, averaged over one hunting period (the
    vibration's damping losses are below 1 % of it)."""
    p = cfg.params.with_(accuracy_grade="6", gear_seed=2)
    errors, g = p.gear_errors, p.geometry
    mu = 0.05
    cond = Condition(friction_model="coulomb", coulomb_mu_mode="fixed", coulomb_mu=mu)
    sim = GearboxSimulator(p, cond, fast_path=False)
    sim.advance(int(1.0 * FS))
    h = g.teeth_pinion * hunting_turns(g)
    per = hunting_turns(g) * 2048                 # one hunting period at 1500 rpm
    cb, sb = math.cos(g.base_helix_angle), math.sin(g.base_helix_angle)
    tm, loss = [], []
    for _ in range(240):
        sim.advance(per // 240)
        y, clock = sim.state, sim._clock
        theta_p = clock[K.C_PINION] * 2 * math.pi + y[1]
        u = ((clock[K.C_REV] + clock[K.C_PINION]) * g.teeth_pinion
             + y[1] * g.teeth_pinion / (2 * math.pi)) % h
        delta = cb * (g.base_radius_pinion * y[1] - g.base_radius_gear * y[2] + y[6] - y[7]) \
            + sb * (y[8] - y[9])
        tm.append(y[0])
        loss.append(_friction_power(g, errors, u, theta_p,
                                    clock[K.C_GEAR] * 2 * math.pi + y[2], delta, p.k0, mu,
                                    cond.speed))
    surplus = -sim._P[K.P_KI] * np.mean(tm) * cond.speed
    assert 1.0 < np.mean(loss) < 200.0
    assert surplus == pytest.approx(np.mean(loss), rel=0.02)


def test_a_simulator_process_with_a_grade_publishes_its_gears(tmp_path):
    """``-p gears.accuracy_grade:=6`` (a number on the command line) starts a grade-6
    pair in another process; its latched gearbox/gear_errors equals the draw, and the
    condition carries the grade and seed."""
    import os
    import signal
    import subprocess
    import sys

    from ros_graph import Graph
    from sensor_msgs.msg import PointCloud2

    from gear_sim_ros.config.files import load_config
    from gear_sim_ros.ros.qos import CONDITION_QOS, LATCHED_QOS
    from gear_sim_ros.table import read_columns
    root = Path(__file__).resolve().parents[1]
    env = dict(os.environ, PYTHONPATH=str(root))
    g = Graph()
    got = {}
    node = g.node("gears_probe")
    node.create_subscription(PointCloud2, "gearbox/gear_errors",
                             lambda m: got.setdefault("errors", read_columns(m)), LATCHED_QOS)
    node.create_subscription(PointCloud2, "gearbox/condition",
                             lambda m: got.setdefault("cond", read_columns(m)), CONDITION_QOS)
    sim = subprocess.Popen([sys.executable, "-m", "gear_sim_ros.cli", "simulator", "--ros-args",
                            "-p", "gears.accuracy_grade:=6", "-p", "gears.gear_seed:=5",
                            # long enough for any discovery: stopped once both came
                            "-p", "duration_s:=300.0", "-p", "settle_s:=0.0"],
                           cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)
    try:
        if not g.spin_until(lambda: len(got) == 2, timeout=120):
            sim.kill()
            raise AssertionError("no gear errors and condition within 120 s; the simulator "
                                 "said: " + sim.communicate(timeout=30)[1][-3000:])
        sim.send_signal(signal.SIGINT)              # a clean stop: exit 0
        out, err = sim.communicate(timeout=120)
    finally:
        if sim.poll() is None:
            sim.kill()
        g.close()
    assert sim.returncode == 0, err
    want = draw(load_config().params.geometry, 6, 5)
    e = got["errors"]
    pinion = e["wheel"] == 0
    np.testing.assert_allclose(e["cumulative_pitch_um"][pinion],
                               want.pinion.cumulative_pitch * 1e6, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(e["helix_form_um"][~pinion], want.gear.helix_form * 1e6,
                               rtol=1e-6, atol=1e-6)
    assert got["cond"]["accuracy_grade"][0] == 6 and got["cond"]["gear_seed"][0] == 5


def test_values_given_per_tooth_replace_the_draw_quantity_by_quantity(tmp_path):
    """A parameters file's per-tooth list and eccentricity replace those of the drawn
    individual; every other quantity stays the draw's; a bad list is refused with one
    line naming the parameter (and the tooth), not drawn around."""
    import yaml

    from gear_sim_ros.config.errors import ConfigError
    from gear_sim_ros.config.files import load_config
    slope = [0.1 * k - 2.0 for k in range(58)]
    pitch = [3.0] * 57 + [60.0]              # one tooth 57 um ahead of the others

    def cfg_with(**gears):
        f = tmp_path / "p.yaml"
        f.write_text(yaml.safe_dump({"gear_simulator": {"ros__parameters": {"gears": {
            "accuracy_grade": 6, "gear_seed": 4, **gears}}}}))
        return load_config(f).params
    p = cfg_with(pinion_profile_slope_um=slope, gear_cumulative_pitch_um=pitch[:47],
                 eccentricity_gear_um=0.0)
    e, d = p.gear_errors, draw(p.geometry, 6, 4)
    np.testing.assert_array_equal(e.pinion.profile_slope, np.array(slope) * 1e-6)
    want = np.array(pitch[:47]) - np.mean(pitch[:47])
    np.testing.assert_allclose(e.gear.cumulative_pitch * 1e6, want, atol=1e-9)
    assert e.gear.eccentricity == 0.0 and e.pinion.eccentricity == d.pinion.eccentricity > 0
    assert e.gear.eccentricity_phase == d.gear.eccentricity_phase
    for q in ("cumulative_pitch", "profile_form", "helix_slope", "helix_form"):
        np.testing.assert_array_equal(getattr(e.pinion, q), getattr(d.pinion, q))
    np.testing.assert_array_equal(e.gear.profile_slope, d.gear.profile_slope)
    # ideal gears given only zeros are the ideal gears (the paper's table): zeros, a phase
    # of no eccentricity, the same position for every tooth (nothing once its mean is gone)
    for nothing in ({"pinion_helix_form_um": [0.0] * 58}, {"eccentricity_gear_phase_deg": 30.0},
                    {"gear_cumulative_pitch_um": [4.0] * 47}):
        assert cfg_with(accuracy_grade="ideal", **nothing).gear_errors is None, nothing
    assert cfg_with(accuracy_grade="ideal", eccentricity_gear_um=1.0).gear_errors is not None
    for bad, says in (({"pinion_helix_form_um": [1.0] * 47},
                       "pinion_helix_form_um = a list of 47 numbers is not allowed: the pinion "
                       "has 58 teeth, one number each"),
                      ({"pinion_helix_form_um": {"a": 1.0}}, "a list of 58 numbers is needed"),
                      ({"gear_profile_form_um": [0.0] * 46 + [600.0]},
                       "gear_profile_form_um[46] = 600.0 is not allowed: must lie in "
                       "[-500, 500]"),
                      ({"eccentricity_pinion_um": -2.0}, "must lie in [0, 500]"),
                      ({"gear_helix_slope_um": "abc"}, "a list of 47 numbers")):
        with pytest.raises(ConfigError, match=re.escape(says)) as err:
            cfg_with(**bad)
        assert "\n" not in str(err.value) and next(iter(bad)) in str(err.value)


def test_a_dataset_spec_puts_the_grade_on_its_grid(tmp_path):
    """accuracy_grade and gear_seed in a spec: each case its own individual, in its
    manifest row and its recording."""
    from test_dataset import write_spec

    from gear_sim_ros.dataset.spec import load_spec
    spec = write_spec(tmp_path / "spec.yaml", {
        "seed": 1, "duration_s": 0.2, "settle_s": 0.0, "scenario": "none",
        "grid": {"accuracy_grade": ["ideal", 5, 9]}, "base": {"gear_seed": 3}})
    rows = load_spec(spec).rows
    assert [r["parameters"]["gears"] for r in rows] == [
        {"accuracy_grade": "ideal", "gear_seed": 3}, {"accuracy_grade": "5", "gear_seed": 3},
        {"accuracy_grade": "9", "gear_seed": 3}]
    assert "accuracy_grade" not in rows[0]["condition"]


def test_a_dataset_spec_gives_a_runout_and_its_manifest_names_it(tmp_path):
    """An eccentricity on a spec's grid, on ideal teeth: each case's manifest row names its
    value, and the case with one is a real gear pair (its file's gear_errors say so)."""
    from gear_sim_ros import dataset as D
    rows = D.parse_spec({"seed": 1, "duration_s": 0.2, "settle_s": 0.0, "scenario": "none",
                         "grid": {"eccentricity_gear_um": [0.0, 8.0]},
                         "base": {"eccentricity_gear_phase_deg": 30.0}}, "t")
    assert D.run_dataset(rows, tmp_path / "ds", workers=0).ok
    ds = D.load(tmp_path / "ds")
    m = ds.rows()
    assert [r["eccentricity_gear_um"] for r in m] == [0.0, 8.0]
    assert {r["accuracy_grade"] for r in m} == {"ideal"}
    assert all(r["eccentricity_gear_phase_deg"] == 30.0 for r in m)
    from gear_sim_ros.recording.reader import iter_messages
    from gear_sim_ros.table import read_columns
    for r, want in zip(m, (0.0, 8.0), strict=True):
        (*_, msg), = iter_messages(tmp_path / "ds" / r["file"], ["/gearbox/gear_errors"])
        e = read_columns(msg)
        gear = e["wheel"] == 1
        np.testing.assert_array_equal(e["eccentricity_um"][gear], want)
        assert not e["eccentricity_um"][~gear].any() and not e["cumulative_pitch_um"].any()
    assert m[0]["separation_samples"] == 0


def test_the_two_integrators_are_one_body():
    """kernel.advance_ideal and advance_shared differ only in their right-hand side."""
    import inspect
    ideal = inspect.getsource(K.advance_ideal.py_func)
    shared = inspect.getsource(K.advance_shared.py_func)
    assert shared.replace("advance_shared", "advance_ideal").replace(
        "_stage_shared", "_stage_ideal") == ideal


def test_zero_deviations_through_load_sharing_are_the_ideal_gears(cfg):
    """All-zero deviations take the load-sharing path; they give the ideal gears' mesh
    lines within the Hertzian band averaging that only the ideal tables apply (its
    sinc: -0.05 % on the first mesh harmonic, -0.5 % on the third; 1 % allowed)."""
    from gear_sim_ros.analysis.spectrum import line_amplitudes
    zero = GearErrors(ToothDeviations.ideal(58), ToothDeviations.ideal(47))
    cond = Condition(friction_model="none")
    out = []
    for p in (cfg.params, cfg.params.with_(deviations=zero)):
        sim = GearboxSimulator(p, cond, fast_path=False)
        sim.advance(int(0.3 * FS))
        b = sim.advance(4 * 2048)
        fm = 58 * 25.0
        out.append(line_amplitudes(b.column("pinion_y")[None, :], FS,
                                   np.array([fm, 2 * fm, 3 * fm]))[0])
        assert b.column("contact_loss").max() == 0.0
    np.testing.assert_allclose(out[1], out[0], rtol=0.01)


def test_pitch_deviations_give_the_healthy_mesh_lines_shaft_rate_sidebands(cfg):
    """Ideal gears: the sidebands of the mesh line at the pinion's and the gear's shaft
    rates are round-off (< 1e-8 of the line); a grade-6 pair's are a sizeable fraction
    of it (> 1e-2), from its tooth-to-tooth deviations and runout."""
    from gear_sim_ros.analysis.spectrum import line_amplitudes
    fp = 25.0
    fg, fm = fp * 58 / 47, 58 * fp
    f = np.array([fm, fm - fp, fm + fp, fm - fg, fm + fg])
    ratios = {}
    for grade in ("ideal", "6"):
        sim = GearboxSimulator(cfg.params.with_(accuracy_grade=grade), Condition(),
                               fast_path=False)
        sim.advance(int(0.3 * FS))
        b = sim.advance(47 * 2048)                 # one hunting period
        a = line_amplitudes(b.column("pinion_y")[None, :], FS, f)[0]
        ratios[grade] = a[1:] / a[0]
    assert ratios["ideal"].max() < 1e-8
    assert ratios["6"].max() > 1e-2
