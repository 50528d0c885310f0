"""The tour notebook runs (quick sizes) and is kept without outputs in the repository."""

from pathlib import Path

import nbformat
import pytest

NB = Path(__file__).resolve().parents[1] / "notebooks" / "tour.ipynb"


def test_tour_is_stored_without_outputs():
    nb = nbformat.read(NB, as_version=4)
    for c in nb.cells:
        if c.cell_type == "code":
            assert c.outputs == [] and c.execution_count is None


@pytest.mark.slow
def test_tour_executes(tmp_path, monkeypatch):
    from nbclient import NotebookClient

    monkeypatch.setenv("JAXBLADE_TOUR_QUICK", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.read(NB, as_version=4)
    NotebookClient(nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    text = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    assert "calibrated" in text and "peak sigma_w" in text
