"""C library writer for the exported CasADi functions.

:func:`write_c_library` turns the model's CasADi Functions (``cart_ode``, its Jacobians, ``cart_outputs``,
...) into a self-contained C99 folder::

    {prefix}_model.c / {prefix}_model.h   every function, one CasADi CodeGenerator file (heap-free)
    {prefix}_params.h                     NP, parameter and state index macros, default parameter vector
    main.c                                example: fixed-step RK4 launch on cart_ode, CSV to stdout
    Makefile, CMakeLists.txt              static library lib{prefix}.a and the example {prefix}_example

Every file starts with a stamp line naming the hash of the sources it was derived from, and the output is
a pure function of the inputs (no dates, no paths), so a re-export with unchanged sources rewrites nothing
(:func:`catapult.contract.atomic.write_text_atomic` leaves identical files untouched).

The code compiles clean under ``gcc -std=c99 -Wall -Wextra -Werror -pedantic``. CasADi 3.8 has no option
that avoids ``-Wunused-parameter`` for the ``iw``, ``w`` and ``mem`` arguments of the functions that do not
use them (and for ``mem`` of ``*_release``); instead of a pragma, the writer adds ``(void)name;`` statements
for exactly the parameters that a function body never mentions (:func:`void_unused_parameters`, which reads
CasADi's own layout of the generated file). Nothing else in CasADi's output is changed, apart from the stamp
line, an include guard around the header and a final newline. ``main.c``, ``Makefile`` and
``CMakeLists.txt`` are filled from the package's templates ``derivation/templates/*.in`` (``@{FIELD}``
fields, :class:`string.Template`).

:func:`build_shared_library` and :func:`load_external` compile the folder into a shared object and load
the functions back with :func:`casadi.external` (tests, and users who want the compiled speed in Python).
"""

from __future__ import annotations

import math
import os
import re
import string
import subprocess
import tempfile
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import casadi

from catapult.contract.atomic import write_text_atomic

__all__ = [
    "CODEGEN_OPTIONS",
    "STRICT_CFLAGS",
    "build_shared_library",
    "c_macro_name",
    "load_external",
    "void_unused_parameters",
    "write_c_library",
]

#: Options of :class:`casadi.CodeGenerator`, all spelled out (most are CasADi 3.8's defaults) so that the
#: generated code does not change if a default changes.
CODEGEN_OPTIONS: dict[str, Any] = {
    # One header declaring every function, its NAME_SZ_* work sizes and the sparsity/name queries.
    "with_header": True,
    "casadi_real": "double",
    # CasADi's own integer type on 64-bit platforms; casadi.external checks that the sizes agree.
    "casadi_int": "long long int",
    # Plain C, no MATLAB entry point, no command-line main (main.c is ours), no Simulink S-function.
    "cpp": False,
    "mex": False,
    "main": False,
    "with_sfunction": False,
    # True would include <casadi/mem.h> (not shipped with the generated folder) and heap-allocating
    # memory objects; False keeps the plain (arg, res, iw, w, mem) interface with caller-owned arrays.
    "with_mem": False,
    # No printf at run time (and no <stdio.h>) in the model.
    "verbose_runtime": False,
    # Comments naming each function signature and MX instruction: readable, and deterministic.
    "verbose": True,
    # CASADI_SYMBOL_EXPORT on the public functions (dllexport on Windows; nothing on ELF).
    "with_export": True,
    "with_import": False,
    "include_math": True,
    # Scalars of SX functions are locals (stack, bounded at compile time), not part of the caller's w:
    # smaller w, and the compiler can keep them in registers. The heap is never used either way.
    "avoid_stack": False,
    # Auxiliary routines (casadi_copy, casadi_sq, ...) keep external linkage with the file prefix
    # (e.g. catapult_model_sq). Making them static would risk -Wunused-function for an unused routine.
    "static_aux": False,
    "inline_aux": False,
    "thread_safe": False,
}

#: The warning flags everything here must compile clean under (plus -O2 for the builds).
STRICT_CFLAGS: tuple[str, ...] = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")

_IDENT = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
_STAMP = re.compile(r"^[A-Za-z0-9:._+=-]+$")
# Names go into C comments and string literals: printable ASCII, no backslash, no quote, no comment marks.
_BAD_NAME = re.compile(r'[^\x20-\x7e]|["\\]|/\*|\*/')


# ----------------------------------------------------------------------------------------------- helpers
def c_macro_name(name: str) -> str:
    """Upper-case ``name`` and replace every character that is not a letter or digit by ``_``.

    Parameters
    ----------
    name : str
        A parameter or state name.

    Examples
    --------
    >>> c_macro_name("cart.mass_kg")
    'CART_MASS_KG'
    >>> c_macro_name("x_f")
    'X_F'
    """
    return re.sub(r"[^A-Za-z0-9]", "_", name).upper()


def _stamp_text(stamp: str) -> str:
    if not _STAMP.match(stamp):
        raise ValueError(f"stamp must be a non-empty hash string of [A-Za-z0-9:._+=-], got {stamp!r}")
    digest = stamp.removeprefix("sha256:")
    return f"Generated by catapult derive from sources sha256:{digest}. Do not edit."


def _c_double(value: float) -> str:
    """``%.17g`` of a finite double: a C literal that converts back to exactly ``value``."""
    return f"{value:.17g}"  # the same text as C printf("%.17g")


def _check_names(kind: str, names: Sequence[str], reserved: set[str]) -> list[str]:
    """Validate names and return their macro suffixes (unique, not reserved)."""
    macros: list[str] = []
    seen: dict[str, str] = {}
    for name in names:
        if not isinstance(name, str) or not name or _BAD_NAME.search(name):
            raise ValueError(
                f"{kind} name {name!r} must be non-empty printable ASCII without quotes, backslashes or comment marks"
            )
        macro = c_macro_name(name)
        if macro in reserved:
            raise ValueError(f"{kind} name {name!r} gives the macro suffix {macro}, which is reserved")
        if macro in seen:
            raise ValueError(f"{kind} names {seen[macro]!r} and {name!r} both give the macro suffix {macro}")
        seen[macro] = name
        macros.append(macro)
    return macros


def _dense_numel(function: casadi.Function, index: int) -> int | None:
    """Number of entries of input ``index`` if it is a dense column vector, else None."""
    sp = function.sparsity_in(index)
    if sp.size2() != 1 or not sp.is_dense():
        return None
    return sp.size1()


def _check_contract(functions: Sequence[casadi.Function], n_x: int, n_p: int) -> None:
    for f in functions:
        if not isinstance(f, casadi.Function):
            raise TypeError(f"expected casadi.Function, got {type(f).__name__}")
    names = [f.name() for f in functions]
    for name in names:
        if not _IDENT.match(name) or "__" in name:
            raise ValueError(f"function name {name!r} is not a plain C identifier")
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise ValueError(f"function names must be unique, repeated: {duplicates}")
    if "cart_ode" not in names:
        raise ValueError("the example main.c integrates cart_ode, which is not among the functions")
    cart_ode = functions[names.index("cart_ode")]
    sizes = [_dense_numel(cart_ode, i) for i in range(cart_ode.n_in())] if cart_ode.n_in() == 3 else []
    out = cart_ode.sparsity_out(0) if cart_ode.n_out() >= 1 else None
    if sizes != [n_x, 2, n_p] or out is None or out.size2() != 1 or not out.is_dense() or out.size1() != n_x:
        raise ValueError(
            f"cart_ode must be (x[{n_x}], u[2], p[{n_p}]) -> (xdot[{n_x}], ...) with dense column vectors, "
            f"got {cart_ode}"
        )
    for f in functions:
        for i in range(f.n_in()):
            if f.name_in(i) == "p" and _dense_numel(f, i) != n_p:
                raise ValueError(f"input p of {f.name()} must be a dense vector of {n_p} = len(p_names)")


# ------------------------------------------------------------------------- CasADi output post-processing
#: A function definition as CasADi writes one: the whole head on one line at column 0, ending in ``{``
#: (``static int casadi_f0(const casadi_real** arg, ..., int mem) {``); its body ends at a ``}`` at column 0.
_DEF_HEAD = re.compile(r"^[A-Za-z_][\w \t*]*?\b[A-Za-z_]\w*\(([^()]*)\)\s*\{\s*$")
_PARAM_NAME = re.compile(r"([A-Za-z_]\w*)\s*(?:\[[^\]]*\]\s*)*$")
#: Comments and string literals of a body, removed before looking for a parameter's name.
_NOT_CODE = re.compile(r'/\*.*?\*/|"(?:[^"\\\n]|\\.)*"', re.DOTALL)


def void_unused_parameters(src: str) -> str:
    """Add ``(void)name;`` to every function CasADi generated for each parameter its body never mentions.

    This is the portable C idiom that marks a parameter as deliberately unused: it keeps
    ``-Wunused-parameter`` (in ``-Wextra``) enabled for everything else, where a pragma or
    ``-Wno-unused-parameter`` would silence it for the whole file. CasADi 3.8 leaves ``iw``, ``w`` and
    ``mem`` unused in the bodies of SX functions and ``mem`` in ``*_release``. The source is read in
    CasADi's own layout (a definition's head on one line at column 0 ending in ``{``, its body up to the
    next ``}`` at column 0); a parameter that is used is left alone, so running this twice changes nothing.

    Parameters
    ----------
    src : str
        C source as CasADi's ``CodeGenerator`` writes it.

    Returns
    -------
    str
        The source with one line of casts inserted right after the head of each such function.
    """
    lines = src.split("\n")
    out: list[str] = []
    for i, line in enumerate(lines):
        out.append(line)
        head = _DEF_HEAD.match(line)
        if head is None:
            continue
        declared = [d.strip() for d in head.group(1).split(",")]
        params = [m.group(1) for d in declared if d not in ("", "void", "...") and (m := _PARAM_NAME.search(d))]
        end = next((k for k in range(i + 1, len(lines)) if lines[k].startswith("}")), len(lines))
        body = _NOT_CODE.sub(" ", "\n".join(lines[i + 1: end]))
        unused = [p for p in params if not re.search(rf"\b{re.escape(p)}\b", body)]
        if unused:
            out.append("  " + " ".join(f"(void){p};" for p in unused) + " /* unused parameters */")
    return "\n".join(out)


def _finish(text: str) -> str:
    """Unix line ends, no trailing blank lines, exactly one final newline."""
    return text.replace("\r\n", "\n").rstrip("\n") + "\n"


def _casadi_sources(functions: Sequence[casadi.Function], base: str, stamp_line: str) -> tuple[str, str]:
    """Generate ``{base}.c`` and ``{base}.h`` in a temporary folder and return their post-processed text."""
    with tempfile.TemporaryDirectory(prefix="catapult-codegen-") as tmp:
        generator = casadi.CodeGenerator(f"{base}.c", dict(CODEGEN_OPTIONS))
        for f in functions:
            generator.add(f)
        generator.generate(str(tmp) + os.sep)
        c_text = (Path(tmp) / f"{base}.c").read_text(encoding="utf-8")
        h_text = (Path(tmp) / f"{base}.h").read_text(encoding="utf-8")
        for text in (c_text, h_text):
            # CasADi 3.8 embeds no path, date or address; refuse rather than ship one if a version does.
            if tmp in text or Path(tmp).name in text:
                raise RuntimeError("CasADi embedded the temporary folder name in the generated code")
    c_text = f"/* {stamp_line} */\n" + void_unused_parameters(c_text)
    guard = f"{base.upper()}_H"
    h_text = (
        f"/* {stamp_line} */\n#ifndef {guard}\n#define {guard}\n\n"
        + h_text.rstrip("\n")
        + f"\n\n#endif /* {guard} */\n"
    )
    return _finish(c_text), _finish(h_text)


# ------------------------------------------------------------------------------------------ other files
def _params_header(
    prefix: str,
    stamp_line: str,
    p_names: Sequence[str],
    p_default: Sequence[float],
    p_macros: Sequence[str],
    x_names: Sequence[str],
    x_macros: Sequence[str],
) -> str:
    up = prefix.upper()
    guard = f"{up}_PARAMS_H"
    width = len(str(max(len(p_names), len(x_names)) - 1))
    lines = [
        f"/* {stamp_line} */",
        "/* Parameter vector p and state vector x of the exported functions.",
        " *",
        " * Parameters (index  name = default):",
    ]
    lines += [
        f" *   {i:>{width}}  {name} = {_c_double(v)}"
        for i, (name, v) in enumerate(zip(p_names, p_default, strict=True))
    ]
    lines += [" *", " * State x (index  name):"]
    lines += [f" *   {i:>{width}}  {name}" for i, name in enumerate(x_names)]
    lines += [
        " */",
        f"#ifndef {guard}",
        f"#define {guard}",
        "",
        "/* Number of parameters (length of p). */",
        f"#define {up}_NP {len(p_names)}",
        "",
        "/* Index of each parameter in p. */",
    ]
    lines += [f"#define {up}_P_{macro} {i}" for i, macro in enumerate(p_macros)]
    lines += [
        "",
        "/* Default parameter vector, in index order; %.17g, so every value converts back exactly. */",
        f"#define {up}_P_DEFAULT {{ \\",
    ]
    lines += [
        f"    {_c_double(v)}{',' if i + 1 < len(p_default) else ''} /* [{i}] {name} */ \\"
        for i, (name, v) in enumerate(zip(p_names, p_default, strict=True))
    ]
    lines += ["  }", "", "/* Parameter names, in index order. */", f"#define {up}_P_NAMES {{ \\"]
    lines += [f'    "{name}"{"," if i + 1 < len(p_names) else ""} \\' for i, name in enumerate(p_names)]
    lines += [
        "  }",
        "",
        "/* Number of states (length of x). */",
        f"#define {up}_NX {len(x_names)}",
        "",
        "/* Index of each state in x. */",
    ]
    lines += [f"#define {up}_X_{macro} {i}" for i, macro in enumerate(x_macros)]
    lines += ["", "/* State names, in index order. */", f"#define {up}_X_NAMES {{ \\"]
    lines += [f'    "{name}"{"," if i + 1 < len(x_names) else ""} \\' for i, name in enumerate(x_names)]
    lines += ["  }", "", f"#endif /* {guard} */"]
    return _finish("\n".join(lines))


class _Template(string.Template):
    """``string.Template`` with ``@{NAME}`` fields (``@@`` for a literal ``@``): C, Make and CMake all use ``$``."""

    delimiter = "@"


def _fill(template_name: str, **fields: str) -> str:
    """The package template ``derivation/templates/TEMPLATE_NAME`` with every ``@{FIELD}`` filled.

    Raises ``KeyError`` naming a field the template needs but ``fields`` lacks.
    """
    text = (resources.files("derivation") / "templates" / template_name).read_text(encoding="utf-8")
    return _finish(_Template(text).substitute(fields))


# ------------------------------------------------------------------------------------------------ public
def write_c_library(
    functions: Sequence[casadi.Function],
    out_dir: Path,
    *,
    p_names: Sequence[str],
    p_default: Sequence[float],
    x_names: Sequence[str],
    stamp: str,
    prefix: str = "catapult",
    x_init: Mapping[str, float] | None = None,
    motor_thrust: float = 100.0,
    print_every: int = 100,
) -> list[Path]:
    """Write the C library of ``functions`` and its example into ``out_dir``.

    Parameters
    ----------
    functions
        The CasADi Functions to export, each under its own name; ``cart_ode(x[NX], u[2], p[NP]) ->
        xdot[NX]`` must be among them (the example integrates it). Every input named ``p`` must have
        ``len(p_names)`` entries.
    out_dir
        Folder to write into; created if missing. Other files in it are left alone.
    p_names, p_default
        Names (e.g. ``"cart.mass_kg"``) and default values of the flat parameter vector, in index order.
        The defaults must be finite.
    x_names
        Names of the states, in index order (``x_f, y_f, z_f, phi, theta, psi, U, V, W, P, Q, R``).
    stamp
        Hash of the sources the functions were derived from; written into the first line of every file.
    prefix
        File and macro prefix: ``{prefix}_model.c``, ``lib{prefix}.a``, ``{PREFIX}_NP``, ...
    x_init
        Initial state of the example by state name; states not given start at 0.
    motor_thrust
        Default constant motor thrust of the example [N] (its third argument overrides it).
    print_every
        Default number of RK4 steps between two printed rows (its fifth argument overrides it).

    Returns
    -------
    list of pathlib.Path
        The files written, sorted: ``CMakeLists.txt``, ``Makefile``, ``main.c``, ``{prefix}_model.c``,
        ``{prefix}_model.h``, ``{prefix}_params.h``. Each is written atomically and only if its content
        changed; the content depends on the arguments only (byte-identical between runs).

    Raises
    ------
    ValueError
        Inconsistent or unusable arguments: lengths that differ, a non-finite default, names that give the
        same C macro, a cart_ode that does not match the contract, an invalid prefix or stamp.
    """
    if not _IDENT.match(prefix):
        raise ValueError(f"prefix must be a C identifier starting with a letter, got {prefix!r}")
    stamp_line = _stamp_text(stamp)
    p_names, x_names = list(p_names), list(x_names)
    values = [float(v) for v in p_default]
    if len(values) != len(p_names):
        raise ValueError(f"{len(p_names)} parameter names but {len(values)} default values")
    if not p_names:
        raise ValueError("the parameter vector must not be empty")
    if not x_names:
        raise ValueError("the state vector must not be empty")
    bad = [name for name, v in zip(p_names, values, strict=True) if not math.isfinite(v)]
    if bad:
        raise ValueError(f"default values must be finite; not finite: {bad}")
    p_macros = _check_names("parameter", p_names, {"DEFAULT", "NAMES"})
    x_macros = _check_names("state", x_names, {"NAMES"})
    if print_every < 1 or int(print_every) != print_every:
        raise ValueError(f"print_every must be a positive integer, got {print_every!r}")
    if not math.isfinite(motor_thrust):
        raise ValueError(f"motor_thrust must be finite, got {motor_thrust!r}")
    init = dict(x_init or {})
    unknown = sorted(set(init) - set(x_names))
    if unknown:
        raise ValueError(f"x_init names states that do not exist: {unknown}")
    x0 = [float(init.get(name, 0.0)) for name in x_names]
    if not all(math.isfinite(v) for v in x0):
        raise ValueError("x_init values must be finite")
    functions = list(functions)
    _check_contract(functions, len(x_names), len(p_names))

    base = f"{prefix}_model"
    model_c, model_h = _casadi_sources(functions, base, stamp_line)
    fields = {
        "STAMP": stamp_line,
        "PREFIX": prefix,
        "UP": prefix.upper(),
        "MOTOR": _c_double(float(motor_thrust)),
        "EVERY": str(int(print_every)),
        "X_INIT": "\n".join(
            f"  {_c_double(v)}{',' if i + 1 < len(x0) else ''} /* {name} */"
            for i, (name, v) in enumerate(zip(x_names, x0, strict=True))
        ),
    }
    texts = {
        f"{base}.c": model_c,
        f"{base}.h": model_h,
        f"{prefix}_params.h": _params_header(prefix, stamp_line, p_names, values, p_macros, x_names, x_macros),
        "main.c": _fill("main.c.in", **fields),
        "Makefile": _fill("Makefile.in", **fields),
        "CMakeLists.txt": _fill("CMakeLists.txt.in", **fields),
    }
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in texts.items():
        path = out / name
        write_text_atomic(path, text)
        written.append(path)
    return sorted(written)


def build_shared_library(
    c_dir: Path,
    build_dir: Path,
    *,
    prefix: str = "catapult",
    cc: str = "gcc",
    timeout_s: float = 300.0,
) -> Path:
    """Compile ``{prefix}_model.c`` of ``c_dir`` into ``build_dir/lib{prefix}_model.so``.

    Flags: ``-shared -fPIC -O2`` and :data:`STRICT_CFLAGS` (so any warning fails the build), ``-lm``. The
    object is compiled under a temporary name and moved into place, so a library already loaded from the
    same path keeps its (unlinked) file.

    Parameters
    ----------
    c_dir
        Folder written by :func:`write_c_library`.
    build_dir
        Folder for the shared object; created if missing.
    prefix
        The prefix given to :func:`write_c_library`.
    cc
        C compiler command.
    timeout_s
        Time limit of the compiler run [s].

    Returns
    -------
    pathlib.Path
        Path of the shared object.

    Raises
    ------
    RuntimeError
        The compiler failed (its stderr is in the message).
    """
    source = Path(c_dir) / f"{prefix}_model.c"
    if not source.is_file():
        raise FileNotFoundError(source)
    out_dir = Path(build_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"lib{prefix}_model.so"
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=out_dir)
    os.close(fd)
    command = [cc, *STRICT_CFLAGS, "-O2", "-shared", "-fPIC", "-o", tmp_name, str(source), "-lm"]
    try:
        result = subprocess.run(command, capture_output=True, text=True, timeout=timeout_s, check=False)
        if result.returncode != 0:
            raise RuntimeError(f"{' '.join(command)} failed with status {result.returncode}:\n{result.stderr}")
        os.replace(tmp_name, target)
    finally:
        Path(tmp_name).unlink(missing_ok=True)
    return target


def load_external(name: str, so_path: Path) -> casadi.Function:
    """Load function ``name`` from the shared object ``so_path`` (see :func:`casadi.external`).

    Parameters
    ----------
    name
        Name of the exported function, e.g. ``"cart_ode"``.
    so_path
        Shared object from :func:`build_shared_library`.

    Returns
    -------
    casadi.Function
        The compiled function, with the names and sparsities of the original.
    """
    path = Path(so_path)
    if not path.is_file():
        raise FileNotFoundError(path)
    return casadi.external(name, str(path.resolve()))
