"""Parametric re-solves: one NLP, many target speeds and powered lengths, each solve warm-started.

:func:`sweep` builds one :class:`~.optimizer.LaunchOptimizer` and walks the grid length by length, the target
speeds in increasing order, each solve starting from the previous solution (IPOPT's warm-start options); a
failed warm start is retried cold once, unless IPOPT reported the problem locally infeasible. A target above
the reachable bound is recorded as ``infeasible_target`` without solving, a solver failure with the solver's
status: the sweep itself does not raise. Once a target is locally infeasible for a length, the higher targets
of that length are recorded as ``skipped`` (``skip_above_infeasible``): a faster launch on the same track only
loads the cart more, and proving each infeasible costs hundreds of iterations. :meth:`SweepResult.table` is
the trade-off table of ``catapult optimize --sweep``: peak acceleration in g against the target speed, one
column per powered length.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from catapult.parameters import CatapultConfig, with_values
from catapult.point_mass import reachable_speed_bound
from contract.model import STANDARD_GRAVITY_MPS2

from .errors import InfeasibleTarget, ProblemError, SolverFailed
from .optimizer import LaunchOptimizer, make_solver, make_transcription
from .problem import DEFAULT_OBJECTIVE, LaunchProblem, Objective
from .result import OptimalLaunch
from .solver import Solver, SolverChoice
from .transcription import Transcription, TranscriptionChoice

__all__ = ["DEFAULT_LENGTH_FACTORS", "INFEASIBLE_TARGET", "SKIPPED", "SweepPoint", "SweepResult", "parse_sweep_spec",
           "sweep", "why_not_solved"]

#: Powered lengths of a sweep when none are given, as multiples of ``track.powered_length_m``.
DEFAULT_LENGTH_FACTORS: tuple[float, ...] = (1.0, 1.5, 2.0)
#: Status of a point rejected by the reachability bound.
INFEASIBLE_TARGET = "infeasible_target"
#: Status of a point above a locally infeasible target of the same length (not solved).
SKIPPED = "skipped"
_SPEC_NAMES = {"target_speed": "target_speeds", "powered_length": "powered_lengths"}
_INFEASIBLE = "Infeasible_Problem_Detected"


@dataclass(frozen=True)
class SweepPoint:
    """One solve of a sweep (NaN where it did not succeed).

    Attributes
    ----------
    powered_length_m, target_speed_mps : float
        The grid point [m, m/s].
    status : str
        The solver's status, ``"infeasible_target"`` or ``"skipped"``.
    success : bool
        Solved.
    peak_accel_mps2, peak_accel_g : float
        Peak along-track acceleration [m/s^2, g].
    release_time_s, release_position_m, energy_J, min_gap_m : float
        Of the solution.
    iterations : int
        Solver iterations (0 when not solved).
    solve_time_s : float
        Solver wall time [s].
    warm_start : bool
        Started from the previous solution.
    reachable_bound_mps : float
        :func:`catapult.point_mass.reachable_speed_bound` for this length [m/s].
    """

    powered_length_m: float
    target_speed_mps: float
    status: str
    success: bool
    peak_accel_mps2: float
    peak_accel_g: float
    release_time_s: float
    release_position_m: float
    energy_J: float
    min_gap_m: float
    iterations: int
    solve_time_s: float
    warm_start: bool
    reachable_bound_mps: float


@dataclass(frozen=True)
class SweepResult:
    """All points of a sweep.

    Attributes
    ----------
    points : tuple of SweepPoint
        Length-major, speeds in the order given.
    target_speeds, powered_lengths : tuple of float
        The grid [m/s, m].
    setup_time_s : float
        Building the NLP and the solvers, once [s].
    solve_time_s : float
        Sum of the solver times [s].
    wall_time_s : float
        The whole sweep, set-up included [s].
    transcription, solver : str
        Descriptions.
    """

    points: tuple[SweepPoint, ...]
    target_speeds: tuple[float, ...]
    powered_lengths: tuple[float, ...]
    setup_time_s: float
    solve_time_s: float
    wall_time_s: float
    transcription: str
    solver: str

    def column(self, powered_length_m: float) -> tuple[SweepPoint, ...]:
        """The points of one powered length, in the order of :attr:`target_speeds`.

        Parameters
        ----------
        powered_length_m : float
            One of :attr:`powered_lengths` [m].
        """
        return tuple(p for p in self.points if p.powered_length_m == powered_length_m)

    def peak_g(self, powered_length_m: float) -> np.ndarray:
        """Peak acceleration [g] against :attr:`target_speeds` for one length (NaN where not solved).

        Parameters
        ----------
        powered_length_m : float
            One of :attr:`powered_lengths` [m].
        """
        return np.array([p.peak_accel_g for p in self.column(powered_length_m)])

    def table(self) -> str:
        """The trade-off table: peak acceleration [g] by target speed (rows) and powered length (columns), then
        one line per point that was not solved, saying why."""
        head = ["target [m/s]"] + [f"L = {length:g} m" for length in self.powered_lengths]
        rows = [head]
        for i, speed in enumerate(self.target_speeds):
            cells = [f"{speed:.2f}"]
            for length in self.powered_lengths:
                p = self.column(length)[i]
                if p.success:
                    cells.append(f"{p.peak_accel_g:.3f}")
                elif p.status == INFEASIBLE_TARGET:
                    cells.append("unreachable")
                elif p.status == SKIPPED:
                    cells.append("skipped")
                else:
                    cells.append("failed")
            rows.append(cells)
        widths = [max(len(r[j]) for r in rows) for j in range(len(head))]
        lines = ["  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
        lines.insert(1, "  ".join("-" * w for w in widths))
        why = [f"  L = {p.powered_length_m:g} m, {p.target_speed_mps:.2f} m/s: {why_not_solved(p)}"
               for p in self.points if not p.success]
        notes = ["not solved:", *why] if why else []
        return "peak along-track acceleration [g]\n" + "\n".join(lines + notes) + "\n"

    def to_dict(self) -> dict[str, Any]:
        """Plain Python types (for JSON)."""
        return {
            "target_speeds_mps": list(self.target_speeds),
            "powered_lengths_m": list(self.powered_lengths),
            "setup_time_s": self.setup_time_s,
            "solve_time_s": self.solve_time_s,
            "wall_time_s": self.wall_time_s,
            "transcription": self.transcription,
            "solver": self.solver,
            "points": [{**{k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in vars(p).items()},
                        "why_not_solved": why_not_solved(p) or None} for p in self.points],
        }


def why_not_solved(point: SweepPoint) -> str:
    """Why a point of a sweep has no solution, in one phrase (``""`` for a solved point).

    Parameters
    ----------
    point : SweepPoint
        A point of :attr:`SweepResult.points`.
    """
    if point.success:
        return ""
    if point.status == INFEASIBLE_TARGET:
        return (f"unreachable: above the reachable release speed {point.reachable_bound_mps:.4g} m/s of this "
                "length (motor force and power limits)")
    if point.status == SKIPPED:
        return "skipped: a lower target on this length was locally infeasible"
    detail = " (locally infeasible)" if point.status == _INFEASIBLE else ""
    return f"failed: the solver stopped with {point.status}{detail} after {point.iterations} iterations"


def parse_sweep_spec(spec: str) -> dict[str, tuple[float, ...]]:
    """Parse ``"target_speed=12:24:13[,powered_length=6:12:3]"`` (``start:stop:count`` or one value).

    Parameters
    ----------
    spec : str
        The ``--sweep`` value.

    Returns
    -------
    dict
        ``{"target_speeds": (...), "powered_lengths": (...)}`` for the names given.

    Raises
    ------
    ProblemError
        Naming the item, its value and the expected form.
    """
    out: dict[str, tuple[float, ...]] = {}
    expected = "NAME=START:STOP:COUNT or NAME=VALUE with NAME one of " + ", ".join(_SPEC_NAMES)
    if not spec.strip():
        raise ProblemError(f"--sweep '{spec}': expected {expected}, items separated by commas", field="--sweep")
    for item in (s.strip() for s in spec.split(",")):
        name, sep, text = item.partition("=")
        if not sep or name.strip() not in _SPEC_NAMES:
            raise ProblemError(f"--sweep item '{item}': expected {expected}", field="--sweep")
        if _SPEC_NAMES[name.strip()] in out:
            raise ProblemError(f"--sweep '{spec}' names {name.strip()} twice: expected each name once",
                               field="--sweep")
        parts = text.split(":")
        try:
            if len(parts) == 3:
                start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
                if count < 1 or not (math.isfinite(start) and math.isfinite(stop)):
                    raise ValueError
                values = tuple(float(v) for v in np.linspace(start, stop, count))
            elif len(parts) == 1:
                values = (float(parts[0]),)
            else:
                raise ValueError
        except ValueError:
            raise ProblemError(f"--sweep item '{item}': expected {expected} (COUNT an integer >= 1)",
                               field="--sweep") from None
        if any(not v > 0 for v in values):
            raise ProblemError(f"--sweep item '{item}': expected values > 0", field="--sweep")
        out[_SPEC_NAMES[name.strip()]] = values
    return out


def _point(length: float, speed: float, bound: float, result: OptimalLaunch | None, status: str, iterations: int,
           solve_time: float, warm: bool) -> SweepPoint:
    if result is None or not result.success:
        nan = math.nan
        return SweepPoint(length, speed, status, False, nan, nan, nan, nan, nan, nan, iterations, solve_time, warm,
                          bound)
    g = STANDARD_GRAVITY_MPS2
    return SweepPoint(length, speed, status, True, result.peak_accel_mps2, result.peak_accel_mps2 / g,
                      result.release_time_s, result.release_position_m, result.energy_J, result.min_gap_m,
                      iterations, solve_time, warm, bound)


def sweep(config: CatapultConfig | None = None, *, target_speeds: Sequence[float],
          powered_lengths: Sequence[float] | None = None,
          objective: dict[Objective | str, float] | Objective | str | None = None,
          transcription: Transcription | TranscriptionChoice | str | None = None,
          solver: Solver | SolverChoice | str | None = None, N: int | None = None,
          skip_above_infeasible: bool = True, on_point: Callable[[int, int, SweepPoint], None] | None = None,
          **problem_options: Any) -> SweepResult:
    """Solve the launch for every target speed and powered length, re-using one NLP (see the module docstring).

    Parameters
    ----------
    config : CatapultConfig, optional
        The catapult (defaults when omitted).
    target_speeds : sequence of float
        Release speeds [m/s].
    powered_lengths : sequence of float, optional
        Powered lengths [m]; :data:`DEFAULT_LENGTH_FACTORS` times ``track.powered_length_m`` by default.
    skip_above_infeasible : bool
        Record the targets above a locally infeasible one (same length) as ``skipped`` instead of solving them.
    on_point : callable, optional
        Called as ``on_point(done, total, point)`` after each point (solved, failed or skipped), for progress.
    objective, transcription, solver, N, **problem_options
        As for :func:`~.optimizer.optimize`.
    """
    start = time.perf_counter()
    config = CatapultConfig() if config is None else config
    speeds = tuple(float(v) for v in target_speeds)
    if not speeds:
        raise ProblemError("target_speeds = (): expected at least one speed", field="target_speeds")
    lengths = tuple(float(v) for v in (powered_lengths if powered_lengths is not None else
                                       [f * config.track.powered_length_m for f in DEFAULT_LENGTH_FACTORS]))
    base = LaunchProblem(config, target_speed_mps=speeds[0],
                         objective=dict(DEFAULT_OBJECTIVE) if objective is None else objective, **problem_options)
    nominal = base.replace(config=with_values(config, {"track.powered_length_m": lengths[0]}),
                           target_speed_mps=float(np.median(speeds)))
    optimizer = LaunchOptimizer(nominal, make_transcription(transcription, N), make_solver(solver))
    setup = optimizer.setup_time_s
    optimizer._pending_setup = 0.0  # reported once, as the sweep's set-up
    points: dict[tuple[float, float], SweepPoint] = {}

    def record(length: float, speed: float, point: SweepPoint) -> None:
        points[length, speed] = point
        if on_point is not None:
            on_point(len(points), len(lengths) * len(speeds), point)

    for length in lengths:
        cfg = with_values(config, {"track.powered_length_m": length})
        bound = reachable_speed_bound(cfg)
        previous: OptimalLaunch | None = None
        infeasible = False
        for speed in sorted(speeds):
            problem = base.replace(config=cfg, target_speed_mps=speed)
            if infeasible and skip_above_infeasible:
                record(length, speed, _point(length, speed, bound, None, SKIPPED, 0, 0.0, False))
                continue
            if speed - problem.speed_tolerance_mps > bound:
                record(length, speed, _point(length, speed, bound, None, INFEASIBLE_TARGET, 0, 0.0, False))
                continue
            attempts = [previous, None] if previous is not None else [None]
            result, status, iterations, solve_time, warm = None, "", 0, 0.0, False
            for warm_start in attempts:
                try:
                    result = optimizer.solve(problem, warm_start=warm_start)
                except SolverFailed as exc:
                    result, status = None, exc.status
                    iterations += exc.iterate.stats.iterations
                    solve_time += exc.iterate.stats.solve_time_s
                    if exc.status == _INFEASIBLE:  # a local certificate: a cold start would say the same, slowly
                        break
                    continue
                except InfeasibleTarget:  # pragma: no cover - the bound was checked above
                    break
                status, warm = result.status, warm_start is not None
                iterations += result.stats.iterations
                solve_time += result.stats.solve_time_s
                setup += result.stats.setup_time_s
                break
            record(length, speed, _point(length, speed, bound, result, status, iterations, solve_time, warm))
            previous = result
            infeasible = status == _INFEASIBLE
    ordered = tuple(points[length, speed] for length in lengths for speed in speeds)
    return SweepResult(ordered, speeds, lengths, setup, sum(p.solve_time_s for p in ordered),
                       time.perf_counter() - start, optimizer.transcription.describe(), optimizer.solver.describe())
