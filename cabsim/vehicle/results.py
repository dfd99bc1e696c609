"""Results and per-step drive signals of the EP09 twin (what a run produces and what it is driven by)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np

WHEELS = tuple(f"{i}_{s}" for i in range(1, 5) for s in ("left", "right"))
# limits beyond which the run is declared diverged (far outside any physical motion of the vehicle):
# lateral and vertical slides [m], hinges [rad], the longitudinal slides' deviation from the speed
# profile [m] (a sliding train overruns it by metres) and the spin hinges [rad] (no limit: the angle of
# a slipping wheelset grows without bound)
DIVERGENCE_LIMITS = {"slide": 0.5, "hinge": 0.5, "longitudinal": 50.0, "spin": float("inf")}


@dataclass
class TwinResult:
    """Output of a twin run, all on the simulation clock (N samples); units in brackets.

    Attributes
    ----------
    time [s], distance [m], speed [m/s], curvature [1/m], cant_angle [rad] : (N,)
    seat_specific_force : (N, 3) [m/s²], f = a − g in the seat frame
    seat_angular_velocity : (N, 3) [rad/s], in the seat frame
    wheel_q : (N, 8) [N] vertical wheel-rail force per wheel (order of ``WHEELS``)
    wheel_y : (N, 8) [N] lateral force of the rail on each wheel (+ left)
    y_over_q, dq_over_q : (N, 8) [-] Y/Q and (Q − Q0)/Q0
    wheel_fx : (N, 8) [N] longitudinal creep force of the rail on each wheel (+ forward)
    wheel_contact_angle : (N, 8) [rad] contact angle (the flange point's when the flange flank carries
        load, else that of the point with the larger normal force; + towards the flange); NaN with the
        linear contact model (None)
    wheel_flange : (N, 8) bool, the flange flank in contact (contact angle above
        ``cabsim.vehicle.contact_outputs.FLANK_ANGLE``; linear model: the flange spring engaged)
    wheel_friction : (N, 8) [-] friction coefficient μ in effect (linear model: None, no bound)
    wheel_tangential_ratio : (N, 8) [-] largest |F_t| / (μ N) of the wheel's contact points (≤ 1;
        linear: None)
    wheelset_lateral : (N, 4) [m] wheelset lateral displacement relative to the track centre line (+ left);
        nonlinear contact only (linear: None)
    longitudinal_deviation : (N,) [m] the carbody's position ahead of the speed profile's (its x slide)
    wheelset_slip : (N, 4) [-] longitudinal creepage of each wheelset, (ẋ − Ω_s r0) / v (+ turning slower
        than rolling: sliding under braking; − spinning in traction)
    wheelset_drive_force : (N, 4) [N] traction (+) or braking (−) force of each axle's drive at the rails,
        T / r0, after the wheel-slip control (:mod:`cabsim.vehicle.wheel_rail.traction`)
    suspension : dict name → (N,) deflection [m] of each suspension tendon from static equilibrium
    bodies : dict joint name → (N,) position [m or rad]; '<joint>_vel' → velocity
    info : dict (backend, wall time [s], real-time factor)
    """

    time: np.ndarray
    distance: np.ndarray
    speed: np.ndarray
    curvature: np.ndarray
    cant_angle: np.ndarray
    seat_specific_force: np.ndarray
    seat_angular_velocity: np.ndarray
    wheel_q: np.ndarray
    wheel_y: np.ndarray
    y_over_q: np.ndarray
    dq_over_q: np.ndarray
    suspension: dict[str, np.ndarray] = field(default_factory=dict)
    bodies: dict[str, np.ndarray] = field(default_factory=dict)
    info: dict = field(default_factory=dict)
    wheel_fx: np.ndarray | None = None
    wheel_contact_angle: np.ndarray | None = None
    wheel_flange: np.ndarray | None = None
    wheel_friction: np.ndarray | None = None
    wheel_tangential_ratio: np.ndarray | None = None
    wheelset_lateral: np.ndarray | None = None
    wheelset_slip: np.ndarray | None = None
    longitudinal_deviation: np.ndarray | None = None
    wheelset_drive_force: np.ndarray | None = None


@dataclass(frozen=True)
class DriveSignals:
    """Everything a run needs per step, precomputed from the track inputs (see :meth:`Twin.drive`)."""

    ctrl: np.ndarray  # (N, ≤ ncontrol) leading columns of the control vectors [ctrl | qfrc_applied |
    #                   userdata] on the input clock; the columns after them are 0 at every sample
    carbody_load: np.ndarray  # (N, 3) l of the frame at the driver seat [m/s²] in the track frame
    frame_rate: np.ndarray  # (N, 3) ω_F [rad/s] in the track frame
    substeps: int  # model steps per input sample
    rail_rate0: np.ndarray  # (8,) vertical rail rates at t = 0 [m/s] (initial wheelset velocities)
    width: int = 0  # ncontrol, the whole control vector's length (0: ctrl's own width)

    def fine_ctrl(self, start: int, stop: int, out: np.ndarray | None = None) -> np.ndarray:
        """Return the controls of input samples [start, stop) on the model clock, linearly interpolated.

        Substep j of sample k gets u_k + (j/n)(u_{k+1} − u_k) (u_{N} := u_{N−1}); shape ((stop−start) n,
        ncontrol), the columns beyond ``ctrl`` 0. ``out``: an array of that shape to fill instead (its
        columns beyond ``ctrl`` are left as they are: zeros, for the same result).
        """
        n = self.substeps
        if out is None:
            out = np.zeros(((stop - start) * n, max(self.width, self.ctrl.shape[1])))
        _interpolate(self.ctrl, start, stop, n, out)
        return out

    def row(self, k: int) -> np.ndarray:
        """Return the whole control vector (ncontrol,) of input sample k."""
        out = np.zeros(max(self.width, self.ctrl.shape[1]))
        out[: self.ctrl.shape[1]] = self.ctrl[k]
        return out


@numba.njit(cache=True)
def _interpolate(ctrl, start, stop, n, out):
    """Row (k − start) n + j of ``out`` = u_k + (j/n)(u_{k+1} − u_k), k in [start, stop) (DriveSignals)."""
    last = ctrl.shape[0] - 1
    for k in range(start, stop):
        nk = min(k + 1, last)
        for j in range(n):
            frac = j / n
            row = (k - start) * n + j
            for c in range(ctrl.shape[1]):
                u = ctrl[k, c]
                out[row, c] = u + frac * (ctrl[nk, c] - u)
