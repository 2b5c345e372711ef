"""Exact trigonometric identities for the tests: a normal form modulo sin^2 + cos^2 = 1.

``simplify`` on the rotation matrices of five angles takes minutes; replacing sin and cos by variables and
reducing by the Pythagorean relations proves an identity exactly in about a second.
"""

from __future__ import annotations

import sympy as sp

from derivation import frames
from derivation.symbols import phi, psi, theta

ALL_ANGLES = (phi, theta, psi, frames.PHI_MF, frames.THETA_MF)


def trig_normal_form(expr: sp.Expr, angles: tuple[sp.Symbol, ...] = ALL_ANGLES) -> sp.Expr:
    """Normal form of the numerator of ``expr`` modulo ``sin(a)^2 + cos(a)^2 = 1`` for every angle ``a``.

    Parameters
    ----------
    expr : sympy.Expr
        A rational function of sines, cosines and tangents of ``angles`` and of other symbols.
    angles : tuple of sympy.Symbol
        The angles whose sine and cosine are replaced by independent polynomial variables.

    Returns
    -------
    sympy.Expr
        Zero exactly when ``expr`` vanishes identically (where it is defined): the relations form a Groebner
        basis (pairwise coprime leading terms ``s_a^2``), so the remainder is a normal form.
    """
    subs, relations, gens = {}, [], []
    for a in angles:
        c, s = sp.Symbol(f"c_{a}"), sp.Symbol(f"s_{a}")
        subs.update({sp.cos(a): c, sp.sin(a): s, sp.tan(a): s / c})
        relations.append(s**2 + c**2 - 1)
        gens += [s, c]
    numerator, _ = sp.fraction(sp.together(sp.expand(sp.sympify(expr).subs(subs))))
    numerator = sp.expand(numerator)
    if numerator == 0:
        return sp.Integer(0)
    others = sorted(numerator.free_symbols - set(gens), key=str)
    _, remainder = sp.reduced(numerator, relations, *gens, *others, order="lex")
    return remainder


def assert_identity(mat: sp.Matrix) -> None:
    """Assert that every entry of ``mat`` is identically zero (trigonometric identities allowed)."""
    residues = [trig_normal_form(e) for e in mat]
    assert all(r == 0 for r in residues), residues
