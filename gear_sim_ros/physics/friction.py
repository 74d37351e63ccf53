"""Tooth friction: contact kinematics along the path and the friction coefficient.

Models (paper, section 3):

* ``none``    : mu = 0;
* ``coulomb`` : a constant mu, by default the mean of the EHL mu over the path
  of contact at the same operating point (as the paper defines it);
* ``ehl``     : Xu, Kahraman, Anderson, Maddock (2007), equations (3) and (4)
  of the paper.

The Xu regression was fitted in engineering units; with the units below it
gives the published magnitudes (other unit choices give 1e-3 or 1e-31):
P_h in GPa, inlet dynamic viscosity nu0 in mPa s (cP), V_e in m/s, R in m,
composite roughness S in micrometres. :func:`mu_ehl` takes SI and converts
at this edge only.

The fitted range is not known here. A regression is only trustworthy over
the ranges of P_h, SR, V_e, nu0, R and S it was fitted on, and no source
stored with this project gives them (a literature search found none; they
are likely in H. Xu's 2005 Ohio State dissertation, "Development of a
Generalized Mechanical Efficiency Prediction Methodology for Gear Pairs",
which could not be read here). So nothing checks or warns that an operating
point lies outside them, and no range is invented: :func:`operating_range`
reports where the operating point lies (the study prints it), for a user
who has the ranges to compare. At the default point (20 N m) P_h is
0.27-0.29 GPa over the path, probably below the fitted range (a suspicion,
not checked against the source): treat the EHL mu there as a possible
extrapolation until the range is known.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..errors import ParameterError, check_range
from ..parameters import COULOMB_MU_RANGE, FRICTION_MODELS
from .geometry import GearGeometry

__all__ = ["COULOMB_MU_RANGE", "FRICTION_MODELS", "Lubricant", "PathKinematics",
           "check_friction_model", "hertz_pressure", "mean_ehl_mu", "mu_along_path",
           "mu_ehl", "operating_range", "path_kinematics"]


# Xu et al. (2007), Table 3 (coefficients b1..b9).
XU_B = (-8.916465, 1.03303, 1.036077, -0.354068, 2.812084,
        -0.100601, 0.752755, -0.390958, 0.620305)


def mu_ehl(slide_roll: npt.ArrayLike, hertz_pressure_pa: npt.ArrayLike,
           entrain_speed: npt.ArrayLike, viscosity_pas: float, radius_m: npt.ArrayLike,
           roughness_m: float) -> np.ndarray:
    """Xu et al. EHL friction coefficient (>= 0), elementwise over arrays.

    slide_roll: SR = V_s / V_e (sign ignored); hertz_pressure_pa: maximum
    Hertz line-contact pressure [Pa]; entrain_speed: V_e = (u1 + u2)/2 [m/s];
    viscosity_pas: inlet dynamic viscosity [Pa s]; radius_m: equivalent
    radius of curvature in the normal plane [m]; roughness_m: composite RMS
    roughness [m]. Returns 0 where SR = 0 (the pitch point).
    """
    b1, b2, b3, b4, b5, b6, b7, b8, b9 = XU_B
    sr = np.abs(np.asarray(slide_roll, dtype=float))
    ph = np.asarray(hertz_pressure_pa, dtype=float) * 1e-9          # GPa
    nu = float(viscosity_pas) * 1e3                                  # mPa s
    s_um = float(roughness_m) * 1e6                                  # um
    lg = math.log10(nu)
    f = b1 + b4 * sr * ph * lg + b5 * np.exp(-sr * ph * lg) + b9 * math.exp(s_um)
    return (np.exp(f) * ph ** b2 * sr ** b3 * np.asarray(entrain_speed, float) ** b6
            * nu ** b7 * np.asarray(radius_m, float) ** b8)


@dataclass(frozen=True)
class Lubricant:
    """Lubricant and surface data for the EHL model (SI)."""

    viscosity: float        # inlet dynamic viscosity, Pa s
    roughness: float        # composite RMS roughness, m
    youngs_modulus: float = 206e9
    poisson_ratio: float = 0.3

    def __post_init__(self) -> None:
        check_range("viscosity [Pa s]", self.viscosity, 1e-4, 2.0)
        check_range("roughness [m]", self.roughness, 0.0, 5e-6)
        check_range("youngs_modulus [Pa]", self.youngs_modulus, 1e9, 1e12)
        check_range("poisson_ratio", self.poisson_ratio, 0.0, 0.5, high_open=True)

    @property
    def contact_modulus(self) -> float:
        """E* = 1/((1-v1^2)/E1 + (1-v2^2)/E2) for two equal materials."""
        return self.youngs_modulus / (2.0 * (1.0 - self.poisson_ratio ** 2))


@dataclass(frozen=True)
class PathKinematics:
    """Rolling and sliding along the path of contact, at positions ``x`` [m].

    ``rho1``, ``rho2`` are the distances from the base tangent points T1, T2
    along the line of action (also the friction torque arms); ``slide_sign``
    is the sign of V_s = u1 - u2: negative in approach, positive in recess.
    """

    x: np.ndarray
    rho1: np.ndarray
    rho2: np.ndarray
    entrain_speed: np.ndarray
    slide_roll: np.ndarray
    radius: np.ndarray
    slide_sign: np.ndarray


def path_kinematics(geom: GearGeometry, x: npt.ArrayLike,
                    pinion_speed: float) -> PathKinematics:
    """Contact kinematics at path positions ``x`` for pinion speed [rad/s]."""
    x = np.asarray(x, dtype=float)
    rho1 = geom.rho1_start + x
    rho2 = geom.line_of_action_length - rho1
    w2 = pinion_speed * geom.ratio
    u1 = pinion_speed * rho1
    u2 = w2 * rho2
    ve = 0.5 * (u1 + u2)
    vs = u1 - u2
    sr = vs / ve
    # normal-plane equivalent radius: transverse curvature radii / cos(beta_b)
    radius = rho1 * rho2 / (rho1 + rho2) / math.cos(geom.base_helix_angle)
    return PathKinematics(x, rho1, rho2, ve, sr, radius, np.sign(vs))


def hertz_pressure(load_per_length: npt.ArrayLike, radius: npt.ArrayLike,
                   contact_modulus: float) -> np.ndarray:
    """Maximum Hertz line-contact pressure sqrt(w E* / (pi R)) [Pa]."""
    return np.sqrt(np.asarray(load_per_length) * contact_modulus / (math.pi * np.asarray(radius)))


def mu_along_path(geom: GearGeometry, lub: Lubricant, kin: PathKinematics,
                  load_per_length: npt.ArrayLike) -> np.ndarray:
    """EHL mu at the kinematics' positions for a normal load per unit line length [N/m].

    ``load_per_length`` may be a scalar or an array broadcasting against ``kin.x``.
    """
    ph = hertz_pressure(load_per_length, kin.radius, lub.contact_modulus)
    return mu_ehl(kin.slide_roll, ph, kin.entrain_speed, lub.viscosity, kin.radius,
                  lub.roughness)


def mean_ehl_mu(geom: GearGeometry, lub: Lubricant, pinion_speed: float,
                load_per_length: float, n: int = 2001) -> float:
    """Mean EHL mu over the path of contact (uniform in x): the paper's Coulomb mu."""
    x = (np.arange(n) + 0.5) * geom.path_length / n
    kin = path_kinematics(geom, x, pinion_speed)
    return float(np.mean(mu_along_path(geom, lub, kin, load_per_length)))


def operating_range(geom: GearGeometry, lub: Lubricant, pinion_speed: float,
                    load_per_length: float, n: int = 2001) -> dict:
    """Where an operating point lies in the inputs of Xu et al.'s regression.

    The ranges over the path of contact (its ends included) at a load per unit
    contact-line length [N/m] (the mesh uses F_n0 / L(theta); the mean is
    F_n0 / mean_contact_length), in the regression's own units: Hertz pressure
    P_h [GPa], slide-to-roll ratio SR (negative in approach, positive in
    recess), entraining speed V_e [m/s], normal-plane equivalent radius R [m];
    and the inlet viscosity nu0 [mPa s] and composite roughness S [um]. Each
    range is (min, max). Xu et al.'s fitted ranges are not known here (see the
    module's docstring), so this says where the point is, not whether it is
    inside them.
    """
    x = np.linspace(0.0, geom.path_length, n)
    kin = path_kinematics(geom, x, pinion_speed)
    ph = hertz_pressure(load_per_length, kin.radius, lub.contact_modulus) * 1e-9
    span = lambda a: (float(np.min(a)), float(np.max(a)))  # noqa: E731
    return {"hertz_pressure_gpa": span(ph), "slide_roll": span(kin.slide_roll),
            "entrain_speed_ms": span(kin.entrain_speed), "radius_m": span(kin.radius),
            "viscosity_mpas": lub.viscosity * 1e3, "roughness_um": lub.roughness * 1e6,
            "load_per_length_n_per_mm": float(load_per_length) * 1e-3}


def check_friction_model(model: str) -> str:
    """``model`` if it is one of :data:`FRICTION_MODELS`, else ParameterError."""
    if model not in FRICTION_MODELS:
        raise ParameterError("friction_model", model,
                             "one of " + ", ".join(repr(m) for m in FRICTION_MODELS))
    return model
