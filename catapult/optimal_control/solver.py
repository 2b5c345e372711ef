"""Choosing the solver (rockit's third step): IPOPT, fatrop or an SQP, exact or quasi-Newton Hessian, and their options.

:class:`Solver` is a frozen description; :meth:`Solver.build` makes the ``casadi.nlpsol`` Function of a
:class:`~.nlp.LaunchNLP`, in a cold-start and a warm-start flavour (the options of a CasADi solver are fixed
when it is built, so the warm-start options of IPOPT need their own instance; the NLP's derivative functions
are shared).

* IPOPT (interior point, MUMPS): exact Hessian by default. Warm start: the previous primal and dual solution
  with ``warm_start_init_point`` and a small initial barrier parameter ``mu_init``.
* fatrop (interior point with a Riccati-based linear solver): the NLP's stage structure is given explicitly
  (``structure_detection = "manual"``, :attr:`~.nlp.LaunchNLP.structure`). Warm start: the previous primal
  solution, same options (building a second fatrop instance costs as much as the first, ~2 s at N = 100).
* SQP (:mod:`~.sqp`: CasADi's ``sqpmethod`` with HPIPM's Riccati-structured QP solver), multiple shooting
  only: the exact Lagrangian Hessian with each stage block's eigenvalues clipped, a line search on the l1
  merit function. Warm start: the previous primal and dual solution, same options.

The NLP's stage functions and their derivatives run compiled by default (:mod:`~.derivatives`): generated
as C, built once into the compiled-function cache (:mod:`catapult.runtime.compiled`) and loaded with
:func:`casadi.external`. One library per kind of stage serves every ``N`` and every problem; its first build
takes 5-60 s (``-O1``, the multiple-shooting Hessians being the largest) and says so on stderr.
``Solver(compiled=False)`` (or ``CATAPULT_COMPILE=0``, ``CATAPULT_COMPILE_NLP=0``, ``catapult --no-compile``)
runs them on CasADi's virtual machine: the same iterates, more time per iteration. IPOPT takes the
constraint Jacobian and the Lagrangian Hessian assembled from the stages' own derivatives, and so does the
SQP; fatrop's interface assembles them itself.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import casadi as ca
import numpy as np

from catapult.contract.enums import coerce
from catapult.optimal_control.errors import ProblemError
from catapult.optimal_control.nlp import LaunchNLP
from catapult.optimal_control.progress import IterationMonitor
from catapult.optimal_control.sqp import SQP_MAX_ITERATIONS, check_transcription, sqp_options
from catapult.optimal_control.transcription import Transcription
from catapult.runtime.compiled import compilation_enabled

__all__ = ["HessianApproximation", "Solver", "SolverChoice", "SolverStats", "constraint_violation", "kkt_residual",
           "lagrangian_gradient",
           "solver_status"]


class SolverChoice(StrEnum):
    """The NLP solver.

    Attributes
    ----------
    IPOPT
        COIN-OR IPOPT with MUMPS.
    FATROP
        fatrop, structure-exploiting interior point for optimal control.
    SQP
        CasADi's ``sqpmethod`` with HPIPM (:mod:`~.sqp`), multiple shooting only.
    """

    IPOPT = "ipopt"
    FATROP = "fatrop"
    SQP = "sqp"


class HessianApproximation(StrEnum):
    """Second derivatives of the Lagrangian.

    Attributes
    ----------
    EXACT
        Exact, by CasADi's algorithmic differentiation.
    LIMITED_MEMORY
        L-BFGS quasi-Newton (IPOPT only).
    """

    EXACT = "exact"
    LIMITED_MEMORY = "limited-memory"


@dataclass(frozen=True)
class SolverStats:
    """How a solve went.

    Attributes
    ----------
    solver : str
        ``"ipopt"``, ``"fatrop"`` or ``"sqp"``.
    setup_time_s : float
        Building the NLP and the solver (zero for a re-solve of an already built NLP) [s].
    solve_time_s : float
        Wall time of the solver call [s].
    iterations : int
        Solver iterations.
    return_status : str
        The solver's own status.
    success : bool
        The solver reports convergence.
    warm_start : bool
        Started from a previous solution.
    kkt_residual : float or None
        The largest violation of the first-order optimality conditions at the returned point, on the scaled NLP
        (:func:`kkt_residual`); None when the NLP has no assembled derivatives (fatrop's) or the residual was not
        asked for (``LaunchOptimizer.update(..., assess=False)``).
    constraint_violation : float or None
        The largest violation of a bound or a row at the returned point, on the scaled NLP (the primal part of
        :func:`kkt_residual`, :func:`constraint_violation`; what a real-time update,
        :meth:`~.optimizer.LaunchOptimizer.update`, leaves); None when the NLP has no assembled derivatives.
    """

    solver: str
    setup_time_s: float
    solve_time_s: float
    iterations: int
    return_status: str
    success: bool
    warm_start: bool
    kkt_residual: float | None = None
    constraint_violation: float | None = None


def solver_status(stats: Mapping[str, Any]) -> str:
    """The solver's own status from a ``casadi.nlpsol`` Function's ``stats()``: its ``return_status`` string
    (IPOPT's, ``sqpmethod``'s), or, where a plugin reports a number there instead, CasADi's unified status with
    that number.

    Parameters
    ----------
    stats : mapping
        ``Function.stats()`` after a call.
    """
    status = stats.get("return_status", "unknown")
    if isinstance(status, str):
        return status
    return f"{stats.get('unified_return_status', 'SOLVER_RET_UNKNOWN')} (return flag {status})"


def _excess(v: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """How far each entry of ``v`` is outside ``[lower, upper]`` (0 inside)."""
    return np.maximum(np.maximum(lower - v, v - upper), 0.0)


def constraint_violation(solution: Mapping[str, Any], bounds: tuple[np.ndarray, ...]) -> float:
    """The largest bound or row violation of a solver's solution (scaled NLP), from its own ``x`` and ``g``: the
    primal part of :func:`kkt_residual` without evaluating the NLP's derivatives.

    Parameters
    ----------
    solution : mapping
        ``x`` and ``g`` of the solver's output.
    bounds : tuple of numpy.ndarray
        ``(lbx, ubx, lbg, ubg)`` of the solve.
    """
    x, g = (np.asarray(solution[k], dtype=float).ravel() for k in ("x", "g"))
    lbx, ubx, lbg, ubg = bounds
    return float(max(np.max(_excess(x, lbx, ubx), initial=0.0), np.max(_excess(g, lbg, ubg), initial=0.0)))


def lagrangian_gradient(grad: Any, jac: Any, lam_g: np.ndarray, lam_x: np.ndarray) -> np.ndarray:
    """The gradient of the Lagrangian ``grad f + J' lam_g + lam_x`` (the stationarity residual of a KKT point).

    Parameters
    ----------
    grad : array_like or casadi.DM
        The objective's gradient.
    jac : casadi.DM
        The constraints' Jacobian.
    lam_g, lam_x : numpy.ndarray
        The row and bound multipliers.
    """
    return np.asarray(grad, dtype=float).ravel() + np.asarray(ca.mtimes(ca.DM(jac).T, ca.DM(lam_g)),
                                                              dtype=float).ravel() + np.asarray(lam_x).ravel()


def kkt_residual(nlp: LaunchNLP, solution: Mapping[str, Any], bounds: tuple[np.ndarray, ...],
                 problem_vector: np.ndarray) -> float:
    """The largest violation of the KKT conditions of ``nlp`` at a solver's solution (scaled NLP).

    The largest of: the bound and row violations; the stationarity ``|grad f + J' lam_g + lam_x|`` (CasADi's
    sign convention: the Lagrangian is ``f + lam_g' g + lam_x' x``, a positive multiplier on an upper bound);
    the complementarity ``|lam| * slack`` of each multiplier with the bound its sign points to (``|lam|`` when
    that bound is infinite). The same measure for every solver, from the NLP's assembled derivatives.

    Parameters
    ----------
    nlp : LaunchNLP
        An NLP with assembled derivatives (:meth:`~.nlp.LaunchNLP.derivative_options`).
    solution : mapping
        ``x``, ``lam_g``, ``lam_x`` of the solver's output.
    bounds : tuple of numpy.ndarray
        ``(lbx, ubx, lbg, ubg)`` of the solve.
    problem_vector : numpy.ndarray
        The NLP's parameters of the solve.
    """
    x, lam_g, lam_x = (np.asarray(solution[k], dtype=float).ravel() for k in ("x", "lam_g", "lam_x"))
    lbx, ubx, lbg, ubg = bounds
    derivatives = nlp.derivative_options()
    _, grad = derivatives["grad_f"](x, problem_vector)
    g, jac = derivatives["jac_g"](x, problem_vector)
    g = np.asarray(g, dtype=float).ravel()
    stationarity = lagrangian_gradient(grad, jac, lam_g, lam_x)

    def violation(v: np.ndarray, lower: np.ndarray, upper: np.ndarray, lam: np.ndarray) -> tuple[float, float]:
        primal = _excess(v, lower, upper)
        bound = np.where(lam > 0, upper, lower)
        with np.errstate(invalid="ignore"):
            comp = np.where(np.isfinite(bound), np.abs(lam) * np.abs(bound - v), np.abs(lam))
        return float(np.max(primal, initial=0.0)), float(np.max(comp, initial=0.0))

    (primal_x, comp_x), (primal_g, comp_g) = violation(x, lbx, ubx, lam_x), violation(g, lbg, ubg, lam_g)
    return max(primal_x, primal_g, comp_x, comp_g, float(np.max(np.abs(stationarity), initial=0.0)))


@dataclass(frozen=True)
class Solver:
    """An NLP solver and its settings.

    Attributes
    ----------
    choice : SolverChoice
        IPOPT, fatrop or the SQP.
    hessian : HessianApproximation
        Exact (default) or limited-memory (IPOPT only).
    tolerance : float
        Convergence tolerance (IPOPT ``tol``, fatrop ``tol``, the SQP's ``tol_pr``, its ``tol_du`` scaled by
        :data:`~.sqp.DUAL_TOLERANCE_FACTOR`) on the scaled NLP.
    max_iterations : int or None
        Iteration limit; None (the default) is :attr:`iteration_limit`'s default for the solver: 500 for the
        interior-point solvers, :data:`SQP_MAX_ITERATIONS` for the SQP.
    verbose : bool
        Print the solver's iteration log.
    mu_init : float
        Initial barrier parameter of a cold start (the interior-point solvers). 1e-6 rather than IPOPT's 0.1:
        from the constant-acceleration guess (interior to every bound) a large barrier pushes the first iterates
        far away, into local optima where the motor waits at rest; a small one keeps them near the guess, so
        fewer iterations reach an equal or lower optimum (the problem has nearby local optima;
        ``benchmarks/README.md`` has the comparison).
    warm_mu_init : float
        Initial barrier parameter of a warm start.
    options : mapping
        Further options of the solver itself (IPOPT's, fatrop's or ``sqpmethod``'s names; for the SQP also
        ``"hpipm"`` and ``"hessian_margin"``, :func:`~.sqp.sqp_options`), applied last.
    compiled : bool or None
        Evaluate the NLP's stage functions and their derivatives compiled (see the module docstring): the
        same iterates, less time per iteration. None (the default) compiles unless ``CATAPULT_COMPILE`` or
        ``CATAPULT_COMPILE_NLP`` is ``0``; False runs CasADi's virtual machine.
    """

    choice: SolverChoice = SolverChoice.IPOPT
    hessian: HessianApproximation = HessianApproximation.EXACT
    tolerance: float = 1e-8
    max_iterations: int | None = None
    verbose: bool = False
    mu_init: float = 1e-6
    warm_mu_init: float = 1e-5
    options: Mapping[str, Any] = field(default_factory=dict)
    compiled: bool | None = None

    def __post_init__(self) -> None:
        for name, kind in (("choice", SolverChoice), ("hessian", HessianApproximation)):
            object.__setattr__(self, name, coerce(kind, getattr(self, name), field=name, error=ProblemError))
        for name in ("tolerance", "mu_init", "warm_mu_init"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not (math.isfinite(value)
                                                                                      and value > 0):
                raise ProblemError(f"{name} = {value!r}: expected a finite number > 0", field=name)
        if self.max_iterations is not None and (isinstance(self.max_iterations, bool)
                                                or not isinstance(self.max_iterations, int) or self.max_iterations < 1):
            raise ProblemError(f"max_iterations = {self.max_iterations!r}: expected an integer >= 1",
                               field="max_iterations")
        if self.choice is not SolverChoice.IPOPT and self.hessian is not HessianApproximation.EXACT:
            raise ProblemError(f"hessian = {self.hessian.value!r}: {self.choice.value} supports only 'exact'",
                               field="hessian")

    def check_transcription(self, transcription: Transcription) -> None:
        """Raise :class:`ProblemError` (field ``solver``) when this solver cannot solve ``transcription``'s NLP
        (the SQP: anything but multiple shooting), before the NLP is built.

        Parameters
        ----------
        transcription : Transcription
            The transcription to be solved.
        """
        if self.choice is SolverChoice.SQP:
            check_transcription(transcription)

    def plugin_options(self, nlp: LaunchNLP, *, warm: bool) -> dict[str, Any]:
        """The ``casadi.nlpsol`` options for ``nlp``.

        Parameters
        ----------
        nlp : LaunchNLP
            The transcribed NLP (its stage structure, for fatrop and the SQP).
        warm : bool
            With the warm-start options.
        """
        if self.choice is SolverChoice.SQP:
            return sqp_options(nlp, tolerance=self.tolerance, max_iterations=self.iteration_limit,
                               verbose=self.verbose, options=self.options)
        common: dict[str, Any] = {"print_time": False, "error_on_fail": False, "calc_lam_p": False}
        if self.choice is SolverChoice.IPOPT:
            ipopt: dict[str, Any] = {
                "tol": self.tolerance,
                "max_iter": self.iteration_limit,
                "print_level": 5 if self.verbose else 0,
                "sb": "yes",
                "hessian_approximation": self.hessian.value,
                "mu_strategy": "monotone",
                "mu_init": self.mu_init,
                # MUMPS's default pivot tolerance (1e-6) misjudges the inertia of these KKT systems (stiff
                # levitation, 6-DOF coupling): IPOPT then regularises the Hessian by up to 1e6 and crawls.
                "mumps_pivtol": 1e-4,
                "mumps_permuting_scaling": 0,  # 2x faster factorisations here, same iterates
                "mumps_pivot_order": 6,  # QAMD: 15-20 % faster than MUMPS's automatic choice at N = 100
                # no iterative refinement unless the residual asks for it: 5-8 % faster, same iterates here
                "min_refinement_steps": 0,
            }
            if warm:
                ipopt.update({"warm_start_init_point": "yes", "mu_init": self.warm_mu_init,
                              "warm_start_bound_push": 1e-9, "warm_start_bound_frac": 1e-9,
                              "warm_start_slack_bound_push": 1e-9, "warm_start_slack_bound_frac": 1e-9,
                              "warm_start_mult_bound_push": 1e-9})
            ipopt.update(self.options)
            monitor = IterationMonitor(nlp.n_w, nlp.n_g, int(nlp.nlp["p"].numel()))
            return {**common, **nlp.derivative_options(), "ipopt": ipopt, "iteration_callback": monitor}
        fatrop: dict[str, Any] = {"tol": self.tolerance, "max_iter": self.iteration_limit,
                                  "print_level": 5 if self.verbose else 0, "mu_init": self.mu_init}
        fatrop.update(self.options)
        if nlp.structure is None:
            raise ProblemError("solver = 'fatrop': the NLP shares its nodes between stages (IPOPT's layout); build "
                               "it with LaunchNLP(..., assembled=False)", field="solver")
        return {**common, "structure_detection": "manual", **nlp.structure, "fatrop": fatrop}

    @property
    def iteration_limit(self) -> int:
        """``max_iterations``, or the solver's default: 500 (IPOPT, fatrop), :data:`SQP_MAX_ITERATIONS` (the SQP)."""
        if self.max_iterations is not None:
            return self.max_iterations
        return SQP_MAX_ITERATIONS if self.choice is SolverChoice.SQP else 500

    @property
    def assembles_derivatives(self) -> bool:
        """Whether the solver takes the NLP's derivatives assembled from its stages (IPOPT and the SQP;
        fatrop's interface assembles them itself)."""
        return self.choice is not SolverChoice.FATROP

    @property
    def warm_options(self) -> bool:
        """Whether a warm start needs its own solver instance (IPOPT's warm-start options; fatrop and the SQP
        have none)."""
        return self.choice is SolverChoice.IPOPT

    def build(self, nlp: LaunchNLP, *, warm: bool = False) -> ca.Function:
        """The ``casadi.nlpsol`` Function of ``nlp``.

        Parameters
        ----------
        nlp : LaunchNLP
            The transcribed NLP.
        warm : bool
            With the warm-start options.
        """
        plugin = "sqpmethod" if self.choice is SolverChoice.SQP else self.choice.value
        suffix = "_warm" if warm else ""
        return ca.nlpsol(f"launch_{self.choice.value}{suffix}", plugin, nlp.nlp, self.plugin_options(nlp, warm=warm))

    def describe(self) -> str:
        """One line for reports."""
        compiled = "" if compilation_enabled(self.compiled, nlp=True) else ", virtual machine"
        hessian = "exact Hessian, stage blocks clipped, HPIPM QPs" if self.choice is SolverChoice.SQP \
            else f"{self.hessian.value} Hessian"
        return f"{self.choice.value} ({hessian}, tol {self.tolerance:g}{compiled})"
