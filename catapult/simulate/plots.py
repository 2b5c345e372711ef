"""Figures of a launch: the paper's Figs. 5 and 6 (heights and velocities around take-off), gaps, pitch, and
the hook's force while the UAV is attached.

Every figure is a :class:`matplotlib.figure.Figure` built without pyplot (no global state, headless), with
titles wrapped to the figure's width, axes in SI units (angles in degrees, the user's edge), legends and
the events of the run marked by vertical lines, named in a legend below the axes so that no label covers a
curve. :func:`save_figures` writes each as PNG and SVG, atomically.
"""

from __future__ import annotations

import io
import math
import os
import textwrap
from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from catapult.contract.atomic import write_bytes_atomic
from catapult.simulate.events import CONTAINER_NAMES, EventKind
from catapult.simulate.result import LaunchResult, TimeSeries
from catapult.simulate.vibration import GapSpectrum, RippleResponse

__all__ = [
    "FIGURES",
    "gaps_figure",
    "heights_figure",
    "hook_figure",
    "pitch_figure",
    "ripple_figure",
    "save_figure",
    "save_figures",
    "spectrum_figure",
    "velocities_figure",
]

_CART, _UAV = "tab:blue", "tab:orange"
_EVENT_STYLE = {
    EventKind.RELEASE: ("tab:green", "release"),
    EventKind.POWERED_END: ("tab:gray", "end of powered section"),
    EventKind.CART_STOPPED: ("tab:purple", "cart stops"),
    EventKind.RAIL_CONTACT: ("tab:red", "rail contact"),
    EventKind.OVERRUN: ("tab:red", "overrun"),
    EventKind.UAV_GROUND: ("tab:brown", "UAV down"),
    EventKind.TIME_LIMIT: ("black", "time limit"),
}


def _figure(rows: int = 1) -> tuple[Figure, list[Axes]]:
    fig = Figure(figsize=(8.0, 3.2 + 2.4 * rows), layout="constrained")
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    for ax in axes:
        ax.grid(True, alpha=0.3)
    return fig, list(axes)


def _mark_events(result: LaunchResult, axes: list[Axes]) -> None:
    """Vertical lines at the events, named with their times in a legend below the axes (never over a curve)."""
    events: list[tuple[float, EventKind]] = []
    for event in result.events:
        if not any(kind is event.kind and abs(t - event.time_s) < 1e-6 for t, kind in events):
            events.append((event.time_s, event.kind))
    handles = []
    for time_s, kind in events:
        color, text = _EVENT_STYLE[kind]
        if kind is EventKind.RAIL_CONTACT and result.contact is not None:
            text += " (" + ", ".join(CONTAINER_NAMES[i] for i in result.contact.containers) + ")"
        for i, ax in enumerate(axes):
            line = ax.axvline(time_s, color=color, linestyle="--", linewidth=1.0,
                              label=f"{text}, t = {time_s:.3f} s" if i == 0 else None)
            if i == 0:
                handles.append(line)
    if handles:
        axes[0].figure.legend(handles=handles, loc="outside lower center", ncols=min(3, len(handles)), fontsize=8,
                              frameon=False, title="events", title_fontsize=8)


def _wrapped(text: str, width: int = 90) -> str:
    """``text`` broken into lines of at most ``width`` characters (titles must fit the figure's width)."""
    return textwrap.fill(text, width, break_on_hyphens=False)


def _cart_series(result: LaunchResult) -> list[TimeSeries]:
    return [s for s in (result.attached, result.cart) if s is not None]


def _title(fig: Figure, title: str, result: LaunchResult) -> None:
    fig.suptitle(title + "\n" + _wrapped(f"{result.profile}, release: {result.config.launch.release.value}, "
                                          f"integrator {result.options.integrator.value}"), fontsize=11)


def heights_figure(result: LaunchResult) -> Figure:
    """Fig. 5 of the paper: height of the cart and of the UAV around take-off, against time.

    Parameters
    ----------
    result : LaunchResult
        A finished launch simulation.
    """
    fig, (top, detail) = _figure(2)
    for i, series in enumerate(_cart_series(result)):
        top.plot(series.t, series.height_m, color=_CART, label="cart (centre of mass)" if i == 0 else None)
        detail.plot(series.t, 1e3 * series.height_m, color=_CART)
    top.plot(result.attached.t, result.attached["uav_height_m"], color=_UAV, label="UAV (centre of mass)")
    if result.uav is not None:
        top.plot(result.uav.t, result.uav.height_m, color=_UAV)
    top.set_ylabel("height above the rail top [m]")
    top.legend(loc="center left")
    gain = result.summary["uav_height_gain_1s_m"]
    climb = "" if gain is None else f"; the UAV gains {gain:.3f} m in the first second after release"
    top.set_title(_wrapped(f"cart and UAV, attached until release, then two bodies{climb}"), fontsize=10)
    detail.set_ylabel("cart height [mm]")
    detail.set_title("cart only, enlarged", fontsize=10)
    detail.set_xlabel("time t [s]")
    _mark_events(result, [top, detail])
    _title(fig, "Height of the levitating cart and the UAV at take-off (paper Fig. 5)", result)
    return fig


def velocities_figure(result: LaunchResult) -> Figure:
    """Fig. 6 of the paper: velocity of the cart and of the UAV around take-off, against time.

    Parameters
    ----------
    result : LaunchResult
        A finished launch simulation.
    """
    fig, (speed, climb) = _figure(2)
    for i, series in enumerate(_cart_series(result)):
        speed.plot(series.t, series["speed_mps"], color=_CART, label="cart" if i == 0 else None)
        climb.plot(series.t, series["climb_rate_mps"], color=_CART)
    speed.plot(result.attached.t, result.attached["uav_speed_mps"], color=_UAV, linestyle=":",
               label="UAV (attached)")
    climb.plot(result.attached.t, result.attached["uav_climb_rate_mps"], color=_UAV, linestyle=":")
    if result.uav is not None:
        speed.plot(result.uav.t, result.uav["speed_mps"], color=_UAV, label="UAV (free flight)")
        climb.plot(result.uav.t, result.uav["climb_rate_mps"], color=_UAV)
    speed.set_ylabel("speed |v| [m/s]")
    speed.legend(loc="center left")
    climb.set_ylabel("vertical velocity, up [m/s]")
    climb.set_xlabel("time t [s]")
    _mark_events(result, [speed, climb])
    _title(fig, "Velocity of the levitating cart and the UAV at take-off (paper Fig. 6)", result)
    return fig


def gaps_figure(result: LaunchResult) -> Figure:
    """Levitation gap of each container over the cart's run (zero gap is rail contact).

    Parameters
    ----------
    result : LaunchResult
        A finished launch simulation.
    """
    fig, (ax,) = _figure(1)
    colors = ("tab:blue", "tab:cyan", "tab:red", "tab:orange")
    for i, series in enumerate(_cart_series(result)):
        gaps = series.gaps
        for k, name in enumerate(CONTAINER_NAMES):
            ax.plot(series.t, 1e3 * gaps[:, k], color=colors[k], linestyle="-" if k % 2 == 0 else "--",
                    label=name if i == 0 else None)
    ax.axhline(0.0, color="black", linewidth=1.0)
    ax.set_ylabel("levitation gap [mm]")
    ax.set_xlabel("time t [s]")
    ax.legend(title="container", loc="upper left", ncols=2, fontsize=8)
    _mark_events(result, [ax])
    minimum = result.summary["min_gap_m"]
    ax.set_title(_wrapped(f"smallest gap {1e3 * minimum:.2f} mm ({result.summary['min_gap_container']}); "
                          "left and right coincide on a symmetric launch"), fontsize=10)
    _title(fig, "Levitation gap of each container", result)
    return fig


def pitch_figure(result: LaunchResult) -> Figure:
    """Pitch angle of the cart (and of the UAV after release) relative to the rails.

    Parameters
    ----------
    result : LaunchResult
        A finished launch simulation.
    """
    fig, (ax,) = _figure(1)
    for i, series in enumerate(_cart_series(result)):
        ax.plot(series.t, np.degrees(series["theta_rad"]), color=_CART, label="cart" if i == 0 else None)
    if result.uav is not None:
        ax.plot(result.uav.t, np.degrees(result.uav["theta_rad"]), color=_UAV, label="UAV (free flight)")
    ax.set_ylabel("pitch θ relative to the rails [deg]")
    ax.set_xlabel("time t [s]")
    ax.legend(loc="upper left")
    pitch = result.summary["pitch_at_release_rad"]
    if pitch is not None:
        ax.set_title(f"cart pitch at release {math.degrees(pitch):.3f} deg (nose up positive)", fontsize=10)
    _mark_events(result, [ax])
    _title(fig, "Pitch angle over the run", result)
    return fig


_GAP_COLORS = ("tab:blue", "tab:cyan", "tab:red", "tab:orange")
_MODE_STYLE = {"heave": ("tab:purple", ":"), "pitch": ("tab:brown", "-.")}


def _plot_spectrum(ax: Axes, spectrum: GapSpectrum, modes: tuple = ()) -> None:
    frequencies = spectrum.frequencies_hz[1:]
    for k, name in enumerate(CONTAINER_NAMES):
        ax.loglog(frequencies, 1e3 * spectrum.amplitude_m[1:, k], color=_GAP_COLORS[k],
                  linestyle="-" if k % 2 == 0 else "--", label=name)
    for m in modes:
        if m.name in _MODE_STYLE:
            color, style = _MODE_STYLE[m.name]
            ax.axvline(m.frequency_hz, color=color, linestyle=style, label=f"{m.name} {m.frequency_hz:.2f} Hz")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("gap amplitude [mm]")
    ax.legend(loc="lower left", ncols=2, fontsize=8)


def spectrum_figure(spectrum: GapSpectrum, modes: tuple = (), title: str = "Amplitude spectrum of the gaps"
                    ) -> Figure:
    """Amplitude spectrum of the four gaps (log-log), with the heave and pitch modes' frequencies marked.

    Parameters
    ----------
    spectrum : GapSpectrum
        From :func:`catapult.simulate.vibration.gap_spectrum`.
    modes : tuple of catapult.model.modes.Mode
        Modes to mark (heave and pitch are drawn).
    title : str
        The figure's title.
    """
    fig, (ax,) = _figure(1)
    _plot_spectrum(ax, spectrum, modes)
    fig.suptitle(title)
    return fig


def ripple_figure(response: RippleResponse) -> Figure:
    """What the rails' ripple does to the launch: the gaps' deviation from the uniform rail's over time, the
    excitation frequencies ``v / p_m`` and ``v / L_j`` sweeping through the modes, and the deviation's spectrum.

    Parameters
    ----------
    response : RippleResponse
        From :func:`catapult.simulate.vibration.ripple_response`.
    """
    fig = Figure(figsize=(8.0, 10.0), layout="constrained")
    deviation, sweep, spectrum = fig.subplots(3, 1)
    for ax in (deviation, sweep, spectrum):
        ax.grid(True, alpha=0.3)
    for k, name in enumerate(CONTAINER_NAMES):
        deviation.plot(response.time_s, 1e3 * response.gap_deviation_m[:, k], color=_GAP_COLORS[k],
                       linestyle="-" if k % 2 == 0 else "--", label=name)
    deviation.set_xlabel("time t [s]")
    deviation.set_ylabel("gap - uniform rail's [mm]")
    deviation.legend(title="container", loc="lower right", ncols=2, fontsize=8)
    summary = response.summary()
    deviation.set_title(_wrapped(
        f"smallest gap {1e3 * summary['min_gap_m']:.3f} mm against {1e3 * summary['uniform_min_gap_m']:.3f} mm "
        f"over a uniform rail; largest deviation {1e3 * summary['max_gap_deviation_m']:.3f} mm at t = "
        f"{summary['max_gap_deviation_time_s']:.4f} s ({summary['max_gap_deviation_container']})"), fontsize=10)
    lev = response.rippled.config.levitation
    series = response.rippled.attached
    for name, length, active in (("v / p_m (magnet pitch)", lev.ripple_pitch_m, lev.ripple_amplitude > 0),
                                 ("v / L_j (joints)", lev.joint_spacing_m, lev.joint_depth > 0)):
        if active:
            sweep.semilogy(series.t, np.maximum(series["v_track_mps"], 1e-3) / length, label=name)
    for m in response.modes:
        if m.name in _MODE_STYLE:
            color, style = _MODE_STYLE[m.name]
            sweep.axhline(m.frequency_hz, color=color, linestyle=style, label=f"{m.name} {m.frequency_hz:.2f} Hz")
    for c in response.crossings:
        if c.time_s is not None:
            color = _MODE_STYLE[c.mode.name][0]
            for ax in (deviation, sweep):
                ax.axvline(c.time_s, color=color, linewidth=0.8, alpha=0.6)
    sweep.set_xlabel("time t [s]")
    sweep.set_ylabel("excitation frequency [Hz]")
    sweep.set_ylim(bottom=1.0)
    sweep.legend(loc="lower right", fontsize=8)
    _plot_spectrum(spectrum, response.spectrum, response.modes)
    spectrum.set_title("amplitude spectrum of the deviation (Hann window, attached run)", fontsize=10)
    _title(fig, "The rails' ripple: gap deviations, mode crossings, spectrum", response.rippled)
    return fig


def hook_figure(result: LaunchResult) -> Figure:
    """The force the hook exerts on the UAV while it is attached; for the two-body model also the one-body
    model's at the same state and inputs, and the UAV's deflection on its cradle.

    Parameters
    ----------
    result : LaunchResult
        A finished launch simulation.
    """
    series = result.attached
    two_body = "hook_rigid_force_N" in series.channel_names
    fig, axes = _figure(2 if two_body else 1)
    ax = axes[0]
    ax.plot(series.t, series["hook_force_N"], color=_UAV, label=f"|force| ({result.model.value})")
    ax.plot(series.t, series["hook_X_N"], color=_UAV, linewidth=0.8, alpha=0.6, label="X (along x_c)")
    if two_body:
        ax.plot(series.t, series["hook_rigid_force_N"], color=_CART, linestyle=":", label="|force|, one-body model")
        axes[1].plot(series.t, 1e3 * series["hook_deflection_m"], color=_UAV, label="hook displacement")
        axes[1].set_ylabel("UAV on its cradle [mm]")
        axes[1].legend(loc="upper right")
    ax.set_ylabel("hook force on the UAV [N]")
    axes[-1].set_xlabel("time t [s]")
    ax.legend(loc="upper right")
    ax.set_title(f"peak {result.summary['hook_peak_force_N']:.2f} N", fontsize=10)
    _mark_events(result, axes)
    _title(fig, "Hook force while attached", result)
    return fig


#: File stem and builder of every figure :func:`save_figures` writes.
FIGURES: dict[str, Callable[[LaunchResult], Figure]] = {
    "fig5_heights": heights_figure,
    "fig6_velocities": velocities_figure,
    "gaps": gaps_figure,
    "pitch": pitch_figure,
    "hook": hook_figure,
}


def save_figures(result: LaunchResult, out_dir: str | os.PathLike[str]) -> list[Path]:
    """Write every figure of :data:`FIGURES` as ``STEM.png`` (150 dpi) and ``STEM.svg`` into ``out_dir``.

    Parameters
    ----------
    result : LaunchResult
        A finished launch simulation.
    out_dir : str or path-like
        The folder (created when missing).
    """
    written = []
    for stem, build in FIGURES.items():
        written += save_figure(build(result), Path(out_dir) / stem)
    return written


def save_figure(fig: Figure, stem: str | os.PathLike[str]) -> list[Path]:
    """Write ``fig`` atomically as ``STEM.png`` (150 dpi) and ``STEM.svg`` (no date stamp, so reproducible).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    stem : str or path-like
        The path without its suffix; its folder is created when missing.
    """
    written = []
    for fmt, extra in (("png", {"dpi": 150}), ("svg", {"metadata": {"Date": None}})):
        buffer = io.BytesIO()
        fig.savefig(buffer, format=fmt, **extra)
        path = Path(stem).with_name(f"{Path(stem).name}.{fmt}")
        write_bytes_atomic(path, buffer.getvalue())
        written.append(path)
    return written
