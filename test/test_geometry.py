import math

import pytest

from gear_sim_ros.errors import ParameterError
from gear_sim_ros.physics.geometry import GearGeometry

TABLE1 = dict(teeth_pinion=58, teeth_gear=47, normal_module_mm=1.25,
              normal_pressure_angle_deg=20, helix_angle_deg=27, face_width_mm=25,
              eps_alpha=1.652, mass_pinion_kg=0.9, mass_gear_kg=0.58)


def test_derived_quantities_match_table_1(geom):
    # values of Table 1 and the checked derivations of the physics notes
    assert geom.base_radius_pinion * 1e3 == pytest.approx(37.663, abs=5e-4)
    assert geom.base_radius_gear * 1e3 == pytest.approx(30.520, abs=5e-4)
    assert math.degrees(geom.transverse_pressure_angle) == pytest.approx(22.22, abs=0.005)
    assert math.degrees(geom.base_helix_angle) == pytest.approx(25.25, abs=0.005)
    assert geom.base_pitch * 1e3 == pytest.approx(4.080, abs=5e-4)
    assert geom.eps_beta == pytest.approx(2.89, abs=0.005)
    assert geom.ratio == pytest.approx(58 / 47)


def test_path_of_contact_lies_on_the_line_of_action(geom):
    assert geom.rho1_start > 0
    assert geom.rho1_start + geom.path_length < geom.line_of_action_length
    # the pitch point is inside the path: approach and recess both exist
    assert 0 < geom.pitch_point_x < geom.path_length


@pytest.mark.parametrize("key,value,fragment", [
    ("face_width_mm", 0.0, "face_width_mm = 0.0"),
    ("normal_module_mm", -1.25, "normal_module_mm = -1.25"),
    ("teeth_pinion", 4, "teeth_pinion = 4"),
    ("teeth_gear", 47.5, "teeth_gear = 47.5"),
    ("helix_angle_deg", float("nan"), "helix_angle_deg"),
    ("eps_alpha", 0.8, "eps_alpha = 0.8"),
    ("mass_gear_kg", 0.0, "mass_gear"),
])
def test_bad_geometry_names_the_value(key, value, fragment):
    with pytest.raises(ParameterError) as e:
        GearGeometry.from_table(**{**TABLE1, key: value})
    assert fragment in str(e.value)
    assert "allowed" in str(e.value)
