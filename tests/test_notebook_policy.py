"""The stored notebooks follow one output policy, and the code is lint-clean."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
MARK = "NBVAL_CHECK_OUTPUT"


def test_there_are_notebooks():
    names = [p.stem for p in NOTEBOOKS]
    assert names[:2] == ["00_start_here", "01_tilt_from_gravity"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_only_checked_cells_store_outputs(path):
    nb = json.loads(path.read_text(encoding="utf-8"))
    assert nb["metadata"]["kernelspec"]["name"] == "python3"
    checked = 0
    for i, cell in enumerate(nb["cells"]):
        if cell["cell_type"] != "code":
            continue
        src = "".join(cell["source"])
        if MARK in src:
            checked += 1
            assert isinstance(cell["execution_count"], int), f"cell {i}: checked cell was never run"
            assert cell["outputs"], f"cell {i}: checked cell stores no output to compare"
            for o in cell["outputs"]:
                assert o["output_type"] in ("stream", "execute_result"), f"cell {i}: {o['output_type']}"
                if o["output_type"] == "stream":
                    assert o["name"] == "stdout", f"cell {i}: stores stderr"
                else:
                    assert set(o["data"]) == {"text/plain"}, f"cell {i}: stores {set(o['data'])}"
        else:
            assert cell["outputs"] == [] and cell["execution_count"] is None, (
                f"cell {i} stores outputs; run tools/refresh_outputs.py {path.relative_to(ROOT)}"
            )
    assert checked >= 1, "every lesson checks at least one quoted number"


def test_ruff_is_clean():
    ruff = shutil.which("ruff", path=str(Path(sys.executable).parent)) or shutil.which("ruff")
    assert ruff, "ruff is not installed in the course environment"
    res = subprocess.run([ruff, "check", "imu_lab", "tests", "notebooks", "tools", "course.py", "conftest.py"],
                         cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
