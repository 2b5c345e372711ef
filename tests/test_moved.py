"""The module paths of the flat layout still import, as the very modules of their new homes (catapult._moved),
and nothing in the repository uses them any more."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import textwrap
from pathlib import Path

from catapult._moved import MOVED

ROOT = Path(__file__).resolve().parents[1]


def test_every_old_path_is_the_new_module_with_a_deprecation_warning() -> None:
    # A fresh interpreter, so that no old path is in sys.modules before its import.
    script = textwrap.dedent(f"""
        import importlib, json, warnings
        out = {{}}
        for old, new in {sorted(MOVED.items())!r}:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                module = importlib.import_module(old)
            out[old] = {{"same": module is importlib.import_module(new), "name": module.__name__,
                         "warnings": [(w.category.__name__, str(w.message)) for w in caught
                                      if issubclass(w.category, DeprecationWarning)]}}
        print(json.dumps(out))
    """)
    done = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120,
                          check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert sorted(report) == sorted(MOVED)
    for old, new in MOVED.items():
        entry = report[old]
        assert entry["same"] and entry["name"] == new, (old, entry)
        assert entry["warnings"] == [["DeprecationWarning", f"{old} has moved to {new}: import it from there"]], old


def test_the_warning_reaches_the_user_s_script_under_the_default_filters(tmp_path: Path) -> None:
    # Python shows a DeprecationWarning by default only when it is attributed to __main__: the user's own import
    # line, not importlib's frames. And the module keeps its own spec, so importlib.reload still works.
    script = tmp_path / "launch_study.py"
    script.write_text("import importlib\nimport catapult.parameters\nimport catapult.model.parameters as m\n"
                      "m.P_NAMES = None\nimportlib.reload(m)\nprint(m.__spec__.name, type(m.P_NAMES).__name__)\n")
    done = subprocess.run([sys.executable, str(script)], cwd=ROOT, capture_output=True, text=True, timeout=120,
                          check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    assert f"{script}:2: DeprecationWarning: catapult.parameters has moved to catapult.model.parameters" in done.stderr
    assert done.stdout.split() == ["catapult.model.parameters", "tuple"]


def test_from_catapult_import_an_old_module_name() -> None:
    # ``from catapult import functions, parameters``: the form the README used; both are the new modules.
    code = "from catapult import functions, parameters; print(functions.__name__, parameters.__name__)"
    done = subprocess.run([sys.executable, "-W", "ignore::DeprecationWarning", "-c", code],
                          cwd=ROOT, capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.split() == ["catapult.runtime.functions", "catapult.model.parameters"]


def test_an_unknown_module_is_still_an_import_error() -> None:
    # The finder answers for the moved paths only.
    done = subprocess.run([sys.executable, "-c", "import catapult.no_such_module"], cwd=ROOT, capture_output=True,
                          text=True, timeout=120, check=False)
    assert done.returncode == 1 and "ModuleNotFoundError: No module named 'catapult.no_such_module'" in done.stderr


def _tracked(*suffixes: str) -> list[Path]:
    listed = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=False).stdout.split()
    if not listed:  # not a git checkout (an unpacked sdist): every file below the root
        listed = [p.relative_to(ROOT).as_posix() for p in ROOT.rglob("*") if p.is_file()]
    return [ROOT / rel for rel in listed if rel.endswith(suffixes) and not rel.startswith("generated/")]


def test_the_repository_uses_only_the_new_paths() -> None:
    old = re.compile(r"(?<![\w.])(" + "|".join(re.escape(m) for m in sorted(MOVED, key=len, reverse=True)) + r")\b")
    # ``from catapult import functions`` and ``from catapult.simulate import cli``: the moved module by its last name.
    parents: dict[str, set[str]] = {}
    for name in MOVED:
        parent, _, leaf = name.rpartition(".")
        parents.setdefault(parent, set()).add(leaf)
    from_forms = [re.compile(rf"from {re.escape(parent)} import ([\w, ()]+)") for parent in parents]
    this = Path(__file__).resolve()
    files = [p for p in _tracked(".py", ".md", ".ipynb", ".toml", ".in")
             if p.resolve() not in (this, ROOT / "catapult" / "_moved.py", ROOT / "catapult" / "__init__.py")]
    assert len(files) > 50
    hits = [f"{p.relative_to(ROOT)}: {m.group(1)}" for p in files for m in old.finditer(p.read_text())]
    for p in files:
        text = p.read_text()
        for parent, form in zip(parents, from_forms, strict=True):
            for m in form.finditer(text):
                names = {n.strip().split(" as ")[0] for n in m.group(1).strip("()").split(",")}
                hits += [f"{p.relative_to(ROOT)}: from {parent} import {n}" for n in sorted(names & parents[parent])]
    assert hits == [], hits
