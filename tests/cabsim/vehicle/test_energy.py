"""Power balance: the energy lost equals the work of the dampers, the rail pads and the creep forces.

Stored energy: kinetic + gravity + the linear springs (suspension and track: ``Twin.linear_elements``,
folded into the callback or MuJoCo tendons; MuJoCo's own bookkeeping checked for its tendons) + the
elastic energy of each wheel's Hertz-pad series element, N0²/(2 k_p) + (2/5) N0 δ
(pad: force N0 at compression N0/k_p; Hertz: ∫ C_H δ^1.5 dδ = (2/5) C_H δ^2.5). Its derivative with the
approach is N0, so the contact force N = N0 − c_p β² (ẇ − ż_s) of wheel_rail/vertical.py dissipates
c_p β² (ẇ − ż_s)² and the creep and flange forces do the work Σ F q̇ of the wheelset terms (lateral,
yaw, longitudinal, spin); the drive's torque T on each axle, reacted on its bogie, puts in
T (Ω − θ̇_bogie) (here the speed control acting on the carbody's longitudinal deviation). Checked on the
model the twin runs (springs folded) and on ``models/ep09.xml`` compiled by MuJoCo alone (all tendons).
"""

import mujoco
import numpy as np
import pytest

from cabsim.vehicle import creep
from cabsim.vehicle.parameters import GRAVITY
from cabsim.vehicle.results import WHEELS
from cabsim.vehicle.twin import Twin
from cabsim.vehicle.wheel_rail.traction import drive_force, slip_gain, wheelset_slip
from cabsim.vehicle.wheel_rail.vertical import spring_forces


@pytest.mark.parametrize("compiled", ["folded", "mujoco_tendons"])
def test_energy_decrease_equals_damper_pad_and_creep_work(twin, compiled):
    if compiled == "mujoco_tendons":
        twin = Twin(mujoco.MjModel.from_xml_path(twin.path), twin.parameters, twin.path)
    m = twin.model
    el = twin.linear_elements
    d = twin.home_data()
    cv = twin.vertical
    cp = twin.creep
    u = creep.input_addresses(m)
    d.userdata[u["speed"]] = 30.0
    for name, value in [
        ("carbody_z", 0.02),
        ("carbody_roll", 0.01),
        ("carbody_pitch", 0.003),
        ("carbody_y", 0.01),
        ("bogie_1_z", 0.003),
        ("bogie_2_pitch", 0.002),
        ("carbody_x", 0.05),
        ("wheelset_2_x", 0.001),
    ]:
        d.qpos[m.joint(name).qposadr[0]] = value
    full = np.zeros((m.nv, m.nv))
    wheels = [(m.joint(f"wheelset_{w[0]}_z").id, m.joint(f"wheelset_{w[0]}_roll").id,
               cp.contact_half_spacing * (1 if w.endswith("left") else -1),
               m.joint(f"track_{w}_sleeper_z").id) for w in WHEELS]  # fmt: skip
    lateral = [(m.joint(f"wheelset_{i}_y").id, m.joint(f"wheelset_{i}_yaw").id, m.joint(f"wheelset_{i}_x").id,
                m.joint(f"wheelset_{i}_spin").id, m.joint(f"bogie_{1 if i <= 2 else 2}_pitch").id)
               for i in range(1, 5)]  # fmt: skip
    jc = m.joint("carbody_x").id

    def contact_state():
        w = np.array([d.qpos[jz] + arm * d.qpos[jr] for jz, jr, arm, _ in wheels])
        wd = np.array([d.qvel[jz] + arm * d.qvel[jr] for jz, jr, arm, _ in wheels])
        zs = np.array([d.qpos[js] for *_, js in wheels])
        zsd = np.array([d.qvel[js] for *_, js in wheels])
        return w, wd, zs, zsd

    def energy():
        mujoco.mj_fullM(m, d, full)
        kinetic = 0.5 * d.qvel @ full @ d.qvel
        gravity = GRAVITY * np.sum(m.body_mass * d.xipos[:, 2])
        spring = 0.5 * el.stiffness * (el.jacobian @ d.qpos - el.spring_length) ** 2
        w, _, zs, _ = contact_state()
        n0, delta = spring_forces(cv, w, zs)
        elastic = np.sum(n0**2 / (2 * cv.pad_stiffness) + 0.4 * n0 * delta)
        # MuJoCo's potential: gravity and the springs that are MuJoCo tendons
        return kinetic + gravity + spring.sum() + elastic, gravity + spring[~el.folded].sum()

    def loss_power():
        tendons = np.sum(el.damping * (el.jacobian @ d.qvel) ** 2)
        w, wd, zs, zsd = contact_state()
        _, delta = spring_forces(cv, w, zs)
        kt = 1.5 * cv.hertz_constant * np.sqrt(delta)
        pads = np.sum(cv.pad_damping * (kt / (kt + cv.pad_stiffness)) ** 2 * (wd - zsd) ** 2)
        creep_work = 0.0
        force = drive_force(twin.drive_numeric, 0.0, d.qpos[jc], d.qvel[jc])
        for jy, jp, jx, js, jb in lateral:
            r = creep.wheelset_forces(cp, d.qpos[jy], d.qvel[jy], d.qpos[jp], d.qvel[jp],
                                      0.0, 0.0, 0.0, 30.0, xd=d.qvel[jx], spin_rate=d.qvel[js])  # fmt: skip
            creep_work += float(r["force_y"]) * d.qvel[jy] + float(r["moment_z"]) * d.qvel[jp]
            creep_work += float(r["force_x"]) * d.qvel[jx] + float(r["moment_spin"]) * d.qvel[js]
            slip = wheelset_slip(d.qvel[jx], d.qvel[js], cp.wheel_radius, 30.0)
            torque = 0.25 * cp.wheel_radius * force * slip_gain(twin.drive_numeric, force, slip)
            creep_work += torque * (d.qvel[js] - d.qvel[jb])
        return tendons + pads - creep_work

    m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    try:
        mujoco.mj_forward(m, d)
        e0, pot_mj = energy()
        # bookkeeping check: MuJoCo's own potential (gravity + its tendon springs) matches ours
        assert abs(d.energy[0] - pot_mj) < 1e-6 * abs(pot_mj)
        work = 0.0
        p_prev = loss_power()
        n = 6000
        for _ in range(n):
            mujoco.mj_step(m, d)
            mujoco.mj_forward(m, d)
            p = loss_power()
            work += 0.5 * (p + p_prev) * m.opt.timestep
            p_prev = p
        e1, _ = energy()
    finally:
        m.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    lost = e0 - e1
    assert lost > 0.5 * 1e3  # the perturbation stores kJ; most of it is dissipated in 3 s
    print(f"energy lost {lost:.3f} J, loss work {work:.3f} J, rel. diff {abs(lost - work) / work:.2e}")
    assert abs(lost - work) < 1e-3 * work, (lost, work)
