"""A second :func:`~catapult.optimal_control.optimize` in a process reuses the optimizer of its shape.

Reference for the optimum: a :class:`~catapult.optimal_control.optimizer.LaunchOptimizer` built afresh for the
same problem (independent of the process-wide cache), to 1e-6 relative; and the analytic lower bound of the
peak acceleration, ``v^2 / (2 L)`` (constant acceleration over the powered length), which the optimum meets
to 1e-3 relative (the gap and hook limits are inactive at these targets).

The slow case: ``Solver(compiled=True)`` (stage functions and their derivatives compiled) reaches the optimum
of the virtual machine in the same iterations.
"""

from __future__ import annotations

import json

import pytest

from catapult.model.parameters import CatapultConfig
from catapult.optimal_control import optimize
from catapult.optimal_control import optimizer as opt
from catapult.optimal_control.problem import LaunchProblem
from catapult.runtime import compiled as compiled_module

N = 30  # RK4 multiple shooting (the default) is stable on the levitation's modes from N = 21 at 14 m/s


@pytest.mark.slow
def test_second_optimize_pays_no_setup_and_finds_the_same_optimum() -> None:
    opt._SHARED.clear()
    first = optimize(target_speed=14.0, N=N)
    second = optimize(target_speed=15.0, N=N)
    assert first.stats.setup_time_s > 0.0
    assert second.stats.setup_time_s == 0.0
    assert len(opt._SHARED) == 1
    problem = LaunchProblem(CatapultConfig(), target_speed_mps=15.0)
    fresh = opt.LaunchOptimizer(problem, opt.make_transcription(None, N), opt.make_solver(None)).solve()
    assert second.summary()["peak_accel_mps2"] == pytest.approx(fresh.summary()["peak_accel_mps2"], rel=1e-6)
    length = CatapultConfig().track.powered_length_m
    assert second.summary()["peak_accel_mps2"] == pytest.approx(15.0**2 / (2 * length), rel=1e-3)


@pytest.mark.slow
def test_other_shapes_get_their_own_optimizer() -> None:
    opt._SHARED.clear()
    optimize(target_speed=14.0, N=N)
    optimize(target_speed=14.0, N=N + 2)
    assert len(opt._SHARED) == 2


@pytest.mark.slow
def test_compiled_stages_give_the_same_optimum() -> None:
    """Reference: the same NLP on CasADi's virtual machine; the compiled stage functions and derivatives
    differ by floating-point rounding only, so IPOPT takes the same iterations to the same optimum (1e-6
    relative on the peak acceleration and the release time)."""
    from catapult.optimal_control.solver import Solver

    problem = LaunchProblem(CatapultConfig(), target_speed_mps=15.0)
    results = {}
    for compiled in (False, True):
        optimizer = opt.LaunchOptimizer(problem, opt.make_transcription("radau", 10), Solver(compiled=compiled))
        assert optimizer.nlp.compiled is compiled
        results[compiled] = optimizer.solve()
    fast, slow = results[True], results[False]
    labels = [json.loads(path.read_text())["label"] for path in compiled_module.cache_folder().glob("*.json")]
    assert any("powered_stage" in label for label in labels)  # the stages were built into the cache
    assert fast.stats.iterations == slow.stats.iterations
    for key in ("peak_accel_mps2", "release_time_s"):
        assert fast.summary()[key] == pytest.approx(slow.summary()[key], rel=1e-6), key
