"""The NLP over a uniform rail is built without the ripple's terms (catapult.optimal_control.phases).

References: the phase Functions with the ripple's amplitudes as symbols, evaluated with those amplitudes zero,
give the same values as the uniform rail's (the same model, the terms multiplied by zero: equal to 1e-12), while
the uniform rail's have fewer instructions; a problem over a rippled rail gets the NLP with the terms, and an NLP
built for one rail refuses a problem over the other (naming the field).

The gap margin over a rippled rail (the study rail of the README: ``ripple_amplitude = 0.1``, ``joint_depth =
0.2``): the optimum planned over it with ``min_gap_m`` and :meth:`~.optimizer.LaunchOptimizer.solve_verified`,
re-simulated over the same rail, keeps every gap of both phases at or above the bound within
:data:`~.result.VERIFIED_TOLERANCE`, read from the simulation's own gap channels (not the phase's expressions);
the uniform rail's optimum flown over the rippled rail dips below the same bound.
"""

from __future__ import annotations

import numpy as np
import pytest

from catapult.model.parameters import CatapultConfig, with_values
from catapult.optimal_control import LaunchOptimizer, LaunchProblem, MultipleShooting, TranscriptionChoice, optimize
from catapult.optimal_control.nlp import LaunchNLP
from catapult.optimal_control.optimizer import TIGHTENING_MARGIN
from catapult.optimal_control.phases import powered_phase
from catapult.optimal_control.result import VERIFIED_TOLERANCE
from catapult.simulate import simulate_launch

#: The README's study rail: a 5 % surface-field ripple at the magnet pitch and a 20 % B^2 dip at the joints.
STUDY_RAIL = {"levitation.ripple_amplitude": 0.1, "levitation.joint_depth": 0.2}
#: The gap bound of the margin tests [m]: above the uniform rail's plan flown over the rippled rail (6.61 mm)
#: and below what the uniform rail's optimum keeps (6.88 mm, where the bound is inactive).
MIN_GAP_M = 0.0067
#: Mesh of the margin tests: 20 ms intervals, fine enough to see the joints (at N = 20 a pair of containers
#: crosses a joint between two collocation points).
N_RIPPLE = 50
_CONTAINERS = ("front_left", "front_right", "rear_left", "rear_right")


def _smallest_gap(result) -> float:
    """The smallest gap of a launch [m], from the simulation's own channels (attached and cart alone)."""
    series = [s for s in (result.attached, result.cart) if s is not None]
    return float(min(np.min(s[f"gap_{c}_m"]) for s in series for c in _CONTAINERS))


def test_the_uniform_rails_phase_is_the_rippled_one_at_zero_amplitude() -> None:
    uniform, rippled = powered_phase(uniform_rail=True), powered_phase(uniform_rail=False)
    assert uniform.rhs.n_instructions() < 0.9 * rippled.rhs.n_instructions()
    problem = LaunchProblem()
    assert problem.uniform_rail
    rng = np.random.default_rng(3)
    z = np.array([0.4, 0.0, -0.01, 0.001, 0.002, 0.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 80.0])
    z = z + 1e-4 * rng.standard_normal(z.size)
    p = problem.parameters()
    np.testing.assert_allclose(np.array(uniform.rhs(z, 1.0e3, p)), np.array(rippled.rhs(z, 1.0e3, p)),
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.array(uniform.path(z, [1.1, 14.0], p)), np.array(rippled.path(z, [1.1, 14.0], p)),
                               rtol=1e-12, atol=1e-12)


@pytest.mark.slow  # builds an NLP (about 1 s)
def test_an_nlp_refuses_a_problem_over_the_other_rail() -> None:
    rippled = LaunchProblem(with_values(CatapultConfig(), {"levitation.ripple_amplitude": 0.1}))
    assert not rippled.uniform_rail
    nlp = LaunchNLP(LaunchProblem(braking=False), MultipleShooting(N=20))
    with pytest.raises(ValueError, match="uniform_rail = False: this NLP was built for a uniform rail"):
        nlp.check_compatible(rippled.replace(braking=False))


@pytest.mark.slow  # one optimisation, one launch
def test_the_uniform_rails_plan_over_the_rippled_rail_dips_below_the_gap_bound() -> None:
    """Why plan with the ripple: the uniform rail's optimum keeps the bound with room to spare on its own rail,
    but over the rippled rail its gaps dip below it (measured 6.61 mm against the bound's 6.7)."""
    flat = optimize(CatapultConfig(), target_speed=15.0, N=N_RIPPLE, transcription="radau", min_gap_m=MIN_GAP_M)
    assert flat.success and flat.min_gap_m > MIN_GAP_M * 1.02  # inactive on the uniform rail (6.88 mm)
    over = simulate_launch(with_values(flat.verification_config(), STUDY_RAIL), flat.profile_table())
    assert _smallest_gap(over) < MIN_GAP_M * (1 - 10 * VERIFIED_TOLERANCE)


@pytest.mark.slow  # two optimisations over the rippled rail and their launches (minutes)
def test_the_optimum_over_the_rippled_rail_keeps_its_gap_margin() -> None:
    """Planned over the rippled rail with ``min_gap_m``, re-simulated over it: the gaps keep the bound, after at most
    one tightening of the bound by the simulated excess (``solve_verified``'s gap round, done here alone: its
    other rounds would double N for the peak acceleration, which the ripple's along-rail pulses of a few ms
    lift above the plan's on any mesh coarser than them, README)."""
    config = with_values(CatapultConfig(), STUDY_RAIL)
    problem = LaunchProblem(config, target_speed_mps=15.0, min_gap_m=MIN_GAP_M)
    assert not problem.uniform_rail
    optimizer = LaunchOptimizer(problem, TranscriptionChoice.RADAU.make(N_RIPPLE))
    plan = optimizer.solve()
    check = plan.verify()
    assert check.result.config.levitation.joint_depth == 0.2  # re-simulated over the rippled rail
    excess = MIN_GAP_M - _smallest_gap(check.result)
    if excess > 0:  # between the collocation points the joints take the gap below the bound: tighten once
        tightened = problem.replace(min_gap_m=MIN_GAP_M + (1 + TIGHTENING_MARGIN) * excess)
        plan = optimizer.solve(tightened, warm_start=plan)
        check = plan.verify(against=problem)
    assert plan.success, plan.status
    assert _smallest_gap(check.result) >= MIN_GAP_M * (1 - VERIFIED_TOLERANCE)
    gaps = [c for c in check.checks if c.name == "gap" and c.side.value == "lower"]
    assert gaps and all(c.relative <= VERIFIED_TOLERANCE for c in gaps)  # verify() says so too
