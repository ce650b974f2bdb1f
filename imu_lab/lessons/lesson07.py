"""Lesson 07, the complementary filter: its Bode plot, the crossover study and slider, the tau trade-off."""

from __future__ import annotations

import contextlib
import io
import math
import warnings
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, NamedTuple

import control as ct
import matplotlib.pyplot as plt
import numpy as np

from .. import coverage, evaluate, fusion, kalman
from .. import magnetometer as mag
from ..complementary import _TWO_PI, TAU, GimbalLockError, recursive, rest_bias, time_constant
from ..conventions import G, wrap_angle
from ..evaluate import GROUPS, _recording, _resolve_bias, rms_errors, segment_mask, truth
from ..fusion import pair
from ..recordings.recording import Recording
from ..tilt import tilt_exact
from ..validate import IMULabError, finite, numbers
from . import lesson05
from . import parts as lessons
from .answers import Answer, _deg, _fmt3, answer_key
from .figures import Live
from .selfcheck import FAIL, NOT_DONE, PASS, is_todo, say

if TYPE_CHECKING:
    import ipywidgets as widgets
    from matplotlib.figure import Figure

#: The lesson's exercise: the largest RMS roll error (deg) allowed in each group, with the raw gyro.
CROSSOVER_LIMITS_DEG = {"accelerating": 1.0, "quiet": 1.2}


# --------------------------------------------------------------------------------------
# The recording this lesson's filter can run on
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Parts07(lessons.Parts):
    """:class:`imu_lab.lessons.parts.Parts` for lesson 07, which also needs a gyroscope.

    ``compare`` says first when the recording has no gyroscope, then when it has no ground truth;
    ``needs_gyro(what)`` says the first alone; ``can_check``: both a truth and a gyroscope.
    """

    has_gyro: bool = True

    def needs_gyro(self, what: str) -> bool:
        """True if the recording has a gyroscope; otherwise print that ``what`` is skipped, and why."""
        if not self.has_gyro:
            print(f"No gyroscope in this recording (rec.gyr is None): {what} skipped.")
        return self.has_gyro

    def compare(self, what: str) -> bool:
        return self.needs_gyro(what) and super().compare(what)

    @property
    def can_check(self) -> bool:
        """A ground truth and a gyroscope: what the exercise's checks need."""
        return self.truth and self.has_gyro


#: Where the lesson's cut ends: the last moment before a gimbal lock at which the pitch was within this (deg).
EULER_SAFE_DEG = 60.0


def _probes(rec: Recording, part, every: bool = False) -> list[tuple[str, int]]:
    """``(setting, sample of the lock)`` for each of the lesson's filter settings that reaches pitch +/-90 deg:
    those that follow the gyro longest, or ``every`` one the lesson's cells run. Roll and pitch only: the
    heading does not feed back into them."""
    rest = _resolve_bias(rec, "rest", warn=False)
    after = int(np.searchsorted(rec.t, rec.segments[part.rest][1]))
    runs = {(TAU, True), (TAUS_07[-1], False), (TAUS_07[-1], True)}
    if every:
        runs |= {(t, b) for t in TAUS_07 for b in (False, True)} | {(t, False) for t in TAUS_07_FINE}
        runs |= {(0.1, True), (2.0, True), (20.0, True), (1.0, False), (20.0, False)}  # the crossover study
    out = []
    for tau, unbiased in sorted(runs):
        try:
            recursive(rec.acc, rec.gyr, rec.fs, tau, bias=rest if unbiased else None)
        except GimbalLockError as err:
            out.append((f"tau {tau:.3g} s, {'bias from rest' if unbiased else 'raw gyro'}", err.sample))
    try:  # the bias learned from the end of the rest on (section 6)
        recursive(rec.acc[after:], rec.gyr[after:], rec.fs, TAU, tau_bias=4 * TAU)
    except GimbalLockError as err:
        out.append((f"tau {TAU:g} s, learning the bias", after + err.sample))
    return out


def choose(rec: Recording) -> tuple[Recording, Parts07]:
    """This lesson's one line: :func:`imu_lab.lessons.choose`, then :func:`for_filter` (the part the filter runs on)."""
    return for_filter(*lessons.choose(rec))


def for_filter(rec: Recording, part: lessons.Parts) -> tuple[Recording, Parts07]:
    """The recording (and its parts) that this lesson's Euler-angle filter can run on, saying what it leaves out.

    Without a gyroscope: the recording as it is, and the lesson's cells say what they skip. Where
    the filter's pitch reaches +/-90 deg (gimbal lock: its prediction ``W(phi, theta)`` has
    ``1/cos(theta)``), the recording is cut at the last moment before it at which the pitch was
    within :data:`EULER_SAFE_DEG` (the reference's, else the accelerometer's) and the segments are
    chosen again on the cut (prints one paragraph). Otherwise both as they are, silently.
    """
    _recording(rec)
    keep = {f.name: getattr(part, f.name) for f in fields(lessons.Parts)}
    if rec.gyr is None:
        print("No gyroscope in this recording (rec.gyr is None): the complementary filter blends the gyro's rates "
              "with gravity and the field, so this lesson can show only the pair's Bode plot (sections 1 and 2) and "
              "the magnetometer's calibration; each cell that needs the gyro says so. Record with the gyroscope on "
              "(phyphox: the 'Gyroscope' or 'Multi sensor' experiment; Sensor Logger: tick Gyroscope).")
        return rec, Parts07(**keep, has_gyro=False)
    locks, cut = _probes(rec, part), rec
    first = min(locks, key=lambda x: x[1]) if locks else None
    while locks:
        first = min([first, *locks], key=lambda x: x[1])  # the earliest lock of any setting (same timeline)
        k = min(k for _, k in locks)
        pitch = np.degrees(np.abs(truth(cut)[1] if cut.ref_quat is not None else tilt_exact(cut.acc)[1]))
        calm = np.flatnonzero(pitch[:k] < EULER_SAFE_DEG)
        end = cut.t[calm[-1]] if calm.size else cut.t[0]
        if end <= cut.segments[part.rest][1] + 1.0:
            raise IMULabError(f"recording {rec.name!r}: this lesson's Euler-angle filter reaches pitch +/-90 deg "
                              f"(gimbal lock) at t = {cut.t[k]:.1f} s, right after the opening rest: nothing is left "
                              "for it. Use a quaternion filter (evaluate.vqf_estimate) on this recording")
        cut = cut.between(cut.t[0], end)
        locks = _probes(cut, part, every=True)
    if first is None:
        return rec, Parts07(**keep)
    with contextlib.redirect_stdout(io.StringIO()):
        cut, again = lessons.choose(cut)
    k = first[1]
    pitch = np.degrees(truth(rec)[1] if rec.ref_quat is not None else tilt_exact(rec.acc)[1])
    near = np.abs(pitch[(rec.t >= rec.t[k] - 1.0) & (rec.t <= rec.t[k] + 1.0)]).max()
    moving = cut.segments.get(part.accelerating)
    print(f"Euler angles fail on this recording: at t = {rec.t[k]:.1f} s the filter's pitch ({first[0]}) reaches "
          f"+/-90 deg; the {'reference' if rec.ref_quat is not None else 'accelerometer'} reads {pitch[k]:+.1f} deg "
          f"there (at most {near:.1f} deg within a second of it). Near the vertical the filter's prediction "
          "W(phi, theta) has 1/cos(theta) and tan(theta): roll and heading rates grow without bound and are "
          "undefined at +/-90 deg (gimbal lock), so a steep pitch and the filter's own error there are enough. "
          "This lesson's Euler-angle filter cannot follow that motion: the lesson runs on "
          f"{cut.t[0]:.1f} to {cut.t[-1]:.1f} s, up to the last moment before it with the pitch within "
          f"+/-{EULER_SAFE_DEG:g} deg" + (f" ({moving[1] - moving[0]:.1f} s of segment {part.accelerating!r})"
                                          if moving else "")
          + f"; the {rec.t[-1] - cut.t[-1]:.1f} s after it are left out. A quaternion filter has no such limit "
          "(VQF, section 7, is one; there it runs on the same stretch, to compare like with like).")
    keep = {f.name: getattr(again, f.name) for f in fields(lessons.Parts)}
    return cut, Parts07(**keep)


def calibration(rec: Recording, part) -> mag.Calibration | None:
    """The lesson's magnetometer calibration: the ellipsoid fit on the sweep's readings (lesson 05), with the
    coverage and any disturbed spans said in the notebook; or, where the recording has no sweep, the readings
    as they came (an identity calibration, said so); None without a magnetometer (said so)."""
    _recording(rec)
    if rec.mag is None:
        print("No magnetometer in this recording: roll and pitch only; the heading is the gyro's yaw from 0.")
        return None
    _, t, m8 = evaluate.distinct_samples(rec.segment(part.sweep))
    cov = coverage.coverage(m8)
    problem = coverage.coverage_problem(cov, "ellipsoid")
    lim = coverage.COVERAGE_LIMITS["ellipsoid"]
    as_came = mag.Calibration(h=np.zeros(3), S=np.eye(3), method="none: the readings as they came")
    vendor = " (BROAD's magnetometer is calibrated by its vendor)" if rec.name.startswith("BROAD") else ""
    if cov.spread_uT < coverage.MIN_SPREAD_UT or cov.fraction < lim["raise"] or cov.thickness < lim["thickness"]:
        print(f"This recording has no calibration sweep: in segment {part.sweep!r} {cov.summary()}, too little for "
              f"an ellipsoid fit. The lesson goes on with the magnetometer as it came{vendor}, no hard or soft iron "
              "removed; for a calibration, record a figure-8 sweep, turning the sensor every way (lesson 05).")
        return as_came
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # said below, in the notebook
        cal = mag.calibrate_ellipsoid(m8, field_uT=lessons.field_strength(rec, m8), t=t,
                                      anchor=lesson05._rest_readings(rec))
    if cal.disturbed:
        which = {"anchor": "they do not fit the field the sensor saw at its opening rest, taken as the undisturbed "
                           "one (the readings alone cannot tell which field is undisturbed)",
                 "most": "they do not fit the field most of the readings show, taken as the undisturbed one (the "
                         "readings alone cannot tell which field is undisturbed)"}.get(
            cal.reference, "their calibrated |m| departs from the rest's (a magnet or iron came near)")
        print("The magnetometer's readings do not fit one calibration (the field was disturbed): in "
              f"{coverage.describe_spans(cal.disturbed)} {which}; the fit leaves those spans out, but no one "
              "calibration holds for the whole recording, and the headings below carry that error.")
    if not problem:
        return cal
    print("Coverage of the sweep: " + problem)
    if rec.gyr is None:
        return cal
    if rec.ref_quat is None:
        psi = [evaluate.on_recording(rec, c).psi for c in (cal, as_came)]
        d = np.degrees(np.abs(wrap_angle(psi[0] - psi[1])))
        print(f"The filter's heading with the fit and with the readings as they came differ by "
              f"{np.sqrt(np.mean(d ** 2)):.1f} deg RMS (at most {d.max():.1f} deg); with no ground truth to tell "
              "which is nearer, the lesson uses the fit. A heading is only as good as the sweep behind it.")
        return cal
    rms = {}
    for name, c in (("the fit", cal), ("the readings as they came", as_came)):
        e = evaluate.on_recording(rec, c)
        rms[name] = float(evaluate.rms_table([e], rec, {})[e.name]["all"][2])
    pick = min(rms, key=rms.get)
    print("The filter's heading RMS error over the recording: " + ", ".join(f"{v:.2f} deg with {k}" for k, v in
                                                                           rms.items())
          + f"; the lesson goes on with {pick}" + ("" if pick == "the fit" else ": a fit on this sweep is worse "
                                                   "than none") + ".")
    return cal if pick == "the fit" else as_came


def table_bias_dps(rec: Recording) -> float:
    """The gyro bias (deg/s) of section 3's first-order table: the course's 0.3 deg/s for the simulated session,
    else this recording's largest component from the opening rest (printed)."""
    if rec.simulated:
        return BIAS_07_DPS
    b = np.degrees(rest_bias(rec.gyr, rec.acc, rec.t))
    i = int(np.argmax(np.abs(b)))
    print(f"gyro bias for the table: this recording's largest from the opening rest, {abs(b[i]):.2f} deg/s "
          f"({'xyz'[i]} axis)")
    return float(round(abs(b[i]), 2))


# --------------------------------------------------------------------------------------
# Figures and the slider
# --------------------------------------------------------------------------------------
_PLAIN = plt.FuncFormatter(lambda v, _: f"{v:g}")


def bode(tau: float = TAU, fs: float | None = None, omega=None) -> ct.ControlPlot:
    """Bode plot (python-control) of LP, HP and their sum, with the crossover ``1/tau`` marked.

    With ``fs`` (Hz) the discrete (Tustin) pair is drawn instead, up to just below Nyquist.
    Returns the ``ControlPlot``: assign it (``_ = bode()``).
    """
    lp, hp = pair(tau, fs)
    if omega is None:
        top = 0.9 * math.pi * fs if fs else 100.0 / tau
        omega = np.geomspace(0.01 / tau, top, 400)
    fig, axs = plt.subplots(2, 1, figsize=(7.5, 5.0), sharex=True)
    cplt = ct.bode_plot([lp, hp, lp + hp], omega=omega, dB=True, wrap_phase=True, ax=axs[:, None],
                        legend_loc="lower left",
                        label=["LP: 1/(tau s + 1), on the absolute angle", "HP: tau s/(tau s + 1), on the integrated "
                               "rate", "LP + HP"])
    for ax in axs:
        ax.axvline(1.0 / tau, color="0.4", lw=0.8, ls=":")
    axs[0].set_ylim(-70, 5)
    axs[1].set_ylim(-100, 100)
    axs[1].set_yticks([-90, -45, 0, 45, 90])
    kind = f"discrete (Tustin) at {fs:g} Hz" if fs else "continuous"
    cplt.set_plot_title(f"complementary pair, tau = {tau:g} s ({kind}); crossover 1/tau = {1 / tau:.3g} rad/s")
    return cplt


def pair_response(tau: float, omega) -> dict:
    """``|LP|``, ``|HP|``, ``|LP + HP|`` and their phases (deg) at ``omega`` (rad/s), from python-control."""
    lp, hp = pair(tau)
    w = finite(numbers(omega, "omega"), "omega")
    if np.any(w < 0):
        raise IMULabError("omega must be frequencies >= 0 in rad/s")
    out = {"omega": w}
    for key, sys in (("lp", lp), ("hp", hp), ("sum", lp + hp)):
        r = ct.frequency_response(sys, out["omega"])
        out[key] = np.asarray(r.magnitude).ravel()
        out[key + "_phase"] = np.degrees(np.asarray(r.phase).ravel())
    return out


def plot_estimates(rec: Recording, estimates, t0: float | None = None, t1: float | None = None,
                   heading: bool = True) -> Figure:
    """Roll, pitch (and heading) of several Estimates (deg) over ``t0 .. t1`` (s), against the truth if
    the recording has one (a phone's recording has none: the estimates alone, compared with each other)."""
    _recording(rec)
    true = truth(rec) if rec.ref_quat is not None else (None, None, None)
    sel = np.ones(len(rec), bool)
    if t0 is not None:
        sel &= rec.t >= t0
    if t1 is not None:
        sel &= rec.t <= t1
    rows = 3 if heading else 2
    fig, axs = plt.subplots(rows, 1, figsize=(11, 2.2 * rows + 0.6), sharex=True)
    t = rec.t[sel]
    names = ("roll phi", "pitch theta", "heading psi")
    for i, ax in enumerate(axs):
        if true[i] is not None:
            ax.plot(t, np.degrees(_gapped(true[i][sel], i != 1)), "k", lw=1.6, label="ground truth")
        for est in estimates:
            x = (est.phi, est.theta, est.psi)[i]
            if x is not None:
                ax.plot(t, np.degrees(_gapped(x[sel], i != 1)), lw=0.8, label=est.name)
        ax.set_ylabel(f"{names[i]} (deg)")
        ax.grid(True, lw=0.3)
    axs[0].legend(fontsize=8, loc="upper right", ncol=2)
    axs[0].set_title(rec.label + ("" if true[0] is not None else ": no ground truth, the estimates alone"),
                     fontsize=10)
    axs[-1].set_xlabel("time (s)")
    fig.tight_layout()
    return fig


def _gapped(x, wraps: bool) -> np.ndarray:
    # no line across the +/-180 deg cut
    if not wraps:
        return x
    return np.where(np.r_[False, np.abs(np.diff(x)) > math.pi], np.nan, x)


class SliderData(NamedTuple):
    """What the crossover slider needs, computed once (nothing here depends on the slider).

    The filter runs from the recording's start (as :func:`on_recording` and :func:`tradeoff`
    run it), so the slider's RMS errors are the same numbers as theirs and as
    :func:`check_crossover`'s; the figure shows ``shown`` (s), the span of the groups' segments.
    """

    label: str  # the recording's label
    fs: float
    t: np.ndarray  # (n,) s, from the recording's start to the end of the groups' last segment
    acc: np.ndarray  # (n, 3)
    gyr: np.ndarray  # (n, 3) raw readings
    bias: np.ndarray  # (3,) rad/s, from the opening rest of the whole recording
    true_phi: np.ndarray | None  # None: the recording has no ground truth
    true_theta: np.ndarray | None
    acc_theta: np.ndarray  # the accelerometer's pitch, rad
    masks: dict  # group -> (n,) bool, the samples of its segments
    moving: str  # the group shaded in the figure (the accelerating moves)
    spans: tuple  # ((t0, t1), ...) s: the moving group's segments
    shown: tuple  # (t0, t1) s: the stretch drawn
    omega: np.ndarray  # Bode frequency grid, rad/s


def prepare(rec: Recording, groups: dict | None = None, moving: str = "accelerating") -> SliderData:
    """The slider's data: ``rec`` from its start to the end of the last segment of ``groups``.

    ``groups``: label -> segment names, as :func:`rms_table` and :func:`check_crossover` take
    them (default :data:`GROUPS`; ``lessons.choose`` gives ``part.groups``); ``moving``: the
    group shaded in the figure. A recording without ground truth works too (no RMS errors).
    """
    _recording(rec)
    groups = dict(GROUPS if groups is None else groups)
    if moving not in groups:
        raise IMULabError(f"moving must be one of the groups ({', '.join(groups)}); got {moving!r}")
    for names in groups.values():
        segment_mask(rec, names)  # names a missing segment
    spans = [rec.segments[s] for names in groups.values() for s in names]
    t0, t1 = min(a for a, _ in spans), max(b for _, b in spans)
    bias = rest_bias(rec.gyr, rec.acc, rec.t)
    part = rec.between(rec.t[0], t1)
    phi_t, theta_t = truth(part)[:2] if part.ref_quat is not None else (None, None)
    _, theta_a = tilt_exact(part.acc)
    masks = {g: segment_mask(part, names) for g, names in groups.items()}
    return SliderData(rec.label, part.fs, part.t, part.acc, part.gyr, bias, phi_t, theta_t, theta_a, masks, moving,
                      tuple(rec.segments[s] for s in groups[moving]), (float(t0), float(t1)),
                      np.geomspace(1e-3, 30.0, 200))


def crossover_study(data: SliderData, tau: float = TAU, remove_bias: bool = True) -> dict:
    """The numbers behind the slider: the filter (tilt only) on the stretch, and its RMS errors (rad).

    Keys: ``theta`` (estimate, rad), ``rms`` (group -> (roll, pitch) RMS error, rad; NaN
    without ground truth), ``rms_acc`` (the accelerometer alone, pitch RMS in the ``moving``
    group), and the pair's frequency response (``lp``, ``hp``, ``sum``, magnitudes).
    """
    resp = pair_response(tau, data.omega)
    try:
        est = recursive(data.acc, data.gyr, data.fs, tau, bias=data.bias if remove_bias else None)
    except GimbalLockError as err:  # nothing to show past the lock: NaN, and the time it happened
        nan = np.full(data.t.size, np.nan)
        return {"tau": float(tau), "theta": nan, "rms": {g: np.full(2, np.nan) for g in data.masks},
                "rms_acc": math.nan, "lp": resp["lp"], "hp": resp["hp"], "sum": resp["sum"],
                "locked_s": float(data.t[err.sample])}
    if data.true_theta is None:
        rms = {g: np.full(2, np.nan) for g in data.masks}
        rms_acc = math.nan
    else:
        e = np.column_stack([wrap_angle(est.phi - data.true_phi), est.theta - data.true_theta])
        rms = {g: rms_errors(e, m) for g, m in data.masks.items()}
        m = data.masks[data.moving]
        rms_acc = float(np.sqrt(np.mean((data.acc_theta - data.true_theta)[m] ** 2)))
    return {"tau": float(tau), "theta": est.theta, "rms": rms, "rms_acc": rms_acc,
            "lp": resp["lp"], "hp": resp["hp"], "sum": resp["sum"], "locked_s": None}


def show_crossover(data: SliderData, tau: float = TAU, remove_bias: bool = True) -> Figure:
    """The slider's figure: the pair's magnitude with the crossover (and 2 pi rad/s, a one-second move),
    and pitch against the truth (the accelerometer's and the filter's alone without one)."""
    return crossover_figure(data, tau, remove_bias).fig


def crossover_figure(data: SliderData, tau: float = TAU, remove_bias: bool = True) -> Live:
    """:func:`show_crossover`'s figure, with an ``update(tau, remove_bias)`` for the slider and the check box."""
    fig = plt.figure(figsize=(11, 3.9))
    gs = fig.add_gridspec(1, 2, width_ratios=(1, 2.4), left=0.065, right=0.99, bottom=0.13, top=0.8, wspace=0.16)
    axb, axt = fig.add_subplot(gs[0]), fig.add_subplot(gs[1])
    w = data.omega
    pair = [axb.semilogx(w, w * 0, color=c, lw=lw)[0] for c, lw in (("tab:blue", 1.5), ("tab:orange", 1.5), ("k", 1.2))]
    cross = axb.axvline(1.0, color="tab:red", lw=0.8)
    axb.axvline(_TWO_PI, color="0.5", lw=0.8, ls="--")
    axb.set_xlim(w[0], w[-1])
    axb.set_ylim(-40, 5)
    axb.set_yticks([-40, -20, -3, 0])
    axb.set_xlabel("frequency (rad/s)")
    axb.set_ylabel("magnitude (dB)")
    axb.xaxis.set_major_locator(plt.FixedLocator([1e-3, 1e-2, 1e-1, 1, _TWO_PI]))
    axb.xaxis.set_major_formatter(plt.FuncFormatter(lambda v, _: "2π" if abs(v - _TWO_PI) < 1e-9 else f"{v:g}"))
    axb.xaxis.set_minor_locator(plt.NullLocator())
    axb.grid(True, axis="x", lw=0.3)
    head = axb.set_title(" ", fontsize=9)
    k = slice(None, None, 4)  # 50 points a second are plenty on screen, and draw four times faster
    shown = (data.t >= data.shown[0]) & (data.t <= data.shown[1])
    t = data.t[shown][k]
    axt.plot(t, np.degrees(data.acc_theta[shown][k]), color="0.65", lw=0.6)
    if data.true_theta is not None:
        axt.plot(t, np.degrees(data.true_theta[shown][k]), "k", lw=1.4)
    (filt,) = axt.plot(t, t * 0, color="tab:orange", lw=1.0)
    for a, b in data.spans:
        axt.axvspan(a, b, color="0.93", zorder=0)
    axt.set_xlim(t[0], t[-1])
    axt.xaxis.set_major_locator(plt.MaxNLocator(6))
    axt.set_xlabel("time (s)")
    axt.set_ylabel("pitch (deg)")
    tail = axt.set_title(" ", fontsize=9)
    fig.text(0.01, 0.97, f"{data.label}, {data.shown[0]:g} to {data.shown[1]:g} s", fontsize=9, va="top")

    def update(tau, remove_bias):
        res = crossover_study(data, tau, remove_bias)
        for line, key in zip(pair, ("lp", "hp", "sum"), strict=True):
            line.set_ydata(20 * np.log10(res[key]))
        cross.set_xdata([1.0 / tau, 1.0 / tau])
        head.set_text(f"LP (blue), HP (orange), sum (black); 2π rad/s dashed\ncrossover 1/tau = {1 / tau:.3g} rad/s "
                      "(red)")
        filt.set_ydata(np.degrees(res["theta"][shown][k]))
        # +/-45 deg, or wider where the filter or the truth goes further (a long tau with the raw gyro drifts off)
        seen = [np.abs(np.degrees(res["theta"][shown]))]
        if data.true_theta is not None:
            seen.append(np.abs(np.degrees(data.true_theta[shown])))
        top = float(np.nanmax(np.concatenate(seen))) if np.any(np.isfinite(np.concatenate(seen))) else 0.0
        lim = 45.0 if top <= 40.0 else min(95.0, 10.0 * np.ceil((top + 5.0) / 10.0))
        axt.set_ylim(-lim, lim)
        axt.set_yticks(np.arange(-(lim // 20) * 20, (lim // 20) * 20 + 1, 20))
        how = f"tau = {tau:g} s, gyro bias {'removed' if remove_bias else 'NOT removed'}"
        if res["locked_s"] is not None:
            tail.set_text(f"{how}: the filter's pitch reached +/-90 deg at {res['locked_s']:.1f} s (gimbal lock: "
                          "Euler angles fail there)\nno estimate to show; try another tau")
        elif data.true_theta is None:
            tail.set_text(f"{how}; no ground truth in this recording\npitch: filter (orange), accelerometer (grey; "
                          f"{data.moving} shaded)")
        else:
            rms = "; ".join(f"{' = '.join(gs)} {np.degrees(res['rms'][gs[0]][0]):.2f} / "
                            f"{np.degrees(res['rms'][gs[0]][1]):.2f}" for gs in _same_masks(data.masks))
            tail.set_text(f"{how}. RMS roll / pitch (deg): {rms}\npitch: truth (black), filter (orange), accelerometer "
                          f"(grey, {np.degrees(res['rms_acc']):.1f} deg RMS in the shaded {data.moving} moves)")

    update(tau, remove_bias)
    return Live(fig, update, moving=(*pair, cross, head, filt, tail))


def _same_masks(masks: dict) -> list[list[str]]:
    """The groups, those with the same samples (one segment standing in for two groups) together."""
    out: list[list[str]] = []
    for g, m in masks.items():
        same = next((gs for gs in out if np.array_equal(masks[gs[0]], m)), None)
        if same is None:
            out.append([g])
        else:
            same.append(g)
    return out


def crossover_explorer(data: SliderData | None) -> widgets.interactive | None:
    """A tau slider (0.1 .. 20 s) and a bias check box, redrawing :func:`show_crossover`.

    ``data`` None (a recording without a gyroscope: the cell that prepares it said so): nothing.
    """
    if data is None:
        return None
    import ipywidgets as ipw

    from .widgets import explorer, slider

    return explorer(lambda tau, remove_bias: crossover_figure(data, tau, remove_bias),
                    tau=slider(TAU, 0.1, 20.0, 0.1, "crossover time constant tau", "s"),
                    remove_bias=ipw.Checkbox(value=True, description="remove the gyro bias measured at rest"))


# --------------------------------------------------------------------------------------
# The exercise's check: the filter at the student's tau, against the limits
# --------------------------------------------------------------------------------------
def crossover_errors(rec: Recording, tau: float, groups: dict | None = None, bias=None) -> dict[str, np.ndarray]:
    """RMS (roll, pitch) error (rad) of the filter at ``tau`` (s) in each group of segments.

    The filter as :func:`on_recording` runs it (tilt only, from the recording's start;
    ``bias`` None: the raw gyro), so these are the numbers of :func:`rms_table` on its
    estimate. ``groups`` default :data:`GROUPS`.
    """
    res = tradeoff(rec, [time_constant(tau)], bias=bias, groups=groups)
    return {g: v[0] for g, v in res.items() if g != "tau"}


def crossover_roll_deg(rec: Recording, tau, groups: dict | None = None, limits_deg: dict | None = None,
                       bias=None) -> np.ndarray:
    """RMS roll error (deg) at ``tau`` in each group of ``limits_deg`` (default :data:`CROSSOVER_LIMITS_DEG`:
    accelerating, then quiet), the raw gyro unless ``bias``: the exercise's second answer.

    NaN for a ``tau`` that is not yet a positive number (``...`` in the exercise cell), so a
    self-check can be built before the student has answered.
    """
    _recording(rec)
    limits = CROSSOVER_LIMITS_DEG if limits_deg is None else limits_deg
    try:
        value = (float(np.asarray(tau, dtype=float).reshape(-1)[0])
                 if np.size(tau) == 1 and not isinstance(tau, (str, bytes)) else math.nan)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and value > 0 and 1.0 / value < math.pi * rec.fs):
        return np.full(len(limits), np.nan)
    rms = crossover_errors(rec, value, groups, bias)
    return np.array([np.degrees(rms[g][0]) for g in limits])


def _deg_text(value: float, limit: float) -> str:
    """``value`` (deg) at 2 decimals, or 3 where 2 would read as the limit itself."""
    return f"{value:.3f}" if f"{value:.2f}" == f"{limit:.2f}" else f"{value:.2f}"


def crossover_verdict(rec: Recording, tau, limits_deg: dict | None = None, groups: dict | None = None,
                      bias=None, column: int = 0) -> tuple[str, str]:
    """The verdict of :func:`check_crossover` and its detail, without printing: ``(verdict, detail)``.

    ``verdict`` is one of :data:`imu_lab.lessons.selfcheck.PASS`, ``FAIL``, ``NOT_DONE``.
    """
    if is_todo(tau):
        return NOT_DONE, "replace the ... in the exercise cell with your tau (s), then run this check again"
    if isinstance(tau, (str, bytes)):
        return FAIL, f"your tau is text ({tau!r}); give a number of seconds, without quotes"
    if np.size(tau) != 1:
        return FAIL, f"give one tau (a number of seconds); got {np.size(tau)} values"
    try:
        value = float(np.asarray(tau, dtype=float).reshape(-1)[0])
    except (TypeError, ValueError):
        return FAIL, f"give tau as a number of seconds; got {tau!r}"
    if not math.isfinite(value) or value <= 0:
        return FAIL, f"tau must be a positive number of seconds; got {value:g}"
    if 1.0 / value >= math.pi * rec.fs:
        return FAIL, f"tau = {value:g} s is shorter than a sample allows (1/tau above Nyquist); tau is in seconds"
    limits = dict(CROSSOVER_LIMITS_DEG if limits_deg is None else limits_deg)
    rms = crossover_errors(rec, value, groups, bias)
    angle = ("roll", "pitch")[column]
    missing = [g for g in limits if g not in rms]
    if missing:
        raise IMULabError(f"no group {missing[0]!r} in groups; they are: {', '.join(rms)}")
    limits, key = _one_limit_per_segment(limits, dict(GROUPS if groups is None else groups))
    got = {g: float(np.degrees(rms[key[g]][column])) for g in limits}
    bad = [g for g in limits if not got[g] < limits[g]]
    if not bad:
        return PASS, f"at tau = {value:g} s {angle} RMS is " + " and ".join(
            f"{_deg_text(got[g], limits[g])} deg {g} (< {limits[g]:g} deg)" for g in limits)
    unmet = _unmet_on_grid(rec, limits, key, groups, bias, column)
    if unmet:
        return SKIPPED, unmet
    # which way to move: the filter once more at a slightly longer tau and a slightly shorter one
    it = "them" if len(bad) > 1 else "it"
    longer = crossover_errors(rec, 1.2 * value, groups, bias)
    falls = [np.degrees(longer[key[g]][column]) < got[g] for g in bad]
    shorter = crossover_errors(rec, value / 1.2, groups, bias) if not any(falls) else None
    rises = [np.degrees(shorter[key[g]][column]) < got[g] for g in bad] if shorter is not None else []
    why = (f"a longer tau lowers {it}: a short tau lets the accelerations in" if all(falls) else
           "a longer tau lowers one and raises the other: no tau near this one meets both" if any(falls) else
           f"a shorter tau lowers {it}: a long tau lets the gyro bias drift in (b tau)" if all(rises) else
           "a shorter tau lowers one and raises the other: no tau near this one meets both" if any(rises) else
           f"neither a longer nor a shorter tau lowers {it}: this tau is about the best there is, and the limits "
           f"({', '.join(f'{limits[g]:g} deg {g}' for g in limits)}) cannot be met on this recording")
    return FAIL, f"at tau = {value:g} s " + " and ".join(
        f"{g} {angle} is {_deg_text(got[g], limits[g])} deg > {limits[g]:g} deg" for g in bad) + f"; {why}"


def by_group(values: dict, groups: dict | None, fmt: str, names: dict | None = None) -> str:
    """``values`` (group -> a number or array) as text, one ``fmt`` (with ``{g}``, the group, and ``{v}``) per group,
    joined by ", "; groups made of the same segments (one segment standing in for quiet and accelerating motion)
    appear once, as ``movement (quiet = accelerating here)``. ``names``: group -> the words printed for it."""
    names = names or {}
    segs = {g: tuple(dict.fromkeys((GROUPS if groups is None else groups).get(g, (g,)))) for g in values}
    seen: dict = {}
    for g in values:
        seen.setdefault(segs[g], []).append(g)
    out = []
    for ss, gs in seen.items():
        label = (names.get(gs[0], gs[0]) if len(gs) == 1 else
                 f"{', '.join(ss)} ({' = '.join(sorted(gs, reverse=True))} here)")
        out.append(fmt.format(g=label, v=values[gs[0]]))
    return ", ".join(out)


#: :func:`crossover_verdict`'s verdict where no tau on the lesson's grids meets the limits on the recording.
SKIPPED = "the limits cannot be met on this recording; check skipped"


def _one_limit_per_segment(limits: dict, groups: dict) -> tuple[dict, dict]:
    """Groups made of the same segments (one segment standing in for quiet and accelerating motion) as one
    group, e.g. ``"movement (quiet = accelerating here)"``, with the tighter limit:
    ``(label -> limit, label -> the group whose RMS errors it reads)``."""
    seen: dict = {}
    for g in limits:
        segs = tuple(dict.fromkeys(groups.get(g, (g,))))
        seen.setdefault(segs, []).append(g)
    out, key = {}, {}
    for segs, gs in seen.items():
        label = gs[0] if len(gs) == 1 else f"{', '.join(segs)} ({' = '.join(sorted(gs, reverse=True))} here)"
        out[label], key[label] = min(limits[g] for g in gs), gs[0]
    return out, key


def _unmet_on_grid(rec: Recording, limits: dict, key: dict, groups, bias, column: int) -> str:
    """'' if some tau of the lesson's grids (:data:`TAUS_07`, :data:`TAUS_07_FINE`) meets every limit on ``rec``;
    otherwise the sentence that says none does, with the best there is."""
    grid = np.unique(np.concatenate([TAUS_07, TAUS_07_FINE]))
    with contextlib.redirect_stdout(io.StringIO()):  # a tau that reaches gimbal lock is NaN: it meets nothing
        cv = tradeoff(rec, grid, bias=bias, groups=groups)
    share = np.max([np.degrees(cv[key[g]][:, column]) / limits[g] for g in limits], axis=0)
    share = np.where(np.isfinite(share), share, np.inf)
    if (share < 1).any():
        return ""
    i = int(np.argmin(share))
    angle = ("roll", "pitch")[column]
    where = " and ".join(f"{limits[g]:g} deg {'in ' if ' = ' in g else ''}{g}" for g in limits)
    best = ("" if not np.isfinite(share[i]) else
            f"; the nearest is tau = {grid[i]:.3g} s, with " + " and ".join(
                f"{np.degrees(cv[key[g]][i, column]):.2f} deg" + ("" if len(limits) == 1 else
                                                                 f" {'in ' if ' = ' in g else ''}{g}")
                for g in limits))
    return (f"no tau from {grid[0]:g} to {grid[-1]:g} s keeps the {angle} RMS error under {where}" + best
            + ". The exercise's limits suit the simulated session (imu_lab.course_recording()), where a window of "
            "tau meets them")


def check_crossover(name: str, rec: Recording, tau, limits_deg: dict | None = None, groups: dict | None = None,
                    bias=None, column: int = 0) -> None:
    """Run the filter at the student's ``tau`` (s) and print one verdict, as :mod:`imu_lab.lessons.selfcheck` does.

    Correct when the RMS roll error (``column`` 1: pitch) of every group is under its limit
    (``limits_deg``: group -> deg, default :data:`CROSSOVER_LIMITS_DEG`), with the raw gyro
    (``bias=None``) unless a bias is given; otherwise the verdict names each limit broken and
    what that says about tau. :func:`crossover_verdict` gives the verdict without printing it.
    """
    say(name, *crossover_verdict(rec, tau, limits_deg, groups, bias, column))


def tradeoff(rec: Recording, taus, bias="rest", groups: dict | None = None) -> dict:
    """RMS roll and pitch error (rad) of the recursive filter against ``tau`` (s), per group of segments.

    Runs the filter (tilt only) on the recording from the start to the end of the last
    segment of ``groups`` (default :data:`GROUPS`). Returns ``tau`` (n,) and, per group,
    an (n, 2) array of (roll, pitch) RMS errors.
    """
    _recording(rec)
    groups = dict(GROUPS if groups is None else groups)
    ends = [rec.segments[s][1] for names in groups.values() for s in names if s in rec.segments]
    if not ends:
        raise IMULabError(f"recording {rec.name!r} has none of the segments of groups {groups}; it has: "
                          + (", ".join(rec.segments) or "none") + ". Pass groups={label: (segment names)}")
    end = max(ends)
    taus = numbers(taus, "taus")
    if taus.ndim != 1 or taus.size == 0:
        raise IMULabError(f"taus must be a 1-D list of time constants (s); got shape {taus.shape}")
    b = _resolve_bias(rec, bias, warn=False)
    part = rec.between(rec.t[0], end)
    phi_t, theta_t, _ = truth(part)
    masks = {g: segment_mask(part, names) for g, names in groups.items()}
    out = {"tau": taus, **{g: np.empty((taus.size, 2)) for g in groups}}
    for i, tau in enumerate(taus):
        try:
            est = recursive(part.acc, part.gyr, part.fs, tau, bias=b)
        except GimbalLockError as err:  # say so, and leave this tau's errors out (NaN)
            print(f"tau = {tau:.3g} s: the filter's pitch reached +/-90 deg at t = {part.t[err.sample]:.1f} s "
                  "(gimbal lock: Euler angles fail there); its errors are left out (NaN). "
                  "lesson07.for_filter(rec, part) cuts a recording before such a stretch")
            for g in groups:
                out[g][i] = np.nan
            continue
        e = np.column_stack([wrap_angle(est.phi - phi_t), est.theta - theta_t])
        for g, m in masks.items():
            out[g][i] = rms_errors(e, m)
    return out


def plot_tradeoff(curves: dict, label: str = "", mark: float | None = TAU) -> Figure:
    """RMS error (deg) against tau (s, log axis): one panel per curve set (e.g. raw and bias-corrected gyro).

    ``curves``: panel title -> :func:`tradeoff` result.
    """
    fig, axs = plt.subplots(1, len(curves), figsize=(5.2 * len(curves), 3.8), sharey=True, squeeze=False)
    styles = {"quiet": "tab:blue", "accelerating": "tab:red"}
    for ax, (title, res) in zip(axs[0], curves.items(), strict=True):
        drawn: list[list[str]] = []  # groups whose curves are the same (one segment standing in for both) once
        for g in (k for k in res if k != "tau"):
            same = next((gs for gs in drawn if np.array_equal(res[gs[0]], res[g], equal_nan=True)), None)
            if same is None:
                drawn.append([g])
            else:
                same.append(g)
        for gs in drawn:
            c, name = styles.get(gs[0], None), " = ".join(gs)
            ax.plot(res["tau"], np.degrees(res[gs[0]][:, 0]), "-", color=c, label=f"{name}: roll")
            ax.plot(res["tau"], np.degrees(res[gs[0]][:, 1]), "--", color=c, label=f"{name}: pitch")
        if mark:
            ax.axvline(mark, color="0.4", lw=0.8, ls=":")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("crossover time constant tau (s)")
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="both", lw=0.3)
        ax.xaxis.set_major_formatter(_PLAIN)
        ax.yaxis.set_major_formatter(_PLAIN)
    axs[0, 0].set_ylabel("RMS error (deg)")
    axs[0, 0].legend(fontsize=8)
    if label:
        fig.suptitle(label, fontsize=10)
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------------------
# 07 The complementary filter
# --------------------------------------------------------------------------------------
#: Lesson 07's crossover grids (s): its trade-off sweep, and the exercise's finer sweep.
TAUS_07 = np.geomspace(0.1, 30.0, 14)


TAUS_07_FINE = np.geomspace(1.0, 4.0, 13)


def _chosen07(ask, reference: bool = False) -> tuple[Recording, Parts07]:
    """The recording and parts as the lesson's top cell leaves them (:func:`for_filter`; what it cuts, noted)."""
    r, part = ask.chosen(reference)
    return ask.once("for_filter", lambda: ask.said(for_filter, r, part))


def _calibration(ask, required: bool = True) -> mag.Calibration | None:
    """The ellipsoid fit on the sweep (lesson 05); ``required=False``: None (noted) where the fit refuses."""
    r, part = _chosen07(ask)
    if r.mag is None:
        ask.notes.append("no magnetometer: roll and pitch only, the heading from the gyro alone")
        return None

    def make():
        if part.sweep != lessons.COURSE_NAMES["sweep"]:
            ask.notes.append(f"this recording has no 'figure8' segment; the key used {part.sweep!r} in its place, "
                             "as the lesson does")
        _, _, m8 = evaluate.distinct_samples(r.segment(part.sweep))
        return mag.calibrate_ellipsoid(m8, field_uT=ask.said(lessons.field_strength, r, m8))

    try:
        return ask.once("cal", make)
    except IMULabError as err:
        if required:
            raise
        ask.notes.append(f"the magnetometer calibration failed ({err}); roll and pitch only")
        return None


def _curves(ask) -> dict[str, dict]:
    """The lesson's trade-off sweep (``TAUS_07``), with the raw gyro and with the bias from the rest removed."""
    r, part = _chosen07(ask, reference=True)
    return ask.once("curves", lambda: {
        "raw gyro": tradeoff(r, TAUS_07, bias=None, groups=part.groups),
        "bias from the opening rest removed": tradeoff(r, TAUS_07, bias="rest", groups=part.groups)})


def _q1_crossover(ask):
    tau = fusion.TAU
    wc, fc = fusion.crossover(tau), fusion.crossover_hz(tau)
    resp = pair_response(tau, np.array([0.1, 1.0, 10.0]) / tau)
    lp_db, hp_db = 20 * np.log10(resp["lp"]), 20 * np.log10(resp["hp"])
    lines = [f"tau = {tau:g} s: crossover w_c = 1/tau = {wc:.2f} rad/s, f_c = 1/(2 pi tau) = {fc:.4f} Hz"]
    for i, w in enumerate(resp["omega"]):
        lines.append(f"omega = {w:5.2f} rad/s: |LP| = {lp_db[i]:6.2f} dB ({resp['lp_phase'][i]:6.1f} deg), "
                     f"|HP| = {hp_db[i]:6.2f} dB ({resp['hp_phase'][i]:5.1f} deg), "
                     f"|LP + HP| = {resp['sum'][i]:.6f}")
    move = {t: float(pair_response(t, [2 * np.pi])["lp"][0]) for t in (0.5, tau)}
    k = 1.0 - np.exp(-1.0 / (tau * ask.rec.fs))
    lines += ["at the crossover LP and HP are both at -3 dB, phases -45 and +45 deg; a decade away one passes and "
              "the other is down 20 dB; their sum is 1 at every frequency, so the true angle passes unchanged",
              f"a one-second move (omega = 2 pi rad/s) passes LP at {move[0.5]:.2f} for tau 0.5 s and "
              f"{move[tau]:.3f} for tau {tau:g} s: that share of the accelerometer's error reaches the estimate",
              f"at this recording's {ask.rec.fs:.1f} Hz the recursive filter moves each angle k = 1 - exp(-dt/tau) "
              f"= {k:.2e} of the way to the absolute one per sample"]
    return lines, {"tau_s": tau, "crossover_rad_s": wc, "crossover_hz": fc, "omega": resp["omega"],
                   "lp_db": lp_db, "hp_db": hp_db, "lp_phase_deg": resp["lp_phase"],
                   "hp_phase_deg": resp["hp_phase"], "sum": resp["sum"], "lp_move_0.5": move[0.5],
                   "lp_move_5": move[tau], "k_per_sample": float(k)}


def _q2_trade(ask):
    r, part = _chosen07(ask)
    v = ask.said(lessons.peak_speed, ask.role("accelerating"))
    if v is not None:
        ask.standins("linear acceleration")
    sigma = ask.said(lessons.noise_density, r, part, "acc") * np.sqrt(r.fs) / G
    n_gyr = ask.said(lessons.noise_density, r, part)
    taus = np.array([0.5, 1.0, 2.0, 5.0, 10.0])
    b_dps = ask.said(table_bias_dps, r)  # the course's 0.3 deg/s, or this recording's (noted)
    bias = np.array([fusion.bias_error(b_dps, t) for t in taus])  # deg/s times s: deg
    left = _deg([fusion.noise_left(sigma, r.fs, t) for t in taus])
    walk = _deg([fusion.random_walk_cap(n_gyr, t) for t in taus])
    leak = (_deg([fusion.acceleration_leak(v, t) if t >= MOVE_07_S else np.nan for t in taus])
            if v is not None else None)  # n/a where tau is shorter than the move
    lines = [(f"peak speed of the moves v = {v:.2f} m/s; " if v is not None else "")
             + f"accelerometer tilt noise {_deg(sigma):.2f} deg per sample",
             f"tau (s) | bias {b_dps:g} deg/s: b tau | tilt noise left | random walk cap | "
             "acceleration leak v/(g tau)"]
    for i, t in enumerate(taus):
        lines.append(f"{t:7.1f} | {bias[i]:14.2f} deg | {left[i]:11.3f} deg | {walk[i]:11.3f} deg | "
                     + (f"{leak[i]:10.2f} deg" if leak is not None and np.isfinite(leak[i]) else "       n/a"))
    values = {"tau_s": taus, "speed_m_s": v, "tilt_noise_deg": float(_deg(sigma)), "bias_error_deg": bias,
              "noise_left_deg": left, "random_walk_deg": walk, "leak_deg": leak}
    if v is not None:
        balance = float(np.sqrt(v / (G * np.radians(b_dps))))  # b tau = v / (g tau)
        lines.append(f"lowering tau lets the acceleration leak in (as 1/tau), raising it the bias (as tau); the "
                     f"two balance at tau = sqrt(v / (g b)) = {balance:.1f} s; noise and random walk stay below "
                     f"{max(left.max(), walk.max()):.2f} deg")
        values["balance_tau_s"] = balance
    return lines, values


def _q3_sensors(ask):
    r, part = _chosen07(ask, reference=True)
    cal = _calibration(ask)
    comp = evaluate.on_recording(r, cal, tau=fusion.TAU, tau_heading=fusion.TAU_HEADING, bias="rest")
    ests = [evaluate.accelerometer_only(r, cal), evaluate.gyro_only(r, cal, bias=None),
            evaluate.gyro_only(r, cal, bias="rest"), comp]
    table = evaluate.rms_table(ests, r, part.groups)
    acc, raw, c = table[ests[0].name], table[ests[1].name], table[comp.name]
    lines = evaluate.format_table(table).split("\n") + [
        f"the filter (tau {fusion.TAU:g} s, bias from rest) over the whole recording: roll {c['all'][0]:.2f}, "
        f"pitch {c['all'][1]:.2f}, heading {c['all'][2]:.2f} deg RMS; while accelerating "
        f"{c['accelerating'][0]:.2f} / {c['accelerating'][1]:.2f} / {c['accelerating'][2]:.2f} deg",
        f"the accelerometer alone while accelerating: roll {acc['accelerating'][0]:.2f}, pitch "
        f"{acc['accelerating'][1]:.2f} deg (it reads the acceleration as tilt); the raw gyro over the recording: "
        f"heading {raw['all'][2]:.2f} deg (its bias integrates)"]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        heading_floor(r, part, cal, table, ests)
    lines += [ln for ln in out.getvalue().splitlines() if ln.strip()]
    if part.groups["quiet"] == part.groups["accelerating"]:
        ask.notes.append(f"this recording's one motion segment ({part.accelerating!r}) stands for both groups, "
                         "quiet and accelerating")
    return lines, {"table": table, "names": [e.name for e in ests]}


def _q4_best_tau(ask):
    r, part = _chosen07(ask)
    lines, values = [], {}
    for name, cv in _curves(ask).items():
        worst = np.maximum(cv["quiet"], cv["accelerating"]).max(axis=1)
        i, k = int(np.argmin(worst)), int(np.argmin(np.abs(cv["tau"] - fusion.TAU)))
        lines += [f"{name:35s}: best tau on the grid {cv['tau'][i]:5.2f} s, worst RMS (roll or pitch, quiet or "
                  f"accelerating) {_deg(worst[i]):.2f} deg",
                  f"{'':35s}  at tau {cv['tau'][k]:.2f} s: " + by_group(
                      {g: _fmt3(_deg(cv[g][k]), '.2f') for g in ("quiet", "accelerating")}, part.groups, "{g} {v}")
                  + " deg (roll, pitch)"]
        key = "raw" if name == "raw gyro" else "rest"
        values.update({f"best_tau_{key}_s": float(cv["tau"][i]), f"worst_{key}_deg": float(_deg(worst[i])),
                       f"tau_near_{key}_s": float(cv["tau"][k]), f"quiet_{key}_deg": _deg(cv["quiet"][k]),
                       f"accelerating_{key}_deg": _deg(cv["accelerating"][k]),
                       f"worst_{key}_curve_deg": _deg(worst)})
    rest, k = values["worst_rest_curve_deg"], int(np.argmin(np.abs(TAUS_07 - fusion.TAU)))
    cv = _curves(ask)["bias from the opening rest removed"]
    tau_err = cv["tau"] * _deg(cv["accelerating"][:, 1])  # constant if the error fell as 1/tau
    values["tau_times_pitch_error_deg_s"] = tau_err
    lines += ["bias removed, accelerating pitch: tau times the RMS error (deg s) "
              + ", ".join(f"{tau_err[k]:.2f} at {cv['tau'][k]:.2f} s" for k in (0, 5, 7, 9)),
              f"left of the best tau the acceleration leak dominates (it falls as tau grows, though more slowly "
              f"than the 1/tau of first-order theory: tau times it grows), right of it the gyro "
              f"bias (b tau): with the raw gyro they balance at {values['best_tau_raw_s']:.2f} s",
              f"with the bias removed: worst error {rest[k]:.2f} deg at {TAUS_07[k]:.2f} s, {rest[-1]:.2f} deg at "
              f"{TAUS_07[-1]:g} s; " + ("the curve flattens, but a bias the rest missed, or one that wanders, "
                                        "would cost b tau" if rest[-1] < 1.5 * rest[k] else
                                        "it rises again: the bias measured at rest was not exact or wandered, and "
                                        "what is left of it costs b tau")
              + f"; so the lesson takes tau = {fusion.TAU:g} s"]
    cal = _calibration(ask, required=False)
    if cal is not None:
        for t_h in (1.0, 5.0, 20.0):
            e = evaluate.on_recording(r, cal, tau_heading=t_h)
            values[f"heading_{t_h:g}_deg"] = psi = float(evaluate.rms_table([e], r, part.groups)[e.name]["all"][2])
            lines.append(f"tau_heading {t_h:4.1f} s: heading RMS {psi:.2f} deg")
    return lines, values


def _q5_bias(ask):
    r, part = _chosen07(ask)
    b = _deg(fusion.rest_bias(r.gyr, r.acc, r.t))
    lines = [f"gyro bias from the opening rest: {_fmt3(np.round(b, 3), '+.3f')} deg/s; left in, it costs about "
             f"b tau = {abs(b[0]) * fusion.TAU:.2f} deg in roll and {abs(b[1]) * fusion.TAU:.2f} deg in pitch at "
             f"tau {fusion.TAU:g} s (and b t without end in the gyro alone)"]
    values: dict[str, object] = {"rest_bias_dps": b}
    cal = _calibration(ask, required=False)
    after = r.between(r.segments[part.rest][1], r.t[-1])  # as if there had been no rest at the start
    learned = evaluate.on_recording(after, cal, bias=None, tau_bias=4 * fusion.TAU)
    values["learned_bias_dps"] = lb = _deg(learned.bias[-1])
    lines.append(f"learned without a rest (raw gyro from the end of the opening rest, {after.t[0]:.0f} s; "
                 f"tau_bias = 4 tau = {4 * fusion.TAU:g} s), at the end: "
                 f"{_fmt3(np.round(lb, 2), '+.2f')} deg/s (from the rest: {_fmt3(np.round(b, 2), '+.2f')})")
    if not part.truth:
        ask.notes.append("no ground truth: the errors with and without the bias are left out")
        return lines, values
    data = prepare(r, part.groups)
    for t_, unbiased in ((0.1, True), (2.0, True), (5.0, True), (20.0, True), (1.0, False), (20.0, False)):
        res = crossover_study(data, t_, unbiased)
        rq, rm = _deg(res["rms"]["quiet"]), _deg(res["rms"]["accelerating"])
        how = "removed" if unbiased else "not removed"
        lines.append(f"tau {t_:4.1f} s, bias {how}: RMS roll / pitch " + by_group(
            {"quiet": rq, "accelerating": rm}, part.groups, "{g} {v[0]:.2f} / {v[1]:.2f} deg"))
        values[f"study_{t_:g}_{'removed' if unbiased else 'kept'}_deg"] = np.concatenate([rq, rm])
    end = {"rest_end": (part.rest_end,)} if part.rest_end else {}
    row = evaluate.rms_table([learned], after, end)[learned.name]
    lines.append(f"raw gyro, bias learned: RMS roll / pitch / heading {row['all'][0]:.2f} / {row['all'][1]:.2f} / "
                 f"{row['all'][2]:.2f} deg from the end of the rest on"
                 + (f", {row['rest_end'][0]:.2f} / {row['rest_end'][1]:.2f} / {row['rest_end'][2]:.2f} deg at the "
                    "closing rest" if end else ""))
    lines.append("removing the bias measured at rest lets tau grow without the bias pulling the estimate off; "
                 "learning it (a PI filter) needs no rest, but takes a few tau_bias to settle")
    values["learned_deg"] = row
    return lines, values


def _q6_exercise(ask):
    r, part = _chosen07(ask, reference=True)
    limits = {g: np.radians(lim) for g, lim in LIMITS_07.items()}
    fine = tradeoff(r, TAUS_07_FINE, bias=None, groups=part.groups)
    ratio = np.maximum(fine["accelerating"][:, 0] / limits["accelerating"], fine["quiet"][:, 0] / limits["quiet"])
    i = int(np.argmin(ratio))
    tau = float(fine["tau"][i])
    acc, quiet = _deg(fine["accelerating"][i, 0]), _deg(fine["quiet"][i, 0])
    # the notebook's self-check on that tau: the filter run at it, against the limits
    verdict, detail = crossover_verdict(r, tau, LIMITS_07, part.groups)
    lines = [f"the worked solution's tau (the finer sweep, smallest error as a share of its limit): "
             f"tau = {tau:.2f} s: roll RMS " + by_group({"accelerating": acc, "quiet": quiet}, part.groups,
                                                         "{v:.2f} deg {g}", {"quiet": "in quiet motion"})
             + ("" if ratio[i] < 1 else " (above a limit: no tau on the finer grid meets the limits here)"),
             f"the self-check on it: [tau without a bias] {verdict}: {detail}",
             f"any tau that keeps roll under {LIMITS_07['accelerating']:g} deg accelerating and "
             f"{LIMITS_07['quiet']:g} deg quiet passes (the check runs the filter at the student's tau); too short "
             "lets the accelerations in, too long lets the bias drift in (b tau): the answer is the window between "
             "the two"]
    ok = ratio < 1
    if ok.any():
        lines.append(f"on the finer grid, tau from {fine['tau'][ok].min():.2f} to {fine['tau'][ok].max():.2f} s "
                     "meets both")
    values = {"tau_s": tau, "roll_accelerating_deg": float(acc), "roll_quiet_deg": float(quiet),
              "meets": bool(ratio[i] < 1), "check_verdict": verdict, "check_detail": detail}
    return lines, values


def key(rec: Recording) -> dict[str, Answer]:
    """Lesson 07: the crossover, what tau trades, each sensor against the filter, the best tau, the bias, the exercise.

    The filter is the lesson's (``evaluate.on_recording``: tau = ``fusion.TAU`` for roll and pitch,
    ``fusion.TAU_HEADING`` for heading, the gyro bias from the opening rest), on the recording and
    segments :func:`imu_lab.lessons.choose` gives, the magnetometer calibrated by the ellipsoid fit
    on the sweep (lesson 05). Errors are RMS against the reference, in degrees.
    """
    return answer_key(rec, QUESTIONS)


#: The exercise's limits on the roll RMS error without the bias removed (deg), per group of segments.
LIMITS_07 = CROSSOVER_LIMITS_DEG


#: How long each move of the course session's accelerating segment lasts (s, simulate.course_script):
#: the acceleration leak v / (g tau) assumes a longer tau.
MOVE_07_S = 1.0


#: The gyro bias of the lesson's first-order table (deg/s: the y axis of the simulated session's gyro).
BIAS_07_DPS = 0.3


# --------------------------------------------------------------------------------------
# The core lesson's cells: the comparison, the slider, the exercise, the Kalman filter
# --------------------------------------------------------------------------------------
def show_errors(rec: Recording, part: Parts07, estimates, cal=None) -> None:
    """The RMS table of ``estimates`` against the truth in ``part.groups`` (deg), or one sentence why it is skipped;
    with ``cal``, then :func:`heading_floor`'s lines on what limits the filter's heading."""
    if part.compare("the RMS table"):
        table = evaluate.rms_table(list(estimates), rec, part.groups)
        print(evaluate.format_table(table))
        if cal is not None and len(estimates) == 4:
            heading_floor(rec, part, cal, table, estimates)


def magnetometer_heading_error(rec: Recording, cal, names) -> tuple[float, float, int] | None:
    """The magnetometer's own heading error in segments ``names``: the calibrated field with the TRUE roll and
    pitch (so the accelerometer plays no part) against the true heading, at the distinct magnetometer samples
    with a reference. ``(RMS, mean, samples)`` in rad; None where no such sample is left."""
    from ..heading import heading_error, heading_from_body
    from ..rotations import quat_to_euler

    idx, _, m = evaluate.distinct_samples(rec)
    q = rec.ref_quat[idx]
    keep = np.all(np.isfinite(q), axis=1) & segment_mask(rec, names)[idx]
    if not keep.any():
        return None
    phi, theta, psi = quat_to_euler(q[keep])
    e = heading_error(heading_from_body(mag.apply_calibration(m[keep], cal), phi, theta), psi)
    return float(np.sqrt(np.mean(e ** 2))), float(np.mean(e)), int(keep.sum())


def heading_floor(rec: Recording, part: Parts07, cal, table: dict, estimates) -> None:
    """What limits the filter's heading (printed, numbers of this recording): the magnetometer's own heading error
    in quiet motion and its mean (the slow part, which the low-pass keeps), on a simulated recording the same with
    the simulator's exact calibration, beside the filter's and the gyro's (less its rest bias) heading RMS."""
    if rec.mag is None:
        return
    quiet = part.groups["quiet"]
    got = magnetometer_heading_error(rec, cal, quiet)
    if got is None:
        return
    rms, mean, _ = got
    g = "quiet" if "quiet" in next(iter(table.values())) else "all"
    filt, gyro = (float(table[e.name][g][2]) for e in (estimates[3], estimates[2]))  # the table's deg
    where = "in quiet motion" if g == "quiet" else "over the recording"
    lines = [f"heading {where}: the magnetometer alone, tilt-corrected with the TRUE roll and pitch (its own error "
             f"only), is off by {np.degrees(rms):.2f} deg RMS, {np.degrees(mean):+.2f} deg of it on average"]
    if rec.simulated:
        exact = mag.Calibration(h=lessons.ICM20948.mag.h, S=np.linalg.inv(lessons.ICM20948.mag.D),
                                method="the simulator's distortion")
        ex = magnetometer_heading_error(rec, exact, quiet)
        if ex is not None:
            lines.append(f"with the simulator's exact calibration (known only in a simulation) it would be "
                         f"{np.degrees(ex[0]):.2f} deg RMS, {np.degrees(ex[1]):+.2f} deg on average: the rest is the "
                         "error of the calibration fitted to the sweep (an ellipsoid fit cannot see a small rotation "
                         "in the soft iron)")
    lines.append("the filter's low-pass removes the fast part of that error but keeps its slow part (the mean, and "
                 "whatever changes more slowly than the heading's crossover), as it keeps the true heading: heading "
                 f"RMS of the filter {filt:.2f} deg, of the gyro less its rest bias {gyro:.2f} deg "
                 + ("(the gyro's drift over this recording is smaller than the magnetometer's slow error: here the "
                    "gyro alone gives the better heading, and the filter's is only as good as the magnetometer's "
                    + ("calibration)" if rec.simulated else "slow error: its calibration, or a disturbed field)")
                    if filt > gyro else
                    "(the gyro's drift over this recording is larger than the magnetometer's slow error: here the "
                    "filter gives the better heading)"))
    print("\n".join(lines))


def estimates(rec: Recording, part: Parts07, cal) -> list:
    """The lesson's four estimates: the accelerometer alone, the gyro alone (raw, and less the rest bias), and the
    complementary filter (tau = ``fusion.TAU``, bias from the rest); [] without a gyroscope (said so)."""
    if not part.needs_gyro("the filter and each sensor alone"):
        return []
    return [evaluate.accelerometer_only(rec, cal), evaluate.gyro_only(rec, cal, bias=None),
            evaluate.gyro_only(rec, cal, bias="rest"),
            evaluate.on_recording(rec, cal, tau=fusion.TAU, tau_heading=fusion.TAU_HEADING, bias="rest")]


def plot_lesson_estimates(rec: Recording, part: Parts07, ests) -> Figure | None:
    """:func:`plot_estimates` of the accelerometer alone, the gyro less the rest bias and the filter, over the
    accelerating moves (the tilts to the yaw turns on the simulated session)."""
    if not ests:
        return None
    t0, t1 = (40.0, 108.0) if part.scripted else rec.segments[part.accelerating]
    return plot_estimates(rec, [ests[0], ests[2], ests[3]], t0=t0, t1=t1)


def slider(rec: Recording, part: Parts07) -> widgets.interactive | None:
    """The crossover slider (:func:`crossover_explorer`) on ``rec``; without a gyroscope, one sentence and None."""
    if not part.needs_gyro("the slider"):
        return None
    return crossover_explorer(prepare(rec, part.groups))


#: The slider questions' settings: (tau s, bias removed).
SLIDER_RUNS = ((0.1, True), (2.0, True), (5.0, True), (20.0, True), (1.0, False), (20.0, False))


def slider_answers(rec: Recording, part: Parts07) -> None:
    """The computed answers to the slider questions (instructor version): RMS roll / pitch per group at the
    questions' settings, and the share of a one-second move the low-pass passes at 0.5 s and 5 s."""
    if not part.compare("the crossover study"):
        return
    data = prepare(rec, part.groups)
    for t_, unbiased in SLIDER_RUNS:
        res = crossover_study(data, t_, unbiased)
        rms = {g: np.degrees(v) for g, v in res["rms"].items()}
        print(f"tau {t_:4.1f} s, bias {'removed' if unbiased else 'not removed'}: RMS roll / pitch "
              + by_group(rms, part.groups, "{g} {v[0]:.2f} / {v[1]:.2f} deg"))
    lp = [pair_response(t, [2 * np.pi])["lp"][0] for t in (0.5, 5.0)]
    print(f"|LP| at 2 pi rad/s: {lp[0]:.2f} for tau 0.5 s, {lp[1]:.3f} for tau 5 s "
          f"(accelerometer alone: {np.degrees(res['rms_acc']):.1f} deg pitch RMS while accelerating)")


def fresh_steps(n: int = 6, rng=None) -> list[tuple]:
    """``n`` fresh inputs of the complementary step: ``(theta_prev, rate, theta_acc, tau, dt)``.

    Drawn at random on every call (``rng`` for a repeatable draw): sequences of 5 to 50 previous
    estimates and accelerometer angles (rad, within +/-80 deg), gyro rates (rad/s, within +/-6),
    and one ``tau`` (0.05 to 20 s) and ``dt`` (0.5 to 50 ms) per input.
    """
    rng = np.random.default_rng() if rng is None else rng
    out = []
    for _ in range(n):
        m = int(rng.integers(5, 51))
        lim = np.radians(80.0)
        out.append((rng.uniform(-lim, lim, m), rng.uniform(-6.0, 6.0, m), rng.uniform(-lim, lim, m),
                    float(np.exp(rng.uniform(np.log(0.05), np.log(20.0)))),
                    float(np.exp(rng.uniform(np.log(5e-4), np.log(0.05))))))
    return out


def rest_tilt_noise(rec: Recording, part) -> float:
    """The accelerometer angle's noise per sample (rad): the standard deviation of its pitch and roll over the
    opening rest, averaged (printed)."""
    rest = rec.segment(part.rest)
    phi, theta = tilt_exact(rest.acc)
    s = float(np.mean([np.std(wrap_angle(phi - phi[0])), np.std(theta)]))
    print(f"accelerometer angle noise at rest: {np.degrees(s):.3f} deg per sample ({rest.t[-1] - rest.t[0]:.1f} s "
          f"of segment {part.rest!r})")
    return s


def kalman_vs_tuned(rec: Recording, part: Parts07, tau_kalman: float) -> None:
    """The tuned crossover on the recording against the Kalman filter's: the best tau of the trade-off sweep
    (:data:`TAUS_07`, roll and pitch, quiet and accelerating, bias from the rest removed and raw), and the worst
    RMS error at the Kalman tau, at the lesson's tau and at the best one (printed)."""
    if not part.compare("the comparison with the tuned tau"):
        return
    grid = np.unique(np.concatenate([TAUS_07, [tau_kalman, fusion.TAU]]))
    for name, bias in (("bias from the rest removed", "rest"), ("raw gyro", None)):
        with contextlib.redirect_stdout(io.StringIO()):
            cv = tradeoff(rec, grid, bias=bias, groups=part.groups)
        worst = np.degrees(np.maximum(cv["quiet"], cv["accelerating"]).max(axis=1))
        best = int(np.nanargmin(np.where(np.isfinite(worst), worst, np.inf)))
        at = {t: worst[int(np.argmin(np.abs(grid - t)))] for t in (tau_kalman, fusion.TAU)}
        edge = " (the grid's end: the error still falls there)" if best in (0, grid.size - 1) else ""
        print(f"{name}: tuned tau (best on the grid {grid[0]:g} to {grid[-1]:g} s) {grid[best]:.2f} s{edge}, worst RMS "
              f"{worst[best]:.2f} deg; at the Kalman tau {tau_kalman:.2f} s {at[tau_kalman]:.2f} deg; at the "
              f"lesson's {fusion.TAU:g} s {at[fusion.TAU]:.2f} deg")
    print("(worst RMS: the largest of the four RMS errors, roll and pitch, in quiet motion and while accelerating; "
          "the tuned tau makes it smallest)")


def kalman_crossover(rec: Recording, part: Parts07) -> float:
    """Section 5 in one call: ``Q`` from the gyro's noise density, ``R`` from the accelerometer angle's noise at rest
    (:func:`noise_levels`), the steady-state gain ``K`` from python-control's ``dlqe`` (and the closed form
    :func:`imu_lab.kalman.steady_state_gain`), its crossover ``tau = dt (1 - K) / K``, then
    :func:`kalman_vs_tuned` (printed). Returns the Kalman tau (s)."""
    dt = 1.0 / rec.fs
    n_g, sigma = noise_levels(rec, part)
    q, r = kalman.process_noise(n_g, dt), sigma ** 2
    k_closed, _ = kalman.steady_state_gain(q, r)
    try:
        k, _ = kalman.dlqe_gain(q, r)
    except IMULabError as err:
        print(f"{err}: the closed form stands in for dlqe")
        k = k_closed
    tau_kf = kalman.crossover_tau(k, dt)
    print(f"Q = {q:.3e} rad^2, R = {r:.3e} rad^2: K = {k:.5f} (closed form {k_closed:.5f}), "
          f"the crossover this gain implies: tau = {tau_kf:.2f} s")
    kalman_vs_tuned(rec, part, tau_kf)
    return tau_kf


def _q7_step(ask):
    rng = np.random.default_rng(7)
    theta_prev, rate, theta_acc, tau, dt = fresh_steps(1, rng)[0]
    got = kalman.complementary_step(theta_prev[0], rate[0], theta_acc[0], tau, dt)
    a = tau / (tau + dt)
    lines = ["theta_k = a (theta_{k-1} + omega dt) + (1 - a) theta_acc with a = tau / (tau + dt): predict with the "
             "gyro, then move the share 1 - a of the way to the accelerometer's angle (kalman.complementary_step)",
             f"e.g. theta_prev {theta_prev[0]:+.4f} rad, omega {rate[0]:+.4f} rad/s, theta_acc {theta_acc[0]:+.4f} "
             f"rad, tau {tau:.3f} s, dt {dt * 1e3:.3f} ms: a = {a:.6f}, theta_k = {float(got):+.6f} rad",
             "typical slips: a and 1 - a swapped (the estimate follows the accelerometer), the rate not multiplied "
             "by dt, a = exp(-dt/tau) (the package's recursive filter's pole: close, but not this step)"]
    return lines, {"a": a, "theta_k": float(got)}


def _q8_kalman(ask):
    r, part = _chosen07(ask)
    dt = 1.0 / r.fs
    n_g, sigma = ask.said(noise_levels, r, part)
    q, rr = kalman.process_noise(n_g, dt), sigma ** 2
    k0, p0 = kalman.steady_state_gain(q, rr)
    try:
        k, p = kalman.dlqe_gain(q, rr)
    except IMULabError as err:
        ask.notes.append(f"{err}: the closed form stands in for dlqe")
        k, p = k0, p0
    tau = kalman.crossover_tau(k, dt)
    lines = [f"gyro noise density {np.degrees(n_g):.4f} deg/s/sqrt(Hz): Q = N^2 dt = {q:.3e} rad^2; accelerometer "
             f"angle noise at rest {np.degrees(sigma):.3f} deg: R = {rr:.3e} rad^2",
             f"dlqe: K = {k:.5f} (closed form {k0:.5f}); tau = dt (1 - K) / K = {tau:.2f} s "
             f"(small-gain limit sigma sqrt(dt) / N = {kalman.noise_crossover_tau(sigma, n_g, dt):.2f} s)"]
    values = {"K": k, "K_closed": k0, "P": p, "tau_kalman_s": tau}
    if part.truth:
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            kalman_vs_tuned(r, part, tau)
        lines += [ln for ln in out.getvalue().splitlines() if ln.strip()]
    lines.append("the Kalman model knows only white sensor noise; the linear acceleration of the moves and the gyro "
                 "bias are not in it, and they decide the tuned tau")
    return lines, values


QUESTIONS = (("The crossover of the lesson's tau", _q1_crossover),
             ("What lowering or raising tau trades (first-order theory, this sensor; 07b)", _q2_trade),
             ("Each sensor alone and the filter against the reference", _q3_sensors),
             ("The best tau from the trade-off sweep, and why it sits there (07b)", _q4_best_tau),
             ("What the gyro bias does: the slider's settings; removed at rest or learned (07b)", _q5_bias),
             ("A crossover without the bias (07b's exercise)", _q6_exercise),
             ("The complementary filter's update step (the exercise)", _q7_step),
             ("The steady-state Kalman filter's crossover against the tuned tau", _q8_kalman))


def noise_levels(rec: Recording, part) -> tuple[float, float]:
    """``(N_g, sigma)``: the gyro's white-noise density (rad/s/sqrt(Hz); the datasheet's for the simulated sensor,
    else measured at rest; without a gyroscope the ICM-20948 datasheet's, said so) and the accelerometer angle's
    noise per sample at rest (rad), :func:`rest_tilt_noise`."""
    if rec.gyr is None:
        from ..recordings.simulate import ICM20948

        print("No gyroscope in this recording: the gyro's noise density is the ICM-20948 datasheet's "
              f"({np.degrees(ICM20948.gyro.noise_density):.3f} deg/s/sqrt(Hz)).")
        n_g = ICM20948.gyro.noise_density
    else:
        n_g = lessons.noise_density(rec, part)
    return float(n_g), rest_tilt_noise(rec, part)


def vqf_variants(rec: Recording, cal) -> list:
    """VQF three ways, each named for the table: online with its defaults, online with ``biasClip`` 5 deg/s (the
    ICM-20948's zero-rate tolerance) and offline with the same (07b)."""
    out = []
    for offline, params, tag in ((False, {}, "default"), (False, {"biasClip": 5.0}, "biasClip 5 deg/s"),
                                 (True, {"biasClip": 5.0}, "biasClip 5 deg/s")):
        e = evaluate.vqf_estimate(rec, cal, offline=offline, **params)
        out.append(e._replace(name=f"{e.name} ({tag})"))
    return out


def acceleration_noise(rec: Recording, part: Parts07) -> float | None:
    """The accelerometer pitch's error against the truth while the body accelerates, as a standard deviation (rad):
    what an R that includes the moves would hold (07b); None without a ground truth (said so)."""
    if not part.compare("the accelerometer's error while accelerating"):
        return None
    m = segment_mask(rec, part.groups["accelerating"])
    _, theta_a = tilt_exact(rec.acc)
    e = (theta_a - truth(rec)[1])[m]
    return float(np.std(e))
