r"""Vertical wheel-rail contact: nonlinear Hertz in series with the rail pad of the lumped track.

Each wheel rests on a massless rail head; the rail head sits on the rail pad (k_p, c_p) over the
sleeper of its own lumped ballasted track (:mod:`cabsim.track.ballasted`; the rail's mass is lumped into
the sleeper). With the positions measured from static equilibrium (z up):

    w  = z_c − r                 contact point of the wheel z_c relative to the rail irregularity r [m]
    δ  = δ0 + z_h − w            Hertz approach (z_h: rail head), δ0 = (Q0 / C_H)^(2/3)
    N  = C_H max(δ, 0)^(3/2)     Hertz (unilateral), C_H from the wheel and rail radii [N/m^1.5]
    N  = Q0 − k_p (z_h − z_s) − c_p (ż_h − ż_s)      rail pad (preload Q0), z_s: sleeper

The rail head has no mass, so these two forces balance at every instant. The pad damper makes the balance a
first-order equation in z_h with the time constant c_p / (k_p + k_H) ≈ 50 µs, ten times shorter than the
twin's 0.5 ms step, so it is taken quasi-statically (first order in that time constant):

- spring balance (c_p = 0): with x = √δ, C_H x³ + k_p x² = R, R = Q0 + k_p (z_s − w + δ0). For R ≤ 0 the
  wheel is off the rail (N⁰ = 0); otherwise the one positive root is found by Newton's method started at
  the smaller of the upper bounds (R/C_H)^(1/3), (R/k_p)^(1/2): on this convex, increasing cubic the
  iterates decrease monotonically to the root (no state kept between steps); since f''/(2 f') ≤ 1/x
  the error after a step s is below s²/x, so a step below 1e-7 x ends it at 1e-14 x;
- pad damper, seen through the Hertz spring: N = max(0, N⁰ − c_p β² (ẇ − ż_s)), β = k_t / (k_t + k_p),
  k_t = dN⁰/dδ = 3/2 C_H √δ (β = 0 off the rail).

For small motions this is the series element k_t k_p / (k_t + k_p) with damping c_p β², the low-frequency
form of the exact series impedance k_t (k_p + iω c_p) / (k_t + k_p + iω c_p) that the independent linear
model (:mod:`cabsim.vehicle.linear_vertical`) uses; the two differ by ω c_p / (k_t + k_p) (0.6 % at 20 Hz).
"""

from __future__ import annotations

import math
from dataclasses import astuple, dataclass

import numba
import numpy as np

__all__ = ["VerticalContactParameters", "normal_force", "normal_forces", "spring_force", "spring_forces"]

#: Newton iterations at most (the root is found to 1e-14 relative in 3-4).
MAX_NEWTON = 40
#: Relative step [-] that ends the Newton iteration: with f = C_H x³ + k_p x² − R, f''/(2 f') ≤ 1/x, so
#: the error after a step s from above the root is below s²/x, here 1e-14 x.
STOP_STEP = 1e-7


@dataclass(frozen=True)
class VerticalContactParameters:
    """Constants of the vertical contact of one wheel (units in the field comments)."""

    hertz_constant: float  # C_H [N/m^1.5]
    static_approach: float  # δ0 = (Q0 / C_H)^(2/3) [m]
    static_load: float  # Q0 [N]
    pad_stiffness: float  # k_p [N/m]
    pad_damping: float  # c_p [N s/m]

    @classmethod
    def from_values(cls, hertz_constant: float, static_load: float, pad_stiffness: float,
                    pad_damping: float) -> VerticalContactParameters:
        """Constants from C_H [N/m^1.5], Q0 [N] and the pad k_p [N/m], c_p [N s/m] (δ0 derived)."""
        return cls(hertz_constant, (static_load / hertz_constant) ** (2.0 / 3.0), static_load, pad_stiffness,
                   pad_damping)  # fmt: skip

    def as_array(self) -> np.ndarray:
        """Return the 5 constants in field order (the order of the model numeric)."""
        return np.array(astuple(self), dtype=np.float64)

    @property
    def linear_stiffness(self) -> float:
        """Tangent Hertz stiffness at Q0, k_t = 3/2 Q0 / δ0 [N/m]."""
        return 1.5 * self.static_load / self.static_approach


@numba.njit(cache=True)
def spring_force(cv, w, zs):
    """Return (N⁰ [N], δ [m]) of the spring balance C_H x³ + k_p x² = R, x = √δ (module docstring).

    ``cv``: the 5 constants of :class:`VerticalContactParameters`; w = z_c − r [m], sleeper z_s [m].
    """
    ch, d0, q0, kp = cv[0], cv[1], cv[2], cv[3]
    rhs = q0 + kp * (zs - w + d0)
    if rhs <= 0.0:
        return 0.0, 0.0
    x = min((rhs / ch) ** (1.0 / 3.0), math.sqrt(rhs / kp))
    for _ in range(MAX_NEWTON):
        step = (ch * x * x * x + kp * x * x - rhs) / (3.0 * ch * x * x + 2.0 * kp * x)
        x -= step
        if step <= STOP_STEP * x:  # Newton's error after it is below step²/x ≤ 1e-14 x (module doc)
            break
    return ch * x * x * x, x * x


@numba.njit(cache=True)
def normal_force(cv, w, wd, zs, zsd):
    """Return (N [N], δ [m]) of one wheel (module docstring): :func:`spring_force` and the pad damper.

    ``cv``: the 5 constants of :class:`VerticalContactParameters`; w = z_c − r [m], ẇ [m/s], sleeper
    z_s [m], ż_s [m/s].
    """
    n0, delta = spring_force(cv, w, zs)
    if n0 == 0.0:
        return 0.0, 0.0
    kp, cp = cv[3], cv[4]
    kt = 1.5 * cv[0] * math.sqrt(delta)
    beta = kt / (kt + kp)
    n = n0 - cp * beta * beta * (wd - zsd)
    return (n if n > 0.0 else 0.0), delta


@numba.njit(cache=True)
def _normal_many(cv, w, wd, zs, zsd):
    out = np.empty((2, w.size))
    for k in range(w.size):
        out[0, k], out[1, k] = normal_force(cv, w[k], wd[k], zs[k], zsd[k])
    return out


def normal_forces(cv: VerticalContactParameters, w, wd, zs, zsd) -> tuple[np.ndarray, np.ndarray]:
    """:func:`normal_force` for arrays (broadcast): returns (N [N], δ [m]) in the broadcast shape."""
    args = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (w, wd, zs, zsd)))
    shape = args[0].shape
    n, delta = _normal_many(cv.as_array(), *(np.ascontiguousarray(a).ravel() for a in args))
    return n.reshape(shape), delta.reshape(shape)


def spring_forces(cv: VerticalContactParameters, w, zs) -> tuple[np.ndarray, np.ndarray]:
    """:func:`spring_force` (no pad damper) for arrays: returns (N⁰ [N], δ [m]) in the broadcast shape."""
    return normal_forces(cv, w, 0.0, zs, 0.0)
