"""A fake phone: phyphox's remote interface on 127.0.0.1, replaying a recording (for demos and tests).

``python -m imu_lab.recordings fake-phone --port 8080`` serves the course recording (which is
SIMULATED: the course's digital twin, not a phone) so that an instructor can show
:class:`~imu_lab.recordings.live.PhyphoxLive` without a phone; in Python::

    with FakePhone(rec, speed=4) as phone:          # port 0: a free port is picked
        live = PhyphoxLive(phone.url)

It answers the requests phyphox's remote interface documents (``/config``, ``/get``,
``/control``, ``/meta``, ``/time``), as phyphox's raw-sensor experiments would: buffers
``accX accY accZ acc_time``, ``gyrX ... gyr_time``, ``magX ... mag_time``, numbers with 8
significant digits, thresholds nudged up by one unit in the 8th digit, ``full`` and
``|reference``, the session id and status, and a full update after a clear. Each sensor is
sampled from the recording at its own rate (``rates``, Hz) starting ``offsets`` s in; time
runs ``speed`` times faster than real time while measuring, from 0 s.

It misbehaves on demand, by setting attributes while it runs: ``delay`` (s before each
answer), ``drop`` (close the next N connections without an answer; -1 all of them),
``remote_off`` (answer 403, as a fake stand-in: a real phone with remote access off does
not answer at all), and the methods :meth:`FakePhone.clear` (the phone's "clear data": time
back to 0, same session) and :meth:`FakePhone.restart` (the experiment reopened: a new
session id, buffers empty, time back to 0). ``sensors`` leaves sensors out and
``linear=True`` serves acceleration *without* g, as phyphox's "Linear Acceleration" does.
The server stops when the ``with`` block ends, or after ``lifetime`` s at the latest.
"""

from __future__ import annotations

import json
import math
import secrets
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import parse_qsl, urlsplit

import numpy as np

from ..validate import IMULabError
from .live import SENSORS, buffer_names
from .recording import Recording
from .timing import resample


def number_text(x: float) -> str:
    """``x`` as phyphox's ``/get`` writes it (Java pattern ``0.#######E0``, 8 significant digits); ``null``
    for NaN or infinity."""
    if not math.isfinite(x):
        return "null"
    mantissa, exponent = f"{x:.7E}".split("E")
    mantissa = mantissa.rstrip("0").rstrip(".")
    return f"{mantissa}E{int(exponent)}"


class FakePhone:
    """A phyphox remote-interface server replaying ``rec``; see the module docstring."""

    def __init__(self, rec: Recording, *, speed: float = 1.0, sensors=("acc", "gyr", "mag"), linear: bool = False,
                 rates: dict | None = None, offsets: dict | None = None, buffer_size: int = 0,
                 measuring: bool = True, host: str = "127.0.0.1", port: int = 0, lifetime: float = 120.0):
        if not speed > 0:
            raise IMULabError(f"speed must be positive (1 = real time); got {speed!r}")
        self.rec, self.speed, self.linear, self.buffer_size = rec, float(speed), linear, int(buffer_size)
        self.delay, self.drop, self.remote_off, self.requests = 0.0, 0, False, 0
        rates = {"acc": rec.fs, "gyr": rec.fs, "mag": rec.mag_rate or rec.fs, **(rates or {})}
        offsets = {**(offsets or {})}
        t_rec = rec.t - rec.t[0]
        self.data = {}  # kind -> (t (M,), values (M, 3)): what the sensor reads over the whole recording
        for kind in sensors:
            x = getattr(rec, kind)
            if x is None:
                raise IMULabError(f"recording {rec.name!r} has no {kind}; leave it out: sensors=(...)")
            ts = offsets.get(kind, 0.0) + np.arange(int(math.floor((t_rec[-1] - offsets.get(kind, 0.0))
                                                                   * rates[kind])) + 1) / rates[kind]
            self.data[kind] = (ts, resample(t_rec, x, ts, "hold" if kind == "mag" else "linear"))
        self._lock = threading.Lock()
        self._stopping = threading.Event()
        self._elapsed, self._since = 0.0, None  # experiment time banked, and the monotonic time it resumed
        self._events: list[tuple[str, float, float]] = []
        self._force_full = False
        self.session = secrets.token_hex(3)
        self._measuring_at_start = measuring
        self._server = _Server((host, port), _Handler)
        self._server.phone = self
        self._thread = threading.Thread(target=self._server.serve_forever, kwargs={"poll_interval": 0.05},
                                        name="fake-phone", daemon=True)
        self._timer = threading.Timer(lifetime, self.stop)
        self._timer.daemon = True

    # --- running and stopping -----------------------------------------------------
    @property
    def url(self) -> str:
        host, port = self._server.server_address[:2]
        return f"http://{host}:{port}"

    def start(self) -> FakePhone:
        self._thread.start()
        self._timer.start()
        if self._measuring_at_start:
            self.start_measuring()
        return self

    def stop(self) -> None:
        """Stop serving (waits at most about a second); safe to call twice."""
        self._stopping.set()
        self._timer.cancel()
        if self._thread.is_alive():
            self._server.shutdown()
            self._thread.join(timeout=1.0)
        self._server.server_close()

    def __enter__(self) -> FakePhone:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    # --- the phone's clock and buttons ----------------------------------------------
    def experiment_time(self) -> float:
        """Seconds of measurement so far (pauses excluded), as phyphox counts experiment time."""
        with self._lock:
            return max(self._now(), 0.0)

    def _now(self) -> float:
        if not self._events:
            return -math.inf  # never started (or cleared since): no samples yet
        running = 0.0 if self._since is None else (time.monotonic() - self._since) * self.speed
        return self._elapsed + running

    @property
    def measuring(self) -> bool:
        return self._since is not None

    def start_measuring(self) -> None:
        with self._lock:
            if self._since is None:
                self._events.append(("START", self._elapsed, time.time()))
                self._since = time.monotonic()

    def stop_measuring(self) -> None:
        with self._lock:
            if self._since is not None:
                self._elapsed = self._now()
                self._since = None
                self._events.append(("PAUSE", self._elapsed, time.time()))

    def clear(self, *, force_full: bool = True) -> None:
        """The phone's "clear data": buffers empty and experiment time back to 0 (the replay starts over).
        phyphox stops the measurement on a clear; here it goes on, as if "play" was pressed again at once.
        ``force_full``: the next ``/get`` answers in full, as phyphox does after a clear."""
        with self._lock:
            running = self._since is not None
            self._elapsed, self._since, self._events = 0.0, None, []
            self._force_full = force_full
        if running:
            self.start_measuring()

    def restart(self) -> None:
        """The experiment reopened on the phone: a new session id, buffers empty, time back to 0."""
        self.clear(force_full=False)
        with self._lock:
            self.session = secrets.token_hex(3)

    def buffers(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """{kind: (t, values)}: what each sensor's buffers hold now (full precision)."""
        with self._lock:
            return self._held(self._now())

    def _held(self, now: float) -> dict:
        out = {}
        for kind, (t, x) in self.data.items():
            n = int(np.searchsorted(t, now, side="right"))
            lo = max(0, n - self.buffer_size) if self.buffer_size else 0
            out[kind] = (t[lo:n], x[lo:n])
        return out

    # --- the remote interface ---------------------------------------------------------
    def _buffers_by_name(self, now: float) -> dict[str, np.ndarray]:
        out = {}
        for kind, (t, x) in self._held(now).items():
            names = buffer_names(kind)
            out.update({names[0]: x[:, 0], names[1]: x[:, 1], names[2]: x[:, 2], names[3]: t})
        return out

    def config(self) -> dict:
        inputs = [{"source": "linear_acceleration" if k == "acc" and self.linear else SENSORS[k][0],
                   "outputs": [{a: n} for a, n in zip("xyzt", buffer_names(k), strict=True)]} for k in self.data]
        title = (SENSORS[next(iter(self.data))][2] if len(self.data) == 1 else "imu-lab fake phone")
        if self.linear and len(self.data) == 1:
            title = "Acceleration (without g)"
        buffers = [{"name": n, "size": self.buffer_size} for k in self.data for n in buffer_names(k)]
        return {"crc32": "0", "title": title, "localTitle": title, "category": "Raw Sensors",
                "localCategory": "Raw Sensors", "buffers": buffers, "inputs": inputs, "export": []}

    def meta(self) -> dict:
        kind = "simulated recording" if self.rec.simulated else "recording"
        return {"version": "imu-lab fake", "deviceBrand": "imu-lab",
                "deviceModel": f"fake phone replaying a {kind} (imu_lab)", "sensors": {}}

    def get(self, params: list[tuple[str, str]]) -> tuple[int, str]:
        """The answer to ``/get``: (HTTP status, JSON text)."""
        with self._lock:
            now, force, self._force_full = self._now(), self._force_full, False
            held = self._buffers_by_name(now)
            status = {"session": self.session, "measuring": self._since is not None, "timedRun": False,
                      "countDown": 0}
        parts, seen = [], set()
        for name, value in params:
            if name in seen:
                continue
            seen.add(name)
            reference, mode = name, "partial"
            if value == "":
                mode = "single"
            elif value == "full" or force:
                mode, threshold = "full", -math.inf
            else:
                text, _, ref = value.partition("|")
                reference = ref or name
                try:
                    threshold = float(text)
                except ValueError:
                    return 400, json.dumps({"error": "Invalid threshold."})
                if threshold != 0:  # phyphox's nudge: one unit in the 8th digit, so no value comes twice
                    threshold += 10.0 ** math.floor(math.log10(abs(threshold) / 1e7))
            if name not in held:
                continue  # phyphox skips buffers it does not have
            if reference not in held:
                return 400, json.dumps({"error": "Unknown reference buffer."})
            x = held[name]
            if mode == "single":
                values = x[-1:] if x.size else np.array([np.nan])
            else:
                values = x[~(held[reference][:x.size] <= threshold)]  # NaN references pass, as in phyphox
            numbers = ",".join(number_text(float(v)) for v in values)
            size = self.buffer_size
            parts.append(f'"{name}":{{"size":{size},"updateMode":"{mode}", "buffer":[{numbers}]}}')
        return 200, '{"buffer":{\n' + ",\n".join(parts) + '\n},\n"status":' + json.dumps(status) + "\n}\n"

    def control(self, params: dict) -> bool:
        cmd = params.get("cmd")
        if cmd == "start":
            self.start_measuring()
        elif cmd == "stop":
            self.stop_measuring()
        elif cmd == "clear":
            self.stop_measuring()
            self.clear()
        else:
            return False
        return True

    def time_events(self) -> list[dict]:
        with self._lock:
            return [{"event": e, "experimentTime": t, "systemTime": s} for e, t, s in self._events]


class _Server(ThreadingHTTPServer):
    daemon_threads = True
    block_on_close = False
    phone: FakePhone


class _Handler(BaseHTTPRequestHandler):
    server: _Server

    def log_message(self, *args) -> None:  # quiet: tests and demos print nothing per request
        pass

    def _send(self, status: int, text: str) -> None:
        body = text.encode("utf-8")
        self.send_response(status)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Access-Control-Allow-Origin", "*")
        self.end_headers()
        self.wfile.write(body)

    def do_GET(self) -> None:  # noqa: N802 (http.server's name)
        phone = self.server.phone
        phone.requests += 1
        if phone.drop:
            if phone.drop > 0:
                phone.drop -= 1
            self.close_connection = True
            return  # no answer at all: the client sees the connection closed
        if phone.delay and phone._stopping.wait(phone.delay):
            return
        if phone.remote_off:
            return self._send(403, json.dumps({"error": "Remote access is off (imu-lab fake phone)."}))
        url = urlsplit(self.path)
        params = parse_qsl(url.query, keep_blank_values=True)
        if url.path == "/get":
            return self._send(*phone.get(params))
        answers = {"/config": phone.config, "/meta": phone.meta, "/time": phone.time_events,
                   "/control": lambda: {"result": phone.control(dict(params))}}
        if url.path in answers:
            return self._send(200, json.dumps(answers[url.path]()))
        self._send(404, json.dumps({"error": f"Unknown path {url.path}."}))

    do_POST = do_GET  # phyphox takes POST as well (parameters in the query here)


def main(argv: list[str]) -> None:
    """``python -m imu_lab.recordings fake-phone [--port 8080] [--recording FILE] [--speed 1] [--minutes 60]``."""
    import argparse

    from .recording import load_recording

    default = Path(__file__).resolve().parents[2] / "data" / "sim_course.npz"
    p = argparse.ArgumentParser(prog="python -m imu_lab.recordings fake-phone",
                                description="Serve a recording as a phone running phyphox would (for demos).")
    p.add_argument("--port", type=int, default=8080)
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--recording", default=str(default), help="a .npz written by Recording.save")
    p.add_argument("--speed", type=float, default=1.0, help="replay speed (1 = real time)")
    p.add_argument("--minutes", type=float, default=60.0, help="stop after this long")
    a = p.parse_args(argv)
    rec = load_recording(a.recording)
    with FakePhone(rec, speed=a.speed, host=a.host, port=a.port, lifetime=60 * a.minutes) as phone:
        label = "SIMULATED " if rec.simulated else ""
        print(f"fake phone replaying {label}recording {rec.name!r} at {phone.url} (Ctrl-C stops it)", flush=True)
        try:
            while phone._thread.is_alive():
                phone._thread.join(0.5)
        except KeyboardInterrupt:
            pass
