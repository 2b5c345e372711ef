"""The real-time iteration in its two phases: preparation at the previous optimum, feedback on the new problem.

A controller that re-plans the launch (a new target, a new limit, a bound that moved) cannot wait for a converged
solve, nor for the linearisation of the NLP once the new numbers are known. The real-time iteration of nonlinear
model-predictive control (Diehl, Bock and Schloeder, "A real-time iteration scheme for nonlinear optimization in
optimal feedback control", SIAM J. Control Optim. 43(5), 2005) splits each SQP step in two:

* **preparation** (:meth:`~.optimizer.LaunchOptimizer.prepare`), while the previous plan is still being
  flown: the constraint Jacobian, the objective gradient and the Lagrangian Hessian (each stage block made
  positive definite, :class:`~.sqp.BlockConvexifiedHessian`) at the previous primal-dual point, the parts of the
  QP that do not depend on the new numbers;
* **feedback** (:meth:`PreparedUpdate.feedback`), when they arrive: the bounds of the new problem move the QP's
  bounds only, and one structured QP (HPIPM, a Riccati recursion over the stages) gives the new plan. Its time is
  the latency the controller sees.

:meth:`~.optimizer.LaunchOptimizer.update` is made of these two phases (:meth:`RealTimeIteration.run`: before
each step ``sqpmethod``'s convergence test, then the preparation and the feedback), so the feedback's step is
``update``'s, bitwise, from the same point: the previous point as it is, or time-scaled when ``prepare`` is told
of a faster target, as ``update`` does then (``tests/test_optimal_control_realtime.py``; both are checked against
CasADi's ``sqpmethod`` taking one full step). The step is in the scales of the point it linearises at (its
``raw.scales``), not the new problem's: a new target changes :meth:`~.nlp.Scales.for_problem`, and with it the
QP's variables. What the feedback changes is limited to the bounds: the target and its tolerance, the gap
bounds, the release position, the motor's, the brake's and the UAV's limits; a problem with other model
parameters or objective weights (another ``problem_vector``, the problem's part of the NLP's parameters) needs a
new preparation, and is refused.

The accuracy the step reached is in the result's statistics, as for ``update``: the largest bound or row
violation of the scaled NLP at the new point (its rows evaluated there) and, unless ``assess`` is False, the
KKT residual; a QP that HPIPM does not solve is reported with its status (``stats.success`` False).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from catapult.optimal_control.errors import ProblemError
from catapult.optimal_control.layouts import PROBLEM_VECTOR
from catapult.optimal_control.nlp import LaunchNLP
from catapult.optimal_control.problem import LaunchProblem
from catapult.optimal_control.result import OptimalLaunch, RawSolution
from catapult.optimal_control.solver import Solver, constraint_violation, lagrangian_gradient
from catapult.optimal_control.sqp import DUAL_TOLERANCE_FACTOR, HESSIAN_MARGIN, qp_options, sqp_functions

__all__ = ["PreparedUpdate", "RealTimeIteration", "RealTimeRun"]


@dataclass(frozen=True)
class RealTimeRun:
    """What :meth:`RealTimeIteration.run` reached.

    Attributes
    ----------
    solution : dict
        ``x``, ``f``, ``g``, ``lam_g``, ``lam_x`` at the point reached (a solver's output, scaled NLP).
    steps : int
        The steps taken.
    status : str or None
        ``Solve_Succeeded`` when a check before a step found the point converged, ``QP_failed: <HPIPM's status>``
        when a QP failed (the point is the one before it); None after the steps asked for (the caller decides from
        the tolerances the point reaches).
    success : bool or None
        True, False or None with ``status``.
    """

    solution: dict[str, Any]
    steps: int
    status: str | None
    success: bool | None


class RealTimeIteration:
    """The functions of the real-time iteration on one NLP, built once: the derivatives, the Hessian, the QP.

    Parameters
    ----------
    nlp : LaunchNLP
        A multiple-shooting NLP in the stage-wise layout with assembled derivatives (the SQP's).
    solver : Solver, optional
        The SQP's settings: its tolerance (the convergence check, ``sqpmethod``'s ``tol_pr`` and ``tol_du`` unless
        its options set them) and its options ``"hpipm"`` and ``"hessian_margin"`` (:func:`~.sqp.sqp_options`).
    """

    def __init__(self, nlp: LaunchNLP, solver: Solver | None = None) -> None:
        solver = Solver(choice="sqp") if solver is None else solver
        options = dict(solver.options)
        self.nlp = nlp
        self.tol_pr = float(options.get("tol_pr", solver.tolerance))
        self.tol_du = float(options.get("tol_du", DUAL_TOLERANCE_FACTOR * solver.tolerance))
        self.jac_fg, self.hessian = sqp_functions(nlp, float(options.get("hessian_margin", HESSIAN_MARGIN)))
        w, p = nlp.nlp["x"], nlp.nlp["p"]
        self.fg = ca.Function("nlp_fg", [w, p], [nlp.nlp["f"], nlp.nlp["g"]], ["x", "p"], ["f", "g"])
        self.qp = ca.conic("launch_rti_qp", "hpipm",
                           {"h": self.hessian.sparsity_out(0), "a": self.jac_fg.sparsity_out(3)},
                           qp_options(nlp, options.get("hpipm")))

    def linearise(self, raw: RawSolution, p: np.ndarray, *, hessian: bool = True) -> dict[str, Any]:
        """The QP's data at the primal-dual point ``raw`` with the parameters ``p``: the convexified Hessian
        ``h`` (unless ``hessian`` is False), the objective gradient ``grad``, the constraint Jacobian ``jac``, the
        objective ``f`` and the rows ``rows`` (the preparation phase).

        Parameters
        ----------
        raw : RawSolution
            A point of this NLP (scaled variables and their multipliers).
        p : numpy.ndarray
            Its NLP parameters (:meth:`~.nlp.LaunchNLP.parameters`).
        hessian : bool
            Evaluate the Hessian too.
        """
        f, grad, rows, jac = self.jac_fg(raw.w, p)
        data = {"grad": grad, "jac": jac, "f": f, "rows": np.asarray(rows, dtype=float).ravel()}
        if hessian:
            data["h"] = self.hessian(raw.w, p, 1.0, raw.lam_g)
        return data

    def converged(self, raw: RawSolution, data: dict[str, Any], args: dict[str, Any]) -> bool:
        """``sqpmethod``'s convergence test at ``raw``: the largest bound or row violation below ``tol_pr`` and the
        largest entry of the Lagrangian's gradient ``grad f + J' lam_g + lam_x`` below ``tol_du``.

        Parameters
        ----------
        raw : RawSolution
            The point.
        data : dict
            Its :meth:`linearise` (the Hessian is not needed).
        args : dict
            The bounds ``lbx``, ``ubx``, ``lbg``, ``ubg``.
        """
        bounds = (args["lbx"], args["ubx"], args["lbg"], args["ubg"])
        primal = constraint_violation({"x": raw.w, "g": data["rows"]}, bounds)
        gradient = lagrangian_gradient(data["grad"], data["jac"], raw.lam_g, raw.lam_x)
        return primal < self.tol_pr and float(np.max(np.abs(gradient), initial=0.0)) < self.tol_du

    def step(self, raw: RawSolution, data: dict[str, Any], args: dict[str, Any]) -> tuple[RawSolution, str | None]:
        """One full SQP step from ``raw``: the structured QP of its linearisation ``data`` with the bounds of
        ``args`` (the feedback phase); the new point (its rows not evaluated: ``g`` is ``raw``'s) and None, or
        ``raw`` itself and ``QP_failed: <HPIPM's status>``.

        Parameters
        ----------
        raw : RawSolution
            The point of the linearisation.
        data : dict
            Its :meth:`linearise`, with the Hessian.
        args : dict
            The bounds ``lbx``, ``ubx``, ``lbg``, ``ubg`` of the problem.
        """
        qp = self.qp(h=data["h"], g=data["grad"], a=data["jac"], lbx=args["lbx"] - raw.w, ubx=args["ubx"] - raw.w,
                     lba=args["lbg"] - data["rows"], uba=args["ubg"] - data["rows"], lam_x0=raw.lam_x,
                     lam_a0=raw.lam_g)
        qp_stats = self.qp.stats()
        if not qp_stats.get("success", False):  # no step from a failed QP: the plan stays where it was
            return raw, f"QP_failed: {qp_stats.get('return_status', 'unknown')}"
        return RawSolution(raw.w + np.asarray(qp["x"], dtype=float).ravel(),
                           np.asarray(qp["lam_a"], dtype=float).ravel(), np.asarray(qp["lam_x"], dtype=float).ravel(),
                           raw.g, raw.scales), None

    def solution(self, raw: RawSolution, p: np.ndarray) -> dict[str, Any]:
        """The solver's output at ``raw``: its objective and rows evaluated (not differentiated).

        Parameters
        ----------
        raw : RawSolution
            The point.
        p : numpy.ndarray
            Its NLP parameters.
        """
        f, g = self.fg(raw.w, p)
        return {"x": raw.w, "f": f, "g": g, "lam_g": raw.lam_g, "lam_x": raw.lam_x}

    def run(self, raw: RawSolution, args: dict[str, Any], steps: int) -> RealTimeRun:
        """Up to ``steps`` full SQP steps from ``raw`` on the problem of ``args`` (its bounds and its parameters
        ``p``), each a preparation (:meth:`linearise`) and a feedback (:meth:`step`), and before each the
        convergence test (:meth:`converged`), which ends the run without a step where it holds. After the last
        step the point's rows are evaluated, not its derivatives.

        Parameters
        ----------
        raw : RawSolution
            The start (in the scales of ``args``).
        args : dict
            ``lbx``, ``ubx``, ``lbg``, ``ubg`` and ``p``.
        steps : int
            Steps at most.
        """
        p = args["p"]
        for taken in range(steps):
            data = self.linearise(raw, p, hessian=False)
            if self.converged(raw, data, args):
                return RealTimeRun({"x": raw.w, "f": data["f"], "g": data["rows"], "lam_g": raw.lam_g,
                                    "lam_x": raw.lam_x}, taken, "Solve_Succeeded", True)
            data["h"] = self.hessian(raw.w, p, 1.0, raw.lam_g)
            raw, failed = self.step(raw, data, args)
            if failed is not None:
                return RealTimeRun(self.solution(raw, p), taken, failed, False)
        return RealTimeRun(self.solution(raw, p), steps, None, None)


@dataclass(frozen=True)
class PreparedUpdate:
    """The QP of one real-time step, linearised at ``previous`` (the preparation phase).

    Made by :meth:`~.optimizer.LaunchOptimizer.prepare`; :meth:`feedback` takes the new problem, as many times
    as wanted (each from the same linearisation).

    Attributes
    ----------
    previous : OptimalLaunch
        The solution the step starts from (an optimum, an update or a feedback of the optimizer).
    preparation_time_s : float
        The Jacobian, the gradient and the convexified Hessian at the point [s].
    optimizer : LaunchOptimizer
        The optimizer it belongs to (its NLP, its real-time functions, its results).
    point : RawSolution
        The primal-dual point of the linearisation: ``previous``'s, time-scaled when ``prepare`` was told of a
        faster target; in ``previous``'s scales.
    parameters : numpy.ndarray
        The NLP parameters of the linearisation: ``previous``'s problem's ``problem_vector`` and the point's
        scales (:meth:`~.nlp.LaunchNLP.parameters`).
    qp_data : dict
        The QP's matrices and vectors at the point (:meth:`RealTimeIteration.linearise`).
    """

    previous: OptimalLaunch
    preparation_time_s: float
    optimizer: Any = field(repr=False)
    point: RawSolution = field(repr=False)
    parameters: np.ndarray = field(repr=False)
    qp_data: dict[str, Any] = field(repr=False)

    def feedback(self, problem: LaunchProblem | None = None, *, assess: bool = True) -> OptimalLaunch:
        """The new plan for ``problem``: one structured QP with the prepared linearisation (the feedback phase).

        The new problem's bounds are taken in the scales of the point (``previous.raw.scales``), whatever its
        own scales (:meth:`~.nlp.Scales.for_problem` depends on the target): the QP's variables are the
        linearisation's. The result is in those scales too.

        Parameters
        ----------
        problem : LaunchProblem, optional
            The new problem (``previous``'s by default): new bounds (target, speed tolerance, gap bounds,
            release position, the motor's, the brake's and the UAV's limits) on the same model parameters and
            objective weights.
        assess : bool
            Evaluate the KKT residual at the new point (the NLP's gradient and Jacobian once more); False leaves
            ``stats.kkt_residual`` None and ``stats.success`` then says only that the violation is within the
            tolerance. The constraint violation is always given (from the rows at the new point).

        Returns
        -------
        OptimalLaunch
            The new point: ``stats.solve_time_s`` is the feedback's time, ``stats.iterations`` 1, and
            ``stats.success`` says whether it meets the solver's tolerances (``return_status``
            ``Solve_Succeeded``, otherwise ``Maximum_Iterations_Exceeded`` as for ``update``, or
            ``QP_failed: <HPIPM's status>`` with the point of the linearisation unchanged: a controller keeps
            its plan).

        Raises
        ------
        ProblemError
            When ``problem`` has other model parameters or objective weights than ``previous`` (field
            ``problem``: prepare again), or needs another NLP.
        """
        optimizer, previous = self.optimizer, self.previous
        problem = previous.problem if problem is None else problem
        raw = self.point
        args = optimizer._arguments(problem, raw.scales, None)
        # the problem's part of the parameters (the scales' part is the point's, the same by construction)
        p, prepared = args["p"][: PROBLEM_VECTOR.size], self.parameters[: PROBLEM_VECTOR.size]
        if not np.array_equal(p, prepared):
            changed = [n for n, a, b in zip(PROBLEM_VECTOR.names, p, prepared, strict=True) if a != b]
            raise ProblemError(f"problem: {', '.join(changed[:4])}{', ...' if len(changed) > 4 else ''} differ(s) from "
                               "the prepared problem's: the linearisation holds for its model parameters and "
                               "objective weights only; prepare() again from a solution of the new problem",
                               field="problem")
        iteration: RealTimeIteration = optimizer._real_time()
        start = time.perf_counter()
        new, status = iteration.step(raw, self.qp_data, args)
        solution = iteration.solution(new, args["p"])
        solve_time = time.perf_counter() - start
        return optimizer._real_time_result(problem, solution, args, raw.scales, solve_time, status, assess)
