"""Parts of the contact model against closed forms: profile reader flags, Hertz, FASTSIM, conicity."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cabsim.errors import InputError
from cabsim.vehicle.contact import ContactPair, Profile, equivalent_conicity, read_profile
from cabsim.vehicle.contact.fastsim import fastsim_forces
from cabsim.vehicle.contact.hertz import contact_modulus, hertz_ellipse
from cabsim.vehicle.kalker import creepage_coefficients

G, NU = 82e9, 0.28


def write_profile(path: Path, points, *, mirror: int = 0, inversion: int = 0, unit: float = 1000.0,
                  kind: int = 1) -> Path:
    rows = "\n".join(f"{y:.9e} {z:.9e}" for y, z in points)
    path.write_text(f"""header.begin
  type = {kind}  ! profile kind
header.end
spline.begin
  mirror.y = {mirror}
  inversion = {inversion}
  units.len.f = {unit}
  point.begin
  ! y z
{rows}
  point.end
spline.end
""")
    return path


def test_reader_applies_units_mirror_and_inversion(tmp_path: Path) -> None:
    points = [(1.0, 0.5), (2.0, 0.25), (3.0, 0.0)]
    plain = read_profile(write_profile(tmp_path / "a.prw", points))
    assert plain.kind == "wheel"
    np.testing.assert_allclose(plain.y, [1e-3, 2e-3, 3e-3])
    np.testing.assert_allclose(plain.z, [5e-4, 2.5e-4, 0.0])
    flipped = read_profile(write_profile(tmp_path / "b.prw", points, mirror=1, inversion=1, unit=1.0))
    np.testing.assert_allclose(flipped.y, [-3.0, -2.0, -1.0])
    np.testing.assert_allclose(flipped.z, [0.0, 0.25, 0.5])


def test_reader_names_bad_rows(tmp_path: Path) -> None:
    path = write_profile(tmp_path / "c.prr", [(1.0, 0.0), (2.0, 0.0), (3.0, 0.0)], kind=0)
    path.write_text(path.read_text().replace("3.000000000e+00 0.000000000e+00", "3.0 x"))
    with pytest.raises(InputError, match="line"):
        read_profile(path)


def test_hertz_circle_matches_closed_form() -> None:
    """Equal curvatures: a = b = (3 N R / (4 E*))^(1/3), δ = a²/R with 1/R = A + B."""
    radius = 0.3
    h = hertz_ellipse(0.5 / radius, 0.5 / radius, 1e4, G, NU)
    a = (3 * 1e4 * radius / (4 * contact_modulus(G, NU))) ** (1 / 3)
    assert h.a == pytest.approx(a, rel=1e-9) and h.b == pytest.approx(a, rel=1e-9)
    assert h.approach == pytest.approx(a**2 / radius, rel=1e-9)


def test_hertz_ellipse_long_axis_along_smaller_curvature() -> None:
    h = hertz_ellipse(1 / (2 * 0.46), 1 / (2 * 0.3), 1e4, G, NU)
    assert h.a > h.b
    assert h.peak_pressure == pytest.approx(1.5 * 1e4 / (math.pi * h.a * h.b))
    swapped = hertz_ellipse(1 / (2 * 0.3), 1 / (2 * 0.46), 1e4, G, NU)
    assert swapped.a == pytest.approx(h.b) and swapped.b == pytest.approx(h.a)


@pytest.fixture(scope="module")
def patch():
    h = hertz_ellipse(1 / (2 * 0.46), 1 / (2 * 0.3), 1e4, G, NU)
    return h.a, h.b, creepage_coefficients(h.a, h.b, NU)


def test_fastsim_linear_limit(patch) -> None:
    """Tiny creepage: Kalker's linear theory (FASTSIM's flexibilities are chosen to reproduce it; 2 % is
    the discretisation with 60 × 60 elements)."""
    a, b, (c11, c22, c23) = patch
    fx, _ = fastsim_forces(a, b, 1e-6, 0, 0, (c11, c22, c23), G, 0.3, 1e4, 60, 60)
    _, fy = fastsim_forces(a, b, 0, 1e-6, 0, (c11, c22, c23), G, 0.3, 1e4, 60, 60)
    _, fspin = fastsim_forces(a, b, 0, 0, 1e-4, (c11, c22, c23), G, 0.3, 1e4, 60, 60)
    assert fx == pytest.approx(-G * a * b * c11 * 1e-6, rel=0.02)
    assert fy == pytest.approx(-G * a * b * c22 * 1e-6, rel=0.02)
    assert fspin == pytest.approx(-G * (a * b) ** 1.5 * c23 * 1e-4, rel=0.02)


def test_fastsim_saturates_at_mu_n(patch) -> None:
    """Large creepage: |F| → μN, directed along (ξ/L1, η/L2), i.e. F_x/F_y = C11/C22 for ξ = η."""
    a, b, coefficients = patch
    force = fastsim_forces(a, b, 0.05, 0.05, 0, coefficients, G, 0.3, 1e4, 60, 60)
    assert np.hypot(*force) == pytest.approx(0.3 * 1e4, rel=0.01)
    assert force[0] / force[1] == pytest.approx(coefficients[0] / coefficients[1], rel=1e-9)


def strip_by_strip_fastsim(a, b, xi, eta, phi, c11, c22, c23, mu, normal, nx, ny):
    """FASTSIM written out strip after strip from Kalker (1982): the reference for the compiled loop."""
    l1, l2 = 8 * a / (3 * G * c11), 8 * a / (3 * G * c22)
    l3 = math.pi * a * math.sqrt(a / b) / (4 * G * c23)
    p0 = 2 * normal / (math.pi * a * b)
    dy = 2 * b / ny
    fx = fy = 0.0
    for j in range(ny):
        y = -b + (j + 0.5) * dy
        ay = a * math.sqrt(1 - (y / b) ** 2)
        dx = 2 * ay / nx
        px = py = 0.0
        for i in range(nx - 1):  # the trailing element ends on the edge: no traction
            x_back = ay - (i + 1) * dx
            px -= (xi / l1 - phi * y / l3) * dx
            py -= (eta / l2 + phi * (x_back + dx / 2) / l3) * dx
            bound = mu * p0 * (1 - (x_back / a) ** 2 - (y / b) ** 2)
            size = math.hypot(px, py)
            if size > bound:
                px, py = px * bound / size, py * bound / size
            fx += px * dx * dy
            fy += py * dx * dy
    return fx, fy


@pytest.mark.parametrize("ny", [5, 6, 7, 30])
def test_fastsim_equals_the_strip_by_strip_algorithm(patch, ny: int) -> None:
    """The compiled FASTSIM (strips walked in mirror pairs ±y, an odd count's middle strip alone) gives
    the forces of the plain strip-by-strip loop, with spin (the pairs' longitudinal terms differ) and in
    partial slip, to 1e-12 of μN."""
    a, b, (c11, c22, c23) = patch
    for xi, eta, phi in [(1e-4, 2e-4, 0.0), (-3e-4, 1e-3, 0.4), (2e-3, -5e-4, -1.0), (0.0, 0.0, 0.8)]:
        got = fastsim_forces(a, b, xi, eta, phi, (c11, c22, c23), G, 0.3, 1e4, 8, ny)
        want = strip_by_strip_fastsim(a, b, xi, eta, phi, c11, c22, c23, 0.3, 1e4, 8, ny)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * 0.3 * 1e4)


def test_conical_wheel_has_its_cone_angle_as_conicity() -> None:
    """A 1:20 cone (λ = 0.05) on a circular crown R_r = 0.3 m: rigid kinematics, closed form.

    Shifting the wheelset by y moves each wheel's contact by y along the cone; the roll φ = Δr/(2 l0)
    (l0 half the distance of the contact points) tilts the wheels, moving both contacts a further
    (R_r + r0) φ the same way. So Δr = 2λ (y + (R_r + r0) Δr/(2 l0)), i.e. the conicity is
    λ / (1 − λ (R_r + r0)/l0) at every amplitude (0.0527 here; 0.05 if the roll were ignored).
    """
    wy = np.linspace(-0.07, 0.06, 1301)
    wheel = Profile(y=wy, z=-0.05 * wy, kind="wheel", name="cone")
    ry = np.linspace(-0.036, 0.036, 721)
    rail = Profile(y=ry, z=0.3 - np.sqrt(0.3**2 - ry**2), kind="rail", name="crown")
    # steep gauge face so the gauge point exists
    rail = Profile(y=np.concatenate(([-0.0362], ry)), z=np.concatenate(([0.03], rail.z)), kind="rail",
                   name="crown")
    pair = ContactPair(wheel, rail, gauge=1.435, flange_back_spacing=1.360, nominal_radius=0.46)
    l0 = pair.placement.rail_origin - 0.3 * math.sin(math.atan(0.05))
    expected = 0.05 / (1.0 - 0.05 * (0.3 + 0.46) / l0)
    np.testing.assert_allclose(equivalent_conicity(pair, [0.002, 0.004]), expected, rtol=0.01)


def test_bad_geometry_names_fields() -> None:
    profile = Profile(y=np.array([0.0, 1.0, 2.0]), z=np.zeros(3), kind="wheel", name="w")
    with pytest.raises(InputError) as error:
        ContactPair(profile, profile, gauge=-1.0, flange_back_spacing=float("nan"), nominal_radius=0.46)
    assert "gauge" in str(error.value) and "flange_back_spacing" in str(error.value)
