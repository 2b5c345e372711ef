"""Solving: a transcribed problem with its solver, built once and re-solved (warm-started) for new numbers.

:class:`LaunchOptimizer` composes the three steps: the declared :class:`~.problem.LaunchProblem`, the
transcription (:class:`~.nlp.LaunchNLP` built from it) and the :class:`~.solver.Solver`. Before every
solve the target is checked against :func:`catapult.model.point_mass.reachable_speed_bound`
(:class:`~.errors.InfeasibleTarget` at once, with both numbers); a solver that does not converge raises
:class:`~.errors.SolverFailed` with its status and the last iterate. :func:`optimize` is the one-call front.
:meth:`LaunchOptimizer.solve_verified` solves, simulates the optimum and re-solves until every path bound holds
in simulation (tightening the violated gap bounds, or refining the mesh).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np

from catapult.contract.enums import coerce
from catapult.model.equilibrium import rest_equilibrium
from catapult.model.parameters import CatapultConfig
from catapult.model.point_mass import reachable_speed_bound, stoppable_speed_bound
from catapult.optimal_control.errors import InfeasibleTarget, ProblemError, SolverFailed
from catapult.optimal_control.guess import initial_guess
from catapult.optimal_control.layouts import PhaseName
from catapult.optimal_control.nlp import LaunchNLP, Scales, Unpacked
from catapult.optimal_control.problem import DEFAULT_OBJECTIVE, ConstraintKind, LaunchProblem, Objective
from catapult.optimal_control.realtime import PreparedUpdate, RealTimeIteration
from catapult.optimal_control.result import (
    ACTIVE_TOLERANCE,
    VERIFIED_TOLERANCE,
    BoundSide,
    OptimalLaunch,
    RawSolution,
    RefinementAction,
    RefinementRound,
    VerifiedLaunch,
    build_result,
    check_tolerance,
    raw_solution,
)
from catapult.optimal_control.solver import (
    Solver,
    SolverChoice,
    SolverStats,
    constraint_violation,
    kkt_residual,
    solver_status,
)
from catapult.optimal_control.stability import check_rk4_steps, stable_steps
from catapult.optimal_control.transcription import (
    DirectCollocation,
    Integration,
    MultipleShooting,
    Transcription,
    TranscriptionChoice,
)
from catapult.simulate.options import AttachmentModel

__all__ = ["DEFAULT_MAX_ROUNDS", "DEFAULT_N", "TIGHTENING_MARGIN", "LaunchOptimizer", "check_start", "check_target",
           "default_solver", "make_solver", "make_transcription", "optimize", "shared_optimizer", "speed_bound"]

#: Powered intervals when neither ``N`` nor a transcription is given. The default transcription is RK4 multiple
#: shooting, one step per interval, solved by the SQP (:func:`default_solver`): at N = 100 its simulated plan
#: keeps the peak acceleration to 0.005 % of the planned one, against 0.03 % for Radau-3 collocation at N = 50
#: (the previous default) and 0.07 % for multiple shooting at N = 50 (``benchmarks/README.md``).
DEFAULT_N = 100

#: Re-solves :meth:`LaunchOptimizer.solve_verified` makes at most by default: a tightening is one cheap warm
#: re-solve, a refinement doubles N (16x the intervals after four), so a few rounds either converge or show
#: that the mesh is far too coarse.
DEFAULT_MAX_ROUNDS = 4
#: A violated gap bound is moved inward by the simulated excess times ``1 + TIGHTENING_MARGIN`` [-]: the tenth
#: more covers the change of the discretisation error itself when the optimum moves with the bound.
TIGHTENING_MARGIN = 0.1
#: The problem's own bound each side of a violated gap check tightens (a field of :class:`LaunchProblem`).
_GAP_FIELDS = {BoundSide.LOWER: "min_gap_m", BoundSide.UPPER: "max_gap_m"}

_HINTS = {
    "Infeasible_Problem_Detected": "the constraints cannot all hold at this target: relax the gap bounds or the "
                                   "motor limits, or choose a target speed the launch can reach (too high for "
                                   "the limits, or too low to release at: the UAV's own thrust already moves the "
                                   "pair)",
    "Maximum_Iterations_Exceeded": "raise Solver.max_iterations, or start from a nearby solution",
    "Restoration_Failed": "the solver could not regain feasibility: the target may be out of reach of the "
                          "gap, hook or acceleration limits",
}


@functools.lru_cache(maxsize=64)
def speed_bound(config: CatapultConfig, braking: bool) -> float:
    """The point mass's bound of the release speed [m/s]: :func:`~catapult.model.point_mass.stoppable_speed_bound`
    with the braking phase (the cart must also stop in the track left), else
    :func:`~catapult.model.point_mass.reachable_speed_bound`. Kept for the configurations last used (every solve and
    real-time step checks its target: a controller re-planning at a high rate need not redo the bisection).

    Parameters
    ----------
    config : CatapultConfig
        The catapult.
    braking : bool
        Whether the launch includes the braking phase.
    """
    return stoppable_speed_bound(config) if braking else reachable_speed_bound(config)


def check_target(problem: LaunchProblem) -> float:
    """Raise :class:`InfeasibleTarget` when the target is above :func:`speed_bound`; return the bound.

    Parameters
    ----------
    problem : LaunchProblem
        Its target (less its tolerance) is compared with the bound of its configuration (and its braking flag).
    """
    bound = speed_bound(problem.config, problem.braking)
    if problem.target - problem.speed_tolerance_mps > bound:
        raise InfeasibleTarget(problem.target, bound, problem.config.track.powered_length_m, braking=problem.braking)
    return bound


def check_start(problem: LaunchProblem) -> None:
    """Raise :class:`ProblemError` (field ``min_gap_m`` or ``max_gap_m``) when the cart's rest gaps are outside
    the problem's gap bounds: every launch starts at rest (:func:`catapult.model.equilibrium.rest_equilibrium`),
    so no launch can start within them. The solvers would only find it out slowly (IPOPT after tens of
    iterations; the SQP's QPs are then infeasible from the first and its iterates crawl).

    Parameters
    ----------
    problem : LaunchProblem
        Its gap bounds are compared with the rest gaps of its configuration.
    """
    gaps = rest_equilibrium(problem.config).gaps
    if gaps is None:  # pragma: no cover - rest_equilibrium always reports the gaps
        return
    low, high = float(np.min(gaps)), float(np.max(gaps))
    bounds = f"[{problem.min_gap_m * 1e3:.4g}, {problem.max_gap_m * 1e3:.4g}] mm"
    if low < problem.min_gap_m:
        raise ProblemError(f"min_gap_m = {problem.min_gap_m!r}: the cart rests on gaps down to {low * 1e3:.4g} mm, "
                           f"outside {bounds}, and every launch starts at rest; expected min_gap_m <= {low:.4g}",
                           field="min_gap_m")
    if high > problem.max_gap_m:
        raise ProblemError(f"max_gap_m = {problem.max_gap_m!r}: the cart rests on gaps up to {high * 1e3:.4g} mm, "
                           f"outside {bounds}, and every launch starts at rest; expected max_gap_m >= {high:.4g}",
                           field="max_gap_m")


def make_transcription(transcription: Transcription | TranscriptionChoice | str | None, N: int | None,
                       problem: LaunchProblem | None = None) -> Transcription:
    """A transcription from an instance, a :class:`TranscriptionChoice` (or its name) or None (RK4 multiple
    shooting; Radau collocation for a ``problem`` on the two-body model, see below).

    Parameters
    ----------
    transcription : Transcription, TranscriptionChoice, str or None
        What to make.
    N : int or None
        Powered intervals (:data:`DEFAULT_N` when None); must match an instance's.
    problem : LaunchProblem, optional
        The problem to be solved. On the two-body model (:attr:`~.problem.LaunchProblem.model`) None means
        Radau collocation (degree 3, solved by IPOPT): A-stable and stiffly accurate, its stage is three
        evaluations of ``two_body_ode`` whatever the hook's stiffness, while RK4 must take the steps per interval
        that the hook's 83 Hz mode needs (:func:`~.stability.stable_steps`: 3 at N = 100, 8 at N = 30), nested
        into one stage whose exact Hessian grows with them (``benchmarks/README.md``: the two-body RK4 NLP at
        N = 100 did not build and solve in 15 min where Radau at N = 20 takes 10 s). RK4 multiple shooting asked
        for on that model takes those steps. On the rigid model: RK4 with one step, as without ``problem``
        (a mesh too coarse is refused by :func:`~.stability.check_rk4_steps`, naming the N that would do).
    """
    if isinstance(transcription, DirectCollocation | MultipleShooting):
        if N is not None and N != transcription.N:
            raise ProblemError(f"N = {N!r}: the transcription given has N = {transcription.N}", field="N")
        return transcription
    two_body = problem is not None and problem.model is AttachmentModel.TWO_BODY
    default = TranscriptionChoice.RADAU if two_body else TranscriptionChoice.MULTIPLE_SHOOTING
    choice = coerce(TranscriptionChoice, transcription or default, field="transcription", error=ProblemError)
    N = DEFAULT_N if N is None else N
    if two_body and choice is TranscriptionChoice.MULTIPLE_SHOOTING:
        return choice.make(N, steps=stable_steps(problem, N))
    return choice.make(N)


def default_solver(transcription: Transcription | None = None) -> SolverChoice:
    """The solver used when none is named: the SQP for RK4 multiple shooting, IPOPT otherwise.

    The SQP (:mod:`~.sqp`) exploits the stage structure of RK4 multiple shooting and converges in about 5
    iterations where IPOPT takes 20-25 (``benchmarks/README.md``); it does not take collocation, and with CVODES
    in the stages its exact Hessian is an integrator's second-order sensitivities, which IPOPT handles as well.

    Parameters
    ----------
    transcription : Transcription, optional
        The transcription to be solved (the default one, RK4 multiple shooting, when None).
    """
    if transcription is None or (isinstance(transcription, MultipleShooting)
                                 and transcription.integration is Integration.RK4):
        return SolverChoice.SQP
    return SolverChoice.IPOPT


def make_solver(solver: Solver | SolverChoice | str | None, transcription: Transcription | None = None) -> Solver:
    """A :class:`Solver` from an instance, a :class:`SolverChoice` (or its name) or None
    (:func:`default_solver` for ``transcription``).

    Parameters
    ----------
    solver : Solver, SolverChoice, str or None
        What to make.
    transcription : Transcription, optional
        What it will solve (chooses the default).
    """
    if isinstance(solver, Solver):
        return solver
    return Solver(choice=default_solver(transcription) if solver is None else solver)


class LaunchOptimizer:
    """A launch problem transcribed and handed to a solver, ready to be solved again and again.

    Parameters
    ----------
    problem : LaunchProblem, optional
        The problem the NLP is built for (defaults); later solves may pass any problem with the same
        ``braking`` flag.
    transcription : Transcription, optional
        ``MultipleShooting(N=DEFAULT_N)`` (RK4) by default.
    solver : Solver, optional
        :func:`default_solver` for the transcription by default (the SQP for RK4 multiple shooting).
    threads : int, optional
        Threads evaluating the stage functions (see :class:`~.nlp.LaunchNLP`).

    Attributes
    ----------
    nlp : LaunchNLP
        The transcribed NLP.
    setup_time_s : float
        Building the NLP and the cold-start solver [s].
    """

    def __init__(self, problem: LaunchProblem | None = None, transcription: Transcription | None = None,
                 solver: Solver | None = None, *, threads: int | None = None) -> None:
        start = time.perf_counter()
        self.problem = LaunchProblem() if problem is None else problem
        self.transcription = (make_transcription(None, None, self.problem) if transcription is None
                              else transcription)
        self.solver = make_solver(solver, self.transcription)
        self.solver.check_transcription(self.transcription)
        check_rk4_steps(self.problem, self.transcription)
        self.nlp = LaunchNLP(self.problem, self.transcription, threads=threads, compiled=self.solver.compiled,
                             assembled=self.solver.assembles_derivatives)
        # the solver Functions on this NLP by (solver, warm-start options): this optimizer's cold one now, the
        # others (its warm one, another solver's for solve(solver=...)) on first use
        self._functions = {(repr(self.solver), False): self.solver.build(self.nlp)}
        self._rti: RealTimeIteration | None = None  # the real-time step's functions, built on first use
        self.setup_time_s = time.perf_counter() - start
        self._pending_setup = self.setup_time_s

    def _function(self, warm: bool, solver: Solver | None = None) -> ca.Function:
        """The solver Function of ``solver`` (this optimizer's by default) on this NLP, built on first use."""
        solver = self.solver if solver is None else solver
        warm = warm and solver.warm_options
        key = (repr(solver), warm)
        if key not in self._functions:
            if solver.assembles_derivatives != self.nlp.assembled:
                raise ProblemError(f"solver = {solver.choice.value!r}: this NLP was built for "
                                   f"{self.solver.choice.value}, whose derivatives {solver.choice.value} cannot take "
                                   "(fatrop assembles its own); build an optimizer for it", field="solver")
            solver.check_transcription(self.transcription)
            start = time.perf_counter()
            self._functions[key] = solver.build(self.nlp, warm=warm)
            self._pending_setup += time.perf_counter() - start
        return self._functions[key]

    def solve(self, problem: LaunchProblem | None = None, *, warm_start: OptimalLaunch | None = None,
              initial: Unpacked | None = None, raise_on_failure: bool = True,
              active_tolerance: float = ACTIVE_TOLERANCE, solver: Solver | None = None,
              scales: Scales | None = None, assess: bool = True) -> OptimalLaunch:
        """Solve ``problem`` (the one the NLP was built for by default), in its own variable scales.

        Parameters
        ----------
        problem : LaunchProblem, optional
            Any problem with the NLP's ``braking`` flag: other targets, lengths, limits, masses, weights.
        warm_start : OptimalLaunch, optional
            A solution of this optimizer: its primal and dual values start the solver, with the solver's
            warm-start options (:class:`~.solver.Solver`). For a higher target speed the primal values are
            first time-scaled by the ratio of the targets (:meth:`~.nlp.LaunchNLP.time_scaled`): a faster launch
            is a shorter one, and the stretched optimum starts closer to it; for a lower one they are taken as they
            are, since shrinking the speed stretches the launch past the bounds the old optimum already holds
            (the iteration counts of both choices are in ``benchmarks/README.md``).
        initial : Unpacked, optional
            Trajectories in physical units to start a cold solve from instead of the constant-acceleration
            guess (:func:`~.guess.initial_guess`): the shapes of :meth:`~.nlp.LaunchNLP.unpack` of this NLP
            (for instance another solver's or another run's solution, or a simulated launch sampled at the nodes
            and the collocation times :meth:`~.nlp.LaunchNLP.helper_times`; with Radau points the last
            collocation state of an interval is the next node's, and the two must agree). Every field is checked
            (``ProblemError`` naming it). Not together with ``warm_start``.
        raise_on_failure : bool
            Raise :class:`SolverFailed` when the solver does not converge (otherwise return the iterate).
        active_tolerance : float
            Tolerance of the active set on the scaled rows.
        solver : Solver, optional
            Another solver on this optimizer's NLP (built once and kept): IPOPT on the SQP's multiple-shooting NLP
            (a sweep's fallback, :func:`~.sweep.sweep`), or the SQP on IPOPT's; not fatrop, whose NLP differs.
        scales : Scales, optional
            The variable scales of this solve: ``Scales.for_problem(problem)`` by default, whatever problem the
            optimizer was built for (the scales are a part of the NLP's parameters, :meth:`~.nlp.LaunchNLP.parameters`).
            A ``warm_start`` in other scales is rescaled to them (:meth:`~.nlp.LaunchNLP.rescaled`); the result
            carries them (``result.raw.scales``).
        assess : bool
            Compute the KKT residual of the result (:attr:`~.solver.SolverStats.kkt_residual`, on the assembled
            NLP; a sweep, which does not report it, skips it).

        Raises
        ------
        InfeasibleTarget
            Before solving, when the target is above the reachable bound.
        SolverFailed
            When the solver does not converge; ``iterate`` holds its last point.
        ProblemError
            A ``solver`` that cannot solve this NLP (field ``solver``), or ``scales`` that are not a
            :class:`~.nlp.Scales` of this NLP's model (field ``scales``).
        """
        problem = self.problem if problem is None else problem
        warm = warm_start is not None
        if warm and initial is not None:
            raise ProblemError("initial: a solve starts from warm_start or from initial, not both", field="initial")
        scales = self._scales(problem, scales)
        args = self._arguments(problem, scales, warm_start)
        if initial is not None:
            args["x0"] = self._start_from(initial, scales)
        elif not warm:
            args["x0"] = initial_guess(self.nlp, problem, scales)
        result = self._run(self._function(warm, solver), problem, args, scales, warm, active_tolerance, solver,
                           assess=assess)
        if not result.stats.success and raise_on_failure:
            raise SolverFailed(result.stats.return_status, result, _HINTS.get(result.stats.return_status, ""))
        return result

    def update(self, problem: LaunchProblem | None = None, previous: OptimalLaunch | None = None, *,
               steps: int = 1, active_tolerance: float = ACTIVE_TOLERANCE, assess: bool = True) -> OptimalLaunch:
        """A real-time update: ``steps`` full SQP steps on ``problem`` from the optimum ``previous``.

        The real-time iteration of nonlinear model-predictive control: the QP of each step is built at the
        previous primal-dual point (time-scaled by the ratio of the targets for a faster launch, as
        :meth:`solve` does), taken whole (no line search: near an optimum the full step is what converges
        quadratically), and the point it reaches is returned whatever its accuracy. Each step is the preparation
        and the feedback of :mod:`~.realtime` (:meth:`prepare`, :meth:`~.realtime.PreparedUpdate.feedback`), and
        before each step the point is checked as ``sqpmethod`` checks its iterates (the largest bound or row
        violation below the solver's tolerance and the Lagrangian's gradient below the dual tolerance): an update
        from a point that already solves ``problem`` takes no step (``stats.iterations`` 0). The steps stay in
        the scales of ``previous`` (``previous.raw.scales``: a new target has other scales,
        :meth:`~.nlp.Scales.for_problem`, but the linearisation holds in the point's own), and so does the result.

        Its accuracy is in the result's statistics: :attr:`~.solver.SolverStats.constraint_violation` (the largest
        bound or row violation of the scaled NLP) and :attr:`~.solver.SolverStats.kkt_residual`;
        ``stats.success`` says whether the point reached meets the solver's tolerances (``return_status``
        ``Solve_Succeeded``, otherwise ``Maximum_Iterations_Exceeded``, or ``QP_failed: <HPIPM's status>`` with the
        point before the failed step). The converged optimum is one call away:
        ``optimizer.solve(problem, warm_start=updated)``. Updates chain: the result of one is the ``previous`` of
        the next (a controller re-planning every sample, a sweep walking its points).

        Parameters
        ----------
        problem : LaunchProblem, optional
            The new problem (the one the NLP was built for by default): other targets, lengths, limits,
            masses, weights, with the NLP's ``braking`` flag.
        previous : OptimalLaunch
            An optimum (or an update) of this optimizer: its primal and dual values are the starting point.
        steps : int
            SQP steps at most (>= 1); each one solves one structured QP.
        active_tolerance : float
            Tolerance of the active set on the scaled rows.
        assess : bool
            Evaluate the KKT residual at the point reached (the NLP's gradient and Jacobian once more, about 10 ms
            at N = 100); False leaves ``stats.kkt_residual`` None in a loop that needs only the violation, which is
            read from the rows at the point either way (``stats.success`` then says only that the violation is
            within the tolerance).

        Raises
        ------
        ProblemError
            When the optimizer's solver is not the SQP (field ``solver``), ``previous`` is missing or not a
            solution of this optimizer, or ``steps`` is not an integer >= 1.
        InfeasibleTarget
            Before the step, when the target is above the reachable bound.
        """
        self._check_sqp()
        if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 1:
            raise ProblemError(f"steps = {steps!r}: expected an integer >= 1", field="steps")
        self._check_previous(previous)
        problem = self.problem if problem is None else problem
        scales = previous.raw.scales
        args = self._arguments(problem, scales, previous, field="previous")
        iteration = self._real_time()
        start = time.perf_counter()
        point = RawSolution(args["x0"], args["lam_g0"], args["lam_x0"], previous.raw.g, scales)
        run = iteration.run(point, args, int(steps))
        solve_time = time.perf_counter() - start
        return self._finish(problem, run.solution, args, scales, self.solver, solve_time, run.steps, run.status,
                            run.success, True, active_tolerance, assess)

    def _scales(self, problem: LaunchProblem, scales: Any) -> Scales:
        """``scales``, or the problem's own (:meth:`~.nlp.Scales.for_problem`) when None; ProblemError (field
        ``scales``) unless a :class:`~.nlp.Scales` of this NLP's size."""
        if scales is None:
            return Scales.for_problem(problem)
        if not isinstance(scales, Scales):
            raise ProblemError(f"scales = {type(scales).__name__}: expected a Scales (Scales.for_problem)",
                               field="scales")
        size = scales.vector().size
        if size != self.nlp.n_scales:
            raise ProblemError(f"scales has {size} entries: expected {self.nlp.n_scales} (the scales of a problem "
                               f"on the {self.nlp.model.value} model)", field="scales")
        return scales

    def _arguments(self, problem: LaunchProblem, scales: Scales, warm_start: OptimalLaunch | None, *,
                   field: str = "warm_start") -> dict[str, Any]:
        """The solver's arguments for ``problem`` in ``scales``: bounds, parameters and, from ``warm_start`` (the
        argument ``field``), the start, rescaled from the warm start's scales."""
        self.nlp.check_compatible(problem)
        check_target(problem)
        check_start(problem)
        check_rk4_steps(problem, self.transcription)
        lbx, ubx, lbg, ubg = self.nlp.bounds(problem, scales)
        args: dict[str, Any] = {"lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg,
                                "p": self.nlp.parameters(problem, scales)}
        if warm_start is not None:
            raw = warm_start.raw
            if raw.w.size != self.nlp.n_w:
                raise ProblemError(f"{field} has {raw.w.size} variables: expected {self.nlp.n_w} "
                                   "(a solution of this optimizer)", field=field)
            factor = problem.target / warm_start.problem.target
            w = self.nlp.time_scaled(raw.w, factor, raw.scales) if factor > 1.0 else raw.w
            x0, lam_x0, lam_g0 = self.nlp.rescaled(w, raw.lam_x, raw.lam_g, raw.scales, scales)
            args.update(x0=x0, lam_g0=lam_g0, lam_x0=lam_x0)
        return args

    def _run(self, fn: ca.Function, problem: LaunchProblem, args: dict[str, Any], scales: Scales, warm: bool,
             active_tolerance: float, solver: Solver | None = None, *, assess: bool = True) -> OptimalLaunch:
        """Call the solver ``fn`` (of ``solver``, this optimizer's by default) with ``args`` (in ``scales``) and make
        the result, with its statistics (the KKT residual unless ``assess`` is False)."""
        solver = self.solver if solver is None else solver
        start = time.perf_counter()
        solution = fn(**args)
        solve_time = time.perf_counter() - start
        raw_stats = fn.stats()
        return self._finish(problem, solution, args, scales, solver, solve_time, int(raw_stats.get("iter_count", -1)),
                            solver_status(raw_stats), bool(raw_stats.get("success", False)), warm, active_tolerance,
                            assess)

    def _finish(self, problem: LaunchProblem, solution: dict[str, Any], args: dict[str, Any], scales: Scales,
                solver: Solver, solve_time: float, iterations: int, status: str | None, success: bool | None,
                warm: bool, active_tolerance: float, assess: bool) -> OptimalLaunch:
        """The result of a solver's ``solution`` to ``problem`` with the arguments ``args`` (in ``scales``), and its
        statistics; ``status`` and ``success`` None: a real-time step's, decided here from the tolerances it
        reached."""
        setup, self._pending_setup = self._pending_setup, 0.0
        bounds = (args["lbx"], args["ubx"], args["lbg"], args["ubg"])
        kkt = violation = None
        if self.nlp.assembled:
            violation = constraint_violation(solution, bounds)
            if assess:
                kkt = kkt_residual(self.nlp, solution, bounds, args["p"])
        if success is None:  # judged with the tolerances of the real-time iteration's own convergence test
            rti = self._real_time()
            success = violation is not None and violation < rti.tol_pr and (kkt is None or kkt < rti.tol_du)
            status = "Solve_Succeeded" if success else "Maximum_Iterations_Exceeded"
        stats = SolverStats(solver.choice.value, setup, solve_time, iterations, str(status), bool(success), warm, kkt,
                            violation)
        return build_result(self.nlp, problem, raw_solution(solution, scales), stats,
                            transcription=self.transcription.describe(), solver=solver.describe(),
                            active_tolerance=active_tolerance, bounds=bounds)

    def prepare(self, previous: OptimalLaunch, problem: LaunchProblem | None = None) -> PreparedUpdate:
        """The preparation phase of a real-time step from ``previous``: the QP's linearisation, before the new
        numbers are known (:mod:`~.realtime`); ``prepare(previous, problem).feedback(problem)`` is
        ``update(problem, previous)``'s step. It is in the scales of ``previous`` (``previous.raw.scales``), and so
        is the feedback's result.

        Parameters
        ----------
        previous : OptimalLaunch
            An optimum (or an update, or a feedback) of this optimizer.
        problem : LaunchProblem, optional
            The problem expected next, when it is known in advance (a planned change of target): for a faster
            target the point is first time-scaled by the ratio of the targets, as :meth:`update` does (the
            stretched optimum is closer to the new one). Without it the linearisation is at ``previous`` as it
            is. Either way :meth:`~.realtime.PreparedUpdate.feedback` takes any problem with the same model
            parameters and weights.

        Raises
        ------
        ProblemError
            When the optimizer's solver is not the SQP (field ``solver``), or ``previous`` is missing or not a
            solution of this optimizer (field ``previous``).
        """
        self._check_sqp()
        self._check_previous(previous)
        iteration = self._real_time()
        start = time.perf_counter()
        raw = previous.raw
        p = self.nlp.parameters(previous.problem, raw.scales)
        if problem is not None and problem.target > previous.problem.target:
            raw = dataclasses.replace(raw, w=self.nlp.time_scaled(raw.w, problem.target / previous.problem.target,
                                                                  raw.scales))
        data = iteration.linearise(raw, p)
        return PreparedUpdate(previous, time.perf_counter() - start, self, raw, p, data)

    def _check_sqp(self) -> None:
        """Refuse a real-time step of another solver than the SQP."""
        if self.solver.choice is not SolverChoice.SQP:
            raise ProblemError(f"solver = {self.solver.choice.value!r}: a real-time update takes SQP steps; build "
                               "the optimizer with Solver(choice='sqp') and multiple shooting", field="solver")

    def _check_previous(self, previous: Any) -> None:
        """Refuse a real-time step from something that is not a solution of this NLP."""
        if not isinstance(previous, OptimalLaunch):
            raise ProblemError(f"previous = {type(previous).__name__}: expected an OptimalLaunch of this optimizer "
                               "(from solve or update)", field="previous")
        if previous.raw.w.size != self.nlp.n_w:
            raise ProblemError(f"previous has {previous.raw.w.size} variables: expected {self.nlp.n_w} "
                               "(a solution of this optimizer)", field="previous")

    def _real_time(self) -> RealTimeIteration:
        """The real-time iteration's functions on this NLP, built on first use."""
        if self._rti is None:
            start = time.perf_counter()
            self._rti = RealTimeIteration(self.nlp, self.solver)
            self._pending_setup += time.perf_counter() - start
        return self._rti

    def _real_time_result(self, problem: LaunchProblem, solution: dict[str, Any], args: dict[str, Any],
                          scales: Scales, solve_time: float, status: str | None, assess: bool) -> OptimalLaunch:
        """The result of a feedback step (:meth:`~.realtime.PreparedUpdate.feedback`)."""
        return self._finish(problem, solution, args, scales, self.solver, solve_time, 1, status,
                            None if status is None else False, True, ACTIVE_TOLERANCE, assess)

    def solve_verified(self, problem: LaunchProblem | None = None, *, tolerance: float = VERIFIED_TOLERANCE,
                       max_rounds: int = DEFAULT_MAX_ROUNDS, integrator: Any = None,
                       on_round: Callable[[RefinementRound], None] | None = None) -> VerifiedLaunch:
        """Solve ``problem``, simulate the optimum, and re-solve until every path bound holds in simulation.

        The optimum holds its path bounds at the transcription's points only; between them the discretisation
        error can take the simulated plan beyond a bound (:meth:`~.result.OptimalLaunch.verify`). Each round
        takes the violations beyond ``tolerance`` (:meth:`~.result.Verification.violations`, always against the
        declared bounds) and

        * **tightens** every violated gap bound (``min_gap_m``, ``max_gap_m``, either phase) by its simulated
          excess times ``1 + TIGHTENING_MARGIN`` and re-solves this optimizer's NLP, warm-started from the
          previous optimum. This comes first because it is cheap: the bounds are bounds of the same NLP, so
          the solver instance is reused and a warm re-solve takes a few iterations; it is exact for a smooth
          discretisation error that stays the same when the optimum moves with the bound, and conservative
          (the simulated gap lands inside the declared bound) when the error shrinks as it moves. Only the gap
          bounds are tightened: they are the problem's own numbers and do not enter the simulation, while the
          motor's and the UAV's limits are the catapult's configuration, which the plan is simulated with;
        * otherwise (the UAV acceleration, hook force, power, thrust or the reported peak acceleration beyond
          its bound, none of them a bound of the problem to move) **refines** the mesh: doubles ``N`` and the
          braking intervals, a new NLP and solver started from the previous optimum resampled onto it. The
          tightenings made so far are kept: made for the coarser mesh's larger error, they keep the bound
          with a margin on the finer one.

        It stops when every bound holds or after ``max_rounds`` re-solves; the result says which
        (:attr:`~.result.VerifiedLaunch.verified`).

        A method of the optimizer rather than an option of :func:`optimize`: the tightening rounds re-solve this
        optimizer's NLP with its solver, and what comes back (the rounds, the final verification) is not an
        :class:`OptimalLaunch`.

        Parameters
        ----------
        problem : LaunchProblem, optional
            The declared problem (the one the NLP was built for by default).
        tolerance : float
            Relative tolerance of a verified bound [-] (:data:`~.result.VERIFIED_TOLERANCE`, 0.05 %).
        max_rounds : int
            Re-solves at most (>= 0; 0 only verifies).
        integrator : IntegratorKind or str, optional
            The simulation's integrator (``cvodes`` by default).
        on_round : callable, optional
            Called with each :class:`~.result.RefinementRound` as it completes (progress).

        Raises
        ------
        ProblemError
            A bad ``tolerance`` or ``max_rounds`` (naming it), or a tightening that leaves no gap between the
            bounds.
        InfeasibleTarget, SolverFailed
            As :meth:`solve`, for any of the solves.
        """
        if isinstance(max_rounds, bool) or not isinstance(max_rounds, int) or max_rounds < 0:
            raise ProblemError(f"max_rounds = {max_rounds!r}: expected an integer >= 0", field="max_rounds")
        tolerance = check_tolerance(tolerance)
        declared = self.problem if problem is None else problem
        result = self.solve(declared)
        check = result.verify(integrator, against=declared)
        violated = check.violations(tolerance)
        first, rounds, optimizer, current = check, [], self, declared
        while violated and len(rounds) < max_rounds:
            gaps = [c for c in violated if c.kind is ConstraintKind.GAP]
            changes: dict[str, tuple[float, float]] = {}
            if gaps:
                action = RefinementAction.TIGHTEN
                for c in gaps:  # both phases may violate one bound: the larger excess decides
                    name = _GAP_FIELDS[c.side]
                    old = getattr(current, name)
                    step = c.excess * (1.0 + TIGHTENING_MARGIN) * (1.0 if c.side is BoundSide.LOWER else -1.0)
                    if name not in changes or abs(step) > abs(changes[name][1] - old):
                        changes[name] = (old, old + step)
                try:
                    current = current.replace(**{name: new for name, (_, new) in changes.items()})
                except ProblemError as exc:
                    raise ProblemError(f"tightening the violated gap bounds ({', '.join(c.describe() for c in gaps)}"
                                       f") leaves no admissible gap: {exc}", field=exc.field) from None
                result = optimizer.solve(current, warm_start=result)
            else:
                action = RefinementAction.REFINE
                old_t = optimizer.transcription
                finer = dataclasses.replace(old_t, N=2 * old_t.N, braking_intervals=2 * old_t.braking_intervals)
                changes = {"N": (old_t.N, finer.N),
                           "braking_intervals": (old_t.braking_intervals, finer.braking_intervals)}
                coarse = optimizer.nlp
                optimizer = LaunchOptimizer(current, finer, optimizer.solver)
                start = _resampled(coarse.unpack(result.raw.w, result.raw.scales), optimizer.nlp, coarse)
                result = optimizer.solve(current, initial=start)
            check = result.verify(integrator, against=declared)
            rounds.append(RefinementRound(len(rounds) + 1, violated, action, changes, result, check))
            if on_round is not None:
                on_round(rounds[-1])
            violated = check.violations(tolerance)
        return VerifiedLaunch(declared, result, check, first, tuple(rounds), tolerance)

    def _start_from(self, initial: Unpacked, scales: Scales) -> np.ndarray:
        """The decision vector of ``initial`` in ``scales``, each field checked against this NLP's.

        With :attr:`~.nlp.LaunchNLP.shared_nodes` (Radau collocation) a node's state after the first and the last
        collocation state before it are one variable, so they must agree.
        """
        if not isinstance(initial, Unpacked):
            raise ProblemError(f"initial = {type(initial).__name__}: expected an Unpacked (LaunchNLP.unpack)",
                               field="initial")
        expected = self.nlp.unpack(np.zeros(self.nlp.n_w), scales)
        where = f"for this NLP ({self.transcription.describe()}, braking = {self.nlp.braking})"
        arrays: dict[str, np.ndarray] = {}
        for name in ("powered_z", "thrust_rate", "powered_helpers", "braking_z", "brake_force", "braking_helpers"):
            want = np.shape(getattr(expected, name))
            try:
                value = np.asarray(getattr(initial, name), dtype=float)
            except (TypeError, ValueError):
                raise ProblemError(f"initial.{name} = {getattr(initial, name)!r}: expected an array of numbers of "
                                   f"shape {want} {where}", field=f"initial.{name}") from None
            if value.shape != want and not (value.size == 0 and math.prod(want) == 0):
                raise ProblemError(f"initial.{name} has shape {value.shape}: expected {want} {where}",
                                   field=f"initial.{name}")
            value = value.reshape(want)
            bad = np.argwhere(~np.isfinite(value))
            if bad.size:
                index = tuple(int(k) for k in bad[0])
                where_bad = f"initial.{name}[{', '.join(map(str, index))}]"
                raise ProblemError(f"{where_bad} = {float(value[index])!r}: expected a finite number",
                                   field=f"initial.{name}")
            arrays[name] = value
        scalars: dict[str, float] = {}
        for name in ("duration_s", "peak_accel_mps2", "braking_duration_s"):
            value = getattr(initial, name)
            if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating) \
                    or not math.isfinite(float(value)):
                raise ProblemError(f"initial.{name} = {value!r}: expected a finite number", field=f"initial.{name}")
            scalars[name] = float(value)
        if self.nlp.shared_nodes:
            for phase, nodes, helpers in (("powered", "powered_z", "powered_helpers"),
                                          ("braking", "braking_z", "braking_helpers")):
                if not arrays[nodes].size:  # no braking phase
                    continue
                node, last = arrays[nodes][1:], arrays[helpers][:, -1]
                differ = np.abs(node - last) > 1e-9 * (1.0 + np.abs(node))
                if differ.any():
                    k = int(np.argwhere(differ)[0][0])
                    raise ProblemError(
                        f"initial.{nodes}[{k + 1}] and initial.{helpers}[{k}, -1] differ (largest difference "
                        f"{np.max(np.abs(node[k] - last[k])):.3g}): with Radau collocation the last collocation "
                        f"state of an interval is the next node's state, one variable; give the {phase} helpers "
                        "too (the collocation states at LaunchNLP.helper_times of each interval)",
                        field=f"initial.{helpers}")
        return self.nlp.pack(Unpacked(**{**vars(initial), **arrays, **scalars}), scales)


def _resampled(u: Unpacked, new: LaunchNLP, old: LaunchNLP) -> Unpacked:
    """The trajectories ``u`` of the NLP ``old`` resampled onto the mesh of ``new`` (a start for a refined mesh).

    The states are interpolated linearly in normalised time through the nodes and helper states of each phase
    (exact for the thrust, linear within an interval), so a node shared with the last collocation state of its
    interval gets the same value twice; the thrust rate and the braking force (constant on each interval) are
    the old interval's at each new interval's midpoint; the durations and the peak are kept.
    """

    def states(nodes: np.ndarray, helpers: np.ndarray, phase: PhaseName, n_new: int) -> tuple[np.ndarray, np.ndarray]:
        n = nodes.shape[0] - 1
        tau_old = np.asarray(old.helper_times(phase), dtype=float)
        tau_new = np.asarray(new.helper_times(phase), dtype=float)
        times = np.concatenate([np.arange(n + 1) / n, ((np.arange(n)[:, None] + tau_old[None, :]) / n).ravel()])
        values = np.vstack([nodes, helpers.reshape(-1, nodes.shape[1])])
        order = np.argsort(times, kind="stable")
        times, values = times[order], values[order]

        def at(t: np.ndarray) -> np.ndarray:
            return np.column_stack([np.interp(t, times, values[:, j]) for j in range(values.shape[1])])

        new_helpers = ((np.arange(n_new)[:, None] + tau_new[None, :]) / n_new).ravel()
        return at(np.arange(n_new + 1) / n_new), at(new_helpers).reshape(n_new, tau_new.size, nodes.shape[1])

    def piecewise(values: np.ndarray, n_new: int) -> np.ndarray:
        middle = (np.arange(n_new) + 0.5) / n_new
        return values[np.minimum((middle * values.size).astype(int), values.size - 1)]

    powered_z, powered_helpers = states(u.powered_z, u.powered_helpers, PhaseName.POWERED, new.N)
    braking = {}
    if new.braking:
        braking_z, braking_helpers = states(u.braking_z, u.braking_helpers, PhaseName.BRAKING, new.Nb)
        braking = {"braking_z": braking_z, "braking_helpers": braking_helpers,
                   "brake_force": piecewise(u.brake_force, new.Nb),
                   "braking_t": np.linspace(0.0, u.braking_duration_s, new.Nb + 1)}
    return dataclasses.replace(u, powered_t=np.linspace(0.0, u.duration_s, new.N + 1), powered_z=powered_z,
                               thrust_rate=piecewise(u.thrust_rate, new.N), powered_helpers=powered_helpers, **braking)


def optimize(config: CatapultConfig | None = None, *, target_speed: float | None = None,
             objective: dict[Objective | str, float] | Objective | str | None = None,
             transcription: Transcription | TranscriptionChoice | str | None = None,
             solver: Solver | SolverChoice | str | None = None, N: int | None = None,
             **problem_options: Any) -> OptimalLaunch:
    """Optimise one launch.

    Parameters
    ----------
    config : CatapultConfig, optional
        The catapult (defaults when omitted).
    target_speed : float, optional
        Release speed [m/s] (``launch.release_speed_mps`` when omitted).
    objective : Objective, str or mapping, optional
        Objective terms and weights (:data:`~.problem.DEFAULT_OBJECTIVE` when omitted).
    transcription : Transcription, TranscriptionChoice or str, optional
        RK4 multiple shooting by default.
    solver : Solver, SolverChoice or str, optional
        :func:`default_solver` for the transcription by default (the SQP for RK4 multiple shooting).
    N : int, optional
        Powered intervals (:data:`DEFAULT_N` by default) when ``transcription`` is not an instance.
    **problem_options
        Further fields of :class:`~.problem.LaunchProblem` (``min_gap_m``, ``release``, ``braking``, ...).

    Returns
    -------
    OptimalLaunch
        The solution.

    Raises
    ------
    InfeasibleTarget, SolverFailed, ProblemError
        See :meth:`LaunchOptimizer.solve`; ``ProblemError`` for a bad option (naming it).
    """
    problem = LaunchProblem(CatapultConfig() if config is None else config, target_speed_mps=target_speed,
                            objective=dict(DEFAULT_OBJECTIVE) if objective is None else objective, **problem_options)
    check_target(problem)
    transcription = make_transcription(transcription, N, problem)
    return shared_optimizer(problem, transcription, make_solver(solver, transcription)).solve(problem)


#: Optimizers built by :func:`shared_optimizer`, by shape (most recently used last).
_SHARED: dict[tuple[bool, str, str], LaunchOptimizer] = {}
_SHARED_MAX = 8


def shared_optimizer(problem: LaunchProblem, transcription: Transcription, solver: Solver) -> LaunchOptimizer:
    """The process's optimizer for the shape of ``problem`` (built on first use, then reused).

    The NLP of a :class:`LaunchOptimizer` depends on the problem only through its ``braking`` flag and its own
    constraints and objective terms (:attr:`~.problem.LaunchProblem.structure`; the variable scales are each
    solve's, :class:`~.nlp.Scales`), so every problem with the same flag,
    transcription and solver reuses one optimizer: a second :func:`optimize` in a process pays no set-up
    (its ``stats.setup_time_s`` is 0). Up to eight shapes are kept. Not thread-safe (nor is IPOPT).

    Parameters
    ----------
    problem : LaunchProblem
        Its structure (the ``braking`` flag, its constraints and terms) selects the NLP.
    transcription : Transcription
        The transcription (compared by value).
    solver : Solver
        The solver (compared by value).
    """
    key = (problem.structure, repr(transcription), repr(solver))
    optimizer = _SHARED.pop(key, None)
    if optimizer is None:
        optimizer = LaunchOptimizer(problem, transcription, solver)
        while len(_SHARED) >= _SHARED_MAX:
            _SHARED.pop(next(iter(_SHARED)))
    _SHARED[key] = optimizer
    return optimizer
