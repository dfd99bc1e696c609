"""The model file: loads, named elements, static equilibrium, static wheel loads, random drive."""

import mujoco
import numpy as np
import pytest

from cabsim.paths import MODELS_DIR
from cabsim.vehicle import creep
from cabsim.vehicle.model_builder import build_xml
from cabsim.vehicle.parameters import EP09, GRAVITY


def test_model_file_is_current():
    # models/ep09.xml is generated from parameters.py; the committed file must match the generator
    assert (MODELS_DIR / "ep09.xml").read_text() == build_xml(EP09)


def test_every_element_named(twin):
    m = twin.model
    for obj, count in [
        (mujoco.mjtObj.mjOBJ_BODY, m.nbody),
        (mujoco.mjtObj.mjOBJ_JOINT, m.njnt),
        (mujoco.mjtObj.mjOBJ_GEOM, m.ngeom),
        (mujoco.mjtObj.mjOBJ_TENDON, m.ntendon),
        (mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu),
        (mujoco.mjtObj.mjOBJ_SENSOR, m.nsensor),
        (mujoco.mjtObj.mjOBJ_SITE, m.nsite),
    ]:
        start = 1 if obj == mujoco.mjtObj.mjOBJ_BODY else 0
        for i in range(start, count):
            assert mujoco.mj_id2name(m, obj, i), (obj, i)
    assert m.nv >= 27  # at least the seed model's 27 DOF
    # vehicle 32, under each of the 8 wheels a sleeper and a ballast mass (16), the bogies' and wheelsets'
    # longitudinal slides (6) and the wheelsets' spin (4)
    assert m.nv == 32 + 16 + 6 + 4


def test_home_is_static_equilibrium(twin):
    d = twin.home_data()
    mujoco.mj_forward(twin.model, d)
    assert np.abs(d.qacc).max() < 1e-9
    # accelerometer at rest reads +g up (specific force)
    acc = d.sensor("driver_seat_acc").data
    np.testing.assert_allclose(acc, [0, 0, GRAVITY], atol=1e-12)


def test_static_wheel_loads_sum_to_weight(twin):
    m = twin.model
    d = twin.home_data()
    mujoco.mj_forward(m, d)
    q = twin.vertical_forces(d.qpos[None], d.qvel[None], np.zeros((1, twin.ncontrol)))[0]
    # 83.5 t x 9.81 = 819 135 N (vehicles.md service mass)
    assert abs(q.sum() - 83_500 * GRAVITY) < 1e-6 * 83_500 * GRAVITY
    np.testing.assert_allclose(q, EP09.static_wheel_load, rtol=1e-12)
    # the vehicle's body masses add up to the service mass; the track's 8 × (36.38 + 125.5 + 531.4) kg
    track = [b for b in range(1, m.nbody) if m.body(b).name.startswith("track_")]
    assert len(track) == 16
    vehicle = m.body_mass.sum() - m.body_mass[track].sum()
    assert abs(vehicle - 83_500.0) < 1e-9
    assert m.body_mass[track].sum() == pytest.approx(8 * (60.64 * 0.6 + 125.5 + 531.4), rel=1e-12)
    # the subgrade springs carry the vehicle and the track (spring force −k (L − L_s) at q = 0)
    el = twin.linear_elements
    sub = [k for k, name in enumerate(el.names) if name.endswith("_subgrade")]
    assert len(sub) == 8
    carried = np.sum(el.stiffness[sub] * el.spring_length[sub])
    assert carried == pytest.approx((83_500.0 + m.body_mass[track].sum()) * GRAVITY, rel=1e-12)


def test_random_drive_no_warnings(twin):
    """Menagerie habit: drive every input channel (ctrl, qfrc_applied, userdata) with seeded random values."""
    m = twin.model
    d = twin.home_data()
    rng = np.random.default_rng(0)
    base = np.zeros(twin.ncontrol)
    base[twin.ncontrol - m.nuserdata + creep.input_addresses(m)["speed"]] = 40.0
    for _ in range(2000):
        twin.set_controls(d, base + rng.normal(0.0, 1e-4, twin.ncontrol))
        mujoco.mj_step(m, d)
    assert all(w.number == 0 for w in d.warning)
    assert np.isfinite(d.qpos).all()
