"""Bad input and edge cases of the estimators: gyro, noise, filters, fusion.

As in test_bad_input.py, each test asserts the error (or warning) class and the key words
of its message: what is wrong and what to do.
"""

import contextlib
import re
import warnings

import numpy as np
import pytest

import imu_lab
from imu_lab import G, IMULabError, drift, evaluate, filters, frequency, gyro, noise
from imu_lab import fusion as fu
from imu_lab.lessons import lesson02, lesson03, lesson04, lesson07
from imu_lab.validate import UnitWarning

FS = 200.0
N = 400
T = np.arange(N) / FS
NYQ = np.pi * FS  # rad/s
ACC = np.tile([0.0, 0.0, G], (N, 1))
RNG = np.random.default_rng(9)
NOISE = RNG.normal(0.0, 0.01, (N, 3))  # a gyro at rest, rad/s
# a hand-held turn, rates in rad/s (peak 3 rad/s = 170 deg/s), and the same numbers in deg/s
HAND = np.column_stack([0.5 * np.sin(2 * np.pi * T), 0.3 * np.cos(np.pi * T), 3.0 * np.sin(np.pi * T)])
HAND_DEG = np.degrees(HAND)
HD = filters.discretize(filters.lowpass(50.0), FS)
SLOW = filters.lowpass(0.5)  # below Nyquist even at 1 Hz


@contextlib.contextmanager
def quiet():
    """Any warning is an error in here."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


BAD_NUMBERS = [(0, "0"), (-5.0, "-5.0"), (np.nan, "nan"), (np.inf, "inf"), ("fast", "'fast'")]
BAD_IDS = ["zero", "negative", "nan", "inf", "text"]


# =====================================================================================
# filters
# =====================================================================================
@pytest.mark.parametrize(("value", "shown"), BAD_NUMBERS, ids=BAD_IDS)
@pytest.mark.parametrize(
    ("call", "pattern"),
    [
        (lambda v: filters.lowpass(v), r"wn must be a positive number \(rad/s\); got {}\. It is the filter's natural "
                                       r"frequency, for example 50"),
        (lambda v: filters.differentiator(v), r"wn must be a positive number \(rad/s\); got {}\."),
        (lambda v: filters.lowpass(50.0, v), r"zeta must be a positive number \(damping ratio\); got {}\. Use 1 for "
                                             r"the course's critically damped filter"),
        (lambda v: filters.discretize(filters.lowpass(50.0), v), r"fs must be a positive number \(Hz\); got {}\. "
                                                                 r"Pass the recording's sample rate, rec\.fs"),
        (lambda v: filters.lowpass_filter(np.zeros(10), v, 50.0), r"fs must be a positive number \(Hz\); got {}\."),
        (lambda v: filters.finite_difference(np.zeros(10), v), r"fs must be a positive number \(Hz\); got {}\."),
        (lambda v: filters.backward_difference(v), r"fs must be a positive number \(Hz\); got {}\."),
    ],
    ids=["wn", "wn differentiator", "zeta", "fs discretize", "fs lowpass_filter", "fs finite_difference",
         "fs backward_difference"],
)
def test_filter_wn_zeta_fs_must_be_positive_and_finite(call, pattern, value, shown):
    with pytest.raises(IMULabError, match=pattern.format(re.escape(shown))):
        call(value)


@pytest.mark.parametrize("fs", [200.0, 100.0, 1000.0])
@pytest.mark.parametrize("above", [1.0, 1.5])
def test_a_discrete_cutoff_at_or_above_nyquist_names_nyquist_and_the_largest_wn(fs, above):
    nyq = np.pi * fs
    wn = above * nyq  # wn / 2 pi >= fs / 2
    pattern = (rf"natural frequency {wn:.1f} rad/s is at or above the Nyquist frequency pi\*fs = {nyq:.1f} rad/s "
               rf"\(fs/2 = {fs / 2:g} Hz\).*Lower wn below {nyq:.0f} rad/s .*or sample faster than wn/pi = "
               rf"{wn / np.pi:.0f} Hz")
    for design in (filters.lowpass, filters.differentiator):
        with pytest.raises(IMULabError, match=pattern):
            filters.discretize(design(wn), fs)
    with pytest.raises(IMULabError, match=pattern):
        filters.lowpass_filter(np.zeros(10), fs, wn)
    with quiet():  # just below is allowed (if unwise)
        assert abs(frequency.response(filters.discretize(filters.lowpass(0.99 * nyq), fs), 0.0)) == pytest.approx(1.0)


@pytest.mark.parametrize(
    "call",
    [lambda fs: filters.filtered_derivative(np.zeros(10), fs, 0.5), lambda fs: filters.discretize(SLOW, fs),
     lambda fs: filters.finite_difference(np.zeros(10), fs), lambda fs: filters.backward_difference(fs),
     lambda fs: lesson03.spectrum(np.zeros(64), fs)],
    ids=["filtered_derivative", "discretize", "finite_difference", "backward_difference", "spectrum"],
)
def test_a_sample_period_passed_for_the_rate_is_named(call):
    with pytest.raises(IMULabError, match=r"fs = 0\.005 Hz looks like a sample period \(s\), not a sample rate.*"
                                          r"Pass the rate, fs = 1/T = 200 Hz \(rec\.fs\)"):
        call(0.005)
    with quiet():
        call(1.0)  # 1 Hz is slow, but a rate


def test_messages_show_numpy_numbers_plainly():
    for call, shown in [(lambda: filters.lowpass(np.float64(0.0)), "got 0.0."),
                        (lambda: filters.lowpass(50.0, np.float32(-1.0)), "got -1.0."),
                        (lambda: filters.backward_difference(np.int64(0)), "got 0."),
                        (lambda: lesson03.spectrum(np.zeros(64), FS, np.int64(4)), "8 or more; got 4")]:
        with pytest.raises(IMULabError) as info:
            call()
        assert shown in str(info.value) and "np." not in str(info.value)
    # a slow rate: Nyquist below 10 rad/s is given to three digits, not rounded to 0 or 6
    with pytest.raises(IMULabError, match=r"Lower wn below 6\.28 rad/s .*faster than wn/pi = 6\.37 Hz"):
        filters.discretize(filters.lowpass(20.0), 2.0)


def test_a_recording_passed_for_the_prepared_data_names_prepare():
    rec = imu_lab.Recording(t=T, acc=ACC, gyr=NOISE, name="plain", segments={"rest": (0.0, 2.0)})
    for call in (lambda d: lesson04.derivative_study(d, 80), lambda d: lesson03.cutoff_study(d),
                 lambda d: lesson04.derivative_errors(d, [50.0]), lambda d: lesson04.show_derivative(d)):
        with pytest.raises(IMULabError, match=r"takes the prepared data of one gyro axis \(a LessonData\), not a "
                                              r"Recording: pass lesson03\.prepare\(rec, \.\.\.\)"):
            call(rec)
    with pytest.raises(IMULabError, match=r"not dict: pass lesson03\.prepare"):
        lesson04.derivative_study({"gyr": NOISE}, 80)


@pytest.mark.parametrize("prewarp", [NYQ, 1.2 * NYQ])
def test_a_tustin_prewarp_at_or_above_nyquist_is_refused(prewarp):
    with pytest.raises(IMULabError, match=rf"prewarp = {prewarp:g} rad/s is at or above the Nyquist frequency "
                                          rf"pi\*fs = {NYQ:.1f} rad/s.*choose a lower one, such as the filter's wn"):
        filters.discretize(filters.lowpass(100.0), FS, prewarp=prewarp)
    with pytest.raises(IMULabError, match=r"prewarp must be a positive number \(rad/s\); got -1"):
        filters.discretize(filters.lowpass(100.0), FS, prewarp=-1.0)


def test_unknown_filter_methods_name_the_known_ones():
    with pytest.raises(IMULabError, match=r"method must be 'tustin' or 'zoh'; got 'euler'"):
        filters.discretize(filters.lowpass(50.0), FS, "euler")
    with pytest.raises(IMULabError, match=r"method must be 'tustin' or 'zoh'; got 'forward'"):
        filters.filtered_derivative(np.zeros(10), FS, 50.0, method="forward")
    with pytest.raises(IMULabError, match=r"kind must be 'backward' or 'central'; got 'forward'"):
        filters.finite_difference(np.zeros(10), FS, kind="forward")
    with pytest.raises(IMULabError, match=r"initial must be 'steady' or 'zero'; got 'rest'"):
        filters.apply(HD, np.zeros(10), initial="rest")


def test_signals_are_1d_or_n_by_3_and_a_transposed_one_gets_the_hint():
    x = HAND[:, 0]
    y1 = filters.apply(HD, x)
    y3 = filters.apply(HD, HAND)
    np.testing.assert_allclose(y3[:, 0], y1, rtol=0, atol=1e-15)  # columns are filtered on their own
    for call in (lambda a: filters.apply(HD, a), lambda a: filters.lowpass_filter(a, FS, 50.0),
                 lambda a: filters.filtered_derivative(a, FS, 50.0), lambda a: filters.finite_difference(a, FS),
                 lambda a: lesson03.spectrum(a, FS), lambda a: filters.apply_zero_phase_acausal(HD, a)):
        with pytest.raises(IMULabError, match=r"x must have shape \(N,\) or \(N, 3\), one row per sample; got "
                                              r"\(3, 400\)\. It looks transposed: pass x\.T"):
            call(HAND.T)
        with pytest.raises(IMULabError, match=r"x must have shape \(N,\) or \(N, 3\), one row per sample; got "
                                              r"\(400, 2\)"):
            call(HAND[:, :2])
        with pytest.raises(IMULabError, match=r"x needs at least 2 samples; got 1"):
            call(HAND[:1])
        with pytest.raises(IMULabError, match=r"x must be numbers \(a float array\); got \['a', 'b'\]"):
            call(["a", "b"])


def test_nan_in_a_signal_is_refused_with_its_place():
    x = HAND.copy()
    x[7, 2] = np.nan
    for call in (lambda a: filters.apply(HD, a), lambda a: filters.lowpass_filter(a, FS, 50.0),
                 lambda a: filters.finite_difference(a, FS), lambda a: lesson03.spectrum(a, FS)):
        with pytest.raises(IMULabError, match=r"x has 1 NaN or inf values \(first at index \(7, 2\)\); drop or "
                                              r"interpolate those samples first"):
            call(x)
    with pytest.raises(IMULabError, match=r"y has 1 NaN or inf values \(first at index \(7,\)\)"):
        frequency.measured_delay(HAND[:, 2], x[:, 2], FS, 0.5)


def test_measured_delay_refuses_a_lag_window_as_long_as_the_signal():
    x = filters.apply(filters.discretize(filters.lowpass(20.0), FS), RNG.standard_normal(N), "zero")
    with pytest.raises(IMULabError, match=r"max_lag_s = 3 s is as long as the signal or longer \(400 samples = 2 s at "
                                          r"200 Hz\).*Pass a max_lag_s below 1 s \(half the signal\) or a longer "
                                          r"stretch"):
        frequency.measured_delay(x, x, FS, max_lag_s=3.0)
    with pytest.raises(IMULabError, match=r"max_lag_s = 0\.001 s is shorter than one sample \(1/fs = 0\.005 s\); pass "
                                          r"the longest delay you expect"):
        frequency.measured_delay(x, x, FS, max_lag_s=0.001)
    with pytest.raises(IMULabError, match=r"max_lag_s must be a positive number \(s\); got nan"):
        frequency.measured_delay(x, x, FS, max_lag_s=np.nan)
    # a delay longer than the window searched: an error, not the window's edge as the answer
    with pytest.raises(IMULabError, match=r"the cross-correlation peaks at the edge of the search \(lag \+0\.1 s, "
                                          r"max_lag_s = 0\.1 s\): the delay may be longer still\. Pass a larger "
                                          r"max_lag_s"):
        frequency.measured_delay(x[40:], x[:-40], FS, max_lag_s=0.1)  # y is x 40 samples (0.2 s) late
    assert frequency.measured_delay(x[40:], x[:-40], FS, max_lag_s=0.5) == pytest.approx(0.2, abs=1 / FS)


def test_band_edge_without_an_edge_is_an_error_not_a_number():
    f = np.linspace(0.0, 100.0, 51)
    floor = np.full(51, 1e-6)
    with pytest.raises(IMULabError, match=r"no band edge: the signal stays above 2 times the noise floor up to the "
                                          r"highest frequency, 100; sample faster, or check that the noise segment "
                                          r"is at rest"):
        lesson03.band_edge(f, np.full(51, 1e-3), floor)
    with pytest.raises(IMULabError, match=r"no band edge: the signal is already below 2 times the noise floor at the "
                                          r"lowest frequency, 2; is the motion segment moving\?"):
        lesson03.band_edge(f, np.full(51, 1e-6), floor)
    with pytest.raises(IMULabError, match=r"the noise spectrum is zero; pass the PSD of a recording at rest"):
        lesson03.band_edge(f, np.full(51, 1e-3), np.zeros(51))
    with pytest.raises(IMULabError, match=r"p_signal has 1 NaN or inf values"):
        lesson03.band_edge(f, np.r_[np.full(50, 1e-3), np.nan], floor)
    with pytest.raises(IMULabError, match=r"factor must be a positive number \(times the noise floor\); got -2"):
        lesson03.band_edge(f, np.full(51, 1e-3), floor, factor=-2)
    with pytest.raises(IMULabError, match=r"nperseg must be a whole number of samples per Welch segment, 8 or more; "
                                          r"got 0"):
        lesson03.spectrum(np.zeros(100), FS, 0)
    with pytest.raises(IMULabError, match=r"a spectrum needs at least 8 samples; got 5"):
        lesson03.spectrum(np.zeros(5), FS)


# =====================================================================================
# gyro
# =====================================================================================
@pytest.mark.parametrize(
    ("t", "pattern"),
    [
        (T[:-1], r"t must be a 1-D array of 400 sample times \(s\), one per row of the rates; got shape \(399,\)\. "
                 r"Pass the times of the same samples"),
        (np.r_[T[:5], T[4], T[6:]], r"t must be strictly increasing, but t\[5\] = 0\.02 follows t\[4\] = 0\.02 "
                                    r"\(time repeats\); sort the samples by time and drop duplicate time stamps"),
        (np.r_[T[:5], T[6], T[5], T[7:]], r"t must be strictly increasing, but t\[6\] = 0\.025 follows t\[5\] = 0\.03 "
                                          r"\(time steps back\); sort the samples"),
        (np.r_[T[:-1], np.nan], r"t has 1 NaN or inf values \(first at index \(399,\)\)"),
        (np.array(["0"] * N), r"t must be strictly increasing"),
        (["a"] * N, r"t must be numbers \(a float array\)"),
    ],
    ids=["length", "repeats", "steps back", "nan", "numbers as text, repeated", "text"],
)
def test_gyro_time_stamps_must_match_the_rates_and_increase(t, pattern):
    for call in (lambda: gyro.integrate(HAND[:, 2], t), lambda: gyro.integrate_quat(HAND, t),
                 lambda: drift.stationary_mask(NOISE, ACC, t), lambda: drift.detect_stationary(NOISE, ACC, t),
                 lambda: lesson02.fit_bias(t, HAND[:, 2], np.zeros(N)), lambda: fu.rest_bias(NOISE, ACC, t)):
        with pytest.raises(IMULabError, match=pattern):
            call()


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda w: gyro.integrate(w[:, 2], T), "rate"),
        (lambda w: gyro.integrate(w, T), "rate"),
        (lambda w: gyro.integrate_quat(w, T), "gyr"),
        (lambda w: gyro.rates(w), "gyr"),
        (lambda w: gyro.euler_rates(0.1, 0.2, w), "gyr"),
        (lambda w: drift.estimate_bias(w), "gyr"),
        (lambda w: drift.stationary_mask(w, ACC, T), "gyr"),
        (lambda w: fu.recursive(ACC, w * [0.0, 0.0, 1.0], FS, 1.0), "gyr"),  # yaw only: no gimbal lock
        (lambda w: fu.tilt_linear(ACC, w, FS, 1.0), "gyr"),
        (lambda w: fu.linear(np.zeros(N), w[:, 2], FS, 1.0), "rate"),
    ],
    ids=["integrate 1-D", "integrate columns", "integrate_quat", "rates", "euler_rates", "estimate_bias",
         "stationary_mask", "fusion.recursive", "fusion.tilt_linear", "fusion.linear"],
)
def test_rates_that_look_like_deg_per_s_warn_with_the_conversion(call, name):
    """The recording's test (loaders.infer_unit): a 99th-percentile |w| above 40 that fits deg/s."""
    with pytest.warns(UnitWarning, match=rf"{name} looks like deg/s, not rad/s: its 99th-percentile \|w\| is 1\d\d, "
                                         rf"and hand motion stays below about 35 rad/s \(2000 deg/s\)\. Convert with "
                                         rf"np\.radians\({name}\) first"):
        call(HAND_DEG)
    with quiet():  # the same motion in rad/s, and a fast spin of 30 rad/s, pass without a word
        call(HAND)
        call(np.tile([0.0, 0.0, 30.0], (N, 1)) + NOISE)


def test_nan_rates_are_refused_with_their_place():
    w = HAND.copy()
    w[11, 1] = np.inf
    pattern = r"gyr has 1 NaN or inf values \(first at index \(11, 1\)\); drop or interpolate those samples first"
    for call in (lambda: gyro.integrate_quat(w, T), lambda: gyro.rates(w), lambda: drift.estimate_bias(w),
                 lambda: gyro.euler_rates(0.0, 0.0, w), lambda: drift.detect_stationary(w, ACC, T)):
        with pytest.raises(IMULabError, match=pattern):
            call()
    with pytest.raises(IMULabError, match=r"rate has 1 NaN or inf values \(first at index \(11, 1\)\)"):
        gyro.integrate(w, T)
    with pytest.raises(IMULabError, match=r"angle0 is nan; give a finite number"):
        gyro.integrate(HAND[:, 0], T, angle0=np.nan)


@pytest.mark.parametrize("q0", [[0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [np.nan, 0.0, 0.0, 1.0]],
                         ids=["zero", "three values", "nan"])
def test_integrate_quat_refuses_a_zero_q0_and_says_what_to_start_from(q0):
    with pytest.raises(IMULabError, match=r"q0 must be one attitude quaternion \[w, x, y, z\]: 4 finite values, not "
                                          r"all 0; got \[.*\]\. Use \(1, 0, 0, 0\) to start level with heading 0"):
        gyro.integrate_quat(HAND, T, q0=q0)


@pytest.mark.parametrize("n", [1, 2, N])
def test_an_unknown_integration_method_is_refused_even_for_one_sample(n):
    with pytest.raises(IMULabError, match=r"method must be 'rectangle' or 'trapezoid'; got 'euler'"):
        gyro.integrate_quat(HAND[:n], T[:n], method="euler")
    with pytest.raises(IMULabError, match=r"method must be 'rectangle' or 'trapezoid'; got 'simpson'"):
        gyro.integrate(HAND[:n, 0], T[:n], method="simpson")


@pytest.mark.parametrize("theta_deg", [87.5, 89.9, -88.0, -89.999])
def test_euler_rates_near_gimbal_lock_warn_naming_it(theta_deg):
    c = np.cos(np.radians(theta_deg))
    with pytest.warns(gyro.GimbalLockWarning, match=rf"pitch theta comes within 3 deg of \+/-90 deg \(gimbal lock\) "
                                                    rf"in 1 sample\(s\), up to {abs(theta_deg):.2f} deg: tan\(theta\) "
                                                    rf"and 1/cos\(theta\) reach {1 / abs(c):.0f} there.*integrate "
                                                    rf"quaternions instead \(integrate_quat\)"):
        e = gyro.euler_rates(0.2, np.radians(theta_deg), [0.0, 0.1, 0.1])
    # the numbers are still the formula's (a warning, not a guess): psi_dot = (q sin phi + r cos phi) / cos theta
    assert e[2] == pytest.approx((0.1 * np.sin(0.2) + 0.1 * np.cos(0.2)) / c, rel=1e-9)


def test_euler_rates_at_gimbal_lock_or_in_degrees_are_refused():
    with pytest.raises(IMULabError, match=r"pitch theta is at \+/-90 deg \(gimbal lock\) in 1 sample\(s\): Euler-angle "
                                          r"rates are undefined there; integrate quaternions instead"):
        gyro.euler_rates(0.0, -np.pi / 2, [0.0, 0.0, 1.0])
    with pytest.raises(IMULabError, match=r"theta \(pitch\) must lie within \+/-pi/2 rad \(\+/-90 deg\); got 30 at "
                                          r"index 0\. Angles are in rad: convert degrees with np\.radians"):
        gyro.euler_rates(0.0, 30.0, [0.0, 0.0, 1.0])
    with quiet():  # 85 deg is steep but still trusted
        gyro.euler_rates(0.0, np.radians(85.0), [0.0, 0.0, 1.0])


def test_euler_rates_need_one_angle_or_one_per_sample():
    # five attitudes and one rate used to return the first row only; now it says what to pass
    with pytest.raises(IMULabError, match=r"phi must be a scalar or one value per reading \(1\), in rad; got shape "
                                          r"\(5,\)"):
        gyro.euler_rates(np.zeros(5), np.zeros(5), [0.0, 0.0, 1.0])
    with pytest.raises(IMULabError, match=r"theta must be a scalar or one value per reading \(400\), in rad; got "
                                          r"shape \(399,\)"):
        gyro.euler_rates(0.0, np.zeros(N - 1), HAND)
    with pytest.raises(IMULabError, match=r"theta is nan; give a finite number"):
        gyro.body_rates(0.0, np.nan, HAND)


@pytest.mark.parametrize("selected", [0, 1])
def test_estimate_bias_on_a_mask_that_selects_nothing_says_how_to_find_still_samples(selected):
    mask = np.arange(N) < selected
    with pytest.raises(IMULabError, match=rf"estimate_bias needs at least 2 still samples; the mask selects "
                                          rf"{selected} of 400\. Find still samples with detect_stationary\(gyr, acc, "
                                          rf"t\)\.mask, or record a few seconds at rest"):
        drift.estimate_bias(NOISE, mask)


def test_estimate_bias_refuses_sample_indices_for_a_mask():
    with pytest.raises(IMULabError, match=r"mask must be True/False per sample \(dtype bool\); got dtype int64\. "
                                          r"For sample indices idx, pass m = np\.zeros\(len\(gyr\), bool\); "
                                          r"m\[idx\] = True"):
        drift.estimate_bias(NOISE, np.arange(10, 50))
    with pytest.raises(IMULabError, match=r"mask must have one entry per sample, shape \(400,\); got \(399,\)"):
        drift.estimate_bias(NOISE, np.ones(N - 1, bool))


def test_crossover_time_with_no_bias_is_inf_and_with_no_noise_is_zero():
    assert drift.crossover_time(0.0, 0.01) == np.inf  # the random walk always wins
    assert drift.crossover_time(0.001, 0.0) == 0.0  # the bias wins from the start
    assert drift.crossover_time(-0.001, 0.01) == drift.crossover_time(0.001, 0.01) == pytest.approx(100.0)
    with pytest.raises(IMULabError, match=r"noise_density must be a number >= 0 \(rad/s/sqrt\(Hz\)\); got -0\.01\. "
                                          r"It is the white-noise density N of the datasheet, in rad"):
        drift.crossover_time(0.001, -0.01)
    with pytest.raises(IMULabError, match=r"bias is nan; give a finite number"):
        drift.crossover_time(np.nan, 0.01)
    with pytest.raises(IMULabError, match=r"bias must be one number \(rad/s, one axis\); got shape \(3,\): call once "
                                          r"per axis"):
        drift.crossover_time([0.001, 0.002, 0.0], 0.01)
    with pytest.raises(IMULabError, match=r"noise_density must be a number >= 0"):
        drift.random_walk_drift(1.0, -0.1)


@pytest.mark.parametrize("min_duration", [0.0, -1.0, np.nan])
def test_min_duration_must_be_positive(min_duration):
    pattern = (rf"min_duration must be a positive number \(s\); got {min_duration}\. It is the shortest still run to "
               rf"keep; a bias needs a few seconds, e.g\. 2\.0")
    with pytest.raises(IMULabError, match=pattern):
        drift.stationary_segments(np.ones(N, bool), T, min_duration)
    with pytest.raises(IMULabError, match=pattern):
        drift.detect_stationary(NOISE, ACC, T, min_duration=min_duration)


def test_stationary_thresholds_and_the_drift_demo_are_checked():
    with pytest.raises(IMULabError, match=r"rate_threshold must be a positive number \(rad/s\); got -0\.5\. For 0\.5 "
                                          r"deg/s pass np\.radians\(0\.5\)"):
        drift.stationary_mask(NOISE, ACC, T, rate_threshold=-0.5)
    with pytest.raises(IMULabError, match=r"window must be a positive number \(s\); got 0"):
        drift.stationary_mask(NOISE, ACC, T, window=0)
    with pytest.raises(IMULabError, match=r"duration must be a positive number \(s\); got nan"):
        lesson02.drift_demo(0.001, 0.001, duration=np.nan)
    with pytest.raises(IMULabError, match=r"n_runs must be a whole number of runs, at least 2; got 1"):
        lesson02.drift_demo(0.001, 0.001, n_runs=1)


# =====================================================================================
# noise
# =====================================================================================
X = RNG.normal(0.0, 0.01, 2000)  # white rate noise, rad/s, 20 s at 100 Hz


@pytest.mark.parametrize(("value", "shown"), BAD_NUMBERS, ids=BAD_IDS)
def test_noise_sample_rate_must_be_positive_and_finite(value, shown):
    pattern = rf"the sample rate fs must be a positive number \(Hz\); got {re.escape(shown)}\. Pass the recording's " \
              rf"rate, rec\.fs"
    with pytest.raises(IMULabError, match=pattern):
        noise.allan_deviation(X, value)
    with pytest.raises(IMULabError, match=pattern):
        noise.psd(X, value)


def test_taus_must_leave_two_clusters_in_the_record():
    with pytest.raises(IMULabError, match=r"taus must lie between one sample \(0\.01 s\) and half the record \(10 s\), "
                                          r"so that at least 2 clusters fit; got 1 to 12 s: drop the longer taus or "
                                          r"record for longer"):
        noise.allan_deviation(X, 100.0, taus=[1.0, 12.0])
    with pytest.raises(IMULabError, match=r"got 0\.001 to 0\.001 s: drop the taus below one sample"):
        noise.allan_deviation(X, 100.0, taus=[0.001])
    with pytest.raises(IMULabError, match=r"taus must be positive cluster times \(s\); got -1"):
        noise.allan_deviation(X, 100.0, taus=[-1.0, 1.0])
    with pytest.raises(IMULabError, match=r"taus has 1 NaN or inf values"):
        noise.allan_deviation(X, 100.0, taus=[np.nan])
    with pytest.raises(IMULabError, match=r"3 samples are too few for clusters of up to 0\.25 of the record .*record "
                                          r"at least 4 samples"):
        noise.allan_deviation(X[:3], 100.0)
    with pytest.raises(IMULabError, match=r"the Allan deviation needs at least 3 samples; got 2\. Record for longer"):
        noise.allan_deviation(X[:2], 100.0)
    taus, adev = noise.allan_deviation(X, 100.0, taus=[0.01, 10.0])  # the longest allowed: exactly 2 clusters
    assert taus.tolist() == [0.01, 10.0] and np.all(np.isfinite(adev))


def test_psd_needs_one_welch_segment():
    with pytest.raises(IMULabError, match=r"the spectrum needs at least 8 samples for one Welch segment; got 5\. "
                                          r"Record for longer"):
        noise.psd(X[:5], 100.0)
    with pytest.raises(IMULabError, match=r"seconds must be a positive number \(s\); got 0\. It is the length of one "
                                          r"Welch segment"):
        noise.psd(X, 100.0, seconds=0)
    f, p = noise.psd(X[:100], 100.0)  # shorter than the 10 s asked for: one segment of the whole record
    assert f.size == 51 and np.all(p >= 0)


def test_tau_range_outside_the_curve_names_the_taus_it_has():
    taus, adev = noise.allan_deviation(X, 100.0)
    with pytest.raises(IMULabError, match=rf"tau_range \(100, 200\) s holds none of the curve's taus \(0\.01 to "
                                          rf"{taus[-1]:g} s\); choose a range inside them"):
        noise.arw_from_allan(taus, adev, tau_range=(100.0, 200.0))
    for bad in ((2.0, 1.0), (0.0, 1.0), (1.0,), (1.0, np.inf)):
        with pytest.raises(IMULabError, match=r"tau_range must be \(t0, t1\) in s with 0 < t0 < t1"):
            noise.arw_from_allan(taus, adev, tau_range=bad)
    with pytest.raises(IMULabError, match=r"tau_max must be a positive number \(s\); got -1\. A tenth of the record"):
        noise.bias_instability_from_allan(taus, adev, tau_max=-1)


def test_no_slope_minus_half_region_asks_for_tau_range():
    taus = np.geomspace(0.01, 100.0, 30)
    walk = 1e-4 * np.sqrt(taus)  # a rate random walk only: slope +1/2 everywhere
    with pytest.raises(IMULabError, match=r"no part of the Allan curve has slope -1/2 \(white rate noise\); pass "
                                          r"tau_range=\(t0, t1\) to choose the taus to fit"):
        noise.arw_from_allan(taus, walk)
    taus, adev = noise.allan_deviation(X, 100.0)  # white noise of 0.01 per sample at 100 Hz: N = 0.001
    assert noise.arw_from_allan(taus, adev) == pytest.approx(0.001, rel=0.1)


def test_noise_inputs_with_nan_or_the_wrong_shape_are_refused():
    with pytest.raises(IMULabError, match=r"x has 1 NaN or inf values \(first at index \(10, 0\)\)"):
        noise.allan_deviation(np.r_[X[:10], np.nan, X[11:]], 100.0)
    with pytest.raises(IMULabError, match=r"x has 1 NaN or inf values"):
        noise.psd(np.r_[X[:10], np.inf, X[11:]], 100.0)
    taus, adev = noise.allan_deviation(X, 100.0)
    with pytest.raises(IMULabError, match=r"adev has 1 NaN or inf values"):
        noise.arw_from_allan(taus, np.r_[adev[:-1], np.nan])
    taus3, adev3 = noise.allan_deviation(np.column_stack([X, X, X]), 100.0)
    with pytest.raises(IMULabError, match=r"taus and adev must be 1-D arrays of equal length .*one axis at a time.* "
                                          r"\(pick one axis: adev\[:, 0\]\)"):
        noise.arw_from_allan(taus3, adev3)
    with pytest.raises(IMULabError, match=r"x must have one row per sample, shape \(n,\) or \(n, k\); got \(3, 2000\): "
                                          r"pass x\.T"):
        noise.allan_deviation(np.vstack([X, X, X]), 100.0)


def test_negative_noise_parameters_are_refused():
    taus = np.geomspace(0.01, 100.0, 20)
    with pytest.raises(IMULabError, match=r"noise_density must be a number >= 0 .*; got -0\.01"):
        noise.allan_white(taus, -0.01)
    with pytest.raises(IMULabError, match=r"sigma must be a number >= 0 \(the bias's standard deviation"):
        noise.allan_gauss_markov(taus, -0.01, 100.0)
    for tc in (0.0, -5.0):
        with pytest.raises(IMULabError, match=rf"corr_time must be a positive number \(s\); got {tc}\. It is the "
                                              rf"bias's correlation time"):
            noise.allan_model(taus, 0.01, 0.001, tc)
    with pytest.raises(IMULabError, match=r"bias_sigma must be a number >= 0"):
        noise.allan_model(taus, 0.01, -0.001)
    with pytest.raises(IMULabError, match=r"taus must be positive cluster times \(s\); got 0"):
        noise.allan_white([0.0, 1.0], 0.01)
    f, p = noise.psd(X, 100.0)
    with pytest.raises(IMULabError, match=r"p is a power spectral density and cannot be negative"):
        noise.density_from_psd(f, -p)
    with pytest.raises(IMULabError, match=r"f_hi must be a positive number \(Hz\); got 0"):
        noise.band_rms(f, p, 0.0)
    assert noise.allan_white(taus, 0.0).max() == 0.0  # no noise is a valid (if ideal) sensor


# =====================================================================================
# fusion
# =====================================================================================
@pytest.mark.parametrize(("value", "shown"), BAD_NUMBERS[:4], ids=BAD_IDS[:4])
@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda v: fu.time_constant(v), "tau"),
        (lambda v: fu.time_constant(crossover_hz=v), "crossover_hz"),
        (lambda v: fu.lowpass(v), "tau"),
        (lambda v: fu.highpass(v), "tau"),
        (lambda v: fu.crossover(v), "tau"),
        (lambda v: fu.pair(v, FS), "tau"),
        (lambda v: fu.linear(np.zeros(10), np.zeros(10), FS, v), "tau"),
        (lambda v: fu.recursive(ACC, NOISE, FS, v), "tau"),
        (lambda v: fu.recursive(ACC, NOISE, FS, 1.0, mag=ACC, tau_heading=v), "tau_heading"),
        (lambda v: fu.recursive(ACC, NOISE, FS, 1.0, tau_bias=v), "tau_bias"),
        (lambda v: fu.bias_error(0.01, v), "tau"),
    ],
    ids=["time_constant", "crossover_hz", "lowpass", "highpass", "crossover", "pair", "linear", "recursive",
         "tau_heading", "tau_bias", "bias_error"],
)
def test_tau_and_the_crossover_must_be_positive_and_finite(call, name, value, shown):
    unit = "Hz" if name == "crossover_hz" else "s"
    with pytest.raises(IMULabError, match=rf"{name} must be a positive number \({unit}\); got {re.escape(shown)}\. "
                                          rf"A crossover time constant of a few seconds suits a MEMS IMU"):
        call(value)


def test_tau_as_text_both_or_neither_and_a_short_tau_bias():
    with pytest.raises(IMULabError, match=r"tau must be a number \(s\); got '5 s'\. Pass the number alone, e\.g\. "
                                          r"tau=5\.0"):
        fu.time_constant("5 s")
    for args in ((1.0, 0.1), (None, None)):
        with pytest.raises(IMULabError, match=r"give the crossover either as tau \(s\) or as crossover_hz \(Hz\), not "
                                              r"both and not neither"):
            fu.time_constant(*args)
    with pytest.raises(IMULabError, match=r"tau_bias = 2 s is too short for tau = 1 s: the loop would oscillate; use "
                                          r"tau_bias >= 4 tau"):
        fu.recursive(ACC, NOISE, FS, 1.0, tau_bias=2.0)


@pytest.mark.parametrize(("value", "shown"), BAD_NUMBERS, ids=BAD_IDS)
@pytest.mark.parametrize(
    "call",
    [
        lambda v: fu.pair(1.0, v),
        lambda v: fu.coefficients(1.0, v),
        lambda v: fu.linear(np.zeros(10), np.zeros(10), v, 1.0),
        lambda v: fu.tilt_linear(ACC, NOISE, v, 1.0),
        lambda v: fu.recursive(ACC, NOISE, v, 1.0),
        lambda v: fu.noise_left(0.01, v, 1.0),
        lambda v: lesson07.bode(1.0, v),
    ],
    ids=["pair", "coefficients", "linear", "tilt_linear", "recursive", "noise_left", "bode"],
)
def test_fusion_sample_rate_is_checked_on_every_entry_point(call, value, shown):
    with pytest.raises(IMULabError, match=rf"fs must be a positive number \(Hz, the sample rate\); got "
                                          rf"{re.escape(shown)}\. Pass the recording's rate, rec\.fs"):
        call(value)


def test_fusion_linear_checks_shapes_and_nan():
    with pytest.raises(IMULabError, match=r"angle must have one row per sample, shape \(N, k\); got \(2, 400\)\. It "
                                          r"looks transposed: pass angle\.T and rate\.T"):
        fu.linear(HAND[:, :2].T, HAND[:, :2].T, FS, 1.0)
    with pytest.raises(IMULabError, match=r"angle and rate must have the same shape, one row per sample; got \(400,\) "
                                          r"and \(399,\)"):
        fu.linear(HAND[:, 0], HAND[:-1, 0], FS, 1.0)
    with pytest.raises(IMULabError, match=r"the filter needs at least 2 samples; got 1"):
        fu.linear(HAND[:1, 0], HAND[:1, 0], FS, 1.0)
    with pytest.raises(IMULabError, match=r"angle must be numbers \(a float array\)"):
        fu.linear(["a", "b", "c"], np.zeros(3), FS, 1.0)
    with pytest.raises(IMULabError, match=r"rate has 1 NaN or inf values \(first at index \(1,\)\)"):
        fu.linear(np.zeros(3), [0.0, np.inf, 0.0], FS, 1.0)
    with pytest.raises(IMULabError, match=r"initial must be 'first' or 'zero'; got 'steady'"):
        fu.linear(np.zeros(3), np.zeros(3), FS, 1.0, initial="steady")


def test_fusion_tilt_and_recursive_check_shapes_and_nan():
    gyr = NOISE.copy()
    gyr[5, 0] = np.nan
    acc = ACC.copy()
    acc[6, 1] = np.nan
    for f in (fu.tilt_linear, fu.recursive):
        with pytest.raises(IMULabError, match=r"gyr must have shape \(N, 3\), one row per sample; got \(3, 400\)\. It "
                                              r"looks transposed: pass gyr\.T"):
            f(ACC, NOISE.T, FS, 1.0)
        with pytest.raises(IMULabError, match=r"acc and gyr must have the same shape \(N, 3\).*got \(400, 3\) and "
                                              r"\(399, 3\)"):
            f(ACC, NOISE[:-1], FS, 1.0)
        with pytest.raises(IMULabError, match=r"gyr has 1 NaN or inf values \(first at index \(5, 0\)\)"):
            f(ACC, gyr, FS, 1.0)
        with pytest.raises(IMULabError, match=r"acc has 1 NaN or inf values \(first at index \(6, 1\)\)"):
            f(acc, NOISE, FS, 1.0)
    mag = np.tile([20.0, 0.0, -40.0], (N, 1))
    with pytest.raises(IMULabError, match=r"mag_new must be True/False per sample \(dtype bool\); got dtype float64"):
        fu.recursive(ACC, NOISE, FS, 1.0, mag=mag, mag_new=np.ones(N))
    with pytest.raises(IMULabError, match=r"mag must have the shape of gyr, \(400, 3\); got \(200, 3\)"):
        fu.recursive(ACC, NOISE, FS, 1.0, mag=mag[::2])
    with pytest.raises(IMULabError, match=r"init_s must be a positive number \(s\); got inf"):
        fu.recursive(ACC, NOISE, FS, 1.0, init_s=np.inf)


@pytest.mark.parametrize("tau", [1 / NYQ, 0.5 / NYQ], ids=["at", "above"])
def test_a_crossover_at_or_above_nyquist_is_refused(tau):
    pattern = (rf"the crossover 1/tau = {1 / tau:.4g} rad/s \(tau = {tau:g} s\) is at or above the Nyquist frequency "
               rf"pi\*fs = {NYQ:.4g} rad/s at fs = 200 Hz: the filter would not blend the sensors at all\. Use "
               rf"tau > 1/\(pi fs\) = 0\.00159 s")
    for call in (lambda: fu.pair(tau, FS), lambda: fu.coefficients(tau, FS), lambda: lesson07.bode(tau, FS),
                 lambda: fu.linear(np.zeros(10), np.zeros(10), FS, tau), lambda: fu.recursive(ACC, NOISE, FS, tau),
                 lambda: fu.tilt_linear(ACC, NOISE, FS, tau)):
        with pytest.raises(IMULabError, match=pattern):
            call()
    with pytest.raises(IMULabError, match=r"the crossover 1/tau_heading = .* Use tau_heading > 1/\(pi fs\)"):
        fu.recursive(ACC, NOISE, FS, 1.0, mag=np.tile([20.0, 0.0, -40.0], (N, 1)), tau_heading=tau)
    with pytest.raises(IMULabError, match=r"the crossover 1/tau = 628\.3 rad/s"):  # 100 Hz is Nyquist at 200 Hz
        fu.pair(fu.time_constant(crossover_hz=100.0), FS)
    with quiet():
        fu.pair(1.01 / NYQ, FS)  # just below: allowed


def test_fusion_theory_refuses_negative_noise_and_nan():
    with pytest.raises(IMULabError, match=r"sigma must be a number >= 0 \(rad, a standard deviation\); got -0\.1"):
        fu.noise_left(-0.1, FS, 1.0)
    with pytest.raises(IMULabError, match=r"noise_density must be a number >= 0 \(rad/s/sqrt\(Hz\)\); got -0\.1\. "
                                          r"Pass the datasheet's N in rad, not deg"):
        fu.random_walk_cap(-0.1, 1.0)
    with pytest.raises(IMULabError, match=r"bias is nan; give a finite number"):
        fu.bias_error(np.nan, 1.0)
    with pytest.raises(IMULabError, match=r"speed must be a number >= 0 \(m/s, the speed gained and lost\)"):
        fu.acceleration_leak(-1.0, 1.0)
    with pytest.raises(IMULabError, match=r"omega must be frequencies >= 0 in rad/s"):
        lesson07.pair_response(1.0, [-1.0, 1.0])


@pytest.fixture(scope="module")
def rec():
    return imu_lab.course_recording().between(0.0, 20.0)


@pytest.mark.parametrize(
    "call",
    [evaluate.on_recording, evaluate.linear_on_recording, evaluate.accelerometer_only, evaluate.gyro_only,
     evaluate.truth, lambda r: lesson07.tradeoff(r, [1.0]), lambda r: evaluate.segment_mask(r, ("rest",)),
     lambda r: lesson07.prepare(r)],
    ids=["on_recording", "linear_on_recording", "accelerometer_only", "gyro_only", "truth", "tradeoff",
         "segment_mask", "prepare"],
)
def test_recording_entry_points_refuse_plain_arrays_and_point_to_recursive(call):
    with pytest.raises(IMULabError, match=r"rec must be a Recording \(imu_lab\.course_recording\(\) or a loader's "
                                          r"result\); got ndarray\. For plain arrays use recursive\(acc, gyr, fs, "
                                          r"tau\)"):
        call(ACC)


def test_recording_entry_points_check_their_other_arguments(rec):
    est = evaluate.on_recording(rec, tau=1.0)
    with pytest.raises(IMULabError, match=r"est must be an Estimate \(from on_recording, recursive, \.\.\.\); got "
                                          r"tuple"):
        evaluate.errors(tuple(est), rec)
    with pytest.raises(IMULabError, match=r"names must be a list of segment names; got the string 'rest': pass "
                                          r"\('rest',\)"):
        evaluate.segment_mask(rec, "rest")
    with pytest.raises(IMULabError, match=r"recording .* has none of the segments of groups .*; it has: rest.*Pass "
                                          r"groups="):
        lesson07.tradeoff(rec, [1.0], groups={"g": ("nowhere",)})
    with pytest.raises(IMULabError, match=r"mask must be True/False, one per row of err \(10\); got bool of shape "
                                          r"\(5,\)"):
        evaluate.rms_errors(np.zeros((10, 3)), np.zeros(5, bool))
    with pytest.raises(IMULabError, match=r"no samples to average; the mask is all False \(is the segment on this "
                                          r"recording.s timeline\?\)"):
        evaluate.rms_errors(np.zeros((10, 3)), np.zeros(10, bool))
    with pytest.raises(IMULabError, match=r"cal must be a magnetometer Calibration"):
        evaluate.on_recording(rec, cal="ellipsoid")
    with pytest.raises(IMULabError, match=r"bias must be None, 'rest' or 3 values \(rad/s\); got 'opening'"):
        evaluate.on_recording(rec, bias="opening")
