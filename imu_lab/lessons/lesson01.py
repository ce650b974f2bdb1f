"""Lesson 01, tilt from gravity: the course form's error map and the estimates against the truth."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..conventions import G, wrap_angle
from ..recordings.recording import Recording
from ..rotations import quat_conj, quat_rotate, quat_to_euler
from ..tilt import course_form_error, tilt_course, tilt_exact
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
            axe.plot(t[sel], np.degrees(est[j][sel] - ref[sel]), lw=0.8, label=label, color=color)
        ax.set_ylabel(f"{name} (deg)")
        axe.set_ylabel("error (deg)")
        axe.set_xlabel("time (s)")
        axe.axhline(0, color="k", lw=0.5)
        ax.set_title(f"{name}: {_title(rec)}", fontsize=10)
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
        out[name] = (_deg(wrap_angle(phi - phi_ref)), _deg(theta - theta_ref))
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
    for name, (e_phi, e_theta) in _tilt_errors(ask.role("tilts", reference=True)).items():
        worst = max(np.abs(e_phi).max(), np.abs(e_theta).max())
        lines.append(f"{name:6s} form: RMS error roll {_rms(e_phi):5.2f} deg, pitch {_rms(e_theta):5.2f} deg; "
                     f"worst {worst:5.2f} deg")
        values.update({f"{name}_rms_roll_deg": _rms(e_phi), f"{name}_rms_pitch_deg": _rms(e_theta),
                       f"{name}_worst_deg": float(worst)})
    lines.append("the course form adds its rotation-order error where roll and pitch are both large; "
                 "the exact form stays at the rest segment's level (offset plus noise)")
    return lines, values


def _q4_accelerating(ask):
    moving = ask.role("accelerating", reference=True)
    e_phi, e_theta = _tilt_errors(moving)["exact"]
    worst = float(np.hypot(e_phi, e_theta).max())
    lines = [f"worst tilt error while accelerating (exact form): {worst:.1f} deg"]
    values = {"worst_tilt_error_deg": worst}
    if "lin_acc" in moving.extras:
        ask.standins("linear acceleration")
        lin = moving.extras["lin_acc"]
        peak = float(np.hypot(lin[:, 0], lin[:, 1]).max())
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
