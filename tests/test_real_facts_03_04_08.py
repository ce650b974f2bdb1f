"""The real-data figures quoted in the prose of lessons 03, 04 and 08 hold for the BROAD trials.

Each figure is parsed from the notebook's markdown (so the test fails when the prose and the data
disagree) and recomputed from the trials in ``../shared/reference-data/broad/`` the way the lesson's
cells compute it. Where ``../shared`` is absent (a student's clone) the tests skip, saying so.
"""

from __future__ import annotations

import json
import re
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import imu_lab
from imu_lab import lessons
from imu_lab.lessons import lesson03, lesson04
from imu_lab.recordings import datasets

ROOT = Path(__file__).resolve().parents[1]
BROAD = Path(__file__).resolve().parents[1].parent / "shared" / "reference-data" / "broad"
TRIAL = {2: "02_undisturbed_slow_rotation_B.mat", 6: "06_undisturbed_fast_rotation_A.mat"}


def _markdown(stem: str) -> str:
    """All markdown of a notebook, its white space folded to single spaces."""
    nb = json.loads((ROOT / "notebooks" / f"{stem}.ipynb").read_text(encoding="utf-8"))
    text = " ".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown")
    return " ".join(text.split())


def _find(pattern: str, text: str) -> tuple[str, ...]:
    m = re.search(pattern, text)
    assert m, f"the notebook's prose no longer has the figure matched by {pattern!r}"
    return m.groups()


@pytest.fixture(scope="module")
def trials():
    """Trials 02 and 06, loaded from their local files (hash-checked), without and with lessons.choose."""
    missing = [name for name in TRIAL.values() if not (BROAD / name).is_file()]
    if missing:
        pytest.skip(f"the BROAD trials {', '.join(missing)} are not in {BROAD} (a clone without ../shared): "
                    "the real-data figures of lessons 03, 04 and 08 cannot be recomputed here")
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for n, name in TRIAL.items():
            raw = imu_lab.load_broad(BROAD / name)
            out[n] = (raw, *lessons.choose(raw, verbose=False))
    return out


def test_lesson03_says_on_trial_02_that_the_filtered_rate_is_further_from_the_truth(trials, capsys):
    """Lesson 03's say_cutoff prints its verdict from the numbers; on trial 02 (real) the filtered rate loses."""
    _, rec, part = trials[2]
    data = lesson03.prepare(rec, motion=part.sweep, rest=part.rest, axis=0)
    res = lesson03.cutoff_study(data, wn=50.0)
    raw_err = np.sqrt(np.mean((data.gyr - data.true_gyr)[data.motion] ** 2))
    assert res["rms_error"] > raw_err
    lesson03.say_cutoff(data, part, wn=50.0)
    out = capsys.readouterr().out
    assert "the filtered rate is further from the truth than the raw rate" in out
    assert f"noise at rest: {1e3 * res['noise_raw']:.2f} -> {1e3 * res['noise_filtered']:.2f} mrad/s" in out
    assert f"scatters by {1e3 * data.true_std_rest:.1f} mrad/s" in out  # how exact the motion-capture truth is


def test_lesson03_band_edges_on_trials_02_and_06(trials):
    md = _markdown("03b_spectrum_and_discretisation")  # the spectrum moved to the going-further notebook
    _, rec, part = trials[2]
    spec = lesson03.cutoff_from_spectrum(lesson03.prepare(rec, motion=part.sweep, rest=part.rest, axis=0))
    got = _find(r"On BROAD trial 02 \(slow rotation, real, sampled at ([\d.]+) Hz\), the same cell gives a band edge "
                r"of ([\d.]+) rad/s \(([\d.]+) Hz\) and asks for \$\\omega_n\$ = ([\d.]+) rad/s", md)
    assert got == (f"{rec.fs:.1f}", f"{spec['edge']:.1f}", f"{spec['edge_hz']:.2f}", f"{spec['wn']:.1f}")
    assert spec["wn"] > lesson03.LAB_WN_RANGE[1]  # "far above the lab's range"
    _, rec6, part6 = trials[6]
    spec6 = lesson03.cutoff_from_spectrum(lesson03.prepare(rec6, motion=part6.sweep, rest=part6.rest, axis=0))
    assert spec6["edge"] is None and spec6["no_edge"] == "above"
    got = _find(r"On trial 06 \(fast rotation, real\) there is no band edge at all: .*? up to Nyquist \(([\d.]+) Hz\), "
                r"at least ([\d.]+) times the floor", md)
    assert got == (f"{spec6['nyquist_hz']:.1f}", f"{spec6['lowest_ratio']:.1f}")


def test_lesson04_answers_on_trial_02_say_the_raw_difference_wins(trials, capsys):
    """On trial 02 (real) the raw difference beats every wn of the grid; lesson 04's answers say so from the numbers."""
    _, rec, part = trials[2]
    data = lesson03.prepare(rec, motion=part.sweep, rest=part.rest, axis=1, window_s=3.0)
    s80 = lesson04.derivative_study(data, wn=80.0)
    assert s80["rms_raw"] < s80["rms_filtered"]
    grid = lesson04.derivative_errors(data, np.arange(10.0, 201.0, 5.0))
    k = int(np.argmin(grid["rms"]))
    assert k == grid["wn"].size - 1 and s80["rms_raw"] < grid["rms"].min()
    lesson04.slider_answers(data, part)
    out = capsys.readouterr().out
    assert f"(4) best wn {grid['wn'][k]:.0f} rad/s: RMS error {grid['rms'][k]:.3f} rad/s^2" in out
    assert "still falling at the top of the grid" in out and "beats every wn on the grid" in out
    scatter = np.nanstd(data.true_alpha[data.rest])
    assert scatter > s80["noise_raw"] and "this reference cannot rank the cut-offs" in out


def test_lesson08_reference_check_on_trial_02(trials):
    md = _markdown("08b_file_formats_and_sensor_rates")  # section 5 of the going-further notebook
    raw, _, _ = trials[2]
    c = datasets.reference_check(raw)
    got = _find(r"Run on trial 02 it prints about \$\[([-+\d., ]+)\]\$ m/s² and a field of \$\[([-+\d., ]+)\]\$ µT, "
                r"([\d.]+)° from north, with (\d+) % of the rows without a reference", md)
    gravity = np.array([float(v) for v in got[0].split(",")])
    field = np.array([float(v) for v in got[1].split(",")])
    assert np.array_equal(gravity, np.round(c["gravity"], 2))
    assert np.array_equal(field, np.round(c["field"], 1))
    assert got[2:] == (f"{abs(c['heading_deg']):.1f}", f"{100 * c['nan_fraction']:.0f}")


def test_a_motion_with_power_up_to_nyquist_has_no_band_edge_and_the_lesson_says_so(capsys):
    course = imu_lab.course_recording()
    rec, part = lessons.choose(course, verbose=False)
    data = lesson03.prepare(rec, motion=part.sweep, rest=part.rest, axis=0)
    rng = np.random.default_rng(3)
    loud = data.gyr.copy()
    loud[data.motion] += 0.05 * rng.standard_normal(data.motion.stop - data.motion.start)  # broadband "motion"
    spec = lesson03.cutoff_from_spectrum(replace(data, gyr=loud))
    assert spec["edge"] is None and spec["wn"] is None and spec["no_edge"] == "above"
    assert spec["lowest_ratio"] > spec["factor"]
    lesson03.say_band_edge(spec)
    out = capsys.readouterr().out
    assert "no band edge below Nyquist" in out and f"{rec.fs / 2:.1f} Hz" in out
    lesson03.say_band_edge(lesson03.cutoff_from_spectrum(data))  # the course session: its band edge, as before
    spec0 = lesson03.cutoff_from_spectrum(data)
    assert capsys.readouterr().out.startswith(f"band edge {spec0['edge']:.1f} rad/s ({spec0['edge_hz']:.2f} Hz) -> "
                                              f"wn = {spec0['wn']:.1f} rad/s (its -3 dB bandwidth {spec0['edge']:.1f}")


def test_without_a_gyroscope_lessons_03_and_04_say_so_and_use_the_simulated_session(capsys):
    course = imu_lab.course_recording()
    phone = replace(course.between(0, 20), gyr=None, simulated=False, name="phone")
    rec, part = lesson03.with_gyro(phone, None, lesson="04")
    out = capsys.readouterr().out.strip()
    assert "\n" not in out and ". " not in out and out.endswith(".")  # one sentence
    assert "no gyroscope" in out and "lesson 04" in out
    assert rec.gyr is not None and part.scripted
    same = lesson03.with_gyro(course, "part")
    assert same == (course, "part") and capsys.readouterr().out == ""
    with pytest.raises(imu_lab.IMULabError, match="no gyroscope"):
        lesson03.prepare(phone, motion="rest", rest="rest")
