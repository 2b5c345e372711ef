"""The row assembly (:mod:`catapult.optimal_control.rows`): every row of ``g`` placed once, the stage structure.

Expected values are counting identities of the transcription, not the code's own numbers: each stage's kept rows
take distinct places that together are ``0 .. n_g - 1``; the gap-closing rows are the dynamics rows and meet the
next stage's state; the structured solvers' ``nx``, ``nu``, ``ng`` add up to the decision vector and the rows.
"""

from __future__ import annotations

import numpy as np
import pytest

from catapult.optimal_control import LaunchProblem, MultipleShooting
from catapult.optimal_control.nlp import LaunchNLP
from catapult.optimal_control.problem import ConstraintKind
from catapult.optimal_control.rows import RowAssembly


@pytest.fixture(scope="module")
def nlp() -> LaunchNLP:
    return LaunchNLP(LaunchProblem(), MultipleShooting(N=20))


@pytest.mark.slow  # the NLP's build: about 1 s
def test_every_row_of_g_is_placed_once(nlp: LaunchNLP) -> None:
    placed = np.concatenate([u.rows[u.rows >= 0] for u in nlp.assembly.uses])
    assert np.array_equal(np.sort(placed), np.arange(nlp.n_g))


@pytest.mark.slow  # the NLP's build: about 1 s
def test_the_gap_rows_are_the_dynamics_rows_and_meet_the_next_states(nlp: LaunchNLP) -> None:
    gaps = np.flatnonzero(nlp.row_kind == ConstraintKind.DYNAMICS)
    # one row per entry of each stage's state that continues into the next stage: the powered intervals' X (state,
    # thrust, globals), the release's cart state and T_b, the braking intervals' X
    d = nlp.decision
    assert gaps.size == nlp.N * d.nxp + d.nxb + nlp.Nb * d.nxb
    columns = np.concatenate([u.columns.ravel(order="F") for u in nlp.assembly.uses])
    assert np.array_equal(np.sort(columns), np.arange(nlp.n_w))  # each variable in one stage (no shared nodes)


@pytest.mark.slow  # the NLP's build: about 1 s
def test_the_stage_structure_counts_every_variable_and_row(nlp: LaunchNLP) -> None:
    s = nlp.structure
    assert s["N"] == nlp.N + 1 + nlp.Nb  # stages 0 .. N + Nb + 1: intervals, the release, intervals, the stop
    assert sum(s["nx"]) + sum(s["nu"]) == nlp.n_w
    assert sum(s["ng"]) + sum(s["nx"][1:]) == nlp.n_g  # the gap rows are counted as the next stage's nx


def test_shared_nodes_drop_the_state_gap_rows_only() -> None:
    rows = RowAssembly(shared_nodes=True)
    assert rows.kept_gaps(15, 13).tolist() == [False] * 13 + [True] * 2
    assert RowAssembly(shared_nodes=False).kept_gaps(15, 13).all()
    assert rows.allocate(3).tolist() == [0, 1, 2] and rows.allocate(2).tolist() == [3, 4] and rows.n_rows == 5
