"""The exported CasADi Functions, loaded from ``generated/`` (written by ``catapult derive``), compiled.

Function names, inputs and outputs are the contract's (:data:`catapult.contract.model.FUNCTIONS`); ``MANIFEST.json``
records the layouts the artifacts were written for, :func:`layouts` reads them back, and :func:`load`
refuses artifacts written for other layouts than the contract's. Nothing here imports SymPy.

:func:`load` returns the compiled Function by default: the shipped C library ``generated/c/catapult_model.c``
built once into the compiled-function cache (:mod:`catapult.runtime.compiled`) and loaded with
:func:`casadi.external`; ``compiled=False`` returns the serialised SX Function, evaluated by CasADi's virtual
machine, which can also be called with symbolic (SX or MX) arguments to build new expressions. Without a C
compiler both are the SX Function (with one warning).

:class:`Batch` (and :func:`evaluate_batch`) evaluate a Function at many points at once: the points are the
rows of NumPy arrays, handed to CasADi without conversion through :meth:`casadi.Function.buffer`, and
evaluated by ``map`` with one thread per core.
"""

from __future__ import annotations

import hashlib
import json
import os
from functools import cache, lru_cache
from pathlib import Path

import casadi as ca
import numpy as np

from catapult.contract.layout import Layout
from catapult.contract.model import FUNCTION_NAMES, FUNCTIONS
from catapult.errors import ArtifactError
from catapult.runtime import compiled as _compiled

__all__ = ["C_SYMBOL_PREFIX", "FUNCTION_NAMES", "Batch", "evaluate_batch", "generated_dir", "layouts", "load",
           "load_library", "manifest", "symbolic"]


#: What the C symbols of the exported functions start with in ``generated/c`` (``catapult_cart_ode``); the
#: Python names are the contract's (``cart_ode``): :func:`load_library` builds the C with the prefix removed.
C_SYMBOL_PREFIX = "catapult_"


def generated_dir() -> Path:
    """The folder holding the artifacts.

    In a source checkout (and an editable install) that is the repository's ``generated/``; in an installed
    wheel, the package data ``catapult.generated``.
    """
    package = Path(__file__).resolve().parents[1]  # catapult/
    checkout = package.parent / "generated"
    if (checkout / "MANIFEST.json").is_file():
        return checkout
    # catapult.generated has no __init__.py: resources.files() would give a MultiplexedPath, not a folder.
    return package / "generated"


@cache
def manifest() -> dict:
    """``generated/MANIFEST.json``: stamp, source hashes, layouts, signatures."""
    path = generated_dir() / "MANIFEST.json"
    if not path.is_file():
        raise ArtifactError(f"{path} is missing: run `catapult derive` to generate the model functions")
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (ValueError, OSError) as exc:
        raise ArtifactError(f"{path} cannot be read ({exc}): run `catapult derive`") from exc


def load(name: str, *, compiled: bool | None = None) -> ca.Function:
    """The exported CasADi Function ``name``, compiled unless ``compiled=False``.

    Parameters
    ----------
    name : str
        One of :data:`FUNCTION_NAMES`.
    compiled : bool, optional
        True (the default unless ``CATAPULT_COMPILE=0``): the Function from the shipped C library, built
        on first use into the compiled-function cache (:mod:`catapult.runtime.compiled`); numeric arguments only.
        False: the serialised SX Function from ``generated/NAME.casadi`` (CasADi's virtual machine), which
        also takes symbolic arguments.

    Returns
    -------
    casadi.Function
        Same name, inputs and outputs either way; loaded once per process.

    Raises
    ------
    ValueError
        ``name`` is not an exported function.
    catapult.errors.ArtifactError
        The artifact is missing, or the layouts ``generated/`` was written for or the function's named inputs
        and outputs differ from the contract's (a stale export): run ``catapult derive`` (exit 2 at the
        command line).
    """
    if _compiled.compilation_enabled(compiled):
        return _load_compiled(_checked(name))
    return _load_symbolic(_checked(name))


@cache
def _load_compiled(name: str) -> ca.Function:
    return _check_signature(load_library()[name], generated_dir() / "c" / "catapult_model.c")


def symbolic(function: ca.Function) -> ca.Function:
    """The SX Function behind a compiled exported Function (same name), for symbolic use; ``function``
    itself when it is not a compiled exported Function.

    A compiled Function (:func:`casadi.external`) evaluates numbers only; code that builds new expressions
    from a Function it was given (root finders, integrators, NLPs) calls this first.

    Parameters
    ----------
    function : casadi.Function
        Any Function.
    """
    if function.class_name() == "External" and function.name() in FUNCTION_NAMES:
        return _load_symbolic(function.name())
    return function


def _checked(name: str) -> str:
    if name not in FUNCTION_NAMES:
        raise ValueError(f"function name = {name!r}: expected one of {', '.join(FUNCTION_NAMES)}")
    return name


def layouts() -> dict[str, Layout]:
    """The layouts recorded in ``MANIFEST.json`` (``"x"``, ``"p"``, ``"wrench"``, ``"mass"``, ``"u.NAME"``)."""
    try:
        return {name: Layout.from_dict(record) for name, record in manifest().get("layouts", {}).items()}
    except (ValueError, KeyError, TypeError) as exc:
        raise ArtifactError(f"{generated_dir() / 'MANIFEST.json'}: unreadable layouts ({exc}): run `catapult derive`"
                            ) from exc


def _check_layouts() -> None:
    """Raise ``ValueError`` when ``generated/`` was written for other layouts than the contract's."""
    from catapult.contract.model import FUNCTIONS, MASS, STATE, WRENCH
    from catapult.contract.schema import P

    expected = {"x": STATE, "p": P, "wrench": WRENCH, "mass": MASS}
    expected |= {f"u.{n}": layout for n, sig in FUNCTIONS.items() for layout in sig.inputs if layout.name == "u"}
    found = layouts()
    stale = sorted(name for name, layout in expected.items() if found.get(name) != layout)
    if stale or set(found) != set(expected):
        raise ArtifactError("generated/ was written for other layouts than the contract's "
                            f"({', '.join(stale) or 'names'}): run `catapult derive`")


def _check_shipped_c(folder: Path) -> None:
    """Raise :class:`ArtifactError` when a C file or header the manifest lists differs from its recorded hash.

    The shipped C is compiled and loaded as the model: an edited ``catapult_model.c`` would silently change
    every result, so it must be the bytes ``catapult derive`` wrote.
    """
    recorded = manifest().get("files", {})
    for rel, digest in sorted(recorded.items()):
        if not (rel.startswith("c/") and rel.endswith((".c", ".h"))):
            continue
        path = folder / rel
        if path.is_file() and hashlib.sha256(path.read_bytes()).hexdigest() != digest:
            raise ArtifactError(f"{path} differs from what catapult derive wrote (its SHA-256 in MANIFEST.json): "
                                "an edited copy is not the model; run `catapult derive` to write it again")


def _check_signature(function: ca.Function, where: Path) -> ca.Function:
    """``function`` when its named inputs and outputs are the contract's, else ``ValueError`` (stale export)."""
    found = {"inputs": [[function.name_in(i), function.size1_in(i), function.size2_in(i)]
                        for i in range(function.n_in())],
             "outputs": [[function.name_out(i), function.size1_out(i), function.size2_out(i)]
                         for i in range(function.n_out())]}
    expected = FUNCTIONS[function.name()].record()
    if found != expected:
        raise ArtifactError(f"{where}: signature {found}: expected {expected} (catapult.contract.model.FUNCTIONS): "
                         "run `catapult derive`")
    return function


@cache
def _load_symbolic(name: str) -> ca.Function:
    _check_layouts()
    path = generated_dir() / f"{name}.casadi"
    if not path.is_file():
        raise ArtifactError(f"{path} is missing: run `catapult derive`")
    return _check_signature(ca.Function.load(str(path)), path)


@cache
def load_library(cache_dir: str | None = None) -> dict[str, ca.Function]:
    """Every exported Function, compiled from the shipped C library (built once, then cached on disk).

    The key of the cache entry is the hash of ``generated/c/catapult_model.c`` and its headers (with the
    compiler, its flags and the CasADi version), so a new ``catapult derive`` gets a new entry. The C symbols
    ``catapult_NAME`` are built without their prefix (:data:`C_SYMBOL_PREFIX`), so every Function has its
    contract name. Without a compiler, or when the
    C file is missing, the SX Functions (with one :class:`~catapult.runtime.compiled.CompileWarning`).

    Parameters
    ----------
    cache_dir : str, optional
        The cache folder (default: :func:`catapult.runtime.compiled.cache_folder`).

    Returns
    -------
    dict
        Function by name, for every name of :data:`FUNCTION_NAMES`.
    """
    def symbolic() -> list[ca.Function]:
        return [_load_symbolic(name) for name in FUNCTION_NAMES]

    _check_layouts()
    source = generated_dir() / "c" / "catapult_model.c"
    if source.is_file():
        _check_shipped_c(generated_dir())
        loaded = _compiled.compile_c_source(source, FUNCTION_NAMES, symbolic, symbol_prefix=C_SYMBOL_PREFIX,
                                            compiled=True, cache_dir=cache_dir,
                                            label="the model library generated/c/catapult_model.c")
    else:
        loaded = _compiled.compile_functions(symbolic(), compiled=True, cache_dir=cache_dir,
                                             label="the model functions")
    return dict(zip(FUNCTION_NAMES, loaded, strict=True))


class Batch:
    """Evaluate a Function at ``n`` points at once, the points being the rows of NumPy arrays.

    Built once for a Function and ``n``, then called as often as needed. Each call hands the arrays to
    CasADi without conversion (:meth:`casadi.Function.buffer`) and evaluates them in blocks of up to
    :attr:`BLOCK` points with ``function.map(block, "thread", threads)``: the points of a block are split
    between ``threads`` threads. (A map's set-up grows with its size, about 8 us per point; blocks keep it
    at tens of milliseconds for any ``n``.)

    Parameters
    ----------
    function : casadi.Function
        The Function, e.g. ``load("cart_ode")`` (compiled: much faster than the virtual machine). Its
        inputs and outputs must be dense column vectors.
    n : int
        Number of points.
    threads : int, optional
        Threads of the map (default: the number of cores).

    Notes
    -----
    An input is given either per point, as an array of shape ``(n, size)`` (row ``k`` is point ``k``), or
    once for all points, as a vector of shape ``(size,)`` (e.g. the parameter vector ``p``). A shared input is
    repeated for a block internally; the repetition is kept and redone only when its value changes, so a
    fixed ``p`` costs nothing after the first call. The outputs are arrays of shape ``(n, size)``. One
    instance is not thread-safe (it holds its buffers).

    Examples
    --------
    >>> cart_ode = load("cart_ode")
    >>> batch = Batch(cart_ode, 100_000)
    >>> (xdot,) = batch(states, inputs, p)    # states (100000, 12), inputs (100000, 2), p (57,)
    """

    #: Largest number of points evaluated by one mapped call.
    BLOCK = 8192

    def __init__(self, function: ca.Function, n: int, *, threads: int | None = None) -> None:
        if int(n) < 1:
            raise ValueError(f"n = {n}: expected a positive number of points")
        for i in range(function.n_in()):
            if function.size2_in(i) != 1 or not function.sparsity_in(i).is_dense():
                raise ValueError(f"input {function.name_in(i)} of {function.name()} is not a dense column vector")
        for i in range(function.n_out()):
            if function.size2_out(i) != 1 or not function.sparsity_out(i).is_dense():
                raise ValueError(f"output {function.name_out(i)} of {function.name()} is not a dense column "
                                 "vector")
        self.function, self.n = function, int(n)
        self.threads = max(1, int(threads or os.cpu_count() or 1))
        self.block = min(self.n, self.BLOCK)
        sizes = {self.block, self.n % self.block} - {0}
        self._calls = {size: self._mapped(size) for size in sizes}
        self._sizes_in = [function.size1_in(i) for i in range(function.n_in())]
        self._sizes_out = [function.size1_out(i) for i in range(function.n_out())]
        self._tiled: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def _mapped(self, size: int) -> tuple:
        mapped = (self.function.map(size, "thread", self.threads) if self.threads > 1 and size > 1
                  else self.function.map(size))
        return mapped.buffer()

    def _argument(self, i: int, value: object) -> tuple[np.ndarray, bool]:
        """The array of input ``i`` and whether it is shared (one block-sized repetition)."""
        size, name = self._sizes_in[i], self.function.name_in(i)
        arr = np.asarray(value, dtype=float)
        if arr.shape == (self.n, size):
            return np.ascontiguousarray(arr), False
        if arr.shape == (size,):
            kept = self._tiled.get(i)
            if kept is None or not np.array_equal(kept[0], arr):
                kept = (arr.copy(), np.ascontiguousarray(np.tile(arr, (self.block, 1))))
                self._tiled[i] = kept
            return kept[1], True
        raise ValueError(f"input {name} of {self.function.name()}: shape {arr.shape}; expected ({self.n}, {size}) "
                         f"(one row per point) or ({size},) (the same for every point)")

    def __call__(self, *args: object) -> list[np.ndarray]:
        """Outputs at every point, each of shape ``(n, size)``, for inputs given as described above."""
        if len(args) != len(self._sizes_in):
            raise ValueError(f"{self.function.name()} takes {len(self._sizes_in)} inputs "
                             f"({', '.join(self.function.name_in())}); got {len(args)}")
        arrays = [self._argument(i, a) for i, a in enumerate(args)]
        results = [np.empty((self.n, size)) for size in self._sizes_out]
        for start in range(0, self.n, self.block):
            stop = min(start + self.block, self.n)
            buffer, evaluate = self._calls[stop - start]
            for i, (arr, shared) in enumerate(arrays):
                buffer.set_arg(i, memoryview(arr[: stop - start] if shared else arr[start:stop]))
            for i, arr in enumerate(results):
                buffer.set_res(i, memoryview(arr[start:stop]))
            evaluate()
        return results


def evaluate_batch(name: str | ca.Function, *args: object, threads: int | None = None,
                   compiled: bool | None = None) -> list[np.ndarray]:
    """Evaluate an exported Function at many points at once (see :class:`Batch` for the shapes).

    Parameters
    ----------
    name : str or casadi.Function
        An exported function's name (loaded with :func:`load`) or a Function.
    *args
        Its inputs, each ``(n, size)`` (one row per point) or ``(size,)`` (shared by all points).
    threads : int, optional
        Threads (default: the number of cores).
    compiled : bool, optional
        Passed to :func:`load`.

    Returns
    -------
    list of numpy.ndarray
        The outputs, each ``(n, size)``.

    Examples
    --------
    >>> (xdot,) = evaluate_batch("cart_ode", states, inputs, p)   # states (n, 12), inputs (n, 2), p (57,)
    """
    function = load(name, compiled=compiled) if isinstance(name, str) else name
    rows = {np.shape(a)[0] for a in args if np.ndim(a) == 2}
    if len(rows) != 1:
        raise ValueError(f"inputs of {function.name()}: expected at least one 2-D input (one row per point), all "
                         f"with the same number of rows; got shapes {[np.shape(a) for a in args]}")
    return _batch(function, rows.pop(), threads)(*args)


@lru_cache(maxsize=8)
def _batch(function: ca.Function, n: int, threads: int | None) -> Batch:
    return Batch(function, n, threads=threads)
