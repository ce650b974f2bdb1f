"""Bad input and edge cases: every one gets a message that names the problem and the fix.

Each test asserts the error (or warning) class and the key words of its message: what is
wrong and what to do. Files are written in tmp_path only.
"""

import contextlib
import inspect
import os
import tracemalloc
import warnings

import numpy as np
import pytest
from helpers import fibonacci_sphere

import imu_lab
from imu_lab import G, IMULabError, Recording, coverage, evaluate, tilt
from imu_lab import heading as hd
from imu_lab import magnetometer as mg
from imu_lab import rotations as rot
from imu_lab.conventions import wrap_angle
from imu_lab.recordings import files, phyphox, tables, timing
from imu_lab.recordings.simulate import simulate_course, simulate_stationary

D = np.radians
N = 400
FS = 200.0
T = np.arange(N) / FS
ACC = np.column_stack([0.3 * np.sin(2 * np.pi * T), 0.1 * T, np.full(N, G)])  # m/s^2
GYR = np.column_stack([0.2 * np.cos(2 * np.pi * T), np.zeros(N), 0.5 * T])  # rad/s
MAG = np.column_stack([20.0 + np.floor(20 * T), np.full(N, -3.0), np.full(N, -40.0)])  # uT, changes at 20 Hz
COLS = {"t": "t", "acc": ["ax", "ay", "az"], "gyr": ["gx", "gy", "gz"], "mag": ["mx", "my", "mz"]}
HEAD = ["t", "ax", "ay", "az", "gx", "gy", "gz", "mx", "my", "mz"]


def table(t=T, acc=ACC, gyr=GYR, mag=MAG):
    return np.column_stack([t, acc, gyr, mag])


def write_csv(path, rows, sep=",", decimal=".", head=HEAD, encoding="utf-8", bom=b""):
    """A logger's CSV: blank fields for NaN, 'inf' for infinity, numbers with 10 significant digits."""
    def cell(v):
        if np.isnan(v):
            return ""
        return f"{v:.10g}".replace(".", decimal)

    lines = [sep.join(head)] + [sep.join(cell(v) for v in r) for r in rows]
    path.write_bytes(bom + ("\n".join(lines) + "\n").encode(encoding))
    return path


@contextlib.contextmanager
def quiet():
    """A context in which any warning is an error (the notebooks' cells must stay free of them)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


# =====================================================================================
# Loaders and the recording type
# =====================================================================================
# --- missing or misnamed columns ----------------------------------------------------------
def test_a_misnamed_column_is_named_with_the_columns_the_file_has(tmp_path):
    path = write_csv(tmp_path / "log.csv", table())
    with pytest.raises(IMULabError, match=r"log\.csv: no column 'wz'; the columns are 't', 'ax', 'ay', 'az', 'gx'"):
        files.load_csv(path, {**COLS, "gyr": ["gx", "gy", "wz"]})
    with pytest.raises(IMULabError, match=r"no column 'time'; the columns are 't'"):
        files.load_csv(path, {**COLS, "t": "time"})


def test_a_missing_channel_or_a_short_mapping_is_named(tmp_path):
    path = write_csv(tmp_path / "log.csv", table())
    with pytest.raises(IMULabError, match=r"must name the accelerometer \('acc'\) columns; the gyroscope \('gyr'\)"):
        files.load_csv(path, {"t": "t", "gyr": ["gx", "gy", "gz"]})
    with pytest.raises(IMULabError, match=r"columns\['acc'\] must list 3 columns \(x, y, z\)"):
        files.load_csv(path, {**COLS, "acc": ["ax", "ay"]})
    with pytest.raises(IMULabError, match=r"column index 12 is out of range \(the file has 10 columns, 0-based\)"):
        files.load_csv(path, {**COLS, "acc": [1, 2, 12]})
    with pytest.raises(IMULabError, match=r"unknown channels \['accel'\].*use t, acc, gyr, mag, ref_quat"):
        files.load_csv(path, {**COLS, "accel": ["ax", "ay", "az"]})


def test_a_column_of_no_numbers_is_named(tmp_path):
    rows = table()
    rows[:, 7:] = np.nan
    path = write_csv(tmp_path / "log.csv", rows)
    with pytest.raises(IMULabError, match=r"magnetometer columns hold no numbers on any row; check the column mapping"):
        files.load_csv(path, COLS)


def test_a_file_without_a_header_names_the_fix(tmp_path):
    path = tmp_path / "bare.csv"
    path.write_text("\n".join(",".join(f"{v:.6g}" for v in r) for r in table()) + "\n")
    with pytest.raises(IMULabError, match=r"no column 'ax'; the columns are none \(the file has no header line: "
                                          r"use 0-based indices\)"):
        files.load_csv(path, COLS)
    rec = files.load_csv(path, {"t": 0, "acc": [1, 2, 3], "gyr": [4, 5, 6]})
    assert len(rec) == N


def test_phyphox_export_without_a_sensor_says_how_to_record_it(tmp_path):
    rec = Recording(t=T, acc=ACC, gyr=GYR, name="x")
    folder = phyphox.write_phyphox_export(rec, tmp_path / "export")
    (folder / "Accelerometer.csv").unlink()  # (without a gyroscope an export loads, with gyr=None)
    with pytest.raises(IMULabError, match=r"has no accelerometer \(sensors found: gyroscope.*"
                                          r"tick Accelerometer, Gyroscope and Magnetometer"):
        phyphox.load_phyphox(folder)


# --- unsorted or duplicate timestamps ------------------------------------------------------
@pytest.mark.parametrize("kind", ["unsorted", "duplicate"])
def test_time_that_steps_back_or_repeats_is_refused_with_the_row(tmp_path, kind):
    rows = table()
    if kind == "unsorted":
        rows[[10, 11]] = rows[[11, 10]]
    else:
        rows[11, 0] = rows[10, 0]
    path = write_csv(tmp_path / "log.csv", rows)
    for fs in (None, 100.0):  # the same check with and without resampling
        with pytest.raises(IMULabError, match=r"time column must increase from row to row, but row 12 of the data "
                                              r"\(t = 0\.0(55|5)\) follows row 11 .*Sort the rows by time and "
                                              r"remove repeated ones"):
            files.load_csv(path, COLS, fs=fs)


def test_recording_refuses_time_that_steps_back_or_repeats():
    acc, gyr = np.tile([0.0, 0.0, G], (4, 1)), np.zeros((4, 3))
    with pytest.raises(IMULabError, match=r"strictly increasing, but t\[2\] = 1\.0 follows t\[1\] = 2\.0 "
                                          r"\(time steps back at 1 place\(s\)\); sort the samples by time"):
        Recording(t=[0.0, 2.0, 1.0, 3.0], acc=acc, gyr=gyr)
    with pytest.raises(IMULabError, match=r"t\[2\] = 1\.0 follows t\[1\] = 1\.0 \(time repeats .*drop duplicate"):
        Recording(t=[0.0, 1.0, 1.0, 3.0], acc=acc, gyr=gyr)


def test_phyphox_sorts_its_time_stamps_and_drops_repeated_ones(tmp_path):
    rec = Recording(t=T, acc=ACC, gyr=GYR, name="x")
    folder = phyphox.write_phyphox_export(rec, tmp_path / "export")
    ref = phyphox.load_phyphox(folder)
    lines = (folder / "Gyroscope.csv").read_text().splitlines()
    body = lines[1:]
    shuffled = [lines[0], *body[::2], *body[1::2], *body[5:9]]  # out of order, and four rows twice
    (folder / "Gyroscope.csv").write_text("\n".join(shuffled) + "\n")
    again = phyphox.load_phyphox(folder)
    np.testing.assert_array_equal(again.gyr, ref.gyr)
    np.testing.assert_array_equal(again.t, ref.t)


# --- NaN and inf ----------------------------------------------------------------------------
def test_blank_readings_are_filled_and_counted_in_the_provenance(tmp_path):
    rows = table()
    rows[50, 1:4] = np.nan  # one accelerometer reading lost
    rows[51, 0] = np.nan  # one row without a time
    path = write_csv(tmp_path / "log.csv", rows)
    rec = files.load_csv(path, COLS)
    assert "1 rows without a time dropped" in rec.provenance
    assert "1 blank accelerometer readings interpolated linearly in time" in rec.provenance
    assert len(rec) == N - 1 and np.all(np.isfinite(rec.acc))
    # the lost reading is on the straight line between its neighbours in time (rows 49 and 52)
    np.testing.assert_allclose(rec.acc[50], ACC[49] + (ACC[52] - ACC[49]) / 3, atol=1e-9)
    np.testing.assert_allclose(rec.acc[50, 1:], ACC[50, 1:], atol=1e-9)  # exact where the signal is a line


def test_blank_rows_keep_their_time_without_a_time_column(tmp_path):
    rows = table()
    rows[0, 1:4] = np.nan  # the first accelerometer reading is missing: that row is dropped ...
    rows[100, 1:4] = np.nan  # ... a missing one inside is filled, and no later sample moves in time
    path = write_csv(tmp_path / "log.csv", rows)
    rec = files.load_csv(path, {k: v for k, v in COLS.items() if k != "t"}, fs=FS)
    assert len(rec) == N - 1 and rec.t[0] == 0.0
    np.testing.assert_allclose(rec.gyr, GYR[1:], atol=1e-12)  # row k of the file is still at k / fs
    np.testing.assert_allclose(rec.t, T[1:] - T[1], atol=1e-12)
    assert "1 rows before the first or after the last reading of a sensor dropped" in rec.provenance


def test_infinite_values_are_refused_with_the_row(tmp_path):
    rows = table()
    rows[5, 3] = np.inf
    path = write_csv(tmp_path / "log.csv", rows)
    with pytest.raises(IMULabError, match=r"accelerometer column\(s\) hold 1 infinite value\(s\) \(first in row 6 of "
                                          r"the data\); a sensor never reads infinity.*Correct those rows"):
        files.load_csv(path, COLS)


def test_phyphox_refuses_infinite_values(tmp_path):
    rec = Recording(t=T, acc=ACC, gyr=GYR, name="x")
    folder = phyphox.write_phyphox_export(rec, tmp_path / "export")
    lines = (folder / "Accelerometer.csv").read_text().splitlines()
    lines[3] = ",".join(lines[3].split(",")[:3] + ["Infinity"])
    (folder / "Accelerometer.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(IMULabError, match=r"Accelerometer\.csv: 1 infinite value\(s\) \(first in row 3 of the data\)"
                                          r".*export the experiment again"):
        phyphox.load_phyphox(folder)


def test_recording_refuses_nan_and_inf_outside_the_reference():
    t = np.arange(10) / 10
    acc = np.tile([0.0, 0.0, G], (10, 1))
    acc[3, 1] = np.nan
    with pytest.raises(IMULabError, match=r"acc has NaN or inf values; only the reference \(ref_quat\) may have gaps: "
                                          r"drop or interpolate"):
        Recording(t=t, acc=acc, gyr=np.zeros((10, 3)))
    with pytest.raises(IMULabError, match=r"time has NaN or inf values; drop those samples"):
        Recording(t=np.r_[t[:9], np.inf], acc=np.tile([0.0, 0.0, G], (10, 1)), gyr=np.zeros((10, 3)))
    q = np.tile([1.0, 0.0, 0.0, 0.0], (10, 1))
    q[4] = np.nan  # a lost reference is allowed
    assert np.isnan(Recording(t=t, acc=np.tile([0.0, 0.0, G], (10, 1)), gyr=np.zeros((10, 3)), ref_quat=q)
                    .ref_quat[4]).all()


@pytest.mark.parametrize(
    ("fn", "arg"),
    [
        (tilt.tilt_exact, [0.0, np.nan, G]),
        (tilt.tilt_course, [0.0, np.inf, G]),
        (hd.heading, [20.0, np.nan, -40.0]),
        (hd.tilt_correct, [20.0, np.nan, -40.0]),
        (mg.calibrate_ellipsoid, np.r_[50 * np.eye(3), -50 * np.eye(3), [[np.nan, 0.0, 0.0]] * 6]),
        (hd.rms, [0.1, np.nan]),
    ],
    ids=["tilt_exact", "tilt_course", "heading", "tilt_correct", "calibrate_ellipsoid", "rms"],
)
def test_estimators_refuse_nan_and_inf_and_say_where(fn, arg):
    args = (arg, 0.0, 0.0) if fn is hd.tilt_correct else (arg,)
    with pytest.raises(IMULabError, match=r"NaN or inf values \(first at index \(\d+,( \d+)?\)\); drop or interpolate"):
        fn(*args)


def test_nan_angles_are_refused_where_they_would_spoil_a_heading():
    with pytest.raises(IMULabError, match=r"phi is nan; give a finite number"):
        hd.tilt_correct([20.0, 0.0, -40.0], np.nan, 0.0)


def test_a_lost_reference_gives_nan_rows_not_an_error_and_not_numbers():
    q = np.array([[1.0, 0.0, 0.0, 0.0], [np.nan] * 4, rot.euler_to_quat(0.1, 0.2, 0.3)])
    phi, theta, psi = rot.quat_to_euler(q)
    assert np.isnan([phi[1], theta[1], psi[1]]).all() and np.isfinite([phi[[0, 2]], theta[[0, 2]]]).all()
    R = rot.quat_to_matrix(q)
    assert np.isnan(R[1]).all()
    np.testing.assert_allclose(rot.matrix_to_quat(R)[2], rot.quat_normalize(q[2]), atol=1e-12)
    assert np.isnan(rot.matrix_to_quat(R)[1]).all()


def test_recording_heading_names_samples_without_ground_truth():
    rec = imu_lab.course_recording()
    part = rec.segment("rest")
    part.ref_quat[20:40] = np.nan
    cal = mg.calibrate_ellipsoid(evaluate.distinct_samples(rec.segment("figure8"))[2], field_uT=50.0)
    with pytest.raises(IMULabError, match=r"magnetometer samples have no ground truth \(NaN in ref_quat from "
                                          r"t = 0\.\d\d s: the reference was lost there\); compare on a part with a "
                                          r"full reference, rec\.between"):
        evaluate.recording_heading(part, cal)


# --- units: g instead of m/s^2, deg/s instead of rad/s ---------------------------------------
@pytest.mark.parametrize(
    ("channel", "scale", "fits", "said"),
    [("acc", 1 / G, "'g'", "accelerometer in g,"), ("acc", 1000 / G, "'mg'", "accelerometer in mg,"),
     ("gyr", 180 / np.pi, "'deg/s'", "gyroscope in deg/s,")],
)
def test_a_file_in_the_wrong_unit_is_refused_then_converted(tmp_path, channel, scale, fits, said):
    acc, gyr = ACC.copy(), GYR.copy()
    if channel == "acc":
        acc *= scale
    else:
        gyr *= scale  # peaks of 57 "rad/s": more than hands turn, but 1 rad/s in deg/s
    path = write_csv(tmp_path / "log.csv", table(acc=acc, gyr=gyr))
    with pytest.raises(IMULabError, match=rf"does not look like (m/s\^2|rad/s).*the numbers fit {fits}: declare "
                                          rf"units=\{{'{channel}': {fits}\}}.*check_units=False"):
        files.load_csv(path, COLS)
    rec = files.load_csv(path, COLS, "auto")
    assert said in rec.provenance
    np.testing.assert_allclose(getattr(rec, channel), ACC if channel == "acc" else GYR, rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize(
    ("kw", "pattern"),
    [
        ({"acc": np.tile([0.0, 0.0, 1.0], (N, 1))},
         r"acc does not look like m/s\^2: its median \|a\| is 1, .*the numbers fit g: multiply by imu_lab\.G "
         r"\(9\.80665\) first, or pass check_units=False"),
        ({"gyr": np.degrees(GYR)},
         r"gyr does not look like rad/s: its 99th-percentile \|w\| is 5\d\.\d, .*the numbers fit deg/s: convert with "
         r"np\.radians\(gyr\) first, or pass check_units=False"),
    ],
    ids=["acc in g", "gyr in deg/s"],
)
def test_recording_refuses_g_and_deg_per_s(kw, pattern):
    args = {"t": T, "acc": ACC, "gyr": GYR, **kw}
    with pytest.raises(IMULabError, match=pattern):
        Recording(**args)
    assert len(Recording(**args, check_units=False)) == N  # the way out when the numbers really are right
    # data that fits no unit (all zeros, as in quick tests) says nothing, so it passes
    assert len(Recording(t=T, acc=np.zeros((N, 3)), gyr=np.zeros((N, 3)))) == N


def test_a_checked_recording_slices_and_reloads_without_new_checks(tmp_path):
    rec = Recording(t=T, acc=ACC / G, gyr=GYR, check_units=False, segments={"a": (0.1, 0.5)})
    assert len(rec.segment("a")) > 2
    assert len(imu_lab.load_recording(rec.save(tmp_path / "g.npz"))) == N
    unchecked = files.load_csv(write_csv(tmp_path / "log.csv", table(acc=ACC / G)), COLS, check_units=False)
    assert np.median(np.linalg.norm(unchecked.acc, axis=1)) == pytest.approx(1.0, abs=0.01)


# --- channels at different rates ----------------------------------------------------------------
def test_a_slower_magnetometer_in_the_same_file_is_held_not_decimating_the_imu(tmp_path):
    rows = table()
    rows[np.arange(N) % 4 != 0, 7:] = np.nan  # the magnetometer logs every 4th row: 50 Hz in a 200 Hz file
    rec = files.load_csv(write_csv(tmp_path / "log.csv", rows), COLS)
    assert len(rec) == N and rec.fs == pytest.approx(FS)  # the IMU keeps its rate
    np.testing.assert_allclose(rec.mag, MAG[(np.arange(N) // 4) * 4], atol=1e-9)  # each reading held
    assert rec.mag_rate == pytest.approx(50.0)  # the rate of its readings (its values change at 20 Hz only)
    assert "300 blank magnetometer readings held from the reading before" in rec.provenance


def test_a_slower_accelerometer_is_interpolated_and_interleaved_sensors_are_merged(tmp_path):
    rows = table()
    rows[1::2, 1:4] = np.nan  # accelerometer at 100 Hz, gyroscope at 200 Hz
    rows[0::2, 4:7] = np.nan  # ... and the gyroscope on the other rows: one row per sensor event
    rec = files.load_csv(write_csv(tmp_path / "log.csv", rows), COLS)
    assert rec.fs == pytest.approx(FS) and len(rec) == N - 2
    np.testing.assert_allclose(rec.acc[:, 1:], ACC[1:-1, 1:], atol=1e-9)  # straight lines are interpolated exactly
    np.testing.assert_allclose(rec.gyr[:, 2], GYR[1:-1, 2], atol=1e-9)
    assert "blank accelerometer readings interpolated" in rec.provenance
    assert "blank gyroscope readings interpolated" in rec.provenance


def test_a_long_gap_in_one_sensor_is_refused_rather_than_invented(tmp_path):
    rows = table()
    rows[100:250, 1:4] = np.nan
    path = write_csv(tmp_path / "log.csv", rows)
    with pytest.raises(IMULabError, match=r"the accelerometer has no readings for 0\.76 s after t = 0\.49 s; filling "
                                          r"that in would invent data.*pass max_gap=None"):
        files.load_csv(path, COLS)
    assert len(files.load_csv(path, COLS, max_gap=None)) == N
    with pytest.raises(IMULabError, match=r"max_gap must be a positive number \(s, or None for no limit\); got -1"):
        files.load_csv(path, COLS, max_gap=-1)


def test_recording_channels_of_other_lengths_say_how_to_resample():
    with pytest.raises(IMULabError, match=r"mag must have shape \(400, 3\) to match 400 time stamps; got \(100, 3\): "
                                          r"every channel needs one row per time stamp.*resample\(t_sensor, values, t\)"
                                          r".*'hold' for a slower magnetometer"):
        Recording(t=T, acc=ACC, gyr=GYR, mag=MAG[::4])


def test_phyphox_sensors_at_three_rates_land_on_one_time_line(tmp_path):
    rec = Recording(t=T, acc=ACC, gyr=GYR, mag=MAG, name="x", mag_rate=50.0)
    path = phyphox.write_phyphox_export(rec, tmp_path / "e.zip", rates={"acc": 200.0, "gyr": 100.0, "mag": 25.0})
    back = phyphox.load_phyphox(path)
    assert back.fs == pytest.approx(100.0) and back.mag_rate == pytest.approx(25.0)
    assert "accelerometer 200.0 Hz" in back.provenance and "magnetometer 25.0 Hz" in back.provenance
    assert back.acc.shape == back.gyr.shape == back.mag.shape == (len(back), 3)


# --- empty or too short -----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "pattern"),
    [
        ("", r"empty\.csv is empty \(no lines of data\)"),
        ("# only a comment\n\n", r"is empty \(no lines of data\)"),
        (",".join(HEAD) + "\n", r"has a header but no rows of data"),
        (",".join(HEAD) + "\n" + ",".join(["0.0", "0", "0", "9.8", "0", "0", "0", "20", "0", "-40"]) + "\n",
         r"has 1 row of data; a recording needs two or more"),
    ],
    ids=["empty", "comment only", "header only", "one row"],
)
def test_empty_and_one_row_files_are_refused(tmp_path, text, pattern):
    path = tmp_path / "empty.csv"
    path.write_text(text)
    with pytest.raises(IMULabError, match=pattern):
        files.load_csv(path, COLS)


def test_two_rows_are_the_shortest_recording():
    acc, gyr = np.tile([0.0, 0.0, G], (2, 1)), np.zeros((2, 3))
    assert len(Recording(t=[0.0, 0.01], acc=acc, gyr=gyr)) == 2
    for t in ([], [0.0]):
        with pytest.raises(IMULabError, match=r"time must be a 1-D array of at least 2 samples; got shape"):
            Recording(t=t, acc=acc[: len(t)], gyr=gyr[: len(t)])
    with pytest.raises(IMULabError, match=r"fewer than 2 samples between 5\.0 s and 6\.0 s; it spans 0\.000 s to "
                                          r"0\.010 s"):
        Recording(t=[0.0, 0.01], acc=acc, gyr=gyr).between(5.0, 6.0)


def test_simulations_too_short_or_at_no_rate_are_refused():
    with pytest.raises(IMULabError, match=r"fs must be a positive number \(Hz\); got nan"):
        simulate_course(fs=np.nan)
    with pytest.raises(IMULabError, match=r"0\.001 s at 200 Hz gives 1 samples; choose a duration and rate"):
        simulate_stationary(0.001, 200.0)
    with pytest.raises(IMULabError, match=r"duration_s must be a positive number \(s\); got -5"):
        simulate_stationary(-5.0)


def test_phyphox_sensors_that_overlap_for_too_short_are_refused(tmp_path):
    rec = Recording(t=T, acc=ACC, gyr=GYR, name="x")
    folder = phyphox.write_phyphox_export(rec, tmp_path / "export")
    with pytest.raises(IMULabError, match=r"overlap for only .* s, less than two samples at 200 Hz"):
        phyphox.load_phyphox(folder, t_span=(1.0, 1.003))


# --- byte-order mark, decimal commas, other separators ---------------------------------------------
@pytest.mark.parametrize(
    ("sep", "decimal", "encoding", "bom"),
    [
        (",", ".", "utf-8", b"\xef\xbb\xbf"),  # Excel's "CSV UTF-8"
        (";", ",", "utf-8", b""),  # a German or French spreadsheet
        ("\t", ",", "utf-8", b""),
        ("\t", ".", "utf-16", b""),  # Excel's "Unicode text" (UTF-16 with its own BOM)
        (";", ".", "latin-1", b""),
    ],
    ids=["utf8-bom", "semicolon-decimal-comma", "tab-decimal-comma", "utf16-tab", "latin1-semicolon"],
)
def test_every_spreadsheet_variant_reads_the_same_numbers(tmp_path, sep, decimal, encoding, bom):
    ref = files.load_csv(write_csv(tmp_path / "ref.csv", table()), COLS)
    head = [h if h != "mx" else "mx µT" for h in HEAD]  # a non-ASCII header, in the file's own encoding
    path = write_csv(tmp_path / "v.csv", table(), sep, decimal, head, encoding, bom)
    rec = files.load_csv(path, {**COLS, "mag": ["mx µT", "my", "mz"]})
    for ch in ("t", "acc", "gyr", "mag"):
        np.testing.assert_array_equal(getattr(rec, ch), getattr(ref, ch))


def test_a_bom_does_not_stick_to_the_first_column_name(tmp_path):
    path = write_csv(tmp_path / "bom.csv", table(), bom=b"\xef\xbb\xbf")
    header, _ = tables.read_table(path)
    assert header[0] == "t"


def test_decimal_commas_between_commas_are_refused_with_the_fix(tmp_path):
    path = write_csv(tmp_path / "ambiguous.csv", table(), sep=",", decimal=",")
    with pytest.raises(IMULabError, match=r"cannot tell the column separator.*Numbers with a decimal comma need a tab "
                                          r"or a semicolon between the columns: save the file again that way"):
        files.load_csv(path, COLS)


def test_a_bad_number_deep_in_a_long_file_names_its_line(tmp_path):
    rows = np.tile(table()[:1], (80_000, 1))
    rows[:, 0] = np.arange(len(rows)) / FS
    path = write_csv(tmp_path / "long.csv", rows)
    text = path.read_text().splitlines()
    text[70_000] = text[70_000].replace(",", ",x", 1)  # line 70 001, in the second block of lines read
    path.write_text("\n".join(text) + "\n")
    with pytest.raises(IMULabError, match=r"long\.csv, line 70001, column 2: 'x0' is not a number"):
        files.load_csv(path, COLS)


# --- a very large file: bounded memory --------------------------------------------------------------
def test_a_large_file_is_read_in_bounded_memory(tmp_path):
    """2 million rows, 160 MB of text: the peak is a small multiple of the numbers, not of the text.

    Reading the whole text and splitting it into lines (as a naive reader does) costs about
    5 times the file's size; the loader stays under 2.5 times the file, 3.5 times the numbers.
    """
    rows, block = 2_000_000, 10_000
    rng = np.random.default_rng(0)
    x = np.column_stack([rng.normal(0, 0.1, (block, 2)), G + rng.normal(0, 0.1, block),
                         rng.normal(0, 0.01, (block, 3))])
    text = "\n".join(",".join(f"{v:.10f}" for v in r) for r in x) + "\n"
    path = tmp_path / "big.csv"
    with path.open("w") as f:
        f.write("ax,ay,az,gx,gy,gz\n")
        for _ in range(rows // block):
            f.write(text)
    size = os.path.getsize(path)
    numbers = rows * 6 * 8
    tracemalloc.start()
    try:
        rec = files.load_csv(path, {"acc": ["ax", "ay", "az"], "gyr": ["gx", "gy", "gz"]}, fs=FS)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert len(rec) == rows
    np.testing.assert_allclose(rec.acc[block:block + 5], x[:5, :3], atol=1e-10)  # 10 decimals written
    assert size > 150e6
    assert peak < 2.5 * size and peak < 3.5 * numbers, (peak / 1e6, size / 1e6, numbers / 1e6)


# =====================================================================================
# Estimators
# =====================================================================================
# --- (N, 3) against (3, N), and single samples --------------------------------------------------
RNG = np.random.default_rng(7)
ACC5 = tilt.gravity_in_body(RNG.uniform(-0.5, 0.5, 5), RNG.uniform(-0.5, 0.5, 5))
MAG5 = np.einsum("nji,j->ni", rot.euler_to_matrix(RNG.uniform(-0.5, 0.5, 5), RNG.uniform(-0.5, 0.5, 5),
                                                  RNG.uniform(-3, 3, 5)), hd.field_world(D(68), 50.0))
Q5 = rot.euler_to_quat(*RNG.uniform(-1, 1, (3, 5)))
ROTVEC5 = RNG.uniform(-1, 1, (5, 3))
CAL = mg.Calibration(h=np.array([5.0, -3.0, 2.0]), S=np.diag([1.1, 0.9, 1.0]), method="test")

# (name, function of one array argument, a valid (N, width) input)
PER_SAMPLE = [
    ("tilt_exact", tilt.tilt_exact, ACC5),
    ("tilt_course", tilt.tilt_course, ACC5),
    ("heading", hd.heading, MAG5),
    ("heading_uncompensated", hd.heading_uncompensated, MAG5),
    ("heading_from_body", lambda m: hd.heading_from_body(m, 0.1, -0.2), MAG5),
    ("tilt_correct", lambda m: hd.tilt_correct(m, 0.1, -0.2), MAG5),
    ("apply_calibration", lambda m: mg.apply_calibration(m, CAL), MAG5),
    ("distort", lambda m: mg.distort(m, h=(1.0, 2.0, 3.0)), MAG5),
    ("dip_angle", lambda m: coverage.dip_angle(m, 0.1, -0.2), MAG5),
    ("quat_to_matrix", rot.quat_to_matrix, Q5),
    ("quat_to_euler", rot.quat_to_euler, Q5),
    ("quat_normalize", rot.quat_normalize, Q5),
    ("quat_conj", rot.quat_conj, Q5),
    ("quat_multiply", lambda q: rot.quat_multiply(q, q), Q5),
    ("quat_rotate", lambda q: rot.quat_rotate(q, [1.0, 2.0, 3.0]), Q5),
    ("quat_angle", lambda q: rot.quat_angle(q, [1.0, 0.0, 0.0, 0.0]), Q5),
    ("quat_from_rotvec", rot.quat_from_rotvec, ROTVEC5),
]
MANY_SAMPLES = [  # functions that need many readings: a transposed array is still named
    ("calibrate_minmax", lambda m: mg.calibrate_minmax(m, check="off")),
    ("calibrate_ellipsoid", lambda m: mg.calibrate_ellipsoid(m, check="off")),
    ("hard_iron_minmax", mg.hard_iron_minmax),
    ("coverage", coverage.coverage),
    ("magnitude_spread", coverage.magnitude_spread),
    ("fit_ellipsoid", mg.fit_ellipsoid),
    ("sphere_fit", coverage.sphere_fit),
    ("calibrate_course_order", lambda m: hd.calibrate_course_order(m, 0.0, 0.0)),
]


@pytest.mark.parametrize(("name", "fn", "x"), PER_SAMPLE, ids=[p[0] for p in PER_SAMPLE])
def test_transposed_input_is_refused_with_a_hint_to_transpose(name, fn, x):
    with pytest.raises(IMULabError, match=rf"must have shape \(N, {x.shape[1]}\).*got \({x.shape[1]}, 5\)\. "
                                          r"It looks transposed: pass \w+\.T"):
        fn(x.T)


@pytest.mark.parametrize(("name", "fn"), MANY_SAMPLES, ids=[p[0] for p in MANY_SAMPLES])
def test_transposed_readings_are_refused_by_the_calibrations(name, fn):
    m = np.vstack([50 * np.eye(3), -50 * np.eye(3), 30 * np.ones((6, 3)) * [1, -1, 1]])
    with pytest.raises(IMULabError, match=r"must have shape \(N, 3\).*got \(3, 12\)\. It looks transposed: "
                                          r"pass \w+\.T"):
        fn(m.T)


@pytest.mark.parametrize(("name", "fn", "x"), PER_SAMPLE, ids=[p[0] for p in PER_SAMPLE])
def test_one_sample_gives_the_row_of_many(name, fn, x):
    many, one = fn(x), fn(x[2])
    for a, b in zip(many if isinstance(many, tuple) else (many,), one if isinstance(one, tuple) else (one,),
                    strict=True):
        assert np.shape(b) == np.shape(a)[1:]
        np.testing.assert_allclose(b, np.asarray(a)[2], atol=1e-12)


@pytest.mark.parametrize(("name", "fn"), MANY_SAMPLES[:2], ids=["calibrate_minmax", "calibrate_ellipsoid"])
def test_one_sample_is_too_few_for_a_calibration(name, fn):
    with pytest.raises(IMULabError, match=rf"{name} needs at least (6|10) readings \(mag, N x 3\); got 1\. Record a "
                                          r"sweep that turns the sensor every way"):
        fn([20.0, 0.0, -40.0])


@pytest.mark.parametrize(
    ("call", "pattern"),
    [
        (lambda: rot.euler_to_matrix([0.1, 0.2], [0.1, 0.2, 0.3]),
         r"phi, theta, psi must be scalars or arrays of one length .*got phi \(2,\), theta \(3,\), psi \(\)"),
        (lambda: rot.euler_to_quat(np.zeros(4), np.zeros(3)), r"phi, theta, psi must be scalars or arrays of one"),
        (lambda: tilt.gravity_in_body(np.zeros(4), np.zeros(3), order="xy"), r"phi, theta must be scalars or arrays"),
        (lambda: rot.quat_multiply(np.ones((5, 4)), np.ones((3, 4))),
         r"p and q must hold one sample each, one and N, or the same number N; got shapes \(5, 4\) and \(3, 4\)"),
        (lambda: rot.quat_rotate(np.ones((5, 4)), np.ones((3, 3))), r"q and v must hold one sample each"),
        (lambda: rot.quat_conj([1.0, 0.0, 0.0]), r"q must have shape \(N, 4\) or \(4,\); got \(3,\)"),
        (lambda: hd.tilt_correct(MAG5, np.zeros(3), np.zeros(3)),
         r"phi must be a scalar or one value per reading \(5\), in rad; got shape \(3,\)"),
        (lambda: hd.heading_from_body(MAG5, np.zeros(5), np.zeros(4)), r"theta must be a scalar or one value per"),
        (lambda: coverage.dip_angle(MAG5, np.zeros(2), 0.0), r"phi must be a scalar or one value per reading \(5\)"),
        (lambda: hd.heading_error(np.zeros(3), np.zeros(4)), r"psi_est and psi_true must have one shape"),
        (lambda: hd.initial_heading(np.arange(5.0), np.zeros(4)), r"t and psi must be 1-D arrays of one length"),
        (lambda: mg.distort(MAG5, h=[1.0, 2.0]), r"the hard iron h must have 3 values \(uT, one per axis\)"),
        (lambda: tilt.tilt_exact(["a", "b", "c"]), r"acc must be numbers \(a float array\); got \['a', 'b', 'c'\]"),
        (lambda: tilt.tilt_exact([0.0, G]), r"acc must have shape \(N, 3\) or \(3,\); got \(2,\)"),
    ],
    ids=["euler_to_matrix", "euler_to_quat", "gravity_in_body", "quat_multiply", "quat_rotate", "quat_conj",
         "tilt_correct", "heading_from_body", "dip_angle", "heading_error", "initial_heading", "distort",
         "not numbers", "two axes"],
)
def test_arrays_that_do_not_fit_together_are_named_with_their_shapes(call, pattern):
    with pytest.raises(IMULabError, match=pattern):
        call()


def test_a_matrix_that_is_not_a_rotation_is_refused():
    R = np.stack([np.eye(3), 2 * np.eye(3), np.diag([1.0, 1.0, -1.0])])
    with pytest.raises(IMULabError, match=r"R\[1\] is not a rotation matrix: R\^T R differs from I by 3 and "
                                          r"det R = 8 \(a rotation has R\^T R = I and det R = \+1\); build it "
                                          r"with euler_to_matrix"):
        rot.matrix_to_euler(R)
    with pytest.raises(IMULabError, match=r"^R is not a rotation matrix: .* det R = -1"):
        rot.matrix_to_quat(R[2])


def test_an_empty_batch_gives_empty_results():
    phi, theta = tilt.tilt_exact(np.zeros((0, 3)))
    assert phi.shape == theta.shape == (0,)
    assert hd.heading(np.zeros((0, 3))).shape == (0,)


# --- a_z near 0 (pitch near +/-90 deg) and upside down ---------------------------------------------
@pytest.mark.parametrize("theta_deg", [89.0, 89.99, -89.0, -89.99])
def test_exact_tilt_holds_near_pitch_90(theta_deg):
    a = tilt.gravity_in_body(D(25.0), D(theta_deg))
    phi, theta = tilt.tilt_exact(a)
    assert theta == pytest.approx(D(theta_deg), abs=1e-12)
    assert phi == pytest.approx(D(25.0), abs=1e-9)


def test_at_pitch_90_exactly_roll_is_zero_by_convention():
    # gimbal lock: a_y = a_z = 0, roll cannot be read; it is returned as 0, as matrix_to_euler does
    assert tilt.tilt_exact([-G, 0.0, 0.0]) == (0.0, pytest.approx(np.pi / 2))
    assert tilt.tilt_exact([G, 0.0, 0.0]) == (0.0, pytest.approx(-np.pi / 2))
    assert rot.matrix_to_euler(rot.euler_to_matrix(0.0, np.pi / 2, 0.4))[0] == 0.0


def test_the_course_form_refuses_a_z_of_zero_and_names_the_exact_form():
    with pytest.raises(IMULabError, match=r"tilt_course divides by a_z, which is exactly 0 in 1 sample\(s\) \(pitch or "
                                          r"roll at 90 deg\); use tilt_exact"):
        tilt.tilt_course([[0.0, 0.0, G], [-G, 0.0, 0.0]])


@pytest.mark.parametrize(("phi_deg", "theta_deg"), [(180.0, 0.0), (170.0, 0.0), (-150.0, 20.0), (120.0, -40.0)])
def test_upside_down_exact_form_is_right_and_the_course_form_fails_as_documented(phi_deg, theta_deg):
    a = tilt.gravity_in_body(D(phi_deg), D(theta_deg))
    assert a[2] < 0  # upside down: a_z < 0
    phi, theta = tilt.tilt_exact(a)
    assert wrap_angle(phi - D(phi_deg)) == pytest.approx(0.0, abs=1e-12)
    assert theta == pytest.approx(D(theta_deg), abs=1e-12)
    # the course's atan form cannot see the quadrant: it answers within (-90, 90) deg, far from the truth;
    # its docstring says so, and lesson 01 shows it (true roll 170 deg)
    c_phi, _ = tilt.tilt_course(a)
    assert abs(c_phi) < np.pi / 2 and abs(wrap_angle(c_phi - D(phi_deg))) > D(60)
    assert "upside-down" in inspect.getdoc(tilt.tilt_course) and "a_z < 0" in inspect.getdoc(tilt.tilt_course)


# --- zero-length vectors --------------------------------------------------------------------
@pytest.mark.parametrize(
    ("call", "pattern"),
    [
        (lambda: tilt.tilt_exact([[0.0, 0.0, G], [0.0, 0.0, 0.0]]),
         r"acc has 1 zero-length acceleration vector\(s\) \(first at row 1\); no direction can be read"),
        (lambda: tilt.tilt_course([0.0, 0.0, 0.0]), r"zero-length acceleration vector"),
        (lambda: rot.quat_to_matrix([0.0, 0.0, 0.0, 0.0]), r"q has 1 zero-length quaternion\(s\)"),
        (lambda: rot.quat_angle([1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]), r"q2 has 1 zero-length quaternion"),
        (lambda: hd.heading([0.0, 0.0, 0.0]), r"no horizontal component \(m_Hx = m_Hy = 0\): its heading is undefined"),
        (lambda: hd.heading([0.0, 0.0, -45.0]), r"no horizontal component"),
        (lambda: mg.calibrate_ellipsoid(np.zeros((50, 3))),
         r"every reading is the same point \(all zero\?\), so they show no direction: is the magnetometer switched on"),
        (lambda: coverage.magnitude_spread(np.zeros((5, 3))),
         r"all readings are zero; the spread of \|m\| is undefined"),
    ],
    ids=["tilt_exact", "tilt_course", "quat_to_matrix", "quat_angle", "heading zero", "heading vertical",
         "calibration zeros", "magnitude_spread"],
)
def test_zero_length_vectors_are_refused(call, pattern):
    with pytest.raises(IMULabError, match=pattern):
        call()


def test_a_zero_rotation_vector_is_the_identity_not_an_error():
    np.testing.assert_array_equal(rot.quat_from_rotvec([0.0, 0.0, 0.0]), [1.0, 0.0, 0.0, 0.0])


# --- heading across +/-180 deg ----------------------------------------------------------------
def test_heading_across_180_deg_stays_continuous_through_the_wrap():
    psi_true = D(np.array([178.0, 179.9, 180.0, -179.9, -178.0]))
    m = np.einsum("nji,j->ni", rot.euler_to_matrix(0.0, 0.0, psi_true), hd.field_world(D(68), 50.0))
    psi = hd.heading(m)
    assert np.all((psi > -np.pi) & (psi <= np.pi))
    np.testing.assert_allclose(hd.heading_error(psi, psi_true), 0.0, atol=1e-12)
    assert hd.heading_error(D(179.0), D(-179.0)) == pytest.approx(D(-2.0))  # not 358 deg
    assert abs(wrap_angle(hd.circular_mean(psi) - np.pi)) < 1e-12  # the plain mean would say 36 deg
    assert abs(np.mean(psi)) < D(40)
    rel = hd.relative_heading(np.arange(5.0), psi, seconds=10.0)
    np.testing.assert_allclose(rel, wrap_angle(psi_true - np.pi), atol=1e-12)


def test_wrap_angle_edges():
    assert wrap_angle(np.pi) == np.pi and wrap_angle(-np.pi) == np.pi
    assert -np.pi < wrap_angle(np.nextafter(np.pi, 4.0)) <= np.pi  # np.mod rounds up to 2 pi here: never -pi
    with quiet():
        assert np.isnan(wrap_angle(np.nan))  # a missing angle stays missing
    with pytest.raises(IMULabError, match=r"angle has 1 infinite value\(s\), which have no direction"):
        wrap_angle([0.0, np.inf])


def test_initial_heading_without_samples_or_seconds_is_refused():
    with pytest.raises(IMULabError, match=r"no samples to take the initial heading from"):
        hd.initial_heading([], [])
    with pytest.raises(IMULabError, match=r"seconds must be a positive number \(s\); got -1"):
        hd.initial_heading(np.arange(5.0), np.zeros(5), seconds=-1)
    with pytest.raises(IMULabError, match=r"the angles cancel out.*no mean direction"):
        hd.circular_mean([0.0, np.pi])


# --- calibration from too few points or too little coverage -------------------------------------
def sphere(n):
    return fibonacci_sphere(n, radius=50.0)


H = np.array([12.0, -7.0, 20.0])


def test_too_few_points_are_refused_with_the_minimum():
    with pytest.raises(IMULabError, match=r"calibrate_minmax needs at least 6 readings \(mag, N x 3\); got 5"):
        mg.calibrate_minmax(sphere(5) + H)
    with pytest.raises(IMULabError, match=r"calibrate_ellipsoid needs at least 10 readings \(mag, N x 3\); got 9"):
        mg.calibrate_ellipsoid(sphere(9) + H)


def test_few_points_warn_with_the_coverage_they_reach():
    with pytest.warns(coverage.CoverageWarning,
                      match=r"the readings cover 1\d% of the sphere of directions \(20-deg bins\), "
                                                r"below the 40% this method needs; .*Record a figure-8 sweep"):
        cal = mg.calibrate_ellipsoid(sphere(12) + H)
    np.testing.assert_allclose(cal.h, H, atol=1e-6)  # noiseless points: still right, but it says why to doubt it


def test_one_side_of_the_sphere_warns_min_max_naming_the_direction_it_misses():
    m = sphere(2000)
    half = m[m[:, 2] > 0] + H
    with pytest.warns(coverage.CoverageWarning,
                      match=r"min/max needs readings near all six axis directions; they miss -z by "
                                                r"90 deg; regions missing: -z\..*or use calibrate_ellipsoid"):
        mg.calibrate_minmax(half)
    with pytest.raises(IMULabError, match=r"min/max needs readings near all six axis directions"):
        mg.calibrate_minmax(half, check="raise")
    with quiet():
        np.testing.assert_allclose(mg.calibrate_ellipsoid(half).h, H, atol=1e-6)  # enough for a fit


def test_a_cap_or_a_plane_is_refused_naming_the_coverage():
    m = sphere(2000)
    with pytest.raises(IMULabError, match=r"cover [0-9]% of the sphere .*below the 40% this method needs"):
        mg.calibrate_ellipsoid(m[m[:, 2] > 0.98 * 50] + H)
    a = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    ring = np.column_stack([50 * np.cos(a), 50 * np.sin(a), np.zeros_like(a)]) + H
    with pytest.raises(IMULabError, match=r"they lie close to one plane \(thickness 0\.00\), as in a turn about "
                                          r"one axis"):
        mg.calibrate_ellipsoid(ring)


@pytest.mark.parametrize(
    ("call", "pattern"),
    [
        (lambda m: mg.calibrate_ellipsoid(m, field_uT=-50.0), r"field_uT must be a positive number \(the field "
                                                              r"magnitude in uT\); got -50"),
        (lambda m: mg.calibrate_minmax(m, field_uT=0.0), r"field_uT must be a positive number"),
        (lambda m: mg.calibrate_ellipsoid(m, n_sigma=0), r"n_sigma must be a positive number"),
        (lambda m: coverage.coverage(m, bin_deg=0), r"bin_deg must be a positive number \(deg\); got 0"),
        (lambda m: coverage.coverage(m, bin_deg=120), r"bin_deg must be at most 90 deg"),
        (lambda m: mg.calibrate_minmax(m, check="loud"), r"action must be 'warn', 'raise' or 'off'; got 'loud'"),
        (lambda m: timing.distinct_indices(np.arange(10.0), np.nan),
         r"mag_rate must be a positive number \(Hz\); got nan"),
    ],
    ids=["field negative", "field zero", "n_sigma", "bin zero", "bin wide", "check", "mag_rate"],
)
def test_calibration_settings_out_of_range_are_refused(call, pattern):
    with pytest.raises(IMULabError, match=pattern):
        call(sphere(500) + H)


def test_recording_refuses_a_bad_mag_rate_or_segment():
    acc, gyr = np.tile([0.0, 0.0, G], (N, 1)), np.zeros((N, 3))
    with pytest.raises(IMULabError, match=r"mag_rate must be a positive number \(Hz\); got 0"):
        Recording(t=T, acc=acc, gyr=gyr, mag_rate=0.0)
    with pytest.raises(IMULabError, match=r"segment 'rest' = \(2\.0, 1\.0\) must be \(start, end\) in s, ending "
                                          r"after it starts"):
        Recording(t=T, acc=acc, gyr=gyr, segments={"rest": (2.0, 1.0)})
    with pytest.raises(IMULabError, match=r"segment 'rest' = 'start' must be \(start, end\) in s"):
        Recording(t=T, acc=acc, gyr=gyr, segments={"rest": "start"})


def test_degrees_for_radians_are_named_once_at_the_callers_line():
    from imu_lab import validate

    with pytest.warns(imu_lab.UnitWarning, match=r"roll looks like degrees, not rad: \|roll\| reaches 30, .*"
                                                 r"pass np\.radians\(roll\)") as caught:
        validate.radians([10.0, 30.0], "roll")
    assert len(caught) == 1 and caught[0].filename == __file__
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        validate.radians([np.pi, -2 * np.pi, np.nan], "yaw")  # a full turn and a gap are fine
        validate.radians(1.2, "dip", np.pi / 2, "pi/2 rad")
