"""Sliders for the lessons (ipywidgets), kept apart from the numbers they show.

Each lesson keeps a pure compute function (checked once at its defaults) and a
figure function. :func:`explorer` ties the figure to sliders. A lesson's figure
function returns a :class:`~imu_lab.lessons.figures.Live`: the figure is built
once, and a move only calls its ``update`` and redraws what moved over a kept
picture of the rest (matplotlib's "blitting"). Building and drawing a whole
figure takes 40 to 100 ms; moving a few lines, 5 to 20 ms. Redraws happen when
a slider is released (``continuous_update=False``).
"""

from __future__ import annotations

import struct
import zlib

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Image, display
from matplotlib.backends.backend_agg import FigureCanvasAgg

from .figures import Live


def slider(value: float, lo: float, hi: float, step: float, description: str, unit: str = "") -> widgets.FloatSlider:
    """A float slider that updates on release, with its unit in the label."""
    label = f"{description} ({unit})" if unit else description
    return widgets.FloatSlider(
        value=value, min=lo, max=hi, step=step, description=label, continuous_update=False,
        style={"description_width": "initial"}, layout=widgets.Layout(width="420px"),
    )


def explorer(draw, **sliders) -> widgets.interactive:
    """An interactive figure: ``draw(**values)`` is called with the slider values.

    If ``draw`` returns a :class:`Live`, it is called once, and each move calls the
    Live's ``update(**values)`` on the same figure (kept as ``.live`` on the widget);
    only its moving artists are redrawn. If it returns a plain Figure, each move draws a
    new one (and closes it, so figures do not pile up). Either way the figure is shown
    as a PNG at its own size, without the notebook's "tight" cropping (which renders
    every figure twice).
    """
    state = {}

    def update(**values):
        if "live" not in state:
            out = draw(**values)
            if not isinstance(out, Live):  # a plain figure: drawn anew on every move
                display(Image(data=figure_png(out), format="png"))
                plt.close(out)
                return
            plt.close(out.fig)  # kept by this widget, not by pyplot: the notebook does not show it again
            state.update(live=out, painter=Painter(out), values=values)
        elif values != state["values"]:
            if state["live"].update(**values):  # True: a still part changed (a legend's entries)
                state["painter"].layout = None
            state["values"] = values
        display(Image(data=state["painter"].png(), format="png"))

    box = widgets.interactive(update, **sliders)  # calls update once, with the sliders' first values
    # the kept figure and its painter (None for a plain figure, or if the first draw failed)
    box.live, box.painter = state.get("live"), state.get("painter")
    return box


class Painter:
    """Draws a :class:`Live` figure: the still parts once, as a kept background, and the moving ones per move.

    The background is drawn again when the limits or ticks of an axes that is not in
    ``moving`` change (an update that rescales an axis), or the figure's size does.
    Moving artists are drawn over the background in the order of their zorder.
    """

    def __init__(self, live: Live):
        self.live, self.canvas = live, FigureCanvasAgg(live.fig)
        self.moving = sorted(live.moving, key=lambda a: a.get_zorder())
        for a in self.moving:
            a.set_animated(True)  # left out of canvas.draw(); still drawn by savefig (show_* figures have none)
        self.layout, self.background, self.full_draws = None, None, 0

    def _layout(self):
        fig = self.live.fig
        moving = set(map(id, self.moving))
        return (tuple(fig.get_size_inches()), fig.dpi) + tuple(
            (tuple(ax.viewLim.bounds), tuple(ax.get_xticks()), tuple(ax.get_yticks()))
            for ax in fig.axes if id(ax) not in moving
        )

    def draw(self) -> np.ndarray:
        """Draw the figure; return its pixels (RGBA, height x width x 4)."""
        layout = self._layout()
        if layout != self.layout:
            self.canvas.draw()  # everything but the moving artists
            self.background = self.canvas.copy_from_bbox(self.live.fig.bbox)
            self.layout = layout
            self.full_draws += 1
        else:
            self.canvas.restore_region(self.background)
        for a in self.moving:
            if hasattr(a, "do_3d_projection"):  # a 3D artist: its axes projects it only in its own draw
                a.do_3d_projection()
            self.live.fig.draw_artist(a)
        return np.asarray(self.canvas.buffer_rgba())

    def png(self) -> bytes:
        return _png(self.draw())


def figure_png(fig) -> bytes:
    """A figure as PNG bytes, at its own size and dpi."""
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return _png(np.asarray(canvas.buffer_rgba()))


def _png(rgba: np.ndarray) -> bytes:
    """RGBA pixels as an RGB PNG: rows unfiltered, deflated at level 1.

    Twice as fast as Pillow's encoder (which tries a filter on every row) and about as
    small for a figure's flat colours.
    """
    h, w = rgba.shape[:2]
    rows = np.zeros((h, 1 + 3 * w), np.uint8)  # each row: filter type 0, then R G B ...
    rows[:, 1:] = rgba[:, :, :3].reshape(h, -1)

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))

    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)  # 8 bits per channel, RGB
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows.tobytes(), 1))
            + chunk(b"IEND", b""))
