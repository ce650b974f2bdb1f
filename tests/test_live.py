"""The live phyphox source (imu_lab.recordings.live) against the fake phone (imu_lab.recordings.fake_phone).

The fake replays the course recording (SIMULATED) faster than real time over phyphox's
remote-interface protocol. Every server is stopped by its ``with`` block or the fixture's
``finally``, lives at most 20 s, and every request is bounded by a short ``timeout``.
"""

import socket
import time
import warnings
from contextlib import contextmanager

import numpy as np
import pytest

import imu_lab
from imu_lab.recordings.fake_phone import FakePhone, number_text
from imu_lab.recordings.live import PhyphoxLive
from imu_lab.recordings.timing import resample


@pytest.fixture(scope="module")
def short(rec):
    """The first 20 s of the course recording (simulated: 200 Hz IMU, 100 Hz magnetometer)."""
    return rec.between(0, 20)


@pytest.fixture
def phone(short):
    """A factory of started fake phones, all stopped at the end of the test."""
    started = []

    def make(**options):
        p = FakePhone(options.pop("rec", short), lifetime=20.0, **{"speed": 8.0, **options})
        started.append(p)
        return p.start()

    try:
        yield make
    finally:
        for p in started:
            p.stop()


@contextmanager
def within(seconds):
    t = time.monotonic()
    yield
    assert time.monotonic() - t < seconds, f"took {time.monotonic() - t:.2f} s, more than {seconds} s"


def poll_a_while(live, times=4, pause=0.12):
    counts = []
    for _ in range(times):
        time.sleep(pause)
        counts.append(live.poll())
    return counts


def test_number_text_is_phyphoxs_eight_digit_form():
    assert number_text(9.81) == "9.81E0"
    assert number_text(0.0123456789) == "1.2345679E-2"
    assert number_text(0.0) == "0E0"
    assert number_text(float("nan")) == "null"


def test_incremental_reads_reproduce_the_replayed_recording(phone, short):
    p = phone()
    live = PhyphoxLive(p.url, timeout=1.0)
    counts = poll_a_while(live)
    live.stop()  # the phone's clock stops: one more poll takes the rest
    counts.append(live.poll())
    assert sum(c > 0 for c in counts) >= 4, f"each poll should bring new samples: {counts}"
    held = p.buffers()
    for kind, (t, x) in held.items():
        assert live.samples[kind] == t.size > 100, "every sample read once: none lost, none twice"
        s = live.series()[kind]
        np.testing.assert_allclose(s.t, t, rtol=1e-7, atol=1e-9)  # 8 significant digits on the wire
        np.testing.assert_allclose(s.values, x, rtol=1e-7, atol=1e-6)
    r = live.recording()
    n = r.t.size
    assert abs(r.fs - short.fs) < 1e-6 and abs(r.mag_rate - short.mag_rate) < 1e-6
    np.testing.assert_allclose(r.t, short.t[:n] - short.t[0], atol=1e-6)
    np.testing.assert_allclose(r.acc, short.acc[:n], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(r.gyr, short.gyr[:n], rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(r.mag, resample(*held["mag"], r.t, "hold"), rtol=1e-6, atol=1e-5)
    assert r.simulated and r.provenance.startswith("SIMULATED") and p.url in r.provenance


def test_save_round_trips_through_load_phyphox(phone, tmp_path):
    p = phone(rates={"acc": 200.0, "gyr": 190.0, "mag": 50.0}, offsets={"acc": 0.0013, "gyr": 0.004, "mag": 0.011})
    live = PhyphoxLive(p.url, timeout=1.0)
    poll_a_while(live, times=3)
    r = live.recording()
    for name in ("live.zip", "live_folder"):
        back = imu_lab.load_phyphox(live.save(tmp_path / name))
        for ch in ("t", "acc", "gyr", "mag"):
            np.testing.assert_allclose(getattr(back, ch), getattr(r, ch), rtol=0, atol=1e-12)
        assert back.mag_rate == pytest.approx(50.0) and back.simulated and back.segments == r.segments
    t0 = max(s.t[0] for s in live.series().values())
    assert t0 == pytest.approx(0.011, abs=1e-7)  # the overlap starts at the latest first sample
    acc_t, acc_x = p.buffers()["acc"]
    np.testing.assert_allclose(r.acc, resample(acc_t, acc_x, r.t + t0, "linear"), rtol=1e-6, atol=1e-5)
    assert r.fs == pytest.approx(190.0, rel=1e-4)  # the slower of accelerometer and gyroscope


def test_a_dropped_connection_is_tried_again_then_named(phone):
    p = phone()
    live = PhyphoxLive(p.url, timeout=1.0, retries=1)
    p.drop = 1
    live.poll()  # the second try gets through
    p.drop = -1
    with within(3.0), pytest.raises(imu_lab.IMULabError, match="closed the connection.*Wi-Fi"):
        live.poll()


def test_a_stalled_phone_times_out_with_advice(phone):
    p = phone()
    live = PhyphoxLive(p.url, timeout=0.3)
    p.delay = 5.0
    with within(2.0), pytest.raises(imu_lab.IMULabError, match=r"did not answer /get within 0.3 s.*screen on"):
        live.poll()


def test_a_listening_socket_that_never_answers_times_out():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(1)
        url = f"http://127.0.0.1:{s.getsockname()[1]}"
        with within(2.0), pytest.raises(imu_lab.IMULabError, match="did not answer /config within 0.3 s"):
            PhyphoxLive(url, timeout=0.3)


def test_an_unreachable_phone_names_the_url_and_the_wifi():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # closed again below: nothing listens there
    with within(3.0), pytest.raises(imu_lab.IMULabError) as e:
        PhyphoxLive(f"127.0.0.1:{port}", timeout=1.0)
    text = str(e.value)
    assert f"cannot reach phyphox at http://127.0.0.1:{port}" in text
    assert "same Wi-Fi" in text and "Allow remote access" in text


def test_remote_access_refused(phone):
    p = phone()
    p.remote_off = True
    with pytest.raises(imu_lab.IMULabError, match=r"HTTP 403.*Allow remote access"):
        PhyphoxLive(p.url, timeout=1.0)


def test_a_missing_sensor_names_the_buffers_and_the_experiment(phone):
    p = phone(sensors=("acc", "gyr"))
    with pytest.raises(imu_lab.IMULabError) as e:
        PhyphoxLive(p.url, timeout=1.0)
    text = str(e.value)
    assert "has no magnetometer" in text and "accX, accY, accZ, acc_time, gyrX" in text
    assert "magX magY magZ mag_time" in text and "'New experiment'" in text and "Magnetometer" in text
    assert set(PhyphoxLive(p.url, need=("acc", "gyr"), timeout=1.0).buffers) == {"acc", "gyr"}
    only_gyro = phone(sensors=("gyr",))
    with pytest.raises(imu_lab.IMULabError, match='no accelerometer.*"Acceleration with g"'):
        PhyphoxLive(only_gyro.url, need=("acc",), timeout=1.0)


def test_acceleration_without_g_is_refused(phone):
    p = phone(sensors=("acc",), linear=True)
    with pytest.raises(imu_lab.IMULabError, match=r'without\* g.*"Acceleration with g" instead'):
        PhyphoxLive(p.url, need=("acc",), timeout=1.0)


def test_a_restart_on_the_phone_is_named_and_reset_reads_the_new_run(phone):
    p = phone()
    live = PhyphoxLive(p.url, timeout=1.0)
    poll_a_while(live, times=2)
    before = live.samples
    p.restart()
    with pytest.raises(imu_lab.IMULabError, match=r"session id changed.*live\.reset\(\)"):
        live.poll()
    assert live.samples == before and live.recording().t.size > 10  # the data so far is kept
    live.reset()
    time.sleep(0.1)
    live.poll()
    t = live.series()["acc"].t
    assert t[0] == 0.0 and t[-1] <= p.experiment_time() < 3.0  # the new run, from its own start


@pytest.mark.parametrize("force_full, why", [(True, "whole buffers again"), (False, "started anew")])
def test_a_clear_on_the_phone_is_named(phone, force_full, why):
    p = phone()
    live = PhyphoxLive(p.url, timeout=1.0)
    poll_a_while(live, times=2)
    before = live.samples
    time.sleep(0.1)
    p.clear(force_full=force_full)  # time back to 0, same session
    time.sleep(0.1)
    with pytest.raises(imu_lab.IMULabError, match=f"cleared or restarted: .*{why}"):
        live.poll()
    assert live.samples == before, "nothing of the new run is spliced onto the old one"


def test_a_clock_going_back_is_named(phone):
    p = phone()
    live = PhyphoxLive(p.url, timeout=1.0)
    poll_a_while(live, times=2)
    answer = p.get
    p.get = lambda params: answer([(name, "0.5|" + name[:3] + "_time" if "|" in v else "0.5") for name, v in params])
    with pytest.raises(imu_lab.IMULabError, match="clock went back to 0.50"):
        live.poll()


def test_control_and_a_small_phone_buffer(phone):
    p = phone(buffer_size=40, measuring=False)
    live = PhyphoxLive(p.url, timeout=1.0)
    assert live.poll() == 0 and live.measuring is False
    live.start()
    time.sleep(0.1)
    live.poll()
    time.sleep(0.5)  # 4 s of data at speed 8: far more than 40 values
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        live.poll()
    assert any("probably lost" in str(w.message) for w in caught)
    live.clear()
    assert live.samples == {"acc": 0, "gyr": 0, "mag": 0} and p.measuring is False
    with pytest.raises(imu_lab.IMULabError, match=r"too few samples.*live\.start\(\)"):
        live.recording()
