"""The errors a real ICM-20948 board has beyond noise and a constant bias (the digital twin's "board").

Everything here feeds :mod:`imu_lab.recordings.simulate`; its output is SIMULATED.

The board model
---------------
Per sample, with ``x`` the true body rate (rad/s) or specific force (m/s^2) in the BODY frame,
``f`` the true specific force (m/s^2, body) and ``T`` the die temperature (deg C)::

    gyro:   x_in = M_g omega + G_g f + k_g (T - T_ref)
    accel:  x_in = M_a f              + k_a (T - T_ref)

and then ``y = sat(quant(x_in + b0 + b_inst + n))`` as in :mod:`simulate`. The terms:

- ``M = I + diag(s) + C``: ``s`` the per-axis **scale-factor error** (sensitivity tolerance, a
  fraction) and ``C`` the off-diagonal **cross-axis sensitivity** (the output of axis i per unit
  input on axis j; it lumps the package's misalignment to the board and the sensor's own
  non-orthogonality, as a datasheet's one row does).
- ``G_g`` (3x3, (rad/s) per (m/s^2)): the gyro's **g-sensitivity** (linear-acceleration
  sensitivity). At rest ``G_g [0, 0, g]`` is a constant that joins the bias; a tilt or a push
  changes it.
- ``k`` (3,): the **bias temperature coefficient** (ZRO / zero-g change per deg C), and ``T(t)``
  the board's **warm-up** (:func:`board_temperature`), also read by the onboard temperature
  sensor into ``rec.extras["temp"]`` (:func:`temperature_reading`).

Figures (TDK InvenSense ICM-20948 datasheet DS-000189 rev. 1.3: table 1 gyro, table 2 accel,
section 3.4 temperature sensor; where a figure is a +/- bound the board's value is drawn per
axis/entry from N(0, (bound/3)^2), clipped at the bound, from the seeded rng: the 3-sigma
reading is an assumption, as for the biases in :mod:`simulate`):

=================================  =====================  ==========================================
error                              bound                  source
=================================  =====================  ==========================================
gyro scale factor                  +/-1.5 %               DS-000189 table 1 (25 deg C)
gyro cross-axis                    +/-2 %                 the ICM-20948's accel row (table 2) and the
                                                          gyro rows of MPU-9250 (PS-MPU-9250A-01
                                                          rev 1.0) and MPU-6050 (PS-MPU-6000A-00 rev
                                                          3.4): the same figure, used for the gyro
gyro g-sensitivity                 0.1 dps/g per entry    DS-000189 gives none; MPU-6050
                                                          PS-MPU-6000A-00 rev 3.4 table 6.1,
                                                          "linear acceleration sensitivity, static"
gyro ZRO temperature coefficient   +/-0.05 dps/deg C      DS-000189 table 1 (-40 to +85 deg C)
accel scale factor                 +/-0.5 %               DS-000189 table 2 (component level)
accel cross-axis                   +/-2 %                 DS-000189 table 2
accel zero-g temperature coeff.    +/-0.80 mg/deg C       DS-000189 table 2 (0 to +85 deg C)
temperature sensor                 333.87 LSB/deg C       DS-000189 section 3.4 (0 LSB at 21 deg C)
=================================  =====================  ==========================================

Assumed (no datasheet figure): the warm-up curve, the sensor's 0.02 deg C reading noise, the
reference temperature of the biases (25 deg C, where the tables are specified). Not modelled: the
sensitivity's own change with temperature (gyro +/-3 % over -40..85 deg C, accel +/-0.026 %/deg C)
and the nonlinearity (+/-0.1 % gyro, +/-0.5 % accel).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..conventions import G
from ..validate import IMULabError

_DPS = math.pi / 180.0  # one degree per second in rad/s
_MG = 1e-3 * G  # one milli-g in m/s^2


def _bounded(shape, bound: float, rng: np.random.Generator) -> np.ndarray:
    """Values within +/-bound: N(0, (bound/3)^2), clipped at the bound (the 3-sigma reading)."""
    return np.clip(rng.standard_normal(shape) * (bound / 3.0), -bound, bound)


@dataclass(frozen=True)
class InertialErrors:
    """Bounds of one inertial sensor's board errors, SI units; ``None`` values are drawn, given ones are used.

    - ``scale_tolerance``: scale-factor error bound, fraction (0.015 = 1.5 %).
    - ``cross_axis``: cross-axis sensitivity bound, fraction, for each off-diagonal entry of C.
    - ``tempco``: bias temperature-coefficient bound, unit of the sensor per deg C.
    - ``g_sensitivity``: gyro only, (rad/s) per (m/s^2), bound of each entry of G_g.
    - ``scale`` (3,), ``cross`` (3x3, diagonal ignored), ``tempco_value`` (3,), ``g_matrix`` (3x3):
      explicit values instead of the draws.
    """

    scale_tolerance: float = 0.0
    cross_axis: float = 0.0
    tempco: float = 0.0
    g_sensitivity: float = 0.0
    scale: tuple | None = None
    cross: tuple | None = None
    tempco_value: tuple | None = None
    g_matrix: tuple | None = None

    def __post_init__(self):
        for k in ("scale_tolerance", "cross_axis", "tempco", "g_sensitivity"):
            if not getattr(self, k) >= 0:
                raise IMULabError(f"sensor error bound {k} must be >= 0; got {getattr(self, k)!r}")
        for k, shape in (("scale", (3,)), ("cross", (3, 3)), ("tempco_value", (3,)), ("g_matrix", (3, 3))):
            v = getattr(self, k)
            if v is not None and np.shape(v) != shape:
                raise IMULabError(f"sensor error {k} must have shape {shape} or be None; got {v!r}")


#: ICM-20948 gyro (DS-000189 table 1; g-sensitivity from the MPU-6050's PS-MPU-6000A-00, see the module docstring).
GYRO_ERRORS = InertialErrors(scale_tolerance=0.015, cross_axis=0.02, tempco=0.05 * _DPS,
                             g_sensitivity=0.1 * _DPS / G)
#: ICM-20948 accelerometer (DS-000189 table 2).
ACCEL_ERRORS = InertialErrors(scale_tolerance=0.005, cross_axis=0.02, tempco=0.80 * _MG)
#: No board errors at all.
NO_ERRORS = InertialErrors()


@dataclass(frozen=True)
class Warmup:
    """The board's die temperature (deg C) after power-on at t = 0, and its sensor. All ASSUMED but the LSB.

    ``T(t) = ambient + rise (1 - exp(-t / time_constant))``: a board warming from the room by
    its own and its neighbours' dissipation (the regulator, the microcontroller, a hand), a
    first-order curve. Defaults: 23 deg C, +8 deg C, 100 s (assumed, plausible for a small board).
    ``reference`` (25 deg C) is where the biases b0 are specified. The sensor reads T with
    ``noise`` (0.02 deg C rms, assumed: the datasheet gives no noise figure) quantised to
    ``lsb`` = 1 / 333.87 deg C (DS-000189 section 3.4).
    """

    ambient: float = 23.0
    rise: float = 8.0
    time_constant: float = 100.0
    reference: float = 25.0
    noise: float = 0.02
    lsb: float = 1.0 / 333.87

    def __post_init__(self):
        if not (self.time_constant > 0 and self.lsb > 0 and self.noise >= 0):
            raise IMULabError("warm-up time_constant and lsb must be positive, noise >= 0")


@dataclass(frozen=True)
class BoardErrors:
    """All the board errors of the twin: gyro, accelerometer, warm-up. ``BoardErrors()`` is the realistic board."""

    gyro: InertialErrors = GYRO_ERRORS
    accel: InertialErrors = ACCEL_ERRORS
    warmup: Warmup = field(default_factory=Warmup)

    def without(self, *names: str) -> BoardErrors:
        """The same board with some errors off: any of "scale", "cross_axis", "g_sensitivity", "temperature"."""
        bad = set(names) - set(_FIELDS)
        if bad:
            raise IMULabError(f"unknown board error(s) {sorted(bad)}; the errors are {sorted(_FIELDS)}")
        off = {}
        for n in names:
            bound, value = _FIELDS[n]
            off[bound], off[value] = 0.0, None
        return replace(self, gyro=replace(self.gyro, **off), accel=replace(self.accel, **off))


#: Each error's name -> (its bound, its explicit value) in :class:`InertialErrors`.
_FIELDS = {"scale": ("scale_tolerance", "scale"), "cross_axis": ("cross_axis", "cross"),
           "g_sensitivity": ("g_sensitivity", "g_matrix"), "temperature": ("tempco", "tempco_value")}

#: The old, ideal twin: no scale-factor error, cross-axis, g-sensitivity or temperature drift.
IDEAL = BoardErrors(gyro=NO_ERRORS, accel=NO_ERRORS)


@dataclass(frozen=True)
class Board:
    """One board's drawn errors: ``M`` (3x3), ``k`` (3,) per sensor, the gyro's ``G`` (3x3), and the warm-up."""

    M_gyr: np.ndarray
    G_gyr: np.ndarray
    k_gyr: np.ndarray
    M_acc: np.ndarray
    k_acc: np.ndarray
    warmup: Warmup


def _draw(spec: InertialErrors, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M, G, k) of one sensor; each error takes its own stream, so fixing one does not change the others."""
    r_s, r_c, r_k, r_g = rng.spawn(4)
    s = np.asarray(spec.scale, float) if spec.scale is not None else _bounded(3, spec.scale_tolerance, r_s)
    C = np.asarray(spec.cross, float) if spec.cross is not None else _bounded((3, 3), spec.cross_axis, r_c)
    k = np.asarray(spec.tempco_value, float) if spec.tempco_value is not None else _bounded(3, spec.tempco, r_k)
    Gm = np.asarray(spec.g_matrix, float) if spec.g_matrix is not None else _bounded((3, 3), spec.g_sensitivity, r_g)
    M = np.eye(3) + np.diag(s) + (C - np.diag(np.diag(C)))
    return M, Gm, k


def draw_board(errors: BoardErrors, rng: np.random.Generator) -> Board:
    """The board's errors drawn from ``rng`` (deterministic for a seed): see :class:`Board`."""
    r_gyr, r_acc = rng.spawn(2)
    M_g, G_g, k_g = _draw(errors.gyro, r_gyr)
    M_a, _, k_a = _draw(errors.accel, r_acc)
    return Board(M_g, G_g, k_g, M_a, k_a, errors.warmup)


def board_temperature(t: np.ndarray, warmup: Warmup) -> np.ndarray:
    """True die temperature (deg C) at times ``t`` (s from power-on): ``ambient + rise (1 - exp(-t / tau))``."""
    t = np.asarray(t, dtype=float)
    return warmup.ambient + warmup.rise * (1.0 - np.exp(-t / warmup.time_constant))


def temperature_reading(T: np.ndarray, warmup: Warmup, rng: np.random.Generator) -> np.ndarray:
    """The onboard sensor's reading of ``T`` (deg C): ``lsb * round((T + n) / lsb)``, n ~ N(0, noise^2)."""
    T = np.asarray(T, dtype=float)
    return warmup.lsb * np.round((T + rng.standard_normal(T.shape) * warmup.noise) / warmup.lsb)


def apply_board(truth: dict[str, np.ndarray], t: np.ndarray, board: Board) -> tuple[np.ndarray, np.ndarray]:
    """The gyro and accelerometer inputs ``x_in`` (N, 3 each) of the board model (module docstring)."""
    dT = (board_temperature(t, board.warmup) - board.warmup.reference)[:, None]
    f, w = truth["true_acc"], truth["true_gyr"]
    gyr = w @ board.M_gyr.T + f @ board.G_gyr.T + dT * board.k_gyr
    acc = f @ board.M_acc.T + dT * board.k_acc
    return gyr, acc


def polar_parts(D) -> tuple[np.ndarray, np.ndarray]:
    """``D = R P`` with R a rotation and P symmetric positive definite (the polar decomposition).

    For a soft-iron distortion D: an ellipsoid fit of the readings can find P (through S = P^-1)
    but never R, because ``|R P m| = |P m|``; R turns the calibrated field, a heading and tilt error
    that only a reference direction (or the accelerometer) can reveal.
    """
    U, sv, Vt = np.linalg.svd(np.asarray(D, dtype=float))
    R = U @ Vt
    if np.linalg.det(R) < 0:
        raise IMULabError("soft_iron has a negative determinant: it would mirror the field")
    return R, Vt.T @ np.diag(sv) @ Vt


def rotation_deg(R) -> float:
    """The angle (deg) of a rotation matrix R: ``arccos((trace R - 1) / 2)``."""
    return math.degrees(math.acos(float(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0))))


#: The symmetric part P of the twin's soft iron (eigenvalues about 0.92, 1.00, 1.10; assumed): the old twin's D.
SOFT_IRON_SYMMETRIC = ((1.08, 0.03, -0.04), (0.03, 0.93, 0.02), (-0.04, 0.02, 1.01))

#: The rotation R of the twin's soft iron D = R P, as a rotation vector in deg (2.0 deg in all; assumed).
SOFT_IRON_ROTATION_DEG = (1.0, -0.8, 1.5)


def general_soft_iron(P=SOFT_IRON_SYMMETRIC, rotvec_deg=SOFT_IRON_ROTATION_DEG) -> tuple:
    """A general (asymmetric) soft-iron matrix ``D = R P`` (rounded to 1e-5), as a tuple of rows.

    Every distortion with det D > 0 has this form (:func:`polar_parts`). A real board's is not
    symmetric: iron placed off the sensor's axes, and the magnetometer die's own misalignment to
    the accelerometer and gyro (the AK09916 is a separate die in the ICM-20948's package), add a
    rotation R. Vasconcelos, Elkaim, Silvestre, Oliveira and Cardeira, "Geometric approach to
    strapdown magnetometer calibration in sensor frame", IEEE Trans. Aerospace and Electronic
    Systems 47(2), 2011, write the calibration as a rotation, a scaling and a translation, and
    show that the rotation (the alignment) needs a reference direction: an ellipsoid fit alone
    cannot give it. ``R = exp([r]x)``, ``r = rotvec_deg`` in radians (Rodrigues' formula).
    """
    r = np.radians(np.asarray(rotvec_deg, dtype=float))
    a = float(np.linalg.norm(r))
    K = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]]) / (a if a else 1.0)
    R = np.eye(3) + math.sin(a) * K + (1.0 - math.cos(a)) * K @ K
    return tuple(tuple(float(v) for v in row) for row in np.round(R @ np.asarray(P, dtype=float), 5))
