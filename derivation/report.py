"""The readable report of ``catapult derive``: the derived matrices and the check against the paper."""

from __future__ import annotations

import sympy as sp

from derivation import frames, kinematics, newton_euler, paper

__all__ = ["derivation_report"]


def _matrix(title: str, mat: sp.Matrix, latex: bool) -> str:
    body = sp.latex(mat) if latex else sp.pretty(mat, use_unicode=False, wrap_line=False)
    return f"{title}\n{body}\n"


def derivation_report(*, latex: bool = False) -> str:
    """Return the derivation report as text (or with LaTeX matrices when ``latex`` is True).

    Sections: the rotation matrices (5.5), the Euler-rate map (5.6), ``M`` (6.4) and ``K`` (6.5) as derived,
    then every discrepancy with the paper as printed, then the notation remarks.

    Parameters
    ----------
    latex : bool
        LaTeX matrices instead of text.
    """
    ne = newton_euler.derive()
    parts = [
        "Levitating cart of the magnetic UAV catapult: Newton-Euler equations derived from the momentum and",
        "angular-momentum laws (paper sections 4-6), checked against the equations as printed.",
        "",
        _matrix("(5.5) R_s/m (roll phi, pitch theta, yaw psi of frame s relative to m):", frames.rotation_s_m(), latex),
        _matrix("(5.5) R_m/f (base bank phi_mf, inclination theta_mf):", frames.rotation_m_f(), latex),
        _matrix("(5.6) [P, Q, R] = E [phidot, thetadot, psidot], E =", kinematics.euler_rates_matrix(), latex),
        _matrix("(6.4) M = d[Pi; K]/d nu, Pi = m V + Omega x S, K = S x V + I Omega:", ne.mass_matrix, latex),
        _matrix("(6.5) K = d[Omega x Pi; Omega x K + V x Pi]/d[Pi; K]:", ne.kinematic_matrix, latex),
    ]
    found = paper.discrepancies()
    parts.append(f"Discrepancies with the paper as printed: {len(found)} "
                 f"({sum(not d.explained for d in found)} unexplained)")
    for d in found:
        where = f"[{d.row},{d.col}]" if d.col is not None else f"row {d.row}"
        printed = sp.latex(d.printed) if latex else str(d.printed)
        derived = sp.latex(d.derived) if latex else str(d.derived)
        parts.append(f"  ({d.equation}) {d.quantity} {where}: printed {printed}")
        parts.append(f"      derived {derived}")
        parts.append(f"      {'' if d.explained else '!! '}{d.note}")
    parts.append("")
    parts.append("Notation (not errors):")
    parts += [f"  - {n}" for n in paper.NOTATION]
    return "\n".join(parts) + "\n"
