"""The decision vector of the launch NLP: its named layout, where each part is, its scales, and the conversions
between physical trajectories (:class:`Unpacked`) and the scaled vector.

:class:`DecisionVector` is the view :class:`~.nlp.LaunchNLP` composes: the order and the sizes are declared once,
as the nested layout :func:`~.layouts.decision_layout` (:attr:`DecisionVector.layout`); :meth:`DecisionVector.indices`
and :meth:`DecisionVector.nodes` find any part by name, and with shared nodes (Radau collocation for IPOPT) two
names may hold one position of ``w``. :class:`Scales` are a solve's: the vector is scaled entry by entry by them
(:meth:`DecisionVector.variable_scales`), and they travel in the NLP's parameters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from catapult.contract.enums import coerce
from catapult.contract.layout import Layout
from catapult.contract.model import STATE
from catapult.model.point_mass import PointMassLaunch
from catapult.optimal_control.errors import ProblemError
from catapult.optimal_control.layouts import (
    BRAKING_CONTROL,
    BRAKING_GLOBALS,
    BRAKING_Z,
    POWERED_CONTROL,
    POWERED_GLOBALS,
    PhaseName,
    decision_layout,
    powered_z,
)
from catapult.optimal_control.phases import Phase
from catapult.optimal_control.problem import LaunchProblem
from catapult.optimal_control.transcription import Interval
from catapult.simulate.options import AttachmentModel

__all__ = ["DecisionVector", "Scales", "Unpacked"]

#: The prefix of the UAV's states in the two-body model's powered state (:data:`~.layouts.TWO_BODY_POWERED_Z`).
_UAV = "uav_"


@dataclass(frozen=True)
class Scales:
    """Typical magnitudes of the variables of one solve (:meth:`for_problem`: from the problem solved).

    They are numbers of the solve, not of the NLP: :meth:`vector` is the tail of the NLP's parameter vector
    (:meth:`~.nlp.LaunchNLP.parameters`), from which every stage builds its scale constants, so one NLP (and its
    compiled stage libraries) solves every problem in that problem's own scales. A solution carries the scales it is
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

    def __post_init__(self) -> None:
        # each part a read-only array of finite, positive numbers: a stored solution is read in the scales it carries
        for part in ("powered_state", "powered_control", "braking_state", "braking_control"):
            values = np.array(getattr(self, part), dtype=float).reshape(-1)
            bad = ~(np.isfinite(values) & (values > 0.0))
            if bad.any():
                k = int(np.flatnonzero(bad)[0])
                raise ProblemError(f"scales.{part}[{k}] = {values[k]!r}: expected a finite scale > 0",
                                   field=f"scales.{part}")
            values.setflags(write=False)
            object.__setattr__(self, part, values)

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


class DecisionVector:
    """The decision vector ``w`` of one :class:`~.nlp.LaunchNLP` (its order: the NLP's docstring).

    Parameters
    ----------
    powered, braking_phase : Phase
        The phases transcribed (their sizes).
    powered_interval, braking_interval : Interval
        Their intervals (the helper states; ``braking_interval`` None without braking).
    N, Nb : int
        Powered and braking intervals.
    braking : bool
        Whether the braking phase is transcribed.
    model : AttachmentModel
        The rigid or the two-body model (the powered state, :func:`~.layouts.powered_z`).
    assembled : bool
        The NLP's derivatives are assembled from its stages (then Radau's nodes are shared, :attr:`shared_nodes`).

    Attributes
    ----------
    layout : catapult.contract.layout.Layout
        The named layout of ``w`` (with :attr:`shared_nodes`, two of its names may share a position of ``w``).
    n_w : int
        Entries of ``w``.
    shared_nodes : bool
        Each node after the first is the last collocation state before it.
    n_scales : int
        Entries of :meth:`Scales.vector`.
    nxp, nup, nxb, nub, nur : int
        The sizes of a powered stage's ``X`` and ``U``, a braking stage's, and the release stage's ``U``.
    nhp, nhb : int
        Helper states per powered and braking interval.
    position : numpy.ndarray
        The position in ``w`` of every entry of :attr:`layout`.
    s_px, s_pu, s_bx, s_bu, s_pus, s_bus : numpy.ndarray
        Positions in :meth:`Scales.vector` of the scales of a powered stage's ``X``, of its control, of a braking
        stage's ``X`` and its control, and of a powered and a braking stage's whole ``U`` (the control, then the
        helper states).
    off_release, off_braking, off_stop : int
        Offsets of the release, the braking and the stop parts in :attr:`layout`.
    idx_pz, idx_pg, idx_duration, idx_peak, idx_dF, idx_ph, idx_bz, idx_bg, idx_braking_duration, idx_B, idx_bh, \
idx_Tb : numpy.ndarray
        Positions in ``w``: the powered nodes' ``z`` and globals, ``T_p`` and ``a_peak`` at every node, the thrust
        rates, the powered helpers, the braking nodes' ``z`` and globals, ``T_b`` at every braking node, the
        braking forces, the braking helpers, the release stage's ``T_b``.
    """

    def __init__(self, powered: Phase, braking_phase: Phase, powered_interval: Interval,
                 braking_interval: Interval | None, *, N: int, Nb: int, braking: bool, model: AttachmentModel,
                 assembled: bool) -> None:
        pw, br = powered, braking_phase
        self.N, self.Nb, self.braking, self.model = N, Nb, braking, model
        self.powered_z = powered_z(model)
        self._ip, self._ib = powered_interval, braking_interval
        self.nxp, self.nxb = pw.nz + pw.ng, br.nz + br.ng
        # the positions of the parts of Scales.vector() (the scales' part of the parameters)
        self.s_px = np.arange(self.nxp)
        self.s_pu = np.array([self.nxp])
        self.s_bx = self.nxp + 1 + np.arange(self.nxb)
        self.s_bu = np.array([self.nxp + 1 + self.nxb])
        self.n_scales = self.nxp + self.nxb + 2
        self.nhp = self._ip.n_helpers
        self.nup = pw.nw + pw.nz * self.nhp
        self.nhb = self._ib.n_helpers if self._ib is not None else 0
        self.nub = br.nw + br.nz * self.nhb
        self.nur = 1 if self.braking else 0
        self.layout = layout = decision_layout(self.N, self.Nb, self.nhp, self.nhb, self.braking, self.powered_z)
        self.shared_nodes = assembled and self._ip.ends_on_last_helper and (
            self._ib is None or self._ib.ends_on_last_helper)
        self.position = self._shared_positions()
        self.n_w = int(self.position.max()) + 1
        ix = self.indices
        # the scale of every entry of w: its position in Scales.vector()
        scale = np.empty(self.n_w, dtype=int)
        scale[ix("powered.X")] = self.s_px
        scale[ix("powered.U.thrust_rate_Nps")] = self.s_pu[POWERED_CONTROL.index("thrust_rate_Nps")]
        scale[ix("powered.U.H")] = self.s_px[: pw.nz]
        scale[ix("release.X")] = self.s_px
        scale[ix("release.braking_duration_s")] = self.s_bx[BRAKING_Z.size + BRAKING_GLOBALS.index("duration_s")]
        scale[ix("braking.X")] = self.s_bx
        scale[ix("braking.U.brake_force_N")] = self.s_bu[BRAKING_CONTROL.index("brake_force_N")]
        scale[ix("braking.U.H")] = self.s_bx[: br.nz]
        scale[ix("stop")] = self.s_bx
        self._w_scale = scale
        # the scales of a stage's U (positions in Scales.vector()): the control's, then its helpers' states'
        self.s_pus = np.concatenate([self.s_pu, np.tile(self.s_px[: pw.nz], self.nhp)])
        self.s_bus = np.concatenate([self.s_bu, np.tile(self.s_bx[: br.nz], self.nhb)])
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
        return ix if full else self.position[ix]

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

    def scale_vector(self, scales: Scales) -> np.ndarray:
        """``scales.vector()``, refused (:class:`~.errors.ProblemError`, field ``scales``) unless it has this NLP's
        size.

        Parameters
        ----------
        scales : Scales
            A solve's scales.
        """
        v = scales.vector()
        if v.size != self.n_scales:
            raise ProblemError(f"scales: {v.size} entries, expected {self.n_scales} (the scales of a problem on the "
                               f"{self.model.value} model)", field="scales")
        return v

    def variable_scales(self, scales: Scales) -> np.ndarray:
        """The physical value of one unit of each entry of ``w`` under ``scales`` (``n_w``).

        Parameters
        ----------
        scales : Scales
            A solve's scales.
        """
        return self.scale_vector(scales)[self._w_scale]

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
