"""Write ``models/ep09.xml`` from :mod:`cabsim.vehicle.parameters`.

Run: ``python -m cabsim.vehicle.model_builder``.

The model is linear in its suspension by construction: every spring, damper and contact element is a
MuJoCo *fixed tendon*, a linear combination of the joint coordinates that gives the small-angle
deflection of the element at its real position. For an attachment point p (relative to a body's centre
of mass) the displacement of the point is u = r + θ × p, i.e.

    u_x = x + θ_y p_z − θ_z p_y,   u_y = y + θ_z p_x − θ_x p_z,   u_z = z + θ_x p_y − θ_y p_x,

and the element deflection is d · (u_A − u_B) for direction d. Each body is a child of the world (the
track-following frame) with slide and hinge joints at its centre of mass, so (x, y, z, θ_x, θ_y, θ_z)
are absolute small-motion coordinates. Preloads are tendon spring lengths, so that ``qpos = 0`` is the
static equilibrium on straight, level track (keyframe ``home``).
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass

from cabsim.paths import MODELS_DIR
from cabsim.vehicle import creep
from cabsim.vehicle.contact.wheelset import CONTACT_NUMERIC, contact_numeric
from cabsim.vehicle.parameters import EP09, GRAVITY, EP09Parameters
from cabsim.vehicle.results import WHEELS
from cabsim.vehicle.wheel_rail.traction import DRIVE_NUMERIC, drive_numeric

SIDES = (("left", 1.0), ("right", -1.0))


@dataclass(frozen=True)
class Body:
    """A rigid body of the twin: name, centre of mass [m] and its joints (name suffix, kind, axis)."""

    name: str
    pos: tuple[float, float, float]
    joints: tuple[str, ...]  # subset of x y z roll pitch yaw, and spin (a wheelset about its axle)


#: Drawing depths [m] below rail top of the lumped track masses (visual only: they move vertically).
SLEEPER_DEPTH, BALLAST_DEPTH = 0.25, 0.55


def bodies(p: EP09Parameters) -> list[Body]:
    """List the bodies: carbody (6 DOF), 2 bogies (6 DOF), 4 wheelsets (x, y, z, roll, yaw, spin), track.

    A wheelset's spin hinge turns it about its axle relative to rolling at the frame's speed; it takes
    part in no suspension element (the axleboxes do not turn with the wheels).

    Under each of the 8 wheels its lumped track: sleeper (rail + half-sleeper) and ballast mass (z each).
    """
    out = [Body("carbody", (0.0, 0.0, p.carbody_cg_height), ("x", "y", "z", "roll", "pitch", "yaw"))]
    for i, xb in enumerate(p.bogie_positions, start=1):
        out.append(Body(f"bogie_{i}", (xb, 0.0, p.bogie_cg_height), ("x", "y", "z", "roll", "pitch", "yaw")))
    for i, xa in enumerate(p.axle_positions, start=1):
        out.append(Body(f"wheelset_{i}", (xa, 0.0, p.wheel_radius), ("x", "y", "z", "roll", "yaw", "spin")))
    for i, xa in enumerate(p.axle_positions, start=1):
        for side, sgn in SIDES:
            y = sgn * p.contact_half_spacing
            out.append(Body(f"track_{i}_{side}_sleeper", (xa, y, -SLEEPER_DEPTH), ("z",)))
            out.append(Body(f"track_{i}_{side}_ballast", (xa, y, -BALLAST_DEPTH), ("z",)))
    return out


def point_coefficients(body: Body, point: tuple[float, float, float], direction: int) -> dict[str, float]:
    """Joint coefficients of the small displacement of ``point`` (world, at rest) along axis ``direction``.

    Implements u = r + θ × p with p = point − body centre (module docstring).
    """
    px, py, pz = (point[k] - body.pos[k] for k in range(3))
    terms = {
        0: {"x": 1.0, "pitch": pz, "yaw": -py},
        1: {"y": 1.0, "yaw": px, "roll": -pz},
        2: {"z": 1.0, "roll": py, "pitch": -px},
    }[direction]
    return {f"{body.name}_{j}": c for j, c in terms.items() if j in body.joints and c != 0.0}


def element_coefficients(a: Body, b: Body | None, point, direction: int) -> dict[str, float]:
    """Coefficients of d · (u_a − u_b) at ``point``; ``b=None`` for an element to the track."""
    coef = dict(point_coefficients(a, point, direction))
    if b is not None:
        for k, v in point_coefficients(b, point, direction).items():
            coef[k] = coef.get(k, 0.0) - v
    return coef


def _fixed(name: str, cls: str, coef: dict[str, float], extra: str = "") -> str:
    rows = "".join(f'\n      <joint joint="{j}" coef="{c:.6g}"/>' for j, c in coef.items())
    return f'    <fixed name="{name}" class="{cls}"{extra}>{rows}\n    </fixed>'


def tendon_table(p: EP09Parameters = EP09) -> list[tuple[str, str, dict[str, float], str]]:
    """All fixed tendons as (name, default class, coefficients, extra attributes)."""
    bs = {b.name: b for b in bodies(p)}
    cb = bs["carbody"]
    out: list[tuple[str, str, dict[str, float], str]] = []
    for i, xb in enumerate(p.bogie_positions, start=1):
        bg = bs[f"bogie_{i}"]
        for side, sgn in SIDES:
            pt = (xb, sgn * p.secondary_half_width, p.secondary_height)
            for d, axis in enumerate("xyz"):
                extra = ""
                if axis == "z":
                    extra = f' springlength="{p.secondary_preload / p.secondary_kz!r}"'
                out.append(
                    (
                        f"secondary_{i}_{side}_{axis}",
                        f"secondary_{axis}",
                        element_coefficients(cb, bg, pt, d),
                        extra,
                    )
                )
            pt = (xb, sgn * p.yaw_damper_half_width, p.secondary_height)
            out.append((f"yaw_damper_{i}_{side}", "yaw_damper", element_coefficients(cb, bg, pt, 0), ""))
        pt = (xb, 0.0, p.traction_link_height)
        out.append((f"traction_link_{i}", "traction_link", element_coefficients(cb, bg, pt, 0), ""))
        pt = (xb, 0.0, p.secondary_height)
        out.append((f"lateral_bumpstop_{i}", "lateral_bumpstop", element_coefficients(cb, bg, pt, 1), ""))
    for i, xa in enumerate(p.axle_positions, start=1):
        ws = bs[f"wheelset_{i}"]
        bg = bs["bogie_1" if i <= 2 else "bogie_2"]
        for side, sgn in SIDES:
            pt = (xa, sgn * p.primary_half_width, p.primary_height)
            for d, axis in enumerate("xyz"):
                extra = ""
                if axis == "z":
                    extra = f' springlength="{p.primary_preload / p.primary_kz!r}"'
                out.append(
                    (
                        f"primary_{i}_{side}_{axis}",
                        f"primary_{axis}",
                        element_coefficients(bg, ws, pt, d),
                        extra,
                    )
                )
    # lumped track under each wheel: ballast spring (sleeper − ballast mass), subgrade spring (ballast
    # mass − ground); springlength = static load / k: the wheel load plus the weight of the masses above
    t = p.track
    q0 = p.static_wheel_load
    for i in range(1, 5):
        for side, _ in SIDES:
            sl, bl = f"track_{i}_{side}_sleeper", f"track_{i}_{side}_ballast"
            load = q0 + (t.rail_mass + t.sleeper_mass) * GRAVITY
            out.append((f"track_{i}_{side}_ballast", "track_ballast", {f"{sl}_z": 1.0, f"{bl}_z": -1.0},
                        f' springlength="{load / t.ballast_stiffness!r}"'))  # fmt: skip
            load += t.ballast_mass * GRAVITY
            out.append((f"track_{i}_{side}_subgrade", "track_subgrade", {f"{bl}_z": 1.0},
                        f' springlength="{load / t.subgrade_stiffness!r}"'))  # fmt: skip
    return out


def _inertial(mass: float, inertia) -> str:
    diag = " ".join(f"{i:.6g}" for i in inertia)
    return f'<inertial pos="0 0 0" mass="{mass:.6g}" diaginertia="{diag}"/>'


def _joints(body: Body) -> str:
    axes = {
        "x": ("slide", "1 0 0"),
        "y": ("slide", "0 1 0"),
        "z": ("slide", "0 0 1"),
        "roll": ("hinge", "1 0 0"),
        "pitch": ("hinge", "0 1 0"),
        "yaw": ("hinge", "0 0 1"),
        "spin": ("hinge", "0 1 0"),
    }
    # joint user fields (role, number) mark the joints the wheel-rail callback acts on (vehicle/creep.py)
    role, number = {}, ""
    if body.name.startswith("wheelset_"):
        role = {"y": creep.ROLE_LATERAL, "yaw": creep.ROLE_YAW, "z": creep.ROLE_BOUNCE,
                "roll": creep.ROLE_ROLL, "spin": creep.ROLE_SPIN, "x": creep.ROLE_LONGITUDINAL}  # fmt: skip
        number = body.name.removeprefix("wheelset_")
    elif body.name == "carbody":
        role, number = {"x": creep.ROLE_CARBODY_X}, "1"
    elif body.name.startswith("bogie_"):
        role, number = {"pitch": creep.ROLE_BOGIE_PITCH}, body.name.removeprefix("bogie_")
    elif body.name.endswith("_sleeper"):
        role = {"z": creep.ROLE_SLEEPER}
        number = str(1 + WHEELS.index(body.name.removeprefix("track_").removesuffix("_sleeper")))
    return "".join(
        f'\n      <joint name="{body.name}_{j}" type="{axes[j][0]}" axis="{axes[j][1]}"'
        + (f' user="{role[j]:g} {number}"' if j in role else "")
        + "/>"
        for j in body.joints
    )


def build_xml(p: EP09Parameters = EP09) -> str:
    """Return the MJCF text of the EP09 twin."""
    bl = bodies(p)
    masses = {"carbody": (p.carbody_mass, p.carbody_inertia)}
    for b in bl[1:3]:
        masses[b.name] = (p.bogie_mass, p.bogie_inertia)
    for b in bl[3:7]:  # about the axle: the wheelset and its drive's rotating parts
        masses[b.name] = (p.wheelset_mass, (p.wheelset_inertia[0], p.spin_inertia, p.wheelset_inertia[2]))
    t = p.track
    for b in bl[7:]:  # slide joints only: the inertia is never used (a nominal 1 kg m²)
        mass = t.rail_mass + t.sleeper_mass if b.name.endswith("_sleeper") else t.ballast_mass
        masses[b.name] = (mass, (1.0, 1.0, 1.0))
    world = []
    for b in bl:
        m, inertia = masses[b.name]
        if b.name == "carbody":
            geoms = (
                '\n      <geom name="carbody_shell" class="visual" type="box" size="8.0 1.45 1.2" '
                'pos="0 0 0.45"/>'
                f'\n      <site name="driver_seat" pos="{p.seat_position[0]:.6g} {p.seat_position[1]:.6g} '
                f'{p.seat_position[2] - p.carbody_cg_height:.6g}" size="0.1"/>'
            )
        elif b.name.startswith("bogie"):
            geoms = f'\n      <geom name="{b.name}_frame" class="visual" type="box" size="2.2 1.1 0.25"/>'
        elif b.name.startswith("track_"):
            size = "0.13 0.6 0.1" if b.name.endswith("_sleeper") else "0.3 0.6 0.2"
            geoms = f'\n      <geom name="{b.name}_block" class="track_visual" type="box" size="{size}"/>'
        else:
            geoms = (
                f'\n      <geom name="{b.name}_axle" class="visual" type="cylinder" size="0.1 0.85" '
                'zaxis="0 1 0"/>'
                f'\n      <geom name="{b.name}_wheel_left" class="visual" type="cylinder" '
                f'size="{p.wheel_radius:.6g} 0.07" '
                f'pos="0 {p.contact_half_spacing:.6g} 0" zaxis="0 1 0"/>'
                f'\n      <geom name="{b.name}_wheel_right" class="visual" type="cylinder" '
                f'size="{p.wheel_radius:.6g} 0.07" '
                f'pos="0 {-p.contact_half_spacing:.6g} 0" zaxis="0 1 0"/>'
            )
        world.append(
            f'    <body name="{b.name}" pos="{b.pos[0]:.6g} {b.pos[1]:.6g} {b.pos[2]:.6g}">'
            f"\n      {_inertial(m, inertia)}{_joints(b)}{geoms}\n    </body>"
        )
    tendons = "\n".join(_fixed(n, c, coef, extra) for n, c, coef, extra in tendon_table(p))
    sensors = [
        f'    <user name="{creep.OUTPUT_SENSOR}" objtype="xbody" objname="carbody" dim="{creep.N_OUTPUTS}" '
        'needstage="acc" datatype="real"/>',
        '    <accelerometer name="driver_seat_acc" site="driver_seat"/>',
        '    <gyro name="driver_seat_gyro" site="driver_seat"/>',
        '    <framequat name="driver_seat_quat" objtype="site" objname="driver_seat"/>',
        '    <framelinvel name="driver_seat_linvel" objtype="site" objname="driver_seat"/>',
    ]
    nq = sum(len(b.joints) for b in bl)
    kc = p.kalker()
    hz = p.hertz()
    c11, c22, c23, c33 = p.kalker_coefficients()
    bc = p.lateral_bumpstop_clearance
    cv = creep.vertical_parameters(p)
    t = p.track
    numeric = " ".join(repr(float(x)) for x in creep.CreepParameters.from_parameters(p).numeric(
        cv, 0, creep.N_INPUTS, 0))
    drive = " ".join(repr(float(x)) for x in drive_numeric(p))
    table = contact_numeric(p.wheel_radius, p.flange_stiffness)
    contact = textwrap.fill(" ".join(f"{float(x):.10g}" for x in table), 110, initial_indent=" " * 6,
                            subsequent_indent=" " * 6)
    pad = " " * 9
    inputs = textwrap.fill(" ".join(creep.INPUTS), 100, initial_indent=pad, subsequent_indent=pad)
    return f"""<!--
  PKP EP09 (Pafawag 104E) Bo'Bo' electric locomotive: vehicle twin in the moving, canted track frame.
  GENERATED by `python -m cabsim.vehicle.model_builder` from cabsim/vehicle/parameters.py: edit there.
  Units SI. x forward, y left, z up; origin at the carbody centre at rail-top level.
  Sources and assumptions: models/README.md (EP09 section).
  Published: 83.5 t, Bo'Bo', 1250 mm wheels, pivot spacing 7.97 m, bogie wheelbase 3.2 m, 1435 mm gauge.
  ASSUMED (no public data): all masses but the total, inertias, heights, suspension stiffness/damping.
  Suspension and track springs are linear fixed tendons (small-angle deflections at the real positions).
  Track: under each wheel the lumped ballasted track of Zhai et al., JSV 270 (2004), per rail (sleeper
  body = rail over 0.6 m + half-sleeper, {t.rail_mass + t.sleeper_mass:.5g} kg; ballast body
  {t.ballast_mass:.5g} kg; ballast {t.ballast_stiffness:.5g} N/m, {t.ballast_damping:.4g} N s/m; subgrade
  {t.subgrade_stiffness:.4g} N/m, {t.subgrade_damping:.4g} N s/m), travelling with the vehicle. Vertical
  contact: nonlinear Hertz N = C_H delta^1.5 (C_H = {cv.hertz_constant:.4g} N/m^1.5, delta0 =
  {cv.static_approach * 1e3:.4f} mm, unilateral) in series with the rail pad ({cv.pad_stiffness:.4g} N/m,
  {cv.pad_damping:.4g} N s/m) on a massless rail head, solved each step by
  cabsim/vehicle/wheel_rail/vertical.py in the passive-force callback.
  Lateral wheel-rail creep forces (Kalker f11={kc.f11:.4g} N, f22={kc.f22:.4g} N, f23={kc.f23:.4g} N m,
  f33={kc.f33:.4g} N m2 from the Hertz ellipse a={hz.a * 1e3:.2f} mm, b={hz.b * 1e3:.2f} mm and
  C11={c11:.3f}, C22={c22:.3f}, C23={c23:.3f} (Kalker 1990 Table E.3 at a/b={hz.a / hz.b:.3f},
  nu={p.poisson}), C33={c33:.3f}; conicity {p.conicity}) and flange contact are computed each step by
  cabsim/vehicle/creep.py (passive-force callback) from the state, the custom numeric cabsim_creep, the
  joint user fields and the per-step inputs in userdata (layout: models/README.md, inputs).
  Traction and braking: each wheelset spins about its axle (its spin hinge: the deviation from rolling at
  the frame's speed; wheelset {p.wheelset_inertia[1]:g} + drive {p.drive_inertia:g} kg m2); the speed
  profile's effort plus a speed controller on the carbody's longitudinal deviation, under a wheel-slip
  control, is a torque on each axle reacting on its bogie frame (cabsim/vehicle/wheel_rail/traction.py,
  custom numeric {DRIVE_NUMERIC}); the longitudinal creep forces act on the wheelsets' x slides.
  Inputs: rail heights and their rates, lateral rail positions, speed, curvature, friction and the
  speed profile's effort are userdata; the inertial loads of the moving, canted frame are qfrc_applied
  (mass x load per unit mass on the vehicle's slide joints, -inertia x d(omega_F)/dt on its hinges and,
  on the spin hinges, -J (dv/dt / r0 + d(omega_F,y)/dt); none on the track masses, which stay in place).
-->
<mujoco model="ep09">
  <compiler angle="radian" autolimits="true"/>

  <!-- 0.5 ms: explicit (semi-implicit) Euler, so that the accelerometer equals the finite difference
       of velocity exactly (eulerdamp disabled: no implicit damping correction). Its first-order error
       in the damper forces is checked against the discretized independent model (docs validation);
       the stiffest mode (a sleeper on its rail pad and ballast) has omega h well below the limit 2
       (tests/cabsim/vehicle/test_track.py). The twin takes 2 substeps per 1 ms scenario sample.
       Contacts are not used: wheel-rail contact is the passive-force callback. -->
  <!-- userdata: per-step inputs of the callback, then the wheel outputs it writes each step (copied into
       the user sensor {creep.OUTPUT_SENSOR}); joint user: (role, number): 1 lateral / 2 yaw / 3 bounce /
       4 roll / 6 spin / 7 longitudinal of wheelset number, 5 sleeper of wheel number (1-8: 1_left,
       1_right, ..., 4_right), 8 the carbody's longitudinal slide (1), 9 pitch of bogie number -->
  <size nuserdata="{creep.N_INPUTS + creep.N_OUTPUTS}" nuser_jnt="2"/>

  <custom>
    <!-- [layout version, f11 N, f22 N, f23 N m, f33 N m2, conicity, r0 m, b0 m, K_gy N/m, k_f N/m,
         flange clearance m, v_min m/s, C_H N/m^1.5, delta0 m, Q0 N, pad k N/m, pad c N s/m,
         userdata address of the inputs, userdata address of the wheel outputs, sensordata address of
         the sensor {creep.OUTPUT_SENSOR}]; userdata from the inputs' address:
{inputs}
         from the outputs' address, per wheel (1_left, 1_right, ..., 4_right):
         {" ".join(creep.WHEEL_OUTPUTS)} -->
    <numeric name="{creep.CREEP_NUMERIC}" data="{numeric}"/>
    <!-- profile contact (cabsim/vehicle/contact/wheelset.py): [version, FASTSIM nx, ny, lateral rail
         stiffness N/m per wheel, table of the S1002
         wheel on the UIC60 1:40 rail (cabsim/vehicle/contact/tables.py): rows, first shift m, step m,
         G Pa, then per row the tread and the flange point (gap m, radius m, angle rad, arm m, Hertz
         k N/m^1.5, a and b per N^(1/3), C11, C22, C23) and the wheelset roll rad] -->
    <numeric name="{CONTACT_NUMERIC}" data="
{contact}"/>
    <!-- drive (cabsim/vehicle/wheel_rail/traction.py): [version, speed control k_x N/m, k_v N s/m,
         correction limit N, slip control start, end] -->
    <numeric name="{DRIVE_NUMERIC}" data="{drive}"/>
  </custom>

  <option timestep="0.0005" integrator="Euler" gravity="0 0 -{GRAVITY}">
    <flag contact="disable" eulerdamp="disable"/>
  </option>

  <default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" rgba="0.6 0.6 0.65 1"/>
    </default>
    <default class="track_visual">
      <geom contype="0" conaffinity="0" group="2" rgba="0.45 0.4 0.35 1"/>
    </default>
    <!-- secondary (Flexicoil) spring groups, per group; ASSUMED: carbody bounce ~1.4 Hz -->
    <default class="secondary_x">
      <tendon stiffness="{p.secondary_kx:.6g}" damping="0"/>
    </default>
    <default class="secondary_y">
      <!-- shear stiffness, lateral hydraulic damper -->
      <tendon stiffness="{p.secondary_ky:.6g}" damping="{p.secondary_cy:.6g}"/>
    </default>
    <default class="secondary_z">
      <!-- vertical spring and hydraulic damper; springlength = preload / k (static equilibrium at q = 0) -->
      <tendon stiffness="{p.secondary_kz:.6g}" damping="{p.secondary_cz:.6g}"/>
    </default>
    <default class="yaw_damper">
      <!-- anti-yaw damper, one per side per bogie, ASSUMED locomotive value -->
      <tendon stiffness="0" damping="{p.yaw_damper_c:.6g}"/>
    </default>
    <default class="traction_link">
      <!-- traction rod with rubber bushes at {p.traction_link_height} m above rail: carbody surge ~3 Hz -->
      <tendon stiffness="{p.traction_link_k:.6g}" damping="{p.traction_link_c:.6g}"/>
    </default>
    <default class="lateral_bumpstop">
      <!-- secondary lateral bump stop: free play +/-{bc} m, then a stiff soft limit -->
      <tendon stiffness="0" damping="0" limited="true" range="-{bc} {bc}"
              solreflimit="0.02 1"/>
    </default>
    <!-- primary suspension per axlebox; ASSUMED: bogie bounce ~7 Hz, pitch ~11 Hz -->
    <default class="primary_x">
      <!-- axlebox guide, longitudinal: wheelset yaw stiffness 2 k b^2 -->
      <tendon stiffness="{p.primary_kx:.6g}" damping="0"/>
    </default>
    <default class="primary_y">
      <tendon stiffness="{p.primary_ky:.6g}" damping="0"/>
    </default>
    <default class="primary_z">
      <tendon stiffness="{p.primary_kz:.6g}" damping="{p.primary_cz:.6g}"/>
    </default>
    <!-- lumped track per wheel (Zhai et al. 2004, per rail); springlength = static load / k -->
    <default class="track_ballast">
      <tendon stiffness="{t.ballast_stiffness:.6g}" damping="{t.ballast_damping:.6g}"/>
    </default>
    <default class="track_subgrade">
      <tendon stiffness="{t.subgrade_stiffness:.6g}" damping="{t.subgrade_damping:.6g}"/>
    </default>
  </default>

  <worldbody>
    <!-- the world is the track frame moving with the vehicle; bodies sit at their centres of mass -->
{chr(10).join(world)}
  </worldbody>

  <tendon>
{tendons}
  </tendon>

  <sensor>
{chr(10).join(sensors)}
  </sensor>

  <keyframe>
    <!-- static equilibrium on straight level track: all preloads are in the tendon spring lengths -->
    <key name="home" qpos="{" ".join(["0"] * nq)}"/>
  </keyframe>
</mujoco>
"""


def write_model(path=None, p: EP09Parameters = EP09) -> str:
    """Write the model file (default ``models/ep09.xml``) and return its path."""
    target = path or (MODELS_DIR / "ep09.xml")
    MODELS_DIR.mkdir(exist_ok=True)
    with open(target, "w", encoding="utf-8") as fh:
        fh.write(build_xml(p))
    return str(target)


if __name__ == "__main__":
    print(write_model())
