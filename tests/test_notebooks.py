"""Execute every notebook in ``notebooks/`` headless (MPLBACKEND=Agg) with the venv's ``python3`` kernel.

A notebook passes when every cell runs without error (the notebooks assert what they show). An empty
``notebooks/`` folder is a failure, not a skip: the notebooks are part of the deliverable.

Executing them takes ~20 s (a kernel each, notebook 03 solves a dozen NLPs), so it is marked ``slow``: it runs
in ``make test-slow``, which CI (``.ci/run``) runs after the default suite. That they are saved clean is
checked in the default suite.
"""

from __future__ import annotations

import json
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

NOTEBOOK_DIR = Path(__file__).resolve().parents[1] / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
CELL_TIMEOUT_S = 600


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS or [None], ids=[p.name for p in NOTEBOOKS] or ["no-notebooks"])
def test_notebook_executes(path: Path | None, monkeypatch: pytest.MonkeyPatch) -> None:
    assert path is not None, f"no notebook found in {NOTEBOOK_DIR}"
    # The kernel inherits this environment: headless matplotlib.
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(nb, timeout=CELL_TIMEOUT_S, kernel_name="python3",
                            resources={"metadata": {"path": str(NOTEBOOK_DIR)}})
    try:
        client.execute()
    except CellExecutionError as exc:
        pytest.fail(f"{path.name}: a cell failed:\n{exc}", pytrace=False)
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    assert errors == []


@pytest.mark.parametrize("path", NOTEBOOKS or [None], ids=[p.name for p in NOTEBOOKS] or ["no-notebooks"])
def test_notebook_saved_clean(path: Path | None) -> None:
    # Kept small and reviewable in git: no outputs, no execution counts, the python3 kernel.
    assert path is not None, f"no notebook found in {NOTEBOOK_DIR}"
    raw = json.loads(path.read_text(encoding="utf-8"))
    nbformat.validate(nbformat.reads(json.dumps(raw), as_version=4))
    for cell in raw["cells"]:
        if cell["cell_type"] == "code":
            assert cell["outputs"] == [] and cell["execution_count"] is None, f"{path.name}: clear the outputs"
    assert raw["metadata"]["kernelspec"]["name"] == "python3"
