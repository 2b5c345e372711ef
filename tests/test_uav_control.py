"""The UAV's control loads and pitch-attitude hold (:mod:`catapult.model.uav_control`, ``uav_pitch_hold``).

References: hand formulas of the aerodynamic derivatives (``1/2 rho V^2 S c C_m / I_y`` and friends, with the
airspeed regularisation of ``derivation.loads``), the pitch hold's law written out in NumPy, the eigenvalues
of the linearised closed loop (numpy.linalg.eigvals), and the simulated climb-out against neutral controls.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from catapult.model.parameters import CatapultConfig, model_vector, with_values
from catapult.model.uav_control import design_pitch_hold, linearised_uav
from catapult.runtime.functions import load
from catapult.simulate import simulate_launch

CONFIG = CatapultConfig()
#: Longitudinal states: z_f, theta, U, W, Q.
LONGITUDINAL = [2, 4, 6, 8, 10]


def _qbar_terms(config: CatapultConfig) -> tuple[float, float, float]:
    uav, v = config.uav, config.launch.release_speed_mps
    qbar = 0.5 * config.environment.air_density_kgpm3 * v * v
    va = math.sqrt(v * v + uav.airspeed_regularisation_mps**2)
    return qbar, v, va


def test_linearised_pitch_derivatives_match_the_hand_formulas() -> None:
    # Level flight at V: Qdot = M / I_y (no roll or yaw rate), M = qbar S c C_m with
    # C_m = cm0 + cm_a alpha + cm_q q c / (2 V_a) + cm_de delta_e, alpha = atan2(w, sqrt(u^2 + eps^2)).
    uav = CONFIG.uav
    qbar, v, va = _qbar_terms(CONFIG)
    scale = qbar * uav.wing_area_m2 * uav.mean_chord_m / uav.inertia_yy_kgm2
    design = design_pitch_hold(CONFIG)
    assert design.m_delta == pytest.approx(scale * uav.cm_delta_e_per_rad, rel=1e-12)
    assert design.m_q == pytest.approx(scale * uav.cm_q_per_rad * uav.mean_chord_m / (2 * va), rel=1e-12)
    assert design.m_alpha == pytest.approx(v * scale * uav.cm_alpha_per_rad / va, rel=1e-12)


def test_elevator_loads_in_uav_ode() -> None:
    # Q_delta^B at level flight: the elevator adds qbar S c cm_de delta_e / I_y to Qdot and its lift
    # qbar S cl_de delta_e (up, -z_c) to Wdot; its induced drag k ((C_L0 + cl_de d)^2 - C_L0^2) to Udot.
    uav = CONFIG.uav
    qbar, v, _ = _qbar_terms(CONFIG)
    p, ode = model_vector(CONFIG), load("uav_ode")
    x = np.zeros(12)
    x[2], x[6] = -10.0, v
    delta = 0.1
    base = np.array(ode(x, [0.0, 0.0], p)).ravel()
    moved = np.array(ode(x, [0.0, delta], p)).ravel()
    area = qbar * uav.wing_area_m2
    assert moved[10] - base[10] == pytest.approx(area * uav.mean_chord_m * uav.cm_delta_e_per_rad * delta
                                                 / uav.inertia_yy_kgm2, rel=1e-12)
    assert moved[8] - base[8] == pytest.approx(-area * uav.cl_delta_e_per_rad * delta / uav.mass_kg, rel=1e-12)
    drag = uav.induced_drag_factor * ((uav.cl0 + uav.cl_delta_e_per_rad * delta) ** 2 - uav.cl0**2)
    assert moved[6] - base[6] == pytest.approx(-area * drag / uav.mass_kg, rel=1e-12)


def test_pitch_hold_is_the_documented_law() -> None:
    # delta_e = d_max tanh((kp (theta + theta_mf - theta_ref) + kq q) / d_max), written out here.
    rng = np.random.default_rng(11)
    hold = load("uav_pitch_hold")
    for _ in range(20):
        config = with_values(CONFIG, {"track.base_inclination_rad": float(rng.uniform(0, 0.3)),
                                      "uav.pitch_hold_kp": float(rng.uniform(0, 3)),
                                      "uav.pitch_hold_kq_s": float(rng.uniform(0, 0.3))})
        x = rng.uniform(-0.5, 0.5, 12)
        u = config.uav
        error = x[4] + config.track.base_inclination_rad - u.pitch_hold_attitude_rad
        expected = u.max_elevator_rad * math.tanh((u.pitch_hold_kp * error + u.pitch_hold_kq_s * x[10])
                                                  / u.max_elevator_rad)
        assert float(hold(x, model_vector(config))) == pytest.approx(expected, rel=1e-14, abs=1e-16)
    # Zero gains: neutral controls.
    neutral = with_values(CONFIG, {"uav.pitch_hold_kp": 0.0, "uav.pitch_hold_kq_s": 0.0})
    assert float(hold(rng.uniform(-1, 1, 12), model_vector(neutral))) == 0.0


def test_default_gains_are_the_design() -> None:
    # uav.pitch_hold_kp and _kq_s: "designed: catapult.model.uav_control.design_pitch_hold ... attitude loop at 1.5x
    # the short-period frequency, damping 0.7"; the defaults are the design rounded to 2 significant digits.
    design = design_pitch_hold(CONFIG, frequency_ratio=1.5, zeta=0.7)
    assert float(f"{design.kp:.2g}") == CONFIG.uav.pitch_hold_kp
    assert float(f"{design.kq_s:.2g}") == CONFIG.uav.pitch_hold_kq_s
    # The reduced loop of the design has exactly the placed frequency and damping.
    a = design.m_alpha + design.m_delta * design.kp
    b = design.m_q + design.m_delta * design.kq_s
    assert math.sqrt(-a) == pytest.approx(design.omega_radps, rel=1e-12)
    assert -b / (2 * math.sqrt(-a)) == pytest.approx(0.7, rel=1e-12)


def test_closed_loop_is_stable_and_damped() -> None:
    # Eigenvalues of the linearised longitudinal dynamics (z, theta, U, W, Q) with the exported pitch hold's
    # Jacobian in the loop. Open loop: a lightly damped phugoid (|lambda| ~ 0.64 rad/s, zeta ~ 0.08).
    # Closed loop: every mode stable but the neutral altitude (lambda = 0); the attitude pair within 0.05 of
    # the designed damping and 20 % of the designed frequency (the design's alpha ~ theta neglects the lift's
    # Z_alpha; measured 16.5 rad/s, 0.73); no slow oscillation left (the phugoid is suppressed).
    def modes(a: np.ndarray) -> np.ndarray:
        return np.linalg.eigvals(a[np.ix_(LONGITUDINAL, LONGITUDINAL)])

    open_loop = modes(linearised_uav(CONFIG)[0])
    phugoid = [e for e in open_loop if 1e-6 < abs(e) < 2.0 and abs(e.imag) > 1e-6]
    assert phugoid and all(-e.real / abs(e) < 0.1 for e in phugoid)
    closed = modes(linearised_uav(CONFIG, closed_loop=True)[0])
    neutral = [e for e in closed if abs(e) < 1e-9]
    assert len(neutral) == 1
    assert all(e.real < -0.1 for e in closed if abs(e) >= 1e-9)
    design = design_pitch_hold(CONFIG)
    pair = [e for e in closed if e.imag > 1e-6]
    assert len(pair) == 1
    assert -pair[0].real / abs(pair[0]) == pytest.approx(0.7, abs=0.05)
    assert abs(pair[0]) == pytest.approx(design.omega_radps, rel=0.2)


def test_design_rejects_a_statically_unstable_uav() -> None:
    with pytest.raises(ValueError, match=r"statically unstable \(uav\.cm_alpha_per_rad = 0\.5\)"):
        design_pitch_hold(with_values(CONFIG, {"uav.cm_alpha_per_rad": 0.5}))
    with pytest.raises(ValueError, match=r"frequency_ratio = 0\.5"):
        design_pitch_hold(CONFIG, frequency_ratio=0.5)


def test_the_uav_climbs_away_under_the_pitch_hold() -> None:
    # The issue: with neutral controls the default UAV pitches up about 13 deg in 2 s. With the pitch hold it
    # settles near the 8.6 deg attitude (the PD loop's offset: kp e balances cm0, ~1.3 deg) and climbs.
    held = simulate_launch(CONFIG)
    neutral = simulate_launch(with_values(CONFIG, {"uav.pitch_hold_kp": 0.0, "uav.pitch_hold_kq_s": 0.0}))
    ref = math.degrees(CONFIG.uav.pitch_hold_attitude_rad)
    assert math.degrees(neutral.uav.x[-1, 4]) > 12.0
    assert abs(math.degrees(held.uav.x[-1, 4]) - ref) < 2.0
    assert held.summary["uav_height_gain_1s_m"] > 1.0 > neutral.summary["uav_height_gain_1s_m"]
    assert held.summary["uav_outcome"] == "flying" and held.exit_code == 0
    climb = held.uav["climb_rate_mps"]
    assert climb[-1] > 1.0  # still climbing after 2 s
    assert np.max(np.abs(held.uav["elevator_rad"])) <= CONFIG.uav.max_elevator_rad
