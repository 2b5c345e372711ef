"""The parameter schema of the catapult, as data: every group, field, unit, allowed range and source.

One :class:`Group` per table of the TOML configuration, each a tuple of :class:`Param` records (name,
default, unit, allowed range as ``gt``/``ge``/``lt``/``le`` bounds, one-line ``doc`` and ``source``: the
paper, the reference data and book, or an assumption and why). The defaults describe a laboratory prototype
consistent with the paper "Mathematical model of levitating cart of magnetic UAV catapult" (sections 2 and
8): 16 YBCO discs of 21 mm x 8 mm in four containers over two NdFeB rails, a linear motor, a small UAV
released at take-off speed.

The *model* groups :data:`MODEL_GROUPS` (environment, track, cart, levitation, uav) make up the parameter
vector ``p`` of every exported function, flattened in that group order and in field order within each group:
:data:`P` is its layout and :data:`P_NAMES` its names ``"group.field"``. The motor and launch groups describe
the actuator limits and the launch procedure; they are not in ``p``.

``catapult.model.parameters`` builds its validated dataclasses from these records; the derivation names its
parameter symbols after :data:`P_NAMES`. Standard library only.
"""

from __future__ import annotations

import enum
import math
import textwrap
from dataclasses import dataclass
from typing import Any

from catapult.contract.layout import Entry, Layout

__all__ = [
    "CART",
    "CONTROL",
    "ENVIRONMENT",
    "GROUPS",
    "LAUNCH",
    "LEVITATION",
    "MODEL_GROUPS",
    "MOTOR",
    "P_DEFAULTS",
    "P_NAMES",
    "RIPPLE_AMPLITUDES",
    "STANDARD_GRAVITY_MPS2",
    "TRACK",
    "UAV",
    "Group",
    "P",
    "Param",
    "ReleaseMode",
    "group",
    "param",
]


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


def _number(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else f"{x:.6g}"


@dataclass(frozen=True)
class Param:
    """One configuration field.

    Attributes
    ----------
    name : str
        Field name within its group (the TOML key).
    default : float, int or ReleaseMode
        Default value; its type is the field's type.
    unit : str
        SI unit (``"-"`` for a pure number).
    gt, ge, lt, le : float or None
        Allowed range: greater than, greater or equal, less than, less or equal (None: no bound).
    doc : str
        One line saying what it is.
    source : str
        Where the default comes from.
    """

    name: str
    default: float | int | ReleaseMode
    unit: str
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    doc: str = ""
    source: str = ""

    def __post_init__(self) -> None:
        if (self.gt is not None and self.ge is not None) or (self.lt is not None and self.le is not None):
            raise ValueError(f"parameter {self.name!r}: give at most one lower (gt, ge) and one upper (lt, le) bound")

    @property
    def min(self) -> float | None:
        """Lower bound, or None."""
        return self.gt if self.gt is not None else self.ge

    @property
    def max(self) -> float | None:
        """Upper bound, or None."""
        return self.lt if self.lt is not None else self.le

    @property
    def min_inclusive(self) -> bool:
        """Whether the lower bound itself is allowed."""
        return self.gt is None

    @property
    def max_inclusive(self) -> bool:
        """Whether the upper bound itself is allowed."""
        return self.lt is None

    @property
    def numeric(self) -> bool:
        """True for a number, False for an enumerated choice."""
        return not isinstance(self.default, enum.Enum)

    def metadata(self) -> dict[str, Any]:
        """``unit``, ``doc``, ``min``, ``max``, ``min_inclusive``, ``max_inclusive`` and ``source`` as a dict."""
        return {"unit": self.unit, "doc": self.doc, "min": self.min, "max": self.max,
                "min_inclusive": self.min_inclusive, "max_inclusive": self.max_inclusive, "source": self.source}

    def range_text(self) -> str:
        """The allowed range for a message: ``"> 0 kg"``, ``"in (0, 1000] kg"``, ``"finite"``."""
        lo, hi = self.min, self.max
        unit = "" if self.unit in ("-", "") else " " + self.unit
        if lo is not None and hi is not None:
            left, right = "[" if self.min_inclusive else "(", "]" if self.max_inclusive else ")"
            return f"in {left}{_number(lo)}, {_number(hi)}{right}{unit}"
        if lo is not None:
            return f"{'>=' if self.min_inclusive else '>'} {_number(lo)}{unit}"
        if hi is not None:
            return f"{'<=' if self.max_inclusive else '<'} {_number(hi)}{unit}"
        return f"finite{unit}"

    def admits(self, value: float) -> bool:
        """Whether the number ``value`` lies in the allowed range.

        Parameters
        ----------
        value : float
            A finite number.
        """
        lo, hi = self.min, self.max
        if lo is not None and not (value >= lo if self.min_inclusive else value > lo):
            return False
        return hi is None or (value <= hi if self.max_inclusive else value < hi)


@dataclass(frozen=True)
class Group:
    """One table of the configuration.

    Attributes
    ----------
    name : str
        The TOML table and the prefix of its names in ``p`` (``"cart"``).
    class_name : str
        Name of the dataclass ``catapult.model.parameters`` builds for it (``"Cart"``).
    description : str
        What the group describes (the first paragraph is its summary line).
    params : tuple of Param
        Its fields, in order.
    """

    name: str
    class_name: str
    description: str
    params: tuple[Param, ...]

    def __post_init__(self) -> None:
        names = [p.name for p in self.params]
        if len(set(names)) != len(names):
            raise ValueError(f"group {self.name!r}: duplicate field names in {names}")

    def param(self, name: str) -> Param:
        """The field called ``name``.

        Parameters
        ----------
        name : str
            A field of this group.
        """
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(f"{name!r} is not a field of [{self.name}]; expected one of "
                       f"{', '.join(p.name for p in self.params)}")

    def docstring(self) -> str:
        """A numpydoc class docstring: the description and one ``Attributes`` entry per field (with unit)."""
        paragraphs = [textwrap.fill(text, 110) for text in self.description.split("\n\n")]
        lines = ["\n\n".join(paragraphs), "", "Attributes", "----------"]
        for p in self.params:
            kind = type(p.default).__name__
            lines += [f"{p.name} : {kind}", f"    {p.doc} [{p.unit}]."]
        return "\n".join(lines) + "\n"


_ASSUMED_PROTOTYPE = "assumed: laboratory prototype (paper section 2, Fig. 2 gives no dimensions)"
_LEV_SOURCE_FIT = (
    "fit of catapult/data/levitation_force_vs_gap.csv (Wang & Wang 2017, Table 6.1) by "
    "catapult.model.levitation_fit.fit_zfc, rounded to 10 significant digits"
)
_UAV_SOURCE = "assumed: generic 2 kg fixed-wing UAV, 1.6 m span (the paper's micro Bell 540 is unidentified)"

#: Standard gravity [m/s^2] (3rd CGPM 1901, ISO 80000-3): the default of ``environment.gravity_mps2`` and the
#: unit "g" of acceleration limits and peaks (:data:`catapult.contract.model.STANDARD_GRAVITY_MPS2`).
STANDARD_GRAVITY_MPS2 = 9.80665


ENVIRONMENT = Group(
    "environment", "Environment",
    "Environment of the launch (paper section 3: no wind).",
    (
        Param("gravity_mps2", STANDARD_GRAVITY_MPS2, "m/s^2", gt=0, le=30,
              doc="Gravitational acceleration, along +z_f (section 4)",
              source="standard gravity (3rd CGPM 1901, ISO 80000-3)"),
        Param("air_density_kgpm3", 1.225, "kg/m^3", ge=0, le=2,
              doc="Air density (still air, section 3)",
              source="ISA sea level (ISO 2533)"),
    ),
)

TRACK = Group(
    "track", "Track",
    "The catapult base and its two magnetic rails (paper sections 2 and 4).",
    (
        Param("base_inclination_rad", 0.0, "rad", gt=-math.pi / 2, lt=math.pi / 2,
              doc="Inclination theta_m/f of the catapult base relative to the horizontal (section 4)",
              source="paper section 4 (deliberate inclination); level base assumed by default"),
        Param("base_bank_rad", 0.0, "rad", gt=-math.pi / 2, lt=math.pi / 2,
              doc="Bank phi_m/f of the catapult base from ground imbalance (section 4)",
              source="paper section 4; level ground assumed by default"),
        Param("rail_half_spacing_m", 0.10, "m", gt=0, le=1,
              doc="Rail centre lines at y_m = +-value; rail top surface is the plane z_m = 0",
              source=_ASSUMED_PROTOTYPE + "; containers sit over the rails"),
        Param("powered_length_m", 8.0, "m", gt=0, le=1000,
              doc="Length of the powered (linear-motor) section from x_m = 0",
              source="assumed: 14.7 m/s^2 over 8 m gives a 15.3 m/s release (sqrt(2 a L); simulated 15.34 m/s)"),
        Param("braking_length_m", 4.0, "m", gt=0, le=1000,
              doc="Length of the braking section after the powered section",
              source="assumed: 250 N on the 4 kg cart stops it from 17.7 m/s in 2.5 m"),
    ),
)

CART = Group(
    "cart", "Cart",
    "The levitating cart without the UAV, in frame s with the pole at its own centre of mass (section 4).",
    (
        Param("mass_kg", 4.0, "kg", gt=0, le=1000,
              doc="Mass of the cart: frame, 4 containers, 16 YBCO discs, liquid nitrogen (section 2)",
              source="assumed: duralumin frame and four insulated containers (the paper gives no mass)"),
        Param("inertia_xx_kgm2", 0.025, "kg m^2", gt=0, le=100,
              doc="Central moment of inertia I_x in frame s",
              source="assumed: uniform 4 kg box 0.6 x 0.25 x 0.08 m, m(b^2+c^2)/12 = 0.023 rounded up"),
        Param("inertia_yy_kgm2", 0.125, "kg m^2", gt=0, le=100,
              doc="Central moment of inertia I_y in frame s",
              source="assumed: uniform 4 kg box 0.6 x 0.25 x 0.08 m, m(a^2+c^2)/12 = 0.122 rounded up"),
        Param("inertia_zz_kgm2", 0.145, "kg m^2", gt=0, le=100,
              doc="Central moment of inertia I_z in frame s",
              source="assumed: uniform 4 kg box 0.6 x 0.25 x 0.08 m, m(a^2+b^2)/12 = 0.141 rounded up"),
        Param("inertia_xy_kgm2", 0.0, "kg m^2", ge=-100, le=100,
              doc="Central product of inertia I_xy (sign of (6.4))",
              source="assumed: cart symmetric about its x_s z_s and y_s z_s planes (section 3)"),
        Param("inertia_xz_kgm2", 0.0, "kg m^2", ge=-100, le=100,
              doc="Central product of inertia I_xz (sign of (6.4))",
              source="assumed: cart symmetric about its x_s z_s and y_s z_s planes (section 3)"),
        Param("inertia_yz_kgm2", 0.0, "kg m^2", ge=-100, le=100,
              doc="Central product of inertia I_yz (sign of (6.4))",
              source="assumed: cart symmetric about its x_s z_s and y_s z_s planes (section 3)"),
        Param("container_x_m", 0.25, "m", gt=0, le=1,
              doc="Containers at x_s = +-value (front and rear pairs)",
              source=(
                  _ASSUMED_PROTOTYPE + "; spread along a 0.6 m frame so the pitch stiffness holds the thrust moment"
              )),
        Param("container_y_m", 0.10, "m", gt=0, le=1,
              doc="Containers at y_s = +-value (over the rails)",
              source=_ASSUMED_PROTOTYPE + "; equal to track.rail_half_spacing_m"),
        Param("container_z_m", 0.03, "m", ge=-1, le=1,
              doc="z_s of the containers' undersides, where the gap is measured (z_s down: below the centre of mass)",
              source=_ASSUMED_PROTOTYPE),
        Param("motor_x_m", 0.0, "m", ge=-1, le=1,
              doc="x_s of the point where the linear-motor thrust acts",
              source=_ASSUMED_PROTOTYPE),
        Param("motor_z_m", 0.02, "m", ge=-1, le=1,
              doc="z_s of the linear-motor line of action (below the centre of mass, so thrust pitches the cart)",
              source=_ASSUMED_PROTOTYPE + "; the motor sits between the rails, below the frame"),
        Param("drag_area_m2", 0.02, "m^2", ge=0, le=10,
              doc="Drag area C_D * A of the cart (Q_A^S, section 7)",
              source="assumed: frontal area 0.25 x 0.08 m of a bluff box, C_D ~ 1"),
        Param("deck_z_m", -0.04, "m", ge=-1, le=1,
              doc="z_s of the cart's top deck, the rectangle the UAV must clear (z_s down)",
              source="assumed: top face of the uniform 0.6 x 0.25 x 0.08 m box of the inertia sources"),
        Param("deck_half_length_m", 0.30, "m", gt=0, le=5,
              doc="The deck spans x_s = +-value",
              source="assumed: top face of the uniform 0.6 x 0.25 x 0.08 m box of the inertia sources"),
        Param("deck_half_width_m", 0.125, "m", gt=0, le=5,
              doc="The deck spans y_s = +-value",
              source="assumed: top face of the uniform 0.6 x 0.25 x 0.08 m box of the inertia sources"),
    ),
)

LEVITATION = Group(
    "levitation", "Levitation",
    (
        "Levitation law of one container (model and formulas in :mod:`derivation.levitation`).\n\n``A_c = "
        "discs_per_container (disc_diameter_m / reference_disc_diameter_m)^2 (disc_thickness_m / "
        "reference_disc_thickness_m) field_factor reference_force_N`` [N]; both forces derive from the potential of "
        "one container (gap ``h >= 0``, offset ``dy``) ``U = A_c lam exp(-h / lam) - 2 lam A_c exp(-(h + h_fc) / "
        "(2 lam)) exp(-lateral_coefficient dy^2 / (8 lam^2))``, times ``1 + eps(x_m, h)``, the rail's ripple along "
        "x_m (magnet pitch and joints): ``F_x = -dU/dx_m``, ``F_z = -dU/dh`` (``A_c [exp(-h / lam) - "
        "exp(-(h + h_fc) / (2 lam))]`` on the centre line of a uniform rail) and ``F_y = -dU/d(dy)``; below the "
        "rail top (``h < 0``) the law continues quadratically. The dampers fade with the gap: ``c(h) = c_ref "
        "exp(-damping_fade_exponent (h - damping_reference_gap_m) / lam)``."
    ),
    (
        Param("reference_force_N", 131.7082479, "N", gt=0, le=1e4,
              doc="A of the ZFC fit F = A exp(-h/lam) of one reference disc",
              source=_LEV_SOURCE_FIT),
        Param("decay_length_m", 0.01502763267, "m", gt=0, le=1,
              doc="lam of the ZFC fit F = A exp(-h/lam) of one reference disc",
              source=_LEV_SOURCE_FIT),
        Param("reference_disc_diameter_m", 0.030, "m", gt=0, le=1,
              doc="Diameter of the reference disc of the ZFC data",
              source="data: levitation_force_vs_gap.csv header (30 mm x 17 mm sample)"),
        Param("reference_disc_thickness_m", 0.017, "m", gt=0, le=1,
              doc="Thickness of the reference disc of the ZFC data",
              source="data: levitation_force_vs_gap.csv header (30 mm x 17 mm sample)"),
        Param("discs_per_container", 4, "-", ge=1, le=100,
              doc="YBCO discs in each of the four containers",
              source="paper section 2 (four containers of four discs)"),
        Param("disc_diameter_m", 0.021, "m", gt=0, le=1,
              doc="Diameter of one YBCO disc of the cart",
              source="paper section 2 (21 mm)"),
        Param("disc_thickness_m", 0.008, "m", gt=0, le=1,
              doc="Thickness of one YBCO disc of the cart",
              source="paper section 2 (8 mm)"),
        Param("field_factor", 0.6, "-", gt=0, le=10,
              doc="Guideway-field factor of the prototype rails relative to the book's 1.2 T guideway",
              source=(
                  "assumed: weaker prototype rails; keeps the scaled zero-gap force of one disc (18.2 N) below the "
                  "ideal-expulsion bound B^2/(2 mu0) x area = 34 N at 0.5 T (magnetic pressure of full field expulsion)"
              )),
        Param("field_cooling_height_m", 0.025, "m", gt=0, le=1,
              doc="Gap h_fc at which the discs were field-cooled (zero force there)",
              source="assumed: cooled on 25 mm spacers, above the static gap, so the loaded cart sits at ~10 mm"),
        Param("lateral_coefficient", 0.52, "-", ge=0, le=100,
              doc="Lateral guidance coefficient c_lat of the pinned image",
              source=(
                  "calibrated: F_y/F_z = 0.13 at a 5 mm offset and the static gap, within the 0.12-0.15 of "
                  "field-cooled samples (Wang & Wang 2017); lateral stiffness 0.39 kN/m per container there"
              )),
        Param("vertical_damping_Nspm", 10.0, "N s/m", ge=0, le=1e4,
              doc="Vertical damping c_z of one container at damping_reference_gap_m (opposes the gap rate)",
              source="assumed: ~10 % of critical for one container (stiffness 1.7 kN/m, 1.5 kg share)"),
        Param("lateral_damping_Nspm", 5.0, "N s/m", ge=0, le=1e4,
              doc="Lateral damping c_y of one container at damping_reference_gap_m (opposes the offset rate)",
              source="assumed: ~10 % of critical laterally (stiffness 0.39 kN/m, 1.5 kg share)"),
        Param("ripple_amplitude", 0.0, "-", ge=0, lt=0.5,
              doc="Relative amplitude a_p of the rail field's B^2 (ZFC force) variation at the magnet pitch, at h = 0",
              source=(
                  "assumed: 0, a uniform rail (no field scan of the GABRIEL rails is published); a study sets it "
                  "(0.1 = a 5 % surface-field ripple, B^2 going as 1 + 2 dB/B); below 0.5 so that with "
                  "joint_depth the rail's B^2 stays positive"
              )),
        Param("ripple_pitch_m", 0.05, "m", gt=0, le=1,
              doc="Magnet pitch p_m along x_m: the rail's field dips at every block boundary x_m = n p_m",
              source=(
                  "assumed: 50 mm rectangular NdFeB blocks, a common catalogue length (paper section 2: rails of "
                  "rectangular magnets polarized top-down, three rows, no dimensions given)"
              )),
        Param("joint_depth", 0.0, "-", ge=0, lt=0.5,
              doc="Relative depth d_j of the rail field's B^2 dip at a joint between magnet modules, at h = 0",
              source="assumed: 0, no joints (no field scan of the rails is published); a study sets it"),
        Param("joint_spacing_m", 0.5, "m", gt=0, le=100,
              doc="Spacing L_j of the joints between magnet modules along x_m (joints at x_m = n L_j)",
              source="assumed: modules of ten 50 mm blocks, a length one person can assemble against the repulsion"),
        Param("joint_width_m", 0.005, "m", gt=0, le=0.1,
              doc="Width w_j (standard deviation) of a joint's dip at the rail top; it widens with the gap",
              source=(
                  "assumed: a 1-2 mm assembly gap under a rail top about one magnet height (10 mm) above the "
                  "magnets' faces spreads over about half that height"
              )),
        Param("damping_reference_gap_m", 0.010, "m", gt=0, le=1,
              doc="Gap h_ref at which the dampers have their coefficients vertical_ and lateral_damping_Nspm",
              source=(
                  "the default pair's rest gap, 10.0 mm (catapult.model.equilibrium.rest_equilibrium), where "
                  "the ~10 % of critical of vertical_damping_Nspm and lateral_damping_Nspm were set"
              )),
        Param("damping_fade_exponent", 1.0, "-", ge=0, le=10,
              doc="Exponent n of the damping's fade with the gap, c(h) = c_ref exp(-n (h - h_ref) / lam)",
              source=(
                  "assumed: eddy-current and flux-motion losses go as B^2 (eddy-current damping force sigma B^2 V v) "
                  "and the rail field's B^2 decays as the ZFC force exp(-h / lam) (force = magnetic pressure "
                  "B^2 / (2 mu0)): n = 1; n = 0 is a constant damping"
              )),
    ),
)

UAV = Group(
    "uav", "UAV",
    (
        "The UAV carried by the cart until release (paper sections 7 and 8).\n\n"
        "The paper's \"UAV class micro Bell 540\" "
        "(section 8) could not be identified, so the defaults describe a generic small fixed-wing UAV (2 kg, 1.6 m "
        "span, 0.35 m^2 wing). Its axes c (section 4) have their origin at the hook and are pitched nose-up by "
        "``mount_pitch_rad`` relative to s: ``R_c/s`` is (5.5) with theta = ``mount_pitch_rad`` and phi = psi = 0. "
        "Aerodynamics: ``C_L = cl0 + cl_alpha alpha``, ``C_D = cd0 + k C_L^2``, ``C_m = cm0 + cm_alpha alpha + cm_q q"
        " c / (2 V)``, with the airspeed smoothed as ``sqrt(V^2 + v_reg^2)``."
    ),
    (
        Param("mass_kg", 2.0, "kg", gt=0, le=1000,
              doc="Mass of the UAV",
              source=_UAV_SOURCE),
        Param("inertia_xx_kgm2", 0.10, "kg m^2", gt=0, le=1000,
              doc="Moment of inertia I_x about the UAV's centre of mass, axes c",
              source=_UAV_SOURCE),
        Param("inertia_yy_kgm2", 0.08, "kg m^2", gt=0, le=1000,
              doc="Moment of inertia I_y about the UAV's centre of mass, axes c",
              source=_UAV_SOURCE),
        Param("inertia_zz_kgm2", 0.17, "kg m^2", gt=0, le=1000,
              doc="Moment of inertia I_z about the UAV's centre of mass, axes c",
              source=_UAV_SOURCE),
        Param("inertia_xz_kgm2", 0.004, "kg m^2", ge=-1000, le=1000,
              doc="Product of inertia I_xz (sign of (6.4)) about the UAV's centre of mass, axes c",
              source=_UAV_SOURCE),
        Param("cg_x_m", 0.0, "m", ge=-5, le=5,
              doc="x_s of the UAV's centre of mass",
              source=_UAV_SOURCE),
        Param("cg_y_m", 0.0, "m", ge=-5, le=5,
              doc="y_s of the UAV's centre of mass",
              source=_UAV_SOURCE),
        Param("cg_z_m", -0.10, "m", ge=-5, le=5,
              doc="z_s of the UAV's centre of mass (negative: above the cart, z_s down)",
              source=_UAV_SOURCE + "; carried on top of the cart"),
        Param("hook_x_m", 0.0, "m", ge=-5, le=5,
              doc="x_s of the attachment point (origin of c)",
              source=_UAV_SOURCE),
        Param("hook_y_m", 0.0, "m", ge=-5, le=5,
              doc="y_s of the attachment point (origin of c)",
              source=_UAV_SOURCE),
        Param("hook_z_m", -0.05, "m", ge=-5, le=5,
              doc="z_s of the attachment point (origin of c; negative: above the cart's centre of mass)",
              source=_UAV_SOURCE + "; hook on the cart's top deck"),
        Param("mount_pitch_rad", 0.0, "rad", gt=-math.pi / 2, lt=math.pi / 2,
              doc="Pitch of axes c relative to s, positive nose up (R_c/s = (5.5) with theta = value)",
              source=(
                  "assumed: level mounting; at a 4 deg nose-up mount the wing lifts 1.7 times the UAV's weight at the "
                  "15.3 m/s release, and the pair rises on its rails (largest gap 20 mm, still below the 25 mm cooling "
                  "height: the flux pinning holds it, no lift-off)"
              )),
        Param("wing_area_m2", 0.35, "m^2", gt=0, le=100,
              doc="Reference wing area S",
              source=_UAV_SOURCE),
        Param("mean_chord_m", 0.25, "m", gt=0, le=10,
              doc="Mean aerodynamic chord",
              source=_UAV_SOURCE),
        Param("cl0", 0.25, "-", ge=-2, le=2,
              doc="Lift coefficient at zero angle of attack",
              source=_UAV_SOURCE),
        Param("cl_alpha_per_rad", 4.8, "1/rad", gt=0, le=20,
              doc="Lift-curve slope dC_L/dalpha",
              source=_UAV_SOURCE + "; finite-wing slope for aspect ratio ~7"),
        Param("cd0", 0.035, "-", ge=0, le=2,
              doc="Zero-lift drag coefficient",
              source=_UAV_SOURCE),
        Param("induced_drag_factor", 0.06, "-", ge=0, le=10,
              doc="k of C_D = cd0 + k C_L^2",
              source=_UAV_SOURCE + "; 1/(pi e AR) with e = 0.75, AR = 7.3"),
        Param("cm0", 0.02, "-", ge=-2, le=2,
              doc="Pitching-moment coefficient at zero angle of attack",
              source=_UAV_SOURCE),
        Param("cm_alpha_per_rad", -0.6, "1/rad", ge=-20, le=20,
              doc="Pitching-moment slope dC_m/dalpha (negative: statically stable)",
              source=_UAV_SOURCE),
        Param("cm_q_per_rad", -10.0, "1/rad", ge=-100, le=100,
              doc="Pitch-damping derivative dC_m/d(q c / (2 V))",
              source=_UAV_SOURCE),
        Param("airspeed_regularisation_mps", 0.5, "m/s", gt=0, le=10,
              doc="v_reg of the smoothed airspeed sqrt(V^2 + v_reg^2), keeps the aerodynamics smooth at rest",
              source="assumed: numerical regularisation, well below the take-off speed"),
        Param("max_thrust_N", 12.0, "N", ge=0, le=1e4,
              doc="Largest propeller thrust",
              source=_UAV_SOURCE),
        Param("max_hook_force_N", 250.0, "N", gt=0, le=1e5,
              doc="Largest force the hook may carry",
              source=_UAV_SOURCE),
        Param("max_longitudinal_accel_g", 4.0, "g", gt=0, le=100,
              doc="Largest longitudinal acceleration the airframe tolerates, in standard gravities",
              source=_UAV_SOURCE),
        Param("underside_z_m", 0.03, "m", ge=0, le=5,
              doc="z_c of the UAV's underside (its keel line, the outline that must clear the cart) below its centre "
                  "of mass",
              source=_UAV_SOURCE + "; carried on a cradle 30 mm above the deck, so the keel clears the braking cart "
                     "by ~6 mm after the default release (the pitch hold rotates the nose up, the tail down; ~15 mm "
                     "with neutral controls)"),
        Param("underside_front_x_m", 0.25, "m", ge=0, le=5,
              doc="x_c of the front end of the UAV's keel line, from its centre of mass",
              source=_UAV_SOURCE + "; fuselage pod (the tail boom sits above the keel line)"),
        Param("underside_rear_x_m", -0.30, "m", ge=-5, le=0,
              doc="x_c of the rear end of the UAV's keel line, from its centre of mass",
              source=_UAV_SOURCE + "; fuselage pod (the tail boom sits above the keel line)"),
        Param("tail_z_m", -0.03, "m", ge=-5, le=5,
              doc="z_c of the underside of the tail boom and horizontal tail, the outline behind the keel line, "
                  "below the UAV's centre of mass (negative: above it)",
              source=_UAV_SOURCE + "; boom along the top of the 60 mm deep pod (keel 30 mm below the centre of "
                     "mass), the tail on it; assumed nothing else below keel and boom (a high wing; the propeller, "
                     "whose thrust the model puts through the centre of mass, is not in the outline). The tail "
                     "clears the braking cart by ~25 mm after the default release; at the centre of mass's height "
                     "it would touch it"),
        Param("tail_rear_x_m", -0.81, "m", ge=-5, le=0,
              doc="x_c of the elevator's trailing edge, the rear end of the tail boom's underside, from the UAV's "
                  "centre of mass",
              source=_UAV_SOURCE + "; the elevator's lift 0.714 m behind the centre of mass (cl_delta_e_per_rad) "
                     "taken as the tail's quarter chord, tail volume 0.5 (0.061 m^2) at aspect ratio 4: chord "
                     "0.124 m, trailing edge 0.714 + 0.75 x 0.124 = 0.807 m behind"),
        Param("cl_delta_e_per_rad", 0.35, "1/rad", ge=-10, le=10,
              doc="Elevator lift derivative dC_L/d(delta_e) (delta_e > 0 trailing edge down)",
              source=_UAV_SOURCE + "; with cm_delta_e_per_rad it puts the elevator's lift 0.71 m behind the centre "
                     "of mass (-c cm_de / cl_de), the tail arm of a 1.1 m fuselage"),
        Param("cm_delta_e_per_rad", -1.0, "1/rad", ge=-20, le=20,
              doc="Elevator pitching-moment derivative dC_m/d(delta_e) (negative: nose down)",
              source=_UAV_SOURCE + "; tail volume ~0.5 with an elevator of ~30 % of the tail chord"),
        Param("max_elevator_rad", 0.35, "rad", gt=0, le=1.5,
              doc="Elevator travel: the pitch hold's command saturates smoothly at +-value",
              source=_UAV_SOURCE + "; +-20 deg"),
        Param("pitch_hold_attitude_rad", 0.15, "rad", gt=-math.pi / 2, lt=math.pi / 2,
              doc="Pitch attitude to the horizon the pitch hold flies after the release",
              source="assumed: 8.6 deg nose up. Under the launch thrust the UAV accelerates from the release and "
                     "settles in a steady climb at 22.4 m/s, rising 4.6 m/s; the proportional-derivative hold then "
                     "flies 10.9 deg, 2.3 deg above this attitude: its +1.7 deg elevator, nose down, trims C_m0 at the "
                     "-1.0 deg angle of attack"),
        Param("pitch_hold_kp", 0.75, "-", ge=0, le=100,
              doc="Pitch-hold gain: elevator [rad] per rad of pitch above the attitude (0 with kq: neutral controls)",
              source="designed: catapult.model.uav_control.design_pitch_hold on the linearised uav_ode (level "
                     "flight at the release speed): attitude loop at 1.5x the short-period frequency, damping 0.7"),
        Param("pitch_hold_kq_s", 0.049, "s", ge=0, le=100,
              doc="Pitch-hold gain: elevator [rad] per rad/s of pitch rate",
              source="designed: catapult.model.uav_control.design_pitch_hold on the linearised uav_ode (level "
                     "flight at the release speed): attitude loop at 1.5x the short-period frequency, damping 0.7"),
        Param("hook_stiffness_Npm", 2.0e5, "N/m", gt=0, le=1e9,
              doc="Stiffness of the hook and cradle in each of the three translations (the two-body model)",
              source="assumed: a 2 kg UAV on a hook and a cradle with stiff rubber pads, about 0.1 mm of deflection "
                     "under its weight and a first attachment mode near 50 Hz (sqrt(k / m) / 2 pi), above the "
                     "levitation's 5-7 Hz modes and below the release transients' time scale"),
        Param("hook_damping_Nspm", 126.0, "N s/m", ge=0, le=1e7,
              doc="Damping of the hook and cradle in each of the three translations (the two-body model)",
              source="assumed: 10 % of critical, 2 zeta sqrt(k m) with k = hook_stiffness_Npm and m = 2 kg, "
                     "the loss of elastomer pads"),
        Param("hook_rotational_stiffness_Nmprad", 5.0e3, "N m/rad", gt=0, le=1e9,
              doc="Stiffness of the hook and cradle in each of the three rotations (the two-body model)",
              source="assumed: the pads' 2e5 N/m spread over a cradle of about 0.3 m (k d^2 / 2 with d = 0.22 m), "
                     "a pitch mode of the UAV on its cradle near 40 Hz (I_y = 0.08 kg m^2)"),
        Param("hook_rotational_damping_Nmsprad", 4.0, "N m s/rad", ge=0, le=1e6,
              doc="Damping of the hook and cradle in each of the three rotations (the two-body model)",
              source="assumed: 10 % of critical, 2 zeta sqrt(k I_y) with k = hook_rotational_stiffness_Nmprad"),
    ),
)

MOTOR = Group(
    "motor", "Motor",
    (
        "Limits of the linear motor and the brake (actuator group, not in ``p``).\n\nElectrical power is modelled as "
        "``P_el = F v + k F^2`` (mechanical power plus resistive loss)."
    ),
    (
        Param("max_force_N", 400.0, "N", gt=0, le=1e5,
              doc="Largest thrust of the linear motor",
              source="assumed: 3x the 118 N needed to accelerate cart and UAV at 2 g"),
        Param("max_power_W", 6000.0, "W", gt=0, le=1e7,
              doc="Largest electrical power of the motor drive",
              source="assumed: 2.9x the 2.1 kW (F v) needed at the end of a 2 g, 8 m stroke"),
        Param("max_slew_Nps", 4000.0, "N/s", gt=0, le=1e7,
              doc="Largest rate of change of the thrust",
              source="assumed: full thrust in 0.1 s"),
        Param("copper_loss_WpN2", 0.01, "W/N^2", ge=0, le=10,
              doc="k of the resistive loss in P_el = F v + k F^2",
              source="assumed: about 140 W of loss at 118 N"),
        Param("max_brake_force_N", 300.0, "N", ge=0, le=1e5,
              doc="Largest braking force on the cart after release",
              source="assumed: eddy-current brake of the braking section"),
        Param("force_factor", 1.0, "-", gt=0.5, le=1.5,
              doc="Thrust the motor delivers over the thrust commanded (its force constant against the drive's "
                  "nominal one)",
              source="nominal 1 (the drive is calibrated); a linear motor's force constant drifts by a few per cent "
                     "with the magnets' temperature and the airgap, the spread an uncertainty study samples"),
    ),
)

CONTROL = Group(
    "control", "Control",
    (
        "The launch controller (catapult.control; procedure group, not in ``p``).\n\nThe motor's drive samples the "
        "encoder's track position and speed every ``1 / rate_Hz`` s, computes the thrust command and applies it "
        "``latency_s`` later, held until the next one (zero-order hold), within ``motor.max_force_N`` and "
        "``motor.max_slew_Nps``. The LQR weights are Bryson scales: the largest acceptable speed error along the "
        "launch and at the release, and the largest acceptable thrust correction. The ``mpc_`` fields set the "
        "shrinking-horizon model-predictive law (catapult.control.mpc): its intervals, tracking scales, the "
        "release condition's slack and the disturbance observer."
    ),
    (
        Param("rate_Hz", 1000.0, "Hz", ge=10, le=1e5,
              doc="Sample rate of the controller",
              source="assumed: 1 kHz, the position loop of an industrial linear-motor drive"),
        Param("latency_s", 1e-4, "s", ge=0, le=0.05,
              doc="Delay from a sample to the application of its thrust command",
              source="assumed: 0.1 ms for the computation and the drive's current loop"),
        Param("position_noise_m", 1e-5, "m", ge=0, le=0.1,
              doc="Standard deviation of the encoder's position measurement (white, per sample)",
              source="assumed: 10 um, a magnetic linear encoder's accuracy"),
        Param("speed_noise_mps", 0.01, "m/s", ge=0, le=10,
              doc="Standard deviation of the measured speed (white, per sample)",
              source="assumed: the 10 um position noise differenced over one 1 ms sample"),
        Param("noise_seed", 0, "-", ge=0, le=2**63 - 1,
              doc="Seed of the measurement noise (the same seed gives the same noise)",
              source="assumed: 0"),
        Param("lqr_speed_scale_mps", 0.01, "m/s", gt=0, le=100,
              doc="LQR: acceptable speed error along the launch (Bryson scale of the running state weight)",
              source="assumed: a fifth of the 0.05 m/s release tolerance; on the 1,000 launches of the closed-loop "
                     "study (catapult/data/closed_loop_study.toml, benchmarks/README.md) 99 % of the release-speed "
                     "errors stay within 0.022 m/s (the encoder's noise and the slew limit set the floor)"),
        Param("lqr_release_speed_scale_mps", 0.005, "m/s", gt=0, le=100,
              doc="LQR: acceptable speed error at the release (Bryson scale of the terminal weight)",
              source="assumed: 5 mm/s, a tenth of the release tolerance; a tighter scale raises the last samples' "
                     "gains and with them the encoder's speed noise in the thrust"),
        Param("lqr_thrust_scale_N", 5.0, "N", gt=0, le=1e5,
              doc="LQR: acceptable thrust correction per sample (Bryson scale of the input weight)",
              source="assumed: about 5 % of the launch thrust of the default pair"),
        Param("mpc_nodes", 20, "-", ge=2, le=200,
              doc="MPC: intervals of the shrinking horizon, equal lengths of the track left to the release",
              source="assumption: 20 intervals (0.4 m each at the start of the 8 m powered section, shrinking to "
                     "the release) resolve the smooth reference thrust and speed; the condensed QP then has 21 "
                     "variables and one real-time iteration costs about 0.1 ms (benchmarks/README.md, bench_mpc.py)"),
        Param("mpc_speed_scale_mps", 0.05, "m/s", gt=0, le=100,
              doc="MPC: acceptable speed departure from the reference along the horizon (Bryson scale)",
              source="assumption: the 0.05 m/s release tolerance; the release speed itself is a hard condition, "
                     "the running speed term only keeps the corrected launch near the planned one"),
        Param("mpc_thrust_scale_N", 20.0, "N", gt=0, le=1e5,
              doc="MPC: acceptable thrust departure from the reference (Bryson scale of the input cost)",
              source="assumption: about a fifth of the launch thrust of the default pair, the correction a few "
                     "per cent of mass, force factor and drag need"),
        Param("mpc_release_slack_scale_mps", 1e-4, "m/s", gt=0, le=1,
              doc="MPC: scale of the release-speed condition's slack (a tiny scale makes the condition hard)",
              source="assumption: 0.1 mm/s, 500 times below the 0.05 m/s tolerance, so the slack is negligible "
                     "whenever the motor's limits can reach the target (about 1e-6 m/s with a 3 % weaker motor); "
                     "a smaller scale makes the QP ill-conditioned when the target is out of reach"),
        Param("mpc_observer_time_constant_s", 0.05, "s", gt=0, le=10,
              doc="MPC: time constant of the speed and disturbance observer (its double pole)",
              source="assumption: 50 ms, a twentieth of the ~1 s launch: fast enough to learn a mass or force "
                     "factor error in the first tenth of the launch, slow enough to average the encoder's "
                     "0.01 m/s speed noise over 50 samples"),
    ),
)

LAUNCH = Group(
    "launch", "Launch",
    "The launch procedure (paper section 8; procedure group, not in ``p``).",
    (
        Param("acceleration_mps2", 14.7, "m/s^2", gt=0, le=1000,
              doc="Commanded constant horizontal acceleration of the cart",
              source=(
                  "paper section 8 (constant horizontal acceleration); value assumed, 1.5 g: 15.3 m/s after the 8 m "
                  "powered section"
              )),
        Param("uav_thrust_N", 8.0, "N", ge=0, le=1e4,
              doc="UAV propeller thrust during the launch",
              source="assumed: two thirds of the UAV's maximum thrust"),
        Param("release", ReleaseMode.END_OF_POWERED, "-",
              doc="When the UAV is released: end_of_powered, speed or hook_force",
              source="assumed: release at the end of the powered section (paper section 8 does not say)"),
        Param("release_speed_mps", 15.0, "m/s", gt=0, le=1000,
              doc='Release speed, used when release = "speed", and the optimiser\'s target',
              source=(
                  "assumed: 15 m/s. At the mounted angle of attack (level mount) the wing then carries only ~78 % of "
                  "the UAV's weight: with neutral controls the UAV sinks ~17 mm before its nose-up moment (cm0 > 0) "
                  "makes it climb, with the pitch hold ~4 mm before it climbs 1.4 m in the first second; released at "
                  "12 m/s with neutral controls it falls onto the cart coasting beneath it and reaches the ground "
                  "within 0.4 s"
              )),
        Param("release_hook_force_N", 0.0, "N", ge=-1e5, le=1e5,
              doc='Longitudinal hook-force threshold, used when release = "hook_force"',
              source="assumed: release once the cart no longer pushes the UAV"),
        Param("brake_force_N", 250.0, "N", ge=0, le=1e5,
              doc="Braking force on the cart after release",
              source="assumed: stops the cart within the braking section"),
    ),
)


#: Every group, in the order of the TOML template.
GROUPS: tuple[Group, ...] = (ENVIRONMENT, TRACK, CART, LEVITATION, UAV, MOTOR, LAUNCH, CONTROL)
#: Groups whose numeric fields make up the parameter vector ``p`` of the exported functions, in order.
MODEL_GROUPS: tuple[str, ...] = ("environment", "track", "cart", "levitation", "uav")


def group(name: str) -> Group:
    """The group called ``name``.

    Parameters
    ----------
    name : str
        ``"environment"``, ``"track"``, ``"cart"``, ``"levitation"``, ``"uav"``, ``"motor"``, ``"launch"`` or
        ``"control"``.
    """
    for g in GROUPS:
        if g.name == name:
            return g
    raise KeyError(f"{name!r} is not a parameter group; expected one of {', '.join(g.name for g in GROUPS)}")


def param(name: str) -> Param:
    """The field ``"group.key"``.

    Parameters
    ----------
    name : str
        Dotted name, for example ``"cart.mass_kg"``.
    """
    group_name, _, key = name.partition(".")
    return group(group_name).param(key)


#: Layout of ``p``: one entry per numeric field of the model groups, named ``"group.field"``.
P = Layout("p", [Entry(f"{g.name}.{p.name}", p.unit, f"{g.name}.{p.name} [{p.unit}]", p.doc)
                 for g in (group(n) for n in MODEL_GROUPS) for p in g.params if p.numeric])
#: Names ``"group.field"`` of the entries of ``p``, in order.
P_NAMES: tuple[str, ...] = P.names
#: Default value of every entry of ``p``, in order.
P_DEFAULTS: tuple[float, ...] = tuple(float(param(n).default) for n in P_NAMES)
#: The entries of ``p`` whose zero makes the rails uniform (no magnet-pitch harmonic, no joints): the exported
#: ``cart_ode_uniform`` is ``cart_ode`` with them the constant 0.
RIPPLE_AMPLITUDES: tuple[str, ...] = ("levitation.ripple_amplitude", "levitation.joint_depth")
