"""The complementary filter: accelerometer and magnetometer with the gyroscope (lesson 07).

Two estimates of each angle, each good where the other is bad:

* the **absolute** angle ``y`` (roll and pitch from gravity, :mod:`imu_lab.tilt`; yaw from the
  calibrated, tilt-compensated magnetometer, :mod:`imu_lab.heading`) has no drift, but it is
  noisy and a linear acceleration or a magnetic disturbance bends it;
* the **integrated rate** ``integral omega dt`` (:mod:`imu_lab.gyro`) is smooth and follows
  fast motion, but it drifts: a bias ``b`` grows as ``b t``.

The linear view
---------------
Pass the absolute angle through a low-pass and the integrated rate through a high-pass that
add up to one::

    LP(s) = 1 / (tau s + 1),      HP(s) = tau s / (tau s + 1),      LP(s) + HP(s) = 1

    x = LP y + HP (1/s) omega  =  LP (y + tau omega)

An angle that both sensors measure correctly comes through unchanged at every frequency
(``LP + HP = 1``): the filter only chooses *which* sensor to believe at which frequency.
Below the **crossover** ``w_c = 1 / tau`` (rad/s, ``f_c = 1 / (2 pi tau)`` Hz) the absolute
sensor wins, above it the gyro; at ``w_c`` both have magnitude ``1/sqrt(2)`` (-3 dB) and
phase -45 and +45 deg. The second form needs no integrator: ``HP (1/s) = tau LP``.

What each error becomes (first-order theory, for ``tau`` much longer than a sample):

* a constant gyro bias ``b`` (rad/s): the integrated ramp ``b t`` through HP settles at a
  constant error ``b tau`` instead of growing;
* white accelerometer-angle noise of ``sigma`` per sample at ``fs`` Hz: through LP it
  leaves about ``sigma sqrt(1 / (2 tau fs))``;
* white gyro noise of density ``N`` (rad/s/sqrt(Hz)): the angle random walk is capped at
  about ``N sqrt(tau / 2)``;
* a linear acceleration ``a(t)`` bends the accelerometer's tilt by about ``a / g`` (rad);
  LP averages it over about ``tau``: a move that gains and loses a speed ``v`` leaves a
  peak error of about ``v / (g tau)`` when ``tau`` is longer than the move.

Short ``tau``: noise and acceleration leak in. Long ``tau``: the gyro's bias and drift do.

The linear filter is built with python-control (:func:`lowpass`, :func:`highpass`,
discretised by :func:`pair` with ``control.sample_system``) and run with
``scipy.signal.lfilter`` on the discrete coefficients (:func:`linear`). It treats the body
rates ``p, q, r`` as the rates of roll, pitch and yaw, which holds only near level
attitude (:mod:`imu_lab.gyro`, Euler-angle rates), and roll and yaw are unwrapped first.

The recursive filter (large angles)
-----------------------------------
:func:`recursive` runs one step per sample: predict with the gyro through the body-to-Euler
rate matrix ``W(phi, theta)``, correct roll and pitch with gravity and the heading with the
tilt-compensated field, each on the wrapped difference with ``k = 1 - exp(-dt / tau)``, and
(with ``tau_bias``) learn the gyro bias. It holds at any attitude but pitch +/-90 deg; its
steps, one small function each, and their equations are in :mod:`imu_lab.complementary`
(re-exported here with :data:`TAU`, :func:`time_constant`, :func:`rest_bias` and :class:`Estimate`).

Every function takes the crossover as ``tau`` (s); for a crossover frequency ``f_c`` (Hz) pass
``tau=time_constant(crossover_hz=f_c)``.

Conventions (:mod:`imu_lab.conventions`): world NWU, ``R = Rz(psi) Ry(theta) Rx(phi)`` body ->
world, accelerometer +g on the up axis at rest, body rates ``p, q, r`` in rad/s, angles in rad,
``tau`` in s, frequencies in rad/s (``*_hz`` in Hz). Errors against a ground truth are
estimate minus truth, roll and heading wrapped to (-pi, pi].
"""

from __future__ import annotations

import math

import control as ct
import numpy as np
from scipy import signal

from .complementary import _TWO_PI, _below_nyquist, _bias3, _fs

# the crossover and the recursive filter are in imu_lab.complementary; fusion.recursive etc. name them here too
from .complementary import MAX_BIAS as MAX_BIAS
from .complementary import TAU as TAU
from .complementary import TAU_HEADING as TAU_HEADING
from .complementary import Estimate as Estimate
from .complementary import recursive as recursive
from .complementary import rest_bias as rest_bias
from .complementary import time_constant as time_constant
from .conventions import wrap_angle
from .tilt import _exact
from .units import rad_per_s
from .validate import IMULabError, finite, nonnegative, numbers, positive, vectors

_METHODS = ("tustin", "zoh")


# --------------------------------------------------------------------------------------
# Parameters
# --------------------------------------------------------------------------------------
def crossover(tau: float) -> float:
    """The crossover frequency ``w_c = 1 / tau`` (rad/s), where ``|LP| = |HP| = 1/sqrt(2)``."""
    return 1.0 / time_constant(tau)


def crossover_hz(tau: float) -> float:
    """The crossover frequency in Hz, ``f_c = 1 / (2 pi tau)``."""
    return crossover(tau) / _TWO_PI


# --------------------------------------------------------------------------------------
# The linear view: two first-order filters that sum to one
# --------------------------------------------------------------------------------------
def lowpass(tau: float) -> ct.TransferFunction:
    """``LP(s) = 1 / (tau s + 1)``: the filter on the absolute angle (tau in s)."""
    tau = time_constant(tau)
    return ct.tf([1.0], [tau, 1.0])


def highpass(tau: float) -> ct.TransferFunction:
    """``HP(s) = tau s / (tau s + 1) = 1 - LP(s)``: the filter on the integrated rate (tau in s)."""
    tau = time_constant(tau)
    return ct.tf([tau, 0.0], [tau, 1.0])


def pair(tau: float, fs: float | None = None, method: str = "tustin") -> tuple[ct.TransferFunction, ...]:
    """``(LP, HP)``, continuous, or discretised at ``fs`` (Hz) by ``method`` ("tustin" or "zoh").

    Both discretisations are linear in the system, so the discrete pair still sums to one
    exactly: ``LP_d(z) + HP_d(z) = 1``.
    """
    lp, hp = lowpass(tau), highpass(tau)
    if fs is None:
        return lp, hp
    if method not in _METHODS:
        raise IMULabError(f"method must be 'tustin' or 'zoh'; got {method!r}")
    fs = _fs(fs)
    _below_nyquist(time_constant(tau), fs)
    dt = 1.0 / fs
    return ct.sample_system(lp, dt, method=method), ct.sample_system(hp, dt, method=method)


def _ba(sysd) -> tuple[np.ndarray, np.ndarray]:
    # python-control holds polynomials in z; lfilter wants them in z^-1 (pad b to a's length)
    num, den = ct.tfdata(sysd)
    b = np.atleast_1d(np.asarray(num[0][0], float))
    a = np.trim_zeros(np.atleast_1d(np.asarray(den[0][0], float)), "f")
    b = np.concatenate([np.zeros(a.size - b.size), b])
    return b / a[0], a / a[0]


def coefficients(tau: float, fs: float, method: str = "tustin") -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The lfilter coefficients ``{"lp": (b, a), "hp": (b, a)}`` of the discrete pair (:func:`pair`)."""
    lpd, hpd = pair(tau, fs, method)
    return {"lp": _ba(lpd), "hp": _ba(hpd)}


def _same_shape(angle, rate) -> tuple[np.ndarray, np.ndarray]:
    y = numbers(angle, "angle")
    w = numbers(rate, "rate")
    if y.ndim not in (1, 2):
        raise IMULabError(f"angle must have shape (N,) or (N, k), one row per sample; got {y.shape}")
    if y.ndim == 2 and 3 < y.shape[1] and y.shape[0] < y.shape[1]:
        raise IMULabError(f"angle must have one row per sample, shape (N, k); got {y.shape}. It looks transposed: "
                          "pass angle.T and rate.T")
    if y.shape != w.shape:
        raise IMULabError(f"angle and rate must have the same shape, one row per sample; got {y.shape} and "
                          f"{w.shape}. Pass one rate column per angle column, on the same time stamps")
    if y.shape[0] < 2:
        raise IMULabError(f"the filter needs at least 2 samples; got {y.shape[0]}")
    return finite(y, "angle"), rad_per_s(finite(w, "rate"), "rate")


def linear(angle, rate, fs: float, tau: float, method: str = "tustin", initial: str = "first",
           wrap: bool = False) -> np.ndarray:
    """The linear complementary filter ``x = LP y + HP (integral omega dt)`` (rad), run with lfilter.

    ``angle`` ``y`` (rad) and ``rate`` ``omega`` (rad/s): arrays of one shape, (N,) or (N, k)
    (each column filtered on its own), sampled at ``fs`` Hz. The rate is integrated by the
    trapezoid rule (which is Tustin's integrator, so with ``method="tustin"`` this equals
    ``LP (y + tau omega)`` exactly). ``initial="first"`` starts the filter settled on the
    first angle at rest; ``"zero"`` from a zero state, as ``control.forced_response`` does.
    ``wrap=True`` (for roll or heading) unwraps the angle first and wraps the result to
    (-pi, pi].
    """
    y, w = _same_shape(angle, rate)
    fs = _fs(fs)
    if initial not in ("first", "zero"):
        raise IMULabError(f"initial must be 'first' or 'zero'; got {initial!r}")
    if wrap:
        y = np.unwrap(y, axis=0)
    c = coefficients(tau, fs, method)
    # time along the last axis, each column contiguous: lfilter is several times faster that way
    x = _blend(np.ascontiguousarray(y.T), np.ascontiguousarray(w.T), c, 1.0 / fs, initial).T
    return wrap_angle(x) if wrap else x


def _blend(y: np.ndarray, w: np.ndarray, c: dict, dt: float, initial: str = "first") -> np.ndarray:
    """``LP y + HP (integral w dt)`` along the last axis of checked arrays, (N,) or (k, N) rows, ``c`` the coefficients.

    The rate is integrated by the trapezoid rule, as ``cumulative_trapezoid(w, dx=dt, initial=0)`` does it.
    Since ``HP = 1 - LP`` (exactly, for the discrete pair too), ``LP y + HP turned = turned + LP (y - turned)``:
    one filter pass instead of two, equal to rounding (``c["hp"]`` is not needed).
    """
    bl, al = c["lp"]
    x = np.empty_like(w)  # first the integrated rate ("turned"), then the result in its place
    x[..., 0] = 0.0
    step = w[..., 1:] + w[..., :-1]
    step *= dt
    step /= 2.0
    np.cumsum(step, axis=-1, out=x[..., 1:])
    v = y - x
    if initial == "zero":
        x += signal.lfilter(bl, al, v, axis=-1)
    else:  # settled on y[0] (the integrated rate starts at 0, so the high-pass starts from rest)
        x += signal.lfilter(bl, al, v, axis=-1, zi=signal.lfilter_zi(bl, al) * v[..., :1])[0]
    return x


def tilt_linear(acc, gyr, fs: float, tau: float, bias=None, method: str = "tustin") -> tuple[np.ndarray, np.ndarray]:
    """Roll and pitch (rad) by the linear filter: ``tilt_exact(acc)`` with the body rates ``p, q``.

    Small-angle view: ``p`` and ``q`` are taken as the rates of roll and pitch, true only
    near level. ``bias`` (rad/s, 3 values) is subtracted from ``gyr`` first.
    """
    w, _ = vectors(gyr, "gyr")
    a, _ = vectors(acc, "acc")
    rad_per_s(finite(w, "gyr"), "gyr")
    if a.shape != w.shape:
        raise IMULabError(f"acc and gyr must have the same shape (N, 3); got {a.shape} and {w.shape}")
    finite(a, "acc")
    b = np.zeros(3) if bias is None else _bias3(bias)
    if w.shape[0] < 2:
        raise IMULabError(f"the filter needs at least 2 samples; got {w.shape[0]}")
    if method not in _METHODS:
        raise IMULabError(f"method must be 'tustin' or 'zoh'; got {method!r}")
    return _tilt_linear(a, w, _fs(fs), tau, b, method)


def _tilt_linear(a: np.ndarray, w: np.ndarray, fs: float, tau: float, b: np.ndarray, method: str = "tustin"):
    """:func:`tilt_linear` of checked arrays (a Recording's) and bias (3,); ``tau`` is checked here."""
    c = coefficients(tau, fs, method)
    # each signal a contiguous row of (2, N), written in place: lfilter is several times faster that way
    angles, rates = np.empty((2, w.shape[0])), np.empty((2, w.shape[0]))
    _exact(a, out=angles)
    # roll only needs unwrapping when the body can be upside down (|phi| past 90 deg)
    upside = bool(max(angles[0].max(), -angles[0].min()) > 0.5 * math.pi)
    if upside:
        angles[0] = np.unwrap(angles[0])
    np.subtract(w[:, 0], b[0], out=rates[0])
    np.subtract(w[:, 1], b[1], out=rates[1])
    x = _blend(angles, rates, c, 1.0 / fs)
    return (wrap_angle(x[0]) if upside else x[0]), x[1]


# --------------------------------------------------------------------------------------
# Theory of the errors (first order, tau >> 1 / fs)
# --------------------------------------------------------------------------------------
def bias_error(bias: float, tau: float) -> float:
    """Steady angle error (rad) of a constant gyro bias ``b`` (rad/s): ``b tau``."""
    return float(finite(numbers(bias, "bias"), "bias")) * time_constant(tau)


def noise_left(sigma: float, fs: float, tau: float) -> float:
    """What white angle noise of ``sigma`` per sample (rad) keeps after LP: ``sigma sqrt((1 - a) / (1 + a))``.

    ``a = exp(-1 / (tau fs))`` is the discrete pole; for ``tau fs >> 1`` this is
    ``sigma sqrt(1 / (2 tau fs))``.
    """
    a = math.exp(-1.0 / (time_constant(tau) * _fs(fs)))
    return nonnegative(sigma, "sigma", "rad, a standard deviation") * math.sqrt((1.0 - a) / (1.0 + a))


def random_walk_cap(noise_density: float, tau: float) -> float:
    """Standard deviation (rad) left of the gyro's angle random walk: ``N sqrt(tau / 2)``."""
    n = nonnegative(noise_density, "noise_density", "rad/s/sqrt(Hz)", "Pass the datasheet's N in rad, not deg")
    return n * math.sqrt(time_constant(tau) / 2.0)


def acceleration_leak(speed: float, tau: float, g: float = 9.80665) -> float:
    """Peak tilt error (rad) of a move that gains and loses ``speed`` (m/s) in less than ``tau``: ``v / (g tau)``."""
    v = nonnegative(speed, "speed", "m/s, the speed gained and lost")
    return v / (positive(g, "g", "m/s^2") * time_constant(tau))
