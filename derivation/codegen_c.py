"""C library writer for the exported CasADi functions.

:func:`write_c_library` turns the model's CasADi Functions (``cart_ode``, its Jacobians, ``cart_outputs``,
...) into a self-contained C99 folder::

    {prefix}_model.c / {prefix}_model.h   every function as {prefix}_NAME, one CasADi CodeGenerator file
                                          (heap-free); the header documents each function and defines the
                                          layout macros
    {prefix}_params.h                     NP, NX, parameter and state index macros, default parameter vector,
                                          the motor's thrust range
    main.c                                example: fixed-step RK4 launch on {prefix}_cart_ode, CSV to stdout
    Makefile, CMakeLists.txt              static library lib{prefix}_model.a and the example {prefix}_example;
                                          CMake installs an exported target {prefix}_model::{prefix}_model

Symbols. Every public function is ``{prefix}_NAME`` (``catapult_cart_ode``, ``catapult_cart_ode_work``,
...): a bare ``cart_ode`` would collide in a firmware image. The Functions are renamed before CasADi sees
them (:func:`_renamed`, which inlines each into an identical copy under the new name: the generated body
is the same instruction list). The Python names stay unprefixed: :func:`load_external` and
:mod:`catapult.runtime.functions` load ``cart_ode`` by its contract name.

Documentation. The header documents every function from the contract (:class:`catapult.contract.model.
Signature` and the output layouts :data:`catapult.contract.model.OUTPUTS`): each input and output with its
``arg``/``res`` index, size and, for a vector, every element in order with its unit; macros for all of it
(``CATAPULT_NX``, ``CATAPULT_X_THETA``, ``CATAPULT_NU``, ``CATAPULT_CART_OUTPUTS_TRACK_INDEX``, ``_SIZE``,
``_OFFSET``, ``CATAPULT_TRACK_XDOT_M``, ...). Nothing is typed by hand, and two names that would give the
same macro are refused.

Every file starts with a stamp line naming the hash of the sources it was derived from, and the output is
a pure function of the inputs (no dates, no paths), so a re-export with unchanged sources rewrites nothing
(:func:`catapult.contract.atomic.write_text_atomic` leaves identical files untouched).

The code compiles clean under :data:`STRICT_CFLAGS` (``gcc -std=c99 -Wall -Wextra -Wmissing-prototypes
-Werror -pedantic``): ``{prefix}_model.c`` includes its own header, so every public function has a
prototype, and CasADi's auxiliary routines are static. CasADi 3.8 has no option that avoids
``-Wunused-parameter`` for the ``iw``, ``w`` and ``mem`` arguments of the functions that do not use them
(and for ``mem`` of ``*_release``); instead of a pragma, the writer adds ``(void)name;`` statements for
exactly the parameters that a function body never mentions (:func:`void_unused_parameters`, which reads
CasADi's own layout of the generated file). Nothing else in CasADi's output is changed, apart from the stamp
line, the include of the header, the documentation inserted into the header, an include guard around it
and a final newline. ``main.c``, ``Makefile`` and ``CMakeLists.txt`` are filled from the package's templates
``derivation/templates/*.in`` (``@{FIELD}`` fields, :class:`string.Template`).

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
from catapult.contract.layout import Entry, Layout
from catapult.contract.model import Signature

__all__ = [
    "CODEGEN_OPTIONS",
    "STRICT_CFLAGS",
    "build_shared_library",
    "c_macro_name",
    "c_symbol",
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
    # Auxiliary routines (casadi_copy, casadi_sq, ...) are static: they are no part of the library's
    # interface and have no prototype in the header (-Wmissing-prototypes). CasADi writes only the
    # routines the functions use, so none is unused (-Wunused-function).
    "static_aux": True,
    "inline_aux": False,
    "thread_safe": False,
}

#: The warning flags everything here must compile clean under (plus -O2 for the builds).
STRICT_CFLAGS: tuple[str, ...] = ("-std=c99", "-Wall", "-Wextra", "-Wmissing-prototypes", "-Werror", "-pedantic")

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


def _check_layout(kind: str, layout: Layout) -> None:
    """A layout the header can document: scalar entries with printable names and units."""
    if not isinstance(layout, Layout):
        raise TypeError(f"{kind}: expected a catapult.contract.layout.Layout, got {type(layout).__name__}")
    for item in layout.items:
        if not isinstance(item, Entry) or item.size != 1:
            raise ValueError(f"{kind} {layout.name!r}: item {item.name!r} is not a scalar entry")
    _check_names(f"{kind} {layout.name!r} entry", layout.names, set())
    for text in (*layout.units, *(e.doc for e in layout.items)):
        if _BAD_NAME.search(text):
            raise ValueError(f"{kind} {layout.name!r}: {text!r} has quotes, backslashes or comment marks")


def _check_contract(functions: Sequence[casadi.Function], signatures: Mapping[str, Signature],
                    output_layouts: Mapping[str, Layout]) -> dict[str, Layout]:
    """Check the Functions against their signatures; return the layout of every input name.

    Every Function must have a signature of the same name with the same input and output names and sizes;
    every input name must have the same layout wherever it occurs, except ``u``, whose entries differ
    between the bodies (attached pair, cart alone, UAV); every column output must have a layout in
    ``output_layouts`` of its size.
    """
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
    shared: dict[str, Layout] = {}
    for f in functions:
        sig = signatures.get(f.name())
        if sig is None:
            raise ValueError(f"function {f.name()} has no signature (its inputs and outputs cannot be documented)")
        found = {"inputs": [[f.name_in(i), f.size1_in(i), f.size2_in(i)] for i in range(f.n_in())],
                 "outputs": [[f.name_out(i), f.size1_out(i), f.size2_out(i)] for i in range(f.n_out())]}
        if found != sig.record():
            raise ValueError(f"{f.name()}: inputs and outputs {found}: expected those of its signature "
                             f"{sig.record()}")
        for i, layout in enumerate(sig.inputs):
            _check_layout("input", layout)
            if _dense_numel(f, i) != layout.size:
                raise ValueError(f"input {layout.name} of {f.name()} must be a dense column vector")
            if layout.name != "u" and shared.setdefault(layout.name, layout) != layout:
                raise ValueError(f"input {layout.name} of {f.name()} has another layout than elsewhere")
        for name, rows, cols in sig.outputs:
            if cols == 1:
                layout = output_layouts.get(name)
                if layout is None or layout.size != rows:
                    raise ValueError(f"output {name} of {f.name()}: no layout of {rows} entries in output_layouts")
                _check_layout("output", layout)
    cart_ode = signatures["cart_ode"]
    if cart_ode.input_names != ("x", "u", "p") or [layout.size for layout in cart_ode.inputs][1] != 2 or \
            cart_ode.outputs[0][:2] != ("xdot", cart_ode.inputs[0].size):
        raise ValueError(f"cart_ode must be (x[NX], u[2], p[NP]) -> (xdot[NX], ...), got {cart_ode.record()}")
    return shared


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


def _renamed(function: casadi.Function, name: str) -> casadi.Function:
    """``function`` under the name ``name``: the same inputs, outputs and instruction list.

    The Function is called on its own symbolic inputs and inlined (an SX Function is evaluated
    symbolically, an MX one inlined with ``always_inline``), so CasADi generates the same body under the new
    name (checked in tests/test_codegen_c.py).
    """
    inputs = function.sx_in() if function.is_a("SXFunction") else function.mx_in()
    return casadi.Function(name, inputs, function.call(inputs, True, False), function.name_in(),
                           function.name_out())


def c_symbol(prefix: str, name: str) -> str:
    """The C symbol of the exported function ``name``: ``catapult_cart_ode`` for ``("catapult", "cart_ode")``.

    Parameters
    ----------
    prefix : str
        The library's prefix (:func:`write_c_library`).
    name : str
        The function's contract name.
    """
    return f"{prefix}_{name}"


def _casadi_sources(functions: Sequence[casadi.Function], base: str, prefix: str, stamp_line: str,
                    docs: Mapping[str, list[str]], preamble: list[str]) -> tuple[str, str]:
    """Generate ``{base}.c`` and ``{base}.h`` in a temporary folder and return their post-processed text.

    ``docs`` holds the comment block and macros of each function (inserted right before its declarations
    in the header), ``preamble`` the lines after the include guard.
    """
    with tempfile.TemporaryDirectory(prefix="catapult-codegen-") as tmp:
        generator = casadi.CodeGenerator(f"{base}.c", dict(CODEGEN_OPTIONS))
        for f in functions:
            generator.add(_renamed(f, c_symbol(prefix, f.name())))
        generator.generate(str(tmp) + os.sep)
        c_text = (Path(tmp) / f"{base}.c").read_text(encoding="utf-8")
        h_text = (Path(tmp) / f"{base}.h").read_text(encoding="utf-8")
        for text in (c_text, h_text):
            # CasADi 3.8 embeds no path, date or address; refuse rather than ship one if a version does.
            if tmp in text or Path(tmp).name in text:
                raise RuntimeError("CasADi embedded the temporary folder name in the generated code")
    c_text = f'/* {stamp_line} */\n#include "{base}.h"\n' + void_unused_parameters(c_text)
    lines = h_text.rstrip("\n").split("\n")
    for f in functions:
        head = f"int {c_symbol(prefix, f.name())}(const casadi_real** arg,"
        at = [i for i, line in enumerate(lines) if line.startswith(head)]
        if len(at) != 1:
            raise RuntimeError(f"CasADi's header does not declare {c_symbol(prefix, f.name())} once")
        lines[at[0]:at[0]] = ["", *docs[f.name()]]
    guard = f"{base.upper()}_H"
    h_text = "\n".join([f"/* {stamp_line} */", f"#ifndef {guard}", f"#define {guard}", "", *preamble, "",
                        *lines, "", f"#endif /* {guard} */"])
    return _finish(c_text), _finish(h_text)


# ------------------------------------------------------------------------------------ header documentation
class _Macros:
    """The macros of the headers, refusing a name given twice (two names that give the same macro)."""

    def __init__(self, up: str) -> None:
        self.up = up
        self.defined: dict[str, str] = {}

    def define(self, parts: Sequence[str], value: object, comment: str = "") -> str:
        """The line ``#define UP_PART1_PART2 value /* comment */`` (parts upper-cased by :func:`c_macro_name`)."""
        name = "_".join([self.up, *(c_macro_name(part) for part in parts)])
        if name in self.defined:
            raise ValueError(f"{name} would be defined twice ({self.defined[name]} and {'_'.join(parts)}): "
                             "rename an input, output or entry")
        self.defined[name] = "_".join(parts)
        return f"#define {name} {value}" + (f" /* {comment} */" if comment else "")


def _entry_comment(entry: Entry) -> str:
    return f"[{entry.unit}] {entry.doc}".rstrip()


def _layout_lines(layout: Layout, indent: str) -> list[str]:
    """Comment lines listing the entries of ``layout``: index, name, unit, doc."""
    width = len(str(layout.size - 1))
    return [f" *{indent}{i:>{width}}  {e.name} {_entry_comment(e)}".rstrip() for i, e in enumerate(layout.items)]


def _entry_macros(macros: _Macros, parts: Sequence[str], layout: Layout) -> list[str]:
    """``#define UP_PARTS_ENTRY i`` for every entry of ``layout``."""
    return [macros.define([*parts, e.name], i, f"{e.name} {_entry_comment(e)}") for i, e in enumerate(layout.items)]


def _sparsity_lines(sp: casadi.Sparsity) -> list[str]:
    """The nonzeros of a sparse matrix output by column: CasADi's compressed column storage."""
    colind, row = sp.colind(), sp.row()
    lines = []
    for j in range(sp.size2()):
        rows = row[colind[j]:colind[j + 1]]
        where = f"nonzeros {colind[j]}-{colind[j + 1] - 1}" if rows else "no nonzeros"
        lines.append(f" *         column {j}: {where}, rows {' '.join(map(str, rows)) or '-'}")
    return lines


def _function_doc(function: casadi.Function, sig: Signature, symbol: str, macros: _Macros,
                  global_inputs: Mapping[str, str], output_layouts: Mapping[str, Layout]) -> list[str]:
    """The comment block and the macros of one function, as lines."""
    fn = function.name()
    lines = [f"/* {symbol}: {sig.doc}.", " *", " * Inputs: arg[i] points at input i, a dense column vector "
             "(0: all zeros).", " *"]
    defs: list[str] = []
    offset = 0
    for i, layout in enumerate(sig.inputs):
        where = global_inputs.get(layout.name)
        lines.append(f" *   arg[{i}] {layout.name}[{layout.size}]" + (f": {where}" if where else ":"))
        if layout.name != "p":
            lines += _layout_lines(layout, "       ")
        defs += [macros.define([fn, layout.name, "index"], i, f"arg[] index of {layout.name}"),
                 macros.define([fn, layout.name, "size"], layout.size, "entries"),
                 macros.define([fn, layout.name, "offset"], offset, "start in a packed copy of all inputs")]
        if layout.name == "u":
            defs += _entry_macros(macros, [fn, "u"], layout)
        offset += layout.size
    defs.append(macros.define([fn, "in", "size"], offset, "entries of all inputs"))
    lines += [" *", " * Outputs: res[i] points at the storage of output i (0: not wanted).", " *"]
    offset = 0
    for i, (name, rows, cols) in enumerate(sig.outputs):
        sp = function.sparsity_out(i)
        nnz = sp.nnz()
        if cols == 1:
            layout = output_layouts[name]
            lines.append(f" *   res[{i}] {name}[{rows}]: entries {macros.up}_{c_macro_name(name)}_*")
            lines += _layout_lines(layout, "       ")
        else:
            lines.append(f" *   res[{i}] {name}: {rows} x {cols} matrix, {nnz} nonzeros in CasADi's compressed column "
                         f"storage ({symbol}_sparsity_out({i}))")
            lines += _sparsity_lines(sp)
        defs += [macros.define([fn, name, "index"], i, f"res[] index of {name}"),
                 macros.define([fn, name, "size"], nnz, "entries (nonzeros)"),
                 macros.define([fn, name, "offset"], offset, "start in a packed copy of all outputs")]
        if cols != 1:
            defs += [macros.define([fn, name, "rows"], rows), macros.define([fn, name, "cols"], cols)]
        offset += nnz
    defs.append(macros.define([fn, "out", "size"], offset, "entries of all outputs"))
    lines += [" *", f" * Work arrays: arg[{symbol}_SZ_ARG], res[{symbol}_SZ_RES],",
              f" * iw[{symbol}_SZ_IW], w[{symbol}_SZ_W]; returns 0 on success.", " */"]
    return lines + defs


def _model_docs(functions: Sequence[casadi.Function], signatures: Mapping[str, Signature],
                output_layouts: Mapping[str, Layout], inputs: Mapping[str, Layout], prefix: str,
                macros: _Macros) -> tuple[list[str], dict[str, list[str]]]:
    """The preamble of the model header (calling convention, shared layouts) and each function's block."""
    up = macros.up
    base = f"{prefix}_model"
    pre = [
        f"/* {base}: the exported functions of the model, as C99 (CasADi's calling convention).",
        " *",
        f" * Each function NAME is {prefix}_NAME(const casadi_real** arg, casadi_real** res, casadi_int* iw,",
        " * casadi_real* w, int mem): arg[i] points at input i, res[i] at output i (0 when not wanted), iw and w",
        f" * are work arrays of {prefix}_NAME_SZ_IW and {prefix}_NAME_SZ_W entries, arg and res arrays of",
        f" * {prefix}_NAME_SZ_ARG and {prefix}_NAME_SZ_RES pointers (a C array of length 0 needs +1); mem is",
        f" * {prefix}_NAME_checkout() after {prefix}_NAME_incref(). It returns 0 on success. Nothing allocates",
        " * memory.",
        " *",
        f" * Sizes and positions are macros: {up}_<FUNCTION>_<PORT>_INDEX / _SIZE / _OFFSET for each input and",
        f" * output ({up}_CART_ODE_X_INDEX, {up}_CART_OUTPUTS_TRACK_SIZE, ...; _OFFSET is the start in one",
        f" * buffer holding all inputs, or all outputs, in order), {up}_<INPUT>_<ENTRY> and",
        f" * {up}_<OUTPUT>_<ENTRY> for the entries of the vectors ({up}_U_F_MOTOR, {up}_TRACK_XDOT_M). The",
        f" * state x and the parameters p are in {prefix}_params.h ({up}_NX, {up}_X_THETA, {up}_NP,",
        f" * {up}_P_CART_MASS_KG).",
        " */",
        f'#include "{prefix}_params.h"',
    ]
    global_inputs = {"x": f"the state, {up}_X_* ({prefix}_params.h)",
                     "p": f"the parameters, {up}_P_* ({prefix}_params.h)"}
    for name, layout in inputs.items():
        if name in global_inputs:
            continue
        users = [f.name() for f in functions if name in signatures[f.name()].input_names]
        pre += ["", f"/* Input {name}[{layout.size}] of {', '.join(prefix + '_' + u for u in users)}: */",
                macros.define(["n" + name], layout.size, "entries")]
        pre += _entry_macros(macros, [name], layout)
        global_inputs[name] = f"{up}_{c_macro_name(name)}_*"
    cart_u = signatures["cart_ode"].inputs[1]
    users = [f.name() for f in functions if any(layout.name == "u" and layout == cart_u
                                                 for layout in signatures[f.name()].inputs)]
    pre += ["", f"/* Input u[{cart_u.size}] of {', '.join(prefix + '_' + u for u in users)} (the attached pair).",
            f" * The other functions that take a u take another: use {up}_<FUNCTION>_U_* for them. */",
            macros.define(["nu"], cart_u.size, "entries")]
    pre += _entry_macros(macros, ["u"], cart_u)
    seen: set[str] = set()
    outs = []
    for f in functions:
        for name, _, cols in signatures[f.name()].outputs:
            if cols == 1 and name not in seen:
                seen.add(name)
                outs += _entry_macros(macros, [name], output_layouts[name])
    pre += ["", "/* Entries of the vector outputs, by output name (the same layout in every function). */", *outs]
    docs = {}
    for f in functions:
        docs[f.name()] = _function_doc(f, signatures[f.name()], c_symbol(prefix, f.name()), macros,
                                       {**global_inputs, "u": ""}, output_layouts)
    return pre, docs


# ------------------------------------------------------------------------------------------ other files
def _c_real(value: float) -> str:
    """``%.17g`` with a decimal point: a double literal, also when ``value`` is integral."""
    text = _c_double(value)
    text = text if any(c in text for c in ".en") else text + ".0"
    return f"({text})" if text.startswith("-") else text


def _params_header(prefix: str, stamp_line: str, p_layout: Layout, p_default: Sequence[float], x_layout: Layout,
                   motor_force_range: tuple[float, float], macros: _Macros) -> str:
    up = macros.up
    guard = f"{up}_PARAMS_H"
    p_names, x_names = list(p_layout.names), list(x_layout.names)
    width = len(str(max(len(p_names), len(x_names)) - 1))
    lines = [
        f"/* {stamp_line} */",
        "/* Parameter vector p and state vector x of the exported functions.",
        " *",
        " * Parameters (index  name [unit] = default):",
    ]
    lines += [
        f" *   {i:>{width}}  {e.name} [{e.unit}] = {_c_double(v)}"
        for i, (e, v) in enumerate(zip(p_layout.items, p_default, strict=True))
    ]
    lines += [" *", " * State x (index  name [unit]):"]
    lines += [f" *   {i:>{width}}  {e.name} [{e.unit}] {e.doc}".rstrip() for i, e in enumerate(x_layout.items)]
    lines += [
        " */",
        f"#ifndef {guard}",
        f"#define {guard}",
        "",
        "/* Number of parameters (length of p). */",
        macros.define(["np"], len(p_names)),
        "",
        "/* Index of each parameter in p. */",
    ]
    lines += [macros.define(["p", name], i) for i, name in enumerate(p_names)]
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
        macros.define(["nx"], len(x_names)),
        "",
        "/* Index of each state in x. */",
    ]
    lines += [macros.define(["x", name], i) for i, name in enumerate(x_names)]
    lines += ["", "/* State names, in index order. */", f"#define {up}_X_NAMES {{ \\"]
    lines += [f'    "{name}"{"," if i + 1 < len(x_names) else ""} \\' for i, name in enumerate(x_names)]
    low, high = motor_force_range
    lines += [
        "  }",
        "",
        "/* Thrust range of the linear motor, F_motor [N]: the largest braking (negative) and pushing force.",
        " * Not part of p: the functions take any F_motor, the example refuses one outside this range. */",
        macros.define(["motor", "min", "force", "N"], _c_real(low)),
        macros.define(["motor", "max", "force", "N"], _c_real(high)),
        "",
        f"#endif /* {guard} */",
    ]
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
    signatures: Mapping[str, Signature],
    output_layouts: Mapping[str, Layout],
    p_default: Sequence[float],
    stamp: str,
    motor_force_range: tuple[float, float],
    uav_max_thrust: str,
    prefix: str = "catapult",
    x_init: Mapping[str, float] | None = None,
    motor_thrust: float = 100.0,
    print_every: int = 100,
) -> list[Path]:
    """Write the C library of ``functions`` and its example into ``out_dir``.

    Parameters
    ----------
    functions
        The CasADi Functions to export, each under its own name (the C symbol is ``{prefix}_NAME``);
        ``cart_ode(x[NX], u[2], p[NP]) -> xdot[NX]`` must be among them (the example integrates it).
    out_dir
        Folder to write into; created if missing. Other files in it are left alone.
    signatures
        The signature of every function by name (:data:`catapult.contract.model.FUNCTIONS`): its inputs'
        layouts, output names and sizes and a one-line doc, all documented in the header. Each Function must
        match its signature; an input name has the same layout everywhere except ``u``.
    output_layouts
        The layout of every column output by output name (:data:`catapult.contract.model.OUTPUTS`).
    p_default
        Default values of the parameter vector (the input ``p``), in index order; finite.
    stamp
        Hash of the sources the functions were derived from; written into the first line of every file.
    motor_force_range
        Smallest and largest motor thrust ``u[0]`` of ``cart_ode`` [N] (``{PREFIX}_MOTOR_MIN_FORCE_N``,
        ``_MAX_FORCE_N``): the example refuses a thrust outside it with exit status 2.
    uav_max_thrust
        The entry of ``p`` that bounds the UAV thrust ``u[1]`` (e.g. ``"uav.max_thrust_N"``): the example
        refuses a UAV thrust outside ``[0, p[that entry]]`` with exit status 2.
    prefix
        Symbol, file and macro prefix: ``{prefix}_cart_ode``, ``{prefix}_model.c``, ``lib{prefix}_model.a``,
        ``{PREFIX}_NP``, ...
    x_init
        Initial state of the example by state name; states not given start at 0.
    motor_thrust
        Default constant motor thrust of the example [N] (its third argument overrides it); within
        ``motor_force_range``.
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
        Inconsistent or unusable arguments: a Function that does not match its signature, a non-finite
        default, names that give the same C macro, an invalid prefix, stamp or motor range.
    """
    if not _IDENT.match(prefix):
        raise ValueError(f"prefix must be a C identifier starting with a letter, got {prefix!r}")
    stamp_line = _stamp_text(stamp)
    functions = list(functions)
    inputs = _check_contract(functions, signatures, output_layouts)
    p_layout, x_layout = inputs.get("p"), inputs["x"]
    if p_layout is None or p_layout.size == 0:
        raise ValueError("the parameter vector p must be an input and must not be empty")
    values = [float(v) for v in p_default]
    if len(values) != p_layout.size:
        raise ValueError(f"{p_layout.size} parameters but {len(values)} default values")
    bad = [name for name, v in zip(p_layout.names, values, strict=True) if not math.isfinite(v)]
    if bad:
        raise ValueError(f"default values must be finite; not finite: {bad}")
    for reserved, layout in (({"DEFAULT", "NAMES"}, p_layout), ({"NAMES"}, x_layout)):
        _check_names(f"{layout.name} entry", layout.names, reserved)
    if uav_max_thrust not in p_layout.names:
        raise ValueError(f"uav_max_thrust = {uav_max_thrust!r}: expected an entry of p")
    low, high = (float(v) for v in motor_force_range)
    if not (math.isfinite(low) and math.isfinite(high) and low <= 0.0 < high):
        raise ValueError(f"motor_force_range = {motor_force_range!r}: expected finite (low <= 0 < high) [N]")
    if print_every < 1 or int(print_every) != print_every:
        raise ValueError(f"print_every must be a positive integer, got {print_every!r}")
    if not (math.isfinite(motor_thrust) and low <= motor_thrust <= high):
        raise ValueError(f"motor_thrust = {motor_thrust!r}: expected a finite value in motor_force_range")
    init = dict(x_init or {})
    unknown = sorted(set(init) - set(x_layout.names))
    if unknown:
        raise ValueError(f"x_init names states that do not exist: {unknown}")
    x0 = [float(init.get(name, 0.0)) for name in x_layout.names]
    if not all(math.isfinite(v) for v in x0):
        raise ValueError("x_init values must be finite")

    up = prefix.upper()
    macros = _Macros(up)
    params_h = _params_header(prefix, stamp_line, p_layout, values, x_layout, (low, high), macros)
    preamble, docs = _model_docs(functions, signatures, output_layouts, inputs, prefix, macros)
    base = f"{prefix}_model"
    model_c, model_h = _casadi_sources(functions, base, prefix, stamp_line, docs, preamble)
    fields = {
        "STAMP": stamp_line,
        "PREFIX": prefix,
        "UP": up,
        "ODE": c_symbol(prefix, "cart_ode"),
        "MOTOR": _c_double(float(motor_thrust)),
        "UAV_MAX": f"{up}_P_{c_macro_name(uav_max_thrust)}",
        "UAV_MAX_NAME": uav_max_thrust,
        "EVERY": str(int(print_every)),
        "X_INIT": "\n".join(
            f"  {_c_double(v)}{',' if i + 1 < len(x0) else ''} /* {name} */"
            for i, (name, v) in enumerate(zip(x_layout.names, x0, strict=True))
        ),
    }
    texts = {
        f"{base}.c": model_c,
        f"{base}.h": model_h,
        f"{prefix}_params.h": params_h,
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


def load_external(name: str, so_path: Path, *, prefix: str = "catapult") -> casadi.Function:
    """Load the exported function ``name`` from the shared object ``so_path`` (see :func:`casadi.external`).

    Parameters
    ----------
    name
        Contract name of the function, e.g. ``"cart_ode"``; the symbol loaded is ``{prefix}_{name}``.
    so_path
        Shared object from :func:`build_shared_library`.
    prefix
        The prefix given to :func:`write_c_library`.

    Returns
    -------
    casadi.Function
        The compiled function, named as its C symbol (``catapult_cart_ode``), with the input and output
        names and the sparsities of the original.
    """
    path = Path(so_path)
    if not path.is_file():
        raise FileNotFoundError(path)
    return casadi.external(c_symbol(prefix, name), str(path.resolve()))
