r"""Derailment and absurd states of a twin run: flange climb, wheel lift, wheelset past its flange.

A run stops with a :class:`DerailmentError` (CLI exit status :data:`DERAILMENT_EXIT_STATUS`) at the first
sample where one of these holds (wheel order ``WHEELS``; distance s travelled by the carbody centre):

- **flange climb**: the flange-side quotient Y_f/Q of a wheel in flange contact exceeds Nadal's limit

      (Y/Q)_Nadal = (tan γ_max − μ) / (1 + μ tan γ_max),

  γ_max the wheel profile's maximum flange angle (:func:`flange_angle`: 70.0° for S1002, where a
  climbing wheel must pass; Nadal's criterion is stated for it, the root and throat angles that carry the
  contact before the climb do not decide it), μ the friction coefficient (``wheel_friction``), without
  interruption over :data:`TRIP_LENGTH` = 2 m of travel (Y_f: the wheel's lateral force on the rail
  towards its flange side, as :mod:`cabsim.vehicle.en14363`). Needs the contact columns
  (``wheel_contact_angle``, ``wheel_friction``); where ``wheel_flange`` is given only flange-contact
  samples count. Without them (a twin with no contact geometry) this check is off: no friction is assumed.
- **wheel lift**: Q ≤ 0 (the wheel has left its rail) without interruption over 2 m of travel.
- **wheelset past flange**: |lateral displacement of a wheelset relative to the track centre line|
  (``wheelset_lateral`` [m]) beyond the flange limit :func:`flange_limit`: the lateral shift at which the
  wheel's flange tip reaches the gauge line of its rail (14 mm below the rail top, EN 13848-1), found
  from the wheel and rail profiles and their placement (:class:`cabsim.vehicle.contact.ContactPair`).
  Past it the flange stands on the rail head and nothing guides the wheelset. Instantaneous.

:class:`DerailmentMonitor` holds the running state (where an exceedance began), so the batch run (after
each 10 s rollout chunk for wheel lift, which needs Q only, and over the whole result for every criterion)
and the lockstep run (after each 256-sample block) apply the same test and trip at the same sample; the
result up to and including that sample is kept (a batch run stops at the chunk of a wheel lift; the
other criteria are judged once the rollout is done).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from cabsim.errors import SimulationError
from cabsim.vehicle.en14363 import FLANGE_SIDE, WHEEL_LABELS

#: Travel [m] over which a flange climb or wheel lift must persist to stop the run.
TRIP_LENGTH = 2.0
#: CLI exit status of a run stopped by a derailment (see ``cabsim --help``).
DERAILMENT_EXIT_STATUS = 7  # distinct from every other status of the cabsim commands (serve uses 3-6)
REASONS = ("wheelset past flange", "flange climb", "wheel lift")


def nadal_limit(angle: np.ndarray | float, friction: np.ndarray | float) -> np.ndarray:
    """Nadal's limit (tan γ − μ) / (1 + μ tan γ) [-] for contact angle γ [rad] and friction μ [-]."""
    tan = np.tan(np.asarray(angle, float))
    mu = np.asarray(friction, float)
    return (tan - mu) / (1.0 + mu * tan)


def flange_limit(pair: Any = None) -> float:
    """Lateral shift [m] of the wheelset at which a wheel's flange tip reaches its rail's gauge line.

    y_lim = gauge/2 − s_tip, s_tip the axle station of the flange tip (the wheel profile's highest point,
    i.e. of largest radius) of the centred wheelset; ``pair`` a :class:`cabsim.vehicle.contact.ContactPair`
    (default :func:`default_flange_limit`'s shipped S1002 / UIC60 pair).
    """
    if pair is None:
        return default_flange_limit()
    side = pair.right_side
    wheel_y, wheel_z = side.wheel_raw  # the profile's own points (a spline overshoots on the flat tip)
    tip = side.sign * (side.placement.wheel_origin + float(wheel_y[int(np.argmax(wheel_z))]))
    return float(pair.gauge / 2.0 - tip)


def flange_angle(pair: Any = None) -> float:
    """Maximum flange angle γ_max [rad] of the wheel profile: the steepest slope of its running face.

    γ_max = max |arctan(dz/dy)| over the profile's points between the flange tip (its highest point) and
    the tread (the longer side of the tip; the shorter one is the flange back). ``pair`` a
    :class:`cabsim.vehicle.contact.ContactPair` (default: the shipped S1002 / UIC60 pair, 70.0°).
    """
    if pair is None:
        return default_flange_angle()
    wheel_y, wheel_z = pair.right_side.wheel_raw  # the profile's own points
    tip = int(np.argmax(wheel_z))
    face = slice(tip, None) if wheel_y.size - tip > tip else slice(0, tip + 1)
    slope = np.diff(wheel_z[face]) / np.diff(wheel_y[face])
    return float(np.max(np.arctan(np.abs(slope))))


@cache
def _default_pair() -> Any:
    from cabsim.vehicle.contact import S1002_WHEEL, UIC60_RAIL, ContactPair
    from cabsim.vehicle.parameters import EP09

    return ContactPair.from_profiles(S1002_WHEEL, UIC60_RAIL, gauge=1.435, flange_back_spacing=1.360,
                                     nominal_radius=EP09.wheel_radius)


@cache
def default_flange_angle() -> float:
    """:func:`flange_angle` of the shipped S1002 wheel [rad]."""
    return flange_angle(_default_pair())


@cache
def default_flange_limit() -> float:
    """:func:`flange_limit` of the shipped S1002 wheel on UIC60 1:40, gauge 1435 mm, flange backs 1360 mm."""
    return flange_limit(_default_pair())


@dataclass(frozen=True)
class Derailment:
    """Where and why a run derailed: sample index, time [s], distance [m], wheel, value against limit."""

    reason: str
    wheel: str
    index: int
    time: float
    distance: float
    value: float
    limit: float
    since_distance: float  # [m] where the exceedance began

    def message(self) -> str:
        """One line: reason, wheel, time, distance, value against limit."""
        if self.reason == "wheelset past flange":
            what = f"|lateral| {1e3 * abs(self.value):.1f} mm > flange limit {1e3 * self.limit:.1f} mm"
        elif self.reason == "flange climb":
            what = (f"Y/Q {self.value:.2f} > Nadal limit {self.limit:.2f} over "
                    f"{self.distance - self.since_distance:.2f} m")
        else:
            what = f"Q = {self.value:.0f} N <= 0 over {self.distance - self.since_distance:.2f} m"
        return (f"derailment ({self.reason}) of wheel {self.wheel} at t = {self.time:.3f} s, "
                f"s = {self.distance:.1f} m: {what}")

    def as_dict(self) -> dict[str, Any]:
        """Plain dict (``metrics.json`` ``derailment``)."""
        return dataclasses.asdict(self)


class DerailmentError(SimulationError):
    """The vehicle derailed (:class:`Derailment`); ``twin_result`` holds the run up to the trip sample."""

    exit_status = DERAILMENT_EXIT_STATUS

    def __init__(self, derailment: Derailment, twin_result: Any = None) -> None:
        super().__init__(derailment.message(), time=derailment.time, element=derailment.wheel)
        self.derailment = derailment
        self.twin_result = twin_result


def _run_start(condition: np.ndarray, s: np.ndarray, carried: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance where each sample's uninterrupted True run began (NaN where False), and the carry-over.

    ``condition`` (n, k) bool, ``s`` (n,) [m], ``carried`` (k,) the start [m] of a run still going at the
    end of the previous block (NaN: none).
    """
    n = condition.shape[0]
    if not condition.any():  # the usual block: no run at all (a carried run ends at its first sample)
        return np.full(condition.shape, np.nan), np.full(condition.shape[1], np.nan)
    before = np.vstack([np.isfinite(carried)[None, :], condition[:-1]])
    begins = condition & ~before
    last = np.maximum.accumulate(np.where(begins, np.arange(n)[:, None], -1), axis=0)
    start = np.where(last >= 0, s[np.maximum(last, 0)], carried[None, :])
    start = np.where(condition, start, np.nan)
    return start, start[-1].copy()


class DerailmentMonitor:
    """Streaming derailment test (module docstring): feed consecutive rows with :meth:`update`."""

    def __init__(self, *, trip_length: float = TRIP_LENGTH, lateral_limit: float | None = None,
                 max_flange_angle: float | None = None) -> None:
        self.trip_length = float(trip_length)
        self._lateral_limit = lateral_limit
        self._flange_angle = max_flange_angle
        self._lift = np.full(8, np.nan)
        self._climb = np.full(8, np.nan)
        self.samples = 0

    @property
    def lateral_limit(self) -> float:
        """Flange limit [m] of the past-flange test (default: :func:`default_flange_limit`)."""
        if self._lateral_limit is None:
            self._lateral_limit = default_flange_limit()
        return self._lateral_limit

    @property
    def max_flange_angle(self) -> float:
        """γ_max [rad] of the flange-climb test (default: :func:`default_flange_angle`)."""
        if self._flange_angle is None:
            self._flange_angle = default_flange_angle()
        return self._flange_angle

    def update(self, rows: Any) -> Derailment | None:
        """Test the next rows (a ``TwinResult``-like slice); return the first derailment in them or None."""
        start = self.samples
        s = np.asarray(rows.distance, float)
        t = np.asarray(rows.time, float)
        n = s.shape[0]
        self.samples += n
        if n == 0:
            return None
        found: list[tuple[int, int, Derailment]] = []  # (row, reason rank, event)
        q = np.asarray(rows.wheel_q, float)
        lift = q <= 0.0
        since, self._lift = _run_start(lift, s, self._lift)
        self._first(found, 2, since, s, t, q, np.zeros_like(q), start, "wheel lift")
        angle, mu = getattr(rows, "wheel_contact_angle", None), getattr(rows, "wheel_friction", None)
        if angle is not None and mu is not None:
            y = np.asarray(rows.wheel_y, float)
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(q > 0.0, FLANGE_SIDE * y / np.where(q > 0.0, q, 1.0), -np.inf)
            limit = nadal_limit(self.max_flange_angle, np.asarray(mu, float))
            climb = ratio > limit
            flange = getattr(rows, "wheel_flange", None)
            if flange is not None:
                climb &= np.asarray(flange, bool)
            since, self._climb = _run_start(climb, s, self._climb)
            self._first(found, 1, since, s, t, ratio, limit, start, "flange climb")
        lateral = getattr(rows, "wheelset_lateral", None)
        if lateral is not None:
            lat = np.asarray(lateral, float)
            past = np.abs(lat) > self.lateral_limit
            if past.any():
                row, axle = np.unravel_index(int(np.argmax(past)), past.shape)
                wheel = 2 * int(axle) + (0 if lat[row, axle] > 0 else 1)  # + left: the left flange leads
                found.append((int(row), 0, Derailment(
                    "wheelset past flange", WHEEL_LABELS[wheel], start + int(row), float(t[row]),
                    float(s[row]), float(lat[row, axle]), self.lateral_limit, float(s[row]))))
        if not found:
            return None
        return min(found, key=lambda item: (item[0], item[1]))[2]

    def _first(self, found: list, rank: int, since: np.ndarray, s: np.ndarray, t: np.ndarray,
               value: np.ndarray, limit: np.ndarray, start: int, reason: str) -> None:
        """Append the first sample whose exceedance has lasted ``trip_length`` of travel."""
        with np.errstate(invalid="ignore"):
            tripped = (s[:, None] - since) >= self.trip_length - 1e-9
        if not tripped.any():
            return
        row, wheel = np.unravel_index(int(np.argmax(tripped)), tripped.shape)
        found.append((int(row), rank, Derailment(
            reason, WHEEL_LABELS[int(wheel)], start + int(row), float(t[row]), float(s[row]),
            float(value[row, wheel]), float(limit[row, wheel]), float(since[row, wheel]))))


def truncate(result: Any, stop: int) -> Any:
    """Return a dataclass result with every per-sample array (first axis N) cut to rows [0, stop)."""
    n = np.asarray(result.time).shape[0]

    def cut(value: Any) -> Any:
        if isinstance(value, np.ndarray) and value.ndim >= 1 and value.shape[0] == n:
            return value[:stop]
        if isinstance(value, dict):
            return {k: cut(v) for k, v in value.items()}
        return value

    changes = {f.name: cut(getattr(result, f.name)) for f in dataclasses.fields(result)}
    return dataclasses.replace(result, **changes)


def check(result: Any, monitor: DerailmentMonitor | None = None) -> None:
    """Raise :class:`DerailmentError` (with ``result`` cut after the trip sample) if the run derailed."""
    event = (monitor or DerailmentMonitor()).update(result)
    if event is not None:
        raise DerailmentError(event, truncate(result, event.index + 1))


__all__ = ["DERAILMENT_EXIT_STATUS", "REASONS", "TRIP_LENGTH", "Derailment", "DerailmentError",
           "DerailmentMonitor", "check", "default_flange_angle", "default_flange_limit", "flange_angle",
           "flange_limit", "nadal_limit", "truncate"]
