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
:func:`recursive` runs one step per sample, with ``k = 1 - exp(-dt / tau)``::

    [phi, theta, psi]^- = [phi, theta, psi] + W(phi, theta) (omega - b_hat) dt      (predict)
    phi   <- wrap(phi^-   + k   wrap(phi_acc   - phi^-))                            (correct)
    theta <-      theta^- + k   (theta_acc - theta^-)
    psi   <- wrap(psi^-   + k_m wrap(psi_mag   - psi^-))     at each new magnetometer sample

``W`` is the body-to-Euler rate matrix of :func:`imu_lab.gyro.euler_rate_matrix` (exact at
any attitude except pitch +/-90 deg), ``phi_acc, theta_acc`` the exact tilt of
:func:`imu_lab.tilt.tilt_exact`, ``psi_mag`` the heading of the calibrated magnetometer
reading tilt-compensated with the filter's *own* roll and pitch (better than the
accelerometer's while the body accelerates), ``k_m = 1 - exp(-dt_m / tau_heading)`` with
``dt_m`` the time since the last magnetometer sample. Blending on the **wrapped**
difference is what keeps a heading that crosses +/-180 deg from jumping by 360 deg. For a
constant ``omega`` and ``y`` this is the discrete low-pass ``x_k = a (x_{k-1} + omega dt) +
(1 - a) y_k`` with pole ``a = exp(-dt / tau)``, the zero-order-hold pole of LP.

Gyro bias: ``bias=`` a known bias, or ``"rest"``: the mean reading over the opening
stationary segment (:func:`imu_lab.drift.detect_stationary`, :func:`imu_lab.drift.estimate_bias`).
``tau_bias=`` adds a slow integral term that keeps learning the bias from the corrections,
``b_hat <- b_hat - (1 / tau_bias) W^-1 [k e_phi, k e_theta, k_m e_psi]``: with ``tau_bias
>= 4 tau`` (and ``4 tau_heading``) the loop is a critically or over-damped second-order
one, and a constant bias leaves no error at all (a PI complementary filter).

Every function takes the crossover as ``tau`` (s); for a crossover frequency ``f_c`` (Hz) pass
``tau=time_constant(crossover_hz=f_c)``.

Conventions (:mod:`imu_lab.conventions`): world NWU, ``R = Rz(psi) Ry(theta) Rx(phi)`` body ->
world, accelerometer +g on the up axis at rest, body rates ``p, q, r`` in rad/s, angles in rad,
``tau`` in s, frequencies in rad/s (``*_hz`` in Hz). Errors against a ground truth are
estimate minus truth, roll and heading wrapped to (-pi, pi].
"""

from __future__ import annotations

import math
import warnings
from typing import NamedTuple

import control as ct
import numpy as np
from scipy import signal
from scipy.integrate import cumulative_trapezoid

from .conventions import wrap_angle
from .drift import detect_stationary, estimate_bias
from .tilt import tilt_exact
from .units import rad_per_s
from .validate import IMULabError, UnitWarning, finite, nonnegative, numbers, positive, vectors

#: The crossover time constants this lesson chooses (s), for roll and pitch and for heading.
TAU = 5.0
TAU_HEADING = 5.0

#: A constant gyro bias larger than this (rad/s, about 29 deg/s) is taken for one given in deg/s.
MAX_BIAS = 0.5

_METHODS = ("tustin", "zoh")
_TWO_PI = 2.0 * math.pi


# --------------------------------------------------------------------------------------
# Parameters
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
        v = float(np.asarray(value, dtype=float).reshape(-1)[0]) if np.size(value) == 1 else None
    except (TypeError, ValueError):
        v = None
    if v is None:
        raise IMULabError(f"{name} must be a number ({unit}); got {value!r}. Pass the number alone, e.g. "
                          f"{name}=5.0")
    if not math.isfinite(v) or v <= 0:
        raise IMULabError(f"{name} must be a positive number ({unit}); got {value!r}. "
                          "A crossover time constant of a few seconds suits a MEMS IMU")
    return v


def crossover(tau: float) -> float:
    """The crossover frequency ``w_c = 1 / tau`` (rad/s), where ``|LP| = |HP| = 1/sqrt(2)``."""
    return 1.0 / time_constant(tau)


def crossover_hz(tau: float) -> float:
    """The crossover frequency in Hz, ``f_c = 1 / (2 pi tau)``."""
    return crossover(tau) / _TWO_PI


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
    (bl, al), (bh, ah) = c["lp"], c["hp"]
    # time along the last axis, each column contiguous: lfilter is several times faster that way
    y, w = np.ascontiguousarray(y.T), np.ascontiguousarray(w.T)
    turned = cumulative_trapezoid(w, dx=1.0 / fs, axis=-1, initial=0.0)
    if initial == "zero":
        x = signal.lfilter(bl, al, y, axis=-1)
    else:  # settled on y[0]; the integrated rate starts at 0, so the high-pass starts from rest
        zi = signal.lfilter_zi(bl, al) * y[..., :1]
        x = signal.lfilter(bl, al, y, axis=-1, zi=zi)[0]
    x += signal.lfilter(bh, ah, turned, axis=-1)
    x = x.T
    return wrap_angle(x) if wrap else x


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
    phi_a, theta_a = tilt_exact(a)
    b = np.zeros(3) if bias is None else _bias3(bias)
    # roll only needs unwrapping when the body can be upside down (|phi| past 90 deg)
    upside = bool(np.max(np.abs(phi_a)) > 0.5 * math.pi)
    # stacked as (2, N) and passed transposed, so that each signal stays contiguous in memory
    angles = np.vstack([np.unwrap(phi_a) if upside else phi_a, theta_a]).T
    rates = np.vstack([w[:, 0] - b[0], w[:, 1] - b[1]]).T
    x = linear(angles, rates, fs, tau, method)
    return (wrap_angle(x[:, 0]) if upside else x[:, 0]), x[:, 1]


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


# --------------------------------------------------------------------------------------
# The recursive filter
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


def _bias3(bias, warn: bool = True) -> np.ndarray:
    b = np.asarray(bias, dtype=float)
    if b.shape not in ((), (3,)):
        raise IMULabError(f"bias must be one number or 3 values (rad/s, x y z); got shape {b.shape}")
    b = finite(np.broadcast_to(b, (3,)).copy(), "bias")
    big = float(np.max(np.abs(b)))
    if warn and big > MAX_BIAS:
        warnings.warn(
            f"bias looks like deg/s, not rad/s: its largest component is {big:.3g}, and a MEMS gyro's bias stays "
            f"within a few deg/s (the ICM-20948's zero-rate tolerance is +/-5 deg/s = 0.087 rad/s), far below "
            f"{MAX_BIAS:g} rad/s. Convert with np.radians(bias) first (if the bias really is this large, ignore "
            "imu_lab.validate.UnitWarning)", UnitWarning, stacklevel=4)
    return b


def rest_bias(gyr, acc, t) -> np.ndarray:
    """The gyro bias (rad/s, 3 values) as the mean reading over the **opening** stationary segment.

    Stationary samples by :func:`imu_lab.drift.detect_stationary`; refuses a recording that does
    not start with a stretch at rest (record a few seconds still before moving).
    """
    st = detect_stationary(gyr, acc, t)
    if not st.segments:
        raise IMULabError("no still stretch is left once the bias is known (the first pass found one, the finer "
                          "threshold none); pass the bias yourself (bias=...) or record a few seconds at rest first")
    t0, t1 = st.segments[0]
    if t0 > t[0] + 1.0:
        raise IMULabError(f"the first still stretch starts at {t0 - t[0]:.1f} s, not at the start of the recording; "
                          "pass the bias yourself (bias=...) or record a few seconds at rest first")
    m = (np.asarray(t) >= t0) & (np.asarray(t) <= t1)
    return estimate_bias(gyr, m).bias


def _initial(phi_a, theta_a, m, n_init: int) -> tuple[float, float, float]:
    # start from the mean over the opening samples: gravity averaged as a direction, the heading circularly
    phi0 = math.atan2(float(np.mean(np.sin(phi_a[:n_init]))), float(np.mean(np.cos(phi_a[:n_init]))))
    theta0 = float(np.mean(theta_a[:n_init]))
    if m is None:
        return phi0, theta0, 0.0
    sf, cf, st, c_t = math.sin(phi0), math.cos(phi0), math.sin(theta0), math.cos(theta0)
    mx, my, mz = m[:n_init].T
    psi = np.arctan2(-(cf * my - sf * mz), c_t * mx + st * (sf * my + cf * mz))
    return phi0, theta0, math.atan2(float(np.mean(np.sin(psi))), float(np.mean(np.cos(psi))))


def recursive(acc, gyr, fs: float, tau: float, mag=None, mag_new=None, tau_heading: float | None = None,
              bias=None, tau_bias: float | None = None, init_s: float = 0.5) -> Estimate:
    """The complementary filter for large angles, one step per sample (see the module docstring).

    ``acc`` (N, 3) m/s^2, ``gyr`` (N, 3) rad/s, sampled at ``fs`` Hz; ``tau`` (s) the crossover
    of roll and pitch. ``mag`` (N, 3): *calibrated* body-frame readings (uT, any unit),
    held between samples; ``mag_new`` (N,) bool marks the samples where a new reading
    arrived (default: every sample); ``tau_heading`` (s, default ``tau``) its crossover.
    Without ``mag`` the heading is the integrated yaw rate from 0 (relative to the start).
    ``bias`` (rad/s, 3 values) is subtracted from ``gyr``; ``tau_bias`` (s) adds the slow
    integral term that keeps learning it. The filter starts at the mean tilt and heading of
    the first ``init_s`` seconds. A plain Python loop: about 1 us per sample, 2 us with a new
    magnetometer reading at every sample.
    """
    fs = _fs(fs)
    tau = time_constant(tau)
    _below_nyquist(tau, fs)
    w, _ = vectors(gyr, "gyr")
    a, _ = vectors(acc, "acc")
    rad_per_s(finite(w, "gyr"), "gyr")
    if a.shape != w.shape or w.shape[0] < 2:
        raise IMULabError(f"acc and gyr must have the same shape (N, 3) with N >= 2; got {a.shape} and {w.shape}")
    n = w.shape[0]
    b0 = np.zeros(3) if bias is None else _bias3(bias)
    has_mag = mag is not None
    if has_mag:
        m, _ = vectors(mag, "mag")
        finite(m, "mag")
        if m.shape != w.shape:
            raise IMULabError(f"mag must have the shape of gyr, {w.shape}; got {m.shape}")
        new = np.ones(n, bool) if mag_new is None else np.asarray(mag_new)
        if new.dtype != bool:
            raise IMULabError(f"mag_new must be True/False per sample (dtype bool); got dtype {new.dtype}")
        if new.shape != (n,):
            raise IMULabError(f"mag_new must have one entry per sample, shape ({n},); got {new.shape}")
    tau_h = tau if tau_heading is None else _tau(tau_heading, "tau_heading")
    if has_mag:
        _below_nyquist(tau_h, fs, "tau_heading")
    if tau_bias is not None:
        tau_bias = _tau(tau_bias, "tau_bias")
        if tau_bias < 4.0 * max(tau, tau_h if has_mag else 0.0):
            raise IMULabError(f"tau_bias = {tau_bias:g} s is too short for tau = {tau:g} s: the loop would "
                              "oscillate; use tau_bias >= 4 tau (and 4 tau_heading), e.g. 10 tau")
    init_s = positive(init_s, "init_s", "s", "It is how long the filter averages to find its start, e.g. 0.5")
    dt = 1.0 / fs
    phi_a, theta_a = tilt_exact(a)
    n_init = max(1, min(n, int(round(init_s * fs))))
    phi, theta, psi = _initial(phi_a, theta_a, m if has_mag else None, n_init)

    ka = 1.0 - math.exp(-dt / tau)
    # the heading gain at each new magnetometer sample (0 where none arrived), from the time since the last one
    km = np.zeros(n)
    if has_mag:
        idx = np.flatnonzero(new)
        idx = idx[idx > 0]
        gaps = np.diff(np.concatenate([[0], idx]))
        km[idx] = 1.0 - np.exp(-gaps * dt / tau_h)
        ml = m.tolist()
    kml = km.tolist()
    g = (w - b0).tolist()
    pa, ta = phi_a.tolist(), theta_a.tolist()
    learn = tau_bias is not None
    kb = 1.0 / tau_bias if learn else 0.0
    bx = by = bz = 0.0  # learned bias, on top of b0
    out_phi, out_theta, out_psi = [phi] * n, [theta] * n, [psi] * n
    out_b = [(0.0, 0.0, 0.0)] * n
    sin, cos, atan2 = math.sin, math.cos, math.atan2
    gp = g[0]
    sf, cf, st, c_t = sin(phi), cos(phi), sin(theta), cos(theta)
    for k in range(1, n):
        gk = g[k]
        # predict with the mean rate over the step, through the body-to-Euler kinematics
        p = 0.5 * (gp[0] + gk[0]) - bx
        q = 0.5 * (gp[1] + gk[1]) - by
        r = 0.5 * (gp[2] + gk[2]) - bz
        gp = gk
        if c_t < 1e-3:  # |theta| within 0.06 deg of 90 deg, or past it
            raise IMULabError(_gimbal_lock(k, w - b0))
        u = q * sf + r * cf
        phi += dt * (p + u * st / c_t)
        theta += dt * (q * cf - r * sf)
        psi += dt * u / c_t
        # correct roll and pitch towards the accelerometer's, on the wrapped difference
        e = pa[k] - phi
        e_phi = ka * (e - _TWO_PI * round(e / _TWO_PI))
        e_theta = ka * (ta[k] - theta)
        phi += e_phi
        phi -= _TWO_PI * round(phi / _TWO_PI)
        theta += e_theta
        # the new tilt's sines and cosines serve the heading, the bias and the next prediction
        sf, cf, st, c_t = sin(phi), cos(phi), sin(theta), cos(theta)
        e_psi = 0.0
        if kml[k]:  # a new magnetometer reading: its heading, tilt-compensated with the filter's roll and pitch
            mx, my, mz = ml[k]
            e = atan2(-(cf * my - sf * mz), c_t * mx + st * (sf * my + cf * mz)) - psi
            e_psi = kml[k] * (e - _TWO_PI * round(e / _TWO_PI))
            psi += e_psi
        psi -= _TWO_PI * round(psi / _TWO_PI)
        if learn:  # b_hat <- b_hat - W^-1 (corrections) / tau_bias
            bx -= kb * (e_phi - e_psi * st)
            by -= kb * (e_theta * cf + e_psi * sf * c_t)
            bz -= kb * (-e_theta * sf + e_psi * cf * c_t)
            out_b[k] = (bx, by, bz)
        out_phi[k] = phi
        out_theta[k] = theta
        out_psi[k] = psi
    b = b0 + (np.array(out_b) if learn else np.zeros((n, 3)))
    t = np.arange(n) / fs
    phi_o, theta_o, psi_o = np.array(out_phi), np.array(out_theta), np.array(out_psi)
    return Estimate(t, wrap_angle(phi_o), theta_o, wrap_angle(psi_o), b, "complementary")


#: Body rates (rad/s, 99th percentile of |w|) above which the gimbal-lock error asks about the unit.
FAST_RATE = 10.0


def _gimbal_lock(k: int, w: np.ndarray) -> str:
    """The gimbal-lock message; it asks whether the rates are in rad/s when they are this large."""
    msg = f"pitch reached +/-90 deg at sample {k} (gimbal lock): Euler angles fail there"
    p99 = float(np.percentile(np.linalg.norm(w, axis=1), 99))
    if p99 > FAST_RATE:
        return (msg + f". But first: is gyr in rad/s? Its 99th-percentile |w| is {p99:.3g} rad/s "
                f"({np.degrees(p99):.3g} deg/s), faster than hand motion; rates in deg/s turn the estimate "
                "57 times too fast. Convert with np.radians(gyr) (and the bias too); if the rates are right, use "
                "a quaternion filter (vqf) for such motion")
    return msg + "; use a quaternion filter (vqf) for such motion"
