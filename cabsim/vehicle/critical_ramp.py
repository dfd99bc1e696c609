r"""Nonlinear critical speed of the twin by a speed ramp-down on tangent ideal track.

The linear critical speed (:func:`cabsim.vehicle.modes.critical_speed`) is where the first eigenvalue of
the linearization crosses into Re λ ≥ 0. Above it a disturbed wheelset hunts with an amplitude that grows
until the nonlinearity of the contact (flange) bounds it: a limit cycle. The limit cycle may survive
below the linear critical speed (a subcritical bifurcation); the lowest speed where it still exists is
the nonlinear critical speed v_nl, found here as Polach and others do in multibody simulation: start
above the linear critical speed on straight, level, ideal track, kick the wheelsets with a lateral
alignment bump (:data:`DISTURBANCE_LENGTH` long, amplitude ``disturbance``), hold the speed, then
decelerate slowly and record where the oscillation dies out:

    v_nl = speed at the last peak of the wheelset lateral displacement (largest of the four wheelsets,
           relative to the track centre line) at or above ``threshold`` (default 1 mm),

``v_lin − v_nl`` is the hysteresis. The ramp takes time to follow the amplitude: a decaying oscillation
falls below the threshold only after ln(A/threshold)/|σ| seconds, so the estimate is low by up to that
times the deceleration; halve the deceleration to see the bias.

Independent check in the linear regime (:func:`growth_peak_speed`): with a disturbance small enough to
stay inside the flange clearance the twin is linear, the critical mode's amplitude obeys
d ln|q|/dt = σ(v(t)) (quasi-static ramp), so |q| peaks where σ = 0, i.e. at the linear critical speed.
q is the modal coordinate of the critical mode (the left eigenvector of the transition matrix at the
linear critical speed applied to the state), which separates it from the neighbouring bogie mode
(4.65 vs 4.71 Hz for the EP09 at 117 m/s: without the filter the two beat with a 13 s period).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from cabsim.errors import InputError
from cabsim.track.adhesion import DEFAULT_CONTACT_MODEL

#: Length [m] and start [m] of the lateral alignment bump (1 − cos shape, both rails) that kicks the run.
DISTURBANCE_LENGTH = 10.0
DISTURBANCE_START = 20.0
#: Default ramp: start and end as fractions of the linear critical speed, deceleration [m/s²], hold [s].
START_FACTOR = 1.15
END_FACTOR = 0.85
DECELERATION = 0.5
HOLD_S = 3.0
#: Default amplitude [m] below which the oscillation counts as died out.
THRESHOLD = 1e-3


@dataclass
class RampResult:
    """A ramp-down run: per sample time [s], speed [m/s] and wheelset lateral displacement (N, 4) [m]."""

    time: np.ndarray
    speed: np.ndarray
    lateral: np.ndarray
    states: np.ndarray  # (N, 2 nv) [qpos − home | qvel], the state of the linearization

    def peaks(self) -> tuple[np.ndarray, np.ndarray]:
        """Speeds [m/s] and amplitudes [m] of the peaks of max_i |y_i(t)| (one per half period)."""
        from scipy.signal import find_peaks

        amplitude = np.abs(self.lateral).max(axis=1)
        index, _ = find_peaks(amplitude)
        return self.speed[index], amplitude[index]


def ramp_inputs(twin: Any, *, v_start: float, v_end: float, deceleration: float = DECELERATION,
                hold: float = HOLD_S, disturbance: float = 5e-3, dt: float = 0.001,
                contact_model: str = DEFAULT_CONTACT_MODEL) -> Any:
    """Track inputs of the ramp: v_start for ``hold`` [s], then −``deceleration`` [m/s²] down to v_end.

    ``contact_model``: the twin's wheel-rail contact ("nonlinear" or "linear", whose critical speed the
    eigenvalues of :mod:`cabsim.vehicle.modes` give).

    Straight, level, ideal track with one lateral alignment bump y = ½ A (1 − cos 2π x), x = (s − 20 m) /
    10 m in [0, 1], on both rails (A = ``disturbance`` [m]).
    """
    from cabsim.vehicle.inputs import synthetic_inputs

    problems = []
    if not 0.0 < v_end < v_start:
        problems.append(f"ramp: v_end ({v_end}) must be > 0 and below v_start ({v_start}) [m/s]")
    if not deceleration > 0.0:
        problems.append(f"ramp: deceleration must be > 0 m/s2, got {deceleration}")
    if not 0.0 < disturbance < 0.02:
        problems.append(f"ramp: disturbance must be in (0, 0.02) m, got {disturbance}")
    if problems:
        raise InputError("\n".join(problems))
    duration = hold + (v_start - v_end) / deceleration

    def speed(t: np.ndarray) -> np.ndarray:
        return np.where(t < hold, v_start, v_start - deceleration * (t - hold))

    def bump(wheel: int, s: np.ndarray) -> np.ndarray:
        x = (s - DISTURBANCE_START) / DISTURBANCE_LENGTH
        return np.where((x > 0.0) & (x < 1.0), 0.5 * disturbance * (1.0 - np.cos(2 * np.pi * x)), 0.0)

    return synthetic_inputs(duration=duration, dt=dt, speed=speed, axle_positions=twin.axle_positions,
                            y_rail=bump, contact_model=contact_model)


def ramp_down(twin: Any, *, v_start: float, v_end: float, deceleration: float = DECELERATION,
              hold: float = HOLD_S, disturbance: float = 5e-3, progress: bool | None = None,
              contact_model: str = DEFAULT_CONTACT_MODEL) -> RampResult:
    """Run the twin over :func:`ramp_inputs` (a progress bar on runs over 60 s simulated)."""
    inputs = ramp_inputs(twin, v_start=v_start, v_end=v_end, deceleration=deceleration, hold=hold,
                         disturbance=disturbance, contact_model=contact_model)
    result = twin.run_inputs(inputs, progress=progress)
    lateral = np.column_stack([result.bodies[f"wheelset_{i}_y"] for i in range(1, 5)])
    home = twin.home_data().qpos
    qpos = np.column_stack([result.bodies[name] for name in twin.joint_names]) - home
    qvel = np.column_stack([result.bodies[f"{name}_vel"] for name in twin.joint_names])
    return RampResult(time=result.time, speed=result.speed, lateral=lateral, states=np.hstack([qpos, qvel]))


def nonlinear_critical_speed(ramp: RampResult, threshold: float = THRESHOLD) -> float | None:
    """Speed [m/s] of the last peak at or above ``threshold`` [m]; None if none reaches it.

    Returns the ramp's start speed when the oscillation never died out above the threshold.
    """
    speeds, amplitudes = ramp.peaks()
    above = np.flatnonzero(amplitudes >= threshold)
    if above.size == 0:
        return None
    return float(speeds[above[-1]])


def modal_amplitude(twin: Any, ramp: RampResult, speed: float) -> np.ndarray:
    """|q(t)|: the state projected on the left eigenvector of the least stable mode at ``speed`` [m/s]."""
    from cabsim.vehicle.modes import reduced_transition

    a, keep = reduced_transition(twin, speed)  # without the cyclic spin angles (μ = 1)
    mu, vectors = np.linalg.eig(a)
    k = int(np.argmax(np.abs(mu)))  # largest |μ| = largest Re λ
    left = np.linalg.inv(vectors)[k]
    keep = keep[keep < ramp.states.shape[1]]
    return np.abs(ramp.states[:, keep] @ left[: keep.size])


def growth_peak_speed(twin: Any, ramp: RampResult, speed: float, *, settle: float = 2.0,
                      half_width: float = 3.0) -> float:
    """Speed [m/s] at which the critical mode's modal amplitude peaks (σ(v) = 0 in the linear regime).

    ln|q| against v over ±``half_width`` [m/s] of its largest value after the first ``settle`` [s] of the
    ramp, fitted by a parabola whose vertex is returned; ``speed`` the linearization speed of the filter.
    """
    amplitude = modal_amplitude(twin, ramp, speed)
    ramping = ramp.time >= ramp.time[0] + settle
    ramping &= ramp.speed < ramp.speed[0]
    v, a = ramp.speed[ramping], amplitude[ramping]
    if v.size < 10 or not np.all(a > 0):
        raise InputError("ramp: too short to locate the amplitude peak")
    top = int(np.argmax(a))
    near = np.abs(v - v[top]) <= half_width
    c2, c1, _ = np.polyfit(v[near], np.log(a[near]), 2)
    if c2 >= 0.0:
        return float(v[top])
    return float(-c1 / (2.0 * c2))


@dataclass(frozen=True)
class CriticalSpeeds:
    """Critical speeds [m/s] of the twin and the ramps' settings.

    Attributes
    ----------
    linear : eigenvalue critical speed (:func:`cabsim.vehicle.modes.critical_speed`)
    linear_ramp : the same from the small-amplitude ramp (:func:`growth_peak_speed`), or None if skipped
    nonlinear : ramp-down v_nl (:func:`nonlinear_critical_speed`), None if the oscillation never reached
        the threshold
    lag_bound : [m/s] deceleration × ln(A_lc / threshold) / |σ(v_nl)|: how far below the speed where the
        oscillation stops being sustained the ramp may record v_nl (σ(v_nl) the least stable eigenvalue's
        real part there); None where σ(v_nl) ≥ 0
    limit_cycle_amplitude : [m] largest peak of the nonlinear ramp
    """

    linear: float
    linear_ramp: float | None
    nonlinear: float | None
    threshold: float
    deceleration: float
    v_start: float
    v_end: float
    limit_cycle_amplitude: float
    lag_bound: float | None

    @property
    def hysteresis(self) -> float | None:
        """v_lin − v_nl [m/s] (None without a nonlinear critical speed)."""
        return None if self.nonlinear is None else self.linear - self.nonlinear

    def as_dict(self) -> dict[str, Any]:
        """Plain dict (``cabsim modes --json``), speeds in m/s and km/h."""
        out: dict[str, Any] = {
            "linear_m_per_s": self.linear, "linear_ramp_m_per_s": self.linear_ramp,
            "nonlinear_m_per_s": self.nonlinear, "hysteresis_m_per_s": self.hysteresis,
            "lag_bound_m_per_s": self.lag_bound, "threshold_m": self.threshold,
            "deceleration_m_per_s2": self.deceleration, "ramp_start_m_per_s": self.v_start,
            "ramp_end_m_per_s": self.v_end, "limit_cycle_amplitude_m": self.limit_cycle_amplitude}
        for key in ("linear", "linear_ramp", "nonlinear"):
            value = out[f"{key}_m_per_s"]
            out[f"{key}_km_per_h"] = None if value is None else 3.6 * value
        return out

    def text(self) -> str:
        """Lines for ``cabsim modes``."""
        def kmh(v: float | None) -> str:
            return "-" if v is None else f"{v:.2f} m/s ({3.6 * v:.1f} km/h)"

        lines = [f"linear critical speed (first eigenvalue with Re λ >= 0): {kmh(self.linear)}"]
        if self.linear_ramp is not None:
            lines.append(f"  small-amplitude ramp-down, peak of the critical mode: {kmh(self.linear_ramp)}")
        lines.append(f"nonlinear critical speed (ramp {kmh(self.v_start)} -> {self.v_end:.1f} m/s at "
                     f"{self.deceleration:g} m/s2, last wheelset peak >= {1e3 * self.threshold:g} mm): "
                     f"{kmh(self.nonlinear)}")
        if self.nonlinear is not None:
            lag = "" if self.lag_bound is None else f", ramp lag up to {self.lag_bound:.1f} m/s"
            lines.append(f"  hysteresis v_lin - v_nl: {self.hysteresis:.2f} m/s{lag}; limit-cycle amplitude "
                         f"{1e3 * self.limit_cycle_amplitude:.1f} mm")
        return "\n".join(lines)


#: Small-amplitude ramp of the linear check: ± this [m/s] about v_lin, 1 m/s², 0.1 mm bump.
LINEAR_RAMP_HALF_SPAN = 8.0
LINEAR_RAMP_DISTURBANCE = 1e-4


def critical_speeds(twin: Any, *, linear: float | None = None, deceleration: float = DECELERATION,
                    threshold: float = THRESHOLD, disturbance: float = 5e-3, check: bool = True,
                    progress: bool = False) -> CriticalSpeeds:
    """Linear critical speed, its small-amplitude ramp check, and the nonlinear one by a ramp-down.

    ``linear`` [m/s] skips the eigenvalue search (:func:`cabsim.vehicle.modes.critical_speed`, 20-200
    m/s); the nonlinear ramp runs from 1.15 to 0.85 of it; ``check`` False skips the small-amplitude ramp;
    ``progress`` shows a bar over the ramps.
    """
    from tqdm import tqdm

    from cabsim.vehicle.modes import critical_speed, least_stable

    v_lin = float(linear) if linear is not None else critical_speed(twin, v_low=20.0, v_high=200.0)
    if not np.isfinite(v_lin):
        raise InputError("critical speed: no eigenvalue crosses Re λ = 0 up to 200 m/s; no ramp to run")
    bar = tqdm(total=2 if check else 1, desc="critical speed ramps", unit="ramp", disable=not progress)
    try:
        v_ramp = None
        if check:
            span = LINEAR_RAMP_HALF_SPAN
            small = ramp_down(twin, v_start=v_lin + span, v_end=v_lin - span, deceleration=1.0, hold=1.0,
                              disturbance=LINEAR_RAMP_DISTURBANCE, progress=False, contact_model="linear")
            v_ramp = growth_peak_speed(twin, small, v_lin)
            bar.update(1)
        v_start, v_end = START_FACTOR * v_lin, END_FACTOR * v_lin
        ramp = ramp_down(twin, v_start=v_start, v_end=v_end, deceleration=deceleration,
                         disturbance=disturbance, progress=False)
        bar.update(1)
    finally:
        bar.close()
    _, amplitudes = ramp.peaks()
    amplitude = float(amplitudes.max()) if amplitudes.size else 0.0
    v_nl = nonlinear_critical_speed(ramp, threshold)
    lag = None
    if v_nl is not None:
        sigma = least_stable(twin, v_nl).growth_rate
        if sigma < 0.0 and amplitude > threshold:
            lag = float(deceleration * np.log(amplitude / threshold) / -sigma)
    return CriticalSpeeds(linear=v_lin, linear_ramp=v_ramp, nonlinear=v_nl, threshold=threshold,
                          deceleration=deceleration, v_start=v_start, v_end=v_end,
                          limit_cycle_amplitude=amplitude, lag_bound=lag)
