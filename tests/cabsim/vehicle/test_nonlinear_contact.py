"""The twin with its default nonlinear wheel-rail contact (profile tables, Hertz split, FASTSIM).

* the callback's forces on the wheelset joints are those of ``wheelset_contact`` at the same state (the
  function the outputs use), compiled and interpreted alike;
* over whole runs: tangential force ≤ μ N at every contact and sample, and the 2 m sliding mean of |Y/Q|
  ≤ 0.8 on shipped scenarios (the full list: ``docs/usage.md``, survey);
* the friction of the scenario reaches every wheel.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

import cabsim
from cabsim.paths import ROOT
from cabsim.track.adhesion import ContactSpec, FrictionZone
from cabsim.vehicle import creep
from cabsim.vehicle.contact.wheelset import WHEEL_SLOTS, wheelset_contact
from cabsim.vehicle.results import WHEELS

SCENARIOS = ROOT / "scenarios"


def sliding_mean(values: np.ndarray, distance: np.ndarray, length: float = 2.0) -> np.ndarray:
    """Mean of each column over the samples within ±length/2 of each sample's distance [m]."""
    total = np.vstack([np.zeros((1, values.shape[1])), np.cumsum(values, axis=0)])
    lo = np.searchsorted(distance, distance - 0.5 * length)
    hi = np.searchsorted(distance, distance + 0.5 * length, side="right")
    return (total[hi] - total[lo]) / (hi - lo)[:, None]


def random_state(twin, seed: int):
    m = twin.model
    rng = np.random.default_rng(seed)
    d = twin.home_data()
    d.qpos[:] += rng.normal(0, 2e-5, m.nq)
    d.qvel[:] = rng.normal(0, 2e-2, m.nv)
    u = creep.input_addresses(m)
    d.userdata[u["speed"]], d.userdata[u["curvature"]] = 31.0, 1 / 900.0
    for i in range(1, 5):
        for name in (f"y_rail_{i}_left", f"y_rail_{i}_right", f"y_align_rate_{i}"):
            d.userdata[u[name]] = rng.normal(0, 2e-3)
        d.userdata[u[f"psi_track_{i}"]] = rng.normal(0, 3e-3)
    for k, w in enumerate(WHEELS):
        d.userdata[u[f"friction_{w}"]] = 0.1 + 0.04 * k
    d.userdata[u["contact_model"]] = creep.CONTACT_NONLINEAR
    # wheelset 3 on its right flange
    y3 = m.joint("wheelset_3_y").qposadr[0]
    d.qpos[y3] = d.userdata[u["y_rail_3_right"]] - 0.0075
    return d, u


@pytest.mark.parametrize("backend", ("numba", "python"))
def test_callback_applies_the_wheelset_contact_forces(twin, backend):
    m = twin.model
    d, u = random_state(twin, 5)
    creep.use_backend(backend)
    try:
        mujoco.mj_forward(m, d)
        with_contact = d.qfrc_passive.copy()
        d.userdata[u["contact_model"]] = creep.CONTACT_LINEAR
        mujoco.mj_forward(m, d)
        linear = d.qfrc_passive.copy()
    finally:
        creep.use_backend("numba")
    row = np.empty(twin.ncontrol)
    mujoco.mj_getState(m, d, row, twin.control_spec)
    normal = twin.vertical_forces(d.qpos[None, :], d.qvel[None, :], row[None, :])[0]  # the callback's
    cp = twin.creep
    flanged = False
    for i in range(1, 5):
        jy, jp = m.joint(f"wheelset_{i}_y").dofadr[0], m.joint(f"wheelset_{i}_yaw").dofadr[0]
        jz, jr = m.joint(f"wheelset_{i}_z").dofadr[0], m.joint(f"wheelset_{i}_roll").dofadr[0]
        jx, js = m.joint(f"wheelset_{i}_x").dofadr[0], m.joint(f"wheelset_{i}_spin").dofadr[0]
        wheels = np.zeros((2, WHEEL_SLOTS))
        fy, fz, mx, mz, fx, ms = wheelset_contact(
            twin._contact_numeric, cp.wheel_radius, cp.contact_half_spacing, cp.min_speed,
            d.qpos[jy], d.qvel[jy], d.qpos[jp], d.qvel[jp],
            d.userdata[u[f"y_rail_{i}_left"]], d.userdata[u[f"y_rail_{i}_right"]],
            d.userdata[u[f"y_align_rate_{i}"]], 31.0, d.userdata[u[f"psi_track_{i}"]], 1 / 900.0,
            normal[2 * i - 2], normal[2 * i - 1], d.userdata[u[f"friction_{i}_left"]],
            d.userdata[u[f"friction_{i}_right"]], d.qvel[jx], d.qvel[js], wheels,
        )  # fmt: skip
        lin = creep.wheelset_forces(cp, d.qpos[jy], d.qvel[jy], d.qpos[jp], d.qvel[jp],
                                    d.userdata[u[f"y_rail_{i}_left"]], d.userdata[u[f"y_rail_{i}_right"]],
                                    d.userdata[u[f"y_align_rate_{i}"]], 31.0,
                                    d.userdata[u[f"psi_track_{i}"]], 1 / 900.0,
                                    normal[2 * i - 2], normal[2 * i - 1], d.qvel[jx], d.qvel[js])  # fmt: skip
        # nonlinear minus linear on each joint: the two models' contributions (same vertical part)
        tol = dict(rel=1e-9, abs=1e-6)
        assert with_contact[jy] - linear[jy] == pytest.approx(fy - float(lin["force_y"]), **tol)
        assert with_contact[jp] - linear[jp] == pytest.approx(mz - float(lin["moment_z"]), **tol)
        assert with_contact[jz] - linear[jz] == pytest.approx(fz, **tol)
        assert with_contact[jr] - linear[jr] == pytest.approx(mx, **tol)
        # longitudinal creep: the wheelset's x slide and its spin (the drive torque is the same in both)
        assert with_contact[jx] - linear[jx] == pytest.approx(fx - float(lin["force_x"]), **tol)
        assert with_contact[js] - linear[js] == pytest.approx(ms - float(lin["moment_spin"]), **tol)
        assert abs(fx) > 1.0  # the random state slips longitudinally: the check is not of zeros
        flanged |= bool(wheels[1, 4] > 0.0)
        # each wheel's friction reached the kernel
        assert wheels[0, -1] == pytest.approx(0.1 + 0.04 * (2 * i - 2))
    assert flanged  # wheelset 3's right flange carries load


@pytest.fixture(scope="module")
def rough_run(twin):
    """FRA class 6 at 160 km/h (the seed case; the roughest shipped track laterally), 12 s."""
    sc = cabsim.load_scenario(SCENARIOS / "class6_160kmh.toml")
    return twin.run(dataclasses.replace(sc, duration=12.0))


def test_tangential_force_bounded_by_friction_over_a_run(rough_run):
    r = rough_run
    loaded = r.wheel_q > 1.0
    ratio = r.wheel_tangential_ratio[loaded]
    assert np.isfinite(ratio).all()
    assert ratio.max() <= 1.0 + 1e-9
    assert ratio.max() > 0.9  # the bound is reached: the check would see forces above μ N
    assert np.all(r.wheel_friction == 0.35)
    # longitudinal force alone within μ times the wheel's normal forces (Σ N_i ≥ Q_normal)
    assert np.all(np.abs(r.wheel_fx) <= 0.35 * r.wheel_q / np.cos(1.3) + 1e-6)


@pytest.mark.parametrize(("name", "measured"), (("class6_160kmh", 0.45), ("turnout_joints", 0.062),
                                               ("track_ore_high_120kmh", 0.084)))
def test_y_over_q_two_metre_mean_below_limit(twin, name, measured):
    """EN 14363's flange-climbing limit 0.8 on the 2 m sliding mean of |Y/Q| (first 12 s of the runs;
    ``measured``: the whole run's maximum, docs/validation.md)."""
    sc = cabsim.load_scenario(SCENARIOS / f"{name}.toml")
    r = twin.run(dataclasses.replace(sc, duration=min(sc.run_duration, 12.0)))
    yq = np.abs(sliding_mean(np.nan_to_num(r.y_over_q), r.distance)).max()
    assert yq <= 0.8
    assert yq <= measured + 0.05
    assert np.isfinite(r.wheelset_lateral).all() and np.abs(r.wheelset_lateral).max() < 0.012


def test_rough_track_keeps_wheels_on_and_bounded(rough_run):
    """FRA class 6 at 160 km/h: no wheel unloads, lateral excursions within the flange reach of the table."""
    r = rough_run
    assert r.wheel_q.min() > 0.0
    assert np.abs(r.wheelset_lateral).max() < 0.016


def test_friction_zone_reaches_the_wheels(twin):
    sc = cabsim.load_scenario(SCENARIOS / "track_class_j0.toml")
    zone = FrictionZone(start=40.0, end=60.0, friction=0.07)
    sc = dataclasses.replace(sc, duration=4.0, contact=ContactSpec(friction=0.3, zones=(zone,)))
    r = twin.run(sc)
    axles = np.array(twin.axle_positions)
    position = r.distance[:, None] + np.repeat(axles, 2)[None, :]
    inside = (position >= 40.0) & (position < 60.0)
    assert inside.any() and (~inside).any()
    np.testing.assert_array_equal(r.wheel_friction, np.where(inside, 0.07, 0.3))
