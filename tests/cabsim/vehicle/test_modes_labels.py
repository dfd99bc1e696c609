"""Modal table bookkeeping: every eigenvalue accounted for, real poles never named, each name used once.

Checked twice: on a synthetic, uncoupled 48-DOF system whose eigenvalues are known in closed form
(λ = −ζω ± iω√(1−ζ²), or the two real roots of an overdamped oscillator), fed through the same table
code in place of the twin's ``mjd_transitionFD`` matrix, and on the EP09 twin itself at 80 and 160 km/h
(the QA case: 80 km/h had near-real creep poles labelled "hunting" and three "carbody upper sway").
"""

from collections import Counter

import numpy as np
import pytest
from scipy.linalg import expm

from cabsim.vehicle import modes

SPEEDS = (80 / 3.6, 160 / 3.6)


@pytest.fixture(scope="module", params=SPEEDS, ids=["80kmh", "160kmh"])
def case(request, twin):
    speed = request.param
    _, lam, shapes = modes.eigen(twin, speed)
    return speed, modes.modal_table(twin, speed), lam, shapes


def _row_eigenvalues(rows):
    out = []
    for r in rows:
        w = 2 * np.pi * r.frequency
        out += (
            [complex(r.growth_rate, w), complex(r.growth_rate, -w)]
            if r.eigenvalues == 2
            else [complex(r.growth_rate, 0.0)]
        )
    return np.array(out)


def _match(rows, lam):
    """Index of the eigenvalue each row stands for (closest λ with Im ≥ 0)."""
    return [int(np.argmin(np.abs(lam - complex(r.growth_rate, 2 * np.pi * r.frequency)))) for r in rows]


def test_every_eigenvalue_is_in_the_table(case, twin):
    _, rows, lam, _ = case
    # 2 n_v less the four cyclic spin angles (modes module docstring)
    assert sum(r.eigenvalues for r in rows) == 2 * twin.model.nv - 4 == 112
    # the rows give back the eigenvalues of A_d themselves (as a multiset), not only their number
    got = np.sort_complex(np.round(_row_eigenvalues(rows), 6))
    want = np.sort_complex(np.round(lam, 6))
    assert np.abs(got - want).max() < 1e-5 * np.abs(want).max()
    text = modes.format_table(rows)
    assert "112 eigenvalues" in text and "none left out" in text


def test_real_and_heavily_damped_poles_get_no_mode_name(case):
    speed, rows, _, _ = case
    for r in rows:
        real = r.eigenvalues == 1 or r.damping_ratio >= modes.ZETA_OSCILLATORY_MAX
        assert r.oscillatory is not real, r
        if real:
            assert r.motion == "non-oscillatory" and r.name is None and r.band is None
            assert r.time_constant == pytest.approx(1 / abs(r.growth_rate), rel=1e-12)
    # no "0.001 Hz, ζ = 1.000" mode in the oscillatory part any more
    assert min(r.frequency for r in rows if r.oscillatory) > 0.5
    slow = [r for r in rows if not r.oscillatory]
    # creep relaxations, τ ≈ 1-3 ms, but for the speed control's slow longitudinal loop (0.1 Hz, ζ = 1)
    assert slow and all(r.growth_rate < -100.0 or r.dominant_joint.endswith(("_x", "_spin")) for r in slow)
    assert all(r.growth_rate < 0.0 for r in slow)
    if speed < 25.0:  # 80 km/h: the wheelset yaw creep poles are real
        assert sum(r.eigenvalues for r in slow if r.frequency == 0.0) >= 4


def test_each_named_mode_assigned_once_to_its_most_dominated_mode(case, twin):
    _, rows, lam, shapes = case
    names = [r.name for r in rows if r.name is not None]
    assert len(names) == len(set(names)), Counter(names).most_common(3)
    assert set(names) <= set(modes.NAMED_MODES)
    mass = np.diag(_mass_matrix(twin))
    osc = [r for r in rows if r.oscillatory]
    vecs = [shapes[:, k] for k in _match(osc, lam)]
    for r, v in zip(osc, vecs, strict=True):
        if r.name is None:
            assert r.motion not in modes.NAMED_MODES
            continue
        # the share is the independent mass-weighted projection, a majority, and no mode has more
        share = _share_by_hand(twin.joint_names, v, mass, r.name)
        assert share == pytest.approx(r.group_share, abs=1e-9) and share > 0.5
        # (lower / upper sway compete only among modes rolling about a centre below / above the CG)
        kind = _sway_kind(twin.joint_names, v)
        others = [
            _share_by_hand(twin.joint_names, w, mass, r.name)
            for w in vecs
            if "sway" not in r.name or _sway_kind(twin.joint_names, w) == kind
        ]
        assert share == pytest.approx(max(others), abs=1e-9)
    for required in (
        "carbody bounce",
        "carbody pitch",
        "carbody yaw",
        "carbody lower sway",
        "carbody upper sway",
        "bogie bounce, in-phase",
        "bogie bounce, anti-phase",
        "bogie pitch, in-phase",
        "bogie pitch, anti-phase",
        "wheelset lateral",
    ):
        assert required in names
    # a name no mode earns is reported, not silently dropped
    assert set(rows.unassigned) == set(modes.NAMED_MODES) - set(names)


def test_upper_sway_named_once_at_80_kmh(twin):
    """The QA case: 1.475, 1.619 and 1.675 Hz were all "carbody upper sway"."""
    rows = modes.modal_table(twin, 80 / 3.6)
    sway = [r for r in rows if r.name == "carbody upper sway"]
    assert len(sway) == 1 and sway[0].group_share > 0.9
    others = [r for r in rows if r.oscillatory and 1.55 < r.frequency < 1.7]
    assert len(others) == 2 and all(r.name is None and "carbody roll" in r.motion for r in others)


def _mass_matrix(twin):
    import mujoco

    m = twin.model
    d = twin.home_data()
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    return full


def _sway_kind(names, vec):
    """Roll centre above (+1) or below (−1) the CG: sign of y/φ, the height where u_y = y − p φ = 0."""
    return np.sign(np.real(vec[names.index("carbody_y")] * np.conj(vec[names.index("carbody_roll")])))


def _share_by_hand(names, vec, mass, name):
    """Energy share of a named motion, written out: Σ_c |c · √m φ|² / Σ m |φ|² (bogie pair ± 1/√2)."""
    e = mass * np.abs(vec) ** 2
    u = np.sqrt(mass) * vec
    idx = names.index
    if name.startswith("bogie "):
        word, phase = name[len("bogie ") :].split(", ")
        dof = {v: k for k, v in modes._DOF_WORDS.items()}[word]
        sign = 1.0 if phase == "in-phase" else -1.0
        return abs(u[idx(f"bogie_1_{dof}")] + sign * u[idx(f"bogie_2_{dof}")]) ** 2 / 2 / e.sum()
    joints = {
        "carbody surge (traction links)": ["carbody_x"],
        "carbody bounce": ["carbody_z"],
        "carbody pitch": ["carbody_pitch"],
        "carbody yaw": ["carbody_yaw"],
        "carbody lower sway": ["carbody_y", "carbody_roll"],
        "carbody upper sway": ["carbody_y", "carbody_roll"],
        "wheelset lateral": [f"wheelset_{i}_y" for i in range(1, 5)],
        "wheelset yaw": [f"wheelset_{i}_yaw" for i in range(1, 5)],
    }[name]
    return sum(e[idx(j)] for j in joints) / e.sum()


# ----------------------------------------------------------------------------- synthetic system
def _synthetic(twin, spec):
    """Uncoupled DOFs m ẍ + c ẋ + k x = 0; spec: joint → (f_n [Hz], ζ); the rest 20 Hz, ζ = 0.1."""
    n = twin.model.nv
    mass = np.linspace(1000.0, 2000.0, n)  # distinct masses: the shares are not all equal by accident
    wn = np.full(n, 2 * np.pi * 20.0)
    zeta = np.full(n, 0.1)
    for j, name in enumerate(twin.joint_names):
        # spread the unnamed rest over 20-35 Hz so no two DOFs share an eigenvalue
        wn[j] = 2 * np.pi * (20.0 + 0.5 * j)
        if name in spec:
            wn[j], zeta[j] = 2 * np.pi * spec[name][0], spec[name][1]
    a_c = np.block([[np.zeros((n, n)), np.eye(n)], [-np.diag(wn**2), -np.diag(2 * zeta * wn)]])
    return expm(a_c * twin.dt), mass


def test_synthetic_system_real_poles_and_unique_names(twin, monkeypatch):
    spec = {
        "carbody_z": (1.3, 0.15),
        "carbody_roll": (1.7, 2.0),  # overdamped: two real poles, must not be named "sway"
        "wheelset_1_y": (2.0, 1.0 + 1e-3),  # critically damped: a near-double real root
        "wheelset_2_y": (4.0, 0.3),
        "wheelset_3_y": (4.5, 0.3),  # a second pure wheelset lateral mode: the name is given once only
        "bogie_1_z": (7.5, 0.25),
    }
    a_d, mass = _synthetic(twin, spec)
    monkeypatch.setattr(modes, "transition_matrix", lambda tw, v: a_d)
    monkeypatch.setattr(modes, "_mass_diagonal", lambda tw: mass)
    rows = modes.modal_table(twin, 20.0)
    assert sum(r.eigenvalues for r in rows) == 112  # the spin angles' rows and columns left out
    # the overdamped roll DOF: real roots −ζω ± ω√(ζ²−1), time constants 1/|σ|, no oscillatory name
    w, z = 2 * np.pi * 1.7, 2.0
    roots = sorted([-z * w + w * np.sqrt(z * z - 1), -z * w - w * np.sqrt(z * z - 1)])
    roll = sorted(r.growth_rate for r in rows if r.dominant_joint == "carbody_roll")
    assert roll == pytest.approx(roots, rel=1e-9)
    for r in rows:
        if r.dominant_joint in ("carbody_roll", "wheelset_1_y"):
            assert not r.oscillatory and r.name is None and r.motion == "non-oscillatory"
    # damped oscillators: f = f_n √(1−ζ²), ζ exact
    bounce = next(r for r in rows if r.name == "carbody bounce")
    assert bounce.frequency == pytest.approx(1.3 * np.sqrt(1 - 0.15**2), rel=1e-9)
    assert bounce.damping_ratio == pytest.approx(0.15, rel=1e-9)
    # three pure, oscillatory wheelset lateral modes (wheelsets 2-4, share 1 each): the name goes to one
    # of them, the others are labelled by their participation
    lat = [
        r
        for r in rows
        if r.oscillatory and r.dominant_joint.startswith("wheelset") and r.dominant_joint.endswith("_y")
    ]
    assert len(lat) == 3 and [r.name for r in lat].count("wheelset lateral") == 1
    for other in (r for r in lat if r.name is None):
        k = other.dominant_joint.split("_")[1]
        assert other.motion == f"wheelset {k} lateral"
        assert other.participation == f"wheelset {k} lateral 100%" and other.group_share == pytest.approx(1.0)
    # a mode on one bogie only is 50 % in-phase, 50 % anti-phase: neither name, labelled "bogie 1"
    b1 = next(r for r in rows if r.dominant_joint == "bogie_1_z")
    assert b1.name is None and b1.motion == "bogie 1 bounce"
    names = [r.name for r in rows if r.name]
    assert len(names) == len(set(names))
