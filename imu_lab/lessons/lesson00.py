"""Lesson 00, start here: the frames picture, the recording at rest, the tilt slider, the exercise's fresh inputs."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..conventions import G
from ..recordings.recording import Recording
from ..rotations import euler_to_matrix
from ..tilt import gravity_in_body, tilt_course, tilt_exact
from ..validate import IMULabError
from .answers import Answer, _deg, _fmt3, _Missing, _segments, answer_key
from .figures import ESTIMATE_COLORS, Live, _cube, draw_frame, move_arrow, move_frame


def axes_picture():
    """The course's frames: the world (north, west, up) and a tilted body frame."""
    fig = plt.figure(figsize=(9, 4.2))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    draw_frame(ax, np.eye(3), labels=("x north", "y west", "z up"))
    ax.quiver(0, 0, 0, 0, 0, -0.8, color="k", arrow_length_ratio=0.12)
    ax.text(0.05, 0.05, -0.9, "gravity g (pulls down)", color="k")
    _cube(ax)
    ax.set_title("world frame I (NWU)")
    ax = fig.add_subplot(1, 2, 2, projection="3d")
    draw_frame(ax, np.eye(3), labels=("", "", ""), alpha=0.25, style=":")
    R = euler_to_matrix(np.radians(25), np.radians(-20), np.radians(30))
    draw_frame(ax, R, labels=("x_B", "y_B", "z_B"))
    _cube(ax)
    ax.set_title("body frame B at roll 25, pitch -20, yaw 30 deg")
    fig.tight_layout()
    return fig


def tilt_demo(phi_deg: float, theta_deg: float, lin_acc_x: float = 0.0) -> dict:
    """The numbers behind the tilt slider: what the accelerometer reads and both estimates.

    A body at roll ``phi_deg`` and pitch ``theta_deg`` (yaw 0) accelerates along the
    world's x axis (north) by ``lin_acc_x`` m/s^2. Returns the reading (m/s^2) and
    the course and exact estimates (deg).
    """
    phi, theta = np.radians(phi_deg), np.radians(theta_deg)
    R = euler_to_matrix(phi, theta)
    acc = R.T @ (np.array([lin_acc_x, 0.0, 0.0]) + [0.0, 0.0, G])
    out = {"acc": acc, "exact": np.degrees(tilt_exact(acc))}
    try:
        out["course"] = np.degrees(tilt_course(acc))
    except ValueError:  # a_z exactly 0
        out["course"] = (np.nan, np.nan)
    return out


def show_tilt(phi_deg: float = 20.0, theta_deg: float = 15.0, lin_acc_x: float = 0.0):
    """Draw the tilted body, the accelerometer reading and both estimates."""
    return tilt_figure(phi_deg, theta_deg, lin_acc_x).fig


def _err(est, true):
    e = est - true
    return f"{0.0 if abs(e) < 0.005 else e:+.2f}"  # no "-0.00"


def _step_up(v: float, steps=(5, 10, 20, 30, 45, 60, 90, 135, 180, 200)) -> float:
    """The first of ``steps`` at or above ``v``: an axis limit that changes only now and then."""
    return next((s for s in steps if s >= v), steps[-1])


def tilt_figure(phi_deg: float = 20.0, theta_deg: float = 15.0, lin_acc_x: float = 0.0) -> Live:
    """:func:`show_tilt`'s figure, with an ``update(**values)`` for the sliders."""
    fig = plt.figure(figsize=(9.5, 4.2))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    draw_frame(ax, np.eye(3), labels=("N", "W", "up"), alpha=0.25, style=":")
    body = draw_frame(ax, np.eye(3), labels=("x_B", "y_B", "z_B"))
    body += [ax.quiver(0, 0, 0, 0, 0, 1, color="k", linewidth=2, arrow_length_ratio=0.1),
             ax.text(0, 0, 0, "a (reading)", color="k")]
    _cube(ax, 1.2)
    ax.set_title("body and accelerometer reading")
    ax2 = fig.add_subplot(1, 2, 2)
    x = np.arange(2)
    c = ESTIMATE_COLORS
    bars = [ax2.bar(x + dx, [0.0, 0.0], 0.25, label=label, color=c[k])
            for dx, label, k in ((-0.25, "true", "true"), (0.0, "course (atan)", "course"),
                                 (0.25, "exact (atan2)", "exact"))]
    ax2.set_xticks(x, ["roll phi", "pitch theta"])
    ax2.set_ylabel("angle (deg)")
    ax2.axhline(0, color="k", lw=0.5)
    ax2.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False)
    title = ax2.set_title(" ", fontsize=9)

    def update(phi_deg, theta_deg, lin_acc_x):
        d = tilt_demo(phi_deg, theta_deg, lin_acc_x)
        R = euler_to_matrix(np.radians(phi_deg), np.radians(theta_deg))
        move_frame(body, R)
        a_world = R @ d["acc"] / G
        move_arrow(body[6], (0, 0, 0), a_world, 0.1)
        body[7].set_position_3d(1.05 * a_world + [0.25, -0.25, 0.0])
        heights = ([phi_deg, theta_deg], d["course"], d["exact"])
        for bar, h in zip(bars, heights, strict=True):
            for rect, v in zip(bar.patches, h, strict=True):
                rect.set_height(v)
        v = np.concatenate([np.ravel(h) for h in heights])
        v = v[np.isfinite(v)]
        lo, hi = min(0.0, float(v.min())), max(0.0, float(v.max()))
        ax2.set_ylim(-_step_up(-1.05 * lo) if lo < 0 else 0.0, _step_up(1.05 * hi) if hi > 0 else 0.0)
        title.set_text(
            "a_B = [{:.2f}, {:.2f}, {:.2f}] m/s^2\n".format(*d["acc"])
            + f"errors (roll / pitch): course {_err(d['course'][0], phi_deg)} / {_err(d['course'][1], theta_deg)} "
            + f"deg, exact {_err(d['exact'][0], phi_deg)} / {_err(d['exact'][1], theta_deg)} deg"
        )

    update(phi_deg, theta_deg, lin_acc_x)
    fig.tight_layout()
    return Live(fig, update, moving=(*body, *(r for bar in bars for r in bar.patches), title))


def tilt_explorer():
    """Sliders for roll, pitch and a forward acceleration, drawing :func:`show_tilt`."""
    from .widgets import explorer, slider

    return explorer(
        tilt_figure,
        phi_deg=slider(20.0, -180.0, 180.0, 1.0, "roll phi", "deg"),
        theta_deg=slider(15.0, -90.0, 90.0, 1.0, "pitch theta", "deg"),
        lin_acc_x=slider(0.0, -5.0, 5.0, 0.25, "acceleration north", "m/s^2"),
    )


# --------------------------------------------------------------------------------------
# The lesson's cells: one call each
# --------------------------------------------------------------------------------------
def describe(rec: Recording) -> None:
    """Print where the recording comes from and its named segments (s)."""
    print(rec.provenance)
    for name, (t0, t1) in rec.segments.items():
        print(f"  {name:13s} {t0:6.1f} s to {t1:6.1f} s")


def plot_rest(rec: Recording, part):
    """The accelerometer and the gyroscope over the opening rest (the gyro panel is skipped, with a sentence,
    when the recording has no gyroscope)."""
    rest = rec.segment(part.rest)
    fig, axs = plt.subplots(1, 2, figsize=(10, 3), sharex=True)
    axs[0].plot(rest.t, rest.acc, lw=0.7)
    fig.suptitle(rest.label, fontsize=10)
    axs[0].set(title="accelerometer at rest", xlabel="time (s)", ylabel="m/s^2")
    axs[0].legend(["x", "y", "z"], fontsize=8)
    if has_gyro(rest, "the gyroscope panel"):
        axs[1].plot(rest.t, np.degrees(rest.gyr), lw=0.7)
        axs[1].set(title="gyroscope at rest", xlabel="time (s)", ylabel="deg/s")
        axs[1].legend(["x", "y", "z"], fontsize=8)
    fig.tight_layout()
    return fig


def show_refusal(n: int = 5) -> None:
    """Print what the package says to a recording whose accelerometer array is transposed, (3, N) for (N, 3)."""
    t = np.arange(n) / 100.0
    try:
        Recording(t=t, acc=np.zeros((3, n)), gyr=np.zeros((n, 3)), name="transposed")
    except IMULabError as err:
        print("refused:", err)


def slider_answers() -> dict:
    """The computed answers to lesson 00's slider questions (for the instructor's cell and the key)."""
    theta = float(np.degrees(np.arcsin(-0.5)))
    a = gravity_in_body(0.0, np.radians(theta))
    print(f"1. a_x = -g sin(theta) = +g/2 at pitch {theta:+.1f} deg (nose up): the reading is "
          f"[{a[0]:.3f}, {a[1]:.3f}, {a[2]:.3f}] m/s^2")
    b = gravity_in_body(np.radians(180.0), 0.0)
    exact, course = (float(np.degrees(f(b)[0])) for f in (tilt_exact, tilt_course))
    print(f"2. at roll 180 deg (upside down) a_z = {b[2]:+.3f} m/s^2: -g, what holds the sensor now pushes on its "
          f"top; the exact form gives roll {abs(exact):.1f} deg (+180 and -180 are the same), the course form "
          f"{round(course, 1) + 0.0:+.1f} deg")
    return {"pitch_for_half_g_deg": theta, "a_z_upside_down": float(b[2])}


def to_course_units(acc_g, gyr_dps):
    """The exercise's reference: an accelerometer in g and a gyro in deg/s -> (m/s^2, rad/s), same shapes."""
    return np.asarray(acc_g, float) * G, np.radians(np.asarray(gyr_dps, float))


def worked_to_course_units(acc_g, gyr_dps):
    """The exercise's worked solution, as the notebook shows it."""
    return acc_g * G, gyr_dps * np.pi / 180


def fresh_raw(n: int = 6, rng=None) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` raw readings for the exercise, new on every call: ``(acc_g, gyr_dps)``, each (3,).

    The accelerometer reading (in g) is a resting one at a random tilt, scaled by 0.5 to 2 (a moving
    body); the gyro reading (deg/s) is random within +/-250 deg/s on each axis, a common full scale.
    ``rng``: a ``numpy.random.Generator`` for a repeatable draw (the default is unseeded).
    """
    rng = np.random.default_rng() if rng is None else rng
    phi, theta = np.radians(rng.uniform(-180, 180, n)), np.radians(rng.uniform(-80, 80, n))
    acc = gravity_in_body(phi, theta, g=1.0) * rng.uniform(0.5, 2.0, n)[:, None]
    gyr = rng.uniform(-250, 250, (n, 3))
    return [(acc[k], gyr[k]) for k in range(n)]


# --------------------------------------------------------------------------------------
# A recording without a gyroscope
# --------------------------------------------------------------------------------------
#: how to record for the gyroscope lessons (02, 03, 04, 07)
GYRO_MOTION = ("in phyphox or Sensor Logger tick the gyroscope; hold the phone still for 10 s first, then turn it "
               "about each of its axes, and still again at the end")


def has_gyro(rec: Recording, what: str) -> bool:
    """True if ``rec`` has a gyroscope; otherwise print that ``what`` is skipped, and how to record one."""
    if rec.gyr is None:
        print(f"No gyroscope in this recording (rec.gyr is None): {what} skipped. Lessons 01, 05 and 06 need none; "
              f"lessons 02, 03, 04 and 07 do: record again with it ({GYRO_MOTION}).")
    return rec.gyr is not None


def _needs_gyro(rec: Recording) -> None:
    if rec.gyr is None:
        raise _Missing("needs a gyroscope channel (gyr): record with the gyroscope on")


# --------------------------------------------------------------------------------------
# 00 Start here
# --------------------------------------------------------------------------------------
def _q1_holds(ask):
    rec = ask.rec
    listed, segs = _segments(rec)
    lines = [f"{len(rec)} samples, {rec.duration:.1f} s at {rec.fs:.1f} Hz; "
             + (f"magnetometer at {rec.mag_rate:.1f} Hz" if rec.mag_rate else
                ("magnetometer on every row" if rec.mag is not None else "no magnetometer")),
             "simulated (the digital twin)" if rec.simulated else "real data",
             listed,
             "ground truth (ref_quat): " + ("yes" if rec.ref_quat is not None else "no")]
    return lines, {"n": len(rec), "duration_s": rec.duration, "fs_hz": rec.fs, "mag_rate_hz": rec.mag_rate,
                   "simulated": rec.simulated, "segments": segs}


def _q2_accelerometer(ask):
    rest = ask.segment("rest")
    a = rest.acc.mean(axis=0)
    up = int(np.argmax(np.abs(a)))
    lines = [f"mean reading over {rest.duration:.1f} s at rest: {_fmt3(a, '+.3f')} m/s^2, "
             f"|a| = {np.linalg.norm(a):.3f} m/s^2 (g = {G:.5f})",
             f"the up axis is {'+-'[int(a[up] < 0)]}{'xyz'[up]}: at rest the accelerometer reads the reaction to "
             "gravity, +g on the axis that points up"]
    return lines, {"acc_mean": a, "acc_norm": float(np.linalg.norm(a)), "up_axis": up}


def _q3_gyroscope(ask):
    _needs_gyro(ask.rec)
    w = _deg(ask.segment("rest").gyr.mean(axis=0))
    lines = [f"mean gyro reading at rest: {_fmt3(np.round(w, 3), '+.3f')} deg/s; the body is still, so this is "
             "the gyro's bias (lesson 02 removes it)"]
    return lines, {"gyr_mean_dps": w}


def _q4_slider(ask):
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        values = slider_answers()
    return buf.getvalue().strip().splitlines(), values


def _q5_exercise(ask):
    rng = np.random.default_rng(0)
    gap = max(float(np.max(np.abs(np.subtract(worked_to_course_units(*x), to_course_units(*x)))))
              for x in fresh_raw(50, rng))
    return (["acc_m_s2 = acc_g * imu_lab.G (g = 9.80665 m/s^2, not 9.81); gyr_rad_s = gyr_dps * np.pi / 180 "
             "(or np.radians)",
             f"the self-check runs it on 6 fresh random readings, to 1e-9; these lines differ by at most {gap:.0e}"],
            {"solution_gap": gap})


QUESTIONS = (("What the recording holds", _q1_holds),
             ("The accelerometer at rest", _q2_accelerometer),
             ("The gyroscope at rest", _q3_gyroscope),
             ("The slider questions", _q4_slider),
             ("The exercise: raw readings into the course's units", _q5_exercise))


def key(rec: Recording) -> dict[str, Answer]:
    """Lesson 00: what the recording holds; what a still accelerometer and gyroscope read; the slider; the exercise."""
    return answer_key(rec, QUESTIONS)
