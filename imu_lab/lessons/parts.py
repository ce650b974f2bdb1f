"""Every lesson on any recording: which part plays each role, and what a real recording lacks.

Each lesson chooses its data in one cell::

    rec = imu_lab.course_recording()  # or imu_lab.load_broad(2), imu_lab.load_phyphox("my_export.zip")
    rec, part = lessons.choose(rec)

and later cells take their segments from ``part`` (``rec.segment(part.tilts)``). On the
course's simulated session nothing changes and nothing is printed. Any other recording
gets a stand-in for each role it lacks, and :func:`choose` prints one line for each.

Roles
-----
==============  ===============  ============================================================
role            course segment   stand-ins, in this order
==============  ===============  ============================================================
rest            ``rest``         the opening still stretch found by ``gyro.detect_stationary``
                                 (added as segment ``still``)
tilts           ``tilts``        BROAD's ``movement``, else the whole recording (segment ``all``)
accelerating    ``accelerating`` the same
yaw_turns       ``yaw_turns``    the same
sweep           ``figure8``      the same (the magnetometer calibration sweep)
rest_end        ``rest_end``     the closing still stretch, if one is found (``still_end``); else None
==============  ===============  ============================================================

What a real recording lacks
---------------------------
* **Ground truth.** A phone gives none (``ref_quat`` None): a cell that compares with the truth
  starts with ``if part.compare("what it compares"):``, which prints that it is skipped.
* **A reference without gaps.** Motion capture loses the body now and then (NaN rows). Gaps up
  to ``MAX_GAP_S`` are filled by spherical linear interpolation (slerp); the lessons then keep
  the longest stretch with a reference (BROAD trial 02: all but its first 4.3 s and last 1.6 s).
* **The true body rate** (``extras["true_gyr"]``). From the reference ``q`` (body -> world), the
  body rate at sample k by central differences of the attitude::

      omega_k = rotvec(q_{k-1}^* (x) q_{k+1}) / (t_{k+1} - t_{k-1})     (rad/s, body axes)

  since ``q_{k+1} = q_{k-1} (x) exp(omega dt / 2)`` for a body rate held over ``dt``. Motion capture
  is far noisier than a gyro once differentiated (about 2 to 3 deg/s per sample on BROAD, against
  0.1 deg/s of its gyro), so the rate is smoothed zero-phase by the course's low-pass with a -3 dB
  bandwidth of ``SMOOTH_HZ``. ``lesson03.true_angular_acceleration`` differentiates it once more.
* **Linear acceleration** (``extras["lin_acc"]``, m/s^2, world frame) from the reference position
  ``ref_pos``: the second derivative of a Savitzky-Golay fit (cubic, ``POS_WINDOW_S`` wide).
* **Sensor figures.** The simulator's datasheet (ICM-20948) for a simulated recording; otherwise
  noise densities are measured at rest, the field strength is the radius of the sphere fitted to
  the sweep, and the true magnetometer distortion is stood in for by the ellipsoid fit.

Derived arrays are NaN where their source is missing, as ``ref_quat`` is.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy.signal import savgol_filter
from scipy.spatial.transform import Rotation, Slerp

from .. import filters, frequency
from ..coverage import sphere_fit
from ..drift import detect_stationary, quiet_span, steady_field_span
from ..magnetometer import Calibration, calibrate_ellipsoid
from ..noise import density_from_psd, psd
from ..recordings.frames import still_spans
from ..recordings.recording import Recording
from ..recordings.simulate import BERLIN, ICM20948, course_script, script_poses
from ..rotations import quat_to_euler, quat_to_matrix
from ..tilt import tilt_exact
from ..validate import IMULabError

#: The role -> the course recording's segment name.
COURSE_NAMES = {"rest": "rest", "tilts": "tilts", "accelerating": "accelerating", "yaw_turns": "yaw_turns",
                "sweep": "figure8", "rest_end": "rest_end"}
WHAT = {"rest": "rest", "tilts": "quiet motion (tilts)", "accelerating": "accelerating motion",
        "yaw_turns": "yaw turns", "sweep": "calibration sweep (figure-8)", "rest_end": "closing rest"}
MAX_GAP_S = 0.1  # s: longer gaps in the reference are not filled
SMOOTH_HZ = 20.0  # Hz: -3 dB bandwidth of the zero-phase smoothing of a reference-derived rate
POS_WINDOW_S = 0.2  # s: Savitzky-Golay window for the second derivative of the position


@dataclass(frozen=True)
class Parts:
    """The segment names (of the chosen recording) that play each role, and what the recording has.

    ``truth``: it has a reference attitude; ``scripted``: it is the simulated course session, whose
    scripted times and poses some cells quote; ``simulated``: made by the simulator (its sensor is
    the ICM-20948 of the datasheet); ``standins``: the lines :func:`choose` printed.
    """

    rest: str
    tilts: str
    accelerating: str
    yaw_turns: str
    sweep: str
    rest_end: str | None
    truth: bool
    scripted: bool
    simulated: bool
    standins: tuple[str, ...] = field(default=())

    @property
    def groups(self) -> dict[str, tuple[str, ...]]:
        """Segment groups for ``fusion.rms_table`` and ``fusion.tradeoff``: quiet and accelerating motion."""
        return {"quiet": tuple(dict.fromkeys((self.tilts, self.yaw_turns))), "accelerating": (self.accelerating,)}

    def compare(self, what: str) -> bool:
        """True if the recording has a ground truth; otherwise print that ``what`` is skipped."""
        if not self.truth:
            print(f"No ground truth in this recording (rec.ref_quat is None): {what} skipped.")
        return self.truth

    def scripted_only(self, what: str) -> bool:
        """True on the simulated course session; otherwise print that ``what`` (a part of its script) is skipped."""
        if not self.scripted:
            print(f"Skipped: {what}, a part of the simulated course session's script, which this recording "
                  "does not follow.")
        return self.scripted


def _course_spans() -> dict[str, tuple[float, float]]:
    return script_poses(course_script(), np.zeros(1))[1]


def _is_scripted(rec: Recording) -> bool:
    spans = _course_spans()
    return rec.simulated and all(
        k in rec.segments and np.allclose(rec.segments[k], v, atol=0.05) for k, v in spans.items())


def _runs(ok: np.ndarray) -> list[tuple[int, int]]:
    """Runs of True in ``ok`` as (start, stop) index pairs."""
    d = np.diff(np.r_[0, ok.astype(np.int8), 0])
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


def fill_reference_gaps(t, ref_quat, max_gap_s: float = MAX_GAP_S) -> np.ndarray:
    """``ref_quat`` (N, 4) with interior gaps (NaN rows) up to ``max_gap_s`` filled by slerp; longer ones kept."""
    q = np.array(ref_quat, dtype=float)
    ok = np.all(np.isfinite(q), axis=1)
    for a, b in _runs(~ok):
        if a == 0 or b == len(q) or t[b] - t[a - 1] > max_gap_s:
            continue
        ends = Rotation.from_quat(q[[a - 1, b]], scalar_first=True)
        q[a:b] = Slerp([t[a - 1], t[b]], ends)(t[a:b]).as_quat(scalar_first=True)
    return q


def _crop_to_reference(rec: Recording) -> tuple[Recording, str | None]:
    q = fill_reference_gaps(rec.t, rec.ref_quat)
    runs = _runs(np.all(np.isfinite(q), axis=1))
    if not runs:
        raise IMULabError(f"recording {rec.name!r}: its reference (ref_quat) is NaN everywhere; "
                          "set rec.ref_quat = None to use it without ground truth")
    n_nan = int(np.sum(~np.all(np.isfinite(rec.ref_quat), axis=1)))
    if n_nan == 0:
        return rec, None
    longest = max(runs, key=lambda r: r[1] - r[0])
    # the lessons need a rest at the start (bias, noise): prefer the longest stretch that begins in
    # the recording's first still stretch over a longer one that begins in the middle of a motion
    first = _still(rec, 0)
    at_rest = [r for r in runs if first is not None and rec.t[r[0]] <= first[1] - 1.0]
    a, b = max(at_rest, key=lambda r: r[1] - r[0]) if at_rest else longest
    out = rec.between(rec.t[a], rec.t[b - 1])
    out.ref_quat = q[a:b]
    filled = int(np.sum(~np.all(np.isfinite(rec.ref_quat[a:b]), axis=1)))
    why = "the longest stretch with it"
    if (a, b) != longest:
        why = (f"the longest stretch with it that begins at rest ({rec.t[longest[0]]:.2f} s to "
               f"{rec.t[longest[1] - 1]:.2f} s is longer but begins in motion)")
    line = (f"reference: missing in {n_nan} rows ({100 * n_nan / len(rec):.1f} %); the lesson uses "
            f"{rec.t[a]:.2f} s to {rec.t[b - 1]:.2f} s, {why}"
            + (f" ({filled} rows in gaps under {MAX_GAP_S:g} s filled by slerp)" if filled else ""))
    return out, line


def reference_rates(t, ref_quat, smooth_hz: float | None = SMOOTH_HZ) -> np.ndarray:
    """Body rates (rad/s, (N, 3), body axes) from a reference attitude (quaternions body -> world).

    Central differences of the attitude (one-sided at the ends), see the module docstring;
    NaN where a neighbouring reference row is NaN. ``smooth_hz``: -3 dB bandwidth (Hz) of
    the zero-phase low-pass applied to each stretch without gaps (None: not smoothed).
    """
    t = np.asarray(t, dtype=float)
    q = np.asarray(ref_quat, dtype=float)
    if q.shape != (t.size, 4) or t.size < 3:
        raise IMULabError(f"ref_quat must have shape ({t.size}, 4) for {t.size} time stamps (at least 3); "
                          f"got {q.shape}")
    ok = np.all(np.isfinite(q), axis=1)
    prev, nxt = np.r_[0, np.arange(t.size - 1)], np.r_[np.arange(1, t.size), t.size - 1]
    good = ok[prev] & ok[nxt]
    w = np.full((t.size, 3), np.nan)
    rot = Rotation.from_quat(np.where(ok[:, None], q, [1.0, 0, 0, 0]), scalar_first=True)
    i = np.flatnonzero(good)
    w[i] = (rot[prev[i]].inv() * rot[nxt[i]]).as_rotvec() / (t[nxt[i]] - t[prev[i]])[:, None]
    if smooth_hz is not None:
        fs = 1.0 / float(np.median(np.diff(t)))
        low = filters.discretize(filters.lowpass(frequency.wn_for_bandwidth(2 * np.pi * smooth_hz)), fs)
        for a, b in _runs(np.all(np.isfinite(w), axis=1)):
            if b - a > 30:  # filtfilt needs a few times the filter's length
                w[a:b] = filters.apply_zero_phase_acausal(low, w[a:b])
    return w


def linear_acceleration(t, pos, window_s: float = POS_WINDOW_S) -> np.ndarray:
    """World-frame linear acceleration (m/s^2, (N, 3)) from positions (m): Savitzky-Golay second derivative.

    Gaps up to ``MAX_GAP_S`` are bridged linearly first; cubic fits over ``window_s`` on each
    stretch without gaps; NaN elsewhere.
    """
    t = np.asarray(t, dtype=float)
    p = np.array(pos, dtype=float)
    ok = np.all(np.isfinite(p), axis=1)
    for a, b in _runs(~ok):
        if a > 0 and b < len(p) and t[b] - t[a - 1] <= MAX_GAP_S:
            for k in range(3):
                p[a:b, k] = np.interp(t[a:b], t[[a - 1, b]], p[[a - 1, b], k])
    dt = float(np.median(np.diff(t)))
    n = max(5, int(round(window_s / dt)) | 1)
    a = np.full(p.shape, np.nan)
    for i0, i1 in _runs(np.all(np.isfinite(p), axis=1)):
        if i1 - i0 >= n:
            a[i0:i1] = savgol_filter(p[i0:i1], n, 3, deriv=2, delta=dt, axis=0)
    return a


def _still(rec: Recording, which: int, why: list | None = None) -> tuple[float, float] | None:
    try:
        if rec.gyr is None:  # no gyroscope: still stretches from the accelerometer alone
            segs = [(float(rec.t[a]), float(rec.t[b - 1])) for a, b in still_spans(rec.t, rec.acc, min_duration=1.0)]
        else:
            segs = detect_stationary(rec.gyr, rec.acc, rec.t).segments
    except IMULabError:
        return None
    if which == 0:
        span = segs[0] if segs and segs[0][0] <= rec.t[0] + 1.0 else None
    else:
        span = segs[-1] if len(segs) > 1 else None
    return None if span is None else _quiet(rec, span, why)


def _quiet(rec: Recording, span: tuple[float, float], why: list | None = None) -> tuple[float, float]:
    """``span`` without the edge of a motion (``drift.quiet_span``, from the gyro) and without a change of the
    field strength (``drift.steady_field_span``, a magnet brought near a still sensor) at its ends; the
    latter, if it cuts, is described in ``why``."""
    inside = rec.between(*span)
    if len(inside) < 10:
        return span
    i0, i1 = quiet_span(inside.gyr, inside.t) if inside.gyr is not None else (0, len(inside))
    if inside.mag is not None:
        j0, j1 = steady_field_span(inside.mag[i0:i1], inside.t[i0:i1])
        if why is not None and (j0, j1) != (0, i1 - i0):
            m = np.linalg.norm(inside.mag[i0:i1], axis=1)
            level, cut = float(np.median(m[j0:j1])), np.r_[m[:j0], m[j1:]]
            why.append(f"|m| {level:.1f} uT while still, then as far as {cut[np.argmax(np.abs(cut - level))]:.1f} uT")
        i0, i1 = i0 + j0, i0 + j1
    return float(inside.t[i0]), float(inside.t[i1 - 1])


def _trim_to_still(rec: Recording, name: str, which: int) -> str | None:
    """Cut a named rest segment to the still stretch inside it (in place); the line to print, if it changed.

    A segment named "rest" in a file is what its maker marked, not what the sensor saw: BROAD's
    movement flag, for one, starts a little after the motion does. The still stretch is found
    from the gyroscope and accelerometer (``drift.detect_stationary``) inside the segment, without the
    edge of a motion or a change of the field strength at its ends (:func:`_quiet`).
    """
    a, b = rec.segments[name]
    inside = rec.between(a, b)
    if len(inside) < 10:
        return None
    why: list[str] = []
    span = _still(inside, which, why)
    if span is None:
        if which != 0 and not _still(inside, 0):
            return None
        span = _still(inside, 0, why)
    if span is None or (span[0] - a < 0.05 and b - span[1] < 0.05):
        return None
    rec.segments[name] = span
    what = f"motion or a change of the magnetic field ({why[-1]})" if why else "motion"
    return (f"{WHAT['rest' if which == 0 else 'rest_end']}: segment {name!r} ({a:.1f} s to {b:.1f} s) holds {what} "
            f"at its {'end' if which == 0 else 'start'}; its still part, {span[0]:.1f} s to {span[1]:.1f} s, is used")


def choose(rec: Recording, verbose: bool = True) -> tuple[Recording, Parts]:
    """The recording a lesson runs on, and the segment that plays each role (see the module docstring).

    Returns a copy with the stand-in segments and derived extras added (and, for a reference
    with gaps, cut to its longest stretch with a reference) and the :class:`Parts`. Prints
    one line for each stand-in or derived quantity, nothing for the course recording.
    """
    if not isinstance(rec, Recording):
        raise IMULabError(f"choose needs an imu_lab.Recording; got {type(rec).__name__}. Load one with "
                          "imu_lab.course_recording(), imu_lab.load_broad(2) or imu_lab.load_phyphox(path)")
    lines = []
    # a copy: the caller's recording stays as it was
    rec = replace(rec, segments=dict(rec.segments), extras=dict(rec.extras), check_units=False)
    if rec.ref_quat is not None:
        rec, line = _crop_to_reference(rec)
        lines += [line] if line else []
    names = {}
    scripted = _is_scripted(rec)
    for role, course in COURSE_NAMES.items():
        if course in rec.segments:
            names[role] = course
            if role in ("rest", "rest_end") and not scripted:
                line = _trim_to_still(rec, course, 0 if role == "rest" else -1)
                lines += [line] if line else []
            continue
        if role in ("rest", "rest_end"):
            span = _still(rec, 0 if role == "rest" else -1)
            if span is None and role == "rest":
                raise IMULabError(f"recording {rec.name!r} has no rest at its start, which the lessons need (bias, "
                                  "noise); record a few seconds still first, or name it: segments={'rest': (t0, t1)}")
            if span is None:
                names[role] = None
                lines.append(f"{WHAT[role]}: none in this recording; the cells that use it leave it out")
                continue
            seg = names[role] = "still" if role == "rest" else "still_end"
            rec.segments[seg] = span
            lines.append(f"{WHAT[role]}: no segment {course!r}; the still stretch found from {span[0]:.1f} s "
                         f"to {span[1]:.1f} s stands in (segment {seg!r})")
        elif "movement" in rec.segments:
            names[role] = "movement"
            lines.append(f"{WHAT[role]}: no segment {course!r}; segment 'movement' stands in")
        else:
            names[role] = "all"
            rec.segments["all"] = (float(rec.t[0]), float(rec.t[-1]))
            lines.append(f"{WHAT[role]}: no segment {course!r}; the whole recording stands in (segment 'all')")
    if rec.ref_quat is not None and "true_gyr" not in rec.extras:
        rec.extras["true_gyr"] = reference_rates(rec.t, rec.ref_quat)
        lines.append(f"true body rate: derived from the reference attitude (central differences, smoothed at "
                     f"{SMOOTH_HZ:g} Hz, zero-phase)")
    if "ref_pos" in rec.extras and "lin_acc" not in rec.extras:
        rec.extras["lin_acc"] = linear_acceleration(rec.t, rec.extras["ref_pos"])
        lines.append(f"linear acceleration: derived from the reference position (second derivative, "
                     f"Savitzky-Golay over {POS_WINDOW_S:g} s)")
    if rec.ref_quat is None:
        lines.append("ground truth: none (rec.ref_quat is None); the comparisons with it are skipped")
    if rec.gyr is None:
        lines.append("gyroscope: none in this recording (rec.gyr is None); lessons 01, 05 and 06 need none, "
                     "lessons 00, 02, 03, 04 and 07 do: record with the gyroscope for those")
    if verbose:
        for line in lines:
            print(line)
    return rec, Parts(**names, truth=rec.ref_quat is not None, scripted=scripted,
                      simulated=rec.simulated, standins=tuple(lines))


def with_gyro(rec: Recording, part, lesson: str, motion: str) -> tuple[Recording, Parts]:
    """``(rec, part)`` unchanged if ``rec`` has a gyroscope; otherwise, said in one sentence, the course's
    simulated session and its parts, so that a lesson built on the gyro's rates still runs. ``motion``
    says what to record instead."""
    if rec.gyr is not None:
        return rec, part
    from pathlib import Path

    from ..recordings.recording import load_recording

    course = Path(__file__).resolve().parents[2] / "data" / "sim_course.npz"  # imu_lab.course_recording()'s file
    print(f"This recording has no gyroscope (rec.gyr is None), and lesson {lesson} works on the gyroscope's rates, so "
          f"the cells below run on the course's simulated session instead; for your own data, record again with "
          f"the gyroscope on ({motion}).")
    return choose(load_recording(course), verbose=False)


# --------------------------------------------------------------------------------------
# Figures of the sensor that a real recording does not come with
# --------------------------------------------------------------------------------------
def noise_density(rec: Recording, part: Parts, sensor: str = "gyr") -> float:
    """White-noise density of the gyroscope (rad/s/sqrt(Hz)) or accelerometer (m/s^2/sqrt(Hz)).

    The simulator's datasheet figure for a simulated recording; otherwise the mean over the
    axes of ``noise.density_from_psd`` on the rest segment (printed).
    """
    if sensor not in ("gyr", "acc"):
        raise IMULabError(f"sensor must be 'gyr' or 'acc'; got {sensor!r}")
    if rec.simulated:
        return (ICM20948.gyro if sensor == "gyr" else ICM20948.accel).noise_density
    rest = rec.segment(part.rest)
    f, p = psd(getattr(rest, sensor), rest.fs, seconds=1.0)
    n = float(np.mean(density_from_psd(f, p)))
    unit, scale = ("deg/s/sqrt(Hz)", np.degrees(1.0)) if sensor == "gyr" else ("m/s^2/sqrt(Hz)", 1.0)
    print(f"{'gyroscope' if sensor == 'gyr' else 'accelerometer'} noise density: no datasheet for this "
          f"recording; measured at rest {n * scale:.4f} {unit}")
    return n


def field_strength(rec: Recording, m=None) -> float:
    """The Earth's field strength F (uT) where the recording was made.

    The simulation's (``simulate.BERLIN``) for a simulated recording; otherwise the radius
    of the sphere fitted to the readings ``m`` (N, 3) (printed; a field model for the place
    gives the real F).
    """
    if rec.simulated:
        return BERLIN.total_uT
    if m is None:
        raise IMULabError("a recording that is not simulated needs its sweep readings m to estimate F")
    F = sphere_fit(m)[1]
    print(f"field strength F: not known for this recording; the sphere fitted to the sweep gives {F:.1f} uT")
    return F


def true_distortion(rec: Recording, m, F: float) -> tuple[np.ndarray, np.ndarray]:
    """The true hard iron h (uT) and soft-iron correction S of the magnetometer.

    The simulator's (``S = D^-1`` from its distortion ``ICM20948.mag.D``) for a simulated recording; otherwise the
    ellipsoid fit of the readings ``m`` stands in (printed), so the fit's own errors read 0.
    """
    if rec.simulated:
        return ICM20948.mag.h, np.linalg.inv(ICM20948.mag.D)
    fit = calibrate_ellipsoid(m, field_uT=F, check="off")
    print("true distortion: not known for this recording; the ellipsoid fit of the whole sweep stands in "
          "(its own errors read 0)")
    return fit.h, fit.S


def simulator_calibration(rec: Recording, cal: Calibration) -> Calibration:
    """The calibration for a session simulated on the course's board: ``cal`` if ``rec`` is
    simulated too (same board), else the simulator's exact one (printed)."""
    if rec.simulated:
        return cal
    print("the simulated session below uses the course's simulated board, not this recording's: "
          "it is calibrated with the simulator's own distortion")
    return Calibration(h=ICM20948.mag.h, S=np.linalg.inv(ICM20948.mag.D), method="the simulator's distortion")


def tilt_at(rec: Recording, idx=None) -> tuple[np.ndarray, np.ndarray]:
    """Roll and pitch (rad) at samples ``idx`` (all if None): the reference's, or else the accelerometer's (printed)."""
    idx = np.arange(len(rec)) if idx is None else np.asarray(idx)
    if rec.ref_quat is not None:
        phi, theta, _ = quat_to_euler(rec.ref_quat[idx])
        return phi, theta
    print("tilt: no reference in this recording; the accelerometer's (tilt_exact) stands in")
    return tilt_exact(rec.acc[idx])


def z_up(rec: Recording, idx=None) -> np.ndarray:
    """Cosine of the angle between the body z axis and the vertical at samples ``idx``.

    From the reference attitude, or else from the accelerometer's direction (printed).
    """
    idx = np.arange(len(rec)) if idx is None else np.asarray(idx)
    if rec.ref_quat is not None:
        return quat_to_matrix(rec.ref_quat[idx])[:, 2, 2]
    print("body z against the vertical: no reference in this recording; the accelerometer's direction stands in")
    a = rec.acc[idx]
    return a[:, 2] / np.linalg.norm(a, axis=1)


def bias_lab(rec: Recording, part: Parts) -> tuple[Recording, np.ndarray]:
    """The stretch for lesson 02's bias exercise and its true yaw (rad, unwrapped).

    On the course session 49 s to 81 s (rocking, sliding, one level turn); otherwise the
    rest segment, where the yaw stays put (the reference's, or a constant 0 without one).
    """
    if part.scripted:
        lab = rec.between(49.0, 81.0)
    else:
        lab = rec.segment(part.rest)
        print(f"bias exercise: the rest segment ({lab.t[0]:.1f} s to {lab.t[-1]:.1f} s) stands in for the course "
              "session's stretch; the yaw stays put there")
    if lab.ref_quat is None:
        return lab, np.zeros(len(lab))
    return lab, np.unwrap(quat_to_euler(lab.ref_quat)[2])


def peak_speed(seg: Recording) -> float | None:
    """Largest speed (m/s) reached in ``seg`` from rest at its start: ``max |integral of lin_acc dt|``.

    None (printed) when the recording has no linear acceleration (``extras["lin_acc"]``).
    """
    if "lin_acc" not in seg.extras:
        print("linear acceleration: none in this recording (no extras['lin_acc'] or ref_pos); "
              "the acceleration leak is left out")
        return None
    from scipy.integrate import cumulative_trapezoid

    return float(np.max(np.abs(cumulative_trapezoid(seg.extras["lin_acc"], seg.t, axis=0, initial=0.0))))


__all__ = ["COURSE_NAMES", "Parts", "bias_lab", "choose", "field_strength", "fill_reference_gaps",
           "linear_acceleration", "noise_density", "peak_speed", "reference_rates", "simulator_calibration",
           "tilt_at", "true_distortion", "with_gyro", "z_up"]
