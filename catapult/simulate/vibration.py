"""The cart's vibration over the rails' ripple: gap spectra, mode crossings and gap dips of a launch.

The rails' field varies along x_m with the magnet pitch ``p_m`` and the joints between magnet modules
``L_j`` (:func:`derivation.levitation.field_ripple`, parameters ``levitation.ripple_*`` and
``levitation.joint_*``). A container moving at ``v`` along the rails feels it at the excitation frequencies
``v / p_m`` (and its harmonics) and ``v / L_j``; during a launch they sweep up from zero and cross the
levitation's modes (:func:`catapult.model.modes.levitation_modes`: heave about 5.4 Hz, pitch about 7.0 Hz
for the default pair) within the first instants. :func:`ripple_response` simulates the launch over the
rippled rail and over a uniform one (the same configuration with ``ripple_amplitude`` and ``joint_depth``
zero) and returns what the ripple adds: the gaps' deviation, its amplitude spectrum (:func:`gap_spectrum`),
the largest dip below the uniform rail's smallest gap and when each excitation crossed each mode.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from catapult.contract.atomic import write_text_atomic
from catapult.model.modes import Mode, levitation_modes
from catapult.model.parameters import CatapultConfig, with_values
from catapult.model.profiles import ProfileTable
from catapult.simulate.errors import InputRejected
from catapult.simulate.events import CONTAINER_NAMES
from catapult.simulate.launch import simulate_launch
from catapult.simulate.options import SimulationOptions
from catapult.simulate.result import LaunchResult
from catapult.simulate.thrust import ConstantAcceleration

__all__ = ["RIPPLE_FIELDS", "GapSpectrum", "ModeCrossing", "RippleResponse", "gap_spectrum", "ripple_response"]

#: The fields that make the rails non-uniform; all zero is a uniform rail.
RIPPLE_FIELDS = ("levitation.ripple_amplitude", "levitation.joint_depth")


@dataclass(frozen=True)
class GapSpectrum:
    """One-sided amplitude spectrum of the four gaps (Hann window, amplitude-corrected).

    Attributes
    ----------
    frequencies_hz : numpy.ndarray
        Frequencies ``k / (n dt)`` [Hz], shape ``(m,)``.
    amplitude_m : numpy.ndarray
        Amplitude of a sinusoid of each frequency [m], shape ``(m, 4)`` (containers in the order of
        :data:`catapult.simulate.events.CONTAINER_NAMES`); a pure sinusoid on a bin shows its amplitude.
    sample_step_s : float
        The uniform step the gaps were resampled to [s].
    """

    frequencies_hz: np.ndarray
    amplitude_m: np.ndarray
    sample_step_s: float

    def peak(self, container: int | None = None, min_frequency_hz: float = 0.0) -> tuple[float, float]:
        """Frequency [Hz] and amplitude [m] of the largest line at or above ``min_frequency_hz``.

        Parameters
        ----------
        container : int, optional
            0-3; the largest over the four when omitted.
        min_frequency_hz : float
            Lines below are ignored [Hz] (the mean's leakage near 0 Hz, a slow trend).
        """
        amplitude = self.amplitude_m.max(axis=1) if container is None else self.amplitude_m[:, container]
        keep = np.flatnonzero(self.frequencies_hz >= min_frequency_hz)
        if keep.size == 0:
            raise ValueError(f"min_frequency_hz = {min_frequency_hz!r}: expected at most the Nyquist frequency "
                             f"{self.frequencies_hz[-1]:.6g} Hz")
        k = keep[int(np.argmax(amplitude[keep]))]
        return float(self.frequencies_hz[k]), float(amplitude[k])


def gap_spectrum(t: np.ndarray, gaps: np.ndarray, step_s: float | None = None) -> GapSpectrum:
    """Amplitude spectrum of sampled gaps: resampled to a uniform step, mean removed, Hann window, FFT.

    Parameters
    ----------
    t : numpy.ndarray
        Increasing sample times [s], shape ``(n,)``.
    gaps : numpy.ndarray
        Gaps (or their deviations) [m], shape ``(n, 4)``.
    step_s : float, optional
        Resampling step [s]; the median step of ``t`` by default.

    Raises
    ------
    ValueError
        On fewer than 8 samples, non-increasing times or mismatched shapes (naming the argument).
    """
    t, gaps = np.asarray(t, dtype=float), np.asarray(gaps, dtype=float)
    if t.ndim != 1 or t.size < 8:
        raise ValueError(f"t has shape {t.shape}: expected at least 8 sample times")
    if gaps.shape != (t.size, len(CONTAINER_NAMES)):
        raise ValueError(f"gaps has shape {gaps.shape}: expected ({t.size}, {len(CONTAINER_NAMES)})")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    step = float(np.median(np.diff(t))) if step_s is None else float(step_s)
    if not step > 0:
        raise ValueError(f"step_s = {step_s!r}: expected a positive step [s]")
    grid = t[0] + step * np.arange(math.floor((t[-1] - t[0]) / step) + 1)
    samples = np.column_stack([np.interp(grid, t, gaps[:, k]) for k in range(gaps.shape[1])])
    samples -= samples.mean(axis=0)
    window = np.hanning(grid.size)
    spectrum = np.abs(np.fft.rfft(samples * window[:, None], axis=0)) * 2.0 / window.sum()
    return GapSpectrum(np.fft.rfftfreq(grid.size, step), spectrum, step)


@dataclass(frozen=True)
class ModeCrossing:
    """When an excitation of the ripple swept through a mode during the attached run.

    Attributes
    ----------
    excitation : str
        ``"magnet pitch"`` (frequency ``v / p_m``) or ``"joints"`` (``v / L_j``).
    mode : Mode
        The mode crossed.
    speed_mps : float
        The speed at which the excitation's frequency equals the mode's damped frequency [m/s].
    time_s, position_m : float or None
        When and where (pole along the rails) the pair reached that speed; None if it never did before release.
    sweep_rate_hz_per_s : float or None
        The excitation's frequency rate at the crossing ``a / length`` [Hz/s]; None if never crossed.
    """

    excitation: str
    mode: Mode
    speed_mps: float
    time_s: float | None
    position_m: float | None
    sweep_rate_hz_per_s: float | None


@dataclass(frozen=True)
class RippleResponse:
    """What the rails' ripple does to a launch: the launch over the rippled and over a uniform rail.

    Attributes
    ----------
    rippled, uniform : LaunchResult
        The launch over the configured rails and over a uniform rail (ripple and joints zero).
    time_s : numpy.ndarray
        The attached run's sample times common to both [s].
    gap_deviation_m : numpy.ndarray
        Rippled minus uniform gaps on ``time_s`` [m], shape ``(n, 4)``.
    spectrum : GapSpectrum
        Amplitude spectrum of ``gap_deviation_m``.
    modes : tuple of Mode
        The pair's modes at rest on the uniform rail, the mean field (:func:`catapult.model.modes.levitation_modes`),
        whose frequencies the excitations cross.
    rest_modes : tuple of Mode
        The modes at rest on the rippled rail (the local field at the start differs from the mean).
    crossings : tuple of ModeCrossing
        Each excitation's crossing of the heave and pitch modes.
    """

    rippled: LaunchResult
    uniform: LaunchResult
    time_s: np.ndarray
    gap_deviation_m: np.ndarray
    spectrum: GapSpectrum
    modes: tuple[Mode, ...]
    rest_modes: tuple[Mode, ...]
    crossings: tuple[ModeCrossing, ...]

    @property
    def gap_dip_m(self) -> float:
        """How much lower the smallest gap of the whole launch is over the rippled rail [m] (negative: higher)."""
        return float(self.uniform.summary["min_gap_m"] - self.rippled.summary["min_gap_m"])

    def summary(self) -> dict[str, Any]:
        """JSON-ready figures: gap dip, deviations, the spectrum's peak, the crossings."""
        worst = np.unravel_index(int(np.argmax(np.abs(self.gap_deviation_m))), self.gap_deviation_m.shape)
        peak_hz, peak_m = self.spectrum.peak(min_frequency_hz=1.0)
        return {
            "min_gap_m": self.rippled.summary["min_gap_m"],
            "uniform_min_gap_m": self.uniform.summary["min_gap_m"],
            "gap_dip_m": self.gap_dip_m,
            "max_gap_deviation_m": float(self.gap_deviation_m[worst]),
            "max_gap_deviation_time_s": float(self.time_s[worst[0]]),
            "max_gap_deviation_container": CONTAINER_NAMES[int(worst[1])],
            "rms_gap_deviation_m": float(np.sqrt(np.mean(self.gap_deviation_m**2))),
            "spectrum_peak_hz": peak_hz,
            "spectrum_peak_gap_m": peak_m,
            "modes_hz": {m.name: m.frequency_hz for m in self.modes if m.name in ("heave", "pitch")},
            "rest_modes_hz": {m.name: m.frequency_hz for m in self.rest_modes if m.name in ("heave", "pitch")},
            "crossings": [{"excitation": c.excitation, "mode": c.mode.name, "frequency_hz": c.mode.frequency_hz,
                           "speed_mps": c.speed_mps, "time_s": c.time_s, "position_m": c.position_m,
                           "sweep_rate_hz_per_s": c.sweep_rate_hz_per_s} for c in self.crossings],
        }


    def write(self, out_dir: str | os.PathLike[str]) -> list[Path]:
        """Write ``vibration.json`` (:meth:`summary`), ``gap_deviation.csv`` (``time_s`` and the four
        deviations [m]) and ``gap_spectrum.csv`` (``frequency_hz`` and the four amplitudes [m]) into ``out_dir``
        (created when missing), each atomically; returns the paths.

        Parameters
        ----------
        out_dir : str or path-like
            The folder.
        """
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        names = [n.replace("-", "_") for n in CONTAINER_NAMES]
        tables = {
            "gap_deviation.csv": (["time_s", *(f"gap_deviation_{n}_m" for n in names)],
                                  np.column_stack([self.time_s, self.gap_deviation_m])),
            "gap_spectrum.csv": (["frequency_hz", *(f"amplitude_{n}_m" for n in names)],
                                 np.column_stack([self.spectrum.frequencies_hz, self.spectrum.amplitude_m])),
        }
        written = [out / "vibration.json"]
        write_text_atomic(written[0], json.dumps(self.summary(), indent=1, allow_nan=False) + "\n")
        for name, (header, rows) in tables.items():
            lines = [",".join(header)] + [",".join(f"{v:.12g}" for v in row) for row in rows]
            write_text_atomic(out / name, "\n".join(lines) + "\n")
            written.append(out / name)
        return written


def _crossing(result: LaunchResult, excitation: str, length_m: float, m: Mode) -> ModeCrossing:
    series = result.attached
    speed, position, accel = series["v_track_mps"], series["x_track_m"], series["accel_track_mps2"]
    target = m.frequency_hz * length_m
    above = np.flatnonzero(speed >= target)
    if above.size == 0 or above[0] == 0:
        return ModeCrossing(excitation, m, target, None, None, None)
    k = int(above[0])
    share = (target - speed[k - 1]) / (speed[k] - speed[k - 1])
    at = {name: float(v[k - 1] + share * (v[k] - v[k - 1])) for name, v in
          (("t", series.t), ("x", position), ("a", accel))}
    return ModeCrossing(excitation, m, target, at["t"], at["x"], at["a"] / length_m)


def ripple_response(config: CatapultConfig | None = None,
                    profile: ProfileTable | ConstantAcceleration | str | os.PathLike[str] | None = None, *,
                    options: SimulationOptions | None = None) -> RippleResponse:
    """Simulate the launch over the configured (rippled) rails and over uniform ones, and compare.

    Parameters
    ----------
    config : CatapultConfig, optional
        The catapult; its ``levitation.ripple_amplitude`` or ``levitation.joint_depth`` must be positive.
    profile : ProfileTable, ConstantAcceleration, str or path, optional
        The motor profile (:func:`catapult.simulate.simulate_launch`).
    options : SimulationOptions, optional
        Integrator options; by default an output step of 0.2 ms, so the spectrum reaches 2.5 kHz, above
        ``v / p_m`` at release (300 Hz for the default 50 mm pitch at 15 m/s) and its first harmonics.

    Raises
    ------
    InputRejected
        When the rails are uniform (both fields zero): there is no ripple to study.
    """
    config = CatapultConfig() if config is None else config
    lev = config.levitation
    if lev.ripple_amplitude == 0 and lev.joint_depth == 0:
        raise InputRejected("levitation.ripple_amplitude = 0 and levitation.joint_depth = 0: expected either "
                            "positive (a uniform rail has no ripple)", field="levitation.ripple_amplitude")
    options = SimulationOptions(output_step_s=2e-4) if options is None else options
    rippled = simulate_launch(config, profile, options=options)
    flat = with_values(config, dict.fromkeys(RIPPLE_FIELDS, 0.0))
    uniform = simulate_launch(flat, profile, options=options)
    end = min(rippled.attached.t[-1], uniform.attached.t[-1])
    t = uniform.attached.t[uniform.attached.t <= end]
    base = uniform.attached.gaps[: t.size]
    gaps = np.column_stack([np.interp(t, rippled.attached.t, rippled.attached.gaps[:, k]) for k in range(4)])
    deviation = gaps - base
    modes = levitation_modes(flat)
    excitations = []
    if lev.ripple_amplitude > 0:
        excitations.append(("magnet pitch", lev.ripple_pitch_m))
    if lev.joint_depth > 0:
        excitations.append(("joints", lev.joint_spacing_m))
    crossings = tuple(_crossing(rippled, name, length, m) for name, length in excitations
                      for m in modes if m.name in ("heave", "pitch"))
    return RippleResponse(rippled, uniform, t, deviation, gap_spectrum(t, deviation), modes,
                          levitation_modes(config), crossings)
