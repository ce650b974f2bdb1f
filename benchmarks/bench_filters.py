"""Benchmarks of lessons 03 and 04: filtering 10^6 samples x 3 axes, and the sliders' redraws.

``cases()`` yields ``(name, run, n_samples)``; ``run()`` does the job once. Targets (issue 4):
filtering 10^6 samples on 3 axes well under 50 ms; a slider's compute and redraw under
40 ms median. The first case, bare ``scipy.signal.lfilter`` on the same coefficients, is
the baseline; ``control.forced_response`` is shown on 10^5 samples of one axis, for why
the package does not use it on recordings. The slider cases move a lesson's kept slider
figure on the course recording (``update``) and redraw and encode it as the lessons' sliders
do (:class:`imu_lab.lessons.widgets.Painter`: the moving artists over a kept background, one
PNG at the figure's own size), alternating between two slider positions. Run with ``python tools/benchmark.py``.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import control as ct  # noqa: E402
import numpy as np  # noqa: E402
from scipy import signal  # noqa: E402

import imu_lab  # noqa: E402
from imu_lab import filters  # noqa: E402
from imu_lab.lessons import lesson03, lesson04  # noqa: E402
from imu_lab.lessons.widgets import Painter  # noqa: E402

N = 1_000_000
FS = 200.0


def _rates() -> np.ndarray:
    rng = np.random.default_rng(0)
    t = np.arange(N) / FS
    slow = np.column_stack([np.sin(0.8 * t), np.cos(1.3 * t), 0.5 * np.sin(2.1 * t)])
    return slow + rng.normal(0.0, 0.004, (N, 3))


def _mover(live, values):
    """One slider move per call, alternating between ``values``: update the kept figure, draw it, encode the PNG."""
    painter, k = Painter(live), [0]
    painter.png()

    def move():
        k[0] += 1
        live.update(**values[k[0] % len(values)])
        painter.png()

    return move


def cases():
    x = _rates()
    Hd = filters.discretize(filters.lowpass(50.0), FS)
    b, a = filters.coefficients(Hd)
    yield "filters: bare scipy lfilter, 3 axes (baseline)", lambda: signal.lfilter(b, a, x, axis=0), N
    yield "filters: lowpass_filter wn=50, 3 axes", lambda: filters.lowpass_filter(x, FS, 50.0), N
    yield "filters: filtered_derivative wn=80, 3 axes", lambda: filters.filtered_derivative(x, FS, 80.0), N
    yield "filters: apply_zero_phase_acausal, 3 axes", lambda: filters.apply_zero_phase_acausal(Hd, x), N
    n_fr = N // 10
    t_fr, u_fr = np.arange(n_fr) / FS, x[:n_fr, 0].copy()
    yield "filters: control.forced_response, 1 axis", lambda: ct.forced_response(Hd, t_fr, u_fr), n_fr

    rec = imu_lab.course_recording()
    d03 = lesson03.prepare(rec, axis=0)
    d04 = lesson03.prepare(rec, axis=1, window_s=3.0)
    n = len(rec)
    yield "filters: slider 03, cutoff_study", lambda: lesson03.cutoff_study(d03, 35.0, 1.0), n
    live03 = lesson03.cutoff_figure(d03, 50.0, 1.0, with_phase=False)
    yield "filters: slider 03, compute + draw + PNG", _mover(live03, [{"wn": 35.0, "zeta": 1.0},
                                                                      {"wn": 40.0, "zeta": 1.0}]), n
    yield "filters: slider 04, derivative_study", lambda: lesson04.derivative_study(d04, 95.0, 1.0), n
    live04 = lesson04.derivative_figure(d04, 80.0, 1.0)
    yield "filters: slider 04, compute + draw + PNG", _mover(live04, [{"wn": 95.0, "zeta": 1.0},
                                                                      {"wn": 90.0, "zeta": 1.0}]), n
