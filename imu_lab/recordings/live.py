"""Live data from a phone running phyphox, read over Wi-Fi through phyphox's remote interface.

On the phone: open an experiment with the sensors you need, then in its menu (⋮) tick
"Allow remote access"; phyphox shows an address such as ``http://192.168.0.42:8080``. The
computer must be on the same Wi-Fi. The course needs the accelerometer *with* g, the
gyroscope and the magnetometer in one experiment: "+" -> "New experiment", tick
Accelerometer, Gyroscope and Magnetometer. For one sensor, phyphox's raw-sensor
experiments do: "Acceleration with g" (not "Acceleration (without g)"), "Gyroscope
(rotation rate)", "Magnetometer". Then::

    live = PhyphoxLive("http://192.168.0.42:8080")   # need=("acc",) for the accelerometer alone
    live.start()                    # or press play on the phone
    rec = live.run(seconds=20)      # polls every 0.2 s; or call live.poll() yourself
    live.save("my_session.zip")     # later: imu_lab.load_phyphox("my_session.zip")

How it reads: each :meth:`PhyphoxLive.poll` asks ``/get`` for every value whose time stamp
is after the last one already read (``accX=12.34|acc_time``: phyphox returns the values
where the reference buffer ``acc_time`` exceeds 12.34 s), and appends them; the first read
asks for the ``full`` buffers. Time is phyphox's experiment time, on the phone's clock
(seconds since the measurement started, pauses left out), 8 significant digits (0.1 ms
after 1000 s). Units are phyphox's: m/s^2, rad/s and µT, the course's own.

:meth:`PhyphoxLive.recording` turns the data so far into a :class:`Recording` exactly as
:func:`~imu_lab.recordings.phyphox.load_phyphox` does with an export (same overlap span,
rates, linear and held resampling, ``t = 0`` at the start of the overlap), and
:meth:`PhyphoxLive.save` writes it as a phyphox export that ``load_phyphox`` reads back.

Everything that can go wrong gives an :class:`~imu_lab.validate.IMULabError` that says what
to do: the phone unreachable, remote access refused, an experiment without a sensor, a phone
that stops answering (every request is bounded by ``timeout``), a dropped connection (tried
``retries`` more times first), and an experiment cleared or restarted on the phone (a new
session id, a full answer where a partial one was asked for, the clock going back, or a
new start in ``/time``). The data read so far is kept: call :meth:`PhyphoxLive.reset` to
start over with the new run.
"""

from __future__ import annotations

import csv
import io
import json
import time
import warnings
from http.client import HTTPException
from pathlib import Path
from urllib.error import HTTPError, URLError
from urllib.parse import urlencode
from urllib.request import urlopen

import numpy as np

from ..units import CHANNEL_NAMES
from ..validate import IMULabError
from .frames import warn_gravity
from .phyphox import _PHYPHOX_SETS, SOURCE_FILE, SensorSeries, _java_number, align
from .recording import Recording
from .tables import write_export
from .timing import segments_for

_UNITS = {"acc": "m/s^2", "gyr": "rad/s", "mag": "µT"}
_ALL = ("acc", "gyr", "mag")
#: kind -> (phyphox's sensor name in /config, buffer prefix, phyphox's raw-sensor experiment for it)
SENSORS = {"acc": ("accelerometer", "acc", "Acceleration with g"),
           "gyr": ("gyroscope", "gyr", "Gyroscope (rotation rate)"),
           "mag": ("magnetic_field", "mag", "Magnetometer")}


def buffer_names(kind: str) -> tuple[str, str, str, str]:
    """The x, y, z and time buffers of a sensor in phyphox's own experiments: accX, accY, accZ, acc_time."""
    p = SENSORS[kind][1]
    return f"{p}X", f"{p}Y", f"{p}Z", f"{p}_time"


def _base_url(url: str) -> str:
    url = str(url).strip().rstrip("/")
    return url if url.startswith(("http://", "https://")) else "http://" + url


class PhyphoxLive:
    """A phone running phyphox with remote access on, read incrementally; see the module docstring.

    ``need``: the sensors the experiment must have (``"acc"``, ``"gyr"``, ``"mag"``); the
    others are read too when the experiment has them. ``timeout`` (s) bounds every request;
    a dropped connection is tried ``retries`` more times. Connecting reads ``/config`` (which
    buffers the experiment has) and ``/meta`` (the phone).
    """

    def __init__(self, url: str, *, need=_ALL, timeout: float = 2.0, retries: int = 1):
        self.url, self.timeout, self.retries = _base_url(url), float(timeout), int(retries)
        if not (0 < self.timeout < 600 and self.retries >= 0):
            raise IMULabError(f"timeout must be 0 to 600 s and retries 0 or more; got {timeout!r}, {retries!r}")
        need = tuple(need)
        if not need or set(need) - set(_ALL):
            raise IMULabError(f"need must name sensors among {_ALL}; got {need!r}")
        config = self._json("/config")
        self.title = str(config.get("localTitle") or config.get("title") or "untitled experiment")
        #: kind -> (x, y, z, time) buffer names on the phone
        self.buffers = _find_buffers(config, need, self.title)
        try:
            self.meta = self._json("/meta")
        except IMULabError:  # older phyphox (before 1.1.8) has no /meta; nothing below needs it
            self.meta = {}
        self._time_events = True  # False once /time is found missing (phyphox before 1.1.8)
        self.reset()

    # --- talking to the phone ----------------------------------------------------------
    def _fetch(self, path: str) -> bytes:
        """The body of ``url + path``, within ``timeout`` s (and ``retries`` more tries after a dropped connection)."""
        url = self.url + path
        for attempt in range(self.retries + 1):
            try:
                with urlopen(url, timeout=self.timeout) as answer:
                    deadline, chunks = time.monotonic() + self.timeout, []
                    while chunk := answer.read(1 << 16):
                        chunks.append(chunk)
                        if time.monotonic() > deadline:
                            raise TimeoutError("answer too slow")
                    return b"".join(chunks)
            except HTTPError as e:
                raise IMULabError(_http_error(self.url, path, e)) from None
            except URLError as e:  # before the request was sent: no connection to the phone
                raise IMULabError(_unreachable(self.url, e.reason, self.timeout)) from None
            except TimeoutError:
                raise IMULabError(
                    f"phyphox at {self.url} did not answer {path.split('?')[0]} within {self.timeout:g} s: the phone "
                    "may have locked its screen or sent phyphox to the background. Keep phyphox open in front with "
                    "the screen on (or give a longer timeout=)") from None
            except (HTTPException, ConnectionError) as e:  # the phone closed the connection without an answer
                if attempt < self.retries:
                    time.sleep(0.05)
                    continue
                raise IMULabError(
                    f"phyphox at {self.url} closed the connection without an answer to {path.split('?')[0]} "
                    f"({1 + self.retries} tries; {type(e).__name__}). The Wi-Fi is weak or phyphox is busy: "
                    "move closer to the access point, keep phyphox in front, and poll less often") from None
        raise AssertionError("unreachable")

    def _json(self, path: str):
        raw = self._fetch(path)
        try:
            return json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, ValueError):
            raise IMULabError(f"{self.url}{path.split('?')[0]} answered something that is not JSON "
                              f"({raw[:60]!r}...): is that address really phyphox's remote access?") from None

    def _control(self, cmd: str) -> None:
        if self._json(f"/control?cmd={cmd}").get("result") is not True:
            raise IMULabError(f"phyphox at {self.url} refused '{cmd}' (the experiment may be waiting for a "
                              "sensor or a Bluetooth device); check the phone's screen")

    def start(self) -> None:
        """Start the measurement on the phone (like pressing play)."""
        self._control("start")

    def stop(self) -> None:
        """Pause the measurement on the phone."""
        self._control("stop")

    def clear(self) -> None:
        """Clear the phone's data (this stops its measurement) and forget what was read here."""
        self._control("clear")
        self.reset()

    # --- reading ----------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the data read so far; the next :meth:`poll` reads the phone's buffers in full again."""
        self._t = {k: [] for k in self.buffers}
        self._x = {k: [] for k in self.buffers}
        self._last: dict[str, float | None] = {k: None for k in self.buffers}
        self.session, self.measuring, self._run = None, None, None

    @property
    def samples(self) -> dict[str, int]:
        """How many samples of each sensor have been read."""
        return {k: sum(len(t) for t in ts) for k, ts in self._t.items()}

    def poll(self) -> int:
        """Read what is new on the phone and append it; returns how many new samples (all sensors)."""
        query = {}
        for kind, names in self.buffers.items():
            last = self._last[kind]
            query[names[3]] = "full" if last is None else repr(last)
            query.update({n: "full" if last is None else f"{last!r}|{names[3]}" for n in names[:3]})
        reply = self._json("/get?" + urlencode(query))
        if not isinstance(reply, dict) or not isinstance(reply.get("buffer"), dict):
            raise IMULabError(f"{self.url}/get answered without a 'buffer' object: is this phyphox's remote access?")
        status = reply.get("status") or {}
        session = status.get("session")
        if self.session is not None and session != self.session:
            raise self._restarted(f"its session id changed from {self.session!r} to {session!r}: another "
                                  "experiment was opened, or this one again")
        self.session, self.measuring = session, bool(status.get("measuring"))
        new = {}
        for kind, names in self.buffers.items():
            got = [reply["buffer"].get(n) for n in (names[3], *names[:3])]
            if any(g is None for g in got):
                raise self._restarted(f"it no longer has the buffers {', '.join(names)}: another experiment is open")
            if self._last[kind] is not None and any(g.get("updateMode") == "full" for g in got):
                raise self._restarted("it sent its whole buffers again, as phyphox does after its data was cleared")
            cols = [np.array([np.nan if v is None else v for v in g.get("buffer", [])], dtype=float) for g in got]
            m = min(c.size for c in cols)  # equal on a phone; cut to the shortest, the rest comes next time
            rows = np.column_stack([c[:m] for c in cols]) if m else np.empty((0, 4))
            rows = rows[np.all(np.isfinite(rows), axis=1)]
            last = self._last[kind]
            if rows.size and ((last is not None and rows[0, 0] <= last) or np.any(np.diff(rows[:, 0]) < 0)):
                back = rows[0, 0] if last is not None and rows[0, 0] <= last else float(np.min(rows[:, 0]))
                raise self._restarted(f"its {CHANNEL_NAMES[kind]} clock went back to {back:.3f} s after "
                                      f"{last if last is not None else rows[0, 0]:.3f} s")
            size = int(got[0].get("size") or 0)
            if last is not None and size and len(rows) >= size:
                warnings.warn(f"{kind}: the phone's buffer holds only {size} values and all of them were new: some "
                              "samples were probably lost; poll more often", stacklevel=2)
            new[kind] = rows
        self._check_run()  # before appending: data from a new run is not spliced onto the old one
        for kind, rows in new.items():
            if len(rows):
                self._t[kind].append(rows[:, 0])
                self._x[kind].append(rows[:, 1:])
                self._last[kind] = float(rows[-1, 0])
        return sum(len(r) for r in new.values())

    def _check_run(self) -> None:
        """A clear or a restart on the phone empties ``/time`` and gives a new first START (phyphox 1.1.8+)."""
        if not self._time_events:
            return
        try:
            events = self._json("/time")
        except IMULabError as e:
            if "HTTP 404" not in str(e):
                raise
            self._time_events = False
            return
        first = events[0].get("systemTime") if isinstance(events, list) and events else None
        if self._run is not None and first != self._run:
            raise self._restarted("its measurement was cleared" if first is None else
                                  "its measurement was started anew (a new first start in /time)")
        if first is not None or not any(self._last[k] is not None for k in self._last):
            self._run = first

    def _restarted(self, why: str) -> IMULabError:
        n = sum(self.samples.values())
        return IMULabError(
            f"the experiment on the phone at {self.url} was cleared or restarted: {why}. The {n} samples read so far "
            "are kept (live.recording(), live.save(path)); call live.reset() to read the new run from its start, "
            "or open a new PhyphoxLive")

    def run(self, seconds: float, interval: float = 0.2, **recording_options) -> Recording:
        """Poll every ``interval`` s for ``seconds`` s, then return :meth:`recording`."""
        end = time.monotonic() + float(seconds)
        while True:
            self.poll()
            left = end - time.monotonic()
            if left <= 0:
                break
            time.sleep(min(interval, left))
        return self.recording(**recording_options)

    # --- the data as a recording ----------------------------------------------------
    def series(self) -> dict[str, SensorSeries]:
        """The raw data read so far, each sensor on its own time stamps (sorted, duplicates dropped)."""
        out = {}
        for kind in self.buffers:
            if not self._t[kind]:
                continue
            t, first = np.unique(np.concatenate(self._t[kind]), return_index=True)
            out[kind] = SensorSeries(kind, t, np.concatenate(self._x[kind])[first], _UNITS[kind],
                                     f"{kind} buffers {', '.join(self.buffers[kind])}")
        return out

    def _phone(self) -> tuple[str, bool]:
        brand, model = self.meta.get("deviceBrand") or "", self.meta.get("deviceModel") or ""
        simulated = brand == "imu-lab" and "simulated" in model.lower()  # the rule load_phyphox follows
        return " ".join(v for v in (brand, model) if v) or "unknown phone", simulated

    def recording(self, fs: float | None = None, *, segments: dict | None = None, max_gap: float | None = 0.5,
                  name: str | None = None, check_units: bool = True) -> Recording:
        """The data read so far as a :class:`Recording`, resampled as :func:`load_phyphox` does an export."""
        used = self.series()
        few = {k: n for k, n in self.samples.items() if n < 2}
        if few or "acc" not in used:
            raise IMULabError(f"too few samples so far ({', '.join(f'{k}: {n}' for k, n in self.samples.items())}): "
                              "is the measurement running on the phone (live.start())? poll() for longer")
        t, acc, gyr, mag, fs, (t0, t1) = align(used, fs, max_gap=max_gap, check_units=check_units,
                                               where=f"phyphox at {self.url}", more="; poll() for longer")
        rates = {k: s.rate for k, s in used.items()}
        phone, simulated = self._phone()
        if check_units:
            warn_gravity(t, acc, f"phyphox at {self.url}")
        rate_text = ", ".join(f"{CHANNEL_NAMES[k]} {r:.1f} Hz" for k, r in rates.items())
        version = self.meta.get("version")
        return Recording(
            t=t, acc=acc, gyr=gyr, mag=mag, name=name or f"phyphox live {self.title}",
            provenance=(("SIMULATED data served by imu_lab's fake phone; " if simulated else "")
                        + f"read live from phyphox at {self.url} (experiment {self.title!r}) on {phone}"
                        + (f", phyphox {version}" if version else "")
                        + f": {rate_text}; resampled to {fs:.1f} Hz over experiment time {t0:.3f} to {t1:.3f} s on "
                        "the phone's clock (t = 0 at its start), accelerometer and gyroscope linearly, magnetometer "
                        "held. Body frame: the phone's (x right edge, y top edge, z out of the screen)."
                        + ("" if gyr is not None else " No gyroscope in the experiment.")),
            simulated=simulated, mag_rate=rates.get("mag"), segments=segments_for(t, gyr, segments, acc=acc),
            check_units=check_units)

    def save(self, path) -> Path:
        """Write the data read so far (each sensor on its own time stamps, as read) as a phyphox export:
        a zip if ``path`` ends in .zip, else a folder. ``imu_lab.load_phyphox(path)`` loads it."""
        used = self.series()
        if "acc" not in used:
            raise IMULabError("nothing to save yet: no accelerometer samples read; poll() first")
        files = {}
        for kind, s in used.items():
            set_name, column = _PHYPHOX_SETS[kind]
            head = ",".join(f'"{h}"' for h in ["Time (s)", *(column.format(a) for a in "xyz")])
            rows = [",".join(_java_number(float(v), ".") for v in (tk, *row))
                    for tk, row in zip(s.t, s.values, strict=True)]
            files[f"{set_name}.csv"] = "\n".join([head, *rows]) + "\n"
        meta = {k: self.meta.get(k) for k in ("deviceBrand", "deviceModel", "deviceManufacturer", "version")}
        files["meta/device.csv"] = '"property","value"\n' + "".join(
            f'"{k}","{str(v).replace(chr(34), chr(39))}"\n' for k, v in meta.items() if v)
        source = io.StringIO()
        csv.writer(source, lineterminator="\n").writerows(
            [("name", f"phyphox live {self.title}"), ("provenance", f"read live from phyphox at {self.url}")])
        files[f"meta/{SOURCE_FILE}"] = source.getvalue()
        return write_export(Path(path), files)


def _find_buffers(config: dict, need: tuple, title: str) -> dict[str, tuple[str, str, str, str]]:
    """kind -> (x, y, z, time) buffers, from the experiment's inputs in ``/config`` (or by phyphox's names)."""
    names = [b.get("name") for b in config.get("buffers", []) if isinstance(b, dict)]
    inputs = {i.get("source"): {a: n for o in i.get("outputs", []) for a, n in o.items()}
              for i in config.get("inputs", []) if isinstance(i, dict)}
    found = {}
    for kind in _ALL:
        out = inputs.get(SENSORS[kind][0], {})
        if all(a in out for a in "xyzt"):
            found[kind] = tuple(out[a] for a in "xyzt")
        elif not inputs and all(n in names for n in buffer_names(kind)):
            found[kind] = buffer_names(kind)  # no inputs listed: phyphox's own buffer names
    linear = "linear_acceleration" in inputs or (not inputs and "without" in title.lower())
    if "acc" in need and linear and ("acc" not in found or not inputs):
        raise IMULabError(
            f"the experiment open on the phone ({title!r}) gives acceleration *without* g (linear acceleration); "
            "the lessons need gravity in the accelerometer. Open phyphox's \"Acceleration with g\" instead of "
            "\"Acceleration (without g)\", or a new experiment with Accelerometer ticked (not Linear Acceleration)")
    missing = [k for k in need if k not in found]
    if missing:
        sensors = ", ".join(CHANNEL_NAMES[k] for k in _ALL if k in found) or "none of them"
        looked = "; ".join(f"{CHANNEL_NAMES[k]}: {' '.join(buffer_names(k))}" for k in missing)
        if len(need) == 1:
            fix = f"open phyphox's raw-sensor experiment \"{SENSORS[need[0]][2]}\""
        else:
            fix = ("make one experiment with all of them: in phyphox, '+' -> 'New experiment', tick "
                   + ", ".join({"acc": "Accelerometer", "gyr": "Gyroscope", "mag": "Magnetometer"}[k] for k in need))
        raise IMULabError(
            f"the experiment open on the phone ({title!r}) has no {' and no '.join(CHANNEL_NAMES[k] for k in missing)} "
            f"(its sensors: {sensors}; its buffers: {', '.join(map(str, names)) or 'none'}; looked for {looked}). "
            f"Open an experiment that has them: {fix}; then allow remote access again")
    return found


def _unreachable(url: str, reason, timeout: float) -> str:
    return (f"cannot reach phyphox at {url} ({reason or 'no answer'}; waited at most {timeout:g} s). Check that the "
            "computer and the phone are on the same Wi-Fi (not a guest network, not mobile data), that the "
            "experiment is open on the phone, that 'Allow remote access' is ticked in its menu (⋮), and that the "
            "address is the one phyphox shows")


def _http_error(url: str, path: str, e: HTTPError) -> str:
    try:
        detail = json.loads(e.read().decode("utf-8")).get("error", "")
    except (ValueError, UnicodeDecodeError, AttributeError, OSError):
        detail = ""
    detail = f": {detail}" if detail else ""
    fix = {403: "the phone refuses remote access: in phyphox, open the experiment's menu (⋮) and tick 'Allow remote "
                "access'", 404: "this phyphox does not know the request: update phyphox (1.1.8 or newer)",
           400: "phyphox did not understand the request (a buffer name or threshold); please report it"}
    return (f"phyphox at {url} answered HTTP {e.code} ({e.reason}) to {path.split('?')[0]}{detail}; "
            + fix.get(e.code, "check the phone's screen, and that this address is phyphox's remote access"))
