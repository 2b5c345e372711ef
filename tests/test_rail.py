"""The rails, uniform or rippled (catapult.model.rail): expressions over a uniform rail lose the ripple's terms.

References: the same model with the ripple's terms kept, at an amplitude of 1e-300 (so small that the terms are
zero in floating point, but not a constant zero the expressions could drop): a launch over the uniform rail
equals it to 1e-12; the exported ``cart_ode`` with the amplitudes as symbols has more instructions than with
them the constant 0; the configuration's fields decide which rail it is.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from catapult.model.equilibrium import rest_equilibrium
from catapult.model.parameters import P_NAMES, CatapultConfig, model_vector, with_values
from catapult.model.rail import RIPPLE_AMPLITUDES, is_uniform, model_parameters
from catapult.runtime.functions import load


def test_which_rail_a_configuration_has() -> None:
    assert is_uniform(CatapultConfig())
    for name in RIPPLE_AMPLITUDES:
        assert name in P_NAMES
        assert not is_uniform(with_values(CatapultConfig(), {name: 0.1}))


def test_a_uniform_rail_drops_the_ripples_terms() -> None:
    ode = load("cart_ode", compiled=False)
    x, u, p = ca.SX.sym("x", 12), ca.SX.sym("u", 2), ca.SX.sym("p", len(P_NAMES))
    full = ca.Function("full", [x, u, p], [ode(x, u, model_parameters(p, False))])
    uniform = ca.Function("uniform", [x, u, p], [ode(x, u, model_parameters(p, True))])
    assert uniform.n_instructions() < 0.8 * full.n_instructions()


def test_the_exported_uniform_variant_is_cart_ode_with_the_amplitudes_zero() -> None:
    """``cart_ode_uniform`` (compiled, as the C library ships it) against ``cart_ode`` at states along a launch:
    equal to 1e-12 with the amplitudes zero; with them non-zero it ignores them (the uniform rail's value), and
    it has fewer instructions (the ripple's terms dropped)."""
    ode, uniform = load("cart_ode"), load("cart_ode_uniform")
    assert load("cart_ode_uniform", compiled=False).n_instructions() < 0.8 * load("cart_ode", compiled=False) \
        .n_instructions()
    config = CatapultConfig()
    p = np.array(model_vector(config))
    rippled = np.array(model_vector(with_values(config, {"levitation.ripple_amplitude": 0.1,
                                                         "levitation.joint_depth": 0.2})))
    rng = np.random.default_rng(5)
    rest = rest_equilibrium(config).state
    for _ in range(5):
        x = rest + 1e-3 * rng.standard_normal(12)
        x[0], x[6] = rng.uniform(0.0, 8.0), rng.uniform(0.0, 15.0)
        u = np.array([rng.uniform(0.0, 300.0), 8.0])
        expected = np.array(ode(x, u, p)).ravel()
        np.testing.assert_allclose(np.array(uniform(x, u, p)).ravel(), expected, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(np.array(uniform(x, u, rippled)).ravel(), expected, rtol=1e-12, atol=1e-12)
        assert not np.allclose(np.array(ode(x, u, rippled)).ravel(), expected, rtol=1e-9, atol=1e-9)


@pytest.mark.slow  # two launches (with their segments' first builds)
def test_a_launch_over_the_uniform_rail_is_the_rippled_model_at_zero_amplitude() -> None:
    from catapult.simulate import simulate_launch

    uniform = simulate_launch()
    kept = simulate_launch(with_values(CatapultConfig(), {"levitation.ripple_amplitude": 1e-300}))
    for key in ("release_speed_mps", "release_time_s", "min_gap_m", "cart_stop_position_m"):
        assert uniform.summary[key] == pytest.approx(kept.summary[key], rel=1e-12, abs=1e-15)
    n = min(uniform.attached.t.size, kept.attached.t.size)
    np.testing.assert_allclose(uniform.attached.x[:n], kept.attached.x[:n], rtol=1e-9, atol=1e-12)
