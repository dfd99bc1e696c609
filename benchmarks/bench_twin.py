"""Benchmark: EP09 twin, 10 km at 160 km/h on FRA class 6 track, vs the same model stepped bare.

Whole run = twin.run_inputs (controls from the track inputs, static equilibrium, mujoco.rollout with the
compiled callback, outputs). Bare = mujoco.rollout of the same vehicle, ``models/ep09.xml`` compiled by
MuJoCo alone (its suspension and track springs as MuJoCo tendons), same number of steps, without the
twin's callbacks (no wheel-rail contact, no wheel outputs) and without input or output processing: from
the run's own start state with the run's own control vectors (each chunk's computed outside the timer),
so that whole / bare is what the twin's code adds to MuJoCo stepping the model. The twin itself runs the
file as :func:`cabsim.vehicle.suspension.fold` compiles it (the same spring-dampers evaluated in its
callback); that model stepped bare, without any spring-damper, is printed too: MuJoCo's share of the
twin's steps. Also printed: bare stepping from the model's home state with no controls, about 10 %
cheaper per step: there the vehicle falls with every hinge angle exactly 0 (the same start with the
hinges at 1 mrad costs what the run's start costs).
Building the track inputs (spectra realization, route) is timed separately. Warm-up run first, then
the median of --repeats, in wall-clock time and in the process's CPU time (less sensitive to the
machine's other jobs), and the fastest repeat of each (the least disturbed by other jobs on a shared
machine).

    python benchmarks/bench_twin.py [--distance 10000] [--repeats 3] [--contact nonlinear|linear]
                                    [--save out.json] [--compare old.json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time

import mujoco
import numpy as np
from mujoco import rollout

from cabsim.scenario import Scenario
from cabsim.track import IrregularitySpec, SpeedSpec, Straight, build_inputs
from cabsim.track.adhesion import CONTACT_MODELS, DEFAULT_CONTACT_MODEL, ContactSpec
from cabsim.vehicle import Twin, creep


def source_model(twin: Twin) -> mujoco.MjModel:
    """The twin's model file compiled by MuJoCo alone (spring-dampers as MuJoCo tendons, nothing folded)."""
    return mujoco.MjModel.from_xml_path(twin.path)


def bare_rollout(nstep: int, m: mujoco.MjModel, chunk: int = 20_000) -> tuple[float, float]:
    """Return (wall, CPU) seconds of rolling model ``m`` out bare for ``nstep`` steps from its home state."""
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, x, spec)
    u = np.zeros((1, chunk, m.nu))
    mujoco.set_mjcb_passive(None)  # bare: no creep forces, no wheel outputs
    mujoco.set_mjcb_sensor(None)
    try:
        t0, c0 = time.perf_counter(), time.process_time()
        done = 0
        while done < nstep:
            k = min(chunk, nstep - done)
            state, _ = rollout.rollout(m, d, x[None], u[:, :k])
            x = state[0, -1].copy()
            done += k
        return time.perf_counter() - t0, time.process_time() - c0
    finally:
        creep.install()


def bare_rollout_like_run(twin: Twin, inputs, m: mujoco.MjModel,
                          chunk_seconds: float = 10.0) -> tuple[float, float]:
    """Return (wall, CPU) seconds of rolling model ``m`` out from the run's start state with its controls.

    ``m``: :func:`source_model` or the twin's own model (same state and control layout); no callbacks.
    The chunks of :meth:`Twin.run_inputs` (same length, same control vectors, same buffers), only the
    ``mujoco.rollout`` calls timed.
    """
    drive = twin.drive(inputs)
    start = twin.initial_data(drive)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x = np.empty(mujoco.mj_stateSize(twin.model, spec))
    mujoco.mj_getState(twin.model, start, x, spec)
    if x.size != mujoco.mj_stateSize(m, spec):
        raise ValueError("bare model: its state layout differs from the twin's")
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, x, spec)
    d.qacc_warmstart[:] = start.qacc_warmstart
    n, ns = drive.ctrl.shape[0], drive.substeps
    per_chunk = max(1, round(chunk_seconds / (ns * twin.dt)))
    steps = per_chunk * ns
    ubuf, sbuf, ybuf = (np.zeros((1, steps, w)) for w in (twin.ncontrol, x.size, m.nsensordata))
    warm = d.qacc_warmstart.copy()
    wall = cpu = 0.0
    mujoco.set_mjcb_passive(None)
    mujoco.set_mjcb_sensor(None)
    try:
        for a in range(0, n, per_chunk):
            b = min(a + per_chunk, n)
            k = (b - a) * ns
            drive.fine_ctrl(a, b, out=ubuf[0, :k])
            t0, c0 = time.perf_counter(), time.process_time()
            state, _ = rollout.rollout(
                [m], [d], x[None, :], ubuf[:, :k], control_spec=twin.control_spec, nstep=k,
                initial_warmstart=warm[None, :], state=sbuf[:, :k], sensordata=ybuf[:, :k], skip_checks=True,
            )  # fmt: skip
            wall += time.perf_counter() - t0
            cpu += time.process_time() - c0
            x = state[0, -1].copy()
            warm = d.qacc_warmstart.copy()
        return wall, cpu
    finally:
        creep.install()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--distance", type=float, default=10_000.0, help="[m]")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--save", help="write the figures to this JSON file")
    ap.add_argument("--compare", help="print ratios against a JSON file of an earlier --save")
    ap.add_argument("--contact", choices=CONTACT_MODELS, default=DEFAULT_CONTACT_MODEL,
                    help="wheel-rail contact model of the twin")
    args = ap.parse_args()
    twin = Twin.load()
    sc = Scenario(
        name="bench_twin",
        route=(Straight(args.distance + 100.0),),
        speed=SpeedSpec(speed=160 / 3.6),
        irregularity=IrregularitySpec(source="spectrum", standard="fra", grade=6),
        distance=args.distance,
        seed=1,
        contact=ContactSpec(model=args.contact),
    )
    t0 = time.perf_counter()
    inputs = build_inputs(sc, twin.axle_positions)
    t_inputs = time.perf_counter() - t0
    sim_time = len(inputs.time) * 0.001
    nstep = round(sim_time / twin.dt)
    source = source_model(twin)
    twin.run_inputs(inputs, chunk_seconds=10.0)  # warm-up (compiles the callback on first use)
    bare_rollout(20_000, source)
    whole, parts, cpu_whole, bare, cpu_bare, home, folded = [], [], [], [], [], [], []
    for _ in range(args.repeats):
        c0 = time.process_time()
        r = twin.run_inputs(inputs, progress=False)
        cpu_whole.append(time.process_time() - c0)
        whole.append(r.info["wall_time_s"])
        parts.append(r.info["timings_s"])
        wall, cpu = bare_rollout_like_run(twin, inputs, source)
        bare.append(wall)
        cpu_bare.append(cpu)
        home.append(bare_rollout(nstep, source)[0])
        folded.append(bare_rollout_like_run(twin, inputs, twin.model)[0])
    med = statistics.median
    res = {
        "distance_m": args.distance,
        "sim_time_s": sim_time,
        "model_steps": nstep,
        "track_inputs_s": t_inputs,
        "whole_run_s": med(whole),
        "whole_run_spread_s": max(whole) - min(whole),
        "bare_s": med(bare),  # from the run's start state with its controls (module docstring)
        "bare_spread_s": max(bare) - min(bare),
        "bare_home_s": med(home),  # from the home state, no controls
        "bare_folded_s": med(folded),  # the twin's own model, without its callback (no spring-dampers)
        "parts_s": {k: med(p[k] for p in parts) for k in parts[0]},
        "cpu_whole_run_s": med(cpu_whole),
        "cpu_bare_s": med(cpu_bare),
        "backend": r.info["backend"],
        "load_average": os.getloadavg()[0],
    }
    res["real_time_factor_whole"] = sim_time / res["whole_run_s"]
    res["real_time_factor_bare"] = sim_time / res["bare_s"]
    res["ratio_whole_over_bare"] = res["whole_run_s"] / res["bare_s"]
    res["ratio_whole_over_bare_home"] = res["whole_run_s"] / res["bare_home_s"]
    res["us_per_model_step_bare"] = 1e6 * res["bare_s"] / nstep
    res["us_per_model_step_bare_folded"] = 1e6 * res["bare_folded_s"] / nstep
    res["us_per_step_whole"] = 1e6 * res["whole_run_s"] / nstep
    res["cpu_ratio_whole_over_bare"] = res["cpu_whole_run_s"] / res["cpu_bare_s"]
    # each repeat's whole run over the bare stepping right after it (the machine's speed drifts less
    # between the two than over the whole benchmark)
    res["ratio_per_repeat"] = [w / b for w, b in zip(whole, bare, strict=True)]
    res["ratio_per_repeat_median"] = med(res["ratio_per_repeat"])
    res["whole_run_best_s"] = min(whole)
    res["bare_best_s"] = min(bare)
    res["real_time_factor_whole_best"] = sim_time / res["whole_run_best_s"]
    res["ratio_best_whole_over_best_bare"] = res["whole_run_best_s"] / res["bare_best_s"]
    print(
        f"EP09 twin ({args.contact} contact), {args.distance / 1000:g} km at 160 km/h, FRA class 6, "
        f"{nstep} steps of {twin.dt * 1e3} ms (load average {res['load_average']:.2f})"
    )
    print(f"  track inputs (not in the ratio)  : {t_inputs:8.2f} s")
    print(
        f"  whole twin run (median of {args.repeats})   : {res['whole_run_s']:8.2f} s  "
        f"(spread {res['whole_run_spread_s']:.2f})  real-time factor {res['real_time_factor_whole']:.1f}x"
    )
    print(
        f"  bare stepping (median)           : {res['bare_s']:8.2f} s  "
        f"(spread {res['bare_spread_s']:.2f})  real-time factor {res['real_time_factor_bare']:.1f}x"
    )
    print(f"  ratio whole / bare               : {res['ratio_whole_over_bare']:8.2f}  (floor <= 2)")
    print(f"  per repeat (whole, then bare)    : {', '.join(f'{x:.2f}' for x in res['ratio_per_repeat'])}  "
          f"median {res['ratio_per_repeat_median']:.2f}")
    print(
        f"  bare from the home state         : {res['bare_home_s']:8.2f} s (median)  "
        f"ratio whole / it {res['ratio_whole_over_bare_home']:.2f}"
    )
    print(
        f"  twin's model without callback    : {res['bare_folded_s']:8.2f} s (median), "
        f"{res['us_per_model_step_bare_folded']:.2f} us/step (MuJoCo's share; bare: "
        f"{res['us_per_model_step_bare']:.2f}, whole run: {res['us_per_step_whole']:.2f})"
    )
    print(
        f"  fastest repeat                   : whole {res['whole_run_best_s']:.2f} s "
        f"({res['real_time_factor_whole_best']:.1f}x), bare {res['bare_best_s']:.2f} s, "
        f"ratio {res['ratio_best_whole_over_best_bare']:.2f}"
    )
    print(
        f"  process CPU time (median)        : whole {res['cpu_whole_run_s']:.2f} s "
        f"({sim_time / res['cpu_whole_run_s']:.1f}x), bare {res['cpu_bare_s']:.2f} s, "
        f"ratio {res['cpu_ratio_whole_over_bare']:.2f}"
    )
    print(
        "  where the whole run's time goes  : "
        + ", ".join(f"{k} {v:.2f} s" for k, v in res["parts_s"].items())
    )
    if args.save:
        with open(args.save, "w") as fh:
            json.dump(res, fh, indent=2)
    if args.compare:
        with open(args.compare) as fh:
            old = json.load(fh)
        for key in ("whole_run_s", "bare_s", "ratio_whole_over_bare"):
            if key not in old:
                continue
            print(f"  {key}: {res[key]:.3f} vs {old[key]:.3f}  (x{res[key] / old[key]:.2f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
