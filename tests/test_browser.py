"""Every lesson in a real browser: JupyterLab in headless Chromium.

Each notebook (a copy) is opened, run top to bottom, checked for error output, and
every slider is moved with the keyboard; its figure must change. A screenshot of
each lesson goes to build/screenshots/. Without Chromium the tests are skipped
with an install hint, except in CI (CI=true), where that is a failure.
"""

import json
import os
from pathlib import Path

import pytest

from tools import browser

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
SHOTS = ROOT / "build" / "screenshots"


@pytest.fixture(scope="module")
def lab():
    why = browser.unavailable()
    if why:
        if os.environ.get("CI"):
            pytest.fail(f"browser tests cannot run in CI: {why}")
        pytest.skip(why)
    with browser.jupyterlab(NOTEBOOKS) as (base, token), browser.chromium() as ctx:
        yield ctx, base, token


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_lesson_in_browser(lab, path):
    ctx, base, token = lab
    res = browser.run_notebook(ctx, base, token, path.name, screenshot=SHOTS / f"{path.stem}.png")
    assert res["errors"] == [], f"{path.name} shows error output in the browser: {res['errors'][:3]}"
    n_code = sum(c["cell_type"] == "code" for c in json.loads(path.read_text(encoding="utf-8"))["cells"])
    assert res["code_cells"] == n_code, f"{path.name}: the browser shows {res['code_cells']} of {n_code} code cells"
    if "explorer(" in path.read_text(encoding="utf-8"):
        assert res["sliders"], f"{path.name} builds sliders, but none appeared in the browser"
    stuck = [s["index"] for s in res["sliders"] if not s["changed"]]
    assert not stuck, f"{path.name}: moving slider(s) {stuck} did not change the figure"
