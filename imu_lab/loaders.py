"""Your own recordings: phone exports (phyphox) and generic CSV or MATLAB files.

Every loader returns a :class:`~imu_lab.recording.Recording` in the course's units
(m/s^2, rad/s, uT, s) with time starting at 0, so any lesson takes it with one changed line.
Units are converted where they are declared, and checked against what a body on Earth
measures, so that a file in the wrong unit stops with a message instead of giving nonsense:

=============  =====================================  ==================================
channel        statistic checked                      plausible range (course units)
=============  =====================================  ==================================
accelerometer  median of |a|                          5 to 20 m/s^2 (g = 9.81 m/s^2)
gyroscope      99th percentile of |w|                 at most 40 rad/s (2000 deg/s = 34.9)
magnetometer   median of |m|                          5 to 300 uT (the Earth: 25 to 65 uT)
time           median sample interval -> rate         1 Hz to 20 kHz
=============  =====================================  ==================================

So |a| near 1 means the file is in g, gyro values in the hundreds mean deg/s, |m| near 0.5
means gauss (1 gauss = 100 uT), and a time column stepping by 10 means milliseconds. With
``units="auto"`` (or one channel set to ``"auto"``) the loader picks the unit that fits and
says so in the provenance; with a declared unit that does not fit, it stops and names the
unit that would. ``check_units=False`` turns the checks off.

Blank cells, bad rows, big files
--------------------------------
A blank (or NaN) reading in a CSV or .mat file, such as a slower sensor leaves in a shared
log, is filled from that sensor's own readings: linearly in time for the accelerometer and
gyroscope, held for the magnetometer (whose rate becomes ``mag_rate``); a gap longer than
``max_gap`` stops the load, and the provenance counts what was filled. Infinite values,
time that steps back or repeats, and text where a number should be are refused with the
row or line. Files may be UTF-8 (with or without a byte-order mark), UTF-16 with its mark
(a spreadsheet's "Unicode text") or Latin-1. A clean file is read in chunks by numpy's C
reader, so memory follows the number of values, not the size of the text.

phyphox
-------
phyphox (RWTH Aachen University) is a free app that records a phone's sensors. For the
lessons, make one experiment that records the three sensors together: in the app, "+" ->
"New experiment", tick Accelerometer, Gyroscope and Magnetometer. Its export ("CSV",
any of the app's variants) is a zip with one file per sensor and a ``meta/`` folder::

    Accelerometer.csv   "Time (s)","Acceleration x (m/s^2)","Acceleration y (m/s^2)","Acceleration z (m/s^2)"
    Gyroscope.csv       "Time (s)","Gyroscope x (rad/s)","Gyroscope y (rad/s)","Gyroscope z (rad/s)"
    Magnetometer.csv    "Time (s)","Magnetic field x (µT)","Magnetic field y (µT)","Magnetic field z (µT)"
    meta/device.csv     "property","value" rows: phone model, phyphox version, ...
    meta/time.csv       start/pause events: experiment time and the phone's clock

Numbers are written like ``1.037495816E-2``; the app offers five variants: comma, tab or
semicolon between columns with a decimal point, and tab or semicolon with a decimal comma
(``1,037495816E-2``). A column shorter than the others is padded with ``NaN``. The loader
reads the zip or the unpacked folder, recognises each file by the units in its header (so
an export from a one-sensor experiment, ``Raw Data.csv``, or a translated header works too),
and refuses "acceleration without g" (linear acceleration), which the lessons cannot use.

Axes and signs: phyphox gives each sensor in the phone's frame, x to the right edge of
the screen, y to its top edge, z out of the screen (right-handed). The accelerometer reads
the reaction to gravity, +9.81 m/s^2 on z for a phone lying face up (Android's convention;
phyphox on iOS converts Core Motion's reading, in g with the opposite sign, to the same).
That is the course's convention (+g on the up axis), so nothing is flipped: the phone is
the body. Yaw 0 means the phone's right edge points to magnetic north.

Each sensor has its own time stamps. The recording's timeline covers the span where all
sensors overlap, at ``fs`` (default: the slower of the accelerometer's and the gyroscope's
median rates). The accelerometer and gyroscope are interpolated linearly onto it,
``x(t) = x_k + (x_{k+1} - x_k) (t - t_k) / (t_{k+1} - t_k)``; the magnetometer, usually much
slower, is held between its samples (sample-and-hold, like the course recording), and its
own median rate is ``mag_rate``. A gap longer than ``max_gap`` in any sensor stops the load
rather than being interpolated across.

Segments: give ``segments={"rest": (0, 10), ...}`` (s, in the recording's time); unless
they name a ``"rest"``, the loaders look for an opening stationary part (smoothed |w| below
0.1 rad/s for at least 1 s, starting in the first 10 s) and call it ``"rest"``. A segment
may overrun the recording's ends by up to ``SEGMENT_SLACK_S`` (it is cut there); more is
an error, since it usually means a time typed wrong.
"""

from __future__ import annotations

import codecs
import csv
import io
import itertools
import math
import re
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

import numpy as np
import scipy.io

from .conventions import G
from .recording import Recording
from .validate import IMULabError, positive

if TYPE_CHECKING:
    from ipywidgets import interactive
    from matplotlib.figure import Figure

# --------------------------------------------------------------------------------------
# Units
# --------------------------------------------------------------------------------------
#: Factors to the course's units, by channel; keys are lower case.
UNIT_FACTORS: dict[str, dict[str, float]] = {
    "t": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9},
    "acc": {"m/s^2": 1.0, "g": G, "mg": G / 1000.0},
    "gyr": {"rad/s": 1.0, "deg/s": math.pi / 180.0},
    "mag": {"ut": 1.0, "gauss": 100.0, "mg": 0.1, "nt": 1e-3, "t": 1e6},
}
_ALIASES = {
    "acc": {"m/s2": "m/s^2", "m/s**2": "m/s^2", "m s^-2": "m/s^2", "m/s/s": "m/s^2"},
    "gyr": {"dps": "deg/s", "°/s": "deg/s", "degree/s": "deg/s", "deg s^-1": "deg/s", "rad s^-1": "rad/s"},
    "mag": {"µt": "ut", "μt": "ut", "microtesla": "ut", "g": "gauss", "gs": "gauss", "milligauss": "mg", "mgauss": "mg",
            "tesla": "t"},
    "t": {"sec": "s", "second": "s", "seconds": "s", "µs": "us", "μs": "us"},
}
_NAMES = {"t": "time", "acc": "accelerometer", "gyr": "gyroscope", "mag": "magnetometer"}
_COURSE_UNIT = {"t": "s", "acc": "m/s^2", "gyr": "rad/s", "mag": "ut"}


def _unit_key(channel: str, unit: str) -> str:
    u = unit.strip().lower().replace("²", "^2").replace(" ", "")
    u = _ALIASES[channel].get(u, u)
    u = _ALIASES[channel].get(unit.strip().lower(), u)
    if u not in UNIT_FACTORS[channel] and u != "auto":
        known = ", ".join(repr(_show(k, channel)) for k in UNIT_FACTORS[channel])
        raise IMULabError(f"unknown {_NAMES[channel]} unit {unit!r}; use one of {known} or 'auto'")
    return u


def _show(unit: str, channel: str = "mag") -> str:
    """A unit key as people write it (the keys are lower case)."""
    if channel != "mag":
        return unit
    return {"ut": "uT", "nt": "nT", "t": "T", "mg": "mG"}.get(unit, unit)


def _statistic(channel: str, x: np.ndarray) -> float:
    """The number the unit check looks at, in the file's own unit."""
    with np.errstate(all="ignore"):
        if channel == "t":
            d = np.diff(x)
            d = d[np.isfinite(d) & (d > 0)]
            return float(np.median(d)) if d.size else math.nan
        n = np.linalg.norm(x, axis=1)
        n = n[np.isfinite(n)]
        if n.size == 0:
            return math.nan
        return float(np.percentile(n, 99) if channel == "gyr" else np.median(n))


def _plausible(channel: str, value_course_units: float) -> bool:
    v = value_course_units
    if not math.isfinite(v):
        return False
    if channel == "t":
        return v > 0 and 1.0 <= 1.0 / v <= 20000.0
    if channel == "acc":
        return 5.0 <= v <= 20.0
    if channel == "gyr":
        return v <= 40.0
    return 5.0 <= v <= 300.0


def _describe(channel: str, stat: float, unit: str) -> str:
    u = _show(unit, channel)
    if not math.isfinite(stat):
        return "it has no finite values to judge by" if channel != "t" else "its time column never increases"
    if channel == "t":
        return f"its time column steps by {stat:.3g} {u} (median)"
    if channel == "acc":
        return f"its median |a| is {stat:.3g} {u} (a body on Earth reads about 9.81 m/s^2 = 1 g on average)"
    if channel == "gyr":
        return f"its 99th-percentile |w| is {stat:.3g} {u} (hand motion stays below about 35 rad/s = 2000 deg/s)"
    return f"its median |m| is {stat:.3g} {u} (the Earth's field is 25 to 65 uT = 0.25 to 0.65 gauss)"


def infer_unit(channel: str, x) -> str | None:
    """The first unit (course unit first) in which ``x`` looks like what the sensor measures on Earth."""
    stat = _statistic(channel, np.asarray(x, dtype=float))
    for unit, factor in UNIT_FACTORS[channel].items():
        if _plausible(channel, stat * factor):
            return unit
    return None


def convert_units(x, channel: str, unit: str = "auto", *, check: bool = True) -> tuple[np.ndarray, str]:
    """``x`` (in ``unit``, or ``"auto"``) in the course's units, and the unit it was taken to be in.

    ``channel`` is ``"t"``, ``"acc"``, ``"gyr"`` or ``"mag"``. With ``check`` a declared unit
    in which the data does not look like what the sensor measures on Earth raises
    :class:`IMULabError` naming the unit that fits (see the module docstring).
    """
    if channel not in UNIT_FACTORS:
        raise IMULabError(f"unknown channel {channel!r}; use one of {', '.join(UNIT_FACTORS)}")
    x = np.asarray(x, dtype=float)
    key = _unit_key(channel, unit)
    if key == "auto":
        key = infer_unit(channel, x)
        if key is None:
            if check:
                raise IMULabError(_unit_error(channel, x, None))
            key = _COURSE_UNIT[channel]
    elif check:
        stat = _statistic(channel, x)
        if not _plausible(channel, stat * UNIT_FACTORS[channel][key]):
            raise IMULabError(_unit_error(channel, x, key))
    return x * UNIT_FACTORS[channel][key], key


def _unit_error(channel: str, x: np.ndarray, declared: str | None) -> str:
    stat = _statistic(channel, x)
    fits = infer_unit(channel, x)
    if declared is None:
        head = f"the {_NAMES[channel]} data fits no unit: {_describe(channel, stat, 'file units')}"
    else:
        head = (f"the {_NAMES[channel]} data does not look like {_show(declared, channel)}: "
                f"{_describe(channel, stat, declared)}")
    if fits is not None and fits != declared:
        shown = _show(fits, channel)
        fix = (f"; the numbers fit {shown!r}: declare units={{{channel!r}: {shown!r}}} "
               "(or units='auto' to let the loader convert)")
    elif channel == "acc" and math.isfinite(stat) and stat * UNIT_FACTORS["acc"][declared or "m/s^2"] < 5.0:
        fix = ("; if the values are near 0 the file holds acceleration *without* g (linear acceleration): "
               "record the accelerometer with g instead")
    elif channel == "mag" and math.isfinite(stat) and stat * UNIT_FACTORS["mag"][declared or "ut"] > 300.0:
        fix = "; a field this strong is a magnet or a large hard-iron offset near the sensor, or a wrong unit"
    else:
        fix = ""
    return head + fix + ". If the data really is in the declared unit, pass check_units=False."


# --------------------------------------------------------------------------------------
# Reading delimited text
# --------------------------------------------------------------------------------------
_SEPARATORS = ("\t", ";", ",")
_NAME_UNIT = re.compile(r"^(.*?)\s*\(([^()]*)\)\s*$")


def _decode(raw: bytes) -> str:
    """Bytes as text: UTF-16 when it starts with its byte-order mark, else UTF-8 (a BOM is skipped), else Latin-1."""
    if raw.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        return raw.decode("utf-16", errors="replace")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        return raw.removeprefix(codecs.BOM_UTF8).decode("latin-1")


def _encoding(path: Path) -> str:
    """The encoding of a file, judged from its first 64 KiB as in :func:`_decode`."""
    with path.open("rb") as f:
        start = f.read(1 << 16)
    if start.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        return "utf-16"
    try:
        codecs.getincrementaldecoder("utf-8")().decode(start, final=False)
    except UnicodeDecodeError:
        return "latin-1"
    return "utf-8-sig"


def _split(line: str, sep: str) -> list[str]:
    try:
        row = next(csv.reader([line], delimiter=sep, quotechar='"'), [])
    except csv.Error as e:
        raise IMULabError(f"cannot split the line {line[:60]!r}: {e}") from e
    return [f.strip() for f in row]


def _guess_separator(lines: list[str], source: str) -> str:
    sample = lines[:20]
    for sep in _SEPARATORS:
        counts = [len(_split(ln, sep)) for ln in sample]
        if counts[0] >= 2 and counts.count(counts[0]) >= 0.8 * len(counts):
            return sep
    raise IMULabError(
        f"{source}: cannot tell the column separator: the first lines do not split into the same number "
        "(2 or more) of columns on a tab, a semicolon or a comma. Numbers with a decimal comma need a tab or a "
        "semicolon between the columns: save the file again that way (in a spreadsheet: CSV with ';')"
    )


def _is_number(field: str) -> bool:
    try:
        float(field.replace(",", "."))
    except ValueError:
        return False
    return True


def _is_data(line: str) -> bool:
    """A line holds data unless it is blank or a ``#`` comment."""
    return bool(line.strip()) and not line.lstrip().startswith("#")


def read_table(text: str | TextIO | Path, source: str = "the file") -> tuple[list[str] | None, np.ndarray]:
    """Split delimited text into a header (or None) and a float array (rows, columns).

    The separator (tab, semicolon or comma) is found from the first lines; with a tab or
    semicolon, decimal commas are read too. Blank lines and lines starting with ``#`` are
    skipped; empty fields and ``NaN`` are NaN. The header is the first line if it is not
    all numbers. ``text`` is the text, an open text stream, or the path of a file. A
    clean file is read by numpy's C reader (``numpy.loadtxt``) a chunk at a time, so a
    large file costs about the memory of its numbers (8 bytes each), not of its text;
    anything else (empty fields, decimal commas, a line that is not numbers) is read line
    by line, which names the first bad line.
    """
    if isinstance(text, Path):
        encoding = _encoding(text)
        with text.open(encoding=encoding, errors="replace", newline=None) as stream:
            return _read_table(stream, source, text, encoding)
    return _read_table(io.StringIO(text, newline=None) if isinstance(text, str) else text, source)


def _read_table(stream: TextIO, source: str, path: Path | None = None, encoding: str | None = None):
    """:func:`read_table` on a stream (of the file at ``path``, in ``encoding``, if given)."""
    seekable = stream.seekable()
    # The first lines are read with readline(), so that the stream can still tell() where the body starts.
    head, lineno, starts = [], 0, []
    while len(head) < 51:
        pos = stream.tell() if seekable else None
        line = stream.readline()
        if not line:
            break
        lineno += 1
        line = line.rstrip("\r\n")
        if _is_data(line):
            head.append((lineno, line))
            starts.append(pos)
    if not head:
        raise IMULabError(f"{source} is empty (no lines of data)")
    sep = _guess_separator([ln for _, ln in head[:20]], source)
    first = _split(head[0][1], sep)
    header = None if all(_is_number(f) for f in first) else first
    k0 = 1 if header is not None else 0
    if len(head) == k0:
        raise IMULabError(f"{source} has a header but no rows of data")
    width = len(first)
    decimal_comma = sep != "," and any("," in ln for _, ln in head[k0:])
    if seekable and not decimal_comma:
        # numpy's C reader: fast, and it accepts no field that float() refuses. Given a file name it
        # reads the file a chunk at a time (given a stream, a line at a time).
        stream.seek(starts[k0])
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                out = np.loadtxt(stream if path is None else str(path), delimiter=sep, quotechar='"',
                                 comments=None, ndmin=2, dtype=float,
                                 skiprows=0 if path is None else head[k0][0] - 1, encoding=encoding)
            first_row = [float(f) for f in _split(head[k0][1], sep)]  # a check that the body starts there
            if out.shape[0] and out.shape[1] == width and np.array_equal(out[0], first_row, equal_nan=True):
                return header, out
        except (ValueError, TypeError):
            pass
    if seekable:
        stream.seek(starts[k0])
        lines = ((i, ln.rstrip("\r\n")) for i, ln in enumerate(stream, start=head[k0][0]))
    else:
        lines = itertools.chain(head[k0:], ((i, ln.rstrip("\r\n")) for i, ln in enumerate(stream, start=lineno + 1)))
    body = ((i, ln) for i, ln in lines if _is_data(ln))
    blocks = []
    while block := list(itertools.islice(body, _BLOCK_LINES)):
        blocks.append(_parse_block(block, sep, width, decimal_comma, source))
    return header, blocks[0] if len(blocks) == 1 else np.concatenate(blocks)


#: Lines parsed at a time on the line-by-line path: memory holds one block of text, never a whole file.
_BLOCK_LINES = 1 << 16


def _blank_field(sep: str) -> re.Pattern:
    """An empty field (spaces allowed) between separators ``sep``."""
    spaces = "[ ]*" if sep == "\t" else "[ \t]*"
    return re.compile(f"(?:^|(?<={re.escape(sep)})){spaces}(?={re.escape(sep)}|$)")


_BLANK_FIELD = {sep: _blank_field(sep) for sep in _SEPARATORS}


def _parse_block(block: list[tuple[int, str]], sep: str, width: int, decimal_comma: bool, source: str) -> np.ndarray:
    """The numbers of a block of lines, (lines, width); empty fields are NaN."""
    blank = _BLANK_FIELD[sep]
    text = [blank.sub("nan", ln.replace(",", ".") if decimal_comma else ln) for _, ln in block]
    try:  # numpy's C reader on the block
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = np.loadtxt(text, delimiter=sep, quotechar='"', comments=None, ndmin=2, dtype=float)
        if out.shape == (len(block), width):
            return out
    except (ValueError, TypeError):
        pass
    # field by field, to name the first field that is not a number
    out = np.empty((len(block), width))
    for k, (lineno, line) in enumerate(block):
        fields = _split(line, sep)
        if len(fields) != width:
            raise IMULabError(
                f"{source}, line {lineno}: {len(fields)} fields where the first line has {width}; "
                "is the file cut off or edited?"
            )
        for j, f in enumerate(fields):
            if f == "":
                out[k, j] = math.nan
                continue
            try:
                out[k, j] = float(f.replace(",", ".") if decimal_comma else f)
            except ValueError:
                raise IMULabError(f"{source}, line {lineno}, column {j + 1}: {f[:40]!r} is not a number") from None
    return out


# --------------------------------------------------------------------------------------
# Time lines, resampling, rates, segments
# --------------------------------------------------------------------------------------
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


def _segments(t, gyr, segments) -> dict[str, tuple[float, float]]:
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
        rest = detect_rest(t, gyr)
        if rest:
            out = {"rest": rest, **out}
    return out


def _check_gap(name: str, t: np.ndarray, t0: float, t1: float, max_gap: float | None) -> None:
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


def _rate(fs) -> float:
    """``fs`` as a positive finite rate in Hz, or a clear error."""
    try:
        value = float(fs)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise IMULabError(f"fs must be a positive rate in Hz; got {fs!r}")
    return value


def _timeline(t0: float, t1: float, fs: float) -> np.ndarray:
    fs = _rate(fs)
    n = (t1 - t0) * fs
    if not math.isfinite(n) or n > 2e7:
        raise IMULabError(f"a {t1 - t0:.3g} s span at {fs:.3g} Hz would be {n:.3g} samples; choose a lower fs")
    return t0 + np.arange(int(math.floor(n + 1e-9)) + 1) / fs


# --------------------------------------------------------------------------------------
# phyphox
# --------------------------------------------------------------------------------------
@dataclass
class SensorSeries:
    """One sensor of an export: its own time stamps (in ``t_unit``), values (M, 3) in ``unit`` (as the file
    names it), and its file."""

    kind: str
    t: np.ndarray
    values: np.ndarray
    unit: str
    source: str
    t_unit: str = "s"

    @property
    def rate(self) -> float:
        return median_rate(self.t)


def _kind_of(filename: str, header: list[str] | None):
    """(kind, time column, [x, y, z] columns, unit, time unit) of one export file, or None (another sensor)."""
    if header is None or len(header) < 4:
        return None
    parsed = [(_NAME_UNIT.match(h).groups() if _NAME_UNIT.match(h) else (h, "")) for h in header]
    names = [n.strip().lower() for n, _ in parsed]
    tcol = next((j for j, n in enumerate(names) if n.startswith("time") or n in ("t", "zeit", "temps")), 0)
    axes = []
    for axis in "xyz":
        j = next((j for j, n in enumerate(names) if j != tcol and re.search(rf"(^|[\s_]){axis}($|[\s_])", n)), None)
        axes.append(j)
    if None in axes or len(set(axes)) < 3:
        axes = [j for j in range(len(header)) if j != tcol][:3]
    unit = parsed[axes[0]][1]
    try:
        t_unit = _unit_key("t", parsed[tcol][1]) if parsed[tcol][1] else "s"
    except IMULabError:
        t_unit = "s"
    low_file = filename.lower()
    linear = "linear" in names[axes[0]] or "linear" in low_file or "without" in low_file
    for kind in ("acc", "gyr", "mag"):
        try:
            key = _unit_key(kind, unit) if unit else None
        except IMULabError:
            key = None
        if key:
            return ("lin" if kind == "acc" and linear else kind), tcol, axes, unit.strip(), t_unit
    by_file = (("linear", "lin", "m/s^2"), ("acceler", "acc", "m/s^2"), ("gyro", "gyr", "rad/s"),
               ("magnet", "mag", "µT"))
    for word, kind, key in by_file:
        if word in low_file:
            return kind, tcol, axes, key, t_unit
    return None


def _export_files(path: Path) -> tuple[dict[str, str], dict[str, str]]:
    """The CSV texts of an export (zip or folder): ({file name: text}, {meta file name: text})."""
    data, meta = {}, {}

    def put(name: str, raw: bytes):
        p = Path(name)
        if p.suffix.lower() != ".csv" or p.name.startswith("._"):
            return
        (meta if p.parent.name.lower() == "meta" else data)[p.name] = _decode(raw)

    if path.is_dir():
        for f in sorted(path.rglob("*.csv")):
            put(str(f.relative_to(path)), f.read_bytes())
    elif zipfile.is_zipfile(path):
        try:
            with zipfile.ZipFile(path) as z:
                for info in z.infolist():
                    if not info.is_dir():
                        put(info.filename, z.read(info))
        except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, RuntimeError, NotImplementedError, EOFError,
                ValueError) as e:
            raise IMULabError(f"{path.name} is a damaged zip file ({e}); export it again from the app") from e
    else:
        raise IMULabError(
            f"{path} is neither a folder nor a zip file; give the zip phyphox exported (or the folder it unpacks to)"
        )
    return data, meta


def _read_phyphox(path: Path) -> tuple[dict[str, SensorSeries], dict[str, str]]:
    if not path.exists():
        raise IMULabError(f"no phyphox export at {path}; check the path (relative paths start at {Path.cwd()})")
    data, meta = _export_files(path)
    if not data:
        raise IMULabError(f"{path.name} holds no CSV files; export the experiment from phyphox as CSV (not Excel)")
    found: dict[str, SensorSeries] = {}
    for fname, text in data.items():
        header, table = read_table(text, fname)
        kind = _kind_of(fname, header)
        if kind is None:
            continue
        kind, tcol, axes, unit, t_unit = kind
        if kind in found:
            raise IMULabError(f"{path.name} has two {_NAMES.get(kind, kind)} files ({found[kind].source}, {fname})")
        cols = table[:, [tcol, *axes]]
        if np.isinf(cols).any():
            row = int(np.argmax(np.any(np.isinf(cols), axis=1))) + 1
            raise IMULabError(f"{fname}: {int(np.isinf(cols).sum())} infinite value(s) (first in row {row} of the "
                              "data); a sensor never reads infinity: export the experiment again")
        cols = cols[np.all(np.isfinite(cols), axis=1)]
        t, first = np.unique(cols[:, 0], return_index=True)
        if t.size < 2:
            raise IMULabError(f"{fname}: fewer than two samples with numbers in time and x, y, z")
        found[kind] = SensorSeries(kind, t, cols[first, 1:], unit, fname, t_unit)
    return found, _device(meta)


def read_phyphox(path) -> dict[str, SensorSeries]:
    """The sensors of a phyphox export (zip or folder), each on its own time stamps, units as in the file.

    Keys: ``"acc"``, ``"gyr"``, ``"mag"`` and ``"lin"`` (acceleration without g), for those
    present. Rows with NaN (phyphox pads short columns with NaN) are dropped; time stamps
    are sorted and duplicates dropped.
    """
    return _read_phyphox(Path(path))[0]


#: The file in ``meta/`` where :func:`write_phyphox_export` keeps the source's name and provenance
#: (its credit and licence, for a published dataset); phyphox itself writes no such file.
SOURCE_FILE = "imu-lab-source.csv"


def _device(meta: dict[str, str]) -> dict[str, str]:
    """``meta/device.csv`` as {property: value} (empty if absent or unreadable)."""
    out = {}
    for line in meta.get("device.csv", "").splitlines()[1:]:
        for sep in _SEPARATORS:
            try:
                row = _split(line, sep)
            except IMULabError:
                continue
            if len(row) == 2:
                out[row[0]] = row[1]
                break
    if out.get("deviceBrand") == "imu-lab":  # the recording an export was written from
        rows = csv.reader(io.StringIO(meta.get(SOURCE_FILE, "")), delimiter=",", quotechar='"')
        for key, value, *_ in (row + [""] for row in rows):
            if key in ("name", "provenance") and value:
                out[f"source{key.title()}"] = value
    return out


def common_span(series: dict) -> tuple[float, float]:
    """The span ``(t0, t1)`` (s) in which every sensor of ``series`` ({name: Series}) has samples.

    ``t0 = max_i t_i,first`` and ``t1 = min_i t_i,last``: the latest first time stamp and the
    earliest last one. :func:`load_phyphox` resamples over this span.
    """
    if not series:
        raise IMULabError("no sensors given: pass the dict that read_phyphox returns")
    return max(float(s.t[0]) for s in series.values()), min(float(s.t[-1]) for s in series.values())


def load_phyphox(
    path,
    fs: float | None = None,
    *,
    segments: dict | None = None,
    t_span: tuple[float, float] | None = None,
    max_gap: float | None = 0.5,
    name: str | None = None,
    simulated: bool | None = None,
    check_units: bool = True,
) -> Recording:
    """Load a phyphox export (zip or folder) with accelerometer, gyroscope and magnetometer.

    The sensors are resampled onto one timeline over the span where they overlap
    (``t_span``, in experiment time, narrows it), at ``fs`` Hz (default: the slower of the
    accelerometer's and gyroscope's rates); accelerometer and gyroscope linearly, the
    magnetometer held. Time starts at 0 at the start of that span. ``simulated`` defaults to
    what ``meta/device.csv`` says (True only for exports written by
    :func:`write_phyphox_export` from a simulated recording). See the module docstring for
    the format, the axes and the unit checks.
    """
    path = Path(path)
    series, device = _read_phyphox(path)
    if "acc" not in series:
        if "lin" in series:
            raise IMULabError(
                f"{path.name} holds acceleration *without* g (linear acceleration, {series['lin'].source}); the "
                "lessons need the accelerometer with gravity. Record with the Accelerometer sensor ('Acceleration "
                "with g'), together with the gyroscope and the magnetometer"
            )
        raise IMULabError(_missing(path, series, "accelerometer"))
    if "gyr" not in series:
        raise IMULabError(_missing(path, series, "gyroscope"))
    used = {k: series[k] for k in ("acc", "gyr", "mag") if k in series}
    conv = {}
    for k, s in used.items():
        s.t, _ = convert_units(s.t, "t", s.t_unit, check=check_units)
        conv[k], _ = convert_units(s.values, k, s.unit, check=check_units)
    t0, t1 = common_span(used)
    if t_span is not None:
        try:
            a, b = (float(v) for v in t_span)
        except (TypeError, ValueError):
            raise IMULabError(f"t_span must be (start, end) in seconds of experiment time; got {t_span!r}") from None
        t0, t1 = max(t0, a), min(t1, b)
    if not t1 > t0:
        spans = ", ".join(f"{_NAMES[k]} {s.t[0]:.2f}-{s.t[-1]:.2f} s" for k, s in used.items())
        raise IMULabError(f"{path.name}: the sensors' time spans do not overlap (in the span asked for): {spans}")
    for k, s in used.items():
        _check_gap(_NAMES[k], s.t, t0, t1, max_gap)
    rates = {k: s.rate for k, s in used.items()}
    fs = _rate(fs) if fs is not None else min(rates["acc"], rates["gyr"])
    t_new = _timeline(t0, t1, fs)
    if t_new.size < 2:
        raise IMULabError(
            f"{path.name}: the sensors overlap for only {t1 - t0:.3g} s, less than two samples at {fs:g} Hz"
        )
    acc = resample(used["acc"].t, conv["acc"], t_new, "linear")
    gyr = resample(used["gyr"].t, conv["gyr"], t_new, "linear")
    mag = resample(used["mag"].t, conv["mag"], t_new, "hold") if "mag" in used else None
    if simulated is None:
        simulated = device.get("deviceBrand") == "imu-lab" and "simulated" in device.get("deviceModel", "").lower()
    phone = " ".join(v for v in (device.get("deviceBrand"), device.get("deviceModel")) if v) or "unknown phone"
    version = device.get("version")
    rate_text = ", ".join(f"{_NAMES[k]} {r:.1f} Hz ({used[k].source})" for k, r in rates.items())
    t = t_new - t0
    return Recording(
        t=t,
        acc=acc,
        gyr=gyr,
        mag=mag,
        name=name or f"phyphox {path.stem}",
        provenance=(
            ("SIMULATED data written in phyphox's format; " if simulated else "")
            + (f"written from {device.get('sourceName', 'a recording')}: {device['sourceProvenance']}; "
               if "sourceProvenance" in device else "")
            + f"phyphox export {path.name} from {phone}" + (f", phyphox {version}" if version else "")
            + f": {rate_text}; resampled to {fs:.1f} Hz over experiment time {t0:.3f} to {t1:.3f} s "
            "(t = 0 at its start), accelerometer and gyroscope linearly, magnetometer held. "
            "Body frame: the phone's (x right edge, y top edge, z out of the screen)."
        ),
        simulated=bool(simulated),
        mag_rate=rates.get("mag"),
        segments=_segments(t, gyr, segments),
        check_units=check_units,
    )


def _missing(path: Path, series: dict, what: str) -> str:
    have = ", ".join(f"{_NAMES.get(k, 'linear acceleration')} ({s.source})" for k, s in series.items()) or "none"
    return (
        f"{path.name} has no {what} (sensors found: {have}). Record the three sensors together in one experiment: "
        "in phyphox, '+' -> 'New experiment', tick Accelerometer, Gyroscope and Magnetometer, then export as CSV"
    )


# --------------------------------------------------------------------------------------
# Writing phyphox's format (for examples and tests)
# --------------------------------------------------------------------------------------
_PHYPHOX_SETS = {
    "acc": ("Accelerometer", "Acceleration {} (m/s^2)"),
    "gyr": ("Gyroscope", "Gyroscope {} (rad/s)"),
    "mag": ("Magnetometer", "Magnetic field {} (µT)"),
}


def _java_number(x: float, decimal: str) -> str:
    """A number as phyphox writes it (Java pattern 0.000000000E0): 1.037495816E-2."""
    if not math.isfinite(x):
        return "NaN"
    mantissa, exponent = f"{x:.9E}".split("E")
    return f"{mantissa}E{int(exponent)}".replace(".", decimal)


def write_phyphox_export(
    rec: Recording,
    path,
    *,
    rates: dict[str, float] | None = None,
    offsets: dict[str, float] | None = None,
    sep: str = ",",
    decimal: str = ".",
) -> Path:
    """Write a recording in phyphox's CSV export format (a folder, or a zip if ``path`` ends in .zip).

    Each sensor is sampled from the recording at its own rate (``rates``, Hz; default the
    recording's rate, and ``mag_rate`` for the magnetometer) starting ``offsets`` s after the
    recording's start: accelerometer and gyroscope by linear interpolation, magnetometer
    held. ``sep`` and ``decimal`` choose one of phyphox's variants. ``meta/device.csv`` names
    imu-lab as the source (and says "simulated" for a simulated recording), and
    ``meta/imu-lab-source.csv`` holds the recording's name and provenance (with a published
    dataset's credit and licence), so that :func:`load_phyphox` keeps the simulated label and the credit.
    """
    path = Path(path)
    if (sep, decimal) not in {(",", "."), ("\t", "."), (";", "."), ("\t", ","), (";", ",")}:
        raise IMULabError(
            f"phyphox writes comma/tab/semicolon with '.', or tab/semicolon with ','; got {sep!r}, {decimal!r}"
        )
    rates = {"acc": rec.fs, "gyr": rec.fs, "mag": rec.mag_rate or rec.fs, **(rates or {})}
    offsets = {"acc": 0.0, "gyr": 0.0, "mag": 0.0, **(offsets or {})}
    files = {}
    for kind, (set_name, column) in _PHYPHOX_SETS.items():
        x = getattr(rec, kind)
        if x is None:
            continue
        ts = _timeline(rec.t[0] + offsets[kind], rec.t[-1], rates[kind])
        vals = resample(rec.t, x, ts, "hold" if kind == "mag" else "linear")
        head = sep.join(f'"{h}"' for h in ["Time (s)", *(column.format(a) for a in "xyz")])
        rows = [
            sep.join(_java_number(v, decimal) for v in (tk - rec.t[0], *row))
            for tk, row in zip(ts, vals, strict=True)
        ]
        files[f"{set_name}.csv"] = "\n".join([head, *rows]) + "\n"
    model = "simulated recording (imu_lab)" if rec.simulated else "converted recording (imu_lab)"
    files["meta/device.csv"] = "\n".join(
        f'"{k}"{sep}"{v}"' for k, v in (("property", "value"), ("deviceBrand", "imu-lab"),
                                         ("deviceModel", model))
    ) + "\n"
    source = io.StringIO()
    csv.writer(source, lineterminator="\n").writerows(
        [("name", rec.name), ("provenance", " ".join(rec.provenance.split()))]
    )
    files[f"meta/{SOURCE_FILE}"] = source.getvalue()
    files["meta/time.csv"] = (
        sep.join(f'"{h}"' for h in ("event", "experiment time", "system time", "system time text")) + "\n"
        + sep.join(['"START"', _java_number(0.0, decimal), f"0{decimal}000", '"1970-01-01 00:00:00.000 UTC+00:00"'])
        + "\n"
    )
    if path.suffix.lower() == ".zip":
        path.parent.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
            for fname, text in files.items():
                z.writestr(fname, text.encode("utf-8"))
    else:
        for fname, text in files.items():
            (path / fname).parent.mkdir(parents=True, exist_ok=True)
            (path / fname).write_bytes(text.encode("utf-8"))
    return path


# --------------------------------------------------------------------------------------
# Generic CSV and MATLAB files
# --------------------------------------------------------------------------------------
_WIDTHS = {"acc": 3, "gyr": 3, "mag": 3, "ref_quat": 4}


def _units_for(units) -> dict[str, str]:
    base = dict(_COURSE_UNIT)
    if units is None:
        return base
    if isinstance(units, str):
        if units != "auto":
            raise IMULabError(f"units must be a dict such as {{'acc': 'g', 'gyr': 'deg/s'}} or 'auto'; got {units!r}")
        return dict.fromkeys(base, "auto")
    unknown = set(units) - set(base)
    if unknown:
        raise IMULabError(f"units for unknown channels {sorted(unknown)}; the channels are t, acc, gyr, mag")
    return {**base, **units}


def _is_held(x: np.ndarray) -> bool:
    """True if the signal repeats its value on more than 10 % of rows (sample-and-hold)."""
    return len(x) > 2 and float(np.mean(np.any(np.diff(x, axis=0) != 0, axis=1))) < 0.9


_CHANNEL_NAMES = {**_NAMES, "ref_quat": "reference quaternion"}


def _refuse_infinite(path: Path, t, chans: dict) -> None:
    for k, v in [*(() if t is None else [("t", t)]), *chans.items()]:
        bad = np.isinf(v) if v.ndim == 1 else np.any(np.isinf(v), axis=1)
        if bad.any():
            raise IMULabError(
                f"{path.name}: the {_CHANNEL_NAMES[k]} column(s) hold {int(bad.sum())} infinite value(s) (first in "
                f"row {int(np.argmax(bad)) + 1} of the data); a sensor never reads infinity: the file is damaged or "
                "a number overflowed. Correct those rows, or empty the fields (blank readings are filled in)"
            )


def _fill(kind: str, t: np.ndarray, x: np.ndarray, max_gap: float | None, source: str):
    """Fill blank (NaN) readings of one sensor: linearly in time, or held for the magnetometer.

    Returns the filled values, the rows within the sensor's span of readings, and how many were filled.
    """
    ok = np.all(np.isfinite(x), axis=1)
    if ok.all():
        return x, ok, 0
    name = _NAMES[kind]
    if ok.sum() < 2:
        raise IMULabError(f"{source}: the {name} columns hold numbers on {int(ok.sum())} row(s) only; "
                          f"check the column mapping, or leave {kind!r} out of it")
    tr = t[ok]
    if max_gap is not None and np.diff(tr).max() > max_gap:
        k = int(np.argmax(np.diff(tr)))
        raise IMULabError(
            f"{source}: the {name} has no readings for {tr[k + 1] - tr[k]:.2f} s after t = {tr[k]:.2f} s; filling "
            "that in would invent data. Load a file without the gap, or pass max_gap=None to fill it anyway"
        )
    if kind == "mag":
        idx = np.searchsorted(tr, t, side="right") - 1
        inside = idx >= 0
        filled = x[ok][np.maximum(idx, 0)]
    else:
        inside = (t >= tr[0]) & (t <= tr[-1])
        filled = resample(tr, x[ok], t, "linear")
    return filled, inside, int(np.sum(~ok & inside))


def _assemble(path: Path, t, chans: dict, units, *, fs, name, segments, check_units, simulated, notes,
              max_gap=0.5) -> Recording:
    """Units, time line and checks shared by :func:`load_csv` and :func:`load_mat`.

    Blank (NaN) cells: rows without a time are dropped; a blank accelerometer or gyroscope
    reading is interpolated linearly in time from that sensor's own readings, a blank
    magnetometer reading holds the one before it (a slower sensor logged in the same file
    leaves such blanks); rows outside a sensor's first and last reading are dropped; the
    provenance counts all of it. Infinite values are refused.
    """
    units = _units_for(units)
    max_gap = None if max_gap is None else positive(max_gap, "max_gap", "s, or None for no limit")
    if "acc" not in chans or "gyr" not in chans:
        raise IMULabError("the mapping must name the accelerometer ('acc') and the gyroscope ('gyr') columns")
    if len(chans["acc"]) < 2:
        raise IMULabError(f"{path.name} has {len(chans['acc'])} row of data; a recording needs two or more")
    _refuse_infinite(path, t, chans)
    for k, v in chans.items():
        if k != "ref_quat" and not np.any(np.all(np.isfinite(v), axis=1)):
            raise IMULabError(f"{path.name}: the {_NAMES[k]} columns hold no numbers on any row; check the "
                              f"column mapping, or leave {k!r} out of it")
    rows = np.arange(len(chans["acc"]))  # row numbers in the file's data, for messages
    if t is not None:
        has_t = np.isfinite(t)
        if has_t.sum() < 2:
            raise IMULabError(f"{path.name}: the time column holds numbers on {int(has_t.sum())} row(s); "
                              "it needs two or more (or leave 't' out of the mapping and give fs)")
        if not has_t.all():
            notes.append(f"{int((~has_t).sum())} rows without a time dropped")
            t, rows, chans = t[has_t], rows[has_t], {k: v[has_t] for k, v in chans.items()}
    used = {}
    for k in ("acc", "gyr", "mag"):
        if k in chans:
            chans[k], used[k] = convert_units(chans[k], k, units[k], check=check_units)
    if t is not None:
        t_file = t
        t, used["t"] = convert_units(t, "t", units["t"], check=check_units)
        back = np.flatnonzero(np.diff(t) <= 0)
        if back.size:
            i = int(back[0])
            raise IMULabError(
                f"{path.name}: the time column must increase from row to row, but row {rows[i + 1] + 1} of the "
                f"data (t = {t_file[i + 1]:g}) follows row {rows[i] + 1} (t = {t_file[i]:g}); time steps back or "
                f"repeats at {back.size} place(s). Sort the rows by time and remove repeated ones (or, for evenly "
                "spaced rows, leave 't' out of the mapping and give fs)"
            )
        t = t - t[0]
    else:
        if fs is None:
            raise IMULabError("give the time column ('t' in the mapping) or the sample rate fs (Hz)")
        t = np.arange(len(chans["acc"])) / _rate(fs)
    keep = np.ones(t.size, dtype=bool)
    reading_rate = None  # a magnetometer logged on fewer rows: its own rate, from the rows it has
    if "mag" in chans:
        has_mag = np.all(np.isfinite(chans["mag"]), axis=1)
        if not has_mag.all() and has_mag.sum() >= 2:
            reading_rate = median_rate(t[has_mag])
    for k in ("acc", "gyr", "mag"):
        if k in chans:
            chans[k], inside, filled = _fill(k, t, chans[k], max_gap, path.name)
            keep &= inside
            if filled:
                how = "held from the reading before" if k == "mag" else "interpolated linearly in time"
                notes.append(f"{filled} blank {_NAMES[k]} readings {how}")
    if keep.sum() < 2:
        raise IMULabError(f"{path.name}: the sensors' readings overlap on fewer than two rows")
    if not keep.all():
        notes.append(f"{int((~keep).sum())} rows before the first or after the last reading of a sensor dropped")
        t, chans = t[keep], {k: v[keep] for k, v in chans.items()}
        t = t - t[0]
    if fs is not None and "t" in used:
        t_new = _timeline(0.0, float(t[-1]), _rate(fs))
        held = "mag" in chans and _is_held(chans["mag"])
        for k in chans:
            chans[k] = resample(t, chans[k], t_new, "hold" if (k == "mag" and held) else "linear")
        if "ref_quat" in chans:
            with np.errstate(all="ignore"):
                chans["ref_quat"] /= np.linalg.norm(chans["ref_quat"], axis=1, keepdims=True)
        notes.append(f"resampled to {float(fs):g} Hz")
        t = t_new
    mag = chans.get("mag")
    mag_rate = None
    if mag is not None and _is_held(mag):
        mag_rate = reading_rate or held_rate(mag, t)
    order = ("t", "acc", "gyr", "mag")
    unit_text = ", ".join(f"{_NAMES[k]} in {_show(used[k], k)}" for k in order if k in used)
    return Recording(
        t=t,
        acc=chans["acc"],
        gyr=chans["gyr"],
        mag=mag,
        ref_quat=chans.get("ref_quat"),
        name=name or path.stem,
        provenance=f"loaded from {path.name}: {unit_text}" + "".join(f"; {s}" for s in notes),
        simulated=simulated,
        mag_rate=mag_rate,
        segments=_segments(t, chans["gyr"], segments),
        check_units=check_units,
    )


def _column(header: list[str] | None, spec, width: int, source: str) -> int:
    if isinstance(spec, (int, np.integer)) and not isinstance(spec, bool):
        if not 0 <= int(spec) < width:
            raise IMULabError(f"{source}: column index {spec} is out of range (the file has {width} columns, 0-based)")
        return int(spec)
    if isinstance(spec, str) and header is not None:
        for match in (lambda h: h == spec, lambda h: h.strip().lower() == spec.strip().lower()):
            hits = [j for j, h in enumerate(header) if match(h)]
            if hits:
                return hits[0]
    names = ", ".join(repr(h) for h in header) if header else "none (the file has no header line: use 0-based indices)"
    raise IMULabError(f"{source}: no column {spec!r}; the columns are {names}")


def load_csv(
    path,
    columns: dict,
    units: dict | str | None = None,
    *,
    fs: float | None = None,
    name: str | None = None,
    segments: dict | None = None,
    check_units: bool = True,
    simulated: bool = False,
    max_gap: float | None = 0.5,
) -> Recording:
    """Load a delimited text file with a column mapping and declared units.

    ``columns`` maps ``"t"`` to one column and ``"acc"``, ``"gyr"`` (and optionally ``"mag"``,
    ``"ref_quat"``) to lists of 3 (4) columns, by header name or 0-based index, e.g.
    ``{"t": "time", "acc": ["ax", "ay", "az"], "gyr": [4, 5, 6]}``. ``units`` declares the
    file's units per channel (default the course's: s, m/s^2, rad/s, uT), e.g.
    ``{"t": "ms", "acc": "g", "gyr": "deg/s", "mag": "gauss"}``, or ``"auto"``. Without a time
    column give ``fs``; with both, the data is resampled to ``fs``. The data must be in
    the course's axis convention (+g on the up axis at rest).

    Blank fields (a sensor logged at a lower rate leaves them): an accelerometer or
    gyroscope reading is interpolated linearly in time, a magnetometer reading held; a
    sensor with no reading for more than ``max_gap`` s (None: no limit) stops the load.
    Infinite values are refused. A large file is read in chunks (:func:`read_table`): the
    peak memory is about three times that of its numbers (8 bytes each), under twice the
    file's size, and never the whole text at once.
    """
    path = Path(path)
    try:
        header, table = read_table(path, path.name)
    except OSError as e:
        raise IMULabError(f"cannot read {path}: {e.strerror or e}") from e
    if not isinstance(columns, dict):
        raise IMULabError("columns must be a dict such as {'t': 'time', 'acc': ['ax', 'ay', 'az'], 'gyr': [...]}")
    unknown = set(columns) - {"t", *_WIDTHS}
    if unknown:
        raise IMULabError(f"unknown channels {sorted(unknown)} in columns; use t, acc, gyr, mag, ref_quat")
    width = table.shape[1]
    chans = {}
    for k, w in _WIDTHS.items():
        if k in columns:
            specs = columns[k]
            if isinstance(specs, (str, int)) or len(specs) != w:
                axes = "w, x, y, z" if w == 4 else "x, y, z"
                raise IMULabError(f"columns[{k!r}] must list {w} columns ({axes}); got {specs!r}")
            chans[k] = table[:, [_column(header, s, width, path.name) for s in specs]]
    t = table[:, _column(header, columns["t"], width, path.name)].copy() if "t" in columns else None
    del table  # the mapped columns are copies: let a large table go
    return _assemble(path, t, chans, units, fs=fs, name=name, segments=segments, check_units=check_units,
                     simulated=simulated, notes=[], max_gap=max_gap)


def _mat_var(d: dict, spec, n: int | None, width: int, source: str) -> np.ndarray:
    def get(key):
        if key not in d:
            have = ", ".join(sorted(k for k in d if not k.startswith("__")))
            raise IMULabError(f"{source}: no variable {key!r}; it has {have}")
        try:
            return np.asarray(d[key], dtype=float)
        except (TypeError, ValueError):
            raise IMULabError(f"{source}: variable {key!r} is not numeric") from None

    if isinstance(spec, str):
        a = get(spec)
        if a.ndim == 2 and a.shape[0] == width and a.shape[1] != width:
            a = a.T
        if a.ndim != 2 or a.shape[1] != width:
            raise IMULabError(f"{source}: variable {spec!r} has shape {a.shape}; expected (N, {width})")
    else:
        if len(spec) != width:
            raise IMULabError(f"{source}: give {width} variable names or one (N, {width}) variable; got {spec!r}")
        a = np.column_stack([get(s).ravel() for s in spec]) if len({get(s).size for s in spec}) == 1 else None
        if a is None:
            raise IMULabError(f"{source}: the variables {list(spec)} have different lengths")
    if n is not None and a.shape[0] != n:
        raise IMULabError(f"{source}: {spec!r} has {a.shape[0]} samples, the accelerometer has {n}")
    return a


def load_mat(
    path,
    variables: dict,
    units: dict | str | None = None,
    *,
    fs: float | str | None = None,
    name: str | None = None,
    segments: dict | None = None,
    check_units: bool = True,
    simulated: bool = False,
    max_gap: float | None = 0.5,
) -> Recording:
    """Load a MATLAB .mat file (v5, as ``scipy.io.loadmat`` reads) with a variable mapping.

    ``variables`` maps ``"acc"``, ``"gyr"`` (and optionally ``"mag"``, ``"ref_quat"``, ``"t"``) to
    a variable of shape (N, 3) (or (3, N)) or to a list of 3 variables of N values each, e.g.
    ``{"acc": "imu_acc", "gyr": "imu_gyr", "mag": "imu_mag"}``. ``fs`` may be a number (Hz) or
    the name of a variable holding it. ``units``, ``max_gap`` and blank (NaN) readings as in
    :func:`load_csv`. A reference quaternion must already be body -> NWU (convert at the edge).
    """
    path = Path(path)
    if not path.exists():
        raise IMULabError(f"no file at {path}; check the path (relative paths start at {Path.cwd()})")
    try:
        d = scipy.io.loadmat(path)
    except NotImplementedError as e:
        raise IMULabError(f"{path.name} is a MATLAB v7.3 (HDF5) file; save it with save(..., '-v7') in MATLAB") from e
    except (OSError, ValueError, TypeError, scipy.io.matlab.MatReadError) as e:
        raise IMULabError(f"{path.name} is not a readable MATLAB .mat file ({e})") from e
    if not isinstance(variables, dict) or "acc" not in variables:
        raise IMULabError("variables must be a dict naming at least 'acc' and 'gyr', e.g. {'acc': 'imu_acc', ...}")
    unknown = set(variables) - {"t", *_WIDTHS}
    if unknown:
        raise IMULabError(f"unknown channels {sorted(unknown)} in variables; use t, acc, gyr, mag, ref_quat")
    chans = {"acc": _mat_var(d, variables["acc"], None, 3, path.name)}
    n = chans["acc"].shape[0]
    for k, w in _WIDTHS.items():
        if k in variables and k != "acc":
            chans[k] = _mat_var(d, variables[k], n, w, path.name)
    t = None
    if "t" in variables:
        t = _mat_var(d, [variables["t"]], n, 1, path.name)[:, 0]
    if isinstance(fs, str):
        fs_val = _mat_var(d, [fs], None, 1, path.name).ravel()
        if fs_val.size != 1:
            raise IMULabError(f"{path.name}: {fs!r} should hold one number (the rate in Hz)")
        fs = float(fs_val[0])
    return _assemble(path, t, chans, units, fs=fs, name=name, segments=segments, check_units=check_units,
                     simulated=simulated, notes=[], max_gap=max_gap)



# --------------------------------------------------------------------------------------
# What resampling costs (lesson 08), and its figures
# --------------------------------------------------------------------------------------
def interpolation_error(f_motion: float = 2.0, fs_sensor: float = 50.0, fs_new: float = 1000.0) -> dict:
    """Worst error of rebuilding ``sin(2 pi f t)`` from samples at ``fs_sensor``, relative to the amplitude.

    Measured on a fine grid (``fs_new``) over two periods, for linear interpolation and for
    sample-and-hold, next to the bounds ``(pi f / fs)^2 / 2`` (linear: ``h^2/8 max|x''|``) and
    ``2 pi f / fs`` (hold: ``h max|x'|``), with ``h = 1 / fs``. Keys: ``linear``, ``hold``,
    ``linear_bound``, ``hold_bound``, and the arrays ``t``, ``truth``, ``t_s``, ``x_s``,
    ``linear_fit``, ``hold_fit`` for plotting.
    """
    if not (f_motion > 0 and fs_sensor > 0 and fs_new > fs_sensor):
        raise IMULabError("need f_motion > 0, fs_sensor > 0 and fs_new > fs_sensor (all in Hz)")
    span = 2.0 / f_motion
    t_s = np.arange(int(math.floor(span * fs_sensor)) + 2) / fs_sensor
    x_s = np.sin(2 * np.pi * f_motion * t_s)[:, None]
    t = np.arange(int(math.floor(span * fs_new)) + 1) / fs_new
    truth = np.sin(2 * np.pi * f_motion * t)
    lin = resample(t_s, x_s, t, "linear")[:, 0]
    hold = resample(t_s, x_s, t, "hold")[:, 0]
    return {
        "linear": float(np.abs(lin - truth).max()),
        "hold": float(np.abs(hold - truth).max()),
        "linear_bound": (math.pi * f_motion / fs_sensor) ** 2 / 2,
        "hold_bound": 2 * math.pi * f_motion / fs_sensor,
        "t": t, "truth": truth, "t_s": t_s, "x_s": x_s[:, 0], "linear_fit": lin, "hold_fit": hold,
    }


def show_interpolation_error(f_motion: float = 2.0, fs_sensor: float = 50.0) -> Figure:
    """Figure: a sine sampled at ``fs_sensor``, rebuilt linearly and by holding, and the errors."""
    import matplotlib.pyplot as plt

    r = interpolation_error(f_motion, fs_sensor)
    fig, (ax, axe) = plt.subplots(2, 1, figsize=(9, 4.6), sharex=True, height_ratios=(2, 1))
    ax.plot(r["t"], r["truth"], "k", lw=1.2, label="motion sin(2 pi f t)")
    ax.plot(r["t_s"], r["x_s"], "o", ms=3.5, color="tab:orange", label=f"samples at {fs_sensor:g} Hz")
    ax.plot(r["t"], r["hold_fit"], color="tab:red", lw=0.9, label="held")
    ax.plot(r["t"], r["linear_fit"], color="tab:blue", lw=0.9, label="linear")
    ax.set(ylabel="value / amplitude", xlim=(0, r["t"][-1]))
    ax.legend(fontsize=8, loc="upper right", ncol=2)
    ax.set_title(f"motion {f_motion:g} Hz sampled at {fs_sensor:g} Hz: worst error linear {100 * r['linear']:.2f} %, "
                 f"held {100 * r['hold']:.1f} % of the amplitude", fontsize=10)
    axe.plot(r["t"], r["hold_fit"] - r["truth"], color="tab:red", lw=0.9)
    axe.plot(r["t"], r["linear_fit"] - r["truth"], color="tab:blue", lw=0.9)
    axe.axhline(0, color="k", lw=0.5)
    axe.set(xlabel="time (s)", ylabel="error")
    fig.tight_layout()
    return fig


def interpolation_explorer() -> interactive:
    """Sliders for the motion frequency and the sensor rate, drawing :func:`show_interpolation_error`."""
    from .widgets import explorer, slider

    return explorer(
        show_interpolation_error,
        f_motion=slider(2.0, 0.1, 10.0, 0.1, "motion frequency", "Hz"),
        fs_sensor=slider(50.0, 10.0, 400.0, 5.0, "sensor rate", "Hz"),
    )


def show_sensor_clocks(path, rec: Recording, t_from: float = 1.0, width: float = 0.1) -> Figure:
    """Figure: each sensor's own samples (x axis) and the recording resampled from them, in a short window.

    ``path`` is the phyphox export ``rec`` was loaded from; ``t_from`` and ``width`` (s) choose
    the window in the recording's time.
    """
    import matplotlib.pyplot as plt

    series = read_phyphox(path)
    t0 = max(series[k].t[0] for k in ("acc", "gyr", "mag") if k in series)
    fig, axs = plt.subplots(1, 3, figsize=(11, 3.2))
    for ax, kind in zip(axs, ("acc", "gyr", "mag"), strict=True):
        if kind not in series:
            ax.set_visible(False)
            continue
        s = series[kind]
        x = convert_units(s.values, kind, s.unit, check=False)[0][:, 0]
        tr = s.t - t0
        sel = (tr >= t_from - 0.02) & (tr <= t_from + width + 0.02)
        keep = (rec.t >= t_from) & (rec.t <= t_from + width)
        ax.plot(tr[sel], x[sel], "o", ms=5, mfc="none", color="tab:orange", label=f"own samples, {s.rate:.0f} Hz")
        y = getattr(rec, kind)[keep, 0]
        ax.plot(rec.t[keep], y, ".-" if kind != "mag" else ".", ms=4, lw=0.8, color="tab:blue",
                label=f"recording, {rec.fs:.0f} Hz" + (" (held)" if kind == "mag" else ""))
        unit = {"acc": "m/s^2", "gyr": "rad/s", "mag": "uT"}[kind]
        ax.set(title=f"{_NAMES[kind]} x", xlabel="time (s)", ylabel=unit, xlim=(t_from, t_from + width))
        ax.legend(fontsize=7)
    fig.suptitle(rec.label, fontsize=10)
    fig.tight_layout()
    return fig
