"""Initial guess of a cold start: the paper's constant acceleration (section 8) that just reaches the target.

Powered phase: ``a0 = v^2 / (2 L)`` over the whole powered length ``L`` in ``T_p = v / a0``, thrust
``F0 = m a0 - T_uav`` (the point mass ``m`` of :mod:`catapult.model.point_mass`, drag ignored; ramped from 0 over
the first interval when the thrust starts at zero), the cart's attitude the quasi-static one under that
thrust (heave, roll and pitch accelerations zero, :func:`catapult.model.equilibrium.static_equilibrium`). Braking
phase: the constant force that stops the cart in 80 % of the braking length (within
``motor.max_brake_force_N``), attitude likewise. On the two-body model the UAV rides on the cart with its hook
undeflected (:func:`catapult.model.attachment.rigid_two_body_state`), except at the start, which is the NLP's
fixed start (the hook's quasi-static deflection, :meth:`~.nlp.LaunchNLP.start_state`).
"""

from __future__ import annotations

import numpy as np

from catapult.contract.model import STATE
from catapult.model.attachment import rigid_two_body_state
from catapult.model.equilibrium import initial_state, static_equilibrium
from catapult.model.parameters import model_vector
from catapult.model.point_mass import PointMassLaunch
from catapult.optimal_control.layouts import BRAKING_Z, POWERED_Z
from catapult.optimal_control.nlp import LaunchNLP, Scales, Unpacked
from catapult.optimal_control.problem import LaunchProblem
from catapult.runtime.functions import load

__all__ = ["guess_durations", "initial_guess"]

_BRAKING_SHARE = 0.8


def _attitude(name: str, p: np.ndarray, u: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    try:
        return static_equilibrium(load(name), p, u).state
    except RuntimeError:
        return fallback.copy()


def _braking(pair: PointMassLaunch, v: float, braking_length_m: float, max_brake_force_N: float
             ) -> tuple[float, float]:
    """The guess's braking: the constant deceleration [m/s^2] and force [N]."""
    decel = pair.constant_acceleration(v, _BRAKING_SHARE * braking_length_m)
    brake = min(pair.cart_mass_kg * decel, max_brake_force_N)
    return max(brake / pair.cart_mass_kg, 1e-3), brake


def _with_uav(z: np.ndarray, nlp: LaunchNLP, p: np.ndarray) -> np.ndarray:
    """The rigid model's powered states ``z`` (``[x, F]`` rows) in the NLP's powered layout: on the two-body model
    ``[x, x_uav, F]`` with the UAV on its undeflected hook."""
    rows = z.reshape(-1, POWERED_Z.size)
    x2 = np.array([rigid_two_body_state(row[:STATE.size], p) for row in rows])
    return np.column_stack([x2, rows[:, -1]]).reshape(*z.shape[:-1], nlp.powered_z.size)


def guess_durations(problem: LaunchProblem) -> tuple[float, float]:
    """The durations of the guess's powered and braking phases [s] (``T_p = v / a0``, ``T_b = v / a_b``).

    Parameters
    ----------
    problem : LaunchProblem
        Gives the target, the track, the masses and the limits.
    """
    lim = problem.limits()
    pair = PointMassLaunch.from_config(problem.config)
    v = lim.target_speed_mps
    decel, _ = _braking(pair, v, lim.braking_length_m, lim.max_brake_force_N)
    return v / pair.constant_acceleration(v, lim.powered_length_m), v / decel


def initial_guess(nlp: LaunchNLP, problem: LaunchProblem, scales: Scales | None = None) -> np.ndarray:
    """The scaled decision vector of the constant-acceleration launch (see the module docstring).

    Parameters
    ----------
    nlp : LaunchNLP
        Gives the layout.
    problem : LaunchProblem
        Gives the target, the track, the masses and the limits.
    scales : Scales, optional
        The scales of the solve it starts (``Scales.for_problem(problem)`` by default).
    """
    c, lim = problem.config, problem.limits()
    p = model_vector(c)
    pair = PointMassLaunch.from_config(c)
    v, length = lim.target_speed_mps, lim.powered_length_m
    accel = pair.constant_acceleration(v, length)
    duration = v / accel
    thrust = float(np.clip(pair.mass_kg * accel - pair.uav_thrust_N, 0.0, lim.max_force_N))
    rest = initial_state(c)
    moving = _attitude("cart_ode", p, np.array([thrust, c.launch.uav_thrust_N]), rest)

    def powered(t: np.ndarray, ramp: np.ndarray) -> np.ndarray:
        z = np.tile(np.append(moving, thrust), (t.size, 1))
        at = POWERED_Z.index
        z[:, at("x_f")], z[:, at("U")], z[:, at("thrust_N")] = 0.5 * accel * t**2, accel * t, thrust * ramp
        return z

    n, h = nlp.N, duration / nlp.N
    t = np.linspace(0.0, duration, n + 1)
    first = np.ones(n + 1)
    if problem.thrust_starts_at_zero:
        first[0] = 0.0
    z = powered(t, first)
    z[0, POWERED_Z.span("x_f", "R")] = rest
    tau = np.array(nlp.helper_times("powered"))
    helpers = np.zeros((n, tau.size, POWERED_Z.size))
    for k in range(n):
        ramp = np.minimum(1.0, tau + (0.0 if k == 0 and problem.thrust_starts_at_zero else 1.0))
        helpers[k] = powered(t[k] + tau * h, ramp)
    rate = np.clip(np.diff(z[:, POWERED_Z.index("thrust_N")]) / h, -lim.max_slew_Nps, lim.max_slew_Nps)
    if nlp.powered_z is not POWERED_Z:  # the two-body model: the UAV's states, from the NLP's start
        z, helpers = _with_uav(z, nlp, p), _with_uav(helpers, nlp, p)
        z[0, :-1] = nlp.start_state(problem)

    nb = nlp.Nb
    decel, brake = _braking(pair, v, lim.braking_length_m, lim.max_brake_force_N)
    braking_duration = v / decel
    alone = _attitude("cart_alone_ode", p, np.array([-brake]), rest)

    def braking(t: np.ndarray) -> np.ndarray:
        y = np.tile(alone, (t.size, 1))
        y[:, BRAKING_Z.index("x_f")], y[:, BRAKING_Z.index("U")] = length + v * t - 0.5 * decel * t**2, v - decel * t
        return y

    tb = np.linspace(0.0, braking_duration, nb + 1)
    taub = np.array(nlp.helper_times("braking"))
    hb = braking_duration / max(nb, 1)
    return nlp.pack(Unpacked(
        powered_t=t, powered_z=z, thrust_rate=rate, powered_helpers=helpers, duration_s=duration,
        peak_accel_mps2=accel, braking_t=tb,
        braking_z=braking(tb) if nlp.braking else np.zeros((0, BRAKING_Z.size)),
        brake_force=np.full(nb, brake),
        braking_helpers=np.array([braking(tb[j] + taub * hb) for j in range(nb)]).reshape(nb, taub.size,
                                                                                         BRAKING_Z.size),
        braking_duration_s=braking_duration if nlp.braking else 0.0,
    ), Scales.for_problem(problem) if scales is None else scales)
