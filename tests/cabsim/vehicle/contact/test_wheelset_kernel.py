"""The compiled per-wheel contact kernel (geometry tables + Hertz split + FASTSIM) against ContactPair.solve.

Reference: :meth:`ContactPair.solve` at the Manchester A-2.2 states (S1002 / UIC60 1:40, r0 = 460 mm,
10 kN per wheel, μ = 0.3, yaw 2.4 mrad per mm of shift, CONTACT's rolling rates), both on the same 30 × 30
FASTSIM grid. The kernel's vertical split carries Q with the normal forces only and returns the creep
forces' vertical part separately (``f_up``); in the twin the wheelset settles where the contact's total
vertical force is the load, so the comparison iterates Q_n = Q − f_up (what ContactPair does with its τ
fixed point). Tolerances (measured maxima in brackets):

* per wheel, the normal force sum within 1.5 % (0.35 %);
* tangential forces F_x and F_s within 0.05 μN of ContactPair's (0.045 μN at 5 mm, where the flange-root
  point of the table sits 0.1 mm of shift from ContactPair's yawed geometry; ≤ 0.02 μN elsewhere).

Without yaw (the geometry of the table itself) the agreement is tighter: 0.03 μN, normal force 1 %.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cabsim.vehicle.contact import S1002_WHEEL, UIC60_RAIL, ContactPair, rolling_radius_difference
from cabsim.vehicle.contact.fastsim import fastsim
from cabsim.vehicle.contact.figure import read_reference
from cabsim.vehicle.contact.tables import FIELDS, NO_CONTACT, pack, wheel_table
from cabsim.vehicle.contact.wheelset_kernel import (
    RAIL_TOLERANCE,
    interpolate_row,
    inward_force,
    rail_shift,
    row_position,
    split_normal,
    wheel_forces_dict,
)
from cabsim.vehicle.kalker import creepage_coefficients

REFERENCE = Path(__file__).with_name("mbench_a22_reference.csv")
ROWS = {row["y_mm"]: row for row in read_reference(REFERENCE)}
MU, LOAD, SPEED, GRID = 0.3, 10e3, 2.0, 30
CASES = (0.0, 1.0, 3.0, 5.0, 6.0, 7.0, 8.0, 10.0)  # [mm]


@pytest.fixture(scope="module")
def pair() -> ContactPair:
    return ContactPair.from_profiles(wheel=S1002_WHEEL, rail=UIC60_RAIL, gauge=1.435,
                                     flange_back_spacing=1.360, nominal_radius=0.460)


@pytest.fixture(scope="module")
def table(pair: ContactPair):
    return wheel_table(pair)


def kernel_wheel(flat, shift, rate, slip_out, yaw_out, side):
    """Kernel forces with the vertical load carried by normal and tangential forces together."""
    load = LOAD
    for _ in range(30):
        out = wheel_forces_dict(flat, shift, load, SPEED, rate, 0.0, slip_out, yaw_out, side, MU, GRID, GRID)
        load = LOAD - out["f_up"]
    return out


@pytest.mark.parametrize("yawed", (False, True))
@pytest.mark.parametrize("y_mm", CASES)
def test_kernel_agrees_with_contact_pair(pair: ContactPair, table, y_mm: float, yawed: bool) -> None:
    row = ROWS[y_mm]
    shift = y_mm * 1e-3
    psi = row["yaw_mrad"] * 1e-3 if yawed else 0.0
    rate = row["omega"]
    sol = pair.solve(lateral=shift, yaw=psi, vertical_load=LOAD, speed=SPEED, rolling_rate=rate, friction=MU)
    flat = pack(table)
    # right wheel: its own frame is ContactPair's; left wheel: the mirror (shift −d, lateral sign flipped)
    # ContactPair's lateral slip of the yawed wheelset is −v ψ towards the right rail
    wheels = (("right", sol.right, kernel_wheel(flat, shift, rate, -SPEED * psi, psi, -1.0), 1.0),
              ("left", sol.left, kernel_wheel(flat, -shift, rate, SPEED * psi, -psi, 1.0), -1.0))
    tol = 0.05 if yawed else 0.03
    for name, points, out, lateral_sign in wheels:
        normal = sum(p.normal for p in points)
        assert out["n_tread"] + out["n_flange"] == pytest.approx(normal, rel=0.015 if yawed else 0.01), name
        bound = MU * normal
        fx = sum(p.longitudinal for p in points)
        fs = lateral_sign * sum(p.lateral for p in points)
        assert abs(out["fx"] - fx) <= tol * bound, (name, out["fx"], fx)
        assert abs(out["fs_tread"] + out["fs_flange"] - fs) <= tol * bound, (name, out, fs)
        assert out["ratio_max"] <= 1.0 + 1e-9


def test_table_reproduces_rigid_geometry(pair: ContactPair, table) -> None:
    """Rolling-radius difference from the table's tread/flange points equals the conicity module's."""
    shifts = np.array([-0.006, -0.003, 0.0, 0.002, 0.004, 0.008])
    flat = pack(table)

    def rigid_radius(d: float) -> float:
        row = interpolate_row(flat, d)
        gaps = (row[0], row[len(FIELDS)])
        point = int(np.argmin(gaps))
        return row[point * len(FIELDS) + 1]

    ours = np.array([rigid_radius(d) - rigid_radius(-d) for d in shifts])
    ref = rolling_radius_difference(pair, shifts)
    # the table's grid (0.1 mm) against the exact shifts: within 2 µm of radius difference
    np.testing.assert_allclose(ours, ref, atol=2e-6)
    # the rigid contact point has zero gap; a missing point is marked NO_CONTACT
    gaps = table.points[:, :, 0]
    assert np.all(gaps.min(axis=1) <= 1e-9)
    assert np.all((gaps >= 0.0) & (gaps <= NO_CONTACT))
    # flange contact from 5-6 mm of shift (A-2.2 with yaw: 5 mm flange root, 6.5 mm flank)
    flange_rigid = table.shifts[gaps[:, 1] <= 1e-9]
    assert 0.004 <= flange_rigid.min() <= 0.0065


def test_normal_split_carries_the_load(table) -> None:
    """Σ N_i cos γ_i = Q at every shift, including the two-point contacts near the flange."""
    flat = pack(table)
    for d in np.linspace(-0.012, 0.012, 97):
        n0, n1 = split_normal(flat, *row_position(flat, d), 1e5)
        row = interpolate_row(flat, d)
        carried = n0 * np.cos(row[2]) + n1 * np.cos(row[len(FIELDS) + 2])
        assert carried == pytest.approx(1e5, rel=1e-9)


def test_coarse_fastsim_grid_error() -> None:
    """The hot path's 6 × 6 FASTSIM grid against a 60 × 60 grid over creepage and spin: ≤ 0.15 μN.

    Measured maximum 0.139 μN (saturated spin-dominated cases; 8 × 8: 0.105, 10 × 10: 0.084); in the
    linear range (|ξ|, |η| ≤ 1e-4, small spin) ≤ 0.02 μN.
    """
    g, nu, mu, normal = 82e9, 0.28, 0.3, 1e5
    a, b = 0.0134, 0.0083
    c11, c22, c23 = creepage_coefficients(a, b, nu)
    worst = 0.0
    linear = 0.0
    for xi in (-3e-2, -1e-3, -1e-4, -1e-5, 1e-5, 1e-4, 1e-3, 3e-2):
        for eta in (0.0, 3e-4, -2e-3, 1e-2):
            for phi in (0.0, 0.05, -1.0):
                coarse = np.array(fastsim(a, b, xi, eta, phi, c11, c22, c23, g, mu, normal, 6, 6))
                fine = np.array(fastsim(a, b, xi, eta, phi, c11, c22, c23, g, mu, normal, 60, 60))
                err = np.abs(coarse - fine).max() / (mu * normal)
                worst = max(worst, err)
                if abs(xi) <= 1e-4 and abs(eta) <= 3e-4 and abs(phi) <= 0.05:
                    linear = max(linear, err)
    assert worst <= 0.15
    assert linear <= 0.02
    assert worst > 0.05  # the coarse grid is coarse: the check would see a grid change


def test_forces_bounded_by_friction(table) -> None:
    """|F| ≤ μ N at each point for large creepages; the ratio slot reports it."""
    flat = pack(table)
    rng = np.random.default_rng(7)
    for _ in range(200):
        d = rng.uniform(-0.012, 0.012)
        mu = rng.uniform(0.05, 0.4)
        out = wheel_forces_dict(flat, d, rng.uniform(1e3, 2e5), 30.0, 30.0 / 0.46 * rng.uniform(0.9, 1.1),
                                rng.normal(0, 0.05), rng.normal(0, 3.0), rng.normal(0, 0.02),
                                float(rng.choice((-1.0, 1.0))), mu, 6, 6)
        for p in ("tread", "flange"):
            f = np.hypot(out[f"fx_{p}"], out[f"fs_{p}"])
            assert f <= mu * out[f"n_{p}"] * (1.0 + 1e-9) + 1e-9
        assert out["ratio_max"] <= 1.0 + 1e-9


def test_wheelset_forces_mirror_and_restore() -> None:
    """Both wheels together: no net force centred, a restoring force and steering moment off centre,
    odd in the shift (mirror symmetry of the wheelset)."""
    from cabsim.vehicle.contact.wheelset import WHEEL_SLOTS, contact_numeric, wheelset_contact

    numeric = contact_numeric(0.625, 3e7)
    wheels = np.zeros((2, WHEEL_SLOTS))

    def forces(y: float) -> np.ndarray:
        return np.array(wheelset_contact(numeric, 0.625, 0.75, 10.0, y, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 30.0,
                                         0.0, 0.0, 1e5, 1e5, 0.35, 0.35, 0.0, 0.0, wheels))

    centred = forces(0.0)
    assert np.abs(centred[[0, 2, 3]]).max() < 1e-6 * 1e5
    for y in (0.002, 0.005, 0.008):
        right, left = forces(y), forces(-y)
        np.testing.assert_allclose(right[[0, 2, 3]], -left[[0, 2, 3]], rtol=1e-9, atol=1e-6)
        assert right[0] < 0.0  # F_y: back towards the centre (the left wheel's contact angle grows)
        assert right[3] < 0.0  # M_yaw: the left wheel on the larger radius is pushed forward, steering right


def test_rail_deflection_solves_the_spring_balance(table) -> None:
    """d_e = d − G(d_e)/k_r to RAIL_TOLERANCE on h, and the root a bisection on [d − 3 Q/k_r, d] to 1e-13 m
    finds within that tolerance (h' ≥ 1 where G does not decrease: |Δd_e| ≤ |h|), at shifts up to 6.5 mm
    (tread and flange-root contacts, the flange flank's first touch). Beyond, on the near-vertical flank,
    the regula falsi's RAIL_STEPS may run out first (the kernel's known limit): residuals there are
    reported, not bounded."""
    flat = pack(table)
    k_r = 3e7  # [N/m] the twin's lateral rail stiffness
    rng = np.random.default_rng(3)
    flanged = 0
    for _ in range(300):
        d, load = rng.uniform(-0.012, 0.0065), rng.uniform(2e4, 2e5)
        d_e = rail_shift(flat, d, load, k_r)

        def h(x, d=d, load=load):
            return x - d + inward_force(flat, x, load) / k_r

        assert abs(h(d_e)) <= RAIL_TOLERANCE
        lo, hi = d - 3.0 * load / k_r, d
        assert h(lo) < 0.0 <= h(hi)
        while hi - lo > 1e-13:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if h(mid) < 0.0 else (lo, mid)
        assert d_e == pytest.approx(0.5 * (lo + hi), abs=RAIL_TOLERANCE)
        flanged += split_normal(flat, *row_position(flat, d_e), load)[1] > 0.0
    assert flanged > 10  # flange (two-point) contacts are among the solved states
