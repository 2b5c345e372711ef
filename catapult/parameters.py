"""Validated, named parameters of the catapult, read from and written to TOML.

One frozen dataclass per group; every field carries ``metadata`` with its ``unit``, a one-line ``doc``, its
allowed range (``min``, ``max``, ``min_inclusive``, ``max_inclusive``; ``None`` for no bound) and its
``source`` (the paper, the reference data and book, or an assumption and why). The defaults describe a
laboratory prototype consistent with the paper (sections 2 and 8): 16 YBCO discs of 21 mm x 8 mm in four
containers over two NdFeB rails, a linear motor, a small UAV released at take-off speed.

Parameter vector ``p``
----------------------
The CasADi functions (``cart_ode(x, u, p)``, ``uav_ode(x, u, p)``, ...) take the numeric fields of the
*model* groups :data:`MODEL_GROUPS` = environment, track, cart, levitation, uav, flattened in that group
order and in dataclass field order within each group; :data:`P_NAMES` lists them as ``"group.field"``,
:func:`model_vector` builds ``p`` and :func:`p_index` finds a name. The motor and launch groups describe the
actuator limits and the launch procedure; they are not in ``p``.

TOML
----
One table per group, keys as the field names, SI units (``catapult/data/default.toml`` is the template
written by :func:`save_config` for the defaults). Missing keys take the defaults. An unknown group or key,
a value that is not a number (or, for ``launch.release``, not one of :class:`ReleaseMode`), a non-finite
value or a value out of range raises :class:`ConfigError` naming the field, the value and the allowed range.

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
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import tomli_w

from catapult._atomic import write_text_atomic
from catapult.mass_properties import MassProperties, check_mass_properties, inertia_from_vector

__all__ = [
    "MODEL_GROUPS",
    "P_NAMES",
    "UAV",
    "Cart",
    "CatapultConfig",
    "ConfigError",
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
    "describe",
    "load_config",
    "model_vector",
    "p_index",
    "save_config",
    "with_values",
]


class ConfigError(ValueError):
    """An invalid or unreadable configuration; ``field`` names the offending ``group.key`` when known."""

    def __init__(self, message: str, *, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


class ReleaseMode(enum.StrEnum):
    """When the cart releases the UAV (``launch.release``).

    Attributes
    ----------
    END_OF_POWERED
        At the end of the powered section of the track (``track.powered_length_m``).
    SPEED
        When the cart reaches ``launch.release_speed_mps``.
    HOOK_FORCE
        When the longitudinal hook force falls to ``launch.release_hook_force_N`` (the UAV no longer
        needs pushing).
    """

    END_OF_POWERED = "end_of_powered"
    SPEED = "speed"
    HOOK_FORCE = "hook_force"


# -- field declaration --------------------------------------------------------------------------------------


def _meta(
    *,
    unit: str,
    doc: str,
    source: str,
    min: float | None = None,
    max: float | None = None,
    min_inclusive: bool = True,
    max_inclusive: bool = True,
) -> dict[str, Any]:
    """The ``metadata`` of a parameter field: unit, one-line doc, allowed range and source."""
    return {
        "unit": unit,
        "doc": doc,
        "min": min,
        "max": max,
        "min_inclusive": min_inclusive,
        "max_inclusive": max_inclusive,
        "source": source,
    }


def _parse_bound(text: str) -> float:
    text = text.strip()
    sign = -1.0 if text.startswith("-") else 1.0
    body = text.lstrip("+-")
    if body.startswith("pi"):
        divisor = body[2:].lstrip("/") or "1"
        return sign * math.pi / float(divisor)
    return sign * float(body)


def _param(default: float | int, unit: str, interval: str, doc: str, source: str) -> Any:
    """A numeric dataclass field with its ``metadata`` (see :func:`_meta`).

    ``interval`` is the allowed range in interval notation, ``"(0, 1000]"`` (bounds may be ``pi/2``, ``-pi/2``).
    """
    left, right = interval[0], interval[-1]
    if left not in "[(" or right not in "])":
        raise ValueError(f"bad interval {interval!r}")
    lo, hi = (_parse_bound(b) for b in interval[1:-1].split(","))
    meta = _meta(
        unit=unit, doc=doc, source=source, min=lo, max=hi, min_inclusive=left == "[", max_inclusive=right == "]"
    )
    return field(default=default, metadata=meta)


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else f"{x:.6g}"


def _range_text(meta: Mapping[str, Any]) -> str:
    """``"> 0 kg"``, ``"in (0, 1000] kg"``, ... for an error message."""
    lo, hi = meta["min"], meta["max"]
    unit = "" if meta["unit"] in ("-", "") else " " + meta["unit"]
    if lo is not None and hi is not None:
        left = "[" if meta["min_inclusive"] else "("
        right = "]" if meta["max_inclusive"] else ")"
        return f"in {left}{_num(lo)}, {_num(hi)}{right}{unit}"
    if lo is not None:
        return f"{'>=' if meta['min_inclusive'] else '>'} {_num(lo)}{unit}"
    if hi is not None:
        return f"{'<=' if meta['max_inclusive'] else '<'} {_num(hi)}{unit}"
    return f"finite{unit}"


def _checked(name: str, default: Any, meta: Mapping[str, Any], value: Any) -> Any:
    """Validate and normalise one value (``name`` is ``group.key``); raise :class:`ConfigError`."""
    if isinstance(default, ReleaseMode):
        try:
            return ReleaseMode(value)
        except ValueError:
            allowed = ", ".join(repr(m.value) for m in ReleaseMode)
            raise ConfigError(f"{name} = {value!r}: expected one of {allowed}", field=name) from None
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigError(f"{name} = {value!r}: expected a number", field=name)
    if isinstance(default, int):
        if not isinstance(value, numbers.Integral):
            raise ConfigError(f"{name} = {value!r}: expected an integer", field=name)
        number: float | int = int(value)
    else:
        number = float(value)
        if not math.isfinite(number):
            raise ConfigError(f"{name} = {number!r}: expected a finite number", field=name)
    lo, hi = meta["min"], meta["max"]
    ok = True
    if lo is not None:
        ok = number >= lo if meta["min_inclusive"] else number > lo
    if ok and hi is not None:
        ok = number <= hi if meta["max_inclusive"] else number < hi
    if not ok:
        raise ConfigError(f"{name} = {number!r}: expected a value {_range_text(meta)}", field=name)
    return number


class _Group:
    """Validation shared by the parameter groups (range and type of every field, in ``__post_init__``)."""

    GROUP: ClassVar[str] = ""

    def __post_init__(self) -> None:
        for f in fields(self):  # type: ignore[arg-type]
            value = _checked(f"{self.GROUP}.{f.name}", f.default, f.metadata, getattr(self, f.name))
            object.__setattr__(self, f.name, value)


_ASSUMED_PROTOTYPE = "assumed: laboratory prototype (paper section 2, Fig. 2 gives no dimensions)"


# -- groups ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Environment(_Group):
    """Environment of the launch (paper section 3: no wind).

    Attributes
    ----------
    gravity_mps2 : float
        Gravitational acceleration along +z_f [m/s^2].
    air_density_kgpm3 : float
        Air density [kg/m^3].
    """

    GROUP: ClassVar[str] = "environment"

    gravity_mps2: float = _param(
        9.80665, "m/s^2", "(0, 30]", "Gravitational acceleration, along +z_f (section 4)",
        "standard gravity (3rd CGPM 1901, ISO 80000-3)",
    )
    air_density_kgpm3: float = _param(
        1.225, "kg/m^3", "[0, 2]", "Air density (still air, section 3)",
        "ISA sea level (ISO 2533)",
    )


@dataclass(frozen=True)
class Track(_Group):
    """The catapult base and its two magnetic rails (paper sections 2 and 4).

    Attributes
    ----------
    base_inclination_rad : float
        Inclination theta_m/f of the base relative to the horizontal [rad].
    base_bank_rad : float
        Bank phi_m/f of the base [rad].
    rail_half_spacing_m : float
        Rail centre lines at y_m = +-value [m]; the rail top surface is the plane z_m = 0.
    powered_length_m : float
        Length of the powered section, from x_m = 0 [m].
    braking_length_m : float
        Length of the braking section after the powered one [m].
    """

    GROUP: ClassVar[str] = "track"

    base_inclination_rad: float = _param(
        0.0, "rad", "(-pi/2, pi/2)",
        "Inclination theta_m/f of the catapult base relative to the horizontal (section 4)",
        "paper section 4 (deliberate inclination); level base assumed by default",
    )
    base_bank_rad: float = _param(
        0.0, "rad", "(-pi/2, pi/2)", "Bank phi_m/f of the catapult base from ground imbalance (section 4)",
        "paper section 4; level ground assumed by default",
    )
    rail_half_spacing_m: float = _param(
        0.10, "m", "(0, 1]", "Rail centre lines at y_m = +-value; rail top surface is the plane z_m = 0",
        _ASSUMED_PROTOTYPE + "; containers sit over the rails",
    )
    powered_length_m: float = _param(
        8.0, "m", "(0, 1000]", "Length of the powered (linear-motor) section from x_m = 0",
        "assumed: 14.7 m/s^2 over 8 m gives a 15.3 m/s release (sqrt(2 a L); simulated 15.34 m/s)",
    )
    braking_length_m: float = _param(
        4.0, "m", "(0, 1000]", "Length of the braking section after the powered section",
        "assumed: 250 N on the 4 kg cart stops it from 17.7 m/s in 2.5 m",
    )


@dataclass(frozen=True)
class Cart(_Group):
    """The levitating cart without the UAV, in frame s with the pole at its own centre of mass (section 4).

    Attributes
    ----------
    mass_kg : float
        Mass of the cart [kg].
    inertia_xx_kgm2, inertia_yy_kgm2, inertia_zz_kgm2 : float
        Central moments of inertia I_x, I_y, I_z in frame s [kg m^2].
    inertia_xy_kgm2, inertia_xz_kgm2, inertia_yz_kgm2 : float
        Central products of inertia I_xy, I_xz, I_yz, sign convention of (6.4) [kg m^2].
    container_x_m : float
        Containers at x_s = +-value [m].
    container_y_m : float
        Containers at y_s = +-value [m].
    container_z_m : float
        z_s of the containers' undersides, where the gap is measured [m] (z_s down).
    motor_x_m : float
        x_s of the linear-motor line of action [m].
    motor_z_m : float
        z_s of the linear-motor line of action [m].
    drag_area_m2 : float
        Drag area C_D A of the cart [m^2].
    deck_z_m : float
        z_s of the top deck [m] (z_s down; the UAV rides above it).
    deck_half_length_m, deck_half_width_m : float
        The deck is the rectangle ``|x_s| <= deck_half_length_m``, ``|y_s| <= deck_half_width_m`` [m].
    """

    GROUP: ClassVar[str] = "cart"

    mass_kg: float = _param(
        4.0, "kg", "(0, 1000]", "Mass of the cart: frame, 4 containers, 16 YBCO discs, liquid nitrogen (section 2)",
        "assumed: duralumin frame and four insulated containers (the paper gives no mass)",
    )
    inertia_xx_kgm2: float = _param(
        0.025, "kg m^2", "(0, 100]", "Central moment of inertia I_x in frame s",
        "assumed: uniform 4 kg box 0.6 x 0.25 x 0.08 m, m(b^2+c^2)/12 = 0.023 rounded up",
    )
    inertia_yy_kgm2: float = _param(
        0.125, "kg m^2", "(0, 100]", "Central moment of inertia I_y in frame s",
        "assumed: uniform 4 kg box 0.6 x 0.25 x 0.08 m, m(a^2+c^2)/12 = 0.122 rounded up",
    )
    inertia_zz_kgm2: float = _param(
        0.145, "kg m^2", "(0, 100]", "Central moment of inertia I_z in frame s",
        "assumed: uniform 4 kg box 0.6 x 0.25 x 0.08 m, m(a^2+b^2)/12 = 0.141 rounded up",
    )
    inertia_xy_kgm2: float = _param(
        0.0, "kg m^2", "[-100, 100]", "Central product of inertia I_xy (sign of (6.4))",
        "assumed: cart symmetric about its x_s z_s and y_s z_s planes (section 3)",
    )
    inertia_xz_kgm2: float = _param(
        0.0, "kg m^2", "[-100, 100]", "Central product of inertia I_xz (sign of (6.4))",
        "assumed: cart symmetric about its x_s z_s and y_s z_s planes (section 3)",
    )
    inertia_yz_kgm2: float = _param(
        0.0, "kg m^2", "[-100, 100]", "Central product of inertia I_yz (sign of (6.4))",
        "assumed: cart symmetric about its x_s z_s and y_s z_s planes (section 3)",
    )
    container_x_m: float = _param(
        0.25, "m", "(0, 1]", "Containers at x_s = +-value (front and rear pairs)",
        _ASSUMED_PROTOTYPE + "; spread along a 0.6 m frame so the pitch stiffness holds the thrust moment",
    )
    container_y_m: float = _param(
        0.10, "m", "(0, 1]", "Containers at y_s = +-value (over the rails)",
        _ASSUMED_PROTOTYPE + "; equal to track.rail_half_spacing_m",
    )
    container_z_m: float = _param(
        0.03, "m", "[-1, 1]",
        "z_s of the containers' undersides, where the gap is measured (z_s down: below the centre of mass)",
        _ASSUMED_PROTOTYPE,
    )
    motor_x_m: float = _param(
        0.0, "m", "[-1, 1]", "x_s of the point where the linear-motor thrust acts",
        _ASSUMED_PROTOTYPE,
    )
    motor_z_m: float = _param(
        0.02, "m", "[-1, 1]",
        "z_s of the linear-motor line of action (below the centre of mass, so thrust pitches the cart)",
        _ASSUMED_PROTOTYPE + "; the motor sits between the rails, below the frame",
    )
    drag_area_m2: float = _param(
        0.02, "m^2", "[0, 10]", "Drag area C_D * A of the cart (Q_A^S, section 7)",
        "assumed: frontal area 0.25 x 0.08 m of a bluff box, C_D ~ 1",
    )
    deck_z_m: float = _param(
        -0.04, "m", "[-1, 1]", "z_s of the cart's top deck, the rectangle the UAV must clear (z_s down)",
        "assumed: top face of the uniform 0.6 x 0.25 x 0.08 m box of the inertia sources",
    )
    deck_half_length_m: float = _param(
        0.30, "m", "(0, 5]", "The deck spans x_s = +-value",
        "assumed: top face of the uniform 0.6 x 0.25 x 0.08 m box of the inertia sources",
    )
    deck_half_width_m: float = _param(
        0.125, "m", "(0, 5]", "The deck spans y_s = +-value",
        "assumed: top face of the uniform 0.6 x 0.25 x 0.08 m box of the inertia sources",
    )


_LEV_SOURCE_FIT = (
    "fit of catapult/data/levitation_force_vs_gap.csv (Wang & Wang 2017, Table 6.1) by "
    "catapult.levitation_fit.fit_zfc, rounded to 10 significant digits"
)


@dataclass(frozen=True)
class Levitation(_Group):
    """Levitation law of one container (model and formulas in :mod:`derivation.levitation`).

    ``A_c = discs_per_container (disc_diameter_m / reference_disc_diameter_m)^2 (disc_thickness_m /
    reference_disc_thickness_m) field_factor reference_force_N`` [N];
    both forces derive from the potential of one container (gap ``h >= 0``, offset ``dy``)
    ``U = A_c lam exp(-h / lam) - 2 lam A_c exp(-(h + h_fc) / (2 lam)) exp(-lateral_coefficient dy^2 / (8 lam^2))``:
    ``F_z = -dU/dh`` (``A_c [exp(-h / lam) - exp(-(h + h_fc) / (2 lam))]`` on the centre line) and
    ``F_y = -dU/d(dy)``; below the rail top (``h < 0``) the law continues quadratically.

    Attributes
    ----------
    reference_force_N : float
        A, zero-gap force of the ZFC fit of one reference disc [N].
    decay_length_m : float
        lam, decay length of the ZFC fit [m].
    reference_disc_diameter_m : float
        Diameter of the reference disc of the data [m].
    reference_disc_thickness_m : float
        Thickness of the reference disc of the data [m].
    discs_per_container : int
        YBCO discs in each container [-].
    disc_diameter_m : float
        Diameter of one YBCO disc of the cart [m].
    disc_thickness_m : float
        Thickness of one YBCO disc of the cart [m].
    field_factor : float
        Guideway-field factor of the prototype rails relative to the reference guideway [-].
    field_cooling_height_m : float
        h_fc, gap at which the discs were cooled [m].
    lateral_coefficient : float
        c_lat, lateral guidance coefficient [-].
    vertical_damping_Nspm : float
        c_z, vertical damping of one container [N s/m].
    lateral_damping_Nspm : float
        c_y, lateral damping of one container [N s/m].
    """

    GROUP: ClassVar[str] = "levitation"

    reference_force_N: float = _param(
        131.7082479, "N", "(0, 1e4]", "A of the ZFC fit F = A exp(-h/lam) of one reference disc",
        _LEV_SOURCE_FIT,
    )
    decay_length_m: float = _param(
        0.01502763267, "m", "(0, 1]", "lam of the ZFC fit F = A exp(-h/lam) of one reference disc",
        _LEV_SOURCE_FIT,
    )
    reference_disc_diameter_m: float = _param(
        0.030, "m", "(0, 1]", "Diameter of the reference disc of the ZFC data",
        "data: levitation_force_vs_gap.csv header (30 mm x 17 mm sample)",
    )
    reference_disc_thickness_m: float = _param(
        0.017, "m", "(0, 1]", "Thickness of the reference disc of the ZFC data",
        "data: levitation_force_vs_gap.csv header (30 mm x 17 mm sample)",
    )
    discs_per_container: int = _param(
        4, "-", "[1, 100]", "YBCO discs in each of the four containers",
        "paper section 2 (four containers of four discs)",
    )
    disc_diameter_m: float = _param(
        0.021, "m", "(0, 1]", "Diameter of one YBCO disc of the cart",
        "paper section 2 (21 mm)",
    )
    disc_thickness_m: float = _param(
        0.008, "m", "(0, 1]", "Thickness of one YBCO disc of the cart",
        "paper section 2 (8 mm)",
    )
    field_factor: float = _param(
        0.6, "-", "(0, 10]", "Guideway-field factor of the prototype rails relative to the book's 1.2 T guideway",
        (
            "assumed: weaker prototype rails; keeps the scaled zero-gap force of one disc (18.2 N) below the "
            "ideal-expulsion bound B^2/(2 mu0) x area = 34 N at 0.5 T (data README)"
        ),
    )
    field_cooling_height_m: float = _param(
        0.025, "m", "(0, 1]", "Gap h_fc at which the discs were field-cooled (zero force there)",
        "assumed: cooled on 25 mm spacers, above the static gap, so the loaded cart sits at ~10 mm",
    )
    lateral_coefficient: float = _param(
        0.52, "-", "[0, 100]", "Lateral guidance coefficient c_lat of the pinned image",
        (
            "calibrated: F_y/F_z = 0.13 at a 5 mm offset and the static gap, within the 0.12-0.15 of "
            "field-cooled samples (data README); lateral stiffness 0.39 kN/m per container there"
        ),
    )
    vertical_damping_Nspm: float = _param(
        10.0, "N s/m", "[0, 1e4]", "Vertical damping c_z of one container (opposes the gap rate)",
        "assumed: ~10 % of critical for one container (stiffness 1.7 kN/m, 1.5 kg share)",
    )
    lateral_damping_Nspm: float = _param(
        5.0, "N s/m", "[0, 1e4]", "Lateral damping c_y of one container (opposes the lateral offset rate)",
        "assumed: ~10 % of critical laterally (stiffness 0.39 kN/m, 1.5 kg share)",
    )


_UAV_SOURCE = "assumed: generic 2 kg fixed-wing UAV, 1.6 m span (the paper's micro Bell 540 is unidentified)"


@dataclass(frozen=True)
class UAV(_Group):
    """The UAV carried by the cart until release (paper sections 7 and 8).

    The paper's "UAV class micro Bell 540" (section 8) could not be identified, so the defaults describe a
    generic small fixed-wing UAV (2 kg, 1.6 m span, 0.35 m^2 wing). Its axes c (section 4) have their
    origin at the hook and are pitched nose-up by ``mount_pitch_rad`` relative to s: ``R_c/s`` is (5.5)
    with theta = ``mount_pitch_rad`` and phi = psi = 0. Aerodynamics: ``C_L = cl0 + cl_alpha alpha``,
    ``C_D = cd0 + k C_L^2``, ``C_m = cm0 + cm_alpha alpha + cm_q q c / (2 V)``, with the airspeed smoothed
    as ``sqrt(V^2 + v_reg^2)``.

    Attributes
    ----------
    mass_kg : float
        Mass of the UAV [kg].
    inertia_xx_kgm2, inertia_yy_kgm2, inertia_zz_kgm2 : float
        Moments of inertia about its own centre of mass, in its body axes c [kg m^2].
    inertia_xz_kgm2 : float
        Product of inertia I_xz (sign of (6.4)) in axes c [kg m^2]; I_xy = I_yz = 0 (symmetric UAV).
    cg_x_m, cg_y_m, cg_z_m : float
        Centre of mass of the UAV in frame s, from the cart's centre of mass [m] (z_s down).
    hook_x_m, hook_y_m, hook_z_m : float
        Attachment point (origin of frame c) in frame s, from the cart's centre of mass [m].
    mount_pitch_rad : float
        Pitch of axes c relative to s, positive nose up [rad].
    wing_area_m2 : float
        Reference wing area S [m^2].
    mean_chord_m : float
        Mean aerodynamic chord c [m].
    cl0 : float
        Lift coefficient at zero angle of attack [-].
    cl_alpha_per_rad : float
        Lift-curve slope [1/rad].
    cd0 : float
        Zero-lift drag coefficient [-].
    induced_drag_factor : float
        k of C_D = cd0 + k C_L^2 [-].
    cm0 : float
        Pitching-moment coefficient at zero angle of attack [-].
    cm_alpha_per_rad : float
        Pitching-moment slope [1/rad].
    cm_q_per_rad : float
        Pitch-damping derivative with respect to q c / (2 V) [1/rad].
    airspeed_regularisation_mps : float
        v_reg of the smoothed airspeed sqrt(V^2 + v_reg^2) [m/s].
    max_thrust_N : float
        Largest propeller thrust [N].
    max_hook_force_N : float
        Largest force the hook may carry [N].
    max_longitudinal_accel_g : float
        Largest longitudinal acceleration the airframe tolerates [g, standard gravity].
    underside_z_m : float
        z_c of the UAV's keel line below its centre of mass [m] (axes c, z down).
    underside_front_x_m, underside_rear_x_m : float
        x_c of the keel line's front and rear ends from the centre of mass [m]: the UAV's underside, the
        outline that must clear the cart's deck after the release (:mod:`catapult.simulate.separation`).
    cl_delta_e_per_rad, cm_delta_e_per_rad : float
        Elevator lift and pitching-moment derivatives [1/rad] (the control load ``Q_delta^B`` of (7.3)).
    max_elevator_rad : float
        Elevator travel [rad].
    pitch_hold_attitude_rad : float
        Pitch to the horizon held after the release [rad].
    pitch_hold_kp : float
        Attitude gain of the pitch hold [-]: ``delta_e = d_max tanh((kp (theta_h - theta_ref) + kq q) / d_max)``
        (``catapult.uav_control``; zero gains: neutral controls).
    pitch_hold_kq_s : float
        Pitch-rate gain of the pitch hold [s].
    """

    GROUP: ClassVar[str] = "uav"

    mass_kg: float = _param(
        2.0, "kg", "(0, 1000]", "Mass of the UAV",
        _UAV_SOURCE,
    )
    inertia_xx_kgm2: float = _param(
        0.10, "kg m^2", "(0, 1000]", "Moment of inertia I_x about the UAV's centre of mass, axes c",
        _UAV_SOURCE,
    )
    inertia_yy_kgm2: float = _param(
        0.08, "kg m^2", "(0, 1000]", "Moment of inertia I_y about the UAV's centre of mass, axes c",
        _UAV_SOURCE,
    )
    inertia_zz_kgm2: float = _param(
        0.17, "kg m^2", "(0, 1000]", "Moment of inertia I_z about the UAV's centre of mass, axes c",
        _UAV_SOURCE,
    )
    inertia_xz_kgm2: float = _param(
        0.004, "kg m^2", "[-1000, 1000]",
        "Product of inertia I_xz (sign of (6.4)) about the UAV's centre of mass, axes c",
        _UAV_SOURCE,
    )
    cg_x_m: float = _param(
        0.0, "m", "[-5, 5]", "x_s of the UAV's centre of mass",
        _UAV_SOURCE,
    )
    cg_y_m: float = _param(
        0.0, "m", "[-5, 5]", "y_s of the UAV's centre of mass",
        _UAV_SOURCE,
    )
    cg_z_m: float = _param(
        -0.10, "m", "[-5, 5]", "z_s of the UAV's centre of mass (negative: above the cart, z_s down)",
        _UAV_SOURCE + "; carried on top of the cart",
    )
    hook_x_m: float = _param(
        0.0, "m", "[-5, 5]", "x_s of the attachment point (origin of c)",
        _UAV_SOURCE,
    )
    hook_y_m: float = _param(
        0.0, "m", "[-5, 5]", "y_s of the attachment point (origin of c)",
        _UAV_SOURCE,
    )
    hook_z_m: float = _param(
        -0.05, "m", "[-5, 5]",
        "z_s of the attachment point (origin of c; negative: above the cart's centre of mass)",
        _UAV_SOURCE + "; hook on the cart's top deck",
    )
    mount_pitch_rad: float = _param(
        0.0, "rad", "(-pi/2, pi/2)",
        "Pitch of axes c relative to s, positive nose up (R_c/s = (5.5) with theta = value)",
        "assumed: level mounting; at a 4 deg nose-up mount the wing lifts 1.7 times the UAV's weight at the "
        "15.3 m/s release, and the pair rises on its rails (largest gap 20 mm, still below the 25 mm cooling "
        "height: the flux pinning holds it, no lift-off)",
    )
    wing_area_m2: float = _param(
        0.35, "m^2", "(0, 100]", "Reference wing area S",
        _UAV_SOURCE,
    )
    mean_chord_m: float = _param(
        0.25, "m", "(0, 10]", "Mean aerodynamic chord",
        _UAV_SOURCE,
    )
    cl0: float = _param(
        0.25, "-", "[-2, 2]", "Lift coefficient at zero angle of attack",
        _UAV_SOURCE,
    )
    cl_alpha_per_rad: float = _param(
        4.8, "1/rad", "(0, 20]", "Lift-curve slope dC_L/dalpha",
        _UAV_SOURCE + "; finite-wing slope for aspect ratio ~7",
    )
    cd0: float = _param(
        0.035, "-", "[0, 2]", "Zero-lift drag coefficient",
        _UAV_SOURCE,
    )
    induced_drag_factor: float = _param(
        0.06, "-", "[0, 10]", "k of C_D = cd0 + k C_L^2",
        _UAV_SOURCE + "; 1/(pi e AR) with e = 0.75, AR = 7.3",
    )
    cm0: float = _param(
        0.02, "-", "[-2, 2]", "Pitching-moment coefficient at zero angle of attack",
        _UAV_SOURCE,
    )
    cm_alpha_per_rad: float = _param(
        -0.6, "1/rad", "[-20, 20]", "Pitching-moment slope dC_m/dalpha (negative: statically stable)",
        _UAV_SOURCE,
    )
    cm_q_per_rad: float = _param(
        -10.0, "1/rad", "[-100, 100]", "Pitch-damping derivative dC_m/d(q c / (2 V))",
        _UAV_SOURCE,
    )
    airspeed_regularisation_mps: float = _param(
        0.5, "m/s", "(0, 10]",
        "v_reg of the smoothed airspeed sqrt(V^2 + v_reg^2), keeps the aerodynamics smooth at rest",
        "assumed: numerical regularisation, well below the take-off speed",
    )
    max_thrust_N: float = _param(
        12.0, "N", "[0, 1e4]", "Largest propeller thrust",
        _UAV_SOURCE,
    )
    max_hook_force_N: float = _param(
        250.0, "N", "(0, 1e5]", "Largest force the hook may carry",
        _UAV_SOURCE,
    )
    max_longitudinal_accel_g: float = _param(
        4.0, "g", "(0, 100]", "Largest longitudinal acceleration the airframe tolerates, in standard gravities",
        _UAV_SOURCE,
    )
    underside_z_m: float = _param(
        0.03, "m", "[0, 5]",
        "z_c of the UAV's underside (its keel line, the outline that must clear the cart) below its centre of mass",
        _UAV_SOURCE + "; carried on a cradle 30 mm above the deck, so the keel clears the braking cart by "
        "~6 mm after the default release (the pitch hold rotates the nose up, the tail down; ~15 mm with "
        "neutral controls)",
    )
    underside_front_x_m: float = _param(
        0.25, "m", "[0, 5]", "x_c of the front end of the UAV's keel line, from its centre of mass",
        _UAV_SOURCE + "; fuselage pod (the tail boom sits above the keel line)",
    )
    underside_rear_x_m: float = _param(
        -0.30, "m", "[-5, 0]", "x_c of the rear end of the UAV's keel line, from its centre of mass",
        _UAV_SOURCE + "; fuselage pod (the tail boom sits above the keel line)",
    )
    cl_delta_e_per_rad: float = _param(
        0.35, "1/rad", "[-10, 10]", "Elevator lift derivative dC_L/d(delta_e) (delta_e > 0 trailing edge down)",
        _UAV_SOURCE + "; with cm_delta_e_per_rad it puts the elevator's lift 0.71 m behind the centre of mass "
        "(-c cm_de / cl_de), the tail arm of a 1.1 m fuselage",
    )
    cm_delta_e_per_rad: float = _param(
        -1.0, "1/rad", "[-20, 20]", "Elevator pitching-moment derivative dC_m/d(delta_e) (negative: nose down)",
        _UAV_SOURCE + "; tail volume ~0.5 with an elevator of ~30 % of the tail chord",
    )
    max_elevator_rad: float = _param(
        0.35, "rad", "(0, 1.5]", "Elevator travel: the pitch hold's command saturates smoothly at +-value",
        _UAV_SOURCE + "; +-20 deg",
    )
    pitch_hold_attitude_rad: float = _param(
        0.15, "rad", "(-pi/2, pi/2)", "Pitch attitude to the horizon the pitch hold flies after the release",
        "assumed: 8.6 deg nose up, a steady climb-out at the release speed with the launch thrust",
    )
    pitch_hold_kp: float = _param(
        0.75, "-", "[0, 100]", "Pitch-hold gain: elevator [rad] per rad of pitch above the attitude",
        "designed: catapult.uav_control.design_pitch_hold on the linearised uav_ode (level flight at the "
        "release speed): attitude loop at 1.5x the short-period frequency, damping 0.7",
    )
    pitch_hold_kq_s: float = _param(
        0.049, "s", "[0, 100]", "Pitch-hold gain: elevator [rad] per rad/s of pitch rate",
        "designed: catapult.uav_control.design_pitch_hold on the linearised uav_ode (level flight at the "
        "release speed): attitude loop at 1.5x the short-period frequency, damping 0.7",
    )


@dataclass(frozen=True)
class Motor(_Group):
    """Limits of the linear motor and the brake (actuator group, not in ``p``).

    Electrical power is modelled as ``P_el = F v + k F^2`` (mechanical power plus resistive loss).

    Attributes
    ----------
    max_force_N : float
        Largest thrust [N].
    max_power_W : float
        Largest electrical power [W].
    max_slew_Nps : float
        Largest rate of change of thrust [N/s].
    copper_loss_WpN2 : float
        k of the resistive loss k F^2 [W/N^2].
    max_brake_force_N : float
        Largest braking force [N].
    """

    GROUP: ClassVar[str] = "motor"

    max_force_N: float = _param(
        400.0, "N", "(0, 1e5]", "Largest thrust of the linear motor",
        "assumed: 3x the 118 N needed to accelerate cart and UAV at 2 g",
    )
    max_power_W: float = _param(
        6000.0, "W", "(0, 1e7]", "Largest electrical power of the motor drive",
        "assumed: 2.9x the 2.1 kW (F v) needed at the end of a 2 g, 8 m stroke",
    )
    max_slew_Nps: float = _param(
        4000.0, "N/s", "(0, 1e7]", "Largest rate of change of the thrust",
        "assumed: full thrust in 0.1 s",
    )
    copper_loss_WpN2: float = _param(
        0.01, "W/N^2", "[0, 10]", "k of the resistive loss in P_el = F v + k F^2",
        "assumed: about 140 W of loss at 118 N",
    )
    max_brake_force_N: float = _param(
        300.0, "N", "[0, 1e5]", "Largest braking force on the cart after release",
        "assumed: eddy-current brake of the braking section",
    )


@dataclass(frozen=True)
class Launch(_Group):
    """The launch procedure (paper section 8; procedure group, not in ``p``).

    Attributes
    ----------
    acceleration_mps2 : float
        Commanded constant horizontal acceleration of the cart [m/s^2].
    uav_thrust_N : float
        UAV propeller thrust during the launch [N].
    release : ReleaseMode
        When the UAV is released [-].
    release_speed_mps : float
        Release speed for ``release = "speed"`` [m/s].
    release_hook_force_N : float
        Hook-force threshold for ``release = "hook_force"`` [N].
    brake_force_N : float
        Braking force on the cart after release [N].
    """

    GROUP: ClassVar[str] = "launch"

    acceleration_mps2: float = _param(
        14.7, "m/s^2", "(0, 1000]", "Commanded constant horizontal acceleration of the cart",
        "paper section 8 (constant horizontal acceleration); value assumed, 1.5 g: 15.3 m/s after the 8 m "
        "powered section",
    )
    uav_thrust_N: float = _param(
        8.0, "N", "[0, 1e4]", "UAV propeller thrust during the launch",
        "assumed: two thirds of the UAV's maximum thrust",
    )
    release: ReleaseMode = field(
        default=ReleaseMode.END_OF_POWERED,
        metadata=_meta(
            unit="-",
            doc="When the UAV is released: end_of_powered, speed or hook_force",
            source="assumed: release at the end of the powered section (paper section 8 does not say)",
        ),
    )
    release_speed_mps: float = _param(
        15.0, "m/s", "(0, 1000]", 'Release speed, used when release = "speed", and the optimiser\'s target',
        "assumed: 15 m/s. At the mounted angle of attack (level mount) the wing then carries only ~78 % of "
        "the UAV's weight: with neutral controls the UAV sinks ~17 mm before its nose-up moment (cm0 > 0) "
        "makes it climb, with the pitch hold ~4 mm before it climbs 1.4 m in the first second; released at "
        "12 m/s with neutral controls it falls onto the cart coasting beneath it and reaches the ground "
        "within 0.4 s",
    )
    release_hook_force_N: float = _param(
        0.0, "N", "[-1e5, 1e5]", 'Longitudinal hook-force threshold, used when release = "hook_force"',
        "assumed: release once the cart no longer pushes the UAV",
    )
    brake_force_N: float = _param(
        250.0, "N", "[0, 1e5]", "Braking force on the cart after release",
        "assumed: stops the cart within the braking section",
    )


_GROUP_TYPES: dict[str, type[_Group]] = {
    "environment": Environment,
    "track": Track,
    "cart": Cart,
    "levitation": Levitation,
    "uav": UAV,
    "motor": Motor,
    "launch": Launch,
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
    """

    environment: Environment = field(default_factory=Environment)
    track: Track = field(default_factory=Track)
    cart: Cart = field(default_factory=Cart)
    levitation: Levitation = field(default_factory=Levitation)
    uav: UAV = field(default_factory=UAV)
    motor: Motor = field(default_factory=Motor)
    launch: Launch = field(default_factory=Launch)

    def __post_init__(self) -> None:
        for name, kind in _GROUP_TYPES.items():
            if not isinstance(getattr(self, name), kind):
                raise ConfigError(f"{name}: expected a {kind.__name__}, got {type(getattr(self, name)).__name__}")
        _cross_check(self)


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
    # The UAV's keel line must start above the deck (axes c pitched by the mount angle about y_s).
    c, s_ = math.cos(uav.mount_pitch_rad), math.sin(uav.mount_pitch_rad)
    for end in (uav.underside_front_x_m, uav.underside_rear_x_m):
        z_s = uav.cg_z_m - s_ * end + c * uav.underside_z_m
        if z_s >= cart.deck_z_m:
            raise ConfigError(
                f"uav.underside_z_m = {uav.underside_z_m!r}: the UAV's keel line (x_c = {end!r} m) would sit at "
                f"z_s = {z_s:.6g} m, expected a value < cart.deck_z_m = {cart.deck_z_m!r} m (above the deck, "
                "z_s down)", field="uav.underside_z_m")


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
MODEL_GROUPS: tuple[str, ...] = ("environment", "track", "cart", "levitation", "uav")


def _numeric_fields(kind: type[_Group]) -> list[str]:
    return [f.name for f in fields(kind) if not isinstance(f.default, enum.Enum)]  # type: ignore[arg-type]


#: Names ``"group.field"`` of the entries of ``p``, in order.
P_NAMES: tuple[str, ...] = tuple(
    f"{group}.{name}" for group in MODEL_GROUPS for name in _numeric_fields(_GROUP_TYPES[group])
)
_P_INDEX = {name: i for i, name in enumerate(P_NAMES)}


def model_vector(config: CatapultConfig) -> np.ndarray:
    """The parameter vector ``p`` (float, shape ``(len(P_NAMES),)``) in :data:`P_NAMES` order."""
    values = []
    for name in P_NAMES:
        group, key = name.split(".")
        values.append(float(getattr(getattr(config, group), key)))
    return np.array(values, dtype=float)


def p_index(name: str) -> int:
    """Index of ``name`` (``"group.field"``) in ``p``; ``KeyError`` naming close matches when unknown."""
    try:
        return _P_INDEX[name]
    except KeyError:
        close = difflib.get_close_matches(name, P_NAMES, n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise KeyError(f"{name!r} is not a model parameter{hint}") from None


# -- dictionaries and TOML ------------------------------------------------------------------------------------


def config_to_dict(config: CatapultConfig) -> dict[str, dict[str, float | int | str]]:
    """Nested plain dictionary ``{group: {key: value}}`` (enums as their string values)."""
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
    "# Written by catapult.parameters.save_config; ranges and sources: catapult.parameters.describe().\n"
)


def config_to_toml(config: CatapultConfig) -> str:
    """TOML text of ``config``: one table per group, each key followed by ``# [unit] doc``."""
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
    """Write ``config`` as TOML to ``path`` atomically; True when the file changed."""
    return write_text_atomic(path, config_to_toml(config))


def load_config(path: str | os.PathLike[str]) -> CatapultConfig:
    """Read and validate a TOML configuration; missing keys take the defaults.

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
    try:
        return config_from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}", field=exc.field) from None


def describe(config: CatapultConfig) -> str:
    """Plain-text table of every parameter: name, value, unit and source."""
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
