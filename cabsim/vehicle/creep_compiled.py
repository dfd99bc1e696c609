"""The creep callbacks compiled into C functions by numba (:mod:`cabsim.vehicle.creep`, module docstring).

:func:`make_callbacks` wraps two numba kernels, the passive forces (``mjcb_passive``:
:func:`cabsim.vehicle.creep.passive_forces`) and the output copy (``mjcb_sensor``:
:func:`cabsim.vehicle.creep.copy_outputs`), into C functions that read the arrays of the raw ``mjModel`` /
``mjData`` pointers at the field offsets of :func:`cabsim.vehicle.mujoco_structs.offsets`. No C compiler,
no shared library outside numba's own cache.
"""

from __future__ import annotations

import types as pytypes

import mujoco
import numba
from numba import carray, types
from numba.core.extending import intrinsic

__all__ = ["STAGE_ACC", "interpreted", "make_callbacks"]

#: MuJoCo's acceleration stage (the ``stage`` argument of ``mjcb_sensor`` the output copy acts at)
STAGE_ACC = int(mujoco.mjtStage.mjSTAGE_ACC)


def _pointer_intrinsic(dtype):
    """Numba intrinsic: integer address → typed pointer (for carray)."""

    @intrinsic
    def as_pointer(typingctx, address):
        sig = types.CPointer(dtype)(types.uintp)

        def codegen(context, builder, signature, args):
            return builder.inttoptr(args[0], context.get_value_type(signature.return_type))

        return sig, codegen

    return as_pointer


_f64_ptr = _pointer_intrinsic(types.float64)
_i32_ptr = _pointer_intrinsic(types.int32)
_i64_ptr = _pointer_intrinsic(types.int64)
_u64_ptr = _pointer_intrinsic(types.uint64)
_u8_ptr = _pointer_intrinsic(types.uint8)


def make_callbacks(o: tuple[int, ...], marker: tuple[int, ...], contact_marker: tuple[int, ...],
                   drive_marker: tuple[int, ...], suspension_marker: tuple[int, ...], passive_forces,
                   suspension_forces, copy_outputs):
    """Compile ``void passive(const mjModel* m, mjData* d)`` and ``void sensor(m, d, int stage)``.

    For the field offsets ``o`` (StructOffsets), the names of the creep, contact, drive and suspension
    numerics (NUL-terminated byte tuples) and the three kernels (numba ``njit``): ``passive_forces(numeric,
    contact, drive, jnt_qposadr, jnt_dofadr, jnt_user, nuser, qpos, qvel, userdata, qfrc_passive)``,
    ``suspension_forces(table, qpos, qvel, qfrc_passive)`` (:mod:`cabsim.vehicle.suspension`, applied first,
    wherever the model has that numeric) and ``copy_outputs(numeric, userdata, sensordata)``. They are
    closure variables: numba's cache key includes them, so a different MuJoCo layout never reuses a cached
    function compiled for another one.
    """
    (o_nq, o_nv, o_njnt, o_nuser, o_nnum, o_nud, o_nsens, o_qposadr, o_dofadr, o_user, o_numadr, o_numsize,
     o_numdata, o_namenum, o_names, o_qpos, o_qvel, o_ud, o_qfrc, o_sens) = o  # fmt: skip

    @numba.njit
    def find(names, name_adr, nnum, name):
        for n in range(nnum):
            chars = carray(_u8_ptr(names + name_adr[n]), len(name))
            same = True
            for i in range(len(name)):
                if chars[i] != name[i]:
                    same = False
                    break
            if same:
                return n
        return -1

    @numba.njit
    def numeric_data(m, name):
        """Return the data of the model's numeric ``name`` (size 0 if it has none)."""
        nnum = carray(_i64_ptr(m + o_nnum), 1)[0]
        numdata = carray(_u64_ptr(m + o_numdata), 1)[0]
        if nnum <= 0:
            return carray(_f64_ptr(numdata), 0)
        names = carray(_u64_ptr(m + o_names), 1)[0]
        name_adr = carray(_i32_ptr(carray(_u64_ptr(m + o_namenum), 1)[0]), nnum)
        k = find(names, name_adr, nnum, name)
        if k < 0:
            return carray(_f64_ptr(numdata), 0)
        numadr = carray(_i32_ptr(carray(_u64_ptr(m + o_numadr), 1)[0]), nnum)
        numsize = carray(_i32_ptr(carray(_u64_ptr(m + o_numsize), 1)[0]), nnum)
        return carray(_f64_ptr(numdata + 8 * numadr[k]), numsize[k])

    @numba.cfunc(types.void(types.uintp, types.uintp), cache=True)
    def passive(m, d):
        numeric = numeric_data(m, marker)
        table = numeric_data(m, suspension_marker)
        if numeric.size == 0 and table.size == 0:
            return
        nq = carray(_i64_ptr(m + o_nq), 1)[0]
        nv = carray(_i64_ptr(m + o_nv), 1)[0]
        qpos = carray(_f64_ptr(carray(_u64_ptr(d + o_qpos), 1)[0]), nq)
        qvel = carray(_f64_ptr(carray(_u64_ptr(d + o_qvel), 1)[0]), nv)
        qfrc = carray(_f64_ptr(carray(_u64_ptr(d + o_qfrc), 1)[0]), nv)
        if table.size > 0:
            suspension_forces(table, qpos, qvel, qfrc)
        if numeric.size == 0:
            return
        contact = numeric_data(m, contact_marker)
        drive = numeric_data(m, drive_marker)
        njnt = carray(_i64_ptr(m + o_njnt), 1)[0]
        nuser = carray(_i64_ptr(m + o_nuser), 1)[0]
        nud = carray(_i64_ptr(m + o_nud), 1)[0]
        qposadr = carray(_i32_ptr(carray(_u64_ptr(m + o_qposadr), 1)[0]), njnt)
        dofadr = carray(_i32_ptr(carray(_u64_ptr(m + o_dofadr), 1)[0]), njnt)
        user = carray(_f64_ptr(carray(_u64_ptr(m + o_user), 1)[0]), njnt * nuser)
        userdata = carray(_f64_ptr(carray(_u64_ptr(d + o_ud), 1)[0]), nud)
        passive_forces(numeric, contact, drive, qposadr, dofadr, user, nuser, qpos, qvel, userdata, qfrc)

    @numba.cfunc(types.void(types.uintp, types.uintp, types.int32), cache=True)
    def sensor(m, d, stage):
        if stage != STAGE_ACC:
            return
        numeric = numeric_data(m, marker)
        if numeric.size == 0:
            return
        nud = carray(_i64_ptr(m + o_nud), 1)[0]
        nsens = carray(_i64_ptr(m + o_nsens), 1)[0]
        userdata = carray(_f64_ptr(carray(_u64_ptr(d + o_ud), 1)[0]), nud)
        sensordata = carray(_f64_ptr(carray(_u64_ptr(d + o_sens), 1)[0]), nsens)
        copy_outputs(numeric, userdata, sensordata)

    return passive, sensor


def interpreted(fn):
    """Return the Python function behind a numba dispatcher, its numba callees replaced the same way."""
    py = fn.py_func
    glob = dict(py.__globals__)
    for n in py.__code__.co_names:
        if isinstance(glob.get(n), numba.core.registry.CPUDispatcher):
            glob[n] = interpreted(glob[n])
    return pytypes.FunctionType(py.__code__, glob, py.__name__, py.__defaults__, py.__closure__)
