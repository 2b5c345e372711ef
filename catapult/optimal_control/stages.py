"""The stages of the launch NLP: the functions of one interval and of a phase's end node, and their inputs.

Every stage of :class:`~.nlp.LaunchNLP` (a powered interval, the release node, a braking interval, the stop node)
is one :class:`~.derivatives.StageFamily` over ``(X, U, problem_vector, c)``: its scaled rows ``R`` and its part of
the objective, built here from a phase (:mod:`~.phases`: its records' rows, its terms) and, for an interval, the
transcription's :class:`~.transcription.Interval`. ``c`` holds the stage's constants (the scales of ``X`` and
``U`` and the interval's share of its phase) as an input, so the functions, and their compiled libraries, are the
same for every ``N`` and every problem; the NLP feeds it from its parameters (:func:`stage_constants`: a solve's
:class:`~.decision.Scales`). The assembly of the stages into the NLP's rows is :mod:`~.rows`'.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from catapult.optimal_control.constraints import Constraint
from catapult.optimal_control.derivatives import StageFamily
from catapult.optimal_control.layouts import INTEGRANDS, TERMINAL, PhaseName
from catapult.optimal_control.phases import Phase
from catapult.optimal_control.problem import PROBLEM_VECTOR, Objective
from catapult.optimal_control.transcription import Interval

__all__ = ["interval_stage", "node_records", "node_rows", "regularization", "signs", "stage_constants", "take",
           "terminal_stage", "weight"]


def weight(problem_vector: ca.SX | ca.MX, objective: Objective) -> ca.SX | ca.MX:
    """The weight of the objective term ``objective`` in ``problem_vector`` (:data:`~.problem.PROBLEM_VECTOR`).

    Parameters
    ----------
    problem_vector : casadi.SX or casadi.MX
        The problem's vector.
    objective : Objective
        The term.
    """
    return problem_vector[PROBLEM_VECTOR.index(f"weight.{objective.value}")]


def regularization(problem_vector: ca.SX | ca.MX) -> ca.SX | ca.MX:
    """The weight of the braking regularisation in ``problem_vector``.

    Parameters
    ----------
    problem_vector : casadi.SX or casadi.MX
        The problem's vector.
    """
    return problem_vector[PROBLEM_VECTOR.index("braking_regularization")]


def take(w: ca.MX, index: np.ndarray) -> ca.MX:
    """The entries ``index`` of ``w`` as a column (``0 x 1`` for none).

    Parameters
    ----------
    w : casadi.MX
        A column.
    index : numpy.ndarray
        Integer positions.
    """
    return w[np.asarray(index, dtype=int).tolist()] if np.size(index) else ca.MX(0, 1)


def signs(n_rows: int, n_pred: int) -> np.ndarray:
    """How a stage's rows enter ``g``: the first ``n_pred`` (``pred``, in ``X_{k+1} - pred``) negated.

    Parameters
    ----------
    n_rows, n_pred : int
        The stage's rows, and how many of them are ``pred``.
    """
    return np.concatenate([-np.ones(n_pred), np.ones(n_rows - n_pred)])


def _scale_of(records: tuple[Constraint, ...]) -> np.ndarray:
    return np.array([r.scale for r in records], dtype=float).reshape(-1)


def node_records(phase: Phase) -> tuple[Constraint, ...]:
    """The records of a node's rows, in order: the path constraints, then the node-only ones.

    Parameters
    ----------
    phase : Phase
        The phase.
    """
    return (*phase.path_rows, *phase.node_rows)


def node_rows(phase: Phase, z: ca.SX, g: ca.SX, problem_vector: ca.SX) -> ca.SX:
    """The scaled constraints of a node: the path constraints, then the node-only ones.

    Parameters
    ----------
    phase : Phase
        The phase.
    z, g : casadi.SX
        The node's state and the phase globals (physical).
    problem_vector : casadi.SX
        The problem's vector.
    """
    scale = _scale_of(node_records(phase))
    return ca.vertcat(phase.path(z, g, problem_vector), phase.node_path(z, g, problem_vector)) / ca.DM(scale)


def stage_constants(scales: ca.MX, *parts: np.ndarray | float) -> ca.MX:
    """The constants input ``c`` of a stage function: the parts stacked, an integer array the entries of the
    NLP's ``scales`` (the scales' part of its parameters) at those positions, a float itself.

    Parameters
    ----------
    scales : casadi.MX
        The scales' part of the NLP's parameters.
    *parts : numpy.ndarray or float
        Positions in ``scales``, or numbers.
    """
    return ca.vertcat(*(take(scales, part) if isinstance(part, np.ndarray) else ca.MX(float(part))
                        for part in parts))


def interval_stage(phase: Phase, interval: Interval, sx: np.ndarray, su: np.ndarray, *,
                   differentiable: bool) -> tuple[StageFamily, ca.Function]:
    """The family of one interval (rows ``R = [pred, eq, c_node, c_int]``, scaled) and its
    ``(X, U, problem_vector, c) -> quad`` (the integrals, for the NLP's objective terms).

    ``c = [sx, su, r]`` (:func:`stage_constants`): the scales of ``X`` and ``U`` and the interval's share
    of its phase, an input (not differentiated) rather than constants, so that the functions, and their
    compiled library, are the same for every ``N`` and every problem; in the NLP the scales come from its
    parameters (:meth:`~.nlp.LaunchNLP.parameters`), a solve's.

    Parameters
    ----------
    phase : Phase
        The phase of the interval.
    interval : Interval
        The transcription's interval.
    sx, su : numpy.ndarray
        The scales of ``X`` and ``U`` (their sizes are used).
    differentiable : bool
        CasADi differentiates the stage function itself (:meth:`~.derivatives.StageFamily.build`).
    """
    sym = ca.SX if interval.symbolic else ca.MX
    xs, us = sym.sym("X", sx.size), sym.sym("U", su.size)
    problem_vector = sym.sym("problem_vector", PROBLEM_VECTOR.size)
    c = sym.sym("c", sx.size + su.size + 1)
    sxs, sus, r = c[: sx.size], c[sx.size: sx.size + su.size], c[-1]
    x, u = xs * sxs, us * sus
    z, g, w, h = x[: phase.nz], x[phase.nz:], u[: phase.nw], u[phase.nw:]
    z_end, eq, c_int = interval.fn(z, w, h, g, problem_vector, r)
    path_scale = _scale_of(phase.path_rows)
    rows = ca.vertcat(ca.vertcat(z_end, g) / sxs, eq / ca.repmat(sxs[: phase.nz], interval.n_helpers, 1),
                      node_rows(phase, z, g, problem_vector),
                      c_int / ca.DM(np.tile(path_scale, len(interval.interior_tau))))
    quad = interval.quad(z, w, h, g, problem_vector, r)
    if phase.name is PhaseName.POWERED:
        objective = weight(problem_vector, Objective.ENERGY) * quad[INTEGRANDS.index("energy_rate_kW")] \
            + weight(problem_vector, Objective.JERK) * quad[INTEGRANDS.index("thrust_rate_sq")]
    else:  # the braking regularisation: int (2 B / B_max)^2 dt
        objective = regularization(problem_vector) * quad[INTEGRANDS.index("braking_effort")]
    for i, term in enumerate(phase.terms):  # the user's terms, after the integrands of INTEGRANDS
        objective += term.weight * quad[INTEGRANDS.size + i]
    family = StageFamily.build(f"{phase.name}_stage", xs, us, problem_vector, c, rows, objective,
                               differentiable=differentiable)
    quad_fn = ca.Function(f"{phase.name}_stage_quad", [xs, us, problem_vector, c], [quad],
                          ["X", "U", "problem_vector", "c"], ["quad"])
    return family, quad_fn


def terminal_stage(phase: Phase, sx: np.ndarray, carried: int, *,
                   differentiable: bool) -> tuple[StageFamily, ca.Function]:
    """The family of the release (``carried > 0``: into braking) or stop node (rows ``[pred, c_node, c_term]``)
    and its ``(X, U, problem_vector, c) -> term`` (unscaled terminal values, for the NLP's objective terms).

    ``c = [sx]``, and when it carries the state into the braking phase the braking phase's state scales too
    (see :func:`interval_stage`); its ``U`` is then ``T_b``.

    Parameters
    ----------
    phase : Phase
        The phase that ends here.
    sx : numpy.ndarray
        The scales of ``X`` (its size is used).
    carried : int
        The states carried into the braking phase (the braking phase's ``nz``; 0 at the stop node, or without
        braking).
    differentiable : bool
        CasADi differentiates the stage function itself.
    """
    nb = carried + 1 if carried else 0
    xs, us, problem_vector = (
        ca.SX.sym("X", sx.size),
        ca.SX.sym("U", 1 if carried else 0),
        ca.SX.sym("problem_vector", PROBLEM_VECTOR.size),
    )
    c = ca.SX.sym("c", sx.size + nb)
    x = xs * c[: sx.size]
    z, g = x[: phase.nz], x[phase.nz :]
    term = phase.terminal(z, problem_vector)
    end_scale = ca.DM(_scale_of(phase.end_rows))
    pred, objective = ca.SX(0, 1), ca.SX(1, 1)
    if phase.name is PhaseName.POWERED:
        objective = weight(problem_vector, Objective.POWERED_LENGTH) * term[TERMINAL.index("distance_m")]
    if carried:  # the cart's state and T_b (the release stage's control) start the braking phase
        pred = ca.vertcat(z[: nb - 1] / c[sx.size : sx.size + nb - 1], us[0])
        objective += regularization(problem_vector) * us[0] * c[-1]  # the braking regularisation's T_b
    end = phase.end(z, g, problem_vector) / end_scale
    rows = ca.vertcat(pred, node_rows(phase, z, g, problem_vector), end)
    family = StageFamily.build(f"{phase.name}_end", xs, us, problem_vector, c, rows, objective,
                               differentiable=differentiable)
    term_fn = ca.Function(
        f"{phase.name}_end_term", [xs, us, problem_vector, c], [term], ["X", "U", "problem_vector", "c"], ["term"]
    )
    return family, term_fn
