#!/usr/bin/env python3
"""Set up and run the imu-lab course. Works the same on Linux, macOS and Windows.

    python course.py          open the course in JupyterLab at the start notebook
    python course.py test     run the whole test suite (unit tests and every notebook)
    python course.py setup    only create or update the course's environment
    python course.py student OUTDIR
                              write student versions of the notebooks (no worked solutions),
                              the lab sheets and printable handouts into OUTDIR
    python course.py key 03 [--recording PATH]
                              print lesson 03's assessment answer key, computed on the
                              course recording or on PATH (for instructors; "all" for every lesson)
    python course.py leaderboard FOLDER
                              collect the class's result files of lesson 09 (CSV or JSON) in
                              FOLDER into one table: BROAD's groups x filters, each at its TAGP
    python course.py address https://github.com/OWNER/NAME
                              write the course's GitHub address into the README's Colab and Binder
                              links and each notebook's Colab cell (once, by whoever publishes it)
    python course.py fetch-broad
                              download all 39 BROAD trials once into the data folder (each
                              file checked against the manifest's hash, with a progress bar)

(On Windows type ``py`` instead of ``python``; on some Linux and macOS machines it is
``python3``.) The first run creates a virtual environment in ``.venv`` beside this
file from the pinned versions in ``environment.txt`` and installs the ``imu_lab``
package from this folder in editable mode, so changes to its source take effect.
Later runs reuse it, and update it when environment.txt or pyproject.toml change.
Needs only Python 3.10 or newer and access to the Python package index.
"""

from __future__ import annotations

import hashlib
import json
import os
import secrets
import socket
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = ROOT / ".venv"
STAMP = VENV / "imu-lab-installed.txt"
START = "notebooks/00_start_here.ipynb"


def venv_python() -> Path:
    if os.name == "nt":
        return VENV / "Scripts" / "python.exe"
    return VENV / "bin" / "python"


def wanted_stamp() -> str:
    h = hashlib.sha256()
    for name in ("environment.txt", "pyproject.toml"):
        h.update((ROOT / name).read_bytes())
    h.update(sys.version.split()[0].encode())
    return h.hexdigest()


def run(cmd: list) -> None:
    print("$", " ".join(str(c) for c in cmd), flush=True)
    subprocess.run([str(c) for c in cmd], check=True, cwd=ROOT)


def setup() -> Path:
    """Create or update .venv; return its python."""
    if sys.version_info < (3, 10):  # noqa: UP036 - this file may be started by an older Python
        sys.exit(f"imu-lab needs Python 3.10 or newer; this is {sys.version.split()[0]}. "
                 "Install a newer Python from python.org and run this again with it.")
    py = venv_python()
    if py.exists() and STAMP.exists() and STAMP.read_text().strip() == wanted_stamp():
        nbconvert_config()
        return py
    if not py.exists():
        print(f"Creating the course environment in {VENV} (first run only; a few minutes) ...", flush=True)
        try:
            venv.EnvBuilder(with_pip=True).create(VENV)
        except Exception as exc:  # e.g. Debian/Ubuntu without the python3-venv package
            sys.exit(f"Could not create a virtual environment: {exc}\n"
                     "On Debian or Ubuntu install it with: sudo apt install python3-venv")
    run([py, "-m", "pip", "install", "--disable-pip-version-check", "-q", "-r", ROOT / "environment.txt"])
    run([py, "-m", "pip", "install", "--disable-pip-version-check", "-q", "--no-deps", "-e", ROOT])
    STAMP.write_text(wanted_stamp() + "\n")
    nbconvert_config()
    print("The course environment is ready.", flush=True)
    return py


#: ``jupyter nbconvert --execute`` in the course environment runs kernels with the client of
#: imu_lab/notebook_client.py, which never waits out a cell whose reply has arrived (see there).
NBCONVERT_CONFIG = {"AsyncKernelManager": {"client_class": "imu_lab.notebook_client.PromptKernelClient"}}


def nbconvert_config() -> None:
    """Write the course environment's nbconvert settings (``.venv/etc/jupyter/jupyter_nbconvert_config.json``)."""
    folder = VENV / "etc" / "jupyter"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "jupyter_nbconvert_config.json").write_text(json.dumps(NBCONVERT_CONFIG, indent=2) + "\n")


def free_port(start: int = 8888) -> int:
    for port in range(start, start + 100):
        with socket.socket() as sock:
            try:
                sock.bind(("127.0.0.1", port))
                return port
            except OSError:
                continue
    return 0


def quiet_news() -> None:
    """Turn off JupyterLab's "news" pop-up for the course environment (it covers the figures)."""
    settings = VENV / "share" / "jupyter" / "lab" / "settings"
    settings.mkdir(parents=True, exist_ok=True)
    overrides = {"@jupyterlab/apputils-extension:notification": {"fetchNews": "false", "checkForUpdates": False}}
    (settings / "overrides.json").write_text(json.dumps(overrides, indent=2) + "\n")


def given_port(extra: list[str]) -> int | None:
    """The port asked for with ``--port N`` or ``--port=N`` (None: none asked for); ValueError if it is no port."""
    for i, a in enumerate(extra):
        if a == "--port" or a.startswith("--port="):
            value = a.split("=", 1)[1] if "=" in a else (extra[i + 1] if i + 1 < len(extra) else "")
            if not (value.isdigit() and 0 < int(value) < 65536):
                raise ValueError(f"--port needs a port number, for example --port 8890; got {value or 'nothing'!r}. "
                                 "Leave --port out and the course picks a free one.")
            return int(value)
    return None


def lab(py: Path, extra: list[str]) -> int:
    # On this computer only (127.0.0.1), with a login token: JupyterLab never runs without one here.
    # The token goes through the environment, not the command line, which other users can read.
    env = dict(os.environ)
    if not env.get("JUPYTER_TOKEN", "").strip():
        if "JUPYTER_TOKEN" in env:  # an empty token: JupyterLab would make its own, unknown to the printed link
            print("JUPYTER_TOKEN is empty; the course makes a token for this session instead "
                  "(JupyterLab never runs without one here).", flush=True)
        env["JUPYTER_TOKEN"] = secrets.token_hex(24)
    token = env["JUPYTER_TOKEN"]
    cmd = [py, "-m", "jupyter", "lab", "--ip=127.0.0.1", f"--ServerApp.root_dir={ROOT}"]
    port = given_port(extra)
    if port is None:
        port = free_port()
        cmd.append(f"--port={port}")
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        cmd.append("--allow-root")  # JupyterLab refuses to run as root without it
    cmd += [*extra, START]
    quiet_news()
    print("Starting JupyterLab; it opens the start notebook in your browser. If no browser window appears,\n"
          "open this link (it carries your login token):\n\n"
          f"    http://127.0.0.1:{port}/lab/tree/{START}?token={token}\n\n"
          "Stop JupyterLab with Ctrl+C here.", flush=True)
    proc = subprocess.Popen([str(c) for c in cmd], cwd=ROOT, env=env)
    try:
        return proc.wait()
    except KeyboardInterrupt:  # shut JupyterLab down cleanly (kernels stopped, files closed)
        proc.terminate()
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
        print("JupyterLab stopped.")
        return 0


def test(py: Path, extra: list[str]) -> int:
    return subprocess.call([str(py), "-m", "pytest", *extra], cwd=ROOT)


def classroom(py: Path, what: str, extra: list[str]) -> int:
    """``student`` and ``key``: tools/classroom.py in the course's environment, in the folder the command was typed
    in (so that relative paths mean what they say)."""
    return subprocess.call([str(py), str(ROOT / "tools" / "classroom.py"), what, *extra])


def scoring(py: Path, what: str, extra: list[str]) -> int:
    """``leaderboard`` and ``fetch-broad``: imu_lab.scoring in the course's environment, in the folder the command
    was typed in."""
    return subprocess.call([str(py), "-m", "imu_lab.scoring", what, *extra])


def main(argv: list[str]) -> int:
    what = argv[0] if argv else "lab"
    extra = argv[1:]
    if what in ("-h", "--help", "help"):
        print(__doc__)
        return 0
    if what not in ("lab", "test", "setup", "student", "key", "leaderboard", "fetch-broad", "address"):
        print(f"unknown command {what!r}\n{__doc__}")
        return 2
    if what in ("student", "key", "leaderboard", "address") and not extra:
        print(f"python course.py {what} needs an argument:\n{__doc__}")
        return 2
    if what == "lab":
        try:
            given_port(extra)  # a wrong --port stops here, before any installing
        except ValueError as err:
            print(err)
            return 2
    if what == "address":  # plain text edits: no environment needed
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from tools import address

        return address.main(extra)
    py = setup()
    if what == "lab":
        return lab(py, extra)
    if what == "test":
        return test(py, extra)
    if what in ("student", "key"):
        return classroom(py, what, extra)
    if what in ("leaderboard", "fetch-broad"):
        return scoring(py, what, extra)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
