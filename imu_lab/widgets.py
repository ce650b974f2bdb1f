"""Sliders for the lessons (ipywidgets), kept apart from the numbers they show.

Each lesson keeps a pure compute function (checked once at its defaults) and a
draw function; :func:`explorer` ties the draw function to sliders. Redraws happen
when a slider is released (``continuous_update=False``), since a figure takes a
few tens of milliseconds to draw.
"""

from __future__ import annotations

import ipywidgets as widgets
import matplotlib.pyplot as plt


def slider(value: float, lo: float, hi: float, step: float, description: str, unit: str = "") -> widgets.FloatSlider:
    """A float slider that updates on release, with its unit in the label."""
    label = f"{description} ({unit})" if unit else description
    return widgets.FloatSlider(
        value=value, min=lo, max=hi, step=step, description=label, continuous_update=False,
        style={"description_width": "initial"}, layout=widgets.Layout(width="420px"),
    )


def explorer(draw, **sliders) -> widgets.interactive:
    """An interactive figure: ``draw(**values)`` is called with the slider values.

    The figure ``draw`` returns is shown once per move (and closed, so figures do
    not pile up in memory).
    """

    def update(**values):
        fig = draw(**values)
        plt.show()
        plt.close(fig)

    return widgets.interactive(update, **sliders)
