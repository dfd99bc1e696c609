"""The compiled creep callback: acts on every MjData of the EP09 model, threads, guards, model layout."""

import ctypes
import os
import stat
import tempfile

import mujoco
import numpy as np
import pytest
from mujoco import rollout

from cabsim.paths import MODELS_DIR
from cabsim.vehicle import creep, synthetic_inputs
from cabsim.vehicle.model_builder import build_xml
from cabsim.vehicle.mujoco_structs import offsets
from cabsim.vehicle.parameters import EP09
from cabsim.vehicle.twin import Twin

FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS


def _curve_entry(twin, duration=1.0):
    """160 km/h into a 3000 m curve with a lateral alignment wave: flange-free curving, creep-dominated."""

    def ramp(s):
        return np.clip(s / 30.0, 0.0, 1.0)

    return synthetic_inputs(
        duration=duration,
        dt=0.001,
        speed=160 / 3.6,
        axle_positions=twin.axle_positions,
        curvature=lambda s: ramp(s) / 3000.0,
        y_rail=lambda w, s: 1.5e-3 * np.sin(2 * np.pi * s / 23.0),
    )


def _step_loop(m, d, controls, spec):
    """Plain MuJoCo loop: control vector, mj_step; returns qpos after each step."""
    out = np.empty((len(controls), m.nq))
    for k, row in enumerate(controls):
        mujoco.mj_setState(m, d, row, spec)
        mujoco.mj_step(m, d)
        out[k] = d.qpos
    return out


def test_fresh_mjdata_gets_the_creep_forces(twin):
    """An MjData made by plain MuJoCo (no cabsim call on it) follows the twin's own run in a curve entry.

    Same model, same callback, same operations: the trajectories agree to 1e-12 m / rad (bit-equal
    seen); without the callback the wheelsets would drift by millimetres."""
    inputs = _curve_entry(twin)
    result = twin.run_inputs(inputs)
    drive = twin.drive(inputs)
    m = twin.model
    start = twin.initial_data(drive)
    x = np.empty(mujoco.mj_stateSize(m, FULL))
    mujoco.mj_getState(m, start, x, FULL)
    fresh = mujoco.MjData(m)
    mujoco.mj_setState(m, fresh, x, FULL)
    fresh.qacc_warmstart[:] = start.qacc_warmstart
    u = drive.fine_ctrl(0, len(inputs.time))
    ns = drive.substeps
    q = _step_loop(m, fresh, u, twin.control_spec)[ns - 1 :: ns]  # state at t_1, t_2, ...
    for name in ("wheelset_1_y", "wheelset_1_yaw", "wheelset_4_y", "carbody_y"):
        j = m.joint(name).qposadr[0]
        np.testing.assert_allclose(q[:-1, j], result.bodies[name][1:], rtol=0, atol=1e-12)
    # the curving response is the creep forces' (wheelsets steered into the curve, off the track centre)
    assert np.abs(result.bodies["wheelset_1_yaw"][-200:]).mean() > 1e-4
    mujoco.set_mjcb_passive(None)
    try:
        mujoco.mj_setState(m, fresh, x, FULL)
        bare = _step_loop(m, fresh, u, twin.control_spec)[ns - 1 :: ns]
    finally:
        creep.install()
    j = m.joint("wheelset_1_y").qposadr[0]
    assert np.abs(bare[:, j] - q[:, j]).max() > 1e-3


def test_threaded_rollout_equals_the_loop(twin):
    """mujoco.rollout on 2 threads (2 speeds, 2 MjData) = one mj_step loop per speed (tolerance 1e-12,
    bit-equal seen). The response is the creep forces': from a 1 mm wheelset offset on straight track the
    lateral motion is damped out at 300 km/h and hardly at 550 km/h, above the linear critical speed
    (421 km/h at conicity 0.15, test_modes_and_response.py)."""
    m = twin.model
    d = twin.home_data()
    d.qpos[m.joint("wheelset_1_y").qposadr[0]] = 1e-3
    x = np.empty(mujoco.mj_stateSize(m, FULL))
    mujoco.mj_getState(m, d, x, FULL)
    nstep = 4000  # 2 s
    speed_col = twin.ncontrol - m.nuserdata + creep.input_addresses(m)["speed"]
    controls = np.zeros((2, nstep, twin.ncontrol))
    controls[0, :, speed_col] = 300 / 3.6
    controls[1, :, speed_col] = 550 / 3.6
    state, _ = rollout.rollout(
        m, [mujoco.MjData(m), mujoco.MjData(m)], np.tile(x, (2, 1)), controls, control_spec=twin.control_spec
    )
    j = m.joint("wheelset_1_y").qposadr[0]
    for b in range(2):
        loop = mujoco.MjData(m)
        mujoco.mj_setState(m, loop, x, FULL)
        q = _step_loop(m, loop, controls[b], twin.control_spec)
        np.testing.assert_allclose(state[b, :, 1 : 1 + m.nq], q, rtol=0, atol=1e-12)
    early = np.abs(state[:, 1000:2000, 1 + j]).max(axis=1)
    late = np.abs(state[:, 3000:, 1 + j]).max(axis=1)
    decay = late / early  # measured 0.21 at 300 km/h, 0.95 at 550 km/h
    assert decay[0] < 0.3
    assert decay[1] > 3.0 * decay[0]


def test_replaced_callback_raises_a_typed_error(twin):
    inputs = _curve_entry(twin, duration=0.05)
    stepper = twin.stepper(inputs)
    mujoco.set_mjcb_passive(None)
    try:
        with pytest.raises(creep.CreepCallbackError, match="mjcb_passive"):
            twin.run_inputs(inputs)
        with pytest.raises(creep.CreepCallbackError):
            twin.stepper(inputs)
        with pytest.raises(creep.CreepCallbackError):
            stepper.step()
    finally:
        creep.install()
    stepper.step()  # installed again: runs


def test_models_without_the_marker_are_left_alone(twin):
    hexapod = mujoco.MjModel.from_xml_path(str(MODELS_DIR / "hexapod.xml"))
    xml = build_xml(EP09).replace(f'name="{creep.CREEP_NUMERIC}"', 'name="other_numeric"')
    unmarked = mujoco.MjModel.from_xml_string(xml)
    rng = np.random.default_rng(5)
    for m in (hexapod, unmarked):
        d = mujoco.MjData(m)
        d.qpos[:] += rng.normal(0, 1e-3, m.nq)
        d.qvel[:] = rng.normal(0, 1e-2, m.nv)
        d.userdata[:] = rng.normal(0, 1e-3, m.nuserdata)
        mujoco.mj_forward(m, d)
        with_cb = d.qfrc_passive.copy()
        mujoco.set_mjcb_passive(None)
        try:
            mujoco.mj_forward(m, d)
        finally:
            creep.install()
        assert np.array_equal(with_cb, d.qfrc_passive)


def test_malformed_layout_is_named_and_never_runs_silently():
    xml = build_xml(EP09)
    size = f'<size nuserdata="{creep.N_INPUTS + creep.N_OUTPUTS}"'
    bad = (xml.replace(' user="2 3"', "").replace(' user="5 6"', "")
           .replace(size, '<size nuserdata="12"'))  # fmt: skip
    with pytest.raises(creep.CreepCallbackError) as err:
        Twin(mujoco.MjModel.from_xml_string(bad))
    assert "wheelset 3: 0 yaw joints" in str(err.value) and "nuserdata = 12" in str(err.value)
    assert "wheel 3_right: 0 sleeper joints" in str(err.value)
    # a plain MuJoCo run of the broken model is flagged by MuJoCo (NaN force), not run without creep
    m = mujoco.MjModel.from_xml_string(bad)
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d)
    assert d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0


def test_model_carries_the_parameter_set_exactly(twin):
    assert creep.CreepParameters.from_model(twin.model) == creep.CreepParameters.from_parameters(EP09)
    assert creep.vertical_parameters(twin.model) == creep.vertical_parameters(EP09)
    assert twin.model.nu == 0  # no actuators: every wheel-rail force is the callback's


def test_struct_offsets_match_the_bindings(twin):
    """Offsets from mujoco.introspect, checked on the EP09 model too (the probe check runs at import)."""
    o = offsets()
    m = twin.model
    d = mujoco.MjData(m)
    for name in ("nq", "nv", "njnt", "nuser_jnt", "nnumeric", "nuserdata", "nsensordata"):
        assert ctypes.c_int64.from_address(m._address + getattr(o, name)).value == getattr(m, name)
    for obj, names in ((m, ("jnt_dofadr", "jnt_user", "numeric_data")),
                       (d, ("qpos", "qvel", "userdata", "sensordata"))):
        for name in names:
            ptr = ctypes.c_void_p.from_address(obj._address + getattr(o, name)).value
            assert ptr == getattr(obj, name).ctypes.data


def test_compiled_code_comes_from_no_shared_temporary_folder():
    """numba's cache of the callback: the package's __pycache__ or the per-user cache, not world-writable."""
    path = creep.compiled_callback()._cache._cache_path
    assert not os.path.realpath(path).startswith(os.path.realpath(tempfile.gettempdir()) + os.sep) or (
        os.stat(path).st_uid == os.getuid()
    )
    mode = os.stat(path).st_mode
    assert not mode & stat.S_IWOTH, f"{path} is world-writable"
    assert os.stat(path).st_uid == os.getuid()


def test_a_wrong_struct_layout_is_named(monkeypatch):
    """The import-time check fails loudly when a value read at a derived offset is not the binding's."""
    from cabsim.vehicle import mujoco_structs

    monkeypatch.setattr(mujoco_structs, "_read", lambda address, ctype: 0)
    message = r"mjModel\.nq at 0 reads 0.*mjData\.qpos at \d+ reads 0"
    with pytest.raises(mujoco_structs.StructLayoutError, match=message):
        mujoco_structs.offsets.__wrapped__()
