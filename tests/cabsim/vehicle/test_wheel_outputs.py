"""The wheel outputs recorded in the run (user sensor filled by the callback) against their recomputation.

A twin run reads the per-wheel contact outputs (normal force, profile-contact forces, normal split,
contact angles, tangential ratio) from the sensor rows the callback filled at each sample's state; the
reference recomputes them with the callback's own functions on the sampled states. Same functions, same
inputs, one code path: equal to the last bit (tolerance 0), flange contacts included.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from cabsim.vehicle import creep, synthetic_inputs
from cabsim.vehicle.contact_outputs import recomputed_outputs, recorded_outputs
from tests.cabsim.vehicle.conftest import multisine


@pytest.fixture(scope="module")
def flanging_inputs(twin):
    """1 s at 160 km/h in a 600 m curve over a 3 mm multi-sine irregularity: tread and flange contacts."""
    prof = multisine(3e-3)
    return synthetic_inputs(duration=1.0, dt=0.001, speed=160 / 3.6, axle_positions=twin.axle_positions,
                            z_rail=lambda w, s: prof(w % 2, s), y_rail=lambda w, s: prof(2 + w % 2, s),
                            curvature=lambda s: np.full_like(s, 1 / 600.0))


def _recorded_run(twin, inputs):
    """Run the twin, keeping the sampled states, controls and sensor rows it assembles its result from."""
    kept = {}
    assemble = twin._assemble

    def keep(inputs, drive, qpos, qvel, sens):
        kept.update(ctrl=drive.ctrl, qpos=qpos.copy(), qvel=qvel.copy(), sens=sens.copy())
        return assemble(inputs, drive, qpos, qvel, sens)

    twin._assemble = keep
    try:
        result = twin.run_inputs(inputs)
    finally:
        del twin._assemble
    return result, kept


def test_recorded_outputs_equal_their_recomputation(twin, flanging_inputs):
    result, k = _recorded_run(twin, flanging_inputs)
    normal = twin.vertical_forces(k["qpos"], k["qvel"], k["ctrl"])
    recorded = recorded_outputs(twin, k["sens"])
    again = recomputed_outputs(twin, k["qpos"], k["qvel"], k["ctrl"], normal)
    assert set(recorded) == set(creep.WHEEL_OUTPUTS) == set(again)
    for name in creep.WHEEL_OUTPUTS:
        np.testing.assert_array_equal(recorded[name], again[name], err_msg=name)
    assert (again["n_flange"] > 0.0).sum() > 100  # flange contacts are among the compared samples
    assert (again["n_tread"] > 0.0).mean() > 0.5  # and tread contacts (0.74 of the samples seen)
    # the result's fields are those of the recomputation path as well
    reference = twin.contact_outputs(k["qpos"], k["qvel"], k["ctrl"], normal)
    for name in ("wheel_q", "wheel_y", "wheel_fx", "wheel_contact_angle", "wheel_flange", "wheel_friction",
                 "wheel_tangential_ratio"):
        np.testing.assert_array_equal(getattr(result, name), reference[name], err_msg=name)


def test_python_backend_fills_the_same_sensor(twin, flanging_inputs):
    """One forward evaluation per backend at a flanging state: interpreted = compiled to 1e-9 relative
    (the same arithmetic run by two code paths: numba's compiled and CPython's)."""
    m = twin.model
    drive = twin.drive(flanging_inputs)
    d = twin.initial_data(drive)
    twin.set_controls(d, drive.row(500))
    out = {}
    for backend in ("python", "numba"):
        creep.use_backend(backend)
        try:
            d.sensordata[:] = 0.0
            mujoco.mj_forward(m, d)
            out[backend] = recorded_outputs(twin, d.sensordata[None, :])
        finally:
            creep.use_backend("numba")
    for name in creep.WHEEL_OUTPUTS:
        np.testing.assert_allclose(out["python"][name], out["numba"][name], rtol=1e-9, atol=1e-9,
                                   err_msg=name)
    assert out["numba"]["normal"].max() > 1e5 and out["numba"]["n_flange"].max() > 1e4  # a flange contact


def test_replaced_sensor_callback_raises_a_typed_error(twin, flanging_inputs):
    mujoco.set_mjcb_sensor(None)
    try:
        with pytest.raises(creep.CreepCallbackError, match="mjcb_sensor"):
            twin.run_inputs(flanging_inputs)
    finally:
        creep.install()
