"""Compiled fixed-step integrator of the 10-DOF model (numba).

State: ``y[0:10]`` displacements, ``y[10:20]`` velocities, in the order
:data:`DOF` below. Rotations are *deviations from nominal rotation*
(theta - integral of Omega dt, Omega the drive's set point, gear side times the
ratio), so hours of simulation keep full precision; the nominal angles are
carried separately as wrapped fractions of a revolution, with the nominal speed.
Within one :func:`advance` call Omega is linear in time (angular acceleration
alpha = ``P[P_ALPHA]``): the nominal rotation then accelerates, so the
rotational accelerations of the deviations get -alpha (motor, pinion) and
-alpha ratio (gear, load).

Equations (paper, (5)-(14)), in the consistent helical formulation that the
physics notes recommend; departures from the printing:

* (7), (8) print k1 for the gear-load shaft: it is k2 (and c2).
* (11), (12) print ``z_p - z_p``: it is ``z_p - z_g``.
* (9)-(12) project the mesh force inconsistently (y with cos(beta_b) of the
  transverse deflection only, z with sin(beta_b) of a mix, torques with no
  projection). Here the normal deflection is
  ``delta = cos(beta_b)(rb1 th_p - rb2 th_g + y_p - y_g) + sin(beta_b)(z_p - z_g)``,
  ``F_n = K_m delta + C_m delta_dot`` acts along the tooth normal, and its
  components are ``cos(beta_b) F_n`` (y and the torques ``rb cos(beta_b) F_n``)
  and ``sin(beta_b) F_n`` (axial z): one symmetric stiffness matrix.
* The motor torque is a PI speed controller (a test rig's drive) rather than a
  constant M_m, so the mean speed holds although friction takes power out;
  its bandwidth is far below the shaft rate, so it does not touch the mesh
  dynamics. It is a drive with acceleration feed-forward: J_eq alpha (the
  rigid train's inertia referred to the motor) on top of the load-balancing
  M0, so the PI loop only corrects. (7)/(8)'s load torque T_L brakes the
  output: its mean, plus a ripple and a random part when asked (``advance``).
* Friction (13), (14) and the friction torques act with the tables of
  :mod:`.mesh`: F_f = F_n phi_f on the pinion along +x, the opposite on the
  gear; torques F_n phi_p and F_n phi_g. With friction off, x stays exactly 0.
* C_m(t) = (C_m0 / K_m0) K_m(t): the mesh damping follows the stiffness, so a
  missing tooth takes its damping with it (the paper's "varying C_m(t)").
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..table import ACC_COLUMNS as _TABLE_ACC_COLUMNS

DOF = ("motor", "pinion", "gear", "load", "x_p", "x_g", "y_p", "y_g", "z_p", "z_g")

# indices into the parameter vector P
(P_IM, P_IP, P_IG, P_IL, P_MP, P_MG,   # reciprocals: 1/I, 1/m
 P_K1, P_C1, P_K2, P_C2,
 P_KX1, P_CX1, P_KX2, P_CX2, P_KY1, P_CY1, P_KY2, P_CY2, P_KZ1, P_CZ1, P_KZ2, P_CZ2,
 P_RB1, P_RB2, P_CB, P_SB, P_CMR,
 P_M0, P_TL, P_KP, P_KI,
 P_ALPHA, P_RATIO, P_JEQ, P_RIPPLE, P_ORDER, P_NPAR) = range(37)
# P_TL: the load torque; the mean in the model's vector, the instantaneous value
# (mean + ripple + random part) in advance()'s local copy. P_ALPHA: angular
# acceleration of the set point [rad/s^2], constant within one advance() call.
# P_RATIO: gear speed / pinion speed. P_JEQ: rigid inertia referred to the motor
# [kg m^2] (the drive's acceleration feed-forward). P_RIPPLE, P_ORDER: amplitude [N m]
# and order (per load-shaft revolution) of the load ripple.

#: what the kernel writes per sample (the simulator's BLOCK_TRUTH_COLUMNS)
KERNEL_TRUTH = ("pinion_angle", "gear_angle", "pinion_speed", "gear_speed",
                "mesh_force", "transmission_error", "mesh_stiffness", "friction_force")
#: the kernel's clock array: nominal pinion and gear angles (wrapped fractions of a
#: revolution), filter history position, nominal pinion speed [rad/s], load-ripple
#: phase [rad, wrapped]
(C_PINION, C_GEAR, C_PTR, C_OMEGA, C_RIPPLE, C_N) = range(6)
#: acceleration columns (m/s^2), in the degrees of freedom _ACC_DOF
ACC_COLUMNS = _TABLE_ACC_COLUMNS
_ACC_DOF = (4, 6, 8, 5, 7, 9)

TWO_PI = 2.0 * math.pi


INV_TWO_PI = 1.0 / TWO_PI


@njit(cache=True, inline="always")
def _lookup(table: np.ndarray, n_tab: int, frac: float,
            dev_angle: float) -> tuple[float, float, float, float]:
    """Linear interpolation of the (N, 4) table at a pinion angle.

    ``frac`` is the nominal angle in revolutions; ``dev_angle`` [rad] the
    deviation from it. Any real angle is wrapped onto the table.
    """
    u = (frac + dev_angle * INV_TWO_PI) * n_tab
    if u < 0.0 or u >= n_tab:
        u -= math.floor(u / n_tab) * n_tab
    i = int(u)
    if i >= n_tab:
        i = 0
        u = 0.0
    f = u - i
    j = i + 1
    if j >= n_tab:
        j = 0
    g = 1.0 - f
    return (table[i, 0] * g + table[j, 0] * f, table[i, 1] * g + table[j, 1] * f,
            table[i, 2] * g + table[j, 2] * f, table[i, 3] * g + table[j, 3] * f)


@njit(cache=True, inline="always")
def _rhs(y: np.ndarray, dy: np.ndarray, frac: float, P: np.ndarray, table: np.ndarray,
         n_tab: int) -> tuple[float, float, float, float]:
    """dy = f(y); returns (F_n, K_m, F_f, delta).

    P holds the reciprocal masses and inertias (see :data:`P_IM`...), so the
    right-hand side multiplies instead of dividing.
    """
    tm, tp, tg, tl = y[0], y[1], y[2], y[3]
    xp, xg, yp, yg, zp, zg = y[4], y[5], y[6], y[7], y[8], y[9]
    wm, wp, wg, wl = y[10], y[11], y[12], y[13]
    vxp, vxg, vyp, vyg, vzp, vzg = y[14], y[15], y[16], y[17], y[18], y[19]
    rb1, rb2, cb, sb = P[P_RB1], P[P_RB2], P[P_CB], P[P_SB]

    km, phf, php, phg = _lookup(table, n_tab, frac, tp)
    delta = cb * (rb1 * tp - rb2 * tg + yp - yg) + sb * (zp - zg)
    ddelta = cb * (rb1 * wp - rb2 * wg + vyp - vyg) + sb * (vzp - vzg)
    fn = km * delta + P[P_CMR] * km * ddelta
    ff = fn * phf

    s1 = P[P_K1] * (tm - tp) + P[P_C1] * (wm - wp)
    s2 = P[P_K2] * (tg - tl) + P[P_C2] * (wg - wl)
    alpha = P[P_ALPHA]
    # the drive: load-balancing torque M0, acceleration feed-forward J_eq alpha, PI
    # on the deviation from the set point
    motor = P[P_M0] + P[P_JEQ] * alpha - P[P_KP] * wm - P[P_KI] * tm
    ft = cb * fn
    fz = sb * fn
    # deviation coordinates: the nominal rotation accelerates at alpha (pinion side)
    # and alpha * ratio (gear side)
    alpha_g = alpha * P[P_RATIO]

    for k in range(10):
        dy[k] = y[10 + k]
    dy[10] = (motor - s1) * P[P_IM] - alpha
    dy[11] = (s1 - rb1 * ft + fn * php) * P[P_IP] - alpha
    dy[12] = (rb2 * ft + fn * phg - s2) * P[P_IG] - alpha_g
    dy[13] = (s2 - P[P_TL]) * P[P_IL] - alpha_g
    dy[14] = (ff - P[P_KX1] * xp - P[P_CX1] * vxp) * P[P_MP]
    dy[15] = (-ff - P[P_KX2] * xg - P[P_CX2] * vxg) * P[P_MG]
    dy[16] = (-ft - P[P_KY1] * yp - P[P_CY1] * vyp) * P[P_MP]
    dy[17] = (ft - P[P_KY2] * yg - P[P_CY2] * vyg) * P[P_MG]
    dy[18] = (-fz - P[P_KZ1] * zp - P[P_CZ1] * vzp) * P[P_MP]
    dy[19] = (fz - P[P_KZ2] * zg - P[P_CZ2] * vzg) * P[P_MG]
    return fn, km, ff, delta


@njit(cache=True, fastmath=True)
def advance(y: np.ndarray, clock: np.ndarray, n_samples: int, substeps: int, h: float,
            P: np.ndarray, table: np.ndarray, taps: np.ndarray, hist: np.ndarray,
            acc_out: np.ndarray, truth_out: np.ndarray, noise: np.ndarray) -> None:
    """Integrate ``n_samples`` output samples in place (classical RK4).

    y: (20,) state, updated. clock: (C_N,) the nominal angles, filter position,
    nominal speed and ripple phase (:data:`C_PINION`...); updated. h: substep [s].
    P: the parameter vector; ``P[P_ALPHA]`` (the set point's angular acceleration)
    is constant within the call, so the nominal speed is linear in time:
    Omega(t) = Omega_0 + alpha t, and the nominal phase advances exactly by
    Omega h + alpha h^2 / 2 per substep (the RK4 stages at their exact
    intermediate phases). ``noise``: (n_samples + 1,) random load torque [N m] at
    the sample times from the first sample on, linear in between (empty: none).

    The load torque at each RK4 stage is the mean ``P[P_TL]`` plus the ripple
    ``P[P_RIPPLE] sin(psi)`` (psi: its phase, ``P[P_ORDER]`` times the nominal
    load-shaft angle, carried in the clock so any real order stays continuous)
    plus the random part, in a local copy of P.

    The virtual accelerometer is a DAQ: the accelerations at every substep
    pass a linear-phase anti-alias FIR (``taps``, length L = 2 D substeps + 1)
    and are decimated to the output rate, so ``acc_out`` lags the state by the
    filter's group delay of D output samples. ``hist`` (2L, 6) is the
    filter's history, written twice so a window is always contiguous.
    ``truth_out`` (n, 8) holds the ground truth *at* each sample time, the speeds
    as nominal speed + deviation.
    """
    n_tab = table.shape[0]
    n_taps = taps.shape[0]
    k1 = np.empty(20)
    k2 = np.empty(20)
    k3 = np.empty(20)
    k4 = np.empty(20)
    yt = np.empty(20)
    Pl = P.copy()
    half = 0.5 * h
    frac = clock[0]
    gfrac = clock[1]
    ptr = int(clock[2])
    omega = clock[3]
    psi = clock[4]
    alpha = P[P_ALPHA]
    ratio = P[P_RATIO]
    tl0 = P[P_TL]
    ripple = P[P_RIPPLE]
    # ripple phase per radian of nominal pinion rotation
    gk = P[P_ORDER] * ratio
    have_noise = noise.shape[0] > 0
    vary = have_noise or ripple != 0.0
    inv_sub = 1.0 / substeps
    h_half_sq = 0.5 * half * half
    h_sq = 0.5 * h * h
    w0 = 0.0
    dw = 0.0
    for s in range(n_samples):
        if have_noise:
            w0 = noise[s]
            dw = noise[s + 1] - w0
        for sub in range(substeps):
            # nominal pinion rotation [rad] to the middle and the end of the substep
            d_half = omega * half + alpha * h_half_sq
            d_full = omega * h + alpha * h_sq
            if vary:
                Pl[P_TL] = tl0 + ripple * math.sin(psi) + w0 + dw * (sub * inv_sub)
            fn, km, ff, delta = _rhs(y, k1, frac, Pl, table, n_tab)
            ptr += 1
            if ptr >= n_taps:
                ptr = 0
            for c in range(6):
                a = k1[10 + _ACC_DOF[c]]
                hist[ptr, c] = a
                hist[ptr + n_taps, c] = a
            if sub == 0:
                # window hist[ptr+1 .. ptr+L] runs oldest -> newest; six
                # independent sums keep the FMA units busy
                a0 = a1 = a2 = a3 = a4 = a5 = 0.0
                for m in range(n_taps):
                    t = taps[m]
                    r = ptr + 1 + m
                    a0 += t * hist[r, 0]
                    a1 += t * hist[r, 1]
                    a2 += t * hist[r, 2]
                    a3 += t * hist[r, 3]
                    a4 += t * hist[r, 4]
                    a5 += t * hist[r, 5]
                acc_out[s, 0] = a0
                acc_out[s, 1] = a1
                acc_out[s, 2] = a2
                acc_out[s, 3] = a3
                acc_out[s, 4] = a4
                acc_out[s, 5] = a5
                a = frac + y[1] / TWO_PI
                truth_out[s, 0] = (a - math.floor(a)) * TWO_PI
                a = gfrac + y[2] / TWO_PI
                truth_out[s, 1] = (a - math.floor(a)) * TWO_PI
                truth_out[s, 2] = omega + y[11]
                truth_out[s, 3] = omega * ratio + y[12]
                truth_out[s, 4] = fn
                truth_out[s, 5] = P[P_RB1] * y[1] - P[P_RB2] * y[2]
                truth_out[s, 6] = km
                truth_out[s, 7] = ff
            f_half = frac + d_half * INV_TWO_PI
            if vary:
                Pl[P_TL] = (tl0 + ripple * math.sin(psi + gk * d_half)
                            + w0 + dw * ((sub + 0.5) * inv_sub))
            for k in range(20):
                yt[k] = y[k] + half * k1[k]
            _rhs(yt, k2, f_half, Pl, table, n_tab)
            for k in range(20):
                yt[k] = y[k] + half * k2[k]
            _rhs(yt, k3, f_half, Pl, table, n_tab)
            if vary:
                Pl[P_TL] = (tl0 + ripple * math.sin(psi + gk * d_full)
                            + w0 + dw * ((sub + 1) * inv_sub))
            for k in range(20):
                yt[k] = y[k] + h * k3[k]
            _rhs(yt, k4, frac + d_full * INV_TWO_PI, Pl, table, n_tab)
            for k in range(20):
                y[k] += h / 6.0 * (k1[k] + 2.0 * (k2[k] + k3[k]) + k4[k])
            dfrac = d_full * INV_TWO_PI
            frac += dfrac
            if frac >= 1.0:
                frac -= 1.0
            gfrac += dfrac * ratio
            if gfrac >= 1.0:
                gfrac -= 1.0
            psi += gk * d_full
            if psi >= TWO_PI:
                psi -= TWO_PI
            omega += alpha * h
    clock[0] = frac
    clock[1] = gfrac
    clock[2] = ptr
    clock[3] = omega
    clock[4] = psi


def antialias_taps(substeps: int, delay_samples: int,
                   attenuation_db: float = 80.0) -> np.ndarray:
    """Linear-phase low-pass FIR at the substep rate, cut-off at the output Nyquist.

    Length 2 * delay_samples * substeps + 1 (group delay ``delay_samples``
    output samples). With one substep per sample there is nothing to filter
    and the single tap 1.0 is returned.
    """
    from scipy.signal import firwin, kaiser_beta
    if substeps == 1:
        return np.ones(1)
    n = 2 * delay_samples * substeps + 1
    return firwin(n, 1.0 / substeps, window=("kaiser", kaiser_beta(attenuation_db)))
