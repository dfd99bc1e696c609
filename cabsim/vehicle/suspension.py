"""The twin's linear spring-damper elements evaluated in its compiled passive-force callback.

In ``models/ep09.xml`` every suspension and track spring-damper is a MuJoCo *fixed tendon*: a length
L_e = Σ_j c_ej q_j over joint coordinates q_j with coefficients c_ej [m/m or m/rad], a stiffness k_e
[N/m] and a damping c_e [N s/m]. MuJoCo's passive force of such a tendon, with one rest length L_s,e, is

    f_e = k_e (L_s,e − L_e) − c_e L̇_e,   L̇_e = Σ_j c_ej q̇_j,   qfrc_passive[j] += c_ej f_e.

Summed over the elements this is linear in the state:

    Q = f0 − K q − C q̇,   K = Σ_e k_e c_e c_eᵀ,   C = Σ_e c_e c_e c_eᵀ,   f0 = Σ_e k_e L_s,e c_e,

the suspension's stiffness and damping matrices (58 × 58, 276 non-zero entries for the EP09) and its
preload forces. MuJoCo evaluates every tendon through its general sparse tendon pipeline (lengths and the
Jacobian in the position stage, velocities, then the passive force): about 4.1 µs of its 13.7 µs step for
these 58 elements. :func:`fold` compiles the model with those tendons moved into the model numeric
:data:`SUSPENSION_NUMERIC`, and :func:`suspension_forces` adds Q from there in the compiled callback
(:mod:`cabsim.vehicle.creep_compiled`): MuJoCo's own forces to rounding (checked against its
``qfrc_spring + qfrc_damper`` in the tests), 1.0 µs per step.

Only tendons that MuJoCo treats exactly by the equation above are moved: fixed tendons over slide and
hinge joints with a name, a linear stiffness or damping and one rest length (no deadband), without
limits, friction loss, armature, polynomial terms or plasticity, and not used by an actuator, sensor or
equality; nothing when the model disables MuJoCo's springs or dampers.
The others (the lateral bump stops: limits, handled by MuJoCo's constraint solver) stay MuJoCo tendons.
The XML file is unchanged: MuJoCo alone still simulates the suspension from it.

Numeric layout (:data:`LAYOUT_VERSION`): [version, E elements, W terms, R rows (= nv), Z matrix entries,
then per element (k, c, L_lo, L_hi, first term, term count, index of the tendon in the source model),
per term (qpos address, DOF address, coefficient), f0 (R), the row pointers (R + 1) and per entry (qpos
address and DOF address of column j, K_ij, C_ij) in compressed rows, row i = DOF i]; the element names are
the custom text :data:`SUSPENSION_NAMES` (space-separated, in element order). The kernel reads the
matrices; the elements and terms give the deflections (:func:`linear_elements`) and are what
:func:`check_model` rebuilds the matrices from.
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numba
import numpy as np

from cabsim.errors import SimulationError

__all__ = ["SUSPENSION_NAMES", "SUSPENSION_NUMERIC", "LinearElements", "SuspensionLayoutError", "check_model",
           "fold", "linear_elements", "suspension_forces"]

#: Name of the model numeric holding the folded spring-damper elements.
SUSPENSION_NUMERIC = "cabsim_suspension"
#: Name of the model text holding their names.
SUSPENSION_NAMES = "cabsim_suspension_names"
LAYOUT_VERSION = 1.0
#: values before the elements, per element, per term, per matrix entry
HEADER, ELEMENT, TERM, ENTRY = 5, 7, 3, 4
#: the joint types a folded term may have (one coordinate, qpos and qvel alike)
_SCALAR_JOINTS = (int(mujoco.mjtJoint.mjJNT_SLIDE), int(mujoco.mjtJoint.mjJNT_HINGE))


class SuspensionLayoutError(SimulationError):
    """The model's folded spring-damper table is malformed (see :func:`check_model`)."""


# ------------------------------------------------------------------------------------ the kernel
@numba.njit(cache=True)
def suspension_forces(table, qpos, qvel, qfrc):
    """Add the elements' forces Q = f0 − K q − C q̇ to ``qfrc`` (qfrc_passive) (module docstring).

    ``table``: the :data:`SUSPENSION_NUMERIC` data; only its matrix part is read (f0, then K and C in
    compressed rows: row i is DOF i). A malformed table or an address outside ``qpos`` / ``qvel`` writes
    NaN to ``qfrc[0]``, so MuJoCo flags the step (``mjWARN_BADQACC``).
    """
    ok = table.size >= HEADER and table[0] == LAYOUT_VERSION
    ne, nt, nr, nz = (int(table[1]), int(table[2]), int(table[3]), int(table[4])) if ok else (0, 0, 0, 0)
    start = HEADER + ne * ELEMENT + nt * TERM
    ok = ok and min(ne, nt, nz) >= 0 and nr == qfrc.size and table.size == start + 2 * nr + 1 + nz * ENTRY
    if not ok:
        nr = nz = 0
        start = 0
    preload = table[start : start + nr]
    ptr = table[start + nr : start + 2 * nr + 1]
    entries = table[start + 2 * nr + 1 : start + 2 * nr + 1 + nz * ENTRY].reshape((nz, ENTRY))
    nq, nv = qpos.size, qvel.size
    for i in range(nr):
        first, last = int(ptr[i]), int(ptr[i + 1])
        if first < 0 or last < first or last > nz:
            ok = False
            break
        spring = preload[i]
        damper = 0.0
        for k in range(first, last):
            iq, iv = int(entries[k, 0]), int(entries[k, 1])
            if iq < 0 or iq >= nq or iv < 0 or iv >= nv:
                ok = False
                break
            spring -= entries[k, 2] * qpos[iq]
            damper += entries[k, 3] * qvel[iv]
        qfrc[i] += spring - damper
    if not ok and qfrc.size > 0:
        qfrc[0] = np.nan


# --------------------------------------------------------------------------------- the folding
def _referenced(model: mujoco.MjModel) -> set[int]:
    """Tendons an actuator, sensor or equality uses (they stay MuJoCo tendons)."""
    used = {int(model.actuator_trnid[a, 0]) for a in range(model.nu)
            if int(model.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_TENDON)}
    used |= {int(model.sensor_objid[s]) for s in range(model.nsensor)
             if int(model.sensor_objtype[s]) == int(mujoco.mjtObj.mjOBJ_TENDON)}
    for e in range(model.neq):
        if int(model.eq_type[e]) == int(mujoco.mjtEq.mjEQ_TENDON):
            used |= {int(model.eq_obj1id[e]), int(model.eq_obj2id[e])}
    return used


def foldable(model: mujoco.MjModel) -> list[int]:
    """Return the indices of the tendons :func:`fold` moves into the callback (module docstring)."""
    used = _referenced(model)
    out = []
    for t in range(model.ntendon):
        adr, num = int(model.tendon_adr[t]), int(model.tendon_num[t])
        fixed = num > 0 and all(int(model.wrap_type[w]) == int(mujoco.mjtWrap.mjWRAP_JOINT)
                                for w in range(adr, adr + num))
        scalar = fixed and all(int(model.jnt_type[model.wrap_objid[w]]) in _SCALAR_JOINTS
                               for w in range(adr, adr + num))
        low, high = model.tendon_lengthspring[t]
        plain = (low == high and not model.tendon_limited[t] and model.tendon_frictionloss[t] == 0
                 and model.tendon_armature[t] == 0 and not np.any(model.tendon_stiffnesspoly[t])
                 and not np.any(model.tendon_dampingpoly[t]) and model.tendon_plasticadr[t] < 0)
        active = model.tendon_stiffness[t] != 0 or model.tendon_damping[t] != 0
        name = model.tendon(t).name
        named = bool(name) and " " not in name  # the names are stored as one space-separated text
        if scalar and plain and active and named and t not in used:
            out.append(t)
    return out


def _matrices(nv: int, elements: np.ndarray, terms: np.ndarray) -> np.ndarray:
    """[f0 (nv), row pointers (nv + 1), entries (qpos address, DOF j, K_ij, C_ij)] of elements and terms.

    Accumulated term by term in element order (no BLAS: the same bits on every machine):
    K_ij = Σ_e k_e c_ei c_ej, C_ij = Σ_e c_e c_ei c_ej, f0_i = Σ_e k_e L_s,e c_ei (i, j DOF indices).
    """
    stiffness, damping, preload = np.zeros((nv, nv)), np.zeros((nv, nv)), np.zeros(nv)
    pattern = np.zeros((nv, nv), dtype=bool)
    qposadr = np.full(nv, -1)
    for k, c, low, _, first, count, _ in elements:
        rows = terms[int(first) : int(first + count)]
        for iq, iv, ci in rows:
            i = int(iv)
            qposadr[i] = int(iq)
            preload[i] += k * low * ci
            for _, jv, cj in rows:
                j = int(jv)
                stiffness[i, j] += k * ci * cj
                damping[i, j] += c * ci * cj
                pattern[i, j] = True
    ptr, entries = [0], []
    for i in range(nv):
        entries += [[qposadr[j], j, stiffness[i, j], damping[i, j]] for j in np.flatnonzero(pattern[i])]
        ptr.append(len(entries))
    return np.concatenate([preload, np.asarray(ptr, dtype=float), np.ravel(np.asarray(entries, dtype=float))])


def table(model: mujoco.MjModel, tendons: list[int]) -> np.ndarray:
    """Return the :data:`SUSPENSION_NUMERIC` data of the given fixed tendons of a compiled model."""
    elements, terms = [], []
    for t in tendons:
        adr, num = int(model.tendon_adr[t]), int(model.tendon_num[t])
        low, high = model.tendon_lengthspring[t]
        elements.append([model.tendon_stiffness[t], model.tendon_damping[t], low, high, len(terms), num, t])
        for w in range(adr, adr + num):
            j = int(model.wrap_objid[w])
            terms.append([model.jnt_qposadr[j], model.jnt_dofadr[j], model.wrap_prm[w]])
    elements_a = np.asarray(elements, dtype=float).reshape(-1, ELEMENT)
    terms_a = np.asarray(terms, dtype=float).reshape(-1, TERM)
    matrices = _matrices(model.nv, elements_a, terms_a)
    head = [LAYOUT_VERSION, len(elements), len(terms), model.nv, (matrices.size - 2 * model.nv - 1) // ENTRY]
    return np.concatenate([np.asarray(head, dtype=float), elements_a.ravel(), terms_a.ravel(), matrices])


def _parts(data: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(elements (E, 7), terms (W, 3), matrix part) of a well-sized table, else None."""
    if data.size < HEADER or data[0] != LAYOUT_VERSION:
        return None
    ne, nt, nr, nz = (int(x) for x in data[1:5])
    terms = HEADER + ne * ELEMENT
    matrices = terms + nt * TERM
    if min(ne, nt, nr, nz) < 0 or data.size != matrices + 2 * nr + 1 + nz * ENTRY:
        return None
    return (data[HEADER:terms].reshape(ne, ELEMENT), data[terms:matrices].reshape(nt, TERM),
            data[matrices:])


def fold(spec: mujoco.MjSpec) -> mujoco.MjModel:
    """Compile ``spec`` with its plain spring-damper tendons moved into :data:`SUSPENSION_NUMERIC`.

    A spec that disables MuJoCo's springs or dampers is compiled as it is (the folded elements would
    ignore the flags). Raises :class:`SuspensionLayoutError` if the spec already has the numeric.
    """
    if any(n.name == SUSPENSION_NUMERIC for n in spec.numerics):
        raise SuspensionLayoutError(f"model already has a numeric '{SUSPENSION_NUMERIC}'",
                                    element=SUSPENSION_NUMERIC)
    model = spec.compile()
    flags = int(mujoco.mjtDisableBit.mjDSBL_SPRING) | int(mujoco.mjtDisableBit.mjDSBL_DAMPER)
    moved = foldable(model) if not model.opt.disableflags & flags else []
    if not moved:
        return model
    names = [model.tendon(t).name for t in moved]
    data = table(model, moved)
    for name in names:
        spec.delete(spec.tendon(name))
    spec.add_numeric(name=SUSPENSION_NUMERIC, data=data.tolist())
    spec.add_text(name=SUSPENSION_NAMES, data=" ".join(names))
    return spec.compile()


# ------------------------------------------------------------------------------ reading it back
def _names(model: mujoco.MjModel) -> list[str]:
    k = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXT, SUSPENSION_NAMES)
    if k < 0:
        return []
    adr, size = int(model.text_adr[k]), int(model.text_size[k])
    return bytes(model.text_data[adr : adr + size]).decode().rstrip("\0").split()


def _numeric(model: mujoco.MjModel) -> np.ndarray | None:
    k = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, SUSPENSION_NUMERIC)
    return None if k < 0 else np.asarray(model.numeric(k).data, dtype=float)


def check_model(model: mujoco.MjModel) -> None:
    """Raise :class:`SuspensionLayoutError` naming every problem of the model's folded table (if any).

    Checks the version and size, each element's term range, each term's addresses (those of a slide or
    hinge joint of the model), one name per element and no name also left as a MuJoCo tendon.
    """
    data = _numeric(model)
    if data is None:
        return
    bad = []
    parts = _parts(data)
    if parts is None:
        bad.append(f"numeric '{SUSPENSION_NUMERIC}': {data.size} values, expected layout version "
                   f"{LAYOUT_VERSION} with {HEADER} + elements × {ELEMENT} + terms × {TERM} + 2 nv + 1 "
                   f"+ entries × {ENTRY}")
    else:
        rows, terms, matrices = parts
        nt = terms.shape[0]
        for e, (first, count) in enumerate(rows[:, 4:6]):
            if not (0 <= first and 0 <= count and first + count <= nt):
                bad.append(f"element {e}: terms [{first:g}, {first + count:g}) outside [0, {nt})")
        scalar = {(int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])) for j in range(model.njnt)
                  if int(model.jnt_type[j]) in _SCALAR_JOINTS}
        wrong = [t for t, (iq, iv, _) in enumerate(terms) if (iq, iv) not in scalar]
        if wrong:
            shown = ", ".join(f"{t} ({terms[t, 0]:g}, {terms[t, 1]:g})" for t in wrong[:3])
            bad.append(f"{len(wrong)} terms whose qpos/dof addresses are not a slide or hinge joint's: "
                       f"{shown}{', ...' if len(wrong) > 3 else ''}")
        elif int(data[3]) != model.nv:
            bad.append(f"matrices of {data[3]:g} rows, the model has nv = {model.nv}")
        elif not bad and not np.array_equal(matrices, _matrices(model.nv, rows, terms)):
            bad.append("the stiffness and damping matrices are not those of the elements")
        names = _names(model)
        if len(names) != rows.shape[0]:
            bad.append(f"text '{SUSPENSION_NAMES}': {len(names)} names for {rows.shape[0]} elements")
        both = sorted(set(names) & {model.tendon(t).name for t in range(model.ntendon)})
        if both:
            bad.append(f"elements also present as MuJoCo tendons (counted twice): {', '.join(both)}")
    if bad:
        raise SuspensionLayoutError("ep09 model spring-damper table: " + "; ".join(bad),
                                    element=SUSPENSION_NUMERIC)


class LinearElements(NamedTuple):
    """All linear elements of a model, folded or MuJoCo tendons, in the source model's tendon order."""

    names: list[str]
    #: (n, nv) length Jacobian [m/m, m/rad]: L = J q
    jacobian: np.ndarray
    #: (n,) stiffness k [N/m] (0 for a bump stop: a tendon limit)
    stiffness: np.ndarray
    #: (n,) damping c [N s/m]
    damping: np.ndarray
    #: (n,) spring length L_s [m] (lower end of the rest range)
    spring_length: np.ndarray
    #: (n,) True where the element is folded into the callback, False where it is a MuJoCo tendon
    folded: np.ndarray


def linear_elements(model: mujoco.MjModel) -> LinearElements:
    """Return the model's linear elements: the folded ones (:func:`fold`) and its fixed tendons.

    In the order of the tendons of the model they were folded from.
    """
    rows: dict[int, tuple] = {}
    data = _numeric(model)
    parts = _parts(data) if data is not None else None
    if parts is not None:
        elements, terms, _ = parts
        for name, (k, c, low, _, first, count, source) in zip(_names(model), elements, strict=True):
            jac = np.zeros(model.nv)
            for _, iv, coef in terms[int(first) : int(first + count)]:
                jac[int(iv)] += coef
            rows[int(source)] = (name, jac, k, c, low, True)
    free = (k for k in range(len(rows) + model.ntendon) if k not in rows)
    for t, source in zip(range(model.ntendon), free, strict=False):
        jac = np.zeros(model.nv)
        for w in range(model.tendon_adr[t], model.tendon_adr[t] + model.tendon_num[t]):
            if model.wrap_type[w] == mujoco.mjtWrap.mjWRAP_JOINT:
                jac[model.jnt_dofadr[model.wrap_objid[w]]] += model.wrap_prm[w]
        rows[source] = (model.tendon(t).name, jac, float(model.tendon_stiffness[t]),
                        float(model.tendon_damping[t]), float(model.tendon_lengthspring[t, 0]), False)
    ordered = [rows[k] for k in sorted(rows)]
    columns = list(zip(*ordered, strict=True)) if ordered else [[]] * 6
    return LinearElements(
        names=list(columns[0]),
        jacobian=np.array(columns[1], dtype=float).reshape(len(ordered), model.nv),
        stiffness=np.array(columns[2], dtype=float),
        damping=np.array(columns[3], dtype=float),
        spring_length=np.array(columns[4], dtype=float),
        folded=np.array(columns[5], dtype=bool),
    )
