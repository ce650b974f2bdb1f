"""BROAD benchmark: the error metric on synthetic quaternions, and the reproduction of the
paper's published per-trial RMSE by the package's Madgwick and Mahony filters.

Tolerances (stated, and meant to be able to fail):

* metric on synthetic quaternions: 1e-9 deg (it is exact arithmetic);
* reproduction of the published per-trial RMSE: 0.01 deg on each of total, heading and
  inclination (measured: at most 0.0003 deg for Madgwick, 0.003 deg for Mahony; the rest
  is the published runs' single-precision arithmetic against our double precision);
* the TAGP and group averages from the published grids: 1e-9 deg.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from imu_lab import attitude_filters as af
from imu_lab import broad
from imu_lab.validate import IMULabError

BROAD_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "reference-data" / "broad"
PUBLISHED = BROAD_DIR / "published"
TRIALS = ("02_undisturbed_slow_rotation_B", "06_undisturbed_fast_rotation_A", "16_undisturbed_fast_translation_B",
          "21_undisturbed_fast_combined", "25_disturbed_tapping_B", "33_disturbed_attached_magnet_2cm")
needs_broad = pytest.mark.skipif(
    not (PUBLISHED / "results_madgwick.mat").exists(),
    reason="the BROAD trials and published results are not in ../shared/reference-data/broad (the CI clone has "
           "them beside the repository; a user's clone does not)")

REPRO_TOL_DEG = 0.01


# ---------------------------------------------------------------- metric on synthetic quaternions

def _qz(angle):
    return np.array([math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)])


def _qx(angle):
    return np.array([math.cos(angle / 2), math.sin(angle / 2), 0.0, 0.0])


def _mul(p, q):
    pw, px, py, pz = np.moveaxis(np.asarray(p), -1, 0)
    qw, qx, qy, qz = np.moveaxis(np.asarray(q), -1, 0)
    return np.stack([pw * qw - px * qx - py * qy - pz * qz, pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx, pw * qz + px * qy - py * qx + pz * qw], axis=-1)


@pytest.fixture
def q_ref():
    q = np.random.default_rng(7).normal(size=(200, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_heading_only_error_lands_in_the_heading_column(q_ref):
    q_est = _mul(_qz(np.radians(10.0)), q_ref)  # earth-frame rotation about the vertical
    s = broad.score(q_est, q_ref, np.ones(len(q_ref), bool))
    assert s.heading_deg == pytest.approx(10.0, abs=1e-9)
    assert s.total_deg == pytest.approx(10.0, abs=1e-9)
    assert s.inclination_deg == pytest.approx(0.0, abs=1e-6)


def test_tilt_only_error_lands_in_the_inclination_column(q_ref):
    q_est = _mul(_qx(np.radians(4.0)), q_ref)  # earth-frame tilt about a horizontal axis
    s = broad.score(q_est, q_ref, np.ones(len(q_ref), bool))
    assert s.inclination_deg == pytest.approx(4.0, abs=1e-9)
    assert s.total_deg == pytest.approx(4.0, abs=1e-9)
    assert s.heading_deg == pytest.approx(0.0, abs=1e-6)


def test_the_error_is_taken_in_the_earth_frame_not_the_body_frame(q_ref):
    # a body-frame rotation about the body's z axis is not a heading error when the body is tilted
    q_est = _mul(q_ref, _qz(np.radians(10.0)))
    e = broad.errors(q_est, q_ref)
    assert np.degrees(e["total"]) == pytest.approx(10.0, abs=1e-9)
    assert np.degrees(e["inclination"]).max() > 1.0


def test_rmse_sign_of_quaternions_and_known_mix(q_ref):
    n = len(q_ref)
    angles = np.radians(np.where(np.arange(n) % 2 == 0, 1.0, 3.0))
    q_est = np.array([_mul(_qz(a), q) for a, q in zip(angles, q_ref, strict=True)])
    q_est[::3] *= -1  # q and -q are the same attitude
    s = broad.score(q_est, q_ref, np.ones(n, bool))
    assert s.heading_deg == pytest.approx(math.sqrt((1 + 9) / 2), abs=1e-9)
    assert s.samples == n


def test_reference_gaps_are_left_out(q_ref):
    q_est = _mul(_qz(np.radians(2.0)), q_ref)
    q_gap = q_ref.copy()
    q_gap[50:80] = np.nan
    q_est[50:80] = _qx(np.radians(90.0))  # a huge error where the reference is lost: must not count
    s = broad.score(q_est, q_gap, np.ones(len(q_ref), bool))
    assert s.total_deg == pytest.approx(2.0, abs=1e-9)
    assert s.samples == len(q_ref) - 30


def test_only_the_movement_phase_is_scored(q_ref):
    q_est = _mul(_qz(np.radians(5.0)), q_ref)
    movement = np.zeros(len(q_ref), bool)
    movement[20:150] = True
    q_est[~movement] = _mul(_qz(np.radians(60.0)), q_ref[~movement])
    s = broad.score(q_est, q_ref, movement.astype(int))  # 0/1 as in the files
    assert s.heading_deg == pytest.approx(5.0, abs=1e-9)
    assert s.samples == 130


def test_a_6d_filter_is_scored_on_inclination_only(q_ref):
    q_est = _mul(_qz(np.radians(40.0)), _mul(_qx(np.radians(3.0)), q_ref))
    s = broad.score(q_est, q_ref, np.ones(len(q_ref), bool), uses_magnetometer=False)
    assert s.inclination_only and s.total_deg is None and s.heading_deg is None
    assert s.inclination_deg == pytest.approx(3.0, abs=1e-9)
    assert "heading not scored" in str(s)


def test_a_lost_estimate_is_refused_not_skipped(q_ref):
    q_est = q_ref.copy()
    q_est[10] = np.nan
    with pytest.raises(IMULabError, match="not finite"):
        broad.score(q_est, q_ref, np.ones(len(q_ref), bool))


def test_tagp_picks_the_lowest_mean_total():
    params = {"Kp": np.array([0.1, 0.2]), "Ki": np.array([0.0, 0.001, 0.002])}
    a = np.array([[5.0, 4.0, 6.0], [3.0, 9.0, 9.0]])
    b = np.array([[5.0, 4.0, 6.0], [7.0, 1.0, 9.0]])
    best, idx, mean = broad.tagp({"a": a, "b": b}, params)
    assert best == {"Kp": 0.1, "Ki": 0.001} and idx == (0, 1) and mean == 4.0
    best, idx, mean = broad.tagp({"a": a, "b": b}, params, trials=["a"])
    assert idx == (1, 0) and mean == 3.0


# ---------------------------------------------------------------- filters on synthetic data

def test_filters_settle_on_a_level_sensor_facing_north():
    n = 6000
    acc = np.tile([0.0, 0.0, 9.81], (n, 1))
    mag = np.tile([20.0, 0.0, -40.0], (n, 1))  # body x = magnetic north, field pointing down
    gyr = np.zeros((n, 3))
    q_true = np.tile(_qz(np.radians(90.0)), (n, 1))  # body -> ENU: body x to north = +90 deg about up
    start = _mul(_qz(np.radians(90.0)), _mul(_qz(np.radians(20.0)), _qx(np.radians(10.0))))
    # Madgwick's step has the fixed length beta dt, so at rest it chatters about the true
    # attitude by about beta dt (here 0.17 deg); Mahony's correction shrinks with the error
    # (here the heading error decays at about 0.2 /s).
    chatter = np.degrees(2 * 0.3 / 100.0)
    for q, tol in ((af.madgwick(gyr, acc, mag, 100.0, beta=0.3, q0=start), chatter),
                   (af.madgwick(gyr, acc, mag, 100.0, beta=0.3, q0=start, half_field=False), chatter),
                   (af.mahony(gyr, acc, mag, 100.0, Kp=2.0, q0=start), 0.01)):
        assert np.degrees(broad.errors(q[-100:], q_true[-100:])["total"]).max() < tol
    q6 = af.madgwick(gyr, acc, None, 100.0, beta=0.3, q0=start)
    assert np.degrees(broad.errors(q6[-100:], q_true[-100:])["inclination"]).max() < chatter


def test_mahony_integral_term_removes_a_gyro_bias():
    n = 4000
    acc = np.tile([0.0, 0.0, 9.81], (n, 1))
    gyr = np.tile([0.01, -0.02, 0.0], (n, 1))  # rad/s bias on a sensor at rest, level
    q_true = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    tilt = {}
    for ki in (0.0, 0.25):  # Kp = 1, Ki = Kp^2/4: critically damped tilt, time constant 2 s
        q = af.mahony(gyr, acc, None, 100.0, Kp=1.0, Ki=ki, q0=q_true[0])
        tilt[ki] = np.degrees(broad.errors(q[-100:], q_true[-100:])["inclination"]).max()
    assert tilt[0.0] == pytest.approx(np.degrees(math.hypot(0.01, 0.02) / 1.0), rel=0.02)  # |b| / Kp
    assert tilt[0.25] < 0.01


def test_starts_from_accelerometer_and_magnetometer():
    acc, mag = np.array([0.0, 0.0, 9.81]), np.array([0.0, -20.0, -40.0])  # body -y points north
    # the horizontal field lies along -y_B, so the start must take -y_B to north [1, 0, 0]_NWU
    q = np.array(af.triad_start(acc, mag))
    v = _mul(_mul(q, [0.0, 0.0, -1.0, 0.0]), q * [1, -1, -1, -1])[1:]
    assert np.allclose(v, [1.0, 0.0, 0.0], atol=1e-12)
    # the BROAD start equals TRIAD for a level sensor facing +-90 deg
    assert abs(abs(np.dot(af.broad_start(acc, mag), q)) - 1) < 1e-12


# ---------------------------------------------------------------- reproduction of the published results

@pytest.fixture(scope="module")
def published():
    return (broad.published_results(PUBLISHED / "results_madgwick.mat"),
            broad.published_results(PUBLISHED / "results_mahony.mat"))


@pytest.fixture(scope="module")
def trials():
    return {name: broad.read_trial(BROAD_DIR / f"{name}.mat") for name in TRIALS}


def _check(mine: broad.BroadScore, pub: dict, what: str):
    got = mine.as_dict()
    diff = {m: abs(got[m] - float(pub[m])) for m in broad.METRICS}
    assert max(diff.values()) < REPRO_TOL_DEG, (
        f"{what}: ours {[round(got[m], 4) for m in broad.METRICS]} vs published "
        f"{[round(float(pub[m]), 4) for m in broad.METRICS]} (total/heading/inclination deg)")


@needs_broad
@pytest.mark.parametrize("name", TRIALS)
def test_madgwick_reproduces_the_published_per_trial_rmse(name, trials, published):
    (res, params), _ = published
    tr = trials[name]
    for beta in (0.01, 0.05, 0.12, 0.3):
        i = int(np.argmin(np.abs(params["beta"] - beta)))
        q = af.madgwick(tr.gyr, tr.acc, tr.mag, tr.fs, beta=beta)
        _check(broad.score_trial(q, tr), {m: res[name][m][i] for m in broad.METRICS}, f"{name}, beta={beta}")


@needs_broad
@pytest.mark.parametrize("name", TRIALS)
def test_mahony_reproduces_the_published_per_trial_rmse(name, trials, published):
    _, (res, params) = published
    tr = trials[name]
    for kp, ki in ((0.74, 0.0012), (0.1, 0.0), (2.0, 0.002)):
        i = int(np.argmin(np.abs(params["Kp"] - kp)))
        j = int(np.argmin(np.abs(params["Ki"] - ki)))
        q = af.mahony(tr.gyr, tr.acc, tr.mag, tr.fs, Kp=kp, Ki=ki)
        _check(broad.score_trial(q, tr), {m: res[name][m][i, j] for m in broad.METRICS},
               f"{name}, Kp={kp}, Ki={ki}")


@needs_broad
def test_the_reports_equations_are_not_what_was_published(trials, published):
    """With the full-length field reference (the report's equations) Madgwick is a different
    filter: on trial 02 at beta = 0.12 it is off the published total RMSE by more than 0.1 deg."""
    (res, params), _ = published
    tr = trials[TRIALS[0]]
    q = af.madgwick(tr.gyr, tr.acc, tr.mag, tr.fs, beta=0.12, half_field=False)
    pub = res[TRIALS[0]]["total_rmse_deg"][int(np.argmin(np.abs(params["beta"] - 0.12)))]
    assert abs(broad.score_trial(q, tr).total_deg - pub) > 0.1


@needs_broad
def test_a_6d_madgwick_is_scored_on_inclination(trials):
    tr = trials[TRIALS[0]]
    s = broad.score_trial(af.madgwick(tr.gyr, tr.acc, None, tr.fs, beta=0.05), tr, uses_magnetometer=False)
    assert s.inclination_only and s.heading_deg is None
    assert 0.3 < s.inclination_deg < 3.0


@needs_broad
@pytest.mark.parametrize("algo, best, mean", [("madgwick", {"beta": 0.12}, 4.96),
                                               ("mahony", {"Kp": 0.74, "Ki": 0.0012}, 7.49)])
def test_tagp_and_group_means_from_the_published_grids(algo, best, mean):
    per_trial, params = broad.published_results(PUBLISHED / f"results_{algo}.mat")
    assert len(per_trial) == 39
    got, idx, got_mean = broad.tagp({n: r["total_rmse_deg"] for n, r in per_trial.items()}, params)
    summary = json.loads((PUBLISHED / f"results_{algo}_average_rmse.json").read_text())
    assert got == pytest.approx(best) and got_mean == pytest.approx(mean, abs=0.005)  # the README's rounding
    assert got_mean == pytest.approx(summary["groups"]["all_trials"]["tagp_parameters"]["total_rmse_deg"], abs=1e-9)
    assert list(idx) == summary["tagp_parameter_ind"]
    at_tagp = {n: {m: r[m][idx] for m in broad.METRICS} for n, r in per_trial.items()}
    groups = broad.group_means(at_tagp, BROAD_DIR / "trials.json")
    assert groups["all_trials"]["trials"] == 39
    for g, row in summary["groups"].items():
        for m in broad.METRICS:
            assert groups[g][m] == pytest.approx(row["tagp_parameters"][m], abs=1e-9), (g, m)
