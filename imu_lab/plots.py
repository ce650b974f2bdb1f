"""Figures for the lessons. Each returns the matplotlib Figure it drew.

Plotting lives here so that a notebook cell reads as a lesson; every function
takes plain numbers or a :class:`~imu_lab.recording.Recording` and draws into a
new figure (or the axes it is given).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .conventions import G
from .rotations import euler_to_matrix, quat_to_euler
from .tilt import course_form_error, tilt_course, tilt_exact

AXIS_COLORS = ("tab:red", "tab:green", "tab:blue")
#: One colour per estimate, the same in every figure.
ESTIMATE_COLORS = {"course": "tab:orange", "exact": "tab:blue", "true": "0.6"}


def _title(rec):
    return rec.label


def draw_frame(ax, R, origin=(0, 0, 0), length=1.0, labels=("x", "y", "z"), alpha=1.0, style="-"):
    """Draw the columns of R (a body frame's axes in world coordinates) as arrows."""
    o = np.asarray(origin, float)
    for k in range(3):
        v = R[:, k] * length
        ax.quiver(*o, *v, color=AXIS_COLORS[k], alpha=alpha, linestyle=style, arrow_length_ratio=0.12)
        ax.text(*(o + 1.1 * v), labels[k], color=AXIS_COLORS[k], alpha=alpha)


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


def _cube(ax, r=1.0):
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_zlim(-r, r)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_zticks([])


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
    d = tilt_demo(phi_deg, theta_deg, lin_acc_x)
    R = euler_to_matrix(np.radians(phi_deg), np.radians(theta_deg))
    fig = plt.figure(figsize=(9.5, 4.2))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    draw_frame(ax, np.eye(3), labels=("N", "W", "up"), alpha=0.25, style=":")
    draw_frame(ax, R, labels=("x_B", "y_B", "z_B"))
    a_world = R @ d["acc"] / G
    ax.quiver(0, 0, 0, *a_world, color="k", linewidth=2, arrow_length_ratio=0.1)
    ax.text(*(1.05 * a_world + [0.25, -0.25, 0.0]), "a (reading)", color="k")
    _cube(ax, 1.2)
    ax.set_title("body and accelerometer reading")
    ax2 = fig.add_subplot(1, 2, 2)
    names = ["roll phi", "pitch theta"]
    x = np.arange(2)
    c = ESTIMATE_COLORS
    ax2.bar(x - 0.25, [phi_deg, theta_deg], 0.25, label="true", color=c["true"])
    ax2.bar(x, d["course"], 0.25, label="course (atan)", color=c["course"])
    ax2.bar(x + 0.25, d["exact"], 0.25, label="exact (atan2)", color=c["exact"])
    ax2.set_xticks(x, names)
    ax2.set_ylabel("angle (deg)")
    ax2.axhline(0, color="k", lw=0.5)
    ax2.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False)

    def err(est, true):
        e = est - true
        return f"{0.0 if abs(e) < 0.005 else e:+.2f}"  # no "-0.00"

    ax2.set_title(
        "a_B = [{:.2f}, {:.2f}, {:.2f}] m/s^2\n".format(*d["acc"])
        + f"errors (roll / pitch): course {err(d['course'][0], phi_deg)} / {err(d['course'][1], theta_deg)} deg, "
        + f"exact {err(d['exact'][0], phi_deg)} / {err(d['exact'][1], theta_deg)} deg",
        fontsize=9,
    )
    fig.tight_layout()
    return fig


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


def tilt_explorer():
    """Sliders for roll, pitch and a forward acceleration, drawing :func:`show_tilt`."""
    from .widgets import explorer, slider

    return explorer(
        show_tilt,
        phi_deg=slider(20.0, -180.0, 180.0, 1.0, "roll phi", "deg"),
        theta_deg=slider(15.0, -90.0, 90.0, 1.0, "pitch theta", "deg"),
        lin_acc_x=slider(0.0, -5.0, 5.0, 0.25, "acceleration north", "m/s^2"),
    )
