"""The rails' ripple and the faded damping written out by hand for the tests (math only, no SymPy).

Independent of :mod:`derivation.levitation`: the formulas of its module docstring, sections 6 and 7, for
gaps above the rail top (``h >= 0``, the exponential branch).
"""

from __future__ import annotations

import math

from catapult.model.parameters import Levitation


def ripple(x: float, h: float, amplitude: float, pitch: float, depth: float, spacing: float, width: float,
           decay_length: float) -> float:
    """``eps(x_m, h)`` [-]: ``-a_p cos(k_p x) exp(-kappa h) - d_j (w_j / w) exp((cos(2 pi x / L_j) - 1) / s^2)``
    with ``kappa = sqrt(k_p^2 + k_0^2) - k_0``, ``k_0 = 1 / (2 lam)``, ``w = sqrt(w_j^2 + h^2)``,
    ``s = 2 pi w / L_j``."""
    k0, kp = 1.0 / (2 * decay_length), 2 * math.pi / pitch
    kappa = math.sqrt(kp**2 + k0**2) - k0
    spread = math.sqrt(width**2 + h**2)
    joint = depth * width / spread * math.exp((math.cos(2 * math.pi * x / spacing) - 1)
                                              / (2 * math.pi * spread / spacing) ** 2)
    return -amplitude * math.cos(kp * x) * math.exp(-kappa * h) - joint


def config_ripple(x: float, h: float, lev: Levitation) -> float:
    """:func:`ripple` with the fields of a configuration's levitation group."""
    return ripple(x, h, lev.ripple_amplitude, lev.ripple_pitch_m, lev.joint_depth, lev.joint_spacing_m,
                  lev.joint_width_m, lev.decay_length_m)


def rippled_potential(eps: float, diamagnetic: float, frozen: float) -> float:
    """``U = (1 + eps) U_d + (1 + eps / 2) U_f`` [J]: the diamagnetic image as ``B^2``, the frozen one as ``B``."""
    return (1 + eps) * diamagnetic + (1 + eps / 2) * frozen


def damping(h: float, c_ref: float, lev: Levitation) -> float:
    """``c(h) = c_ref exp(-n (h - h_ref) / lam)`` [N s/m] for ``h >= 0``."""
    return c_ref * math.exp(-lev.damping_fade_exponent * (h - lev.damping_reference_gap_m) / lev.decay_length_m)
