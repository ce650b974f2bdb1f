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
stationary segment (:func:`imu_lab.gyro.detect_stationary`, :func:`imu_lab.gyro.estimate_bias`).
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
from typing import TYPE_CHECKING, NamedTuple

import control as ct
import matplotlib.pyplot as plt
import numpy as np
from scipy import signal
from scipy.integrate import cumulative_trapezoid

from .conventions import wrap_angle
from .gyro import detect_stationary, estimate_bias, integrate_quat
from .magnetometer import Calibration, apply_calibration, distinct_indices
from .recording import Recording
from .rotations import euler_to_quat, quat_to_euler
from .selfcheck import FAIL, NOT_DONE, PASS, is_todo, say
from .tilt import tilt_exact
from .validate import IMULabError, UnitWarning, finite, nonnegative, numbers, positive, rad_per_s, vectors

if TYPE_CHECKING:
    import ipywidgets as widgets
    from matplotlib.figure import Figure

#: The crossover time constants this lesson chooses (s), for roll and pitch and for heading.
TAU = 5.0
TAU_HEADING = 5.0

#: Segments of the course recording, grouped as the lesson's table groups them.
GROUPS = {"quiet": ("tilts", "yaw_turns"), "accelerating": ("accelerating",)}

#: The lesson's exercise: the largest RMS roll error (deg) allowed in each group, with the raw gyro.
CROSSOVER_LIMITS_DEG = {"accelerating": 1.0, "quiet": 1.2}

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


def _recording(rec, what: str = "rec") -> Recording:
    if not isinstance(rec, Recording):
        raise IMULabError(f"{what} must be a Recording (imu_lab.course_recording() or a loader's result); got "
                          f"{type(rec).__name__}. For plain arrays use recursive(acc, gyr, fs, tau)")
    return rec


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

    Stationary samples by :func:`imu_lab.gyro.detect_stationary`; refuses a recording that does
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


# --------------------------------------------------------------------------------------
# On a recording
# --------------------------------------------------------------------------------------
def _window(rec: Recording, t0: float | None, t1: float | None) -> Recording:
    _recording(rec)
    if t0 is None and t1 is None:
        return rec
    return rec.between(rec.t[0] if t0 is None else t0, rec.t[-1] if t1 is None else t1)


def _resolve_bias(rec: Recording, bias, warn: bool = True):
    # warn=False where the bias goes on to recursive or tilt_linear, which warn of a bias in deg/s themselves
    _recording(rec)
    if bias is None:
        return None
    if isinstance(bias, str):
        if bias != "rest":
            raise IMULabError(f"bias must be None, 'rest' or 3 values (rad/s); got {bias!r}")
        return rest_bias(rec.gyr, rec.acc, rec.t)
    return _bias3(bias, warn)


def _calibrated(rec: Recording, cal: Calibration | None):
    _recording(rec)
    if cal is None:
        return None, None
    if not isinstance(cal, Calibration):
        raise IMULabError(f"cal must be a magnetometer Calibration (magnetometer.calibrate_ellipsoid); got "
                          f"{type(cal).__name__}")
    if rec.mag is None:
        raise IMULabError(f"recording {rec.name!r} has no magnetometer; pass cal=None for roll and pitch only")
    if cal.frame != "sensor":
        raise IMULabError("the filter needs a sensor-frame calibration (magnetometer.calibrate_ellipsoid or "
                          f"calibrate_minmax); this one is for the {cal.frame} frame")
    new = np.zeros(len(rec), bool)
    new[distinct_indices(rec.t, rec.mag_rate)] = True
    return apply_calibration(rec.mag, cal), new


def on_recording(rec: Recording, cal: Calibration | None = None, tau: float = TAU, tau_heading: float | None = None,
                 bias="rest", tau_bias: float | None = None, t0: float | None = None,
                 t1: float | None = None) -> Estimate:
    """Run :func:`recursive` on a recording (or its stretch ``t0 .. t1``, s).

    ``cal``: the sensor-frame magnetometer calibration (None: roll and pitch only, heading
    from the gyro alone). ``bias``: None (raw gyro), ``"rest"`` (from the opening stationary
    segment of the *whole* recording) or 3 values (rad/s). ``tau_heading`` defaults to
    :data:`TAU_HEADING` when there is a calibration. The estimate's ``t`` is the recording's.
    """
    b = _resolve_bias(rec, bias, warn=False)
    part = _window(rec, t0, t1)
    m, new = _calibrated(part, cal)
    if tau_heading is None and cal is not None:
        tau_heading = TAU_HEADING
    est = recursive(part.acc, part.gyr, part.fs, tau, m, new, tau_heading, b, tau_bias)
    how = "raw gyro" if b is None else ("bias from rest" if isinstance(bias, str) else "given bias")
    return est._replace(t=part.t, name=f"complementary ({how}" + (", learning the bias)" if tau_bias else ")"))


def linear_on_recording(rec: Recording, cal: Calibration | None = None, tau: float = TAU,
                        tau_heading: float = TAU_HEADING, bias="rest") -> Estimate:
    """The **linear** (small-angle) filter on a recording: :func:`tilt_linear` for roll and pitch and,
    with ``cal``, :func:`linear` on the magnetometer heading (tilt-compensated with the accelerometer's
    tilt, :func:`accelerometer_only`) with the body rate ``r`` as the yaw rate.

    Right near level only: the body rates are not the Euler-angle rates once the body tilts.
    """
    b = _resolve_bias(rec, bias, warn=False)
    phi, theta = tilt_linear(rec.acc, rec.gyr, rec.fs, tau, b)
    psi = None
    if cal is not None:
        psi_m = accelerometer_only(rec, cal).psi
        r = rec.gyr[:, 2] - (0.0 if b is None else b[2])
        psi = linear(psi_m, r, rec.fs, tau_heading, wrap=True)
    return Estimate(rec.t, phi, theta, psi, np.broadcast_to(np.zeros(3) if b is None else b, (len(rec), 3)),
                    "linear (small-angle)")


def accelerometer_only(rec: Recording, cal: Calibration | None = None) -> Estimate:
    """The absolute sensors alone: ``tilt_exact`` of each accelerometer sample, and the magnetometer
    heading tilt-compensated with it (the last reading held between samples, as a live system has it)."""
    phi, theta = tilt_exact(_recording(rec).acc)
    psi = None
    if cal is not None:
        m, _ = _calibrated(rec, cal)
        sf, cf, st, c_t = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
        mx, my, mz = m.T
        psi = wrap_angle(np.arctan2(-(cf * my - sf * mz), c_t * mx + st * (sf * my + cf * mz)))
    return Estimate(rec.t, phi, theta, psi, np.zeros((len(rec), 3)), "accelerometer only" +
                    (" (+ magnetometer)" if cal is not None else ""))


def gyro_only(rec: Recording, cal: Calibration | None = None, bias="rest", init_s: float = 0.5) -> Estimate:
    """The gyro alone: quaternion integration (:func:`imu_lab.gyro.integrate_quat`) from the
    attitude of the opening ``init_s`` seconds (accelerometer tilt, magnetometer heading if ``cal``)."""
    b = _resolve_bias(rec, bias)
    phi_a, theta_a = tilt_exact(rec.acc)
    m, _ = _calibrated(rec, cal)
    init_s = positive(init_s, "init_s", "s", "It is how long the start is averaged over, e.g. 0.5")
    n_init = max(1, int(round(init_s * rec.fs)))
    q0 = euler_to_quat(*_initial(phi_a, theta_a, m, n_init))
    w = rec.gyr if b is None else rec.gyr - b
    phi, theta, psi = quat_to_euler(integrate_quat(w, rec.t, q0))
    how = "raw" if b is None else ("bias from rest" if isinstance(bias, str) else "given bias")
    return Estimate(rec.t, phi, theta, psi, np.broadcast_to(np.zeros(3) if b is None else b, (len(rec), 3)),
                    f"gyro only ({how})")


def truth(rec: Recording) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The recording's true roll, pitch, yaw (rad, (N,) each) from ``ref_quat``."""
    if _recording(rec).ref_quat is None:
        raise IMULabError(f"recording {rec.name!r} has no ground truth (ref_quat) to compare with")
    return quat_to_euler(rec.ref_quat)


def errors(est: Estimate, rec: Recording, heading: str = "absolute", seconds: float = 2.0) -> np.ndarray:
    """Estimate minus truth (rad), (N, 3): roll and heading wrapped to (-pi, pi], pitch as is.

    ``heading="relative"`` compares headings relative to the start: each heading minus
    its own circular mean over the first ``seconds`` (for a filter with another heading
    reference, or one without a magnetometer). The heading column is NaN when ``est.psi`` is None.
    """
    if not isinstance(est, Estimate):
        raise IMULabError(f"est must be an Estimate (from on_recording, recursive, ...); got {type(est).__name__}")
    if est.t.shape != _recording(rec).t.shape or not np.allclose(est.t, rec.t):
        raise IMULabError("the estimate and the recording must share the same time stamps; "
                          "compare an estimate with the recording (or stretch) it was made from")
    phi_t, theta_t, psi_t = truth(rec)
    e = np.empty((len(rec), 3))
    e[:, 0] = wrap_angle(est.phi - phi_t)
    e[:, 1] = est.theta - theta_t
    if est.psi is None:
        e[:, 2] = np.nan
        return e
    d = wrap_angle(est.psi - psi_t)
    if heading == "relative":
        first = rec.t <= rec.t[0] + seconds
        d = wrap_angle(d - math.atan2(float(np.mean(np.sin(d[first]))), float(np.mean(np.cos(d[first])))))
    elif heading != "absolute":
        raise IMULabError(f"heading must be 'absolute' or 'relative'; got {heading!r}")
    e[:, 2] = d
    return e


def segment_mask(rec: Recording, names) -> np.ndarray:
    """Samples (N,) bool inside any of the named segments (both ends included)."""
    m = np.zeros(len(_recording(rec)), bool)
    if isinstance(names, str):
        raise IMULabError(f"names must be a list of segment names; got the string {names!r}: pass ({names!r},)")
    for name in names:
        if name not in rec.segments:
            raise IMULabError(f"recording {rec.name!r} has no segment {name!r}; it has: " + ", ".join(rec.segments))
        t0, t1 = rec.segments[name]
        m |= (rec.t >= t0) & (rec.t <= t1)
    return m


def rms_errors(err: np.ndarray, mask=None) -> np.ndarray:
    """RMS of each column of ``err`` (rad) over the samples in ``mask`` (all if None), (3,)."""
    e = numbers(err, "err")
    if mask is not None:
        mask = np.asarray(mask)
        if mask.dtype != bool or mask.shape != e.shape[:1]:
            raise IMULabError(f"mask must be True/False, one per row of err ({e.shape[0]}); got {mask.dtype} "
                              f"of shape {mask.shape}")
        e = e[mask]
    if e.shape[0] == 0:
        raise IMULabError("no samples to average" + ("" if mask is None else "; the mask is all False (is the "
                                                     "segment on this recording's timeline?)"))
    return np.sqrt(np.mean(e**2, axis=0))


def rms_table(estimates, rec: Recording, groups: dict | None = None, heading: str = "absolute") -> dict:
    """RMS roll, pitch, heading errors (deg) of each estimate in each group of segments.

    ``estimates``: Estimates (their ``name`` labels the rows) or a dict label -> Estimate;
    ``groups``: label -> segment names (default :data:`GROUPS`) plus the whole recording
    ("all"). Returns ``{row: {group: array([roll, pitch, heading])}}`` in **degrees**.
    """
    groups = dict(GROUPS if groups is None else groups)
    items = estimates.items() if isinstance(estimates, dict) else ((e.name, e) for e in estimates)
    masks = {g: segment_mask(rec, names) for g, names in groups.items()}
    masks["all"] = np.ones(len(rec), bool)
    out = {}
    for label, est in items:
        err = errors(est, rec, heading)
        out[label] = {g: np.degrees(rms_errors(err, m)) for g, m in masks.items()}
    return out


def format_table(table: dict, groups=None) -> str:
    """The :func:`rms_table` as fixed-width text: one column block per group, roll / pitch / heading in deg."""
    groups = list(next(iter(table.values()))) if groups is None else list(groups)
    width = max(len(k) for k in table) + 1
    cols = [max(21, len(g)) for g in groups]
    num = lambda v, w: f"{'n/a':>{w}s}" if np.isnan(v) else f"{v:{w}.2f}"  # noqa: E731
    head = f"{'roll':>6s} {'pitch':>6s} {'heading':>7s}"
    lines = [f"{'RMS error (deg)':{width}s}" + "".join(f"| {g:{c}s} " for g, c in zip(groups, cols, strict=True)),
             f"{'':{width}s}" + "".join(f"| {head:{c}s} " for c in cols)]
    lines.append("-" * len(lines[0]))
    for label, row in table.items():
        lines.append(f"{label:{width}s}" + "".join(
            f"| {num(row[g][0], 6) + ' ' + num(row[g][1], 6) + ' ' + num(row[g][2], 7):{c}s} "
            for g, c in zip(groups, cols, strict=True)))
    return "\n".join(line.rstrip() for line in lines)


# --------------------------------------------------------------------------------------
# An established filter, for comparison: VQF (Laidig and Seel, Information Fusion 2023)
# --------------------------------------------------------------------------------------
#: The turn from VQF's 9D earth frame (ENU: x east, y north, z up) to the course's NWU
#: frame: a yaw of -90 deg. Both are z-up, so roll and pitch need no conversion.
VQF_TO_NWU_YAW = -math.pi / 2


def vqf_estimate(rec: Recording, cal: Calibration | None = None, offline: bool = False, to_nwu: bool = True,
                 **params) -> Estimate:
    """The recording through VQF (the ``vqf`` package), converted to the course's convention.

    VQF takes the same inputs as this package (gyro rad/s, accelerometer m/s^2 with +g up
    at rest, magnetometer in any unit, calibrated: pass ``cal``) and returns quaternions
    ``[w, x, y, z]`` from the sensor to a z-up earth frame; with a magnetometer (9D) that
    frame is ENU, turned here to NWU (:data:`VQF_TO_NWU_YAW`); without it (6D) its heading
    reference is arbitrary: compare headings relative to the start. ``offline=True`` uses
    ``offlineVQF`` (acausal: it also looks at future samples); otherwise ``VQF.updateBatch``,
    causal, as on a live sensor. ``to_nwu=False`` keeps VQF's own heading (for checking the
    conversion). ``params`` go to VQF (e.g. ``biasClip`` in deg/s).
    """
    from vqf import VQF, offlineVQF

    _recording(rec)
    gyr, acc = np.ascontiguousarray(rec.gyr), np.ascontiguousarray(rec.acc)
    m, _ = _calibrated(rec, cal)
    m = None if m is None else np.ascontiguousarray(m)
    dt = 1.0 / rec.fs
    if offline:
        out = offlineVQF(gyr, acc, m, dt, params or None)
    else:
        f = VQF(dt, **params)
        out = f.updateBatch(gyr, acc, m) if m is not None else f.updateBatch(gyr, acc)
    q = out["quat9D"] if m is not None else out["quat6D"]
    phi, theta, psi = quat_to_euler(q)
    psi = wrap_angle(psi + VQF_TO_NWU_YAW) if (m is not None and to_nwu) else psi
    name = "VQF " + ("offline" if offline else "online") + (" 9D" if m is not None else " 6D")
    return Estimate(rec.t, phi, theta, psi, np.asarray(out["bias"]), name)


# --------------------------------------------------------------------------------------
# Figures and the slider
# --------------------------------------------------------------------------------------
_PLAIN = plt.FuncFormatter(lambda v, _: f"{v:g}")


def bode(tau: float = TAU, fs: float | None = None, omega=None) -> ct.ControlPlot:
    """Bode plot (python-control) of LP, HP and their sum, with the crossover ``1/tau`` marked.

    With ``fs`` (Hz) the discrete (Tustin) pair is drawn instead, up to just below Nyquist.
    Returns the ``ControlPlot``: assign it (``_ = fusion.bode()``).
    """
    lp, hp = pair(tau, fs)
    if omega is None:
        top = 0.9 * math.pi * fs if fs else 100.0 / tau
        omega = np.geomspace(0.01 / tau, top, 400)
    fig, axs = plt.subplots(2, 1, figsize=(7.5, 5.0), sharex=True)
    cplt = ct.bode_plot([lp, hp, lp + hp], omega=omega, dB=True, wrap_phase=True, ax=axs[:, None],
                        legend_loc="lower left",
                        label=["LP: 1/(tau s + 1), on the absolute angle", "HP: tau s/(tau s + 1), on the integrated "
                               "rate", "LP + HP"])
    for ax in axs:
        ax.axvline(1.0 / tau, color="0.4", lw=0.8, ls=":")
    axs[0].set_ylim(-70, 5)
    axs[1].set_ylim(-100, 100)
    axs[1].set_yticks([-90, -45, 0, 45, 90])
    kind = f"discrete (Tustin) at {fs:g} Hz" if fs else "continuous"
    cplt.set_plot_title(f"complementary pair, tau = {tau:g} s ({kind}); crossover 1/tau = {1 / tau:.3g} rad/s")
    return cplt


def pair_response(tau: float, omega) -> dict:
    """``|LP|``, ``|HP|``, ``|LP + HP|`` and their phases (deg) at ``omega`` (rad/s), from python-control."""
    lp, hp = pair(tau)
    w = finite(numbers(omega, "omega"), "omega")
    if np.any(w < 0):
        raise IMULabError("omega must be frequencies >= 0 in rad/s")
    out = {"omega": w}
    for key, sys in (("lp", lp), ("hp", hp), ("sum", lp + hp)):
        r = ct.frequency_response(sys, out["omega"])
        out[key] = np.asarray(r.magnitude).ravel()
        out[key + "_phase"] = np.degrees(np.asarray(r.phase).ravel())
    return out


def plot_estimates(rec: Recording, estimates, t0: float | None = None, t1: float | None = None,
                   heading: bool = True) -> Figure:
    """Roll, pitch (and heading) of several Estimates (deg) over ``t0 .. t1`` (s), against the truth if
    the recording has one (a phone's recording has none: the estimates alone, compared with each other)."""
    _recording(rec)
    true = truth(rec) if rec.ref_quat is not None else (None, None, None)
    sel = np.ones(len(rec), bool)
    if t0 is not None:
        sel &= rec.t >= t0
    if t1 is not None:
        sel &= rec.t <= t1
    rows = 3 if heading else 2
    fig, axs = plt.subplots(rows, 1, figsize=(11, 2.2 * rows + 0.6), sharex=True)
    t = rec.t[sel]
    names = ("roll phi", "pitch theta", "heading psi")
    for i, ax in enumerate(axs):
        if true[i] is not None:
            ax.plot(t, np.degrees(_gapped(true[i][sel], i != 1)), "k", lw=1.6, label="ground truth")
        for est in estimates:
            x = (est.phi, est.theta, est.psi)[i]
            if x is not None:
                ax.plot(t, np.degrees(_gapped(x[sel], i != 1)), lw=0.8, label=est.name)
        ax.set_ylabel(f"{names[i]} (deg)")
        ax.grid(True, lw=0.3)
    axs[0].legend(fontsize=8, loc="upper right", ncol=2)
    axs[0].set_title(rec.label + ("" if true[0] is not None else ": no ground truth, the estimates alone"),
                     fontsize=10)
    axs[-1].set_xlabel("time (s)")
    fig.tight_layout()
    return fig


def _gapped(x, wraps: bool) -> np.ndarray:
    # no line across the +/-180 deg cut
    if not wraps:
        return x
    return np.where(np.r_[False, np.abs(np.diff(x)) > math.pi], np.nan, x)


class SliderData(NamedTuple):
    """What the crossover slider needs, computed once (nothing here depends on the slider).

    The filter runs from the recording's start (as :func:`on_recording` and :func:`tradeoff`
    run it), so the slider's RMS errors are the same numbers as theirs and as
    :func:`check_crossover`'s; the figure shows ``shown`` (s), the span of the groups' segments.
    """

    label: str  # the recording's label
    fs: float
    t: np.ndarray  # (n,) s, from the recording's start to the end of the groups' last segment
    acc: np.ndarray  # (n, 3)
    gyr: np.ndarray  # (n, 3) raw readings
    bias: np.ndarray  # (3,) rad/s, from the opening rest of the whole recording
    true_phi: np.ndarray | None  # None: the recording has no ground truth
    true_theta: np.ndarray | None
    acc_theta: np.ndarray  # the accelerometer's pitch, rad
    masks: dict  # group -> (n,) bool, the samples of its segments
    moving: str  # the group shaded in the figure (the accelerating moves)
    spans: tuple  # ((t0, t1), ...) s: the moving group's segments
    shown: tuple  # (t0, t1) s: the stretch drawn
    omega: np.ndarray  # Bode frequency grid, rad/s


def prepare(rec: Recording, groups: dict | None = None, moving: str = "accelerating") -> SliderData:
    """The slider's data: ``rec`` from its start to the end of the last segment of ``groups``.

    ``groups``: label -> segment names, as :func:`rms_table` and :func:`check_crossover` take
    them (default :data:`GROUPS`; ``lessons.choose`` gives ``part.groups``); ``moving``: the
    group shaded in the figure. A recording without ground truth works too (no RMS errors).
    """
    _recording(rec)
    groups = dict(GROUPS if groups is None else groups)
    if moving not in groups:
        raise IMULabError(f"moving must be one of the groups ({', '.join(groups)}); got {moving!r}")
    for names in groups.values():
        segment_mask(rec, names)  # names a missing segment
    spans = [rec.segments[s] for names in groups.values() for s in names]
    t0, t1 = min(a for a, _ in spans), max(b for _, b in spans)
    bias = rest_bias(rec.gyr, rec.acc, rec.t)
    part = rec.between(rec.t[0], t1)
    phi_t, theta_t = truth(part)[:2] if part.ref_quat is not None else (None, None)
    _, theta_a = tilt_exact(part.acc)
    masks = {g: segment_mask(part, names) for g, names in groups.items()}
    return SliderData(rec.label, part.fs, part.t, part.acc, part.gyr, bias, phi_t, theta_t, theta_a, masks, moving,
                      tuple(rec.segments[s] for s in groups[moving]), (float(t0), float(t1)),
                      np.geomspace(1e-3, 30.0, 200))


def crossover_study(data: SliderData, tau: float = TAU, remove_bias: bool = True) -> dict:
    """The numbers behind the slider: the filter (tilt only) on the stretch, and its RMS errors (rad).

    Keys: ``theta`` (estimate, rad), ``rms`` (group -> (roll, pitch) RMS error, rad; NaN
    without ground truth), ``rms_acc`` (the accelerometer alone, pitch RMS in the ``moving``
    group), and the pair's frequency response (``lp``, ``hp``, ``sum``, magnitudes).
    """
    est = recursive(data.acc, data.gyr, data.fs, tau, bias=data.bias if remove_bias else None)
    resp = pair_response(tau, data.omega)
    if data.true_theta is None:
        rms = {g: np.full(2, np.nan) for g in data.masks}
        rms_acc = math.nan
    else:
        e = np.column_stack([wrap_angle(est.phi - data.true_phi), est.theta - data.true_theta])
        rms = {g: rms_errors(e, m) for g, m in data.masks.items()}
        m = data.masks[data.moving]
        rms_acc = float(np.sqrt(np.mean((data.acc_theta - data.true_theta)[m] ** 2)))
    return {"tau": float(tau), "theta": est.theta, "rms": rms, "rms_acc": rms_acc,
            "lp": resp["lp"], "hp": resp["hp"], "sum": resp["sum"]}


def show_crossover(data: SliderData, tau: float = TAU, remove_bias: bool = True) -> Figure:
    """The slider's figure: the pair's magnitude with the crossover (and 2 pi rad/s, a one-second move),
    and pitch against the truth (the accelerometer's and the filter's alone without one)."""
    res = crossover_study(data, tau, remove_bias)
    fig = plt.figure(figsize=(11, 3.9))
    gs = fig.add_gridspec(1, 2, width_ratios=(1, 2.4), left=0.065, right=0.99, bottom=0.13, top=0.8, wspace=0.16)
    axb, axt = fig.add_subplot(gs[0]), fig.add_subplot(gs[1])
    w = data.omega
    axb.semilogx(w, 20 * np.log10(res["lp"]), color="tab:blue")
    axb.semilogx(w, 20 * np.log10(res["hp"]), color="tab:orange")
    axb.semilogx(w, 20 * np.log10(res["sum"]), color="k", lw=1.2)
    axb.axvline(1.0 / tau, color="tab:red", lw=0.8)
    axb.axvline(_TWO_PI, color="0.5", lw=0.8, ls="--")
    axb.set_ylim(-40, 5)
    axb.set_yticks([-40, -20, -3, 0])
    axb.set_xlabel("frequency (rad/s)")
    axb.set_ylabel("magnitude (dB)")
    axb.xaxis.set_major_locator(plt.FixedLocator([1e-3, 1e-2, 1e-1, 1, _TWO_PI]))
    axb.xaxis.set_major_formatter(plt.FuncFormatter(lambda v, _: "2π" if abs(v - _TWO_PI) < 1e-9 else f"{v:g}"))
    axb.xaxis.set_minor_locator(plt.NullLocator())
    axb.grid(True, axis="x", lw=0.3)
    axb.set_title(f"LP (blue), HP (orange), sum (black); 2π rad/s dashed\ncrossover 1/tau = {1 / tau:.3g} rad/s "
                  "(red)", fontsize=9)
    k = slice(None, None, 4)  # 50 points a second are plenty on screen, and draw four times faster
    shown = (data.t >= data.shown[0]) & (data.t <= data.shown[1])
    t = data.t[shown][k]
    axt.plot(t, np.degrees(data.acc_theta[shown][k]), color="0.65", lw=0.6)
    if data.true_theta is not None:
        axt.plot(t, np.degrees(data.true_theta[shown][k]), "k", lw=1.4)
    axt.plot(t, np.degrees(res["theta"][shown][k]), color="tab:orange", lw=1.0)
    for a, b in data.spans:
        axt.axvspan(a, b, color="0.93", zorder=0)
    # +/-45 deg, or wider where the filter or the truth goes further (a long tau with the raw gyro drifts off)
    seen = [np.abs(np.degrees(res["theta"][shown]))]
    if data.true_theta is not None:
        seen.append(np.abs(np.degrees(data.true_theta[shown])))
    top = float(np.nanmax(np.concatenate(seen))) if np.any(np.isfinite(np.concatenate(seen))) else 0.0
    lim = 45.0 if top <= 40.0 else min(95.0, 10.0 * np.ceil((top + 5.0) / 10.0))
    axt.set_ylim(-lim, lim)
    axt.set_yticks(np.arange(-(lim // 20) * 20, (lim // 20) * 20 + 1, 20))
    axt.xaxis.set_major_locator(plt.MaxNLocator(6))
    axt.set_xlabel("time (s)")
    axt.set_ylabel("pitch (deg)")
    how = f"tau = {tau:g} s, gyro bias {'removed' if remove_bias else 'NOT removed'}"
    if data.true_theta is None:
        axt.set_title(f"{how}; no ground truth in this recording\npitch: filter (orange), accelerometer (grey; "
                      f"{data.moving} shaded)", fontsize=9)
    else:
        rms = "; ".join(f"{g} {np.degrees(r[0]):.2f} / {np.degrees(r[1]):.2f}" for g, r in res["rms"].items())
        axt.set_title(f"{how}. RMS roll / pitch (deg): {rms}\npitch: truth (black), filter (orange), accelerometer "
                      f"(grey, {np.degrees(res['rms_acc']):.1f} deg RMS in the shaded {data.moving} moves)",
                      fontsize=9)
    fig.text(0.01, 0.97, f"{data.label}, {data.shown[0]:g} to {data.shown[1]:g} s", fontsize=9, va="top")
    return fig


def crossover_explorer(data: SliderData) -> widgets.interactive:
    """A tau slider (0.1 .. 20 s) and a bias check box, redrawing :func:`show_crossover`."""
    import ipywidgets as ipw

    from .widgets import explorer, slider

    return explorer(lambda tau, remove_bias: show_crossover(data, tau, remove_bias),
                    tau=slider(TAU, 0.1, 20.0, 0.1, "crossover time constant tau", "s"),
                    remove_bias=ipw.Checkbox(value=True, description="remove the gyro bias measured at rest"))


# --------------------------------------------------------------------------------------
# The exercise's check: the filter at the student's tau, against the limits
# --------------------------------------------------------------------------------------
def crossover_errors(rec: Recording, tau: float, groups: dict | None = None, bias=None) -> dict[str, np.ndarray]:
    """RMS (roll, pitch) error (rad) of the filter at ``tau`` (s) in each group of segments.

    The filter as :func:`on_recording` runs it (tilt only, from the recording's start;
    ``bias`` None: the raw gyro), so these are the numbers of :func:`rms_table` on its
    estimate. ``groups`` default :data:`GROUPS`.
    """
    res = tradeoff(rec, [time_constant(tau)], bias=bias, groups=groups)
    return {g: v[0] for g, v in res.items() if g != "tau"}


def crossover_roll_deg(rec: Recording, tau, groups: dict | None = None, limits_deg: dict | None = None,
                       bias=None) -> np.ndarray:
    """RMS roll error (deg) at ``tau`` in each group of ``limits_deg`` (default :data:`CROSSOVER_LIMITS_DEG`:
    accelerating, then quiet), the raw gyro unless ``bias``: the exercise's second answer.

    NaN for a ``tau`` that is not yet a positive number (``...`` in the exercise cell), so a
    self-check can be built before the student has answered.
    """
    _recording(rec)
    limits = CROSSOVER_LIMITS_DEG if limits_deg is None else limits_deg
    try:
        value = (float(np.asarray(tau, dtype=float).reshape(-1)[0])
                 if np.size(tau) == 1 and not isinstance(tau, (str, bytes)) else math.nan)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and value > 0 and 1.0 / value < math.pi * rec.fs):
        return np.full(len(limits), np.nan)
    rms = crossover_errors(rec, value, groups, bias)
    return np.array([np.degrees(rms[g][0]) for g in limits])


def _deg_text(value: float, limit: float) -> str:
    """``value`` (deg) at 2 decimals, or 3 where 2 would read as the limit itself."""
    return f"{value:.3f}" if f"{value:.2f}" == f"{limit:.2f}" else f"{value:.2f}"


def crossover_verdict(rec: Recording, tau, limits_deg: dict | None = None, groups: dict | None = None,
                      bias=None, column: int = 0) -> tuple[str, str]:
    """The verdict of :func:`check_crossover` and its detail, without printing: ``(verdict, detail)``.

    ``verdict`` is one of :data:`imu_lab.selfcheck.PASS`, ``FAIL``, ``NOT_DONE``.
    """
    if is_todo(tau):
        return NOT_DONE, "replace the ... in the exercise cell with your tau (s), then run this check again"
    if isinstance(tau, (str, bytes)):
        return FAIL, f"your tau is text ({tau!r}); give a number of seconds, without quotes"
    if np.size(tau) != 1:
        return FAIL, f"give one tau (a number of seconds); got {np.size(tau)} values"
    try:
        value = float(np.asarray(tau, dtype=float).reshape(-1)[0])
    except (TypeError, ValueError):
        return FAIL, f"give tau as a number of seconds; got {tau!r}"
    if not math.isfinite(value) or value <= 0:
        return FAIL, f"tau must be a positive number of seconds; got {value:g}"
    if 1.0 / value >= math.pi * rec.fs:
        return FAIL, f"tau = {value:g} s is shorter than a sample allows (1/tau above Nyquist); tau is in seconds"
    limits = dict(CROSSOVER_LIMITS_DEG if limits_deg is None else limits_deg)
    rms = crossover_errors(rec, value, groups, bias)
    angle = ("roll", "pitch")[column]
    missing = [g for g in limits if g not in rms]
    if missing:
        raise IMULabError(f"no group {missing[0]!r} in groups; they are: {', '.join(rms)}")
    got = {g: float(np.degrees(rms[g][column])) for g in limits}
    bad = [g for g in limits if not got[g] < limits[g]]
    if not bad:
        return PASS, f"at tau = {value:g} s {angle} RMS is " + " and ".join(
            f"{_deg_text(got[g], limits[g])} deg {g} (< {limits[g]:g} deg)" for g in limits)
    # which way to move: the filter once more at a slightly longer tau says whether the broken errors fall
    longer = crossover_errors(rec, 1.2 * value, groups, bias)
    falls = [np.degrees(longer[g][column]) < got[g] for g in bad]
    it = "them" if len(bad) > 1 else "it"
    why = (f"a longer tau lowers {it}: a short tau lets the accelerations in" if all(falls) else
           f"a shorter tau lowers {it}: a long tau lets the gyro bias drift in (b tau)" if not any(falls) else
           "a longer tau lowers one and raises the other: no tau near this one meets both")
    return FAIL, f"at tau = {value:g} s " + " and ".join(
        f"{g} {angle} is {_deg_text(got[g], limits[g])} deg > {limits[g]:g} deg" for g in bad) + f"; {why}"


def check_crossover(name: str, rec: Recording, tau, limits_deg: dict | None = None, groups: dict | None = None,
                    bias=None, column: int = 0) -> None:
    """Run the filter at the student's ``tau`` (s) and print one verdict, as :mod:`imu_lab.selfcheck` does.

    Correct when the RMS roll error (``column`` 1: pitch) of every group is under its limit
    (``limits_deg``: group -> deg, default :data:`CROSSOVER_LIMITS_DEG`), with the raw gyro
    (``bias=None``) unless a bias is given; otherwise the verdict names each limit broken and
    what that says about tau. :func:`crossover_verdict` gives the verdict without printing it.
    """
    say(name, *crossover_verdict(rec, tau, limits_deg, groups, bias, column))


def tradeoff(rec: Recording, taus, bias="rest", groups: dict | None = None) -> dict:
    """RMS roll and pitch error (rad) of the recursive filter against ``tau`` (s), per group of segments.

    Runs the filter (tilt only) on the recording from the start to the end of the last
    segment of ``groups`` (default :data:`GROUPS`). Returns ``tau`` (n,) and, per group,
    an (n, 2) array of (roll, pitch) RMS errors.
    """
    _recording(rec)
    groups = dict(GROUPS if groups is None else groups)
    ends = [rec.segments[s][1] for names in groups.values() for s in names if s in rec.segments]
    if not ends:
        raise IMULabError(f"recording {rec.name!r} has none of the segments of groups {groups}; it has: "
                          + (", ".join(rec.segments) or "none") + ". Pass groups={label: (segment names)}")
    end = max(ends)
    taus = numbers(taus, "taus")
    if taus.ndim != 1 or taus.size == 0:
        raise IMULabError(f"taus must be a 1-D list of time constants (s); got shape {taus.shape}")
    b = _resolve_bias(rec, bias, warn=False)
    part = rec.between(rec.t[0], end)
    phi_t, theta_t, _ = truth(part)
    masks = {g: segment_mask(part, names) for g, names in groups.items()}
    out = {"tau": taus, **{g: np.empty((taus.size, 2)) for g in groups}}
    for i, tau in enumerate(taus):
        est = recursive(part.acc, part.gyr, part.fs, tau, bias=b)
        e = np.column_stack([wrap_angle(est.phi - phi_t), est.theta - theta_t])
        for g, m in masks.items():
            out[g][i] = rms_errors(e, m)
    return out


def tau_window(curves: dict, limits: dict, column: int = 0) -> tuple[float, float]:
    """The range of tau (s) over which every group's RMS error stays under its limit (rad).

    ``curves``: a :func:`tradeoff` result; ``limits``: group -> largest RMS error (rad);
    ``column``: 0 roll, 1 pitch. The edges are interpolated linearly in log(tau) between
    the grid points. Raises :class:`IMULabError` when no tau on the grid meets all limits.
    """
    tau = np.asarray(curves["tau"], float)
    ok = np.ones(tau.size, bool)
    for g, lim in limits.items():
        if g not in curves:
            have = ", ".join(k for k in curves if k != "tau")
            raise IMULabError(f"no curve for group {g!r}; the curves have: {have}")
        ok &= curves[g][:, column] < lim
    if not ok.any():
        raise IMULabError("no tau on the grid keeps every error under its limit; loosen the limits or widen the grid")
    i0, i1 = int(np.argmax(ok)), int(tau.size - 1 - np.argmax(ok[::-1]))
    if not ok[i0:i1 + 1].all():
        raise IMULabError("the taus that meet the limits are not one range; use a finer grid")

    def edge(i, j):  # where the binding curve crosses its limit between grid points i (ok) and j (not ok)
        if j < 0 or j >= tau.size:
            return tau[i]
        frac = []
        for g, lim in limits.items():
            a, b = curves[g][i, column] - lim, curves[g][j, column] - lim
            if b >= 0 > a:
                frac.append(a / (a - b))
        f = min(frac) if frac else 0.0
        return float(np.exp(np.log(tau[i]) + f * (np.log(tau[j]) - np.log(tau[i]))))

    return edge(i0, i0 - 1), edge(i1, i1 + 1)


def plot_tradeoff(curves: dict, label: str = "", mark: float | None = TAU) -> Figure:
    """RMS error (deg) against tau (s, log axis): one panel per curve set (e.g. raw and bias-corrected gyro).

    ``curves``: panel title -> :func:`tradeoff` result.
    """
    fig, axs = plt.subplots(1, len(curves), figsize=(5.2 * len(curves), 3.8), sharey=True, squeeze=False)
    styles = {"quiet": "tab:blue", "accelerating": "tab:red"}
    for ax, (title, res) in zip(axs[0], curves.items(), strict=True):
        for g in (k for k in res if k != "tau"):
            c = styles.get(g, None)
            ax.plot(res["tau"], np.degrees(res[g][:, 0]), "-", color=c, label=f"{g}: roll")
            ax.plot(res["tau"], np.degrees(res[g][:, 1]), "--", color=c, label=f"{g}: pitch")
        if mark:
            ax.axvline(mark, color="0.4", lw=0.8, ls=":")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("crossover time constant tau (s)")
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="both", lw=0.3)
        ax.xaxis.set_major_formatter(_PLAIN)
        ax.yaxis.set_major_formatter(_PLAIN)
    axs[0, 0].set_ylabel("RMS error (deg)")
    axs[0, 0].legend(fontsize=8)
    if label:
        fig.suptitle(label, fontsize=10)
    fig.tight_layout()
    return fig
