"""Declaring the problem and building the NLP: validation, the decision vector's dimensions, the structure."""

from __future__ import annotations

import numpy as np
import pytest

from catapult.cli.optimize import parse_objective
from catapult.model.parameters import P_NAMES, with_values
from catapult.optimal_control import (
    DEFAULT_OBJECTIVE,
    DirectCollocation,
    LaunchNLP,
    LaunchProblem,
    MultipleShooting,
    Objective,
    ProblemError,
    Scales,
    Solver,
    TranscriptionChoice,
)
from catapult.optimal_control.problem import PROBLEM_VECTOR


@pytest.mark.parametrize(("changes", "field"), [
    ({"target_speed_mps": -1.0}, "target_speed_mps"),
    ({"speed_tolerance_mps": -0.1}, "speed_tolerance_mps"),
    ({"min_gap_m": 0.03, "max_gap_m": 0.02}, "max_gap_m"),
    ({"objective": {"peak": 1.0}}, "objective"),
    ({"objective": {Objective.TIME: 0.0}}, "objective"),
    ({"objective": {Objective.TIME: -1.0}}, "objective"),
    ({"release": "somewhere"}, "release"),
    ({"braking": 1}, "braking"),
])
def test_bad_declarations_name_the_field(changes: dict, field: str) -> None:
    with pytest.raises(ProblemError) as info:
        LaunchProblem(**changes)
    assert info.value.field == field
    assert field.split("_")[0] in str(info.value) and "expected" in str(info.value)


@pytest.mark.parametrize(("make", "field"), [
    (lambda: DirectCollocation(N=1), "N"),
    (lambda: DirectCollocation(degree=12), "degree"),
    (lambda: DirectCollocation(scheme="gauss"), "scheme"),
    (lambda: MultipleShooting(steps=0), "steps"),
    (lambda: MultipleShooting(integration="euler"), "integration"),
    (lambda: Solver(choice="snopt"), "choice"),
    (lambda: Solver(choice="fatrop", hessian="limited-memory"), "hessian"),
    (lambda: Solver(tolerance=0.0), "tolerance"),
])
def test_bad_options_name_the_field(make, field: str) -> None:
    with pytest.raises(ProblemError) as info:
        make()
    assert info.value.field == field


def test_defaults_and_parameter_vector() -> None:
    problem = LaunchProblem()
    assert problem.objective == DEFAULT_OBJECTIVE
    assert problem.target == problem.config.launch.release_speed_mps
    q = problem.parameters()
    assert q.shape == (len(PROBLEM_VECTOR.names),) and list(PROBLEM_VECTOR.names[: len(P_NAMES)]) == list(P_NAMES)
    assert q[PROBLEM_VECTOR.names.index("weight.peak_acceleration")] == 1.0
    heavier = LaunchProblem(with_values(problem.config, {"uav.mass_kg": 3.0}))
    assert heavier.parameters()[P_NAMES.index("uav.mass_kg")] == 3.0  # the UAV mass is an NLP parameter


@pytest.mark.slow  # an NLP built per transcription
@pytest.mark.parametrize("transcription", [DirectCollocation(N=6, degree=3), DirectCollocation(N=5, degree=2),
                                           MultipleShooting(N=7)])
@pytest.mark.parametrize("braking", [True, False])
def test_decision_vector_dimensions(transcription, braking: bool) -> None:
    full = LaunchNLP(LaunchProblem(braking=braking), transcription, assembled=False)  # fatrop's
    n, nb = transcription.N, transcription.braking_intervals if braking else 0
    # fatrop's NLP is laid out as its named layout says, stage by stage (the layout's own count against the
    # documented stage table is checked in test_optimal_control_layouts.py).
    assert full.n_w == full.layout.size == int(full.nlp["x"].numel())
    assert full.structure["N"] == n + (nb + 1 if braking else 0)
    assert sum(full.structure["nx"]) + sum(full.structure["nu"]) == full.n_w
    assert sum(full.structure["ng"]) + sum(full.structure["nx"][1:]) == full.n_g
    # IPOPT's, for Radau, makes the state of every node after the first the last collocation state before it
    # (13 powered, 12 braking entries) and drops their gap-closing rows.
    nlp = LaunchNLP(LaunchProblem(braking=braking), transcription)
    copies = 13 * n + 12 * nb if isinstance(transcription, DirectCollocation) else 0
    assert nlp.n_w == full.n_w - copies == int(nlp.nlp["x"].numel())
    assert nlp.n_g == full.n_g - copies
    for each in (nlp, full):
        # Unpacking a packed vector gives it back (for a vector whose repeated phase globals agree).
        scales = Scales.for_problem(LaunchProblem(braking=braking))
        w = each.pack(each.unpack(np.random.default_rng(1).normal(size=each.n_w), scales), scales)
        np.testing.assert_allclose(each.pack(each.unpack(w, scales), scales), w)
        assert np.count_nonzero(w) == each.n_w


def test_incompatible_problem_is_refused() -> None:
    nlp = LaunchNLP(LaunchProblem(), TranscriptionChoice.RADAU.make(4))
    with pytest.raises(ValueError, match="braking"):
        nlp.bounds(LaunchProblem(braking=False))


def test_parse_objective() -> None:
    # The syntax only; the problem validates what the names and weights mean (one place).
    assert LaunchProblem(objective=parse_objective(None)).objective == DEFAULT_OBJECTIVE
    assert parse_objective("energy") == {"energy": 1.0}
    assert parse_objective("peak_acceleration=1, jerk=0.01") == {"peak_acceleration": 1.0, "jerk": 0.01}
    assert LaunchProblem(objective=parse_objective("peak_acceleration=1,jerk=0.01")).objective == {
        Objective.PEAK_ACCELERATION: 1.0, Objective.JERK: 0.01}
    with pytest.raises(ProblemError, match="expected one of"):
        LaunchProblem(objective=parse_objective("speed=1"))
    with pytest.raises(ProblemError, match="WEIGHT a number"):
        parse_objective("energy=lots")
    with pytest.raises(ProblemError, match="names energy twice"):
        parse_objective("energy,energy=2")


def test_a_negative_smallest_gap_is_refused() -> None:
    # A gap is a distance between a container and its rail: below zero the container would be inside the rail.
    with pytest.raises(ProblemError, match=r"min_gap_m = -0.01: expected a number >= 0") as info:
        LaunchProblem(min_gap_m=-0.01)
    assert info.value.field == "min_gap_m"


def test_all_zero_weights_are_refused_without_a_python_repr() -> None:
    with pytest.raises(ProblemError) as info:
        LaunchProblem(objective={Objective.ENERGY: 0.0})
    assert str(info.value).startswith("objective = {energy=0}: expected at least one weight > 0")
