"""A structure-exploiting SQP: CasADi's ``sqpmethod`` with HPIPM's Riccati-structured QP solver.

The multiple-shooting NLP in its stage-wise layout (:attr:`~.nlp.LaunchNLP.structure`: stage ``k`` holds
``v_k = [X_k, U_k]``, its rows are the gap-closing rows to ``X_{k+1}`` then its own rows) is an optimal
control problem in the form HPIPM solves by a Riccati recursion, stage by stage, in time linear in the number
of stages. Each SQP iteration builds one such QP from the NLP's derivatives assembled from its stages
(:class:`~.derivatives.Assembly`: the constraint Jacobian, the objective gradient and the Lagrangian Hessian),
and HPIPM is told the stage sizes ``N``, ``nx``, ``nu``, ``ng``.

The QP needs a positive definite Hessian; the Lagrangian's is indefinite (the levitation law, the 6-DOF
coupling). In multiple shooting it is block diagonal: a stage's rows and objective depend on ``v_k`` only and
the gap-closing rows are linear in ``X_{k+1}``, so no second derivative couples two stages
(:class:`BlockConvexifiedHessian` checks it on the sparsity). Each diagonal block is made positive definite
on its own by clipping its eigenvalues from below at :data:`HESSIAN_MARGIN` (:class:`BlockConvexifiedHessian`),
which keeps the block structure HPIPM needs. (``sqpmethod``'s own ``convexify_strategy`` works on the whole
Hessian and stops with an internal error on this NLP.)

Globalisation: ``sqpmethod``'s backtracking line search on the l1 merit function (``max_iter_ls`` steps,
:data:`SQP_OPTIONS`), which takes the cold start from the constant-acceleration guess to the optimum, the
braking phase included. Collocation is refused (:func:`check_transcription`): its helper states would be
controls and its collocation equations general rows of every stage's QP, which this solver is not set up for.
Its iterations call :class:`~.progress.IterationMonitor`, as IPOPT's do: the progress lines and a sweep's iteration
budget (:mod:`~.progress`) reach it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca
import numpy as np

from catapult.optimal_control.errors import ProblemError
from catapult.optimal_control.nlp import LaunchNLP
from catapult.optimal_control.progress import IterationMonitor
from catapult.optimal_control.transcription import MultipleShooting, Transcription

__all__ = ["DUAL_TOLERANCE_FACTOR", "HESSIAN_MARGIN", "HPIPM_OPTIONS", "SQP_MAX_ITERATIONS", "SQP_OPTIONS",
           "BlockConvexifiedHessian", "check_structured", "check_transcription", "qp_options", "sqp_functions",
           "sqp_options"]

#: Smallest eigenvalue of every stage block of the QP's Hessian (scaled variables). Small against every
#: curvature the Lagrangian has: the braking stages' blocks are nearly flat (their objective is the small
#: braking regularisation), and a margin of the order of their curvature makes each step there a proximal
#: step, which converges only linearly; large enough for HPIPM's factorisations.
HESSIAN_MARGIN = 1e-8

#: The SQP's dual tolerance (``tol_du``) is this times :attr:`~.solver.Solver.tolerance`: ``sqpmethod`` measures
#: the unscaled largest entry of the Lagrangian's gradient, in which HPIPM's own residual tolerance (1e-8)
#: leaves a floor of about 1e-8 (IPOPT scales its dual infeasibility by the size of the multipliers instead).
DUAL_TOLERANCE_FACTOR = 100.0

#: HPIPM's settings: ``robust`` mode; residual tolerances 1e-8 on the stationarity, the equality and the
#: inequality rows (tighter ones end at the iteration limit on this NLP, each QP then costing the full 50
#: iterations) and 1e-7 on the complementarity: at 1e-8 the QP of the cold start's first iterates ran to the
#: limit of 50 interior-point iterations (104 ms), at 1e-7 it converges in 17 (28 ms), and the SQP's optimum and
#: its iteration counts are unchanged (``benchmarks/README.md``, "The QP's tolerances"). The initial barrier
#: parameter ``mu0`` is 1 (the mode's own is 100): the QPs near an optimum, which are most of a warm re-solve's and
#: all but the first of a cold one's, take 9 interior-point iterations instead of 10-11 (the first, at the
#: constant-acceleration guess, 18 instead of 17). On the quiet machine (min of 7, two alternating runs each) the
#: warm re-solve took 0.190 s against 0.201 s and the real-time feedback 0.020 s against 0.022 s, the cold solve
#: the same (0.238-0.250 s against 0.239-0.244 s); the optimum moved by 2e-9 relative (``benchmarks/README.md``,
#: session 9).
HPIPM_OPTIONS: dict[str, Any] = {"mode": "robust", "iter_max": 50, "res_g_max": 1e-8, "res_b_max": 1e-8,
                                 "res_d_max": 1e-8, "res_m_max": 1e-7, "mu0": 1.0}

#: ``sqpmethod``'s globalisation: a backtracking line search on the l1 merit function, up to 3 halvings.
SQP_OPTIONS: dict[str, Any] = {"max_iter_ls": 3}

#: The SQP's iteration limit unless ``Solver.max_iterations`` sets one: it converges in about 5 iterations from the
#: constant-acceleration guess and in 2-4 from a neighbouring optimum, so a solve past this is not converging (a
#: target or bound that cannot hold, where each QP is infeasible and the iterates crawl: 15 iterations reduced
#: the violation of a 20 mm smallest gap from 12 to 11), and stopping sooner reports it sooner.
SQP_MAX_ITERATIONS = 100

#: Every convexified Hessian built in this process: CasADi holds only a reference, so the callback must
#: outlive the solvers built on it.
_LIVE: list[BlockConvexifiedHessian] = []


def check_transcription(transcription: Transcription) -> None:
    """Raise :class:`ProblemError` (field ``solver``) unless ``transcription`` is multiple shooting.

    Parameters
    ----------
    transcription : Transcription
        The transcription of the NLP the SQP is to solve.
    """
    if not isinstance(transcription, MultipleShooting):
        raise ProblemError(f"solver = 'sqp' with {transcription.describe()}: the SQP solves the multiple-shooting "
                           "NLP only (transcription 'multiple-shooting'); use ipopt or fatrop for collocation",
                           field="solver")


class BlockConvexifiedHessian(ca.Callback):
    """``(x, p, lam_f, lam_g) -> H``: the Lagrangian Hessian with each stage block made positive definite.

    Every diagonal block ``B_k`` of the stages (sizes ``nx_k + nu_k`` in order) is replaced by
    ``V max(Lambda, margin) V'`` from its eigendecomposition ``B_k = V Lambda V'``: positive definite, equal to
    ``B_k`` where it already is (every eigenvalue at least ``margin``). The output is the full symmetric
    matrix, dense blocks on the diagonal and zero elsewhere (HPIPM's stage-wise Hessian).

    Parameters
    ----------
    hess_lag : casadi.Function
        ``(x, p, lam_f, lam_g) -> hess``, the upper triangle of the Lagrangian's Hessian
        (:meth:`~.derivatives.Assembly.hess_lag`).
    block_sizes : sequence of int
        The sizes of the stage blocks, in the order of ``x``; they add up to its size.
    margin : float
        Smallest eigenvalue of a block after clipping.
    name : str
        The Function's name.

    Attributes
    ----------
    clipped : int
        Eigenvalues raised to ``margin`` at the last evaluation (all blocks).

    Raises
    ------
    ValueError
        When a nonzero of the Hessian couples two stages (the NLP is not stage-wise).
    """

    def __init__(self, hess_lag: ca.Function, block_sizes: Sequence[int], margin: float = HESSIAN_MARGIN,
                 name: str = "nlp_hess_l_convexified") -> None:
        ca.Callback.__init__(self)
        self.hess_lag, self.margin = hess_lag, float(margin)
        sizes = np.asarray(block_sizes, dtype=int)
        offsets = np.concatenate([[0], np.cumsum(sizes)])
        n = int(hess_lag.sparsity_in(0).nnz())
        if offsets[-1] != n:
            raise ValueError(f"the stage blocks cover {offsets[-1]} variables: expected {n}")
        sparsity = hess_lag.sparsity_out(0)
        rows, cols = (np.asarray(a, dtype=int) for a in sparsity.get_triplet())
        block = np.searchsorted(offsets, rows, side="right") - 1
        if np.any(block != np.searchsorted(offsets, cols, side="right") - 1):
            raise ValueError("the Lagrangian Hessian couples two stages: it is not block diagonal in the stages")
        self._sizes = sizes
        # the blocks grouped by size, so that each group's eigendecompositions are one batched call; a block's
        # place within its group, and for each group the Hessian's nonzeros in it (index, block, row, column)
        self._groups = {int(s): np.flatnonzero(sizes == s) for s in np.unique(sizes) if s > 0}
        self._slot = np.zeros(sizes.size, dtype=int)
        for ix in self._groups.values():
            self._slot[ix] = np.arange(ix.size)
        self._entries = {}
        for s in self._groups:
            mine = np.flatnonzero(sizes[block] == s)
            self._entries[s] = (mine, self._slot[block[mine]], rows[mine] - offsets[block[mine]],
                                cols[mine] - offsets[block[mine]])
        self._out = ca.diagcat(*[ca.DM.ones(int(s), int(s)) for s in sizes]).sparsity()
        # where each group's blocks go in the output's nonzeros (block by block, each block column-major)
        starts = np.concatenate([[0], np.cumsum(sizes**2)])
        self._places = {s: starts[ix][:, None] + np.arange(s * s) for s, ix in self._groups.items()}
        # hess_lag evaluated through its buffer interface into _values (no DM in between)
        self._inner, self._inner_eval = hess_lag.buffer()
        self._values = np.zeros(int(sparsity.nnz()))
        self._inner.set_res(0, memoryview(self._values))
        self.clipped = 0
        self.construct(name, {})
        _LIVE.append(self)

    # -- the casadi.Callback protocol: the inputs of hess_lag, one output

    def get_n_in(self) -> int:
        """Four inputs, those of ``hess_lag``."""
        return 4

    def get_n_out(self) -> int:
        """One output, the Hessian."""
        return 1

    def get_name_in(self, i: int) -> str:
        """``x``, ``p``, ``lam_f``, ``lam_g``.

        Parameters
        ----------
        i : int
            Input index.
        """
        return ("x", "p", "lam_f", "lam_g")[i]

    def get_name_out(self, i: int) -> str:
        """``hess``.

        Parameters
        ----------
        i : int
            Output index.
        """
        return "hess"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        """The sparsity of ``hess_lag``'s input ``i``.

        Parameters
        ----------
        i : int
            Input index.
        """
        return self.hess_lag.sparsity_in(i)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        """The dense stage blocks on the diagonal.

        Parameters
        ----------
        i : int
            Output index.
        """
        return self._out

    def has_eval_buffer(self) -> bool:
        """Evaluate on the raw nonzero buffers (:meth:`eval_buffer`), without DM conversions."""
        return True

    def eval_buffer(self, arg: tuple, res: tuple) -> int:
        """The convexified Hessian at ``arg`` into ``res``.

        Parameters
        ----------
        arg : tuple of memoryview
            The nonzeros of ``x``, ``p``, ``lam_f``, ``lam_g``.
        res : tuple of memoryview
            The nonzeros of the output (the stage blocks, each column-major), written here.
        """
        for i, view in enumerate(arg):
            self._inner.set_arg(i, view)
        self._inner_eval()
        self.clipped = self._convexify(self._values, np.frombuffer(res[0], dtype=np.float64))
        return 0

    def eval(self, arg: list) -> list:
        """The convexified Hessian at ``arg`` (the DM interface, for symbolic and debugging calls).

        Parameters
        ----------
        arg : list
            ``[x, p, lam_f, lam_g]`` (numbers).
        """
        out = np.zeros(self._out.nnz())
        self.clipped = self._convexify(np.asarray(ca.DM(self.hess_lag(*arg)).nonzeros(), dtype=float), out)
        return [ca.DM(self._out, out)]

    def _convexify(self, values: np.ndarray, out: np.ndarray) -> int:
        """Write the clipped stage blocks of the Hessian with upper-triangle nonzeros ``values`` into ``out``;
        return how many eigenvalues were raised to the margin."""
        clipped = 0
        for s, ix in self._groups.items():
            mine, k, r, c = self._entries[s]
            B = np.zeros((ix.size, s, s))
            B[k, r, c] = values[mine]
            B[k, c, r] = values[mine]  # the lower triangle (the diagonal twice, the same value)
            lam, V = np.linalg.eigh(B)
            low = lam < self.margin
            clipped += int(np.count_nonzero(low))
            hit = np.flatnonzero(low.any(axis=1))  # only the blocks with an eigenvalue below the margin change
            if hit.size:
                Vh = V[hit]
                B[hit] = (Vh * np.maximum(lam[hit], self.margin)[:, None, :]) @ np.swapaxes(Vh, 1, 2)
            out[self._places[s]] = np.swapaxes(B, 1, 2).reshape(ix.size, s * s)  # each block column-major
        return clipped


def check_structured(nlp: LaunchNLP) -> None:
    """Raise :class:`ProblemError` (field ``solver``) unless ``nlp`` is a multiple-shooting NLP in the stage-wise
    layout with assembled derivatives (what the SQP and its QPs need).

    Parameters
    ----------
    nlp : LaunchNLP
        The NLP.
    """
    check_transcription(nlp.transcription)
    if nlp.structure is None or not nlp.assembled:
        raise ProblemError("solver = 'sqp': the NLP needs its stage-wise layout and its assembled derivatives "
                           "(LaunchNLP(..., assembled=True) with multiple shooting)", field="solver")


def sqp_functions(nlp: LaunchNLP, margin: float = HESSIAN_MARGIN) -> tuple[ca.Function, BlockConvexifiedHessian]:
    """The SQP's derivatives of ``nlp``: ``(x, p) -> (f, grad_f, g, jac_g)`` and the convexified Hessian.

    Parameters
    ----------
    nlp : LaunchNLP
        A multiple-shooting NLP in the stage-wise layout with assembled derivatives.
    margin : float
        Smallest eigenvalue of a stage block of the Hessian (:data:`HESSIAN_MARGIN`).
    """
    check_structured(nlp)
    structure, derivatives = nlp.structure, nlp.derivative_options()
    w, p = nlp.nlp["x"], nlp.nlp["p"]
    f, grad = derivatives["grad_f"](w, p)
    g, jac = derivatives["jac_g"](w, p)
    jac_fg = ca.Function("nlp_jac_fg", [w, p], [f, grad, g, jac], ["x", "p"], ["f", "grad", "g", "jac"])
    hessian = BlockConvexifiedHessian(derivatives["hess_lag"],
                                      [a + b for a, b in zip(structure["nx"], structure["nu"], strict=True)], margin)
    return jac_fg, hessian


def qp_options(nlp: LaunchNLP, hpipm: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The ``casadi.conic`` options of HPIPM on the QPs of ``nlp``: its stage sizes and :data:`HPIPM_OPTIONS`
    (updated by ``hpipm``).

    Parameters
    ----------
    nlp : LaunchNLP
        A multiple-shooting NLP in the stage-wise layout.
    hpipm : mapping, optional
        HPIPM options that replace the defaults.
    """
    return {"error_on_fail": False, "print_time": False, **nlp.structure, "hpipm": {**HPIPM_OPTIONS, **(hpipm or {})}}


def sqp_options(nlp: LaunchNLP, *, tolerance: float, max_iterations: int, verbose: bool,
                options: Mapping[str, Any]) -> dict[str, Any]:
    """The ``casadi.nlpsol`` options of ``sqpmethod`` with HPIPM on ``nlp``.

    Parameters
    ----------
    nlp : LaunchNLP
        A multiple-shooting NLP in the stage-wise layout with assembled derivatives.
    tolerance : float
        ``tol_pr`` (scaled NLP); ``tol_du`` is :data:`DUAL_TOLERANCE_FACTOR` times it.
    max_iterations : int
        SQP iterations at most.
    verbose : bool
        Print the SQP iterations.
    options : mapping
        Further ``sqpmethod`` options, applied last (``"hpipm"`` updates :data:`HPIPM_OPTIONS`,
        ``"hessian_margin"`` replaces :data:`HESSIAN_MARGIN`).

    Raises
    ------
    ProblemError
        For a collocation NLP, or one without the stage-wise layout or assembled derivatives.
    """
    check_structured(nlp)
    options = dict(options)
    hpipm = options.pop("hpipm", {})
    jac_fg, hessian = sqp_functions(nlp, float(options.pop("hessian_margin", HESSIAN_MARGIN)))
    p = nlp.nlp["p"]
    return {
        "print_time": False, "error_on_fail": False, "calc_lam_p": False, "no_nlp_grad": True,
        "qpsol": "hpipm", "qpsol_options": qp_options(nlp, hpipm),
        "jac_fg": jac_fg, "hess_lag": hessian,
        "iteration_callback": IterationMonitor(nlp.n_w, nlp.n_g, int(p.numel()), solver="SQP"),
        "max_iter": max_iterations, "tol_pr": tolerance,
        "tol_du": DUAL_TOLERANCE_FACTOR * tolerance,
        "print_header": verbose, "print_iteration": verbose, "print_status": verbose,
        **SQP_OPTIONS, **options,
    }
