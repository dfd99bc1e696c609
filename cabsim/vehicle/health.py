"""Divergence limits of the twin's joints and the batch run's divergence check.

A run counts as diverged where a state is non-finite or a joint is beyond its limit in
:data:`cabsim.vehicle.results.DIVERGENCE_LIMITS`, by kind: lateral and vertical slides [m], hinges [rad],
the longitudinal slides [m] (their deviation from the speed profile) and the wheelsets' spin hinges
(no limit). The batch run (:meth:`cabsim.vehicle.twin.Twin.run_inputs`) and the per-sample stepper
(:class:`cabsim.vehicle.stepper.TwinStepper`) use the same limits.
"""

from __future__ import annotations

import mujoco
import numpy as np

from cabsim.errors import SimulationError
from cabsim.vehicle import creep
from cabsim.vehicle.results import DIVERGENCE_LIMITS

__all__ = ["check_divergence", "divergence_limits", "joint_limit_kind"]


def joint_limit_kind(m: mujoco.MjModel, j: int) -> str:
    """Key of :data:`DIVERGENCE_LIMITS` for joint ``j``: "spin", "longitudinal", "slide" or "hinge"."""
    if m.jnt_user[j][0] == creep.ROLE_SPIN:
        return "spin"
    if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE:
        return "longitudinal" if abs(m.jnt_axis[j][0]) == 1.0 else "slide"
    return "hinge"


def divergence_limits(m: mujoco.MjModel) -> np.ndarray:
    """|q| per joint [m or rad] beyond which a run counts as diverged."""
    return np.array([DIVERGENCE_LIMITS[joint_limit_kind(m, j)] for j in range(m.njnt)])


def check_divergence(m: mujoco.MjModel, joint_names: list[str], qpos, qvel, sensordata, time) -> None:
    """Raise SimulationError at the first sample with a non-finite state or a joint beyond its limit."""
    limits = divergence_limits(m)
    # column extremes first (the usual outcome: nothing to report); the row search only after a failure.
    # max and min carry a NaN through and hold an inf, and a comparison with NaN is False, so this
    # passes only finite states within the limits (an infinite limit: finite values)
    if len(qpos) and (np.maximum(qpos.max(axis=0), -qpos.min(axis=0)) < limits).all() and all(
            np.isfinite(a.max()) and np.isfinite(a.min()) for a in (qvel, sensordata)):
        return
    bad = (
        ~np.isfinite(qpos).all(axis=1)
        | ~np.isfinite(qvel).all(axis=1)
        | ~np.isfinite(sensordata).all(axis=1)
    )
    over = ~(np.abs(qpos) <= limits)  # NaN counts as over
    bad |= over.any(axis=1)
    if bad.any():
        k = int(np.argmax(bad))
        cols = np.flatnonzero(over[k] | ~np.isfinite(qpos[k]))
        element = joint_names[int(cols[0])] if cols.size else "state"
        t = float(np.asarray(time)[k])
        raise SimulationError(
            f"ep09 twin diverged at t = {t:.4f} s in joint '{element}'", time=t, element=element
        )
