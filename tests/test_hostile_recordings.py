"""Hostile and damaged inputs to the recording loaders (issue 16): every one a clear IMULabError, fast, small.

Damaged files (cut off, empty, a flipped byte, the wrong kind), headers of the wrong shape, mappings
that make no sense, zip and npz "bombs" (a small file that unpacks to gigabytes: refused before any
of it is read, with the peak memory measured), BROAD files with text or gauss, names that would
write outside the cache, and downloads that send too much or trickle (a loopback HTTP server in a
thread, stopped by the test). Nothing here touches the internet or writes more than a few MB.
"""

import io
import json
import threading
import time
import tracemalloc
import warnings
import zipfile
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np
import pytest
import scipy.io
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from imu_lab import G, IMULabError, Recording, load_recording
from imu_lab.recordings import datasets, files, phyphox, tables
from imu_lab.recordings.datasets import BroadTrial

N, FS = 200, 100.0
T = np.arange(N) / FS
ACC = np.tile([0.0, 0.0, G], (N, 1)) + 0.01 * np.sin(np.arange(N))[:, None]
GYR = 0.01 * np.cos(np.arange(N))[:, None] * np.ones(3)
MAG = np.tile([20.0, 0.0, -40.0], (N, 1))
QUICK = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def recording(**kw) -> Recording:
    return Recording(**{"t": T, "acc": ACC, "gyr": GYR, "mag": MAG, "name": "hostile", "mag_rate": FS, **kw})


@pytest.fixture(autouse=True)
def _offline(monkeypatch, tmp_path):
    """Nothing here may reach the internet or the user's cache."""
    monkeypatch.setenv(datasets.ENV_BROAD_URL, "http://127.0.0.1:9/nowhere/")
    monkeypatch.setenv(datasets.ENV_DATA, str(tmp_path / "default-data"))


@pytest.fixture(scope="module")
def npz_bytes(tmp_path_factory):
    return recording(segments={"rest": (0.0, 1.0)}).save(tmp_path_factory.mktemp("npz") / "r.npz").read_bytes()


@pytest.fixture(scope="module")
def phyphox_bytes(tmp_path_factory):
    path = phyphox.write_phyphox_export(recording(), tmp_path_factory.mktemp("phyphox") / "export.zip")
    return path.read_bytes()


def peak_mib(f, *args, **kw):
    """Run ``f`` (expecting an IMULabError) and return (the error, the peak of traced memory in MiB)."""
    tracemalloc.start()
    try:
        with pytest.raises(IMULabError) as e:
            f(*args, **kw)
        return e.value, tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()


def write_npz(path, header, **arrays):
    np.savez(path, header=np.array(header if isinstance(header, str) else json.dumps(header)), **arrays)
    return path


def good_header(**kw):
    return {"format": "imu-lab recording", "version": 1, "name": "x", "provenance": "", "simulated": False,
            "mag_rate": None, "segments": {}, "extras": [], **kw}


# --- load_recording: damaged files ----------------------------------------------------------
def test_a_saved_recording_still_loads_and_keeps_its_unit_check_setting(tmp_path):
    back = load_recording(recording().save(tmp_path / "ok.npz"))
    np.testing.assert_array_equal(back.acc, ACC)
    unchecked = Recording(t=T, acc=ACC / G, gyr=GYR, check_units=False).save(tmp_path / "g.npz")
    with np.load(unchecked) as z:
        assert json.loads(str(z["header"]))["check_units"] is False
    assert len(load_recording(unchecked)) == N  # made unchecked, loaded unchecked
    with pytest.raises(IMULabError, match=r"does not look like m/s\^2.*load_recording\(path, check_units=False\)"):
        load_recording(unchecked, check_units=True)


@pytest.mark.parametrize("cut", [0.1, 0.5, 0.9, 0.99])
def test_a_cut_off_npz_is_refused(npz_bytes, tmp_path, cut):
    path = tmp_path / "cut.npz"
    path.write_bytes(npz_bytes[: int(len(npz_bytes) * cut)])
    with pytest.raises(IMULabError, match="not an imu-lab recording.*damaged"):
        load_recording(path)


def test_an_empty_npz_is_refused(tmp_path):
    (tmp_path / "empty.npz").write_bytes(b"")
    with pytest.raises(IMULabError, match=r"empty \(0 bytes\)"):
        load_recording(tmp_path / "empty.npz")


def test_a_flipped_byte_in_the_compressed_data_is_refused(npz_bytes, tmp_path):
    z = zipfile.ZipFile(io.BytesIO(npz_bytes))
    info = z.getinfo("acc.npy")
    start = info.header_offset + 30 + len(info.filename.encode()) + len(info.extra)  # the member's data
    bad = bytearray(npz_bytes)
    bad[start + info.compress_size // 2] ^= 0x55
    (tmp_path / "flip.npz").write_bytes(bytes(bad))
    with pytest.raises(IMULabError, match="damaged or not a NumPy .npz"):
        load_recording(tmp_path / "flip.npz")


def test_an_npy_renamed_npz_and_other_files_are_refused(tmp_path):
    np.save(tmp_path / "a.npy", ACC)
    (tmp_path / "a.npy").rename(tmp_path / "a.npz")
    with pytest.raises(IMULabError, match=r"single NumPy array \(.npy"):
        load_recording(tmp_path / "a.npz")
    (tmp_path / "text.npz").write_text("t,ax\n0,1\n")
    with pytest.raises(IMULabError, match="not a zip archive"):
        load_recording(tmp_path / "text.npz")
    (tmp_path / "folder.npz").mkdir()
    with pytest.raises(IMULabError, match="is a folder"):
        load_recording(tmp_path / "folder.npz")
    with pytest.raises(IMULabError, match="needs the path of a file"):
        load_recording(None)


@pytest.mark.parametrize("header, pattern", [
    ([1, 2, 3], "header is list, not a JSON object"),
    ("42", "header is int"),
    (good_header(name=None), "'name' is None"),
    (good_header(simulated="false"), r"'simulated' is 'false' \(str\); it must be true/false"),
    (good_header(simulated=1), r"'simulated' is 1 \(int\)"),
    (good_header(version="1"), "version is '1', not a whole number"),
    (good_header(mag_rate="fast"), "'mag_rate' is 'fast'"),
    (good_header(segments=[[0, 1]]), "'segments' is"),
    (good_header(segments={"rest": "0-1"}), "segment 'rest' is '0-1'"),
    (good_header(extras=["true_gyr"]), r"extras \['true_gyr'\] that it has no arrays for"),
    (good_header(extras=[3]), "extras .* must be names"),
    (good_header(units={"acc": "g"}), "declares acc in 'g'"),
    ({k: v for k, v in good_header().items() if k != "provenance"}, "header lacks provenance"),
    (good_header(check_units="no"), "'check_units' is 'no'"),
])
def test_headers_of_the_wrong_shape_are_refused(tmp_path, header, pattern):
    path = write_npz(tmp_path / "h.npz", header, t=T, acc=ACC, gyr=GYR)
    with pytest.raises(IMULabError, match=pattern):
        load_recording(path)


def test_missing_arrays_and_a_header_that_is_no_text_are_refused(tmp_path):
    np.savez(tmp_path / "no_acc.npz", header=np.array(json.dumps(good_header())), t=T)
    with pytest.raises(IMULabError, match="has no 'acc' array"):
        load_recording(tmp_path / "no_acc.npz")
    np.savez(tmp_path / "num.npz", header=np.arange(3), t=T, acc=ACC)
    with pytest.raises(IMULabError, match="header is a int64 array"):
        load_recording(tmp_path / "num.npz")


def test_an_npz_in_g_or_deg_per_s_is_checked_on_load(tmp_path):
    """A file without check_units in its header (older, or hand-made) is checked like a new recording."""
    with pytest.raises(IMULabError, match=r"acc does not look like m/s\^2.*fit g"):
        load_recording(write_npz(tmp_path / "g.npz", good_header(), t=T, acc=ACC / G, gyr=GYR))
    spin = np.tile(np.degrees([0.0, 0.0, 3.0]), (N, 1))
    with pytest.raises(IMULabError, match="gyr does not look like rad/s.*deg/s"):
        load_recording(write_npz(tmp_path / "deg.npz", good_header(), t=T, acc=ACC, gyr=spin))
    assert len(load_recording(tmp_path / "deg.npz", check_units=False)) == N


def npy_header(shape, dtype="<f8") -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": dtype, "fortran_order": False, "shape": shape})
    return buf.getvalue()  # the magic string and the header, as np.save writes them


def test_an_npz_bomb_is_refused_before_it_is_read(tmp_path):
    """A few-MB .npz whose acc declares 200 million rows (4.8 GB): refused from the .npy header alone."""
    path = tmp_path / "bomb.npz"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as z:
        z.writestr("header.npy", _npy(np.array(json.dumps(good_header()))))
        z.writestr("t.npy", _npy(T))
        with z.open("acc.npy", "w", force_zip64=True) as f:
            f.write(npy_header((200_000_000, 3)))
            block = bytes(1 << 20)
            for _ in range(8):  # 8 MB of zeros (the rest of the 4.8 GB is missing: numpy would allocate it all)
                f.write(block)
    assert path.stat().st_size < 1 << 20
    err, peak = peak_mib(load_recording, path)
    assert "would unpack to 4578 MiB" in str(err) and "'acc'" in str(err) and "10 million samples" in str(err)
    assert peak < 20, f"{peak:.0f} MiB traced while refusing a bomb"


def _npy(a) -> bytes:
    buf = io.BytesIO()
    np.save(buf, a)
    return buf.getvalue()


# --- Recording: complex numbers ---------------------------------------------------------------
@pytest.mark.parametrize("channel", ["t", "acc", "gyr", "mag", "ref_quat"])
def test_complex_channels_are_refused_by_name(channel):
    values = {"t": T, "acc": ACC, "gyr": GYR, "mag": MAG, "ref_quat": np.tile([1.0, 0, 0, 0], (N, 1))}
    values[channel] = values[channel] + 0j
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy ComplexWarning on the way
        with pytest.raises(IMULabError, match=f"{channel} holds complex numbers.*np.real"):
            Recording(**values)


# --- load_csv, load_mat: mappings -------------------------------------------------------------
def write_csv(path):
    rows = np.column_stack([T, ACC, GYR])
    path.write_text("t,ax,ay,az,gx,gy,gz\n" + "\n".join(",".join(f"{v:.6g}" for v in r) for r in rows) + "\n")
    return path


COLS = {"t": "t", "acc": ["ax", "ay", "az"], "gyr": ["gx", "gy", "gz"]}


@pytest.mark.parametrize("columns, pattern", [
    ({**COLS, "acc": None}, r"columns\['acc'\] must list 3 columns .* got None"),
    ({**COLS, "gyr": 5}, r"columns\['gyr'\] must list 3 columns"),
    ({**COLS, "acc": ["ax", None, "az"]}, r"columns\['acc'\] must list 3 columns"),
    ({**COLS, "t": ["t"]}, r"columns\['t'\] must name one column"),
    ({**COLS, "gyr": ["ax", "ay", "az"]}, "map one column to two places.*'ax' to accelerometer and gyroscope"),
    ({**COLS, "gyr": [1, 2, 3]}, "'ax' to accelerometer and gyroscope"),
    ({**COLS, "t": "ax"}, "'ax' to accelerometer and time"),
    ({**COLS, "acc": ["ax", "ax", "az"]}, "'ax' to accelerometer and accelerometer"),
])
def test_csv_mappings_that_make_no_sense_are_refused(tmp_path, columns, pattern):
    with pytest.raises(IMULabError, match=pattern):
        files.load_csv(write_csv(tmp_path / "log.csv"), columns)


def test_csv_without_a_path_is_refused(tmp_path):
    for bad in (None, 3, ""):
        with pytest.raises(IMULabError, match="load_csv needs the path of a file"):
            files.load_csv(bad, COLS)
    with pytest.raises(IMULabError, match="is a folder"):
        files.load_csv(tmp_path, COLS)
    assert len(files.load_csv(write_csv(tmp_path / "log.csv"), COLS)) == N  # the right mapping still loads


@pytest.mark.parametrize("variables, pattern", [
    ({"acc": None}, r"variables\['acc'\] must be one variable of shape \(N, 3\).*got None"),
    ({"acc": 3}, r"variables\['acc'\] must be one variable"),
    ({"acc": "imu_acc", "gyr": ["gx", 2, "gz"]}, r"variables\['gyr'\]"),
    ({"acc": "imu_acc", "t": None}, r"variables\['t'\] must be one variable name"),
    ({"acc": "imu_acc", "gyr": "imu_acc"}, "map one variable to two places.*'imu_acc' to accelerometer and gyroscope"),
])
def test_mat_mappings_that_make_no_sense_are_refused(tmp_path, variables, pattern):
    path = tmp_path / "log.mat"
    scipy.io.savemat(path, {"imu_acc": ACC, "imu_gyr": GYR, "time": T})
    with pytest.raises(IMULabError, match=pattern):
        files.load_mat(path, variables, fs=FS)
    with pytest.raises(IMULabError, match="load_mat needs the path"):
        files.load_mat(None, {"acc": "imu_acc"})
    assert len(files.load_mat(path, {"acc": "imu_acc", "gyr": "imu_gyr"}, fs=FS)) == N


# --- phyphox: damaged zips, repeated names, bombs ---------------------------------------------------
def test_a_phyphox_export_with_a_flipped_byte_is_refused(phyphox_bytes, tmp_path):
    z = zipfile.ZipFile(io.BytesIO(phyphox_bytes))
    info = z.getinfo("Accelerometer.csv")
    start = info.header_offset + 30 + len(info.filename.encode()) + len(info.extra)
    for k, where in enumerate((start + 2, start + info.compress_size // 2)):
        bad = bytearray(phyphox_bytes)
        bad[where] ^= 0xA5
        (tmp_path / f"flip{k}.zip").write_bytes(bytes(bad))
        with pytest.raises(IMULabError, match="damaged zip file.*export it again"):
            phyphox.load_phyphox(tmp_path / f"flip{k}.zip")


def test_a_repeated_member_name_is_refused(phyphox_bytes, tmp_path):
    path = tmp_path / "twice.zip"
    path.write_bytes(phyphox_bytes)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # zipfile warns about the duplicate name it writes
        with zipfile.ZipFile(path, "a") as z:
            z.writestr("Accelerometer.csv", "whatever")
    with pytest.raises(IMULabError, match=r"2 files named Accelerometer.csv .*twice in the zip's directory"):
        phyphox.load_phyphox(path)


def test_one_file_name_in_two_folders_is_refused_in_a_zip_and_a_folder(phyphox_bytes, tmp_path):
    src = zipfile.ZipFile(io.BytesIO(phyphox_bytes))
    path = tmp_path / "two.zip"
    with zipfile.ZipFile(path, "w") as z:
        for folder in ("run1", "run2"):
            for info in src.infolist():
                z.writestr(f"{folder}/{info.filename}", src.read(info))
    with pytest.raises(IMULabError, match=r"run1/Accelerometer.csv, run2/Accelerometer.csv.*different folders"):
        phyphox.load_phyphox(path)
    src.extractall(tmp_path / "dir" / "a")
    src.extractall(tmp_path / "dir" / "b")
    with pytest.raises(IMULabError, match="files named Accelerometer.csv"):
        phyphox.load_phyphox(tmp_path / "dir")
    assert len(phyphox.load_phyphox(tmp_path / "dir" / "a")) > 2  # one export alone still loads


def _bomb_zip(path: Path, member: str, size: int, head: bytes = b"") -> Path:
    """A zip whose ``member`` unpacks to ``size`` bytes (a repeated line: deflate shrinks it ~1000x)."""
    line = b"1.0E0,0.0E0,0.0E0,9.81E0\n"
    block = line * (1 << 16)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as z:
        with z.open(member, "w", force_zip64=True) as f:
            f.write(head)
            done = len(head)
            while done < size:
                part = block[: size - done]
                f.write(part)
                done += len(part)
    return path


def test_a_phyphox_zip_bomb_is_refused_before_it_is_read(tmp_path):
    size = tables.MAX_CSV_BYTES + (16 << 20)
    path = _bomb_zip(tmp_path / "bomb.zip", "Accelerometer.csv", size,
                     b'"Time (s)","Acceleration x (m/s^2)","Acceleration y (m/s^2)","Acceleration z (m/s^2)"\n')
    assert path.stat().st_size < 4 << 20
    err, peak = peak_mib(phyphox.load_phyphox, path)
    assert "Accelerometer.csv would unpack to 272 MiB, more than the 256 MiB" in str(err)
    assert "million rows" in str(err)
    assert peak < 20, f"{peak:.0f} MiB traced while refusing a bomb"
    from imu_lab.recordings import sensorlogger

    err, peak = peak_mib(sensorlogger.load_sensorlogger, path)  # the same reader
    assert "would unpack to 272 MiB" in str(err) and peak < 20


def test_the_export_size_limits_hold_together_and_in_a_folder(tmp_path, monkeypatch):
    monkeypatch.setattr(tables, "MAX_CSV_BYTES", 1 << 20)
    monkeypatch.setattr(tables, "MAX_EXPORT_BYTES", 2 << 20)
    path = tmp_path / "three.zip"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for name in ("Accelerometer.csv", "Gyroscope.csv", "Magnetometer.csv"):
            z.writestr(name, b"x" * (900 << 10))
    with pytest.raises(IMULabError, match="its CSV files would unpack to 3 MiB, more than the 2 MiB an export"):
        phyphox.load_phyphox(path)
    (tmp_path / "dir").mkdir()
    (tmp_path / "dir" / "Accelerometer.csv").write_bytes(b"x" * (2 << 20))
    with pytest.raises(IMULabError, match="Accelerometer.csv would unpack to 2 MiB"):
        phyphox.load_phyphox(tmp_path / "dir")


def test_phyphox_and_sensor_logger_without_a_path_are_refused():
    from imu_lab.recordings import sensorlogger

    with pytest.raises(IMULabError, match="load_phyphox needs the path"):
        phyphox.load_phyphox(None)
    with pytest.raises(IMULabError, match="load_sensorlogger needs the path"):
        sensorlogger.load_sensorlogger(None)


# --- course.py key --recording -------------------------------------------------------------------
def test_the_key_command_explains_a_damaged_recording_and_exits_2(npz_bytes, phyphox_bytes, tmp_path, capsys):
    from tools import classroom

    bad = tmp_path / "cut.npz"  # what `python course.py key 03 --recording cut.npz` runs (tools/classroom.py)
    bad.write_bytes(npz_bytes[: len(npz_bytes) // 2])
    assert classroom.main(["key", "03", "--recording", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "not an imu-lab recording" in err and "Traceback" not in err
    flipped = bytearray(phyphox_bytes)
    flipped[len(flipped) // 3] ^= 0xFF
    (tmp_path / "flip.zip").write_bytes(bytes(flipped))
    assert classroom.main(["key", "03", "--recording", str(tmp_path / "flip.zip")]) == 2
    assert "damaged zip file" in capsys.readouterr().err


# --- BROAD files and the cache ---------------------------------------------------------------------
def broad_file(path, **change):
    d = {"imu_acc": ACC, "imu_gyr": GYR, "imu_mag": MAG, "opt_quat": np.tile([1.0, 0, 0, 0], (N, 1)),
         "movement": np.zeros((N, 1)), "sampling_rate": np.array([[FS]])}
    d.update(change)
    scipy.io.savemat(path, d)
    return path


@pytest.mark.parametrize("change, pattern", [
    ({"imu_acc": np.array(["not numbers"])}, r"'imu_acc' holds text \(a MATLAB char array\)"),
    ({"imu_mag": MAG / 100}, r"imu_mag does not look like uT.*fit gauss.*Multiply imu_mag by 100"),
    ({"sampling_rate": np.array([[1e-9]])}, "sampling_rate must be one number from 1 Hz to 20000 Hz"),
    ({"sampling_rate": np.array([[1e12]])}, r"sampling_rate must be one number .*got \[1000000000000.0\]"),
    ({"sampling_rate": np.array(["fast"])}, "'sampling_rate' holds text"),
    ({"movement": np.array(["yes"])}, "'movement' holds text"),
])
def test_broad_files_with_text_gauss_or_a_wild_rate_are_refused(tmp_path, change, pattern):
    with pytest.raises(IMULabError, match=pattern):
        datasets.read_broad_mat(broad_file(tmp_path / "b.mat", **change))


def test_a_broad_file_in_the_right_units_still_loads(tmp_path):
    rec = datasets.read_broad_mat(broad_file(tmp_path / "b.mat"))
    assert len(rec) == N and rec.fs == pytest.approx(FS)
    strong = datasets.read_broad_mat(broad_file(tmp_path / "m.mat", imu_mag=MAG * 20))  # a magnet: ~900 uT
    assert np.median(np.linalg.norm(strong.mag, axis=1)) > 800
    with pytest.raises(IMULabError, match="read_broad_mat needs the path"):
        datasets.read_broad_mat(None)


def test_a_folder_where_the_cached_trial_should_be_is_refused(tmp_path):
    datasets.broad_path(2, tmp_path).mkdir(parents=True)
    with pytest.raises(IMULabError, match="is a folder, not the trial's file; move or remove"):
        datasets.fetch_broad(2, cache_dir=tmp_path, download=False)


@pytest.mark.parametrize("name", ["/../../../elsewhere/x", "../x", "a/b", "a\\b", ".hidden", "", "x..y", None,
                                  "C:evil"])
def test_a_trial_name_that_is_not_a_plain_file_name_is_refused(tmp_path, name):
    with pytest.raises(IMULabError, match="must be a plain file name"):
        BroadTrial(2, name, "0" * 40, 10)
    assert not (tmp_path.parent / "elsewhere").exists()
    with pytest.raises(IMULabError, match="size must be the file's length"):
        BroadTrial(2, "02_x", "0" * 40, -1)


# --- downloads: a size cap and a wall-clock limit -------------------------------------------------
class _Server:
    """A loopback HTTP server in a thread: ``body`` for every GET, sent at once or trickled."""

    def __init__(self, body: bytes, *, length: int | None = None, trickle: float = 0.0, slow_head: bool = False):
        self.stop = threading.Event()
        state = self

        class Handler(BaseHTTPRequestHandler):
            def do_GET(self):  # noqa: N802
                if slow_head:  # even the status line and headers, a byte at a time
                    try:
                        for b in b"HTTP/1.0 200 OK\r\nX-Slow: " + b"z" * 1000:
                            if state.stop.wait(trickle):
                                return
                            self.wfile.write(bytes([b]))
                            self.wfile.flush()
                    except OSError:
                        pass
                    return
                self.send_response(200)
                if length != -1:  # -1: no Content-Length (the body ends when the connection closes)
                    self.send_header("Content-Length", str(length if length is not None else len(body)))
                self.end_headers()
                try:
                    if not trickle:
                        self.wfile.write(body)
                        return
                    for k in range(len(body)):  # one byte at a time, until the client gives up or the test ends
                        if state.stop.wait(trickle):
                            return
                        self.wfile.write(body[k:k + 1])
                        self.wfile.flush()
                except OSError:
                    pass  # the client hung up

            def log_message(self, *args):
                pass

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.httpd.daemon_threads = True
        self.thread = threading.Thread(target=self.httpd.serve_forever, kwargs={"poll_interval": 0.02}, daemon=True)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/data_mat/"

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.httpd.shutdown()
        self.httpd.server_close()
        self.thread.join(5)


def test_a_download_longer_than_the_manifest_says_is_cut_off(tmp_path):
    body = b"x" * 300_000
    trial = BroadTrial(2, "02_fake", datasets.git_blob_sha1(body[:1000]), 1000)
    with _Server(body, length=None) as srv:  # announces 300 kB for a 1000-byte trial
        with pytest.raises(IMULabError, match="announces 300000 bytes, more than the 1000 bytes the manifest"):
            datasets.fetch_broad(trial, base_url=srv.url, cache_dir=tmp_path, progress=False)
    with _Server(body, length=-1) as srv:  # no length announced: the cap holds while reading
        err, peak = peak_mib(datasets.fetch_broad, trial, base_url=srv.url, cache_dir=tmp_path, progress=False)
    assert "the server sent more than the 1000 bytes the manifest gives this trial" in str(err)
    assert list((tmp_path / "broad").iterdir()) == []


def test_a_download_of_unknown_size_has_a_cap(tmp_path):
    trial = BroadTrial(13, "13_fake", "0" * 40, None)
    with _Server(b"x" * 10, length=datasets.MAX_UNKNOWN_DOWNLOAD + 1) as srv:
        with pytest.raises(IMULabError, match=r"more than the 67108864 bytes a trial of unknown size may have"):
            datasets.fetch_broad(trial, base_url=srv.url, cache_dir=tmp_path, progress=False)


def test_a_trickling_server_cannot_stretch_the_time_limit(tmp_path):
    body = b"y" * 200
    trial = BroadTrial(2, "02_fake", datasets.git_blob_sha1(body), len(body))
    with _Server(body, trickle=0.05) as srv:  # a byte every 50 ms: 10 s in all, each read well within 1 s
        t0 = time.monotonic()
        with pytest.raises(IMULabError, match=r"(?s)took longer than the time limit of 1 s;.*by hand"):
            datasets.fetch_broad(trial, base_url=srv.url, cache_dir=tmp_path, progress=False, timeout=1.0)
        assert time.monotonic() - t0 < 2.5
    with _Server(body, trickle=0.05, slow_head=True) as srv:  # headers that never end
        t0 = time.monotonic()
        with pytest.raises(IMULabError, match=r"took longer than the time limit of 1 s"):
            datasets.fetch_broad(trial, base_url=srv.url, cache_dir=tmp_path, progress=False, timeout=1.0)
        assert time.monotonic() - t0 < 2.5
    assert list((tmp_path / "broad").iterdir()) == []


def test_a_download_within_its_limits_still_works(tmp_path):
    body = b"z" * 5000
    trial = BroadTrial(2, "02_fake", datasets.git_blob_sha1(body), len(body))
    with _Server(body) as srv:
        path = datasets.fetch_broad(trial, base_url=srv.url, cache_dir=tmp_path, progress=False, timeout=5.0)
    assert path.read_bytes() == body


# --- properties: no damage gets past as anything but an IMULabError ------------------------------------
@QUICK
@given(where=st.floats(0, 1, exclude_max=True), xor=st.integers(1, 255))
def test_any_flipped_byte_in_an_npz_loads_or_is_an_imulaberror(npz_bytes, tmp_path, where, xor):
    bad = bytearray(npz_bytes)
    bad[int(where * len(bad))] ^= xor
    path = tmp_path / "f.npz"
    path.write_bytes(bytes(bad))
    try:
        assert isinstance(load_recording(path), Recording)
    except IMULabError:
        pass


@QUICK
@given(cut=st.integers(0, 10_000))
def test_any_cut_off_npz_is_an_imulaberror(npz_bytes, tmp_path, cut):
    path = tmp_path / "c.npz"
    path.write_bytes(npz_bytes[: min(cut, len(npz_bytes) - 1)])
    with pytest.raises(IMULabError):
        load_recording(path)


_LEAF = st.none() | st.booleans() | st.integers(-3, 3) | st.floats(allow_nan=False) | st.text(max_size=4)
_JSON = st.recursive(_LEAF, lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=4), inner,
                                                                                        max_size=3), max_leaves=6)


@QUICK
@given(key=st.sampled_from(sorted(good_header()) + ["units", "check_units"]), value=_JSON)
def test_any_header_value_loads_or_is_an_imulaberror(tmp_path, key, value):
    path = write_npz(tmp_path / "h.npz", good_header(**{key: value}), t=T, acc=ACC, gyr=GYR)
    try:
        assert isinstance(load_recording(path), Recording)
    except IMULabError:
        pass


@QUICK
@given(where=st.floats(0, 1, exclude_max=True), xor=st.integers(1, 255))
def test_any_flipped_byte_in_a_phyphox_zip_loads_or_is_an_imulaberror(phyphox_bytes, tmp_path, where, xor):
    bad = bytearray(phyphox_bytes)
    bad[int(where * len(bad))] ^= xor
    path = tmp_path / "f.zip"
    path.write_bytes(bytes(bad))
    try:
        assert isinstance(phyphox.load_phyphox(path), Recording)
    except IMULabError:
        pass
