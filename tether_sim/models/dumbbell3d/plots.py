"""Figures of a dumbbell3d run, laid out like Abel 2006 figs. 4.1-4.6: length, tension and
angles vs orbits.

Nondimensional panels (length / L, tension / (m n^2 L)) are what the thesis plots; the
dimensional panels beside them carry SI units so nobody has to convert.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from tether_sim.analysis.plots import command_points  # noqa: E402
from tether_sim.analysis.run_data import RunData  # noqa: E402

__all__ = ["write_dumbbell3d_figures"]


def _scales(data: RunData, scenario):
    """(reference length m, tension scale m n^2 L in N) of the run, or Nones."""
    if scenario is None:
        return None, None
    model = scenario.build_model()
    ref = scenario.controller_params.get("reference_length_m") or float(data.length_m[0, 0])
    n = 2 * np.pi / model.orbit_period_s
    return ref, model.params.subsatellite_mass_kg * n * n * ref


def write_dumbbell3d_figures(data: RunData, out: Path, scenario, period, title: str) -> list[Path]:
    """Abel 2006 figs. 4.1-4.6 layout (overview) and dimensional time histories."""
    ref, t_scale = _scales(data, scenario)
    x = data.time_s / period if period else data.time_s
    xlabel = "orbits" if period else "time (s)"
    theta = np.degrees(data.coordinate("theta"))
    phi = np.degrees(data.coordinate("phi"))
    r = data.coordinate("r")
    tension = data.tension_N[:, 0]
    paths = []

    # Abel fig. 4.1 layout: nondimensional length, tension and in-plane angle together,
    # out-of-plane angle and thrust below, and the in-plane/out-of-plane phase plot
    fig, axes = plt.subplots(2, 2, figsize=(12, 8))
    ax = axes[0, 0]
    if ref:
        ax.plot(x, r / ref, label="length r/L")
        ax.plot(x, tension / t_scale, label="tension T/(m n² L)")
        ax.plot(x, np.radians(theta), label="in-plane θ (rad)")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("nondimensional")
    ax.legend()
    ax.grid(True, alpha=0.3)
    ax.set_title("length, tension, in-plane angle")
    ax = axes[0, 1]
    ax.plot(x, np.radians(phi), label="out-of-plane φ (rad)")
    if data.command_values.size and "thrust_out_of_plane_N" in data.command_channels:
        cx, matched = command_points(data, x)
        thrust = data.channel("thrust_out_of_plane_N")[matched]
        if ref:
            ax.plot(cx, thrust / t_scale, label="thrust F/(m n² L)")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("nondimensional")
    ax.legend()
    ax.grid(True, alpha=0.3)
    ax.set_title("out-of-plane angle and thrust")
    ax = axes[1, 0]
    ax.plot(theta, phi)
    ax.set_xlabel("in-plane θ (deg)")
    ax.set_ylabel("out-of-plane φ (deg)")
    ax.grid(True, alpha=0.3)
    ax.set_title("in-plane vs out-of-plane")
    ax = axes[1, 1]
    ax.plot(theta, np.degrees(data.rate("theta")) * (period / (2 * np.pi) if period else 1.0))
    ax.set_xlabel("in-plane θ (deg)")
    ax.set_ylabel("θ' = dθ/d(nt) (deg)" if period else "dθ/dt (deg/s)")
    ax.grid(True, alpha=0.3)
    ax.set_title("in-plane phase plane")
    fig.suptitle(title or "run overview")
    fig.tight_layout()
    paths.append(out / "overview.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

    # dimensional time histories
    fig, axes = plt.subplots(4, 1, figsize=(10, 11), sharex=True)
    axes[0].plot(x, r / 1e3)
    axes[0].set_ylabel("separation r (km)")
    axes[1].plot(x, tension)
    axes[1].set_ylabel("tension (N)")
    axes[2].plot(x, theta, label="in-plane θ")
    axes[2].plot(x, phi, label="out-of-plane φ")
    axes[2].set_ylabel("angle (deg)")
    axes[2].legend()
    if data.command_values.size:
        for i, name in enumerate(data.command_channels):
            if name != "tension_N":
                cx, matched = command_points(data, x)
                axes[3].plot(cx, data.command_values[matched, i], label=name)
        axes[3].legend()
    axes[3].set_ylabel("command (SI)")
    axes[3].set_xlabel(xlabel)
    for a in axes:
        a.grid(True, alpha=0.3)
    fig.suptitle(title or "time histories")
    fig.tight_layout()
    paths.append(out / "time_histories.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths
