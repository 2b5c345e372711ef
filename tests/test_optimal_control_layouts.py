"""The named layout of the launch NLP's decision vector against the order :class:`LaunchNLP` documents.

Reference: the class docstring's stage table and its count ``n_w = N (16 + 13 n_h) + 15 + 1 + Nb (14 +
12 n_hb) + 13`` (the ``+ 1`` and the braking terms vanish without braking), evaluated by hand here.
"""

from __future__ import annotations

import numpy as np
import pytest

from catapult.optimal_control.layouts import POWERED_Z, decision_layout
from catapult.optimal_control.problem import PROBLEM_VECTOR, LaunchProblem, Objective


@pytest.mark.parametrize(("n", "nb", "nh", "nhb", "braking"), [(5, 3, 0, 0, True), (4, 2, 3, 2, True),
                                                               (6, 0, 2, 0, False)])
def test_size_is_the_documented_count(n: int, nb: int, nh: int, nhb: int, braking: bool) -> None:
    w = decision_layout(n, nb, nh, nhb, braking)
    expected = n * (16 + 13 * nh) + 15 + (1 + nb * (14 + 12 * nhb) + 13 if braking else 0)
    assert w.size == expected


def test_positions_follow_the_stage_table() -> None:
    n, nb, nh, nhb = 3, 2, 2, 1
    w = decision_layout(n, nb, nh, nhb, True)
    stride = 15 + 1 + 13 * nh  # X_k (15) then U_k = [dF/dt, H_k]
    # X_k = [x (12), F, T_p, a_peak]: the thrust of stage k sits at k stride + 12, its pitch at k stride + 4.
    assert w.indices("powered.X.z.thrust_N") == [k * stride + 12 for k in range(n)]
    assert w.indices("powered.X.z.theta") == [k * stride + 4 for k in range(n)]
    assert w.indices("powered.X.peak_accel_mps2") == [k * stride + 14 for k in range(n)]
    assert w.indices("powered.U.thrust_rate_Nps") == [k * stride + 15 for k in range(n)]
    helpers = np.asarray(w.indices("powered.U.H"))
    assert helpers.shape == (n, nh, 13) and helpers[0, 1, 0] == 16 + 13
    release = n * stride
    assert w.index("release.X.z.x_f") == release and w.index("release.braking_duration_s") == release + 15
    first_braking = release + 16
    braking_stride = 13 + 1 + 12 * nhb
    assert w.indices("braking.X.duration_s") == [first_braking + j * braking_stride + 12 for j in range(nb)]
    assert w.indices("stop.z.x_f") == [first_braking + nb * braking_stride]
    assert POWERED_Z.names[-1] == "thrust_N" and POWERED_Z.size == 13


def test_parameters_are_packed_by_name() -> None:
    problem = LaunchProblem(objective={Objective.PEAK_ACCELERATION: 2.5})
    q = problem.parameters()
    assert q.size == len(PROBLEM_VECTOR.names) == PROBLEM_VECTOR.size
    assert q[PROBLEM_VECTOR.index("cart.mass_kg")] == problem.config.cart.mass_kg
    assert q[PROBLEM_VECTOR.index("motor.copper_loss_WpN2")] == problem.config.motor.copper_loss_WpN2
    assert q[PROBLEM_VECTOR.index(f"weight.{Objective.PEAK_ACCELERATION.value}")] == 2.5
