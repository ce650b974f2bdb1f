"""Lesson 04, angular acceleration: the filtered derivative against the raw difference, on a recording."""

from __future__ import annotations

from typing import TYPE_CHECKING

import control as ct
import matplotlib.pyplot as plt
import numpy as np
from scipy import optimize

from ..filters import _nyquist, apply, backward_difference, differentiator, discretize, finite_difference, lowpass
from ..frequency import group_delay, noise_gain, response
from ..recordings.recording import Recording
from ..validate import IMULabError
from .answers import Answer, _Missing, answer_key
from .figures import Live
from .lesson03 import (
    AXES,
    LAB_WN_RANGE,
    LessonData,
    _color_key,
    _key_data,
    _lean_time_axis,
    _lesson_data,
    _log_axis,
    _rms,
    spectrum,
)
from .parts import SMOOTH_HZ

if TYPE_CHECKING:
    import ipywidgets as widgets
    from matplotlib.figure import Figure


def derivative_study(data: LessonData, wn: float = 80.0, zeta: float = 1.0, method: str = "tustin") -> dict:
    """Everything lesson 04 shows for one wn: raw and filtered angular acceleration, and the truth.

    Numbers (rad/s^2 unless said): ``noise_raw`` and ``noise_filtered`` (std at rest of
    the backward difference and of ``s H``), ``noise_gain_ratio`` (the same ratio from the
    filters alone), ``delay`` (s, group delay of the discrete ``s H`` at low frequency);
    with a truth, ``rms_raw`` and ``rms_filtered`` (error over the motion segment).
    Curves: gains (dB) of ``s``, the raw difference, ``s H`` continuous and discrete on
    ``omega``; the time series on the window.
    """
    _lesson_data(data, "derivative_study")
    D = differentiator(wn, zeta)
    Dd = discretize(D, data.fs, method)
    B = backward_difference(data.fs)
    fd = finite_difference(data.gyr, data.fs)
    y = apply(Dd, data.gyr)

    def db(sys):
        return 20 * np.log10(np.maximum(np.abs(response(sys, data.omega)), 1e-15))

    out = {
        "wn": float(wn), "zeta": float(zeta), "method": method, "D": D, "Dd": Dd,
        "noise_raw": float(np.std(fd[data.rest])), "noise_filtered": float(np.std(y[data.rest])),
        "noise_gain_ratio": noise_gain(Dd) / noise_gain(B), "delay": group_delay(Dd, 0.0),
        "omega": data.omega, "mag_s": 20 * np.log10(data.omega), "mag_fd": db(B), "mag_c": db(D), "mag_d": db(Dd),
        "t": data.t[data.window], "raw": fd[data.window], "filtered": y[data.window],
        "truth": None if data.true_alpha is None else data.true_alpha[data.window],
    }
    if data.true_alpha is not None:
        out["rms_raw"] = _rms((fd - data.true_alpha)[data.motion])
        out["rms_filtered"] = _rms((y - data.true_alpha)[data.motion])
    return out


def show_derivative(data: LessonData, wn: float = 80.0, zeta: float = 1.0, method: str = "tustin") -> Figure:
    """Lesson 04's figure: the gains of s, the raw difference and s H(s); the angular acceleration in time."""
    _lesson_data(data, "show_derivative")
    return derivative_figure(data, wn, zeta, method).fig


def derivative_figure(data: LessonData, wn: float = 80.0, zeta: float = 1.0, method: str = "tustin") -> Live:
    """:func:`show_derivative`'s figure, with an ``update(wn, zeta)`` for the sliders."""
    res = derivative_study(data, wn, zeta, method)
    fig = plt.figure(figsize=(10, 4.2))
    gs = fig.add_gridspec(1, 2, left=0.07, right=0.985, bottom=0.12, top=0.8, wspace=0.2, width_ratios=(1, 1.25))
    axb = fig.add_subplot(gs[0, 0])
    axt = fig.add_subplot(gs[0, 1])
    w = res["omega"]
    _log_axis(axb)
    axb.plot(w, res["mag_s"], color="k", lw=1)
    axb.plot(w, res["mag_fd"], color="0.55", lw=1.3)
    (mag_c,) = axb.plot(w, res["mag_c"], color="tab:blue")
    (mag_d,) = axb.plot(w, res["mag_d"], "--", color="tab:orange")
    wn_line = axb.axvline(wn, color="tab:blue", lw=0.6, ls=":")
    axb.axvline(data.nyquist, color="k", lw=0.8, ls=":")
    axb.set_xlim(w[0], w[-1])
    axb.set_ylim(-10, 60)
    axb.set_yticks([0, 20, 40, 60])
    axb.set_xlabel("frequency (rad/s); dotted: wn and Nyquist")
    axb.set_ylabel("gain (dB; 0 dB = 1 per s)")
    head = axb.set_title(" ", fontsize=9, y=1.0)
    t = res["t"]
    axt.plot(t, res["raw"], color="0.55", lw=0.6)
    if res["truth"] is not None:
        axt.plot(t, res["truth"], "k--", lw=1.0)
    (filtered,) = axt.plot(t, res["filtered"], color="tab:orange", lw=1.4)
    tail = axt.set_title(" ", fontsize=9, y=1.0)
    axt.set_xlabel("time (s)")
    axt.set_ylabel(f"d{AXES[data.axis].split()[0]}/dt (rad/s^2)")
    _lean_time_axis(axt)
    entries = [("── s", "k"), ("── raw difference", "0.45"), ("── s H(s)", "tab:blue"),
               ("- - s H(z); ── its output", "tab:orange")]
    if res["truth"] is not None:
        entries.append(("- - truth", "k"))
    _color_key(fig, data.label, entries)

    def update(wn, zeta, res=None):
        res = res or derivative_study(data, wn, zeta, method)
        mag_c.set_ydata(res["mag_c"])
        mag_d.set_ydata(res["mag_d"])
        wn_line.set_xdata([wn, wn])
        head.set_text(f"wn = {wn:g} rad/s, zeta = {zeta:g}, at {data.fs:g} Hz")
        filtered.set_ydata(res["filtered"])
        ref = res["truth"] if res["truth"] is not None else res["filtered"]
        lim = 1.6 * float(np.max(np.abs(ref)))
        axt.set_ylim(-lim, lim)
        title = f"at rest: noise raw {res['noise_raw']:.2f}, filtered {res['noise_filtered']:.3f} rad/s^2"
        if "rms_raw" in res:
            title += f"\nmoving: RMS error raw {res['rms_raw']:.2f}, filtered {res['rms_filtered']:.3f} rad/s^2"
        tail.set_text(title)

    update(wn, zeta, res)
    return Live(fig, lambda wn, zeta: update(wn, zeta), moving=(mag_c, mag_d, wn_line, head, filtered, tail))


def derivative_explorer(data: LessonData) -> widgets.interactive:
    """Sliders for wn (over the lab's range) and zeta, redrawing :func:`show_derivative`."""
    _lesson_data(data, "derivative_explorer")
    from .widgets import explorer, slider

    return explorer(
        lambda wn, zeta: derivative_figure(data, wn, zeta),
        wn=slider(80.0, LAB_WN_RANGE[0], LAB_WN_RANGE[1], 5.0, "wn", "rad/s"),
        zeta=slider(1.0, 0.4, 2.0, 0.05, "zeta"),
    )


def derivative_bode(wn: float = 80.0, fs: float = 200.0, zeta: float = 1.0) -> ct.ControlPlot:
    """Bode plot (python-control) of s, the raw backward difference and s H(s), continuous and Tustin.

    Returns the ``ControlPlot``; assign it (``_ = derivative_bode()``) in a notebook.
    """
    D = differentiator(wn, zeta)
    systems = [ct.tf("s"), backward_difference(fs), D, discretize(D, fs)]
    labels = ["s (ideal)", "backward difference", "s H(s)", "s H(z), Tustin"]
    omega = np.geomspace(1.0, 0.995 * _nyquist(1.0 / fs), 400)
    fig, axs = plt.subplots(2, 1, figsize=(7.5, 5.2), sharex=True)
    cplt = ct.bode_plot(systems, omega=omega, dB=True, wrap_phase=True, label=labels, ax=axs[:, None],
                        legend_loc="lower left")
    axs[0].set_ylim(-10, 60)
    cplt.set_plot_title(f"differentiators, wn = {wn:g} rad/s, at fs = {fs:g} Hz (Nyquist dashed)")
    return cplt


def derivative_landmarks(wn: float = 80.0, fs: float = 200.0, zeta: float = 1.0, method: str = "tustin") -> dict:
    """Where the band-limited differentiator leaves the ideal ``s``, and where its discrete form leaves it.

    On a fine grid from 0.1 rad/s to just below Nyquist (``pi fs``): ``below_s_1db`` and
    ``below_s_3db`` (rad/s), the first frequencies where the continuous ``|s H(jw)|`` is 1
    and 3 dB (a factor 1/sqrt(2)) under ``|s| = w`` (for ``zeta = 1`` the 3 dB point is
    H's bandwidth, ``0.644 wn``); ``peak_gain`` (per s) and ``peak_omega`` (rad/s), the largest
    ``|s H|`` (``wn / 2`` at ``wn`` for ``zeta = 1``) and ``peak_over_s`` (the largest
    ``|s H| / w``, above 1 when ``zeta`` is low enough for a resonance); ``discrete_1db``
    (rad/s), the first frequency where the discrete ``s H(z)`` differs from ``s H(s)`` by
    1 dB; ``near_nyquist_c_db`` and ``near_nyquist_d_db``, both gains (dB) at
    0.995 Nyquist (Tustin maps Nyquist to infinite frequency, so its gain goes to 0 there);
    ``step_overshoot_pct``, how far the low-pass ``H`` overshoots a step (python-control
    ``step_info``; ``100 exp(-pi zeta / sqrt(1 - zeta^2))`` for ``zeta < 1``, 0 from 1 up).
    """
    D = differentiator(wn, zeta)
    Dd = discretize(D, fs, method)
    w = np.geomspace(0.1, 0.995 * _nyquist(1.0 / fs), 20000)
    gc, gd = np.abs(response(D, w)), np.abs(response(Dd, w))
    rel = 20 * np.log10(gc / w)
    apart = np.abs(20 * np.log10(np.maximum(gd, 1e-15) / gc))

    def first(f, values) -> float:
        """The first grid frequency where ``values`` exceeds 0, refined between grid points (brentq on ``f``)."""
        k = int(np.argmax(values > 0))
        if not values[k] > 0:
            return float("nan")
        return float(optimize.brentq(f, w[k - 1], w[k], xtol=1e-10)) if k else float(w[0])

    def under_s(db):
        return lambda x: -20 * np.log10(abs(response(D, x)) / x) - db

    def off_discrete(x):
        return abs(20 * np.log10(max(abs(response(Dd, x)), 1e-15) / abs(response(D, x)))) - 1.0

    k = int(np.argmax(gc))
    three = 10 * np.log10(2.0)  # 3.01 dB, a factor 1/sqrt(2)
    return {"wn": float(wn), "zeta": float(zeta), "fs": float(fs),
            "below_s_1db": first(under_s(1.0), -rel - 1.0), "below_s_3db": first(under_s(three), -rel - three),
            "peak_gain": float(gc[k]), "peak_omega": float(w[k]), "peak_over_s": float(np.max(gc / w)),
            "discrete_1db": first(off_discrete, apart - 1.0),
            "near_nyquist_c_db": float(20 * np.log10(gc[-1])), "near_nyquist_d_db": float(20 * np.log10(gd[-1])),
            "step_overshoot_pct": float(ct.step_info(lowpass(wn, zeta))["Overshoot"])}


def derivative_errors(data: LessonData, wn_values, zeta: float = 1.0, method: str = "tustin") -> dict:
    """RMS error against the truth (motion segment) and noise at rest of ``s H`` over ``wn_values``.

    Arrays (rad/s^2): ``wn``, ``rms`` and ``noise``. Needs a recording with a truth.
    """
    _lesson_data(data, "derivative_errors")
    if data.true_alpha is None:
        raise IMULabError("this recording has no truth (extras['true_gyr']); the error against it cannot be computed")
    wn_values = np.asarray(wn_values, dtype=float)
    rms, noise = np.empty(wn_values.size), np.empty(wn_values.size)
    for i, wn in enumerate(wn_values):
        y = apply(discretize(differentiator(wn, zeta), data.fs, method), data.gyr)
        rms[i] = _rms((y - data.true_alpha)[data.motion])
        noise[i] = np.std(y[data.rest])
    return {"wn": wn_values, "rms": rms, "noise": noise}


def plot_derivative_errors(res: dict, rms_raw: float | None = None, label: str = "") -> Figure:
    """RMS error against the truth and noise at rest of the filtered derivative, against wn."""
    fig, ax = plt.subplots(figsize=(6.8, 4.0))
    ax.semilogy(res["wn"], res["rms"], "o-", ms=3, color="tab:orange", label="RMS error while moving")
    ax.semilogy(res["wn"], res["noise"], "s-", ms=3, color="0.5", label="noise at rest (std)")
    if rms_raw is not None:
        ax.axhline(rms_raw, color="k", lw=0.8, ls="--", label="raw difference, RMS error")
    ax.set_xlabel("wn (rad/s)")
    ax.set_ylabel("rad/s^2")
    ax.set_title("filtered angular acceleration" + (f"\n{label}" if label else ""), fontsize=9, y=1.0)
    ax.grid(True, which="both", lw=0.4)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def show_rest_derivative(data: LessonData, wn: float = 80.0, zeta: float = 1.0, method: str = "tustin") -> Figure:
    """One second at rest: the raw difference of the gyro against ``s H(s)``: noise, amplified or not."""
    _lesson_data(data, "show_rest_derivative")
    Dd = discretize(differentiator(wn, zeta), data.fs, method)
    fd = finite_difference(data.gyr, data.fs)
    y = apply(Dd, data.gyr)
    rw = data.rest_window
    fig, ax = plt.subplots(figsize=(7.5, 3.4))
    ax.plot(data.t[rw], fd[rw], color="0.55", lw=0.8, label=f"raw difference, std {np.std(fd[data.rest]):.2f} rad/s^2")
    ax.plot(data.t[rw], y[rw], color="tab:orange", lw=1.4,
            label=f"s H(z) run on the data, wn = {wn:g} rad/s, std {np.std(y[data.rest]):.3f} rad/s^2")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"d{AXES[data.axis].split()[0]}/dt (rad/s^2)")
    ax.set_title(f"at rest: the derivative of the gyro's noise\n{data.label}", fontsize=9)
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(True, lw=0.4)
    fig.tight_layout()
    return fig


def say_white(data: LessonData, study: dict, tol: float = 0.1) -> None:
    """Print why, when the raw difference's noise at rest departs from ``sqrt 2 fs sigma`` by more than ``tol``.

    ``sqrt 2 fs sigma`` holds for white noise; a real gyro's rest can hold tones or slow wander.
    Prints nothing when they agree (the simulated session).
    """
    _lesson_data(data, "say_white")
    white = np.sqrt(2) * data.fs * data.noise_std
    off = study["noise_raw"] / white - 1.0
    if not abs(off) > tol:
        return
    f, p = spectrum(data.gyr[data.rest], data.fs, min(1024, data.rest.stop - data.rest.start))
    k = int(np.argmax(p[1:])) + 1
    print(f"On this recording the raw difference's noise and sqrt 2 fs sigma differ by {100 * abs(off):.0f} %: the "
          f"formula assumes white noise, and this "
          f"gyro's rest noise is not white (its spectrum peaks at {p[k] / np.mean(p[1:]):.1f} times its mean level, "
          f"at {f[k]:.1f} Hz).")


def say_best(wn_values, errors, rms_raw: float, data=None) -> None:
    """After the exercise's sweep: print what the best ``wn`` means when it lies at an end of the grid, or when
    the raw difference beats every ``wn`` (a real recording with a quiet gyro and fast motion). Nothing otherwise.

    With ``data`` (the lesson's :class:`~imu_lab.lessons.lesson03.LessonData`) on a recording whose truth is
    derived from motion capture, also say when that truth scatters at rest by more than the raw difference's
    own noise: a zero-phase-smoothed reference that noisy cannot rank the cut-offs."""
    wn_values, errors = np.asarray(wn_values, dtype=float), np.asarray(errors, dtype=float)
    k = int(np.argmin(errors))
    if k == wn_values.size - 1:
        print(f"The error is still falling at the top of the grid, {wn_values[-1]:g} rad/s: on this recording the "
              "best cut-off lies above the lab's range (less delay matters more here than less noise).")
    elif k == 0:
        print(f"The error is smallest at the bottom of the grid, {wn_values[0]:g} rad/s: the best cut-off lies below "
              "the lab's range.")
    if rms_raw < errors[k]:
        print(f"And the raw difference ({rms_raw:.3f} rad/s^2) beats every wn on the grid: this gyro's noise, "
              "differentiated, costs less than any filter's delay and lost peaks on this motion.")
        print(f"So the improvement (the raw difference's error over the best one) is a ratio below 1 "
              f"here, {rms_raw / errors[k]:.2f}: filtering is no improvement on this recording, against this truth.")
    if data is not None and not data.simulated and data.true_gyr is not None:
        ref = float(np.nanstd(data.true_alpha[data.rest]))
        own = float(np.std(finite_difference(data.gyr, data.fs)[data.rest]))
        if ref > own:
            times = "as much as" if ref / own < 1.1 else f"{ref / own:.1f} times"
            print(f"But this truth is no judge of that: at rest it scatters by {ref:.2f} rad/s^2, {times} "
                  f"the raw difference's own noise ({own:.3f} rad/s^2), and it is smoothed zero-phase (at "
                  f"{SMOOTH_HZ:g} Hz), so any causal filter's delay counts against it as error: this "
                  "reference cannot rank the cut-offs, nor the raw difference against them.")


# --------------------------------------------------------------------------------------
# Printed numbers of the lesson's cells
# --------------------------------------------------------------------------------------
def gain_table(wn: float = 80.0, fs: float = 200.0, omegas=(1.0, 10.0, 80.0, 300.0, 600.0)) -> None:
    """Print the gains (per s) of ``s``, the backward difference and ``s H(z)`` at ``omegas`` below Nyquist,
    and their white-noise gains."""
    fd, D = backward_difference(fs), discretize(differentiator(wn), fs)
    nyq = _nyquist(1.0 / fs)
    for w in omegas:
        if w >= nyq:
            continue
        print(f"at {w:5.0f} rad/s the gain (per s) of s is {w:5.0f}, of the backward difference "
              f"{abs(response(fd, w)):5.1f}, of s H(z) {abs(response(D, w)):5.1f}")
    print(f"white-noise gain: backward difference {noise_gain(fd):.1f} /s (sqrt 2 fs = {np.sqrt(2) * fs:.1f}), "
          f"s H(z) {noise_gain(D):.1f} /s (continuous estimate {np.sqrt(wn**3 / (4 * fs)):.1f}: s H(s) on noise "
          "without a top frequency; the sampled s H(z) falls to gain 0 at Nyquist and lets in less)")


def say_rest_noise(data: LessonData, wn: float = 80.0) -> None:
    """Print the noise at rest of the gyro, of the raw difference and of ``s H(z)`` at ``wn``, against the formulas."""
    _lesson_data(data, "say_rest_noise")
    sigma = data.noise_std
    st = derivative_study(data, wn=wn)
    print(f"gyro noise at rest: sigma = {1e3 * sigma:.2f} mrad/s per sample, mean (bias) "
          f"{1e3 * data.gyr[data.rest].mean():+.2f} mrad/s")
    print(f"raw difference: std {st['noise_raw']:.3f} rad/s^2 (sqrt 2 fs sigma = {np.sqrt(2) * data.fs * sigma:.3f})")
    print(f"s H(s), wn {wn:g}: std {st['noise_filtered']:.3f} rad/s^2 (noise gain x sigma = "
          f"{noise_gain(st['Dd']) * sigma:.3f}), {st['noise_raw'] / st['noise_filtered']:.1f} times less")
    raw_mean = finite_difference(data.gyr, data.fs)[data.rest].mean()
    filt_mean = apply(st["Dd"], data.gyr)[data.rest].mean()
    print(f"mean at rest: raw difference {raw_mean:+.4f}, s H(s) {filt_mean:+.4f} rad/s^2 (a derivative does not "
          "see a constant bias)")
    say_white(data, st)


def show_errors(data: LessonData, part, wn: float = 80.0) -> None:
    """Print the RMS errors of the raw difference and of ``s H`` at ``wn`` against the truth over the motion,
    or the one-sentence skip of a recording without a truth (``part.compare``)."""
    _lesson_data(data, "show_errors")
    if not (part is None or part.compare("the errors against the true angular acceleration")):
        return
    if data.true_alpha is None:
        return
    from .lesson03 import about_truth, motion_words

    st = derivative_study(data, wn=wn)
    truth_rms = _rms(data.true_alpha[data.motion])
    print(f"RMS error against the truth in {motion_words(part)}: raw difference {st['rms_raw']:.3f} rad/s^2, "
          f"s H(s) with wn {wn:g} {st['rms_filtered']:.3f} rad/s^2")
    print(f"the truth's own RMS there: {truth_rms:.3f} rad/s^2; errors as a share of it: raw difference "
          f"{100 * st['rms_raw'] / truth_rms:.0f} %, s H(s) {100 * st['rms_filtered'] / truth_rms:.0f} %; the "
          f"filtered derivative's delay {1e3 * st['delay']:.1f} ms")
    about_truth(data, derivative=True)


def slider_answers(data: LessonData, part) -> None:
    """Print the computed answers to the lesson's five slider questions (instructor's cell and key)."""
    _lesson_data(data, "slider_answers")
    for w_n in (10.0, 50.0, 100.0):
        st = derivative_study(data, w_n)
        print(f"wn {w_n:5.1f} rad/s: noise at rest {st['noise_filtered']:.3f} rad/s^2, "
              f"delay {1e3 * st['delay']:5.1f} ms")
    n50, n100 = (derivative_study(data, w)["noise_filtered"] for w in (50.0, 100.0))
    why = ("below it: the discrete filter's gain is held down near Nyquist" if n100 / n50 < 2**1.5 else
           "not below it: this rest noise is not white")
    print(f"(1) noise ratio wn 100 / wn 50: {n100 / n50:.2f}; 2^(3/2) = {2**1.5:.2f} ({why})")
    truth = data.true_alpha is not None
    if truth:
        s10 = derivative_study(data, 10.0)
        peak = np.abs(apply(s10["Dd"], data.gyr)[data.motion]).max()
        print(f"(2) wn  10.0 rad/s: RMS error {s10['rms_filtered']:.2f} rad/s^2 (raw difference {s10['rms_raw']:.2f}); "
              f"largest value {100 * peak / np.abs(data.true_alpha[data.motion]).max():.0f} % of the truth's; "
              f"delay {1e3 * s10['delay']:.0f} ms")
    lm = derivative_landmarks(wn=80.0, fs=data.fs)
    print(f"(3) wn 80 at {data.fs:g} Hz: s H(s) is 1 dB under s at {lm['below_s_1db']:.0f} rad/s, 3 dB under at "
          f"{lm['below_s_3db']:.0f} rad/s ({lm['below_s_3db'] / 80:.2f} wn); peak {lm['peak_gain']:.1f} per s at "
          f"{lm['peak_omega']:.0f} rad/s; s H(z) differs from s H(s) by 1 dB from {lm['discrete_1db']:.0f} rad/s "
          f"(Nyquist {data.nyquist:.0f} rad/s); at 0.995 Nyquist: s H(s) {lm['near_nyquist_c_db']:+.1f} dB, "
          f"s H(z) {lm['near_nyquist_d_db']:+.1f} dB")
    moved = [derivative_landmarks(wn=w, fs=data.fs) for w in (40.0, 160.0)]
    print("(3) moving wn: s H(s) is 3 dB under s at " + ", ".join(
        f"{m['below_s_3db']:.0f} rad/s for wn {m['wn']:.0f} ({m['below_s_3db'] / m['wn']:.2f} wn)" for m in moved)
        + " (in proportion to wn); s H(z) parts from s H(s) by 1 dB from " + ", ".join(
        f"{m['discrete_1db']:.0f} rad/s for wn {m['wn']:.0f}" for m in moved))
    if truth:
        wns = np.arange(10.0, 201.0, 5.0)
        grid = derivative_errors(data, wns)
        k = int(np.argmin(grid["rms"]))
        rms_raw = derivative_study(data, 80.0)["rms_raw"]
        print(f"(4) best wn {grid['wn'][k]:.0f} rad/s: RMS error {grid['rms'][k]:.3f} rad/s^2; the raw difference's "
              f"{rms_raw:.3f} rad/s^2 is {rms_raw / grid['rms'][k]:.1f} times that")
        say_best(wns, grid["rms"], rms_raw, data)
    else:
        print("(2) and (4) need a truth; this recording has none")
    for z in (1.0, 0.4):
        st, lz = derivative_study(data, 50.0, zeta=z), derivative_landmarks(50.0, data.fs, zeta=z)
        error = f", RMS error {st['rms_filtered']:.3f} rad/s^2" if truth else ""
        print(f"(5) wn 50, zeta {z:.1f}: noise at rest {st['noise_filtered']:.3f} rad/s^2, delay "
              f"{1e3 * st['delay']:4.1f} ms, largest |s H| / w {lz['peak_over_s']:.2f}, step overshoot "
              f"{lz['step_overshoot_pct']:.0f} %" + error)


def choose(rec: Recording) -> tuple[Recording, object]:
    """Lesson 04's one line: :func:`imu_lab.lessons.choose`, then lesson 03's gyroscope fallback (a recording
    without a gyroscope says so and the simulated session stands in)."""
    from .lesson03 import choose as choose03

    return choose03(rec, lesson="04")


def pitch_rate(rec: Recording, part) -> LessonData:
    """The pitch rate q of ``rec`` at rest and while moving (3 s time plots), as the lesson uses it."""
    from .lesson03 import prepare

    return prepare(rec, motion=part.sweep, rest=part.rest, axis=1, window_s=3.0)


# --------------------------------------------------------------------------------------
# The exercise: the central difference
# --------------------------------------------------------------------------------------
def central_reference(x, fs: float) -> np.ndarray:
    """The exercise's reference: the central difference ``(x[n+1] - x[n-1]) fs / 2`` at the inner samples.

    Samples 1 .. N-2 of :func:`imu_lab.filters.finite_difference` with ``kind="central"``
    (``numpy.gradient``), so N-2 rows for N samples; (N,) or (N, 3).
    """
    return finite_difference(x, fs, "central")[1:-1]


def fresh_rates(n: int = 6, rng=None) -> list[tuple[np.ndarray, float]]:
    """``n`` fresh ``(x, fs)`` for the exercise's self-check: gyro-like rates, drawn at random each call.

    ``fs`` log-uniform from 50 to 2000 Hz, 20 to 300 samples, (N,) or (N, 3) at random: a sum of
    three sinusoids (0.1 to 3 rad/s, up to 0.4 of Nyquist) plus white noise of 0.01 rad/s.
    Unseeded unless ``rng`` (a numpy Generator or a seed) is given.
    """
    rng = np.random.default_rng(rng)
    out = []
    for k in range(int(n)):
        fs = float(np.exp(rng.uniform(np.log(50.0), np.log(2000.0))))
        size = int(rng.integers(20, 301))
        t = np.arange(size) / fs
        cols = 3 if k % 2 else 1
        x = np.zeros((size, cols))
        for c in range(cols):
            for _ in range(3):
                w = rng.uniform(0.0, 0.4 * np.pi * fs)
                x[:, c] += rng.uniform(0.1, 3.0) * np.sin(w * t + rng.uniform(0, 2 * np.pi))
        x += 0.01 * rng.standard_normal(x.shape)
        out.append((x[:, 0] if cols == 1 else x, fs))
    return out


def central_gain_reference(fs: float) -> float:
    """The exercise's second reference: the standard deviation of the central difference of white noise of
    standard deviation 1 per sample, ``fs / sqrt 2`` (two independent samples, each weighted ``fs / 2``)."""
    return float(fs) / np.sqrt(2.0)


def fresh_sample_rates(n: int = 6, rng=None) -> list[tuple[float]]:
    """``n`` fresh ``(fs,)`` for the noise-gain self-check: log-uniform from 20 to 5000 Hz, unseeded unless
    ``rng`` (a numpy Generator or a seed) is given."""
    rng = np.random.default_rng(rng)
    return [(float(np.exp(rng.uniform(np.log(20.0), np.log(5000.0)))),) for _ in range(int(n))]


def central_on_data(func, data: LessonData, gain=None) -> None:
    """Run the student's central difference on the recording's pitch rate: its noise at rest and its error.

    ``gain`` (the student's ``my_central_gain``, optional): its noise gain at the recording's rate times the
    gyro's sigma is printed beside the measured noise, as the student's prediction (nothing else predicts it)."""
    _lesson_data(data, "central_on_data")
    got = func(data.gyr, data.fs) if callable(func) else func
    if got is None or got is Ellipsis:
        print("write my_central in the exercise cell first; then this runs it on the recording")
        return
    yours = np.asarray(got, dtype=float)
    if yours.shape != (data.gyr.size - 2,):
        print(f"my_central returns shape {yours.shape} for the {data.gyr.size} samples of the recording; the "
              f"central difference at the inner samples has {data.gyr.size - 2}")
        return
    raw = finite_difference(data.gyr, data.fs)[1:-1]
    rest = slice(data.rest.start - 1, data.rest.stop - 1)  # the inner samples start one row later
    sigma = data.noise_std
    g = gain(data.fs) if callable(gain) else None
    if g is None or g is Ellipsis:
        predicted = "write my_central_gain to set your prediction beside it"
    elif np.size(g) == 1 and np.isfinite(np.asarray(g, dtype=float)).all():
        predicted = f"your my_central_gain x sigma = {float(np.asarray(g, dtype=float).ravel()[0]) * sigma:.3f}"
    else:
        predicted = "my_central_gain(fs) should return one number"
    print(f"noise at rest: central difference {np.std(yours[rest]):.3f} rad/s^2 ({predicted}), backward "
          f"difference {np.std(raw[rest]):.3f} rad/s^2 (sqrt 2 fs sigma = {np.sqrt(2) * data.fs * sigma:.3f})")
    if data.true_alpha is not None:
        mot = slice(data.motion.start - 1, data.motion.stop - 1)
        truth = data.true_alpha[1:-1][mot]
        print(f"RMS error against the truth while moving: central difference {_rms(yours[mot] - truth):.3f}, "
              f"backward difference {_rms(raw[mot] - truth):.3f} rad/s^2")


# --------------------------------------------------------------------------------------
# 04 Angular acceleration
# --------------------------------------------------------------------------------------
def _q1_noise(ask):
    data = _key_data(ask, axis=1, window_s=3.0)
    sigma = data.noise_std
    s80 = derivative_study(data, wn=80.0)
    lines = [f"gyro noise at rest sigma = {1e3 * sigma:.2f} mrad/s per sample",
             f"raw difference: std {s80['noise_raw']:.3f} rad/s^2 (sqrt 2 fs sigma = "
             f"{np.sqrt(2) * data.fs * sigma:.3f})",
             f"s H(s), wn 80: std {s80['noise_filtered']:.3f} rad/s^2, "
             f"{s80['noise_raw'] / s80['noise_filtered']:.1f} times less",
             "differentiating multiplies each frequency by omega: the white noise's top end grows most"]
    return lines, {"sigma": sigma, "noise_raw": s80["noise_raw"], "noise_filtered": s80["noise_filtered"],
                   "ratio": s80["noise_raw"] / s80["noise_filtered"]}


def _q2_cutoff(ask):
    data = _key_data(ask, axis=1, window_s=3.0)
    lines, values = [], {}
    for wn in (10.0, 50.0, 100.0):
        s = derivative_study(data, wn)
        lines.append(f"wn {wn:5.1f} rad/s: noise at rest {s['noise_filtered']:.3f} rad/s^2, delay "
                     f"{1e3 * s['delay']:5.1f} ms")
        values[f"noise_{wn:g}"] = s["noise_filtered"]
        values[f"delay_{wn:g}_ms"] = 1e3 * s["delay"]
    ratio = values["noise_100"] / values["noise_50"]
    lines.append(f"noise ratio wn 100 / wn 50: {ratio:.2f}; 2^(3/2) = {2**1.5:.2f}: raising wn lets noise in "
                 "(as wn^1.5), lowering it adds delay and cuts the peaks")
    values["ratio_100_50"] = ratio
    return lines, values


def _q3_best(ask):
    r, _ = ask.chosen()
    if "true_gyr" not in r.extras:
        raise _Missing("needs the true body rate to measure the error: extras['true_gyr'] (the simulated "
                       "session) or a reference attitude to derive it from (a BROAD trial); this recording has "
                       "neither")
    ask.standins("true body rate")
    data = _key_data(ask, axis=1, window_s=3.0)
    s80 = derivative_study(data, wn=80.0)
    grid = derivative_errors(data, np.arange(10.0, 201.0, 5.0))
    k = int(np.argmin(grid["rms"]))
    improvement = s80["rms_raw"] / grid["rms"][k]
    lines = [f"RMS error against the truth while moving: raw difference {s80['rms_raw']:.3f} rad/s^2, s H(s) "
             f"with wn 80 {s80['rms_filtered']:.3f} rad/s^2",
             f"best wn on 10, 15, ..., 200 rad/s: {grid['wn'][k]:.0f} rad/s, RMS error {grid['rms'][k]:.3f} "
             f"rad/s^2; the raw difference's error is {improvement:.1f} times that"]
    return lines, {"rms_raw": s80["rms_raw"], "rms_filtered_80": s80["rms_filtered"],
                   "best_wn": float(grid["wn"][k]), "best_rms": float(grid["rms"][k]), "improvement": improvement}


def _q4_central(ask):
    data = _key_data(ask, axis=1, window_s=3.0)
    c = central_reference(data.gyr, data.fs)
    b = finite_difference(data.gyr, data.fs)[1:-1]
    rest = slice(data.rest.start - 1, data.rest.stop - 1)
    sigma = data.noise_std
    nc, nb = float(np.std(c[rest])), float(np.std(b[rest]))
    lines = ["y[n] = (x[n+1] - x[n-1]) fs / 2 at n = 1 .. N-2: (x[2:] - x[:-2]) * fs / 2",
             "its noise gain (my_central_gain): two independent samples weighted fs / 2 each, variance 2 (fs / 2)^2, "
             "so fs / sqrt 2 per unit of sigma",
             f"noise at rest: central {nc:.3f} rad/s^2 (fs sigma / sqrt 2 = {data.fs * sigma / np.sqrt(2):.3f}), "
             f"backward {nb:.3f} rad/s^2 ({nb / nc:.2f} times the central's; 2 for white noise, as the central "
             "difference's gain sin(w T) / T falls back to 0 at Nyquist); it needs the next sample (acausal, one "
             "sample late if run live)"]
    return lines, {"noise_central": nc, "noise_backward": nb}


QUESTIONS = (("Noise of the raw and the filtered derivative at rest", _q1_noise),
             ("What raising or lowering the cut-off does", _q2_cutoff),
             ("The best cut-off against the truth", _q3_best),
             ("The central difference, written by hand", _q4_central))


def key(rec: Recording) -> dict[str, Answer]:
    """Lesson 04 (pitch rate q): noise of the raw and filtered derivative, the cut-off's trade, the best cut-off."""
    return answer_key(rec, QUESTIONS)
