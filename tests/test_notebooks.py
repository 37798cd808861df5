"""Every notebook in notebooks/ runs from top to bottom without an error, and uses only
the public API (``import seqopt``).

Executed in memory with nbclient (kernel python3, cwd the notebooks folder); the executed
copy is thrown away, so the repository keeps its notebooks unexecuted.
"""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

NOTEBOOK_DIR = Path(__file__).resolve().parent.parent / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
KERNEL = "python3"


@pytest.fixture(scope="session")
def kernel_name():
    """The python3 kernelspec, installed for this interpreter if there is none."""
    from jupyter_client.kernelspec import find_kernel_specs

    if KERNEL not in find_kernel_specs():
        subprocess.run([sys.executable, "-m", "ipykernel", "install", "--user", "--name", KERNEL],
                       check=True, capture_output=True)
    return KERNEL


def test_there_are_notebooks():
    assert NOTEBOOKS, f"no notebooks in {NOTEBOOK_DIR}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_runs(path, kernel_name):
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    # raises CellExecutionError, naming the cell, if any cell fails
    NotebookClient(nb, timeout=600, kernel_name=kernel_name,
                   resources={"metadata": {"path": str(NOTEBOOK_DIR)}}).execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors


def _seqopt_imports(nb) -> list[str]:
    """Every import of seqopt or of one of its modules in the notebook's code cells."""
    found = []
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        # IPython magics (%matplotlib inline) are not Python
        source = "\n".join(line for line in cell.source.splitlines()
                            if not line.lstrip().startswith(("%", "!")))
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, ast.Import):
                found += [a.name for a in node.names if a.name.split(".")[0] == "seqopt"]
            elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "seqopt":
                found.append(f"from {node.module}")
    return found


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_uses_only_the_public_api(path):
    import nbformat

    imports = _seqopt_imports(nbformat.read(path, as_version=4))
    assert imports and set(imports) == {"seqopt"}, imports


def test_the_import_check_sees_internal_imports():
    import nbformat

    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(
        "%matplotlib inline\nimport seqopt\nfrom seqopt.schema.problem import load_problem")])
    assert _seqopt_imports(nb) == ["seqopt", "from seqopt.schema.problem"]
