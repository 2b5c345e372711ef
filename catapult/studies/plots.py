"""Figures of a Monte Carlo study: distributions of release speed and minimum gap, tornado chart, worst inputs.

- ``distributions``: histogram and empirical CDF of the release speed [m/s] and of the smallest gap [mm],
  with the requirements drawn where they are set;
- ``tornado``: Spearman's rank correlation of the minimum gap, the release speed and the failure indicator
  with each uncertain input, inputs ordered by their largest ``|rho|``;
- ``worst_inputs``: the minimum gap against each of the two inputs that drive it most, failing samples
  marked.

An output constant to the launches' accuracy (``statistics["constant_outputs"]``,
:func:`catapult.studies.statistics.is_round_off`) is left out of every figure: its histogram would be one bar
of integration noise and its correlations meaningless. Without a varying minimum gap there is no
``worst_inputs`` figure.

Each is written as PNG and SVG (:func:`catapult.simulate.plots.save_figure`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from catapult.simulate.plots import save_figure

__all__ = ["distributions_figure", "release_error_figure", "save_figures", "tornado_figure", "worst_inputs_figure"]


def _values(rows: Sequence[Mapping[str, Any]], name: str, scale: float = 1.0) -> np.ndarray:
    return np.array([np.nan if r.get(name) is None else float(r[name]) * scale for r in rows], dtype=float)


def distributions_figure(rows: Sequence[Mapping[str, Any]], statistics: Mapping[str, Any]) -> Figure:
    """Histograms (top) and empirical CDFs (bottom) of the release speed and the minimum gap, each one that
    varies more than round-off (one column each).

    Parameters
    ----------
    rows : sequence of mapping
        The study's rows.
    statistics : mapping
        :func:`catapult.studies.statistics.summarize` of the rows (for the requirements).
    """
    requirements = statistics.get("requirements", {})
    constant = set(statistics.get("constant_outputs", ()))
    panels = [(name, scale, label, limit) for name, scale, label, limit in (
        ("release_speed_mps", 1.0, "release speed [m/s]", requirements.get("min_release_speed_mps")),
        ("min_gap_m", 1e3, "smallest gap over the run [mm]",
         None if requirements.get("min_gap_m") is None else requirements["min_gap_m"] * 1e3)) if name not in constant]
    fig = Figure(figsize=(5.0 * max(1, len(panels)), 6.5), layout="constrained")
    if not panels:
        fig.text(0.5, 0.5, "release speed and minimum gap constant to the launches' accuracy", ha="center")
    axes = fig.subplots(2, len(panels), squeeze=False) if panels else np.empty((2, 0))
    for col, (name, scale, label, limit) in enumerate(panels):
        x = _values(rows, name, scale)
        x = np.sort(x[np.isfinite(x)])
        hist, cdf = axes[0, col], axes[1, col]
        if x.size:
            hist.hist(x, bins=max(5, min(50, int(np.sqrt(x.size)) * 2)), color="tab:blue", alpha=0.8)
            cdf.step(x, np.arange(1, x.size + 1) / x.size, where="post", color="tab:blue")
        for ax in (hist, cdf):
            ax.grid(True, alpha=0.3)
            ax.set_xlabel(label)
            if limit is not None:
                ax.axvline(limit, color="tab:red", linestyle="--", label="requirement")
        hist.set_ylabel("samples")
        cdf.set_ylabel("empirical CDF [-]")
        if limit is not None:
            hist.legend(loc="best")
    fig.suptitle(f"Monte Carlo launches: {len(rows)} samples")
    return fig


def tornado_figure(statistics: Mapping[str, Any]) -> Figure:
    """Spearman rank correlations of the minimum gap, release speed and failure with each input.

    Parameters
    ----------
    statistics : mapping
        :func:`catapult.studies.statistics.summarize` of the study.
    """
    rho = statistics["spearman"]
    outputs = [(o, label) for o, label in (("min_gap_m", "minimum gap"), ("release_speed_mps", "release speed"),
                                           ("failure", "failure")) if o in rho]  # constant outputs have none
    fields = list(rho["failure"])
    strength = {f: max(abs(rho[o][f] or 0.0) for o, _ in outputs) for f in fields}
    order = sorted(fields, key=lambda f: strength[f])
    fig = Figure(figsize=(9.0, 1.6 + 0.5 * len(fields)), layout="constrained")
    ax = fig.subplots()
    y = np.arange(len(order))
    height = 0.8 / len(outputs)
    for k, (name, label) in enumerate(outputs):
        ax.barh(y + (k - (len(outputs) - 1) / 2) * height, [rho[name][f] or 0.0 for f in order], height=height,
                label=label)
    ax.set_yticks(y, order)
    ax.axvline(0.0, color="black", linewidth=0.8)
    ax.set_xlim(-1.0, 1.0)
    ax.set_xlabel("Spearman rank correlation with the input [-]")
    ax.grid(True, axis="x", alpha=0.3)
    ax.legend(loc="lower right")
    return fig


def worst_inputs_figure(rows: Sequence[Mapping[str, Any]], statistics: Mapping[str, Any]) -> Figure:
    """The minimum gap against the two inputs with the largest ``|rho|``; failing samples in red.

    Parameters
    ----------
    rows : sequence of mapping
        The study's rows.
    statistics : mapping
        :func:`catapult.studies.statistics.summarize` of the rows.
    """
    rho = statistics["spearman"]["min_gap_m"]
    top = sorted(rho, key=lambda f: -abs(rho[f] or 0.0))[:2]
    fig = Figure(figsize=(5.0 * len(top), 4.0), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(top)))
    gap = _values(rows, "min_gap_m", 1e3)
    failed = np.array([r["status"] != "ok" for r in rows])
    for ax, f in zip(axes, top, strict=True):
        x = _values(rows, f)
        ax.scatter(x[~failed], gap[~failed], s=12, color="tab:blue", label="ok")
        ax.scatter(x[failed], gap[failed], s=16, color="tab:red", marker="x", label="failed")
        ax.set_xlabel(f)
        ax.set_ylabel("smallest gap [mm]")
        ax.set_title(f"rho = {rho[f]:.2f}" if rho[f] is not None else "rho undefined")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best")
    return fig


def release_error_figure(errors: Mapping[str, np.ndarray], tolerance_mps: float) -> Figure:
    """The release-speed error of several studies on the same samples (``montecarlo --controller none`` and
    ``lqr``): histograms on one axis (left) and the empirical CDFs of its magnitude on a log axis (right), the
    tolerance drawn on both.

    Parameters
    ----------
    errors : mapping
        ``{label: release_speed_error_mps of every released launch}`` [m/s].
    tolerance_mps : float
        The requirement ``|error| <= tolerance`` [m/s].
    """
    fig = Figure(figsize=(11.0, 4.2), layout="constrained")
    hist, cdf = fig.subplots(1, 2)
    finite = {k: np.asarray(v, dtype=float)[np.isfinite(v)] for k, v in errors.items()}
    every = np.concatenate([*finite.values(), [-tolerance_mps, tolerance_mps]])
    bins = np.linspace(every.min(), every.max(), 80)
    for label, x in finite.items():
        hist.hist(x, bins=bins, alpha=0.6, label=f"{label} ({len(x)} launches)")
        magnitude = np.sort(np.abs(x))
        cdf.step(np.maximum(magnitude, 1e-6), np.arange(1, len(x) + 1) / len(x), where="post", label=label)
    for ax in (hist,):
        for edge in (-tolerance_mps, tolerance_mps):
            ax.axvline(edge, color="k", ls="--", lw=1)
    cdf.axvline(tolerance_mps, color="k", ls="--", lw=1, label=f"tolerance {tolerance_mps:g} m/s")
    cdf.axhline(0.99, color="grey", ls=":", lw=1)
    hist.set(xlabel="release speed - nominal release speed [m/s]", ylabel="launches",
             title="release-speed error")
    cdf.set(xscale="log", xlabel="|release-speed error| [m/s]", ylabel="share of launches", ylim=(0, 1.01),
            title="empirical CDF of |error| (dotted: 99 %)")
    hist.legend()
    cdf.legend(loc="lower right")
    return fig


def save_figures(rows: Sequence[Mapping[str, Any]], fields: Sequence[str], statistics: Mapping[str, Any],
                 out_dir: str | os.PathLike[str]) -> list[Path]:
    """Write ``distributions``, ``tornado`` and ``worst_inputs`` as PNG and SVG into ``out_dir``.

    Parameters
    ----------
    rows : sequence of mapping
        The study's rows.
    fields : sequence of str
        The uncertain fields.
    statistics : mapping
        :func:`catapult.studies.statistics.summarize` of the rows.
    out_dir : str or path-like
        The folder.
    """
    out = Path(out_dir)
    written = save_figure(distributions_figure(rows, statistics), out / "distributions")
    if fields:
        written += save_figure(tornado_figure(statistics), out / "tornado")
        if "min_gap_m" in statistics["spearman"]:
            written += save_figure(worst_inputs_figure(rows, statistics), out / "worst_inputs")
    return written
