"""Constants of the wheel-rail callback's model numeric ``cabsim_creep``: creep and vertical contact.

Layout (:data:`LAYOUT_VERSION`): [version, the 11 constants of :class:`CreepParameters` in field order,
the 5 of :class:`~cabsim.vehicle.wheel_rail.vertical.VerticalContactParameters`, the userdata address of
the callback's inputs, that of its wheel outputs, the sensordata address of the wheel-output sensor]
(:mod:`cabsim.vehicle.creep`).
"""

from __future__ import annotations

from dataclasses import astuple, dataclass

import mujoco
import numpy as np

from cabsim.vehicle.parameters import EP09, EP09Parameters
from cabsim.vehicle.wheel_rail.vertical import VerticalContactParameters

__all__ = ["CREEP_NUMERIC", "INPUT_ADDRESS", "LAYOUT_VERSION", "NUMERIC_SIZE", "N_CREEP", "N_VERTICAL",
           "OUTPUT_ADDRESS", "SENSOR_ADDRESS", "CreepParameters", "vertical_parameters"]

#: Name of the model's custom numeric holding the creep constants (the marker the callback looks for).
CREEP_NUMERIC = "cabsim_creep"
#: Version of the numeric's layout: [version, 11 creep constants (CreepParameters order), 5 vertical
#: contact constants (VerticalContactParameters order), userdata address of the inputs, userdata address
#: of the wheel outputs, sensordata address of the wheel-output sensor (both −1: no outputs)].
LAYOUT_VERSION = 3.0
N_CREEP = 11
N_VERTICAL = 5
NUMERIC_SIZE = 4 + N_CREEP + N_VERTICAL
#: numeric indices of the three addresses
INPUT_ADDRESS, OUTPUT_ADDRESS, SENSOR_ADDRESS = 1 + N_CREEP + N_VERTICAL, 2 + N_CREEP + N_VERTICAL, \
    3 + N_CREEP + N_VERTICAL


@dataclass(frozen=True)
class CreepParameters:
    """Constants of the lateral wheel-rail model (one wheelset); units in the field comments."""

    f11: float  # [N]
    f22: float  # [N]
    f23: float  # [N m]
    f33: float  # [N m²]
    conicity: float  # λ [-]
    wheel_radius: float  # r0 [m]
    contact_half_spacing: float  # b0 [m]
    gravitational_stiffness: float  # K_gy [N/m]
    flange_stiffness: float  # k_f [N/m]
    flange_clearance: float  # c [m]
    min_speed: float  # v_min [m/s]

    @classmethod
    def from_parameters(cls, p: EP09Parameters = EP09) -> CreepParameters:
        """Kalker coefficients and wheelset constants of the EP09 parameter set."""
        k = p.kalker()
        return cls(
            float(k.f11),
            float(k.f22),
            float(k.f23),
            float(k.f33),
            p.conicity,
            p.wheel_radius,
            p.contact_half_spacing,
            p.gravitational_stiffness,
            p.flange_stiffness,
            p.flange_clearance,
            p.creep_min_speed,
        )

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> CreepParameters:
        """Read the constants from the model's ``cabsim_creep`` numeric (after :func:`check_model`)."""
        return cls(*(float(x) for x in model.numeric(CREEP_NUMERIC).data[1 : 1 + N_CREEP]))

    def as_array(self) -> np.ndarray:
        """Return the 11 constants in field order (the order of the model numeric)."""
        return np.array(astuple(self), dtype=np.float64)

    def numeric(self, vertical: VerticalContactParameters, userdata_address: int = 0,
                output_address: int = -1, sensor_address: int = -1) -> list[float]:
        """Return the numeric: [LAYOUT_VERSION, 11 constants, 5 vertical constants, the three addresses].

        Addresses: userdata index of the inputs, userdata index of the outputs block and sensordata index
        of the user sensor :data:`cabsim.vehicle.creep.OUTPUT_SENSOR` (−1, −1: the callback writes no
        outputs).
        """
        return [LAYOUT_VERSION, *astuple(self), *astuple(vertical), float(userdata_address),
                float(output_address), float(sensor_address)]


def vertical_parameters(
    model_or_parameters: mujoco.MjModel | EP09Parameters = EP09,
) -> VerticalContactParameters:
    """Return the vertical contact constants of an EP09 parameter set, or read them from a model's numeric."""
    if isinstance(model_or_parameters, mujoco.MjModel):
        data = model_or_parameters.numeric(CREEP_NUMERIC).data
        return VerticalContactParameters(*(float(x) for x in data[1 + N_CREEP : 1 + N_CREEP + N_VERTICAL]))
    p = model_or_parameters
    return VerticalContactParameters.from_values(
        p.hertz_constant, p.static_wheel_load, p.track.pad_stiffness, p.track.pad_damping
    )
