"""The optimum is what the problem says, checked by laws the optimiser does not use.

Each test makes a part of the NLP matter and checks it from outside the solver:

* the motor cannot pull: a minimum-time launch that must release at the end of the powered section, on a
  target below what the section reaches, would brake with the motor if it could; with thrust >= 0 it coasts
  instead, so the thrust's lower bound binds (and no sample goes below it) and the release is at the end;
* the electrical energy is ``int (F v + k F^2) dt`` (section "energy" of the problem): the trapezoidal rule on
  the optimum's nodes gives it to the discretisation's accuracy, and the copper loss ``k F^2`` is a tenth of it,
  far above that accuracy;
* the time-scaled predictor of a warm start: a launch run ``f`` times faster has its thrust ``f^2`` and its time
  ``1 / f``, so the thrust rate ``dF/dt`` scales by ``f^3``; the optimum's thrust is linear on each interval with
  the interval's rate (``F_{k+1} = F_k + rate_k h_k``), and so must the predicted point be;
* ``verify()``'s release-speed mismatch is the simulated speed minus the planned one (its documented sign).

Slow: each builds and solves an NLP (2-6 s with the stage libraries in the cache).
"""

from __future__ import annotations

import numpy as np
import pytest

from catapult.optimal_control import DirectCollocation, LaunchOptimizer, LaunchProblem, Objective
from catapult.optimal_control.layouts import POWERED_Z

pytestmark = pytest.mark.slow

_F = POWERED_Z.index("thrust_N")


@pytest.fixture(scope="module")
def default_optimum() -> tuple[LaunchOptimizer, object]:
    optimizer = LaunchOptimizer(LaunchProblem(), DirectCollocation(N=30))
    return optimizer, optimizer.solve()


@pytest.fixture(scope="module")
def fastest_at_the_end() -> object:
    # 12 m/s on the 8 m section (it reaches about 24 m/s): the fastest launch accelerates, then must lose speed.
    problem = LaunchProblem(target_speed_mps=12.0, objective=Objective.TIME, release="at_end", braking=False)
    return LaunchOptimizer(problem, DirectCollocation(N=30)).solve()


def test_the_motor_cannot_pull_so_the_fastest_launch_coasts(fastest_at_the_end: object) -> None:
    result = fastest_at_the_end
    limit = result.problem.limits().max_force_N
    thrust = result.profile.thrust_N
    assert result.success
    assert thrust.min() >= -1e-6 * limit            # never below the bound (IPOPT's bound tolerance)
    assert np.mean(thrust <= 1e-4 * limit) > 0.2    # ... and on it for a good part of the launch
    assert thrust.max() > 0.5 * limit               # it did accelerate hard first


def test_a_release_at_the_end_is_at_the_end(fastest_at_the_end: object) -> None:
    result = fastest_at_the_end
    length = result.problem.config.track.powered_length_m
    assert result.release_position_m == pytest.approx(length, abs=1e-6)
    assert result.release_speed_mps == pytest.approx(12.0, abs=1e-6)


def test_energy_is_mechanical_work_plus_copper_loss(default_optimum: tuple) -> None:
    _, result = default_optimum
    p = result.profile
    k = result.problem.config.motor.copper_loss_WpN2
    mechanical = np.trapezoid(p.thrust_N * p.speed_mps, p.t_s)
    copper = np.trapezoid(k * p.thrust_N**2, p.t_s)
    assert copper > 0.05 * (mechanical + copper)    # the copper loss matters here
    assert result.energy_J == pytest.approx(mechanical + copper, rel=2e-3)  # trapezoid on 30 intervals


def test_the_time_scaled_predictor_keeps_the_thrust_linear_on_each_interval(default_optimum: tuple) -> None:
    optimizer, result = default_optimum
    nlp, scales = optimizer.nlp, result.raw.scales
    for factor in (1.0, 1.25):
        u = nlp.unpack(nlp.time_scaled(result.raw.w, factor, scales), scales)
        thrust, h = u.powered_z[:, _F], np.diff(u.powered_t)
        np.testing.assert_allclose(np.diff(thrust), u.thrust_rate * h, rtol=1e-9,
                                   atol=1e-9 * np.abs(thrust).max())
    original, fast = nlp.unpack(result.raw.w, scales), nlp.unpack(nlp.time_scaled(result.raw.w, 1.25, scales), scales)
    assert fast.duration_s == pytest.approx(original.duration_s / 1.25, rel=1e-12)
    np.testing.assert_allclose(fast.powered_z[:, _F], original.powered_z[:, _F] * 1.25**2, rtol=1e-12)


def test_the_release_speed_mismatch_is_simulated_minus_planned(default_optimum: tuple) -> None:
    _, result = default_optimum
    check = result.verify()
    simulated = check.result.summary["release_speed_mps"]
    assert check.release_speed_mps == simulated
    assert check.release_speed_mismatch_mps == pytest.approx(simulated - result.release_speed_mps, abs=1e-15)
    assert abs(check.release_speed_mismatch_mps) < 1e-3


def test_verify_brakes_the_cart_as_planned() -> None:
    # The plan brakes the cart alone at about half the motor's braking limit, not at the configuration's
    # launch.brake_force_N: re-simulated with the plan's own braking (the profile's schedule), the cart stops
    # where the plan says and its gaps hold the plan's bound (Radau's discretisation error aside: 1e-5 m, a
    # thousandth of the gap), where the configured force overshoots that bound by about 1 mm.
    problem = LaunchProblem(min_gap_m=0.008)
    result = LaunchOptimizer(problem, DirectCollocation(N=20)).solve()
    schedule = result.profile_table().braking
    assert schedule is not None
    np.testing.assert_array_equal(schedule.brake_force_N, result.braking.brake_force_N[:-1])
    check = result.verify()
    cart = check.result.cart
    assert check.outcome.value == "stopped"
    assert float(cart["x_track_m"][-1]) == pytest.approx(result.stop_position_m, abs=5e-3)
    assert float(cart.gaps.min()) >= 0.008 - 1e-5
    assert float(np.max(np.abs(cart["thrust_N"] + schedule(cart["x_track_m"])))) < 1e-9


def test_gap_bounds_the_rest_state_violates_are_refused_before_solving() -> None:
    # The cart rests at about 10 mm (the rest equilibrium, computed here independently of the check): a smallest gap
    # of 20 mm cannot hold at the start of any launch. Refused at once, naming the bound and the rest gap, not
    # left to the solver (the SQP's QPs are then all infeasible and its iterates crawl) and not presumed a too
    # high target.
    from catapult.model.equilibrium import rest_equilibrium
    from catapult.optimal_control import ProblemError, optimize

    rest = float(np.min(rest_equilibrium().gaps))
    assert 0.009 < rest < 0.011
    with pytest.raises(ProblemError, match=rf"min_gap_m = 0.02: the cart rests on gaps down to {rest * 1e3:.4g} mm") \
            as info:
        optimize(min_gap_m=0.02, max_gap_m=0.03)
    assert info.value.field == "min_gap_m" and "target" not in str(info.value)
    with pytest.raises(ProblemError, match=r"max_gap_m = 0\.005: the cart rests on gaps up to") as info:
        optimize(min_gap_m=0.001, max_gap_m=0.005)
    assert info.value.field == "max_gap_m"
