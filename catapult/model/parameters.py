"""Validated, named parameters of the catapult, read from and written to TOML.

One frozen dataclass per group, built from the schema declared as data in :mod:`catapult.contract.schema` (names,
defaults, units, ranges and sources, one record per field); every field carries ``metadata`` with its
``unit``, a one-line ``doc``, its allowed range (``min``, ``max``, ``min_inclusive``, ``max_inclusive``;
``None`` for no bound) and its ``source``. The defaults describe a laboratory prototype consistent with the
paper (sections 2 and 8): 16 YBCO discs of 21 mm x 8 mm in four containers over two NdFeB rails, a linear
motor, a small UAV released at take-off speed.

Parameter vector ``p``
----------------------
The CasADi functions (``cart_ode(x, u, p)``, ``uav_ode(x, u, p)``, ...) take the numeric fields of the
*model* groups :data:`MODEL_GROUPS` = environment, track, cart, levitation, uav, flattened in that group
order and in dataclass field order within each group; :data:`P_NAMES` lists them as ``"group.field"``,
:func:`model_vector` builds ``p`` and :func:`p_index` finds a name. The motor and launch groups describe the
actuator limits and the launch procedure; they are not in ``p``. :func:`config_vector` is the one projection
of a configuration onto the other vectors whose entries are named after its fields: the simulator's
``launch_vector`` and the optimiser's ``problem_vector``.

TOML
----
One table per group, keys as the field names, SI units (``catapult/data/default.toml`` is the template
written by :func:`save_config` for the defaults). Missing keys take the defaults. An unknown group or key,
a value that is not a number (or, for ``launch.release``, not one of :class:`ReleaseMode`), a non-finite
value or a value out of range raises :class:`ConfigError` naming the field, the value and the allowed range.
One file serves every command: the tables of :data:`STUDY_TABLES` (``[uncertainty]``, ``[requirements]``),
which ``catapult montecarlo`` reads and validates (:func:`catapult.studies.uncertainty.load_study`), are
recognised by :func:`load_config` (each must be a table) and left out of the configuration.

NumPy, the standard library and ``tomli_w`` only (no CasADi, no SymPy).
"""

from __future__ import annotations

import difflib
import enum
import math
import numbers
import os
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, make_dataclass
from functools import cache
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import tomli_w

from catapult.contract import schema
from catapult.contract.atomic import write_text_atomic
from catapult.contract.enums import coerce
from catapult.contract.layout import Layout
from catapult.contract.schema import ReleaseMode
from catapult.errors import CatapultInputError
from catapult.model.mass_properties import MassProperties, check_mass_properties, inertia_from_vector

__all__ = [
    "MODEL_GROUPS",
    "P_NAMES",
    "STUDY_TABLES",
    "UAV",
    "Cart",
    "CatapultConfig",
    "ConfigError",
    "Control",
    "Environment",
    "Launch",
    "Levitation",
    "Motor",
    "ReleaseMode",
    "Track",
    "combined_mass_properties",
    "config_from_dict",
    "config_to_dict",
    "config_to_toml",
    "config_value",
    "config_vector",
    "default_config",
    "describe",
    "load_config",
    "model_vector",
    "p_index",
    "save_config",
    "with_values",
]


class ConfigError(CatapultInputError):
    """An invalid or unreadable configuration; ``field`` names the offending ``group.key`` when known (exit 2)."""


def _checked(name: str, spec: schema.Param, value: Any) -> Any:
    """Validate and normalise one value (``name`` is ``group.key``); raise :class:`ConfigError`."""
    if not spec.numeric:
        return coerce(type(spec.default), value, field=name, error=ConfigError)
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigError(f"{name} = {value!r}: expected a number", field=name)
    if isinstance(spec.default, int):
        if not isinstance(value, numbers.Integral):
            raise ConfigError(f"{name} = {value!r}: expected an integer", field=name)
        number: float | int = int(value)
    else:
        number = float(value)
        if not math.isfinite(number):
            raise ConfigError(f"{name} = {number!r}: expected a finite number", field=name)
    if not spec.admits(number):
        raise ConfigError(f"{name} = {number!r}: expected a value {spec.range_text()}", field=name)
    return number


class _Group:
    """Validation shared by the parameter groups (range and type of every field, in ``__post_init__``)."""

    GROUP: ClassVar[schema.Group]

    def __post_init__(self) -> None:
        for spec in self.GROUP.params:
            value = _checked(f"{self.GROUP.name}.{spec.name}", spec, getattr(self, spec.name))
            object.__setattr__(self, spec.name, value)


def _group_class(group: schema.Group) -> type[_Group]:
    """The frozen dataclass of one schema group: one field per :class:`catapult.contract.schema.Param`, in order.

    Each field's ``metadata`` holds the record's unit, doc, range and source
    (:meth:`catapult.contract.schema.Param.metadata`).
    """
    specs = [(p.name, type(p.default), field(default=p.default, metadata=p.metadata())) for p in group.params]
    return make_dataclass(group.class_name, specs, bases=(_Group,), frozen=True,
                          namespace={"GROUP": group, "__doc__": group.docstring(), "__module__": __name__})


# -- groups (declared as data in catapult.contract.schema) ------------------------------------------------------

Environment = _group_class(schema.ENVIRONMENT)
Track = _group_class(schema.TRACK)
Cart = _group_class(schema.CART)
Levitation = _group_class(schema.LEVITATION)
UAV = _group_class(schema.UAV)
Motor = _group_class(schema.MOTOR)
Launch = _group_class(schema.LAUNCH)
Control = _group_class(schema.CONTROL)


_GROUP_TYPES: dict[str, type[_Group]] = {
    kind.GROUP.name: kind for kind in (Environment, Track, Cart, Levitation, UAV, Motor, Launch, Control)
}


@dataclass(frozen=True)
class CatapultConfig:
    """The whole catapult: model groups (in ``p``) and actuator and procedure groups.

    Attributes
    ----------
    environment : Environment
        Gravity and air.
    track : Track
        Base and rails.
    cart : Cart
        The levitating cart.
    levitation : Levitation
        The levitation law of one container.
    uav : UAV
        The UAV carried until release.
    motor : Motor
        Linear-motor and brake limits.
    launch : Launch
        The launch procedure.
    control : Control
        The launch controller's sampling, measurement noise and weights (:mod:`catapult.control`).
    """

    environment: Environment = field(default_factory=Environment)
    track: Track = field(default_factory=Track)
    cart: Cart = field(default_factory=Cart)
    levitation: Levitation = field(default_factory=Levitation)
    uav: UAV = field(default_factory=UAV)
    motor: Motor = field(default_factory=Motor)
    launch: Launch = field(default_factory=Launch)
    control: Control = field(default_factory=Control)

    def __post_init__(self) -> None:
        for name, kind in _GROUP_TYPES.items():
            if not isinstance(getattr(self, name), kind):
                raise ConfigError(f"{name}: expected a {kind.__name__}, got {type(getattr(self, name)).__name__}")
        _cross_check(self)


@cache
def default_config() -> CatapultConfig:
    """The defaults, ``CatapultConfig()``, built once: every group is frozen, so one instance serves every
    caller that is given no configuration."""
    return CatapultConfig()


def _cross_check(config: CatapultConfig) -> None:
    """Checks that involve several fields; raise :class:`ConfigError`."""
    cart, uav, launch, motor = config.cart, config.uav, config.launch, config.motor
    try:
        check_mass_properties(cart.mass_kg, np.zeros(3), _cart_inertia(cart), name="cart")
    except ValueError as exc:
        raise ConfigError(f"cart.inertia_*_kgm2: {exc}", field="cart.inertia_xx_kgm2") from None
    try:
        check_mass_properties(uav.mass_kg, np.zeros(3), _uav_inertia(uav), name="uav")
    except ValueError as exc:
        raise ConfigError(f"uav.inertia_*_kgm2: {exc}", field="uav.inertia_xx_kgm2") from None
    if launch.uav_thrust_N > uav.max_thrust_N:
        raise ConfigError(
            f"launch.uav_thrust_N = {launch.uav_thrust_N!r}: expected a value <= uav.max_thrust_N = "
            f"{uav.max_thrust_N!r} N",
            field="launch.uav_thrust_N",
        )
    if launch.brake_force_N > motor.max_brake_force_N:
        raise ConfigError(
            f"launch.brake_force_N = {launch.brake_force_N!r}: expected a value <= motor.max_brake_force_N = "
            f"{motor.max_brake_force_N!r} N",
            field="launch.brake_force_N",
        )
    cart = config.cart
    # z is down: the UAV rides on the cart, so its centre of mass and the hook lie above the containers'
    # undersides (smaller z_s), which sit on the rails.
    for name, value in (("uav.cg_z_m", config.uav.cg_z_m), ("uav.hook_z_m", config.uav.hook_z_m)):
        if value >= cart.container_z_m:
            raise ConfigError(
                f"{name} = {value!r}: expected a value < cart.container_z_m = {cart.container_z_m!r} m "
                "(z_s points down: the UAV rides above the containers, not below the rails)",
                field=name,
            )


def _cart_inertia(cart: Cart) -> np.ndarray:
    return inertia_from_vector(
        cart.inertia_xx_kgm2,
        cart.inertia_yy_kgm2,
        cart.inertia_zz_kgm2,
        cart.inertia_xy_kgm2,
        cart.inertia_xz_kgm2,
        cart.inertia_yz_kgm2,
    )


def _uav_inertia(uav: UAV) -> np.ndarray:
    return inertia_from_vector(
        uav.inertia_xx_kgm2, uav.inertia_yy_kgm2, uav.inertia_zz_kgm2, 0.0, uav.inertia_xz_kgm2, 0.0
    )


def combined_mass_properties(config: CatapultConfig) -> MassProperties:
    """Cart and attached UAV as one rigid body (section 6), about the cart's centre of mass, axes s.

    The UAV's central inertia is given in its axes c; it is expressed in s with ``R_s/c = R_c/s^T``,
    ``R_c/s`` the pitch rotation of (5.5) by ``uav.mount_pitch_rad``, and placed at ``uav.cg_*_m``.

    Parameters
    ----------
    config : CatapultConfig
        The catapult configuration.
    """
    cart, uav = config.cart, config.uav
    body_cart = MassProperties.from_centroidal(cart.mass_kg, np.zeros(3), _cart_inertia(cart))
    c, s = math.cos(uav.mount_pitch_rad), math.sin(uav.mount_pitch_rad)
    r_c_s = np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])
    central_s = r_c_s.T @ _uav_inertia(uav) @ r_c_s
    body_uav = MassProperties.from_centroidal(
        uav.mass_kg, np.array([uav.cg_x_m, uav.cg_y_m, uav.cg_z_m]), central_s
    )
    return body_cart + body_uav


# -- parameter vector -----------------------------------------------------------------------------------------

#: Groups whose numeric fields make up the parameter vector ``p`` of the CasADi functions, in order.
MODEL_GROUPS: tuple[str, ...] = schema.MODEL_GROUPS
#: Names ``"group.field"`` of the entries of ``p``, in order (the layout :data:`catapult.contract.schema.P`).
P_NAMES: tuple[str, ...] = schema.P_NAMES


_P_PATHS: tuple[tuple[str, str], ...] = tuple(tuple(name.split(".")) for name in P_NAMES)  # type: ignore[misc]


def model_vector(config: CatapultConfig) -> np.ndarray:
    """The parameter vector ``p`` (float, shape ``(len(P_NAMES),)``) in :data:`P_NAMES` order.

    Parameters
    ----------
    config : CatapultConfig
        The catapult configuration.
    """
    return np.array([float(getattr(getattr(config, group), key)) for group, key in _P_PATHS], dtype=float)


def config_value(config: CatapultConfig, name: str) -> float:
    """The value of the configuration field ``name`` (``"group.key"`` of :mod:`catapult.contract.schema`).

    Parameters
    ----------
    config : CatapultConfig
        The catapult configuration.
    name : str
        A dotted field name, e.g. ``"motor.max_force_N"``.

    Raises
    ------
    ConfigError
        When ``name`` is not a numeric field of the configuration (``field`` is ``name``).
    """
    group, _, key = name.partition(".")
    section = getattr(config, group, None)
    value = getattr(section, key, None) if section is not None and key else None
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigError(f"{name!r}: expected a numeric configuration field 'group.key'", field=name)
    return float(value)


def config_vector(config: CatapultConfig, layout: Layout, values: Mapping[str, float] | None = None) -> np.ndarray:
    """The vector of ``layout`` for ``config``: the one projection of a configuration onto the vectors the
    simulator (its ``launch_vector``) and the optimiser (its ``problem_vector``) evaluate their functions on.

    Each entry is found by its name: ``values[name]`` when given (what is not a configuration field: a
    problem's weights, an override), otherwise the configuration field of that name (:func:`config_value`);
    the model vector ``p`` is one such run of names (:data:`P_NAMES`).

    Parameters
    ----------
    config : CatapultConfig
        The catapult configuration.
    layout : Layout
        The vector's layout; its entries are scalars named ``"group.key"`` or in ``values``.
    values : mapping of str to float, optional
        Entries that are not read from the configuration, or that replace what it holds.

    Raises
    ------
    ConfigError
        For an entry that is neither in ``values`` nor a numeric configuration field (``field`` names it).
    """
    given = {} if values is None else values
    return np.array([float(given[n]) if n in given else config_value(config, n) for n in layout.names], dtype=float)


def p_index(name: str) -> int:
    """Index of ``name`` (``"group.field"``) in ``p``; ``KeyError`` naming close matches when unknown.

    Parameters
    ----------
    name : str
        A name of :data:`P_NAMES`.
    """
    return schema.P.index(name)


# -- dictionaries and TOML ------------------------------------------------------------------------------------


def config_to_dict(config: CatapultConfig) -> dict[str, dict[str, float | int | str]]:
    """Nested plain dictionary ``{group: {key: value}}`` (enums as their string values).

    Parameters
    ----------
    config : CatapultConfig
        The catapult configuration.
    """
    out: dict[str, dict[str, float | int | str]] = {}
    for group in _GROUP_TYPES:
        obj = getattr(config, group)
        table: dict[str, float | int | str] = {}
        for f in fields(obj):
            value = getattr(obj, f.name)
            table[f.name] = value.value if isinstance(value, enum.Enum) else value
        out[group] = table
    return out


def _unknown(kind: str, name: str, allowed: list[str], *, field_name: str | None = None) -> ConfigError:
    close = difflib.get_close_matches(name.split(".")[-1], allowed, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return ConfigError(
        f"unknown {kind} {name!r}{hint}; allowed: {', '.join(allowed)}", field=field_name or name
    )


def config_from_dict(data: Mapping[str, Any]) -> CatapultConfig:
    """Build and validate a configuration from ``{group: {key: value}}``; missing keys take defaults.

    Parameters
    ----------
    data : mapping
        ``{group: {key: value}}``, as read from TOML.

    Raises
    ------
    ConfigError
        On an unknown group or key (naming it and listing the allowed ones), a value of the wrong type,
        a non-finite or out-of-range value, or a failed cross-field check.
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"configuration: expected a table of groups, got {type(data).__name__}")
    groups: dict[str, _Group] = {}
    for group, table in data.items():
        if group not in _GROUP_TYPES:
            raise _unknown("group", str(group), list(_GROUP_TYPES))
        if not isinstance(table, Mapping):
            raise ConfigError(f"{group}: expected a table of parameters, got {table!r}", field=group)
        kind = _GROUP_TYPES[group]
        allowed = [f.name for f in fields(kind)]  # type: ignore[arg-type]
        for key in table:
            if key not in allowed:
                raise _unknown(f"key in [{group}]", f"{group}.{key}", allowed)
        groups[group] = kind(**table)
    return CatapultConfig(**groups)  # type: ignore[arg-type]


def with_values(config: CatapultConfig, values: Mapping[str, Any]) -> CatapultConfig:
    """A copy of ``config`` with ``{"group.key": value}`` replaced, validated like :func:`config_from_dict`.

    Parameters
    ----------
    config : CatapultConfig
        The catapult configuration.
    values : mapping
        ``{"group.key": value}``.

    Raises
    ------
    ConfigError
        On an unknown name (naming it) or an invalid value.
    """
    data = config_to_dict(config)
    for name, value in values.items():
        group, _, key = name.partition(".")
        if group not in data:
            raise _unknown("group", name, list(data), field_name=name)
        if key not in data[group]:
            raise _unknown(f"key in [{group}]", name, list(data[group]))
        data[group][key] = value
    return config_from_dict(data)


_TOML_HEADER = (
    "# Catapult configuration, SI units (m, s, kg, N, rad). Missing keys take the defaults.\n"
    "# Written by catapult.model.parameters.save_config; ranges and sources: catapult.model.parameters.describe().\n"
)


def config_to_toml(config: CatapultConfig) -> str:
    """TOML text of ``config``: one table per group, each key followed by ``# [unit] doc``.

    Parameters
    ----------
    config : CatapultConfig
        The catapult configuration.
    """
    lines = [_TOML_HEADER]
    for group, table in config_to_dict(config).items():
        lines.append(f"[{group}]")
        metas = {f.name: f.metadata for f in fields(_GROUP_TYPES[group])}  # type: ignore[arg-type]
        for key, value in table.items():
            meta = metas[key]
            entry = tomli_w.dumps({key: value}).rstrip("\n")
            lines.append(f"{entry}  # [{meta['unit']}] {meta['doc']}")
        lines.append("")
    return "\n".join(lines)


def save_config(config: CatapultConfig, path: str | os.PathLike[str]) -> bool:
    """Write ``config`` as TOML to ``path`` atomically; True when the file changed.

    Parameters
    ----------
    config : CatapultConfig
        The catapult configuration.
    path : str or path-like
        The TOML file to write.
    """
    return write_text_atomic(path, config_to_toml(config))


#: Tables a configuration file may hold for ``catapult montecarlo`` (the uncertain fields and the requirements of
#: a study); :func:`load_config` recognises them and leaves them to the study.
STUDY_TABLES: tuple[str, ...] = ("uncertainty", "requirements")


def load_config(path: str | os.PathLike[str]) -> CatapultConfig:
    """Read and validate a TOML configuration; missing keys take the defaults.

    The study tables :data:`STUDY_TABLES` are recognised (each must be a table) and skipped, so the file that
    ``catapult montecarlo --config`` reads also serves ``simulate`` and ``optimize``.

    Parameters
    ----------
    path : str or path-like
        The TOML file.

    Raises
    ------
    ConfigError
        When the file cannot be read, is not TOML, or holds an invalid configuration (the message starts
        with the path and names the field).
    """
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read configuration: {exc.strerror or exc}") from exc
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from exc
    for name in STUDY_TABLES:  # the study's tables: validated by catapult.studies when a study reads them
        table = data.pop(name, {})
        if not isinstance(table, Mapping):
            raise ConfigError(f"{path}: {name} = {table!r}: expected the [{name}] table of a catapult montecarlo study",
                              field=name)
    try:
        return config_from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}", field=exc.field) from None


def describe(config: CatapultConfig) -> str:
    """Plain-text table of every parameter: name, value, unit and source.

    Parameters
    ----------
    config : CatapultConfig
        The catapult configuration.
    """
    rows = [("name", "value", "unit", "source")]
    for group in _GROUP_TYPES:
        obj = getattr(config, group)
        for f in fields(obj):
            value = getattr(obj, f.name)
            text = value.value if isinstance(value, enum.Enum) else repr(value)
            rows.append((f"{group}.{f.name}", text, f.metadata["unit"], f.metadata["source"]))
    widths = [max(len(r[i]) for r in rows) for i in range(3)]
    out = []
    for i, r in enumerate(rows):
        out.append(f"{r[0]:<{widths[0]}}  {r[1]:>{widths[1]}}  {r[2]:<{widths[2]}}  {r[3]}".rstrip())
        if i == 0:
            out.append("  ".join("-" * w for w in widths) + "  " + "-" * 6)
    return "\n".join(out) + "\n"
