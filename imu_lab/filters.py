"""Filtering gyro rates, and angular acceleration from them (lessons 03 and 04).

The low-pass filter
-------------------
The course's rate filter is a second-order low-pass, critically damped by default
(``zeta = 1``)::

    H(s) = wn^2 / (s^2 + 2 zeta wn s + wn^2)          wn in rad/s, zeta > 0

(the course prints the denominator without the ``s`` of ``2 zeta wn s``; this is the
intended form). Its DC gain is 1: a constant rate (and a constant gyro bias) passes
unchanged. Its bandwidth, phase lag, group delay and the noise it leaves are in
:mod:`imu_lab.frequency`.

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

The course's discrete filters need ``wn < pi fs`` (below Nyquist): a design rule, not a
limit of the methods (Tustin maps any ``wn`` into 0 .. Nyquist, warped; ZOH folds it), kept
because only well below Nyquist does ``H(z)`` behave like ``H(s)``. It is run with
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
from scipy import signal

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


def poles(sys, rel_tol: float = 1e-6) -> np.ndarray:
    """The poles of ``sys`` (rad/s for a continuous system), a repeated pole shown as repeated.

    A root finder splits a double pole such as the critically damped filter's ``-wn``
    (``zeta = 1``) into a complex pair whose imaginary parts are rounding (about
    ``1e-8 wn``): poles whose imaginary part is below ``rel_tol`` times their magnitude are
    returned as real. Sorted by real part, then imaginary part.
    """
    _siso(sys)
    p = np.asarray(sys.poles(), dtype=complex)
    tiny = np.abs(p.imag) <= rel_tol * np.maximum(np.abs(p), 1e-300)
    p = np.where(tiny, p.real + 0j, p)
    p = p[np.lexsort((p.imag, p.real))]
    return p.real if np.all(p.imag == 0) else p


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
            f"pi*fs = {nyq:.1f} rad/s (fs/2 = {fs / 2:g} Hz) at fs = {fs:g} Hz. The course refuses that as a "
            f"design rule, not because it cannot be done: Tustin would still give a stable filter, but it squeezes "
            f"every frequency into 0 .. Nyquist and would put wn at (2/T) atan(wn T/2) = "
            f"{_num(2.0 * fs * np.arctan(wn / (2.0 * fs)))} rad/s, so the discrete response would be far from "
            f"H(s) wherever the filter does its work (ZOH would fold it instead). Lower wn below {_num(nyq)} rad/s "
            f"(well below, for a faithful response) or sample faster than wn/pi = {_num(wn / np.pi)} Hz"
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
# Lessons 03 and 04: prepared data, pure compute functions, figures and sliders
# --------------------------------------------------------------------------------------
# The slider figures are kept light (fixed margins instead of tight_layout, plain tick
# labels instead of mathtext, few ticks), so that a redraw in the notebook, PNG
# included, takes about 100 ms. Everything that does not depend on the sliders is
# computed once, in :func:`prepare`.
