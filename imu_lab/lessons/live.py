"""Live views: move your phone and watch a lesson's estimate follow (phyphox over Wi-Fi).

``live_view("tilt", url="http://192.168.0.42:8080")`` reads the phone with
:class:`~imu_lab.recordings.live.PhyphoxLive` from a background thread, about ten times a
second, and redraws one kept figure (the sliders' :class:`~imu_lab.lessons.widgets.Painter`)
into an image widget, so the notebook stays free while it runs. **Stop** ends the reading;
**Save** writes what was read as a phyphox export that every lesson loads with
``imu_lab.load_phyphox(path)``. Without ``url`` it only says how to connect a phone.

Views: ``"tilt"`` (lesson 01), ``"gyro"`` (02), ``"sweep"`` (05), ``"heading"`` (06),
``"complementary"`` (07).
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import ipywidgets as widgets
import numpy as np
from matplotlib.figure import Figure

from .. import coverage, fusion, gyro, heading, magnetometer, tilt
from ..complementary import TAU  # the course's crossover time constant, as in lesson 07
from ..conventions import wrap_angle
from ..recordings.live import PhyphoxLive
from ..validate import IMULabError
from .figures import AXIS_COLORS, Live
from .widgets import Painter

#: kind -> (the sensors it needs, what it shows)
KINDS = {
    "tilt": (("acc",), "roll and pitch from gravity, and the course formula's error"),
    "gyro": (("acc", "gyr"), "the integrated gyro angles and their drift"),
    "sweep": (("acc", "mag"), "the magnetometer sweep, its coverage and the calibration"),
    "heading": (("acc", "mag"), "the heading, tilt-compensated and not"),
    "complementary": (("acc", "gyr"), "the complementary filter against accelerometer-only and gyro-only"),
}
SENSOR_NAMES = {"acc": "Accelerometer", "gyr": "Gyroscope", "mag": "Magnetometer"}


def instructions(kind: str) -> str:
    """How to connect a phone to ``live_view(kind, ...)``, or try it with the fake phone."""
    need = ", ".join(SENSOR_NAMES[k] for k in KINDS[kind][0])
    return (f"Live view ({KINDS[kind][1]}): in phyphox make an experiment with {need} (\"+\" -> \"New experiment\"), "
            "tick \"Allow remote access\" in its menu (⋮), and pass the address it shows, e.g. "
            f"live_view({kind!r}, url=\"http://192.168.0.42:8080\") (phone and computer on the same Wi-Fi).\n"
            "No phone? Run `python -m imu_lab.recordings fake-phone --port 8080` in a terminal (it replays the "
            "simulated course session) and use url=\"http://127.0.0.1:8080\".")


def live_view(kind: str, url: str | None = None, seconds: float = 300.0, *, interval: float = 0.1,
              window: float = 10.0, save_to: str | Path | None = None, calibration=None, timeout: float = 2.0,
              show: bool = True) -> LiveView | None:
    """Show the live view ``kind`` of the phone at ``url`` for at most ``seconds`` s; return it (None without url).

    ``interval`` (s) between reads and redraws; ``window`` (s) of time shown; ``save_to``, the
    file the Save button writes (default ``live_<kind>.zip``); ``calibration`` (a
    :class:`~imu_lab.magnetometer.Calibration`, for ``"heading"``) is applied to the magnetometer.
    """
    if kind not in KINDS:
        raise IMULabError(f"kind must be one of {sorted(KINDS)}; got {kind!r}")
    if url is None:
        print(instructions(kind))
        return None
    view = LiveView(kind, url, seconds=seconds, interval=interval, window=window,
                    save_to=save_to or f"live_{kind}.zip", calibration=calibration, timeout=timeout)
    if show:
        from IPython.display import display
        display(view.box)
    view.start()
    return view


class LiveView:
    """A live figure of one phone; see :func:`live_view`. ``stop()`` and ``save(path)`` are the buttons."""

    def __init__(self, kind, url, *, seconds=300.0, interval=0.1, window=10.0, save_to="live.zip",
                 calibration=None, timeout=2.0):
        self.kind, self.seconds, self.interval, self.window = kind, float(seconds), float(interval), float(window)
        self.calibration = calibration
        self.phone = PhyphoxLive(url, need=KINDS[kind][0], timeout=timeout)
        self.live = _BUILDERS[kind](self)
        self.painter = Painter(self.live)
        self.ticks, self.error, self._stop, self._thread = 0, None, threading.Event(), None
        self._lock = threading.Lock()  # one reader of the phone's data at a time: the loop, or Save
        self.image = widgets.Image(value=self.painter.png(), format="png")
        self.status = widgets.Label(value=f"connected to {self.phone.url} ({self.phone.title})")
        self.stop_button = widgets.Button(description="Stop", button_style="warning", icon="stop")
        self.save_button = widgets.Button(description="Save", icon="save")
        self.path = widgets.Text(value=str(save_to), description="file", layout=widgets.Layout(width="320px"))
        self.stop_button.on_click(lambda _: self.stop())
        self.save_button.on_click(lambda _: self._save_clicked())
        self.box = widgets.VBox([widgets.HBox([self.stop_button, self.path, self.save_button]), self.image,
                                 self.status])

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def start(self) -> None:
        """Start the measurement on the phone if it is paused, and the background reading."""
        self.phone.poll()
        if not self.phone.measuring:
            self.phone.start()
        self._thread = threading.Thread(target=self._loop, name=f"live-view-{self.kind}", daemon=True)
        self._thread.start()

    def _loop(self) -> None:
        end = time.monotonic() + self.seconds
        try:
            while not self._stop.is_set() and time.monotonic() < end:
                t0 = time.monotonic()
                with self._lock:
                    fresh = self.phone.poll() and self.tick()
                if fresh:
                    self.image.value = self.painter.png()
                self._stop.wait(max(0.0, self.interval - (time.monotonic() - t0)))
            why = "stopped" if self._stop.is_set() else f"stopped after {self.seconds:g} s"
        except Exception as e:  # shown to the student, and kept: the data read so far can still be saved
            self.error, why = e, f"stopped: {e}"
        n = self.phone.samples
        self.status.value = (f"{why}; read {', '.join(f'{SENSOR_NAMES[k].lower()} {v}' for k, v in n.items())} "
                             "samples. Save keeps them.")

    def tick(self) -> bool:
        """Redraw the figure from the data read so far; False while there is too little data."""
        try:
            rec = self.phone.recording(check_units=False)
        except Exception:  # too few samples yet, or sensors not overlapping yet
            return False
        if rec.t.size < 4:
            return False
        if self.live.update(rec):
            self.painter.layout = None
        self.ticks += 1
        return True

    def stop(self, timeout: float = 3.0) -> None:
        """Stop reading (within ``timeout`` s); the phone keeps its data."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)

    def save(self, path=None) -> Path:
        """Write the data read so far as a phyphox export (``imu_lab.load_phyphox(path)`` loads it)."""
        with self._lock:
            return self.phone.save(Path(path if path is not None else self.path.value).expanduser())

    def _save_clicked(self) -> None:
        try:
            where = self.save(self.path.value)
            self.status.value = f"saved to {where}: load it in any lesson with imu_lab.load_phyphox({str(where)!r})"
        except Exception as e:
            self.status.value = f"not saved: {e}"


# --- the figures: each builds a Live whose update(rec) redraws from the recording so far -----------
def _figure(view, rows: int, title: str, height: float = 2.3) -> tuple[Figure, list]:
    fig = Figure(figsize=(8.0, 0.8 + height * rows), dpi=80, layout="constrained")
    axes = list(np.atleast_1d(fig.subplots(rows, 1, sharex=True)))
    axes[0].set_title(title, fontsize=10)
    axes[-1].set_xlabel("seconds ago")
    for ax in axes:
        ax.set_xlim(-view.window, 0)
        ax.grid(alpha=0.3)
    return fig, axes


def _recent(view, rec):
    """(time before now, the mask of the shown window) for ``rec``."""
    ago = rec.t - rec.t[-1]
    return ago, ago >= -view.window


def _lines(ax, labels, colors, ylabel, styles=None):
    styles = styles or ["-"] * len(labels)
    out = [ax.plot([], [], s, color=c, lw=1.3, label=lb)[0] for lb, c, s in zip(labels, colors, styles, strict=True)]
    ax.set_ylabel(ylabel)
    ax.legend(loc="upper left", fontsize=8, ncol=len(labels))
    return out


def _show(lines, ago, keep, ys, ax=None, floor=10.0):
    for line, y in zip(lines, ys, strict=True):
        line.set_data(ago[keep], y[keep])
    if ax is not None:  # symmetric y limits in steps, so that the kept background is redrawn only now and then
        top = _step(1.1 * float(np.nanmax(np.abs(np.concatenate([y[keep] for y in ys])))), floor)
        ax.set_ylim(-top, top)


def _step(v: float, floor: float) -> float:
    """The first of floor, 2 floor, 5 floor, 10 floor, 20 floor, ... at or above ``v``."""
    k = floor
    while True:
        for m in (1, 2, 5):
            if m * k >= v:
                return m * k
        k *= 10


def _tilt(view) -> Live:
    fig, (ax1, ax2) = _figure(view, 2, "tilt the phone: roll and pitch from gravity (exact, Z-Y-X)")
    angles = _lines(ax1, ["roll", "pitch"], AXIS_COLORS[:2], "deg")
    ax1.set_ylim(-180, 180)
    errors = _lines(ax2, ["roll error", "pitch error"], AXIS_COLORS[:2], "course formula - exact (deg)")
    text = ax1.text(0.99, 0.04, "", transform=ax1.transAxes, ha="right", fontsize=9)

    def update(rec):
        ago, keep = _recent(view, rec)
        ok = rec.acc[:, 2] != 0  # the course formula divides by a_z
        phi, theta = tilt.tilt_exact(rec.acc)
        phi_c, theta_c = np.full_like(phi, np.nan), np.full_like(theta, np.nan)
        phi_c[ok], theta_c[ok] = tilt.tilt_course(rec.acc[ok])
        e_phi, e_theta = np.degrees(wrap_angle(phi_c - phi)), np.degrees(wrap_angle(theta_c - theta))
        _show(angles, ago, keep, [np.degrees(phi), np.degrees(theta)])
        _show(errors, ago, keep, [e_phi, e_theta], ax2, floor=1.0)
        text.set_text(f"now: roll {np.degrees(phi[-1]):+.1f} deg, pitch {np.degrees(theta[-1]):+.1f} deg; "
                      f"course formula off by {e_phi[-1]:+.1f} / {e_theta[-1]:+.1f} deg")

    return Live(fig, update, [*angles, *errors, text])


def _gyro(view) -> Live:
    fig, (ax,) = _figure(view, 1, "turn the phone, then hold it still: do the integrated angles (raw gyro) drift?",
                         height=3.2)
    lines = _lines(ax, ["about x", "about y", "about z"], AXIS_COLORS, "angle since the start (deg)")
    text = ax.text(0.99, 0.04, "", transform=ax.transAxes, ha="right", fontsize=9)

    def update(rec):
        ago, keep = _recent(view, rec)
        angle = np.degrees(gyro.integrate(rec.gyr, rec.t))
        _show(lines, ago, keep, list(angle.T), ax)
        last = rec.t >= rec.t[-1] - 2.0
        rate = np.degrees(rec.gyr[last].mean(axis=0))
        text.set_text("mean rate over the last 2 s (the bias, if you held still): "
                      + ", ".join(f"{r:+.2f}" for r in rate) + " deg/s")

    return Live(fig, update, [*lines, text])


def _sweep(view) -> Live:
    fig = Figure(figsize=(9.0, 4.2), dpi=80)
    fig.set_layout_engine("constrained", rect=(0, 0.1, 1, 0.9))  # room below for two lines of text
    axes = list(fig.subplots(1, 3))
    fig.suptitle("turn the phone every way: the magnetometer readings (uT) fill a sphere", fontsize=10)
    pairs = [(0, 1), (1, 2), (0, 2)]
    dots = []
    for ax, (i, j) in zip(axes, pairs, strict=True):
        dots.append(ax.plot([], [], ".", ms=2, color=AXIS_COLORS[2])[0])
        ax.set_xlabel(f"m_{'xyz'[i]}")
        ax.set_ylabel(f"m_{'xyz'[j]}")
        ax.grid(alpha=0.3)
    text = fig.text(0.01, 0.01, "", fontsize=9)
    state = {"cal": None}

    def update(rec):
        m = rec.mag[np.r_[True, np.any(np.diff(rec.mag, axis=0) != 0, axis=1)]]  # the distinct (held) readings
        c = 20.0 * np.round((m.max(axis=0) + m.min(axis=0)) / 40.0)  # the middle, in steps of 20 uT
        r = _step(1.1 * float(np.max(np.abs(m - c))), floor=20.0)
        for dot, ax, (i, j) in zip(dots, axes, pairs, strict=True):
            dot.set_data(m[:, i], m[:, j])
            ax.set_xlim(c[i] - r, c[i] + r)
            ax.set_ylim(c[j] - r, c[j] + r)
        if len(m) < 10:
            text.set_text(f"{len(m)} magnetometer readings so far")
            return
        cov = coverage.coverage(m)
        problem = coverage.coverage_problem(cov, "ellipsoid")
        line = f"{len(m)} readings; coverage: {cov.summary()}.\n"
        if problem and state["cal"] is None:
            text.set_text(line + "Keep turning: the calibration is computed once the coverage is enough.")
            return
        if state["cal"] is None or view.ticks % 10 == 0:  # refit now and then, not on every redraw
            try:
                state["cal"] = magnetometer.calibrate_ellipsoid(m, check="off")
            except IMULabError as e:  # readings no ellipsoid fits yet: say so, and keep reading
                text.set_text(line + f"No calibration yet ({str(e)[:90]}...); keep turning.")
                return
        cal = state["cal"]
        spread = coverage.magnitude_spread(magnetometer.apply_calibration(m, cal))
        text.set_text(line + "Ellipsoid fit: hard iron h = [" + ", ".join(f"{v:.1f}" for v in cal.h)
                      + f"] uT; |m| spread after it {100 * spread:.1f} %")

    return Live(fig, update, [*dots, text])


def _heading(view) -> Live:
    fig, (ax,) = _figure(view, 1, "turn the phone about the vertical, then tilt it: heading from the magnetometer",
                         height=3.2)
    lines = _lines(ax, ["tilt-compensated", "not compensated"], ["tab:blue", "tab:orange"],
                   "heading (deg, -180..180]", styles=["-", "--"])
    ax.set_ylim(-180, 180)
    cal = view.calibration
    note = ("calibrated" if cal is not None else
            "UNCALIBRATED magnetometer (pass calibration= from lesson 05 for a true heading)")
    text = ax.text(0.99, 0.04, "", transform=ax.transAxes, ha="right", fontsize=9)

    def update(rec):
        ago, keep = _recent(view, rec)
        m = rec.mag if cal is None else magnetometer.apply_calibration(rec.mag, cal)
        phi, theta = tilt.tilt_exact(rec.acc)
        psi = np.degrees(heading.heading_from_body(m, phi, theta))
        flat = np.degrees(heading.heading_uncompensated(m))
        _show(lines, ago, keep, [psi, flat])
        text.set_text(f"now {psi[-1]:+.0f} deg (not compensated {flat[-1]:+.0f} deg); {note}")

    return Live(fig, update, [*lines, text])


def _complementary(view) -> Live:
    fig, axes = _figure(view, 2, f"move and tilt the phone: roll and pitch, complementary filter (tau = {TAU:g} s) "
                        "against each sensor alone")
    labels, colors = ["accelerometer only", "gyro only", "complementary"], ["0.6", "tab:red", "tab:blue"]
    rows = [_lines(ax, labels, colors, f"{name} (deg)", styles=[":", "--", "-"])
            for ax, name in zip(axes, ("roll", "pitch"), strict=True)]

    def update(rec):
        ago, keep = _recent(view, rec)
        acc_only = np.degrees(np.column_stack(tilt.tilt_exact(rec.acc)))
        gyro_only = acc_only[0] + np.degrees(gyro.integrate(rec.gyr[:, :2], rec.t))  # small-angle, from the start
        both = np.degrees(np.column_stack(fusion.tilt_linear(rec.acc, rec.gyr, rec.fs, TAU)))
        for k, (ax, lines) in enumerate(zip(axes, rows, strict=True)):
            _show(lines, ago, keep, [acc_only[:, k], gyro_only[:, k], both[:, k]], ax)

    return Live(fig, update, [line for lines in rows for line in lines])


_BUILDERS = {"tilt": _tilt, "gyro": _gyro, "sweep": _sweep, "heading": _heading, "complementary": _complementary}
