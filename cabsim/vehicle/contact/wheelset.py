r"""Nonlinear wheel-rail forces of one twin wheelset from its wheel loads: profile tables, Hertz, FASTSIM.

Per wheel (σ = +1 left, −1 right; twin frame: x forward, y left, z up):

* shift towards its own rail d_L = y − y_L, d_R = y_R − y (y_L, y_R: the rails' lateral positions);
* its vertical load Q [N] (from the vertical contact model of the caller);
* :func:`cabsim.vehicle.contact.wheelset_kernel.wheel_forces` on the packed table of the custom numeric
  :data:`CONTACT_NUMERIC`, with v_e = max(v, v_min), the wheelset's forward speed v_e + ẋ (ẋ its
  longitudinal velocity in the frame), rolling rate Ω = v_e / r0 + Ω_s (Ω_s its spin velocity relative
  to rolling at v_e), absolute yaw rate
  ψ̇ + v_e κ (the frame turns at v κ: the curve term of the longitudinal creepages), outward slip
  u_out = σ ((ẏ − ẏ_a) − v_e (ψ − ψ_t)), yaw towards the wheel's rail σ (ψ − ψ_t), and the wheel's
  friction μ.

Generalised forces on the wheelset's joints (contact point at depth r_p below the axle centre and at
σ arm_p from it; the vertical load Q = Σ_p N_p cos γ_p is applied by the caller at σ b0):

    F_y    = Σ_w σ F_out,w                      F_z = Σ_w F_up,w
    M_roll = Σ_w Σ_p σ [(arm_p − b0) N_p cos γ_p + arm_p F_s,p sin γ_p + r_p (F_s,p cos γ_p − N_p sin γ_p)]
    M_yaw  = −Σ_w Σ_p σ arm_p F_x,p
    F_x    = Σ_w Σ_p F_x,p                      M_spin = −Σ_w Σ_p r_p F_x,p   (about the axle, + rolling)

(the moments of the forces about the wheelset centre; the longitudinal offset of a point ahead of the
axle is left out of the moment arms). Numeric layout of :data:`CONTACT_NUMERIC`: [version, nx, ny,
lateral rail stiffness k_r N/m, packed table (:func:`cabsim.vehicle.contact.tables.pack`)], built by
:func:`contact_numeric`.
"""

from __future__ import annotations

import numba
import numpy as np

from cabsim.vehicle.contact.pair import ContactPair
from cabsim.vehicle.contact.profiles import read_profile
from cabsim.vehicle.contact.tables import pack, wheel_table
from cabsim.vehicle.contact.wheelset_kernel import NOUT, wheel_forces

__all__ = ["CONTACT_NUMERIC", "FASTSIM_GRID", "WHEEL_SLOTS", "contact_history", "contact_numeric",
           "wheelset_contact"]

CONTACT_NUMERIC = "cabsim_contact"
CONTACT_LAYOUT_VERSION = 1.0
CONTACT_FIXED = 4  # values before the table
#: FASTSIM grid of the hot path (elements per strip, strips); its error: docs/validation.md (contact).
FASTSIM_GRID = (6, 6)
GAUGE = 1.435  # [m]
FLANGE_BACK_SPACING = 1.360  # [m] S1002 wheelset, as the Manchester benchmark
#: Per-wheel outputs of :func:`wheelset_contact`: the kernel's OUT slots, then Q [N], d [m], μ [-].
WHEEL_SLOTS = NOUT + 3


def contact_numeric(nominal_radius: float, rail_stiffness: float, grid: tuple[int, int] = FASTSIM_GRID
                    ) -> np.ndarray:
    """Return the :data:`CONTACT_NUMERIC` data: the S1002/UIC60 1:40 table at ``nominal_radius`` [m]."""
    from cabsim.vehicle.contact import S1002_WHEEL, UIC60_RAIL

    pair = ContactPair(read_profile(S1002_WHEEL), read_profile(UIC60_RAIL), gauge=GAUGE,
                       flange_back_spacing=FLANGE_BACK_SPACING, nominal_radius=nominal_radius)
    head = [CONTACT_LAYOUT_VERSION, float(grid[0]), float(grid[1]), float(rail_stiffness)]
    return np.concatenate([head, pack(wheel_table(pair))])


@numba.njit(cache=True)
def wheelset_contact(numeric, r0, b0, vmin, y, yd, psi, psid, yl, yr, yrate, v, psit, kappa, q_left,
                     q_right, mu_left, mu_right, xd, spin_rate, wheels):
    """Return (F_y [N], F_z [N], M_roll [N m], M_yaw [N m], F_x [N], M_spin [N m]) of one wheelset.

    Module docstring; ``xd`` [m/s] and ``spin_rate`` [rad/s]: ẋ and Ω_s.

    ``wheels``: (2, WHEEL_SLOTS) output, left then right wheel: the kernel's OUT slots, Q, d, μ.
    """
    nx, ny, rail_stiffness = int(numeric[1]), int(numeric[2]), numeric[3]
    table = numeric[CONTACT_FIXED:]
    ve = v if v > vmin else vmin
    omega = ve / r0 + spin_rate
    forward = ve + xd
    yaw_rate = psid + ve * kappa
    slip = (yd - yrate) - ve * (psi - psit)
    fy = 0.0
    fz = 0.0
    mx = 0.0
    mz = 0.0
    fx_sum = 0.0
    my = 0.0
    for w in range(2):
        sigma = 1.0 if w == 0 else -1.0
        shift = (y - yl) if w == 0 else (yr - y)
        load = q_left if w == 0 else q_right
        mu = mu_left if w == 0 else mu_right
        out = wheels[w]
        wheel_forces(table, shift, load, forward, omega, yaw_rate, sigma * slip, sigma * (psi - psit), sigma,
                     mu, nx, ny, rail_stiffness, out)
        out[NOUT] = load
        out[NOUT + 1] = shift
        out[NOUT + 2] = mu
        fy += sigma * out[1]
        fz += out[2]
        for p in range(2):
            normal, arm, radius = out[3 + p], out[7 + p], out[9 + p]
            if normal <= 0.0:  # no load: no force, no moment
                continue
            fs, fx = out[11 + p], out[13 + p]
            sg, cg = out[18 + p], out[20 + p]
            mx += sigma * ((arm - b0) * normal * cg + arm * fs * sg + radius * (fs * cg - normal * sg))
            mz -= sigma * arm * fx
            fx_sum += fx
            my -= radius * fx
    return fy, fz, mx, mz, fx_sum, my


@numba.njit(cache=True)
def contact_history(numeric, r0, b0, vmin, states, inputs):
    """:func:`wheelset_contact` over samples and wheelsets.

    ``states`` (n, 4, 6): [y, ẏ, ψ, ψ̇, ẋ, Ω_s] per wheelset; ``inputs`` (n, 4, 10): [y_L, y_R, ẏ_a, v,
    ψ_t, κ, Q_L, Q_R, μ_L, μ_R]. Returns (wheels (n, 4, 2, WHEEL_SLOTS), forces (n, 4, 6) [F_y, F_z,
    M_roll, M_yaw, F_x, M_spin]).
    """
    n = states.shape[0]
    wheels = np.zeros((n, 4, 2, WHEEL_SLOTS))
    forces = np.zeros((n, 4, 6))
    for k in range(n):
        for i in range(4):
            s = states[k, i]
            c = inputs[k, i]
            f = wheelset_contact(numeric, r0, b0, vmin, s[0], s[1], s[2], s[3], c[0], c[1], c[2], c[3], c[4],
                                 c[5], c[6], c[7], c[8], c[9], s[4], s[5], wheels[k, i])
            for j in range(6):
                forces[k, i, j] = f[j]
    return wheels, forces
