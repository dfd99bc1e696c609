"""Drive signals of the EP09 twin: track inputs → control vectors, frame loads and rates (vectorized).

:func:`drive_signals` is :meth:`cabsim.vehicle.twin.Twin.drive`: the frame and loads of the moving, canted
track frame (see :mod:`cabsim.vehicle.twin`), the rails' rounding of cant-ramp kinks over
:data:`RAIL_BENDING_LENGTH`, and the curve under each axle (:func:`curve_geometry`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from cabsim.errors import InputError
from cabsim.track.adhesion import CONTACT_MODELS, DEFAULT_CONTACT_MODEL, DRY_FRICTION
from cabsim.vehicle.creep import CONTACT_LINEAR, CONTACT_NONLINEAR
from cabsim.vehicle.inputs import check_inputs
from cabsim.vehicle.parameters import GRAVITY
from cabsim.vehicle.results import WHEELS, DriveSignals

if TYPE_CHECKING:
    from cabsim.track import TrackInputs
    from cabsim.vehicle.twin import Twin


# Length [m] over which the rails round the kinks of a linear cant ramp (moving average of the design
# cant): ASSUMED ≈ 2/β with β = (k/(4 E I))^(1/4) ≈ 1.0 1/m for UIC60 (E I = 6.6e6 N m², UIC60) on
# a track modulus k ≈ 3e7 N/m². Without it the step of the twist rate at a ramp end would hit the
# wheelsets as a velocity step.
RAIL_BENDING_LENGTH = 2.0


def _moving_average(sig: np.ndarray, val: np.ndarray, x: np.ndarray, length: float):
    """Return the moving average over ``length`` [m] of the piecewise-linear table (sig, val), at positions x.

    Returns (value, d/ds, d²/ds²) at x: with Φ = ∫ val ds, value = (Φ(x + L/2) − Φ(x − L/2)) / L,
    slope = (val(x + L/2) − val(x − L/2)) / L, second derivative = (val'(x + L/2) − val'(x − L/2)) / L
    (val' the slope of the table's segment). Beyond its ends the table is continued linearly with its end
    segments (exact for a cant ramp or a constant cant running past the end of the inputs).
    """
    if len(sig) < 2 or not np.any(val):
        return np.full_like(x, val[0]), np.zeros_like(x), np.zeros_like(x)
    half = 0.5 * length
    grad = np.diff(val) / np.diff(sig)  # slope of each segment
    big = np.concatenate([[0.0], np.cumsum(0.5 * (val[1:] + val[:-1]) * np.diff(sig))])

    def ends(p):
        # segment index, value, integral from sig[0] (the table continued linearly beyond its ends)
        k = np.clip(np.searchsorted(sig, p, side="right") - 1, 0, len(sig) - 2)
        dx = p - sig[k]
        return k, val[k] + grad[k] * dx, big[k] + val[k] * dx + 0.5 * grad[k] * dx * dx

    k_hi, v_hi, i_hi = ends(x + half)
    k_lo, v_lo, i_lo = ends(x - half)
    return (i_hi - i_lo) / length, (v_hi - v_lo) / length, (grad[k_hi] - grad[k_lo]) / length


def drive_signals(twin: Twin, inputs: TrackInputs) -> DriveSignals:
    """Control sequence and seat-frame corrections for the given track inputs (vectorized)."""
    n = check_inputs(inputs)
    t = np.asarray(inputs.time, dtype=float)
    step = float(t[1] - t[0])
    substeps = round(step / twin.dt)
    if (
        substeps < 1
        or abs(substeps * twin.dt - step) > 1e-9 * max(step, 1e-12) + 1e-12
        or not np.allclose(np.diff(t), step, rtol=1e-6, atol=1e-12)
    ):
        raise InputError(
            f"track inputs: 'time' must be uniform with a step that is a multiple of the model time step "
            f"{twin.dt} s, got {step} s"
        )
    s = np.asarray(inputs.distance, dtype=float)
    v = np.asarray(inputs.speed, dtype=float)
    kappa_in = np.asarray(inputs.curvature, dtype=float)
    phi_in = np.asarray(inputs.cant_angle, dtype=float)
    ctrl = np.zeros((twin.drive_columns, n)).T  # column-major: filled column by column below
    z = np.asarray(inputs.z_rail, dtype=float)
    zr = np.asarray(inputs.z_rail_rate, dtype=float)
    # track twist: the rails under axle a are rolled by φ(s + a) − φ(s) relative to the frame F.
    # φ and κ along the route come from the carbody samples and, where the inputs carry them
    # (cabsim.track.TrackInputs: axle_cant_angle, axle_curvature), the samples under each axle, so
    # that the leading axles see the real route up to 5.6 m beyond the run's last carbody position
    # (and the trailing ones before its first): no end-of-run artefact in a transition.
    b0 = twin.parameters.contact_half_spacing
    sig_phi, tab_phi = route_table(twin, s, phi_in, getattr(inputs, "axle_cant_angle", None))
    sig_kap, tab_kap = route_table(twin, s, kappa_in, getattr(inputs, "axle_curvature", None))
    # the rails cannot follow the kinks of a linear cant ramp: cant as the rails carry it, rounded over
    # RAIL_BENDING_LENGTH (value, slope, second derivative in s); the frame uses the same cant.
    phi_f, dphi_f, ddphi_f = _moving_average(sig_phi, tab_phi, s, RAIL_BENDING_LENGTH)
    acc_in = np.asarray(inputs.acceleration, dtype=float)
    phi_rate = v * dphi_f  # dφ/dt [rad/s]
    phi_acc = v * v * ddphi_f + acc_in * dphi_f  # d²φ/dt² [rad/s²]
    z_twist = np.zeros_like(z)
    zr_twist = np.zeros_like(z)
    for i, a in enumerate(twin.axle_positions):
        phi_a, dphi_a, _ = _moving_average(sig_phi, tab_phi, s + a, RAIL_BENDING_LENGTH)
        dphi = phi_a - phi_f
        dphi_rate = v * dphi_a - phi_rate
        z_twist[:, 2 * i], z_twist[:, 2 * i + 1] = b0 * dphi, -b0 * dphi
        zr_twist[:, 2 * i], zr_twist[:, 2 * i + 1] = b0 * dphi_rate, -b0 * dphi_rate
    z = z + z_twist
    zr = zr + zr_twist
    for k, w in enumerate(WHEELS):
        ctrl[:, twin._carrier[f"z_rail_{w}"]] = z[:, k]
        ctrl[:, twin._carrier[f"z_rail_rate_{w}"]] = zr[:, k]
    # contact model and each wheel's friction (cabsim.track.adhesion; inputs without them: the defaults)
    model = getattr(inputs, "contact_model", DEFAULT_CONTACT_MODEL)
    if model not in CONTACT_MODELS:
        raise InputError(f"track inputs: contact_model must be one of {CONTACT_MODELS}, got {model!r}")
    ctrl[:, twin._carrier["contact_model"]] = CONTACT_NONLINEAR if model == "nonlinear" else CONTACT_LINEAR
    friction = getattr(inputs, "friction", None)
    mu = np.full((n, 8), DRY_FRICTION) if friction is None else np.asarray(friction, dtype=float)
    if mu.shape != (n, 8) or not (np.isfinite(mu).all() and (mu > 0.0).all()):
        raise InputError(f"track inputs: friction must be (N, 8) finite values > 0, got shape {mu.shape}")
    for k, w in enumerate(WHEELS):
        ctrl[:, twin._carrier[f"friction_{w}"]] = mu[:, k]
    # Loads of the rigid frame F at a point r = (x, y, z) of F (origin: track centre at s, rail top):
    # a_F(r) = a_0 + ω̇_F × r + ω_F × (ω_F × r), in F: a_0 = (v̇, v² κ cos φ, −v² κ sin φ),
    # ω_F = (φ̇, ψ̇ sin φ, ψ̇ cos φ), ψ̇ = v κ, ψ̈ = v² κ' + v̇ κ, φ̇ and φ̈ from the rounded cant.
    # Each body feels l = g_F − g_MJ − a_F at its centre of mass (g_F = (0, −g sin φ, −g cos φ)) and
    # −I ω̇_F about its hinge axes. The wheelsets' relative motion along the versine (y_t in the creep
    # inputs) supplies the rest of their absolute acceleration. Neglected: Coriolis 2 ω_F × v_rel
    # (it needs the state; < 0.01 m/s² at the seat in a 100 m transition at 160 km/h, tested).
    v2 = v * v
    sin_p, cos_p = np.sin(phi_f), np.cos(phi_f)
    kappa_slope = (np.interp(s + 1e-3, sig_kap, tab_kap) - np.interp(s - 1e-3, sig_kap, tab_kap)) / 2e-3
    psi_rate = np.asarray(inputs.yaw_rate, dtype=float)
    psi_acc = v2 * kappa_slope + acc_in * kappa_in
    omega = np.stack([phi_rate, psi_rate * sin_p, psi_rate * cos_p], axis=-1)
    omega_dot = np.stack(
        [
            phi_acc,
            psi_acc * sin_p + psi_rate * phi_rate * cos_p,
            psi_acc * cos_p - psi_rate * phi_rate * sin_p,
        ],
        axis=-1,
    )
    a0 = np.stack([acc_in, v2 * kappa_in * cos_p, -v2 * kappa_in * sin_p], axis=-1)
    g_rel = np.stack([np.zeros_like(v), -GRAVITY * sin_p, GRAVITY - GRAVITY * cos_p], axis=-1)

    # a_F(r) = a0 + A r with A = [ω̇]× + [ω]×[ω]× (N, 3, 3), evaluated once for all bodies
    wx, wy, wz = omega.T
    ax_, ay_, az_ = omega_dot.T
    lin = np.empty((n, 3, 3))
    lin[:, 0, 0], lin[:, 0, 1], lin[:, 0, 2] = -(wy * wy + wz * wz), -az_ + wx * wy, ay_ + wx * wz
    lin[:, 1, 0], lin[:, 1, 1], lin[:, 1, 2] = az_ + wx * wy, -(wx * wx + wz * wz), -ax_ + wy * wz
    lin[:, 2, 0], lin[:, 2, 1], lin[:, 2, 2] = -ay_ + wx * wz, ax_ + wy * wz, -(wx * wx + wy * wy)
    g_minus_a0 = g_rel - a0

    def frame_load(x: float, y: float, zb: float) -> np.ndarray:
        return g_minus_a0 - (lin[:, :, 0] * x + lin[:, :, 1] * y + lin[:, :, 2] * zb)  # (N, 3) [m/s²]

    loads = {}
    for (body, j), (col, gain) in twin._load_ids.items():
        if body not in loads:
            lxyz = frame_load(twin._body_x[body], 0.0, twin._body_z[body])
            loads[body] = dict(zip(("x", "y", "z"), lxyz.T, strict=True))
            loads[body].update(zip(("roll", "pitch", "yaw"), (-omega_dot).T, strict=True))
            # spin: the wheelset rolls at v / r0, so its absolute spin acceleration has v̇ / r0 as well
            loads[body]["spin"] = -omega_dot[:, 1] - acc_in / twin.creep.wheel_radius
        ctrl[:, col] = gain * loads[body][j]
    y = np.asarray(inputs.y_rail, dtype=float).copy()
    yr = np.asarray(inputs.y_rail_rate, dtype=float).copy()
    y_curve, y_curve_rate, psi_track = curve_geometry(twin, s, v, kappa_in, table=(sig_kap, tab_kap))
    for i in range(4):
        for w in (2 * i, 2 * i + 1):
            y[:, w] += y_curve[:, i]
            yr[:, w] += y_curve_rate[:, i]
        ctrl[:, twin._carrier[f"psi_track_{i + 1}"]] = psi_track[:, i]
    ctrl[:, twin._carrier["curvature"]] = kappa_in
    ctrl[:, twin._carrier["speed"]] = v
    # the speed profile's effort at the rails, all axles: F_p = M_e v̇ (cabsim.vehicle.wheel_rail.traction)
    ctrl[:, twin._carrier["traction_force"]] = twin.rolling_mass * acc_in
    for k, w in enumerate(WHEELS):
        ctrl[:, twin._carrier[f"y_rail_{w}"]] = y[:, k]
    for i in range(4):
        ctrl[:, twin._carrier[f"y_align_rate_{i + 1}"]] = 0.5 * (yr[:, 2 * i] + yr[:, 2 * i + 1])
    # the frame's load at the seat (for f = r − R_sᵀ l_seat)
    carbody_load = frame_load(*twin.parameters.seat_position)
    frame_rate = omega
    return DriveSignals(np.ascontiguousarray(ctrl), carbody_load, frame_rate, substeps, zr[0].copy(),
                        twin.ncontrol)

def route_table(twin: Twin, s: np.ndarray, values: np.ndarray, axle_values) -> tuple[np.ndarray, np.ndarray]:
    """Return (σ, value) samples along the route, increasing σ.

    The carbody's (s, values) and, if given, the axles' (s + a_i, axle_values[:, i]); the first
    occurrence is kept where σ repeats.
    """
    if axle_values is None:
        sig, val = s, values
    else:
        av = np.asarray(axle_values, dtype=float)
        if av.shape != (s.shape[0], 4):
            raise InputError(
                f"track inputs: axle values have shape {av.shape}, expected {(s.shape[0], 4)}"
            )
        sig = np.concatenate([s] + [s + a for a in twin.axle_positions])
        val = np.concatenate([values] + [av[:, i] for i in range(4)])
    sig_u, first = np.unique(sig, return_index=True)
    return sig_u, val[first]

def curve_geometry(
    twin: Twin,
    s: np.ndarray,
    v: np.ndarray,
    kappa: np.ndarray,
    ds: float = 0.05,
    table: tuple[np.ndarray, np.ndarray] | None = None,
):
    """Position and heading of the track under each axle in the frame F (tangent at s).

    With K(σ) = ∫ κ dσ and J(σ) = ∫ K dσ along the route, the track centreline at s + a lies at
    y_t = J(s+a) − J(s) − a K(s) (the versine, κ a²/2 on an arc) with heading ψ_t = K(s+a) − K(s)
    (κ a on an arc); dy_t/dt = v (K(s+a) − K(s) − a κ(s)). κ(σ) is interpolated in ``table``
    (σ [m], κ [1/m], increasing σ; default the carbody samples (s, kappa)); beyond its range it is
    held at its end values.

    Returns
    -------
    (y_t (N, 4) [m], dy_t/dt (N, 4) [m/s], ψ_t (N, 4) [rad])
    """
    n = s.shape[0]
    sig, kap = (s, kappa) if table is None else table
    if not np.any(kappa) and not np.any(kap):
        z = np.zeros((n, 4))
        return z, z.copy(), z.copy()
    reach = max(abs(a) for a in twin.axle_positions) + 1.0
    grid = np.arange(s.min() - reach, s.max() + reach + ds, ds)
    k_grid = np.interp(grid, sig, kap)
    big_k = np.concatenate([[0.0], np.cumsum(0.5 * (k_grid[1:] + k_grid[:-1]) * ds)])
    big_j = np.concatenate([[0.0], np.cumsum(0.5 * (big_k[1:] + big_k[:-1]) * ds)])
    k0 = np.interp(s, grid, big_k)
    j0 = np.interp(s, grid, big_j)
    y_t = np.empty((n, 4))
    yd_t = np.empty((n, 4))
    psi_t = np.empty((n, 4))
    for i, a in enumerate(twin.axle_positions):
        ka = np.interp(s + a, grid, big_k)
        y_t[:, i] = np.interp(s + a, grid, big_j) - j0 - a * k0
        psi_t[:, i] = ka - k0
        yd_t[:, i] = v * (ka - k0 - a * kappa)
    return y_t, yd_t, psi_t
