"""The UAV's pitch-attitude hold after the release: gains from the linearised UAV (paper section 7, Q_delta^B).

The exported ``uav_pitch_hold(x, p)`` commands the elevator

    delta_e = d_max tanh((k_p (theta_h - theta_ref) + k_q q) / d_max),

``theta_h`` the pitch to the horizon, ``q`` the pitch rate (``derivation.model.pitch_hold``); ``uav_ode(x,
[T_uav, delta_e], p)`` flies it. Zero gains give neutral controls.

Design (:func:`design_pitch_hold`): ``uav_ode`` is linearised (CasADi's exact Jacobians of the exported
function) in level flight at the release speed ``launch.release_speed_mps`` with the launch thrust, nose on
the horizon, ``alpha = 0``. Its pitch row gives the short-period derivatives ``M_alpha = V dQdot/dW``,
``M_q = dQdot/dQ`` and the elevator's ``M_delta = dQdot/d(delta_e)`` [1/s^2, 1/s, 1/s^2]. Over the
short-period time scale the flight path barely turns, so ``alpha ~ theta`` and the loop closes as

    theta'' = (M_alpha + M_delta k_p) theta + (M_q + M_delta k_q) theta',

whose natural frequency and damping are placed at ``omega = frequency_ratio sqrt(-M_alpha)`` (a multiple of
the open-loop short-period frequency) and ``zeta``:

    k_p = -(omega^2 + M_alpha) / M_delta,    k_q = -(2 zeta omega + M_q) / M_delta.

The pitch hold is a proportional-derivative loop, so it holds an attitude above ``theta_ref``: in a steady
climb (``q = 0``) the elevator must trim the pitching moment, ``delta_e* = -(C_m0 + C_m_alpha alpha*) /
C_m_delta``, and the loop commands it only from a steady error ``e* = (d_max / k_p) atanh(delta_e* / d_max)``.
With the defaults the launch thrust accelerates the UAV from its release to a steady climb at 22.4 m/s
(4.6 m/s up, angle of attack -0.96 deg) in which ``delta_e* = +1.72 deg`` and the pitch is 10.90 deg,
``e* = +2.30 deg`` above the 8.6 deg reference. The closed loop linearised there has no oscillation left
slower than the attitude pair; its slowest mode, mostly speed, decays as ``exp(-0.22 t)`` [1/s]. NumPy and
CasADi only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from catapult.contract.model import STATE, UAV_INPUTS
from catapult.model.parameters import CatapultConfig, model_vector
from catapult.runtime.functions import load

__all__ = ["PitchHoldDesign", "design_pitch_hold", "linearised_uav"]

_W, _Q = STATE.index("W"), STATE.index("Q")
_ELEVATOR = UAV_INPUTS.index("delta_e")


@dataclass(frozen=True)
class PitchHoldDesign:
    """Gains of the pitch hold and the derivatives they come from.

    Attributes
    ----------
    kp : float
        Elevator per pitch error [rad/rad].
    kq_s : float
        Elevator per pitch rate [rad/(rad/s)] = [s].
    m_alpha, m_q, m_delta : float
        ``M_alpha`` [1/s^2], ``M_q`` [1/s], ``M_delta`` [1/s^2] of the linearised UAV.
    omega_radps, zeta : float
        The placed natural frequency [rad/s] and damping ratio [-] of the attitude loop.
    """

    kp: float
    kq_s: float
    m_alpha: float
    m_q: float
    m_delta: float
    omega_radps: float
    zeta: float


def _level_flight(config: CatapultConfig) -> tuple[np.ndarray, np.ndarray]:
    speed = config.launch.release_speed_mps
    # 10 m up, nose and velocity on the horizon (alpha = 0); angles are relative to frame m: pitch to the horizon 0
    x = STATE.pack({**dict.fromkeys(STATE.names, 0.0), "z_f": -10.0, "U": speed,
                    "theta": -config.track.base_inclination_rad})
    return np.array(x), np.array(UAV_INPUTS.pack({"T_uav": config.launch.uav_thrust_N, "delta_e": 0.0}))


def linearised_uav(config: CatapultConfig | None = None, *, closed_loop: bool = False
                   ) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` of ``uav_ode`` in level flight at the release speed (see the module docstring).

    Parameters
    ----------
    config : CatapultConfig, optional
        The catapult (defaults when omitted).
    closed_loop : bool
        With the pitch hold in the loop: ``A + B[:, 1] d(delta_e)/dx`` (its Jacobian at the same point).

    Returns
    -------
    A : numpy.ndarray, shape (12, 12)
        ``d xdot / d x``.
    B : numpy.ndarray, shape (12, 2)
        ``d xdot / d u``, ``u = [T_uav, delta_e]``.
    """
    config = CatapultConfig() if config is None else config
    ode, hold = load("uav_ode", compiled=False), load("uav_pitch_hold", compiled=False)
    x, u, p = STATE.casadi_sym(ca.SX), UAV_INPUTS.casadi_sym(ca.SX), ca.SX.sym("p", ode.size1_in(2))
    xdot = ode(x, u, p)
    jac = ca.Function("uav_linear", [x, u, p], [ca.jacobian(xdot, x), ca.jacobian(xdot, u),
                                                ca.jacobian(hold(x, p), x)])
    x0, u0 = _level_flight(config)
    a, b, k = (np.array(m) for m in jac(x0, u0, model_vector(config)))
    if closed_loop:
        a = a + np.outer(b[:, _ELEVATOR], k.ravel())
    return a, b


def design_pitch_hold(config: CatapultConfig | None = None, *, frequency_ratio: float = 1.5,
                      zeta: float = 0.7) -> PitchHoldDesign:
    """Pitch-hold gains placing the attitude loop at ``frequency_ratio`` times the short-period frequency.

    Parameters
    ----------
    config : CatapultConfig, optional
        The catapult (defaults when omitted).
    frequency_ratio : float
        Closed-loop natural frequency over ``sqrt(-M_alpha)`` [-], > 1.
    zeta : float
        Closed-loop damping ratio [-], > 0.

    Raises
    ------
    ValueError
        When the UAV is statically unstable (``M_alpha >= 0``), its elevator has no pitch authority
        (``M_delta >= 0``), or the ratios are out of range.
    """
    if not (frequency_ratio > 1.0 and math.isfinite(frequency_ratio)):
        raise ValueError(f"frequency_ratio = {frequency_ratio!r}: expected a finite number > 1")
    if not (zeta > 0.0 and math.isfinite(zeta)):
        raise ValueError(f"zeta = {zeta!r}: expected a finite number > 0")
    config = CatapultConfig() if config is None else config
    a, b = linearised_uav(config)
    speed = config.launch.release_speed_mps
    m_alpha, m_q, m_delta = speed * a[_Q, _W], a[_Q, _Q], b[_Q, _ELEVATOR]
    if not m_alpha < 0.0:
        raise ValueError(f"M_alpha = {m_alpha:.6g} 1/s^2 >= 0: the UAV is statically unstable "
                         f"(uav.cm_alpha_per_rad = {config.uav.cm_alpha_per_rad!r}); a pitch hold needs more")
    if not m_delta < 0.0:
        raise ValueError(f"M_delta = {m_delta:.6g} 1/s^2: expected < 0, a nose-down moment for a positive elevator "
                         f"(uav.cm_delta_e_per_rad = {config.uav.cm_delta_e_per_rad!r})")
    omega = frequency_ratio * math.sqrt(-m_alpha)
    kp = -(omega**2 + m_alpha) / m_delta
    kq = -(2.0 * zeta * omega + m_q) / m_delta
    return PitchHoldDesign(float(kp), float(kq), float(m_alpha), float(m_q), float(m_delta), float(omega), zeta)
