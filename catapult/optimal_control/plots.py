"""Figures of an optimised launch: thrust, acceleration, speed, gaps and pitch against time and position.

Built without pyplot (no global state, headless). The constraints are drawn in: the motor's force limit, the
target speed, the peak acceleration found and the UAV's limit, the gap bounds; the braking phase of the cart
alone is shaded after the release. :func:`save_figure` writes PNG (150 dpi) and SVG, atomically.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from catapult.contract.model import STANDARD_GRAVITY_MPS2
from catapult.optimal_control.result import OptimalLaunch
from catapult.optimal_control.sweep import SweepResult
from catapult.simulate.events import CONTAINER_NAMES
from catapult.simulate.plots import save_figure

__all__ = ["compare_figure", "launch_figure", "save_figure", "save_launch_figures", "sweep_figure"]

_GAP_STYLE = (("tab:blue", "-"), ("tab:cyan", "--"), ("tab:red", "-"), ("tab:orange", "--"))
_LIMIT = {"color": "black", "linestyle": ":", "linewidth": 1.2}


def _series(result: OptimalLaunch, axis: str) -> dict[str, np.ndarray]:
    """Powered and braking samples joined; ``x`` is time [s] or position [m]."""
    p, b = result.profile, result.braking
    keys = ("t_s", "position_m", "speed_mps", "accel_mps2", "pitch_rad")
    data = {k: getattr(p, k) for k in keys}
    data["gaps_m"] = p.gaps_m
    data["force_N"] = p.thrust_N
    if b is not None:
        for k in keys:
            data[k] = np.concatenate([data[k], getattr(b, k)])
        data["gaps_m"] = np.vstack([data["gaps_m"], b.gaps_m])
        data["force_N"] = np.concatenate([data["force_N"], -b.brake_force_N])
    data["x"] = data["t_s"] if axis == "time" else data["position_m"]
    data["release_x"] = np.array(p.t_s[-1] if axis == "time" else p.position_m[-1])
    data["n_powered"] = np.array(p.t_s.size)
    return data


def _shade_braking(ax: Axes, data: dict[str, np.ndarray]) -> None:
    if data["x"].size > int(data["n_powered"]):
        ax.axvspan(float(data["release_x"]), float(data["x"][-1]), color="0.92", zorder=0)
    ax.axvline(float(data["release_x"]), color="tab:green", linestyle="--", linewidth=1.0)


def launch_figure(result: OptimalLaunch, axis: str = "time") -> Figure:
    """Thrust, acceleration, speed, gaps and pitch of ``result`` against time or position.

    Parameters
    ----------
    result : OptimalLaunch
        The optimised launch.
    axis : str
        ``"time"`` [s] or ``"position"`` (distance along the rails [m]).
    """
    if axis not in ("time", "position"):
        raise ValueError(f"axis = {axis!r}: expected 'time' or 'position'")
    data = _series(result, axis)
    problem, lim = result.problem, result.problem.limits()
    g = STANDARD_GRAVITY_MPS2
    fig = Figure(figsize=(8.5, 11.0), layout="constrained")
    axes = list(fig.subplots(5, 1, sharex=True))
    x, n = data["x"], int(data["n_powered"])
    xp, xb = x[:n], x[n - 1:] if x.size > n else x[:0]

    ax = axes[0]
    ax.plot(xp, data["force_N"][:n], color="tab:blue", label="motor thrust F")
    if xb.size:
        ax.step(xb, np.concatenate([data["force_N"][n:n + 1], data["force_N"][n:]]), where="post",
                color="tab:purple", label="braking force (-B)")
    speed = np.maximum(data["speed_mps"][:n], 1e-9)
    limit = np.minimum(lim.max_power_W / speed, lim.max_force_N)  # F <= F_max and F v <= P_max
    top = max(float(np.max(np.abs(data["force_N"]))), 1.0)
    shown = 3.0 * top  # limits further away than that would squash the profile: named "off scale" instead
    visible = limit <= shown
    off = "" if visible.any() else " (off scale)"
    ax.plot(xp[visible], limit[visible], label=f"F_max {lim.max_force_N:g} N, P_max / v ({lim.max_power_W:g} W){off}",
            **_LIMIT)
    ax.set_ylim(min(-0.1 * top, 1.15 * float(np.min(data["force_N"]))),
                1.2 * max(top, float(np.max(limit[visible], initial=0.0))))
    ax.set_ylabel("force [N]")

    ax = axes[1]
    ax.plot(xp, data["accel_mps2"][:n] / g, color="tab:blue", label="along-track acceleration")
    ax.plot(xp, result.profile.uav_accel_mps2 / g, color="tab:orange", linestyle="--", label="UAV along x_c")
    if xb.size:
        ax.plot(xb, data["accel_mps2"][n - 1:] / g, color="tab:purple", linewidth=0.8, label="cart alone")
    ax.axhline(result.peak_accel_mps2 / g, color="tab:green", linestyle="-.", linewidth=1.0,
               label=f"peak {result.peak_accel_mps2 / g:.3f} g")
    ax.axhline(lim.max_uav_accel_mps2 / STANDARD_GRAVITY_MPS2,
               label=f"UAV limit {problem.config.uav.max_longitudinal_accel_g:g} g", **_LIMIT)
    ax.set_ylabel("acceleration [g]")

    ax = axes[2]
    ax.plot(x, data["speed_mps"], color="tab:blue", label="speed along the rails")
    ax.axhline(lim.target_speed_mps, color="tab:green", linestyle="-.", linewidth=1.0,
               label=f"target {lim.target_speed_mps:g} m/s")
    ax.set_ylabel("speed [m/s]")

    ax = axes[3]
    for i, (name, (color, style)) in enumerate(zip(CONTAINER_NAMES, _GAP_STYLE, strict=True)):
        ax.plot(x, 1e3 * data["gaps_m"][:, i], color=color, linestyle=style, label=name)
    ax.axhline(1e3 * lim.min_gap_m, label=f"gap bounds {1e3 * lim.min_gap_m:g}, {1e3 * lim.max_gap_m:g} mm",
               **_LIMIT)
    ax.axhline(1e3 * lim.max_gap_m, **_LIMIT)
    ax.set_ylabel("gap [mm]")

    ax = axes[4]
    ax.plot(x, np.degrees(data["pitch_rad"]), color="tab:blue", label="cart pitch (to the rails)")
    ax.set_ylabel("pitch [deg]")
    ax.set_xlabel("time [s]" if axis == "time" else "distance along the rails [m]")

    if axis == "position":
        for ax in axes:
            ax.axvline(lim.powered_length_m, color="0.4", linestyle="-", linewidth=0.8)
            if problem.braking:
                ax.axvline(lim.powered_length_m + lim.braking_length_m, color="0.4", linestyle="-", linewidth=0.8)
    for ax in axes:
        _shade_braking(ax, data)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7.5, ncol=2, framealpha=0.85)
    title = (f"Optimised launch: {', '.join(f'{o.value} x {w:g}' for o, w in problem.objective.items())}\n"
             f"{result.transcription}; {result.status}; release {result.release_speed_mps:.2f} m/s at "
             f"{result.release_position_m:.2f} m, {result.release_time_s:.3f} s (shaded: braking)")
    fig.suptitle(title, fontsize=10)
    return fig


def sweep_figure(result: SweepResult, max_accel_g: float | None = None) -> Figure:
    """Peak acceleration [g] against target speed, one line per powered length.

    Parameters
    ----------
    result : SweepResult
        The sweep.
    max_accel_g : float, optional
        The UAV's limit [g], drawn in when given.
    """
    fig = Figure(figsize=(7.5, 4.8), layout="constrained")
    ax = fig.subplots()
    speeds = np.array(result.target_speeds)
    for length in result.powered_lengths:
        ax.plot(speeds, result.peak_g(length), marker="o", label=f"powered length {length:g} m")
    if max_accel_g is not None:
        ax.axhline(max_accel_g, label=f"UAV limit {max_accel_g:g} g", **_LIMIT)
    ax.set_xlabel("target release speed [m/s]")
    ax.set_ylabel("peak along-track acceleration [g]")
    ax.set_title(f"Trade-off: minimal peak acceleration\n{result.transcription}; missing points: unreachable or "
                 "failed", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def compare_figure(results: Mapping[str, OptimalLaunch]) -> Figure:
    """Thrust and acceleration against time of several optimised launches (for example one per objective).

    Parameters
    ----------
    results : mapping of str to OptimalLaunch
        Label and launch.
    """
    fig = Figure(figsize=(8.0, 6.5), layout="constrained")
    ax_f, ax_a = fig.subplots(2, 1, sharex=True)
    for name, result in results.items():
        p = result.profile
        ax_f.plot(p.t_s, p.thrust_N, label=name)
        ax_a.plot(p.t_s, p.accel_mps2 / STANDARD_GRAVITY_MPS2, label=name)
    ax_f.set_ylabel("motor thrust [N]")
    ax_a.set_ylabel("along-track acceleration [g]")
    ax_a.set_xlabel("time [s]")
    for ax in (ax_f, ax_a):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Optimised thrust profiles compared", fontsize=10)
    return fig


def save_launch_figures(result: OptimalLaunch, out_dir: str | os.PathLike[str]) -> list[Path]:
    """``launch_time`` and ``launch_position`` figures (PNG and SVG) into ``out_dir``.

    Parameters
    ----------
    result : OptimalLaunch
        The optimised launch.
    out_dir : str or path
        The folder.
    """
    out = Path(out_dir)
    written: list[Path] = []
    for axis in ("time", "position"):
        written += save_figure(launch_figure(result, axis), out / f"launch_{axis}")
    return written

