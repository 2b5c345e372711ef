"""Tests of :mod:`catapult.model.modes`: the linearised pair's modes at rest.

References: eigenvalues of a central-difference Jacobian of ``cart_ode`` (NumPy, independent of the exported
``cart_ode_jac_x``); the frequencies the issue states for heave and pitch; and, over a rippled rail, the
surge mode of a mass ``m`` on the spring ``k_x = d^2 U / dx_m^2`` of the potential written out by hand.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import ripple_reference

from catapult.model import levitation_fit
from catapult.model.equilibrium import rest_equilibrium
from catapult.model.modes import levitation_modes, mode
from catapult.model.parameters import CatapultConfig, model_vector, with_values
from catapult.runtime.functions import load


def _finite_difference_frequencies(config: CatapultConfig) -> np.ndarray:
    """Damped frequencies [Hz] of the eigenvalues of a central-difference Jacobian of cart_ode at rest."""
    rest = rest_equilibrium(config)
    p = model_vector(config)
    ode = load("cart_ode")
    step = 1e-7
    columns = []
    for k in range(12):
        dx = np.zeros(12)
        dx[k] = step
        plus = np.array(ode(rest.state + dx, rest.u, p)).ravel()
        minus = np.array(ode(rest.state - dx, rest.u, p)).ravel()
        columns.append((plus - minus) / (2 * step))
    values = np.linalg.eigvals(np.column_stack(columns))
    return np.sort(values.imag[values.imag > 1e-6]) / (2 * math.pi)


def test_modes_are_the_eigenvalues_of_the_linearisation() -> None:
    # Reference: the central-difference Jacobian (truncation ~ step^2 f''' ~ 1e-10 relative, rounding
    # ~ eps / step ~ 1e-9): the same five damped frequencies to 1e-6 relative.
    modes = levitation_modes()
    expected = _finite_difference_frequencies(CatapultConfig())
    np.testing.assert_allclose([m.frequency_hz for m in modes], expected, rtol=1e-6)
    assert [m.name for m in modes] == ["roll", "yaw", "roll", "heave", "pitch"]
    for m in modes:
        assert m.natural_frequency_hz * math.sqrt(1 - m.damping_ratio**2) == pytest.approx(m.frequency_hz, rel=1e-12)
        assert 0.0 < m.damping_ratio < 1.0 and max(m.shares.values()) == 1.0


def test_heave_and_pitch_are_where_the_issue_says() -> None:
    # The issue (the rails' non-uniform field) places the heave mode at 5.4 Hz and the pitch mode at 7.1 Hz:
    # undamped frequencies of the default pair, each within 1 %. The dampers (about 10 % of critical) lower
    # the damped frequencies by about 1 % more.
    heave, pitch = mode("heave"), mode("pitch")
    assert heave.natural_frequency_hz == pytest.approx(5.4, rel=0.01)
    assert pitch.natural_frequency_hz == pytest.approx(7.1, rel=0.01)
    assert heave.shares["z_f"] == 1.0 and pitch.shares["theta"] == 1.0
    assert 0.09 < heave.damping_ratio < 0.14 and 0.09 < pitch.damping_ratio < 0.14


def test_a_missing_mode_is_named() -> None:
    # Over a uniform rail nothing holds the cart along the rails (the motor's thrust is fixed): no surge mode.
    with pytest.raises(KeyError, match="no oscillatory 'surge' mode; found roll, yaw, roll, heave, pitch"):
        mode("surge")


def test_ripple_holds_the_cart_in_a_well_along_the_rails() -> None:
    # Over a rippled rail the containers at rest sit over block boundaries (x_m = +-0.25 m = 5 pitches), where
    # the diamagnetic image's weaker field is a well: a surge mode appears at sqrt(k_x / m) / (2 pi), with
    # k_x the curvature of the four containers' potential along x_m (written out by hand, second central
    # difference, step 1e-6 m) and m the pair's mass. 5 %: the along-rail forces act 3 cm below the centre
    # of mass, so the mode carries some pitch (0.8 rad per metre of surge) and sits 2.4 % lower.
    config = with_values(CatapultConfig(), {"levitation.ripple_amplitude": 0.2})
    lev, cart = config.levitation, config.cart
    rest = rest_equilibrium(config)
    gap = float(np.mean(rest.gaps))
    a_c = lev.reference_force_N * levitation_fit.container_force_scale(
        lev.discs_per_container, lev.disc_diameter_m, lev.disc_thickness_m, lev.reference_disc_diameter_m,
        lev.reference_disc_thickness_m, lev.field_factor)
    diamagnetic = a_c * lev.decay_length_m * math.exp(-gap / lev.decay_length_m)
    frozen = float(levitation_fit.potential(gap, 0.0, a_c, lev.decay_length_m, lev.field_cooling_height_m,
                                            lev.lateral_coefficient)) - diamagnetic

    def energy(shift: float) -> float:
        return sum(ripple_reference.rippled_potential(ripple_reference.config_ripple(sx * cart.container_x_m + shift,
                                                                                     gap, lev), diamagnetic, frozen)
                   for sx in (1, 1, -1, -1))

    s = 1e-6
    k_x = (energy(s) - 2 * energy(0.0) + energy(-s)) / s**2
    mass = cart.mass_kg + config.uav.mass_kg
    surge = mode("surge", config)
    assert k_x > 0
    assert surge.natural_frequency_hz == pytest.approx(math.sqrt(k_x / mass) / (2 * math.pi), rel=0.05)
    assert surge.shares["x_f"] == 1.0
