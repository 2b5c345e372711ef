"""Tests of :mod:`derivation.paper`: the equations as printed and the records of ``discrepancies()``.

The claims of the module are re-checked here independently: the correct row 2 of (6.4) is built by hand from
``Pi_y = m V + R S_x - P S_z``; the printed ``R_m/f`` is shown to be ``R_m/f`` evaluated at the s/m angles;
an artificial extra misprint must be reported as unexplained.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import sympy as sp

from derivation import frames, kinematics, newton_euler, paper
from derivation.symbols import MASS, NU, phi, theta

m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz = MASS
U, V, W, P, Q, R = NU


@pytest.fixture
def fresh_cache() -> Iterator[None]:
    """Clear the cached comparison before and after a test that changes what ``paper`` compares."""
    paper._discrepancies.cache_clear()
    yield
    paper._discrepancies.cache_clear()


def _where(equation: str, quantity: str | None = None) -> list[paper.Discrepancy]:
    return [d for d in paper.discrepancies() if d.equation == equation and quantity in (None, d.quantity)]


def test_discrepancy_records_follow_the_contract() -> None:
    found = paper.discrepancies()
    assert found, "the paper has documented errata: the list cannot be empty"
    for d in found:
        assert isinstance(d.equation, str) and d.equation in {"5.4", "5.5", "5.6", "6.3", "6.4", "6.5"}
        assert d.row is None or (isinstance(d.row, int) and d.row >= 1)
        assert d.col is None or (isinstance(d.col, int) and d.col >= 1)
        assert isinstance(d.printed, sp.Basic) and isinstance(d.derived, sp.Basic)
        assert isinstance(d.note, str) and d.note
        # the two expressions really differ (checked here numerically, independently of paper._is_zero)
        point = {x: sp.Rational(2 + i, 5 + 2 * i) for i, x in enumerate(sorted(
            (d.printed - d.derived).free_symbols, key=str))}
        point |= {paper.I_yx: point.get(I_xy, 0), paper.I_zx: point.get(I_xz, 0), paper.I_zy: point.get(I_yz, 0)}
        assert sp.N((d.printed - d.derived).subs(point)) != 0
    # a fresh list each call (callers may not mutate the cache)
    assert paper.discrepancies() is not paper.discrepancies()


def test_mass_matrix_erratum_row_2_col_6() -> None:
    hits = [d for d in _where("6.4") if (d.row, d.col) == (2, 6)]
    assert len(hits) == 1
    assert hits[0].printed == S_z and hits[0].derived == S_x
    # it is the only discrepancy of (6.4)
    assert [(d.row, d.col) for d in _where("6.4")] == [(2, 6)]


def test_rotation_m_f_printed_with_s_m_angles() -> None:
    found = _where("5.5", "R_m/f")
    # the eight non-zero entries; (1, 2) is 0 in both
    assert sorted((d.row, d.col) for d in found) == [(1, 1), (1, 3), (2, 1), (2, 2), (2, 3), (3, 1), (3, 2), (3, 3)]
    rmf_at_s_m_angles = frames.rotation_m_f(phi, theta)
    for d in found:
        assert d.printed.free_symbols <= {phi, theta}
        assert d.derived.free_symbols <= {frames.PHI_MF, frames.THETA_MF}
        # the printed entry is the right formula with the wrong (cart) angles
        assert sp.simplify(d.printed - rmf_at_s_m_angles[d.row - 1, d.col - 1]) == 0
        assert sp.simplify(d.derived - frames.rotation_m_f()[d.row - 1, d.col - 1]) == 0


@pytest.mark.parametrize(("equation", "quantity"), [("5.5", "R_s/m"), ("5.6", None), ("6.5", None)])
def test_no_discrepancy(equation: str, quantity: str | None) -> None:
    assert _where(equation, quantity) == []


def test_inherited_rows_are_explained() -> None:
    # (5.4): every row depends on R_m/f. (6.3): the misprinted M[2, 6] enters M nu_dot in row 2 (R_dot) and Pi_y;
    # Pi_y appears in (Omega x Pi)_x = Q Pi_z - R Pi_y, (Omega x Pi)_z = P Pi_y - Q Pi_x, (V x Pi)_x = V Pi_z - W Pi_y
    # and (V x Pi)_z = U Pi_y - V Pi_x, i.e. rows 1, 3, 4, 6, but not in row 5 (V x Pi)_y = W Pi_x - U Pi_z.
    assert sorted(d.row for d in _where("5.4")) == [1, 2, 3]
    assert sorted(d.row for d in _where("6.3")) == [1, 2, 3, 4, 6]
    assert all(d.col is None and d.explained for d in _where("5.4") + _where("6.3"))


def test_everything_is_explained() -> None:
    assert paper.unexplained() == []
    assert all(d.explained for d in paper.discrepancies())


def test_mass_matrix_row_2_by_hand() -> None:
    # Independent: Pi = m V + Omega x S, y component Pi_y = m V + R S_x - P S_z, so row 2 of M = dPi_y/dnu.
    pi_y = m * V + R * S_x - P * S_z
    row = sp.Matrix([[sp.diff(pi_y, x) for x in NU]])
    assert row == sp.Matrix([[0, m, 0, -S_z, 0, S_x]])
    printed = paper.printed_mass_matrix()[1, :]
    differs = [j + 1 for j in range(6) if sp.expand(printed[j] - row[j]) != 0]
    assert differs == [6]
    assert newton_euler.mass_matrix()[1, :] == row


def test_printed_mass_matrix_asymmetric_only_at_the_erratum() -> None:
    # Independent evidence: M must be symmetric; the printed matrix is not, at (2, 6) / (6, 2) only.
    printed = paper.printed_mass_matrix().subs({paper.I_yx: I_xy, paper.I_zx: I_xz, paper.I_zy: I_yz})
    asym = printed - printed.T
    assert [(i + 1, j + 1) for i in range(6) for j in range(6) if asym[i, j] != 0] == [(2, 6), (6, 2)]


def test_printed_matrices_without_errata_equal_derived() -> None:
    # Exact, structurally identical expressions (no simplification needed).
    assert paper.printed_kinematic_matrix() == newton_euler.kinematic_matrix()
    assert paper.printed_rotation_s_m() == frames.rotation_s_m()
    assert paper.printed_euler_rates_matrix() == kinematics.euler_rates_matrix()


def test_artificial_misprint_is_unexplained(monkeypatch: pytest.MonkeyPatch, fresh_cache: None) -> None:
    # Inject a new misprint in (6.5): K[1, 2] = +R instead of -R. It must surface as unexplained.
    original = paper.printed_kinematic_matrix

    def misprinted() -> sp.Matrix:
        k = original()
        k[0, 1] = R
        return k

    monkeypatch.setattr(paper, "printed_kinematic_matrix", misprinted)
    paper._discrepancies.cache_clear()
    problems = paper.unexplained()
    assert any(p.startswith("(6.5) K[1,2]") for p in problems), problems
    bad = [d for d in paper.discrepancies() if not d.explained]
    assert {(d.equation, d.row, d.col) for d in bad if d.equation == "6.5"} == {("6.5", 1, 2)}
    # (6.3) is rebuilt with the derived M and K for its own check, so the misprint is caught where it is, in (6.5).
    monkeypatch.undo()
    paper._discrepancies.cache_clear()
    assert paper.unexplained() == []


def test_vanished_erratum_is_reported(monkeypatch: pytest.MonkeyPatch, fresh_cache: None) -> None:
    # If the printed M were right, the documented (6.4) erratum would no longer show up: --check must say so.
    monkeypatch.setattr(paper, "printed_mass_matrix", newton_euler.mass_matrix)
    paper._discrepancies.cache_clear()
    problems = paper.unexplained()
    assert problems == ["documented erratum (6.4) M[2,6] no longer differs"]


def test_errata_and_notation_documented() -> None:
    assert all(e.note for e in paper.ERRATA)
    assert {(e.equation, e.quantity) for e in paper.ERRATA} == {("5.5", "R_m/f"), ("6.4", "M")}
    assert paper.NOTATION and all(isinstance(n, str) for n in paper.NOTATION)


@pytest.mark.parametrize(("equation", "builder", "row"), [("6.3", "printed_equations_of_motion", 5),
                                                          ("5.4", "printed_velocity_map", 2)])
def test_a_misprint_in_a_built_equation_itself_is_its_own_unexplained_error(
        equation: str, builder: str, row: int, monkeypatch: pytest.MonkeyPatch, fresh_cache: None) -> None:
    # Plant a term in one row of the equation as printed, whichever matrices it is built from: that row then
    # differs from the derivation even with the derived matrices, so it is an error of its own (not inherited),
    # and the check must say so and leave it unexplained. Row 5 of (6.3) and row 2 of (5.4) are chosen as rows
    # whose printed form is right (test_inherited_rows_are_explained: 5 is not inherited; (5.4) row 2 is, so the
    # planted term must also override the inheritance).
    original = getattr(paper, builder)

    def misprinted(*matrices: sp.Matrix) -> sp.Matrix:
        built = sp.Matrix(original(*matrices))
        built[row - 1] += S_x * P * Q
        return built

    monkeypatch.setattr(paper, builder, misprinted)
    rows = [d for d in _where(equation) if d.row == row]
    assert len(rows) == 1 and not rows[0].explained
    assert rows[0].note == "UNEXPLAINED: differs even with the derived matrices"
    assert any(f"({equation})" in problem for problem in paper.unexplained())
