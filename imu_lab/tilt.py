"""Roll and pitch from gravity (lesson 01).

At rest the accelerometer measures only the reaction to gravity. In the body
frame that is the world vector ``[0, 0, g]`` rotated by the inverse attitude::

    a_B = R^T [0, 0, g]

Rotating about the vertical (yaw) leaves ``[0, 0, g]`` unchanged, so **yaw cannot
be read from the accelerometer**; only roll ``phi`` and pitch ``theta`` can.

Two inverses are given, and they assume different rotation orders:

``tilt_course``
    The course's formulas, as printed::

        theta = atan(-a_x / a_z)
        phi   = atan(a_y / (-a_x sin theta + a_z cos theta))

    The derivation removes pitch first and reads roll from the de-pitched
    vector. That is the exact inverse for the order ``R = Rx(phi) Ry(theta)``,
    for which ``a_B = g [-sin theta cos phi, sin phi, cos theta cos phi]``.
    ``atan`` cannot tell quadrants apart: it fails past 90 deg and upside down.

``tilt_exact``
    The exact inverse for the course's printed matrix ``R = Ry(theta) Rx(phi)``
    (the aerospace Z-Y-X order used everywhere in this package), for which
    ``a_B = g [-sin theta, sin phi cos theta, cos phi cos theta]``::

        theta = atan2(-a_x, sqrt(a_y^2 + a_z^2))
        phi   = atan2(a_y, a_z)

    Exact for every attitude except gimbal lock (theta = +/-90 deg, where
    ``a_y = a_z = 0`` and roll is undefined).

Both take ``acc`` of shape (3,) or (N, 3) in any unit (only the direction
matters) and return ``(phi, theta)`` in rad. Both hold only while the body is not
accelerating: a linear acceleration adds to gravity and tilts the estimate.

The lever arm (notebook 01b)
----------------------------
An accelerometer mounted at ``r`` (m, body axes) from a point O of the same rigid body
(the rotation centre, or where a reference IMU sits) reads, in body axes::

    f_P = f_O + alpha x r + w x (w x r)            (m/s^2)

with ``w`` the body rate (rad/s, body axes, what the gyro reads) and ``alpha = dw/dt``
(rad/s^2; the same in body and world axes, since ``w x w = 0``). ``alpha x r`` is the
tangential acceleration; ``w x (w x r) = (w . r) w - |w|^2 r`` the centripetal one, of size
``|w|^2 d`` towards the rotation axis through O (``d`` the distance of P from that axis).
Gravity is the same at both points, so it cancels. :func:`lever_arm_acceleration` computes
the two terms, :func:`remove_lever_arm` subtracts them with ``w`` from the gyro and
``alpha`` from its filtered derivative (lesson 04's filter), and :func:`angle_between`
measures the tilt error one reading has against another (rad).
"""

from __future__ import annotations

import numpy as np

from . import filters
from .conventions import G, wrap_angle
from .rotations import Rx, Ry, euler_to_matrix, quat_conj, quat_rotate
from .validate import IMULabError, broadcast, finite, no_zero_rows, numbers, positive, radians, vectors


def _acc(acc):
    """``acc`` as checked (N, 3) readings, and whether it was one: numbers, (N, 3), finite.

    Zero-length readings are refused where the angles are computed (:func:`_exact`), from
    what that computes anyway, instead of in a pass of their own.
    """
    a, single = vectors(acc, "acc")
    finite(a, "acc")
    return a, single


def _no_zero_rows(a, zero) -> None:
    """Refuse zero-length readings, given a mask ``zero`` that holds them (and maybe others): the message names them."""
    if zero.any():
        no_zero_rows(a, "acc", "acceleration vector")


def _out(phi, theta, single):
    return (float(phi[0]), float(theta[0])) if single else (phi, theta)


def tilt_course(acc):
    """Roll and pitch (rad) by the course's formulas (exact for ``R = Rx(phi) Ry(theta)``).

    ``theta = atan(-a_x / a_z)``, ``phi = atan(a_y / (-a_x sin theta + a_z cos theta))``.

    Valid for a nearly stationary body at small attitude; both angles stay in
    (-90, 90) deg whatever the attitude, so an upside-down sensor (a_z < 0) gives
    a wrong answer without complaint. ``a_z = 0`` exactly is refused.
    """
    a, single = _acc(acc)
    ax, ay, az = a.T
    if np.any(az == 0):
        _no_zero_rows(a, az == 0)  # a zero-length reading has a_z = 0 too: name it as such first
        raise IMULabError(
            "tilt_course divides by a_z, which is exactly 0 in "
            f"{int(np.sum(az == 0))} sample(s) (pitch or roll at 90 deg); use tilt_exact"
        )
    theta = np.arctan(-ax / az)
    den = -ax * np.sin(theta) + az * np.cos(theta)
    phi = np.arctan(ay / den)
    return _out(phi, theta, single)


def tilt_exact(acc):
    """Roll and pitch (rad), the exact inverse for the Z-Y-X order ``R = Ry(theta) Rx(phi)``.

    ``theta = atan2(-a_x, sqrt(a_y^2 + a_z^2))`` in [-90, 90] deg,
    ``phi = atan2(a_y, a_z)`` in (-180, 180] deg, so upside down works too.
    """
    a, single = _acc(acc)
    phi, theta = _exact(a)
    return _out(phi, theta, single)


def _exact(a: np.ndarray, out: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`tilt_exact` of readings already checked (finite, (N, 3)): for the package's own callers.

    ``out`` (2, N), if given, receives ``phi`` and ``theta`` as its rows.
    """
    ax, ay, az = a.T
    phi, theta = (None, None) if out is None else out
    h = np.hypot(ay, az, out=theta)
    if not h.all():  # a_y = a_z = 0: gimbal lock, or a zero-length reading (refused)
        _no_zero_rows(a, (h == 0) & (ax == 0))
    return np.arctan2(ay, az, out=phi), np.arctan2(-ax, h, out=h)


def gravity_in_body(phi, theta, psi=0.0, g: float = G, order: str = "zyx"):
    """What a resting accelerometer reads, ``a_B = R^T [0, 0, g]`` (m/s^2), shape (..., 3).

    ``order="zyx"`` uses ``R = Rz(psi) Ry(theta) Rx(phi)`` (the package's convention,
    the course's printed matrix); ``order="xy"`` uses ``R = Rx(phi) Ry(theta)``, the
    order the course's formulas invert (yaw ignored). The result does not depend on
    ``psi`` for ``"zyx"``: that is why yaw is unobservable from gravity. Angles beyond a
    full turn look like degrees and give a :class:`~imu_lab.validate.UnitWarning`. NaN or inf
    angles, and a ``g`` that is not a positive number, are refused.
    """
    if order not in ("zyx", "xy"):
        raise IMULabError(f"order must be 'zyx' or 'xy'; got {order!r}")
    angles = dict(phi=phi, theta=theta, psi=psi) if order == "zyx" else dict(phi=phi, theta=theta)
    for name, a in zip(angles, broadcast(**angles), strict=True):
        angles[name] = finite(a, name)
    if order == "xy":
        finite(numbers(psi, "psi"), "psi")  # ignored by "xy", but NaN is a mistake there too
    g = positive(g, "g", "m/s^2", "Only the direction matters to the tilt: pass g=1 for unit vectors")
    phi, theta = angles["phi"], angles["theta"]
    radians(phi, "phi")
    radians(theta, "theta")
    R = euler_to_matrix(phi, theta, angles["psi"]) if order == "zyx" else Rx(phi) @ Ry(theta)
    up = np.array([0.0, 0.0, g])
    return np.einsum("...ji,j->...i", R, up)


def course_form_error(phi, theta):
    """How far the course formulas are from the truth for a body at (phi, theta) (rad).

    The body's gravity reading is made with the package's Z-Y-X convention; the
    course formulas are applied to it. Returns ``(err_phi, err_theta)`` in rad,
    estimate minus truth, with the shape of the broadcast inputs.
    """
    a = gravity_in_body(phi, theta)
    shape = a.shape[:-1]
    est_phi, est_theta = tilt_course(a.reshape(-1, 3))
    return (
        wrap_angle(np.asarray(est_phi) - np.broadcast_to(phi, shape).ravel()).reshape(shape),
        wrap_angle(np.asarray(est_theta) - np.broadcast_to(theta, shape).ravel()).reshape(shape),
    )


def tilt_error(up, ref_quat) -> np.ndarray:
    """Angle (rad, 0 to pi) between an estimated vertical and the true one, per sample.

    ``up`` (N, 3), in the body frame and of any length: the accelerometer reading itself (whose
    direction is the exact form's estimate) or ``gravity_in_body(phi, theta)`` of estimated angles.
    ``ref_quat`` (N, 4) is the true attitude (body -> world); the true vertical in the body is
    ``q* [0, 0, 1] q``. Unlike differences of roll and pitch, this error is defined at every
    attitude (roll is not at pitch +/-90 deg) and never exceeds 180 deg. NaN where ``ref_quat`` is.
    """
    a, _ = vectors(up, "up")
    q = np.asarray(ref_quat, dtype=float)
    if q.shape != (a.shape[0], 4):
        raise IMULabError(f"ref_quat must have shape ({a.shape[0]}, 4), one quaternion per reading; got {q.shape}")
    ok = np.all(np.isfinite(q), axis=1)
    true_up = np.full(a.shape, np.nan)
    true_up[ok] = quat_rotate(quat_conj(q[ok]), [0.0, 0.0, 1.0])
    cos = np.sum(a * true_up, axis=1) / np.linalg.norm(a, axis=1)
    return np.arccos(np.clip(cos, -1.0, 1.0))


def course_form_valid_up_to(tol: float, max_angle: float = np.radians(90), n: int = 361) -> float:
    """The largest angle A (rad) such that the course formulas stay within ``tol`` (rad)
    of the truth for every |phi|, |theta| <= A (Z-Y-X convention).

    Computed on an (n x n) grid, so the answer is good to about ``2 max_angle / (n - 1)``.
    """
    g = np.linspace(-max_angle, max_angle, n)
    P, T = np.meshgrid(g, g)
    ep, et = course_form_error(P, T)
    worst = np.maximum(np.abs(ep), np.abs(et))
    box = np.maximum(np.abs(P), np.abs(T))
    bad = box[worst > tol]
    if not bad.size:
        return float(max_angle)
    levels = np.abs(g)
    return float(levels[levels < bad.min()].max())


def lever_arm_acceleration(w, alpha, r) -> np.ndarray:
    """The extra specific force (m/s^2, body axes) at ``r`` from O: ``alpha x r + w x (w x r)``.

    ``w`` (rad/s) and ``alpha`` (rad/s^2) are (3,) or (N, 3), body axes; ``r`` (m) is (3,), fixed
    in the body. Returns the shape of the broadcast ``w``/``alpha`` rows. A spin at constant rate
    ``w`` about z with ``r = [d, 0, 0]`` gives ``[-w^2 d, 0, 0]``: ``w^2 d`` towards the centre.
    """
    w_, one = vectors(w, "w")
    a_, one_a = vectors(alpha, "alpha")
    r_, _ = vectors(r, "r")
    if r_.shape[0] != 1:
        raise IMULabError(f"r must be one position (3,) in m, fixed in the body; got shape {np.shape(r)}")
    if w_.shape[0] != a_.shape[0] and 1 not in (w_.shape[0], a_.shape[0]):
        raise IMULabError(f"w and alpha must have the same number of rows; got {w_.shape[0]} and {a_.shape[0]}")
    for x, name in ((w_, "w"), (a_, "alpha"), (r_, "r")):
        finite(x, name)
    out = np.cross(a_, r_) + np.cross(w_, np.cross(w_, r_))
    return out[0] if one and one_a else out


def remove_lever_arm(acc, gyr, fs: float, r, wn: float = 80.0, causal: bool = False) -> np.ndarray:
    """An off-centre accelerometer's readings ``acc`` (N, 3) as if taken at O (m/s^2, body axes).

    Subtracts :func:`lever_arm_acceleration` with ``w`` the gyro ``gyr`` (N, 3, rad/s, sampled at
    ``fs`` Hz) and ``alpha`` its derivative through the course's filter ``H`` of natural frequency
    ``wn`` (rad/s). ``causal=False`` (a recording, processed afterwards): ``H`` applied forwards and
    backwards (zero phase, no delay), then central differences. ``causal=True`` (in real time): the
    band-limited differentiator ``s H(s)`` of lesson 04, which lags by about ``2 / wn`` s.
    ``r`` (m) must be known: measured on the mount. What is left comes from the gyro's errors
    against the true rate and from the filter's smoothing (and delay, if causal).
    """
    a, _ = vectors(acc, "acc")
    w, _ = vectors(gyr, "gyr")
    if a.shape != w.shape:
        raise IMULabError(f"acc and gyr must have the same shape (N, 3); got {a.shape} and {w.shape}")
    if causal:
        alpha = filters.filtered_derivative(w, fs, wn)
    else:
        smooth = filters.apply_zero_phase_acausal(filters.discretize(filters.lowpass(wn), fs), w)
        alpha = filters.finite_difference(smooth, fs, kind="central")
    return a - lever_arm_acceleration(w, alpha, r)


def angle_between(a, b) -> np.ndarray:
    """Angle (rad, 0 to pi) between the verticals two readings give, row by row: ``a``, ``b`` (N, 3) or (3,).

    This is the tilt error of one estimate against the other, whatever the unit of the readings.
    """
    a_, one = vectors(a, "a")
    b_, _ = vectors(b, "b")
    cos = np.sum(a_ * b_, axis=1) / (np.linalg.norm(a_, axis=1) * np.linalg.norm(b_, axis=1))
    out = np.arccos(np.clip(cos, -1.0, 1.0))
    return float(out[0]) if one else out
