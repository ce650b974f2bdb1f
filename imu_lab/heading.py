"""Heading from the magnetometer: tilt correction, yaw, and heading relative to the start (lesson 06).

Convention (:mod:`imu_lab.conventions`): world NWU (x magnetic north, y west, z up),
body -> world ``R = Rz(psi) Ry(theta) Rx(phi)``, yaw ``psi`` positive when the nose
turns to the left (towards west), seen from above. A compass heading (clockwise from
north) is ``-psi``.

Tilt correction
---------------
Calibrated readings ``m_B`` (body frame, :mod:`imu_lab.magnetometer`) are turned into
the horizon frame (the world frame turned to the body's heading) with the roll and
pitch::

    m_H = Ry(theta) Rx(phi) m_B

Yaw
---
The world field is ``m_I = [F_h, 0, -F_v]`` (horizontal and vertical intensity; the
field points north and, in the northern hemisphere, down). Since ``m_I = Rz(psi) m_H``::

    m_H = Rz(psi)^T m_I = [F_h cos psi, -F_h sin psi, -F_v]

so, with atan2 (which knows the quadrant) and the result wrapped to (-pi, pi]::

    psi = atan2(-m_Hy, m_Hx)

The minus sign comes with any right-handed frame whose yaw turns about its own z axis:
with x forward and z down (NED) the formula is the same, ``atan2(-m_y, m_x)``, but there
psi grows to the right (clockwise from above) and here to the left. Test it with known
rotations whenever data comes from elsewhere. For a level body ``m_H = m_B``: a body
facing west (psi = +90 deg) has the field on its right, ``m_By = -F_h``.

Heading relative to the start
-----------------------------
``psi_rel = wrap(psi - psi_0)``, with ``psi_0`` the *circular* mean of the heading
over the opening stationary seconds::

    psi_0 = atan2(mean(sin psi), mean(cos psi))

(the arithmetic mean of headings near +/-180 deg is near 0, the opposite direction).

Order
-----
Hard and soft iron ride with the sensor, so they are removed in the sensor frame,
before tilt correction (:func:`heading_from_body` on calibrated readings). The course
writes the offsets on tilt-corrected readings instead; :func:`calibrate_course_order`
and :func:`heading_course_order` do that, so that the two can be compared on data.

Angles in rad; fields in uT.
"""

from __future__ import annotations

import numpy as np

from .conventions import wrap_angle
from .magnetometer import Calibration, apply_calibration, hard_iron_minmax, soft_iron_course
from .rotations import Rx, Ry
from .validate import IMULabError, broadcast, finite, numbers, per_reading, positive, radians, vectors


def _dip(dip) -> None:
    radians(dip, "dip", np.pi / 2, "pi/2 rad (a field straight down)")


def _tilt_matrix(phi, theta) -> np.ndarray:
    return Ry(np.asarray(theta, float)) @ Rx(np.asarray(phi, float))


def tilt_correct(m, phi, theta) -> np.ndarray:
    """Readings turned into the horizon frame, ``m_H = Ry(theta) Rx(phi) m_B``.

    ``m`` (3,) or (N, 3) in the body frame; ``phi``, ``theta`` (rad) scalars or (N,);
    the result has the broadcast shape, (3,) or (N, 3).
    """
    a, single = vectors(m, "mag")
    finite(a, "mag")
    phi, theta = per_reading(None if single else a.shape[0], phi=phi, theta=theta)
    radians(phi, "phi")
    radians(theta, "theta")
    # one reading keeps its shape (3,), so that it broadcasts against (N,) angles too
    return _turn(a[0] if single else a, phi, theta)


def _turn(a, phi, theta) -> np.ndarray:
    return np.einsum("...ij,...j->...i", _tilt_matrix(phi, theta), a)


def heading(m_H) -> np.ndarray | float:
    """Yaw (rad, in (-pi, pi]) from horizon-frame readings: ``psi = atan2(-m_Hy, m_Hx)``.

    For a level body the body-frame reading can be passed directly (``m_H = m_B``).
    """
    a, single = vectors(m_H, "m_H")
    finite(a, "m_H")
    if np.any((a[:, 0] == 0) & (a[:, 1] == 0)):
        raise IMULabError("a reading has no horizontal component (m_Hx = m_Hy = 0): its heading is undefined")
    psi = wrap_angle(np.arctan2(-a[:, 1], a[:, 0]))
    return float(psi[0]) if single else psi


def heading_from_body(m_cal, phi, theta) -> np.ndarray | float:
    """Tilt-compensated yaw (rad) from calibrated body-frame readings and the roll and pitch (rad)."""
    return heading(tilt_correct(m_cal, phi, theta))


def heading_uncompensated(m_cal) -> np.ndarray | float:
    """Yaw (rad) read as if the body were level, ``atan2(-m_By, m_Bx)``: wrong as soon as it tilts."""
    return heading(m_cal)


def heading_error(psi_est, psi_true) -> np.ndarray | float:
    """Estimate minus truth, wrapped to (-pi, pi] (rad): 359 deg against 1 deg is -2 deg, not 358.

    NaN or inf in either is refused (an error of a missing heading is not a number).
    """
    est, true = numbers(psi_est, "psi_est"), numbers(psi_true, "psi_true")
    if est.ndim and true.ndim and est.shape != true.shape:
        raise IMULabError(f"psi_est and psi_true must have one shape; got {est.shape} and {true.shape}")
    with np.errstate(over="ignore"):
        d = finite(est, "psi_est") - finite(true, "psi_true")
    if not np.all(np.isfinite(d)):  # angles near 1e308 overflow their difference: wrap each first
        d = wrap_angle(est) - wrap_angle(true)
    return wrap_angle(d)


def rms(err) -> float:
    """Root mean square of an angle error (same unit as ``err``)."""
    e = numbers(err, "err")
    if e.size == 0:
        raise IMULabError("no errors to average")
    finite(e, "err")
    return float(np.sqrt(np.mean(e**2)))


def circular_mean(angles, name: str = "angles") -> float:
    """Mean direction of angles (rad), ``atan2(mean sin, mean cos)``, in (-pi, pi].

    Refuses angles that cancel out (no mean direction, e.g. 0 and pi); warns
    (:class:`~imu_lab.validate.UnitWarning`) when some exceed 2 pi, which looks like degrees.
    ``name`` names the angles in messages.
    """
    a = numbers(angles, name).ravel()
    if a.size == 0:
        raise IMULabError("circular_mean of no angles")
    finite(a, name)
    radians(a, name)
    s, c = np.mean(np.sin(a)), np.mean(np.cos(a))
    if np.hypot(s, c) < 1e-9:
        raise IMULabError("the angles cancel out (their unit vectors sum to zero): there is no mean direction")
    return float(wrap_angle(np.arctan2(s, c)))


def initial_heading(t, psi, seconds: float = 2.0) -> float:
    """``psi_0``: the circular mean of ``psi`` (rad) over the first ``seconds`` of ``t`` (s)."""
    t = numbers(t, "t")
    psi = numbers(psi, "psi")
    if t.shape != psi.shape or t.ndim != 1:
        raise IMULabError(f"t and psi must be 1-D arrays of one length; got {t.shape} and {psi.shape}")
    if t.size == 0:
        raise IMULabError("no samples to take the initial heading from (t and psi are empty)")
    finite(t, "t")
    sel = t <= t[0] + positive(seconds, "seconds", "s")
    return circular_mean(psi[sel], "psi")


def relative_heading(t, psi, seconds: float = 2.0) -> np.ndarray:
    """Heading relative to the start, ``wrap(psi - psi_0)`` (rad); see :func:`initial_heading`."""
    return wrap_angle(np.asarray(psi, float) - initial_heading(t, psi, seconds))


# --------------------------------------------------------------------------------------
# The course's order: offsets from tilt-corrected readings
# --------------------------------------------------------------------------------------
def calibrate_course_order(m_raw, phi, theta, soft: bool = True, field_uT: float | None = None) -> Calibration:
    """Min/max calibration computed, as the course writes it, on TILT-CORRECTED raw readings.

    ``m_H = Ry(theta) Rx(phi) m_raw``; then ``h_H = (max + min) / 2`` and (if ``soft``)
    the per-axis scale of :func:`imu_lab.magnetometer.soft_iron_course`, all in the
    horizon frame. The sensor's own offset ``h`` becomes ``Ry Rx h`` there, which changes
    with every tilt, so no constant offset can remove it: compare
    :func:`heading_course_order` with :func:`heading_from_body` on data.
    """
    m_h = tilt_correct(m_raw, phi, theta)
    h = hard_iron_minmax(m_h)
    S = soft_iron_course(m_h, h, field_uT) if soft else np.eye(3)
    return Calibration(h=h, S=S, method="course order: min/max on tilt-corrected readings", frame="horizon",
                       field_uT=field_uT if soft else None, n_samples=int(np.shape(m_raw)[0]))


def heading_course_order(m_raw, phi, theta, cal: Calibration) -> np.ndarray | float:
    """Yaw (rad) the course's way: tilt-correct the raw readings, then apply a horizon-frame calibration."""
    if cal.frame != "horizon":
        raise IMULabError(f"heading_course_order needs a horizon-frame calibration (calibrate_course_order); "
                          f"this one is for the {cal.frame} frame: use heading_from_body(cal.apply(m), phi, theta)")
    return heading(apply_calibration(tilt_correct(m_raw, phi, theta), cal))


# --------------------------------------------------------------------------------------
# On a recording
# --------------------------------------------------------------------------------------
def tilt_angle(phi, theta) -> np.ndarray:
    """Total tilt (rad): the angle between the body's z axis and the vertical, ``acos(cos phi cos theta)``.

    ``phi``, ``theta`` (rad) scalars or arrays that broadcast; NaN or inf is refused.
    """
    phi, theta = (finite(a, name) for a, name in zip(broadcast(phi=phi, theta=theta), ("phi", "theta"), strict=True))
    radians(phi, "phi")
    radians(theta, "theta")
    return np.arccos(np.clip(np.cos(phi) * np.cos(theta), -1.0, 1.0))


# --------------------------------------------------------------------------------------
# Theory: what skipping tilt compensation, or a wrong tilt, does
# --------------------------------------------------------------------------------------
def field_world(dip, F: float = 1.0) -> np.ndarray:
    """The world field (NWU) of intensity F and dip (rad, positive down): ``F [cos dip, 0, -sin dip]``.

    A dip beyond +/-pi/2 (90 deg) warns (:class:`~imu_lab.validate.UnitWarning`): it looks like degrees.
    """
    _dip(dip)
    return F * np.array([np.cos(dip), 0.0, -np.sin(dip)])
