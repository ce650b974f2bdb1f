"""Sliders for the lessons (ipywidgets), kept apart from the numbers they show.

Each lesson keeps a pure compute function (checked once at its defaults) and a
draw function; :func:`explorer` ties the draw function to sliders. Redraws happen
when a slider is released (``continuous_update=False``), since a figure takes a
few tens of milliseconds to draw.
"""

from __future__ import annotations

import io

import ipywidgets as widgets
import matplotlib.pyplot as plt
from IPython.display import Image, display


def slider(value: float, lo: float, hi: float, step: float, description: str, unit: str = "") -> widgets.FloatSlider:
    """A float slider that updates on release, with its unit in the label."""
    label = f"{description} ({unit})" if unit else description
    return widgets.FloatSlider(
        value=value, min=lo, max=hi, step=step, description=label, continuous_update=False,
        style={"description_width": "initial"}, layout=widgets.Layout(width="420px"),
    )


def explorer(draw, **sliders) -> widgets.interactive:
    """An interactive figure: ``draw(**values)`` is called with the slider values.

    The figure ``draw`` returns is shown once per move as a PNG and closed, so
    figures do not pile up in memory. It is rendered once, at the figure's own
    size (the notebook's usual "tight" cropping renders every figure twice, which
    would make each move about a third slower).
    """

    def update(**values):
        fig = draw(**values)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=fig.dpi)
        plt.close(fig)
        display(Image(data=buf.getvalue(), format="png"))

    return widgets.interactive(update, **sliders)
