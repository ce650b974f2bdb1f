import numpy as np
import pytest

from imu_lab import IMULabError, Recording, load_recording


def make(n=100, fs=50.0, **kw):
    t = np.arange(n) / fs
    acc = np.tile([0.0, 0.0, 9.81], (n, 1))
    gyr = np.zeros((n, 3))
    return Recording(t=t, acc=acc, gyr=gyr, **kw)


def test_basic_properties():
    r = make(segments={"rest": (0.0, 1.0)}, simulated=True, name="demo")
    assert len(r) == 100
    assert r.fs == pytest.approx(50.0)
    assert r.duration == pytest.approx(99 / 50)
    assert r.label == "demo (simulated)"
    assert "simulated" in repr(r)


def test_slicing_by_time_and_segment():
    r = make(segments={"rest": (0.2, 0.6), "late": (1.0, 5.0)})
    s = r.between(0.5, 1.5)
    assert s.t[0] >= 0.5 and s.t[-1] <= 1.5
    assert set(s.segments) == {"rest", "late"}
    assert s.segments["late"] == (1.0, pytest.approx(s.t[-1]))
    rest = r.segment("rest")
    assert rest.t[0] == pytest.approx(0.2) and rest.t[-1] == pytest.approx(0.6)
    with pytest.raises(IMULabError, match="no segment 'moving'.*rest, late"):
        r.segment("moving")
    with pytest.raises(IMULabError, match="fewer than 2 samples"):
        r.between(10.0, 11.0)


def test_save_load_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    n = 64
    q = rng.normal(size=(n, 4))
    q[5] = np.nan  # reference gaps survive
    r = make(n=n, mag=rng.normal(size=(n, 3)), ref_quat=q, name="x", provenance="made in a test",
             simulated=True, mag_rate=25.0, segments={"a": (0.1, 0.5)},
             extras={"true_gyr": rng.normal(size=(n, 3))})
    p = r.save(tmp_path / "rec.npz")
    r2 = load_recording(p)
    for ch in ("t", "acc", "gyr", "mag", "ref_quat"):
        np.testing.assert_array_equal(getattr(r2, ch), getattr(r, ch))
    np.testing.assert_array_equal(r2.extras["true_gyr"], r.extras["true_gyr"])
    assert (r2.name, r2.provenance, r2.simulated, r2.mag_rate) == ("x", "made in a test", True, 25.0)
    assert r2.segments == {"a": (0.1, 0.5)}


def test_optional_channels_absent(tmp_path):
    r2 = load_recording(make().save(tmp_path / "r.npz"))
    assert r2.mag is None and r2.ref_quat is None and r2.extras == {}


def test_bad_inputs_are_explained(tmp_path):
    t = np.arange(10) / 10
    with pytest.raises(IMULabError, match="transposed"):
        Recording(t=t, acc=np.zeros((3, 10)), gyr=np.zeros((10, 3)))
    with pytest.raises(IMULabError, match="strictly increasing"):
        Recording(t=np.r_[t[:5], t[4:9]], acc=np.zeros((10, 3)), gyr=np.zeros((10, 3)))
    with pytest.raises(IMULabError, match="NaN"):
        Recording(t=t, acc=np.full((10, 3), np.nan), gyr=np.zeros((10, 3)))
    with pytest.raises(IMULabError, match="at least 2"):
        Recording(t=[0.0], acc=np.zeros((1, 3)), gyr=np.zeros((1, 3)))
    with pytest.raises(IMULabError, match="no recording"):
        load_recording(tmp_path / "missing.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(IMULabError, match="not an imu-lab recording"):
        load_recording(tmp_path / "junk.npz")
    with pytest.raises(IMULabError, match=".npz"):
        make().save(tmp_path / "r.csv")
