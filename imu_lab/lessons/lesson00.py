"""Lesson 00, start here: the frames picture and the tilt slider."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..conventions import G
from ..recordings.recording import Recording
from ..rotations import euler_to_matrix
from ..tilt import tilt_course, tilt_exact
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


QUESTIONS = (("What the recording holds", _q1_holds),
             ("The accelerometer at rest", _q2_accelerometer),
             ("The gyroscope at rest", _q3_gyroscope))


def key(rec: Recording) -> dict[str, Answer]:
    """Lesson 00: what the recording holds; what a still accelerometer and gyroscope read."""
    return answer_key(rec, QUESTIONS)
