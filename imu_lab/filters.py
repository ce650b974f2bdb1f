"""Filtering gyro rates, and angular acceleration from them (lessons 03 and 04).

The low-pass filter
-------------------
The course's rate filter is a second-order low-pass, critically damped by default
(``zeta = 1``)::

    H(s) = wn^2 / (s^2 + 2 zeta wn s + wn^2)          wn in rad/s, zeta > 0

(the course prints the denominator without the ``s`` of ``2 zeta wn s``; this is the
intended form). Its DC gain is 1: a constant rate (and a constant gyro bias) passes
unchanged. With ``u = w / wn``:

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

The band-limited differentiator
-------------------------------
Angular acceleration (rad/s^2) is the derivative of the body rates. A raw difference
amplifies noise in proportion to frequency (``|s| = w``, without bound). Passing the
derivative through the same low-pass gives ``D(s) = s H(s) = wn^2 s / (s^2 + 2 zeta wn s
+ wn^2)``: it differentiates below ``wn`` (``D(jw) ~ jw``, with the same delay ``2 zeta /
wn``) and rolls off above it. Its white-noise gain is about ``sqrt(wn^3 / (4 zeta fs))``
(the Tustin filter's is smaller when ``wn T`` is not small), against ``sqrt(2) fs`` for the
backward difference ``(x[n] - x[n-1]) fs``.

Body rates p, q, r are taken in the body frame (:mod:`imu_lab.conventions`); their time
derivative is the angular acceleration in body axes (the frame's own rotation adds
``omega x omega = 0``).

Discrete time
-------------
A recording is sampled at ``fs`` Hz (period ``T = 1/fs``; an ``fs`` below 1 Hz is refused
as a period passed for a rate); the filter that runs on it is the discretised ``H(z)``
(python-control ``sample_system``):

* Tustin (bilinear), ``s <- (2/T) (z - 1) / (z + 1)``: keeps stability and the DC gain and
  maps the whole frequency axis onto 0 .. Nyquist (``pi fs`` rad/s), so frequencies are
  warped, ``w_d = (2/T) atan(w T / 2)``. With ``prewarp`` = ``w0`` the response at ``w0`` is
  exact.
* zero-order hold (ZOH): exact for a piecewise-constant input; adds about ``T/2`` of delay.

A discrete filter needs ``wn < pi fs`` (below Nyquist). It is run with
``scipy.signal.lfilter`` on its coefficients (:func:`apply`), all axes at once: that is
causal, as a filter running on the sensor would be. :func:`apply_zero_phase_acausal`
(``filtfilt``) runs it forwards and backwards: no delay, but it needs the future samples,
so it cannot run live.

Units: rates rad/s, frequencies rad/s (``wn``, ``omega``, bandwidths) except sample rates
``fs`` and spectra, in Hz; delays in s. Signals are arrays of shape (N,) or (N, 3), one
row per sample.
"""

from __future__ import annotations

import control as ct
import numpy as np
from scipy import linalg, optimize, signal

from .validate import IMULabError, finite, numbers, positive

_METHODS = {"tustin": "tustin", "bilinear": "tustin", "zoh": "zoh"}


# --------------------------------------------------------------------------------------
# Checks
# --------------------------------------------------------------------------------------
def _plain(value):
    """A numpy scalar as a Python number, so that a message shows ``0.0``, not ``np.float64(0.0)``."""
    return value.item() if isinstance(value, np.generic | np.ndarray) and np.ndim(value) == 0 else value


def _num(x: float) -> str:
    """A number for a message: whole units from 100 up, three significant digits below (no exponent)."""
    return f"{x:.0f}" if abs(x) >= 100 else f"{x:.3g}"


def _positive(value, name: str, unit: str, fix: str) -> float:
    return positive(_plain(value), name, unit, fix)


def _fs(fs) -> float:
    """A sample rate in Hz; below 1 Hz it is refused, as it looks like a sample period (s)."""
    fs = _positive(fs, "fs", "Hz", "Pass the recording's sample rate, rec.fs.")
    if fs < 1.0:
        raise IMULabError(f"fs = {fs:g} Hz looks like a sample period (s), not a sample rate: an IMU samples at "
                          f"tens to thousands of Hz. Pass the rate, fs = 1/T = {1.0 / fs:g} Hz (rec.fs)")
    return fs


def _wn_zeta(wn, zeta) -> tuple[float, float]:
    wn = _positive(wn, "wn", "rad/s", "It is the filter's natural frequency, for example 50.")
    zeta = _positive(zeta, "zeta", "damping ratio", "Use 1 for the course's critically damped filter.")
    return wn, zeta


def _siso(sys, name: str = "sys") -> None:
    if not isinstance(sys, ct.TransferFunction | ct.StateSpace):
        raise IMULabError(
            f"{name} must be a python-control system (control.tf or control.ss); got {type(sys).__name__}"
        )
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise IMULabError(f"{name} must have one input and one output; got {sys.ninputs} x {sys.noutputs}")
    if sys.dt is True:
        raise IMULabError(f"{name} is discrete but has no sampling period (dt=True); make it with dt = 1/fs")


def _is_discrete(sys) -> bool:
    return bool(sys.dt) and sys.dt is not True


def _discrete(sys, name: str = "sys") -> float:
    _siso(sys, name)
    if not _is_discrete(sys):
        raise IMULabError(
            f"{name} is a continuous-time system; discretise it first with discretize({name}, fs) "
            "at the recording's sample rate"
        )
    return float(sys.dt)


def _signal(x, name: str = "x") -> np.ndarray:
    a = numbers(x, name)
    if a.ndim == 2 and a.shape[0] == 3 and a.shape[1] != 3:
        raise IMULabError(f"{name} must have shape (N,) or (N, 3), one row per sample; got {a.shape}. "
                          f"It looks transposed: pass {name}.T")
    if not (a.ndim == 1 or (a.ndim == 2 and a.shape[1] == 3)):
        raise IMULabError(f"{name} must have shape (N,) or (N, 3), one row per sample; got {a.shape}")
    if a.shape[0] < 2:
        raise IMULabError(f"{name} needs at least 2 samples; got {a.shape[0]}")
    return finite(a, name)


def _nyquist(dt: float) -> float:
    return np.pi / dt


# --------------------------------------------------------------------------------------
# Design
# --------------------------------------------------------------------------------------
def lowpass(wn: float, zeta: float = 1.0) -> ct.TransferFunction:
    """The rate filter ``H(s) = wn^2 / (s^2 + 2 zeta wn s + wn^2)`` (wn in rad/s), DC gain 1."""
    wn, zeta = _wn_zeta(wn, zeta)
    return ct.tf([wn**2], [1.0, 2.0 * zeta * wn, wn**2])


def differentiator(wn: float, zeta: float = 1.0) -> ct.TransferFunction:
    """The band-limited differentiator ``s H(s) = wn^2 s / (s^2 + 2 zeta wn s + wn^2)``.

    Applied to a rate (rad/s) it gives an angular acceleration (rad/s^2).
    """
    wn, zeta = _wn_zeta(wn, zeta)
    return ct.tf([wn**2, 0.0], [1.0, 2.0 * zeta * wn, wn**2])


def backward_difference(fs: float) -> ct.TransferFunction:
    """The raw finite difference ``y[n] = (x[n] - x[n-1]) fs`` as a discrete system, ``(z - 1) / (T z)``."""
    fs = _fs(fs)
    return ct.tf([fs, -fs], [1.0, 0.0], 1.0 / fs)


def natural_frequency(sys) -> float:
    """The natural frequency of a continuous system, rad/s: the geometric mean of its poles' magnitudes.

    For the course's filters (:func:`lowpass`, :func:`differentiator`) it is ``wn``.
    """
    _siso(sys)
    den = np.trim_zeros(np.asarray(ct.tfdata(sys)[1][0][0], dtype=float), "f")
    order = den.size - 1
    if order < 1:
        return 0.0
    return float(abs(den[-1] / den[0]) ** (1.0 / order))


def discretize(sys, fs: float, method: str = "tustin", prewarp: float | None = None) -> ct.TransferFunction:
    """The continuous filter ``sys`` in discrete time at ``fs`` Hz (python-control ``sample_system``).

    ``method``: ``"tustin"`` (bilinear; ``prewarp`` in rad/s makes the response exact at that
    frequency) or ``"zoh"`` (zero-order hold). The filter's natural frequency must be
    below Nyquist, ``pi fs`` rad/s.
    """
    _siso(sys)
    if _is_discrete(sys):
        raise IMULabError(f"sys is already discrete (dt = {sys.dt} s); pass the continuous filter")
    fs = _fs(fs)
    num, den = (np.trim_zeros(np.asarray(c[0][0], dtype=float), "f") for c in ct.tfdata(sys))
    if num.size > den.size:
        raise IMULabError("sys is improper (more zeros than poles, like s alone) and cannot run on samples; "
                          "use differentiator(wn) for s H(s), or backward_difference(fs) for a raw difference")
    key = str(method).lower()
    if key not in _METHODS:
        raise IMULabError(f"method must be 'tustin' or 'zoh'; got {method!r}")
    nyq = _nyquist(1.0 / fs)
    wn = natural_frequency(sys)
    if wn >= nyq:
        raise IMULabError(
            f"the filter's natural frequency {wn:.1f} rad/s is at or above the Nyquist frequency "
            f"pi*fs = {nyq:.1f} rad/s (fs/2 = {fs / 2:g} Hz) at fs = {fs:g} Hz: a filter whose natural "
            f"frequency lies there cannot be represented faithfully in discrete time. Lower wn below "
            f"{_num(nyq)} rad/s (well below, for a faithful response) or sample "
            f"faster than wn/pi = {_num(wn / np.pi)} Hz"
        )
    kwargs = {}
    if prewarp is not None:
        if _METHODS[key] != "tustin":
            raise IMULabError("prewarp applies to the Tustin method only; drop it or use method='tustin'")
        w0 = _positive(prewarp, "prewarp", "rad/s", "It is the frequency where the response is kept exact.")
        if w0 >= nyq:
            raise IMULabError(f"prewarp = {w0:g} rad/s is at or above the Nyquist frequency pi*fs = {nyq:.1f} rad/s, "
                              "where Tustin's warping has no match; choose a lower one, such as the filter's wn")
        kwargs["prewarp_frequency"] = w0
    return ct.sample_system(sys, 1.0 / fs, method=_METHODS[key], **kwargs)


def coefficients(sysd) -> tuple[np.ndarray, np.ndarray]:
    """The ``(b, a)`` of a discrete system for ``scipy.signal.lfilter``, with ``a[0] = 1``.

    python-control holds polynomials in ``z``; ``lfilter`` wants them in ``z^-1``, so
    ``b`` is padded at the front to the length of ``a`` (a numerator of lower degree
    than the denominator means a delay of a sample or more).
    """
    _discrete(sysd, "sysd")
    num, den = ct.tfdata(sysd)
    b = np.asarray(num[0][0], dtype=float)
    a = np.trim_zeros(np.asarray(den[0][0], dtype=float), "f")
    if b.size > a.size:
        raise IMULabError("sysd is not causal (numerator degree above the denominator's); it cannot run on data")
    b = np.concatenate([np.zeros(a.size - b.size), b])
    return b / a[0], a / a[0]


# --------------------------------------------------------------------------------------
# Running a filter on data
# --------------------------------------------------------------------------------------
def apply(sysd, x, initial: str = "steady") -> np.ndarray:
    """Run the discrete filter ``sysd`` on ``x`` (N,) or (N, 3), along time, all axes at once.

    Causal (``scipy.signal.lfilter``): sample n of the output uses samples 0..n only.
    ``initial="steady"`` starts the filter as if ``x`` had held its first value forever
    (no start-up transient from a bias); ``"zero"`` starts it from rest, as
    ``control.forced_response`` does.
    """
    x = _signal(x)
    b, a = coefficients(sysd)
    if initial == "zero":
        return signal.lfilter(b, a, x, axis=0)
    if initial != "steady":
        raise IMULabError(f"initial must be 'steady' or 'zero'; got {initial!r}")
    try:
        zi = signal.lfilter_zi(b, a)
    except np.linalg.LinAlgError:
        raise IMULabError("this filter has no steady state (a pole at z = 1, an integrator); "
                          "use initial='zero'") from None
    zi = zi * x[0] if x.ndim == 1 else zi[:, None] * x[0][None, :]
    return signal.lfilter(b, a, x, axis=0, zi=zi)[0]


def apply_zero_phase_acausal(sysd, x) -> np.ndarray:
    """ACAUSAL zero-phase filtering (``scipy.signal.filtfilt``): forwards, then backwards.

    No delay at any frequency, but each output sample uses *future* input samples, so
    this cannot run on a live sensor, only on a finished recording. The magnitude is
    squared, ``|H|^2``, so the -3 dB point moves lower than ``sysd``'s bandwidth.
    """
    x = _signal(x)
    b, a = coefficients(sysd)
    return signal.filtfilt(b, a, x, axis=0)


def lowpass_filter(x, fs: float, wn: float, zeta: float = 1.0, method: str = "tustin") -> np.ndarray:
    """Low-pass ``x`` (rad/s, (N,) or (N, 3), sampled at ``fs`` Hz) with ``H``, causally."""
    return apply(discretize(lowpass(wn, zeta), fs, method), x)


def filtered_derivative(x, fs: float, wn: float, zeta: float = 1.0, method: str = "tustin") -> np.ndarray:
    """The derivative of ``x`` through ``s H(s)``, causally; rad/s in, rad/s^2 out.

    Starts in steady state, so a constant (a gyro bias) gives 0 from the first sample.
    """
    return apply(discretize(differentiator(wn, zeta), fs, method), x)


def finite_difference(x, fs: float, kind: str = "backward") -> np.ndarray:
    """The raw derivative of ``x`` (per second), for comparison with :func:`filtered_derivative`.

    ``"backward"``: ``(x[n] - x[n-1]) fs``, causal, half a sample of delay; the first
    row repeats the second. ``"central"``: ``numpy.gradient`` (``(x[n+1] - x[n-1]) fs / 2``
    inside), ACAUSAL, no delay.
    """
    x = _signal(x)
    fs = _fs(fs)
    if kind == "backward":
        d = np.diff(x, axis=0) * fs
        return np.concatenate([d[:1], d], axis=0)
    if kind == "central":
        return np.gradient(x, 1.0 / fs, axis=0)
    raise IMULabError(f"kind must be 'backward' or 'central'; got {kind!r}")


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


# --------------------------------------------------------------------------------------
# Lessons 03 and 04: prepared data, pure compute functions, figures and sliders
# --------------------------------------------------------------------------------------
# The slider figures are kept light (fixed margins instead of tight_layout, plain tick
# labels instead of mathtext, few ticks), so that a redraw in the notebook, PNG
# included, takes about 100 ms. Everything that does not depend on the sliders is
# computed once, in :func:`prepare`.

def wn_for_bandwidth(bandwidth_rad_s: float, zeta: float = 1.0) -> float:
    """The ``wn`` (rad/s) whose continuous ``H`` has the given -3 dB bandwidth (rad/s)."""
    bw = _positive(bandwidth_rad_s, "bandwidth", "rad/s", "Pass the -3 dB frequency you want.")
    return bw / bandwidth_theory(1.0, zeta)
