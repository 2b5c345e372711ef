"""A shrinking-horizon model-predictive launch controller: one real-time SQP iteration per sample.

What it solves
--------------
At every sample the law re-plans the REMAINING launch, from the measured track position ``s`` to the release
position ``s_R`` (the end of the plan's powered section), on ``N = control.mpc_nodes`` intervals of equal
length ``ds = (s_R - s_0) / N`` (a position grid: the release is a position and the encoder measures the
position, so the horizon shrinks with the track left and always ends at the release):

``min  sum_{j=1..N-1} ((v_j - v_ref(s_j)) / sigma_v)^2 + sum_{j=0..N-1} ((F_j - F_ref(s_j)) / sigma_F)^2
+ (sigma / sigma_R)^2``

``s.t. v_N - sigma = v_target`` (the release speed), ``|F_j| <= F_max``, ``|F_0 - F_prev| <= S T``,
``|F_{j+1} - F_j| <= S dt_j`` (the motor's slew limit ``S`` over the interval's duration ``dt_j``),

the thrust ``F_j`` held over interval ``j``, the speeds ``v_j`` predicted by the reduced model below from the
estimated state. ``sigma_v = control.mpc_speed_scale_mps`` and ``sigma_F = control.mpc_thrust_scale_N`` are
Bryson scales of the tracking cost; the release-speed condition is hard, relaxed only by the slack ``sigma``
whose scale ``control.mpc_release_slack_scale_mps`` is so small that it is zero to round-off whenever the
motor's limits can reach the target, and keeps the QP feasible when they cannot (then the slack says by how
much the release will miss). The first interval's thrust is the command.

The reduced prediction model
----------------------------
The same longitudinal reduction as the LQR (:func:`catapult.control.lqr.longitudinal_model`, from the exported
Jacobians ``cart_ode_jac_x``, ``cart_ode_jac_u`` along the reference launch): the along-track acceleration is

``a(s, v, F) = a_ref(s) + a_v(s) (v - v_ref(s)) + b(s) (F - F_ref(s)) + d``,

the reference's acceleration, speed and commanded thrust and the two sensitivities linear between the reference's
positions, plus ``d``, the estimated disturbance (below). In the position domain ``d(v^2/2)/ds = a``: each
interval is one step of Heun's method on the kinetic energy, its duration ``dt_j = 2 ds / (v_j + v_{j+1})``
(exact under a constant acceleration). The speed's dependence on the thrust is nonlinear (the square root, the
scheduling on the position): the QP is its Gauss-Newton linearisation.

One real-time iteration, condensed
----------------------------------
The decision variables are the ``N`` thrusts and the slack (single shooting: the speeds are eliminated, the QP
is dense in ``N + 1`` variables with ``N + 1`` constraint rows, which the active-set QP solver ``qrqp`` solves;
at ``N = 20`` the whole step takes about 0.1 ms, ``benchmarks/bench_mpc.py``). The iteration is linearised at
the previous sample's solution shifted onto the new grid (its thrusts linear between its nodes, at the new
nodes); the Gauss-Newton Hessian ``J'J`` of the residuals above and their gradient, the release row's Jacobian
and the slew rows are CasADi derivatives of the prediction; one QP solve gives the step, and the solution is
the warm start plus the step (one SQP iteration per sample, the real-time iteration of Diehl et al.,
"Real-time optimization for large scale nonlinear processes", 2001). The slew rows use the interval durations
of the linearisation point.

Offset-free: the disturbance estimate
-------------------------------------
The reduced model is nominal; the true pair is heavier or lighter, its drag and its motor's force factor differ.
A two-state observer (speed ``v`` and disturbance ``d``, the constant-disturbance model ``dv/dt = a + d``,
``dd/dt = 0``) predicts the measured speed from the last sample with the commands actually held over it (the
command of sample ``k - 2`` for the latency, then that of ``k - 1``) and corrects both with the innovation
``e``: ``v <- v^- + l_1 e``, ``d <- d + l_2 e / T``, with ``l_1 = 1 - p^2``, ``l_2 = (1 - p)^2`` (the
estimation error's two poles at ``p = exp(-T / tau)``, ``tau = control.mpc_observer_time_constant_s``). It
also filters the encoder's speed noise. The horizon starts ``control.latency_s`` after the sample, the state
predicted over the latency with the command still held.

Why this design
---------------
* A position grid, not a time grid: the release is a position, so a grid over the track left ends exactly
  there with no free final time; the horizon shrinks with the track and the last intervals, the ones that set
  the release speed, are the shortest and so the most accurate.
* The reduced longitudinal model, not the 12-state pair: the encoder measures only position and speed, the
  levitation's modes are passively damped and barely excited by the thrust (:mod:`catapult.control.lqr`), and
  the along-track dynamics is what sets the release speed; the observer's disturbance absorbs what the reduction
  and the nominal parameters leave out (offset-free, so the release speed is hit when the model is off).
* One Gauss-Newton SQP iteration per sample (real-time iteration), not a converged NLP: the plan changes little
  from one 1 ms sample to the next, so one iteration from the shifted plan tracks the optimum; a tracking
  cost makes the Gauss-Newton Hessian positive definite without second derivatives.
* Condensed, single shooting: with one state and one input per interval the states are cheaply eliminated and
  the QP is dense with ``N + 1`` variables; at ``N = 20`` a dense active-set solver is the natural fit. ``qrqp``
  is generated by CasADi as self-contained C (no external library, no heap), so the same step runs compiled
  from Python and in the drive. HPIPM exploits the uncondensed stage structure instead (CasADi's interface
  needs the OCP's stage dimensions), which a 21-variable dense QP does not need.
* 20 intervals (``control.mpc_nodes``): the reference thrust and speed vary smoothly over the 8 m powered
  section; 20 intervals keep the prediction's discretisation error below 2e-5 m/s of release speed on the
  exact model (the test) at about 0.1 ms per sample in C (``benchmarks/bench_mpc.py``).

Where it runs
-------------
The observer, the shift, the QP's data, the QP solve (``qrqp``) and the update are one CasADi Function
(:func:`mpc_step_function`), compiled (:mod:`catapult.runtime.compiled`; the virtual machine is only the
fallback) and the same Function is generated as C for the drive (:func:`catapult.control.codegen.write_mpc_c`).
Its QP's health is checked inside the step: the KKT residual of the returned step (stationarity with the
returned multipliers, and the violation of the rows and bounds) is an output; above :data:`QP_TOLERANCE` (or
not finite) the step is a failure: the command is then the warm start's first thrust (the previous plan,
shifted) and the failure is counted (:attr:`MpcController.failures`, ``summary["controller_failures"]``). When
the compiled solver gives up altogether (its evaluation returns an error: an ill-posed QP, e.g. a release speed
far out of the motor's reach), the last plan's thrust at the measured position flies, counted the same way. The
command then still passes the motor's limits of :class:`~catapult.control.controller.LaunchController`.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from catapult.control.controller import LaunchController
from catapult.control.lqr import LongitudinalModel, longitudinal_model
from catapult.control.reference import Reference
from catapult.control.settings import ControlSettings
from catapult.runtime.compiled import compiled
from catapult.simulate.errors import InputRejected

__all__ = ["MEMORY_LAYOUT", "QP_TOLERANCE", "SETTINGS_LAYOUT", "TABLE_COLUMNS", "MpcController", "MpcDesign",
           "MpcStep", "design_mpc", "mpc_qp_function", "mpc_step_function"]

#: Columns of the prediction model's table at each reference position (interleaved per knot).
TABLE_COLUMNS = ("speed_mps", "accel_mps2", "thrust_N", "accel_per_speed_1ps", "accel_per_thrust_1pkg")
#: The step's memory from one sample to the next, in order (``N`` the nodes): the estimated speed [m/s] and
#: disturbance [m/s^2], the last measured position [m], the command of the sample before the last [N], a flag
#: (1 before the first sample), the last solution's thrusts [N] and its nodes' positions [m].
MEMORY_LAYOUT = ("speed_estimate_mps", "disturbance_mps2", "last_position_m", "command_before_last_N", "fresh",
                 "plan_N[N]", "plan_nodes_m[N]")
#: The step's ``settings`` input, in order: sample period [s], latency [s], the motor's force [N] and slew [N/s]
#: limits, the speed [m/s], thrust [N] and release-slack [m/s] scales, the observer's time constant [s].
SETTINGS_LAYOUT = ("period_s", "latency_s", "max_force_N", "max_slew_Nps", "speed_scale_mps", "thrust_scale_N",
                   "release_slack_scale_mps", "observer_time_constant_s")
#: Largest KKT residual of an accepted QP step (thrust in N, speeds in m/s; the residuals are scaled).
QP_TOLERANCE = 1e-6
_HEAD = 5
#: Speed below which the prediction's square root is kept finite [m/s] (the first sample starts at rest).
_MIN_SPEED = 1e-3


@dataclass(frozen=True)
class MpcDesign:
    """The tables and settings of the MPC law (:func:`design_mpc`).

    Attributes
    ----------
    reference : Reference
        The nominal launch whose release speed is the target and whose linearisation is the model.
    settings : ControlSettings
        Sampling, limits, the MPC's nodes, scales and observer.
    model : LongitudinalModel
        The reduced model along the reference.
    knots_m : numpy.ndarray
        The reference's positions, the release last [m].
    table : numpy.ndarray
        :data:`TABLE_COLUMNS` at each knot, interleaved (knot-major), shape ``(5 n,)``.
    """

    reference: Reference
    settings: ControlSettings
    model: LongitudinalModel
    knots_m: np.ndarray
    table: np.ndarray

    @property
    def nodes(self) -> int:
        """Intervals of the horizon ``N``."""
        return self.settings.mpc_nodes

    @property
    def settings_vector(self) -> np.ndarray:
        """The step's ``settings`` input (:data:`SETTINGS_LAYOUT`)."""
        s = self.settings
        return np.array([s.period_s, s.latency_s, s.max_force_N, s.max_slew_Nps, s.mpc_speed_scale_mps,
                         s.mpc_thrust_scale_N, s.mpc_release_slack_scale_mps, s.mpc_observer_time_constant_s])

    @property
    def release_position_m(self) -> float:
        """The horizon's end [m]."""
        return self.reference.release_position_m

    def initial_memory(self, holding_thrust_N: float) -> np.ndarray:
        """The step's memory before a launch (:data:`MEMORY_LAYOUT`): at rest, no disturbance, the plan the
        reference's thrust at ``N`` nodes over the whole track.

        Parameters
        ----------
        holding_thrust_N : float
            The thrust held at rest [N].
        """
        n = self.nodes
        nodes = np.linspace(0.0, self.release_position_m, n + 1)[:n]
        plan = np.interp(nodes, self.knots_m, self.table[2::len(TABLE_COLUMNS)])
        return np.concatenate([[0.0, 0.0, 0.0, holding_thrust_N, 1.0], plan, nodes])


def design_mpc(reference: Reference, settings: ControlSettings | None = None) -> MpcDesign:
    """The MPC's prediction tables along ``reference`` (see the module docstring).

    Parameters
    ----------
    reference : Reference
        The nominal launch, sampled at the controller's period.
    settings : ControlSettings, optional
        Those of ``reference.config`` when omitted.

    Raises
    ------
    InputRejected
        A latency longer than the sample period (``control.latency_s``): the observer holds one command over
        the latency.
    """
    settings = ControlSettings.from_config(reference.config) if settings is None else settings
    if settings.latency_s > settings.period_s:
        raise InputRejected(f"control.latency_s = {settings.latency_s!r} s: the MPC expects a latency of at most one "
                            f"sample period ({settings.period_s!r} s, 1 / control.rate_Hz)", field="control.latency_s")
    model = longitudinal_model(reference)

    def padded(values: np.ndarray) -> np.ndarray:
        return np.concatenate([values, values[-1:]])

    columns = (reference.speed_mps, reference.accel_mps2, reference.thrust_N, padded(model.a_v), padded(model.b))
    return MpcDesign(reference, settings, model, np.array(reference.position_m),
                     np.column_stack(columns).ravel())


@cache
def _functions(knots: int, nodes: int) -> tuple[ca.Function, ca.Function]:
    """The step and its QP's data (see :func:`mpc_step_function`), on the virtual machine."""
    N = int(nodes)
    parameters = ca.MX.sym("settings", len(SETTINGS_LAYOUT))
    (T, L, max_force_N, max_slew_Nps, speed_scale_mps, thrust_scale_N, release_slack_scale_mps,
     observer_time_constant_s) = (parameters[i] for i in range(len(SETTINGS_LAYOUT)))
    width = len(TABLE_COLUMNS)
    y, previous = ca.MX.sym("y", 2), ca.MX.sym("previous")
    memory = ca.MX.sym("memory", _HEAD + 2 * N)
    knot, table, target = ca.MX.sym("knots", knots), ca.MX.sym("table", width * knots), ca.MX.sym("target", 2)
    lookup = ca.interpolant("mpc_table", "linear", [knots], width, {"lookup_mode": ["binary"]})
    shift = ca.interpolant("mpc_shift", "linear", [N], 1)
    s_release, v_target = target[0], target[1]

    def reference_at(s: ca.MX) -> ca.MX:
        return lookup(ca.fmin(ca.fmax(s, knot[0]), knot[knots - 1]), knot, table)

    def accel(s: ca.MX, v: ca.MX, force: ca.MX, d: ca.MX) -> ca.MX:
        r = reference_at(s)
        return r[1] + r[3] * (v - r[0]) + r[4] * (force - r[2]) + d

    # The observer (module docstring): the speed and the disturbance from the last sample's prediction.
    v_est, d_est, s_last, before_last, fresh = (memory[i] for i in range(_HEAD))
    plan, plan_nodes = memory[_HEAD:_HEAD + N], memory[_HEAD + N:]
    held = (L * before_last + (T - L) * previous) / T
    v_pred = v_est + T * accel(s_last, v_est, held, d_est)
    pole = ca.exp(-T / observer_time_constant_s)
    innovation = y[1] - v_pred
    v_now = ca.if_else(fresh > 0.5, y[1], v_pred + (1 - pole ** 2) * innovation)
    d_now = ca.if_else(fresh > 0.5, 0.0, d_est + (1 - pole) ** 2 * innovation / T)
    # Over the latency the previous command is held.
    a_now = accel(y[0], v_now, previous, d_now)
    s0 = y[0] + v_now * L + 0.5 * a_now * L ** 2
    v0 = ca.fmax(v_now + a_now * L, 0.0)
    ds = ca.fmax((s_release - s0) / N, 1e-9)
    grid = s0 + ds * ca.DM(np.arange(N + 1))
    # The warm start: the last plan, linear between its nodes, at the new nodes.
    guess = ca.vertcat(*[shift(ca.fmin(ca.fmax(grid[j], plan_nodes[0]), plan_nodes[N - 1]), plan_nodes, plan)
                         for j in range(N)])

    forces = ca.MX.sym("F", N)
    speeds, durations = [v0], []
    for j in range(N):
        v_j = speeds[-1]
        energy = 0.5 * v_j ** 2
        k1 = accel(grid[j], v_j, forces[j], d_now)
        trial = ca.sqrt(ca.fmax(2 * (energy + ds * k1), _MIN_SPEED ** 2))
        k2 = accel(grid[j + 1], trial, forces[j], d_now)
        v_next = ca.sqrt(ca.fmax(2 * (energy + ds * (k1 + k2) / 2), _MIN_SPEED ** 2))
        durations.append(2 * ds / (v_j + v_next))
        speeds.append(v_next)
    v_all = ca.vertcat(*speeds[1:])
    refs = [reference_at(grid[j]) for j in range(N + 1)]
    v_ref = ca.vertcat(*[refs[j][0] for j in range(1, N)])
    f_ref = ca.vertcat(*[refs[j][2] for j in range(N)])
    residual = ca.vertcat((v_all[:N - 1] - v_ref) / speed_scale_mps, (forces - f_ref) / thrust_scale_N)
    prediction = ca.Function("mpc_prediction", [forces, y, previous, memory, knot, table, target, parameters],
                             [residual, ca.jacobian(residual, forces), v_all[N - 1],
                              ca.jacobian(v_all[N - 1], forces), ca.vertcat(*durations)])
    r, jr, v_end, jv, dt = prediction(guess, y, previous, memory, knot, table, target, parameters)

    # The condensed QP in the scaled step w = [dF / sigma_F (N), slack / sigma_R]: Gauss-Newton on the residuals
    # (the slack's residual is w_N itself), so that the Hessian is near the identity and the release row's
    # slack column is the tiny sigma_R.
    scale = ca.vertcat(ca.repmat(thrust_scale_N, N, 1), release_slack_scale_mps)
    jr_w = ca.horzcat(jr * thrust_scale_N, ca.DM.zeros(jr.shape[0], 1))
    hessian = ca.mtimes(jr_w.T, jr_w) + ca.diag(ca.DM(np.concatenate([np.zeros(N), [1.0]])))
    gradient = ca.mtimes(jr_w.T, r)
    slew = max_slew_Nps * dt
    difference = np.zeros((N - 1, N + 1))
    difference[np.arange(N - 1), np.arange(N - 1)] = -1.0
    difference[np.arange(N - 1), np.arange(1, N)] = 1.0
    rows = ca.vertcat(ca.horzcat(jv * thrust_scale_N, -release_slack_scale_mps), ca.DM(difference) * thrust_scale_N)
    steps = guess[1:] - guess[:N - 1]
    lower_rows = ca.vertcat(v_target - v_end, -slew[:N - 1] - steps)
    upper_rows = ca.vertcat(v_target - v_end, slew[:N - 1] - steps)
    first_lo = ca.fmax(-max_force_N, previous - max_slew_Nps * T)
    first_hi = ca.fmin(max_force_N, previous + max_slew_Nps * T)
    lower_x = ca.vertcat(first_lo - guess[0], -max_force_N - guess[1:], -ca.inf) / scale
    upper_x = ca.vertcat(first_hi - guess[0], max_force_N - guess[1:], ca.inf) / scale
    solver = ca.conic("mpc_qp", "qrqp", {"h": hessian.sparsity(), "a": rows.sparsity()},
                      {"print_iter": False, "print_header": False, "print_info": False, "error_on_fail": False,
                       "max_iter": 200})
    sol = solver(h=hessian, g=gradient, a=rows, lba=lower_rows, uba=upper_rows, lbx=lower_x, ubx=upper_x)
    w, lam_a, lam_x = sol["x"], sol["lam_a"], sol["lam_x"]
    step = w * scale
    # The KKT residual of the returned step: stationarity relative to its largest term, the rows' and bounds'
    # violations in their own units (m/s, N).
    act = ca.mtimes(rows, w)
    terms = (ca.mtimes(hessian, w), gradient, ca.mtimes(rows.T, lam_a), lam_x)
    size = ca.fmax(1.0, ca.mmax(ca.vertcat(*[ca.mmax(ca.fabs(term)) for term in terms])))
    stationarity = ca.mmax(ca.fabs(terms[0] + terms[1] + terms[2] + terms[3])) / size
    violation = ca.fmax(ca.fmax(ca.mmax(act - upper_rows), ca.mmax(lower_rows - act)),
                        ca.mmax(ca.fmax(w - upper_x, lower_x - w) * scale))
    # fmax and mmax pass over a NaN: a NaN or infinite solution is caught by its sum (NaN < inf is false).
    finite = ca.fabs(ca.sum1(w) + ca.sum1(lam_a) + ca.sum1(lam_x)) < ca.inf
    kkt = ca.if_else(finite, ca.fmax(stationarity, ca.fmax(violation, 0.0)), ca.inf)
    ok = kkt <= QP_TOLERANCE
    new_plan = ca.if_else(ok, guess + step[:N], guess)
    wanted = new_plan[0]
    new_memory = ca.vertcat(v_now, d_now, y[0], previous, 0.0, new_plan, grid[:N])
    info = ca.vertcat(kkt, ca.if_else(ok, step[N], 0.0), d_now, stationarity, violation)
    names = ["y", "previous", "memory", "knots", "table", "target", "settings"]
    inputs = [y, previous, memory, knot, table, target, parameters]
    step_fun = ca.Function("mpc_step", inputs, [wanted, new_memory, info], names,
                           ["F_wanted", "memory_next", "info"])
    qp_fun = ca.Function("mpc_qp_data", inputs,
                         [hessian, gradient, rows, lower_rows, upper_rows, lower_x, upper_x, guess, scale], names,
                         ["h", "g", "a", "lba", "uba", "lbx", "ubx", "guess_N", "scale"])
    return step_fun, qp_fun


@cache
def mpc_step_function(knots: int, nodes: int, *, compile: bool = True) -> ca.Function:
    """``mpc_step(y[2], previous, memory, knots[n], table[5 n], target[2], settings[8]) -> (F_wanted, memory_next,
    info[5])``.

    One sample of the law of the module docstring. ``y = [s, v]`` measured, ``previous`` the last command [N],
    ``memory`` of :data:`MEMORY_LAYOUT`, the tables of :class:`MpcDesign`, ``target = [s_R, v_target]``,
    ``settings`` of :data:`SETTINGS_LAYOUT` (inputs, so that one library serves every design of the same size).
    ``info = [kkt, slack_mps, disturbance_mps2, stationarity, violation]``: the QP step's KKT residual (the step
    failed when it is above :data:`QP_TOLERANCE` or not finite), the release row's slack, the disturbance
    estimate, and the KKT residual's two parts.

    Parameters
    ----------
    knots, nodes : int
        Reference knots ``n`` (>= 2) and horizon intervals ``N`` (>= 2).
    compile : bool
        Through :func:`catapult.runtime.compiled` (False: the virtual machine, for the C generator).
    """
    fun = _functions(int(knots), int(nodes))[0]
    return compiled(fun, label=f"the MPC step ({nodes} nodes, {knots} knots)") if compile else fun


def mpc_qp_function(knots: int, nodes: int) -> ca.Function:
    """``mpc_qp_data(...) -> (h, g, a, lba, uba, lbx, ubx, guess_N, scale)``: the QP one step of
    :func:`mpc_step_function` solves at the same inputs (virtual machine; for checking the step against another
    QP solver): ``min w' h w / 2 + g' w`` s.t. ``lba <= a w <= uba``, ``lbx <= w <= ubx``, the new plan
    ``guess_N + (w * scale)[:N]``.

    Parameters
    ----------
    knots, nodes : int
        As for :func:`mpc_step_function`.
    """
    return _functions(int(knots), int(nodes))[1]


@dataclass(frozen=True)
class MpcStep:
    """One sample's diagnostics (:attr:`MpcController.last`).

    Attributes
    ----------
    kkt : float
        The QP step's KKT residual (:data:`QP_TOLERANCE`).
    failed : bool
        The QP step was rejected (the previous plan flew).
    slack_mps : float
        The release row's slack: the predicted miss of the release speed [m/s].
    disturbance_mps2 : float
        The disturbance estimate [m/s^2].
    """

    kkt: float
    failed: bool
    slack_mps: float
    disturbance_mps2: float


class MpcController(LaunchController):
    """The shrinking-horizon MPC launch controller (a :class:`~catapult.simulate.closed_loop.SampledController`).

    Parameters
    ----------
    design : MpcDesign
        Its tables (:func:`design_mpc`).

    Attributes
    ----------
    failures : int
        Samples of the current launch whose QP step was rejected (module docstring).
    last : MpcStep or None
        The last sample's diagnostics.

    Examples
    --------
    >>> controller = MpcController.for_optimum(best)                        # doctest: +SKIP
    >>> simulate_launch(true_config, best.profile_table(), controller=controller).summary  # doctest: +SKIP
    """

    designer = staticmethod(design_mpc)

    def __init__(self, design: MpcDesign) -> None:
        super().__init__(design.settings, design.reference.release_speed_mps)
        self.design = design
        s = design.settings
        fun = mpc_step_function(len(design.knots_m), s.mpc_nodes)
        n = s.mpc_nodes
        self._y, self._held = np.zeros(2), np.zeros(1)
        self._memory, self._memory_out = design.initial_memory(0.0), np.zeros(_HEAD + 2 * n)
        self._knots, self._table = np.array(design.knots_m), np.array(design.table)
        self._target = np.array([design.release_position_m, design.reference.release_speed_mps])
        self._settings = design.settings_vector
        self._out, self._info = np.zeros(1), np.zeros(5)
        self._buffer, self._eval = self._bind(
            fun, (self._y, self._held, self._memory, self._knots, self._table, self._target, self._settings),
            (self._out, self._memory_out, self._info))
        self._lock = threading.Lock()
        self.failures = 0
        self.last: MpcStep | None = None

    def __repr__(self) -> str:
        return (f"MpcController({self.design.nodes} nodes, {1 / self.period_s:g} Hz, target "
                f"{self.target_speed_mps:.6g} m/s)")

    def start(self, holding_thrust_N: float) -> None:
        """Reset before a launch (noise, memory, failure count; see :meth:`LaunchController.start`).

        Parameters
        ----------
        holding_thrust_N : float
            The thrust held at rest [N].
        """
        super().start(holding_thrust_N)
        self._memory[:] = self.design.initial_memory(holding_thrust_N)
        self.failures = 0
        self.last = None

    def law(self, position_m: float, speed_mps: float, previous_N: float) -> float:
        """The first thrust of the re-planned remaining launch [N] (one real-time iteration, compiled).

        Parameters
        ----------
        position_m, speed_mps : float
            Measured track position [m] and speed [m/s].
        previous_N : float
            The previous command [N].
        """
        with self._lock:
            self._y[0], self._y[1], self._held[0] = position_m, speed_mps, previous_N
            self._eval()
            if self._buffer.ret() != 0:  # the compiled QP solver gave up (an ill-posed QP): the last plan flies
                return self._fall_back(position_m, speed_mps, previous_N)
            self._memory[:] = self._memory_out
            kkt = float(self._info[0])
            failed = not kkt <= QP_TOLERANCE
            self.failures += failed
            self.last = MpcStep(kkt, failed, float(self._info[1]), float(self._info[2]))
            return float(self._out[0])

    def _fall_back(self, position_m: float, speed_mps: float, previous_N: float) -> float:
        """A failed evaluation: count it, fly the last plan's thrust at ``position_m``, restart the observer's
        speed from the measurement (its disturbance kept)."""
        n, memory = self.design.nodes, self._memory
        plan, nodes = memory[_HEAD:_HEAD + n], memory[_HEAD + n:]
        command = float(np.interp(position_m, nodes, plan))
        memory[:4] = speed_mps, memory[1], position_m, previous_N
        self.failures += 1
        self.last = MpcStep(float("inf"), True, 0.0, float(memory[1]))
        return command
