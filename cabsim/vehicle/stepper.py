"""Lockstep stepping of the EP09 twin: one input sample per :meth:`TwinStepper.step` (frame: see twin)."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from mujoco import rollout

from cabsim.errors import InputError, SimulationError
from cabsim.rotations import quat_matrix_entries
from cabsim.vehicle import creep
from cabsim.vehicle.derailment import DerailmentError, DerailmentMonitor
from cabsim.vehicle.health import divergence_limits
from cabsim.vehicle.results import TwinResult

if TYPE_CHECKING:
    from cabsim.vehicle.twin import Twin


class TwinStepper:
    """Lockstep stepping: ``.step()`` advances one dt and returns (f (3,), ω (3,)) at the step's time.

    Uses its own MjData and the same precomputed control vectors as the batch run (written with
    ``mj_setState``); the creep callback acts on every MjData of the model, so nothing is registered.

    Hot path (one call per sample, ``substeps`` ``mj_step`` each): the fine controls, the frame loads and
    rates are precomputed in blocks of :attr:`BLOCK` samples (the same elementwise arithmetic as the batch
    run, so the same numbers); the seat signal is plain float arithmetic in the order of
    :func:`rotate_world_to_local` (bit-identical to batch). MuJoCo warnings and non-finite states are
    checked once per block (and at once when the seat signal is not finite), still naming the time and
    the joint; a warning is reported at the sample whose step MuJoCo reset (:meth:`_warning_time`). The
    block check also applies the batch run's divergence limits (|q| > ``DIVERGENCE_LIMITS``), which the
    lockstep run did not check before.
    """

    #: Samples per precomputed block [-] (256 ms at 1 kHz).
    BLOCK = 256

    def __init__(self, twin: Twin, inputs) -> None:
        self.twin = twin
        self.inputs = inputs
        self.drive = twin.drive(inputs)
        self.data = twin.initial_data(self.drive)
        self.index = 0
        self.n = self.drive.ctrl.shape[0]
        m = twin.model
        self._qpos = np.empty((self.n, m.nq))
        self._qvel = np.empty((self.n, m.nv))
        self._sens = np.empty((self.n, m.nsensordata))
        self._files: list = []  # temporary files of store_history_on_disk
        self._time = np.asarray(inputs.time, dtype=float)
        # |q| beyond which the run counts as diverged, per joint (as the batch run)
        self._q_limit = divergence_limits(m)
        self._ns = int(self.drive.substeps)
        # views into the MjData buffers (stable for the life of self.data)
        d = self.data
        self._d_qpos, self._d_qvel, self._d_sens = d.qpos, d.qvel, d.sensordata
        seat = twin._seat
        self._iq = int(seat["driver_seat_quat"].start)
        self._ia = int(seat["driver_seat_acc"].start)
        self._ig = int(seat["driver_seat_gyro"].start)
        self._block_start = 0
        self._block_stop = 0
        self._checked = 0  # samples [0, _checked) passed the health check
        self._u = np.empty((0, twin.ncontrol))
        self._load: list[list[float]] = []
        self._rate: list[list[float]] = []
        self._spec = twin.control_spec
        self._monitor = DerailmentMonitor()  # flange climb, wheel lift, past flange: tested per block

    def _next_block(self, k: int) -> None:
        """Check the samples stepped so far, then precompute controls and frame signals from sample k."""
        self._check(k)
        creep.require_installed()
        b = min(k + self.BLOCK, self.n)
        self._u = self.drive.fine_ctrl(k, b)
        self._load = self.drive.carbody_load[k:b].tolist()
        self._rate = self.drive.frame_rate[k:b].tolist()
        self._block_start, self._block_stop = k, b

    def _warning_time(self, k: int) -> float:
        """Time [s] of the sample whose step MuJoCo reset after a warning, ``k`` samples stepped so far.

        The run's MjData starts at time 0 and advances ``dt`` per step; MuJoCo's automatic reset sets it
        back to 0 inside the step that raised the warning, so that step is ``steps - time / dt``. Without a
        reset (a warning that did not reset the state): the last sample stepped.
        """
        steps = k * self._ns
        since = float(self.data.time) / self.twin.dt
        if not np.isfinite(since) or abs(since - steps) <= 0.5:
            return float(self._time[k - 1])
        step = steps - round(since)
        return float(self._time[min(k - 1, max(0, step // self._ns))])

    def _check(self, k: int) -> None:
        """Raise SimulationError on a MuJoCo warning or a non-finite state of samples [checked, k)."""
        a = self._checked
        if k <= a:
            return
        d = self.data
        self.twin._check_warnings(d, self._warning_time(k))
        # _qpos[r], _qvel[r] and the sensors _sens[r] are of the state after the step of sample r - 1
        rows = slice(a + 1, k)
        bad = ~(
            np.isfinite(self._qpos[rows]).all(axis=1)
            & np.isfinite(self._qvel[rows]).all(axis=1)
            & np.isfinite(self._sens[rows]).all(axis=1)
        )
        if bad.any():
            r = a + 1 + int(np.flatnonzero(bad)[0])
            row = self._qpos[r]
            step = r - 1
            self._test_derailment(a, r)  # a derailment before the divergence is its cause
        elif not (np.isfinite(d.qpos).all() and np.isfinite(d.qacc).all()):
            row = np.where(np.isfinite(d.qacc), d.qpos, np.nan)
            step = k - 1
            self._test_derailment(a, k - 1)
        else:
            # finite: the divergence limits of the batch run, reported at the time of the state as there
            over = np.abs(self._qpos[a:k]) > self._q_limit
            if not over.any():
                self._test_derailment(a, k)
                self._checked = k
                return
            r = int(np.flatnonzero(over.any(axis=1))[0])
            self._test_derailment(a, a + r)
            name = self.twin.joint_names[int(np.flatnonzero(over[r])[0])]
            t = float(self._time[a + r])
            raise SimulationError(
                f"ep09 twin diverged at t = {t:.4f} s in joint '{name}'", time=t, element=name
            )
        cols = np.flatnonzero(~np.isfinite(row))
        name = self.twin.joint_names[int(cols[0])] if cols.size else "state"
        t = float(self._time[step])
        raise SimulationError(f"ep09 twin diverged at t = {t:.4f} s in joint '{name}'", time=t, element=name)

    def _history(self, a: int, b: int) -> TwinResult:
        """Return the :class:`TwinResult` of samples [a, b) from the whole-run drive (the batch numbers)."""
        fields = ("time", "distance", "speed", "curvature", "cant_angle")
        inputs = SimpleNamespace(**{f: np.asarray(getattr(self.inputs, f))[a:b] for f in fields})
        drive = replace(
            self.drive,
            ctrl=self.drive.ctrl[a:b],
            carbody_load=self.drive.carbody_load[a:b],
            frame_rate=self.drive.frame_rate[a:b],
        )
        out = self.twin._assemble(inputs, drive, self._qpos[a:b], self._qvel[a:b], self._sens[a:b])
        out.info.update({"backend": creep.backend_name(), "substeps": self.drive.substeps,
                         "mode": "lockstep", "static_wheel_load_n": self.twin.static_wheel_load})
        return out

    def _block_result(self, a: int, b: int) -> TwinResult:
        """Return the :class:`TwinResult` of samples [a, b) of the current block, from its own controls.

        Uses only what every stepper holds for the block being stepped (the controls of substep 0 of each
        sample, its frame loads and rates, the clock), so a stepper whose drive is built block by block
        (the real-time twin) is tested the same way.
        """
        start, ns = self._block_start, self._ns
        j = np.arange(a - start, b - start)
        clock = self.clock()
        fields = ("time", "distance", "speed", "curvature", "cant_angle")
        inputs = SimpleNamespace(**{f: np.asarray(getattr(clock, f))[a:b] for f in fields})
        drive = replace(self.drive, ctrl=self._u[j * ns], carbody_load=np.asarray(self._load)[j],
                        frame_rate=np.asarray(self._rate)[j])
        return self.twin._assemble(inputs, drive, self._qpos[a:b], self._qvel[a:b], self._sens[a:b])

    def _test_derailment(self, a: int, b: int) -> None:
        """Feed samples [a, b) to the derailment monitor; raise DerailmentError at a trip.

        The error carries the run up to the trip sample where the stepper holds the whole run's drive.
        """
        if b <= a or a < self._block_start or b > self._block_stop:
            return
        event = self._monitor.update(self._block_result(a, b))
        if event is not None:
            whole = self.drive.ctrl.shape[0] >= event.index + 1
            raise DerailmentError(event, self._history(0, event.index + 1) if whole else None)

    def step(self) -> tuple[np.ndarray, np.ndarray]:
        """Advance one input sample (``substeps`` model steps); returns seat f [m/s²] and ω [rad/s] at t_k."""
        k = self.index
        if k >= self.n:
            raise SimulationError(
                f"ep09 stepper: inputs exhausted after {self.n} steps", time=k * self.twin.dt
            )
        if k >= self._block_stop:
            self._next_block(k)
        j = k - self._block_start
        d = self.data
        m = self.twin.model
        set_state, spec = mujoco.mj_setState, self._spec
        u = self._u
        ns = self._ns
        self._qpos[k] = self._d_qpos
        self._qvel[k] = self._d_qvel
        sens = self._sens[k]
        set_state(m, d, u[j * ns], spec)
        mujoco.mj_step(m, d)
        sens[:] = self._d_sens  # the first substep's sensors: evaluated at t_k (as the rollout records)
        for i in range(j * ns + 1, (j + 1) * ns):
            set_state(m, d, u[i], spec)
            mujoco.mj_step(m, d)
        self.index = k + 1
        # seat signal (Twin.seat_signal): f = acc - Rᵀ l, ω = gyro + Rᵀ ω_F, in rotate_world_to_local's order
        iq, ia, ig = self._iq, self._ia, self._ig
        s = sens.tolist()
        r00, r10, r20, r01, r11, r21, r02, r12, r22 = quat_matrix_entries(*s[iq : iq + 4])
        lx, ly, lz = self._load[j]
        ox, oy, oz = self._rate[j]
        f0 = s[ia] - (r00 * lx + r10 * ly + r20 * lz)
        f1 = s[ia + 1] - (r01 * lx + r11 * ly + r21 * lz)
        f2 = s[ia + 2] - (r02 * lx + r12 * ly + r22 * lz)
        w0 = s[ig] + (r00 * ox + r10 * oy + r20 * oz)
        w1 = s[ig + 1] + (r01 * ox + r11 * oy + r21 * oz)
        w2 = s[ig + 2] + (r02 * ox + r12 * oy + r22 * oz)
        total = f0 + f1 + f2 + w0 + w1 + w2
        if total - total != 0.0 or k + 1 == self.n:  # not finite (NaN or inf), or the last sample
            self._check(k + 1)
        return np.array((f0, f1, f2)), np.array((w0, w1, w2))

    def advance(self, count: int) -> tuple[np.ndarray, np.ndarray]:
        """Advance ``count`` input samples at once (fewer at the end); returns seat f, ω (count, 3) each.

        One ``mujoco.rollout`` over the block's fine controls, continuing from this stepper's MjData (full
        physics state and solver warm start), as the batch run continues from chunk to chunk: the same
        numbers as ``count`` calls of :meth:`step` and as :meth:`Twin.run_inputs`. The seat signal is the
        batch run's :meth:`Twin.seat_signal`; the health and derailment checks of :meth:`step` run on the
        block.
        """
        k = self.index
        b = min(k + int(count), self.n)
        if b <= k:
            raise SimulationError(
                f"ep09 stepper: inputs exhausted after {self.n} steps", time=k * self.twin.dt
            )
        self._check(k)
        creep.require_installed()
        # the block's controls and frame signals, as _next_block keeps them (the health checks read them)
        self._u = self.drive.fine_ctrl(k, b)
        self._load = self.drive.carbody_load[k:b]
        self._rate = self.drive.frame_rate[k:b]
        self._block_start, self._block_stop = k, b
        m, d, ns = self.twin.model, self.data, self._ns
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        x = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, x, spec)
        nq, nv = m.nq, m.nv
        state, sensordata = rollout.rollout(
            m, d, x[None, :], self._u[None, :, :], control_spec=self._spec,
            initial_warmstart=d.qacc_warmstart.copy()[None, :],
        )  # fmt: skip
        state, sensordata = state[0], sensordata[0]
        self._qpos[k] = x[1 : 1 + nq]
        self._qvel[k] = x[1 + nq : 1 + nq + nv]
        self._qpos[k + 1 : b] = state[ns - 1 : -1 : ns, 1 : 1 + nq]
        self._qvel[k + 1 : b] = state[ns - 1 : -1 : ns, 1 + nq : 1 + nq + nv]
        sens = self._sens[k:b]
        sens[:] = sensordata[::ns]
        self.index = b  # a later step() precomputes its own block (index == _block_stop)
        self._check(b)
        return self.twin.seat_signal(sens, self.drive, slice(k, b))

    def result(self) -> TwinResult:
        """Return the :class:`TwinResult` of the samples stepped so far (same numbers as the batch run)."""
        k = self.index
        self._check(k)
        return self._history(0, k)

    def clock(self):
        """Return the run's track inputs: time, distance, speed, curvature, cant_angle (n,) each."""
        return self.inputs

    def store_history_on_disk(self) -> None:
        """Keep the state histories (written every step, read by the divergence checks) in a temporary file.

        The (n, nq), (n, nv) and (n, nsensordata) histories become ``numpy.memmap`` arrays on unlinked
        temporary files: the same numbers, the pages go to reclaimable page cache instead of process memory
        (1608 B per step: 58 + 58 + 85 values, the sensors with the callback's wheel outputs; 5.8 GB per
        simulated hour at 1 kHz). Call before the first :meth:`step`; the files
        are closed (and so deleted) by :meth:`close`.
        """
        import tempfile

        if self.index:
            raise InputError("store_history_on_disk: call it before the first step")
        for name in ("_qpos", "_qvel", "_sens"):
            history = getattr(self, name)
            handle = tempfile.TemporaryFile(prefix="cabsim-twin-history-")
            setattr(self, name, np.memmap(handle, dtype=history.dtype, mode="w+", shape=history.shape))
            self._files.append(handle)

    def close(self) -> None:
        """Close the history files of :meth:`store_history_on_disk` (the creep callback needs no release)."""
        while self._files:
            self._files.pop().close()
