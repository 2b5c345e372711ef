"""Motor-thrust profiles: tables in time or position, read and written as ``catapult-profile/1`` JSON.

A profile says what the linear motor does during the powered section (section 8 of the paper uses a
constant horizontal acceleration; :mod:`catapult.simulate` builds that one from the model). A table is
what users write by hand and what :mod:`catapult.optimal_control` exports; ``catapult simulate --profile
FILE`` reads it.

File format (JSON, one object)::

    {
      "format": "catapult-profile/1",
      "quantity": "thrust_N" | "acceleration_mps2",   # what the values are
      "axis": "time_s" | "position_m",                # the independent variable (time, or distance along x_m)
      "knots": [0.0, 0.1, ...],                       # strictly increasing
      "values": [120.0, 118.5, ...],                  # one per knot, linear in between, held beyond the ends
      "uav_thrust_N": 8.0,                            # optional: the UAV's own thrust, constant
      "braking": {"position_m": [8.0, 8.4, ...],      # optional: the cart's braking after the release, held
                  "brake_force_N": [150.0, 148.2, ...]},  # from each position to the next (to the stop)
      "meta": {...}                                   # optional: who wrote it, with what settings
    }
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum, StrEnum
from pathlib import Path
from typing import Any

import numpy as np

from catapult.contract.atomic import write_text_atomic
from catapult.contract.enums import coerce
from catapult.errors import CatapultInputError

__all__ = ["CONSTANT_PROFILE", "FORMAT", "Axis", "BrakeSchedule", "ProfileError", "ProfileTable", "Quantity",
           "load_profile"]

FORMAT = "catapult-profile/1"

#: The ``profile`` word (``--profile constant``) that names the constant acceleration of the configuration
#: (``launch.acceleration_mps2``) rather than a profile file.
CONSTANT_PROFILE = "constant"


class ProfileError(CatapultInputError):
    """A profile file or table is malformed; the message names the field, its value and what was expected (exit 2)."""


class Axis(StrEnum):
    """Independent variable of a table."""

    TIME = "time_s"
    POSITION = "position_m"


class Quantity(StrEnum):
    """What a table prescribes."""

    THRUST = "thrust_N"
    ACCELERATION = "acceleration_mps2"


def _checked_axis(name: str, values: np.ndarray, *, increasing: bool, nonnegative: bool, unit: str) -> None:
    """Refuse a non-finite entry, a negative one (``nonnegative``) or a step that does not increase."""
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise ProfileError(f"profile {name}[{bad[0]}] = {float(values[bad[0]])!r}: expected a finite number")
    if nonnegative and values.size and values.min() < 0:
        k = int(np.argmin(values))
        raise ProfileError(f"profile {name}[{k}] = {float(values[k]):g} {unit}: expected a value >= 0")
    if increasing:
        steps = np.flatnonzero(np.diff(values) <= 0)
        if steps.size:
            k = int(steps[0])
            raise ProfileError(f"profile {name}[{k + 1}] = {float(values[k + 1])!r} after {name}[{k}] = "
                               f"{float(values[k])!r}: expected strictly increasing {name.rsplit('.', 1)[-1]}")


@dataclass(frozen=True)
class BrakeSchedule:
    """The motor's braking of the cart alone after the release, along the rails: from ``position_m[i]`` to
    ``position_m[i + 1]`` the motor brakes with ``brake_force_N[i]`` (held, not interpolated: a plan's braking is
    constant over each of its intervals), the last value to the stop, the first before its position.

    Attributes
    ----------
    position_m : numpy.ndarray
        Strictly increasing distances along the rails ``x_m`` [m], >= 0.
    brake_force_N : numpy.ndarray
        Braking force opposing the motion from each position on [N], >= 0.
    """

    position_m: np.ndarray
    brake_force_N: np.ndarray

    def __post_init__(self) -> None:
        position = np.asarray(self.position_m, dtype=float).ravel()
        force = np.asarray(self.brake_force_N, dtype=float).ravel()
        if position.size < 1 or position.size != force.size:
            raise ProfileError(f"profile braking: {position.size} positions and {force.size} brake forces: expected "
                               "one force per position, at least one")
        _checked_axis("braking.position_m", position, increasing=True, nonnegative=True, unit="m")
        _checked_axis("braking.brake_force_N", force, increasing=False, nonnegative=True, unit="N")
        object.__setattr__(self, "position_m", position)
        object.__setattr__(self, "brake_force_N", force)

    def __call__(self, x: float | np.ndarray) -> np.ndarray:
        """The brake force [N] at positions ``x`` [m] (held from each position to the next)."""
        k = np.searchsorted(self.position_m, np.asarray(x, dtype=float), side="right") - 1
        return self.brake_force_N[np.clip(k, 0, self.position_m.size - 1)]

    def to_dict(self) -> dict[str, list[float]]:
        """The ``braking`` object of ``catapult-profile/1``."""
        return {"position_m": [float(x) for x in self.position_m],
                "brake_force_N": [float(b) for b in self.brake_force_N]}

    @classmethod
    def from_dict(cls, data: object, *, source: str = "profile") -> BrakeSchedule:
        """Validate and build from the ``braking`` object of ``catapult-profile/1``.

        Parameters
        ----------
        data : object
            The parsed JSON value of ``braking``.
        source : str
            Where it came from, for messages.
        """
        keys = {"position_m", "brake_force_N"}
        if not isinstance(data, dict) or set(data) != keys:
            got = sorted(data) if isinstance(data, dict) else _json_kind(data)
            raise ProfileError(f"{source}: braking = {got}: expected an object with exactly the lists "
                               f"{sorted(keys)}")
        for key in sorted(keys):
            _numbers(data[key], f"braking.{key}", source)
        try:
            return cls(np.asarray(data["position_m"], dtype=float), np.asarray(data["brake_force_N"], dtype=float))
        except ProfileError as exc:
            raise ProfileError(f"{source}: {str(exc).removeprefix('profile ')}") from None


def _numbers(value: object, name: str, source: str) -> None:
    """Refuse anything but a JSON list of numbers."""
    if not isinstance(value, Sequence) or isinstance(value, str):
        raise ProfileError(f"{source}: {name} = {json.dumps(value)}: expected a list of numbers")
    for i, item in enumerate(value):
        if isinstance(item, bool) or not isinstance(item, int | float):
            raise ProfileError(f"{source}: {name}[{i}] = {json.dumps(item)}: expected a number, not {_json_kind(item)}")


@dataclass(frozen=True)
class ProfileTable:
    """A piecewise-linear profile, held constant beyond its first and last knots.

    Attributes
    ----------
    axis : Axis
        Time [s] from the start of the launch, or distance along the rails ``x_m`` [m].
    quantity : Quantity
        Motor thrust [N] or the commanded along-track acceleration of the cart [m/s^2].
    knots : numpy.ndarray
        Strictly increasing abscissae [s or m].
    values : numpy.ndarray
        Values at the knots [N or m/s^2].
    uav_thrust_N : float or None
        The UAV's own constant thrust [N], when the profile fixes it.
    meta : dict
        Free-form provenance.
    braking : BrakeSchedule or None
        The cart's braking after the release, when the profile plans it (otherwise the configuration's constant
        ``launch.brake_force_N``).
    """

    axis: Axis
    quantity: Quantity
    knots: np.ndarray
    values: np.ndarray
    uav_thrust_N: float | None = None
    meta: dict[str, Any] = field(default_factory=dict)
    braking: BrakeSchedule | None = None

    def __post_init__(self) -> None:
        knots = np.asarray(self.knots, dtype=float).ravel()
        values = np.asarray(self.values, dtype=float).ravel()
        object.__setattr__(self, "axis", _enum(Axis, self.axis, "axis"))
        object.__setattr__(self, "quantity", _enum(Quantity, self.quantity, "quantity"))
        if knots.size < 1:
            raise ProfileError("profile knots = []: expected at least one knot")
        if knots.size != values.size:
            raise ProfileError(f"profile values has {values.size} entries: expected one per knot ({knots.size})")
        _checked_axis("knots", knots, increasing=False, nonnegative=False, unit="")
        _checked_axis("values", values, increasing=False, nonnegative=False, unit="")
        if knots[0] < 0:
            unit = "s" if self.axis is Axis.TIME else "m"
            where = "time" if self.axis is Axis.TIME else "position along the rails"
            raise ProfileError(f"profile knots[0] = {float(knots[0]):g} {unit}: expected a {where} >= 0 (the launch "
                               f"starts at 0 {unit})")
        _checked_axis("knots", knots, increasing=True, nonnegative=False, unit="")
        if self.uav_thrust_N is not None and not math.isfinite(float(self.uav_thrust_N)):
            raise ProfileError(f"profile uav_thrust_N = {self.uav_thrust_N!r}: expected a finite number")
        object.__setattr__(self, "knots", knots)
        object.__setattr__(self, "values", values)

    def __call__(self, s: float | np.ndarray) -> np.ndarray:
        """Value at abscissa ``s`` (linear interpolation, constant extrapolation)."""
        return np.interp(s, self.knots, self.values)

    def to_dict(self) -> dict[str, Any]:
        """The ``catapult-profile/1`` object."""
        out: dict[str, Any] = {"format": FORMAT, "quantity": self.quantity.value, "axis": self.axis.value,
                               "knots": [float(k) for k in self.knots], "values": [float(v) for v in self.values]}
        if self.uav_thrust_N is not None:
            out["uav_thrust_N"] = float(self.uav_thrust_N)
        if self.braking is not None:
            out["braking"] = self.braking.to_dict()
        if self.meta:
            out["meta"] = self.meta
        return out

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the profile as JSON, atomically.

        Parameters
        ----------
        path : str or path-like
            The JSON file to write.
        """
        path = Path(path)
        write_text_atomic(path, json.dumps(self.to_dict(), indent=1) + "\n")
        return path

    @classmethod
    def from_dict(cls, data: dict[str, Any], *, source: str = "profile") -> ProfileTable:
        """Validate and build a table from a ``catapult-profile/1`` object.

        Parameters
        ----------
        data : dict
            A ``catapult-profile/1`` object.
        source : str
            Where it came from, for messages.
        """
        if not isinstance(data, dict):
            raise ProfileError(f"{source}: expected a JSON object, got {type(data).__name__}")
        if data.get("format") != FORMAT:
            raise ProfileError(f"{source}: format = {data.get('format')!r}: expected {FORMAT!r}")
        allowed = {"format", "quantity", "axis", "knots", "values", "uav_thrust_N", "meta", "braking"}
        unknown = sorted(set(data) - allowed)
        if unknown:
            raise ProfileError(f"{source}: unknown key(s) {unknown}: expected only {sorted(allowed)}")
        for key in ("quantity", "axis", "knots", "values"):
            if key not in data:
                raise ProfileError(f"{source}: missing key {key!r}")
        for key in ("knots", "values"):
            _numbers(data[key], key, source)
        thrust = data.get("uav_thrust_N")
        if thrust is not None and (isinstance(thrust, bool) or not isinstance(thrust, int | float)):
            raise ProfileError(f"{source}: uav_thrust_N = {json.dumps(thrust)}: expected a number, not "
                               f"{_json_kind(thrust)}")
        braking = None if data.get("braking") is None else BrakeSchedule.from_dict(data["braking"], source=source)
        try:
            return cls(data["axis"], data["quantity"], np.asarray(data["knots"], dtype=float),
                       np.asarray(data["values"], dtype=float), data.get("uav_thrust_N"), data.get("meta", {}),
                       braking)
        except (TypeError, ValueError) as exc:
            if isinstance(exc, ProfileError):
                raise ProfileError(f"{source}: {str(exc).removeprefix('profile ')}") from None
            raise ProfileError(f"{source}: {exc}: expected lists of numbers") from None


def _json_kind(value: object) -> str:
    """What a JSON value is, in JSON's words."""
    if isinstance(value, str):
        return "a string"
    if isinstance(value, bool):
        return "true/false"
    if value is None:
        return "null"
    return "a list" if isinstance(value, list) else "an object" if isinstance(value, dict) else type(value).__name__


def _enum(kind: type[Enum], value: object, name: str) -> Any:
    return coerce(kind, value, field=f"profile {name}", error=ProfileError)


def load_profile(path: str | os.PathLike[str]) -> ProfileTable:
    """Read a ``catapult-profile/1`` JSON file (errors name the file and the field; a key given twice is refused).

    Parameters
    ----------
    path : str or path-like
        The JSON file.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise ProfileError(f"profile file {path} does not exist") from None
    except OSError as exc:
        raise ProfileError(f"profile file {path}: cannot read it ({exc.strerror or exc})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ProfileError(f"profile file {path}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start}): "
                           f"expected a {FORMAT} JSON file") from None
    try:
        data = json.loads(text, object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as exc:
        raise ProfileError(f"profile file {path}: not valid JSON ({exc})") from None
    except _DuplicateKey as exc:
        raise ProfileError(f"profile file {path}: the key {exc.key!r} is given twice: expected each key once (JSON "
                           "readers disagree on which of the two counts)") from None
    return ProfileTable.from_dict(data, source=f"profile file {path}")


class _DuplicateKey(Exception):
    def __init__(self, key: str) -> None:
        super().__init__(key)
        self.key = key


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """A JSON object as a dict, refusing a key given twice (``json.loads`` alone keeps the last one)."""
    data: dict[str, Any] = {}
    for key, value in pairs:
        if key in data:
            raise _DuplicateKey(key)
        data[key] = value
    return data
