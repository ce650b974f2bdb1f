
import control as ct
import numpy as np
import pytest
from scipy import signal

from imu_lab import IMULabError, filters, frequency
from imu_lab.lessons import lesson03, lesson04
from imu_lab.recordings.recording import Recording

FS = 200.0
T = 1.0 / FS


def _steady_fit(y, t, w):
    """Amplitude and phase (rad) of the sinusoid at w in y, by least squares: y ~ A sin(w t + phase)."""
    M = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    s, c, _ = np.linalg.lstsq(M, y, rcond=None)[0]
    return np.hypot(s, c), np.arctan2(c, s)


# --- bandwidth --------------------------------------------------------------------------
@pytest.mark.parametrize("wn", [10.0, 50.0, 2 * np.pi * 100])
def test_bandwidth_is_wn_sqrt_sqrt2_minus_1_for_critical_damping(wn):
    H = filters.lowpass(wn)
    assert frequency.bandwidth(H) == pytest.approx(wn * np.sqrt(np.sqrt(2) - 1), rel=1e-10)
    # at the bandwidth the magnitude is exactly 1/sqrt(2)
    assert abs(frequency.response(H, frequency.bandwidth(H))) == pytest.approx(1 / np.sqrt(2), rel=1e-10)


def test_bandwidth_differs_from_python_controls_3db_default():
    # python-control's default drop is -3.000 dB: 403.56 instead of 404.38 rad/s (TOOLING.md)
    H = filters.lowpass(2 * np.pi * 100)
    ours = frequency.bandwidth(H)
    assert ct.bandwidth(H) == pytest.approx(403.56, abs=0.01)
    assert ours == pytest.approx(404.38, abs=0.01)
    # with the exact drop 20 log10(1/sqrt 2) python-control agrees with us
    assert ct.bandwidth(H, dbdrop=20 * np.log10(1 / np.sqrt(2))) == pytest.approx(ours, rel=1e-6)


@pytest.mark.parametrize("zeta", [0.3, 0.7, 1.0, 2.0])
def test_bandwidth_general_zeta_matches_the_closed_form(zeta):
    H = filters.lowpass(40.0, zeta)
    assert frequency.bandwidth(H) == pytest.approx(frequency.bandwidth_theory(40.0, zeta), rel=1e-9)


def test_discrete_bandwidth_is_the_tustin_warp_of_the_continuous_one():
    for wn in (10.0, 50.0, 200.0):
        bw_c = frequency.bandwidth(filters.lowpass(wn))
        Hd = filters.discretize(filters.lowpass(wn), FS, "tustin")
        # Tustin maps w_c to w_d = (2/T) atan(w_c T / 2)
        assert frequency.bandwidth(Hd) == pytest.approx(2 / T * np.arctan(bw_c * T / 2), rel=1e-9)
        assert abs(frequency.response(Hd, frequency.bandwidth(Hd))) == pytest.approx(1 / np.sqrt(2), rel=1e-9)


def test_bandwidth_of_a_differentiator_is_refused():
    with pytest.raises(IMULabError, match="DC gain"):
        frequency.bandwidth(filters.differentiator(50.0))


# --- delay and phase --------------------------------------------------------------------
@pytest.mark.parametrize("wn,zeta", [(10.0, 1.0), (50.0, 1.0), (80.0, 0.5), (30.0, 2.0)])
def test_low_frequency_group_delay_is_2_zeta_over_wn(wn, zeta):
    H = filters.lowpass(wn, zeta)
    assert frequency.group_delay(H, 0.0) == pytest.approx(2 * zeta / wn, rel=1e-12)
    # Tustin keeps the delay at DC; ZOH adds half a sample
    assert frequency.group_delay(filters.discretize(H, FS, "tustin"), 0.0) == pytest.approx(2 * zeta / wn, rel=1e-9)
    Hd = filters.discretize(H, FS, "zoh")
    assert frequency.group_delay(Hd, 0.0) == pytest.approx(2 * zeta / wn + T / 2, rel=2e-3)


def test_group_delay_matches_theory_and_scipy():
    w = np.array([1.0, 20.0, 50.0, 150.0, 400.0])
    H = filters.lowpass(50.0, 0.8)
    np.testing.assert_allclose(frequency.group_delay(H, w), frequency.group_delay_theory(50.0, 0.8, w), rtol=1e-10)
    for sys in (filters.discretize(H, FS), filters.discretize(H, FS, "zoh"),
                filters.discretize(filters.differentiator(50.0), FS)):
        b, a = filters.coefficients(sys)
        _, gd = signal.group_delay((b, a), w=w * T)  # in samples
        np.testing.assert_allclose(frequency.group_delay(sys, w), gd * T, rtol=1e-7)


def test_phase_lag_of_the_lowpass():
    H = filters.lowpass(50.0)
    assert frequency.phase_lag(H, 50.0) == pytest.approx(np.pi / 2)  # -90 deg at wn
    u = 0.4
    assert frequency.phase_lag(H, u * 50.0) == pytest.approx(np.arctan2(2 * u, 1 - u**2))
    # ZOH adds about half a sample of delay: its lag passes 180 deg, and must not wrap back
    Hz = filters.discretize(H, FS, "zoh")
    lags = frequency.phase_lag(Hz, np.linspace(1, np.pi * FS, 200))
    assert lags.max() > np.pi + 0.5
    assert np.all(np.abs(np.diff(lags)) < 0.3)  # a wrap would jump by 2 pi
    assert lags[-1] == pytest.approx(np.pi, abs=1e-6)  # H(z = -1) is real and negative


# --- discretisation and running the filter ----------------------------------------------
@pytest.mark.parametrize("method", ["tustin", "zoh"])
def test_discrete_filter_has_dc_gain_one(method):
    Hd = filters.discretize(filters.lowpass(80.0), FS, method)
    b, a = filters.coefficients(Hd)
    assert b.sum() / a.sum() == pytest.approx(1.0, rel=1e-12)
    y = filters.apply(Hd, np.full(400, 2.5), initial="zero")
    assert y[-1] == pytest.approx(2.5, rel=1e-9)


@pytest.mark.parametrize("method", ["tustin", "zoh"])
def test_lfilter_equals_control_forced_response(method):
    rng = np.random.default_rng(3)
    u = rng.standard_normal(300)
    t = np.arange(u.size) * T
    for sys in (filters.lowpass(60.0, 0.8), filters.differentiator(60.0)):
        sysd = filters.discretize(sys, FS, method)
        ref = ct.forced_response(sysd, t, u).outputs
        np.testing.assert_allclose(filters.apply(sysd, u, initial="zero"), ref, rtol=1e-9, atol=1e-9)


def test_all_axes_at_once_equal_one_at_a_time():
    rng = np.random.default_rng(4)
    x = rng.standard_normal((500, 3)) + [1.0, -2.0, 0.5]
    Hd = filters.discretize(filters.lowpass(40.0), FS)
    y = filters.apply(Hd, x)
    for k in range(3):
        np.testing.assert_allclose(y[:, k], filters.apply(Hd, x[:, k]), rtol=1e-12)
    # steady start: a constant input gives the constant from the first sample
    const = np.tile([1.0, -2.0, 0.5], (50, 1))
    np.testing.assert_allclose(filters.apply(Hd, const), const)


def test_tustin_prewarp_matches_the_continuous_magnitude_there():
    H = filters.lowpass(200.0)
    w0 = 300.0
    plain = filters.discretize(H, FS, "tustin")
    warped = filters.discretize(H, FS, "tustin", prewarp=w0)
    target = abs(frequency.response(H, w0))
    assert abs(frequency.response(warped, w0)) == pytest.approx(target, rel=1e-9)
    assert abs(abs(frequency.response(plain, w0)) / target - 1) > 0.1  # without prewarp it is well off


def test_zero_phase_variant_has_no_delay_and_squared_magnitude():
    t = np.arange(4000) * T
    w = 20.0
    x = np.sin(w * t)
    Hd = filters.discretize(filters.lowpass(30.0), FS)
    y = filters.apply_zero_phase_acausal(Hd, x)
    amp, ph = _steady_fit(y[500:-500], t[500:-500], w)
    assert ph == pytest.approx(0.0, abs=1e-3)
    assert amp == pytest.approx(abs(frequency.response(Hd, w)) ** 2, rel=1e-3)


# --- delay on data ----------------------------------------------------------------------
def test_cross_correlation_delay_near_the_group_delay():
    rng = np.random.default_rng(5)
    wn = 40.0
    # a random signal well below wn (low-passed white noise, start-up dropped), then the filter under test
    slow = filters.apply(filters.discretize(filters.lowpass(4.0), FS), rng.standard_normal(42_000), "zero")[2000:]
    y = filters.lowpass_filter(slow, FS, wn)
    d = frequency.measured_delay(slow[1000:], y[1000:], FS, max_lag_s=0.5)
    # within 5 %: the signal's content above DC is delayed a little less (the group delay falls with frequency)
    assert d == pytest.approx(2 / wn, rel=0.05)
    assert d > 1.5 / wn
    # on white noise the peak is that of the impulse response, t = 1/wn, not the group delay
    white = rng.standard_normal(40_000)
    y = filters.apply(filters.discretize(filters.lowpass(wn), FS), white, "zero")
    assert frequency.measured_delay(white, y, FS) == pytest.approx(1 / wn, abs=T)


def test_cross_correlation_delay_of_a_pure_shift():
    rng = np.random.default_rng(6)
    x = filters.apply(filters.discretize(filters.lowpass(20.0), FS), rng.standard_normal(5000), "zero")[500:]
    assert frequency.measured_delay(x[:-7], x[7:], FS) == pytest.approx(-7 * T, abs=0.05 * T)
    assert frequency.measured_delay(x[7:], x[:-7], FS) == pytest.approx(7 * T, abs=0.05 * T)


# --- the derivative ---------------------------------------------------------------------
def test_differentiator_on_a_sine_gives_the_derivative_at_low_frequency():
    wn, w, A = 100.0, 2.0, 0.7
    t = np.arange(6000) * T
    y = filters.filtered_derivative(A * np.sin(w * t), FS, wn)
    amp, ph = _steady_fit(y[1000:], t[1000:], w)
    # d/dt A sin(w t) = A w sin(w t + pi/2); the filter adds its delay 2/wn at low frequency
    assert amp == pytest.approx(A * w, rel=1e-3)
    assert ph == pytest.approx(np.pi / 2 - w * 2 / wn, abs=2e-3)
    assert amp == pytest.approx(A * abs(frequency.response(filters.discretize(filters.differentiator(wn), FS), w)),
                                rel=1e-4)


def test_differentiator_removes_a_constant_bias():
    y = filters.filtered_derivative(np.full((300, 3), 0.04), FS, 50.0)
    np.testing.assert_allclose(y, 0.0, atol=1e-12)


def test_noise_gain_of_differentiator_against_finite_difference():
    rng = np.random.default_rng(7)
    sigma = 0.01
    n = rng.normal(0.0, sigma, 200_000)
    fd = filters.finite_difference(n, FS)
    assert np.std(fd) == pytest.approx(np.sqrt(2) * FS * sigma, rel=0.01)
    assert frequency.noise_gain(filters.backward_difference(FS)) == pytest.approx(np.sqrt(2) * FS, rel=1e-12)
    for wn in (20.0, 80.0):
        Dd = filters.discretize(filters.differentiator(wn), FS)
        y = filters.apply(Dd, n)
        assert np.std(y) == pytest.approx(frequency.noise_gain(Dd) * sigma, rel=0.02)
        b, a = filters.coefficients(Dd)
        h = signal.lfilter(b, a, np.r_[1.0, np.zeros(20_000)])
        assert frequency.noise_gain(Dd) == pytest.approx(np.sqrt(np.sum(h**2)), rel=1e-9)
        # the continuous estimate sqrt(wn^3 / (4 zeta fs)) holds while wn T is small
        theory = frequency.noise_gain_theory(wn, FS, derivative=True)
        assert abs(frequency.noise_gain(Dd) / theory - 1) < wn * T / 2 + 0.01
        assert np.std(y) < 0.1 * np.std(fd)


def test_lowpass_noise_gain_and_the_delay_noise_product():
    for wn, zeta in ((20.0, 1.0), (40.0, 0.7), (10.0, 1.5)):
        Hd = filters.discretize(filters.lowpass(wn, zeta), FS)
        r = frequency.noise_gain(Hd)
        b, a = filters.coefficients(Hd)
        h = signal.lfilter(b, a, np.r_[1.0, np.zeros(20_000)])
        assert r == pytest.approx(np.sqrt(np.sum(h**2)), rel=1e-9)
        assert r == pytest.approx(frequency.noise_gain_theory(wn, FS, zeta), rel=0.02)
        # residual noise r and delay tau obey r^2 tau = T/2 whatever wn and zeta
        assert r**2 * frequency.group_delay(Hd, 0.0) == pytest.approx(T / 2, rel=0.04)


def test_finite_difference_forms():
    t = np.arange(200) * T
    x = np.column_stack([t**2, np.sin(t), 3 * t])
    np.testing.assert_allclose(filters.finite_difference(x, FS, "central")[1:-1, 2], 3.0)
    np.testing.assert_allclose(filters.finite_difference(x, FS)[5:, 0], (t[5:] + t[4:-1]))  # (t_n^2 - t_{n-1}^2)/T


# --- spectra ----------------------------------------------------------------------------
def test_spectrum_level_and_band_edge():
    rng = np.random.default_rng(8)
    sigma = 0.01
    noise = rng.normal(0, sigma, 40_000)
    f, p = lesson03.spectrum(noise, FS, 512)
    assert np.mean(p[1:]) == pytest.approx(2 * sigma**2 / FS, rel=0.03)
    # a motion (white noise through H with wn = 2 Hz) plus the same noise: where does it meet the floor?
    wn = 2 * np.pi * 2.0
    Hd = filters.discretize(filters.lowpass(wn), FS)
    motion = filters.apply(Hd, rng.standard_normal(40_000), "zero") * 0.5 + noise
    f, pm = lesson03.spectrum(motion, FS, 512)
    edge = lesson03.band_edge(f, pm, p, factor=2.0)
    # theory: 2 (0.5^2) / fs |H|^2 = noise floor 2 sigma^2 / fs, |H|^2 ~ (wn / w)^4 far above wn
    f_theory = wn / (2 * np.pi) * (0.5**2 / sigma**2) ** 0.25
    assert edge == pytest.approx(f_theory, rel=0.1)


# --- the lesson helpers on a small synthetic recording ----------------------------------
def _synthetic_recording(seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(int(30 * FS)) * T
    true = np.zeros((t.size, 3))
    moving = t >= 10
    true[moving, 0] = 1.5 * np.sin(2 * np.pi * 0.25 * (t[moving] - 10)) ** 3
    true[moving, 1] = 0.8 * np.sin(2 * np.pi * 0.5 * (t[moving] - 10)) ** 3
    gyr = true + rng.normal(0, 0.004, true.shape) + [0.01, -0.02, 0.03]
    acc = np.tile([0.0, 0.0, 9.81], (t.size, 1))
    return Recording(t=t, acc=acc, gyr=gyr, name="synthetic", simulated=True,
                     segments={"still": (0.0, 10.0), "move": (10.0, 30.0)}, extras={"true_gyr": true})


def test_cutoff_study_numbers():
    data = lesson03.prepare(_synthetic_recording(), motion="move", rest="still")
    res = lesson03.cutoff_study(data, 40.0)
    assert res["bandwidth"] == pytest.approx(40 * np.sqrt(np.sqrt(2) - 1))
    assert res["delay_discrete"] == pytest.approx(0.05)
    assert res["delay_measured"] == pytest.approx(0.05, rel=0.05)
    assert res["noise_raw"] == pytest.approx(0.004, rel=0.05)
    assert res["noise_ratio"] == pytest.approx(res["noise_gain"], rel=0.1)
    assert res["rms_error"] < 0.2


def test_derivative_study_numbers():
    data = lesson03.prepare(_synthetic_recording(), motion="move", rest="still")
    res = lesson04.derivative_study(data, 60.0)
    assert res["noise_raw"] == pytest.approx(np.sqrt(2) * FS * 0.004, rel=0.05)
    assert res["noise_filtered"] / res["noise_raw"] == pytest.approx(res["noise_gain_ratio"], rel=0.1)
    assert res["rms_filtered"] < 0.2 * res["rms_raw"]
    errs = lesson04.derivative_errors(data, [20.0, 60.0, 150.0])
    assert np.all(np.diff(errs["noise"]) > 0)  # more bandwidth, more noise


def test_prepare_refuses_missing_segments():
    with pytest.raises(IMULabError, match="no segment 'figure8'"):
        lesson03.prepare(_synthetic_recording())


# --- bad parameters ---------------------------------------------------------------------
@pytest.mark.parametrize("wn,zeta", [(0.0, 1.0), (-5.0, 1.0), (np.nan, 1.0), (50.0, 0.0), (50.0, -1.0), ("x", 1.0)])
def test_bad_filter_parameters_raise(wn, zeta):
    with pytest.raises(IMULabError, match="wn|zeta"):
        filters.lowpass(wn, zeta)
    with pytest.raises(IMULabError, match="wn|zeta"):
        filters.differentiator(wn, zeta)


def test_cutoff_at_or_above_nyquist_raises():
    nyq = np.pi * FS
    for wn in (nyq, 700.0):
        with pytest.raises(IMULabError, match="Nyquist"):
            filters.discretize(filters.lowpass(wn), FS)
    with pytest.raises(IMULabError, match="Nyquist"):
        filters.discretize(filters.lowpass(100.0), FS, prewarp=nyq)
    filters.discretize(filters.lowpass(0.99 * nyq), FS)  # just below is allowed


def test_other_misuse_raises():
    H = filters.lowpass(50.0)
    Hd = filters.discretize(H, FS)
    with pytest.raises(IMULabError, match="method"):
        filters.discretize(H, FS, "euler")
    with pytest.raises(IMULabError, match="fs"):
        filters.discretize(H, 0.0)
    with pytest.raises(IMULabError, match="already discrete"):
        filters.discretize(Hd, FS)
    with pytest.raises(IMULabError, match="continuous-time"):
        filters.apply(H, np.zeros(10))
    with pytest.raises(IMULabError, match="transposed"):
        filters.apply(Hd, np.zeros((3, 100)))
    with pytest.raises(IMULabError, match="NaN"):
        filters.apply(Hd, np.array([0.0, np.nan, 1.0]))
    with pytest.raises(IMULabError, match="prewarp"):
        filters.discretize(H, FS, "zoh", prewarp=10.0)
    with pytest.raises(IMULabError, match="Nyquist"):
        frequency.response(Hd, 1000.0)
    with pytest.raises(IMULabError, match="constant"):
        frequency.measured_delay(np.ones(100), np.arange(100.0), FS)
    with pytest.raises(IMULabError, match="improper"):
        filters.discretize(ct.tf("s"), FS)
    with pytest.raises(IMULabError, match="integrator"):
        filters.apply(filters.discretize(ct.tf([1.0], [1.0, 0.0]), FS), np.ones(5))


def test_lesson_figures_build(recwarn):
    import matplotlib.pyplot as plt

    data = lesson03.prepare(_synthetic_recording(), motion="move", rest="still")
    figs = [lesson03.show_cutoff(data, 40.0), lesson03.show_cutoff(data, 40.0, with_phase=False),
            lesson04.show_derivative(data, 60.0), lesson04.show_rest_derivative(data, 60.0),
            lesson03.plot_tradeoff(lesson03.tradeoff(data, [20.0, 50.0]), FS),
            lesson04.plot_derivative_errors(lesson04.derivative_errors(data, [20.0, 50.0]))]
    assert [len(f.axes) for f in figs] == [3, 2, 2, 1, 1, 1]
    cplt = lesson03.bode_compare(200.0, FS, prewarp=100.0)
    assert cplt.axes.shape == (2, 1) and len(cplt.lines[0, 0]) == 4  # four systems on the magnitude plot
    assert lesson04.derivative_bode(80.0, FS).axes.shape == (2, 1)
    for f in figs + [cplt.figure]:
        plt.close(f)
    plt.close("all")
    assert not [w for w in recwarn if issubclass(w.category, (UserWarning, FutureWarning, DeprecationWarning))]


def test_cutoff_from_spectrum_on_a_rest_shorter_than_a_welch_segment():
    rec = _synthetic_recording()
    rec = Recording(t=rec.t, acc=rec.acc, gyr=rec.gyr, name="short rest", simulated=True,
                    segments={"still": (0.0, 4.5), "move": (10.0, 30.0)})  # 4.5 s - 2 s settling = 500 samples
    data = lesson03.prepare(rec, motion="move", rest="still")
    assert data.rest.stop - data.rest.start < 1024
    spec = lesson03.cutoff_from_spectrum(data)  # segments shrink to the rest, one grid for both spectra
    assert spec["p_motion"].shape == spec["p_rest"].shape
    assert spec["f"][1] == pytest.approx(FS / (data.rest.stop - data.rest.start))
    assert spec["floor"] == pytest.approx(2 * 0.004**2 / FS, rel=0.25)
    assert 0.5 < spec["edge_hz"] < 20


@pytest.mark.parametrize("wn", [40.0, 80.0])
def test_derivative_landmarks_against_theory(wn):
    lm = lesson04.derivative_landmarks(wn, FS)
    # |s H| / |s| = |H| = 1 / (1 + u^2) for zeta = 1: 3 dB under s at H's bandwidth, 1 dB under at u^2 = 10^0.05 - 1
    assert lm["below_s_3db"] == pytest.approx(wn * np.sqrt(np.sqrt(2) - 1), rel=1e-8)
    assert lm["below_s_1db"] == pytest.approx(wn * np.sqrt(10**0.05 - 1), rel=1e-8)
    assert lm["peak_gain"] == pytest.approx(wn / 2, rel=1e-6)  # wn u / (1 + u^2), largest at u = 1
    assert lm["peak_omega"] == pytest.approx(wn, rel=1e-3)
    assert lm["peak_over_s"] == pytest.approx(1.0, abs=1e-5) and lm["step_overshoot_pct"] == pytest.approx(0.0)
    w = 0.995 * np.pi * FS
    assert lm["near_nyquist_c_db"] == pytest.approx(20 * np.log10(wn**2 * w / (w**2 + wn**2)), abs=1e-6)
    assert lm["near_nyquist_d_db"] < lm["near_nyquist_c_db"] - 20  # Tustin's gain falls to 0 at Nyquist
    assert wn < lm["discrete_1db"] < np.pi * FS
    w1 = lm["discrete_1db"]  # the discrete gain is 1 dB off the continuous one there, and less just below
    gap = [abs(20 * np.log10(abs(frequency.response(filters.discretize(filters.differentiator(wn), FS), x))
                             / abs(frequency.response(filters.differentiator(wn), x)))) for x in (w1, 0.99 * w1)]
    assert gap[0] == pytest.approx(1.0, abs=1e-6) and gap[1] < 1.0


def test_derivative_landmarks_of_a_light_damping():
    z = 0.4
    lm = lesson04.derivative_landmarks(50.0, FS, zeta=z)
    assert lm["peak_over_s"] == pytest.approx(1 / (2 * z * np.sqrt(1 - z**2)), rel=1e-4)  # |H|'s resonance peak
    assert lm["step_overshoot_pct"] == pytest.approx(100 * np.exp(-np.pi * z / np.sqrt(1 - z**2)), abs=0.1)
    assert lm["peak_gain"] == pytest.approx(50.0 / (2 * z), rel=1e-4)  # |s H(j wn)| = wn / (2 zeta)


# --- lesson 03 fixes: the measured delay on any stretch, messages, figures ---------------------------------------
@pytest.fixture(scope="module")
def course_p():
    import imu_lab

    rec = imu_lab.course_recording()
    y = filters.apply(filters.discretize(filters.lowpass(50.0), rec.fs), rec.gyr[:, 0])
    return rec, y


@pytest.mark.parametrize("span", [(108.0, 120.0), (0.0, 120.0), (10.0, 49.0), (120.0, 148.0)])
def test_measured_delay_is_the_filters_delay_on_stretches_other_than_the_full_figure8(course_p, span):
    # the peak of a "full" cross-correlation gave 0.81 ms on 108-120 s and 1.0 ms on 0-120 s; the filter's is 40 ms
    rec, y = course_p
    sel = (rec.t >= span[0]) & (rec.t < span[1])
    assert frequency.measured_delay(rec.gyr[sel, 0], y[sel], rec.fs, 0.5) == pytest.approx(0.040, abs=0.001)


def test_measured_delay_of_a_pure_delay_on_a_slow_drifting_signal():
    rng = np.random.default_rng(3)
    slow = np.cumsum(np.cumsum(rng.standard_normal(6000))) * 1e-4  # non-stationary, like a slow turn
    for k in (3, 8, 25):
        assert frequency.measured_delay(slow[:-k], slow[k:], FS) == pytest.approx(-k * T, abs=0.02 * T)
        assert frequency.measured_delay(slow[k:], slow[:-k], FS) == pytest.approx(k * T, abs=0.02 * T)


@pytest.mark.parametrize(("wn", "zeta"), [(30.0, 0.7), (80.0, 1.0), (20.0, 1.5)])
def test_measured_delay_of_a_filtered_slow_signal_is_the_group_delay_2_zeta_over_wn(wn, zeta):
    rng = np.random.default_rng(4)
    slow = filters.apply(filters.discretize(filters.lowpass(3.0), FS), np.cumsum(rng.standard_normal(8000)))
    y = filters.apply(filters.discretize(filters.lowpass(wn, zeta), FS), slow)
    assert frequency.measured_delay(slow[500:], y[500:], FS, 0.5) == pytest.approx(2 * zeta / wn, rel=0.02)


def test_measured_delay_refuses_a_window_that_leaves_too_little_to_compare():
    x = np.sin(np.arange(100) / 7.0)
    with pytest.raises(IMULabError, match=r"leaves fewer than 8 samples to compare.*at most 0\.125 s \(a quarter"):
        frequency.measured_delay(x, x, FS, max_lag_s=0.48)


def test_cutoff_study_searches_long_enough_and_gives_advice_it_can_take(course_p):
    rec, _ = course_p
    data = lesson03.prepare(rec, axis=0)
    assert lesson03.cutoff_study(data, 1.0)["delay_measured"] > 1.0  # 2 s: searched beyond the old fixed 0.5 s
    assert lesson03.cutoff_study(data, 8.0)["delay_measured"] == pytest.approx(0.25, rel=0.02)
    with pytest.raises(IMULabError, match=r"wn = 0\.2 rad/s delays it by about 2 zeta/wn = 10 s.*Raise wn") as err:
        lesson03.cutoff_study(data, 0.2)
    assert "max_lag_s" not in str(err.value)  # cutoff_study takes no max_lag_s


def test_discretize_refuses_wn_above_nyquist_as_a_design_rule_without_calling_it_a_cutoff():
    with pytest.raises(IMULabError, match=r"natural frequency 700\.0 rad/s .* design rule, not because it cannot be "
                       r"done: Tustin would still give a stable filter.* put wn at \(2/T\) atan\(wn T/2\) = 421 "
                       r"rad/s") as err:
        filters.discretize(filters.lowpass(700.0), FS)
    assert "cutoff" not in str(err.value) and "cut-off" not in str(err.value)
    assert frequency.tustin_warp(700.0, FS) == pytest.approx(2 * FS * np.arctan(700.0 / (2 * FS)))
    stable = ct.sample_system(filters.lowpass(700.0), 1 / FS, method="tustin")  # what the rule refuses exists
    assert np.all(np.abs(stable.poles()) < 1)
    assert frequency.bandwidth(filters.lowpass(700.0)) < np.pi * FS  # its -3 dB point is below Nyquist


def test_wn_for_delay_warns_about_milliseconds():
    import warnings

    from imu_lab import UnitWarning

    with pytest.warns(UnitWarning, match=r"delay_s = 25 s .* is it in milliseconds\? .* delay_s = 0\.025"):
        assert frequency.wn_for_delay(25) == pytest.approx(0.08)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert frequency.wn_for_delay(0.025) == pytest.approx(80.0)
        assert frequency.wn_for_delay(1.0) == pytest.approx(2.0)


def test_bode_compare_draws_nyquist_in_black_not_in_the_zoh_colour():
    import matplotlib.pyplot as plt
    from matplotlib.colors import to_rgba

    cplt = lesson03.bode_compare(200.0, FS)
    for ax in cplt.axes.ravel():
        nyq = [ln for ln in ax.get_lines() if ln.get_label().startswith("_nyq")]
        zoh = [ln for ln in ax.get_lines() if ln.get_label() == "ZOH"]
        assert nyq and all(to_rgba(ln.get_color()) == to_rgba("k") for ln in nyq)
        assert zoh and all(to_rgba(ln.get_color()) != to_rgba(zoh[0].get_color()) for ln in nyq)
    plt.close(cplt.figure)


def test_show_cutoff_draws_the_measured_rate_wider_than_the_truth(course_p):
    import matplotlib.pyplot as plt

    rec, _ = course_p
    fig = lesson03.show_cutoff(lesson03.prepare(rec, axis=0), 50.0, with_phase=False)
    lines = fig.axes[-1].get_lines()
    raw, truth = lines[0], lines[1]
    assert truth.get_linestyle() == "--" and raw.get_linewidth() > 2 * truth.get_linewidth()
    plt.close(fig)


# --- lesson 03's helpers: poles, warping, the Tustin exercise ---------------------------
def test_poles_shows_the_critically_damped_double_pole_as_double():
    for wn in (1.0, 50.0, 2 * np.pi * 100):
        p = filters.poles(filters.lowpass(wn))
        assert p.dtype.kind == "f" and np.allclose(p, [-wn, -wn], rtol=1e-6)
    p = filters.poles(filters.lowpass(50.0, 0.5))  # a true complex pair stays complex
    assert np.allclose(sorted(p.imag), [-50 * np.sqrt(0.75), 50 * np.sqrt(0.75)])


def test_tustin_warp_maps_the_whole_axis_below_nyquist():
    w = np.geomspace(1e-2, 1e8, 50)
    d = frequency.tustin_warp(w, FS)
    assert np.all(np.diff(d) > 0) and np.all(d < np.pi * FS)
    assert d[0] == pytest.approx(w[0], rel=1e-8)
    Hd = filters.discretize(filters.lowpass(200.0), FS)
    for x in (50.0, 300.0, 600.0):  # H(z) at warp(x) equals H(s) at x
        assert frequency.response(Hd, frequency.tustin_warp(x, FS)) == pytest.approx(
            frequency.response(filters.lowpass(200.0), x), rel=1e-8)


def _tustin_by_hand(wn, zeta, dt, K_factor=2.0, normalise=True, sign=1.0):
    K = K_factor / dt
    a = np.array([K**2 + 2 * zeta * wn * K + wn**2, sign * 2 * (wn**2 - K**2), K**2 - 2 * zeta * wn * K + wn**2])
    b = wn**2 * np.array([1.0, 2.0, 1.0])
    return (b / a[0], a / a[0]) if normalise else (b, a)


@pytest.mark.parametrize("seed", range(40))
def test_the_tustin_exercise_passes_the_right_answer_and_fails_typical_slips_on_fresh_draws(seed, capsys):
    from imu_lab.lessons.selfcheck import function_verdict

    draws = lesson03.fresh_filters(rng=seed)
    assert len(draws) == 8 and all(0 < wn < 0.5 * np.pi / dt and 0.3 <= z <= 2 for wn, z, dt in draws)
    ok = function_verdict("t", _tustin_by_hand, lesson03.tustin_reference, draws, tol=1e-8)
    assert ok == "correct"
    for wrong in (lambda wn, z, dt: _tustin_by_hand(wn, z, dt, K_factor=1.0),  # K = 1/T
                  lambda wn, z, dt: _tustin_by_hand(wn, z, dt, normalise=False),  # a[0] left as it is
                  lambda wn, z, dt: _tustin_by_hand(wn, z, dt, sign=-1.0)):  # a1 with the wrong sign
        assert function_verdict("t", wrong, lesson03.tustin_reference, draws, tol=1e-8) == "not yet"
    assert lesson03.fresh_filters(rng=seed) == draws  # reproducible with a seed
    capsys.readouterr()


@pytest.mark.parametrize("seed", range(40))
def test_the_central_difference_exercise_passes_the_right_answer_and_fails_typical_slips(seed, capsys):
    from imu_lab.lessons.selfcheck import function_verdict

    draws = lesson04.fresh_rates(rng=seed)
    assert {x.ndim for x, _ in draws} == {1, 2}
    assert function_verdict("c", lambda x, fs: (x[2:] - x[:-2]) * fs / 2, lesson04.central_reference, draws,
                            tol=1e-6) == "correct"
    for wrong in (lambda x, fs: (x[2:] - x[:-2]) * fs,  # the chord over T, not 2T
                  lambda x, fs: (x[1:-1] - x[:-2]) * fs,  # the backward difference
                  lambda x, fs: np.diff(x, axis=0) * fs):  # N-1 rows
        assert function_verdict("c", wrong, lesson04.central_reference, draws, tol=1e-6) == "not yet"
    capsys.readouterr()


@pytest.mark.parametrize("seed", range(40))
def test_the_central_noise_gain_exercise_passes_the_derived_gain_and_fails_typical_slips(seed, capsys):
    from imu_lab.lessons.selfcheck import function_verdict

    draws = lesson04.fresh_sample_rates(rng=seed)
    assert len(draws) == 6 and all(20.0 <= fs <= 5000.0 for (fs,) in draws)
    assert lesson04.fresh_sample_rates(rng=seed) == draws  # reproducible with a seed
    assert function_verdict("g", lambda fs: fs / 2**0.5, lesson04.central_gain_reference, draws, tol=1e-6) == "correct"
    for wrong in (lambda fs: 2**0.5 * fs,  # the backward difference's gain
                  lambda fs: fs / 2,  # the weight, not the spread of two samples
                  lambda fs: fs / 2**0.5 / fs):  # per sample period
        assert function_verdict("g", wrong, lesson04.central_gain_reference, draws, tol=1e-6) == "not yet"
    x = np.random.default_rng(seed).standard_normal(200_000)  # the gain is the measured spread of white noise
    assert np.std(lesson04.central_reference(x, 100.0)) == pytest.approx(lesson04.central_gain_reference(100.0),
                                                                        rel=0.01)
    capsys.readouterr()


def test_the_central_difference_on_the_recording_prints_the_students_gain_not_the_answer(capsys):
    """Lesson 04's your-turn cell: the noise gain beside the measured noise is the student's own, never fs/sqrt 2."""
    from imu_lab import course_recording

    rec, part = lesson04.choose(course_recording())
    data = lesson04.pitch_rate(rec, part)
    capsys.readouterr()
    right = lesson04.central_reference
    for gain, said in ((None, "write my_central_gain"), (lambda fs: ..., "write my_central_gain"),
                       (lambda fs: [1.0, 2.0], "should return one number"),
                       (lambda fs: fs / 2**0.5, f"x sigma = {data.fs * data.noise_std / 2**0.5:.3f}")):
        lesson04.central_on_data(right, data, gain)
        out = capsys.readouterr().out
        assert said in out and "sqrt 2 =" not in out and "late" not in out, out
    lesson04.central_on_data(lambda x, fs: ..., data, lambda fs: fs)
    assert "write my_central in the exercise cell first" in capsys.readouterr().out


def test_lessons_03_and_04_choose_in_one_line_and_fall_back_without_a_gyroscope(capsys):
    from dataclasses import replace

    from imu_lab import course_recording

    course = course_recording()
    for module, axis in ((lesson03, 0), (lesson04, 1)):
        rec, part = module.choose(course)
        data = lesson03.roll_rate(rec, part) if module is lesson03 else lesson04.pitch_rate(rec, part)
        ref = lesson03.prepare(rec, motion=part.sweep, rest=part.rest, axis=axis)
        np.testing.assert_array_equal(data.gyr, ref.gyr)
    capsys.readouterr()
    rec, part = lesson04.choose(replace(course, gyr=None, name="no gyro"))
    out = capsys.readouterr().out
    assert "no gyroscope" in out and "lesson 04" in out and rec.gyr is not None
