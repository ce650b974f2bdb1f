"""Every lesson on every real recording: the six BROAD trials and phone exports of a real trial.

Each lesson notebook is run top to bottom with its one recording line switched, as a student
switches it (``rec = imu_lab.load_broad(2)`` in place of ``rec = imu_lab.course_recording()``),
on the BROAD trials kept in ``../shared/reference-data/broad/`` (copied into a fresh data folder by
the package's own downloader, which checks each file's hash against the manifest; no network) and
on exports of trial 02 written in phyphox's and in Sensor Logger's format. Each run's data folder
holds its own trial only (the phone exports' none). A run passes when:

* no cell stops with an error;
* no printed angle error (in a clause of a line, up to a ";", that speaks of an error, a worst
  case, an RMS or a difference) lies outside +/-180 deg, and no number prints as ``nan``;
* the warnings that recording must raise are in the notebook's own output (a disturbed
  magnetometer on trial 33, too little coverage on the phone exports), not only on a terminal.

Where ``../shared`` is absent (a student's clone), the trials are taken from the user's own
BROAD cache if it holds them (copied, never changed); otherwise these tests skip, saying so. The tests form their own
pytest-xdist groups, one per run (see ``conftest.py``), so the two workers share them.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import nbformat
import pytest

from imu_lab.recordings import datasets
from tools import classroom

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
SHARED = ROOT.parent / "shared" / "reference-data" / "broad"
LESSONS = sorted(p.stem for p in NOTEBOOKS.glob("[0-9][0-9]_*.ipynb"))
#: The going-further notebooks (``NNb_name``) run on fewer recordings: a slow and a fast trial and a phone.
FURTHER = sorted(p.stem for p in NOTEBOOKS.glob("[0-9][0-9][a-z]_*.ipynb"))
TRIALS = {2: "slow rotation", 6: "fast rotation", 16: "fast translation", 21: "fast combined",
          25: "tapping", 33: "attached magnet"}
PHONES = ("phyphox", "sensorlogger")
RECORDINGS = [f"broad{n:02d}" for n in TRIALS] + list(PHONES)
RUNS = [(lesson, rec) for lesson in LESSONS for rec in RECORDINGS] + [
    (lesson, rec) for lesson in FURTHER for rec in ("broad02", "broad06", "phyphox")]

#: What a recording must show in a lesson's output (a regular expression, searched case-blind).
MUST_SHOW = {
    ("broad33", "05"): r"disturb", ("broad33", "06"): r"disturb", ("broad33", "07"): r"disturb",
    ("phyphox", "05"): r"coverage", ("phyphox", "06"): r"coverage", ("phyphox", "07"): r"coverage",
    ("sensorlogger", "05"): r"coverage", ("sensorlogger", "06"): r"coverage",
    ("sensorlogger", "07"): r"coverage",
}
ERROR_WORDS = re.compile(r"error|worst|rms|differ|off by|disagree", re.IGNORECASE)
DEG = re.compile(r"(?<![\w.])([-+]?\d+(?:\.\d+)?)\s*deg\b")


def _source(name: str) -> Path | None:
    if (SHARED / name).is_file():
        return SHARED / name
    mine = datasets.broad_folder(os.environ.get("IMU_LAB_USER_DATA")) / name  # see conftest.py
    return mine if mine.is_file() else None


@pytest.fixture(scope="session")
def data_folders(tmp_path_factory):
    """For each trial a fresh imu-lab data folder holding that trial alone, fetched and hash-checked by the
    package (a lesson that looks for every trial the student has, as lesson 09 does, finds that one), and an
    empty one for the phone exports."""
    folders = {"phone": tmp_path_factory.mktemp("imu-lab-data-phone")}
    for n in TRIALS:
        name = datasets.broad_trial(n).filename
        src = _source(name)
        if src is None:
            pytest.skip(f"BROAD trial {name} is neither in {SHARED} nor in this user's BROAD cache; fetch it "
                        f"with imu_lab.load_broad({n}) (or python3 course.py fetch-broad) to run these tests")
        folders[n] = tmp_path_factory.mktemp(f"imu-lab-data-{n:02d}")
        datasets.fetch_broad(n, base_url=src.parent.as_uri(), cache_dir=folders[n], progress=False, download=True)
    return folders


@pytest.fixture(scope="session")
def phone_exports(data_folders, tmp_path_factory):
    """Trial 02's first 90 s written as a phyphox export and as a Sensor Logger export (zip files)."""
    from imu_lab.recordings import phyphox, sensorlogger

    rec = datasets.load_broad(2, cache_dir=data_folders[2], download=False).between(0, 90)
    out = tmp_path_factory.mktemp("phone")
    return {"phyphox": phyphox.write_phyphox_export(rec, out / "phyphox-broad02.zip"),
            "sensorlogger": sensorlogger.write_sensorlogger_export(rec, out / "sensorlogger-broad02.zip")}


def _printed(nb) -> list[str]:
    lines = []
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        for out in cell.get("outputs", []):
            if out.get("output_type") == "stream":
                lines += out.get("text", "").splitlines()
            elif out.get("output_type") in ("execute_result", "display_data"):
                data = out.get("data", {})
                text = data.get("text/markdown") or ("" if "image/png" in data else data.get("text/plain", ""))
                lines += str(text).splitlines()
    return lines


@pytest.mark.parametrize(("lesson", "recording"), RUNS, ids=[f"{a}-{b}" for a, b in RUNS])
def test_lesson_on_a_real_recording(lesson, recording, data_folders, phone_exports, tmp_path, monkeypatch):
    folder = data_folders["phone" if recording in PHONES else int(recording[5:])]
    monkeypatch.setenv(datasets.ENV_DATA, str(folder))  # the kernel inherits it: load_broad(n) finds the trial
    if recording in PHONES:
        load = {"phyphox": "imu_lab.load_phyphox", "sensorlogger": "imu_lab.load_sensorlogger"}[recording]
        line = f"{load}({str(phone_exports[recording])!r})"
    else:
        line = f"imu_lab.load_broad({int(recording[5:])}, download=False)"
    nb = nbformat.read(NOTEBOOKS / f"{lesson}.ipynb", as_version=4)
    cells = [c for c in nb.cells if c.cell_type == "code" and "imu_lab.course_recording()" in c.source]
    assert cells, f"{lesson} has no cell with imu_lab.course_recording() to switch"
    cells[0].source = cells[0].source.replace("imu_lab.course_recording()", line, 1)
    ran, _, error = classroom.execute(nb, tmp_path, timeout=240)  # run in a scratch folder: nothing lands in notebooks/
    assert error == "", f"lesson {lesson} stops with an error on {recording}:\n{error[-2000:]}"
    lines = _printed(ran)
    wild = [ln for ln in lines for clause in ln.split(";") if ERROR_WORDS.search(clause)
            and any(abs(float(x)) > 180.0 for x in DEG.findall(clause))]
    assert not wild, f"lesson {lesson} on {recording} prints angle errors beyond +/-180 deg:\n" + "\n".join(wild[:5])
    nans = [ln for ln in lines if re.search(r"\bnan\b", ln)]
    assert not nans, f"lesson {lesson} on {recording} prints NaN without saying why:\n" + "\n".join(nans[:5])
    need = MUST_SHOW.get((recording, lesson.split("_")[0]))
    if need:
        assert re.search(need, "\n".join(lines), re.IGNORECASE), (
            f"lesson {lesson} on {recording} must say in its output what matches {need!r} (the recording's "
            "warning); it does not")
