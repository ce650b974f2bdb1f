"""The recording: one shape for every source of IMU data.

A :class:`Recording` holds time-stamped samples on one timeline, in the package's
units and frames (:mod:`imu_lab.conventions`):

=============  ========  ===========================================================
channel        shape     meaning
=============  ========  ===========================================================
``t``          (N,)      time, s, strictly increasing
``acc``        (N, 3)    accelerometer, m/s^2, body frame (+g on the up axis at rest)
``gyr``        (N, 3)    gyroscope body rates p, q, r, rad/s; None for a file without a
                         gyroscope (an accelerometer and magnetometer logger): the
                         lessons on tilt, calibration and heading (01, 05, 06) need none
``mag``        (N, 3)    magnetometer, uT, body frame; optional. A magnetometer that
                         runs slower than the IMU is held between its samples
                         (sample-and-hold) and its own rate is ``mag_rate``.
``ref_quat``   (N, 4)    ground-truth attitude, quaternion [w, x, y, z] body -> world;
                         optional; NaN rows where the reference was lost
=============  ========  ===========================================================

Besides the channels: a ``name``, a ``provenance`` line (where the data came from),
``simulated`` (True for the simulator's output: lessons label it so), named time
``segments`` such as ``{"rest": (0.0, 10.0)}``, and ``extras``: further named
arrays with N rows (for a simulated recording, the true body rates and the
true specific force).

The project's own file format is a NumPy ``.npz`` archive with one array per
channel and a JSON header; :meth:`Recording.save` and :func:`load_recording`
write and read it.

A recording checks what it is given and refuses, with a message that says what to
do: a transposed channel, time that does not increase, NaN or inf outside the
reference, complex numbers, and an accelerometer or gyroscope whose numbers fit g or
deg/s instead of the course's units (the loaders' unit test; pass ``check_units=False``
when the numbers really are right, a very fast spin say). A file keeps that choice:
:func:`load_recording` checks the units again unless the recording was made with
``check_units=False``, and refuses a damaged file, a header of the wrong shape, and
arrays that would unpack to more than ``MAX_FILE_ARRAY_BYTES``.
"""

from __future__ import annotations

import json
import math
import struct
import tokenize
import zipfile
import zlib
from dataclasses import InitVar, dataclass, field
from pathlib import Path

import numpy as np

from ..units import infer_unit
from ..validate import IMULabError, positive
from .tables import as_path

FORMAT = "imu-lab recording"
FORMAT_VERSION = 1
_CHANNELS = ("acc", "gyr", "mag", "ref_quat")
_WIDTH = {"acc": 3, "gyr": 3, "mag": 3, "ref_quat": 4}


@dataclass
class Recording:
    t: np.ndarray
    acc: np.ndarray
    gyr: np.ndarray | None
    mag: np.ndarray | None = None
    ref_quat: np.ndarray | None = None
    name: str = "recording"
    provenance: str = ""
    simulated: bool = False
    mag_rate: float | None = None
    segments: dict[str, tuple[float, float]] = field(default_factory=dict)
    extras: dict[str, np.ndarray] = field(default_factory=dict)
    #: Refuse acc and gyr that look like g or deg/s (see :func:`_check_units`); not stored.
    check_units: InitVar[bool] = True

    def __post_init__(self, check_units: bool = True):
        self._units_checked = bool(check_units)  # saved in the file's header, so that a load checks the same
        _refuse_complex(self.name, "t", self.t)
        try:
            self.t = np.asarray(self.t, dtype=float)
        except (TypeError, ValueError):
            raise IMULabError(f"recording {self.name!r}: time must be numbers (s)") from None
        if self.t.ndim != 1 or self.t.size < 2:
            raise IMULabError(
                f"recording {self.name!r}: time must be a 1-D array of at least 2 samples; "
                f"got shape {self.t.shape}"
            )
        n = self.t.size
        if not np.all(np.isfinite(self.t)):
            raise IMULabError(f"recording {self.name!r}: time has NaN or inf values; drop those samples first")
        dt = np.diff(self.t)
        if np.any(dt <= 0):
            i = int(np.argmax(dt <= 0))
            what = "repeats" if dt[i] == 0 else "steps back"
            raise IMULabError(
                f"recording {self.name!r}: time must be strictly increasing, but "
                f"t[{i + 1}] = {float(self.t[i + 1])!r} follows t[{i}] = {float(self.t[i])!r} "
                f"(time {what} at {int(np.sum(dt <= 0))} place(s)); "
                "sort the samples by time and drop duplicate timestamps"
            )
        for ch in _CHANNELS:
            a = getattr(self, ch)
            if a is None:
                continue
            _refuse_complex(self.name, ch, a)
            try:
                a = np.asarray(a, dtype=float)
            except (TypeError, ValueError):
                raise IMULabError(f"recording {self.name!r}: {ch} must be numbers") from None
            w = _WIDTH[ch]
            if a.shape != (n, w):
                hint = " (it looks transposed: pass .T)" if a.shape == (w, n) else ""
                if a.ndim == 2 and a.shape[1] == w and a.shape[0] != n:
                    hint = (
                        ": every channel needs one row per time stamp. A sensor at another rate must be put "
                        "on this time line first: imu_lab.recordings.timing.resample(t_sensor, values, t) (linear), or "
                        "with 'hold' for a slower magnetometer (and mag_rate=its rate in Hz)"
                    )
                raise IMULabError(
                    f"recording {self.name!r}: {ch} must have shape ({n}, {w}) to match "
                    f"{n} time stamps; got {a.shape}{hint}"
                )
            if ch != "ref_quat" and not np.all(np.isfinite(a)):
                raise IMULabError(
                    f"recording {self.name!r}: {ch} has NaN or inf values; only the "
                    "reference (ref_quat) may have gaps: drop or interpolate those samples first"
                )
            setattr(self, ch, a)
        if check_units:
            _check_units(self.name, "acc", self.acc)
            if self.gyr is not None:
                _check_units(self.name, "gyr", self.gyr)
        if self.mag_rate is not None:
            self.mag_rate = positive(self.mag_rate, f"recording {self.name!r}: mag_rate", "Hz")
        self.extras = {k: np.asarray(v) for k, v in self.extras.items()}
        for k, v in self.extras.items():
            if v.shape[:1] != (n,):
                raise IMULabError(
                    f"recording {self.name!r}: extra {k!r} must have {n} rows; got {v.shape}"
                )
        segments = {}
        for k, span in self.segments.items():
            try:
                a, b = (float(v) for v in span)
            except (TypeError, ValueError):
                a, b = math.nan, math.nan
            if not a < b:
                raise IMULabError(f"recording {self.name!r}: segment {k!r} = {span!r} must be (start, end) in s, "
                                  "ending after it starts")
            segments[k] = (a, b)
        self.segments = segments

    # --- derived quantities -------------------------------------------------
    def __len__(self) -> int:
        return self.t.size

    @property
    def fs(self) -> float:
        """Sample rate in Hz, from the median sample interval."""
        return 1.0 / float(np.median(np.diff(self.t)))

    @property
    def duration(self) -> float:
        """Time from the first to the last sample, s."""
        return float(self.t[-1] - self.t[0])

    @property
    def label(self) -> str:
        """The name, marked ``(simulated)`` when the data is simulated: use it in titles."""
        return f"{self.name} (simulated)" if self.simulated else self.name

    def __repr__(self) -> str:
        chans = [c for c in _CHANNELS if getattr(self, c) is not None]
        return (
            f"Recording({self.label!r}: {len(self)} samples, {self.duration:.4g} s at "
            f"{self.fs:.1f} Hz, channels {', '.join(chans)}"
            + (f", segments {', '.join(self.segments)}" if self.segments else "")
            + ")"
        )

    # --- slicing --------------------------------------------------------------
    def _take(self, idx: np.ndarray, suffix: str) -> Recording:
        t = self.t[idx]
        segs = {}
        for k, (a, b) in self.segments.items():
            a2, b2 = max(a, t[0]), min(b, t[-1])
            if a2 < b2:
                segs[k] = (a2, b2)
        return Recording(
            t=t,
            acc=self.acc[idx],
            gyr=None if self.gyr is None else self.gyr[idx],
            mag=None if self.mag is None else self.mag[idx],
            ref_quat=None if self.ref_quat is None else self.ref_quat[idx],
            name=self.name + suffix,
            provenance=self.provenance,
            simulated=self.simulated,
            mag_rate=self.mag_rate,
            segments=segs,
            extras={k: v[idx] for k, v in self.extras.items()},
            check_units=False,  # a part of a checked recording (a fast spin may be its only content)
        )

    def between(self, t0: float, t1: float) -> Recording:
        """The samples with ``t0 <= t <= t1`` (s), as a new recording."""
        idx = np.flatnonzero((self.t >= t0) & (self.t <= t1))
        if idx.size < 2:
            raise IMULabError(
                f"recording {self.name!r} has fewer than 2 samples between {t0} s and {t1} s; "
                f"it spans {self.t[0]:.3f} s to {self.t[-1]:.3f} s"
            )
        return self._take(idx, f"[{t0:g}-{t1:g} s]")

    def segment(self, name: str) -> Recording:
        """The named segment (for example ``"rest"``) as a new recording."""
        if name not in self.segments:
            raise IMULabError(
                f"recording {self.name!r} has no segment {name!r}; it has: "
                + (", ".join(self.segments) or "none")
            )
        t0, t1 = self.segments[name]
        sub = self.between(t0, t1)
        sub.name = f"{self.name}[{name}]"
        return sub

    # --- the project's file format ------------------------------------------
    def save(self, path) -> Path:
        """Write the recording as an ``.npz`` archive (the project's own format)."""
        path = Path(path)
        if path.suffix != ".npz":
            raise IMULabError(f"recordings are saved as .npz files; got {path.name!r}")
        header = {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "name": self.name,
            "provenance": self.provenance,
            "simulated": self.simulated,
            "mag_rate": self.mag_rate,
            "segments": self.segments,
            "units": dict(_UNITS),
            "extras": sorted(self.extras),
            # False: made with check_units=False (or a part of a recording), and loaded the same way
            "check_units": getattr(self, "_units_checked", True),
        }
        arrays = {"t": self.t, "acc": self.acc}
        for ch in ("gyr", "mag", "ref_quat"):
            if getattr(self, ch) is not None:
                arrays[ch] = getattr(self, ch)
        arrays.update({f"extra_{k}": v for k, v in self.extras.items()})
        np.savez_compressed(path, header=np.array(json.dumps(header)), **arrays)
        return path


#: The course's units, as a recording's file header names them.
_UNITS = {"t": "s", "acc": "m/s^2", "gyr": "rad/s", "mag": "uT", "ref_quat": "1"}

#: The most bytes the arrays of a recording file may unpack to (their declared sizes, read before loading):
#: 1 GiB is about 10 million samples of acc, gyr, mag and a reference (10 hours at 285 Hz), more than a
#: lesson's computer can work on.
MAX_FILE_ARRAY_BYTES = 1 << 30

#: What a damaged zip (an ``.npz`` is one) raises in zipfile, zlib and numpy's reader.
_DAMAGED = (OSError, EOFError, zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error, struct.error,
            NotImplementedError, RuntimeError, OverflowError, KeyError, IndexError, ValueError, TypeError,
            SyntaxError, tokenize.TokenError)  # the last two: numpy parsing a damaged .npy header


def _refuse_complex(name: str, channel: str, x) -> None:
    if x is not None and np.iscomplexobj(x):
        raise IMULabError(
            f"recording {name!r}: {channel} holds complex numbers; a sensor reads real ones, and casting would "
            f"drop the imaginary parts silently. Pass np.real({channel}) if they are only rounding, or look at "
            "how it was computed (an FFT?)"
        )


def _not_a_recording(path: Path, why: str) -> IMULabError:
    return IMULabError(f"{path} is not an imu-lab recording (.npz written by Recording.save): {why}. "
                       "Save it again with rec.save(path), or load the original file with its loader "
                       "(load_csv, load_phyphox, load_broad ...)")


def _npz_array_sizes(path: Path) -> dict[str, int]:
    """{array name: bytes it unpacks to} of an ``.npz``, from each member's ``.npy`` header, nothing loaded."""
    sizes = {}
    with zipfile.ZipFile(path) as z:
        for info in z.infolist():
            if not info.filename.endswith(".npy"):  # numpy would read it as bytes
                sizes[info.filename] = info.file_size
                continue
            with z.open(info) as f:
                version = np.lib.format.read_magic(f)
                if version == (1, 0):
                    shape, _, dtype = np.lib.format.read_array_header_1_0(f)
                elif version == (2, 0):
                    shape, _, dtype = np.lib.format.read_array_header_2_0(f)
                else:
                    raise ValueError(f"member {info.filename} is a .npy of version {version}, which imu-lab never "
                                     "writes")
            if dtype.hasobject:
                raise ValueError(f"member {info.filename} holds Python objects, which a recording never has")
            sizes[info.filename[:-4]] = math.prod(int(k) for k in shape) * int(dtype.itemsize)
    return sizes


def _header_of(path: Path, header) -> dict:
    """The header checked: a dict with the keys and types :meth:`Recording.save` writes."""
    if not isinstance(header, dict):
        raise _not_a_recording(path, f"its header is {type(header).__name__}, not a JSON object (dict)")
    if header.get("format") != FORMAT:
        raise IMULabError(f"{path} is not an imu-lab recording (its header names {header.get('format')!r})")
    version = header.get("version", 0)
    if not isinstance(version, int) or isinstance(version, bool):
        raise _not_a_recording(path, f"its header's version is {version!r}, not a whole number")
    if version > FORMAT_VERSION:
        raise IMULabError(
            f"{path} was written by a newer imu-lab (format version {version}); update the course"
        )
    want = {"name": (str,), "provenance": (str,), "simulated": (bool,)}
    optional = {"mag_rate": (int, float, type(None)), "segments": (dict,), "extras": (list,), "units": (dict,),
                "check_units": (bool,)}
    missing = [k for k in want if k not in header]
    if missing:
        raise _not_a_recording(path, f"its header lacks {', '.join(missing)}")
    for k, types in {**want, **optional}.items():
        if k in header and (not isinstance(header[k], types) or (bool not in types and isinstance(header[k], bool))):
            kinds = ["null" if t is type(None) else {"str": "text", "bool": "true/false", "dict": "an object",
                                                     "list": "a list"}.get(t.__name__, "a number") for t in types]
            names = " or ".join(dict.fromkeys(kinds))
            raise _not_a_recording(path, f"its header's {k!r} is {header[k]!r} ({type(header[k]).__name__}); "
                                         f"it must be {names}")
    for k, span in header.get("segments", {}).items():
        if not (isinstance(span, list) and len(span) == 2
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in span)):
            raise _not_a_recording(path, f"its header's segment {k!r} is {span!r}; a segment is [start, end] in s")
    extras = header.get("extras", [])
    if not all(isinstance(k, str) for k in extras):
        raise _not_a_recording(path, f"its header's extras {extras!r} must be names (text)")
    units = header.get("units", _UNITS)
    wrong = {k: v for k, v in units.items() if k in _UNITS and v != _UNITS[k]}
    if wrong:
        raise _not_a_recording(path, "its header declares " + ", ".join(f"{k} in {v!r}" for k, v in wrong.items())
                               + "; a recording holds the course's units ("
                               + ", ".join(f"{k} {v}" for k, v in _UNITS.items()) + "): convert the arrays first")
    return header


def load_recording(path, *, check_units: bool | None = None) -> Recording:
    """Read a recording written by :meth:`Recording.save`.

    The accelerometer and gyroscope are checked for g and deg/s as a new :class:`Recording`
    checks them, unless the file was saved from a recording made with ``check_units=False``
    (its header says so); ``check_units`` (True or False) overrides what the header says.
    A damaged or foreign file, a header without the keys or types ``save`` writes, and arrays
    that would unpack to more than ``MAX_FILE_ARRAY_BYTES`` are refused before anything large
    is read.
    """
    path = as_path(path, "load_recording")
    if not path.exists():
        raise IMULabError(f"no recording at {path}; check the path (relative paths start at {Path.cwd()})")
    if path.is_dir():
        raise IMULabError(f"{path} is a folder; give the .npz file written by Recording.save")
    try:
        with path.open("rb") as f:
            magic = f.read(6)
    except OSError as e:
        raise IMULabError(f"cannot read {path}: {e.strerror or e}") from e
    if not magic:
        raise _not_a_recording(path, "the file is empty (0 bytes): it was cut off while saving or copying")
    if magic == b"\x93NUMPY":
        raise _not_a_recording(path, "it is a single NumPy array (.npy saved with np.save), not an .npz archive")
    if not magic.startswith(b"PK"):
        raise _not_a_recording(path, f"it is not a zip archive (it starts with {magic!r})")
    try:
        sizes = _npz_array_sizes(path)
        total = sum(sizes.values())
        if total > MAX_FILE_ARRAY_BYTES:
            big = max(sizes, key=sizes.get)
            raise IMULabError(
                f"{path}: its arrays would unpack to {total / 2**20:.0f} MiB (the largest, {big!r}, "
                f"{sizes[big] / 2**20:.0f} MiB), more than the {MAX_FILE_ARRAY_BYTES / 2**20:.0f} MiB "
                "(about 10 million samples) a recording file may hold; the file is damaged or not a recording. "
                "Cut a long recording into parts (rec.between(t0, t1).save(...))"
            )
        for k in ("header", "t", "acc"):
            if k not in sizes:
                raise _not_a_recording(path, f"it has no {k!r} array (it has {', '.join(sorted(sizes)) or 'none'})")
        with np.load(path, allow_pickle=False) as z:
            text = z["header"]
            if text.dtype.kind not in "US" or text.ndim != 0:
                raise _not_a_recording(path, f"its header is a {text.dtype} array of shape {text.shape}, not text")
            header = _header_of(path, json.loads(str(text)))
            wanted = ["t", *_CHANNELS, *(f"extra_{k}" for k in header.get("extras", []))]
            arrays = {k: z[k] for k in wanted if k in z.files}
    except IMULabError:
        raise
    except _DAMAGED as e:
        raise _not_a_recording(path, f"it is damaged or not a NumPy .npz archive ({type(e).__name__}: {e})") from e
    missing = [k for k in header.get("extras", []) if f"extra_{k}" not in arrays]
    if missing:
        raise _not_a_recording(path, f"its header names extras {missing} that it has no arrays for")
    if check_units is None:
        check_units = header.get("check_units", True)  # as a new recording, unless it was made unchecked
    try:
        return Recording(
            t=arrays["t"],
            acc=arrays["acc"],
            gyr=arrays.get("gyr"),
            mag=arrays.get("mag"),
            ref_quat=arrays.get("ref_quat"),
            name=header["name"],
            provenance=header["provenance"],
            simulated=header["simulated"],
            mag_rate=header.get("mag_rate"),
            segments={k: tuple(v) for k, v in header.get("segments", {}).items()},
            extras={k: arrays[f"extra_{k}"] for k in header.get("extras", [])},
            check_units=bool(check_units),
        )
    except IMULabError as e:
        way_out = " (for this file: load_recording(path, check_units=False))" if "check_units" in str(e) else ""
        raise IMULabError(f"{path}: {e}{way_out}") from None


#: What the accelerometer and gyroscope of a body on Earth read, in the course's units.
_UNIT_HINTS = {
    "acc": ("m/s^2", "median |a|", "a body on Earth reads about 9.81 m/s^2 on average",
            {"g": "multiply by imu_lab.G (9.80665)", "mg": "multiply by imu_lab.G / 1000"}),
    "gyr": ("rad/s", "99th-percentile |w|", "hand motion stays below about 35 rad/s (2000 deg/s)",
            {"deg/s": "convert with np.radians(gyr)"}),
}


def _check_units(name: str, channel: str, x: np.ndarray) -> None:
    """Refuse a channel whose numbers fit another unit (g, deg/s) and not the course's.

    The same test as the loaders' (:func:`imu_lab.units.infer_unit`): data that fits
    neither (all zeros, say) passes, since nothing can be said about it.
    """
    fits = infer_unit(channel, x)
    unit, stat_name, earth, fixes = _UNIT_HINTS[channel]
    if fits is None or fits == unit:
        return
    r = np.linalg.norm(x, axis=1)
    stat = float(np.median(r) if channel == "acc" else np.percentile(r, 99))
    raise IMULabError(
        f"recording {name!r}: {channel} does not look like {unit}: its {stat_name} is {stat:.3g}, and {earth}; "
        f"the numbers fit {fits}: {fixes[fits]} first, or pass check_units=False if they really are in {unit}"
    )
