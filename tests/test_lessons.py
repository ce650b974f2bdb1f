"""Lessons on any recording: the parts and stand-ins, the reference-derived truths, and lessons run end to end.

The fixtures are written here: a short simulated session stored in BROAD's MATLAB structure (its
reference turned to ENU, with NaN rows where "the cameras lost the body") and the same session as a
phyphox export. No test reads the shared reference data or writes into notebooks/ or data/.
"""

import math
from pathlib import Path

import nbformat
import numpy as np
import pytest
import scipy.io

import imu_lab
from imu_lab import IMULabError, lessons
from imu_lab.lessons import lesson03
from imu_lab.recordings import datasets, phyphox
from imu_lab.recordings.simulate import BERLIN, ICM20948, figure8, moves, pose, script_poses, simulate_script
from imu_lab.rotations import quat_angle, quat_from_rotvec, quat_multiply, quat_to_euler
from tools import classroom

FS = 2000 / 7  # BROAD's rate
NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"
Q_NWU_TO_ENU = np.array([math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)])  # q_z(+90 deg)


def _script():
    level = pose()
    segs = [moves("rest", level, [(8.0, level)])]
    segs.append(moves("tilt", level, [(2.0, pose(roll_deg=25)), (1.0, pose(pitch_deg=-20, x=0.5)), (2.0, level)]))
    segs.append(figure8("sweep", segs[-1].end, duration=24.0))
    segs.append(moves("still", segs[-1].end, [(6.0, segs[-1].end)]))
    return segs


@pytest.fixture(scope="module")
def session():
    """A simulated 43 s session at BROAD's rate: rest, tilts and a slide, a figure-8 sweep, rest."""
    return simulate_script(_script(), seed=4, fs=FS, name="fixture session")


@pytest.fixture(scope="module")
def broad_file(session, tmp_path_factory):
    """The session in BROAD's structure: ENU reference with a lost start and one short gap."""
    t = session.t
    q = quat_multiply(Q_NWU_TO_ENU, session.ref_quat)
    q[: int(0.5 * FS)] = np.nan  # the first half second without the reference
    q[5000:5010] = np.nan  # 35 ms lost in the middle
    p = script_poses(_script(), t)[0][:, 3:]
    pos = np.column_stack([-p[:, 1], p[:, 0], p[:, 2]])  # NWU -> ENU
    moving = (t > 8.0) & (t < 37.0)
    info = "Berlin Robust Orientation Estimation Assessment Dataset (BROAD)\n\nTrial: 99_fixture\nmade by the tests\n"
    path = tmp_path_factory.mktemp("broad") / "99_fixture.mat"
    scipy.io.savemat(path, {"imu_gyr": session.gyr, "imu_acc": session.acc, "imu_mag": session.mag,
                            "opt_quat": q, "opt_pos": pos, "sampling_rate": np.array([[FS]]),
                            "movement": moving[:, None], "info": np.array([info])})
    return path


@pytest.fixture(scope="module")
def phone_file(session, tmp_path_factory):
    return phyphox.write_phyphox_export(session, tmp_path_factory.mktemp("phone") / "phone.zip",
                                        rates={"acc": 200.0, "gyr": 100.0, "mag": 50.0},
                                        offsets={"acc": 0.002, "gyr": 0.011, "mag": 0.007})


@pytest.fixture(scope="module")
def course():
    return imu_lab.course_recording()


# --------------------------------------------------------------------------------------
# Parts and stand-ins
# --------------------------------------------------------------------------------------
def test_course_recording_keeps_its_own_segments_and_prints_nothing(course, capsys):
    rec, part = lessons.choose(course)
    assert capsys.readouterr().out == ""
    assert (part.rest, part.tilts, part.accelerating, part.yaw_turns, part.sweep, part.rest_end) == (
        "rest", "tilts", "accelerating", "yaw_turns", "figure8", "rest_end")
    assert part.truth and part.scripted and part.simulated and part.standins == ()
    assert part.groups == imu_lab.evaluate.GROUPS
    assert rec.segments == course.segments and rec.label == course.label
    np.testing.assert_array_equal(rec.gyr, course.gyr)
    np.testing.assert_array_equal(rec.ref_quat, course.ref_quat)
    assert set(rec.extras) == set(course.extras)


def test_choose_leaves_the_callers_recording_alone(session):
    before = dict(session.segments), set(session.extras)
    lessons.choose(session, verbose=False)
    assert (dict(session.segments), set(session.extras)) == before


def test_broad_structure_gets_movement_stand_ins_and_a_cropped_reference(broad_file, session, capsys):
    rec, part = lessons.choose(datasets.read_broad_mat(broad_file))
    out = capsys.readouterr().out
    assert (part.rest, part.rest_end) == ("rest", "rest_end")
    assert {part.tilts, part.accelerating, part.yaw_turns, part.sweep} == {"movement"}
    assert part.truth and not part.scripted and not part.simulated
    assert out.count("segment 'movement' stands in") == 4
    assert "reference: missing in" in out and "10 rows in gaps under 0.1 s filled by slerp" in out
    # cut to the rows with a reference: it starts where the reference does, and has no NaN left
    assert rec.t[0] == pytest.approx(int(0.5 * FS) / FS)
    assert np.all(np.isfinite(rec.ref_quat))
    # the slerp-filled gap is close to the truth (a smooth motion over 35 ms)
    k = np.searchsorted(rec.t, session.t[5000:5010])
    assert np.degrees(quat_angle(rec.ref_quat[k], session.ref_quat[5000:5010])).max() < 0.05


def test_broad_derived_truths_match_the_simulators(broad_file, session):
    rec, part = lessons.choose(datasets.read_broad_mat(broad_file), verbose=False)
    k = np.searchsorted(session.t, rec.t)
    moving = (rec.t > rec.segments["movement"][0] + 1) & (rec.t < rec.segments["movement"][1] - 1)
    w_err = (rec.extras["true_gyr"] - session.extras["true_gyr"][k])[moving]
    w_rms = np.sqrt(np.mean(session.extras["true_gyr"][k][moving] ** 2))
    assert np.sqrt(np.mean(w_err**2)) < 0.01 * w_rms  # the 20 Hz smoothing keeps this smooth motion
    a_err = (rec.extras["lin_acc"] - session.extras["lin_acc"][k])[moving]
    assert np.abs(session.extras["lin_acc"]).max() > 2.5  # m/s^2: the slide
    assert np.sqrt(np.mean(a_err**2)) < 0.05


def test_phone_export_stands_in_the_whole_recording_and_has_no_truth(phone_file, capsys):
    rec, part = lessons.choose(phyphox.load_phyphox(phone_file))
    out = capsys.readouterr().out
    assert part.rest == "rest" and {part.tilts, part.accelerating, part.yaw_turns, part.sweep} == {"all"}
    assert rec.segments["all"] == (rec.t[0], rec.t[-1])
    assert part.rest_end == "still_end" and rec.segments["still_end"][1] == pytest.approx(rec.t[-1])
    assert rec.segments["still_end"][0] == pytest.approx(37.0, abs=0.5)  # the closing 6 s still
    assert not part.truth and not part.scripted and part.simulated
    assert out.count("the whole recording stands in (segment 'all')") == 4
    assert "ground truth: none" in out
    assert part.compare("the errors") is False
    assert capsys.readouterr().out == "No ground truth in this recording (rec.ref_quat is None): the errors skipped.\n"
    assert part.scripted_only("the three turns") is False
    assert capsys.readouterr().out.startswith("Skipped: the three turns, a part of the simulated course session")


def test_a_recording_that_starts_moving_is_refused(session):
    moving = session.between(9.0, 30.0)
    moving.segments = {}
    with pytest.raises(IMULabError, match="no rest at its start"):
        lessons.choose(moving)


def test_the_opening_still_stretch_stands_in_for_a_missing_rest(session, capsys):
    rec = session.between(session.t[0], 20.0)
    rec.segments = {}
    rec, part = lessons.choose(rec)
    assert part.rest == "still"
    a, b = rec.segments["still"]
    assert a == pytest.approx(0.0) and b == pytest.approx(8.0, abs=0.3)
    assert "the still stretch found from 0.0 s" in capsys.readouterr().out


def test_the_rest_is_cut_where_the_gyro_or_the_field_leaves_its_level(session, capsys):
    from imu_lab.lessons import lesson02

    rec = session.between(session.t[0], 20.0)
    rec.segments = {"rest": (0.0, 7.5)}
    gyr, mag = rec.gyr.copy(), rec.mag.copy()
    edge = rec.t > 7.45  # a jolt too short for the smoothed still-detection: 3 deg/s about x in the last 0.05 s
    gyr[edge, 0] += np.radians(3.0)
    rec.gyr = gyr
    rec, part = lessons.choose(rec)
    a, b = rec.segments[part.rest]
    assert a == pytest.approx(0.0) and 7.2 < b < 7.45
    assert "holds motion at its end" in capsys.readouterr().out
    lesson02.quiet_rest(rec.segment(part.rest))  # every lesson gets the cut rest: nothing more to cut
    assert "holds the edge of a motion" not in capsys.readouterr().out

    rec = session.between(session.t[0], 20.0)
    rec.segments = {"rest": (0.0, 7.5)}
    magnet = rec.t > 6.0  # a magnet brought near the still sensor: |m| halves, the gyro sees nothing
    mag[magnet] *= np.clip(1.0 - (rec.t[magnet] - 6.0) / 3.0, 0.5, 1.0)[:, None]  # over 1.5 s, then held
    rec.mag = mag
    rec, part = lessons.choose(rec)
    a, b = rec.segments[part.rest]
    assert 5.8 < b < 6.2
    assert "change of the magnetic field" in capsys.readouterr().out


# --------------------------------------------------------------------------------------
# Reference-derived rates and accelerations
# --------------------------------------------------------------------------------------
def test_reference_rates_agree_with_the_simulators_true_body_rate(course):
    w = lessons.reference_rates(course.t, course.ref_quat, smooth_hz=None)
    err = w - course.extras["true_gyr"]
    assert np.abs(err).max() < 1e-4  # rad/s: central differences of a smooth motion at 200 Hz
    smooth = lessons.reference_rates(course.t, course.ref_quat) - course.extras["true_gyr"]
    assert np.sqrt(np.mean(smooth**2)) < 5e-4  # the smoothing leaves this motion nearly untouched
    alpha = lesson03.true_angular_acceleration(course)
    rebuilt = np.gradient(w, course.t, axis=0)
    assert np.sqrt(np.mean((rebuilt - alpha) ** 2)) < 0.01 * np.sqrt(np.mean(alpha**2))


def test_reference_rates_of_a_constant_spin_are_exact_and_gaps_stay_local():
    t = np.arange(400) / 100.0
    omega = np.array([0.3, -1.2, 2.0])  # rad/s, body axes
    q0 = np.array([0.9, 0.1, -0.3, 0.2]) / np.linalg.norm([0.9, 0.1, -0.3, 0.2])
    q = quat_multiply(q0, quat_from_rotvec(omega * t[:, None]))
    np.testing.assert_allclose(lessons.reference_rates(t, q, None), np.tile(omega, (400, 1)), atol=1e-9)
    q[100:103] = np.nan
    w = lessons.reference_rates(t, q, None)
    bad = ~np.all(np.isfinite(w), axis=1)
    np.testing.assert_array_equal(np.flatnonzero(bad), np.arange(99, 104))  # the gap and one row either side
    w_s = lessons.reference_rates(t, q)  # smoothed run by run: a constant stays constant
    np.testing.assert_allclose(w_s[~bad], np.tile(omega, (400 - 5, 1)), atol=1e-6)


def test_linear_acceleration_is_the_second_derivative_and_bridges_only_short_gaps():
    t = np.arange(1000) / 100.0
    pos = np.column_stack([0.1 * t**3, np.sin(t), np.full_like(t, 2.0)])
    acc = lessons.linear_acceleration(t, pos)
    np.testing.assert_allclose(acc[:, 0], 0.6 * t, atol=1e-9)  # a cubic is fitted exactly
    inner = slice(20, -20)
    np.testing.assert_allclose(acc[inner, 1], -np.sin(t[inner]), atol=2e-3)
    pos[500:505] = np.nan  # 50 ms: bridged
    pos[700:740] = np.nan  # 0.4 s: left out
    acc = lessons.linear_acceleration(t, pos)
    assert np.all(np.isfinite(acc[:700])) and np.all(np.isnan(acc[700:740])) and np.all(np.isfinite(acc[740:]))
    away = np.r_[0:480, 525:690]  # beyond half a window (0.1 s) from the bridged gap
    np.testing.assert_allclose(acc[away, 0], 0.6 * t[away], atol=1e-6)


def test_fill_reference_gaps_slerps_short_gaps_only():
    t = np.arange(200) / 100.0
    q = quat_from_rotvec(np.outer(t, [0.0, 0.0, 1.0]))  # 1 rad/s about z
    lost = q.copy()
    lost[50:55] = np.nan  # 50 ms
    lost[120:140] = np.nan  # 0.2 s
    filled = lessons.fill_reference_gaps(t, lost)
    np.testing.assert_allclose(filled[50:55], q[50:55], atol=1e-12)  # slerp of a constant spin is exact
    assert np.all(np.isnan(filled[120:140]))


# --------------------------------------------------------------------------------------
# What a real recording does not come with
# --------------------------------------------------------------------------------------
def test_sensor_figures_from_the_datasheet_or_measured(broad_file, course, capsys):
    _, part_c = lessons.choose(course)
    assert lessons.noise_density(course, part_c) == ICM20948.gyro.noise_density
    assert lessons.field_strength(course) == BERLIN.total_uT
    h, S = lessons.true_distortion(course, None, 50.0)
    np.testing.assert_array_equal(h, ICM20948.mag.h)
    assert capsys.readouterr().out == ""
    rec, part = lessons.choose(datasets.read_broad_mat(broad_file), verbose=False)
    # the fixture's sensor is the simulated ICM-20948, so what is measured must come back near its datasheet
    assert lessons.noise_density(rec, part) == pytest.approx(ICM20948.gyro.noise_density, rel=0.15)
    assert lessons.noise_density(rec, part, "acc") == pytest.approx(ICM20948.accel.noise_density, rel=0.15)
    _, _, m = imu_lab.evaluate.distinct_samples(rec.segment(part.sweep))
    F = lessons.field_strength(rec, m)
    assert F == pytest.approx(BERLIN.total_uT, rel=0.06)  # soft iron of a few percent
    h, S = lessons.true_distortion(rec, m, F)
    np.testing.assert_allclose(h, ICM20948.mag.h, atol=0.5)
    out = capsys.readouterr().out
    assert "measured at rest" in out and "sphere fitted" in out and "stands in" in out


def test_tilt_and_z_up_from_the_reference_or_the_accelerometer(session, phone_file, capsys):
    still = session.segment("rest")
    phi, theta = lessons.tilt_at(still)
    np.testing.assert_allclose(np.column_stack([phi, theta]), np.column_stack(quat_to_euler(still.ref_quat)[:2]))
    phone, _ = lessons.choose(phyphox.load_phyphox(phone_file), verbose=False)
    capsys.readouterr()
    phi_a, theta_a = lessons.tilt_at(phone.segment("rest"))
    assert np.degrees(np.abs(np.r_[phi_a.mean(), theta_a.mean()])).max() < 1.5  # level, up to the sensor bias
    assert lessons.z_up(phone.segment("rest")).mean() == pytest.approx(1.0, abs=1e-3)
    assert capsys.readouterr().out.count("stands in") == 2


def test_bias_lab_is_the_scripted_stretch_or_the_rest(course, phone_file, capsys):
    rec, part = lessons.choose(course)
    lab, yaw = lessons.bias_lab(rec, part)
    assert (lab.t[0], lab.t[-1]) == (49.0, 81.0)
    assert np.degrees(yaw[-1] - yaw[0]) == pytest.approx(360.0, abs=0.5)  # the level turn
    assert capsys.readouterr().out == ""
    phone, part = lessons.choose(phyphox.load_phyphox(phone_file), verbose=False)
    lab, yaw = lessons.bias_lab(phone, part)
    assert lab.t[-1] == pytest.approx(phone.segments["rest"][1]) and not yaw.any()
    assert "stands in" in capsys.readouterr().out


def test_peak_speed_and_the_simulator_calibration(course, phone_file, capsys):
    rec, part = lessons.choose(course)
    assert lessons.peak_speed(rec.segment(part.accelerating)) == pytest.approx(1.31, abs=0.005)  # lesson 07
    phone, _ = lessons.choose(phyphox.load_phyphox(phone_file), verbose=False)
    capsys.readouterr()
    assert lessons.peak_speed(phone) is None
    assert "no extras['lin_acc']" in capsys.readouterr().out
    cal = imu_lab.magnetometer.calibrate_ellipsoid(imu_lab.evaluate.distinct_samples(course)[2], 50.0)
    assert lessons.simulator_calibration(course, cal) is cal
    real = imu_lab.Recording(t=course.t, acc=course.acc, gyr=course.gyr, mag=course.mag, name="real")
    exact = lessons.simulator_calibration(real, cal)
    np.testing.assert_allclose(exact.h, ICM20948.mag.h)
    np.testing.assert_allclose(exact.S @ ICM20948.mag.D, np.eye(3), atol=1e-12)


def test_choose_refuses_what_is_not_a_recording():
    with pytest.raises(IMULabError, match="imu_lab.Recording"):
        lessons.choose(np.zeros((10, 3)))


# --------------------------------------------------------------------------------------
# Lessons run end to end on the two kinds of recording
# --------------------------------------------------------------------------------------
LESSONS = ("01_tilt_from_gravity", "02_gyro_integration_and_drift", "04_angular_acceleration",
           "05_magnetometer_calibration")


@pytest.mark.parametrize("kind", ["broad", "phone"])
@pytest.mark.parametrize("name", LESSONS)
def test_lesson_runs_on_another_recording(name, kind, broad_file, phone_file, tmp_path):
    load = (f"imu_lab.recordings.datasets.read_broad_mat({str(broad_file)!r})" if kind == "broad"
            else f"imu_lab.load_phyphox({str(phone_file)!r})")
    nb = nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4)
    choosers = [c for c in nb.cells if c.cell_type == "code" and "imu_lab.course_recording()" in c.source]
    assert len(choosers) == 1, "a lesson chooses its recording in one cell"
    choosers[0].source = choosers[0].source.replace("imu_lab.course_recording()", load, 1)
    nb, _, error = classroom.execute(nb, tmp_path, timeout=120)
    assert error == "", f"{name} stops with an error on the {kind} recording:\n{error[-1500:]}"
    text = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    if kind == "broad":
        assert "segment 'movement' stands in" in text and "derived from the reference attitude" in text
    else:
        assert "ground truth: none (rec.ref_quat is None)" in text and "the whole recording stands in" in text
