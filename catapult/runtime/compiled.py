"""Compiled CasADi Functions, built once with the system C compiler and cached on disk by hash.

Everything the toolkit evaluates many times (the exported model functions, the segment functions of the
simulator, the derivative functions of an NLP) goes through :func:`compile_functions` or
:func:`compile_c_source`: CasADi generates C, the compiler builds a shared object, and
:func:`casadi.external` loads it back as a Function with the same name, inputs and outputs. Derivatives
are compiled with it when asked (``jac_NAME`` in the same library, which :func:`casadi.external` picks up),
so an integrator or an NLP solver built on the loaded Function runs compiled code throughout.

The cache
---------
An entry is a shared object ``KEY.so`` and its record ``KEY.json`` (size and SHA-256 of the object, the
function names, compiler, flags, CasADi version, build time). ``KEY`` is the SHA-256 of

- the serialised Functions (:meth:`casadi.Function.serialize`), or of the C source, the headers it includes
  and the symbol prefix removed for :func:`compile_c_source`, and whether derivatives are included;
- the compiler (its resolved path, size and modification time) and its flags;
- the CasADi version.

So a changed Function, compiler, flag or CasADi gets a new entry and nothing stale is ever loaded. The
folder is, in this order: the ``cache_dir`` keyword; the ``CATAPULT_CACHE_DIR`` environment variable;
``$XDG_CACHE_HOME/catapult/compiled``; ``~/.cache/catapult/compiled``.

Writes are atomic (a temporary file in the folder, then :func:`os.replace`) and builders of the same entry
take an exclusive lock on ``KEY.lock``, so two processes building the same entry at once both end with the
same, complete entry. An entry whose object does not match its record (truncated, corrupted, edited) is
rebuilt. The first use compiles and says so on stderr with the time it took (``[k/n]``: the k-th of the n libraries
this call builds); later uses verify and load the object in milliseconds.

Quick first builds
------------------
The NLP's stage libraries are large (a multiple-shooting stage with its Hessian is about 290,000-350,000 lines of C):
at the optimised level their first build takes minutes. A job may therefore name ``quick_flags`` (the stages:
``-O0``, about a fifth of the compile time, about half the speed): when the optimised library is not in the
cache yet, the quick one is built (or loaded) and used at once, and the optimised build runs in a background
process (:mod:`catapult.runtime.background`, at a lower priority) into the same cache, where the next process
finds it. ``CATAPULT_OPTIMISED_BUILD`` chooses: ``background`` (the default), ``now`` (build the optimised
library before returning, the quick one never) or ``never`` (quick builds only, nothing in the background: the
test suite).

Falling back
------------
Nothing here raises because of the compiler. With no compiler (``CC`` pointing nowhere, no ``gcc`` on
``PATH``) or a failed build, the Functions are returned as they are, evaluated by CasADi's virtual machine,
with one :class:`CompileWarning` per process and reason. A read-only cache folder still loads the entries
it holds; a missing entry is then built in a private temporary folder for this process only (one warning).
``compiled=False``, or ``CATAPULT_COMPILE=0`` in the environment, turns compilation off (debugging).

Environment
-----------
``CC``
    The C compiler command (default ``gcc``; may carry arguments, e.g. ``"ccache gcc"``).
``CATAPULT_CFLAGS``
    Optimisation flags (default ``-O2``), part of the key.
``CATAPULT_CACHE_DIR``
    The cache folder.
``CATAPULT_COMPILE``
    ``0`` (or ``false``, ``no``, ``off``) disables compilation.
``CATAPULT_COMPILE_NLP``
    ``0`` disables it for the stage functions of the optimiser only (whose first build takes 5-60 s per kind
    of stage); the test suite sets it, and its slow cases check the compiled optimiser.
``CATAPULT_OPTIMISED_BUILD``
    ``background`` (default), ``now`` or ``never``: when the optimised build of a library with quick flags is
    made (see above).
"""

from __future__ import annotations

import atexit
import hashlib
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import casadi as ca

from catapult.contract.atomic import write_text_atomic

__all__ = [
    "DEFAULT_FLAGS",
    "OPTIMISED_BUILD_MODES",
    "CompileWarning",
    "Compiler",
    "build_entry",
    "cache_folder",
    "compilation_enabled",
    "compile_c_source",
    "compile_functions",
    "compile_many",
    "compiled",
    "entry_paths",
    "optimised_build_mode",
    "reset_warnings",
]

#: Optimisation flags used when neither the keyword nor ``CATAPULT_CFLAGS`` gives any.
DEFAULT_FLAGS: tuple[str, ...] = ("-O2",)
#: Flags every build gets (position-independent shared object, C99, the maths library).
_BASE_FLAGS: tuple[str, ...] = ("-shared", "-fPIC", "-std=c99")
_FALSE = {"0", "false", "no", "off"}
#: The values of ``CATAPULT_OPTIMISED_BUILD`` (see the module docstring).
OPTIMISED_BUILD_MODES: tuple[str, ...] = ("background", "now", "never")
#: A background build announced by its pending source younger than this is taken as running [s].
_PENDING_AGE_S = 3600.0


class CompileWarning(RuntimeWarning):
    """Compilation was not possible; the named Functions run on CasADi's virtual machine instead."""


@dataclass(frozen=True)
class Compiler:
    """A C compiler command and its flags.

    Attributes
    ----------
    command : tuple of str
        The command, e.g. ``("gcc",)``; the first word is looked up on ``PATH``.
    flags : tuple of str
        Optimisation flags (part of the cache key).
    """

    command: tuple[str, ...]
    flags: tuple[str, ...]

    @classmethod
    def from_environment(cls, flags: Sequence[str] | None = None) -> Compiler:
        """The compiler of ``CC`` (default ``gcc``).

        Parameters
        ----------
        flags : sequence of str, optional
            Optimisation flags; default ``CATAPULT_CFLAGS``, else :data:`DEFAULT_FLAGS`.
        """
        command = tuple(shlex.split(os.environ.get("CC", "") or "gcc"))
        if flags is None:
            env = os.environ.get("CATAPULT_CFLAGS")
            flags = tuple(shlex.split(env)) if env else DEFAULT_FLAGS
        return cls(command, tuple(flags))

    @property
    def executable(self) -> str | None:
        """Resolved path of the compiler, or None when it cannot be found."""
        return shutil.which(self.command[0]) if self.command else None

    def identity(self) -> str:
        """What identifies the build tool chain in the key: path, size and modification time, flags."""
        exe = self.executable
        if exe is None:
            raise FileNotFoundError(self.command[0] if self.command else "(empty CC)")
        stat = Path(exe).stat()
        return json.dumps([exe, stat.st_size, stat.st_mtime_ns, list(self.command[1:]), list(self.flags)])

    def describe(self) -> str:
        """The command and flags, as one line for messages."""
        return " ".join((*self.command, *self.flags))


def compilation_enabled(compiled: bool | None = None, *, nlp: bool = False) -> bool:
    """Whether to compile.

    Parameters
    ----------
    compiled : bool, optional
        The caller's choice; when None, False if ``CATAPULT_COMPILE`` is ``0``, ``false``, ``no`` or ``off``.
    nlp : bool
        For the stage functions of an NLP (:mod:`catapult.optimal_control.derivatives`): then also False when
        ``CATAPULT_COMPILE_NLP`` is one of those (the model and the simulator stay compiled).
    """
    if compiled is not None:
        return bool(compiled)
    names = ("CATAPULT_COMPILE", "CATAPULT_COMPILE_NLP") if nlp else ("CATAPULT_COMPILE",)
    return all(os.environ.get(name, "1").strip().lower() not in _FALSE for name in names)


def optimised_build_mode() -> str:
    """``CATAPULT_OPTIMISED_BUILD`` (default ``background``), checked against :data:`OPTIMISED_BUILD_MODES`.

    Raises
    ------
    ValueError
        For another value, naming the variable and the values allowed.
    """
    mode = os.environ.get("CATAPULT_OPTIMISED_BUILD", "").strip().lower() or "background"
    if mode not in OPTIMISED_BUILD_MODES:
        raise ValueError(f"CATAPULT_OPTIMISED_BUILD = {mode!r}: expected one of {', '.join(OPTIMISED_BUILD_MODES)}")
    return mode


def cache_folder(override: str | os.PathLike[str] | None = None) -> Path:
    """The cache folder (see the module docstring for the order of precedence); not created here.

    Parameters
    ----------
    override : path, optional
        A folder given by the caller (the ``cache_dir`` keyword), used as it is.
    """
    if override is not None:
        return Path(override).expanduser()
    env = os.environ.get("CATAPULT_CACHE_DIR")
    if env:
        return Path(env).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return base / "catapult" / "compiled"


def entry_paths(folder: Path, key: str) -> tuple[Path, Path]:
    """The shared object and the record of an entry.

    Parameters
    ----------
    folder : pathlib.Path
        The cache folder.
    key : str
        The entry's key (hexadecimal SHA-256).
    """
    return folder / f"{key}.so", folder / f"{key}.json"


# ----------------------------------------------------------------------------------------- warnings
_warned: set[str] = set()


def _warn_once(reason: str, message: str) -> None:
    if reason not in _warned:
        _warned.add(reason)
        warnings.warn(message, CompileWarning, stacklevel=4)


def reset_warnings() -> None:
    """Forget which warnings were given (each is given once per process); for tests."""
    _warned.clear()


# ------------------------------------------------------------------------------------------ the key
def _key(payload: Sequence[str], compiler: Compiler, derivatives: str) -> str:
    digest = hashlib.sha256()
    for part in (*payload, f"derivatives={derivatives}", compiler.identity(), f"casadi {ca.__version__}"):
        digest.update(hashlib.sha256(part.encode()).digest())
    return digest.hexdigest()


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _valid(so: Path, record: Path, names: Sequence[str]) -> bool:
    """Whether the entry is complete and its object is the one recorded."""
    try:
        meta = json.loads(record.read_text())
        return (meta.get("names") == list(names) and so.stat().st_size == meta.get("size")
                and _sha256(so) == meta.get("sha256"))
    except (OSError, ValueError):
        return False


@contextmanager
def _locked(path: Path):
    """An exclusive advisory lock on ``path`` (created); a no-op where ``fcntl`` is missing."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    with open(path, "a+b") as handle:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle.fileno(), fcntl.LOCK_UN)


@cache
def _private_dir() -> Path:
    """A folder for this process only, removed at exit (used when the cache folder is not writable)."""
    folder = Path(tempfile.mkdtemp(prefix="catapult-compiled-"))
    atexit.register(shutil.rmtree, folder, True)
    return folder


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".probe-"):
            pass
        return True
    except OSError:
        return False


# ---------------------------------------------------------------------------------------- the build
class _BuildError(RuntimeError):
    pass


def _build(source: str, so: Path, record: Path, names: Sequence[str], compiler: Compiler, label: str,
           headers: Mapping[str, str] | None = None) -> None:
    """Compile ``source`` to ``so`` and write ``record``, both atomically; ``headers`` (file name to text) are
    written beside the source for its ``#include "..."`` lines."""
    exe = compiler.executable
    if exe is None:
        raise _BuildError(f"compiler {compiler.command[0]!r} not found")
    print(f"catapult: compiling {label} ({compiler.describe()}) ...", file=sys.stderr, flush=True)
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix=".build-", dir=so.parent) as tmp:
        # The same file name in every build, so that identical sources give identical objects.
        c_file, out = Path(tmp) / f"{so.stem}.c", Path(tmp) / so.name
        c_file.write_text(source)
        for name, text in (headers or {}).items():
            (Path(tmp) / name).write_text(text)
        cmd = [exe, *compiler.command[1:], *_BASE_FLAGS, *compiler.flags, str(c_file), "-o", str(out), "-lm"]
        try:
            done = subprocess.run(cmd, capture_output=True, text=True, check=False, timeout=1800)
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise _BuildError(f"{compiler.describe()} could not run: {exc}") from None
        if done.returncode != 0 or not out.is_file():
            tail = "\n".join((done.stderr or done.stdout).strip().splitlines()[-5:])
            raise _BuildError(f"{compiler.describe()} exited with status {done.returncode}: {tail}")
        os.chmod(out, 0o644)
        os.replace(out, so)
    elapsed = time.perf_counter() - start
    meta = {"names": list(names), "size": so.stat().st_size, "sha256": _sha256(so), "casadi": ca.__version__,
            "compiler": compiler.describe(), "build_s": round(elapsed, 3), "label": label}
    write_text_atomic(record, json.dumps(meta, indent=1, sort_keys=True) + "\n")
    print(f"catapult: compiled {label} in {elapsed:.1f} s -> {so}", file=sys.stderr, flush=True)


def _library(key: str, source: str | None, make_source, names: Sequence[str], compiler: Compiler,
             folder: Path, label: str, headers: Mapping[str, str] | None = None) -> Path:
    """The verified shared object of entry ``key``: loaded from ``folder`` or built there (or privately)."""
    so, record = entry_paths(folder, key)
    if _valid(so, record, names):
        return so
    if not _writable(folder):
        _warn_once(f"readonly:{folder}", f"the compiled-function cache {folder} is not writable: compiled "
                   "functions are built for this process only (set CATAPULT_CACHE_DIR to a writable folder)")
        folder = _private_dir()
        so, record = entry_paths(folder, key)
        if _valid(so, record, names):
            return so
    with _locked(folder / f"{key}.lock"):
        if not _valid(so, record, names):  # another process may have built it meanwhile
            so.unlink(missing_ok=True)
            _build(source if source is not None else make_source(), so, record, names, compiler, label, headers)
    return so


def build_entry(key: str, source: str, names: Sequence[str], compiler: Compiler, folder: Path, label: str) -> Path:
    """The cache entry ``key`` of ``folder``, built from the C ``source`` unless it is already there.

    Parameters
    ----------
    key : str
        The entry's key.
    source : str
        Its C source.
    names : sequence of str
        The Functions it holds.
    compiler : Compiler
        The compiler and flags (those the key was made with).
    folder : Path
        The cache folder.
    label : str
        What the messages call it.

    Raises
    ------
    RuntimeError
        When the compiler fails (its last lines of output in the message).
    """
    return _library(key, source, None, names, compiler, folder, label)


#: What to do about each reason for running on the virtual machine.
_ADVICE = {
    "no-compiler": "install a C compiler (gcc) or set CC to one",
    "build-failed": "check the compiler (CC) and its flags (CATAPULT_CFLAGS) against what it said",
}


def _fallback(functions: Sequence[ca.Function], why: str, reason: str, label: str) -> list[ca.Function]:
    _warn_once(reason, f"{why}: {label}, and everything else this process would compile, run on CasADi's "
               f"virtual machine (slower, same results); {_ADVICE[reason]}")
    return list(functions)


def _missing(compiler: Compiler) -> str:
    if not compiler.command:
        return "CC is empty"
    where = "CC" if os.environ.get("CC") else "the default compiler"
    return f"{where} {compiler.command[0]!r} is not on PATH"


def compile_functions(functions: Sequence[ca.Function], *, derivatives: bool | Sequence[str] = False,
                      second_order: Sequence[str] = (), compiled: bool | None = None,
                      cache_dir: str | os.PathLike[str] | None = None, flags: Sequence[str] | None = None,
                      label: str | None = None, external_options: dict | None = None) -> list[ca.Function]:
    """Compile several Functions into one shared library (cached) and load each back.

    Parameters
    ----------
    functions : sequence of casadi.Function
        The Functions; their names must differ (each becomes a symbol of the library).
    derivatives : bool or sequence of str
        Also compile the Jacobian (``jac_NAME``) of every Function (True) or of the Functions named, so that
        solvers and integrators that differentiate the loaded Function use compiled derivatives too.
    second_order : sequence of str
        Functions compiled with their Jacobian, their reverse derivative ``adj1_NAME`` and its Jacobian
        ``jac_adj1_NAME``: what CasADi asks of a Function inside an NLP for the constraint Jacobian, the
        gradient and the Hessian of the Lagrangian (so all of them run compiled).
    compiled : bool, optional
        False returns ``functions`` unchanged (CasADi's virtual machine); the default follows
        ``CATAPULT_COMPILE``.
    cache_dir : path, optional
        The cache folder (default: see :func:`cache_folder`).
    flags : sequence of str, optional
        Compiler flags (default ``CATAPULT_CFLAGS`` or :data:`DEFAULT_FLAGS`).
    label : str, optional
        What the stderr messages call the build (default: the names).
    external_options : dict, optional
        Options of :func:`casadi.external` for the loaded Functions (e.g. ``{"enable_fd": True}``: finite
        differences where no Jacobian was compiled).

    Returns
    -------
    list of casadi.Function
        The loaded Functions, in the given order, with the same names, inputs and outputs; the given ones
        when compilation is off or impossible (then with one :class:`CompileWarning`).
    """
    return compile_many([dict(functions=functions, derivatives=derivatives, second_order=second_order,
                              compiled=compiled, cache_dir=cache_dir, flags=flags, label=label,
                              external_options=external_options)])[0]


@dataclass
class _Plan:
    """One library to load or build (see :func:`compile_many`)."""

    make: Callable[[], list[ca.Function]]
    names: list[str]
    key: str
    compiler: Compiler
    folder: Path
    label: str
    with_jacobian: list[str]
    second: list[str]
    external_options: dict
    result: list[ca.Function] | None = None  # set when the build failed (the given Functions)
    source: str | None = None
    quick: _Plan | None = None  # the same library with the quick flags (see the module docstring)

    def generate(self) -> str:
        return _generate(self.make(), self.with_jacobian, self.second)


def _plan(functions: Sequence[ca.Function] | Callable[[], Sequence[ca.Function]], *,
          names: Sequence[str] | None = None, key_payload: Sequence[str] | None = None,
          derivatives: bool | Sequence[str] = False, second_order: Sequence[str] = (),
          compiled: bool | None = None, cache_dir: str | os.PathLike[str] | None = None,
          flags: Sequence[str] | None = None, label: str | None = None,
          external_options: dict | None = None, quick_flags: Sequence[str] | None = None
          ) -> _Plan | list[ca.Function]:
    """The library of ``functions``, or the Functions themselves when compilation is off or impossible."""
    if callable(functions):
        if names is None or key_payload is None:
            raise ValueError("functions given as a callable: expected names and key_payload too")
        make = cache(lambda: list(functions()))
    else:
        given = list(functions)
        make = cache(lambda: given)
        names = [f.name() for f in given]
    names = list(names)
    if len(set(names)) != len(names):
        raise ValueError(f"functions = {names}: expected distinct Function names")
    if not names or not compilation_enabled(compiled):
        return make()
    compiler = Compiler.from_environment(flags)
    label = label or ", ".join(names)
    if compiler.executable is None:
        return _fallback(make(), f"no C compiler ({_missing(compiler)})", "no-compiler", label)
    with_jacobian = sorted(names if derivatives is True else [] if derivatives is False else derivatives)
    second = sorted(second_order)
    for field, chosen in (("derivatives", with_jacobian), ("second_order", second)):
        unknown = set(chosen) - set(names)
        if unknown:
            raise ValueError(f"{field} = {sorted(unknown)}: expected names among {names}")
    payload = list(key_payload) if key_payload is not None else [f.serialize() for f in make()]
    if key_payload is not None:
        payload.append("names=" + ",".join(names))
    derivatives_tag = ",".join(with_jacobian) + ";" + ",".join(second)
    key = _key(payload, compiler, derivatives_tag)
    plan = _Plan(make, names, key, compiler, cache_folder(cache_dir), label, with_jacobian, second,
                 dict(external_options or {}))
    if quick_flags is not None and tuple(quick_flags) != compiler.flags:
        fast = Compiler(compiler.command, tuple(quick_flags))
        plan.quick = _Plan(make, names, _key(payload, fast, derivatives_tag), fast, plan.folder,
                           f"{label} (quick build)", with_jacobian, second, plan.external_options)
    return plan


#: The optimised builds this process leaves to the background (see :func:`_start_background`).
_BACKGROUND: list[dict] = []


def _spawn_background(plan: _Plan) -> None:
    """Leave ``plan``'s library to a background build, started when this process exits (so that it does not
    compete with the work the quick build serves), unless another process is already at it (its pending source,
    ``KEY.pending.c``, is recent)."""
    pending = plan.folder / f"{plan.key}.pending.c"
    try:
        if pending.is_file() and time.time() - pending.stat().st_mtime < _PENDING_AGE_S:
            return
        write_text_atomic(pending, plan.source or plan.generate())
    except (OSError, RuntimeError) as exc:  # the quick library serves; say why the optimised one will not come
        _warn_once(f"background:{plan.folder}", f"the optimised build of {plan.label} cannot be left to the "
                   f"background ({exc}); the quick build serves (CATAPULT_OPTIMISED_BUILD=now builds it at once)")
        return
    if not _BACKGROUND:
        atexit.register(_start_background)
    _BACKGROUND.append({"key": plan.key, "folder": str(plan.folder), "names": plan.names,
                        "command": list(plan.compiler.command), "flags": list(plan.compiler.flags),
                        "label": plan.label, "source": str(pending)})
    print(f"catapult: the optimised build of {plan.label} ({plan.compiler.describe()}) follows in the background "
          "when this run ends, for later runs", file=sys.stderr, flush=True)


def _start_background() -> None:
    """Start one process (:mod:`catapult.runtime.background`, a new session) building the libraries left to the
    background, one after the other; its output goes to ``background.log`` in the first one's cache folder."""
    jobs, _BACKGROUND[:] = list(_BACKGROUND), []
    if not jobs:
        return
    try:
        with open(Path(jobs[0]["folder"]) / "background.log", "ab") as log:
            subprocess.Popen([sys.executable, "-m", "catapult.runtime.background", json.dumps(jobs)],
                             stdin=subprocess.DEVNULL, stdout=log, stderr=log, start_new_session=True,
                             cwd=jobs[0]["folder"])
    except OSError as exc:
        print(f"catapult: the optimised builds could not start in the background ({exc}); the quick builds "
              "serve", file=sys.stderr, flush=True)


def compile_many(jobs: Sequence[dict]) -> list[list[ca.Function]]:
    """Several :func:`compile_functions` calls at once: the libraries missing from the cache are built
    concurrently, one compiler process per core (their C is generated first, one after the other).

    Parameters
    ----------
    jobs : sequence of dict
        The keywords of one :func:`compile_functions` call each (``functions`` included). ``functions`` may
        also be a callable returning them, with ``names`` (theirs) and ``key_payload`` (strings that determine
        them, hashed into the key in place of the serialised Functions): the callable is then called only when
        the library must be built (or cannot be), which saves building large Functions whose library is
        already in the cache. ``quick_flags`` (a job's keyword only) asks for a quick first build (see the
        module docstring).

    Returns
    -------
    list of list of casadi.Function
        What each call would return, in order.
    """
    plans = [_plan(**job) for job in jobs]
    mode = optimised_build_mode() if any(isinstance(p, _Plan) and p.quick for p in plans) else "now"

    def valid(plan: _Plan) -> bool:  # verified once here (hashing a large library costs milliseconds)
        return _valid(*entry_paths(plan.folder, plan.key), plan.names)

    # the library each plan loads: its own, or, while its optimised build is not in the cache, its quick build
    # (see the module docstring); `behind` are the optimised builds the quick ones stand in for
    use: dict[int, _Plan] = {}
    behind: list[tuple[_Plan, _Plan]] = []
    for plan in plans:
        if isinstance(plan, _Plan):
            if plan.quick is not None and mode != "now" and not valid(plan):
                use[id(plan)] = plan.quick
                behind.append((plan, plan.quick))
            else:
                use[id(plan)] = plan
    loads = list({id(u): u for u in use.values()}.values())
    paths: dict[int, Path | str] = {id(u): entry_paths(u.folder, u.key)[0] for u in loads if valid(u)}
    todo = [u for u in loads if id(u) not in paths]
    for plan in todo:  # CasADi's symbolic layer is not thread-safe: the C is generated here, serially
        try:
            plan.source = plan.generate()
        except (RuntimeError, OSError) as exc:
            plan.result = _fallback(plan.make(), f"generating C failed ({exc})", "build-failed", plan.label)
    built = [p for p in todo if p.result is None]
    for k, plan in enumerate(built):  # the labels say how far the builds are: [k/n]
        plan.label = f"[{k + 1}/{len(built)}] {plan.label}" if len(built) > 1 else plan.label

    def stale() -> str:
        # the C of every library built here was generated above: never generate it in a worker thread
        raise _BuildError("no C source for this library; run again")

    def library(plan: _Plan) -> Path | str:
        try:
            return _library(plan.key, plan.source, stale, plan.names, plan.compiler, plan.folder, plan.label)
        except (_BuildError, RuntimeError, OSError) as exc:
            return f"compiling failed ({exc})"  # the fallback is made below, in this thread

    workers = max(1, min(len(built), os.cpu_count() or 1))
    if workers > 1:
        with ThreadPoolExecutor(max_workers=workers) as pool:  # each thread waits on its compiler process
            paths.update(zip(map(id, built), pool.map(library, built), strict=True))
    else:
        paths.update((id(p), library(p)) for p in built)
    if mode == "background":
        for plan, quick in behind:
            if isinstance(paths.get(id(quick)), Path):  # the quick build works: the optimised one will too
                plan.source = quick.source  # the same C (None when the quick library was in the cache)
                _spawn_background(plan)
    out: list[list[ca.Function]] = []
    for plan in plans:
        if not isinstance(plan, _Plan):
            out.append(plan)
            continue
        plan = use[id(plan)]
        if plan.result is not None:
            out.append(plan.result)
        elif isinstance(paths[id(plan)], str):
            out.append(_fallback(plan.make(), str(paths[id(plan)]), "build-failed", plan.label))
        else:
            so = paths[id(plan)]
            try:
                out.append([ca.external(name, str(so), plan.external_options) for name in plan.names])
            except RuntimeError as exc:
                out.append(_fallback(plan.make(), f"loading failed ({exc})", "build-failed", plan.label))
    return out


def compiled(function: ca.Function, **options) -> ca.Function:
    """One Function through :func:`compile_functions`.

    Parameters
    ----------
    function : casadi.Function
        The Function.
    **options
        Keywords of :func:`compile_functions`.
    """
    return compile_functions([function], **options)[0]


_LOCAL_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"/\\]+)"', re.M)


def _local_headers(source: Path, text: str) -> dict[str, str]:
    """The files that ``text`` includes with ``#include "NAME"`` from the folder of ``source``, and theirs."""
    found: dict[str, str] = {}
    todo = _LOCAL_INCLUDE.findall(text)
    while todo:
        name = todo.pop(0)
        if name not in found:
            found[name] = (source.parent / name).read_text()
            todo += _LOCAL_INCLUDE.findall(found[name])
    return dict(sorted(found.items()))


def _unprefix(text: str, prefix: str, names: Sequence[str]) -> str:
    """``text`` with ``prefix`` removed from the symbols of the functions ``names`` (``catapult_cart_ode``,
    ``catapult_cart_ode_work``, ... become ``cart_ode``, ``cart_ode_work``, ...)."""
    if not prefix:
        return text
    alternatives = "|".join(re.escape(n) for n in sorted(names, key=len, reverse=True))
    return re.sub(rf"\b{re.escape(prefix)}(?=(?:{alternatives})(?:_\w*)?\b)", "", text)


def compile_c_source(source: str | os.PathLike[str], names: Sequence[str],
                     fallback: Callable[[], Sequence[ca.Function]], *, symbol_prefix: str = "",
                     compiled: bool | None = None, cache_dir: str | os.PathLike[str] | None = None,
                     flags: Sequence[str] | None = None, label: str | None = None) -> list[ca.Function]:
    """Compile a C file written by CasADi's code generator (cached by the hash of its text and of the headers
    it includes) and load ``names`` from it.

    Used for the shipped model library ``generated/c/catapult_model.c``, whose public symbols carry the prefix
    ``catapult_`` (so that they cannot collide in a C program): with ``symbol_prefix="catapult_"`` the same
    source is built with that prefix removed from the symbols of ``names``, so that :func:`casadi.external`
    loads each function under its own name (``cart_ode``), the name the Python side uses.

    Parameters
    ----------
    source : path
        The C file; the files it includes with ``#include "NAME"`` are read from its folder.
    names : sequence of str
        The functions to load from it, by their names without the prefix.
    fallback : callable
        Returns the same Functions for the virtual machine; called only when compilation is off or impossible.
    symbol_prefix : str
        What the C symbols of ``names`` start with (``"catapult_"``); empty when they are the names.
    compiled : bool, optional
        False returns ``fallback()``; the default follows ``CATAPULT_COMPILE``.
    cache_dir : path, optional
        The cache folder (default: see :func:`cache_folder`).
    flags : sequence of str, optional
        Compiler flags (default ``CATAPULT_CFLAGS`` or :data:`DEFAULT_FLAGS`).
    label : str, optional
        What the stderr messages call the build (default: the file name).

    Returns
    -------
    list of casadi.Function
        The loaded Functions, in the order of ``names``.
    """
    if not compilation_enabled(compiled):
        return list(fallback())
    compiler = Compiler.from_environment(flags)
    if compiler.executable is None:
        return _fallback(fallback(), f"no C compiler ({_missing(compiler)})", "no-compiler",
                         label or Path(source).name)
    try:
        path = Path(source)
        text = path.read_text()
        headers = _local_headers(path, text)
        key = _key([text, *(f"{n}\n{t}" for n, t in headers.items()), f"prefix={symbol_prefix}"], compiler, "")
        text = _unprefix(text, symbol_prefix, names)
        headers = {n: _unprefix(t, symbol_prefix, names) for n, t in headers.items()}
        so = _library(key, text, None, list(names), compiler, cache_folder(cache_dir), label or path.name,
                      headers)
        return [ca.external(name, str(so)) for name in names]
    except (_BuildError, RuntimeError, OSError) as exc:
        return _fallback(fallback(), f"compiling failed ({exc})", "build-failed", label or Path(source).name)


def _generate(functions: Sequence[ca.Function], with_jacobian: Sequence[str], second: Sequence[str] = ()) -> str:
    """C source of ``functions`` (and the derivatives named, see :func:`compile_functions`) from CasADi's code
    generator."""
    with tempfile.TemporaryDirectory(prefix="catapult-codegen-") as tmp:
        gen = ca.CodeGenerator("library.c", {"with_header": False, "with_mem": False})
        for f in functions:
            gen.add(f)
            if f.name() in with_jacobian or f.name() in second:
                gen.add(f.jacobian())
            if f.name() in second:
                adjoint = f.reverse(1)
                gen.add(adjoint)
                gen.add(adjoint.jacobian())
        gen.generate(str(Path(tmp)) + os.sep)
        return (Path(tmp) / "library.c").read_text()
