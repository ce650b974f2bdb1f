
import dataclasses
import warnings

import matplotlib

from imu_lab import evaluate
from imu_lab.lessons import lesson06

matplotlib.use("Agg")
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import imu_lab
from imu_lab import IMULabError
from imu_lab import heading as hd
from imu_lab import magnetometer as mg
from imu_lab.conventions import wrap_angle
from imu_lab.recordings.simulate import BERLIN, ICM20948
from imu_lab.rotations import Rx, Ry, euler_to_matrix, quat_to_euler

D = np.radians
F = BERLIN.total_uT
DIP = D(BERLIN.dip_deg)
M_WORLD = hd.field_world(DIP, F)  # [F_h, 0, -F_v] in NWU


def body_field(phi, theta, psi):
    """What an ideal magnetometer reads at roll, pitch, yaw (rad): R^T m_world."""
    return np.einsum("...ji,j->...i", euler_to_matrix(phi, theta, psi), M_WORLD)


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
        e = lesson06.heading_error_model(D(phi_deg), 0.0, 0.0, DIP)["uncompensated"]
        assert float(e) == pytest.approx(np.arctan(np.sin(D(phi_deg)) * np.tan(DIP)), abs=1e-12)
    # pitched by theta while facing west: read atan2(F_h, F_v sin theta) instead of 90 deg
    for theta_deg in (5, 15, 30):
        e = lesson06.heading_error_model(0.0, D(theta_deg), D(90), DIP)["uncompensated"]
        want = np.arctan2(np.cos(DIP), np.sin(DIP) * np.sin(D(theta_deg))) - D(90)
        assert float(e) == pytest.approx(want, abs=1e-12)
    worst = np.degrees(lesson06.uncompensated_error_curve(D([5, 15]), DIP))
    assert worst[0] > 10 and worst[1] > 35  # at this dip a 5 deg tilt already costs over 10 deg
    # with exact tilt the compensated error is zero; a 1 deg tilt error costs about tan(dip) deg
    d = lesson06.tilt_compensation_demo(0.0, 0.0, BERLIN.dip_deg, tilt_error_deg=1.0)
    assert np.degrees(lesson06.tilt_compensation_demo()["worst_compensated"]) < 1e-9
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
@pytest.fixture(scope="module")
def exact():
    """The simulated board's exact calibration S = D^-1: D is general (D = R P), and no ellipsoid fit finds its R."""
    return mg.Calibration(h=ICM20948.mag.h, S=np.linalg.inv(ICM20948.mag.D), method="the simulator's distortion")


def test_heading_error_after_full_calibration_with_true_tilt(turns, cal, exact):
    r = evaluate.recording_heading(turns, exact, tilt="true")
    assert r["t"].size == 3901  # the distinct magnetometer samples of the 39 s segment
    assert np.degrees(hd.rms(r["error"])) < 2.0
    # in each turn: level, at 15 deg roll and at 30 deg pitch; the floor is the noise, 0.4 uT over F_h
    floor = np.degrees(0.4 / (F * np.cos(DIP)))
    for c, (e, n) in lesson06.error_by_tilt(r).items():
        assert n > 800, c
        assert np.degrees(e) < 2.0
        assert np.degrees(e) > 0.8 * floor
    # The ellipsoid fit leaves the soft iron's rotation R (about 2 deg); at a dip of 68 deg it turns the horizontal
    # field by up to tan(68 deg) = 2.5 times that: the fit's heading is off by 2 to 5 deg at every tilt.
    fit = evaluate.recording_heading(turns, cal, tilt="true")
    for c, (e, _) in lesson06.error_by_tilt(fit).items():
        assert 2.0 < np.degrees(e) < 5.0, c


def test_heading_error_with_accelerometer_tilt(turns, cal, exact):
    true = hd.rms(evaluate.recording_heading(turns, exact, tilt="true")["error"])
    acc = hd.rms(evaluate.recording_heading(turns, exact, tilt="accelerometer")["error"])
    # the accelerometer's bias and cross-axis error tilt the horizon by a fraction of a degree
    assert true < acc < D(2.5)
    # with the fit's calibration the accelerometer's errors may cancel part of the soft iron's rotation, or add
    fit = hd.rms(evaluate.recording_heading(turns, cal, tilt="accelerometer")["error"])
    assert D(2.0) < fit < D(5.0)


def test_lesson06_prints_nothing_before_the_exercise_or_section_4_that_answers_them(turns, cal, capsys):
    """Section 1 shows the two wrong readings, not the exercise's atan2(-m_y, m_x); section 4 prints the tilt errors
    and the dip, not the law of slider question 3 (the key does), and says why 0.00 deg is added in quadrature."""
    lesson06.sign_and_quadrant()
    out = capsys.readouterr().out
    assert "atan2(m_y, m_x) =   -90.0 deg" in out and "-m_y" not in out
    notebook, values = lesson06._q2_lines(turns, cal, by_pose=True, law=False)
    key, key_values = lesson06._q2_lines(turns, cal)
    assert values == key_values
    assert not any("tan(dip)" in ln or "eps" in ln for ln in notebook)
    assert any(ln.startswith("the dip measured on these turns: ") for ln in notebook)
    assert any("tan(dip) times the larger tilt error" in ln for ln in key)
    (quad,) = [ln for ln in notebook if "added in quadrature: " in ln]
    smaller = values["rms_acc_deg"] < values["rms_true_deg"]
    assert ("0.00 deg (none, as the error is smaller" in quad) == smaller
    assert smaller or "= sqrt(" in quad


def test_tilt_compensation_matters_on_the_recording(turns, cal, exact):
    assert np.degrees(lesson06.error_by_tilt(evaluate.recording_heading(turns, exact, tilt="none"))[0.0][0]) < 2.0
    r = evaluate.recording_heading(turns, cal, tilt="none")
    by = lesson06.error_by_tilt(r)
    assert np.degrees(by[0.0][0]) < 5.0
    assert np.degrees(by[15.0][0]) > 20.0
    assert np.degrees(by[30.0][0]) > 40.0


def test_course_order_fails_at_tilt_while_sensor_order_does_not(rec, turns, cal):
    level = rec.between(69.0, 78.0)  # the level turn, as a course-style calibration
    idx, _, m = evaluate.distinct_samples(level)
    phi, theta, _ = quat_to_euler(level.ref_quat[idx])
    np.testing.assert_array_equal(evaluate.samples_with_true_tilt(level)[2], theta)
    course = hd.calibrate_course_order(m, phi, theta, soft=False)
    by = lesson06.error_by_tilt(evaluate.recording_heading(turns, course, order="course"))
    assert np.degrees(by[0.0][0]) < 5.0  # fine where it was calibrated ...
    assert np.degrees(by[15.0][0]) > 10.0  # ... but the offset R_tilt h moves with the tilt
    assert np.degrees(by[30.0][0]) > 20.0
    # the course order on the figure-8 sweep is worse still
    f8 = rec.segment("figure8")
    idx, _, m = evaluate.distinct_samples(f8)
    phi, theta, _ = quat_to_euler(f8.ref_quat[idx])
    course8 = hd.calibrate_course_order(m, phi, theta)
    assert np.degrees(hd.rms(evaluate.recording_heading(turns, course8, order="course")["error"])) > 20.0
    with pytest.raises(IMULabError, match="horizon-frame"):
        evaluate.recording_heading(turns, cal, order="course")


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
        evaluate.recording_heading(imu_lab.course_recording().segment("rest"),
                             mg.Calibration(h=np.zeros(3), S=np.eye(3), method="none"), tilt="gyro")
    with pytest.raises(IMULabError, match="one length"):
        hd.initial_heading(np.arange(5.0), np.zeros(4))


# --- degrees passed for radians ------------------------------------------------------------------
@pytest.mark.parametrize(("call", "name", "value"), [
    (lambda: hd.heading_from_body(M_WORLD, 15, 0), "phi", "15"),
    (lambda: hd.heading_from_body(M_WORLD, 0.1, -20.0), "theta", "20"),
    (lambda: hd.field_world(68, 50), "dip", "68"),
    (lambda: hd.circular_mean(np.array([170, -170])), "angles", "170"),
    (lambda: lesson06.uncompensated_error_curve([2, 5], 68), "dip", "68"),
    (lambda: lesson06.uncompensated_error_curve([20, 30], DIP), "tilts", "30"),
    (lambda: hd.initial_heading(np.arange(3.0), np.array([178.0, 179.0, -179.0])), "psi", "179"),
    (lambda: hd.tilt_angle(np.array([10.0, 20.0]), 0.0), "phi", "20"),
    (lambda: lesson06.heading_error_model(0.1, 0.0, 90.0, DIP), "psi", "90"),
])
def test_degrees_for_radians_warn_naming_the_argument_and_the_fix(call, name, value):
    with pytest.warns(imu_lab.UnitWarning) as caught:
        call()
    assert len(caught) == 1  # one warning per mistake, not one per function it passes through
    msg = str(caught[0].message)
    assert msg.startswith(f"{name} looks like degrees, not rad: |{name}| reaches {value}")
    assert f"pass np.radians({name})" in msg
    assert caught[0].filename == __file__  # it points at the caller's line, not inside the package


def test_a_dip_past_90_degrees_warns_and_radians_stay_quiet():
    with pytest.warns(imu_lab.UnitWarning, match=r"dip looks like degrees.*more than pi/2 rad"):
        hd.field_world(2.0)  # 115 deg: no field dips past straight down
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        hd.field_world(D(-68), F)
        hd.heading_from_body(body_field(D(40), D(-35), D(170)), D(40), D(-35))
        hd.circular_mean(D(np.array([170.0, -170.0])))
        lesson06.uncompensated_error_curve(D(np.array([2.0, 30.0])), DIP)
        lesson06.tilt_compensation_demo(45.0, -45.0, -80.0, 5.0)  # its arguments are in deg by name
        # unwrapped angles up to a full turn are radians too
        assert hd.circular_mean([6.2, 6.28]) == pytest.approx(wrap_angle(6.24), abs=1e-3)


# --- where the uncompensated error is largest and zero -------------------------------------------
def test_where_the_uncompensated_error_is_largest_and_zero():
    roll = lesson06.uncompensated_error_where(15.0, 0.0, 68.0)
    # facing north, rolled by phi, the heading reads atan(sin phi tan dip) (uncompensated_error_curve's docstring)
    assert roll["at_north"] == pytest.approx(np.arctan(np.sin(D(15)) * np.tan(DIP)), abs=1e-12)
    assert np.degrees(roll["at_north"]) == pytest.approx(32.64, abs=0.01)
    # facing west or east the roll turns the reading about the x axis, which reads 0: no error
    np.testing.assert_allclose(np.degrees(roll["psi_zero"]), [-90.0, 90.0], atol=1e-3)
    model = lesson06.heading_error_model(D(15), 0.0, D([-90.0, 90.0]), DIP)
    np.testing.assert_allclose(np.degrees(model["uncompensated"]),
                               0.0, atol=1e-9)
    # the worst: the same as the curve's, not at heading 0, and where a fine optimiser finds it
    assert roll["worst"] == pytest.approx(lesson06.uncompensated_error_curve(D(15), DIP, "roll", n_yaw=3600)[0])
    assert roll["worst"] > roll["at_north"] + D(8)
    from scipy.optimize import minimize_scalar

    def neg(p):
        return -abs(float(lesson06.heading_error_model(D(15), 0.0, p, DIP)["uncompensated"]))

    for p in roll["psi_worst"]:
        best = minimize_scalar(neg, bounds=(p - D(1), p + D(1)), method="bounded", options={"xatol": 1e-10})
        assert abs(best.x - p) < D(0.1) and -best.fun == pytest.approx(roll["worst"], abs=1e-6)
    np.testing.assert_allclose(np.degrees(roll["psi_worst"]), [-136.3, -43.7], atol=0.06)
    # a pitch gives the roll's curve moved by 90 deg: zero facing north and south
    pitch = lesson06.uncompensated_error_where(0.0, 15.0, 68.0)
    np.testing.assert_allclose(np.degrees(pitch["psi_zero"]), [0.0, 180.0], atol=1e-3)
    np.testing.assert_allclose(np.sort(pitch["psi_worst"]), np.sort(wrap_angle(roll["psi_worst"] - np.pi / 2)),
                               atol=1e-9)
    assert pitch["at_north"] == pytest.approx(0.0, abs=1e-12)
    # past 90 deg - dip the compass points backwards: a jump through 180 deg is not a zero
    flip = lesson06.uncompensated_error_where(30.0, 0.0, 68.0)
    assert np.degrees(flip["worst"]) == pytest.approx(180.0, abs=0.1)
    np.testing.assert_allclose(np.degrees(flip["psi_zero"]), [90.0], atol=1e-3)


def test_the_southern_curve_is_the_northern_one_moved_by_half_a_turn():
    # the southern field [F_h, 0, F_v] is minus the northern one turned by 180 deg about the vertical; minus a
    # field turns every heading by 180 deg alike, so e_south(psi) = e_north(psi + 180 deg) at any tilt
    psi = D(np.arange(-180.0, 180.0, 3.0))
    for phi, theta in ((D(15), 0.0), (0.0, D(20)), (D(10), D(-12))):
        south = lesson06.heading_error_model(phi, theta, psi, -DIP)["uncompensated"]
        north = lesson06.heading_error_model(phi, theta, psi + np.pi, DIP)["uncompensated"]
        np.testing.assert_allclose(hd.heading_error(south, north), 0.0, atol=1e-12)
    # for a pure roll that is also the mirror image -e_north(-psi), and not the plain sign flip -e_north(psi)
    south = lesson06.heading_error_model(D(15), 0.0, psi, -DIP)["uncompensated"]
    np.testing.assert_allclose(south, -lesson06.heading_error_model(D(15), 0.0, -psi, DIP)["uncompensated"], atol=1e-12)
    north = lesson06.heading_error_model(D(15), 0.0, psi, DIP)["uncompensated"]
    assert np.degrees(np.max(np.abs(south + north))) > 20.0
    # for a pitch the mirror image is not the southern curve
    pitch_s = lesson06.heading_error_model(0.0, D(15), psi, -DIP)["uncompensated"]
    pitch_mirror = -lesson06.heading_error_model(0.0, D(15), -psi, DIP)["uncompensated"]
    assert np.degrees(np.max(np.abs(hd.heading_error(pitch_s, pitch_mirror)))) > 20.0


# --- the heading without a ground truth, and the figures ------------------------------------------
def test_heading_estimate_needs_no_ground_truth(turns, cal):
    for tilt in ("true", "accelerometer", "none"):
        est = evaluate.recording_heading_estimate(turns, cal, tilt=tilt)
        res = evaluate.recording_heading(turns, cal, tilt=tilt)
        np.testing.assert_array_equal(est["t"], res["t"])
        np.testing.assert_allclose(est["psi"], res["psi"], atol=1e-12)
    blind = dataclasses.replace(turns, ref_quat=None, check_units=False)
    est = evaluate.recording_heading_estimate(blind, cal)
    assert np.degrees(hd.rms(hd.heading_error(est["psi"], evaluate.recording_heading(turns, cal)["psi_true"]))) < 5.0
    with pytest.raises(IMULabError, match=r"no ground truth \(ref_quat\) for the true tilt; use tilt='accelerometer'"):
        evaluate.recording_heading_estimate(blind, cal, tilt="true")
    with pytest.raises(IMULabError, match="needs a sensor-frame calibration"):
        evaluate.recording_heading_estimate(blind, hd.calibrate_course_order(*evaluate.samples_with_true_tilt(turns)))
    with pytest.raises(IMULabError, match="tilt must be"):
        evaluate.recording_heading_estimate(blind, cal, tilt="gyro")


def test_heading_plot_with_and_without_truth(turns, cal):
    import matplotlib.pyplot as plt

    res = evaluate.recording_heading(turns, cal)
    fig = lesson06.heading_plot({"a": res, "b": evaluate.recording_heading(turns, cal, tilt="none")})
    ax = fig.axes[0]
    truth = next(line for line in ax.lines if line.get_label() == "ground truth")
    dots = [line for line in ax.lines if line.get_label() in ("a", "b")]
    assert len(fig.axes) == 2 and all(truth.get_zorder() > d.get_zorder() for d in dots)  # truth drawn on top
    assert truth.get_linestyle() != dots[0].get_linestyle()
    plt.close(fig)
    fig = lesson06.heading_plot({"estimate": evaluate.recording_heading_estimate(turns, cal)})
    assert len(fig.axes) == 1 and [line.get_label() for line in fig.axes[0].lines] == ["estimate"]
    assert fig.axes[0].get_xlabel() == "time (s)"
    plt.close(fig)


@pytest.mark.parametrize(("roll", "pitch", "dip"), [(15, 0, 68), (0, 15, 68), (25, 0, 68), (45, 45, 80), (5, 0, 0)])
def test_explorer_axis_holds_the_curves_and_the_legend_covers_none(roll, pitch, dip):
    import matplotlib.pyplot as plt

    fig = lesson06.show_tilt_compensation(roll, pitch, dip, 2.0)
    ax = fig.axes[0]
    d = lesson06.tilt_compensation_demo(roll, pitch, dip, 2.0)
    worst = np.degrees(max(d["worst_uncompensated"], d["worst_compensated"]))
    lo, hi = ax.get_ylim()
    assert -lo >= worst and hi >= worst and hi <= max(2.5 * worst, 2.1)  # nothing clipped, no wasted range
    fig.canvas.draw()
    leg, box = ax.get_legend().get_window_extent(), ax.get_window_extent()
    assert leg.y1 <= box.y0  # the legend sits below the axes
    plt.close(fig)


def test_tilt_error_plot_keeps_equal_markers_visible(turns, cal):
    import matplotlib.pyplot as plt

    results = {"a": evaluate.recording_heading(turns, cal), "b": evaluate.recording_heading(turns, cal, tilt="none")}
    fig = lesson06.tilt_error_plot(results, DIP)
    marks = [line for line in fig.axes[0].lines if line.get_marker() == "o"]
    first, second = marks[0], marks[len(marks) // 2]  # the first result's level marker, the second's
    assert first.get_color() != second.get_color()
    assert second.get_markersize() < first.get_markersize() and second.get_zorder() > first.get_zorder()
    plt.close(fig)


# --------------------------------------------------------------------------------------
# Lesson 06's exercise: the compass checked on fresh inputs
# --------------------------------------------------------------------------------------
def _reference_compass(m_b, phi, theta):
    m_h = Ry(theta) @ Rx(phi) @ np.asarray(m_b, float)
    return imu_lab.wrap_angle(np.arctan2(-m_h[1], m_h[0]))


_WRONG_COMPASSES = {
    "the sign of y dropped": (lambda m, p, t: np.arctan2((Ry(t) @ Rx(p) @ m)[1], (Ry(t) @ Rx(p) @ m)[0]), "not yet"),
    "no tilt compensation": (lambda m, p, t: np.arctan2(-m[1], m[0]), "not yet"),
    "pitch undone before roll": (lambda m, p, t: np.arctan2(-(Rx(p) @ Ry(t) @ m)[1], (Rx(p) @ Ry(t) @ m)[0]),
                                 "not yet"),
    "the inverse tilt": (lambda m, p, t: np.arctan2(-((Ry(t) @ Rx(p)).T @ m)[1], ((Ry(t) @ Rx(p)).T @ m)[0]),
                         "not yet"),
    "atan instead of atan2": (lambda m, p, t: np.arctan((-(Ry(t) @ Rx(p) @ m)[1]) / (Ry(t) @ Rx(p) @ m)[0]),
                              "not yet"),
    "in [0, 2 pi)": (lambda m, p, t: _reference_compass(m, p, t) % (2 * np.pi), "full turn"),
    "in degrees": (lambda m, p, t: np.degrees(_reference_compass(m, p, t)), "not yet"),
}


@pytest.mark.parametrize("seed", range(40))
def test_the_compass_exercise_passes_the_reference_and_fails_the_usual_mistakes(seed, capsys):
    from imu_lab.lessons.selfcheck import function_verdict

    tests = lesson06.fresh_compass_tests(rng=np.random.default_rng(seed))
    assert len(tests) == 8
    tilts = [np.degrees(hd.tilt_angle(p, t)) for _, p, t in tests]
    assert max(tilts) <= 60.0 + 1e-9
    assert any(abs(abs(np.degrees(hd.heading_from_body(m, p, t))) - 180.0) <= 2.0 for m, p, t in tests)
    assert function_verdict("my_heading", _reference_compass, hd.heading_from_body, tests, 1e-6, unit="rad",
                            angle=True) == "correct"
    for name, (wrong, says) in _WRONG_COMPASSES.items():
        capsys.readouterr()
        verdict = function_verdict("my_heading", wrong, hd.heading_from_body, tests, 1e-6, unit="rad", angle=True)
        assert verdict == "not yet", name
        if says == "full turn":
            assert "full turn" in capsys.readouterr().out, name


def test_fresh_compass_tests_are_fresh_and_cover_both_hemispheres():
    a, b = lesson06.fresh_compass_tests(), lesson06.fresh_compass_tests()
    assert not np.allclose(a[0][0], b[0][0])
    many = [x for s in range(20) for x in lesson06.fresh_compass_tests(rng=np.random.default_rng(s))]
    dips = [np.degrees(np.arctan2(-m[2], np.hypot(m[0], m[1]))) for m, *_ in
            ((hd.tilt_correct(m, p, t), p, t) for m, p, t in many)]
    assert min(dips) < -30 and max(dips) > 30


def test_rolling_facing_north_is_pitching_by_minus_the_angle_facing_west():
    r = lesson06.roll_is_pitch(15.0, 68.0)
    assert np.degrees(r["west_minus"]) < 1e-9 and np.degrees(r["east_plus"]) < 1e-9
    assert np.degrees(r["west_plus"]) > 10.0  # the sign dropped is wrong
    z_roll = euler_to_matrix(D(15), 0.0, 0.0)[:, 2]
    np.testing.assert_allclose(euler_to_matrix(0.0, D(-15), D(90))[:, 2], z_roll, atol=1e-12)
    assert not np.allclose(euler_to_matrix(0.0, D(15), D(90))[:, 2], z_roll, atol=1e-3)


def test_the_true_yaw_subtracts_an_east_declination():
    # magnetic north D east of true north: a body facing magnetic north has a true yaw of -D (yaw grows to the west)
    from imu_lab.earth_field import true_heading

    D_deg = 5.0
    psi_m = 0.0
    assert np.degrees(imu_lab.wrap_angle(psi_m - np.radians(D_deg))) == pytest.approx(-5.0)
    assert np.degrees(true_heading(-psi_m, D_deg)) == pytest.approx(5.0)  # the compass bearing, clockwise


@pytest.mark.parametrize("seed", range(40))
def test_the_circular_mean_exercise_passes_the_reference_and_fails_the_arithmetic_mean(seed):
    from imu_lab.lessons.selfcheck import function_verdict

    sets = lesson06.fresh_heading_sets(rng=np.random.default_rng(seed))
    ref = lambda psi: imu_lab.wrap_angle(np.arctan2(np.mean(np.sin(psi)), np.mean(np.cos(psi))))  # noqa: E731
    assert function_verdict("m", ref, hd.circular_mean, sets, 1e-9, unit="rad", angle=True) == "correct"
    assert function_verdict("m", np.mean, hd.circular_mean, sets, 1e-9, unit="rad", angle=True) == "not yet"


def test_true_north_prints_the_field_and_the_yaw_from_true_north_in_one_call(rec, capsys):
    from imu_lab import earth_field, lessons

    r, part = lessons.choose(rec, verbose=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cal, _ = lesson06.calibration(r, part)
        capsys.readouterr()
        here = lesson06.true_north(r, part, cal, 52.512, 13.327)
    out = capsys.readouterr().out
    assert here.declination_deg == pytest.approx(earth_field.expected_field(52.512, 13.327).declination_deg)
    assert "psi_m - D" in out and "as compass bearings" in out and "((" not in out
