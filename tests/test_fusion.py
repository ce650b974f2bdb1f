
import math
from pathlib import Path

import control as ct
import numpy as np
import pytest
from scipy import signal
from scipy.integrate import cumulative_trapezoid

import imu_lab
from imu_lab import IMULabError, evaluate
from imu_lab import fusion as fu
from imu_lab import heading as hd
from imu_lab.conventions import G, wrap_angle
from imu_lab.lessons import lesson07, selfcheck
from imu_lab.recordings.simulate import BERLIN
from imu_lab.rotations import euler_to_matrix

FS = 200.0
D = np.radians


@pytest.fixture(scope="module")
def lesson(rec, cal):
    return evaluate.on_recording(rec, cal, tau=fu.TAU, tau_heading=fu.TAU_HEADING, bias="rest")


# --- the pair sums to one ----------------------------------------------------------------------
@pytest.mark.parametrize("tau", [0.05, 1.0, 5.0, 40.0])
def test_lowpass_plus_highpass_is_one_at_every_frequency(tau):
    lp, hp = fu.pair(tau)
    w = np.geomspace(1e-4, 1e4, 500) / tau
    total = ct.frequency_response(lp + hp, w)
    np.testing.assert_allclose(np.asarray(total.magnitude).ravel(), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.asarray(total.phase).ravel(), 0.0, atol=1e-12)
    assert ct.minreal(lp + hp, verbose=False).num[0][0] == pytest.approx([1.0])
    for method in ("tustin", "zoh"):  # discretising is linear in the system: still exactly one
        lpd, hpd = fu.pair(tau, FS, method)
        wd = np.geomspace(1e-3, 0.99 * math.pi * FS, 300)
        s = ct.frequency_response(lpd + hpd, wd)
        np.testing.assert_allclose(np.asarray(s.magnitude).ravel(), 1.0, atol=1e-9)
        # and the pieces really are a low-pass and a high-pass: 1 and 0 at DC
        assert ct.dcgain(lpd) == pytest.approx(1.0) and abs(ct.dcgain(hpd)) < 1e-12


def test_a_step_through_both_filters_sums_to_the_step():
    c = fu.coefficients(2.0, FS)
    step = np.ones(2000)
    lp = signal.lfilter(*c["lp"], step)
    hp = signal.lfilter(*c["hp"], step)
    np.testing.assert_allclose(lp + hp, step, atol=1e-12)
    assert lp[0] < 0.01 and lp[-1] > 0.99 and hp[0] > 0.99 and hp[-1] < 0.01  # each alone is far from it
    # the same through python-control's own simulation
    lpd, hpd = fu.pair(2.0, FS)
    t = np.arange(step.size) / FS
    y = ct.forced_response(lpd, t, step).outputs + ct.forced_response(hpd, t, step).outputs
    np.testing.assert_allclose(y, step, atol=1e-12)


@pytest.mark.parametrize("tau", [0.2, 3.0])
def test_crossover_is_at_one_over_tau(tau):
    wc = fu.crossover(tau)
    assert wc == pytest.approx(1.0 / tau)
    r = lesson07.pair_response(tau, [wc])
    assert r["lp"][0] == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert r["hp"][0] == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert r["lp_phase"][0] == pytest.approx(-45.0) and r["hp_phase"][0] == pytest.approx(45.0)
    # below the crossover the low-pass dominates, above it the high-pass
    r = lesson07.pair_response(tau, [0.3 * wc, 3 * wc])
    assert r["lp"][0] > r["hp"][0] and r["hp"][1] > r["lp"][1]
    # the same filter, given by its crossover frequency in Hz
    f_c = fu.crossover_hz(tau)
    assert f_c == pytest.approx(1 / (2 * math.pi * tau))
    assert fu.time_constant(crossover_hz=f_c) == pytest.approx(tau)


def test_lfilter_matches_forced_response_on_a_short_signal():
    rng = np.random.default_rng(4)
    n, tau = 400, 0.7
    t = np.arange(n) / FS
    angle = 0.2 * np.sin(3 * t) + 0.01 * rng.standard_normal(n)
    rate = 0.6 * np.cos(3 * t) + 0.02 * rng.standard_normal(n)
    x = fu.linear(angle, rate, FS, tau, initial="zero")
    lpd, hpd = fu.pair(tau, FS)
    turned = np.concatenate([[0.0], np.cumsum((rate[1:] + rate[:-1]) / 2) / FS])
    ref = ct.forced_response(lpd, t, angle).outputs + ct.forced_response(hpd, t, turned).outputs
    np.testing.assert_allclose(x, ref, atol=1e-12)
    # with Tustin the high-pass of the trapezoid integral is tau times the low-pass of the rate
    rate0 = rate - rate[0]
    x0 = fu.linear(angle, rate0, FS, tau, initial="zero")
    np.testing.assert_allclose(x0, ct.forced_response(lpd, t, angle + tau * rate0).outputs, atol=1e-12)
    # columns are filtered independently and give the same as one at a time
    both = fu.linear(np.column_stack([angle, -angle]), np.column_stack([rate, -rate]), FS, tau, initial="zero")
    np.testing.assert_allclose(both[:, 0], x, atol=1e-15)
    np.testing.assert_allclose(both[:, 1], -x, atol=1e-15)


def test_linear_filter_passes_a_consistent_angle_unchanged():
    # angle and rate that agree: LP + HP = 1 returns the angle itself, whatever tau
    t = np.arange(4000) / FS
    angle = 0.4 * np.sin(0.7 * t) + 0.1 * np.sin(5 * t)
    rate = 0.28 * np.cos(0.7 * t) + 0.5 * np.cos(5 * t)
    for tau in (0.1, 2.0, 30.0):
        x = fu.linear(angle, rate, FS, tau)
        assert np.max(np.abs(x - angle)) < 2e-5


# --- errors: theory and a synthetic signal ------------------------------------------------------
def test_constant_bias_settles_at_b_tau_and_noise_as_predicted():
    n, tau, b = 20000, 2.0, D(0.5)
    rng = np.random.default_rng(0)
    sigma = D(1.0)
    noise = sigma * rng.standard_normal(n)
    x = fu.linear(noise, np.full(n, b), FS, tau)  # truth 0: the angle is noise, the rate is the bias
    steady = x[n // 2:]
    assert np.mean(steady) == pytest.approx(fu.bias_error(b, tau), rel=0.02)
    assert np.std(steady) == pytest.approx(fu.noise_left(sigma, FS, tau), rel=0.1)
    assert fu.noise_left(sigma, FS, tau) == pytest.approx(sigma * math.sqrt(1 / (2 * tau * FS)), rel=1e-3)


def _synthetic(seed=1, n=24000, bias_dps=0.8):
    """Roll and pitch swinging by up to 20 deg; accelerometer tilt with noise and an acceleration leak,
    gyro with a constant bias and white noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / FS
    phi = D(20) * np.sin(0.4 * t) * np.sin(0.05 * t)
    theta = D(15) * np.sin(0.3 * t + 1.0)
    dphi, dtheta = np.gradient(phi, t), np.gradient(theta, t)
    leak = D(8) * np.sin(2 * np.pi * t / 1.0) * (np.sin(2 * np.pi * t / 30.0) > 0.7)  # bursts of acceleration
    angle = np.column_stack([phi + leak, theta - leak]) + D(1.0) * rng.standard_normal((n, 2))
    rate = np.column_stack([dphi, dtheta]) + D(bias_dps) + D(0.2) * rng.standard_normal((n, 2))
    return t, np.column_stack([phi, theta]), angle, rate


def test_complementary_beats_accelerometer_alone_and_gyro_alone():
    t, true, angle, rate = _synthetic()
    rms = lambda x: np.sqrt(np.mean((x - true) ** 2))  # noqa: E731
    acc_only = rms(angle)
    gyro_only = rms(true[0] + cumulative_trapezoid(rate, dx=1 / FS, axis=0, initial=0.0))
    comp = rms(fu.linear(angle, rate, FS, 1.0))
    assert comp < 0.5 * acc_only and comp < 0.5 * gyro_only
    assert np.degrees(comp) < 1.5 and np.degrees(acc_only) > 2.0 and np.degrees(gyro_only) > 10.0
    # at small angles the recursive filter is the same filter
    g = np.column_stack([rate, np.zeros(len(t))])
    a = np.column_stack([-np.sin(angle[:, 1]), np.sin(angle[:, 0]) * np.cos(angle[:, 1]),
                         np.cos(angle[:, 0]) * np.cos(angle[:, 1])]) * G
    est = fu.recursive(a, g, FS, 1.0)
    assert rms(np.column_stack([est.phi, est.theta])) < 1.2 * comp


def test_learning_the_bias_removes_its_error():
    n, tau = 60000, 1.0
    t = np.arange(n) / FS
    a = np.tile([0.0, 0.0, G], (n, 1))
    b = D([0.4, -0.6, 0.0])
    still = fu.recursive(a, np.tile(b, (n, 1)), FS, tau)
    assert np.degrees(still.phi[-1]) == pytest.approx(np.degrees(b[0] * tau), rel=0.01)  # b tau
    learned = fu.recursive(a, np.tile(b, (n, 1)), FS, tau, tau_bias=10.0)
    assert abs(np.degrees(learned.phi[-1])) < 1e-3 and abs(np.degrees(learned.theta[-1])) < 1e-3
    np.testing.assert_allclose(learned.bias[-1][:2], b[:2], atol=1e-6)
    # the yaw-rate bias is invisible to gravity on a level body: it is barely touched
    assert abs(learned.bias[-1][2]) < D(0.01)
    assert t.size == learned.phi.size


# --- the recursive filter on the course recording -----------------------------------------------
def _simulator_calibration():
    """The simulated board's exact calibration, S = D^-1 (D general: no ellipsoid fit finds its rotation)."""
    from imu_lab.magnetometer import Calibration
    from imu_lab.recordings.simulate import ICM20948

    return Calibration(h=ICM20948.mag.h, S=np.linalg.inv(ICM20948.mag.D), method="the simulator's distortion")


def test_course_recording_meets_the_lesson_numbers(rec, lesson):
    table = evaluate.rms_table([lesson], rec)[lesson.name]
    roll, pitch, heading = table["all"]
    assert roll < 1.0 and pitch < 1.0, table
    # The heading carries the rotation part R of the board's soft iron D = R P (about 2 deg), which no ellipsoid
    # fit can see; at a dip of 68 deg a tilt of the field by R turns its horizontal part by up to tan(68) = 2.5
    # times as much. So the fit's heading is off by about 3 deg, the exact calibration's by under 1 deg.
    assert 2.0 < heading < 4.0, table
    exact = evaluate.on_recording(rec, _simulator_calibration(), tau=fu.TAU, tau_heading=fu.TAU_HEADING, bias="rest")
    assert evaluate.rms_table([exact], rec)[exact.name]["all"][2] < 1.0
    # and in each group of segments, accelerating included
    for g in ("quiet", "accelerating"):
        assert max(table[g][:2]) < 1.0 and table[g][2] < 4.0, (g, table[g])


def test_course_recording_complementary_beats_each_sensor_alone(rec, cal, lesson):
    estimates = [evaluate.accelerometer_only(rec, cal), evaluate.gyro_only(rec, cal, bias=None), lesson]
    t = evaluate.rms_table(estimates, rec)
    acc, gyr, comp = (t[k] for k in t)
    # while accelerating, the accelerometer's tilt is off by degrees; the filter stays under one
    assert acc["accelerating"][1] > 5.0 and comp["accelerating"][1] < 1.0
    # the raw gyro drifts by tens of degrees in heading; the filter keeps the magnetometer's few degrees
    assert gyr["all"][2] > 50.0 and comp["all"][2] < 4.0
    assert np.all(comp["all"] < acc["all"]) and np.all(comp["all"] < gyr["all"])


def test_rest_bias_is_the_opening_rest_mean(rec):
    b = fu.rest_bias(rec.gyr, rec.acc, rec.t)
    rest = rec.segment("rest")
    np.testing.assert_allclose(b, rest.gyr.mean(axis=0), atol=D(0.002))
    # data/README.md, seed 1: b0 plus the board's g-sensitivity to gravity and its bias at the opening temperature
    np.testing.assert_allclose(np.degrees(b), [-0.05, 0.35, 2.05], atol=0.02)


# --- heading wrap-around -------------------------------------------------------------------------
def _turning_body(psi0_deg=150.0, rate_dps=30.0, seconds=6.0, roll_deg=10.0):
    n = int(seconds * FS)
    t = np.arange(n) / FS
    psi = D(psi0_deg) + D(rate_dps) * t
    phi = np.full(n, D(roll_deg))
    R = euler_to_matrix(phi, np.zeros(n), psi)
    acc = np.einsum("nji,j->ni", R, [0, 0, G])
    mag = np.einsum("nji,j->ni", R, hd.field_world(D(BERLIN.dip_deg), BERLIN.total_uT))
    # body rates of a turn about the vertical at constant roll: R^T [0, 0, psi_dot]
    gyr = np.einsum("nji,j->ni", R, [0, 0, D(rate_dps)])
    return t, acc, gyr, mag, wrap_angle(psi)


def test_heading_across_180_deg_does_not_jump():
    t, acc, gyr, mag, psi_true = _turning_body()
    est = fu.recursive(acc, gyr, FS, 1.0, mag=mag, tau_heading=1.0, init_s=1 / FS)  # start from the first sample
    assert np.any(np.abs(np.diff(psi_true)) > np.pi)  # the truth does cross the cut
    err = np.degrees(wrap_angle(est.psi - psi_true))
    assert np.max(np.abs(err)) < 0.05
    step = np.degrees(wrap_angle(np.diff(est.psi)))
    assert np.max(np.abs(step)) < 0.2  # 30 deg/s at 200 Hz: 0.15 deg per sample, never 360
    assert np.all(est.psi <= np.pi) and np.all(est.psi > -np.pi)
    # the linear filter with wrap=True: also no jump
    lin = fu.linear(psi_true, gyr[:, 2], FS, 1.0, wrap=True)
    assert np.max(np.abs(np.degrees(wrap_angle(lin - psi_true)))) < 0.5


def test_heading_errors_are_compared_after_wrapping(rec, lesson):
    e = evaluate.errors(lesson, rec)
    assert np.all(np.abs(e[:, [0, 2]]) <= np.pi)
    shifted = lesson._replace(psi=wrap_angle(lesson.psi + 2 * np.pi - 1e-9))
    np.testing.assert_allclose(evaluate.errors(shifted, rec)[:, 2], e[:, 2], atol=1e-8)


# --- bad parameters ----------------------------------------------------------------------------
@pytest.mark.parametrize("tau", [0.0, -1.0, float("nan"), float("inf"), "fast"])
def test_bad_tau_is_refused(tau):
    with pytest.raises(IMULabError, match="tau"):
        fu.lowpass(tau)
    with pytest.raises(IMULabError, match="tau"):
        fu.linear(np.zeros(10), np.zeros(10), FS, tau)
    with pytest.raises(IMULabError, match="tau"):
        fu.recursive(np.tile([0, 0, G], (10, 1)), np.zeros((10, 3)), FS, tau)


def test_bad_inputs_are_refused():
    with pytest.raises(IMULabError, match="same shape"):
        fu.linear(np.zeros(10), np.zeros(11), FS, 1.0)
    with pytest.raises(IMULabError, match="same shape"):
        fu.recursive(np.tile([0, 0, G], (10, 1)), np.zeros((12, 3)), FS, 1.0)
    with pytest.raises(IMULabError, match="shape of gyr"):
        fu.recursive(np.tile([0, 0, G], (10, 1)), np.zeros((10, 3)), FS, 1.0, mag=np.ones((9, 3)))
    with pytest.raises(IMULabError, match="not both"):
        fu.time_constant(1.0, 0.1)
    with pytest.raises(IMULabError, match="fs"):
        fu.linear(np.zeros(10), np.zeros(10), 0.0, 1.0)
    with pytest.raises(IMULabError, match="tau_bias"):
        fu.recursive(np.tile([0, 0, G], (10, 1)), np.zeros((10, 3)), FS, 1.0, tau_bias=2.0)
    with pytest.raises(IMULabError, match="method"):
        fu.pair(1.0, FS, "euler")
    with pytest.raises(IMULabError, match="NaN"):
        fu.linear(np.array([0.0, np.nan, 0.0]), np.zeros(3), FS, 1.0)


def test_gimbal_lock_is_refused():
    n = 400
    theta = np.linspace(0, D(90), n)
    acc = np.column_stack([-np.sin(theta), np.zeros(n), np.cos(theta)]) * G
    gyr = np.column_stack([np.zeros(n), np.full(n, D(90) * FS / (n - 1)) * 1.05, np.zeros(n)])
    with pytest.raises(IMULabError, match="gimbal lock"):
        fu.recursive(acc, gyr, FS, 100.0)


# --- the comparison filter --------------------------------------------------------------------
def test_vqf_convention_on_a_known_attitude():
    from vqf import offlineVQF

    R = euler_to_matrix(*D([20.0, -10.0, 30.0]))
    n = 2000
    acc = np.tile(R.T @ [0, 0, G], (n, 1))
    mag = np.tile(R.T @ hd.field_world(D(BERLIN.dip_deg), BERLIN.total_uT), (n, 1))
    out = offlineVQF(np.zeros((n, 3)), acc, mag, 1 / FS)
    phi, theta, psi = imu_lab.rotations.quat_to_euler(out["quat9D"][-1])
    assert np.degrees([phi, theta]) == pytest.approx([20.0, -10.0], abs=0.01)
    assert np.degrees(wrap_angle(psi + evaluate.VQF_TO_NWU_YAW)) == pytest.approx(30.0, abs=0.01)  # ENU -> NWU


def test_vqf_gives_sane_numbers_on_the_course(rec, cal, lesson):
    v = evaluate.vqf_estimate(rec, cal, biasClip=5.0)
    t = evaluate.rms_table([v, lesson], rec, heading="relative")
    roll, pitch, heading = t[v.name]["all"]
    assert roll < 1.0 and pitch < 1.0 and heading < 2.0, t[v.name]
    # its bias estimate finds the gyro's (data/README.md: [-0.05, 0.35, 2.05] dps at the opening rest, drifting
    # with the board's warm-up by k dT, 0.1 dps at most on any axis over the session)
    np.testing.assert_allclose(np.degrees(v.bias[-1]), [-0.05, 0.35, 2.05], atol=0.15)
    # the lesson's filter is in the same league
    assert np.all(t[lesson.name]["all"] < 2 * t[v.name]["all"] + 0.3)


# --- the exercise's check and the slider: one filter, one set of groups --------------------------
def test_the_crossover_check_runs_the_filter_at_the_students_tau(rec, capsys):
    # tau = 1.6 s: roll 0.99 deg accelerating and 0.89 deg quiet (both limits hold) although the old check's
    # window, interpolated from a 14-point grid, started at 1.67 s
    verdict, detail = lesson07.crossover_verdict(rec, 1.6)
    assert verdict == selfcheck.PASS and "0.99 deg accelerating" in detail and "0.89 deg quiet" in detail
    direct = evaluate.rms_table([evaluate.on_recording(rec, tau=1.6, bias=None)], rec)
    np.testing.assert_allclose(lesson07.crossover_roll_deg(rec, 1.6), [direct[k]["accelerating"][0] for k in direct]
                               + [direct[k]["quiet"][0] for k in direct], atol=1e-9)
    lesson07.check_crossover("tau", rec, 5.0)
    out = capsys.readouterr().out
    assert out.startswith("[tau] not yet: at tau = 5 s") and "quiet roll is 1.53 deg > 1.2 deg" in out
    assert "a shorter tau lowers them" in out
    lesson07.check_crossover("tau", rec, 0.5)
    out = capsys.readouterr().out
    assert "accelerating roll is 2.24 deg > 1 deg; a longer tau lowers it" in out and "quiet" not in out
    lesson07.check_crossover("tau", rec, ...)
    assert capsys.readouterr().out.startswith("[tau] not done yet")
    for bad, said in (("2", "text"), (-1.0, "positive"), ([1.0, 2.0], "one tau"), (1e-4, "Nyquist")):
        assert lesson07.crossover_verdict(rec, bad)[0] == imu_lab.lessons.selfcheck.FAIL
        assert said in lesson07.crossover_verdict(rec, bad)[1]
    assert np.all(np.isnan(lesson07.crossover_roll_deg(rec, ...)))
    with pytest.raises(IMULabError, match="no group 'moving'"):
        lesson07.crossover_verdict(rec, 2.0, limits_deg={"moving": 1.0})


def test_the_slider_gives_the_checks_numbers_and_works_without_a_truth(rec):
    data = lesson07.prepare(rec)
    assert data.shown == (10.0, 108.0) and set(data.masks) == {"quiet", "accelerating"}
    res = lesson07.crossover_study(data, 2.0, remove_bias=False)
    np.testing.assert_allclose(np.degrees([res["rms"]["accelerating"][0], res["rms"]["quiet"][0]]),
                               lesson07.crossover_roll_deg(rec, 2.0), atol=1e-9)
    import dataclasses

    phone = dataclasses.replace(rec, ref_quat=None, check_units=False)
    blind = lesson07.crossover_study(lesson07.prepare(phone), 2.0)
    assert np.all(np.isnan(blind["rms"]["quiet"])) and np.isnan(blind["rms_acc"])
    np.testing.assert_allclose(blind["theta"], lesson07.crossover_study(data, 2.0)["theta"])
    fig = lesson07.show_crossover(lesson07.prepare(phone), 2.0)
    assert "no ground truth" in fig.axes[1].get_title() and "10 to 108 s" in fig.texts[0].get_text()
    assert "2π" in [t.get_text() for t in fig.axes[0].get_xticklabels()]
    fig = lesson07.plot_estimates(phone, [evaluate.accelerometer_only(phone)], t0=40, t1=60, heading=False)
    assert "no ground truth" in fig.axes[0].get_title() and len(fig.axes[0].lines) == 1
    import matplotlib.pyplot as plt

    plt.close("all")


# --- units: degrees where radians are expected ------------------------------------------------------
def test_a_bias_in_deg_per_s_warns_once_and_names_the_fix(rec):
    import warnings

    b = fu.rest_bias(rec.gyr, rec.acc, rec.t)
    part = rec.between(0.0, 5.0)
    with pytest.warns(imu_lab.validate.UnitWarning, match=r"bias looks like deg/s, not rad/s: its largest component "
                                                          r"is 2\.0\d.*Convert with np\.radians\(bias\)") as got:
        evaluate.on_recording(part, bias=np.degrees(b))
    assert len([w for w in got if issubclass(w.category, imu_lab.validate.UnitWarning)]) == 1
    with pytest.warns(imu_lab.validate.UnitWarning, match="bias looks like deg/s"):
        evaluate.gyro_only(part, bias=np.degrees(b))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        evaluate.on_recording(part, bias=b)  # the same bias in rad/s: not a word
        fu.recursive(part.acc, part.gyr, part.fs, 1.0, bias=[0.0, 0.0, fu.MAX_BIAS])


def test_gimbal_lock_with_rates_in_deg_per_s_asks_about_the_unit(rec):
    seg = rec.segment("figure8")
    with pytest.warns(imu_lab.validate.UnitWarning), pytest.raises(
            IMULabError, match=r"gimbal lock\): Euler angles fail there .*\. But first: is gyr in rad/s\? Gravity "
                               r"shows no such pitch there .* Convert with np\.radians\(gyr\)"):
        fu.recursive(seg.acc, np.degrees(seg.gyr), seg.fs, 5.0)
    n = 400  # a real pitch-up to 90 deg in rad/s, which gravity shows too: no doubt about the unit
    theta = np.linspace(0, D(90), n)
    acc = np.column_stack([-np.sin(theta), np.zeros(n), np.cos(theta)]) * G
    gyr = np.column_stack([np.zeros(n), np.full(n, D(90) * FS / (n - 1)) * 1.05, np.zeros(n)])
    with pytest.raises(IMULabError, match=r"gimbal lock\): Euler angles fail there \(the rate matrix W\(phi, theta\) "
                                          r"has 1/cos\(theta\)\); the accelerometer agrees") as err:
        fu.recursive(acc, gyr, FS, 100.0)
    assert "rad/s" not in str(err.value) and err.value.sample > 0


def test_gimbal_lock_on_a_real_fast_rotation_does_not_doubt_the_unit():
    """BROAD trial 06 (fast rotation, rad/s): the filter that rides the gyro passes pitch 90 deg near 89.9 s."""
    path = Path(__file__).resolve().parents[1].parent / "shared" / "reference-data" / "broad"
    path = path / "06_undisturbed_fast_rotation_A.mat"
    if not path.exists():
        pytest.skip(f"BROAD trial 06 is not at {path} (it comes from ../shared in CI)")
    r = imu_lab.load_broad(path).between(80.0, 95.0)
    with pytest.raises(IMULabError, match="the accelerometer agrees") as err:
        fu.recursive(r.acc, r.gyr, r.fs, 30.0)
    assert "rad/s?" not in str(err.value)


def test_the_slider_keeps_the_drifting_filter_in_view():
    import matplotlib.pyplot as plt

    from imu_lab import lessons

    rec, part = lessons.choose(imu_lab.course_recording(), verbose=False)
    data = lesson07.prepare(rec, part.groups)
    for tau, remove_bias in ((20.0, False), (5.0, True)):
        fig = lesson07.show_crossover(data, tau, remove_bias)
        ax = fig.axes[-1]
        lo, hi = ax.get_ylim()
        shown = (data.t >= data.shown[0]) & (data.t <= data.shown[1])
        peak = np.max(np.abs(np.degrees(lesson07.crossover_study(data, tau, remove_bias)["theta"][shown])))
        assert hi == -lo and peak < hi, (tau, remove_bias, peak, hi)  # nothing of the filter's curve is clipped
        ticks = ax.get_yticks()
        assert ticks[0] == -ticks[-1]
        plt.close(fig)


def test_rms_table_says_why_where_it_would_read_n_a(rec, lesson):
    from dataclasses import replace

    q = rec.ref_quat.copy()
    q[100:200] = np.nan  # the reference lost for a while, as a BROAD trial has it before lessons.choose
    lost = replace(rec, ref_quat=q, check_units=False)
    with pytest.raises(IMULabError, match=r"no ground truth in 100 of .* every RMS error would read n/a\. rec, part "
                                          r"= lessons\.choose\(rec\) cuts"):
        evaluate.rms_table([lesson], lost)
    mine = replace(rec, segments={"movement": rec.segments["accelerating"]}, check_units=False)
    with pytest.raises(IMULabError, match=r"has no segment 'tilts' .* it has: movement\. .* lessons\.choose\(rec\) "
                                          r"names the ones that stand in; pass part\.groups"):
        evaluate.rms_table([lesson], mine)


def test_the_lesson_keeps_the_course_recording_whole_and_says_what_a_recording_lacks(rec, capsys):
    from dataclasses import replace

    from imu_lab import lessons

    r, part = lessons.choose(rec, verbose=False)
    r7, part7 = lesson07.for_filter(r, part)
    assert r7 is r and part7.groups == part.groups and part7.can_check and capsys.readouterr().out == ""
    _, blind = lesson07.for_filter(replace(r, gyr=None, check_units=False), part)
    assert "No gyroscope in this recording" in capsys.readouterr().out
    assert not blind.needs_gyro("the table") and not blind.compare("the table") and not blind.can_check
    assert capsys.readouterr().out.count("No gyroscope in this recording (rec.gyr is None): the table skipped.") == 2


def test_the_tradeoff_leaves_a_gimbal_lock_out_and_says_so(capsys):
    from imu_lab.recordings.recording import Recording
    from imu_lab.rotations import euler_to_quat

    n = 400  # still for 1 s, then a pitch-up to 90 deg at a rate 5 % too high (test_gimbal_lock_is_refused)
    theta = np.concatenate([np.zeros(int(FS)), np.linspace(0, D(90), n)])
    up = np.minimum(theta, D(80))  # gravity shows 80 deg at most: a short tau follows it, a long one the gyro
    acc = np.column_stack([-np.sin(up), np.zeros(theta.size), np.cos(up)]) * G
    gyr = np.zeros((theta.size, 3))
    gyr[int(FS):, 1] = D(90) * FS / (n - 1) * 1.05
    q = np.array([euler_to_quat(0.0, th, 0.0) for th in theta])
    t = np.arange(theta.size) / FS
    r = Recording(t=t, acc=acc, gyr=gyr, ref_quat=q, name="pitch-up", segments={"move": (1.0, t[-1])},
                  check_units=False)
    res = lesson07.tradeoff(r, [0.5, 100.0], bias=None, groups={"quiet": ("move",)})
    assert np.isfinite(res["quiet"][0]).all() and np.isnan(res["quiet"][1]).all()
    assert "tau = 100 s: the filter's pitch reached +/-90 deg" in capsys.readouterr().out


# --- angle errors stay angles; one segment for two groups is shown once ------------------------------
def test_a_pitch_outside_90_deg_has_no_pitch_error_and_errors_stay_within_180(rec, lesson):
    # the linear filter's pitch is an integrated rate: on the course's figure-8 it runs past 90 deg
    lin = evaluate.linear_on_recording(rec)
    assert np.abs(lin.theta).max() > np.pi / 2
    e = evaluate.errors(lin, rec)
    assert np.all(np.abs(e[np.isfinite(e)]) <= np.pi + 1e-12)  # every column wrapped, pitch too
    groups = {"accelerating": ("accelerating",), "figure8": ("figure8",)}
    table = evaluate.rms_table([lin, lesson], rec, groups)
    row = table[lin.name]
    assert np.isfinite(row["accelerating"][1]) and np.isnan(row["figure8"][1]) and np.isnan(row["all"][1])
    assert np.isfinite(row["figure8"][0]) and np.isfinite(table[lesson.name]["all"]).all()
    text = evaluate.format_table(table)
    assert "n/a" in text and "pitch n/a: linear (small-angle)'s pitch leaves +/-90 deg in figure8, all" in text
    assert all(abs(float(v)) <= 180 for v in __import__("re").findall(r"-?\d+\.\d+", text))


def test_two_groups_on_the_same_segment_share_one_column(rec, lesson):
    table = evaluate.rms_table([lesson], rec, {"quiet": ("tilts",), "accelerating": ("tilts",)})
    np.testing.assert_array_equal(table[lesson.name]["quiet"], table[lesson.name]["accelerating"])
    head = evaluate.format_table(table).splitlines()[0]
    assert "| quiet = accelerating " in head and head.count("|") == 2  # that column and "all"
    assert evaluate.format_table(evaluate.rms_table([lesson], rec)).splitlines()[0].count("|") == 3
    assert lesson07.by_group({"quiet": 1.0, "accelerating": 2.0}, {"quiet": ("a",), "accelerating": ("b",)},
                             "{g} {v:g}") == "quiet 1, accelerating 2"
    assert lesson07.by_group({"quiet": 1.0, "accelerating": 1.0}, {"quiet": ("m",), "accelerating": ("m",)},
                             "{g} {v:g}") == "m (quiet = accelerating here) 1"


def test_the_crossover_check_says_when_no_tau_can_meet_the_limits(rec):
    same = {"quiet": ("accelerating",), "accelerating": ("accelerating",)}
    verdict, detail = lesson07.crossover_verdict(rec, 2.0, {"accelerating": 0.05, "quiet": 0.06}, same)
    assert verdict == lesson07.SKIPPED == "the limits cannot be met on this recording; check skipped"
    assert detail.startswith("no tau from 0.1 to 30 s keeps the roll RMS error under 0.05 deg in accelerating "
                             "(quiet = accelerating here); the nearest is tau = ")
    verdict, detail = lesson07.crossover_verdict(rec, 5.0, groups=same)  # one limit, the tighter: 1 deg
    assert verdict == selfcheck.FAIL and "accelerating (quiet = accelerating here) roll is" in detail
    assert "> 1 deg" in detail and "1.2 deg" not in detail  # only the tighter limit is named


# --- lesson 07's exercise and its closing: the update step, the steady-state Kalman filter, the bias loop -------
from imu_lab import kalman  # noqa: E402


def test_the_complementary_step_is_the_blend_of_the_prediction_and_the_accelerometer():
    # tau 0.995 s, dt 5 ms: a = 0.995 exactly
    assert kalman.complementary_step(0.1, 2.0, 0.3, 0.995, 0.005) == pytest.approx(0.995 * 0.11 + 0.005 * 0.3,
                                                                                   abs=1e-15)
    assert kalman.complementary_step(0.0, 0.0, 1.0, 1.0, 1.0) == pytest.approx(0.5)  # a = tau/(tau + dt) = 1/2
    # the same as the discrete low-pass LP of y + tau omega by the backward difference, over a sequence
    rng = np.random.default_rng(1)
    w, y, tau, dt = rng.normal(size=50), rng.normal(size=50), 0.3, 0.01
    x = kalman.complementary_run(w, y, tau, dt, theta0=0.0)
    a = tau / (tau + dt)
    want = signal.lfilter([1 - a], [1, -a], (y + tau * w) * 1.0)  # x_k = a x_{k-1} + (1-a)(y_k + tau w_k)
    np.testing.assert_allclose(x, want, atol=1e-12)


@pytest.mark.parametrize("seed", range(40))
def test_the_step_check_passes_the_reference_and_fails_the_usual_slips(seed, capsys):
    rng = np.random.default_rng(seed)
    inputs = lesson07.fresh_steps(rng=rng)
    ref = kalman.complementary_step
    assert selfcheck.function_verdict("s", ref, ref, inputs, tol=1e-9) == selfcheck.PASS
    slips = [lambda p, w, y, tau, dt: (dt / (tau + dt)) * (p + w * dt) + (tau / (tau + dt)) * y,  # a, 1 - a swapped
             lambda p, w, y, tau, dt: (tau / (tau + dt)) * (p + w) + (dt / (tau + dt)) * y,  # rate not times dt
             lambda p, w, y, tau, dt: np.exp(-dt / tau) * (p + w * dt) + (1 - np.exp(-dt / tau)) * y,  # exp pole
             lambda p, w, y, tau, dt: (tau / (tau + dt)) * p + (dt / (tau + dt)) * y]  # no prediction
    for slip in slips:
        assert selfcheck.function_verdict("s", slip, ref, inputs, tol=1e-9) == selfcheck.FAIL
    capsys.readouterr()


def test_fresh_steps_are_fresh_and_in_range():
    a, b = lesson07.fresh_steps(), lesson07.fresh_steps()
    assert len(a) == 6 and not np.array_equal(a[0][0][:5], b[0][0][:5])
    for theta, w, y, tau, dt in a:
        assert theta.shape == w.shape == y.shape and 5 <= theta.size <= 50
        assert 0.05 <= tau <= 20.0 and 5e-4 <= dt <= 0.05 and np.all(np.abs(theta) <= np.radians(80))


@pytest.mark.parametrize("q, r", [(1e-6, 1e-3), (3.4e-10, 1.1e-5), (1.0, 1.0), (2.0, 0.5)])
def test_the_steady_state_gain_solves_the_scalar_riccati_equation_and_matches_dlqe(q, r):
    k, p = kalman.steady_state_gain(q, r)
    assert p == pytest.approx(p - p * p / (p + r) + q, rel=1e-12)  # P = P - P^2/(P + R) + Q
    assert k == pytest.approx(p / (p + r), rel=1e-14)
    k2, p2 = kalman.dlqe_gain(q, r)
    assert k2 == pytest.approx(k, rel=1e-9) and p2 == pytest.approx(p, rel=1e-9)


def test_the_kalman_gain_of_one_case_by_hand():
    # Q = R = 1: P^2 - P - 1 = 0, P = golden ratio 1.6180..., K = P / (P + 1) = 0.6180...
    k, p = kalman.steady_state_gain(1.0, 1.0)
    assert p == pytest.approx((1 + math.sqrt(5)) / 2, rel=1e-14) and k == pytest.approx((math.sqrt(5) - 1) / 2)
    # the ICM-20948's densities at 200 Hz: 0.015 deg/s/sqrt(Hz), 230 ug/sqrt(Hz) as tilt
    n_g, dt = math.radians(0.015), 1 / 200
    sigma = 230e-6 * 9.80665 * math.sqrt(200) / 9.80665
    k, _ = kalman.dlqe_gain(kalman.process_noise(n_g, dt), sigma**2)
    tau = kalman.crossover_tau(k, dt)
    assert tau == pytest.approx(0.876, abs=0.002)  # dt (1 - K) / K
    assert kalman.noise_crossover_tau(sigma, n_g, dt) == pytest.approx(230e-6 / n_g, rel=1e-12)  # 0.879 s
    assert tau == pytest.approx(kalman.noise_crossover_tau(sigma, n_g, dt), rel=0.01)
    assert kalman.crossover_tau(0.5, 0.01) == pytest.approx(0.01)
    with pytest.raises(IMULabError):
        kalman.crossover_tau(1.0, 0.01)


@pytest.mark.parametrize("ratio, zeta, rings", [(1.0, 0.5, True), (2.0, math.sqrt(0.5), True), (4.1, None, False),
                                                (10.0, math.sqrt(10) / 2, False)])
def test_the_bias_loop_is_critically_damped_at_four_tau(ratio, zeta, rings):
    loop = kalman.bias_loop(5.0, ratio * 5.0, 1 / 200)
    assert loop["zeta_theory"] == pytest.approx(0.5 * math.sqrt(ratio))
    assert loop["zeta"] == pytest.approx(loop["zeta_theory"], rel=1e-6)
    if zeta is not None:
        assert loop["zeta"] == pytest.approx(zeta, rel=1e-6)
    assert loop["oscillates"] is rings
    assert loop["wn"] == pytest.approx(1 / math.sqrt(5.0 * ratio * 5.0), rel=1e-4)
    assert np.all(np.abs(loop["poles"]) < 1)  # stable


def test_lesson07_says_what_limits_the_filters_heading_with_numbers_that_hold(capsys):
    """Lesson 07's lines under the table: the magnetometer's own heading error (true tilt) with the fit, and with
    the simulator's exact calibration near noise only, and the filter against the gyro less its rest bias."""
    from imu_lab import lessons

    course = imu_lab.course_recording()
    rec, part = lessons.choose(course, verbose=False)
    rec, part = lesson07.for_filter(rec, part)
    cal = lesson07.calibration(rec, part)
    ests = lesson07.estimates(rec, part, cal)
    capsys.readouterr()
    lesson07.show_errors(rec, part, ests, cal)
    out = capsys.readouterr().out
    table = evaluate.rms_table(ests, rec, part.groups)
    fit = lesson07.magnetometer_heading_error(rec, cal, part.groups["quiet"])
    exact = lesson07.magnetometer_heading_error(
        rec, imu_lab.magnetometer.Calibration(h=lessons.parts.ICM20948.mag.h,
                                              S=np.linalg.inv(lessons.parts.ICM20948.mag.D), method="exact"),
        part.groups["quiet"])
    assert exact[0] < fit[0] and abs(exact[1]) < abs(fit[1])  # the exact calibration removes the slow error
    assert f"is off by {np.degrees(fit[0]):.2f} deg RMS" in out and f"it would be {np.degrees(exact[0]):.2f}" in out
    filt, gyro = table[ests[3].name]["quiet"][2], table[ests[2].name]["quiet"][2]
    assert f"heading RMS of the filter {filt:.2f} deg, of the gyro less its rest bias {gyro:.2f} deg" in out
    assert ("here the gyro alone gives the better heading" in out) == (filt > gyro)
    lesson07.kalman_crossover(rec, part)
    out = capsys.readouterr().out
    assert "the crossover this gain implies: tau = " in out and "worst RMS: the largest of the four RMS errors" in out
