"""The UAV's control loads and pitch-attitude hold (:mod:`catapult.model.uav_control`, ``uav_pitch_hold``).

References: hand formulas of the aerodynamic derivatives (``1/2 rho V^2 S c C_m / I_y`` and friends, with the
airspeed regularisation of ``derivation.loads``), the pitch hold's law written out in NumPy, the eigenvalues
of the linearised closed loop (numpy.linalg.eigvals), and the simulated climb-out against neutral controls.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from catapult.contract.model import STATE
from catapult.contract.schema import param
from catapult.model import uav_control
from catapult.model.parameters import CatapultConfig, model_vector, with_values
from catapult.model.uav_control import design_pitch_hold, linearised_uav
from catapult.runtime.functions import load
from catapult.simulate import SimulationOptions, simulate_launch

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
    # comes within 2 deg of the 8.6 deg attitude and climbs (at 2 s it is 1.3 deg above, still accelerating and
    # on its way to the PD loop's steady +2.3 deg offset: test_steady_climb_offset_of_the_pitch_hold).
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


def _steady_climb(config: CatapultConfig) -> tuple[np.ndarray, np.ndarray]:
    """The closed loop's steady climb, algebraically: the state with ``U' = W' = Q' = 0`` at ``Q = 0``, wings
    level, the elevator from the exported pitch hold and the launch thrust (Newton's method, CasADi's
    rootfinder on ``uav_ode``; position and height do not enter the right-hand side), and the eigenvalues
    [1/s] of the longitudinal closed loop linearised there (its neutral altitude mode left out)."""
    p, thrust = model_vector(config), config.launch.uav_thrust_N
    ode, hold = load("uav_ode", compiled=False), load("uav_pitch_hold", compiled=False)
    z = ca.SX.sym("z", 3)  # theta, U, W
    x = ca.SX(STATE.pack({**dict.fromkeys(STATE.names, 0.0), "z_f": -100.0}))
    for k, name in enumerate(("theta", "U", "W")):
        x[STATE.index(name)] = z[k]
    xdot = ode(x, ca.vertcat(thrust, hold(x, p)), p)
    rates = ca.vertcat(*(xdot[STATE.index(n)] for n in ("U", "W", "Q")))
    root = ca.rootfinder("steady_climb", "newton", ca.Function("rates", [z], [rates]), {"abstol": 1e-13})
    solution = np.array(root([config.uav.pitch_hold_attitude_rad, config.launch.release_speed_mps, 0.0])).ravel()
    state = np.array(ca.Function("x", [z], [x])(solution)).ravel()
    xs = ca.SX.sym("xs", 12)
    closed = ca.Function("a", [xs], [ca.jacobian(ode(xs, ca.vertcat(thrust, hold(xs, p)), p), xs)])
    longitudinal = np.array(closed(state))[np.ix_(LONGITUDINAL, LONGITUDINAL)]
    eig = np.linalg.eigvals(longitudinal)
    return state, eig[np.abs(eig) > 1e-9]


def test_steady_climb_offset_of_the_pitch_hold() -> None:
    # The PD hold's steady offset, three ways: (1) the algebraic equilibrium of uav_ode with the hold in the
    # loop (_steady_climb, Newton); (2) the hand trim of that equilibrium: Q = 0 makes C_m = cm0 + cm_a alpha
    # + cm_de delta_e = 0, and the hold gives delta_e = d_max tanh(kp e / d_max); (3) the limit of a 60 s
    # simulated flight after the default release. Tolerances of (3): the slowest closed-loop mode decays at
    # lam ~ 0.22 1/s (computed here), so of the ~7 m/s speed deficit at release ~7 exp(-60 lam) ~ 1e-5 m/s is
    # left at the end; 1e-3 m/s and 1e-5 rad (elevator and pitch; measured 3e-8 rad) leave room for it.
    uav = CONFIG.uav
    state, eig = _steady_climb(CONFIG)
    lam = float(np.min(-eig.real))
    # The docstring: no oscillation left but the attitude pair (all other modes real, and slower).
    pair = eig[np.abs(eig.imag) > 1e-9]
    assert pair.size == 2 and np.all(-pair.real > 10 * lam) and np.all(eig.real < 0.0)
    theta, u, w = (state[STATE.index(n)] for n in ("theta", "U", "W"))
    speed = math.hypot(u, w)
    elevator = float(load("uav_pitch_hold")(state, model_vector(CONFIG)))
    offset = theta + CONFIG.track.base_inclination_rad - uav.pitch_hold_attitude_rad
    alpha = math.atan2(w, math.sqrt(u * u + uav.airspeed_regularisation_mps**2))
    assert elevator == pytest.approx(-(uav.cm0 + uav.cm_alpha_per_rad * alpha) / uav.cm_delta_e_per_rad, abs=1e-12)
    assert offset == pytest.approx(uav.max_elevator_rad * math.atanh(elevator / uav.max_elevator_rad)
                                   / uav.pitch_hold_kp, abs=1e-12)
    climb = speed * math.sin(theta - math.atan2(w, u))  # the flight-path angle to the horizon, level base
    assert lam > 0.2
    flight = simulate_launch(CONFIG, options=SimulationOptions(uav_flight_time_s=60.0, output_step_s=0.05))
    end = flight.uav.sample(-1)
    assert flight.summary["uav_outcome"] == "flying"
    assert end["speed_mps"] == pytest.approx(speed, abs=1e-3)
    assert flight.uav.x[-1, STATE.index("theta")] == pytest.approx(theta, abs=1e-5)
    assert end["elevator_rad"] == pytest.approx(elevator, abs=1e-5)
    assert end["climb_rate_mps"] == pytest.approx(climb, abs=1e-3)
    # The module docstring's figures (and that the UAV accelerates from the release to them).
    assert speed > flight.summary["release_speed_mps"] + 5.0
    doc = uav_control.__doc__
    figures = {"22.4 m/s": f"{speed:.1f} m/s", "4.6 m/s up": f"{climb:.1f} m/s up",
               "-0.96 deg": f"{math.degrees(alpha):.2f} deg", "+1.72 deg": f"{math.degrees(elevator):+.2f} deg",
               "10.90 deg": f"{math.degrees(theta):.2f} deg", "+2.30 deg": f"{math.degrees(offset):+.2f} deg",
               "exp(-0.22 t)": f"exp(-{lam:.2f} t)"}
    for quoted, computed in figures.items():
        assert quoted in doc and quoted == computed
    # uav.pitch_hold_attitude_rad's source: "8.6 deg nose up. Under the launch thrust the UAV accelerates from
    # the release and settles in a steady climb at 22.4 m/s, rising 4.6 m/s; the proportional-derivative hold
    # then flies 10.9 deg, 2.3 deg above this attitude: its +1.7 deg elevator, nose down, trims C_m0 at the
    # -1.0 deg angle of attack".
    source = param("uav.pitch_hold_attitude_rad").source
    for quoted in (f"{math.degrees(uav.pitch_hold_attitude_rad):.1f} deg nose up", f"{speed:.1f} m/s",
                   f"rising {climb:.1f} m/s", f"flies {math.degrees(theta):.1f} deg",
                   f"{math.degrees(offset):.1f} deg above", f"{math.degrees(elevator):+.1f} deg elevator",
                   f"{math.degrees(alpha):.1f} deg angle of attack"):
        assert quoted in source, quoted
    assert elevator > 0.0 and uav.cm0 > 0.0  # nose down (cm_de < 0), against the nose-up C_m0
