"""Lesson 06, heading: the tilt-compensation slider, the error models, the heading on a recording."""

from __future__ import annotations

import numpy as np

from .. import evaluate
from .. import heading as hd
from .. import magnetometer as mag
from ..conventions import wrap_angle
from ..heading import _tilt_matrix, _turn, field_world, heading, heading_error, rms
from ..recordings.recording import Recording
from ..recordings.simulate import BERLIN
from ..rotations import Rx, Ry
from ..tilt import tilt_exact
from ..validate import IMULabError, numbers, radians
from . import parts as lessons
from .answers import Answer, _deg, _fmt3, _longest_referenced, answer_key
from .figures import Live
from .lesson05 import _sweep


def heading_error_model(phi, theta, psi, dip, tilt_error=(0.0, 0.0)) -> dict:
    """Heading errors (rad) of an ideal magnetometer on a body at (phi, theta, psi), field of dip ``dip``.

    The body reads ``m_B = (Rz(psi) Ry(theta) Rx(phi))^T m_I``. Returns the error of the
    heading read without tilt compensation (``"uncompensated"``) and with tilt
    compensation using a roll and pitch that are off by ``tilt_error`` = (d_phi,
    d_theta) rad (``"compensated"``, zero for exact tilt). Inputs broadcast.
    """
    phi, theta, psi = np.broadcast_arrays(*(np.asarray(x, float) for x in (phi, theta, psi)))
    for name, x in (("phi", phi), ("theta", theta), ("psi", psi), ("tilt_error", tilt_error)):
        radians(x, name)
    return _error_model(phi, theta, psi, field_world(dip), tilt_error)


def _error_model(phi, theta, psi, m_world, tilt_error=(0.0, 0.0)) -> dict:
    # heading_error_model for broadcast angles and a world field, without the checks of units
    shape = psi.shape
    m_h = _rz_t(psi, m_world).reshape(-1, 3)
    phi, theta = phi.ravel(), theta.ravel()
    m_b = np.einsum("nji,nj->ni", _tilt_matrix(phi, theta), m_h)  # R_tilt^T m_H
    unc = heading(m_b)
    comp = heading(_turn(m_b, phi + tilt_error[0], theta + tilt_error[1]))
    return {"uncompensated": heading_error(unc, psi.ravel()).reshape(shape),
            "compensated": heading_error(comp, psi.ravel()).reshape(shape)}


def _rz_t(psi, v) -> np.ndarray:
    # Rz(psi)^T v for every psi: the world vector seen in the horizon frame
    c, s = np.cos(psi), np.sin(psi)
    return np.stack([c * v[0] + s * v[1], -s * v[0] + c * v[1], np.broadcast_to(v[2], np.shape(psi))], axis=-1)


def uncompensated_error_curve(tilts, dip, axis: str = "pitch", n_yaw: int = 360, stat: str = "max") -> np.ndarray:
    """Heading error (rad) over a full turn when tilt compensation is skipped, for each tilt (rad).

    ``stat``: "max" the worst over all yaws, "rms" the root mean square over a turn.
    ``axis``: tilt about "roll" or "pitch" (both give the same curves: rolling while
    facing north is pitching while facing west). Rolled by phi while facing north, the
    heading reads ``atan(sin(phi) tan(dip))`` instead of 0; pitched by theta while
    facing west, ``atan2(F_h, F_v sin(theta))`` instead of 90 deg. The error grows with
    ``tan(dip) = F_v / F_h``: fast at high latitudes, where the field is steep.
    """
    if axis not in ("roll", "pitch"):
        raise IMULabError(f"axis must be 'roll' or 'pitch'; got {axis!r}")
    if stat not in ("max", "rms"):
        raise IMULabError(f"stat must be 'max' or 'rms'; got {stat!r}")
    tilts = np.atleast_1d(numbers(tilts, "tilts"))
    radians(tilts, "tilts")  # and the dip in field_world
    psi = np.linspace(-np.pi, np.pi, n_yaw, endpoint=False)
    T, P = np.meshgrid(tilts, psi, indexing="ij")
    phi, theta = (T, np.zeros_like(T)) if axis == "roll" else (np.zeros_like(T), T)
    err = _error_model(phi, theta, P, field_world(dip))["uncompensated"]
    return np.max(np.abs(err), axis=1) if stat == "max" else np.sqrt(np.mean(err**2, axis=1))


def error_by_tilt(result: dict, centres_deg=(0.0, 15.0, 30.0), tol_deg: float = 1.0) -> dict:
    """RMS heading error (rad) of a :func:`recording_heading` result, grouped by the true total tilt.

    For each centre c (deg), the samples whose tilt is within ``tol_deg`` of c.
    Returns ``{c: (rms_error, n_samples)}``.
    """
    tilt = np.degrees(result["tilt"])
    out = {}
    for c in centres_deg:
        sel = np.abs(tilt - c) <= tol_deg
        if not sel.any():
            raise IMULabError(f"no samples with a tilt within {tol_deg} deg of {c} deg")
        out[c] = (rms(result["error"][sel]), int(sel.sum()))
    return out


# --------------------------------------------------------------------------------------
# The slider experiment: tilt and a wrong tilt
# --------------------------------------------------------------------------------------
def tilt_compensation_demo(roll_deg: float = 15.0, pitch_deg: float = 0.0, dip_deg: float = 68.0,
                           tilt_error_deg: float = 0.0, n_yaw: int = 181) -> dict:
    """The numbers behind the tilt-compensation sliders.

    An ideal magnetometer on a body at roll ``roll_deg``, pitch ``pitch_deg`` turns once
    about the vertical in a field of dip ``dip_deg``. Returns the true yaws ``psi``
    (rad, (n_yaw,)), the heading errors (rad) without tilt compensation and with it
    when both roll and pitch are off by ``tilt_error_deg``, and their worst values (rad).
    """
    psi = np.linspace(-np.pi, np.pi, n_yaw)
    d = np.radians(tilt_error_deg)
    e = heading_error_model(np.radians(roll_deg), np.radians(pitch_deg), psi, np.radians(dip_deg), (d, d))
    return {"psi": psi, "uncompensated": e["uncompensated"], "compensated": e["compensated"],
            "worst_uncompensated": float(np.max(np.abs(e["uncompensated"]))),
            "worst_compensated": float(np.max(np.abs(e["compensated"])))}


def uncompensated_error_where(roll_deg: float = 15.0, pitch_deg: float = 0.0, dip_deg: float = 68.0,
                              n_yaw: int = 3600) -> dict:
    """Where, over a full turn, the heading error without tilt compensation is largest and where it is zero.

    The body of :func:`tilt_compensation_demo` (roll, pitch, dip in deg) on a grid of
    ``n_yaw`` yaws. Returns ``worst`` (rad, the largest ``|error|``), ``psi_worst`` (rad,
    the yaws where it is reached, to the grid's step), ``psi_zero`` (rad, the yaws where
    the error changes sign, interpolated; a jump through +/-180 deg is not a zero) and
    ``at_north`` (rad, the error at yaw 0).
    """
    psi = np.linspace(-np.pi, np.pi, int(n_yaw), endpoint=False)
    e = heading_error_model(np.radians(roll_deg), np.radians(pitch_deg), psi, np.radians(dip_deg))["uncompensated"]
    a = np.abs(e)
    worst = float(a.max())
    peak = (a >= np.roll(a, 1)) & (a > np.roll(a, -1)) & (a >= worst - 1e-4)
    e_next = np.roll(e, -1)
    cross = ((e == 0) | (e * e_next < 0)) & (np.abs(e - e_next) < np.pi / 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(e == 0, 0.0, e / (e - e_next))
    zeros = wrap_angle(psi[cross] + frac[cross] * (2 * np.pi / n_yaw))
    return {"worst": worst, "psi_worst": wrap_angle(psi[peak]), "psi_zero": np.unique(np.round(zeros, 6)),
            "at_north": float(e[np.argmin(np.abs(psi))])}


def show_tilt_compensation(roll_deg: float = 15.0, pitch_deg: float = 0.0, dip_deg: float = 68.0,
                           tilt_error_deg: float = 0.0):
    """Draw :func:`tilt_compensation_demo`: heading error against the true yaw, with and without compensation."""
    return tilt_compensation_figure(roll_deg, pitch_deg, dip_deg, tilt_error_deg).fig


def tilt_compensation_figure(roll_deg: float = 15.0, pitch_deg: float = 0.0, dip_deg: float = 68.0,
                             tilt_error_deg: float = 0.0) -> Live:
    """:func:`show_tilt_compensation`'s figure, with an ``update(**values)`` for the sliders."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.4))
    (unc,) = ax.plot([], [], color="tab:red", lw=1.5, label="no tilt compensation")
    (comp,) = ax.plot([], [], color="tab:blue", lw=1.5, label="compensated, with roll and pitch off by the error set")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlim(-180, 180)
    ax.set_xticks((-180, -90, 0, 90, 180))
    ax.set_xlabel("true yaw psi (deg)")
    ax.set_ylabel("heading error (deg)")
    # below the axes, where it covers no part of the curves; the numbers are in the title (a legend that
    # changed with every move would cost more to draw than the curves)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    title = ax.set_title(" ", fontsize=9)
    fig.subplots_adjust(left=0.1, right=0.98, bottom=0.24, top=0.88)

    def update(roll_deg, pitch_deg, dip_deg, tilt_error_deg):
        d = tilt_compensation_demo(roll_deg, pitch_deg, dip_deg, tilt_error_deg)
        x = np.degrees(d["psi"])
        unc.set_data(x, np.degrees(d["uncompensated"]))
        comp.set_data(x, np.degrees(d["compensated"]))
        # the y axis follows the data (up to the 180 deg of a compass pointing backwards), so no curve is clipped
        worst = np.degrees(max(d["worst_uncompensated"], d["worst_compensated"]))
        lim = next(v for v in (2, 5, 10, 15, 30, 45, 60, 90, 135, 180) if v >= min(1.1 * worst, 180))
        ax.set_ylim(-1.04 * lim, 1.04 * lim)
        ax.set_yticks(np.linspace(-lim, lim, 5))
        title.set_text(f"roll {roll_deg:g} deg, pitch {pitch_deg:g} deg, dip {dip_deg:g} deg\nworst error "
                       f"{np.degrees(d['worst_uncompensated']):.1f} deg without compensation (red), "
                       f"{np.degrees(d['worst_compensated']):.1f} deg compensated with the tilt "
                       f"{tilt_error_deg:g} deg off (blue)")

    update(roll_deg, pitch_deg, dip_deg, tilt_error_deg)
    return Live(fig, update, moving=(unc, comp, title))


def tilt_compensation_explorer():
    """Sliders for roll, pitch, dip and a tilt error, drawing :func:`show_tilt_compensation`."""
    from .widgets import explorer, slider

    return explorer(
        tilt_compensation_figure,
        roll_deg=slider(15.0, -45.0, 45.0, 1.0, "roll phi", "deg"),
        pitch_deg=slider(0.0, -45.0, 45.0, 1.0, "pitch theta", "deg"),
        dip_deg=slider(68.0, -80.0, 80.0, 1.0, "dip of the field", "deg"),
        tilt_error_deg=slider(0.0, -5.0, 5.0, 0.25, "error of roll and pitch", "deg"),
    )


# --------------------------------------------------------------------------------------
# Figures on a recording
# --------------------------------------------------------------------------------------
def heading_plot(results: dict, title: str = ""):
    """Headings (deg) of several results over time, against the truth and with their errors if they have one.

    ``results`` maps a label to a :func:`recording_heading` result (with ``psi_true`` and
    ``error``: the truth is drawn on top of the estimates, dashed, and a lower panel shows the
    errors) or to a :func:`recording_heading_estimate` one (no truth: the headings alone).
    """
    import matplotlib.pyplot as plt

    first = next(iter(results.values()))
    truth = "psi_true" in first
    if truth:
        fig, (ax, axe) = plt.subplots(2, 1, figsize=(11, 5.5), sharex=True, height_ratios=(2, 1))
    else:
        fig, ax = plt.subplots(figsize=(11, 3.8))
    for label, r in results.items():
        ax.plot(r["t"], np.degrees(r["psi"]), ".", ms=1.5, label=label)
        if truth:
            axe.plot(r["t"], np.degrees(r["error"]), lw=0.7,
                     label=f"{label}: RMS {np.degrees(rms(r['error'])):.2f} deg")
    if truth:
        ref = np.degrees(first["psi_true"])
        ref = np.where(np.r_[False, np.abs(np.diff(ref)) > 180], np.nan, ref)  # no line across the +/-180 cut
        ax.plot(first["t"], ref, color="k", lw=1.2, ls=(0, (5, 3)), zorder=5, label="ground truth")
    ax.set_ylabel("yaw psi (deg)")
    ax.set_yticks((-180, -90, 0, 90, 180))
    ax.legend(fontsize=8, loc="lower left", markerscale=6)
    ax.set_title(title, fontsize=10)
    if truth:
        axe.axhline(0, color="k", lw=0.5)
        axe.set_ylabel("error (deg)")
        axe.legend(fontsize=8, loc="best")
    (axe if truth else ax).set_xlabel("time (s)")
    fig.tight_layout()
    return fig


def tilt_error_plot(results: dict, dip: float, centres_deg=(0.0, 15.0, 30.0), title: str = ""):
    """Heading error (deg) against tilt: the recording's turns as points, the theory as lines.

    ``results`` maps a label to a :func:`recording_heading` result; for each pose (true
    tilt within 1 deg of a centre) its RMS (circle) and worst (triangle) error are drawn.
    The lines are :func:`uncompensated_error_curve` at the field's dip ``dip`` (rad): the
    worst (dashed) and RMS (solid) error of a full turn without tilt compensation.
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    tilts = np.radians(np.linspace(0.2, 35, 120))
    ax.plot(np.degrees(tilts), np.degrees(uncompensated_error_curve(tilts, dip, stat="max")), "k--", lw=1,
            label="theory, no compensation: worst over a turn")
    ax.plot(np.degrees(tilts), np.degrees(uncompensated_error_curve(tilts, dip, stat="rms")), "k-", lw=1,
            label="theory, no compensation: RMS over a turn")
    # each result's markers smaller than the one before and drawn over it: equal errors (level) stay visible
    for j, ((label, r), col) in enumerate(zip(results.items(), ("tab:blue", "tab:red", "tab:green", "tab:orange"),
                                              strict=False)):
        tilt, ms = np.degrees(r["tilt"]), max(10.0 - 3.5 * j, 3.0)
        for k, c in enumerate(centres_deg):
            e = np.abs(np.degrees(r["error"][np.abs(tilt - c) <= 1.0]))
            ax.plot(c, np.sqrt(np.mean(e**2)), "o", color=col, ms=ms, zorder=3 + j,
                    label=f"{label}: RMS" if k == 0 else None)
            ax.plot(c, e.max(), "^", color=col, ms=ms, zorder=3 + j, label=f"{label}: worst" if k == 0 else None)
    ax.set_yscale("log")
    ax.set_ylim(0.1, 400)
    ax.set_xlabel("true tilt (deg)")
    ax.set_ylabel("heading error (deg)")
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------------------
# The calibration on a recording, against none
# --------------------------------------------------------------------------------------
def check_spans_same(a, b) -> bool:
    """Do two lists of spans ``(t0, t1, off)`` name the same times (to 0.1 s)?"""
    return [(round(t0, 1), round(t1, 1)) for t0, t1, _ in a] == [(round(t0, 1), round(t1, 1)) for t0, t1, _ in b]


def label(cal: mag.Calibration) -> str:
    """How a cell names the calibration in use: "full calibration" for a fit, else its method."""
    return "full calibration" if cal.method == "ellipsoid fit" else f"no calibration, {cal.method[6:-1]}"


def against_none(turns: Recording, cal: mag.Calibration, check) -> dict:
    """The heading with ``cal`` held against the heading from the readings as they came (printed).

    ``check`` is lesson 05's :func:`~imu_lab.lessons.lesson05.check_sweep` of the sweep. With a
    ground truth: the RMS heading error (true tilt) both ways, and a plain sentence when the
    calibration is worse than none. Without one: how far the two headings (accelerometer tilt) lie
    apart. Returns the heading from the readings as they came, ``{label: result}``, for the plot
    when the sweep is not a clean one or the calibration is worse than none (else ``{}``).
    """
    none = check.as_they_came
    if cal.method != "ellipsoid fit":
        maker = " (BROAD's magnetometer is calibrated by its maker)" if turns.name.startswith("BROAD") else ""
        print(f"no calibration sweep: the heading uses the readings as they came{maker}")
        return {}
    if turns.ref_quat is None:
        res_cal, res_none = (evaluate.recording_heading_estimate(turns, c) for c in (cal, none))
        d = np.abs(hd.heading_error(res_cal["psi"], res_none["psi"]))
        print(f"no ground truth: the tilt-compensated headings with the calibration and from the readings as they came "
              f"lie {_deg(rms(d)):.1f} deg RMS apart (worst {_deg(d.max()):.1f} deg); which is right needs a truth or "
              "a compass")
        return {} if check.clean else {"tilt-compensated (accelerometer tilt), readings as they came": res_none}
    res_cal, res_none = (evaluate.recording_heading(turns, c, tilt="true") for c in (cal, none))
    e_cal, e_none = _deg(rms(res_cal["error"])), _deg(rms(res_none["error"]))
    print(f"RMS heading error, true tilt: {e_cal:.2f} deg with the calibration, {e_none:.2f} deg with the readings "
          "as they came")
    worse = e_cal > 1.1 * e_none + 0.2  # beyond what another sweep of the same sensor would change
    if worse:
        why = f" ({check.why()})" if check.why() else ""
        print(f"the calibration is worse than none on this recording{why}: the cells below keep it, to show "
              "what it does, but the readings as they came give the better heading here")
    elif e_cal >= e_none:
        print("the calibration gains nothing over the readings as they came here (a magnetometer its maker "
              "calibrated has little left to correct)")
    elif not check.simulated:
        gain = ("the calibration gives the better heading here" if e_cal < (e_none - 0.2) / 1.1 else
                "the two headings are about as good here (within what another sweep would change)")
        spans = ", ".join(f"{a:.1f}-{b:.1f} s" for a, b, _ in check.spans)
        spans = (f"; both headings include the disturbed spans ({spans}), where no heading from this magnetometer "
                 "is to be trusted" if spans else "")
        left = ", ".join(f"{a:.1f}-{b:.1f} s" for a, b, _ in cal.disturbed) or "no span"
        other = (f"; the calibration was fitted to another field (it left out {left}, not these)"
                 if spans and not check_spans_same(cal.disturbed, check.spans) else "")
        print(f"{gain}{spans}{other}")
    return {} if check.clean and not worse else {"tilt-compensated (true tilt), readings as they came": res_none}


def horizontal_field(rec: Recording, turns: Recording, cal: mag.Calibration) -> float:
    """F_h (uT): the simulation's ``F cos(dip)``, or measured on a real recording's turns (printed either way)."""
    if rec.simulated:
        F_h = BERLIN.total_uT * np.cos(np.radians(BERLIN.dip_deg))
        print(f"horizontal field F_h = {F_h:.1f} uT")
        return float(F_h)
    idx, _, m = evaluate.distinct_samples(turns)
    phi, theta = lessons.tilt_at(turns, idx)
    m_h = np.einsum("nij,nj->ni", Ry(theta) @ Rx(phi), cal.apply(m))
    F_h = float(np.median(np.hypot(m_h[:, 0], m_h[:, 1])))
    dip = float(np.degrees(np.median(np.arctan2(-m_h[:, 2], np.hypot(m_h[:, 0], m_h[:, 1])))))
    how = "the true tilt" if turns.ref_quat is not None else "the accelerometer's tilt"
    print(f"horizontal field F_h: not known for this recording; its turns' readings ({label(cal)}), turned level "
          f"with {how}, give F_h = {F_h:.1f} uT (median; dip {dip:.1f} deg)")
    return F_h


# --------------------------------------------------------------------------------------
# 06 Heading
# --------------------------------------------------------------------------------------
def _calibration(ask) -> mag.Calibration:
    _, _, m = _sweep(ask)
    return mag.calibrate_ellipsoid(m, check="off")


def _turns(ask) -> Recording:
    return _longest_referenced(ask.role("yaw_turns", reference=True), ask.notes)


def _by_tilt(res) -> dict[float, tuple[float, int]]:
    out = {}
    for c in (0.0, 15.0, 30.0):
        try:
            out.update(error_by_tilt(res, (c,)))
        except IMULabError:  # no samples at this tilt in this recording
            pass
    return out


def _q1_compensation(ask):
    cal = _calibration(ask)
    turns = _turns(ask)
    res_true = evaluate.recording_heading(turns, cal, tilt="true")
    res_none = evaluate.recording_heading(turns, cal, tilt="none")
    e_true, e_none = _deg(hd.rms(res_true["error"])), _deg(hd.rms(res_none["error"]))
    lines = [f"{len(res_true['t'])} magnetometer samples; RMS heading error, full calibration, true tilt: "
             f"{e_true:.2f} deg; not tilt-compensated: {e_none:.2f} deg"]
    values = {"n": len(res_true["t"]), "rms_true_deg": float(e_true), "rms_none_deg": float(e_none)}
    for label, res in (("true tilt", res_true), ("no tilt compensation", res_none)):
        parts = _by_tilt(res)
        if parts:
            lines.append(f"{label:21s}: " + ", ".join(f"at {c:.0f} deg tilt {_deg(e):5.2f} deg"
                                                     for c, (e, _) in parts.items()))
            key = "true" if label == "true tilt" else "none"
            values.update({f"rms_{key}_{c:g}_deg": float(_deg(e)) for c, (e, _) in parts.items()})
    return lines, values


def _q2_accelerometer_tilt(ask):
    cal = _calibration(ask)
    turns = _turns(ask)
    res_acc = evaluate.recording_heading(turns, cal, tilt="accelerometer")
    res_true = evaluate.recording_heading(turns, cal, tilt="true")
    idx, _, _ = evaluate.distinct_samples(turns)
    phi_a, theta_a = tilt_exact(turns.acc[idx])
    e_roll, e_pitch = (_deg(hd.rms(wrap_angle(a - b))) for a, b in ((phi_a, res_acc["phi"]),
                                                                     (theta_a, res_acc["theta"])))
    e_acc, e_true = hd.rms(res_acc["error"]), hd.rms(res_true["error"])
    added = float(np.sqrt(max(e_acc**2 - e_true**2, 0.0)))
    lines = [f"accelerometer tilt error: roll RMS {e_roll:.2f} deg, pitch RMS {e_pitch:.2f} deg",
             f"RMS heading error with the accelerometer's tilt: {_deg(e_acc):.2f} deg (true tilt: "
             f"{_deg(e_true):.2f} deg); added in quadrature: {_deg(added):.2f} deg"]
    return lines, {"tilt_rms_roll_deg": float(e_roll), "tilt_rms_pitch_deg": float(e_pitch),
                   "rms_acc_deg": float(_deg(e_acc)), "rms_true_deg": float(_deg(e_true)),
                   "added_deg": float(_deg(added))}


def _q3_calibrate_first(ask):
    h = _calibration(ask).h
    lines, values = [], {}
    for name, (p, t) in {"level": (0, 0), "roll 15 deg": (15, 0), "pitch 30 deg": (0, 30)}.items():
        h_h = Ry(np.radians(t)) @ Rx(np.radians(p)) @ h
        moved = float(np.hypot(*(h_h - h)[:2]))
        lines.append(f"{name:12s}: R_y R_x h = {_fmt3(h_h, '6.1f')} uT; horizontal part moved by {moved:4.1f} uT")
        values[f"moved_{name.split()[0]}_uT"] = moved
    lines.append("the hard iron turns with the sensor: an offset found on tilt-corrected readings holds at one "
                 "tilt only, so calibrate in the sensor frame first")
    return lines, values


QUESTIONS = (("Heading error with and without tilt compensation", _q1_compensation),
             ("Heading with the accelerometer's tilt", _q2_accelerometer_tilt),
             ("Why calibrate before tilt-correcting", _q3_calibrate_first))


def key(rec: Recording) -> dict[str, Answer]:
    """Lesson 06: heading error with and without tilt compensation, with the accelerometer's tilt, the offset's move."""
    return answer_key(rec, QUESTIONS)
