"""Sensor Logger exports (the phone app by Kelvin Choi): reading them, and writing the format for tests.

Sensor Logger (iOS and Android) exports a recording as a zip of CSV files, one per sensor
(documented in github.com/tszheichoi/awesome-sensor-logger: README "Understanding
Timestamps", UNITS.md, COORDINATES.md, CROSSPLATFORM.md)::

    Accelerometer.csv      time,seconds_elapsed,z,y,x      m/s^2, WITHOUT gravity (user acceleration)
    Gravity.csv            time,seconds_elapsed,z,y,x      m/s^2, the gravity vector
    TotalAcceleration.csv  time,seconds_elapsed,z,y,x      m/s^2, with gravity (Android only)
    Gyroscope.csv          time,seconds_elapsed,z,y,x      rad/s
    Magnetometer.csv       time,seconds_elapsed,z,y,x      uT
    Orientation.csv        time,seconds_elapsed,qz,qy,qx,qw,roll,pitch,yaw
    Metadata.csv           version, device name, recording time, platform, ...

``time`` is nanoseconds since the UNIX epoch, ``seconds_elapsed`` seconds since the start
button (it may be negative for readings buffered before it). The columns come in the order
z, y, x and are read by name, never by position. Axes: x and y along the screen's
horizontal and vertical, z out of the screen, right-handed (the phyphox phone frame).

The accelerometer the lessons need is the one *with* gravity, +g on the up axis at rest:
``TotalAcceleration.csv`` where it exists (Android), else ``Accelerometer.csv + Gravity.csv``.
On iOS, unless "Standardise Units & Frames" is switched on (it is off by default), the
accelerometer and gravity have the opposite sign for all three axes (gravity points -z for a
phone face up), so the sum is negated; ``standardised=True`` says the switch was on. The
platform comes from ``Metadata.csv`` (``platform=`` overrides it). The gravity check
(:mod:`imu_lab.recordings.frames`) warns when the result still reads -g on z at rest.

The phone's own orientation (``Orientation.csv``) is the phone's *estimate*, made by the
operating system's sensor fusion from these same sensors: it is never ground truth, so it
goes into ``extras["phone_quat"]`` ([w, x, y, z], held between its samples) and never into
``ref_quat``. Its frame per the app's documentation: ``x-north-z-vertical`` (yaw 0 when x
points north; true north on iOS, magnetic north on Android), which with z up is NWU; the
app's maintainer names CMAttitudeReferenceFrameXTrueNorthZVertical for the iPhone
(awesome-sensor-logger issue 67). The documentation does not say in which direction the
quaternion rotates, nor the Android frame of the quaternion itself (Android's rotation
vector is East-North-Up), so the quaternion is kept as the app wrote it, and
:func:`imu_lab.recordings.frames.quaternion_frame` (or ``frame_check``) tells its frame and
direction from the data; ``phone_frame="NWU"|"ENU"|"NED"`` converts it to NWU when known.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from ..units import CHANNEL_NAMES
from ..validate import IMULabError
from .frames import apply_axes, axis_maps, axis_text, frame_key, from_nwu, to_nwu, warn_gravity
from .recording import Recording
from .tables import as_path, decode, export_csvs, read_table, write_export
from .timing import check_gap, clip_span, median_rate, rate_from, resample, segments_for, timeline

#: The files, in the order the loader prefers them for each channel.
FILES = {
    "total": "TotalAcceleration.csv",
    "user": "Accelerometer.csv",
    "gravity": "Gravity.csv",
    "gyr": "Gyroscope.csv",
    "mag": "Magnetometer.csv",
    "orientation": "Orientation.csv",
}
METADATA = "Metadata.csv"


def _files(path: Path) -> dict[str, str]:
    """{file name: text} of the CSV files of an export (zip or folder), at any depth.

    A damaged zip, a file too large for an IMU's export and two files of one name are refused
    (:func:`~imu_lab.recordings.tables.export_csvs`).
    """
    return {Path(name).name: decode(raw) for name, raw in export_csvs(path, "Sensor Logger")}


def _series(text: str, fname: str, names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(t in s: seconds_elapsed, else the epoch's nanoseconds from the file's first; values in ``names`` order)."""
    header, table = read_table(text, fname)
    if header is None:
        raise IMULabError(f"{fname}: no header line; Sensor Logger writes time,seconds_elapsed,z,y,x")
    low = [h.strip().lower() for h in header]
    missing = [n for n in names if n not in low]
    if missing:
        raise IMULabError(f"{fname}: no column {', '.join(map(repr, missing))}; its columns are "
                          f"{', '.join(map(repr, header))}")
    # seconds_elapsed (s since the start button, shared by every file) keeps its precision; time (ns since the
    # epoch, about 1.7e18) has only 256 ns steps as a float, which a median rate would turn into a drift
    if "seconds_elapsed" in low:
        t = table[:, low.index("seconds_elapsed")]
    elif "time" in low:
        ns = table[:, low.index("time")]
        t = (ns - np.nanmin(ns)) * 1e-9
    else:
        raise IMULabError(f"{fname}: no time column ('time' in ns since the epoch, or 'seconds_elapsed')")
    vals = table[:, [low.index(n) for n in names]]
    ok = np.isfinite(t) & np.all(np.isfinite(vals), axis=1)
    t, vals = t[ok], vals[ok]
    order = np.argsort(t, kind="stable")
    t, vals = t[order], vals[order]
    keep = np.r_[True, np.diff(t) > 0]  # duplicated entries (the app's docs mention them): first kept
    if keep.sum() < 2:
        raise IMULabError(f"{fname}: fewer than two readings")
    return t[keep], vals[keep]


def _metadata(files: dict[str, str]) -> dict[str, str]:
    text = files.get(METADATA)
    if not text:
        return {}
    rows = list(csv.reader(io.StringIO(text)))
    if len(rows) >= 2:
        return {k.strip().lower(): v.strip() for k, v in zip(rows[0], rows[1], strict=False)}
    return {}


def load_sensorlogger(
    path,
    fs: float | None = None,
    *,
    platform: str | None = None,
    standardised: bool | None = None,
    phone_frame: str | None = None,
    segments: dict | None = None,
    t_span: tuple[float, float] | None = None,
    max_gap: float | None = 0.5,
    name: str | None = None,
    check_units: bool = True,
    axes=None,
) -> Recording:
    """Load a Sensor Logger export (zip or folder) as a :class:`Recording`.

    The accelerometer with gravity (see the module docstring), the gyroscope and the
    magnetometer (both optional) are resampled onto one timeline over the span where they
    overlap (``t_span``, s from the earliest reading, narrows it) at ``fs`` Hz (default the
    slower of the accelerometer's and gyroscope's rates): linearly, the magnetometer held.
    ``platform`` ("ios" or "android") overrides ``Metadata.csv``; ``standardised`` says
    whether "Standardise Units & Frames" was on (default: off, the app's default).
    ``Orientation.csv`` goes into ``extras["phone_quat"]`` (the phone's estimate, as the app
    wrote it, or converted from ``phone_frame`` to NWU), never into ``ref_quat``. ``axes``
    as in :func:`imu_lab.load_csv`.
    """
    path = as_path(path, "load_sensorlogger")
    if not path.exists():
        raise IMULabError(f"no Sensor Logger export at {path}; check the path (relative paths start at {Path.cwd()})")
    files = _files(path)
    meta = _metadata(files)
    plat = (platform or meta.get("platform") or "").strip().lower()
    if plat not in ("ios", "android", ""):
        raise IMULabError(f"platform must be 'ios' or 'android'; got {platform or meta.get('platform')!r}")
    notes = []
    xyz = ("x", "y", "z")
    series = {}
    if FILES["total"] in files:
        series["acc"] = _series(files[FILES["total"]], FILES["total"], xyz)
        notes.append(f"accelerometer from {FILES['total']}")
    elif FILES["user"] in files and FILES["gravity"] in files:
        tu, u = _series(files[FILES["user"]], FILES["user"], xyz)
        tg, g = _series(files[FILES["gravity"]], FILES["gravity"], xyz)
        lo, hi = max(tu[0], tg[0]), min(tu[-1], tg[-1])
        inside = (tu >= lo) & (tu <= hi)
        if inside.sum() < 2:
            raise IMULabError(f"{path.name}: {FILES['user']} and {FILES['gravity']} do not overlap in time")
        total = u[inside] + resample(tg, g, tu[inside], "linear")
        flip = plat == "ios" and not standardised
        series["acc"] = (tu[inside], -total if flip else total)
        notes.append(f"accelerometer = {FILES['user']} + {FILES['gravity']}"
                     + (" with the sign flipped (iOS without 'Standardise Units & Frames')" if flip else ""))
    else:
        have = ", ".join(sorted(files)) or "none"
        what = ("only acceleration without gravity (Accelerometer.csv, no Gravity.csv)" if FILES["user"] in files
                else "no accelerometer")
        raise IMULabError(
            f"{path.name} has {what} (files: {have}); the lessons need the accelerometer with gravity. In Sensor "
            "Logger tick Accelerometer and Gravity (and Gyroscope, Magnetometer), then export as a zip of CSV files"
        )
    for k in ("gyr", "mag"):
        if FILES[k] in files:
            series[k] = _series(files[FILES[k]], FILES[k], xyz)
    t_first = min(s[0][0] for s in series.values())
    series = {k: (t - t_first, v) for k, (t, v) in series.items()}
    t0 = max(s[0][0] for s in series.values())
    t0, t1 = clip_span(t0, min(s[0][-1] for s in series.values()), t_span)
    if not t1 > t0:
        raise IMULabError(f"{path.name}: the sensors' time spans do not overlap (in the span asked for)")
    for k, (t, _) in series.items():
        check_gap(CHANNEL_NAMES[k], t, t0, t1, max_gap)
    rates = {k: median_rate(t) for k, (t, _) in series.items()}
    fs = rate_from(fs) if fs is not None else min(rates["acc"], rates.get("gyr", rates["acc"]))
    t_new = timeline(t0, t1, fs)
    if t_new.size < 2:
        raise IMULabError(f"{path.name}: the sensors overlap for only {t1 - t0:.3g} s")
    maps = axis_maps(axes)
    out = {k: apply_axes(resample(t, v, t_new, "hold" if k == "mag" else "linear"), maps[k])
           for k, (t, v) in series.items()}
    extras = {}
    if FILES["orientation"] in files:
        tq, q = _series(files[FILES["orientation"]], FILES["orientation"], ("qw", "qx", "qy", "qz"))
        tq = tq - t_first
        idx = np.clip(np.searchsorted(tq, t_new, side="right") - 1, 0, len(tq) - 1)
        qn = q[idx] / np.linalg.norm(q[idx], axis=1, keepdims=True)
        if phone_frame is not None:
            qn = to_nwu(qn, frame_key(phone_frame, "phone_frame"))
            notes.append(f"phone orientation converted from {frame_key(phone_frame, 'phone_frame')} to NWU")
        else:
            notes.append("phone orientation as the app wrote it (documented frame x north, z vertical)")
        extras["phone_quat"] = qn
    t = t_new - t0
    if check_units:
        warn_gravity(t, out["acc"], path.name, axes is not None)
    device = meta.get("device name") or "unknown phone"
    rate_text = ", ".join(f"{CHANNEL_NAMES[k]} {r:.1f} Hz" for k, r in rates.items())
    axes_text = ("; axes mapped: " + ", ".join(f"{CHANNEL_NAMES[k]} {axis_text(maps[k])}" for k in out)
                 if axes is not None else "")
    return Recording(
        t=t,
        acc=out["acc"],
        gyr=out.get("gyr"),
        mag=out.get("mag"),
        name=name or f"Sensor Logger {path.stem}",
        provenance=(
            f"Sensor Logger export {path.name} from {device}"
            + (f" ({meta['platform']})" if meta.get("platform") else "")
            + f": {rate_text}; " + "; ".join(notes) + f"; resampled to {fs:.1f} Hz over {t0:.3f} to {t1:.3f} s after "
            "the earliest reading (t = 0 at its start), accelerometer and gyroscope linearly, magnetometer held. "
            "Body frame: the phone's (x right edge, y top edge, z out of the screen)" + axes_text
            + ("" if "gyr" in out else "; no gyroscope") + ". extras['phone_quat'] is the phone's own estimate, "
            "not ground truth."
        ),
        mag_rate=rates.get("mag"),
        segments=segments_for(t, out.get("gyr"), segments, acc=out["acc"]),
        extras=extras,
        check_units=check_units,
    )


# --------------------------------------------------------------------------------------
# Writing the format (for examples and tests)
# --------------------------------------------------------------------------------------
def _gravity_part(t, acc, window_s: float = 1.0) -> np.ndarray:
    """A phone's split of the accelerometer: gravity as the acceleration averaged over ``window_s``."""
    n = max(1, int(round(window_s / float(np.median(np.diff(t))))))
    c = np.cumsum(np.r_[np.zeros((1, 3)), acc], axis=0)
    lo = np.clip(np.arange(len(acc)) - n // 2, 0, len(acc))
    hi = np.clip(lo + n, 0, len(acc))
    return (c[hi] - c[lo]) / (hi - lo)[:, None]


def write_sensorlogger_export(
    rec: Recording,
    path,
    *,
    platform: str = "android",
    rates: dict[str, float] | None = None,
    orientation_frame: str | None = "NWU",
    start_ns: int = 1_700_000_000_000_000_000,
) -> Path:
    """Write a recording in Sensor Logger's CSV export format (a folder, or a zip if ``path`` ends in .zip).

    ``platform="android"`` writes TotalAcceleration.csv (with gravity), Accelerometer.csv
    (without) and Gravity.csv in Android's signs; ``"ios"`` writes Accelerometer.csv and
    Gravity.csv only, in iOS's signs without "Standardise Units & Frames" (negated). The
    gravity split is the acceleration averaged over 1 s (what the phone's fusion does, roughly),
    so Accelerometer + Gravity is the recording's accelerometer exactly. Gyroscope.csv and
    Magnetometer.csv as they are; columns z, y, x; ``time`` in ns from ``start_ns``,
    ``seconds_elapsed`` in s. With a reference, Orientation.csv holds it (a stand-in for the
    phone's estimate) as body -> ``orientation_frame`` (None: no Orientation.csv), rows
    without a reference left out. ``rates`` (Hz) resamples a sensor (default the recording's rate).
    """
    path = Path(path)
    platform = platform.lower()
    if platform not in ("android", "ios"):
        raise IMULabError(f"platform must be 'android' or 'ios'; got {platform!r}")
    rates = dict(rates or {})
    t_rec = rec.t - rec.t[0]

    def sampled(kind: str, x: np.ndarray, method: str = "linear"):
        if kind in rates:
            ts = timeline(0.0, float(t_rec[-1]), rates[kind])
            return ts, resample(t_rec, x, ts, method)
        return t_rec, x

    def stamps(ts: np.ndarray) -> list[str]:
        return [f"{start_ns + int(round(v * 1e9))},{v:.9f}" for v in ts]

    def xyz_file(ts, x) -> str:
        rows = [f"{s},{r[2]:.9g},{r[1]:.9g},{r[0]:.9g}" for s, r in zip(stamps(ts), x, strict=True)]
        return "\n".join(["time,seconds_elapsed,z,y,x", *rows]) + "\n"

    files = {}
    ta, acc = sampled("acc", rec.acc)
    grav = _gravity_part(ta, acc)
    sign = -1.0 if platform == "ios" else 1.0
    if platform == "android":
        files["TotalAcceleration.csv"] = xyz_file(ta, acc)
    files["Accelerometer.csv"] = xyz_file(ta, sign * (acc - grav))
    files["Gravity.csv"] = xyz_file(ta, sign * grav)
    if rec.gyr is not None:
        files["Gyroscope.csv"] = xyz_file(*sampled("gyr", rec.gyr))
    if rec.mag is not None:
        files["Magnetometer.csv"] = xyz_file(*sampled("mag", rec.mag, "hold"))
    if rec.ref_quat is not None and orientation_frame is not None:
        ok = np.all(np.isfinite(rec.ref_quat), axis=1)
        q = from_nwu(rec.ref_quat[ok], orientation_frame)
        rows = [f"{s},{r[3]:.9g},{r[2]:.9g},{r[1]:.9g},{r[0]:.9g},0,0,0" for s, r in zip(stamps(t_rec[ok]), q,
                                                                                         strict=True)]
        files["Orientation.csv"] = "\n".join(["time,seconds_elapsed,qz,qy,qx,qw,roll,pitch,yaw", *rows]) + "\n"
    meta = io.StringIO()
    csv.writer(meta, lineterminator="\n").writerows([
        ("version", "device name", "recording time", "platform"),
        ("3", f"imu-lab ({rec.name})", "1970-01-01_00-00-00", "iOS" if platform == "ios" else "Android")])
    files[METADATA] = meta.getvalue()
    return write_export(path, files)
