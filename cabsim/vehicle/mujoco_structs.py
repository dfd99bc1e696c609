"""Byte offsets of the ``mjModel`` / ``mjData`` fields the compiled creep callback reads.

The callback (:mod:`cabsim.vehicle.creep`) receives raw ``const mjModel*`` and ``mjData*`` pointers. The
field offsets come from the struct declarations that the ``mujoco`` package ships for its own code
generation (``mujoco.introspect.structs``, generated from the installed headers ``mujoco/include``):
each declaration is mirrored as a ``ctypes.Structure`` (the platform C layout rules), and
:func:`offsets` then checks every offset it returns against the running library through the Python
bindings, on a probe model whose sizes are all different: the sizes read at the offsets must equal
``MjModel.nq`` etc. and the pointers read must equal the addresses of the bindings' arrays
(``MjData.qpos.ctypes.data`` ...). A mismatch raises :class:`StructLayoutError` naming the field.
"""

from __future__ import annotations

import ctypes
from functools import cache
from typing import NamedTuple

import mujoco
import numpy as np
from mujoco.introspect import ast_nodes, structs

from cabsim.errors import SimulationError

__all__ = ["StructLayoutError", "StructOffsets", "offsets"]

#: Model sizes the callback reads (``mjtSize``: 64-bit signed integers).
MODEL_SIZES = ("nq", "nv", "njnt", "nuser_jnt", "nnumeric", "nuserdata", "nsensordata")
#: Model arrays the callback reads: (field, binding attribute used to check the pointer).
MODEL_ARRAYS = (
    "jnt_qposadr",
    "jnt_dofadr",
    "jnt_user",
    "numeric_adr",
    "numeric_size",
    "numeric_data",
    "name_numericadr",
    "names",
)
#: Data arrays the callback reads or writes.
DATA_ARRAYS = ("qpos", "qvel", "userdata", "qfrc_passive", "sensordata")

_SCALARS = {
    "int": ctypes.c_int,
    "unsigned int": ctypes.c_uint,
    "float": ctypes.c_float,
    "double": ctypes.c_double,
    "char": ctypes.c_char,
    "mjtNum": ctypes.c_double,
    "mjtBool": ctypes.c_bool,
    "mjtByte": ctypes.c_ubyte,
    "mjtSize": ctypes.c_int64,
    "size_t": ctypes.c_size_t,
    "uintptr_t": ctypes.c_size_t,
    "uint64_t": ctypes.c_uint64,
    "int64_t": ctypes.c_int64,
}
_MIRRORS: dict[str, type[ctypes.Structure]] = {}

_PROBE_XML = """<mujoco>
  <size nuserdata="5" nuser_jnt="3"/>
  <custom><numeric name="probe_a" data="1 2"/><numeric name="probe_b" data="3 4 5 6"/></custom>
  <worldbody>
    <body><freejoint name="free"/><geom size="0.1"/></body>
    <body pos="1 0 0"><joint name="slide" type="slide" user="7 8 9"/><geom size="0.1"/></body>
    <site name="probe"/>
  </worldbody>
  <sensor><framepos objtype="site" objname="probe"/><framepos objtype="site" objname="probe"/></sensor>
</mujoco>"""


class StructLayoutError(SimulationError):
    """The struct layout derived from ``mujoco.introspect`` does not match the running MuJoCo library."""


class StructOffsets(NamedTuple):
    """Byte offsets [B] of the fields in :data:`MODEL_SIZES`, :data:`MODEL_ARRAYS`, :data:`DATA_ARRAYS`."""

    nq: int
    nv: int
    njnt: int
    nuser_jnt: int
    nnumeric: int
    nuserdata: int
    nsensordata: int
    jnt_qposadr: int
    jnt_dofadr: int
    jnt_user: int
    numeric_adr: int
    numeric_size: int
    numeric_data: int
    name_numericadr: int
    names: int
    qpos: int
    qvel: int
    userdata: int
    qfrc_passive: int
    sensordata: int


def _ctype(t) -> type:
    """Return the ctypes type of one field type of ``mujoco.introspect``."""
    if isinstance(t, ast_nodes.PointerType):
        return ctypes.c_void_p
    if isinstance(t, ast_nodes.ArrayType):
        out = _ctype(t.inner_type)
        for n in reversed(t.extents):
            out = out * n
        return out
    if isinstance(t, ast_nodes.ValueType):
        if t.name in _SCALARS:
            return _SCALARS[t.name]
        if t.name in structs.STRUCTS:
            return _mirror(t.name)
        if t.name.startswith("mjt"):  # enumerations are stored as int
            return ctypes.c_int
        raise StructLayoutError(f"mujoco struct layout: unknown field type {t.name!r}")
    base = ctypes.Union if isinstance(t, ast_nodes.AnonymousUnionDecl) else ctypes.Structure
    return type("anonymous", (base,), {"_fields_": _fields(t.fields)})


def _fields(fields) -> list[tuple[str, type]]:
    out = []
    for i, f in enumerate(fields):
        if isinstance(f, ast_nodes.AnonymousStructDecl | ast_nodes.AnonymousUnionDecl):
            out.append((f"_anonymous_{i}", _ctype(f)))
        else:
            out.append((f.name, _ctype(f.type)))
    return out


def _mirror(name: str) -> type[ctypes.Structure]:
    if name not in _MIRRORS:
        _MIRRORS[name] = type(name, (ctypes.Structure,), {"_fields_": _fields(structs.STRUCTS[name].fields)})
    return _MIRRORS[name]


def _field_type(struct: str, field: str) -> str:
    for f in structs.STRUCTS[struct].fields:
        if getattr(f, "name", None) == field:
            return str(f.type)
    raise StructLayoutError(f"mujoco struct layout: {struct} has no field {field!r}")


def _read(address: int, ctype: type):
    return ctype.from_address(address).value


@cache
def offsets() -> StructOffsets:
    """Return the verified field offsets (computed once per process).

    Raises
    ------
    StructLayoutError
        When a size field is not ``mjtSize`` or any value read at a derived offset differs from the
        Python bindings' value (message: the field, its offset and both values).
    """
    model_t, data_t = _mirror("mjModel"), _mirror("mjData")
    for name in MODEL_SIZES:
        if _field_type("mjModel", name) != "mjtSize":
            raise StructLayoutError(
                f"mujoco struct layout: mjModel.{name} is {_field_type('mjModel', name)}, expected mjtSize"
            )
    off = {name: getattr(model_t, name).offset for name in MODEL_SIZES + MODEL_ARRAYS}
    off.update({name: getattr(data_t, name).offset for name in DATA_ARRAYS})
    m = mujoco.MjModel.from_xml_string(_PROBE_XML)
    d = mujoco.MjData(m)
    bad = []
    for name in MODEL_SIZES:
        got = _read(m._address + off[name], ctypes.c_int64)
        if got != int(getattr(m, name)):
            bad.append(f"mjModel.{name} at {off[name]} reads {got}, binding has {getattr(m, name)}")
    for obj, address, fields in ((m, m._address, MODEL_ARRAYS[:-1]), (d, d._address, DATA_ARRAYS)):
        for name in fields:
            got = _read(address + off[name], ctypes.c_void_p)
            want = np.asarray(getattr(obj, name)).ctypes.data
            if got != want:
                kind = "mjModel" if obj is m else "mjData"
                bad.append(f"{kind}.{name} at {off[name]} reads {got!r}, binding array at {want:#x}")
    if not bad:
        # names (bytes in the bindings): a pointer into the model buffer, before names_map (header order)
        names_address = _read(m._address + off["names"], ctypes.c_void_p) or 0
        start, stop = m.name_numericadr.ctypes.data, m.names_map.ctypes.data
        if not start < names_address < stop:
            bad.append(
                f"mjModel.names at {off['names']} reads {names_address:#x}, not in [{start:#x}, {stop:#x}]"
            )
        else:
            for k in range(m.nnumeric):
                got = ctypes.string_at(names_address + int(m.name_numericadr[k])).decode()
                if got != m.numeric(k).name:
                    bad.append(f"mjModel.names: numeric {k} reads {got!r}, expected {m.numeric(k).name!r}")
    if bad:
        raise StructLayoutError(
            f"mujoco {mujoco.__version__}: struct layout from mujoco.introspect does not match the library: "
            + "; ".join(bad)
        )
    return StructOffsets(**off)
