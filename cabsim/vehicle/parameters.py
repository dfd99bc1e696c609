"""EP09 parameter set: published data, assumed masses and suspension, and derived contact constants.

Units: SI (m, kg, s, N, rad). Positions are measured from the carbody centre at rail-top level in the
track-following frame (x forward, y left, z up). Every value that is not published EP09 data (total mass,
axle arrangement, wheel diameter, gauge; bogie spacing and wheelbase from the MaSzyna simulator) is an
assumption; the comment beside it says from which comparable vehicle or which target frequency it was
chosen. The same numbers are written into ``models/ep09.xml`` by :mod:`cabsim.vehicle.model_builder`, and
the independent linear model (:mod:`cabsim.vehicle.linear_vertical`) reads them from here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from scipy import special

from cabsim.constants import GRAVITY as GRAVITY  # [m/s²]; model_builder writes it into models/ep09.xml
from cabsim.track.ballasted import ZHAI_2004, BallastedTrack
from cabsim.vehicle import kalker
from cabsim.vehicle.contact.hertz import hertz_stiffness


@dataclass(frozen=True)
class HertzContact:
    """Hertz contact of one wheel on its rail at the static wheel load.

    Attributes
    ----------
    load : float, [N]
        Static normal load of the wheel.
    a, b : float, [m]
        Semi-axes of the contact ellipse: ``a`` along the rolling direction (x), ``b`` lateral (y).
    stiffness : float, [N/m]
        Linearized normal stiffness k_H = dP/dδ = 3/2 P / δ0 of the Hertz law P = C_H δ^(3/2).
    deflection : float, [m]
        Static normal approach δ0 = (P / C_H)^(2/3).
    """

    load: float
    a: float
    b: float
    stiffness: float
    deflection: float


@dataclass(frozen=True)
class KalkerCoefficients:
    """Linear Kalker creep coefficients of one wheel (Kalker 1967 linear theory).

    ``f11 = G a b C11``, ``f22 = G a b C22`` [N]; ``f23 = G (ab)^(3/2) C23`` [N m];
    ``f33 = G (ab)² C33`` [N m²].
    """

    f11: float
    f22: float
    f23: float
    f33: float


def hertz_ellipse(
    load: float, a_curv: float, b_curv: float, young: float, poisson: float
) -> tuple[float, float]:
    """Semi-axes of a Hertz contact ellipse (Johnson, Contact Mechanics, §4.2).

    With the relative curvatures A (rolling direction) < B (lateral), the eccentricity e of the ellipse
    (major semi-axis a along x) solves B/A = ((a/b)² E(e) − K(e)) / (K(e) − E(e)), and
    a³ = 3 P (K − E) / (2 π A E* e²), b = a √(1 − e²), with E* = E / (2 (1 − ν²)) for two equal bodies.

    Parameters
    ----------
    load : float > 0, [N]
    a_curv, b_curv : float > 0, [1/m]
        A = ½ (1/R_wheel,x + 1/R_rail,x), B = ½ (1/R_wheel,y + 1/R_rail,y), with A < B.
    young : float > 0, [Pa]
    poisson : float in [0, 0.5)

    Returns
    -------
    (a [m], b [m])
    """
    from scipy import optimize

    e_star = young / (2.0 * (1.0 - poisson**2))

    def ratio(e: float) -> float:
        m = e * e
        k, ee = special.ellipk(m), special.ellipe(m)
        return ((ee / (1.0 - m)) - k) / (k - ee) - b_curv / a_curv

    ecc = optimize.brentq(ratio, 1e-6, 1.0 - 1e-12, xtol=1e-14)
    m = ecc * ecc
    k, ee = special.ellipk(m), special.ellipe(m)
    a = (3.0 * load * (k - ee) / (2.0 * math.pi * a_curv * e_star * m)) ** (1.0 / 3.0)
    return a, a * math.sqrt(1.0 - m)


@dataclass(frozen=True)
class EP09Parameters:
    """All numbers of the EP09 twin; see the module docstring for the conventions."""

    # --- published data (Wikipedia en/de, enkol.pl; MaSzyna EP09 physics file) ---
    total_mass: float = 83_500.0  # service mass [kg] (Wikipedia, enkol.pl)
    wheel_radius: float = 0.625  # 1250 mm new wheels [m]
    pivot_half_spacing: float = 3.985  # bogie pivot spacing 7.97 m / 2 (MaSzyna value, not confirmed) [m]
    axle_half_spacing: float = 1.6  # bogie wheelbase 3.2 m / 2 (MaSzyna value) [m]
    contact_half_spacing: float = 0.75  # half the distance between the rail contact points (1500 mm) [m]

    # --- masses and inertias: ASSUMED (no public EP09 data) ---
    # wheelset with gear wheel and hollow-shaft drive parts: between China Star (1843 kg) and a
    # heavy locomotive wheelset (~2.5 t)
    wheelset_mass: float = 2_400.0
    wheelset_inertia: tuple[float, float, float] = (1_200.0, 350.0, 1_200.0)  # roll, spin, yaw [kg m²]
    # traction motor rotor and pinion referred to the axle, J_rotor i² with J_rotor ≈ 30 kg m² and a gear
    # ratio i ≈ 3.9 (frame-mounted motors of a 730 kW class): it turns with the wheelset's spin only
    drive_inertia: float = 450.0  # [kg m²]
    # bogie frame with two frame-mounted traction motors: between TRAXX (7 t) and China Star (5.6 t)
    # frame masses plus motors; I from a radius of gyration ≈ 1.05 m (pitch)
    bogie_mass: float = 8_500.0
    bogie_inertia: tuple[float, float, float] = (5_500.0, 9_400.0, 13_000.0)  # roll, pitch, yaw [kg m²]
    # carbody = service mass − 2 bogies − 4 wheelsets (so that the static wheel loads sum to 83.5 t)
    carbody_inertia: tuple[float, float, float] = (80_000.0, 1.1e6, 1.05e6)  # roll, pitch, yaw [kg m²]
    # (pitch radius of gyration 4.4 m, between Eurostar 1.05e6 / 51.5 t and TRAXX 1.56e6 / 54 t;
    #  roll from a 3.0 m × 2.8 m box section)

    # --- heights above rail top [m]: ASSUMED from locomotive drawings of this class ---
    carbody_cg_height: float = 1.75
    bogie_cg_height: float = 0.75
    secondary_height: float = 1.05  # mid-height of the Flexicoil spring groups
    primary_height: float = 0.70  # axlebox springs, just above the axle
    traction_link_height: float = 0.60  # low traction rod at the pivot
    # lateral half-spacings [m]
    secondary_half_width: float = 1.0
    primary_half_width: float = 1.0
    yaw_damper_half_width: float = 1.3

    # --- primary suspension, per axlebox (8 per vehicle): ASSUMED ---
    # vertical: bogie bounce ≈ 7 Hz, pitch ≈ 10 Hz (inside the 7-12 Hz band of comparable Bo'Bo' sets) on
    # the lumped track under each wheel, with a static deflection of 20 mm, locomotive-like stiff primary
    # (China Star 2 × 2.40e6 per wheelset side)
    primary_kz: float = 4.5e6  # [N/m]
    primary_cz: float = 3.0e4  # [N s/m] ζ ≈ 0.2 of the bogie bounce mode
    primary_kx: float = 1.0e7  # Alsthom-type axlebox guide, longitudinal [N/m]: wheelset yaw stiffness
    primary_ky: float = 2.5e6  # lateral [N/m]

    # --- secondary suspension, per spring group (2 per bogie): ASSUMED ---
    # vertical: carbody bounce ≈ 1.4 Hz (top of the 1.1-1.4 Hz band), static deflection ≈ 110 mm
    secondary_kz: float = 1.25e6  # [N/m]
    secondary_cz: float = 5.0e4  # [N s/m], ζ ≈ 0.2 of carbody bounce
    secondary_kx: float = 0.8e6  # Flexicoil shear [N/m] (isotropic in the horizontal plane)
    secondary_ky: float = 0.8e6  # Flexicoil shear [N/m]: carbody lateral and yaw modes near 1 Hz
    secondary_cy: float = 3.0e4  # lateral damper [N s/m]
    yaw_damper_c: float = 2.5e5  # anti-yaw damper, one per side per bogie [N s/m]
    lateral_bumpstop_clearance: float = 0.030  # free lateral play before the bump stop [m]
    traction_link_k: float = 1.0e7  # traction rod with rubber bushes, per bogie [N/m] (≈ 3 Hz surge)
    traction_link_c: float = 2.0e4  # [N s/m]

    # --- track under each wheel: the lumped ballasted track of Zhai et al. (2004), per rail ---
    track: BallastedTrack = ZHAI_2004

    # --- wheel-rail contact ---
    conicity: float = 0.15  # equivalent conicity λ: ASSUMED, worn S1002 / UIC60 1:40 typical
    flange_clearance: float = 0.007  # lateral play to flange contact, each side [m]: ASSUMED
    flange_stiffness: float = 3.0e7  # lateral stiffness of flange + rail [N/m]: ASSUMED
    rail_head_radius: float = 0.30  # UIC60 crown radius [m]
    young: float = 2.1e11  # steel [Pa]
    poisson: float = 0.28  # steel (Hertz ellipse and Kalker coefficients)
    # Kalker C11, C22, C23, C33 [-]: None = C11, C22, C23 from Kalker's Table E.3 for the computed a/b
    # and ν (cabsim.vehicle.kalker), C33 = kalker.C33_CIRCULAR_NU025; a 4-tuple overrides all four
    # (used by tests and sensitivity studies).
    kalker_c: tuple[float, float, float, float] | None = None
    creep_min_speed: float = 10.0  # [m/s] below this the creep damping is evaluated at this speed
    # (explicit Euler stability: 2 f22 h / (m v) < 1; linear creep is not valid near standstill anyway)

    # --- traction and braking at the wheels: ASSUMED ---
    # Every axle is driven and braked (Bo'Bo'): the speed profile's tractive or braking effort
    # (M + Σ J/r0²) dv/dt is shared equally by the four axles as a torque on the wheelset, its reaction on
    # the bogie frame (frame-mounted motors and brake units). A speed controller (the driver or the
    # train control) adds −k_x x − k_v ẋ on the carbody's longitudinal deviation x from the profile:
    # k_x = M_e ω², k_v = 2 ζ M_e ω with ω = 2π speed_control_frequency, ζ = 1 (a train's speed loop
    # settles over tens of seconds), bounded to ± M_e speed_control_limit: the correction a driver
    # brakes or powers beyond the profile to catch up with it (the profile's own effort is bounded by
    # the speed profile's limits, 206 kN tractive effort and 2.5 m/s² braking).
    speed_control_frequency: float = 0.1  # [Hz]
    speed_control_limit: float = 0.3  # [m/s²]
    # Wheel-slip control (anti-slip in traction, wheel-slide protection in braking), per wheelset: the
    # torque is kept in full up to slip_control_start and removed linearly to none at slip_control_end,
    # where the slip is the wheelset's longitudinal creepage in the direction its torque drives it
    # (braking: the wheels turning slower than they roll). ASSUMED band of a slip-regulating control: it
    # lets the wheels slide a few per cent beyond the creep of full adhesion (≈ 1 % on dry rail).
    slip_control_start: float = 0.05  # [-]
    slip_control_end: float = 0.15  # [-]

    # --- driver seat in the front cab (axle-1 end): ASSUMED ---
    # 7.0 m ahead of the carbody centre (cab front wall at 8.37 m), right-hand driving desk, seat
    # reference point 2.45 m above rail top (cab floor ≈ 1.95 m + 0.5 m).
    seat_position: tuple[float, float, float] = (7.0, -0.55, 2.45)

    extra: dict = field(default_factory=dict)

    @property
    def carbody_mass(self) -> float:
        """Carbody mass [kg] = total − 2 bogies − 4 wheelsets."""
        return self.total_mass - 2 * self.bogie_mass - 4 * self.wheelset_mass

    @property
    def static_wheel_load(self) -> float:
        """Static wheel load Q0 = m g / 8 [N] (symmetric vehicle)."""
        return self.total_mass * GRAVITY / 8.0

    @property
    def spin_inertia(self) -> float:
        """Moment of inertia [kg m²] about the axle of a wheelset's spin: wheelset and drive, J."""
        return self.wheelset_inertia[1] + self.drive_inertia

    @property
    def rolling_mass(self) -> float:
        """Mass [kg] the speed profile accelerates: M_e = M + 4 J / r0² (the spinning axles' share)."""
        return self.total_mass + 4.0 * self.spin_inertia / self.wheel_radius**2

    @property
    def secondary_preload(self) -> float:
        """Static load of one secondary spring group [N]."""
        return self.carbody_mass * GRAVITY / 4.0

    @property
    def primary_preload(self) -> float:
        """Static load of one axlebox spring [N]."""
        return (self.carbody_mass / 2.0 + self.bogie_mass) * GRAVITY / 4.0

    @property
    def axle_positions(self) -> tuple[float, float, float, float]:
        """Axle offsets ahead of the carbody centre [m], axle 1 first (leading)."""
        a, w = self.pivot_half_spacing, self.axle_half_spacing
        return (a + w, a - w, -a + w, -a - w)

    @property
    def bogie_positions(self) -> tuple[float, float]:
        """Bogie pivot offsets ahead of the carbody centre [m], front bogie first."""
        return (self.pivot_half_spacing, -self.pivot_half_spacing)

    @property
    def hertz_constant(self) -> float:
        """C_H [N/m^1.5] of the wheel's normal contact N = C_H δ^(3/2) (Johnson, Contact Mechanics, §4.2).

        Relative curvatures A = 1/(2 r0) (rolling direction: the wheel radius, the rail straight) and
        B = 1/(2 R_rail) (lateral: the rail crown radius, the conical tread flat); shear modulus
        E / (2 (1 + ν)).
        """
        g_mod = self.young / (2.0 * (1.0 + self.poisson))
        return hertz_stiffness(0.5 / self.wheel_radius, 0.5 / self.rail_head_radius, g_mod, self.poisson)

    def hertz(self) -> HertzContact:
        """Hertz contact at the static wheel load: ellipse and linearized stiffness."""
        load = self.static_wheel_load
        delta0 = (load / self.hertz_constant) ** (2.0 / 3.0)
        k_h = 1.5 * load / delta0
        # rolling direction: wheel radius (rail straight); lateral: rail crown radius (conical tread flat)
        a, b = hertz_ellipse(
            load, 0.5 / self.wheel_radius, 0.5 / self.rail_head_radius, self.young, self.poisson
        )
        return HertzContact(load=load, a=a, b=b, stiffness=k_h, deflection=delta0)

    def kalker_coefficients(self) -> tuple[float, float, float, float]:
        """Dimensionless C11, C22, C23, C33 in use: Kalker's table at the EP09 ellipse, or the override."""
        if self.kalker_c is not None:
            return tuple(float(c) for c in self.kalker_c)
        h = self.hertz()
        c11, c22, c23 = kalker.creepage_coefficients(h.a, h.b, self.poisson)
        return c11, c22, c23, kalker.C33_CIRCULAR_NU025

    def kalker(self) -> KalkerCoefficients:
        """Linear Kalker coefficients f11, f22, f23, f33 for the static wheel load.

        f11 = G a b C11, f22 = G a b C22, f23 = G (ab)^(3/2) C23, f33 = G (ab)² C33, G = E / (2 (1 + ν)).
        """
        h = self.hertz()
        g_mod = self.young / (2.0 * (1.0 + self.poisson))
        ab = h.a * h.b
        c11, c22, c23, c33 = self.kalker_coefficients()
        return KalkerCoefficients(
            f11=g_mod * ab * c11, f22=g_mod * ab * c22, f23=g_mod * ab**1.5 * c23, f33=g_mod * ab**2 * c33
        )

    @property
    def gravitational_stiffness(self) -> float:
        """Lateral gravitational stiffness of a wheelset K_gy = W λ / b0 [N/m], W = axle load."""
        return 2.0 * self.static_wheel_load * self.conicity / self.contact_half_spacing


EP09 = EP09Parameters()
