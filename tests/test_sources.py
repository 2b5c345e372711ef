"""``derivation.export.SOURCES`` (the files whose hashes stamp generated/) is complete: every module that the
export imports from the project, and every template it fills, is listed, less the few that cannot change an
artifact's content (each exempted with its reason)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from derivation.export import SOURCES

ROOT = Path(__file__).resolve().parents[1]

#: Project modules the export imports that do not shape any artifact's bytes.
EXEMPT = {
    "catapult/__init__.py": "the package's docstring, version and the old-path aliases",
    "catapult/_moved.py": "the old-path aliases (an import hook)",
    "catapult/contract/atomic.py": "how files are written (atomically), not what they hold",
    "derivation/__init__.py": "the package's docstring",
}


def _imported_files() -> set[str]:
    # A fresh interpreter, so that only what derivation.export pulls in is in sys.modules.
    code = ("import json, sys, derivation.export\n"
            "print(json.dumps(sorted(m.__file__ for n, m in sys.modules.items()\n"
            "    if n.split('.')[0] in ('catapult', 'derivation') and getattr(m, '__file__', None))))")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120,
                          check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    return {Path(f).resolve().relative_to(ROOT).as_posix() for f in json.loads(done.stdout.strip().splitlines()[-1])}


def test_every_imported_project_module_is_a_source() -> None:
    imported = _imported_files()
    assert "derivation/export.py" in imported and "catapult/contract/schema.py" in imported
    missing = sorted(imported - set(SOURCES) - set(EXEMPT))
    assert missing == [], f"derivation.export imports {missing}, which SOURCES does not list"


def test_every_template_is_a_source() -> None:
    templates = {p.relative_to(ROOT).as_posix() for p in (ROOT / "derivation" / "templates").glob("*.in")}
    assert templates and templates <= set(SOURCES), sorted(templates - set(SOURCES))


def test_every_source_exists_and_none_is_exempt() -> None:
    assert all((ROOT / rel).is_file() for rel in SOURCES), [rel for rel in SOURCES if not (ROOT / rel).is_file()]
    assert not set(SOURCES) & set(EXEMPT)
    assert all((ROOT / rel).is_file() for rel in EXEMPT)
