"""The spring-dampers folded into the compiled callback: MuJoCo's own tendon forces are the reference."""

import mujoco
import numpy as np
import pytest

from cabsim.vehicle import creep, suspension
from cabsim.vehicle.creep_compiled import interpreted
from cabsim.vehicle.twin import Twin

FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS


@pytest.fixture(scope="module")
def source(twin):
    """models/ep09.xml compiled by MuJoCo alone: every spring-damper a MuJoCo tendon."""
    return mujoco.MjModel.from_xml_path(twin.path)


def _mujoco_forces(m, q, v):
    """MuJoCo's spring and damper forces (the model's only passive forces: no joint springs or dampers)."""
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = q, v
    mujoco.mj_fwdPosition(m, d)
    mujoco.mj_fwdVelocity(m, d)
    return d.qfrc_spring + d.qfrc_damper


def test_folded_forces_are_mujocos_tendon_forces(twin, source):
    """On 50 random states (±10 mm, ±10 mrad, ±0.1 m/s) the folded table gives MuJoCo's forces, the
    spring preloads included (up to 5.6e5 N), to 1e-12 of the largest (measured 4e-16); the interpreted
    kernel gives the compiled one's bits."""
    assert not np.any(source.jnt_stiffness) and not np.any(source.dof_damping)
    table = twin.model.numeric(suspension.SUSPENSION_NUMERIC).data
    python = interpreted(suspension.suspension_forces)
    rng = np.random.default_rng(3)
    for _ in range(50):
        q, v = rng.normal(0, 1e-2, source.nq), rng.normal(0, 0.1, source.nv)
        want = _mujoco_forces(source, q, v)
        got, again = np.zeros(source.nv), np.zeros(source.nv)
        suspension.suspension_forces(table, q, v, got)
        python(table, q, v, again)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max())
        assert np.array_equal(got, again)


def test_only_what_mujoco_must_handle_stays_a_tendon(twin, source):
    """The bump stops (limits: MuJoCo's constraint solver) stay tendons, the 58 spring-dampers are folded;
    a deadband, an armature, a polynomial stiffness, a tendon a sensor reads or an unnamed one is never
    folded."""
    assert [twin.model.tendon(t).name for t in range(twin.model.ntendon)] == ["lateral_bumpstop_1",
                                                                               "lateral_bumpstop_2"]
    assert len(suspension.foldable(source)) == source.ntendon - 2 == 58
    spec = mujoco.MjSpec.from_file(twin.path)
    spec.tendon("secondary_1_left_z").springlength = [0.10, 0.12]  # deadband
    spec.tendon("primary_1_left_z").armature = 1.0
    spec.tendon("primary_2_left_z").stiffness = [4.5e6, 1e8, 0.0]  # cubic term
    spec.add_sensor(type=mujoco.mjtSensor.mjSENS_TENDONPOS, objtype=mujoco.mjtObj.mjOBJ_TENDON,
                    objname="traction_link_1", name="probe")
    spec.tendon("yaw_damper_1_left").name = ""  # unnamed: no name to report its deflection by
    folded = suspension.fold(spec)
    kept = {folded.tendon(t).name for t in range(folded.ntendon)}
    assert kept == {"lateral_bumpstop_1", "lateral_bumpstop_2", "secondary_1_left_z", "primary_1_left_z",
                    "primary_2_left_z", "traction_link_1", ""}
    suspension.check_model(folded)


def test_element_names_and_jacobians_keep_the_source_order(twin, source):
    elements = suspension.linear_elements(twin.model)
    assert elements.names == [source.tendon(t).name for t in range(source.ntendon)]
    plain = suspension.linear_elements(source)
    assert plain.names == elements.names and not plain.folded.any() and elements.folded.sum() == 58
    for field in ("jacobian", "stiffness", "damping", "spring_length"):
        assert np.array_equal(getattr(elements, field), getattr(plain, field)), field
    d = mujoco.MjData(source)
    d.qpos[:] = np.random.default_rng(4).normal(0, 1e-2, source.nq)
    mujoco.mj_fwdPosition(source, d)
    np.testing.assert_allclose(elements.jacobian @ d.qpos, d.ten_length, rtol=0, atol=1e-15)


def test_folded_run_follows_the_mujoco_tendon_run(twin, source, rough_inputs):
    """Twin.load() (folded) and the twin of the file compiled by MuJoCo alone run the same 3 s over
    rough track: the same seat signal and wheel loads to rounding (measured: 6e-9 m/s², 6e-5 N)."""
    plain = Twin(source, twin.parameters, twin.path)
    a, b = twin.run_inputs(rough_inputs), plain.run_inputs(rough_inputs)
    np.testing.assert_allclose(a.seat_specific_force, b.seat_specific_force, rtol=0, atol=1e-7)
    np.testing.assert_allclose(a.wheel_q, b.wheel_q, rtol=0, atol=1e-3)
    assert a.suspension.keys() == b.suspension.keys()
    for name in a.suspension:
        np.testing.assert_allclose(a.suspension[name], b.suspension[name], rtol=0, atol=1e-10)


def test_a_malformed_table_is_named_and_never_runs_silently(twin):
    data = twin.model.numeric(suspension.SUSPENSION_NUMERIC).data
    saved = data.copy()
    ne, nt = int(data[1]), int(data[2])
    terms = suspension.HEADER + ne * suspension.ELEMENT
    try:
        data[terms] = 999.0  # the first term's qpos address: no joint's
        with pytest.raises(suspension.SuspensionLayoutError, match="not a slide or hinge joint"):
            suspension.check_model(twin.model)
        data[:] = saved
        data[suspension.HEADER] *= 2.0  # one element's stiffness: the matrices no longer match
        with pytest.raises(suspension.SuspensionLayoutError, match="not those of the elements"):
            suspension.check_model(twin.model)
        data[:] = saved
        data[-4] = 999.0  # the last matrix entry's qpos address: the kernel flags the step
        d = twin.home_data()
        creep.install()
        mujoco.mj_step(twin.model, d)
        assert d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0
    finally:
        data[:] = saved
    assert nt > 0
    suspension.check_model(twin.model)


def test_a_spec_that_disables_dampers_or_has_the_table_is_not_folded(twin):
    spec = mujoco.MjSpec.from_file(twin.path)
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_DAMPER)
    kept = suspension.fold(spec)
    assert kept.ntendon == 60 and suspension.linear_elements(kept).folded.sum() == 0
    spec = mujoco.MjSpec.from_file(twin.path)
    spec.add_numeric(name=suspension.SUSPENSION_NUMERIC, data=[0.0])
    with pytest.raises(suspension.SuspensionLayoutError, match="already has"):
        suspension.fold(spec)
