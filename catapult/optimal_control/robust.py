"""The robust launch profile: one thrust command whose bounds hold in every one of K parameter scenarios.

A multi-scenario optimal control problem in the manner of do-mpc's robust horizon (its ``n_robust``
scenario tree, one branch per parameter sample): K copies of the powered phase's trajectory, each with its
own model parameter vector ``p_k`` (the scenario's configuration, ``LaunchProblem.parameters()``), all
driven by one **shared command** ``c(t)`` of the linear motor and one shared release time ``T_p``.

Scenario k delivers ``F_k = f_k c`` (``f_k`` its ``motor.force_factor``, delivered over commanded thrust,
:mod:`catapult.simulate.thrust`), so each copy is the single-scenario NLP (:class:`~.nlp.LaunchNLP`, the
same compiled stage functions) in its delivered thrust, with its motor limits on the command
(``max_force_N``, ``max_slew_Nps`` times ``f_k``; the copper loss ``k F_cmd^2 = (k / f_k^2) F_k^2``:
:func:`scenario_problem`). The coupling rows say that the copies fly one command::

    F_k(0) / f_k = F_1(0) / f_1          (when F(0) is free; with thrust_starts_at_zero each copy fixes it)
    (dF_k/dt)_j / f_k = (dF_1/dt)_j / f_1    j = 0 .. N-1 (the control of every interval)
    T_p,k = T_p,1,   a_peak,k = a_peak,1      (one release time, one epigraph of the peak)

Constraints: every copy's own path rows (gaps, UAV acceleration, hook force, power, the peak epigraph) at
every node and interior point, its thrust and slew boxes, and at ``T_p`` its release rows with the
**release speed as a lower bound**: ``v_k(T_p) >= target - speed_tolerance_mps`` and the position within the
powered section. Why a lower bound: the issue states that "the release speed the UAV needs is a hard
requirement"; one open-loop command cannot put K different launchers at one speed at one time, but it can
bring every one of them to at least that speed within the powered section, and the launcher releases the
UAV when its speed reaches the target (``launch.release = "speed"``, which :func:`robust_verification_config`
sets). Every scenario then releases at the target, at or before ``T_p``, inside bounds that hold up to
``T_p``; the closed loop (:mod:`catapult.control`) corrects the rest.

Objective: the problem's declared objective with the peak acceleration taken over every scenario (the shared
epigraph: the worst peak) and the integral terms averaged over the scenarios (do-mpc's equal weights). For K = 1
and the nominal parameters this is the nominal NLP with the release speed's upper bound dropped, which the
peak-acceleration optimum does not press against: the same optimum.

Transcription and solver: the K copies are coupled through their controls, so the NLP loses the stage-wise
structure the SQP's Riccati QPs need (every stage of copy k couples to the same stage of copy 1). It is
solved by IPOPT on the block-diagonal derivatives of the copies (each copy's ``grad_f``, ``jac_g`` and
``hess_lag`` assembled from the already compiled stages, :mod:`~.derivatives`) plus the constant coupling
rows: no new stage library is built whatever K. Stacking the K states into one stage state instead would keep
the SQP but build a new stage library per K (the measurement is in ``benchmarks/README.md``). The braking
phase is not part of the robust problem (the cart alone after the release; the launcher's brake is not a
function of the command), so the problem is solved with ``braking = False``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from catapult.contract.schema import ReleaseMode
from catapult.model.equilibrium import rest_equilibrium
from catapult.model.parameters import CatapultConfig, config_to_dict, with_values
from catapult.model.profiles import Axis, ProfileTable, Quantity
from catapult.optimal_control.constraints import ConstraintKind
from catapult.optimal_control.errors import InfeasibleTarget, ProblemError, SolverFailed
from catapult.optimal_control.layouts import POWERED_Z
from catapult.optimal_control.nlp import LaunchNLP, Scales
from catapult.optimal_control.optimizer import LaunchOptimizer, check_start, check_target
from catapult.optimal_control.problem import LaunchProblem
from catapult.optimal_control.result import OptimalLaunch, RawSolution, build_result
from catapult.optimal_control.solver import Solver, SolverChoice, SolverStats, constraint_violation, solver_status
from catapult.optimal_control.stability import check_rk4_steps
from catapult.optimal_control.transcription import MultipleShooting, Transcription

__all__ = [
    "DEFAULT_SCENARIOS",
    "RobustLaunch",
    "RobustNLP",
    "robust_verification_config",
    "scenario_problem",
    "solve_robust",
]

#: Default number of scenarios (the nominal and four samples). With s support scenarios (here one: the weakest
#: launcher, which sets the release time), the scenario approach's expected violation probability of a fresh
#: sample is about s / (K + 1) (Campi and Garatti, "The exact feasibility of randomized solutions of uncertain
#: convex programs", 2008; for this non-convex problem an estimate, measured by the verification): K = 5 is
#: about 1/6, and every scenario costs one more copy of the NLP (IPOPT's time grows about linearly,
#: ``benchmarks/README.md``). A lower risk asks for K of about s / risk.
DEFAULT_SCENARIOS = 5


def _force_factor(config: CatapultConfig) -> float:
    return float(config.motor.force_factor)


def scenario_problem(problem: LaunchProblem, config: CatapultConfig) -> LaunchProblem:
    """The single-scenario problem of ``config`` in its delivered thrust ``F = f c`` (``f`` its force factor).

    The motor's limits bound the command ``c``: ``motor.max_force_N`` and ``motor.max_slew_Nps`` times ``f``
    bound ``F``; the copper loss ``k c^2`` is ``(k / f^2) F^2``. Everything else is the problem's, powered phase
    only (``braking = False``).

    Parameters
    ----------
    problem : LaunchProblem
        The declared problem (its target, tolerances, gap bounds, objective, records).
    config : CatapultConfig
        The scenario's configuration.
    """
    f = _force_factor(config)
    motor = config.motor
    delivered = with_values(config, {"motor.max_force_N": motor.max_force_N * f,
                                     "motor.max_slew_Nps": motor.max_slew_Nps * f,
                                     "motor.copper_loss_WpN2": motor.copper_loss_WpN2 / f**2})
    target = problem.target
    return problem.replace(config=delivered, braking=False, target_speed_mps=target)


def robust_verification_config(config: CatapultConfig, target_speed_mps: float) -> CatapultConfig:
    """``config`` with the release the robust profile is planned for: when the speed reaches the target.

    Parameters
    ----------
    config : CatapultConfig
        A scenario's (or a fresh sample's) configuration.
    target_speed_mps : float
        The release speed [m/s].
    """
    return with_values(config, {"launch.release": ReleaseMode.SPEED.value,
                                "launch.release_speed_mps": float(target_speed_mps)})


class RobustNLP:
    """K copies of the powered phase's :class:`~.nlp.LaunchNLP`, one command shared (module docstring).

    Decision vector ``W = [w_1; ...; w_K]`` (each ``w_k`` the layout of :attr:`base`, ``n_w`` entries),
    parameters ``P = [p_1; ...; p_K]`` (each the base NLP's, :meth:`~.nlp.LaunchNLP.parameters`: the scenario's
    :data:`~.layouts.PROBLEM_VECTOR` and the one :attr:`scales` of every copy), rows
    ``[g_1; ...; g_K; coupling]``: ``K n_g`` rows of the copies and ``(K - 1) (N + 2)`` coupling rows (``N + 3``
    when ``F(0)`` is free). The derivatives are block diagonal in the copies plus the coupling rows' constant
    Jacobian (:meth:`derivative_options`).

    Parameters
    ----------
    problem : LaunchProblem
        The nominal scenario's problem (:func:`scenario_problem`): its scales (:attr:`scales`) are every copy's,
        so that the coupling rows compare the copies' scaled commands entry by entry.
    transcription : Transcription
        Multiple shooting (the default) or collocation.
    force_factors : sequence of float
        ``f_k`` of every scenario (K entries).
    couple_start : bool
        Whether ``F(0)`` is free and so coupled (``not problem.thrust_starts_at_zero``).
    compiled : bool, optional
        The stage functions compiled (:class:`~.nlp.LaunchNLP`).

    Attributes
    ----------
    base : LaunchNLP
        The single-scenario NLP every copy evaluates.
    scales : Scales
        The variable scales of every copy (the nominal problem's).
    K, n_w, n_g : int
        Scenarios, and the sizes of ``W`` and of the rows.
    nlp : dict
        ``{"x", "p", "f", "g"}`` for ``casadi.nlpsol``.
    """

    def __init__(self, problem: LaunchProblem, transcription: Transcription, force_factors: Sequence[float], *,
                 couple_start: bool = False, compiled: bool | None = None) -> None:
        start = time.perf_counter()
        self.base = base = LaunchNLP(problem, transcription, compiled=compiled)
        self.scales = Scales.for_problem(problem)
        self.force_factors = np.asarray(force_factors, dtype=float)
        self.K = K = int(self.force_factors.size)
        n_w, n_g, n_p = base.n_w, base.n_g, int(base.nlp["p"].numel())
        self.n_p = n_p
        W, P = ca.MX.sym("W", K * n_w), ca.MX.sym("P", K * n_p)
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", K * n_g)
        d = base.derivative_options()
        w_of = [W[k * n_w:(k + 1) * n_w] for k in range(K)]
        p_of = [P[k * n_p:(k + 1) * n_p] for k in range(K)]
        fs, grads, gs, jacs, hessians = [], [], [], [], []
        for k in range(K):
            f_k, grad_k = d["grad_f"](w_of[k], p_of[k])
            g_k, jac_k = d["jac_g"](w_of[k], p_of[k])
            hessians.append(d["hess_lag"](w_of[k], p_of[k], lam_f / K, lam_g[k * n_g:(k + 1) * n_g]))
            fs.append(f_k)
            grads.append(grad_k)
            gs.append(g_k)
            jacs.append(jac_k)
        self.coupling = self._coupling(couple_start)
        C = self.coupling
        f = sum(fs) / K
        g = ca.vertcat(*gs, ca.mtimes(C, W))
        jac = ca.vertcat(ca.diagcat(*jacs), C)
        self.n_w, self.n_g = K * n_w, int(g.numel())
        self.nlp = {"x": W, "p": P, "f": f, "g": g}
        self._derivatives = {
            "grad_f": ca.Function("robust_grad_f", [W, P], [f, ca.vertcat(*grads) / K], ["x", "p"], ["f", "grad"]),
            "jac_g": ca.Function("robust_jac_g", [W, P], [g, jac], ["x", "p"], ["g", "jac"]),
            "hess_lag": ca.Function("robust_hess_l", [W, P, lam_f, lam_g], [ca.diagcat(*hessians)],
                                    ["x", "p", "lam_f", "lam_g"], ["hess"]),
            "no_nlp_grad": True,
        }
        self.build_time_s = time.perf_counter() - start

    def _coupling(self, couple_start: bool) -> ca.DM:
        """The constant coupling matrix (rows: one per coupled entry of every copy after the first)."""
        base, K, n_w = self.base, self.K, self.base.n_w
        f = self.force_factors
        shared = [base.decision.idx_dF.reshape(-1)]  # the command's rate on every interval, in the delivered thrust
        if couple_start:
            shared.append(np.atleast_1d(base.decision.idx_pz[0, POWERED_Z.index("thrust_N")]))
        commanded = np.concatenate(shared)
        common = np.array([base.decision.idx_duration[0], base.decision.idx_peak[0]])
        rows, cols, vals = [], [], []
        r = 0
        for k in range(1, K):
            for i in commanded:  # F_k / f_k - F_1 / f_1 = 0, times f_1 (w is scaled alike in every copy)
                rows += [r, r]
                cols += [k * n_w + int(i), int(i)]
                vals += [f[0] / f[k], -1.0]
                r += 1
            for i in common:
                rows += [r, r]
                cols += [k * n_w + int(i), int(i)]
                vals += [1.0, -1.0]
                r += 1
        matrix = np.zeros((r, K * n_w))
        matrix[rows, cols] = vals
        return ca.sparsify(ca.DM(matrix))

    def derivative_options(self) -> dict[str, ca.Function | bool]:
        """``casadi.nlpsol`` options handing IPOPT the derivatives (block diagonal plus the coupling rows)."""
        return self._derivatives

    def bounds(self, problems: Sequence[LaunchProblem]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Scaled ``(lbx, ubx, lbg, ubg)``: each copy's :meth:`~.nlp.LaunchNLP.bounds`, its release speed's upper
        bound dropped, and the coupling rows ``= 0``.

        Parameters
        ----------
        problems : sequence of LaunchProblem
            The K scenario problems (:func:`scenario_problem`).
        """
        parts = [self.base.bounds(p, self.scales) for p in problems]
        speed = self.base.row_kind == ConstraintKind.RELEASE_SPEED
        for part in parts:
            part[3][speed] = np.inf
        n_c = self.n_g - self.K * self.base.n_g
        lbx, ubx = (np.concatenate([p[i] for p in parts]) for i in (0, 1))
        lbg, ubg = (np.concatenate([*(p[i] for p in parts), np.zeros(n_c)]) for i in (2, 3))
        return lbx, ubx, lbg, ubg

    def parameters(self, problems: Sequence[LaunchProblem]) -> np.ndarray:
        """``P``: each scenario's NLP parameters in :attr:`scales`.

        Parameters
        ----------
        problems : sequence of LaunchProblem
            The K scenario problems.
        """
        return np.concatenate([self.base.parameters(p, self.scales) for p in problems])

    def start(self, nominal: OptimalLaunch) -> np.ndarray:
        """The start ``W``: the nominal optimum (in :attr:`scales`) in every copy, its thrust and rate scaled to the
        copy's delivered thrust (the command shared).

        Parameters
        ----------
        nominal : OptimalLaunch
            The nominal scenario's optimum on :attr:`base`.
        """
        base, d = self.base, self.base.decision
        thrust = np.concatenate([d.idx_pz[:, POWERED_Z.index("thrust_N")].ravel(), d.idx_dF.ravel()])
        if d.idx_ph.size:
            thrust = np.concatenate([thrust, d.idx_ph[..., POWERED_Z.index("thrust_N")].ravel()])
        copies = []
        for k in range(self.K):
            w = base.rescaled(nominal.raw.w, nominal.raw.lam_x, nominal.raw.lam_g, nominal.raw.scales,
                              self.scales)[0].copy()
            w[thrust] *= self.force_factors[k] / self.force_factors[0]
            copies.append(w)
        return np.concatenate(copies)


@dataclass(frozen=True)
class RobustLaunch:
    """The robust profile and what it costs.

    Attributes
    ----------
    problem : LaunchProblem
        The declared problem (the nominal configuration; solved without braking).
    scenarios : tuple of CatapultConfig
        The K scenarios, the nominal first.
    launches : tuple of OptimalLaunch
        Every scenario's trajectory under the shared command, in its delivered thrust
        (``launches[0]`` the nominal scenario's).
    nominal : OptimalLaunch
        The nominal-only optimum (the same transcription, the nominal scenario alone, release speed = target).
    objective : float
        The robust objective: the worst peak (its weight) plus the scenarios' mean integral terms.
    stats : SolverStats
        The robust solve's statistics (IPOPT).
    build_time_s : float
        Construction of the multi-scenario NLP [s].
    """

    problem: LaunchProblem
    scenarios: tuple[CatapultConfig, ...]
    launches: tuple[OptimalLaunch, ...]
    nominal: OptimalLaunch
    objective: float
    stats: SolverStats
    build_time_s: float

    @property
    def K(self) -> int:
        """Number of scenarios."""
        return len(self.scenarios)

    @property
    def end_time_s(self) -> float:
        """The shared ``T_p``: the end of the command [s] (every scenario is at the target speed or above by then
        and releases when it reaches it)."""
        return self.launches[0].release_time_s

    @property
    def command_t_s(self) -> np.ndarray:
        """Node times of the command [s]."""
        return self.launches[0].profile.t_s

    @property
    def command_N(self) -> np.ndarray:
        """The shared command at the nodes [N] (the nominal scenario's delivered thrust over its force factor)."""
        return self.launches[0].profile.thrust_N / _force_factor(self.scenarios[0])

    @property
    def nominal_peak_accel_mps2(self) -> float:
        """Peak along-track acceleration of the robust profile in the nominal scenario [m/s^2]."""
        return self.launches[0].peak_accel_mps2

    @property
    def worst_peak_accel_mps2(self) -> float:
        """The largest peak over the scenarios [m/s^2]."""
        return max(launch.peak_accel_mps2 for launch in self.launches)

    @property
    def price_of_robustness(self) -> dict[str, float]:
        """The nominal scenario's peak and objective under the robust profile against the nominal-only optimum's
        (their differences and ratios)."""
        peak, peak0 = self.nominal_peak_accel_mps2, self.nominal.peak_accel_mps2
        obj, obj0 = self.launches[0].objective, self.nominal.objective
        return {
            "nominal_peak_accel_mps2": peak, "nominal_only_peak_accel_mps2": peak0,
            "peak_increase_mps2": peak - peak0, "peak_ratio": peak / peak0,
            "nominal_objective": obj, "nominal_only_objective": obj0,
            "objective_ratio": obj / obj0 if obj0 else math.nan,
            "worst_peak_accel_mps2": self.worst_peak_accel_mps2, "robust_objective": self.objective,
        }

    def profile_table(self) -> ProfileTable:
        """The shared command as a ``catapult-profile/1`` thrust table against time (linear between the nodes,
        exact), without a UAV thrust of its own (every launch flies its configuration's)."""
        meta = {"generator": "catapult.optimal_control.robust", "status": self.stats.return_status,
                "scenarios": self.K, "target_speed_mps": self.problem.target,
                "release": "when the speed reaches the target (launch.release = 'speed')",
                "end_time_s": self.end_time_s, "transcription": self.nominal.transcription}
        return ProfileTable(Axis.TIME, Quantity.THRUST, self.command_t_s.copy(), self.command_N.copy(), None, meta)

    def summary(self) -> dict[str, Any]:
        """The headline numbers as plain data (the CLI's ``robust`` object)."""
        return {
            "scenarios": self.K,
            "status": self.stats.return_status,
            "success": self.stats.success,
            "iterations": self.stats.iterations,
            "solve_time_s": self.stats.solve_time_s,
            "build_time_s": self.build_time_s,
            "end_time_s": self.end_time_s,
            "speeds_at_end_mps": [launch.release_speed_mps for launch in self.launches],
            "positions_at_end_m": [launch.release_position_m for launch in self.launches],
            "min_gaps_m": [launch.min_gap_m for launch in self.launches],
            "peaks_accel_mps2": [launch.peak_accel_mps2 for launch in self.launches],
            "force_factors": [_force_factor(c) for c in self.scenarios],
            "price_of_robustness": self.price_of_robustness,
        }


def _scenarios(problem: LaunchProblem, scenarios: Sequence[CatapultConfig]) -> tuple[CatapultConfig, ...]:
    if isinstance(scenarios, CatapultConfig) or not isinstance(scenarios, Sequence) or isinstance(scenarios, str):
        raise ProblemError(f"scenarios = {scenarios!r}: expected a sequence of CatapultConfig, the nominal first",
                           field="scenarios")
    scenarios = tuple(scenarios)
    if len(scenarios) < 1:
        raise ProblemError("scenarios = (): expected K >= 1 configurations, the nominal first", field="scenarios")
    for i, config in enumerate(scenarios):
        if not isinstance(config, CatapultConfig):
            raise ProblemError(f"scenarios[{i}] = {config!r}: expected a CatapultConfig", field="scenarios")
    if config_to_dict(scenarios[0]) != config_to_dict(problem.config):
        raise ProblemError("scenarios[0]: expected the problem's own configuration (the nominal scenario, whose "
                           "trajectory gives the price of robustness)", field="scenarios")
    return scenarios


def solve_robust(problem: LaunchProblem, scenarios: Sequence[CatapultConfig], *,
                 transcription: Transcription | None = None, solver: Solver | None = None,
                 nominal: OptimalLaunch | None = None, raise_on_failure: bool = True) -> RobustLaunch:
    """Solve the multi-scenario problem: one command for every scenario (module docstring).

    Parameters
    ----------
    problem : LaunchProblem
        The declared problem on the nominal configuration (solved without its braking phase).
    scenarios : sequence of CatapultConfig
        The K >= 1 scenarios, the nominal (``problem.config``) first
        (:func:`catapult.studies.robust.draw_scenarios` draws them from an ``[uncertainty]`` table).
    transcription : Transcription, optional
        ``MultipleShooting(100)`` (RK4) by default.
    solver : Solver, optional
        IPOPT's settings (:class:`~.solver.Solver` with ``choice = "ipopt"``, the default).
    nominal : OptimalLaunch, optional
        The nominal-only optimum on the same transcription, when already solved (solved here otherwise, with
        the transcription's default solver).
    raise_on_failure : bool
        Raise :class:`~.errors.SolverFailed` when IPOPT does not converge.

    Raises
    ------
    ProblemError
        Bad scenarios (naming ``scenarios``), a solver other than IPOPT, scenarios that cannot share the
        start (field ``thrust_starts_at_zero``), or any scenario's own refusal (target, start, RK4 steps).
    """
    scenarios = _scenarios(problem, scenarios)
    transcription = MultipleShooting(100) if transcription is None else transcription
    solver = Solver(SolverChoice.IPOPT) if solver is None else solver
    if solver.choice is not SolverChoice.IPOPT:
        raise ProblemError(f"solver = {solver.choice.value!r}: the scenarios' coupling breaks the stage structure "
                           "the SQP and fatrop need; expected 'ipopt'", field="solver")
    problems = [scenario_problem(problem, c) for c in scenarios]
    factors = [_force_factor(c) for c in scenarios]
    for k, p in enumerate(problems):  # each scenario's own refusals, naming the scenario
        try:
            check_target(p)
        except InfeasibleTarget as exc:
            raise exc.from_source(f"the target speed in scenarios[{k}]") from None
        try:
            check_start(p)
            check_rk4_steps(p, transcription)
        except ProblemError as exc:
            raise ProblemError(f"scenarios[{k}]: {exc}", field=exc.field) from None
    if problem.thrust_starts_at_zero:  # each copy fixes F(0) to its holding thrust: one command must hold all
        commands = [float(rest_equilibrium(c).u[0]) / f for c, f in zip(scenarios, factors, strict=True)]
        if max(commands) - min(commands) > 1e-9 * max(1.0, max(abs(c) for c in commands)):
            raise ProblemError(f"thrust_starts_at_zero = True: the scenarios' holding commands differ "
                               f"({min(commands):.6g} to {max(commands):.6g} N, an inclined base): expected one "
                               "start for all (set thrust_starts_at_zero = False)", field="thrust_starts_at_zero")
    if nominal is None:
        nominal = LaunchOptimizer(problems[0], transcription).solve()
    robust = RobustNLP(problems[0], transcription, factors, couple_start=not problem.thrust_starts_at_zero,
                       compiled=solver.compiled)
    fn = ca.nlpsol("launch_robust", "ipopt", robust.nlp, solver.plugin_options(robust, warm=False))  # type: ignore[arg-type]
    lbx, ubx, lbg, ubg = robust.bounds(problems)
    parameters = robust.parameters(problems)
    start = time.perf_counter()
    solution = fn(x0=robust.start(nominal), lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=parameters)
    solve_time = time.perf_counter() - start
    raw_stats = fn.stats()
    stats = SolverStats("ipopt", robust.build_time_s, solve_time, int(raw_stats.get("iter_count", -1)),
                        solver_status(raw_stats), bool(raw_stats.get("success", False)), False, None,
                        constraint_violation(solution, (lbx, ubx, lbg, ubg)))
    x, lam_g, lam_x, g = (np.asarray(solution[k], dtype=float).ravel() for k in ("x", "lam_g", "lam_x", "g"))
    n_w, n_g = robust.base.n_w, robust.base.n_g
    launches = tuple(
        build_result(robust.base, p, RawSolution(x[k * n_w:(k + 1) * n_w], lam_g[k * n_g:(k + 1) * n_g],
                                                 lam_x[k * n_w:(k + 1) * n_w], g[k * n_g:(k + 1) * n_g], robust.scales),
                     stats, transcription=transcription.describe(), solver=f"{solver.describe()}, {len(problems)} "
                     "scenarios")
        for k, p in enumerate(problems))
    result = RobustLaunch(problem.replace(braking=False), scenarios, launches, nominal,
                          float(np.asarray(solution["f"]).ravel()[0]), stats, robust.build_time_s)
    if raise_on_failure and not stats.success:
        raise SolverFailed(stats.return_status, result, "the scenarios may admit no common command: fewer or "
                           "milder scenarios, or a lower target")
    return result

