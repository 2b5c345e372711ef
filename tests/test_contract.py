"""Tests of :mod:`contract`: the named-layout helper, the model's layouts and the parameter schema.

Expected values come from the conventions of ``docs/architecture.md`` (the state order, the wrench order), from counting
by hand (offsets of a nested, repeated layout), and from CasADi and SymPy themselves (symbolic vectors).
"""

from __future__ import annotations

import enum
import math

import casadi as ca
import numpy as np
import pytest

from catapult.contract import schema
from catapult.contract.enums import coerce
from catapult.contract.layout import Block, Entry, Layout, unit_tag
from catapult.contract.model import CONTAINERS, FUNCTIONS, STATE, WRENCH

# docs/architecture.md, "Conventions": the state and wrench orders, typed in here as the independent reference.
DOCUMENTED_STATE = ("x_f", "y_f", "z_f", "phi", "theta", "psi", "U", "V", "W", "P", "Q", "R")
DOCUMENTED_WRENCH = ("X", "Y", "Z", "L", "M", "N")


def test_model_layouts_follow_design() -> None:
    assert STATE.names == DOCUMENTED_STATE and STATE.size == 12
    assert WRENCH.names == DOCUMENTED_WRENCH
    assert STATE.index("theta") == 4 and STATE.slice("U") == slice(6, 7) and STATE.span("U", "R") == slice(6, 12)
    assert STATE.columns[0] == "x_f_m" and STATE.columns[6] == "U_mps" and STATE.columns[9] == "P_radps"


def test_unit_tags() -> None:
    assert [unit_tag(u) for u in ("m", "m/s", "rad/s", "m/s^2", "N s/m", "-")] == ["m", "mps", "radps", "mps2",
                                                                                   "Nspm", ""]


def _stage_layout(n_helpers: int) -> Layout:
    z = Layout("z", [*STATE.items, Entry("F", "N")])
    return Layout("stage", [Block("X", Layout("X", [Block("z", z), Entry("T"), Entry("a")])),
                            Block("U", Layout("U", [Entry("dF", "N/s"), Block("H", z, n_helpers)]))])


def test_nested_repeated_indices_count_by_hand() -> None:
    # stage = X (13 + 2 = 15) then U (1 + 2 * 13 = 27): 42 per stage; three stages then a 15-entry tail.
    w = Layout("w", [Block("stage", _stage_layout(2), 3), Block("last", _stage_layout(2).item("X").layout)])
    assert w.size == 3 * 42 + 15
    thrust = w.indices("stage.X.z.F")
    assert thrust == [12, 54, 96]
    helpers = np.asarray(w.indices("stage.U.H"))
    assert helpers.shape == (3, 2, 13)
    assert helpers[1, 0, 0] == 42 + 15 + 1  # stage 1, after its X (15) and dF (1)
    assert w.indices("last.z.theta") == 126 + 4
    assert w.index("last.T") == 126 + 13
    with pytest.raises(TypeError, match="holds 13 numbers"):
        w.index("last.z")


def test_unknown_names_are_named_with_close_matches() -> None:
    with pytest.raises(KeyError, match="did you mean theta"):
        STATE.index("thetta")
    with pytest.raises(KeyError, match=r"cart\.mas_kg.*did you mean cart\.mass_kg"):
        schema.P.index("cart.mas_kg")


def test_pack_unpack_round_trip() -> None:
    values = {name: float(i) + 0.5 for i, name in enumerate(STATE.names)}
    vector = STATE.pack(values)
    assert vector == [i + 0.5 for i in range(12)]
    assert STATE.unpack(np.array(vector)) == values
    with pytest.raises(KeyError, match="no value for 'R'"):
        STATE.pack({k: v for k, v in values.items() if k != "R"})
    with pytest.raises(ValueError, match="expected 12"):
        STATE.unpack([0.0] * 11)


def test_symbolic_vectors_for_casadi_and_sympy() -> None:
    x = STATE.casadi_sym(ca.SX)
    assert x.numel() == 12 and x[0].name() == "x_0"
    parts = STATE.unpack(x)
    f = ca.Function("f", [x], [parts["theta"] * 2])
    assert float(f(np.arange(12.0))) == 8.0
    symbols = STATE.sympy_symbols()
    assert [str(s) for s in symbols] == list(DOCUMENTED_STATE) and all(s.is_real for s in symbols)


def test_record_round_trip() -> None:
    w = Layout("w", [Block("stage", _stage_layout(1), 2), Entry("tail", "s", size=3)])
    assert Layout.from_dict(w.to_dict()) == w
    assert Layout.from_dict(schema.P.to_dict()).names == schema.P_NAMES


def test_containers_order_of_the_gaps() -> None:
    assert [c.name for c in CONTAINERS] == ["front-left", "front-right", "rear-left", "rear-right"]
    # x_s forward and y_s to the right (frame s of the paper, z down): front-left is +x, -y.
    assert [(c.sign_x, c.sign_y) for c in CONTAINERS] == [(1, -1), (1, 1), (-1, -1), (-1, 1)]


def test_signatures_use_the_layouts() -> None:
    assert FUNCTIONS["cart_ode"].record()["inputs"] == [["x", 12, 1], ["u", 2, 1], ["p", schema.P.size, 1]]
    assert FUNCTIONS["rigid_body_accel"].output_names == ("nu_dot",)


def test_schema_ranges() -> None:
    mass = schema.param("cart.mass_kg")
    assert mass.range_text() == "in (0, 1000] kg" and not mass.admits(0.0) and mass.admits(1000.0)
    incline = schema.param("track.base_inclination_rad")
    assert incline.max == pytest.approx(math.pi / 2, rel=1e-15) and not incline.admits(math.pi / 2)
    with pytest.raises(ValueError, match="at most one lower"):
        schema.Param("bad", 1.0, "m", gt=0, ge=0)
    # 57, deck 3, keel 3, tail 2, elevator, hold 6, hook 4, ripple 5, fade 2
    assert len(schema.P_DEFAULTS) == len(schema.P_NAMES) == 82


def test_coerce_names_field_and_choices() -> None:
    class Side(enum.Enum):
        LOWER = "lower"
        UPPER = "upper"

    assert coerce(Side, "upper", field="side") is Side.UPPER
    assert coerce(Side, Side.LOWER, field="side") is Side.LOWER
    with pytest.raises(ValueError, match=r"side = 'middle': expected one of 'lower', 'upper'"):
        coerce(Side, "middle", field="side")

    class FieldError(ValueError):
        def __init__(self, message: str, *, field: str) -> None:
            super().__init__(message)
            self.field = field

    with pytest.raises(FieldError) as caught:
        coerce(Side, 3, field="--side", error=FieldError)
    assert caught.value.field == "--side"


def test_every_angle_is_bounded_in_radians_within_a_quarter_turn() -> None:
    # Every angle of the schema is an attitude or a deflection: beyond +-90 deg the base would be a wall, the UAV
    # mounted vertically, an elevator folded back, and (5.6) is singular at a pitch of +-90 deg. A range written
    # in degrees by mistake (lt=90) would admit 90 rad; each bound must lie within +-pi/2 (a quarter turn is
    # pi/2 rad exactly: math, not the schema).
    angles = [(g.name, p) for g in schema.GROUPS for p in g.params if p.unit == "rad"]
    assert {f"{g}.{p.name}" for g, p in angles} >= {"track.base_inclination_rad", "track.base_bank_rad",
                                                    "uav.mount_pitch_rad", "uav.max_elevator_rad"}
    for group_name, p in angles:
        bounds = [b for b in (p.gt, p.ge, p.lt, p.le) if b is not None]
        assert len(bounds) == 2, f"{group_name}.{p.name} is not bounded on both sides"
        assert all(abs(b) <= math.pi / 2 for b in bounds), f"{group_name}.{p.name}: bounds {bounds} [rad]"
