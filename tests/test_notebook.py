"""The DEM course's week-6 notebook (docs/notebooks/week6.ipynb) is a deliverable: it is
executed here from the first cell to the last on a fresh kernel of this interpreter, and a cell
that raises fails the test. Its cells assert the runs against the closed forms, so this is also
a test of the physics it teaches. The notebook is stored without outputs."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import nbformat
import pytest
from ipykernel.kernelspec import write_kernel_spec
from jupyter_client.kernelspec import KernelSpecManager
from jupyter_client.manager import KernelManager
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = ROOT / "docs" / "notebooks" / "week6.ipynb"
#: A cell may take this long: the first run of a sliding sphere compiles own_solver's kernel
#: (about 30 s on a cold numba cache, on a busy machine more); the whole notebook takes ~40 s.
CELL_TIMEOUT_S = 600


def _kernel(tmp_path: Path) -> KernelManager:
    """A kernel manager for ``python3`` run by this interpreter (the project's venv) from a
    kernelspec written into ``tmp_path``: nothing registered in the user's or the system's
    Jupyter folders, and no other ``python3`` kernel found there can stand in. It talks over
    local sockets in ``tmp_path`` (no TCP port)."""
    kernels = tmp_path / "kernels"
    write_kernel_spec(kernels / "python3")
    specs = KernelSpecManager(kernel_dirs=[str(kernels)])
    assert specs.get_kernel_spec("python3").argv[0] == sys.executable
    return KernelManager(kernel_name="python3", kernel_spec_manager=specs, transport="ipc",
                         ip=str(tmp_path / "kernel"),
                         connection_file=str(tmp_path / "connection.json"))


def test_the_notebook_is_stored_without_outputs():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code, "a notebook without code"
    assert all(c.outputs == [] and c.execution_count is None for c in code)


@pytest.mark.slow
def test_week6_notebook_runs_and_every_cell_passes(tmp_path, monkeypatch):
    # the kernel inherits this environment: its results folders (tempfile.mkdtemp) and
    # IPython's and Jupyter's files go under tmp_path
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    monkeypatch.setenv("IPYTHONDIR", str(tmp_path / "ipython"))
    monkeypatch.setenv("JUPYTER_RUNTIME_DIR", str(tmp_path / "runtime"))
    monkeypatch.setenv("JUPYTER_PLATFORM_DIRS", "1")
    monkeypatch.delenv("WORKBENCH_CONFIG", raising=False)
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = NotebookClient(nb, km=_kernel(tmp_path), timeout=CELL_TIMEOUT_S,
                            kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}})
    started = time.monotonic()
    # raises CellExecutionError, naming the cell, when a cell fails; the kernel is shut down
    # either way (cleanup_kc: the client did not create its kernel manager)
    client.execute(cleanup_kc=True)
    print(f"week6.ipynb: {len(nb.cells)} cells in {time.monotonic() - started:.1f} s")
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.execution_count for c in code), "every code cell ran"
    errors = [o for c in code for o in c.outputs if o.output_type == "error"]
    assert not errors
    assert any(o.output_type == "display_data" for c in code for o in c.outputs), \
        "the plots were drawn"
    assert list(tmp_path.glob("week6-*/hertz/summary.json")), "the runs wrote their folders"
