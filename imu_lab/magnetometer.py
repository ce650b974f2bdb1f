"""Magnetometer calibration: hard iron and soft iron (lesson 05).

The model
---------
A magnetometer on a board does not read the Earth's field ``m_B`` (body frame, uT)
alone. Iron and electronics that ride with the sensor add a constant field of their
own, the **hard iron** ``h`` (uT), and bend the Earth's field, the **soft iron**, a
3x3 matrix ``D`` near the identity::

    m_raw = D m_B + h + noise                       (sensor frame, uT)

Calibration inverts it. Every calibration in this module is the pair (h, S) of::

    m_cal = S (m_raw - h)                           (S = D^-1 when the fit is exact)

applied by :func:`apply_calibration`. Since ``|m_B|`` is the same whatever the attitude
(the local field strength F), the raw readings of a body turned every way lie on an
ellipsoid centred on ``h``; ``S`` maps it back to the sphere of radius F. Both ``h`` and
``D`` ride with the sensor, so they are found from, and applied to, readings in the
sensor frame, before any tilt correction (:mod:`imu_lab.heading` also offers the
course's other order, for comparison).

Two methods
-----------
The course's min/max (:func:`calibrate_minmax`)
    Hard iron per axis ``h_i = (max m_i + min m_i) / 2``. Soft iron per axis, on the
    hard-iron corrected readings ``m_iH = m_i - h_i``::

        r = sqrt(max|m_xH|^2 + max|m_yH|^2 + max|m_zH|^2),    S = diag(r / max|m_iH|)

    With this ``r`` the calibrated readings lie on a sphere of radius r, about sqrt(3)
    times the field; pass ``field_uT`` to scale to the field instead (heading uses
    only the direction and does not care). Min/max can only undo stretching along the
    sensor's axes (a diagonal S), it reads each axis from two single samples (so one
    outlier moves it), and it needs readings near all six axis directions.
Least-squares ellipsoid fit (:func:`calibrate_ellipsoid`)
    Fits the quadric ``x^T A x + 2 u^T x + u_0 = 0`` (``A = [a_ij]`` symmetric, ``u``
    (3,) and ``u_0`` its other coefficients) to all readings under the constraint
    ``4 J - I^2 = 1`` (``I = tr A``, ``J`` the sum of A's principal 2x2 minors), which
    guarantees an ellipsoid for the near-spherical shapes of real sensors. That is the
    direct ellipsoid-specific fit of Q. Li and J. G. Griffiths, "Least squares ellipsoid
    specific fitting", Proc. Geometric Modeling and Processing 2004, IEEE, pp. 335-340,
    solved as their generalised eigenproblem.
    From the quadric: ``h = -A^-1 u``, ``(m - h)^T M (m - h) = 1`` with
    ``M = A / (h^T A h - u_0)``, and ``S = F M^(1/2)``, the symmetric square root,
    scaled to a stated field magnitude F (``field_uT``). S is a full symmetric
    matrix: it undoes stretching along any directions. (A rotation of the frame cannot
    be seen from field magnitudes alone; the symmetric S is the choice that adds none.)
    Readings far off the fitted ellipsoid are dropped and the fit repeated
    (``reject_outliers``).

How well the readings cover the sphere, and how round they are after calibrating: :mod:`imu_lab.coverage`.

Use only the magnetometer's own samples of a sample-and-hold recording
(:func:`imu_lab.recordings.timing.distinct_indices`).

Units: uT in, uT out; angles in rad. The calibrations warn
(:class:`~imu_lab.validate.UnitWarning`) when the mean ``|m|`` is outside about 10 to
200 uT (:data:`PLAUSIBLE_UT`), naming the unit or the sensor the readings look like
(gauss, m/s^2 from the accelerometer, rad/s from the gyro); :func:`dip_angle` warns
when an angle beyond 2 pi looks like degrees.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize

from .coverage import DisturbanceWarning, _mag, _unit_check, check_coverage, describe_spans, disturbed_spans
from .coverage import field_states as _field_states
from .validate import IMULabError, finite, numbers, positive, vectors


@dataclass(frozen=True, eq=False)
class Calibration:
    """A magnetometer calibration ``m_cal = S (m_raw - h)``.

    ``h`` (3,) uT, ``S`` (3, 3); ``method`` names how it was found; ``frame`` is the
    frame of the readings it applies to ("sensor", or "horizon" for the course's
    order of :func:`imu_lab.heading.calibrate_course_order`); ``field_uT`` the field
    magnitude it scales to (None when the method sets its own scale);
    ``n_samples`` readings used, ``n_rejected`` dropped as outliers; ``disturbed`` the time
    spans ``(t0, t1, off)`` left out because the field changed there.
    """

    h: np.ndarray
    S: np.ndarray
    method: str
    frame: str = "sensor"
    field_uT: float | None = None
    n_samples: int = 0
    n_rejected: int = 0
    coverage: float | None = field(default=None, compare=False)
    disturbed: tuple = field(default=(), compare=False)
    reference: str = field(default="", compare=False)  # which field state the fit is of (field_states' how)

    def apply(self, m) -> np.ndarray:
        """``S (m - h)`` for readings (3,) or (N, 3); see :func:`apply_calibration`."""
        return apply_calibration(m, self)


#: The course's soft-iron scale refuses an axis whose spread is under this fraction of the largest axis's: a real
#: soft iron stretches an axis by tens of %, so a smaller spread means the readings missed that axis's directions.
MIN_AXIS_SPREAD = 0.2


def _field(field_uT) -> float | None:
    return None if field_uT is None else positive(field_uT, "field_uT", "the field magnitude in uT")


# --------------------------------------------------------------------------------------
# Applying and distorting
# --------------------------------------------------------------------------------------
def apply_calibration(m, cal: Calibration) -> np.ndarray:
    """Calibrated readings ``m_cal = S (m - h)``, shape like ``m`` ((3,) or (N, 3)), uT.

    The readings must be in ``cal.frame`` (the sensor frame for every calibration of
    this module).
    """
    a, single = vectors(m, "mag")
    finite(a, "mag")
    out = (a - np.asarray(cal.h, float)) @ np.asarray(cal.S, float).T
    return out[0] if single else out


def distort(m_true, h=(0.0, 0.0, 0.0), D=None) -> np.ndarray:
    """What a distorted magnetometer reads: ``m_raw = D m_true + h`` (no noise), uT.

    ``m_true`` (N, 3) the field in the sensor frame; ``h`` (3,) the hard iron; ``D``
    (3, 3) the soft iron (identity if None). The inverse of :func:`apply_calibration`
    with ``S = D^-1``.
    """
    a, single = vectors(m_true, "m_true")
    D = np.eye(3) if D is None else finite(numbers(D, "D"), "D")
    if D.shape != (3, 3):
        raise IMULabError(f"the soft-iron matrix D must be 3x3; got shape {D.shape}")
    h = numbers(h, "h")
    if h.shape != (3,):
        raise IMULabError(f"the hard iron h must have 3 values (uT, one per axis); got shape {h.shape}")
    out = a @ D.T + h
    return out[0] if single else out


# --------------------------------------------------------------------------------------
# Min/max (the course's method)
# --------------------------------------------------------------------------------------
def hard_iron_minmax(m) -> np.ndarray:
    """The course's hard-iron offset, ``h_i = (max m_i + min m_i) / 2`` per axis (uT), shape (3,)."""
    a = _mag(m, min_rows=2)
    return 0.5 * (a.max(axis=0) + a.min(axis=0))


def soft_iron_course(m, h, field_uT: float | None = None) -> np.ndarray:
    """The course's per-axis soft-iron scaling, a diagonal (3, 3) matrix.

    On the hard-iron corrected readings ``m_iH = m_i - h_i``::

        S_ii = r / max|m_iH|,   r = sqrt(max|m_xH|^2 + max|m_yH|^2 + max|m_zH|^2)

    or ``r = field_uT`` when given (then the calibrated readings have about the field's
    magnitude; with the course's r they have about sqrt(3) times it). Refuses an axis whose
    ``max|m_iH|`` is under :data:`MIN_AXIS_SPREAD` of the largest: the readings hardly vary along
    it (a turn about that axis only), so its scale would be the noise's.
    """
    a = _mag(m, min_rows=2, what="the soft-iron scale") - np.asarray(h, float)
    field_uT = _field(field_uT)
    peak = np.abs(a).max(axis=0)
    if np.any((peak == 0) | (peak < MIN_AXIS_SPREAD * peak.max())):
        i, j = int(np.argmin(peak)), int(np.argmax(peak))
        raise IMULabError(
            f"the hard-iron corrected readings hardly vary along axis {'xyz'[i]}: they reach {peak[i]:.3g} uT from the "
            f"centre there, against {peak[j]:.3g} uT along {'xyz'[j]} (under {MIN_AXIS_SPREAD:.0%} of it), as in a "
            "turn about that axis only. An axis with no spread cannot be scaled (its S would scale the noise): sweep "
            "every way (a figure-8), or leave the soft iron out (soft=False)")
    r = float(np.sqrt(np.sum(peak**2))) if field_uT is None else float(field_uT)
    return np.diag(r / peak)


def calibrate_minmax(m, soft: bool = True, field_uT: float | None = None, check: str = "warn") -> Calibration:
    """The course's calibration: min/max hard iron and (if ``soft``) per-axis soft iron.

    ``m`` (N, 3) raw readings in the sensor frame, uT, covering the sphere (distinct
    samples only; see :func:`distinct_indices`). ``soft=False`` gives ``S = I``.
    ``check``: what to do when :func:`coverage` is too poor for min/max ("warn",
    "raise" or "off"; see :data:`COVERAGE_LIMITS`).
    """
    a = _mag(m, min_rows=6, what="calibrate_minmax")
    _unit_check(a)
    field_uT = _field(field_uT)
    cov = check_coverage(a, "minmax", action=check)
    h = hard_iron_minmax(a)
    S = soft_iron_course(a, h, field_uT) if soft else np.eye(3)
    return Calibration(h=h, S=S, method="min/max" + (" + per-axis scale" if soft else ""),
                       field_uT=field_uT if soft else None, n_samples=a.shape[0], coverage=cov.fraction)


# --------------------------------------------------------------------------------------
# Ellipsoid fit
# --------------------------------------------------------------------------------------
# The constraint 4J - I^2 = v1^T C1 v1 for v1 = [a11, a22, a33, a23, a13, a12] (k = 4 in Li & Griffiths).
_C1 = np.array([
    [-1.0, 1.0, 1.0, 0.0, 0.0, 0.0],
    [1.0, -1.0, 1.0, 0.0, 0.0, 0.0],
    [1.0, 1.0, -1.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, -4.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0, -4.0, 0.0],
    [0.0, 0.0, 0.0, 0.0, 0.0, -4.0],
])


def _quadric(v: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Centre and ``M`` of the quadric with coefficients ``v`` (the order of the design matrix), if an ellipsoid."""
    a11, a22, a33, a23, a13, a12, u1, u2, u3, u0 = v
    A = np.array([[a11, a12, a13], [a12, a22, a23], [a13, a23, a33]])
    try:
        c = -np.linalg.solve(A, np.array([u1, u2, u3]))
    except np.linalg.LinAlgError:
        return None
    k = float(c @ A @ c - u0)
    if k == 0 or not np.isfinite(k):
        return None
    M = A / k
    return (c, M) if np.all(np.linalg.eigvalsh(M) > 0) else None


def _li_griffiths(design: np.ndarray) -> np.ndarray:
    """The quadric's coefficients under Li & Griffiths' constraint ``4J - I^2 = 1`` (an ellipsoid whenever
    its shortest axis is at least half its longest)."""
    scatter = design.T @ design
    s11, s12, s22 = scatter[:6, :6], scatter[:6, 6:], scatter[6:, 6:]
    t = -np.linalg.solve(s22, s12.T)
    eigval, eigvec = np.linalg.eig(np.linalg.solve(_C1, s11 + s12 @ t))
    v1 = np.real(eigvec[:, int(np.argmax(np.real(eigval)))])
    return np.concatenate([v1, t @ v1])


def _symmetric(p: np.ndarray) -> np.ndarray:
    return np.array([[p[0], p[3], p[4]], [p[3], p[1], p[5]], [p[4], p[5], p[2]]])


def fit_ellipsoid(m) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares ellipsoid through points ``m`` (N, 3): centre ``h`` (3,) and ``M`` (3, 3).

    The fitted surface is ``(m - h)^T M (m - h) = 1`` with M symmetric positive definite. Two steps:

    1. **Algebraic start.** The quadric
       ``a11 x^2 + a22 y^2 + a33 z^2 + 2 a23 yz + 2 a13 xz + 2 a12 xy + 2 u1 x + 2 u2 y + 2 u3 z + u0 = 0``,
       that is ``x^T A x + 2 u^T x + u0 = 0``, with the coefficient vector
       ``v = [a11, a22, a33, a23, a13, a12, u1, u2, u3, u0]`` (``|v| = 1``) that minimises the
       algebraic residual ``|X v|^2`` (``X`` the design matrix, one row per reading): the
       right singular vector of X with the smallest singular value. Points on any ellipsoid
       give it exactly. Then ``h = -A^-1 u`` and ``M = A / (h^T A h - u0)``. Where noise or
       poor coverage make that quadric something other than an ellipsoid, the start is
       Li & Griffiths' fit instead (Q. Li and J. G. Griffiths, "Least squares ellipsoid
       specific fitting", Proc. Geometric Modeling and Processing 2004, pp. 335-340): the
       same residual under ``4J - I^2 = 1`` (``I = tr A``, ``J`` the sum of A's principal 2x2
       minors), always an ellipsoid but biased once its shortest axis is under half its
       longest, which is why it is only the fallback start.
    2. **Geometric refinement.** The symmetric ``R = M^(1/2)`` and ``h`` that minimise
       ``sum_i (|R (m_i - h)| - 1)^2``, the misfit of the calibrated magnitudes themselves
       (scipy's ``least_squares``, Levenberg-Marquardt, from the start above).

    The points are centred and scaled first, for conditioning. Needs at least 10 points
    that are not on one plane or conic.
    """
    a = _mag(m, "points", min_rows=10, what="an ellipsoid fit")
    mu = a.mean(axis=0)
    s = float(np.sqrt(np.mean(np.sum((a - mu) ** 2, axis=1))))
    if s == 0:
        raise IMULabError("all readings are the same point; no ellipsoid can be fitted")
    xyz = (a - mu) / s
    x, y, z = xyz.T
    design = np.column_stack([x * x, y * y, z * z, 2 * y * z, 2 * x * z, 2 * x * y,
                              2 * x, 2 * y, 2 * z, np.ones_like(x)])
    if np.linalg.cond(design[:, 6:].T @ design[:, 6:]) > 1e12:
        raise IMULabError("the readings lie on a plane (or nearly); an ellipsoid cannot be fitted to them")
    start = _quadric(np.linalg.svd(design, full_matrices=False)[2][-1]) or _quadric(_li_griffiths(design))
    if start is None:
        raise IMULabError("the fitted quadric is not an ellipsoid (the readings cover too little of the sphere, "
                          "or are too noisy); record a wider sweep")
    c0, M0 = start
    R0 = _sqrtm_spd(M0)

    def misfit(p):
        return np.linalg.norm((xyz - p[6:]) @ _symmetric(p[:6]), axis=1) - 1.0

    def slopes(p):  # d|R y|/dp with y = x - c: (z^T E_k y) / |z| for R's entries, -R z / |z| for c (z = R y)
        R = _symmetric(p[:6])
        y = xyz - p[6:]
        z = y @ R
        n = np.linalg.norm(z, axis=1, keepdims=True)
        zy = z[:, [0, 1, 2, 0, 0, 1]] * y[:, [0, 1, 2, 1, 2, 2]]
        zy[:, 3:] += z[:, [1, 2, 2]] * y[:, [0, 0, 1]]
        return np.hstack([zy, -(z @ R)]) / n

    p0 = np.concatenate([R0[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]], c0])
    sol = optimize.least_squares(misfit, p0, jac=slopes, method="lm", xtol=1e-10, ftol=1e-10, max_nfev=50)
    R, c = _symmetric(sol.x[:6]), sol.x[6:]
    M = R @ R
    if not (sol.success and np.all(np.linalg.eigvalsh(M) > 0)):
        c, M = c0, M0  # the refinement failed: keep the algebraic ellipsoid
    return mu + s * c, M / s**2


def _sqrtm_spd(M: np.ndarray) -> np.ndarray:
    lam, V = np.linalg.eigh(M)
    return (V * np.sqrt(lam)) @ V.T


def soft_iron_from_ellipsoid(M, field_uT: float | None = None) -> np.ndarray:
    """The symmetric correction ``S = F M^(1/2)`` that maps ``(m - h)^T M (m - h) = 1`` onto the sphere of radius F.

    ``F = field_uT``; if None, the radius of the sphere with the ellipsoid's volume,
    ``(det M)^(-1/6)`` (the product of the semi-axes, to the power 1/3).
    """
    M = np.asarray(M, float)
    F = float(np.linalg.det(M) ** (-1 / 6)) if field_uT is None else _field(field_uT)
    return F * _sqrtm_spd(M)


def calibrate_ellipsoid(
    m, field_uT: float | None = None, reject_outliers: bool = True, n_sigma: float = 5.0, check: str = "warn",
    t=None, anchor=None,
) -> Calibration:
    """Hard iron and full symmetric soft iron from a least-squares ellipsoid fit (:func:`fit_ellipsoid`).

    ``m`` (N, 3) raw readings in the sensor frame, uT (distinct samples only). ``field_uT``: the field magnitude F the
    calibrated readings should have (for example the World Magnetic Model's total intensity where you are); None keeps
    the ellipsoid's own mean radius. ``reject_outliers``: drop readings whose radius after calibration is more than
    ``n_sigma`` robust standard deviations (1.4826 x median absolute deviation) from the median, and fit again (up to
    5 rounds). ``check``: what to do when :func:`coverage` is too poor for a fit.

    One calibration holds only while the field around the sensor stays the same. With the readings' times ``t`` (s),
    spans whose calibrated ``|m|`` departs from the rest's (:func:`imu_lab.coverage.disturbed_spans`: a magnet brought
    near, an office desk) are left out of the fit, named in a :class:`~imu_lab.coverage.DisturbanceWarning` and kept
    in ``Calibration.disturbed``. Without ``t``, dropping more than 5 % of the readings as outliers warns the same
    way, since that is what a second distortion looks like. Where the hard iron changed
    (:func:`imu_lab.coverage.field_states`), the fit starts from one state's readings: that of ``anchor`` (raw
    readings held still, e.g. a rest before the sweep) if it tells, else the commoner one.
    """
    a = _mag(m, min_rows=10, what="calibrate_ellipsoid")
    _unit_check(a)
    field_uT = _field(field_uT)
    n_sigma = positive(n_sigma, "n_sigma", "robust standard deviations")
    cov = check_coverage(a, "ellipsoid", action=check)
    spans, inside, how, other = [], np.ones(a.shape[0], dtype=bool), "one", None
    if t is not None:
        t = numbers(t, "t")
        inside, how, other = _field_states(t, a, anchor) if t.shape == (a.shape[0],) else (inside, how, other)
    (h, S), keep = _fit_rejecting(a, inside, field_uT, reject_outliers, n_sigma)
    for _ in range(5 if t is not None else 0):  # fit on what stays calm, until the disturbed spans settle
        ref = None if how == "one" else float(np.median(np.linalg.norm((a[keep] - h) @ S.T, axis=1)))
        spans = disturbed_spans(t, (a - h) @ S.T, ref=ref, also=other)
        calm = np.ones(a.shape[0], dtype=bool)
        for t0, t1, _ in spans:
            calm &= (t < t0) | (t > t1)
        if calm.sum() < 10:
            raise IMULabError(f"the field changed during nearly the whole recording ({describe_spans(spans)}); no "
                              "stretch is left to calibrate on: record the sweep again away from magnets and iron")
        if np.array_equal(calm, inside):
            break
        inside = calm
        (h, S), keep = _fit_rejecting(a, inside, field_uT, reject_outliers, n_sigma)
    n_off = int(inside.sum() - keep.sum())
    if spans:
        most = {"one": "", "most": "most readings saw", "anchor": "the steady start had" if anchor is None else
                "anchor= had"}[how]
        most = f" (against the field {most}; which is the sensor's own the readings alone cannot tell)" * bool(most)
        warnings.warn(f"the readings do not fit one calibration: in {describe_spans(spans)} their calibrated |m| "
                      f"or their hard iron departs from the rest's{most} (a magnet or iron came near the sensor). The "
                      "fit leaves those spans out; cut them from the recording, or record again away from them",
                      DisturbanceWarning, stacklevel=2)
    elif t is None and n_off > 0.05 * a.shape[0]:
        warnings.warn(f"{n_off} of {a.shape[0]} readings ({100 * n_off / a.shape[0]:.0f} %) lie off the fitted "
                      "ellipsoid and were dropped: more than one distortion (a magnet brought near for a while?). "
                      "Pass t=, the readings' times, to find the spans", DisturbanceWarning, stacklevel=2)
    return Calibration(h=h, S=S, method="ellipsoid fit", field_uT=field_uT, n_samples=int(keep.sum()),
                       n_rejected=n_off, coverage=cov.fraction, disturbed=tuple(spans), reference=how)


def _fit_rejecting(a: np.ndarray, inside: np.ndarray, field_uT, reject_outliers: bool, n_sigma: float):
    """``((h, S), used)``: the ellipsoid of ``a[inside]``, fitted again without its outliers (up to 5 rounds)."""
    keep = inside.copy()
    for _ in range(5 if reject_outliers else 1):
        h, M = fit_ellipsoid(a[keep])
        S = soft_iron_from_ellipsoid(M, field_uT)
        if not reject_outliers:
            break
        r = np.linalg.norm((a - h) @ S.T, axis=1)
        med = np.median(r[keep])
        sigma = 1.4826 * np.median(np.abs(r[keep] - med))
        new = inside & (np.abs(r - med) <= max(n_sigma * sigma, 1e-9 * med))
        if np.array_equal(new, keep) or new.sum() < 10:
            break
        keep = new
    return (h, S), keep
