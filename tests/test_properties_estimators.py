"""Property-based tests (hypothesis) of the estimators: integration, the complementary pair, the rate filter.

Runs are bounded (``max_examples`` 60, no deadline) and write no example database.
Rates stay within +/-35 rad/s (2000 deg/s, the full scale of a MEMS gyro): above that
the package warns that the numbers look like deg/s.
"""

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy import signal

from imu_lab import filters, frequency, gyro
from imu_lab import fusion as fu
from imu_lab.lessons import lesson07
from imu_lab.rotations import quat_from_rotvec, quat_multiply

PROPS = settings(max_examples=60, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])

RATE = st.floats(-35.0, 35.0)  # rad/s
FS = st.floats(1.0, 10_000.0)  # Hz
METHOD = st.sampled_from(["rectangle", "trapezoid"])


def sample_times(n: int, fs: float, jitter: float, t0: float) -> np.ndarray:
    """n time stamps at about fs Hz, each step off by up to +/- jitter of a period (seeded by n)."""
    steps = (1.0 + jitter * np.random.default_rng(n).uniform(-1.0, 1.0, n - 1)) / fs
    return t0 + np.concatenate([[0.0], np.cumsum(steps)])


# --- integrating a constant rate gives a linear angle -------------------------------------------------
@PROPS
@given(rate=RATE, fs=FS, n=st.integers(2, 500), jitter=st.floats(0.0, 0.9), t0=st.floats(-100.0, 100.0),
       angle0=st.floats(-10.0, 10.0), method=METHOD)
def test_a_constant_rate_integrates_to_a_straight_line(rate, fs, n, jitter, t0, angle0, method):
    t = sample_times(n, fs, jitter, t0)
    angle = gyro.integrate(np.full(n, rate), t, angle0=angle0, method=method)
    want = angle0 + rate * (t - t[0])
    scale = abs(angle0) + abs(rate) * (t[-1] - t[0]) + abs(rate) * abs(t0)
    np.testing.assert_allclose(angle, want, rtol=0, atol=1e-13 * n * max(scale, 1.0))


@PROPS
@given(rates=st.tuples(*[st.floats(-20.0, 20.0)] * 3), fs=FS, n=st.integers(2, 200), method=METHOD)
def test_columns_are_integrated_each_on_its_own(rates, fs, n, method):
    # the unit check looks at |w| over a row: 20 rad/s per axis keeps it under 35
    t = np.arange(n) / fs
    angle = gyro.integrate(np.tile(rates, (n, 1)), t, angle0=[1.0, -2.0, 0.5], method=method)
    np.testing.assert_allclose(angle, np.array([1.0, -2.0, 0.5]) + np.outer(t, rates), rtol=0,
                               atol=1e-13 * n * max(1.0, 35.0 * t[-1]))


# --- quaternion integration of a constant body rate is the closed-form rotation ----------------------
Q = st.tuples(*[st.floats(-1.0, 1.0)] * 4).filter(lambda v: np.linalg.norm(v) > 0.1)
BODY_RATE = st.tuples(*[st.floats(-20.0, 20.0)] * 3)  # |omega| up to 35 rad/s


@PROPS
@given(omega=BODY_RATE, q0=Q, fs=st.floats(10.0, 2000.0), n=st.integers(2, 400), jitter=st.floats(0.0, 0.9),
       method=METHOD)
def test_a_constant_body_rate_gives_the_closed_form_rotation(omega, q0, fs, n, jitter, method):
    """q(t) = q0 * exp(omega (t - t0) / 2), omega in the body frame (on the right), at any sample spacing.

    Steps of up to 3.5 rad (35 rad/s at 10 Hz) take the exact branch of the half-angle, small ones the series.
    """
    t = sample_times(n, fs, jitter, 0.0)
    w = np.tile(omega, (n, 1))
    q = gyro.integrate_quat(w, t, q0, method=method)
    q0 = np.array(q0) / np.linalg.norm(q0)  # integrate_quat keeps q0's sign (quat_normalize would make w >= 0)
    closed = quat_multiply(q0, quat_from_rotvec(np.outer(t - t[0], omega)))
    np.testing.assert_allclose(q, closed, rtol=0, atol=2e-14 * n + 1e-14)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, rtol=0, atol=2e-14 * n + 1e-14)


# --- the complementary pair sums to one --------------------------------------------------------------
TAU = st.floats(1e-2, 1e3)  # s


@PROPS
@given(tau=TAU, u=st.lists(st.floats(-4.0, 4.0), min_size=1, max_size=20))
def test_lp_plus_hp_is_one_at_any_frequency_for_any_tau(tau, u):
    omega = 10.0 ** np.array(u) / tau  # from 1e-4 to 1e4 times the crossover
    lp, hp = fu.pair(tau)
    total = lp(1j * omega) + hp(1j * omega)
    np.testing.assert_allclose(total, 1.0, rtol=0, atol=1e-12)
    r = lesson07.pair_response(tau, omega)
    np.testing.assert_allclose(r["sum"], 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r["sum_phase"], 0.0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(r["lp"] ** 2 + r["hp"] ** 2, 1.0, rtol=1e-12)  # first order: |LP|^2 + |HP|^2 = 1 too


@PROPS
@given(tau=TAU, fs=st.floats(10.0, 2000.0), method=st.sampled_from(["tustin", "zoh"]),
       u=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=20))
def test_the_discrete_pair_sums_to_one_up_to_nyquist(tau, fs, method, u):
    assume(1.0 / tau < np.pi * fs)
    lpd, hpd = fu.pair(tau, fs, method)
    z = np.exp(1j * np.pi * np.array(u))  # omega T from 0 to pi (Nyquist)
    # (a frequency drawn as tiny as 1e-300 underflows harmlessly inside python-control's evaluation)
    total = lpd(z, warn_infinite=False) + hpd(z, warn_infinite=False)
    np.testing.assert_allclose(total, 1.0, rtol=0, atol=1e-9)


@PROPS
@given(tau=st.floats(1e-2, 100.0), fs=st.floats(10.0, 2000.0), method=st.sampled_from(["tustin", "zoh"]),
       n=st.integers(2, 2000), seed=st.integers(0, 2**32 - 1))
def test_the_pair_sums_to_one_in_time_through_lfilter(tau, fs, method, n, seed):
    """LP x + HP x = x for any signal, sample by sample, from rest (the coefficients of the two add up)."""
    assume(1.0 / tau < np.pi * fs)
    x = np.random.default_rng(seed).standard_normal(n)
    c = fu.coefficients(tau, fs, method)
    (bl, al), (bh, ah) = c["lp"], c["hp"]
    np.testing.assert_allclose(al, ah, rtol=0, atol=1e-15)
    total = signal.lfilter(bl, al, x) + signal.lfilter(bh, ah, x)
    np.testing.assert_allclose(total, x, rtol=0, atol=1e-12 * max(1.0, tau * fs) * np.sqrt(n))


@PROPS
@given(tau=st.floats(1e-2, 100.0), fs=st.floats(10.0, 2000.0), angle0=st.floats(-3.0, 3.0), rate=RATE,
       n=st.integers(2, 2000))
def test_a_ramp_that_both_sensors_see_comes_through_unchanged(tau, fs, angle0, rate, n):
    """y = angle0 + omega t and a gyro reading omega: the linear filter gives y back exactly (LP + HP = 1)."""
    assume(1.0 / tau < np.pi * fs)
    t = np.arange(n) / fs
    y = angle0 + rate * t
    x = fu.linear(y, np.full(n, rate), fs, tau)
    np.testing.assert_allclose(x, y, rtol=0, atol=1e-11 * max(1.0, abs(rate) * t[-1]) * max(1.0, tau * fs))


# --- the low-pass discrete filter has DC gain 1 below Nyquist ----------------------------------------
@PROPS
@given(fs=st.floats(10.0, 5000.0), frac=st.floats(1e-3, 0.99), zeta=st.floats(0.1, 5.0),
       method=st.sampled_from(["tustin", "zoh"]), level=st.floats(-35.0, 35.0))
def test_the_discrete_low_pass_has_dc_gain_one_for_any_wn_below_nyquist(fs, frac, zeta, method, level):
    wn = frac * np.pi * fs  # from a thousandth of Nyquist to just below it
    Hd = filters.discretize(filters.lowpass(wn, zeta), fs, method)
    assert abs(frequency.response(Hd, 0.0) - 1.0) < 1e-8
    b, a = filters.coefficients(Hd)
    assert abs(np.sum(b) / np.sum(a) - 1.0) < 1e-8
    # a constant (a gyro bias) comes through unchanged from the first sample
    np.testing.assert_allclose(filters.apply(Hd, np.full(50, level)), level, rtol=1e-8, atol=1e-12)
