"""Lesson 08, your own recordings: what resampling costs, and the sensors' clocks."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..recordings.datasets import reference_check
from ..recordings.phyphox import read_phyphox
from ..recordings.recording import Recording
from ..recordings.timing import resample
from ..tilt import tilt_exact
from ..units import CHANNEL_NAMES, convert_units
from ..validate import IMULabError
from .answers import Answer, _deg, _fmt3, _needs_mag, _needs_reference, _segments, answer_key
from .figures import Live, _steps

if TYPE_CHECKING:
    from ipywidgets import interactive
    from matplotlib.figure import Figure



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


QUESTIONS = (("What the loader made of the recording", _q1_loader),
             ("Roll and pitch at rest", _q2_at_rest),
             ("Is the reference in the course's frame?", _q3_frame))


def key(rec: Recording) -> dict[str, Answer]:
    """Lesson 08: what the loader made of a recording, tilt at rest, and (with a reference) the frame check."""
    return answer_key(rec, QUESTIONS)
