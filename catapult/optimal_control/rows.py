"""The launch NLP's row assembly: where each stage's rows go in ``g``, and what each row is.

:class:`~.nlp.LaunchNLP` builds ``g`` stage by stage, in the order of the stages: the powered intervals, the release
node, the braking intervals, the stop node. Each stage's rows ``R`` (:mod:`~.stages`) are

* an interval's ``[pred, eq, c_node, c_int]``: ``pred`` the predicted start of the next stage (it enters ``g`` as
  the gap-closing row ``X_{k+1} - pred_k``), ``eq`` the collocation equations, ``c_node`` the path and node-only
  constraints at the interval's first node, ``c_int`` the path constraints at its interior points;
* an end node's ``[pred, c_node, c_end]``: the release carries the cart's state into the braking phase, the stop
  node carries nothing.

:class:`RowAssembly` allots each stage's rows their places in ``g`` (-1 for the rows ``g`` leaves out: the node
rows of the first braking interval, whose node is the release node; with shared nodes the gap-closing rows of a
node's state, which is the interval's last collocation state), keeps the stages' placements
(:class:`~.derivatives.StageUse`), the gap-closing rows and the next stages' columns they meet, the stage structure
of the structured solvers (``nx``, ``nu``, ``ng`` of each stage, as fatrop and HPIPM count them) and, in the order of
``g``, the metadata of every row (:class:`RowTable`).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from catapult.optimal_control.constraints import Constraint
from catapult.optimal_control.derivatives import StageFamily, StageUse
from catapult.optimal_control.layouts import PhaseName
from catapult.optimal_control.phases import Phase
from catapult.optimal_control.problem import ConstraintKind
from catapult.optimal_control.stages import node_records, signs
from catapult.optimal_control.transcription import Interval

__all__ = ["RowAssembly", "RowTable"]


class RowTable:
    """Metadata of the constraint rows, appended in the order of ``g``: each row's record (None for the
    transcription's own dynamics and collocation rows), kind, scale, stage, point, phase and normalised time.
    A record's row has the record's scale; an equation's row the scale of its state, which is a solve's
    (:class:`~.decision.Scales`): its position in :meth:`~.decision.Scales.vector` (-1 for a record's row)."""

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
        """Rows of constraint records (one entry per row), with the records' scales.

        Parameters
        ----------
        records : tuple of Constraint
            The records, one row each.
        stage, point : int
            The stage and the point within it (0 its first node, ``i + 1`` its ``i``-th interior point, -1 a
            phase's end).
        phase : PhaseName
            The phase.
        tau : float
            Normalised time within the phase [-].
        """
        self._extend([*records], [r.kind for r in records], [r.scale for r in records], [-1] * len(records), stage,
                     point, phase, tau)

    def add_equations(self, kind: ConstraintKind, scale_index: np.ndarray, *, stage: int, point: int,
                      phase: PhaseName, tau: float) -> None:
        """Rows of the transcription's own equations (dynamics, collocation), scaled by their states' scales.

        Parameters
        ----------
        kind : ConstraintKind
            ``DYNAMICS`` or ``COLLOCATION``.
        scale_index : numpy.ndarray
            The positions of the rows' states' scales in :meth:`~.decision.Scales.vector`.
        stage, point, phase, tau
            As for :meth:`add`.
        """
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


class RowAssembly:
    """The rows of ``g`` allotted stage by stage (see the module docstring).

    Parameters
    ----------
    shared_nodes : bool
        A node's state is the last collocation state of the interval before it (Radau collocation): the
        gap-closing rows of the states go (they would read ``0 = 0``), the phase globals' stay.

    Attributes
    ----------
    table : RowTable
        The rows' metadata, in the order of ``g``.
    n_rows : int
        Rows allotted so far.
    uses : list of StageUse
        The stages' placements, one per kind of stage and phase.
    gap_rows, gap_cols : list of numpy.ndarray
        The gap-closing rows and the columns of the next stages' states they meet (``+1`` in the Jacobian).
    nx, nu, ng : list of int
        Per stage, the sizes of its state, its control and its rows other than the gap-closing ones.
    """

    def __init__(self, *, shared_nodes: bool) -> None:
        self.shared_nodes = bool(shared_nodes)
        self.table = RowTable()
        self.n_rows = 0
        self.uses: list[StageUse] = []
        self.gap_rows: list[np.ndarray] = []
        self.gap_cols: list[np.ndarray] = []
        self.nx: list[int] = []
        self.nu: list[int] = []
        self.ng: list[int] = []

    def allocate(self, count: int) -> np.ndarray:
        """The next ``count`` rows of ``g``.

        Parameters
        ----------
        count : int
            How many.
        """
        out = np.arange(self.n_rows, self.n_rows + count)
        self.n_rows += count
        return out

    def kept_gaps(self, n_x: int, nz: int) -> np.ndarray:
        """Which of a stage's ``n_x`` gap-closing rows ``g`` keeps: with :attr:`shared_nodes` the ``nz`` rows of
        the next node's state are ``0 = 0`` and go; the phase globals' rows stay.

        Parameters
        ----------
        n_x : int
            The size of the stage's state ``X`` (the phase's state and its globals).
        nz : int
            The size of the phase's state.
        """
        keep = np.ones(n_x, dtype=bool)
        keep[:nz] = not self.shared_nodes
        return keep

    def intervals(self, family: StageFamily, block: ca.MX, c: ca.MX, columns: np.ndarray, next_x: np.ndarray, *,
                  phase: Phase, interval: Interval, first_stage: int, n_x: int, n_u: int, state_scales: np.ndarray,
                  first_node: bool = True) -> None:
        """The rows of a phase's ``n`` equal intervals (``n`` the columns of ``columns``).

        Parameters
        ----------
        family : StageFamily
            The interval's functions, rows ``[pred, eq, c_node, c_int]``.
        block : casadi.MX
            ``(n_x + n_u, n)``: the stages' variables, ``X`` then ``U``, one column per interval.
        c : casadi.MX
            The stages' constants (:func:`~.stages.stage_constants`).
        columns : numpy.ndarray
            ``(n_x + n_u, n)``: the positions in ``w`` of ``block``.
        next_x : numpy.ndarray
            ``(n_x, n)``: the positions in ``w`` of the state each interval's ``pred`` closes the gap to.
        phase : Phase
            The phase.
        interval : Interval
            The transcription's interval (its helpers and interior points).
        first_stage : int
            The stage number of the first interval.
        n_x, n_u : int
            The sizes of a stage's ``X`` and ``U``.
        state_scales : numpy.ndarray
            The positions of ``X``'s scales in :meth:`~.decision.Scales.vector` (the equations' row scales).
        first_node : bool
            Whether the first interval has its node rows (False: its node is the previous phase's end node,
            which has them).
        """
        n = columns.shape[1]
        nz, n_h = phase.nz, interval.n_helpers
        records = node_records(phase)
        n_eq, n_node, n_int = nz * n_h, len(records), len(interval.interior_tau)
        keep = self.kept_gaps(n_x, nz)
        kept = np.r_[np.flatnonzero(keep), n_x: family.n_rows]
        row_map = np.full((family.n_rows, n), -1)
        if first_node:
            row_map[kept, :] = self.allocate(kept.size * n).reshape(n, kept.size).T
        else:
            first = kept[(kept < n_x + n_eq) | (kept >= n_x + n_eq + n_node)]  # no node rows
            row_map[first, 0] = self.allocate(first.size)
            row_map[kept, 1:] = self.allocate(kept.size * (n - 1)).reshape(n - 1, kept.size).T
        self.gap_rows.append(row_map[:n_x][keep].ravel(order="F"))
        self.gap_cols.append(next_x[keep].ravel(order="F"))
        self.uses.append(StageUse(family, block[:n_x, :], block[n_x:, :], c, columns, row_map,
                                  signs(family.n_rows, n_x)))
        for j in range(n):
            stage, node = first_stage + j, first_node or j > 0
            self.table.add_equations(ConstraintKind.DYNAMICS, state_scales[keep], stage=stage, point=0,
                                     phase=phase.name, tau=(j + 1) / n)
            for i in range(n_h):
                self.table.add_equations(ConstraintKind.COLLOCATION, state_scales[:nz], stage=stage, point=i + 1,
                                         phase=phase.name, tau=(j + interval.helper_tau[i]) / n)
            if node:
                self.table.add(records, stage=stage, point=0, phase=phase.name, tau=j / n)
            for i, t in enumerate(interval.interior_tau):
                self.table.add(phase.path_rows, stage=stage, point=i + 1, phase=phase.name, tau=(j + t) / n)
            self.nx.append(n_x)
            self.nu.append(n_u)
            self.ng.append(n_eq + (n_node if node else 0) + len(phase.path_rows) * n_int)

    def end_node(self, family: StageFamily, X: ca.MX, U: ca.MX, c: ca.MX, columns: np.ndarray, *, phase: Phase,
                 stage: int, n_x: int, n_u: int, carry: tuple[Phase, np.ndarray, np.ndarray] | None = None) -> None:
        """The rows of a phase's end node, ``[pred, c_node, c_end]``.

        Parameters
        ----------
        family : StageFamily
            The node's functions.
        X, U : casadi.MX
            Its variables.
        c : casadi.MX
            Its constants.
        columns : numpy.ndarray
            The positions in ``w`` of ``[X, U]``.
        phase : Phase
            The phase it ends.
        stage : int
            Its stage number.
        n_x, n_u : int
            The sizes of ``X`` and ``U``.
        carry : tuple, optional
            ``(next phase, the positions in w of its first state, their scales' positions)``: the node carries its
            state into the next phase (``pred``, its gap-closing rows).
        """
        row_map = self.allocate(family.n_rows)[:, None]
        n_pred = 0 if carry is None else carry[1].size
        self.uses.append(StageUse(family, X, U, c, np.asarray(columns).reshape(-1, 1), row_map,
                                  signs(family.n_rows, n_pred)))
        if carry is not None:
            following, next_columns, next_scales = carry
            self.gap_rows.append(row_map[:n_pred, 0])
            self.gap_cols.append(next_columns)
            self.table.add_equations(ConstraintKind.DYNAMICS, next_scales, stage=stage, point=0,
                                     phase=following.name, tau=0.0)
        records = node_records(phase)
        self.table.add(records, stage=stage, point=0, phase=phase.name, tau=1.0)
        self.table.add(phase.end_rows, stage=stage, point=-1, phase=phase.name, tau=1.0)
        self.nx.append(n_x)
        self.nu.append(n_u)
        self.ng.append(len(records) + len(phase.end_rows))
