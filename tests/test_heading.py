import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import imu_lab
from imu_lab import IMULabError
from imu_lab import heading as hd
from imu_lab import magnetometer as mg
from imu_lab.rotations import euler_to_matrix, quat_to_euler
from imu_lab.simulate import BERLIN

D = np.radians
F = BERLIN.total_uT
DIP = D(BERLIN.dip_deg)
M_WORLD = hd.field_world(DIP, F)  # [F_h, 0, -F_v] in NWU


def body_field(phi, theta, psi):
    """What an ideal magnetometer reads at roll, pitch, yaw (rad): R^T m_world."""
    return np.einsum("...ji,j->...i", euler_to_matrix(phi, theta, psi), M_WORLD)


@pytest.fixture(scope="module")
def rec():
    return imu_lab.course_recording()


@pytest.fixture(scope="module")
def cal(rec):
    _, _, m = mg.distinct_samples(rec.segment("figure8"))
    return mg.calibrate_ellipsoid(m, field_uT=F)


@pytest.fixture(scope="module")
def turns(rec):
    return rec.segment("yaw_turns")


# --- the sign of yaw -------------------------------------------------------------------------
def test_level_body_facing_known_directions():
    f_h = F * np.cos(DIP)
    # facing north the field is straight ahead; facing west (psi = +90 deg, a turn to the left) it is on the
    # body's right, i.e. along -y; facing east on its left (+y); facing south behind it
    np.testing.assert_allclose(body_field(0, 0, D(90))[:2], [0, -f_h], atol=1e-12)
    np.testing.assert_allclose(body_field(0, 0, D(-90))[:2], [0, f_h], atol=1e-12)
    for psi_deg, m_xy in [(0, (1, 0)), (90, (0, -1)), (-90, (0, 1)), (180, (-1, 0)), (45, (1, -1)), (-135, (-1, 1))]:
        m = np.array([m_xy[0], m_xy[1], -2.0])
        assert np.degrees(hd.heading(m)) == pytest.approx(psi_deg)
    # the horizontal field for a level body is [F_h cos psi, -F_h sin psi]
    psi = D(np.arange(-179, 181, 7.0))
    m = body_field(0.0, 0.0, psi)
    np.testing.assert_allclose(m[:, :2], f_h * np.column_stack([np.cos(psi), -np.sin(psi)]), atol=1e-12)
    np.testing.assert_allclose(hd.heading(m), psi, atol=1e-12)


def test_tilt_compensated_heading_is_exact_at_any_attitude():
    rng = np.random.default_rng(3)
    phi = rng.uniform(-np.pi, np.pi, 500)
    theta = rng.uniform(D(-85), D(85), 500)
    psi = rng.uniform(-np.pi, np.pi, 500)
    m = body_field(phi, theta, psi)
    np.testing.assert_allclose(hd.heading_error(hd.heading_from_body(m, phi, theta), psi), 0, atol=1e-9)
    # the horizon-frame reading is the world field turned by -psi
    m_h = hd.tilt_correct(m, phi, theta)
    np.testing.assert_allclose(m_h[:, 2], M_WORLD[2], atol=1e-9)
    # one reading against many angles broadcasts, and one against one stays one
    assert hd.tilt_correct(m[0], phi[:4], theta[:4]).shape == (4, 3)
    np.testing.assert_allclose(hd.tilt_correct(m[0], phi[0], theta[0]), m_h[0], atol=1e-12)


def test_heading_agrees_with_scipy_rotations():
    # scipy's intrinsic "ZYX" Euler sequence [yaw, pitch, roll] is R = Rz Ry Rx, the package's order
    angles = np.array([[0.3, -0.2, 2.0], [-2.5, 0.6, -0.4], [3.0, 0.1, 0.9]])  # yaw, pitch, roll
    R = Rotation.from_euler("ZYX", angles)
    m_b = R.inv().apply(M_WORLD)
    psi = hd.heading_from_body(m_b, angles[:, 2], angles[:, 1])
    np.testing.assert_allclose(psi, angles[:, 0], atol=1e-12)


def test_without_tilt_compensation_the_error_follows_theory():
    # rolled by phi while facing north: read heading atan(sin phi tan dip)
    for phi_deg in (5, 15, 30):
        e = hd.heading_error_model(D(phi_deg), 0.0, 0.0, DIP)["uncompensated"]
        assert float(e) == pytest.approx(np.arctan(np.sin(D(phi_deg)) * np.tan(DIP)), abs=1e-12)
    # pitched by theta while facing west: read atan2(F_h, F_v sin theta) instead of 90 deg
    for theta_deg in (5, 15, 30):
        e = hd.heading_error_model(0.0, D(theta_deg), D(90), DIP)["uncompensated"]
        want = np.arctan2(np.cos(DIP), np.sin(DIP) * np.sin(D(theta_deg))) - D(90)
        assert float(e) == pytest.approx(want, abs=1e-12)
    worst = np.degrees(hd.uncompensated_error_curve(D([5, 15]), DIP))
    assert worst[0] > 10 and worst[1] > 35  # at this dip a 5 deg tilt already costs over 10 deg
    # with exact tilt the compensated error is zero; a 1 deg tilt error costs about tan(dip) deg
    d = hd.tilt_compensation_demo(0.0, 0.0, BERLIN.dip_deg, tilt_error_deg=1.0)
    assert np.degrees(hd.tilt_compensation_demo()["worst_compensated"]) < 1e-9
    assert np.degrees(d["worst_compensated"]) == pytest.approx(np.tan(DIP) * np.sqrt(2), rel=0.05)


# --- angles --------------------------------------------------------------------------------------
def test_wrapping():
    assert hd.heading(np.array([-1.0, 0.0, 0.0])) == np.pi  # due south is +180, never -180
    assert hd.heading(np.array([-1.0, -0.0, 0.0])) == np.pi
    assert np.degrees(hd.heading_error(D(359), D(1))) == pytest.approx(-2.0)
    assert np.degrees(hd.heading_error(D(-179), D(179))) == pytest.approx(2.0)
    e = hd.heading_error(np.linspace(-10, 10, 101), 0.0)
    assert np.all((e > -np.pi) & (e <= np.pi))


def test_circular_mean_across_180_degrees():
    a = D(np.array([179.0, -179.0, 178.0, -178.0, 180.0]))
    assert np.degrees(np.mean(a)) == pytest.approx(36.0)  # the arithmetic mean points the wrong way
    assert hd.circular_mean(a) == pytest.approx(np.pi)
    b = D(np.array([170.0, -176.0]))  # 14 deg apart across the cut: mean 177
    assert np.degrees(hd.circular_mean(b)) == pytest.approx(177.0)
    rng = np.random.default_rng(0)
    noisy = hd.heading_error(D(-178) + rng.normal(0, D(2), 400), 0.0)
    assert np.degrees(hd.circular_mean(noisy)) == pytest.approx(-178.0, abs=0.3)
    with pytest.raises(IMULabError, match="cancel"):
        hd.circular_mean([0.0, np.pi])


def test_relative_heading_removes_the_circular_mean_of_the_start():
    t = np.arange(0, 10, 0.01)
    turn = np.where(t < 2, 0.0, D(30) * (t - 2))
    rng = np.random.default_rng(1)
    psi = hd.heading_error(D(179) + turn + rng.normal(0, D(1), t.size), 0.0)
    assert np.degrees(hd.initial_heading(t, psi, seconds=2.0)) == pytest.approx(179.0, abs=0.2)
    rel = hd.relative_heading(t, psi, seconds=2.0)
    assert np.degrees(hd.rms(hd.heading_error(rel, turn))) < 1.2


# --- on the course recording -----------------------------------------------------------------------
def test_heading_error_after_full_calibration_with_true_tilt(turns, cal):
    r = hd.recording_heading(turns, cal, tilt="true")
    assert r["t"].size == 3901  # the distinct magnetometer samples of the 39 s segment
    assert np.degrees(hd.rms(r["error"])) < 2.0
    # in each turn: level, at 15 deg roll and at 30 deg pitch; the floor is the noise, 0.4 uT over F_h
    floor = np.degrees(0.4 / (F * np.cos(DIP)))
    for c, (e, n) in hd.error_by_tilt(r).items():
        assert n > 800, c
        assert np.degrees(e) < 2.0
        assert np.degrees(e) > 0.8 * floor


def test_heading_error_with_accelerometer_tilt(turns, cal):
    true = hd.rms(hd.recording_heading(turns, cal, tilt="true")["error"])
    acc = hd.rms(hd.recording_heading(turns, cal, tilt="accelerometer")["error"])
    # the accelerometer's bias tilts the horizon by a fraction of a degree: about 1.8 deg RMS in all
    assert true < acc < D(2.5)


def test_tilt_compensation_matters_on_the_recording(turns, cal):
    r = hd.recording_heading(turns, cal, tilt="none")
    by = hd.error_by_tilt(r)
    assert np.degrees(by[0.0][0]) < 2.0
    assert np.degrees(by[15.0][0]) > 20.0
    assert np.degrees(by[30.0][0]) > 40.0


def test_course_order_fails_at_tilt_while_sensor_order_does_not(rec, turns, cal):
    level = rec.between(69.0, 78.0)  # the level turn, as a course-style calibration
    idx, _, m = mg.distinct_samples(level)
    phi, theta, _ = quat_to_euler(level.ref_quat[idx])
    np.testing.assert_array_equal(hd.samples_with_true_tilt(level)[2], theta)
    course = hd.calibrate_course_order(m, phi, theta, soft=False)
    by = hd.error_by_tilt(hd.recording_heading(turns, course, order="course"))
    assert np.degrees(by[0.0][0]) < 5.0  # fine where it was calibrated ...
    assert np.degrees(by[15.0][0]) > 10.0  # ... but the offset R_tilt h moves with the tilt
    assert np.degrees(by[30.0][0]) > 20.0
    # the course order on the figure-8 sweep is worse still
    f8 = rec.segment("figure8")
    idx, _, m = mg.distinct_samples(f8)
    phi, theta, _ = quat_to_euler(f8.ref_quat[idx])
    course8 = hd.calibrate_course_order(m, phi, theta)
    assert np.degrees(hd.rms(hd.recording_heading(turns, course8, order="course")["error"])) > 20.0
    with pytest.raises(IMULabError, match="horizon-frame"):
        hd.recording_heading(turns, cal, order="course")


def test_course_order_equals_sensor_order_for_a_level_body():
    # level everywhere: the tilt correction is the identity and the two orders must agree exactly
    psi = np.linspace(-np.pi, np.pi, 200, endpoint=False)
    m = mg.distort(body_field(0.0, 0.0, psi), [20.0, -10.0, 5.0], np.diag([1.1, 0.9, 1.0]))
    zero = np.zeros_like(psi)
    course = hd.calibrate_course_order(m, zero, zero, soft=False)
    sensor = mg.calibrate_minmax(m, soft=False, check="off")
    np.testing.assert_allclose(course.h, sensor.h)
    np.testing.assert_allclose(hd.heading_course_order(m, zero, zero, course),
                               hd.heading_from_body(sensor.apply(m), zero, zero), atol=1e-12)
    # the course's soft-iron scale cannot be formed from a level turn: m_z never changes
    with pytest.raises(IMULabError, match="axis z"):
        hd.calibrate_course_order(m, zero, zero)


def test_bad_input():
    with pytest.raises(IMULabError, match="horizontal"):
        hd.heading(np.array([0.0, 0.0, -40.0]))
    with pytest.raises(IMULabError, match="tilt must be"):
        hd.recording_heading(imu_lab.course_recording().segment("rest"),
                             mg.Calibration(h=np.zeros(3), S=np.eye(3), method="none"), tilt="gyro")
    with pytest.raises(IMULabError, match="one length"):
        hd.initial_heading(np.arange(5.0), np.zeros(4))
