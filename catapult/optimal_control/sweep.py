"""Parametric re-solves: one NLP, many target speeds and powered lengths, each solve warm-started.

:func:`sweep` builds one :class:`~.optimizer.LaunchOptimizer` and walks the grid length by length. The axes
are what the caller named: without ``powered_lengths`` the sweep is over the target speed alone, at the
configured ``track.powered_length_m``. Along the speeds of one length the walk goes up from the lowest target
(solved cold, from the constant-acceleration guess), each solve starting from its lower neighbour's solution
(the solver's warm-start options; :func:`solve_order` says why upward). The start is a continuation predictor
(:func:`predicted_start`): the neighbour's solution with the time grid scaled by the ratio of the targets, and,
once two lower targets are solved, corrected by the error that scaling made between them (a secant on the
primal and dual values). A failed warm start is retried cold once, unless IPOPT reported the problem locally
infeasible.

What a point may cost is bounded. A target above the analytic bound of the point mass is recorded as
``infeasible_target`` without solving: with the braking phase the stoppable speed
(:func:`catapult.model.point_mass.stoppable_speed_bound`: released under the motor's limits, then stopped by the
brake's force limit in the track left), without it the reachable speed
(:func:`catapult.model.point_mass.reachable_speed_bound`). Every
other solve after the first gets an iteration budget, :data:`BUDGET_FACTOR` times the first solve's iterations
(at least :data:`BUDGET_MIN_ITERATIONS` for the solver; :data:`SQP_HANDOVER_ITERATIONS` for the SQP; or
``iteration_budget``): a point the solver cannot
reach stops there as ``iteration_budget`` (enforced through the iteration callback of IPOPT and of the SQP,
:func:`~.progress.iteration_budget`; fatrop runs to its own ``max_iterations``). With the SQP, IPOPT takes over
a point past its budget from the SQP's last iterate (:data:`FALLBACK_BUDGET_ITERATIONS`), unless that iterate's
multipliers diverged (:data:`DIVERGED_MULTIPLIER`): the point is then ``likely_infeasible``. Once a target is
locally infeasible, likely so or over budget for a length, the higher targets of that length are recorded as
``skipped``
(``skip_above_infeasible``): a faster launch on the same track only loads the cart more. Nothing of this
raises: every point carries its status and :func:`why_not_solved` its reason. :meth:`SweepResult.table` is the
trade-off table of ``catapult optimize --sweep``: peak acceleration in g against the target speed, one column per
powered length.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from catapult.contract.model import STANDARD_GRAVITY_MPS2
from catapult.model.parameters import CatapultConfig, with_values
from catapult.optimal_control import progress
from catapult.optimal_control.errors import ProblemError, SolverFailed
from catapult.optimal_control.optimizer import LaunchOptimizer, make_solver, make_transcription, speed_bound
from catapult.optimal_control.problem import DEFAULT_OBJECTIVE, LaunchProblem, Objective
from catapult.optimal_control.result import OptimalLaunch, RawSolution
from catapult.optimal_control.solver import Solver, SolverChoice
from catapult.optimal_control.stability import check_rk4_steps
from catapult.optimal_control.transcription import Transcription, TranscriptionChoice

__all__ = ["BUDGET_FACTOR", "BUDGET_MIN_ITERATIONS", "DIVERGED_MULTIPLIER", "FALLBACK_BUDGET_ITERATIONS",
           "INFEASIBLE_TARGET", "LIKELY_INFEASIBLE", "OVER_BUDGET", "SKIPPED", "SQP_HANDOVER_ITERATIONS", "SweepPoint",
           "SweepResult",
           "parse_sweep_spec", "predicted_start", "solve_order", "sweep", "why_not_solved"]

#: The iteration budget of a point after the first: this many times the first (cold) solve's iterations ...
BUDGET_FACTOR = 3
#: ... and at least this many iterations, by solver (IPOPT, fatrop; the SQP's is :data:`SQP_HANDOVER_ITERATIONS`).
BUDGET_MIN_ITERATIONS: dict[SolverChoice, int] = {SolverChoice.IPOPT: 40, SolverChoice.FATROP: 40}
#: The SQP's budget of a point after the first, whatever the first took: past it IPOPT takes over on the same NLP
#: from the SQP's last iterate (:data:`FALLBACK_BUDGET_ITERATIONS`). From a neighbour the SQP takes 3-4
#: iterations; near the limits of the track its convergence turns linear (21 and 22 m/s on the default catapult,
#: about 60 iterations: the objective converged by the 11th, the dual residual shrinking by 0.87 an iteration),
#: and IPOPT then needs about 20 whether it starts after 8 SQP iterations or after 21: handing over after 8 took
#: the two points 3.8-3.9 s of CPU against 4.6-5.3 s after 21 (``benchmarks/README.md``).
SQP_HANDOVER_ITERATIONS = 8
#: IPOPT's budget when it takes over a point the SQP did not solve within its own (a sweep with the SQP): from
#: the SQP's last iterate IPOPT finishes the hardest reachable targets of the default track (21 and 22 m/s) in
#: 7-10 iterations, while proving the next one infeasible takes it hundreds (270 at 23 m/s, N = 100, cold).
FALLBACK_BUDGET_ITERATIONS = 40
#: Status of a point stopped at its iteration budget.
OVER_BUDGET = "iteration_budget"
#: Status of a point rejected by the reachability bound.
INFEASIBLE_TARGET = "infeasible_target"
#: Status of a point above a locally infeasible target of the same length (not solved).
SKIPPED = "skipped"
#: Status of a point whose SQP iterate's multipliers diverged within its budget (:data:`DIVERGED_MULTIPLIER`; the
#: SQP is stopped there): its QPs' linearised constraints had turned inconsistent, the SQP's sign of a locally
#: infeasible target. IPOPT does not take it over (from there it stopped at its own budget too: 23 m/s on the
#: default track, N = 100).
LIKELY_INFEASIBLE = "likely_infeasible"
#: A multiplier of the scaled NLP larger than this in magnitude has diverged. At an optimum of the default
#: catapult they stay below 100 (at 21 m/s, where the SQP crawls, 95); at 23 m/s, which IPOPT proves locally
#: infeasible (204 iterations, N = 100, cold), the SQP's reach 1e13 within its budget.
DIVERGED_MULTIPLIER = 1e6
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
        The solver's status, ``"infeasible_target"``, ``"iteration_budget"``, ``"likely_infeasible"`` or
        ``"skipped"``.
    success : bool
        Solved.
    peak_accel_mps2, peak_accel_g : float
        Peak along-track acceleration [m/s^2, g].
    release_time_s, release_position_m, energy_J, min_gap_m : float
        Of the solution.
    iterations : int
        Solver iterations, a cold retry included (0 when not solved).
    solve_time_s : float
        Solver wall time [s].
    warm_start : bool
        Started from a neighbour's solution.
    reachable_bound_mps : float
        The point mass's bound for this length [m/s]: :func:`catapult.model.point_mass.stoppable_speed_bound` with
        the braking phase, :func:`catapult.model.point_mass.reachable_speed_bound` without.
    iteration_budget : int
        The iterations this point was allowed (0: the solver's own ``max_iterations``, for the first solve).
    solver : str
        The solver that produced the point: the sweep's (``"sqp"``, ``"ipopt"``, ...), or ``"sqp, then ipopt"``
        when IPOPT took over a point the SQP did not solve within its budget (``""`` when not solved at all).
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
    iteration_budget: int = 0
    solver: str = ""


@dataclass(frozen=True)
class SweepResult:
    """All points of a sweep.

    Attributes
    ----------
    points : tuple of SweepPoint
        Length-major, speeds in the order given (not the order solved, :func:`solve_order`).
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
                elif p.status == OVER_BUDGET:
                    cells.append("over budget")
                elif p.status == LIKELY_INFEASIBLE:
                    cells.append("infeasible?")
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
        return (f"unreachable: above the release speed bound {point.reachable_bound_mps:.4g} m/s of this length "
                "(the point mass under the motor's force and power limits, and with braking the brake's force limit "
                "over the track left)")
    if point.status == SKIPPED:
        return ("skipped: a lower target on this length was locally infeasible (or likely so) or over its iteration "
                "budget")
    if point.status == LIKELY_INFEASIBLE:
        return (f"likely infeasible: after {point.iterations} of its {point.iteration_budget} iterations the SQP's "
                f"multipliers diverged (above {DIVERGED_MULTIPLIER:g}): its QPs' linearised constraints are "
                "inconsistent, as near a target this length cannot reach under its limits (not a proof; IPOPT's "
                "certificate costs hundreds of iterations)")
    if point.status == OVER_BUDGET:
        then = (f", then IPOPT's {FALLBACK_BUDGET_ITERATIONS} from the SQP's last iterate"
                if point.solver.endswith("then ipopt") else "")
        return (f"not solved within its budget of {point.iteration_budget} iterations ({BUDGET_FACTOR}x the "
                f"first solve's, the solver's least budget or the SQP's handover{then}): the solver cannot reach "
                "this target from its neighbour, likely near the limit of this length")
    detail = " (locally infeasible)" if point.status == _INFEASIBLE else ""
    return f"failed: the solver stopped with {point.status}{detail} after {point.iterations} iterations"


def _check_range(item: str, name: str, start: float, stop: float, count: int) -> None:
    """Refuse a ``START:STOP:COUNT`` that does not give COUNT distinct values from START up to STOP."""
    single = f"or the single value {name}={start:g}"
    if start > stop:
        raise ProblemError(f"--sweep item '{item}': START {start:g} is above STOP {stop:g}: expected START < STOP "
                           f"({name}={stop:g}:{start:g}:{count} gives these values; a sweep is solved upwards)",
                           field="--sweep")
    if start == stop and count > 1:
        raise ProblemError(f"--sweep item '{item}': START = STOP = {start:g} gives {count} identical points: "
                           f"expected START < STOP, {single}", field="--sweep")
    if start != stop and count == 1:
        raise ProblemError(f"--sweep item '{item}': COUNT 1 gives START {start:g} alone, not STOP {stop:g}: expected "
                           f"COUNT >= 2, {single}", field="--sweep")


def parse_sweep_spec(spec: str) -> dict[str, tuple[float, ...]]:
    """Parse ``"target_speed=12:24:13[,powered_length=6:12:3]"`` (``start:stop:count`` or one value).

    ``START:STOP:COUNT`` gives COUNT evenly spaced values from START to STOP, both included: START < STOP and
    COUNT >= 2 (``START:START:1`` is START alone). A descending range, equal ends with COUNT > 1 (identical
    points) and COUNT 1 between different ends (STOP silently dropped) are refused, naming the item.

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
        if len(parts) == 3:
            _check_range(item, name.strip(), float(parts[0]), float(parts[1]), len(values))
        if any(not v > 0 for v in values):
            raise ProblemError(f"--sweep item '{item}': expected values > 0", field="--sweep")
        out[_SPEC_NAMES[name.strip()]] = values
    return out


def _point(length: float, speed: float, bound: float, result: OptimalLaunch | None, status: str, iterations: int,
           solve_time: float, warm: bool, budget: int = 0, solver: str = "") -> SweepPoint:
    if result is None or not result.success:
        nan = math.nan
        return SweepPoint(length, speed, status, False, nan, nan, nan, nan, nan, nan, iterations, solve_time, warm,
                          bound, budget, solver)
    g = STANDARD_GRAVITY_MPS2
    return SweepPoint(length, speed, status, True, result.peak_accel_mps2, result.peak_accel_mps2 / g,
                      result.release_time_s, result.release_position_m, result.energy_J, result.min_gap_m,
                      iterations, solve_time, warm, bound, budget, solver)


def solve_order(speeds: Sequence[float]) -> list[tuple[float, float | None]]:
    """The order a sweep solves the targets of one length in, each with the neighbour it starts from.

    Increasing speed: the lowest target cold (from the constant-acceleration guess), each next one from its
    lower neighbour's solution. Upward is the cheap direction: a warm start from the next lower target took
    about half the iterations of a cold solve (14-22 against 33 at N = 20), one from the next higher target
    about as many as a cold solve (19-32), so a sweep started in the middle and walked outward costs more.
    Upward also meets the targets the track cannot reach last, where they can be skipped.

    Parameters
    ----------
    speeds : sequence of float
        Target speeds [m/s], any order (duplicates solved once).

    Returns
    -------
    list of (float, float or None)
        ``(target, start)``: ``start`` the target whose solution starts this one, ``None`` for a cold start.
    """
    ordered = sorted({float(v) for v in speeds})
    return [(v, ordered[i - 1] if i else None) for i, v in enumerate(ordered)]


def _extrapolated(newer: np.ndarray, older: np.ndarray, step: float) -> np.ndarray:
    """Multipliers ``newer + step (newer - older)``, keeping ``newer``'s entry where that would change its sign (an
    inequality's multiplier does not cross zero on a straight line; where it does the row changes activity)."""
    out = newer + step * (newer - older)
    flipped = np.sign(out) != np.sign(newer)
    out[flipped] = newer[flipped]
    return out


def predicted_start(optimizer: LaunchOptimizer, problem: LaunchProblem, newer: OptimalLaunch,
                    older: OptimalLaunch | None = None) -> OptimalLaunch:
    """The continuation predictor of a sweep: a start for ``problem`` from the solutions of two lower targets.

    With ``newer`` alone it is ``newer`` itself (the solve time-scales it by the ratio of the targets,
    :meth:`~.nlp.LaunchNLP.time_scaled`). With ``older`` too (targets ``v0 < v1 < v``), the time-scaled ``newer``
    is corrected by the error the same scaling made from ``older`` to ``newer``, extrapolated linearly in the
    target: ``w = S(w1, v / v1) + (v - v1) / (v1 - v0) (w1 - S(w0, v1 / v0))`` (``S`` the time scaling, on the
    scaled decision vector), the multipliers extrapolated on the same line (:func:`_extrapolated`). On the
    default catapult this takes 3 SQP iterations instead of 4 from 14 to 17 m/s (``benchmarks/README.md``).

    Parameters
    ----------
    optimizer : LaunchOptimizer
        The sweep's optimizer (the solutions are of its NLP).
    problem : LaunchProblem
        The next point.
    newer, older : OptimalLaunch
        The solutions of the two targets below ``problem``'s, ``older`` the lower (optional).

    Returns
    -------
    OptimalLaunch
        ``newer``, or a copy of it holding the predicted point as its solution and ``problem`` as its problem
        (a start for :meth:`~.optimizer.LaunchOptimizer.solve`'s ``warm_start``, not a solution).
    """
    v0 = None if older is None else older.problem.target
    v1, v = newer.problem.target, problem.target
    if older is None or not v0 < v1 < v:
        return newer
    step = (v - v1) / (v1 - v0)
    nlp, scales = optimizer.nlp, newer.raw.scales
    # the two solutions in the same (the newer one's) scales before they are combined
    w0, lam_x0, lam_g0 = nlp.rescaled(older.raw.w, older.raw.lam_x, older.raw.lam_g, older.raw.scales, scales)
    error = newer.raw.w - nlp.time_scaled(w0, v1 / v0, scales)
    raw = RawSolution(nlp.time_scaled(newer.raw.w, v / v1, scales) + step * error,
                      _extrapolated(newer.raw.lam_g, lam_g0, step),
                      _extrapolated(newer.raw.lam_x, lam_x0, step), newer.raw.g, scales)
    return dataclasses.replace(newer, raw=raw, problem=problem)


def _diverged(iterate: OptimalLaunch | None) -> bool:
    """Whether a failed solve's last iterate has a multiplier beyond :data:`DIVERGED_MULTIPLIER` (or none finite)."""
    return iterate is not None and progress.multipliers_diverged(iterate.raw.lam_g, iterate.raw.lam_x,
                                                                 DIVERGED_MULTIPLIER)


class _Attempt(NamedTuple):
    """One solve of a sweep point: its result (None when it failed), status, iterations, solve and set-up times
    [s], and a failed solve's last iterate (the fallback solver's start)."""

    result: OptimalLaunch | None
    status: str
    iterations: int
    solve_time_s: float
    setup_time_s: float
    iterate: OptimalLaunch | None = None


def sweep(config: CatapultConfig | None = None, *, target_speeds: Sequence[float],
          powered_lengths: Sequence[float] | None = None,
          objective: dict[Objective | str, float] | Objective | str | None = None,
          transcription: Transcription | TranscriptionChoice | str | None = None,
          solver: Solver | SolverChoice | str | None = None, N: int | None = None,
          skip_above_infeasible: bool = True, iteration_budget: int | None = None,
          on_point: Callable[[int, int, SweepPoint], None] | None = None, **problem_options: Any) -> SweepResult:
    """Solve the launch for every target speed and powered length, re-using one NLP (see the module docstring).

    Parameters
    ----------
    config : CatapultConfig, optional
        The catapult (defaults when omitted).
    target_speeds : sequence of float
        Release speeds [m/s].
    powered_lengths : sequence of float, optional
        Powered lengths [m]; only the configured ``track.powered_length_m`` when omitted.
    skip_above_infeasible : bool
        Record the targets above a locally infeasible or over-budget one (same length) as ``skipped`` instead of
        solving them.
    iteration_budget : int, optional
        Iterations allowed to each solve after a length's first; by default :data:`BUDGET_FACTOR` times the
        first solve's iterations, at least :data:`BUDGET_MIN_ITERATIONS` (the SQP: :data:`SQP_HANDOVER_ITERATIONS`).
    on_point : callable, optional
        Called as ``on_point(done, total, point)`` after each point (solved, failed or skipped), in the order
        solved (:func:`solve_order`), for progress.
    objective, transcription, solver, N, **problem_options
        As for :func:`~.optimizer.optimize`.

    Raises
    ------
    ProblemError
        No target speeds, a bad ``iteration_budget`` or a bad problem option (naming it).
    """
    start = time.perf_counter()
    config = CatapultConfig() if config is None else config
    speeds = tuple(float(v) for v in target_speeds)
    if not speeds:
        raise ProblemError("target_speeds = (): expected at least one speed", field="target_speeds")
    if iteration_budget is not None and (isinstance(iteration_budget, bool) or not isinstance(iteration_budget, int)
                                         or iteration_budget < 1):
        raise ProblemError(f"iteration_budget = {iteration_budget!r}: expected an integer >= 1",
                           field="iteration_budget")
    lengths = tuple(float(v) for v in (powered_lengths if powered_lengths is not None else
                                       [config.track.powered_length_m]))
    base = LaunchProblem(config, target_speed_mps=speeds[0],
                         objective=dict(DEFAULT_OBJECTIVE) if objective is None else objective, **problem_options)
    nominal = base.replace(config=with_values(config, {"track.powered_length_m": lengths[0]}),
                           target_speed_mps=float(np.median(speeds)))
    transcription = make_transcription(transcription, N, nominal)
    chosen = make_solver(solver, transcription)
    fallback = Solver(choice=SolverChoice.IPOPT) if chosen.choice is SolverChoice.SQP else None
    for length in lengths:  # the longest launch of each length (the lowest target) has the longest RK4 steps
        check_rk4_steps(base.replace(config=with_values(config, {"track.powered_length_m": length}),
                                     target_speed_mps=min(speeds)), transcription)
    optimizer = LaunchOptimizer(nominal, transcription, chosen)
    setup = optimizer.setup_time_s
    optimizer._pending_setup = 0.0  # reported once, as the sweep's set-up
    points: dict[tuple[float, float], SweepPoint] = {}
    total = len(lengths) * len(set(speeds))

    def record(length: float, speed: float, point: SweepPoint) -> None:
        points[length, speed] = point
        if on_point is not None:
            on_point(len(points), total, point)

    def attempt(problem: LaunchProblem, warm_start: OptimalLaunch | None, budget: int, solver: Solver | None = None
                ) -> _Attempt:
        """One solve (a failed one keeps its last iterate)."""
        try:
            with contextlib.ExitStack() as stack:
                if budget:  # the SQP's own attempts also stop at diverged multipliers (LIKELY_INFEASIBLE)
                    guard = DIVERGED_MULTIPLIER if solver is None and chosen.choice is SolverChoice.SQP else math.inf
                    stack.enter_context(progress.iteration_budget(budget, max_multiplier=guard))
                result = optimizer.solve(problem, warm_start=warm_start, solver=solver, assess=False)
        except SolverFailed as exc:
            status = OVER_BUDGET if budget and exc.status == progress.USER_STOP else exc.status
            return _Attempt(None, status, exc.iterate.stats.iterations, exc.iterate.stats.solve_time_s, 0.0,
                            exc.iterate)
        return _Attempt(result, result.status, result.stats.iterations, result.stats.solve_time_s,
                        result.stats.setup_time_s)

    for length in lengths:
        cfg = with_values(config, {"track.powered_length_m": length})
        bound = speed_bound(cfg, base.braking)
        solved: dict[float, OptimalLaunch | None] = {}
        stopped: set[float] = set()  # targets locally infeasible or over budget
        budget = 0 if iteration_budget is None else iteration_budget
        first = True
        order = solve_order(speeds)
        below = dict(order)  # each target's lower neighbour
        for speed, neighbour in order:
            problem = base.replace(config=cfg, target_speed_mps=speed)
            if speed - problem.speed_tolerance_mps > bound:
                record(length, speed, _point(length, speed, bound, None, INFEASIBLE_TARGET, 0, 0.0, False))
                continue
            if skip_above_infeasible and any(s < speed for s in stopped):
                record(length, speed, _point(length, speed, bound, None, SKIPPED, 0, 0.0, False))
                continue
            previous = solved.get(neighbour) if neighbour is not None else None
            allowed = 0 if first else budget
            used = chosen.choice.value
            lower = below.get(neighbour) if neighbour is not None else None
            before = solved.get(lower) if lower is not None else None
            predicted = None if previous is None else predicted_start(optimizer, problem, previous, before)
            tries = [attempt(problem, predicted, allowed)]
            warm = previous is not None
            if tries[-1].result is None and previous is not None and tries[-1].status not in (_INFEASIBLE, OVER_BUDGET):
                # a failed warm start (not a certificate, not the budget): once more from the guess
                tries.append(attempt(problem, None, allowed))
                warm = False
            if tries[-1].status == OVER_BUDGET and fallback is not None and _diverged(tries[-1].iterate):
                tries[-1] = tries[-1]._replace(status=LIKELY_INFEASIBLE)
            if tries[-1].result is None and fallback is not None and tries[-1].status not in (_INFEASIBLE,
                                                                                          LIKELY_INFEASIBLE):
                # the SQP did not converge (near the limits its convergence turns linear): IPOPT on the same NLP,
                # from the SQP's last iterate (primal and dual), within its own budget
                iterate = tries[-1].iterate
                start_from = iterate if iterate is not None and np.all(np.isfinite(iterate.raw.w)) else previous
                tries.append(attempt(problem, start_from, 0 if first else FALLBACK_BUDGET_ITERATIONS, fallback))
                used = f"{chosen.choice.value}, then {fallback.choice.value}"
            result, status = tries[-1].result, tries[-1].status
            iterations = sum(t.iterations for t in tries)
            solve_time = sum(t.solve_time_s for t in tries)
            setup += sum(t.setup_time_s for t in tries)
            if first and result is not None and iteration_budget is None:
                budget = (SQP_HANDOVER_ITERATIONS if fallback is not None else
                          max(BUDGET_MIN_ITERATIONS[optimizer.solver.choice], BUDGET_FACTOR * result.stats.iterations))
            first = first and result is None
            record(length, speed, _point(length, speed, bound, result, status, iterations, solve_time, warm, allowed,
                                         used))
            solved[speed] = result
            if status in (_INFEASIBLE, OVER_BUDGET, LIKELY_INFEASIBLE):
                stopped.add(speed)
    ordered = tuple(points[length, speed] for length in lengths for speed in speeds)
    return SweepResult(ordered, speeds, lengths, setup, sum(p.solve_time_s for p in ordered),
                       time.perf_counter() - start, optimizer.transcription.describe(), optimizer.solver.describe())
