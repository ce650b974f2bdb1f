
import allantools
import matplotlib

from imu_lab.lessons import lesson02

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from imu_lab import IMULabError, noise
from imu_lab.recordings.simulate import GyroSpec, gauss_markov, simulate_stationary


def white(n, density, fs, seed=0, k=None):
    shape = (n,) if k is None else (n, k)
    return np.random.default_rng(seed).standard_normal(shape) * density * np.sqrt(fs)


def flicker(n, fs, B, rng):
    """Rate noise with the two-sided PSD B^2 / (2 pi f), shaped in the frequency domain."""
    f = np.fft.rfftfreq(n, 1 / fs)
    S = np.zeros_like(f)
    S[1:] = B**2 / (2 * np.pi * f[1:])
    X = np.sqrt(n * fs * S / 2) * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size))
    return np.fft.irfft(X, n)


# --- Allan deviation ------------------------------------------------------------------------
def test_white_noise_follows_theory_within_5_percent():
    N, fs = 0.002, 100.0
    x = white(10**6, N, fs, seed=1)
    taus, adev = noise.allan_deviation(x, fs, taus=np.logspace(-2, np.log10(2.0), 15))
    np.testing.assert_allclose(adev, N / np.sqrt(taus), rtol=0.05)


def test_same_numbers_as_allantools():
    fs, n = 50.0, 200_000
    rng = np.random.default_rng(2)
    # white noise, a random-walk bias and a constant offset on three axes
    x = white(n, 0.01, fs, seed=3, k=3) + np.cumsum(rng.standard_normal((n, 3)), axis=0) * 1e-5 + [0.5, -2.0, 3.0]
    taus, adev = noise.allan_deviation(x, fs)
    assert adev.shape == (taus.size, 3) and taus.size > 40
    for j in range(3):
        t_ref, a_ref, _, _ = allantools.oadev(x[:, j], rate=fs, data_type="freq", taus=taus)
        np.testing.assert_allclose(t_ref, taus, rtol=1e-12)
        np.testing.assert_allclose(adev[:, j], a_ref, rtol=1e-9)


def test_a_constant_offset_changes_nothing():
    x = white(50_000, 0.01, 100.0, seed=4)
    _, a0 = noise.allan_deviation(x, 100.0)
    _, a1 = noise.allan_deviation(x + 123.0, 100.0)
    np.testing.assert_allclose(a1, a0, rtol=1e-9)


def test_reading_the_angle_random_walk():
    N, fs = 0.004, 200.0
    taus, adev = noise.allan_deviation(white(400_000, N, fs, seed=5), fs)
    assert noise.arw_from_allan(taus, adev) == pytest.approx(N, rel=0.02)
    assert noise.arw_from_allan(taus, adev, tau_range=(0.01, 0.1)) == pytest.approx(N, rel=0.02)


def test_reading_the_bias_instability_of_flicker_noise():
    fs, n, B, N = 100.0, 2**20, 1e-4, 1e-4
    rng = np.random.default_rng(6)
    x = flicker(n, fs, B, rng)
    taus, adev = noise.allan_deviation(x, fs)
    floor = np.median(adev[(taus > 0.1) & (taus < 100)])
    assert floor == pytest.approx(noise.FLICKER_FLOOR * B, rel=0.05)  # theory: 0.664 B
    y = x + white(n, N, fs, seed=7)
    taus, adev = noise.allan_deviation(y, fs)
    b_read, tau_min = noise.bias_instability_from_allan(taus, adev, tau_max=n / fs / 10)
    assert b_read == pytest.approx(B, rel=0.15)
    assert 1.0 < tau_min <= n / fs / 10
    assert noise.arw_from_allan(taus, adev) == pytest.approx(N, rel=0.05)


def test_gauss_markov_model_matches_the_simulated_process():
    fs, sigma, tc = 10.0, 1.0, 100.0
    x = gauss_markov(10**6, sigma, tc, fs, np.random.default_rng(0))
    taus, adev = noise.allan_deviation(x, fs, taus=np.logspace(0, 3, 13))
    measured = np.sqrt(np.mean(adev**2, axis=1))  # three axes, one curve
    np.testing.assert_allclose(measured, noise.allan_gauss_markov(taus, sigma, tc), rtol=0.08)
    # its asymptotes and its peak (about 0.62 sigma near 1.9 Tc)
    assert noise.allan_gauss_markov(1e-2, sigma, tc) == pytest.approx(sigma * np.sqrt(2 * 1e-4 / 3), rel=1e-3)
    assert noise.allan_gauss_markov(1e5, sigma, tc) == pytest.approx(sigma * np.sqrt(2 * tc / 1e5), rel=1e-2)
    grid = np.linspace(50, 500, 9001)
    curve = noise.allan_gauss_markov(grid, sigma, tc)
    assert curve.max() == pytest.approx(0.617, abs=0.002)
    assert grid[np.argmax(curve)] / tc == pytest.approx(1.89, abs=0.02)


def test_the_simulated_gyro_reads_its_datasheet_noise_density():
    spec = GyroSpec()
    rec = simulate_stationary(600.0, 100.0, seed=3, with_mag=False)
    taus, adev = noise.allan_deviation(rec.gyr, rec.fs)
    for j in range(3):
        assert noise.arw_from_allan(taus, adev[:, j]) == pytest.approx(spec.noise_density, rel=0.03)


def test_allan_inputs_are_checked():
    with pytest.raises(IMULabError, match="half the record"):
        noise.allan_deviation(np.zeros(100), 10.0, taus=[6.0])
    with pytest.raises(IMULabError, match="one row per sample"):
        noise.allan_deviation(np.zeros((3, 1000)), 10.0)
    with pytest.raises(IMULabError, match="positive"):
        noise.allan_deviation(np.zeros(100), 0.0)
    with pytest.raises(IMULabError, match="slope -1/2"):
        noise.arw_from_allan([1.0, 2.0, 4.0], [1.0, 1.0, 1.0])


# --- spectrum and amplitude -------------------------------------------------------------------
def test_psd_of_white_noise_reads_twice_the_density_squared():
    N, fs = 0.003, 200.0
    x = white(200_000, N, fs, seed=8, k=3)
    f, p = noise.psd(x, fs)
    assert p.shape == (f.size, 3) and f[-1] == pytest.approx(fs / 2)
    band = (f > 5) & (f < 90)
    np.testing.assert_allclose(np.mean(p[band], axis=0), 2 * N**2, rtol=0.03)
    np.testing.assert_allclose(noise.density_from_psd(f, p), N, rtol=0.03)
    # Parseval: the whole band holds the variance; below f_hi, a share f_hi / (fs / 2)
    np.testing.assert_allclose(noise.band_rms(f, p, fs / 2), x.std(axis=0), rtol=0.02)
    np.testing.assert_allclose(noise.band_rms(f, p, 20.0), np.sqrt(2 * N**2 * 20.0), rtol=0.05)


def test_peak_to_peak():
    x = np.array([[0.0, 1.0], [2.0, -1.0], [-0.5, 0.0]])
    np.testing.assert_allclose(noise.peak_to_peak(x), [2.5, 2.0])
    assert noise.peak_to_peak(np.array([3.0, -1.0, 2.0])) == pytest.approx(4.0)


def test_figures_build():
    fs = 100.0
    x = white(20_000, 0.002, fs, k=3)
    taus, adev = noise.allan_deviation(x, fs)
    f, p = noise.psd(x, fs)
    figs = [
        lesson02.show_allan(taus, adev, model=noise.allan_model(taus, 0.002, 1e-4, 10.0), arw=0.002,
                         bias_instability=1e-4, title="test"),
        lesson02.show_psd(f, p, density=noise.density_from_psd(f, p), title="test"),
    ]
    for fig in figs:
        assert isinstance(fig, plt.Figure)
        plt.close(fig)


def test_allan_deviation_warns_when_fs_looks_like_a_sample_period():
    import warnings

    from imu_lab import UnitWarning

    x = white(4000, 0.01, 200.0)
    with pytest.warns(UnitWarning, match=r"fs = 0\.005 Hz looks like a sample period.*fs = 1/T = 200 Hz"):
        taus, _ = noise.allan_deviation(x, 1 / 200.0)
    assert taus[0] == pytest.approx(200.0)  # what the student would otherwise get silently: taus of 200 s and up
    with pytest.warns(UnitWarning, match=r"looks like a sample period"):
        noise.psd(x, 0.5)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        noise.allan_deviation(x, 200.0)
        noise.allan_deviation(x, 1.0)  # 1 Hz is a rate, if a slow one


# --------------------------------------------------------------------------------------
# The non-overlapping Allan deviation (lesson 02b's exercise)
# --------------------------------------------------------------------------------------
def test_non_overlapping_allan_matches_allantools_and_theory():
    rng = np.random.default_rng(4)
    fs, n_dens = 100.0, 0.01
    x = n_dens * np.sqrt(fs) * rng.standard_normal(200_000)
    for m in (1, 10, 100, 1000):
        _, a_ref, _, _ = allantools.adev(x, rate=fs, data_type="freq", taus=[m / fs])
        assert noise.allan_nonoverlapping(x, m) == pytest.approx(a_ref[0], rel=1e-9)
        assert noise.allan_nonoverlapping(x, m) == pytest.approx(n_dens / np.sqrt(m / fs), rel=0.15)
    two = np.column_stack([x, 2 * x])
    one = noise.allan_nonoverlapping(x, 50)
    np.testing.assert_allclose(noise.allan_nonoverlapping(two, 50), [one, 2 * one])


def test_non_overlapping_allan_refuses_too_few_clusters():
    with pytest.raises(IMULabError, match="at least 2"):
        noise.allan_nonoverlapping(np.zeros(10), 6)
    with pytest.raises(IMULabError, match="whole number"):
        noise.allan_nonoverlapping(np.zeros(10), 2.5)


def _allan_no_half(y, m):  # a slip: the 1/2 forgotten
    k = len(y) // m
    return np.sqrt(np.mean(np.diff(y[: k * m].reshape(k, m).mean(axis=1)) ** 2))


def _allan_over_k(y, m):  # a slip: divided by K, not K - 1
    k = len(y) // m
    return np.sqrt(np.sum(np.diff(y[: k * m].reshape(k, m).mean(axis=1)) ** 2) / (2 * k))


@pytest.mark.parametrize("seed", range(30))
def test_the_allan_exercise_accepts_the_estimator_and_refuses_the_slips(seed):
    from imu_lab.lessons import lesson02
    from imu_lab.lessons.selfcheck import function_verdict

    fresh = lesson02.fresh_noise(rng=np.random.default_rng(seed))
    ok = lambda f: function_verdict("x", f, lesson02.allan_reference, fresh, tol=1e-9) == "correct"  # noqa: E731

    def mine(y, m):
        k = len(y) // m
        return np.sqrt(np.sum(np.diff(np.reshape(y[: k * m], (k, m)).mean(axis=1)) ** 2) / (2 * (k - 1)))

    assert ok(mine)
    for slip in (_allan_no_half, _allan_over_k, lambda y, m: noise.allan_deviation(y, 1.0, taus=[m])[1][0]):
        assert not ok(slip)
