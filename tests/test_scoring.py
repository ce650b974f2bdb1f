"""imu_lab.scoring: filters on BROAD trials, scored with the paper's metric; results files and the leaderboard.

The tests on real data use the six BROAD trials in ``../shared/reference-data/broad`` and skip, saying so,
where that folder is absent. The last test recomputes the figures that notebook 09's prose quotes for those
six trials and compares them with the numbers in the notebook's markdown.
"""

from __future__ import annotations

import csv
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from imu_lab import broad, complementary, scoring
from imu_lab.lessons import lesson09
from imu_lab.recordings import datasets
from imu_lab.rotations import euler_to_quat

ROOT = Path(__file__).resolve().parents[1]
BROAD_DIR = ROOT.parent / "shared" / "reference-data" / "broad"
NOTEBOOK = ROOT / "notebooks" / "09_your_filter_on_the_benchmark.ipynb"
T02, T06, T16, T21 = ("02_undisturbed_slow_rotation_B", "06_undisturbed_fast_rotation_A",
                      "16_undisturbed_fast_translation_B", "21_undisturbed_fast_combined")
needs_broad = pytest.mark.skipif(
    not (BROAD_DIR / f"{T02}.mat").exists(),
    reason=f"the six BROAD trials are not in {BROAD_DIR} (the course's CI has them beside the repository; a "
           "student's clone does not): these tests need real trials")


@pytest.fixture(scope="module")
def t02():
    return scoring.from_broad(BROAD_DIR / f"{T02}.mat")


def _hand_enu(q):
    """q_z(+90 deg) (x) q written out: [c(w - z), c(x - y), c(y + x), c(z + w)], c = cos 45 deg."""
    c = math.sqrt(0.5)
    w, x, y, z = np.asarray(q).T
    return np.column_stack([c * (w - z), c * (x - y), c * (y + x), c * (z + w)])


# ---------------------------------------------------------------------------------------- groups and frames
@needs_broad
def test_the_groups_from_the_names_are_broads_trials_json():
    info = json.loads((BROAD_DIR / "trials.json").read_text())
    assert scoring.trials_json()["trials"].keys() == info["trials"].keys()
    for name, t in info["trials"].items():
        assert scoring.broad_groups(name) == t["groups"], name
    assert scoring.broad_groups("course session") == ["course session"]  # not a BROAD trial: its own group


@needs_broad
def test_the_nwu_to_enu_conversion_gives_back_broads_reference_and_scores_it_zero(t02):
    rec = datasets.read_broad_mat(BROAD_DIR / f"{T02}.mat")  # reference converted to NWU by the loader
    tr = scoring.from_recording(rec)
    assert tr.name == T02 and tr.groups == scoring.broad_groups(T02)
    ok = np.all(np.isfinite(t02.q_ref), axis=1)
    sign = np.sign(np.sum(tr.q_ref[ok] * t02.q_ref[ok], axis=1))[:, None]
    np.testing.assert_allclose(sign * tr.q_ref[ok], t02.q_ref[ok], atol=1e-12)
    s = broad.score(tr.q_ref, t02.q_ref, t02.movement)
    assert s.total_deg < 1e-5 and s.samples == int((t02.movement & ok).sum())
    reference_itself = scoring.Entry("reference", lambda *a: rec.ref_quat, frame="NWU")
    row = scoring.score(t02, reference_itself)
    assert row["error"] == "" and row["total_deg"] < 1e-5


# ---------------------------------------------------------------------------------------- filters scored
@needs_broad
def test_the_course_filter_on_a_trial_is_scored_as_the_metric_scores_its_own_quaternions(t02):
    row = scoring.score(t02, scoring.Entry("complementary", who="team a"), {"tau": 5.0, "tau_heading": 10.0})
    # the same filter, run here step by step: bias from the rest, held magnetometer samples not new
    bias = complementary.rest_bias(t02.gyr, t02.acc, np.arange(len(t02.gyr)) / t02.fs)
    new = np.ones(len(t02.mag), bool)
    new[1:] = np.any(np.diff(t02.mag, axis=0) != 0, axis=1)
    est = complementary.recursive(t02.acc, t02.gyr, t02.fs, 5.0, mag=t02.mag, mag_new=new, tau_heading=10.0,
                                  bias=bias)
    s = broad.score(_hand_enu(euler_to_quat(est.phi, est.theta, est.psi)), t02.q_ref, t02.movement)
    assert row["total_deg"] == pytest.approx(s.total_deg, abs=1e-9)
    assert row["heading_deg"] == pytest.approx(s.heading_deg, abs=1e-9)
    assert row["inclination_deg"] == pytest.approx(s.inclination_deg, abs=1e-9)
    assert row["samples"] == s.samples and row["who"] == "team a" and row["error"] == ""
    assert 0.5 < row["total_deg"] < 5.0  # a slow rotation: a few degrees, as the course's filter manages


@needs_broad
def test_a_6d_filter_is_scored_on_inclination_only_and_the_table_says_so(t02):
    six = scoring.Entry("vqf 6D", scoring.vqf, uses_magnetometer=False)
    row = scoring.score(t02, six)
    assert row["total_deg"] is None and row["heading_deg"] is None and row["inclination_only"]
    from vqf import VQF

    q6 = VQF(1 / t02.fs).updateBatch(np.ascontiguousarray(t02.gyr), np.ascontiguousarray(t02.acc))["quat6D"]
    assert row["inclination_deg"] == pytest.approx(broad.score(q6, t02.q_ref, t02.movement).inclination_deg,
                                                   abs=1e-9)
    table = scoring.format_table(scoring.leaderboard([row]))
    assert "[6D: incl. only]" in table and "    -" in table


@needs_broad
def test_gimbal_lock_gives_a_row_that_says_so_not_a_number_and_not_a_crash():
    rows = scoring.run([BROAD_DIR / f"{T21}.mat"], [scoring.Entry("complementary")], workers=1)
    (row,) = rows
    assert row["total_deg"] is None and "gimbal lock" in row["error"] and "GimbalLockError" in row["error"]
    assert "not scored" in scoring.errors_text(rows)


def test_a_student_filter_that_fails_gives_an_error_row():
    tr = scoring.Trial("x", np.zeros((50, 3)), np.tile([0, 0, 9.8], (50, 1)), np.tile([20.0, 0, -40], (50, 1)),
                       100.0, np.tile([1.0, 0, 0, 0], (50, 1)), np.ones(50, bool))
    assert "ValueError: nope" in scoring.score(tr, scoring.Entry("bad", lambda *a: (_ for _ in ()).throw(
        ValueError("nope"))))["error"]
    assert "returned no quaternions" in scoring.score(tr, scoring.Entry("todo", lambda *a: ...))["error"]
    assert "returned shape (50, 3)" in scoring.score(tr, scoring.Entry("3", lambda g, *a: g))["error"]
    ok = scoring.score(tr, scoring.Entry("still", lambda g, a, m, fs: np.tile([1.0, 0, 0, 0], (len(g), 1))))
    assert ok["total_deg"] == pytest.approx(0.0, abs=1e-9) and ok["samples"] == 50


# ---------------------------------------------------------------------------------------- files and leaderboard
def _row(filt, params, trial, total, heading, incl, who, error=""):
    return {"filter": filt, "params": params, "trial": trial, "total_deg": total, "heading_deg": heading,
            "inclination_deg": incl, "samples": 1000, "seconds": 0.5, "who": who, "error": error,
            "inclination_only": False}


def _submissions():
    alice = [_row("complementary", {"tau": 5.0}, T02, 2.0, 1.5, 1.0, "alice"),
             _row("complementary", {"tau": 5.0}, T06, 6.0, 4.0, 3.0, "alice"),
             _row("complementary", {"tau": 10.0}, T02, 3.0, 2.0, 1.0, "alice"),
             _row("complementary", {"tau": 10.0}, T06, 4.0, 3.0, 2.0, "alice")]  # mean 3.5 < 4.0: the TAGP
    bob = [_row("bobfilter", {"k": 0.1}, T02, 1.0, 0.5, 0.5, "bob"),
           _row("bobfilter", {"k": 0.1}, T06, None, None, None, "bob", "GimbalLockError: pitch reached +/-90 deg")]
    return alice, bob


def test_results_round_trip_through_csv_and_json(tmp_path):
    alice, bob = _submissions()
    csv_path, json_path = scoring.save(alice + bob, tmp_path / "res")
    for path in (csv_path, json_path):
        back = scoring.load(path)
        assert len(back) == 6
        for a, b in zip(alice + bob, back, strict=True):
            assert {k: b[k] for k in a} == a, path.suffix
    with open(csv_path, newline="") as f:
        assert next(csv.DictReader(f))["params"] == '{"tau": 5.0}'  # parameters as JSON text in the CSV


def test_the_leaderboard_of_a_folder_of_two_submissions(tmp_path):
    alice, bob = _submissions()
    scoring.save(alice, tmp_path / "alice")  # CSV and JSON: counted once
    scoring.save(bob, tmp_path / "bob")
    (tmp_path / "bob.json").unlink()  # bob hands in the CSV only
    rows = scoring.collect(tmp_path)
    assert len(rows) == 6
    board = scoring.leaderboard(rows)
    got = {(r["group"], r["filter"], r["who"]): (r["trials"], r["params"], r["total_deg"], r["heading_deg"],
                                                 r["inclination_deg"]) for r in board}
    assert got[("all_trials", "complementary", "alice")] == (2, {"tau": 10.0}, 3.5, 2.5, 1.5)
    assert got[("slow", "complementary", "alice")] == (1, {"tau": 10.0}, 3.0, 2.0, 1.0)
    assert got[("fast", "complementary", "alice")] == (1, {"tau": 10.0}, 4.0, 3.0, 2.0)
    assert got[("all_trials", "bobfilter", "bob")] == (1, {"k": 0.1}, 1.0, 0.5, 0.5)  # failed on 06: left out
    assert ("fast", "bobfilter", "bob") not in got
    groups = [r["group"] for r in board]
    assert groups[:2] == ["all_trials", "all_trials"] and set(groups) == {
        "all_trials", "undisturbed", "rotation", "slow", "fast", "no_breaks"}
    text = scoring.format_table(board)
    assert "n differs within a group" in text and "complementary (alice)" in text


def test_course_py_leaderboard_prints_the_table(tmp_path):
    alice, bob = _submissions()
    scoring.save(alice, tmp_path / "alice")
    scoring.save(bob, tmp_path / "bob")
    # course.main with its setup() pointed at this interpreter (no environment check or install)
    code = ("import pathlib, sys; import course; course.setup = lambda: pathlib.Path(sys.executable); "
            f"sys.exit(course.main(['leaderboard', {str(tmp_path)!r}]))")
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert lines[0].startswith("group") and "total heading incl." in lines[0]
    assert any(re.match(r"all_trials\s+1\s+bobfilter \(bob\)\s+k=0.1\s+1.00\s+0.50\s+0.50", ln) for ln in lines)
    assert any(re.search(r"2\s+complementary \(alice\)\s+tau=10\s+3.50\s+2.50\s+1.50", ln) for ln in lines)
    assert "bobfilter (k=0.1) on 06_undisturbed_fast_rotation_A: not scored: GimbalLockError" in res.stdout
    empty = subprocess.run([sys.executable, "-m", "imu_lab.scoring", "leaderboard", str(tmp_path / "none")],
                           cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert empty.returncode == 1 and "no folder" in empty.stderr


# ---------------------------------------------------------------------------------------- notebook 09's prose
def _prose() -> str:
    nb = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    return " ".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown").replace("\n", " ")


@needs_broad
def test_the_figures_notebook_09_quotes_for_the_six_shared_trials():
    text = _prose()
    m = re.search(r"best setting, \$\\tau\$ = (\S+) s and \$\\tau_h\$ = (\S+) s, gives (\S+)° against "
                  r"Madgwick's (\S+)°", text)
    assert m, "notebook 09 no longer quotes the TAGP on the six trials: update it or this test"
    paths = sorted(BROAD_DIR.glob("[0-9][0-9]_*.mat"))
    assert len(paths) == 6
    search = lesson09.tau_search(paths, None)  # the notebook's own grid, two worker processes
    table = scoring.run(paths, [scoring.Entry("madgwick", params=[{"beta": lesson09.MADGWICK_BETA}])])
    best = lesson09.tagp_report(search, table)
    assert best["lost"] == [T21]
    assert (float(m[1]), float(m[2])) == (best["params"]["tau"], best["params"]["tau_heading"])
    assert best["params"]["tau_bias"] is None and "learning it while moving" in text  # "does no better"
    assert float(m[3]) == round(best["mean_deg"], 2) and float(m[4]) == round(best["madgwick_deg"], 2)
    assert T21 not in best["trials"] and len(best["trials"]) == 5
    at5 = next(r for r in search
               if r["trial"] == T16 and r["params"] == {"tau": 5.0, "tau_heading": 5.0, "tau_bias": None})
    mad16 = next(r for r in table if r["trial"] == T16)
    m16 = re.search(r"pulled off, (\S+)° of inclination error at \$\\tau\$ = 5 s, .* \(([\d.]+)°\)", text)
    assert m16 and float(m16[1]) == round(at5["inclination_deg"], 2) and float(m16[2]) == round(
        mad16["inclination_deg"], 2)
    assert any(r["error"] for r in search if r["trial"] == T06 and r["params"]["tau"] == 20.0)  # "also on 06"


def test_course_py_runs_fetch_broad_and_leaderboard_in_the_course_environment(monkeypatch):
    import course

    calls = []
    monkeypatch.setattr(course, "setup", lambda: Path(sys.executable))
    monkeypatch.setattr(course.subprocess, "call", lambda cmd, **kw: calls.append(cmd) or 0)
    assert course.main(["fetch-broad"]) == 0 and course.main(["leaderboard", "class"]) == 0
    assert [c[1:] for c in calls] == [["-m", "imu_lab.scoring", "fetch-broad"],
                                      ["-m", "imu_lab.scoring", "leaderboard", "class"]]
    assert course.main(["leaderboard"]) == 2 and "leaderboard FOLDER" in course.__doc__


# ---------------------------------------------------------------------------------------- lesson 09's sentences
def test_lesson_09_says_what_a_recording_without_a_reference_allows(tmp_path, capsys):
    import dataclasses

    trial = scoring.Trial("phone", np.zeros((50, 3)), np.tile([0, 0, 9.8], (50, 1)), None, 100.0, None,
                          np.ones(50, bool))
    assert lesson09.cached_sources(tmp_path, trial=trial) == []  # an empty cache
    out = capsys.readouterr().out
    assert "has no reference (ground truth), so no benchmark table can be made on it" in out
    assert "the benchmark table below is the chosen recording's" not in out
    lesson09.cached_sources(tmp_path, trial=None)
    assert "has no gyroscope, so no benchmark table can be made on it" in capsys.readouterr().out
    lesson09.cached_sources(tmp_path, trial=dataclasses.replace(trial, q_ref=np.tile([1.0, 0, 0, 0], (50, 1))))
    assert "the benchmark table below is the chosen recording's" in capsys.readouterr().out


def test_lesson_09_names_the_complementary_grid_when_it_has_no_tagp(capsys):
    search = [_row("complementary", {"tau": t}, T21, None, None, None, "", "GimbalLockError: pitch")
              for t in (2.0, 5.0)]
    table = [*search[:1], _row("vqf", {}, T21, 4.1, 3.7, 1.7, ""), _row("madgwick", {"beta": 0.12}, T21, 7.2, 5.5,
                                                                          4.5, "")]
    assert lesson09.tagp_report(search, table) is None
    out = capsys.readouterr().out
    assert "The complementary filter's grid (2 settings of tau, tau_heading, tau_bias) ran on none of these" in out
    assert "the other filters (madgwick, vqf) did run" in out and "No parameter set ran" not in out
