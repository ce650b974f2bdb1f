"""The real-data figures quoted in the prose of lessons 00, 01 and 02, recomputed from the BROAD trials.

Each lesson's markdown quotes, beside a figure of the simulated session, the same cell's result on a
named BROAD trial. These tests read the number from the notebook's markdown and recompute it the way
the notebook's cell does, so that the prose and the data cannot drift apart. They need the trials in
``../shared/reference-data/broad/`` and skip with a sentence where that folder is absent.
"""

from __future__ import annotations

import json
import re
import warnings
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

import imu_lab
from imu_lab import drift, gyro, lessons, noise
from imu_lab.lessons import lesson01, lesson02
from imu_lab.rotations import quat_angle

ROOT = Path(__file__).resolve().parents[1]
BROAD = ROOT.parent / "shared" / "reference-data" / "broad"
TRIALS = {"02": "02_undisturbed_slow_rotation_B.mat", "16": "16_undisturbed_fast_translation_B.mat"}

pytestmark = pytest.mark.skipif(not all((BROAD / f).is_file() for f in TRIALS.values()),
                                reason=f"the BROAD trials 02 and 16 are not in {BROAD} (a clone without ../shared)")


@lru_cache(maxsize=2)
def _chosen(trial: str):
    """The trial as the lessons run on it: loaded from its .mat and through lessons.choose."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return lessons.choose(imu_lab.load_broad(str(BROAD / TRIALS[trial])), verbose=False)


def _markdown(name: str) -> str:
    nb = json.loads((ROOT / "notebooks" / name).read_text(encoding="utf-8"))
    return "\n".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown")


def _same(quoted: float, computed: float, text: str) -> None:
    """``quoted`` is ``computed`` at the precision it is written with."""
    decimals = len(text.split(".")[1]) if "." in text else 0
    assert round(computed, decimals) == pytest.approx(quoted, abs=0.51 * 10.0**-decimals), (
        f"the prose says {text}; the data gives {computed:.{decimals + 2}f}")


def _check(text: str, pattern: str, values) -> None:
    match = re.search(pattern, " ".join(text.split()))
    assert match, f"the prose should quote {pattern!r}"
    for written, computed in zip(match.groups(), values, strict=True):
        _same(float(written), float(computed), written)


def test_lesson00_gyro_bias_at_rest_on_trial_02():
    rec, part = _chosen("02")
    w = np.degrees(rec.segment(part.rest).gyr.mean(axis=0))
    k = int(np.argmax(np.abs(w)))
    text = _markdown("00_start_here.ipynb")
    _check(text, r"BROAD trial 02, slow rotation, real, the largest of the three is (\d+\.\d+) deg/s in size",
           [abs(w[k])])
    assert f"on ${'xyz'[k]}$)" in " ".join(text.split())


def test_lesson01_vertical_errors_on_trials_02_and_16():
    text = _markdown("01_tilt_from_gravity.ipynb")
    rec, part = _chosen("02")
    v = lesson01.vertical_errors(rec.segment(part.tilts))
    rms = {k: float(np.sqrt(np.mean(x**2))) for k, x in v.items()}
    _check(text, r"BROAD trial 02 \(slow rotation, real, segment `movement`.*?the exact form's vertical off by "
                 r"(\d+\.\d+)° RMS, the course form's by (\d+\.\d+)° RMS", [rms["exact"], rms["course"]])
    rec, part = _chosen("16")
    v = lesson01.vertical_errors(rec.segment(part.tilts))
    _check(text, r"BROAD trial 16 \(fast translation, real\) the exact form's vertical is off by (\d+\.\d+)° RMS",
           [float(np.sqrt(np.mean(v["exact"] ** 2)))])


def _drift_cells(rec, part):
    """Lesson 02's bias and drift cells (``lesson02.show_attitude_drift``) on ``rec``: the raw and corrected errors
    and the held-still range."""
    from scipy import stats

    rest = rec.segment(part.rest)
    t_rest = rest.t[-1]
    err_raw = np.degrees(quat_angle(gyro.integrate_quat(rec.gyr, rec.t, rec.ref_quat[0]), rec.ref_quat))
    found = drift.detect_stationary(rec.gyr, rec.acc, rec.t)
    est = drift.estimate_bias(rec.gyr, drift.segments_mask(rec.t, found.segments[:1]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        N_gyr = lessons.noise_density(rec, part)
    per_axis = drift.total_drift(rec.duration, est.stderr, N_gyr)
    lo, hi = np.degrees(np.sqrt(np.mean(per_axis**2)) * stats.chi(3).ppf([0.05, 0.95]))
    q_cor = gyro.integrate_quat(drift.remove_bias(rec.gyr, est.bias), rec.t, rec.ref_quat[0])
    err_cor = np.degrees(quat_angle(q_cor, rec.ref_quat))
    return {"rest_s": t_rest - rec.t[0], "raw_rest": err_raw[rec.t <= t_rest][-1], "raw_end": err_raw[-1],
            "bias_max": float(np.max(np.abs(np.degrees(rest.gyr.mean(axis=0))))), "cor_end": err_cor[-1],
            "lo": lo, "hi": hi, "est": est}


def test_lesson02_drift_on_trial_02(capsys):
    rec, part = _chosen("02")
    d = _drift_cells(rec, part)
    text = _markdown("02_gyro_integration_and_drift.ipynb")
    said = lesson02.say_beyond_held_still(rec, part, d["est"].bias, d["cor_end"], d["hi"])
    assert said is not None, "the observed drift on trial 02 should lie above the held-still range, as the prose says"
    _check(text, r"On BROAD trial 02 \(slow rotation, real\) the same cell leaves (\d+\.\d+)° after (\d+) s with the "
                 r"bias removed, far above the (\d+\.\d+)° to (\d+\.\d+)° predicted for a sensor held still: the trial "
                 r"turns the body through (\d+)° in all",
           [d["cor_end"], rec.duration, d["lo"], d["hi"], said["turned_deg"]])
    assert d["cor_end"] > 3 * d["hi"], "'far above' should still hold"


def test_lesson02_noise_at_rest_on_trial_02():
    rec, part = _chosen("02")
    quiet = lesson02.quiet_rest(rec.segment(part.rest), verbose=False)
    f, P = noise.psd(quiet.gyr, quiet.fs, seconds=1.0)
    dens = np.round(np.degrees(noise.density_from_psd(f, P)), 4)
    std = np.round(np.degrees(quiet.gyr.std(axis=0)), 3)
    text = _markdown("02b_allan_deviation.ipynb")  # the spectrum at rest is in the going-further notebook
    _check(text, r"On BROAD trial 02 \(slow rotation, real\) the same cell gives a density of (\d+\.\d+) to (\d+\.\d+) "
                 r"°/s/√Hz and a standard deviation of (\d+\.\d+) to (\d+\.\d+) °/s",
           [dens.min(), dens.max(), std.min(), std.max()])
