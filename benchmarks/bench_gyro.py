"""Benchmarks of lesson 02: integration and Allan deviation of 10^6 samples.

``cases()`` yields ``(name, run, n_samples)``; ``run()`` does the job once. The
issue's target for each is well under 100 ms. Run with ``python tools/benchmark.py``.
"""

from __future__ import annotations

import numpy as np

from imu_lab import gyro, noise

N = 10**6
FS = 200.0


def _data():
    rng = np.random.default_rng(0)
    t = np.arange(N) / FS
    # a gyro turning slowly about a wandering axis, with bias and white noise (rad/s)
    w = 0.5 * np.column_stack([np.sin(0.3 * t), np.cos(0.2 * t), np.sin(0.1 * t + 1.0)])
    w += np.radians([0.1, -0.2, 0.3]) + rng.standard_normal((N, 3)) * np.radians(0.015) * np.sqrt(FS)
    return t, w


def cases():
    t, w = _data()
    z = np.ascontiguousarray(w[:, 2])
    yield "gyro: bare numpy cumsum of rate * dt (baseline)", lambda: np.cumsum(z) / FS, N
    yield "gyro: integrate, 1 axis, trapezoid", lambda: gyro.integrate(z, t), N
    yield "gyro: integrate, 1 axis, rectangle", lambda: gyro.integrate(z, t, method="rectangle"), N
    yield "gyro: integrate_quat, 3 axes, trapezoid", lambda: gyro.integrate_quat(w, t), N
    yield "noise: allan_deviation, 1 axis, 10 taus per decade", lambda: noise.allan_deviation(z, FS), N
