"""Braking on leaves: the wheels slide, the seat's deceleration drops (``python -m cabsim.figures.traction``).

``twin_braking_low_adhesion.png`` in docs/figures/: the shipped scenario ``braking_low_adhesion`` over
distance: the seat's longitudinal specific force f_x [m/s²] against the profile's dv/dt and μ g, the
longitudinal creep force of all wheels ΣF_x against the friction bound μ ΣQ [kN], each wheelset's slip
[%] with the slip control's band, and the vehicle's deviation from the speed profile [m].
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from cabsim.constants import GRAVITY
from cabsim.paths import ROOT, SCENARIOS_DIR
from cabsim.scenario import Scenario
from cabsim.vehicle import Twin
from cabsim.vehicle.parameters import EP09

OUT = ROOT / "docs" / "figures"


def braking_figure(twin: Twin) -> dict[str, float]:
    """Plot the figure; return its key figures (slip, ΣF_x / μ ΣQ on the leaves, largest deviation)."""
    sc = Scenario.from_file(SCENARIOS_DIR / "braking_low_adhesion.toml")
    r = twin.run(sc)
    s = r.distance
    mu = r.wheel_friction.min(axis=1)
    q = r.wheel_q.sum(axis=1)
    fx = r.wheel_fx.sum(axis=1)
    fig, ax = plt.subplots(4, 1, figsize=(9, 9.5), sharex=True)
    ax[0].plot(s, r.seat_specific_force[:, 0], lw=0.6, label="seat $f_x$")
    ax[0].plot(s, np.gradient(r.speed, r.time), "k--", lw=1, label="speed profile dv/dt")
    ax[0].plot(s, -mu * GRAVITY, ":", color="tab:red", label=r"$-\mu g$")
    ax[0].set_ylabel("[m/s²]")
    ax[0].set_ylim(-2.5, 0.5)  # (dry rail: −μ g = −3.4 m/s², off the scale)
    ax[0].legend(loc="lower left", fontsize=8)
    ax[1].plot(s, -fx / 1e3, lw=0.8, label=r"$-\Sigma F_x$ (rails on wheels)")
    ax[1].plot(s, mu * q / 1e3, ":", color="tab:red", label=r"$\mu\,\Sigma Q$")
    ax[1].plot(s, -r.wheelset_drive_force.sum(axis=1) / 1e3, "--", lw=0.8, label="drive, all axles")
    ax[1].set_ylabel("[kN]")
    ax[1].set_ylim(-10.0, 180.0)  # (dry rail: μ ΣQ ≈ 290 kN, off the scale)
    ax[1].legend(loc="upper left", fontsize=8)
    for i in range(4):
        ax[2].plot(s, 100 * r.wheelset_slip[:, i], lw=0.7, label=f"wheelset {i + 1}")
    for level in (EP09.slip_control_start, EP09.slip_control_end):
        ax[2].axhline(100 * level, color="grey", lw=0.6, ls=":")
    ax[2].set_ylabel("slip [%]")
    ax[2].legend(loc="upper left", fontsize=8, ncol=4)
    ax[3].plot(s, r.longitudinal_deviation, lw=0.8)
    ax[3].set_ylabel("ahead of profile [m]")
    ax[3].set_xlabel("distance [m]")
    for a in ax:
        a.grid(alpha=0.3)
        a.axvspan(560.0, 660.0, color="tab:green", alpha=0.08)
    ax[0].set_title("braking_low_adhesion: 120 → 40 km/h at 0.9 m/s², leaves (μ = 0.06) at 560-660 m")
    fig.tight_layout()
    OUT.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT / "twin_braking_low_adhesion.png", dpi=110)
    plt.close(fig)
    leaves = np.all([(s + a >= 575.0) & (s + a < 660.0) for a in twin.axle_positions], axis=0)
    return {
        "slip_on_leaves": float(r.wheelset_slip[leaves].mean()),
        "creep_over_bound_on_leaves": float((-fx[leaves] / (mu[leaves] * q[leaves])).mean()),
        "max_deviation_m": float(r.longitudinal_deviation.max()),
        "seat_fx_on_leaves": float(r.seat_specific_force[leaves, 0].mean()),
    }


if __name__ == "__main__":
    print(braking_figure(Twin.load()))
