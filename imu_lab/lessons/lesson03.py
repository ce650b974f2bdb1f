"""Lesson 03, the filter's bandwidth: the cut-off study on a recording, its slider, Bode comparisons and spectra."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import control as ct
import matplotlib.pyplot as plt
import numpy as np
from scipy import signal

from .. import filters, frequency
from ..filters import (
    _fs,
    _num,
    _nyquist,
    _plain,
    _positive,
    _signal,
    apply,
    apply_zero_phase_acausal,
    discretize,
    lowpass,
)
from ..frequency import bandwidth, group_delay, measured_delay, noise_gain, phase, wn_for_bandwidth
from ..recordings.recording import Recording
from ..validate import IMULabError, finite, numbers
from .answers import Answer, answer_key
from .figures import Live

if TYPE_CHECKING:
    import ipywidgets as widgets
    from matplotlib.figure import Figure

#: The range of cutoffs the hardware lab explores, rad/s.
LAB_WN_RANGE = (10.0, 200.0)


def spectrum(x, fs: float, nperseg: int = 512) -> tuple[np.ndarray, np.ndarray]:
    """One-sided power spectral density by Welch's method: ``(f in Hz, P in unit^2/Hz)``.

    For white noise of std ``sigma`` per sample the level is ``2 sigma^2 / fs``.
    ``x`` (N,) or (N, 3): one column of P per axis.
    """
    x = _signal(x)
    fs = _fs(fs)
    if isinstance(nperseg, bool) or not isinstance(nperseg, int | np.integer) or nperseg < 8:
        raise IMULabError("nperseg must be a whole number of samples per Welch segment, 8 or more; "
                          f"got {_plain(nperseg)!r}")
    if x.shape[0] < 8:
        raise IMULabError(f"a spectrum needs at least 8 samples; got {x.shape[0]}. Pass a longer stretch")
    n = int(min(nperseg, x.shape[0]))  # a shorter signal makes one segment of itself
    return signal.welch(x, fs=fs, nperseg=n, axis=0)


def band_edge(f, p_signal, p_noise, factor: float = 2.0) -> float:
    """Where a signal's spectrum first sinks into the noise floor (same unit as ``f``).

    The floor is the mean of ``p_noise`` over frequency, DC left out (a white noise has a
    flat PSD, and its mean is unbiased however short the rest segment). The edge is the first
    frequency above DC at which ``p_signal`` falls below ``factor`` times the floor: with
    ``factor = 2`` the motion's own power there equals the noise's. Raises
    :class:`IMULabError` when there is no such edge (the signal stays above the floor up to
    the highest frequency, or is below it from the lowest), rather than guess one.
    """
    f = finite(numbers(f, "f"), "f")
    ps = finite(numbers(p_signal, "p_signal"), "p_signal")
    pn = finite(numbers(p_noise, "p_noise"), "p_noise")
    if ps.ndim != 1 or ps.shape != f.shape or pn.shape != f.shape or f.size < 3:
        raise IMULabError(f"f, p_signal and p_noise must be 1-D and alike (one axis, 3 or more frequencies); got "
                          f"{f.shape}, {ps.shape}, {pn.shape}")
    factor = _positive(factor, "factor", "times the noise floor", "2 puts the edge where signal and noise are equal")
    floor = float(np.mean(pn[1:]))
    if not floor > 0:
        raise IMULabError("the noise spectrum is zero; pass the PSD of a recording at rest")
    below = np.flatnonzero(ps[1:] < factor * floor) + 1  # skip DC, where a bias dominates
    if below.size == 0:
        raise IMULabError(f"no band edge: the signal stays above {factor:g} times the noise floor up to the highest "
                          f"frequency, {f[-1]:.3g}; sample faster, or check that the noise segment is at rest")
    if below[0] == 1:
        raise IMULabError(f"no band edge: the signal is already below {factor:g} times the noise floor at the lowest "
                          f"frequency, {f[1]:.3g}; is the motion segment moving? Or pass a longer segment")
    return float(f[below[0]])


AXES = ("p (roll rate)", "q (pitch rate)", "r (yaw rate)")


_PLAIN = plt.FuncFormatter(lambda v, _: f"{v:g}")


@dataclass(frozen=True)
class LessonData:
    """One gyro axis of a recording and what the lessons need from it, prepared once.

    Slices index the full timeline ``t``: ``motion`` and ``rest`` are the two segments
    (``rest`` without its first ``settle_s`` seconds, while a filter settles),
    ``window`` the stretch of motion shown in the time plots (centred where the rate
    changes fastest), ``rest_window`` one second of rest for the noise plot.
    """

    label: str
    fs: float  # Hz
    axis: int
    t: np.ndarray  # (N,) s
    gyr: np.ndarray  # (N,) rad/s, measured
    true_gyr: np.ndarray | None  # (N,) rad/s, if the recording has a truth
    true_alpha: np.ndarray | None  # (N,) rad/s^2
    motion: slice
    rest: slice
    window: slice
    rest_window: slice
    noise_std: float  # std of the measured rate over ``rest``, rad/s
    omega: np.ndarray  # frequency grid of the Bode plots, rad/s, up to just below Nyquist
    simulated: bool = True  # the recording is simulated: its truth is exact
    true_std_rest: float | None = None  # std of the truth over ``rest`` (0 for an exact truth), rad/s

    @property
    def nyquist(self) -> float:
        """Nyquist frequency, rad/s."""
        return _nyquist(1.0 / self.fs)


def _span(rec: Recording, name: str, role: str) -> tuple[float, float]:
    if not isinstance(rec, Recording):
        raise IMULabError(f"rec must be a Recording (imu_lab.course_recording() or a loader's result); got "
                          f"{type(rec).__name__}")
    if name not in rec.segments:
        raise IMULabError(f"recording {rec.name!r} has no segment {name!r} to use as the {role} segment; it has: "
                          + (", ".join(rec.segments) or "none") + f". Pass {role}=... with one of them")
    return rec.segments[name]


def _slice(t: np.ndarray, t0: float, t1: float) -> slice:
    i0, i1 = np.searchsorted(t, [t0, t1], side="left")
    return slice(int(i0), int(max(i1, i0 + 2)))


def prepare(rec: Recording, motion: str = "figure8", rest: str = "rest", axis: int = 0, window_s: float = 1.0,
            settle_s: float = 2.0, n_omega: int = 300) -> LessonData:
    """Take gyro axis ``axis`` (0, 1, 2 = p, q, r) of ``rec`` and prepare it for the lessons.

    ``motion`` and ``rest`` name segments of ``rec``; ``window_s`` is the length (s) of the
    time plots; ``settle_s`` the start of the rest segment left out of noise figures.
    """
    if axis not in (0, 1, 2):
        raise IMULabError(f"axis must be 0, 1 or 2 (p, q, r); got {_plain(axis)!r}")
    if isinstance(rec, Recording) and rec.gyr is None:
        raise IMULabError(f"recording {rec.name!r} has no gyroscope (rec.gyr is None); lessons 03 and 04 filter "
                          "its rates: load a recording with one (lesson03.with_gyro(rec, part) says so and falls "
                          "back to the simulated session)")
    m0, m1 = _span(rec, motion, "motion")
    r0, r1 = _span(rec, rest, "rest")
    if r1 - r0 < settle_s + 2.0:
        raise IMULabError(f"the rest segment {rest!r} lasts {r1 - r0:.1f} s; it needs at least settle_s + 2 s")
    t, fs = rec.t, rec.fs
    gyr = rec.gyr[:, axis].copy()
    mot = _slice(t, m0, m1)
    half = int(round(window_s * fs / 2))
    if mot.stop - mot.start <= 2 * half + 2:
        raise IMULabError(f"the motion segment {motion!r} is shorter than window_s = {window_s} s; shorten the window")
    smooth = apply_zero_phase_acausal(discretize(lowpass(20.0), fs), gyr[mot])  # only to find the steepest part
    c = mot.start + half + int(np.argmax(np.abs(np.diff(smooth))[half:-half - 1]))
    rst = _slice(t, r0 + settle_s, r1)
    has_truth = "true_gyr" in rec.extras
    return LessonData(
        label=rec.label, fs=fs, axis=axis, t=t, gyr=gyr,
        true_gyr=rec.extras["true_gyr"][:, axis].copy() if has_truth else None,
        true_alpha=true_angular_acceleration(rec)[:, axis] if has_truth else None,
        motion=mot, rest=rst, window=slice(c - half, c + half),
        rest_window=slice(rst.start, min(rst.stop, rst.start + int(round(fs)))),
        noise_std=float(np.std(gyr[rst])), omega=np.geomspace(1.0, 0.995 * _nyquist(1.0 / fs), n_omega),
        simulated=bool(rec.simulated),
        true_std_rest=float(np.nanstd(rec.extras["true_gyr"][rst, axis])) if has_truth else None,
    )


def _mag_phase_deg(sys, omega) -> tuple[np.ndarray, np.ndarray]:
    r = ct.frequency_response(sys, omega)
    return 20 * np.log10(np.maximum(r.magnitude, 1e-15)), np.degrees(r.phase)


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def _log_axis(ax) -> None:
    ax.set_xscale("log")
    ax.xaxis.set_major_locator(plt.FixedLocator([1, 10, 100]))
    ax.xaxis.set_major_formatter(_PLAIN)
    ax.xaxis.set_minor_locator(plt.NullLocator())
    ax.grid(True, lw=0.4)


def cutoff_study(data: LessonData, wn: float = 50.0, zeta: float = 1.0, method: str = "tustin") -> dict:
    """Everything lesson 03 shows for one cutoff: bandwidths, delays, noise, and the curves.

    Numbers: ``bandwidth`` (continuous) and ``bandwidth_discrete`` (rad/s, -3 dB);
    ``delay_theory`` = ``2 zeta / wn``, ``delay_discrete`` (group delay of the discrete
    filter at 0) and ``delay_measured`` (least-squares shift of filtered against measured over
    the motion segment, :func:`measured_delay`, searched up to 3 times ``2 zeta / wn``), in s;
    ``noise_raw`` and ``noise_filtered`` (std at rest, rad/s),
    ``noise_ratio`` (their ratio) and ``noise_gain`` (the same from the filter alone);
    ``rms_error`` (filtered against the truth over the motion, rad/s) when there is a truth.
    """
    _lesson_data(data, "cutoff_study")
    H = lowpass(wn, zeta)
    Hd = discretize(H, data.fs, method)
    y = apply(Hd, data.gyr)
    mag_c, ph_c = _mag_phase_deg(H, data.omega)
    mag_d, ph_d = _mag_phase_deg(Hd, data.omega)
    bw_d = bandwidth(Hd)
    noise_f = float(np.std(y[data.rest]))
    out = {
        "wn": float(wn), "zeta": float(zeta), "method": method, "H": H, "Hd": Hd,
        "bandwidth": bandwidth(H), "bandwidth_discrete": bw_d, "phase_at_bandwidth": float(np.degrees(phase(Hd, bw_d))),
        "delay_theory": 2.0 * float(zeta) / float(wn), "delay_discrete": group_delay(Hd, 0.0),
        "delay_measured": _delay_on_motion(data, y, wn, zeta),
        "noise_raw": data.noise_std, "noise_filtered": noise_f, "noise_ratio": noise_f / data.noise_std,
        "noise_gain": noise_gain(Hd),
        "omega": data.omega, "mag_c": mag_c, "phase_c": ph_c, "mag_d": mag_d, "phase_d": ph_d,
        "t": data.t[data.window], "raw": data.gyr[data.window], "filtered": y[data.window],
        "truth": None if data.true_gyr is None else data.true_gyr[data.window],
    }
    if data.true_gyr is not None:
        out["rms_error"] = _rms((y - data.true_gyr)[data.motion])
    return out


def _delay_on_motion(data: LessonData, y: np.ndarray, wn: float, zeta: float) -> float:
    """The measured delay of the filtered ``y`` over the motion segment, searched to 3 times ``2 zeta / wn``.

    The search reaches at least 0.5 s and at most a quarter of the motion segment; a delay
    that does not fit twice into that is refused with advice (raise ``wn``).
    """
    x, ym = data.gyr[data.motion], y[data.motion]
    tau = 2.0 * float(zeta) / float(wn)
    lag = min(max(0.5, 3.0 * tau), x.size / (4.0 * data.fs))
    problem = None
    if lag < 2.0 * tau:
        problem = f"a quarter of the {_num(x.size / data.fs)} s motion segment, {_num(lag)} s, is too short to search"
    else:
        try:
            return measured_delay(x, ym, data.fs, max_lag_s=lag)
        except IMULabError as err:
            if "edge of the search" not in str(err):
                raise
            problem = f"the best match lies at the edge of the {_num(lag)} s searched"
    raise IMULabError(
        f"the delay of the filtered rate cannot be measured: wn = {_num(float(wn))} rad/s delays it by about "
        f"2 zeta/wn = {_num(tau)} s, and {problem}. Raise wn (the lab's range is {LAB_WN_RANGE[0]:g} to "
        f"{LAB_WN_RANGE[1]:g} rad/s) or prepare a longer motion segment"
    )


def _color_key(fig, label: str, entries, y: float = 0.975) -> None:
    """A one-line key above the panels: the recording's label, then each entry in its line's colour.

    Plain texts at fixed places, instead of a legend (a legend costs a quarter of a redraw).
    """
    fig.text(0.01, y, label, ha="left", va="top", fontsize=9)
    char = 0.065 / fig.get_figwidth()  # about one character of 9 pt text, as a fraction of the width
    x = 0.3
    if 0.01 + (len(label) + 2) * char > x:  # a long label (a real recording's name and credit): the key goes below it
        step = 0.2 / fig.get_figheight()  # one line of 9 pt text, as a fraction of the height
        y -= step
        for ax in fig.axes:  # make room for the second line
            pos = ax.get_position()
            ax.set_position([pos.x0, pos.y0, pos.width, pos.height - step])
    for text, color in entries:
        fig.text(x, y, text, color=color, ha="left", va="top", fontsize=9)
        x += (len(text) + 4) * char


def _lean_time_axis(ax) -> None:
    ax.xaxis.set_major_locator(plt.MaxNLocator(4))
    ax.yaxis.set_major_locator(plt.MaxNLocator(4))


def show_cutoff(data: LessonData, wn: float = 50.0, zeta: float = 1.0, method: str = "tustin",
                with_phase: bool = True) -> Figure:
    """Lesson 03's figure: Bode plot of H (continuous and discrete) with the -3 dB point, and the
    filtered gyro while moving, with its delay; the noise left at rest is in the title.

    ``with_phase=False`` leaves out the phase panel (the phase at the bandwidth stays in the
    title): a lighter figure, for the slider.
    """
    _lesson_data(data, "show_cutoff")
    return cutoff_figure(data, wn, zeta, method, with_phase).fig


def cutoff_figure(data: LessonData, wn: float = 50.0, zeta: float = 1.0, method: str = "tustin",
                  with_phase: bool = True) -> Live:
    """:func:`show_cutoff`'s figure, with an ``update(wn, zeta)`` for the sliders."""
    fig = plt.figure(figsize=(10, 4.4))
    gs = fig.add_gridspec(2, 2, left=0.07, right=0.985, bottom=0.11, top=0.83, wspace=0.2, hspace=0.12)
    axm = fig.add_subplot(gs[0, 0] if with_phase else gs[:, 0])
    axp = fig.add_subplot(gs[1, 0], sharex=axm) if with_phase else None
    axt = fig.add_subplot(gs[:, 1])
    moving = []
    bw_lines = []
    for ax in (axm, axp) if with_phase else (axm,):
        _log_axis(ax)
        ax.axvline(data.nyquist, color="k", lw=0.8, ls=":")
        bw_lines.append(ax.axvline(1.0, color="tab:red", lw=0.6))
    w = data.omega
    mag = axm.plot(w, w * 0, color="tab:blue") + axm.plot(w, w * 0, "--", color="tab:orange")
    mag += axm.plot([1.0], [-3.0103], "o", color="tab:red", ms=5)
    axm.set_xlim(w[0], w[-1])
    axm.set_ylim(-60, 6)
    axm.set_yticks([-60, -40, -20, 0])
    axm.set_ylabel("magnitude (dB)")
    head = axm.set_title(" ", fontsize=9, y=1.0)
    moving += bw_lines + mag + [head]
    if with_phase:
        axm.tick_params(labelbottom=False)
        ph = axp.plot(w, w * 0, color="tab:blue") + axp.plot(w, w * 0, "--", color="tab:orange")
        ph += axp.plot([1.0], [0.0], "o", color="tab:red", ms=5)
        axp.set_ylim(-200, 10)
        axp.set_yticks([-180, -90, 0])
        axp.set_ylabel("phase (deg)")
        moving += ph
    (axp if with_phase else axm).set_xlabel("frequency (rad/s)")
    t, raw = data.t[data.window], data.gyr[data.window]
    axt.plot(t, raw, color="0.72", lw=3.2, solid_capstyle="butt")  # wide, so the truth cannot hide it
    truth = None if data.true_gyr is None else data.true_gyr[data.window]
    lt = axt.plot(t, truth, "k--", lw=0.9) if truth is not None else []
    (filtered,) = axt.plot(t, raw, color="tab:orange", lw=1.4)
    arrow = axt.annotate("", xy=(t[0], 0.0), xytext=(t[0], 0.0),
                         arrowprops={"arrowstyle": "->", "color": "tab:red", "lw": 1.8, "shrinkA": 0, "shrinkB": 0})
    tail = axt.set_title(" ", fontsize=9, y=1.0)
    moving += [filtered, arrow, tail]
    axt.set_ylabel(f"{AXES[data.axis]} (rad/s)")
    axt.set_xlabel("time (s)")
    _lean_time_axis(axt)
    entries = [("── H(s)", "tab:blue"), (f"- - H(z), {method}", "tab:orange"), ("━━ measured (wide grey)", "0.55"),
               ("- - truth", "k"), ("── filtered", "tab:orange")]
    _color_key(fig, data.label, entries if lt else entries[:3] + entries[4:])

    def update(wn, zeta):
        res = cutoff_study(data, wn, zeta, method)
        bw = res["bandwidth_discrete"]
        for line in bw_lines:
            line.set_xdata([bw, bw])
        mag[0].set_ydata(res["mag_c"])
        mag[1].set_ydata(res["mag_d"])
        mag[2].set_xdata([bw])
        head.set_text(f"wn = {wn:g} rad/s, zeta = {zeta:g}: -3 dB at {bw:.1f} rad/s (red)\n"
                      f"phase there {res['phase_at_bandwidth']:.0f} deg; Nyquist {data.nyquist:.0f} rad/s dotted")
        if with_phase:
            ph[0].set_ydata(res["phase_c"])
            ph[1].set_ydata(res["phase_d"])
            ph[2].set_data([bw], [res["phase_at_bandwidth"]])
        y, tau = res["filtered"], res["delay_measured"]
        filtered.set_ydata(y)
        c = t.size // 2
        k = min(t.size - 1, c + int(round(tau * data.fs)))
        arrow.xy = (t[k], y[k])
        arrow.set_position((t[c], y[k]))
        tail.set_text(f"moving: delay {1e3 * tau:.1f} ms (red arrow), 2 zeta/wn = {1e3 * res['delay_theory']:.1f} ms\n"
                      f"at rest: noise {1e3 * res['noise_filtered']:.2f} of {1e3 * res['noise_raw']:.2f} mrad/s "
                      f"({100 * res['noise_ratio']:.0f} % left)")

    update(wn, zeta)
    return Live(fig, update, moving=moving)


def cutoff_explorer(data: LessonData) -> widgets.interactive:
    """Sliders for wn (over the lab's range) and zeta, redrawing :func:`show_cutoff`.

    The slider's figure leaves out the phase panel (the phase at the -3 dB point stays in
    its title): one panel less to draw on every move.
    """
    _lesson_data(data, "cutoff_explorer")
    from .widgets import explorer, slider

    return explorer(
        lambda wn, zeta: cutoff_figure(data, wn, zeta, with_phase=False),
        wn=slider(50.0, LAB_WN_RANGE[0], LAB_WN_RANGE[1], 5.0, "wn", "rad/s"),
        zeta=slider(1.0, 0.4, 2.0, 0.05, "zeta"),
    )


def bode_compare(
    wn: float = 200.0, fs: float = 200.0, zeta: float = 1.0, prewarp: float | None = None
) -> ct.ControlPlot:
    """Bode plot (python-control) of ``H``: continuous, Tustin (prewarped too, if given) and ZOH, up to Nyquist.

    Returns the ``ControlPlot``; assign it (``_ = bode_compare()``) in a notebook.
    """
    H = lowpass(wn, zeta)
    systems = [H, discretize(H, fs, "tustin"), discretize(H, fs, "zoh")]
    labels = ["continuous", "Tustin", "ZOH"]
    if prewarp is not None:
        systems.insert(2, discretize(H, fs, "tustin", prewarp=prewarp))
        labels.insert(2, f"Tustin, prewarped at {prewarp:.1f} rad/s")
    omega = np.geomspace(1.0, 0.995 * _nyquist(1.0 / fs), 400)
    fig, axs = plt.subplots(2, 1, figsize=(7.5, 5.2), sharex=True)
    cplt = ct.bode_plot(systems, omega=omega, dB=True, label=labels, ax=axs[:, None], legend_loc="lower left")
    axs[0].set_ylim(-40, 5)
    axs[0].axhline(-3.0103, color="0.5", lw=0.6, ls="--")
    for ax in axs:  # python-control marks Nyquist once per discrete system, in its colour: one black line instead
        for line in ax.get_lines():
            if line.get_label().startswith("_nyq"):
                line.set(color="k", ls=":", lw=0.9)
    cplt.set_plot_title(f"H(s), wn = {wn:g} rad/s, at fs = {fs:g} Hz (Nyquist {np.pi * fs:.0f} rad/s: black dotted; "
                        "-3 dB: grey dashed)")
    return cplt


def tradeoff(data: LessonData, wn_values, zeta: float = 1.0, method: str = "tustin") -> dict:
    """Delay against residual noise over ``wn_values`` (rad/s), from the filter and measured.

    Arrays: ``wn``; ``delay`` (group delay of the discrete filter at 0, s) and
    ``delay_measured`` (least-squares shift on the motion segment, s); ``noise_gain``
    (:func:`noise_gain`) and ``noise_ratio`` (filtered over raw std at rest).
    """
    _lesson_data(data, "tradeoff")
    wn_values = np.asarray(wn_values, dtype=float)
    out = {k: np.empty(wn_values.size) for k in ("delay", "delay_measured", "noise_gain", "noise_ratio")}
    for i, wn in enumerate(wn_values):
        Hd = discretize(lowpass(wn, zeta), data.fs, method)
        y = apply(Hd, data.gyr)
        out["delay"][i] = group_delay(Hd, 0.0)
        out["delay_measured"][i] = _delay_on_motion(data, y, wn, zeta)
        out["noise_gain"][i] = noise_gain(Hd)
        out["noise_ratio"][i] = np.std(y[data.rest]) / data.noise_std
    out["wn"] = wn_values
    return out


def plot_tradeoff(res: dict, fs: float, label: str = "", mark=(10, 20, 50, 100, 200)) -> Figure:
    """Residual noise (% of raw) against delay (ms), one point per wn, with the curve ``r^2 tau = 1/(2 fs)``."""
    fig, ax = plt.subplots(figsize=(6.8, 4.2))
    d = 1e3 * res["delay"]
    ax.plot(d, 100 * res["noise_gain"], "-", color="tab:blue", label="from the filter (noise_gain)")
    ax.plot(1e3 * res["delay_measured"], 100 * res["noise_ratio"], "o", ms=4, color="tab:orange",
            label="measured on the recording")
    tau = np.linspace(d.min(), d.max(), 200) / 1e3
    ax.plot(1e3 * tau, 100 * np.sqrt(1 / (2 * fs * tau)), ":", color="k", label="r^2 tau = 1/(2 fs)")
    for wn in mark:
        i = int(np.argmin(np.abs(res["wn"] - wn)))
        ax.annotate(f"wn = {res['wn'][i]:g}", (d[i], 100 * res["noise_gain"][i]), textcoords="offset points",
                    xytext=(6, 4), fontsize=8)
    ax.set_xlabel("delay at low frequency (ms)")
    ax.set_ylabel("residual noise (% of raw)")
    ax.set_title("lower wn: less noise, more delay" + (f"\n{label}" if label else ""), fontsize=9, y=1.0)
    ax.legend(fontsize=8)
    ax.grid(True, lw=0.4)
    fig.tight_layout()
    return fig


def cutoff_from_spectrum(data: LessonData, factor: float = 2.0, nperseg: int = 1024, zeta: float = 1.0) -> dict:
    """Choose a cutoff as a lab would: where the motion's spectrum sinks into the noise floor.

    Welch PSDs of the measured rate while moving and at rest; the band edge is
    :func:`band_edge`; the suggested ``wn`` puts the filter's -3 dB bandwidth there.
    Returns ``f`` (Hz), ``p_motion``, ``p_rest`` ((rad/s)^2/Hz), ``floor`` (the noise
    floor), ``edge_hz``, ``edge`` (rad/s) and ``wn`` (rad/s). Both spectra use Welch segments
    of ``nperseg`` samples, or of the shorter stretch's length if that is shorter, so that they
    share one frequency grid.

    A real fast motion (or an impact) can keep the spectrum above ``factor`` times the floor
    all the way to Nyquist: then there is no band edge, and ``edge_hz``, ``edge`` and ``wn``
    are None, ``no_edge`` says why (``"above"``: above the floor up to Nyquist; ``"below"``:
    below it from the lowest frequency), and ``lowest_ratio`` / ``lowest_ratio_hz`` give the
    smallest ratio of the motion's PSD to the floor and where it is (:func:`say_band_edge`
    prints it in words).
    """
    _lesson_data(data, "cutoff_from_spectrum")
    moving, still = data.gyr[data.motion], data.gyr[data.rest]
    n = min(nperseg, moving.shape[0], still.shape[0]) if isinstance(nperseg, int | np.integer) else nperseg
    f, pm = spectrum(moving, data.fs, n)
    _, pr = spectrum(still, data.fs, n)
    floor = float(np.mean(pr[1:]))
    out = {"f": f, "p_motion": pm, "p_rest": pr, "floor": floor, "factor": factor, "fs": data.fs, "zeta": zeta,
           "nyquist_hz": data.fs / 2.0, "edge_hz": None, "edge": None, "wn": None, "no_edge": None}
    if floor > 0:
        ratio = pm[1:] / floor
        k = int(np.argmin(ratio))
        out.update(lowest_ratio=float(ratio[k]), lowest_ratio_hz=float(f[1:][k]))
    try:
        edge = band_edge(f, pm, pr, factor)
    except IMULabError as err:
        if "no band edge" not in str(err):
            raise
        out["no_edge"] = "above" if "stays above" in str(err) else "below"
        return out
    out.update(edge_hz=edge, edge=2 * np.pi * edge, wn=wn_for_bandwidth(2 * np.pi * edge, zeta))
    return out


def say_band_edge(spec: dict) -> None:
    """Print what :func:`cutoff_from_spectrum` found: the band edge and the ``wn`` it asks for, or why there is none."""
    factor = spec["factor"]
    if spec["edge"] is not None:
        wn = spec["wn"]
        beyond = (f"; that is above the lab's range of {LAB_WN_RANGE[0]:g} to {LAB_WN_RANGE[1]:g} rad/s"
                  if wn > LAB_WN_RANGE[1] else "")
        print(f"band edge {spec['edge']:.1f} rad/s ({spec['edge_hz']:.2f} Hz) -> wn = {wn:.1f} rad/s "
              f"(its -3 dB bandwidth {frequency.bandwidth_theory(wn, spec['zeta']):.1f} rad/s at the edge), "
              f"delay {1e3 * 2 * spec['zeta'] / wn:.0f} ms{beyond}")
        return
    nyq = spec["nyquist_hz"]
    if spec["no_edge"] == "above":
        print(f"no band edge below Nyquist on this recording: the motion's spectrum stays above {factor:g} times the "
              f"noise floor up to {nyq:.1f} Hz ({2 * np.pi * nyq:.0f} rad/s), the highest frequency a gyro sampled at "
              f"{spec['fs']:.1f} Hz can hold (it comes closest at {spec['lowest_ratio_hz']:.1f} Hz, still "
              f"{spec['lowest_ratio']:.1f} times the floor).")
        print("So at every frequency this gyro records, the moving rate holds more than the noise at rest (fast "
              "turns, jolts, impacts, vibration): a low-pass removes that together with the noise, the spectrum asks "
              "for no cut-off, and wn must come from the delay budget (lesson 03, section 4), or the rate is better "
              "left unfiltered.")
    else:
        print(f"no band edge: the motion's spectrum is already below {factor:g} times the noise floor at the lowest "
              f"frequency, so this gyro axis hardly moves in the motion segment; choose a segment in which it turns.")


def show_spectra(data: LessonData, factor: float = 2.0, nperseg: int = 1024, zeta: float = 1.0) -> Figure:
    """The measured rate's PSD while moving and at rest, per Hz against frequency in Hz, with the band edge.

    Units agree: a PSD per Hz on a Hz axis. The shaded band is where the -3 dB bandwidths of the
    lab's range of ``wn`` lie (``bandwidth_theory(wn, zeta)``, 0.644 ``wn`` for ``zeta = 1``), so the
    band edge is compared with the filter's -3 dB point, not with ``wn``; the suggested ``wn`` is marked
    too (``wn / 2 pi`` Hz), above the edge.
    """
    _lesson_data(data, "show_spectra")
    res = cutoff_from_spectrum(data, factor, nperseg, zeta)
    f = res["f"]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.loglog(f[1:], res["p_motion"][1:], color="tab:blue", lw=1, label="moving (motion segment)")
    ax.loglog(f[1:], res["p_rest"][1:], color="0.5", lw=1, label="at rest: the noise floor")
    ax.axhline(factor * res["floor"], color="k", lw=0.8, ls=":", label=f"{factor:g} x the noise floor")
    if res["edge"] is not None:
        ax.axvline(res["edge_hz"], color="tab:red", lw=1, ls="--",
                   label=f"band edge {res['edge_hz']:.2f} Hz = the -3 dB point of the suggested filter")
        if res["wn"] / (2 * np.pi) < f[-1]:
            ax.axvline(res["wn"] / (2 * np.pi), color="tab:red", lw=0.8, ls=":",
                       label=f"its wn = {res['wn']:.1f} rad/s = {res['wn'] / (2 * np.pi):.2f} Hz")
    else:
        ax.axvline(f[-1], color="tab:red", lw=1, ls="--", label=f"Nyquist {f[-1]:.1f} Hz: no band edge below it")
    lo, hi = (frequency.bandwidth_theory(w, zeta) / (2 * np.pi) for w in LAB_WN_RANGE)
    ax.axvspan(lo, hi, color="0.92", zorder=0, label=f"-3 dB points of the lab's wn = {LAB_WN_RANGE[0]:g} to "
               f"{LAB_WN_RANGE[1]:g} rad/s")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(f"PSD of {AXES[data.axis].split()[0]} ((rad/s)^2/Hz)")
    ax.set_title(data.label, fontsize=9, y=1.0)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def with_gyro(rec: Recording, part, lesson: str = "03", motion: str = "still 5 s, then quick wrist twists "
              "about one axis, still again") -> tuple[Recording, object]:
    """:func:`imu_lab.lessons.parts.with_gyro` for lessons 03 and 04 (``lesson``), which filter the gyro's rates."""
    from .parts import with_gyro as fall_back

    return fall_back(rec, part, lesson, motion)


def choose(rec: Recording, lesson: str = "03") -> tuple[Recording, object]:
    """Lesson 03's one line: :func:`imu_lab.lessons.choose`, then :func:`with_gyro` (a recording without a
    gyroscope says so, naming ``lesson``, and the simulated session stands in)."""
    return with_gyro(*choose_parts(rec), lesson=lesson)


def choose_parts(rec: Recording) -> tuple[Recording, object]:
    """:func:`imu_lab.lessons.parts.choose` (imported late: the lessons package imports this module)."""
    from .parts import choose as chosen

    return chosen(rec)


def roll_rate(rec: Recording, part) -> LessonData:
    """The roll rate p of ``rec`` at rest and while moving (:func:`prepare` on ``part``'s rest and sweep)."""
    return prepare(rec, motion=part.sweep, rest=part.rest, axis=0)


def say_delay_gap(trade: dict, zeta: float = 1.0, tol: float = 0.2) -> None:
    """Print why, when the lag measured on the motion falls short of the delay at low frequency by more than ``tol``.

    ``2 zeta / wn`` is the group delay well below ``wn``; it falls with frequency (``frequency.group_delay_theory``),
    so on a motion with content near ``wn`` the least-squares lag is the delay at the motion's frequencies.
    For the wn of the largest gap, the frequency at which the filter's delay equals the measured lag. Nothing
    when they agree (as on the simulated session's slow figure-8).
    """
    low, lag = np.asarray(trade["delay"], dtype=float), np.asarray(trade["delay_measured"], dtype=float)
    short = np.where(np.isfinite(lag) & (lag > 0), 1.0 - lag / low, 0.0)
    if not short.max() > tol:
        return
    i = int(np.argmax(short))
    wn = float(trade["wn"][i])
    grid = np.linspace(0.0, 3.0 * wn, 3001)
    tau = frequency.group_delay_theory(wn, zeta, grid)
    w = float(grid[np.argmax(tau <= lag[i])]) if np.any(tau <= lag[i]) else float("nan")
    gaps = [f"wn {trade['wn'][j]:g}: {1e3 * lag[j]:.1f} against {1e3 * low[j]:.1f} ms"
            for j in np.flatnonzero(short > tol)[:3]]
    print(f"The measured lag falls short of the delay at low frequency ({'; '.join(gaps)}): 2 zeta/wn is the delay "
          f"well below wn, and the group delay falls with frequency. This motion is not low-frequency: the filter "
          f"with wn {wn:g} rad/s delays by {1e3 * lag[i]:.1f} ms at {w:.1f} rad/s ({w / (2 * np.pi):.1f} Hz), so the "
          "measured lag is the delay at the motion's frequencies, and it is the one that counts on this motion.")


def say_noise_left(data: LessonData, trade: dict, tol: float = 0.15) -> None:
    """Print why, when the noise left measured at rest departs from the filter's figure by more than ``tol``.

    The filter's figure (:func:`noise_gain`) holds for white noise; a real gyro's rest can hold
    tones (a vibration, a fan) or slow wander. Prints nothing when they agree.
    """
    _lesson_data(data, "say_noise_left")
    off = np.abs(trade["noise_ratio"] / trade["noise_gain"] - 1.0)
    if not off.max() > tol:
        return
    f, p = spectrum(data.gyr[data.rest], data.fs, min(1024, data.rest.stop - data.rest.start))
    floor = float(np.mean(p[1:]))
    k = int(np.argmax(p[1:])) + 1
    print(f"On this recording the noise left measured at rest departs from the filter's figure by up to "
          f"{100 * off.max():.0f} % (at wn {trade['wn'][int(np.argmax(off))]:g} rad/s): its rest noise is not white "
          f"(its spectrum peaks at {p[k] / floor:.1f} times its mean level, at {f[k]:.1f} Hz), and the filter's "
          "figure assumes white noise.")


def motion_words(part) -> str:
    """How the lesson's cells name the motion segment: the figure-8 of the course session, else the segment used."""
    return "the figure-8" if getattr(part, "scripted", False) else f"the motion (segment {part.sweep!r})"


def about_truth(data: LessonData, derivative: bool = False) -> None:
    """On a recording whose truth is derived from motion capture, print how exact that truth is (nothing if simulated).

    The scatter of the derived rate (or, with ``derivative``, of its derivative) over the rest, where
    the true rate is zero, against the gyro's own noise there (or the filtered derivative's at wn 80).
    """
    _lesson_data(data, "about_truth")
    if data.simulated or data.true_gyr is None:
        return
    src = "the body rate derived from the optical reference (smoothed at 20 Hz)"
    if not derivative:
        ref, own = data.true_std_rest, data.noise_std
        print(f"The 'truth' here is {src}: at rest it scatters by {1e3 * ref:.1f} mrad/s, {ref / own:.1f} times the "
              f"gyro's own {1e3 * own:.1f} mrad/s, so an error against it of about that size is the reference's, not "
              "the gyro's or the filter's; errors well above it are real, and the filtered rate's excess over the "
              "measured one's is the filter's (its delay on this motion).")
        return
    ref = float(np.nanstd(data.true_alpha[data.rest]))
    own = float(np.std(filters.filtered_derivative(data.gyr, data.fs, 80.0)[data.rest]))
    print(f"The 'truth' here is the derivative of {src}: at rest it scatters by {ref:.2f} rad/s^2, "
          f"{ref / own:.0f} times the gyro's s H(s) at wn 80 ({own:.3f} rad/s^2), so errors against it of about that "
          "size are the reference's, not the filter's; errors well above it are real: the filter's delay and lost "
          "peaks, and the differences between the gyro and the reference in motion (timing, the reference's "
          "smoothing).")


def _lesson_data(data, caller: str) -> None:
    if not isinstance(data, LessonData):
        what = "a Recording" if isinstance(data, Recording) else type(data).__name__
        raise IMULabError(f"{caller} takes the prepared data of one gyro axis (a LessonData), not {what}: "
                          "pass lesson03.prepare(rec, ...), for example data = lesson03.prepare(rec, motion='figure8', "
                          f"rest='rest', axis=1), then {caller}(data, ...)")


def true_angular_acceleration(rec: Recording) -> np.ndarray:
    """The true angular acceleration (rad/s^2, body axes), (N, 3), from a simulated recording.

    Central differences of the noise-free body rate ``rec.extras["true_gyr"]``; the course's
    simulated motion is smooth, so this is accurate to far better than the sensor's noise.
    """
    if "true_gyr" not in rec.extras:
        raise IMULabError(f"recording {rec.name!r} has no true body rate (extras['true_gyr']); "
                          "only a simulated recording carries it")
    return np.gradient(rec.extras["true_gyr"], rec.t, axis=0)


# --------------------------------------------------------------------------------------
# Printed numbers of the lesson's cells (so that the notebook's cells stay one or two lines)
# --------------------------------------------------------------------------------------
def filter_numbers(wn: float = 50.0, zetas=(0.7071, 1.0, 1.5)) -> None:
    """Print the numbers of the course's low-pass at ``wn`` (rad/s): poles, -3 dB bandwidth, delay, phase at wn.

    The bandwidth is :func:`imu_lab.frequency.bandwidth` (root finding at exactly ``1/sqrt 2``;
    python-control 0.10's ``bandwidth()`` uses 3.000 dB and fails on a discrete system), the poles
    :func:`imu_lab.filters.poles` (a double pole shown as double, not split by rounding). Then one
    line per damping ratio in ``zetas``: bandwidth / wn, delay ``2 zeta / wn``, largest gain.
    """
    wn = _positive(wn, "wn", "rad/s", "It is the filter's natural frequency, for example 50.")
    H = lowpass(wn)
    p = filters.poles(H)
    bw = bandwidth(H)
    print(f"zeta = 1, wn = {wn:g} rad/s: poles {', '.join(f'{x.real:.4f}' for x in p)} rad/s (a double pole)")
    print(f"-3 dB bandwidth {bw:.2f} rad/s = {bw / wn:.4f} wn (formula wn sqrt(sqrt 2 - 1) = "
          f"{wn * np.sqrt(np.sqrt(2) - 1):.2f} rad/s); |H| there = {abs(frequency.response(H, bw)):.4f}")
    print(f"group delay at low frequency {1e3 * group_delay(H, 0.0):.1f} ms (2 zeta/wn = {2e3 / wn:.1f} ms), at the "
          f"bandwidth {1e3 * group_delay(H, bw):.1f} ms; phase lag at wn {np.degrees(-phase(H, wn)):.1f} deg")
    w = np.linspace(0.0, 2.0 * wn, 4001)
    for zeta in zetas:
        Hz = lowpass(wn, zeta)
        peak = 20 * np.log10(np.abs(frequency.response(Hz, w)).max())
        print(f"zeta {zeta:5.3f}: bandwidth {bandwidth(Hz) / wn:.3f} wn, delay 2 zeta/wn = "
              f"{1e3 * group_delay(Hz, 0.0):4.1f} ms, largest gain {peak:+.2f} dB")


def discrete_numbers(fs: float, wn_values=(10.0, 50.0, 200.0)) -> None:
    """Print, at ``fs`` Hz, the -3 dB bandwidth and delay of the continuous, Tustin, prewarped and ZOH filters.

    Also where Tustin puts each ``wn`` (:func:`imu_lab.frequency.tustin_warp`).
    """
    fs = _fs(fs)
    nyq = np.pi * fs
    print(f"at {fs:g} Hz: Nyquist pi fs = {nyq:.0f} rad/s; Tustin's H(z) does at (2/T) atan(w T/2) what H(s) "
          "does at w")
    for wn in wn_values:
        if wn >= nyq:
            print(f"wn {wn:5.1f}: at or above Nyquist at this rate; the course does not discretise it")
            continue
        H = lowpass(wn)
        bw = bandwidth(H)
        tus, zoh = discretize(H, fs, "tustin"), discretize(H, fs, "zoh")
        pre = discretize(H, fs, "tustin", prewarp=bw)
        print(f"wn {wn:5.1f}: bandwidth continuous {bw:6.2f}, Tustin {bandwidth(tus):6.2f}, prewarped "
              f"{bandwidth(pre):6.2f}, ZOH {bandwidth(zoh):6.2f} rad/s; delay Tustin "
              f"{1e3 * group_delay(tus, 0):.2f} ms, ZOH {1e3 * group_delay(zoh, 0):.2f} ms; Tustin puts wn at "
              f"{frequency.tustin_warp(wn, fs):.1f} rad/s")


def say_cutoff(data: LessonData, part, wn: float = 50.0) -> None:
    """Print the filter at ``wn`` measured on the recording: delay, noise at rest, and the error against a truth.

    The error against the truth is printed only when the recording has one (``part.compare``
    prints a one-sentence skip otherwise), with how exact a motion-capture truth is.
    """
    _lesson_data(data, "say_cutoff")
    res = cutoff_study(data, wn=wn)
    print(f"delay: measured {1e3 * res['delay_measured']:.1f} ms, filter {1e3 * res['delay_discrete']:.1f} ms, "
          f"2 zeta/wn {1e3 * res['delay_theory']:.1f} ms")
    print(f"noise measured over the last {data.t[data.rest.stop - 1] - data.t[data.rest.start]:.0f} s of the rest "
          "(its first 2 s left out while the filter settles)")
    print(f"noise at rest: {1e3 * res['noise_raw']:.2f} -> {1e3 * res['noise_filtered']:.2f} mrad/s "
          f"({100 * res['noise_ratio']:.0f} % left; the filter alone predicts {100 * res['noise_gain']:.0f} %)")
    if part is None or part.compare("the error against the true rate"):
        if data.true_gyr is None:
            return
        raw = _rms((data.gyr - data.true_gyr)[data.motion])
        filt = res["rms_error"]
        verdict = ("closer to the truth than the raw rate" if filt < raw else
                   "further from the truth than the raw rate: its delay on this motion costs more than the noise "
                   "it removes")
        print(f"RMS error against the truth in {motion_words(part)}: measured {1e3 * raw:.1f} mrad/s, filtered "
              f"{1e3 * filt:.1f} mrad/s: the filtered rate is {verdict}")
        about_truth(data)


def say_trade(data: LessonData, trade: dict, mark=(10.0, 20.0, 50.0, 100.0, 200.0)) -> None:
    """Print delay and noise left (from the filter and measured) at the ``mark`` values of ``trade["wn"]``,
    with ``r^2 tau / (T/2)``, then why the measured values depart from the filter's, if they do."""
    _lesson_data(data, "say_trade")
    for wn in mark:
        hit = np.flatnonzero(np.isclose(trade["wn"], wn))
        if not hit.size:
            continue
        i = int(hit[0])
        r, tau = trade["noise_gain"][i], trade["delay"][i]
        print(f"wn {wn:5.1f} rad/s: delay {1e3 * tau:5.1f} ms (measured {1e3 * trade['delay_measured'][i]:5.1f}), "
              f"noise left {100 * r:4.1f} % (measured {100 * trade['noise_ratio'][i]:4.1f} %), "
              f"r^2 tau / (T/2) = {r**2 * tau * 2 * data.fs:.3f}")
    say_noise_left(data, trade)
    say_delay_gap(trade)


def slider_answers(data: LessonData, budget_s: float = 0.025) -> None:
    """Print the computed answers to the lesson's four slider questions (instructor's cell and key)."""
    _lesson_data(data, "slider_answers")
    got = {}
    for wn, zeta in ((100.0, 1.0), (50.0, 1.0), (50.0, 0.5)):
        st = cutoff_study(data, wn, zeta)
        grid = np.linspace(0, 2 * wn, 2001)
        mag = np.abs(frequency.response(st["H"], grid))
        peak = 20 * np.log10(mag.max())
        got[wn, zeta] = (st["bandwidth_discrete"], st["delay_discrete"], st["noise_gain"], peak,
                         float(grid[np.argmax(mag)] / wn))
        print(f"wn {wn:5.1f}, zeta {zeta:.1f}: bandwidth {st['bandwidth_discrete']:5.1f} rad/s, "
              f"delay {1e3 * st['delay_discrete']:4.1f} ms, noise left {100 * st['noise_gain']:4.1f} %, "
              f"largest gain {peak:+.2f} dB")
    (b1, d1, n1, _, _), (b2, d2, n2, _, _), (_, d3, n3, p3, at3) = got.values()
    print(f"(1) 100 -> 50 rad/s: bandwidth x {b2 / b1:.2f}, delay x {d2 / d1:.2f}, noise left x {n2 / n1:.3f} "
          f"(1/sqrt 2 = {1 / np.sqrt(2):.3f}, from r^2 tau = T/2)")
    print(f"(3) zeta 1 -> 0.5 at wn 50: the gain peaks at {p3:+.2f} dB at {at3:.2f} wn (a resonance), noise left "
          f"x {n3 / n2:.2f} ({'up' if n3 > n2 else 'down'}), delay x {d3 / d2:.2f}")
    if 200.0 < data.nyquist:
        H200 = lowpass(200.0)
        T200 = discretize(H200, data.fs)
        w = np.geomspace(1.0, 0.995 * data.nyquist, 20000)
        apart = np.abs(20 * np.log10(np.abs(frequency.response(T200, w)) / np.abs(frequency.response(H200, w))))
        where = (f"Tustin parts from continuous by 0.5 dB at {w[np.argmax(apart > 0.5)]:.0f} rad/s, by 1 dB at "
                 f"{w[np.argmax(apart > 1.0)]:.0f} rad/s" if np.any(apart > 1.0) else
                 "Tustin stays within 1 dB of continuous up to Nyquist")
        s200 = cutoff_study(data, 200.0)
        print(f"(2) wn 200: noise left {100 * s200['noise_gain']:.1f} % (measured at rest "
              f"{100 * s200['noise_ratio']:.1f} %), delay {1e3 * s200['delay_discrete']:.1f} ms "
              f"({s200['delay_discrete'] * data.fs:.1f} samples); -3 dB at {bandwidth(T200):.1f} rad/s = Nyquist "
              f"({data.nyquist:.0f} rad/s) / {data.nyquist / bandwidth(T200):.1f}; {where}")
    wn = frequency.wn_for_delay(budget_s)
    Hd = discretize(lowpass(wn), data.fs)
    left = noise_gain(Hd)
    measured = cutoff_study(data, wn)["noise_ratio"]
    print(f"(4) a budget of {1e3 * budget_s:g} ms: the lowest wn spends all of it, 2 zeta / {budget_s:g} s;")
    print(f"wn = {wn:.1f} rad/s: delay {1e3 * group_delay(Hd, 0):.1f} ms, noise left {left:.3f} "
          f"(sqrt(wn T / 4) = {np.sqrt(wn / data.fs / 4):.3f}; measured at rest {measured:.3f})")


# --------------------------------------------------------------------------------------
# The exercise: the low-pass discretised by Tustin by hand
# --------------------------------------------------------------------------------------
def tustin_reference(wn: float, zeta: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The reference for the exercise: python-control's Tustin ``H(z)`` of the course's low-pass, as ``(b, a)``.

    ``ct.sample_system(lowpass(wn, zeta), dt, method="tustin")``, its polynomials in ``z^-1``
    with ``a[0] = 1`` (:func:`imu_lab.filters.coefficients`), for ``y[n] = b0 x[n] + b1 x[n-1] +
    b2 x[n-2] - a1 y[n-1] - a2 y[n-2]``.
    """
    return filters.coefficients(ct.sample_system(lowpass(wn, zeta), dt, method="tustin"))


def fresh_filters(n: int = 8, rng=None) -> list[tuple[float, float, float]]:
    """``n`` fresh ``(wn, zeta, dt)`` for the exercise's self-check, drawn at random each call.

    ``fs`` from 50 to 2000 Hz (log-uniform; ``dt = 1/fs``), ``zeta`` from 0.3 to 2, ``wn``
    log-uniform from 1 rad/s to half of Nyquist. Unseeded unless ``rng`` (a numpy Generator
    or a seed) is given.
    """
    rng = np.random.default_rng(rng)
    out = []
    for _ in range(int(n)):
        fs = float(np.exp(rng.uniform(np.log(50.0), np.log(2000.0))))
        wn = float(np.exp(rng.uniform(0.0, np.log(0.5 * np.pi * fs))))
        out.append((wn, float(rng.uniform(0.3, 2.0)), 1.0 / fs))
    return out


def fresh_warps(n: int = 8, rng=None) -> list[tuple[float, float]]:
    """``n`` fresh ``(omega, fs)`` for 03b's exercise: ``fs`` log-uniform 50 to 2000 Hz, ``omega`` log-uniform
    from 0.1 rad/s to 100 times Nyquist. Unseeded unless ``rng`` is given."""
    rng = np.random.default_rng(rng)
    out = []
    for _ in range(int(n)):
        fs = float(np.exp(rng.uniform(np.log(50.0), np.log(2000.0))))
        out.append((float(np.exp(rng.uniform(np.log(0.1), np.log(100 * np.pi * fs)))), fs))
    return out


def tustin_on_data(func, data: LessonData, wn: float = 50.0) -> None:
    """Run the coefficients ``func(wn, 1, 1/fs)`` on the recording's rate and compare with the package's filter."""
    _lesson_data(data, "tustin_on_data")
    got = func(wn, 1.0, 1.0 / data.fs) if callable(func) else func
    if got is None or got is Ellipsis:
        print("write my_tustin in the exercise cell first; then this runs your filter on the recording")
        return
    b, a = (np.asarray(c, dtype=float) for c in got)
    print(f"wn {wn:g} rad/s, zeta 1 at {data.fs:g} Hz: b = [{', '.join(f'{x:.6f}' for x in b)}], "
          f"a = [{', '.join(f'{x:.6f}' for x in a)}]")
    yours = signal.lfilter(b, a, data.gyr - data.gyr[0]) + data.gyr[0]  # started at the first value, as apply does
    ref = filters.lowpass_filter(data.gyr, data.fs, wn)
    same = bool(np.max(np.abs(yours - ref)) < 1e-9)
    print(f"run on the recorded roll rate, it agrees with filters.lowpass_filter to 1e-9 rad/s: {same}")


# --------------------------------------------------------------------------------------
# 03 Filter bandwidth
# --------------------------------------------------------------------------------------
def _key_data(ask, axis: int, window_s: float = 1.0) -> LessonData:
    """The lesson's data for lessons 03 and 04: the sweep (figure-8) and the rest, as the notebooks prepare it."""
    r, part = ask.chosen()
    ask.role("sweep")
    ask.role("rest")
    return prepare(r, motion=part.sweep, rest=part.rest, axis=axis, window_s=window_s)


def _q1_where(ask):
    data = _key_data(ask, axis=0)
    spec = cutoff_from_spectrum(data)
    if spec["edge"] is None:
        lines = [f"noise floor at rest {spec['floor']:.2e} (rad/s)^2/Hz",
                 f"no band edge: the motion's spectrum stays above {spec['factor']:g} times the floor up to Nyquist "
                 f"({spec['nyquist_hz']:.1f} Hz): every frequency carries motion, so the spectrum asks for no cut-off; "
                 "choose wn from the delay budget"] if spec["no_edge"] == "above" else [
                 "no band edge: the motion segment hardly moves this gyro axis"]
        return lines, {"floor": spec["floor"], "edge_rad_s": None, "edge_hz": None, "wn_rad_s": None}
    lines = [f"noise floor at rest {spec['floor']:.2e} (rad/s)^2/Hz (2 sigma^2 / fs = "
             f"{2 * data.noise_std**2 / data.fs:.2e})",
             f"the motion's spectrum sinks into it at {spec['edge']:.1f} rad/s ({spec['edge_hz']:.2f} Hz): above "
             "that the readings are mostly noise, so attenuate there",
             f"-> wn = {spec['wn']:.1f} rad/s (its -3 dB bandwidth "
             f"{frequency.bandwidth_theory(spec['wn']):.1f} rad/s at the edge), "
             f"delay {1e3 * 2 / spec['wn']:.0f} ms"]
    return lines, {"floor": spec["floor"], "edge_rad_s": spec["edge"], "edge_hz": spec["edge_hz"],
                   "wn_rad_s": spec["wn"]}


def _q2_filter(ask):
    data = _key_data(ask, axis=0)
    wn = 50.0
    res = cutoff_study(data, wn=wn)
    lines = [f"H(s) = wn^2 / (s^2 + 2 zeta wn s + wn^2), zeta = 1, wn = {wn:g} rad/s: "
             f"{wn**2:g} / (s^2 + {2 * wn:g} s + {wn**2:g}); Tustin at {data.fs:g} Hz",
             f"-3 dB bandwidth: continuous {res['bandwidth']:.2f} rad/s, discrete {res['bandwidth_discrete']:.2f} "
             "rad/s: the spectrum above it is cut by 12 dB per octave",
             f"delay: measured {1e3 * res['delay_measured']:.1f} ms, filter {1e3 * res['delay_discrete']:.1f} ms, "
             f"2 zeta/wn {1e3 * res['delay_theory']:.1f} ms",
             f"noise at rest: {1e3 * res['noise_raw']:.2f} -> {1e3 * res['noise_filtered']:.2f} mrad/s "
             f"({100 * res['noise_ratio']:.0f} % left; the filter alone predicts {100 * res['noise_gain']:.0f} %)"]
    values = {"bandwidth": res["bandwidth"], "bandwidth_discrete": res["bandwidth_discrete"],
              "delay_measured_ms": 1e3 * res["delay_measured"], "delay_discrete_ms": 1e3 * res["delay_discrete"],
              "noise_raw": res["noise_raw"], "noise_filtered": res["noise_filtered"],
              "noise_ratio_pct": 100 * res["noise_ratio"], "noise_gain_pct": 100 * res["noise_gain"]}
    if "rms_error" in res:
        ask.standins("true body rate")
        raw = _rms((data.gyr - data.true_gyr)[data.motion])
        lines.append(f"RMS error against the truth while moving: measured {1e3 * raw:.1f} mrad/s, filtered "
                     f"{1e3 * res['rms_error']:.1f} mrad/s")
        values.update(rms_raw=raw, rms_filtered=res["rms_error"])
    return lines, values


def _q3_trade(ask):
    data = _key_data(ask, axis=0)
    wns = (10.0, 20.0, 50.0, 100.0, 200.0)
    trade = tradeoff(data, wns)
    lines = []
    for i, wn in enumerate(wns):
        lines.append(f"wn {wn:5.1f} rad/s: delay {1e3 * trade['delay'][i]:5.1f} ms (measured "
                     f"{1e3 * trade['delay_measured'][i]:5.1f}), noise left {100 * trade['noise_gain'][i]:4.1f} % "
                     f"(measured {100 * trade['noise_ratio'][i]:4.1f} %)")
    lines.append("lowering wn removes more noise and delays more: r^2 tau = T/2, so halving the noise costs "
                 "four times the delay; raising it does the opposite")
    return lines, {"wn": np.array(wns), "delay_ms": 1e3 * trade["delay"],
                   "delay_measured_ms": 1e3 * trade["delay_measured"], "noise_gain_pct": 100 * trade["noise_gain"],
                   "noise_ratio_pct": 100 * trade["noise_ratio"]}


def _q4_budget(ask):
    data = _key_data(ask, axis=0)
    wn = frequency.wn_for_delay(0.025)
    Hd = filters.discretize(filters.lowpass(wn), data.fs)
    left = frequency.noise_gain(Hd)
    measured = cutoff_study(data, wn)["noise_ratio"]
    lines = [f"delay budget 25 ms: wn = 2 zeta / 0.025 s = {wn:.1f} rad/s (delay "
             f"{1e3 * frequency.group_delay(Hd, 0):.1f} ms), noise left {left:.3f} "
             f"(measured at rest {measured:.3f})"]
    return lines, {"wn_rad_s": wn, "noise_left": left, "noise_left_measured": measured}


def _q5_tustin(ask):
    data = _key_data(ask, axis=0)
    wn, dt = 50.0, 1.0 / data.fs
    b, a = tustin_reference(wn, 1.0, dt)
    k = 2.0 / dt
    lines = ["s = K (z - 1)/(z + 1), K = 2/T, in H(s): H(z) = wn^2 (1 + 2 z^-1 + z^-2) / (a0 + a1 z^-1 + a2 z^-2), "
             "a0 = K^2 + 2 zeta wn K + wn^2, a1 = 2 wn^2 - 2 K^2, a2 = K^2 - 2 zeta wn K + wn^2; divide all by a0",
             f"wn {wn:g} rad/s, zeta 1 at {data.fs:g} Hz (K = {k:g} /s): b = [{', '.join(f'{x:.6f}' for x in b)}], "
             f"a = [{', '.join(f'{x:.6f}' for x in a)}] (python-control's sample_system, method='tustin')"]
    return lines, {"b": b, "a": a}


QUESTIONS = (("Which part of the spectrum to attenuate, and why", _q1_where),
             ("The transfer function used and its effect", _q2_filter),
             ("What lowering or raising the cut-off trades", _q3_trade),
             ("The largest noise reduction within 25 ms of delay", _q4_budget),
             ("The low-pass discretised by Tustin by hand", _q5_tustin))


def key(rec: Recording) -> dict[str, Answer]:
    """Lesson 03 (roll rate p in the figure-8): where to cut, the filter and its effect, the trade, a delay budget,
    the Tustin coefficients."""
    return answer_key(rec, QUESTIONS)
