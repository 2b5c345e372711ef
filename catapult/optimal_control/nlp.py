"""The transcribed launch NLP: decision vector, constraint rows, bounds, and unpacking a solution.

:class:`LaunchNLP` spells out the order and the dimensions of the decision vector and of the constraints.

Derivatives: every stage depends on its own variables only, so the constraint Jacobian, the objective gradient
and the Lagrangian Hessian are assembled from each kind of stage's own derivatives, mapped over the stages
(:mod:`~.derivatives`), compiled by default; ``casadi.cse`` merges the solve for ``nu_dot`` that ``cart_ode``
and ``cart_outputs`` share at each point.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from catapult.contract.enums import coerce
from catapult.contract.layout import Layout
from catapult.contract.model import CART_INPUTS, STATE
from catapult.model.attachment import quasi_static_state
from catapult.model.equilibrium import rest_equilibrium
from catapult.model.parameters import model_vector
from catapult.model.point_mass import PointMassLaunch
from catapult.optimal_control.constraints import Constraint
from catapult.optimal_control.derivatives import Assembly, StageFamily, StageUse
from catapult.optimal_control.layouts import (
    BRAKING_CONTROL,
    BRAKING_GLOBALS,
    BRAKING_Z,
    INTEGRANDS,
    POWERED_CONTROL,
    POWERED_GLOBALS,
    TERMINAL,
    PhaseName,
    decision_layout,
    powered_z,
)
from catapult.optimal_control.phases import Box, Phase, braking_phase, powered_phase
from catapult.optimal_control.problem import PROBLEM_VECTOR, ConstraintKind, LaunchProblem, Objective
from catapult.optimal_control.transcription import Interval, Transcription, braking_count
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

    Compiled stages stay serial although the RK4 multiple-shooting stage's exact Hessian is heavy (about 245,000
    instructions, 255 us a stage): on this 2-core machine, idle, two threads shortened the real-time step (the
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


@dataclass(frozen=True)
class Scales:
    """Typical magnitudes of the variables of one solve (:meth:`for_problem`: from the problem solved).

    They are numbers of the solve, not of the NLP: :meth:`vector` is the tail of the NLP's parameter vector
    (:meth:`LaunchNLP.parameters`), from which every stage builds its scale constants, so one NLP (and its compiled
    stage libraries) solves every problem in that problem's own scales. A solution carries the scales it is
    expressed in (:attr:`~.result.RawSolution.scales`).

    Attributes
    ----------
    powered_state : numpy.ndarray
        Of ``X_k`` of the powered stages (15; 27 on the two-body model, the UAV's states scaled as the cart's).
    powered_control : numpy.ndarray
        Of ``dF/dt`` (1).
    braking_state : numpy.ndarray
        Of ``X`` of the braking stages (13).
    braking_control : numpy.ndarray
        Of ``B`` (1).
    """

    powered_state: np.ndarray
    powered_control: np.ndarray
    braking_state: np.ndarray
    braking_control: np.ndarray

    def vector(self) -> np.ndarray:
        """The four parts stacked, in the order of the attributes (the scales' part of the NLP's parameters)."""
        return np.concatenate([self.powered_state, self.powered_control, self.braking_state, self.braking_control])

    def same_as(self, other: Scales) -> bool:
        """Whether ``other`` holds the same numbers (exactly).

        Parameters
        ----------
        other : Scales
            The scales to compare with.
        """
        return np.array_equal(self.vector(), other.vector())

    @classmethod
    def for_problem(cls, problem: LaunchProblem) -> Scales:
        """Scales from the target speed, the track and the masses of ``problem`` (the point-mass launch of
        :mod:`catapult.model.point_mass`: the constant acceleration that reaches the target over the powered length).

        Parameters
        ----------
        problem : LaunchProblem
            Gives the target, the track lengths and the masses.
        """
        c, lim = problem.config, problem.limits()
        pair = PointMassLaunch.from_config(c)
        v = lim.target_speed_mps
        accel = pair.constant_acceleration(v, lim.powered_length_m)
        force = max(10.0, pair.mass_kg * accel)
        duration = v / accel
        decel = pair.constant_acceleration(v, lim.braking_length_m)
        x_scale = {"x_f": lim.powered_length_m, "y_f": 0.01, "z_f": 0.01, "phi": 0.01, "theta": 0.05, "psi": 0.01,
                   "U": v, "V": 0.01, "W": 0.1, "P": 0.1, "Q": 1.0, "R": 0.1}
        xb_scale = {**x_scale, "x_f": lim.powered_length_m + lim.braking_length_m}
        z_layout = powered_z(problem.model)
        return cls(
            powered_state=np.array(_pack_powered(z_layout, {**x_scale, "thrust_N": force})
                                   + POWERED_GLOBALS.pack({"duration_s": duration, "peak_accel_mps2": accel})),
            powered_control=np.array([force / (0.1 * duration)]),
            braking_state=np.array(BRAKING_Z.pack(xb_scale) + BRAKING_GLOBALS.pack({"duration_s": v / decel})),
            braking_control=np.array([max(10.0, pair.cart_mass_kg * decel)]),
        )


def _pack_powered(layout: Layout, values: dict[str, float]) -> list[float]:
    """``layout.pack`` of the cart's ``values`` (and ``thrust_N``), the two-body UAV's states given the values of
    the cart's states of the same names."""
    return layout.pack({name: values[name.removeprefix(_UAV)] for name in layout.names})


@dataclass(frozen=True)
class Unpacked:
    """A decision vector in physical units.

    Attributes
    ----------
    powered_t : numpy.ndarray
        Node times of the powered phase, ``k T_p / N`` [s] (N+1).
    powered_z : numpy.ndarray
        ``[x, F]`` at the powered nodes (N+1, 13; ``[x, x_uav, F]``, 25, on the two-body model).
    thrust_rate : numpy.ndarray
        ``dF/dt`` on each powered interval [N/s] (N).
    powered_helpers : numpy.ndarray
        Helper states (N, n_h, 13).
    duration_s, peak_accel_mps2 : float
        ``T_p`` and ``a_peak``.
    braking_t : numpy.ndarray
        Node times of the braking phase, from the release [s] (Nb+1; empty without braking).
    braking_z : numpy.ndarray
        ``x`` at the braking nodes (Nb+1, 12).
    brake_force : numpy.ndarray
        ``B`` on each braking interval [N] (Nb).
    braking_helpers : numpy.ndarray
        Helper states of the braking phase (Nb, n_hb, 12).
    braking_duration_s : float
        ``T_b`` (0 without braking).
    """

    powered_t: np.ndarray
    powered_z: np.ndarray
    thrust_rate: np.ndarray
    powered_helpers: np.ndarray
    duration_s: float
    peak_accel_mps2: float
    braking_t: np.ndarray
    braking_z: np.ndarray
    brake_force: np.ndarray
    braking_helpers: np.ndarray
    braking_duration_s: float


def _weight(problem_vector: ca.SX | ca.MX, objective: Objective) -> ca.SX | ca.MX:
    """The weight of the objective term ``objective`` in ``problem_vector`` (:data:`~.layouts.PROBLEM_VECTOR`)."""
    return problem_vector[PROBLEM_VECTOR.index(f"weight.{objective.value}")]


def _regularization(problem_vector: ca.SX | ca.MX) -> ca.SX | ca.MX:
    """The weight of the braking regularisation in ``problem_vector``."""
    return problem_vector[PROBLEM_VECTOR.index("braking_regularization")]


class _Rows:
    """Metadata of the constraint rows, appended in order: each row's record (None for the transcription's own
    dynamics and collocation rows), kind, scale, stage, point, phase and normalised time. A record's row has the
    record's scale; an equation's row the scale of its state, which is a solve's (:class:`Scales`): its position
    in :meth:`Scales.vector` (-1 for a record's row)."""

    def __init__(self) -> None:
        self.record: list[Constraint | None] = []
        self.kind: list[ConstraintKind] = []
        self.stage: list[int] = []
        self.point: list[int] = []
        self.phase: list[PhaseName] = []
        self.tau: list[float] = []
        self.scale: list[float] = []
        self.scale_index: list[int] = []

    def add(self, records: tuple[Constraint, ...], *, stage: int, point: int, phase: PhaseName, tau: float) -> None:
        """Rows of constraint records (one entry per row), with the records' scales."""
        self._extend([*records], [r.kind for r in records], [r.scale for r in records], [-1] * len(records), stage,
                     point, phase, tau)

    def add_equations(self, kind: ConstraintKind, scale_index: np.ndarray, *, stage: int, point: int,
                      phase: PhaseName, tau: float) -> None:
        """Rows of the transcription's own equations (dynamics, collocation), scaled by their states' scales (their
        positions ``scale_index`` in :meth:`Scales.vector`)."""
        n = len(scale_index)
        self._extend([None] * n, [kind] * n, [math.nan] * n, [int(i) for i in scale_index], stage, point, phase, tau)

    def _extend(self, records: list[Constraint | None], kinds: list[ConstraintKind], scales: list[float],
                scale_index: list[int], stage: int, point: int, phase: PhaseName, tau: float) -> None:
        self.record += records
        self.kind += kinds
        self.scale += [float(s) for s in scales]
        self.scale_index += scale_index
        self.stage += [stage] * len(kinds)
        self.point += [point] * len(kinds)
        self.phase += [phase] * len(kinds)
        self.tau += [tau] * len(kinds)


def _take(w: ca.MX, index: np.ndarray) -> ca.MX:
    """The entries ``index`` of ``w`` as a column (``0 x 1`` for none)."""
    return w[np.asarray(index, dtype=int).tolist()] if np.size(index) else ca.MX(0, 1)


def _signs(n_rows: int, n_pred: int) -> np.ndarray:
    """How a stage's rows enter ``g``: the first ``n_pred`` (``pred``, in ``X_{k+1} - pred``) negated."""
    return np.concatenate([-np.ones(n_pred), np.ones(n_rows - n_pred)])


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
    This order is declared once, as the named layout :attr:`layout` (:func:`~.layouts.decision_layout`):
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
        self._layout()
        self._build()
        self.build_time_s = time.perf_counter() - start

    # -- layout -------------------------------------------------------------------------------------------

    def _layout(self) -> None:
        pw, br = self.powered, self.braking_model
        self.nxp, self.nxb = pw.nz + pw.ng, br.nz + br.ng
        # the positions of the parts of Scales.vector() (the scales' part of the parameters)
        self._s_px = np.arange(self.nxp)
        self._s_pu = np.array([self.nxp])
        self._s_bx = self.nxp + 1 + np.arange(self.nxb)
        self._s_bu = np.array([self.nxp + 1 + self.nxb])
        self.n_scales = self.nxp + self.nxb + 2
        self.nhp = self._ip.n_helpers
        self.nup = pw.nw + pw.nz * self.nhp
        self.nhb = self._ib.n_helpers if self._ib is not None else 0
        self.nub = br.nw + br.nz * self.nhb
        self.nur = 1 if self.braking else 0
        self.layout = layout = decision_layout(self.N, self.Nb, self.nhp, self.nhb, self.braking, self.powered_z)
        self.shared_nodes = self.assembled and self._ip.ends_on_last_helper and (
            self._ib is None or self._ib.ends_on_last_helper)
        self._position = self._shared_positions()
        self.n_w = int(self._position.max()) + 1
        ix = self.indices
        # the scale of every entry of w: its position in Scales.vector()
        scale = np.empty(self.n_w, dtype=int)
        scale[ix("powered.X")] = self._s_px
        scale[ix("powered.U.thrust_rate_Nps")] = self._s_pu[POWERED_CONTROL.index("thrust_rate_Nps")]
        scale[ix("powered.U.H")] = self._s_px[: pw.nz]
        scale[ix("release.X")] = self._s_px
        scale[ix("release.braking_duration_s")] = self._s_bx[BRAKING_Z.size + BRAKING_GLOBALS.index("duration_s")]
        scale[ix("braking.X")] = self._s_bx
        scale[ix("braking.U.brake_force_N")] = self._s_bu[BRAKING_CONTROL.index("brake_force_N")]
        scale[ix("braking.U.H")] = self._s_bx[: br.nz]
        scale[ix("stop")] = self._s_bx
        self._w_scale = scale
        # the scales of a stage's U (positions in Scales.vector()): the control's, then its helpers' states'
        self._s_pus = np.concatenate([self._s_pu, np.tile(self._s_px[: pw.nz], self.nhp)])
        self._s_bus = np.concatenate([self._s_bu, np.tile(self._s_bx[: br.nz], self.nhb)])
        # offsets in the layout (positions in w go through indices())
        self.off_release = layout.offset("release")
        self.off_braking = layout.offset("braking")
        self.off_stop = layout.offset("stop")
        self.idx_pz = self.nodes("X.z")
        self.idx_pg = np.stack([self.nodes(f"X.{g}") for g in POWERED_GLOBALS.names], axis=-1)
        self.idx_duration, self.idx_peak = self.nodes("X.duration_s"), self.nodes("X.peak_accel_mps2")
        self.idx_dF = ix("powered.U.thrust_rate_Nps")
        self.idx_ph = ix("powered.U.H")
        self.idx_bz = self.nodes("X.z", braking=True)
        self.idx_bg = np.stack([self.nodes(f"X.{g}", braking=True) for g in BRAKING_GLOBALS.names], axis=-1)
        self.idx_braking_duration = self.nodes("X.duration_s", braking=True)
        self.idx_B = ix("braking.U.brake_force_N")
        self.idx_bh = ix("braking.U.H")
        self.idx_Tb = ix("release.braking_duration_s").reshape(-1)

    def _shared_positions(self) -> np.ndarray:
        """The position in ``w`` of every entry of :attr:`layout`: one variable for a node's state and the
        collocation state it equals when :attr:`shared_nodes`, in the layout's order otherwise."""
        rep = np.arange(self.layout.size)
        if self.shared_nodes:  # every node after the first is the last collocation state before it
            rep[self.nodes("X.z", full=True)[1:]] = self.indices("powered.U.H", full=True)[:, -1]
            if self.braking:
                rep[self.nodes("X.z", braking=True, full=True)[1:]] = self.indices("braking.U.H", full=True)[:, -1]
        kept = np.zeros(self.layout.size, dtype=bool)
        kept[rep] = True  # the representatives, in the layout's order; each entry goes to its representative's rank
        return (np.cumsum(kept) - 1)[rep].astype(int)

    def indices(self, path: str, *, full: bool = False) -> np.ndarray:
        """Positions in ``w`` of a named part of :attr:`layout`, as an integer array.

        Parameters
        ----------
        path : str
            A dotted path of :func:`~.layouts.decision_layout`, e.g. ``"powered.X.z.thrust_N"`` (shape ``(N,)``)
            or ``"braking.U.H"`` (shape ``(Nb, n_hb, 12)``).
        full : bool
            Positions in the layout itself, before the shared copies are merged (:attr:`shared_nodes`).
        """
        ix = np.asarray(self.layout.indices(path), dtype=int).reshape(self.layout.shape(path))
        return ix if full else self._position[ix]

    def nodes(self, path: str, *, braking: bool = False, full: bool = False) -> np.ndarray:
        """Positions of ``path`` (within a stage's ``X``) at every node of a phase, the end node included.

        Parameters
        ----------
        path : str
            Within ``X``: ``"X.z"``, ``"X.z.theta"``, ``"X.duration_s"``, ...
        braking : bool
            The braking phase's nodes (``Nb + 1``; none without braking) instead of the powered phase's
            (``N + 1``, the release node last).
        full : bool
            Positions in the layout itself (see :meth:`indices`).
        """
        stages, end = ("braking", "stop") if braking else ("powered", "release")
        inner = path.removeprefix("X.")
        tail = ("X." if not braking else "") + inner
        end_ix = self.indices(f"{end}.{tail}", full=full)
        if not braking:
            end_ix = end_ix[None]
        return np.concatenate([self.indices(f"{stages}.{path}", full=full), end_ix])

    # -- stage functions ----------------------------------------------------------------------------------

    @staticmethod
    def _scale_of(records: tuple[Constraint, ...]) -> np.ndarray:
        return np.array([r.scale for r in records], dtype=float).reshape(-1)

    @staticmethod
    def _node_records(phase: Phase) -> tuple[Constraint, ...]:
        return (*phase.path_rows, *phase.node_rows)

    def _node_rows(self, phase: Phase, z: ca.SX, g: ca.SX, problem_vector: ca.SX) -> ca.SX:
        """The scaled constraints of a node: the path constraints, then the node-only ones."""
        scale = self._scale_of(self._node_records(phase))
        return ca.vertcat(phase.path(z, g, problem_vector), phase.node_path(z, g, problem_vector)) / ca.DM(scale)

    def _interval_stage(self, phase: Phase, interval: Interval, sx: np.ndarray,
                        su: np.ndarray) -> tuple[StageFamily, ca.Function]:
        """The family of one interval (rows ``R = [pred, eq, c_node, c_int]``, scaled) and its
        ``(X, U, problem_vector, c) -> quad`` (the integrals, for :attr:`terms`).

        ``c = [sx, su, r]`` (:meth:`_stage_constants`): the scales of ``X`` and ``U`` and the interval's share
        of its phase, an input (not differentiated) rather than constants, so that the functions, and their
        compiled library, are the same for every ``N`` and every problem; in the NLP the scales come from its
        parameters (:meth:`parameters`), a solve's. ``sx`` and ``su`` give their sizes.
        """
        sym = ca.SX if interval.symbolic else ca.MX
        xs, us = sym.sym("X", sx.size), sym.sym("U", su.size)
        problem_vector = sym.sym("problem_vector", PROBLEM_VECTOR.size)
        c = sym.sym("c", sx.size + su.size + 1)
        sxs, sus, r = c[: sx.size], c[sx.size: sx.size + su.size], c[-1]
        x, u = xs * sxs, us * sus
        z, g, w, h = x[: phase.nz], x[phase.nz:], u[: phase.nw], u[phase.nw:]
        z_end, eq, c_int = interval.fn(z, w, h, g, problem_vector, r)
        path_scale = self._scale_of(phase.path_rows)
        rows = ca.vertcat(ca.vertcat(z_end, g) / sxs, eq / ca.repmat(sxs[: phase.nz], interval.n_helpers, 1),
                          self._node_rows(phase, z, g, problem_vector),
                          c_int / ca.DM(np.tile(path_scale, len(interval.interior_tau))))
        quad = interval.quad(z, w, h, g, problem_vector, r)
        if phase.name is PhaseName.POWERED:
            objective = _weight(problem_vector, Objective.ENERGY) * quad[INTEGRANDS.index("energy_rate_kW")] \
                + _weight(problem_vector, Objective.JERK) * quad[INTEGRANDS.index("thrust_rate_sq")]
        else:  # the braking regularisation: int (2 B / B_max)^2 dt
            objective = _regularization(problem_vector) * quad[INTEGRANDS.index("braking_effort")]
        for i, term in enumerate(phase.terms):  # the user's terms, after the integrands of INTEGRANDS
            objective += term.weight * quad[INTEGRANDS.size + i]
        family = StageFamily.build(f"{phase.name}_stage", xs, us, problem_vector, c, rows, objective,
                                   differentiable=not self.assembled)
        quad_fn = ca.Function(f"{phase.name}_stage_quad", [xs, us, problem_vector, c], [quad],
                              ["X", "U", "problem_vector", "c"], ["quad"])
        return family, quad_fn

    def _kept_gaps(self, nx: int, nz: int) -> np.ndarray:
        """Which of a stage's ``nx`` gap-closing rows ``g`` keeps: with :attr:`shared_nodes` the ``nz`` rows of
        the next node's state are ``0 = 0`` (that state is the interval's last collocation state) and go; the
        phase globals' rows stay."""
        keep = np.ones(nx, dtype=bool)
        keep[:nz] = not self.shared_nodes
        return keep

    @staticmethod
    def _stage_constants(scales: ca.MX, *parts: np.ndarray | float) -> ca.MX:
        """The constants input ``c`` of a stage function: the parts stacked, an integer array the entries of the
        NLP's ``scales`` (the scales' part of its parameters) at those positions, a float itself."""
        return ca.vertcat(*(_take(scales, part) if isinstance(part, np.ndarray) else ca.MX(float(part))
                            for part in parts))

    def _terminal_stage(self, phase: Phase, sx: np.ndarray, carry: bool) -> tuple[StageFamily, ca.Function]:
        """The family of the release (``carry``: into braking) or stop node (rows ``[pred, c_node, c_term]``)
        and its ``(X, U, problem_vector, c) -> term`` (unscaled terminal values, for :attr:`terms`).

        ``c = [sx]``, and with ``carry`` the braking phase's state scales too (see :meth:`_interval_stage`).
        """
        nb = self.braking_model.nz + 1 if carry else 0
        xs, us, problem_vector = (
            ca.SX.sym("X", sx.size),
            ca.SX.sym("U", self.nur if carry else 0),
            ca.SX.sym("problem_vector", PROBLEM_VECTOR.size),
        )
        c = ca.SX.sym("c", sx.size + nb)
        x = xs * c[: sx.size]
        z, g = x[: phase.nz], x[phase.nz :]
        term = phase.terminal(z, problem_vector)
        end_scale = ca.DM(self._scale_of(phase.end_rows))
        pred, objective = ca.SX(0, 1), ca.SX(1, 1)
        if phase.name is PhaseName.POWERED:
            objective = _weight(problem_vector, Objective.POWERED_LENGTH) * term[TERMINAL.index("distance_m")]
        if carry:  # the cart's state and T_b (the release stage's control) start the braking phase
            pred = ca.vertcat(z[: nb - 1] / c[sx.size : sx.size + nb - 1], us[0])
            objective += _regularization(problem_vector) * us[0] * c[-1]  # the braking regularisation's T_b
        end = phase.end(z, g, problem_vector) / end_scale
        rows = ca.vertcat(pred, self._node_rows(phase, z, g, problem_vector), end)
        family = StageFamily.build(
            f"{phase.name}_end", xs, us, problem_vector, c, rows, objective, differentiable=not self.assembled
        )
        term_fn = ca.Function(
            f"{phase.name}_end_term", [xs, us, problem_vector, c], [term], ["X", "U", "problem_vector", "c"], ["term"]
        )
        return family, term_fn

    def _map(self, fn: ca.Function, n: int) -> ca.Function:
        """``fn`` over ``n`` stages, evaluated on :attr:`threads` threads."""
        if self.threads > 1:
            return fn.map(n, "thread", self.threads)
        return fn.map(n, "serial")

    # -- assembly -----------------------------------------------------------------------------------------

    def _build(self) -> None:
        pw, br = self.powered, self.braking_model
        # the parameters: the problem's vector, then the solve's scales (parameters())
        w, p = ca.MX.sym("w", self.n_w), ca.MX.sym("p", PROBLEM_VECTOR.size + self.n_scales)
        problem_vector, scales = p[: PROBLEM_VECTOR.size], p[PROBLEM_VECTOR.size:]
        lay = self.layout
        rows = _Rows()
        nx, nu, ng = [], [], []
        uses: list[StageUse] = []
        gap_rows: list[np.ndarray] = []
        gap_cols: list[np.ndarray] = []
        kinds_p, kinds_b = self._node_records(pw), self._node_records(br)
        n_rows = 0
        # the kinds of stage, compiled together (their libraries built concurrently when missing)
        fp, fq = self._interval_stage(pw, self._ip, self._s_px, self._s_pus)
        fr, fr_term = self._terminal_stage(pw, self._s_px, self.braking)
        families = [fp, fr]
        fbq = None
        if self.braking:
            assert self._ib is not None
            fb_family, fbq = self._interval_stage(br, self._ib, self._s_bx, self._s_bus)
            families += [fb_family, self._terminal_stage(br, self._s_bx, False)[0]]
        if self.compiled:
            families = StageFamily.compile_all(families)
        fp, fr, fb, fs = (*families, None, None)[:4]

        def allocate(count: int) -> np.ndarray:
            nonlocal n_rows
            out = np.arange(n_rows, n_rows + count)
            n_rows += count
            return out

        # powered intervals: rows [gap (to the next stage), eq, c_node, c_int] of each stage, stage by stage
        size = lay.item("powered").layout.size
        columns = self._position[lay.offset("powered") + np.arange(size * self.N).reshape(self.N, size).T]
        block = ca.reshape(_take(w, columns.ravel(order="F")), size, self.N)
        cp = self._stage_constants(scales, self._s_px, self._s_pus, 1.0 / self.N)
        keep_p = self._kept_gaps(self.nxp, pw.nz)
        kept = np.r_[np.flatnonzero(keep_p), self.nxp : fp.n_rows]
        row_map = np.full((fp.n_rows, self.N), -1)
        row_map[kept, :] = allocate(kept.size * self.N).reshape(self.N, kept.size).T
        next_x = np.concatenate([columns[: self.nxp, 1:], self.indices("release.X")[:, None]], axis=1)
        gap_rows.append(row_map[: self.nxp][keep_p].ravel(order="F"))
        gap_cols.append(next_x[keep_p].ravel(order="F"))
        uses.append(
            StageUse(fp, block[: self.nxp, :], block[self.nxp :, :], cp, columns, row_map, _signs(fp.n_rows, self.nxp))
        )
        quad = self._map(fq, self.N)(block[: self.nxp, :], block[self.nxp :, :], problem_vector, cp)
        n_int, n_eq = len(self._ip.interior_tau), pw.nz * self.nhp
        for k in range(self.N):
            rows.add_equations(
                ConstraintKind.DYNAMICS,
                self._s_px[keep_p],
                stage=k,
                point=0,
                phase=pw.name,
                tau=(k + 1) / self.N,
            )
            for j in range(self.nhp):
                rows.add_equations(
                    ConstraintKind.COLLOCATION,
                    self._s_px[: pw.nz],
                    stage=k,
                    point=j + 1,
                    phase=pw.name,
                    tau=(k + self._ip.helper_tau[j]) / self.N,
                )
            rows.add(kinds_p, stage=k, point=0, phase=pw.name, tau=k / self.N)
            for j, t in enumerate(self._ip.interior_tau):
                rows.add(pw.path_rows, stage=k, point=j + 1, phase=pw.name, tau=(k + t) / self.N)
            nx.append(self.nxp)
            nu.append(self.nup)
            ng.append(n_eq + len(kinds_p) + len(pw.path_rows) * n_int)

        # the release node: rows [gap into the braking phase, c_node, c_term]
        x_release = _take(w, self.indices("release.X"))
        u_release = _take(w, self.indices("release.braking_duration_s").reshape(-1))
        cr = self._stage_constants(scales, self._s_px, *([self._s_bx] if self.braking else []))
        row_map = allocate(fr.n_rows)[:, None]
        columns = np.concatenate([self.indices("release.X"), self.indices("release.braking_duration_s").reshape(-1)])
        n_pred = self.nxb if self.braking else 0
        uses.append(StageUse(fr, x_release, u_release, cr, columns[:, None], row_map, _signs(fr.n_rows, n_pred)))
        if self.braking:
            gap_rows.append(row_map[:n_pred, 0])
            gap_cols.append(self.indices("braking.X")[0])
            rows.add_equations(
                ConstraintKind.DYNAMICS, self._s_bx, stage=self.N, point=0, phase=br.name, tau=0.0
            )
        rows.add(kinds_p, stage=self.N, point=0, phase=pw.name, tau=1.0)
        rows.add(pw.end_rows, stage=self.N, point=-1, phase=pw.name, tau=1.0)
        nx.append(self.nxp)
        nu.append(self.nur)
        ng.append(len(kinds_p) + len(pw.end_rows))

        # braking intervals (the first one without node rows: its node is the release node) and the stop
        if self.braking:
            assert self._ib is not None
            size = lay.item("braking").layout.size
            columns = self._position[self.off_braking + np.arange(size * self.Nb).reshape(self.Nb, size).T]
            block = ca.reshape(_take(w, columns.ravel(order="F")), size, self.Nb)
            assert fb is not None and fs is not None
            cb = self._stage_constants(scales, self._s_bx, self._s_bus, 1.0 / self.Nb)
            assert fbq is not None
            quad_b = self._map(fbq, self.Nb)(block[: self.nxb, :], block[self.nxb :, :], problem_vector, cb)
            n_eq, n_node = br.nz * self.nhb, len(kinds_b)
            keep_b = self._kept_gaps(self.nxb, br.nz)
            kept = np.r_[np.flatnonzero(keep_b), self.nxb : fb.n_rows]
            first = kept[(kept < self.nxb + n_eq) | (kept >= self.nxb + n_eq + n_node)]  # no node rows
            row_map = np.full((fb.n_rows, self.Nb), -1)
            row_map[first, 0] = allocate(first.size)
            row_map[kept, 1:] = allocate(kept.size * (self.Nb - 1)).reshape(self.Nb - 1, kept.size).T
            next_x = np.concatenate([columns[: self.nxb, 1:], self.indices("stop").reshape(-1, 1)], axis=1)
            gap_rows.append(row_map[: self.nxb][keep_b].ravel(order="F"))
            gap_cols.append(next_x[keep_b].ravel(order="F"))
            uses.append(
                StageUse(
                    fb, block[: self.nxb, :], block[self.nxb :, :], cb, columns, row_map, _signs(fb.n_rows, self.nxb)
                )
            )
            n_int = len(self._ib.interior_tau)
            for j in range(self.Nb):
                stage = self.N + 1 + j
                rows.add_equations(
                    ConstraintKind.DYNAMICS,
                    self._s_bx[keep_b],
                    stage=stage,
                    point=0,
                    phase=br.name,
                    tau=(j + 1) / self.Nb,
                )
                for i in range(self.nhb):
                    rows.add_equations(
                        ConstraintKind.COLLOCATION,
                        self._s_bx[: br.nz],
                        stage=stage,
                        point=i + 1,
                        phase=br.name,
                        tau=(j + self._ib.helper_tau[i]) / self.Nb,
                    )
                if j > 0:
                    rows.add(kinds_b, stage=stage, point=0, phase=br.name, tau=j / self.Nb)
                for i, t in enumerate(self._ib.interior_tau):
                    rows.add(br.path_rows, stage=stage, point=i + 1, phase=br.name, tau=(j + t) / self.Nb)
                nx.append(self.nxb)
                nu.append(self.nub)
                ng.append(n_eq + n_node * (1 if j > 0 else 0) + len(br.path_rows) * n_int)
            row_map = allocate(fs.n_rows)[:, None]
            uses.append(
                StageUse(
                    fs,
                    _take(w, self.indices("stop").reshape(-1)),
                    ca.MX(0, 1),
                    self._stage_constants(scales, self._s_bx),
                    self.indices("stop").reshape(-1, 1),
                    row_map,
                    _signs(fs.n_rows, 0),
                )
            )
            stage = self.N + 1 + self.Nb
            rows.add(kinds_b, stage=stage, point=0, phase=br.name, tau=1.0)
            rows.add(br.end_rows, stage=stage, point=-1, phase=br.name, tau=1.0)
            nx.append(self.nxb)
            nu.append(0)
            ng.append(len(kinds_b) + len(br.end_rows))

        first = Layout("X", [*self.powered_z.items, *POWERED_GLOBALS.items]).unpack(uses[0].X[:, 0]
                                                                                 * _take(scales, self._s_px))
        linear = _weight(problem_vector, Objective.PEAK_ACCELERATION) * first["peak_accel_mps2"] \
            + _weight(problem_vector, Objective.TIME) * first["duration_s"]
        self.assembly = Assembly(
            uses,
            w,
            p,
            problem_vector,
            np.concatenate(gap_rows),
            np.concatenate(gap_cols),
            linear,
            n_rows,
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
        self.structure = None if self.shared_nodes else {"N": len(nx) - 1, "nx": nx, "nu": nu, "ng": ng}
        self.row_record = np.empty(len(rows.record), dtype=object)  # the record of each row (None: an equation)
        self.row_record[:] = rows.record
        self.row_kind = np.array(rows.kind, dtype=object)
        self.row_stage = np.array(rows.stage)
        self.row_point = np.array(rows.point)
        self.row_phase = np.array(rows.phase, dtype=object)
        self.row_tau = np.array(rows.tau)
        self._row_scale = np.array(rows.scale)  # a record's row's scale (NaN: an equation's, from Scales)
        self._row_scale_index = np.array(rows.scale_index, dtype=int)  # an equation's scale in Scales.vector()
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

    def _checked(self, scales: Scales) -> np.ndarray:
        """``scales.vector()``, refused (``ValueError``) unless it has this NLP's size."""
        v = scales.vector()
        if v.size != self.n_scales:
            raise ValueError(f"scales: {v.size} entries, expected {self.n_scales} (the scales of a problem on the "
                             f"{self.model.value} model)")
        return v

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
        scales = Scales.for_problem(problem) if scales is None else scales
        return np.concatenate([problem.parameters(), self._checked(scales)])

    def variable_scales(self, scales: Scales) -> np.ndarray:
        """The physical value of one unit of each entry of ``w`` under ``scales`` (``n_w``).

        Parameters
        ----------
        scales : Scales
            A solve's scales.
        """
        return self._checked(scales)[self._w_scale]

    def row_scales(self, scales: Scales) -> np.ndarray:
        """The scale of each row of ``g`` under ``scales`` (``n_g``; scaled row = physical row / scale): a record's
        own scale, an equation's its state's.

        Parameters
        ----------
        scales : Scales
            A solve's scales.
        """
        out = self._row_scale.copy()
        out[self._equations] = self._checked(scales)[self._row_scale_index[self._equations]]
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
        if old.same_as(new):
            return w, lam_x, lam_g
        s_old, s_new = self.variable_scales(old), self.variable_scales(new)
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

    def variable_positions(self, phase: PhaseName | str, variable: str, *, nodes: bool = False
                           ) -> tuple[np.ndarray, np.ndarray]:
        """Positions in ``w`` of every copy of one variable of a phase, and the normalised time of each.

        Parameters
        ----------
        phase : PhaseName or str
            ``"powered"`` or ``"braking"``.
        variable : str
            A state of ``z``, a global or the control of the phase.
        nodes : bool
            Only the node copies of a state (not the collocation helpers), and of a global the stages' own.

        Returns
        -------
        positions, tau : numpy.ndarray
            Integer positions and the times in ``[0, 1]`` of the phase (the helpers': their collocation times).
        """
        braking = coerce(PhaseName, phase, field="phase") is PhaseName.BRAKING
        n = self.Nb if braking else self.N
        z_layout, g_layout, control, helpers = ((BRAKING_Z, BRAKING_GLOBALS, BRAKING_CONTROL, self.idx_bh) if braking
                                                else (self.powered_z, POWERED_GLOBALS, POWERED_CONTROL, self.idx_ph))
        interval = self._ib if braking else self._ip
        node_tau = np.arange(n + 1) / max(n, 1)
        if variable in control.names:
            return (self.idx_B if braking else self.idx_dF).reshape(-1), np.arange(n) / max(n, 1)
        if variable in g_layout.names:
            column = g_layout.index(variable)
            ix = (self.idx_bg if braking else self.idx_pg)[:, column]
            if braking and not nodes and variable == "duration_s":
                return np.concatenate([ix, self.idx_Tb]), np.concatenate([node_tau, np.zeros(self.idx_Tb.size)])
            return ix, node_tau
        column = z_layout.index(variable)
        ix = (self.idx_bz if braking else self.idx_pz)[:, column]
        if nodes or helpers.size == 0 or interval is None:
            return ix, node_tau
        h_tau = (np.arange(n)[:, None] + np.asarray(interval.helper_tau)[None, :]) / n
        return np.concatenate([ix, helpers[..., column].ravel()]), np.concatenate([node_tau, h_tau.ravel()])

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
                *(self.idx_pz[:, z.span(f"{b}x_f", f"{b}R")] for b in bodies),
                *(self.idx_ph[..., z.span(f"{b}x_f", f"{b}R")].reshape(-1, n_x) for b in bodies),
                self.idx_bz,
                self.idx_bh.reshape(-1, n_x),
            ]
        )
        for name, bound in _STATE_BOX.items():
            column = STATE.index(name)
            lbx[states[:, column]], ubx[states[:, column]] = -bound, bound
        for box in self.boxes:  # the records that bound one variable: intersected with the boxes above
            lo, hi = box.record.bounds(lim)
            where = self.variable_positions(box.record.phase, box.variable)[0]
            lbx[where], ubx[where] = np.maximum(lbx[where], lo), np.minimum(ubx[where], hi)
        start = self.idx_pz[0, z.span("x_f", bodies[-1] + "R")]
        lbx[start] = ubx[start] = self.start_state(problem)
        if problem.thrust_starts_at_zero:  # from the holding thrust of the rest state (exactly 0 N on a level
            # base, rest_equilibrium; a negative one, downhill, clipped into the thrust's own bounds)
            first = self.idx_pz[0, z.index("thrust_N")]
            lbx[first] = ubx[first] = np.clip(rest_eq.u[CART_INPUTS.index("F_motor")], lbx[first], ubx[first])
        durations = np.concatenate([self.idx_duration, self.idx_braking_duration, self.idx_Tb])
        lbx[durations], ubx[durations] = _DURATION_RANGE_S
        lbx[self.idx_peak], ubx[self.idx_peak] = -_PEAK_RANGE_MPS2, _PEAK_RANGE_MPS2

        # every row's bounds from its record (the transcription's own equations: = 0)
        resolved = {id(r): r.bounds(lim) for r in self.records}
        lbg, ubg = np.zeros(self.n_g), np.zeros(self.n_g)
        for i, record in enumerate(self.row_record):
            if record is not None:
                lbg[i], ubg[i] = resolved[id(record)]
        row_scale, scale = self.row_scales(scales), self.variable_scales(scales)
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

    def pack(self, u: Unpacked, scales: Scales) -> np.ndarray:
        """The scaled decision vector of physical trajectories (with :attr:`shared_nodes`, a node's state is
        the last collocation state before it: where the two given disagree, the collocation state is kept).

        Parameters
        ----------
        u : Unpacked
            Same shapes as :meth:`unpack` gives (``powered_t`` and ``braking_t`` are not used).
        scales : Scales
            The scales of the solve it is for.
        """
        w = np.zeros(self.n_w)
        w[self.idx_pz] = u.powered_z
        w[self.idx_duration] = u.duration_s
        w[self.idx_peak] = u.peak_accel_mps2
        w[self.idx_dF] = u.thrust_rate
        w[self.idx_ph] = u.powered_helpers
        if self.braking:
            w[self.idx_bz] = u.braking_z
            w[self.idx_braking_duration] = u.braking_duration_s
            w[self.idx_Tb] = u.braking_duration_s
            w[self.idx_B] = u.brake_force
            w[self.idx_bh] = u.braking_helpers
        return w / self.variable_scales(scales)

    def unpack(self, w: np.ndarray, scales: Scales) -> Unpacked:
        """Physical trajectories of a scaled decision vector.

        Parameters
        ----------
        w : numpy.ndarray
            The decision vector (``n_w``).
        scales : Scales
            Its scales (a solution's :attr:`~.result.RawSolution.scales`).
        """
        x = np.asarray(w, dtype=float).ravel() * self.variable_scales(scales)
        duration = float(x[self.idx_duration[0]])
        braking_duration = float(x[self.idx_Tb[0]]) if self.braking else 0.0
        return Unpacked(
            powered_t=np.linspace(0.0, duration, self.N + 1),
            powered_z=x[self.idx_pz],
            thrust_rate=x[self.idx_dF],
            powered_helpers=x[self.idx_ph],
            duration_s=duration,
            peak_accel_mps2=float(x[self.idx_peak[0]]),
            braking_t=np.linspace(0.0, braking_duration, self.Nb + 1) if self.braking else np.zeros(0),
            braking_z=x[self.idx_bz],
            brake_force=x[self.idx_B],
            braking_helpers=x[self.idx_bh],
            braking_duration_s=braking_duration,
        )

    def time_scaled(self, w: np.ndarray, factor: float, scales: Scales) -> np.ndarray:
        """``w`` with the launch run ``factor`` times faster: a predictor for a target speed ``factor`` times higher.

        Distances and angles are kept; the velocities (``U .. R``) scale by ``factor``, the thrust, the braking
        force and ``a_peak`` by ``factor^2``, the thrust rate by ``factor^3``, the durations by ``1 / factor``
        (exact for a point mass under constant acceleration).

        Parameters
        ----------
        w : numpy.ndarray
            A scaled decision vector.
        factor : float
            Ratio of the new to the old target speed.
        scales : Scales
            The scales of ``w``, and of the result.
        """
        u = self.unpack(w, scales)

        def fast(z: np.ndarray) -> np.ndarray:
            z = z.copy()
            z[..., STATE.span("U", "R")] *= factor
            if z.shape[-1] == self.powered_z.size:
                if self.model is AttachmentModel.TWO_BODY:
                    z[..., self.powered_z.span(f"{_UAV}U", f"{_UAV}R")] *= factor
                z[..., self.powered_z.index("thrust_N")] *= factor**2
            return z

        return self.pack(
            Unpacked(
                powered_t=u.powered_t / factor,
                powered_z=fast(u.powered_z),
                thrust_rate=u.thrust_rate * factor**3,
                powered_helpers=fast(u.powered_helpers),
                duration_s=u.duration_s / factor,
                peak_accel_mps2=u.peak_accel_mps2 * factor**2,
                braking_t=u.braking_t / factor,
                braking_z=fast(u.braking_z),
                brake_force=u.brake_force * factor**2,
                braking_helpers=fast(u.braking_helpers),
                braking_duration_s=u.braking_duration_s / factor,
            ),
            scales,
        )

    def helper_times(self, phase: PhaseName | str) -> tuple[float, ...]:
        """Normalised times of the helper states within an interval.

        Parameters
        ----------
        phase : PhaseName or str
            ``"powered"`` or ``"braking"``.
        """
        phase = coerce(PhaseName, phase, field="phase")
        interval = self._ip if phase is PhaseName.POWERED else self._ib
        return interval.helper_tau if interval is not None else ()
