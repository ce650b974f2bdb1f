"""Lesson 06, heading: the tilt-compensation slider, the error models, the heading on a recording."""

from __future__ import annotations

import numpy as np

from .. import evaluate
from .. import heading as hd
from .. import magnetometer as mag
from ..conventions import wrap_angle
from ..heading import _tilt_matrix, _turn, field_world, heading, heading_error, rms
from ..recordings.recording import Recording
from ..recordings.simulate import BERLIN, ICM20948
from ..rotations import Rx, Ry, euler_to_matrix, quat_to_euler
from ..tilt import tilt_exact
from ..validate import IMULabError, numbers, radians
from . import parts as lessons
from .answers import Answer, _deg, _fmt3, _longest_referenced, answer_key
from .figures import Live
from .lesson05 import _sweep, place_label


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
    ``axis``: tilt about "roll" or "pitch" (both give the same curves: rolling by phi while
    facing north turns the body about the north axis as pitching by -phi does while facing
    west, or by +phi while facing east; :func:`roll_is_pitch` computes it). Rolled by phi while facing north, the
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
    """How a cell names the calibration in use: "ellipsoid fit" for a fit, else its method."""
    return "ellipsoid fit" if cal.method == "ellipsoid fit" else f"no calibration, {cal.method[6:-1]}"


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
    elif e_cal >= e_none and check.spans:
        spans = ", ".join(f"{a:.1f}-{b:.1f} s" for a, b, _ in check.spans)
        print(f"the calibration gains nothing over the readings as they came here: both headings include the "
              f"disturbed spans ({spans}), where no heading from this magnetometer is to be trusted")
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
    lines = [f"{len(res_true['t'])} magnetometer samples; RMS heading error, ellipsoid fit, true tilt: "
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
    return _q2_lines(_turns(ask), _calibration(ask))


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


def _q3_sliders(ask):
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()):
        lines = slider_answers()
    r = roll_is_pitch()
    return lines, {"west_minus_deg": float(_deg(r["west_minus"])), "west_plus_deg": float(_deg(r["west_plus"]))}


#: The place the key takes for the lab when none is given: TU Berlin, where BROAD was recorded.
LAB = ("TU Berlin", 52.512, 13.327)


def _q4_declination(ask):
    import contextlib
    import io

    from ..earth_field import expected_field

    here = expected_field(LAB[1], LAB[2])
    cal = _calibration(ask)
    turns = _turns(ask)
    F, F_h, dip, how = _measured_field(turns, cal)
    res = evaluate.recording_heading_estimate(turns, cal)
    psi_m = hd.initial_heading(res["t"], res["psi"], 2.0)
    psi_t = float(wrap_angle(psi_m - np.radians(here.declination_deg)))
    with contextlib.redirect_stdout(io.StringIO()) as out:
        say_true_heading(psi_m, psi_t, here)
    lines = [f"at {LAB[0]}: {here}",
             f"the recording's turns ({how}): |m| = {F:.1f} uT, horizontal {F_h:.1f} uT, dip {_deg(dip):.1f} deg",
             *out.getvalue().splitlines(),
             "a compass (and this course's heading) is from magnetic north: the true heading adds the declination "
             "to the clockwise bearing, so it is subtracted from the course's yaw, which grows to the left"]
    return lines, {"declination_deg": here.declination_deg, "model_total_uT": here.total_uT,
                   "model_dip_deg": here.dip_deg, "total_uT": F, "dip_deg": float(_deg(dip)),
                   "psi_m_deg": float(_deg(psi_m)), "psi_true_deg": float(_deg(psi_t))}


QUESTIONS = (("Heading error with and without tilt compensation", _q1_compensation),
             ("Heading with the accelerometer's tilt", _q2_accelerometer_tilt),
             ("The tilt-compensation sliders", _q3_sliders),
             ("Magnetic declination and the field at the lab", _q4_declination))


def key(rec: Recording) -> dict[str, Answer]:
    """Lesson 06: heading error with and without tilt compensation, with the accelerometer's tilt, the offset's move."""
    return answer_key(rec, QUESTIONS)


# --------------------------------------------------------------------------------------
# The core lesson's cells: one call each, the printing and the skips in here
# --------------------------------------------------------------------------------------
def sign_and_quadrant(field=BERLIN, yaws_deg=(0, 90, -90, 180, 135, -45)) -> None:
    """A level body at known yaws in ``field``: its reading, and the heading read naively by ``atan2(m_y, m_x)`` and
    by the course notes' ``atan(m_y / m_x)`` (printed). Both are wrong in this convention, one in sign only, the other
    in sign and quadrant; the right reading is the exercise's, so it is not printed here."""
    m_world = field.world
    print(f"the simulator's field ({place_label(field)}): m_I = {_fmt3(m_world, '.2f')} uT "
          f"(F = {field.total_uT:g} uT, dip {field.dip_deg:g} deg)")
    for psi_deg in yaws_deg:
        m_b = euler_to_matrix(0.0, 0.0, np.radians(psi_deg)).T @ m_world
        naive = np.degrees(np.arctan2(m_b[1], m_b[0] + 0.0))
        course = (f"{np.degrees(np.arctan(m_b[1] / m_b[0])):6.1f} deg" if abs(m_b[0]) > 1e-9
                  else "undefined (m_x = 0: division by zero)")
        print(f"true yaw {psi_deg:5d} deg: m_B = {_fmt3(m_b + 0.0, '6.2f')} uT -> atan2(m_y, m_x) = "
              f"{naive + 0.0:7.1f} deg, atan(m_y / m_x) = {course}")


def tilt_cost(dip_deg: float = BERLIN.dip_deg, tilts_deg=(2, 5, 10, 15, 30)) -> None:
    """The worst and the RMS heading error over a full turn without tilt compensation, for each tilt (printed)."""
    tilts = np.radians(np.asarray(tilts_deg, float))
    names = " / ".join(f"{t:g}" for t in tilts_deg)
    for stat in ("max", "rms"):
        e = _deg(uncompensated_error_curve(tilts, np.radians(dip_deg), "pitch", stat=stat))
        print(f"dip {dip_deg:g} deg, no compensation, tilt {names} deg -> {stat} error over a turn "
              + " / ".join(f"{x:.1f}" for x in e) + " deg")


def roll_is_pitch(tilt_deg: float = 15.0, dip_deg: float = BERLIN.dip_deg) -> dict:
    """Rolling by phi facing north against pitching by -phi facing west and by +phi facing east.

    All three turn the body's axes about the north axis by the same angle, so the world sees the
    same tilt; the heading errors over a full turn are compared with the yaw moved by the 90 deg
    between the headings. Returns the largest differences (rad) of the error curves:
    ``west_minus`` (pitch -phi, yaw + 90 deg), ``west_plus`` (pitch +phi, yaw + 90 deg, the sign
    dropped) and ``east_plus`` (pitch +phi, yaw - 90 deg).
    """
    psi = np.radians(np.arange(-180.0, 180.0, 1.0))
    t, dip = np.radians(tilt_deg), np.radians(dip_deg)

    def err(phi, theta, yaw):
        return heading_error_model(phi, theta, yaw, dip)["uncompensated"]

    roll = err(t, 0.0, psi)
    return {name: float(np.max(np.abs(heading_error(err(0.0, th, psi + dy), roll))))
            for name, th, dy in (("west_minus", -t, np.pi / 2), ("west_plus", t, np.pi / 2),
                                 ("east_plus", t, -np.pi / 2))}


def slider_answers(dip_deg: float = BERLIN.dip_deg) -> list[str]:
    """The computed answers to the three slider questions (printed, and returned as lines for the key)."""
    lines = []
    for roll, pitch in ((15.0, 0.0), (0.0, 15.0)):
        w = uncompensated_error_where(roll, pitch, dip_deg)
        lines.append(f"(1) roll {roll:2.0f} deg, pitch {pitch:2.0f} deg, dip {dip_deg:g} deg: largest error "
                     f"{_deg(w['worst']):.1f} deg at yaw " + " and ".join(f"{x:.0f}" for x in _deg(w["psi_worst"]))
                     + " deg; zero at yaw " + " and ".join(f"{x:.0f}" for x in _deg(w["psi_zero"])) + " deg")
    r = roll_is_pitch(15.0, dip_deg)
    lines.append(f"(1) the pitch's curve is the roll's moved by 90 deg: rolling by +15 deg facing north is "
                 f"pitching by -15 deg facing west (the error curves differ by up to {_deg(r['west_minus']):.2f} deg) "
                 f"or by +15 deg facing east ({_deg(r['east_plus']):.2f} deg); pitching by +15 deg facing west "
                 f"differs by up to {_deg(r['west_plus']):.1f} deg")
    for dip in (0.0, 30.0, dip_deg, -dip_deg):
        d = tilt_compensation_demo(15.0, 0.0, dip, tilt_error_deg=1.0)
        lines.append(f"(2, 3) dip {dip:5.0f} deg, roll 15 deg: worst error without compensation "
                     f"{_deg(d['worst_uncompensated']):5.1f} deg; compensated with roll and pitch 1 deg off "
                     f"{_deg(d['worst_compensated']):.2f} deg (sqrt(2) tan|dip| = "
                     f"{np.sqrt(2) * np.tan(np.radians(abs(dip))):.2f})")
    psi = np.radians(np.arange(-180.0, 180.0, 1.0))
    e_n = heading_error_model(np.radians(15), 0.0, psi, np.radians(dip_deg))["uncompensated"]
    e_s = heading_error_model(np.radians(15), 0.0, psi, np.radians(-dip_deg))["uncompensated"]
    e_n_half = heading_error_model(np.radians(15), 0.0, psi + np.pi, np.radians(dip_deg))["uncompensated"]
    lines.append(f"(2) south of the equator the curve is the northern one moved by half a turn (they differ by up to "
                 f"{_deg(np.max(np.abs(heading_error(e_s, e_n_half)))):.2f} deg), not its sign flipped (up to "
                 f"{_deg(np.max(np.abs(heading_error(e_s, -e_n)))):.1f} deg)")
    lines.append("(3) a tilt error eps costs about eps tan(dip) of heading: nothing at the magnetic equator, "
                 "more the steeper the field")
    for line in lines:
        print(line)
    return lines


def calibration(rec: Recording, part) -> tuple[mag.Calibration, object]:
    """Lesson 05's calibration for the heading: the ellipsoid fit on the figure-8 sweep, or the readings as they came.

    Returns ``(cal, check)``, ``check`` lesson 05's :func:`~imu_lab.lessons.lesson05.check_sweep` of the
    sweep (it prints whether there is a sweep, and how good).
    """
    from .lesson05 import check_sweep

    sweep = rec.segment(part.sweep)
    _, t8, m8 = evaluate.distinct_samples(sweep)
    check = check_sweep(t8, m8, rec)
    cal = (mag.calibrate_ellipsoid(m8, field_uT=check.field_strength(rec, m8), t=t8, anchor=check.anchor)
           if check.sweep else check.as_they_came)
    return cal, check


def show_headings(rec: Recording, part, cal: mag.Calibration, check) -> dict:
    """The heading on the yaw turns, tilt-compensated and not, drawn against the truth where there is one.

    With a ground truth the roll and pitch are the true ones (only the magnetometer is tested);
    without one, the accelerometer's. ``check`` is :func:`calibration`'s; where the calibration does
    no better than the readings as they came, they are drawn too (printed). Returns the results
    by label, for :func:`heading_errors`.
    """
    turns = rec.segment(part.yaw_turns)
    if part.truth:
        results = {"tilt-compensated (true tilt)": evaluate.recording_heading(turns, cal, tilt="true"),
                   "not compensated": evaluate.recording_heading(turns, cal, tilt="none")}
        what = "yaw turns: level, at 15 deg roll, at 30 deg pitch" if part.scripted else part.yaw_turns
    else:
        results = {"tilt-compensated (accelerometer tilt)": evaluate.recording_heading_estimate(turns, cal),
                   "not compensated": evaluate.recording_heading_estimate(turns, cal, tilt="none")}
        what = f"{part.yaw_turns}: heading, no ground truth to compare with"
    results |= against_none(turns, cal, check)
    heading_plot(results, title=f"{what}; {rec.label}")
    return results


def heading_errors(rec: Recording, part, cal: mag.Calibration, results: dict) -> None:
    """The RMS heading errors of :func:`show_headings`' results, tilt-compensated and not (printed).

    By pose on the simulated session; beside them, on a simulated recording, the noise floor (the
    sensor's noise over the horizontal field) and the heading with the simulator's own calibration.
    Without a truth, a sentence saying so.
    """
    if not part.compare("the heading errors against the reference"):
        return
    res_true, res_none = results["tilt-compensated (true tilt)"], results["not compensated"]
    print(f"{len(res_true['t'])} magnetometer samples in the turns")
    print(f"RMS heading error, {label(cal)}, true tilt: {_deg(rms(res_true['error'])):.2f} deg")
    if part.scripted:
        for name, res in (("true tilt", res_true), ("no tilt compensation", res_none)):
            by = error_by_tilt(res)
            print(f"{name:21s}: RMS error level {_deg(by[0.0][0]):5.2f} deg, at 15 deg tilt "
                  f"{_deg(by[15.0][0]):5.2f} deg, at 30 deg tilt {_deg(by[30.0][0]):5.2f} deg")
    else:
        print(f"RMS heading error without tilt compensation: {_deg(rms(res_none['error'])):.2f} deg")
    if rec.simulated:
        F_h = BERLIN.total_uT * np.cos(np.radians(BERLIN.dip_deg))
        noise = ICM20948.mag.noise_std
        print(f"noise floor: sensor noise / F_h = {noise:.1f} / {F_h:.1f} uT = {_deg(noise / F_h):.2f} deg")
        from ..recordings.sensor_errors import polar_parts

        turns = rec.segment(part.yaw_turns)
        R, P = polar_parts(ICM20948.mag.D)
        r_deg = np.degrees(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))
        print(f"the simulator's soft iron D = R P: P symmetric, a stretch along three perpendicular axes; R a "
              f"rotation by {r_deg:.1f} deg")
        exact = mag.Calibration(h=ICM20948.mag.h, S=np.linalg.inv(ICM20948.mag.D), method="exact")
        no_r = mag.Calibration(h=ICM20948.mag.h, S=np.linalg.inv(P), method="without R")
        for name, c in (("the fitted calibration", cal), ("the simulator's exact calibration", exact),
                        ("the simulator's calibration without R", no_r)):
            e = evaluate.recording_heading(turns, c)["error"]
            print(f"true tilt, {name}: RMS heading error {_deg(rms(e)):.2f} deg, mean {_deg(np.mean(e)):+.2f} deg")
        print("an ellipsoid fit finds P but never R (|R P m| = |P m|, lesson 05): the rotation it leaves turns the "
              "calibrated field, a heading bias that only a reference direction reveals")


def show_accelerometer_tilt(rec: Recording, part, cal: mag.Calibration) -> None:
    """The heading with the accelerometer's tilt against the true tilt's (printed, or skipped without a truth).

    The tilt errors and the dip measured on the turns, not the law that turns them into a heading error: the
    student applies the law of the slider experiment (its question 3), which the answer key prints."""
    if not part.compare("the heading with the accelerometer's tilt"):
        return
    for line in _q2_lines(rec.segment(part.yaw_turns), cal, by_pose=part.scripted, law=False)[0]:
        print(line)


def _q2_lines(turns: Recording, cal: mag.Calibration, by_pose: bool = False, law: bool = True):
    res_acc = evaluate.recording_heading(turns, cal, tilt="accelerometer")
    res_true = evaluate.recording_heading(turns, cal, tilt="true")
    idx, _, _ = evaluate.distinct_samples(turns)
    phi_a, theta_a = tilt_exact(turns.acc[idx])
    e_roll, e_pitch = (_deg(hd.rms(wrap_angle(a - b))) for a, b in ((phi_a, res_acc["phi"]),
                                                                     (theta_a, res_acc["theta"])))
    e_acc, e_true = hd.rms(res_acc["error"]), hd.rms(res_true["error"])
    added = float(np.sqrt(max(e_acc**2 - e_true**2, 0.0)))  # 0 when the accelerometer does better
    b_acc, b_true = (_deg(np.mean(r["error"])) for r in (res_acc, res_true))
    if e_acc < e_true:
        why = (": its tilt error partly offsets the calibration's bias, the mean below"
               if abs(b_acc) < abs(b_true) else "")
        quad = f"0.00 deg (none, as the error is smaller with the accelerometer's tilt here{why})"
    else:
        quad = (f"{_deg(added):.2f} deg = sqrt({_deg(e_acc):.2f}^2 - {_deg(e_true):.2f}^2), the independent error "
                "that, combined with the true tilt's, makes the total")
    lines = [f"accelerometer tilt error: roll RMS {e_roll:.2f} deg, pitch RMS {e_pitch:.2f} deg",
             f"RMS heading error with the accelerometer's tilt: {_deg(e_acc):.2f} deg (true tilt: "
             f"{_deg(e_true):.2f} deg); added in quadrature: {quad}",
             f"mean heading error (its bias): {b_acc:+.2f} deg with the accelerometer's tilt, {b_true:+.2f} deg "
             "with the true tilt"]
    dip, eps = _dip_of(turns, cal), max(e_roll, e_pitch)
    if not law:
        lines.append(f"the dip measured on these turns: {_deg(dip):.1f} deg")
    elif eps <= 5.0:
        lines.append(f"for comparison, tan(dip) times the larger tilt error: the dip measured on these turns "
                     f"{_deg(dip):.1f} deg gives {np.tan(dip) * eps:.2f} deg")
    if eps > 5.0:
        lines.append(f"a tilt error of {eps:.0f} deg RMS is beyond the few degrees for which "
                     + ("the law of the slider experiment holds: it does not apply here" if not law else
                        "a tilt error eps costs about eps tan(dip) of heading: that law does not apply here"))
    if by_pose:
        by = _by_tilt(res_acc)
        lines.append("by pose: " + ", ".join(f"{c:.0f} deg tilt {_deg(e):.2f} deg" for c, (e, _) in by.items()))
    values = {"tilt_rms_roll_deg": float(e_roll), "tilt_rms_pitch_deg": float(e_pitch),
              "rms_acc_deg": float(_deg(e_acc)), "rms_true_deg": float(_deg(e_true)), "added_deg": float(_deg(added))}
    return lines, values


def _measured_field(turns: Recording, cal: mag.Calibration) -> tuple[float, float, float, str]:
    """|m| (uT), horizontal part (uT), dip (rad) of the calibrated turns turned level (medians); the tilt used."""
    idx, _, m = evaluate.distinct_samples(turns)
    if turns.ref_quat is not None:
        phi, theta, _ = quat_to_euler(turns.ref_quat[idx])
        how = "the true tilt"
    else:
        phi, theta = tilt_exact(turns.acc[idx])
        how = "the accelerometer's tilt"
    m_h = np.einsum("nij,nj->ni", Ry(theta) @ Rx(phi), cal.apply(m))
    horiz = np.hypot(m_h[:, 0], m_h[:, 1])
    return (float(np.median(np.linalg.norm(m_h, axis=1))), float(np.median(horiz)),
            float(np.median(np.arctan2(-m_h[:, 2], horiz))), how)


def _dip_of(turns: Recording, cal: mag.Calibration) -> float:
    return _measured_field(turns, cal)[2]


def field_at_the_lab(rec: Recording, part, cal: mag.Calibration, here) -> dict:
    """The World Magnetic Model's field at the lab (``here``, from :func:`imu_lab.earth_field.expected_field`)
    beside what the recording measures on its turns (printed): strength, horizontal part and dip.

    Says where the recording's field comes from: the simulator's own figures for a simulated one,
    the building's field for a real one (indoors, steel shifts it by microtesla and degrees).
    """
    F, F_h, dip, how = _measured_field(rec.segment(part.yaw_turns), cal)
    print(here)
    print(f"the recording's turns ({label(cal)}, turned level with {how}): |m| = {F:.1f} uT, horizontal "
          f"{F_h:.1f} uT, dip {_deg(dip):.1f} deg")
    print(f"recording minus model: |m| {F - here.total_uT:+.1f} uT, dip {_deg(dip) - here.dip_deg:+.1f} deg")
    if cal.disturbed:
        spans = ", ".join(f"{a:.1f}-{b:.1f} s" for a, b, _ in cal.disturbed)
        print(f"the turns include spans the calibration found disturbed ({spans}): there the sensor does not read "
              "the Earth's field alone, and the medians above include them")
    if rec.simulated:
        print(f"this recording is simulated: its field is the simulator's, F = {BERLIN.total_uT:g} uT and dip "
              f"{BERLIN.dip_deg:g} deg, fixed in the simulator ({place_label(BERLIN)}), not the "
              "model's at the place set above")
        if cal.field_uT is not None:
            print(f"and the calibration scales |m| to the F it was given, {cal.field_uT:g} uT, so |m| cannot "
                  "judge it here")
    elif rec.name.startswith("BROAD"):
        print("BROAD was recorded in a motion-capture lab in Berlin: indoors the field can differ from the "
              "model's by microtesla and degrees (steel in the building, the lab's equipment)")
    else:
        print("set the place above to where this recording was made: the model's field is that of the place set")
    if cal.field_uT is not None and not rec.simulated:
        print(f"(the calibration scales |m| to the radius of the sphere fitted to the sweep, {cal.field_uT:.1f} uT; "
              "set field_uT=here.total_uT in lesson 05's fit to scale it to the model instead)")
    return {"total_uT": F, "horizontal_uT": F_h, "dip_deg": float(_deg(dip))}


def start_heading(rec: Recording, part, cal: mag.Calibration, seconds: float = 2.0) -> float:
    """Yaw (rad, from magnetic north, positive to the left) at the start of the turns: the circular mean of the
    tilt-compensated heading over the first ``seconds`` (the accelerometer's tilt, as without a truth)."""
    turns = rec.segment(part.yaw_turns)
    res = evaluate.recording_heading_estimate(turns, cal)
    psi_0 = hd.initial_heading(res["t"], res["psi"], seconds)
    print(f"the compass's yaw over the first {seconds:g} s of the turns (accelerometer tilt, circular mean): "
          f"{_deg(psi_0):.1f} deg from magnetic north")
    if turns.ref_quat is not None:
        idx, _, _ = evaluate.distinct_samples(turns)
        sel = res["t"] <= res["t"][0] + seconds
        ref = hd.circular_mean(quat_to_euler(turns.ref_quat[idx])[2][sel], "psi_ref")
        print(f"the reference's yaw there (its north is magnetic north): {_deg(ref):.1f} deg; the two differ by "
              f"{_deg(hd.heading_error(psi_0, ref)):+.1f} deg")
    return psi_0


def say_true_heading(psi_m: float, psi_true: float, here) -> None:
    """The start's yaw from magnetic and from true north, and the same as compass bearings (clockwise, printed)."""
    from ..earth_field import true_heading

    bearing_m = -psi_m  # a compass reads clockwise from north, the course's yaw grows to the left
    bearing_t = float(true_heading(bearing_m, here.declination_deg))
    print(f"declination at the lab {here.declination_deg:+.1f} deg (magnetic north lies "
          f"{abs(here.declination_deg):.1f} deg {'east' if here.declination_deg >= 0 else 'west'} of true north)")
    D = here.declination_deg
    want = wrap_angle(psi_m - np.radians(D))
    same = abs(float(heading_error(psi_true, want))) < 1e-9
    print(f"yaw from true north: psi_true = {_deg(psi_true):.1f} deg (positive to the left; "
          + (f"psi_m - D = {_deg(psi_m):.1f} - ({D:+.1f}), wrapped)" if same else
             f"not psi_m - D, which is {_deg(want):.1f} deg)"))
    print(f"as compass bearings (clockwise): {_deg(wrap_angle(bearing_m)) % 360:.1f} deg magnetic + ({D:+.1f}) deg = "
          f"{_deg(bearing_t) % 360:.1f} deg true")


def true_north(rec: Recording, part, cal: mag.Calibration, latitude_deg: float, longitude_deg: float):
    """Section 5 in one call: the World Magnetic Model's field at the lab beside the recording's
    (:func:`field_at_the_lab`), the compass's yaw at the start of the turns (:func:`start_heading`) and
    the same yaw from true north, :func:`imu_lab.earth_field.true_yaw`, psi_m - D (:func:`say_true_heading`);
    all printed. Returns the model's field at the lab."""
    from ..earth_field import expected_field, true_yaw

    here = expected_field(latitude_deg, longitude_deg)
    field_at_the_lab(rec, part, cal, here)
    psi_m = start_heading(rec, part, cal)
    say_true_heading(psi_m, float(true_yaw(psi_m, here.declination_deg)), here)
    return here


def fresh_compass_tests(n: int = 8, rng=None) -> list[tuple[np.ndarray, float, float]]:
    """Fresh inputs for the compass exercise: ``n`` tuples ``(m_b, phi, theta)``, new at every call.

    Each is one calibrated reading (uT) of a field of random strength (25-65 uT) and dip (-80 to
    80 deg) by a body at a random heading in (-180, 180] deg with roll and pitch each within
    +/-45 deg (a total tilt up to 60 deg). One body faces within 2 deg of south, where a heading
    that is not wrapped to (-pi, pi] shows. ``rng``: a numpy Generator (unseeded by default).
    """
    rng = np.random.default_rng() if rng is None else rng
    out = []
    for k in range(int(n)):
        dip = np.radians(rng.uniform(-80.0, 80.0))
        F = rng.uniform(25.0, 65.0)
        psi = np.pi - np.radians(rng.uniform(0.0, 2.0)) * rng.choice((-1, 1)) if k == 0 else rng.uniform(-np.pi, np.pi)
        phi, theta = np.radians(rng.uniform(-45.0, 45.0, 2))
        m_b = euler_to_matrix(phi, theta, float(wrap_angle(psi))).T @ field_world(dip, F)
        out.append((m_b, float(phi), float(theta)))
    order = rng.permutation(len(out))
    return [out[i] for i in order]


# --------------------------------------------------------------------------------------
# 06b, going further
# --------------------------------------------------------------------------------------
def show_roll_is_pitch(tilt_deg: float = 15.0, dip_deg: float = BERLIN.dip_deg) -> dict:
    """Rolling facing north against pitching facing west or east: the body's z axis in the world, and the
    heading-error curves with the yaw moved by 90 deg (printed; :func:`roll_is_pitch`)."""
    t = np.radians(tilt_deg)
    cases = {f"roll {tilt_deg:+g} deg facing north": (t, 0.0, 0.0),
             f"pitch {-tilt_deg:+g} deg facing west": (0.0, -t, np.pi / 2),
             f"pitch {tilt_deg:+g} deg facing west": (0.0, t, np.pi / 2),
             f"pitch {tilt_deg:+g} deg facing east": (0.0, t, -np.pi / 2)}
    for name, (phi, theta, psi) in cases.items():
        z = euler_to_matrix(phi, theta, psi)[:, 2]
        print(f"{name:28s}: body z axis in the world (NWU) {_fmt3(z + 0.0, '6.3f')}")
    r = roll_is_pitch(tilt_deg, dip_deg)
    for key, name in (("west_minus", f"pitch {-tilt_deg:+g} deg facing west"),
                      ("east_plus", f"pitch {tilt_deg:+g} deg facing east"),
                      ("west_plus", f"pitch {tilt_deg:+g} deg facing west")):
        print(f"heading error without compensation, {name} against the roll's (yaw moved by 90 deg): "
              f"differs by up to {_deg(r[key]):.2f} deg")
    return r


def southern_curves(roll_deg: float = 15.0, dip_deg: float = BERLIN.dip_deg) -> None:
    """The heading error without compensation at dip -dip against the northern curve: worst errors by dip,
    and the southern curve against the northern one sign-flipped, moved by half a turn, mirrored (printed)."""
    for dip in (0.0, 30.0, dip_deg, -dip_deg):
        d = tilt_compensation_demo(roll_deg, 0.0, dip, tilt_error_deg=1.0)
        print(f"dip {dip:5.0f} deg, roll {roll_deg:g} deg: worst error uncompensated "
              f"{_deg(d['worst_uncompensated']):5.1f} deg; compensated with 1 deg tilt error "
              f"{_deg(d['worst_compensated']):.2f} deg")
    psi = np.radians(np.arange(-180.0, 180.0, 1.0))

    def e(psi, dip):
        return heading_error_model(np.radians(roll_deg), 0.0, psi, np.radians(dip))["uncompensated"]

    south = e(psi, -dip_deg)
    for what, other in (("-e_north(psi)", -e(psi, dip_deg)), ("e_north(psi + 180 deg)", e(psi + np.pi, dip_deg)),
                        ("-e_north(-psi)", -e(-psi, dip_deg))):
        print(f"roll {roll_deg:g} deg, dip {-dip_deg:g} deg: e_south(psi) differs from {what:22s} by up to "
              f"{_deg(np.max(np.abs(heading_error(south, other)))):4.1f} deg")


def judge_with_model(rec: Recording, part, here) -> None:
    """A calibration judged by the World Magnetic Model's field at the lab (``here``), printed.

    The ellipsoid fit scaled to the model's total field ``F`` makes ``|m|`` read F by construction; what
    the scale cannot force is the **dip**, the angle of the levelled field below the horizontal, nor the
    horizontal strength. Both are measured on the yaw turns, with the readings as they came and with
    the fit, beside the model's.
    """
    from .lesson05 import check_sweep

    _, t8, m8 = evaluate.distinct_samples(rec.segment(part.sweep))
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()):
        check = check_sweep(t8, m8, rec)
    turns = rec.segment(part.yaw_turns)
    print(f"the model: |B| = {here.total_uT:.1f} uT, horizontal {here.horizontal_uT:.1f} uT, dip "
          f"{here.dip_deg:.1f} deg")
    cals = {"readings as they came": check.as_they_came}
    if check.sweep:
        cals["ellipsoid fit scaled to the model's F"] = mag.calibrate_ellipsoid(m8, field_uT=here.total_uT, t=t8,
                                                                               anchor=check.anchor)
    for name, c in cals.items():
        F, F_h, dip, how = _measured_field(turns, c)
        print(f"{name:38s}: |m| {F:5.1f} uT, horizontal {F_h:5.1f} uT, dip {_deg(dip):5.1f} deg "
              f"(dip minus the model's {_deg(dip) - here.dip_deg:+.1f} deg; {how})")
    if not check.sweep:
        print("no calibration sweep in this recording: no fit to judge")
    if rec.simulated:
        print("simulated: the field is the simulator's, not the model's, so the differences above measure the two "
              "figures' difference as much as the calibration")
    elif not rec.name.startswith("BROAD"):
        print("the model's field is that of the place set above: set it to where this recording was made")


def fresh_heading_sets(n: int = 6, rng=None) -> list[np.ndarray]:
    """Fresh inputs for 06b's circular-mean exercise: ``n`` arrays of 5 to 40 headings (rad, wrapped to
    (-pi, pi]), each scattered by up to 20 deg RMS about a random direction; the first two about a direction
    within 5 deg of due south, where an arithmetic mean fails. ``rng``: a numpy Generator (unseeded by default)."""
    rng = np.random.default_rng() if rng is None else rng
    out = []
    for k in range(int(n)):
        centre = np.pi + np.radians(rng.uniform(-5.0, 5.0)) if k < 2 else rng.uniform(-np.pi, np.pi)
        spread = np.radians(rng.uniform(1.0, 20.0))
        out.append(wrap_angle(centre + rng.normal(0.0, spread, int(rng.integers(5, 41)))))
    return [out[i] for i in rng.permutation(len(out))]
