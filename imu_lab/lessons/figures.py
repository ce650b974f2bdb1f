"""Colours and figure helpers that the lessons share."""

from __future__ import annotations

import numpy as np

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


def _cube(ax, r=1.0):
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_zlim(-r, r)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_zticks([])
