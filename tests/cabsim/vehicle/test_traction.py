"""Traction and braking through the wheel-rail contact: Newton's law, the friction bound, wheel-slip control.

* Dry braking: the rails' longitudinal forces on the wheels decelerate the vehicle's mass at the speed
  profile's rate (ΣF_x = M dv/dt; the drive's torque also decelerates the axles' spin inertia, so the
  drive force is M_e dv/dt), with creep below 0.2 %, and the seat feels f_x = dv/dt.
* Leaves (μ = 0.06): the braking effort asked for, 82.5 kN, exceeds μ ΣQ ≈ 49 kN: ΣF_x saturates at the
  friction bound (≥ 0.95 μ ΣQ, never above it), the wheels slide inside the slip control's band and the
  seat's deceleration drops to ΣF_x / M; the vehicle falls behind the profile and catches up after.
* Traction on low adhesion: the wheels spin (negative slip) inside the same band.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import cabsim
from cabsim.paths import SCENARIOS_DIR
from cabsim.track import SpeedSpec
from cabsim.track.adhesion import ContactSpec
from cabsim.vehicle.parameters import EP09
from cabsim.vehicle.wheel_rail.traction import drive_force, drive_numeric, slip_gain

MU_LEAVES = 0.06  # the shipped scenario's zone
ZONE = (560.0, 660.0)  # [m] route positions of the wheels


@pytest.fixture(scope="module")
def braking(twin):
    return twin.run(cabsim.load_scenario(SCENARIOS_DIR / "braking_low_adhesion.toml"))


def _all_wheels_in(r, lo: float, hi: float, axles) -> np.ndarray:
    """Samples whose four axles' route positions s + a_i all lie in [lo, hi)."""
    s = r.distance
    return np.all([(s + a >= lo) & (s + a < hi) for a in axles], axis=0)


def test_dry_braking_obeys_newton(braking, twin):
    r = braking
    steady = _all_wheels_in(r, 380.0, 520.0, twin.axle_positions)  # braking at 0.9 m/s², dry rail
    decel = -np.gradient(r.speed, r.time)[steady]
    assert decel.mean() == pytest.approx(0.9, rel=1e-3)
    mass = EP09.total_mass
    fx = r.wheel_fx[steady].sum(axis=1)
    assert fx.mean() == pytest.approx(-mass * 0.9, rel=0.01)
    drive = r.wheelset_drive_force[steady].sum(axis=1)
    assert drive.mean() == pytest.approx(-twin.rolling_mass * 0.9, rel=0.01)
    assert np.abs(r.wheelset_slip[steady]).max() < 2e-3
    assert r.seat_specific_force[steady, 0].mean() == pytest.approx(-0.9, rel=0.03)


def test_leaves_saturate_the_creep_force_and_the_wheels_slide(braking, twin):
    r = braking
    axles = twin.axle_positions
    inside = _all_wheels_in(r, ZONE[0] + 15.0, ZONE[1], axles)  # 15 m in: the slip control has settled
    assert inside.sum() > 1500
    q = r.wheel_q[inside].sum(axis=1)
    fx = r.wheel_fx[inside].sum(axis=1)
    assert np.all(-fx <= MU_LEAVES * q * (1 + 1e-9))  # never above the friction bound
    assert np.all(-fx >= 0.95 * MU_LEAVES * q)  # saturated
    slip = r.wheelset_slip[inside]
    assert np.all((slip > EP09.slip_control_start) & (slip < EP09.slip_control_end))
    # the seat feels the vehicle's deceleration ΣF_x / M, well below the 0.9 m/s² asked for
    f_seat = r.seat_specific_force[inside, 0].mean()
    assert f_seat == pytest.approx(fx.mean() / EP09.total_mass, rel=0.05)
    assert -f_seat < 0.7
    # the vehicle overran the profile by metres and caught up by the end (speed control)
    deviation = r.bodies["carbody_x"]
    assert 1.0 < deviation.max() < 10.0
    assert abs(deviation[-1]) < 0.2
    assert np.abs(r.wheelset_slip[_all_wheels_in(r, ZONE[1] + 30.0, 1e9, axles)]).max() < 3e-3


def test_traction_on_low_adhesion_spins_the_wheels(twin, scenario_factory):
    sc = scenario_factory(speed=SpeedSpec(speed=40 / 3.6, schedule=((20.0, 80 / 3.6),), acceleration=1.0),
                          contact=ContactSpec(friction=0.05), duration=8.0)
    r = twin.run(sc)
    late = r.time > 6.0  # accelerating at 1.0 m/s², the effort 92 kN above μ ΣQ ≈ 41 kN
    slip = r.wheelset_slip[late]
    assert np.all((slip < -EP09.slip_control_start) & (slip > -EP09.slip_control_end))
    fx = r.wheel_fx[late].sum(axis=1)
    assert np.all(fx <= 0.05 * r.wheel_q[late].sum(axis=1) * (1 + 1e-9))
    assert r.seat_specific_force[late, 0].mean() == pytest.approx(fx.mean() / EP09.total_mass, rel=0.05)


def test_slip_control_and_speed_control_by_hand():
    drive = np.array(drive_numeric(EP09))
    # full torque inside the start of the band, none beyond its end, linear between (braking: F < 0)
    assert slip_gain(drive, -1e4, 0.04) == 1.0
    assert slip_gain(drive, -1e4, 0.10) == pytest.approx(0.5)
    assert slip_gain(drive, -1e4, 0.20) == 0.0
    assert slip_gain(drive, -1e4, -0.20) == 1.0  # the wheel turning faster does not cut a brake
    assert slip_gain(drive, 1e4, -0.10) == pytest.approx(0.5)  # traction: spinning wheels
    # speed control: k_x = M_e ω², k_v = 2 M_e ω at 0.1 Hz, bounded to ± 0.3 m/s² × M_e
    me, w = EP09.rolling_mass, 2 * np.pi * 0.1
    assert drive_force(drive, 5e4, 0.1, 0.0) == pytest.approx(5e4 - me * w * w * 0.1)
    assert drive_force(drive, 5e4, 0.0, 0.01) == pytest.approx(5e4 - 2 * me * w * 0.01)
    assert drive_force(drive, 5e4, 10.0, 0.0) == pytest.approx(5e4 - 0.3 * me)


@pytest.fixture
def scenario_factory():
    base = cabsim.load_scenario(SCENARIOS_DIR / "track_ore_low_160kmh.toml")

    def make(**changes):
        return dataclasses.replace(base, **changes)

    return make
