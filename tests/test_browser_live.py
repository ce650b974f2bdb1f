"""A live lesson in a real browser: lesson 01's live view, fed by the fake phone, in JupyterLab in headless Chromium.

A fake phone (imu_lab.recordings.fake_phone, replaying the SIMULATED course session) serves on
127.0.0.1; a copy of notebook 01 whose live cell points at it is run with Run All; the live figure
must change, Stop must stop it, and Save must write a file that ``imu_lab.load_phyphox`` loads.
Every wait is bounded; the fake phone, the kernel and JupyterLab are stopped at the end.
Without Chromium the test is skipped with an install hint, except in CI (CI=true).
"""

import json
import os
import time
from pathlib import Path

import pytest

import imu_lab
from imu_lab.recordings.fake_phone import FakePhone
from tools import browser

ROOT = Path(__file__).resolve().parent.parent
LESSON = ROOT / "notebooks" / "01_tilt_from_gravity.ipynb"
LIVE_CELL = 'view = live_view("tilt", url=None)'


def _copy_pointing_at(url: str, saved: Path, folder: Path) -> Path:
    """Lesson 01 with its live cell given the fake phone's address and the file Save writes."""
    nb = json.loads(LESSON.read_text(encoding="utf-8"))
    cells = [c for c in nb["cells"] if LIVE_CELL in "".join(c["source"])]
    assert len(cells) == 1, "lesson 01 has one live cell"
    cells[0]["source"] = ["from imu_lab.lessons.live import live_view\n", "\n",
                          f'view = live_view("tilt", url="{url}", seconds=60, save_to=r"{saved}")']
    out = folder / LESSON.name
    out.write_text(json.dumps(nb, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    return out


def _wait(what: str, check, seconds: float):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if (got := check()):
            return got
        time.sleep(0.1)
    raise AssertionError(f"{what} within {seconds:g} s")


def test_live_lesson_in_browser(rec, tmp_path):
    why = browser.unavailable()
    if why:
        if os.environ.get("CI"):
            pytest.fail(f"browser tests cannot run in CI: {why}")
        pytest.skip(why)
    saved = tmp_path / "saved" / "live_tilt.zip"
    saved.parent.mkdir()
    with FakePhone(rec.between(10, 49), speed=1.0, lifetime=120.0) as phone:
        nb = _copy_pointing_at(phone.url, saved, tmp_path)
        with browser.jupyterlab([nb]) as (base, token), browser.chromium() as ctx:
            page = ctx.new_page()
            try:
                browser.start_kernel(base, token, nb.name)
                page.goto(f"{base}/lab/tree/notebooks/{nb.name}?token={token}&reset")
                page.wait_for_selector(f".lm-TabBar-tab.lm-mod-current:has-text('{nb.name}')", timeout=90_000)
                browser._wait_for_kernel(page, base, token, nb.name, timeout=90)
                browser._run_all(page, base, token, nb.name, stall_s=60, timeout=180)
                cell = page.locator(".jp-NotebookPanel:not(.lm-mod-hidden) .jp-CodeCell").filter(
                    has_text="live_view(").last
                img = cell.locator(".widget-image").first
                img.wait_for(state="visible", timeout=30_000)
                img.scroll_into_view_if_needed()
                first = img.get_attribute("src", timeout=5_000)
                _wait("the live figure changed", lambda: img.get_attribute("src", timeout=2_000) != first, 5)
                second = img.get_attribute("src", timeout=5_000)
                _wait("the live figure changed again", lambda: img.get_attribute("src", timeout=2_000) != second, 5)
                status = cell.locator(".widget-label").last
                cell.locator("button:has-text('Stop')").click(timeout=10_000)
                _wait("the view said it stopped", lambda: "stopped" in status.inner_text(timeout=2_000), 10)
                still = img.get_attribute("src", timeout=5_000)
                time.sleep(0.5)
                assert img.get_attribute("src", timeout=5_000) == still, "the figure kept changing after Stop"
                cell.locator("button:has-text('Save')").click(timeout=10_000)
                _wait("the view said it saved", lambda: "saved to" in status.inner_text(timeout=2_000), 10)
                errors = cell.locator(".jp-OutputArea-output[data-mime-type='application/vnd.jupyter.stderr']")
                assert errors.count() == 0, errors.all_inner_texts()
            finally:
                page.close(run_before_unload=False)
                browser.stop_kernel(base, token, nb.name)
    loaded = imu_lab.load_phyphox(saved)
    assert loaded.duration > 1.0 and loaded.gyr is not None and loaded.mag is not None
