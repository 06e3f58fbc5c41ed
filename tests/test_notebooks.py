"""Notebooks: every notebooks/*.ipynb executes without a cell error at its small size
(JAXMPS_NOTEBOOK_SMALL=1, a few-second run), in a temporary working directory; ours are committed
without outputs."""

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))
OURS = ("quickstart.ipynb", "stokes2_validation.ipynb", "calibration.ipynb")


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_executes_small(path, tmp_path, monkeypatch):
    monkeypatch.setenv("JAXMPS_NOTEBOOK_SMALL", "1")  # the kernel inherits the environment
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(nb, timeout=600, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # raises CellExecutionError naming the cell on any error
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    if path.name in OURS:
        assert any(o.get("name") == "stdout" and "SMALL run" in o.get("text", "")
                   for o in outputs), "the notebook did not take its SMALL switch"
        assert any("image/png" in o.get("data", {}) for o in outputs), "no figure drawn"


def test_our_notebooks_exist_and_are_committed_without_outputs():
    names = {p.name for p in NOTEBOOKS}
    assert set(OURS) <= names
    for path in NOTEBOOKS:
        if path.name not in OURS:
            continue
        nb = nbformat.read(path, as_version=4)
        nbformat.validate(nb)
        for cell in nb.cells:
            if cell.cell_type == "code":
                assert cell.outputs == [] and cell.execution_count is None, path.name
