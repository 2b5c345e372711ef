"""Constraints and objective terms declared once: one record each (rockit's ``subject_to`` / ``add_objective``).

A :class:`Constraint` is everything the launch NLP, its active set and :meth:`~.result.OptimalLaunch.verify`
need to know of one path or boundary constraint: its name, its expression on the phase's named signals
(:func:`~.phases.signal_names`: a function of the signal dict returning a CasADi expression, one row per entry),
its bounds (numbers, names of :class:`Limits` fields, functions of the limits, resolved for each solve, or another
signal of the phase, :class:`Signal`), its
scale (scaled row = row / scale), its :class:`ConstraintKind`, where it holds (:class:`Where`) and its phase.
The built-in ones are :data:`BUILTIN_CONSTRAINTS`; :meth:`~.problem.LaunchProblem.subject_to` adds a user's.

* **rows**: ``lower <= expression <= upper`` at every node and interior point of the phase
  (:attr:`Where.PATH`), at the nodes only (:attr:`Where.NODES`) or at the phase's end (:attr:`Where.END`: the
  release for the powered phase, the stop for the braking phase);
* **variable bounds**: a record whose expression is one decision variable alone and that asks for it
  (``box=True``: the thrust), and every record on a control (which must be the control alone), bounds that
  variable wherever it appears (``lbx``/``ubx``) instead of adding rows.

An :class:`ObjectiveTerm` adds ``weight * int integrand dt`` over its phase to the objective.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from enum import StrEnum
from typing import Any

import casadi as ca

from catapult.contract.enums import coerce
from catapult.optimal_control.errors import ProblemError
from catapult.optimal_control.layouts import PhaseName

__all__ = ["BUILTIN_CONSTRAINTS", "Bound", "Constraint", "ConstraintKind", "EndConstraint", "Limits",
           "ObjectiveTerm", "PathConstraint", "Signal", "Signals", "Where"]


class ConstraintKind(StrEnum):
    """Names of the constraints (rows of the NLP and bounds on its variables), as reported in the active set."""

    DYNAMICS = "dynamics"
    COLLOCATION = "collocation"
    GAP = "gap"
    UAV_ACCEL = "uav_accel"
    HOOK_FORCE = "hook_force"
    POWER = "power"
    PEAK_ACCEL = "peak_accel"
    RELEASE_SPEED = "release_speed"
    RELEASE_POSITION = "release_position"
    STOP_SPEED = "stop_speed"
    STOP_POSITION = "stop_position"
    MAX_FORCE = "max_force"
    MIN_FORCE = "min_force"
    SLEW = "slew"
    MAX_BRAKE = "max_brake"
    USER = "user"


class Where(StrEnum):
    """Where a constraint holds.

    Attributes
    ----------
    PATH
        At every node and every interior point of the transcription (collocation points, integrator points).
    NODES
        At the nodes only.
    END
        At the end of the phase: the release (powered) or the stop (braking).
    """

    PATH = "path"
    NODES = "nodes"
    END = "end"


@dataclass(frozen=True)
class Limits:
    """The numbers a problem's bounds are made of, resolved from the configuration and the options.

    Attributes
    ----------
    target_speed_mps, speed_tolerance_mps : float
        Release speed along the rails and its tolerance [m/s].
    powered_length_m, braking_length_m : float
        Track sections [m].
    min_release_position_m : float
        Lowest release position [m]: ``powered_length_m`` for ``ReleasePosition.AT_END``, ``-inf`` otherwise.
    max_force_N, max_power_W, max_slew_Nps, max_brake_force_N : float
        Motor and brake limits [N, W, N/s, N].
    max_hook_force_N : float
        Hook force limit [N].
    max_uav_accel_mps2 : float
        ``uav.max_longitudinal_accel_g`` times standard gravity [m/s^2].
    min_gap_m, max_gap_m : float
        Gap bounds [m].
    """

    target_speed_mps: float
    speed_tolerance_mps: float
    powered_length_m: float = field(metadata={"config": "track.powered_length_m"})
    braking_length_m: float = field(metadata={"config": "track.braking_length_m"})
    min_release_position_m: float = field()
    max_force_N: float = field(metadata={"config": "motor.max_force_N"})
    max_power_W: float = field(metadata={"config": "motor.max_power_W"})
    max_slew_Nps: float = field(metadata={"config": "motor.max_slew_Nps"})
    max_brake_force_N: float = field(metadata={"config": "motor.max_brake_force_N"})
    max_hook_force_N: float = field(metadata={"config": "uav.max_hook_force_N"})
    max_uav_accel_mps2: float = field()
    min_gap_m: float = field()
    max_gap_m: float = field()

    @staticmethod
    def from_config() -> dict[str, str]:
        """The fields that are a configuration value as they are, and the value's name (``"motor.max_force_N"``);
        the others are resolved by :meth:`~.problem.LaunchProblem.limits` from the problem's own fields."""
        return {f.name: f.metadata["config"] for f in fields(Limits) if "config" in f.metadata}


_LIMIT_FIELDS = tuple(f.name for f in fields(Limits))


@dataclass(frozen=True)
class Signal:
    """A bound that is another signal of the phase (a decision variable such as the epigraph slack
    ``peak_accel_mps2``): the row is ``expression - signal`` against 0.

    Attributes
    ----------
    name : str
        The signal's name (:func:`~.phases.signal_names`).
    """

    name: str


#: A bound: a number, the name of a :class:`Limits` field, a function of the :class:`Limits`, a :class:`Signal`
#: or None (none).
Bound = float | str | Callable[[Limits], float] | Signal | None


class Signals(Mapping[str, Any]):
    """The named signals of a phase (read-only), as a constraint's or objective term's expression sees them.

    An unknown name raises :class:`~.errors.ProblemError` naming the record, the name and the signals there are.

    Parameters
    ----------
    phase : PhaseName
        The phase the signals belong to.
    values : mapping of str to casadi.SX
        The signals.
    owner : str
        What reads them, for the message (``"constraint 'pitch'"``).
    """

    def __init__(self, phase: PhaseName, values: Mapping[str, Any], owner: str = "") -> None:
        self.phase, self._values, self.owner = phase, dict(values), owner

    def __getitem__(self, name: str) -> Any:
        try:
            return self._values[name]
        except KeyError:
            raise ProblemError(f"{self.owner}: unknown signal {name!r} of the {self.phase.value} phase: expected "
                               f"one of {', '.join(self._values)}", field="expression") from None

    def __iter__(self):
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def reading(self, owner: str) -> Signals:
        """The same signals, read by ``owner`` (named in the message of an unknown name).

        Parameters
        ----------
        owner : str
            The reader.
        """
        return Signals(self.phase, self._values, owner)


def _check_bound(owner: str, name: str, value: Any) -> None:
    if value is None or callable(value):
        return
    if isinstance(value, Signal):
        if not isinstance(value.name, str):
            raise ProblemError(f"{owner}: {name} = {value!r}: expected Signal(name) with a signal's name", field=name)
        return
    if isinstance(value, str):
        if value not in _LIMIT_FIELDS:
            raise ProblemError(f"{owner}: {name} = {value!r}: expected a number, a function of the limits or one "
                               f"of the limits {', '.join(_LIMIT_FIELDS)}", field=name)
        return
    if isinstance(value, bool) or not isinstance(value, int | float) or math.isnan(value):
        raise ProblemError(f"{owner}: {name} = {value!r}: expected a number, a function of the limits, the name "
                           "of a limit or None", field=name)


def _apply(owner: str, field: str, fn: Callable[[Signals], Any], signals: Signals, phase: PhaseName) -> Any:
    """``fn`` of ``signals`` as read by ``owner``; a failure of a user's function says whose it is."""
    try:
        return fn(signals.reading(owner))
    except ProblemError:
        raise
    except Exception as exc:
        raise ProblemError(f"{owner}: its {field} failed on the {phase.value} phase's signals: {exc}",
                           field=field) from exc


def _resolve(value: Bound, limits: Limits, default: float) -> float:
    if value is None:
        return default
    if isinstance(value, Signal):  # the row is expression - signal
        return 0.0
    if isinstance(value, str):
        return float(getattr(limits, value))
    if callable(value):
        return float(value(limits))
    return float(value)


@dataclass(frozen=True)
class Constraint:
    """One constraint ``lower <= expression(signals) <= upper`` of one phase.

    Attributes
    ----------
    name : str
        Its name (the built-in ones: their kind's value), reported in the active set and the verification.
    expression : callable
        ``signals -> casadi.SX`` on the phase's named signals (:func:`~.phases.signal_names`); a column gives
        one row per entry.
    lower, upper : Bound
        The bounds: a number, the name of a :class:`Limits` field (``"max_power_W"``), a function of the
        :class:`Limits` or None (unbounded); resolved for each solve.
    phase : PhaseName
        ``"powered"`` or ``"braking"``.
    where : Where
        Path (every node and interior point), nodes only, or the phase's end.
    scale : float
        Typical magnitude of the expression: the NLP's row is ``expression / scale`` (> 0).
    kind : ConstraintKind
        What it is (:attr:`ConstraintKind.USER` for a user's).
    unit : str
        The expression's unit (for reports).
    box : bool
        The expression is one decision variable alone (a state or a global of the phase), bounded as a variable
        wherever it appears rather than by rows. A record on a control is always one.
    """

    name: str
    expression: Callable[[Signals], Any]
    lower: Bound = None
    upper: Bound = None
    phase: PhaseName = PhaseName.POWERED
    where: Where = Where.PATH
    scale: float = 1.0
    kind: ConstraintKind = ConstraintKind.USER
    unit: str = ""
    box: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ProblemError(f"name = {self.name!r}: expected a non-empty string", field="name")
        owner = f"constraint {self.name!r}"
        if not callable(self.expression):
            raise ProblemError(f"{owner}: expression = {self.expression!r}: expected a function of the phase's "
                               "signals (signals -> CasADi expression)", field="expression")
        object.__setattr__(self, "phase", coerce(PhaseName, self.phase, field="phase", error=ProblemError))
        object.__setattr__(self, "where", coerce(Where, self.where, field="where", error=ProblemError))
        object.__setattr__(self, "kind", coerce(ConstraintKind, self.kind, field="kind", error=ProblemError))
        for name in ("lower", "upper"):
            _check_bound(owner, name, getattr(self, name))
        if self.lower is None and self.upper is None:
            raise ProblemError(f"{owner}: lower = upper = None: expected at least one bound", field="upper")
        if (isinstance(self.lower, Signal) and self.upper is not None) or \
                (isinstance(self.upper, Signal) and self.lower is not None):
            raise ProblemError(f"{owner}: a Signal bound on one side only (the other None): got lower = "
                               f"{self.lower!r}, upper = {self.upper!r}", field="upper")
        numbers = [b for b in (self.lower, self.upper) if isinstance(b, int | float)]
        if len(numbers) == 2 and not self.lower <= self.upper:  # type: ignore[operator]
            raise ProblemError(f"{owner}: upper = {self.upper!r}: expected a value >= lower = {self.lower!r}",
                               field="upper")
        if isinstance(self.scale, bool) or not isinstance(self.scale, int | float) or not math.isfinite(self.scale) \
                or self.scale <= 0:
            raise ProblemError(f"{owner}: scale = {self.scale!r}: expected a finite number > 0", field="scale")
        if not isinstance(self.box, bool):
            raise ProblemError(f"{owner}: box = {self.box!r}: expected True or False", field="box")

    def bounds(self, limits: Limits) -> tuple[float, float]:
        """``(lower, upper)`` of this constraint for ``limits`` (``-inf``/``inf`` where unbounded).

        Parameters
        ----------
        limits : Limits
            The problem's resolved numbers (:meth:`~.problem.LaunchProblem.limits`).
        """
        lo, hi = _resolve(self.lower, limits, -math.inf), _resolve(self.upper, limits, math.inf)
        if not lo <= hi:
            raise ProblemError(f"constraint {self.name!r}: bounds [{lo!r}, {hi!r}] for this problem: expected "
                               "lower <= upper", field=self.name)
        return lo, hi

    @property
    def signal_bound(self) -> Signal | None:
        """The :class:`Signal` bounding this record (None: numeric bounds)."""
        for bound in (self.lower, self.upper):
            if isinstance(bound, Signal):
                return bound
        return None

    def row(self, signals: Signals) -> ca.SX:
        """The NLP's row of this record on ``signals``: its expression, less its :class:`Signal` bound if any.

        Parameters
        ----------
        signals : Signals
            The phase's signals.
        """
        expr = self.evaluate(signals)
        bound = self.signal_bound
        return expr if bound is None else expr - signals.reading(f"constraint {self.name!r}")[bound.name]

    def evaluate(self, signals: Signals) -> ca.SX:
        """The expression on ``signals`` as a column (errors name this record).

        Parameters
        ----------
        signals : Signals
            The phase's signals.
        """
        owner = f"constraint {self.name!r}"
        value = _apply(owner, "expression", self.expression, signals, self.phase)
        if isinstance(value, int | float) or isinstance(value, ca.DM):
            raise ProblemError(f"{owner}: expression gives the constant {value!r}: expected an expression of the "
                               "phase's signals", field="expression")
        if not isinstance(value, ca.SX):
            raise ProblemError(f"{owner}: expression gives a {type(value).__name__}: expected a CasADi SX "
                               "expression of the signals", field="expression")
        return ca.vec(value)


class PathConstraint(Constraint):
    """A :class:`Constraint` at every node and interior point (``where = "path"``, the default).

    Examples
    --------
    A pitch limit of 0.01 rad during the powered phase::

        problem = LaunchProblem().subject_to(PathConstraint("pitch", lambda s: s["theta"], upper=0.01))
    """


@dataclass(frozen=True)
class EndConstraint(Constraint):
    """A :class:`Constraint` at the end of its phase (``where = "end"``): the release or the stop."""

    where: Where = Where.END


def _attributes(doc: str | None) -> str:
    """The ``Attributes`` section of a numpydoc docstring (indented as a class docstring's)."""
    text = doc or ""
    return text[text.index("    Attributes"):] if "    Attributes" in text else ""


# The two flavours take the fields of Constraint: their docstrings list the same attributes, from one place.
for _flavour in (PathConstraint, EndConstraint):
    _flavour.__doc__ = f"{(_flavour.__doc__ or '').rstrip()}\n\n{_attributes(Constraint.__doc__)}"


@dataclass(frozen=True)
class ObjectiveTerm:
    """A term ``weight * int integrand(signals) dt`` over one phase, added to the objective.

    Attributes
    ----------
    name : str
        Its name (the key of :attr:`~.result.OptimalLaunch.user_terms`).
    integrand : callable
        ``signals -> casadi.SX`` scalar on the phase's signals (controls included).
    weight : float
        Its weight (finite, >= 0).
    phase : PhaseName
        The phase it is integrated over.
    unit : str
        The unit of the integral (for reports).
    """

    name: str
    integrand: Callable[[Signals], Any]
    weight: float = 1.0
    phase: PhaseName = PhaseName.POWERED
    unit: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ProblemError(f"name = {self.name!r}: expected a non-empty string", field="name")
        owner = f"objective term {self.name!r}"
        if not callable(self.integrand):
            raise ProblemError(f"{owner}: integrand = {self.integrand!r}: expected a function of the phase's "
                               "signals", field="integrand")
        object.__setattr__(self, "phase", coerce(PhaseName, self.phase, field="phase", error=ProblemError))
        w = self.weight
        if isinstance(w, bool) or not isinstance(w, int | float) or not math.isfinite(w) or w < 0:
            raise ProblemError(f"{owner}: weight = {w!r}: expected a finite number >= 0", field="weight")

    def evaluate(self, signals: Signals) -> ca.SX:
        """The integrand on ``signals`` (a scalar; errors name this term).

        Parameters
        ----------
        signals : Signals
            The phase's signals.
        """
        owner = f"objective term {self.name!r}"
        value = _apply(owner, "integrand", self.integrand, signals, self.phase)
        if not isinstance(value, ca.SX) or value.numel() != 1:
            raise ProblemError(f"{owner}: integrand gives {value!r}: expected a scalar CasADi SX expression of the "
                               "signals", field="integrand")
        return value


def _stop_position(lim: Limits) -> float:
    return lim.powered_length_m + lim.braking_length_m


_POWERED, _BRAKING = PhaseName.POWERED, PhaseName.BRAKING
K = ConstraintKind

#: The launch's own constraints, in the order of their rows (paper section 8; :mod:`~.problem`): along the
#: powered phase the gaps, the UAV's longitudinal acceleration, the hook force squared, the mechanical power
#: ``F v`` and the peak epigraph ``a - a_peak <= 0``; the thrust's, its rate's and the brake's bounds; the
#: release and the stop conditions; the braking phase's gaps. Each scale is the row's typical magnitude (gaps in
#: mm, the hook force squared in 100 N squared, ...).
BUILTIN_CONSTRAINTS: tuple[Constraint, ...] = (
    Constraint("gap", lambda s: s["gaps_m"], "min_gap_m", "max_gap_m", _POWERED, scale=1e-3, kind=K.GAP, unit="m"),
    Constraint("uav_accel", lambda s: s["uav_accel_mps2"], None, "max_uav_accel_mps2", _POWERED, scale=10.0,
               kind=K.UAV_ACCEL, unit="m/s^2"),
    Constraint("hook_force", lambda s: s["hook_force_sq_N2"], None, lambda lim: lim.max_hook_force_N ** 2,
               _POWERED, scale=1e4, kind=K.HOOK_FORCE, unit="N^2"),
    Constraint("power", lambda s: s["power_W"], None, "max_power_W", _POWERED, scale=1e3, kind=K.POWER, unit="W"),
    Constraint("peak_accel", lambda s: s["accel_mps2"], None, Signal("peak_accel_mps2"), _POWERED, scale=1.0,
               kind=K.PEAK_ACCEL, unit="m/s^2"),
    Constraint("max_force", lambda s: s["thrust_N"], None, "max_force_N", _POWERED, kind=K.MAX_FORCE, unit="N",
               box=True),
    Constraint("min_force", lambda s: s["thrust_N"], 0.0, None, _POWERED, kind=K.MIN_FORCE, unit="N", box=True),
    Constraint("slew", lambda s: s["thrust_rate_Nps"], lambda lim: -lim.max_slew_Nps, "max_slew_Nps", _POWERED,
               kind=K.SLEW, unit="N/s"),
    Constraint("release_speed", lambda s: s["speed_mps"], lambda lim: lim.target_speed_mps - lim.speed_tolerance_mps,
               lambda lim: lim.target_speed_mps + lim.speed_tolerance_mps, _POWERED, Where.END,
               kind=K.RELEASE_SPEED, unit="m/s"),
    Constraint("release_position", lambda s: s["distance_m"], "min_release_position_m", "powered_length_m",
               _POWERED, Where.END, kind=K.RELEASE_POSITION, unit="m"),
    Constraint("gap", lambda s: s["gaps_m"], "min_gap_m", "max_gap_m", _BRAKING, scale=1e-3, kind=K.GAP, unit="m"),
    Constraint("max_brake", lambda s: s["brake_force_N"], 0.0, "max_brake_force_N", _BRAKING, kind=K.MAX_BRAKE,
               unit="N"),
    Constraint("stop_speed", lambda s: s["speed_mps"], 0.0, 0.0, _BRAKING, Where.END, kind=K.STOP_SPEED,
               unit="m/s"),
    Constraint("stop_position", lambda s: s["distance_m"], None, _stop_position, _BRAKING, Where.END,
               kind=K.STOP_POSITION, unit="m"),
)
