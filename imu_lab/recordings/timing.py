"""Time lines, resampling, sample rates and segments of a recording.

Sample-and-hold
---------------
A magnetometer usually runs slower than the accelerometer and gyro (100 Hz against
200 Hz in the course recording), and a recording holds its last reading on the IMU
timeline. Use only the distinct samples (:func:`distinct_indices`): a held copy is not
a new measurement, so keeping it counts the same reading twice (uneven weights when
the rates are not in a whole-number ratio, and coverage, sample counts and residual
statistics that overstate the evidence); and a held value belongs to the instant it
was read, so comparing it with the attitude of a later tick adds a time lag of up to
one magnetometer period.
"""

from __future__ import annotations

import math

import numpy as np

from ..validate import IMULabError, positive


def median_rate(t) -> float:
    """Sample rate (Hz) from the median interval of increasing time stamps ``t`` (s)."""
    d = np.diff(np.asarray(t, dtype=float))
    d = d[d > 0]
    if d.size == 0:
        raise IMULabError("cannot tell a rate: fewer than two distinct time stamps")
    return 1.0 / float(np.median(d))


def resample(t, x, t_new, method: str = "linear") -> np.ndarray:
    """Values of ``x`` (N, k) sampled at ``t`` (N,), at the times ``t_new`` (M,).

    ``"linear"``: straight lines between neighbouring samples (``numpy.interp``);
    ``"hold"``: the last sample at or before each time (sample-and-hold). ``t_new`` must
    lie within ``[t[0], t[-1]]``.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    t_new = np.asarray(t_new, dtype=float)
    x2 = x.reshape(len(t), -1)
    if method == "hold":
        idx = np.clip(np.searchsorted(t, t_new, side="right") - 1, 0, len(t) - 1)
        out = x2[idx]
    elif method == "linear":
        with np.errstate(all="ignore"):
            out = np.column_stack([np.interp(t_new, t, x2[:, j]) for j in range(x2.shape[1])])
    else:
        raise IMULabError(f"resample method must be 'linear' or 'hold'; got {method!r}")
    return out.reshape((len(t_new),) + x.shape[1:])


def held_rate(x, t) -> float | None:
    """The rate (Hz) at which a held (sample-and-hold) signal really changes.

    Counts the rows where any component differs from the row before and divides by the
    duration. None if the signal never changes.
    """
    x = np.asarray(x, dtype=float)
    t = np.asarray(t, dtype=float)
    changes = int(np.count_nonzero(np.any(np.diff(x, axis=0) != 0, axis=1)))
    span = float(t[-1] - t[0])
    return changes / span if changes and span > 0 else None


def detect_rest(
    t, gyr, threshold: float = 0.1, min_duration: float = 1.0, within: float = 10.0
) -> tuple[float, float] | None:
    """The opening stationary part ``(t0, t1)`` (s) of a recording, or None.

    Stationary: the gyro rate magnitude, averaged over 0.25 s, stays below ``threshold``
    (rad/s) for at least ``min_duration`` s. The first such stretch that starts within
    ``within`` s of the beginning is returned (so a tap on the screen at the start is skipped).
    """
    t = np.asarray(t, dtype=float)
    with np.errstate(all="ignore"):
        w = np.linalg.norm(np.asarray(gyr, dtype=float), axis=1)
    if t.size < 4:
        return None
    rate = median_rate(t)
    if not math.isfinite(rate):
        return None
    n = int(min(max(1, round(0.25 * rate)), t.size))
    c = np.cumsum(np.r_[0.0, w])  # moving mean over n samples, centred, O(N)
    lo = np.clip(np.arange(t.size) - n // 2, 0, t.size)
    hi = np.clip(lo + n, 0, t.size)
    with np.errstate(all="ignore"):
        smooth = (c[hi] - c[lo]) / (hi - lo)
    still = np.r_[0, (smooth < threshold).astype(int), 0]
    edges = np.diff(still)
    for s, e in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1, strict=True):
        if t[s] - t[0] > within:
            break
        if t[e] - t[s] >= min_duration:
            return float(t[s]), float(t[e])
    return None


SEGMENT_SLACK_S = 1.0  # s: how far a segment given by hand may overrun the recording's ends


def _rest_from_acc(t, acc) -> tuple[float, float] | None:
    """The opening still stretch (within 10 s of the start, 1 s or longer) from the accelerometer alone."""
    if acc is None:
        return None
    from .frames import still_spans

    for s, e in still_spans(t, acc, min_duration=1.0):
        if t[s] - t[0] > 10.0:
            break
        return float(t[s]), float(t[e - 1])
    return None


def segments_for(t, gyr, segments, acc=None) -> dict[str, tuple[float, float]]:
    """Segments given by hand (checked against the recording's span), and an opening ``"rest"`` found from
    the gyroscope (or, without one, from the accelerometer ``acc``) unless one is given."""
    out = {}
    for k, span in dict(segments or {}).items():
        try:
            a, b = (float(v) for v in span)
        except (TypeError, ValueError):
            raise IMULabError(f"segment {k!r} must be (start, end) in seconds; got {span!r}") from None
        if not (a < b) or b < t[0] or a > t[-1]:
            raise IMULabError(
                f"segment {k!r} = ({a:g}, {b:g}) s is empty or outside the recording ({t[0]:.3f} to {t[-1]:.3f} s)"
            )
        if a < t[0] - SEGMENT_SLACK_S or b > t[-1] + SEGMENT_SLACK_S:
            raise IMULabError(
                f"segment {k!r} = ({a:g}, {b:g}) s runs past the recording, which lasts from {t[0]:.2f} to "
                f"{t[-1]:.2f} s: check the times you wrote down (seconds from the start of the recording)"
            )
        out[k] = (max(a, float(t[0])), min(b, float(t[-1])))
    if "rest" not in out:
        rest = detect_rest(t, gyr) if gyr is not None else _rest_from_acc(t, acc)
        if rest:
            out = {"rest": rest, **out}
    return out


def check_gap(name: str, t: np.ndarray, t0: float, t1: float, max_gap: float | None) -> None:
    if max_gap is None:
        return
    inside = t[(t >= t0) & (t <= t1)]
    edges = np.r_[t0, inside, t1]
    d = np.diff(edges)
    if d.size and d.max() > max_gap:
        k = int(np.argmax(d))
        raise IMULabError(
            f"the {name} has no samples for {d[k]:.2f} s after t = {edges[k]:.2f} s; interpolating across would "
            f"invent data. Load a part without the gap (t_span=(start, end)), or pass max_gap=None to fill it anyway"
        )


def rate_from(fs) -> float:
    """``fs`` as a positive finite rate in Hz, or a clear error."""
    try:
        value = float(fs)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise IMULabError(f"fs must be a positive rate in Hz; got {fs!r}")
    return value


def timeline(t0: float, t1: float, fs: float) -> np.ndarray:
    fs = rate_from(fs)
    n = (t1 - t0) * fs
    if not math.isfinite(n) or n > 2e7:
        raise IMULabError(f"a {t1 - t0:.3g} s span at {fs:.3g} Hz would be {n:.3g} samples; choose a lower fs")
    return t0 + np.arange(int(math.floor(n + 1e-9)) + 1) / fs


def distinct_indices(t, mag_rate: float | None) -> np.ndarray:
    """Indices of the samples at which a sample-and-hold magnetometer actually read.

    ``t`` (N,) s on the IMU timeline; ``mag_rate`` (Hz) the magnetometer's own rate,
    as in :attr:`Recording.mag_rate`. A new reading is taken in the first IMU tick of
    each magnetometer period ``[k / mag_rate, (k + 1) / mag_rate)``; the ticks after it
    in the same period repeat it. The first sample is always kept. ``mag_rate=None``
    (a magnetometer at the IMU rate) keeps every sample.

    Why only these: a held copy is not a new measurement (counting it doubles some
    readings and not others, and overstates the evidence), and it belongs to the
    instant it was read, not to the later tick that repeats it.
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 1:
        raise IMULabError(f"t must be a 1-D array of times (s); got shape {t.shape}")
    if mag_rate is None:
        return np.arange(t.size)
    mag_rate = positive(mag_rate, "mag_rate", "Hz")
    period = np.floor(t * mag_rate + 1e-6)
    keep = np.ones(t.size, dtype=bool)
    keep[1:] = period[1:] != period[:-1]
    return np.flatnonzero(keep)


def clip_span(t0: float, t1: float, t_span, clock: str = "seconds") -> tuple[float, float]:
    """The span ``t0 .. t1`` (s) cut to ``t_span = (start, end)`` where given (None: as it is)."""
    if t_span is None:
        return t0, t1
    try:
        a, b = (float(v) for v in t_span)
    except (TypeError, ValueError):
        raise IMULabError(f"t_span must be (start, end) in {clock}; got {t_span!r}") from None
    return max(t0, a), min(t1, b)
