"""Lesson 01, tilt from gravity: the course form's error map, the estimates against the truth, the exercise's
fresh readings; and notebook 01b, the lever arm of an accelerometer off the rotation centre."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..conventions import G, wrap_angle
from ..recordings.recording import Recording
from ..rotations import quat_conj, quat_rotate, quat_to_euler
from ..tilt import (
    angle_between,
    course_form_error,
    course_form_valid_up_to,
    gravity_in_body,
    remove_lever_arm,
    tilt_course,
    tilt_error,
    tilt_exact,
)
from .answers import Answer, _deg, _finite_ref, _fmt3, _rms, answer_key
from .figures import ESTIMATE_COLORS, Live, _steps, _title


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


def _course_form(acc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`imu_lab.tilt.tilt_course` on a recording's readings, where a reading with ``a_z`` exactly 0 (which
    ``tilt_course`` refuses) gets the formula's limit, pitch +/-90 deg, instead of stopping the lesson."""
    a = np.asarray(acc, float)
    if np.all(a[:, 2] != 0):
        return tilt_course(a)
    ax, ay, az = a.T
    with np.errstate(divide="ignore", invalid="ignore"):
        theta = np.arctan(-ax / az)
        phi = np.arctan(ay / (-ax * np.sin(theta) + az * np.cos(theta)))
    return np.nan_to_num(phi), np.nan_to_num(theta)


def _tilt_errors(r: Recording) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Errors (deg) of the course and the exact form against the reference, on rows that have one."""
    ok = _finite_ref(r)
    phi_ref, theta_ref, _ = quat_to_euler(r.ref_quat[ok])
    out = {}
    for name, f in (("course", _course_form), ("exact", tilt_exact)):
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
    course = gravity_in_body(*_course_form(r.acc[ok]))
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
# The lesson's cells: one call each
# --------------------------------------------------------------------------------------
def forms_at_other_attitudes() -> None:
    """Print the checks of sections 1 and 2: the reading does not depend on yaw; the course form is exact for the
    Rx Ry order; upside down, ``atan`` answers with a small angle."""
    phi, theta = np.radians(20), np.radians(10)
    for psi_deg in (0, 90, -45):
        a = gravity_in_body(phi, theta, np.radians(psi_deg))
        print(f"roll 20, pitch 10, yaw {psi_deg:3d} deg -> a_B = [{a[0]:.4f}, {a[1]:.4f}, {a[2]:.4f}] m/s^2")
    a = gravity_in_body(phi, theta, order="xy")
    print("roll 20, pitch 10 in the Rx Ry order: course form", np.round(_deg(tilt_course(a)), 3), "deg")
    a = gravity_in_body(np.radians(170), 0.0)
    print(f"roll 170, pitch 0 (upside down): course form roll {_deg(tilt_course(a)[0]):.1f} deg; "
          f"exact form roll {_deg(tilt_exact(a)[0]):.1f} deg")


def course_form_limits(limits=(5, 10, 20, 30)) -> dict:
    """Print the course form's worst error (deg) within +/-``lim`` of roll and pitch; where it passes 0.1 and 1 deg."""
    out = {}
    for lim in limits:
        g = np.radians(np.linspace(-lim, lim, 121))
        ep, et = course_form_error(*np.meshgrid(g, g))
        out[lim] = float(_deg(max(np.abs(ep).max(), np.abs(et).max())))
        print(f"within +/-{lim:2d} deg: worst course-form error {out[lim]:.2f} deg")
    lo, hi = (float(_deg(course_form_valid_up_to(np.radians(x)))) for x in (0.1, 1.0))
    print(f"error below 0.1 deg up to {lo:.1f} deg, below 1 deg up to {hi:.1f} deg")
    return out


def slider_answers() -> dict:
    """The computed answers to the slider questions of lesson 01 (for the instructor's cell and the key)."""
    out = {}
    d = tilt_demo_numbers(30.0, 0.0)
    out["q1_roll30_errors_deg"] = d
    print(f"1. pitch 0, roll 30: course form off by {d[0]:+.2f} / {d[1]:+.2f} deg (roll / pitch): along an axis "
          "the two rotation orders agree, so both estimates are exact")
    d = tilt_demo_numbers(30.0, 30.0)
    out["q2_30_30_errors_deg"] = d
    print(f"2. roll 30, pitch 30: course form off by {d[0]:+.2f} / {d[1]:+.2f} deg (roll / pitch); exact form 0")
    a = gravity_in_body(np.radians(120), 0.0)
    c = float(_deg(tilt_course(a)[0]))
    out["q3_roll120_course_deg"] = c
    print(f"3. roll 120: the course form says roll {c:+.1f} deg (atan cannot see a_z < 0: it answers the truth minus "
          "180 deg); the exact form says +120.0 deg")
    f = np.array([2.0, 0.0, G])
    pitch = float(_deg(tilt_exact(f)[1]))
    out["q4_pitch_deg"] = pitch
    print(f"4. level, accelerating north at 2 m/s^2: the exact form claims pitch {pitch:+.2f} deg = -atan(2/g), "
          f"nose up (negative pitch); the reading's length is {np.linalg.norm(f):.2f} m/s^2 instead of {G:.2f}")
    return out


def tilt_demo_numbers(phi_deg: float, theta_deg: float) -> tuple[float, float]:
    """Course-form error (deg, roll and pitch) for a body at rest at the given roll and pitch (Z-Y-X)."""
    ep, et = course_form_error(np.radians(phi_deg), np.radians(theta_deg))
    return float(_deg(ep)), float(_deg(et))


def show_tilt_errors(rec: Recording, part) -> None:
    """Print both forms' errors against the truth: at rest (offset, noise, averaging), in the tilts and while
    accelerating. The noise predicted from the readings needs no truth; the rest is skipped, with one sentence,
    on a recording without one."""
    rest = rec.segment(part.rest)
    sigma = rest.acc.std(axis=0)
    print("accelerometer noise at rest (std per sample, m/s^2):", np.round(sigma, 4))
    print(f"predicted noise of the roll estimate sigma_y/g = {_deg(sigma[1] / G):.2f} deg, "
          f"of the pitch estimate sigma_x/g = {_deg(sigma[0] / G):.2f} deg")
    if not part.compare("the tilt errors against the reference"):
        return
    for name, (e_phi, e_theta) in _tilt_errors(rest).items():
        print(f"rest, {name:6s}: roll error mean {e_phi.mean():+.2f} deg, std {e_phi.std():.2f} deg; "
              f"pitch error mean {e_theta.mean():+.2f} deg, std {e_theta.std():.2f} deg")
    ok = _finite_ref(rest)
    bias = (rest.acc[ok] - quat_rotate(quat_conj(rest.ref_quat[ok]), [0.0, 0.0, G])).mean(axis=0)
    print(f"predicted roll offset b_y/g = {_deg(bias[1] / G):+.2f} deg, "
          f"pitch offset -b_x/g = {_deg(-bias[0] / G):+.2f} deg")
    e_theta = _tilt_errors(rest)["exact"][1]
    n = int(round(rest.fs))  # samples in one second
    per_second = e_theta[: e_theta.size // n * n].reshape(-1, n).mean(axis=1)
    print(f"pitch error in 1 s averages ({n} samples): std {per_second.std():.3f} deg; single samples "
          f"{e_theta.std():.3f} deg, of which 1/sqrt({n}) would be {e_theta.std() / np.sqrt(n):.3f} deg")
    for seg in dict.fromkeys((part.tilts, part.accelerating)):
        r = rec.segment(seg)
        vertical = vertical_errors(r)
        for name, (e_phi, e_theta) in _tilt_errors(r).items():
            print(f"{seg:12s} {name:6s}: RMS error roll {_rms(e_phi):5.2f} deg, pitch {_rms(e_theta):5.2f} "
                  f"deg; worst {max(np.abs(e_phi).max(), np.abs(e_theta).max()):6.2f} deg (roll "
                  f"{np.abs(e_phi).max():.2f}, pitch {np.abs(e_theta).max():.2f}); vertical off by "
                  f"{_rms(vertical[name]):5.2f} deg RMS")
        say_gimbal_lock(r)


def plot_tilt_errors(rec: Recording, part):
    """The tilts and the accelerating segment, both forms against the truth (one figure); a skip sentence without it."""
    if not part.compare("the figure of the estimates against the reference"):
        return None
    spans = [rec.segments[s] for s in dict.fromkeys((part.tilts, part.accelerating))]
    seg = rec.between(min(a for a, _ in spans), max(b for _, b in spans))
    return tilt_vs_truth(seg, {"course": _course_form(seg.acc), "exact": tilt_exact(seg.acc)})


def fresh_readings(n: int = 8, rng=None, upside_down: bool = True) -> list[np.ndarray]:
    """``n`` accelerometer readings (m/s^2) at random attitudes, new on every call, for the exercise's self-check.

    Each is a resting reading at a random roll and pitch scaled to a random length between 0.3 g and 2 g
    (only the direction carries the tilt, so a formula that assumes ``|a| = g`` fails). With ``upside_down``
    half of them have ``|roll|`` between 100 and 175 deg (``a_z < 0``, where ``atan`` fails); otherwise every
    ``|roll|`` and ``|pitch|`` stays within 75 deg. Pitch stays within 80 deg (away from gimbal lock).
    ``rng``: a ``numpy.random.Generator`` for a repeatable draw (the default is unseeded).
    """
    rng = np.random.default_rng() if rng is None else rng
    k = np.arange(n)
    big = upside_down & (k % 2 == 1)
    roll = np.where(big, rng.uniform(100, 175, n), rng.uniform(5, 75, n)) * rng.choice([-1.0, 1.0], n)
    pitch = rng.uniform(5, 80 if upside_down else 75, n) * rng.choice([-1.0, 1.0], n)
    length = rng.uniform(0.3, 2.0, n)
    a = gravity_in_body(np.radians(roll), np.radians(pitch)) * length[:, None]
    return list(a)


# --------------------------------------------------------------------------------------
# 01b The lever arm
# --------------------------------------------------------------------------------------
#: the lever arm's direction in the body (unit vector): along body x, the sensor board's long side
LEVER_DIRECTION = np.array([1.0, 0.0, 0.0])
LEVER_WN = 80.0  # rad/s: the derivative filter of the fix (lesson 04's default)


def fresh_motions(n: int = 6, rng=None) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``n`` random ``(w, alpha, r)`` for 01b's exercise, new on every call: body rate (rad/s, up to 10 per axis),
    angular acceleration (rad/s^2, up to 50 per axis) and lever arm (m, up to 0.2 per axis), each (3,).
    ``rng``: a ``numpy.random.Generator`` for a repeatable draw (the default is unseeded)."""
    rng = np.random.default_rng() if rng is None else rng
    return [(rng.uniform(-10, 10, 3), rng.uniform(-50, 50, 3), rng.uniform(-0.2, 0.2, 3)) for _ in range(n)]


def worked_lever_arm(w, alpha, r):
    """01b's worked solution: the two terms with ``np.cross``."""
    return np.cross(alpha, r) + np.cross(w, np.cross(w, r))


def lever_rates(rec: Recording, verbose: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The body rate (rad/s) and its derivative (rad/s^2) the off-centre reading is made with: the truth if the
    recording has one (``extras["true_gyr"]``, differentiated by central differences), else the gyro itself."""
    w = rec.extras.get("true_gyr")
    if w is None:
        if verbose:
            print("No true body rate in this recording (no extras['true_gyr'], no reference attitude): the gyro's "
                  "own rate stands in for it, so the fix below is checked against the same gyro it uses.")
        w = rec.gyr
    w = np.nan_to_num(np.asarray(w, float))
    return w, np.gradient(w, rec.t, axis=0)


def lever_arm_study(rec: Recording, r_cm: float = 8.0, wn: float = LEVER_WN, rates=None) -> dict:
    """The numbers behind 01b: the lever-arm terms, the tilt error they add, and what is left after the fix."""
    w, alpha = lever_rates(rec, verbose=False) if rates is None else rates
    r = LEVER_DIRECTION * r_cm / 100.0
    tang = np.cross(alpha, r)
    cent = np.cross(w, np.cross(w, r))
    f_off = rec.acc + tang + cent
    fixed = remove_lever_arm(f_off, rec.gyr, rec.fs, r, wn)
    added = _deg(angle_between(f_off, rec.acc))
    left = _deg(angle_between(fixed, rec.acc))
    k = int(np.argmax(added))
    return {"r_cm": r_cm, "wn": wn, "t": rec.t, "added_deg": added, "left_deg": left, "t_peak": float(rec.t[k]),
            "peak_rate_dps": float(_deg(np.linalg.norm(w, axis=1).max())),
            "peak_alpha": float(np.linalg.norm(alpha, axis=1).max()),
            "peak_tangential": float(np.linalg.norm(tang, axis=1).max()),
            "peak_centripetal": float(np.linalg.norm(cent, axis=1).max()),
            "peak_added_deg": float(added.max()), "rms_added_deg": _rms(added),
            "peak_left_deg": float(left.max()), "rms_left_deg": _rms(left), "f_off": f_off, "fixed": fixed}


def show_lever_arm(rec: Recording, r_cm: float = 8.0, wn: float = LEVER_WN) -> dict:
    """Print 01b's numbers for an accelerometer ``r_cm`` cm off along body x; against the truth where there is one."""
    rates = lever_rates(rec)
    s = lever_arm_study(rec, r_cm, wn, rates)
    print(f"body rate up to {s['peak_rate_dps']:.0f} deg/s, angular acceleration up to {s['peak_alpha']:.1f} rad/s^2")
    print(f"at r = {r_cm:g} cm: tangential alpha x r up to {s['peak_tangential']:.3f} m/s^2, centripetal "
          f"w x (w x r) up to {s['peak_centripetal']:.3f} m/s^2")
    print(f"tilt error added (the off-centre reading's vertical against the centre one's): RMS "
          f"{s['rms_added_deg']:.2f} deg, worst {s['peak_added_deg']:.2f} deg (at t = {s['t_peak']:.1f} s)")
    print(f"after the fix (the gyro and its zero-phase filtered derivative, wn = {wn:g} rad/s): RMS "
          f"{s['rms_left_deg']:.2f} deg, worst {s['peak_left_deg']:.2f} deg")
    if rec.ref_quat is not None:
        ok = _finite_ref(rec)
        for label, f in (("centre", rec.acc), ("off-centre", s["f_off"]), ("off-centre, fixed", s["fixed"])):
            e = _deg(tilt_error(f[ok], rec.ref_quat[ok]))
            s[f"rms_truth_{label}"] = _rms(e)
            print(f"  against the true vertical, {label:17s}: RMS {_rms(e):.2f} deg")
    else:
        print("No ground truth in this recording (rec.ref_quat is None): the errors against the true vertical "
              "are skipped.")
    return s


def lever_arm_figure(rec: Recording, r_cm: float = 8.0, wn: float = LEVER_WN, rates=None) -> Live:
    """The tilt error the lever arm adds over time, and what the fix leaves, with an ``update`` for the sliders."""
    rates = lever_rates(rec, verbose=False) if rates is None else rates
    fig, ax = plt.subplots(figsize=(10, 3.4))
    added, = ax.plot(rec.t, np.zeros_like(rec.t), lw=0.8, color="C3", label="off-centre, as read")
    left, = ax.plot(rec.t, np.zeros_like(rec.t), lw=0.8, color="C0", label="off-centre, fixed")
    ax.set(xlabel="time (s)", ylabel="tilt error against\nthe centre (deg)")
    ax.legend(fontsize=8, loc="upper left")
    title = ax.set_title(" ", fontsize=9)

    def update(r_cm, wn):
        s = lever_arm_study(rec, r_cm, wn, rates)
        added.set_ydata(s["added_deg"])
        left.set_ydata(s["left_deg"])
        ax.set_ylim(0.0, _steps(max(s["peak_added_deg"], s["peak_left_deg"], 1e-3) * 1.05))
        title.set_text(f"{_title(rec)}; r = {r_cm:g} cm along body x, fix with wn = {wn:g} rad/s: worst "
                       f"{s['peak_added_deg']:.2f} deg as read, {s['peak_left_deg']:.2f} deg fixed")

    update(r_cm, wn)
    fig.tight_layout()
    return Live(fig, update, moving=(added, left, title))


def show_lever_arm_figure(rec: Recording, r_cm: float = 8.0, wn: float = LEVER_WN):
    """:func:`lever_arm_figure`'s figure at these values."""
    return lever_arm_figure(rec, r_cm, wn).fig


def lever_arm_explorer(rec: Recording):
    """Sliders for the lever arm's length and the fix's derivative filter."""
    from .widgets import explorer, slider

    rates = lever_rates(rec, verbose=False)
    return explorer(lambda r_cm, wn: lever_arm_figure(rec, r_cm, wn, rates),
                    r_cm=slider(8.0, 0.0, 20.0, 1.0, "|r|", "cm"),
                    wn=slider(LEVER_WN, 10.0, 300.0, 10.0, "wn of the fix", "rad/s"))


def lever_arm_answers(rec: Recording) -> dict:
    """The computed answers to 01b's questions (for the instructor's cell)."""
    rates = lever_rates(rec, verbose=False)
    s5, s10 = (lever_arm_study(rec, r, LEVER_WN, rates) for r in (5.0, 10.0))
    ratio = s10["peak_added_deg"] / max(s5["peak_added_deg"], 1e-12)
    print(f"1. r 5 -> 10 cm: worst tangential term {s5['peak_tangential']:.3f} -> {s10['peak_tangential']:.3f} "
          f"m/s^2, worst centripetal term {s5['peak_centripetal']:.3f} -> {s10['peak_centripetal']:.3f} m/s^2: both "
          f"are linear in r, so they double; the worst added tilt {s5['peak_added_deg']:.2f} -> "
          f"{s10['peak_added_deg']:.2f} deg, a ratio of {ratio:.2f} (it is 2 only while the added acceleration is "
          "small next to the reading itself)")
    terms = {"tangential": s10["peak_tangential"], "centripetal": s10["peak_centripetal"]}
    big, small = sorted(terms, key=terms.get, reverse=True)
    print(f"2. at 20 cm, as at 8 and 10 cm, the larger term here is the {big} one, {terms[big]:.3f} against "
          f"{terms[small]:.3f} m/s^2 at 10 cm: both are linear in r, so their ratio, {terms[big] / terms[small]:.2f}, "
          "is the same at every r; the motion decides: the tangential term grows with how fast the rate changes "
          "(alpha), the centripetal one with the rate squared")
    row = [(wn, lever_arm_study(rec, 10.0, wn, rates)["rms_left_deg"]) for wn in (20.0, LEVER_WN, 300.0)]
    best = min(row, key=lambda x: x[1])[0]
    print("3. what the fix leaves at r = 10 cm, RMS: " + ", ".join(f"wn {w:g} rad/s: {v:.3f} deg" for w, v in row)
          + f"; the least here at wn {best:g} rad/s (a low wn smooths alpha away; a high one lets the gyro's noise "
          "through its derivative)")
    return {"r5": s5, "r10": s10, "fix_rms": row}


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


def _said(fn, *args) -> tuple[list[str], dict]:
    """What ``fn(*args)`` prints, as lines, and what it returns."""
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        values = fn(*args)
    return buf.getvalue().strip().splitlines(), values


def _q5_slider(ask):
    return _said(slider_answers)


def worked_tilt_course(acc):
    """The exercise's worked solution for the course form, one reading (3,) -> (phi, theta) in rad."""
    a_x, a_y, a_z = acc
    theta = np.arctan(-a_x / a_z)
    phi = np.arctan(a_y / (-a_x * np.sin(theta) + a_z * np.cos(theta)))
    return phi, theta


def worked_tilt_exact(acc):
    """The exercise's worked solution for the exact form, one reading (3,) -> (phi, theta) in rad."""
    a_x, a_y, a_z = acc
    return np.arctan2(a_y, a_z), np.arctan2(-a_x, np.hypot(a_y, a_z))


def _q6_exercise(ask):
    lines = ["exact form: phi = np.arctan2(a_y, a_z) (in a_y / a_z = tan(phi) the factor g cos(theta) >= 0 cancels "
             "and keeps the signs, so atan2 finds the quadrant, upside down too); theta = np.arctan2(-a_x, "
             "np.hypot(a_y, a_z)) (the length of (a_y, a_z) is g cos(theta) >= 0); neither divides by g"]
    rng = np.random.default_rng(0)
    gap = max(float(np.max(np.abs(np.subtract(worked_tilt_exact(a), tilt_exact(a))))) for a in fresh_readings(50, rng))
    lines.append("the self-check compares it with imu_lab.tilt_exact on 8 fresh random readings (lengths 0.3 g to "
                 f"2 g, half of them upside down), to 1e-6 rad; these lines differ from the package by at most "
                 f"{gap:.0e} rad")
    return lines, {"solution_gap_rad": gap}


def _q7_lever_arm(ask):
    _needs_gyro(ask.rec)
    rec, _ = ask.chosen()
    lines, values = _said(lever_arm_answers, rec)
    if "true_gyr" not in rec.extras:
        ask.notes.append("no true body rate: the gyro's own rate stands in for it")
    return [f"(notebook 01b) {ln}" for ln in lines], {"r5_peak_added_deg": values["r5"]["peak_added_deg"],
                                                     "r10_peak_added_deg": values["r10"]["peak_added_deg"],
                                                     "fix_rms": values["fix_rms"]}


def _needs_gyro(rec: Recording) -> None:
    if rec.gyr is None:
        from .answers import _Missing

        raise _Missing("needs a gyroscope channel (gyr): record with the gyroscope on")


QUESTIONS = (("Roll and pitch at rest", _q1_at_rest),
             ("Noise and offset of the tilt estimate at rest", _q2_noise),
             ("The course form against the exact form in the tilts", _q3_two_forms),
             ("Tilt while the body accelerates", _q4_accelerating),
             ("The slider experiment (section 3)", _q5_slider),
             ("The exercise: the exact form", _q6_exercise),
             ("Going further (01b): the lever arm", _q7_lever_arm))


def key(rec: Recording) -> dict[str, Answer]:
    """Lesson 01: roll and pitch at rest, their noise and offset, the two forms in the tilts, acceleration, the
    slider's answers, the exercise, and notebook 01b's lever arm."""
    return answer_key(rec, QUESTIONS)
