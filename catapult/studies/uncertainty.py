"""Uncertain parameters: the ``[uncertainty]`` table, its distributions, and the study file that holds it.

A study file is TOML. Its ``[uncertainty]`` table maps any numeric field of the parameter schema
(:mod:`catapult.contract.schema`, ``"group.key"``) to a distribution; an optional ``[requirements]`` table states
what a launch must achieve (each violated requirement is a failure mode of the study); every other table
is the catapult configuration itself, as in ``catapult simulate --config``::

    [uncertainty]
    "levitation.reference_force_N" = { distribution = "normal", relative_sd = 0.1 }
    "cart.mass_kg" = { distribution = "uniform", relative_half_width = 0.05 }
    "uav.cg_x_m" = { distribution = "truncated_normal", sd = 0.005, lower = -0.01, upper = 0.01 }
    "levitation.field_factor" = { distribution = "lognormal", relative_sd = 0.05 }

    [requirements]
    min_release_speed_mps = 15.0
    min_gap_m = 0.002

Distributions (the nominal value is the configuration's value of the field):

- ``normal``: mean = nominal, standard deviation ``sd`` or ``relative_sd`` x |nominal|;
- ``truncated_normal``: the same normal restricted to ``[lower, upper]`` (at least one bound required);
- ``uniform``: on nominal +- ``half_width`` (or ``relative_half_width`` x |nominal|);
- ``lognormal``: ``ln X`` normal, with mean of X = nominal (> 0) and standard deviation ``sd`` or
  ``relative_sd`` x nominal (so ``sigma_ln = sqrt(ln(1 + cv^2))``, ``mu_ln = ln(nominal) - sigma_ln^2 / 2``).

Correlated fields (for example a fit's parameters, from its covariance): ``correlation = { "other.field" =
rho }`` in an entry sets the rank-normal correlation of the two fields, applied through a Gaussian copula
(each design column mapped to a standard normal, multiplied by the Cholesky factor of the correlation matrix,
and mapped back to [0, 1) before the inverse CDFs); the matrix must be positive definite. For normal
marginals rho is their correlation coefficient exactly.

Every distribution is also cut to its hard bounds ``lower`` / ``upper`` when given, and always to the
field's allowed range from the schema: a sample is drawn by the inverse CDF of the distribution
conditioned on ``[lo, hi]``, ``x = F^-1(F(lo) + u (F(hi) - F(lo)))``, from a point ``u`` of the unit
cube. That one map serves plain random, Latin hypercube and Sobol' designs alike
(:mod:`catapult.studies.sampling`).

Everything is validated before any launch, like every other field: an unknown or non-numeric field, an
unknown key or distribution, a missing, non-positive or doubly given spread, bounds that exclude the
nominal value: :class:`UncertaintyError` (a :class:`~catapult.model.parameters.ConfigError`, exit 2 through the
CLI) naming the field.
"""

from __future__ import annotations

import difflib
import math
import numbers
import os
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any

import numpy as np

from catapult.contract import schema
from catapult.contract.enums import coerce
from catapult.model.parameters import CatapultConfig, ConfigError, config_from_dict, config_to_dict

__all__ = [
    "REQUIREMENTS",
    "Distribution",
    "Requirements",
    "Study",
    "Uncertain",
    "UncertaintyError",
    "correlation_matrix",
    "load_study",
    "parse_requirements",
    "parse_uncertainty",
]


class UncertaintyError(ConfigError):
    """An invalid ``[uncertainty]`` or ``[requirements]`` table; ``field`` names the offending entry."""


class Distribution(StrEnum):
    """Distribution of one uncertain field (the ``distribution`` key).

    Attributes
    ----------
    NORMAL
        Normal, mean = nominal.
    TRUNCATED_NORMAL
        Normal cut to ``[lower, upper]``.
    UNIFORM
        Uniform on nominal +- half width.
    LOGNORMAL
        Log-normal with mean = nominal and the given standard deviation.
    """

    NORMAL = "normal"
    TRUNCATED_NORMAL = "truncated_normal"
    UNIFORM = "uniform"
    LOGNORMAL = "lognormal"


#: The spread keys each distribution takes: (absolute, relative).
_SPREAD_KEYS: dict[Distribution, tuple[str, str]] = {
    Distribution.NORMAL: ("sd", "relative_sd"),
    Distribution.TRUNCATED_NORMAL: ("sd", "relative_sd"),
    Distribution.UNIFORM: ("half_width", "relative_half_width"),
    Distribution.LOGNORMAL: ("sd", "relative_sd"),
}
_ENTRY_KEYS = ("distribution", "sd", "relative_sd", "half_width", "relative_half_width", "lower", "upper",
               "correlation")


@dataclass(frozen=True)
class Uncertain:
    """One uncertain field and its distribution.

    Attributes
    ----------
    field : str
        ``"group.key"`` of the parameter schema.
    distribution : Distribution
        Its distribution.
    nominal : float
        The configuration's value of the field (the mean; the centre for ``uniform``).
    spread : float
        Absolute standard deviation (normal, truncated normal, log-normal) or half width (uniform), in the
        field's unit.
    lower, upper : float
        The effective hard bounds: the user's ``lower``/``upper`` intersected with the schema's range
        (``-inf``/``inf`` where there is none).
    unit : str
        The field's unit (from the schema).
    """

    field: str
    distribution: Distribution
    nominal: float
    spread: float
    lower: float
    upper: float
    unit: str

    def _frozen(self) -> Any:
        from scipy import stats  # imported when a study samples, not with the command line

        d = self.distribution
        if d in (Distribution.NORMAL, Distribution.TRUNCATED_NORMAL):
            return stats.norm(loc=self.nominal, scale=self.spread)
        if d is Distribution.UNIFORM:
            return stats.uniform(loc=self.nominal - self.spread, scale=2.0 * self.spread)
        cv = self.spread / self.nominal
        sigma = math.sqrt(math.log1p(cv * cv))
        return stats.lognorm(s=sigma, scale=math.exp(math.log(self.nominal) - 0.5 * sigma * sigma))

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Values of the field at unit-cube coordinates ``u`` (inverse CDF of the distribution cut to its bounds).

        Parameters
        ----------
        u : numpy.ndarray
            Points in [0, 1).

        Returns
        -------
        numpy.ndarray
            The field's values [its unit], same shape as ``u``, within ``[lower, upper]``.
        """
        dist = self._frozen()
        lo, hi = dist.cdf(self.lower), dist.cdf(self.upper)
        # A design point exactly at 0 (possible in a digital net) would map an unbounded normal to -inf.
        u = np.clip(np.asarray(u, dtype=float), 2.0**-53, 1.0 - 2.0**-53)
        x = dist.ppf(lo + u * (hi - lo))
        return np.clip(x, self.lower, self.upper)

    def describe(self) -> dict[str, Any]:
        """The entry as plain data (for ``statistics.json`` and the study manifest)."""
        return {"field": self.field, "distribution": self.distribution.value, "nominal": self.nominal,
                "spread": self.spread, "lower": _finite_or_none(self.lower), "upper": _finite_or_none(self.upper),
                "unit": self.unit}


def _finite_or_none(x: float) -> float | None:
    return x if math.isfinite(x) else None


def _number(field: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(float(value)):
        raise UncertaintyError(f"uncertainty {field!r}: {key} = {value!r}: expected a finite number", field=field)
    return float(value)


def _entry(field: str, spec: Any, config: CatapultConfig) -> Uncertain:
    group, _, key = field.partition(".")
    try:
        param = schema.param(field)
    except KeyError as exc:
        names = [f"{g.name}.{p.name}" for g in schema.GROUPS for p in g.params if p.numeric]
        close = difflib.get_close_matches(field, names, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise UncertaintyError(f"uncertainty: unknown field {field!r}{hint}; expected a numeric field "
                               "'group.key' of the parameter schema", field=field) from exc
    if not param.numeric or isinstance(param.default, int):
        kind = "an integer" if param.numeric else "a choice"
        raise UncertaintyError(f"uncertainty {field!r}: the field is {kind}, not a real number; only real-valued "
                               "fields can be uncertain", field=field)
    if not isinstance(spec, Mapping):
        raise UncertaintyError(f"uncertainty {field!r}: expected an inline table such as "
                               "{ distribution = \"normal\", relative_sd = 0.1 }, got " + repr(spec), field=field)
    unknown = [k for k in spec if k not in _ENTRY_KEYS]
    if unknown:
        raise UncertaintyError(f"uncertainty {field!r}: unknown key {unknown[0]!r}; allowed: "
                               f"{', '.join(_ENTRY_KEYS)}", field=field)
    if "distribution" not in spec:
        raise UncertaintyError(f"uncertainty {field!r}: missing 'distribution' (one of "
                               f"{', '.join(d.value for d in Distribution)})", field=field)
    try:
        dist = coerce(Distribution, spec["distribution"], field=f"uncertainty {field!r}: distribution",
                      error=ValueError)
    except ValueError as exc:
        raise UncertaintyError(str(exc), field=field) from None
    nominal = float(config_to_dict(config)[group][key])
    absolute, relative = _SPREAD_KEYS[dist]
    wrong = [k for k in ("sd", "relative_sd", "half_width", "relative_half_width")
             if k in spec and k not in (absolute, relative)]
    if wrong:
        raise UncertaintyError(f"uncertainty {field!r}: {wrong[0]!r} does not apply to a {dist.value} distribution; "
                               f"give {absolute!r} or {relative!r}", field=field)
    if (absolute in spec) == (relative in spec):
        raise UncertaintyError(f"uncertainty {field!r}: give exactly one of {absolute!r} (absolute, "
                               f"{param.unit}) or {relative!r} (a fraction of the nominal {nominal:g})", field=field)
    if absolute in spec:
        spread = _number(field, absolute, spec[absolute])
        key_given = absolute
    else:
        fraction = _number(field, relative, spec[relative])
        if nominal == 0.0:
            raise UncertaintyError(f"uncertainty {field!r}: {relative} cannot scale a nominal value of 0; give "
                                   f"{absolute!r} in {param.unit}", field=field)
        spread, key_given = fraction * abs(nominal), relative
    if not spread > 0.0:
        raise UncertaintyError(f"uncertainty {field!r}: {key_given} = {spec[key_given]!r}: expected a spread > 0",
                               field=field)
    if dist is Distribution.LOGNORMAL and not nominal > 0.0:
        raise UncertaintyError(f"uncertainty {field!r}: a lognormal distribution needs a nominal value > 0, "
                               f"the configuration has {nominal:g}", field=field)
    lower = _number(field, "lower", spec["lower"]) if "lower" in spec else -math.inf
    upper = _number(field, "upper", spec["upper"]) if "upper" in spec else math.inf
    if dist is Distribution.TRUNCATED_NORMAL and not (math.isfinite(lower) or math.isfinite(upper)):
        raise UncertaintyError(f"uncertainty {field!r}: a truncated_normal distribution needs 'lower' or 'upper'",
                               field=field)
    if not lower < upper:
        raise UncertaintyError(f"uncertainty {field!r}: lower = {lower:g} is not below upper = {upper:g}", field=field)
    if not lower <= nominal <= upper:
        raise UncertaintyError(f"uncertainty {field!r}: the bounds [{lower:g}, {upper:g}] exclude the nominal value "
                               f"{nominal:g} {param.unit}", field=field)
    if param.min is not None:
        lower = max(lower, param.min)
    if param.max is not None:
        upper = min(upper, param.max)
    return Uncertain(field, dist, nominal, spread, lower, upper, param.unit)


def parse_uncertainty(table: Any, config: CatapultConfig) -> tuple[Uncertain, ...]:
    """Validate an ``[uncertainty]`` table against the parameter schema and the configuration's nominal values.

    Parameters
    ----------
    table : mapping
        ``{"group.key": {distribution = ..., spread ..., lower/upper ...}}`` as read from TOML.
    config : CatapultConfig
        The nominal catapult.

    Returns
    -------
    tuple of Uncertain
        One entry per field, in the table's order.

    Raises
    ------
    UncertaintyError
        On an empty table or any invalid entry (naming the field).
    """
    if not isinstance(table, Mapping) or not table:
        raise UncertaintyError("uncertainty: expected a non-empty table of \"group.key\" = { distribution = ... }",
                               field="uncertainty")
    return tuple(_entry(str(field), spec, config) for field, spec in table.items())


def correlation_matrix(table: Mapping[str, Any]) -> np.ndarray | None:
    """The correlation matrix of an ``[uncertainty]`` table's fields (table order), or None when uncorrelated.

    Parameters
    ----------
    table : mapping
        The ``[uncertainty]`` table, already checked by :func:`parse_uncertainty`.

    Raises
    ------
    UncertaintyError
        On a correlation with a field not in the table or with itself, a coefficient outside (-1, 1), two
        different values for one pair, or a matrix that is not positive definite.
    """
    fields = [str(f) for f in table]
    corr = np.eye(len(fields))
    given = False
    for i, field in enumerate(fields):
        pairs = table[field].get("correlation") if isinstance(table[field], Mapping) else None
        if pairs is None:
            continue
        if not isinstance(pairs, Mapping):
            raise UncertaintyError(f"uncertainty {field!r}: correlation: expected a table {{ \"group.key\" = rho }}, "
                                   f"got {pairs!r}", field=field)
        for other, rho in pairs.items():
            if other not in fields or other == field:
                others = [f for f in fields if f != field]
                expected = (f"another field of the table ({', '.join(others)})" if others else
                            "another uncertain field, and this table has no other")
                raise UncertaintyError(f"uncertainty {field!r}: correlation with {other!r}: expected {expected}",
                                       field=field)
            value = _number(field, f"correlation[{other!r}]", rho)
            if not -1.0 < value < 1.0:
                raise UncertaintyError(f"uncertainty {field!r}: correlation with {other!r} = {value:g}: expected a "
                                       "value in (-1, 1)", field=field)
            j = fields.index(other)
            if corr[i, j] != 0.0 and corr[i, j] != value:
                raise UncertaintyError(f"uncertainty {field!r}: correlation with {other!r} is given twice, "
                                       f"{corr[i, j]:g} and {value:g}", field=field)
            corr[i, j] = corr[j, i] = value
            given = True
    if not given:
        return None
    if np.min(np.linalg.eigvalsh(corr)) <= 1e-12:
        raise UncertaintyError("uncertainty: the correlations do not form a positive definite matrix (eigenvalues "
                               f"{np.round(np.linalg.eigvalsh(corr), 6).tolist()})", field="uncertainty")
    return corr


@dataclass(frozen=True)
class Requirements:
    """What a launch must achieve; each violated one is a failure mode of the study (None: not required).

    Attributes
    ----------
    min_release_speed_mps : float or None
        The UAV must be released at least this fast [m/s].
    min_gap_m : float or None
        Every container must keep at least this gap over the whole run [m].
    min_clearance_m : float or None
        The UAV's underside must stay at least this far above the cart's deck after the release [m]
        (``min_clearance_m`` of the summary, :mod:`catapult.simulate.separation`).
    max_peak_accel_g : float or None
        The pair's peak acceleration must stay below this [g].
    max_uav_peak_accel_g : float or None
        The UAV's peak longitudinal acceleration while attached must stay below this [g] (compare
        ``uav.max_longitudinal_accel_g``).
    max_abs_pitch_at_release_rad : float or None
        The cart's |pitch| at release must stay below this [rad].
    min_uav_height_gain_1s_m : float or None
        The UAV must climb at least this much in its first second of free flight [m].
    """

    min_release_speed_mps: float | None = None
    min_gap_m: float | None = None
    min_clearance_m: float | None = None
    max_peak_accel_g: float | None = None
    max_uav_peak_accel_g: float | None = None
    max_abs_pitch_at_release_rad: float | None = None
    min_uav_height_gain_1s_m: float | None = None

    def violations(self, row: Mapping[str, Any]) -> list[str]:
        """The names of the requirements a sample's outputs violate (a missing output violates its requirement).

        Parameters
        ----------
        row : mapping
            One sample's outputs (:data:`catapult.studies.montecarlo.OUTPUT_COLUMNS`).
        """
        checks = (
            ("min_release_speed_mps", "release_speed_mps", lambda v, r: v >= r),
            ("min_gap_m", "min_gap_m", lambda v, r: v >= r),
            ("min_clearance_m", "min_clearance_m", lambda v, r: v >= r),
            ("max_peak_accel_g", "peak_accel_g", lambda v, r: v <= r),
            ("max_uav_peak_accel_g", "uav_peak_accel_g", lambda v, r: v <= r),
            ("max_abs_pitch_at_release_rad", "pitch_at_release_rad", lambda v, r: abs(v) <= r),
            ("min_uav_height_gain_1s_m", "uav_height_gain_1s_m", lambda v, r: v >= r),
        )
        out = []
        for name, column, ok in checks:
            limit = getattr(self, name)
            if limit is None:
                continue
            value = row.get(column)
            if value is None or not (isinstance(value, float | int) and math.isfinite(value)) or not ok(value, limit):
                out.append(name)
        return out

    def describe(self) -> dict[str, float]:
        """The requirements that are set, as plain data."""
        return {k: v for k, v in self.__dict__.items() if v is not None}


#: Names of the requirements (keys of the ``[requirements]`` table).
REQUIREMENTS: tuple[str, ...] = tuple(Requirements.__dataclass_fields__)


def parse_requirements(table: Any) -> Requirements:
    """Validate a ``[requirements]`` table.

    Parameters
    ----------
    table : mapping or None
        ``{name: limit}`` with names from :data:`REQUIREMENTS`.

    Raises
    ------
    UncertaintyError
        On an unknown name or a non-finite limit.
    """
    if table is None:
        return Requirements()
    if not isinstance(table, Mapping):
        raise UncertaintyError(f"requirements: expected a table, got {table!r}", field="requirements")
    values = {}
    for key, value in table.items():
        if key not in REQUIREMENTS:
            raise UncertaintyError(f"requirements: unknown key {key!r}; allowed: {', '.join(REQUIREMENTS)}",
                                   field=f"requirements.{key}")
        values[key] = _number(f"requirements.{key}", key, value)
    return Requirements(**values)


@dataclass(frozen=True)
class Study:
    """A validated study definition: the nominal catapult, its uncertain fields and the requirements.

    Attributes
    ----------
    config : CatapultConfig
        The nominal catapult.
    uncertain : tuple of Uncertain
        The uncertain fields.
    requirements : Requirements
        What a launch must achieve.
    correlation : tuple of tuple of float or None
        Correlation matrix of the fields (in ``uncertain`` order; :func:`correlation_matrix`), None when they
        are independent.
    """

    config: CatapultConfig
    uncertain: tuple[Uncertain, ...]
    requirements: Requirements
    correlation: tuple[tuple[float, ...], ...] | None = None

    def correlate(self, unit: np.ndarray) -> np.ndarray:
        """Apply the fields' correlation to an ``(n, d)`` design on the unit cube (Gaussian copula).

        Parameters
        ----------
        unit : numpy.ndarray
            Independent design points in [0, 1).

        Returns
        -------
        numpy.ndarray
            The design itself when the fields are uncorrelated; else ``Phi(Phi^-1(u) L^T)`` with ``L`` the
            Cholesky factor of the correlation matrix.
        """
        if self.correlation is None:
            return unit
        from scipy import stats

        factor = np.linalg.cholesky(np.array(self.correlation))
        z = stats.norm.ppf(np.clip(unit, 1e-300, 1.0 - 2.0**-53))
        return stats.norm.cdf(z @ factor.T)

    @property
    def fields(self) -> tuple[str, ...]:
        """The uncertain fields' names, in order."""
        return tuple(u.field for u in self.uncertain)


def _read_toml(path: str | os.PathLike[str], what: str) -> dict[str, Any]:
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise UncertaintyError(f"{path}: cannot read {what}: {exc.strerror or exc}", field=what) from exc
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise UncertaintyError(f"{path}: not valid TOML: {exc}", field=what) from exc


def load_study(uncertainty: str | os.PathLike[str] | Mapping[str, Any] | None = None,
               config: str | os.PathLike[str] | CatapultConfig | None = None) -> Study:
    """Read and validate a study: the configuration, its ``[uncertainty]`` and ``[requirements]`` tables.

    Parameters
    ----------
    uncertainty : path or mapping, optional
        A TOML file (or its parsed content) with an ``[uncertainty]`` table, optionally ``[requirements]``
        and configuration tables; when omitted, the configuration file must hold the ``[uncertainty]`` table.
    config : path or CatapultConfig, optional
        The catapult configuration (TOML, which may itself hold ``[uncertainty]`` and ``[requirements]``);
        the defaults when omitted. Configuration tables of the uncertainty file override it.

    Raises
    ------
    UncertaintyError, catapult.model.parameters.ConfigError
        On any invalid table; the message starts with the file and names the field.
    """
    data: dict[str, Any] = {}
    base: CatapultConfig | None = None
    source = "uncertainty"
    if isinstance(config, CatapultConfig):
        base = config
    elif config is not None:
        data = _read_toml(config, "configuration")
        source = str(config)
    if isinstance(uncertainty, Mapping):
        extra = dict(uncertainty)
    elif uncertainty is not None:
        extra = _read_toml(uncertainty, "uncertainty")
        source = str(uncertainty)
    else:
        extra = {}
    table = extra.pop("uncertainty", None) if "uncertainty" in extra else data.pop("uncertainty", None)
    data.pop("uncertainty", None)
    req = extra.pop("requirements", None) if "requirements" in extra else data.pop("requirements", None)
    data.pop("requirements", None)
    if table is None:
        raise UncertaintyError(f"{source}: no [uncertainty] table (give it in the uncertainty file or the "
                               "configuration)", field="uncertainty")
    try:
        merged = config_to_dict(base) if base is not None else data
        for group, values in extra.items():
            if isinstance(values, Mapping) and isinstance(merged.get(group), Mapping):
                merged[group] = {**merged[group], **values}
            else:
                merged[group] = values
        nominal = config_from_dict(merged)
        uncertain = parse_uncertainty(table, nominal)
        corr = correlation_matrix(table)
        return Study(nominal, uncertain, parse_requirements(req),
                     None if corr is None else tuple(tuple(float(v) for v in row) for row in corr))
    except ConfigError as exc:
        raise type(exc)(f"{source}: {exc}", field=exc.field) from None
