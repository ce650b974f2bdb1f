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


# --------------------------------------------------------------------------------------
# The lever arm (notebook 01b)
# --------------------------------------------------------------------------------------
def test_a_steady_spin_gives_w2r_towards_the_centre():
    from imu_lab.tilt import lever_arm_acceleration

    w = 2 * np.pi  # one turn per second about z, rad/s
    a = lever_arm_acceleration([0, 0, w], [0, 0, 0], [0.10, 0, 0])
    np.testing.assert_allclose(a, [-w**2 * 0.10, 0, 0], atol=1e-12)  # 3.948 m/s^2 towards the axis
    assert a[0] == pytest.approx(-3.9478, abs=1e-4)
    # the distance from the axis counts, not from O: r with a part along the axis gives the same
    np.testing.assert_allclose(lever_arm_acceleration([0, 0, w], [0, 0, 0], [0.10, 0, 0.05]), a, atol=1e-12)
    # on the axis: nothing
    np.testing.assert_allclose(lever_arm_acceleration([0, 0, w], [0, 0, 0], [0, 0, 0.1]), 0.0, atol=1e-12)


def test_a_spin_up_gives_alpha_r_tangentially_and_rows_work():
    from imu_lab.tilt import lever_arm_acceleration

    np.testing.assert_allclose(lever_arm_acceleration([0, 0, 0], [0, 0, 5.0], [0.1, 0, 0]), [0, 0.5, 0], atol=1e-12)
    w = np.array([[0.0, 0.0, 2.0], [1.0, 0.0, 0.0]])
    a = lever_arm_acceleration(w, np.zeros((2, 3)), [0.0, 0.1, 0.0])
    np.testing.assert_allclose(a, [[0, -0.4, 0], [0, -0.1, 0]], atol=1e-12)
    with pytest.raises(IMULabError, match="one position"):
        lever_arm_acceleration(w, np.zeros((2, 3)), np.zeros((2, 3)))


def test_the_fix_removes_the_lever_arm_of_a_known_motion():
    from imu_lab.tilt import angle_between, lever_arm_acceleration, remove_lever_arm

    fs = 200.0
    t = np.arange(0, 20, 1 / fs)
    w = np.stack([2.0 * np.sin(2 * np.pi * 0.5 * t), 1.5 * np.sin(2 * np.pi * 0.3 * t + 1), 0.5 + 0 * t], axis=1)
    alpha = np.gradient(w, t, axis=0)
    r = np.array([0.08, 0.02, 0.0])
    centre = gravity_in_body(0.2 * np.sin(t), 0.1 * np.cos(t))
    off = centre + lever_arm_acceleration(w, alpha, r)
    added = np.degrees(angle_between(off, centre))
    assert added.max() > 1.0  # a real effect: over a degree at 8 cm
    for causal, share in ((False, 0.01), (True, 0.05)):  # offline (zero phase) and in real time (it lags)
        fixed = np.degrees(angle_between(remove_lever_arm(off, w, fs, r, wn=80.0, causal=causal), centre))
        assert fixed[int(fs):-int(fs)].max() < share * added.max()  # away from the filter's start and end
    assert angle_between([1, 0, 0], [0, 0, 2]) == pytest.approx(np.pi / 2)


# --------------------------------------------------------------------------------------
# The exercises' fresh inputs (lessons 00 and 01)
# --------------------------------------------------------------------------------------
def test_the_tilt_exercise_passes_the_solution_and_fails_typical_slips(capsys):
    from imu_lab.lessons import lesson01
    from imu_lab.lessons.selfcheck import FAIL, PASS, function_verdict

    def exact_with_atan(acc):
        a_x, a_y, a_z = acc
        return np.arctan(a_y / a_z), np.arctan2(-a_x, np.hypot(a_y, a_z))

    def exact_assuming_g(acc):
        a_x, a_y, a_z = acc
        return np.arctan2(a_y, a_z), np.arcsin(np.clip(-a_x / G, -1, 1))

    def course_wrong_sign(acc):
        a_x, a_y, a_z = acc
        theta = np.arctan(a_x / a_z)
        return np.arctan(a_y / (-a_x * np.sin(theta) + a_z * np.cos(theta))), theta

    for seed in range(200):
        rng = np.random.default_rng(seed)
        course = lesson01.fresh_readings(rng=rng, upside_down=False)
        exact = lesson01.fresh_readings(rng=rng)
        assert all(a[2] > 0 for a in course) and sum(a[2] < 0 for a in exact) == 4
        lengths = np.linalg.norm(exact, axis=1) / G
        assert lengths.min() >= 0.3 and lengths.max() <= 2.0 and np.ptp(lengths) > 0.05
        for mine, ref, inputs in ((lesson01.worked_tilt_course, tilt_course, course),
                                  (lesson01.worked_tilt_exact, tilt_exact, exact)):
            assert function_verdict("mine", mine, ref, inputs, 1e-6, unit="rad", angle=True) == PASS
        for wrong in (exact_with_atan, exact_assuming_g):
            assert function_verdict("wrong", wrong, tilt_exact, exact, 1e-6, unit="rad", angle=True) == FAIL
        assert function_verdict("wrong", course_wrong_sign, tilt_course, course, 1e-6, unit="rad") == FAIL
    capsys.readouterr()
    assert lesson01.fresh_readings(rng=np.random.default_rng(1))[0].shape == (3,)
    first, again = lesson01.fresh_readings(), lesson01.fresh_readings()
    assert not np.allclose(first, again)  # unseeded: new readings on every run


def test_the_units_exercise_passes_the_solution_and_fails_typical_slips(capsys):
    from imu_lab.lessons import lesson00
    from imu_lab.lessons.selfcheck import FAIL, PASS, function_verdict

    for seed in range(200):
        inputs = lesson00.fresh_raw(rng=np.random.default_rng(seed))
        assert function_verdict("mine", lesson00.worked_to_course_units, lesson00.to_course_units, inputs, 1e-9) == PASS
        for wrong in (lambda a, w: (a * 9.81, np.radians(w)), lambda a, w: (a * G, w),
                      lambda a, w: (a * G, np.degrees(w))):
            assert function_verdict("wrong", wrong, lesson00.to_course_units, inputs, 1e-9) == FAIL
    capsys.readouterr()
    acc, gyr = lesson00.to_course_units([0, 0, 1.0], [180.0, 0, 0])
    np.testing.assert_allclose(acc, [0, 0, G])
    np.testing.assert_allclose(gyr, [np.pi, 0, 0])


def test_the_lever_arm_exercise_passes_the_solution_and_fails_typical_slips(capsys):
    from imu_lab.lessons import lesson01
    from imu_lab.lessons.selfcheck import FAIL, PASS, function_verdict
    from imu_lab.tilt import lever_arm_acceleration

    slips = (lambda w, a, r: np.cross(r, a) + np.cross(w, np.cross(w, r)),  # r x alpha
             lambda w, a, r: np.cross(a, r) + np.cross(w, np.cross(r, w)),  # the centripetal term outwards
             lambda w, a, r: np.cross(w, np.cross(w, r)))  # the tangential term forgotten
    for seed in range(200):
        inputs = lesson01.fresh_motions(rng=np.random.default_rng(seed))
        assert function_verdict("mine", lesson01.worked_lever_arm, lever_arm_acceleration, inputs, 1e-9) == PASS
        for wrong in slips:
            assert function_verdict("wrong", wrong, lever_arm_acceleration, inputs, 1e-9) == FAIL
    capsys.readouterr()
