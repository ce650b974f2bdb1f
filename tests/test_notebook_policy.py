"""The stored notebooks follow one output policy, and the code is lint-clean.

In CI (CI=true) these checks read the notebooks as they are in the working tree. On a
student's machine a notebook that JupyterLab has saved (with outputs, or with the
student's own answers) is checked as it was committed instead, so working through a
lesson does not turn the suite red; set CI=true to check your working copies.
"""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
MARK = "NBVAL_CHECK_OUTPUT"
STRICT = bool(os.environ.get("CI"))


def committed(path: Path) -> str | None:
    """The notebook's text at git HEAD, or None (not a git checkout, or not committed)."""
    rel = path.relative_to(ROOT).as_posix()
    try:
        res = subprocess.run(["git", "show", f"HEAD:{rel}"], cwd=ROOT, capture_output=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return res.stdout.decode("utf-8") if res.returncode == 0 else None


def stored_text(path: Path) -> str:
    """What the policy applies to: the working copy in CI, else the committed copy if the two differ."""
    text = path.read_text(encoding="utf-8")
    if STRICT:
        return text
    head = committed(path)
    return head if head is not None and head != text else text


def test_there_are_notebooks():
    names = [p.stem for p in NOTEBOOKS]
    assert names[:2] == ["00_start_here", "01_tilt_from_gravity"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_only_checked_cells_store_outputs(path):
    nb = json.loads(stored_text(path))
    assert nb["metadata"]["kernelspec"]["name"] == "python3"
    assert "widgets" not in nb["metadata"], "saved widget state; run tools/refresh_outputs.py on it"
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
    changed = [p for p in NOTEBOOKS if stored_text(p) != p.read_text(encoding="utf-8")]
    targets = ["imu_lab", "tests", "tools", "benchmarks", "course.py", "conftest.py"]
    targets += [str(p.relative_to(ROOT)) for p in NOTEBOOKS if p not in changed]
    res = subprocess.run([ruff, "check", *targets], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
    for p in changed:  # a student's edited notebook: lint what was committed
        rel = str(p.relative_to(ROOT))
        res = subprocess.run([ruff, "check", "--stdin-filename", rel, "-"], cwd=ROOT, input=stored_text(p),
                             capture_output=True, text=True)
        assert res.returncode == 0, res.stdout + res.stderr
