"""Translate SymPy expressions into CasADi ``SX`` expressions.

``sympy.lambdify`` with a CasADi module map breaks on ``Piecewise``, ``sign`` and ``Heaviside`` and
silently turns unknown functions into Python calls. This module instead walks the SymPy expression tree
itself (iteratively, so deep trees do not hit Python's recursion limit), maps every node through one
dispatch table (:data:`_BUILDERS`) and raises :class:`UnsupportedExpressionError` on any node it does not
know. Nothing is translated by guesswork.

Supported nodes
---------------
* ``Add``, ``Mul`` (a factor with a negative numeric exponent and the denominator of a rational
  coefficient become one division, so ``x/y`` is ``x/y`` and ``x/3`` is ``x/3``, not ``x*(1/y)``).
* ``Pow``: integer exponents through ``casadi.constpow`` (CasADi expands them into ``sq`` and
  products; negative exponents are ``1/x**n``); half-integer exponents ``n/2`` as
  ``x**((n-1)/2) * sqrt(x)`` (``x**(1/2)`` is ``sqrt(x)``, ``x**(-1/2)`` is ``1/sqrt(x)``); any other
  numeric exponent through ``casadi.power`` with a constant (CasADi stores it as ``constpow``);
  a symbolic exponent through ``casadi.power``.
* ``Symbol`` (looked up in the mapping), ``Integer``, ``Rational``, ``Float``, ``NumberSymbol``
  (``pi``, ``E``, ``GoldenRatio``, ...), ``oo``, ``-oo`` and ``nan``.
* ``sin cos tan asin acos atan atan2 sinh cosh tanh asinh acosh atanh exp log erf``; ``sqrt`` is a
  ``Pow``; ``log(x, b)`` is already ``log(x)/log(b)`` in SymPy.
* ``Abs`` -> ``fabs``, ``sign`` -> ``sign`` (both give 0 at 0, as SymPy), ``floor``, ``ceiling``.
* ``Min``, ``Max`` with any number of arguments, folded with ``fmin`` / ``fmax``.
* ``Heaviside(x, h0)`` -> ``if_else(x > 0, 1, if_else(x == 0, h0, 0))``. SymPy 1.14 stores the default
  ``Heaviside(x)`` as ``Heaviside(x, 1/2)``, so the value at 0 is exactly SymPy's.
* ``Piecewise`` -> nested ``casadi.if_else`` in branch order; the last branch must have condition
  ``True`` and is the default. A ``Piecewise`` without a ``True`` fallback raises
  :class:`UnsupportedExpressionError` (it is undefined, ``nan`` in SymPy, where no condition holds; we
  refuse rather than invent a value). Fold or rewrite it first, e.g. replace the last condition by
  ``True`` when the conditions are exhaustive.
* Conditions: ``<``, ``<=``, ``>``, ``>=``, ``Eq``, ``Ne``, ``And``, ``Or``, ``Not``, ``true``,
  ``false``. They translate to 0/1 valued ``SX``, so boolean outputs are allowed too.

Everything else (``gamma``, ``zeta``, undefined functions ``f(x)``, ``Derivative``, ``Integral``, ``I``,
``zoo``, ``Xor``, ...) raises :class:`UnsupportedExpressionError` naming the node's class.

Conventions and caveats
-----------------------
* All symbols are taken to be **real**. Where SymPy's principal value is complex (``sqrt`` or a
  fractional power of a negative number, ``log`` of a negative number, ``asin`` outside [-1, 1]) CasADi
  returns ``nan``; the translation is only faithful on the real domain.
* ``casadi.if_else(c, a, b)`` evaluates both branches. For ``SX`` CasADi builds it as
  ``if_else_zero(c, a) + if_else_zero(!c, b)``, and ``if_else_zero`` is a C ternary, so a ``nan``/``inf``
  in the branch not taken does not reach the value. The derivative rules of ``if_else_zero`` keep the
  mask on the derivative as well (checked in ``tests/test_to_casadi.py``, forward and reverse mode).
  The ``short_circuit=True`` flag (``casadi.if_else(c, a, b, True)``) only changes ``MX`` graphs (it
  builds a conditional call); for ``SX`` it gives the identical expression, so it is not used here. If
  these expressions are ever rebuilt in ``MX``, ``nan`` in a dead branch can poison derivatives there
  (``0 * nan``), and the short-circuit form is then the safe choice.
* ``Min``/``Max`` follow C ``fmin``/``fmax``: a ``nan`` argument is ignored rather than propagated.
* Floats are converted to double precision; ``Rational`` coefficients become ``p / q`` with both parts
  exact doubles when they fit.
* With ``cse=True`` the expressions are regrouped by ``sympy.cse`` (e.g. ``x*y*z`` may become
  ``x0*z`` with ``x0 = x*y``), so results can differ from ``cse=False`` in the last bits.
* Structurally equal sub-trees are built once even with ``cse=False`` (the walk caches on the SymPy
  expression). The walk itself is iterative and handles any depth, but ``sympy.cse`` is recursive: if it
  hits the recursion limit (depth of a few hundred nested nodes, deeper than SymPy can even build with
  evaluation on), :func:`translate` warns (``RuntimeWarning``) and continues without it.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence

import casadi as ca
import sympy as sp
from sympy.core.function import AppliedUndef
from sympy.core.numbers import Infinity, NaN, NegativeInfinity
from sympy.logic.boolalg import BooleanFalse, BooleanTrue

__all__ = ["UnsupportedExpressionError", "make_function", "translate"]

#: Longest sub-expression text shown in an error message.
_MAX_SHOWN = 300


class UnsupportedExpressionError(TypeError):
    """Raised for a SymPy node the translator does not map.

    The message names the node class and shows the offending sub-expression.
    """


# --------------------------------------------------------------------------------------------------
# Builders: each takes the SymPy node and the already translated children (see ``_children``).
# --------------------------------------------------------------------------------------------------

Builder = Callable[[sp.Basic, list[ca.SX]], ca.SX]


def _const(value: float) -> ca.SX:
    return ca.SX(float(value))


def _fold(op: Callable[[ca.SX, ca.SX], ca.SX], args: Sequence[ca.SX]) -> ca.SX:
    result = args[0]
    for arg in args[1:]:
        result = op(result, arg)
    return result


def _unary(fn: Callable[[ca.SX], ca.SX]) -> Builder:
    def build(_expr: sp.Basic, args: list[ca.SX]) -> ca.SX:
        (arg,) = args
        return fn(arg)

    return build


def _binary(fn: Callable[[ca.SX, ca.SX], ca.SX]) -> Builder:
    def build(_expr: sp.Basic, args: list[ca.SX]) -> ca.SX:
        lhs, rhs = args
        return fn(lhs, rhs)

    return build


def _variadic(fn: Callable[[ca.SX, ca.SX], ca.SX]) -> Builder:
    def build(_expr: sp.Basic, args: list[ca.SX]) -> ca.SX:
        return _fold(fn, args)

    return build


def _int_pow(base: ca.SX, n: int) -> ca.SX:
    """``base**n`` for a nonzero integer ``n``: ``constpow`` (CasADi expands it into ``sq`` and products)."""
    if n == 1:
        return base
    if n < 0:
        return 1 / _int_pow(base, -n)
    return ca.constpow(base, n)


def _half_pow(base: ca.SX, p: int) -> ca.SX:
    """``base**(p/2)`` for odd ``p``, as ``base**k * sqrt(base)`` with ``k = (|p| - 1)/2``."""
    k = (abs(p) - 1) // 2
    root = ca.sqrt(base) if k == 0 else _int_pow(base, k) * ca.sqrt(base)
    return root if p > 0 else 1 / root


def _is_numeric_exponent(exponent: sp.Basic) -> bool:
    return isinstance(exponent, (sp.Rational, sp.Float))


def _build_pow(expr: sp.Basic, args: list[ca.SX]) -> ca.SX:
    exponent = expr.exp
    if not _is_numeric_exponent(exponent):
        base, power = args
        return ca.power(base, power)
    (base,) = args
    if isinstance(exponent, sp.Integer):
        return _int_pow(base, int(exponent)) if exponent != 0 else _const(1.0)
    if isinstance(exponent, sp.Rational) and exponent.q == 2:
        return _half_pow(base, int(exponent.p))
    return ca.power(base, float(exponent))


def _split_mul(expr: sp.Mul) -> tuple[list[sp.Basic], list[sp.Basic]]:
    """Numerator and denominator factors of a product.

    A factor ``b**e`` with a negative numeric ``e`` goes to the denominator as ``b**(-e)``, and a rational
    coefficient ``p/q`` contributes ``p`` (unless 1) and ``q``, so that ``x/y`` becomes one division.
    """
    numerator: list[sp.Basic] = []
    denominator: list[sp.Basic] = []
    for factor in expr.args:
        if isinstance(factor, sp.Rational) and factor.q != 1:
            if factor.p != 1:
                numerator.append(sp.Integer(factor.p))
            denominator.append(sp.Integer(factor.q))
        elif isinstance(factor, sp.Pow) and _is_numeric_exponent(factor.exp) and factor.exp.is_negative:
            denominator.append(sp.Pow(factor.base, -factor.exp))
        else:
            numerator.append(factor)
    return numerator, denominator


def _product(args: Sequence[ca.SX]) -> ca.SX:
    return _fold(lambda a, b: a * b, args) if args else _const(1.0)


def _build_mul(expr: sp.Basic, args: list[ca.SX]) -> ca.SX:
    # ``_children`` hands over the numerator factors, then the denominator factors.
    n_num = len(_split_mul(expr)[0])
    numerator, denominator = args[:n_num], args[n_num:]
    return _product(numerator) / _product(denominator) if denominator else _product(numerator)


def _build_heaviside(expr: sp.Basic, args: list[ca.SX]) -> ca.SX:
    arg, h0 = args  # SymPy >= 1.9 always stores H0 (default 1/2) as the second argument
    return ca.if_else(ca.gt(arg, 0), _const(1.0), ca.if_else(ca.eq(arg, 0), h0, _const(0.0)))


def _build_piecewise(_expr: sp.Basic, args: list[ca.SX]) -> ca.SX:
    # Children are flattened as [e1, c1, e2, c2, ..., en, cn]; ``_check_node`` ensured cn is True.
    values, conditions = args[0::2], args[1::2]
    result = values[-1]
    for value, condition in zip(reversed(values[:-1]), reversed(conditions[:-1]), strict=True):
        result = ca.if_else(condition, value, result)
    return result


def _constant(value: float) -> Builder:
    def build(_expr: sp.Basic, _args: list[ca.SX]) -> ca.SX:
        return _const(value)

    return build


def _number(expr: sp.Basic, _args: list[ca.SX]) -> ca.SX:
    return _const(float(expr))


#: The dispatch table: exact SymPy class -> CasADi builder.
_BUILDERS: dict[type, Builder] = {
    sp.Add: _variadic(lambda a, b: a + b),
    sp.Mul: _build_mul,
    sp.Pow: _build_pow,
    sp.sin: _unary(ca.sin),
    sp.cos: _unary(ca.cos),
    sp.tan: _unary(ca.tan),
    sp.asin: _unary(ca.asin),
    sp.acos: _unary(ca.acos),
    sp.atan: _unary(ca.atan),
    sp.atan2: _binary(ca.atan2),  # both atan2(y, x)
    sp.sinh: _unary(ca.sinh),
    sp.cosh: _unary(ca.cosh),
    sp.tanh: _unary(ca.tanh),
    sp.asinh: _unary(ca.asinh),
    sp.acosh: _unary(ca.acosh),
    sp.atanh: _unary(ca.atanh),
    sp.exp: _unary(ca.exp),
    sp.log: _unary(ca.log),
    sp.erf: _unary(ca.erf),
    sp.Abs: _unary(ca.fabs),
    sp.sign: _unary(ca.sign),
    sp.floor: _unary(ca.floor),
    sp.ceiling: _unary(ca.ceil),
    sp.Min: _variadic(ca.fmin),
    sp.Max: _variadic(ca.fmax),
    sp.Heaviside: _build_heaviside,
    sp.Piecewise: _build_piecewise,
    sp.StrictLessThan: _binary(ca.lt),
    sp.LessThan: _binary(ca.le),
    sp.StrictGreaterThan: _binary(ca.gt),
    sp.GreaterThan: _binary(ca.ge),
    sp.Equality: _binary(ca.eq),
    sp.Unequality: _binary(ca.ne),
    sp.And: _variadic(ca.logic_and),
    sp.Or: _variadic(ca.logic_or),
    sp.Not: _unary(ca.logic_not),
    BooleanTrue: _constant(1.0),
    BooleanFalse: _constant(0.0),
    Infinity: _constant(math.inf),
    NegativeInfinity: _constant(-math.inf),
    NaN: _constant(math.nan),
}

#: Families matched with ``isinstance`` (every subclass is a plain real number): Integer, Zero, One,
#: Half, ... are Rationals; Pi, Exp1, GoldenRatio, EulerGamma, Catalan are NumberSymbols.
_NUMBER_FAMILIES: tuple[type, ...] = (sp.Rational, sp.Float, sp.NumberSymbol)


def _builder_for(expr: sp.Basic) -> Builder:
    builder = _BUILDERS.get(type(expr))
    if builder is not None:
        return builder
    if isinstance(expr, _NUMBER_FAMILIES):
        return _number
    raise _unsupported(expr)


def _shown(expr: sp.Basic) -> str:
    try:
        text = str(expr)
    except RecursionError:  # absurdly deep trees
        text = f"<{type(expr).__name__} too deep to print>"
    return text if len(text) <= _MAX_SHOWN else text[: _MAX_SHOWN - 3] + "..."


def _unsupported(expr: sp.Basic, reason: str = "") -> UnsupportedExpressionError:
    if not reason and isinstance(expr, AppliedUndef):
        reason = "undefined function"
    detail = f" ({reason})" if reason else ""
    return UnsupportedExpressionError(
        f"cannot translate SymPy node {type(expr).__name__}{detail} to CasADi: {_shown(expr)}"
    )


# --------------------------------------------------------------------------------------------------
# Tree walk
# --------------------------------------------------------------------------------------------------


def _children(expr: sp.Basic) -> tuple[sp.Basic, ...]:
    """The operands translated before ``expr`` and handed to its builder, in order."""
    if isinstance(expr, sp.Symbol) or not expr.args:
        return ()
    if isinstance(expr, sp.Piecewise):
        return tuple(part for pair in expr.args for part in pair.args)
    if isinstance(expr, sp.Pow) and _is_numeric_exponent(expr.exp):
        return (expr.base,)
    if isinstance(expr, sp.Mul):
        numerator, denominator = _split_mul(expr)
        return (*numerator, *denominator)
    return expr.args


def _check_node(expr: sp.Basic, known: Mapping[sp.Basic, ca.SX]) -> None:
    """Raise if ``expr`` (one node, children not included) cannot be translated."""
    if isinstance(expr, sp.Symbol):
        if expr not in known:
            raise ValueError(f"free symbol {expr.name!r} is not in the mapping")
        return
    _builder_for(expr)
    if isinstance(expr, sp.Piecewise) and expr.args[-1].cond is not sp.true:
        raise _unsupported(expr, "no (expr, True) fallback branch; undefined where no condition holds")


def _nodes(roots: Iterable[sp.Basic]) -> Iterable[sp.Basic]:
    """Every distinct node under ``roots`` in pre-order, without recursion."""
    seen: set[sp.Basic] = set()
    stack = list(reversed(list(roots)))
    while stack:
        node = stack.pop()
        if node in seen:
            continue
        seen.add(node)
        yield node
        stack.extend(reversed(_children(node)))


def _build(root: sp.Basic, cache: dict[sp.Basic, ca.SX]) -> ca.SX:
    """Translate ``root`` with an iterative post-order walk, filling ``cache`` (SymPy node -> SX)."""
    pending: dict[sp.Basic, tuple[sp.Basic, ...]] = {}
    stack = [root]
    while stack:
        node = stack[-1]
        if node in cache:
            stack.pop()
            continue
        kids = pending.get(node)
        if kids is None:
            kids = pending[node] = _children(node)
            missing = [kid for kid in kids if kid not in cache]
            if missing:
                stack.extend(reversed(missing))
                continue
        stack.pop()
        del pending[node]
        cache[node] = _builder_for(node)(node, [cache[kid] for kid in kids])
    return cache[root]


def _flatten(exprs: sp.MatrixBase | sp.Basic | Iterable[object]) -> list[sp.Basic]:
    if isinstance(exprs, sp.MatrixBase):
        items: Iterable[object] = list(exprs)  # row-major
    elif isinstance(exprs, sp.Basic):
        items = [exprs]
    else:
        items = exprs
    flat = []
    for item in items:
        expr = sp.sympify(item, strict=True)
        if isinstance(expr, sp.MatrixBase) or not isinstance(expr, sp.Basic):
            raise TypeError(f"expected scalar SymPy expressions, got {type(item).__name__}: {item!r}")
        flat.append(expr)
    return flat


def _as_scalar_sx(symbol: sp.Symbol, value: object) -> ca.SX:
    if not isinstance(symbol, sp.Symbol):
        raise TypeError(f"mapping keys must be sympy Symbols, got {type(symbol).__name__}: {symbol!r}")
    try:
        sx = ca.SX(value)
    except (NotImplementedError, TypeError, RuntimeError) as exc:
        raise TypeError(f"mapping[{symbol}] is not convertible to casadi.SX: {value!r}") from exc
    if sx.shape != (1, 1):
        raise TypeError(f"mapping[{symbol}] must be a scalar SX, got shape {sx.shape}")
    return sx


# --------------------------------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------------------------------


def translate(
    exprs: sp.MatrixBase | Sequence[sp.Basic],
    mapping: Mapping[sp.Symbol, ca.SX],
    *,
    cse: bool = True,
) -> list[ca.SX]:
    """Translate SymPy expressions into CasADi ``SX`` scalars.

    Parameters
    ----------
    exprs : sympy.Matrix or sequence of sympy.Expr
        The expressions. A matrix is flattened row-major. Plain numbers and booleans are sympified; a
        single SymPy expression is treated as a one-element sequence.
    mapping : Mapping[sympy.Symbol, casadi.SX]
        Value of every free symbol, each a scalar (1x1) ``SX`` (anything ``casadi.SX`` converts to a
        scalar is accepted, e.g. a float). Extra keys are ignored.
    cse : bool, default True
        Run ``sympy.cse`` over all expressions together first and build each shared sub-expression
        once. Structurally equal sub-trees are shared in any case.

    Returns
    -------
    list of casadi.SX
        One scalar ``SX`` per expression, in order.

    Raises
    ------
    ValueError
        A free symbol of ``exprs`` is missing from ``mapping`` (the message names it).
    UnsupportedExpressionError
        A node has no CasADi counterpart (the message names its class and shows it), or a ``Piecewise``
        has no ``(expr, True)`` fallback.
    TypeError
        An item of ``exprs`` is not a scalar expression, or a mapping entry is not a scalar.

    Notes
    -----
    All nodes are checked before ``sympy.cse`` runs, so errors show the original sub-expression. Missing
    symbols and unsupported nodes are reported in pre-order, the first one found wins.

    Examples
    --------
    >>> import casadi as ca, sympy as sp
    >>> x = sp.Symbol("x")
    >>> X = ca.SX.sym("x")
    >>> translate([sp.Piecewise((x**2, x < 0), (sp.sin(x), True))], {x: X})
    [SX(@1=(x<0), ((@1?sq(x):0)+((!@1)?sin(x):0)))]
    """
    flat = _flatten(exprs)
    cache: dict[sp.Basic, ca.SX] = {sym: _as_scalar_sx(sym, value) for sym, value in mapping.items()}
    for node in _nodes(flat):
        _check_node(node, cache)
    if not flat:
        return []
    if cse:
        try:
            replacements, reduced = sp.cse(flat, symbols=sp.numbered_symbols("_cse", cls=sp.Dummy))
        except RecursionError:
            warnings.warn(
                "sympy.cse hit the Python recursion limit on a very deep expression; translating without "
                "it (structurally equal sub-trees are still shared)",
                RuntimeWarning,
                stacklevel=2,
            )
        else:
            for symbol, sub_expr in replacements:
                cache[symbol] = _build(sub_expr, cache)
            flat = list(reduced)
    return [_build(expr, cache) for expr in flat]


def make_function(
    name: str,
    inputs: Sequence[tuple[str, Sequence[sp.Symbol]]],
    outputs: Sequence[tuple[str, sp.MatrixBase | Sequence[sp.Basic]]],
    *,
    cse: bool = True,
) -> ca.Function:
    """Build a ``casadi.Function`` from SymPy expressions.

    Parameters
    ----------
    name : str
        Name of the function.
    inputs : sequence of (str, sequence of sympy.Symbol)
        Each input becomes a column vector ``casadi.SX.sym(input_name, len(symbols))`` whose entry ``i``
        stands for ``symbols[i]``. A symbol may appear in one input only.
    outputs : sequence of (str, sympy.Matrix or sequence of sympy.Expr)
        A SymPy matrix of shape ``(r, c)`` becomes a dense ``SX`` of shape ``(r, c)``; a plain sequence
        becomes a dense column; a single expression becomes a 1x1 output.
    cse : bool, default True
        Passed to :func:`translate`, which sees all outputs together, so sub-expressions shared between
        outputs are built once.

    Returns
    -------
    casadi.Function
        ``casadi.Function(name, [...], [...], in_names, out_names)``.

    Raises
    ------
    ValueError
        Duplicate input or output names, a symbol in two inputs, or an output using a symbol that is in
        no input.
    UnsupportedExpressionError
        See :func:`translate`.
    """
    in_names = [in_name for in_name, _ in inputs]
    out_names = [out_name for out_name, _ in outputs]
    for kind, names in (("input", in_names), ("output", out_names)):
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"duplicate {kind} names: {duplicates}")

    mapping: dict[sp.Symbol, ca.SX] = {}
    in_syms = []
    for in_name, symbols in inputs:
        symbols = list(symbols)
        vector = ca.SX.sym(in_name, len(symbols))
        in_syms.append(vector)
        for i, symbol in enumerate(symbols):
            if symbol in mapping:
                raise ValueError(f"symbol {symbol} appears in more than one input position")
            mapping[symbol] = vector[i]

    shapes: list[tuple[int, int]] = []
    flat: list[sp.Basic] = []
    for _, out in outputs:
        if isinstance(out, sp.MatrixBase):
            shapes.append(out.shape)
            flat.extend(out)  # row-major
        elif isinstance(out, sp.Basic):
            shapes.append((1, 1))
            flat.append(out)
        else:
            items = list(out)
            shapes.append((len(items), 1))
            flat.extend(items)

    values = translate(flat, mapping, cse=cse)
    out_sx = []
    start = 0
    for rows, cols in shapes:
        block = values[start : start + rows * cols]
        start += rows * cols
        matrix = ca.SX(rows, cols)
        for k, value in enumerate(block):
            matrix[k // cols, k % cols] = value
        out_sx.append(ca.densify(matrix))
    return ca.Function(name, in_syms, out_sx, in_names, out_names)
