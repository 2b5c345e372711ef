"""The documentation names only what the repository holds, and cites nothing outside it.

The documents (``README.md``, ``docs/*.md``, ``benchmarks/README.md`` and the markdown cells of
``notebooks/*.ipynb``) are scanned for

* **repository paths** in inline code (``catapult/model/parameters.py``, ``derivation/templates/``,
  ``generated/NAME.casadi``): a word holding a ``/`` whose first component is an entry at the root of the
  repository that ``.gitignore`` does not ignore (``catapult``, ``tests``, ``docs``, ...) or the name of a package
  folder (``contract``, ``simulate``, ...: a path that starts there has lost its parent). Every other path is one
  a user creates (``out/launch``, ``DIR/samples.csv``, ``.venv/bin/python``, ``/tmp/catapult_c``) and is not
  checked. Upper-case words (``NAME``, ``KEY``) and ``*`` are placeholders: the path must then match at least one
  file. Fenced code blocks are commands and are not scanned;
* **links** ``[text](target#anchor)``: the target, resolved from the document's folder, is a file or folder of
  the repository, and the anchor a heading of the markdown document it points to (GitHub's anchors);
* **dotted names** ``catapult.x.y`` and ``derivation.x`` anywhere in the text: the longest prefix that is a
  module or package of the repository, then each further part an attribute defined at the top level of that
  module (or in the body of a class defined there), read from the source with :mod:`ast` (nothing is imported,
  so the whole file runs in a fraction of a second).

A last test reads every text file of the repository for citations of files outside it (the shared folder
beside the checkout, the old design document, absolute paths of the machine).

The expected values are the files on disk, the headings and the definitions in the sources; the scanner itself
is checked on made-up text with paths, links and names that do not exist.
"""

from __future__ import annotations

import ast
import fnmatch
import json
import re
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# --------------------------------------------------------------------------------------------- the documents


@cache
def _ignore_patterns() -> tuple[str, ...]:
    lines = (ROOT / ".gitignore").read_text().splitlines()
    return tuple(line.strip().rstrip("/") for line in lines if line.strip() and not line.startswith("#"))


def _ignored(rel: Path) -> bool:
    """Whether ``.gitignore`` (or git itself) ignores the file or folder ``rel`` (relative to the root)."""
    if rel.parts and rel.parts[0] == ".git":
        return True
    for pattern in _ignore_patterns():
        if "/" in pattern:
            if rel.as_posix() == pattern or rel.as_posix().startswith(pattern + "/"):
                return True
        elif any(fnmatch.fnmatch(part, pattern) for part in rel.parts):
            return True
    return False


@cache
def repository_files() -> tuple[Path, ...]:
    """Every file of the repository (what ``.gitignore`` leaves), relative to the root."""
    found = []
    stack = [ROOT]
    while stack:
        folder = stack.pop()
        for child in folder.iterdir():
            rel = child.relative_to(ROOT)
            if _ignored(rel):
                continue
            if child.is_dir():
                stack.append(child)
            else:
                found.append(rel)
    return tuple(sorted(found))


@cache
def anchors() -> frozenset[str]:
    """First components that make a path the repository's: the root's entries and the package folders' names."""
    root_entries = {p.name for p in ROOT.iterdir() if not _ignored(p.relative_to(ROOT))}
    packages = {rel.parent.name for rel in repository_files() if rel.name == "__init__.py"}
    return frozenset(root_entries | packages)


def documents() -> dict[str, str]:
    """``{name: markdown}`` of every document scanned (a notebook's markdown cells joined)."""
    docs = {p.relative_to(ROOT).as_posix(): p.read_text() for p in
            [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), ROOT / "benchmarks" / "README.md"]}
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        cells = json.loads(path.read_text())["cells"]
        docs[path.relative_to(ROOT).as_posix()] = "\n\n".join(
            "".join(c["source"]) for c in cells if c["cell_type"] == "markdown")
    return docs


# ---------------------------------------------------------------------------------------------------- paths
_FENCE = re.compile(r"^```.*?^```", re.M | re.S)
_INLINE = re.compile(r"`([^`\n]+)`")
_LINK = re.compile(r"\]\(([^)\s]+)\)")
_PATH = re.compile(r"^[A-Za-z0-9_.*][A-Za-z0-9_.*/-]*$")
_PLACEHOLDER = re.compile(r"(?<![A-Za-z0-9])[A-Z][A-Z0-9]+(?![A-Za-z0-9])")


def _inline_words(text: str) -> list[str]:
    """The words of the inline code spans of ``text`` (fenced code blocks are commands: not scanned)."""
    return [w.rstrip(".,;:") for span in _INLINE.findall(_FENCE.sub("", text)) for w in span.split()]


def _exists(path: str) -> bool:
    if (ROOT / path).exists():
        return True
    pattern = _PLACEHOLDER.sub("*", path).rstrip("/")
    return "*" in pattern and any(fnmatch.fnmatch(rel.as_posix(), pattern) or
                                               fnmatch.fnmatch(rel.as_posix(), pattern + "/*")
                                               for rel in repository_files())


def missing_paths(text: str) -> list[str]:
    """The repository paths named in the inline code of ``text`` that do not exist (the rule: module docstring).

    A word is a path when it holds a ``/``; it is the repository's when its first component is one of
    :func:`anchors`, and otherwise one the user creates (``out/...``, a run folder's files), not checked.
    """
    return [word for word in _inline_words(text) if "/" in word and _PATH.match(word)
            and word.split("/")[0] in anchors() and not _exists(word)]


def heading_anchors(text: str) -> set[str]:
    """The anchors of the headings of a markdown ``text`` as GitHub makes them (lower case, punctuation dropped,
    spaces to hyphens)."""
    titles = re.findall(r"^#{1,6}\s+(.+?)\s*$", _FENCE.sub("", text), re.M)
    return {re.sub(r"[^\w\- ]", "", t.replace("`", "")).strip().lower().replace(" ", "-") for t in titles}


def broken_links(document: str, text: str) -> list[str]:
    """The relative link targets of ``text`` (the document ``document``, relative to the root) that do not land
    on a file or folder of the repository (resolved from the document's folder), or whose ``#anchor`` is no
    heading of the markdown document they point to."""
    bad = []
    for target in _LINK.findall(_FENCE.sub("", text)):
        path, _, anchor = target.partition("#")
        if "://" in path or path.startswith("mailto:"):
            continue
        if not path:  # an anchor in the document itself
            if anchor not in heading_anchors(text):
                bad.append(target)
            continue
        resolved = ((ROOT / document).parent / path).resolve()
        if not resolved.is_relative_to(ROOT) or _ignored(resolved.relative_to(ROOT)) or not resolved.exists():
            bad.append(target)
        elif anchor and resolved.suffix == ".md" and anchor not in heading_anchors(resolved.read_text()):
            bad.append(target)
    return bad


# ---------------------------------------------------------------------------------------------- dotted names
_DOTTED = re.compile(r"(?<![\w./-])((?:catapult|derivation)(?:\.[A-Za-z_]\w*)+)")


@cache
def _module_file(name: str) -> Path | None:
    base = ROOT.joinpath(*name.split("."))
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


@cache
def _top_level(path: Path) -> dict[str, ast.AST | None]:
    """Names a module defines at its top level (a class maps to its node, to look inside it)."""
    names: dict[str, ast.AST | None] = {}
    for node in ast.parse(path.read_text()).body:
        names.update(_defined(node))
    return names


def _defined(node: ast.AST) -> dict[str, ast.AST | None]:
    if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
        return {node.name: None}
    if isinstance(node, ast.ClassDef):
        return {node.name: node}
    if isinstance(node, ast.Assign):
        return {t.id: None for target in node.targets for t in ast.walk(target) if isinstance(t, ast.Name)}
    if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
        return {node.target.id: None}
    if isinstance(node, (ast.Import, ast.ImportFrom)):
        return {(a.asname or a.name).split(".")[0]: None for a in node.names}
    if isinstance(node, (ast.If, ast.Try)):
        found: dict[str, ast.AST | None] = {}
        for child in [*node.body, *getattr(node, "orelse", []), *getattr(node, "finalbody", []),
                      *(s for h in getattr(node, "handlers", []) for s in h.body)]:
            found.update(_defined(child))
        return found
    return {}


def unresolved(name: str) -> str | None:
    """Why the dotted ``name`` does not resolve in the repository's sources, or None when it does."""
    parts = name.split(".")
    k = len(parts)
    while k > 0 and _module_file(".".join(parts[:k])) is None:
        k -= 1
    if k == 0:
        return f"{name}: no module {parts[0]}"
    scope: dict[str, ast.AST | None] = _top_level(_module_file(".".join(parts[:k])))
    for depth, attribute in enumerate(parts[k:]):
        where = ".".join(parts[:k + depth])
        if attribute not in scope:
            return f"{name}: {where} has no {attribute!r}"
        node = scope[attribute]
        if node is None:
            return None  # a function, constant or import: its own attributes are not followed
        scope = {}
        for child in node.body:
            scope.update(_defined(child))
    return None


def unresolved_names(text: str) -> list[str]:
    """Why each dotted ``catapult.`` / ``derivation.`` name of ``text`` that does not resolve fails."""
    reasons = (unresolved(m.rstrip(".")) for m in sorted(set(_DOTTED.findall(text))))
    return [r for r in reasons if r is not None]


# ---------------------------------------------------------------------------------------------------- tests
DOCUMENTS = documents()


@pytest.mark.parametrize("name", sorted(DOCUMENTS))
def test_every_path_the_docs_name_exists(name: str) -> None:
    assert missing_paths(DOCUMENTS[name]) == [], f"{name} names paths the repository does not hold"


@pytest.mark.parametrize("name", sorted(DOCUMENTS))
def test_every_module_the_docs_name_resolves(name: str) -> None:
    assert unresolved_names(DOCUMENTS[name]) == [], f"{name} names modules or attributes that do not exist"


def test_the_architecture_is_linked_from_the_readme() -> None:
    assert "docs/architecture.md" in DOCUMENTS, "docs/architecture.md is missing"
    assert "](docs/architecture.md" in DOCUMENTS["README.md"], "README.md does not link docs/architecture.md"


# The character classes keep this file from naming what it forbids (a plain grep finds no match here).
_OUTSIDE = re.compile(r"DES[I]GN\.md|\.\./shared|(?<![\w.])/wor[k]/")
#: The text files scanned for such citations: every source, document, template and build file (the serialised
#: CasADi Functions and the data are not prose).
_TEXT_SUFFIXES = (".py", ".md", ".ipynb", ".toml", ".txt", ".in", ".c", ".h", ".cfg")
_TEXT_NAMES = ("Makefile", "run", ".gitignore")


def test_no_repository_file_cites_a_path_outside_the_repository() -> None:
    files = [rel for rel in repository_files() if rel.suffix in _TEXT_SUFFIXES or rel.name in _TEXT_NAMES]
    assert len(files) > 100 and Path("README.md") in files
    hits = [f"{rel}:{n}: {line.strip()}" for rel in files for n, line in
            enumerate((ROOT / rel).read_text(errors="replace").splitlines(), 1) if _OUTSIDE.search(line)]
    assert hits == [], "citations of files outside the repository:\n" + "\n".join(hits)


@pytest.mark.parametrize("name", sorted(DOCUMENTS))
def test_every_link_of_the_docs_lands_in_the_repository(name: str) -> None:
    assert broken_links(name, DOCUMENTS[name]) == []


# -------------------------------------------------------------------------------------- the scanner checked
_MADE_UP = """
The schema is in `catapult/contract/schema.py` and the floors in [the doc](docs/architecture.md#the-floors);
the templates in `derivation/templates/`, one artifact per function `generated/NAME.casadi`, the benches
`benchmarks/bench_*.py`, a test per command `tests/test_cli_NAME.py`. Not there:
`catapult/model/no_such_module.py`, `derivation/templates/nothing.in`,
`contract/schema.py` (the old flat layout), `generated/NAME.nothing` and [a link](docs/no_such_page.md).
Outputs a user creates are not checked: `out/launch/summary.json`, `my.toml`, `DIR/samples.csv`,
`/tmp/catapult_c`, `--out my_generated`.

```sh
catapult simulate --out out/nowhere/catapult/not_checked.py
```
"""


def test_scanner_reports_missing_paths_and_only_those() -> None:
    assert missing_paths(_MADE_UP) == ["catapult/model/no_such_module.py", "derivation/templates/nothing.in",
                                       "contract/schema.py", "generated/NAME.nothing"]
    assert broken_links("README.md", _MADE_UP) == ["docs/no_such_page.md"]
    # From a document in a folder, a link resolves from there; leaving the repository is broken too, and so is
    # an anchor that is no heading of its target.
    assert broken_links("benchmarks/README.md", "[up](../README.md#testing), [out](../../elsewhere.md), "
                                                "[gone](../README.md#no-such-section)") == [
        "../../elsewhere.md", "../README.md#no-such-section"]
    assert broken_links("README.md", "## The `catapult` command, once\n[here](#the-catapult-command-once), "
                                     "[not](#the-catapult-command)") == ["#the-catapult-command"]


def test_resolver_reports_missing_modules_and_attributes() -> None:
    text = ("`catapult.model.parameters.CatapultConfig`, catapult.contract.layout.Layout.pack, "
            "`catapult.runtime.functions.load`, derivation.paper.discrepancies(), catapult.cli.app.COMMANDS; "
            "catapult.parameters_gone, `catapult.model.parameters.NoSuchConfig`, "
            "catapult.contract.layout.Layout.no_such_method and derivation.nothing.")
    assert unresolved_names(text) == [
        "catapult.contract.layout.Layout.no_such_method: catapult.contract.layout.Layout has no 'no_such_method'",
        "catapult.model.parameters.NoSuchConfig: catapult.model.parameters has no 'NoSuchConfig'",
        "catapult.parameters_gone: catapult has no 'parameters_gone'",
        "derivation.nothing: derivation has no 'nothing'",
    ]


def test_outside_citations_are_recognised() -> None:
    # Made-up lines: the forbidden document (spelled in pieces), the shared folder, an absolute work path.
    assert _OUTSIDE.search("see " + "DES" + "IGN.md, section 3")
    assert _OUTSIDE.search("read ../sha" + "red/notes.txt") and _OUTSIDE.search("in /wor" + "k/main/README.md")
    assert not _OUTSIDE.search("docs/architecture.md#conventions and ../README.md")


def test_the_readme_states_the_parameter_vector_s_length() -> None:
    # The README quotes the shape of p where it shows the batch evaluation: the contract's P.size.
    from catapult.contract.schema import P

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    stated = set(re.findall(r"\bp\b`? `?\((\d+),\)", text))
    assert stated == {str(P.size)}, stated
