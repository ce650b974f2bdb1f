"""Drive the course in a real browser: JupyterLab in headless Chromium, through Playwright.

Used by ``tests/test_browser.py`` and ``tools/benchmark.py``. JupyterLab serves a
*copy* of the notebooks from a throwaway folder (JupyterLab autosaves, and the
course's notebooks must never be written by a test), on 127.0.0.1 with a random
token, with throwaway settings, workspace and runtime folders.

Chromium comes from the system (Debian/Ubuntu: ``apt-get install chromium``);
``IMU_LAB_CHROMIUM`` names another executable.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM_ARGS = [
    "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync",
]
IDLE = ".jp-Notebook-ExecutionIndicator[data-status='idle']"
# True when a visible kernel indicator says idle and no cell is waiting or running ([*])
IDLE_JS = (
    "() => Array.from(document.querySelectorAll(\"" + IDLE.replace('"', '\\"') + "\"))"
    ".some(e => e.offsetParent !== null)"
    " && !Array.from(document.querySelectorAll('.jp-InputPrompt')).some(e => e.textContent.includes('*'))"
)
INSTALL_HINT = (
    "the browser tests need Chromium and Playwright's Python package. Install Chromium with your system's "
    "package manager (Debian/Ubuntu: sudo apt-get install chromium; macOS: brew install --cask chromium) or "
    "point IMU_LAB_CHROMIUM at a Chromium or Chrome executable. Playwright comes with the course environment."
)


def unavailable() -> str | None:
    """Why the browser tests cannot run here (no Playwright, no Chromium), or None."""
    try:
        import playwright  # noqa: F401
    except ImportError:
        return "Playwright is not installed (python course.py setup installs it); " + INSTALL_HINT
    if find_chromium() is None:
        return "Chromium was not found; " + INSTALL_HINT
    return None


def find_chromium() -> str | None:
    for cand in (os.environ.get("IMU_LAB_CHROMIUM"), "chromium", "chromium-browser", "/usr/bin/chromium"):
        if cand and (path := shutil.which(cand)):
            return path
    return None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextmanager
def jupyterlab(notebooks: list[Path]):
    """Start JupyterLab on copies of ``notebooks``; yield ``(base_url, token)``."""
    tmp = Path(tempfile.mkdtemp(prefix="imu-lab-browser-"))
    work = tmp / "course" / "notebooks"
    work.mkdir(parents=True)
    for nb in notebooks:
        shutil.copy(nb, work / nb.name)
    settings = tmp / "settings" / "@jupyterlab" / "apputils-extension"
    settings.mkdir(parents=True)
    (settings / "notification.jupyterlab-settings").write_text(
        json.dumps({"fetchNews": "false", "checkForUpdates": False})
    )
    port, token = _free_port(), secrets.token_hex(16)
    env = dict(
        os.environ,
        JUPYTERLAB_SETTINGS_DIR=str(tmp / "settings"),
        JUPYTERLAB_WORKSPACES_DIR=str(tmp / "workspaces"),
        JUPYTER_RUNTIME_DIR=str(tmp / "runtime"),
        JUPYTER_CONFIG_DIR=str(tmp / "config"),
    )
    cmd = [sys.executable, "-m", "jupyter", "lab", "--no-browser", "--ip=127.0.0.1", f"--port={port}",
           f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={tmp / 'course'}"]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        cmd.append("--allow-root")
    log = open(tmp / "jupyterlab.log", "w")
    server = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.time() + 60
        while True:
            try:
                with urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=2):
                    break
            except OSError:
                if server.poll() is not None or time.time() > deadline:
                    raise RuntimeError(f"JupyterLab did not start; see {tmp / 'jupyterlab.log'}") from None
                time.sleep(0.3)
        yield base, token
    finally:
        server.terminate()
        try:
            server.wait(10)
        except subprocess.TimeoutExpired:
            server.kill()
        log.close()
        shutil.rmtree(tmp, ignore_errors=True)


@contextmanager
def chromium():
    """A headless Chromium browser context (Playwright), with a throwaway profile."""
    from playwright.sync_api import sync_playwright

    exe = find_chromium()
    if exe is None:
        raise RuntimeError(INSTALL_HINT)
    profile = tempfile.mkdtemp(prefix="imu-lab-chromium-")
    with sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            profile, executable_path=exe, headless=True, args=CHROMIUM_ARGS, viewport={"width": 1400, "height": 1000}
        )
        try:
            yield ctx
        finally:
            ctx.close()
            shutil.rmtree(profile, ignore_errors=True)


PROGRESS_JS = """() => {
  const panel = document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden)');
  if (!panel) return null;
  const prompts = Array.from(panel.querySelectorAll('.jp-CodeCell .jp-InputPrompt')).map(p => p.textContent);
  return {total: prompts.length, done: prompts.filter(t => /\\[\\d+\\]/.test(t)).length,
          queued: prompts.filter(t => t.includes('*')).length};
}"""


def _kernel_dialog(page) -> str | None:
    """The text of JupyterLab's "Select Kernel" dialog, if it is open.

    A student who opens a lesson never has to answer it: the lesson names its kernel, and the
    test starts that kernel on the server first. So a dialog is a failure, not a question to answer.
    """
    dialog = page.locator(".jp-Dialog:has-text('Select Kernel')")
    if dialog.count() and dialog.first.is_visible():
        return dialog.first.inner_text()
    return None


def _no_dialog(page, name: str) -> None:
    text = _kernel_dialog(page)
    if text is not None:
        shot = Path(tempfile.gettempdir()) / f"imu-lab-browser-{Path(name).stem}-dialog.png"
        page.screenshot(path=str(shot))
        raise RuntimeError(f"{name}: JupyterLab asked for a kernel ({text!r}), which a student would have to "
                           f"answer; screenshot {shot}")


def start_kernel(base: str, token: str, name: str) -> None:
    """Start the notebook's kernel on the server (POST /api/sessions) before the page opens it.

    JupyterLab then finds the session and connects to it, instead of choosing a kernel
    itself while the page is still loading (which, on a loaded machine, can end in the
    "Select Kernel" dialog).
    """
    body = json.dumps({"path": f"notebooks/{name}", "name": name, "type": "notebook",
                       "kernel": {"name": "python3"}}).encode()
    req = urllib.request.Request(f"{base}/api/sessions?token={token}", data=body, method="POST",
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=60):
        pass


def stop_kernel(base: str, token: str, name: str) -> None:
    """Shut down the notebook's session and kernel (DELETE /api/sessions/ID), so kernels do not pile up."""
    with urllib.request.urlopen(f"{base}/api/sessions?token={token}", timeout=10) as r:
        sessions = [s for s in json.load(r) if s.get("path", "").endswith(name)]
    for s in sessions:
        req = urllib.request.Request(f"{base}/api/sessions/{s['id']}?token={token}", method="DELETE")
        with urllib.request.urlopen(req, timeout=30):
            pass


def _kernel_state(base: str, token: str, name: str) -> tuple[str, int] | None:
    """(execution_state, connections) of the kernel of notebook ``name``, from the server; None if it has none."""
    with urllib.request.urlopen(f"{base}/api/sessions?token={token}", timeout=5) as r:
        sessions = json.load(r)
    for s in sessions:
        if s.get("path", "").endswith(name) and s.get("kernel"):
            return s["kernel"].get("execution_state", ""), int(s["kernel"].get("connections", 0))
    return None


def _wait_for_kernel(page, base: str, token: str, name: str, timeout: float = 120) -> None:
    """Wait until the notebook's kernel is started, idle and connected to this page."""
    deadline = time.perf_counter() + timeout
    while True:
        _no_dialog(page, name)
        state = _kernel_state(base, token, name)
        if state is not None and state[0] == "idle" and state[1] >= 1 and page.evaluate(IDLE_JS):
            return
        if time.perf_counter() > deadline:
            shot = Path(tempfile.gettempdir()) / f"imu-lab-browser-{Path(name).stem}-no-kernel.png"
            page.screenshot(path=str(shot))
            dialogs = page.locator(".jp-Dialog").all_inner_texts()
            raise RuntimeError(f"{name}: the kernel was not ready after {timeout:.0f} s (server says {state}; "
                               f"dialogs: {dialogs or 'none'}; screenshot {shot})")
        time.sleep(0.2)


ERROR_JS = """() => {
  const panel = document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden)');
  const err = panel && panel.querySelector(".jp-OutputArea-output[data-mime-type='application/vnd.jupyter.stderr']");
  return err ? err.innerText : null;
}"""


def _error_text(page) -> str | None:
    """The text of the first error output of the open notebook, if any."""
    return page.evaluate(ERROR_JS)


def _run_all(page, base: str, token: str, name: str, stall_s: float = 60, timeout: float = 300) -> None:
    """Run All Cells once and wait until every code cell shows an execution number, ``[12]:``.

    A notebook whose cells stop making progress for ``stall_s`` seconds while some are still
    waiting has stalled, as it would for a student: that is a failure, with the cells' state,
    the kernel's and a screenshot. ``timeout`` bounds the whole run.
    """
    t0 = time.perf_counter()
    last, changed = None, t0
    page.click("li.lm-MenuBar-item:has-text('Run')")
    page.click(".lm-Menu-item:has-text('Run All Cells')")
    while True:
        now = time.perf_counter()
        _no_dialog(page, name)
        progress = page.evaluate(PROGRESS_JS)
        if progress and progress["total"] and progress["done"] == progress["total"] and not progress["queued"]:
            return
        if progress != last:
            last, changed = progress, now
        elif progress and not progress["queued"] and now - changed > 2 and (failed := _error_text(page)):
            raise RuntimeError(f"{name}: Run All stopped at an error after {progress['done']} of "
                               f"{progress['total']} cells: {failed[:600]}")
        elif now - changed > stall_s or now - t0 > timeout:
            shot = Path(tempfile.gettempdir()) / f"imu-lab-browser-{Path(name).stem}-stalled.png"
            page.screenshot(path=str(shot))
            quiet = now - changed > stall_s
            what = f"no cell finished for {stall_s:.0f} s" if quiet else f"not done in {timeout:.0f} s"
            raise RuntimeError(f"{name}: Run All stalled ({what}); cells: {progress}, kernel: "
                               f"{_kernel_state(base, token, name)}; screenshot {shot}")
        time.sleep(0.2)


def run_notebook(ctx, base: str, token: str, name: str, screenshot: Path | None = None, presses: int = 1) -> dict:
    """Open notebook ``name``, run all cells, move every slider; return what happened.

    The result has ``errors`` (texts of error/stderr outputs), ``sliders`` (one entry per
    slider: did its figure change after each of ``presses`` key presses, and the median
    seconds from key press to the new image),
    and ``run_s`` (seconds from opening to the kernel being idle after one Run All).
    """
    page = ctx.new_page()
    try:
        t0 = time.perf_counter()
        start_kernel(base, token, name)
        # reset: start from an empty workspace, so no earlier notebook's tab is restored
        page.goto(f"{base}/lab/tree/notebooks/{name}?token={token}&reset")
        page.wait_for_selector(f".lm-TabBar-tab.lm-mod-current:has-text('{name}')", timeout=90_000)
        _wait_for_kernel(page, base, token, name)
        _run_all(page, base, token, name)
        page.wait_for_function(IDLE_JS, timeout=60_000, polling=200)
        run_s = time.perf_counter() - t0
        panel = page.locator(".jp-NotebookPanel:not(.lm-mod-hidden)")
        errors = panel.locator(
            ".jp-OutputArea-output[data-mime-type='application/vnd.jupyter.stderr']"
        ).all_inner_texts()
        sliders = []
        handles = panel.locator(".widget-interact .widget-slider .noUi-handle")
        for i in range(handles.count()):
            handle = handles.nth(i)
            handle.scroll_into_view_if_needed()
            box = handle.locator("xpath=ancestor::div[contains(@class, 'widget-interact')]").first
            img = box.locator(".widget-output img").first
            handle.focus()
            times, changed = [], True
            for k in range(presses):
                before = img.get_attribute("src", timeout=10_000)
                t1 = time.perf_counter()
                page.keyboard.press("ArrowRight" if k % 2 == 0 else "ArrowLeft")
                ok = False
                while time.perf_counter() - t1 < 15:
                    try:
                        if img.get_attribute("src", timeout=500) not in (None, before):
                            ok = True
                            break
                    except Exception:  # the image is being replaced
                        pass
                    time.sleep(0.005)
                times.append(time.perf_counter() - t1)
                changed = changed and ok
            sliders.append({"index": i, "changed": changed, "median_s": statistics.median(times)})
        page.wait_for_function(IDLE_JS, timeout=60_000, polling=200)
        if screenshot is not None:
            screenshot.parent.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(screenshot))
        n_cells = panel.locator(".jp-CodeCell").count()
        return {"name": name, "run_s": run_s, "errors": errors, "sliders": sliders, "code_cells": n_cells}
    finally:
        page.close(run_before_unload=False)
        stop_kernel(base, token, name)
