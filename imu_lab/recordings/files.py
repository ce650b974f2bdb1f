"""Generic CSV and MATLAB files, into a :class:`~imu_lab.recordings.recording.Recording`.

Units are declared per channel or found (:mod:`imu_lab.units`).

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

Segments: give ``segments={"rest": (0, 10), ...}`` (s, in the recording's time); unless
they name a ``"rest"``, the loaders look for an opening stationary part (smoothed |w| below
0.1 rad/s for at least 1 s, starting in the first 10 s) and call it ``"rest"``. A segment
may overrun the recording's ends by up to ``SEGMENT_SLACK_S`` (it is cut there); more is
an error, since it usually means a time typed wrong.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import scipy.io

from ..units import CHANNEL_NAMES, COURSE_UNIT, IMU_MIN_RATE, UNIT_FACTORS, convert_units, shown
from ..validate import IMULabError, UnitWarning, caller_level, positive
from .frames import (
    apply_axes,
    axis_maps,
    axis_text,
    frame_key,
    gyro_unit_from_gravity,
    map_reference,
    to_nwu,
    warn_gravity,
)
from .recording import Recording
from .tables import as_path, read_table
from .timing import held_rate, median_rate, rate_from, resample, segments_for, timeline

_WIDTHS = {"acc": 3, "gyr": 3, "mag": 3, "ref_quat": 4}


def _units_for(units) -> dict[str, str]:
    base = dict(COURSE_UNIT)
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


_CHANNEL_NAMES = {**CHANNEL_NAMES, "ref_quat": "reference quaternion"}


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
    name = CHANNEL_NAMES[kind]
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
              max_gap=0.5, axes=None, ref_frame=None, codes=None, segment_names=None) -> Recording:
    """Units, time line and checks shared by :func:`load_csv` and :func:`load_mat`.

    Blank (NaN) cells: rows without a time are dropped; a blank accelerometer or gyroscope
    reading is interpolated linearly in time from that sensor's own readings, a blank
    magnetometer reading holds the one before it (a slower sensor logged in the same file
    leaves such blanks); rows outside a sensor's first and last reading are dropped; the
    provenance counts all of it. Infinite values are refused.
    """
    units = _units_for(units)
    max_gap = None if max_gap is None else positive(max_gap, "max_gap", "s, or None for no limit")
    if "acc" not in chans:
        raise IMULabError("the mapping must name the accelerometer ('acc') columns; the gyroscope ('gyr'), "
                          "magnetometer ('mag') and reference ('ref_quat') are optional")
    maps = axis_maps(axes)
    if "ref_quat" in chans:
        if ref_frame is None:
            raise IMULabError(
                f"{path.name}: a reference quaternion (ref_quat) must say which world frame it rotates body vectors "
                "into: pass ref_frame='NWU' (the course's: x north, y west, z up), 'ENU' (x east, y north, z up: "
                "BROAD, Android, VQF) or 'NED' (x north, y east, z down); a wrong frame would be a 90 or 180 deg "
                "error in every heading, and nothing in the numbers shows it"
            )
        ref_frame = frame_key(ref_frame)
    if len(chans["acc"]) < 2:
        raise IMULabError(f"{path.name} has {len(chans['acc'])} row of data; a recording needs two or more")
    _refuse_infinite(path, t, chans)
    for k, v in chans.items():
        if k != "ref_quat" and not np.any(np.all(np.isfinite(v), axis=1)):
            raise IMULabError(f"{path.name}: the {CHANNEL_NAMES[k]} columns hold no numbers on any row; check the "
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
            codes = None if codes is None else codes[has_t]
    used = {}
    for k in ("acc", "gyr", "mag"):
        if k in chans:
            chans[k], used[k] = convert_units(chans[k], k, units[k], check=check_units)
            if not np.array_equal(maps[k], np.eye(3)):
                chans[k] = apply_axes(chans[k], maps[k])
    if t is not None:
        t_file = t
        back = np.flatnonzero(np.diff(t) <= 0)  # the order first: a unit cannot mend it
        if back.size:
            i = int(back[0])
            raise IMULabError(
                f"{path.name}: the time column must increase from row to row, but row {rows[i + 1] + 1} of the "
                f"data (t = {t_file[i + 1]:g}) follows row {rows[i] + 1} (t = {t_file[i]:g}); time steps back or "
                f"repeats at {back.size} place(s). Sort the rows by time and remove repeated ones (or, for evenly "
                "spaced rows, leave 't' out of the mapping and give fs)"
            )
        t, used["t"] = convert_units(t, "t", units["t"], check=check_units)
        if units["t"] == "auto" and used["t"] == "ms" and _slow_ms_seconds(t_file):
            notes.append("time stamps taken as milliseconds (as seconds the rate would be "
                         f"{1 / float(np.median(np.diff(t_file))):.3g} Hz, slower than an IMU)")
        t = t - t[0]
    else:
        if fs is None:
            raise IMULabError("give the time column ('t' in the mapping) or the sample rate fs (Hz)")
        t = np.arange(len(chans["acc"])) / rate_from(fs)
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
                notes.append(f"{filled} blank {CHANNEL_NAMES[k]} readings {how}")
    if keep.sum() < 2:
        raise IMULabError(f"{path.name}: the sensors' readings overlap on fewer than two rows")
    if not keep.all():
        notes.append(f"{int((~keep).sum())} rows before the first or after the last reading of a sensor dropped")
        t, chans = t[keep], {k: v[keep] for k, v in chans.items()}
        codes = None if codes is None else codes[keep]
        t = t - t[0]
    if fs is not None and "t" in used:
        t_new = timeline(0.0, float(t[-1]), rate_from(fs))
        held = "mag" in chans and _is_held(chans["mag"])
        for k in chans:
            chans[k] = resample(t, chans[k], t_new, "hold" if (k == "mag" and held) else "linear")
        if codes is not None:
            codes = resample(t, codes, t_new, "hold")
        if "ref_quat" in chans:
            with np.errstate(all="ignore"):
                chans["ref_quat"] /= np.linalg.norm(chans["ref_quat"], axis=1, keepdims=True)
        notes.append(f"resampled to {float(fs):g} Hz")
        t = t_new
    mag = chans.get("mag")
    mag_rate = None
    if mag is not None and _is_held(mag):
        mag_rate = reading_rate or held_rate(mag, t)
    if "gyr" in chans and check_units:
        chans["gyr"], used["gyr"] = check_gyro_unit(t, chans["acc"], chans["gyr"], used["gyr"],
                                                    units["gyr"] == "auto", path.name, notes)
    ref = chans.get("ref_quat")
    if ref is not None:
        body_map = maps["gyr"] if isinstance(axes, dict) else maps["acc"]
        if not np.allclose(body_map, np.eye(3)):
            ref = map_reference(ref, body_map)
            notes.append(f"reference body axes mapped as {axis_text(body_map)}")
        if ref_frame != "NWU":
            notes.append(f"reference converted from {ref_frame} to NWU")
        ref = to_nwu(ref, ref_frame)
    if axes is not None:
        given = {k: axis_text(m) for k, m in maps.items() if k in chans and not np.allclose(m, np.eye(3))}
        if given:
            notes.append("axes mapped: " + ", ".join(f"{CHANNEL_NAMES[k]} {v}" for k, v in given.items()))
    if check_units:
        warn_gravity(t, chans["acc"], path.name, axes is not None)
    extras = {}
    by_code = {}
    if codes is not None:
        by_code, extras = segments_from_codes(t, codes, segment_names, path.name)
    hand = dict(segments or {})
    order = ("t", "acc", "gyr", "mag")
    unit_text = ", ".join(f"{CHANNEL_NAMES[k]} in {shown(used[k], k)}" for k in order if k in used)
    if "gyr" not in chans:
        notes.append("no gyroscope")
    return Recording(
        t=t,
        acc=chans["acc"],
        gyr=chans.get("gyr"),
        mag=mag,
        ref_quat=ref,
        name=name or path.stem,
        provenance=f"loaded from {path.name}: {unit_text}" + "".join(f"; {s}" for s in notes),
        simulated=simulated,
        mag_rate=mag_rate,
        segments=segments_for(t, chans.get("gyr"), {**by_code, **hand}, acc=chans["acc"]),
        extras=extras,
        check_units=check_units,
    )


def _slow_ms_seconds(t_file) -> bool:
    d = np.diff(np.asarray(t_file, dtype=float))
    d = d[d > 0]
    return bool(d.size) and 1.0 / float(np.median(d)) < IMU_MIN_RATE


def check_gyro_unit(t, acc, gyr, used: str, auto: bool, source: str, notes: list) -> tuple[np.ndarray, str]:
    """The gyroscope's unit checked against the accelerometer (:func:`frames.gyro_unit_from_gravity`).

    Under ``"auto"`` a gyroscope that the accelerometer shows to be in the other unit is
    converted (and the provenance says so); a declared unit that the accelerometer
    contradicts gets a :class:`UnitWarning` naming the fix.
    """
    raw = gyr if used == "rad/s" else gyr / UNIT_FACTORS["gyr"][used]  # the file's own numbers
    res = gyro_unit_from_gravity(t, acc, raw)
    if res is None or res["unit"] == used:
        if res is not None:
            notes.append(f"gyroscope unit {used} confirmed by the accelerometer (tilt change {res['tilt_deg']:.0f} deg "
                         f"between {res['between_s'][0]:.1f} s and {res['between_s'][1]:.1f} s)")
        return gyr, used
    right = res["unit"]
    why = (f"between the still stretches at {res['between_s'][0]:.1f} s and {res['between_s'][1]:.1f} s gravity "
           f"turns by {res['tilt_deg']:.0f} deg in the body frame; the gyroscope integrated as {used} predicts "
           f"{res['predicted_deg'][used]:.0f} deg, as {right} {res['predicted_deg'][right]:.0f} deg")
    if auto:
        notes.append(f"gyroscope unit {right}, decided from the accelerometer ({why})")
        return raw * UNIT_FACTORS["gyr"][right], right
    warnings.warn(
        f"{source}: the gyroscope does not look like {used}: {why}. Declare units={{'gyr': {right!r}}} (or "
        "units='auto'); if the rates really are in " + used + ", ignore imu_lab.UnitWarning",
        UnitWarning, stacklevel=caller_level(),
    )
    return gyr, used


def segments_from_codes(t, codes, names: dict | None, source: str):
    """Segments from a per-row code column: 0/1 as BROAD's movement, other codes by ``names`` ({code: name}).

    0/1 without ``names``: ``"rest"`` before the first 1, ``"movement"`` from the first to
    the last 1, ``"rest_end"`` after it (extras ``"movement"``, booleans). Other codes: each
    run of rows with one code is a segment named ``names[code]`` (or ``"segment_<code>"``),
    with ``_2``, ``_3`` ... for later runs of the same code (extras ``"segment"``, the codes).
    """
    codes = np.asarray(codes, dtype=float).ravel()
    ok = np.isfinite(codes)
    values = sorted(set(codes[ok].tolist()))
    if not values:
        raise IMULabError(f"{source}: the segment column holds no numbers")
    if names is None and set(values) <= {0.0, 1.0}:
        from .datasets import _segments_from_movement

        moving = codes == 1.0
        return _segments_from_movement(t, moving), {"movement": moving}
    names = {float(k): str(v) for k, v in (names or {}).items()}
    d = np.r_[True, codes[1:] != codes[:-1]]
    starts = np.flatnonzero(d)
    stops = np.r_[starts[1:], codes.size]
    segs, seen = {}, {}
    for a, b in zip(starts, stops, strict=True):
        c = codes[a]
        if not np.isfinite(c) or b - a < 2:
            continue
        base = names.get(float(c), f"segment_{c:g}")
        seen[base] = seen.get(base, 0) + 1
        segs[base if seen[base] == 1 else f"{base}_{seen[base]}"] = (float(t[a]), float(t[b - 1]))
    return segs, {"segment": codes}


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
    axes=None,
    ref_frame: str | None = None,
    segment_names: dict | None = None,
) -> Recording:
    """Load a delimited text file with a column mapping and declared units.

    ``columns`` maps ``"t"`` to one column and ``"acc"``, ``"gyr"`` (and optionally ``"mag"``,
    ``"ref_quat"``) to lists of 3 (4) columns, by header name or 0-based index, e.g.
    ``{"t": "time", "acc": ["ax", "ay", "az"], "gyr": [4, 5, 6]}``. ``units`` declares the
    file's units per channel (default the course's: s, m/s^2, rad/s, uT), e.g.
    ``{"t": "ms", "acc": "g", "gyr": "deg/s", "mag": "gauss"}``, or ``"auto"``. Without a time
    column give ``fs`` (Hz); with both, the data is resampled to ``fs``. Only the
    accelerometer is required: a file without a gyroscope loads with ``gyr=None``.

    Axes: the course's body reads +g on the up axis at rest. ``axes`` maps the file's axes
    to the course's: ``"x,y,-z"``, ``"y,x,-z"``, a 3x3 matrix (``v_course = M v_file``) or one
    per sensor, ``{"acc": "-x,-y,-z"}`` (see :mod:`imu_lab.recordings.frames`). A warning
    (:class:`UnitWarning`) names the fix when gravity at the opening rest reads -g on z.

    Reference: ``"ref_quat"`` columns (w, x, y, z, body -> world) need ``ref_frame``, the
    world frame they rotate into: ``"NWU"`` (the course's), ``"ENU"`` or ``"NED"``; they are
    converted to NWU. A reference without a declared frame is refused.

    Segments from a column: ``columns={"segment": "movement"}`` takes a per-row code; 0/1
    becomes ``"rest"``, ``"movement"`` and ``"rest_end"`` as in BROAD, other codes are
    named by ``segment_names={0: "rest", 1: "tilts", 2: "figure8"}`` (see
    :func:`segments_from_codes`).

    Units: a declared (default) unit the numbers do not fit stops the load; a time column
    that steps like milliseconds (a 1 kHz log stepping by 1) is refused as seconds and
    converted under ``"auto"``. The gyroscope's unit is also checked against the
    accelerometer (the tilt change between two still stretches): rad/s that behave like
    deg/s get a warning, and ``"auto"`` converts them.

    Blank fields (a sensor logged at a lower rate leaves them): an accelerometer or
    gyroscope reading is interpolated linearly in time, a magnetometer reading held; a
    sensor with no reading for more than ``max_gap`` s (None: no limit) stops the load.
    Infinite values are refused. A large file is read in chunks (:func:`read_table`): the
    peak memory is about three times that of its numbers (8 bytes each), under twice the
    file's size, and never the whole text at once.
    """
    path = as_path(path, "load_csv")
    if not isinstance(columns, dict):
        raise IMULabError("columns must be a dict such as {'t': 'time', 'acc': ['ax', 'ay', 'az'], 'gyr': [...]}")
    unknown = set(columns) - {"t", "segment", *_WIDTHS}
    if unknown:
        raise IMULabError(f"unknown channels {sorted(unknown)} in columns; use t, acc, gyr, mag, ref_quat, segment")
    for k, w in _WIDTHS.items():
        if k in columns and not _names_list(columns[k], w, (str, int, np.integer)):
            axes = "w, x, y, z" if w == 4 else "x, y, z"
            raise IMULabError(f"columns[{k!r}] must list {w} columns ({axes}) by header name or 0-based index, "
                              f"e.g. ['ax', 'ay', 'az'] or [1, 2, 3]; got {columns[k]!r}")
    for k in ("t", "segment"):
        if k in columns and not _one_name(columns[k], (str, int, np.integer)):
            raise IMULabError(f"columns[{k!r}] must name one column, by header name or 0-based index; "
                              f"got {columns[k]!r}")
    if path.is_dir():
        raise IMULabError(f"{path} is a folder; give the CSV file")
    try:
        header, table = read_table(path, path.name)
    except OSError as e:
        raise IMULabError(f"cannot read {path}: {e.strerror or e}") from e
    width = table.shape[1]
    where = {}
    for k in (*_WIDTHS, "t", "segment"):
        if k in columns:
            specs = [columns[k]] if k in ("t", "segment") else columns[k]
            where[k] = [_column(header, s, width, path.name) for s in specs]
    _refuse_shared(where, lambda j: repr(header[j]) if header else f"column {j}", path.name, "columns", "column")
    chans = {k: table[:, where[k]] for k in _WIDTHS if k in where}
    t = table[:, where["t"][0]].copy() if "t" in where else None
    codes = table[:, where["segment"][0]].copy() if "segment" in where else None
    del table  # the mapped columns are copies: let a large table go
    return _assemble(path, t, chans, units, fs=fs, name=name, segments=segments, check_units=check_units,
                     simulated=simulated, notes=[], max_gap=max_gap, axes=axes, ref_frame=ref_frame, codes=codes,
                     segment_names=segment_names)


def _one_name(spec, kinds) -> bool:
    return isinstance(spec, kinds) and not isinstance(spec, bool)


def _names_list(spec, width: int, kinds) -> bool:
    """True for a list (or tuple) of ``width`` names or indices."""
    return isinstance(spec, (list, tuple)) and len(spec) == width and all(_one_name(s, kinds) for s in spec)


def _refuse_shared(where: dict, label, source: str, mapping: str, what: str) -> None:
    """Refuse a column (variable) mapped twice: to two channels, or twice within one."""
    seen: dict = {}
    for k, items in where.items():
        for j in items:
            seen.setdefault(j, []).append(k)
    shared = {j: ks for j, ks in seen.items() if len(ks) > 1}
    if shared:
        text = "; ".join(f"{label(j)} to {' and '.join(_CHANNEL_NAMES.get(k, k) for k in ks)}"
                         for j, ks in shared.items())
        raise IMULabError(
            f"{source}: the {mapping} map one {what} to two places ({text}); each {what} of the file is one axis of "
            f"one sensor: check the mapping (copied lines of it?)"
        )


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
    axes=None,
    ref_frame: str | None = None,
    segment_names: dict | None = None,
) -> Recording:
    """Load a MATLAB .mat file (v5, as ``scipy.io.loadmat`` reads) with a variable mapping.

    ``variables`` maps ``"acc"``, ``"gyr"`` (and optionally ``"mag"``, ``"ref_quat"``, ``"t"``) to
    a variable of shape (N, 3) (or (3, N)) or to a list of 3 variables of N values each, e.g.
    ``{"acc": "imu_acc", "gyr": "imu_gyr", "mag": "imu_mag"}``. ``fs`` may be a number (Hz) or
    the name of a variable holding it. ``units``, ``max_gap`` and blank (NaN) readings as in
    :func:`load_csv`; so are ``axes``, ``ref_frame`` (required with a ``"ref_quat"``: ``"NWU"``,
    ``"ENU"`` or ``"NED"``, converted to NWU), ``"segment"`` (a per-sample code variable) and
    ``segment_names``. A BROAD trial on disk loads with :func:`imu_lab.load_broad` (its path).
    """
    path = as_path(path, "load_mat")
    if not path.exists():
        raise IMULabError(f"no file at {path}; check the path (relative paths start at {Path.cwd()})")
    try:
        d = scipy.io.loadmat(path)
    except NotImplementedError as e:
        raise IMULabError(f"{path.name} is a MATLAB v7.3 (HDF5) file; save it with save(..., '-v7') in MATLAB") from e
    except (OSError, ValueError, TypeError, scipy.io.matlab.MatReadError) as e:
        raise IMULabError(f"{path.name} is not a readable MATLAB .mat file ({e})") from e
    if not isinstance(variables, dict) or "acc" not in variables:
        raise IMULabError("variables must be a dict naming at least 'acc' (and 'gyr', 'mag' where the file has "
                          "them), e.g. {'acc': 'imu_acc', 'gyr': 'imu_gyr'}")
    unknown = set(variables) - {"t", "segment", *_WIDTHS}
    if unknown:
        raise IMULabError(f"unknown channels {sorted(unknown)} in variables; use t, acc, gyr, mag, ref_quat, segment")
    for k, v in variables.items():
        w = _WIDTHS.get(k, 1)
        if not (_one_name(v, str) or (k in _WIDTHS and _names_list(v, w, str))):
            form = (f"one variable of shape (N, {w}) or a list of {w} variables of N values, e.g. 'imu_acc' or "
                    "['ax', 'ay', 'az']") if k in _WIDTHS else "one variable name, e.g. 'time'"
            raise IMULabError(f"variables[{k!r}] must be {form}; got {v!r}")
    where = {k: [v] if isinstance(v, str) else list(v) for k, v in variables.items()}
    _refuse_shared(where, repr, path.name, "variables", "variable")
    chans = {"acc": _mat_var(d, variables["acc"], None, 3, path.name)}
    n = chans["acc"].shape[0]
    for k, w in _WIDTHS.items():
        if k in variables and k != "acc":
            chans[k] = _mat_var(d, variables[k], n, w, path.name)
    t = None
    if "t" in variables:
        t = _mat_var(d, [variables["t"]], n, 1, path.name)[:, 0]
    codes = _mat_var(d, [variables["segment"]], n, 1, path.name)[:, 0] if "segment" in variables else None
    if isinstance(fs, str):
        fs_val = _mat_var(d, [fs], None, 1, path.name).ravel()
        if fs_val.size != 1:
            raise IMULabError(f"{path.name}: {fs!r} should hold one number (the rate in Hz)")
        fs = float(fs_val[0])
    return _assemble(path, t, chans, units, fs=fs, name=name, segments=segments, check_units=check_units,
                     simulated=simulated, notes=[], max_gap=max_gap, axes=axes, ref_frame=ref_frame, codes=codes,
                     segment_names=segment_names)



