"""Lesson 02, gyro integration and drift: the drift experiment, bias tuning, Allan and spectrum figures."""

from __future__ import annotations

from functools import lru_cache

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import FuncFormatter

from .. import drift, gyro, noise
from .. import heading as hd
from ..drift import _density, bias_drift, crossover_time, random_walk_drift, total_drift
from ..gyro import _DPS, _seconds, _times, integrate
from ..noise import FLICKER_FLOOR, allan_white
from ..recordings.recording import Recording
from ..rotations import quat_angle, quat_to_euler
from ..validate import IMULabError, finite, numbers, positive
from . import parts as lessons
from .answers import Answer, _deg, _finite_ref, _fmt3, _Missing, _needs_reference, answer_key
from .figures import Live, _steps
from .lesson00 import GYRO_MOTION, _needs_gyro


@lru_cache(maxsize=8)
def _unit_walks(n_runs: int, n: int, fs: float, seed: int) -> np.ndarray:
    """Rectangle-rule integrals of white noise of unit density (1 /sqrt(Hz)), (n_runs, n), read-only.

    Cached so that a slider moving the bias or the noise density only rescales them.
    """
    rng = np.random.default_rng(seed)
    walks = np.zeros((n_runs, n))
    np.cumsum(rng.standard_normal((n_runs, n - 1)) / np.sqrt(fs), axis=1, out=walks[:, 1:])
    walks.flags.writeable = False
    return walks


def drift_demo(
    bias: float, noise_density: float, duration: float = 60.0, fs: float = 100.0, n_runs: int = 200, seed: int = 0
) -> dict:
    """Integrate a gyro at rest (``y = b + n``) ``n_runs`` times and hold the errors against the prediction.

    The rate is ``bias`` (rad/s) plus white noise of density ``noise_density``
    (rad/s/sqrt(Hz), per-sample std ``N sqrt(fs)``); each run is integrated from 0 by the
    rectangle rule. Returns a dict of arrays: ``t`` (s), ``runs`` (n_runs, n) angle
    errors (rad), ``rms`` and ``mean`` over the runs, and the predictions ``bias_line``
    (``b t``), ``walk`` (``N sqrt(t)``) and ``total``. ``n_runs`` times the number of samples
    may be at most 10^7 (80 MB of angles; the default is 1.2 x 10^6).
    """
    duration, fs = _seconds(duration, "duration"), positive(fs, "fs", "Hz")
    bias = float(finite(numbers(bias, "bias"), "bias"))
    noise_density = _density(noise_density)
    if not isinstance(n_runs, int | np.integer) or isinstance(n_runs, bool) or n_runs < 2:
        raise IMULabError(f"n_runs must be a whole number of runs, at least 2; got {n_runs!r}")
    size, limit = float(n_runs) * (np.round(duration * fs) + 1.0), 10**7  # floats: 1e300 s must not overflow an int
    if size > limit:
        raise IMULabError(
            f"drift_demo would hold {int(n_runs)} runs x {size / n_runs:.4g} samples = {size:.3g} angles "
            f"({8e-9 * size:.3g} GB, and as much again for each result), more than the {limit:.0e} it allows: use "
            "fewer runs (200 give the rms to within about 5 %), a shorter duration or a lower fs")
    n = int(round(duration * fs)) + 1
    t = np.arange(n) / fs
    # integral of y = b + n is b t + N W(t), W the walk of unit density (drawn once per seed)
    runs = bias * t + noise_density * _unit_walks(n_runs, n, float(fs), seed)
    return {
        "t": t,
        "runs": runs,
        "rms": np.sqrt(np.mean(runs**2, axis=0)),
        "mean": runs.mean(axis=0),
        "bias_line": bias_drift(t, bias),
        "walk": random_walk_drift(t, noise_density),
        "total": total_drift(t, bias, noise_density),
    }


def fit_bias(t, rate, reference) -> float:
    """The constant bias (rad/s) that makes the integrated rate follow a reference angle best.

    Least squares on ``I(t) - b (t - t0) = ref(t) - ref(t0)``, with ``I`` the trapezoid
    integral of ``rate`` (rad/s, (N,)) and ``reference`` the true angle (rad, (N,),
    unwrapped)::

        b = sum((I - ref + ref_0) (t - t0)) / sum((t - t0)^2)

    This is what tuning the offset by hand until the curves lie on top of each other
    converges to.
    """
    w = numbers(rate, "rate")
    ref = numbers(reference, "reference")
    if w.ndim != 1 or ref.shape != w.shape:
        raise IMULabError(f"rate and reference must be 1-D arrays of equal length; got {w.shape} and {ref.shape}")
    finite(ref, "reference")
    t = _times(t, w.size)
    s = t - t[0]
    resid = integrate(w, t) - (ref - ref[0])
    return float(np.sum(resid * s) / np.sum(s * s))


def bias_tuning(t, rate, reference, bias: float) -> dict:
    """Integrate ``rate - bias`` (rad/s) from the reference's first value; compare with the reference (rad).

    Returns ``t``, ``angle``, ``reference`` (rad, unwrapped), ``error`` (rad) and the
    ``final_error`` and ``rms_error`` (rad).
    """
    ref = np.unwrap(finite(numbers(reference, "reference"), "reference"))
    bias = float(finite(numbers(bias, "bias"), "bias"))
    angle = integrate(numbers(rate, "rate") - bias, t, angle0=ref[0])
    err = angle - ref
    return {"t": np.asarray(t, float), "angle": angle, "reference": ref, "error": err,
            "final_error": float(err[-1]), "rms_error": float(np.sqrt(np.mean(err**2)))}


# --------------------------------------------------------------------------------------
# Figures (each returns the matplotlib Figure it drew)
# --------------------------------------------------------------------------------------
def show_integration(t, ref_quat, estimates: dict, title: str = ""):
    """Yaw (deg, unwrapped) and the total attitude error (deg) of integrated quaternions against the truth.

    ``estimates`` maps a label to (N, 4) quaternions on the same times ``t`` as ``ref_quat``.
    """
    fig, axs = plt.subplots(1, 2, figsize=(11, 3.8))
    axs[0].plot(t, np.degrees(np.unwrap(quat_to_euler(ref_quat)[2])), "k", lw=1.5, label="ground truth")
    for label, q in estimates.items():
        axs[0].plot(t, np.degrees(np.unwrap(quat_to_euler(q)[2])), lw=0.9, label=label)
        axs[1].plot(t, np.degrees(quat_angle(q, ref_quat)), lw=0.9, label=label)
    axs[0].set(xlabel="time (s)", ylabel="yaw psi (deg)", title="yaw")
    if title:  # once, above both panels: a long recording name would run into the right panel's title
        fig.suptitle(title, fontsize=10)
    axs[1].set(xlabel="time (s)", ylabel="attitude error (deg)", yscale="log",
               title="angle between estimate and truth")
    axs[0].legend(fontsize=8, loc="best")
    axs[1].legend(fontsize=8, loc="best")
    fig.tight_layout()
    return fig


def show_drift(bias_dps: float = 0.005, noise_dps_rthz: float = 0.015, duration: float = 60.0, seed: int = 0):
    """The drift slider's figure: runs of an integrated gyro at rest, and rms error against the prediction."""
    return drift_figure(bias_dps, noise_dps_rthz, duration, seed).fig


def _decades(v) -> tuple[float, float]:
    """Whole decades around the positive values of ``v``."""
    v = v[np.isfinite(v) & (v > 0)]
    return 10.0 ** np.floor(np.log10(v.min())), 10.0 ** np.ceil(np.log10(v.max()))


def drift_figure(bias_dps: float = 0.005, noise_dps_rthz: float = 0.015, duration: float = 60.0,
                 seed: int = 0) -> Live:
    """:func:`show_drift`'s figure, with an ``update(bias_dps, noise_dps_rthz)`` for the sliders."""
    fig, axs = plt.subplots(1, 2, figsize=(11, 3.8))
    ax0, ax = axs
    runs = ax0.plot(np.zeros((2, 8)), lw=0.6, color="0.6")
    (bias0,) = ax0.plot([], [], "tab:red", lw=1.5, label="b t")
    walks = [ax0.plot([], [], "tab:blue", lw=1.2, ls="--", label="b t +/- N sqrt(t)" if s == 1 else None)[0]
             for s in (1, -1)]
    ax0.set(xlabel="time (s)", ylabel="angle error (deg)",
            title="8 simulated runs: a gyro at rest, integrated (y = b + n)")
    ax0.legend(fontsize=8, loc="upper left")
    ax.set(xscale="log", yscale="log")
    (rms,) = ax.plot([], [], "k", lw=1.8, label="rms over 200 runs (measured)")
    (total,) = ax.plot([], [], "tab:purple", lw=1.0, ls=":", label="prediction sqrt((bt)^2 + N^2 t)")
    (bias1,) = ax.plot([], [], "tab:red", lw=1.0, label="b t  (slope 1)")
    (walk1,) = ax.plot([], [], "tab:blue", lw=1.0, ls="--", label="N sqrt(t)  (slope 1/2)")
    # b = 0 and N = 0: every curve is 0, which log axes cannot show
    zero = ax.text(0.5, 0.5, "b = 0 and N = 0:\nthe error stays 0", transform=ax.transAxes, ha="center",
                   va="center", fontsize=9)
    cross = ax.axvline(1.0, color="0.5", lw=0.8)
    cross_text = ax.text(1.0, 1.0, "", fontsize=8, va="bottom")
    ax.set(xlabel="time (s)", ylabel="rms angle error (deg)")
    title = ax.set_title(" ", fontsize=10)
    ax.minorticks_off()  # hundreds of minor tick artists on log axes cost more than the curves
    for axis in (ax.xaxis, ax.yaxis):  # plain numbers (0.01, 1, 100): typesetting 10^k labels costs 13 ms a redraw
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    # fixed margins: tight_layout would measure every log-axis tick label, doubling the redraw time
    fig.subplots_adjust(left=0.07, right=0.985, bottom=0.14, top=0.91, wspace=0.22)
    shown = {}  # which curves the legend lists (it is redrawn when that changes)

    def update(bias_dps, noise_dps_rthz):
        d = drift_demo(bias_dps * _DPS, noise_dps_rthz * _DPS, duration=duration, seed=seed)
        t = d["t"]
        step = max(1, t.size // 1500)  # a screen shows no more detail than this
        for line, run in zip(runs, np.degrees(d["runs"][:8, ::step]), strict=True):
            line.set_data(t[::step], run)
        b, w = np.degrees(d["bias_line"]), np.degrees(d["walk"])
        bias0.set_data(t, b)
        for s, line in zip((1, -1), walks, strict=True):
            line.set_data(t, b + s * w)
        lo = min(0.0, float(np.min([line.get_ydata().min() for line in (*runs, walks[1])])))
        hi = max(0.0, float(np.max([line.get_ydata().max() for line in (*runs, walks[0])])))
        ax0.set_xlim(0.0, t[-1])
        ax0.set_ylim(-_steps(-1.05 * lo) if lo < 0 else 0.0, _steps(1.05 * hi) if hi > 0 else 1.0)
        k = np.unique(np.geomspace(1, t.size - 1, 400).astype(int))  # log-spaced points suffice on log axes
        some = bool(np.any(d["total"] > 0))
        curves = ((rms, d["rms"], some), (total, d["total"], some), (bias1, np.abs(d["bias_line"]), bias_dps != 0),
                  (walk1, d["walk"], noise_dps_rthz != 0))
        for line, y, on in curves:
            line.set_data(t[k], np.degrees(y[k]))
            line.set_visible(on)
        zero.set_visible(not some)
        ax.set_xlim(t[1], t[-1])
        seen = np.degrees(np.concatenate([y[k] for _, y, on in curves if on])) if some else None
        ax.set_ylim(*(_decades(seen) if some else (1e-3, 1.0)))
        tx = crossover_time(bias_dps, noise_dps_rthz) if bias_dps and noise_dps_rthz else np.inf
        cross.set_visible(bool(t[1] < tx < t[-1]))
        cross_text.set_visible(cross.get_visible())
        if cross.get_visible():
            cross.set_xdata([tx, tx])
            cross_text.set_position((tx, ax.get_ylim()[0]))
            cross_text.set_text(f" t* = {tx:.3g} s")
        title.set_text(f"200 simulated runs: b = {bias_dps:g} deg/s, N = {noise_dps_rthz:g} deg/s/sqrt(Hz)")
        listed = tuple(line.get_visible() for line, _, _ in curves)
        if shown.get("listed") != listed:
            if ax.get_legend() is not None:
                ax.get_legend().remove()
            if any(listed):
                ax.legend(handles=[line for line, _, on in curves if on], fontsize=8, loc="upper left")
            shown["listed"] = listed
            return True
        return False

    update(bias_dps, noise_dps_rthz)
    return Live(fig, update, moving=(*runs, bias0, *walks, rms, total, bias1, walk1, zero, cross, cross_text, title))


def drift_explorer():
    """Sliders for the bias (steps of 0.0001 deg/s) and the noise density (0.001 deg/s/sqrt(Hz)), drawing
    :func:`show_drift`."""
    from .widgets import explorer, slider

    return explorer(
        drift_figure,
        bias_dps=_fine(slider(0.005, 0.0, 0.1, 0.0001, "bias b", "deg/s"), ".4f"),
        noise_dps_rthz=_fine(slider(0.015, 0.0, 0.1, 0.001, "noise density N", "deg/s/sqrt(Hz)"), ".3f"),
    )


def _fine(s, fmt: str):
    """A slider whose readout shows ``fmt`` (the default ".2f" would show 0.005 as 0.01)."""
    s.readout_format = fmt
    return s


def show_bias_tuning(t, rate, reference, bias_dps: float = 0.0, title: str = ""):
    """The exercise's figure: the angle integrated with your bias against the reference, and the error."""
    return bias_tuning_figure(t, rate, reference, bias_dps, title).fig


def bias_tuning_figure(t, rate, reference, bias_dps: float = 0.0, title: str = "") -> Live:
    """:func:`show_bias_tuning`'s figure, with an ``update(bias_dps)`` for the slider."""
    d = bias_tuning(t, rate, reference, 0.0)
    fig, axs = plt.subplots(1, 2, figsize=(11, 3.8))
    axs[0].plot(d["t"], np.degrees(d["reference"]), "k", lw=1.5, label="reference")
    (angle,) = axs[0].plot(d["t"], np.degrees(d["angle"]), "tab:orange", lw=1.0, label="integrated, your bias")
    axs[0].set(xlabel="time (s)", ylabel="angle (deg)")
    if title:  # above both panels, clear of the right panel's title
        fig.suptitle(title, fontsize=10)
    axs[0].legend(fontsize=8, loc="best")
    (error,) = axs[1].plot(d["t"], np.degrees(d["error"]), "tab:orange", lw=1.0)
    axs[1].axhline(0, color="k", lw=0.5)
    axs[1].set(xlabel="time (s)", ylabel="error (deg)")
    tail = axs[1].set_title(" ")
    fig.tight_layout()

    def update(bias_dps):
        d = bias_tuning(t, rate, reference, bias_dps * _DPS)
        angle.set_ydata(np.degrees(d["angle"]))
        error.set_ydata(np.degrees(d["error"]))
        # symmetric about 0 and at least +/-1 deg, so that a tenth of a degree of noise does not fill the panel;
        # in steps of 1, 2, 5, 10, ... so that a move redraws the axis only now and then
        lim = _steps(max(1.0, 1.1 * float(np.max(np.abs(np.degrees(d["error"]))))))
        axs[1].set_ylim(-lim, lim)
        end, rms = np.degrees(d["final_error"]), np.degrees(d["rms_error"])
        tail.set_text(f"bias {bias_dps:.3f} deg/s: error at the end {end:+.2f} deg, rms {rms:.2f} deg")

    update(bias_dps)
    return Live(fig, update, moving=(angle, error, tail))


def bias_tuning_explorer(t, rate, reference, title: str = "", limit_dps: float = 5.0):
    """A bias slider (deg/s, +/- ``limit_dps``) drawing :func:`show_bias_tuning`."""
    from .widgets import explorer, slider

    def draw(bias_dps):
        return bias_tuning_figure(t, rate, reference, bias_dps, title)

    return explorer(draw, bias_dps=slider(0.0, -limit_dps, limit_dps, 0.01, "your bias", "deg/s"))


# --------------------------------------------------------------------------------------
# Figures (each returns the matplotlib Figure it drew)
# --------------------------------------------------------------------------------------
def show_allan(taus, adev, model=None, arw=None, bias_instability=None, title: str = "", axes=("x", "y", "z")):
    """Allan deviation (deg/s) of gyro rates (rad/s), with the read-offs and an optional model curve.

    ``adev`` is (M,) or (M, k); ``model`` (rad/s, (M,)) is drawn dashed; ``arw`` (rad/s/sqrt(Hz))
    draws the slope -1/2 line through ``N`` at 1 s; ``bias_instability`` (rad/s) the floor 0.664 B.
    """
    taus = np.asarray(taus, float)
    a = np.degrees(np.asarray(adev, float).reshape(taus.size, -1))
    fig, ax = plt.subplots(figsize=(7, 4.6))
    for j in range(a.shape[1]):
        ax.loglog(taus, a[:, j], "o-", ms=3, lw=1, label=f"gyro {axes[j]}" if a.shape[1] > 1 else "measured")
    if model is not None:
        ax.loglog(taus, np.degrees(model), "k--", lw=1.2, label="model of the simulated sensor")
    if arw is not None:
        ax.loglog(taus, np.degrees(allan_white(taus, arw)), color="tab:purple", lw=0.9,
                  label=f"slope -1/2: N = {np.degrees(arw):.4f} deg/s/sqrt(Hz)")
        ax.plot([1.0], [np.degrees(arw)], "s", color="tab:purple")
    if bias_instability is not None:
        ax.axhline(np.degrees(FLICKER_FLOOR * bias_instability), color="tab:brown", lw=0.9,
                   label=f"floor 0.664 B: B = {np.degrees(bias_instability) * 3600:.1f} deg/h")
    ax.set(xlabel="cluster time tau (s)", ylabel="Allan deviation (deg/s)", title=title)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    return fig


def show_psd(f, p, density=None, title: str = "", axes=("x", "y", "z")):
    """Amplitude spectrum ``sqrt(P)`` (deg/s/sqrt(Hz)) of gyro rates (rad/s), with ``sqrt(2) N`` if given."""
    f = np.asarray(f, float)
    asd = np.degrees(np.sqrt(np.asarray(p, float).reshape(f.size, -1)))
    fig, ax = plt.subplots(figsize=(7, 3.8))
    for j in range(asd.shape[1]):
        ax.loglog(f[1:], asd[1:, j], lw=0.8, label=f"gyro {axes[j]}" if asd.shape[1] > 1 else "measured")
    if density is not None:
        lvl = np.degrees(np.sqrt(2.0) * np.max(np.atleast_1d(density)))
        ax.axhline(lvl, color="k", ls="--", lw=1, label=f"sqrt(2) N = {lvl:.4f} deg/s/sqrt(Hz)")
        ax.set_ylim(lvl / 5, lvl * 5)  # a decade around the white level: flat is flat
    ax.set(xlabel="frequency (Hz)", ylabel="amplitude spectrum (deg/s/sqrt(Hz))", title=title)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------------------
# What a real recording lacks or holds beyond the simulated session
# --------------------------------------------------------------------------------------
def with_gyro(rec: Recording, part) -> tuple[Recording, object]:
    """:func:`lessons.with_gyro <imu_lab.lessons.parts.with_gyro>` for lesson 02, which integrates the gyro's rates."""
    return lessons.with_gyro(rec, part, "02", GYRO_MOTION)


def choose(rec: Recording) -> tuple[Recording, object]:
    """Lesson 02's one line: :func:`lessons.choose <imu_lab.lessons.parts.choose>`, then :func:`with_gyro` (a
    recording without a gyroscope says so and the simulated session stands in)."""
    return with_gyro(*lessons.choose(rec))


def quiet_rest(rest: Recording, verbose: bool = True) -> Recording:
    """``rest`` without the start (or end) of a motion at its edges (:func:`imu_lab.drift.quiet_span`).

    Prints what it cuts (if ``verbose``), and nothing when the whole segment is still (as on the simulated session).
    """
    i0, i1 = drift.quiet_span(rest.gyr, rest.t)
    if (i0, i1) == (0, len(rest)):
        if verbose:
            _say_jolts(rest, i0, i1)
        return rest
    if not verbose:
        return rest.between(rest.t[i0], rest.t[i1 - 1])
    cut = np.r_[np.arange(i0), np.arange(i1, len(rest))]
    dev = float(np.max(np.abs(_deg(rest.gyr[cut] - np.median(rest.gyr, axis=0)))))
    edges = [f"its first {rest.t[i0] - rest.t[0]:.2f} s" if i0 else "",
             f"its last {rest.t[-1] - rest.t[i1 - 1]:.2f} s" if i1 < len(rest) else ""]
    print(f"the rest segment ({rest.t[0]:.1f} s to {rest.t[-1]:.1f} s) holds the edge of a motion in "
          f"{' and '.join(e for e in edges if e)} (the gyro up to {dev:.1f} deg/s off its level there): the noise "
          f"figures below use {rest.t[i0]:.2f} s to {rest.t[i1 - 1]:.2f} s")
    _say_jolts(rest, i0, i1)
    return rest.between(rest.t[i0], rest.t[i1 - 1])


def _say_cancelled(rec: Recording, part, bias, observed_deg: float, out: dict) -> None:
    """When the raw integral ends nearer the reference than the bias-removed one, print that this is cancellation."""
    raw = _deg(quat_angle(gyro.integrate_quat(rec.gyr, rec.t, rec.ref_quat[0]), rec.ref_quat))
    cor = _deg(quat_angle(gyro.integrate_quat(drift.remove_bias(rec.gyr, bias), rec.t, rec.ref_quat[0]), rec.ref_quat))
    out["raw_end_deg"] = float(raw[-1])
    if not observed_deg > raw[-1]:
        return
    t_rest = rec.segments[part.rest][1]
    i = max(int(np.searchsorted(rec.t, t_rest, side="right")) - 1, 0)
    print(f"  the raw integral (no bias removed) ends nearer the reference, {raw[-1]:.1f} deg against "
          f"{observed_deg:.2f} deg, though it was {raw[i]:.1f} deg off at the end of the rest "
          f"({t_rest - rec.t[0]:.0f} s in; "
          f"with the bias removed {cor[i]:.2f} deg) and up to {float(np.max(raw)):.1f} deg on the way: its bias's "
          "error and the errors that grow with the turning happen to have opposite signs here and partly cancel; "
          "that is chance, not accuracy")


def _say_jolts(rest: Recording, i0: int, i1: int, k: float = 6.0) -> None:
    """Print where, inside ``[i0, i1)``, the gyro departs from its level by over ``k`` robust standard deviations."""
    w = rest.gyr[i0:i1]
    dev = np.abs(w - np.median(w, axis=0))
    off = np.any(dev > k * 1.4826 * np.median(dev, axis=0), axis=1)
    if off.any():
        t = rest.t[i0:i1][off]
        print(f"inside the rest the gyro departs from its level by more than {k:g} standard deviations between "
              f"{t[0]:.2f} s and {t[-1]:.2f} s ({int(off.sum())} samples, up to "
              f"{float(_deg(dev[off].max())):.2f} deg/s): "
              "a knock or a small motion, which the peak-to-peak below includes")


def say_beyond_held_still(rec: Recording, part, bias, observed_deg: float, upper_deg: float) -> dict | None:
    """When the observed attitude error lies above the held-still prediction's range, print what that
    prediction leaves out, in this recording's own numbers; print nothing (and return None) when it does not.

    ``bias`` (rad/s) is the opening rest's estimate, ``observed_deg`` the error at the end with it removed,
    ``upper_deg`` the top of the predicted range. Two things a moving trial adds: the bias changes (measured
    again in the closing rest, if there is one: a bias moving steadily from one value to the other adds about
    ``|db| T / 2``), and errors that grow with the turning itself (scale factor, axis misalignment, timing
    against the reference), held against the total angle turned, ``integral |omega| dt``.
    """
    if not observed_deg > upper_deg:
        return None
    T = rec.duration
    turned = float(_deg(np.sum(np.linalg.norm(rec.gyr - bias, axis=1)[1:] * np.diff(rec.t))))
    out = {"turned_deg": turned, "fraction_of_turned": observed_deg / turned}
    print(f"the observed {observed_deg:.2f} deg lies above that range: the prediction is for a sensor held still, "
          "and this recording moves")
    if part.truth and np.all(np.isfinite(rec.ref_quat)):
        _say_cancelled(rec, part, bias, observed_deg, out)
    if part.rest_end:
        end = quiet_rest(rec.segment(part.rest_end), verbose=False)
        db = _deg(end.gyr.mean(axis=0) - bias)
        out["bias_change_dps"] = db
        out["bias_change_drift_deg"] = float(np.linalg.norm(db) * T / 2)
        print(f"  the bias measured again in the closing rest ({end.t[0]:.0f} s to {end.t[-1]:.0f} s) differs from the "
              f"opening one by {_fmt3(np.round(db, 4), '+.4f')} deg/s; a bias moving steadily from the one to the "
              f"other would add up to about {out['bias_change_drift_deg']:.2f} deg by the end")
    else:
        print("  there is no closing rest in this recording to measure the bias again, so how much it changed is "
              "unknown")
    print(f"  the body turned through {turned:.0f} deg in all (the integral of |omega|); errors that grow with the "
          "turning (the gyro's scale factor and axis misalignment, the timing between the gyro and the reference) are "
          f"not in the prediction: the observed error is {100 * observed_deg / turned:.3f} % of that angle")
    return out


# --------------------------------------------------------------------------------------
# The exercises: fresh inputs each run, and the package's functions as the reference
# --------------------------------------------------------------------------------------
def _rng(rng):
    return np.random.default_rng() if rng is None else rng


def fresh_rates(n: int = 6, rng=None) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` fresh ``(t, w)`` pairs: sample times (s, uneven steps of 2 to 20 ms) and a rate (rad/s).

    Drawn at random on every call (``rng`` for a repeatable draw): a smooth rate (a few sines and
    a ramp) plus white noise, 20 to 300 samples, the first time anywhere in 0 to 100 s.
    """
    rng = _rng(rng)
    out = []
    for _ in range(n):
        size = int(rng.integers(20, 301))
        t = float(rng.uniform(0.0, 100.0)) + np.concatenate([[0.0], np.cumsum(rng.uniform(0.002, 0.02, size - 1))])
        s = t - t[0]
        w = (rng.uniform(-2.0, 2.0) + rng.uniform(-1.0, 1.0) * s
             + rng.uniform(0.2, 2.0) * np.sin(2 * np.pi * rng.uniform(0.2, 3.0) * s + rng.uniform(0, 2 * np.pi))
             + 0.05 * rng.standard_normal(size))
        out.append((t, w))
    return out


def rectangle_reference(t, w) -> np.ndarray:
    """The exercise's reference: ``gyro.integrate(w, t, method="rectangle")`` (rad, one per sample, from 0)."""
    return integrate(w, t, method="rectangle")


def trapezoid_reference(t, w) -> np.ndarray:
    """The exercise's reference: ``gyro.integrate(w, t, method="trapezoid")`` (rad, one per sample, from 0)."""
    return integrate(w, t, method="trapezoid")


def fresh_still(n: int = 6, rng=None) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` fresh ``(gyr, still)`` pairs: gyro readings (rad/s, (N, 3)) and a True/False mask of the still samples.

    Each has a known bias (up to 5 deg/s per axis, the ICM-20948's tolerance), white noise of
    0.01 to 0.5 deg/s per sample, and motion (turns of up to 90 deg/s) outside one still stretch
    that starts anywhere: the mean of all samples is not the bias, the mean of the still ones is.
    """
    rng = _rng(rng)
    out = []
    for _ in range(n):
        size = int(rng.integers(200, 2001))
        a = int(rng.integers(0, size // 2))
        b = int(rng.integers(a + 50, size + 1))
        still = np.zeros(size, bool)
        still[a:b] = True
        bias = np.radians(rng.uniform(-5.0, 5.0, 3))
        motion = np.radians(rng.uniform(-90.0, 90.0, 3)) * np.sin(np.linspace(0, rng.uniform(3, 30), size))[:, None]
        gyr = bias + np.where(still[:, None], 0.0, motion) + np.radians(rng.uniform(0.01, 0.5)) * \
            rng.standard_normal((size, 3))
        out.append((gyr, still))
    return out


def bias_reference(gyr, still) -> np.ndarray:
    """The exercise's reference: ``drift.estimate_bias(gyr, still).bias``, the mean reading of the still samples."""
    return drift.estimate_bias(gyr, still).bias


def fresh_noise(n: int = 6, rng=None) -> list[tuple[np.ndarray, int]]:
    """``n`` fresh ``(y, m)`` pairs for the Allan exercise: a rate record and a cluster size (samples).

    White noise (std 0.5 to 2) or a random walk (its cumulative sum), 300 to 5000 samples, with
    an offset; ``m`` between 1 and a third of the record, so that the last cluster is often partial.
    """
    rng = _rng(rng)
    out = []
    for k in range(n):
        size = int(rng.integers(300, 5001))
        y = rng.uniform(0.5, 2.0) * rng.standard_normal(size)
        if k % 2:
            y = np.cumsum(y) / np.sqrt(size)
        m = int(rng.integers(1, size // 3 + 1))
        out.append((y + rng.uniform(-3.0, 3.0), m))
    return out


def allan_reference(y, m) -> float:
    """The exercise's reference: :func:`imu_lab.noise.allan_nonoverlapping` of one rate record."""
    return noise.allan_nonoverlapping(y, m)


# --------------------------------------------------------------------------------------
# What the lesson's cells call on the recording
# --------------------------------------------------------------------------------------
def bias_at_rest(rec: Recording, part) -> drift.BiasEstimate:
    """Find the still stretches, print them and the bias from the first (mean reading there); return the estimate."""
    rest = rec.segment(part.rest)
    print("mean gyro reading in the opening rest (deg/s):", np.round(_DPS_INV * rest.gyr.mean(axis=0), 3))
    found, est = _opening_bias(rec)
    print("still stretches found (s):", [(round(a, 3), round(b, 3)) for a, b in found.segments])
    print("bias from the opening rest (deg/s):", np.round(_DPS_INV * est.bias, 4),
          "+/-", np.round(_DPS_INV * est.stderr, 4))
    return est


_DPS_INV = 180.0 / np.pi


def attitude_drift(rec: Recording, part, est) -> dict | None:
    """Integrate the raw and the bias-corrected gyro from the true attitude; print the errors (:func:`show_drift_run`
    draws them).

    First the predicted range for a sensor held still (bias uncertainty times t, the random walk,
    and for the simulated sensor its bias wander); then, where the recording has a reference, the
    observed errors after the opening rest and at the end, and a sentence when the observed error lies
    above the range (:func:`say_beyond_held_still`). Without a reference, one sentence and None.
    """
    from scipy import stats

    from ..recordings.simulate import ICM20948

    T = rec.duration
    n_gyr = lessons.noise_density(rec, part)
    per_axis = total_drift(T, est.stderr, n_gyr)
    print(f"predicted 1-sigma drift after {T:.0f} s from the bias uncertainty and the random walk: "
          f"{_DPS_INV * per_axis[2]:.2f} deg per axis")
    if rec.simulated:
        spec = ICM20948.gyro
        found, _ = _opening_bias(rec)
        wander = drift.wander_drift(T, spec.bias_instability, spec.bias_corr_time,
                                    rest_s=found.segments[0][1] - rec.t[0])
        per_axis = np.hypot(per_axis, wander)
        print(f"the simulated bias wander ({3600 * _DPS_INV * spec.bias_instability:.0f} deg/h std, "
              f"{spec.bias_corr_time:.0f} s) adds {_DPS_INV * wander:.2f} deg per axis")
    lo, hi = _DPS_INV * np.sqrt(np.mean(per_axis**2)) * stats.chi(3).ppf([0.05, 0.95])
    print(f"predicted 3-axis attitude error of a sensor held still: 90 % of runs between {lo:.2f} and {hi:.2f} deg")
    if not part.compare("the attitude error of the raw and the corrected integral"):
        return None
    t_rest = rec.segment(part.rest).t[-1]
    q_raw = gyro.integrate_quat(rec.gyr, rec.t, rec.ref_quat[0])
    q_cor = gyro.integrate_quat(drift.remove_bias(rec.gyr, est.bias), rec.t, rec.ref_quat[0])
    err_raw = _DPS_INV * quat_angle(q_raw, rec.ref_quat)
    err_cor = _DPS_INV * quat_angle(q_cor, rec.ref_quat)
    for label, err, fmt in (("of the raw integral", err_raw, ".1f"), ("with the bias removed", err_cor, ".2f")):
        print(f"attitude error {label}: {format(err[rec.t <= t_rest][-1], fmt)} deg after "
              f"{t_rest - rec.t[0]:.0f} s, {format(err[-1], fmt)} deg after {T:.0f} s")
    if err_cor[-1] <= hi:  # above the range, say_beyond_held_still says so and why
        print(f"the corrected error at the end lies {'inside' if err_cor[-1] >= lo else 'below'} the held-still range")
    said = say_beyond_held_still(rec, part, est.bias, err_cor[-1], hi)
    return {"raw_end": float(err_raw[-1]), "cor_end": float(err_cor[-1]), "lo": float(lo), "hi": float(hi),
            "beyond": said, "q_raw": q_raw, "q_cor": q_cor}


def show_drift_run(rec: Recording, run: dict | None):
    """The figure of :func:`attitude_drift`'s run (yaw and attitude error against the reference); None without one."""
    if run is None:  # attitude_drift has said why
        return None
    return show_integration(rec.t, rec.ref_quat, {"raw gyro": run["q_raw"], "bias removed": run["q_cor"]},
                            title=rec.label)


def opening_bias(rec: Recording) -> np.ndarray:
    """The bias (rad/s, 3 values) from the first still stretch :func:`drift.detect_stationary` finds."""
    return _opening_bias(rec)[1].bias


def allan_readoff(taus, adev, stat: Recording, spec) -> dict:
    """Read N and B off an Allan curve per axis; print them next to the figures the simulator was given.

    ``spec`` is the simulated gyro's model (``ICM20948.gyro``): its datasheet noise density and the
    Gauss-Markov wander it assumes. Returns ``arw``, ``bi`` (rad/s/sqrt(Hz), rad/s; per axis) and ``model``.
    """
    arw, bi = [], []
    for j, axis in enumerate("xyz"):
        arw.append(noise.arw_from_allan(taus, adev[:, j]))
        b, tau_b = noise.bias_instability_from_allan(taus, adev[:, j], tau_max=stat.duration / 10)
        bi.append(b)
        print(f"gyro {axis}: N = {_DPS_INV * arw[-1]:.4f} deg/s/sqrt(Hz) ({60 * _DPS_INV * arw[-1]:.2f} deg/sqrt(h)), "
              f"B = {3600 * _DPS_INV * b:4.1f} deg/h at tau = {tau_b:.0f} s")
    n_sheet = float(spec.noise_density)
    ratio = np.asarray(arw) / n_sheet
    print(f"datasheet noise density: {_DPS_INV * n_sheet:.4f} deg/s/sqrt(Hz); the read-offs are "
          f"{ratio.min():.3f} to {ratio.max():.3f} times it")
    model = noise.allan_model(taus, spec.noise_density, spec.bias_instability, spec.bias_corr_time)
    b_model, _ = noise.bias_instability_from_allan(taus, model, tau_max=stat.duration / 10)
    print(f"clusters of 100 s that fit side by side into the {stat.duration:.0f} s: {int(stat.duration // 100)}")
    print(f"simulator's bias wander (assumed, not in the datasheet): {3600 * _DPS_INV * spec.bias_instability:.1f} "
          f"deg/h std, correlation time {spec.bias_corr_time:.0f} s; B read from its model curve: "
          f"{3600 * _DPS_INV * b_model:.1f} deg/h; B read off the three axes: {3600 * _DPS_INV * min(bi):.1f} to "
          f"{3600 * _DPS_INV * max(bi):.1f} deg/h")
    return {"arw": np.asarray(arw), "bi": np.asarray(bi), "model": model, "b_model": float(b_model)}


def show_allan_readoff(taus, adev, stat: Recording, spec):
    """:func:`show_allan` with the read-offs of :func:`allan_readoff` (not printed again) and the model curve."""
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()):
        r = allan_readoff(taus, adev, stat, spec)
    return show_allan(taus, adev, model=r["model"], arw=float(np.mean(r["arw"])),
                      bias_instability=float(np.mean(r["bi"])), title=f"Allan deviation: {stat.label}")


def say_per_sample(quiet: Recording, f, p) -> None:
    """Print the measured standard deviation at rest against ``N sqrt(fs)``, whether the spectrum stays flat up to
    the Nyquist frequency, and the rms of the noise below a few cut-offs (those up to the Nyquist frequency)."""
    dens = noise.density_from_psd(f, p)
    std = quiet.gyr.std(axis=0)
    ratio = std / (dens * np.sqrt(quiet.fs))
    f = np.asarray(f, float)
    nyq = f[-1]
    mid = np.median(p[(f >= 0.1 * nyq) & (f <= 0.5 * nyq)], axis=0)
    drop = np.sqrt(np.median(p[f >= 0.9 * nyq], axis=0) / mid)
    print(f"N sqrt(fs) at fs = {quiet.fs:.0f} Hz: {_fmt3(np.round(_DPS_INV * dens * np.sqrt(quiet.fs), 3), '.3f')} "
          f"deg/s; the measured standard deviation is {ratio.min():.2f} to {ratio.max():.2f} times it")
    print(f"amplitude spectrum near Nyquist ({0.9 * nyq:.0f} to {nyq:.0f} Hz) against mid-band: "
          f"{drop.min():.2f} to {drop.max():.2f} times")
    if np.all((drop >= 0.8) & (drop <= 1.25)):
        print("the spectrum stays flat (within 25 %) up to Nyquist here")
    elif np.any(drop < 0.8):
        print("the spectrum falls towards Nyquist on at least one axis, as a low-pass inside the sensor (or before "
              "the export) makes it: the top of the band is trimmed")
    else:
        print("the spectrum rises towards Nyquist on at least one axis: it is not white up to Nyquist")
    if np.all(np.abs(ratio - 1.0) <= 0.15):
        print("the spread per sample is within 15 % of N sqrt(fs), as the convention assumes for white noise flat "
              "up to Nyquist")
    elif np.all(ratio < 1.0):
        print("the spread per sample is smaller than N sqrt(fs): here the convention overstates it")
    else:
        print("the spread per sample exceeds N sqrt(fs) by more than 15 % on at least one axis: the rest holds more "
              "than white noise (a knock, a slow drift), so measure the spread rather than compute it from N")
    for fc in (100.0, 20.0, 5.0):
        if fc <= nyq:
            print(f"rms of the noise below {fc:5.1f} Hz: {np.round(_DPS_INV * noise.band_rms(f, p, fc), 3)} deg/s")


def three_turns(rec: Recording, part) -> None:
    """The simulated session's three turns (level, rolled 15, pitched 30 deg): the integral of r against the turn."""
    if not part.scripted_only("the check on the three turns (level, rolled, pitched)"):
        return
    w_cor = drift.remove_bias(rec.gyr, opening_bias(rec))
    yaw_ref = np.unwrap(quat_to_euler(rec.ref_quat)[2])
    for name, (t0, t1), tilt_deg in (("level", (69.0, 79.0), (0, 0)), ("rolled 15 deg", (81.5, 91.5), (15, 0)),
                                     ("pitched 30 deg", (94.5, 104.5), (0, 30))):
        sel = (rec.t >= t0) & (rec.t <= t1)
        turn = _DPS_INV * (yaw_ref[sel][-1] - yaw_ref[sel][0])
        r_only = _DPS_INV * gyro.integrate(w_cor[sel, 2], rec.t[sel])[-1]
        factor = np.cos(np.radians(tilt_deg[0])) * np.cos(np.radians(tilt_deg[1]))
        print(f"turn {name:14s}: reference {turn:+7.1f} deg, integral of r alone {r_only:+7.1f} deg, "
              f"reference x cos(phi) cos(theta) = {turn * factor:+7.1f} deg")


def _slider_lines() -> tuple[list[str], dict]:
    n_dens, b = np.radians(0.015), np.radians(0.005)
    d0 = drift_demo(0.0, n_dens, duration=60.0)
    k = -1
    spread = float(_DPS_INV * np.std(d0["runs"][:, k]))
    mean_end = float(_DPS_INV * d0["mean"][k])
    slope = float(np.polyfit(np.log(d0["t"][100:]), np.log(d0["rms"][100:]), 1)[0])
    t1, t2 = crossover_time(b, n_dens), crossover_time(2 * b, n_dens)
    e1, e2 = (float(_DPS_INV * total_drift(60.0, bb, n_dens)) for bb in (b, 2 * b))
    w60 = float(_DPS_INV * n_dens * np.sqrt(60.0))
    dz = drift_demo(b, 0.0, duration=60.0)
    same = bool(np.ptp(dz["runs"], axis=0).max() < 1e-12)
    tac = float(_DPS_INV * total_drift(60.0, np.radians(0.0003), np.radians(0.002)))
    lines = [f"(1) bias 0: only the random walk is left; the rms grows with slope {slope:.2f} on the log-log plot; "
             f"the runs end spread about 0 (mean {mean_end:+.3f} deg, std {spread:.3f} deg after 60 s)",
             f"(2) doubling the bias: the rms after 60 s goes from {e1:.3f} to {e2:.3f} deg, x {e2 / e1:.2f} "
             f"(not quite 2: the random walk N sqrt(t) = {w60:.3f} deg stays); the bias term b t now carries it; "
             f"doubling the bias moves t* = (N/b)^2 from {t1:.2f} s to {t2:.2f} s: a quarter of the time",
             f"(3) noise 0: every run is the same straight line b t ({'all equal' if same else 'not all equal'}), "
             "slope 1 on the log-log plot",
             f"(4) tactical grade (N = 0.002 deg/s/sqrt(Hz), bias known to 0.0003 deg/s) after 60 s: {tac:.3f} deg rms"]
    return lines, {"rw_slope": slope, "mean_end_deg": mean_end, "spread_end_deg": spread,
                   "crossover_s": t1, "crossover_double_s": t2, "tactical_deg": tac,
                   "rms_60s_deg": e1, "rms_60s_double_deg": e2}


def slider_answers() -> None:
    """Print the computed answers to the drift experiment's four questions (the instructor's cell)."""
    for line in _slider_lines()[0]:
        print(line)


def exercise_answers(rec: Recording, part) -> None:
    """Print what the exercise's reference functions give on the recording (the instructor's cell)."""
    for line in _exercise_lines(rec, part)[0]:
        print(line)


def _exercise_lines(rec: Recording, part) -> tuple[list[str], dict]:
    rest = rec.segment(part.rest)
    rect = float(_DPS_INV * rectangle_reference(rest.t, rest.gyr[:, 2])[-1])
    trap = float(_DPS_INV * trapezoid_reference(rest.t, rest.gyr[:, 2])[-1])
    found, _ = _opening_bias(rec)
    mine = bias_reference(rec.gyr, drift.segments_mask(rec.t, found.segments[:1]))
    lines = [f"integral of the z rate over the rest ({rest.t[0]:.1f} s to {rest.t[-1]:.1f} s): "
             f"rectangle {rect:+.3f} deg, trapezoid {trap:+.3f} deg",
             "the rectangle rule: angle[k+1] = angle[k] + w[k] (t[k+1] - t[k]); the trapezoid: "
             "angle[k+1] = angle[k] + (w[k] + w[k+1]) (t[k+1] - t[k]) / 2; both start at 0",
             f"the bias: the mean of the still samples, gyr[still].mean(axis=0); on the opening rest "
             f"{_fmt3(np.round(_DPS_INV * mine, 4), '+.4f')} deg/s"]
    return lines, {"rect_deg": rect, "trap_deg": trap, "bias_dps": _DPS_INV * mine}


# --------------------------------------------------------------------------------------
# 02 Gyroscope: integration and drift
# --------------------------------------------------------------------------------------
def _opening_bias(rec: Recording):
    found = drift.detect_stationary(rec.gyr, rec.acc, rec.t)
    return found, drift.estimate_bias(rec.gyr, drift.segments_mask(rec.t, found.segments[:1]))


def _q1_bias(ask):
    r, _ = ask.chosen()
    _needs_gyro(r)
    found, est = _opening_bias(r)
    a, b = found.segments[0]
    lines = [f"first still stretch found: {a:.3f} s to {b:.3f} s ({len(found.segments)} in all)",
             f"bias (mean reading there): {_fmt3(np.round(_deg(est.bias), 4), '+.4f')} deg/s, standard error "
             f"{_fmt3(np.round(_deg(est.stderr), 4), '.4f')} deg/s (N / sqrt(T))"]
    return lines, {"stretch_s": (a, b), "bias_dps": _deg(est.bias), "stderr_dps": _deg(est.stderr)}


def _q2_drift(ask):
    r, _ = ask.chosen(reference=True)
    _needs_gyro(r)
    t_rest = ask.role("rest").t[-1]  # the end of the opening rest, as the lesson reads it
    ok = _finite_ref(r)
    i0 = int(np.argmax(ok))
    if i0:
        ask.notes.append(f"the reference starts at t = {r.t[i0]:.2f} s; the integration starts there")
    t, ref = r.t[i0:], r.ref_quat[i0:]
    good = ok[i0:]
    _, est = _opening_bias(r)
    out, values = [], {"rest_s": float(t_rest - t[0])}
    for label, w in (("raw gyro", r.gyr[i0:]), ("bias removed", drift.remove_bias(r.gyr[i0:], est.bias))):
        err = _deg(quat_angle(gyro.integrate_quat(w, t, ref[0]), np.where(good[:, None], ref, ref[0])))
        at10 = float(err[good & (t <= t[0] + 10.0)][-1])
        at_rest = float(err[good & (t <= t_rest)][-1])
        end = float(err[good][-1])
        after_rest = (f", {at_rest:.2f} deg after the opening rest ({t_rest - t[0]:.0f} s)"
                      if abs(t_rest - t[0] - 10.0) > 0.5 else "")
        out.append(f"{label:12s}: attitude error {at10:.2f} deg after 10 s{after_rest}, {end:.2f} deg after "
                   f"{t[good][-1] - t[0]:.0f} s")
        key = "raw" if label == "raw gyro" else "corrected"
        values.update({f"{key}_err_10s_deg": at10, f"{key}_err_rest_deg": at_rest, f"{key}_err_end_deg": end})
    out.append("a bias b grows an error b t; after removing it, what is left is its uncertainty times t plus "
               "the angle random walk N sqrt(t), and the bias's slow wander since the rest (if it wanders)")
    return out, values


def _q3_noise(ask):
    rest = ask.role("rest")
    _needs_gyro(rest)
    rest = quiet_rest(rest, verbose=False)
    if len(rest) < len(ask.role("rest")):
        ask.notes.append(f"the edge of a motion in the rest segment is left out: {rest.t[0]:.2f} s to "
                         f"{rest.t[-1]:.2f} s")
    f, P = noise.psd(rest.gyr, rest.fs, seconds=1.0)
    dens = _deg(noise.density_from_psd(f, P))
    std = _deg(rest.gyr.std(axis=0))
    p2p = _deg(noise.peak_to_peak(rest.gyr))
    peak = _deg(np.abs(rest.gyr - rest.gyr.mean(axis=0)).max(axis=0))
    lines = [f"noise density from the spectrum: {_fmt3(np.round(dens, 4), '.4f')} deg/s/sqrt(Hz)",
             f"standard deviation at rest:      {_fmt3(np.round(std, 3), '.3f')} deg/s",
             f"peak-to-peak at rest:            {_fmt3(np.round(p2p, 3), '.3f')} deg/s",
             f"peak amplitude |w - mean|:       {_fmt3(np.round(peak, 3), '.3f')} deg/s",
             "the spectrum at rest is flat: white rate noise, which integrates to an angle random walk"]
    return lines, {"density_dps_rthz": dens, "std_dps": std, "p2p_dps": p2p, "peak_dps": peak}


def _q4_by_hand(ask):
    r, part = ask.chosen()
    _needs_gyro(r)
    span = r.segments.get("bias_stretch", ask.given.get("stretch"))
    if span is None:  # the lesson's own stretch
        lab, yaw = ask.said(lessons.bias_lab, r, part)
    else:
        _needs_reference(r)
        t0, t1 = span
        if r.t[0] > t0 or r.t[-1] < t1:
            raise _Missing(f"needs the stretch {t0:g} s to {t1:g} s; this recording spans "
                           f"{r.t[0]:.1f} s to {r.t[-1]:.1f} s")
        lab = r.between(t0, t1)
        yaw = np.unwrap(quat_to_euler(lab.ref_quat)[2])
    t, rate = lab.t, lab.gyr[:, 2]
    best = float(_deg(fit_bias(t, rate, yaw)))
    untuned = bias_tuning(t, rate, yaw, 0.0)
    by_end = float(_deg(untuned["final_error"])) / lab.duration
    tuned = bias_tuning(t, rate, yaw, np.radians(by_end))
    if lab.ref_quat is not None:
        tilt = float(_deg(hd.tilt_angle(*quat_to_euler(lab.ref_quat)[:2])).max())
        if tilt > 5.0:
            ask.notes.append(f"the body tilts by up to {tilt:.0f} deg in this stretch: the integral of r alone is "
                             "the yaw only while level, so choose a level stretch (--segment bias_stretch=T0:T1)")
    else:
        ask.notes.append("no reference: the yaw is taken to stay put over the stretch (the rest), as the lesson does")
    lines = [f"stretch {t[0]:.1f} s to {t[-1]:.1f} s: with no bias removed the yaw is "
             f"{_deg(untuned['final_error']):.2f} deg off at the end -> bias {by_end:.3f} deg/s "
             f"(least-squares fit: {best:.3f} deg/s)",
             f"with it the RMS error over the stretch is {_deg(tuned['rms_error']):.2f} deg (with no bias "
             f"removed: {_deg(untuned['rms_error']):.1f} deg)",
             "tuned by hand: move the offset until the integrated angle lies on the reference and the error "
             "stays flat; the final error divided by the duration is the bias"]
    try:
        _, est = _opening_bias(r)
        lines.append(f"the bias from the opening rest: {_deg(est.bias[2]):.3f} deg/s (found without a reference)")
    except IMULabError:
        pass
    return lines, {"bias_fit_dps": best, "bias_end_dps": by_end,
                   "final_error_deg": float(_deg(untuned["final_error"])),
                   "rms_tuned_deg": float(_deg(tuned["rms_error"])),
                   "rms_untuned_deg": float(_deg(untuned["rms_error"]))}


def _q5_slider(ask):
    _needs_gyro(ask.chosen()[0])  # the answers are the simulated experiment's; the lesson needs a gyro to run
    return _slider_lines()


def _q6_exercise(ask):
    r, part = ask.chosen()
    _needs_gyro(r)
    return _exercise_lines(r, part)


QUESTIONS = (("The gyro bias from a still stretch", _q1_bias),
             ("How far the integrated attitude drifts, with and without the bias", _q2_drift),
             ("The gyro's noise at rest (02b)", _q3_noise),
             ("How closely the integrated yaw follows the reference, and the bias that makes it (02b)", _q4_by_hand),
             ("The drift experiment's four questions (the sliders)", _q5_slider),
             ("The exercise: rectangle and trapezoid integration, the bias from a still stretch", _q6_exercise))


def key(rec: Recording, stretch: tuple[float, float] | None = None) -> dict[str, Answer]:
    """Lesson 02: the bias from rest, drift with and without it, noise at rest, tuning the bias by hand.

    Question 4 uses the lesson's stretch (:func:`imu_lab.lessons.bias_lab`: 49 s to 81 s of
    the simulated session, the rest segment of any other recording) unless ``stretch``
    (t0, t1 in s, a level yaw motion with a reference) or a segment named ``bias_stretch``
    in the recording is given.
    """
    return answer_key(rec, QUESTIONS, stretch=stretch)
