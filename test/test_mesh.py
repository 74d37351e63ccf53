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
