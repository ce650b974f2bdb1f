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

from dataclasses import dataclass
from typing import TYPE_CHECKING

import control as ct
import matplotlib.pyplot as plt
import numpy as np
from scipy import linalg, optimize, signal

from .recording import Recording
from .validate import IMULabError, finite, numbers, positive

if TYPE_CHECKING:
    import ipywidgets as widgets
    from matplotlib.figure import Figure

#: The range of cutoffs the hardware lab explores, rad/s.
LAB_WN_RANGE = (10.0, 200.0)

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


def _lesson_data(data, caller: str) -> None:
    if not isinstance(data, LessonData):
        what = "a Recording" if isinstance(data, Recording) else type(data).__name__
        raise IMULabError(f"{caller} takes the prepared data of one gyro axis (a LessonData), not {what}: "
                          "pass filters.prepare(rec, ...), for example data = filters.prepare(rec, motion='figure8', "
                          f"rest='rest', axis=1), then {caller}(data, ...)")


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


def spectrum(x, fs: float, nperseg: int = 512) -> tuple[np.ndarray, np.ndarray]:
    """One-sided power spectral density by Welch's method: ``(f in Hz, P in unit^2/Hz)``.

    For white noise of std ``sigma`` per sample the level is ``2 sigma^2 / fs``.
    ``x`` (N,) or (N, 3): one column of P per axis.
    """
    x = _signal(x)
    fs = _fs(fs)
    if isinstance(nperseg, bool) or not isinstance(nperseg, int | np.integer) or nperseg < 8:
        raise IMULabError("nperseg must be a whole number of samples per Welch segment, 8 or more; "
                          f"got {_plain(nperseg)!r}")
    if x.shape[0] < 8:
        raise IMULabError(f"a spectrum needs at least 8 samples; got {x.shape[0]}. Pass a longer stretch")
    n = int(min(nperseg, x.shape[0]))  # a shorter signal makes one segment of itself
    return signal.welch(x, fs=fs, nperseg=n, axis=0)


def band_edge(f, p_signal, p_noise, factor: float = 2.0) -> float:
    """Where a signal's spectrum first sinks into the noise floor (same unit as ``f``).

    The floor is the mean of ``p_noise`` over frequency, DC left out (a white noise has a
    flat PSD, and its mean is unbiased however short the rest segment). The edge is the first
    frequency above DC at which ``p_signal`` falls below ``factor`` times the floor: with
    ``factor = 2`` the motion's own power there equals the noise's. Raises
    :class:`IMULabError` when there is no such edge (the signal stays above the floor up to
    the highest frequency, or is below it from the lowest), rather than guess one.
    """
    f = finite(numbers(f, "f"), "f")
    ps = finite(numbers(p_signal, "p_signal"), "p_signal")
    pn = finite(numbers(p_noise, "p_noise"), "p_noise")
    if ps.ndim != 1 or ps.shape != f.shape or pn.shape != f.shape or f.size < 3:
        raise IMULabError(f"f, p_signal and p_noise must be 1-D and alike (one axis, 3 or more frequencies); got "
                          f"{f.shape}, {ps.shape}, {pn.shape}")
    factor = _positive(factor, "factor", "times the noise floor", "2 puts the edge where signal and noise are equal")
    floor = float(np.mean(pn[1:]))
    if not floor > 0:
        raise IMULabError("the noise spectrum is zero; pass the PSD of a recording at rest")
    below = np.flatnonzero(ps[1:] < factor * floor) + 1  # skip DC, where a bias dominates
    if below.size == 0:
        raise IMULabError(f"no band edge: the signal stays above {factor:g} times the noise floor up to the highest "
                          f"frequency, {f[-1]:.3g}; sample faster, or check that the noise segment is at rest")
    if below[0] == 1:
        raise IMULabError(f"no band edge: the signal is already below {factor:g} times the noise floor at the lowest "
                          f"frequency, {f[1]:.3g}; is the motion segment moving? Or pass a longer segment")
    return float(f[below[0]])


def true_angular_acceleration(rec: Recording) -> np.ndarray:
    """The true angular acceleration (rad/s^2, body axes), (N, 3), from a simulated recording.

    Central differences of the noise-free body rate ``rec.extras["true_gyr"]``; the course's
    simulated motion is smooth, so this is accurate to far better than the sensor's noise.
    """
    if "true_gyr" not in rec.extras:
        raise IMULabError(f"recording {rec.name!r} has no true body rate (extras['true_gyr']); "
                          "only a simulated recording carries it")
    return np.gradient(rec.extras["true_gyr"], rec.t, axis=0)


# --------------------------------------------------------------------------------------
# Lessons 03 and 04: prepared data, pure compute functions, figures and sliders
# --------------------------------------------------------------------------------------
# The slider figures are kept light (fixed margins instead of tight_layout, plain tick
# labels instead of mathtext, few ticks), so that a redraw in the notebook, PNG
# included, takes about 100 ms. Everything that does not depend on the sliders is
# computed once, in :func:`prepare`.

AXES = ("p (roll rate)", "q (pitch rate)", "r (yaw rate)")
_PLAIN = plt.FuncFormatter(lambda v, _: f"{v:g}")


@dataclass(frozen=True)
class LessonData:
    """One gyro axis of a recording and what the lessons need from it, prepared once.

    Slices index the full timeline ``t``: ``motion`` and ``rest`` are the two segments
    (``rest`` without its first ``settle_s`` seconds, while a filter settles),
    ``window`` the stretch of motion shown in the time plots (centred where the rate
    changes fastest), ``rest_window`` one second of rest for the noise plot.
    """

    label: str
    fs: float  # Hz
    axis: int
    t: np.ndarray  # (N,) s
    gyr: np.ndarray  # (N,) rad/s, measured
    true_gyr: np.ndarray | None  # (N,) rad/s, if the recording has a truth
    true_alpha: np.ndarray | None  # (N,) rad/s^2
    motion: slice
    rest: slice
    window: slice
    rest_window: slice
    noise_std: float  # std of the measured rate over ``rest``, rad/s
    omega: np.ndarray  # frequency grid of the Bode plots, rad/s, up to just below Nyquist

    @property
    def nyquist(self) -> float:
        """Nyquist frequency, rad/s."""
        return _nyquist(1.0 / self.fs)


def _span(rec: Recording, name: str, role: str) -> tuple[float, float]:
    if not isinstance(rec, Recording):
        raise IMULabError(f"rec must be a Recording (imu_lab.course_recording() or a loader's result); got "
                          f"{type(rec).__name__}")
    if name not in rec.segments:
        raise IMULabError(f"recording {rec.name!r} has no segment {name!r} to use as the {role} segment; it has: "
                          + (", ".join(rec.segments) or "none") + f". Pass {role}=... with one of them")
    return rec.segments[name]


def _slice(t: np.ndarray, t0: float, t1: float) -> slice:
    i0, i1 = np.searchsorted(t, [t0, t1], side="left")
    return slice(int(i0), int(max(i1, i0 + 2)))


def prepare(rec: Recording, motion: str = "figure8", rest: str = "rest", axis: int = 0, window_s: float = 1.0,
            settle_s: float = 2.0, n_omega: int = 300) -> LessonData:
    """Take gyro axis ``axis`` (0, 1, 2 = p, q, r) of ``rec`` and prepare it for the lessons.

    ``motion`` and ``rest`` name segments of ``rec``; ``window_s`` is the length (s) of the
    time plots; ``settle_s`` the start of the rest segment left out of noise figures.
    """
    if axis not in (0, 1, 2):
        raise IMULabError(f"axis must be 0, 1 or 2 (p, q, r); got {_plain(axis)!r}")
    m0, m1 = _span(rec, motion, "motion")
    r0, r1 = _span(rec, rest, "rest")
    if r1 - r0 < settle_s + 2.0:
        raise IMULabError(f"the rest segment {rest!r} lasts {r1 - r0:.1f} s; it needs at least settle_s + 2 s")
    t, fs = rec.t, rec.fs
    gyr = rec.gyr[:, axis].copy()
    mot = _slice(t, m0, m1)
    half = int(round(window_s * fs / 2))
    if mot.stop - mot.start <= 2 * half + 2:
        raise IMULabError(f"the motion segment {motion!r} is shorter than window_s = {window_s} s; shorten the window")
    smooth = apply_zero_phase_acausal(discretize(lowpass(20.0), fs), gyr[mot])  # only to find the steepest part
    c = mot.start + half + int(np.argmax(np.abs(np.diff(smooth))[half:-half - 1]))
    rst = _slice(t, r0 + settle_s, r1)
    has_truth = "true_gyr" in rec.extras
    return LessonData(
        label=rec.label, fs=fs, axis=axis, t=t, gyr=gyr,
        true_gyr=rec.extras["true_gyr"][:, axis].copy() if has_truth else None,
        true_alpha=true_angular_acceleration(rec)[:, axis] if has_truth else None,
        motion=mot, rest=rst, window=slice(c - half, c + half),
        rest_window=slice(rst.start, min(rst.stop, rst.start + int(round(fs)))),
        noise_std=float(np.std(gyr[rst])), omega=np.geomspace(1.0, 0.995 * _nyquist(1.0 / fs), n_omega),
    )


def _mag_phase_deg(sys, omega) -> tuple[np.ndarray, np.ndarray]:
    r = ct.frequency_response(sys, omega)
    return 20 * np.log10(np.maximum(r.magnitude, 1e-15)), np.degrees(r.phase)


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def _log_axis(ax) -> None:
    ax.set_xscale("log")
    ax.xaxis.set_major_locator(plt.FixedLocator([1, 10, 100]))
    ax.xaxis.set_major_formatter(_PLAIN)
    ax.xaxis.set_minor_locator(plt.NullLocator())
    ax.grid(True, lw=0.4)


def cutoff_study(data: LessonData, wn: float = 50.0, zeta: float = 1.0, method: str = "tustin") -> dict:
    """Everything lesson 03 shows for one cutoff: bandwidths, delays, noise, and the curves.

    Numbers: ``bandwidth`` (continuous) and ``bandwidth_discrete`` (rad/s, -3 dB);
    ``delay_theory`` = ``2 zeta / wn``, ``delay_discrete`` (group delay of the discrete
    filter at 0) and ``delay_measured`` (least-squares shift of filtered against measured over
    the motion segment, :func:`measured_delay`, searched up to 3 times ``2 zeta / wn``), in s;
    ``noise_raw`` and ``noise_filtered`` (std at rest, rad/s),
    ``noise_ratio`` (their ratio) and ``noise_gain`` (the same from the filter alone);
    ``rms_error`` (filtered against the truth over the motion, rad/s) when there is a truth.
    """
    _lesson_data(data, "cutoff_study")
    H = lowpass(wn, zeta)
    Hd = discretize(H, data.fs, method)
    y = apply(Hd, data.gyr)
    mag_c, ph_c = _mag_phase_deg(H, data.omega)
    mag_d, ph_d = _mag_phase_deg(Hd, data.omega)
    bw_d = bandwidth(Hd)
    noise_f = float(np.std(y[data.rest]))
    out = {
        "wn": float(wn), "zeta": float(zeta), "method": method, "H": H, "Hd": Hd,
        "bandwidth": bandwidth(H), "bandwidth_discrete": bw_d, "phase_at_bandwidth": float(np.degrees(phase(Hd, bw_d))),
        "delay_theory": 2.0 * float(zeta) / float(wn), "delay_discrete": group_delay(Hd, 0.0),
        "delay_measured": _delay_on_motion(data, y, wn, zeta),
        "noise_raw": data.noise_std, "noise_filtered": noise_f, "noise_ratio": noise_f / data.noise_std,
        "noise_gain": noise_gain(Hd),
        "omega": data.omega, "mag_c": mag_c, "phase_c": ph_c, "mag_d": mag_d, "phase_d": ph_d,
        "t": data.t[data.window], "raw": data.gyr[data.window], "filtered": y[data.window],
        "truth": None if data.true_gyr is None else data.true_gyr[data.window],
    }
    if data.true_gyr is not None:
        out["rms_error"] = _rms((y - data.true_gyr)[data.motion])
    return out


def _delay_on_motion(data: LessonData, y: np.ndarray, wn: float, zeta: float) -> float:
    """The measured delay of the filtered ``y`` over the motion segment, searched to 3 times ``2 zeta / wn``.

    The search reaches at least 0.5 s and at most a quarter of the motion segment; a delay
    that does not fit twice into that is refused with advice (raise ``wn``).
    """
    x, ym = data.gyr[data.motion], y[data.motion]
    tau = 2.0 * float(zeta) / float(wn)
    lag = min(max(0.5, 3.0 * tau), x.size / (4.0 * data.fs))
    problem = None
    if lag < 2.0 * tau:
        problem = f"a quarter of the {_num(x.size / data.fs)} s motion segment, {_num(lag)} s, is too short to search"
    else:
        try:
            return measured_delay(x, ym, data.fs, max_lag_s=lag)
        except IMULabError as err:
            if "edge of the search" not in str(err):
                raise
            problem = f"the best match lies at the edge of the {_num(lag)} s searched"
    raise IMULabError(
        f"the delay of the filtered rate cannot be measured: wn = {_num(float(wn))} rad/s delays it by about "
        f"2 zeta/wn = {_num(tau)} s, and {problem}. Raise wn (the lab's range is {LAB_WN_RANGE[0]:g} to "
        f"{LAB_WN_RANGE[1]:g} rad/s) or prepare a longer motion segment"
    )


def _color_key(fig, label: str, entries, y: float = 0.975) -> None:
    """A one-line key above the panels: the recording's label, then each entry in its line's colour.

    Plain texts at fixed places, instead of a legend (a legend costs a quarter of a redraw).
    """
    fig.text(0.01, y, label, ha="left", va="top", fontsize=9)
    char = 0.065 / fig.get_figwidth()  # about one character of 9 pt text, as a fraction of the width
    x = 0.3
    for text, color in entries:
        fig.text(x, y, text, color=color, ha="left", va="top", fontsize=9)
        x += (len(text) + 4) * char


def _lean_time_axis(ax) -> None:
    ax.xaxis.set_major_locator(plt.MaxNLocator(4))
    ax.yaxis.set_major_locator(plt.MaxNLocator(4))


def show_cutoff(data: LessonData, wn: float = 50.0, zeta: float = 1.0, method: str = "tustin",
                with_phase: bool = True) -> Figure:
    """Lesson 03's figure: Bode plot of H (continuous and discrete) with the -3 dB point, and the
    filtered gyro while moving, with its delay; the noise left at rest is in the title.

    ``with_phase=False`` leaves out the phase panel (the phase at the bandwidth stays in the
    title): a lighter figure, for the slider.
    """
    _lesson_data(data, "show_cutoff")
    res = cutoff_study(data, wn, zeta, method)
    fig = plt.figure(figsize=(10, 4.4))
    gs = fig.add_gridspec(2, 2, left=0.07, right=0.985, bottom=0.11, top=0.83, wspace=0.2, hspace=0.12)
    axm = fig.add_subplot(gs[0, 0] if with_phase else gs[:, 0])
    axp = fig.add_subplot(gs[1, 0], sharex=axm) if with_phase else None
    axt = fig.add_subplot(gs[:, 1])
    w, bw = res["omega"], res["bandwidth_discrete"]
    for ax in (axm, axp) if with_phase else (axm,):
        _log_axis(ax)
        ax.axvline(data.nyquist, color="k", lw=0.8, ls=":")
        ax.axvline(bw, color="tab:red", lw=0.6)
    axm.plot(w, res["mag_c"], color="tab:blue")
    axm.plot(w, res["mag_d"], "--", color="tab:orange")
    axm.plot([bw], [-3.0103], "o", color="tab:red", ms=5)
    axm.set_ylim(-60, 6)
    axm.set_yticks([-60, -40, -20, 0])
    axm.set_ylabel("magnitude (dB)")
    axm.set_title(f"wn = {wn:g} rad/s, zeta = {zeta:g}: -3 dB at {bw:.1f} rad/s (red)\n"
                  f"phase there {res['phase_at_bandwidth']:.0f} deg; Nyquist {data.nyquist:.0f} rad/s dotted",
                  fontsize=9, y=1.0)
    if with_phase:
        axm.tick_params(labelbottom=False)
        axp.plot(w, res["phase_c"], color="tab:blue")
        axp.plot(w, res["phase_d"], "--", color="tab:orange")
        axp.plot([bw], [res["phase_at_bandwidth"]], "o", color="tab:red", ms=5)
        axp.set_ylim(-200, 10)
        axp.set_yticks([-180, -90, 0])
        axp.set_ylabel("phase (deg)")
    (axp if with_phase else axm).set_xlabel("frequency (rad/s)")
    t, tau = res["t"], res["delay_measured"]
    axt.plot(t, res["raw"], color="0.72", lw=3.2, solid_capstyle="butt")  # wide, so the truth cannot hide it
    lt = axt.plot(t, res["truth"], "k--", lw=0.9) if res["truth"] is not None else []
    axt.plot(t, res["filtered"], color="tab:orange", lw=1.4)
    c = t.size // 2
    k = min(t.size - 1, c + int(round(tau * data.fs)))
    axt.annotate("", xy=(t[k], res["filtered"][k]), xytext=(t[c], res["filtered"][k]),
                 arrowprops={"arrowstyle": "->", "color": "tab:red", "lw": 1.8, "shrinkA": 0, "shrinkB": 0})
    axt.set_title(f"moving: delay {1e3 * tau:.1f} ms (red arrow), 2 zeta/wn = {1e3 * res['delay_theory']:.1f} ms\n"
                  f"at rest: noise {1e3 * res['noise_filtered']:.2f} of {1e3 * res['noise_raw']:.2f} mrad/s "
                  f"({100 * res['noise_ratio']:.0f} % left)", fontsize=9, y=1.0)
    axt.set_ylabel(f"{AXES[data.axis]} (rad/s)")
    axt.set_xlabel("time (s)")
    _lean_time_axis(axt)
    entries = [("── H(s)", "tab:blue"), (f"- - H(z), {method}", "tab:orange"), ("━━ measured (wide grey)", "0.55"),
               ("- - truth", "k"), ("── filtered", "tab:orange")]
    _color_key(fig, data.label, entries if lt else entries[:3] + entries[4:])
    return fig


def cutoff_explorer(data: LessonData) -> widgets.interactive:
    """Sliders for wn (over the lab's range) and zeta, redrawing :func:`show_cutoff`.

    The slider's figure leaves out the phase panel (the phase at the -3 dB point stays in
    its title): one panel less keeps a redraw under 100 ms.
    """
    _lesson_data(data, "cutoff_explorer")
    from .widgets import explorer, slider

    return explorer(
        lambda wn, zeta: show_cutoff(data, wn, zeta, with_phase=False),
        wn=slider(50.0, LAB_WN_RANGE[0], LAB_WN_RANGE[1], 5.0, "wn", "rad/s"),
        zeta=slider(1.0, 0.4, 2.0, 0.05, "zeta"),
    )


def bode_compare(
    wn: float = 200.0, fs: float = 200.0, zeta: float = 1.0, prewarp: float | None = None
) -> ct.ControlPlot:
    """Bode plot (python-control) of ``H``: continuous, Tustin (prewarped too, if given) and ZOH, up to Nyquist.

    Returns the ``ControlPlot``; assign it (``_ = bode_compare()``) in a notebook.
    """
    H = lowpass(wn, zeta)
    systems = [H, discretize(H, fs, "tustin"), discretize(H, fs, "zoh")]
    labels = ["continuous", "Tustin", "ZOH"]
    if prewarp is not None:
        systems.insert(2, discretize(H, fs, "tustin", prewarp=prewarp))
        labels.insert(2, f"Tustin, prewarped at {prewarp:.1f} rad/s")
    omega = np.geomspace(1.0, 0.995 * _nyquist(1.0 / fs), 400)
    fig, axs = plt.subplots(2, 1, figsize=(7.5, 5.2), sharex=True)
    cplt = ct.bode_plot(systems, omega=omega, dB=True, label=labels, ax=axs[:, None], legend_loc="lower left")
    axs[0].set_ylim(-40, 5)
    axs[0].axhline(-3.0103, color="0.5", lw=0.6, ls="--")
    for ax in axs:  # python-control marks Nyquist once per discrete system, in its colour: one black line instead
        for line in ax.get_lines():
            if line.get_label().startswith("_nyq"):
                line.set(color="k", ls=":", lw=0.9)
    cplt.set_plot_title(f"H(s), wn = {wn:g} rad/s, at fs = {fs:g} Hz (Nyquist {np.pi * fs:.0f} rad/s: black dotted; "
                        "-3 dB: grey dashed)")
    return cplt


def tradeoff(data: LessonData, wn_values, zeta: float = 1.0, method: str = "tustin") -> dict:
    """Delay against residual noise over ``wn_values`` (rad/s), from the filter and measured.

    Arrays: ``wn``; ``delay`` (group delay of the discrete filter at 0, s) and
    ``delay_measured`` (least-squares shift on the motion segment, s); ``noise_gain``
    (:func:`noise_gain`) and ``noise_ratio`` (filtered over raw std at rest).
    """
    _lesson_data(data, "tradeoff")
    wn_values = np.asarray(wn_values, dtype=float)
    out = {k: np.empty(wn_values.size) for k in ("delay", "delay_measured", "noise_gain", "noise_ratio")}
    for i, wn in enumerate(wn_values):
        Hd = discretize(lowpass(wn, zeta), data.fs, method)
        y = apply(Hd, data.gyr)
        out["delay"][i] = group_delay(Hd, 0.0)
        out["delay_measured"][i] = _delay_on_motion(data, y, wn, zeta)
        out["noise_gain"][i] = noise_gain(Hd)
        out["noise_ratio"][i] = np.std(y[data.rest]) / data.noise_std
    out["wn"] = wn_values
    return out


def plot_tradeoff(res: dict, fs: float, label: str = "", mark=(10, 20, 50, 100, 200)) -> Figure:
    """Residual noise (% of raw) against delay (ms), one point per wn, with the curve ``r^2 tau = 1/(2 fs)``."""
    fig, ax = plt.subplots(figsize=(6.8, 4.2))
    d = 1e3 * res["delay"]
    ax.plot(d, 100 * res["noise_gain"], "-", color="tab:blue", label="from the filter (noise_gain)")
    ax.plot(1e3 * res["delay_measured"], 100 * res["noise_ratio"], "o", ms=4, color="tab:orange",
            label="measured on the recording")
    tau = np.linspace(d.min(), d.max(), 200) / 1e3
    ax.plot(1e3 * tau, 100 * np.sqrt(1 / (2 * fs * tau)), ":", color="k", label="r^2 tau = 1/(2 fs)")
    for wn in mark:
        i = int(np.argmin(np.abs(res["wn"] - wn)))
        ax.annotate(f"wn = {res['wn'][i]:g}", (d[i], 100 * res["noise_gain"][i]), textcoords="offset points",
                    xytext=(6, 4), fontsize=8)
    ax.set_xlabel("delay at low frequency (ms)")
    ax.set_ylabel("residual noise (% of raw)")
    ax.set_title("lower wn: less noise, more delay" + (f"; {label}" if label else ""), fontsize=9, y=1.0)
    ax.legend(fontsize=8)
    ax.grid(True, lw=0.4)
    fig.tight_layout()
    return fig


def cutoff_from_spectrum(data: LessonData, factor: float = 2.0, nperseg: int = 1024, zeta: float = 1.0) -> dict:
    """Choose a cutoff as a lab would: where the motion's spectrum sinks into the noise floor.

    Welch PSDs of the measured rate while moving and at rest; the band edge is
    :func:`band_edge`; the suggested ``wn`` puts the filter's -3 dB bandwidth there.
    Returns ``f`` (Hz), ``p_motion``, ``p_rest`` ((rad/s)^2/Hz), ``floor`` (the noise
    floor), ``edge_hz``, ``edge`` (rad/s) and ``wn`` (rad/s). Both spectra use Welch segments
    of ``nperseg`` samples, or of the shorter stretch's length if that is shorter, so that they
    share one frequency grid.
    """
    _lesson_data(data, "cutoff_from_spectrum")
    moving, still = data.gyr[data.motion], data.gyr[data.rest]
    n = min(nperseg, moving.shape[0], still.shape[0]) if isinstance(nperseg, int | np.integer) else nperseg
    f, pm = spectrum(moving, data.fs, n)
    _, pr = spectrum(still, data.fs, n)
    edge = band_edge(f, pm, pr, factor)
    return {"f": f, "p_motion": pm, "p_rest": pr, "floor": float(np.mean(pr[1:])), "edge_hz": edge,
            "edge": 2 * np.pi * edge,
            "wn": wn_for_bandwidth(2 * np.pi * edge, zeta), "factor": factor}


def show_spectra(data: LessonData, factor: float = 2.0, nperseg: int = 1024) -> Figure:
    """The measured rate's PSD while moving and at rest, against frequency in rad/s, with the band edge."""
    _lesson_data(data, "show_spectra")
    res = cutoff_from_spectrum(data, factor, nperseg)
    w = 2 * np.pi * res["f"]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.loglog(w[1:], res["p_motion"][1:], color="tab:blue", lw=1, label="moving (motion segment)")
    ax.loglog(w[1:], res["p_rest"][1:], color="0.5", lw=1, label="at rest: the noise floor")
    ax.axhline(factor * res["floor"], color="k", lw=0.8, ls=":", label=f"{factor:g} x the noise floor")
    ax.axvline(res["edge"], color="tab:red", lw=1, ls="--", label=f"band edge {res['edge']:.1f} rad/s")
    ax.axvspan(*LAB_WN_RANGE, color="0.92", zorder=0, label="lab's range of wn")
    ax.set_xlabel("frequency (rad/s)")
    ax.set_ylabel(f"PSD of {AXES[data.axis].split()[0]} ((rad/s)^2/Hz)")
    ax.set_title(data.label, fontsize=9, y=1.0)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def wn_for_bandwidth(bandwidth_rad_s: float, zeta: float = 1.0) -> float:
    """The ``wn`` (rad/s) whose continuous ``H`` has the given -3 dB bandwidth (rad/s)."""
    bw = _positive(bandwidth_rad_s, "bandwidth", "rad/s", "Pass the -3 dB frequency you want.")
    return bw / bandwidth_theory(1.0, zeta)


def derivative_study(data: LessonData, wn: float = 80.0, zeta: float = 1.0, method: str = "tustin") -> dict:
    """Everything lesson 04 shows for one wn: raw and filtered angular acceleration, and the truth.

    Numbers (rad/s^2 unless said): ``noise_raw`` and ``noise_filtered`` (std at rest of
    the backward difference and of ``s H``), ``noise_gain_ratio`` (the same ratio from the
    filters alone), ``delay`` (s, group delay of the discrete ``s H`` at low frequency);
    with a truth, ``rms_raw`` and ``rms_filtered`` (error over the motion segment).
    Curves: gains (dB) of ``s``, the raw difference, ``s H`` continuous and discrete on
    ``omega``; the time series on the window.
    """
    _lesson_data(data, "derivative_study")
    D = differentiator(wn, zeta)
    Dd = discretize(D, data.fs, method)
    B = backward_difference(data.fs)
    fd = finite_difference(data.gyr, data.fs)
    y = apply(Dd, data.gyr)

    def db(sys):
        return 20 * np.log10(np.maximum(np.abs(response(sys, data.omega)), 1e-15))

    out = {
        "wn": float(wn), "zeta": float(zeta), "method": method, "D": D, "Dd": Dd,
        "noise_raw": float(np.std(fd[data.rest])), "noise_filtered": float(np.std(y[data.rest])),
        "noise_gain_ratio": noise_gain(Dd) / noise_gain(B), "delay": group_delay(Dd, 0.0),
        "omega": data.omega, "mag_s": 20 * np.log10(data.omega), "mag_fd": db(B), "mag_c": db(D), "mag_d": db(Dd),
        "t": data.t[data.window], "raw": fd[data.window], "filtered": y[data.window],
        "truth": None if data.true_alpha is None else data.true_alpha[data.window],
    }
    if data.true_alpha is not None:
        out["rms_raw"] = _rms((fd - data.true_alpha)[data.motion])
        out["rms_filtered"] = _rms((y - data.true_alpha)[data.motion])
    return out


def show_derivative(data: LessonData, wn: float = 80.0, zeta: float = 1.0, method: str = "tustin") -> Figure:
    """Lesson 04's figure: the gains of s, the raw difference and s H(s); the angular acceleration in time."""
    _lesson_data(data, "show_derivative")
    res = derivative_study(data, wn, zeta, method)
    fig = plt.figure(figsize=(10, 4.2))
    gs = fig.add_gridspec(1, 2, left=0.07, right=0.985, bottom=0.12, top=0.8, wspace=0.2, width_ratios=(1, 1.25))
    axb = fig.add_subplot(gs[0, 0])
    axt = fig.add_subplot(gs[0, 1])
    w = res["omega"]
    _log_axis(axb)
    axb.plot(w, res["mag_s"], color="k", lw=1)
    axb.plot(w, res["mag_fd"], color="0.55", lw=1.3)
    axb.plot(w, res["mag_c"], color="tab:blue")
    axb.plot(w, res["mag_d"], "--", color="tab:orange")
    axb.axvline(wn, color="tab:blue", lw=0.6, ls=":")
    axb.axvline(data.nyquist, color="k", lw=0.8, ls=":")
    axb.set_ylim(-10, 60)
    axb.set_yticks([0, 20, 40, 60])
    axb.set_xlabel("frequency (rad/s); dotted: wn and Nyquist")
    axb.set_ylabel("gain (dB; 0 dB = 1 per s)")
    axb.set_title(f"wn = {wn:g} rad/s, zeta = {zeta:g}, at {data.fs:g} Hz", fontsize=9, y=1.0)
    t = res["t"]
    axt.plot(t, res["raw"], color="0.55", lw=0.6)
    ref = res["truth"] if res["truth"] is not None else res["filtered"]
    if res["truth"] is not None:
        axt.plot(t, res["truth"], "k--", lw=1.0)
    axt.plot(t, res["filtered"], color="tab:orange", lw=1.4)
    lim = 1.6 * float(np.max(np.abs(ref)))
    axt.set_ylim(-lim, lim)
    title = f"at rest: noise raw {res['noise_raw']:.2f}, filtered {res['noise_filtered']:.3f} rad/s^2"
    if "rms_raw" in res:
        title += f"\nmoving: RMS error raw {res['rms_raw']:.2f}, filtered {res['rms_filtered']:.3f} rad/s^2"
    axt.set_title(title, fontsize=9, y=1.0)
    axt.set_xlabel("time (s)")
    axt.set_ylabel(f"d{AXES[data.axis].split()[0]}/dt (rad/s^2)")
    _lean_time_axis(axt)
    entries = [("── s", "k"), ("── raw difference", "0.45"), ("── s H(s)", "tab:blue"),
               ("- - s H(z); ── its output", "tab:orange")]
    if res["truth"] is not None:
        entries.append(("- - truth", "k"))
    _color_key(fig, data.label, entries)
    return fig


def derivative_explorer(data: LessonData) -> widgets.interactive:
    """Sliders for wn (over the lab's range) and zeta, redrawing :func:`show_derivative`."""
    _lesson_data(data, "derivative_explorer")
    from .widgets import explorer, slider

    return explorer(
        lambda wn, zeta: show_derivative(data, wn, zeta),
        wn=slider(80.0, LAB_WN_RANGE[0], LAB_WN_RANGE[1], 5.0, "wn", "rad/s"),
        zeta=slider(1.0, 0.4, 2.0, 0.05, "zeta"),
    )


def derivative_bode(wn: float = 80.0, fs: float = 200.0, zeta: float = 1.0) -> ct.ControlPlot:
    """Bode plot (python-control) of s, the raw backward difference and s H(s), continuous and Tustin.

    Returns the ``ControlPlot``; assign it (``_ = derivative_bode()``) in a notebook.
    """
    D = differentiator(wn, zeta)
    systems = [ct.tf("s"), backward_difference(fs), D, discretize(D, fs)]
    labels = ["s (ideal)", "backward difference", "s H(s)", "s H(z), Tustin"]
    omega = np.geomspace(1.0, 0.995 * _nyquist(1.0 / fs), 400)
    fig, axs = plt.subplots(2, 1, figsize=(7.5, 5.2), sharex=True)
    cplt = ct.bode_plot(systems, omega=omega, dB=True, wrap_phase=True, label=labels, ax=axs[:, None],
                        legend_loc="lower left")
    axs[0].set_ylim(-10, 60)
    cplt.set_plot_title(f"differentiators, wn = {wn:g} rad/s, at fs = {fs:g} Hz (Nyquist dashed)")
    return cplt


def derivative_landmarks(wn: float = 80.0, fs: float = 200.0, zeta: float = 1.0, method: str = "tustin") -> dict:
    """Where the band-limited differentiator leaves the ideal ``s``, and where its discrete form leaves it.

    On a fine grid from 0.1 rad/s to just below Nyquist (``pi fs``): ``below_s_1db`` and
    ``below_s_3db`` (rad/s), the first frequencies where the continuous ``|s H(jw)|`` is 1
    and 3 dB (a factor 1/sqrt(2)) under ``|s| = w`` (for ``zeta = 1`` the 3 dB point is
    H's bandwidth, ``0.644 wn``); ``peak_gain`` (per s) and ``peak_omega`` (rad/s), the largest
    ``|s H|`` (``wn / 2`` at ``wn`` for ``zeta = 1``) and ``peak_over_s`` (the largest
    ``|s H| / w``, above 1 when ``zeta`` is low enough for a resonance); ``discrete_1db``
    (rad/s), the first frequency where the discrete ``s H(z)`` differs from ``s H(s)`` by
    1 dB; ``near_nyquist_c_db`` and ``near_nyquist_d_db``, both gains (dB) at
    0.995 Nyquist (Tustin maps Nyquist to infinite frequency, so its gain goes to 0 there);
    ``step_overshoot_pct``, how far the low-pass ``H`` overshoots a step (python-control
    ``step_info``; ``100 exp(-pi zeta / sqrt(1 - zeta^2))`` for ``zeta < 1``, 0 from 1 up).
    """
    D = differentiator(wn, zeta)
    Dd = discretize(D, fs, method)
    w = np.geomspace(0.1, 0.995 * _nyquist(1.0 / fs), 20000)
    gc, gd = np.abs(response(D, w)), np.abs(response(Dd, w))
    rel = 20 * np.log10(gc / w)
    apart = np.abs(20 * np.log10(np.maximum(gd, 1e-15) / gc))

    def first(f, values) -> float:
        """The first grid frequency where ``values`` exceeds 0, refined between grid points (brentq on ``f``)."""
        k = int(np.argmax(values > 0))
        if not values[k] > 0:
            return float("nan")
        return float(optimize.brentq(f, w[k - 1], w[k], xtol=1e-10)) if k else float(w[0])

    def under_s(db):
        return lambda x: -20 * np.log10(abs(response(D, x)) / x) - db

    def off_discrete(x):
        return abs(20 * np.log10(max(abs(response(Dd, x)), 1e-15) / abs(response(D, x)))) - 1.0

    k = int(np.argmax(gc))
    three = 10 * np.log10(2.0)  # 3.01 dB, a factor 1/sqrt(2)
    return {"wn": float(wn), "zeta": float(zeta), "fs": float(fs),
            "below_s_1db": first(under_s(1.0), -rel - 1.0), "below_s_3db": first(under_s(three), -rel - three),
            "peak_gain": float(gc[k]), "peak_omega": float(w[k]), "peak_over_s": float(np.max(gc / w)),
            "discrete_1db": first(off_discrete, apart - 1.0),
            "near_nyquist_c_db": float(20 * np.log10(gc[-1])), "near_nyquist_d_db": float(20 * np.log10(gd[-1])),
            "step_overshoot_pct": float(ct.step_info(lowpass(wn, zeta))["Overshoot"])}


def derivative_errors(data: LessonData, wn_values, zeta: float = 1.0, method: str = "tustin") -> dict:
    """RMS error against the truth (motion segment) and noise at rest of ``s H`` over ``wn_values``.

    Arrays (rad/s^2): ``wn``, ``rms`` and ``noise``. Needs a recording with a truth.
    """
    _lesson_data(data, "derivative_errors")
    if data.true_alpha is None:
        raise IMULabError("this recording has no truth (extras['true_gyr']); the error against it cannot be computed")
    wn_values = np.asarray(wn_values, dtype=float)
    rms, noise = np.empty(wn_values.size), np.empty(wn_values.size)
    for i, wn in enumerate(wn_values):
        y = apply(discretize(differentiator(wn, zeta), data.fs, method), data.gyr)
        rms[i] = _rms((y - data.true_alpha)[data.motion])
        noise[i] = np.std(y[data.rest])
    return {"wn": wn_values, "rms": rms, "noise": noise}


def plot_derivative_errors(res: dict, rms_raw: float | None = None, label: str = "") -> Figure:
    """RMS error against the truth and noise at rest of the filtered derivative, against wn."""
    fig, ax = plt.subplots(figsize=(6.8, 4.0))
    ax.semilogy(res["wn"], res["rms"], "o-", ms=3, color="tab:orange", label="RMS error while moving")
    ax.semilogy(res["wn"], res["noise"], "s-", ms=3, color="0.5", label="noise at rest (std)")
    if rms_raw is not None:
        ax.axhline(rms_raw, color="k", lw=0.8, ls="--", label="raw difference, RMS error")
    ax.set_xlabel("wn (rad/s)")
    ax.set_ylabel("rad/s^2")
    ax.set_title("filtered angular acceleration" + (f"; {label}" if label else ""), fontsize=9, y=1.0)
    ax.grid(True, which="both", lw=0.4)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def show_rest_derivative(data: LessonData, wn: float = 80.0, zeta: float = 1.0, method: str = "tustin") -> Figure:
    """One second at rest: the raw difference of the gyro against ``s H(s)``: noise, amplified or not."""
    _lesson_data(data, "show_rest_derivative")
    Dd = discretize(differentiator(wn, zeta), data.fs, method)
    fd = finite_difference(data.gyr, data.fs)
    y = apply(Dd, data.gyr)
    rw = data.rest_window
    fig, ax = plt.subplots(figsize=(7.5, 3.4))
    ax.plot(data.t[rw], fd[rw], color="0.55", lw=0.8, label=f"raw difference, std {np.std(fd[data.rest]):.2f} rad/s^2")
    ax.plot(data.t[rw], y[rw], color="tab:orange", lw=1.4,
            label=f"s H(z) run on the data, wn = {wn:g} rad/s, std {np.std(y[data.rest]):.3f} rad/s^2")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"d{AXES[data.axis].split()[0]}/dt (rad/s^2)")
    ax.set_title(f"at rest: the derivative of the gyro's noise; {data.label}", fontsize=9)
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(True, lw=0.4)
    fig.tight_layout()
    return fig
