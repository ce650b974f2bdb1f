"""Hostile input to the estimators (issue 16), second class: answers that were silently wrong.

Zero-length magnetometer readings in the complementary filter, a min/max soft iron read from a
turn about one axis, complex numbers cast to real, and time stamps or a bias wander in another
unit. Each is now an IMULabError naming the problem and the fix, or a UnitWarning where the
input may be right. Each test asserts the class and the key words of the message.
"""

import contextlib
import warnings

import numpy as np
import pytest
from helpers import fibonacci_sphere

import imu_lab
from imu_lab import G, IMULabError, drift, filters, gyro, tilt
from imu_lab import complementary as cf
from imu_lab import coverage as cov
from imu_lab import fusion as fu
from imu_lab import heading as hd
from imu_lab import magnetometer as mg
from imu_lab.validate import UnitWarning, numbers, positive

FS = 200.0
N = 400
T = np.arange(N) / FS
ACC = np.tile([0.0, 0.0, G], (N, 1))
GYR = np.zeros((N, 3))
F_H, F_V = 18.7, 46.4  # uT: a field of about 50 uT, dipping 68 deg
MAG = np.tile([F_H, 0.0, -F_V], (N, 1))


@contextlib.contextmanager
def quiet():
    """Any warning is an error in here."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


# --- the complementary filter and zero-length magnetometer readings ---------------------------------------
@pytest.mark.parametrize("recursive", [cf.recursive, fu.recursive], ids=["complementary", "fusion"])
def test_a_magnetometer_of_zeros_is_refused_not_read_as_north(recursive):
    with pytest.raises(IMULabError, match=r"mag has 400 zero-length readings of 400 \(first at row 0\): no heading "
                                          r"can be read from them\. Hold the last reading there .* or pass mag=None "
                                          r"for a heading from the gyro alone"):
        recursive(ACC, GYR, FS, 1.0, mag=np.zeros((N, 3)))
    gap = MAG.copy()
    gap[250:260] = 0.0  # a dropout written as zeros
    with pytest.raises(IMULabError, match=r"mag has 10 zero-length readings of 400 \(first at row 250\)"):
        recursive(ACC, GYR, FS, 1.0, mag=gap)
    with quiet():
        est = recursive(ACC, GYR, FS, 1.0, mag=MAG)  # a real field still works: heading 0, north
        np.testing.assert_allclose(est.psi, 0.0, atol=1e-12)
        assert recursive(ACC, GYR, FS, 1.0).psi is not None  # and so does no magnetometer at all


# --- min/max on a turn about one axis ---------------------------------------------------------------------
def yaw_circle(n: int = 360, noise: float = 0.1, seed: int = 3) -> np.ndarray:
    """A level sensor turned about its z axis only: the readings lie in one plane, z = -F_v (uT)."""
    psi = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    m = np.column_stack([F_H * np.cos(psi), -F_H * np.sin(psi), np.full(n, -F_V)]) + [12.0, -5.0, 3.0]
    return m + np.random.default_rng(seed).normal(0.0, noise, m.shape)


def test_minmax_on_a_yaw_only_circle_refuses_to_scale_the_axis_without_spread():
    m = yaw_circle()
    pattern = (r"the hard-iron corrected readings hardly vary along axis z: they reach 0\.\d+ uT from the centre "
               r"there, against 1\d(\.\d)? uT along [xy] \(under 20% of it\), as in a turn about that axis only\. "
               r"An axis with no spread cannot be scaled .*sweep every way \(a figure-8\), or leave the soft iron out")
    with pytest.raises(IMULabError, match=pattern):  # was S_zz = 98 with only a CoverageWarning
        mg.calibrate_minmax(m, check="off")
    with pytest.warns(cov.CoverageWarning, match="min/max needs readings near all six axis directions"):
        with pytest.raises(IMULabError, match="axis z"):
            mg.calibrate_minmax(m)
    with pytest.raises(IMULabError, match="hardly vary along axis z"):
        mg.soft_iron_course(m, mg.hard_iron_minmax(m))
    # the hard iron alone can still be had, with the coverage warning it deserves
    with pytest.warns(cov.CoverageWarning):
        hard = mg.calibrate_minmax(m, soft=False)
    np.testing.assert_allclose(hard.S, np.eye(3))
    np.testing.assert_allclose(hard.h[:2], [12.0, -5.0], atol=0.3)


def test_minmax_still_scales_a_hemisphere_and_an_axis_aligned_ellipsoid():
    u = fibonacci_sphere(2000, 50.0)
    with quiet():
        cal = mg.calibrate_minmax(mg.distort(u, [5.0, -7.0, 9.0], np.diag([0.8, 1.0, 1.25])), check="off")
    assert np.all(np.isfinite(cal.S)) and np.diag(cal.S).max() / np.diag(cal.S).min() == pytest.approx(1.56, rel=0.01)
    half = u[u[:, 2] > 0]  # z spreads over half of what x and y do: poor coverage, but not a missing axis
    S = np.diag(mg.calibrate_minmax(half, check="off").S)
    assert S.max() / S.min() == pytest.approx(2.0, rel=0.01)  # z scaled twice as much: wrong, but not blown up


# --- complex numbers are refused, not cast -----------------------------------------------------------------
@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda z: tilt.tilt_exact(ACC * z), "acc"),
        (lambda z: gyro.integrate(np.ones(N) * z, T), "rate"),
        (lambda z: gyro.integrate(np.ones(N), T * z), "t"),
        (lambda z: gyro.integrate_quat(GYR * z, T), "gyr"),
        (lambda z: gyro.rates(GYR, bias=np.zeros(3) * z), "bias"),
        (lambda z: hd.heading(MAG * z), "m_H"),
        (lambda z: hd.heading_error(np.zeros(3) * z, np.zeros(3)), "psi_est"),
        (lambda z: hd.tilt_angle(np.zeros(3) * z, 0.0), "phi"),
        (lambda z: tilt.gravity_in_body(np.zeros(3) * z, 0.0), "phi"),
        (lambda z: mg.calibrate_ellipsoid(MAG * z), "mag"),
        (lambda z: fu.recursive(ACC, GYR * z, FS, 1.0), "gyr"),
        (lambda z: fu.recursive(ACC, GYR, FS, 1.0, bias=np.zeros(3) * z), "bias"),
        (lambda z: filters.lowpass_filter(np.ones(N) * z, FS, 50.0), "x"),
        (lambda z: numbers(np.array([1.0]) * z, "x"), "x"),
    ],
    ids=["tilt_exact", "integrate rate", "integrate t", "integrate_quat", "rates bias", "heading", "heading_error",
         "tilt_angle", "gravity_in_body", "calibrate_ellipsoid", "recursive gyr", "recursive bias", "lowpass_filter",
         "numbers"],
)
def test_complex_arrays_are_refused_naming_the_argument(call, name):
    with quiet():  # no ComplexWarning: an error instead
        with pytest.raises(IMULabError, match=rf"^{name} holds complex numbers \(got .*\); the sensors measure real "
                                              rf"numbers.*Pass np\.real\({name}\)"):
            call(np.complex128(1 + 0j))


def test_complex_lists_and_scalars_are_refused_too():
    with quiet():
        with pytest.raises(IMULabError, match=r"acc holds complex numbers \(got \[1j, 0, 9\.8\]\)"):
            tilt.tilt_exact([1j, 0, 9.8])
        with pytest.raises(IMULabError, match=r"fs must be a positive number \(Hz\); got .*200\+0j"):
            positive(np.complex128(200), "fs", "Hz")
        with pytest.raises(IMULabError, match=r"tau must be a number \(s\); got .*5\+0j"):
            fu.recursive(ACC, GYR, FS, np.complex128(5))
        with pytest.raises(IMULabError, match=r"fs must be a positive number"):
            fu.recursive(ACC, GYR, 200j, 1.0)


# --- time stamps in milliseconds, a bias wander in deg/h ----------------------------------------------------
T_LONG = np.arange(4000) / FS  # 20 s at 200 Hz


@pytest.mark.parametrize(
    "call",
    [lambda t: gyro.integrate(np.zeros(t.size), t), lambda t: gyro.integrate_quat(np.zeros((t.size, 3)), t),
     lambda t: drift.stationary_mask(np.zeros((t.size, 3)), np.tile([0, 0, G], (t.size, 1)), t, window=0.2e3)],
    ids=["integrate", "integrate_quat", "stationary_mask"],
)
def test_time_stamps_in_milliseconds_warn(call):
    with pytest.warns(UnitWarning, match=r"t looks like milliseconds \(or another unit\), not seconds: its 4000 time "
                                         r"stamps step by 5 on average, which read as seconds is 0\.2 Hz over 5\.55 "
                                         r"h, too slow for an IMU log; as ms it is 200 Hz: pass t / 1e3"):
        call(T_LONG * 1e3)
    with pytest.warns(UnitWarning, match=r"as us it is 200 Hz: pass t / 1e6"):
        call(T_LONG * 1e6)


@pytest.mark.parametrize(
    "t",
    [T_LONG, np.arange(11.0), np.arange(1000.0), np.arange(0.0, 3600.0, 3.6), np.arange(3000) / 2.5],
    ids=["200 Hz in s", "toy, 1 s steps", "1000 samples at 1 Hz", "1000 samples at 0.28 Hz", "3000 samples at 2.5 Hz"],
)
def test_time_stamps_in_seconds_do_not_warn(t):
    with quiet():
        gyro.integrate(np.zeros(t.size), t)
        gyro.integrate_quat(np.zeros((t.size, 3)), t)


def test_a_bias_wander_in_deg_per_hour_warns():
    with pytest.warns(UnitWarning, match=r"std looks like deg/h \(or deg/s\), not rad/s: 18 rad/s is a bias wandering "
                                         r"by 1\.03e\+03 deg/s.*np\.radians\(std\) / 3600 from deg/h"):
        drift.wander_drift(60.0, 18.0, 100.0)
    with quiet():
        assert drift.wander_drift(60.0, np.radians(18.0) / 3600, 100.0) > 0  # 18 deg/h, in rad/s
        drift.wander_drift(60.0, drift.MAX_WANDER, 100.0)


def test_bias_drift_refuses_nan():
    with pytest.raises(IMULabError, match=r"bias is nan; give a finite number"):
        drift.bias_drift(1.0, np.nan)
    with pytest.raises(IMULabError, match=r"t has 1 NaN or inf values"):
        drift.total_drift([0.0, np.inf], 0.001, 0.001)


def test_a_recording_whose_magnetometer_reads_zeros_is_refused_by_the_filter():
    rec = imu_lab.course_recording().between(0.0, 20.0)
    cal = imu_lab.magnetometer.calibrate_ellipsoid(rec.mag, check="off")
    mag = rec.mag.copy()
    mag[100:150] = 0.0
    dead = imu_lab.Recording(t=rec.t, acc=rec.acc, gyr=rec.gyr, mag=mag, name="dropout", segments=rec.segments)
    with pytest.raises(imu_lab.IMULabError, match=r"reads 0 on all three axes in 50 of \d+ samples .* dropped out"):
        imu_lab.evaluate.on_recording(dead, cal)
