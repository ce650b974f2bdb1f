"""BROAD: manifest, cache, download checks (against a loopback HTTP server) and the ENU -> NWU loader.

No test here touches the internet: an autouse fixture points the download URL at a closed port
on 127.0.0.1 and the data folder at a temporary folder; the download tests serve a file this
module writes itself in BROAD's structure.
"""

import hashlib
import socket
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import numpy as np
import pytest
import scipy.io

from imu_lab import G, IMULabError, wrap_angle
from imu_lab.recordings import datasets
from imu_lab.recordings.datasets import BroadTrial
from imu_lab.rotations import euler_to_quat, quat_rotate, quat_to_euler

FS = 2000 / 7
NAME = "02_undisturbed_slow_rotation_B"
M_ENU = np.array([0.0, 18.0, -45.0])  # the local field in ENU: north 18 uT, 45 uT down
NAN_ROWS = np.r_[0:10, 300:305]


def _closed_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


@pytest.fixture(autouse=True)
def _offline(monkeypatch, tmp_path):
    """Nothing in this module may reach the internet or the user's cache."""
    monkeypatch.setenv(datasets.ENV_BROAD_URL, f"http://127.0.0.1:{_closed_port()}/nowhere/")
    monkeypatch.setenv(datasets.ENV_DATA, str(tmp_path / "default-data"))


def broad_fixture(path, n=600):
    """A small file in BROAD's structure with known attitudes (ENU) and sensor readings."""
    k = np.arange(n)
    s = np.clip((k - 150) / 300, 0, 1)  # 0 at rest, moving for samples 150..449, then still
    phi, theta = np.radians(30) * np.sin(np.pi * s), np.radians(-20) * np.sin(2 * np.pi * s)
    psi = np.radians(120) * s  # heading in ENU, from the x axis (east) towards north
    q_enu = euler_to_quat(phi, theta, psi)  # body -> ENU
    body = lambda v: quat_rotate(q_enu * [1, -1, -1, -1], v)  # noqa: E731  (world -> body)
    acc = body(np.array([0.0, 0.0, G]))
    mag = body(M_ENU) + np.random.default_rng(7).normal(0.0, 0.01, (n, 3))  # a little noise, like a real one
    mag[1::2] = mag[0::2][: len(mag[1::2])]  # sample-and-hold: each value on two rows
    gyr = np.gradient(np.column_stack([phi, theta, psi]), 1 / FS, axis=0)
    q = q_enu.copy()
    q[NAN_ROWS] = np.nan
    moving = (k >= 150) & (k < 450)
    pos = np.tile([1.0, 2.0, 3.0], (n, 1))
    info = f"Berlin Robust Orientation Estimation Assessment Dataset (BROAD)\n\nTrial: {NAME}\nfixture from the tests\n"
    scipy.io.savemat(path, {
        "imu_gyr": gyr, "imu_acc": acc, "imu_mag": mag, "opt_quat": q, "opt_pos": pos,
        "sampling_rate": np.array([[FS]]), "movement": moving[:, None], "info": np.array([info]),
    })
    return path


@pytest.fixture(scope="module")
def fixture_bytes(tmp_path_factory):
    return broad_fixture(tmp_path_factory.mktemp("fx") / f"{NAME}.mat").read_bytes()


def fixture_trial(data: bytes) -> BroadTrial:
    return BroadTrial(2, NAME, datasets.git_blob_sha1(data), len(data))


class _State:
    def __init__(self):
        self.files, self.claimed_length, self.requests = {}, {}, []


@pytest.fixture
def server():
    state = _State()

    class Handler(BaseHTTPRequestHandler):
        def do_GET(self):  # noqa: N802
            state.requests.append(self.path)
            body = state.files.get(self.path)
            if body is None:
                self.send_error(404, "Not Found")
                return
            self.send_response(200)
            self.send_header("Content-Length", str(state.claimed_length.get(self.path, len(body))))
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args):
            pass

    httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    thread = threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.02}, daemon=True)
    thread.start()
    state.url = f"http://127.0.0.1:{httpd.server_address[1]}/data_mat/"
    state.path = f"/data_mat/{NAME}.mat"
    yield state
    httpd.shutdown()
    httpd.server_close()
    thread.join()


# --- the manifest ------------------------------------------------------------------------------
def test_git_blob_sha1_matches_git_object_ids():
    # `git hash-object` of an empty file and of "hello\n"
    assert datasets.git_blob_sha1(b"") == "e69de29bb2d1d6434b8b29ae775ad8c2e48c5391"
    assert datasets.git_blob_sha1(b"hello\n") == "ce013625030ba8dba906f756967f9e9ca394464a"
    data = bytes(range(256)) * 3
    assert datasets.git_blob_sha1(data) == hashlib.sha1(b"blob 768\0" + data).hexdigest()


def test_manifest_holds_the_39_trials_in_order():
    trials = datasets.BROAD_TRIALS
    assert [tr.number for tr in trials] == list(range(1, 40))
    assert len(set(datasets.broad_names())) == 39
    assert all(len(tr.sha1) == 40 and int(tr.sha1, 16) >= 0 for tr in trials)
    assert sum(tr.size is None for tr in trials) == 9
    two = datasets.broad_trial(2)
    assert (two.name, two.sha1, two.size) == (NAME, "8122841e628f6ab17301e5f0ba33d0b1766bfa8f", 3634345)
    assert datasets.broad_trial(39).name == "39_disturbed_mixed"


@pytest.mark.parametrize("key", [2, "2", "02", NAME, f"{NAME}.mat", "slow_rotation_B"])
def test_a_trial_is_found_by_number_or_name(key):
    assert datasets.broad_trial(key).name == NAME


@pytest.mark.parametrize("key", [0, 40, "nope", True, 2.0])
def test_unknown_trials_are_refused_with_the_list(key):
    with pytest.raises(IMULabError, match="broad_names"):
        datasets.broad_trial(key)


def test_an_ambiguous_name_is_refused():
    with pytest.raises(IMULabError, match="ambiguous"):
        datasets.broad_trial("slow_rotation")


def test_urls_and_folders_follow_the_arguments_and_environment(monkeypatch, tmp_path):
    monkeypatch.delenv(datasets.ENV_BROAD_URL)
    assert datasets.broad_url(2) == f"https://github.com/dlaidig/broad/raw/main/data_mat/{NAME}.mat"
    monkeypatch.setenv(datasets.ENV_BROAD_URL, "http://127.0.0.1:9/mirror")
    assert datasets.broad_url(2) == f"http://127.0.0.1:9/mirror/{NAME}.mat"
    assert datasets.broad_url(2, base_url="http://127.0.0.1:9/other/") == f"http://127.0.0.1:9/other/{NAME}.mat"
    monkeypatch.setenv(datasets.ENV_DATA, str(tmp_path))
    assert datasets.broad_path(2) == tmp_path / "broad" / f"{NAME}.mat"
    assert datasets.broad_path(2, cache_dir=tmp_path / "x") == tmp_path / "x" / "broad" / f"{NAME}.mat"
    monkeypatch.delenv(datasets.ENV_DATA)
    assert "imu-lab" in str(datasets.data_dir())


# --- download and checks -----------------------------------------------------------------------
def test_a_download_is_verified_cached_and_not_repeated(server, fixture_bytes, tmp_path, capsys):
    server.files[server.path] = fixture_bytes
    trial = fixture_trial(fixture_bytes)
    path = datasets.fetch_broad(trial, base_url=server.url, cache_dir=tmp_path)
    assert path == tmp_path / "broad" / f"{NAME}.mat"
    assert path.read_bytes() == fixture_bytes
    assert "100 %" in capsys.readouterr().out
    again = datasets.fetch_broad(trial, base_url=server.url, cache_dir=tmp_path)
    assert again == path and server.requests == [server.path]
    assert sorted(p.name for p in path.parent.iterdir()) == [f"{NAME}.mat"]


def test_a_corrupt_download_is_refused_and_not_left_in_the_cache(server, fixture_bytes, tmp_path):
    bad = bytearray(fixture_bytes)
    bad[len(bad) // 2] ^= 0xFF
    server.files[server.path] = bytes(bad)
    with pytest.raises(IMULabError, match="corrupt or incomplete") as e:
        datasets.fetch_broad(fixture_trial(fixture_bytes), base_url=server.url, cache_dir=tmp_path, progress=False)
    assert datasets.git_blob_sha1(bytes(bad)) in str(e.value)
    assert list((tmp_path / "broad").iterdir()) == []


def test_a_cut_off_download_is_refused_and_not_left_in_the_cache(server, fixture_bytes, tmp_path):
    server.files[server.path] = fixture_bytes[:1000]
    server.claimed_length[server.path] = len(fixture_bytes)
    with pytest.raises(IMULabError, match="could not download"):
        datasets.fetch_broad(fixture_trial(fixture_bytes), base_url=server.url, cache_dir=tmp_path, progress=False)
    assert list((tmp_path / "broad").iterdir()) == []


def test_offline_says_where_to_download_by_hand_and_where_to_put_it(tmp_path):
    url = f"http://127.0.0.1:{_closed_port()}/data_mat/"
    with pytest.raises(IMULabError) as e:
        datasets.fetch_broad(2, base_url=url, cache_dir=tmp_path, progress=False)
    msg = str(e.value)
    assert "could not download" in msg and "by hand" in msg
    assert f"{url}{NAME}.mat" in msg
    assert f"https://github.com/dlaidig/broad/raw/main/data_mat/{NAME}.mat" in msg
    assert str(tmp_path / "broad") in msg and f"{NAME}.mat" in msg and "IMU_LAB_DATA" in msg
    assert list((tmp_path / "broad").iterdir()) == []


def test_an_http_error_is_reported_with_the_manual_route(server, tmp_path):
    with pytest.raises(IMULabError, match=r"HTTP 404 Not Found.*\n.*by hand"):
        datasets.fetch_broad(2, base_url=server.url, cache_dir=tmp_path, progress=False)


def test_download_false_never_asks_the_network(server, fixture_bytes, tmp_path):
    server.files[server.path] = fixture_bytes
    with pytest.raises(IMULabError, match="not in the cache"):
        datasets.fetch_broad(fixture_trial(fixture_bytes), download=False, base_url=server.url, cache_dir=tmp_path)
    assert server.requests == []


def test_a_corrupt_file_in_the_cache_is_removed_and_replaced(server, fixture_bytes, tmp_path):
    server.files[server.path] = fixture_bytes
    trial = fixture_trial(fixture_bytes)
    dest = datasets.broad_path(trial, tmp_path)
    dest.parent.mkdir(parents=True)
    dest.write_bytes(fixture_bytes[:-10])
    with pytest.raises(IMULabError, match="did not match the manifest"):
        datasets.fetch_broad(trial, download=False, cache_dir=tmp_path)
    assert not dest.exists()
    dest.write_bytes(b"not a mat file")
    path = datasets.fetch_broad(trial, base_url=server.url, cache_dir=tmp_path, progress=False)
    assert path.read_bytes() == fixture_bytes


def test_the_real_manifest_refuses_a_file_that_is_not_the_trial(fixture_bytes, tmp_path):
    dest = datasets.broad_path(2, tmp_path)
    dest.parent.mkdir(parents=True)
    dest.write_bytes(fixture_bytes)  # right name, wrong content for trial 02
    with pytest.raises(IMULabError, match="8122841e628f6ab17301e5f0ba33d0b1766bfa8f"):
        datasets.load_broad(2, download=False, cache_dir=tmp_path)
    assert not dest.exists()


def test_the_environment_chooses_the_mirror_and_the_data_folder(server, fixture_bytes, monkeypatch, tmp_path):
    server.files[server.path] = fixture_bytes
    monkeypatch.setenv(datasets.ENV_BROAD_URL, server.url)
    monkeypatch.setenv(datasets.ENV_DATA, str(tmp_path / "data"))
    path = datasets.fetch_broad(fixture_trial(fixture_bytes), progress=False)
    assert path == tmp_path / "data" / "broad" / f"{NAME}.mat"


# --- loading: ENU -> NWU ---------------------------------------------------------------------
def test_enu_to_nwu_is_a_quarter_turn_about_up():
    q = datasets.enu_to_nwu([1.0, 0.0, 0.0, 0.0])  # body axes = ENU axes: x points east
    assert np.allclose(q, [np.sqrt(0.5), 0, 0, -np.sqrt(0.5)])
    assert np.allclose(quat_rotate(q, [1.0, 0.0, 0.0]), [0.0, -1.0, 0.0])  # east is -west
    psi = np.radians([0.0, 30.0, 100.0, -170.0])
    q_nwu = datasets.enu_to_nwu(euler_to_quat(0.2, -0.1, psi))
    _, _, psi_nwu = quat_to_euler(q_nwu)
    assert np.allclose(np.degrees(wrap_angle(psi_nwu - (psi - np.pi / 2))), 0.0, atol=1e-9)


def test_a_loaded_trial_has_gravity_up_and_the_field_north(server, fixture_bytes, tmp_path):
    server.files[server.path] = fixture_bytes
    rec = datasets.load_broad(fixture_trial(fixture_bytes), base_url=server.url, cache_dir=tmp_path, progress=False)
    ok = np.all(np.isfinite(rec.ref_quat), axis=1)
    assert np.array_equal(np.flatnonzero(~ok), NAN_ROWS)
    assert np.allclose(quat_rotate(rec.ref_quat[ok], rec.acc[ok]), [0.0, 0.0, G], atol=1e-9)
    fresh = ok & (np.arange(len(rec)) % 2 == 0)  # rows where the held magnetometer is current
    assert np.allclose(quat_rotate(rec.ref_quat[fresh], rec.mag[fresh]), [18.0, 0.0, -45.0], atol=0.05)
    _, _, psi = quat_to_euler(rec.ref_quat[20])
    assert np.degrees(psi) == pytest.approx(-90.0)  # at rest the body x axis points east = yaw -90 deg in NWU


def test_a_loaded_trial_keeps_its_structure_and_credit(fixture_bytes, tmp_path):
    path = tmp_path / f"{NAME}.mat"
    path.write_bytes(fixture_bytes)
    rec = datasets.read_broad_mat(path)
    t = np.arange(600) / FS
    assert rec.fs == pytest.approx(FS) and rec.t[0] == 0.0
    assert rec.segments == {"rest": (0.0, t[149]), "movement": (t[150], t[449]), "rest_end": (t[450], t[599])}
    assert rec.mag_rate == pytest.approx(FS / 2, rel=0.01)
    assert np.allclose(rec.extras["ref_pos"], [2.0, -1.0, 3.0])
    assert rec.extras["movement"].sum() == 300
    assert rec.simulated is False and "(simulated)" not in rec.label
    assert "CC BY 4.0" in rec.name and "Laidig" in rec.name
    assert datasets.BROAD_CITATION in rec.provenance and "doi:10.3390/data6070072" in rec.provenance
    assert "fixture from the tests" in rec.provenance


def test_files_not_in_broads_structure_are_refused(tmp_path):
    scipy.io.savemat(tmp_path / "other.mat", {"acc": np.zeros((5, 3))})
    with pytest.raises(IMULabError, match="lacks imu_acc"):
        datasets.read_broad_mat(tmp_path / "other.mat")
    (tmp_path / "junk.mat").write_bytes(b"this is not MATLAB")
    with pytest.raises(IMULabError, match="not a readable MATLAB"):
        datasets.read_broad_mat(tmp_path / "junk.mat")
    with pytest.raises(IMULabError, match="no file"):
        datasets.read_broad_mat(tmp_path / "missing.mat")
