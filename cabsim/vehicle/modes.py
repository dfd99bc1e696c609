"""Modal analysis of the twin: linearization about the static equilibrium at a speed, hunting speed.

The discrete transition matrix A_d of one time step h comes from ``mujoco.mjd_transitionFD`` (centred
finite differences, creep callback active) at q = 0 (static equilibrium on straight, level track) with
the speed carrier set to v. Each eigenvalue μ of A_d gives the continuous eigenvalue λ = σ + iω_d =
ln(μ)/h, frequency f = ω_d / 2π [Hz], damping ratio ζ = −σ / |λ| and time constant τ = 1/|σ| [s].

The wheelsets' spin angles are cyclic (no force depends on them; only their rates enter the creep):
their rows and columns are left out of A_d, so each of their eigenvalues μ = 1 (λ = 0, not a stability
boundary) is dropped and a mode's spin position is its spin velocity over λ. Every one of the remaining
2 n_v − n_spin eigenvalues is accounted for in :func:`modal_table`: one row per complex
conjugate pair (2 eigenvalues) and one row per real eigenvalue (1 eigenvalue). A row is *oscillatory*
when its eigenvalue is complex and ζ < :data:`ZETA_OSCILLATORY_MAX` (0.9: a step response overshoots
by exp(−πζ/√(1−ζ²)) ≤ 0.15 % at ζ = 0.9, so heavier damping shows no visible oscillation); real
eigenvalues and such heavily damped pairs (the creep-damped wheelset lateral/yaw relaxations at
σ ≈ −300 to −900 1/s) are listed as *non-oscillatory* with τ and never get a mode name.

Participation: the modal kinetic energy ½ |λ|² φᴴ M φ split over the joints, e_j = m_j |φ_j|² / Σ m |φ|²
(M = diag(m_j): all bodies hang from the world, checked in :func:`_mass_diagonal`), summed over body-DOF
groups. Each named rigid-body mode (:data:`NAMED_MODES`: carbody surge, bounce, pitch, lower and upper
sway, yaw; bogie lateral, bounce, roll, pitch, yaw, each in-phase and anti-phase between the front and
rear bogie; wheelset lateral and yaw) is assigned at most once, to the oscillatory mode with the largest
energy share in its motion, provided that share is a majority (> 0.5); every other mode is labelled by
its largest body-DOF participations (e.g. "bogie 1 lateral + yaw") with their percentages. A name no
mode earns is reported with the best share found (:attr:`ModalTable.unassigned`).

The linear critical (hunting) speed is the lowest speed at which any eigenvalue of the linearization
has a non-negative real part (:func:`critical_speed`), located on a fine speed grid and bisected;
:func:`least_stable` names the responsible mode.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from cabsim.errors import SimulationError
from cabsim.vehicle import creep

#: reference bands [Hz] of 10-DOF vertical models with published Bo'Bo' parameter sets (Eurostar power car,
#: China Star power car: Zhai, Wang, Cai, VSD 47(11) 2009; Manchester benchmark coach: Iwnicki, VSD 30(3-4)
#: 1998), by base name (qualifier after the comma dropped)
BANDS = {
    "carbody bounce": (1.1, 1.4),
    "carbody pitch": (1.2, 2.1),
    "bogie bounce": (7.0, 12.0),
    "bogie pitch": (7.0, 12.0),
    "carbody lower sway": (0.8, 1.5),
    "carbody upper sway": (1.5, 2.5),
    "carbody yaw": (1.0, 2.0),
}

#: damping ratio at and above which a complex pair counts as non-oscillatory [-]
ZETA_OSCILLATORY_MAX = 0.9
#: energy share of its motion a mode must exceed to carry a rigid-body mode name [-]
NAME_MIN_SHARE = 0.5

_DOF_WORDS = {"x": "surge", "y": "lateral", "z": "bounce", "roll": "roll", "pitch": "pitch", "yaw": "yaw",
              "spin": "spin"}
_BOGIE_DOFS = ("y", "z", "roll", "pitch", "yaw")
_H = float(np.sqrt(0.5))

Coordinate = tuple[tuple[str, float], ...]


def _named_modes() -> dict[str, tuple[tuple[Coordinate, ...], str | None]]:
    """Name → (mass-normalized coordinates spanning its motion, qualifier the mode must have, or None).

    A coordinate is a unit vector c over joints in mass-weighted space u_j = √m_j φ_j; the mode's share
    of a named motion is Σ_c |cᵀu|² / |u|². Single joints are unit vectors; a bogie pair motion uses
    the in-phase (u₁ + u₂)/√2 or anti-phase (u₁ − u₂)/√2 coordinate (the two bogies have equal mass and
    inertia, so these split the pair's kinetic energy exactly).
    """
    named: dict[str, tuple[tuple[Coordinate, ...], str | None]] = {
        "carbody surge (traction links)": (((("carbody_x", 1.0),),), None),
        "carbody bounce": (((("carbody_z", 1.0),),), None),
        "carbody pitch": (((("carbody_pitch", 1.0),),), None),
        "carbody yaw": (((("carbody_yaw", 1.0),),), None),
        "carbody lower sway": (((("carbody_y", 1.0),), (("carbody_roll", 1.0),)), "lower"),
        "carbody upper sway": (((("carbody_y", 1.0),), (("carbody_roll", 1.0),)), "upper"),
    }
    for dof in _BOGIE_DOFS:
        b1, b2 = f"bogie_1_{dof}", f"bogie_2_{dof}"
        named[f"bogie {_DOF_WORDS[dof]}, in-phase"] = ((((b1, _H), (b2, _H)),), None)
        named[f"bogie {_DOF_WORDS[dof]}, anti-phase"] = ((((b1, _H), (b2, -_H)),), None)
    named["wheelset lateral"] = (tuple(((f"wheelset_{i}_y", 1.0),) for i in range(1, 5)), None)
    named["wheelset yaw"] = (tuple(((f"wheelset_{i}_yaw", 1.0),) for i in range(1, 5)), None)
    return named


#: the named rigid-body modes: name → (coordinates of its motion, required qualifier)
NAMED_MODES = _named_modes()


def named_share(names: list[str], vec: np.ndarray, mass: np.ndarray, name: str) -> float:
    """Kinetic-energy share [-] of mode shape ``vec`` in the motion of :data:`NAMED_MODES` ``name``."""
    u = np.sqrt(mass) * vec
    total = float(np.vdot(u, u).real)
    coords, _ = NAMED_MODES[name]
    return sum(abs(sum(c * u[names.index(j)] for j, c in coord)) ** 2 for coord in coords) / total


class ModalTable(list):
    """The rows of :func:`modal_table`: a plain list of :class:`ModeRow`, plus ``unassigned``.

    ``unassigned`` maps each named mode no oscillatory mode earned to (best share [-], that row's
    motion, its frequency [Hz], whether it is oscillatory).
    """

    unassigned: dict[str, tuple[float, str, float, bool]]

    def __init__(self, rows=(), unassigned=None):
        super().__init__(rows)
        self.unassigned = dict(unassigned or {})


@dataclass(frozen=True)
class ModeRow:
    """One row of the modal table: a complex conjugate pair or one real eigenvalue.

    Attributes
    ----------
    frequency : [Hz] damped frequency |Im λ| / 2π (0 for a real eigenvalue)
    damping_ratio : [-] ζ = −Re λ / |λ| (1 for a stable real eigenvalue, −1 for a growing one)
    motion : str, the rigid-body mode name (see :data:`NAMED_MODES`), the largest body-DOF
        participations ("bogie 1 lateral + yaw") for unnamed oscillatory modes, or "non-oscillatory"
    dominant_joint : str, joint with the largest kinetic-energy share
    energy_share : [-] that joint's share
    band : reference band [Hz] (:data:`BANDS`) for a named mode, else None
    oscillatory : bool, complex pair with ζ < ZETA_OSCILLATORY_MAX
    name : str or None, the rigid-body mode name when assigned
    group_share : [-] energy share of the named mode's DOF group, or of the groups in ``participation``
    participation : str, largest body-DOF energy shares in percent ("bogie 1 lateral 54% + yaw 21%")
    eigenvalues : int, eigenvalues this row stands for (2 for a pair, 1 for a real one)
    growth_rate : [1/s] σ = Re λ
    time_constant : [s] 1/|σ| (inf for σ = 0)
    """

    frequency: float
    damping_ratio: float
    motion: str
    dominant_joint: str
    energy_share: float
    band: tuple[float, float] | None
    oscillatory: bool = True
    name: str | None = None
    group_share: float = 0.0
    participation: str = ""
    eigenvalues: int = 2
    growth_rate: float = 0.0
    time_constant: float = float("inf")

    @property
    def in_band(self) -> bool | None:
        """Whether the frequency lies in the reference band (None without a band)."""
        if self.band is None:
            return None
        return self.band[0] <= self.frequency <= self.band[1]


def transition_matrix(twin, speed: float, eps: float = 1e-6) -> np.ndarray:
    """Discrete one-step state transition A_d (2 nv × 2 nv) at static equilibrium and ``speed`` [m/s]."""
    m = twin.model
    d = twin.home_data()
    d.ctrl[:] = 0.0
    d.userdata[creep.input_addresses(m)["speed"]] = speed
    creep.require_installed()
    nx = 2 * m.nv + m.na
    a = np.zeros((nx, nx))
    mujoco.mjd_transitionFD(m, d, eps, True, a, None, None, None)
    return a


def _mass_diagonal(twin) -> np.ndarray:
    """Diagonal of the joint-space mass matrix [kg, kg m²]; the model's M must be diagonal."""
    m = twin.model
    d = twin.home_data()
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    diag = np.diag(full).copy()
    if np.abs(full - np.diag(diag)).max() > 1e-9 * diag.max():
        raise SimulationError(
            "modes: the mass matrix is not diagonal; participation needs φᴴ M φ", element="mass matrix"
        )
    return diag


def energy_shares(vec: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """Kinetic-energy share per joint e_j = m_j |φ_j|² / Σ_k m_k |φ_k|² [-] of mode shape ``vec``."""
    energy = mass * np.abs(vec) ** 2
    return energy / energy.sum()


def _body_and_dof(joint: str) -> tuple[str, str]:
    body, dof = joint.rsplit("_", 1)
    return body.replace("_", " "), dof


def describe(names: list[str], share: np.ndarray) -> tuple[str, str, float]:
    """Largest body-DOF participations of a mode: (label, label with percentages, their total share).

    The joints are taken in decreasing share until they cover 70 % of the energy (at most 3). When the
    largest single joint has under 40 % (energy spread over identical bodies, e.g. the four wheelsets
    on the Hertz contact), the shares are first summed over bodies of one kind ("wheelsets bounce").
    """
    items: dict[str, float] = {}
    if share.max() < 0.4:
        for j, joint in enumerate(names):
            body, dof = _body_and_dof(joint)
            kind = body.split()[0]
            key = kind if kind == "carbody" else f"{kind}s"
            items[f"{key}|{dof}"] = items.get(f"{key}|{dof}", 0.0) + float(share[j])
    else:
        for j, joint in enumerate(names):
            body, dof = _body_and_dof(joint)
            items[f"{body}|{dof}"] = float(share[j])
    ranked = sorted(items.items(), key=lambda kv: -kv[1])
    chosen, total = [], 0.0
    for key, s in ranked[:3]:
        chosen.append((key, s))
        total += s
        if total >= 0.7:
            break
    plain, pct = [], []
    last_body = None
    for key, s in chosen:
        body, dof = key.split("|")
        word = _DOF_WORDS[dof]
        lead = word if body == last_body else f"{body} {word}"
        plain.append(lead)
        pct.append(f"{lead} {100 * s:.0f}%")
        last_body = body
    return " + ".join(plain), " + ".join(pct), total


def _sway_qualifier(names: list[str], vec: np.ndarray) -> str:
    """Carbody sway type from the roll centre height above the CG, p = y/φ (u_y(p) = y − p φ = 0).

    "lower" sway rolls about a centre below the CG (p < 0), "upper" sway about one above it.
    """
    y, roll = vec[names.index("carbody_y")], vec[names.index("carbody_roll")]
    return "lower" if np.real(y * np.conj(roll)) < 0 else "upper"


def _classify(twin, vec: np.ndarray, mass: np.ndarray) -> tuple[str, str, float]:
    """(participation label, dominant joint, its energy share) of one mode shape (no name assigned)."""
    share = energy_shares(vec, mass)
    j = int(np.argmax(share))
    label, _, _ = describe(twin.joint_names, share)
    return label, twin.joint_names[j], float(share[j])


def reduced_transition(twin, speed: float) -> tuple[np.ndarray, np.ndarray]:
    """A_d without the rows and columns of the spin angles, and the state indices it keeps."""
    keep = np.setdiff1d(np.arange(2 * twin.model.nv + twin.model.na), twin.spin_dofs)
    return transition_matrix(twin, speed)[np.ix_(keep, keep)], keep


def eigen(twin, speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eigenvalues μ of A_d without the spin angles, λ = ln(μ)/h [1/s], mode shapes (nv × n, positions).

    Module docstring: the spin positions of a shape are its spin velocities over λ.
    """
    nv = twin.model.nv
    spin = twin.spin_dofs
    a, keep = reduced_transition(twin, speed)
    mu, vecs = np.linalg.eig(a)
    lam = np.log(mu.astype(complex)) / twin.dt
    full = np.zeros((2 * nv + twin.model.na, mu.size), dtype=complex)
    full[keep] = vecs
    with np.errstate(divide="ignore", invalid="ignore"):
        full[spin] = np.where(lam != 0, full[nv + spin] / lam, 0.0)
    return mu, lam, full[:nv, :]


def modal_table(twin, speed: float) -> ModalTable:
    """All modes of the twin at ``speed`` [m/s]: oscillatory rows by frequency, then non-oscillatory ones.

    The rows account for every eigenvalue: Σ row.eigenvalues = 2 n_v − n_spin (checked; SimulationError
    if not).
    """
    names = twin.joint_names
    mu, lam, shapes = eigen(twin, speed)
    mass = _mass_diagonal(twin)
    upper = np.flatnonzero(mu.imag > 0)
    real = np.flatnonzero(mu.imag == 0)
    if np.count_nonzero(mu.imag < 0) != upper.size or 2 * upper.size + real.size != mu.size:
        raise SimulationError("modes: eigenvalues of A_d do not pair into conjugates", element="A_d")
    raw = []
    for k in np.concatenate([upper, real]):
        vec = shapes[:, k]
        share = energy_shares(vec, mass)
        sigma = float(lam[k].real)
        omega = float(abs(lam[k].imag)) if mu[k].imag != 0 else 0.0  # μ < 0 real: no pair, no frequency
        mag = float(np.hypot(sigma, omega))
        zeta = -sigma / mag if mag > 0 else 1.0
        osc = omega > 0 and zeta < ZETA_OSCILLATORY_MAX
        raw.append((k, vec, share, sigma, omega, zeta, osc))
    # assign each named rigid-body mode once: largest group share first, one name per mode
    candidates = []
    for name, (_, qual) in NAMED_MODES.items():
        for r, (_, vec, _share, *_rest, osc) in enumerate(raw):
            s = named_share(names, vec, mass, name)
            # strict majority: a mode localized on one bogie has exactly 50 % in-phase and 50 % anti-phase
            if osc and s > NAME_MIN_SHARE + 1e-9 and (qual is None or _sway_qualifier(names, vec) == qual):
                candidates.append((s, name, r))
    assigned: dict[int, tuple[str, float]] = {}
    taken: set[str] = set()
    for s, name, r in sorted(candidates, key=lambda c: -c[0]):
        if name not in taken and r not in assigned:
            assigned[r] = (name, s)
            taken.add(name)
    rows = []
    for r, (_, _, share, sigma, omega, zeta, osc) in enumerate(raw):
        j = int(np.argmax(share))
        label, pct, total = describe(names, share)
        name, group_share = assigned.get(r, (None, total))
        motion = name if name is not None else (label if osc else "non-oscillatory")
        rows.append(
            ModeRow(
                frequency=omega / (2 * np.pi),
                damping_ratio=float(zeta),
                motion=motion,
                dominant_joint=names[j],
                energy_share=float(share[j]),
                band=BANDS.get(name.split(",")[0]) if name else None,
                oscillatory=bool(osc),
                name=name,
                group_share=float(group_share),
                participation=pct,
                eigenvalues=2 if omega > 0 else 1,
                growth_rate=sigma,
                time_constant=1.0 / abs(sigma) if sigma != 0 else float("inf"),
            )
        )
    count = sum(r.eigenvalues for r in rows)
    if count != mu.size:
        raise SimulationError(f"modes: {count} eigenvalues listed of {mu.size}", element="A_d")
    unassigned = {}
    for name in NAMED_MODES:
        if name not in taken:
            best = max(range(len(raw)), key=lambda r: named_share(names, raw[r][1], mass, name))
            rb = rows[best]
            unassigned[name] = (
                named_share(names, raw[best][1], mass, name),
                rb.motion,
                rb.frequency,
                rb.oscillatory,
            )
    osc_rows = sorted((r for r in rows if r.oscillatory), key=lambda r: r.frequency)
    slow = sorted((r for r in rows if not r.oscillatory), key=lambda r: -r.time_constant)
    return ModalTable(osc_rows + slow, unassigned)


def format_table(rows: list[ModeRow], speed: float | None = None) -> str:
    """Plain-text table of modes (for ``cabsim modes``): oscillatory, then non-oscillatory, with counts."""
    head = f"Modes of the EP09 twin{'' if speed is None else f' at {speed * 3.6:.0f} km/h'}"
    osc = [r for r in rows if r.oscillatory]
    slow = [r for r in rows if not r.oscillatory]
    n_osc, n_slow = sum(r.eigenvalues for r in osc), sum(r.eigenvalues for r in slow)
    lines = [
        head,
        f"{n_osc + n_slow} eigenvalues (2 x {(n_osc + n_slow) // 2} DOF): {len(osc)} oscillatory pairs "
        f"({n_osc}) + {len(slow)} non-oscillatory rows ({n_slow}: real, or complex with "
        f"zeta >= {ZETA_OSCILLATORY_MAX}); none left out",
        "",
        "Oscillatory modes. A name goes once, to the mode with the largest kinetic-energy share of that",
        "motion (> 50 %); others are labelled by their largest body-DOF shares. share = energy share of",
        "the named motion, or of the body-DOFs in the label.",
        f"{'f [Hz]':>8} {'zeta':>6}  {'motion':<34} {'share':>5}  {'band [Hz]':<12} "
        "participation (kinetic energy)",
    ]
    for r in osc:
        band = "" if r.band is None else f"{r.band[0]:.1f}-{r.band[1]:.1f} {'in' if r.in_band else 'OUT'}"
        lines.append(
            f"{r.frequency:8.3f} {r.damping_ratio:6.3f}  {r.motion:<34} {100 * r.group_share:4.0f}%  "
            f"{band:<12} {r.participation}"
        )
    lines += [
        "",
        "Non-oscillatory (real or heavily damped eigenvalues; tau = 1/|sigma|)",
        f"{'sigma [1/s]':>11} {'tau [ms]':>9} {'n lam':>5} {'f_d [Hz]':>8} {'zeta':>6}  "
        "participation (kinetic energy)",
    ]
    for r in slow:
        lines.append(
            f"{r.growth_rate:11.2f} {1e3 * r.time_constant:9.3f} {r.eigenvalues:5d} {r.frequency:8.3f} "
            f"{r.damping_ratio:6.3f}  {r.participation}"
        )
    unassigned = getattr(rows, "unassigned", {})
    if unassigned:
        lines += ["", f"Not named (no oscillatory mode has a share > {NAME_MIN_SHARE:.0%} of the motion):"]
        for name, (share, motion, freq, osc) in unassigned.items():
            where = f"{freq:.3f} Hz, {motion}" if osc else "non-oscillatory"
            lines.append(f"  {name}: best {share:.0%} ({where})")
    return "\n".join(lines)


def lateral_min_damping(twin, speed: float) -> float:
    """Smallest damping ratio among wheelset/bogie lateral and yaw modes at ``speed`` [m/s]."""
    rows = modal_table(twin, speed)
    lat = [
        r.damping_ratio
        for r in rows
        if r.dominant_joint.startswith(("wheelset", "bogie")) and r.dominant_joint.endswith(("_y", "_yaw"))
    ]
    return min(lat) if lat else float("inf")


@dataclass(frozen=True)
class Stability:
    """Least stable eigenvalue at one speed.

    Attributes
    ----------
    speed : [m/s]
    growth_rate : [1/s] max Re λ over all eigenvalues (λ = ln μ / h); > 0 means unstable
    frequency : [Hz] of that eigenvalue
    damping_ratio : [-] of that eigenvalue
    motion, dominant_joint : str, classification as in :func:`modal_table`
    """

    speed: float
    growth_rate: float
    frequency: float
    damping_ratio: float
    motion: str
    dominant_joint: str


def least_stable(twin, speed: float) -> Stability:
    """Return the eigenvalue with the largest real part at ``speed`` [m/s] (all modes, not only lateral)."""
    _, lam, shapes = eigen(twin, speed)
    k = int(np.argmax(lam.real))
    label, joint, _ = _classify(twin, shapes[:, k], _mass_diagonal(twin))
    mag = abs(lam[k])
    return Stability(
        float(speed),
        float(lam[k].real),
        float(abs(lam[k].imag) / (2 * np.pi)),
        float(-lam[k].real / mag) if mag > 0 else 0.0,
        label,
        joint,
    )


def critical_speed(
    twin, v_low: float = 20.0, v_high: float = 120.0, tol: float = 0.25, step: float = 2.5
) -> float:
    """Linear critical (hunting) speed [m/s]: the lowest v with an eigenvalue of Re λ ≥ 0 (inf if none).

    The definition is the classical one (Wickens; Knothe & Stichel ch. 7): the speed where the first
    eigenvalue of the linearized vehicle crosses into the right half-plane, whichever mode it belongs
    to, so a mode that becomes less damped than the wheelset modes (e.g. bogie lateral at high
    conicity) is not missed. The growth rate max Re λ is evaluated on a grid of ``step`` [m/s] from
    ``v_low`` to ``v_high`` (fine enough for the narrow instability windows of marginal bogie modes
    whose damping dips below zero and recovers: conicity 0.3 with C_ij × 0.85 is unstable only
    between ≈ 300 and 380 km/h), then the first sign change is bisected to ``tol`` [m/s]. Use
    :func:`least_stable` for the responsible mode.
    """
    n = max(2, int(np.ceil((v_high - v_low) / step)) + 1)
    grid = np.linspace(v_low, v_high, n)
    for i, v in enumerate(grid):  # noqa: B007 (i is used after the loop)
        if least_stable(twin, v).growth_rate >= 0.0:
            break
    else:
        return float("inf")
    if i == 0:
        return float(v_low)
    lo, hi = grid[i - 1], grid[i]
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if least_stable(twin, mid).growth_rate >= 0.0:
            hi = mid
        else:
            lo = mid
    return float(0.5 * (lo + hi))
