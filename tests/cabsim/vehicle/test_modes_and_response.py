"""Modal analysis, hunting speed, and the frequency response against the independent linear model."""

import numpy as np
import pytest

from cabsim.vehicle import frequency_response, linear_vertical
from cabsim.vehicle.modes import critical_speed, format_table, lateral_min_damping, modal_table

V160 = 160 / 3.6


@pytest.fixture(scope="module")
def table(twin):
    return modal_table(twin, V160)


def _first(rows, motion):
    return next(r for r in rows if r.motion == motion)


def test_carbody_and_bogie_modes_in_reference_bands(table):
    # bands of shared/reference/vehicles.md; the bogie modes come as front/rear in-phase and anti-phase
    for motion in (
        "carbody bounce",
        "carbody pitch",
        "bogie bounce, in-phase",
        "bogie bounce, anti-phase",
        "bogie pitch, in-phase",
        "bogie pitch, anti-phase",
        "carbody lower sway",
        "carbody upper sway",
        "carbody yaw",
    ):
        (row,) = [r for r in table if r.name == motion]
        assert row.motion == motion and row.group_share > 0.75
        assert row.in_band, (motion, row.frequency, row.band)
        assert 0.05 < row.damping_ratio < 0.6
    text = format_table(table, V160)
    assert "carbody bounce" in text and "160 km/h" in text and "in-phase" in text


def test_modes_agree_with_linear_vertical_model(table):
    # carbody bounce (undamped, linear model: the mode with the largest kinetic-energy share in z_c) vs the
    # damped MuJoCo mode: within 3 %
    mass, _, k, _, _ = linear_vertical.matrices()
    lam, vec = np.linalg.eig(np.linalg.solve(mass, k))
    share = np.diag(mass)[:, None] * np.abs(vec) ** 2
    share /= share.sum(axis=0)
    j = int(np.argmax(share[linear_vertical.NAMES.index("z_c")]))
    assert share[linear_vertical.NAMES.index("z_c"), j] > 0.5
    f_lin = np.sqrt(abs(lam[j].real)) / (2 * np.pi)
    bounce = _first(table, "carbody bounce")
    z = bounce.damping_ratio
    assert bounce.frequency / np.sqrt(1 - z * z) == pytest.approx(f_lin, rel=0.03)


def test_hunting_speed_above_1_1_times_vmax(twin):
    assert lateral_min_damping(twin, 1.1 * V160) > 0.02
    v_crit = critical_speed(twin, v_low=1.1 * V160, v_high=130.0, tol=2.0)
    assert v_crit > 1.1 * V160


def test_critical_speed_is_the_first_crossing_of_any_eigenvalue():
    """Worn wheels (conicity 0.3) with C_ij × 0.85: the ~5 Hz bogie lateral mode is unstable only in a
    window (≈ 305-380 km/h) and recovers, while a 15 Hz wheelset mode goes unstable far higher; the
    critical speed is the first crossing, bracketed by a stable and an unstable eigenvalue set."""
    import dataclasses

    import mujoco

    from cabsim.vehicle.model_builder import build_xml
    from cabsim.vehicle.modes import least_stable
    from cabsim.vehicle.parameters import EP09
    from cabsim.vehicle.twin import Twin

    c = EP09.kalker_coefficients()
    p = dataclasses.replace(EP09, conicity=0.3, kalker_c=tuple(0.85 * x for x in c))
    tw = Twin(mujoco.MjModel.from_xml_string(build_xml(p)), p)
    v_crit = critical_speed(tw, v_low=30.0, v_high=170.0, tol=0.25)
    assert 290 / 3.6 < v_crit < 320 / 3.6
    below, above = least_stable(tw, v_crit - 0.5), least_stable(tw, v_crit + 0.5)
    assert below.growth_rate < 0.0 <= above.growth_rate
    assert above.dominant_joint.startswith("bogie") and above.dominant_joint.endswith("_y")
    # the window closes again: stable at 440 km/h, so a coarse grid could have skipped it
    assert least_stable(tw, 440 / 3.6).growth_rate < 0.0


def test_mujoco_model_equals_independent_linear_model_continuous_time(twin):
    """Continuous-time linearization of the MJCF model (central differences of mj_forward) against the
    hand-typed numpy M, C, K (vehicle and lumped track): the same vertical dynamics to round-off (complex
    response, not only magnitude), in phase and with the axle delays at 160 km/h, with the contact element
    in the low-frequency form of the twin's quasi-static rail head. Against the exact series impedance of
    Hertz and rail pad on a massless rail head the twin differs by the neglected pad time constant,
    O(ω c_p / (k_H + k_p)) = 0.6 % in the element at 20 Hz; at the seat 4.0e-4 (bound 1e-3)."""
    f = np.geomspace(0.5, 20.0, 40)
    h_twin = frequency_response.seat_vertical_response(twin, f, speed=V160, continuous=True)
    h_lin = linear_vertical.seat_vertical_response(f, contact="low_frequency")
    assert np.abs(h_twin / h_lin - 1).max() < 1e-6
    hd_twin = frequency_response.seat_vertical_response(twin, f, speed=V160, continuous=True, delays=True)
    hd_lin = linear_vertical.seat_vertical_response(f, speed=V160, contact="low_frequency")
    assert np.abs(hd_twin - hd_lin).max() < 1e-6 * np.abs(hd_lin).max()
    exact = np.abs(h_twin / linear_vertical.seat_vertical_response(f) - 1)
    assert 1e-5 < exact.max() < 1e-3


def test_stepped_twin_equals_independent_model_stepped_the_same_way(twin):
    """One-step linearization of the twin (mjd_transitionFD) against the numpy model discretized with
    semi-implicit Euler at the same h: equal to round-off, so the whole difference to the continuous
    model is the integrator's error."""
    f = np.geomspace(0.5, 20.0, 40)
    h_twin = frequency_response.seat_vertical_response(twin, f, speed=V160)
    h_lin = linear_vertical.seat_vertical_response(f, step=twin.dt)
    assert np.abs(h_twin / h_lin - 1).max() < 1e-6


def test_frequency_response_matches_independent_linear_model(twin):
    """Issue 3's check: the stepped twin (h = 0.5 ms) against the continuous independent model, within
    3 % in magnitude 0.5-20 Hz. The residual (max 1.80 % at 12.5 Hz) is the integrator's first-order
    error (the dampers act as a mass change −C h/2): it halves with h (checked on the numpy model)."""
    f = np.geomspace(0.5, 20.0, 40)
    h_twin = frequency_response.seat_vertical_response(twin, f, speed=V160)
    h_lin = linear_vertical.seat_vertical_response(f)
    err = np.abs(np.abs(h_twin) / np.abs(h_lin) - 1)
    assert err.max() < 0.03, (f[np.argmax(err)], err.max())
    # with axle delays at 160 km/h the two agree as well (excluding the wheelbase-filter notches)
    hd_twin = frequency_response.seat_vertical_response(twin, f, speed=V160, delays=True)
    hd_lin = linear_vertical.seat_vertical_response(f, speed=V160)
    big = np.abs(hd_lin) > 0.2 * np.abs(hd_lin).max()
    errd = np.abs(np.abs(hd_twin[big]) / np.abs(hd_lin[big]) - 1)
    assert errd.max() < 0.03
    # first order in h: the discretization error at h/2 is half of that at h (within 2 %)
    e_h = np.abs(np.abs(linear_vertical.seat_vertical_response(f, step=twin.dt)) / np.abs(h_lin) - 1)
    e_h2 = np.abs(np.abs(linear_vertical.seat_vertical_response(f, step=twin.dt / 2)) / np.abs(h_lin) - 1)
    assert e_h.max() / e_h2.max() == pytest.approx(2.0, rel=0.02)


def test_free_wheelset_follows_klingel():
    """With the primary guidance removed (and f23 = f33 = 0) each wheelset performs Klingel's kinematic
    oscillation: wavelength 2π sqrt(b0 r0 / λ) (Klingel 1883), i.e. f = v / λ_K, and a free wheelset
    with linear creep is unstable at every speed (Wickens)."""
    import dataclasses

    import mujoco

    from cabsim.vehicle.model_builder import build_xml
    from cabsim.vehicle.parameters import EP09
    from cabsim.vehicle.twin import Twin

    c11, c22 = EP09.kalker_coefficients()[:2]
    p = dataclasses.replace(EP09, primary_kx=0.0, primary_ky=0.0, kalker_c=(c11, c22, 0.0, 0.0))
    tw = Twin(mujoco.MjModel.from_xml_string(build_xml(p)), p)
    wavelength = 2 * np.pi * np.sqrt(p.contact_half_spacing * p.wheel_radius / p.conicity)  # 11.1 m
    for v in (10.0, 20.0):
        rows = [
            r
            for r in modal_table(tw, v)
            if r.dominant_joint.startswith("wheelset") and r.dominant_joint.endswith(("_y", "_yaw"))
        ]
        assert rows
        assert rows[0].frequency == pytest.approx(v / wavelength, rel=0.005)
        assert rows[0].damping_ratio < 0
