"""The gyro bias against the board's temperature: measured in the rests, fitted with a straight line.

A MEMS gyro's zero-rate output moves with the die temperature. Over a few degrees a straight
line describes it, per axis (body frame):

    b(T) = b_ref + k (T - T_ref)

with ``b`` in rad/s, ``T`` in deg C (the onboard temperature sensor, ``rec.extras["temp"]``), ``k``
the **temperature coefficient** in rad/s per deg C and ``b_ref`` the bias at ``T_ref``. The ICM-20948
datasheet (DS-000189, table 1) bounds k by +/-0.05 deg/s per deg C (:data:`DATASHEET_TEMPCO`).

**Measuring b(T).** In each still stretch i the sensor does not turn, so its mean reading is the
bias there, ``b_i = mean(gyr)`` (rad/s), at the stretch's mean temperature ``T_i``. Only stretches
with the body near level (gravity within ``level_deg`` of body z) are used: a gyro also reads a
little of the specific force (its g-sensitivity), and with one gravity direction that part is the
same in every stretch and joins ``b_ref``. A long rest is cut into windows of ``window_s`` seconds.

**Fitting k.** Weighted least squares per axis, the weights ``w_i = n_i`` the samples of stretch i
(the variance of a mean of white noise is ``sigma^2 / n_i``)::

    minimise  sum_i w_i (b_i - b_ref - k (T_i - T_ref))^2
    A = [1, T_i - T_ref],  [b_ref, k] = (A^T W A)^-1 A^T W b
    cov = s^2 (A^T W A)^-1,  s^2 = sum_i w_i r_i^2 / (m - 2)   (m stretches, r_i the residuals)

``k_stderr`` is the root of cov's k entry. It needs at least three stretches at different
temperatures: a bias estimated once at power-on goes stale as the board warms, by ``k dT``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import drift
from .recordings.recording import Recording
from .validate import IMULabError

#: The ICM-20948's bound on the gyro's ZRO variation over temperature, rad/s per deg C (DS-000189, table 1).
DATASHEET_TEMPCO = np.radians(0.05)


class StillBiases(NamedTuple):
    """Still, level stretches of a recording: start and end (s), mean temperature (deg C), mean gyro
    reading (rad/s, (m, 3)) and the number of samples of each."""

    t0: np.ndarray
    t1: np.ndarray
    temp: np.ndarray
    bias: np.ndarray
    n: np.ndarray


class TempcoFit(NamedTuple):
    """``b(T) = b_ref + k (T - T_ref)`` per axis: k and its standard error (rad/s per deg C), b_ref (rad/s),
    T_ref (deg C) and the weighted residual RMS (rad/s)."""

    k: np.ndarray
    k_stderr: np.ndarray
    b_ref: np.ndarray
    T_ref: float
    residual_rms: np.ndarray

    def bias_at(self, temp) -> np.ndarray:
        """The fitted bias (rad/s, (N, 3)) at temperatures ``temp`` (deg C, (N,))."""
        return self.b_ref + np.multiply.outer(np.asarray(temp, dtype=float) - self.T_ref, self.k)


def has_temperature(rec: Recording) -> bool:
    """True if the recording has a gyroscope and a temperature channel, ``rec.extras["temp"]`` (deg C)."""
    return rec.gyr is not None and "temp" in rec.extras


def still_biases(rec: Recording, window_s: float = 10.0, min_duration: float = 0.8,
                 level_deg: float = 5.0) -> StillBiases:
    """The gyro's mean reading and the mean temperature in each still, level stretch (module docstring)."""
    if not has_temperature(rec):
        raise IMULabError(f"recording {rec.name!r} has no gyroscope or no temperature channel (rec.extras['temp'])")
    found = drift.detect_stationary(rec.gyr, rec.acc, rec.t, min_duration=min_duration)
    rows = []
    for a, b in found.segments:
        for c in np.arange(a, b, window_s):
            m = (rec.t >= c) & (rec.t <= min(c + window_s, b))
            if m.sum() < 2 or rec.t[m][-1] - rec.t[m][0] < min_duration:
                continue
            f = rec.acc[m].mean(axis=0)
            if np.degrees(np.arccos(np.clip(f[2] / np.linalg.norm(f), -1.0, 1.0))) > level_deg:
                continue
            rows.append((rec.t[m][0], rec.t[m][-1], rec.extras["temp"][m].mean(), *rec.gyr[m].mean(axis=0), m.sum()))
    r = np.array(rows, dtype=float).reshape(-1, 7)
    return StillBiases(r[:, 0], r[:, 1], r[:, 2], r[:, 3:6], r[:, 6].astype(int))


def fit_tempco(temp, bias, n=None, T_ref: float = 25.0) -> TempcoFit:
    """Weighted least-squares line ``b = b_ref + k (T - T_ref)`` through (temp (m,), bias (m, 3)), weights ``n``."""
    T = np.asarray(temp, dtype=float)
    b = np.asarray(bias, dtype=float).reshape(T.size, -1)
    w = np.ones(T.size) if n is None else np.asarray(n, dtype=float)
    if T.size < 3 or np.ptp(T) <= 0:
        raise IMULabError(f"a line through the bias needs at least 3 stretches at different temperatures; got "
                          f"{T.size} spanning {np.ptp(T) if T.size else 0:.2f} deg C")
    A = np.column_stack([np.ones(T.size), T - T_ref])
    N = A.T @ (w[:, None] * A)
    coef = np.linalg.solve(N, A.T @ (w[:, None] * b))
    r = b - A @ coef
    s2 = (w[:, None] * r**2).sum(axis=0) / (T.size - 2)
    cov_kk = np.linalg.inv(N)[1, 1]
    rms = np.sqrt((w[:, None] * r**2).sum(axis=0) / w.sum())
    return TempcoFit(coef[1], np.sqrt(s2 * cov_kk), coef[0], float(T_ref), rms)
