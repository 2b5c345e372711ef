"""The NLP over a uniform rail is built without the ripple's terms (catapult.optimal_control.phases).

References: the phase Functions with the ripple's amplitudes as symbols, evaluated with those amplitudes zero,
give the same values as the uniform rail's (the same model, the terms multiplied by zero: equal to 1e-12), while
the uniform rail's have fewer instructions; a problem over a rippled rail gets the NLP with the terms, and an NLP
built for one rail refuses a problem over the other (naming the field).
"""

from __future__ import annotations

import numpy as np
import pytest

from catapult.model.parameters import CatapultConfig, with_values
from catapult.optimal_control import LaunchProblem, MultipleShooting
from catapult.optimal_control.nlp import LaunchNLP
from catapult.optimal_control.phases import powered_phase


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
