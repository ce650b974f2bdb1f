"""What a filter does to each frequency: magnitude, -3 dB bandwidth, phase lag, group delay, noise gain.

For the course's low-pass ``H(s) = wn^2 / (s^2 + 2 zeta wn s + wn^2)`` (:mod:`imu_lab.filters`),
with ``u = w / wn``:

* magnitude ``|H(jw)| = 1 / sqrt((1 - u^2)^2 + (2 zeta u)^2)``; the -3 dB bandwidth, where
  ``|H| = 1/sqrt(2)``, is ``wb = wn sqrt(1 - 2 zeta^2 + sqrt((1 - 2 zeta^2)^2 + 1))``,
  which is ``wn sqrt(sqrt(2) - 1) = 0.6436 wn`` for ``zeta = 1``;
* phase ``arg H(jw) = -atan2(2 zeta u, 1 - u^2)`` (a lag, from 0 to -180 deg);
* group delay ``tau(w) = -d arg H / dw = (2 zeta / wn) (1 + u^2) / ((1 - u^2)^2 + (2 zeta u)^2)``,
  which is ``2 zeta / wn`` at low frequency: a slow signal comes out late by that much.

Raising ``wn`` lets more noise through; lowering it delays the signal more. For white
noise of standard deviation ``sigma`` per sample at ``fs`` Hz the filter leaves
``sigma sqrt(wn / (4 zeta fs))`` (from the integral of ``|H|^2``), so residual noise
fraction ``r`` and low-frequency delay ``tau`` obey ``r^2 tau = 1 / (2 fs)`` whatever
``wn`` and ``zeta``: halving the noise costs four times the delay.

Every function takes a python-control system, continuous or discretised
(:func:`imu_lab.filters.discretize`); for a discrete one, frequencies run up to Nyquist
(``pi fs`` rad/s). :func:`measured_delay` reads the delay off a signal and its filtered copy.

Units: frequencies rad/s, delays s, sample rates Hz.
"""

from __future__ import annotations

import control as ct
import numpy as np
from scipy import linalg, optimize, signal

from .filters import _discrete, _fs, _is_discrete, _num, _nyquist, _positive, _siso, _wn_zeta, natural_frequency
from .validate import IMULabError, finite, numbers


# --------------------------------------------------------------------------------------
# Frequency-domain numbers
# --------------------------------------------------------------------------------------
def _omega(omega, sys) -> np.ndarray:
    w = numbers(omega, "omega")
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        raise IMULabError("omega must be finite frequencies >= 0 in rad/s")
    if _is_discrete(sys) and np.any(w > _nyquist(sys.dt) * (1 + 1e-12)):
        raise IMULabError(
            f"a discrete system (dt = {sys.dt:g} s) has a response only up to Nyquist, "
            f"{_nyquist(sys.dt):.1f} rad/s; got omega up to {w.max():.1f} rad/s"
        )
    return w


def response(sys, omega) -> np.ndarray:
    """The complex frequency response at ``omega`` (rad/s): ``H(j omega)``, or ``H(exp(j omega dt))``."""
    _siso(sys)
    w = _omega(omega, sys)
    x = np.exp(1j * w * sys.dt) if _is_discrete(sys) else 1j * w
    return np.asarray(sys(x), dtype=complex)


def _dc_gain(sys) -> float:
    return float(abs(response(sys, 0.0)))


def bandwidth(sys) -> float:
    """The -3 dB bandwidth (rad/s): the first frequency where ``|H| = |H(0)| / sqrt(2)``.

    Works for continuous and discrete systems (a discrete one is searched up to Nyquist).
    Found by root finding (``scipy.optimize.brentq``) on the magnitude, so it is exact
    to about 1e-10 relative. (python-control 0.10's ``bandwidth()`` uses a drop of
    3.000 dB rather than ``1/sqrt(2)`` = 3.0103 dB, and on a discrete system it evaluates
    H above Nyquist and fails.)
    """
    _siso(sys)
    dc = _dc_gain(sys)
    if not np.isfinite(dc) or dc == 0:
        raise IMULabError(
            f"the -3 dB bandwidth is defined for a low-pass with a finite, non-zero DC gain; this system's is {dc:g} "
            "(a differentiator has 0: use the bandwidth of its low-pass H instead)"
        )
    target = dc / np.sqrt(2.0)
    if _is_discrete(sys):
        top = _nyquist(sys.dt)
        grid = np.geomspace(top * 1e-7, top, 4000)
    else:
        scale = max(natural_frequency(sys), 1e-12)
        grid = np.geomspace(scale * 1e-7, scale * 1e7, 8000)
    f = np.abs(response(sys, grid)) - target
    below = np.flatnonzero(f < 0)
    if below.size == 0:
        where = f"up to Nyquist ({grid[-1]:.1f} rad/s)" if _is_discrete(sys) else "at any frequency"
        raise IMULabError(f"the magnitude never drops to 1/sqrt(2) of its DC value {where}; no -3 dB point")
    k = int(below[0])
    if k == 0:
        raise IMULabError("the magnitude is already below 1/sqrt(2) of its DC value at the lowest frequency searched")

    def excess(w):
        return abs(response(sys, w)) - target

    return float(optimize.brentq(excess, grid[k - 1], grid[k], xtol=1e-12, rtol=1e-13))


def bandwidth_theory(wn: float, zeta: float = 1.0) -> float:
    """The -3 dB bandwidth of the continuous ``H`` (rad/s): ``wn sqrt(1 - 2 zeta^2 + sqrt((1 - 2 zeta^2)^2 + 1))``."""
    wn, zeta = _wn_zeta(wn, zeta)
    c = 1.0 - 2.0 * zeta**2
    return float(wn * np.sqrt(c + np.sqrt(c**2 + 1.0)))


def phase(sys, omega) -> np.ndarray:
    """The phase of ``sys`` (rad) at ``omega`` (rad/s), unwrapped along frequency from near 0.

    Scalar in, scalar out. Continuous and discrete systems.
    """
    _siso(sys)
    w = _omega(omega, sys)
    top = max(float(np.max(w)), 1e-9)
    grid = np.geomspace(top * 1e-7, top, 4000)
    allw = np.concatenate([grid, np.atleast_1d(w).ravel()])
    order = np.argsort(allw, kind="stable")
    ph = np.empty_like(allw)
    ph[order] = np.unwrap(np.angle(response(sys, allw[order])))
    out = ph[grid.size:].reshape(np.shape(w))
    return float(out) if out.ndim == 0 else out


def phase_lag(sys, omega) -> np.ndarray:
    """The phase lag (rad) at ``omega`` (rad/s): ``-arg H``; positive when the output lags."""
    return -phase(sys, omega)


def _delay_terms(poly, x: np.ndarray, discrete: bool, dt: float) -> tuple[np.ndarray, float]:
    """The group-delay term of one polynomial P at the points x: ``Re(P'/P)`` (s-plane) or ``T Re(z P'/P)`` (z).

    A root on the imaginary axis (continuous) or on the unit circle (discrete) would
    divide by zero at its own frequency. Its term is a constant elsewhere (0, or T/2 for
    a unit-circle root), so such roots are taken out and their constant returned apart.
    """
    poly = np.trim_zeros(np.asarray(poly, dtype=float), "f")
    roots = np.roots(poly) if poly.size > 1 else np.array([])
    if discrete:
        on = np.abs(np.abs(roots) - 1.0) < 1e-6
    else:
        on = np.abs(roots.real) < 1e-9 * max(1.0, float(np.max(np.abs(roots), initial=1.0)))
    kept = poly[0] * np.atleast_1d(np.poly(roots[~on]).real) if on.any() else poly
    p = np.polyval(kept, x)
    dp = np.polyval(np.polyder(kept), x) if kept.size > 1 else np.zeros_like(x)
    if discrete:
        return dt * (x * dp / p).real, 0.5 * dt * int(on.sum())
    return (dp / p).real, 0.0


def group_delay(sys, omega) -> np.ndarray:
    """The group delay ``tau = -d(arg H)/d omega`` (s) at ``omega`` (rad/s); scalar in, scalar out.

    Exact, from the polynomials: ``tau = Re(D'/D - N'/N)`` at ``s = j omega`` (continuous),
    ``tau = T Re(z (D'/D - N'/N))`` at ``z = exp(j omega T)`` (discrete, derivatives in z).
    """
    _siso(sys)
    w = _omega(omega, sys)
    num, den = ct.tfdata(sys)
    discrete = _is_discrete(sys)
    dt = float(sys.dt) if discrete else 0.0
    x = np.exp(1j * w * dt) if discrete else 1j * w
    x = np.atleast_1d(x)
    tn, cn = _delay_terms(num[0][0], x, discrete, dt)
    td, cd = _delay_terms(den[0][0], x, discrete, dt)
    tau = (td + cd) - (tn + cn)
    if not np.all(np.isfinite(tau)):
        raise IMULabError("the group delay is undefined at a frequency where the system has a pole; "
                          "evaluate it away from there")
    tau = tau.reshape(np.shape(w))
    return float(tau) if tau.ndim == 0 else tau


def group_delay_theory(wn: float, zeta: float = 1.0, omega=0.0) -> np.ndarray:
    """Group delay of the continuous ``H`` (s), with ``u = omega / wn``::

        tau = (2 zeta / wn) (1 + u^2) / ((1 - u^2)^2 + (2 zeta u)^2)
    """
    wn, zeta = _wn_zeta(wn, zeta)
    u = np.asarray(omega, dtype=float) / wn
    tau = (2.0 * zeta / wn) * (1.0 + u**2) / ((1.0 - u**2) ** 2 + (2.0 * zeta * u) ** 2)
    return float(tau) if tau.ndim == 0 else tau


def wn_for_delay(delay_s: float, zeta: float = 1.0) -> float:
    """The ``wn`` (rad/s) whose low-frequency group delay ``2 zeta / wn`` is ``delay_s`` (s).

    Exact for the continuous ``H`` and for its Tustin discretisation (ZOH adds about T/2).
    A delay budget is met by any ``wn`` at or above this one; this one filters the most.
    A delay above 1 s warns (:class:`~imu_lab.validate.UnitWarning`): milliseconds passed for seconds?
    """
    import warnings

    from .validate import UnitWarning

    d = _positive(delay_s, "delay_s", "s", "Pass the delay budget in seconds, for example 0.025.")
    z = _positive(zeta, "zeta", "damping ratio", "Use 1 for the course's critically damped filter.")
    if d > 1.0:
        warnings.warn(f"delay_s = {d:g} s is a long delay for a rate filter (it gives wn = {_num(2.0 * z / d)} "
                      f"rad/s): is it in milliseconds? The delay is in seconds: {d:g} ms is delay_s = {d / 1e3:g}. "
                      "(If you mean seconds, ignore imu_lab.validate.UnitWarning.)", UnitWarning, stacklevel=2)
    return 2.0 * z / d


def noise_gain(sysd) -> float:
    """Output std per unit input std for white noise through the discrete ``sysd``: its H2 norm.

    ``sqrt(sum h[n]^2)`` over the impulse response, computed exactly from the state space
    (``P = A P A^T + B B^T``, gain^2 = ``C P C^T + D^2``). 1 means the noise passes
    unchanged; the backward difference has ``sqrt(2) fs``.
    """
    _discrete(sysd, "sysd")
    sys = ct.ss(sysd)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    if A.size and np.max(np.abs(np.linalg.eigvals(A))) >= 1:
        raise IMULabError("sysd is not stable (a pole on or outside the unit circle); its noise gain is infinite")
    g2 = float(D[0, 0] ** 2)
    if A.size:
        P = linalg.solve_discrete_lyapunov(A, B @ B.T)
        g2 += float((C @ P @ C.T)[0, 0])
    return float(np.sqrt(g2))


def noise_gain_theory(wn: float, fs: float, zeta: float = 1.0, derivative: bool = False) -> float:
    """White-noise gain of the continuous filter sampled at ``fs`` (valid for ``wn`` << ``pi fs``).

    ``sqrt(wn / (4 zeta fs))`` for ``H``; ``sqrt(wn^3 / (4 zeta fs))`` (per second) for ``s H``.
    """
    wn, zeta = _wn_zeta(wn, zeta)
    fs = _fs(fs)
    return float(np.sqrt(wn ** (3 if derivative else 1) / (4.0 * zeta * fs)))


# --------------------------------------------------------------------------------------
# Numbers from data
# --------------------------------------------------------------------------------------
def measured_delay(x, y, fs: float, max_lag_s: float = 1.0) -> float:
    """How late ``y`` is relative to ``x`` (s): the shift that makes them agree best (least squares).

    Both 1-D, same length, sampled at ``fs`` Hz. For each lag ``L`` from ``-m`` to ``m``
    samples (``m = max_lag_s fs``) the middle of ``x``, ``x[m : n - m]``, is compared with
    ``y[m + L : n - m + L]``: pieces of the same length for every lag, each with its own mean
    removed. The lag with the smallest sum of squared differences wins (the peak of the
    cross-correlation over those equal overlaps, less their energies), refined between samples
    with a parabola. (The peak of a "full" cross-correlation would weigh short overlaps at
    large lags less, which pulls it towards 0 on a slow, non-stationary rate.) On a slow
    signal this is the filter's low-frequency group delay; on white noise it is the time of the
    impulse response's peak (``1/wn`` for ``zeta = 1``), not the group delay.
    Raises :class:`IMULabError` when ``max_lag_s`` leaves (almost) nothing to compare, or when
    the best lag lies at the edge of the search (the true delay may be longer).
    """
    x = numbers(x, "x")
    y = numbers(y, "y")
    if x.ndim != 1 or y.shape != x.shape:
        raise IMULabError(f"x and y must be 1-D and of the same length; got {x.shape} and {y.shape} (pick one axis)")
    finite(x, "x")
    finite(y, "y")
    fs = _fs(fs)
    if np.ptp(x) == 0 or np.ptp(y) == 0:
        raise IMULabError("x or y is constant; a delay cannot be read from a signal that does not change")
    max_lag_s = _positive(max_lag_s, "max_lag_s", "s", "It is the longest delay searched for, e.g. 0.5")
    m = int(round(max_lag_s * fs))
    if m < 1:
        raise IMULabError(f"max_lag_s = {max_lag_s:g} s is shorter than one sample (1/fs = {1 / fs:g} s); "
                          "pass the longest delay you expect, e.g. 0.5")
    if m >= x.size:
        raise IMULabError(
            f"max_lag_s = {max_lag_s:g} s is as long as the signal or longer ({x.size} samples = {x.size / fs:g} s "
            f"at {fs:g} Hz): lags that long leave no overlap to compare. Pass a max_lag_s below "
            f"{x.size / (2 * fs):g} s (half the signal) or a longer stretch"
        )
    if x.size - 2 * m < 8:
        raise IMULabError(
            f"max_lag_s = {max_lag_s:g} s leaves fewer than 8 samples to compare at each lag (the signal has "
            f"{x.size} samples = {x.size / fs:g} s at {fs:g} Hz, and 2 max_lag_s of it go to the shifts). Pass a "
            f"max_lag_s of at most {_num(x.size / (4 * fs))} s (a quarter of the signal) or a longer stretch"
        )
    xc = x[m : x.size - m]
    n = xc.size
    xc = xc - xc.mean()
    # sums of y and y^2 over the windows y[j : j + n], j = 0 .. 2m (lag j - m), from running sums
    c1 = np.concatenate([[0.0], np.cumsum(y)])
    c2 = np.concatenate([[0.0], np.cumsum(y * y)])
    j = np.arange(2 * m + 1)
    sy, syy = c1[j + n] - c1[j], c2[j + n] - c2[j]
    sxy = signal.correlate(y, xc, mode="valid", method="fft")  # sum of y[j + k] xc[k] over k, for each j
    sse = (syy - sy**2 / n) + float(xc @ xc) - 2.0 * sxy
    k = int(np.argmin(sse))
    if k == 0 or k == sse.size - 1:
        raise IMULabError(
            f"the cross-correlation peaks at the edge of the search (lag {(k - m) / fs:+g} s, "
            f"max_lag_s = {max_lag_s:g} s): the delay may be longer still. Pass a larger max_lag_s, "
            "or check that y is x delayed"
        )
    c0, c1_, c2_ = sse[k - 1], sse[k], sse[k + 1]
    den = c0 - 2 * c1_ + c2_
    shift = 0.5 * (c0 - c2_) / den if den > 0 else 0.0
    return float((k - m + shift) / fs)


def tustin_warp(omega, fs: float) -> np.ndarray:
    """Where Tustin's ``H(z)`` shows the continuous response at ``omega`` (rad/s): ``(2/T) atan(omega T / 2)``.

    Tustin substitutes ``s = (2/T) (z - 1) / (z + 1)``; on the unit circle ``z = exp(j w T)``
    that is ``s = j (2/T) tan(w T / 2)``, so the discrete response at ``w`` equals the
    continuous one at ``(2/T) tan(w T / 2)``. This function is the inverse map: the whole
    continuous axis 0 .. infinity lands on 0 .. Nyquist (``pi fs``), little changed where
    ``omega T`` is small, ever more squeezed towards Nyquist. Scalar in, scalar out.
    """
    fs = _fs(fs)
    w = np.asarray(numbers(omega, "omega"), dtype=float)
    out = 2.0 * fs * np.arctan(w / (2.0 * fs))
    return float(out) if out.ndim == 0 else out


def wn_for_bandwidth(bandwidth_rad_s: float, zeta: float = 1.0) -> float:
    """The ``wn`` (rad/s) whose continuous ``H`` has the given -3 dB bandwidth (rad/s)."""
    bw = _positive(bandwidth_rad_s, "bandwidth", "rad/s", "Pass the -3 dB frequency you want.")
    return bw / bandwidth_theory(1.0, zeta)
