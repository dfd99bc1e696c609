"""The per-wheel outputs the creep callback writes each step, and the user sensor that records them.

Block layout (wheel-major, 8 wheels in the order of :data:`cabsim.vehicle.results.WHEELS`, each
:data:`WHEEL_OUTPUTS`): the normal force Q [N] of the vertical contact, then the profile contact's
kernel slots of those names (:data:`cabsim.vehicle.contact.wheelset_kernel.OUT`: forces [N], normal
split [N], contact angles [rad], tangential ratio [-]; 0 with the linear model). The callback
(:func:`cabsim.vehicle.creep.passive_forces`) writes the block into ``userdata``; ``mjcb_sensor``
(:func:`cabsim.vehicle.creep.copy_outputs`) copies it into the user sensor :data:`OUTPUT_SENSOR` at the
acceleration stage, after the passive forces, so ``mujoco.rollout`` returns it with the other sensors.
"""

from __future__ import annotations

import mujoco
import numpy as np

from cabsim.vehicle.contact.wheelset_kernel import OUT as KERNEL_OUT
from cabsim.vehicle.creep_compiled import STAGE_ACC

__all__ = ["N_OUTPUTS", "N_WHEEL_OUTPUTS", "OUTPUT_SENSOR", "WHEEL_OUTPUTS", "sensor_problems",
           "wheel_output_columns"]

#: Per-wheel outputs, in block order.
WHEEL_OUTPUTS = ("normal", "fx", "f_out", "f_up", "n_tread", "n_flange", "angle_tread", "angle_flange",
                 "ratio_max")
N_WHEEL_OUTPUTS = len(WHEEL_OUTPUTS)
N_OUTPUTS = 8 * N_WHEEL_OUTPUTS
#: Name of the user sensor (dimension N_OUTPUTS, stage acc) that receives the outputs block each step.
OUTPUT_SENSOR = "cabsim_wheel_outputs"
#: Kernel slot of each output after the normal force.
KERNEL_SLOTS = tuple(KERNEL_OUT.index(name) for name in WHEEL_OUTPUTS[1:])


def sensor_problems(model: mujoco.MjModel, address: float) -> list[str]:
    """Return the problems of the model's output sensor (empty: none).

    Missing, not a user sensor of dimension N_OUTPUTS at the acceleration stage, or not at the sensordata
    ``address`` the creep numeric names.
    """
    k = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, OUTPUT_SENSOR)
    if k < 0:
        return [f"no user sensor '{OUTPUT_SENSOR}' (the wheel outputs)"]
    if (int(model.sensor_type[k]) != int(mujoco.mjtSensor.mjSENS_USER) or model.sensor_dim[k] != N_OUTPUTS
            or int(model.sensor_needstage[k]) != STAGE_ACC or model.sensor_adr[k] != address):
        return [f"sensor '{OUTPUT_SENSOR}' must be a user sensor of dim {N_OUTPUTS}, needstage acc, at "
                f"the numeric's sensordata address {address:g} (has dim {model.sensor_dim[k]}, address "
                f"{model.sensor_adr[k]})"]
    return []


def wheel_output_columns(address: int) -> dict[str, np.ndarray]:
    """Sensordata columns (8,) of each of :data:`WHEEL_OUTPUTS` for a block at sensordata ``address``."""
    wheel = address + N_WHEEL_OUTPUTS * np.arange(8)
    return {name: wheel + j for j, name in enumerate(WHEEL_OUTPUTS)}
