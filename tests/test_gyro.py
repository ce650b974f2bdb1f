
import matplotlib

from imu_lab import drift
from imu_lab.lessons import lesson02

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from imu_lab import IMULabError, UnitWarning, gyro
from imu_lab.recordings.simulate import GyroSpec, simulate_course
from imu_lab.rotations import euler_to_quat, quat_angle, quat_conj, quat_from_rotvec, quat_multiply, quat_to_euler

D = np.radians


@pytest.fixture(scope="module")
def course():
    return simulate_course(seed=1)


def uneven_times(n, seed=0):
    rng = np.random.default_rng(seed)
    return np.concatenate([[0.3], 0.3 + np.cumsum(rng.uniform(0.002, 0.008, n - 1))])


# --- single-axis integration ------------------------------------------------------------
@pytest.mark.parametrize("method", ["rectangle", "trapezoid"])
def test_constant_rate_integrates_to_a_straight_line(method):
    t = uneven_times(5000)
    angle = gyro.integrate(np.full(t.size, 0.7), t, angle0=0.2, method=method)
    np.testing.assert_allclose(angle, 0.2 + 0.7 * (t - t[0]), rtol=0, atol=1e-12)


def test_trapezoid_is_exact_for_a_linear_rate_and_rectangle_lags_by_half_a_step():
    t = uneven_times(4000, seed=1)
    a, c = 0.4, -0.3  # rate = a + c t
    exact = a * (t - t[0]) + c * (t**2 - t[0] ** 2) / 2
    np.testing.assert_allclose(gyro.integrate(a + c * t, t), exact, rtol=0, atol=1e-12)
    # evenly spaced: the rectangle rule is off by exactly -c dt (t - t0) / 2
    dt = 0.01
    tu = np.arange(1000) * dt
    rect = gyro.integrate(a + c * tu, tu, method="rectangle")
    np.testing.assert_allclose(rect - (a * tu + c * tu**2 / 2), -c * dt * tu / 2, rtol=0, atol=1e-12)


def test_integrate_takes_columns_and_a_start_per_column():
    t = np.arange(101) * 0.01
    rates = np.column_stack([np.ones(101), -2 * np.ones(101), np.zeros(101)])
    angle = gyro.integrate(rates, t, angle0=[1.0, 0.0, -1.0])
    np.testing.assert_allclose(angle[-1], [2.0, -2.0, -1.0], atol=1e-12)


# --- quaternion integration --------------------------------------------------------------
@pytest.mark.parametrize("method", ["rectangle", "trapezoid"])
def test_constant_body_rate_gives_the_closed_form_rotation(method):
    fs, n = 100.0, 20001
    t = np.arange(n) / fs
    omega = np.array([0.3, -0.5, 0.8])
    q0 = euler_to_quat(D(20), D(-35), D(110))
    q = gyro.integrate_quat(np.tile(omega, (n, 1)), t, q0, method=method)
    # q(t) = q0 * exp(omega t / 2), the body rate applied on the right
    closed = quat_multiply(q0, quat_from_rotvec(np.outer(t, omega)))
    np.testing.assert_allclose(q, closed, rtol=0, atol=1e-11)
    assert np.abs(np.linalg.norm(q, axis=1) - 1).max() < 1e-12


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 4097])
@pytest.mark.parametrize("method", ["rectangle", "trapezoid"])
def test_pairwise_product_equals_the_step_by_step_product(n, method):
    rng = np.random.default_rng(n)
    w = rng.standard_normal((n, 3)) * 2.0
    t = uneven_times(n, seed=n)
    q0 = euler_to_quat(0.1, 0.2, 0.3)
    q = gyro.integrate_quat(w, t, q0, method=method)
    ref = [q0]
    for k in range(n - 1):
        wk = (w[k] + w[k + 1]) / 2 if method == "trapezoid" else w[k]
        ref.append(quat_multiply(ref[-1], quat_from_rotvec(wk * (t[k + 1] - t[k]))))
    np.testing.assert_allclose(q, np.array(ref), rtol=0, atol=1e-12)


def test_large_steps_use_the_exact_half_angle():
    # 3 rad per step is far outside the series' range: the exact branch must take over
    w = np.tile([300.0, 0.0, 0.0], (3, 1))
    with pytest.warns(UnitWarning, match="deg/s"):  # 300 rad/s is rare enough to be questioned
        q = gyro.integrate_quat(w, np.array([0.0, 0.01, 0.02]), method="rectangle")
    np.testing.assert_allclose(q[1], [np.cos(1.5), np.sin(1.5), 0, 0], atol=1e-14)
    np.testing.assert_allclose(q[2], [np.cos(3.0), np.sin(3.0), 0, 0], atol=1e-14)


def test_integrating_the_true_body_rates_follows_the_simulated_reference(course):
    w, t, ref = course.extras["true_gyr"], course.t, course.ref_quat
    err_trap = np.degrees(quat_angle(gyro.integrate_quat(w, t, ref[0]), ref)).max()
    err_rect = np.degrees(quat_angle(gyro.integrate_quat(w, t, ref[0], method="rectangle"), ref)).max()
    assert err_trap < 0.05  # deg, over 153 s of turns up to 120 deg/s
    assert err_trap < err_rect < 1.0
    # multiplying the increments on the wrong side (as if the rates were in the world frame) is far off
    k0 = int(course.segments["figure8"][0] * course.fs)
    left = [ref[k0]]
    for k in range(k0, k0 + 1000):
        left.append(quat_multiply(quat_from_rotvec((w[k] + w[k + 1]) / 2 / course.fs), left[-1]))
    assert np.degrees(quat_angle(np.array(left), ref[k0 : k0 + 1001])).max() > 5.0


# --- body rates and Euler rates ------------------------------------------------------------
def test_euler_rates_equal_body_rates_at_level():
    w = np.random.default_rng(0).standard_normal((50, 3))
    np.testing.assert_allclose(gyro.euler_rates(0.0, 0.0, w), w, atol=1e-15)


def test_euler_rates_at_tilt_follow_the_formula():
    phi, theta = D(30), D(40)
    p, q, r = 0.1, -0.2, 0.3
    got = gyro.euler_rates(phi, theta, [p, q, r])
    sf, cf, tt, ct = np.sin(phi), np.cos(phi), np.tan(theta), np.cos(theta)
    np.testing.assert_allclose(
        got, [p + (q * sf + r * cf) * tt, q * cf - r * sf, (q * sf + r * cf) / ct], atol=1e-15
    )
    # a pure body yaw rate r at 40 deg pitch and 30 deg roll: yaw turns faster than r
    assert gyro.euler_rates(phi, theta, [0, 0, r])[2] == pytest.approx(r * cf / ct)


def test_euler_rates_match_differentiated_euler_angles():
    # an attitude history with known angle rates; body rates from omega = 2 conj(q) dq/dt
    t = np.linspace(0, 4, 40001)
    phi, theta, psi = 0.6 * np.sin(1.3 * t), 0.5 * np.cos(0.7 * t), 2.0 * t - 0.3 * t**2
    rates = np.column_stack([0.78 * np.cos(1.3 * t), -0.35 * np.sin(0.7 * t), 2.0 - 0.6 * t])
    q = euler_to_quat(phi, theta, psi)
    omega = 2 * quat_multiply(quat_conj(q), np.gradient(q, t, axis=0, edge_order=2))[:, 1:]
    np.testing.assert_allclose(gyro.euler_rates(phi, theta, omega)[5:-5], rates[5:-5], atol=1e-6)
    np.testing.assert_allclose(gyro.body_rates(phi, theta, rates)[5:-5], omega[5:-5], atol=1e-6)


def test_body_rates_invert_euler_rates():
    rng = np.random.default_rng(3)
    phi, theta = rng.uniform(-3, 3, 200), rng.uniform(-1.5, 1.5, 200)
    w = rng.standard_normal((200, 3))
    np.testing.assert_allclose(gyro.body_rates(phi, theta, gyro.euler_rates(phi, theta, w)), w, atol=1e-10)


def test_gimbal_lock_is_refused():
    with pytest.raises(IMULabError, match="gimbal lock"):
        gyro.euler_rates(0.0, np.pi / 2, [0.0, 0.0, 1.0])


def test_a_tilted_turn_is_short_when_only_r_is_integrated(course):
    # third turn of the course: 360 deg about the vertical at 30 deg pitch (94.5 s to 103.5 s)
    sel = (course.t >= 94.5) & (course.t <= 103.5)
    turn = np.degrees(gyro.integrate(course.extras["true_gyr"][sel, 2], course.t[sel])[-1])
    assert turn == pytest.approx(360 * np.cos(D(30)), abs=0.05)


# --- drift ---------------------------------------------------------------------------------
def test_bias_drift_is_linear_and_noise_drift_grows_as_sqrt_t():
    d = lesson02.drift_demo(D(0.1), 0.0, duration=30, fs=50, n_runs=3)
    np.testing.assert_allclose(d["runs"], np.tile(D(0.1) * d["t"], (3, 1)), atol=1e-12)
    N = D(0.02)
    d = lesson02.drift_demo(0.0, N, duration=60, fs=100, n_runs=800, seed=4)
    late = d["t"] > 1.0
    rel = d["rms"][late] / (N * np.sqrt(d["t"][late]))
    assert np.abs(rel - 1).max() < 0.12  # 800 runs: the rms is good to about 2.5 %
    assert np.abs(d["rms"][-1] / d["walk"][-1] - 1) < 0.08


def test_drift_formulas():
    assert drift.total_drift(100.0, 0.001, 0.01) == pytest.approx(np.hypot(0.1, 0.1))
    assert drift.crossover_time(0.001, 0.01) == pytest.approx(100.0)
    assert drift.crossover_time(0.0, 0.01) == np.inf
    with pytest.raises(IMULabError):
        drift.random_walk_drift(-1.0, 0.01)


# --- stationary segments and the bias ------------------------------------------------------
def test_detection_finds_the_simulated_rest_segments(course):
    found = drift.detect_stationary(course.gyr, course.acc, course.t)
    # the same thresholds on the noise-free, bias-free truth
    truth = drift.stationary_segments(
        drift.stationary_mask(course.extras["true_gyr"], course.extras["true_acc"], course.t), course.t)
    assert len(found.segments) == len(truth) == 2
    tol = 3 / course.fs  # three samples
    np.testing.assert_allclose(np.array(found.segments), np.array(truth), atol=tol)
    # and they are the course's named rest segments, give or take the slow ends of the next moves
    named = np.array([course.segments["rest"], course.segments["rest_end"]])
    np.testing.assert_allclose(np.array(found.segments), named, atol=0.5)


def test_a_large_bias_needs_the_first_pass():
    rec = simulate_course(seed=2, gyro=GyroSpec(bias=(0.0, 0.0, D(4.0))))
    one_pass = drift.stationary_segments(drift.stationary_mask(rec.gyr, rec.acc, rec.t), rec.t)
    assert one_pass == []  # 4 deg/s reads as motion against a 2 deg/s threshold
    found = drift.detect_stationary(rec.gyr, rec.acc, rec.t)
    assert len(found.segments) == 2
    assert abs(found.first_bias[2] - D(4.0)) < D(0.05)


def test_nothing_still_is_reported_clearly():
    t = np.arange(1000) / 100
    w = np.tile([0.0, 0.0, 1.0], (1000, 1))  # turning at 57 deg/s throughout
    with pytest.raises(IMULabError, match="no still stretch"):
        drift.detect_stationary(w, np.tile([0, 0, 9.81], (1000, 1)), t)


@pytest.mark.parametrize("bias_instability", [0.0, None])
def test_bias_estimate_is_within_the_noise_tolerance_of_the_true_bias(bias_instability):
    spec0 = GyroSpec()
    b0 = D(np.array([0.7, -1.9, 3.1]))
    sig = spec0.bias_instability if bias_instability is None else bias_instability
    rec = simulate_course(seed=5, gyro=GyroSpec(bias=tuple(b0), bias_instability=sig), ideal=True)
    found = drift.detect_stationary(rec.gyr, rec.acc, rec.t)
    est = drift.estimate_bias(rec.gyr, found.mask)
    # white noise: the standard error is N / sqrt(T)
    T = est.n / rec.fs
    np.testing.assert_allclose(est.stderr, spec0.noise_density / np.sqrt(T), rtol=0.1)
    tol = 4 * np.sqrt(est.stderr**2 + sig**2)  # plus the wander of the bias, if any
    assert np.all(np.abs(est.bias - b0) < tol), (np.degrees(est.bias - b0), np.degrees(tol))
    # removing it leaves a mean of zero at rest
    assert np.all(np.abs(drift.remove_bias(rec.gyr, est.bias)[found.mask].mean(axis=0)) < 1e-12)
    # On the realistic board the still mean is b0 plus the board's g-sensitivity to gravity and its temperature
    # drift, averaged over the still samples: x_in - omega = (M - I) omega + G f + k (T - T_ref), omega = 0 there.
    from imu_lab.recordings import sensor_errors as se
    from imu_lab.recordings.simulate import board_of

    real = simulate_course(seed=5, gyro=GyroSpec(bias=tuple(b0), bias_instability=sig))
    found = drift.detect_stationary(real.gyr, real.acc, real.t)
    est = drift.estimate_bias(real.gyr, found.mask)
    b = board_of(5)
    dT = se.board_temperature(real.t, b.warmup)[:, None] - b.warmup.reference
    extra = (real.extras["true_acc"] @ b.G_gyr.T + dT * b.k_gyr + real.extras["true_gyr"] @ (b.M_gyr - np.eye(3)).T)
    assert np.all(np.abs(est.bias - b0 - extra[found.mask].mean(axis=0)) < tol)
    # and that part is not one number: over the still samples it moves by more than twice the tolerance
    assert np.ptp(extra[found.mask], axis=0).max() > 2 * tol.max()


def test_fit_bias_recovers_the_offset_that_makes_the_angle_follow():
    t = np.arange(3201) / 100.0
    true_rate = 0.8 * np.sin(0.5 * t)
    ref = gyro.integrate(true_rate, t) + 0.3
    b = D(2.1)
    assert lesson02.fit_bias(t, true_rate + b, ref) == pytest.approx(b, abs=1e-12)
    noisy = true_rate + b + np.random.default_rng(1).standard_normal(t.size) * D(0.015) * 10
    assert abs(lesson02.fit_bias(t, noisy, ref) - b) < D(0.015)
    tuned = lesson02.bias_tuning(t, noisy, ref, lesson02.fit_bias(t, noisy, ref))
    untuned = lesson02.bias_tuning(t, noisy, ref, 0.0)
    assert tuned["rms_error"] < 0.02 * untuned["rms_error"]


# --- input checks and figures ----------------------------------------------------------------
def test_bad_inputs_say_what_to_fix():
    t = np.arange(10) * 0.1
    with pytest.raises(IMULabError, match="transposed"):
        gyro.integrate_quat(np.zeros((3, 10)), t)
    with pytest.raises(IMULabError, match="strictly increasing"):
        gyro.integrate(np.zeros(10), t[::-1])
    with pytest.raises(IMULabError, match="method"):
        gyro.integrate(np.zeros(10), t, method="simpson")
    with pytest.raises(IMULabError, match="NaN"):
        gyro.integrate_quat(np.full((10, 3), np.nan), t)
    with pytest.raises(IMULabError, match="bias"):
        gyro.rates(np.zeros((10, 3)), bias=[1.0, 2.0])


def test_figures_and_sliders_build(course):
    rest = course.segment("rest")
    q = gyro.integrate_quat(rest.gyr, rest.t, rest.ref_quat[0])
    yaw = quat_to_euler(course.ref_quat)[2]
    for fig in (
        lesson02.show_integration(rest.t, rest.ref_quat, {"raw": q}, title=rest.label),
        lesson02.show_drift(0.05, 0.015, duration=10),
        lesson02.show_bias_tuning(course.t, course.gyr[:, 2], yaw, 2.0),
    ):
        assert isinstance(fig, plt.Figure)
        plt.close(fig)
    w = lesson02.drift_explorer()
    assert [c.description for c in w.children[:2]] == ["bias b (deg/s)", "noise density N (deg/s/sqrt(Hz))"]
    assert all(not c.continuous_update for c in w.children[:2])
    w = lesson02.bias_tuning_explorer(course.t, course.gyr[:, 2], yaw)
    assert w.children[0].description == "your bias (deg/s)" and w.children[0].max == 5.0
    plt.close("all")


# --- lesson 02 fixes: unit and order checks, the bias wander, figures -------------------------------------------------
def test_euler_rates_and_body_rates_warn_when_angles_look_like_degrees():
    import warnings

    w = D([0.0, 0.0, 10.0])
    with pytest.warns(UnitWarning, match=r"phi looks like degrees, not rad: \|phi\| reaches 15.*np\.radians\(phi\)"):
        gyro.euler_rates(15.0, 0.0, w)
    with pytest.warns(UnitWarning, match=r"theta looks like degrees"):
        gyro.body_rates(0.0, 30.0, w)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gyro.euler_rates(D(15.0), 0.0, w)
        gyro.euler_rates(np.linspace(-2 * np.pi, 2 * np.pi, 5), 0.0, np.tile(w, (5, 1)))  # up to a full turn is fine


def test_body_rates_of_a_turn_about_the_vertical_while_rolled():
    # psi_dot only, rolled by phi: q = psi_dot sin(phi) cos(theta), r = psi_dot cos(phi) cos(theta)
    pqr = gyro.body_rates(D(15.0), D(10.0), D([0.0, 0.0, 10.0]))
    np.testing.assert_allclose(pqr, D([-10 * np.sin(D(10.0)), 10 * np.sin(D(15.0)) * np.cos(D(10.0)),
                                       10 * np.cos(D(15.0)) * np.cos(D(10.0))]), atol=1e-12)


def test_detect_stationary_names_the_argument_order(course):
    with pytest.raises(IMULabError, match=r"gyr and acc look swapped.*detect_stationary\(rec\.gyr, rec\.acc, rec\.t\)"):
        drift.detect_stationary(course.acc, course.gyr, course.t)
    with pytest.raises(IMULabError, match=r"t must be 1-D.*t \(\d+, 3\)\. Pass them in the order detect_stationary"):
        drift.detect_stationary(course.gyr, course.t, course.acc)
    assert drift.detect_stationary(course.gyr, course.acc, course.t).segments  # the right order still works


def test_wander_drift_against_the_double_integral_of_the_covariance():
    s, tc, rest = D(0.005), 100.0, 10.0
    dt = 0.05
    u = np.arange(0.0, 153.0, dt) + dt / 2
    C = s**2 * np.exp(-np.abs(u[:, None] - u[None, :]) / tc)
    w = np.ones(u.size) - (153.0 / rest) * (u < rest)  # integral over [0, T] less T times the mean over the rest
    assert drift.wander_drift(153.0, s, tc, rest) == pytest.approx(np.sqrt(w @ C @ w) * dt, rel=1e-3)
    w0 = np.ones(u.size)
    assert drift.wander_drift(153.0, s, tc) == pytest.approx(np.sqrt(w0 @ C @ w0) * dt, rel=1e-3)
    # limits: a constant bias for t << Tc, a random walk std sqrt(2 Tc t) for t >> Tc
    assert drift.wander_drift(0.01, s, tc) == pytest.approx(s * 0.01, rel=1e-4)
    assert drift.wander_drift(1e6, s, tc) == pytest.approx(s * np.sqrt(2 * tc * 1e6), rel=1e-3)
    assert drift.wander_drift(rest, s, tc, rest) < 0.05 * drift.wander_drift(rest, s, tc)  # the rest mean removes most


def test_wander_drift_against_monte_carlo_of_the_simulators_process():
    from imu_lab.recordings.simulate import gauss_markov

    s, tc, fs = D(0.005), 100.0, 10.0
    rng = np.random.default_rng(7)
    b = np.stack([gauss_markov(int(153 * fs), s, tc, fs, rng) for _ in range(100)])  # (runs, n, 3)
    e = np.sum(b - b[:, : int(10 * fs)].mean(axis=1, keepdims=True), axis=1) / fs
    assert np.sqrt(np.mean(e**2)) == pytest.approx(drift.wander_drift(153.0, s, tc, 10.0), rel=0.12)


def test_drift_figure_without_bias_and_noise_draws_without_warnings():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fig = lesson02.show_drift(0.0, 0.0)
        fig.canvas.draw()
    assert "simulated" in fig.axes[0].get_title()
    plt.close(fig)


def test_drift_slider_can_set_a_tactical_grade_bias():
    w = lesson02.drift_explorer()
    bias = w.children[0]
    assert bias.step == pytest.approx(0.0001) and bias.readout_format == ".4f"
    bias.value = 0.0003
    assert bias.value == pytest.approx(0.0003)


def test_bias_tuning_error_panel_keeps_a_symmetric_range_of_at_least_one_degree():
    t = np.arange(0.0, 30.0, 0.01)
    rate = np.full(t.size, D(2.0))
    fig = lesson02.show_bias_tuning(t, rate, D(2.0) * t, bias_dps=0.0)  # the right bias: no error at all
    lo, hi = fig.axes[1].get_ylim()
    assert lo == pytest.approx(-hi) and hi >= 1.0
    plt.close(fig)
    fig = lesson02.show_bias_tuning(t, rate, D(2.0) * t, bias_dps=-1.0)  # 30 deg off at the end
    assert fig.axes[1].get_ylim()[1] >= 30.0
    plt.close(fig)


def test_show_integration_labels_both_panels(course):
    q = gyro.integrate_quat(course.gyr, course.t, course.ref_quat[0])
    fig = lesson02.show_integration(course.t, course.ref_quat, {"raw": q})
    assert all(ax.get_legend() is not None for ax in fig.axes)
    plt.close(fig)


def test_quiet_span_cuts_the_start_of_a_motion_at_a_rest_end_and_nothing_from_white_noise():
    rng = np.random.default_rng(3)
    fs = 200.0
    t = np.arange(int(20 * fs)) / fs
    w = D(0.2) * rng.standard_normal((t.size, 3))
    assert drift.quiet_span(w, t) == (0, t.size)
    moving = w.copy()
    moving[t > 19.7, 1] += D(3.0) * (t[t > 19.7] - 19.7) / 0.3  # a motion starting 0.3 s before the end
    i0, i1 = drift.quiet_span(moving, t)
    # cut 0.1 s before the ramp first reaches 6 sigma (1.2 deg/s, at 19.82 s); the ramp's first 0.1 s is noise-sized
    assert i0 == 0 and 19.6 < t[i1 - 1] < 19.75
    moving[t < 0.2, 0] += D(5.0)  # and the last of a motion at the start
    i0, _ = drift.quiet_span(moving, t)
    assert 0.2 < t[i0] < 0.4


def test_lesson02_on_a_recording_without_a_gyroscope_says_so_and_runs_on_the_simulated_session(capsys):
    from dataclasses import replace

    from imu_lab import course_recording, lessons
    from imu_lab.lessons import lesson00

    rec, part = lessons.choose(replace(course_recording(), gyr=None, name="no gyro"), verbose=False)
    assert not lesson00.has_gyro(rec, "the gyroscope panel")
    assert "No gyroscope in this recording" in capsys.readouterr().out
    rec2, part2 = lesson02.with_gyro(rec, part)
    assert "no gyroscope" in capsys.readouterr().out and rec2.gyr is not None and part2.scripted
    key = lesson02.key(rec)
    assert all(a.missing and "gyroscope" in a.missing for a in key.values())
    rec3, part3 = lesson02.choose(replace(course_recording(), gyr=None, name="no gyro"))  # the lesson's one line
    assert "no gyroscope" in capsys.readouterr().out and rec3.gyr is not None and part3.scripted


# --------------------------------------------------------------------------------------
# Lesson 02's exercise: the references pass and the usual slips fail, on many fresh draws
# --------------------------------------------------------------------------------------
def _rectangle_uniform_dt(t, w):  # a slip: one mean step for all
    return np.concatenate([[0.0], np.cumsum(w[:-1]) * np.mean(np.diff(t))])


def _rectangle_end_rate(t, w):  # a slip: the rate at the end of the step
    return np.concatenate([[0.0], np.cumsum(w[1:] * np.diff(t))])


def _trapezoid(t, w):
    return np.concatenate([[0.0], np.cumsum(0.5 * (w[:-1] + w[1:]) * np.diff(t))])


@pytest.mark.parametrize("seed", range(30))
def test_the_integration_exercise_accepts_the_rules_and_refuses_the_slips(seed):
    from imu_lab.lessons.selfcheck import function_verdict

    rng = np.random.default_rng(seed)
    fresh = lesson02.fresh_rates(rng=rng)
    assert all(np.all(np.diff(t) > 0) and t.shape == w.shape for t, w in fresh)
    assert any(np.ptp(np.diff(t)) > 1e-3 for t, _ in fresh), "the time steps are uneven"
    ok = lambda f, ref: function_verdict("x", f, ref, fresh, tol=1e-9) == "correct"  # noqa: E731
    assert ok(_trapezoid, lesson02.trapezoid_reference)
    assert ok(lambda t, w: gyro.integrate(w, t, method="rectangle"), lesson02.rectangle_reference)
    for slip in (_rectangle_uniform_dt, _rectangle_end_rate, _trapezoid):
        assert not ok(slip, lesson02.rectangle_reference)
    assert not ok(lesson02.rectangle_reference, lesson02.trapezoid_reference)


@pytest.mark.parametrize("seed", range(30))
def test_the_bias_exercise_accepts_the_still_mean_and_refuses_the_mean_of_everything(seed):
    from imu_lab.lessons.selfcheck import function_verdict

    fresh = lesson02.fresh_still(rng=np.random.default_rng(seed))
    ok = lambda f: function_verdict("x", f, lesson02.bias_reference, fresh, tol=1e-9) == "correct"  # noqa: E731
    assert ok(lambda gyr, still: gyr[still].mean(axis=0))
    assert not ok(lambda gyr, still: gyr.mean(axis=0))
    assert not ok(lambda gyr, still: np.median(gyr[still], axis=0))
    for gyr, still in fresh:  # the estimate is near the bias the data was made with: within 0.1 deg/s
        assert np.all(np.abs(gyr[still].mean(axis=0)) <= np.radians(5.1))


def test_the_exercise_inputs_are_fresh_each_call():
    a, b = lesson02.fresh_rates(), lesson02.fresh_rates()
    assert not np.array_equal(a[0][1][:5], b[0][1][:5])
    c = lesson02.fresh_rates(rng=np.random.default_rng(3))
    d = lesson02.fresh_rates(rng=np.random.default_rng(3))
    assert all(np.array_equal(x[1], y[1]) for x, y in zip(c, d, strict=True))
