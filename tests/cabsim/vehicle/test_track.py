"""The lumped ballasted track under each wheel: one parameter set, stability, P2 resonance, impacts.

Jenkins et al., Railway Engineering Journal 3(1), 1974: at a dipped joint of total angle 2α the wheel
load rises to the P2 peak

    P2 = P0 + 2α V √(Mu/(Mu+Mt)) [1 − Ct π / (4 √(Kt (Mu+Mt)))] √(Kt Mu)

with the equivalent track mass Mt, stiffness Kt and damping Ct per wheel. They are derived here from the
model's own track parameter set (per rail, cabsim.track.ballasted.ZHAI_2004) by the static-deflection
(Rayleigh) reduction of the chain rail pad → sleeper → ballast → ballast mass → subgrade under a force
at the rail head: Kt = (1/k_p + 1/k_b + 1/k_sg)⁻¹ (the Hertz contact is rigid in the P2 motion), each
mass moves by its static deflection u_i relative to the rail head's (sleeper 1 − Kt/k_p, ballast
Kt/k_sg), so Mt = Σ m_i u_i² and Ct = Σ c_j (Kt/k_j)² (spring j deflects Kt/k_j of the total).
"""

import numpy as np
import pytest
from scipy.signal import butter, sosfiltfilt

import cabsim
from cabsim.halfcar.parameters import TrackParameters
from cabsim.paths import ROOT
from cabsim.track.ballasted import ZHAI_2004
from cabsim.vehicle import frequency_response, linear_vertical, synthetic_inputs
from cabsim.vehicle.parameters import EP09


def jenkins_equivalent(p=EP09) -> tuple[float, float, float]:
    """(Mt [kg], Kt [N/m], Ct [N s/m]) per wheel (module docstring)."""
    t = p.track
    kt = t.static_stiffness
    u_sleeper = kt * (1 / t.ballast_stiffness + 1 / t.subgrade_stiffness)
    u_ballast = kt / t.subgrade_stiffness
    mt = (t.rail_mass + t.sleeper_mass) * u_sleeper**2 + t.ballast_mass * u_ballast**2
    ct = sum(c * (kt / k) ** 2 for c, k in ((t.pad_damping, t.pad_stiffness),
                                            (t.ballast_damping, t.ballast_stiffness),
                                            (t.subgrade_damping, t.subgrade_stiffness)))  # fmt: skip
    return mt, kt, ct


def jenkins_p2_increment(two_alpha: float, speed: float, p=EP09) -> float:
    """P2 − P0 [N] of Jenkins et al. (1974) with the model's unsprung mass per wheel and track."""
    mt, kt, ct = jenkins_equivalent(p)
    mu = p.wheelset_mass / 2
    return (two_alpha * speed * np.sqrt(mu / (mu + mt)) * (1 - ct * np.pi / (4 * np.sqrt(kt * (mu + mt))))
            * np.sqrt(kt * mu))  # fmt: skip


def test_one_track_parameter_set_for_halfcar_and_twin():
    per_wheelset = ZHAI_2004.per_wheelset()
    assert TrackParameters() == TrackParameters(**vars(per_wheelset))
    assert EP09.track is ZHAI_2004
    assert ZHAI_2004.pad_stiffness == 6.5e7 and per_wheelset.pad_stiffness == 1.3e8  # Zhai 2004, × 2 rails
    assert ZHAI_2004.rail_mass == pytest.approx(60.64 * 0.6, rel=1e-12)


def test_equivalent_track_by_hand():
    # hand values: 1/Kt = 1/6.5e7 + 1/1.3775e8 + 1/7.75e7 = 3.5548e-8 → Kt = 2.8131e7 N/m;
    # u_s = 0.5674, u_g = 0.3630 → Mt = 161.88 × 0.3219 + 531.4 × 0.1318 = 122.1 kg;
    # Ct = 7.5e4 × 0.4328² + 5.88e4 × 0.2042² + 3.115e4 × 0.3630² = 20 605 N s/m
    mt, kt, ct = jenkins_equivalent()
    assert kt == pytest.approx(2.8131e7, rel=1e-4)
    assert mt == pytest.approx(122.1, rel=1e-3)
    assert ct == pytest.approx(20_605, rel=1e-3)


def test_stability_margin_of_the_stiffest_mode(twin):
    """ω h of every mode of the linearized twin (continuous-time eigenvalues |λ|) below 2, the limit of
    semi-implicit Euler for an undamped oscillator, with a margin: the stiffest (a sleeper on its pad and
    ballast, 192 Hz in the independent model) has ω h = 0.60; the stepped linearization is stable."""
    a_c = frequency_response.continuous_linearization(twin, 160 / 3.6)[0]
    lam = np.linalg.eigvals(a_c)
    omega_h = np.abs(lam).max() * twin.dt
    f_lin = linear_vertical.natural_frequencies()
    assert f_lin.max() == pytest.approx(192.3, rel=0.01)
    # |λ| of the damped (ζ ≈ 0.3) sleeper modes is within 1 % of the undamped ω of the independent model
    assert omega_h == pytest.approx(2 * np.pi * f_lin.max() * twin.dt, rel=0.01)
    assert omega_h < 1.0
    a_d = frequency_response.linearization(twin, 160 / 3.6)[0]
    keep = np.setdiff1d(np.arange(a_d.shape[0]), twin.spin_dofs)  # the cyclic spin angles: μ = 1
    assert np.abs(np.linalg.eigvals(a_d[np.ix_(keep, keep)])).max() < 1.0


def test_p2_resonance_in_tens_of_hertz(twin):
    """The wheelsets bouncing on their tracks (P2 mode): 24.9-25.1 Hz in the independent linear model,
    found in the twin's linearization, and 6 % above Jenkins' one-mass √(Kt/(Mu+Mt))/2π = 23.3 Hz (the
    primary springs add stiffness)."""
    f_lin = linear_vertical.natural_frequencies()
    p2 = f_lin[(f_lin > 20) & (f_lin < 60)]  # (the wheelsets' surge on their axlebox guides: 18.6 Hz)
    assert p2.size == 4 and p2.min() == pytest.approx(24.87, abs=0.05) and p2.max() < 25.2
    mt, kt, _ = jenkins_equivalent()
    one_mass = np.sqrt(kt / (EP09.wheelset_mass / 2 + mt)) / (2 * np.pi)
    assert p2.min() / one_mass == pytest.approx(1.06, abs=0.02)
    # the damped P2 eigenvalues of the independent model are eigenvalues of the twin's linearization
    mass, c, k, _, _ = linear_vertical.matrices()
    n = mass.shape[0]
    a_lin = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(mass, k), -np.linalg.solve(mass, c)]])
    lam_lin = np.linalg.eigvals(a_lin)
    band = (np.abs(lam_lin) > 2 * np.pi * 20) & (np.abs(lam_lin) < 2 * np.pi * 60)
    lam_p2 = lam_lin[band & (lam_lin.imag > 0)]
    assert lam_p2.size == 4
    lam = np.linalg.eigvals(frequency_response.continuous_linearization(twin, 160 / 3.6)[0])
    assert np.abs(lam[:, None] - lam_p2[None, :]).min(axis=0).max() < 1e-5 * np.abs(lam_p2).max()


def _v_dip(alpha: float, centre: float, ramp: float = 1.5, entry: float = 6.0):
    """Rail height z(s) [m] of a dipped joint: straight ramps of slope ∓α meeting at ``centre`` (a sharp
    angle 2α), entered and left over ``entry`` [m] with a raised-cosine change of the slope."""
    grid = np.arange(centre - ramp - entry - 5, centre + ramp + entry + 5, 1e-3)
    ease = lambda x: 0.5 - 0.5 * np.cos(np.pi * np.clip(x, 0, 1))  # noqa: E731
    before = grid < centre
    slope = np.where(before, -alpha * ease((grid - (centre - ramp - entry)) / entry),
                     alpha * (1 - ease((grid - (centre + ramp)) / entry)))  # fmt: skip
    z = np.concatenate([[0.0], np.cumsum(0.5 * (slope[1:] + slope[:-1]) * 1e-3)])
    return lambda wheel, s: np.interp(s, grid, z)


@pytest.mark.parametrize("two_alpha, speed", [(0.01, 100 / 3.6), (0.01, 160 / 3.6)])
def test_dipped_joint_p2_against_jenkins(twin, two_alpha, speed):
    """P2 increment of the leading left wheel at a V-shaped dipped joint vs Jenkins et al. (1974), 15 %.

    The route's RailJoint is a raised-cosine dip (cabsim.track.events: depth d over L, slope ±π d/L):
    its slope change is spread over L/2, not the sharp angle of Jenkins' formula, so the check uses a
    V dip of total angle 2α (both rails). P2 is the low-frequency peak: the force low-passed by a
    zero-phase 4th-order Butterworth at 50 Hz (twice the P2 mode, removing the track modes at 73 and
    192 Hz), its peak within 60 ms after the joint, minus the wheel load over the 20 ms before it (the
    slow sprung-mass motion of the dip's entry unloads the wheel by 2-8 % there; the formula's increment
    is independent of P0). Measured ratios 0.95 (100 km/h), 0.94 (160 km/h).
    """
    centre = 40.0
    inputs = synthetic_inputs(duration=(centre + 4.0) / speed, dt=1e-3, speed=speed,
                              axle_positions=twin.axle_positions, z_rail=_v_dip(0.5 * two_alpha, centre),
                              start_distance=-twin.axle_positions[0])  # fmt: skip
    r = twin.run_inputs(inputs)
    q = r.wheel_q[:, 0]
    t_joint = centre / speed  # axle 1 is at s + a_1 = speed t
    low = sosfiltfilt(butter(4, 50.0, fs=1000.0, output="sos"), q)
    base = q[(r.time > t_joint - 0.022) & (r.time < t_joint - 0.002)].mean()
    peak = low[(r.time > t_joint - 0.002) & (r.time < t_joint + 0.06)].max()
    expected = jenkins_p2_increment(two_alpha, speed)
    assert 0.9 * twin.static_wheel_load < base < twin.static_wheel_load
    assert (peak - base) / expected == pytest.approx(1.0, abs=0.15), ((peak - base) / 1e3, expected / 1e3)


def test_turnout_and_rail_joints_finite_impacts(twin):
    """scenarios/turnout_joints.toml (80 km/h, 1:9 turnout nose, three 3 mm joints, FRA class 4):
    peak wheel load ≤ 4 Q0 and no wheel off its rail for more than 5 ms (measured: 1.59 Q0, none)."""
    r = twin.run(cabsim.load_scenario(ROOT / "scenarios" / "turnout_joints.toml"))
    q0 = twin.static_wheel_load
    assert r.wheel_q.max() <= 4 * q0
    assert r.wheel_q.max() > 1.2 * q0  # the events do load the wheels
    off = np.vstack([np.zeros((1, 8), bool), r.wheel_q <= 0.0, np.zeros((1, 8), bool)]).astype(int)
    edges = np.diff(off, axis=0)
    longest = max((np.flatnonzero(edges[:, k] == -1) - np.flatnonzero(edges[:, k] == 1)).max(initial=0)
                   for k in range(8))  # fmt: skip
    assert longest * (r.time[1] - r.time[0]) <= 0.005
