"""Optimal launch profiles of the catapult: minimal peak acceleration, energy, jerk, time, length.

Three separate steps, as in rockit:

1. **declare** the problem, :class:`LaunchProblem` (:mod:`~.problem`): the powered phase of the attached
   6-DOF model (``cart_ode``), thrust a state with its rate the control, free final time; the braking phase
   of the cart alone (``cart_alone_ode``); the constraints and the weighted objective terms;
2. **transcribe** it, :class:`MultipleShooting` or :class:`DirectCollocation` (:mod:`~.transcription`),
   into one NLP (:class:`~.nlp.LaunchNLP`) whose numbers (target, lengths, limits, ``p``, weights) are
   bounds and parameters, so it is built once;
3. **solve** it with a :class:`Solver` (:mod:`~.solver`): IPOPT (exact Hessian), fatrop, or for multiple
   shooting an SQP with a Riccati-structured QP (:mod:`~.sqp`). IPOPT and the SQP take the NLP's derivatives
   assembled from the stages' own (:mod:`~.derivatives`), compiled into the compiled-function cache on first
   use (:mod:`catapult.runtime.compiled`).

Quick start::

    from catapult.optimal_control import optimize
    result = optimize(target_speed=16.0)      # default catapult, RK4 multiple shooting N = 100, the SQP
    result.peak_accel_mps2, result.active_kinds
    result.save_profile("out/profile.json")    # catapult simulate --profile out/profile.json
    result.verify().release_speed_mismatch_mps

Before solving, :func:`reachable_speed_bound` rejects a target no motor can reach (:class:`InfeasibleTarget`);
a solver that gives up raises :class:`SolverFailed` with its status and last iterate. :func:`sweep` re-solves
one NLP with warm starts over target speeds and track lengths. :meth:`LaunchOptimizer.solve_verified` re-solves
until every path bound holds in simulation within :data:`VERIFIED_TOLERANCE` (:class:`VerifiedLaunch`).
:meth:`LaunchOptimizer.update` takes a fixed number of full SQP steps from a previous optimum, and
:meth:`LaunchOptimizer.prepare` splits one such step into its preparation (the linearisation, before the new
numbers are known) and its feedback (:class:`PreparedUpdate`, one structured QP: :mod:`~.realtime`).
Nothing here imports SymPy.
"""

from catapult.model.point_mass import distance_to_reach, reachable_speed_bound, stoppable_speed_bound
from catapult.optimal_control.constraints import (
    BUILTIN_CONSTRAINTS,
    Constraint,
    EndConstraint,
    Limits,
    ObjectiveTerm,
    PathConstraint,
    Signal,
    Where,
)
from catapult.optimal_control.errors import InfeasibleTarget, OptimalControlError, ProblemError, SolverFailed
from catapult.optimal_control.layouts import PhaseName
from catapult.optimal_control.nlp import LaunchNLP, Scales, Unpacked
from catapult.optimal_control.optimizer import DEFAULT_MAX_ROUNDS, DEFAULT_N, LaunchOptimizer, optimize
from catapult.optimal_control.problem import (
    DEFAULT_MAX_GAP_M,
    DEFAULT_MIN_GAP_M,
    DEFAULT_OBJECTIVE,
    OBJECTIVE_UNITS,
    ConstraintKind,
    LaunchProblem,
    Objective,
    ReleasePosition,
)
from catapult.optimal_control.realtime import PreparedUpdate
from catapult.optimal_control.result import (
    VERIFIED_TOLERANCE,
    ActiveConstraint,
    BoundSide,
    BrakingProfile,
    LaunchProfile,
    OptimalLaunch,
    PathCheck,
    RefinementAction,
    RefinementRound,
    Verification,
    VerifiedLaunch,
)
from catapult.optimal_control.robust import DEFAULT_SCENARIOS, RobustLaunch, solve_robust
from catapult.optimal_control.solver import HessianApproximation, Solver, SolverChoice, SolverStats
from catapult.optimal_control.sweep import SweepPoint, SweepResult, parse_sweep_spec, sweep
from catapult.optimal_control.transcription import (
    CollocationScheme,
    DirectCollocation,
    Integration,
    MultipleShooting,
    TranscriptionChoice,
)

__all__ = [
    "BUILTIN_CONSTRAINTS",
    "DEFAULT_MAX_GAP_M",
    "DEFAULT_MAX_ROUNDS",
    "DEFAULT_MIN_GAP_M",
    "DEFAULT_N",
    "DEFAULT_OBJECTIVE",
    "DEFAULT_SCENARIOS",
    "OBJECTIVE_UNITS",
    "VERIFIED_TOLERANCE",
    "ActiveConstraint",
    "BoundSide",
    "BrakingProfile",
    "CollocationScheme",
    "Constraint",
    "ConstraintKind",
    "DirectCollocation",
    "EndConstraint",
    "HessianApproximation",
    "InfeasibleTarget",
    "Integration",
    "LaunchNLP",
    "LaunchOptimizer",
    "LaunchProblem",
    "LaunchProfile",
    "Limits",
    "MultipleShooting",
    "Objective",
    "ObjectiveTerm",
    "OptimalControlError",
    "OptimalLaunch",
    "PathCheck",
    "PathConstraint",
    "PhaseName",
    "PreparedUpdate",
    "ProblemError",
    "RefinementAction",
    "RefinementRound",
    "ReleasePosition",
    "RobustLaunch",
    "Scales",
    "Signal",
    "Solver",
    "SolverChoice",
    "SolverFailed",
    "SolverStats",
    "SweepPoint",
    "SweepResult",
    "TranscriptionChoice",
    "Unpacked",
    "Verification",
    "VerifiedLaunch",
    "Where",
    "distance_to_reach",
    "optimize",
    "parse_sweep_spec",
    "reachable_speed_bound",
    "solve_robust",
    "stoppable_speed_bound",
    "sweep",
]
