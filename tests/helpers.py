"""Helpers that more than one test file uses (plain functions; the shared fixtures are in conftest.py)."""

import contextlib
import io
import json
import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
#: The real BROAD trials beside the course (CI and the developers have them; a student's clone does not).
BROAD = ROOT.parent / "shared" / "reference-data" / "broad"


def markdown(*names: str) -> str:
    """The markdown of ``notebooks/<name>.ipynb`` for each name, whitespace collapsed to single spaces."""
    text = []
    for name in names:
        nb = json.loads((ROOT / "notebooks" / f"{name.removesuffix('.ipynb')}.ipynb").read_text(encoding="utf-8"))
        text += ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown"]
    return re.sub(r"\s+", " ", "\n".join(text))


def chosen_trial(stem: str, needed_for: str):
    """BROAD trial ``stem`` (file name without .mat) as the lessons take it: loaded, then ``lessons.choose``
    (its printed lines kept out of the test's output). Skips, saying so, where ../shared lacks the trial."""
    import imu_lab
    from imu_lab import lessons

    path = BROAD / f"{stem}.mat"
    if not path.exists():
        pytest.skip(f"the BROAD trial {stem} is not in {BROAD} (only CI and the developers have it), so "
                    f"{needed_for} cannot be recomputed here")
    with contextlib.redirect_stdout(io.StringIO()):
        return lessons.choose(imu_lab.load_broad(path))


def fibonacci_sphere(n: int, radius: float = 1.0) -> np.ndarray:
    """``n`` points spread evenly over a sphere of ``radius`` (the Fibonacci lattice), (n, 3)."""
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    a = np.pi * (1 + 5**0.5) * k
    r = np.sqrt(1 - z * z)
    return radius * np.column_stack([r * np.cos(a), r * np.sin(a), z])
