import math

import numpy as np
import pytest

from gear_sim_ros.physics.friction import (
    Lubricant,
    mean_ehl_mu,
    mu_along_path,
    mu_ehl,
    path_kinematics,
)

SPEED = 1500 * 2 * math.pi / 60


def test_ehl_mu_vanishes_at_the_pitch_point(geom):
    lub = Lubricant(viscosity=0.05, roughness=0.5e-6)
    kin = path_kinematics(geom, np.array([geom.pitch_point_x]), SPEED)
    assert abs(kin.slide_roll[0]) < 1e-12
    assert mu_along_path(geom, lub, kin, 15000.0)[0] == pytest.approx(0.0, abs=1e-12)


def test_sliding_reverses_at_the_pitch_point(geom):
    x = np.linspace(0, geom.path_length, 101)
    kin = path_kinematics(geom, x, SPEED)
    before, after = x < geom.pitch_point_x, x > geom.pitch_point_x
    assert np.all(kin.slide_sign[before] < 0) and np.all(kin.slide_sign[after] > 0)
    # the rolling speeds meet at the pitch point
    assert kin.rho1[0] + kin.rho2[0] == pytest.approx(geom.line_of_action_length)


@pytest.mark.parametrize("viscosity_mpas,low,high", [(10, 0.006, 0.026), (60, 0.02, 0.05),
                                                     (100, 0.03, 0.07)])
def test_mean_mu_in_published_ranges(geom, viscosity_mpas, low, high):
    # physics notes: typical mean mu of the Xu model for these viscosities
    lub = Lubricant(viscosity=viscosity_mpas * 1e-3, roughness=0.5e-6)
    mu = mean_ehl_mu(geom, lub, SPEED, 15900.0)
    assert low <= mu <= high


def test_mu_peaks_at_moderate_slide_roll():
    sr = np.linspace(0.01, 2.0, 400)
    mu = mu_ehl(sr, 0.8e9, 5.0, 0.05, 0.01, 0.5e-6)
    peak = sr[np.argmax(mu)]
    assert 0.2 < peak < 0.7          # notes: peaks near |SR| = 0.4
    assert mu_ehl(0.0, 0.8e9, 5.0, 0.05, 0.01, 0.5e-6) == 0.0
