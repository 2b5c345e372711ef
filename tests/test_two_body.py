"""The two-body formulation (``two_body_ode``): convergence to the one-body model, action and reaction at the
hook, and the momentum and energy bookkeeping along a trajectory.

References, none of them the code under test:

* the one-body model ``cart_ode`` / ``cart_outputs`` (:func:`derivation.model.cart_model`, the paper's
  formulation), which the two-body model must approach as the hook's stiffness ``k`` grows, the error
  falling as ``1/k`` (the quasi-static deflection ``e = K^-1 Q^SB``: the lever arms and directions of the
  loads move by ``O(1/k)``);
* Newton's third law: the hook's two wrenches, taken to one point in frame f (rotations from SciPy), cancel;
* the work-energy theorem and the momentum theorem, integrated with SciPy's ``solve_ivp`` (DOP853): the
  kinetic energies ``1/2 m |v|^2 + 1/2 w^T I w`` and momenta ``m v`` written here from the configuration's
  masses and inertias, the hook's potential from its stiffness.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from catapult.contract.model import STATE, TWO_BODY_STATE
from catapult.contract.schema import P
from catapult.model import parameters
from catapult.model.attachment import quasi_static_state, rigid_two_body_state
from catapult.model.equilibrium import rest_equilibrium
from catapult.runtime.functions import load

_N = STATE.size
_NU = STATE.span("U", "R")
_STIFFNESS = ("uav.hook_stiffness_Npm", "uav.hook_rotational_stiffness_Nmprad")
_DAMPING = ("uav.hook_damping_Nspm", "uav.hook_rotational_damping_Nmsprad")


def _outputs(name: str, x: np.ndarray, u: np.ndarray, p: np.ndarray) -> dict[str, np.ndarray]:
    f = load(name)
    values = f(x, u, p)
    return {f.name_out(i): np.asarray(values[i], dtype=float).ravel() for i in range(f.n_out())}


@pytest.fixture(scope="module")
def launch_state() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A state of the launch: 10 m/s along the rails, pitching and rolling, full thrust (state, inputs, p)."""
    config = parameters.CatapultConfig()
    p = parameters.model_vector(config)
    x = rest_equilibrium(config).state.copy()
    x[STATE.index("U")], x[STATE.index("P")], x[STATE.index("Q")] = 10.0, 0.1, 0.3
    return x, np.array([88.0, 8.0]), p


def _scaled(p: np.ndarray, names: tuple[str, ...], factor: float) -> np.ndarray:
    q = p.copy()
    for name in names:
        q[P.index(name)] *= factor
    return q


def test_two_body_converges_to_the_one_body_model_as_one_over_the_stiffness(launch_state) -> None:
    """At the quasi-static deflection the cart's accelerations and the hook wrench approach ``cart_ode``'s
    accelerations and ``attachment_wrench`` with an error ~ 1/k: log-log slope -1 (to 0.02) over k x 1..1000."""
    x, u, p = launch_state
    rigid = _outputs("cart_outputs", x, u, p)
    factors = np.array([1.0, 10.0, 100.0, 1000.0])
    accel_err, wrench_err = [], []
    for factor in factors:
        pk = _scaled(p, _STIFFNESS, factor)
        state = quasi_static_state(x, u, pk).state
        two = _outputs("two_body_outputs", state, u, pk)
        accel_err.append(np.abs(two["cart_nu_dot"] - rigid["nu_dot"]).max())
        wrench_err.append(np.abs(two["hook_wrench"] - rigid["attachment_wrench"]).max())
    for err in (accel_err, wrench_err):
        slope = np.polyfit(np.log(factors), np.log(err), 1)[0]
        assert slope == pytest.approx(-1.0, abs=0.02), (slope, err)
    # At the default stiffness the two models already agree to 1e-4 of the hook's load (31 N, 16 m/s^2).
    assert wrench_err[0] < 1e-4 * np.abs(rigid["attachment_wrench"]).max()
    assert accel_err[0] < 1e-4 * np.abs(rigid["nu_dot"]).max()


def test_quasi_static_state_has_no_deflection_rate_and_a_deflection_of_load_over_stiffness(launch_state) -> None:
    """e = K^-1 Q: the translational deflection times k is the hook force (to the 1/k geometry change)."""
    x, u, p = launch_state
    state = quasi_static_state(x, u, p).state
    two = _outputs("two_body_outputs", state, u, p)
    assert np.abs(two["hook_deflection_rate"]).max() < 1e-8
    k = p[P.index("uav.hook_stiffness_Npm")]
    # The hook pulls the UAV back towards the cradle: force = -k d (to first order in the deflection).
    np.testing.assert_allclose(-k * two["hook_deflection"][0:3], two["hook_wrench"][0:3], rtol=1e-3, atol=1e-3)


def _r_f_body(x: np.ndarray) -> np.ndarray:
    """Body components to f (level base): SciPy's intrinsic ZYX (yaw, pitch, roll) of the (5.5) sequence."""
    phi, theta, psi = x[STATE.span("phi", "psi")]
    return Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix()


def test_the_hook_wrenches_are_action_and_reaction() -> None:
    """At random (deflected) states the two hook wrenches, in f about one point, cancel (Newton's third law)."""
    rng = np.random.default_rng(23)
    config = parameters.CatapultConfig()
    p = parameters.model_vector(config)
    assert p[P.index("track.base_inclination_rad")] == p[P.index("track.base_bank_rad")] == 0.0
    x = rest_equilibrium(config).state
    for _ in range(5):
        scale = np.r_[np.ones(6), 1e3 * np.ones(6), np.ones(6), 1e3 * np.ones(6)]
        x2 = rigid_two_body_state(x, p) + rng.normal(scale=1e-3, size=24) * scale
        out = _outputs("two_body_outputs", x2, np.array([50.0, 5.0]), p)
        r_cart, r_uav = _r_f_body(x2[:_N]), _r_f_body(x2[_N:])
        f_cart, f_uav = r_cart @ out["hook_on_cart"][0:3], r_uav @ out["hook_on_uav"][0:3]
        # Torques about the cart's pole: the UAV's about its centre of mass plus the arm from the cart's pole.
        arm = x2[_N:_N + 3] - x2[:3]
        t_cart = r_cart @ out["hook_on_cart"][3:6]
        t_uav = r_uav @ out["hook_on_uav"][3:6] + np.cross(arm, f_uav)
        scale = np.abs(f_uav).max() + 1.0
        np.testing.assert_allclose(f_cart + f_uav, 0.0, atol=1e-9 * scale)
        np.testing.assert_allclose(t_cart + t_uav, 0.0, atol=1e-9 * scale)


@pytest.mark.slow
def test_energy_and_momentum_bookkeeping_close_with_the_hook_dissipation() -> None:
    """Along 0.1 s of a launch from the undeflected hook (the UAV drops onto it and rings): the change of
    kinetic plus hook energy equals the work of the applied loads minus the hook's dissipation, and the change of
    linear momentum equals the impulse of the applied forces (both integrated by SciPy, DOP853, rtol 1e-11)."""
    config = parameters.CatapultConfig()
    p = parameters.model_vector(config)
    x0 = rigid_two_body_state(rest_equilibrium(config).state, p)
    u = np.array([88.0, 8.0])
    ode, out_f = load("two_body_ode"), load("two_body_outputs")
    names = [out_f.name_out(i) for i in range(out_f.n_out())]
    m_c, m_u = config.cart.mass_kg, config.uav.mass_kg
    c, b = config.cart, config.uav
    inertia_c = np.array([[c.inertia_xx_kgm2, -c.inertia_xy_kgm2, -c.inertia_xz_kgm2],
                          [-c.inertia_xy_kgm2, c.inertia_yy_kgm2, -c.inertia_yz_kgm2],
                          [-c.inertia_xz_kgm2, -c.inertia_yz_kgm2, c.inertia_zz_kgm2]])
    inertia_u = np.array([[b.inertia_xx_kgm2, 0, -b.inertia_xz_kgm2], [0, b.inertia_yy_kgm2, 0],
                          [-b.inertia_xz_kgm2, 0, b.inertia_zz_kgm2]])

    def energy(x: np.ndarray) -> float:
        out = dict(zip(names, (np.asarray(v).ravel() for v in out_f(x[:24], u, p)), strict=True))
        nu_c, nu_u = x[_NU], x[_N:][_NU]
        kinetic = 0.5 * (m_c * nu_c[:3] @ nu_c[:3] + nu_c[3:] @ inertia_c @ nu_c[3:]
                         + m_u * nu_u[:3] @ nu_u[:3] + nu_u[3:] @ inertia_u @ nu_u[3:])
        return kinetic + float(out["hook_power"][0])

    def momentum(x: np.ndarray) -> np.ndarray:
        return m_c * _r_f_body(x[:_N]) @ x[_NU][:3] + m_u * _r_f_body(x[_N:]) @ x[_N:][_NU][:3]

    def rhs(_t: float, y: np.ndarray) -> np.ndarray:
        x = y[:24]
        out = dict(zip(names, (np.asarray(v).ravel() for v in out_f(x, u, p)), strict=True))
        nu_c, nu_u = x[_NU], x[_N:][_NU]
        power = out["cart_applied"] @ nu_c + out["uav_applied"] @ nu_u
        force = _r_f_body(x[:_N]) @ out["cart_applied"][:3] + _r_f_body(x[_N:]) @ out["uav_applied"][:3]
        return np.concatenate([np.asarray(ode(x, u, p)).ravel(), [power, out["hook_power"][1]], force])

    y0 = np.concatenate([x0, np.zeros(5)])
    sol = solve_ivp(rhs, (0.0, 0.1), y0, method="DOP853", rtol=1e-11, atol=1e-13)
    assert sol.success, sol.message
    y1 = sol.y[:, -1]
    work, dissipated, impulse = y1[24], y1[25], y1[26:29]
    change = energy(y1) - energy(y0)
    tol = 1e-8 * abs(work)  # DOP853 at rtol 1e-11 over ~1e3 steps
    # The hook rings (it starts undeflected under the UAV's weight): its damping takes out 2 mJ, far more
    # than the tolerance, so the balance fails without the dissipation term.
    assert dissipated > 1e3 * tol
    assert change == pytest.approx(work - dissipated, abs=tol)
    np.testing.assert_allclose(momentum(y1) - momentum(y0), impulse, atol=1e-8 * np.abs(impulse).max())


def test_two_body_state_layout_is_the_cart_then_the_uav() -> None:
    """The contract's layout: 24 entries, the cart's 12 then the UAV's, in the order of STATE."""
    assert TWO_BODY_STATE.size == 2 * STATE.size
    assert TWO_BODY_STATE.names[:_N] == tuple(f"cart_{n}" for n in STATE.names)
    assert TWO_BODY_STATE.names[_N:] == tuple(f"uav_{n}" for n in STATE.names)


def test_the_undeflected_uav_is_where_the_release_puts_it() -> None:
    """``rigid_two_body_state``: zero hook deflection and deflection rate (the UAV's state is release_state's)."""
    config = parameters.CatapultConfig()
    p = parameters.model_vector(config)
    x = rest_equilibrium(config).state.copy()
    x[STATE.index("U")], x[STATE.index("Q")] = 5.0, 0.2
    out = _outputs("two_body_outputs", rigid_two_body_state(x, p), np.zeros(2), p)
    assert np.abs(out["hook_deflection"]).max() < 1e-15
    assert np.abs(out["hook_deflection_rate"]).max() < 1e-14
    assert np.abs(out["hook_wrench"]).max() < 1e-10


def _modes(name: str, x: np.ndarray, p: np.ndarray) -> list[tuple[float, float]]:
    """(frequency [Hz], damping ratio) of the oscillatory modes of ``name`` linearised at ``x`` (inputs zero)."""
    f = load(name, compiled=False)
    xs = ca.SX.sym("x", x.size)
    jac = ca.Function("linearised", [xs], [ca.jacobian(f(xs, ca.DM.zeros(f.size1_in(1)), p), xs)])
    eig = np.linalg.eigvals(np.asarray(jac(x), dtype=float))
    return sorted((abs(e) / (2 * np.pi), -e.real / abs(e)) for e in eig if e.imag > 1.0)


@pytest.mark.slow  # about 0.8 s: the symbolic Jacobians of both models
def test_the_hook_modes_are_the_sources_and_the_levitation_modes_the_rigid_models() -> None:
    """The claims of the hook parameters' sources, on the linearised two-body model at rest: a translational
    mode near 50 Hz (``sqrt(k / m) / 2 pi`` = 50.3 Hz) and a pitch mode near 40 Hz (``sqrt(k_r / I_y) / 2 pi`` =
    39.8 Hz), both damped near 10 % of critical (to 5 % in frequency and 0.08-0.15 in damping: the hook's lever
    arm couples them); the pair's slow levitation modes are those of the rigid model (``cart_ode`` linearised the
    same way) to 1 %, the stiff hook hardly changing them."""
    config = parameters.CatapultConfig()
    p = parameters.model_vector(config)
    x = rest_equilibrium(config).state
    two = _modes("two_body_ode", quasi_static_state(x, np.zeros(2), p).state, p)
    rigid = _modes("cart_ode", x, p)
    uav = config.uav
    for expected in (np.sqrt(uav.hook_stiffness_Npm / uav.mass_kg) / (2 * np.pi),
                     np.sqrt(uav.hook_rotational_stiffness_Nmprad / uav.inertia_yy_kgm2) / (2 * np.pi)):
        freq, zeta = min(two, key=lambda mode: abs(mode[0] - expected))
        assert freq == pytest.approx(expected, rel=0.05)
        assert 0.08 <= zeta <= 0.15
    slow = [mode for mode in two if mode[0] < 20.0]
    assert len(slow) == len(rigid)
    for (f_two, z_two), (f_rigid, z_rigid) in zip(slow, rigid, strict=True):
        assert f_two == pytest.approx(f_rigid, rel=0.01) and z_two == pytest.approx(z_rigid, rel=0.05)
