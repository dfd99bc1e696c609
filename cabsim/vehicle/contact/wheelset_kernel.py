r"""Compiled wheel-rail contact of one wheel from its geometry table: normal split, creepages, FASTSIM.

Every function here is numba ``njit`` (no Python objects) so that the twin's passive-force callback can
call it each step. Input: the packed table of :mod:`cabsim.vehicle.contact.tables` (header
[n, d0, Δd, G], then n rows), the wheel's shift d towards its own rail [m], its vertical load Q [N] and
the wheelset's motion. Frame of one wheel ("local"): x forward, y outward (towards this wheel's rail,
away from the track centre), z down, so that the left wheel is the mirror image of the right one.

Normal forces
-------------
Row interpolation (linear in d, held at the table's ends) gives for the tread and flange point the gap
g_i, radius r_i, angle γ_i, arm (lateral distance from the wheelset centre), Hertz stiffness k_i, semi-axes
per N^(1/3) and Kalker's C_ij. The wheel's vertical approach δ solves

    Σ_i N_i cos γ_i = Q,    N_i = k_i [(δ − g_i) cos γ_i]^(3/2)   (δ > g_i; else N_i = 0)

by Newton's method from the right (the left side is convex and increasing in δ), as
:meth:`cabsim.vehicle.contact.pair.ContactPair.solve` does for its patches (there with the creep forces'
vertical components, here those are returned separately: ``up``). Hertz: a_i = a1_i N_i^(1/3),
b_i = b1_i N_i^(1/3).

Creepages (slip of the wheel's material point relative to the rail over the speed v ≥ v_min)
-------------------------------------------------------------------------------------------
With Ω the wheelset's rolling rate about its axle [rad/s] (+ rolling forwards), ψ̇_a its absolute yaw rate
(relative yaw rate + the frame's v κ) [rad/s], arm_i the point's lateral distance from the wheelset centre
and σ = +1 on the left wheel, −1 on the right (twin y to the left):

    ξ_i = (v − σ ψ̇_a arm_i − Ω r_i) / v                      longitudinal
    η_i = (u_out cos γ_i − Ω x_i sin γ_i) / v                lateral, in the contact plane
    φ_i = (−Ω sin γ_i + σ ψ̇_a cos γ_i) / v                    spin [1/m] (about the local normal)

where x_i = r_i tan γ_i ψ_out is the longitudinal offset of the point ahead of the axle that a yaw ψ_out
towards the wheel's rail gives (the wheel circle meets the inclined rail ahead of its lowest point: at a
1.1 rad flange contact and ψ = 17 mrad, 15 mm, which turns the rolling motion into lateral slip), and
u_out [m/s] is the outward lateral slip velocity of the wheelset relative to the rail,
σ (ẏ − ẏ_rail − v (ψ − ψ_track)). The rail's own curvature (its point under the wheel advancing at
v (1 − κ y) while the frame turns at v κ) is in ψ̇_a: the caller adds v κ to the relative yaw rate
(:mod:`cabsim.vehicle.wheel_rail`). FASTSIM (:func:`cabsim.vehicle.contact.fastsim.fastsim`, the same function
as ContactPair.solve) gives (F_x,i, F_s,i) on the wheel, + forward and + outward-and-up along the
contact-plane tangent (0, cos γ, −sin γ) (z down); it keeps |F| ≤ μ N_i.

Rail compliance
---------------
The rail head yields laterally under the wheel's push G = Σ N_i sin γ_i (rail pad, fastening and rail
bending lumped in a massless spring k_r per wheel): the geometry is read at the shift relative to the
deflected rail, d_e = d − G(d_e)/k_r (:func:`rail_shift`; the creep forces' lateral part is not in G).
Without it the stiff flange contact on a rigid rail passes short-wavelength alignment straight into the
wheelset (at FRA class 3, 90 km/h the wheelsets climbed their flanges).

Forces on the wheel (local lateral outward, vertical up):

    F_x   = Σ F_x,i
    F_out = Σ (F_s,i cos γ_i − N_i sin γ_i)
    F_up  = Σ F_s,i sin γ_i          (the normal forces' vertical part, Σ N_i cos γ_i = Q, is the load Q)
"""

from __future__ import annotations

import math

import numba
import numpy as np

from cabsim.vehicle.contact.fastsim import fastsim
from cabsim.vehicle.contact.tables import FIELDS, HEADER, NO_CONTACT, ROW

NF = len(FIELDS)
#: Output slots of :func:`wheel_forces` (per wheel), in order; sin_* and cos_*: of the contact angle of
#: a loaded point (0 where the point carries no load).
OUT = ("fx", "f_out", "f_up", "n_tread", "n_flange", "angle_tread", "angle_flange", "arm_tread",
       "arm_flange", "radius_tread", "radius_flange", "fs_tread", "fs_flange", "fx_tread", "fx_flange",
       "roll", "ratio_max", "rail_shift", "sin_tread", "sin_flange", "cos_tread", "cos_flange")
NOUT = len(OUT)
NEWTON_STEPS = 30  # upper bound; converges to 1e-12 relative in 4-8
RAIL_STEPS = 10  # upper bound of the rail-deflection iteration (1-2 evaluations on the tread)
RAIL_TOLERANCE = 1e-9  # [m] on the shift relative to the deflected rail (k_r × 1e-9 m = 0.03 N)
#: [m] gap difference beyond which the higher point cannot touch (a Hertz approach of 1 mm would need
#: ≈ 3 MN on a wheel)
CLEAR_GAP = 1e-3


@numba.njit(cache=True)
def row_position(table, shift):
    """(offset of the row below, weight of the row above) of the shift d [m] (held at the table's ends)."""
    n = int(table[0])
    pos = (shift - table[1]) / table[2]
    if pos <= 0.0:
        return HEADER, 0.0
    if pos >= n - 1:
        return HEADER + (n - 2) * ROW, 1.0
    k = int(pos)
    return HEADER + k * ROW, pos - k


@numba.njit(cache=True)
def field(table, lo, w, j):
    """Value j of a row, linearly interpolated between the row at offset ``lo`` and the next one."""
    return (1.0 - w) * table[lo + j] + w * table[lo + ROW + j]


def interpolate_row(table: np.ndarray, shift: float) -> np.ndarray:
    """Return the interpolated row (ROW values) at the shift d [m] (Python side, for tests and plots)."""
    lo, w = row_position(table, shift)
    return np.array([field(table, lo, w, j) for j in range(ROW)])


@numba.njit(cache=True)
def split_normal(table, lo, w, load):
    """Return the normal forces (N_tread, N_flange) [N] carrying the vertical load Q [N] (module doc)."""
    if load <= 0.0:
        return 0.0, 0.0
    g0, g1 = field(table, lo, w, 0), field(table, lo, w, NF)
    # start from the right: the lower point alone carrying Q (its approach over-estimates δ); if the
    # other point stays clear at that approach, it is the solution
    if abs(g1 - g0) >= CLEAR_GAP:  # the other point far out of reach: no approach to solve for
        return (load / math.cos(field(table, lo, w, 2)), 0.0) if g0 < g1 else \
            (0.0, load / math.cos(field(table, lo, w, NF + 2)))
    c0, k0 = math.cos(field(table, lo, w, 2)), field(table, lo, w, 4)
    c1, k1 = math.cos(field(table, lo, w, NF + 2)), field(table, lo, w, NF + 4)
    if g0 <= g1:
        delta = g0 + (load / (k0 * c0**2.5)) ** (2.0 / 3.0)
        if delta <= g1:
            return load / c0, 0.0
    else:
        delta = g1 + (load / (k1 * c1**2.5)) ** (2.0 / 3.0)
        if delta <= g0:
            return 0.0, load / c1
    for _ in range(NEWTON_STEPS):
        f = -load
        df = 0.0
        if delta > g0:
            e = (delta - g0) * c0
            f += k0 * e**1.5 * c0
            df += 1.5 * k0 * math.sqrt(e) * c0 * c0
        if delta > g1:
            e = (delta - g1) * c1
            f += k1 * e**1.5 * c1
            df += 1.5 * k1 * math.sqrt(e) * c1 * c1
        if df <= 0.0:
            break
        step = f / df
        delta -= step
        if abs(step) <= 1e-12 * delta:
            break
    n0 = k0 * ((delta - g0) * c0) ** 1.5 if delta > g0 else 0.0
    n1 = k1 * ((delta - g1) * c1) ** 1.5 if delta > g1 else 0.0
    return n0, n1


@numba.njit(cache=True)
def one_point_push(table, shift, load):
    """(G [N], dG/dd [N/m], True) where one point carries the whole load Q, else (0, 0, False).

    One point (the other's gap CLEAR_GAP or more apart, as :func:`split_normal`): N = Q / cos γ, so
    G = N sin γ = Q tan γ, with γ interpolated linearly in d: dG/dd = Q (1 + tan² γ) dγ/dd (0 where the
    table is held at its ends).
    """
    n = int(table[0])
    pos = (shift - table[1]) / table[2]
    lo, w = row_position(table, shift)
    g0, g1 = field(table, lo, w, 0), field(table, lo, w, NF)
    if abs(g1 - g0) < CLEAR_GAP:
        return 0.0, 0.0, False
    j = 2 if g0 < g1 else NF + 2
    t = math.tan(field(table, lo, w, j))
    slope = (table[lo + ROW + j] - table[lo + j]) / table[2] if 0.0 < pos < n - 1 else 0.0
    return load * t, load * (1.0 + t * t) * slope, True


@numba.njit(cache=True)
def newton_error_bound(push, slope, load, rail_stiffness, dh):
    """C [1/m] with |x₊ − x*| ≤ C s² after a Newton step s on h within one table cell (one point).

    In a cell γ is linear in d (γ' = s_γ), so h(x) = x − d + (Q/k_r) tan γ(x) is smooth there with
    h'' = (2Q/k_r) t (1 + t²) s_γ², t = tan γ = G/Q, and Newton's error after the step is
    |h''(ξ)| / (2 |h'|) s². From the point's G [N] and G' = Q (1 + t²) s_γ [N/m]
    (:func:`one_point_push`): |h''| / (2 h') = |G G' s_γ| / (k_r Q h'), taken twice for the change of
    t across the cell (|Δt| ≤ (1 + t²) |s_γ| Δd: below 1e-3 on the tread).
    """
    t = push / load
    s_gamma = slope / (load * (1.0 + t * t))
    return 2.0 * abs(push * slope * s_gamma) / (rail_stiffness * load * dh)


@numba.njit(cache=True)
def inward_force(table, shift, load):
    """Return G = Σ N_i sin γ_i [N]: the normal forces' push of the rail on the wheel towards the centre."""
    if load <= 0.0:
        return 0.0
    push, _, single = one_point_push(table, shift, load)
    if single:
        return push
    lo, w = row_position(table, shift)
    n0, n1 = split_normal(table, lo, w, load)
    g = n0 * math.sin(field(table, lo, w, 2)) if n0 > 0.0 else 0.0
    return g + n1 * math.sin(field(table, lo, w, NF + 2)) if n1 > 0.0 else g


@numba.njit(cache=True)
def rail_shift(table, shift, load, rail_stiffness):
    """Shift d_e [m] of the wheel relative to its laterally deflected rail (module docstring).

    Solves h(d_e) = d_e − d + G(d_e)/k_r = 0: where one point carries the load, by Newton's method to a
    step of RAIL_TOLERANCE or to a step within one table cell whose error bound (:func:`newton_error_bound`)
    is below it (:func:`one_point_push`); otherwise, or where that leaves the one-point region,
    by the Illinois variant of regula falsi to RAIL_TOLERANCE on h or on the bracket's width, in at most
    RAIL_STEPS steps each. Bracket: [d − G(d)/k_r, d], the
    fixed-point step's interval (h ≤ 0 at its left end wherever G does not decrease towards the rail);
    otherwise [d − 3 Q/k_r, d] (G ≤ 3 Q: contact angles below 71.5°). k_r ≤ 0: rigid rail, d_e = d.
    Known limit: with the wheel pressed onto the flange flank (shift d beyond ≈ 6.5 mm, h' up to ≈ 100)
    the steps can run out first (residual up to 1 mm of deflection, in states past derailment).
    """
    if rail_stiffness <= 0.0 or load <= 0.0:
        return shift
    push, slope, single = one_point_push(table, shift, load)
    g_hi = (push if single else inward_force(table, shift, load)) / rail_stiffness
    if g_hi <= 0.0:
        return shift
    # one point carrying Q: Newton's method on h (h' = 1 + G'/k_r from the table's slope), ended by a
    # step of at most RAIL_TOLERANCE, or by a step whose error bound is below it (newton_error_bound:
    # the step stays in its table cell, where h is smooth); where it meets a two-point contact or
    # h' ≤ 0, the bracketed solve below
    x, h, dh = shift, g_hi, 1.0 + slope / rail_stiffness
    for _ in range(RAIL_STEPS):
        if not single or dh <= 0.0:
            break
        step = h / dh
        cell = math.floor((x - table[1]) / table[2])  # not clamped: beyond the ends is not a cell
        x -= step
        if abs(step) <= RAIL_TOLERANCE:
            return x
        same_cell = math.floor((x - table[1]) / table[2]) == cell and 0 <= cell < int(table[0]) - 1
        if same_cell and newton_error_bound(push, slope, load, rail_stiffness, dh) * step * step \
                <= RAIL_TOLERANCE:
            return x
        push, slope, single = one_point_push(table, x, load)
        h, dh = x - shift + push / rail_stiffness, 1.0 + slope / rail_stiffness
    lo, hi = shift - g_hi, shift
    h_lo = inward_force(table, lo, load) / rail_stiffness - g_hi
    h_hi = g_hi
    if abs(h_lo) <= RAIL_TOLERANCE:
        return lo
    if h_lo > 0.0:
        lo = shift - 3.0 * load / rail_stiffness
        h_lo = lo - shift + inward_force(table, lo, load) / rail_stiffness
        if h_lo >= 0.0:
            return lo
    side = 0
    for _ in range(RAIL_STEPS):
        width = hi - lo
        if h_hi - h_lo <= 0.0 or width <= RAIL_TOLERANCE:
            break
        x = hi - h_hi * width / (h_hi - h_lo)
        h = x - shift + inward_force(table, x, load) / rail_stiffness
        if abs(h) <= RAIL_TOLERANCE:
            return x
        if h > 0.0:
            hi, h_hi = x, h
            if side == 1:
                h_lo *= 0.5
            side = 1
        else:
            lo, h_lo = x, h
            if side == -1:
                h_hi *= 0.5
            side = -1
    return hi - h_hi * (hi - lo) / (h_hi - h_lo) if h_hi - h_lo > 0.0 else hi


@numba.njit(cache=True)
def wheel_forces(table, shift, load, speed, rolling_rate, yaw_rate, slip_out, yaw_out, side, mu, nx, ny,
                 rail_stiffness, out):
    """Contact forces of one wheel into ``out`` (NOUT slots, :data:`OUT` order); module docstring.

    Parameters: table (packed), shift d [m] towards this wheel's rail, vertical load Q [N], speed v [m/s]
    (already ≥ v_min), rolling rate Ω [rad/s], absolute yaw rate ψ̇_a [rad/s], outward lateral slip
    velocity u_out [m/s], yaw ψ_out towards this wheel's rail relative to the track [rad], side σ (+1 left,
    −1 right), friction μ [-], FASTSIM grid nx × ny, lateral rail stiffness k_r [N/m] (≤ 0: rigid).
    """
    shift = rail_shift(table, shift, load, rail_stiffness)
    lo, w = row_position(table, shift)
    g_mod = table[3]
    n0, n1 = split_normal(table, lo, w, load)
    fx = 0.0
    f_out = 0.0
    f_up = 0.0
    ratio = 0.0
    for p in range(2):
        base = p * NF
        normal = n0 if p == 0 else n1
        radius = field(table, lo, w, base + 1)
        angle = field(table, lo, w, base + 2)
        arm = field(table, lo, w, base + 3)
        px = 0.0
        ps = 0.0
        sg = 0.0
        cg = 0.0
        if normal > 0.0:
            sg, cg = math.sin(angle), math.cos(angle)
        if normal > 0.0 and field(table, lo, w, base) < NO_CONTACT:
            scale = normal ** (1.0 / 3.0)
            a = field(table, lo, w, base + 5) * scale
            b = field(table, lo, w, base + 6) * scale
            xi = (speed - side * yaw_rate * arm - rolling_rate * radius) / speed
            eta = (slip_out * cg - rolling_rate * radius * (sg / cg) * yaw_out * sg) / speed
            phi = (-rolling_rate * sg + side * yaw_rate * cg) / speed
            px, ps = fastsim(a, b, xi, eta, phi, field(table, lo, w, base + 7), field(table, lo, w, base + 8),
                             field(table, lo, w, base + 9), g_mod, mu, normal, nx, ny)
            r = math.sqrt(px * px + ps * ps) / (mu * normal) if mu > 0.0 else 0.0
            ratio = max(ratio, r)
            fx += px
            f_out += ps * cg - normal * sg
            f_up += ps * sg
        elif normal > 0.0:  # loaded, outside the table's points (never with a packed table): no FASTSIM
            f_out -= normal * sg
        out[3 + p] = normal
        out[5 + p] = angle
        out[7 + p] = arm
        out[9 + p] = radius
        out[11 + p] = ps
        out[13 + p] = px
        out[18 + p] = sg
        out[20 + p] = cg
    out[0] = fx
    out[1] = f_out
    out[2] = f_up
    out[15] = field(table, lo, w, ROW - 1)
    out[16] = ratio
    out[17] = shift


def wheel_forces_dict(table: np.ndarray, shift: float, load: float, speed: float, rolling_rate: float,
                      yaw_rate: float = 0.0, slip_out: float = 0.0, yaw_out: float = 0.0,
                      side: float = -1.0, mu: float = 0.3, nx: int = 8, ny: int = 8,
                      rail_stiffness: float = 0.0) -> dict[str, float]:
    """Python-side call of :func:`wheel_forces`: returns the :data:`OUT` slots by name."""
    out = np.zeros(NOUT)
    wheel_forces(np.ascontiguousarray(table, dtype=np.float64), float(shift), float(load), float(speed),
                 float(rolling_rate), float(yaw_rate), float(slip_out), float(yaw_out), float(side),
                 float(mu), int(nx), int(ny), float(rail_stiffness), out)
    return dict(zip(OUT, (float(x) for x in out), strict=True))
