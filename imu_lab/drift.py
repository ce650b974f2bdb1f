"""Drift of an integrated gyro, and its bias from a stationary segment (lesson 02).

Sensor model (per axis, rad/s): ``y(t) = omega(t) + b + n(t)``, ``b`` a bias (nearly
constant), ``n`` white noise of density ``N`` (rad/s/sqrt(Hz)); see :mod:`imu_lab.gyro`.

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
"""

from __future__ import annotations

import warnings
from typing import NamedTuple

import numpy as np
from scipy.ndimage import uniform_filter1d

from .conventions import G
from .gyro import _DPS, _bias3, _gyr, _seconds, _times, rates
from .validate import IMULabError, UnitWarning, caller_level, finite, nonnegative, numbers, positive, vectors


# --------------------------------------------------------------------------------------
# Drift prediction
# --------------------------------------------------------------------------------------
def bias_drift(t, bias) -> np.ndarray:
    """Angle error (rad) of a constant bias ``b`` (rad/s) after ``t`` seconds: ``b t``."""
    return finite(numbers(bias, "bias"), "bias") * finite(numbers(t, "t"), "t")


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
    A ``std`` above :data:`MAX_WANDER` warns (:class:`~imu_lab.validate.UnitWarning`): deg/h?
    """
    t = finite(numbers(t, "t"), "t")
    if np.any(t < 0):
        raise IMULabError("wander_drift: times must be >= 0 (s since the integration started)")
    s2 = _wander_std(std) ** 2
    tc = _seconds(corr_time, "corr_time", "It is the wander's correlation time, e.g. 100")
    r = nonnegative(rest_s, "rest_s", "s", "It is the length of the rest the bias was estimated on")

    def f_same(a):
        return 2.0 * s2 * tc * (a - tc * -np.expm1(-a / tc))

    def f(a, b):
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        return f_same(lo) + s2 * tc**2 * -np.expm1(-lo / tc) * -np.expm1(-(hi - lo) / tc)

    var = f_same(t) if r == 0 else f_same(t) - 2.0 * (t / r) * f(t, r) + (t / r) ** 2 * f_same(r)
    return np.sqrt(np.maximum(var, 0.0))


#: rad/s (about 3 deg/s, 10^4 deg/h): a bias wander larger than this looks like a std given in deg/h or deg/s.
MAX_WANDER = 0.05


def _wander_std(std) -> float:
    """The wander's std (rad/s); warns (:class:`UnitWarning`) above :data:`MAX_WANDER`, which looks like deg/h."""
    s = nonnegative(std, "std", "rad/s", "It is the wander's standard deviation, in rad/s (not deg/h)")
    if s > MAX_WANDER:
        warnings.warn(
            f"std looks like deg/h (or deg/s), not rad/s: {s:g} rad/s is a bias wandering by {np.degrees(s):.3g} "
            "deg/s, while a MEMS gyro's bias instability is a few to tens of deg/h (1e-5 to 1e-4 rad/s). Convert "
            "with np.radians(std) / 3600 from deg/h, np.radians(std) from deg/s (if the wander really is this "
            "large, ignore imu_lab.validate.UnitWarning)", UnitWarning, stacklevel=caller_level())
    return s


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

    Both readings are first averaged over ``window`` seconds (centred; at most the
    recording's duration, or 1 s), then a sample is
    still when ``|omega - b| < rate_threshold`` (rad/s) and ``| |a| - g | < acc_threshold``
    (m/s^2). ``bias`` (rad/s, 3 values) defaults to 0: a MEMS gyro's zero-rate offset
    can reach several deg/s, so without it the rate threshold must lie above it
    (:func:`detect_stationary` handles this with two passes). A horizontal acceleration
    changes ``|a|`` only to second order, ``a_h^2 / (2 g)``: a level body sliding on a
    table can look still.
    """
    w, a, t = _still_inputs(gyr, acc, t)
    rate_threshold, acc_threshold, window, g = _thresholds(rate_threshold, acc_threshold, window, g, t)
    return _stationary_mask(w, a, t, rate_threshold, acc_threshold, window, None if bias is None else _bias3(bias), g)


def _still_inputs(gyr, acc, t, argument_order: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``gyr``, ``acc`` (N, 3) and ``t`` (N,) checked once for the functions below (``argument_order``: the
    swapped-arguments check of :func:`detect_stationary` first)."""
    if argument_order:
        _argument_order(gyr, acc, t)
    w, _ = _gyr(gyr)
    a, _ = vectors(acc, "acc")
    finite(a, "acc")
    if a.shape != w.shape:
        raise IMULabError(f"gyr and acc must have the same shape; got {w.shape} and {a.shape}")
    t = _times(t, w.shape[0])
    if w.shape[0] < 2:
        raise IMULabError("stationary_mask needs at least 2 samples")
    return w, a, t


def _thresholds(rate_threshold, acc_threshold, window, g, t) -> tuple[float, float, float, float]:
    return (positive(rate_threshold, "rate_threshold", "rad/s", "For 0.5 deg/s pass np.radians(0.5)"),
            positive(acc_threshold, "acc_threshold", "m/s^2"), _window(window, t), positive(g, "g", "m/s^2"))


def _window(window, t: np.ndarray) -> float:
    """The averaging window (s), at most the recording's duration (or 1 s): a longer one averages nothing more,
    and would ask for ``window * fs`` samples of memory (10^9 s at 200 Hz: 1.6 TB)."""
    window = _seconds(window, "window", "It is the averaging window in seconds, e.g. 0.2")
    span = float(t[-1] - t[0])
    if window > max(span, 1.0):
        raise IMULabError(f"window = {window:g} s is longer than the recording ({span:.3g} s): the readings are "
                          "averaged over window seconds (not samples), so it can be at most that long; a fraction of "
                          "a second suits a stillness test, e.g. window=0.2 (the default)")
    return window


def _stationary_mask(w, a, t, rate_threshold: float, acc_threshold: float, window: float, bias, g: float):
    """:func:`stationary_mask` of checked arrays and numbers (``bias`` None or (3,) rad/s)."""
    size = max(1, int(round(window * _fs(t))))
    ws = uniform_filter1d(w, size, axis=0, mode="nearest")
    acs = uniform_filter1d(a, size, axis=0, mode="nearest")
    if bias is not None:
        ws = ws - bias
    return (np.linalg.norm(ws, axis=1) < rate_threshold) & (np.abs(np.linalg.norm(acs, axis=1) - g) < acc_threshold)


def stationary_segments(mask, t, min_duration: float = 2.0) -> list[tuple[float, float]]:
    """Runs of True in ``mask`` lasting at least ``min_duration`` s, as (first, last) sample times (s)."""
    m = np.asarray(mask, dtype=bool)
    if m.ndim != 1:
        raise IMULabError(f"mask must be 1-D, one bool per sample; got shape {m.shape}")
    return _segments(m, _times(t, m.size), _min_duration(min_duration))


def _segments(m: np.ndarray, t: np.ndarray, min_duration: float) -> list[tuple[float, float]]:
    """:func:`stationary_segments` of a checked mask, times and duration."""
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
    w, a, t = _still_inputs(gyr, acc, t, argument_order=True)
    return _detect_stationary(w, a, t, rate_threshold, acc_threshold, min_duration, window, first_pass, g)


def _detect_stationary(w, a, t, rate_threshold: float = 0.5 * _DPS, acc_threshold: float = 0.5,
                       min_duration: float = 2.0, window: float = 0.2, first_pass: float = 10.0 * _DPS,
                       g: float = G) -> Stationary:
    """:func:`detect_stationary` of checked arrays (a Recording's, or :func:`_still_inputs`'); checks the numbers."""
    min_duration = _min_duration(min_duration)
    first_pass = positive(first_pass, "first_pass", "rad/s", "For 10 deg/s pass np.radians(10)")
    rate_threshold, acc_threshold, window, g = _thresholds(rate_threshold, acc_threshold, window, g, t)
    loose = segments_mask(t, _segments(
        _stationary_mask(w, a, t, first_pass, acc_threshold, window, None, g), t, min_duration))
    if not loose.any():
        raise IMULabError(
            f"no still stretch of at least {min_duration:g} s was found (rate below {np.degrees(first_pass):.1f} deg/s "
            f"and | |a| - g | below {acc_threshold:g} m/s^2); record a few seconds at rest or loosen the thresholds"
        )
    first_bias = np.median(w[loose], axis=0)
    mask = _stationary_mask(w, a, t, rate_threshold, acc_threshold, window, first_bias, g)
    segs = _segments(mask, t, min_duration)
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
    return _estimate_bias(w, mask)


def _estimate_bias(w: np.ndarray, mask: np.ndarray | None) -> BiasEstimate:
    """:func:`estimate_bias` of checked rates and mask."""
    n = w.shape[0]
    if mask is not None:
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


def quiet_span(gyr, t, k: float = 6.0, edge: float = 1.0, margin: float = 0.1) -> tuple[int, int]:
    """Sample range ``[i0, i1)`` of a still stretch without the start (or end) of a motion at its edges.

    A still stretch found from smoothed rates (or marked in a file) can reach into the slow start
    of the next motion: a few samples far off the rest's level that inflate its peak-to-peak
    spread. A sample is off when an axis departs from the stretch's median by more than ``k``
    robust standard deviations (1.4826 x the median absolute deviation; white noise reaches 6 of
    them about once in 10^9 samples); only the first and last ``edge`` seconds are searched, and
    ``margin`` seconds more are cut beyond the outermost such sample. ``(0, N)`` when none is off.
    """
    w, _ = _gyr(gyr)
    t = _times(t, w.shape[0])
    dev = np.abs(w - np.median(w, axis=0))
    sigma = 1.4826 * np.median(dev, axis=0)
    off = np.any(dev > k * np.maximum(sigma, np.finfo(float).tiny), axis=1)
    i0, i1 = 0, w.shape[0]
    head = np.flatnonzero(off & (t < t[0] + edge))
    tail = np.flatnonzero(off & (t > t[-1] - edge))
    if head.size:
        i0 = int(np.searchsorted(t, t[head[-1]] + margin, side="right"))
    if tail.size:
        i1 = int(np.searchsorted(t, t[tail[0]] - margin, side="left"))
    return (i0, i1) if i1 - i0 >= 2 else (0, w.shape[0])


def _edge_run(off: np.ndarray, t: np.ndarray, gap: float) -> int:
    """Samples at the start of ``off`` in runs of off samples (less than ``gap`` seconds apart) from the first."""
    i = 0
    while i < off.size and off[i]:
        i += int(np.argmax(~off[i:])) if (~off[i:]).any() else off.size - i  # to the end of this run
        nxt = np.flatnonzero(off[i:])
        if nxt.size and t[i + nxt[0]] - t[i] < gap:
            i += int(nxt[0])
    return i


def steady_field_span(mag, t, k: float = 6.0, window: float = 0.25, gap: float = 0.5,
                      margin: float = 0.1) -> tuple[int, int]:
    """Sample range ``[i0, i1)`` of a still stretch without a change of the field strength ``|m|`` at its edges.

    A magnet brought near a sensor held still moves the magnetometer, not the gyro. ``|m|`` averaged over
    ``window`` s is off beyond ``k`` robust standard deviations (and 1 % of the level) from its median; off
    runs under ``gap`` s apart reaching an end are cut, ``margin`` s more. ``(0, N)`` when none is."""
    t, m = np.asarray(t, dtype=float), np.linalg.norm(np.asarray(mag, dtype=float), axis=1)
    if m.size < 10:
        return 0, m.size
    h, i, c = int(round(window / 2 / float(np.median(np.diff(t))))), np.arange(m.size), np.r_[0.0, np.cumsum(m)]
    lo, hi = np.maximum(i - h, 0), np.minimum(i + h + 1, m.size)  # a window cut at the ends: a higher threshold
    s = (c[hi] - c[lo]) / (hi - lo)
    dev = np.abs(s - np.median(s))
    off = dev > np.maximum(k * 1.4826 * np.median(dev) * np.sqrt((2 * h + 1) / (hi - lo)), 0.01 * np.median(s))
    i0, i1 = _edge_run(off, t, gap), m.size - _edge_run(off[::-1], -t[::-1], gap)
    if i0:
        i0 = int(np.searchsorted(t, t[i0 - 1] + margin, side="right"))
    if i1 < m.size:
        i1 = int(np.searchsorted(t, t[i1] - margin, side="left"))
    return (i0, i1) if i1 - i0 >= 2 else (0, m.size)
