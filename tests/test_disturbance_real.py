"""Disturbed spans on real recordings (BROAD): a magnet attached for a while is found, undisturbed trials stay clean.

BROAD trial 33: a magnet rides 2 cm from the IMU from about 40.5 s to 98.5 s (in the raw readings |m| varies by
7 to 11 uT there; from 100 s to 135 s it is steady at 44.8 +/- 0.8 uT). Trials 02, 06 and 21 are undisturbed.
"""

import contextlib
import io
import warnings
from functools import cache
from pathlib import Path

import numpy as np
import pytest

import imu_lab
from imu_lab import coverage, evaluate, lessons
from imu_lab import magnetometer as mag
from imu_lab.lessons import lesson05
from imu_lab.recordings import timing

BROAD = Path(__file__).resolve().parents[1].parent / "shared" / "reference-data" / "broad"
TRIALS = {"02": "02_undisturbed_slow_rotation_B", "06": "06_undisturbed_fast_rotation_A",
          "21": "21_undisturbed_fast_combined", "33": "33_disturbed_attached_magnet_2cm"}


def _path(key: str) -> Path:
    path = BROAD / f"{TRIALS[key]}.mat"
    if not path.exists():
        pytest.skip(f"BROAD trial {TRIALS[key]} is not in ../shared/reference-data/broad, so the real-data checks "
                    "cannot run here")
    return path


@cache
def _whole(key: str):
    """The distinct magnetometer readings of the whole trial, with their times."""
    rec = imu_lab.recordings.read_broad_mat(_path(key))
    idx = timing.distinct_indices(rec.t, rec.mag_rate)
    return rec.t[idx], rec.mag[idx]


@cache
def _lesson_sweep(key: str):
    """What lesson 05 calibrates on: the sweep's distinct readings and times, and the recording as chosen."""
    with contextlib.redirect_stdout(io.StringIO()):
        rec, part = lessons.choose(imu_lab.load_broad(_path(key)))
    _, t, m = evaluate.distinct_samples(rec.segment(part.sweep))
    return t, m, rec


def _share(spans, a: float, b: float) -> float:
    """The fraction of the time from a to b that the spans cover."""
    return sum(max(0.0, min(t1, b) - max(t0, a)) for t0, t1, _ in spans) / (b - a)


def test_the_attached_magnet_is_found_on_the_whole_trial():
    t, m = _whole("33")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", coverage.DisturbanceWarning)
        cal = mag.calibrate_ellipsoid(m, t=t, check="off")
    assert _share(cal.disturbed, 41.0, 98.0) > 0.9, cal.disturbed  # the magnet's time
    assert _share(cal.disturbed, 100.0, 135.0) < 0.05, cal.disturbed  # clean, steady |m|
    assert _share(cal.disturbed, 0.0, 40.0) < 0.05, cal.disturbed  # the opening rest, before the magnet
    clean = (t > 100.0) & (t < 135.0)
    assert coverage.magnitude_spread(cal.apply(m[clean])) < 0.025  # the fit is of the clean field


def test_lesson05_check_sweep_names_the_magnet_and_says_what_it_cannot_tell(capsys):
    t, m, rec = _lesson_sweep("33")
    check = lesson05.check_sweep(t, m, rec)
    out = capsys.readouterr().out
    assert check.reference == "anchor" and check.anchor is not None  # judged against the rest before the sweep
    assert _share(check.spans, 47.0, 98.0) > 0.9, check.spans
    assert _share(check.spans, 100.0, 135.0) < 0.05, check.spans
    assert "Disturbed: the readings do not fit one ellipsoid" in out and "cannot tell" in out
    assert "+23 %" not in out and "+27 %" not in out  # the clean spans the old whole-sweep fit named


def test_without_a_rest_the_warning_does_not_claim_which_field_is_undisturbed():
    t, m, _ = _lesson_sweep("33")
    with pytest.warns(coverage.DisturbanceWarning, match="the readings alone cannot tell"):
        cal = mag.calibrate_ellipsoid(m, t=t, check="off")
    assert cal.reference in ("anchor", "most") and cal.disturbed


@pytest.mark.parametrize("key", ["02", "06", "21"])
def test_undisturbed_trials_have_no_disturbed_span(key, capsys):
    t, m = _whole(key)
    with warnings.catch_warnings():
        warnings.simplefilter("error", coverage.DisturbanceWarning)
        cal = mag.calibrate_ellipsoid(m, t=t, check="off")
    assert cal.disturbed == () and cal.reference == "one"
    t, m, rec = _lesson_sweep(key)
    check = lesson05.check_sweep(t, m, rec)
    assert check.spans == () and "Disturbed" not in capsys.readouterr().out
    assert np.all(check.calm)
