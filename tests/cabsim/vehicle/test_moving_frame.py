"""The twin's track-frame loads against MuJoCo's own dynamics of a moving frame (independent check).

The twin's world *is* the moving, canted track frame F, and the frame's motion enters as hand-derived
inertial loads (``Twin.drive``: a_F(r) = a_0 + ω̇_F × r + ω_F × (ω_F × r) on every body, −I ω̇_F about
the hinges, the seat signal from the same field). Here the same MJCF vehicle is nested in a body
``track_frame`` with joints x, y, yaw, roll in an inertial world, whose motion along the route (centre
line, heading ψ, rounded cant φ) is prescribed each step: state overwritten, and a generalized force
M_frame q̈_desired + bias with a frame 1e9 kg / 1e12 kg m² heavy, so the vehicle's reaction does not
disturb it. MuJoCo's multibody dynamics then produce the frame's effects (and the Coriolis terms the
twin neglects); the vehicle's frame loads (qfrc_applied) are switched off.
"""

import re

import mujoco
import numpy as np
from scipy.signal import butter, sosfiltfilt

from cabsim.paths import MODELS_DIR
from cabsim.vehicle import drive as twin_module
from cabsim.vehicle import synthetic_inputs

BIG_M, BIG_I = 1e9, 1e12


def _nested_model() -> mujoco.MjModel:
    xml = (MODELS_DIR / "ep09.xml").read_text()
    xml = re.sub(r"<keyframe>.*?</keyframe>", "", xml, flags=re.S)
    a = xml.index("<worldbody>") + len("<worldbody>")
    b = xml.index("</worldbody>")
    frame = (
        '\n<body name="track_frame" pos="0 0 0">'
        '<joint name="frame_x" type="slide" axis="1 0 0"/>'
        '<joint name="frame_y" type="slide" axis="0 1 0"/>'
        '<joint name="frame_yaw" type="hinge" axis="0 0 1"/>'
        '<joint name="frame_roll" type="hinge" axis="1 0 0"/>'
        f'<inertial pos="0 0 0" mass="{BIG_M}" diaginertia="{BIG_I} {BIG_I} {BIG_I}"/>'
    )
    return mujoco.MjModel.from_xml_string(xml[:a] + frame + xml[a:b] + "</body>\n" + xml[b:])


def test_frame_loads_equal_a_moving_frame_in_mujoco(twin):
    # clothoid into R 1000 m with 150 mm cant over 80 m at 36 m/s (no hard flange contact)
    v, radius, phi_end = 36.0, 1000.0, -np.arcsin(0.15 / 1.5)

    def ramp(s):
        return np.clip((s - 20.0) / 80.0, 0.0, 1.0)

    inputs = synthetic_inputs(
        duration=4.0,
        dt=0.001,
        speed=v,
        axle_positions=twin.axle_positions,
        curvature=lambda s: ramp(s) / radius,
        cant_angle=lambda s: phi_end * ramp(s),
    )
    result = twin.run_inputs(inputs)
    drive = twin.drive(inputs)
    s = np.asarray(inputs.distance)
    sig, tab = twin_module.route_table(twin, s, np.asarray(inputs.cant_angle), None)
    ds = 1e-3
    grid = np.arange(-10.0, s[-1] + 10.0, ds)
    k_grid = ramp(grid) / radius
    psi_grid = np.concatenate([[0.0], np.cumsum(0.5 * (k_grid[1:] + k_grid[:-1]) * ds)])
    cx, sy = np.cos(psi_grid), np.sin(psi_grid)
    x_grid = np.concatenate([[0.0], np.cumsum(0.5 * (cx[1:] + cx[:-1]) * ds)])
    y_grid = np.concatenate([[0.0], np.cumsum(0.5 * (sy[1:] + sy[:-1]) * ds)])

    m = _nested_model()
    d = mujoco.MjData(m)
    nf = 4
    start = twin.initial_data(drive)
    d.qpos[nf:], d.qvel[nf:] = start.qpos, start.qvel
    acc_adr = m.sensor_adr[m.sensor("driver_seat_acc").id]
    n, ns, h = len(inputs.time), drive.substeps, twin.dt
    f_ref = np.empty((n, 3))
    q_ref = np.empty((n, m.nq - nf))
    inertia = np.array([BIG_M, BIG_M, BIG_I, BIG_I])
    for k in range(n):
        u = drive.fine_ctrl(k, k + 1)
        q_ref[k] = d.qpos[nf:]
        for j in range(ns):
            sj = s[0] + v * (k * ns + j) * h
            phi, dphi, ddphi = (
                x[0]
                for x in twin_module._moving_average(
                    sig, tab, np.array([sj]), twin_module.RAIL_BENDING_LENGTH
                )
            )
            psi = np.interp(sj, grid, psi_grid)
            kappa = ramp(sj) / radius
            dkappa = (ramp(sj + 1e-3) - ramp(sj - 1e-3)) / 2e-3 / radius
            d.qpos[:nf] = [np.interp(sj, grid, x_grid), np.interp(sj, grid, y_grid), psi, phi]
            d.qvel[:nf] = [v * np.cos(psi), v * np.sin(psi), v * kappa, v * dphi]
            qacc = np.array(
                [-np.sin(psi) * kappa * v * v, np.cos(psi) * kappa * v * v, v * v * dkappa, v * v * ddphi]
            )
            # rail heights and creep inputs as the twin's; no frame loads (MuJoCo's frame makes them)
            d.ctrl[:] = u[j, : m.nu]
            d.userdata[:] = u[j, twin.ncontrol - m.nuserdata :]
            d.qfrc_applied[:] = 0.0
            mujoco.mj_forward(m, d)
            d.qfrc_applied[:nf] = inertia * qacc + d.qfrc_bias[:nf]
            mujoco.mj_step(m, d)
            if j == 0:
                f_ref[k] = d.sensordata[acc_adr : acc_adr + 3]
    # seat specific force (MuJoCo's accelerometer in an inertial world reads R_sᵀ (a − g) directly):
    # the Coriolis terms 2 ω_F × v_rel the twin neglects, 2 ψ̇ ẏ ≈ 0.007 m/s² at ψ̇ = 0.036 rad/s on the
    # bogies' and wheelsets' longitudinal slides, and single-sample spikes where a contact switches
    # (tread to flange root) a step apart in the two runs. Measured max 0.015 / 0.013 / 0.012 m/s²
    # (x / y / z), in the cue band (20 Hz low-pass) 0.013 / 0.010 / 0.012, rms 0.003 / 0.003 / 0.005
    diff = f_ref - result.seat_specific_force
    band = np.abs(sosfiltfilt(butter(4, 20.0, fs=1 / inputs.time[1], output="sos"), diff, axis=0))
    assert np.ptp(result.seat_specific_force[:, 1]) > 0.7
    assert band[:, 0].max() < 0.02 and band[:, 1].max() < 0.02 and band[:, 2].max() < 0.02
    assert np.abs(diff).max() < 0.025
    assert np.sqrt((diff**2).mean(axis=0)).max() < 0.006
    # body states relative to the frame (measured: carbody lateral 0.12 mm of an 18 mm swing)
    states = np.stack([result.bodies[name] for name in twin.joint_names], axis=1)
    swing = np.ptp(states, axis=0)
    for name in ("carbody_y", "carbody_roll", "bogie_1_y", "bogie_2_y", "wheelset_1_y", "wheelset_4_y"):
        j = twin.joint_names.index(name)
        assert np.abs(states[:, j] - q_ref[:, j]).max() < 0.02 * swing[j], name
