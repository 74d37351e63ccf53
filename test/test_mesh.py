import math

import numpy as np
import pytest

from gear_sim_ros.errors import ParameterError
from gear_sim_ros.physics.friction import Lubricant
from gear_sim_ros.physics.mesh import build_mesh_table, contact_length_table

LUB = Lubricant(viscosity=0.05, roughness=0.5e-6)
SPEED = 1500 * 2 * math.pi / 60


def table(geom, **kw):
    args = dict(k0=1.07e10, friction_model="ehl", lubricant=LUB, pinion_speed=SPEED,
                normal_load=724.5)
    args.update(kw)
    return build_mesh_table(geom, **args)


def test_mean_contact_length_is_b_eps_alpha_over_cos_beta_b(geom):
    expected = geom.face_width * geom.eps_alpha / math.cos(geom.base_helix_angle)
    _, L = contact_length_table(geom)
    assert L.mean() == pytest.approx(expected, rel=1e-3)
    # band averaging keeps the mean (it is a moving average over the revolution)
    assert table(geom).contact_length.mean() == pytest.approx(expected, rel=1e-3)


def test_healthy_contact_length_swings_about_one_percent(geom):
    _, L = contact_length_table(geom)
    # physics notes: 45.30 to 46.35 mm for this pair
    assert L.min() * 1e3 == pytest.approx(45.30, abs=0.02)
    assert L.max() * 1e3 == pytest.approx(46.35, abs=0.02)


def test_healthy_mesh_is_periodic_in_the_mesh_period(geom):
    t = table(geom, per_mesh=64)
    k = t.mesh_stiffness.reshape(geom.teeth_pinion, 64)
    assert np.allclose(k, k[0], rtol=1e-9)


@pytest.mark.parametrize("severity", [0.25, 0.5, 1.0])
def test_broken_tooth_loses_exactly_its_share_of_line(geom, severity):
    per_mesh = 128
    _, healthy = contact_length_table(geom, per_mesh=per_mesh)
    _, broken = contact_length_table(geom, severity=severity, per_mesh=per_mesh)
    dx = geom.base_pitch / per_mesh                      # line-of-action travel per point
    lost = np.sum(healthy - broken) * dx
    # the tooth's line loses the x-extent severity * span for the whole path crossing:
    # lost area = path_length * severity * span / sin(beta_b)
    expected = geom.path_length * severity * geom.line_span / math.sin(geom.base_helix_angle)
    assert lost == pytest.approx(expected, rel=2e-3)
    assert np.all(broken <= healthy + 1e-15)


def test_broken_tooth_dip_lasts_its_contact_and_no_longer(geom):
    per_mesh = 128
    _, healthy = contact_length_table(geom, per_mesh=per_mesh)
    angle, broken = contact_length_table(geom, severity=1.0, broken_tooth=10, per_mesh=per_mesh)
    changed = np.nonzero(np.abs(healthy - broken) > 1e-12)[0]
    periods = (changed.max() - changed.min() + 1) / per_mesh
    assert periods == pytest.approx(geom.eps_alpha + geom.eps_beta, abs=2.0 / per_mesh)
    assert changed.min() == pytest.approx(10 * per_mesh, abs=1)


def test_friction_tables_vanish_without_friction(geom):
    t = table(geom, friction_model="none", severity=1.0)
    assert not np.any(t.phi_f) and not np.any(t.phi_p) and not np.any(t.phi_g)


def test_coulomb_mu_defaults_to_mean_ehl(geom):
    from gear_sim_ros.physics.friction import mean_ehl_mu
    t = table(geom, friction_model="coulomb")
    assert t.coulomb_mu == pytest.approx(
        mean_ehl_mu(geom, LUB, SPEED, 724.5 / geom.mean_contact_length))
    assert table(geom, friction_model="coulomb", coulomb_mu=0.07).coulomb_mu == 0.07


def test_friction_force_is_bounded_by_mu_times_normal_load(geom):
    t = table(geom, friction_model="coulomb", coulomb_mu=0.05, severity=1.0)
    # |F_f| <= mu F_n, with equality only if every line sits on one side of the pitch
    assert np.all(np.abs(t.phi_f) <= 0.05 + 1e-12)
    # torque arms lie between the path ends' distances from T1 and T2
    assert np.all(np.abs(t.phi_p) <= 0.05 * (geom.rho1_start + geom.path_length))


@pytest.mark.parametrize("kw,fragment", [
    (dict(severity=1.5), "severity = 1.5"),
    (dict(broken_tooth=58), "broken_tooth = 58"),
    (dict(friction_model="viscous"), "friction_model = 'viscous'"),
    (dict(pinion_speed=-1.0), "pinion_speed"),
])
def test_bad_table_parameters_raise(geom, kw, fragment):
    with pytest.raises(ParameterError, match=fragment.replace("(", r"\(")):
        table(geom, **kw)


# --- breakage shapes: each against a closed form written here -------------------------------
SHAPES = ("entering", "leaving", "tip", "uniform")
PER_MESH = 128


def lead_positions(geom, broken_tooth, per_mesh=PER_MESH):
    """Leading-end position X of the broken tooth's line at every table angle: tooth k
    enters (X = 0) k mesh periods after angle 0, and X grows by p_bt per mesh period."""
    n = geom.teeth_pinion * per_mesh
    return np.mod(np.arange(n) / per_mesh - broken_tooth, geom.teeth_pinion) * geom.base_pitch


def overlap(a, b, lo, hi):
    """Length of [a, b] inside [lo, hi] (elementwise)."""
    return np.clip(np.minimum(b, hi) - np.maximum(a, lo), 0.0, None)


def line_length(geom, X):
    """Physics notes' three-piece l(X) (eps_beta >= eps_alpha here)."""
    pbt, ea, eb = geom.base_pitch, geom.eps_alpha, geom.eps_beta
    sb = math.sin(geom.base_helix_angle)
    return np.select([X <= 0, ea * pbt > X, eb * pbt > X, (ea + eb) * pbt > X],
                     [0.0 * X, X / sb, ea * pbt / sb + 0 * X, ((ea + eb) * pbt - X) / sb],
                     0.0 * X)


def tip_cut(geom, severity):
    """Path position beyond which a tip loss of ``severity`` of the active profile height
    leaves no flank: the pinion's contact radius along the path is sqrt(rb1^2 + rho1^2),
    rho1 from T1; the tip contact is at the path's end (recess), r_B, the lowest at its
    start, r_A; the cut radius is r_B - severity (r_B - r_A)."""
    rb1, rho_a, P = geom.base_radius_pinion, geom.rho1_start, geom.path_length
    r_a, r_b = math.sqrt(rb1 ** 2 + rho_a ** 2), math.sqrt(rb1 ** 2 + (rho_a + P) ** 2)
    r_c = r_b - severity * (r_b - r_a)
    return math.sqrt(r_c ** 2 - rb1 ** 2) - rho_a


def expected_dip(geom, shape, severity, X):
    """Contact length the broken tooth loses at leading-end position X, closed form."""
    P, span = geom.path_length, geom.line_span
    sb = math.sin(geom.base_helix_angle)
    if shape == "entering":           # face width from the end that enters first
        return overlap(X - severity * span, X, 0.0, P) / sb
    if shape == "leaving":            # face width from the other end
        return overlap(X - span, X - (1 - severity) * span, 0.0, P) / sb
    if shape == "tip":                # the whole line beyond the cut, along the face
        return overlap(X - span, X, tip_cut(geom, severity), P) / sb
    return severity * line_length(geom, X)     # uniform


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("severity", [0.25, 0.5, 0.75])
def test_each_shape_loses_its_closed_form_dip_at_every_angle(geom, shape, severity):
    _, healthy = contact_length_table(geom, per_mesh=PER_MESH)
    _, broken = contact_length_table(geom, severity=severity, broken_tooth=7,
                                     per_mesh=PER_MESH, breakage_shape=shape)
    want = expected_dip(geom, shape, severity, lead_positions(geom, 7))
    # the tables integrate on 4096 cells of the path: one cell of line, at most
    tol = 2 * geom.path_length / 4096 / math.sin(geom.base_helix_angle)
    assert np.max(np.abs((healthy - broken) - want)) < tol
    assert np.all(broken <= healthy + 1e-15)


@pytest.mark.parametrize("shape", SHAPES)
def test_severity_zero_is_healthy_and_one_is_a_missing_tooth(geom, shape):
    _, healthy = contact_length_table(geom, per_mesh=PER_MESH)
    _, none = contact_length_table(geom, severity=0.0, broken_tooth=3, per_mesh=PER_MESH,
                                   breakage_shape=shape)
    assert np.allclose(none, healthy, rtol=0, atol=1e-15)
    _, missing = contact_length_table(geom, severity=1.0, broken_tooth=3, per_mesh=PER_MESH,
                                      breakage_shape=shape)
    want = healthy - line_length(geom, lead_positions(geom, 3))
    assert np.max(np.abs(missing - want)) < 1e-5 * healthy.mean()
    # and the tables with friction: severity 0 of any shape is the healthy table
    a = table(geom, severity=0.0, breakage_shape=shape)
    b = table(geom)
    for col in ("mesh_stiffness", "phi_f", "phi_p", "phi_g"):
        assert np.allclose(getattr(a, col), getattr(b, col), rtol=1e-12, atol=1e-18)


@pytest.mark.parametrize("shape", ["entering", "leaving"])
@pytest.mark.parametrize("severity", [0.25, 0.6])
def test_face_width_shapes_lose_severity_times_the_tooths_line_integral(geom, shape,
                                                                         severity):
    _, healthy = contact_length_table(geom, per_mesh=PER_MESH)
    _, broken = contact_length_table(geom, severity=severity, per_mesh=PER_MESH,
                                     breakage_shape=shape)
    dx = geom.base_pitch / PER_MESH
    # healthy tooth: integral of l(X) dX = path_length * span / sin(beta_b)
    whole = geom.path_length * geom.line_span / math.sin(geom.base_helix_angle)
    assert np.sum(healthy - broken) * dx == pytest.approx(severity * whole, rel=2e-3)


@pytest.mark.parametrize("severity", [0.3, 0.7])
def test_leaving_is_entering_mirrored_in_time(geom, severity):
    _, healthy = contact_length_table(geom, per_mesh=PER_MESH)
    _, enter = contact_length_table(geom, severity=severity, per_mesh=PER_MESH)
    _, leave = contact_length_table(geom, severity=severity, per_mesh=PER_MESH,
                                    breakage_shape="leaving")
    X = lead_positions(geom, 0)
    T = geom.path_length + geom.line_span         # the tooth's whole passage
    order = np.argsort(X)
    mirrored = np.interp(T - X, X[order], (healthy - enter)[order])
    tol = 2 * geom.base_pitch / PER_MESH / math.sin(geom.base_helix_angle)
    assert np.max(np.abs((healthy - leave) - mirrored)) < tol
    assert not np.allclose(enter, leave)        # a partial break is not symmetric in time


@pytest.mark.parametrize("severity", [0.2, 0.5, 0.9])
def test_tip_loss_sits_at_the_recess_end_and_loses_its_area(geom, severity):
    from gear_sim_ros.physics.mesh import tip_loss_start
    xc = tip_cut(geom, severity)
    assert tip_loss_start(geom, severity) == pytest.approx(xc, rel=1e-12)
    assert 0 < xc < geom.path_length
    _, healthy = contact_length_table(geom, per_mesh=PER_MESH)
    _, broken = contact_length_table(geom, severity=severity, per_mesh=PER_MESH,
                                     breakage_shape="tip")
    X = lead_positions(geom, 0)
    # nothing is lost until the tooth's leading end passes the cut (the approach side)
    assert np.all(np.abs(healthy - broken)[xc >= X] < 1e-15)
    dx = geom.base_pitch / PER_MESH
    span_area = geom.line_span * (geom.path_length - xc)
    lost_area = np.sum(healthy - broken) * dx * math.sin(geom.base_helix_angle)
    assert lost_area == pytest.approx(span_area, rel=2e-3)


@pytest.mark.parametrize("severity", [0.25, 0.5, 0.75])
def test_uniform_weakening_scales_the_stiffness_dip(geom, severity):
    t_h = table(geom, friction_model="none", contact_band=0.0, per_mesh=PER_MESH)
    t_b = table(geom, friction_model="none", contact_band=0.0, per_mesh=PER_MESH,
                severity=severity, breakage_shape="uniform", broken_tooth=5)
    dip = t_h.mesh_stiffness - t_b.mesh_stiffness
    want = 1.07e10 * severity * line_length(geom, lead_positions(geom, 5))
    tol = 2 * 1.07e10 * geom.path_length / 1024 / math.sin(geom.base_helix_angle)
    assert np.max(np.abs(dip - want)) < tol


def test_band_averaging_scales_mesh_harmonic_k_by_sinc(geom):
    from gear_sim_ros.physics.mesh import hertz_band_width
    band = hertz_band_width(geom, LUB, 724.5)
    ideal = table(geom, contact_band=0.0).mesh_stiffness
    averaged = table(geom).mesh_stiffness
    z1 = geom.teeth_pinion
    for k in (1, 2, 3):
        ratio = abs(np.fft.rfft(averaged)[k * z1]) / abs(np.fft.rfft(ideal)[k * z1])
        # a moving average of width w scales a component of wavelength p_bt / k by
        # sin(pi k w / p_bt) / (pi k w / p_bt)
        u = math.pi * k * band / geom.base_pitch
        assert ratio == pytest.approx(math.sin(u) / u, rel=1e-6)
    assert ratio - 1 == pytest.approx(-0.0048, abs=0.0002)     # the figure mesh.py states


def test_unknown_breakage_shape_is_refused(geom):
    from gear_sim_ros.physics.model import Condition
    with pytest.raises(ParameterError, match="breakage_shape = 'chipped'"):
        table(geom, breakage_shape="chipped")
    with pytest.raises(ParameterError, match="breakage_shape = 'chipped'"):
        Condition(breakage_shape="chipped")
    c = Condition.from_engineering(breakage_shape="tip", severity=0.5)
    assert c.describe()["breakage_shape"] == "tip"
    assert c.with_engineering(breakage_shape="uniform").breakage_shape == "uniform"
