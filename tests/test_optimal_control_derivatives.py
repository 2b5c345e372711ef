"""The NLP's derivatives assembled from its stages (:mod:`catapult.optimal_control.derivatives`).

References:

* CasADi's own algorithmic differentiation of the same NLP (``casadi.jacobian``, ``casadi.gradient`` and
  ``casadi.hessian`` of the MX objective and constraints, through the mapped stage functions): the assembled
  constraint Jacobian, objective gradient and upper triangle of the Lagrangian's Hessian equal them to 1e-12
  relative to the largest entry, at a perturbed guess with random multipliers;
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
from catapult.optimal_control.nlp import LaunchNLP
from catapult.optimal_control.transcription import CollocationScheme


def _reference(nlp: LaunchNLP):
    w, q, f, g = nlp.nlp["x"], nlp.nlp["p"], nlp.nlp["f"], nlp.nlp["g"]
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", nlp.n_g)
    hess = ca.triu(ca.hessian(lam_f * f + ca.dot(lam_g, g), w)[0])
    return ca.Function("reference", [w, q, lam_f, lam_g], [g, ca.jacobian(g, w), f, ca.gradient(f, w), hess])


def _point(nlp: LaunchNLP, problem: LaunchProblem, seed: int):
    rng = np.random.default_rng(seed)
    w = initial_guess(nlp, problem) * (1.0 + 0.02 * rng.standard_normal(nlp.n_w))
    return w, problem.parameters(), 0.7, rng.standard_normal(nlp.n_g)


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
    pytest.param(MultipleShooting(N=4), False, id="multiple-shooting"),
    pytest.param(MultipleShooting(N=4, braking_intervals=3), True, id="multiple-shooting-braking",
                 marks=pytest.mark.slow),
])
def test_assembled_derivatives_equal_casadi_ad(transcription, braking: bool) -> None:
    problem = LaunchProblem(braking=braking)
    nlp = LaunchNLP(problem, transcription, compiled=False)
    w, q, lam_f, lam_g = _point(nlp, problem, seed=3)
    g, jac, f, grad, hess = _reference(nlp)(w, q, lam_f, lam_g)
    options = nlp.derivative_options()
    g1, jac1 = options["jac_g"](w, q)
    f1, grad1 = options["grad_f"](w, q)
    hess1 = options["hess_lag"](w, q, lam_f, lam_g)
    for mine, theirs in ((g1, g), (jac1, jac), (f1, f), (grad1, grad), (hess1, hess)):
        _close(mine, theirs)
    # the assembled sparsity holds every structural nonzero CasADi finds
    def entries(m) -> set[tuple[int, int]]:
        rows, cols = ca.DM(m).sparsity().get_triplet()
        return set(zip(rows, cols, strict=True))

    for mine, theirs in ((jac1, jac), (hess1, hess)):
        assert entries(theirs) <= entries(mine)
    assert options["no_nlp_grad"] is True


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


def test_stage_functions_do_not_depend_on_N_or_the_problem() -> None:
    a = LaunchNLP(LaunchProblem(target_speed_mps=14.0), DirectCollocation(N=3), compiled=False)
    b = LaunchNLP(LaunchProblem(target_speed_mps=19.0, min_gap_m=0.004), DirectCollocation(N=7), compiled=False)
    assert a.scale.tolist() != b.scale.tolist()  # other scales, other N ...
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
