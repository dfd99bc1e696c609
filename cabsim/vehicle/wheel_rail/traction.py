r"""Traction and braking torque on the wheelsets: speed control and wheel-slip control (compiled).

The twin runs in a frame that follows the speed profile v(t); the vehicle's own longitudinal motion is
its deviation from it (the carbody's x slide, + ahead of the profile). The speed profile's effort and a
speed controller give the force the drive asks for at the rails, shared by the four axles:

    F = F_p + clip(−k_x x_c − k_v ẋ_c, −F_c, F_c),      F_p = M_e dv/dt,  F_c = M_e a_c   (all axles) [N]

(M_e = M + 4 J/r0², :attr:`cabsim.vehicle.parameters.EP09Parameters.rolling_mass`; x_c, ẋ_c the
carbody's deviation [m] and its rate [m/s]; a_c [m/s²] the speed control's authority). Each wheelset i
gets the torque T_i = g(s_i) r0 F / 4 about
its axle and the bogie frame −T_i (frame-mounted motors and brake units). The wheel-slip control
(anti-slip, wheel-slide protection) scales it by

    g(s) = 1 for s_d ≤ s_1,   (s_2 − s_d)/(s_2 − s_1) for s_1 < s_d < s_2,   0 for s_d ≥ s_2

with s_d the slip in the direction the torque drives it: s_d = s_i when braking (F < 0), −s_i in
traction, and the wheelset's longitudinal creepage s_i = (ẋ_i − Ω_i r0) / v_e (ẋ_i its longitudinal
velocity in the frame, Ω_i its spin velocity relative to rolling at v_e / r0, v_e = max(v, v_min):
+ when the wheels turn slower than they roll). The same functions run in the passive-force callback
(:mod:`cabsim.vehicle.creep`) and on stored states for the outputs (:func:`drive_history`).

Numeric :data:`DRIVE_NUMERIC` layout: [version, k_x N/m, k_v N s/m, F_c N, s_1, s_2].
"""

from __future__ import annotations

import math

import numba
import numpy as np

from cabsim.vehicle.parameters import EP09, EP09Parameters

__all__ = ["DRIVE_LAYOUT_VERSION", "DRIVE_NUMERIC", "DRIVE_SIZE", "drive_force", "drive_history",
           "drive_numeric", "slip_gain", "wheelset_slip"]

#: Name of the model's custom numeric holding the drive constants.
DRIVE_NUMERIC = "cabsim_drive"
DRIVE_LAYOUT_VERSION = 1.0
DRIVE_SIZE = 6


def drive_numeric(p: EP09Parameters = EP09) -> list[float]:
    """Return the :data:`DRIVE_NUMERIC` data of a parameter set (module docstring)."""
    omega = 2.0 * math.pi * p.speed_control_frequency
    mass = p.rolling_mass
    return [DRIVE_LAYOUT_VERSION, mass * omega**2, 2.0 * mass * omega, mass * p.speed_control_limit,
            p.slip_control_start, p.slip_control_end]


@numba.njit(cache=True)
def drive_force(drive, demand, x, xd):
    """Force F [N] the drive asks for at the rails, all axles (module docstring); demand F_p [N]."""
    limit = drive[3]
    return demand + min(max(-drive[1] * x - drive[2] * xd, -limit), limit)


@numba.njit(cache=True)
def wheelset_slip(xd, spin_rate, r0, v_eff):
    """Longitudinal creepage s = (ẋ − Ω r0) / v_e [-] of a wheelset (+ turning slower than rolling)."""
    return (xd - spin_rate * r0) / v_eff


@numba.njit(cache=True)
def slip_gain(drive, force, slip):
    """Wheel-slip control factor g in [0, 1] for the force F [N] and the wheelset's slip s (docstring)."""
    driven = slip if force < 0.0 else -slip
    start, end = drive[4], drive[5]
    if driven <= start:
        return 1.0
    if driven >= end:
        return 0.0
    return (end - driven) / (end - start)


@numba.njit(cache=True)
def drive_history(drive, r0, vmin, demand, speed, x, xd, wheel_xd, spin_rate):
    """Return over samples (slip (n, 4) [-], force at the rails per wheelset (n, 4) [N] = T_i / r0).

    ``demand``, ``speed``, ``x``, ``xd``: (n,) F_p [N], v [m/s], carbody x [m], ẋ [m/s];
    ``wheel_xd``, ``spin_rate``: (n, 4) wheelset ẋ [m/s] and spin velocity Ω [rad/s].
    """
    n = demand.size
    slip = np.empty((n, 4))
    force = np.empty((n, 4))
    for k in range(n):
        f = drive_force(drive, demand[k], x[k], xd[k])
        ve = speed[k] if speed[k] > vmin else vmin
        for i in range(4):
            s = wheelset_slip(wheel_xd[k, i], spin_rate[k, i], r0, ve)
            slip[k, i] = s
            force[k, i] = 0.25 * f * slip_gain(drive, f, s)
    return slip, force
