"""The files people actually have (issue 13): axis maps, reference frames, files without a gyroscope or a
time column, segment columns, units the magnitudes cannot tell apart, Sensor Logger and phyphox's newer
headers, a local BROAD file, and the guided frame check.

Real data: BROAD trial 02 from ../shared (CI has it; a user's clone does not, and these tests skip there),
written in each format in a temporary folder and loaded back.
"""

import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import imu_lab
from imu_lab import G, IMULabError, UnitWarning, lessons
from imu_lab.recordings import datasets, files, frames, phyphox, sensorlogger
from imu_lab.rotations import quat_angle, quat_rotate

BROAD_02 = Path(__file__).resolve().parents[1].parent / "shared" / "reference-data" / "broad" / \
    "02_undisturbed_slow_rotation_B.mat"
needs_broad = pytest.mark.skipif(not BROAD_02.exists(), reason="BROAD trial 02 is not in ../shared/reference-data "
                                 "(a user's clone has no ../shared): the tests on real data are skipped")


@pytest.fixture(scope="module")
def broad():
    return datasets.read_broad_mat(BROAD_02)


@pytest.fixture(scope="module")
def part(broad):
    """The first 60 s of trial 02: its opening rest and the start of the slow rotations."""
    return broad.between(0.0, 60.0)


def write_csv(path, header, cols, fmt="%.9g"):
    np.savetxt(path, np.column_stack(cols), delimiter=",", header=",".join(header), comments="", fmt=fmt)
    return path


HEAD = ["t", "ax", "ay", "az", "gx", "gy", "gz", "mx", "my", "mz"]


def imu_csv(path, rec, acc=None, gyr=None, t=None, fmt="%.9g"):
    return write_csv(path, HEAD, [rec.t if t is None else t, rec.acc if acc is None else acc,
                                  rec.gyr if gyr is None else gyr, rec.mag], fmt)


COLS = {"t": "t", "acc": ["ax", "ay", "az"], "gyr": ["gx", "gy", "gz"], "mag": ["mx", "my", "mz"]}


# --- axis maps and the gravity check -------------------------------------------------
def test_axis_maps_from_text_and_matrix():
    np.testing.assert_array_equal(frames.axis_matrix("x,y,-z"), np.diag([1.0, 1, -1]))
    np.testing.assert_array_equal(frames.axis_matrix("y, x, -z") @ [1, 2, 3], [2, 1, -3])
    assert frames.axis_text(frames.axis_matrix("-y,x,z")) == "-y,x,z"
    for bad in ("x,x,z", "x,y", "a,b,c", [[1, 0, 0], [0, 2, 0], [0, 0, 1]]):
        with pytest.raises(IMULabError, match="axis map|orthonormal|3x3"):
            frames.axis_matrix(bad)


@needs_broad
def test_upside_down_gravity_is_named_and_the_axis_map_mends_it(part, tmp_path):
    """A hobby logger: gravity itself (-g on z at rest), magnetometer in gauss, no time column."""
    path = write_csv(tmp_path / "hobby.csv", ["ax", "ay", "az", "gx", "gy", "gz", "mx", "my", "mz"],
                     [-part.acc, part.gyr, part.mag / 100.0])
    cols = {k: v for k, v in COLS.items() if k != "t"}
    with pytest.warns(UnitWarning, match=r"reads -9\.\d+ m/s\^2 on z.*axes=\{'acc': '-x,-y,-z'\}.*axes='x,-y,-z'"):
        files.load_csv(path, cols, units={"mag": "gauss"}, fs=part.fs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rec = files.load_csv(path, cols, units={"mag": "gauss"}, fs=part.fs, axes={"acc": "-x,-y,-z"})
    np.testing.assert_allclose(rec.acc, part.acc, atol=1e-6)
    np.testing.assert_allclose(rec.mag, part.mag, rtol=1e-6)
    assert rec.fs == pytest.approx(part.fs) and "axes mapped: accelerometer -x,-y,-z" in rec.provenance


@needs_broad
def test_a_rotated_body_and_its_reference_follow_the_axis_map(part, tmp_path):
    """File axes = course axes turned 180 deg about x (z down): one map for every sensor and the reference."""
    flip = np.diag([1.0, -1.0, -1.0])
    q = part.ref_quat  # body -> NWU; the file's body is the course body turned: R_file = R_course flip^T
    from imu_lab.rotations import matrix_to_quat, quat_multiply
    q_file = quat_multiply(q, np.broadcast_to(matrix_to_quat(flip), q.shape))
    path = write_csv(tmp_path / "zdown.csv", [*HEAD, "qw", "qx", "qy", "qz"],
                     [part.t, part.acc @ flip, part.gyr @ flip, part.mag @ flip, q_file])
    cols = {**COLS, "ref_quat": ["qw", "qx", "qy", "qz"]}
    rec = files.load_csv(path, cols, axes="x,-y,-z", ref_frame="NWU")
    ok = np.all(np.isfinite(q), axis=1)
    np.testing.assert_allclose(rec.acc, part.acc, atol=1e-6)
    assert np.degrees(quat_angle(rec.ref_quat[ok], q[ok])).max() < 1e-4
    with pytest.raises(IMULabError, match="mirrors the body"):
        files.load_csv(path, cols, axes="x,y,-z", ref_frame="NWU")


# --- reference frames ----------------------------------------------------------------
@needs_broad
def test_a_reference_in_enu_or_ned_is_converted_and_one_without_a_frame_refused(part, tmp_path):
    ok = np.all(np.isfinite(part.ref_quat), axis=1)
    for frame in ("ENU", "NED", "NWU"):
        q = frames.from_nwu(part.ref_quat, frame)
        path = write_csv(tmp_path / f"{frame}.csv", [*HEAD, "qw", "qx", "qy", "qz"],
                         [part.t, part.acc, part.gyr, part.mag, q])
        cols = {**COLS, "ref_quat": ["qw", "qx", "qy", "qz"]}
        rec = files.load_csv(path, cols, ref_frame=frame.lower())
        assert np.degrees(quat_angle(rec.ref_quat[ok], part.ref_quat[ok])).max() < 1e-4
        g = np.nanmean(quat_rotate(rec.ref_quat[ok][:2000], rec.acc[ok][:2000]), axis=0)
        assert g[2] > 9.7  # gravity up in NWU (the opening rest)
        with pytest.raises(IMULabError, match=r"ref_quat.*pass ref_frame='NWU'.*'ENU'.*'NED'"):
            files.load_csv(path, cols)
    scipy_io = pytest.importorskip("scipy.io")
    scipy_io.savemat(tmp_path / "ref.mat", {"acc": part.acc, "gyr": part.gyr, "q": frames.from_nwu(part.ref_quat,
                                                                                                   "ENU")})
    with pytest.raises(IMULabError, match="ref_frame"):
        files.load_mat(tmp_path / "ref.mat", {"acc": "acc", "gyr": "gyr", "ref_quat": "q"}, fs=part.fs)
    rec = files.load_mat(tmp_path / "ref.mat", {"acc": "acc", "gyr": "gyr", "ref_quat": "q"}, fs=part.fs,
                         ref_frame="ENU")
    assert np.degrees(quat_angle(rec.ref_quat[ok], part.ref_quat[ok])).max() < 1e-4


def test_to_nwu_turns_up_and_north_into_place():
    # a body lying level with its x axis to the east: in ENU the identity; in NWU x east = -y (west negative)
    q = frames.to_nwu([1.0, 0, 0, 0], "ENU")
    np.testing.assert_allclose(quat_rotate(q, [1.0, 0, 0]), [0, -1, 0], atol=1e-12)
    # NED identity: body x north, z down -> in NWU the body's z points down
    np.testing.assert_allclose(quat_rotate(frames.to_nwu([1.0, 0, 0, 0], "NED"), [0, 0, 1.0]), [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(frames.from_nwu(frames.to_nwu([0.5, 0.5, 0.5, 0.5], "NED"), "NED"), [0.5] * 4)


# --- a local BROAD file ----------------------------------------------------------------
@needs_broad
def test_load_broad_takes_a_local_path(broad, tmp_path):
    rec = imu_lab.load_broad(BROAD_02)
    assert len(rec) == len(broad) and rec.name == broad.name
    assert len(imu_lab.load_broad(str(BROAD_02))) == len(broad)
    bad = tmp_path / BROAD_02.name
    bad.write_bytes(BROAD_02.read_bytes()[:-10] + b"0123456789")
    with pytest.raises(IMULabError, match="not that trial's file.*read_broad_mat"):
        imu_lab.load_broad(bad)
    with pytest.raises(IMULabError, match="no file at"):
        imu_lab.load_broad(tmp_path / "nowhere.mat")


# --- a segment column, no time column, no gyroscope ------------------------------------
@needs_broad
def test_a_movement_column_gives_broads_segments(broad, tmp_path):
    path = write_csv(tmp_path / "mv.csv", [*HEAD, "movement"],
                     [broad.t, broad.acc, broad.gyr, broad.mag, broad.extras["movement"].astype(float)])
    rec = files.load_csv(path, {**COLS, "segment": "movement"})
    for k in ("rest", "movement", "rest_end"):
        assert rec.segments[k] == pytest.approx(broad.segments[k], abs=1e-6)
    np.testing.assert_array_equal(rec.extras["movement"], broad.extras["movement"])


def test_segment_codes_are_named(tmp_path):
    t = np.arange(600) / 100.0
    acc = np.tile([0.0, 0.0, G], (600, 1))
    code = np.repeat([0.0, 2.0, 0.0], [200, 200, 200])
    path = write_csv(tmp_path / "codes.csv", ["t", "ax", "ay", "az", "code"], [t, acc, code])
    rec = files.load_csv(path, {"t": "t", "acc": ["ax", "ay", "az"], "segment": "code"},
                         segment_names={0: "rest", 2: "tilts"})
    assert rec.segments["rest"] == (0.0, 1.99) and rec.segments["tilts"] == (2.0, 3.99)
    assert rec.segments["rest_2"] == (4.0, 5.99)
    assert rec.gyr is None


@needs_broad
def test_an_accelerometer_and_magnetometer_file_without_gyroscope_or_time(part, tmp_path):
    path = write_csv(tmp_path / "am.csv", ["ax", "ay", "az", "mx", "my", "mz"], [part.acc, part.mag])
    rec = files.load_csv(path, {"acc": ["ax", "ay", "az"], "mag": ["mx", "my", "mz"]}, fs=part.fs)
    assert rec.gyr is None and rec.fs == pytest.approx(part.fs)
    assert "rest" in rec.segments and rec.segments["rest"][1] > 20  # found from the accelerometer alone
    saved = rec.save(tmp_path / "am.npz")
    again = imu_lab.load_recording(saved)
    assert again.gyr is None and "gyr" not in repr(again).split("channels")[1]
    chosen, parts = lessons.choose(replace(rec, segments={}, check_units=False), verbose=False)
    assert parts.rest == "still" and any("gyroscope: none" in line for line in parts.standins)
    with pytest.raises(IMULabError, match=r"give the time column \('t' in the mapping\) or the sample rate fs"):
        files.load_csv(path, {"acc": ["ax", "ay", "az"]})


# --- units the magnitudes cannot tell apart --------------------------------------------
@needs_broad
def test_a_slow_gyro_in_deg_per_s_is_told_from_the_accelerometer(broad, tmp_path):
    """Trial 02 played 8 times slower: the gyro in deg/s has a 99th percentile of 28, which fits rad/s too."""
    slow = 8.0
    gyr_deg = np.degrees(broad.gyr) / slow
    assert np.percentile(np.linalg.norm(gyr_deg, axis=1), 99) < 40  # the magnitude check cannot tell
    path = imu_csv(tmp_path / "slow.csv", broad, gyr=gyr_deg, t=broad.t * slow)
    with pytest.warns(UnitWarning, match=r"does not look like rad/s.*gravity turns by.*units=\{'gyr': 'deg/s'\}"):
        files.load_csv(path, COLS)
    rec = files.load_csv(path, COLS, units={"gyr": "auto"})
    assert "gyroscope unit deg/s, decided from the accelerometer" in rec.provenance
    np.testing.assert_allclose(rec.gyr, broad.gyr / slow, rtol=1e-6, atol=1e-9)
    with warnings.catch_warnings():  # the right unit declared: no warning
        warnings.simplefilter("error")
        files.load_csv(path, COLS, units={"gyr": "deg/s"})
    with warnings.catch_warnings():  # the real trial in rad/s: no false alarm
        warnings.simplefilter("error")
        files.load_csv(imu_csv(tmp_path / "real.csv", broad), COLS)


@needs_broad
def test_millisecond_time_stamps_are_named_for_what_they_are(part, tmp_path):
    t_ms = np.arange(len(part)) * 1.0  # a 1 kHz log stamped in ms steps by 1: as seconds, 1 Hz
    path = imu_csv(tmp_path / "ms.csv", part, t=t_ms, fmt="%.10g")
    with pytest.raises(IMULabError, match=r"read as seconds that is 1 Hz.*milliseconds it is 1000 Hz.*'t': 'ms'"):
        files.load_csv(path, COLS)
    rec = files.load_csv(path, COLS, units={"t": "auto"})
    assert rec.fs == pytest.approx(1000.0) and "milliseconds" in rec.provenance


def test_unsorted_time_is_refused_for_its_order_not_its_unit(tmp_path):
    t = np.arange(100) / 100.0
    t[[40, 41]] = t[[41, 40]]
    path = write_csv(tmp_path / "order.csv", ["t", "ax", "ay", "az"], [t, np.tile([0, 0, G], (100, 1))])
    with pytest.raises(IMULabError, match="must increase from row to row.*Sort the rows by time") as e:
        files.load_csv(path, {"t": "t", "acc": ["ax", "ay", "az"]})
    assert "fits" not in str(e.value) and "unit" not in str(e.value)


# --- Sensor Logger ---------------------------------------------------------------------
@needs_broad
@pytest.mark.parametrize("platform", ["android", "ios"])
def test_sensor_logger_exports_load_back(part, tmp_path, platform):
    path = sensorlogger.write_sensorlogger_export(part, tmp_path / f"{platform}.zip", platform=platform,
                                                  orientation_frame="ENU")
    import zipfile
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        head = z.read("Gyroscope.csv").decode().splitlines()[0]
        ori = z.read("Orientation.csv").decode().splitlines()[0]
    assert head == "time,seconds_elapsed,z,y,x" and ori == "time,seconds_elapsed,qz,qy,qx,qw,roll,pitch,yaw"
    assert ("TotalAcceleration.csv" in names) == (platform == "android")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rec = imu_lab.load_sensorlogger(path)
    n = len(rec)
    assert n >= len(part) - 1 and rec.ref_quat is None
    np.testing.assert_allclose(rec.acc, part.acc[:n], atol=1e-5)
    np.testing.assert_allclose(rec.gyr, part.gyr[:n], atol=1e-6)
    np.testing.assert_allclose(rec.mag, part.mag[:n], atol=1e-5)
    # the phone's own estimate is an extra, found to be body -> ENU from the data, and converts to NWU
    rest = np.arange(*frames.still_spans(rec.t, rec.acc)[0])
    best = frames.quaternion_frame(rec.acc[rest], rec.extras["phone_quat"][rest], rec.mag[rest])[0]
    assert best["frame"] == "ENU" and best["body_to_world"]
    nwu = imu_lab.load_sensorlogger(path, phone_frame="ENU").extras["phone_quat"]
    ok = np.all(np.isfinite(part.ref_quat[:n]), axis=1)
    assert np.degrees(quat_angle(nwu[ok], part.ref_quat[:n][ok])).max() < 0.01


@needs_broad
def test_ios_signs_without_standardising_are_flipped_and_a_wrong_guess_warns(part, tmp_path):
    path = sensorlogger.write_sensorlogger_export(part, tmp_path / "ios", platform="ios")
    with pytest.warns(UnitWarning, match="wrong way"):
        imu_lab.load_sensorlogger(path, standardised=True)  # said it was standardised: the signs stay iOS's


def test_sensor_logger_without_gravity_is_refused(tmp_path):
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "Accelerometer.csv").write_text("time,seconds_elapsed,z,y,x\n1,0,0,0,0\n2,0.01,0,0,0\n")
    with pytest.raises(IMULabError, match="acceleration without gravity.*tick Accelerometer and Gravity"):
        imu_lab.load_sensorlogger(tmp_path / "x")


# --- phyphox's newer headers --------------------------------------------------------------
@needs_broad
@pytest.mark.parametrize("form", ["named", "axis"])
def test_phyphox_both_header_forms_load_back(part, tmp_path, form):
    path = phyphox.write_phyphox_export(part, tmp_path / f"{form}.zip", header_form=form)
    import zipfile
    with zipfile.ZipFile(path) as z:
        head = z.read("Gyroscope.csv").decode().splitlines()[0]
    assert head == ('"Time (s)","X (rad/s)","Y (rad/s)","Z (rad/s)"' if form == "axis" else
                    '"Time (s)","Gyroscope x (rad/s)","Gyroscope y (rad/s)","Gyroscope z (rad/s)"')
    rec = imu_lab.load_phyphox(path)
    n = min(len(rec), len(part))
    np.testing.assert_allclose(rec.gyr[:n], part.gyr[:n], atol=1e-6)
    with pytest.warns(imu_lab.UnitWarning, match=r"reads -9\.\d\d m/s\^2 on z, gravity pointing the wrong way"):
        flipped = imu_lab.load_phyphox(path, axes="x,-y,-z")  # the phone lay face up: turned over, it reads -g
    np.testing.assert_allclose(flipped.acc[:n, 2], -rec.acc[:n, 2])


# --- the guided frame check ---------------------------------------------------------------
@pytest.mark.parametrize("reported", [False, True])
def test_frame_check_finds_a_z_down_sensor_and_the_app_frame(capsys, reported):
    """A sensor with x forward, y right, z down (NED-like body); optionally one that reports gravity itself."""
    to_file = np.diag([1.0, -1.0, -1.0])  # course body -> file axes
    s = -1.0 if reported else 1.0
    flat = np.tile(s * to_file @ [0, 0, G], (50, 1))
    left_up = np.tile(s * to_file @ [0, G, 0], (50, 1))
    nose_up = np.tile(s * to_file @ [G, 0, 0], (50, 1))
    turn = np.tile(to_file @ [0, 0, 0.5], (50, 1))
    # the app's orientation: body (file axes) -> NED, lying flat and pointing north: identity
    quat = np.tile([1.0, 0, 0, 0], (50, 1))
    mag_file = np.tile(to_file @ [20.0, 0, -40.0], (50, 1))  # field north and down, in file axes
    res = frames.frame_check(flat, left_up, nose_up, turn, quat=quat, mag=mag_file)
    out = capsys.readouterr().out
    assert res["gyr"] == "x,-y,-z" and res["body"].startswith("NED-like")
    assert res["acc"] == ("-x,y,z" if reported else "x,-y,-z") and res["gravity_reported"] == reported
    assert res["orientation"]["frame"] == "NED" and res["orientation"]["body_to_world"]
    assert "axis map for the loaders" in out
