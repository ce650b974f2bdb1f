"""phyphox exports: reading them into a Recording, and writing the format (for examples and tests).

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

import csv
import io
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..units import CHANNEL_NAMES, convert_units, unit_key
from ..validate import IMULabError
from .frames import apply_axes, axis_maps, axis_text, warn_gravity
from .recording import Recording
from .tables import (
    NAME_UNIT,
    SEPARATORS,
    as_path,
    decode,
    export_csvs,
    read_table,
    split_fields,
    text_stream,
    write_export,
)
from .timing import check_gap, clip_span, median_rate, rate_from, resample, segments_for, timeline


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
    parsed = [(NAME_UNIT.match(h).groups() if NAME_UNIT.match(h) else (h, "")) for h in header]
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
        t_unit = unit_key("t", parsed[tcol][1]) if parsed[tcol][1] else "s"
    except IMULabError:
        t_unit = "s"
    low_file = filename.lower()
    linear = "linear" in names[axes[0]] or "linear" in low_file or "without" in low_file
    for kind in ("acc", "gyr", "mag"):
        try:
            key = unit_key(kind, unit) if unit else None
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


def _export_files(path: Path) -> tuple[dict[str, bytes], dict[str, str]]:
    """The CSV files of an export (zip or folder): ({file name: bytes}, {meta file name: text}).

    A damaged zip, a file too large for an IMU's export and two files of one name are refused
    (:func:`~imu_lab.recordings.tables.export_csvs`).
    """
    data, meta = {}, {}
    for name, raw in export_csvs(path, "phyphox"):
        p = Path(name)
        if p.parent.name.lower() == "meta":
            meta[p.name] = decode(raw)
        else:
            data[p.name] = raw  # read as a stream (tables.text_stream): no copy of a large file's text
    return data, meta


def _read_phyphox(path: Path) -> tuple[dict[str, SensorSeries], dict[str, str]]:
    if not path.exists():
        raise IMULabError(f"no phyphox export at {path}; check the path (relative paths start at {Path.cwd()})")
    data, meta = _export_files(path)
    if not data:
        raise IMULabError(f"{path.name} holds no CSV files; export the experiment from phyphox as CSV (not Excel)")
    found: dict[str, SensorSeries] = {}
    for fname, raw in data.items():
        header, table = read_table(text_stream(raw), fname)
        kind = _kind_of(fname, header)
        if kind is None:
            continue
        kind, tcol, axes, unit, t_unit = kind
        if kind in found:
            raise IMULabError(
                f"{path.name} has two {CHANNEL_NAMES.get(kind, kind)} files ({found[kind].source}, {fname})")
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
    return _read_phyphox(as_path(path, "read_phyphox"))[0]


#: The file in ``meta/`` where :func:`write_phyphox_export` keeps the source's name and provenance
#: (its credit and licence, for a published dataset); phyphox itself writes no such file.
SOURCE_FILE = "imu-lab-source.csv"


def _device(meta: dict[str, str]) -> dict[str, str]:
    """``meta/device.csv`` as {property: value} (empty if absent or unreadable)."""
    out = {}
    for line in meta.get("device.csv", "").splitlines()[1:]:
        for sep in SEPARATORS:
            try:
                row = split_fields(line, sep)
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
    axes=None,
) -> Recording:
    """Load a phyphox export (zip or folder) with accelerometer, gyroscope and magnetometer.

    Headers are recognised in both of phyphox's forms, the older ``"Acceleration x (m/s^2)"``,
    ``"Gyroscope x (rad/s)"``, ``"Magnetic field x (µT)"`` and the newer per-sensor ``"X (m/s^2)"``,
    ``"X (rad/s)"``, ``"X (µT)"``. An export without a gyroscope loads with ``gyr=None``
    (lessons 01, 05 and 06 need none). ``axes`` maps the phone's axes to the course's as in
    :func:`imu_lab.load_csv` (``"x,y,-z"``, a 3x3 matrix, or one per sensor); a warning names
    the fix when gravity at the opening rest reads -g on z.

    The sensors are resampled onto one timeline over the span where they overlap
    (``t_span``, in experiment time, narrows it), at ``fs`` Hz (default: the slower of the
    accelerometer's and gyroscope's rates); accelerometer and gyroscope linearly, the
    magnetometer held. Time starts at 0 at the start of that span. ``simulated`` defaults to
    what ``meta/device.csv`` says (True only for exports written by
    :func:`write_phyphox_export` from a simulated recording). See the module docstring for
    the format, the axes and the unit checks.
    """
    path = as_path(path, "load_phyphox")
    series, device = _read_phyphox(path)
    if "acc" not in series:
        if "lin" in series:
            raise IMULabError(
                f"{path.name} holds acceleration *without* g (linear acceleration, {series['lin'].source}); the "
                "lessons need the accelerometer with gravity. Record with the Accelerometer sensor ('Acceleration "
                "with g'), together with the gyroscope and the magnetometer"
            )
        raise IMULabError(_missing(path, series, "accelerometer"))
    used = {k: series[k] for k in ("acc", "gyr", "mag") if k in series}
    for s in used.values():
        s.t, _ = convert_units(s.t, "t", s.t_unit, check=check_units)
    t, acc, gyr, mag, fs, (t0, t1) = align(used, fs, t_span=t_span, max_gap=max_gap, axes=axes,
                                           check_units=check_units, where=path.name)
    maps = axis_maps(axes)
    rates = {k: s.rate for k, s in used.items()}
    if simulated is None:
        simulated = device.get("deviceBrand") == "imu-lab" and "simulated" in device.get("deviceModel", "").lower()
    phone = " ".join(v for v in (device.get("deviceBrand"), device.get("deviceModel")) if v) or "unknown phone"
    version = device.get("version")
    rate_text = ", ".join(f"{CHANNEL_NAMES[k]} {r:.1f} Hz ({used[k].source})" for k, r in rates.items())
    if check_units:
        warn_gravity(t, acc, path.name, axes is not None)
    axes_text = ""
    if axes is not None:
        axes_text = " Axes mapped: " + ", ".join(f"{CHANNEL_NAMES[k]} {axis_text(maps[k])}" for k in used) + "."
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
            "Body frame: the phone's (x right edge, y top edge, z out of the screen)." + axes_text
            + ("" if gyr is not None else " No gyroscope in the export.")
        ),
        simulated=bool(simulated),
        mag_rate=rates.get("mag"),
        segments=segments_for(t, gyr, segments, acc=acc),
        check_units=check_units,
    )


def align(used: dict, fs: float | None = None, *, t_span=None, max_gap: float | None = 0.5, axes=None,
          check_units: bool = True, where: str = "", more: str = ""):
    """The sensors of ``used`` (``{"acc": SensorSeries, ...}``, time in s) on one timeline.

    Over the span where all of them have samples (``t_span`` narrows it), at ``fs`` Hz (default:
    the slower of the accelerometer's and gyroscope's rates): accelerometer and gyroscope
    resampled linearly, the magnetometer held; units converted to the course's, ``axes`` applied.
    Returns ``(t, acc, gyr, mag, fs, (t0, t1))`` with ``t = 0`` at ``t0``; ``gyr``/``mag`` None
    when missing. ``where`` names the source in errors, ``more`` ends them with a hint.
    """
    lead = f"{where}: " if where else ""
    conv = {k: convert_units(s.values, k, s.unit, check=check_units)[0] for k, s in used.items()}
    t0, t1 = clip_span(*common_span(used), t_span, "seconds of experiment time")
    if not t1 > t0:
        spans = ", ".join(f"{CHANNEL_NAMES[k]} {s.t[0]:.2f}-{s.t[-1]:.2f} s" for k, s in used.items())
        raise IMULabError(f"{lead}the sensors' time spans do not overlap (in the span asked for): {spans}{more}")
    for k, s in used.items():
        check_gap(CHANNEL_NAMES[k], s.t, t0, t1, max_gap)
    rates = {k: s.rate for k, s in used.items()}
    fs = rate_from(fs) if fs is not None else min(rates["acc"], rates.get("gyr", rates["acc"]))
    t_new = timeline(t0, t1, fs)
    if t_new.size < 2:
        raise IMULabError(f"{lead}the sensors overlap for only {t1 - t0:.3g} s, less than two samples at {fs:g} Hz"
                          f"{more}")
    maps = axis_maps(axes)
    out = {k: apply_axes(resample(used[k].t, conv[k], t_new, "hold" if k == "mag" else "linear"), maps[k])
           if k in used else None for k in ("acc", "gyr", "mag")}
    return t_new - t0, out["acc"], out["gyr"], out["mag"], fs, (t0, t1)


def _missing(path: Path, series: dict, what: str) -> str:
    have = ", ".join(f"{CHANNEL_NAMES.get(k, 'linear acceleration')} ({s.source})" for k, s in series.items()) or "none"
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
    header_form: str = "named",
) -> Path:
    """Write a recording in phyphox's CSV export format (a folder, or a zip if ``path`` ends in .zip).

    ``header_form``: ``"named"`` writes the older headers (``"Acceleration x (m/s^2)"``),
    ``"axis"`` the newer per-sensor ones (``"X (m/s^2)"``, ``"X (rad/s)"``, ``"X (µT)"``).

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
    if header_form not in ("named", "axis"):
        raise IMULabError(f"header_form must be 'named' or 'axis'; got {header_form!r}")
    rates = {"acc": rec.fs, "gyr": rec.fs, "mag": rec.mag_rate or rec.fs, **(rates or {})}
    offsets = {"acc": 0.0, "gyr": 0.0, "mag": 0.0, **(offsets or {})}
    files = {}
    for kind, (set_name, column) in _PHYPHOX_SETS.items():
        x = getattr(rec, kind)
        if x is None:
            continue
        ts = timeline(rec.t[0] + offsets[kind], rec.t[-1], rates[kind])
        vals = resample(rec.t, x, ts, "hold" if kind == "mag" else "linear")
        if header_form == "axis":
            column = "{} (" + column.split("(", 1)[1]
        head = sep.join(f'"{h}"' for h in ["Time (s)", *(column.format(a.upper() if header_form == "axis" else a)
                                                          for a in "xyz")])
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
    return write_export(path, files)


