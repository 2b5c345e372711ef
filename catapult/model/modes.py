"""Small-oscillation modes of the levitating pair at its rest state (the linearised ``cart_ode``).

The rest state of a launch (:func:`catapult.model.equilibrium.rest_equilibrium`, motor holding) is an
equilibrium of ``cart_ode``; its Jacobian ``A = d(xdot)/dx`` (the exported ``cart_ode_jac_x``) has one pair of
complex eigenvalues ``lambda = -zeta omega_n +- i omega_n sqrt(1 - zeta^2)`` per oscillatory mode of the
levitation's stiffness and damping. Each mode is named after the position coordinate that dominates its
eigenvector (``x_f`` surge, ``y_f`` sway, ``z_f`` heave, ``phi`` roll, ``theta`` pitch, ``psi`` yaw); the
rails' ripple (:func:`derivation.levitation.field_ripple`) excites a mode where its frequency ``v / pitch``
sweeps through the mode's frequency.

The two-body model (``two_body_ode``, the UAV on its compliant hook) adds the attachment's modes: its Jacobian
at the rest state with the hook at its quasi-static deflection (:func:`catapult.model.attachment.quasi_static_state`)
has, besides the levitation's, six stiff pairs near the hook's 50 Hz design mode (the default catapult's fastest
``|lambda|`` is about 524 rad/s, 83 Hz, against the pair's 44 rad/s): what bounds an explicit integrator's step
on that model (``jacobian_at_rest(two_body=True)``, ``spectral_radius(two_body=True)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from catapult.contract.model import CART_ALONE_INPUTS, STATE
from catapult.model.attachment import quasi_static_state
from catapult.model.equilibrium import rest_equilibrium
from catapult.model.parameters import CatapultConfig, model_vector
from catapult.runtime.functions import load, symbolic

__all__ = ["COORDINATE_NAMES", "Mode", "jacobian_at_rest", "levitation_modes", "mode", "spectral_radius"]

#: Name of the mode dominated by each position coordinate of the state (its first six entries, in order).
COORDINATE_NAMES: dict[str, str] = {
    "x_f": "surge", "y_f": "sway", "z_f": "heave", "phi": "roll", "theta": "pitch", "psi": "yaw",
}


@dataclass(frozen=True)
class Mode:
    """One oscillatory mode of the linearised pair.

    Attributes
    ----------
    name : str
        ``"heave"``, ``"pitch"``, ... (:data:`COORDINATE_NAMES`) of the dominant position coordinate.
    frequency_hz : float
        Damped frequency ``Im(lambda) / (2 pi)`` [Hz].
    natural_frequency_hz : float
        Undamped frequency ``|lambda| / (2 pi)`` [Hz].
    damping_ratio : float
        ``-Re(lambda) / |lambda|`` [-].
    shares : dict of str to float
        Magnitude of each position coordinate in the eigenvector relative to the largest [-] (mixed units:
        metres and radians, as the state).
    """

    name: str
    frequency_hz: float
    natural_frequency_hz: float
    damping_ratio: float
    shares: dict[str, float]


def jacobian_at_rest(config: CatapultConfig | None = None, *, alone: bool = False,
                     two_body: bool = False) -> np.ndarray:
    """``A = d(xdot)/dx`` at the rest state [1/s, mixed units]: of the pair (``cart_ode_jac_x``, the motor holding
    it as at the start of a launch), with ``alone`` of the cart after release (``cart_alone_ode``
    differentiated here, motor off), with ``two_body`` of the two-body model (``two_body_ode`` differentiated
    here, 24 x 24, at the start of its launch: the hook at its quasi-static deflection, the motor holding).

    Parameters
    ----------
    config : CatapultConfig, optional
        The catapult (defaults when omitted).
    alone : bool
        The cart without the UAV.
    two_body : bool
        The cart and the UAV on its compliant hook (not with ``alone``).
    """
    if alone and two_body:
        raise ValueError("alone = True with two_body = True: the cart alone carries no hook; expected one of them")
    config = CatapultConfig() if config is None else config
    rest, p = rest_equilibrium(config), model_vector(config)
    if two_body:
        return _state_jacobian(symbolic(load("two_body_ode")), quasi_static_state(rest.state, rest.u, p).state,
                               rest.u, p)
    if not alone:
        return np.array(load("cart_ode_jac_x")(rest.state, rest.u, p), dtype=float)
    # the SX Function, which takes symbols; the motor off
    return _state_jacobian(load("cart_alone_ode", compiled=False), rest.state,
                           CART_ALONE_INPUTS.pack({"F_motor": 0.0}), p)


def _state_jacobian(ode: ca.Function, x0: np.ndarray, u: Any, p: np.ndarray) -> np.ndarray:
    """``d ode(x, u, p) / dx`` at ``x0``, by CasADi's differentiation of the SX Function ``ode``."""
    x = ca.SX.sym("x", ode.sparsity_in(0).numel())
    jacobian = ca.Function(f"{ode.name()}_jac_x", [x], [ca.jacobian(ode(x, ca.DM(u), ca.DM(p)), x)])
    return np.array(jacobian(np.asarray(x0, dtype=float)), dtype=float)


def spectral_radius(config: CatapultConfig | None = None, *, alone: bool = False, two_body: bool = False) -> float:
    """``max |lambda|`` of :func:`jacobian_at_rest` [rad/s]: the fastest mode, oscillatory or not (what bounds
    the step of an explicit integrator).

    Parameters
    ----------
    config : CatapultConfig, optional
        The catapult (defaults when omitted).
    alone : bool
        The cart without the UAV.
    two_body : bool
        The two-body model (the UAV on its compliant hook).
    """
    return float(np.max(np.abs(np.linalg.eigvals(jacobian_at_rest(config, alone=alone, two_body=two_body)))))


def levitation_modes(config: CatapultConfig | None = None) -> tuple[Mode, ...]:
    """The oscillatory modes of the pair at its rest state, lowest frequency first.

    Parameters
    ----------
    config : CatapultConfig, optional
        The catapult (defaults when omitted).

    Returns
    -------
    tuple of Mode
        One per complex eigenvalue pair of ``cart_ode_jac_x`` at the rest state (positive imaginary part).
    """
    values, vectors = np.linalg.eig(jacobian_at_rest(config))
    names = STATE.names[:6]
    modes = []
    for k in np.flatnonzero(values.imag > 1e-9):
        magnitude = np.abs(vectors[:6, k])
        magnitude = magnitude / magnitude.max()
        omega = abs(values[k])
        modes.append(Mode(COORDINATE_NAMES[names[int(np.argmax(magnitude))]], float(values[k].imag / (2 * math.pi)),
                          float(omega / (2 * math.pi)), float(-values[k].real / omega),
                          {n: float(s) for n, s in zip(names, magnitude, strict=True)}))
    return tuple(sorted(modes, key=lambda m: m.frequency_hz))


def mode(name: str, config: CatapultConfig | None = None) -> Mode:
    """The mode called ``name`` (``"heave"``, ``"pitch"``, ...); the stiffest when several share the name.

    Parameters
    ----------
    name : str
        A value of :data:`COORDINATE_NAMES`.
    config : CatapultConfig, optional
        The catapult (defaults when omitted).

    Raises
    ------
    KeyError
        When no oscillatory mode is dominated by that coordinate (the message lists the modes found).
    """
    modes = levitation_modes(config)
    found = [m for m in modes if m.name == name]
    if not found:
        raise KeyError(f"no oscillatory {name!r} mode; found {', '.join(m.name for m in modes)}")
    return found[-1]
