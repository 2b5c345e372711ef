"""The paper's equations exactly as printed, and their check against the derivation.

Every matrix below is transcribed from the paper, misprints included; nothing else in the toolkit uses
them. :func:`discrepancies` compares them entry by entry with the derived forms of
:mod:`derivation.frames`, :mod:`derivation.kinematics` and :mod:`derivation.newton_euler`:

* (5.5) ``R_s/m`` and ``R_m/f``, (5.6) and (6.4), (6.5): entry by entry;
* (5.4) and (6.3), which are built from those matrices: row by row, once with the printed matrices and
  once with the derived ones. A row that differs only because of a misprinted matrix is reported as
  inherited from it; a row that differs even with the derived matrices would be an error of its own.

A discrepancy is *explained* when the documented errata of :data:`ERRATA` (or an inherited erratum)
account for it. ``catapult derive --check`` fails on any unexplained discrepancy, and on any erratum that
no longer shows up.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from derivation import frames, kinematics, newton_euler
from derivation.symbols import MASS, NU, NU_DOT, WRENCH, phi, psi, theta

__all__ = [
    "ERRATA",
    "NOTATION",
    "Discrepancy",
    "Erratum",
    "discrepancies",
    "printed_equations_of_motion",
    "printed_euler_rates_matrix",
    "printed_kinematic_matrix",
    "printed_mass_matrix",
    "printed_rotation_m_f",
    "printed_rotation_s_m",
    "printed_velocity_map",
    "unexplained",
]

# Symbols the paper prints that the derivation does not use: the lower-triangle products of inertia.
I_yx, I_zx, I_zy = sp.symbols("I_yx I_zx I_zy", real=True)
_m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz = MASS
U, V, W, P, Q, R = NU
c, s = sp.cos, sp.sin

#: The symmetric tensor has I_yx = I_xy, I_zx = I_xz, I_zy = I_yz: a notation, not an error.
_SYMMETRY = {I_yx: I_xy, I_zx: I_xz, I_zy: I_yz}


def printed_rotation_s_m() -> sp.Matrix:
    """``R_s/m`` of (5.5) as printed."""
    return sp.Matrix([
        [c(theta) * c(psi), c(theta) * s(psi), -s(theta)],
        [s(phi) * s(theta) * c(psi) - c(phi) * s(psi), s(phi) * s(theta) * s(psi) + c(phi) * c(psi),
         s(phi) * c(theta)],
        [c(phi) * s(theta) * c(psi) + s(phi) * s(psi), c(phi) * s(theta) * s(psi) - s(phi) * c(psi),
         c(phi) * c(theta)],
    ])


def printed_rotation_m_f() -> sp.Matrix:
    """``R_m/f`` of (5.5) as printed: with the s/m angles ``theta_s/m``, ``phi_s/m``."""
    return sp.Matrix([
        [c(theta), 0, -s(theta)],
        [s(phi) * s(theta), c(phi), s(phi) * c(theta)],
        [c(phi) * s(theta), -s(phi), c(phi) * c(theta)],
    ])


def printed_velocity_map(r_s_m: sp.Matrix, r_m_f: sp.Matrix) -> sp.Matrix:
    """(5.4) as printed, ``[U, V, W] = R_s/m R_m/f [xdot_f, ydot_f, zdot_f]``, for given matrices.

    Parameters
    ----------
    r_s_m, r_m_f : sympy.Matrix
        ``R_s/m`` and ``R_m/f``.
    """
    return r_s_m * r_m_f * sp.Matrix(sp.symbols("xdot_f ydot_f zdot_f", real=True))


def printed_euler_rates_matrix() -> sp.Matrix:
    """The matrix of (5.6) as printed, acting on ``[phidot, thetadot, psidot]``."""
    return sp.Matrix([
        [1, 0, -s(theta)],
        [0, c(phi), s(phi) * c(theta)],
        [0, -s(phi), c(phi) * c(theta)],
    ])


def printed_mass_matrix() -> sp.Matrix:
    """``M`` of (6.4) as printed (row 2, column 6 reads ``S_z``)."""
    return sp.Matrix([
        [_m, 0, 0, 0, S_z, -S_y],
        [0, _m, 0, -S_z, 0, S_z],
        [0, 0, _m, S_y, -S_x, 0],
        [0, -S_z, S_y, I_x, -I_xy, -I_xz],
        [S_z, 0, -S_x, -I_yx, I_y, -I_yz],
        [-S_y, S_x, 0, -I_zx, -I_zy, I_z],
    ])


def printed_kinematic_matrix() -> sp.Matrix:
    """``K`` of (6.5) as printed."""
    return sp.Matrix([
        [0, -R, Q, 0, 0, 0],
        [R, 0, -P, 0, 0, 0],
        [-Q, P, 0, 0, 0, 0],
        [0, -W, V, 0, -R, Q],
        [W, 0, -U, R, 0, -P],
        [-V, U, 0, -Q, P, 0],
    ])


def printed_equations_of_motion(m6: sp.Matrix, k6: sp.Matrix) -> sp.Matrix:
    """(6.3) as printed, ``M Vdot + K M V - Q``, for given ``M`` and ``K``.

    Parameters
    ----------
    m6 : sympy.Matrix
        ``M`` (6 x 6).
    k6 : sympy.Matrix
        ``K`` (6 x 6).
    """
    return m6 * NU_DOT + k6 * m6 * NU - WRENCH


@dataclass(frozen=True)
class Erratum:
    """A documented misprint: where it is and why the printed entry is wrong.

    Attributes
    ----------
    equation : str
        The paper's equation number (``"6.4"``).
    quantity : str
        The printed matrix.
    row, col : int or None
        1-based entry, as printed (None for a whole expression).
    note : str
        Why the printed entry is wrong.
    """

    equation: str
    quantity: str
    row: int | None
    col: int | None
    note: str


@dataclass(frozen=True)
class Discrepancy:
    """One place where the paper as printed and the derivation disagree (a record of :func:`discrepancies`).

    Attributes
    ----------
    equation : str
        The paper's equation number, e.g. ``"6.4"``.
    quantity : str
        Which printed quantity, e.g. ``"R_m/f"``, ``"M"``.
    row, col : int or None
        1-based, as printed; ``col`` is None where a whole row of an equation differs.
    printed, derived : sympy.Expr
        The two expressions.
    note : str
        Why they differ.
    explained : bool
        True when a documented erratum accounts for the difference.
    """

    equation: str
    quantity: str
    row: int | None
    col: int | None
    printed: sp.Expr
    derived: sp.Expr
    note: str
    explained: bool


_RMF_NOTE = (
    "R_m/f is printed with the cart's s/m angles theta_s/m, phi_s/m; the magnetic frame is tilted by the "
    "constant base angles theta_m/f, phi_m/f (section 4), and R_m/f is R_s/m with psi = 0 and the m/f angles"
)
_M26_NOTE = (
    "the momentum law gives Pi_y = m V + R S_x - P S_z, so dPi_y/dRdot = S_x; the printed S_z also breaks "
    "the symmetry of M (its transpose entry (6, 2) reads S_x)"
)

#: Every documented misprint of the checked equations.
ERRATA: tuple[Erratum, ...] = (
    *(
        Erratum("5.5", "R_m/f", r, col, _RMF_NOTE)
        for r, col in [(1, 1), (1, 3), (2, 1), (2, 2), (2, 3), (3, 1), (3, 2), (3, 3)]
    ),
    Erratum("6.4", "M", 2, 6, _M26_NOTE),
)

#: Remarks on the paper's notation that are not errors, printed with the report.
NOTATION: tuple[str, ...] = (
    "(6.4) prints the lower products of inertia as I_yx, I_zx, I_zy; the tensor is symmetric, so they equal "
    "I_xy, I_xz, I_yz and are compared as such.",
    "Bold M is both the inertia matrix (6.3)-(6.4) and the torque vector (6.2), (6.8); bold K is both the "
    "angular momentum (6.2) and the kinematic matrix (6.5); V is the linear velocity (5.2), its lateral "
    "component, and the 6-vector of (6.7). The code says mass_matrix, kinematic_matrix, nu.",
    "Section 4 places the origin of frame s at the cart's centre of mass, while section 6 writes the "
    "equations about an arbitrary pole with static moments S. Both hold for the cart with the UAV attached: "
    "the pole is the cart's centre of mass and S = m_UAV r_UAV is the UAV's offset from it.",
    "'Clockwise Cartesian frames' (section 4) are the right-handed frames of flight mechanics.",
    "(6.3) holds because M is constant in the body frame: section 3 keeps the cart's mass and centre of mass "
    "fixed, and the toolkit also keeps the UAV fixed on the cart until release (section 3 allows its position "
    "to change; a moving UAV would add a dM/dt nu term).",
    "(7.1) adds the attachment load Q^SB to the wrench of the pair; for the pair as one rigid body (section 6) "
    "it is internal and cancels. The toolkit uses Q = Q^S + Q^B for the pair and computes Q^SB separately, "
    "from the UAV's own equations, as the wrench the hook carries.",
)


def _is_zero(expr: sp.Expr) -> bool:
    """Exact zero test. A non-zero value at a rational sample point proves the expression non-zero;
    otherwise ``simplify`` must confirm the zero."""
    expr = sp.expand(sp.sympify(expr).subs(_SYMMETRY))
    if expr == 0:
        return True
    free = sorted(expr.free_symbols, key=str)
    for k in range(3):
        point = {x: sp.Rational(3 + 2 * i + 5 * k, 7 + k) for i, x in enumerate(free)}
        if abs(sp.N(expr.subs(point), 30)) > 1e-20:
            return False
    return sp.simplify(expr) == 0


def _compare_matrices(equation: str, quantity: str, printed: sp.Matrix, derived: sp.Matrix,
                      errata: dict[tuple[str, str, int | None, int | None], Erratum]) -> list[Discrepancy]:
    out = []
    for i in range(printed.rows):
        for j in range(printed.cols):
            if _is_zero(printed[i, j] - derived[i, j]):
                continue
            key = (equation, quantity, i + 1, j + 1)
            erratum = errata.get(key)
            out.append(Discrepancy(equation, quantity, i + 1, j + 1, printed[i, j], derived[i, j],
                                   erratum.note if erratum else "UNEXPLAINED: no documented erratum",
                                   erratum is not None))
    return out


def _compare_rows(equation: str, quantity: str, printed: sp.Matrix, with_derived_parts: sp.Matrix,
                  derived: sp.Matrix, parts: dict[str, list[Discrepancy]]) -> list[Discrepancy]:
    """Row-by-row check of an equation built from matrices (``parts``: their labels and discrepancies).

    A differing row is explained only when it agrees once the derived matrices replace the printed ones
    and every misprint of those matrices is itself a documented erratum.
    """
    misprinted = [label for label, found in parts.items() if found]
    parts_explained = all(d.explained for found in parts.values() for d in found)
    out = []
    for i in range(printed.rows):
        if _is_zero(printed[i] - derived[i]):
            continue
        own_error = not _is_zero(with_derived_parts[i] - derived[i])
        if own_error:
            note = "UNEXPLAINED: differs even with the derived matrices"
        else:
            note = (f"inherited from the misprint in {' and '.join(misprinted)}; "
                    "the printed form of the equation is right")
            if not parts_explained:
                note += " (UNEXPLAINED: that misprint is not a documented erratum)"
        out.append(Discrepancy(equation, quantity, i + 1, None, sp.expand(printed[i]), sp.expand(derived[i]),
                               note, not own_error and parts_explained))
    return out


@lru_cache(maxsize=1)
def _discrepancies() -> tuple[Discrepancy, ...]:
    errata = {(e.equation, e.quantity, e.row, e.col): e for e in ERRATA}
    r_s_m, r_m_f = frames.rotation_s_m(), frames.rotation_m_f()
    m6, k6 = newton_euler.mass_matrix(), newton_euler.kinematic_matrix()
    xdot = sp.Matrix(sp.symbols("xdot_f ydot_f zdot_f", real=True))
    rsm = _compare_matrices("5.5", "R_s/m", printed_rotation_s_m(), r_s_m, errata)
    rmf = _compare_matrices("5.5", "R_m/f", printed_rotation_m_f(), r_m_f, errata)
    v54 = _compare_rows("5.4", "[U, V, W]", printed_velocity_map(printed_rotation_s_m(), printed_rotation_m_f()),
                        printed_velocity_map(r_s_m, r_m_f), kinematics.body_velocity(xdot),
                        {"(5.5) R_s/m": rsm, "(5.5) R_m/f": rmf})
    e56 = _compare_matrices("5.6", "E(phi, theta)", printed_euler_rates_matrix(), kinematics.euler_rates_matrix(),
                            errata)
    m64 = _compare_matrices("6.4", "M", printed_mass_matrix(), m6, errata)
    k65 = _compare_matrices("6.5", "K", printed_kinematic_matrix(), k6, errata)
    e63 = _compare_rows("6.3", "M Vdot + K M V - Q",
                        printed_equations_of_motion(printed_mass_matrix(), printed_kinematic_matrix()),
                        printed_equations_of_motion(m6, k6), newton_euler.body_frame_laws(),
                        {"(6.4) M": m64, "(6.5) K": k65})
    return (*rsm, *rmf, *v54, *e56, *m64, *k65, *e63)


def discrepancies() -> list[Discrepancy]:
    """Every entry where the paper as printed and the derivation disagree, with the reason.

    Checked: (5.4), (5.5), (5.6), (6.3), (6.4), (6.5). The result is cached per process.
    """
    return list(_discrepancies())


def unexplained() -> list[str]:
    """Problems for ``derive --check``: unexplained discrepancies and errata that no longer show up."""
    found = _discrepancies()
    problems = [f"({d.equation}) {d.quantity}[{d.row},{d.col}]: printed {d.printed}, derived {d.derived}: {d.note}"
                for d in found if not d.explained]
    seen = {(d.equation, d.quantity, d.row, d.col) for d in found}
    problems += [f"documented erratum ({e.equation}) {e.quantity}[{e.row},{e.col}] no longer differs"
                 for e in ERRATA if (e.equation, e.quantity, e.row, e.col) not in seen]
    return problems


