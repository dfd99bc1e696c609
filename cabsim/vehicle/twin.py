r"""The EP09 vehicle twin: MuJoCo model in the moving, canted track frame, driven by track inputs.

Frame and loads
---------------
MuJoCo's world is the track frame F that moves along the route with the carbody's track point s(t) at
speed v(t), heading ψ_t (dψ_t/dt = v κ) and rolled by the cant angle φ_t (positive: left rail high).
The frame is rigid: a point r = (x, y, z) of F (origin on the track centre at s, rail-top level)
has the inertial acceleration, expressed in F,

    a_F(r) = a_0 + ω̇_F × r + ω_F × (ω_F × r),   a_0 = (v̇, v² κ cos φ, −v² κ sin φ),
    ω_F = (φ̇, ψ̇ sin φ, ψ̇ cos φ),  ψ̇ = v κ,  ψ̈ = v² κ' + v̇ κ,

and gravity is g_F = (0, −g sin φ, −g cos φ). The cant φ(s) is the route's, rounded over
``RAIL_BENDING_LENGTH`` (the rails cannot follow the kinks of a linear ramp), so φ̇ and φ̈ are finite.
The twist of the track under the vehicle enters as rail heights ±b0 (φ(s + a_i) − φ(s)) of axle i and
the curve under each axle as its versine and heading (:meth:`Twin.curve_geometry`).
Relative to F Newton's law reads m a_rel = F_susp + m g_F − m a_F(r_b), I α_rel = M_susp − I ω̇_F
(small angles). MuJoCo already applies g_MJ = (0, 0, −g), so every body receives the load per unit mass

    l(r_b) = g_F − g_MJ − a_F(r_b)    [m/s²]

as the applied force ``qfrc_applied`` = body mass × l on its slide joints and −I ω̇_F (I: its moment of
inertia about the axis) on its hinge joints. Neglected: the state-dependent
terms 2 ω_F × v_rel and ω̇_F × u_rel (below 0.03 m/s² at the seat in a 100 m / 150 mm ramp at
160 km/h, tested against the inertial finite difference of the seat position).

Seat signal
-----------
The accelerometer at ``driver_seat`` reads r = R_sᵀ (a_rel − g_MJ). The true specific force is
f = a − g = R_sᵀ (a_rel + a_F − g_F) = R_sᵀ (a_rel − g_MJ − l), hence

    f = r − R_sᵀ l(r_seat),           ω = gyro + R_sᵀ ω_F,

with R_s the seat orientation relative to F (sensor ``driver_seat_quat``). Checks: at the balance speed
of a canted curve f_y ≈ 0; with cant deficiency f_y ≈ (v²/R − g h/s)(1 + roll coefficient).

Excitation
----------
Each wheel's vertical rail position (irregularity, joint and turnout events, track twist) and its rate,
the lateral rail positions (irregularity + the versine of the track under the axle,
:meth:`Twin.curve_geometry`), the alignment rates, the local track headings, the curvature and the speed
enter as ``userdata`` read by the wheel-rail callback (:mod:`cabsim.vehicle.creep`): the vertical contact
force of each wheel (Hertz on the rail pad of its lumped track) is computed there from the state and these
inputs. The model has no actuators (``ctrl`` is empty). The lumped track masses under the wheels take
no frame loads: they stay in place while the frame moves over them. The whole run
is therefore a sequence of control vectors ``[ctrl | qfrc_applied | userdata]`` (``Twin.control_spec``),
rolled out in C by ``mujoco.rollout``; the lockstep :class:`TwinStepper` applies the same vectors with
``mj_setState`` and ``mj_step`` and gives bit-identical numbers. The model steps at 0.5 ms; each input
sample (scenario dt, a multiple of 0.5 ms) is split into substeps with linearly interpolated controls,
and outputs are the sensors and states at the input sample times.

:meth:`Twin.load` compiles ``models/ep09.xml`` with its plain spring-damper tendons folded into that
callback (:func:`cabsim.vehicle.suspension.fold`: MuJoCo's tendon forces to rounding, a quarter of their
cost per step); ``Twin(mujoco.MjModel.from_xml_path(path))`` runs the file as MuJoCo alone compiles it.
"""

from __future__ import annotations

import time as _time
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout
from tqdm import tqdm

from cabsim.errors import SimulationError
from cabsim.paths import MODELS_DIR
from cabsim.rotations import rotate_world_to_local
from cabsim.vehicle import creep, derailment, suspension
from cabsim.vehicle.contact.wheelset import CONTACT_NUMERIC
from cabsim.vehicle.contact_outputs import contact_outputs, linear_lateral_forces, recorded_outputs
from cabsim.vehicle.drive import RAIL_BENDING_LENGTH, curve_geometry, drive_signals
from cabsim.vehicle.equilibrium import newton, settle_spin
from cabsim.vehicle.health import check_divergence, joint_limit_kind
from cabsim.vehicle.parameters import EP09, EP09Parameters
from cabsim.vehicle.results import WHEELS, DriveSignals, TwinResult
from cabsim.vehicle.stepper import TwinStepper
from cabsim.vehicle.wheel_rail.traction import DRIVE_NUMERIC
from cabsim.vehicle.wheel_rail.vertical import normal_forces

__all__ = ["RAIL_BENDING_LENGTH", "WHEELS", "DriveSignals", "Twin", "TwinResult", "TwinStepper",
           "rotate_world_to_local"]


#: [-] slip bracket of the start's spin velocities (:func:`cabsim.vehicle.equilibrium.settle_spin`)
SPIN_SLIP_BOUND = 0.05


class Twin:
    """The EP09 twin: a compiled MuJoCo model with named accessors; see the module docstring."""

    def __init__(self, model: mujoco.MjModel, parameters: EP09Parameters = EP09, path: str | None = None):
        self.model = model
        self.parameters = parameters
        self.path = path
        m = model
        creep.check_model(m)
        suspension.check_model(m)
        self.creep = creep.CreepParameters.from_model(m)
        self._contact_numeric = np.ascontiguousarray(m.numeric(CONTACT_NUMERIC).data, dtype=np.float64)
        self.drive_numeric = np.ascontiguousarray(m.numeric(DRIVE_NUMERIC).data, dtype=np.float64)
        self.vertical = creep.vertical_parameters(m)
        creep.install()
        # per-step inputs: [ctrl | qfrc_applied | userdata], the layout of mj_getState/mj_setState
        st = mujoco.mjtState
        self.control_spec = int(st.mjSTATE_CTRL | st.mjSTATE_QFRC_APPLIED | st.mjSTATE_USERDATA)
        self.ncontrol = mujoco.mj_stateSize(m, self.control_spec)
        qfrc0, user0 = m.nu, m.nu + m.nv
        if self.ncontrol != user0 + m.nuserdata:
            raise SimulationError(
                f"ep09 model: control vector of {self.ncontrol} values, expected {user0 + m.nuserdata}"
            )
        # the drive keeps the columns before the callback's outputs block, the tail of userdata (0 in every
        # control vector: the callback writes it each step)
        out = int(m.numeric(creep.CREEP_NUMERIC).data[creep.OUTPUT_ADDRESS])
        self.drive_columns = user0 + out if out + creep.N_OUTPUTS == m.nuserdata else self.ncontrol
        self.dt = float(m.opt.timestep)
        self._seat = {
            n: slice(
                m.sensor_adr[m.sensor(n).id], m.sensor_adr[m.sensor(n).id] + m.sensor_dim[m.sensor(n).id]
            )
            for n in ("driver_seat_acc", "driver_seat_gyro", "driver_seat_quat", "driver_seat_linvel")
        }
        # frame load of each joint (body, component) → (control column, gain): the body mass on slide
        # joints, its moment of inertia about the axis on hinge joints (qfrc_applied = gain × load)
        self._load_ids = {}
        for jnt in range(m.njnt):
            b = int(m.jnt_bodyid[jnt])
            if m.body(b).name.startswith("track_"):
                continue  # the lumped track stays in place under the moving frame: no frame loads
            axis = int(np.argmax(np.abs(m.jnt_axis[jnt])))
            slide = m.jnt_type[jnt] == mujoco.mjtJoint.mjJNT_SLIDE
            comp = ("x", "y", "z")[axis] if slide else ("roll", "pitch", "yaw")[axis]
            if m.jnt_user[jnt][0] == creep.ROLE_SPIN:
                comp = "spin"  # a wheelset about its axle: the rolling acceleration too (drive.py)
            gain = float(m.body_mass[b]) if slide else float(m.body_inertia[b][axis])
            self._load_ids[(m.body(b).name, comp)] = (qfrc0 + int(m.jnt_dofadr[jnt]), gain)
        self._body_x = {m.body(b).name: float(m.body_pos[b][0]) for b in range(1, m.nbody)}
        # mass the speed profile accelerates [kg]: the vehicle's bodies and its axles' spin inertia / r0²
        r0 = self.creep.wheel_radius
        self.rolling_mass = sum(gain if comp != "spin" else gain / r0**2
                                for (_, comp), (_, gain) in self._load_ids.items() if comp in ("x", "spin"))
        self._body_z = {m.body(b).name: float(m.body_pos[b][2]) for b in range(1, m.nbody)}
        # control column of each creep input (creep.INPUTS: speed, curvature, y_rail_<wheel>, ...)
        self._carrier = {n: user0 + k for n, k in creep.input_addresses(m).items()}
        for j in range(m.njnt):
            if m.jnt_qposadr[j] != m.jnt_dofadr[j]:
                raise SimulationError(
                    "ep09 model: only slide/hinge joints are supported", element=m.joint(j).name
                )
        self.joint_names = [m.joint(j).name for j in range(m.njnt)]
        # DOFs of the static equilibrium: all but the wheelsets' spin; the longitudinal loads it leaves out
        kinds = [joint_limit_kind(m, j) for j in range(m.njnt)]
        #: DOF indices of the wheelsets' spin hinges (cyclic coordinates: no force depends on their angle)
        self.spin_dofs = np.array([int(m.jnt_dofadr[j]) for j, k in enumerate(kinds) if k == "spin"],
                                  dtype=int)
        self._static_dofs = np.array([int(m.jnt_dofadr[j]) for j, k in enumerate(kinds) if k != "spin"])
        self._longitudinal_controls = (
            np.array([int(m.jnt_dofadr[j]) for j, k in enumerate(kinds) if k == "longitudinal"]),
            self._carrier["traction_force"] - (m.nu + m.nv),
        )
        #: the linear elements (suspension, track), folded or MuJoCo tendons, in ep09.xml's order
        self.linear_elements = suspension.linear_elements(m)
        self.static_wheel_load = self.vertical.static_load
        # joint ids of each wheel's contact kinematics: (wheelset bounce, roll, lever arm ±b0, sleeper)
        b0 = self.creep.contact_half_spacing
        self._wheel_joints = [
            (m.joint(f"wheelset_{w[0]}_z").id, m.joint(f"wheelset_{w[0]}_roll").id,
             b0 if w.endswith("left") else -b0, m.joint(f"track_{w}_sleeper_z").id)
            for w in WHEELS
        ]  # fmt: skip

    # ------------------------------------------------------------------ construction
    @classmethod
    def load(cls, path: str | Path | None = None, parameters: EP09Parameters = EP09) -> Twin:
        """Load the twin from ``path`` (default ``models/ep09.xml``), its spring-damper tendons folded.

        The model is compiled by :func:`cabsim.vehicle.suspension.fold`: the same dynamics as the file
        compiled by MuJoCo alone (which ``Twin(mujoco.MjModel.from_xml_path(path))`` runs), the linear
        spring-dampers evaluated in the compiled callback.
        """
        p = Path(path) if path is not None else MODELS_DIR / "ep09.xml"
        return cls(suspension.fold(mujoco.MjSpec.from_file(str(p))), parameters, str(p))

    @classmethod
    def from_xml(cls, xml: str, parameters: EP09Parameters = EP09) -> Twin:
        """Return the twin of an MJCF string (e.g. :func:`~cabsim.vehicle.model_builder.build_xml`)."""
        return cls(suspension.fold(mujoco.MjSpec.from_string(xml)), parameters)

    @property
    def axle_positions(self) -> tuple[float, float, float, float]:
        """Axle offsets ahead of the carbody centre [m] (for ``cabsim.track.build_inputs``)."""
        return tuple(self._body_x[f"wheelset_{i}"] for i in range(1, 5))

    def home_data(self) -> mujoco.MjData:
        """Return a fresh MjData at the ``home`` keyframe (static equilibrium)."""
        d = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, d, self.model.key("home").id)
        return d

    def initial_data(self, drive: DriveSignals, *, iterations: int = 6) -> mujoco.MjData:
        """MjData at the static equilibrium under the first input sample (rails, loads), at rest.

        Newton iterations on qacc(q, q̇ = 0) = 0 with a finite-difference Jacobian (the model is linear
        but for the flange and bump stops, so this converges in one or two steps). Starting here avoids
        the impact a rail position at t = 0 different from the home keyframe would cause. The spin hinges
        are cyclic and left out; the speed profile's longitudinal load on the slides and its traction
        effort are left out too (under traction or braking the balance is a rolling one: creep forces
        need motion). With the profile contact the wheelsets first get the spin velocity at which they
        roll on their contact radii (:func:`cabsim.vehicle.equilibrium.settle_spin`), then the damped
        Newton steps run at it; at the end the spin balances the drive's torque as well.
        """
        m = self.model
        d = self.home_data()
        self.set_controls(d, drive.row(0))
        # first guess: wheelsets sit on their rails (the static approach is kept: every wheel in contact)
        b0 = self.parameters.contact_half_spacing
        zc = self._carrier
        for i in range(4):
            zl = drive.ctrl[0, zc[f"z_rail_{i + 1}_left"]]
            zr = drive.ctrl[0, zc[f"z_rail_{i + 1}_right"]]
            d.qpos[m.jnt_qposadr[m.joint(f"wheelset_{i + 1}_z").id]] = 0.5 * (zl + zr)
            d.qpos[m.jnt_qposadr[m.joint(f"wheelset_{i + 1}_roll").id]] = (zl - zr) / (2 * b0)
        creep.require_installed()
        # Newton on the linear contact model (smooth), then damped Newton steps on the run's model (its
        # FASTSIM forces saturate: a step is kept only where it lowers |qacc|)
        model_col = self._carrier["contact_model"] - (m.nu + m.nv)
        run_model = float(d.userdata[model_col])
        d.userdata[model_col] = creep.CONTACT_LINEAR
        free, spin = self._static_dofs, self.spin_dofs
        x_load, traction = self._longitudinal_controls
        saved = d.qfrc_applied[x_load].copy(), float(d.userdata[traction])
        d.qfrc_applied[x_load], d.userdata[traction] = 0.0, 0.0
        newton(m, d, iterations, damped=False, free=free)
        v0 = max(float(drive.ctrl[0, self._carrier["speed"]]), self.creep.min_speed)
        bound = SPIN_SLIP_BOUND * v0 / self.creep.wheel_radius
        d.userdata[model_col] = run_model
        if run_model != creep.CONTACT_LINEAR:
            # the wheels roll on their contact radii (no longitudinal creep left to push the vehicle
            # along its slides), then the profile contact's equilibrium at that spin
            settle_spin(m, d, spin, bound)
            newton(m, d, iterations, damped=True, free=free)
        d.qfrc_applied[x_load], d.userdata[traction] = saved
        d.qvel[np.setdiff1d(np.arange(m.nv), spin)] = 0.0
        # wheelsets move with their rails (vertical, roll) at t = 0, so the run starts without impact
        for i in range(4):
            zl, zr = drive.rail_rate0[2 * i], drive.rail_rate0[2 * i + 1]
            d.qvel[m.jnt_dofadr[m.joint(f"wheelset_{i + 1}_z").id]] = 0.5 * (zl + zr)
            d.qvel[m.jnt_dofadr[m.joint(f"wheelset_{i + 1}_roll").id]] = (zl - zr) / (2 * b0)
        settle_spin(m, d, spin, bound)  # with the profile's traction effort: its creep from the start
        mujoco.mj_forward(m, d)
        d.time = 0.0
        return d

    def set_controls(self, d: mujoco.MjData, row: np.ndarray) -> None:
        """Write one control vector [ctrl | qfrc_applied | userdata] (:attr:`control_spec`) into ``d``."""
        mujoco.mj_setState(self.model, d, row, self.control_spec)

    # ------------------------------------------------------------------ inputs → controls
    def drive(self, inputs) -> DriveSignals:
        """Control sequence and seat-frame corrections for the given track inputs (:func:`drive_signals`)."""
        return drive_signals(self, inputs)

    def curve_geometry(self, s: np.ndarray, v: np.ndarray, kappa: np.ndarray, ds: float = 0.05,
                       table: tuple[np.ndarray, np.ndarray] | None = None):
        """Position and heading of the track under each axle (:func:`cabsim.vehicle.drive.curve_geometry`)."""
        return curve_geometry(self, s, v, kappa, ds, table)

    # ------------------------------------------------------------------ runs
    def run(self, scenario) -> TwinResult:
        """Run a scenario: ``cabsim.track.build_inputs(scenario, axle_positions)`` then :meth:`run_inputs`."""
        from cabsim.track import build_inputs

        return self.run_inputs(build_inputs(scenario, self.axle_positions))

    def run_inputs(self, inputs, *, chunk_seconds: float = 10.0, progress: bool | None = None) -> TwinResult:
        """Run the twin over the whole input with ``mujoco.rollout`` (C loop, no Python per step).

        The run is rolled out in chunks of ``chunk_seconds`` [s] (memory bound, progress bar), each
        continuing from the full physics state and solver warm start of the previous one.
        """
        t_start = _time.perf_counter()
        drive = self.drive(inputs)
        t_drive = _time.perf_counter()
        n = drive.ctrl.shape[0]
        ns = drive.substeps
        m = self.model
        d = self.initial_data(drive)
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        x = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, x, spec)
        nq, nv = m.nq, m.nv
        qpos, qvel, sens = np.empty((n, nq)), np.empty((n, nv)), np.empty((n, m.nsensordata))
        per_chunk = max(1, round(chunk_seconds / (ns * self.dt)))
        steps = per_chunk * ns  # buffers reused by every chunk (rollout's checks would copy and allocate)
        ubuf, sbuf, ybuf = (np.zeros((1, steps, w)) for w in (self.ncontrol, x.size, m.nsensordata))
        show = progress if progress is not None else n * ns * self.dt > 60.0
        creep.require_installed()
        t0 = _time.perf_counter()
        warm = d.qacc_warmstart.copy()
        lift = derailment.DerailmentMonitor()
        for a in tqdm(range(0, n, per_chunk), desc="ep09 twin", unit="chunk", disable=not show):
            b = min(a + per_chunk, n)
            k = (b - a) * ns
            drive.fine_ctrl(a, b, out=ubuf[0, :k])
            state, sensordata = rollout.rollout(
                [m], [d], x[None, :], ubuf[:, :k], control_spec=self.control_spec, nstep=k,
                initial_warmstart=warm[None, :], state=sbuf[:, :k], sensordata=ybuf[:, :k], skip_checks=True,
            )  # fmt: skip
            state, sensordata = state[0], sensordata[0]
            # the rollout records the state after each step and that step's sensors (evaluated before
            # integration): sample k is the state and the sensors at t_k = substep 0 of sample k.
            qpos[a] = x[1 : 1 + nq]
            qvel[a] = x[1 + nq : 1 + nq + nv]
            qpos[a + 1 : b] = state[ns - 1 : -1 : ns, 1 : 1 + nq]
            qvel[a + 1 : b] = state[ns - 1 : -1 : ns, 1 + nq : 1 + nq + nv]
            sens[a:b] = sensordata[::ns]
            start_time = x[0]
            x = state[-1].copy()
            warm = d.qacc_warmstart.copy()
            if not np.isfinite(x).all():
                break
            if any(w.number > 0 for w in d.warning):  # the failing step's time only when one is reported
                self._check_warnings(d, self._first_bad_time(state, start_time, inputs, a, b, ns))
            # wheel lift after each chunk (Q alone, no outputs to assemble): the run stops at a lift
            if lift.update(self._lift_rows(inputs, drive, (qpos, qvel, sens), a, b)) is not None:
                self._derailment_before(inputs, drive, (qpos, qvel, sens), b)
        t_roll = _time.perf_counter()
        try:
            check_divergence(self.model, self.joint_names, qpos, qvel, sens, inputs.time)
        except SimulationError as diverged:  # a run that derailed first reports the derailment, its cause
            k = int(np.searchsorted(np.asarray(inputs.time), diverged.time)) if diverged.time else 0
            if k > 1:
                self._derailment_before(inputs, drive, (qpos, qvel, sens), k, diverged)
            raise
        result = self._assemble(inputs, drive, qpos, qvel, sens)
        event = derailment.DerailmentMonitor().update(result)  # every criterion, over the whole run
        if event is not None:
            raise derailment.DerailmentError(event, derailment.truncate(result, event.index + 1))
        t_end = _time.perf_counter()
        wall = t_end - t_start
        sim_time = n * ns * self.dt
        result.info.update(
            {
                "backend": creep.backend_name(),
                "wall_time_s": wall,
                "substeps": ns,
                "static_wheel_load_n": self.static_wheel_load,
                "real_time_factor": sim_time / wall if wall > 0 else float("inf"),
                "timings_s": {
                    "controls": t_drive - t_start,
                    "equilibrium": t0 - t_drive,
                    "rollout": t_roll - t0,
                    "outputs": t_end - t_roll,
                },
            }
        )
        return result

    def stepper(self, inputs) -> TwinStepper:
        """Return a lockstep stepper over ``inputs`` (same numbers as :meth:`run_inputs`)."""
        return TwinStepper(self, inputs)

    # ------------------------------------------------------------------ outputs
    def seat_signal(self, sensordata: np.ndarray, drive: DriveSignals, rows) -> tuple[np.ndarray, np.ndarray]:
        """Seat specific force and angular velocity (module docstring) from sensor rows."""
        quat = sensordata[..., self._seat["driver_seat_quat"]]
        acc = sensordata[..., self._seat["driver_seat_acc"]]
        gyro = sensordata[..., self._seat["driver_seat_gyro"]]
        f = acc - rotate_world_to_local(quat, drive.carbody_load[rows])
        omega = gyro + rotate_world_to_local(quat, drive.frame_rate[rows])
        return f, omega

    def _first_bad_time(self, state: np.ndarray, start_time: float, inputs, a: int, b: int, ns: int) -> float:
        """Time [s] of the input sample whose step first went wrong in a rolled-out chunk.

        A step went wrong where its state is non-finite or its simulation time is not the previous one plus
        ``dt`` (MuJoCo's automatic reset after a warning such as mjWARN_BADQACC sets the time back to 0).
        Without such a step (a warning that did not reset), the chunk's last sample.
        """
        times = state[:, 0]
        expected = start_time + self.dt * np.arange(1, times.size + 1)
        bad = ~np.isfinite(state).all(axis=1) | ~(np.abs(times - expected) <= 0.5 * self.dt)
        clock = np.asarray(inputs.time)
        if not bad.any():
            return float(clock[b - 1])
        return float(clock[min(b - 1, a + int(np.argmax(bad)) // ns)])

    def _check_warnings(self, d: mujoco.MjData, time_s: float) -> None:
        """Raise SimulationError if MuJoCo raised a warning (e.g. bad qacc: it then resets the state)."""
        for w in range(len(d.warning)):
            if d.warning[w].number > 0:
                kind = mujoco.mjtWarning(w).name
                info = int(d.warning[w].lastinfo)
                element = (
                    self.joint_names[info]
                    if kind in ("mjWARN_BADQACC", "mjWARN_BADQVEL", "mjWARN_BADQPOS")
                    and info < len(self.joint_names)
                    else kind
                )
                raise SimulationError(
                    f"ep09 twin: MuJoCo warning {kind} (info {info}) by t = {time_s:.4f} s",
                    time=time_s,
                    element=element,
                )

    def _assemble(self, inputs, drive, qpos, qvel, sensordata) -> TwinResult:
        n = qpos.shape[0]
        f, omega = self.seat_signal(sensordata, drive, slice(0, n))
        wheels = recorded_outputs(self, sensordata)  # the callback's values at the sample times
        contact = self.contact_outputs(qpos, qvel, drive.ctrl, wheels["normal"].copy(), wheels)
        lateral = contact.pop("wheel_y")
        q = contact.pop("wheel_q")
        q0 = self.static_wheel_load
        with np.errstate(divide="ignore", invalid="ignore"):
            y_over_q = np.where(q > 1.0, lateral / np.maximum(q, 1.0), np.nan)
        # the vehicle's suspension only (the lumped track's springs are not reported)
        el = self.linear_elements
        kept = [t for t, name in enumerate(el.names) if not name.startswith("track_")]
        deflection = qpos @ el.jacobian[kept].T
        deflections = {el.names[t]: deflection[:, i] for i, t in enumerate(kept)}
        bodies = {}
        for j, name in enumerate(self.joint_names):
            bodies[name] = qpos[:, j]
            bodies[f"{name}_vel"] = qvel[:, j]
        return TwinResult(
            time=np.asarray(inputs.time, dtype=float),
            distance=np.asarray(inputs.distance, dtype=float),
            speed=np.asarray(inputs.speed, dtype=float),
            curvature=np.asarray(inputs.curvature, dtype=float),
            cant_angle=np.asarray(inputs.cant_angle, dtype=float),
            seat_specific_force=f,
            seat_angular_velocity=omega,
            wheel_q=q,
            wheel_y=lateral,
            y_over_q=y_over_q,
            dq_over_q=(q - q0) / q0,
            suspension=deflections,
            bodies=bodies,
            **contact,
        )

    def _lift_rows(self, inputs, drive: DriveSignals, states: tuple, a: int, b: int):
        """Return samples [a, b): time, distance and wheel loads Q only (what the wheel-lift test reads)."""
        from types import SimpleNamespace

        sens = states[2]
        return SimpleNamespace(time=np.asarray(inputs.time)[a:b], distance=np.asarray(inputs.distance)[a:b],
                               wheel_q=recorded_outputs(self, sens[a:b])["normal"])

    def _derailment_before(self, inputs, drive: DriveSignals, states: tuple, k: int, cause=None) -> None:
        """Raise DerailmentError if samples [0, k) derailed (every criterion; the run kept up to the trip)."""
        head = self._assemble_rows(inputs, drive, states, 0, k)
        event = derailment.DerailmentMonitor().update(head)
        if event is not None:
            raise derailment.DerailmentError(event, derailment.truncate(head, event.index + 1)) from cause

    def _assemble_rows(self, inputs, drive: DriveSignals, states: tuple, a: int, b: int) -> TwinResult:
        """Return the :class:`TwinResult` of samples [a, b) of a run (states: qpos, qvel, sensordata)."""
        qpos, qvel, sens = states
        out = self._assemble(*_rows(inputs, drive, a, b), qpos[a:b], qvel[a:b], sens[a:b])
        out.info.update({"backend": creep.backend_name(), "substeps": drive.substeps,
                         "static_wheel_load_n": self.static_wheel_load})
        return out

    def contact_outputs(self, qpos, qvel, ctrl, normal, wheels=None) -> dict[str, np.ndarray]:
        """Wheel-rail outputs of the run (:func:`cabsim.vehicle.contact_outputs.contact_outputs`)."""
        return contact_outputs(self, qpos, qvel, ctrl, normal, wheels)

    def vertical_forces(self, qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray) -> np.ndarray:
        """Vertical contact force on each wheel Q (N, 8) [N] from states and controls (order WHEELS).

        The callback's own function (:func:`cabsim.vehicle.wheel_rail.vertical.normal_force`) on the
        sampled states: the force at t_k of the state and the inputs at t_k.
        """
        out = np.empty((qpos.shape[0], 8))
        for k, (jz, jr, arm, js) in enumerate(self._wheel_joints):
            w = qpos[:, jz] + arm * qpos[:, jr] - ctrl[:, self._carrier[f"z_rail_{WHEELS[k]}"]]
            wd = qvel[:, jz] + arm * qvel[:, jr] - ctrl[:, self._carrier[f"z_rail_rate_{WHEELS[k]}"]]
            out[:, k] = normal_forces(self.vertical, w, wd, qpos[:, js], qvel[:, js])[0]
        return out

    def lateral_forces(self, qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray,
                       normal: np.ndarray | None = None) -> np.ndarray:
        """Lateral rail force on each wheel Y (N, 8) [N], linear model (:func:`linear_lateral_forces`)."""
        return linear_lateral_forces(self, qpos, qvel, ctrl, normal)


def _rows(inputs, drive: DriveSignals, a: int, b: int):
    """Return samples [a, b) of the track inputs (the fields ``_assemble`` reads) and of the drive."""
    from dataclasses import replace
    from types import SimpleNamespace

    fields = ("time", "distance", "speed", "curvature", "cant_angle")
    rows = SimpleNamespace(**{f: np.asarray(getattr(inputs, f))[a:b] for f in fields})
    return rows, replace(drive, ctrl=drive.ctrl[a:b], carbody_load=drive.carbody_load[a:b],
                         frame_rate=drive.frame_rate[a:b])
