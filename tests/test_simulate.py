"""Tests of :mod:`catapult.simulate`: the launch against analytic results, energy, the levitation law,
the linearisation, and across integrators.

Each reference is independent of the code under test and cites its source and tolerance:

* kinematics of constant acceleration (``v^2 = 2 a s``, ``t = sqrt(2 s / a)``, ``t = v / a``);
* the work-energy theorem with the paper's rotation (5.5) and mass properties written out here;
* ``scipy.optimize.brentq`` on the numeric levitation law of :mod:`catapult.model.levitation_fit`;
* the eigenvalues of ``cart_ode_jac_x`` (the exported Jacobian) for the small-oscillation frequencies;
* the same launch through every integrator.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
import ripple_reference
from scipy.optimize import brentq

from catapult.model import levitation_fit
from catapult.model.parameters import CatapultConfig, model_vector, with_values
from catapult.model.profiles import ProfileTable
from catapult.runtime.functions import load
from catapult.simulate import (
    SUMMARY_KEYS,
    ConstantAcceleration,
    EventKind,
    InputRejected,
    IntegratorKind,
    SimulationOptions,
    initial_state,
    simulate_launch,
)
from catapult.simulate.thrust import piecewise_linear

#: Aerodynamics off: no cart drag, a negligible wing (the range requires an area > 0), no propeller.
NO_AIR = {"cart.drag_area_m2": 0.0, "uav.wing_area_m2": 1e-12}
#: Short runs after release where a test looks at the attached phase only.
SHORT_AFTER = {"uav_flight_time_s": 0.01, "max_cart_time_s": 0.01}


@pytest.fixture(scope="module")
def default_launch():
    return simulate_launch()


def test_default_launch_summary_has_the_keys(default_launch) -> None:
    summary = default_launch.summary
    required = {"release_time_s", "release_speed_mps", "release_position_m", "peak_accel_g", "min_gap_m",
                "pitch_at_release_rad", "uav_height_gain_1s_m", "cart_stop_position_m", "contact"}
    assert required <= set(summary) and tuple(summary) == SUMMARY_KEYS
    assert summary["integrator"] == "cvodes"
    # The paper's launch (section 8): constant acceleration a from rest over the powered length L, so the
    # default launch (levitating, no rail contact by design of the defaults) must release at x = L after
    # t = sqrt(2 L / a) (kinematics; 1e-6 relative covers the drag the motor compensates and event location
    # at 1e-9 s), and its peak is the command itself (to rounding, 1e-12).
    config = CatapultConfig()
    a, length = config.launch.acceleration_mps2, config.track.powered_length_m
    assert summary["contact"] is None and summary["released"]
    assert summary["min_gap_m"] > 0.0
    assert summary["peak_accel_g"] == pytest.approx(a / config.environment.gravity_mps2, rel=1e-12)
    assert summary["release_position_m"] == pytest.approx(length, abs=1e-6)
    assert summary["release_time_s"] == pytest.approx(math.sqrt(2.0 * length / a), rel=1e-6)
    assert summary["release_speed_mps"] == pytest.approx(math.sqrt(2.0 * a * length), rel=1e-6)


def test_default_launch_series_are_consistent(default_launch) -> None:
    result = default_launch
    assert result.attached.t[0] == 0.0 and np.all(np.diff(result.attached.t) >= 0.0)
    assert result.attached.x.shape == (len(result.attached.t), 12)
    # The output grid is 1 ms (the default), apart from the last sample (the event).
    steps = np.diff(result.attached.t[:-1])
    np.testing.assert_allclose(steps, 1e-3, rtol=1e-9)
    # The default launch releases (asserted above), so both free-flight phases exist.
    assert result.cart is not None and result.uav is not None
    release = result.release
    assert result.cart.t[0] == result.uav.t[0] == release.time_s
    # The cart alone starts where the pair ended: the same pole, the same state.
    np.testing.assert_array_equal(result.cart.x[0], result.attached.x[-1])
    # The UAV starts where its centre of mass was while attached, with the same velocity in f.
    at_release = result.attached.sample(-1)
    uav = result.uav.sample(0)
    assert uav["height_m"] == pytest.approx(at_release["uav_height_m"], abs=1e-12)
    assert uav["speed_mps"] == pytest.approx(at_release["uav_speed_mps"], rel=1e-12)


# -- analytic references -------------------------------------------------------------------------------------


def test_release_speed_squared_is_2_a_L_without_drag() -> None:
    # Reference: constant acceleration a from rest over s = L - x0 gives v^2 = 2 a s exactly; the motor holds
    # a exactly (F = (a - a0) / b). Tolerance 1e-8 relative (brief), at the default rtol 1e-8.
    config = with_values(CatapultConfig(), NO_AIR)
    result = simulate_launch(config, options=SimulationOptions(**SHORT_AFTER))
    a, length = config.launch.acceleration_mps2, config.track.powered_length_m
    x0 = result.attached["x_track_m"][0]
    release = result.release
    assert release is not None
    assert release.speed_mps**2 == pytest.approx(2 * a * (length - x0), rel=1e-8)


def test_release_time_at_end_of_powered_section_is_analytic() -> None:
    # Reference: t = sqrt(2 (L - x0) / a) for constant acceleration from rest. Tolerance 1e-9 s (brief); the
    # event bracket is <= 1e-9 s and rtol 1e-10 keeps the integration error well below it.
    config = with_values(CatapultConfig(), NO_AIR)
    options = SimulationOptions(rtol=1e-10, atol=1e-12, **SHORT_AFTER)
    result = simulate_launch(config, options=options)
    a, length = config.launch.acceleration_mps2, config.track.powered_length_m
    x0 = result.attached["x_track_m"][0]
    release = result.release
    assert release.bracket_s <= 1e-9
    assert abs(release.time_s - math.sqrt(2 * (length - x0) / a)) <= 1e-9


@pytest.mark.slow  # launches to several release speeds
def test_release_on_speed_is_analytic() -> None:
    # Reference: v = a t, so the release speed v_r is reached at t = v_r / a. Tolerances: 1e-9 s on the
    # time (event bracket plus integration error at rtol 1e-10) and 1e-8 relative on the speed.
    config = with_values(CatapultConfig(), {**NO_AIR, "launch.release": "speed", "launch.release_speed_mps": 9.0})
    result = simulate_launch(config, options=SimulationOptions(rtol=1e-10, atol=1e-12, **SHORT_AFTER))
    release = result.release
    assert abs(release.time_s - 9.0 / config.launch.acceleration_mps2) <= 1e-9
    assert release.speed_mps == pytest.approx(9.0, rel=1e-8)
    assert release.position_m < config.track.powered_length_m


def test_acceleration_table_reproduces_the_constant_profile() -> None:
    # Reference: the constant-acceleration launch itself; a position table holding the same value must give
    # the same release to the event tolerance (1e-9 s) and the same speed to 1e-9 relative.
    config = CatapultConfig()
    a = config.launch.acceleration_mps2
    table = ProfileTable("position_m", "acceleration_mps2", [0.0, 4.0, 20.0], [a, a, a])
    options = SimulationOptions(**SHORT_AFTER)
    constant = simulate_launch(config, options=options).release
    tabled = simulate_launch(config, table, options=options).release
    assert abs(tabled.time_s - constant.time_s) <= 1e-9
    assert tabled.speed_mps == pytest.approx(constant.speed_mps, rel=1e-9)


def test_piecewise_linear_matches_the_profile_table() -> None:
    # Reference: ProfileTable.__call__ (numpy.interp), linear between knots and constant beyond them.
    import casadi as ca

    table = ProfileTable("time_s", "thrust_N", [0.0, 0.1, 0.35, 0.4, 1.0], [0.0, 120.0, 80.0, 80.0, -20.0])
    s = ca.SX.sym("s")
    fun = ca.Function("f", [s], [piecewise_linear(tuple(table.knots), tuple(table.values), s)])
    points = np.linspace(-0.5, 1.5, 401)
    values = np.array([float(fun(v)) for v in points])
    np.testing.assert_allclose(values, table(points), rtol=0, atol=1e-12)


# -- energy --------------------------------------------------------------------------------------------------


def _rotation(phi: float, theta: float, psi: float) -> np.ndarray:
    """R of (5.5) (paper section 5): v_body = R v_reference."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array([
        [ct * cp, ct * sp, -st],
        [sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct],
        [cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct],
    ])


def _energy(config: CatapultConfig, x: np.ndarray) -> dict[str, float]:
    """Kinetic, gravitational and levitation energy of cart + UAV, and the motor point's x_m, by hand."""
    cart, uav, lev, track = config.cart, config.uav, config.levitation, config.track
    g = config.environment.gravity_mps2
    r_mf = _rotation(track.base_bank_rad, track.base_inclination_rad, 0.0)
    r_sm = _rotation(*x[3:6])
    r_sf = r_sm @ r_mf
    v, w = x[6:9], x[9:12]
    # Cart: pole at its centre of mass. UAV: centre of mass at r_u in s, central inertia in its axes c
    # (pitched by the mount angle about y_s).
    i_cart = np.diag([cart.inertia_xx_kgm2, cart.inertia_yy_kgm2, cart.inertia_zz_kgm2])
    r_u = np.array([uav.cg_x_m, uav.cg_y_m, uav.cg_z_m])
    i_uav = np.array([[uav.inertia_xx_kgm2, 0, -uav.inertia_xz_kgm2], [0, uav.inertia_yy_kgm2, 0],
                      [-uav.inertia_xz_kgm2, 0, uav.inertia_zz_kgm2]])
    r_cs = _rotation(0.0, uav.mount_pitch_rad, 0.0)
    w_c = r_cs @ w
    v_u = v + np.cross(w, r_u)
    kinetic = (0.5 * cart.mass_kg * v @ v + 0.5 * w @ i_cart @ w
               + 0.5 * uav.mass_kg * v_u @ v_u + 0.5 * w_c @ i_uav @ w_c)
    z_cart = x[2]
    z_uav = x[2] + (r_sf.T @ r_u)[2]
    gravity = -g * (cart.mass_kg * z_cart + uav.mass_kg * z_uav)  # z down: height = -z
    # Levitation potential U(h, dy) of one container (catapult.model.levitation_fit.potential, the NumPy mirror of
    # derivation.levitation, checked there against the SymPy law); gaps and offsets are computed here.
    scale = levitation_fit.container_force_scale(lev.discs_per_container, lev.disc_diameter_m, lev.disc_thickness_m,
                                                 lev.reference_disc_diameter_m, lev.reference_disc_thickness_m,
                                                 lev.field_factor)
    a_c, lam, h_fc = scale * lev.reference_force_N, lev.decay_length_m, lev.field_cooling_height_m
    r_m = r_mf @ x[0:3]
    levitation = 0.0
    gaps = []
    offsets = []
    for sx, sy in ((1, -1), (1, 1), (-1, -1), (-1, 1)):
        point = r_m + r_sm.T @ np.array([sx * cart.container_x_m, sy * cart.container_y_m, cart.container_z_m])
        h, dy = -point[2], point[1] - sy * track.rail_half_spacing_m
        gaps.append(h)
        offsets.append(dy)
        uniform = float(levitation_fit.potential(h, dy, a_c, lam, h_fc, lev.lateral_coefficient))
        # Over a rippled rail (derivation.levitation, section 7) the diamagnetic image A_c lam exp(-h/lam)
        # scales with 1 + eps and the frozen image (the rest of U) with 1 + eps / 2; eps at x_m of the point.
        diamagnetic = a_c * lam * math.exp(-h / lam)
        eps = ripple_reference.config_ripple(point[0], h, lev)
        levitation += ripple_reference.rippled_potential(eps, diamagnetic, uniform - diamagnetic)
    motor_x = (r_m + r_sm.T @ np.array([cart.motor_x_m, 0.0, cart.motor_z_m]))[0]
    return {"kinetic": kinetic, "gravity": gravity, "levitation": levitation, "motor_x": motor_x,
            "gaps": np.array(gaps), "offsets": np.array(offsets)}


def test_energy_balance_on_an_inclined_track() -> None:
    # Reference: the work-energy theorem. With the dampers and the aerodynamics off and the UAV propeller
    # idle, the only non-conservative force is the motor's constant thrust F along x_m, whose work is
    # F times the displacement of its point of application along x_m; the levitation force derives from
    # the potential written out in _energy (lateral forces vanish on this symmetric launch). Tolerance 1e-6
    # relative to the work (brief).
    force = 90.0
    config = with_values(CatapultConfig(), {
        **NO_AIR, "track.base_inclination_rad": 0.1, "launch.uav_thrust_N": 0.0,
        "levitation.vertical_damping_Nspm": 0.0, "levitation.lateral_damping_Nspm": 0.0})
    table = ProfileTable("time_s", "thrust_N", [0.0], [force])
    result = simulate_launch(config, table, options=SimulationOptions(**SHORT_AFTER))
    start, end = _energy(config, result.attached.x[0]), _energy(config, result.attached.x[-1])
    # The hand-written gaps agree with the model's (a check of the reference itself).
    np.testing.assert_allclose(end["gaps"], result.attached.gaps[-1], atol=1e-12)
    work = force * (end["motor_x"] - start["motor_x"])
    change = sum(end[k] - start[k] for k in ("kinetic", "gravity", "levitation"))
    assert work > 100.0
    assert change == pytest.approx(work, rel=1e-6)


def test_undamped_unpowered_free_motion_conserves_energy() -> None:
    # Reference: energy conservation. With the dampers and the aerodynamics off and no thrust, every load
    # left (gravity and the levitation field) derives from a potential, so kinetic + gravitational +
    # levitation energy (written out in _energy from the state alone) is constant. The perturbation moves
    # the cart off its equilibrium in all six degrees of freedom (lateral offsets and gaps together, where
    # a field with a curl gains energy: the former lateral law gained 0.107 J over 10 s). Integrated by
    # CasADi's cvodes directly (rtol 1e-12, atol 1e-14), not by the simulator; the energy may wander by
    # 1e-7 of the perturbation's energy.
    config = with_values(CatapultConfig(), {
        **NO_AIR, "launch.uav_thrust_N": 0.0,
        "levitation.vertical_damping_Nspm": 0.0, "levitation.lateral_damping_Nspm": 0.0})
    p = model_vector(config)
    rest = initial_state(config)
    start = rest + np.array([0.0, 0.004, -0.002, 0.02, -0.01, 0.03, 0.0, 0.05, 0.02, 0.1, -0.2, 0.3])
    x = ca.SX.sym("x", 12)
    ode = load("cart_ode", compiled=False)(x, ca.DM.zeros(2), p)
    times = np.linspace(0.0, 10.0, 201)
    run = ca.integrator("free", "cvodes", {"x": x, "ode": ode}, 0.0, times,
                        {"abstol": 1e-14, "reltol": 1e-12, "max_num_steps": 10**6})
    states = np.array(run(x0=start)["xf"]).T
    energy = [sum(_energy(config, state)[k] for k in ("kinetic", "gravity", "levitation")) for state in states]
    perturbation = energy[0] - sum(_energy(config, rest)[k] for k in ("kinetic", "gravity", "levitation"))
    # The hand-written gaps and offsets agree with the model's at the end (a check of the reference itself).
    out = load("cart_outputs").call({"x": states[-1], "u": [0.0, 0.0], "p": p})
    final = _energy(config, states[-1])
    np.testing.assert_allclose(final["gaps"], np.array(out["gaps"]).ravel(), atol=1e-12)
    np.testing.assert_allclose(final["offsets"], np.array(out["lateral_offsets"]).ravel(), atol=1e-12)
    assert np.ptp(states[:, 1]) > 0.005  # the cart does move sideways
    assert perturbation > 0.01
    assert np.max(np.abs(np.array(energy) - energy[0])) < 1e-7 * perturbation


@pytest.mark.slow  # about 1 s: a cvodes run with the model on CasADi's virtual machine
def test_energy_bookkeeping_closes_over_a_rippled_rail_with_faded_damping() -> None:
    # Reference: the work-energy theorem with dissipation. Over a rippled rail (strong pitch ripple and
    # joints), with the dampers fading with the gap (default fade exponent 1) and no air, the motor's
    # constant thrust F along x_m does the work F dx_motor; it goes into kinetic + gravitational + levitation
    # energy (written out in _energy from the state, the ripple by tests/ripple_reference.py) plus what the
    # dampers took out, the integral of 2 D = sum c_z(h_i) hdot_i^2 (Rayleigh, derivation.levitation section
    # 6; c_z(h) by hand, the gaps and gap rates from cart_outputs; no lateral motion on this symmetric run,
    # checked). Integrated by CasADi's cvodes with the dissipation as a quadrature (rtol 1e-11, atol 1e-13);
    # the balance closes to 1e-7 of the work. The cart starts 1 mm low and pitched so the dampers work.
    force = 60.0
    config = with_values(CatapultConfig(), {
        **NO_AIR, "launch.uav_thrust_N": 0.0, "levitation.ripple_amplitude": 0.2,
        "levitation.joint_depth": 0.3})
    lev = config.levitation
    assert lev.damping_fade_exponent == 1.0
    p = model_vector(config)
    start = initial_state(config) + np.array([0.0, 0.0, 0.001, 0.0, 0.003, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    x = ca.SX.sym("x", 12)
    u = ca.DM([force, 0.0])
    out = load("cart_outputs", compiled=False).call({"x": x, "u": u, "p": p})
    rate_scale = lev.damping_fade_exponent / lev.decay_length_m
    c_z = lev.vertical_damping_Nspm * ca.exp(-rate_scale * (out["gaps"] - lev.damping_reference_gap_m))
    power = ca.sum1(c_z * out["gap_rates"] ** 2)
    ode = load("cart_ode", compiled=False)(x, u, p)
    times = np.linspace(0.0, 0.6, 61)
    run = ca.integrator("balance", "cvodes", {"x": x, "ode": ode, "quad": power}, 0.0, times,
                        {"abstol": 1e-13, "reltol": 1e-11, "max_num_steps": 10**6})
    solution = run(x0=start)
    states, dissipated = np.array(solution["xf"]).T, np.array(solution["qf"]).ravel()
    begin = _energy(config, start)
    mechanical = ("kinetic", "gravity", "levitation")
    gaps = np.array([_energy(config, state)["gaps"] for state in states])
    offsets = np.array([_energy(config, state)["offsets"] for state in states])
    assert gaps.min() > 0.0 and np.abs(offsets).max() < 1e-12
    assert states[-1, 0] > 1.0  # past two joints (0.5 m apart) with both pairs of containers
    for state, lost in zip(states[1:], dissipated[1:], strict=True):
        end = _energy(config, state)
        work = force * (end["motor_x"] - begin["motor_x"])
        change = sum(end[k] - begin[k] for k in mechanical)
        assert change + lost == pytest.approx(work, rel=1e-7, abs=1e-9)
    assert dissipated[-1] > 1e-3  # the dampers did take energy out (J)
    assert np.all(np.diff(dissipated) >= 0.0)  # and never gave any back (2 D >= 0)


# -- levitation and linearisation ----------------------------------------------------------------------------


def test_static_gap_is_the_root_of_the_levitation_law() -> None:
    # Reference: scipy.optimize.brentq on 4 F_z(h) = (m_cart + m_uav) g with the numeric law of
    # catapult.model.levitation_fit (level track, no aerodynamics, symmetric cart: four equal gaps). 1e-9 m.
    config = with_values(CatapultConfig(), NO_AIR)
    lev = config.levitation
    a_c = lev.reference_force_N * levitation_fit.container_force_scale(
        lev.discs_per_container, lev.disc_diameter_m, lev.disc_thickness_m, lev.reference_disc_diameter_m,
        lev.reference_disc_thickness_m, lev.field_factor)
    weight = (config.cart.mass_kg + config.uav.mass_kg) * config.environment.gravity_mps2

    def excess(h: float) -> float:
        return 4 * float(levitation_fit.vertical_force(h, a_c, lev.decay_length_m, lev.field_cooling_height_m)) - weight

    expected = brentq(excess, 0.0, lev.field_cooling_height_m, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    state = initial_state(config)
    gaps = np.array(load("cart_outputs").call({"x": state, "u": [0.0, 0.0], "p": model_vector(config)})["gaps"])
    np.testing.assert_allclose(gaps.ravel(), expected, rtol=0, atol=1e-9)


def _mode_frequency(jacobian: np.ndarray, index: int) -> float:
    """Damped frequency [rad/s] of the oscillatory mode whose eigenvector is largest in state ``index``."""
    values, vectors = np.linalg.eig(jacobian)
    oscillatory = [k for k in range(len(values)) if values[k].imag > 1e-6]
    positions = slice(0, 6)
    share = [abs(vectors[index, k]) / np.linalg.norm(vectors[positions, k]) for k in oscillatory]
    return float(values[oscillatory[int(np.argmax(share))]].imag)


def _zero_crossing_frequency(t: np.ndarray, y: np.ndarray) -> float:
    """Damped frequency [rad/s] from the spacing of the zero crossings (linear interpolation)."""
    k = np.flatnonzero(np.sign(y[:-1]) * np.sign(y[1:]) < 0)
    crossings = t[k] - y[k] * (t[k + 1] - t[k]) / (y[k + 1] - y[k])
    half_period = np.polyfit(np.arange(len(crossings)), crossings, 1)[0]
    return math.pi / half_period


@pytest.mark.parametrize(("state", "offset"), [(2, 1e-4), (4, 1e-4)], ids=["heave", "pitch"])
def test_small_oscillation_frequency_matches_the_linearisation(state: int, offset: float) -> None:
    # Reference: imaginary part of the eigenvalue of cart_ode_jac_x at the rest state, for the mode
    # dominated by z_f (heave) or theta (pitch). A free response from a small offset (motor holding, UAV
    # propeller off) oscillates at that damped frequency; tolerance 1 % (brief).
    config = with_values(CatapultConfig(), NO_AIR)
    rest = initial_state(config)
    p = model_vector(config)
    jacobian = np.array(load("cart_ode_jac_x")(rest, [0.0, 0.0], p))
    expected = _mode_frequency(jacobian, state)
    start = rest.copy()
    start[state] += offset
    hold = ProfileTable("time_s", "thrust_N", [0.0], [0.0])
    result = simulate_launch(config, hold, uav_thrust=0.0, initial=start,
                             options=SimulationOptions(max_attached_time_s=1.0))
    assert result.event(EventKind.TIME_LIMIT) is not None and result.release is None
    measured = _zero_crossing_frequency(result.attached.t, result.attached.x[:, state] - rest[state])
    assert measured == pytest.approx(expected, rel=0.01)


# -- integrators ---------------------------------------------------------------------------------------------


@pytest.mark.slow
def test_every_integrator_gives_the_same_release() -> None:
    # Reference: the cvodes launch at rtol 1e-8. Tolerances: 1e-8 s on the release time; on the state,
    # 1e-5 relative with floors of 1 mm, 1 mrad, 1 mm/s and 1 mrad/s (cvodes (Adams, or BDF with stiff=True)
    # and idas at rtol 1e-8; rk and collocation with 1 ms steps, local errors (omega h)^5 ~ 1e-8 for
    # omega ~ 35 rad/s). A 2 m track keeps the collocation run short.
    config = with_values(CatapultConfig(), {"track.powered_length_m": 2.0})
    floor = np.full(12, 1e-3)
    variants = {kind.value: SimulationOptions(integrator=kind, **SHORT_AFTER) for kind in IntegratorKind}
    variants["cvodes, stiff"] = SimulationOptions(stiff=True, **SHORT_AFTER)
    releases = {name: simulate_launch(config, options=options) for name, options in variants.items()}
    reference = releases["cvodes"]
    for name, result in releases.items():
        assert result.summary["integrator"] == name.split(",")[0]
        assert abs(result.release.time_s - reference.release.time_s) <= 1e-8, name
        x, x_ref = result.attached.x[-1], reference.attached.x[-1]
        assert np.all(np.abs(x - x_ref) <= 1e-5 * (np.abs(x_ref) + floor)), name


def test_successive_configurations_each_get_their_own_parameters() -> None:
    # The segment integrators are shared between configurations of the same profile shape and take p as a
    # parameter: a second launch after a first one must see its own acceleration, not the first one's.
    # Reference: a constant-acceleration launch peaks at its command a, so peak_accel_g = a / g (to rounding).
    gravity = CatapultConfig().environment.gravity_mps2
    for acceleration in (14.7, 12.0, 9.0):
        result = simulate_launch(profile=ConstantAcceleration(acceleration), options=SimulationOptions(**SHORT_AFTER))
        assert result.summary["peak_accel_g"] == pytest.approx(acceleration / gravity, rel=1e-12)


def test_bad_options_are_rejected_with_the_field() -> None:
    with pytest.raises(InputRejected, match="integrator = 'euler'"):
        SimulationOptions(integrator="euler")
    with pytest.raises(InputRejected, match=r"output_step_s = -0\.001"):
        SimulationOptions(output_step_s=-1e-3)
    with pytest.raises(InputRejected, match="max_chunk_steps = 100: expected at least chunk_steps = 200") as info:
        SimulationOptions(chunk_steps=200, max_chunk_steps=100)
    assert info.value.field == "max_chunk_steps"
    with pytest.raises(InputRejected, match="chunk_steps = True: expected an integer >= 1"):
        SimulationOptions(chunk_steps=True)


def test_peak_acceleration_is_in_standard_gravities() -> None:
    # "g" is one unit everywhere (catapult.contract.model.STANDARD_GRAVITY_MPS2 = 9.80665 m/s^2, the unit of
    # uav.max_longitudinal_accel_g), whatever gravity the configuration sets: a constant-acceleration launch
    # peaks at its command a, so peak_accel_g = a / 9.80665 (to rounding) under a 9.5 m/s^2 gravity too.
    config = with_values(CatapultConfig(), {"environment.gravity_mps2": 9.5})
    result = simulate_launch(config, profile=ConstantAcceleration(12.0), options=SimulationOptions(**SHORT_AFTER))
    assert result.summary["peak_accel_g"] == pytest.approx(12.0 / 9.80665, rel=1e-12)


@pytest.mark.slow
def test_the_motor_delivers_its_force_factor_times_the_command() -> None:
    # Reference: the definition of motor.force_factor (delivered over commanded thrust): a constant 100 N
    # command delivers 90 N at a factor of 0.9, at every sample of the powered section, and the pair reaches the
    # end of the powered section slower than at a factor of 1 (less work over the same distance).
    table = ProfileTable("time_s", "thrust_N", [0.0], [100.0])
    weak = simulate_launch(with_values(CatapultConfig(), {"motor.force_factor": 0.9}), table)
    full = simulate_launch(CatapultConfig(), table)
    np.testing.assert_allclose(weak.attached.runs[0].monitored("thrust_N"), 90.0, rtol=1e-12)
    np.testing.assert_allclose(full.attached.runs[0].monitored("thrust_N"), 100.0, rtol=1e-12)
    assert weak.summary["release_speed_mps"] < full.summary["release_speed_mps"]
