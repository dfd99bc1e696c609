"""Lateral wheel-rail forces of each wheelset: linear Kalker creep, gravitational stiffness, flange stop.

Per wheelset (Garg & Dukkipati linear wheelset model, with the creepages of Kalker's linear theory):

    ξ_y  = (ẏ − ẏ_a)/v − (ψ − ψ_t)             lateral creepage relative to the local track (y_a: its
                                                lateral position = alignment + curve versine, ψ_t: its
                                                heading in the frame)
    ξ_sp = ψ̇ / v                               spin term
    F_y  = −2 f22 ξ_y − 2 f23 ξ_sp − K_gy (y − y_a) + F_flange
    M_z  = 2 f23 ξ_y − 2 f33 ξ_sp − 2 f11 b0 (b0 ψ̇/v + λ (y − y_a)/r0 + b0 κ)
    F_x  = −2 f11 ξ_x,  ξ_x = (ẋ − Ω_s r0)/v       longitudinal (ẋ: the wheelset's longitudinal velocity
                                                in the frame, Ω_s its spin velocity relative to rolling)
    M_s  = −r0 F_x                               about the axle (+ rolling forwards)

where b0 κ is the yaw rate of the frame over v (the curve: the outer wheel must roll farther; the
term vanishes on the pure-rolling line y − y_a = −b0 r0 κ / λ).

with F_flange = −k_f (y − y_L − c) where y − y_L > c (left flange on the left rail), +k_f (y_R − y − c)
where y_R − y > c, and v evaluated as max(v, v_min). The term with λ is the circulatory (non-symmetric)
coupling y → ψ that makes hunting possible; it needs the state every step, so :mod:`cabsim.vehicle.creep`
adds these forces to ``qfrc_passive`` in MuJoCo's passive-force callback, after the normal forces of
:mod:`cabsim.vehicle.wheel_rail.vertical`, which it passes in.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numba
import numpy as np

if TYPE_CHECKING:
    from cabsim.vehicle.creep import CreepParameters

__all__ = ["wheelset_forces", "wheelset_terms"]


@numba.njit(cache=True)
def wheelset_terms(c, y, yd, psi, psid, yl, yr, yrate, v, psit, kappa, n_left, n_right, xd, spin_rate):
    """Return (creep_y, gravity_y, flange_l, flange_r, M_z, F_x, M_s) of one wheelset (module docstring).

    ``c``: the 11 constants of :class:`~cabsim.vehicle.creep.CreepParameters` in field order; y [m],
    ẏ [m/s], ψ [rad], ψ̇ [rad/s], rail lateral positions y_L, y_R [m], alignment rate [m/s], v [m/s],
    ψ_t [rad], κ [1/m]; the normal forces of the left and right wheel n_left, n_right [N] from
    :func:`cabsim.vehicle.wheel_rail.vertical.normal_force` (the linear theory here uses coefficients at
    the static load Q0 and does not read them), ẋ [m/s], Ω_s [rad/s]. Returns [N], [N m].
    """
    f11, f22, f23, f33, lam, r0, b0, kgy, kf, gap, vmin = (
        c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10]
    )
    inv_v = 1.0 / (v if v > vmin else vmin)
    y_rel = y - 0.5 * (yl + yr)
    xi_y = (yd - yrate) * inv_v - (psi - psit)
    spin = psid * inv_v
    fc = -2.0 * f22 * xi_y - 2.0 * f23 * spin
    mz = 2.0 * f23 * xi_y - 2.0 * f33 * spin - 2.0 * f11 * b0 * (b0 * spin + lam * y_rel / r0 + b0 * kappa)
    fg = -kgy * y_rel
    gl = (y - yl) - gap
    gr = (yr - y) - gap
    fl = -kf * gl if gl > 0.0 else 0.0
    fr = kf * gr if gr > 0.0 else 0.0
    fx = -2.0 * f11 * (xd - spin_rate * r0) * inv_v
    return fc, fg, fl, fr, mz, fx, -r0 * fx


@numba.njit(cache=True)
def _terms_many(c, y, yd, psi, psid, yl, yr, yrate, v, psit, kappa, nl, nr, xd, spin_rate):
    out = np.empty((7, y.size))
    for k in range(y.size):
        t = wheelset_terms(
            c, y[k], yd[k], psi[k], psid[k], yl[k], yr[k], yrate[k], v[k], psit[k], kappa[k], nl[k], nr[k],
            xd[k], spin_rate[k],
        )
        for j in range(7):
            out[j, k] = t[j]
    return out


def wheelset_forces(
    cp: CreepParameters, y, yd, psi, psid, y_left, y_right, y_rate, v, psi_track=0.0, curvature=0.0,
    n_left=None, n_right=None, xd=0.0, spin_rate=0.0,
) -> dict[str, np.ndarray]:
    """Lateral wheel-rail forces of a wheelset (module docstring) for scalars or arrays (broadcast).

    Parameters
    ----------
    y, yd : [m], [m/s]      wheelset lateral displacement and velocity (track frame)
    psi, psid : [rad], [rad/s]  wheelset yaw angle and rate
    y_left, y_right : [m]   lateral position of the left and right rail at the wheelset
    y_rate : [m/s]          rate of the alignment (y_left + y_right)/2
    v : [m/s]               running speed
    psi_track : [rad]       heading of the local track at the wheelset in the frame
    curvature : [1/m]       curvature κ of the frame's path (its yaw rate over v)
    n_left, n_right : [N]   normal forces of the two wheels (default 0: the linear theory does not
                            read them)
    xd : [m/s]              wheelset longitudinal velocity in the frame
    spin_rate : [rad/s]     wheelset spin velocity relative to rolling at v

    Returns
    -------
    dict with ``creep_y`` (−2 f22 ξ_y − 2 f23 ξ_sp), ``gravity_y``, ``flange_left``, ``flange_right``,
    ``force_y`` (their sum) [N], ``moment_z`` [N m], ``force_x`` [N] and ``moment_spin`` [N m], all
    acting on the wheelset.
    """
    n_left = 0.0 if n_left is None else n_left
    n_right = 0.0 if n_right is None else n_right
    args = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (y, yd, psi, psid, y_left, y_right,
                                                                       y_rate, v, psi_track, curvature,
                                                                       n_left, n_right, xd,
                                                                       spin_rate)))
    shape = args[0].shape
    fc, fg, fl, fr, mz, fx, ms = _terms_many(cp.as_array(), *(np.ascontiguousarray(a).ravel() for a in args))
    out = {"creep_y": fc, "gravity_y": fg, "flange_left": fl, "flange_right": fr, "moment_z": mz,
           "force_x": fx, "moment_spin": ms}
    out["force_y"] = ((fc + fg) + fl) + fr
    return {k: v.reshape(shape) for k, v in out.items()}
