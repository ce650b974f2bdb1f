"""The estimators on a whole recording, and their errors against its reference.

Each function takes a :class:`~imu_lab.recordings.recording.Recording` and runs the step
functions of the estimator modules on its arrays. A Recording is checked when it is made
(shapes, finite values, time increasing, units), so its arrays go to the estimators' private
forms (``_run``, ``_exact``, ...), which do not check them again; what the student passes
here besides (``tau``, ``bias``, ``cal``, ...) is checked as the public functions check it.
"""

from __future__ import annotations

import math

import numpy as np

from .complementary import TAU, TAU_HEADING, Estimate, _bias3, _initial, _rest_bias, _run, _settings
from .conventions import wrap_angle
from .fusion import linear, tilt_linear
from .gyro import integrate_quat
from .heading import heading_course_order, heading_error, heading_from_body, initial_heading, tilt_angle
from .magnetometer import Calibration, apply_calibration
from .recordings.recording import Recording
from .recordings.timing import distinct_indices
from .rotations import euler_to_quat, quat_to_euler
from .tilt import _exact, tilt_exact
from .validate import IMULabError, numbers, positive


def _recording(rec, what: str = "rec") -> Recording:
    if not isinstance(rec, Recording):
        raise IMULabError(f"{what} must be a Recording (imu_lab.course_recording() or a loader's result); got "
                          f"{type(rec).__name__}. For plain arrays use recursive(acc, gyr, fs, tau)")
    return rec


def _with_gyro(rec) -> Recording:
    if _recording(rec).gyr is None:
        raise IMULabError(f"recording {rec.name!r} has no gyroscope (gyr); the filters need one. Without it, use "
                          "accelerometer_only(rec, cal)")
    return rec


# --------------------------------------------------------------------------------------
# On a recording
# --------------------------------------------------------------------------------------
def _window(rec: Recording, t0: float | None, t1: float | None) -> Recording:
    _recording(rec)
    if t0 is None and t1 is None:
        return rec
    return rec.between(rec.t[0] if t0 is None else t0, rec.t[-1] if t1 is None else t1)


def _resolve_bias(rec: Recording, bias, warn: bool = True):
    # warn=False where the bias goes on to tilt_linear, which warns of a bias in deg/s itself
    _with_gyro(rec)
    if bias is None:
        return None
    if isinstance(bias, str):
        if bias != "rest":
            raise IMULabError(f"bias must be None, 'rest' or 3 values (rad/s); got {bias!r}")
        return _rest_bias(rec.gyr, rec.acc, rec.t)
    return _bias3(bias, warn)


def _calibrated(rec: Recording, cal: Calibration | None):
    _recording(rec)
    if cal is None:
        return None, None
    if not isinstance(cal, Calibration):
        raise IMULabError(f"cal must be a magnetometer Calibration (magnetometer.calibrate_ellipsoid); got "
                          f"{type(cal).__name__}")
    if rec.mag is None:
        raise IMULabError(f"recording {rec.name!r} has no magnetometer; pass cal=None for roll and pitch only")
    if cal.frame != "sensor":
        raise IMULabError("the filter needs a sensor-frame calibration (magnetometer.calibrate_ellipsoid or "
                          f"calibrate_minmax); this one is for the {cal.frame} frame")
    dead = ~np.any(rec.mag, axis=1)  # a reading of exactly 0 on all three axes is a dropout, not a field
    if dead.any():
        raise IMULabError(f"recording {rec.name!r}: the magnetometer reads 0 on all three axes in {int(dead.sum())} "
                          f"of {len(rec)} samples (first at t = {rec.t[np.argmax(dead)]:.3f} s): a sensor that "
                          "dropped out, not a field. Cut that stretch out (rec.between), or pass cal=None")
    new = np.zeros(len(rec), bool)
    new[distinct_indices(rec.t, rec.mag_rate)] = True
    # m_cal = S (m - h), as magnetometer.apply_calibration computes it, on readings the Recording has checked
    return (rec.mag - np.asarray(cal.h, float)) @ np.asarray(cal.S, float).T, new


def on_recording(rec: Recording, cal: Calibration | None = None, tau: float = TAU, tau_heading: float | None = None,
                 bias="rest", tau_bias: float | None = None, t0: float | None = None,
                 t1: float | None = None) -> Estimate:
    """Run :func:`~imu_lab.complementary.recursive` on a recording (or its stretch ``t0 .. t1``, s).

    ``cal``: the sensor-frame magnetometer calibration (None: roll and pitch only, heading
    from the gyro alone). ``bias``: None (raw gyro), ``"rest"`` (from the opening stationary
    segment of the *whole* recording) or 3 values (rad/s). ``tau_heading`` defaults to
    :data:`TAU_HEADING` when there is a calibration. The estimate's ``t`` is the recording's.
    """
    b = _resolve_bias(rec, bias)
    part = _window(rec, t0, t1)
    m, new = _calibrated(part, cal)
    if tau_heading is None and cal is not None:
        tau_heading = TAU_HEADING
    settings = _settings(part.fs, tau, tau_heading, tau_bias, 0.5, m is not None)
    est = _run(part.acc, part.gyr, m, new, np.zeros(3) if b is None else b, *settings)
    how = "raw gyro" if b is None else ("bias from rest" if isinstance(bias, str) else "given bias")
    return est._replace(t=part.t, name=f"complementary ({how}" + (", learning the bias)" if tau_bias else ")"))


def linear_on_recording(rec: Recording, cal: Calibration | None = None, tau: float = TAU,
                        tau_heading: float = TAU_HEADING, bias="rest") -> Estimate:
    """The **linear** (small-angle) filter on a recording: :func:`tilt_linear` for roll and pitch and,
    with ``cal``, :func:`linear` on the magnetometer heading (tilt-compensated with the accelerometer's
    tilt, :func:`accelerometer_only`) with the body rate ``r`` as the yaw rate.

    Right near level only: the body rates are not the Euler-angle rates once the body tilts.
    """
    b = _resolve_bias(rec, bias, warn=False)
    phi, theta = tilt_linear(rec.acc, rec.gyr, rec.fs, tau, b)
    psi = None
    if cal is not None:
        psi_m = accelerometer_only(rec, cal).psi
        r = rec.gyr[:, 2] - (0.0 if b is None else b[2])
        psi = linear(psi_m, r, rec.fs, tau_heading, wrap=True)
    return Estimate(rec.t, phi, theta, psi, np.broadcast_to(np.zeros(3) if b is None else b, (len(rec), 3)),
                    "linear (small-angle)")


def accelerometer_only(rec: Recording, cal: Calibration | None = None) -> Estimate:
    """The absolute sensors alone: ``tilt_exact`` of each accelerometer sample, and the magnetometer
    heading tilt-compensated with it (the last reading held between samples, as a live system has it)."""
    phi, theta = _exact(_recording(rec).acc)
    psi = None
    if cal is not None:
        m, _ = _calibrated(rec, cal)
        sf, cf, st, c_t = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
        mx, my, mz = m.T
        psi = wrap_angle(np.arctan2(-(cf * my - sf * mz), c_t * mx + st * (sf * my + cf * mz)))
    return Estimate(rec.t, phi, theta, psi, np.zeros((len(rec), 3)), "accelerometer only" +
                    (" (+ magnetometer)" if cal is not None else ""))


def gyro_only(rec: Recording, cal: Calibration | None = None, bias="rest", init_s: float = 0.5) -> Estimate:
    """The gyro alone: quaternion integration (:func:`imu_lab.gyro.integrate_quat`) from the
    attitude of the opening ``init_s`` seconds (accelerometer tilt, magnetometer heading if ``cal``)."""
    b = _resolve_bias(rec, bias)
    phi_a, theta_a = _exact(rec.acc)
    m, _ = _calibrated(rec, cal)
    init_s = positive(init_s, "init_s", "s", "It is how long the start is averaged over, e.g. 0.5")
    n_init = max(1, int(round(init_s * rec.fs)))
    q0 = euler_to_quat(*_initial(phi_a, theta_a, m, n_init))
    w = rec.gyr if b is None else rec.gyr - b
    phi, theta, psi = quat_to_euler(integrate_quat(w, rec.t, q0))
    how = "raw" if b is None else ("bias from rest" if isinstance(bias, str) else "given bias")
    return Estimate(rec.t, phi, theta, psi, np.broadcast_to(np.zeros(3) if b is None else b, (len(rec), 3)),
                    f"gyro only ({how})")


def truth(rec: Recording) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The recording's true roll, pitch, yaw (rad, (N,) each) from ``ref_quat``."""
    if _recording(rec).ref_quat is None:
        raise IMULabError(f"recording {rec.name!r} has no ground truth (ref_quat) to compare with")
    return quat_to_euler(rec.ref_quat)


def errors(est: Estimate, rec: Recording, heading: str = "absolute", seconds: float = 2.0) -> np.ndarray:
    """Estimate minus truth (rad), (N, 3), each wrapped to (-pi, pi].

    A pitch lies within +/-pi/2, so an estimate's pitch outside that (the linear filter's integrated
    rate can run past it) is not an attitude's pitch: :func:`rms_table` gives no pitch error (NaN) for
    a group of samples in which it leaves that range.

    ``heading="relative"`` compares headings relative to the start: each heading minus
    its own circular mean over the first ``seconds`` (for a filter with another heading
    reference, or one without a magnetometer). The heading column is NaN when ``est.psi`` is None.
    """
    if not isinstance(est, Estimate):
        raise IMULabError(f"est must be an Estimate (from on_recording, recursive, ...); got {type(est).__name__}")
    if est.t.shape != _recording(rec).t.shape or not np.allclose(est.t, rec.t):
        raise IMULabError("the estimate and the recording must share the same time stamps; "
                          "compare an estimate with the recording (or stretch) it was made from")
    phi_t, theta_t, psi_t = truth(rec)
    e = np.empty((len(rec), 3))
    e[:, 0] = wrap_angle(est.phi - phi_t)
    e[:, 1] = wrap_angle(est.theta - theta_t)
    if est.psi is None:
        e[:, 2] = np.nan
        return e
    d = wrap_angle(est.psi - psi_t)
    if heading == "relative":
        first = rec.t <= rec.t[0] + seconds
        d = wrap_angle(d - math.atan2(float(np.mean(np.sin(d[first]))), float(np.mean(np.cos(d[first])))))
    elif heading != "absolute":
        raise IMULabError(f"heading must be 'absolute' or 'relative'; got {heading!r}")
    e[:, 2] = d
    return e


def segment_mask(rec: Recording, names) -> np.ndarray:
    """Samples (N,) bool inside any of the named segments (both ends included)."""
    m = np.zeros(len(_recording(rec)), bool)
    if isinstance(names, str):
        raise IMULabError(f"names must be a list of segment names; got the string {names!r}: pass ({names!r},)")
    for name in names:
        if name not in rec.segments:
            raise IMULabError(f"recording {rec.name!r} has no segment {name!r}; it has: " + ", ".join(rec.segments))
        t0, t1 = rec.segments[name]
        m |= (rec.t >= t0) & (rec.t <= t1)
    return m


def rms_errors(err: np.ndarray, mask=None) -> np.ndarray:
    """RMS of each column of ``err`` (rad) over the samples in ``mask`` (all if None), (3,)."""
    e = numbers(err, "err")
    if mask is not None:
        mask = np.asarray(mask)
        if mask.dtype != bool or mask.shape != e.shape[:1]:
            raise IMULabError(f"mask must be True/False, one per row of err ({e.shape[0]}); got {mask.dtype} "
                              f"of shape {mask.shape}")
        e = e[mask]
    if e.shape[0] == 0:
        raise IMULabError("no samples to average" + ("" if mask is None else "; the mask is all False (is the "
                                                     "segment on this recording's timeline?)"))
    return np.sqrt(np.mean(e**2, axis=0))


def rms_table(estimates, rec: Recording, groups: dict | None = None, heading: str = "absolute") -> dict:
    """RMS roll, pitch, heading errors (deg) of each estimate in each group of segments.

    ``estimates``: Estimates (their ``name`` labels the rows) or a dict label -> Estimate;
    ``groups``: label -> segment names (default :data:`GROUPS`) plus the whole recording
    ("all"). Returns ``{row: {group: array([roll, pitch, heading])}}`` in **degrees** (a
    :class:`RMSTable`, which also keeps the groups' segments for :func:`format_table`). The pitch
    is NaN in a group where the estimate's own pitch leaves +/-90 deg (no pitch error exists
    there); the heading is NaN for an estimate without one.
    """
    groups = dict(GROUPS if groups is None else groups)
    _recording(rec)
    missing = [s for names in groups.values() for s in ((names,) if isinstance(names, str) else names)
               if s not in rec.segments]
    if missing:
        raise IMULabError(f"recording {rec.name!r} has no segment {missing[0]!r} (groups {groups}); it has: "
                          + (", ".join(rec.segments) or "none") + ". A recording's own segments are not the "
                          "course's: rec, part = lessons.choose(rec) names the ones that stand in; pass part.groups")
    if rec.ref_quat is not None:
        lost = ~np.all(np.isfinite(rec.ref_quat), axis=1)
        if lost.any():
            raise IMULabError(f"recording {rec.name!r} has no ground truth in {int(lost.sum())} of {len(rec)} rows "
                              f"(NaN in ref_quat from t = {rec.t[lost][0]:.2f} s: the reference was lost there), so "
                              "every RMS error would read n/a. rec, part = lessons.choose(rec) cuts a recording to "
                              "its longest stretch with a reference; or compare on rec.between(t0, t1)")
    items = estimates.items() if isinstance(estimates, dict) else ((e.name, e) for e in estimates)
    masks = {g: segment_mask(rec, names) for g, names in groups.items()}
    masks["all"] = np.ones(len(rec), bool)
    out = RMSTable()
    out.groups = {g: tuple(dict.fromkeys((names,) if isinstance(names, str) else names)) for g, names in groups.items()}
    for label, est in items:
        err = errors(est, rec, heading)
        out[label] = {g: np.degrees(rms_errors(err, m)) for g, m in masks.items()}
        off = np.abs(est.theta) > math.pi / 2 + 1e-9  # not a pitch angle: no pitch error there
        for g, m in masks.items():
            if off[m].any():
                out[label][g][1] = np.nan
                out.pitch_out.setdefault(label, []).append(g)
    return out


class RMSTable(dict):
    """:func:`rms_table`'s result: ``{row: {group: array([roll, pitch, heading])}}`` (deg), a plain dict, with
    ``groups`` (group -> its segment names) and ``pitch_out`` (row -> the groups in which its pitch left
    +/-90 deg, so that its pitch error there is NaN)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.groups: dict = {}
        self.pitch_out: dict = {}


def format_table(table: dict, groups=None) -> str:
    """The :func:`rms_table` as fixed-width text: one column block per group, roll / pitch / heading in deg.

    Groups made of the same segments (a recording whose one segment stands in for both quiet and
    accelerating motion) share one column, headed ``quiet = accelerating``; a pitch left out because
    the estimate's pitch left +/-90 deg reads n/a, said in a line below the table.
    """
    groups = list(next(iter(table.values()))) if groups is None else list(groups)
    segs = getattr(table, "groups", {})
    same: dict = {}  # the first group with these segments -> the groups that share them
    for g in groups:
        first = next((f for f in same if g in segs and segs.get(f) == segs[g]), g)
        same.setdefault(first, []).append(g)
    heads = {f: " = ".join(gs) for f, gs in same.items()}
    head_of = {g: heads[f] for f, gs in same.items() for g in gs}
    groups = list(same)
    width = max(len(k) for k in table) + 1
    cols = [max(21, len(heads[g])) for g in groups]
    num = lambda v, w: f"{'n/a':>{w}s}" if np.isnan(v) else f"{v:{w}.2f}"  # noqa: E731
    head = f"{'roll':>6s} {'pitch':>6s} {'heading':>7s}"
    lines = [f"{'RMS error (deg)':{width}s}" + "".join(f"| {heads[g]:{c}s} " for g, c in zip(groups, cols,
                                                                                            strict=True)),
             f"{'':{width}s}" + "".join(f"| {head:{c}s} " for c in cols)]
    lines.append("-" * len(lines[0]))
    for label, row in table.items():
        lines.append(f"{label:{width}s}" + "".join(
            f"| {num(row[g][0], 6) + ' ' + num(row[g][1], 6) + ' ' + num(row[g][2], 7):{c}s} "
            for g, c in zip(groups, cols, strict=True)))
    out = {label: gs for label, gs in getattr(table, "pitch_out", {}).items() if any(g in head_of for g in gs)}
    if out:
        lines.append("pitch n/a: " + "; ".join(f"{label}'s pitch leaves +/-90 deg in " + ", ".join(
            dict.fromkeys(head_of[g] for g in gs if g in head_of)) for label, gs in out.items())
            + " (a pitch angle lies within +/-90 deg, so there is no pitch error to give)")
    return "\n".join(line.rstrip() for line in lines)


# --------------------------------------------------------------------------------------
# An established filter, for comparison: VQF (Laidig and Seel, Information Fusion 2023)
# --------------------------------------------------------------------------------------
#: The turn from VQF's 9D earth frame (ENU: x east, y north, z up) to the course's NWU
#: frame: a yaw of -90 deg. Both are z-up, so roll and pitch need no conversion.
VQF_TO_NWU_YAW = -math.pi / 2


def vqf_estimate(rec: Recording, cal: Calibration | None = None, offline: bool = False, to_nwu: bool = True,
                 **params) -> Estimate:
    """The recording through VQF (the ``vqf`` package), converted to the course's convention.

    VQF takes the same inputs as this package (gyro rad/s, accelerometer m/s^2 with +g up
    at rest, magnetometer in any unit, calibrated: pass ``cal``) and returns quaternions
    ``[w, x, y, z]`` from the sensor to a z-up earth frame; with a magnetometer (9D) that
    frame is ENU, turned here to NWU (:data:`VQF_TO_NWU_YAW`); without it (6D) its heading
    reference is arbitrary: compare headings relative to the start. ``offline=True`` uses
    ``offlineVQF`` (acausal: it also looks at future samples); otherwise ``VQF.updateBatch``,
    causal, as on a live sensor. ``to_nwu=False`` keeps VQF's own heading (for checking the
    conversion). ``params`` go to VQF (e.g. ``biasClip`` in deg/s).
    """
    from vqf import VQF, offlineVQF

    _recording(rec)
    gyr, acc = np.ascontiguousarray(rec.gyr), np.ascontiguousarray(rec.acc)
    m, _ = _calibrated(rec, cal)
    m = None if m is None else np.ascontiguousarray(m)
    dt = 1.0 / rec.fs
    if offline:
        out = offlineVQF(gyr, acc, m, dt, params or None)
    else:
        f = VQF(dt, **params)
        out = f.updateBatch(gyr, acc, m) if m is not None else f.updateBatch(gyr, acc)
    q = out["quat9D"] if m is not None else out["quat6D"]
    phi, theta, psi = quat_to_euler(q)
    psi = wrap_angle(psi + VQF_TO_NWU_YAW) if (m is not None and to_nwu) else psi
    name = "VQF " + ("offline" if offline else "online") + (" 9D" if m is not None else " 6D")
    return Estimate(rec.t, phi, theta, psi, np.asarray(out["bias"]), name)


def distinct_samples(rec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The magnetometer's own samples of a :class:`~imu_lab.recordings.recording.Recording`.

    Returns ``(idx, t, mag)``: their indices on the recording's timeline, times (s) and
    readings (uT). See :func:`distinct_indices` for why the held copies are left out.
    """
    if rec.mag is None:
        raise IMULabError(f"recording {rec.name!r} has no magnetometer channel (mag)")
    idx = distinct_indices(rec.t, rec.mag_rate)
    return idx, rec.t[idx], rec.mag[idx]


def samples_with_true_tilt(rec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A recording's distinct magnetometer samples (uT) with the true roll and pitch (rad) at their instants.

    Returns ``(mag, phi, theta)``, from :func:`imu_lab.evaluate.distinct_samples` and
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


#: Segments of the course recording, grouped as the lesson's table groups them.
GROUPS = {"quiet": ("tilts", "yaw_turns"), "accelerating": ("accelerating",)}
