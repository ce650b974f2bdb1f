"""The complementary filter for large angles, one step per sample (lesson 07).

:mod:`imu_lab.fusion` holds the linear view (``x = LP y + HP (1/s) omega``, true near level)
and the theory of the errors. This module holds what both share, the crossover time
constant ``tau``, and the **recursive** filter, which holds at any attitude but pitch
+/-90 deg. At each sample ``k`` it takes four steps, one small function each, with
``k_a = 1 - exp(-dt / tau)``:

1. predict with the gyro (:func:`_predict`): the Euler angles move at their rates::

       [phi, theta, psi]^- = [phi, theta, psi] + W(phi, theta) (omega - b_hat) dt

   ``W`` is the body-to-Euler rate matrix of :func:`imu_lab.gyro.euler_rate_matrix`,
   ``omega`` the mean of the body rates at samples ``k - 1`` and ``k`` (the trapezoid);
2. correct with gravity (:func:`_correct_tilt`), towards the exact tilt ``phi_acc,
   theta_acc`` of the accelerometer (:func:`imu_lab.tilt.tilt_exact`)::

       phi   <- wrap(phi^-   + k_a wrap(phi_acc - phi^-))
       theta <-      theta^- + k_a (theta_acc - theta^-)

3. correct with the field (:func:`_field_heading`, :func:`_correct_heading`), at each new
   magnetometer sample: the calibrated reading turned into the horizon frame with the
   filter's *own* roll and pitch (better than the accelerometer's while the body
   accelerates), and its heading (:mod:`imu_lab.heading`)::

       m_H = Ry(theta) Rx(phi) m_B,    psi_mag = atan2(-m_Hy, m_Hx)
       psi <- wrap(psi^- + k_m wrap(psi_mag - psi^-))

   with ``k_m = 1 - exp(-dt_m / tau_heading)``, ``dt_m`` the time since the last
   magnetometer sample. Without a magnetometer the heading is the integrated yaw rate;
4. learn the bias (:func:`_learn_bias`, only with ``tau_bias``): a slow integral term
   that turns the corrections back into body rates::

       b_hat <- b_hat - (1 / tau_bias) W^-1 [k_a e_phi, k_a e_theta, k_m e_psi]

   With ``tau_bias >= 4 tau`` (and ``4 tau_heading``) the loop is critically or
   over-damped, and a constant bias leaves no error at all (a PI complementary filter).

Blending on the **wrapped** difference is what keeps a heading that crosses +/-180 deg
from jumping by 360 deg. For a constant ``omega`` and ``y`` each angle follows the discrete
low-pass ``x_k = a (x_{k-1} + omega dt) + (1 - a) y_k`` with pole ``a = exp(-dt / tau)``,
the zero-order-hold pole of ``LP``.

Gyro bias ``b_hat``: a known one (``bias=``), or ``"rest"``: the mean reading over the
opening stationary segment (:func:`rest_bias`), to which ``tau_bias`` adds what it learns.

Every function takes the crossover as ``tau`` (s); for a crossover frequency ``f_c`` (Hz)
pass ``tau=time_constant(crossover_hz=f_c)``. Conventions (:mod:`imu_lab.conventions`):
world NWU, ``R = Rz(psi) Ry(theta) Rx(phi)`` body -> world, accelerometer +g on the up axis
at rest, body rates ``p, q, r`` in rad/s, angles in rad, ``tau`` in s. The steps are plain
Python on floats, about 1 us per sample (numpy on one sample at a time is ten times slower).
"""

from __future__ import annotations

import math
import warnings
from math import atan2, cos, sin
from typing import NamedTuple

import numpy as np

from .conventions import wrap_angle
from .drift import _detect_stationary, _estimate_bias, _still_inputs
from .tilt import _exact
from .units import rad_per_s
from .validate import IMULabError, UnitWarning, caller_level, finite, numbers, positive, vectors

#: The crossover time constants this lesson chooses (s), for roll and pitch and for heading.
TAU = 5.0
TAU_HEADING = 5.0

#: A constant gyro bias larger than this (rad/s, about 29 deg/s) is taken for one given in deg/s.
MAX_BIAS = 0.5

_PI = math.pi
_TWO_PI = 2.0 * math.pi


# --------------------------------------------------------------------------------------
# The crossover
# --------------------------------------------------------------------------------------
def time_constant(tau: float | None = None, crossover_hz: float | None = None) -> float:
    """The filter's time constant ``tau`` (s), given either ``tau`` or the crossover frequency (Hz).

    ``tau = 1 / (2 pi f_c)``. Exactly one of the two must be given, positive and finite.
    """
    if (tau is None) == (crossover_hz is None):
        raise IMULabError("give the crossover either as tau (s) or as crossover_hz (Hz), not both and not neither")
    if tau is not None:
        return _tau(tau)
    return 1.0 / (_TWO_PI * _tau(crossover_hz, "crossover_hz", "Hz"))


def _tau(value, name: str = "tau", unit: str = "s") -> float:
    """A time constant (or a crossover frequency) as a positive, finite float, or a clear error naming it."""
    try:
        v = float(numbers(value, name).reshape(-1)[0]) if np.size(value) == 1 else None
    except (TypeError, ValueError):
        v = None
    if v is None:
        raise IMULabError(f"{name} must be a number ({unit}); got {value!r}. Pass the number alone, e.g. {name}=5.0")
    if not math.isfinite(v) or v <= 0:
        raise IMULabError(f"{name} must be a positive number ({unit}); got {value!r}. "
                          "A crossover time constant of a few seconds suits a MEMS IMU")
    return v


def _fs(fs) -> float:
    return positive(fs, "fs", "Hz, the sample rate", "Pass the recording's rate, rec.fs")


def _below_nyquist(tau: float, fs: float, name: str = "tau") -> None:
    """Refuse a crossover ``1 / tau`` at or above Nyquist, ``pi fs`` rad/s: no sampled filter has one there."""
    if 1.0 / tau >= math.pi * fs:
        raise IMULabError(
            f"the crossover 1/{name} = {1 / tau:.4g} rad/s ({name} = {tau:g} s) is at or above the Nyquist frequency "
            f"pi*fs = {math.pi * fs:.4g} rad/s at fs = {fs:g} Hz: the filter would not blend the sensors at all. "
            f"Use {name} > 1/(pi fs) = {1 / (math.pi * fs):.3g} s; a MEMS IMU wants seconds"
        )


def _bias3(bias, warn: bool = True) -> np.ndarray:
    b = numbers(bias, "bias")
    if b.shape not in ((), (3,)):
        raise IMULabError(f"bias must be one number or 3 values (rad/s, x y z); got shape {b.shape}")
    b = finite(np.broadcast_to(b, (3,)).copy(), "bias")
    big = float(np.max(np.abs(b)))
    if warn and big > MAX_BIAS:
        warnings.warn(
            f"bias looks like deg/s, not rad/s: its largest component is {big:.3g}, and a MEMS gyro's bias stays "
            f"within a few deg/s (the ICM-20948's zero-rate tolerance is +/-5 deg/s = 0.087 rad/s), far below "
            f"{MAX_BIAS:g} rad/s. Convert with np.radians(bias) first (if the bias really is this large, ignore "
            "imu_lab.validate.UnitWarning)", UnitWarning, stacklevel=caller_level())
    return b


# --------------------------------------------------------------------------------------
# The four steps, on one sample (floats in rad, rad/s, s)
# --------------------------------------------------------------------------------------
class _GimbalLock(Exception):
    """Pitch at +/-90 deg, where the Euler-angle rates are undefined (the filter names the sample)."""


class GimbalLockError(IMULabError):
    """The filter's pitch reached +/-90 deg at sample ``sample``: ``W(phi, theta)`` has ``1/cos(theta)`` there."""

    def __init__(self, message: str, sample: int):
        super().__init__(message)
        self.sample = sample


def _wrap(x: float) -> float:
    """An angle (rad) wrapped into [-pi, pi]; one already there (nearly always) is returned as it is."""
    return x if -_PI <= x <= _PI else x - _TWO_PI * round(x / _TWO_PI)


def _predict(phi: float, theta: float, psi: float, p: float, q: float, r: float, dt: float):
    """1. Predict with the gyro: the Euler angles move at their rates ``W(phi, theta) [p, q, r]`` for ``dt``::

        phi_dot   = p + (q sin phi + r cos phi) tan theta
        theta_dot =      q cos phi - r sin phi
        psi_dot   =     (q sin phi + r cos phi) / cos theta

    ``p, q, r``: the body rates less the bias (rad/s). Refuses pitch within 0.06 deg of 90 deg.
    """
    sf, cf, ct = sin(phi), cos(phi), cos(theta)
    if ct < 1e-3:
        raise _GimbalLock
    u = q * sf + r * cf  # the part of the rates about the horizon's vertical axis, seen in the tilted body
    return phi + dt * (p + u * sin(theta) / ct), theta + dt * (q * cf - r * sf), psi + dt * u / ct


def _correct_tilt(phi: float, theta: float, phi_acc: float, theta_acc: float, k: float):
    """2. Correct with gravity: roll and pitch move the fraction ``k`` of the way to the accelerometer's::

        phi   <- wrap(phi + k wrap(phi_acc - phi))      roll on the wrapped difference: it may cross +/-180 deg
        theta <- theta + k (theta_acc - theta)          pitch stays within +/-90 deg

    Returns the corrected roll and pitch and the two corrections ``k e`` (rad), from which the bias learns.
    """
    e_phi = k * _wrap(phi_acc - phi)
    e_theta = k * (theta_acc - theta)
    return _wrap(phi + e_phi), theta + e_theta, e_phi, e_theta


def _horizontal(m, phi, theta):
    """The horizontal components ``(m_Hx, m_Hy)`` of ``m_H = Ry(theta) Rx(phi) m_B`` (:mod:`imu_lab.heading`).

    ``m``: the three components of calibrated body-frame readings (floats, or arrays for many
    readings at one tilt); ``phi``, ``theta`` floats (rad).
    """
    mx, my, mz = m
    sf, cf, st, ct = sin(phi), cos(phi), sin(theta), cos(theta)
    y, z = cf * my - sf * mz, sf * my + cf * mz  # Rx(phi) m = [mx, y, z]: the roll taken out
    return ct * mx + st * z, y  # Ry(theta) [mx, y, z] = [ct mx + st z, y, -st mx + ct z]: the pitch taken out


def _field_heading(m, phi: float, theta: float) -> float:
    """3a. The heading of one calibrated reading, tilt-compensated: ``psi_mag = atan2(-m_Hy, m_Hx)`` (rad)."""
    hx, hy = _horizontal(m, phi, theta)
    return atan2(-hy, hx)


def _correct_heading(psi: float, psi_mag: float, k: float):
    """3b. Correct with the field: ``psi <- psi + k wrap(psi_mag - psi)``. Returns the heading and the correction."""
    e_psi = k * _wrap(psi_mag - psi)
    return psi + e_psi, e_psi


def _learn_bias(b, e_phi: float, e_theta: float, e_psi: float, phi: float, theta: float, kb: float):
    """4. Learn the bias: ``b_hat <- b_hat - kb W^-1 [e_phi, e_theta, e_psi]``, ``kb = 1 / tau_bias`` (1/s).

    ``W^-1`` turns Euler-angle rates back into body rates (:func:`imu_lab.gyro.body_rates`)::

        p = phi_dot - psi_dot sin theta
        q = theta_dot cos phi + psi_dot sin phi cos theta
        r = -theta_dot sin phi + psi_dot cos phi cos theta
    """
    sf, cf, st, ct = sin(phi), cos(phi), sin(theta), cos(theta)
    bx, by, bz = b
    return (bx - kb * (e_phi - e_psi * st),
            by - kb * (e_theta * cf + e_psi * sf * ct),
            bz - kb * (-e_theta * sf + e_psi * cf * ct))


# --------------------------------------------------------------------------------------
# The filter on a whole recording's arrays
# --------------------------------------------------------------------------------------
class Estimate(NamedTuple):
    """An attitude estimate on a recording's timeline: Euler angles (rad, (N,)) and the gyro bias used.

    ``psi`` is None without a heading. ``bias`` (N, 3) rad/s: the bias subtracted at each
    sample (constant unless the filter learns it). ``name`` labels tables and plots.
    """

    t: np.ndarray
    phi: np.ndarray
    theta: np.ndarray
    psi: np.ndarray | None
    bias: np.ndarray
    name: str = ""


def rest_bias(gyr, acc, t) -> np.ndarray:
    """The gyro bias (rad/s, 3 values) as the mean reading over the **opening** stationary segment.

    Stationary samples by :func:`imu_lab.drift.detect_stationary`; refuses a recording that does
    not start with a stretch at rest (record a few seconds still before moving).
    """
    return _rest_bias(*_still_inputs(gyr, acc, t, argument_order=True))


def _rest_bias(w: np.ndarray, a: np.ndarray, t: np.ndarray) -> np.ndarray:
    """:func:`rest_bias` of checked arrays (a Recording's)."""
    st = _detect_stationary(w, a, t)
    if not st.segments:
        raise IMULabError("no still stretch is left once the bias is known (the first pass found one, the finer "
                          "threshold none); pass the bias yourself (bias=...) or record a few seconds at rest first")
    t0, t1 = st.segments[0]
    if t0 > t[0] + 1.0:
        raise IMULabError(f"the first still stretch starts at {t0 - t[0]:.1f} s, not at the start of the recording; "
                          "pass the bias yourself (bias=...) or record a few seconds at rest first")
    return _estimate_bias(w, (t >= t0) & (t <= t1)).bias


def _initial(phi_a, theta_a, m, n_init: int) -> tuple[float, float, float]:
    # start from the mean over the opening samples: gravity averaged as a direction, the heading circularly
    phi0 = math.atan2(float(np.mean(np.sin(phi_a[:n_init]))), float(np.mean(np.cos(phi_a[:n_init]))))
    theta0 = float(np.mean(theta_a[:n_init]))
    if m is None:
        return phi0, theta0, 0.0
    hx, hy = _horizontal(m[:n_init].T, phi0, theta0)
    psi = np.arctan2(-hy, hx)
    return phi0, theta0, math.atan2(float(np.mean(np.sin(psi))), float(np.mean(np.cos(psi))))


def recursive(acc, gyr, fs: float, tau: float, mag=None, mag_new=None, tau_heading: float | None = None,
              bias=None, tau_bias: float | None = None, init_s: float = 0.5) -> Estimate:
    """The complementary filter for large angles, one step per sample (see the module docstring).

    ``acc`` (N, 3) m/s^2, ``gyr`` (N, 3) rad/s, sampled at ``fs`` Hz; ``tau`` (s) the crossover
    of roll and pitch. ``mag`` (N, 3): *calibrated* body-frame readings (uT, any unit),
    held between samples; ``mag_new`` (N,) bool marks the samples where a new reading
    arrived (default: every sample); ``tau_heading`` (s, default ``tau``) its crossover.
    Without ``mag`` the heading is the integrated yaw rate from 0 (relative to the start);
    zero-length ``mag`` readings are refused (they hold no direction).
    ``bias`` (rad/s, 3 values) is subtracted from ``gyr``; ``tau_bias`` (s) adds the slow
    integral term that keeps learning it. The filter starts at the mean tilt and heading of
    the first ``init_s`` seconds. A plain Python loop: about 1 us per sample, 2 us with a new
    magnetometer reading at every sample.
    """
    w, _ = vectors(gyr, "gyr")
    a, _ = vectors(acc, "acc")
    rad_per_s(finite(w, "gyr"), "gyr")
    if a.shape != w.shape or w.shape[0] < 2:
        raise IMULabError(f"acc and gyr must have the same shape (N, 3) with N >= 2; got {a.shape} and {w.shape}")
    finite(a, "acc")
    n = w.shape[0]
    m = new = None
    if mag is not None:
        m, _ = vectors(mag, "mag")
        finite(m, "mag")
        if m.shape != w.shape:
            raise IMULabError(f"mag must have the shape of gyr, {w.shape}; got {m.shape}")
        zero = ~np.any(m, axis=1)
        if zero.any():  # atan2(0, 0) = 0 would pull the heading to north without a word
            raise IMULabError(f"mag has {int(zero.sum())} zero-length readings of {n} (first at row "
                              f"{int(np.argmax(zero))}): no heading can be read from them. Hold the last reading "
                              "there (imu_lab.recordings.timing.resample(..., method='hold')), or pass mag=None "
                              "for a heading from the gyro alone")
        new = np.ones(n, bool) if mag_new is None else np.asarray(mag_new)
        if new.dtype != bool:
            raise IMULabError(f"mag_new must be True/False per sample (dtype bool); got dtype {new.dtype}")
        if new.shape != (n,):
            raise IMULabError(f"mag_new must have one entry per sample, shape ({n},); got {new.shape}")
    b0 = np.zeros(3) if bias is None else _bias3(bias)
    return _run(a, w, m, new, b0, *_settings(fs, tau, tau_heading, tau_bias, init_s, m is not None))


def _settings(fs, tau, tau_heading, tau_bias, init_s, has_mag: bool) -> tuple[float, float, float, float | None, float]:
    """The filter's numbers, checked: ``(fs, tau, tau_heading, tau_bias, init_s)``."""
    fs = _fs(fs)
    tau = time_constant(tau)
    _below_nyquist(tau, fs)
    tau_h = tau if tau_heading is None else _tau(tau_heading, "tau_heading")
    if has_mag:
        _below_nyquist(tau_h, fs, "tau_heading")
    if tau_bias is not None:
        tau_bias = _tau(tau_bias, "tau_bias")
        if tau_bias < 4.0 * max(tau, tau_h if has_mag else 0.0):
            raise IMULabError(f"tau_bias = {tau_bias:g} s is too short for tau = {tau:g} s: the loop would "
                              "oscillate; use tau_bias >= 4 tau (and 4 tau_heading), e.g. 10 tau")
    init_s = positive(init_s, "init_s", "s", "It is how long the filter averages to find its start, e.g. 0.5")
    return fs, tau, tau_h, tau_bias, init_s


def _run(a: np.ndarray, w: np.ndarray, m: np.ndarray | None, new: np.ndarray | None, b0: np.ndarray, fs: float,
         tau: float, tau_h: float, tau_bias: float | None, init_s: float) -> Estimate:
    """:func:`recursive` on checked arrays (N, 3) and settings (:func:`_settings`), as a Recording's are."""
    n, dt = w.shape[0], 1.0 / fs
    phi_a, theta_a = _exact(a)
    phi, theta, psi = _initial(phi_a, theta_a, m, max(1, min(n, int(round(init_s * fs)))))
    ka = 1.0 - math.exp(-dt / tau)
    # the heading gain at each new magnetometer sample (0 where none arrived), from the time since the last one
    km = np.zeros(n)
    if m is not None:
        idx = np.flatnonzero(new)
        idx = idx[idx > 0]
        km[idx] = 1.0 - np.exp(-np.diff(np.concatenate([[0], idx])) * dt / tau_h)
        m = m.tolist()
    km = km.tolist()
    g = w - b0
    rates = (0.5 * (g[:-1] + g[1:])).tolist()  # the mean rate over each step (the trapezoid), less the bias
    phi_acc, theta_acc = phi_a.tolist(), theta_a.tolist()
    learn = tau_bias is not None
    kb = 1.0 / tau_bias if learn else 0.0
    b = (0.0, 0.0, 0.0)  # the bias learned on top of b0
    out_phi, out_theta, out_psi, out_b = [phi] * n, [theta] * n, [psi] * n, [b] * n
    k = 0
    try:
        for k in range(1, n):
            p, q, r = rates[k - 1]
            if learn:
                p, q, r = p - b[0], q - b[1], r - b[2]
            phi, theta, psi = _predict(phi, theta, psi, p, q, r, dt)
            phi, theta, e_phi, e_theta = _correct_tilt(phi, theta, phi_acc[k], theta_acc[k], ka)
            e_psi = 0.0
            if km[k]:  # a new magnetometer reading
                psi, e_psi = _correct_heading(psi, _field_heading(m[k], phi, theta), km[k])
            psi = _wrap(psi)
            if learn:
                b = out_b[k] = _learn_bias(b, e_phi, e_theta, e_psi, phi, theta, kb)
            out_phi[k] = phi
            out_theta[k] = theta
            out_psi[k] = psi
    except _GimbalLock:
        raise GimbalLockError(_gimbal_lock(k, g, theta_a), k) from None
    bias = b0 + (np.array(out_b) if learn else np.zeros((n, 3)))
    return Estimate(np.arange(n) / fs, _wrapped(out_phi), np.array(out_theta), _wrapped(out_psi), bias,
                    "complementary")


def _wrapped(angles: list) -> np.ndarray:  # angles (rad) as an array wrapped to (-pi, pi]
    return wrap_angle(np.array(angles))


def _gimbal_lock(k: int, w: np.ndarray, theta_acc: np.ndarray) -> str:
    """The gimbal-lock message; it doubts the rates' unit only where gravity shows no such pitch around sample k."""
    msg = (f"pitch reached +/-90 deg at sample {k} (gimbal lock): Euler angles fail there (the rate matrix "
           "W(phi, theta) has 1/cos(theta))")
    acc = float(np.median(np.degrees(np.abs(theta_acc[max(0, k - 50):k + 51]))))
    p99 = float(np.percentile(np.linalg.norm(w, axis=1), 99))
    if acc < 45.0:
        return (msg + f". But first: is gyr in rad/s? Gravity shows no such pitch there (the accelerometer's pitch "
                f"is {acc:.0f} deg); the 99th-percentile |w| is {p99:.3g} rad/s ({np.degrees(p99):.3g} deg/s), and "
                "rates in deg/s turn the estimate 57 times too fast. Convert with np.radians(gyr) (and the bias "
                "too); if the rates are right, use a quaternion filter (vqf)")
    return (msg + f"; the accelerometer agrees that the body was steep (its pitch there is {acc:.0f} deg), and near "
            "+/-90 deg Euler angles cannot follow it. Use a quaternion filter (vqf), or this one on calmer stretches")
