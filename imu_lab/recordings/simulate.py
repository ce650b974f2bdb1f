"""A seeded digital twin of one consumer IMU: scripted motion in, a :class:`Recording` out.

Everything this module returns is SIMULATED. Each recording it makes has
``simulated=True`` and comes with the ground truth that a real recording lacks.

The part
--------
The default sensor is the TDK InvenSense ICM-20948 (3-axis gyroscope and accelerometer,
with the AKM AK09916 magnetometer inside). Numbers marked *datasheet* come from the
ICM-20948 datasheet, TDK InvenSense document DS-000189, revision 1.3 (tables 1 to 3;
revision 1.5 of 2021 is the latest):

=========================  =====================================  ==================
quantity                   datasheet value                        used here
=========================  =====================================  ==================
gyro full scale            +/-250, 500, 1000, 2000 dps            +/-500 dps
gyro sensitivity           131, 65.5, 32.8, 16.4 LSB/dps          65.5 LSB/dps
gyro rate noise density    0.015 dps/sqrt(Hz)                     same
gyro initial ZRO offset    +/-5 dps                               b0 ~ N(0, (5/3)^2)
accel full scale           +/-2, 4, 8, 16 g                       +/-4 g
accel sensitivity          16384, 8192, 4096, 2048 LSB/g          8192 LSB/g
accel noise density        230 ug/sqrt(Hz)                        same
accel zero-g offset        +/-25 mg (component; 50 mg board)      b0 ~ N(0, (25/3)^2)
mag sensitivity            0.15 uT/LSB, 16 bit                    same
mag full scale             +/-4900 uT (AK09916: +/-32752 LSB)     +/-4912.8 uT
mag output data rate       100 Hz (max)                           100 Hz
=========================  =====================================  ==================

Not in the datasheet, so *assumed typical values* for a consumer MEMS part (change them
freely): the bias instability of gyro and accelerometer, its correlation time, the
magnetometer noise, the reading of the +/- tolerances as 3-sigma bounds, the hard- and
soft-iron distortion of the board.

The board's further errors, each with its datasheet figure, live in
:mod:`imu_lab.recordings.sensor_errors`: scale-factor error, cross-axis sensitivity
(misalignment), the gyro's g-sensitivity, the biases' temperature drift on a warm-up curve
(recorded as ``rec.extras["temp"]``, deg C, by the onboard temperature sensor), and a general
(asymmetric) soft iron. ``simulate_course(ideal=True)`` leaves them out (the course's earlier,
ideal twin); ``errors=BoardErrors().without("temperature")`` leaves out one.

Sensor models (per axis, at the IMU sample rate ``fs``)
-------------------------------------------------------
Gyroscope and accelerometer::

    y = sat( quant( x_in + b0 + b_inst(t) + n(t) ) )
    x_in = M_g omega + G_g f + k_g (T - T_ref)      (gyro)
    x_in = M_a f + k_a (T - T_ref)                  (accelerometer)

``omega`` the true body rate (rad/s), ``f`` the true specific force (m/s^2); ``M``, ``G_g``,
``k`` and the die temperature ``T(t)`` are the board's (:mod:`sensor_errors`; identity and
zeros for the ideal twin); ``b0`` a constant bias drawn
once; ``b_inst`` a first-order Gauss-Markov process (:func:`gauss_markov`); ``n`` white
noise of density ``N`` (:func:`white_noise`); ``quant`` rounds to the LSB of the chosen
full-scale range and ``sat`` clips to the 16-bit codes (:func:`digitize`).

Magnetometer (:func:`magnetometer`), in the SENSOR frame::

    m_raw = sat( quant( D @ (R^T m_world) + h + n ) )

with D the soft-iron distortion (lesson 05's D; its calibration is S = D^-1; general, not
symmetric: D = R P, and no ellipsoid fit can find R, see
:func:`sensor_errors.general_soft_iron`), sampled at its own
rate (100 Hz) and held between its samples on the IMU timeline.

Motion and truth
----------------
A trajectory is a list of named :class:`Segment` objects, each a smooth (minimum-jerk)
function of time giving roll, pitch, yaw (rad) and position (m, world frame). The truth
is computed on an internal grid ``oversample`` times finer than the IMU rate:

    q(t) = qz(psi) qy(theta) qx(phi)                   (body -> world, [w, x, y, z])
    omega_B = vector part of 2 conj(q) dq/dt           (body rates, rad/s)
    f_B = R^T (d^2 p / dt^2 + [0, 0, g])               (specific force, m/s^2)
    m_B = R^T m_world                                  (field in the body frame, uT)

then sampled at the IMU times. The world frame is NWU and treated as inertial: the Earth's
rotation (about 15 deg/h, below this gyro's noise floor) is left out, as in the course.

Regenerate the course's shipped file (from the checkout)::

    python -m imu_lab.recordings simulate --seed 1 --out data/sim_course.npz
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.signal import lfilter

from ..conventions import G
from ..rotations import euler_to_quat, quat_conj, quat_multiply, quat_to_matrix
from ..validate import IMULabError, positive
from .recording import Recording
from .sensor_errors import (
    IDEAL,
    SOFT_IRON_SYMMETRIC,
    BoardErrors,
    apply_board,
    board_temperature,
    draw_board,
    general_soft_iron,
    temperature_reading,
)

_DPS = math.pi / 180.0  # one degree per second in rad/s

#: Gyro sensitivity (LSB per dps) for each full-scale range in dps, datasheet DS-000189.
GYRO_SENSITIVITY = {250: 131.0, 500: 65.5, 1000: 32.8, 2000: 16.4}

#: Accelerometer sensitivity (LSB per g) for each full-scale range in g, datasheet DS-000189.
ACCEL_SENSITIVITY = {2: 16384.0, 4: 8192.0, 8: 4096.0, 16: 2048.0}

#: 16-bit two's complement output codes of the gyro and accelerometer ADCs.
INT16_CODES = (-32768, 32767)


# --------------------------------------------------------------------------------------
# Sensor parameters
# --------------------------------------------------------------------------------------
def _check_common(spec, what: str) -> None:
    if spec.noise_density < 0 or spec.bias_instability < 0 or spec.bias_tolerance < 0:
        raise IMULabError(f"{what}: noise_density, bias_instability and bias_tolerance must be >= 0")
    if spec.bias_corr_time <= 0:
        raise IMULabError(f"{what}: bias_corr_time must be positive (s); got {spec.bias_corr_time}")
    if spec.bias is not None and np.shape(spec.bias) != (3,):
        raise IMULabError(f"{what}: bias must have 3 values (one per axis) or be None; got {spec.bias!r}")


@dataclass(frozen=True)
class GyroSpec:
    """Gyroscope parameters, SI units (rad/s). Defaults: ICM-20948.

    - ``range_dps``: full-scale range, one of 250, 500, 1000, 2000 dps (datasheet); it
      sets the LSB, ``1 / sensitivity`` dps with the sensitivity of :data:`GYRO_SENSITIVITY`.
    - ``noise_density`` N: 0.015 dps/sqrt(Hz) (datasheet), in rad/s/sqrt(Hz).
    - ``bias_tolerance``: initial zero-rate offset, +/-5 dps (datasheet); the constant bias
      b0 is drawn per axis from N(0, (tolerance/3)^2), clipped to +/-tolerance (reading
      the tolerance as a 3-sigma bound is an assumption).
    - ``bias``: an explicit b0 (rad/s, 3 values) instead of the draw; ``None`` draws it.
    - ``bias_instability`` sigma and ``bias_corr_time`` Tc of the Gauss-Markov bias:
      0.005 dps (18 deg/h) and 100 s, assumed typical values, not datasheet figures.
      Its Allan deviation peaks at about 0.62 sigma near tau = 1.9 Tc.
    """

    range_dps: int = 500
    noise_density: float = 0.015 * _DPS
    bias_tolerance: float = 5.0 * _DPS
    bias: tuple[float, float, float] | None = None
    bias_instability: float = 0.005 * _DPS
    bias_corr_time: float = 100.0

    def __post_init__(self):
        if self.range_dps not in GYRO_SENSITIVITY:
            raise IMULabError(
                f"gyro range_dps must be one of {sorted(GYRO_SENSITIVITY)}; got {self.range_dps}"
            )
        _check_common(self, "gyro")

    @property
    def lsb(self) -> float:
        """One output code, rad/s."""
        return _DPS / GYRO_SENSITIVITY[self.range_dps]

    @property
    def codes(self) -> tuple[int, int]:
        """Lowest and highest output code (16 bit)."""
        return INT16_CODES

    @property
    def full_scale(self) -> float:
        """Nominal full scale, rad/s (the output saturates at the last code, within 0.1 % of it)."""
        return self.range_dps * _DPS


@dataclass(frozen=True)
class AccelSpec:
    """Accelerometer parameters, SI units (m/s^2). Defaults: ICM-20948.

    - ``range_g``: full-scale range, one of 2, 4, 8, 16 g (datasheet); LSB = g / sensitivity
      with the sensitivity of :data:`ACCEL_SENSITIVITY`.
    - ``noise_density`` N: 230 ug/sqrt(Hz) (datasheet), in m/s^2/sqrt(Hz).
    - ``bias_tolerance``: zero-g offset, +/-25 mg component-level (datasheet; +/-50 mg
      board-level); b0 per axis ~ N(0, (tolerance/3)^2), clipped (3-sigma reading assumed).
    - ``bias``: an explicit b0 (m/s^2, 3 values); ``None`` draws it.
    - ``bias_instability`` sigma and ``bias_corr_time`` Tc of the Gauss-Markov bias:
      0.1 mg and 100 s, assumed typical values, not datasheet figures.
    """

    range_g: int = 4
    noise_density: float = 230e-6 * G
    bias_tolerance: float = 25e-3 * G
    bias: tuple[float, float, float] | None = None
    bias_instability: float = 0.1e-3 * G
    bias_corr_time: float = 100.0

    def __post_init__(self):
        if self.range_g not in ACCEL_SENSITIVITY:
            raise IMULabError(f"accel range_g must be one of {sorted(ACCEL_SENSITIVITY)}; got {self.range_g}")
        _check_common(self, "accel")

    @property
    def lsb(self) -> float:
        """One output code, m/s^2."""
        return G / ACCEL_SENSITIVITY[self.range_g]

    @property
    def codes(self) -> tuple[int, int]:
        """Lowest and highest output code (16 bit)."""
        return INT16_CODES

    @property
    def full_scale(self) -> float:
        """Nominal full scale, m/s^2."""
        return self.range_g * G


# The board's soft iron: D = R P, P symmetric (eigenvalues about 0.92, 1.00, 1.10), R a 2-deg rotation (assumed).
_SOFT_IRON = general_soft_iron()


@dataclass(frozen=True)
class MagSpec:
    """Magnetometer parameters (AK09916 inside the ICM-20948), uT and Hz.

    - ``lsb``: 0.15 uT (datasheet); ``code_limit``: +/-32752 codes, i.e. +/-4912.8 uT
      (AK09916 output range; the ICM-20948 datasheet rounds it to +/-4900 uT).
    - ``rate``: 100 Hz (the datasheet's output data rate); held between samples.
    - ``noise_std``: 0.4 uT per sample and axis, an assumed typical value, not a datasheet figure.
    - ``hard_iron`` h (uT, sensor frame): an additive offset from the board, a few tens of uT.
      Assumed; the datasheet allows the chip's own zero-field offset to reach +/-2000 LSB
      (+/-300 uT) before calibration.
    - ``soft_iron`` D: a general 3x3 matrix near identity with det D > 0 (assumed), the multiplicative
      distortion (its calibration is S = D^-1). The default is ``R P``: P symmetric
      (:data:`sensor_errors.SOFT_IRON_SYMMETRIC`, the earlier twin's D) and R a rotation of about
      2 deg (:func:`sensor_errors.general_soft_iron`). ``D = I`` and ``h = 0`` give an ideal magnetometer.
    """

    lsb: float = 0.15
    code_limit: int = 32752
    rate: float = 100.0
    noise_std: float = 0.4
    hard_iron: tuple[float, float, float] = (24.0, -16.0, 38.0)
    soft_iron: tuple[tuple[float, float, float], ...] = _SOFT_IRON

    def __post_init__(self):
        S = np.asarray(self.soft_iron, dtype=float)
        if S.shape != (3, 3) or not np.all(np.isfinite(S)):
            raise IMULabError(f"soft_iron must be a 3x3 matrix of numbers; got {S.tolist()}")
        if np.linalg.det(S) <= 0 or np.linalg.cond(S) > 10:
            raise IMULabError("soft_iron must have a positive determinant and be near a rotation times a stretch "
                              "(condition number at most 10): it scales and turns the field, it cannot mirror it")
        if np.shape(self.hard_iron) != (3,):
            raise IMULabError(f"hard_iron must have 3 values (uT); got {self.hard_iron!r}")
        if self.rate <= 0 or self.lsb <= 0 or self.noise_std < 0:
            raise IMULabError("magnetometer rate and lsb must be positive and noise_std non-negative")

    @property
    def D(self) -> np.ndarray:
        """The soft-iron distortion D as an array (the calibration that undoes it is S = D^-1)."""
        return np.asarray(self.soft_iron, dtype=float)

    @property
    def h(self) -> np.ndarray:
        """The hard-iron offset as an array, uT, sensor frame."""
        return np.asarray(self.hard_iron, dtype=float)


@dataclass(frozen=True)
class LocalField:
    """The Earth's field where the recording is made: total intensity F (uT) and dip (deg).

    Defaults: Berlin, Germany, approximate World Magnetic Model values (F about 50 uT,
    inclination about 68 deg, pointing down). The declination (about +5 deg there) is
    taken as zero because the world x axis is MAGNETIC north. In NWU::

        m_world = F [cos(dip), 0, -sin(dip)]
    """

    total_uT: float = 50.0
    dip_deg: float = 68.0
    place: str = "Berlin (approximate WMM values)"

    @property
    def world(self) -> np.ndarray:
        """The field vector in the world frame (NWU), uT."""
        d = math.radians(self.dip_deg)
        return self.total_uT * np.array([math.cos(d), 0.0, -math.sin(d)])


@dataclass(frozen=True)
class IMUSpec:
    """One part: its name, its three sensors and the board's further errors (:class:`sensor_errors.BoardErrors`)."""

    part: str = "TDK InvenSense ICM-20948 (AK09916 magnetometer), datasheet DS-000189"
    gyro: GyroSpec = field(default_factory=GyroSpec)
    accel: AccelSpec = field(default_factory=AccelSpec)
    mag: MagSpec = field(default_factory=MagSpec)
    errors: BoardErrors = field(default_factory=BoardErrors)

    def ideal(self) -> IMUSpec:
        """The same part as the course's earlier, ideal twin: no board errors, symmetric soft iron (P of D = R P)."""
        mag = self.mag
        if mag.soft_iron == _SOFT_IRON:
            mag = MagSpec(mag.lsb, mag.code_limit, mag.rate, mag.noise_std, mag.hard_iron, SOFT_IRON_SYMMETRIC)
        return IMUSpec(self.part, self.gyro, self.accel, mag, IDEAL)


#: The default part, with every parameter at its default.
ICM20948 = IMUSpec()

#: The default local field.
BERLIN = LocalField()


# --------------------------------------------------------------------------------------
# Error sources
# --------------------------------------------------------------------------------------
def white_noise(n: int, density: float, fs: float, rng: np.random.Generator) -> np.ndarray:
    """White noise of density ``density`` (unit/sqrt(Hz)) sampled at ``fs`` (Hz), shape (n, 3).

    Per-sample standard deviation ``density * sqrt(fs)``. This is the convention of the
    Allan deviation: averaging over tau seconds leaves ``density / sqrt(tau)``, so a gyro's
    ``density`` is its angle random walk. A one-sided PSD of these samples reads
    ``2 density^2``; if a datasheet means its figure as a one-sided density, this noise is
    sqrt(2) times the datasheet's (the datasheet does not say).
    """
    return rng.standard_normal((n, 3)) * (density * math.sqrt(fs))


def gauss_markov(n: int, sigma: float, tau: float, fs: float, rng: np.random.Generator) -> np.ndarray:
    """First-order Gauss-Markov process, shape (n, 3), started in its stationary state.

    ``b[k] = a b[k-1] + w[k]``  with  ``a = exp(-1 / (fs tau))``,
    ``w ~ N(0, sigma^2 (1 - a^2))``, ``b[0] ~ N(0, sigma^2)``: standard deviation ``sigma``
    at every sample, correlation time ``tau`` (s). Run as a one-pole filter (lfilter).
    """
    if sigma == 0:
        return np.zeros((n, 3))
    a = math.exp(-1.0 / (fs * tau))
    w = rng.standard_normal((n, 3)) * (sigma * math.sqrt(1.0 - a * a))
    w[0] = rng.standard_normal(3) * sigma
    return lfilter([1.0], [1.0, -a], w, axis=0)


def constant_bias(spec: GyroSpec | AccelSpec, rng: np.random.Generator) -> np.ndarray:
    """The constant bias b0 (3,): ``spec.bias`` if given, else N(0, (tol/3)^2) per axis, clipped to +/-tol."""
    if spec.bias is not None:
        return np.asarray(spec.bias, dtype=float)
    tol = spec.bias_tolerance
    return np.clip(rng.standard_normal(3) * (tol / 3.0), -tol, tol)


def digitize(x: np.ndarray, lsb: float, code_min: int, code_max: int) -> np.ndarray:
    """Quantise to the LSB grid and saturate: ``lsb * clip(round(x / lsb), code_min, code_max)``."""
    return lsb * np.clip(np.round(np.asarray(x) / lsb), code_min, code_max)


def inertial_sensor(
    true: np.ndarray, spec: GyroSpec | AccelSpec, fs: float, rng: np.random.Generator
) -> np.ndarray:
    """Measure a true signal (N, 3) with a gyro or accelerometer model.

    ``y = sat(quant(x + b0 + b_inst + n))``; see the module docstring. The bias, the
    Gauss-Markov process and the white noise take independent random streams from ``rng``,
    so fixing the bias does not change the noise.
    """
    true = np.asarray(true, dtype=float)
    rng_b0, rng_gm, rng_n = rng.spawn(3)
    n = true.shape[0]
    b0 = constant_bias(spec, rng_b0)
    b_inst = gauss_markov(n, spec.bias_instability, spec.bias_corr_time, fs, rng_gm)
    noise = white_noise(n, spec.noise_density, fs, rng_n)
    return digitize(true + b0 + b_inst + noise, spec.lsb, *spec.codes)


def hold_indices(n: int, fs: float, rate: float) -> np.ndarray:
    """For each of ``n`` IMU samples, the index of the sample at which the slower sensor last read.

    The sensor reads at the IMU tick on or just after each of its own instants k / rate,
    and its value is held until the next read (sample-and-hold).
    """
    if rate > fs:
        raise IMULabError(f"the magnetometer rate ({rate} Hz) cannot exceed the IMU rate ({fs} Hz)")
    i = np.arange(n)
    k = np.floor(i * (rate / fs) + 1e-9)
    return np.ceil(k * (fs / rate) - 1e-9).astype(int)


def magnetometer(true_mag: np.ndarray, spec: MagSpec, fs: float, rng: np.random.Generator) -> np.ndarray:
    """Raw magnetometer readings (N, 3) uT on the IMU timeline, from the true body field (N, 3).

    At each of its own samples::

        m_raw = sat(quant(D @ m_B + h + n)),   n ~ N(0, noise_std^2) per axis

    with D the soft-iron distortion and h the hard-iron offset, both in the SENSOR frame;
    between samples the last reading is held.
    """
    true_mag = np.asarray(true_mag, dtype=float)
    src = hold_indices(true_mag.shape[0], fs, spec.rate)
    reads, back = np.unique(src, return_inverse=True)
    m = true_mag[reads] @ spec.D.T + spec.h
    m = m + rng.standard_normal(m.shape) * spec.noise_std
    m = digitize(m, spec.lsb, -spec.code_limit, spec.code_limit)
    return m[back.ravel()]


# --------------------------------------------------------------------------------------
# Motion scripts
# --------------------------------------------------------------------------------------
def min_jerk(u: np.ndarray) -> np.ndarray:
    """Minimum-jerk blend ``s(u) = 10 u^3 - 15 u^4 + 6 u^5`` on [0, 1] (clipped outside).

    s(0) = 0, s(1) = 1, and s', s'' vanish at both ends, so rates and accelerations of a
    motion built from it are continuous.
    """
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10.0 + u * (-15.0 + 6.0 * u))


def pose(
    roll_deg: float = 0.0,
    pitch_deg: float = 0.0,
    yaw_deg: float = 0.0,
    x: float = 0.0,
    y: float = 0.0,
    z: float = 0.0,
) -> np.ndarray:
    """A pose as the array ``[phi, theta, psi (rad), x, y, z (m, world NWU)]`` from degrees and metres."""
    return np.array([math.radians(roll_deg), math.radians(pitch_deg), math.radians(yaw_deg), x, y, z])


@dataclass(frozen=True, eq=False)
class Segment:
    """A named stretch of motion: ``poses(t_local)`` gives (N, 6) poses for 0 <= t_local <= duration.

    A pose row is ``[phi, theta, psi, x, y, z]`` (rad, m). ``end`` is the pose at
    ``duration``, where the next segment starts.
    """

    name: str
    duration: float
    poses: Callable[[np.ndarray], np.ndarray]
    end: np.ndarray


def moves(name: str, start: np.ndarray, steps: list[tuple[float, np.ndarray]]) -> Segment:
    """A segment of minimum-jerk moves between poses.

    ``steps`` is a list of ``(duration_s, target_pose)``; each step blends from the previous
    pose to its target with :func:`min_jerk`. A step whose target equals the current pose
    is a hold.
    """
    start = np.asarray(start, dtype=float)
    durations = np.array([d for d, _ in steps], dtype=float)
    if np.any(durations <= 0):
        raise IMULabError(f"segment {name!r}: every step needs a positive duration")
    targets = np.vstack([start] + [np.asarray(p, dtype=float) for _, p in steps])
    ends = np.cumsum(durations)

    def poses(t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        k = np.minimum(np.searchsorted(ends, t, side="right"), len(steps) - 1)
        u = (t - (ends[k] - durations[k])) / durations[k]
        return targets[k] + (targets[k + 1] - targets[k]) * min_jerk(u)[:, None]

    return Segment(name, float(ends[-1]), poses, targets[-1])


def figure8(
    name: str,
    start: np.ndarray,
    duration: float = 40.0,
    roll_amp_deg: float = 150.0,
    pitch_amp_deg: float = 60.0,
    period: float = 8.0,
    yaw_turns: float = 1.0,
    ramp: float = 4.0,
) -> Segment:
    """The magnetometer calibration sweep: a roll/pitch figure-8 while yaw goes round.

    With ``e(t) = s(t / ramp) s((duration - t) / ramp)`` (s = :func:`min_jerk`)::

        phi   = phi0   + e(t) A_roll  sin(2 pi t / period)
        theta = theta0 + e(t) A_pitch sin(4 pi t / period)
        psi   = psi0   + 2 pi yaw_turns s(t / duration)

    so the body field direction sweeps most of the sphere; the envelope starts and ends
    the sweep at rest, in the start pose (turned by ``yaw_turns``).
    """
    start = np.asarray(start, dtype=float)
    amp = np.radians([roll_amp_deg, pitch_amp_deg])

    def poses(t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        env = min_jerk(t / ramp) * min_jerk((duration - t) / ramp)
        out = np.tile(start, (t.size, 1))
        out[:, 0] += env * amp[0] * np.sin(2 * np.pi * t / period)
        out[:, 1] += env * amp[1] * np.sin(4 * np.pi * t / period)
        out[:, 2] += 2 * np.pi * yaw_turns * min_jerk(t / duration)
        return out

    end = start + np.array([0.0, 0.0, 2 * np.pi * yaw_turns, 0.0, 0.0, 0.0])
    return Segment(name, float(duration), poses, end)


def course_script() -> list[Segment]:
    """The default course session: rest, tilts, accelerating, yaw_turns, figure8, rest_end.

    - ``rest`` 10 s level, heading 0 (bias and noise can be read here).
    - ``tilts`` slow roll, then pitch, then combined tilts to +/-40 deg (+/-30 combined)
      with holds: accelerometer tilt lessons.
    - ``accelerating`` 0.7 m back-and-forth moves in 1 s (peak 4.0 m/s^2) along x and y
      while level, then along x while pitched 15 deg: what linear acceleration does to tilt.
    - ``yaw_turns`` three slow full turns (+360, -360, +360 deg) at tilts 0, 15 (roll) and
      30 deg (pitch): heading lessons and tilt compensation.
    - ``figure8`` 40 s calibration sweep (:func:`figure8`): hard and soft iron.
    - ``rest_end`` 5 s level again.
    """
    level = pose()
    segs = [moves("rest", level, [(10.0, level)])]

    def after(name, steps):
        segs.append(moves(name, segs[-1].end, steps))

    r40, rm40 = pose(roll_deg=40), pose(roll_deg=-40)
    p40, pm40 = pose(pitch_deg=40), pose(pitch_deg=-40)
    c30, cm30 = pose(roll_deg=30, pitch_deg=30), pose(roll_deg=-30, pitch_deg=-30)
    tilts = []
    for a, b in ((r40, rm40), (p40, pm40), (c30, cm30)):
        tilts += [(2.5, a), (1.5, a), (4.0, b), (1.5, b), (2.5, level), (1.0, level)]
    after("tilts", tilts)

    fwd, side = pose(x=0.7), pose(y=0.7)
    tilt15 = pose(pitch_deg=15)
    tilt15_fwd = pose(pitch_deg=15, x=0.7)
    shuttle = [(1.0, fwd), (0.5, fwd), (1.0, level), (0.5, level)]
    after(
        "accelerating",
        shuttle * 2
        + [(1.0, side), (0.5, side), (1.0, level), (0.5, level)]
        + [(2.0, tilt15), (0.5, tilt15)]
        + [(1.0, tilt15_fwd), (0.5, tilt15_fwd), (1.0, tilt15), (0.5, tilt15)] * 2
        + [(2.0, level), (0.5, level)],
    )

    turn1 = pose(yaw_deg=360)
    roll15 = pose(roll_deg=15, yaw_deg=360)
    roll15_back = pose(roll_deg=15)
    pitch30 = pose(pitch_deg=30)
    pitch30_turned = pose(pitch_deg=30, yaw_deg=360)
    after(
        "yaw_turns",
        [(9.0, turn1), (1.0, turn1), (2.0, roll15), (0.5, roll15), (9.0, roll15_back), (1.0, roll15_back)]
        + [(2.5, pitch30), (0.5, pitch30), (9.0, pitch30_turned), (1.0, pitch30_turned)]
        + [(2.5, turn1), (1.0, turn1)],
    )

    segs.append(figure8("figure8", segs[-1].end))
    segs.append(moves("rest_end", segs[-1].end, [(5.0, segs[-1].end)]))
    return segs


def script_poses(segments: list[Segment], t: np.ndarray) -> tuple[np.ndarray, dict[str, tuple[float, float]]]:
    """Evaluate a script at times ``t`` (s, from 0): poses (N, 6) and the segment spans (s).

    Segments follow each other in time; each should start at the previous one's ``end``
    pose (build it from ``segments[-1].end``), or the motion jumps.
    """
    t = np.asarray(t, dtype=float)
    out = np.empty((t.size, 6))
    spans: dict[str, tuple[float, float]] = {}
    t0 = 0.0
    for i, seg in enumerate(segments):
        if seg.name in spans:
            raise IMULabError(f"segment names must be unique; {seg.name!r} appears twice")
        t1 = t0 + seg.duration
        last = i == len(segments) - 1
        sel = (t >= t0) & (last | (t < t1))  # the last segment also takes any rounding overshoot
        out[sel] = seg.poses(t[sel] - t0)
        spans[seg.name] = (t0, t1)
        t0 = t1
    return out, spans


# --------------------------------------------------------------------------------------
# Ground truth and the recording
# --------------------------------------------------------------------------------------
def _second_derivative(x: np.ndarray, h: float) -> np.ndarray:
    """Second derivative along axis 0 of samples ``h`` apart: central inside, one-sided at the two ends."""
    d = np.empty_like(x)
    d[1:-1] = (x[2:] - 2.0 * x[1:-1] + x[:-2]) / h**2
    d[0] = (2.0 * x[0] - 5.0 * x[1] + 4.0 * x[2] - x[3]) / h**2
    d[-1] = (2.0 * x[-1] - 5.0 * x[-2] + 4.0 * x[-3] - x[-4]) / h**2
    return d


def ground_truth(
    segments: list[Segment], fs: float, field_world: np.ndarray, oversample: int = 10
) -> tuple[np.ndarray, dict[str, np.ndarray], dict[str, tuple[float, float]]]:
    """True attitude and sensor inputs of a script, at the IMU times ``t = k / fs``.

    Computed on a grid ``oversample`` times finer (step h), with central differences
    ``dq/dt = (q[j+1] - q[j-1]) / 2h`` and ``d2p/dt2 = (p[j+1] - 2 p[j] + p[j-1]) / h^2``,
    then sampled. Where a move starts or stops its jerk j jumps, and at that one sample
    the linear acceleration is off by about j h / 6 (0.0035 m/s^2 for the course's moves,
    a tenth of the accelerometer's per-sample noise). Returns ``t`` (N,), a dict with ``ref_quat`` (N, 4),
    ``true_gyr``, ``true_acc``, ``lin_acc``, ``true_mag`` (N, 3 each) and the segment spans.
    """
    if oversample < 4:
        raise IMULabError(f"oversample must be at least 4; got {oversample}")
    total = sum(s.duration for s in segments)
    n = int(math.floor(total * fs + 1e-9)) + 1
    h = 1.0 / (fs * oversample)
    tf = np.arange((n - 1) * oversample + 1) * h
    p, spans = script_poses(segments, tf)
    q = euler_to_quat(p[:, 0], p[:, 1], p[:, 2])
    dq = np.gradient(q, h, axis=0, edge_order=2)
    acc_world = _second_derivative(p[:, 3:], h)

    k = slice(None, None, oversample)
    q, dq, acc_world = q[k], dq[k], acc_world[k]
    omega = 2.0 * quat_multiply(quat_conj(q), dq)[:, 1:]
    R = quat_to_matrix(q)
    f_world = acc_world + np.array([0.0, 0.0, G])
    truth = {
        "ref_quat": q,
        "true_gyr": omega,
        "true_acc": np.einsum("nji,nj->ni", R, f_world),
        "lin_acc": acc_world,
        "true_mag": np.einsum("nji,j->ni", R, field_world),
    }
    return np.arange(n) / fs, truth, spans


def _measure(truth: dict[str, np.ndarray], t: np.ndarray, imu: IMUSpec, fs: float, seed: int, with_mag: bool = True):
    """Sensor readings and the temperature reading (deg C) for a truth dict; one random stream per sensor.

    Streams 0-2 (gyro, accel, magnetometer noise and biases) are those of the earlier, ideal twin, so
    ``ideal=True`` repeats its readings; stream 3 draws the board's errors, stream 4 the temperature noise.
    """
    rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(5)]
    board = draw_board(imu.errors, rngs[3])
    gyr_in, acc_in = apply_board(truth, t, board)
    gyr = inertial_sensor(gyr_in, imu.gyro, fs, rngs[0])
    acc = inertial_sensor(acc_in, imu.accel, fs, rngs[1])
    mag = magnetometer(truth["true_mag"], imu.mag, fs, rngs[2]) if with_mag else None
    temp = temperature_reading(board_temperature(t, board.warmup), board.warmup, rngs[4])
    return acc, gyr, mag, temp


def board_of(seed: int = 1, imu: IMUSpec | None = None):
    """The board errors (:class:`sensor_errors.Board`) that a recording of ``seed`` was made with (default part)."""
    imu = ICM20948 if imu is None else imu
    return draw_board(imu.errors, np.random.default_rng(np.random.SeedSequence(seed).spawn(5)[3]))


def _imu_from(overrides: dict, allowed: set[str]) -> tuple[IMUSpec, LocalField]:
    """The part and field that a set of keyword options asks for; unknown options are refused."""
    unknown = set(overrides) - allowed
    if unknown:
        raise IMULabError(
            f"unknown simulation option(s) {sorted(unknown)}; the options are {sorted(allowed)}"
        )
    base = overrides.get("imu", ICM20948)
    imu = IMUSpec(
        part=base.part,
        gyro=overrides.get("gyro", base.gyro),
        accel=overrides.get("accel", base.accel),
        mag=overrides.get("mag", base.mag),
        errors=overrides.get("errors", base.errors),
    )
    return (imu.ideal() if overrides.get("ideal") else imu), overrides.get("field", BERLIN)


def _command(seed: int, fs: float) -> str:
    """The command line that writes this course recording (only seed 1 at 200 Hz goes to data/)."""
    if seed == 1 and fs == 200.0:
        return "python -m imu_lab.recordings simulate --seed 1 --out data/sim_course.npz"
    return f"python -m imu_lab.recordings simulate --seed {seed} --fs {fs:g} --out sim_course_seed{seed}.npz"


def simulate_script(
    segments: list[Segment],
    seed: int = 1,
    fs: float = 200.0,
    *,
    imu: IMUSpec = ICM20948,
    field: LocalField = BERLIN,
    oversample: int = 10,
    name: str = "simulated session",
) -> Recording:
    """Simulate any motion script (a list of :class:`Segment`) as a :class:`Recording`.

    The recording has ``simulated=True``, the segments by name, ``mag_rate`` and the
    ground truth: ``ref_quat`` and the extras ``true_gyr`` (rad/s), ``true_acc``
    (noise-free specific force, m/s^2, body), ``lin_acc`` (m/s^2, world) and ``true_mag``
    (undistorted noise-free field, uT, body); and ``temp``, the onboard temperature sensor's
    reading (deg C), a measurement like ``acc``, not a truth.
    """
    fs = positive(fs, "fs", "Hz")
    t, truth, spans = ground_truth(segments, fs, field.world, oversample)
    ref_quat = truth.pop("ref_quat")
    acc, gyr, mag, truth["temp"] = _measure(truth, t, imu, fs, seed)
    return Recording(
        t=t,
        acc=acc,
        gyr=gyr,
        mag=mag,
        ref_quat=ref_quat,
        name=name,
        provenance=f"SIMULATED by imu_lab.recordings.simulate: {imu.part}; seed {seed}, fs {fs:g} Hz",
        simulated=True,
        mag_rate=imu.mag.rate,
        segments=spans,
        extras=truth,
    )


def simulate_course(seed: int = 1, fs: float = 200.0, **overrides) -> Recording:
    """The default course session (:func:`course_script`, about 150 s), SIMULATED.

    Options (keyword): ``imu`` (an :class:`IMUSpec`), or any of ``gyro``, ``accel``,
    ``mag`` to replace one sensor's spec, ``errors`` (a :class:`sensor_errors.BoardErrors`,
    e.g. ``BoardErrors().without("temperature")``), ``ideal=True`` for the earlier, ideal twin
    (no board errors, symmetric soft iron; noise, biases and hard iron as before), and ``field``
    (a :class:`LocalField`). Example: ``simulate_course(gyro=GyroSpec(bias=(0, 0, 0)))``. With
    no options and seed 1 this is the shipped ``data/sim_course.npz`` (the realistic board).
    """
    imu, fld = _imu_from(overrides, {"imu", "gyro", "accel", "mag", "errors", "ideal", "field"})
    rec = simulate_script(course_script(), seed, fs, imu=imu, field=fld, name="course session")
    if overrides:
        how = f"with options {sorted(overrides)}, which the command line cannot repeat"
    else:
        how = f"regenerate: {_command(seed, fs)}"
    rec.provenance = (
        f"SIMULATED by imu_lab.recordings.simulate.simulate_course: {imu.part}; field {fld.total_uT:g} uT, "
        f"dip {fld.dip_deg:g} deg ({fld.place}); seed {seed}, fs {fs:g} Hz; {how}"
    )
    return rec


def simulate_stationary(
    duration_s: float = 600.0,
    fs: float = 200.0,
    seed: int = 1,
    *,
    imu: IMUSpec = ICM20948,
    field: LocalField = BERLIN,
    attitude_deg: tuple[float, float, float] = (0.0, 0.0, 0.0),
    with_mag: bool = True,
    ideal: bool = False,
) -> Recording:
    """A sensor lying still (level by default) for ``duration_s`` seconds, SIMULATED.

    For noise and Allan-deviation lessons; fully vectorised (30 min at 200 Hz takes well
    under a second). ``attitude_deg`` is (roll, pitch, yaw) in degrees. One segment,
    ``"rest"``; the same extras as :func:`simulate_script`, ``temp`` among them: the board
    warms up from power-on at t = 0, so its biases drift with ``temp`` unless ``ideal=True``
    (or ``imu`` has ``errors=IDEAL``).
    """
    imu = imu.ideal() if ideal else imu
    duration_s, fs = positive(duration_s, "duration_s", "s"), positive(fs, "fs", "Hz")
    n = int(math.floor(duration_s * fs + 1e-9)) + 1
    if n < 2 or n > 5e7:
        raise IMULabError(f"{duration_s:g} s at {fs:g} Hz gives {n} samples; choose a duration and rate that give "
                          "between 2 and 50 million (a 30 min recording at 200 Hz is 360 001)")
    phi, theta, psi = (math.radians(a) for a in attitude_deg)
    q = euler_to_quat(phi, theta, psi)
    R = quat_to_matrix(q)
    ones = np.ones((n, 1))
    truth = {
        "true_gyr": np.zeros((n, 3)),
        "true_acc": ones * (R.T @ np.array([0.0, 0.0, G])),
        "lin_acc": np.zeros((n, 3)),
        "true_mag": ones * (R.T @ field.world),
    }
    t = np.arange(n) / fs
    acc, gyr, mag, truth["temp"] = _measure(truth, t, imu, fs, seed, with_mag)
    return Recording(
        t=t,
        acc=acc,
        gyr=gyr,
        mag=mag,
        ref_quat=np.tile(q, (n, 1)),
        name=f"stationary {duration_s:g} s",
        provenance=f"SIMULATED by imu_lab.recordings.simulate.simulate_stationary: {imu.part}; seed {seed}, {fs:g} Hz",
        simulated=True,
        mag_rate=imu.mag.rate if with_mag else None,
        segments={"rest": (0.0, float((n - 1) / fs))},
        extras=truth,
    )


# --------------------------------------------------------------------------------------
# Checks that lessons use too
# --------------------------------------------------------------------------------------
def sphere_coverage(vectors: np.ndarray, bin_deg: float = 20.0) -> float:
    """Fraction (0..1) of near-equal-area bins on the unit sphere that the directions of ``vectors`` hit.

    The sphere is cut into bands of ``bin_deg`` colatitude, each band into
    ``round(360 sin(colatitude) / bin_deg)`` (at least 1) azimuth bins, so each bin is about
    ``bin_deg`` x ``bin_deg``. A magnetometer calibration needs most of them hit.
    """
    v = np.asarray(vectors, dtype=float)
    v = v / np.linalg.norm(v, axis=1, keepdims=True)
    colat = np.arccos(np.clip(v[:, 2], -1.0, 1.0))
    az = np.mod(np.arctan2(v[:, 1], v[:, 0]), 2 * np.pi)
    n_bands = max(1, round(180.0 / bin_deg))
    band = np.minimum((colat / np.pi * n_bands).astype(int), n_bands - 1)
    hit = total = 0
    for b in range(n_bands):
        centre = (b + 0.5) * np.pi / n_bands
        n_az = max(1, round(360.0 * math.sin(centre) / bin_deg))
        cells = np.unique((az[band == b] / (2 * np.pi) * n_az).astype(int) % n_az)
        hit += cells.size
        total += n_az
    return hit / total


# --------------------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------------------
def main(argv: list[str] | None = None) -> Path:
    """``python -m imu_lab.recordings simulate --seed 1 --out data/sim_course.npz``: write the course recording."""
    ap = argparse.ArgumentParser(
        prog="python -m imu_lab.recordings simulate",
        description="Write the SIMULATED course session (ICM-20948 model).",
    )
    ap.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    ap.add_argument("--fs", type=float, default=200.0, help="IMU sample rate, Hz (default 200)")
    ap.add_argument("--out", type=Path, default=Path("data/sim_course.npz"), help="output .npz file")
    args = ap.parse_args(argv)
    rec = simulate_course(seed=args.seed, fs=args.fs)
    path = rec.save(args.out)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB): {rec!r}")
    return path


if __name__ == "__main__":
    main()
