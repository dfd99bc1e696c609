"""Twin runs: lockstep = batch and compiled = Python callback (to round-off), accelerometer vs finite
difference, curves, errors."""

import dataclasses

import mujoco
import numpy as np
import pytest

from cabsim.errors import InputError, SimulationError
from cabsim.vehicle import creep, suspension, synthetic_inputs
from cabsim.vehicle.parameters import EP09, GRAVITY
from cabsim.vehicle.results import WHEELS
from tests.cabsim.vehicle.conftest import smooth_ramp
from tests.tolerances import assert_close_across_paths


def test_lockstep_equals_batch(twin, rough_inputs):
    batch = twin.run_inputs(rough_inputs, chunk_seconds=0.7)
    st = twin.stepper(rough_inputs)
    n = 1500
    out = [st.step() for _ in range(n)]
    f = np.array([o[0] for o in out])
    w = np.array([o[1] for o in out])
    # Different code paths: batch forms the outputs of whole chunks (the suspension deflections by a BLAS
    # matrix product), lockstep one step at a time (elementwise); the same state gives outputs equal to
    # round-off (1e-12 of each signal's peak), not bit for bit: the bits differ with the CPU and BLAS.
    assert_close_across_paths(f, batch.seat_specific_force[:n])
    assert_close_across_paths(w, batch.seat_angular_velocity[:n])
    res = st.result()
    assert_close_across_paths(res.wheel_q, batch.wheel_q[:n])
    assert_close_across_paths(res.wheel_y, batch.wheel_y[:n])
    assert_close_across_paths(res.bodies["carbody_roll"], batch.bodies["carbody_roll"][:n])
    for name, values in batch.suspension.items():
        assert_close_across_paths(res.suspension[name], values[:n], err_msg=name)
    st.close()


def test_deterministic(twin, rough_inputs):
    a = twin.run_inputs(rough_inputs)
    b = twin.run_inputs(rough_inputs)
    assert np.array_equal(a.seat_specific_force, b.seat_specific_force)
    assert np.array_equal(a.wheel_y, b.wheel_y)


def test_compiled_callback_matches_python_reference(twin):
    """The numba-compiled creep callback against the same functions run by the Python interpreter.

    Same operations in the same order, so the numbers agree to round-off (the tolerance allows for a
    compiler that fuses multiply-adds on another CPU)."""
    short = synthetic_inputs(
        duration=0.3,
        dt=0.001,
        speed=160 / 3.6,
        axle_positions=twin.axle_positions,
        y_rail=lambda w, s: 2e-3 * np.sin(2 * np.pi * s / 17.0),
        z_rail=lambda w, s: 1e-3 * np.sin(2 * np.pi * s / 11.0 + w),
    )
    compiled = twin.run_inputs(short)
    creep.use_backend("python")
    try:
        reference = twin.run_inputs(short)
    finally:
        creep.use_backend("numba")
    assert compiled.info["backend"] == "numba" and reference.info["backend"] == "python"
    # Different code paths (numba-compiled callback vs the same functions interpreted): equal to
    # round-off, 1e-12 of each signal's peak (bit-equal seen here).
    assert_close_across_paths(reference.seat_specific_force, compiled.seat_specific_force)
    for name in ("wheelset_1_y", "wheelset_1_yaw", "wheelset_4_y"):
        assert_close_across_paths(reference.bodies[name], compiled.bodies[name], err_msg=name)
    assert_close_across_paths(reference.wheel_y, compiled.wheel_y)
    # the creep forces are active (lateral excitation reaches the wheelsets)
    assert np.abs(compiled.wheel_y).max() > 100.0


def test_accelerometer_equals_finite_difference_of_velocity(twin, rough_inputs):
    """Specific force from the accelerometer vs the finite difference of the seat site's velocity."""
    m = twin.model
    d = twin.home_data()
    drive = twin.drive(rough_inputs)
    u = drive.fine_ctrl(0, 1000)
    acc, lv, quat = [], [], []
    for row in u:
        twin.set_controls(d, row)
        mujoco.mj_step(m, d)
        acc.append(d.sensor("driver_seat_acc").data.copy())
        lv.append(d.sensor("driver_seat_linvel").data.copy())
        quat.append(d.sensor("driver_seat_quat").data.copy())
    acc, lv, quat = np.array(acc), np.array(lv), np.array(quat)
    from cabsim.vehicle.twin import rotate_world_to_local

    a_world = np.diff(lv, axis=0) / twin.dt + np.array([0, 0, GRAVITY])
    fd = rotate_world_to_local(quat[:-1], a_world)
    dyn = acc[:-1] - np.array([0, 0, GRAVITY])
    err = np.abs(fd - acc[:-1]).max(axis=0)
    # dynamic part of order 0.1-1 m/s²; the two agree to 1e-4 of its RMS per axis
    rms = np.sqrt((dyn**2).mean(axis=0))
    assert (rms > 1e-3).all()
    assert (err < 1e-4 * rms + 1e-9).all(), (err, rms)


def _curve_inputs(twin, speed, radius=1000.0, cant=0.15, duration=12.0):
    phi = -np.arcsin(cant / 1.5)  # left curve: right (outer) rail high -> negative cant angle

    def kappa(s):
        return smooth_ramp(s, 150.0) / radius

    def cant_f(s):
        return smooth_ramp(s, 150.0) * phi

    return synthetic_inputs(
        duration=duration,
        dt=0.001,
        speed=speed,
        axle_positions=twin.axle_positions,
        curvature=kappa,
        cant_angle=cant_f,
    ), phi


def test_balance_speed_gives_zero_lateral_specific_force(twin):
    radius, cant = 1000.0, 0.15
    phi = -np.arcsin(cant / 1.5)
    v_bal = np.sqrt(GRAVITY * radius * np.tan(-phi))  # v^2/R = g tan(phi)
    inputs, _ = _curve_inputs(twin, v_bal, radius, cant)
    r = twin.run_inputs(inputs)
    tail = slice(-2000, None)
    f = r.seat_specific_force[tail].mean(axis=0)
    assert abs(f[1]) < 0.01  # [m/s²]
    # vertical: g cos(phi) + v^2/R sin|phi| = g / cos(phi) at balance
    assert f[2] == pytest.approx(GRAVITY / np.cos(phi), rel=2e-3)
    # seat yaw rate = v kappa cos(phi) (seat frame ~ track frame)
    w = r.seat_angular_velocity[tail].mean(axis=0)
    assert w[2] == pytest.approx(v_bal / radius * np.cos(phi), rel=5e-3)


def test_cant_deficiency_enlarged_by_carbody_roll(twin):
    radius, cant, v = 1000.0, 0.15, 160 / 3.6
    inputs, phi = _curve_inputs(twin, v, radius, cant)
    r = twin.run_inputs(inputs)
    tail = slice(-2000, None)
    f = r.seat_specific_force[tail].mean(axis=0)
    # track-frame lateral specific force (track-spectra.md): v^2/R cos(phi) - g sin|phi| ~ v^2/R - g h/s
    f_track = v**2 / radius * np.cos(phi) + GRAVITY * np.sin(phi)
    assert f_track == pytest.approx(v**2 / radius - GRAVITY * cant / 1.5, rel=0.01)
    roll = r.bodies["carbody_roll"][tail].mean()
    assert roll > 0  # leans outward (to the right in a left curve: +roll moves the roof to -y)
    roll_coefficient = roll / (f_track / GRAVITY)
    assert 0.05 < roll_coefficient < 0.4
    # seat reads the track value enlarged by the lean: f_y,seat = f_y cos(roll) + f_z sin(roll)
    f_z_track = GRAVITY * np.cos(phi) - v**2 / radius * np.sin(phi)
    expected = f_track * np.cos(roll) + f_z_track * np.sin(roll)
    assert f[1] == pytest.approx(expected, rel=0.01)
    assert f[1] > f_track * (1 + 0.8 * roll_coefficient)


def test_traction_reaches_the_cab(twin):
    accel = 0.5  # [m/s²]
    inputs = synthetic_inputs(
        duration=6.0, dt=0.001, speed=lambda t: 20.0 + accel * t, axle_positions=twin.axle_positions
    )
    r = twin.run_inputs(inputs)
    f = r.seat_specific_force[-1000:].mean(axis=0)
    # steady acceleration: the seat reads +a forward (plus g times the small carbody pitch)
    pitch = r.bodies["carbody_pitch"][-1000:].mean()
    assert f[0] == pytest.approx(accel - GRAVITY * np.sin(pitch), abs=2e-3)
    assert abs(f[0] - accel) < 0.05
    assert r.suspension["traction_link_1"][-1000:].mean() < 0  # link compressed/extended consistently
    # traction shifts load from the leading to the trailing axles of each bogie (ΔQ/Q ≠ 0)
    assert np.abs(r.dq_over_q[-1000:].mean(axis=0)).max() > 1e-3


def test_bad_inputs_raise_input_error(twin, rough_inputs):
    from dataclasses import replace

    bad = replace(rough_inputs, z_rail=rough_inputs.z_rail[:, :6])
    with pytest.raises(InputError, match="z_rail"):
        twin.run_inputs(bad)
    bad = replace(rough_inputs, speed=rough_inputs.speed * np.nan)
    with pytest.raises(InputError, match="speed"):
        twin.run_inputs(bad)
    bad = replace(rough_inputs, time=rough_inputs.time * 0.77)
    with pytest.raises(InputError, match="time"):
        twin.run_inputs(bad)


def test_divergence_raises_simulation_error(twin):
    # a 2 m rail step is far outside the model's validity: the wheelset flies off -> SimulationError
    inputs = synthetic_inputs(
        duration=0.5,
        dt=0.001,
        speed=30.0,
        axle_positions=twin.axle_positions,
        z_rail=lambda w, s: np.where(s > 8.0, 2.0, 0.0),
    )
    with pytest.raises(SimulationError) as err:
        twin.run_inputs(inputs)
    assert err.value.time is not None and err.value.element


def test_scenario_with_turnout_and_rail_joint(twin):
    """The seed's 'straight, curve, turnout' kind of route through cabsim.track.build_inputs."""
    track = pytest.importorskip("cabsim.track")
    from cabsim.scenario import Scenario

    sc = Scenario(
        name="turnout",
        route=(
            track.Straight(60.0),
            track.RailJoint(20.0),
            track.Straight(20.0),
            track.Turnout(33.23),
            track.Straight(120.0),
        ),
        speed=track.SpeedSpec(speed=100 / 3.6),
        irregularity=track.IrregularitySpec(source="none"),
        distance=150.0,
    )
    r = twin.run(sc)
    assert r.seat_specific_force.shape == (len(r.time), 3)
    # smooth rails before the joint: static loads; the dip and the crossing nose give load transients
    before = r.distance < 60.0 - 6.0
    assert np.abs(r.dq_over_q[before]).max() < 1e-6
    assert np.abs(r.dq_over_q).max() > 0.02
    # Y/Q is defined where the wheel is loaded; NaN marks loss of contact (rigid track: the crossing-nose
    # gap lifts the wheel for a few ms, see models/README.md)
    loaded = r.wheel_q > 1.0
    assert np.isfinite(r.y_over_q[loaded]).all() and np.isnan(r.y_over_q[~loaded]).all()
    assert (r.wheel_q >= 0).all()
    # the cab feels the events only mildly (carbody suspension)
    assert np.abs(r.seat_specific_force - [0, 0, 9.81]).max() < 1.0


def test_callback_forces_follow_the_documented_equations(twin):
    """qfrc_passive with the callback minus without it (and less the folded spring-dampers) = the equations
    of the wheel-rail docstrings (creep.py, wheel_rail/vertical.py, wheel_rail/tangential.py), written out
    here again in numpy (random state and inputs, wheelset 2 pushed into its left flange; the Hertz-pad
    cubic solved by numpy.roots)."""
    m = twin.model
    rng = np.random.default_rng(3)
    d = twin.home_data()
    d.qpos[:] = rng.normal(0, 2e-3, m.nq)
    d.qvel[:] = rng.normal(0, 2e-2, m.nv)
    u = creep.input_addresses(m)
    v, kappa = 37.0, 1 / 800.0
    d.userdata[u["speed"]], d.userdata[u["curvature"]] = v, kappa
    for i in range(1, 5):
        for name in (f"y_rail_{i}_left", f"y_rail_{i}_right", f"y_align_rate_{i}"):
            d.userdata[u[name]] = rng.normal(0, 3e-3)
        d.userdata[u[f"psi_track_{i}"]] = rng.normal(0, 5e-3)  # local track heading [rad]
    for w in WHEELS:
        d.userdata[u[f"z_rail_{w}"]] = rng.normal(0, 1e-3)
        d.userdata[u[f"z_rail_rate_{w}"]] = rng.normal(0, 3e-2)
    d.userdata[u["traction_force"]] = 2.0e4  # [N] the speed profile's effort
    cp = twin.creep
    jy2 = m.joint("wheelset_2_y").qposadr[0]
    d.qpos[jy2] = d.userdata[u["y_rail_2_left"]] + cp.flange_clearance + 1e-3
    mujoco.mj_forward(m, d)
    with_creep = d.qfrc_passive.copy()
    mujoco.set_mjcb_passive(None)
    try:
        mujoco.mj_forward(m, d)
    finally:
        creep.install()
    # less the spring-dampers the callback also applies (test_suspension.py checks them against MuJoCo)
    springs = np.zeros(m.nv)
    suspension.suspension_forces(m.numeric(suspension.SUSPENSION_NUMERIC).data, d.qpos, d.qvel, springs)
    delta = with_creep - d.qfrc_passive - springs
    dofs = []
    for i in range(1, 5):
        jy, jp = m.joint(f"wheelset_{i}_y").dofadr[0], m.joint(f"wheelset_{i}_yaw").dofadr[0]
        dofs += [jy, jp]
        y, yd, psi, psid = d.qpos[jy], d.qvel[jy], d.qpos[jp], d.qvel[jp]
        yl, yr = d.userdata[u[f"y_rail_{i}_left"]], d.userdata[u[f"y_rail_{i}_right"]]
        xi_y = (yd - d.userdata[u[f"y_align_rate_{i}"]]) / v - (psi - d.userdata[u[f"psi_track_{i}"]])
        spin = psid / v
        y_rel = y - (yl + yr) / 2
        flange = -cp.flange_stiffness * max(y - yl - cp.flange_clearance, 0.0) + cp.flange_stiffness * max(
            yr - y - cp.flange_clearance, 0.0
        )
        f_y = -2 * cp.f22 * xi_y - 2 * cp.f23 * spin - cp.gravitational_stiffness * y_rel + flange
        b0 = cp.contact_half_spacing
        m_z = (
            2 * cp.f23 * xi_y
            - 2 * cp.f33 * spin
            - 2 * cp.f11 * b0 * (b0 * spin + cp.conicity * y_rel / cp.wheel_radius + b0 * kappa)
        )
        assert delta[jy] == pytest.approx(f_y, rel=1e-9, abs=1e-6)
        assert delta[jp] == pytest.approx(m_z, rel=1e-9, abs=1e-6)
        if i == 2:
            assert flange == pytest.approx(-cp.flange_stiffness * 1e-3, rel=1e-9)
        # the vectorized form used for the outputs (wheel_y) gives the same numbers
        r = creep.wheelset_forces(cp, y, yd, psi, psid, yl, yr, d.userdata[u[f"y_align_rate_{i}"]], v,
                                  d.userdata[u[f"psi_track_{i}"]], kappa)  # fmt: skip
        assert float(r["force_y"]) == pytest.approx(delta[jy], rel=1e-12, abs=1e-9)
        assert float(r["moment_z"]) == pytest.approx(delta[jp], rel=1e-12, abs=1e-9)
    # longitudinal: F_x = −2 f11 (ẋ − r0 Ω)/v on the x slide, −r0 F_x on the spin hinge; the drive's
    # torque T = (r0/4) (F_p + clip(−k_x x_c − k_v ẋ_c, ±0.3 M_e)) on each spin hinge (no slip control at
    # these slips), −T on its bogie's pitch hinge; k_x = M_e ω², k_v = 2 M_e ω at 0.1 Hz
    r0 = cp.wheel_radius
    m_e = EP09.total_mass + 4 * (EP09.wheelset_inertia[1] + EP09.drive_inertia) / r0**2
    w_s = 2 * np.pi * 0.1
    jc = m.joint("carbody_x").dofadr[0]
    correction = -m_e * w_s**2 * d.qpos[jc] - 2 * m_e * w_s * d.qvel[jc]
    torque = 0.25 * r0 * (2.0e4 + np.clip(correction, -0.3 * m_e, 0.3 * m_e))
    for b in (1, 2):
        jb = m.joint(f"bogie_{b}_pitch").dofadr[0]
        assert delta[jb] == pytest.approx(-2 * torque, rel=1e-9)
        dofs.append(jb)
    for i in range(1, 5):
        jx, js = m.joint(f"wheelset_{i}_x").dofadr[0], m.joint(f"wheelset_{i}_spin").dofadr[0]
        f_x = -2 * cp.f11 * (d.qvel[jx] - r0 * d.qvel[js]) / v
        assert delta[jx] == pytest.approx(f_x, rel=1e-9)
        assert delta[js] == pytest.approx(-r0 * f_x + torque, rel=1e-9)
        dofs += [jx, js]
    # vertical: N = C_H δ^1.5 − c_p β² (ẇ − ż_s) in series with the pad, per wheel
    cv = twin.vertical
    expect = np.zeros(m.nv)
    lost = 0
    for w in WHEELS:
        i, arm = w[0], (cp.contact_half_spacing if w.endswith("left") else -cp.contact_half_spacing)
        jz, jr = m.joint(f"wheelset_{i}_z").dofadr[0], m.joint(f"wheelset_{i}_roll").dofadr[0]
        js = m.joint(f"track_{w}_sleeper_z").dofadr[0]
        wz = d.qpos[jz] + arm * d.qpos[jr] - d.userdata[u[f"z_rail_{w}"]]
        wd = d.qvel[jz] + arm * d.qvel[jr] - d.userdata[u[f"z_rail_rate_{w}"]]
        rhs = cv.static_load + cv.pad_stiffness * (d.qpos[js] - wz + cv.static_approach)
        n = 0.0
        if rhs > 0:
            roots = np.roots([cv.hertz_constant, cv.pad_stiffness, 0.0, -rhs])
            x = max(r.real for r in roots if abs(r.imag) < 1e-12)
            kt = 1.5 * cv.hertz_constant * x
            n = max(cv.hertz_constant * x**3 - cv.pad_damping * (kt / (kt + cv.pad_stiffness)) ** 2
                    * (wd - d.qvel[js]), 0.0)  # fmt: skip
        lost += n == 0.0
        expect[jz] += n
        expect[jr] += arm * n
        expect[js] -= n
        dofs += [jz, jr, js]
    assert lost < 8
    vert = np.unique(dofs[18:])
    np.testing.assert_allclose(delta[vert], expect[vert], rtol=1e-9, atol=1e-6)
    others = np.setdiff1d(np.arange(m.nv), dofs)
    assert np.all(delta[others] == 0)


def test_free_wheelsets_settle_on_the_pure_rolling_line():
    """Static equilibrium in a steady curve at the balance speed with the primary guidance removed:
    each wheelset moves outward to the pure-rolling line y = −b0 r0 κ / λ (rolling-radius difference
    balancing the longer outer rail) and aligns with the local track (ψ = ψ_t = κ a)."""
    import dataclasses

    from cabsim.vehicle.model_builder import build_xml
    from cabsim.vehicle.parameters import EP09
    from cabsim.vehicle.twin import Twin

    p = dataclasses.replace(EP09, primary_kx=0.0, primary_ky=0.0)
    tw = Twin(mujoco.MjModel.from_xml_string(build_xml(p)), p)
    radius, cant = 1000.0, 0.15
    phi = -np.arcsin(cant / 1.5)
    v_bal = np.sqrt(GRAVITY * radius * np.tan(-phi))
    inputs = synthetic_inputs(
        duration=0.1,
        dt=0.001,
        speed=v_bal,
        axle_positions=tw.axle_positions,
        curvature=lambda s: np.full_like(s, 1 / radius),
        cant_angle=lambda s: np.full_like(s, phi),
        start_distance=500.0,
        contact_model="linear",  # the pure-rolling line of the constant conicity λ
    )
    drive = tw.drive(inputs)
    d = tw.initial_data(drive, iterations=10)
    m = tw.model
    y_pure = -p.contact_half_spacing * p.wheel_radius / (p.conicity * radius)  # −3.125 mm
    for i, a in enumerate(tw.axle_positions):
        y = d.qpos[m.joint(f"wheelset_{i + 1}_y").qposadr[0]]
        psi = d.qpos[m.joint(f"wheelset_{i + 1}_yaw").qposadr[0]]
        y_track = a * a / (2 * radius)  # versine of the track under the axle in the frame
        assert y - y_track == pytest.approx(y_pure, rel=0.01)
        assert psi == pytest.approx(a / radius, rel=0.01, abs=1e-6)


def _clothoid_scenario(distance: float, speed: float = 160 / 3.6):
    track = pytest.importorskip("cabsim.track")
    from cabsim.scenario import Scenario

    return Scenario(
        name="clothoid",
        route=(track.Straight(50.0), track.Transition(100.0), track.Arc(300.0, radius=1000.0, cant=0.15)),
        speed=track.SpeedSpec(speed=speed),
        irregularity=track.IrregularitySpec(source="none"),
        distance=distance,
    )


def test_run_ending_inside_a_transition_does_not_disturb_it(twin):
    """The leading axles read the route 5.6 m ahead of the carbody: a run that stops inside a cant ramp
    gives the same numbers as a longer run over the same samples (before: 0.19 m/s² at the seat in the
    last 0.13 s, from the cant held at the last carbody sample)."""
    r1 = twin.run(_clothoid_scenario(120.0))
    r2 = twin.run(_clothoid_scenario(160.0))
    n = len(r1.time)
    assert np.abs(r1.seat_specific_force - r2.seat_specific_force[:n]).max() < 1e-5
    assert np.abs(r1.wheel_q - r2.wheel_q[:n]).max() < 1e-3 * twin.static_wheel_load


def test_clothoid_ramp_ends_do_not_ring_the_wheelsets(twin, monkeypatch):
    """A linear cant ramp kinks the rails' twist; the rails round it over RAIL_BENDING_LENGTH. Without the
    rounding the twist-rate step is a velocity step on each wheelset on its track: the wheel loads ring
    (deviation from their 21 ms moving average: 205 N rounded, 1771 N unrounded at 180 km/h)."""
    from scipy.ndimage import uniform_filter1d

    from cabsim.vehicle import drive as twin_module

    def ringing(result):
        q = result.wheel_q
        return np.abs(q - uniform_filter1d(q, 21, axis=0, mode="nearest"))[20:-20].max()

    # the linear contact: the rails' vertical twist alone (the nonlinear contact adds the creep forces'
    # vertical part to Q, whose lateral high-frequency content is not what this checks)
    sc = _clothoid_scenario(180.0)
    sc = dataclasses.replace(sc, contact=dataclasses.replace(sc.contact, model="linear"))
    r = twin.run(sc)
    q0 = twin.static_wheel_load
    rounded = ringing(r)
    assert rounded < 0.005 * q0  # measured 205 N
    # quasi-static twist unloading only: 150 mm over 100 m, bogie and carbody twist, cant deficiency
    assert np.abs(r.dq_over_q).max() < 0.3
    monkeypatch.setattr(twin_module, "RAIL_BENDING_LENGTH", 0.05)
    assert ringing(twin.run(sc)) > 4 * rounded


def test_seat_specific_force_equals_inertial_finite_difference_in_a_clothoid(twin):
    """Independent check of the frame formulation: the seat site's inertial position, route point
    P(s) + R_z(ψ) R_x(φ) p_rel (p_rel from mj_kinematics of the stepped states), differentiated twice,
    minus g, in the seat frame, against the twin's seat signal. Neglected state-dependent terms
    (Coriolis 2 ω_F × v_rel, ω̇_F × u_rel) bound the residual; the yaw Euler term ψ̈ x_s alone is
    0.14 m/s² here and the roll Euler term φ̈ z_s up to 2.4 m/s², so both are checked."""
    import mujoco

    from cabsim.track import build_inputs
    from cabsim.vehicle.drive import RAIL_BENDING_LENGTH, _moving_average, route_table
    from cabsim.vehicle.twin import TwinStepper

    inputs = build_inputs(_clothoid_scenario(200.0), twin.axle_positions)
    stepper = TwinStepper(twin, inputs)
    for _ in range(len(inputs.time)):
        stepper.step()
    r = stepper.result()
    m = twin.model
    data = mujoco.MjData(m)
    site = m.site("driver_seat").id
    n = len(r.time)
    p_rel = np.empty((n, 3))
    r_rel = np.empty((n, 3, 3))
    for k in range(n):
        data.qpos[:] = stepper._qpos[k]
        mujoco.mj_kinematics(m, data)
        p_rel[k] = data.site_xpos[site]
        r_rel[k] = data.site_xmat[site].reshape(3, 3)
    s = r.distance
    sig, tab = route_table(twin, s, np.asarray(inputs.cant_angle), inputs.axle_cant_angle)
    phi = _moving_average(sig, tab, s, RAIL_BENDING_LENGTH)[0]
    sk, kk = route_table(twin, s, np.asarray(inputs.curvature), inputs.axle_curvature)
    ds = 1e-3
    grid = np.arange(s[0] - 1.0, s[-1] + 1.0, ds)
    k_grid = np.interp(grid, sk, kk)
    psi_grid = np.concatenate([[0.0], np.cumsum(0.5 * (k_grid[1:] + k_grid[:-1]) * ds)])
    cx, sy = np.cos(psi_grid), np.sin(psi_grid)
    x_grid = np.concatenate([[0.0], np.cumsum(0.5 * (cx[1:] + cx[:-1]) * ds)])
    y_grid = np.concatenate([[0.0], np.cumsum(0.5 * (sy[1:] + sy[:-1]) * ds)])
    psi = np.interp(s, grid, psi_grid)
    origin = np.stack([np.interp(s, grid, x_grid), np.interp(s, grid, y_grid), np.zeros(n)], axis=-1)
    c, sn, cp, sp = np.cos(psi), np.sin(psi), np.cos(phi), np.sin(phi)
    frame = np.zeros((n, 3, 3))  # R_z(ψ) R_x(φ)
    frame[:, 0, 0], frame[:, 0, 1], frame[:, 0, 2] = c, -sn * cp, sn * sp
    frame[:, 1, 0], frame[:, 1, 1], frame[:, 1, 2] = sn, c * cp, -c * sp
    frame[:, 2, 1], frame[:, 2, 2] = sp, cp
    pos = origin + np.einsum("kij,kj->ki", frame, p_rel)
    dt = float(r.time[1] - r.time[0])
    acc = (pos[2:] - 2 * pos[1:-1] + pos[:-2]) / dt**2
    seat = np.einsum("kij,kjl->kil", frame[1:-1], r_rel[1:-1])
    f_true = np.einsum("kji,kj->ki", seat, acc + np.array([0.0, 0.0, 9.81]))
    err = np.abs(f_true - r.seat_specific_force[1:-1])
    sm = s[1:-1]
    # the second difference blurs the step of ψ̈ at the carbody's passage of a ramp end: skip ±0.3 m
    fd_ok = (np.abs(sm - 50.0) > 0.3) & (np.abs(sm - 150.0) > 0.3)
    assert err[fd_ok].max(axis=0) == pytest.approx([0, 0, 0], abs=0.035)
    # away from the cant rounding windows (φ̈ = 0) the residual is Coriolis-sized
    calm = (np.abs(sm - 50.0) > 1.5) & (np.abs(sm - 150.0) > 1.5)
    assert err[calm].max() < 0.012
    assert np.ptp(r.seat_specific_force[:, 1]) > 1.0  # the signal checked is not trivial


@pytest.mark.parametrize("where, value", [("qpos", np.nan), ("qpos", 0.7), ("spin", np.inf), ("qvel", np.nan),
                                          ("sensordata", -np.inf)])
def test_divergence_check_finds_every_bad_state(twin, where, value):
    """The whole-run check (column extremes first, rows only after a failure) names the first bad sample:
    NaN or a joint beyond its limit in qpos, an infinite spin angle (whose limit is infinite), a
    non-finite velocity or sensor value; a finite, bounded run passes."""
    from cabsim.vehicle.health import check_divergence

    m, n = twin.model, 5000
    rng = np.random.default_rng(7)
    states = {"qpos": 0.01 * rng.standard_normal((n, m.nq)), "qvel": rng.standard_normal((n, m.nv)),
              "sensordata": rng.standard_normal((n, m.nsensordata))}
    time = 1e-3 * np.arange(n)
    check_divergence(m, twin.joint_names, *states.values(), time)  # nothing to report
    spin = twin.joint_names.index("wheelset_2_spin")
    key, col = ("qpos", spin) if where == "spin" else (where, 1)
    states[key][1234, col] = value
    with pytest.raises(SimulationError) as err:
        check_divergence(m, twin.joint_names, *states.values(), time)
    assert err.value.time == pytest.approx(1.234)
    if key == "qpos":
        assert err.value.element == twin.joint_names[col]
