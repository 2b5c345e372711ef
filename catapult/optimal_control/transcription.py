"""Choosing the transcription: how one interval of a phase becomes finite-dimensional (rockit's second step).

A transcription turns one interval of a :class:`~.phases.Phase` into an :class:`Interval`, two CasADi
Functions of the state ``z`` at the start of the interval, the control ``w`` (constant over the interval),
the helper states ``h`` (collocation states, ``n_helpers`` vectors of ``nz`` stacked), the phase globals
``g`` (``g[0]`` the phase duration), the NLP parameters ``problem_vector`` and the interval's share ``r`` of its phase:

* ``fn(z, w, h, g, problem_vector, r) -> (z_end, eq, c_int)``: the state at the end of the interval, the equality
  residuals the helpers must satisfy (``eq = 0``) and the path constraints at the interval's interior points;
* ``quad(z, w, h, g, problem_vector, r) -> quad``: the integrals of the objective's integrands over the interval (a
  separate function, so that evaluating the objective and its gradient does not evaluate the constraints).

The interval length is ``r g[0]``, ``r = 1 / n`` for a phase of ``n`` equal intervals. ``r`` is an input
rather than a constant so that one compiled stage function serves every ``N`` (:mod:`~.nlp`).
:class:`~.nlp.LaunchNLP` chains the intervals (``z_{k+1} = z_end``) and adds the path constraints at the nodes.

* :class:`MultipleShooting`: ``z_end`` from ``steps`` classical Runge-Kutta steps of the exported function
  (:attr:`Integration.RK4`), or from CVODES (:attr:`Integration.CVODES`, variable step, sensitivities by
  SUNDIALS: accurate but slow with an exact Hessian); no helpers. The path constraints hold at the nodes
  and between them: for RK4 at the midpoint of every step (on the step's dense output, from its four
  stages) and at the ends of the inner steps; for CVODES at a third and two thirds of every interval
  (integrator outputs).
* :class:`DirectCollocation`: Lagrange polynomials of degree ``degree`` through the start and the collocation
  points of :class:`CollocationScheme` (Radau IIA or Gauss-Legendre); the helpers are the states at the
  collocation points and the path constraints hold there too (Radau's last point is the next node).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Protocol

import casadi as ca
import numpy as np

from catapult.contract.enums import coerce
from catapult.optimal_control.errors import ProblemError
from catapult.optimal_control.layouts import PROBLEM_VECTOR
from catapult.optimal_control.phases import Phase

__all__ = ["CollocationScheme", "DirectCollocation", "Integration", "Interval", "MultipleShooting",
           "Transcription", "TranscriptionChoice", "braking_count"]


#: The weights ``b_i(1/2)`` of the classical Runge-Kutta method's continuous extension at the middle of a step,
#: ``z(t + dt/2) ~ z + dt sum_i b_i k_i`` with ``b_1(s) = s - 3 s^2/2 + 2 s^3/3``, ``b_2(s) = b_3(s) = s^2 - 2 s^3/3``,
#: ``b_4(s) = -s^2/2 + 2 s^3/3`` (Hairer, Norsett and Wanner, *Solving Ordinary Differential Equations I*, section
#: II.6: the dense output of order 3, local error O(dt^4), the order of the cubic Hermite interpolant of the step's
#: ends). At ``s = 1`` they are the method's own weights ``(1, 2, 2, 1) / 6``.
RK4_MIDPOINT_WEIGHTS = (5.0 / 24.0, 1.0 / 6.0, 1.0 / 6.0, -1.0 / 24.0)

#: Normalised times inside a CVODES interval where the path constraints hold (besides the nodes).
_CVODES_INTERIOR = (1.0 / 3.0, 2.0 / 3.0)


class Integration(StrEnum):
    """Integrator of :class:`MultipleShooting`.

    Attributes
    ----------
    RK4
        ``steps`` fixed steps of the classical fourth-order Runge-Kutta method per interval.
    CVODES
        SUNDIALS CVODES (BDF, variable step and order) per interval, relative tolerance 1e-8.
    """

    RK4 = "rk4"
    CVODES = "cvodes"


class CollocationScheme(StrEnum):
    """Collocation points of :class:`DirectCollocation` (``casadi.collocation_points``).

    Attributes
    ----------
    RADAU
        Radau IIA: the last point is the end of the interval (order ``2 degree - 1``, stiffly accurate).
    LEGENDRE
        Gauss-Legendre: interior points only (order ``2 degree``).
    """

    RADAU = "radau"
    LEGENDRE = "legendre"


@dataclass(frozen=True)
class Interval:
    """One transcribed interval (see the module docstring for ``fn``).

    Attributes
    ----------
    fn : casadi.Function
        ``(z, w, h, g, problem_vector, r) -> (z_end, eq, c_int)``.
    quad : casadi.Function
        ``(z, w, h, g, problem_vector, r) -> quad``.
    n_helpers : int
        Helper state vectors per interval.
    helper_tau : tuple of float
        Normalised time in ``(0, 1]`` of each helper within the interval.
    interior_tau : tuple of float
        Normalised time of each interior point where the path constraints hold.
    symbolic : bool
        True when ``fn`` is an SX function (its stage's derivatives are then built symbolically and compiled,
        :mod:`~.derivatives`; an MX one, with an integrator inside, stays on the virtual machine).
    ends_on_last_helper : bool
        ``z_end`` is the last helper itself (Radau collocation: its last point is the interval's end), so the
        next node can be that very variable (:class:`~.nlp.LaunchNLP` shares it).
    """

    fn: ca.Function
    quad: ca.Function
    n_helpers: int
    helper_tau: tuple[float, ...]
    interior_tau: tuple[float, ...]
    symbolic: bool
    ends_on_last_helper: bool = False


class Transcription(Protocol):
    """What :class:`~.nlp.LaunchNLP` needs of a transcription."""

    N: int
    braking_intervals: int | None

    def interval(self, phase: Phase, *, braking: bool = False) -> Interval:
        """One interval of ``phase`` (``braking``: the braking phase).

        Parameters
        ----------
        phase : Phase
            The phase to transcribe.
        braking : bool
            Whether it is the braking phase.
        """
        ...

    def describe(self) -> str:
        """One line for reports."""
        ...


def _count(name: str, value: object, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ProblemError(f"{name} = {value!r}: expected an integer >= {low}", field=name)
    return value


def braking_count(transcription: Transcription) -> int:
    """Intervals of the braking phase of ``transcription``.

    Parameters
    ----------
    transcription : Transcription
        The transcription.
    """
    assert transcription.braking_intervals is not None
    return transcription.braking_intervals


def _symbols(phase: Phase, n_helpers: int) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX, ca.SX, ca.SX]:
    return (ca.SX.sym("z", phase.nz), ca.SX.sym("w", phase.nw), ca.SX.sym("h", phase.nz * n_helpers),
            ca.SX.sym("g", phase.ng), PROBLEM_VECTOR.casadi_sym(ca.SX), ca.SX.sym("r"))


_NAMES = ["z", "w", "h", "g", "problem_vector", "r"]


@dataclass(frozen=True)
class MultipleShooting:
    """Multiple shooting: the state at every node is a decision variable, integrated to the next node.

    Attributes
    ----------
    N : int
        Intervals of the powered phase.
    braking_intervals : int or None
        Intervals of the braking phase (``max(16, N // 2)`` when None).
    integration : Integration
        Integrator over one interval.
    steps : int
        Runge-Kutta steps per interval of the powered phase (``Integration.RK4``).
    braking_steps : int
        Runge-Kutta steps per interval of the braking phase. An explicit step must stay within the stability
        limit (``omega h < 2.8``) of the cart alone's 40-60 rad/s heave mode over a braking of up to ~1.4 s
        (the gentlest braking uses all the track that is left): 16 intervals of 2 steps do.
    """

    N: int = 50
    braking_intervals: int | None = None
    integration: Integration = Integration.RK4
    steps: int = 1
    braking_steps: int = 2

    def __post_init__(self) -> None:
        _count("N", self.N, 2)
        if self.braking_intervals is None:
            object.__setattr__(self, "braking_intervals", max(16, self.N // 2))
        _count("braking_intervals", self.braking_intervals, 2)
        _count("steps", self.steps, 1)
        _count("braking_steps", self.braking_steps, 1)
        object.__setattr__(self, "integration", coerce(Integration, self.integration, field="integration",
                                                       error=ProblemError))

    def describe(self) -> str:
        """One line for reports."""
        detail = f"RK4 x {self.steps}" if self.integration is Integration.RK4 else "CVODES"
        return f"multiple shooting ({detail}), N = {self.N}"

    def interval(self, phase: Phase, *, braking: bool = False) -> Interval:
        """One interval of ``phase``.

        Parameters
        ----------
        phase : Phase
            The phase.
        braking : bool
            Whether it is the braking phase (``braking_steps`` Runge-Kutta steps instead of ``steps``).
        """
        if self.integration is Integration.CVODES:
            return self._cvodes(phase)
        steps = self.braking_steps if braking else self.steps
        z, w, h, g, problem_vector, r = _symbols(phase, 0)
        dt = r * g[0] / steps

        def f(state: ca.SX) -> ca.SX:
            z_part = state[: phase.nz]
            return ca.vertcat(phase.rhs(z_part, w, problem_vector), phase.integrand(z_part, w, problem_vector))

        s = ca.vertcat(z, ca.SX.zeros(phase.n_integrands))
        c_int, tau = [], []
        for step in range(steps):
            k1 = f(s)
            k2 = f(s + dt / 2 * k1)
            k3 = f(s + dt / 2 * k2)
            k4 = f(s + dt * k3)
            end = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            # Path constraints between the nodes: at the midpoint of every step, on the step's own dense output
            # (:data:`RK4_MIDPOINT_WEIGHTS`, from its four stages: no fifth evaluation of the model), and at the
            # end of every step but the last (that one is the next node).
            mid = s + dt * sum(b * k for b, k in zip(RK4_MIDPOINT_WEIGHTS, (k1, k2, k3, k4), strict=True))
            c_int.append(phase.path(mid[: phase.nz], g, problem_vector))
            tau.append((step + 0.5) / steps)
            if step < steps - 1:
                c_int.append(phase.path(end[: phase.nz], g, problem_vector))
                tau.append((step + 1.0) / steps)
            s = end
        fn = ca.Function(
            f"{phase.name}_ms",
            [z, w, h, g, problem_vector, r],
            [s[: phase.nz], ca.SX(0, 1), ca.vertcat(*c_int)],
            _NAMES,
            ["z_end", "eq", "c_int"],
        )
        quad = ca.Function(f"{phase.name}_ms_quad", [z, w, h, g, problem_vector, r], [s[phase.nz :]], _NAMES, ["quad"])
        return Interval(fn, quad, 0, (), tuple(tau), True)

    def _cvodes(self, phase: Phase) -> Interval:
        z, w, h, g, problem_vector, r = _symbols(phase, 0)
        dt = ca.SX.sym("dt")  # the interval length
        par = ca.vertcat(w, dt, problem_vector)
        dae = {
            "x": z,
            "p": par,
            "ode": dt * phase.rhs(z, w, problem_vector),
            "quad": dt * phase.integrand(z, w, problem_vector),
        }
        # Output at the interior points too, where the path constraints hold between the nodes.
        grid = [*_CVODES_INTERIOR, 1.0]
        integrator = ca.integrator(f"{phase.name}_cvodes", "cvodes", dae, 0.0, grid, {"abstol": 1e-10, "reltol": 1e-8})
        zm, wm, hm, gm, qm, rm = (
            ca.MX.sym(name, s.sparsity()) for name, s in zip(_NAMES, (z, w, h, g, problem_vector, r), strict=True)
        )
        res = integrator(x0=zm, p=ca.vertcat(wm, rm * gm[0], qm))
        xf = res["xf"]
        c_int = ca.vertcat(*[phase.path(xf[:, j], gm, qm) for j in range(len(_CVODES_INTERIOR))])
        fn = ca.Function(
            f"{phase.name}_ms_cvodes",
            [zm, wm, hm, gm, qm, rm],
            [xf[:, -1], ca.MX(0, 1), c_int],
            _NAMES,
            ["z_end", "eq", "c_int"],
        )
        quad = ca.Function(
            f"{phase.name}_ms_cvodes_quad", [zm, wm, hm, gm, qm, rm], [res["qf"][:, -1]], _NAMES, ["quad"]
        )
        return Interval(fn, quad, 0, (), _CVODES_INTERIOR, False)


@dataclass(frozen=True)
class DirectCollocation:
    """Direct collocation: polynomial state on each interval, collocation equations as constraints.

    Attributes
    ----------
    N : int
        Intervals of the powered phase.
    degree : int
        Collocation points per interval (degree of the state polynomial), 1 to 9.
    scheme : CollocationScheme
        Radau IIA or Gauss-Legendre points.
    braking_intervals : int or None
        Intervals of the braking phase (``max(5, N // 4)`` when None: the collocation methods are A-stable).
    """

    N: int = 50
    degree: int = 3
    scheme: CollocationScheme = CollocationScheme.RADAU
    braking_intervals: int | None = None

    def __post_init__(self) -> None:
        _count("N", self.N, 2)
        if self.braking_intervals is None:
            object.__setattr__(self, "braking_intervals", max(5, self.N // 4))
        _count("braking_intervals", self.braking_intervals, 2)
        if _count("degree", self.degree, 1) > 9:
            raise ProblemError(f"degree = {self.degree!r}: expected an integer in [1, 9]", field="degree")
        object.__setattr__(self, "scheme", coerce(CollocationScheme, self.scheme, field="scheme", error=ProblemError))

    def describe(self) -> str:
        """One line for reports."""
        return f"direct collocation ({self.scheme.value}, degree {self.degree}), N = {self.N}"

    def interval(self, phase: Phase, *, braking: bool = False) -> Interval:
        """One interval of ``phase``.

        Parameters
        ----------
        phase : Phase
            The phase.
        braking : bool
            Whether it is the braking phase (no difference for collocation, which is A-stable).
        """
        d = self.degree
        tau = [float(t) for t in ca.collocation_points(d, self.scheme.value)]
        c, dvec, b = (np.array(m, dtype=float) for m in ca.collocation_coeff(tau))
        z, w, h, g, problem_vector, r = _symbols(phase, d)
        helpers = ca.reshape(h, phase.nz, d)
        points = ca.horzcat(z, helpers)
        dt = r * g[0]
        slopes = ca.mtimes(points, ca.DM(c))  # d/dtau of the polynomial at the collocation points
        eq, quad, c_int = [], ca.SX.zeros(phase.n_integrands), []
        interior = [j for j in range(d) if tau[j] < 1.0 - 1e-12]
        for j in range(d):
            zj = helpers[:, j]
            eq.append(dt * phase.rhs(zj, w, problem_vector) - slopes[:, j])
            quad += dt * float(b.ravel()[j]) * phase.integrand(zj, w, problem_vector)
            if j in interior:
                c_int.append(phase.path(zj, g, problem_vector))
        z_end = ca.mtimes(points, ca.DM(dvec.ravel()))
        fn = ca.Function(
            f"{phase.name}_dc",
            [z, w, h, g, problem_vector, r],
            [z_end, ca.vertcat(*eq), ca.vertcat(*c_int)],
            _NAMES,
            ["z_end", "eq", "c_int"],
        )
        quad_fn = ca.Function(f"{phase.name}_dc_quad", [z, w, h, g, problem_vector, r], [quad], _NAMES, ["quad"])
        last = np.zeros(d + 1)
        last[-1] = 1.0
        return Interval(
            fn,
            quad_fn,
            d,
            tuple(tau),
            tuple(tau[j] for j in interior),
            True,
            ends_on_last_helper=bool(np.array_equal(dvec.ravel(), last)),
        )


class TranscriptionChoice(StrEnum):
    """Named transcriptions (the CLI's ``--transcription``).

    Attributes
    ----------
    RADAU
        :class:`DirectCollocation`, Radau IIA points.
    LEGENDRE
        :class:`DirectCollocation`, Gauss-Legendre points.
    MULTIPLE_SHOOTING
        :class:`MultipleShooting` with classical Runge-Kutta steps.
    CVODES
        :class:`MultipleShooting` with CVODES.
    """

    RADAU = "radau"
    LEGENDRE = "legendre"
    MULTIPLE_SHOOTING = "multiple-shooting"
    CVODES = "cvodes"

    def make(self, N: int, *, degree: int = 3, steps: int = 1) -> DirectCollocation | MultipleShooting:
        """The transcription with ``N`` powered intervals.

        Parameters
        ----------
        N : int
            Intervals of the powered phase.
        degree : int
            Collocation degree (collocation only).
        steps : int
            Runge-Kutta steps per powered interval (RK4 multiple shooting only).
        """
        if self is TranscriptionChoice.RADAU:
            return DirectCollocation(N=N, degree=degree, scheme=CollocationScheme.RADAU)
        if self is TranscriptionChoice.LEGENDRE:
            return DirectCollocation(N=N, degree=degree, scheme=CollocationScheme.LEGENDRE)
        if self is TranscriptionChoice.MULTIPLE_SHOOTING:
            return MultipleShooting(N=N, steps=steps)
        return MultipleShooting(N=N, integration=Integration.CVODES)
