"""Tests of :mod:`catapult.model.equilibrium`: the rest state before a launch and the static equilibrium.

References, each independent of the solver:

* statics of a body at rest on an inclined, banked base (frame m of paper section 4): the motor holds
  the along-track weight ``m g sin(theta_m/f)``, the levitation carries the normal weight
  ``m g cos(theta_m/f) cos(phi_m/f)`` and the lateral guidance the lateral weight
  ``m g cos(theta_m/f) sin(phi_m/f)``; the container forces come from the NumPy mirror of the law
  (:mod:`catapult.model.levitation_fit`) at the gaps and offsets of the model's outputs;
* ``x_m = cos(theta_m/f) x_f - sin(theta_m/f) z_f`` (first row of ``R_m/f``, (5.5));
* the exported ODE itself: every one of the 12 state derivatives vanishes at rest.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from catapult.model import levitation_fit as lf
from catapult.model.equilibrium import (
    EquilibriumNotFound,
    LevitationImpossible,
    held_equilibrium,
    initial_state,
    rest_equilibrium,
    static_equilibrium,
)
from catapult.model.parameters import CatapultConfig, model_vector, with_values
from catapult.runtime.functions import load
from catapult.simulate import InputRejected, simulate_launch

#: The brief's tolerance on the residual accelerations [m/s^2, rad/s^2].
TOL = 1e-12


def _inclined(inclination_deg: float, bank_deg: float, **values: float) -> CatapultConfig:
    return with_values(CatapultConfig(), {"track.base_inclination_rad": math.radians(inclination_deg),
                                          "track.base_bank_rad": math.radians(bank_deg), **values})


def _container_forces(config: CatapultConfig, gaps: np.ndarray, offsets: np.ndarray) -> tuple[float, float]:
    lev = config.levitation
    a_c = lev.reference_force_N * lf.container_force_scale(
        lev.discs_per_container, lev.disc_diameter_m, lev.disc_thickness_m, lev.reference_disc_diameter_m,
        lev.reference_disc_thickness_m, lev.field_factor)
    args = (a_c, lev.decay_length_m, lev.field_cooling_height_m)
    pairs = list(zip(gaps, offsets, strict=True))
    normal = sum(float(lf.vertical_force(h, *args, dy, lev.lateral_coefficient)) for h, dy in pairs)
    lateral = sum(float(lf.lateral_force(h, dy, *args, lev.lateral_coefficient)) for h, dy in pairs)
    return normal, lateral


@pytest.mark.parametrize(("inclination", "bank"), [(12.0, 0.0), (12.0, 8.0), (20.0, 10.0), (0.0, 0.0)])
def test_rest_state_is_at_rest_at_the_start_of_the_track(inclination: float, bank: float) -> None:
    config = _inclined(inclination, bank)
    p = model_vector(config)
    eq = rest_equilibrium(config)
    theta, phi = math.radians(inclination), math.radians(bank)
    # At the start of the track: x_m = 0 (first row of R_m/f), to rounding.
    assert math.cos(theta) * eq.state[0] - math.sin(theta) * eq.state[2] == pytest.approx(0.0, abs=1e-16)
    # At rest under the holding thrust: every derivative of the exported ODE vanishes (the issue: at 12 deg
    # the former start state dropped at 1.9 m/s^2).
    xdot = np.array(load("cart_ode")(eq.state, eq.u, p)).ravel()
    assert np.max(np.abs(xdot)) <= TOL
    assert eq.u[1] == 0.0  # the UAV's propeller is off
    # Statics, forces to 1e-9 N (the residual accelerations of 1e-12 times 6 kg, with margin for rounding).
    mass, g = config.cart.mass_kg + config.uav.mass_kg, config.environment.gravity_mps2
    out = load("cart_outputs").call({"x": eq.state, "u": eq.u, "p": p})
    gaps, offsets = np.array(out["gaps"]).ravel(), np.array(out["lateral_offsets"]).ravel()
    normal, lateral = _container_forces(config, gaps, offsets)
    assert eq.u[0] == pytest.approx(mass * g * math.sin(theta), abs=1e-9)
    assert normal == pytest.approx(mass * g * math.cos(theta) * math.cos(phi), abs=1e-9)
    assert -lateral == pytest.approx(mass * g * math.cos(theta) * math.sin(phi), abs=1e-9)
    np.testing.assert_array_equal(eq.gaps, gaps)
    assert np.all(gaps > 0.005)


@pytest.mark.slow
def test_simulation_starts_from_the_rest_state() -> None:
    config = _inclined(12.0, 0.0, **{"launch.acceleration_mps2": 12.0})
    result = simulate_launch(config)
    np.testing.assert_array_equal(result.attached.x[0], initial_state(config))


# 0-20 deg in 0.25 deg steps, with the five inclinations the issue lists as rejected by the former solver.
_INCLINATIONS = sorted({*np.round(np.arange(0.0, 20.0001, 0.25), 10), 1.0, 10.0, 10.25, 10.5, 13.0})


@pytest.mark.slow  # an equilibrium per base attitude
def test_equilibrium_is_found_for_every_inclination_and_bank() -> None:
    p_fn, ode = model_vector, load("cart_ode")
    worst = 0.0
    for inclination in _INCLINATIONS:
        for bank in (0.0, 2.5, 5.0, 7.5, 10.0):
            config = _inclined(inclination, bank)
            eq = rest_equilibrium(config)
            xdot = np.array(ode(eq.state, eq.u, p_fn(config))).ravel()
            worst = max(worst, float(np.max(np.abs(xdot))))
    assert worst <= TOL


def test_static_equilibrium_under_a_given_thrust_leaves_the_along_track_acceleration() -> None:
    # With u given (here none), the along-track acceleration is reported, not solved: on a 10 deg base
    # with no thrust it is the along-track gravity g sin(10 deg) (forward is up the slope, x_m, so -).
    config = _inclined(10.0, 0.0)
    eq = static_equilibrium(load("cart_ode"), model_vector(config), outputs=load("cart_outputs"))
    g = config.environment.gravity_mps2
    assert eq.along_track_accel == pytest.approx(-g * math.sin(math.radians(10.0)), rel=1e-12)
    assert eq.residual <= TOL
    assert np.all(eq.gaps > 0.0)


def test_held_equilibrium_of_the_cart_alone() -> None:
    # The cart alone (after release) on a 15 deg base: the motor holds m_cart g sin(15 deg).
    config = _inclined(15.0, 0.0)
    eq = held_equilibrium(load("cart_alone_ode"), model_vector(config), outputs=load("cart_alone_outputs"))
    g = config.environment.gravity_mps2
    assert eq.u[0] == pytest.approx(config.cart.mass_kg * g * math.sin(math.radians(15.0)), abs=1e-9)
    xdot = np.array(load("cart_alone_ode")(eq.state, eq.u, model_vector(config))).ravel()
    assert np.max(np.abs(xdot)) <= TOL


def test_weak_levitation_is_reported_with_the_numbers() -> None:
    # Field factor 0.2: the four containers carry 54.9 N at zero gap (A_c (1 - exp(-h_fc/(2 lam))) each)
    # against the 58.8 N weight, so a container would sit in its rail.
    config = with_values(CatapultConfig(), {"levitation.field_factor": 0.2})
    with pytest.raises(LevitationImpossible, match=r"cannot levitate.*54\.88\d* N normal.*58\.8399 N normal") as err:
        rest_equilibrium(config)
    assert err.value.field == "levitation.field_factor"
    assert isinstance(err.value, ValueError) and isinstance(err.value, EquilibriumNotFound)
    # The simulation refuses it as bad input (exit 2), naming the field.
    with pytest.raises(InputRejected, match="cannot levitate") as rejected:
        simulate_launch(config)
    assert rejected.value.field == "levitation.field_factor"


def test_bank_without_lateral_guidance_is_reported_with_the_numbers() -> None:
    # No lateral guidance (c_lat = 0) cannot hold any lateral weight on a banked base: the message quotes the
    # 0 N lateral capacity against m g sin(5.73 deg) = 5.87 N and names the bank.
    config = with_values(CatapultConfig(), {"levitation.lateral_coefficient": 0.0, "track.base_bank_rad": 0.1})
    with pytest.raises(LevitationImpossible, match=r"0 N lateral.*5\.874\d* N lateral") as err:
        rest_equilibrium(config)
    assert err.value.field == "track.base_bank_rad"


@pytest.mark.parametrize("bank", [0.0, 2.0])
def test_holding_thrust_on_a_level_base_is_zero_exactly(bank: float) -> None:
    # Along a level track no load has an along-track component at rest (statics above), so the holding thrust
    # is 0; the model's rounding (about 1e-21 N before) is below the solve's resolution and reported as 0.0,
    # the value an optimiser's "thrust starts at zero" bound fixes exactly.
    eq = rest_equilibrium(_inclined(0.0, bank))
    assert eq.u[0] == 0.0
    assert abs(eq.along_track_accel) <= TOL


@pytest.mark.parametrize("inclination", [-1.0, 0.001, 3.0])
def test_holding_thrust_on_an_incline_is_the_along_track_weight(inclination: float) -> None:
    # The resolution rule leaves a real holding thrust alone, down to the thousandth of a degree: m g sin.
    config = _inclined(inclination, 0.0)
    mass = config.cart.mass_kg + config.uav.mass_kg
    expected = mass * config.environment.gravity_mps2 * math.sin(math.radians(inclination))
    assert rest_equilibrium(config).u[0] == pytest.approx(expected, rel=1e-9)
