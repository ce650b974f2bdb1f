"""Every lesson's sliders: a move updates the kept figure (the same Figure, its artists' data changed)
instead of building a new one, the picture drawn over the kept background is the figure's own, and
the kept figure after a move holds what the lesson's ``show_*`` function draws at those values."""

import contextlib
import io

import matplotlib

matplotlib.use("agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from PIL import Image

from imu_lab import lessons
from imu_lab.lessons import lesson00, lesson01, lesson02, lesson03, lesson04, lesson05, lesson06, lesson07, lesson08
from imu_lab.lessons.widgets import _png, figure_png


@pytest.fixture(scope="module")
def course(rec):
    return lessons.choose(rec, verbose=False)


def _cases(course):
    """(lesson, explorer factory, show function taking the slider values)."""
    rec, part = course
    lab, yaw = lessons.bias_lab(rec, part)
    d3 = lesson03.prepare(rec, motion=part.sweep, rest=part.rest, axis=0)
    d4 = lesson03.prepare(rec, motion=part.sweep, rest=part.rest, axis=1, window_s=3.0)
    d7 = lesson07.prepare(rec, part.groups)
    return {
        "00": (lesson00.tilt_explorer, lesson00.show_tilt),
        "01b": (lambda: lesson01.lever_arm_explorer(rec), lambda **v: lesson01.show_lever_arm_figure(rec, **v)),
        "02 drift": (lesson02.drift_explorer, lesson02.show_drift),
        "02 bias": (lambda: lesson02.bias_tuning_explorer(lab.t, lab.gyr[:, 2], yaw, title="yaw"),
                    lambda **v: lesson02.show_bias_tuning(lab.t, lab.gyr[:, 2], yaw, title="yaw", **v)),
        "03": (lambda: lesson03.cutoff_explorer(d3), lambda **v: lesson03.show_cutoff(d3, with_phase=False, **v)),
        "04": (lambda: lesson04.derivative_explorer(d4), lambda **v: lesson04.show_derivative(d4, **v)),
        "05": (lesson05.distortion_explorer, lesson05.show_distortion),
        "06": (lesson06.tilt_compensation_explorer, lesson06.show_tilt_compensation),
        "07": (lambda: lesson07.crossover_explorer(d7), lambda **v: lesson07.show_crossover(d7, **v)),
        "08": (lesson08.interpolation_explorer, lesson08.show_interpolation_error),
    }


LESSONS = ["00", "01b", "02 drift", "02 bias", "03", "04", "05", "06", "07", "08"]


def _contents(fig):
    """What a figure shows, artist by artist: each axes' lines (data), texts, title and limits, the figure's texts."""
    out = []
    for ax in fig.axes:
        out.append([(np.asarray(line.get_xydata(), float), line.get_visible()) for line in ax.lines])
        out.append([p.get_height() for p in ax.patches if hasattr(p, "get_height")])
        out.append([t.get_text() for t in (ax.title, *ax.texts)])
    out.append([t.get_text() for t in fig.texts])
    return out


def _same(a, b):
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return a.shape == b.shape and np.allclose(a, b, equal_nan=True)
    return a == b or (isinstance(a, float) and np.isnan(a) and np.isnan(b))


def _move(box, s, k):
    with contextlib.redirect_stdout(io.StringIO()):  # display() prints outside a kernel
        s.value = s.value + k * s.step if s.min <= s.value + k * s.step <= s.max else s.value - k * s.step


@pytest.mark.parametrize("lesson", LESSONS)
def test_a_move_updates_the_kept_figure(course, lesson):
    make, show = _cases(course)[lesson]
    with contextlib.redirect_stdout(io.StringIO()):
        box = make()
    live, painter = box.live, box.painter
    assert live is not None, f"lesson {lesson}: the explorer does not keep its figure"
    fig = live.fig
    assert fig.number not in plt.get_fignums()  # the widget keeps it, not pyplot
    sliders = [s for s in box.kwargs_widgets if hasattr(s, "step")]
    assert sliders and all(not s.continuous_update for s in sliders)
    for s in sliders:
        before, picture = _contents(fig), painter.draw().copy()
        _move(box, s, 3)
        assert box.live is live and live.fig is fig, f"lesson {lesson}, {s.description}: a new figure was made"
        assert not _same(before, _contents(fig)), f"lesson {lesson}, {s.description}: no artist changed"
        now = painter.draw()
        assert not np.array_equal(picture, now), f"lesson {lesson}, {s.description}: the picture did not change"
        # the kept figure holds what show_* draws at these values
        values = {w._kwarg: w.value for w in box.kwargs_widgets}
        fresh = show(**values)
        assert _same(_contents(fig), _contents(fresh)), f"lesson {lesson}, {s.description}: differs from show_*"
        plt.close(fresh)
    assert painter.full_draws < 1 + len(sliders) or lesson == "08"  # most moves redraw only what moved
    box.close()


@pytest.mark.parametrize("lesson", LESSONS)
def test_the_redrawn_picture_is_the_whole_figures(course, lesson):
    make, _ = _cases(course)[lesson]
    with contextlib.redirect_stdout(io.StringIO()):
        box = make()
        for s in box.kwargs_widgets:
            if hasattr(s, "step"):
                _move(box, s, 2)
    painter = box.painter
    fast = painter.draw()[..., :3].astype(int)
    for a in painter.moving:  # the same figure drawn whole, as savefig would
        a.set_animated(False)
    whole = np.asarray(Image.open(io.BytesIO(figure_png(box.live.fig)))).astype(int)
    differ = np.any(np.abs(fast - whole) > 40, axis=2).mean()
    assert differ < 0.005, f"lesson {lesson}: {100 * differ:.2f} % of the pixels differ from a whole redraw"
    box.close()


def test_png_round_trips():
    rgba = np.random.default_rng(0).integers(0, 256, (7, 5, 4), dtype=np.uint8)
    back = np.asarray(Image.open(io.BytesIO(_png(rgba))))
    assert back.shape == (7, 5, 3) and np.array_equal(back, rgba[..., :3])


def test_a_plain_figure_function_still_works():
    from imu_lab.lessons.widgets import explorer, slider

    calls = []

    def draw(a):
        calls.append(a)
        fig, ax = plt.subplots()
        ax.plot([0, a])
        return fig

    with contextlib.redirect_stdout(io.StringIO()):
        box = explorer(draw, a=slider(1.0, 0.0, 2.0, 0.5, "a"))
        box.children[0].value = 1.5
    assert calls == [1.0, 1.5] and box.live is None and not plt.get_fignums()
