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

The step is the full SQP step of :meth:`~.optimizer.LaunchOptimizer.update` taken from the previous point as it
is (not time-scaled, which would need the new target before the linearisation), so the two agree for a target
at or below the previous one, where ``update`` does not time-scale either (``tests/test_optimal_control_realtime.py``).
What the feedback changes is limited to the bounds: the target and its tolerance, the gap bounds, the release
position, the motor's, the brake's and the UAV's limits; a problem with other model parameters or objective
weights (another ``problem_vector``) needs a new preparation, and is refused.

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
from catapult.optimal_control.sqp import qp_options, sqp_functions

__all__ = ["PreparedUpdate", "RealTimeIteration"]


class RealTimeIteration:
    """The functions of the real-time iteration on one NLP, built once: the derivatives, the Hessian, the QP.

    Parameters
    ----------
    nlp : LaunchNLP
        A multiple-shooting NLP in the stage-wise layout with assembled derivatives (the SQP's).
    """

    def __init__(self, nlp: LaunchNLP) -> None:
        self.nlp = nlp
        self.jac_fg, self.hessian = sqp_functions(nlp)
        w, p = nlp.nlp["x"], nlp.nlp["p"]
        self.fg = ca.Function("nlp_fg", [w, p], [nlp.nlp["f"], nlp.nlp["g"]], ["x", "p"], ["f", "g"])
        self.qp = ca.conic("launch_rti_qp", "hpipm",
                           {"h": self.hessian.sparsity_out(0), "a": self.jac_fg.sparsity_out(3)}, qp_options(nlp))

    def linearise(self, raw: RawSolution, p: np.ndarray) -> dict[str, Any]:
        """The QP's data at the primal-dual point ``raw`` with the parameters ``p``: the convexified Hessian
        ``h``, the objective gradient ``grad``, the constraint Jacobian ``jac`` and the rows ``rows`` (the
        preparation phase).

        Parameters
        ----------
        raw : RawSolution
            A point of this NLP (scaled variables and their multipliers).
        p : numpy.ndarray
            Its ``problem_vector``.
        """
        _, grad, rows, jac = self.jac_fg(raw.w, p)
        return {"h": self.hessian(raw.w, p, 1.0, raw.lam_g), "grad": grad, "jac": jac,
                "rows": np.asarray(rows, dtype=float).ravel()}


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
        faster target.
    parameters : numpy.ndarray
        The ``problem_vector`` of the linearisation (``previous``'s problem's).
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
        args = optimizer._arguments(problem, None)
        p = args["p"]
        if not np.array_equal(p, self.parameters):
            changed = [n for n, a, b in zip(PROBLEM_VECTOR.names, p, self.parameters, strict=True) if a != b]
            raise ProblemError(f"problem: {', '.join(changed[:4])}{', ...' if len(changed) > 4 else ''} differ(s) from "
                               "the prepared problem's: the linearisation holds for its model parameters and "
                               "objective weights only; prepare() again from a solution of the new problem",
                               field="problem")
        iteration: RealTimeIteration = optimizer._real_time()
        raw, d = self.point, self.qp_data
        start = time.perf_counter()
        qp = iteration.qp(h=d["h"], g=d["grad"], a=d["jac"], lbx=args["lbx"] - raw.w, ubx=args["ubx"] - raw.w,
                          lba=args["lbg"] - d["rows"], uba=args["ubg"] - d["rows"], lam_x0=raw.lam_x,
                          lam_a0=raw.lam_g)
        qp_stats = iteration.qp.stats()
        solved = bool(qp_stats.get("success", False))
        if solved:
            w, lam_g, lam_x = raw.w + np.asarray(qp["x"], dtype=float).ravel(), qp["lam_a"], qp["lam_x"]
        else:  # no step from a failed QP: the plan stays where it was, and the result says why
            w, lam_g, lam_x = raw.w, raw.lam_g, raw.lam_x
        f, g = iteration.fg(w, p)
        solve_time = time.perf_counter() - start
        solution = {"x": w, "f": f, "g": g, "lam_g": lam_g, "lam_x": lam_x}
        status = None if solved else f"QP_failed: {qp_stats.get('return_status', 'unknown')}"
        return optimizer._real_time_result(problem, solution, args, solve_time, status, assess)
