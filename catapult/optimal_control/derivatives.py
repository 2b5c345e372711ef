"""The NLP's derivatives assembled from its stages: constraint Jacobian, objective gradient, Lagrangian Hessian.

Every stage of :class:`~.nlp.LaunchNLP` (a powered interval, the release node, a braking interval, the stop
node) depends on its own variables ``v = [X, U]`` only, the parameters ``problem_vector`` and constants ``c`` (scales,
the interval's share of its phase); two neighbouring stages may hold one variable in common (a node's state
that is the last collocation state before it, :attr:`~.nlp.LaunchNLP.shared_nodes`). Its constraint rows
``R(v)`` and its part ``o(v)`` of the objective therefore give the NLP's derivatives block by block:

* the constraint Jacobian: ``dR/dv`` of each stage placed at the stage's rows and columns, and ``+1`` where a
  gap-closing row ``X_{k+1} - pred_k`` meets the next stage's state;
* the objective gradient: ``do/dv`` of each stage at its columns, plus the gradient of the terms linear in
  ``w`` (the epigraph slack and the duration of the first stage);
* the Hessian of the Lagrangian ``lam_f f + lam_g' g``: block diagonal in the stages' variables (the blocks
  of two stages overlap, and add up, where they share a variable), the upper triangle of
  ``d^2 (lam_f o + mu' R) / dv^2`` of each stage with ``mu`` its rows' multipliers (negated on the ``pred``
  rows, which enter ``g`` with a minus sign; zero on rows a stage computes but ``g`` leaves out).

A :class:`StageFamily` holds, for all the stages of one kind, the functions ``(R, o)``, ``dR/dv``, ``do/dv``
and the Hessian as SX functions (compiled together into one library of the compiled-function cache,
:mod:`catapult.runtime.compiled`); :class:`Assembly` maps them over the stages and places the nonzeros with one
precomputed permutation per matrix (for the Hessian with shared variables, a constant sparse matrix that
adds the overlapping entries). Handed to ``casadi.nlpsol`` as its ``grad_f``, ``jac_g`` and ``hess_lag``
Functions they replace CasADi's generic assembly of sparse derivatives through the mapped stage functions,
whose sparse bookkeeping cost more than the stages' compiled derivatives themselves. The values are the same
(``tests/test_optimal_control_derivatives.py`` compares them with CasADi's own to 1e-12).
"""

from __future__ import annotations

import hashlib
import inspect
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import casadi as ca
import numpy as np

from catapult.runtime import compiled as compiled_module
from catapult.runtime.compiled import compile_many

__all__ = ["QUICK_STAGE_FLAGS", "STAGE_FLAGS", "Assembly", "StageFamily", "StageUse"]

#: Compiler flags of the stage libraries: their Hessians are large (a Radau stage's is about 50,000
#: instructions, a multiple-shooting stage's C 290,000-350,000 lines), and -O1 compiles them in about half the time
#: of -O2 for most of the speed.
STAGE_FLAGS: tuple[str, ...] = ("-O1",)
#: Flags of a stage library's quick first build, used while the :data:`STAGE_FLAGS` build runs in the background
#: (:mod:`catapult.runtime.compiled`, "Quick first builds"). Measured on the multiple-shooting powered stage
#: (2-core machine, loaded): gcc user time 16.4 s at -O0 against 75.7 s at -O1; its Hessian over 100 stages
#: 58 ms against 28 ms, its Jacobian 25 ms against 11 ms.
QUICK_STAGE_FLAGS: tuple[str, ...] = ("-O0",)


class StageFamily:
    """The functions of one kind of stage (see the module docstring), all ``(X, U, problem_vector, c, ...)``.

    Made by :meth:`build`; the functions are built on first use (or never, when :meth:`compile_all` finds
    their library in the cache).

    Parameters
    ----------
    name : str
        E.g. ``"powered_stage"``.
    functions : callable
        Returns ``(fn, jac, grad, hess)``: ``(X, U, problem_vector, c) -> (R, o)`` the stage's constraint rows and
        objective part, ``(X, U, problem_vector, c) -> dR/dv`` (sparse), ``(X, U, problem_vector, c) -> do/dv``
        (dense column) and
        ``(X, U, problem_vector, c, lam_f, mu) -> triu(d^2 (lam_f o + mu' R) / dv^2)`` (sparse).
    n_rows, n_vars : int
        Sizes of ``R`` and ``v``.
    key : str
        What determines the functions (the serialised stage expressions; empty when they are loaded).
    symbolic : bool
        SX functions that can be compiled (False: MX, an integrator inside, or already compiled).
    differentiable : bool
        ``fn`` is also differentiated by CasADi (see :meth:`build`).
    """

    def __init__(self, name: str, functions: Callable[[], tuple[ca.Function, ...]], n_rows: int, n_vars: int,
                 key: str = "", symbolic: bool = False, differentiable: bool = False) -> None:
        self.name, self.n_rows, self.n_vars, self.key = name, int(n_rows), int(n_vars), key
        self.symbolic, self.differentiable = bool(symbolic), bool(differentiable)
        self._functions = functions
        self._built: tuple[ca.Function, ...] | None = None

    def _get(self, i: int) -> ca.Function:
        if self._built is None:
            self._built = tuple(self._functions())
        return self._built[i]

    @property
    def fn(self) -> ca.Function:
        """``(X, U, problem_vector, c) -> (R, o)``."""
        return self._get(0)

    @property
    def jac(self) -> ca.Function:
        """``(X, U, problem_vector, c) -> dR/dv``."""
        return self._get(1)

    @property
    def grad(self) -> ca.Function:
        """``(X, U, problem_vector, c) -> do/dv``."""
        return self._get(2)

    @property
    def hess(self) -> ca.Function:
        """``(X, U, problem_vector, c, lam_f, mu) -> triu(d^2 (lam_f o + mu' R) / dv^2)``."""
        return self._get(3)

    @property
    def names(self) -> list[str]:
        """The names of ``fn`` and of its derivative Functions."""
        return [self.name, f"{self.name}_jac", f"{self.name}_grad", f"{self.name}_hess"]

    @classmethod
    def build(cls, name: str, X: ca.SX | ca.MX, U: ca.SX | ca.MX, problem_vector: ca.SX | ca.MX, c: ca.SX | ca.MX,
              rows: ca.SX | ca.MX, objective: ca.SX | ca.MX, *, differentiable: bool = False) -> StageFamily:
        """The family of the stage whose rows and objective part are the expressions given (on CasADi's
        virtual machine; :meth:`compile_all` compiles families).

        Parameters
        ----------
        name : str
            The family's name (its Functions are ``name``, ``name_jac``, ``name_grad``, ``name_hess``).
        X, U, problem_vector, c : casadi.SX or casadi.MX
            The stage's inputs: state, control (together ``v``, differentiated), parameters and constants.
        rows : casadi.SX or casadi.MX
            ``R(v)``, a column.
        objective : casadi.SX or casadi.MX
            ``o(v)``, a scalar.
        differentiable : bool
            ``fn`` is also differentiated by CasADi (a solver that assembles the NLP's derivatives itself, as
            fatrop's interface does): its Jacobian, reverse derivative and that one's Jacobian are compiled
            with it, and CasADi builds forward derivatives from its sparse Jacobian (``enable_forward``
            False, ``problem_vector`` and ``c`` not differentiated: several times cheaper for the 6-DOF model).
        """
        symbolic = type(X) is ca.SX
        key = ca.Function(name, [X, U, problem_vector, c], [rows, objective]).serialize() if symbolic else ""
        return cls(
            name,
            lambda: _functions(name, X, U, problem_vector, c, rows, objective, differentiable),
            int(rows.numel()),
            int(X.numel() + U.numel()),
            key,
            symbolic,
            differentiable,
        )

    @staticmethod
    def compile_all(families: list[StageFamily]) -> list[StageFamily]:
        """The SX families compiled, one library each (:func:`catapult.runtime.compiled.compile_many`: the missing
        ones built concurrently, flags :data:`STAGE_FLAGS`); MX families (an integrator inside) as they are.

        A library's key is the hash of the stage's expressions and of the source of the code that makes the
        four functions from them (:func:`_functions`), so those (large) functions are built only when their
        library is not in the cache yet.

        Parameters
        ----------
        families : list of StageFamily
            Families made by :meth:`build`.
        """
        todo = [f for f in families if f.symbolic]
        # A family CasADi differentiates itself (fatrop) needs fn with its second-order derivatives only. The
        # default arguments bind each family (a closure would see the last one).
        jobs = [
            dict(
                functions=(lambda f=f: [f.fn] if f.differentiable else [f.fn, f.jac, f.grad, f.hess]),
                names=f.names[:1] if f.differentiable else f.names,
                key_payload=[f.key, _RECIPE],
                compiled=True,
                flags=STAGE_FLAGS,
                quick_flags=QUICK_STAGE_FLAGS,
                second_order=[f.name] if f.differentiable else (),
                label=f"the NLP stage {f.name} and its derivatives",
            )
            for f in todo
        ]
        loaded = compile_many(jobs)
        result = []
        for family in families:
            if family in todo:
                fns = tuple(loaded[todo.index(family)])
                if family.differentiable:  # jac, grad and hess are not used: built on demand, uncompiled
                    result.append(
                        StageFamily(
                            family.name,
                            lambda fn=fns[0], f=family: (fn, f.jac, f.grad, f.hess),
                            family.n_rows,
                            family.n_vars,
                            differentiable=True,
                        )
                    )
                else:
                    result.append(StageFamily(family.name, lambda fns=fns: fns, family.n_rows, family.n_vars))
            else:
                result.append(family)
        return result


def _functions(
    name: str,
    X: ca.SX | ca.MX,
    U: ca.SX | ca.MX,
    problem_vector: ca.SX | ca.MX,
    c: ca.SX | ca.MX,
    rows: ca.SX | ca.MX,
    objective: ca.SX | ca.MX,
    differentiable: bool,
) -> tuple[ca.Function, ca.Function, ca.Function, ca.Function]:
    """``(fn, jac, grad, hess)`` of a stage (see :class:`StageFamily`)."""
    sym = type(X)
    if sym is ca.SX:  # cart_ode and cart_outputs share the solve for nu_dot: merge it. (Merging the
        # derivatives too saves 8 % of their instructions and costs 4x the set-up.)
        rows, objective = ca.cse([rows, objective])
    names = ["X", "U", "problem_vector", "c"]
    diff_in = [True, True, False, False]
    opts = {
        "enable_forward": False,
        "is_diff_in": diff_in,
        "reverse_options": {"enable_forward": False, "is_diff_in": diff_in + [False] * 4},
    }
    v = ca.vertcat(X, U)
    lam_f, mu = sym.sym("lam_f"), sym.sym("mu", rows.numel())
    jac = ca.jacobian(rows, v)
    grad = ca.densify(ca.gradient(objective, v)) if objective.numel() else sym.zeros(v.numel())
    hess = ca.triu(ca.hessian(lam_f * objective + ca.dot(mu, rows), v)[0])
    return (
        ca.Function(
            name,
            [X, U, problem_vector, c],
            [rows, objective],
            names,
            ["R", "o"],
            opts if differentiable and sym is ca.SX else {},
        ),
        ca.Function(f"{name}_jac", [X, U, problem_vector, c], [jac], names, ["jac"]),
        ca.Function(f"{name}_grad", [X, U, problem_vector, c], [grad], names, ["grad"]),
        ca.Function(f"{name}_hess", [X, U, problem_vector, c, lam_f, mu], [hess], [*names, "lam_f", "mu"], ["hess"]),
    )


#: Bump when the way the stage libraries are made changes outside :func:`_functions` and the C generator.
_RECIPE_VERSION = "1"


def _source(fn: Callable) -> bytes:
    """The source of ``fn``, or its bytecode where the sources are not installed."""
    try:
        return inspect.getsource(fn).encode()
    except (OSError, TypeError):
        return fn.__code__.co_code


#: What makes a stage's Functions from its expressions and their C: part of the key of its library.
_RECIPE = hashlib.sha256(
    b"".join([_RECIPE_VERSION.encode(), _source(_functions), _source(compiled_module._generate)])
).hexdigest()


@dataclass
class StageUse:
    """The stages of one family in the NLP.

    Attributes
    ----------
    family : StageFamily
        Their functions.
    X, U : casadi.MX
        Their states and controls, one column per stage (parts of ``w``).
    c : casadi.MX
        Their constants (the same for every stage of the family): parts of the NLP's parameters (the solve's
        scales) and numbers.
    columns : numpy.ndarray
        ``(n_vars, n)``: the position in ``w`` of each entry of ``v`` of each stage.
    rows : numpy.ndarray
        ``(n_rows, n)``: the row of ``g`` of each entry of ``R`` of each stage, -1 where ``g`` leaves it out.
    sign : numpy.ndarray
        ``(n_rows,)``: how each entry of ``R`` enters ``g`` (-1 for the ``pred`` rows).
    """

    family: StageFamily
    X: ca.MX
    U: ca.MX
    c: ca.MX
    columns: np.ndarray
    rows: np.ndarray
    sign: np.ndarray
    _out: tuple[ca.MX, ca.MX] | None = field(default=None, init=False, repr=False)

    @property
    def n(self) -> int:
        """Stages of the family."""
        return int(self.columns.shape[1])

    def call(self, fn: ca.Function, problem_vector: ca.MX, *extra: ca.MX, threads: int = 1) -> list[ca.MX]:
        """``fn`` over the stages (mapped when there are several).

        Parameters
        ----------
        fn : casadi.Function
            One of the family's functions.
        problem_vector : casadi.MX
            The NLP's parameters.
        *extra : casadi.MX
            Further inputs after ``c`` (``lam_f`` and ``mu`` of the Hessian).
        threads : int
            Threads of the map.
        """
        f = fn if self.n == 1 else fn.map(self.n, "thread", threads) if threads > 1 else fn.map(self.n, "serial")
        out = f(self.X, self.U, problem_vector, self.c, *extra)
        return list(out) if isinstance(out, tuple | list) else [out]

    def outputs(self, problem_vector: ca.MX, threads: int = 1) -> tuple[ca.MX, ca.MX]:
        """``R`` (``n_rows x n``) and ``o`` (``1 x n``) of the stages, built once.

        Parameters
        ----------
        problem_vector : casadi.MX
            The NLP's parameters.
        threads : int
            Threads of the map.
        """
        if self._out is None:
            R, o = self.call(self.family.fn, problem_vector, threads=threads)
            self._out = (R, o)
        return self._out


def _place(
    n_row: int, n_col: int, rows: np.ndarray, cols: np.ndarray, src: np.ndarray, sign: np.ndarray
) -> tuple[ca.Sparsity, np.ndarray, np.ndarray]:
    """The sparsity of the entries ``(rows, cols)`` and, in its nonzero order, their sources and signs."""
    order = np.lexsort((rows, cols))
    rows, cols, src, sign = rows[order], cols[order], src[order], sign[order]
    if rows.size > 1 and np.any((np.diff(cols) == 0) & (np.diff(rows) == 0)):
        raise AssertionError("two stages place a derivative at the same entry")
    colind = np.concatenate([[0], np.cumsum(np.bincount(cols, minlength=n_col))]).astype(int)
    return ca.Sparsity(n_row, n_col, colind.tolist(), rows.astype(int).tolist()), src, sign


def _summed(n: int, rows: np.ndarray, cols: np.ndarray, src: np.ndarray) -> tuple[ca.Sparsity, np.ndarray, np.ndarray]:
    """The ``n x n`` sparsity of the entries ``(rows, cols)`` (repeats merged) and, sorted by nonzero, the
    nonzero each source entry adds to and the source."""
    order = np.lexsort((rows, cols))
    rows, cols, src = rows[order], cols[order], src[order]
    first = np.r_[True, (np.diff(cols) != 0) | (np.diff(rows) != 0)]
    slot = np.cumsum(first) - 1
    colind = np.concatenate([[0], np.cumsum(np.bincount(cols[first], minlength=n))]).astype(int)
    return ca.Sparsity(n, n, colind.tolist(), rows[first].astype(int).tolist()), slot, src


class Assembly:
    """``g``, ``f`` and their derivatives from the stages (see the module docstring).

    Parameters
    ----------
    uses : list of StageUse
        Every stage of the NLP, by family.
    w, p : casadi.MX
        The decision vector and the NLP's parameters (symbols: the inputs of the Functions made here).
    problem_vector : casadi.MX
        The stages' ``problem_vector`` (a part of ``p``).
    gap_rows, gap_cols : numpy.ndarray
        The ``+1`` entries of the Jacobian: each gap-closing row and the position in ``w`` of the next stage's
        state it closes on.
    linear : casadi.MX
        The part of the objective outside the stages (linear in ``w``).
    n_g : int
        Rows of ``g``.
    threads : int
        Threads evaluating the mapped stage functions.
    """

    def __init__(
        self,
        uses: list[StageUse],
        w: ca.MX,
        p: ca.MX,
        problem_vector: ca.MX,
        gap_rows: np.ndarray,
        gap_cols: np.ndarray,
        linear: ca.MX,
        n_g: int,
        *,
        threads: int = 1,
    ) -> None:
        self.uses, self.w, self.p, self.problem_vector, self.linear, self.threads = (
            uses,
            w,
            p,
            problem_vector,
            linear,
            int(threads),
        )
        self.n_w, self.n_g = int(w.numel()), int(n_g)
        self.gap_rows, self.gap_cols = np.asarray(gap_rows, dtype=int), np.asarray(gap_cols, dtype=int)
        self._check_rows()

    def _check_rows(self) -> None:
        rows = np.concatenate([u.rows[u.rows >= 0] for u in self.uses])
        if rows.size != self.n_g or not np.array_equal(np.bincount(rows, minlength=self.n_g), np.ones(self.n_g)):
            raise AssertionError("the stages' rows do not cover the constraints exactly once")

    # -- values -----------------------------------------------------------------------------------------

    @cached_property
    def _g(self) -> ca.MX:
        parts, index, signs, rows, offset = [], [], [], [], 0
        for u in self.uses:
            R, _ = u.outputs(self.problem_vector, self.threads)
            row = u.rows.ravel(order="F")
            keep = row >= 0
            parts.append(ca.vec(R))
            index.append(offset + np.flatnonzero(keep))
            signs.append(np.tile(u.sign, u.n)[keep])
            rows.append(row[keep])
            offset += row.size
        g_rows, g_sign = np.empty(self.n_g, dtype=int), np.empty(self.n_g)
        g_rows[np.concatenate(rows)], g_sign[np.concatenate(rows)] = np.concatenate(index), np.concatenate(signs)
        g = ca.vertcat(*parts)[g_rows.tolist()] * ca.DM(g_sign)
        # the +1 entries: the next stage's state on every gap row
        lift = ca.DM(ca.Sparsity.triplet(self.n_g, self.n_w, self.gap_rows.tolist(), self.gap_cols.tolist()), 1.0)
        return g + ca.mtimes(lift, self.w)

    def g(self) -> ca.MX:
        """The constraints: ``sign R`` at each stage's rows plus the next state on the gap rows (built once)."""
        return self._g

    @cached_property
    def _f(self) -> ca.MX:
        return self.linear + sum(ca.sum2(u.outputs(self.problem_vector, self.threads)[1]) for u in self.uses)

    def f(self) -> ca.MX:
        """The objective: the linear part and every stage's part (built once)."""
        return self._f

    # -- derivatives ------------------------------------------------------------------------------------

    def jac_g(self) -> ca.Function:
        """``(x, p) -> (g, jac)``: the constraint Jacobian (for ``nlpsol``'s ``jac_g``)."""
        rows, cols, src, sign, parts, offset = [], [], [], [], [], 0
        for u in self.uses:
            sp = u.family.jac.sparsity_out(0)
            r, c = np.array(sp.get_triplet())
            e = sp.nnz()
            keep_rows = u.rows[r, :]  # (e, n)
            for i in range(u.n):
                keep = keep_rows[:, i] >= 0
                rows.append(keep_rows[keep, i])
                cols.append(u.columns[c[keep], i])
                src.append(offset + i * e + np.flatnonzero(keep))
                sign.append(u.sign[r[keep]])
            (J,) = u.call(u.family.jac, self.problem_vector, threads=self.threads)
            parts.append(J.nz[:])
            offset += e * u.n
        one = offset
        rows.append(self.gap_rows)
        cols.append(self.gap_cols)
        src.append(np.full(self.gap_rows.size, one))
        sign.append(np.ones(self.gap_rows.size))
        sp, src_, sign_ = _place(self.n_g, self.n_w, *(np.concatenate(a) for a in (rows, cols, src, sign)))
        values = ca.vertcat(*parts, ca.MX(1.0))
        nz = values[src_.tolist()] * ca.DM(sign_)
        return ca.Function(
            "nlp_jac_g", [self.w, self.p], [self.g(), ca.MX(sp, nz)], ["x", "p"], ["g", "jac"]
        )

    def grad_f(self) -> ca.Function:
        """``(x, p) -> (f, grad)``: the objective gradient (for ``nlpsol``'s ``grad_f``)."""
        grad = ca.densify(ca.gradient(self.linear, self.w))
        for u in self.uses:
            (G,) = u.call(u.family.grad, self.problem_vector, threads=self.threads)
            scatter = ca.DM(
                ca.Sparsity.triplet(
                    self.n_w, u.columns.size, u.columns.ravel(order="F").tolist(), list(range(u.columns.size))
                ),
                1.0,
            )
            grad = grad + ca.mtimes(scatter, ca.vec(G))
        return ca.Function("nlp_grad_f", [self.w, self.p], [self.f(), grad], ["x", "p"], ["f", "grad"])

    def hess_lag(self) -> ca.Function:
        """``(x, p, lam_f, lam_g) -> hess``: upper triangle of the Lagrangian's Hessian (``hess_lag``)."""
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", self.n_g)
        padded = ca.vertcat(lam_g, ca.MX(0.0))
        rows, cols, src, parts, offset = [], [], [], [], 0
        for u in self.uses:
            index = np.where(u.rows >= 0, u.rows, self.n_g)
            mu = ca.reshape(padded[index.ravel(order="F").tolist()], u.family.n_rows, u.n)
            mu = mu * ca.repmat(ca.DM(u.sign), 1, u.n)
            (H,) = u.call(u.family.hess, self.problem_vector, lam_f, mu, threads=self.threads)
            sp = u.family.hess.sparsity_out(0)
            r, c = np.array(sp.get_triplet())
            e = sp.nnz()
            for i in range(u.n):
                rows.append(u.columns[r, i])
                cols.append(u.columns[c, i])
                src.append(offset + i * e + np.arange(e))
            parts.append(H.nz[:])
            offset += e * u.n
        rows_, cols_ = np.concatenate(rows), np.concatenate(cols)
        upper = rows_ <= cols_  # a stage's upper triangle stays upper when its variables keep their order
        if not np.all(upper):
            rows_, cols_ = np.minimum(rows_, cols_), np.maximum(rows_, cols_)
        sp, slot, src_ = _summed(self.n_w, rows_, cols_, np.concatenate(src))
        values = ca.vertcat(*parts)
        if slot.size == sp.nnz():  # every entry from one stage: a permutation
            nz = values[src_.tolist()]
        else:  # variables shared by neighbouring stages: their entries add up
            nz = ca.mtimes(ca.DM(ca.Sparsity.triplet(sp.nnz(), offset, slot.tolist(), src_.tolist()), 1.0), values)
        return ca.Function(
            "nlp_hess_l",
            [self.w, self.p, lam_f, lam_g],
            [ca.MX(sp, nz)],
            ["x", "p", "lam_f", "lam_g"],
            ["hess"],
        )

    def options(self) -> dict[str, ca.Function | bool]:
        """The ``casadi.nlpsol`` options that hand it these derivatives (and keep it from differentiating the
        stage functions itself: ``no_nlp_grad``, the Lagrangian's gradient, which IPOPT does not need; its
        bound multipliers come from IPOPT)."""
        return {"grad_f": self.grad_f(), "jac_g": self.jac_g(), "hess_lag": self.hess_lag(), "no_nlp_grad": True}
