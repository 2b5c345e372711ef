"""The NLP's derivatives assembled from its stages (:mod:`catapult.optimal_control.derivatives`).

References:

* CasADi's own algorithmic differentiation of the same NLP (``casadi.jacobian``, ``casadi.gradient`` and
  ``casadi.hessian`` of the MX objective and constraints, through the mapped stage functions): the assembled
  constraint Jacobian, objective gradient and upper triangle of the Lagrangian's Hessian equal them to 1e-12
  relative to the largest entry, at a perturbed guess with random multipliers;
* the exported model's gaps at the node and collocation states and Radau's end-point identity, for ``g``
  itself, row by row;
* the objective as the weighted sum of its reported terms (``LaunchNLP.terms``): with the braking
  regularisation weighed zero, the stage-wise objective equals it to 1e-12 (exact re-association);
* identity of the serialised stage functions: the stage libraries do not depend on ``N`` nor on the problem
  (scales and interval share are inputs), so one compiled library serves them all.

The slow case compiles the Radau stages and checks them against the virtual machine to 1e-12.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from catapult.optimal_control import DirectCollocation, LaunchProblem, MultipleShooting
from catapult.optimal_control.guess import initial_guess
from catapult.optimal_control.nlp import LaunchNLP, Scales
from catapult.optimal_control.transcription import CollocationScheme


def _reference(nlp: LaunchNLP):
    w, q, f, g = nlp.nlp["x"], nlp.nlp["p"], nlp.nlp["f"], nlp.nlp["g"]
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", nlp.n_g)
    hess = ca.triu(ca.hessian(lam_f * f + ca.dot(lam_g, g), w)[0])
    return ca.Function("reference", [w, q, lam_f, lam_g], [g, ca.jacobian(g, w), f, ca.gradient(f, w), hess])


def _point(nlp: LaunchNLP, problem: LaunchProblem, seed: int):
    rng = np.random.default_rng(seed)
    w = initial_guess(nlp, problem) * (1.0 + 0.02 * rng.standard_normal(nlp.n_w))
    return w, nlp.parameters(problem), 0.7, rng.standard_normal(nlp.n_g)


def _close(a, b, tol: float = 1e-12) -> float:
    a, b = np.array(ca.densify(ca.DM(a))), np.array(ca.densify(ca.DM(b)))
    assert a.shape == b.shape
    error = float(np.max(np.abs(a - b))) / max(1.0, float(np.max(np.abs(b))))
    assert error <= tol, error
    return error


@pytest.mark.parametrize(("transcription", "braking"), [
    pytest.param(DirectCollocation(N=5, degree=3), True, id="radau-braking"),
    pytest.param(DirectCollocation(N=4, degree=2, scheme=CollocationScheme.LEGENDRE), False, id="legendre",
                 marks=pytest.mark.slow),
    pytest.param(MultipleShooting(N=4), False, id="multiple-shooting", marks=pytest.mark.slow),
    pytest.param(MultipleShooting(N=4, braking_intervals=3), True, id="multiple-shooting-braking",
                 marks=pytest.mark.slow),
])
def test_assembled_derivatives_equal_casadi_ad(transcription, braking: bool) -> None:
    problem = LaunchProblem(braking=braking)
    nlp = LaunchNLP(problem, transcription, compiled=False)
    w, q, lam_f, lam_g = _point(nlp, problem, seed=3)
    _, jac, _, grad, hess = _reference(nlp)(w, q, lam_f, lam_g)
    options = nlp.derivative_options()
    # (the g and f these Functions also return are nlp["g"] and nlp["f"] themselves: g is checked against
    # independent values in test_constraint_rows_are_what_their_metadata_says)
    _, jac1 = options["jac_g"](w, q)
    _, grad1 = options["grad_f"](w, q)
    hess1 = options["hess_lag"](w, q, lam_f, lam_g)
    for mine, theirs in ((jac1, jac), (grad1, grad), (hess1, hess)):
        _close(mine, theirs)
    # the assembled sparsity holds every structural nonzero CasADi finds
    def entries(m) -> set[tuple[int, int]]:
        rows, cols = ca.DM(m).sparsity().get_triplet()
        return set(zip(rows, cols, strict=True))

    for mine, theirs in ((jac1, jac), (hess1, hess)):
        assert entries(theirs) <= entries(mine)
    assert options["no_nlp_grad"] is True


@pytest.mark.slow  # NLPs built and evaluated
def test_objective_is_the_weighted_sum_of_its_terms() -> None:
    problem = LaunchProblem(braking_regularization=0.0, objective={"peak_acceleration": 1.0, "energy": 0.3,
                                                                   "jerk": 1e-3, "time": 0.2,
                                                                   "powered_length": 0.1})
    nlp = LaunchNLP(problem, DirectCollocation(N=4), compiled=False)
    w, q, _, _ = _point(nlp, problem, seed=5)
    f = float(ca.Function("f", [nlp.nlp["x"], nlp.nlp["p"]], [nlp.nlp["f"]])(w, q))
    terms = np.array(nlp.terms(w, q)).ravel()
    expected = float(np.dot(problem.weights(), terms))
    assert f == pytest.approx(expected, rel=1e-12, abs=1e-12)


@pytest.mark.slow  # several NLPs built
def test_stage_functions_do_not_depend_on_N_or_the_problem() -> None:
    a = LaunchNLP(LaunchProblem(target_speed_mps=14.0), DirectCollocation(N=3), compiled=False)
    b = LaunchNLP(LaunchProblem(target_speed_mps=19.0, min_gap_m=0.004), DirectCollocation(N=7), compiled=False)
    assert a.n_w != b.n_w  # other N, and other scales for each problem ...
    assert not Scales.for_problem(LaunchProblem(target_speed_mps=14.0)).same_as(
        Scales.for_problem(LaunchProblem(target_speed_mps=19.0)))
    for ua, ub in zip(a.assembly.uses, b.assembly.uses, strict=True):
        # ... the same stage expressions; a library's key is their hash and the recipe's
        # (StageFamily.compile_all), so they share their cache entries
        assert ua.family.key == ub.family.key, ua.family.name


@pytest.mark.slow
def test_compiled_stage_libraries_equal_the_virtual_machine() -> None:
    problem = LaunchProblem()
    vm = LaunchNLP(problem, DirectCollocation(N=4), compiled=False)
    fast = LaunchNLP(problem, DirectCollocation(N=4), compiled=True)
    assert all(u.family.hess.class_name() == "External" for u in fast.assembly.uses)
    w, q, lam_f, lam_g = _point(vm, problem, seed=7)
    ref, mine = vm.derivative_options(), fast.derivative_options()
    for name, args in (("jac_g", (w, q)), ("grad_f", (w, q)), ("hess_lag", (w, q, lam_f, lam_g))):
        a, b = mine[name](*args), ref[name](*args)
        for x, y in zip(a if isinstance(a, tuple) else (a,), b if isinstance(b, tuple) else (b,), strict=True):
            _close(x, y)


@pytest.mark.slow  # an NLP built and evaluated
def test_constraint_rows_are_what_their_metadata_says() -> None:
    """``g`` itself, row by row, against quantities computed without the NLP's assembly: the gaps of the
    exported ``cart_outputs`` / ``cart_alone_outputs`` at every node state (the node rows, which the first
    braking interval leaves to the release node) and every interior collocation state, and Radau's end-point
    identity: IPOPT's NLP makes each node the last collocation state before it (no row), fatrop's keeps the
    gap-closing rows (``z_end`` is the last collocation state: row = ``X_{k+1} - [H_k, last; globals_k]``).
    To 1e-12."""
    from catapult.model.parameters import model_vector
    from catapult.optimal_control.problem import ConstraintKind
    from catapult.runtime.functions import load

    problem = LaunchProblem()
    nlp = LaunchNLP(problem, DirectCollocation(N=4), compiled=False)
    w, q, _, _ = _point(nlp, problem, seed=11)
    scales = Scales.for_problem(problem)
    g = np.array(ca.Function("g", [nlp.nlp["x"], nlp.nlp["p"]], [nlp.nlp["g"]])(w, q)).ravel() \
        * nlp.row_scales(scales)
    u = nlp.unpack(w, scales)
    p = model_vector(problem.config)
    pair, cart = load("cart_outputs", compiled=False), load("cart_alone_outputs", compiled=False)
    uav_thrust = problem.config.launch.uav_thrust_N

    def rows(kind: ConstraintKind, phase: str, stage: int, point: int = 0) -> np.ndarray:
        mask = ((nlp.row_kind == kind) & (nlp.row_phase == phase) & (nlp.row_stage == stage)
                & (nlp.row_point == point))
        return g[mask]

    for k in range(nlp.N + 1):  # the powered nodes, the release node last (the gaps do not depend on u)
        z = u.powered_z[k]
        gaps = np.array(pair.call({"x": z[:12], "u": [z[12], uav_thrust], "p": p})["gaps"]).ravel()
        assert np.allclose(rows(ConstraintKind.GAP, "powered", k), gaps, rtol=0.0, atol=1e-12), k
    assert rows(ConstraintKind.GAP, "braking", nlp.N + 1).size == 0  # the first braking node is the release
    for j in range(1, nlp.Nb + 1):  # the braking nodes after it, the stop node last
        gaps = np.array(cart.call({"x": u.braking_z[j], "u": 0.0, "p": p})["gaps"]).ravel()
        assert np.allclose(rows(ConstraintKind.GAP, "braking", nlp.N + 1 + j), gaps, rtol=0.0, atol=1e-12), j
    n_interior = len(nlp.helper_times("powered")) - 1  # Radau: the last collocation point is the next node
    for k in range(nlp.N):  # the interior collocation points
        for i in range(1, n_interior + 1):
            h = u.powered_helpers[k, i - 1]
            gaps = np.array(pair.call({"x": h[:12], "u": [h[12], uav_thrust], "p": p})["gaps"]).ravel()
            assert np.allclose(rows(ConstraintKind.GAP, "powered", k, i), gaps, rtol=0.0, atol=1e-12), (k, i)
    for j in range(nlp.Nb):
        for i in range(1, n_interior + 1):
            gaps = np.array(cart.call({"x": u.braking_helpers[j, i - 1], "u": 0.0, "p": p})["gaps"]).ravel()
            assert np.allclose(rows(ConstraintKind.GAP, "braking", nlp.N + 1 + j, i), gaps, rtol=0.0,
                               atol=1e-12), (j, i)
    # IPOPT's NLP makes each node after the first the last collocation state before it (LaunchNLP.shared_nodes):
    # the gap-closing rows of the powered phase hold only the globals, X_{k+1}.globals - globals_k.
    assert nlp.shared_nodes
    x = w * nlp.variable_scales(scales)
    for k in range(nlp.N):
        assert np.array_equal(u.powered_z[k + 1], u.powered_helpers[k, -1]), k
        assert np.array_equal(nlp.decision.idx_pz[k + 1], nlp.decision.idx_ph[k, -1]), k
        pg = nlp.decision.idx_pg
        assert np.allclose(rows(ConstraintKind.DYNAMICS, "powered", k), x[pg[k + 1]] - x[pg[k]],
                           rtol=0.0, atol=1e-12), k
    # fatrop's keeps the stage-wise layout and the rows: X_{k+1} - [last collocation state; globals of stage k]
    full = LaunchNLP(problem, DirectCollocation(N=4), compiled=False, assembled=False)
    assert not full.shared_nodes
    w, q, _, _ = _point(full, problem, seed=11)
    g = np.array(ca.Function("g", [full.nlp["x"], full.nlp["p"]], [full.nlp["g"]])(w, q)).ravel() \
        * full.row_scales(scales)
    u, x = full.unpack(w, scales), w * full.variable_scales(scales)
    for k in range(full.N):
        mask = ((full.row_kind == ConstraintKind.DYNAMICS) & (full.row_phase == "powered")
                & (full.row_stage == k))
        following = np.concatenate([u.powered_z[k + 1], x[full.decision.idx_pg[k + 1]]])
        end = np.concatenate([u.powered_helpers[k, -1], x[full.decision.idx_pg[k]]])
        assert np.allclose(g[mask], following - end, rtol=0.0, atol=1e-12), k


@pytest.mark.slow
def test_fatrop_on_compiled_stages_reaches_the_virtual_machines_optimum() -> None:
    """fatrop's interface differentiates the stage functions itself (their libraries then carry CasADi's
    second-order derivatives instead of the assembled ones). Reference: the same solve on the virtual
    machine; the same iterations and the peak acceleration to 1e-6 relative."""
    from catapult.optimal_control import LaunchOptimizer, Solver

    problem = LaunchProblem()
    results = {}
    for compiled in (False, True):
        optimizer = LaunchOptimizer(problem, DirectCollocation(N=6, degree=2),
                                    Solver(choice="fatrop", compiled=compiled))
        if compiled:
            assert all(u.family.fn.class_name() == "External" for u in optimizer.nlp.assembly.uses)
        results[compiled] = optimizer.solve()
    assert results[True].stats.iterations == results[False].stats.iterations
    assert results[True].peak_accel_mps2 == pytest.approx(results[False].peak_accel_mps2, rel=1e-6)


@pytest.mark.slow  # about 3.5 s: two NLPs built and solved on the virtual machine
def test_shared_nodes_reach_the_optimum_of_the_stage_wise_nlp() -> None:
    """Reference: the same problem in fatrop's stage-wise layout (every node its own variable, closed by its
    gap rows), solved by plain IPOPT with CasADi's own derivatives from the same initial guess. The shared-node
    NLP, solved as the toolkit solves it, reaches the same optimum: the objective to 1e-9 relative and every
    node state to 1e-6 (scaled; both to IPOPT's tolerance of 1e-8)."""
    from catapult.optimal_control import LaunchOptimizer, Solver

    problem = LaunchProblem()
    transcription = DirectCollocation(N=6)
    shared = LaunchOptimizer(problem, transcription, Solver(compiled=False)).solve(problem)
    full = LaunchNLP(problem, transcription, compiled=False, assembled=False)
    assert not full.shared_nodes and shared.raw.w.size == full.n_w - 13 * 6 - 12 * full.Nb
    lbx, ubx, lbg, ubg = full.bounds(problem)
    solver = ca.nlpsol("stage_wise", "ipopt", full.nlp, {"print_time": False, "ipopt": {
        "print_level": 0, "tol": 1e-8, "mu_init": 1e-6, "mumps_pivot_order": 6}})
    out = solver(x0=initial_guess(full, problem), lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=full.parameters(problem))
    assert solver.stats()["success"], solver.stats()["return_status"]
    nlp = LaunchNLP(problem, transcription, compiled=False)
    f = float(ca.Function("f", [nlp.nlp["x"], nlp.nlp["p"]], [nlp.nlp["f"]])(shared.raw.w, nlp.parameters(problem)))
    assert f == pytest.approx(float(out["f"]), rel=1e-9)
    scales = Scales.for_problem(problem)
    reference = full.unpack(np.array(out["x"]).ravel(), scales)
    got = nlp.unpack(shared.raw.w, shared.raw.scales)
    scale = scales.powered_state[:13]
    np.testing.assert_allclose(got.powered_z / scale, reference.powered_z / scale, rtol=0.0, atol=1e-6)


@pytest.mark.parametrize(("compiled", "cores", "omp", "expected"), [
    (True, 8, None, 1),   # compiled stages: serial
    (False, 8, None, 2),  # the virtual machine: two threads
    (False, 1, None, 1),  # no second core
    (False, 8, "1", 1),   # a study's Dask worker (OMP_NUM_THREADS=1)
])
def test_default_threads_follow_the_compilation_and_the_cores(monkeypatch, compiled, cores, omp, expected) -> None:
    # The rule of catapult.optimal_control.nlp.default_threads, case by case: two threads on the virtual machine
    # when a second core is there, never more than OMP_NUM_THREADS, compiled stages serial.
    from catapult.optimal_control.nlp import default_threads

    monkeypatch.setattr("os.cpu_count", lambda: cores)
    if omp is None:
        monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    else:
        monkeypatch.setenv("OMP_NUM_THREADS", omp)
    assert default_threads(compiled) == expected


@pytest.mark.slow  # two SQP solves at N = 20 on the virtual machine (about 3 s)
def test_the_optimum_is_the_same_on_one_thread_and_on_two() -> None:
    # The stages are independent: evaluating them on two threads changes no number (the same sums in the same
    # order), so the SQP's iterates and its optimum are bitwise those of the serial evaluation.
    from catapult.optimal_control import LaunchOptimizer, Solver

    one, two = (LaunchOptimizer(LaunchProblem(), MultipleShooting(N=20), Solver(choice="sqp"), threads=t).solve()
                for t in (1, 2))
    assert one.stats.iterations == two.stats.iterations
    np.testing.assert_array_equal(one.raw.w, two.raw.w)
