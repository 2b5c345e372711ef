"""Declaring the launch problem: what is optimised and subject to what (no transcription, no solver).

The launch has two phases (paper section 8):

1. **powered**, the cart with the UAV attached (``cart_ode``, one rigid body, 6 degrees of freedom) pushed by
   the linear motor from rest to the release, free final time ``T_p``. The motor thrust ``F`` [N] is a state
   and its rate ``dF/dt`` [N/s] the control, so the slew-rate bound is a bound on the control;
2. **braking**, the cart alone after the release (``cart_alone_ode``), free final time ``T_b``, the braking
   force ``B >= 0`` [N] the control (motor force ``-B``).

Constraints (every one named by a :class:`ConstraintKind`, the name reported in the active set; each is one
record of :data:`~.constraints.BUILTIN_CONSTRAINTS`, and :meth:`LaunchProblem.subject_to` adds a user's,
:meth:`LaunchProblem.add_objective` a user's objective term):

* at the start: the rest state of :func:`catapult.model.equilibrium.initial_state` and, unless
  ``thrust_starts_at_zero`` is False, ``F(0)`` its holding thrust (0 N on a level base);
* along the powered phase, at every node and collocation point: ``0 <= F <= motor.max_force_N``,
  ``|dF/dt| <= motor.max_slew_Nps``, mechanical power ``F v <= motor.max_power_W`` (``v`` the speed along
  the rails), the four gaps in ``[min_gap_m, max_gap_m]``, the UAV's longitudinal acceleration (``uav_accel``
  along ``x_c``) ``<= uav.max_longitudinal_accel_g`` g, the hook force (norm of the force part of
  ``attachment_wrench``) ``<= uav.max_hook_force_N``, and ``a <= a_peak`` (``a`` the along-track
  acceleration of the pole, the time derivative of ``track[1]``; ``a_peak`` the epigraph slack);
* at the release: speed along the rails ``= target +- speed_tolerance_mps``, position ``<= powered length``
  (``ReleasePosition.WITHIN``) or ``=`` it (``ReleasePosition.AT_END``);
* along the braking phase: the four gaps, ``0 <= B <= motor.max_brake_force_N``; at its end the cart stopped
  (speed 0) within ``powered + braking`` length.

Objectives (:class:`Objective`), combined as ``J = sum_i w_i J_i`` with the weights ``objective``, each term in
the unit listed there. Electrical energy uses the loss model of :class:`catapult.model.parameters.Motor`:
``P_el = F v + k F^2`` (``k = motor.copper_loss_WpN2``), integrated over the powered phase; its positive
part is the identity there because ``F >= 0`` and ``v >= 0`` (no regeneration is credited, and the brake is a
passive eddy-current brake that draws nothing).

Everything numeric (target, lengths, limits, gap bounds, the model parameter vector ``p``, the UAV thrust,
the weights) enters the transcribed NLP as bounds or NLP parameters, so one transcription re-solves any
problem with the same ``braking`` flag without being rebuilt.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Any

import numpy as np

from catapult.contract.enums import coerce
from catapult.contract.model import STANDARD_GRAVITY_MPS2
from catapult.model.parameters import CatapultConfig, ConfigError, config_value, config_vector
from catapult.model.rail import is_uniform
from catapult.optimal_control.constraints import (
    BUILTIN_CONSTRAINTS,
    Constraint,
    ConstraintKind,
    Limits,
    ObjectiveTerm,
)
from catapult.optimal_control.errors import ProblemError
from catapult.optimal_control.layouts import PROBLEM_VECTOR
from catapult.optimal_control.objectives import DEFAULT_OBJECTIVE, OBJECTIVE_UNITS, Objective
from catapult.optimal_control.phases import braking_phase, powered_phase
from catapult.simulate.options import AttachmentModel

__all__ = [
    "DEFAULT_MAX_GAP_M",
    "DEFAULT_MIN_GAP_M",
    "DEFAULT_OBJECTIVE",
    "OBJECTIVE_UNITS",
    "PROBLEM_VECTOR",
    "ConstraintKind",
    "LaunchProblem",
    "Limits",
    "Objective",
    "ReleasePosition",
    "configured",
]

#: Default smallest gap [m]: 2 mm keeps a margin of a fifth of the ~10 mm static gap above contact.
DEFAULT_MIN_GAP_M = 0.002
#: Default largest gap [m]: 30 mm, beyond the 25 mm field-cooling height where flux pinning turns the
#: levitation force into attraction (the cart would be lifting off its guidance).
DEFAULT_MAX_GAP_M = 0.030


class ReleasePosition(StrEnum):
    """Where the release may happen.

    Attributes
    ----------
    WITHIN
        Anywhere in the powered section: position ``<= track.powered_length_m``.
    AT_END
        Exactly at its end: position ``= track.powered_length_m``.
    """

    WITHIN = "within"
    AT_END = "at_end"


def _finite(name: str, value: Any, *, positive: bool = False, nonnegative: bool = False,
            field: str | None = None) -> float:
    field = name if field is None else field
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ProblemError(f"{name} = {value!r}: expected a finite number", field=field)
    if positive and value <= 0:
        raise ProblemError(f"{name} = {value!r}: expected a number > 0", field=field)
    if nonnegative and value < 0:
        raise ProblemError(f"{name} = {value!r}: expected a number >= 0", field=field)
    return float(value)


def _records(name: str, value: Any, kind: type) -> tuple[Any, ...]:
    if isinstance(value, kind):
        value = (value,)
    if not isinstance(value, tuple | list) or not all(isinstance(v, kind) for v in value):
        raise ProblemError(f"{name} = {value!r}: expected a tuple of {kind.__name__}", field=name)
    return tuple(value)


def _objective(value: Mapping[Objective | str, float] | Objective | str) -> dict[Objective, float]:
    if isinstance(value, Objective | str):
        value = {value: 1.0}
    if not isinstance(value, Mapping):
        raise ProblemError(f"objective = {value!r}: expected an Objective or a mapping Objective -> weight",
                           field="objective")
    allowed = ", ".join(o.value for o in Objective)
    weights: dict[Objective, float] = {}
    for key, weight in value.items():
        try:
            term = Objective(key)
        except ValueError:
            raise ProblemError(f"objective term {key!r}: expected one of {allowed}", field="objective") from None
        weights[term] = _finite(f"objective[{term.value}]", weight, nonnegative=True, field="objective")
    if not any(w > 0 for w in weights.values()):
        given = ", ".join(f"{term.value}={weight:g}" for term, weight in weights.items())
        raise ProblemError(f"objective = {{{given}}}: expected at least one weight > 0 (terms: {allowed})",
                           field="objective")
    return weights


@dataclass(frozen=True)
class LaunchProblem:
    """The declared launch problem (see the module docstring for the constraints and objectives).

    A declaration only: the decision vector (its order and every dimension) is that of the transcription,
    :class:`~.nlp.LaunchNLP`.

    Attributes
    ----------
    config : CatapultConfig
        The catapult: model parameters, motor limits, UAV limits, track, launch (UAV thrust, target).
    target_speed_mps : float or None
        Release speed along the rails [m/s]; ``launch.release_speed_mps`` when None.
    speed_tolerance_mps : float
        Release speed may differ from the target by this much [m/s] (0: equality).
    objective : mapping of Objective to float
        Weights of the objective terms (an Objective or its name alone means weight 1);
        :data:`DEFAULT_OBJECTIVE` by default.
    min_gap_m, max_gap_m : float
        Bounds on the four gaps at every node and collocation point [m] (:data:`DEFAULT_MIN_GAP_M`,
        :data:`DEFAULT_MAX_GAP_M`).
    release : ReleasePosition
        Release anywhere in the powered section, or exactly at its end.
    thrust_starts_at_zero : bool
        ``F(0)`` is the thrust that holds the cart at rest (:func:`catapult.model.equilibrium.rest_equilibrium`:
        0 N on a level base, the along-track weight on an inclined one), and the motor ramps up from it within
        its slew rate; otherwise ``F(0)`` is free.
    braking : bool
        Include the braking phase of the cart alone (changes the NLP's structure).
    braking_regularization : float
        Weight [1/s] of ``T_b + int (2 B / B_max)^2 dt`` (``B_max = motor.max_brake_force_N``) added to the
        objective. No declared term depends on the braking, whose solutions would otherwise form a continuum (a
        singular problem that IPOPT crawls through); with it the braking settles near a constant half of the
        brake's limit (for a constant force ``B`` the term is ``(m v / B)(1 + (2 B / B_max)^2)``, least at
        ``B = B_max / 2``) unless the braking section or the gaps ask for more. Not part of the reported
        objective.
    constraints : tuple of Constraint
        The user's constraint records (:meth:`subject_to`), after the built-in ones.
    objective_terms : tuple of ObjectiveTerm
        The user's objective terms (:meth:`add_objective`), added to the objective with their weights.
    model : AttachmentModel or str
        The powered phase's dynamics (the simulator's ``model``): ``"rigid"`` (``cart_ode``, cart and UAV one
        rigid body) or ``"two-body"`` (``two_body_ode``: the UAV on the compliant hook, 24 states; the hook-force
        bound then holds on the hook's dynamic force, ``two_body_outputs``' ``hook_wrench``, and the start is
        the hook's quasi-static deflection at rest, :func:`catapult.model.attachment.quasi_static_state`). The
        braking phase is the cart alone in both. Changes the NLP's structure.
    """

    config: CatapultConfig = field(default_factory=CatapultConfig)
    target_speed_mps: float | None = None
    speed_tolerance_mps: float = 0.0
    objective: Mapping[Objective, float] = field(default_factory=lambda: dict(DEFAULT_OBJECTIVE))
    min_gap_m: float = DEFAULT_MIN_GAP_M
    max_gap_m: float = DEFAULT_MAX_GAP_M
    release: ReleasePosition = ReleasePosition.WITHIN
    thrust_starts_at_zero: bool = True
    braking: bool = True
    braking_regularization: float = 1e-3
    constraints: tuple[Constraint, ...] = ()
    objective_terms: tuple[ObjectiveTerm, ...] = ()
    model: AttachmentModel = AttachmentModel.RIGID

    def __post_init__(self) -> None:
        if not isinstance(self.config, CatapultConfig):
            raise ProblemError(f"config = {self.config!r}: expected a CatapultConfig", field="config")
        if self.target_speed_mps is not None:
            _finite("target_speed_mps", self.target_speed_mps, positive=True)
        _finite("speed_tolerance_mps", self.speed_tolerance_mps, nonnegative=True)
        _finite("braking_regularization", self.braking_regularization, nonnegative=True)
        lo = _finite("min_gap_m", self.min_gap_m, nonnegative=True)  # a gap below zero is a container in the rail
        hi = _finite("max_gap_m", self.max_gap_m)
        if not lo < hi:
            raise ProblemError(f"max_gap_m = {hi!r}: expected a value above min_gap_m = {lo!r} m", field="max_gap_m")
        object.__setattr__(self, "objective", _objective(self.objective))
        object.__setattr__(self, "release", coerce(ReleasePosition, self.release, field="release",
                                                   error=ProblemError))
        object.__setattr__(self, "model", coerce(AttachmentModel, self.model, field="model", error=ProblemError))
        for name in ("thrust_starts_at_zero", "braking"):
            if not isinstance(getattr(self, name), bool):
                raise ProblemError(f"{name} = {getattr(self, name)!r}: expected True or False", field=name)
        object.__setattr__(self, "constraints", _records("constraints", self.constraints, Constraint))
        object.__setattr__(self, "objective_terms", _records("objective_terms", self.objective_terms, ObjectiveTerm))
        names = [r.name for r in (*BUILTIN_CONSTRAINTS, *self.constraints)]
        for record in self.constraints:
            if names.count(record.name) > 1:
                raise ProblemError(f"constraint {record.name!r}: the name is taken (built-in and user constraints: "
                                   f"{', '.join(dict.fromkeys(names))}): expected a new one", field="name")
        terms = [t.name for t in self.objective_terms]
        for term in self.objective_terms:
            if terms.count(term.name) > 1 or term.name in {o.value for o in Objective}:
                raise ProblemError(f"objective term {term.name!r}: the name is taken: expected a new one",
                                   field="name")
        if not self.braking:
            for record in (*self.constraints, *self.objective_terms):
                if record.phase != "powered":
                    raise ProblemError(f"{record.name!r}: phase = 'braking' in a problem without braking: expected "
                                       "'powered' (or braking = True)", field="phase")

    @property
    def records(self) -> tuple[Constraint, ...]:
        """Every constraint record of the problem: :data:`~.constraints.BUILTIN_CONSTRAINTS` then the user's."""
        return (*BUILTIN_CONSTRAINTS, *self.constraints)

    @property
    def uniform_rail(self) -> bool:
        """Whether the configuration's rails are uniform (:func:`catapult.model.rail.is_uniform`): the NLP is then
        built without the ripple's terms."""
        return is_uniform(self.config)

    @property
    def structure(self) -> tuple[bool, tuple[Constraint, ...], tuple[ObjectiveTerm, ...], bool, AttachmentModel]:
        """What fixes the transcribed NLP's structure: ``braking``, the user's constraints and objective terms,
        whether the rails are uniform and the attached phase's :attr:`model` (problems with the same structure
        share one NLP; its numbers are bounds and parameters)."""
        return self.braking, self.constraints, self.objective_terms, self.uniform_rail, self.model

    def subject_to(self, *constraints: Constraint) -> LaunchProblem:
        """A copy with ``constraints`` added (rockit's ``subject_to``); the problem itself is unchanged.

        Each record's expression is evaluated at once on its phase's signals
        (:func:`~.phases.signal_names`), so an unknown signal or a bad expression fails here, naming the record.

        Parameters
        ----------
        *constraints : Constraint
            :class:`~.constraints.PathConstraint` or :class:`~.constraints.EndConstraint` records.
        """
        problem = replace(self, constraints=(*self.constraints, *constraints))
        problem._check_expressions()
        return problem

    def add_objective(self, *terms: ObjectiveTerm) -> LaunchProblem:
        """A copy with the objective terms ``terms`` added (rockit's ``add_objective``).

        Parameters
        ----------
        *terms : ObjectiveTerm
            The terms, each ``weight * int integrand dt`` over its phase.
        """
        problem = replace(self, objective_terms=(*self.objective_terms, *terms))
        problem._check_expressions()
        return problem

    def _check_expressions(self) -> None:
        powered_phase(self.records, self.objective_terms, self.uniform_rail, self.model)
        if self.braking:
            braking_phase(self.records, self.objective_terms, self.uniform_rail)

    @property
    def target(self) -> float:
        """The release speed target [m/s]."""
        return float(self.config.launch.release_speed_mps if self.target_speed_mps is None else self.target_speed_mps)

    def replace(self, **changes: Any) -> LaunchProblem:
        """A copy with ``changes`` (validated again).

        Parameters
        ----------
        **changes
            Fields to replace, by name.
        """
        return replace(self, **changes)

    def limits(self) -> Limits:
        """The resolved numbers of the bounds: the configuration's (:meth:`Limits.from_config`) and the problem's."""
        c = self.config
        return Limits(
            **{name: configured(c, source) for name, source in Limits.from_config().items()},
            target_speed_mps=self.target,
            speed_tolerance_mps=float(self.speed_tolerance_mps),
            min_release_position_m=(c.track.powered_length_m if self.release is ReleasePosition.AT_END
                                    else -math.inf),
            max_uav_accel_mps2=c.uav.max_longitudinal_accel_g * STANDARD_GRAVITY_MPS2,
            min_gap_m=float(self.min_gap_m),
            max_gap_m=float(self.max_gap_m),
        )

    def weights(self) -> np.ndarray:
        """Objective weights in :class:`Objective` order (0 for a term not in ``objective``)."""
        return np.array([self.objective.get(o, 0.0) for o in Objective], dtype=float)

    def parameters(self) -> np.ndarray:
        """The NLP parameter vector ``problem_vector`` (:data:`PROBLEM_VECTOR`), each entry found by its name
        (:func:`catapult.model.parameters.config_vector`): the model vector ``p``, configuration values
        (``"motor.copper_loss_WpN2"``), the problem's own fields and the objective weights (``"weight.energy"``)."""
        own = {"braking_regularization": self.braking_regularization,
               **{f"weight.{o.value}": w for o, w in zip(Objective, self.weights(), strict=True)}}
        return config_vector(self.config, PROBLEM_VECTOR, own)


def configured(config: CatapultConfig, name: str) -> float:
    """The configuration's value of the field ``name`` (``"group.key"``, :func:`catapult.contract.schema.param`),
    :func:`catapult.model.parameters.config_value` reported as a problem's error.

    Parameters
    ----------
    config : CatapultConfig
        The configuration.
    name : str
        A dotted field name of the schema.
    """
    try:
        return config_value(config, name)
    except ConfigError as error:
        raise ProblemError(str(error), field=name) from None
