"""Kalker's FASTSIM: tangential tractions and forces in an elliptical contact with creepage and spin.

J. J. Kalker, "A fast algorithm for the simplified theory of rolling contact", *Vehicle System Dynamics*
11(1), 1982. The contact ellipse (semi-axes a along the rolling direction x, b laterally) is covered by
strips y = const; along each strip, from the leading edge x = a√(1 − y²/b²) backwards, the traction that
keeps the surface in adhesion grows by

    dp_x = −(ξ/L1 − φ y/L3) dx,   dp_y = −(η/L2 + φ x/L3) dx,

with the flexibilities L1 = 8a/(3 G C11), L2 = 8a/(3 G C22), L3 = π a √(a/b) / (4 G C23) (Kalker's
coefficients C_ij, :mod:`cabsim.vehicle.kalker`) and the creepages ξ (longitudinal), η (lateral) [-] and
spin φ [1/m]. Where |p| exceeds the traction bound μ p_z with the parabolic pressure of the simplified
theory, p_z = 2N/(π a b) (1 − x²/a² − y²/b²), p is scaled back onto the bound (slip). F = ∫∫ p dA.

For small creepage the forces tend to Kalker's linear theory, F_x = −G a b C11 ξ,
F_y = −G a b C22 η − G (ab)^(3/2) C23 φ; for large creepage |F| → μN. Forces act on the body whose slip
the creepages describe, opposing it. Compiled with numba (``nopython``) so the same function can run
inside compiled callbacks.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def _element(px, py, dpx, dpy, bound, limit):
    """Traction (p_x, p_y) [Pa] after one element of a strip.

    The adhesion increment −(dpx, dpy) [Pa], then, where |p|² exceeds ``limit`` = bound², p scaled back
    onto the traction bound [Pa] (slip).
    """
    px -= dpx
    py -= dpy
    square = px * px + py * py
    if square > limit:
        scale = bound / math.sqrt(square)
        px *= scale
        py *= scale
    return px, py


@numba.njit(cache=True, fastmath=False)
def fastsim(a: float, b: float, xi: float, eta: float, phi: float, c11: float, c22: float, c23: float,
            shear_modulus: float, mu: float, normal_force: float, nx: int, ny: int) -> tuple[float, float]:
    """Tangential force (F_x, F_y) [N] in an elliptical contact by Kalker's FASTSIM.

    Parameters
    ----------
    a, b : float > 0 [m]
        Semi-axes along the rolling direction and laterally.
    xi, eta : float [-]
        Longitudinal and lateral creepage (slip velocity / rolling speed).
    phi : float [1/m]
        Spin creepage.
    c11, c22, c23 : float [-]
        Kalker's coefficients for a/b and ν.
    shear_modulus : float [Pa]
    mu : float [-]
        Coefficient of friction.
    normal_force : float [N]
    nx, ny : int
        Elements along x per strip and number of strips (≥ 2 each).

    Returns
    -------
    (F_x, F_y) : tuple of float [N]
    """
    if normal_force <= 0.0 or a <= 0.0 or b <= 0.0:
        return 0.0, 0.0
    # per unit length along x the adhesion increments ξ/L1 − φ y/L3 and η/L2 + φ x/L3, with
    # 1/L1 = 3 G C11/(8a), 1/L2 = 3 G C22/(8a), 1/L3 = 4 G C23 √(b/a)/(π a); the bound μ p0 (1 − x²/a² −
    # y²/b²), p0 = 2N/(π a b); a point slips where |p|² exceeds the bound squared (one square root per
    # slipping element)
    inv_a = 1.0 / a
    inv_b = 1.0 / b
    g = shear_modulus * inv_a
    kx = 0.375 * g * c11 * xi
    ky = 0.375 * g * c22 * eta
    ks = (4.0 / math.pi) * g * c23 * math.sqrt(b * inv_a) * phi
    bound0 = mu * (2.0 / math.pi) * normal_force * inv_a * inv_b
    inv_a2 = inv_a * inv_a
    dy = b * (2.0 / ny)
    two_nx = 2.0 / nx
    fx = 0.0
    fy = 0.0
    # strips in mirror pairs y, −y (same length, bound and lateral spin increment; only the
    # longitudinal spin term −φ y/L3 differs): two independent chains per pass; an odd ny's middle
    # strip (y = 0) alone
    for j in range((ny + 1) // 2):
        y = -b + (j + 0.5) * dy
        yb = y * inv_b
        rest = 1.0 - yb * yb
        ay = a * math.sqrt(max(0.0, rest))
        if ay <= 0.0:
            continue
        dx = ay * two_nx
        mirrored = 2 * j + 1 < ny
        dpx = (kx - ks * y) * dx
        dpx_m = (kx + ks * y) * dx
        kyd = ky * dx
        ksd = ks * dx
        half = 0.5 * dx
        px = 0.0
        py = 0.0
        sx = 0.0
        sy = 0.0
        px_m = 0.0
        py_m = 0.0
        sx_m = 0.0
        sy_m = 0.0
        # the strip's trailing element ends on the ellipse's edge, where the bound is 0: it carries no
        # traction (exactly, whatever the creepage), so the strip's sum stops before it; every other
        # element ends inside the ellipse (bound > 0)
        for i in range(nx - 1):
            x_back = ay - (i + 1.0) * dx
            lateral = kyd + ksd * (x_back + half)
            bound = bound0 * (rest - x_back * x_back * inv_a2)
            limit = bound * bound
            px, py = _element(px, py, dpx, lateral, bound, limit)
            sx += px
            sy += py
            px_m, py_m = _element(px_m, py_m, dpx_m, lateral, bound, limit)
            sx_m += px_m
            sy_m += py_m
        if mirrored:
            sx += sx_m
            sy += sy_m
        fx += sx * dx
        fy += sy * dx
    return fx * dy, fy * dy


def fastsim_forces(a: float, b: float, xi: float, eta: float, phi: float,
                   coefficients: tuple[float, float, float],
                   shear_modulus: float, mu: float, normal_force: float, nx: int = 40,
                   ny: int = 40) -> np.ndarray:
    """Python-side wrapper of :func:`fastsim`: returns ``array([F_x, F_y])`` [N]."""
    c11, c22, c23 = coefficients
    fx, fy = fastsim(float(a), float(b), float(xi), float(eta), float(phi), float(c11), float(c22),
                     float(c23),
                     float(shear_modulus), float(mu), float(normal_force), int(nx), int(ny))
    return np.array([fx, fy])
