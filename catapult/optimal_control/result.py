"""The result of an optimisation: the profile, the active constraints, the solver's statistics.

:class:`OptimalLaunch` holds the solution in physical units sampled at the nodes (:class:`LaunchProfile` for
the powered phase, :class:`BrakingProfile` for the cart alone), the constraints that are active
(:class:`ActiveConstraint`, within a tolerance on the scaled rows), the objective and its terms, the
:class:`~.solver.SolverStats` and the raw primal-dual solution for warm starts. The thrust profile exports as
a ``catapult-profile/1`` table (thrust against time, exactly the piecewise-linear thrust of the solution, which
``catapult simulate --profile`` reads) and :meth:`OptimalLaunch.verify` simulates it, braking as planned, with
the variable-step integrator of :mod:`catapult.simulate`: the :class:`Verification` holds the worst simulated
value of every path bound of both phases (:class:`PathCheck`) and :meth:`Verification.violations` those beyond
their bound by more than :data:`VERIFIED_TOLERANCE`. :class:`VerifiedLaunch` is the outcome of
:meth:`~.optimizer.LaunchOptimizer.solve_verified`, which re-solves until they hold (:class:`RefinementRound`).
"""

from __future__ import annotations

import math
import os
import weakref
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from catapult.contract.model import OUTPUTS, STANDARD_GRAVITY_MPS2, STATE
from catapult.model.parameters import ReleaseMode, with_values
from catapult.model.profiles import Axis, BrakeSchedule, ProfileTable, Quantity
from catapult.optimal_control.constraints import BUILTIN_CONSTRAINTS, Constraint
from catapult.optimal_control.errors import ProblemError
from catapult.optimal_control.layouts import BRAKING_Z, PhaseName
from catapult.optimal_control.nlp import LaunchNLP, Scales, Unpacked
from catapult.optimal_control.problem import OBJECTIVE_UNITS, ConstraintKind, LaunchProblem, Objective
from catapult.optimal_control.solver import SolverStats
from catapult.simulate.options import AttachmentModel, IntegratorKind
from catapult.simulate.result import LaunchOutcome

__all__ = ["VERIFIED_TOLERANCE", "ActiveConstraint", "BoundSide", "BrakingProfile", "LaunchProfile", "OptimalLaunch",
           "PathCheck", "RawSolution", "RefinementAction", "RefinementRound", "Verification", "VerifiedLaunch",
           "build_result", "check_tolerance"]

#: Default tolerance of the active set, on the scaled rows (gaps in mm, forces in 100 N ... see nlp): an interior
#: point solution keeps a weakly active constraint a little off its bound (slack = barrier / multiplier).
ACTIVE_TOLERANCE = 1e-4

#: Relative tolerance of a verified bound [-]: a path bound holds in simulation when the simulated value is beyond
#: it by at most 0.05 % of the bound. The reference (CVODES, rtol 1e-8, sampled every 1 ms) is orders of magnitude
#: more accurate than that, so what exceeds it is the transcription's discretisation error between its points: on
#: the default mesh (Radau, N = 50) every path constraint of the default problem and of an active 8 mm gap bound
#: stays within it (tests/test_optimal_control_result.py), while a coarse mesh's error (N = 20: 0.9 % on the gap)
#: shows beyond it.
VERIFIED_TOLERANCE = 5e-4


class BoundSide(StrEnum):
    """Which bound of a constraint is active.

    Attributes
    ----------
    LOWER, UPPER
        The lower or the upper bound.
    EQUALITY
        An equality constraint (both bounds equal).
    """

    LOWER = "lower"
    UPPER = "upper"
    EQUALITY = "equality"


_TRACK = OUTPUTS["track"]


@dataclass(frozen=True)
class ActiveConstraint:
    """One constraint at its bound.

    Attributes
    ----------
    kind : ConstraintKind
        What it is.
    phase : PhaseName
        ``"powered"`` or ``"braking"``.
    stage : int
        Stage of the NLP (the interval or node index, see :mod:`~.nlp`).
    point : int
        0 a node, ``j >= 1`` the j-th interior point of the interval, -1 a terminal condition.
    time_s : float
        Time from the start of the launch [s].
    value, bound : float
        The constrained quantity and its bound (physical units).
    side : BoundSide
        ``"lower"``, ``"upper"`` or ``"equality"``.
    name : str
        The constraint record's name (:mod:`~.constraints`; a built-in one's is its kind's value).
    """

    kind: ConstraintKind
    phase: PhaseName
    stage: int
    point: int
    time_s: float
    value: float
    bound: float
    side: BoundSide
    name: str = ""


@dataclass(frozen=True)
class LaunchProfile:
    """The powered phase at its nodes.

    Attributes
    ----------
    t_s : numpy.ndarray
        Time [s] (N+1).
    thrust_N : numpy.ndarray
        Motor thrust (linear between nodes) [N].
    thrust_rate_Nps : numpy.ndarray
        Its rate on the interval starting at each node [N/s] (the last repeats the one before).
    accel_mps2 : numpy.ndarray
        Along-track acceleration of the pole [m/s^2].
    speed_mps, position_m : numpy.ndarray
        Speed and distance along the rails [m/s, m].
    gaps_m : numpy.ndarray
        The four gaps (N+1, 4) [m].
    pitch_rad : numpy.ndarray
        Pitch of the cart relative to the rails [rad].
    uav_accel_mps2 : numpy.ndarray
        UAV acceleration along ``x_c`` [m/s^2].
    hook_force_N : numpy.ndarray
        Norm of the hook force [N].
    power_W : numpy.ndarray
        Mechanical motor power ``F v`` [W].
    state : numpy.ndarray
        The 12-state (N+1, 12).
    """

    t_s: np.ndarray
    thrust_N: np.ndarray
    thrust_rate_Nps: np.ndarray
    accel_mps2: np.ndarray
    speed_mps: np.ndarray
    position_m: np.ndarray
    gaps_m: np.ndarray
    pitch_rad: np.ndarray
    uav_accel_mps2: np.ndarray
    hook_force_N: np.ndarray
    power_W: np.ndarray
    state: np.ndarray


@dataclass(frozen=True)
class BrakingProfile:
    """The braking phase of the cart alone at its nodes.

    Attributes
    ----------
    t_s : numpy.ndarray
        Time from the start of the launch [s] (Nb+1).
    brake_force_N : numpy.ndarray
        Braking force on the interval starting at each node [N] (the last repeats the one before).
    accel_mps2, speed_mps, position_m : numpy.ndarray
        Along the rails [m/s^2, m/s, m].
    gaps_m : numpy.ndarray
        (Nb+1, 4) [m].
    pitch_rad : numpy.ndarray
        [rad].
    state : numpy.ndarray
        (Nb+1, 12).
    """

    t_s: np.ndarray
    brake_force_N: np.ndarray
    accel_mps2: np.ndarray
    speed_mps: np.ndarray
    position_m: np.ndarray
    gaps_m: np.ndarray
    pitch_rad: np.ndarray
    state: np.ndarray


@dataclass(frozen=True)
class RawSolution:
    """The scaled primal-dual point, for a warm start of the same NLP.

    Attributes
    ----------
    w, lam_g, lam_x : numpy.ndarray
        Primal variables, constraint and bound multipliers (scaled NLP).
    g : numpy.ndarray
        Scaled constraint values.
    scales : Scales
        The scales they are expressed in (the solve's: :meth:`~.nlp.LaunchNLP.unpack` and
        :meth:`~.nlp.LaunchNLP.rescaled` take them).
    """

    w: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray
    g: np.ndarray
    scales: Scales


def check_tolerance(tolerance: Any) -> float:
    """``tolerance`` as a float, or :class:`~.errors.ProblemError` naming it unless a finite number >= 0.

    Parameters
    ----------
    tolerance : float
        A relative tolerance of the verified bounds [-].
    """
    if isinstance(tolerance, bool) or not isinstance(tolerance, int | float) or not math.isfinite(tolerance) \
            or tolerance < 0:
        raise ProblemError(f"tolerance = {tolerance!r}: expected a finite relative tolerance >= 0 (such as "
                           f"{VERIFIED_TOLERANCE:g})", field="tolerance")
    return float(tolerance)


#: How :meth:`PathCheck.describe` shows a value of each unit (unit shown, factor): gaps in mm.
_DISPLAY: dict[str, tuple[str, float]] = {"m": ("mm", 1e3)}


@dataclass(frozen=True)
class PathCheck:
    """The worst simulated value of one bound of a path constraint in one phase.

    Attributes
    ----------
    kind : ConstraintKind
        The constraint.
    value : float
        The simulated value closest to (or furthest beyond) the bound, in the bound's unit.
    bound : float
        The bound the optimum reports (for ``PEAK_ACCEL``, the reported peak acceleration).
    side : BoundSide
        ``UPPER`` (value <= bound) or ``LOWER`` (value >= bound).
    time_s : float
        When the worst value occurs [s].
    excess : float
        How far the value is beyond the bound (negative: inside, by that margin).
    relative : float
        ``excess / |bound|`` [-].
    phase : PhaseName
        The phase whose samples were checked (``powered``: the attached pair up to the release; ``braking``: the
        cart alone after it).
    name : str
        The constraint record's name (the kind's value for a built-in one).
    unit : str
        The unit of :attr:`value` and :attr:`bound` (SI; the record's).
    """

    kind: ConstraintKind
    value: float
    bound: float
    side: BoundSide
    time_s: float
    excess: float
    relative: float
    phase: PhaseName = PhaseName.POWERED
    name: str = ""
    unit: str = ""

    def __post_init__(self) -> None:
        # a check made by hand names the built-in record of its kind (its name and unit)
        builtin = next((r for r in BUILTIN_CONSTRAINTS if r.kind is self.kind), None)
        if not self.name:
            object.__setattr__(self, "name", builtin.name if builtin is not None else self.kind.value)
        if not self.unit and builtin is not None:
            object.__setattr__(self, "unit", builtin.unit)

    def describe(self) -> str:
        """One line: the name, the simulated value with its unit, the bound, when and in which phase, and how far
        beyond (or inside) it in % of the bound (gaps in mm)."""
        unit, factor = _DISPLAY.get(self.unit, (self.unit, 1.0))
        unit = f" {unit}" if unit else ""
        where = "below its lower" if self.side is BoundSide.LOWER else "above its upper"
        if self.excess <= 0:
            where = "within its lower" if self.side is BoundSide.LOWER else "within its upper"
        beyond = "beyond" if self.excess > 0 else "inside"
        return (f"{self.name} {self.value * factor:.6g}{unit} {where} bound {self.bound * factor:.6g}{unit} at "
                f"t = {self.time_s:.4g} s ({self.phase.value} phase): {abs(self.relative) * 100:.3g} % {beyond}")

    def to_dict(self) -> dict[str, Any]:
        """The check as plain values (the ``violations`` of ``catapult optimize --json``)."""
        return {"kind": self.kind.value, "name": self.name, "phase": self.phase.value, "side": self.side.value,
                "value": self.value,
                "bound": self.bound, "unit": self.unit, "time_s": self.time_s, "excess": self.excess,
                "relative": self.relative, "message": self.describe()}


@dataclass(frozen=True)
class Verification:
    """The optimised profile simulated with :func:`catapult.simulate.simulate_launch`.

    Attributes
    ----------
    release_speed_mps : float or None
        Simulated release speed [m/s] (None when the simulated launch did not release).
    release_speed_mismatch_mps : float or None
        Simulated minus optimised release speed [m/s].
    release_time_s : float or None
        Simulated release time [s].
    min_gap_m : float
        Smallest simulated gap [m].
    outcome : catapult.simulate.LaunchOutcome
        The simulation's outcome (``stopped``, ``rail_contact``, ...).
    integrator : catapult.simulate.IntegratorKind
        The simulation's integrator.
    checks : tuple of PathCheck
        The worst simulated value of every bound the plan holds along each phase, against that bound: in the
        powered phase (the attached samples up to the release) the gaps against both bounds, the UAV
        acceleration, hook force, power, thrust and the peak acceleration (against the peak the optimum
        reports); in the braking phase (the cart alone, braked as planned) the gaps against both bounds.
    result : Any
        The :class:`catapult.simulate.LaunchResult`.
    """

    release_speed_mps: float | None
    release_speed_mismatch_mps: float | None
    release_time_s: float | None
    min_gap_m: float
    outcome: LaunchOutcome
    integrator: IntegratorKind
    checks: tuple[PathCheck, ...] = ()
    result: Any = field(default=None, repr=False)

    @property
    def path(self) -> dict[ConstraintKind, PathCheck]:
        """The check with the largest relative excess of each kind, over both bounds and both phases."""
        worst: dict[ConstraintKind, PathCheck] = {}
        for check in self.checks:
            if check.kind not in worst or check.relative > worst[check.kind].relative:
                worst[check.kind] = check
        return worst

    @property
    def by_name(self) -> dict[str, PathCheck]:
        """The check with the largest relative excess of each constraint record, by the record's name."""
        worst: dict[str, PathCheck] = {}
        for check in self.checks:
            if check.name not in worst or check.relative > worst[check.name].relative:
                worst[check.name] = check
        return worst

    @property
    def worst(self) -> PathCheck | None:
        """The path check with the largest relative excess (None when nothing was checked)."""
        return max(self.checks, key=lambda c: c.relative, default=None)

    def violations(self, tolerance: float = VERIFIED_TOLERANCE) -> tuple[PathCheck, ...]:
        """The checks whose simulated value is beyond its bound by more than ``tolerance`` of the bound, worst first.

        Every bound of :attr:`checks` counts, in every phase the plan bounds (the gaps of both phases against both
        bounds, the powered phase's UAV acceleration, hook force, power, thrust and the reported peak).

        Parameters
        ----------
        tolerance : float
            Relative tolerance [-] (:data:`VERIFIED_TOLERANCE`, 0.05 %, by default), finite and >= 0.

        Raises
        ------
        ProblemError
            A tolerance that is not a finite number >= 0, naming it.
        """
        tolerance = check_tolerance(tolerance)
        beyond = [c for c in self.checks if c.relative > tolerance]
        return tuple(sorted(beyond, key=lambda c: c.relative, reverse=True))


@dataclass(frozen=True)
class OptimalLaunch:
    """An optimised launch (or, on a :class:`~.errors.SolverFailed`, the solver's last iterate).

    Attributes
    ----------
    problem : LaunchProblem
        What was solved.
    transcription, solver : str
        Descriptions of the transcription and the solver.
    status : str
        The solver's return status.
    success : bool
        The solver converged.
    objective : float
        ``sum_i w_i J_i`` of the declared objective (without the braking regularisation).
    terms : dict of Objective to float
        Every term ``J_i`` in its unit (:data:`~.problem.OBJECTIVE_UNITS`), whatever its weight; the peak
        acceleration is the largest along-track acceleration at the powered nodes and interior points (the
        epigraph slack equals it when its weight is positive).
    profile : LaunchProfile
        The powered phase.
    braking : BrakingProfile or None
        The braking phase (None without braking).
    active : tuple of ActiveConstraint
        Constraints at their bounds (inequalities, variable bounds and the release conditions).
    stats : SolverStats
        Timing, iterations, status.
    raw : RawSolution
        For warm starts of the same NLP.
    min_gap_m : float
        Smallest gap over every node and collocation point of both phases [m].
    user_terms : dict of str to float
        The integral of each of the problem's own objective terms (:meth:`~.problem.LaunchProblem.add_objective`),
        by name; ``objective`` includes them with their weights.
    planned : dict of (PhaseName, str) to numpy.ndarray
        Every constraint record's planned values at its rows (nodes, interior points, ends), in the record's unit,
        by phase and name (a record bounded by a :class:`~.constraints.Signal`: its expression, the signal added
        back).
    """

    problem: LaunchProblem
    transcription: str
    solver: str
    status: str
    success: bool
    objective: float
    terms: dict[Objective, float]
    profile: LaunchProfile
    braking: BrakingProfile | None
    active: tuple[ActiveConstraint, ...]
    stats: SolverStats
    raw: RawSolution = field(repr=False)
    min_gap_m: float = math.nan
    user_terms: dict[str, float] = field(default_factory=dict)
    planned: dict[tuple[PhaseName, str], np.ndarray] = field(default_factory=dict, repr=False)

    # -- headline numbers ---------------------------------------------------------------------------------

    @property
    def release_time_s(self) -> float:
        """Time of the release [s]."""
        return float(self.profile.t_s[-1])

    @property
    def release_speed_mps(self) -> float:
        """Speed along the rails at the release [m/s]."""
        return float(self.profile.speed_mps[-1])

    @property
    def release_position_m(self) -> float:
        """Distance along the rails at the release [m]."""
        return float(self.profile.position_m[-1])

    @property
    def peak_accel_mps2(self) -> float:
        """Largest along-track acceleration of the powered phase [m/s^2], over every node and every interior
        point where the path constraints hold (collocation points, or the integrator points of multiple
        shooting)."""
        return self.terms[Objective.PEAK_ACCELERATION]

    @property
    def energy_J(self) -> float:
        """Electrical energy of the powered phase ``int (F v + k F^2) dt`` [J]."""
        return 1e3 * self.terms[Objective.ENERGY]

    @property
    def stop_position_m(self) -> float | None:
        """Where the cart stops [m] (None without braking)."""
        return None if self.braking is None else float(self.braking.position_m[-1])

    @property
    def active_kinds(self) -> frozenset[ConstraintKind]:
        """The kinds of the active constraints."""
        return frozenset(a.kind for a in self.active)

    def active_of(self, kind: ConstraintKind | str) -> tuple[ActiveConstraint, ...]:
        """The active constraints of one kind.

        Parameters
        ----------
        kind : ConstraintKind or str
            The kind.
        """
        kind = ConstraintKind(kind)
        return tuple(a for a in self.active if a.kind is kind)

    # -- export -------------------------------------------------------------------------------------------

    def profile_table(self) -> ProfileTable:
        """The plan as a ``catapult-profile/1`` table: the thrust against time (exact: the thrust is linear between
        nodes) and, with a braking phase, the braking force along the rails (exact: constant over each interval,
        which starts at its node's position)."""
        meta = {
            "generator": "catapult.optimal_control",
            "status": self.status,
            "objective": {o.value: w for o, w in self.problem.objective.items()},
            "transcription": self.transcription,
            "target_speed_mps": self.problem.target,
            "release_time_s": self.release_time_s,
            "release_speed_mps": self.release_speed_mps,
            "release_position_m": self.release_position_m,
        }
        braking = None
        if self.braking is not None:
            braking = BrakeSchedule(self.braking.position_m[:-1].copy(), self.braking.brake_force_N[:-1].copy())
        return ProfileTable(Axis.TIME, Quantity.THRUST, self.profile.t_s.copy(), self.profile.thrust_N.copy(),
                            self.problem.config.launch.uav_thrust_N, meta, braking)

    def save_profile(self, path: str | os.PathLike[str]) -> Path:
        """Write :meth:`profile_table` as JSON, atomically.

        Parameters
        ----------
        path : str or path
            The ``catapult-profile/1`` file to write.
        """
        return self.profile_table().save(path)

    def verification_config(self) -> Any:
        """The configuration the profile is simulated with: released at the optimised release position.

        ``launch.release`` is ``end_of_powered`` and, when the optimum releases before the end of the powered
        section, the powered section is shortened to the release position (the braking section lengthened by
        as much), so that the simulation releases where the optimum does.
        """
        config = self.problem.config
        length = config.track.powered_length_m
        values: dict[str, Any] = {"launch.release": ReleaseMode.END_OF_POWERED.value}
        if self.release_position_m < length - 1e-9:
            values["track.powered_length_m"] = self.release_position_m
            values["track.braking_length_m"] = config.track.braking_length_m + length - self.release_position_m
        return with_values(config, values)

    def verify(self, integrator: IntegratorKind | str | None = None, *, against: LaunchProblem | None = None,
               model: str | None = None) -> Verification:
        """Simulate the plan (thrust and braking; variable-step CVODES by default) and check it against its bounds.

        Parameters
        ----------
        integrator : IntegratorKind or str, optional
            ``catapult.simulate`` integrator (``cvodes`` by default).
        model : str, optional
            The simulation's attached phase, ``"rigid"`` or ``"two-body"`` (cart and UAV on the compliant hook: the
            records are then checked on the two-body phase's signals, the hook-force bound on the hook's dynamic
            force, its ringing included, the UAV's acceleration on its own); by default the model the plan was
            optimised on (:attr:`~.problem.LaunchProblem.model`).
        against : LaunchProblem, optional
            The problem whose bounds the simulation is checked against (the one solved by default): a problem
            solved with tightened gap bounds is checked against the declared ones
            (:meth:`~.optimizer.LaunchOptimizer.solve_verified`). Its configuration must be the solved one's.
        """
        from catapult.simulate import simulate_launch

        if against is not None and against.config != self.problem.config:
            raise ProblemError("against: a problem of another configuration than the one solved (the plan is "
                               "simulated with the solved one's): expected the same config", field="against")
        result = simulate_launch(self.verification_config(), self.profile_table(), integrator=integrator,
                                 model=self.problem.model if model is None else model)
        summary = result.summary
        speed = summary.get("release_speed_mps")
        return Verification(
            release_speed_mps=None if speed is None else float(speed),
            release_speed_mismatch_mps=None if speed is None else float(speed) - self.release_speed_mps,
            release_time_s=summary.get("release_time_s"),
            min_gap_m=float(summary["min_gap_m"]),
            outcome=LaunchOutcome(summary["outcome"]),
            integrator=IntegratorKind(summary["integrator"]),
            checks=self._path_checks(result, self.problem if against is None else against),
            result=result,
        )

    def _path_checks(self, result: Any, problem: LaunchProblem) -> tuple[PathCheck, ...]:
        """The worst simulated value of each bound of each constraint record along each phase (see
        :attr:`Verification.checks`): each record's expression evaluated on the simulated states
        (:attr:`~.phases.Phase.check`), against the bounds of ``problem``; a record bounded by a :class:`Signal`
        (the peak epigraph) against the plan's largest value of its expression."""
        from catapult.optimal_control.phases import braking_phase, powered_phase

        lim = problem.limits()
        problem_vector = problem.parameters()
        records, terms = self.problem.records, self.problem.objective_terms
        attached = result.attached
        uniform = self.problem.uniform_rail
        # the two-body model's state is the cart's then the UAV's: its records read the two-body phase's signals
        # (the hook force the hook's own dynamic force), whichever model the plan was optimised on
        model = AttachmentModel.TWO_BODY if attached.x.shape[1] > STATE.size else AttachmentModel.RIGID
        samples = [(powered_phase(records, terms, uniform, model), attached.t,
                    np.column_stack([attached.x, attached.monitored("thrust_N")]),
                    [self.release_time_s, self.peak_accel_mps2])]
        if self.braking is not None and result.cart is not None:  # the plan bounds the cart after release
            samples.append((braking_phase(records, terms, uniform), result.cart.t, result.cart.x,
                            [float(self.braking.t_s[-1] - self.release_time_s)]))
        checks = []
        for phase, t, z, phase_globals in samples:
            out = phase.check.map(t.size)(z.T, np.array(phase_globals), problem_vector)
            out = out if isinstance(out, tuple | list) else [out]
            for record, values in zip(phase.checks, out, strict=True):
                values = np.atleast_2d(np.array(values))
                lo, hi = record.bounds(lim)
                if record.signal_bound is not None:  # bounded by a variable of the plan: its planned extreme
                    lo, hi = (-math.inf, self.planned_extreme(record)) if record.upper is not None else \
                        (self.planned_extreme(record), math.inf)
                for side, bound in ((BoundSide.LOWER, lo), (BoundSide.UPPER, hi)):
                    if not math.isfinite(bound):
                        continue
                    excess = (values.max(axis=0) - bound if side is BoundSide.UPPER else bound - values.min(axis=0))
                    k = int(np.argmax(excess))
                    value = float(values[:, k].max() if side is BoundSide.UPPER else values[:, k].min())
                    # relative to the bound, or to the record's scale for a bound at 0
                    relative = float(excess[k] / (abs(bound) if bound != 0.0 else record.scale))
                    checks.append(PathCheck(record.kind, value, float(bound), side, float(t[k]), float(excess[k]),
                                            relative, phase.name, record.name, record.unit))
        return tuple(checks)

    def planned_extreme(self, record: Constraint) -> float:
        """The plan's largest (upper bound) or smallest (lower bound) value of a record's expression over its rows.

        Parameters
        ----------
        record : Constraint
            A constraint record of the solved problem.
        """
        values = np.asarray(self.planned.get((record.phase, record.name), ()), dtype=float)
        if values.size == 0:
            raise ProblemError(f"constraint {record.name!r}: no rows in this solution", field="record")
        return float(values.max() if record.upper is not None else values.min())

    def summary(self) -> dict[str, Any]:
        """The numbers of ``catapult optimize --json`` (plain Python types)."""
        g = STANDARD_GRAVITY_MPS2
        return {
            "status": self.status,
            "success": self.success,
            "objective": self.objective,
            "objective_terms": {o.value: v for o, v in self.terms.items()},
            "objective_units": {o.value: u for o, u in OBJECTIVE_UNITS.items()},
            "target_speed_mps": self.problem.target,
            "release_speed_mps": self.release_speed_mps,
            "release_time_s": self.release_time_s,
            "release_position_m": self.release_position_m,
            "peak_accel_mps2": self.peak_accel_mps2,
            "peak_accel_g": self.peak_accel_mps2 / g,
            "min_gap_m": self.min_gap_m,
            "energy_J": self.energy_J,
            "stop_position_m": self.stop_position_m,
            "active": sorted({a.name or a.kind.value for a in self.active}),
            "user_terms": dict(self.user_terms),
            "setup_time_s": self.stats.setup_time_s,
            "solve_time_s": self.stats.solve_time_s,
            "iterations": self.stats.iterations,
            "return_status": self.stats.return_status,
            "solver": self.solver,
            "transcription": self.transcription,
            "model": self.problem.model.value,
            "warm_start": self.stats.warm_start,
        }


class RefinementAction(StrEnum):
    """What a round of :meth:`~.optimizer.LaunchOptimizer.solve_verified` changed before re-solving.

    Attributes
    ----------
    TIGHTEN
        The violated gap bounds of the problem moved inward by the simulated excess (plus a margin); the same
        NLP re-solved, warm-started.
    REFINE
        The mesh refined (``N`` and the braking intervals doubled): a new NLP, started from the previous
        optimum resampled onto it.
    """

    TIGHTEN = "tighten"
    REFINE = "refine"


@dataclass(frozen=True)
class RefinementRound:
    """One round of :meth:`~.optimizer.LaunchOptimizer.solve_verified`: what was violated, what changed, the result.

    Attributes
    ----------
    index : int
        1 for the first re-solve.
    violated : tuple of PathCheck
        The violations of the previous solve's verification (against the declared bounds) that led to this round.
    action : RefinementAction
        What was changed.
    changes : dict of str to (float, float)
        Each changed setting, old and new value: ``min_gap_m`` / ``max_gap_m`` [m] of the problem solved, or
        ``N`` and ``braking_intervals`` of the transcription.
    result : OptimalLaunch
        The re-solved optimum.
    verification : Verification
        Its simulation, checked against the declared bounds.
    """

    index: int
    violated: tuple[PathCheck, ...]
    action: RefinementAction
    changes: dict[str, tuple[float, float]]
    result: OptimalLaunch = field(repr=False)
    verification: Verification = field(repr=False)

    def after(self) -> tuple[PathCheck, ...]:
        """The new verified values of the bounds that were violated (same kind, side and phase), in their order."""
        new = {(c.kind, c.side, c.phase): c for c in self.verification.checks}
        return tuple(new[(c.kind, c.side, c.phase)] for c in self.violated)

    def describe(self) -> str:
        """One line: what was violated, what was changed and the new verified values."""
        violated = "; ".join(c.describe() for c in self.violated)
        changed = ", ".join(f"{name} {old:.6g} -> {new:.6g}" for name, (old, new) in self.changes.items())
        after = "; ".join(c.describe() for c in self.after())
        return f"refinement round {self.index}: violated {violated}; {self.action.value} {changed}; now {after}"

    def to_dict(self) -> dict[str, Any]:
        """The round as plain values (an item of ``refinement`` in ``catapult optimize --json``)."""
        return {
            "round": self.index,
            "violated": [c.to_dict() for c in self.violated],
            "action": self.action.value,
            "changes": {name: {"from": old, "to": new} for name, (old, new) in self.changes.items()},
            "transcription": self.result.transcription,
            "iterations": self.result.stats.iterations,
            "warm_start": self.result.stats.warm_start,
            "after": [c.to_dict() for c in self.after()],
            "message": self.describe(),
        }


@dataclass(frozen=True)
class VerifiedLaunch:
    """The outcome of :meth:`~.optimizer.LaunchOptimizer.solve_verified`: the last optimum and its verification.

    Attributes
    ----------
    declared : LaunchProblem
        The problem as declared: every verification is checked against its bounds.
    result : OptimalLaunch
        The last optimum (its ``problem`` is the one solved, with the tightened gap bounds if any).
    verification : Verification
        Its simulation, against the declared bounds.
    initial : Verification
        The first solve's verification (the same as ``verification`` when no round was needed).
    rounds : tuple of RefinementRound
        Every re-solve, in order.
    tolerance : float
        The relative tolerance of the verified bounds [-].
    """

    declared: LaunchProblem
    result: OptimalLaunch
    verification: Verification
    initial: Verification
    rounds: tuple[RefinementRound, ...]
    tolerance: float

    @property
    def violations(self) -> tuple[PathCheck, ...]:
        """The final verification's violations beyond :attr:`tolerance` (empty: every bound verified)."""
        return self.verification.violations(self.tolerance)

    @property
    def verified(self) -> bool:
        """Every path bound holds in simulation within :attr:`tolerance`."""
        return not self.violations


# -- construction ---------------------------------------------------------------------------------------------


def _report(nlp: LaunchNLP, phase: str, z: np.ndarray, w: np.ndarray, problem_vector: np.ndarray
            ) -> dict[str, np.ndarray]:
    model = nlp.powered if phase == "powered" else nlp.braking_model
    fn = model.report.map(z.shape[0])
    controls = np.vstack([w.reshape(-1, 1), w[-1:].reshape(-1, 1)]) if w.size else np.zeros((z.shape[0], 1))
    out = fn(z.T, controls.T, problem_vector)
    return {name: np.array(out[i]).T.squeeze() for i, name in enumerate(model.report.name_out())}


def _active(
    nlp: LaunchNLP, problem: LaunchProblem, raw: RawSolution, u: Unpacked, tol: float,
    bounds: tuple[np.ndarray, ...] | None = None,
) -> tuple[ActiveConstraint, ...]:
    """The constraints at their bounds, from the records: the rows (scaled, within ``tol``) and the variables
    the records bound (at the nodes of a state, on every interval of a control; a variable fixed by its
    bounds, such as the starting thrust, is not reported)."""
    lbx, ubx, lbg, ubg = nlp.bounds(problem, raw.scales) if bounds is None else bounds
    row_scale, scale = nlp.row_scales(raw.scales), nlp.variable_scales(raw.scales)
    found: list[ActiveConstraint] = []
    offset = {PhaseName.POWERED: 0.0, PhaseName.BRAKING: u.duration_s}
    duration = {PhaseName.POWERED: u.duration_s, PhaseName.BRAKING: u.braking_duration_s}
    rows = _rows_of(nlp).recorded
    g, lo, hi = raw.g[rows], lbg[rows], ubg[rows]
    equality, upper = lo == hi, hi - g <= tol
    at_bound = equality | upper | (g - lo <= tol)
    for i, eq, up in zip(rows[at_bound], equality[at_bound], upper[at_bound], strict=True):
        g_i = raw.g[i]
        side, bound = (BoundSide.EQUALITY, ubg[i]) if eq else (BoundSide.UPPER, ubg[i]) if up \
            else (BoundSide.LOWER, lbg[i])
        phase = PhaseName(nlp.row_phase[i])
        record = nlp.row_record[i]
        found.append(ActiveConstraint(record.kind, phase, int(nlp.row_stage[i]), int(nlp.row_point[i]),
                                      offset[phase] + nlp.row_tau[i] * duration[phase], float(g_i * row_scale[i]),
                                      float(bound * row_scale[i]), side, record.name))
    w, lim = raw.w, problem.limits()
    for box in nlp.boxes:
        record, phase = box.record, box.record.phase
        lo, hi = record.bounds(lim)
        idx, tau = nlp.variable_positions(phase, box.variable, nodes=True)
        idx = np.asarray(idx, dtype=int)
        free = lbx[idx] != ubx[idx]  # a fixed one (the starting thrust) is not this record's doing
        hits = sorted((int(j), order, side, bound)
                      for order, (side, bound) in enumerate(((BoundSide.UPPER, hi), (BoundSide.LOWER, lo)))
                      if math.isfinite(bound)
                      for j in np.flatnonzero(free & (np.abs(w[idx] - bound / scale[idx]) <= tol)))
        for j, _, side, bound in hits:  # node by node, the upper bound first
            i = idx[j]
            found.append(ActiveConstraint(record.kind, phase, j, 0, offset[phase] + tau[j] * duration[phase],
                                          float(w[i] * scale[i]), float(bound), side, record.name))
    return tuple(found)


@dataclass(frozen=True)
class _RecordRows:
    """Where the records' rows are in an NLP's constraint vector, found once per NLP (:func:`_rows_of`).

    Attributes
    ----------
    recorded : numpy.ndarray
        The rows that belong to a record (the others are the transcription's equations).
    groups : tuple of tuple
        For each (phase, record name): its rows and, for a record bounded by a signal, the position of that
        signal in the decision vector (its first node: the signals bounding a row are phase globals), else -1.
    """

    recorded: np.ndarray
    groups: tuple[tuple[tuple[PhaseName, str], np.ndarray, int], ...]


_RECORD_ROWS: weakref.WeakKeyDictionary[LaunchNLP, _RecordRows] = weakref.WeakKeyDictionary()


def _rows_of(nlp: LaunchNLP) -> _RecordRows:
    """The :class:`_RecordRows` of ``nlp`` (built on first use, kept while the NLP lives)."""
    if nlp not in _RECORD_ROWS:
        recorded = np.flatnonzero([r is not None for r in nlp.row_record])
        rows: dict[tuple[PhaseName, str], list[int]] = {}
        signal: dict[tuple[PhaseName, str], int] = {}
        for i in recorded:
            record = nlp.row_record[i]
            key = (PhaseName(nlp.row_phase[i]), record.name)
            rows.setdefault(key, []).append(int(i))
            if key not in signal:
                signal[key] = -1 if record.signal_bound is None else int(
                    nlp.variable_positions(record.phase, record.signal_bound.name, nodes=True)[0][0])
        _RECORD_ROWS[nlp] = _RecordRows(recorded, tuple((k, np.array(v), signal[k]) for k, v in rows.items()))
    return _RECORD_ROWS[nlp]


def _planned(nlp: LaunchNLP, raw: RawSolution) -> dict[tuple[PhaseName, str], np.ndarray]:
    """Every record's planned values at its rows (see :attr:`OptimalLaunch.planned`): the row's value, with the
    signal added back where the row is ``expression - signal``."""
    planned = {}
    row_scale, scale = nlp.row_scales(raw.scales), nlp.variable_scales(raw.scales)
    for key, rows, position in _rows_of(nlp).groups:
        values = raw.g[rows] * row_scale[rows]
        planned[key] = values + raw.w[position] * scale[position] if position >= 0 else values
    return planned


def build_result(
    nlp: LaunchNLP,
    problem: LaunchProblem,
    raw: RawSolution,
    stats: SolverStats,
    *,
    transcription: str,
    solver: str,
    active_tolerance: float = ACTIVE_TOLERANCE,
    bounds: tuple[np.ndarray, ...] | None = None,
) -> OptimalLaunch:
    """Unpack a solution of ``nlp`` for ``problem`` into an :class:`OptimalLaunch`.

    Parameters
    ----------
    nlp : LaunchNLP
        The NLP solved.
    problem : LaunchProblem
        The problem solved.
    raw : RawSolution
        The solver's primal-dual point.
    stats : SolverStats
        The solve's statistics.
    transcription, solver : str
        Descriptions for the result.
    active_tolerance : float
        Tolerance of the active set on the scaled rows.
    bounds : tuple of numpy.ndarray, optional
        ``nlp.bounds(problem, raw.scales)`` when the caller has them already (in the scales of ``raw``).
    """
    problem_vector = problem.parameters()
    u = nlp.unpack(raw.w, raw.scales)
    row_scale, p = nlp.row_scales(raw.scales), nlp.parameters(problem, raw.scales)
    z = u.powered_z
    rep = _report(nlp, "powered", z, u.thrust_rate, problem_vector)
    track = _TRACK.unpack(rep["track"].T)
    rate = np.append(u.thrust_rate, u.thrust_rate[-1:])
    profile = LaunchProfile(
        t_s=u.powered_t,
        thrust_N=z[:, nlp.powered_z.index("thrust_N")],
        thrust_rate_Nps=rate,
        accel_mps2=rep["accel"],
        speed_mps=track["xdot_m"],
        position_m=track["x_m"],
        gaps_m=rep["gaps"],
        pitch_rad=z[:, nlp.powered_z.index("theta")],
        uav_accel_mps2=rep["uav_accel"],
        hook_force_N=rep["hook_force"],
        power_W=rep["power"],
        state=z[:, nlp.powered_z.span("x_f", "R")],
    )
    braking = None
    if nlp.braking:
        rb = _report(nlp, "braking", u.braking_z, u.brake_force, problem_vector)
        track_b = _TRACK.unpack(rb["track"].T)
        braking = BrakingProfile(
            t_s=u.duration_s + u.braking_t,
            brake_force_N=np.append(u.brake_force, u.brake_force[-1:]),
            accel_mps2=rb["accel"],
            speed_mps=track_b["xdot_m"],
            position_m=track_b["x_m"],
            gaps_m=rb["gaps"],
            pitch_rad=u.braking_z[:, BRAKING_Z.index("theta")],
            state=u.braking_z,
        )
    terms_values = np.array(nlp.terms(raw.w, p)).ravel()
    # The epigraph slack is the peak only when its weight presses it down: report the peak itself, the largest
    # acceleration over every point where the epigraph holds (nodes and interior points: row = a - a_peak).
    peak_rows = nlp.row_kind == ConstraintKind.PEAK_ACCEL
    peak = u.peak_accel_mps2 + float(np.max(raw.g[peak_rows] * row_scale[peak_rows]))
    terms_values[list(Objective).index(Objective.PEAK_ACCELERATION)] = max(peak, float(np.max(profile.accel_mps2)))
    terms = {o: float(v) for o, v in zip(Objective, terms_values, strict=True)}
    user_values = np.array(nlp.user_terms(raw.w, p)).ravel()
    user_terms = {name: float(v) for name, v in zip(nlp.user_term_names, user_values, strict=True)}
    weights = {t.name: t.weight for t in problem.objective_terms}
    objective = float(np.dot(problem.weights(), terms_values)) + sum(weights[n] * v for n, v in user_terms.items())
    gap_rows = nlp.row_kind == ConstraintKind.GAP
    min_gap = float(np.min(raw.g[gap_rows] * row_scale[gap_rows])) if gap_rows.any() else math.nan
    return OptimalLaunch(
        problem,
        transcription,
        solver,
        stats.return_status,
        stats.success,
        objective,
        terms,
        profile,
        braking,
        _active(nlp, problem, raw, u, active_tolerance, bounds),
        stats,
        raw,
        min_gap,
        user_terms,
        _planned(nlp, raw),
    )


def raw_solution(solution: dict[str, ca.DM], scales: Scales) -> RawSolution:
    """The :class:`RawSolution` of a ``casadi.nlpsol`` result dictionary.

    Parameters
    ----------
    solution : dict
        ``x``, ``lam_g``, ``lam_x`` and ``g`` of the solver's output.
    scales : Scales
        The scales of the solve.
    """
    return RawSolution(*(np.array(solution[k], dtype=float).ravel() for k in ("x", "lam_g", "lam_x", "g")), scales)
