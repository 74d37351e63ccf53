"""Contact lines in the plane of action: mesh stiffness and friction tables.

Paper, equation (1): K_m = k0 * L with L the total length of the contact lines
of all tooth pairs in contact. A tooth whose contact line has its leading end
at ``X`` (measured along the line of action from the start of the path A)
covers ``x`` in ``[X - span, X]`` with ``span = b tan(beta_b)``; the part
inside the path ``[0, eps_alpha p_bt]`` is in contact, and its length is the
``x``-extent over ``sin(beta_b)`` (this reproduces the three-piece formula of
the physics notes). A broken tooth of severity ``s`` (0..1) has lost the
fraction ``s`` of its face width at the end that enters contact first, so only
``[X - span, X - s span]`` of its line can carry load; its stiffness dip lasts
the whole eps_alpha + eps_beta mesh periods of that tooth.

Friction is integrated along every contact line: the line is split by the
pitch point and each part pushes its own way. With the load per unit length
``w = F_n / L`` uniform along the lines, friction force and torques are
``F_n`` times the dimensionless table values

* ``phi_f = -sum(mu sgn(V_s) dl) / L``       force on the pinion along +x (OLOA),
* ``phi_p = -sum(mu sgn(V_s) rho1 dl) / L``  torque on the pinion [m],
* ``phi_g = +sum(mu sgn(V_s) rho2 dl) / L``  torque on the gear [m],

(``+x`` is the direction in which both tooth surfaces move at the contact).
mu itself is evaluated at the nominal load ``F_n0 / L(theta)``
(quasi-static); the dynamic mesh force then scales the friction linearly.

The integrals along a line reduce to differences of cumulative integrals over
the path, so a whole revolution table costs a few vector operations.

Departure from the idealised line contact: a real line contact is a Hertzian
band of width 2 b_H (about 74 um here, 1.8 % of the base pitch), so a line
engages and leaves over that width rather than at one point. Every table is
averaged over a window of that width along the line of action. This rounds
the corners of L(theta) without changing its mesh harmonics measurably (the
k-th harmonic is scaled by sinc(k 2 b_H / p_bt): 0.9995 at k = 3), and it is
what lets a fixed-step RK4 converge: corners inside a step cost it its order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, check_range
from .friction import (
    COULOMB_MU_RANGE,
    Lubricant,
    check_friction_model,
    mean_ehl_mu,
    mu_along_path,
    path_kinematics,
)
from .geometry import GearGeometry

#: columns of the table the integrator reads
TABLE_COLUMNS = ("mesh_stiffness", "phi_f", "phi_p", "phi_g")


@dataclass(frozen=True)
class MeshTable:
    """Mesh quantities over one pinion revolution at ``N = z1 * per_mesh`` angles.

    ``angle[i] = 2 pi i / N``; tooth 0 of the pinion enters contact at angle 0
    and tooth k enters k mesh periods later.
    """

    angle: np.ndarray
    contact_length: np.ndarray   # m
    mesh_stiffness: np.ndarray   # N/m
    phi_f: np.ndarray            # -
    phi_p: np.ndarray            # m
    phi_g: np.ndarray            # m
    coulomb_mu: float            # the mu used by the coulomb model (nan otherwise)
    friction_model: str

    def kernel_array(self) -> np.ndarray:
        """(N, 4) C-contiguous array in the order of :data:`TABLE_COLUMNS`."""
        return np.ascontiguousarray(np.stack(
            [self.mesh_stiffness, self.phi_f, self.phi_p, self.phi_g], axis=1))


class _Cumulative:
    """Cumulative integrals over the path of contact on a uniform cell grid.

    ``values`` has shape (..., n_cells); evaluation clamps x to the path, so a
    window outside the path integrates to zero.
    """

    def __init__(self, values: np.ndarray, length: float):
        n = values.shape[-1]
        self.dx = length / n
        self.n = n
        c = np.cumsum(values, axis=-1) * self.dx
        zeros = np.zeros(values.shape[:-1] + (1,))
        self.c = np.concatenate([zeros, c], axis=-1)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        u = np.clip(x / self.dx, 0.0, self.n)
        j = np.minimum(u.astype(np.int64), self.n - 1)
        f = u - j
        return self.c[..., j] * (1.0 - f) + self.c[..., j + 1] * f


def contact_length_table(geom: GearGeometry, severity: float = 0.0, broken_tooth: int = 0,
                         per_mesh: int = 128) -> tuple[np.ndarray, np.ndarray]:
    """Total contact-line length L over one pinion revolution: (angle, L)."""
    n_cells = 4096
    ones = _Cumulative(np.full(n_cells, 1.0 / math.sin(geom.base_helix_angle)),
                       geom.path_length)
    (h, b), angle = _line_windows(geom, severity, broken_tooth, per_mesh)
    length = _sum_lines(ones, h, b)
    return angle, length


def _line_windows(geom, severity, broken_tooth, per_mesh):
    """Window ends of every tooth in contact at every table angle.

    Returns ((healthy_hi, healthy_lo), (broken_lo, broken_hi_intact,
    broken_hi_healthy)) and the angles. The healthy mesh repeats every mesh
    period, so its arrays cover one period: shape (per_mesh, n_teeth); the
    broken tooth's arrays cover the revolution: shape (N,).
    """
    z1 = geom.teeth_pinion
    n = z1 * per_mesh
    i = np.arange(n)
    pbt, span = geom.base_pitch, geom.line_span
    x0 = np.arange(per_mesh) * (pbt / per_mesh)
    n_teeth = int(math.ceil((geom.path_length + span) / pbt)) + 1
    lead = x0[:, None] + pbt * np.arange(n_teeth)[None, :]
    healthy = (lead, lead - span)
    # broken tooth: leading end position in [0, z1 p_bt)
    xb = ((i - broken_tooth * per_mesh) % n) * (pbt / per_mesh)
    broken = (xb - span, xb - severity * span, xb)
    return (healthy, broken), 2 * math.pi * i / n


def _sum_lines(cum: _Cumulative, healthy, broken):
    hi, lo = healthy
    period = (cum(hi) - cum(lo)).sum(axis=-1)
    b_lo, b_hi, b_hi_h = broken
    reps = b_hi.size // period.shape[-1]
    total = np.tile(period, (1,) * (period.ndim - 1) + (reps,))
    # replace the broken tooth's healthy contribution by its intact part
    return total + (cum(b_hi) - cum(b_hi_h))


def build_mesh_table(geom: GearGeometry, *, k0: float, friction_model: str,
                     lubricant: Lubricant, pinion_speed: float, normal_load: float,
                     severity: float = 0.0, broken_tooth: int = 0,
                     coulomb_mu: float | None = None, per_mesh: int = 128,
                     n_cells: int = 1024, n_load_levels: int = 6,
                     contact_band: float | None = None) -> MeshTable:
    """Stiffness and friction tables for one operating condition.

    k0: stiffness per unit contact-line length [N/m^2]; pinion_speed [rad/s];
    normal_load: nominal normal mesh force F_n0 [N] (sets the Hertz pressure of
    the EHL model); coulomb_mu: constant mu for the coulomb model (None: the
    mean EHL mu over the path at this operating point, as the paper does);
    contact_band: width [m] of the averaging window along the line of action
    (None: the Hertzian width 2 b_H at the pitch point under the nominal load;
    0: the idealised line contact).
    """
    check_range("k0 [N/m^2]", k0, 0.0, None, low_open=True)
    check_friction_model(friction_model)
    check_range("severity", severity, 0.0, 1.0)
    check_range("broken_tooth", broken_tooth, 0, geom.teeth_pinion - 1, integer=True)
    check_range("pinion_speed [rad/s]", pinion_speed, 0.0, None, low_open=True)
    check_range("normal_load [N]", normal_load, 0.0, None, low_open=True)
    check_range("per_mesh", per_mesh, 8, 4096, integer=True)
    if coulomb_mu is not None:
        check_range("coulomb_mu", coulomb_mu, *COULOMB_MU_RANGE)
    broken_tooth = int(broken_tooth)

    sinb = math.sin(geom.base_helix_angle)
    (healthy, broken), angle = _line_windows(geom, severity, broken_tooth, per_mesh)
    ones = _Cumulative(np.full(n_cells, 1.0 / sinb), geom.path_length)
    length = _sum_lines(ones, healthy, broken)
    if np.any(length <= 0):
        raise ParameterError("severity", severity,
                             "the mesh would lose all contact; this pair always has "
                             "other teeth in contact, so this is a bug")
    stiffness = k0 * length

    x = (np.arange(n_cells) + 0.5) * geom.path_length / n_cells
    kin = path_kinematics(geom, x, pinion_speed)
    w_mean = normal_load / geom.mean_contact_length
    mu_c = float("nan")
    if friction_model == "none":
        phi = [np.zeros_like(length)] * 3
    else:
        if friction_model == "coulomb":
            mu_c = (mean_ehl_mu(geom, lubricant, pinion_speed, w_mean)
                    if coulomb_mu is None else float(coulomb_mu))
            levels = np.array([w_mean])
            mu = np.full((1, n_cells), mu_c)
        else:
            # mu depends on the load per length w = F_n0 / L(theta); tabulate it
            # on a few load levels spanning this table's L range and
            # interpolate linearly (mu varies like w^0.5 here: smooth).
            w = normal_load / length
            levels = np.linspace(w.min(), w.max(), n_load_levels) if np.ptp(w) > 0 \
                else np.array([w.min()])
            mu = mu_along_path(geom, lubricant, kin, levels[:, None])
        sgn = kin.slide_sign / sinb
        integrands = np.stack([-mu * sgn, -mu * sgn * kin.rho1, mu * sgn * kin.rho2])
        cum = _Cumulative(integrands, geom.path_length)     # shape (3, L, cells)
        sums = _sum_lines(cum, healthy, broken)              # (3, L, N)
        if levels.size == 1:
            s = sums[:, 0, :]
        else:
            w = normal_load / length
            u = (w - levels[0]) / (levels[1] - levels[0])
            j = np.clip(u.astype(np.int64), 0, levels.size - 2)
            f = u - j
            cols = np.arange(length.size)
            s = sums[:, j, cols] * (1 - f) + sums[:, j + 1, cols] * f
        phi = list(s / length)
    if contact_band is None:
        contact_band = hertz_band_width(geom, lubricant, normal_load)
    check_range("contact_band [m]", contact_band, 0.0, geom.base_pitch)
    if contact_band > 0:
        cols = _band_average([length] + phi, geom, contact_band)
        length, phi = cols[0], cols[1:]
        stiffness = k0 * length
    return MeshTable(angle=angle, contact_length=length, mesh_stiffness=stiffness,
                     phi_f=phi[0], phi_p=phi[1], phi_g=phi[2], coulomb_mu=mu_c,
                     friction_model=friction_model)


def hertz_band_width(geom: GearGeometry, lubricant: Lubricant, normal_load: float) -> float:
    """Hertzian contact width 2 b_H = 2 sqrt(4 w R / (pi E*)) at the pitch point [m]."""
    kin = path_kinematics(geom, np.array([geom.pitch_point_x]), 1.0)
    w = normal_load / geom.mean_contact_length
    return float(2 * np.sqrt(4 * w * kin.radius[0] / (math.pi * lubricant.contact_modulus)))


def _band_average(columns, geom: GearGeometry, width: float):
    """Periodic moving average over ``width`` [m] of line-of-action travel."""
    out = []
    for col in columns:
        n = col.size
        # table spacing is 2 pi rb1 / n of line-of-action travel
        f = np.fft.rfftfreq(n, d=2 * math.pi * geom.base_radius_pinion / n)
        out.append(np.fft.irfft(np.fft.rfft(col) * np.sinc(f * width), n))
    return out
