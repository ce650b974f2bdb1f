"""The real figures quoted in lessons 05 and 06 (BROAD trials 02 and 16) hold: recomputed from the trials.

Each figure is read from the notebook's markdown, so the test fails if the prose and the data disagree.
"""

import contextlib
import io
import re
import warnings
from functools import cache

import numpy as np
from helpers import chosen_trial, markdown

from imu_lab import coverage, evaluate, lessons
from imu_lab import heading as hd
from imu_lab import magnetometer as mag
from imu_lab.lessons import lesson05
from imu_lab.rotations import Rx, Ry

TRIALS = {"02": "02_undisturbed_slow_rotation_B", "16": "16_undisturbed_fast_translation_B"}


def _quoted(name: str, pattern: str) -> tuple[float, ...]:
    """The numbers that ``pattern`` (whitespace-tolerant) captures in notebook ``name``'s markdown."""
    text = markdown(name)
    found = re.search(pattern, text)
    assert found, f"notebooks/{name}.ipynb no longer quotes {pattern!r}: update this test with the prose"
    return tuple(float(x) for x in found.groups())


@cache
def _trial(key: str) -> dict:
    """What lessons 05 and 06 compute on a BROAD trial, as their cells do."""
    rec, part = chosen_trial(TRIALS[key], "the real figures of lessons 05 and 06")
    with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sweep = rec.segment(part.sweep)
        idx, t8, m = evaluate.distinct_samples(sweep)
        check = lesson05.check_sweep(t8, m)
        F = lessons.field_strength(rec, m)
        fit = mag.calibrate_ellipsoid(m, field_uT=F, t=t8)
        half = len(m) // 2
        a, b = (mag.calibrate_ellipsoid(x, F, check="off") for x in (m[:half], m[half:]))
        turns = rec.segment(part.yaw_turns)
        head = {how: evaluate.recording_heading(turns, c, tilt=tilt)
                for how, c, tilt in (("fit", fit, "true"), ("raw", check.as_they_came, "true"), ("none", fit, "none"))}
    i_t, _, m_t = evaluate.distinct_samples(turns)
    phi, theta = lessons.tilt_at(turns, i_t)
    m_h = np.einsum("nij,nj->ni", Ry(theta) @ Rx(phi), fit.apply(m_t))
    horiz = np.hypot(m_h[:, 0], m_h[:, 1])
    h30 = Ry(np.radians(30)) @ fit.h
    return {
        "coverage": 100 * check.coverage.fraction, "gap_x": check.coverage.pole_gap_deg["+x"],
        "halves_uT": float(np.linalg.norm(a.h - b.h)),
        "spread_raw": 100 * coverage.magnitude_spread(m),
        "spread_fit": 100 * coverage.magnitude_spread(fit.apply(m)),
        **{f"rms_{k}": float(np.degrees(hd.rms(r["error"]))) for k, r in head.items()},
        "F_h": float(np.median(horiz)), "dip": float(np.degrees(np.median(np.arctan2(-m_h[:, 2], horiz)))),
        "h": float(np.linalg.norm(fit.h)), "moved_30": float(np.hypot(*(h30 - fit.h)[:2])),
    }


def test_lesson05_coverage_of_broad_02_and_16():
    cov02, gap, cov16 = _quoted("05b_calibration_in_depth",
                                r"On BROAD trial 02 \(slow rotation, real\), the same cells give (\d+) % of the bins "
                                r"covered and the \+x direction missed by (\d+)°; on BROAD trial 16 .*?\) (\d+) %")
    assert (cov02, gap, cov16) == (round(_trial("02")["coverage"]), round(_trial("02")["gap_x"]),
                                   round(_trial("16")["coverage"]))


def test_lesson05_the_halves_of_broad_02_agree():
    (uT,) = _quoted("05b_calibration_in_depth", r"the fits of the two halves of its sweep agree to (\d+\.\d+) µT")
    assert uT == round(_trial("02")["halves_uT"], 2)


def test_lesson05_spread_of_m_on_broad_02_and_16():
    raw02, fit02, raw16, fit16 = _quoted(
        "05b_calibration_in_depth",
        r"gives a spread of \|m\| of (\d+\.\d+) % as the readings came and (\d+\.\d+) % after the fit; "
        r"on BROAD trial 16 .*? the fit makes it worse, (\d+\.\d+) % to (\d+\.\d+) %")
    t02, t16 = _trial("02"), _trial("16")
    assert (raw02, fit02) == (round(t02["spread_raw"], 2), round(t02["spread_fit"], 2))
    assert (raw16, fit16) == (round(t16["spread_raw"], 2), round(t16["spread_fit"], 2)) and fit16 > raw16


def test_lesson06_heading_errors_on_broad_02_and_16():
    fit02, raw02, none02, fit16, raw16 = _quoted(
        "06b_heading_in_depth",
        r"On BROAD trial 02 \(slow rotation, real\), lesson 06's section 3 gives (\d+\.\d+)° RMS with the fit and the "
        r"true tilt \((\d+\.\d+)° with the readings as they came.*?\) and (\d+\.\d+)° without tilt compensation; "
        r"on BROAD trial 16 .*? the fit gives (\d+\.\d+)° against (\d+\.\d+)° with the readings as they came")
    t02, t16 = _trial("02"), _trial("16")
    assert (fit02, raw02, none02) == tuple(round(t02[k], 2) for k in ("rms_fit", "rms_raw", "rms_none"))
    assert (fit16, raw16) == (round(t16["rms_fit"], 2), round(t16["rms_raw"], 2)) and fit16 > raw16


def test_lesson06_offset_and_horizontal_field_of_broad_02():
    h, moved, F_h, dip = _quoted("06b_heading_in_depth",
                                 r"On BROAD trial 02 \(real\) the fitted offset is under (\d+\.\d+) µT "
                                 r"and moves by (\d+\.\d+) µT; its horizontal field, measured on its "
                                 r"turns, is (\d+\.\d+) µT \(dip (\d+\.\d+)°\)")
    t02 = _trial("02")
    assert t02["h"] < h and moved == round(t02["moved_30"], 1)
    assert (F_h, dip) == (round(t02["F_h"], 1), round(t02["dip"], 1))


# --------------------------------------------------------------------------------------
# lesson05.check_sweep on readings made here (no BROAD file needed)
# --------------------------------------------------------------------------------------
def _sphere(n=2000, F=45.0, upright_only=False, seed=0):
    u = np.random.default_rng(seed).normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    if upright_only:
        u = u[u[:, 2] > 0.6]
    return np.arange(len(u)) / 100.0, F * u + [3.0, -2.0, 1.0]


def test_check_sweep_says_when_there_is_no_sweep(capsys):
    t = np.arange(2000) / 100.0
    m = np.array([20.0, -5.0, -40.0]) + np.random.default_rng(1).normal(scale=0.3, size=(2000, 3))
    check = lesson05.check_sweep(t, m)
    out = capsys.readouterr().out
    assert not check.sweep and not check.clean and "No calibration sweep in this recording" in out
    assert "figure-8" in out and "as they came" in out
    assert not check.needs_clean("the glitch experiment") and "this recording has no calibration sweep" in (
        capsys.readouterr().out)


def test_check_sweep_names_poor_coverage_and_a_good_sweep(capsys):
    check = lesson05.check_sweep(*_sphere(upright_only=True))
    assert check.sweep and check.problem and not check.clean
    assert "Poor coverage" in capsys.readouterr().out
    check = lesson05.check_sweep(*_sphere())
    assert check.clean and "A calibration sweep" in capsys.readouterr().out


def test_check_sweep_names_the_span_a_magnet_disturbs(capsys):
    t, m = _sphere(n=6000)
    h = np.array([3.0, -2.0, 1.0])
    m[2000:3000] = h + 1.4 * (m[2000:3000] - h)  # iron near the sensor from 20 s to 30 s: |m| 40 % up
    check = lesson05.check_sweep(t, m)
    out = capsys.readouterr().out
    assert check.spans and not check.clean and "Disturbed: the readings do not fit one ellipsoid" in out
    assert any(t0 < 21.0 and t1 > 29.0 for t0, t1, _ in check.spans)
