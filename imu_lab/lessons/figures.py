"""Colours and figure helpers that the lessons share."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.figure import Figure

AXIS_COLORS = ("tab:red", "tab:green", "tab:blue")


#: One colour per estimate, the same in every figure.
ESTIMATE_COLORS = {"course": "tab:orange", "exact": "tab:blue", "true": "0.6"}


@dataclass
class Live:
    """A slider's figure, kept between moves.

    ``update(**values)`` moves the figure to new slider values (``set_data``, ``set_text``,
    limits); ``moving`` lists what it changes: artists, or whole axes (redrawn with their
    ticks). :func:`imu_lab.lessons.widgets.explorer` draws the rest once and, on a move,
    only ``moving`` over it, unless an axis' limits or ticks outside ``moving`` changed,
    or ``update`` returned True (it changed a still part, such as a legend's entries).
    """

    fig: Figure
    update: Callable[..., None]
    moving: Sequence[Artist] = ()


def _steps(v: float) -> float:
    """The first of 1, 2, 5, 10, 20, ... at or above ``v`` (> 0): an axis limit that changes only now and then."""
    k = 10.0 ** np.floor(np.log10(v))
    return float(next(m * k for m in (1, 2, 5, 10) if m * k >= v * (1 - 1e-12)))


def _title(rec):
    return rec.label


def draw_frame(ax, R, origin=(0, 0, 0), length=1.0, labels=("x", "y", "z"), alpha=1.0, style="-"):
    """Draw the columns of R (a body frame's axes in world coordinates) as arrows; return the artists."""
    o = np.asarray(origin, float)
    artists = []
    for k in range(3):
        v = R[:, k] * length
        artists.append(ax.quiver(*o, *v, color=AXIS_COLORS[k], alpha=alpha, linestyle=style, arrow_length_ratio=0.12))
        artists.append(ax.text(*(o + 1.1 * v), labels[k], color=AXIS_COLORS[k], alpha=alpha))
    return artists


def move_frame(artists, R, origin=(0, 0, 0), length=1.0, arrow_length_ratio=0.12):
    """Move the arrows and labels that :func:`draw_frame` returned to the columns of a new R."""
    o = np.asarray(origin, float)
    for k in range(3):
        v = R[:, k] * length
        move_arrow(artists[2 * k], o, v, arrow_length_ratio)
        artists[2 * k + 1].set_position_3d(o + 1.1 * v)


def move_arrow(quiver, origin, v, arrow_length_ratio: float) -> None:
    """Point a one-arrow 3D ``quiver`` from ``origin`` along ``v``, as ``ax.quiver`` draws it.

    The shaft, then two head strokes from the tip, turned +/-15 deg about a horizontal
    axis perpendicular to ``v``.
    """
    o, v = np.asarray(origin, float), np.asarray(v, float)
    tip, n = o + v, np.hypot(v[0], v[1])
    k = np.array([v[1] / n, -v[0] / n, 0.0]) if n else np.array([0.0, 1.0, 0.0])
    c, s = np.cos(np.radians(15)), np.sin(np.radians(15))
    heads = [v * c + sgn * s * np.cross(k, v) + k * (k @ v) * (1 - c) for sgn in (1, -1)]
    quiver.set_segments([[tip, o]] + [[tip, tip - arrow_length_ratio * h] for h in heads])


def _cube(ax, r=1.0):
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_zlim(-r, r)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_zticks([])
