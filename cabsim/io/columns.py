"""Flat, unit-labelled columns from a run result: the names the results file and rerun share.

A run result (``cabsim.run.RunResult``: ``.twin``, ``.cue``, ``.platform``; see
``docs/contracts.md``) holds (N,) and (N, k) arrays on one simulation clock. This module turns them into
an ordered mapping ``column name -> (N,) float64 array`` whose names carry the unit in brackets, e.g.
``twin.seat.f_y [m/s2]`` (specific force f = a - g in the seat frame) or ``platform.leg_3.force [N]``.

Any part of the result that is absent (a twin-only run has no platform) is skipped; an attribute that is
present but has the wrong shape raises :class:`ValueError` naming the attribute and the shape.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from types import SimpleNamespace
from typing import Any

import numpy as np

AXES = ("x", "y", "z")
POSE_AXES = ("x", "y", "z", "roll", "pitch", "yaw")
# Wheel order of docs/contracts.md (TrackInputs): axle 1 leads, left before right.
WHEEL_NAMES = tuple(f"axle{axle}_{side}" for axle in range(1, 5) for side in ("left", "right"))
LEG_NAMES = tuple(f"leg_{i}" for i in range(1, 7))
AXLE_NAMES = tuple(f"axle{axle}" for axle in range(1, 5))

# (attribute, column stem, unit) of (N,) arrays.
_TWIN_SCALARS = (
    ("distance", "twin.distance", "m"),
    ("speed", "twin.speed", "m/s"),
    ("curvature", "twin.curvature", "1/m"),
    ("cant_angle", "twin.cant_angle", "rad"),
    ("longitudinal_deviation", "twin.longitudinal_deviation", "m"),
)
# (attribute, column stem, per-column names, unit) of (N, k) arrays.
_TWIN_MATRICES = (
    ("seat_specific_force", "twin.seat.f", AXES, "m/s2"),
    ("seat_angular_velocity", "twin.seat.omega", AXES, "rad/s"),
    ("wheel_q", "twin.wheel_q", WHEEL_NAMES, "N"),
    ("wheel_y", "twin.wheel_y", WHEEL_NAMES, "N"),
    ("y_over_q", "twin.y_over_q", WHEEL_NAMES, "1"),
    ("dq_over_q", "twin.dq_over_q", WHEEL_NAMES, "1"),
    # contact outputs of a twin with profile contact (absent attributes are skipped)
    ("wheel_fx", "twin.wheel_fx", WHEEL_NAMES, "N"),
    ("wheel_contact_angle", "twin.wheel_contact_angle", WHEEL_NAMES, "rad"),
    ("wheel_flange", "twin.wheel_flange", WHEEL_NAMES, "1"),
    ("wheel_friction", "twin.wheel_friction", WHEEL_NAMES, "1"),
    ("wheelset_lateral", "twin.wheelset_lateral", AXLE_NAMES, "m"),
    ("wheelset_slip", "twin.wheelset_slip", AXLE_NAMES, "1"),
    ("wheelset_drive_force", "twin.wheelset_drive_force", AXLE_NAMES, "N"),
)
_POSE_UNITS = {
    "pose": ("m", "m", "m", "rad", "rad", "rad"),
    "velocity": ("m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"),
    "acceleration": ("m/s2", "m/s2", "m/s2", "rad/s2", "rad/s2", "rad/s2"),
}
_PLATFORM_MATRICES = (
    ("seat_specific_force", "platform.seat.f", AXES, "m/s2"),
    ("seat_angular_velocity", "platform.seat.omega", AXES, "rad/s"),
)
_LEG_FIELDS = (("leg_length", "length", "m"), ("leg_speed", "speed", "m/s"), ("leg_force", "force", "N"),
               ("leg_power", "power", "W"))

_UNIT_RE = re.compile(r"^(?P<name>.+) \[(?P<unit>[^\]]*)\]$")


def column_name(stem: str, unit: str) -> str:
    """Return ``"<stem> [<unit>]"``, the one spelling of a column name."""
    return f"{stem} [{unit}]"


def split_column_name(name: str) -> tuple[str, str]:
    """Split ``"twin.seat.f_y [m/s2]"`` into ``("twin.seat.f_y", "m/s2")``.

    Raises
    ------
    ValueError
        If the name carries no ``[unit]`` suffix.
    """
    match = _UNIT_RE.match(name)
    if match is None:
        raise ValueError(f"column {name!r} has no unit: expected '<name> [<unit>]'")
    return match["name"], match["unit"]


def seat_column(source: str, quantity: str, axis: str) -> str:
    """Name of a seat-signal column: ``seat_column("twin", "f", "y") == "twin.seat.f_y [m/s2]"``."""
    unit = {"f": "m/s2", "omega": "rad/s"}[quantity]
    return column_name(f"{source}.seat.{quantity}_{axis}", unit)


def _as_matrix(value: Any, n_rows: int, n_cols: int, where: str) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != (n_rows, n_cols):
        raise ValueError(f"{where}: expected shape ({n_rows}, {n_cols}), got {array.shape}")
    return array


def _as_vector(value: Any, n_rows: int, where: str) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != (n_rows,):
        raise ValueError(f"{where}: expected shape ({n_rows},), got {array.shape}")
    return array


def _add_matrix(out: dict[str, np.ndarray], obj: Any, attr: str, stem: str, names: tuple[str, ...],
                unit: str | tuple[str, ...], n: int, where: str) -> None:
    value = getattr(obj, attr, None)
    if value is None:
        return
    matrix = _as_matrix(value, n, len(names), f"{where}.{attr}")
    units = (unit,) * len(names) if isinstance(unit, str) else unit
    for k, (name, u) in enumerate(zip(names, units, strict=True)):
        out[column_name(f"{stem}_{name}" if stem.endswith((".f", ".omega")) else f"{stem}.{name}", u)] = (
            matrix[:, k])


_JOINT_UNITS = {"x": ("m", "m/s"), "y": ("m", "m/s"), "z": ("m", "m/s"),
                "roll": ("rad", "rad/s"), "pitch": ("rad", "rad/s"), "yaw": ("rad", "rad/s")}


def _twin_joint_columns(out: dict[str, np.ndarray], bodies: Any, n: int) -> None:
    """Add ``TwinResult.bodies`` (joint name → position, ``<joint>_vel`` → velocity) as columns.

    Names ``twin.joint.carbody_z [m]`` / ``twin.joint.carbody_z_vel [m/s]``; the unit follows the joint's
    axis suffix (``_x``/``_y``/``_z`` slide [m], ``_roll``/``_pitch``/``_yaw`` hinge [rad]).
    """
    if not isinstance(bodies, Mapping):
        return
    for key, value in bodies.items():
        name = str(key)
        is_velocity = name.endswith("_vel")
        axis = (name[:-4] if is_velocity else name).rsplit("_", 1)[-1]
        if axis not in _JOINT_UNITS:
            continue
        array = np.asarray(value, dtype=float)
        if array.shape == (n,):
            out[column_name(f"twin.joint.{name}", _JOINT_UNITS[axis][int(is_velocity)])] = array


def _twin_state_columns(out: dict[str, np.ndarray], states: Any, n: int) -> None:
    """Add the twin's named body states / deflections whose keys carry a unit, ``"carbody.z [m]"``."""
    if not isinstance(states, Mapping):
        return
    for key, value in states.items():
        try:
            split_column_name(str(key))
        except ValueError:
            continue  # no unit in the key: not written rather than written without a unit
        array = np.asarray(value, dtype=float)
        if array.shape == (n,):
            out[f"twin.{key}"] = array


def _lifted_wheels_zero(twin: Any) -> Any:
    """Return the twin's Y/Q with 0 where the wheel is lifted (Q ≤ 1 N: the quotient is undefined).

    Any other non-finite Y/Q stays, so the results file still stops at a diverged value.
    """
    q, ratio = getattr(twin, "wheel_q", None), getattr(twin, "y_over_q", None)
    if q is None or ratio is None or np.shape(q) != np.shape(ratio):
        return twin
    return SimpleNamespace(y_over_q=np.where(np.asarray(q, float) <= 1.0, 0.0, np.asarray(ratio, float)))


def _en14363_columns(out: dict[str, np.ndarray], twin: Any) -> None:
    """Add the EN 14363:2016 sliding values of a twin run (:mod:`cabsim.vehicle.en14363`), ``twin.en14363.*``.

    Only for a result with wheel forces (a twin run, not a seat signal from a table or a block).
    """
    from cabsim.vehicle.en14363 import assess, is_twin_result

    if not is_twin_result(twin) or np.asarray(twin.time).shape[0] < 2:
        return
    for stem, (unit, values) in assess(twin).columns().items():
        out[column_name(f"twin.{stem}", unit)] = values


def run_columns(run_result: Any) -> dict[str, np.ndarray]:
    """Flatten a run result into unit-labelled (N,) columns, ``time [s]`` first.

    Parameters
    ----------
    run_result : RunResult-like
        Object with ``.twin`` (``time`` (N,) [s], ``seat_specific_force`` (N, 3) [m/s²], ...), optional
        ``.cue`` (``pose``/``velocity``/``acceleration`` (N, 6)) and optional ``.platform``
        (``seat_specific_force`` (N, 3), ``leg_length`` ... (N, 6)); all on the twin's clock. A result
        without ``.twin`` but with ``.platform`` (a platform run from a recorded signal) uses the
        platform's ``time``.

    Returns
    -------
    dict[str, numpy.ndarray]
        Insertion-ordered; names like ``twin.seat.f_y [m/s2]``, ``cue.pose.roll [rad]``,
        ``platform.leg_3.force [N]``.
    """
    twin = getattr(run_result, "twin", None)
    cue = getattr(run_result, "cue", None)
    platform = getattr(run_result, "platform", None)
    clock_owner = twin if twin is not None else platform
    if clock_owner is None or getattr(clock_owner, "time", None) is None:
        raise ValueError("run result: needs .twin.time or .platform.time [s]")
    time = np.asarray(clock_owner.time, dtype=float)
    if time.ndim != 1:
        raise ValueError(f"run result time: expected shape (N,), got {time.shape}")
    n = time.shape[0]
    out: dict[str, np.ndarray] = {column_name("time", "s"): time}
    if twin is not None:
        for attr, stem, unit in _TWIN_SCALARS:
            value = getattr(twin, attr, None)
            if value is not None:
                out[column_name(stem, unit)] = _as_vector(value, n, f"twin.{attr}")
        for attr, stem, names, unit in _TWIN_MATRICES:
            _add_matrix(out, _lifted_wheels_zero(twin) if attr == "y_over_q" else twin, attr, stem, names,
                        unit, n, "twin")
        _twin_state_columns(out, getattr(twin, "body_states", None), n)
        suspension = getattr(twin, "suspension", None)
        if isinstance(suspension, Mapping):
            for key, value in suspension.items():
                array = np.asarray(value, dtype=float)
                if array.shape == (n,):
                    out[column_name(f"twin.suspension.{key}", "m")] = array
        _twin_joint_columns(out, getattr(twin, "bodies", None), n)
        _en14363_columns(out, twin)
    if cue is not None:
        for attr, units in _POSE_UNITS.items():
            _add_matrix(out, cue, attr, f"cue.{attr}", POSE_AXES, units, n, "cue")
    if platform is not None:
        for attr, stem, names, unit in _PLATFORM_MATRICES:
            _add_matrix(out, platform, attr, stem, names, unit, n, "platform")
        _add_matrix(out, platform, "pose", "platform.pose", POSE_AXES, _POSE_UNITS["pose"], n, "platform")
        for attr, field, unit in _LEG_FIELDS:
            value = getattr(platform, attr, None)
            if value is None:
                continue
            matrix = _as_matrix(value, n, 6, f"platform.{attr}")
            for k, leg in enumerate(LEG_NAMES):
                out[column_name(f"platform.{leg}.{field}", unit)] = matrix[:, k]
    return out
