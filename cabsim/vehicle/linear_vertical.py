"""Independent linear vertical model of the EP09 (numpy M, C, K), for checking the MuJoCo twin.

Written separately from the MJCF model and its tendon generator: the element deflections below are
typed out by hand from the drawing of the vehicle in side view, for symmetric (in-phase left/right)
vertical excitation, so roll, lateral and yaw stay zero. Coordinates (29):

    q = [x_c, z_c, θ_c, z_b1, θ_b1, z_b2, θ_b2, z_w1 … z_w4, z_s1 … z_s4, z_g1 … z_g4, x_b1, x_b2,
         x_w1 … x_w4, Ω_1 … Ω_4]

(carbody surge, bounce, pitch; bogie bounce and pitch; wheelset bounce; under each axle the sleepers
z_s (rail + sleeper masses of both rails) and the ballast masses z_g of the lumped track, Zhai et al. 2004,
both rails lumped, 2×; bogie and wheelset surge; the wheelsets' spin angle relative to rolling, a cyclic
coordinate: only its rate enters). Pitch θ is positive about +y,
so a point at longitudinal offset p_x moves down by θ p_x and a point at height offset p_z moves
forward by θ p_z. Elements (both sides lumped, 2× per side-pair):

- secondary vertical at each pivot:  δ = (z_c − a θ_c) − z_b                        2 k_sz, 2 c_sz
- secondary longitudinal (shear) and anti-yaw dampers at the spring height h_s:
  δ = x_c + θ_c (h_s − h_c) − x_b − θ_b (h_s − h_b)                                  2 k_sx, 2 c_yd
- traction link at h_t:  δ = x_c + θ_c (h_t − h_c) − x_b − θ_b (h_t − h_b)           k_t, c_t
- primary vertical per axle: δ = (z_b − w θ_b) − z_w                                 2 k_pz, 2 c_pz
- primary longitudinal per axle (the axlebox does not turn with the wheels):
  δ = x_b + θ_b (h_p − h_b) − x_w                                                    2 k_px
- longitudinal creep per wheelset (linear Kalker, both wheels): a damper on the slip
  s = (ẋ_w − r0 Ω̇)/v_e, δ̇ = ẋ_w − r0 Ω̇                                               2 f11 / v_e
  (v_e = max(v, v_min) at the running speed v)
- drive torque per axle from the speed control on the carbody's surge, T = −(r0/4)(k_x x_c + k_v ẋ_c),
  k_x = M_e ω_s², k_v = 2 M_e ω_s (M_e = M + 4 J/r0², ω_s = 2π × speed-control frequency), on Ω and,
  reacted, −T on the axle's bogie pitch (not symmetric: the control is not a passive element)
- wheel on track: Hertz k_H (linearized at Q0) in series with the rail pad (k_p ∥ c_p) on a massless
  rail head, between the wheel and the sleeper, with the rail height z_rail at the contact:
  δ = z_w − z_s − z_rail, element impedance per wheel Z(ω) = k_H (k_p + iω c_p) / (k_H + k_p + iω c_p)   2 Z
  (in :func:`matrices`, for the real M, C, K: its low-frequency form, stiffness k_H k_p / (k_H + k_p) and
  damping c_p β², β = k_H / (k_H + k_p))
- ballast: δ = z_s − z_g                                                             2 k_g, 2 c_g
- subgrade: δ = z_g                                                                  2 k_sg, 2 c_sg

Masses: surge of the bodies their masses, Ω the spin inertia J (wheelset and drive). Equations of
motion M q̈ + C q̇ + K q = B_k z_rail + B_c ż_rail. The seat vertical specific force is
f_z = z̈_c − x_s θ̈_c (+ g, a constant left out of the frequency response).
"""

from __future__ import annotations

import numpy as np

from cabsim.vehicle.parameters import EP09, EP09Parameters

NAMES = (
    "x_c", "z_c", "theta_c", "z_b1", "theta_b1", "z_b2", "theta_b2",
    *(f"z_w{j}" for j in range(1, 5)), *(f"z_s{j}" for j in range(1, 5)), *(f"z_g{j}" for j in range(1, 5)),
    "x_b1", "x_b2", *(f"x_w{j}" for j in range(1, 5)), *(f"spin_{j}" for j in range(1, 5)),
)  # fmt: skip
#: Running speed [m/s] of the longitudinal creep damping when none is given (the EP09 maximum).
DEFAULT_RUNNING_SPEED = 160 / 3.6


def contact_impedance(freq, p: EP09Parameters = EP09) -> np.ndarray:
    """Return Z(ω) [N/m] of one wheel on its rail pad: k_H (k_p + iω c_p) / (k_H + k_p + iω c_p)."""
    kh, kp, cp = p.hertz().stiffness, p.track.pad_stiffness, p.track.pad_damping
    pad = kp + 2j * np.pi * np.asarray(freq, dtype=float) * cp
    return kh * pad / (kh + pad)


def contact_low_frequency(p: EP09Parameters = EP09) -> tuple[float, float]:
    """(stiffness [N/m], damping [N s/m]) of :func:`contact_impedance` to first order in ω."""
    kh, kp, cp = p.hertz().stiffness, p.track.pad_stiffness, p.track.pad_damping
    return kh * kp / (kh + kp), cp * (kh / (kh + kp)) ** 2


def matrices(p: EP09Parameters = EP09, running_speed: float = DEFAULT_RUNNING_SPEED
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """M, C, K (29 × 29) and the rail-input matrices B_k, B_c (29 × 4, one column per axle).

    The contact element is in its low-frequency form (:func:`contact_low_frequency`); the longitudinal
    creep damping at ``running_speed`` [m/s].
    """
    n = len(NAMES)
    mass = np.diag(
        [
            p.carbody_mass,
            p.carbody_mass,
            p.carbody_inertia[1],
            p.bogie_mass,
            p.bogie_inertia[1],
            p.bogie_mass,
            p.bogie_inertia[1],
            *(4 * [p.wheelset_mass]),
            *(4 * [2 * (p.track.rail_mass + p.track.sleeper_mass)]),
            *(4 * [2 * p.track.ballast_mass]),
            *(2 * [p.bogie_mass]),
            *(4 * [p.wheelset_mass]),
            *(4 * [p.spin_inertia]),
        ]
    )
    k = np.zeros((n, n))
    c = np.zeros((n, n))
    bk = np.zeros((n, 4))
    bc = np.zeros((n, 4))

    def add(vec: np.ndarray, stiff: float, damp: float) -> None:
        k[:] += stiff * np.outer(vec, vec)
        c[:] += damp * np.outer(vec, vec)

    hc, hb, hs, ht, hp = (
        p.carbody_cg_height,
        p.bogie_cg_height,
        p.secondary_height,
        p.traction_link_height,
        p.primary_height,
    )
    kc, cc = contact_low_frequency(p)
    t = p.track
    r0 = p.wheel_radius
    creep_damping = 2 * p.kalker().f11 / max(running_speed, p.creep_min_speed)
    mass_e = p.rolling_mass  # M + 4 J / r0²
    w_s = 2 * np.pi * p.speed_control_frequency
    k_x, k_v = mass_e * w_s**2, 2 * mass_e * w_s
    for ib, a in enumerate(p.bogie_positions):
        zb, tb, xb = 3 + 2 * ib, 4 + 2 * ib, 19 + ib
        v = np.zeros(n)
        v[1], v[2], v[zb] = 1.0, -a, -1.0
        add(v, 2 * p.secondary_kz, 2 * p.secondary_cz)
        v = np.zeros(n)
        v[0], v[2], v[xb], v[tb] = 1.0, hs - hc, -1.0, -(hs - hb)
        add(v, 2 * p.secondary_kx, 2 * p.yaw_damper_c)
        v = np.zeros(n)
        v[0], v[2], v[xb], v[tb] = 1.0, ht - hc, -1.0, -(ht - hb)
        add(v, p.traction_link_k, p.traction_link_c)
        for iw_local, w in enumerate((p.axle_half_spacing, -p.axle_half_spacing)):
            iw = 2 * ib + iw_local
            zw = 7 + iw
            v = np.zeros(n)
            v[zb], v[tb], v[zw] = 1.0, -w, -1.0
            add(v, 2 * p.primary_kz, 2 * p.primary_cz)
            xw, spin = 21 + iw, 25 + iw
            v = np.zeros(n)
            v[xb], v[tb], v[xw] = 1.0, hp - hb, -1.0
            add(v, 2 * p.primary_kx, 0.0)
            v = np.zeros(n)
            v[xw], v[spin] = 1.0, -r0
            add(v, 0.0, creep_damping)
            # the drive's torque on the axle and its reaction on the bogie frame, from the carbody's surge
            k[spin, 0] += 0.25 * r0 * k_x
            k[tb, 0] -= 0.25 * r0 * k_x
            c[spin, 0] += 0.25 * r0 * k_v
            c[tb, 0] -= 0.25 * r0 * k_v
            zs, zg = 11 + iw, 15 + iw
            v = np.zeros(n)
            v[zw], v[zs] = 1.0, -1.0
            add(v, 2 * kc, 2 * cc)
            bk[:, iw] = 2 * kc * v
            bc[:, iw] = 2 * cc * v
            v = np.zeros(n)
            v[zs], v[zg] = 1.0, -1.0
            add(v, 2 * t.ballast_stiffness, 2 * t.ballast_damping)
            v = np.zeros(n)
            v[zg] = 1.0
            add(v, 2 * t.subgrade_stiffness, 2 * t.subgrade_damping)
    return mass, c, k, bk, bc


def seat_vertical_response(
    freq: np.ndarray, *, speed: float | None = None, p: EP09Parameters = EP09, step: float | None = None,
    contact: str = "exact", running_speed: float = DEFAULT_RUNNING_SPEED,
) -> np.ndarray:
    """Complex FRF rail vertical displacement → seat vertical specific force [(m/s²)/m].

    Parameters
    ----------
    freq : array, [Hz]
    speed : float > 0 [m/s] or None
        With a speed, axle j sees the profile delayed by (a_1 − a_j)/v relative to axle 1 (the
        reference); None excites all axles in phase.
    step : float > 0 [s] or None
        None: continuous time, (−ω² M + iω C + K) Q = (B_k + iω B_c) Z, acceleration −ω² Q, with the
        exact series contact impedance Z(ω) (:func:`contact_impedance`) in place of its low-frequency form
        (``contact="exact"``) or with the low-frequency form of :func:`matrices` (``"low_frequency"``, the
        twin's quasi-static rail head); with a step always the low-frequency form (the twin's element).
        h: the model stepped with semi-implicit (symplectic) Euler, v_{k+1} = v_k + h a_k,
        q_{k+1} = q_k + h v_{k+1}, a_k = M⁻¹ (F_k − K q_k − C v_k), output a_k. With
        z = e^{iωh}: V = h A/(z − 1), Q = h z V/(z − 1), hence
        (M + C h/(z − 1) + K h² z/(z − 1)²) A = F. Expanding, h/(z − 1) = 1/(iω) − h/2 + O(h²):
        the dampers act as if the masses were changed by −C h/2 (the first-order error), while the
        stiffness term is exact to O(h²).
    running_speed : float > 0 [m/s]
        Speed of the longitudinal creep damping (:func:`matrices`).
    """
    if contact not in ("exact", "low_frequency"):
        raise ValueError(f"contact must be 'exact' or 'low_frequency', got {contact!r}")
    mass, c, k, bk, bc = matrices(p, running_speed)
    out = np.empty(len(freq), dtype=complex)
    ax = np.asarray(p.axle_positions)
    kc, cc = contact_low_frequency(p)
    for i, f in enumerate(np.asarray(freq, dtype=float)):
        w = 2 * np.pi * f
        phase = np.ones(4, dtype=complex) if speed is None else np.exp(-1j * w * (ax[0] - ax) / speed)
        force = (bk + 1j * w * bc) @ phase
        if step is None and contact == "low_frequency":
            acc = -w * w * np.linalg.solve(-w * w * mass + 1j * w * c + k, force)
        elif step is None:
            # exact series impedance: the low-frequency element scaled by Z(ω) / (k_c + iω c_c)
            ratio = contact_impedance(f, p) / (kc + 1j * w * cc) - 1.0
            dyn = -w * w * mass + 1j * w * c + k
            for iw in range(4):
                g = bk[:, iw] / (2 * kc)  # e_zw − e_zs of axle iw
                dyn = dyn + ratio * 2 * (kc + 1j * w * cc) * np.outer(g, g)
            force = force * (1.0 + ratio)
            acc = -w * w * np.linalg.solve(dyn, force)
        else:
            z = np.exp(1j * w * step)
            acc = np.linalg.solve(mass + c * step / (z - 1) + k * step * step * z / (z - 1) ** 2, force)
        out[i] = acc[1] - p.seat_position[0] * acc[2]
    return out


def natural_frequencies(p: EP09Parameters = EP09) -> np.ndarray:
    """Undamped natural frequencies [Hz] of the vertical model, ascending."""
    mass, _, k, _, _ = matrices(p)
    lam = np.linalg.eigvals(np.linalg.solve(mass, k))
    return np.sort(np.sqrt(np.abs(lam.real)) / (2 * np.pi))
