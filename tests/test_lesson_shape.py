"""The shape of a lesson a student finishes in one lab period (``labs/README.md``, "Lesson lengths").

* every core lesson's student version fits the limits of ``tools.classroom`` (prose characters and
  code cells, the Colab install cell aside);
* every core lesson has an exercise whose self-check tests the student's function on fresh inputs:
  drawn at random by a generator of the lesson's module each time the check runs;
* no student version shows a computed answer: the cells that hold the answers are tagged
  ``answer-key`` (dropped from the student build), and no text left reads as an answer.
"""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import nbformat
import numpy as np
import pytest

from tools import classroom

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
CORE = [p for p in NOTEBOOKS if classroom.is_core(p)]
FRESH = re.compile(r"\b(lesson\w+)\.(fresh_\w+)\(")
#: Text that reads as an answer given away: "Answers, computed: ...", "The answer to question 4 is ...".
ANSWER = re.compile(r"\banswers?\b(,?\s+computed|\s+to\s+(the\s+)?(slider\s+)?questions?|\s*:\s*\(?\d)", re.IGNORECASE)


def _student(path: Path):
    nb, _ = classroom.student_version(nbformat.read(path, as_version=4), classroom._lesson(path))
    return nb


@pytest.mark.parametrize("row", classroom.lengths(CORE), ids=lambda r: r["notebook"])
def test_a_core_lesson_fits_a_lab(row):
    assert row["prose"] <= classroom.PROSE_LIMIT, (
        f"{row['notebook']}: {row['prose']:,} characters of prose in the student version, over the "
        f"{classroom.PROSE_LIMIT:,} a 60-minute lab holds; move the extras into a going-further notebook")
    assert row["code_cells"] <= classroom.CODE_CELLS_LIMIT, (
        f"{row['notebook']}: {row['code_cells']} code cells in the student version, over "
        f"{classroom.CODE_CELLS_LIMIT}")


@pytest.mark.parametrize("path", CORE, ids=lambda p: p.stem)
def test_an_exercise_checks_the_students_function_on_fresh_inputs(path):
    nb = nbformat.read(path, as_version=4)
    checks = [c.source for c in nb.cells if classroom.TAG_CHECK in c.metadata.get("tags", [])]
    assert checks, f"{path.stem} has no self-check"
    calls = {m for src in checks for m in FRESH.findall(src)}
    assert calls, f"{path.stem}: no self-check draws fresh inputs (a lessonNN.fresh_... generator)"
    for module, func in sorted(calls):
        gen = getattr(importlib.import_module(f"imu_lab.lessons.{module}"), func)
        first, second = list(gen()), list(gen())
        assert len(first) >= 3, f"{module}.{func} gives {len(first)} inputs; a check needs several"
        flat = [np.concatenate([np.ravel(np.asarray(a, dtype=float)) for a in (x if isinstance(x, tuple) else (x,))])
                for x in (first[0], second[0])]
        assert flat[0].shape != flat[1].shape or not np.allclose(flat[0], flat[1]), (
            f"{module}.{func} gives the same inputs on two calls: they are not fresh")


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_the_student_version_shows_no_answers(path):
    nb = _student(path)
    assert not [c for c in nb.cells if classroom.TAG_KEY in c.metadata.get("tags", [])]
    shown = [(i, m.group(0)) for i, c in enumerate(nb.cells) for m in ANSWER.finditer(c.source)]
    assert not shown, f"{path.stem}, student version: text that gives an answer away: {shown[:3]}"


def test_the_lengths_table_of_the_lab_sheets_is_current():
    text = (ROOT / "labs" / "README.md").read_text(encoding="utf-8")
    table = text.split("<!-- lengths -->\n", 1)[1].split("\n<!-- /lengths -->", 1)[0]
    assert table == classroom.lengths_table(classroom.lengths()), (
        "labs/README.md's lesson lengths differ from the notebooks: paste python -m tools.classroom lengths there")
