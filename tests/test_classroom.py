"""Classroom use: markers in the instructor notebooks, student versions and handouts, answer keys, Binder files.

The student versions are written into a temporary folder once per module (tools/classroom.py,
all notebooks executed in parallel for the handouts); nothing is written into notebooks/ or data/.
The answer keys are held against the numbers the instructor notebooks print (their stored,
nbval-checked outputs) on the shipped recording, and run on a small file in BROAD's structure.
"""

import copy
import dataclasses
import re
import subprocess
import sys
from pathlib import Path

import nbformat
import numpy as np
import pytest
import scipy.io

import imu_lab
from imu_lab import G, IMULabError
from imu_lab.lessons import assess, lesson01, lesson04, lesson07, lesson08
from imu_lab.recordings import datasets, phyphox
from imu_lab.rotations import euler_to_quat, quat_rotate
from tools import binder, classroom

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


def _read(path):
    return nbformat.read(path, as_version=4)


def _solution_lines(nb) -> set[str]:
    """Lines inside the solution regions that appear nowhere else in the instructor notebook."""
    inside, outside = set(), set()
    for cell in nb.cells:
        region = False
        for line in cell.source.split("\n"):
            s = line.strip()
            if s in (classroom.BEGIN, classroom.END):
                region = s == classroom.BEGIN
                continue
            (inside if region else outside).add(s)
    return {s for s in inside - outside if len(s) >= 8 and not s.startswith("#")}


def _nbgrader_release(source: str) -> str:
    """A cell as nbgrader's ClearSolutions writes it with labs/nbgrader_config.py: each solution region
    replaced by the code stub (comments only) at the indent of its BEGIN marker."""
    out, inside = [], False
    for line in source.split("\n"):
        if line.strip() == classroom.BEGIN:
            indent = line[: len(line) - len(line.lstrip())]
            out += [indent + ln for ln in classroom.CODE_STUB.split("\n")]
            inside = True
        elif line.strip() == classroom.END:
            inside = False
        elif not inside:
            out.append(line)
    return "\n".join(out)


def _files(*folders) -> set[str]:
    return {str(p.relative_to(ROOT)) for folder in folders for p in folder.rglob("*")}


def _tree(folder: Path) -> dict[str, bytes]:
    """Every file below ``folder`` and its bytes."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


# --------------------------------------------------------------------------------------
# The instructor notebooks carry the markers
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_instructor_notebooks_are_marked_for_nbgrader(path):
    nb = _read(path)
    lesson = classroom._lesson(path)
    found = classroom.exercises(nb)
    assert found, "every lesson has an exercise"
    marked = classroom.mark(nb, lesson)
    assert classroom.nbgrader_problems(marked) == []
    assert classroom.is_marked(nb, lesson), f"run: python -m tools.classroom mark {path.relative_to(ROOT)}"
    for ex in found:
        assert classroom.TAG_EXERCISE in nb.cells[ex["exercise"]].metadata["tags"]
        assert "..." in nb.cells[ex["exercise"]].source
        assert nb.cells[ex["check"]].metadata["nbgrader"]["locked"] is True
        assert nb.cells[ex["worked"]].metadata["nbgrader"]["points"] == 0
        for i in ex["solutions"]:
            lines = [ln.strip() for ln in nb.cells[i].source.split("\n")]
            b, e = lines.index(classroom.BEGIN), lines.index(classroom.END)
            assert e > b + 1 and nb.cells[i].metadata["nbgrader"]["solution"] is True
            assert classroom.NBVAL not in lines or lines[0] == classroom.NBVAL  # nbval's marker stays first
            # nbgrader's stub is comments only: a region inside an indented block (an if part.compare(...):)
            # would leave that block empty in nbgrader's student version
            compile(_nbgrader_release(nb.cells[i].source), f"{path.stem} cell {i}", "exec")
            assert not any(ln.lstrip().startswith("imu_lab.check") for ln in lines[b:e]), "the check is in the region"
    assert _solution_lines(nb), "the solution regions hold code of their own"


def test_mark_is_idempotent_and_refuses_a_broken_pattern():
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_code_cell("x = ..."),
        nbformat.v4.new_code_cell("imu_lab.check('x', x, expected=1.0, tol=0.1)"),
        nbformat.v4.new_markdown_cell("*Worked solution.* One."),
        nbformat.v4.new_code_cell(
            "# NBVAL_CHECK_OUTPUT\nx = 1.0\nprint(x)\n\nimu_lab.check('x', x, expected=1.0, tol=0.1)"
        ),
    ]
    once = classroom.mark(nb, "99")
    assert once.cells[3].source.split("\n") == [
        "# NBVAL_CHECK_OUTPUT",
        classroom.BEGIN,
        "x = 1.0",
        "print(x)",
        classroom.END,
        "",
        "imu_lab.check('x', x, expected=1.0, tol=0.1)",
    ]
    assert [c.metadata.get("nbgrader", {}).get("grade_id") for c in once.cells] == [
        None,
        "l99-check",
        "l99-worked-solution",
        "l99-solution",
    ]
    assert nbformat.writes(classroom.mark(once, "99")) == nbformat.writes(once)
    assert classroom.nbgrader_problems(once) == []
    bad = nbformat.v4.new_notebook()
    bad.cells = [nbformat.v4.new_markdown_cell("*Worked solution.* no check before it"), nbformat.v4.new_code_cell("1")]
    with pytest.raises(classroom.ClassroomError, match="no self-check"):
        classroom.mark(bad, "99")
    wrong = nbformat.v4.new_notebook()
    wrong.cells = [
        nbformat.v4.new_markdown_cell(
            "text",
            metadata={
                "nbgrader": {
                    "grade": False,
                    "solution": True,
                    "locked": False,
                    "schema_version": 3,
                    "grade_id": "a b",
                    "extra": 1,
                }
            },
        )
    ]
    assert classroom.nbgrader_problems(wrong)  # an unknown key
    del wrong.cells[0].metadata["nbgrader"]["extra"]
    problems = classroom.nbgrader_problems(wrong)
    assert any("grade_id" in p for p in problems) and any("markdown" in p for p in problems)


def _bare(nb):
    """``nb`` as a new lesson is before ``mark``: no exercise tags, no nbgrader metadata, no solution markers
    (an instructor-only ``answer-key`` cell keeps its tag: ``mark`` does not add it)."""
    nb = copy.deepcopy(nb)
    for c in nb.cells:
        keep = [t for t in c.metadata.get("tags", []) if t == classroom.TAG_KEY]
        c.metadata = {k: v for k, v in c.metadata.items() if k not in ("tags", "nbgrader")}
        if keep:
            c.metadata["tags"] = keep
        c.source = "\n".join(ln for ln in c.source.split("\n") if ln.strip() not in (classroom.BEGIN, classroom.END))
    return nb


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_the_exercises_are_found_by_their_tags_and_mark_restores_them(path):
    nb = _read(path)
    assert classroom.tag_problems(nb) == []
    bare = _bare(_read(path))
    assert classroom.exercises(bare) == []  # by the tags only: a notebook not marked has none
    problems = classroom.tag_problems(bare)
    assert any("(check) lacks the tag 'self-check'" in p for p in problems), problems
    assert nbformat.writes(classroom.mark(bare, classroom._lesson(path))) == nbformat.writes(nb)


def test_a_self_check_is_the_tagged_cell_whatever_it_calls(tmp_path, monkeypatch, capsys):
    """Lesson 07's check holds two answers: tau, checked by running the filter (lesson07.check_crossover), and the
    roll RMS it gives (imu_lab.check). A tagged check cell may call any check, one or several."""
    tags = lambda t: {"tags": [t]}  # noqa: E731
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_code_cell("my_tau = ...\nmy_rms = ...", metadata=tags("exercise")),
        nbformat.v4.new_code_cell("lesson07.check_crossover('tau', rec, my_tau)", metadata=tags("self-check")),
        nbformat.v4.new_markdown_cell("*Worked solution.* Sweep.", metadata=tags("worked-solution")),
        nbformat.v4.new_code_cell("my_tau = 2.0\nlesson07.check_crossover('tau', rec, my_tau)",
                                  metadata=tags("solution")),
    ]
    found = classroom.exercises(nb)
    assert found == [{"worked": 2, "check": 1, "exercise": 0, "solutions": [3]}]
    marked = classroom.mark(nb, "99")
    assert marked.cells[3].source.split("\n") == [
        classroom.BEGIN, "my_tau = 2.0", classroom.END, "lesson07.check_crossover('tau', rec, my_tau)"]
    untagged = copy.deepcopy(marked)
    untagged.cells[1].metadata["tags"] = []
    with pytest.raises(classroom.ClassroomError, match="no self-check cell \\(tagged 'self-check'\\)"):
        classroom.exercises(untagged)
    folder = tmp_path / "notebooks"
    folder.mkdir()
    nbformat.write(marked, folder / "99_ok.ipynb")
    del untagged.cells[1].metadata["tags"]
    untagged.cells[1].source += "\nimu_lab.check('rms', my_rms, expected=1.0, tol=0.1)"
    nbformat.write(untagged, folder / "98_untagged.ipynb")
    monkeypatch.setattr(classroom, "NOTEBOOKS", folder)
    assert classroom.main(["check"]) == 1
    out = capsys.readouterr().out
    assert "98_untagged.ipynb: cell 1 (check) lacks the tag 'self-check' (run: python -m tools.classroom mark" in out
    assert "99_ok.ipynb: ok" in out


def test_student_version_of_a_synthetic_notebook():
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_markdown_cell("# 99 · Test"),
        nbformat.v4.new_code_cell("x = ...", metadata={"tags": ["exercise"]}),
        nbformat.v4.new_code_cell("imu_lab.check('x', x, expected=1.0, tol=0.1)", metadata={"tags": ["self-check"]}),
        nbformat.v4.new_markdown_cell("*Worked solution.* It is one.", metadata={"tags": ["worked-solution"]}),
        nbformat.v4.new_code_cell(f"{classroom.BEGIN}\ny = 2\n{classroom.END}", metadata={"tags": ["solution"]}),
        nbformat.v4.new_code_cell(
            f"# NBVAL_CHECK_OUTPUT\n{classroom.BEGIN}\nx = 1.0\n{classroom.END}\nimu_lab.check()",
            metadata={"tags": ["solution"]},
        ),
        nbformat.v4.new_code_cell(
            f"def f():\n    {classroom.BEGIN}\n    return 1\n    {classroom.END}\n"
            f"{classroom.BEGIN_HIDDEN}\nassert f() == 1\n{classroom.END_HIDDEN}\nprint(f())"
        ),
        nbformat.v4.new_code_cell("print(lesson01.key(rec))", metadata={"tags": ["answer-key"]}),
        nbformat.v4.new_markdown_cell(f"Explain.\n{classroom.BEGIN}\nBecause.\n{classroom.END}"),
    ]
    nb.cells[5].outputs = [nbformat.v4.new_output("stream", text="[x] correct\n")]
    nb.cells[5].execution_count = 3
    student, notes = classroom.student_version(nb, "99")
    assert notes == []
    src = [c.source for c in student.cells]
    assert src[:3] == ["# 99 · Test", "x = ...", "imu_lab.check('x', x, expected=1.0, tol=0.1)"]
    assert src[3] == classroom.CODE_STUB + "\nimu_lab.check()"  # the stub-only cell before it was dropped
    assert (
        src[4]
        == "def f():\n" + "\n".join("    " + ln for ln in classroom.CODE_STUB.split("\n")) + "\n    ...\nprint(f())"
    )  # an indented block keeps a statement; hidden tests are gone
    assert src[5] == f"Explain.\n{classroom.TEXT_STUB}"
    assert len(src) == 6 and all(c.get("outputs", []) == [] for c in student.cells)
    compile(src[4], "cell", "exec")
    unmarked = nbformat.v4.new_notebook()
    unmarked.cells = [
        nb.cells[1],
        nb.cells[2],
        nbformat.v4.new_markdown_cell("*Worked solution.* One."),
        nbformat.v4.new_code_cell("x = 1.0\nimu_lab.check('x', x, expected=1.0, tol=0.1)"),
    ]
    for c in unmarked.cells:
        c.metadata = {}
    student, notes = classroom.student_version(unmarked, "99")
    assert "marked in memory" in notes[0]
    assert [c.source for c in student.cells][
        2
    ] == classroom.CODE_STUB + "\nimu_lab.check('x', x, expected=1.0, tol=0.1)"


# --------------------------------------------------------------------------------------
# Student versions and handouts, written once into a temporary folder
# --------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def built(tmp_path_factory):
    before = _files(ROOT / "notebooks", ROOT / "data")
    res = classroom.build_student(tmp_path_factory.mktemp("class") / "student", timeout=120, log=lambda *a: None)
    assert _files(ROOT / "notebooks", ROOT / "data") <= before, "the command wrote into notebooks/ or data/"
    return res


def test_student_versions_hold_no_solution_and_no_key(built):
    assert set(built["notebooks"]) == {p.stem for p in NOTEBOOKS}
    for path in NOTEBOOKS:
        instructor = classroom.mark(_read(path), classroom._lesson(path))
        student = _read(built["notebooks"][path.stem]["path"])
        text = "\n".join(c.source for c in student.cells)
        lines = {ln.strip() for ln in text.split("\n")}
        leaked = _solution_lines(instructor) & lines
        assert not leaked, f"{path.stem}: solution code in the student version: {sorted(leaked)[:3]}"
        for word in (
            "BEGIN SOLUTION",
            "END SOLUTION",
            "HIDDEN TESTS",
            "Worked solution",
            "NBVAL_CHECK_OUTPUT",
            "assess.",
        ):
            assert word not in text, f"{path.stem}: {word!r} in the student version"
        assert classroom.CODE_STUB in text
        for cell in student.cells:
            assert not {classroom.TAG_WORKED, classroom.TAG_KEY, classroom.TAG_SOLUTION} & set(classroom._tags(cell))
            assert "nbgrader" not in cell.metadata
            if cell.cell_type == "code":
                assert cell.outputs == [] and cell.execution_count is None
        for ex in classroom.exercises(instructor):  # the student's cell and the self-check are kept as they are
            assert instructor.cells[ex["exercise"]].source in [c.source for c in student.cells]
            assert instructor.cells[ex["check"]].source in [c.source for c in student.cells]
        assert "widgets" not in student.metadata and student.metadata["kernelspec"]["name"] == "python3"


def test_student_notebooks_run_and_the_checks_say_not_done_yet(built):
    for name, info in built["notebooks"].items():
        assert info["error"] == "", f"{name} failed to run: {info['error'][:400]}"
        ran = info["executed"]
        assert not [o for c in ran.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
        checks = [c for c in ran.cells if {classroom.TAG_CHECK, classroom.TAG_YOUR_TURN} & set(classroom._tags(c))]
        assert len(checks) >= 2, name
        for cell in checks:
            said = "".join(o.get("text", "") for o in cell.outputs if o.output_type == "stream")
            assert "not done yet" in said and "] correct" not in said, f"{name}: {cell.source[:60]!r} said {said!r}"


def test_handouts_are_printable_and_hold_no_solution(built):
    out = built["outdir"]
    for path in NOTEBOOKS:
        page = (out / "handouts" / f"{path.stem}.html").read_text(encoding="utf-8")
        text = classroom.text_of_html(page)
        assert built["notebooks"][path.stem]["title"] in text
        assert "not done yet" in text and "Worked solution" not in text
        assert not _solution_lines(classroom.mark(_read(path), classroom._lesson(path))) & {
            ln.strip() for ln in text.split("\n")
        }
        assert page.count("data:image/png") >= 2, f"{path.stem}: figures missing"
        assert "widget-view+json" not in page and "interactive(children" not in text
    sheets = sorted((ROOT / "labs").glob("[0-9][0-9]_*.md"))
    assert len(sheets) >= 8
    for sheet in sheets:
        assert (out / "labs" / sheet.name).read_text(encoding="utf-8") == sheet.read_text(encoding="utf-8")
        lab = classroom.text_of_html((out / "handouts" / f"{sheet.stem}-lab.html").read_text(encoding="utf-8"))
        assert "Assessment" in lab and "Q1." in lab and "Path A" in lab and "Path B" in lab
    readme = (out / "README.md").read_text()
    assert "student version" in readme and "## The live lab with your phone" in readme  # the lab sheets point there
    assert "1. Install phyphox" in readme and "fake-phone" in readme
    assert (out / "data" / "README.md").read_text() == (ROOT / "data" / "README.md").read_text()  # lesson 00 links it
    sliders = classroom.text_of_html((out / "handouts" / "01_tilt_from_gravity.html").read_text(encoding="utf-8"))
    assert "Sliders at their starting values" in sliders and "roll phi (deg) = 20" in sliders


def test_the_command_writes_only_where_it_may(tmp_path):
    for bad in (ROOT / "notebooks" / "student", ROOT / "data", ROOT):
        with pytest.raises(classroom.ClassroomError, match="choose"):
            classroom.build_student(bad, handouts=False, log=lambda *a: None)
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("a student's work")
    with pytest.raises(classroom.ClassroomError, match="did not write"):
        classroom.build_student(tmp_path / "mine", handouts=False, log=lambda *a: None)
    first = classroom.build_student(tmp_path / "again", [NOTEBOOKS[0]], handouts=False, log=lambda *a: None)
    classroom.build_student(tmp_path / "again", [NOTEBOOKS[0]], handouts=False, log=lambda *a: None)  # its own
    assert first["notebooks"][NOTEBOOKS[0].stem]["path"].exists()
    assert not (tmp_path / "again" / "handouts" / f"{NOTEBOOKS[0].stem}.html").exists()


def test_the_command_never_writes_through_a_link_or_into_a_file(tmp_path, capsys):
    """Issue 16: OUTDIR/notebooks linked to the instructor notebooks had them overwritten. Here the link points to
    a copy in a temporary folder, never to notebooks/."""
    instructor = tmp_path / "instructor"
    instructor.mkdir()
    (instructor / NOTEBOOKS[0].name).write_bytes(NOTEBOOKS[0].read_bytes())
    snapshot = _tree(instructor)
    build = lambda out: classroom.build_student(out, [NOTEBOOKS[0]], handouts=False, log=lambda *a: None)  # noqa: E731
    linked = tmp_path / "o"
    linked.mkdir()
    (linked / classroom.MARKER).touch()
    (linked / "notebooks").symlink_to(instructor, target_is_directory=True)
    with pytest.raises(classroom.ClassroomError, match=r"notebooks is a link .*never written through a link"):
        build(linked)
    one = tmp_path / "one"  # one file linked, the folder real
    (one / "notebooks").mkdir(parents=True)
    (one / classroom.MARKER).touch()
    (one / "notebooks" / NOTEBOOKS[0].name).symlink_to(instructor / NOTEBOOKS[0].name)
    with pytest.raises(classroom.ClassroomError, match="is a link"):
        build(one)
    (one / "notebooks" / NOTEBOOKS[0].name).unlink()
    (one / "notebooks" / NOTEBOOKS[0].name).hardlink_to(instructor / NOTEBOOKS[0].name)
    with pytest.raises(classroom.ClassroomError, match="hard link"):
        build(one)
    assert _tree(instructor) == snapshot and not (linked / "README.md").exists(), "nothing is written before the check"
    a_file = tmp_path / "notes.txt"
    a_file.write_text("not a folder")
    for bad in (a_file, a_file / "student"):
        with pytest.raises(classroom.ClassroomError, match="is a file, not a folder"):
            build(bad)
    assert classroom.main(["student", str(a_file), "--no-handouts"]) == 2
    assert "notes.txt is a file, not a folder" in capsys.readouterr().err
    assert a_file.read_text() == "not a folder" and _tree(instructor) == snapshot


# --------------------------------------------------------------------------------------
# Answer keys
# --------------------------------------------------------------------------------------
def _printed(name: str) -> str:
    """Everything the instructor notebook's checked cells print (their stored outputs)."""
    nb = _read(ROOT / "notebooks" / f"{name}.ipynb")
    return "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)


def _arr(text: str) -> np.ndarray:
    return np.array(text.replace(",", " ").split(), dtype=float)


def _f(v, fmt):
    return format(float(v), fmt)


# (notebook, pattern of what it prints, lesson, question, the same numbers from the key: strings or arrays)
AGREE = [
    (
        "00_start_here",
        r"tilts\s+(\S+) s to\s+(\S+) s",
        "00",
        "Q1",
        lambda v: (_f(v["segments"]["tilts"][0], ".1f"), _f(v["segments"]["tilts"][1], ".1f")),
    ),
    (
        "02_gyro_integration_and_drift",
        r"mean gyro reading in the opening rest \(deg/s\): \[([^\]]+)\]",
        "00",
        "Q3",
        lambda v: (np.round(v["gyr_mean_dps"], 3),),
    ),
    (
        "01_tilt_from_gravity",
        r"rest, exact : roll error mean (\S+) deg, std (\S+) deg; pitch error mean (\S+) deg, "
        r"std (\S+) deg",
        "01",
        "Q1",
        lambda v: (
            _f(v["roll_err_mean_deg"], "+.2f"),
            _f(v["roll_err_std_deg"], ".2f"),
            _f(v["pitch_err_mean_deg"], "+.2f"),
            _f(v["pitch_err_std_deg"], ".2f"),
        ),
    ),
    (
        "01_tilt_from_gravity",
        r"accelerometer noise at rest \(std per sample, m/s\^2\): \[([^\]]+)\]",
        "01",
        "Q2",
        lambda v: (np.round(v["acc_std"], 4),),
    ),
    (
        "01_tilt_from_gravity",
        r"roll offset b_y/g = (\S+) deg, pitch offset -b_x/g = (\S+) deg",
        "01",
        "Q2",
        lambda v: (_f(v["roll_offset_deg"], "+.2f"), _f(v["pitch_offset_deg"], "+.2f")),
    ),
    (
        "01_tilt_from_gravity",
        r"tilts\s+course: RMS error roll\s+(\S+) deg, pitch\s+(\S+) deg; worst\s+(\S+) deg",
        "01",
        "Q3",
        lambda v: tuple(_f(v[k], ".2f") for k in ("course_rms_roll_deg", "course_rms_pitch_deg", "course_worst_deg")),
    ),
    (
        "01_tilt_from_gravity",
        r"tilts\s+exact : RMS error roll\s+(\S+) deg, pitch\s+(\S+) deg; worst\s+(\S+) deg",
        "01",
        "Q3",
        lambda v: tuple(_f(v[k], ".2f") for k in ("exact_rms_roll_deg", "exact_rms_pitch_deg", "exact_worst_deg")),
    ),
    (
        "01_tilt_from_gravity",
        r"peak horizontal acceleration (\S+) m/s\^2 -> predicted tilt error atan\(a/g\) = (\S+) "
        r"deg; observed worst (\S+) deg",
        "01",
        "Q4",
        lambda v: (
            _f(v["peak_horizontal_acc"], ".2f"),
            _f(v["predicted_deg"], ".1f"),
            _f(v["worst_tilt_error_deg"], ".1f"),
        ),
    ),
    (
        "02_gyro_integration_and_drift",
        r"bias from the opening rest \(deg/s\): \[([^\]]+)\] \+/- \[([^\]]+)\]",
        "02",
        "Q1",
        lambda v: (np.round(v["bias_dps"], 4), np.round(v["stderr_dps"], 4)),
    ),
    (
        "02_gyro_integration_and_drift",
        r"raw integral: (\S+) deg after 10 s, (\S+) deg after",
        "02",
        "Q2",
        lambda v: (_f(v["raw_err_10s_deg"], ".1f"), _f(v["raw_err_end_deg"], ".1f")),
    ),
    (
        "02_gyro_integration_and_drift",
        r"bias removed: (\S+) deg after 10 s, (\S+) deg after",
        "02",
        "Q2",
        lambda v: (_f(v["corrected_err_10s_deg"], ".2f"), _f(v["corrected_err_end_deg"], ".2f")),
    ),
    (
        "02b_allan_deviation",
        r"noise density from the spectrum \(deg/s/sqrt\(Hz\)\): \[([^\]]+)\]\n"
        r"standard deviation at rest \(deg/s\):\s+\[([^\]]+)\]\npeak-to-peak at rest \(deg/s\):\s+\[([^\]]+)\]",
        "02",
        "Q3",
        lambda v: (np.round(v["density_dps_rthz"], 4), np.round(v["std_dps"], 3), np.round(v["p2p_dps"], 3)),
    ),
    (
        "02b_allan_deviation",
        r"no bias removed: (\S+) deg over \d+ s -> bias (\S+) deg/s",
        "02",
        "Q4",
        lambda v: (_f(v["final_error_deg"], ".2f"), _f(v["bias_end_dps"], ".3f")),
    ),
    (
        "02b_allan_deviation",
        r"rms error over the stretch is (\S+) deg \(with no bias removed: (\S+) deg\)",
        "02",
        "Q4",
        lambda v: (_f(v["rms_tuned_deg"], ".2f"), _f(v["rms_untuned_deg"], ".1f")),
    ),
    (
        "02_gyro_integration_and_drift",
        r"doubling the bias moves t\* = \(N/b\)\^2 from (\S+) s to (\S+) s",
        "02",
        "Q5",
        lambda v: (_f(v["crossover_s"], ".2f"), _f(v["crossover_double_s"], ".2f")),
    ),
    (
        "02_gyro_integration_and_drift",
        r"the bias: the mean of the still samples, gyr\[still\]\.mean\(axis=0\); on the opening rest \[([^\]]+)\]",
        "02",
        "Q6",
        lambda v: (np.round(v["bias_dps"], 4),),
    ),
    ("03b_spectrum_and_discretisation", r"noise floor (\S+) \(rad/s\)\^2/Hz", "03", "Q1",
     lambda v: (_f(v["floor"], ".2e"),)),
    (
        "03b_spectrum_and_discretisation",
        r"band edge (\S+) rad/s \((\S+) Hz\) -> wn = (\S+) rad/s",
        "03",
        "Q1",
        lambda v: (_f(v["edge_rad_s"], ".1f"), _f(v["edge_hz"], ".2f"), _f(v["wn_rad_s"], ".1f")),
    ),
    (
        "03_filter_bandwidth_bode",
        r"wn  50\.0: bandwidth continuous\s+(\S+), Tustin\s+(\S+),",
        "03",
        "Q2",
        lambda v: (_f(v["bandwidth"], ".2f"), _f(v["bandwidth_discrete"], ".2f")),
    ),
    (
        "03_filter_bandwidth_bode",
        r"delay: measured (\S+) ms, filter (\S+) ms",
        "03",
        "Q2",
        lambda v: (_f(v["delay_measured_ms"], ".1f"), _f(v["delay_discrete_ms"], ".1f")),
    ),
    (
        "03_filter_bandwidth_bode",
        r"noise at rest: (\S+) -> (\S+) mrad/s \((\S+) % left; the filter alone predicts (\S+) %",
        "03",
        "Q2",
        lambda v: (
            _f(1e3 * v["noise_raw"], ".2f"),
            _f(1e3 * v["noise_filtered"], ".2f"),
            _f(v["noise_ratio_pct"], ".0f"),
            _f(v["noise_gain_pct"], ".0f"),
        ),
    ),
    *[
        (
            "03_filter_bandwidth_bode",
            rf"wn {wn:5.1f} rad/s: delay\s+(\S+) ms \(measured\s+(\S+)\), noise left\s+(\S+) % "
            r"\(measured\s+(\S+) %\)",
            "03",
            "Q3",
            lambda v, i=i: (
                _f(v["delay_ms"][i], ".1f"),
                _f(v["delay_measured_ms"][i], ".1f"),
                _f(v["noise_gain_pct"][i], ".1f"),
                _f(v["noise_ratio_pct"][i], ".1f"),
            ),
        )
        for i, wn in enumerate((10.0, 20.0, 50.0, 100.0, 200.0))
    ],
    (
        "03_filter_bandwidth_bode",
        r"wn = (\S+) rad/s: delay \S+ ms, noise left (\S+) \(.*measured at rest (\S+)\)",
        "03",
        "Q4",
        lambda v: (_f(v["wn_rad_s"], ".1f"), _f(v["noise_left"], ".3f"), _f(v["noise_left_measured"], ".3f")),
    ),
    (
        "03_filter_bandwidth_bode",
        r"b = \[([^\]]+)\], a = \[([^\]]+)\]",
        "03",
        "Q5",
        lambda v: (", ".join(f"{x:.6f}" for x in v["b"]), ", ".join(f"{x:.6f}" for x in v["a"])),
    ),
    (
        "04_angular_acceleration",
        r"sigma = (\S+) mrad/s per sample",
        "04",
        "Q1",
        lambda v: (_f(1e3 * v["sigma"], ".2f"),),
    ),
    (
        "04_angular_acceleration",
        r"raw difference: std (\S+) rad/s\^2",
        "04",
        "Q1",
        lambda v: (_f(v["noise_raw"], ".3f"),),
    ),
    (
        "04_angular_acceleration",
        r"s H\(s\), wn 80: std (\S+) rad/s\^2 .*, (\S+) times less",
        "04",
        "Q1",
        lambda v: (_f(v["noise_filtered"], ".3f"), _f(v["ratio"], ".1f")),
    ),
    *[
        (
            "04_angular_acceleration",
            rf"wn {wn:5.1f} rad/s: noise at rest (\S+) rad/s\^2, delay\s+(\S+) ms",
            "04",
            "Q2",
            lambda v, wn=wn: (_f(v[f"noise_{wn:g}"], ".3f"), _f(v[f"delay_{wn:g}_ms"], ".1f")),
        )
        for wn in (10.0, 50.0, 100.0)
    ],
    (
        "04_angular_acceleration",
        r"noise ratio wn 100 / wn 50: (\S+);",
        "04",
        "Q2",
        lambda v: (_f(v["ratio_100_50"], ".2f"),),
    ),
    (
        "04_angular_acceleration",
        r"raw difference (\S+) rad/s\^2, s H\(s\) with wn 80 (\S+) rad/s\^2",
        "04",
        "Q3",
        lambda v: (_f(v["rms_raw"], ".3f"), _f(v["rms_filtered_80"], ".3f")),
    ),
    (
        "04_angular_acceleration",
        r"best wn (\S+) rad/s: RMS error (\S+) rad/s\^2; the raw difference's \S+ rad/s\^2 is (\S+) times that",
        "04",
        "Q3",
        lambda v: (_f(v["best_wn"], ".0f"), _f(v["best_rms"], ".3f"), _f(v["improvement"], ".1f")),
    ),
    (
        "04_angular_acceleration",
        r"noise at rest: central difference (\S+) rad/s\^2 \(.*\), backward difference (\S+) rad/s\^2",
        "04",
        "Q4",
        lambda v: (_f(v["noise_central"], ".3f"), _f(v["noise_backward"], ".3f")),
    ),
    (
        "05_magnetometer_calibration",
        r"the readings cover (\d+) % of the sphere of directions",
        "05",
        "Q1",
        lambda v: (_f(100 * v["fraction"], ".0f"),),
    ),
    ("05b_calibration_in_depth", r"(\d+)% of 104 direction bins", "05", "Q1",
     lambda v: (_f(100 * v["fraction"], ".0f"),)),
    ("05b_calibration_in_depth", r"'\+y': (\d+)", "05", "Q1", lambda v: (_f(v["pole_gap_deg"]["+y"], ".0f"),)),
    (
        "05_magnetometer_calibration",
        r"min/max: h = \[([^\]]+)\] uT",
        "05",
        "Q2",
        lambda v: (np.round(v["h_minmax_uT"], 2),),
    ),
    (
        "05_magnetometer_calibration",
        r"fit    : h = \[([^\]]+)\] uT",
        "05",
        "Q2",
        lambda v: (np.round(v["h_fit_uT"], 2),),
    ),
    (
        "05_magnetometer_calibration",
        r"h_x 40, scales 1.3 and 1: centre and half-widths \(uT\): x-y \(\+40, -10\) 65 x 50.*"
        r"after min/max spread (\S+) %",
        "05",
        "Q5",
        lambda v: (_f(100 * v["h_x 40, scales 1.3 and 1"], ".2f"),),
    ),
    *[
        (
            "05_magnetometer_calibration",
            rf"{re.escape(name)}\s*: spread of \|m\|\s+(\S+) %",
            "05",
            "Q3",
            lambda v, key=key: (_f(v[f"{key}_spread_pct"], ".2f"),),
        )
        for name, key in (
            ("raw", "raw"),
            ("hard iron only", "hard_iron_only"),
            ("min/max", "minmax"),
            ("ellipsoid fit", "ellipsoid_fit"),
        )
    ],
    *[
        (
            "05_magnetometer_calibration",
            rf"{re.escape(name)}\s*: spread of .*; dip\s+(\S+) deg, spread\s+(\S+) deg",
            "05",
            "Q4",
            lambda v, key=key: (_f(v[f"{key}_dip_deg"], ".1f"), _f(v[f"{key}_dip_spread_deg"], ".2f")),
        )
        for name, key in (
            ("raw", "raw"),
            ("hard iron only", "hard_iron_only"),
            ("min/max", "minmax"),
            ("ellipsoid fit", "ellipsoid_fit"),
        )
    ],
    ("06_heading", r"(\d+) magnetometer samples in the turns", "06", "Q1", lambda v: (str(v["n"]),)),
    ("06_heading", r"ellipsoid fit, true tilt: (\S+) deg", "06", "Q1", lambda v: (_f(v["rms_true_deg"], ".2f"),)),
    *[
        (
            "06_heading",
            rf"{label}\s*: RMS error level\s+(\S+) deg, at 15 deg tilt\s+(\S+) deg, at 30 deg tilt\s+(\S+) deg",
            "06",
            "Q1",
            lambda v, k=k: tuple(_f(v[f"rms_{k}_{c}_deg"], ".2f") for c in (0, 15, 30)),
        )
        for label, k in (("true tilt", "true"), ("no tilt compensation", "none"))
    ],
    (
        "06_heading",
        r"accelerometer tilt error: roll RMS (\S+) deg, pitch RMS (\S+) deg",
        "06",
        "Q2",
        lambda v: (_f(v["tilt_rms_roll_deg"], ".2f"), _f(v["tilt_rms_pitch_deg"], ".2f")),
    ),
    (
        "06_heading",
        r"accelerometer's tilt: (\S+) deg \(true tilt: (\S+) deg\); added in quadrature: (\S+) deg",
        "06",
        "Q2",
        lambda v: (_f(v["rms_acc_deg"], ".2f"), _f(v["rms_true_deg"], ".2f"), _f(v["added_deg"], ".2f")),
    ),
    (
        "06_heading",
        r"pitching by -15 deg facing west \(the error curves differ by up to (\S+) deg\).*facing west differs by "
        r"up to (\S+) deg",
        "06",
        "Q3",
        lambda v: (_f(v["west_minus_deg"], ".2f"), _f(v["west_plus_deg"], ".1f")),
    ),
    (
        "07b_kalman_vqf_and_bias",
        r"tau = 5 s: crossover 1/tau = (\S+) rad/s = (\S+) Hz",
        "07",
        "Q1",
        lambda v: (_f(v["crossover_rad_s"], ".2f"), _f(v["crossover_hz"], ".4f")),
    ),
    *[
        (
            "07b_kalman_vqf_and_bias",
            rf"omega = {re.escape(f'{w:5.2f}')} rad/s: \|LP\| =\s+(\S+) dB \(\s*(\S+) deg\), \|HP\| =\s+(\S+) dB "
            r"\(\s*(\S+) deg\), \|LP \+ HP\| = (\S+)",
            "07",
            "Q1",
            lambda v, i=i: (
                _f(v["lp_db"][i], ".2f"),
                _f(v["lp_phase_deg"][i], ".1f"),
                _f(v["hp_db"][i], ".2f"),
                _f(v["hp_phase_deg"][i], ".1f"),
                _f(v["sum"][i], ".6f"),
            ),
        )
        for i, w in enumerate((0.02, 0.2, 2.0))
    ],
    (
        "07_complementary_filter",
        r"\|LP\| at 2 pi rad/s: (\S+) for tau 0.5 s, (\S+) for tau 5 s",
        "07",
        "Q1",
        lambda v: (_f(v["lp_move_0.5"], ".2f"), _f(v["lp_move_5"], ".3f")),
    ),
    (
        "07b_kalman_vqf_and_bias",
        r"peak speed of the moves v = (\S+) m/s; accelerometer tilt noise (\S+) deg per sample",
        "07",
        "Q2",
        lambda v: (_f(v["speed_m_s"], ".2f"), _f(v["tilt_noise_deg"], ".2f")),
    ),
    *[
        (
            "07b_kalman_vqf_and_bias",
            rf"\n\s*{tau:.1f} \|\s+(\S+) deg \|\s+(\S+) deg \|\s+(\S+) deg \|\s+(\S+)",
            "07",
            "Q2",
            lambda v, i=i: (
                _f(v["bias_error_deg"][i], ".2f"),
                _f(v["noise_left_deg"][i], ".3f"),
                _f(v["random_walk_deg"][i], ".3f"),
                _f(v["leak_deg"][i], ".2f") if np.isfinite(v["leak_deg"][i]) else "n/a",  # tau shorter than a move
            ),
        )
        for i, tau in enumerate((0.5, 1.0, 2.0, 5.0, 10.0))
    ],
    *[
        (
            "07_complementary_filter",
            rf"\n{re.escape(name)}\s+\|" + r"\s+(\S+)\s+(\S+)\s+(\S+) \|" * 2 + r"\s+(\S+)\s+(\S+)\s+(\S+)\n",
            "07",
            "Q3",
            lambda v, name=name: tuple(
                _f(v["table"][name][g][j], ".2f") for g in ("quiet", "accelerating", "all") for j in range(3)
            ),
        )
        for name in (
            "accelerometer only (+ magnetometer)",
            "gyro only (raw)",
            "gyro only (bias from rest)",
            "complementary (bias from rest)",
        )
    ],
    *[
        (
            "07b_kalman_vqf_and_bias",
            rf"{re.escape(f'{name:35s}')}: best tau on the grid\s+(\S+) s, worst RMS \(roll or pitch, quiet or "
            r"accelerating\) (\S+) deg\n\s+at tau (\S+) s: quiet \[([^\]]+)\], accelerating \[([^\]]+)\]",
            "07",
            "Q4",
            lambda v, k=k: (
                _f(v[f"best_tau_{k}_s"], ".2f"),
                _f(v[f"worst_{k}_deg"], ".2f"),
                _f(v[f"tau_near_{k}_s"], ".2f"),
                np.round(v[f"quiet_{k}_deg"], 2),
                np.round(v[f"accelerating_{k}_deg"], 2),
            ),
        )
        for name, k in (("raw gyro", "raw"), ("bias from the opening rest removed", "rest"))
    ],
    *[
        (
            "07b_kalman_vqf_and_bias",
            rf"tau_heading {t_h:4.1f} s: heading RMS (\S+) deg",
            "07",
            "Q4",
            lambda v, t_h=t_h: (_f(v[f"heading_{t_h:g}_deg"], ".2f"),),
        )
        for t_h in (1.0, 5.0, 20.0)
    ],
    (
        "07b_kalman_vqf_and_bias",
        r"gyro bias from the opening rest \(deg/s\): \[([^\]]+)\]",
        "07",
        "Q5",
        lambda v: (np.round(v["rest_bias_dps"], 3),),
    ),
    *[
        (
            "07_complementary_filter",
            rf"tau {t_:4.1f} s, bias {'removed' if kept == 'removed' else 'not removed'}: RMS roll / pitch quiet "
            r"(\S+) / (\S+) deg, accelerating (\S+) / (\S+) deg",
            "07",
            "Q5",
            lambda v, t_=t_, kept=kept: tuple(_f(x, ".2f") for x in v[f"study_{t_:g}_{kept}_deg"]),
        )
        for t_, kept in (
            (0.1, "removed"),
            (2.0, "removed"),
            (5.0, "removed"),
            (20.0, "removed"),
            (1.0, "kept"),
            (20.0, "kept"),
        )
    ],
    (
        "07b_kalman_vqf_and_bias",
        r"bias learned \(tau_bias = 4 tau = 20 s\): RMS roll / pitch / heading (\S+) / (\S+) / (\S+) deg from there "
        r"on, (\S+) / (\S+) / (\S+) deg at the closing rest",
        "07",
        "Q5",
        lambda v: tuple(_f(x, ".2f") for g in ("all", "rest_end") for x in v["learned_deg"][g]),
    ),
    (
        "07b_kalman_vqf_and_bias",
        r"learned bias at the end \(deg/s\): \[([^\]]+)\]  from the rest: \[([^\]]+)\]",
        "07",
        "Q5",
        lambda v: (np.round(v["learned_bias_dps"], 2), np.round(v["rest_bias_dps"], 2)),
    ),
    (
        "07b_kalman_vqf_and_bias",
        r"tau = (\S+) s: roll RMS (\S+) deg accelerating, (\S+) deg in quiet motion",
        "07",
        "Q6",
        lambda v: (_f(v["tau_s"], ".2f"), _f(v["roll_accelerating_deg"], ".2f"), _f(v["roll_quiet_deg"], ".2f")),
    ),
    (
        "07b_kalman_vqf_and_bias",
        r"\[tau without a bias\] (correct): (.*)",
        "07",
        "Q6",
        lambda v: (v["check_verdict"], v["check_detail"]),  # the key runs the notebook's check on the solution's tau
    ),
    (
        "07b_kalman_vqf_and_bias",
        r"bias removed, accelerating pitch: tau times the RMS error \(deg s\) (.*)",
        "07",
        "Q4",
        lambda v: (", ".join(f"{v['tau_times_pitch_error_deg_s'][k]:.2f} at {lesson07.TAUS_07[k]:.2f} s"
                             for k in (0, 5, 7, 9)),),
    ),
    (
        "07_complementary_filter",
        r"K = (\S+) \(closed form (\S+)\), the crossover this gain implies: tau = (\S+) s",
        "07",
        "Q8",
        lambda v: (_f(v["K"], ".5f"), _f(v["K_closed"], ".5f"), _f(v["tau_kalman_s"], ".2f")),
    ),
]


@pytest.fixture(scope="module")
def course_keys():
    rec = imu_lab.course_recording()
    return {lid: assess.key(lid, rec) for lid in assess.KEYS}


@pytest.mark.parametrize("case", AGREE, ids=lambda c: f"{c[2]}-{c[3]}-{c[1][:24]}")
def test_the_key_agrees_with_the_notebook(case, course_keys):
    name, pattern, lesson, q, expect = case
    m = re.search(pattern, _printed(name))
    assert m, f"{name} no longer prints {pattern!r}: update the key or this test"
    answer = course_keys[lesson][q]
    assert answer.available, answer.missing
    for got, want in zip(m.groups(), expect(answer.values), strict=True):
        if isinstance(want, np.ndarray):
            np.testing.assert_array_equal(_arr(got), want)
        else:
            assert got == want, f"{name} prints {got}, the key {want} ({lesson} {q})"


def test_every_key_answers_on_the_shipped_recording_and_the_lab_sheets_ask_its_questions(course_keys):
    for lid, key in course_keys.items():
        assert all(a.available and a.lines for a in key.values()), lid
        sheet = (ROOT / "labs" / f"{assess.LESSONS[lid][0]}.md").read_text(encoding="utf-8")
        assert re.findall(r"^\*\*(Q\d+)\.\*\*", sheet, flags=re.M) == list(key), f"lab sheet {lid} and its key differ"
        text = assess.format_key(lid, key)
        assert "NOT AVAILABLE" not in text and text.count("\nQ") == len(key)


def test_the_key_of_lesson_08_agrees_with_its_phone_export(tmp_path):
    course = imu_lab.course_recording().between(0, 70)  # exactly as notebook 08b writes it
    export = phyphox.write_phyphox_export(
        course,
        tmp_path / "phone-export.zip",
        rates={"acc": 200.0, "gyr": 100.0, "mag": 50.0},
        offsets={"acc": 0.0021, "gyr": 0.0137, "mag": 0.0093},
        sep=";",
        decimal=",",
    )
    key = lesson08.key(phyphox.load_phyphox(export))
    printed = _printed("08b_file_formats_and_sensor_rates")  # the export's sections moved to the going-further notebook
    v1, v2 = key["Q1"].values, key["Q2"].values
    assert f"{v1['n']} samples, {v1['duration_s']:.4g} s at {v1['fs_hz']:.1f} Hz" in printed
    assert f"segments: {{'rest': {v1['segments']['rest']}}} mag_rate {v1['mag_rate_hz']:.1f} Hz" in printed
    assert f"roll {v2['roll_deg']:+.2f} deg, pitch {v2['pitch_deg']:+.2f} deg" in printed
    assert "NOT AVAILABLE" in assess.format_key("08", key) and "ground-truth" in key["Q3"].missing


def _broad_like(path, n=900, fs=100.0, rest=300, move=300, gyr_noise=0.0):
    """A small file in BROAD's structure: rest, a slow roll and yaw (ENU), rest; a few rows without reference.

    ``rest`` samples at rest, ``move`` samples of motion, then rest to the end (``n`` samples in all);
    ``gyr_noise``: white noise on the gyro (rad/s per sample).
    """
    k = np.arange(n)
    s = np.clip((k - rest) / move, 0, 1)
    phi, psi = np.radians(25) * np.sin(np.pi * s), np.radians(90) * s
    q_enu = euler_to_quat(phi, np.zeros(n), psi)
    body = lambda v: quat_rotate(q_enu * [1, -1, -1, -1], v)  # noqa: E731  (world -> body)
    rng = np.random.default_rng(3)
    acc = body(np.array([0.0, 0.0, G])) + rng.normal(0, 0.02, (n, 3))
    mag = body(np.array([0.0, 18.0, -45.0])) + rng.normal(0, 0.2, (n, 3))  # north 18 uT, 45 uT down (ENU)
    gyr = np.gradient(np.column_stack([phi, np.zeros(n), psi]), 1 / fs, axis=0) + 0.01
    gyr += rng.normal(0, gyr_noise, (n, 3)) if gyr_noise else 0.0
    q = q_enu.copy()
    q[rest + 100 : rest + 105] = np.nan
    scipy.io.savemat(
        path,
        {
            "imu_gyr": gyr,
            "imu_acc": acc,
            "imu_mag": mag,
            "opt_quat": q,
            "sampling_rate": np.array([[fs]]),
            "movement": ((k >= rest) & (k < rest + move))[:, None],
            "info": np.array(["Trial: 99_fixture\nslow roll and yaw\n"]),
        },
    )
    return path


def test_the_keys_run_on_broads_structure_and_say_what_is_missing(tmp_path):
    rec = datasets.read_broad_mat(_broad_like(tmp_path / "99_fixture.mat"))
    assert set(rec.segments) == {"rest", "movement", "rest_end"}
    keys = {lid: assess.key(lid, rec) for lid in assess.KEYS}
    # as the lessons do (lessons.choose): 'movement' stands in, the reference's gap is filled, rates are derived
    q4 = keys["01"]["Q4"]
    assert q4.available and "'accelerating' segment; the key used 'movement'" in " ".join(q4.notes)
    assert "no true linear acceleration" in " ".join(q4.notes)  # this file has no reference position
    assert keys["01"]["Q3"].available and "'movement' in its place" in " ".join(keys["01"]["Q3"].notes)
    assert keys["06"]["Q1"].available and any("longest stretch" in n for n in keys["06"]["Q1"].notes)
    assert keys["06"]["Q1"].values["n"] == 300  # every sample of the movement: the 5-row gap is filled by slerp
    check = keys["08"]["Q3"].values
    np.testing.assert_allclose(check["gravity"], [0.0, 0.0, G], atol=0.02)  # ENU -> NWU: gravity up ...
    assert abs(check["heading_deg"]) < 1.0  # ... and the field's horizontal part north
    np.testing.assert_allclose(keys["02"]["Q1"].values["bias_dps"], np.degrees(0.01), atol=0.01)
    q4 = keys["02"]["Q4"]  # the lesson's stand-in for the bias stretch: the rest, where the yaw stays put
    assert q4.available and any("rest segment" in n for n in q4.notes)
    np.testing.assert_allclose(q4.values["bias_end_dps"], np.degrees(0.01), atol=0.01)
    assert "3.0 s" in keys["04"]["Q1"].missing  # lesson 04 needs a longer rest than this file's 3 s
    k7 = keys["07"]
    assert [a.available for a in k7.values()] == [True, True, False, True, True, True, True, True]
    assert "ellipsoid fit" in k7["Q3"].missing  # a slow roll and yaw do not cover the sphere: the lesson stops
    assert any("calibration failed" in n for n in k7["Q4"].notes) and "heading_5_deg" not in k7["Q4"].values
    assert k7["Q2"].values["leak_deg"] is None and "n/a" in k7["Q2"].lines[2]
    assert k7["Q4"].values["best_tau_rest_s"] in lesson07.TAUS_07  # roll and pitch need no magnetometer
    for lid, key in keys.items():
        assert "Q1" in assess.format_key(lid, key, rec)
    longer = _broad_like(tmp_path / "98_fixture.mat", n=1500, rest=600, move=500, gyr_noise=0.002)
    longer = lesson04.key(datasets.read_broad_mat(longer))
    q3 = longer["Q3"]  # the true rate derived from the reference: the best cut-off against the truth
    assert q3.available and any("derived from the reference attitude" in n for n in q3.notes)
    assert 10 <= q3.values["best_wn"] <= 200 and q3.values["rms_raw"] > 0


def test_the_key_of_lesson_07_on_a_recording_without_a_truth():
    course = imu_lab.course_recording()
    phone = dataclasses.replace(course, ref_quat=None, extras={}, name="no truth", check_units=False)
    key = lesson07.key(phone)
    assert [q for q, a in key.items() if a.available] == ["Q1", "Q2", "Q5", "Q7", "Q8"]
    for q in ("Q3", "Q4", "Q6"):
        assert "ground-truth" in key[q].missing
    full = lesson07.key(course)
    for name in ("crossover_rad_s", "lp_db", "hp_phase_deg"):
        np.testing.assert_array_equal(key["Q1"].values[name], full["Q1"].values[name])
    assert key["Q2"].values["leak_deg"] is None and "the acceleration leak is left out" in " ".join(key["Q2"].notes)
    np.testing.assert_array_equal(key["Q2"].values["bias_error_deg"], full["Q2"].values["bias_error_deg"])
    np.testing.assert_allclose(key["Q5"].values["rest_bias_dps"], full["Q5"].values["rest_bias_dps"])
    np.testing.assert_allclose(key["Q5"].values["learned_bias_dps"], full["Q5"].values["learned_bias_dps"])
    assert "study_2_kept_deg" not in key["Q5"].values and "left out" in " ".join(key["Q5"].notes)
    # the key's numbers are theory where theory has them: the crossover, -3 dB there, b tau
    assert full["Q1"].values["crossover_rad_s"] == 1 / imu_lab.fusion.TAU
    np.testing.assert_allclose(full["Q1"].values["lp_db"][1], -10 * np.log10(2), atol=1e-9)
    np.testing.assert_allclose(full["Q2"].values["bias_error_deg"], 0.3 * np.array([0.5, 1, 2, 5, 10]))


def test_the_key_command(capsys, tmp_path):
    assert classroom.main(["key", "1"]) == 0
    out = capsys.readouterr().out
    assert (
        "Answer key, lesson 01" in out and "Q4. Tilt while the body accelerates" in out and "NOT AVAILABLE" not in out
    )
    path = imu_lab.course_recording().between(0.0, 40.0).save(tmp_path / "short.npz")
    assert classroom.main(["key", "01", "--recording", str(path), "--segment", "accelerating=20:30"]) == 0
    assert "NOT AVAILABLE" not in capsys.readouterr().out
    assert classroom.main(["key", "10"]) == 2
    assert "no answer key for lesson '10'" in capsys.readouterr().err
    assert classroom.main(["key", "01", "--segment", "tilts=5"]) == 2
    with pytest.raises(IMULabError, match="no answer key"):
        assess.lesson_id("99")
    with pytest.raises(IMULabError, match="Recording"):
        lesson01.key(np.zeros((10, 3)))


def test_course_py_runs_the_classroom_commands_in_the_course_environment(monkeypatch):
    import course

    calls = []
    monkeypatch.setattr(course, "setup", lambda: Path(sys.executable))
    monkeypatch.setattr(course.subprocess, "call", lambda cmd, **kw: calls.append((cmd, kw)) or 0)
    assert course.main(["key", "03", "--recording", "x.npz"]) == 0
    assert course.main(["student", "out"]) == 0
    assert course.main(["test", "-k", "tilt"]) == 0
    assert [c[0][1:] for c in calls] == [
        [str(ROOT / "tools" / "classroom.py"), "key", "03", "--recording", "x.npz"],
        [str(ROOT / "tools" / "classroom.py"), "student", "out"],
        ["-m", "pytest", "-k", "tilt"],
    ]
    assert calls[2][1] == {"cwd": ROOT}  # unchanged
    assert course.main(["student"]) == 2 and course.main(["nonsense"]) == 2


def test_course_py_lab_checks_the_port_and_never_prints_an_empty_token(monkeypatch, capsys):
    import course

    monkeypatch.setattr(course, "setup", lambda: Path(sys.executable))
    monkeypatch.setattr(course, "quiet_news", lambda: None)
    started = []

    class Lab:  # JupyterLab, not started
        def __init__(self, cmd, **kw):
            started.append((cmd, kw))

        def wait(self, timeout=None):
            return 0

    monkeypatch.setattr(course.subprocess, "Popen", Lab)
    for bad, said in ((["--port"], "'nothing'"), (["--port", "--no-browser"], "'--no-browser'"), (["--port=x"], "'x'")):
        assert course.main(["lab", *bad]) == 2
        assert f"--port needs a port number, for example --port 8890; got {said}" in capsys.readouterr().out
    assert not started
    monkeypatch.setenv("JUPYTER_TOKEN", "")
    assert course.main(["lab", "--port", "8890"]) == 0
    out = capsys.readouterr().out
    token = started[-1][1]["env"]["JUPYTER_TOKEN"]
    assert len(token) == 48 and f"http://127.0.0.1:8890/lab/tree/{course.START}?token={token}\n" in out
    assert "JUPYTER_TOKEN is empty" in out and "--port=" not in " ".join(map(str, started[-1][0]))
    monkeypatch.setenv("JUPYTER_TOKEN", "mine")
    assert course.main(["lab", "--port=8891", "--port-retries=0"]) == 0
    assert "8891/lab/tree/notebooks/00_start_here.ipynb?token=mine\n" in capsys.readouterr().out
    assert started[-1][1]["env"]["JUPYTER_TOKEN"] == "mine"


# --------------------------------------------------------------------------------------
# JupyterHub and Binder
# --------------------------------------------------------------------------------------
def test_binder_files_are_in_step_with_environment_txt():
    py = binder.image_python()
    tested = re.search(r"tested on Python ([\d., ]+)", (ROOT / "environment.txt").read_text()).group(1)
    assert py in [v.strip() for v in tested.split(",")], (
        "binder/runtime.txt must name a Python the course was tested on"
    )
    text = (ROOT / "binder" / "requirements.txt").read_text()
    assert text == binder.requirements_text(), "run: python tools/binder.py"
    pins = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    env = (ROOT / "environment.txt").read_text()
    assert all(re.search(rf"^{re.escape(p)}(;|$)", env, flags=re.M) for p in pins)
    assert {"numpy==2.4.6", "control==0.10.2", "jupyterlab==4.6.7"} <= set(pins) or py != "3.11"
    assert len(pins) == len({p.split("==")[0].lower() for p in pins})  # one pin per package
    post = ROOT / "binder" / "postBuild"
    assert post.stat().st_mode & 0o111, "binder/postBuild must be executable (chmod +x)"
    assert "pip install --no-deps -e ." in post.read_text()
    res = subprocess.run(["bash", "-n", str(post)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


def test_nbgrader_config_uses_the_same_stubs():
    config = {}

    class _C(dict):
        def __getattr__(self, name):
            return self.setdefault(name, _C())

        def __setattr__(self, name, value):
            self[name] = value

    c = _C()
    exec((ROOT / "labs" / "nbgrader_config.py").read_text(), {"get_config": lambda: c}, config)
    assert c["ClearSolutions"]["code_stub"] == {"python": classroom.CODE_STUB}
    assert c["ClearSolutions"]["text_stub"] == classroom.TEXT_STUB
