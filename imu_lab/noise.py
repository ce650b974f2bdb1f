"""Characterising a gyro at rest: Allan deviation, spectrum, peak-to-peak noise (lesson 02).

Overlapping Allan deviation
---------------------------
Of rate samples ``y_k`` (rad/s) at ``fs``, with the angle ``theta_k = sum_{j<k} y_j / fs``
(``theta_0 = 0``) and clusters of ``m`` samples, ``tau = m / fs``::

    sigma^2(tau) = 1 / (2 tau^2 (M - 2m)) * sum_{k=0}^{M-2m-1} (theta_{k+2m} - 2 theta_{k+m} + theta_k)^2

with ``M = n + 1`` angle samples: half the mean square difference of consecutive
tau-averages of the rate, over every start ``k`` ("overlapping"; IEEE Std 952, NIST
SP 1065 eq. 11). The angle is one cumulative sum, so each tau costs a few vectorised
passes. The mean rate (a constant bias) is subtracted first; it does not change
``sigma``, since the second difference of a straight line is zero.

Reading the curve (log-log)
---------------------------
* slope -1/2: white rate noise, ``sigma(tau) = N / sqrt(tau)``. The **angle random
  walk** ``N`` (rad/s/sqrt(Hz) = rad/sqrt(s)) is the slope -1/2 line read at ``tau = 1 s``.
  In datasheet units ``N [deg/sqrt(h)] = 60 N [deg/s/sqrt(Hz)]``.
* the flat bottom: **bias instability** ``B = min(sigma) / 0.664``, with
  ``0.664 = sqrt(2 ln 2 / pi)`` the floor of flicker (1/f) rate noise.
* slope +1/2 beyond it: rate random walk (a wandering bias).

A first-order Gauss-Markov bias (std ``s``, correlation time ``Tc``, as in the
simulator) has no flat floor but a hump::

    sigma^2(tau) = (2 s^2 Tc / tau) (1 - Tc / (2 tau) (3 - 4 exp(-tau/Tc) + exp(-2 tau/Tc)))

rising like ``s sqrt(2 tau / (3 Tc))`` for ``tau << Tc`` and falling like
``s sqrt(2 Tc / tau)`` for ``tau >> Tc``.

Spectrum
--------
:func:`psd` is scipy's Welch estimate, one-sided. White noise of density ``N`` in the
convention above (per-sample std ``N sqrt(fs)``) reads a flat ``2 N^2``; that is,
``N`` is a two-sided density and the one-sided amplitude spectrum sits at
``sqrt(2) N``. :func:`density_from_psd` undoes the factor.

Units: rates in rad/s, tau and time in s, frequencies in Hz. A sample rate below 1 Hz
warns (:class:`~imu_lab.validate.UnitWarning`): it is more likely a sample period.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.signal import welch

from .validate import IMULabError, UnitWarning, finite, nonnegative, numbers, positive

#: The Allan-deviation floor of flicker rate noise per unit bias instability, sqrt(2 ln 2 / pi).
FLICKER_FLOOR = float(np.sqrt(2.0 * np.log(2.0) / np.pi))

_DPS = np.pi / 180.0
_MIN_WELCH = 8  # samples in the shortest Welch segment psd uses


def _samples(x, name: str = "x") -> tuple[np.ndarray, bool]:
    """(n, k) float columns and whether the input was 1-D."""
    a = numbers(x, name)
    if a.ndim == 1:
        a2, flat = a[:, None], True
    elif a.ndim == 2:
        a2, flat = a, False
        if a.shape[0] < a.shape[1]:
            raise IMULabError(
                f"{name} must have one row per sample, shape (n,) or (n, k); got {a.shape}: pass {name}.T"
            )
    else:
        raise IMULabError(f"{name} must have shape (n,) or (n, k); got {a.shape}")
    finite(a2, name)
    return a2, flat


def _positive(fs: float) -> float:
    """A sample rate (Hz); below 1 Hz it warns (:class:`UnitWarning`): it looks like a sample period (s)."""
    fs = positive(fs, "the sample rate fs", "Hz", "Pass the recording's rate, rec.fs")
    if fs < 1.0:
        warnings.warn(
            f"fs = {fs:g} Hz looks like a sample period (s), not a sample rate: an IMU samples at tens to thousands "
            f"of Hz. If so, pass the rate, fs = 1/T = {1.0 / fs:g} Hz (rec.fs). (A logger that really samples below "
            "1 Hz can ignore imu_lab.validate.UnitWarning.)",
            UnitWarning, stacklevel=3,
        )
    return fs


def _taus(taus) -> np.ndarray:
    t = finite(numbers(taus, "taus"), "taus")
    if np.any(t <= 0):
        raise IMULabError(f"taus must be positive cluster times (s); got {np.min(t):g}")
    return t


# --------------------------------------------------------------------------------------
# Allan deviation
# --------------------------------------------------------------------------------------
def cluster_sizes(n: int, per_decade: int = 10, max_fraction: float = 0.25) -> np.ndarray:
    """Log-spaced cluster sizes ``m`` (samples) from 1 to ``max_fraction * n``, about ``per_decade`` per decade.

    Beyond a quarter of the record the estimate rests on a handful of independent
    clusters and scatters by tens of percent.
    """
    max_fraction = positive(max_fraction, "max_fraction", "of the record")
    if max_fraction > 0.5:
        raise IMULabError(f"max_fraction must be at most 0.5 (2 clusters in the record); got {max_fraction:g}")
    m_max = int(max_fraction * n)
    if m_max < 1:
        raise IMULabError(
            f"{n} samples are too few for clusters of up to {max_fraction:g} of the record (not one whole sample); "
            f"record at least {int(np.ceil(1 / max_fraction))} samples, far more for a useful curve"
        )
    if not isinstance(per_decade, int | np.integer) or per_decade < 1:
        raise IMULabError(f"per_decade must be a whole number >= 1; got {per_decade!r}")
    count = max(2, int(np.ceil(per_decade * np.log10(max(m_max, 2)))) + 1)
    return np.unique(np.round(np.logspace(0.0, np.log10(m_max), count)).astype(int))


def allan_deviation(x, fs: float, taus=None, per_decade: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Overlapping Allan deviation of rate samples ``x`` ((n,) or (n, k), any unit) at ``fs`` (Hz).

    ``taus`` (s) are rounded to whole clusters ``m = round(tau fs)``, ``1 <= m <= n / 2``;
    by default log-spaced (:func:`cluster_sizes`). Returns ``(taus, adev)``: the taus
    actually used (s, (M,)) and the deviation in the unit of ``x``, shape (M,) or (M, k).
    See the module docstring for the formula.
    """
    a, flat = _samples(x)
    fs = _positive(fs)
    n = a.shape[0]
    if n < 3:
        raise IMULabError(f"the Allan deviation needs at least 3 samples; got {n}. Record for longer")
    if taus is None:
        m = cluster_sizes(n, per_decade)
    else:
        t = np.atleast_1d(_taus(taus))
        if t.size == 0:
            raise IMULabError("taus is empty; pass the cluster times (s), or None for a log-spaced set")
        m = np.unique(np.round(t * fs).astype(int))
        if m[0] < 1 or m[-1] > n // 2:
            fix = "drop the taus below one sample" if m[0] < 1 else "drop the longer taus or record for longer"
            raise IMULabError(
                f"taus must lie between one sample ({1 / fs:g} s) and half the record ({(n // 2) / fs:g} s), "
                f"so that at least 2 clusters fit; got {np.min(t):g} to {np.max(t):g} s: {fix}"
            )
    out = np.empty((m.size, a.shape[1]))
    for j in range(a.shape[1]):
        out[:, j] = _oadev_column(a[:, j], m)
    return m / fs, (out[:, 0] if flat else out)


def allan_nonoverlapping(x, m) -> float | np.ndarray:
    """Non-overlapping Allan deviation of rate samples ``x`` ((n,) or (n, k)) for clusters of ``m`` samples.

    Cut ``x`` into ``K = n // m`` back-to-back clusters (a partial one at the end is dropped),
    average each (``ybar_k``), then ``sigma^2 = sum_{k<K-1} (ybar_{k+1} - ybar_k)^2 / (2 (K - 1))``
    (IEEE Std 952; ``tau = m / fs``). Fewer clusters than :func:`allan_deviation` uses, so a
    noisier estimate of the same quantity. One number, or one per column.
    """
    a, flat = _samples(x)
    if not isinstance(m, int | np.integer) or isinstance(m, bool) or m < 1:
        raise IMULabError(f"m must be a whole number of samples per cluster, at least 1; got {m!r}")
    k = a.shape[0] // int(m)
    if k < 2:
        raise IMULabError(f"clusters of {m} samples: only {k} fit into {a.shape[0]} samples; at least 2 are needed")
    means = a[: k * m].reshape(k, m, -1).mean(axis=1)
    out = np.sqrt(np.sum(np.diff(means, axis=0) ** 2, axis=0) / (2.0 * (k - 1)))
    return float(out[0]) if flat else out


def _oadev_column(y: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Allan deviation of one column, in the unit of ``y``, at cluster sizes ``m``.

    With ``D_k = theta_{k+m} - theta_k`` (sums of m samples), the second difference is
    ``D_{k+m} - D_k`` and its sum of squares is ``|D[m:]|^2 + |D[:-m]|^2 - 2 D[m:].D[:-m]``:
    one subtraction and two dot products per tau. (np.einsum keeps the dot products on
    one core, which on a small machine is faster than a threaded BLAS.)
    """
    theta = np.empty(y.size + 1)
    theta[0] = 0.0
    np.cumsum(y - y.mean(), out=theta[1:])  # in units of y * samples; divided by m below
    big = theta.size
    buf = np.empty(big)
    var = np.empty(m.size)
    for i, mm in enumerate(m):
        d = buf[: big - mm]
        np.subtract(theta[mm:], theta[: big - mm], out=d)
        ss = np.einsum("i,i->", d, d)
        head, tail = d[:mm], d[-mm:]
        total = 2.0 * ss - np.einsum("i,i->", head, head) - np.einsum("i,i->", tail, tail)
        total -= 2.0 * np.einsum("i,i->", d[mm:], d[:-mm])
        var[i] = total / (2.0 * (big - 2 * mm) * float(mm) ** 2)
    return np.sqrt(np.maximum(var, 0.0))


def arw_from_allan(taus, adev, tau_range=None, slope_tol: float = 0.1) -> float:
    """Angle random walk ``N`` (unit of adev times sqrt(s)) from the slope -1/2 part of an Allan curve.

    ``N`` is the line ``sigma = N / sqrt(tau)`` read at ``tau = 1 s``, fitted over
    ``tau_range`` (s) or, by default, over the taus below the curve's minimum whose local
    log-log slope is within ``slope_tol`` of -1/2. The fit is a weighted mean of
    ``log(sigma sqrt(tau))`` with weights ``1 / tau``: an estimate at ``tau`` rests on
    about ``T / tau`` independent clusters, so short taus are the better determined.
    """
    taus, adev = _curve(taus, adev)
    if tau_range is not None:
        lo, hi = _tau_range(tau_range)
        sel = (taus >= lo) & (taus <= hi)
        if not sel.any():
            raise IMULabError(
                f"tau_range ({lo:g}, {hi:g}) s holds none of the curve's taus ({taus[0]:g} to {taus[-1]:g} s); "
                "choose a range inside them"
            )
    else:
        slope = np.gradient(np.log(adev), np.log(taus))
        sel = (np.abs(slope + 0.5) <= slope_tol) & (taus <= taus[np.argmin(adev)])
    if not sel.any():
        raise IMULabError(
            "no part of the Allan curve has slope -1/2 (white rate noise)"
            + ("" if tau_range is None else f" in tau_range {tau_range}")
            + "; pass tau_range=(t0, t1) to choose the taus to fit"
        )
    return float(np.exp(np.average(np.log(adev[sel] * np.sqrt(taus[sel])), weights=1.0 / taus[sel])))


def _tau_range(tau_range) -> tuple[float, float]:
    r = numbers(tau_range, "tau_range")
    if r.shape != (2,) or not np.all(np.isfinite(r)) or not 0 < r[0] < r[1]:
        raise IMULabError(f"tau_range must be (t0, t1) in s with 0 < t0 < t1; got {tau_range!r}")
    return float(r[0]), float(r[1])


def bias_instability_from_allan(taus, adev, tau_max: float | None = None) -> tuple[float, float]:
    """Bias instability ``B = min(sigma) / 0.664`` (unit of adev) and the tau (s) of that minimum.

    ``tau_max`` (s) limits the search: beyond about a tenth of the record the curve
    rests on fewer than ten independent clusters, and a low point there is chance.
    """
    taus, adev = _curve(taus, adev)
    if tau_max is not None:
        tau_max = positive(tau_max, "tau_max", "s", "A tenth of the record is a good limit")
    sel = np.ones(taus.size, bool) if tau_max is None else taus <= tau_max
    if not sel.any():
        raise IMULabError(f"no tau at or below tau_max = {tau_max:g} s (the curve starts at {taus[0]:g} s)")
    i = int(np.flatnonzero(sel)[np.argmin(adev[sel])])
    return float(adev[i] / FLICKER_FLOOR), float(taus[i])


def _curve(taus, adev) -> tuple[np.ndarray, np.ndarray]:
    taus = numbers(taus, "taus")
    adev = numbers(adev, "adev")
    if taus.ndim != 1 or adev.shape != taus.shape or taus.size < 3:
        hint = " (pick one axis: adev[:, 0])" if adev.ndim == 2 and adev.shape[0] == taus.size else ""
        raise IMULabError(
            f"taus and adev must be 1-D arrays of equal length (3 or more; one axis at a time); "
            f"got {taus.shape} and {adev.shape}{hint}"
        )
    finite(taus, "taus")
    finite(adev, "adev")
    if np.any(adev <= 0) or np.any(taus <= 0):
        raise IMULabError("taus and adev must be positive to be read on a log-log plot")
    if np.any(np.diff(taus) <= 0):
        raise IMULabError("taus must increase; pass the curve as allan_deviation returns it")
    return taus, adev


def allan_white(taus, noise_density: float) -> np.ndarray:
    """Allan deviation of white rate noise: ``N / sqrt(tau)``."""
    return _density(noise_density) / np.sqrt(_taus(taus))


def _density(noise_density) -> float:
    return nonnegative(noise_density, "noise_density", "rate unit/sqrt(Hz), e.g. rad/s/sqrt(Hz)")


def allan_gauss_markov(taus, sigma: float, corr_time: float) -> np.ndarray:
    """Allan deviation of a first-order Gauss-Markov rate (std ``sigma``, correlation time ``corr_time`` s)."""
    sigma = nonnegative(sigma, "sigma", "the bias's standard deviation, rate unit")
    corr_time = positive(corr_time, "corr_time", "s", "It is the bias's correlation time, e.g. 100")
    x = _taus(taus) / corr_time
    # inner = 1 - (3 - 4 e^-x + e^-2x) / (2x); its series x^2/3 - x^3/4 + 7x^4/60 where the difference cancels
    with np.errstate(divide="ignore", invalid="ignore"):
        exact = 1.0 - (-4.0 * np.expm1(-x) + np.expm1(-2.0 * x)) / (2.0 * x)
    inner = np.where(x < 1e-3, x * x * (1.0 / 3.0 - x / 4.0 + 7.0 * x * x / 60.0), exact)
    return sigma * np.sqrt(2.0 * inner / x)


def allan_model(taus, noise_density: float, bias_sigma: float = 0.0, bias_corr_time: float = 100.0) -> np.ndarray:
    """White noise plus a Gauss-Markov bias (the simulator's gyro), summed as variances."""
    white = allan_white(taus, noise_density)
    if nonnegative(bias_sigma, "bias_sigma", "rate unit") == 0:
        return white
    return np.hypot(white, allan_gauss_markov(taus, bias_sigma, bias_corr_time))


# --------------------------------------------------------------------------------------
# Spectrum and amplitude at rest
# --------------------------------------------------------------------------------------
def psd(x, fs: float, seconds: float = 10.0) -> tuple[np.ndarray, np.ndarray]:
    """One-sided Welch power spectral density of ``x`` ((n,) or (n, k)) at ``fs`` (Hz).

    ``scipy.signal.welch`` with Hann segments of ``seconds`` (capped at the record),
    half overlap, the mean removed. Returns ``(f, P)``: frequencies (Hz) and the density
    in unit^2/Hz, shape (F,) or (F, k).
    """
    a, flat = _samples(x)
    fs = _positive(fs)
    seconds = positive(seconds, "seconds", "s", "It is the length of one Welch segment")
    if a.shape[0] < _MIN_WELCH:
        raise IMULabError(f"the spectrum needs at least {_MIN_WELCH} samples for one Welch segment; got "
                          f"{a.shape[0]}. Record for longer")
    nperseg = int(min(a.shape[0], max(_MIN_WELCH, round(seconds * fs))))
    f, p = welch(a, fs=fs, nperseg=nperseg, axis=0, detrend="constant")
    return f, (p[:, 0] if flat else p)


def _spectrum(f, p) -> tuple[np.ndarray, np.ndarray]:
    f = finite(numbers(f, "f"), "f")
    p = finite(numbers(p, "p"), "p")
    if f.ndim != 1 or f.size < 2 or p.shape[:1] != f.shape:
        raise IMULabError(f"f must be 1-D (2 or more frequencies) and p must have one row per frequency; got "
                          f"{f.shape} and {p.shape}. Pass the two arrays psd returns")
    if np.any(p < 0):
        raise IMULabError("p is a power spectral density and cannot be negative; pass the P that psd returns")
    return f, p


def density_from_psd(f, p, band=None) -> np.ndarray:
    """White-noise density ``N`` (unit/sqrt(Hz), Allan convention) from a one-sided PSD: ``sqrt(median(P) / 2)``.

    The median over ``band`` (Hz; default from a tenth of the Nyquist frequency to 0.8 of
    it) is robust to a few peaks.
    """
    f, p = _spectrum(f, p)
    if band is not None:
        b = numbers(band, "band")
        if b.shape != (2,) or not np.all(np.isfinite(b)) or not b[0] < b[1]:
            raise IMULabError(f"band must be (f_lo, f_hi) in Hz with f_lo < f_hi; got {band!r}")
    lo, hi = band if band is not None else (0.1 * f[-1], 0.8 * f[-1])
    sel = (f >= lo) & (f <= hi)
    if not sel.any():
        raise IMULabError(f"no frequencies in the band {lo:g} to {hi:g} Hz (the spectrum spans 0 to {f[-1]:g} Hz)")
    return np.sqrt(np.median(p[sel], axis=0) / 2.0)


def band_rms(f, p, f_hi: float) -> np.ndarray:
    """The rms (unit) of the part of a signal below ``f_hi`` Hz: ``sqrt(integral_0^f_hi P df)``.

    What is left of the noise after an ideal low-pass at ``f_hi`` (a real filter leaves a
    little more); over the whole band it is the standard deviation.
    """
    f, p = _spectrum(f, p)
    f_hi = positive(f_hi, "f_hi", "Hz")
    sel = f <= f_hi
    if sel.sum() < 2:
        raise IMULabError(f"f_hi = {f_hi:g} Hz is below the spectrum's second frequency ({f[1]:g} Hz)")
    return np.sqrt(np.trapezoid(p[sel], f[sel], axis=0))


def peak_to_peak(x) -> np.ndarray:
    """Peak-to-peak amplitude ``max - min`` per column (unit of ``x``)."""
    a, flat = _samples(x)
    p2p = a.max(axis=0) - a.min(axis=0)
    return p2p[0] if flat else p2p
