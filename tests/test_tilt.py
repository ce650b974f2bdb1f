import numpy as np
import pytest

from imu_lab import G, IMULabError, gravity_in_body, tilt_course, tilt_exact
from imu_lab.rotations import euler_to_matrix
from imu_lab.tilt import course_form_error, course_form_valid_up_to

D = np.radians


def grid(lim, n=61):
    g = np.linspace(-lim, lim, n)
    P, T = np.meshgrid(g, g)
    return P.ravel(), T.ravel()


def test_gravity_reading_at_known_attitudes():
    np.testing.assert_allclose(gravity_in_body(0, 0), [0, 0, G])
    # pitch +90 deg turns the x axis to point down (right-handed about y, z up): it reads -g
    np.testing.assert_allclose(gravity_in_body(0, D(90)), [-G, 0, 0], atol=1e-12)
    # rolled right by 90 deg: y axis points up
    np.testing.assert_allclose(gravity_in_body(D(90), 0), [0, G, 0], atol=1e-12)
    # course formula for the Z-Y-X order
    phi, theta = 0.3, -0.2
    np.testing.assert_allclose(
        gravity_in_body(phi, theta),
        G * np.array([-np.sin(theta), np.sin(phi) * np.cos(theta), np.cos(phi) * np.cos(theta)]),
    )


def test_yaw_does_not_change_gravity():
    a0 = gravity_in_body(0.2, 0.4, 0.0)
    for psi in np.linspace(-np.pi, np.pi, 9):
        np.testing.assert_allclose(gravity_in_body(0.2, 0.4, psi), a0, atol=1e-12)


def test_exact_form_is_exact_everywhere_but_gimbal_lock():
    phi, theta = grid(D(179))
    keep = np.abs(theta) < D(89.9)
    phi, theta = phi[keep], theta[keep]
    est_phi, est_theta = tilt_exact(gravity_in_body(phi, theta))
    np.testing.assert_allclose(est_theta, theta, atol=1e-10)
    np.testing.assert_allclose(est_phi, phi, atol=1e-10)


def test_exact_form_upside_down():
    phi, theta = tilt_exact([0.0, 0.0, -G])
    assert abs(phi) == pytest.approx(np.pi)
    assert theta == pytest.approx(0.0)


def test_course_form_is_exact_for_its_own_order():
    phi, theta = grid(D(80))
    est_phi, est_theta = tilt_course(gravity_in_body(phi, theta, order="xy"))
    np.testing.assert_allclose(est_phi, phi, atol=1e-10)
    np.testing.assert_allclose(est_theta, theta, atol=1e-10)


def test_both_forms_agree_within_10_deg():
    phi, theta = grid(D(10))
    a = gravity_in_body(phi, theta)
    cp, ct = tilt_course(a)
    ep, et = tilt_exact(a)
    # the course form departs by at most 0.16 deg inside +/-10 deg, 0.02 deg inside +/-5 deg
    assert D(0.14) < np.max(np.abs(cp - ep)) < D(0.16)
    assert D(0.14) < np.max(np.abs(ct - et)) < D(0.16)
    inner = (np.abs(phi) <= D(5)) & (np.abs(theta) <= D(5))
    assert np.max(np.abs(ct - et)[inner]) < D(0.02)


def test_course_form_departs_by_about_3_deg_at_30_deg():
    ep, et = course_form_error(D(30), D(30))
    worst = np.degrees(max(abs(ep), abs(et)))
    assert 2.0 < worst < 4.5


def test_course_form_fails_upside_down():
    # a body at roll 170 deg: the course form returns a small roll instead
    est_phi, _ = tilt_course(gravity_in_body(D(170), 0.0))
    assert abs(np.degrees(est_phi)) < 20


def test_valid_region():
    a = course_form_valid_up_to(D(0.1))
    b = course_form_valid_up_to(D(1.0))
    # within 0.1 deg up to about 8.5 deg, within 1 deg up to about 18.5 deg
    assert D(8) <= a < D(9)
    assert D(18) <= b < D(19)


def test_single_sample_returns_floats():
    phi, theta = tilt_exact([0.0, 0.0, G])
    assert isinstance(phi, float) and isinstance(theta, float)


def test_any_unit_works_only_direction_matters():
    a = gravity_in_body(0.1, 0.2)
    np.testing.assert_allclose(tilt_exact(a), tilt_exact(a / G))


def test_tilt_with_linear_acceleration_is_wrong():
    # level body accelerating forward at 2 m/s^2 reads a_x = +2: pitch appears as atan(2/g)
    R = euler_to_matrix(0.0, 0.0)
    acc = R.T @ (np.array([2.0, 0, 0]) + [0, 0, G])
    _, theta = tilt_exact(acc)
    assert np.degrees(theta) == pytest.approx(-np.degrees(np.arctan(2 / G)), rel=1e-9)


def test_bad_input_is_explained():
    with pytest.raises(IMULabError, match="transposed"):
        tilt_exact(np.ones((3, 100)))
    with pytest.raises(IMULabError, match="zero-length"):
        tilt_exact([0.0, 0.0, 0.0])
    with pytest.raises(IMULabError, match="NaN"):
        tilt_exact([np.nan, 0.0, 1.0])
    with pytest.raises(IMULabError, match="a_z"):
        tilt_course([1.0, 0.0, 0.0])


def test_gravity_in_body_names_degrees_given_for_radians():
    import warnings

    from imu_lab import UnitWarning

    with pytest.warns(UnitWarning, match=r"phi looks like degrees.*np\.radians\(phi\)"):
        gravity_in_body(20.0, 0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gravity_in_body(np.radians(20.0), np.radians(10.0))


def test_tilt_error_is_the_angle_between_the_verticals_and_never_exceeds_180():
    from imu_lab.rotations import euler_to_quat
    from imu_lab.tilt import tilt_error

    # a body at roll 179, pitch 85: the reading of the true attitude has no tilt error at all
    q = euler_to_quat(D(np.array([179.0, -179.0, 30.0])), D(np.array([85.0, -89.0, 0.0])), 0.0)
    a = gravity_in_body(D(np.array([179.0, -179.0, 30.0])), D(np.array([85.0, -89.0, 0.0])))
    np.testing.assert_allclose(tilt_error(a, q), 0.0, atol=1e-6)
    # upside down against level: 180 deg, and only the direction of the reading counts
    level = np.tile([1.0, 0.0, 0.0, 0.0], (2, 1))
    np.testing.assert_allclose(np.degrees(tilt_error([[0, 0, -9.81], [0, 0, -0.5]], level)), 180.0, atol=1e-9)
    # a reading tilted by 30 deg about x, against level
    np.testing.assert_allclose(np.degrees(tilt_error(gravity_in_body(D(30), 0.0)[None], level[:1])), 30.0, atol=1e-9)
    out = tilt_error(np.ones((3, 3)), np.array([[1.0, 0, 0, 0], [np.nan] * 4, [1.0, 0, 0, 0]]))
    assert np.isnan(out[1]) and np.all(np.isfinite(out[[0, 2]]))
    with pytest.raises(IMULabError, match="one quaternion per reading"):
        tilt_error(np.ones((3, 3)), np.ones((2, 4)))


def test_course_form_error_is_wrapped():
    err_phi, _ = course_form_error(D(179.0), D(0.0))  # atan answers -1 deg for 179: 180 off, not -180 or 360
    assert -np.pi < float(err_phi) <= np.pi
