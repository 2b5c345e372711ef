"""A position-scheduled LQR about the reference launch, its gains from the exported Jacobians.

The law
-------
The encoder gives the track position ``s`` and speed ``v``. The release is a position (the end of the powered
section), so the controller schedules everything on ``s``: at a sample it reads the reference at the measured
position and corrects the speed error ``e = v - v_ref(s)``,

``F = F_ff(s) - K(s) (v - v_ref(s))``,

then the motor's limits (:class:`~catapult.control.controller.LaunchController`). ``F_ff`` is the reference
command averaged over the interval the command will be held (from ``t_k + latency`` to ``t_{k+1} + latency``,
Simpson's rule), so that on the nominal model the held command delivers the reference's impulse.

Why one state
-------------
With the position as the schedule, the position error is zero by construction and the along-track motion
leaves one state, the speed error. The other ten states (heave, pitch, roll, sway, yaw and their rates) are the
levitation's passively damped modes, which the encoder does not measure and the motor's along-track thrust
barely excites; they enter the along-track acceleration only through the small angles (the output map of
``track.xdot_m``), so they are left out of the design (and not out of the plant, which is the full model).

The reduced model
-----------------
Along the reference (state ``x_k``, inputs ``u_k``), from the exported Jacobians ``A = cart_ode_jac_x``,
``B = cart_ode_jac_u`` and the gradient ``c`` of the track speed ``track.xdot_m`` with respect to the state:
the along-track acceleration responds to a speed change along ``d`` (the smallest change of the body velocity
``[U, V, W]`` that changes the track speed by 1 m/s: ``c`` restricted to them, over its squared norm; the pair
moving faster along the rails, attitude unchanged) with ``a_v = c A d`` [1/s], and to the thrust with
``b = c B_F`` times the nominal ``motor.force_factor`` [1/kg] (the curvature of the output map, a product
of the small angles and body rates, is neglected). Scheduled on the position, the speed error obeys
``de/dt = (a_v - a_ref / v_ref) e + b dF``: the reference speed itself grows along the track at
``dv_ref/ds = a_ref / v_ref``. Over each interval ``dt_k`` (the samples, the last one ending at the release)
this is discretised exactly for a held ``dF`` (:func:`~catapult.control.riccati.zoh_scalar`), with ``v_ref``
kept above ``|a_ref| dt_k`` (the speed gained in one interval, so the first interval from rest stays finite).

The gains
---------
:func:`~catapult.control.riccati.riccati_backward` on ``sum_k (e_k / sigma_v)^2 + (dF_k / sigma_F)^2 +
(e_N / sigma_N)^2`` with the Bryson scales ``control.lqr_speed_scale_mps``, ``control.lqr_thrust_scale_N`` and
``control.lqr_release_speed_scale_mps`` (the release speed weighs most). The law runs compiled
(:mod:`catapult.runtime.compiled`): a CasADi Function of the measurement and the tables
(:func:`lqr_law_function`), its linear interpolation over the reference positions a parametric CasADi
interpolant, so one library serves every design of the same length.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from catapult.contract.model import CART_INPUTS, OUTPUTS, STATE
from catapult.contract.schema import P
from catapult.control.controller import LaunchController
from catapult.control.reference import Reference
from catapult.control.riccati import RiccatiSolution, riccati_backward, zoh_scalar
from catapult.control.settings import ControlSettings
from catapult.model.parameters import model_vector
from catapult.runtime.compiled import compiled
from catapult.runtime.functions import load

__all__ = ["LqrController", "LqrDesign", "design_lqr", "longitudinal_model", "lqr_law_function"]

_VELOCITY = STATE.span("U", "W")
#: Columns of the law's table at each reference position, in order (interleaved per knot).
TABLE_COLUMNS = ("feedforward_N", "speed_mps", "gain_Nspm")


@dataclass(frozen=True)
class LongitudinalModel:
    """The speed error's dynamics along the reference (see the module docstring), one entry per interval.

    Attributes
    ----------
    a_v : numpy.ndarray
        ``c A d``: the along-track acceleration's response to the speed [1/s].
    b : numpy.ndarray
        ``c B_F`` times the nominal force factor: its response to the thrust command [1/kg].
    alpha : numpy.ndarray
        ``a_v - a_ref / v_ref``, the scheduled error's rate [1/s].
    dt_s : numpy.ndarray
        The intervals [s].
    phi, gamma : numpy.ndarray
        The exact zero-order-hold discretisation over each interval [-, s/kg].
    """

    a_v: np.ndarray
    b: np.ndarray
    alpha: np.ndarray
    dt_s: np.ndarray
    phi: np.ndarray
    gamma: np.ndarray


@cache
def _track_speed_gradient() -> ca.Function:
    """``(x, u, p) -> c``, the gradient of ``track.xdot_m`` with respect to the state (1 x 12)."""
    outputs = load("cart_outputs", compiled=False)
    x, u, p = STATE.casadi_sym(ca.SX), CART_INPUTS.casadi_sym(ca.SX), P.casadi_sym(ca.SX)
    speed = OUTPUTS["track"].unpack(outputs.call({"x": x, "u": u, "p": p})["track"])["xdot_m"]
    gradient = ca.Function("track_speed_gradient", [x, u, p], [ca.jacobian(speed, x)], ["x", "u", "p"], ["c"])
    return compiled(gradient, label="the track speed's gradient")


def _mapped(name_or_fun: str | ca.Function, states: np.ndarray, inputs: np.ndarray, p: np.ndarray, rows: int
            ) -> np.ndarray:
    """A Function of ``(x, u, p)`` with a ``rows x 12`` output at every point, shape ``(n, rows, 12)``."""
    fun = load(name_or_fun) if isinstance(name_or_fun, str) else name_or_fun
    n = len(states)
    out = np.array(fun.map(n)(states.T, inputs.T, p), dtype=float)  # rows x (cols n), blocks side by side
    cols = out.shape[1] // n
    return out.reshape(rows, n, cols).transpose(1, 0, 2)


def longitudinal_model(reference: Reference) -> LongitudinalModel:
    """The reduced model of the module docstring along ``reference`` (its samples before the release).

    Parameters
    ----------
    reference : Reference
        The nominal launch.
    """
    config = reference.config
    n = len(reference.t_s) - 1
    states = reference.states[:n]
    inputs = np.column_stack([reference.thrust_N[:n] * config.motor.force_factor, reference.uav_thrust_N[:n]])
    p = model_vector(config)
    A = _mapped("cart_ode_jac_x", states, inputs, p, STATE.size)
    B = _mapped("cart_ode_jac_u", states, inputs, p, STATE.size)
    c = _mapped(_track_speed_gradient(), states, inputs, p, 1)[:, 0, :]
    d = np.zeros_like(c)
    d[:, _VELOCITY] = c[:, _VELOCITY] / np.sum(c[:, _VELOCITY] ** 2, axis=1, keepdims=True)
    a_v = np.einsum("ki,kij,kj->k", c, A, d)
    b = np.einsum("ki,ki->k", c, B[:, :, CART_INPUTS.index("F_motor")]) * config.motor.force_factor
    dt = np.diff(reference.t_s)
    accel = reference.accel_mps2[:n]
    speed = np.maximum(reference.speed_mps[:n], np.abs(accel) * dt)
    alpha = a_v - accel / speed
    phi, gamma = zoh_scalar(alpha, b, dt)
    return LongitudinalModel(a_v, b, alpha, dt, phi, gamma)


@dataclass(frozen=True)
class LqrDesign:
    """The gains of the position-scheduled LQR and the tables of its law.

    Attributes
    ----------
    reference : Reference
        The nominal launch it tracks.
    settings : ControlSettings
        Sampling, weights, limits.
    model : LongitudinalModel
        The reduced model along the reference.
    riccati : RiccatiSolution
        Gains ``K`` (N, 1, 1) [N per m/s] and cost-to-go ``P``.
    position_m : numpy.ndarray
        The knots: the reference's positions at its samples before the release [m].
    feedforward_N : numpy.ndarray
        The reference command averaged over each hold [N].
    speed_mps : numpy.ndarray
        The reference speed at the knots [m/s].
    gain_Nspm : numpy.ndarray
        The feedback gain at the knots [N per m/s].
    """

    reference: Reference
    settings: ControlSettings
    model: LongitudinalModel
    riccati: RiccatiSolution
    position_m: np.ndarray
    feedforward_N: np.ndarray
    speed_mps: np.ndarray
    gain_Nspm: np.ndarray

    @property
    def table(self) -> np.ndarray:
        """The law's table: :data:`TABLE_COLUMNS` at each knot, interleaved (knot-major), shape ``(3 n,)``."""
        return np.column_stack([self.feedforward_N, self.speed_mps, self.gain_Nspm]).ravel()


def _feedforward(reference: Reference, settings: ControlSettings, n: int) -> np.ndarray:
    """The reference command averaged over the hold of each sample (Simpson's rule on the reference's thrust,
    linear between its samples and held beyond the release)."""
    start = reference.t_s[:n] + settings.latency_s
    end = start + settings.period_s
    t, f = reference.t_s, reference.thrust_N
    return (np.interp(start, t, f) + 4 * np.interp((start + end) / 2, t, f) + np.interp(end, t, f)) / 6


def design_lqr(reference: Reference, settings: ControlSettings | None = None) -> LqrDesign:
    """The position-scheduled LQR of the module docstring about ``reference``.

    Parameters
    ----------
    reference : Reference
        The nominal launch, sampled at the controller's period.
    settings : ControlSettings, optional
        The weights, sampling and limits; those of ``reference.config`` when omitted.

    Raises
    ------
    ValueError
        When the reference was sampled at another period than ``settings.period_s``.
    """
    settings = ControlSettings.from_config(reference.config) if settings is None else settings
    steps = np.diff(reference.t_s)[:-1]
    if steps.size and not np.allclose(steps, settings.period_s, rtol=1e-9, atol=1e-12):
        raise ValueError(f"reference sampled every {steps[0]!r} s: expected the controller's period "
                         f"{settings.period_s!r} s (control.rate_Hz)")
    model = longitudinal_model(reference)
    n = len(model.phi)
    q, r, q_n = (1.0 / settings.speed_scale_mps ** 2, 1.0 / settings.thrust_scale_N ** 2,
                 1.0 / settings.release_speed_scale_mps ** 2)
    solution = riccati_backward(model.phi.reshape(n, 1, 1), model.gamma.reshape(n, 1, 1), np.array([[q]]),
                                np.array([[r]]), np.array([[q_n]]))
    position = reference.position_m[:n]
    return LqrDesign(reference, settings, model, solution, position, _feedforward(reference, settings, n),
                     reference.speed_mps[:n], solution.K[:, 0, 0])


@cache
def lqr_law_function(n: int) -> ca.Function:
    """``lqr_law(y[2], knots[n], table[3 n]) -> F_wanted`` (compiled): the law of the module docstring at the
    measured ``y = [s, v]``, the tables linear between the knots and held beyond them.

    Parameters
    ----------
    n : int
        Number of knots (>= 2).
    """
    y, knots, table = ca.MX.sym("y", 2), ca.MX.sym("knots", n), ca.MX.sym("table", 3 * n)
    lookup = ca.interpolant("lqr_table", "linear", [n], len(TABLE_COLUMNS))
    s = ca.fmin(ca.fmax(y[0], knots[0]), knots[n - 1])
    values = lookup(s, knots, table)
    wanted = values[0] - values[2] * (y[1] - values[1])
    fun = ca.Function("lqr_law", [y, knots, table], [wanted], ["y", "knots", "table"], ["F_wanted"])
    return compiled(fun, label=f"the LQR law ({n} knots)")


class LqrController(LaunchController):
    """The position-scheduled LQR launch controller (a :class:`~catapult.simulate.closed_loop.SampledController`).

    Parameters
    ----------
    design : LqrDesign
        Its gains and tables (:func:`design_lqr`).

    Examples
    --------
    >>> from catapult.control import LqrController, Reference
    >>> controller = LqrController.for_launch(nominal_config, profile)        # doctest: +SKIP
    >>> simulate_launch(true_config, profile, controller=controller)          # doctest: +SKIP
    """

    designer = staticmethod(design_lqr)

    def __init__(self, design: LqrDesign) -> None:
        super().__init__(design.settings, design.reference.release_speed_mps)
        self.design = design
        fun = lqr_law_function(len(design.position_m))
        self._y, self._knots, self._table = np.zeros(2), np.array(design.position_m), np.array(design.table)
        self._out = np.zeros(1)
        self._buffer, self._eval = self._bind(fun, (self._y, self._knots, self._table), (self._out,))
        self._lock = threading.Lock()

    def __repr__(self) -> str:
        return (f"LqrController({len(self.design.position_m)} knots, {1 / self.period_s:g} Hz, target "
                f"{self.target_speed_mps:.6g} m/s)")

    def law(self, position_m: float, speed_mps: float, previous_N: float) -> float:
        """``F_ff(s) - K(s) (v - v_ref(s))`` [N] (compiled).

        Parameters
        ----------
        position_m, speed_mps : float
            Measured track position [m] and speed [m/s].
        previous_N : float
            The previous command (unused by this law).
        """
        with self._lock:
            self._y[0], self._y[1] = position_m, speed_mps
            self._eval()
            return float(self._out[0])
