import numpy as np
import pytest

from cabsim.vehicle import Twin, synthetic_inputs


@pytest.fixture(scope="session")
def twin():
    return Twin.load()


def smooth_ramp(s, length):
    x = np.clip(s / length, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def multisine(amplitude):
    """Deterministic multi-sine profiles prof(k, s) [m] (k = 0-3: two vertical, two lateral), 3-60 m waves.

    Six sines per profile (seed 7) of amplitude ``amplitude`` / 3 [m] each.
    """
    rng = np.random.default_rng(7)
    waves = rng.uniform(3.0, 60.0, size=(4, 6))
    phases = rng.uniform(0, 2 * np.pi, size=(4, 6))

    def prof(k, s):
        return amplitude * np.sum(np.sin(2 * np.pi * s[:, None] / waves[k] + phases[k]), axis=1) / 3

    return prof


@pytest.fixture(scope="session")
def rough_inputs(twin):
    """3 s at 160 km/h over a deterministic multi-sine irregularity on all four rails."""
    prof = multisine(1.5e-3)
    return synthetic_inputs(
        duration=3.0,
        dt=0.001,
        speed=160 / 3.6,
        axle_positions=twin.axle_positions,
        z_rail=lambda w, s: prof(w % 2, s),
        y_rail=lambda w, s: prof(2 + w % 2, s),
    )
