"""Start state of the twin: static equilibrium (Newton on qacc(q, q̇ = 0) = 0) and the wheelsets' spin.

The equilibrium by Newton's method with a finite-difference Jacobian of ``mj_forward``; the spin velocities
by bisection on the sign of their accelerations.
"""

from __future__ import annotations

import mujoco
import numpy as np

#: [m or rad] largest change of a coordinate in one Newton step (the equilibria sought move by mm)
MAX_STEP = 0.05


def newton(m: mujoco.MjModel, d: mujoco.MjData, iterations: int, *, damped: bool,
           free: np.ndarray | None = None) -> None:
    """Newton iterations on qacc(q, q̇ = 0) = 0 with a finite-difference Jacobian, in place.

    ``damped``: a step is halved up to 8 times until it lowers max |qacc|; else the iteration stops.
    ``free``: the DOFs (qpos = qvel indices: slide and hinge joints only) solved for, and whose qacc is
    driven to zero; the others keep their positions (default: all). A step is scaled down to at most
    :data:`MAX_STEP` in any coordinate (a start on rails that no equilibrium fits, e.g. 80 mm of
    alignment over the vehicle's length, then ends near the rails, not metres away).
    """
    eps = 1e-7
    free = np.arange(m.nv) if free is None else np.asarray(free)
    jac = np.empty((free.size, free.size))
    for _ in range(iterations):
        mujoco.mj_forward(m, d)
        acc0 = d.qacc[free].copy()
        if np.abs(acc0).max() < 1e-10:
            break
        q0 = d.qpos.copy()
        for c, j in enumerate(free):
            d.qpos[:] = q0
            d.qpos[j] += eps
            mujoco.mj_forward(m, d)
            jac[:, c] = (d.qacc[free] - acc0) / eps
        step = np.linalg.lstsq(jac, acc0, rcond=None)[0]
        step *= min(1.0, MAX_STEP / max(np.abs(step).max(), 1e-300))
        d.qpos[:] = q0
        d.qpos[free] -= step
        if not damped:
            continue
        for _ in range(8):
            mujoco.mj_forward(m, d)
            if np.abs(d.qacc[free]).max() < np.abs(acc0).max():
                break
            step *= 0.5
            d.qpos[:] = q0
            d.qpos[free] -= step
        else:
            d.qpos[:] = q0
            break


def settle_spin(m: mujoco.MjModel, d: mujoco.MjData, spin: np.ndarray, bound: float) -> None:
    """Set the spin velocities Ω of the DOFs ``spin`` so that their accelerations vanish, in place.

    A wheel rolls on the radius r of its contact point, not on the nominal r0: the steady spin relative
    to rolling at v / r0 is Ω = v (1/r − 1/r0) plus what the drive's torque needs (a narrowed gauge that
    puts both wheels on their flange roots: −0.2 rad/s). q̈_spin falls monotonically with Ω (creep
    forces, saturating at μ N), so each wheelset's root is bisected in [−bound, bound] [rad/s]
    (:data:`SPIN_BISECTIONS` halvings, all four at once: their coupling through the bogie frames does not
    change the sign of q̈_spin); where q̈_spin has one sign over the whole bracket the nearer end is kept.
    """
    if spin.size == 0:
        return
    lo = np.full(spin.size, -bound)
    hi = np.full(spin.size, bound)
    for _ in range(SPIN_BISECTIONS):
        mid = 0.5 * (lo + hi)
        d.qvel[spin] = mid
        mujoco.mj_forward(m, d)
        faster = d.qacc[spin] > 0.0  # still accelerating: the root is at a larger Ω
        lo = np.where(faster, mid, lo)
        hi = np.where(faster, hi, mid)
    d.qvel[spin] = 0.5 * (lo + hi)


#: halvings of :func:`settle_spin`'s bracket (2 × 5 % of v/r0 at 160 km/h to 1e-14 rad/s)
SPIN_BISECTIONS = 50
