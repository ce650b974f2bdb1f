"""Loaders for your own recordings: phyphox exports, generic CSV and .mat, unit checks, fuzzing.

The phyphox fixtures are written here in the app's export format: one CSV per sensor with
quoted headers such as "Time (s)","Acceleration x (m/s^2)", numbers like 1.037495816E-2,
five separator / decimal variants, NaN padding, and a meta/ folder.
"""

import math
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pytest
import scipy.io
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from imu_lab import G, IMULabError, Recording, tilt, units
from imu_lab.recordings import files, phyphox, tables, timing

HEADERS = {
    "Accelerometer": ("Time (s)", "Acceleration x (m/s^2)", "Acceleration y (m/s^2)", "Acceleration z (m/s^2)"),
    "Gyroscope": ("Time (s)", "Gyroscope x (rad/s)", "Gyroscope y (rad/s)", "Gyroscope z (rad/s)"),
    "Magnetometer": ("Time (s)", "Magnetic field x (µT)", "Magnetic field y (µT)", "Magnetic field z (µT)"),
}
VARIANTS = [(",", "."), ("\t", "."), (";", "."), ("\t", ","), (";", ",")]


def num(x: float, decimal: str = ".") -> str:
    """A number the way phyphox writes it: 9 decimals, exponent without padding (1.5E-3, 9.81E0)."""
    if not math.isfinite(x):
        return "NaN"
    m, e = f"{x:.9E}".split("E")
    return (m + "E" + str(int(e))).replace(".", decimal)


def sensor_csv(header, t, xyz, sep=",", decimal=".", pad=0) -> str:
    lines = [sep.join(f'"{h}"' for h in header)]
    lines += [sep.join(num(v, decimal) for v in (tk, *row)) for tk, row in zip(t, xyz, strict=True)]
    lines += [sep.join(["NaN"] * len(header))] * pad
    return "\n".join(lines) + "\n"


# Known signals on each sensor's own clock
def acc_true(t):
    return np.column_stack([np.sin(2 * np.pi * t), 0.5 * t, np.full_like(t, G)])


def gyr_true(t):
    return np.column_stack([np.cos(2 * np.pi * 0.5 * t), np.zeros_like(t), 0.2 * t - 0.1])


def mag_true(t):
    return np.column_stack([20.0 + np.floor(10 * t), np.full_like(t, -3.0), np.full_like(t, -40.0)])


# sensor: (rate Hz, first time stamp s, last time at most s)
CLOCKS = {
    "Accelerometer": (400.0, 0.0021, 3.0),
    "Gyroscope": (200.0, 0.0137, 3.05),
    "Magnetometer": (50.0, 0.0093, 2.9),
}
TRUE = {"Accelerometer": acc_true, "Gyroscope": gyr_true, "Magnetometer": mag_true}


def clock(sensor: str) -> np.ndarray:
    rate, start, end = CLOCKS[sensor]
    return start + np.arange(int((end - start) * rate) + 1) / rate


def export_files(sep=",", decimal=".", sensors=("Accelerometer", "Gyroscope", "Magnetometer"), pad=0) -> dict[str, str]:
    files = {}
    for s in sensors:
        t = clock(s)
        files[f"{s}.csv"] = sensor_csv(HEADERS[s], t, TRUE[s](t), sep, decimal, pad if s == "Accelerometer" else 0)
    files["meta/device.csv"] = '"property","value"\n"version","1.1.16"\n"deviceBrand","TestBrand"\n"deviceModel","T1"\n'
    files["meta/time.csv"] = '"event","experiment time","system time","system time text"\n"START",0.0E0,1.7E9,"x"\n'
    return files


def write_folder(folder: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_text(text, encoding="utf-8")
    return folder


def write_zip(path: Path, files: dict[str, str], prefix: str = "") -> Path:
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for name, text in files.items():
            z.writestr(prefix + name, text.encode("utf-8"))
    return path


# --- phyphox --------------------------------------------------------------------------------------
def test_phyphox_sensors_are_resampled_onto_the_common_span(tmp_path):
    rec = phyphox.load_phyphox(write_folder(tmp_path, export_files()), fs=100.0)
    t0 = max(clock(s)[0] for s in CLOCKS)  # 0.0137 s: the gyroscope starts last
    t1 = min(clock(s)[-1] for s in CLOCKS)  # 2.8893 s: the magnetometer ends first
    assert rec.t[0] == 0.0 and np.allclose(np.diff(rec.t), 0.01)
    assert len(rec) == math.floor((t1 - t0) * 100 + 1e-9) + 1
    te = rec.t + t0  # experiment time
    # linear interpolation is exact on straight lines ...
    assert np.allclose(rec.acc[:, 1:], acc_true(te)[:, 1:], atol=1e-8)
    assert np.allclose(rec.gyr[:, 2], gyr_true(te)[:, 2], atol=1e-8)
    # ... and on a sine within the bound h^2/8 max|f''| = (1/400)^2 / 8 (2 pi)^2 = 3.1e-5
    err = np.abs(rec.acc[:, 0] - acc_true(te)[:, 0]).max()
    assert 1e-7 < err < (1 / 400) ** 2 / 8 * (2 * np.pi) ** 2 + 2e-9
    # the magnetometer is held: the value of its last sample at or before each time
    tm = clock("Magnetometer")
    last = np.searchsorted(tm, te + 1e-12, side="right") - 1
    assert np.allclose(rec.mag, mag_true(tm[last]), atol=1e-6)
    assert rec.mag_rate == pytest.approx(50.0)
    assert rec.simulated is False and "TestBrand T1, phyphox 1.1.16" in rec.provenance


def test_phyphox_infers_the_slower_imu_rate(tmp_path):
    rec = phyphox.load_phyphox(write_folder(tmp_path, export_files()))
    assert rec.fs == pytest.approx(200.0)  # accelerometer 400 Hz, gyroscope 200 Hz


def test_phyphox_zip_and_folder_give_the_same_recording(tmp_path):
    files = export_files()
    a = phyphox.load_phyphox(write_folder(tmp_path / "folder", files))
    b = phyphox.load_phyphox(write_zip(tmp_path / "export.zip", files))
    c = phyphox.load_phyphox(write_zip(tmp_path / "nested.zip", files, prefix="My experiment 2024-05-01/"))
    for r in (b, c):
        assert np.array_equal(r.t, a.t) and np.array_equal(r.acc, a.acc) and np.array_equal(r.mag, a.mag)


@pytest.mark.parametrize(("sep", "decimal"), VARIANTS, ids=["comma", "tab", "semicolon", "tab-comma", "semi-comma"])
def test_phyphox_reads_all_five_csv_variants(tmp_path, sep, decimal):
    ref = phyphox.load_phyphox(write_folder(tmp_path / "ref", export_files()))
    rec = phyphox.load_phyphox(write_folder(tmp_path / "v", export_files(sep, decimal)))
    assert np.array_equal(rec.acc, ref.acc) and np.array_equal(rec.gyr, ref.gyr) and np.array_equal(rec.mag, ref.mag)


def test_phyphox_drops_nan_padding(tmp_path):
    rec = phyphox.load_phyphox(write_folder(tmp_path, export_files(pad=25)))
    assert np.all(np.isfinite(rec.acc)) and rec.fs == pytest.approx(200.0)


def test_phyphox_files_are_recognised_by_their_units(tmp_path):
    files = export_files(sensors=("Gyroscope",))
    t = clock("Accelerometer")
    german = ("Zeit (s)", "Beschleunigung x (m/s^2)", "Beschleunigung y (m/s^2)", "Beschleunigung z (m/s^2)",
              "Betrag (m/s^2)")
    xyz_abs = np.column_stack([acc_true(t), np.linalg.norm(acc_true(t), axis=1)])
    files["Rohdaten.csv"] = sensor_csv(german, t, xyz_abs)
    rec = phyphox.load_phyphox(write_folder(tmp_path, files))
    assert rec.mag is None and rec.mag_rate is None
    assert np.allclose(rec.acc[:, 2], G)


def test_phyphox_keeps_the_phone_axes_and_signs(tmp_path):
    # a phone lying face up reads +g on z (Android's convention, which phyphox uses on iOS too)
    files = export_files(sensors=("Gyroscope",))
    t = np.arange(600) / 200.0 + 0.0137
    files["Accelerometer.csv"] = sensor_csv(HEADERS["Accelerometer"], t, np.tile([0.0, 0.0, G], (600, 1)))
    rec = phyphox.load_phyphox(write_folder(tmp_path, files))
    phi, theta = tilt.tilt_exact(rec.acc.mean(axis=0))
    assert (phi, theta) == (0.0, 0.0)
    assert rec.acc[0, 2] == pytest.approx(G)


def test_phyphox_refuses_acceleration_without_g(tmp_path):
    files = export_files(sensors=("Gyroscope",))
    t = np.arange(300) / 100.0
    head = ("Time (s)", *(f"Linear Acceleration {a} (m/s^2)" for a in "xyz"))
    files["Linear Acceleration.csv"] = sensor_csv(head, t, np.zeros((300, 3)))
    with pytest.raises(IMULabError, match="without"):
        phyphox.load_phyphox(write_folder(tmp_path, files))


def test_phyphox_without_a_gyroscope_loads_with_gyr_none(tmp_path):
    rec = phyphox.load_phyphox(write_folder(tmp_path, export_files(sensors=("Accelerometer", "Magnetometer"))))
    assert rec.gyr is None and rec.mag is not None
    assert "No gyroscope" in rec.provenance
    assert rec.between(0.5, 1.5).gyr is None


def test_phyphox_refuses_sensors_that_do_not_overlap(tmp_path):
    files = export_files(sensors=("Accelerometer",))
    t = 5.0 + np.arange(100) / 100.0
    files["Gyroscope.csv"] = sensor_csv(HEADERS["Gyroscope"], t, gyr_true(t))
    with pytest.raises(IMULabError, match="do not overlap"):
        phyphox.load_phyphox(write_folder(tmp_path, files))


def test_phyphox_refuses_to_interpolate_across_a_gap(tmp_path):
    files = export_files(sensors=("Accelerometer",))
    t = np.r_[np.arange(0, 1.0, 0.005), np.arange(2.0, 3.0, 0.005)]
    files["Gyroscope.csv"] = sensor_csv(HEADERS["Gyroscope"], t, gyr_true(t))
    folder = write_folder(tmp_path, files)
    with pytest.raises(IMULabError, match=r"no samples for 1\.0\d s after t = 0\.99"):
        phyphox.load_phyphox(folder)
    assert phyphox.load_phyphox(folder, max_gap=None).duration == pytest.approx(3.0 - 0.0021 - 0.005, abs=0.01)
    assert phyphox.load_phyphox(folder, t_span=(2.0, 3.0)).duration == pytest.approx(0.995, abs=0.006)


def test_phyphox_damaged_inputs_are_refused(tmp_path):
    (tmp_path / "bad.zip").write_bytes(b"PK\x03\x04 this is not really a zip")
    with pytest.raises(IMULabError):
        phyphox.load_phyphox(tmp_path / "bad.zip")
    (tmp_path / "empty").mkdir()
    with pytest.raises(IMULabError, match="no CSV"):
        phyphox.load_phyphox(tmp_path / "empty")
    with pytest.raises(IMULabError, match="no phyphox export"):
        phyphox.load_phyphox(tmp_path / "missing.zip")


def test_written_exports_load_back_and_keep_the_simulated_label(tmp_path):
    t = np.arange(2000) / 200.0
    acc = np.column_stack([0.3 * np.sin(t), np.zeros_like(t), np.full_like(t, G)])
    gyr = np.column_stack([np.zeros_like(t), 0.05 * np.cos(t), np.zeros_like(t)])
    mag = np.tile([20.0, 0.0, -40.0], (2000, 1))
    for simulated in (True, False):
        rec = Recording(t=t, acc=acc, gyr=gyr, mag=mag, name="demo", simulated=simulated, mag_rate=50.0)
        path = phyphox.write_phyphox_export(rec, tmp_path / f"{simulated}.zip", rates={"gyr": 100.0},
                                            offsets={"gyr": 0.004}, sep="\t", decimal=",")
        back = phyphox.load_phyphox(path)
        assert back.simulated is simulated and ("(simulated)" in back.label) is simulated
        assert np.allclose(back.acc, timing.resample(t, acc, back.t + 0.004), atol=1e-8)
        assert back.fs == pytest.approx(100.0) and back.mag_rate == pytest.approx(50.0)


def test_rest_is_found_after_a_tap_and_segments_can_be_given(tmp_path):
    t = np.arange(0, 12, 0.01)
    gyr = np.zeros((t.size, 3))
    gyr[t < 0.3, 0] = 2.0  # the tap that started the recording
    gyr[t > 6.0, 2] = 1.0  # then the motion
    t0, t1 = timing.detect_rest(t, gyr)
    # a 0.25 s moving mean below 0.1 rad/s: at most 1 of 25 samples of the tap (2 rad/s) or the motion (1 rad/s)
    assert t0 == pytest.approx(0.41, abs=0.015) and t1 == pytest.approx(5.90, abs=0.015)
    assert timing.detect_rest(t, np.ones((t.size, 3))) is None
    rec = phyphox.load_phyphox(write_folder(tmp_path, export_files()), segments={"first": (0.0, 1.0)})
    assert rec.segments == {"first": (0.0, 1.0)}
    with pytest.raises(IMULabError, match="outside the recording"):
        phyphox.load_phyphox(tmp_path, segments={"late": (50.0, 60.0)})


# --- resampling and tables ------------------------------------------------------------------------
def test_resample_linear_and_hold():
    t = np.array([0.0, 1.0, 3.0])
    x = np.array([[0.0], [2.0], [6.0]])
    assert np.allclose(timing.resample(t, x, [0.5, 2.0, 3.0]), [[1.0], [4.0], [6.0]])
    assert np.allclose(timing.resample(t, x, [0.5, 2.0, 3.0], "hold"), [[0.0], [2.0], [6.0]])
    with pytest.raises(IMULabError, match="linear"):
        timing.resample(t, x, [1.0], "cubic")


def test_held_rate_counts_changes():
    t = np.arange(1001) / 100.0
    x = np.repeat(np.arange(501.0), 2)[:1001, None] * [1, 0, 0]
    assert timing.held_rate(x, t) == pytest.approx(50.0)
    assert timing.held_rate(np.zeros((10, 3)), t[:10]) is None


def test_read_table_detects_separator_and_decimal_comma():
    header, data = tables.read_table('# a comment\n"a";"b"\n1,5;2E-1\n\n;NaN\n')
    assert header == ["a", "b"]
    assert np.allclose(data[0], [1.5, 0.2]) and np.isnan(data[1]).all()
    header, data = tables.read_table("1\t2\n3\t4\n")
    assert header is None and data.tolist() == [[1.0, 2.0], [3.0, 4.0]]
    with pytest.raises(IMULabError, match="line 10: 2 fields"):
        tables.read_table("a,b,c\n" + "1,2,3\n" * 8 + "4,5\n")  # a cut-off last line
    with pytest.raises(IMULabError, match="line 2, column 2: 'x'"):
        tables.read_table("a,b\n1,x\n")


# --- generic CSV and .mat with units ---------------------------------------------------------------
def generic_rows(n=400, fs=100.0):
    t_ms = 1000 * np.arange(n) / fs + 5e8  # a logger's clock in ms
    acc_g = np.column_stack([0.1 * np.sin(np.arange(n) / 20), np.zeros(n), np.ones(n)])
    gyr_dps = np.column_stack([np.zeros(n), 180 * np.sin(np.arange(n) / 30), np.full(n, 1.0)])
    mag_gauss = np.tile([0.2, 0.0, -0.45], (n, 1))
    return t_ms, acc_g, gyr_dps, mag_gauss


def write_generic(path, sep=","):
    t_ms, a, w, m = generic_rows()
    head = ["time_ms", "ax", "ay", "az", "gx", "gy", "gz", "mx", "my", "mz"]
    rows = [sep.join(f"{v:.10g}" for v in (tk, *ra, *rw, *rm)) for tk, ra, rw, rm in zip(t_ms, a, w, m, strict=True)]
    path.write_text("\n".join([sep.join(head), *rows]) + "\n")
    return path


COLUMNS = {"t": "time_ms", "acc": ["ax", "ay", "az"], "gyr": ["gx", "gy", "gz"], "mag": ["mx", "my", "mz"]}
UNITS = {"t": "ms", "acc": "g", "gyr": "deg/s", "mag": "gauss"}


def test_generic_csv_with_a_column_mapping_and_declared_units(tmp_path):
    path = write_generic(tmp_path / "log.csv")
    rec = files.load_csv(path, COLUMNS, UNITS)
    t_ms, a, w, m = generic_rows()
    assert rec.t[0] == 0.0 and rec.fs == pytest.approx(100.0)
    assert np.allclose(rec.acc, a * 9.80665) and np.allclose(rec.gyr, np.radians(w)) and np.allclose(rec.mag, m * 100)
    by_index = files.load_csv(path, {"t": 0, "acc": [1, 2, 3], "gyr": [4, 5, 6], "mag": [7, 8, 9]}, UNITS)
    assert np.array_equal(by_index.acc, rec.acc)
    swapped = files.load_csv(path, {**COLUMNS, "acc": ["AY", "AX", "az"]}, UNITS)  # names match case-blind
    assert np.array_equal(swapped.acc[:, 1], rec.acc[:, 0])
    assert "accelerometer in g" in rec.provenance and "gyroscope in deg/s" in rec.provenance


@pytest.mark.parametrize(
    ("channel", "declared", "fits"),
    [("acc", "m/s^2", "'g'"), ("gyr", "rad/s", "'deg/s'"), ("mag", "uT", "'gauss'"), ("t", "s", "'ms'")],
)
def test_units_that_do_not_fit_stop_with_the_unit_that_would(tmp_path, channel, declared, fits):
    path = write_generic(tmp_path / "log.csv")
    with pytest.raises(IMULabError, match=rf"does not look like .*fit {fits}.*check_units=False") as e:
        files.load_csv(path, COLUMNS, {**UNITS, channel: declared})
    assert f"units={{'{channel}': {fits}}}" in str(e.value)


def test_auto_units_convert_and_say_so(tmp_path):
    rec = files.load_csv(write_generic(tmp_path / "log.csv"), COLUMNS, "auto")
    ref = files.load_csv(tmp_path / "log.csv", COLUMNS, UNITS)
    assert np.array_equal(rec.acc, ref.acc) and np.array_equal(rec.t, ref.t)
    assert "time in ms, accelerometer in g, gyroscope in deg/s, magnetometer in gauss" in rec.provenance
    raw = files.load_csv(tmp_path / "log.csv", COLUMNS, {"t": "ms"}, check_units=False)
    assert np.allclose(np.linalg.norm(raw.acc, axis=1).mean(), 1.0, atol=0.01)


def test_convert_units_on_its_own():
    one_g = np.tile([0.0, 0.0, 1.0], (10, 1))
    x, unit = units.convert_units(one_g, "acc", "g")
    assert unit == "g" and np.allclose(x[:, 2], 9.80665)
    assert units.convert_units(one_g, "acc", "auto")[1] == "g"
    assert units.convert_units(one_g * 1000, "acc", "auto")[1] == "mg"
    assert units.convert_units(np.tile([0.0, 0.0, 5e-5], (3, 1)), "mag", "auto")[1] == "t"
    with pytest.raises(IMULabError, match="without.*g"):
        units.convert_units(one_g * 0.01, "acc", "m/s^2")
    with pytest.raises(IMULabError, match="unknown gyroscope unit 'rpm'"):
        units.convert_units(one_g, "gyr", "rpm")


def test_generic_csv_time_column_or_rate(tmp_path):
    path = write_generic(tmp_path / "log.csv", sep=";")
    cols = {k: v for k, v in COLUMNS.items() if k != "t"}
    with pytest.raises(IMULabError, match="sample rate fs"):
        files.load_csv(path, cols, UNITS)
    rec = files.load_csv(path, cols, UNITS, fs=50.0)
    assert rec.fs == pytest.approx(50.0) and rec.t[-1] == pytest.approx(399 / 50)
    resampled = files.load_csv(path, COLUMNS, UNITS, fs=40.0)
    assert np.allclose(np.diff(resampled.t), 0.025) and resampled.t[-1] <= 3.99 + 1e-9
    with pytest.raises(IMULabError, match="no column 'nope'; the columns are 'time_ms', 'ax'"):
        files.load_csv(path, {**COLUMNS, "t": "nope"}, UNITS)


def test_generic_mat_with_variable_names(tmp_path):
    n, fs = 500, 2000 / 7
    acc = np.tile([0.0, 0.0, G], (n, 1))
    mag = np.repeat(np.tile([15.0, 0.0, -41.0], (n // 2, 1)) + np.arange(n // 2)[:, None] * 0.01, 2, axis=0)
    scipy.io.savemat(tmp_path / "trial.mat", {"imu_acc": acc, "imu_gyr": np.zeros((n, 3)), "imu_mag": mag,
                                              "sampling_rate": np.array([[fs]])})
    rec = files.load_mat(tmp_path / "trial.mat", {"acc": "imu_acc", "gyr": "imu_gyr", "mag": "imu_mag"},
                           fs="sampling_rate")
    assert rec.fs == pytest.approx(fs) and rec.mag_rate == pytest.approx(fs / 2, rel=0.01)
    scipy.io.savemat(tmp_path / "split.mat", {"time": np.arange(n) / 100.0, "ax": acc[:, 0], "ay": acc[:, 1],
                                              "az": acc[:, 2], "w": np.zeros((3, n))})
    rec = files.load_mat(tmp_path / "split.mat", {"t": "time", "acc": ["ax", "ay", "az"], "gyr": "w"})
    assert rec.fs == pytest.approx(100.0) and rec.acc.shape == (n, 3)
    with pytest.raises(IMULabError, match="no variable 'gx'"):
        files.load_mat(tmp_path / "split.mat", {"acc": ["ax", "ay", "az"], "gyr": ["gx", "gy", "gz"]}, fs=100.0)


# --- fuzzing: load, or a clear IMULabError; never anything else ---------------------------------------
FUZZ = settings(max_examples=60, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])
TOKEN = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(-20, 20).map(lambda x: num(x)),
    st.floats(-20, 20).map(lambda x: num(x, ",")),
    st.sampled_from(["", "NaN", '"x"', "1e999", "-", "1,2", "0x10", " "]),
    st.text(max_size=4),
)


def _loads_or_refuses(fn):
    try:
        rec = fn()
    except IMULabError:
        return
    assert isinstance(rec, Recording)
    assert np.all(np.isfinite(rec.acc)) and (rec.gyr is None or np.all(np.isfinite(rec.gyr)))


@FUZZ
@given(st.text(max_size=300))
def test_fuzz_csv_on_any_text(text):
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "x.csv"
        path.write_text(text, encoding="utf-8", errors="replace")
        _loads_or_refuses(lambda: files.load_csv(path, {"t": 0, "acc": [1, 2, 3], "gyr": [4, 5, 6]}))
        _loads_or_refuses(lambda: files.load_csv(path, {"acc": [0, 1, 2]}, "auto", fs=100.0))


ROW = st.tuples(st.floats(0.0, 0.05), st.lists(st.floats(-15, 15), min_size=3, max_size=3))
JUNK = st.one_of(st.none(), st.tuples(st.integers(0, 39), st.integers(0, 3), TOKEN))


@FUZZ
@given(st.sampled_from(VARIANTS), st.lists(ROW, max_size=40), JUNK, st.floats(0, 0.02))
def test_fuzz_csv_and_phyphox_on_table_like_text(variant, rows, junk, shift):
    """Mostly well-formed exports (increasing times, numbers in range), at most one junk cell."""
    sep, decimal = variant
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        for name, offset in (("Accelerometer", 0.0), ("Gyroscope", shift)):
            t, lines = offset, [sep.join(f'"{h}"' for h in HEADERS[name])]
            for k, (dt, xyz) in enumerate(rows):
                t += dt
                fields = [num(t, decimal), *(num(v, decimal) for v in xyz)]
                if junk is not None and junk[0] == k and name == "Accelerometer":
                    fields[junk[1]] = junk[2]
                lines.append(sep.join(fields))
            (d / f"{name}.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
        _loads_or_refuses(lambda: phyphox.load_phyphox(d))
        _loads_or_refuses(lambda: files.load_csv(d / "Accelerometer.csv",
                                                   {"t": 0, "acc": [1, 2, 3]}, "auto"))


@FUZZ
@given(st.binary(max_size=300), st.booleans())
def test_fuzz_phyphox_on_any_bytes(data, as_zip):
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        if as_zip:
            path = write_zip(d / "x.zip", {"Accelerometer.csv": data.decode("latin-1"), "Gyroscope.csv": "1,2,3,4\n"})
        else:
            path = d / "x.zip"
            path.write_bytes(b"PK\x03\x04" + data)
        _loads_or_refuses(lambda: phyphox.load_phyphox(path))


def test_an_export_keeps_the_name_and_credit_of_its_source(tmp_path):
    t = np.arange(400) / 200.0
    acc = np.tile([0.0, 0.0, G], (t.size, 1))
    gyr = np.zeros((t.size, 3))
    credit = "BROAD trial 02 (Laidig et al. 2021), CC BY 4.0;\\n resampled"
    rec = Recording(t=t, acc=acc, gyr=gyr, name="BROAD 02", provenance=credit.replace("\\n", "\n"))
    back = phyphox.load_phyphox(phyphox.write_phyphox_export(rec, tmp_path / "e.zip"))
    assert back.name == "phyphox e"  # named as the export it is
    assert "written from BROAD 02: BROAD trial 02 (Laidig et al. 2021), CC BY 4.0; resampled" in back.provenance
    assert phyphox.load_phyphox(tmp_path / "e.zip", name="mine").name == "mine"


def test_segments_by_hand_keep_the_found_rest_and_may_not_overrun_the_recording(tmp_path):
    t = np.arange(0, 30, 0.01)
    gyr = np.zeros((t.size, 3))
    gyr[t > 8.0, 2] = 1.0  # still for 8 s, then turning
    acc = np.tile([0.0, 0.0, G], (t.size, 1))
    path = phyphox.write_phyphox_export(Recording(t=t, acc=acc, gyr=gyr, name="turns"), tmp_path / "e.zip")
    rec = phyphox.load_phyphox(path, segments={"turning": (9.0, 30.5)})  # half a second past the end: cut
    assert set(rec.segments) == {"rest", "turning"}
    assert rec.segments["rest"][1] == pytest.approx(7.9, abs=0.15)
    assert rec.segments["turning"] == (9.0, pytest.approx(rec.t[-1]))
    mine = phyphox.load_phyphox(path, segments={"rest": (1.0, 5.0)})
    assert mine.segments == {"rest": (1.0, 5.0)}  # a rest given by hand is kept as given
    with pytest.raises(IMULabError, match=r"runs past the recording, which lasts from 0.00 to 29.9\d s"):
        phyphox.load_phyphox(path, segments={"rest": (0.0, 200.0)})


def test_common_span_is_the_latest_start_to_the_earliest_end(tmp_path):
    series = phyphox.read_phyphox(write_folder(tmp_path, export_files()))
    t0, t1 = phyphox.common_span(series)
    assert t0 == max(s.t[0] for s in series.values()) and t1 == min(s.t[-1] for s in series.values())
    rec = phyphox.load_phyphox(tmp_path)
    assert t1 - t0 - rec.duration == pytest.approx(0.0, abs=1 / rec.fs)
    with pytest.raises(IMULabError, match="no sensors"):
        phyphox.common_span({})


@pytest.mark.parametrize("factor, unit", [(1.0, "ut"), (0.01, "gauss"), (0.001, "mt")])
def test_auto_tells_gauss_from_millitesla(factor, unit):
    # a field of 25 to 65 uT in each unit: gauss (x 100 uT) and mT (x 1000 uT) must not both fit, and mT was
    # once taken for gauss (5 uT instead of 50)
    rng = np.random.default_rng(1)
    u = rng.normal(size=(300, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    for field_uT in (25.0, 50.0, 65.0):
        x, found = units.convert_units(field_uT * factor * u, "mag", "auto")
        assert found == unit
        np.testing.assert_allclose(np.median(np.linalg.norm(x, axis=1)), field_uT)
