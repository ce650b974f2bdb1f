"""The gyroscope: body rates, and angles by integrating them (lesson 02).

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

How the integrated angle drifts, and the bias from a still stretch: :mod:`imu_lab.drift`.

Units: rad/s, rad, s, m/s^2. Arrays of samples are (N,) or (N, 3), one row per sample.
Rates whose numbers fit deg/s rather than rad/s (the recording's test, 99th-percentile
``|w|`` above 40) raise a :class:`~imu_lab.validate.UnitWarning`, and so do time stamps that
look like ms (:data:`SLOW_STEP_S`); rates beyond any body's (:data:`MAX_RATE`) are refused.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy.integrate import cumulative_trapezoid

from .units import rad_per_s
from .validate import IMULabError, UnitWarning, caller_level, finite, numbers, per_reading, positive, radians, vectors

_DPS = np.pi / 180.0
_METHODS = ("rectangle", "trapezoid")

#: Euler-angle rates warn within this many degrees of pitch +/-90 deg, where 1/cos(theta) passes 19.
GIMBAL_MARGIN_DEG = 3.0

#: rad/s: refused beyond (95,000 rpm; a MEMS gyro's full scale is 35 rad/s): a corrupted column, not a motion.
MAX_RATE = 1e4

#: Time stamps warn as ms when more than SLOW_LOG_SAMPLES of them step by SLOW_STEP_S (s) or more on average:
#: 2 Hz or slower for over 8 minutes, too slow for an IMU log (a 200 Hz log in ms steps by 5).
SLOW_STEP_S, SLOW_LOG_SAMPLES = 0.5, 1000


class GimbalLockWarning(UserWarning):
    """Pitch near +/-90 deg: Euler-angle rates (and roll and yaw) become ill-defined there."""


# --------------------------------------------------------------------------------------
# Input checks
# --------------------------------------------------------------------------------------
def _gyr(gyr, name: str = "gyr") -> tuple[np.ndarray, bool]:
    w, single = vectors(gyr, name)
    return _rates(w, name), single


def _rates(w: np.ndarray, name: str) -> np.ndarray:
    """Refuse NaN, inf and rates beyond :data:`MAX_RATE`; warn about deg/s (:func:`imu_lab.units.rad_per_s`)."""
    finite(w, name)
    peak = max(float(w.max()), -float(w.min())) if w.size else 0.0
    if peak > MAX_RATE:
        k = np.unravel_index(int(np.argmax(np.abs(w))), w.shape)
        raise IMULabError(
            f"{name} reaches {peak:.3g} rad/s (at index {tuple(int(i) for i in k)}), beyond any body's rate: a MEMS "
            f"gyro's full scale is 35 rad/s (2000 deg/s) and imu-lab refuses more than {MAX_RATE:g} rad/s, where "
            "the angle of one step loses its digits or overflows. Is the column corrupted, or in another unit "
            "(raw counts: divide by the sensitivity, LSB per rad/s)?")
    # rad_per_s warns only where some |w| passes 40 rad/s: with every row's |w| below that, skip its own max pass
    return w if peak * math.sqrt(w.shape[-1] if w.ndim > 1 else 1) <= 40.0 else rad_per_s(w, name)


def _times(t, n: int) -> np.ndarray:
    t = numbers(t, "t")
    if t.ndim != 1 or t.size != n:
        raise IMULabError(f"t must be a 1-D array of {n} sample times (s), one per row of the rates; got shape "
                          f"{t.shape}. Pass the times of the same samples (rec.t, or rec.t[sel] with the rates' sel)")
    finite(t, "t")
    with np.errstate(over="ignore"):  # steps beyond 1e308 s are refused below, by name
        step = np.diff(t)
        span = float(t[-1] - t[0]) if n else 0.0
    if np.any(step <= 0):
        k = int(np.argmax(step <= 0)) + 1
        how = "repeats" if step[k - 1] == 0 else "steps back"
        raise IMULabError(f"t must be strictly increasing, but t[{k}] = {t[k]:g} follows t[{k - 1}] = {t[k - 1]:g} "
                          f"(time {how}); sort the samples by time and drop duplicate time stamps")
    if not np.isfinite(span):
        raise IMULabError(f"t spans {t[0]:g} to {t[-1]:g} s, a time step too long to hold as a number; pass t - t[0]")
    if n > SLOW_LOG_SAMPLES and span >= SLOW_STEP_S * (n - 1):
        _slow_times(span / (n - 1), n)
    return t


def _slow_times(step: float, n: int) -> None:
    """Warn (:class:`UnitWarning`) that time stamps stepping by ``step`` (read as s) look like ms (or us, ns)."""
    fit = next((u for u in (("ms", 1e3, "1e3"), ("us", 1e6, "1e6"), ("ns", 1e9, "1e9")) if 1 <= u[1] / step <= 2e4), 0)
    fits = f"as {fit[0]} it is {fit[1] / step:.4g} Hz: pass t / {fit[2]}" if fit else "convert t to seconds"
    warnings.warn(
        f"t looks like milliseconds (or another unit), not seconds: its {n} time stamps step by {step:.3g} on "
        f"average, which read as seconds is {1 / step:.3g} Hz over {step * (n - 1) / 3600:.3g} h, too slow for "
        f"an IMU log; {fits} (if these really are seconds, ignore imu_lab.validate.UnitWarning)",
        UnitWarning, stacklevel=caller_level())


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
    b = numbers(bias, "bias")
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
    _rates(w, "rate")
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
    with np.errstate(over="ignore"):  # the norm of 1e308s overflows, of 1e-320s underflows: scale them first
        if not 0 < np.linalg.norm(q0) < np.inf:
            q0 = q0 / np.abs(q0).max()
    q0 = q0 / np.linalg.norm(q0)
    out = np.empty((w.shape[0], 2), dtype=complex)  # viewed as (N, 4) floats [w, x, y, z] below
    out[0] = q0[0] + 1j * q0[1], q0[2] + 1j * q0[3]
    if w.shape[0] > 1:
        z1, z2 = _increments(w, t, method)
        z1[:1], z2[:1] = _qmul(out[0, :1], out[0, 1:], z1[:1], z2[:1])  # q0 * e_0, then * e_1 * ...
        out[1:, 0], out[1:, 1] = _prefix_product(z1, z2)
        if not np.isfinite(out[-1]).all():  # a non-finite step spoils every product after it: one look suffices
            raise IMULabError(_overflow(w, t))
    return out.view(float)


def _overflow(w: np.ndarray, t: np.ndarray) -> str:
    """Why :func:`integrate_quat` overflowed: the step whose angle ``|omega| dt`` is too large to hold."""
    with np.errstate(over="ignore", invalid="ignore"):
        angle = np.linalg.norm(w[:-1], axis=1) * np.diff(t)
    k = int(np.argmax(np.where(np.isfinite(angle), angle, np.inf)))
    return (f"the attitude overflowed: the step from t[{k}] = {t[k]:g} s to t[{k + 1}] = {t[k + 1]:g} s turns by "
            f"{angle[k]:.3g} rad (|omega| dt), too large to hold as a number. Check the time stamps (s) and the "
            "rates (rad/s) there")
