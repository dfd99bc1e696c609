"""The wheel-rail passive-force callback of the EP09 twin: vertical contact, then lateral creep forces.

Every step, MuJoCo's passive-force callback ``mjcb_passive`` adds to ``qfrc_passive`` the forces of the
spring-dampers folded into the model (:mod:`cabsim.vehicle.suspension`, where the model has them), then per
wheelset:

1. the normal force N of each of its two wheels (:func:`cabsim.vehicle.wheel_rail.vertical.normal_force`:
   nonlinear Hertz in series with the rail pad of the wheel's own lumped ballasted track), acting up on
   the wheel's contact point (wheelset bounce z and roll φ: z_c = z ± b0 φ, + left) and down on the
   sleeper of that wheel's track; the rail height (irregularity, joint and turnout events, track twist)
   and its rate enter here;
2. given the two normal forces, the tangential forces: with the input ``contact_model`` =
   :data:`CONTACT_LINEAR` the linear creep, gravitational-stiffness and flange forces of the wheelset and
   its yaw moment (:func:`cabsim.vehicle.wheel_rail.tangential.wheelset_terms`); with
   :data:`CONTACT_NONLINEAR` the profile contact (S1002 / UIC60 geometry tables, Hertz split between tread
   and flange point, FASTSIM bounded by each wheel's friction input μ:
   :func:`cabsim.vehicle.contact.wheelset.wheelset_contact`): lateral and vertical force, roll and yaw
   moment of the wheelset; with either model the longitudinal creep force on the wheelset's x slide and
   its moment about the axle on its spin hinge;
3. the drive's torque about the axle (speed profile's effort, speed control, wheel-slip control:
   :mod:`cabsim.vehicle.wheel_rail.traction`), its reaction on the bogie frame's pitch hinge.

Everything the callback needs is in the model and the data, so it acts on every ``MjData`` of a model
that carries the creep marker (no registration) and leaves other models alone:

- model: the custom numeric ``cabsim_creep`` (:data:`CREEP_NUMERIC`) holds [layout version, f11, f22,
  f23, f33, λ, r0, b0, K_gy, k_f, c, v_min, C_H, δ0, Q0, k_p, c_p, userdata address of the inputs,
  userdata address of the outputs, sensordata address of the output sensor]
  (:class:`CreepParameters`, then :class:`~cabsim.vehicle.wheel_rail.vertical.VerticalContactParameters`);
  the joint user fields (``nuser_jnt`` ≥ 2) mark each wheelset's lateral (role 1), yaw (2), bounce (3),
  roll (4), spin (6) and longitudinal (7) joint and its number 1-4, each wheel's sleeper joint (role 5)
  and its wheel number 1-8 (order :data:`cabsim.vehicle.results.WHEELS`), the carbody's longitudinal
  slide (8, number 1) and each bogie's pitch hinge (9, number 1-2); the custom numeric
  ``cabsim_contact`` holds the profile contact tables
  (:func:`cabsim.vehicle.contact.wheelset.contact_numeric`), ``cabsim_drive`` the drive constants
  (:func:`cabsim.vehicle.wheel_rail.traction.drive_numeric`);
- data: the per-step inputs in ``userdata`` from that address, in the order of :data:`INPUTS`.

Outputs: each step the callback writes per wheel :data:`WHEEL_OUTPUTS` into the ``userdata`` block at the
outputs' address; ``mjcb_sensor`` (:func:`copy_outputs`) copies it into the user sensor :data:`OUTPUT_SENSOR`
(:mod:`cabsim.vehicle.wheel_outputs`), so a run reads them from the sensors of ``mujoco.rollout``.

:func:`passive_forces` calls the two models; the callback MuJoCo calls is that code compiled by numba
into a C function (:func:`compiled_callback`, :mod:`cabsim.vehicle.creep_compiled`: no C compiler, no
shared library outside numba's own cache, which lives in this package's ``__pycache__`` or numba's
per-user cache directory). It holds no state, so
``mujoco.rollout`` runs it on several threads. :func:`use_backend` ``("python")`` installs the same
functions run by the Python interpreter instead (the reference the compiled code is tested against).
A model whose marker is malformed (layout version, sizes, missing joints) gets NaN in ``qfrc_passive[0]``,
so MuJoCo flags the step (``mjWARN_BADQACC``) instead of running without wheel-rail forces.
"""

from __future__ import annotations

import ctypes
from functools import cache

import mujoco
import numba
import numpy as np

from cabsim.errors import SimulationError
from cabsim.vehicle.contact.tables import HEADER as TABLE_HEADER
from cabsim.vehicle.contact.tables import ROW as TABLE_ROW
from cabsim.vehicle.contact.wheelset import (
    CONTACT_FIXED,
    CONTACT_LAYOUT_VERSION,
    CONTACT_NUMERIC,
    WHEEL_SLOTS,
    wheelset_contact,
)
from cabsim.vehicle.creep_compiled import STAGE_ACC, interpreted, make_callbacks
from cabsim.vehicle.mujoco_structs import offsets
from cabsim.vehicle.results import WHEELS
from cabsim.vehicle.suspension import SUSPENSION_NUMERIC, suspension_forces
from cabsim.vehicle.wheel_outputs import (
    KERNEL_SLOTS,
    N_OUTPUTS,
    N_WHEEL_OUTPUTS,
    OUTPUT_SENSOR,
    WHEEL_OUTPUTS,
    sensor_problems,
    wheel_output_columns,
)
from cabsim.vehicle.wheel_rail.creep_parameters import (
    CREEP_NUMERIC,
    INPUT_ADDRESS,
    LAYOUT_VERSION,
    N_CREEP,
    N_VERTICAL,
    NUMERIC_SIZE,
    OUTPUT_ADDRESS,
    SENSOR_ADDRESS,
    CreepParameters,
    vertical_parameters,
)
from cabsim.vehicle.wheel_rail.tangential import wheelset_forces, wheelset_terms
from cabsim.vehicle.wheel_rail.traction import (
    DRIVE_LAYOUT_VERSION,
    DRIVE_NUMERIC,
    DRIVE_SIZE,
    drive_force,
    slip_gain,
    wheelset_slip,
)
from cabsim.vehicle.wheel_rail.vertical import normal_force

__all__ = ["CREEP_NUMERIC", "INPUTS", "N_OUTPUTS", "OUTPUT_SENSOR", "WHEEL_OUTPUTS", "CreepCallbackError",
           "CreepParameters", "backend_name", "check_model", "install", "output_columns", "require_installed",
           "use_backend", "vertical_parameters", "wheelset_forces", "wheelset_terms"]

#: The model numerics of ``ep09.xml`` the callback reads, by name: its marker, the contact tables, the drive
#: constants (a model compiled by :func:`cabsim.vehicle.suspension.fold` also has SUSPENSION_NUMERIC).
CALLBACK_NUMERICS = (CREEP_NUMERIC, CONTACT_NUMERIC, DRIVE_NUMERIC)
#: Joint user field 0: role of a joint; field 1: its wheelset number 1-4 (roles 1-4, 6, 7), its wheel
#: number 1-8 in the order of WHEELS (role 5, the sleeper of that wheel's track), 1 (role 8, the
#: carbody's longitudinal slide) or the bogie number 1-2 (role 9, its pitch hinge: the drive's reaction).
ROLE_LATERAL, ROLE_YAW, ROLE_BOUNCE, ROLE_ROLL, ROLE_SLEEPER = 1.0, 2.0, 3.0, 4.0, 5.0
ROLE_SPIN, ROLE_LONGITUDINAL, ROLE_CARBODY_X, ROLE_BOGIE_PITCH = 6.0, 7.0, 8.0, 9.0
WHEELSET_ROLES = (ROLE_LATERAL, ROLE_YAW, ROLE_BOUNCE, ROLE_ROLL)
#: Per-step inputs in ``userdata`` (units: speed [m/s], curvature [1/m], rail lateral positions [m],
#: alignment rates [m/s], local track headings [rad], rail heights [m] and their rates [m/s]).
INPUTS = (
    "speed",
    "curvature",
    *(f"y_rail_{w}" for w in WHEELS),
    *(f"y_align_rate_{i}" for i in range(1, 5)),
    *(f"psi_track_{i}" for i in range(1, 5)),
    *(f"z_rail_{w}" for w in WHEELS),
    *(f"z_rail_rate_{w}" for w in WHEELS),
    "contact_model",
    *(f"friction_{w}" for w in WHEELS),
    "traction_force",
)
N_INPUTS = len(INPUTS)
#: userdata offsets (from the inputs' address) of the blocks of INPUTS; traction_force [N]: the speed
#: profile's effort F_p at the rails, all axles (:mod:`cabsim.vehicle.wheel_rail.traction`)
_Y_RAIL, _Y_RATE, _PSI, _Z_RAIL, _Z_RATE, _MODEL, _MU, _DRIVE = 2, 10, 14, 18, 26, 34, 35, 43
#: Values of the ``contact_model`` input: linear Kalker creep (:mod:`cabsim.vehicle.wheel_rail.tangential`)
#: or the nonlinear profile contact (:mod:`cabsim.vehicle.contact.wheelset`).
CONTACT_LINEAR, CONTACT_NONLINEAR = 0.0, 1.0


offsets()  # verified against the running MuJoCo at import: StructLayoutError names a mismatch


class CreepCallbackError(SimulationError):
    """The creep callback cannot act: not installed (``mjcb_passive`` replaced) or a bad model layout."""


# ----------------------------------------------------------------------------------- both models
@numba.njit(cache=True)
def passive_forces(numeric, contact, drive, jnt_qposadr, jnt_dofadr, jnt_user, nuser, qpos, qvel, userdata,
                   qfrc):
    """Add the wheel-rail and drive forces of the four wheelsets to ``qfrc`` (qfrc_passive) (module doc).

    ``contact``: the data of the numeric :data:`~cabsim.vehicle.contact.wheelset.CONTACT_NUMERIC` (size
    0 if the model has none); ``drive``: that of :data:`~cabsim.vehicle.wheel_rail.traction.DRIVE_NUMERIC`;
    ``jnt_user`` flat (njnt × nuser). A malformed layout writes NaN to ``qfrc[0]`` (module docstring).
    """
    njnt = jnt_qposadr.size
    sized = numeric.size == NUMERIC_SIZE
    base = int(numeric[INPUT_ADDRESS]) if sized else -1
    out = int(numeric[OUTPUT_ADDRESS]) if sized else -1
    ok = sized and numeric[0] == LAYOUT_VERSION and nuser >= 2
    ok = ok and base >= 0 and base + N_INPUTS <= userdata.size
    ok = ok and (out < 0 or (out + N_OUTPUTS <= userdata.size
                             and (out >= base + N_INPUTS or out + N_OUTPUTS <= base)))
    ok = ok and drive.size == DRIVE_SIZE and drive[0] == DRIVE_LAYOUT_VERSION
    # joint ids: wheelset (lateral, yaw, bounce, roll) × 4, the 8 sleepers, wheelset (spin, x) × 4, the
    # carbody's x and the 2 bogies' pitch, from the user fields (one allocation)
    ids = np.full(35, -1)
    wsj = ids[:16].reshape((4, 4))  # role-major
    sleeper = ids[16:24]
    spin = ids[24:32].reshape((2, 4))
    body = ids[32:]
    if ok:
        # whole-number roles 1-9 and numbers ≥ 1 only (the others, most joints: role 0, skipped first)
        for j in range(njnt):
            role = jnt_user[j * nuser]
            if role < ROLE_LATERAL or role > ROLE_BOGIE_PITCH:
                continue
            number = jnt_user[j * nuser + 1]
            r, k = int(role), int(number)
            if r != role or k != number or k < 1:
                continue
            if r <= ROLE_ROLL:
                if k <= 4:
                    wsj[r - 1, k - 1] = j
            elif r == ROLE_SLEEPER:
                if k <= 8:
                    sleeper[k - 1] = j
            elif r <= ROLE_LONGITUDINAL:
                if k <= 4:
                    spin[r - int(ROLE_SPIN), k - 1] = j
            elif r == ROLE_CARBODY_X:
                if k == 1:
                    body[0] = j
            elif k <= 2:
                body[k] = j
        ok = ids.min() >= 0
    nonlinear = ok and userdata[base + _MODEL] == CONTACT_NONLINEAR
    if nonlinear:
        ok = contact.size > CONTACT_FIXED and contact[0] == CONTACT_LAYOUT_VERSION
    if not ok:
        if qfrc.size > 0:
            qfrc[0] = np.nan
        return
    c = numeric[1 : 1 + N_CREEP]
    cv = numeric[1 + N_CREEP : 1 + N_CREEP + N_VERTICAL]
    r0, b0, vmin = c[5], c[6], c[10]
    v = userdata[base]
    kappa = userdata[base + 1]
    ve = v if v > vmin else vmin
    jx = body[0]
    force = drive_force(drive, userdata[base + _DRIVE], qpos[jnt_qposadr[jx]], qvel[jnt_dofadr[jx]])
    wheels = np.empty((2, WHEEL_SLOTS))
    for i in range(4):
        # 1. vertical: normal force of the left (k = 2i) and right (2i + 1) wheel
        jz, jr = wsj[2, i], wsj[3, i]
        z, zd = qpos[jnt_qposadr[jz]], qvel[jnt_dofadr[jz]]
        phi, phid = qpos[jnt_qposadr[jr]], qvel[jnt_dofadr[jr]]
        nl = 0.0
        nr = 0.0
        for side in range(2):
            k = 2 * i + side
            arm = b0 if side == 0 else -b0
            js = sleeper[k]
            ds = jnt_dofadr[js]
            w = z + arm * phi - userdata[base + _Z_RAIL + k]
            wd = zd + arm * phid - userdata[base + _Z_RATE + k]
            n, _ = normal_force(cv, w, wd, qpos[jnt_qposadr[js]], qvel[ds])
            qfrc[jnt_dofadr[jz]] += n
            qfrc[jnt_dofadr[jr]] += arm * n
            qfrc[ds] -= n
            if out >= 0:
                userdata[out + k * N_WHEEL_OUTPUTS] = n
            if side == 0:
                nl = n
            else:
                nr = n
        # 2. tangential, given the normal forces
        jy, jp = wsj[0, i], wsj[1, i]
        dy, dp = jnt_dofadr[jy], jnt_dofadr[jp]
        dw, dx = jnt_dofadr[spin[0, i]], jnt_dofadr[spin[1, i]]
        xd, omega = qvel[dx], qvel[dw]
        yl, yr = userdata[base + _Y_RAIL + 2 * i], userdata[base + _Y_RAIL + 1 + 2 * i]
        yrate, psit = userdata[base + _Y_RATE + i], userdata[base + _PSI + i]
        if nonlinear:
            fy, fz, mx, mz, fx, my = wheelset_contact(
                contact, r0, b0, vmin, qpos[jnt_qposadr[jy]], qvel[dy], qpos[jnt_qposadr[jp]], qvel[dp],
                yl, yr, yrate, v, psit, kappa, nl, nr, userdata[base + _MU + 2 * i],
                userdata[base + _MU + 2 * i + 1], xd, omega, wheels,
            )  # fmt: skip
            qfrc[dy] += fy
            qfrc[jnt_dofadr[jz]] += fz
            qfrc[jnt_dofadr[jr]] += mx
            qfrc[dp] += mz
            if out >= 0:
                for side in range(2):
                    at = out + (2 * i + side) * N_WHEEL_OUTPUTS + 1
                    for j in range(N_WHEEL_OUTPUTS - 1):
                        userdata[at + j] = wheels[side, KERNEL_SLOTS[j]]
        else:
            fc, fg, fl, fr, mz, fx, my = wheelset_terms(
                c, qpos[jnt_qposadr[jy]], qvel[dy], qpos[jnt_qposadr[jp]], qvel[dp], yl, yr, yrate, v, psit,
                kappa, nl, nr, xd, omega,
            )  # fmt: skip
            qfrc[dy] += ((fc + fg) + fl) + fr
            qfrc[dp] += mz
            if out >= 0:
                for side in range(2):
                    at = out + (2 * i + side) * N_WHEEL_OUTPUTS + 1
                    for j in range(N_WHEEL_OUTPUTS - 1):
                        userdata[at + j] = 0.0
        qfrc[dx] += fx
        # 3. drive torque about the axle, its reaction on the bogie frame
        torque = 0.25 * r0 * force * slip_gain(drive, force, wheelset_slip(xd, omega, r0, ve))
        qfrc[dw] += my + torque
        qfrc[jnt_dofadr[body[1 + i // 2]]] -= torque


@numba.njit(cache=True)
def copy_outputs(numeric, userdata, sensordata):
    """Copy the outputs block of ``userdata`` into the :data:`OUTPUT_SENSOR` data (``mjcb_sensor``).

    Acts only where the numeric (:data:`CREEP_NUMERIC` data) names both blocks and they lie within
    ``userdata`` and ``sensordata``.
    """
    if numeric.size != NUMERIC_SIZE or numeric[0] != LAYOUT_VERSION:
        return
    out, adr = int(numeric[OUTPUT_ADDRESS]), int(numeric[SENSOR_ADDRESS])
    if out < 0 or adr < 0 or out + N_OUTPUTS > userdata.size or adr + N_OUTPUTS > sensordata.size:
        return
    for k in range(N_OUTPUTS):
        sensordata[adr + k] = userdata[out + k]


# ------------------------------------------------------------------------------ compiled callback
@cache
def _compiled():
    return make_callbacks(tuple(offsets()), (*CREEP_NUMERIC.encode(), 0), (*CONTACT_NUMERIC.encode(), 0),
                          (*DRIVE_NUMERIC.encode(), 0), (*SUSPENSION_NUMERIC.encode(), 0), passive_forces,
                          suspension_forces, copy_outputs)


def compiled_callback():
    """Return the numba-compiled ``mjcb_passive`` (``.address``: its C function pointer, ``.ctypes``)."""
    return _compiled()[0]


def compiled_sensor_callback():
    """Return the numba-compiled ``mjcb_sensor``: copies the wheel outputs into :data:`OUTPUT_SENSOR`."""
    return _compiled()[1]


_PASSIVE_PY = interpreted(passive_forces)
_SUSPENSION_PY = interpreted(suspension_forces)


def python_callback(m: mujoco.MjModel, d: mujoco.MjData) -> None:
    """Run :func:`suspension_forces`, :func:`passive_forces` in the interpreter: the reference callback."""
    ks = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_NUMERIC, SUSPENSION_NUMERIC)
    if ks >= 0:
        _SUSPENSION_PY(m.numeric(ks).data, d.qpos, d.qvel, d.qfrc_passive)
    k = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_NUMERIC, CREEP_NUMERIC)
    if k < 0:
        return
    adr, size = int(m.numeric_adr[k]), int(m.numeric_size[k])
    kc = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_NUMERIC, CONTACT_NUMERIC)
    contact = m.numeric(kc).data if kc >= 0 else np.zeros(0)
    kd = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_NUMERIC, DRIVE_NUMERIC)
    drive = m.numeric(kd).data if kd >= 0 else np.zeros(0)
    _PASSIVE_PY(
        m.numeric_data[adr : adr + size], contact, drive, m.jnt_qposadr, m.jnt_dofadr, m.jnt_user.ravel(),
        m.nuser_jnt, d.qpos, d.qvel, d.userdata, d.qfrc_passive,
    )  # fmt: skip


_COPY_PY = interpreted(copy_outputs)


def python_sensor_callback(m: mujoco.MjModel, d: mujoco.MjData, stage: int) -> None:
    """Run :func:`copy_outputs` in the Python interpreter: the reference ``mjcb_sensor``."""
    k = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_NUMERIC, CREEP_NUMERIC)
    if k >= 0 and int(stage) == STAGE_ACC:
        _COPY_PY(m.numeric(k).data, d.userdata, d.sensordata)


BACKENDS = ("numba", "python")
_backend = "numba"


def backend_name() -> str:
    """Return ``"numba"`` (compiled callback) or ``"python"`` (interpreted reference): what install sets."""
    return _backend


def _callbacks():
    if _backend == "numba":
        return compiled_callback().ctypes, compiled_sensor_callback().ctypes
    return python_callback, python_sensor_callback


def install() -> None:
    """Install the active backend's callbacks as MuJoCo's (process-global) mjcb_passive and mjcb_sensor."""
    passive, sensor = _callbacks()
    mujoco.set_mjcb_passive(passive)
    mujoco.set_mjcb_sensor(sensor)


def use_backend(name: str) -> None:
    """Select ``"numba"`` or ``"python"`` (tests compare the two) and install its callback."""
    global _backend
    if name not in BACKENDS:
        raise ValueError(f"creep backend must be one of {BACKENDS}, got {name!r}")
    _backend = name
    install()


def _is(cb, want) -> bool:
    if _backend == "numba":
        return isinstance(cb, ctypes._CFuncPtr) and ctypes.cast(cb, ctypes.c_void_p).value == want.address
    return cb is want


def require_installed() -> None:
    """Raise :class:`CreepCallbackError` unless MuJoCo's ``mjcb_passive`` and ``mjcb_sensor`` are ours."""
    passive = mujoco.get_mjcb_passive()
    sensor = mujoco.get_mjcb_sensor()
    numba_backend = _backend == "numba"
    if not _is(passive, compiled_callback() if numba_backend else python_callback):
        raise CreepCallbackError(
            f"ep09 twin: MuJoCo's mjcb_passive is {passive!r}, not the creep callback: the run would have no "
            "wheel-rail creep forces (call cabsim.vehicle.creep.install() after replacing it)",
            element="mjcb_passive",
        )
    if not _is(sensor, compiled_sensor_callback() if numba_backend else python_sensor_callback):
        raise CreepCallbackError(
            f"ep09 twin: MuJoCo's mjcb_sensor is {sensor!r}, not the creep callback's output copy: the run "
            "would have no wheel outputs (call cabsim.vehicle.creep.install() after replacing it)",
            element="mjcb_sensor",
        )


def check_model(model: mujoco.MjModel) -> None:
    """Raise :class:`CreepCallbackError` naming every problem of the model's wheel-rail layout.

    Checks the numeric (size, version, the inputs' and outputs' userdata blocks within ``nuserdata`` and
    apart, the outputs' sensordata address that of the user sensor :data:`OUTPUT_SENSOR` of dimension
    :data:`N_OUTPUTS` at the acceleration stage), that exactly one lateral, yaw, bounce and roll joint
    (slide/hinge) is marked for each wheelset 1-4, one spin hinge and one longitudinal slide for each
    wheelset, one sleeper slide joint for each wheel 1-8, the carbody's longitudinal slide and each
    bogie's pitch hinge, and the contact and drive numerics.
    """
    bad = []
    k = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, CREEP_NUMERIC)
    if k < 0:
        raise CreepCallbackError(f"ep09 model: no custom numeric '{CREEP_NUMERIC}'", element=CREEP_NUMERIC)
    data = model.numeric(k).data
    if data.size != NUMERIC_SIZE:
        bad.append(f"numeric '{CREEP_NUMERIC}' has {data.size} values, expected {NUMERIC_SIZE}")
    elif data[0] != LAYOUT_VERSION:
        bad.append(f"numeric '{CREEP_NUMERIC}' layout version {data[0]}, expected {LAYOUT_VERSION}")
    else:
        bad += _address_problems(model, data)
    if model.nuser_jnt < 2:
        bad.append(f"nuser_jnt = {model.nuser_jnt}, expected >= 2 (role, number)")
    else:
        user = model.jnt_user[:, :2]
        slide = int(mujoco.mjtJoint.mjJNT_SLIDE)
        scalar = (slide, int(mujoco.mjtJoint.mjJNT_HINGE))
        labels = ("lateral", "yaw", "bounce", "roll")
        checks = [(role, i, f"wheelset {i}", label, scalar) for role, label in zip(WHEELSET_ROLES, labels,
                                                                                    strict=True)
                  for i in range(1, 5)]  # fmt: skip
        checks += [(ROLE_SLEEPER, k + 1, f"wheel {w}", "sleeper", (slide,)) for k, w in enumerate(WHEELS)]
        hinge = (int(mujoco.mjtJoint.mjJNT_HINGE),)
        checks += [(role, i, f"wheelset {i}", label, kinds) for role, label, kinds in
                   ((ROLE_SPIN, "spin", hinge), (ROLE_LONGITUDINAL, "longitudinal", (slide,)))
                   for i in range(1, 5)]  # fmt: skip
        checks += [(ROLE_CARBODY_X, 1, "carbody", "longitudinal", (slide,))]
        checks += [(ROLE_BOGIE_PITCH, i, f"bogie {i}", "pitch", hinge) for i in (1, 2)]
        for role, i, owner, label, kinds in checks:
            hits = np.flatnonzero((user[:, 0] == role) & (user[:, 1] == i))
            if len(hits) != 1 or int(model.jnt_type[hits[0]]) not in kinds:
                kind = {(slide,): "slide", hinge: "hinge"}.get(kinds, "slide/hinge")
                bad.append(f"{owner}: {len(hits)} {label} joints marked (user = '{role:g} {i}'), "
                           f"expected one {kind} joint")  # fmt: skip
    kc = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, CONTACT_NUMERIC)
    contact = model.numeric(kc).data if kc >= 0 else np.zeros(0)
    rows = int(contact[CONTACT_FIXED]) if contact.size > CONTACT_FIXED else -1
    if kc < 0:
        bad.append(f"no custom numeric '{CONTACT_NUMERIC}' (the profile contact tables)")
    elif contact[0] != CONTACT_LAYOUT_VERSION or \
            contact.size != CONTACT_FIXED + TABLE_HEADER + rows * TABLE_ROW:
        bad.append(f"numeric '{CONTACT_NUMERIC}': {contact.size} values, expected layout version "
                   f"{CONTACT_LAYOUT_VERSION} with {CONTACT_FIXED} + {TABLE_HEADER} + rows × {TABLE_ROW}")
    kd = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, DRIVE_NUMERIC)
    drive = model.numeric(kd).data if kd >= 0 else np.zeros(0)
    if kd < 0:
        bad.append(f"no custom numeric '{DRIVE_NUMERIC}' (the drive constants)")
    elif drive.size != DRIVE_SIZE or drive[0] != DRIVE_LAYOUT_VERSION:
        bad.append(f"numeric '{DRIVE_NUMERIC}': {drive.size} values, expected {DRIVE_SIZE} with layout "
                   f"version {DRIVE_LAYOUT_VERSION}")
    if bad:
        raise CreepCallbackError("ep09 model wheel-rail layout: " + "; ".join(bad), element=CREEP_NUMERIC)


def _address_problems(model: mujoco.MjModel, data: np.ndarray) -> list[str]:
    """Problems of the numeric's three addresses (:func:`check_model`)."""
    bad = []
    base, out, adr = (data[i] for i in (INPUT_ADDRESS, OUTPUT_ADDRESS, SENSOR_ADDRESS))
    for what, value, size in (("inputs", base, N_INPUTS), ("outputs", out, N_OUTPUTS)):
        if not (0 <= value <= model.nuserdata - size and value == int(value)):
            bad.append(f"userdata address of the {what} {value} must be an integer in "
                       f"[0, nuserdata - {size}] (nuserdata = {model.nuserdata})")  # fmt: skip
    if not bad and base < out + N_OUTPUTS and out < base + N_INPUTS:
        bad.append(f"userdata blocks overlap: inputs [{base:g}, {base + N_INPUTS:g}), outputs "
                   f"[{out:g}, {out + N_OUTPUTS:g})")
    bad += sensor_problems(model, adr)
    return bad


def input_addresses(model: mujoco.MjModel) -> dict[str, int]:
    """Userdata index of each of :data:`INPUTS` in ``model`` (after :func:`check_model`)."""
    base = int(model.numeric(CREEP_NUMERIC).data[INPUT_ADDRESS])
    return {name: base + k for k, name in enumerate(INPUTS)}


def output_columns(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    """Sensordata columns (8,) of each of :data:`WHEEL_OUTPUTS`, wheels in the order of WHEELS."""
    return wheel_output_columns(int(model.numeric(CREEP_NUMERIC).data[SENSOR_ADDRESS]))
