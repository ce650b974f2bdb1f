"""Benchmarks of lesson 07: the complementary filter, and established filters doing the same job.

``cases()`` yields ``(name, run, n_samples)``; ``run()`` does the job once. The issue's
target: the linear filter processes 10^6 samples at >= 10 M samples/s. The recursive
filter and the ``ahrs`` filters are per-sample Python loops, so they run on fewer
samples (the count is in the name); VQF is C++ (Cython wrapper). Run with
``python tools/benchmark.py``.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from imu_lab import fusion
from imu_lab.conventions import G
from imu_lab.rotations import euler_to_matrix

N = 10**6
FS = 200.0
TAU = fusion.TAU
FIELD = np.array([18.73, 0.0, -46.36])  # uT, NWU (the course's Berlin field)


def _data(n=N):
    """A body rocking in roll and pitch while turning slowly, read by a noisy, biased IMU."""
    rng = np.random.default_rng(0)
    t = np.arange(n) / FS
    phi, theta, psi = 0.4 * np.sin(0.3 * t), 0.3 * np.sin(0.2 * t + 1.0), 0.05 * t
    R = euler_to_matrix(phi, theta, psi)
    acc = np.einsum("nji,j->ni", R, [0.0, 0.0, G]) + 0.03 * rng.standard_normal((n, 3))
    mag = np.einsum("nji,j->ni", R, FIELD) + 0.4 * rng.standard_normal((n, 3))
    e = np.column_stack([0.12 * np.cos(0.3 * t), 0.06 * np.cos(0.2 * t + 1.0), np.full(n, 0.05)])
    # body rates from the Euler rates (rad/s), plus a bias and white noise
    sf, cf, st, c_t = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    gyr = np.column_stack([e[:, 0] - e[:, 2] * st, e[:, 1] * cf + e[:, 2] * sf * c_t,
                           -e[:, 1] * sf + e[:, 2] * cf * c_t])
    gyr += np.radians([0.1, -0.2, 0.3]) + 0.0037 * rng.standard_normal((n, 3))
    return (np.ascontiguousarray(acc), np.ascontiguousarray(gyr), np.ascontiguousarray(mag),
            np.ascontiguousarray(theta), np.ascontiguousarray(e[:, 1]))


def cases():
    acc, gyr, mag, theta, dtheta = _data()
    b, a = fusion.coefficients(TAU, FS)["lp"]
    yield "fusion: bare scipy lfilter, first-order low-pass, 1 axis (baseline)", lambda: signal.lfilter(b, a, theta), N
    yield "fusion: imu_lab linear filter LP(angle) + HP(integrated rate), 1 axis", \
        lambda: fusion.linear(theta, dtheta, FS, TAU), N
    yield "fusion: imu_lab tilt_linear, roll + pitch from raw acc + gyr", \
        lambda: fusion.tilt_linear(acc, gyr, FS, TAU), N

    n_loop = 30_000  # the course recording's length
    a3, g3, m3 = acc[:n_loop], gyr[:n_loop], mag[:n_loop]
    yield f"fusion: imu_lab recursive (Python loop), roll + pitch, {n_loop:,} samples", \
        lambda: fusion.recursive(a3, g3, FS, TAU), n_loop
    yield f"fusion: imu_lab recursive (Python loop), with heading, {n_loop:,} samples", \
        lambda: fusion.recursive(a3, g3, FS, TAU, mag=m3), n_loop

    from vqf import VQF, offlineVQF

    dt = 1.0 / FS
    yield "fusion: vqf VQF.updateBatch (C++), 9D", lambda: VQF(dt).updateBatch(gyr, acc, mag), N
    yield "fusion: vqf offlineVQF (C++, acausal), 9D", lambda: offlineVQF(gyr, acc, mag, dt, None), N

    from ahrs.filters import Complementary, Madgwick

    n_py = 10_000
    a4, g4, m4 = acc[:n_py], gyr[:n_py], mag[:n_py]
    yield f"fusion: ahrs Complementary (Python loop), 9D, {n_py:,} samples", \
        lambda: Complementary(gyr=g4, acc=a4, mag=m4, frequency=FS), n_py
    yield f"fusion: ahrs Madgwick (Python loop), 9D, {n_py:,} samples", \
        lambda: Madgwick(gyr=g4, acc=a4, mag=m4, frequency=FS), n_py
