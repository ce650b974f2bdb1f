"""Hostile input to the estimators (issue 16), third class: requests for more memory or time than any use needs.

Coverage bins finer than 1 deg, a stillness window of 10^9 s, a drift experiment of 10^6 runs:
each is refused before anything is allocated, with the limit and the reason. While these tests
run, the process may map only about 2 GB more than it has (RLIMIT_AS, where the system has it),
so that a regression fails with a MemoryError instead of filling a shared machine.
"""

import numpy as np
import pytest
from helpers import fibonacci_sphere

from imu_lab import G, IMULabError, drift
from imu_lab import coverage as cov
from imu_lab.lessons import lesson02

resource = pytest.importorskip("resource")

FS = 200.0
N = 400
T = np.arange(N) / FS  # 2 s
GYR = np.random.default_rng(4).normal(0.0, 0.001, (N, 3))
ACC = np.tile([0.0, 0.0, G], (N, 1))
SPHERE = fibonacci_sphere(2000, 50.0) + [10.0, -4.0, 6.0]


def _mapped_bytes() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    raise OSError("no VmSize")


@pytest.fixture(autouse=True)
def memory_cap():
    """At most about 2 GB more address space during each test (the soft limit only; restored after)."""
    try:
        soft, hard = resource.getrlimit(resource.RLIMIT_AS)
        cap = _mapped_bytes() + 2 * 1024**3
        if hard != resource.RLIM_INFINITY:
            cap = min(cap, hard)
        resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    except (OSError, ValueError):
        yield  # no /proc or no such limit here: run without the cap
        return
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


# --- coverage bins ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("bin_deg", "bins"), [(0.01, r"4\.13e\+08"), (0.5, r"1\.65e\+05")])
def test_coverage_bins_finer_than_one_degree_are_refused(bin_deg, bins):
    pattern = (rf"bin_deg must be at least 1 deg; got {bin_deg:g}\. The sphere holds about 41,000 / bin_deg\^2 bins "
               rf"\({bins} here, each held in memory\).*the default 20 deg suits it")
    with pytest.raises(IMULabError, match=pattern):  # 0.01 deg was killed at 23.7 GB
        cov.coverage(SPHERE, bin_deg=bin_deg)
    with pytest.raises(IMULabError, match=r"bin_deg must be at least 1 deg"):
        cov.check_coverage(SPHERE, "minmax", bin_deg=bin_deg)


def test_coverage_at_one_degree_still_works():
    c = cov.coverage(SPHERE, bin_deg=1.0)
    assert c.n_bins == pytest.approx(41253, rel=0.01)
    assert 0.0 < c.fraction < 0.1  # 2000 readings in 41,000 bins


# --- the stillness window -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("find", [drift.stationary_mask, drift.detect_stationary], ids=["mask", "detect"])
def test_a_stillness_window_longer_than_the_recording_is_refused(find):
    pattern = (r"window = 1e\+09 s is longer than the recording \(2 s\): the readings are averaged over window "
               r"seconds \(not samples\), so it can be at most that long.*e\.g\. window=0\.2 \(the default\)")
    with pytest.raises(IMULabError, match=pattern):  # was a MemoryError
        find(GYR, ACC, T, window=1e9)
    with pytest.raises(IMULabError, match=r"window = 40 s is longer than the recording"):
        find(GYR, ACC, T, window=40)  # 40 samples' worth, passed as seconds


def test_a_window_up_to_the_recording_or_one_second_is_fine():
    assert drift.stationary_mask(GYR, ACC, T, window=1.9).all()
    short = slice(0, 20)  # 0.1 s: the default window of 0.2 s is longer, and allowed (up to 1 s)
    assert drift.stationary_mask(GYR[short], ACC[short], T[short]).all()
    assert drift.stationary_mask(GYR[short], ACC[short], T[short], window=1.0).all()


# --- the drift experiment -------------------------------------------------------------------------------------------
def test_a_drift_experiment_too_large_to_hold_is_refused():
    pattern = (r"drift_demo would hold 1000000 runs x 6001 samples = 6e\+09 angles \(48 GB, and as much again for each "
               r"result\), more than the 1e\+07 it allows: use fewer runs \(200 give the rms to within about 5 %\)")
    with pytest.raises(IMULabError, match=pattern):  # was a MemoryError
        lesson02.drift_demo(0.001, 0.001, n_runs=10**6)
    with pytest.raises(IMULabError, match=r"drift_demo would hold 200 runs x 1e\+08 samples"):
        lesson02.drift_demo(0.001, 0.001, duration=1e6)
    with pytest.raises(IMULabError, match=r"drift_demo would hold 2 runs x inf samples"):
        lesson02.drift_demo(0.001, 0.001, duration=1e300, fs=1e300, n_runs=2)  # no OverflowError on the way
    with pytest.raises(IMULabError, match=r"n_runs must be a whole number of runs, at least 2; got True"):
        lesson02.drift_demo(0.001, 0.001, n_runs=True)


def test_the_drift_experiment_within_the_limit_still_runs():
    d = lesson02.drift_demo(0.0, 0.001, duration=10.0, fs=100.0, n_runs=5, seed=1)
    assert d["runs"].shape == (5, 1001)
    assert np.all(np.isfinite(d["rms"]))
