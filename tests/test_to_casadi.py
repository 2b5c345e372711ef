"""Tests of :mod:`derivation.to_casadi`, the SymPy -> CasADi translator.

The independent reference is always SymPy itself: the point (a binary double) is substituted *exactly*
as a 30-digit ``sympy.Float`` (not a ``Rational``: SymPy would try to evaluate ``Rational**Rational``
exactly, which can take forever) and the expression is evaluated with ``evalf(30)``, so the only error
left is CasADi's double-precision arithmetic. Unless a test says otherwise values must agree to
``1e-12`` (relative or absolute: ``|got - want| <= 1e-12 + 1e-12 |want|``) and first derivatives to
``1e-10`` in the same sense. Random points come from ``numpy.random.default_rng`` with fixed seeds.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from derivation.to_casadi import UnsupportedExpressionError, make_function, translate

x, y, z, w = sp.symbols("x y z w", real=True)
b = sp.Symbol("b")  # a boolean-valued (0/1) input

#: Tolerances against the 30-digit SymPy reference (see the module docstring).
VALUE_TOL = 1e-12
DERIVATIVE_TOL = 1e-10
N_POINTS = 20

Sampler = Callable[[np.random.Generator, int], np.ndarray]


# --------------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------------


def box(low: float, high: float) -> Sampler:
    """Uniform points in ``[low, high]`` for every variable."""

    def sample(rng: np.random.Generator, n_vars: int) -> np.ndarray:
        return rng.uniform(low, high, size=(N_POINTS, n_vars))

    return sample


def signed(low: float, high: float) -> Sampler:
    """Magnitudes uniform in ``[low, high]`` with random signs: keeps away from 0."""

    def sample(rng: np.random.Generator, n_vars: int) -> np.ndarray:
        magnitude = rng.uniform(low, high, size=(N_POINTS, n_vars))
        return magnitude * rng.choice([-1.0, 1.0], size=(N_POINTS, n_vars))

    return sample


def reference(expr: sp.Basic, symbols: tuple[sp.Symbol, ...], point: np.ndarray) -> float:
    """SymPy's own value of ``expr`` at ``point``: exact 30-digit substitution, then ``evalf(30)``."""
    exact = {s: sp.Float(float(v), 30) for s, v in zip(symbols, point, strict=True)}
    value = sp.sympify(expr).xreplace(exact).evalf(30)
    if value is sp.true or value is sp.false:
        return float(bool(value))
    return float(value)  # raises TypeError on a complex result: points must stay in the real domain


def assert_close(got: float, want: float, tol: float, what: str) -> None:
    assert math.isfinite(want), what
    assert abs(got - want) <= tol * (1.0 + abs(want)), f"{what}: got {got!r}, want {want!r}"


def scalar_function(expr: sp.Basic, symbols: tuple[sp.Symbol, ...], cse: bool = True) -> ca.Function:
    return make_function("f", [("v", symbols)], [("out", [expr])], cse=cse)


def evaluate(f: ca.Function, point: np.ndarray) -> float:
    return float(f(np.asarray(point, dtype=float)))


# --------------------------------------------------------------------------------------------------
# Every supported node
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """One supported node inside a small expression."""

    name: str
    expr: sp.Basic
    symbols: tuple[sp.Symbol, ...] = (x,)
    sample: Sampler = field(default=box(-3.0, 3.0))
    #: Exact points at and around the switch of a non-smooth node.
    switch: tuple[tuple[float, ...], ...] = ()
    #: False where SymPy cannot differentiate (floor, ceiling, a symbolic Heaviside value at 0).
    differentiable: bool = True


def exact_float(value: float) -> sp.Float:
    """A 30-digit SymPy Float holding exactly the double ``value``."""
    return sp.Float(value, 30)


TINY = 5e-324  # the smallest subnormal: sign and Heaviside must already switch there

CASES = [
    # Arithmetic.
    Case("Add", x + y - z + 3, (x, y, z)),
    Case("Mul", 2 * x * y * z, (x, y, z)),
    Case("Mul_division", x * y / z**3, (x, y, z), signed(0.5, 2.0)),
    Case("Mul_division_several_factors", -3 * x / (7 * y * z**2), (x, y, z), signed(0.5, 2.0)),
    Case("Mul_rational_coefficient", x / 3 - 5 * y / 7, (x, y)),
    Case("Mul_negative_half_power", x / sp.sqrt(y), (x, y), box(0.1, 4.0)),
    # Integer powers, both signs (x**2 -> sq, others constpow / reciprocal).
    Case("Pow_2", x**2),
    Case("Pow_3", x**3),
    Case("Pow_7", x**7),
    Case("Pow_12", x**12, sample=box(-1.5, 1.5)),
    Case("Pow_minus1", 1 / x, sample=signed(0.2, 3.0)),
    Case("Pow_minus2", x**-2 + y, (x, y), signed(0.2, 3.0)),
    Case("Pow_minus5", x**-5 + y, (x, y), signed(0.5, 3.0)),
    # Half-integer powers (sqrt and friends), on x > 0.
    Case("Pow_half_sqrt", sp.sqrt(x), sample=box(0.01, 9.0)),
    Case("Pow_minus_half", x ** sp.Rational(-1, 2) + y, (x, y), box(0.01, 9.0)),
    Case("Pow_three_halves", x ** sp.Rational(3, 2), sample=box(0.0, 9.0)),
    Case("Pow_minus_five_halves", x ** sp.Rational(-5, 2) + y, (x, y), box(0.1, 9.0)),
    Case("Pow_seven_halves", sp.sqrt(x) ** 7, sample=box(0.0, 4.0)),
    # General rational and real exponents (casadi power), on x > 0.
    Case("Pow_third", sp.cbrt(x), sample=box(0.01, 9.0)),
    Case("Pow_minus_two_thirds", x ** sp.Rational(-2, 3) + y, (x, y), box(0.01, 9.0)),
    Case("Pow_seven_fifths", x ** sp.Rational(7, 5), sample=box(0.0, 9.0)),
    Case("Pow_float", x ** exact_float(2.5) + x ** exact_float(-0.3), sample=box(0.01, 9.0)),
    Case("Pow_float_integral", x ** exact_float(2.0)),  # negative bases too: SymPy and CasADi both give x*x
    Case("Pow_symbolic_exponent", x**y, (x, y), box(0.1, 3.0)),
    Case("Pow_symbolic_constant_base", 2**x + sp.pi**y, (x, y)),
    # Atoms.
    Case("Symbol", x),
    Case("Integer", x + 7),
    Case("Rational", sp.Rational(2, 7) * x + sp.Rational(-1, 3)),
    Case("Float", exact_float(1.25) * x + exact_float(0.1)),
    Case("NumberSymbol_pi_E", sp.pi * x + sp.E),
    Case("NumberSymbol_others", x + sp.GoldenRatio + sp.EulerGamma + sp.Catalan),
    # Elementary functions.
    Case("sin", sp.sin(x), sample=box(-7.0, 7.0)),
    Case("cos", sp.cos(x), sample=box(-7.0, 7.0)),
    Case("tan", sp.tan(x), sample=box(-1.4, 1.4)),
    Case("asin", sp.asin(x), sample=box(-0.99, 0.99)),
    Case("acos", sp.acos(x), sample=box(-0.99, 0.99)),
    Case("atan", sp.atan(x), sample=box(-10.0, 10.0)),
    Case("atan2_all_quadrants", sp.atan2(y, x), (x, y), signed(0.1, 3.0)),
    Case("sinh", sp.sinh(x)),
    Case("cosh", sp.cosh(x)),
    Case("tanh", sp.tanh(x)),
    Case("asinh", sp.asinh(x), sample=box(-10.0, 10.0)),
    Case("acosh", sp.acosh(x), sample=box(1.01, 10.0)),
    Case("atanh", sp.atanh(x), sample=box(-0.99, 0.99)),
    Case("exp", sp.exp(x), sample=box(-5.0, 5.0)),
    Case("log", sp.log(x), sample=box(0.01, 100.0)),
    Case("log_base", sp.log(x, 10), sample=box(0.01, 100.0)),
    Case("erf", sp.erf(x)),
    # Non-smooth nodes: random points on both sides, plus the switch itself.
    Case("Abs", sp.Abs(x), switch=((0.0,), (TINY,), (-TINY,), (1.0,), (-1.0,))),
    Case("sign", sp.sign(x) * y, (x, y), switch=((0.0, 2.0), (TINY, 2.0), (-TINY, 2.0), (-3.0, 2.0))),
    Case(
        "floor",
        sp.floor(x),
        sample=box(-5.0, 5.0),
        switch=((0.0,), (2.0,), (-2.0,), (-0.5,), (2.5,)),
        differentiable=False,
    ),
    Case(
        "ceiling", sp.ceiling(x), sample=box(-5.0, 5.0), switch=((0.0,), (2.0,), (-2.0,), (-0.5,)), differentiable=False
    ),
    Case("Min_2", sp.Min(x, y), (x, y), switch=((1.0, 1.0), (0.5, 1.0), (1.0, 0.5))),
    Case("Min_3", sp.Min(x, y, z**2), (x, y, z), switch=((1.0, 1.0, 1.0), (2.0, 3.0, 1.0))),
    Case("Max_2", sp.Max(x, 1 - y), (x, y), switch=((0.0, 1.0), (0.5, 0.0), (-1.0, 0.0))),
    Case("Max_4", sp.Max(x, y, z, w * y), (x, y, z, w), switch=((1.0, 1.0, 1.0, 1.0), (0.0, 2.0, 2.0, 1.0))),
    Case("Heaviside_default_half", sp.Heaviside(x - 1), switch=((1.0,), (0.0,), (2.0,))),
    Case("Heaviside_h0_0", sp.Heaviside(x, 0), switch=((0.0,), (TINY,), (-TINY,))),
    Case("Heaviside_h0_1", sp.Heaviside(x, 1), switch=((0.0,), (TINY,), (-TINY,))),
    Case(
        "Heaviside_h0_symbolic",
        sp.Heaviside(x, y),
        (x, y),
        switch=((0.0, 0.25), (0.0, -7.0), (1.0, 0.25)),
        differentiable=False,
    ),
    Case(
        "Piecewise",
        sp.Piecewise((x**2, x < 0), (sp.sqrt(x), x < 4), (2 + sp.log(x / 4), True)),
        sample=box(-3.0, 9.0),
        switch=((0.0,), (-TINY,), (4.0,), (-1.0,), (1.0,), (5.0,)),
    ),
    Case(
        "Piecewise_two_variables",
        sp.Piecewise((x * y, x > y), (x - y, sp.Eq(x, 2 * y)), (sp.cos(x + y), True)),
        (x, y),
        switch=((2.0, 1.0), (1.0, 1.0), (-2.0, -1.0), (0.0, 1.0)),
    ),
    # Relational conditions, each exactly at equality too.
    Case("StrictLessThan", sp.Piecewise((x, x < y), (y**2, True)), (x, y), switch=((1.0, 1.0),)),
    Case("LessThan", sp.Piecewise((x, x <= y), (y**2, True)), (x, y), switch=((1.0, 1.0),)),
    Case("StrictGreaterThan", sp.Piecewise((x, x > y), (y**2, True)), (x, y), switch=((1.0, 1.0),)),
    Case("GreaterThan", sp.Piecewise((x, x >= y), (y**2, True)), (x, y), switch=((1.0, 1.0),)),
    Case("Equality", sp.Piecewise((x, sp.Eq(x, y)), (y**2, True)), (x, y), switch=((1.0, 1.0), (1.0, 2.0))),
    Case("Unequality", sp.Piecewise((x, sp.Ne(x, y)), (y**2, True)), (x, y), switch=((1.0, 1.0), (1.0, 2.0))),
    # Boolean connectives.
    Case(
        "And",
        sp.Piecewise((x + y, sp.And(x > 0, y > 0, x < 2 * y)), (x - y, True)),
        (x, y),
        switch=((0.0, 1.0), (1.0, 1.0), (2.0, 1.0)),
    ),
    Case(
        "Or",
        sp.Piecewise((x + y, sp.Or(x > 1, y > 1, sp.Eq(x, y))), (x - y, True)),
        (x, y),
        switch=((1.0, 1.0), (0.5, 0.5), (0.5, 0.25)),
    ),
    Case(
        "Not",
        sp.Piecewise((x + y, sp.Not(sp.And(x > 0, y > 0))), (x * y, True)),
        (x, y),
        switch=((0.0, 1.0), (1.0, 1.0)),
    ),
    Case(
        "Not_symbol",
        sp.Piecewise((x, sp.Not(b)), (2 * x, True)),
        (x, b),
        switch=((3.0, 0.0), (3.0, 1.0)),
        differentiable=False,
    ),
]
CASE_IDS = [case.name for case in CASES]


def _points(case: Case, seed_offset: int) -> np.ndarray:
    rng = np.random.default_rng(20_240_611 + seed_offset)
    points = case.sample(rng, len(case.symbols))
    if b in case.symbols:  # a boolean input takes 0/1 values
        column = case.symbols.index(b)
        points[:, column] = rng.integers(0, 2, size=N_POINTS)
    return points


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_values_match_sympy(case: Case) -> None:
    # Reference: SymPy evalf(30) at the exact point; tolerance 1e-12 relative/absolute.
    f = scalar_function(case.expr, case.symbols)
    for point in _points(case, CASES.index(case)):
        want = reference(case.expr, case.symbols, point)
        assert_close(evaluate(f, point), want, VALUE_TOL, f"{case.name} at {point}")


@pytest.mark.parametrize("case", [c for c in CASES if c.switch], ids=[c.name for c in CASES if c.switch])
def test_values_at_switch_points(case: Case) -> None:
    # Reference: SymPy evalf(30) exactly at (and next to) the switch; tolerance 1e-12.
    f = scalar_function(case.expr, case.symbols)
    for point in case.switch:
        want = reference(case.expr, case.symbols, np.asarray(point))
        assert_close(evaluate(f, point), want, VALUE_TOL, f"{case.name} at {point}")


@pytest.mark.parametrize(
    "case", [c for c in CASES if c.differentiable], ids=[c.name for c in CASES if c.differentiable]
)
def test_first_derivatives_match_sympy_diff(case: Case) -> None:
    # Reference: sympy.diff of the expression, evaluated with evalf(30); casadi.jacobian of the
    # translation; random points (almost surely away from kinks); tolerance 1e-10.
    v = ca.SX.sym("v", len(case.symbols))
    (value,) = translate([case.expr], dict(zip(case.symbols, ca.vertsplit(v), strict=True)))
    jac = ca.Function("dfdv", [v], [ca.jacobian(value, v)])
    gradient = [sp.diff(case.expr, s) for s in case.symbols]
    for point in _points(case, 1000 + CASES.index(case)):
        got = np.asarray(jac(point)).ravel()
        for k, derivative in enumerate(gradient):
            want = reference(derivative, case.symbols, point)
            assert_close(got[k], want, DERIVATIVE_TOL, f"d{case.name}/d{case.symbols[k]} at {point}")


# --------------------------------------------------------------------------------------------------
# Piecewise: both evaluated branches, NaN in the branch not taken, short circuit
# --------------------------------------------------------------------------------------------------

NAN_BRANCH_CASES = [
    # (expr, points): the branch not taken is nan/inf there (sqrt, log, 1/x of x <= 0).
    (sp.Piecewise((sp.sqrt(x), x > 0), (-x, True)), (-2.0, -1.0, -TINY, 0.0, 0.25, 4.0)),
    (sp.Piecewise((sp.log(x) * y, x > 0), (x**2 * y, True)), (-2.0, -0.5, 0.0, 0.5, 3.0)),
    (sp.Piecewise((x**2, x <= 0), (1 / x + sp.sqrt(x), True)), (-3.0, -TINY, 0.0, 0.5, 2.0)),
    (sp.Heaviside(x) * sp.sqrt(sp.Max(x, 0)) + sp.Piecewise((sp.acos(x), x < 1), (0, True)), (0.5, 2.0, 3.0)),
]


@pytest.mark.parametrize(("expr", "xs"), NAN_BRANCH_CASES, ids=[str(e) for e, _ in NAN_BRANCH_CASES])
def test_piecewise_nan_in_dead_branch_does_not_leak(expr: sp.Basic, xs: tuple[float, ...]) -> None:
    # Reference: SymPy evalf(30) of the expression and of sympy.diff; the derivative is checked in
    # forward mode (jtimes), reverse mode (jtimes, tr=True) and with casadi.jacobian. Tolerance 1e-12
    # for values, 1e-10 for derivatives. At the switch both sides use the branch that is taken.
    v = ca.SX.sym("v", 2)
    (value,) = translate([expr], {x: v[0], y: v[1]})
    seed = ca.DM([1.0, 0.0])
    f = ca.Function(
        "f",
        [v],
        [value, ca.jtimes(value, v, seed), ca.jtimes(value, v, ca.DM(1.0), True)[0], ca.jacobian(value, v)[0]],
    )
    dexpr = sp.diff(expr, x)
    for xv in xs:
        point = np.array([xv, 1.5])
        got_value, forward, reverse, jacobian = (float(out) for out in f(point))
        assert_close(got_value, reference(expr, (x, y), point), VALUE_TOL, f"{expr} at x={xv}")
        want = reference(dexpr, (x, y), point)  # branchwise derivative, also exactly at the switch
        for mode, got in (("forward", forward), ("reverse", reverse), ("jacobian", jacobian)):
            assert math.isfinite(got), f"{mode} derivative of {expr} at x={xv} is {got}"
            assert_close(got, want, DERIVATIVE_TOL, f"{mode} derivative of {expr} at x={xv}")


def test_short_circuit_flag_is_a_no_op_for_sx() -> None:
    # The module documents that if_else(c, a, b, True) only matters for MX: for SX both forms are the
    # same expression (if_else_zero(c, a) + if_else_zero(!c, b)).
    t = ca.SX.sym("t")
    plain = ca.if_else(t > 0, ca.sqrt(t), -t)
    short = ca.if_else(t > 0, ca.sqrt(t), -t, True)
    assert str(plain) == str(short)
    assert ca.Function("p", [t], [plain]).n_instructions() == ca.Function("s", [t], [short]).n_instructions()


def test_piecewise_branch_order_first_true_wins() -> None:
    # Overlapping conditions: SymPy takes the first branch whose condition holds; so must CasADi.
    expr = sp.Piecewise((1, x > 0), (2, x > -1), (3, True), evaluate=False)
    assert len(expr.args) == 3
    f = scalar_function(expr, (x,))
    for xv in (2.0, 0.0, -0.5, -1.0, -2.0):
        assert evaluate(f, [xv]) == reference(expr, (x,), np.array([xv]))


# --------------------------------------------------------------------------------------------------
# Hypothesis: exact nodes at arbitrary doubles (zero, subnormals, huge values included)
# --------------------------------------------------------------------------------------------------

_MINMAX = {n: sp.symbols(f"m0:{n}", real=True) for n in range(1, 7)}
_MIN_F = {n: scalar_function(sp.Min(*s), s) for n, s in _MINMAX.items()}
_MAX_F = {n: scalar_function(sp.Max(*s), s) for n, s in _MINMAX.items()}
_EXACT_F = make_function(
    "exact",
    [("v", [x])],
    [
        ("sign", [sp.sign(x)]),
        ("abs", [sp.Abs(x)]),
        ("heaviside", [sp.Heaviside(x)]),
        ("floor", [sp.floor(x)]),
        ("ceiling", [sp.ceiling(x)]),
    ],
)
finite = st.floats(allow_nan=False, allow_infinity=False)


@settings(max_examples=150, deadline=None)
@given(st.lists(finite, min_size=1, max_size=6))
def test_min_max_any_arity_hypothesis(values: list[float]) -> None:
    # Reference: SymPy Min/Max of the exact Rationals; the result is one of the inputs, so exact equality.
    n = len(values)
    exact = [sp.Rational(v) for v in values]
    assert evaluate(_MIN_F[n], values) == float(sp.Min(*exact))
    assert evaluate(_MAX_F[n], values) == float(sp.Max(*exact))


@settings(max_examples=150, deadline=None)
@given(st.one_of(finite, st.sampled_from([0.0, -0.0, TINY, -TINY, 1.0, -1.0, 2.5, -2.5])))
def test_sign_abs_heaviside_floor_hypothesis(value: float) -> None:
    # Reference: SymPy sign/Abs/Heaviside/floor/ceiling of the exact Rational; exact equality.
    r = sp.Rational(value)
    got = [float(out) for out in _EXACT_F(value)]
    want = [float(sp.sign(r)), float(abs(r)), float(sp.Heaviside(r)), float(sp.floor(r)), float(sp.ceiling(r))]
    assert got == want


# --------------------------------------------------------------------------------------------------
# CSE
# --------------------------------------------------------------------------------------------------

phi, theta, psi = sp.symbols("phi theta psi", real=True)


def _rotation_model() -> tuple[sp.Matrix, sp.Matrix]:
    """The 3x3 rotation R = Rz(psi) Ry(theta) Rx(phi), and R applied to a rational-function vector."""
    c, s = sp.cos, sp.sin
    rx = sp.Matrix([[1, 0, 0], [0, c(phi), -s(phi)], [0, s(phi), c(phi)]])
    ry = sp.Matrix([[c(theta), 0, s(theta)], [0, 1, 0], [-s(theta), 0, c(theta)]])
    rz = sp.Matrix([[c(psi), -s(psi), 0], [s(psi), c(psi), 0], [0, 0, 1]])
    rotation = rz * ry * rx
    rational = sp.Matrix(
        [
            (x**3 - 2 * x * y + 1) / (1 + x**2 + y**4),
            sp.sqrt(1 + x**2) / (2 + sp.sin(y) ** 2),
            sp.atan2(y, 1 + x**2) * sp.exp(-(x**2) / 3),
        ]
    )
    return rotation, rotation * rational + rotation.T * sp.Matrix([phi, theta, psi])


MODEL_SYMBOLS = (phi, theta, psi, x, y)


def _model_function(cse: bool) -> ca.Function:
    rotation, vector = _rotation_model()
    return make_function("model", [("q", MODEL_SYMBOLS)], [("R", rotation), ("v", vector)], cse=cse)


@pytest.mark.slow
def test_larger_expression_matches_sympy_at_50_points() -> None:
    # Reference: SymPy evalf(30) of every entry at 50 random points; tolerance 1e-12.
    rotation, vector = _rotation_model()
    f = _model_function(cse=True)
    rng = np.random.default_rng(7)
    points = rng.uniform(-np.pi, np.pi, size=(50, len(MODEL_SYMBOLS)))
    for point in points:
        got_r, got_v = (np.asarray(out) for out in f(point))
        assert got_r.shape == (3, 3)
        assert got_v.shape == (3, 1)
        for i, j in np.ndindex(3, 3):
            assert_close(got_r[i, j], reference(rotation[i, j], MODEL_SYMBOLS, point), VALUE_TOL, f"R[{i},{j}]")
        for i in range(3):
            assert_close(got_v[i, 0], reference(vector[i], MODEL_SYMBOLS, point), VALUE_TOL, f"v[{i}]")


def test_cse_on_and_off_agree() -> None:
    # Reference: the cse=False translation. sympy.cse regroups sums and products (x*y*z -> x0*z), so the
    # two can differ in the last bits: tolerance 1e-14 relative/absolute.
    with_cse, without = _model_function(cse=True), _model_function(cse=False)
    rng = np.random.default_rng(11)
    for point in rng.uniform(-3.0, 3.0, size=(30, len(MODEL_SYMBOLS))):
        for a, c in zip(with_cse(point), without(point), strict=True):
            np.testing.assert_allclose(np.asarray(a), np.asarray(c), rtol=1e-14, atol=1e-14)
    for case in CASES:
        f_on, f_off = scalar_function(case.expr, case.symbols, True), scalar_function(case.expr, case.symbols, False)
        for point in _points(case, 2000 + CASES.index(case))[:5]:
            np.testing.assert_allclose(evaluate(f_on, point), evaluate(f_off, point), rtol=1e-14, atol=1e-14)


def test_cse_shares_work() -> None:
    # A heavy factor h = sin(x) cos(y) exp(z) log(w) is not a sub-tree of the flattened products x*h and
    # y*h, so only sympy.cse can share the product; the number of instructions must drop.
    heavy = sp.sin(x) * sp.cos(y) * sp.exp(z) * sp.log(w)
    exprs = [x * heavy, y * heavy, (x + y + z + w + 1) ** 3, sp.sin(x + y + z + w)]
    inputs = [("v", (x, y, z, w))]
    with_cse = make_function("f", inputs, [("out", exprs)], cse=True)
    without = make_function("f", inputs, [("out", exprs)], cse=False)
    assert with_cse.n_instructions() < without.n_instructions()
    point = [0.3, -1.2, 0.7, 2.5]
    np.testing.assert_allclose(np.asarray(with_cse(point)), np.asarray(without(point)), rtol=1e-14, atol=0)


def test_equal_subtrees_built_once_without_cse() -> None:
    # With cse=False the walk still caches on the SymPy expression: sin(x + y) is built once, exactly as
    # in a hand-written CasADi expression that reuses it.
    expr = sp.sin(x + y) ** 2 + sp.cos(sp.sin(x + y)) * sp.sin(x + y)
    f = make_function("f", [("v", (x, y))], [("out", [expr])], cse=False)
    v = ca.SX.sym("v", 2)
    s = ca.sin(v[0] + v[1])
    hand = ca.Function("hand", [v], [s**2 + ca.cos(s) * s])
    assert f.n_instructions() == hand.n_instructions()
    assert float(f([0.4, 0.9])) == pytest.approx(float(hand([0.4, 0.9])), rel=1e-15)


# --------------------------------------------------------------------------------------------------
# make_function: shapes and names; translate: inputs and outputs
# --------------------------------------------------------------------------------------------------


def test_make_function_shapes_and_names() -> None:
    # Reference: the SymPy matrix entries evaluated with evalf(30); tolerance 1e-12.
    matrix = sp.Matrix([[x, 0, y**2], [sp.sin(z), x * y, 1]])
    f = make_function(
        "shapes",
        [("first", [x, y]), ("second", sp.Matrix([z])), ("empty", [])],
        [("M", matrix), ("col", [x + z, 2, x * y * z]), ("scalar", sp.cos(x))],
    )
    assert f.name() == "shapes"
    assert f.name_in() == ["first", "second", "empty"]
    assert f.name_out() == ["M", "col", "scalar"]
    assert [f.size_in(i) for i in range(3)] == [(2, 1), (1, 1), (0, 1)]
    assert [f.size_out(i) for i in range(3)] == [(2, 3), (3, 1), (1, 1)]
    assert all(f.sparsity_out(i).is_dense() for i in range(3))
    point = (0.3, -0.8, 1.7)
    out = f(first=[point[0], point[1]], second=point[2], empty=ca.DM(0, 1))
    got = np.asarray(out["M"])
    for (i, j), _ in np.ndenumerate(got):
        assert_close(got[i, j], reference(matrix[i, j], (x, y, z), np.asarray(point)), VALUE_TOL, f"M[{i},{j}]")
    np.testing.assert_allclose(np.asarray(out["col"]).ravel(), [0.3 + 1.7, 2.0, 0.3 * -0.8 * 1.7], rtol=1e-15)
    assert_close(float(out["scalar"]), math.cos(0.3), VALUE_TOL, "scalar")


def test_translate_matrix_row_major_and_substitution() -> None:
    # The mapping substitutes whole SX expressions, and a Matrix is flattened row-major.
    t = ca.SX.sym("t")
    out = translate(sp.Matrix([[x, y], [x * y, x - y]]), {x: 2 * t, y: t + 1})
    assert len(out) == 4
    f = ca.Function("f", [t], out)
    assert [float(v) for v in f(3.0)] == [6.0, 4.0, 24.0, 2.0]
    assert translate([], {}) == []


def test_translate_constants_booleans_and_infinities() -> None:
    t = ca.SX.sym("t")
    out = translate([sp.true, sp.false, x > 0, sp.oo, -sp.oo, sp.nan, 3, 0.5, sp.pi], {x: t})
    values = [float(v) for v in ca.Function("f", [t], out)(1.0)]
    assert values[:5] == [1.0, 0.0, 1.0, math.inf, -math.inf]
    assert math.isnan(values[5])
    assert values[6:] == [3.0, 0.5, math.pi]


def test_deep_tree_without_recursion() -> None:
    # A 2000-level chain e_k = sin(e_{k-1}) + 1/(k+2) (built unevaluated; SymPy itself cannot build it
    # evaluated). Reference: the same recurrence in Python floats with math.sin; tolerance 1e-12.
    depth = 2000
    expr = x
    want = 0.3
    for k in range(depth):
        expr = sp.Add(sp.sin(expr, evaluate=False), sp.Rational(1, k + 2), evaluate=False)
        want = math.sin(want) + 1.0 / (k + 2)
    f = make_function("deep", [("x", [x])], [("out", [expr])], cse=False)
    assert_close(float(f(0.3)), want, VALUE_TOL, "deep chain")
    # sympy.cse is recursive: translate falls back to structural sharing with a RuntimeWarning.
    with pytest.warns(RuntimeWarning, match="recursion limit"):
        g = make_function("deep", [("x", [x])], [("out", [expr])], cse=True)
    assert float(g(0.3)) == float(f(0.3))


# --------------------------------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------------------------------

f_undef = sp.Function("f")

UNSUPPORTED = [
    (sp.gamma(x), "gamma"),
    (sp.zeta(x), "zeta"),
    (sp.besselj(0, x), "besselj"),
    (f_undef(x), "f"),
    (sp.Derivative(f_undef(x), x), "Derivative"),
    (sp.Integral(sp.exp(-(z**2)), (z, 0, x)), "Integral"),
    (sp.I * x, "ImaginaryUnit"),
    (sp.zoo, "ComplexInfinity"),
    (sp.Piecewise((1, sp.Xor(x > 0, y > 0)), (0, True)), "Xor"),
    (sp.Piecewise((x, x > 0), (-x, x < 0)), "Piecewise"),  # no (expr, True) fallback
    (sp.sin(sp.gamma(x)) + 1, "gamma"),  # nested below supported nodes
]


@pytest.mark.parametrize(("expr", "cls_name"), UNSUPPORTED, ids=[name for _, name in UNSUPPORTED])
@pytest.mark.parametrize("cse", [True, False])
def test_unsupported_nodes_raise(expr: sp.Basic, cls_name: str, cse: bool) -> None:
    mapping = {s: ca.SX.sym(s.name) for s in (x, y, z)}
    with pytest.raises(UnsupportedExpressionError, match=rf"\b{cls_name}\b") as info:
        translate([expr], mapping, cse=cse)
    assert isinstance(info.value, TypeError)


def test_piecewise_without_fallback_message() -> None:
    with pytest.raises(UnsupportedExpressionError, match="True"):
        translate([sp.Piecewise((x, x > 0), (-x, x < 0))], {x: ca.SX.sym("x")})


def test_missing_symbol_raises_value_error_naming_it() -> None:
    with pytest.raises(ValueError, match="'y'"):
        translate([x + sp.sin(y)], {x: ca.SX.sym("x")})
    with pytest.raises(ValueError, match="'z'"):
        make_function("f", [("v", [x, y])], [("out", [x * y * z])])


def test_bad_arguments_raise() -> None:
    with pytest.raises(TypeError, match="scalar"):
        translate([x], {x: ca.SX.sym("v", 2)})
    with pytest.raises(TypeError, match="Symbol"):
        translate([x], {sp.sin(x): ca.SX.sym("v")})
    with pytest.raises(TypeError, match="scalar SymPy"):
        translate([sp.Matrix([x, y])], {x: ca.SX.sym("x"), y: ca.SX.sym("y")})
    with pytest.raises(ValueError, match="duplicate input"):
        make_function("f", [("v", [x]), ("v", [y])], [("out", [x])])
    with pytest.raises(ValueError, match="more than one input"):
        make_function("f", [("v", [x]), ("u", [x])], [("out", [x])])
