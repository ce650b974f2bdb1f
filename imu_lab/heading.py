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
from .magnetometer import Calibration, apply_calibration, distinct_samples, hard_iron_minmax, soft_iron_course
from .rotations import Rx, Ry, quat_to_euler
from .tilt import tilt_exact
from .validate import IMULabError, finite, numbers, per_reading, positive, radians, vectors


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
    """Estimate minus truth, wrapped to (-pi, pi] (rad): 359 deg against 1 deg is -2 deg, not 358."""
    est, true = numbers(psi_est, "psi_est"), numbers(psi_true, "psi_true")
    if est.ndim and true.ndim and est.shape != true.shape:
        raise IMULabError(f"psi_est and psi_true must have one shape; got {est.shape} and {true.shape}")
    return wrap_angle(est - true)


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
    """Total tilt (rad): the angle between the body's z axis and the vertical, ``acos(cos phi cos theta)``."""
    radians(phi, "phi")
    radians(theta, "theta")
    return np.arccos(np.clip(np.cos(phi) * np.cos(theta), -1.0, 1.0))


def samples_with_true_tilt(rec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A recording's distinct magnetometer samples (uT) with the true roll and pitch (rad) at their instants.

    Returns ``(mag, phi, theta)``, from :func:`imu_lab.magnetometer.distinct_samples` and
    the recording's ground truth ``ref_quat``.
    """
    if rec.ref_quat is None:
        raise IMULabError(f"recording {rec.name!r} has no ground truth (ref_quat) for the true tilt")
    idx, _, m = distinct_samples(rec)
    phi, theta, _ = quat_to_euler(rec.ref_quat[idx])
    return m, phi, theta


def recording_heading(rec, cal: Calibration, tilt: str = "true", order: str = "sensor") -> dict:
    """Heading from a recording's magnetometer, at its distinct samples, against the ground truth.

    ``cal``: a sensor-frame calibration (``order="sensor"``) or a horizon-frame one from
    :func:`calibrate_course_order` (``order="course"``). ``tilt``: where roll and pitch
    come from: "true" (the recording's ``ref_quat``), "accelerometer"
    (:func:`imu_lab.tilt.tilt_exact` on the accelerometer) or "none" (read as level).
    Returns a dict of arrays, one entry per distinct magnetometer sample: ``t`` (s),
    ``psi`` and ``psi_true`` (rad), ``error`` (wrapped, rad), ``phi``, ``theta`` (the
    true roll and pitch, rad) and ``tilt`` (the true total tilt, rad).
    """
    if rec.ref_quat is None:
        raise IMULabError(f"recording {rec.name!r} has no ground truth (ref_quat) to compare the heading with")
    idx, t, m = distinct_samples(rec)
    lost = ~np.all(np.isfinite(rec.ref_quat[idx]), axis=1)
    if lost.any():
        raise IMULabError(
            f"recording {rec.name!r}: {int(lost.sum())} of its {idx.size} magnetometer samples have no ground "
            f"truth (NaN in ref_quat from t = {t[lost][0]:.2f} s: the reference was lost there); compare on a "
            "part with a full reference, rec.between(t0, t1)"
        )
    phi_t, theta_t, psi_t = quat_to_euler(rec.ref_quat[idx])
    if tilt == "true":
        phi, theta = phi_t, theta_t
    elif tilt == "accelerometer":
        phi, theta = tilt_exact(rec.acc[idx])
    elif tilt == "none":
        phi, theta = np.zeros_like(t), np.zeros_like(t)
    else:
        raise IMULabError(f"tilt must be 'true', 'accelerometer' or 'none'; got {tilt!r}")
    if order == "sensor":
        if cal.frame != "sensor":
            raise IMULabError("order='sensor' needs a sensor-frame calibration; this one is for the horizon frame")
        psi = heading_from_body(apply_calibration(m, cal), phi, theta)
    elif order == "course":
        psi = heading_course_order(m, phi, theta, cal)
    else:
        raise IMULabError(f"order must be 'sensor' or 'course'; got {order!r}")
    return {"t": t, "psi": psi, "psi_true": psi_t, "error": heading_error(psi, psi_t), "phi": phi_t,
            "theta": theta_t, "tilt": tilt_angle(phi_t, theta_t)}


def recording_heading_estimate(rec, cal: Calibration, tilt: str = "accelerometer") -> dict:
    """Heading from a recording's magnetometer at its distinct samples, without a ground truth.

    For a recording without a reference (a phone's): ``cal`` a sensor-frame calibration;
    ``tilt`` "accelerometer" (:func:`imu_lab.tilt.tilt_exact` at those samples), "none"
    (read as level) or "true" (the reference's, which then must exist). Returns a dict of
    arrays: ``t`` (s), ``psi`` (rad, in (-pi, pi]) and the roll and pitch used, ``phi``,
    ``theta`` (rad). :func:`heading_plot` draws it (without a truth curve).
    """
    if cal.frame != "sensor":
        raise IMULabError(f"recording_heading_estimate needs a sensor-frame calibration; this one is for the "
                          f"{cal.frame} frame: use heading_course_order for the course's order")
    idx, t, m = distinct_samples(rec)
    if tilt == "accelerometer":
        phi, theta = tilt_exact(rec.acc[idx])
    elif tilt == "none":
        phi, theta = np.zeros_like(t), np.zeros_like(t)
    elif tilt == "true":
        if rec.ref_quat is None:
            raise IMULabError(f"recording {rec.name!r} has no ground truth (ref_quat) for the true tilt; "
                              "use tilt='accelerometer'")
        phi, theta, _ = quat_to_euler(rec.ref_quat[idx])
    else:
        raise IMULabError(f"tilt must be 'accelerometer', 'none' or 'true'; got {tilt!r}")
    return {"t": t, "psi": heading_from_body(apply_calibration(m, cal), phi, theta), "phi": phi, "theta": theta}


def relative_result(result: dict, seconds: float = 2.0, mean: str = "circular") -> dict:
    """A :func:`recording_heading` result made relative to the start: ``psi - psi_0`` and ``psi_true - psi_true_0``.

    ``psi_0`` is the mean over the first ``seconds``: "circular" (:func:`initial_heading`)
    or "arithmetic" (the plain mean, wrong near +/-180 deg: for comparison). The truth is
    made relative to its own circular mean over the same seconds.
    """
    t, psi, psi_true = result["t"], result["psi"], result["psi_true"]
    if mean == "circular":
        psi0 = initial_heading(t, psi, seconds)
    elif mean == "arithmetic":
        psi0 = float(np.mean(psi[t <= t[0] + seconds]))
    else:
        raise IMULabError(f"mean must be 'circular' or 'arithmetic'; got {mean!r}")
    rel = wrap_angle(psi - psi0)
    rel_true = wrap_angle(psi_true - initial_heading(t, psi_true, seconds))
    return {**result, "psi": rel, "psi_true": rel_true, "error": heading_error(rel, rel_true), "psi_0": psi0}


# --------------------------------------------------------------------------------------
# Theory: what skipping tilt compensation, or a wrong tilt, does
# --------------------------------------------------------------------------------------
def field_world(dip, F: float = 1.0) -> np.ndarray:
    """The world field (NWU) of intensity F and dip (rad, positive down): ``F [cos dip, 0, -sin dip]``.

    A dip beyond +/-pi/2 (90 deg) warns (:class:`~imu_lab.validate.UnitWarning`): it looks like degrees.
    """
    _dip(dip)
    return F * np.array([np.cos(dip), 0.0, -np.sin(dip)])


def heading_error_model(phi, theta, psi, dip, tilt_error=(0.0, 0.0)) -> dict:
    """Heading errors (rad) of an ideal magnetometer on a body at (phi, theta, psi), field of dip ``dip``.

    The body reads ``m_B = (Rz(psi) Ry(theta) Rx(phi))^T m_I``. Returns the error of the
    heading read without tilt compensation (``"uncompensated"``) and with tilt
    compensation using a roll and pitch that are off by ``tilt_error`` = (d_phi,
    d_theta) rad (``"compensated"``, zero for exact tilt). Inputs broadcast.
    """
    phi, theta, psi = np.broadcast_arrays(*(np.asarray(x, float) for x in (phi, theta, psi)))
    for name, x in (("phi", phi), ("theta", theta), ("psi", psi), ("tilt_error", tilt_error)):
        radians(x, name)
    return _error_model(phi, theta, psi, field_world(dip), tilt_error)


def _error_model(phi, theta, psi, m_world, tilt_error=(0.0, 0.0)) -> dict:
    # heading_error_model for broadcast angles and a world field, without the checks of units
    shape = psi.shape
    m_h = _rz_t(psi, m_world).reshape(-1, 3)
    phi, theta = phi.ravel(), theta.ravel()
    m_b = np.einsum("nji,nj->ni", _tilt_matrix(phi, theta), m_h)  # R_tilt^T m_H
    unc = heading(m_b)
    comp = heading(_turn(m_b, phi + tilt_error[0], theta + tilt_error[1]))
    return {"uncompensated": heading_error(unc, psi.ravel()).reshape(shape),
            "compensated": heading_error(comp, psi.ravel()).reshape(shape)}


def _rz_t(psi, v) -> np.ndarray:
    # Rz(psi)^T v for every psi: the world vector seen in the horizon frame
    c, s = np.cos(psi), np.sin(psi)
    return np.stack([c * v[0] + s * v[1], -s * v[0] + c * v[1], np.broadcast_to(v[2], np.shape(psi))], axis=-1)


def uncompensated_error_curve(tilts, dip, axis: str = "pitch", n_yaw: int = 360, stat: str = "max") -> np.ndarray:
    """Heading error (rad) over a full turn when tilt compensation is skipped, for each tilt (rad).

    ``stat``: "max" the worst over all yaws, "rms" the root mean square over a turn.
    ``axis``: tilt about "roll" or "pitch" (both give the same curves: rolling while
    facing north is pitching while facing west). Rolled by phi while facing north, the
    heading reads ``atan(sin(phi) tan(dip))`` instead of 0; pitched by theta while
    facing west, ``atan2(F_h, F_v sin(theta))`` instead of 90 deg. The error grows with
    ``tan(dip) = F_v / F_h``: fast at high latitudes, where the field is steep.
    """
    if axis not in ("roll", "pitch"):
        raise IMULabError(f"axis must be 'roll' or 'pitch'; got {axis!r}")
    if stat not in ("max", "rms"):
        raise IMULabError(f"stat must be 'max' or 'rms'; got {stat!r}")
    tilts = np.atleast_1d(numbers(tilts, "tilts"))
    radians(tilts, "tilts")  # and the dip in field_world
    psi = np.linspace(-np.pi, np.pi, n_yaw, endpoint=False)
    T, P = np.meshgrid(tilts, psi, indexing="ij")
    phi, theta = (T, np.zeros_like(T)) if axis == "roll" else (np.zeros_like(T), T)
    err = _error_model(phi, theta, P, field_world(dip))["uncompensated"]
    return np.max(np.abs(err), axis=1) if stat == "max" else np.sqrt(np.mean(err**2, axis=1))


def error_by_tilt(result: dict, centres_deg=(0.0, 15.0, 30.0), tol_deg: float = 1.0) -> dict:
    """RMS heading error (rad) of a :func:`recording_heading` result, grouped by the true total tilt.

    For each centre c (deg), the samples whose tilt is within ``tol_deg`` of c.
    Returns ``{c: (rms_error, n_samples)}``.
    """
    tilt = np.degrees(result["tilt"])
    out = {}
    for c in centres_deg:
        sel = np.abs(tilt - c) <= tol_deg
        if not sel.any():
            raise IMULabError(f"no samples with a tilt within {tol_deg} deg of {c} deg")
        out[c] = (rms(result["error"][sel]), int(sel.sum()))
    return out


# --------------------------------------------------------------------------------------
# The slider experiment: tilt and a wrong tilt
# --------------------------------------------------------------------------------------
def tilt_compensation_demo(roll_deg: float = 15.0, pitch_deg: float = 0.0, dip_deg: float = 68.0,
                           tilt_error_deg: float = 0.0, n_yaw: int = 181) -> dict:
    """The numbers behind the tilt-compensation sliders.

    An ideal magnetometer on a body at roll ``roll_deg``, pitch ``pitch_deg`` turns once
    about the vertical in a field of dip ``dip_deg``. Returns the true yaws ``psi``
    (rad, (n_yaw,)), the heading errors (rad) without tilt compensation and with it
    when both roll and pitch are off by ``tilt_error_deg``, and their worst values (rad).
    """
    psi = np.linspace(-np.pi, np.pi, n_yaw)
    d = np.radians(tilt_error_deg)
    e = heading_error_model(np.radians(roll_deg), np.radians(pitch_deg), psi, np.radians(dip_deg), (d, d))
    return {"psi": psi, "uncompensated": e["uncompensated"], "compensated": e["compensated"],
            "worst_uncompensated": float(np.max(np.abs(e["uncompensated"]))),
            "worst_compensated": float(np.max(np.abs(e["compensated"])))}


def uncompensated_error_where(roll_deg: float = 15.0, pitch_deg: float = 0.0, dip_deg: float = 68.0,
                              n_yaw: int = 3600) -> dict:
    """Where, over a full turn, the heading error without tilt compensation is largest and where it is zero.

    The body of :func:`tilt_compensation_demo` (roll, pitch, dip in deg) on a grid of
    ``n_yaw`` yaws. Returns ``worst`` (rad, the largest ``|error|``), ``psi_worst`` (rad,
    the yaws where it is reached, to the grid's step), ``psi_zero`` (rad, the yaws where
    the error changes sign, interpolated; a jump through +/-180 deg is not a zero) and
    ``at_north`` (rad, the error at yaw 0).
    """
    psi = np.linspace(-np.pi, np.pi, int(n_yaw), endpoint=False)
    e = heading_error_model(np.radians(roll_deg), np.radians(pitch_deg), psi, np.radians(dip_deg))["uncompensated"]
    a = np.abs(e)
    worst = float(a.max())
    peak = (a >= np.roll(a, 1)) & (a > np.roll(a, -1)) & (a >= worst - 1e-4)
    e_next = np.roll(e, -1)
    cross = ((e == 0) | (e * e_next < 0)) & (np.abs(e - e_next) < np.pi / 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(e == 0, 0.0, e / (e - e_next))
    zeros = wrap_angle(psi[cross] + frac[cross] * (2 * np.pi / n_yaw))
    return {"worst": worst, "psi_worst": wrap_angle(psi[peak]), "psi_zero": np.unique(np.round(zeros, 6)),
            "at_north": float(e[np.argmin(np.abs(psi))])}


def show_tilt_compensation(roll_deg: float = 15.0, pitch_deg: float = 0.0, dip_deg: float = 68.0,
                           tilt_error_deg: float = 0.0):
    """Draw :func:`tilt_compensation_demo`: heading error against the true yaw, with and without compensation."""
    import matplotlib.pyplot as plt

    d = tilt_compensation_demo(roll_deg, pitch_deg, dip_deg, tilt_error_deg)
    fig, ax = plt.subplots(figsize=(8, 4.4))
    x = np.degrees(d["psi"])
    ax.plot(x, np.degrees(d["uncompensated"]), color="tab:red", lw=1.5,
            label=f"no tilt compensation (worst {np.degrees(d['worst_uncompensated']):.1f} deg)")
    ax.plot(x, np.degrees(d["compensated"]), color="tab:blue", lw=1.5,
            label=f"compensated, tilt off by {tilt_error_deg:g} deg (worst "
                  f"{np.degrees(d['worst_compensated']):.1f} deg)")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlim(-180, 180)
    # the y axis follows the data (up to the 180 deg of a compass pointing backwards), so no curve is clipped
    worst = np.degrees(max(d["worst_uncompensated"], d["worst_compensated"]))
    lim = next(v for v in (2, 5, 10, 15, 30, 45, 60, 90, 135, 180) if v >= min(1.1 * worst, 180))
    ax.set_ylim(-1.04 * lim, 1.04 * lim)
    ax.set_xticks((-180, -90, 0, 90, 180))
    ax.set_yticks(np.linspace(-lim, lim, 5))
    ax.set_xlabel("true yaw psi (deg)")
    ax.set_ylabel("heading error (deg)")
    # below the axes, where it covers no part of the curves
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    ax.set_title(f"roll {roll_deg:g} deg, pitch {pitch_deg:g} deg, dip {dip_deg:g} deg", fontsize=10)
    fig.subplots_adjust(left=0.1, right=0.98, bottom=0.24, top=0.92)
    return fig


def tilt_compensation_explorer():
    """Sliders for roll, pitch, dip and a tilt error, drawing :func:`show_tilt_compensation`."""
    from .widgets import explorer, slider

    return explorer(
        show_tilt_compensation,
        roll_deg=slider(15.0, -45.0, 45.0, 1.0, "roll phi", "deg"),
        pitch_deg=slider(0.0, -45.0, 45.0, 1.0, "pitch theta", "deg"),
        dip_deg=slider(68.0, -80.0, 80.0, 1.0, "dip of the field", "deg"),
        tilt_error_deg=slider(0.0, -5.0, 5.0, 0.25, "error of roll and pitch", "deg"),
    )


# --------------------------------------------------------------------------------------
# Figures on a recording
# --------------------------------------------------------------------------------------
def heading_plot(results: dict, title: str = ""):
    """Headings (deg) of several results over time, against the truth and with their errors if they have one.

    ``results`` maps a label to a :func:`recording_heading` result (with ``psi_true`` and
    ``error``: the truth is drawn on top of the estimates, dashed, and a lower panel shows the
    errors) or to a :func:`recording_heading_estimate` one (no truth: the headings alone).
    """
    import matplotlib.pyplot as plt

    first = next(iter(results.values()))
    truth = "psi_true" in first
    if truth:
        fig, (ax, axe) = plt.subplots(2, 1, figsize=(11, 5.5), sharex=True, height_ratios=(2, 1))
    else:
        fig, ax = plt.subplots(figsize=(11, 3.8))
    for label, r in results.items():
        ax.plot(r["t"], np.degrees(r["psi"]), ".", ms=1.5, label=label)
        if truth:
            axe.plot(r["t"], np.degrees(r["error"]), lw=0.7,
                     label=f"{label}: RMS {np.degrees(rms(r['error'])):.2f} deg")
    if truth:
        ref = np.degrees(first["psi_true"])
        ref = np.where(np.r_[False, np.abs(np.diff(ref)) > 180], np.nan, ref)  # no line across the +/-180 cut
        ax.plot(first["t"], ref, color="k", lw=1.2, ls=(0, (5, 3)), zorder=5, label="ground truth")
    ax.set_ylabel("yaw psi (deg)")
    ax.set_yticks((-180, -90, 0, 90, 180))
    ax.legend(fontsize=8, loc="lower left", markerscale=6)
    ax.set_title(title, fontsize=10)
    if truth:
        axe.axhline(0, color="k", lw=0.5)
        axe.set_ylabel("error (deg)")
        axe.legend(fontsize=8, loc="best")
    (axe if truth else ax).set_xlabel("time (s)")
    fig.tight_layout()
    return fig


def tilt_error_plot(results: dict, dip: float, centres_deg=(0.0, 15.0, 30.0), title: str = ""):
    """Heading error (deg) against tilt: the recording's turns as points, the theory as lines.

    ``results`` maps a label to a :func:`recording_heading` result; for each pose (true
    tilt within 1 deg of a centre) its RMS (circle) and worst (triangle) error are drawn.
    The lines are :func:`uncompensated_error_curve` at the field's dip ``dip`` (rad): the
    worst (dashed) and RMS (solid) error of a full turn without tilt compensation.
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    tilts = np.radians(np.linspace(0.2, 35, 120))
    ax.plot(np.degrees(tilts), np.degrees(uncompensated_error_curve(tilts, dip, stat="max")), "k--", lw=1,
            label="theory, no compensation: worst over a turn")
    ax.plot(np.degrees(tilts), np.degrees(uncompensated_error_curve(tilts, dip, stat="rms")), "k-", lw=1,
            label="theory, no compensation: RMS over a turn")
    # each result's markers smaller than the one before and drawn over it: equal errors (level) stay visible
    for j, ((label, r), col) in enumerate(zip(results.items(), ("tab:blue", "tab:red", "tab:green", "tab:orange"),
                                              strict=False)):
        tilt, ms = np.degrees(r["tilt"]), max(10.0 - 3.5 * j, 3.0)
        for k, c in enumerate(centres_deg):
            e = np.abs(np.degrees(r["error"][np.abs(tilt - c) <= 1.0]))
            ax.plot(c, np.sqrt(np.mean(e**2)), "o", color=col, ms=ms, zorder=3 + j,
                    label=f"{label}: RMS" if k == 0 else None)
            ax.plot(c, e.max(), "^", color=col, ms=ms, zorder=3 + j, label=f"{label}: worst" if k == 0 else None)
    ax.set_yscale("log")
    ax.set_ylim(0.1, 400)
    ax.set_xlabel("true tilt (deg)")
    ax.set_ylabel("heading error (deg)")
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig
