"""Lesson 01, tilt from gravity: the course form's error map and the estimates against the truth."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..conventions import G, wrap_angle
from ..recordings.recording import Recording
from ..rotations import quat_conj, quat_rotate, quat_to_euler
from ..tilt import course_form_error, gravity_in_body, tilt_course, tilt_error, tilt_exact
from .answers import Answer, _deg, _finite_ref, _fmt3, _rms, answer_key
from .figures import ESTIMATE_COLORS, _title


def course_error_map(limit_deg: float = 45.0, n: int = 181, levels=(0.1, 0.5, 1, 2, 5)):
    """Map of the course formulas' error (deg, worst of roll and pitch) over roll and pitch."""
    g = np.radians(np.linspace(-limit_deg, limit_deg, n))
    P, T = np.meshgrid(g, g)
    ep, et = course_form_error(P, T)
    worst = np.degrees(np.maximum(np.abs(ep), np.abs(et)))
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    pc = ax.pcolormesh(np.degrees(P), np.degrees(T), worst, shading="auto", cmap="viridis")
    cs = ax.contour(np.degrees(P), np.degrees(T), worst, levels=list(levels), colors="w", linewidths=0.8)
    ax.clabel(cs, fmt="%g deg", fontsize=8)
    ax.add_patch(plt.Rectangle((-10, -10), 20, 20, fill=False, ec="r", lw=1.5, ls="--"))
    ax.text(-9.5, 10.8, "+/-10 deg", color="r", fontsize=8)
    fig.colorbar(pc, ax=ax, label="course-form error (deg)")
    ax.set_xlabel("true roll phi (deg)")
    ax.set_ylabel("true pitch theta (deg)")
    ax.set_title("course formulas against the Z-Y-X truth")
    fig.tight_layout()
    return fig


def tilt_vs_truth(rec, estimates: dict, t0: float | None = None, t1: float | None = None):
    """Roll and pitch estimates (deg) against the recording's ground truth, with errors.

    ``estimates`` maps a label to ``(phi, theta)`` arrays in rad, one per sample of ``rec``.
    """
    if rec.ref_quat is None:
        raise ValueError(f"recording {rec.name!r} has no ground truth (ref_quat) to compare with")
    if not isinstance(estimates, dict):
        raise TypeError('estimates must be a dict such as {"exact": tilt_exact(rec.acc)}')
    for label, est in estimates.items():
        if len(est) != 2 or any(np.shape(e) != rec.t.shape for e in est):
            raise ValueError(f"estimate {label!r} must be (phi, theta), each with one value per sample ({len(rec)})")
    phi_ref, theta_ref, _ = quat_to_euler(rec.ref_quat)
    t = rec.t
    sel = np.ones_like(t, bool)
    if t0 is not None:
        sel &= t >= t0
    if t1 is not None:
        sel &= t <= t1
    fig, axs = plt.subplots(2, 2, figsize=(11, 5.5), sharex=True, height_ratios=(2, 1))
    for j, (name, ref) in enumerate((("roll phi", phi_ref), ("pitch theta", theta_ref))):
        ax, axe = axs[0, j], axs[1, j]
        ax.plot(t[sel], np.degrees(ref[sel]), "k", lw=1.5, label="ground truth")
        for label, est in estimates.items():
            color = ESTIMATE_COLORS.get(label)
            ax.plot(t[sel], np.degrees(est[j][sel]), lw=0.8, label=label, color=color)
            # wrapped to (-180, 180]: a roll of +179 against a true -179 is 2 deg off, not 358
            axe.plot(t[sel], np.degrees(wrap_angle(est[j][sel] - ref[sel])), lw=0.8, label=label, color=color)
        ax.set_ylabel(f"{name} (deg)")
        axe.set_ylabel("error (deg, wrapped)")
        axe.set_xlabel("time (s)")
        axe.axhline(0, color="k", lw=0.5)
        ax.set_title(name, fontsize=10)
    fig.suptitle(_title(rec), fontsize=10)  # once, above both panels: a long recording name would overlap twice
    axs[0, 0].legend(fontsize=8, loc="best")
    fig.tight_layout()
    return fig


def _tilt_errors(r: Recording) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Errors (deg) of the course and the exact form against the reference, on rows that have one."""
    ok = _finite_ref(r)
    phi_ref, theta_ref, _ = quat_to_euler(r.ref_quat[ok])
    out = {}
    for name, f in (("course", tilt_course), ("exact", tilt_exact)):
        phi, theta = f(r.acc[ok])
        out[name] = (_deg(wrap_angle(phi - phi_ref)), _deg(wrap_angle(theta - theta_ref)))
    return out


#: |pitch| (deg) beyond which roll is ill-defined enough for a note (gimbal lock at 90 deg)
NEAR_GIMBAL_LOCK_DEG = 80.0


def vertical_errors(r: Recording) -> dict[str, np.ndarray]:
    """Angle (deg, 0 to 180) between each form's vertical and the true one, on rows with a reference.

    The exact form's vertical is the reading's own direction; the course form's is the vertical its
    angles give in the Z-Y-X convention (``gravity_in_body``). See :func:`imu_lab.tilt.tilt_error`.
    """
    ok = _finite_ref(r)
    course = gravity_in_body(*tilt_course(r.acc[ok]))
    return {"course": _deg(tilt_error(course, r.ref_quat[ok])), "exact": _deg(tilt_error(r.acc[ok], r.ref_quat[ok]))}


def say_gimbal_lock(r: Recording) -> None:
    """Print a note when the reference's pitch comes near +/-90 deg in ``r``, where roll errors mean little.

    Prints nothing when it stays within :data:`NEAR_GIMBAL_LOCK_DEG` (the simulated session does).
    """
    if r.ref_quat is None:
        return
    theta = _deg(quat_to_euler(r.ref_quat[_finite_ref(r)])[1])
    near = np.abs(theta) > NEAR_GIMBAL_LOCK_DEG
    if near.any():
        print(f"  the true pitch comes within {90 - NEAR_GIMBAL_LOCK_DEG:g} deg of +/-90 deg in "
              f"{100 * near.mean():.1f} % "
              f"of the samples (up to {np.abs(theta).max():.1f} deg), where roll is ill-defined (gimbal lock): a small "
              "tilt error there can read as a roll error of up to 180 deg; the angle between the verticals does not "
              "suffer from it")


def tilt_and_acceleration(seg: Recording) -> dict | None:
    """Print the exact form's tilt error in ``seg`` against what its linear acceleration predicts.

    The tilt error is the angle between the accelerometer's vertical and the true one
    (:func:`imu_lab.tilt.tilt_error`), at most 180 deg. With the true linear acceleration ``a`` (world
    frame, ``extras["lin_acc"]``), the reading points along ``a + g`` instead of ``g``: the course's
    ``atan(a_h / g)`` for the peak horizontal part, and, sample by sample with the vertical part too,
    the angle between ``a + g`` and ``g``. Without a reference it prints that it skips; without a linear
    acceleration (no reference position in the file) it prints the observed error and says what the
    prediction needs. Returns the numbers (deg, m/s^2), or None when skipped.
    """
    if seg.ref_quat is None:
        print("No ground truth in this recording (rec.ref_quat is None): the tilt error against the linear "
              "acceleration skipped.")
        return None
    ok = _finite_ref(seg)
    err = _deg(tilt_error(seg.acc[ok], seg.ref_quat[ok]))
    out = {"rms_deg": _rms(err), "worst_deg": float(err.max())}
    lin = seg.extras.get("lin_acc")
    if lin is None:
        print(f"tilt error (exact form, angle between the accelerometer's vertical and the true one): RMS "
              f"{out['rms_deg']:.1f} deg, worst {out['worst_deg']:.1f} deg")
        print("No linear acceleration in this recording (no extras['lin_acc'], and no reference position ref_pos to "
              "derive it from): the prediction atan(a/g) is left out. A recording with motion-capture positions, such "
              "as a BROAD trial, has it.")
        return out
    lin = np.asarray(lin, float)[ok]
    have = np.all(np.isfinite(lin), axis=1)
    lin, err_l, t = lin[have], err[have], seg.t[ok][have]
    horiz = np.hypot(lin[:, 0], lin[:, 1])
    f = lin + [0.0, 0.0, G]
    pred = _deg(np.arctan2(np.hypot(f[:, 0], f[:, 1]), f[:, 2]))
    peak = float(horiz.max())
    out.update(peak_horizontal_acc=peak, predicted_deg=float(_deg(np.arctan(peak / G))), predicted_rms_deg=_rms(pred),
               median_gap_deg=float(np.median(np.abs(err_l - pred))))
    print(f"peak horizontal acceleration {peak:.2f} m/s^2 -> predicted tilt error atan(a/g) = "
          f"{out['predicted_deg']:.1f} deg; observed worst {out['worst_deg']:.1f} deg (the angle between the "
          "accelerometer's vertical and the true one)")
    print(f"sample by sample, with the vertical part too (the angle between a + g and g): predicted RMS "
          f"{out['predicted_rms_deg']:.1f} deg, observed RMS {_rms(err_l):.1f} deg; half the samples agree to within "
          f"{out['median_gap_deg']:.1f} deg")
    k = int(np.argmax(err_l - pred))
    if err_l[k] - pred[k] > 10.0:
        out["worst_gap_deg"] = float(err_l[k] - pred[k])
        print(f"the largest excess, at t = {t[k]:.2f} s, is {err_l[k]:.1f} deg observed against {pred[k]:.1f} deg "
              "predicted: there the accelerometer reads an acceleration that the reference position (smoothed over "
              "0.2 s) does not show, such as a tap, a knock or a sharp jerk, or, in a fast rotation, the centripetal "
              "acceleration of a sensor that sits off the markers' centre")
    return out


# --------------------------------------------------------------------------------------
# 01 Tilt from gravity
# --------------------------------------------------------------------------------------
def _q1_at_rest(ask):
    rest = ask.role("rest")
    phi, theta = _deg(tilt_exact(rest.acc.mean(axis=0)))
    lines = [f"from the mean reading over {rest.duration:.1f} s at rest (exact form): roll {phi:+.2f} deg, "
             f"pitch {theta:+.2f} deg"]
    values = {"roll_deg": float(phi), "pitch_deg": float(theta)}
    if rest.ref_quat is not None:
        e_phi, e_theta = _tilt_errors(rest)["exact"]
        lines.append(f"against the reference: roll error mean {e_phi.mean():+.2f} deg, std {e_phi.std():.2f} deg; "
                     f"pitch error mean {e_theta.mean():+.2f} deg, std {e_theta.std():.2f} deg")
        values.update(roll_err_mean_deg=float(e_phi.mean()), roll_err_std_deg=float(e_phi.std()),
                      pitch_err_mean_deg=float(e_theta.mean()), pitch_err_std_deg=float(e_theta.std()))
    else:
        ask.notes.append("no reference: the errors against the truth are left out")
    return lines, values


def _q2_noise(ask):
    rest = ask.role("rest")
    sigma = rest.acc.std(axis=0)
    phi, theta = tilt_exact(rest.acc)
    pred_roll, pred_pitch = _deg(sigma[1] / G), _deg(sigma[0] / G)
    lines = [f"accelerometer noise at rest (std per sample): {_fmt3(np.round(sigma, 4), '.4f')} m/s^2",
             f"predicted noise of one sample's roll sigma_y/g = {pred_roll:.2f} deg, pitch sigma_x/g = "
             f"{pred_pitch:.2f} deg; observed std of the estimates: roll {_deg(np.std(phi)):.2f} deg, "
             f"pitch {_deg(np.std(theta)):.2f} deg",
             "averaging n samples divides the noise by sqrt(n); it does not touch the offset (bias)"]
    values = {"acc_std": sigma, "pred_roll_noise_deg": float(pred_roll), "pred_pitch_noise_deg": float(pred_pitch),
              "roll_noise_deg": float(_deg(np.std(phi))), "pitch_noise_deg": float(_deg(np.std(theta)))}
    if rest.ref_quat is not None:
        ok = _finite_ref(rest)
        expected = quat_rotate(quat_conj(rest.ref_quat[ok]), [0.0, 0.0, G])  # what the true attitude predicts
        bias = (rest.acc[ok] - expected).mean(axis=0)
        lines.append(f"offset from the accelerometer's bias: roll b_y/g = {_deg(bias[1] / G):+.2f} deg, "
                     f"pitch -b_x/g = {_deg(-bias[0] / G):+.2f} deg")
        values.update(roll_offset_deg=float(_deg(bias[1] / G)), pitch_offset_deg=float(_deg(-bias[0] / G)))
    return lines, values


def _q3_two_forms(ask):
    lines, values = [], {}
    tilts = ask.role("tilts", reference=True)
    vertical = vertical_errors(tilts)
    for name, (e_phi, e_theta) in _tilt_errors(tilts).items():
        worst = max(np.abs(e_phi).max(), np.abs(e_theta).max())
        e_up = vertical[name]
        lines.append(f"{name:6s} form: RMS error roll {_rms(e_phi):5.2f} deg, pitch {_rms(e_theta):5.2f} deg; "
                     f"worst {worst:5.2f} deg (roll {np.abs(e_phi).max():.2f}, pitch {np.abs(e_theta).max():.2f}); "
                     f"vertical off by {_rms(e_up):5.2f} deg RMS, {e_up.max():5.2f} deg at worst")
        values.update({f"{name}_rms_roll_deg": _rms(e_phi), f"{name}_rms_pitch_deg": _rms(e_theta),
                       f"{name}_worst_deg": float(worst), f"{name}_rms_vertical_deg": _rms(e_up),
                       f"{name}_worst_vertical_deg": float(e_up.max())})
    lines.append("the course form adds its rotation-order error where roll and pitch are both large; "
                 "the exact form stays at the rest segment's level (offset plus noise)")
    return lines, values


def _q4_accelerating(ask):
    moving = ask.role("accelerating", reference=True)
    worst = float(vertical_errors(moving)["exact"].max())  # the angle between the verticals: at most 180 deg
    lines = [f"worst tilt error while accelerating (exact form, angle between the accelerometer's vertical and the "
             f"true one): {worst:.1f} deg"]
    values = {"worst_tilt_error_deg": worst}
    if "lin_acc" in moving.extras:
        ask.standins("linear acceleration")
        lin = moving.extras["lin_acc"]
        peak = float(np.nanmax(np.hypot(lin[:, 0], lin[:, 1])))
        pred = float(_deg(np.arctan(peak / G)))
        lines.append(f"peak horizontal acceleration {peak:.2f} m/s^2 -> predicted atan(a/g) = {pred:.1f} deg")
        values.update(peak_horizontal_acc=peak, predicted_deg=pred)
    else:
        ask.notes.append("no true linear acceleration (extras['lin_acc']) in this recording: only the observed error")
    lines.append("the accelerometer reads any linear acceleration as tilt: gravity's direction is trustworthy "
                 "only on average, when the body does not accelerate")
    return lines, values


QUESTIONS = (("Roll and pitch at rest", _q1_at_rest),
             ("Noise and offset of the tilt estimate at rest", _q2_noise),
             ("The course form against the exact form in the tilts", _q3_two_forms),
             ("Tilt while the body accelerates", _q4_accelerating))


def key(rec: Recording) -> dict[str, Answer]:
    """Lesson 01: roll and pitch at rest, their noise and offset, the two forms in the tilts, acceleration."""
    return answer_key(rec, QUESTIONS)
