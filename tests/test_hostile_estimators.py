"""Hostile input to the estimators (issue 16), first class: silent NaN and overflow.

A finite request never gives NaN without a word: NaN or inf in, a clear IMULabError naming the
argument; rates or time steps too large to integrate, an error naming the limit or the step.
The properties (hypothesis) draw finite numbers over the whole float range. Each test asserts
the error class and the key words of its message. The other classes:
test_hostile_estimators_wrong.py (silently wrong), test_hostile_estimators_memory.py.
"""

import contextlib
import re
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from imu_lab import G, IMULabError, gyro, tilt
from imu_lab import heading as hd
from imu_lab.validate import UnitWarning

PROPS = settings(max_examples=80, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])
ANY = st.floats(allow_nan=False, allow_infinity=False)  # every finite float, 1e308 and 5e-324 included
RATE = st.one_of(st.floats(-1e4, 1e4), ANY)  # rad/s: up to the limit, and beyond it
STEP = st.one_of(st.floats(1e-9, 1.0), st.floats(1e-9, 1e300))  # s


@contextlib.contextmanager
def unit_warnings_off():
    """Angles beyond a full turn warn (degrees?): right, but not what these tests are about."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnitWarning)
        yield


# --- NaN and inf are named, not passed on ---------------------------------------------------------
@pytest.mark.parametrize(
    ("call", "pattern"),
    [
        (lambda: tilt.gravity_in_body(np.nan, 0), r"phi is nan; give a finite number"),
        (lambda: tilt.gravity_in_body(0, np.inf), r"theta is inf; give a finite number"),
        (lambda: tilt.gravity_in_body(0, 0, np.nan), r"psi is nan; give a finite number"),
        (lambda: tilt.gravity_in_body([0.1, np.nan, 0.2], 0), r"phi has 1 NaN or inf values \(first at index \(1,\)\)"),
        (lambda: tilt.gravity_in_body(np.nan, 0, order="xy"), r"phi is nan; give a finite number"),
        (lambda: tilt.gravity_in_body(0, 0, np.nan, order="xy"), r"psi is nan"),
        (lambda: tilt.gravity_in_body(0, 0, g=np.nan), r"g must be a positive number \(m/s\^2\); got nan\. Only the "
                                                       r"direction matters"),
        (lambda: tilt.course_form_error(np.nan, 0.1), r"phi is nan"),
        (lambda: hd.heading_error(np.nan, 0), r"psi_est is nan; give a finite number"),
        (lambda: hd.heading_error([0.0, 1.0], [0.0, np.nan]), r"psi_true has 1 NaN or inf values \(first at index "
                                                              r"\(1,\)\)"),
        (lambda: hd.heading_error(np.inf, 0), r"psi_est is inf"),
        (lambda: hd.tilt_angle(np.nan, 0), r"phi is nan; give a finite number"),
        (lambda: hd.tilt_angle(0, [0.0, np.inf]), r"theta has 1 NaN or inf values"),
    ],
    ids=["gravity phi", "gravity theta inf", "gravity psi", "gravity array", "gravity xy", "gravity xy psi",
         "gravity g", "course_form_error", "heading_error est", "heading_error true", "heading_error inf",
         "tilt_angle", "tilt_angle array"],
)
def test_nan_and_inf_are_refused_by_name(call, pattern):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # and no RuntimeWarning on the way
        with pytest.raises(IMULabError, match=pattern):
            call()


def test_tilt_angle_and_heading_error_still_broadcast():
    np.testing.assert_allclose(hd.tilt_angle(np.zeros(3), 0.0), 0.0)
    np.testing.assert_allclose(hd.tilt_angle(0.3, np.array([[0.0], [0.4]])).shape, (2, 1))
    assert hd.heading_error(np.radians(359.0), np.radians(1.0)) == pytest.approx(np.radians(-2.0))
    with pytest.raises(IMULabError, match=r"phi, theta must be scalars or arrays of one length"):
        hd.tilt_angle(np.zeros(3), np.zeros(4))


# --- rates beyond any body's, and steps whose angle overflows ----------------------------------------------
def test_rates_beyond_any_body_are_refused_naming_the_limit():
    pattern = (r"gyr reaches 1e\+154 rad/s \(at index \(0, 0\)\), beyond any body's rate: a MEMS gyro's full scale is "
               r"35 rad/s \(2000 deg/s\) and imu-lab refuses more than 10000 rad/s")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # before: RuntimeWarning overflow, then NaN quaternions
        with pytest.raises(IMULabError, match=pattern):
            gyro.integrate_quat(np.full((3, 3), 1e154), [0, 1, 2])
        with pytest.raises(IMULabError, match=r"rate reaches 1e\+300 rad/s"):
            gyro.integrate(np.full(3, 1e300), [0, 1, 2])
        with pytest.raises(IMULabError, match=r"gyr reaches 2e\+04 rad/s \(at index \(1, 2\)\)"):
            gyro.rates([[0, 0, 0], [0, 0, -2e4]])
    # 1000 rad/s, a fast simulated spin, is still integrated (with the deg/s warning it earns)
    with pytest.warns(UnitWarning, match="looks like deg/s"):
        q = gyro.integrate_quat(np.tile([0.0, 0.0, 1000.0], (201, 1)), np.arange(201) / 200.0)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0)


def test_a_step_whose_angle_overflows_is_named():
    w = np.tile([0.0, 0.0, 1.0], (3, 1))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # numpy's overflow on the way; the error says where
        with pytest.raises(IMULabError, match=r"the attitude overflowed: the step from t\[0\] = 0 s to t\[1\] = "
                                              r"1e\+200 s turns by 1e\+200 rad \(\|omega\| dt\)"):
            gyro.integrate_quat(w, [0.0, 1e200, 2e200])
    with pytest.raises(IMULabError, match=r"t spans -1e\+308 to 1e\+308 s, a time step too long to hold"):
        gyro.integrate_quat(w[:2], [-1e308, 1e308])
    with pytest.raises(IMULabError, match=r"t spans"):
        gyro.integrate(np.ones(2), [-1e308, 1e308])


@pytest.mark.parametrize("scale", [1e308, 1e-320], ids=["huge", "subnormal"])
def test_a_start_quaternion_of_extreme_numbers_is_still_a_direction(scale):
    q = gyro.integrate_quat(np.zeros((3, 3)), [0.0, 0.1, 0.2], q0=[scale, scale, 0.0, 0.0])
    np.testing.assert_allclose(q, np.tile([np.sqrt(0.5), np.sqrt(0.5), 0.0, 0.0], (3, 1)))


# --- properties: finite in, finite out (or a clear error) ---------------------------------------------------
@PROPS
@given(phi=ANY, theta=ANY, psi=ANY, order=st.sampled_from(["zyx", "xy"]))
def test_any_finite_attitude_gives_a_finite_gravity_reading_of_length_g(phi, theta, psi, order):
    with unit_warnings_off():
        a = tilt.gravity_in_body(phi, theta, psi, order=order)
    assert np.all(np.isfinite(a))
    assert np.linalg.norm(a) == pytest.approx(G, rel=1e-9)


@PROPS
@given(phi=ANY, theta=ANY, est=ANY, true=ANY)
def test_any_finite_angles_give_a_finite_tilt_and_heading_error(phi, theta, est, true):
    with unit_warnings_off():
        tilt_total = hd.tilt_angle(phi, theta)
    assert 0.0 <= tilt_total <= np.pi
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        e = hd.heading_error(est, true)  # 1e308 - (-1e308) overflows: each is wrapped first then
    assert -np.pi < e <= np.pi


@PROPS
@given(acc=st.tuples(ANY, ANY, ANY).filter(any))
def test_any_finite_nonzero_reading_gives_a_finite_tilt(acc):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a_x / a_z may overflow to inf: atan(inf) = 90 deg
        phi, theta = tilt.tilt_exact(acc)
        assert np.isfinite(phi) and np.isfinite(theta)
        try:
            phi, theta = tilt.tilt_course(acc)
        except IMULabError as err:
            assert "exactly 0" in str(err)  # a_z = 0: refused by name
            return
    assert np.isfinite(phi) and np.isfinite(theta)


@PROPS
@given(rates=st.lists(st.tuples(RATE, RATE, RATE), min_size=2, max_size=8),
       steps=st.lists(STEP, min_size=7, max_size=7), method=st.sampled_from(gyro._METHODS))
def test_integrating_any_finite_rates_gives_unit_quaternions_or_a_clear_error(rates, steps, method):
    w = np.array(rates)
    t = np.concatenate([[0.0], np.cumsum(steps)])[: len(w)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnitWarning)
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            q = gyro.integrate_quat(w, t, method=method)
        except IMULabError as err:
            assert re.search(r"beyond any body's rate|the attitude overflowed|t spans|strictly increasing", str(err))
            return
    assert np.all(np.isfinite(q))
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, rtol=1e-9)
