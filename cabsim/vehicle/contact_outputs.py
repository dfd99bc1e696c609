"""Wheel-rail outputs of a twin run: per-wheel forces, contact angle, flange flag, friction, lateral position.

TwinResult fields ``wheel_q``, ``wheel_y``, ``wheel_fx``, ``wheel_contact_angle``, ``wheel_flange``,
``wheel_friction``, ``wheel_tangential_ratio``, ``wheelset_lateral``, ``wheelset_slip``,
``wheelset_drive_force``, ``longitudinal_deviation`` (units in :class:`cabsim.vehicle.results.TwinResult`;
the last three from the states by :func:`cabsim.vehicle.wheel_rail.traction.drive_history`). The profile
contact's per-wheel values are those the callback computed in the run itself at the sample times
(:data:`cabsim.vehicle.creep.WHEEL_OUTPUTS`, recorded by the user sensor
:data:`cabsim.vehicle.creep.OUTPUT_SENSOR`: :func:`recorded_outputs`); without a recording they are
recomputed by the callback's own functions on the sampled states (:func:`recomputed_outputs`, the
reference the recording is tested against).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from cabsim.vehicle import creep
from cabsim.vehicle.contact.wheelset import contact_history
from cabsim.vehicle.contact.wheelset_kernel import OUT as KERNEL_OUT
from cabsim.vehicle.results import WHEELS
from cabsim.vehicle.wheel_rail.traction import drive_history

if TYPE_CHECKING:
    from cabsim.vehicle.twin import Twin

#: [rad] contact angle above which the flange point is on the flange flank (S1002 / UIC60: the rigid
#: contact jumps from the root, ≈ 0.3-0.45 rad, to the flank, ≈ 1.0-1.2 rad; Nadal's climb limit is
#: meaningful on the flank only)
FLANK_ANGLE = 0.6


def recorded_outputs(twin: Twin, sensordata: np.ndarray) -> dict[str, np.ndarray]:
    """Return the callback's per-wheel outputs (N, 8) of :data:`~cabsim.vehicle.creep.WHEEL_OUTPUTS` by name.

    Read from the recorded sensor rows (the sensors of the first substep of each sample: the callback's
    values at the sample's state and inputs).
    """
    cols = creep.output_columns(twin.model)
    first = int(cols[creep.WHEEL_OUTPUTS[0]][0])
    block = sensordata[:, first : first + creep.N_OUTPUTS].reshape(-1, 8, len(creep.WHEEL_OUTPUTS))
    return {name: block[:, :, j] for j, name in enumerate(creep.WHEEL_OUTPUTS)}  # views


def recomputed_outputs(twin: Twin, qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray, normal: np.ndarray
                       ) -> dict[str, np.ndarray]:
    """Return the profile contact's per-wheel outputs (N, 8) of WHEEL_OUTPUTS, recomputed on the states.

    :func:`cabsim.vehicle.contact.wheelset.contact_history` (the callback's own function) on the states,
    the controls and the normal forces Q ``normal`` (N, 8) [N].
    """
    m = twin.model
    n = qpos.shape[0]
    col = {k: ctrl[:, c] for k, c in twin._carrier.items()}
    joints = {(i, j): m.joint(f"wheelset_{i + 1}_{j}").id
              for i in range(4) for j in ("y", "yaw", "x", "spin")}
    states = np.empty((n, 4, 6))
    inputs = np.empty((n, 4, 10))
    for i in range(4):
        jy, jp = joints[(i, "y")], joints[(i, "yaw")]
        jx, js = joints[(i, "x")], joints[(i, "spin")]
        states[:, i] = np.stack([qpos[:, jy], qvel[:, jy], qpos[:, jp], qvel[:, jp], qvel[:, jx],
                                 qvel[:, js]], axis=1)
        inputs[:, i] = np.stack([col[f"y_rail_{i + 1}_left"], col[f"y_rail_{i + 1}_right"],
                                 col[f"y_align_rate_{i + 1}"], col["speed"], col[f"psi_track_{i + 1}"],
                                 col["curvature"], normal[:, 2 * i], normal[:, 2 * i + 1],
                                 col[f"friction_{i + 1}_left"], col[f"friction_{i + 1}_right"]], axis=1)
    c = twin.creep
    wheels, _ = contact_history(twin._contact_numeric, c.wheel_radius, c.contact_half_spacing,
                                c.min_speed, np.ascontiguousarray(states), np.ascontiguousarray(inputs))
    w = wheels.reshape(n, 8, -1)  # wheel order of WHEELS: (wheelset, left/right)
    slot = {name: k for k, name in enumerate(KERNEL_OUT)}
    return {"normal": normal, **{name: w[:, :, slot[name]] for name in creep.WHEEL_OUTPUTS[1:]}}


def contact_outputs(twin: Twin, qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray, normal: np.ndarray,
                    wheels: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
    """Wheel-rail outputs (N, 8) / (N, 4) from states, controls and normal forces (TwinResult fields).

    ``wheels``: the callback's per-wheel outputs of the run (:func:`recorded_outputs`); None: recomputed
    (:func:`recomputed_outputs`). With the nonlinear contact ``wheel_q`` is the wheel's whole vertical
    force, normal load plus the creep forces' vertical part, ``wheel_y`` its whole lateral force (normal
    and tangential); with the linear model ``wheel_q`` is the normal force and ``wheel_y`` as
    :meth:`Twin.lateral_forces`.
    """
    m = twin.model
    col = {k: ctrl[:, c] for k, c in twin._carrier.items()}
    joints = {(i, j): m.joint(f"wheelset_{i + 1}_{j}").id
              for i in range(4) for j in ("y", "yaw", "x", "spin")}
    y = np.stack([qpos[:, joints[(i, "y")]] for i in range(4)], axis=1)
    y_track = np.stack([0.5 * (col[f"y_rail_{i + 1}_left"] + col[f"y_rail_{i + 1}_right"])
                        for i in range(4)], axis=1)
    out = {"wheelset_lateral": y - y_track}
    wheel_xd = np.stack([qvel[:, joints[(i, "x")]] for i in range(4)], axis=1)
    spin_rate = np.stack([qvel[:, joints[(i, "spin")]] for i in range(4)], axis=1)
    jx = m.joint("carbody_x").id
    out["longitudinal_deviation"] = qpos[:, jx].copy()
    out["wheelset_slip"], out["wheelset_drive_force"] = drive_history(
        twin.drive_numeric, twin.creep.wheel_radius, twin.creep.min_speed,
        np.ascontiguousarray(col["traction_force"]), np.ascontiguousarray(col["speed"]),
        np.ascontiguousarray(qpos[:, jx]), np.ascontiguousarray(qvel[:, jx]), wheel_xd, spin_rate)
    nonlinear = np.asarray(col["contact_model"] == creep.CONTACT_NONLINEAR)
    if not nonlinear.any():
        lateral = linear_lateral_forces(twin, qpos, qvel, ctrl, normal)
        out.update(wheel_q=normal, wheel_y=lateral,
                   **linear_longitudinal(twin, y - y_track, qvel, col, out["wheelset_slip"]))
        # the linear model has no flange geometry: no wheelset_lateral for the derailment test's flange
        # limit (its initial equilibrium on a wildly varying gauge is not one; the flange springs hold)
        out["wheelset_lateral"] = None
        return out
    w = wheels if wheels is not None else recomputed_outputs(twin, qpos, qvel, ctrl, normal)
    sigma = np.tile([1.0, -1.0], 4)
    # flange contact: the flange point on the flank carries load (a flange-root contact, γ ≤ FLANK_ANGLE,
    # is reported with the angle of the point carrying the larger normal force)
    flange = (w["n_flange"] > 0.0) & (w["angle_flange"] > FLANK_ANGLE)
    main = np.where(w["n_flange"] > w["n_tread"], w["angle_flange"], w["angle_tread"])
    friction = np.stack([col[f"friction_{wheel}"] for wheel in WHEELS], axis=1)
    out.update(
        wheel_q=normal + w["f_up"],
        wheel_y=sigma * w["f_out"],
        wheel_fx=w["fx"].copy(),
        wheel_contact_angle=np.where(flange, w["angle_flange"], main),
        wheel_flange=flange,
        wheel_friction=friction,
        wheel_tangential_ratio=w["ratio_max"].copy(),
    )
    return out

def linear_longitudinal(twin: Twin, y_rel: np.ndarray, qvel: np.ndarray, col: dict, slip: np.ndarray
                        ) -> dict[str, np.ndarray]:
    """Linear model: F_x = −f11 ξ per wheel, ξ_L,R = s ∓ (λ y/r0 + b0 (ψ̇/v + κ)); flange spring engaged.

    ``slip``: (N, 4) the wheelsets' longitudinal creepage s = (ẋ − Ω_s r0)/v.
    """
    c = twin.creep
    n = y_rel.shape[0]
    v = np.maximum(col["speed"], c.min_speed)
    fx = np.empty((n, 8))
    flange = np.empty((n, 8), dtype=bool)
    for i in range(4):
        psid = qvel[:, twin.model.joint(f"wheelset_{i + 1}_yaw").id]
        xi = (c.conicity * y_rel[:, i] / c.wheel_radius
              + c.contact_half_spacing * (psid / v + col["curvature"]))
        fx[:, 2 * i], fx[:, 2 * i + 1] = c.f11 * (xi - slip[:, i]), -c.f11 * (xi + slip[:, i])
        flange[:, 2 * i] = y_rel[:, i] > c.flange_clearance
        flange[:, 2 * i + 1] = -y_rel[:, i] > c.flange_clearance
    # no contact angle, no friction bound in the linear model: those outputs are absent (None)
    return {"wheel_fx": fx, "wheel_flange": flange, "wheel_contact_angle": None, "wheel_friction": None,
            "wheel_tangential_ratio": None}


def linear_lateral_forces(twin: Twin, qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray,
                          normal: np.ndarray | None = None) -> np.ndarray:
    """Lateral rail force on each wheel Y (N, 8) [N], + left, from states, controls and normal forces.

    Y per wheel = ½ (creep + gravitational-stiffness force of the wheelset) + that wheel's flange
    force; the static, self-cancelling tread-angle components ±Q tan δ0 are not included.
    """
    m = twin.model
    out = np.empty((qpos.shape[0], 8))
    v = ctrl[:, twin._carrier["speed"]]
    for i in range(4):
        jy = m.joint(f"wheelset_{i + 1}_y").id
        jp = m.joint(f"wheelset_{i + 1}_yaw").id
        r = creep.wheelset_forces(
            twin.creep, qpos[:, jy], qvel[:, jy], qpos[:, jp], qvel[:, jp],
            ctrl[:, twin._carrier[f"y_rail_{i + 1}_left"]], ctrl[:, twin._carrier[f"y_rail_{i + 1}_right"]],
            ctrl[:, twin._carrier[f"y_align_rate_{i + 1}"]], v, ctrl[:, twin._carrier[f"psi_track_{i + 1}"]],
            ctrl[:, twin._carrier["curvature"]],
            None if normal is None else normal[:, 2 * i], None if normal is None else normal[:, 2 * i + 1],
        )
        half = 0.5 * (r["creep_y"] + r["gravity_y"])
        out[:, 2 * i] = half + r["flange_left"]
        out[:, 2 * i + 1] = half + r["flange_right"]
    return out
