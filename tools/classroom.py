"""Classroom use: instructor markers, student versions, printable handouts, answer keys.

    python -m tools.classroom student OUTDIR [--no-handouts] [--jobs N]
    python -m tools.classroom key 03 [--recording PATH] [--segment NAME=T0:T1 ...]
    python -m tools.classroom mark notebooks/07_complementary_filter.ipynb [...]
    python -m tools.classroom check
    python -m tools.classroom lengths [--check]

(``python course.py student OUTDIR`` and ``python course.py key 03`` run the first two in the
course's environment.)

**The instructor notebooks** in ``notebooks/`` are the tested source of truth. Each exercise
in them follows one pattern, and ``mark`` labels its cells (idempotent; it changes no code,
only adds comment lines, tags and metadata):

============================  =====================  ==========================================
cell                          tag                    nbgrader metadata
============================  =====================  ==========================================
the student's cell with ...   ``exercise``           none (the student edits it freely)
the self-check                ``self-check``         read-only (locked)
"*Worked solution.*" text     ``worked-solution``    manually graded answer, 0 points
the solution code             ``solution``           autograded answer; the solution between
                                                     ``### BEGIN SOLUTION`` / ``### END SOLUTION``,
                                                     the check after it outside the region
============================  =====================  ==========================================

The tags decide which cell is which (:func:`exercises`), so a self-check may call any check, for
one answer or several (lesson 07 checks tau by running the filter and the roll RMS it gives).
``mark`` finds the cells of a notebook not tagged yet by the lesson pattern (a "*Worked solution.*"
text, before it the nearest cell with an ``imu_lab.check(`` line, before that the cell with ``...``)
and ``check`` names every exercise cell that lacks its tag.

A cell tagged ``answer-key`` (none in the lessons) is instructor-only and never reaches
students; ``### BEGIN HIDDEN TESTS`` / ``### END HIDDEN TESTS`` regions are removed too, and
so is the notebooks' test marker line ``# NBVAL_CHECK_OUTPUT``.

**A student version** (``student``) keeps everything else: the exercise cell with its ``...``
and the self-checks. Each solution region becomes :data:`CODE_STUB`, so the cell keeps its
check, which says "not done yet" until the student writes an answer; a cell left with
nothing but the stub, right before another such cell, is dropped. The worked-solution text
and answer keys are removed, every output is stripped, and nothing is written into
``notebooks/`` or ``data/``. The output folder::

    OUTDIR/README.md                      what is here, for the students
    OUTDIR/notebooks/NN_name.ipynb        student versions, no outputs
    OUTDIR/labs/NN_name.md                the lab sheets (procedure and questions, no answers)
    OUTDIR/handouts/NN_name.html          each lesson, executed, figures included, for printing
    OUTDIR/handouts/NN_name-lab.html      each lab sheet, for printing

The handouts are the *student* notebooks executed: they show every figure and number of the
lesson, and by construction no solution (their exercise checks print "not done yet"). The
notebooks run in parallel, one worker process and kernel each, in ``OUTDIR/notebooks``; a slider's figure is
printed at its starting values (the interactive widget is replaced by its picture), so the
HTML files need no network and no Jupyter.
"""

from __future__ import annotations

import argparse
import copy
import html
import multiprocessing
import os
import re
import shutil
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import nbformat

from imu_lab.recordings import phyphox
from imu_lab.validate import IMULabError

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "notebooks"
LABS = ROOT / "labs"
PROTECTED = (ROOT / "notebooks", ROOT / "data")

NBVAL = "# NBVAL_CHECK_OUTPUT"
BEGIN, END = "### BEGIN SOLUTION", "### END SOLUTION"
BEGIN_HIDDEN, END_HIDDEN = "### BEGIN HIDDEN TESTS", "### END HIDDEN TESTS"
WORKED = "*Worked solution.*"
CHECK_CALL = re.compile(r"^imu_lab\.check(_function)?\(")

TAG_EXERCISE, TAG_CHECK, TAG_WORKED, TAG_SOLUTION = "exercise", "self-check", "worked-solution", "solution"
TAG_KEY, TAG_YOUR_TURN = "answer-key", "your-turn"

#: What replaces a solution region in a student version (and, through labs/nbgrader_config.py, in nbgrader's).
CODE_STUB = ("# Your turn: write your solution here, or in the exercise cell above (replace its ...),\n"
             "# then run the self-check.")
TEXT_STUB = "*Your turn: write your answer here.*"

MARKER = ".imu-lab-student"  # in an output folder: written by this tool, safe to overwrite


class ClassroomError(Exception):
    """Something an instructor can fix; the message says what."""


# --------------------------------------------------------------------------------------
# Cells
# --------------------------------------------------------------------------------------
def _tags(cell) -> list[str]:
    return list(cell.get("metadata", {}).get("tags", []))


def _add_tag(cell, tag: str) -> None:
    tags = _tags(cell)
    if tag not in tags:
        cell.metadata["tags"] = [*tags, tag]


def _nbgrader(grade_id: str, *, solution=False, grade=False, locked=False, points=None) -> dict:
    meta = {"grade": grade, "grade_id": grade_id, "locked": locked, "schema_version": 3, "solution": solution,
            "task": False}
    if points is not None:
        meta["points"] = points
    return meta


def _lesson(path: Path) -> str:
    head = Path(path).stem.split("_", 1)[0]
    return head if head.isdigit() else Path(path).stem


def exercises(nb) -> list[dict]:
    """The exercises of a marked notebook, found by their cells' tags (the table above).

    Each entry has ``worked`` (the worked-solution markdown), ``check`` (the self-check cell
    before it), ``exercise`` (the student's cell before that, or None) and ``solutions`` (the
    solution code cells right after the worked solution). What the check cell holds does not
    matter: any code that prints a verdict (``imu_lab.check``, a lesson's own ``check_...``),
    for one answer or several. A notebook not marked yet has none: see :func:`mark`.
    """
    return _find(nb, lambda cell: TAG_CHECK in _tags(cell), lambda w: f"cell {w}: a worked solution with no "
                 "self-check cell (tagged 'self-check') before it")


def _find(nb, is_check, no_check, by_text: bool = False) -> list[dict]:
    cells, found, after = nb.cells, [], 0
    for w, cell in enumerate(cells):
        worked = cell.cell_type == "markdown" and (
            TAG_WORKED in _tags(cell) or (by_text and cell.source.lstrip().startswith(WORKED)))
        if not worked:
            continue
        check = next((i for i in range(w - 1, after - 1, -1) if cells[i].cell_type == "code" and is_check(cells[i])),
                     None)
        if check is None:
            raise ClassroomError(no_check(w))
        before = [i for i in range(after, check) if cells[i].cell_type == "code"]
        tagged = [i for i in before if TAG_EXERCISE in _tags(cells[i])]
        exercise = tagged[-1] if tagged else (before[-1] if by_text and before and "..." in cells[before[-1]].source
                                              else None)
        solutions = []
        for i in range(w + 1, len(cells)):
            if cells[i].cell_type != "code" or not (by_text or TAG_SOLUTION in _tags(cells[i])):
                break
            solutions.append(i)
        if not solutions:
            raise ClassroomError(f"cell {w}: a worked solution with no solution code cell"
                                 + ("" if by_text else " (tagged 'solution')") + " after it")
        found.append({"worked": w, "check": check, "exercise": exercise, "solutions": solutions})
        after = solutions[-1] + 1
    return found


def _by_pattern(nb) -> list[dict]:
    """The exercises as :func:`mark` finds them in a notebook not (or not wholly) tagged: by their tags, or by the
    lesson pattern: a "*Worked solution.*" text, the self-check before it (a cell with an ``imu_lab.check(`` line),
    the cell with ``...`` before that, the code cells after it."""
    return _find(nb, lambda c: TAG_CHECK in _tags(c) or any(CHECK_CALL.match(ln) for ln in c.source.splitlines()),
                 lambda w: f"cell {w}: a worked solution with no self-check (imu_lab.check...) before it",
                 by_text=True)


def tag_problems(nb) -> list[str]:
    """Exercise cells that lack their tag (``check`` reports them; ``mark`` adds them)."""
    try:
        wanted = _by_pattern(nb)
    except ClassroomError as err:
        return [str(err)]
    try:
        tagged, refused = {ex["worked"]: ex for ex in exercises(nb)}, []
    except ClassroomError as err:
        tagged, refused = {}, [str(err)]
    problems = []
    for ex in wanted:
        have = tagged.get(ex["worked"], {})
        for role, tag in (("exercise", TAG_EXERCISE), ("check", TAG_CHECK), ("worked", TAG_WORKED)):
            i = ex[role]
            if i is not None and tag not in _tags(nb.cells[i]):
                problems.append(f"cell {i} ({role}) lacks the tag {tag!r}")
            elif i is not None and have and have.get(role) != i:
                problems.append(f"cell {i} ({role}) is tagged but not where the exercise's cells are")
        problems += [f"cell {i} (solution) lacks the tag {TAG_SOLUTION!r}" for i in ex["solutions"]
                     if TAG_SOLUTION not in _tags(nb.cells[i])]
    return problems or refused


def _wrap_solution(source: str, check: str = "") -> str:
    """Put the solution lines of a solution cell between the markers; the checks at its end stay outside.

    The checks start at the last line that is the self-check cell's (``check``) first line, or failing
    that at the first ``imu_lab.check(`` line.
    """
    lines = source.split("\n")
    if any(ln.strip() == BEGIN for ln in lines):
        return source
    start = 1 if lines and lines[0].strip() == NBVAL else 0
    first = next((ln.rstrip() for ln in check.split("\n") if ln.strip()), None)
    end = next((i for i in range(len(lines) - 1, start, -1) if first is not None and lines[i].rstrip() == first),
               None)
    if end is None:
        end = next((i for i in range(start, len(lines)) if CHECK_CALL.match(lines[i])), len(lines))
    while end > start and not lines[end - 1].strip():
        end -= 1
    if end == start:
        return source
    return "\n".join(lines[:start] + [BEGIN] + lines[start:end] + [END] + lines[end:])


def mark(nb, lesson: str):
    """A copy of ``nb`` with every exercise's cells tagged, the solutions between markers, nbgrader metadata set."""
    nb = copy.deepcopy(nb)
    found = _by_pattern(nb)
    for k, ex in enumerate(found):
        base = f"l{lesson}" + (f"-e{k + 1}" if len(found) > 1 else "")
        if ex["exercise"] is not None:
            _add_tag(nb.cells[ex["exercise"]], TAG_EXERCISE)
        check = nb.cells[ex["check"]]
        _add_tag(check, TAG_CHECK)
        check.metadata["nbgrader"] = _nbgrader(f"{base}-check", locked=True)
        worked = nb.cells[ex["worked"]]
        _add_tag(worked, TAG_WORKED)
        worked.metadata["nbgrader"] = _nbgrader(f"{base}-worked-solution", solution=True, grade=True, points=0)
        for j, i in enumerate(ex["solutions"]):
            cell = nb.cells[i]
            _add_tag(cell, TAG_SOLUTION)
            cell.source = _wrap_solution(cell.source, check.source)
            suffix = "" if len(ex["solutions"]) == 1 else f"-{j + 1}"
            cell.metadata["nbgrader"] = _nbgrader(f"{base}-solution{suffix}", solution=True)
    return nb


def is_marked(nb, lesson: str) -> bool:
    """True when :func:`mark` would change nothing."""
    return nbformat.writes(mark(nb, lesson)) == nbformat.writes(nb)


# --------------------------------------------------------------------------------------
# nbgrader's cell metadata (schema version 3), checked without nbgrader installed
# --------------------------------------------------------------------------------------
_NBGRADER_KEYS = {"schema_version", "grade", "locked", "solution", "task", "grade_id", "points", "checksum",
                  "cell_type"}


def nbgrader_problems(nb) -> list[str]:
    """What nbgrader's metadata validator would refuse (required keys, types, ids, markdown rules)."""
    problems, ids = [], set()
    for i, cell in enumerate(nb.cells):
        meta = cell.get("metadata", {}).get("nbgrader")
        if meta is None:
            continue
        extra = set(meta) - _NBGRADER_KEYS
        missing = {"schema_version", "grade", "locked", "solution"} - set(meta)
        if extra or missing:
            problems.append(f"cell {i}: keys {sorted(extra)} not allowed, {sorted(missing)} missing")
            continue
        if meta["schema_version"] != 3 or not all(isinstance(meta[k], bool) for k in ("grade", "locked", "solution")):
            problems.append(f"cell {i}: schema_version must be 3 and grade/locked/solution booleans")
        if meta["grade"] or meta["solution"] or meta["locked"]:
            gid = meta.get("grade_id", "")
            if not re.fullmatch(r"[A-Za-z0-9_\-]+", gid):
                problems.append(f"cell {i}: grade_id {gid!r} must be letters, digits, _ and -")
            if gid in ids:
                problems.append(f"cell {i}: duplicate grade_id {gid!r}")
            ids.add(gid)
        if meta["grade"] and not isinstance(meta.get("points"), (int, float)):
            problems.append(f"cell {i}: a grade cell needs points")
        if cell.cell_type == "markdown" and not meta.get("task", False) and meta["grade"] != meta["solution"]:
            problems.append(f"cell {i}: a markdown cell must be both grade and solution, or neither")
        lines = [ln.strip() for ln in cell.source.split("\n")]
        if lines.count(BEGIN) != lines.count(END):
            problems.append(f"cell {i}: unbalanced solution markers")
        if BEGIN in lines and not meta["solution"]:
            problems.append(f"cell {i}: a solution region in a cell not marked as a solution")
    return problems


# --------------------------------------------------------------------------------------
# Student versions
# --------------------------------------------------------------------------------------
def _replace_regions(source: str, begin: str, end: str, stub: str | None) -> tuple[str, bool]:
    out, inside, found = [], False, False
    for line in source.split("\n"):
        s = line.strip()
        if s == begin:
            if inside:
                raise ClassroomError(f"nested {begin!r}")
            inside = found = True
            if stub is not None:
                indent = line[: len(line) - len(line.lstrip())]
                out += [indent + ln for ln in stub.split("\n")]
                if indent and stub.lstrip().startswith("#"):
                    out.append(indent + "...")  # an indented block needs a statement: the student's ...
        elif s == end:
            if not inside:
                raise ClassroomError(f"{end!r} without {begin!r}")
            inside = False
        elif not inside:
            out.append(line)
    if inside:
        raise ClassroomError(f"{begin!r} without {end!r}")
    return "\n".join(out), found


def _stub_only(source: str) -> bool:
    rest = [ln for ln in source.split("\n") if ln.strip() and ln.strip() != NBVAL and not ln.lstrip().startswith("#")]
    return not rest


def student_version(nb, lesson: str = "") -> tuple[nbformat.NotebookNode, list[str]]:
    """The student version of an instructor notebook, and notes on what was done.

    An instructor notebook not yet marked (see :func:`mark`) is marked in memory first.
    """
    notes = []
    if not any(TAG_WORKED in _tags(c) for c in nb.cells) and _by_pattern(nb):
        nb = mark(nb, lesson)
        notes.append("not marked yet: marked in memory (run: python -m tools.classroom mark <notebook>)")
    else:
        nb = copy.deepcopy(nb)
    cells = []
    for cell in nb.cells:
        tags = _tags(cell)
        meta = cell.metadata.get("nbgrader", {})
        if TAG_WORKED in tags or TAG_KEY in tags:
            continue
        if cell.cell_type == "markdown" and meta.get("solution"):
            continue  # any other written solution: students write their own
        stub = CODE_STUB if cell.cell_type == "code" else TEXT_STUB
        cell.source, replaced = _replace_regions(cell.source, BEGIN, END, stub)
        cell.source, _ = _replace_regions(cell.source, BEGIN_HIDDEN, END_HIDDEN, None)
        if cell.cell_type == "code" and meta.get("solution") and not replaced:
            cell.source = stub
        if cell.cell_type == "code":  # the notebooks' test marker means nothing in a student's copy
            cell.source = "\n".join(ln for ln in cell.source.split("\n") if ln.strip() != NBVAL)
        if TAG_SOLUTION in tags:
            cell.metadata["tags"] = [t if t != TAG_SOLUTION else TAG_YOUR_TURN for t in tags]
        for key in ("nbgrader", "execution", "collapsed", "scrolled"):
            cell.metadata.pop(key, None)
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
        cells.append(cell)
    # a cell left with only the stub, followed by another "your turn" cell, says nothing the next one does not
    keep = [not (TAG_YOUR_TURN in _tags(c) and _stub_only(c.source) and i + 1 < len(cells)
                 and TAG_YOUR_TURN in _tags(cells[i + 1])) for i, c in enumerate(cells)]
    nb.cells = [c for c, k in zip(cells, keep, strict=True) if k]
    nb.metadata.pop("widgets", None)
    nb.metadata["imu_lab"] = {"version": "student"}
    return nb, notes


#: A core lesson fits a 60-minute lab: at most this much prose (markdown characters) and this many code
#: cells in its student version, not counting the cell that installs the course in Colab.
PROSE_LIMIT, CODE_CELLS_LIMIT = 8000, 12


def is_core(path: Path) -> bool:
    """A core lesson is ``NN_name.ipynb``; a going-further notebook is ``NNb_name.ipynb`` (no length limit)."""
    return bool(re.match(r"^\d\d_", Path(path).name))


def _is_colab_cell(cell) -> bool:
    return cell.cell_type == "code" and "google.colab" in cell.source


def lengths(paths=None) -> list[dict]:
    """Each student notebook's length: markdown characters, code cells (the Colab cell aside), exercises."""
    rows = []
    for path in sorted(paths or NOTEBOOKS.glob("*.ipynb")):
        nb, _ = student_version(nbformat.read(path, as_version=4), _lesson(path))
        code = [c for c in nb.cells if c.cell_type == "code" and not _is_colab_cell(c)]
        rows.append({"notebook": Path(path).stem, "core": is_core(path),
                     "prose": sum(len(c.source) for c in nb.cells if c.cell_type == "markdown"),
                     "code_cells": len(code), "exercises": sum(TAG_EXERCISE in _tags(c) for c in nb.cells)})
    return rows


def lengths_table(rows: list[dict]) -> str:
    """The lengths as a Markdown table, each core lesson's row marked where it exceeds a limit."""
    out = ["| notebook | kind | prose (characters) | code cells | exercises | fits a lab |",
           "|---|---|---:|---:|---:|---|"]
    for r in rows:
        over = r["core"] and (r["prose"] > PROSE_LIMIT or r["code_cells"] > CODE_CELLS_LIMIT)
        kind = "core lesson" if r["core"] else "going further"
        fits = "n/a" if not r["core"] else ("**no**" if over else "yes")
        out.append(f"| {r['notebook']} | {kind} | {r['prose']:,} | {r['code_cells']} | {r['exercises']} | {fits} |")
    return "\n".join(out)


def _check_outdir(outdir: Path) -> Path:
    out = outdir.expanduser().resolve()
    on_the_way = next((p for p in (out, *out.parents) if p.exists()), out)
    if not on_the_way.is_dir():
        raise ClassroomError(f"{outdir}: {on_the_way} is a file, not a folder; give the folder the student version "
                             "goes into (it is made if it does not exist), for example build/student")
    for p in PROTECTED:
        if out == p or p in out.parents:
            raise ClassroomError(f"{outdir} is inside {p.relative_to(ROOT)}/: choose a folder outside the course's "
                                 "notebooks and data (for example build/student)")
    if out == ROOT or out in ROOT.parents:
        raise ClassroomError(f"{outdir} would put the student notebooks over the course's own: choose a new folder "
                             "(for example build/student)")
    if out.exists() and any(out.iterdir()) and not (out / MARKER).exists():
        raise ClassroomError(f"{outdir} exists and holds files this tool did not write; choose an empty or new folder")
    return out


def _target(out: Path, rel: str) -> Path:
    """``out / rel``, where the tool may write: no link on the way below ``out``, nothing outside it.

    A link in the output folder (``OUTDIR/notebooks -> notebooks/``) would put the student
    versions over the files it points to, the instructor notebooks among them.
    """
    path = out
    for part in Path(rel).parts:
        path = path / part
        if path.is_symlink():
            raise ClassroomError(f"{path} is a link (to {os.readlink(path)}); the student version is never written "
                                 "through a link: remove the link, or choose a new folder")
        if path.exists() and path != out / rel and not path.is_dir():
            raise ClassroomError(f"{path} is a file where the student version needs a folder: remove it, or choose "
                                 "a new folder")
    if path.is_file() and path.stat().st_nlink > 1:
        raise ClassroomError(f"{path} is a hard link (another name for a file elsewhere); writing it would change "
                             "that file too: remove it, or choose a new folder")
    real = path.resolve()
    if out not in real.parents or any(real == p or p in real.parents for p in PROTECTED):
        raise ClassroomError(f"{path} leads to {real}, outside {out}: choose a new folder")
    return path


def _title(nb, fallback: str) -> str:
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            for line in cell.source.splitlines():
                if line.startswith("# "):
                    return line[2:].strip()
    return fallback


# --------------------------------------------------------------------------------------
# Handouts
# --------------------------------------------------------------------------------------
def execute(nb, cwd: Path, timeout: int = 300) -> tuple[nbformat.NotebookNode, float, str]:
    """Run a notebook in a fresh kernel (working folder ``cwd``): ``(executed copy, seconds, error or "")``."""
    from nbclient.exceptions import CellExecutionError

    from imu_lab.notebook_client import notebook_client

    nb = copy.deepcopy(nb)
    client = notebook_client(nb, timeout=timeout, cwd=cwd)
    t0 = time.perf_counter()
    try:
        client.execute(stderr=subprocess.DEVNULL)  # the kernel's own log lines are noise here
        err = ""
    except CellExecutionError as e:
        err = str(e)
    return nb, time.perf_counter() - t0, err


def _execute_file(path: str, timeout: int) -> tuple[str, float, str]:
    """:func:`execute` on a notebook file, in its own folder; for a worker process (returns the notebook as JSON)."""
    nb, seconds, err = execute(nbformat.read(path, as_version=4), Path(path).parent, timeout)
    return nbformat.writes(nb), seconds, err


def execute_all(paths: list[Path], jobs: int | None = None, timeout: int = 300) -> dict[str, tuple]:
    """Run notebooks in parallel, one worker process and one kernel each: ``{stem: (executed, seconds, error)}``.

    Separate processes, not threads: each runs nbclient the ordinary way, with its own
    event loop and ZeroMQ context.
    """
    jobs = jobs or max(2, min(len(paths), os.cpu_count() or 2, 4))
    with ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {p.stem: pool.submit(_execute_file, str(p), timeout) for p in paths}
        out = {}
        for name, fut in futures.items():
            text, seconds, err = fut.result()
            out[name] = (nbformat.reads(text, as_version=4), seconds, err)
    return out


def static_widgets(nb) -> nbformat.NotebookNode:
    """Each interactive widget's output replaced by what it showed (its figure), and a line naming its sliders."""
    nb = copy.deepcopy(nb)
    state = nb.metadata.get("widgets", {}).get("application/vnd.jupyter.widget-state+json", {}).get("state", {})

    def walk(mid: str, outs: list, sliders: list) -> None:
        model = state.get(mid.removeprefix("IPY_MODEL_"))
        if model is None:
            return
        st = model.get("state", {})
        if model.get("model_name") == "OutputModel":
            outs += st.get("outputs", [])
        elif "value" in st and "description" in st and isinstance(st["value"], (int, float, bool)):
            sliders.append(f"{st['description']} = {st['value']:g}")
        for child in st.get("children", []):
            walk(child, outs, sliders)

    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        new = []
        for o in cell.get("outputs", []):
            view = o.get("data", {}).get("application/vnd.jupyter.widget-view+json")
            if view is None:
                new.append(o)
                continue
            outs, sliders = [], []
            walk(view["model_id"], outs, sliders)
            if sliders:
                new.append(nbformat.v4.new_output("stream", name="stdout", text="Sliders at their starting values "
                                                  "(move them in the notebook): " + "; ".join(sliders) + "\n"))
            new += [nbformat.from_dict(x) for x in outs]
        cell.outputs = new
    nb.metadata.pop("widgets", None)
    return nb


# Formulas are typeset when the handout is built: each $...$ / $$...$$ becomes MathML, which
# browsers lay out natively (Chromium, Firefox, Safari: MathML Core), so a page needs no
# MathJax, no CDN and no network. A formula latex2mathml cannot convert faithfully stays
# visible as TeX in a <code class="tex-fallback"> and is named in the build log.
FALLBACK_CLASS = "tex-fallback"
_MATH_CSS = (
    'math{font-family:"STIX Two Math","Latin Modern Math","Cambria Math","DejaVu Math TeX Gyre",math}'
    ' math[display="block"]{margin:.6em 0} code.tex-fallback{color:#a00}'
    " .tex-overline{border-top:.06em solid;padding-top:.1em}"
    " .tex-underline{border-bottom:.06em solid;padding-bottom:.1em}"
)
_TEX_ALIASES = (  # what the course's LaTeX (and MathJax) knows but latex2mathml spells otherwise
    (re.compile(r"\\arg(?![A-Za-z])"), r"\\operatorname{arg}"),
    (re.compile(r"\\(begin|end)\{aligned\}"), r"\\\1{align*}"),
    (re.compile(r"\\(?:begin|end)\{equation\*?\}"), ""),
)
_OPERATORNAME = re.compile(r"\\operatorname\s*\{([^{}]*)\}")
_TEX_ENV = re.compile(r"\\begin\{([^}]*)\}")
_UNKNOWN_COMMAND = re.compile(r"\\[A-Za-z]+")  # latex2mathml writes a command it does not know as text
_VARIANTS = {"bold": "BOLD", "italic": "ITALIC", "bold-italic": "BOLD ITALIC", "sans-serif": "SANS-SERIF",
             "bold-sans-serif": "SANS-SERIF BOLD", "sans-serif-italic": "SANS-SERIF ITALIC", "monospace": "MONOSPACE",
             "script": "SCRIPT", "fraktur": "FRAKTUR", "double-struck": "DOUBLE-STRUCK"}
_MATHML = "{http://www.w3.org/1998/Math/MathML}"
_ROW = {"math", "mrow", "mstyle", "mtd", "msqrt", "mpadded", "mphantom", "menclose"}  # children laid out in a row
_ORD = {"mi", "mn", "mtext", "mrow", "mstyle", "msub", "msup", "msubsup", "mover", "munder", "munderover", "mfrac",
        "msqrt", "mroot", "mtable"}
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9]+")  # an operator name: sin, arctan, atan2 (one letter is a variable)
_ORD_SIGNS = ("|", "\u2016", "/")  # ordinary symbols in TeX, spaced as operators by MathML unless told
_CLOSING = (")", "]", "}", "|", "\u2016", "\u27e9", "\u232a")


def _variant_letters(style: str, text: str) -> str | None:
    """``text`` in Unicode's mathematical letters (Chromium draws no mathvariant but "normal"), or None."""
    import unicodedata

    try:
        return "".join(unicodedata.lookup(f"MATHEMATICAL {_VARIANTS[style]} {'CAPITAL' if c.isupper() else 'SMALL'} "
                                          f"{c.upper()}") for c in text)
    except KeyError:  # not ASCII letters, or one Unicode keeps elsewhere (script B, ...): left to the browser
        return None


def _polish(root, names: list[str]) -> None:
    """What latex2mathml leaves for a browser to get wrong, put right in the MathML tree ``root``."""
    import xml.etree.ElementTree as ET

    for el in root.iter():
        tag, text = el.tag.removeprefix(_MATHML), el.text or ""
        bad = _UNKNOWN_COMMAND.search(text)
        if bad:
            raise ValueError(f"unknown command {bad.group(0)}")
        if tag == "mo" and text.startswith("imulabop"):  # \operatorname{...}: an upright name, like \sin
            el.tag, el.text = _MATHML + "mi", names[int("".join(str(ord(c) - ord("a")) for c in text[8:]))]
            el.attrib.clear()
        elif tag == "mi" and el.get("mathvariant") in _VARIANTS:  # \mathsf T, \mathbf v
            letters = _variant_letters(el.get("mathvariant"), text)
            if letters:
                el.text = letters
                del el.attrib["mathvariant"]
        elif tag == "mo" and text in _ORD_SIGNS and "form" not in el.attrib:  # |a|, a/b: no space, as in TeX
            el.set("lspace", "0")
            el.set("rspace", "0")
    for el in list(root.iter()):  # \overline, \underline: Chromium stretches no bar, so a CSS border draws it
        side = {_MATHML + "mover": "over", _MATHML + "munder": "under"}.get(el.tag)
        if side and len(el) == 2 and el[1].tag == _MATHML + "mo" and el[1].text == "\u2015":
            el.remove(el[1])
            el.tag, el.attrib = _MATHML + "mrow", {"class": f"tex-{side}line"}
    for parent in root.iter():
        if parent.tag.removeprefix(_MATHML) not in _ROW:
            continue
        kids, row = list(parent), []
        for i, kid in enumerate(kids):
            tag = kid.tag.removeprefix(_MATHML)
            prev = next((k for k in reversed(row) if k.tag != _MATHML + "mspace"), None)
            # a sign after an opening bracket, a relation or a comma is unary: -a_x, = -A^{-1}u (no space after it)
            if tag == "mo" and kid.text in ("\u2212", "+", "\u00b1", "\u2213") and prev is not None \
                    and prev.tag == _MATHML + "mo" and prev.text not in _CLOSING and "form" not in kid.attrib:
                kid.set("form", "prefix")
            # TeX puts a thin space between an operator name and a letter, number or group beside it (sin θ,
            # g cos ϕ), none beside a bracket, sign or space (sin(x), -sin θ); latex2mathml writes none
            name = tag == "mi" and _NAME.fullmatch(kid.text or "")
            if name and row and row[-1].tag.removeprefix(_MATHML) in _ORD:
                row.append(ET.Element(_MATHML + "mspace", width="0.1667em"))
            row.append(kid)
            if name and i + 1 < len(kids) and kids[i + 1].tag.removeprefix(_MATHML) not in ("mo", "mspace"):
                row.append(ET.Element(_MATHML + "mspace", width="0.1667em"))
        parent[:] = row


def tex_to_mathml(tex: str, display: bool = False) -> tuple[str | None, str]:
    """One formula (TeX without its ``$`` signs) as MathML: ``(mathml, "")``, or ``(None, why)`` if it can't be."""
    import xml.etree.ElementTree as ET

    from latex2mathml import commands, converter

    for pattern, repl in _TEX_ALIASES:
        tex = pattern.sub(repl, tex)
    known_envs = {name.lstrip("\\") for name in getattr(commands, "MATRICES", ())}
    unknown = sorted({env for env in _TEX_ENV.findall(tex) if env not in known_envs})
    if unknown:
        return None, f"environment {', '.join(unknown)} not supported"
    names = []

    def placeholder(m):  # latex2mathml takes letters only in \operatorname{...} (not atan2): a stand-in
        names.append(m.group(1).strip())
        return r"\operatorname{imulabop" + "".join(chr(ord("a") + int(d)) for d in str(len(names) - 1)) + "}"

    tex = _OPERATORNAME.sub(placeholder, tex)
    try:
        root = ET.fromstring(converter.convert(tex, display="block" if display else "inline"))
        _polish(root, names)
    except Exception as exc:  # noqa: BLE001 - a formula the converter gets wrong falls back, never stops the build
        return None, f"{type(exc).__name__}: {exc}".rstrip(": ")
    ET.register_namespace("", _MATHML[1:-1])
    return ET.tostring(root, encoding="unicode"), ""


def _log_stderr(message: str) -> None:
    print(message, file=sys.stderr)


def formula_html(tex: str, display: bool, where: str = "", log=_log_stderr) -> str:
    """A formula for a page: MathML, or (with a line in the log naming it) its TeX kept visible in a ``<code>``."""
    mathml, why = tex_to_mathml(tex, display)
    if mathml is not None:
        return mathml
    source = f"$${tex}$$" if display else f"${tex}$"
    log(f"  {where + ': ' if where else ''}formula kept as TeX, not typeset ({why}): {source}")
    return f'<code class="{FALLBACK_CLASS}">{html.escape(source)}</code>'


_OFFLINE_TEMPLATE = """{%- extends 'index.html.j2' -%}
{%- block html_head_js_requirejs -%}{%- endblock html_head_js_requirejs -%}
{%- block html_head_js_mathjax -%}
<style type="text/css">""" + _MATH_CSS + """</style>
{%- endblock html_head_js_mathjax -%}
{%- block html_head_js_mermaidjs -%}{%- endblock html_head_js_mermaidjs -%}
{% block data_latex scoped %}
<div class="jp-RenderedLatex jp-OutputArea-output {{ extra_class }}" data-mime-type="text/latex">
{{ output.data['text/latex'] | latex_output }}
</div>
{%- endblock data_latex %}
"""
_LATEX_OUTPUT = re.compile(  # one formula: $$...$$, \[...\], $...$ or \(...\)
    r"\s*(?:\$\$(?P<d1>[^$]+)\$\$|\\\[(?P<d2>.+?)\\\]|\$(?P<i1>[^$]+)\$|\\\((?P<i2>.+?)\\\))\s*", re.S)


def _exporter(title: str, log):
    """nbconvert's HTML exporter (lab template) with no CDN script, its markdown's formulas typeset as MathML."""
    from jinja2 import DictLoader, pass_context
    from nbconvert import HTMLExporter
    from nbconvert.filters.markdown_mistune import IPythonRenderer, MarkdownWithMath

    class Renderer(IPythonRenderer):
        def block_math(self, body: str) -> str:
            return formula_html(body, True, title, log)

        def inline_math(self, body: str) -> str:
            return formula_html(body, False, title, log)

        def latex_environment(self, name: str, body: str) -> str:
            return formula_html(f"\\begin{{{name}}}{body}\\end{{{name}}}", True, title, log)

    class Exporter(HTMLExporter):
        @pass_context
        def markdown2html(self, context, source):  # HTMLExporter.markdown2html with the renderer above
            cell = context.get("cell", {})
            renderer = Renderer(
                escape=False,
                attachments=cell.get("attachments", {}),
                embed_images=self.embed_images,
                path=context.get("resources", {}).get("metadata", {}).get("path", ""),
                anchor_link_text=self.anchor_link_text,
                exclude_anchor_links=self.exclude_anchor_links,
                **self.lexer_options,
            )
            return MarkdownWithMath(renderer=renderer).render(source)

        def default_filters(self):
            yield from super().default_filters()
            yield ("latex_output", latex_output)

    def latex_output(text: str) -> str:  # a text/latex output (IPython's Math, sympy): typeset if it is a formula
        m = _LATEX_OUTPUT.fullmatch(text)
        if not m:
            return html.escape(text)
        display = m.group("d1") is not None or m.group("d2") is not None
        return formula_html(next(g for g in m.groups() if g is not None), display, title, log)

    return Exporter(exclude_input_prompt=True, exclude_output_prompt=True,
                    extra_loaders=[DictLoader({"imu_lab_offline.html.j2": _OFFLINE_TEMPLATE})],
                    template_file="imu_lab_offline.html.j2", mathjax_url="")


def to_html(nb, title: str, log=_log_stderr) -> str:
    """A notebook as a page to print (nbconvert's lab template): formulas typeset as MathML, no script from the web."""
    body, _ = _exporter(title, log).from_notebook_node(nb, resources={"metadata": {"name": title}})
    return body


_PAGE = """<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{title}</title>
<style>body{{font-family:sans-serif;max-width:46em;margin:2em auto;line-height:1.45}}
code,pre{{background:#f4f4f4}} pre{{padding:.5em;overflow-x:auto}}
table{{border-collapse:collapse}} td,th{{border:1px solid #bbb;padding:.3em .5em}} td:last-child{{min-width:14em}}
@media print{{pre{{white-space:pre-wrap}}}}
{math_css}</style>
</head><body>
{body}
</body></html>
"""
# a formula as MathJax and nbconvert find it: $$...$$, or $...$ (which may span a line break, not a blank line)
_MATH = re.compile(r"\$\$.+?\$\$|\$(?:[^$\n]|\n(?![ \t]*\n))+?\$", re.S)


def markdown_to_html(text: str, title: str, log=_log_stderr) -> str:
    """A lab sheet as a page to print: Markdown with tables; formulas typeset as MathML (no network needed)."""
    import mistune  # comes with nbconvert

    maths = []

    def keep(m):
        maths.append(m.group(0))
        return f"MATH{len(maths) - 1}MATH"

    def typeset(m):
        tex = maths[int(m.group(1))]
        display = tex.startswith("$$")
        return formula_html(tex[2:-2] if display else tex[1:-1], display, title, log)

    body = mistune.create_markdown(plugins=["table"])(_MATH.sub(keep, text))
    body = re.sub(r"MATH(\d+)MATH", typeset, body)
    return _PAGE.format(title=html.escape(title), body=body, math_css=_MATH_CSS)


def text_of_html(page: str) -> str:
    """The visible text of an HTML page (tags removed, entities decoded): what a reader sees."""
    page = re.sub(r"<(script|style)\b.*?</\1>", " ", page, flags=re.S | re.I)
    return html.unescape(re.sub(r"<[^>]+>", "", page))


# --------------------------------------------------------------------------------------
# The command
# --------------------------------------------------------------------------------------
_README = """# imu-lab: student version

Written by `python course.py student` from the course's instructor notebooks.

* `notebooks/`: the lessons. Each exercise has a cell with `...` for you to replace and a
  self-check that says *correct*, *not yet* (with a hint) or *not done yet*. The worked
  solutions are not in this version: where one was, a cell says it is your turn.
* `labs/`: the lab sheets: what to record (simulated session or your own sensor), which
  cells to run, what to note down, and the assessment questions.
* `handouts/`: each lesson and each lab sheet as a web page, for printing.

Open the notebooks in the course's environment (`python course.py` in the course folder
opens JupyterLab; or on the class's JupyterHub or Binder).
"""


def _live_lab() -> str:
    """The course README's "live lab with your phone" steps, which the lab sheets point to."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    head = "### The live lab with your phone"
    if head not in readme:
        return ""
    part = readme.split(head, 1)[1].split("\nThe views are in", 1)[0].split("\n#", 1)[0]
    return "\n## The live lab with your phone" + part.rstrip() + "\n"


def build_student(outdir, notebooks=None, handouts: bool = True, jobs: int | None = None, timeout: int = 300,
                  log=print) -> dict:
    """Write student versions of ``notebooks`` (default: all in notebooks/) and their handouts into ``outdir``.

    Returns ``{"outdir": Path, "notebooks": {name: info}}``, ``info`` holding ``path``, ``notes``,
    and with handouts ``html``, ``seconds``, ``error`` (empty when it ran) and ``executed``
    (the executed student notebook).
    """
    out = _check_outdir(Path(outdir))
    paths = sorted(Path(p) for p in (notebooks or NOTEBOOKS.glob("*.ipynb")))
    if not paths:
        raise ClassroomError("no notebooks to convert")
    sheets = sorted(LABS.glob("[0-9][0-9]_*.md"))
    # every file it writes, checked before the first is written
    writes = [MARKER, "README.md", "data/README.md", *(f"notebooks/{p.name}" for p in paths),
              *(f"labs/{s.name}" for s in sheets)]
    if handouts:
        writes += [f"handouts/{s.stem}-lab.html" for s in sheets] + [f"handouts/{p.stem}.html" for p in paths]
    for rel in writes:
        _target(out, rel)
    for sub in ("notebooks", "labs", "data") + (("handouts",) if handouts else ()):
        (out / sub).mkdir(parents=True, exist_ok=True)
    (out / MARKER).write_text("written by tools/classroom.py; safe to delete\n")
    (out / "README.md").write_text(_README + _live_lab())
    shutil.copy(ROOT / "data" / "README.md", out / "data" / "README.md")  # what the course recording is (lesson 00)
    result = {"outdir": out, "notebooks": {}}
    log(f"writing the student version into {out}")
    students = {}
    for path in paths:
        nb = nbformat.read(path, as_version=4)
        student, notes = student_version(nb, _lesson(path))
        dest = out / "notebooks" / path.name
        nbformat.write(student, dest)
        students[path.stem] = student
        result["notebooks"][path.stem] = {"path": dest, "notes": notes, "title": _title(nb, path.stem)}
        log(f"  {dest.relative_to(out)}" + (f"  ({path.name} {'; '.join(notes)})" if notes else ""))
    for sheet in sheets:
        shutil.copy(sheet, out / "labs" / sheet.name)
        if handouts:
            page = out / "handouts" / f"{sheet.stem}-lab.html"
            page.write_text(markdown_to_html(sheet.read_text(encoding="utf-8"), sheet.stem, log=log), encoding="utf-8")
    log(f"  labs/ ({len(sheets)} lab sheets)" + (", handouts/NN_name-lab.html" if handouts else ""))
    if not handouts:
        return result
    log(f"executing the {len(students)} student notebooks for the handouts ...")
    runs = execute_all([out / "notebooks" / f"{name}.ipynb" for name in students], jobs, timeout)
    for name, (executed, seconds, err) in runs.items():
        info = result["notebooks"][name]
        page = out / "handouts" / f"{name}.html"
        page.write_text(to_html(static_widgets(executed), info["title"], log=log), encoding="utf-8")
        info.update(html=page, seconds=seconds, error=err, executed=executed)
        log(f"  {page.relative_to(out)}  ({seconds:.1f} s)" + (f"  FAILED: {err.splitlines()[0]}" if err else ""))
    return result


def _load(spec: str | None):
    import imu_lab
    from imu_lab import load_recording
    from imu_lab.recordings import datasets

    if spec is None:
        return imu_lab.course_recording()
    if spec.startswith("broad:"):
        return datasets.load_broad(spec.split(":", 1)[1])
    path = Path(spec).expanduser()
    if path.suffix == ".npz":
        return load_recording(path)
    if path.suffix == ".mat":
        return datasets.read_broad_mat(path)
    if path.suffix == ".zip" or path.is_dir():
        return phyphox.load_phyphox(path)
    raise ClassroomError(f"{spec}: give an imu-lab .npz, a BROAD .mat, a phyphox export (.zip or folder) or broad:N; "
                         "for a CSV file, load it in a notebook and call imu_lab.lessons.assess.print_key(lesson, rec)")


def _segment(text: str) -> tuple[str, tuple[float, float]]:
    try:
        name, span = text.split("=", 1)
        t0, t1 = (float(v) for v in span.split(":", 1))
    except ValueError:
        raise ClassroomError(f"--segment {text!r}: write NAME=T0:T1 with times in s, e.g. tilts=12:40") from None
    if not t0 < t1:
        raise ClassroomError(f"--segment {text!r}: the end must come after the start")
    return name, (t0, t1)


def print_keys(lessons: list[str], recording: str | None = None, segments: list[str] = ()) -> None:
    from imu_lab.lessons import assess

    rec = _load(recording)
    for text in segments:
        name, span = _segment(text)
        rec.segments[name] = span
    ids = list(assess.KEYS) if lessons == ["all"] else [assess.lesson_id(x) for x in lessons]
    for k, lid in enumerate(ids):
        print(("\n" + "=" * 78 + "\n" if k else "") + assess.format_key(lid, assess.key(lid, rec), rec))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tools.classroom", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    st = sub.add_parser("student", help="write student versions and handouts into OUTDIR")
    st.add_argument("outdir", type=Path)
    st.add_argument("--no-handouts", action="store_true", help="skip executing the notebooks and the HTML")
    st.add_argument("--jobs", type=int, default=None, help="notebooks executed at once (default: up to 4)")
    ky = sub.add_parser("key", help="print the answer key of a lesson (or 'all') computed on a recording")
    ky.add_argument("lessons", nargs="+")
    ky.add_argument("--recording", default=None,
                    help="an imu-lab .npz, a BROAD .mat, a phyphox export (.zip or folder) or broad:N "
                         "(default: the course's simulated session)")
    ky.add_argument("--segment", action="append", default=[], metavar="NAME=T0:T1",
                    help="name a segment of the recording (s), e.g. tilts=12:40; bias_stretch=T0:T1 is lesson "
                         "02's level stretch")
    mk = sub.add_parser("mark", help="add the markers, tags and nbgrader metadata to instructor notebooks")
    mk.add_argument("notebooks", nargs="+", type=Path)
    sub.add_parser("check", help="exit 1 unless every instructor notebook's exercise cells are tagged, marked and "
                   "nbgrader-valid")
    ln = sub.add_parser("lengths", help="print each student notebook's length (prose characters, code cells) as a "
                        "Markdown table")
    ln.add_argument("--check", action="store_true", help=f"exit 1 if a core lesson has more than {PROSE_LIMIT} "
                    f"characters of prose or {CODE_CELLS_LIMIT} code cells")
    args = ap.parse_args(argv)
    try:
        if args.cmd == "student":
            t0 = time.perf_counter()
            res = build_student(args.outdir, handouts=not args.no_handouts, jobs=args.jobs)
            failed = [n for n, i in res["notebooks"].items() if i.get("error")]
            print(f"done in {time.perf_counter() - t0:.0f} s: {res['outdir']}")
            if failed:
                print("these notebooks failed to run (their handouts show where): " + ", ".join(failed))
                return 1
        elif args.cmd == "lengths":
            rows = lengths()
            print(lengths_table(rows))
            over = [r["notebook"] for r in rows if r["core"] and (r["prose"] > PROSE_LIMIT
                                                                   or r["code_cells"] > CODE_CELLS_LIMIT)]
            if over:
                print(f"\nover the limit of {PROSE_LIMIT:,} characters or {CODE_CELLS_LIMIT} code cells: "
                      + ", ".join(over))
            return int(args.check and bool(over))
        elif args.cmd == "key":
            print_keys(args.lessons, args.recording, args.segment)
        elif args.cmd == "mark":
            for path in args.notebooks:
                nb = nbformat.read(path, as_version=4)
                marked = mark(nb, _lesson(path))
                if nbformat.writes(marked) != nbformat.writes(nb):
                    nbformat.write(marked, path)
                    print(f"{path}: marked; now run tools/refresh_outputs.py {path}")
                else:
                    print(f"{path}: already marked")
        else:
            bad = 0
            for path in sorted(NOTEBOOKS.glob("*.ipynb")):
                nb = nbformat.read(path, as_version=4)
                problems = tag_problems(nb)
                if not problems and not is_marked(nb, _lesson(path)):
                    problems = ["not marked"]
                if problems:
                    shown = path.relative_to(ROOT) if ROOT in path.parents else path
                    problems[-1] += f" (run: python -m tools.classroom mark {shown})"
                problems += nbgrader_problems(nb)
                bad += bool(problems)
                print(f"{path.name}: " + ("; ".join(problems) or "ok"))
            return int(bad > 0)
    except (ClassroomError, IMULabError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())

