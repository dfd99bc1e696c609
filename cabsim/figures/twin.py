"""Validation figures of the twin (run: ``python -m cabsim.figures.twin``; PNGs in docs/figures/).

- ``twin_frf.png``: rail vertical → seat vertical specific force, MuJoCo twin (linearization of the
  compiled model) vs the independent numpy model :mod:`cabsim.vehicle.linear_vertical`, in phase and
  with the axle delays at 160 km/h, and the relative magnitude error.
- ``twin_hunting.png``: least damping ratio of the wheelset/bogie lateral modes vs speed (conicity
  0.15 and 0.30) with the linear critical speeds of :func:`cabsim.vehicle.modes.critical_speed`.
- ``twin_clothoid.png``: seat lateral specific force and a wheel load through a route clothoid
  (``cabsim.track``), with and without the rails' rounding of the cant-ramp kinks.
- ``twin_curve.png``: seat lateral specific force and carbody roll entering a canted curve at the
  balance speed and at 160 km/h, against the quasi-static values.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from cabsim.constants import GRAVITY
from cabsim.paths import ROOT
from cabsim.vehicle import Twin, frequency_response, linear_vertical, synthetic_inputs
from cabsim.vehicle.modes import critical_speed, lateral_min_damping

OUT = ROOT / "docs" / "figures"


def frf_figure(twin: Twin) -> float:
    """Plot the FRF comparison; return the max relative magnitude error (in phase, 0.5-20 Hz)."""
    v = 160 / 3.6
    f = np.geomspace(0.5, 20, 120)
    ht = frequency_response.seat_vertical_response(twin, f, speed=v)
    hl = linear_vertical.seat_vertical_response(f)
    htd = frequency_response.seat_vertical_response(twin, f, speed=v, delays=True)
    hld = linear_vertical.seat_vertical_response(f, speed=v)
    err = np.abs(ht) / np.abs(hl) - 1
    err_same_step = np.abs(ht / linear_vertical.seat_vertical_response(f, step=twin.dt) - 1)
    h_cont = frequency_response.seat_vertical_response(twin, f, speed=v, continuous=True)
    err_cont = np.abs(h_cont / linear_vertical.seat_vertical_response(f, contact="low_frequency") - 1)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    a1.loglog(f, np.abs(hl), "k-", label="linear model, axles in phase")
    a1.loglog(f, np.abs(ht), "C0--", label="MuJoCo twin, axles in phase")
    a1.loglog(f, np.abs(hld), "k:", label="linear model, axle delays at 160 km/h")
    a1.loglog(f, np.abs(htd), "C1--", label="MuJoCo twin, axle delays at 160 km/h")
    a1.set_ylabel("|f_z / z_rail| [(m/s²)/m]")
    a1.legend(fontsize=8)
    a1.grid(True, which="both", alpha=0.3)
    a2.semilogx(f, 100 * err, "C0", label="stepped twin (0.5 ms) vs continuous model: integrator error")
    a2.semilogx(f, 100 * 1e6 * err_same_step, "C2:", label="stepped twin vs model stepped alike, × 1e6")
    a2.semilogx(f, 100 * 1e6 * err_cont, "C3--", lw=0.8,
                label="continuous twin vs model (contact low-frequency form), × 1e6")
    a2.legend(fontsize=7)
    a2.axhline(3, color="r", lw=0.8)
    a2.axhline(-3, color="r", lw=0.8)
    a2.set_ylabel("magnitude error [%]")
    a2.set_xlabel("frequency [Hz]")
    a2.grid(True, which="both", alpha=0.3)
    fig.suptitle("EP09: rail vertical → driver-seat vertical specific force")
    fig.tight_layout()
    fig.savefig(OUT / "twin_frf.png", dpi=110)
    plt.close(fig)
    return float(np.abs(err).max())


def hunting_figure(twin: Twin) -> None:
    """Least damping ratio of wheelset/bogie lateral modes vs speed, conicity 0.15 and 0.30."""
    import dataclasses

    from cabsim.vehicle.model_builder import build_xml

    v = np.arange(20.0, 170.01, 2.5)
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    for lam, c in ((0.15, "C0"), (0.30, "C1")):
        p = dataclasses.replace(twin.parameters, conicity=lam)
        tw = twin if lam == twin.parameters.conicity else Twin.from_xml(build_xml(p), p)
        z = [lateral_min_damping(tw, x) for x in v]
        vc = critical_speed(tw, v_low=20.0, v_high=170.0, tol=0.25)
        ax.plot(v * 3.6, z, "-", color=c, label=f"conicity {lam}: critical {vc * 3.6:.0f} km/h")
        if np.isfinite(vc):
            ax.axvline(vc * 3.6, color=c, ls=":", lw=0.8)
    ax.axhline(0, color="k", lw=0.8)
    ax.axvline(1.1 * 160, color="r", lw=0.8, label="1.1 × 160 km/h")
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("least damping ratio, wheelset/bogie lateral")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(OUT / "twin_hunting.png", dpi=110)
    plt.close(fig)


def clothoid_figure(twin: Twin) -> None:
    """Seat lateral specific force and wheel loads through a route clothoid (cabsim.track), 160 km/h."""
    from cabsim import track
    from cabsim.scenario import Scenario
    from cabsim.vehicle import drive as twin_module

    sc = Scenario(
        name="clothoid",
        route=(track.Straight(50.0), track.Transition(100.0), track.Arc(150.0, radius=1000.0, cant=0.15)),
        speed=track.SpeedSpec(speed=160 / 3.6),
        irregularity=track.IrregularitySpec(source="none"),
        distance=280.0,
    )
    r = twin.run(sc)
    saved = twin_module.RAIL_BENDING_LENGTH
    twin_module.RAIL_BENDING_LENGTH = 0.05
    try:
        r_sharp = twin.run(sc)
    finally:
        twin_module.RAIL_BENDING_LENGTH = saved
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    a1.plot(r.distance, r.seat_specific_force[:, 1], "C0", label="seat f_y")
    a1.set_ylabel("seat lateral specific force [m/s²]")
    a1.legend(fontsize=8)
    a1.grid(alpha=0.3)
    a2.plot(r_sharp.distance, r_sharp.wheel_q[:, 0] / 1e3, "0.7", lw=0.8, label="Q axle 1 left, sharp ramp")
    a2.plot(r.distance, r.wheel_q[:, 0] / 1e3, "C1", label=f"Q axle 1 left, rails rounded over {saved} m")
    a2.set_ylabel("wheel load [kN]")
    a2.set_xlabel("carbody position along the route [m] (ramp 50-150 m, R 1000 m, 150 mm)")
    a2.legend(fontsize=8)
    a2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(OUT / "twin_clothoid.png", dpi=110)
    plt.close(fig)


def curve_figure(twin: Twin) -> None:
    """Seat lateral specific force entering a canted curve (R = 1000 m, h = 150 mm)."""
    radius, cant = 1000.0, 0.15
    phi = -np.arcsin(cant / 1.5)

    def ramp(s):
        x = np.clip((s - 100.0) / 150.0, 0, 1)
        return x * x * (3 - 2 * x)

    fig, ax = plt.subplots(figsize=(7, 3.8))
    for v, c in ((np.sqrt(GRAVITY * radius * np.tan(-phi)), "C0"), (160 / 3.6, "C1")):
        inp = synthetic_inputs(
            duration=14,
            dt=0.001,
            speed=v,
            axle_positions=twin.axle_positions,
            curvature=lambda s: ramp(s) / radius,
            cant_angle=lambda s: ramp(s) * phi,
        )
        r = twin.run_inputs(inp)
        ax.plot(r.time, r.seat_specific_force[:, 1], c, label=f"seat f_y at {v * 3.6:.0f} km/h")
        ax.axhline(
            v**2 / radius * np.cos(phi) + GRAVITY * np.sin(phi),
            color=c,
            ls=":",
            lw=1,
            label="track-frame v²/R cos φ − g sin|φ|",
        )
    ax.set_xlabel("time [s]")
    ax.set_ylabel("lateral specific force [m/s²]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(OUT / "twin_curve.png", dpi=110)
    plt.close(fig)


def main() -> None:
    """Write the four figures."""
    OUT.mkdir(parents=True, exist_ok=True)
    twin = Twin.load()
    print(f"FRF max |error| (in phase, 0.5-20 Hz): {100 * frf_figure(twin):.2f} %")
    hunting_figure(twin)
    curve_figure(twin)
    clothoid_figure(twin)


if __name__ == "__main__":
    main()
