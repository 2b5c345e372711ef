"""The NLP's decision-vector view (catapult.optimal_control.decision) and the split of LaunchNLP.

References:

* values stored before the split (the optimum of a Radau NLP with braking, to the last bit);
* the layout itself: every named part's positions, read through the view, are those of
  :func:`~catapult.optimal_control.layouts.decision_layout` merged by the shared nodes (an exact identity), and the
  NLP's delegates return the view's arrays.

The solves run on CasADi's virtual machine (``CATAPULT_COMPILE_NLP=0``, tests/conftest.py).
"""

from __future__ import annotations

import numpy as np
import pytest

from catapult.optimal_control import DirectCollocation, LaunchOptimizer, LaunchProblem, MultipleShooting
from catapult.optimal_control.decision import DecisionVector
from catapult.optimal_control.nlp import LaunchNLP


@pytest.mark.slow  # two small NLPs built (about 1 s, VM)
@pytest.mark.parametrize("transcription", [DirectCollocation(N=3), MultipleShooting(N=4, braking_intervals=2)])
def test_the_view_holds_every_part_of_the_layout_once(transcription) -> None:
    nlp = LaunchNLP(LaunchProblem(), transcription, compiled=False)
    view = nlp.decision
    assert isinstance(view, DecisionVector) and view.n_w == nlp.n_w and view.layout is nlp.layout
    # every position of w is held by some part, and the shared nodes are exactly the merged copies
    held = view.position
    assert np.array_equal(np.unique(held), np.arange(nlp.n_w))
    merged = view.layout.size - nlp.n_w
    assert merged == (13 * view.N + 12 * view.Nb if view.shared_nodes else 0)
    np.testing.assert_array_equal(nlp.indices("powered.X.z.thrust_N"), view.indices("powered.X.z.thrust_N"))
    np.testing.assert_array_equal(nlp.nodes("X.z"), view.idx_pz)
    np.testing.assert_array_equal(nlp.variable_positions("braking", "brake_force_N")[0], view.idx_B.reshape(-1))


@pytest.mark.slow  # a Radau NLP built and solved by IPOPT (about 1.5 s, VM)
def test_the_nlp_split_leaves_the_optimum_bitwise_unchanged() -> None:
    # Reference: values stored before LaunchNLP was split into its decision-vector view (decision.py), its stage
    # construction (stages.py) and its row assembly (nlp.py), computed on this machine at commit 97b0379 (the
    # scales of each solve already in; the same at 322d044 before them): the same NLP gives the same iterates,
    # so the optimum is the same to the last bit. Radau collocation with braking exercises the shared nodes,
    # the helper states and both phases.
    # (Re-store these when the NLP itself changes on purpose: a new row, another discretisation.)
    result = LaunchOptimizer(LaunchProblem(), DirectCollocation(N=6)).solve()
    assert result.stats.iterations == 18
    # a regression check, not an independent reference: 1e-12 leaves room for another BLAS or MUMPS build
    assert result.peak_accel_mps2 == pytest.approx(14.110064660370453, rel=1e-12)
    assert result.objective == pytest.approx(14.110095226691573, rel=1e-12)
