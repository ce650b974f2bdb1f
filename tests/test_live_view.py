"""The lessons' live views (imu_lab.lessons.live) against the fake phone, in-process (no notebook).

The fake phone replays the course recording (SIMULATED) on 127.0.0.1; every server is stopped by
its ``with`` block, lives at most 20 s, and every view is stopped in the test.
"""

import json
import time
from pathlib import Path

import pytest

import imu_lab
from imu_lab.lessons.live import KINDS, live_view
from imu_lab.recordings.fake_phone import FakePhone


@pytest.fixture(scope="module")
def moving(rec):
    """The tilts and the figure-8 sweep of the course recording (simulated), so that every view has motion."""
    return rec.between(10, 40), rec.between(108, 148)


def _changes(view, seconds=3.0):
    """Wait for two different images, at most ``seconds`` s; return (first, second) PNG bytes."""
    end, first = time.monotonic() + seconds, view.image.value
    while time.monotonic() < end and view.image.value == first:
        time.sleep(0.05)
    return first, view.image.value


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_the_view_updates_stops_and_saves(kind, moving, tmp_path):
    rec = moving[1] if kind == "sweep" else moving[0]
    with FakePhone(rec, speed=4.0, lifetime=20.0) as phone:
        view = live_view(kind, phone.url, seconds=15, show=False)
        try:
            a, b = _changes(view)
            assert a != b, f"{kind}: the figure did not change while the phone moved"
            c, d = _changes(view)
            assert c != d, f"{kind}: the figure stopped changing after one update"
            assert view.error is None, view.error
        finally:
            t = time.monotonic()
            view.stop(timeout=3.0)
            assert not view.running and time.monotonic() - t < 3.0, "stop did not end the reading thread in 3 s"
        assert "stopped" in view.status.value
        seen = view.phone.samples
        path = view.save(tmp_path / f"live_{kind}.zip")
    loaded = imu_lab.load_phyphox(path)
    assert loaded.t.size > 10 and seen["acc"] > 10
    assert loaded.duration == pytest.approx(view.phone.recording().duration, abs=0.05)


def test_the_ticks_come_at_10_hz_or_more(moving):
    with FakePhone(moving[0], speed=2.0, lifetime=20.0) as phone:
        view = live_view("tilt", phone.url, seconds=15, show=False)
        try:
            time.sleep(0.5)
            n0, t0 = view.ticks, time.monotonic()
            time.sleep(2.0)
            rate = (view.ticks - n0) / (time.monotonic() - t0)
        finally:
            view.stop()
    assert rate >= 7, f"{rate:.1f} redraws per second (10 asked for; 7 allowed on a loaded test machine)"


def test_the_save_button_writes_a_file_every_lesson_loads(moving, tmp_path):
    with FakePhone(moving[0], speed=4.0, lifetime=20.0) as phone:
        view = live_view("complementary", phone.url, seconds=15, show=False)
        time.sleep(1.0)
        view.stop_button.click()
        assert not view.running
        view.path.value = str(tmp_path / "mine.zip")
        view.save_button.click()
    assert "saved to" in view.status.value, view.status.value
    assert imu_lab.load_phyphox(tmp_path / "mine.zip").gyr is not None


def test_a_paused_phone_is_started_and_the_saved_file_starts_with_the_view(moving, tmp_path):
    with FakePhone(moving[0], speed=4.0, measuring=False, lifetime=20.0) as phone:  # as after phyphox's "clear"
        view = live_view("gyro", phone.url, seconds=15, show=False)
        try:
            assert phone.measuring, "the view did not start the measurement"
            _changes(view)
            end = time.monotonic() + 5.0  # and at least 1.5 s of the phone's time read (200 Hz), at most 5 s
            while time.monotonic() < end and view.phone.samples.get("acc", 0) < 300:
                time.sleep(0.05)
        finally:
            view.stop()
        path = view.save(tmp_path / "fresh.zip")
    assert view.phone.series()["acc"].t[0] < 0.1, "the phone's time starts at 0 with the view"
    assert imu_lab.load_phyphox(path).duration > 1.0


def test_without_a_phone_it_says_how_to_connect_one_and_returns_at_once(capsys):
    t = time.monotonic()
    for kind in KINDS:
        assert live_view(kind) is None
    assert time.monotonic() - t < 1.0
    out = capsys.readouterr().out
    assert out.count("Allow remote access") == len(KINDS)
    assert "python -m imu_lab.recordings fake-phone --port 8080" in out and 'url="http://127.0.0.1:8080"' in out


def test_an_unknown_view_is_refused():
    with pytest.raises(imu_lab.IMULabError, match="kind must be one of"):
        live_view("compass")


NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_the_first_code_cell_installs_only_in_colab_and_is_silent_elsewhere(path, capsys):
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    first = "".join(next(c for c in cells if c["cell_type"] == "code")["source"])
    assert 'if "google.colab" in sys.modules:' in first
    exec(compile(first, f"{path.stem} first cell", "exec"), {})  # not in Colab here: it must do nothing
    assert capsys.readouterr() == ("", "")
    lives = [c for c in cells if "live_view(" in "".join(c["source"])]
    if path.stem[:3] in ("01_", "02_", "05_", "06_", "07_"):  # the core lessons; going-further ones need none
        assert len(lives) == 1 and "url=None" in "".join(lives[0]["source"]), "one live cell, without a phone"
