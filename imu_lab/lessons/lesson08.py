"""Lesson 08, your own recordings: what resampling costs, and the sensors' clocks."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..recordings.datasets import reference_check
from ..recordings.phyphox import SensorSeries, align, read_phyphox
from ..recordings.recording import Recording
from ..recordings.timing import held_rate, median_rate, resample
from ..tilt import tilt_exact
from ..units import CHANNEL_NAMES, convert_units
from ..validate import IMULabError
from .answers import Answer, _deg, _fmt3, _needs_mag, _needs_reference, _segments, answer_key
from .figures import Live, _steps

if TYPE_CHECKING:
    from ipywidgets import interactive
    from matplotlib.figure import Figure

#: The simulated phone clocks of section 2: rate (Hz), first sample (s), jitter (share of a period, RMS),
#: share of samples dropped. A model of what a phone delivers (not a measured phone).
PHONE_CLOCKS = {"acc": (200.0, 0.0021, 0.05, 0.01), "gyr": (100.0, 0.0137, 0.05, 0.01),
                "mag": (50.0, 0.0093, 0.10, 0.02)}
_UNITS = {"acc": "m/s^2", "gyr": "rad/s", "mag": "µT"}


# --------------------------------------------------------------------------------------
# Sensor rates from time stamps, and one time base for all sensors
# --------------------------------------------------------------------------------------
def rate_from_timestamps(t) -> float:
    """A sensor's sample rate (Hz): one over the median interval of its time stamps ``t`` (s).

    The median, not the mean: a dropped sample leaves one interval twice as long, which moves
    the mean but not the median. The package's loaders use :func:`imu_lab.recordings.timing.median_rate`.
    """
    return median_rate(t)


def fresh_timestamps(n: int = 6, rng=None) -> list[np.ndarray]:
    """``n`` sets of a sensor's time stamps (s), drawn anew on every call (unseeded unless ``rng`` is given).

    Each: a rate between 20 and 1000 Hz, a start anywhere in the first 100 s, jitter of 1 to 10 % of a
    period (RMS, clipped so that stamps stay in order), and 2 to 6 % of the samples dropped, so that the
    mean interval is 2 to 6 % longer than the median one. An even number of stamps (an odd number of intervals).
    """
    rng = np.random.default_rng() if rng is None else rng
    out = []
    for _ in range(n):
        fs = float(rng.uniform(20.0, 1000.0))
        m = int(rng.integers(150, 400)) * 2
        k = np.arange(m)
        jit = np.clip(rng.normal(0.0, rng.uniform(0.01, 0.10), m), -0.3, 0.3)
        t = rng.uniform(0.0, 100.0) + (k + jit) / fs
        drop = rng.choice(np.arange(1, m - 1), size=int(rng.uniform(0.02, 0.06) * m), replace=False)
        t = np.delete(t, drop)
        out.append(t if t.size % 2 == 0 else t[:-1])
    return out


def phone_clocks(rec: Recording, clocks: dict | None = None, seed: int = 8) -> dict[str, SensorSeries]:
    """The recording's sensors as a phone delivers them: each on its own clock, with jitter and drops.

    SIMULATED clocks (``clocks``, default :data:`PHONE_CLOCKS`: rate, first sample, RMS jitter as a share
    of a period, share dropped): the values are read off ``rec`` at the jittered instants
    (accelerometer and gyroscope linearly, the magnetometer held). Returns ``{"acc": SensorSeries, ...}``
    as :func:`imu_lab.recordings.phyphox.read_phyphox` does for an export.
    """
    rng = np.random.default_rng(seed)
    out = {}
    for kind, (fs, first, jitter, dropped) in (clocks or PHONE_CLOCKS).items():
        x = getattr(rec, kind)
        if x is None:
            continue
        n = int((rec.t[-1] - rec.t[0] - first) * fs)
        t = rec.t[0] + first + (np.arange(n) + np.clip(rng.normal(0, jitter, n), -0.3, 0.3)) / fs
        keep = np.ones(n, dtype=bool)
        keep[rng.choice(np.arange(1, n - 1), size=int(dropped * n), replace=False)] = False
        t = t[keep]
        vals = resample(rec.t, x, t, "hold" if kind == "mag" else "linear")
        out[kind] = SensorSeries(kind, t, vals, _UNITS[kind], f"{CHANNEL_NAMES[kind]} (simulated phone clock)")
    return out


def print_rates(series: dict[str, SensorSeries]) -> None:
    """One line per sensor: its stamps, their span, the jitter of the intervals and the gaps (dropped samples).

    No rate: finding one that the gaps do not spoil is the exercise of section 5."""
    for kind, s in series.items():
        d = np.diff(s.t)
        h = float(np.median(d))
        gaps = int(np.count_nonzero(d > 1.5 * h))
        print(f"{CHANNEL_NAMES[kind]:13s} {len(s.t):6d} stamps over {s.t[-1] - s.t[0]:.2f} s: jitter "
              f"{1e3 * np.std(d[d <= 1.5 * h]):.3f} ms RMS ({100 * np.std(d[d <= 1.5 * h]) / h:.1f} % of a typical "
              f"interval), {gaps} gaps over 1.5 typical intervals (dropped samples)")


def describe_rates(rec: Recording) -> None:
    """The rates of the chosen recording itself: its time base, and how often its magnetometer really changes."""
    fs = median_rate(rec.t)
    line = f"{rec.label}: one time base at {fs:.1f} Hz"
    if rec.mag is not None:
        changes = held_rate(rec.mag, rec.t)
        line += (f"; its magnetometer reading changes {changes:.1f} times a second" if changes else
                 "; its magnetometer reading never changes") + (
            f" (its declared rate, rec.mag_rate, is {rec.mag_rate:.1f} Hz; the time base holds each reading until "
            "the next)" if rec.mag_rate else "")
    print(line + ".")


def on_one_time_base(series: dict[str, SensorSeries], fs: float | None = None):
    """The sensors of ``series`` on one timeline, as the loaders put them: :func:`imu_lab.recordings.phyphox.align`.

    Returns ``(t, acc, gyr, mag, fs, (t0, t1))`` and prints one line on what was done.
    """
    out = align(series, fs, max_gap=None)
    t, fs, (t0, t1) = out[0], out[4], out[5]
    print(f"common span {t0:.4f} to {t1:.4f} s (the latest first stamp, the earliest last one); {len(t)} samples "
          f"at {fs:.1f} Hz (the slower of accelerometer and gyroscope), t = 0 at {t0:.4f} s; accelerometer and "
          "gyroscope interpolated linearly, magnetometer held")
    return out


def resampling_cost(rec: Recording, aligned) -> None:
    """Each aligned channel against the recording's own values at the same instants (worst and median error)."""
    t, t0 = aligned[0], aligned[5][0]
    for kind, x in zip(("acc", "gyr", "mag"), aligned[1:4], strict=True):
        src = getattr(rec, kind)
        if x is None or src is None:
            continue
        ref = resample(rec.t, src, t + t0, "hold" if kind == "mag" else "linear")
        d = np.linalg.norm(x - ref, axis=1)
        unit = {"acc": "m/s^2", "gyr": "rad/s", "mag": "uT"}[kind]
        print(f"{CHANNEL_NAMES[kind]:13s} rebuilt minus the recording: worst {d.max():.3g} {unit} at t = "
              f"{t[d.argmax()]:.2f} s, median {np.median(d):.3g} {unit}")


def show_alignment(series: dict[str, SensorSeries], aligned, t_from: float = 30.0, width: float = 0.1) -> Figure:
    """Figure: each sensor's own samples (x axis) and the same channel on the common time base, in a short window."""
    import matplotlib.pyplot as plt

    t, t0 = aligned[0], aligned[5][0]
    t_from = min(t_from, max(0.0, float(t[-1]) - width))
    fig, axs = plt.subplots(1, 3, figsize=(11, 3.2))
    for ax, kind, y in zip(axs, ("acc", "gyr", "mag"), aligned[1:4], strict=True):
        if kind not in series or y is None:
            ax.set_visible(False)
            continue
        s = series[kind]
        tr = s.t - t0
        sel = (tr >= t_from - 0.02) & (tr <= t_from + width + 0.02)
        keep = (t >= t_from) & (t <= t_from + width)
        ax.plot(tr[sel], s.values[sel, 0], "o", ms=5, mfc="none", color="tab:orange",
                label=f"own samples, {s.rate:.0f} Hz")
        ax.plot(t[keep], y[keep, 0], ".-" if kind != "mag" else ".", ms=4, lw=0.8, color="tab:blue",
                label=f"time base, {aligned[4]:.0f} Hz" + (" (held)" if kind == "mag" else ""))
        ax.set(title=f"{CHANNEL_NAMES[kind]} x", xlabel="time (s)", ylabel=_UNITS[kind].replace("µ", "u"),
               xlim=(t_from, t_from + width))
        ax.legend(fontsize=7)
    fig.suptitle("simulated phone clocks, put on one time base", fontsize=10)
    fig.tight_layout()
    return fig


def slider_answers() -> None:
    """The computed answers to the slider questions of section 4 (instructor version and answer key)."""
    for f, fs in ((2.0, 50.0), (2.0, 100.0), (0.5, 50.0), (5.0, 50.0)):
        r = interpolation_error(f, fs)
        print(f"motion {f:3.1f} Hz at {fs:5.1f} Hz: linear {100 * r['linear']:6.3f} % "
              f"(bound {100 * r['linear_bound']:6.3f} %), held {100 * r['hold']:5.2f} % "
              f"(bound {100 * r['hold_bound']:5.2f} %)")
    a, b = interpolation_error(2.0, 50.0), interpolation_error(2.0, 100.0)
    print(f"(1) doubling the rate divides the linear error by {a['linear'] / b['linear']:.2f} and the held one by "
          f"{a['hold'] / b['hold']:.2f}; (2) see the 0.5 Hz and 5 Hz lines; (3) the linear error peaks where the "
          "motion bends most (its peaks), the held error where it changes fastest (its zero crossings)")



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
    return interpolation_figure(f_motion, fs_sensor).fig


def interpolation_figure(f_motion: float = 2.0, fs_sensor: float = 50.0) -> Live:
    """:func:`show_interpolation_error`'s figure, with an ``update(f_motion, fs_sensor)`` for the sliders.

    A new motion frequency rescales the time axis (the whole figure is drawn again); a new
    sensor rate moves only the curves, as long as the error stays within the error axis' range.
    """
    import matplotlib.pyplot as plt

    fig, (ax, axe) = plt.subplots(2, 1, figsize=(9, 4.6), sharex=True, height_ratios=(2, 1))
    (truth,) = ax.plot([], [], "k", lw=1.2, label="motion sin(2 pi f t)")
    (samples,) = ax.plot([], [], "o", ms=3.5, color="tab:orange", label="samples")
    (held,) = ax.plot([], [], color="tab:red", lw=0.9, label="held")
    (linear,) = ax.plot([], [], color="tab:blue", lw=0.9, label="linear")
    ax.set(ylabel="value / amplitude", ylim=(-1.1, 1.1))
    legend = ax.legend(fontsize=8, loc="upper right", ncol=2)
    title = ax.set_title(" ", fontsize=10)
    (held_e,) = axe.plot([], [], color="tab:red", lw=0.9)
    (linear_e,) = axe.plot([], [], color="tab:blue", lw=0.9)
    axe.axhline(0, color="k", lw=0.5)
    axe.set(xlabel="time (s)", ylabel="error")

    def update(f_motion, fs_sensor):
        r = interpolation_error(f_motion, fs_sensor)
        truth.set_data(r["t"], r["truth"])
        samples.set_data(r["t_s"], r["x_s"])
        held.set_data(r["t"], r["hold_fit"])
        linear.set_data(r["t"], r["linear_fit"])
        held_e.set_data(r["t"], r["hold_fit"] - r["truth"])
        linear_e.set_data(r["t"], r["linear_fit"] - r["truth"])
        ax.set_xlim(0, r["t"][-1])
        lim = _steps(1.1 * max(r["hold"], r["linear"], 1e-6))  # 1, 2, 5 x 10^k: changes only now and then
        axe.set_ylim(-lim, lim)
        legend.texts[1].set_text(f"samples at {fs_sensor:g} Hz")
        title.set_text(f"motion {f_motion:g} Hz sampled at {fs_sensor:g} Hz: worst error linear "
                       f"{100 * r['linear']:.2f} %, held {100 * r['hold']:.1f} % of the amplitude")

    update(f_motion, fs_sensor)
    fig.tight_layout()
    return Live(fig, update, moving=(truth, samples, held, linear, held_e, linear_e, legend, title))


def interpolation_explorer() -> interactive:
    """Sliders for the motion frequency and the sensor rate, drawing :func:`show_interpolation_error`."""
    from .widgets import explorer, slider

    return explorer(
        interpolation_figure,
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
        ax.set(title=f"{CHANNEL_NAMES[kind]} x", xlabel="time (s)", ylabel=unit, xlim=(t_from, t_from + width))
        ax.legend(fontsize=7)
    fig.suptitle(rec.label, fontsize=10)
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------------------
# 08 Your own recordings
# --------------------------------------------------------------------------------------
def _q1_loader(ask):
    rec = ask.rec
    listed, segs = _segments(rec)
    lines = [f"{len(rec)} samples, {rec.duration:.2f} s at {rec.fs:.1f} Hz"
             + (f", magnetometer at {rec.mag_rate:.1f} Hz (held between its samples)" if rec.mag_rate else ""),
             listed,
             f"provenance: {rec.provenance}" if rec.provenance else "provenance: (none given)"]
    return lines, {"n": len(rec), "duration_s": rec.duration, "fs_hz": rec.fs, "mag_rate_hz": rec.mag_rate,
                   "segments": segs}


def _q2_at_rest(ask):
    rest = ask.role("rest")  # as the notebook (and lesson 01) takes it: cut to where the sensor is still
    phi, theta = _deg(tilt_exact(rest.acc.mean(axis=0)))
    lines = [f"{rest.duration:.1f} s at rest: roll {phi:+.2f} deg, pitch {theta:+.2f} deg (exact form, mean "
             "reading)"]
    return lines, {"rest_s": rest.duration, "roll_deg": float(phi), "pitch_deg": float(theta)}


def _q3_frame(ask):
    _needs_reference(ask.rec)
    _needs_mag(ask.rec)
    ask.segment("rest")
    c = reference_check(ask.rec)
    lines = [f"gravity at rest in the world frame: {_fmt3(np.round(c['gravity'], 2), '+.2f')} m/s^2 "
             "(must point up)",
             f"field in the world frame: {_fmt3(np.round(c['field'], 1), '+.1f')} uT, heading "
             f"{c['heading_deg']:.1f} deg from north (must be near 0)",
             f"rows without a reference: {100 * c['nan_fraction']:.1f} %"]
    return lines, {"gravity": c["gravity"], "field_uT": c["field"], "heading_deg": c["heading_deg"],
                   "nan_pct": 100 * c["nan_fraction"]}


def _q4_rates(ask):
    rec = ask.rec
    fs = median_rate(rec.t)
    lines = [f"the recording's time base: {fs:.2f} Hz (one over the median interval of rec.t)"]
    values = {"fs_hz": fs}
    if rec.mag is not None:
        changes = held_rate(rec.mag, rec.t)
        values["mag_changes_hz"] = changes
        lines.append(f"its magnetometer changes {changes:.1f} times a second" if changes else
                     "its magnetometer never changes")
    clocks = phone_clocks(rec)
    for kind, sr in clocks.items():
        d = np.diff(sr.t)
        h = float(np.median(d))
        values[f"{kind}_median_hz"] = 1 / h
        values[f"{kind}_mean_hz"] = (len(sr.t) - 1) / (sr.t[-1] - sr.t[0])
        lines.append(f"simulated phone clock, {CHANNEL_NAMES[kind]}: median rate {1 / h:.2f} Hz, the mean interval "
                     f"gives {values[f'{kind}_mean_hz']:.2f} Hz (dropped samples lengthen it)")
    return lines, values


def _q5_sliders(ask):
    values, lines = {}, []
    for f, fs in ((2.0, 50.0), (2.0, 100.0), (0.5, 50.0), (5.0, 50.0)):
        r = interpolation_error(f, fs)
        values[f"{f:g}Hz_at_{fs:g}Hz"] = {"linear_pct": 100 * r["linear"], "hold_pct": 100 * r["hold"]}
        lines.append(f"motion {f:g} Hz sampled at {fs:g} Hz: worst linear {100 * r['linear']:.3f} %, held "
                     f"{100 * r['hold']:.2f} % of the amplitude")
    a, b = values["2Hz_at_50Hz"], values["2Hz_at_100Hz"]
    lines.append(f"doubling the rate: linear error / {a['linear_pct'] / b['linear_pct']:.2f}, held / "
                 f"{a['hold_pct'] / b['hold_pct']:.2f} (the bounds: / 4 and / 2); linear error largest at the "
                 "motion's peaks, held error at its zero crossings")
    return lines, values


QUESTIONS = (("What the loader made of the recording", _q1_loader),
             ("Roll and pitch at rest", _q2_at_rest),
             ("Is the reference in the course's frame?", _q3_frame),
             ("Sample rates from time stamps", _q4_rates),
             ("How fast must a sensor be? (the sliders)", _q5_sliders))


def key(rec: Recording) -> dict[str, Answer]:
    """Lesson 08: what the loader made of a recording, tilt at rest, (with a reference) the frame check, the
    rates from time stamps, and the slider questions."""
    return answer_key(rec, QUESTIONS)
