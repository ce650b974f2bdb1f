"""The real figures quoted in lesson 07 (BROAD trial 02, slow rotation) hold: recomputed from the trial.

Each figure is read from the notebook's markdown, so the test fails if the prose and the data disagree.
The lesson's cells are followed as they run: ``lessons.choose``, ``lesson07.for_filter``,
``lesson07.calibration``, then each estimator and ``evaluate.rms_table`` over the whole trial.
"""

import contextlib
import io
import re
import warnings
from functools import cache

import numpy as np
from helpers import chosen_trial, markdown

from imu_lab import evaluate, fusion
from imu_lab.lessons import lesson07

TRIAL = "02_undisturbed_slow_rotation_B"


def _markdown() -> str:
    """The markdown of lesson 07 and of its going-further notebook 07b, which holds the real figures."""
    return markdown("07_complementary_filter", "07b_kalman_vqf_and_bias")


@cache
def _filtered():
    """Trial 02 as lesson 07 runs on it: chosen, cut before any gimbal lock, calibrated."""
    rec, part = lesson07.for_filter(*chosen_trial(TRIAL, "the real figures of lesson 07"))
    with contextlib.redirect_stdout(io.StringIO()):
        cal = lesson07.calibration(rec, part)
    return rec, part, cal


@cache
def _table() -> dict:
    """Lesson 07's RMS table (cell "How much each sensor alone, and the filter, are off") on BROAD trial 02."""
    rec, part, cal = _filtered()
    with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ests = {"acc": evaluate.accelerometer_only(rec, cal), "gyro_rest": evaluate.gyro_only(rec, cal, bias="rest"),
                "comp": evaluate.on_recording(rec, cal, tau=fusion.TAU, tau_heading=fusion.TAU_HEADING, bias="rest")}
        table = evaluate.rms_table(ests, rec, part.groups)
    return {k: row["all"] for k, row in table.items()}


def test_the_filter_on_broad_trial_02_is_as_the_prose_says():
    t = _table()
    quoted = re.findall(r"BROAD trial 02 (?:(?!VQF).){0,400}?roll ([\d.]+)°, pitch ([\d.]+)°, heading ([\d.]+)° RMS",
                        _markdown())  # not the sentence on VQF
    assert len(quoted) == 2, "07b no longer quotes BROAD trial 02's filter errors twice (section 3, summary)"
    for q in quoted:
        np.testing.assert_allclose([float(x) for x in q], t["comp"], atol=0.006,
                                   err_msg="the complementary filter's RMS roll, pitch, heading on BROAD trial 02")


def test_each_sensor_alone_on_broad_trial_02_is_as_the_prose_says():
    t = _table()
    found = re.search(r"the accelerometer alone ([\d.]+)° of roll error, the gyro with the bias from rest ([\d.]+)°",
                      _markdown())
    assert found, "lesson 07 no longer quotes the sensors alone on BROAD trial 02: update this test with the prose"
    np.testing.assert_allclose([float(x) for x in found.groups()], [t["acc"][0], t["gyro_rest"][0]], atol=0.006)


@cache
def _vqf_rows() -> tuple[np.ndarray, np.ndarray]:
    """Section 7's comparison cell on BROAD trial 02: the filter and VQF with its defaults, headings relative."""
    rec, part, cal = _filtered()
    with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        comp = evaluate.on_recording(rec, cal, tau=fusion.TAU, tau_heading=fusion.TAU_HEADING, bias="rest")
        vqf = evaluate.vqf_estimate(rec, cal)
        t = evaluate.rms_table([comp, vqf], rec, part.groups, heading="relative")
    return t[comp.name]["all"], t[vqf.name]["all"]


def test_vqf_with_its_defaults_on_broad_trial_02_is_as_the_summary_says():
    comp, vqf = _vqf_rows()
    assert (vqf < comp).all(), "VQF with its defaults no longer beats the filter on BROAD trial 02"
    found = re.search(r"On BROAD trial 02 \(real.{0,200}?VQF with its defaults beats it: roll ([\d.]+)°, pitch "
                      r"([\d.]+)°, heading ([\d.]+)° RMS against ([\d.]+)°, ([\d.]+)°, ([\d.]+)°", _markdown())
    assert found, "07b no longer quotes VQF with its defaults on BROAD trial 02: update this test with the prose"
    np.testing.assert_allclose([float(x) for x in found.groups()], np.concatenate([vqf, comp]), atol=0.006)
