"""Tilt from gravity on 10^6 samples, beside a bare numpy arctan2 and the ahrs package."""

import numpy as np
from ahrs.filters import Tilt

from imu_lab import tilt

N = 1_000_000


def cases():
    acc = np.random.default_rng(0).normal([0.0, 0.0, 9.81], 1.0, size=(N, 3))

    def bare():
        ax, ay, az = acc.T
        return np.arctan2(ay, az), np.arctan2(-ax, np.hypot(ay, az))

    yield "tilt: bare numpy arctan2 (baseline)", bare, N
    yield "tilt: imu_lab.tilt_exact", lambda: tilt.tilt_exact(acc), N
    yield "tilt: imu_lab.tilt_course", lambda: tilt.tilt_course(acc), N
    # ahrs uses its own angle convention; only the speed is compared here
    yield "tilt: ahrs.filters.Tilt (angles)", lambda: Tilt(acc=acc, representation="angles"), N
