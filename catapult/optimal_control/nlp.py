"""The transcribed launch NLP: decision vector, constraint rows, bounds, and unpacking a solution.

:class:`LaunchNLP` spells out the order and the dimensions of the decision vector and of the constraints. It
composes the decision-vector view (:class:`~.decision.DecisionVector`: the named layout, the positions of its
parts, the scales, packing and unpacking), the stages (:mod:`~.stages`: each kind of stage's functions) and the row
assembly (:mod:`~.rows`: each stage's rows in ``g`` and their metadata: kind, record, stage, point, scale), and gives
the bounds.

Derivatives: every stage depends on its own variables only, so the constraint Jacobian, the objective gradient
and the Lagrangian Hessian are assembled from each kind of stage's own derivatives, mapped over the stages
(:mod:`~.derivatives`), compiled by default; ``casadi.cse`` merges the solve for ``nu_dot`` that ``cart_ode``
and ``cart_outputs`` share at each point.
"""

from __future__ import annotations

import os
import time

import casadi as ca
import numpy as np

from catapult.contract.layout import Layout
from catapult.contract.model import CART_INPUTS, STATE
from catapult.model.attachment import quasi_static_state
from catapult.model.equilibrium import rest_equilibrium
from catapult.model.parameters import model_vector
from catapult.optimal_control.constraints import Constraint
from catapult.optimal_control.decision import DecisionVector, Scales, Unpacked
from catapult.optimal_control.derivatives import Assembly, StageFamily
from catapult.optimal_control.layouts import (
    INTEGRANDS,
    POWERED_GLOBALS,
    TERMINAL,
    PhaseName,
    powered_z,
)
from catapult.optimal_control.phases import Box, braking_phase, powered_phase
from catapult.optimal_control.problem import PROBLEM_VECTOR, LaunchProblem, Objective
from catapult.optimal_control.rows import RowAssembly
from catapult.optimal_control.stages import (
    interval_stage,
    stage_constants,
    take,
    terminal_stage,
    weight,
)
from catapult.optimal_control.transcription import Transcription, braking_count
from catapult.runtime.compiled import compilation_enabled
from catapult.simulate.options import AttachmentModel

__all__ = ["LaunchNLP", "Scales", "Unpacked", "default_threads"]

_DURATION_RANGE_S = (1e-3, 120.0)
#: Boxes on y_f [m], phi, theta, psi [rad] that the gap bounds imply with a wide margin (a 30 mm gap spread
#: over containers 0.1 m apart is 0.3 rad): never active at a solution, they keep early iterates away from
#: attitudes where the levitation law turns attractive and the Lagrangian strongly indefinite.
_STATE_BOX = {"y_f": 0.1, "phi": 0.5, "theta": 0.5, "psi": 0.5}
_PEAK_RANGE_MPS2 = 1e3
#: The prefix of the UAV's states in the two-body model's powered state (:data:`~.layouts.TWO_BODY_POWERED_Z`).
_UAV = "uav_"


def default_threads(compiled: bool) -> int:
    """The threads that evaluate the stage functions of an NLP by default: one for compiled stages, two (when the
    machine has them) on the virtual machine; never more than ``OMP_NUM_THREADS`` when it is set (a study's Dask
    workers run one thread each: :data:`catapult.studies.engine.WORKER_ENV` sets it to 1, one worker per core).

    Compiled stages stay serial although the RK4 multiple-shooting stage's exact Hessian is heavy (201,759
    instructions; the figures below were measured at 245,324, 255 us a stage, before the dense-output midpoint
    rows): on this 2-core machine, idle, two threads shortened the real-time step (the
    solver's part 0.051 s against 0.061 s, median of 12; the preparation 0.025 s against 0.034 s) and the warm
    re-solve (0.210 s against 0.239 s) but not the cold solve (0.309 s against 0.291 s), and at a load of 4.4 the
    cold solve took 0.78 s on two against 0.61 s on one. ``LaunchOptimizer(..., threads=2)`` asks for them.

    Parameters
    ----------
    compiled : bool
        Whether the stage functions run compiled.
    """
    cores = os.cpu_count() or 1
    limit = os.environ.get("OMP_NUM_THREADS", "")
    if limit.isdigit() and int(limit) >= 1:
        cores = min(cores, int(limit))
    return 1 if compiled else min(2, cores)


class LaunchNLP:
    """The launch problem transcribed into one NLP, built once and re-solved with new bounds and parameters.

    Decision vector ``w`` (scaled: physical value = scale times entry, the scales of the solve,
    :meth:`variable_scales`), stage by stage, the order
    fatrop's Riccati recursion needs (states ``X_k`` then controls ``U_k`` of each stage)::

        stage k = 0 .. N-1 (powered interval k)  X_k = [x (12), F, T_p, a_peak]   (15)
                                                 U_k = [dF/dt, H_k]             (1 + 13 n_h)
        stage N (the release node)               X_N = [x (12), F, T_p, a_peak] (15)
                                                 U_N = [T_b]                    (1; none without braking)
        stage N+1+j, j = 0 .. Nb-1 (braking j)   X   = [x (12), T_b]            (13)
                                                 U   = [B, H]                   (1 + 12 n_hb)
        stage N+Nb+1 (the stop)                  X   = [x (12), T_b]            (13), no control

    On the two-body model (:attr:`~.problem.LaunchProblem.model`) the powered stages' ``x`` is the cart's and the
    UAV's 24 states (:data:`~.layouts.TWO_BODY_POWERED_Z`, :attr:`powered_z`: 27 entries in ``X_k``, 25 per
    helper), the release carries the cart's 12 into the braking phase, and the start is
    :meth:`start_state`.

    ``x`` is the 12-state of the contract (``[x_f, y_f, z_f, phi, theta, psi, U, V, W, P, Q, R]``), ``F`` the
    thrust [N], ``T_p``/``T_b`` the phase durations [s] and ``a_peak`` [m/s^2] the epigraph slack (phase
    globals, repeated on every stage so that each stage depends on its own variables only), ``H`` the
    transcription's helper states (the ``n_h`` collocation states of the interval, each ``[x, F]`` in the
    powered phase and ``x`` in the braking phase; none for multiple shooting), ``B`` the braking force [N].
    So the layout has ``N (16 + 13 n_h) + 15 + 1 + Nb (14 + 12 n_hb) + 13`` entries (the ``+ 1`` and the braking
    terms vanish without braking; ``n_w`` with :attr:`shared_nodes` is ``13 N + 12 Nb`` fewer); ``n_h = degree``
    for collocation, ``N`` and ``Nb`` the transcription's interval counts.
    This order is declared once, as the named layout :attr:`layout` (:func:`~.layouts.decision_layout`), held by
    the view :attr:`decision` (:class:`~.decision.DecisionVector`, with the positions of every part, ``idx_*``):
    :meth:`indices` and :meth:`nodes` find any part by name (``"powered.U.H"``, ``"X.z.thrust_N"``).

    Shared nodes (:attr:`shared_nodes`, IPOPT with Radau collocation): the last collocation point of an
    interval is its end, so the state of every node after the first *is* the last collocation state before
    it. IPOPT's ``w`` then holds it once (the layout above keeps both names, and :meth:`indices` gives both
    the same position) and ``g`` drops the ``13`` (``12`` braking) gap-closing rows that would say
    ``z_{k+1} = H_k,last``: ``n_w`` and ``n_g`` are ``13 N + 12 Nb`` smaller, and each IPOPT iteration cheaper.
    The phase globals keep one copy per stage, so that every stage depends only on its own variables (one copy
    for all would couple every stage to it: a denser KKT system). fatrop's layout stays stage by stage as above
    (:attr:`structure`). The figures are in ``benchmarks/README.md``.

    Constraint rows ``g`` (``n_g``), stage by stage: first the gap-closing rows ``X_{k+1} - Phi_k(X_k, U_k) = 0``
    (:attr:`ConstraintKind.DYNAMICS`, ``nx`` of the next stage: the transcription's ``z_end`` and the globals
    carried over; at the release node the cart's state is carried into the braking phase and ``T_b = U_N``),
    then the stage's own rows: collocation equations (``13 n_h`` or ``12 n_hb``), the path constraints at the
    node (4 gaps, UAV acceleration, hook force squared, power, then the node-only peak epigraph: 8 rows in the
    powered phase, 4 gaps in the braking phase, none at the first braking node which is the release node), the
    path constraints at the interval's interior collocation points (7 or 4 rows each) and at the release and
    stop nodes the two terminal rows (speed, position). Every row has a :class:`ConstraintKind`, a stage, a
    point (0 the node, ``j >= 1`` the j-th interior point, -1 a terminal row) and a scale (scaled row =
    physical row / scale).

    Parameters
    ----------
    problem : LaunchProblem
        The problem it is built for: only its structure is fixed by it (its ``braking`` flag, model, rail, user
        constraints and terms: :meth:`check_compatible`); any problem of that structure can be solved with the
        result (:meth:`bounds`, :meth:`parameters`), each in its own scales.
    transcription : Transcription
        :class:`~.transcription.MultipleShooting` or :class:`~.transcription.DirectCollocation`.
    threads : int, optional
        Threads evaluating the stage functions (:func:`default_threads` by default).
    compiled : bool, optional
        Run the stage functions and their derivatives compiled (:class:`~.derivatives.StageFamily`, one
        library per kind of stage, the same for every ``N`` and every problem); None (the default) follows
        ``CATAPULT_COMPILE`` (:func:`catapult.runtime.compiled.compilation_enabled`). The NLP and its optimum are the
        same either way. ``CATAPULT_COMPILE_NLP=0`` turns the default off for the optimiser only.
    assembled : bool
        The solver takes the derivatives assembled from the stages (:meth:`derivative_options`: IPOPT); False
        for a solver whose interface assembles them itself (fatrop), which then differentiates the stage
        functions.

    Attributes
    ----------
    nlp : dict
        ``{"x": w, "p": p, "f": J, "g": g}`` (CasADi MX) for ``casadi.nlpsol``; ``p`` is
        ``[problem_vector, scales]`` (:meth:`parameters`: the problem's :data:`~.problem.PROBLEM_VECTOR`, then the
        solve's :meth:`Scales.vector`).
    shared_nodes : bool
        Each node after the first is the last collocation state before it (see above).
    structure : dict or None
        ``{"N", "nx", "nu", "ng"}``: the stage structure for fatrop (``structure_detection = "manual"``);
        None with :attr:`shared_nodes` (build the NLP with ``assembled=False`` for fatrop).
    layout : catapult.contract.layout.Layout
        The named layout of ``w`` (with :attr:`shared_nodes`, two of its names may share a position of ``w``:
        :meth:`indices`).
    decision : DecisionVector
        The decision vector's view (its layout, positions, scales, packing).
    n_scales : int
        Entries of :meth:`Scales.vector`, the tail of ``p``.
    row_kind, row_stage, row_point, row_phase, row_tau : numpy.ndarray
        Per constraint row: its kind, stage, point, phase and normalised time in its phase (its scale:
        :meth:`row_scales`).
    build_time_s : float
        Wall time of the construction [s].
    """

    def __init__(self, problem: LaunchProblem, transcription: Transcription, *, threads: int | None = None,
                 compiled: bool | None = None, assembled: bool = True) -> None:
        start = time.perf_counter()
        self.compiled = compilation_enabled(compiled, nlp=True)
        self.assembled = bool(assembled)
        self.threads = default_threads(self.compiled) if threads is None else int(threads)
        self.transcription = transcription
        self.braking = problem.braking
        self.structure_key = problem.structure
        self.N = transcription.N
        self.Nb = braking_count(transcription) if self.braking else 0
        self.model = problem.model
        self.powered_z = powered_z(problem.model)
        self.powered = powered_phase(problem.records, problem.objective_terms, problem.uniform_rail, problem.model)
        self.braking_model = braking_phase(problem.records, problem.objective_terms, problem.uniform_rail)
        self._ip = transcription.interval(self.powered)
        self._ib = transcription.interval(self.braking_model, braking=True) if self.braking else None
        self.decision = DecisionVector(self.powered, self.braking_model, self._ip, self._ib, N=self.N, Nb=self.Nb,
                                       braking=self.braking, model=self.model, assembled=self.assembled)
        self.layout, self.n_w = self.decision.layout, self.decision.n_w
        self.shared_nodes, self.n_scales = self.decision.shared_nodes, self.decision.n_scales
        self._build()
        self.build_time_s = time.perf_counter() - start

    # -- layout -------------------------------------------------------------------------------------------

    # -- assembly -----------------------------------------------------------------------------------------

    def _map(self, fn: ca.Function, n: int) -> ca.Function:
        """``fn`` over ``n`` stages, evaluated on :attr:`threads` threads."""
        if self.threads > 1:
            return fn.map(n, "thread", self.threads)
        return fn.map(n, "serial")

    def _build(self) -> None:
        pw, br, d = self.powered, self.braking_model, self.decision
        # the parameters: the problem's vector, then the solve's scales (parameters())
        w, p = ca.MX.sym("w", self.n_w), ca.MX.sym("p", PROBLEM_VECTOR.size + d.n_scales)
        problem_vector, scales = p[: PROBLEM_VECTOR.size], p[PROBLEM_VECTOR.size:]
        lay = self.layout
        rows = RowAssembly(shared_nodes=self.shared_nodes)
        # the kinds of stage, compiled together (their libraries built concurrently when missing)
        fp, fq = interval_stage(pw, self._ip, d.s_px, d.s_pus, differentiable=not self.assembled)
        fr, fr_term = terminal_stage(pw, d.s_px, br.nz if self.braking else 0,
                                     differentiable=not self.assembled)
        families = [fp, fr]
        fbq = None
        if self.braking:
            assert self._ib is not None
            fb_family, fbq = interval_stage(br, self._ib, d.s_bx, d.s_bus, differentiable=not self.assembled)
            families += [fb_family, terminal_stage(br, d.s_bx, 0, differentiable=not self.assembled)[0]]
        if self.compiled:
            families = StageFamily.compile_all(families)
        fp, fr, fb, fs = (*families, None, None)[:4]

        # powered intervals, each closing the gap to the next one (the last to the release node)
        size = lay.item("powered").layout.size
        columns = d.position[lay.offset("powered") + np.arange(size * self.N).reshape(self.N, size).T]
        block = ca.reshape(take(w, columns.ravel(order="F")), size, self.N)
        cp = stage_constants(scales, d.s_px, d.s_pus, 1.0 / self.N)
        next_x = np.concatenate([columns[: d.nxp, 1:], d.indices("release.X")[:, None]], axis=1)
        rows.intervals(fp, block, cp, columns, next_x, phase=pw, interval=self._ip, first_stage=0, n_x=d.nxp,
                       n_u=d.nup, state_scales=d.s_px)
        quad = self._map(fq, self.N)(block[: d.nxp, :], block[d.nxp :, :], problem_vector, cp)

        # the release node, carrying the cart's state into the braking phase
        x_release = take(w, d.indices("release.X"))
        u_release = take(w, d.indices("release.braking_duration_s").reshape(-1))
        cr = stage_constants(scales, d.s_px, *([d.s_bx] if self.braking else []))
        rows.end_node(fr, x_release, u_release, cr,
                      np.concatenate([d.indices("release.X"), d.indices("release.braking_duration_s").reshape(-1)]),
                      phase=pw, stage=self.N, n_x=d.nxp, n_u=d.nur,
                      carry=(br, d.indices("braking.X")[0], d.s_bx) if self.braking else None)

        # braking intervals (the first one without node rows: its node is the release node) and the stop
        if self.braking:
            assert self._ib is not None and fb is not None and fs is not None and fbq is not None
            size = lay.item("braking").layout.size
            columns = d.position[d.off_braking + np.arange(size * self.Nb).reshape(self.Nb, size).T]
            block = ca.reshape(take(w, columns.ravel(order="F")), size, self.Nb)
            cb = stage_constants(scales, d.s_bx, d.s_bus, 1.0 / self.Nb)
            next_x = np.concatenate([columns[: d.nxb, 1:], d.indices("stop").reshape(-1, 1)], axis=1)
            rows.intervals(fb, block, cb, columns, next_x, phase=br, interval=self._ib, first_stage=self.N + 1,
                           n_x=d.nxb, n_u=d.nub, state_scales=d.s_bx, first_node=False)
            quad_b = self._map(fbq, self.Nb)(block[: d.nxb, :], block[d.nxb :, :], problem_vector, cb)
            stop = d.indices("stop").reshape(-1)
            rows.end_node(fs, take(w, stop), ca.MX(0, 1), stage_constants(scales, d.s_bx), stop, phase=br,
                          stage=self.N + 1 + self.Nb, n_x=d.nxb, n_u=0)
        uses, table = rows.uses, rows.table

        first = Layout("X", [*self.powered_z.items, *POWERED_GLOBALS.items]).unpack(uses[0].X[:, 0]
                                                                                 * take(scales, d.s_px))
        linear = weight(problem_vector, Objective.PEAK_ACCELERATION) * first["peak_accel_mps2"] \
            + weight(problem_vector, Objective.TIME) * first["duration_s"]
        self.assembly = Assembly(
            uses,
            w,
            p,
            problem_vector,
            np.concatenate(rows.gap_rows),
            np.concatenate(rows.gap_cols),
            linear,
            rows.n_rows,
            threads=self.threads,
        )
        self._derivatives: dict[str, ca.Function | bool] | None = None
        g = self.assembly.g()
        self.nlp = {"x": w, "p": p, "f": self.assembly.f(), "g": g}
        term_r = fr_term(x_release, u_release, problem_vector, cr)
        terms = ca.vertcat(
            first["peak_accel_mps2"],
            ca.sum2(quad[INTEGRANDS.index("energy_rate_kW"), :]),
            ca.sum2(quad[INTEGRANDS.index("thrust_rate_sq"), :]),
            first["duration_s"],
            term_r[TERMINAL.index("distance_m")],
        )
        self.terms = ca.Function("objective_terms", [w, p], [terms], ["w", "p"], ["terms"])
        # the user's objective terms: their integrals over their phases (rows after INTEGRANDS' of the quads)
        user = [ca.sum2(quad[INTEGRANDS.size + i, :]) for i in range(len(pw.terms))]
        if self.braking:
            user += [ca.sum2(quad_b[INTEGRANDS.size + i, :]) for i in range(len(br.terms))]
        self.user_term_names = tuple(t.name for t in (*pw.terms, *(br.terms if self.braking else ())))
        self.user_terms = ca.Function("user_terms", [w, p], [ca.vertcat(*user) if user else ca.MX(0, 1)],
                                      ["w", "p"], ["terms"])
        # fatrop's stage structure: only the stage-wise layout has one (shared nodes belong to two stages)
        nx, nu, ng = rows.nx, rows.nu, rows.ng
        self.structure = None if self.shared_nodes else {"N": len(nx) - 1, "nx": nx, "nu": nu, "ng": ng}
        self.row_record = np.empty(len(table.record), dtype=object)  # the record of each row (None: an equation)
        self.row_record[:] = table.record
        self.row_kind = np.array(table.kind, dtype=object)
        self.row_stage = np.array(table.stage)
        self.row_point = np.array(table.point)
        self.row_phase = np.array(table.phase, dtype=object)
        self.row_tau = np.array(table.tau)
        self._row_scale = np.array(table.scale)  # a record's row's scale (NaN: an equation's, from Scales)
        self._row_scale_index = np.array(table.scale_index, dtype=int)  # an equation's scale in Scales.vector()
        self._equations = self._row_scale_index >= 0
        self.n_g = int(g.size1())
        assert self.n_g == self._row_scale.size, (self.n_g, self._row_scale.size)
        # the stage structure (fatrop's layout), less one copy of each shared node state and its gap rows
        merged = pw.nz * self.N + (br.nz * self.Nb if self.braking else 0) if self.shared_nodes else 0
        assert sum(nx) + sum(nu) - merged == self.n_w, (sum(nx) + sum(nu), merged, self.n_w)
        assert sum(ng) + sum(nx[1:]) - merged == self.n_g, (sum(ng) + sum(nx[1:]), merged, self.n_g)

    def derivative_options(self) -> dict[str, ca.Function | bool]:
        """``casadi.nlpsol`` options handing it the NLP's derivatives assembled from the stages
        (:class:`~.derivatives.Assembly`): ``grad_f``, ``jac_g`` and ``hess_lag``."""
        if self._derivatives is None:
            self._derivatives = self.assembly.options()
        return self._derivatives

    # -- numbers ------------------------------------------------------------------------------------------

    def parameters(self, problem: LaunchProblem, scales: Scales | None = None) -> np.ndarray:
        """The NLP's parameter vector ``p`` of a solve: ``problem.parameters()``
        (:data:`~.problem.PROBLEM_VECTOR`) then ``scales.vector()`` (``Scales.for_problem(problem)`` by default).

        Parameters
        ----------
        problem : LaunchProblem
            The problem solved.
        scales : Scales, optional
            The solve's variable scales.
        """
        d = self.decision
        scales = Scales.for_problem(problem) if scales is None else scales
        return np.concatenate([problem.parameters(), d.scale_vector(scales)])

    def row_scales(self, scales: Scales) -> np.ndarray:
        """The scale of each row of ``g`` under ``scales`` (``n_g``; scaled row = physical row / scale): a record's
        own scale, an equation's its state's.

        Parameters
        ----------
        scales : Scales
            A solve's scales.
        """
        d = self.decision
        out = self._row_scale.copy()
        out[self._equations] = d.scale_vector(scales)[self._row_scale_index[self._equations]]
        return out

    def rescaled(self, w: np.ndarray, lam_x: np.ndarray, lam_g: np.ndarray, old: Scales, new: Scales
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A primal-dual point of this NLP in the scales ``old`` expressed in ``new``: ``w s_old / s_new``, the bound
        multipliers ``lam_x s_new / s_old`` and the row multipliers ``lam_g r_new / r_old`` (``r`` the
        :meth:`row_scales`), so that the physical point and the Lagrangian are the same. The arrays themselves
        when the scales are the same.

        Parameters
        ----------
        w, lam_x, lam_g : numpy.ndarray
            The point in ``old``.
        old, new : Scales
            Its scales and the scales wanted.
        """
        d = self.decision
        if old.same_as(new):
            return w, lam_x, lam_g
        s_old, s_new = d.variable_scales(old), d.variable_scales(new)
        r_old, r_new = self.row_scales(old), self.row_scales(new)
        return w * s_old / s_new, lam_x * s_new / s_old, lam_g * r_new / r_old

    def check_compatible(self, problem: LaunchProblem) -> None:
        """Raise ``ValueError`` when ``problem`` needs another structure than this NLP's.

        Parameters
        ----------
        problem : LaunchProblem
            The problem to be solved with this NLP.
        """
        if problem.braking != self.braking:
            raise ValueError(f"braking = {problem.braking!r}: this NLP was built with braking = {self.braking!r}")
        if problem.uniform_rail != self.structure_key[3]:
            rail = "a uniform" if self.structure_key[3] else "a rippled"
            raise ValueError(f"uniform_rail = {problem.uniform_rail!r}: this NLP was built for {rail} rail "
                             "(levitation.ripple_amplitude and levitation.joint_depth zero or not; build one for this "
                             "problem)")
        if problem.structure != self.structure_key:
            raise ValueError("constraints / objective_terms: this NLP was built with other user constraints or "
                             "objective terms (build one for this problem)")

    @property
    def records(self) -> tuple[Constraint, ...]:
        """The constraint records transcribed: the powered phase's, then (with braking) the braking phase's."""
        return (*self.powered.records, *(self.braking_model.records if self.braking else ()))

    @property
    def boxes(self) -> tuple[Box, ...]:
        """The records that bound one variable (:class:`~.phases.Box`), of the phases transcribed."""
        return (*self.powered.boxes, *(self.braking_model.boxes if self.braking else ()))

    def bounds(self, problem: LaunchProblem, scales: Scales | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Scaled ``(lbx, ubx, lbg, ubg)`` of ``problem``.

        Parameters
        ----------
        problem : LaunchProblem
            Gives the target, the lengths, the limits, the gap bounds, the rest state (from its configuration).
        scales : Scales, optional
            The solve's scales (``Scales.for_problem(problem)`` by default).
        """
        d = self.decision
        scales = Scales.for_problem(problem) if scales is None else scales
        self.check_compatible(problem)
        lim = problem.limits()
        lbx, ubx = np.full(self.n_w, -np.inf), np.full(self.n_w, np.inf)
        rest_eq = rest_equilibrium(problem.config)
        n_x = STATE.size
        bodies = [""] if self.model is AttachmentModel.RIGID else ["", _UAV]  # the two-body UAV's states too
        z = self.powered_z
        states = np.concatenate(
            [
                *(d.idx_pz[:, z.span(f"{b}x_f", f"{b}R")] for b in bodies),
                *(d.idx_ph[..., z.span(f"{b}x_f", f"{b}R")].reshape(-1, n_x) for b in bodies),
                d.idx_bz,
                d.idx_bh.reshape(-1, n_x),
            ]
        )
        for name, bound in _STATE_BOX.items():
            column = STATE.index(name)
            lbx[states[:, column]], ubx[states[:, column]] = -bound, bound
        for box in self.boxes:  # the records that bound one variable: intersected with the boxes above
            lo, hi = box.record.bounds(lim)
            where = d.variable_positions(box.record.phase, box.variable)[0]
            lbx[where], ubx[where] = np.maximum(lbx[where], lo), np.minimum(ubx[where], hi)
        start = d.idx_pz[0, z.span("x_f", bodies[-1] + "R")]
        lbx[start] = ubx[start] = self.start_state(problem)
        if problem.thrust_starts_at_zero:  # from the holding thrust of the rest state (exactly 0 N on a level
            # base, rest_equilibrium; a negative one, downhill, clipped into the thrust's own bounds)
            first = d.idx_pz[0, z.index("thrust_N")]
            lbx[first] = ubx[first] = np.clip(rest_eq.u[CART_INPUTS.index("F_motor")], lbx[first], ubx[first])
        durations = np.concatenate([d.idx_duration, d.idx_braking_duration, d.idx_Tb])
        lbx[durations], ubx[durations] = _DURATION_RANGE_S
        lbx[d.idx_peak], ubx[d.idx_peak] = -_PEAK_RANGE_MPS2, _PEAK_RANGE_MPS2

        # every row's bounds from its record (the transcription's own equations: = 0)
        resolved = {id(r): r.bounds(lim) for r in self.records}
        lbg, ubg = np.zeros(self.n_g), np.zeros(self.n_g)
        for i, record in enumerate(self.row_record):
            if record is not None:
                lbg[i], ubg[i] = resolved[id(record)]
        row_scale, scale = self.row_scales(scales), d.variable_scales(scales)
        lbg, ubg = lbg / row_scale, ubg / row_scale
        return lbx / scale, ubx / scale, lbg, ubg

    def start_state(self, problem: LaunchProblem) -> np.ndarray:
        """The powered phase's fixed start (without the thrust): the rest state
        (:func:`catapult.model.equilibrium.rest_equilibrium`, 12) or on the two-body model the rest state with the
        UAV on its hook at its quasi-static deflection under the rest's loads
        (:func:`catapult.model.attachment.quasi_static_state`, 24: the simulator's start).

        Parameters
        ----------
        problem : LaunchProblem
            Gives the configuration.
        """
        rest = rest_equilibrium(problem.config)
        if self.model is AttachmentModel.RIGID:
            return rest.state
        return quasi_static_state(rest.state, rest.u, model_vector(problem.config)).state

    # -- the decision vector (DecisionVector, composed) ---------------------------------------------------

    def indices(self, path: str, *, full: bool = False) -> np.ndarray:
        """Positions in ``w`` of a named part of :attr:`layout` (:meth:`~.decision.DecisionVector.indices`).

        Parameters
        ----------
        path : str
            A dotted path of :func:`~.layouts.decision_layout`.
        full : bool
            Positions in the layout itself, before the shared copies are merged.
        """
        return self.decision.indices(path, full=full)

    def nodes(self, path: str, *, braking: bool = False, full: bool = False) -> np.ndarray:
        """Positions of ``path`` at every node of a phase (:meth:`~.decision.DecisionVector.nodes`).

        Parameters
        ----------
        path : str
            Within ``X``: ``"X.z"``, ``"X.z.theta"``, ``"X.duration_s"``, ...
        braking : bool
            The braking phase's nodes instead of the powered phase's.
        full : bool
            Positions in the layout itself.
        """
        return self.decision.nodes(path, braking=braking, full=full)

    def variable_positions(self, phase: PhaseName | str, variable: str, *, nodes: bool = False
                           ) -> tuple[np.ndarray, np.ndarray]:
        """Positions in ``w`` of every copy of one variable of a phase and their normalised times
        (:meth:`~.decision.DecisionVector.variable_positions`).

        Parameters
        ----------
        phase : PhaseName or str
            ``"powered"`` or ``"braking"``.
        variable : str
            A state of ``z``, a global or the control of the phase.
        nodes : bool
            Only the node copies.
        """
        return self.decision.variable_positions(phase, variable, nodes=nodes)

    def variable_scales(self, scales: Scales) -> np.ndarray:
        """The physical value of one unit of each entry of ``w`` under ``scales``
        (:meth:`~.decision.DecisionVector.variable_scales`).

        Parameters
        ----------
        scales : Scales
            A solve's scales.
        """
        return self.decision.variable_scales(scales)

    def pack(self, u: Unpacked, scales: Scales) -> np.ndarray:
        """The decision vector of physical trajectories in ``scales`` (:meth:`~.decision.DecisionVector.pack`).

        Parameters
        ----------
        u : Unpacked
            The trajectories.
        scales : Scales
            The scales of the solve it is for.
        """
        return self.decision.pack(u, scales)

    def unpack(self, w: np.ndarray, scales: Scales) -> Unpacked:
        """Physical trajectories of a decision vector in ``scales`` (:meth:`~.decision.DecisionVector.unpack`).

        Parameters
        ----------
        w : numpy.ndarray
            The decision vector (``n_w``).
        scales : Scales
            Its scales.
        """
        return self.decision.unpack(w, scales)

    def time_scaled(self, w: np.ndarray, factor: float, scales: Scales) -> np.ndarray:
        """``w`` with the launch run ``factor`` times faster (:meth:`~.decision.DecisionVector.time_scaled`).

        Parameters
        ----------
        w : numpy.ndarray
            A decision vector.
        factor : float
            Ratio of the new to the old target speed.
        scales : Scales
            The scales of ``w``, and of the result.
        """
        return self.decision.time_scaled(w, factor, scales)

    def helper_times(self, phase: PhaseName | str) -> tuple[float, ...]:
        """Normalised times of the helper states within an interval (:meth:`~.decision.DecisionVector.helper_times`).

        Parameters
        ----------
        phase : PhaseName or str
            ``"powered"`` or ``"braking"``.
        """
        return self.decision.helper_times(phase)
