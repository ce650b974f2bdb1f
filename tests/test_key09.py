"""Lessons 08 and 09: the exercises' fresh inputs and references, and lesson 09's answer key.

The self-checks run the student's function on inputs drawn anew each time; here, on many seeds, the
reference passes and the typical wrong answers fail, so the verdict a notebook prints is the same on
every draw. Lesson 09's key is checked on the simulated session, on a recording without a reference,
and (where the shared data is there) on BROAD trials 02 and 21.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import imu_lab
from imu_lab import complementary
from imu_lab.lessons import assess, lesson08, lesson09
from imu_lab.lessons.selfcheck import function_verdict
from imu_lab.recordings import timing
from imu_lab.rotations import euler_to_quat

ROOT = Path(__file__).resolve().parent.parent
BROAD_DIR = ROOT.parent / "shared" / "reference-data" / "broad"
needs_broad = pytest.mark.skipif(not (BROAD_DIR / "02_undisturbed_slow_rotation_B.mat").exists(),
                                 reason=f"the BROAD trials are not in {BROAD_DIR}")


# ------------------------------------------------------------------------------------ lesson 08: my_rate
def _median(t):
    return 1.0 / np.median(np.diff(t))


def _median_of_rates(t):
    return np.median(1.0 / np.diff(t))


def _mean(t):
    return (len(t) - 1) / (t[-1] - t[0])


def _count(t):
    return len(t) / (t[-1] - t[0])


@pytest.mark.parametrize("seed", range(40))
def test_my_rate_the_right_answers_pass_and_the_mean_fails_on_every_draw(seed, capsys):
    stamps = lesson08.fresh_timestamps(rng=np.random.default_rng(seed))
    for t in stamps:
        assert np.all(np.diff(t) > 0) and len(t) % 2 == 0  # in order; an odd number of intervals
    for right in (_median, _median_of_rates, lesson08.rate_from_timestamps):
        assert function_verdict("r", right, timing.median_rate, stamps, tol=1e-6) == "correct"
    for wrong in (_mean, _count, lambda t: np.median(np.diff(t))):
        assert function_verdict("w", wrong, timing.median_rate, stamps, tol=1e-6) == "not yet"
    capsys.readouterr()


def test_fresh_timestamps_are_fresh_and_cover_the_rates():
    a, b = lesson08.fresh_timestamps(), lesson08.fresh_timestamps()
    assert not np.array_equal(a[0][:10], b[0][:10])
    rates = [timing.median_rate(t) for seed in range(20)
             for t in lesson08.fresh_timestamps(rng=np.random.default_rng(seed))]
    assert 20 <= min(rates) and max(rates) <= 1100


def test_the_phone_clocks_and_one_time_base(capsys):
    rec = imu_lab.course_recording().between(0, 40)
    series = lesson08.phone_clocks(rec)
    for kind, (fs, first, _, _) in lesson08.PHONE_CLOCKS.items():
        s = series[kind]
        assert abs(timing.median_rate(s.t) / fs - 1) < 0.01  # the median sees the nominal rate ...
        assert _mean(s.t) < timing.median_rate(s.t)  # ... the mean is pulled down by the drops
        assert abs(s.t[0] - first) < 0.3 / fs
    t, acc, gyr, mag, fs, (t0, t1) = lesson08.on_one_time_base(series)
    assert t0 == max(s.t[0] for s in series.values()) and t1 == min(s.t[-1] for s in series.values())
    assert abs(fs - timing.median_rate(series["gyr"].t)) < 1e-9  # the slower of acc and gyr
    assert acc.shape == gyr.shape == mag.shape == (len(t), 3)
    lesson08.print_rates(series)
    lesson08.resampling_cost(rec, (t, acc, gyr, mag, fs, (t0, t1)))
    out = capsys.readouterr().out
    assert "gaps over 1.5 typical intervals" in out and "rebuilt minus the recording" in out
    assert "median rate" not in out and "Hz (the mean" not in out  # the rate is the exercise's: not given away


def test_the_key_of_lesson_08_has_the_rates_and_the_slider_answers():
    key = lesson08.key(imu_lab.course_recording())
    q4, q5 = key["Q4"].values, key["Q5"].values
    assert q4["acc_mean_hz"] < q4["acc_median_hz"]
    a, b = q5["2Hz_at_50Hz"], q5["2Hz_at_100Hz"]
    assert 3.8 < a["linear_pct"] / b["linear_pct"] < 4.2 and 1.8 < a["hold_pct"] / b["hold_pct"] < 2.3


# ------------------------------------------------------------------------------------ lesson 09: my_filter
def _worked(gyr, acc, mag, fs, tau=5.0):
    bias = complementary.rest_bias(gyr, acc, np.arange(len(gyr)) / fs)
    est = complementary.recursive(acc, gyr, fs, tau, mag=mag, bias=bias)
    return euler_to_quat(est.phi, est.theta, est.psi)


def _no_bias(gyr, acc, mag, fs, tau=5.0):
    est = complementary.recursive(acc, gyr, fs, tau, mag=mag)
    return euler_to_quat(est.phi, est.theta, est.psi)


def _enu(gyr, acc, mag, fs, tau=5.0):
    return imu_lab.scoring.nwu_to_enu(_worked(gyr, acc, mag, fs, tau))


def _tau_2(gyr, acc, mag, fs):
    return _worked(gyr, acc, mag, fs, tau=2.0)


@pytest.mark.parametrize("seed", range(8))
def test_my_filter_the_worked_solution_passes_and_the_usual_slips_fail(seed, capsys):
    inputs = lesson09.fresh_imu(rng=np.random.default_rng(seed))
    ref = lambda *a: lesson09._w_positive(lesson09.course_filter_nwu(*a))  # noqa: E731
    signed = lambda f: (lambda *a: lesson09._w_positive(f(*a)))  # noqa: E731
    assert function_verdict("f", signed(_worked), ref, inputs, tol=1e-6) == "correct"
    assert function_verdict("f", signed(lesson09.worked_filter), ref, inputs, tol=1e-6) == "correct"
    for wrong in (_no_bias, _enu, _tau_2):
        assert function_verdict("f", signed(wrong), ref, inputs, tol=1e-6) == "not yet"
    # the notebook's self-check calls the student's function as it is (no sign to pick): w > 0 on every input
    assert min(_worked(*x)[:, 0].min() for x in inputs) > 0.2
    assert function_verdict("f", _worked, lesson09.course_filter_nwu, inputs, tol=1e-6) == "correct"
    for wrong in (_no_bias, _enu, _tau_2):
        assert function_verdict("f", wrong, lesson09.course_filter_nwu, inputs, tol=1e-6) == "not yet"
    capsys.readouterr()


def test_check_filter_prints_one_verdict(capsys):
    lesson09.check_filter(_worked)
    lesson09.check_filter(...)
    lesson09.check_filter(_no_bias)
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "[my_filter] correct: all 3 tests agree to within 1e-06"
    assert out[1].startswith("[my_filter] not done yet") and out[2].startswith("[my_filter] not yet")


# ------------------------------------------------------------------------------------ lesson 09: the key
@pytest.fixture(scope="module")
def key09():
    return lesson09.key(imu_lab.course_recording())


def test_the_key_of_lesson_09_on_the_simulated_session(key09):
    assert list(key09) == ["Q1", "Q2", "Q3", "Q4", "Q5"] and all(a.available for a in key09.values())
    q1 = key09["Q1"].values
    np.testing.assert_allclose([q1["turn_total_deg"], q1["turn_heading_deg"], q1["turn_incl_deg"]], [10, 10, 0],
                               atol=1e-6)
    np.testing.assert_allclose([q1["tilt_total_deg"], q1["tilt_heading_deg"], q1["tilt_incl_deg"]], [4, 0, 4],
                               atol=1e-6)
    q2 = key09["Q2"].values
    np.testing.assert_allclose([q2["left_out_total_deg"], q2["left_out_heading_deg"]], [90, 90], atol=1e-6)
    assert q2["converted_total_deg"] < 1e-6
    q3 = key09["Q3"].values
    trial = lesson09.recording_trial(imu_lab.course_recording())
    mine = imu_lab.scoring.score(trial, imu_lab.scoring.Entry("your filter", _worked, frame="NWU"))
    assert q3["your filter"]["total_deg"] == mine["total_deg"]  # the exercise's answer, as the notebook computes it
    assert q3["complementary 6D"]["total_deg"] is None
    assert q3["complementary 6D"]["inclination_deg"] == pytest.approx(q3["complementary"]["inclination_deg"],
                                                                       abs=5e-3)
    assert key09["Q4"].values["fails"] is False and key09["Q4"].values["max_pitch_deg"] < 90
    q5 = key09["Q5"].values
    assert q5["best_total_deg"] <= q3["complementary"]["total_deg"] + 1e-9  # tau 5 s is on the grid
    assert q5["madgwick_total_deg"] == q3["madgwick"]["total_deg"]


def test_the_key_of_lesson_09_without_a_reference_says_not_available():
    course = imu_lab.course_recording().between(0, 40)
    phone = dataclasses.replace(course, ref_quat=None, extras={}, name="no truth", check_units=False)
    key = lesson09.key(phone)
    assert not any(a.available for a in key.values())
    text = assess.format_key("09", key)
    assert text.count("NOT AVAILABLE") == 5 and "ground-truth" in key["Q1"].missing


@needs_broad
def test_the_key_of_lesson_09_on_broad_trials_02_and_21():
    two = lesson09.key(imu_lab.load_broad(BROAD_DIR / "02_undisturbed_slow_rotation_B.mat"))
    assert all(a.available for a in two.values())
    row = imu_lab.scoring.score(imu_lab.scoring.from_broad(BROAD_DIR / "02_undisturbed_slow_rotation_B.mat"),
                                imu_lab.scoring.Entry("madgwick", params=[{"beta": lesson09.MADGWICK_BETA}]))
    assert two["Q3"].values["madgwick"]["total_deg"] == pytest.approx(row["total_deg"], abs=1e-9)
    t21 = lesson09.key(imu_lab.load_broad(BROAD_DIR / "21_undisturbed_fast_combined.mat"))
    assert t21["Q4"].values["fails"] is True and t21["Q4"].values["max_pitch_deg"] > 85  # gimbal lock
    assert not t21["Q5"].available and "no setting" in t21["Q5"].missing
