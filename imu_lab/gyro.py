"""The gyroscope: body rates, angles by integration, drift, and the bias (lesson 02).

Sensor model (per axis, rad/s)::

    y(t) = omega(t) + b + n(t)

``omega`` the true body rate, ``b`` a bias (nearly constant), ``n`` white noise of
density ``N`` (rad/s/sqrt(Hz)). Sampled at ``fs``, the white noise has a per-sample
standard deviation ``N sqrt(fs)``; averaged over ``tau`` seconds it falls to
``N / sqrt(tau)`` (the Allan-deviation convention, :mod:`imu_lab.noise`; the
simulator uses the same one).

Body rates and Euler-angle rates
--------------------------------
The gyro measures body rates ``(p, q, r)`` about the body axes, not the rates of
roll, pitch and yaw. For ``R = Rz(psi) Ry(theta) Rx(phi)`` (see
:mod:`imu_lab.conventions`)::

    phi_dot   = p + (q sin phi + r cos phi) tan theta
    theta_dot =      q cos phi - r sin phi
    psi_dot   =     (q sin phi + r cos phi) / cos theta

At level (``phi = theta = 0``) the two agree; at tilt they do not, and at
``theta = +/-90 deg`` (gimbal lock) the Euler rates are undefined.

Angle by integration
--------------------
``theta(t) = theta_0 + integral_0^t omega dt``, on samples ``t_k``:

* rectangle (forward Euler):  ``theta_{k+1} = theta_k + omega_k (t_{k+1} - t_k)``
* trapezoid:                  ``theta_{k+1} = theta_k + (omega_k + omega_{k+1}) / 2 (t_{k+1} - t_k)``

The trapezoid is exact for a rate that changes linearly between samples; the
rectangle lags by ``omega_dot dt / 2`` per unit time.

In 3D the attitude quaternion (body -> world, ``[w, x, y, z]``) follows
``q_dot = 1/2 q * [0, omega]``; over one step with the rate held constant::

    q_{k+1} = q_k * exp(1/2 omega dt_k),   exp(1/2 v) = [cos(|v|/2), sin(|v|/2) v / |v|]

with ``omega = omega_k`` (rectangle) or ``(omega_k + omega_{k+1}) / 2`` (trapezoid).
The increments are multiplied on the right because ``omega`` is in the body frame.

Drift
-----
Integrating ``y`` instead of ``omega`` adds an angle error

    e(t) = b t + integral_0^t n dt,

a bias grows **linearly**, ``b t``; white noise grows as an **angle random walk**
with standard deviation ``N sqrt(t)``. Together (rms over many runs)
``sqrt((b t)^2 + N^2 t)``; the bias term wins after ``t* = (N / b)^2``.

Bias from a stationary segment
------------------------------
At rest ``omega = 0``, so the mean reading is the bias, known to within the
standard error ``std / sqrt(n) = N / sqrt(T)`` for a segment of ``T`` seconds of
white noise. Stationary samples are found by thresholds on the (smoothed) rate
magnitude and on ``| |a| - g |``, kept only in runs of a minimum duration.

Units: rad/s, rad, s, m/s^2. Arrays of samples are (N,) or (N, 3), one row per sample.
Rates whose numbers fit deg/s rather than rad/s (the recording's test, 99th-percentile
``|w|`` above 40) raise a :class:`~imu_lab.validate.UnitWarning`.
"""

from __future__ import annotations

import math
import warnings
from typing import NamedTuple

import numpy as np
from scipy.integrate import cumulative_trapezoid
from scipy.ndimage import uniform_filter1d

from .conventions import G
from .units import rad_per_s
from .validate import IMULabError, finite, nonnegative, numbers, per_reading, positive, radians, vectors

_DPS = np.pi / 180.0
_METHODS = ("rectangle", "trapezoid")

#: Euler-angle rates warn within this many degrees of pitch +/-90 deg, where 1/cos(theta) passes 19.
GIMBAL_MARGIN_DEG = 3.0


class GimbalLockWarning(UserWarning):
    """Pitch near +/-90 deg: Euler-angle rates (and roll and yaw) become ill-defined there."""


# --------------------------------------------------------------------------------------
# Input checks
# --------------------------------------------------------------------------------------
def _gyr(gyr, name: str = "gyr") -> tuple[np.ndarray, bool]:
    w, single = vectors(gyr, name)
    finite(w, name)
    return rad_per_s(w, name), single


def _times(t, n: int) -> np.ndarray:
    t = numbers(t, "t")
    if t.ndim != 1 or t.size != n:
        raise IMULabError(f"t must be a 1-D array of {n} sample times (s), one per row of the rates; got shape "
                          f"{t.shape}. Pass the times of the same samples (rec.t, or rec.t[sel] with the rates' sel)")
    finite(t, "t")
    step = np.diff(t)
    if np.any(step <= 0):
        k = int(np.argmax(step <= 0)) + 1
        how = "repeats" if step[k - 1] == 0 else "steps back"
        raise IMULabError(f"t must be strictly increasing, but t[{k}] = {t[k]:g} follows t[{k - 1}] = {t[k - 1]:g} "
                          f"(time {how}); sort the samples by time and drop duplicate time stamps")
    return t


def _method(method: str) -> str:
    if method not in _METHODS:
        raise IMULabError(f"method must be 'rectangle' or 'trapezoid'; got {method!r}")
    return method


def _seconds(x, name: str, fix: str = "") -> float:
    return positive(x, name, "s", fix)


def _radians(**angles) -> None:
    """Warn (:class:`UnitWarning`) when an attitude angle exceeds a full turn, 2 pi rad: it looks like degrees."""
    for name, x in angles.items():
        radians(x, name)


# --------------------------------------------------------------------------------------
# Rates
# --------------------------------------------------------------------------------------
def rates(gyr, bias=None) -> np.ndarray:
    """The rate estimate straight from the gyro: ``omega = y - b`` (rad/s), shape of ``gyr``.

    The gyro measures rate directly, so the estimate is the reading itself, less a
    known bias (3 values, rad/s) if one is given. (Lesson 03 adds a low-pass filter.)
    """
    w, single = _gyr(gyr)
    if bias is not None:
        w = w - _bias3(bias)
    return w[0] if single else w


def _bias3(bias) -> np.ndarray:
    b = np.asarray(bias, dtype=float)
    if b.shape not in ((), (3,)):
        raise IMULabError(f"bias must be one number or 3 values (rad/s, x y z); got shape {b.shape}")
    return finite(np.broadcast_to(b, (3,)), "bias")


def euler_rate_matrix(phi, theta) -> np.ndarray:
    """The matrix ``W`` with ``[phi_dot, theta_dot, psi_dot] = W [p, q, r]`` (Z-Y-X), (3, 3) or (N, 3, 3).

    ``phi``, ``theta`` (rad) are scalars or (N,). ``W = [[1, sin phi tan theta, cos phi tan theta],
    [0, cos phi, -sin phi], [0, sin phi / cos theta, cos phi / cos theta]]``. Pitch must lie within
    +/-90 deg (+/-pi/2 rad: a larger number is likely degrees); a roll beyond a full turn (2 pi rad)
    warns (:class:`~imu_lab.validate.UnitWarning`: degrees?). Refuses |theta| within 1e-9 rad of
    90 deg, where yaw and roll rates are undefined (gimbal lock), and warns
    (:class:`GimbalLockWarning`) within :data:`GIMBAL_MARGIN_DEG` of it, where ``tan theta``
    and ``1 / cos theta`` pass 19 and amplify every error.
    """
    phi, theta = per_reading(None, phi=phi, theta=theta)
    phi, theta = np.broadcast_arrays(phi, theta)
    _radians(phi=phi)
    out = np.abs(theta) > np.pi / 2 + 1e-9
    if out.any():
        k = int(np.argmax(out.ravel()))
        raise IMULabError(
            f"theta (pitch) must lie within +/-pi/2 rad (+/-90 deg); got {theta.ravel()[k]:g} at index {k}. "
            "Angles are in rad: convert degrees with np.radians(...)"
        )
    ct = np.cos(theta)
    if np.any(np.abs(ct) < 1e-9):
        raise IMULabError(
            "pitch theta is at +/-90 deg (gimbal lock) in "
            f"{int(np.sum(np.abs(ct) < 1e-9))} sample(s): Euler-angle rates are undefined there; "
            "integrate quaternions instead (integrate_quat)"
        )
    near = np.abs(ct) < np.sin(np.radians(GIMBAL_MARGIN_DEG))
    if near.any():
        worst = float(np.degrees(np.max(np.abs(theta[near]))))
        warnings.warn(
            f"pitch theta comes within {GIMBAL_MARGIN_DEG:g} deg of +/-90 deg (gimbal lock) in {int(near.sum())} "
            f"sample(s), up to {worst:.2f} deg: tan(theta) and 1/cos(theta) reach {1 / np.min(np.abs(ct)):.0f} "
            "there, so the roll and yaw rates blow up; integrate quaternions instead (integrate_quat)",
            GimbalLockWarning, stacklevel=3,
        )
    sf, cf, tt = np.sin(phi), np.cos(phi), np.tan(theta)
    o, z = np.ones_like(phi), np.zeros_like(phi)
    rows = [o, sf * tt, cf * tt, z, cf, -sf, z, sf / ct, cf / ct]
    return np.stack(rows, axis=-1).reshape(phi.shape + (3, 3))


def euler_rates(phi, theta, gyr) -> np.ndarray:
    """Roll, pitch and yaw rates ``[phi_dot, theta_dot, psi_dot]`` (rad/s) from body rates.

    ``phi``, ``theta`` (rad) are the attitude at each sample, shape () or (N,);
    ``gyr`` the body rates ``[p, q, r]`` (rad/s), (3,) or (N, 3). Returns the shape of ``gyr``.
    See the module docstring for the equations.
    """
    w, single = _gyr(gyr)
    phi, theta = per_reading(w.shape[0], phi=phi, theta=theta)
    W = euler_rate_matrix(phi, theta)
    out = np.einsum("...ij,...j->...i", W, w)
    return out[0] if single and out.ndim == 2 else out


def body_rates(phi, theta, euler_dot) -> np.ndarray:
    """Body rates ``[p, q, r]`` (rad/s) from Euler-angle rates (the inverse of :func:`euler_rates`)::

        p = phi_dot - psi_dot sin theta
        q = theta_dot cos phi + psi_dot sin phi cos theta
        r = -theta_dot sin phi + psi_dot cos phi cos theta

    Angles beyond a full turn (2 pi rad) warn (:class:`~imu_lab.validate.UnitWarning`: degrees?).
    """
    e, single = _gyr(euler_dot, "euler_dot")
    phi, theta = np.broadcast_arrays(*per_reading(e.shape[0], phi=phi, theta=theta))
    _radians(phi=phi, theta=theta)
    sf, cf, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    fd, td, pd = e[..., 0], e[..., 1], e[..., 2]
    out = np.stack([fd - pd * st, td * cf + pd * sf * ct, -td * sf + pd * cf * ct], axis=-1)
    return out[0] if single and out.ndim == 2 else out


# --------------------------------------------------------------------------------------
# Integration
# --------------------------------------------------------------------------------------
def integrate(rate, t, angle0=0.0, method: str = "trapezoid") -> np.ndarray:
    """Angle (rad) by integrating a rate (rad/s): ``theta_k = theta_0 + sum of steps``.

    ``rate`` is (N,) or (N, k) (each column integrated on its own), ``t`` the N sample
    times (s, need not be evenly spaced), ``angle0`` the angle at ``t[0]``. ``method``
    is ``"rectangle"`` (forward Euler, ``omega_k dt_k``) or ``"trapezoid"``
    (``(omega_k + omega_{k+1}) dt_k / 2``, via scipy's ``cumulative_trapezoid``).
    Returns an array of the shape of ``rate``; its first row is ``angle0``.
    """
    w = numbers(rate, "rate")
    if w.ndim not in (1, 2) or w.shape[0] == 0:
        raise IMULabError(f"rate must have shape (N,) or (N, k), one row per sample; got {w.shape}")
    if w.ndim == 2 and 3 < w.shape[1] and w.shape[0] < w.shape[1]:
        raise IMULabError(f"rate must have one row per sample, shape (N,) or (N, k); got {w.shape}. "
                          "It looks transposed: pass rate.T")
    rad_per_s(finite(w, "rate"), "rate")
    t = _times(t, w.shape[0])
    method = _method(method)
    a0 = finite(numbers(angle0, "angle0"), "angle0")
    if a0.ndim > 1 or a0.size not in (1, w.shape[1] if w.ndim == 2 else 1):
        raise IMULabError(f"angle0 must be one angle or one per column of rate (rad); got shape {a0.shape}")
    if method == "trapezoid":
        steps = cumulative_trapezoid(w, t, axis=0, initial=0.0)
    else:
        dt = np.diff(t).reshape((-1,) + (1,) * (w.ndim - 1))
        steps = np.concatenate([np.zeros((1,) + w.shape[1:]), np.cumsum(w[:-1] * dt, axis=0)])
    return a0 + steps


def _qmul(a1, a2, b1, b2):
    """Hamilton product of quaternions held as complex pairs, ``q = z1 + z2 j``.

    With ``z1 = w + x i`` and ``z2 = y + z i`` (so ``q = w + x i + y j + z k``) and
    ``j c = conj(c) j``, the product ``(a1 + a2 j)(b1 + b2 j)`` is::

        (a1 b1 - a2 conj(b2)) + (a1 b2 + a2 conj(b1)) j

    four complex products instead of sixteen real ones, which numpy does faster.
    """
    return a1 * b1 - a2 * np.conj(b2), a1 * b2 + a2 * np.conj(b1)


def _prefix_product(z1: np.ndarray, z2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All running products ``P_k = q_0 * q_1 * ... * q_k`` of n quaternions (complex pairs, see :func:`_qmul`).

    A product of quaternions cannot be summed like angles, but it is associative, so
    pairs can be multiplied first: ``e_i = q_{2i} q_{2i+1}``, the running products of
    the ``e`` are the odd ``P``, and one more product each gives the even ones. That is
    about ``2 n`` vectorised products in ``log2(n)`` rounds instead of ``n`` Python steps.
    """
    n = z1.size
    if n == 1:
        return z1.copy(), z2.copy()
    h = n // 2
    o1, o2 = _prefix_product(*_qmul(z1[0 : 2 * h : 2], z2[0 : 2 * h : 2], z1[1 : 2 * h : 2], z2[1 : 2 * h : 2]))
    p1, p2 = np.empty_like(z1), np.empty_like(z2)
    p1[0], p2[0] = z1[0], z2[0]
    p1[1 : 2 * h : 2], p2[1 : 2 * h : 2] = o1, o2  # P_1, P_3, ...
    n_even = (n - 1) // 2  # P_2, P_4, ... = P_1 q_2, P_3 q_4, ...
    if n_even:
        p1[2::2], p2[2::2] = _qmul(o1[:n_even], o2[:n_even], z1[2::2], z2[2::2])
    return p1, p2


# Taylor coefficients of cos(h) and sin(h) / h in powers of u = h^2: (-1)^j / (2j)! and (-1)^j / (2j + 1)!
_COS = tuple((-1) ** j / math.factorial(2 * j) for j in range(7))
_SINC = tuple((-1) ** j / math.factorial(2 * j + 1) for j in range(7))


def _half_angle(angle2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``cos(a/2)`` and ``sin(a/2) / a`` from the squared angle ``a^2`` of one step (rad^2).

    One step turns by a small angle (|omega| dt is 0.01 rad at 115 deg/s and 200 Hz),
    where seven terms of the Taylor series are exact to rounding for ``a/2 <= 0.25 rad``
    and cost less than np.cos and np.sin; the few larger steps use the functions.
    """
    u = 0.25 * angle2
    c = np.full_like(u, _COS[-1])
    k = np.full_like(u, _SINC[-1])
    for cc, ks in zip(_COS[-2::-1], _SINC[-2::-1], strict=True):  # Horner
        c *= u
        c += cc
        k *= u
        k += ks
    k *= 0.5
    big = np.flatnonzero(u > 0.0625)
    if big.size:
        a = np.sqrt(angle2[big])
        c[big] = np.cos(0.5 * a)
        k[big] = np.sin(0.5 * a) / a
    return c, k


def _increments(w: np.ndarray, t: np.ndarray, method: str) -> tuple[np.ndarray, np.ndarray]:
    """The N-1 step quaternions ``exp(1/2 omega dt_k)`` as complex pairs ``(w + x i, y + z i)``."""
    dt = np.diff(t)
    if method == "trapezoid":
        v = (w[:-1] + w[1:]) * (0.5 * dt)[:, None]
    else:
        v = w[:-1] * dt[:, None]
    c, k = _half_angle(np.einsum("ij,ij->i", v, v))
    z1 = np.empty(c.size, dtype=complex)
    z2 = np.empty(c.size, dtype=complex)
    z1.real = c
    z1.imag = k * v[:, 0]
    z2.real = k * v[:, 1]
    z2.imag = k * v[:, 2]
    return z1, z2


def integrate_quat(gyr, t, q0=(1.0, 0.0, 0.0, 0.0), method: str = "trapezoid") -> np.ndarray:
    """Attitude quaternions (N, 4) from body rates (N, 3, rad/s) at times ``t`` (s).

    ``q_{k+1} = q_k * exp(1/2 omega dt_k)`` starting from ``q0`` ([w, x, y, z], body ->
    world, the attitude at ``t[0]``); ``omega`` is the rate at the start of each step
    (``"rectangle"``) or the mean of its two ends (``"trapezoid"``). Exact when the rate
    is constant over each step, so for any constant body rate. The running product is
    formed pairwise (:func:`_prefix_product`): 10^6 samples take tens of milliseconds.
    """
    w, _ = _gyr(gyr)
    t = _times(t, w.shape[0])
    method = _method(method)
    q0 = numbers(q0, "q0")
    if q0.shape != (4,) or not np.all(np.isfinite(q0)) or not np.any(q0):
        raise IMULabError(f"q0 must be one attitude quaternion [w, x, y, z]: 4 finite values, not all 0; got "
                          f"{q0.tolist()}. Use (1, 0, 0, 0) to start level with heading 0")
    q0 = q0 / np.linalg.norm(q0)
    out = np.empty((w.shape[0], 2), dtype=complex)  # viewed as (N, 4) floats [w, x, y, z] below
    out[0] = q0[0] + 1j * q0[1], q0[2] + 1j * q0[3]
    if w.shape[0] > 1:
        z1, z2 = _increments(w, t, method)
        z1[:1], z2[:1] = _qmul(out[0, :1], out[0, 1:], z1[:1], z2[:1])  # q0 * e_0, then * e_1 * ...
        out[1:, 0], out[1:, 1] = _prefix_product(z1, z2)
    return out.view(float)


# --------------------------------------------------------------------------------------
# Drift prediction
# --------------------------------------------------------------------------------------
def bias_drift(t, bias) -> np.ndarray:
    """Angle error (rad) of a constant bias ``b`` (rad/s) after ``t`` seconds: ``b t``."""
    return np.asarray(bias, dtype=float) * np.asarray(t, dtype=float)


def random_walk_drift(t, noise_density) -> np.ndarray:
    """Standard deviation (rad) of the angle random walk of white rate noise: ``N sqrt(t)``.

    ``noise_density`` N in rad/s/sqrt(Hz) (= rad/sqrt(s)); ``t`` in s, >= 0.
    """
    t = finite(numbers(t, "t"), "t")
    if np.any(t < 0):
        raise IMULabError("random_walk_drift: times must be >= 0 (s since the integration started)")
    return _density(noise_density) * np.sqrt(t)


def _density(noise_density) -> float:
    return nonnegative(noise_density, "noise_density", "rad/s/sqrt(Hz)",
                       "It is the white-noise density N of the datasheet, in rad (not deg)")


def total_drift(t, bias, noise_density) -> np.ndarray:
    """Rms angle error (rad) over many runs: ``sqrt((b t)^2 + N^2 t)``."""
    return np.hypot(bias_drift(t, bias), random_walk_drift(t, noise_density))


def wander_drift(t, std, corr_time, rest_s: float = 0.0) -> np.ndarray:
    """Rms angle error (rad) after ``t`` s from a bias that wanders, less its mean over the first ``rest_s`` s.

    The wander is a first-order Gauss-Markov process (stationary std ``std`` in rad/s,
    correlation time ``corr_time`` Tc in s, autocovariance ``std^2 exp(-|dt| / Tc)``), as in
    the course's simulator. With ``F(a, b)`` the double integral of the autocovariance over
    ``[0, a] x [0, b]``::

        F(a, a) = 2 std^2 Tc (a - Tc (1 - exp(-a/Tc)))
        F(a, b) = F(b, b) + std^2 Tc^2 (1 - exp(-b/Tc)) (1 - exp(-(a - b)/Tc))      (a >= b)

    the error ``e(t) = integral_0^t (b(u) - b_rest) du``, with ``b_rest`` the mean over the
    rest, has the variance ``F(t, t) - 2 (t/R) F(t, R) + (t/R)^2 F(R, R)`` (``R = rest_s``;
    ``F(t, t)`` alone for ``rest_s = 0``). For ``t >> Tc`` it grows like
    ``std sqrt(2 Tc t)``, a random walk; for ``t << Tc`` like a constant bias, ``std t``.
    """
    t = finite(numbers(t, "t"), "t")
    if np.any(t < 0):
        raise IMULabError("wander_drift: times must be >= 0 (s since the integration started)")
    s2 = nonnegative(std, "std", "rad/s", "It is the wander's standard deviation, in rad/s (not deg/h)") ** 2
    tc = _seconds(corr_time, "corr_time", "It is the wander's correlation time, e.g. 100")
    r = nonnegative(rest_s, "rest_s", "s", "It is the length of the rest the bias was estimated on")

    def f_same(a):
        return 2.0 * s2 * tc * (a - tc * -np.expm1(-a / tc))

    def f(a, b):
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        return f_same(lo) + s2 * tc**2 * -np.expm1(-lo / tc) * -np.expm1(-(hi - lo) / tc)

    var = f_same(t) if r == 0 else f_same(t) - 2.0 * (t / r) * f(t, r) + (t / r) ** 2 * f_same(r)
    return np.sqrt(np.maximum(var, 0.0))


def crossover_time(bias, noise_density) -> float:
    """The time (s) after which the bias term outgrows the random walk: ``t* = (N / b)^2``.

    ``inf`` for ``b = 0`` (without a bias the random walk always wins); ``0`` for ``N = 0``
    (the bias wins from the start). Only the bias's size counts, not its sign.
    """
    b = finite(numbers(bias, "bias"), "bias")
    if b.ndim:
        raise IMULabError(f"bias must be one number (rad/s, one axis); got shape {b.shape}: call once per axis")
    n = _density(noise_density)
    if b == 0:
        return float("inf")
    return float((n / b) ** 2)


# --------------------------------------------------------------------------------------
# Stationary segments and the bias
# --------------------------------------------------------------------------------------
def _fs(t: np.ndarray) -> float:
    return 1.0 / float(np.median(np.diff(t)))


def stationary_mask(
    gyr, acc, t, rate_threshold: float = 0.5 * _DPS, acc_threshold: float = 0.5, window: float = 0.2,
    bias=None, g: float = G,
) -> np.ndarray:
    """Samples (N,) bool where the sensor looks still.

    Both readings are first averaged over ``window`` seconds (centred), then a sample is
    still when ``|omega - b| < rate_threshold`` (rad/s) and ``| |a| - g | < acc_threshold``
    (m/s^2). ``bias`` (rad/s, 3 values) defaults to 0: a MEMS gyro's zero-rate offset
    can reach several deg/s, so without it the rate threshold must lie above it
    (:func:`detect_stationary` handles this with two passes). A horizontal acceleration
    changes ``|a|`` only to second order, ``a_h^2 / (2 g)``: a level body sliding on a
    table can look still.
    """
    w, _ = _gyr(gyr)
    a, _ = vectors(acc, "acc")
    finite(a, "acc")
    if a.shape != w.shape:
        raise IMULabError(f"gyr and acc must have the same shape; got {w.shape} and {a.shape}")
    t = _times(t, w.shape[0])
    rate_threshold = positive(rate_threshold, "rate_threshold", "rad/s", "For 0.5 deg/s pass np.radians(0.5)")
    acc_threshold = positive(acc_threshold, "acc_threshold", "m/s^2")
    window, g = _seconds(window, "window"), positive(g, "g", "m/s^2")
    if w.shape[0] < 2:
        raise IMULabError("stationary_mask needs at least 2 samples")
    size = max(1, int(round(window * _fs(t))))
    ws = uniform_filter1d(w, size, axis=0, mode="nearest")
    acs = uniform_filter1d(a, size, axis=0, mode="nearest")
    if bias is not None:
        ws = ws - _bias3(bias)
    return (np.linalg.norm(ws, axis=1) < rate_threshold) & (np.abs(np.linalg.norm(acs, axis=1) - g) < acc_threshold)


def stationary_segments(mask, t, min_duration: float = 2.0) -> list[tuple[float, float]]:
    """Runs of True in ``mask`` lasting at least ``min_duration`` s, as (first, last) sample times (s)."""
    m = np.asarray(mask, dtype=bool)
    if m.ndim != 1:
        raise IMULabError(f"mask must be 1-D, one bool per sample; got shape {m.shape}")
    t = _times(t, m.size)
    min_duration = _min_duration(min_duration)
    edges = np.diff(np.concatenate([[0], m.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(float(t[i]), float(t[j])) for i, j in zip(starts, stops, strict=True) if t[j] - t[i] >= min_duration]


def _min_duration(x) -> float:
    return _seconds(x, "min_duration", "It is the shortest still run to keep; a bias needs a few seconds, e.g. 2.0")


def segments_mask(t, segments) -> np.ndarray:
    """Samples (N,) bool inside any of the ``(t0, t1)`` segments (s, both ends included)."""
    t = np.asarray(t, dtype=float)
    m = np.zeros(t.shape, dtype=bool)
    for t0, t1 in segments:
        m |= (t >= t0) & (t <= t1)
    return m


def _argument_order(gyr, acc, t) -> None:
    """Refuse, naming the order ``(gyr, acc, t)``, arguments that look swapped."""
    order = "Pass them in the order detect_stationary(gyr, acc, t), e.g. detect_stationary(rec.gyr, rec.acc, rec.t)"
    shapes = [np.shape(a) for a in (gyr, acc, t)]
    if len(shapes[2]) != 1:
        raise IMULabError(f"t must be 1-D, one time (s) per sample; got shapes gyr {shapes[0]}, acc {shapes[1]}, "
                          f"t {shapes[2]}. {order}")
    if any(len(sh) != 2 or sh[1] != 3 for sh in shapes[:2]):
        return  # the shape checks that follow name the problem
    try:
        norm_w, norm_a = (float(np.median(np.linalg.norm(np.asarray(a, dtype=float), axis=1))) for a in (gyr, acc))
    except (TypeError, ValueError):
        return  # not numbers: the checks that follow say so
    if abs(norm_w - G) < 0.3 * G and norm_a < 0.3 * G:
        raise IMULabError(f"gyr and acc look swapped: the 'gyr' readings have a median magnitude of {norm_w:.2f} "
                          f"(like gravity, {G:.2f} m/s^2) and the 'acc' readings {norm_a:.2f} (like body rates in "
                          f"rad/s). {order}")


class Stationary(NamedTuple):
    """What :func:`detect_stationary` found: the mask (N,), the segments (s) and the first-pass bias (rad/s)."""

    mask: np.ndarray
    segments: list[tuple[float, float]]
    first_bias: np.ndarray


def detect_stationary(
    gyr, acc, t, rate_threshold: float = 0.5 * _DPS, acc_threshold: float = 0.5, min_duration: float = 2.0,
    window: float = 0.2, first_pass: float = 10.0 * _DPS, g: float = G,
) -> Stationary:
    """Find the stationary segments of a recording, in two passes.

    1. With no bias known, threshold the rate at ``first_pass`` (rad/s; above the
       zero-rate offset of the part, +/-5 deg/s per axis for the course's gyro) and take
       the median reading of the still runs as a first bias.
    2. Threshold again at ``rate_threshold`` around that bias; keep runs of at least
       ``min_duration`` s.

    See :func:`stationary_mask` for the thresholds. Raises :class:`IMULabError` when no
    still run is long enough, and when the arguments look out of order (``t`` not 1-D, or a
    gyro reading about ``g`` beside an accelerometer reading about 0: acc and gyr swapped).
    """
    _argument_order(gyr, acc, t)
    w, _ = _gyr(gyr)
    t = _times(t, w.shape[0])
    min_duration = _min_duration(min_duration)
    first_pass = positive(first_pass, "first_pass", "rad/s", "For 10 deg/s pass np.radians(10)")
    loose = segments_mask(t, stationary_segments(
        stationary_mask(w, acc, t, first_pass, acc_threshold, window, None, g), t, min_duration))
    if not loose.any():
        raise IMULabError(
            f"no still stretch of at least {min_duration:g} s was found (rate below {np.degrees(first_pass):.1f} deg/s "
            f"and | |a| - g | below {acc_threshold:g} m/s^2); record a few seconds at rest or loosen the thresholds"
        )
    first_bias = np.median(w[loose], axis=0)
    mask = stationary_mask(w, acc, t, rate_threshold, acc_threshold, window, first_bias, g)
    segs = stationary_segments(mask, t, min_duration)
    return Stationary(segments_mask(t, segs), segs, first_bias)


class BiasEstimate(NamedTuple):
    """A bias estimate (rad/s, 3 values), its standard error (rad/s) and the number of samples used."""

    bias: np.ndarray
    stderr: np.ndarray
    n: int


def estimate_bias(gyr, mask=None) -> BiasEstimate:
    """The gyro bias as the mean reading over still samples (``mask``; all samples if None).

    Standard error ``std / sqrt(n)`` per axis: for white noise of density N over T
    seconds that is ``N / sqrt(T)``. A slowly wandering bias (bias instability) is
    not in it.
    """
    w, _ = _gyr(gyr)
    n = w.shape[0]
    if mask is not None:
        mask = np.asarray(mask)
        if mask.dtype != bool:
            raise IMULabError(f"mask must be True/False per sample (dtype bool); got dtype {mask.dtype}. "
                              "For sample indices idx, pass m = np.zeros(len(gyr), bool); m[idx] = True")
        if mask.shape != (n,):
            raise IMULabError(f"mask must have one entry per sample, shape ({n},); got {mask.shape}")
        w = w[mask]
    if w.shape[0] < 2:
        raise IMULabError(
            f"estimate_bias needs at least 2 still samples; the mask selects {w.shape[0]} of {n}. Find still "
            "samples with detect_stationary(gyr, acc, t).mask, or record a few seconds at rest"
        )
    return BiasEstimate(w.mean(axis=0), w.std(axis=0, ddof=1) / np.sqrt(w.shape[0]), int(w.shape[0]))


def remove_bias(gyr, bias) -> np.ndarray:
    """``gyr - bias``: the readings with a bias (rad/s, one number or 3 values) taken off."""
    return rates(gyr, bias)
