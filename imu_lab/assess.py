"""Assessment answer keys: each lesson's lab questions answered from the recording in use.

Every lesson has a lab sheet with assessment questions (``labs/NN_name.md``). The
instructor's answer key is computed here, from whatever recording the class used (the
simulated session, a BROAD trial, a phone export), with the same package functions and
the same steps the lesson notebook uses, so it stays right on any recording::

    from imu_lab import assess
    key = assess.key_03(rec)            # {"Q1": Answer, "Q2": Answer, ...}
    print(assess.format_key("03", key, rec))
    assess.print_key("03", rec)         # the same in one call

or, in a terminal, ``python course.py key 03 [--recording path]``.

An :class:`Answer` holds the printed lines and the numbers behind them (``values``, in
the units their names say: ``_deg`` degrees, ``_dps`` deg/s, ``_ms`` milliseconds,
``_pct`` percent, ``_uT`` microtesla; rad/s and rad/s^2 for rates and angular
accelerations unless named otherwise). A question the recording cannot answer (a phone
has no ground truth) gets ``missing``, a sentence that says what it lacks, instead of an
error.

The keys of lessons 01 to 07 take the recording exactly as the lessons do, through
:func:`imu_lab.lessons.choose`: a reference with gaps is cut to its longest stretch, a
segment the recording lacks gets the lesson's stand-in (a BROAD trial has only ``rest``,
``movement`` and ``rest_end``: ``movement`` stands in for the others), and the true body
rate and linear acceleration are derived from the reference where the recording lacks
them. Each answer says in ``notes`` which stand-ins it used.

Units and frames are the package's (:mod:`imu_lab.conventions`): body frame, world NWU,
attitude ``R = Rz(psi) Ry(theta) Rx(phi)``, roll and pitch by the exact ``atan2`` form.
"""

from __future__ import annotations

import contextlib
import io
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import filters, fusion, gyro, lessons, noise
from . import heading as hd
from . import magnetometer as mag
from .conventions import G, wrap_angle
from .datasets import reference_check
from .recording import Recording
from .rotations import Rx, Ry, quat_angle, quat_conj, quat_rotate, quat_to_euler
from .tilt import tilt_course, tilt_exact
from .validate import IMULabError

#: The lessons with an answer key: number -> (notebook name, title).
LESSONS = {
    "00": ("00_start_here", "Start here"),
    "01": ("01_tilt_from_gravity", "Tilt from gravity"),
    "02": ("02_gyro_integration_and_drift", "Gyroscope: rates, integration and drift"),
    "03": ("03_filter_bandwidth_bode", "Filter bandwidth with Bode plots"),
    "04": ("04_angular_acceleration", "Angular acceleration from the gyroscope"),
    "05": ("05_magnetometer_calibration", "Magnetometer calibration"),
    "06": ("06_heading", "Heading from the magnetometer"),
    "07": ("07_complementary_filter", "The complementary filter"),
    "08": ("08_your_own_recordings", "Your own recordings"),
}

#: Used in place of a lesson's segment when a recording lacks it (BROAD's one motion segment).
FALLBACK_SEGMENT = "movement"


@dataclass
class Answer:
    """One question's answer: ``lines`` to print, ``values`` behind them, or why it is ``missing``."""

    question: str
    lines: list[str] = field(default_factory=list)
    values: dict[str, object] = field(default_factory=dict)
    missing: str = ""
    notes: list[str] = field(default_factory=list)

    @property
    def available(self) -> bool:
        return not self.missing


class _Missing(Exception):
    """The recording lacks what a question needs (the message says what)."""


# --------------------------------------------------------------------------------------
# Helpers: what a recording has, and one question at a time
# --------------------------------------------------------------------------------------
def _recording(rec) -> None:
    if not isinstance(rec, Recording):
        raise IMULabError(f"an answer key is computed from an imu_lab.Recording; got {type(rec).__name__} "
                          "(load one with imu_lab.course_recording(), load_recording, load_phyphox or load_broad)")


def _has(rec: Recording) -> str:
    return ", ".join(rec.segments) or "none"


def _part(rec: Recording, name: str, notes: list[str], fallback: bool = True) -> Recording:
    """Segment ``name``, or ``movement`` in its place (noted), or :class:`_Missing`."""
    if name in rec.segments:
        return rec.segment(name)
    if fallback and FALLBACK_SEGMENT in rec.segments:
        notes.append(f"this recording has no {name!r} segment; the key used {FALLBACK_SEGMENT!r} in its place")
        return rec.segment(FALLBACK_SEGMENT)
    raise _Missing(f"needs a {name!r} segment; this recording has: {_has(rec)} "
                   f"(name one with --segment {name}=T0:T1, times in s)")


def _chooser(rec: Recording) -> Callable[[list[str]], tuple[Recording, lessons.Parts]]:
    """``get(notes) -> (rec, part)``: the recording and its parts as the lessons choose them, chosen once.

    :func:`imu_lab.lessons.choose` does it; a reference it cut to its longest stretch is noted
    in each answer, and a recording it refuses raises its :class:`IMULabError` in each question.
    """
    box: list = []

    def get(notes: list[str]) -> tuple[Recording, lessons.Parts]:
        if not box:
            try:
                box.append(lessons.choose(rec, verbose=False))
            except IMULabError as err:
                box.append(err)
        if isinstance(box[0], IMULabError):
            raise box[0]
        r, part = box[0]
        notes += [line for line in part.standins if line.startswith("reference:") and line not in notes]
        return r, part

    return get


def _role(r: Recording, part: lessons.Parts, role: str, notes: list[str]) -> Recording:
    """The segment that plays ``role`` (``lessons.COURSE_NAMES``) in the lessons, its stand-in noted."""
    name, course = getattr(part, role), lessons.COURSE_NAMES[role]
    if name is None:
        raise _Missing(f"needs a {lessons.WHAT[role]} segment ({course!r}); this recording has none "
                       f"(it has: {_has(r)}; name one with --segment {course}=T0:T1, times in s)")
    if name != course:
        notes.append(f"this recording has no {course!r} segment; the key used {name!r} in its place, as the "
                     "lesson does")
    return r.segment(name)


def _said(notes: list[str], fn: Callable, *args, **kwargs):
    """``fn(*args, **kwargs)`` for a lessons helper that prints what it stood in: its lines become notes."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        result = fn(*args, **kwargs)
    notes += [line for line in out.getvalue().splitlines() if line.strip()]
    return result


def _needs_reference(rec: Recording) -> None:
    if rec.ref_quat is None:
        raise _Missing("needs the ground-truth attitude (ref_quat): the simulated session or a BROAD trial has it, "
                       "a phone recording does not")


def _needs_mag(rec: Recording) -> None:
    if rec.mag is None:
        raise _Missing("needs a magnetometer channel (mag)")


def _finite_ref(r: Recording) -> np.ndarray:
    """Rows (N,) bool with a reference (BROAD loses it when the cameras lose the body)."""
    ok = np.all(np.isfinite(r.ref_quat), axis=1)
    if not ok.any():
        raise _Missing(f"{r.name!r} has no row with a reference (ref_quat is NaN throughout)")
    return ok


def _longest_referenced(r: Recording, notes: list[str]) -> Recording:
    """``r`` itself when every row has a reference, else its longest stretch that has one (noted)."""
    ok = _finite_ref(r)
    if ok.all():
        return r
    edges = np.diff(np.concatenate([[0], ok.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    k = int(np.argmax(stops - starts))
    t0, t1 = float(r.t[starts[k]]), float(r.t[stops[k] - 1])
    notes.append(f"the reference has gaps ({100 * (1 - ok.mean()):.1f} % of rows); the key used its longest "
                 f"stretch without one, {t0:.2f} s to {t1:.2f} s")
    return r.between(t0, t1)


def _answer(question: str, compute: Callable[[list[str]], tuple[list[str], dict]]) -> Answer:
    """Run one question; a recording that lacks something gives ``missing``, warnings become notes."""
    notes: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            lines, values = compute(notes)
        except _Missing as why:
            return Answer(question, missing=str(why), notes=notes)
        except IMULabError as err:
            return Answer(question, missing=f"the package refused this recording: {err}", notes=notes)
    notes += [f"warning: {w.message}" for w in caught]
    return Answer(question, lines, values, notes=notes)


def _deg(x) -> np.ndarray:
    return np.degrees(np.asarray(x, dtype=float))


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def _fmt3(v, fmt: str) -> str:
    return "[" + ", ".join(format(float(x), fmt) for x in v) + "]"


def _tilt_errors(r: Recording) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Errors (deg) of the course and the exact form against the reference, on rows that have one."""
    ok = _finite_ref(r)
    phi_ref, theta_ref, _ = quat_to_euler(r.ref_quat[ok])
    out = {}
    for name, f in (("course", tilt_course), ("exact", tilt_exact)):
        phi, theta = f(r.acc[ok])
        out[name] = (_deg(wrap_angle(phi - phi_ref)), _deg(theta - theta_ref))
    return out


# --------------------------------------------------------------------------------------
# 00 Start here
# --------------------------------------------------------------------------------------
def key_00(rec: Recording) -> dict[str, Answer]:
    """Lesson 00: what the recording holds; what a still accelerometer and gyroscope read."""
    _recording(rec)

    def q1(notes):
        segs = {k: (round(a, 2), round(b, 2)) for k, (a, b) in rec.segments.items()}
        lines = [f"{len(rec)} samples, {rec.duration:.1f} s at {rec.fs:.1f} Hz; "
                 + (f"magnetometer at {rec.mag_rate:.1f} Hz" if rec.mag_rate else
                    ("magnetometer on every row" if rec.mag is not None else "no magnetometer")),
                 "simulated (the digital twin)" if rec.simulated else "real data",
                 "segments (s): " + (", ".join(f"{k} {a:g}-{b:g}" for k, (a, b) in segs.items()) or "none"),
                 "ground truth (ref_quat): " + ("yes" if rec.ref_quat is not None else "no")]
        return lines, {"n": len(rec), "duration_s": rec.duration, "fs_hz": rec.fs, "mag_rate_hz": rec.mag_rate,
                       "simulated": rec.simulated, "segments": segs}

    def q2(notes):
        rest = _part(rec, "rest", notes, fallback=False)
        a = rest.acc.mean(axis=0)
        up = int(np.argmax(np.abs(a)))
        lines = [f"mean reading over {rest.duration:.1f} s at rest: {_fmt3(a, '+.3f')} m/s^2, "
                 f"|a| = {np.linalg.norm(a):.3f} m/s^2 (g = {G:.5f})",
                 f"the up axis is {'+-'[int(a[up] < 0)]}{'xyz'[up]}: at rest the accelerometer reads the reaction to "
                 "gravity, +g on the axis that points up"]
        return lines, {"acc_mean": a, "acc_norm": float(np.linalg.norm(a)), "up_axis": up}

    def q3(notes):
        rest = _part(rec, "rest", notes, fallback=False)
        w = _deg(rest.gyr.mean(axis=0))
        lines = [f"mean gyro reading at rest: {_fmt3(np.round(w, 3), '+.3f')} deg/s; the body is still, so this is "
                 "the gyro's bias (lesson 02 removes it)"]
        return lines, {"gyr_mean_dps": w}

    return {"Q1": _answer("What the recording holds", q1),
            "Q2": _answer("The accelerometer at rest", q2),
            "Q3": _answer("The gyroscope at rest", q3)}


# --------------------------------------------------------------------------------------
# 01 Tilt from gravity
# --------------------------------------------------------------------------------------
def key_01(rec: Recording) -> dict[str, Answer]:
    """Lesson 01: roll and pitch at rest, their noise and offset, the two forms in the tilts, acceleration."""
    _recording(rec)
    get = _chooser(rec)

    def q1(notes):
        r, part = get(notes)
        rest = _role(r, part, "rest", notes)
        phi, theta = _deg(tilt_exact(rest.acc.mean(axis=0)))
        lines = [f"from the mean reading over {rest.duration:.1f} s at rest (exact form): roll {phi:+.2f} deg, "
                 f"pitch {theta:+.2f} deg"]
        values = {"roll_deg": float(phi), "pitch_deg": float(theta)}
        if rest.ref_quat is not None:
            e_phi, e_theta = _tilt_errors(rest)["exact"]
            lines.append(f"against the reference: roll error mean {e_phi.mean():+.2f} deg, std {e_phi.std():.2f} deg; "
                         f"pitch error mean {e_theta.mean():+.2f} deg, std {e_theta.std():.2f} deg")
            values.update(roll_err_mean_deg=float(e_phi.mean()), roll_err_std_deg=float(e_phi.std()),
                          pitch_err_mean_deg=float(e_theta.mean()), pitch_err_std_deg=float(e_theta.std()))
        else:
            notes.append("no reference: the errors against the truth are left out")
        return lines, values

    def q2(notes):
        r, part = get(notes)
        rest = _role(r, part, "rest", notes)
        sigma = rest.acc.std(axis=0)
        phi, theta = tilt_exact(rest.acc)
        pred_roll, pred_pitch = _deg(sigma[1] / G), _deg(sigma[0] / G)
        lines = [f"accelerometer noise at rest (std per sample): {_fmt3(np.round(sigma, 4), '.4f')} m/s^2",
                 f"predicted noise of one sample's roll sigma_y/g = {pred_roll:.2f} deg, pitch sigma_x/g = "
                 f"{pred_pitch:.2f} deg; observed std of the estimates: roll {_deg(np.std(phi)):.2f} deg, "
                 f"pitch {_deg(np.std(theta)):.2f} deg",
                 "averaging n samples divides the noise by sqrt(n); it does not touch the offset (bias)"]
        values = {"acc_std": sigma, "pred_roll_noise_deg": float(pred_roll), "pred_pitch_noise_deg": float(pred_pitch),
                  "roll_noise_deg": float(_deg(np.std(phi))), "pitch_noise_deg": float(_deg(np.std(theta)))}
        if rest.ref_quat is not None:
            ok = _finite_ref(rest)
            expected = quat_rotate(quat_conj(rest.ref_quat[ok]), [0.0, 0.0, G])  # what the true attitude predicts
            bias = (rest.acc[ok] - expected).mean(axis=0)
            lines.append(f"offset from the accelerometer's bias: roll b_y/g = {_deg(bias[1] / G):+.2f} deg, "
                         f"pitch -b_x/g = {_deg(-bias[0] / G):+.2f} deg")
            values.update(roll_offset_deg=float(_deg(bias[1] / G)), pitch_offset_deg=float(_deg(-bias[0] / G)))
        return lines, values

    def q3(notes):
        r, part = get(notes)
        _needs_reference(r)
        tilts = _role(r, part, "tilts", notes)
        lines, values = [], {}
        for name, (e_phi, e_theta) in _tilt_errors(tilts).items():
            worst = max(np.abs(e_phi).max(), np.abs(e_theta).max())
            lines.append(f"{name:6s} form: RMS error roll {_rms(e_phi):5.2f} deg, pitch {_rms(e_theta):5.2f} deg; "
                         f"worst {worst:5.2f} deg")
            values.update({f"{name}_rms_roll_deg": _rms(e_phi), f"{name}_rms_pitch_deg": _rms(e_theta),
                           f"{name}_worst_deg": float(worst)})
        lines.append("the course form adds its rotation-order error where roll and pitch are both large; "
                     "the exact form stays at the rest segment's level (offset plus noise)")
        return lines, values

    def q4(notes):
        r, part = get(notes)
        _needs_reference(r)
        moving = _role(r, part, "accelerating", notes)
        e_phi, e_theta = _tilt_errors(moving)["exact"]
        worst = float(np.hypot(e_phi, e_theta).max())
        lines = [f"worst tilt error while accelerating (exact form): {worst:.1f} deg"]
        values = {"worst_tilt_error_deg": worst}
        if "lin_acc" in moving.extras:
            notes += [line for line in part.standins if line.startswith("linear acceleration:")]
            lin = moving.extras["lin_acc"]
            peak = float(np.hypot(lin[:, 0], lin[:, 1]).max())
            pred = float(_deg(np.arctan(peak / G)))
            lines.append(f"peak horizontal acceleration {peak:.2f} m/s^2 -> predicted atan(a/g) = {pred:.1f} deg")
            values.update(peak_horizontal_acc=peak, predicted_deg=pred)
        else:
            notes.append("no true linear acceleration (extras['lin_acc']) in this recording: only the observed error")
        lines.append("the accelerometer reads any linear acceleration as tilt: gravity's direction is trustworthy "
                     "only on average, when the body does not accelerate")
        return lines, values

    return {"Q1": _answer("Roll and pitch at rest", q1),
            "Q2": _answer("Noise and offset of the tilt estimate at rest", q2),
            "Q3": _answer("The course form against the exact form in the tilts", q3),
            "Q4": _answer("Tilt while the body accelerates", q4)}


# --------------------------------------------------------------------------------------
# 02 Gyroscope: integration and drift
# --------------------------------------------------------------------------------------
def _opening_bias(rec: Recording):
    found = gyro.detect_stationary(rec.gyr, rec.acc, rec.t)
    return found, gyro.estimate_bias(rec.gyr, gyro.segments_mask(rec.t, found.segments[:1]))


def key_02(rec: Recording, stretch: tuple[float, float] | None = None) -> dict[str, Answer]:
    """Lesson 02: the bias from rest, drift with and without it, noise at rest, tuning the bias by hand.

    Question 4 uses the lesson's stretch (:func:`imu_lab.lessons.bias_lab`: 49 s to 81 s of
    the simulated session, the rest segment of any other recording) unless ``stretch``
    (t0, t1 in s, a level yaw motion with a reference) or a segment named ``bias_stretch``
    in the recording is given.
    """
    _recording(rec)
    get = _chooser(rec)

    def q1(notes):
        r, _ = get(notes)
        found, est = _opening_bias(r)
        a, b = found.segments[0]
        lines = [f"first still stretch found: {a:.3f} s to {b:.3f} s ({len(found.segments)} in all)",
                 f"bias (mean reading there): {_fmt3(np.round(_deg(est.bias), 4), '+.4f')} deg/s, standard error "
                 f"{_fmt3(np.round(_deg(est.stderr), 4), '.4f')} deg/s (N / sqrt(T))"]
        return lines, {"stretch_s": (a, b), "bias_dps": _deg(est.bias), "stderr_dps": _deg(est.stderr)}

    def q2(notes):
        r, part = get(notes)
        _needs_reference(r)
        t_rest = _role(r, part, "rest", notes).t[-1]  # the end of the opening rest, as the lesson reads it
        ok = _finite_ref(r)
        i0 = int(np.argmax(ok))
        if i0:
            notes.append(f"the reference starts at t = {r.t[i0]:.2f} s; the integration starts there")
        t, ref = r.t[i0:], r.ref_quat[i0:]
        good = ok[i0:]
        _, est = _opening_bias(r)
        out, values = [], {"rest_s": float(t_rest - t[0])}
        for label, w in (("raw gyro", r.gyr[i0:]), ("bias removed", gyro.remove_bias(r.gyr[i0:], est.bias))):
            err = _deg(quat_angle(gyro.integrate_quat(w, t, ref[0]), np.where(good[:, None], ref, ref[0])))
            at10 = float(err[good & (t <= t[0] + 10.0)][-1])
            at_rest = float(err[good & (t <= t_rest)][-1])
            end = float(err[good][-1])
            after_rest = (f", {at_rest:.2f} deg after the opening rest ({t_rest - t[0]:.0f} s)"
                          if abs(t_rest - t[0] - 10.0) > 0.5 else "")
            out.append(f"{label:12s}: attitude error {at10:.2f} deg after 10 s{after_rest}, {end:.2f} deg after "
                       f"{t[good][-1] - t[0]:.0f} s")
            key = "raw" if label == "raw gyro" else "corrected"
            values.update({f"{key}_err_10s_deg": at10, f"{key}_err_rest_deg": at_rest, f"{key}_err_end_deg": end})
        out.append("a bias b grows an error b t; after removing it, what is left is its uncertainty times t plus "
                   "the angle random walk N sqrt(t), and the bias's slow wander since the rest (if it wanders)")
        return out, values

    def q3(notes):
        r, part = get(notes)
        rest = _role(r, part, "rest", notes)
        f, P = noise.psd(rest.gyr, rest.fs, seconds=1.0)
        dens = _deg(noise.density_from_psd(f, P))
        std = _deg(rest.gyr.std(axis=0))
        p2p = _deg(noise.peak_to_peak(rest.gyr))
        peak = _deg(np.abs(rest.gyr - rest.gyr.mean(axis=0)).max(axis=0))
        lines = [f"noise density from the spectrum: {_fmt3(np.round(dens, 4), '.4f')} deg/s/sqrt(Hz)",
                 f"standard deviation at rest:      {_fmt3(np.round(std, 3), '.3f')} deg/s",
                 f"peak-to-peak at rest:            {_fmt3(np.round(p2p, 3), '.3f')} deg/s",
                 f"peak amplitude |w - mean|:       {_fmt3(np.round(peak, 3), '.3f')} deg/s",
                 "the spectrum at rest is flat: white rate noise, which integrates to an angle random walk"]
        return lines, {"density_dps_rthz": dens, "std_dps": std, "p2p_dps": p2p, "peak_dps": peak}

    def q4(notes):
        r, part = get(notes)
        span = r.segments.get("bias_stretch", stretch)
        if span is None:  # the lesson's own stretch
            lab, yaw = _said(notes, lessons.bias_lab, r, part)
        else:
            _needs_reference(r)
            t0, t1 = span
            if r.t[0] > t0 or r.t[-1] < t1:
                raise _Missing(f"needs the stretch {t0:g} s to {t1:g} s; this recording spans "
                               f"{r.t[0]:.1f} s to {r.t[-1]:.1f} s")
            lab = r.between(t0, t1)
            yaw = np.unwrap(quat_to_euler(lab.ref_quat)[2])
        t, rate = lab.t, lab.gyr[:, 2]
        best = float(_deg(gyro.fit_bias(t, rate, yaw)))
        untuned = gyro.bias_tuning(t, rate, yaw, 0.0)
        by_end = float(_deg(untuned["final_error"])) / lab.duration
        tuned = gyro.bias_tuning(t, rate, yaw, np.radians(by_end))
        if lab.ref_quat is not None:
            tilt = float(_deg(hd.tilt_angle(*quat_to_euler(lab.ref_quat)[:2])).max())
            if tilt > 5.0:
                notes.append(f"the body tilts by up to {tilt:.0f} deg in this stretch: the integral of r alone is the "
                             "yaw only while level, so choose a level stretch (--segment bias_stretch=T0:T1)")
        else:
            notes.append("no reference: the yaw is taken to stay put over the stretch (the rest), as the lesson does")
        lines = [f"stretch {t[0]:.1f} s to {t[-1]:.1f} s: with no bias removed the yaw is "
                 f"{_deg(untuned['final_error']):.2f} deg off at the end -> bias {by_end:.3f} deg/s "
                 f"(least-squares fit: {best:.3f} deg/s)",
                 f"with it the RMS error over the stretch is {_deg(tuned['rms_error']):.2f} deg (with no bias "
                 f"removed: {_deg(untuned['rms_error']):.1f} deg)",
                 "tuned by hand: move the offset until the integrated angle lies on the reference and the error "
                 "stays flat; the final error divided by the duration is the bias"]
        try:
            _, est = _opening_bias(r)
            lines.append(f"the bias from the opening rest: {_deg(est.bias[2]):.3f} deg/s (found without a reference)")
        except IMULabError:
            pass
        return lines, {"bias_fit_dps": best, "bias_end_dps": by_end,
                       "final_error_deg": float(_deg(untuned["final_error"])),
                       "rms_tuned_deg": float(_deg(tuned["rms_error"])),
                       "rms_untuned_deg": float(_deg(untuned["rms_error"]))}

    return {"Q1": _answer("The gyro bias from a still stretch", q1),
            "Q2": _answer("How far the integrated attitude drifts, with and without the bias", q2),
            "Q3": _answer("The gyro's noise at rest", q3),
            "Q4": _answer("How closely the integrated yaw follows the reference, and the bias that makes it", q4)}


# --------------------------------------------------------------------------------------
# 03 Filter bandwidth
# --------------------------------------------------------------------------------------
def _lesson_data(get, notes: list[str], axis: int, window_s: float = 1.0) -> filters.LessonData:
    """The lesson's data for lessons 03 and 04: the sweep (figure-8) and the rest, as the notebooks prepare it."""
    r, part = get(notes)
    _role(r, part, "sweep", notes)
    _role(r, part, "rest", notes)
    return filters.prepare(r, motion=part.sweep, rest=part.rest, axis=axis, window_s=window_s)


def key_03(rec: Recording) -> dict[str, Answer]:
    """Lesson 03 (roll rate p in the figure-8): where to cut, the filter and its effect, the trade, a delay budget."""
    _recording(rec)
    get = _chooser(rec)

    def q1(notes):
        data = _lesson_data(get, notes, axis=0)
        spec = filters.cutoff_from_spectrum(data)
        lines = [f"noise floor at rest {spec['floor']:.2e} (rad/s)^2/Hz (2 sigma^2 / fs = "
                 f"{2 * data.noise_std**2 / data.fs:.2e})",
                 f"the motion's spectrum sinks into it at {spec['edge']:.1f} rad/s ({spec['edge_hz']:.2f} Hz): above "
                 "that the readings are mostly noise, so attenuate there",
                 f"-> wn = {spec['wn']:.1f} rad/s (bandwidth 0.644 wn at the edge), "
                 f"delay {1e3 * 2 / spec['wn']:.0f} ms"]
        return lines, {"floor": spec["floor"], "edge_rad_s": spec["edge"], "edge_hz": spec["edge_hz"],
                       "wn_rad_s": spec["wn"]}

    def q2(notes):
        data = _lesson_data(get, notes, axis=0)
        wn = 50.0
        res = filters.cutoff_study(data, wn=wn)
        lines = [f"H(s) = wn^2 / (s^2 + 2 zeta wn s + wn^2), zeta = 1, wn = {wn:g} rad/s: "
                 f"{wn**2:g} / (s^2 + {2 * wn:g} s + {wn**2:g}); Tustin at {data.fs:g} Hz",
                 f"-3 dB bandwidth: continuous {res['bandwidth']:.2f} rad/s, discrete {res['bandwidth_discrete']:.2f} "
                 "rad/s: the spectrum above it is cut by 12 dB per octave",
                 f"delay: measured {1e3 * res['delay_measured']:.1f} ms, filter {1e3 * res['delay_discrete']:.1f} ms, "
                 f"2 zeta/wn {1e3 * res['delay_theory']:.1f} ms",
                 f"noise at rest: {1e3 * res['noise_raw']:.2f} -> {1e3 * res['noise_filtered']:.2f} mrad/s "
                 f"({100 * res['noise_ratio']:.0f} % left; the filter alone predicts {100 * res['noise_gain']:.0f} %)"]
        values = {"bandwidth": res["bandwidth"], "bandwidth_discrete": res["bandwidth_discrete"],
                  "delay_measured_ms": 1e3 * res["delay_measured"], "delay_discrete_ms": 1e3 * res["delay_discrete"],
                  "noise_raw": res["noise_raw"], "noise_filtered": res["noise_filtered"],
                  "noise_ratio_pct": 100 * res["noise_ratio"], "noise_gain_pct": 100 * res["noise_gain"]}
        if "rms_error" in res:
            notes += [line for line in get(notes)[1].standins if line.startswith("true body rate:")]
            raw = _rms((data.gyr - data.true_gyr)[data.motion])
            lines.append(f"RMS error against the truth while moving: measured {1e3 * raw:.1f} mrad/s, filtered "
                         f"{1e3 * res['rms_error']:.1f} mrad/s")
            values.update(rms_raw=raw, rms_filtered=res["rms_error"])
        return lines, values

    def q3(notes):
        data = _lesson_data(get, notes, axis=0)
        wns = (10.0, 20.0, 50.0, 100.0, 200.0)
        trade = filters.tradeoff(data, wns)
        lines = []
        for i, wn in enumerate(wns):
            lines.append(f"wn {wn:5.1f} rad/s: delay {1e3 * trade['delay'][i]:5.1f} ms (measured "
                         f"{1e3 * trade['delay_measured'][i]:5.1f}), noise left {100 * trade['noise_gain'][i]:4.1f} % "
                         f"(measured {100 * trade['noise_ratio'][i]:4.1f} %)")
        lines.append("lowering wn removes more noise and delays more: r^2 tau = T/2, so halving the noise costs "
                     "four times the delay; raising it does the opposite")
        return lines, {"wn": np.array(wns), "delay_ms": 1e3 * trade["delay"],
                       "delay_measured_ms": 1e3 * trade["delay_measured"], "noise_gain_pct": 100 * trade["noise_gain"],
                       "noise_ratio_pct": 100 * trade["noise_ratio"]}

    def q4(notes):
        data = _lesson_data(get, notes, axis=0)
        wn = filters.wn_for_delay(0.025)
        Hd = filters.discretize(filters.lowpass(wn), data.fs)
        left = filters.noise_gain(Hd)
        measured = filters.cutoff_study(data, wn)["noise_ratio"]
        lines = [f"delay budget 25 ms: wn = 2 zeta / 0.025 s = {wn:.1f} rad/s (delay "
                 f"{1e3 * filters.group_delay(Hd, 0):.1f} ms), noise left {left:.3f} (measured at rest {measured:.3f})"]
        return lines, {"wn_rad_s": wn, "noise_left": left, "noise_left_measured": measured}

    return {"Q1": _answer("Which part of the spectrum to attenuate, and why", q1),
            "Q2": _answer("The transfer function used and its effect", q2),
            "Q3": _answer("What lowering or raising the cut-off trades", q3),
            "Q4": _answer("The largest noise reduction within 25 ms of delay", q4)}


# --------------------------------------------------------------------------------------
# 04 Angular acceleration
# --------------------------------------------------------------------------------------
def key_04(rec: Recording) -> dict[str, Answer]:
    """Lesson 04 (pitch rate q): noise of the raw and filtered derivative, the cut-off's trade, the best cut-off."""
    _recording(rec)
    get = _chooser(rec)

    def q1(notes):
        data = _lesson_data(get, notes, axis=1, window_s=3.0)
        sigma = data.noise_std
        s80 = filters.derivative_study(data, wn=80.0)
        lines = [f"gyro noise at rest sigma = {1e3 * sigma:.2f} mrad/s per sample",
                 f"raw difference: std {s80['noise_raw']:.3f} rad/s^2 (sqrt 2 fs sigma = "
                 f"{np.sqrt(2) * data.fs * sigma:.3f})",
                 f"s H(s), wn 80: std {s80['noise_filtered']:.3f} rad/s^2, "
                 f"{s80['noise_raw'] / s80['noise_filtered']:.1f} times less",
                 "differentiating multiplies each frequency by omega: the white noise's top end grows most"]
        return lines, {"sigma": sigma, "noise_raw": s80["noise_raw"], "noise_filtered": s80["noise_filtered"],
                       "ratio": s80["noise_raw"] / s80["noise_filtered"]}

    def q2(notes):
        data = _lesson_data(get, notes, axis=1, window_s=3.0)
        lines, values = [], {}
        for wn in (10.0, 50.0, 100.0):
            s = filters.derivative_study(data, wn)
            lines.append(f"wn {wn:5.1f} rad/s: noise at rest {s['noise_filtered']:.3f} rad/s^2, delay "
                         f"{1e3 * s['delay']:5.1f} ms")
            values[f"noise_{wn:g}"] = s["noise_filtered"]
            values[f"delay_{wn:g}_ms"] = 1e3 * s["delay"]
        ratio = values["noise_100"] / values["noise_50"]
        lines.append(f"noise ratio wn 100 / wn 50: {ratio:.2f}; 2^(3/2) = {2**1.5:.2f}: raising wn lets noise in "
                     "(as wn^1.5), lowering it adds delay and cuts the peaks")
        values["ratio_100_50"] = ratio
        return lines, values

    def q3(notes):
        r, part = get(notes)
        if "true_gyr" not in r.extras:
            raise _Missing("needs the true body rate to measure the error: extras['true_gyr'] (the simulated "
                           "session) or a reference attitude to derive it from (a BROAD trial); this recording has "
                           "neither")
        notes += [line for line in part.standins if line.startswith("true body rate:")]
        data = _lesson_data(get, notes, axis=1, window_s=3.0)
        s80 = filters.derivative_study(data, wn=80.0)
        grid = filters.derivative_errors(data, np.arange(10.0, 201.0, 5.0))
        k = int(np.argmin(grid["rms"]))
        improvement = s80["rms_raw"] / grid["rms"][k]
        lines = [f"RMS error against the truth while moving: raw difference {s80['rms_raw']:.3f} rad/s^2, s H(s) "
                 f"with wn 80 {s80['rms_filtered']:.3f} rad/s^2",
                 f"best wn on 10, 15, ..., 200 rad/s: {grid['wn'][k]:.0f} rad/s, RMS error {grid['rms'][k]:.3f} "
                 f"rad/s^2; the raw difference's error is {improvement:.1f} times that"]
        return lines, {"rms_raw": s80["rms_raw"], "rms_filtered_80": s80["rms_filtered"],
                       "best_wn": float(grid["wn"][k]), "best_rms": float(grid["rms"][k]), "improvement": improvement}

    return {"Q1": _answer("Noise of the raw and the filtered derivative at rest", q1),
            "Q2": _answer("What raising or lowering the cut-off does", q2),
            "Q3": _answer("The best cut-off against the truth", q3)}


# --------------------------------------------------------------------------------------
# 05 Magnetometer calibration
# --------------------------------------------------------------------------------------
def _sweep(get, notes: list[str]):
    r, part = get(notes)
    _needs_mag(r)
    sweep = _role(r, part, "sweep", notes)
    idx, _, m = mag.distinct_samples(sweep)
    return sweep, idx, m


def key_05(rec: Recording) -> dict[str, Answer]:
    """Lesson 05: coverage of the sweep, hard iron two ways, how much calibration shrank |m|, the dip angle."""
    _recording(rec)
    get = _chooser(rec)

    def q1(notes):
        _, _, m = _sweep(get, notes)
        cov = mag.coverage(m)
        worst = max(cov.pole_gap_deg, key=cov.pole_gap_deg.get)
        lines = [f"{len(m)} distinct readings; {cov.summary()}",
                 f"the axis direction reached worst: {worst}, {cov.pole_gap_deg[worst]:.0f} deg from the nearest "
                 "reading (min/max reads each axis's extremes, so it needs all six)",
                 "min/max: " + (mag.coverage_problem(cov, "minmax") or "good enough"),
                 "ellipsoid fit: " + (mag.coverage_problem(cov, "ellipsoid") or "good enough")]
        return lines, {"n": len(m), "fraction": cov.fraction, "pole_gap_deg": dict(cov.pole_gap_deg),
                       "worst_direction": worst}

    def q2(notes):
        _, _, m = _sweep(get, notes)
        h_mm = mag.calibrate_minmax(m, check="off").h
        h_fit = mag.calibrate_ellipsoid(m, check="off").h
        lines = [f"hard iron by min/max:   {_fmt3(np.round(h_mm, 2), '+.2f')} uT",
                 f"hard iron by the fit:   {_fmt3(np.round(h_fit, 2), '+.2f')} uT",
                 f"they differ by {np.linalg.norm(h_mm - h_fit):.2f} uT; min/max reads each axis from two samples"]
        return lines, {"h_minmax_uT": h_mm, "h_fit_uT": h_fit, "difference_uT": float(np.linalg.norm(h_mm - h_fit))}

    def stages(m):
        minmax = mag.calibrate_minmax(m, check="off")
        fit = mag.calibrate_ellipsoid(m, check="off")
        return {"raw": m, "hard iron only": m - minmax.h, "min/max": minmax.apply(m), "ellipsoid fit": fit.apply(m)}

    def q3(notes):
        _, _, m = _sweep(get, notes)
        lines, values = [], {}
        for name, mc in stages(m).items():
            s = 100 * mag.magnitude_spread(mc)
            lines.append(f"{name:15s}: spread of |m| {s:5.2f} %")
            values[name.replace(" ", "_").replace("/", "") + "_spread_pct"] = s
        lines.append("the spread std|m| / mean|m| is the measure of success: the true field has one length")
        return lines, values

    def q4(notes):
        sweep, idx, m = _sweep(get, notes)
        _needs_reference(sweep)
        ok = np.all(np.isfinite(sweep.ref_quat[idx]), axis=1)
        if not ok.any():
            raise _Missing("no magnetometer sample in the sweep has a reference")
        if not ok.all():
            notes.append(f"{int((~ok).sum())} readings without a reference left out of the dip")
        phi, theta, _ = quat_to_euler(sweep.ref_quat[idx[ok]])
        lines, values = [], {}
        for name, mc in stages(m).items():
            dip = _deg(mag.dip_angle(mc[ok], phi, theta))
            lines.append(f"{name:15s}: dip {dip.mean():5.1f} deg, spread {dip.std():5.2f} deg")
            key = name.replace(" ", "_").replace("/", "")
            values[f"{key}_dip_deg"], values[f"{key}_dip_spread_deg"] = float(dip.mean()), float(dip.std())
        lines.append("the dip is the same in every attitude, so a good calibration gives one dip")
        return lines, values

    return {"Q1": _answer("Did the sweep cover the sphere?", q1),
            "Q2": _answer("The hard-iron offset, by min/max and by the ellipsoid fit", q2),
            "Q3": _answer("How much calibration shrank the spread of |m|", q3),
            "Q4": _answer("The dip angle after each calibration", q4)}


# --------------------------------------------------------------------------------------
# 06 Heading
# --------------------------------------------------------------------------------------
def _calibration(get, notes: list[str]) -> mag.Calibration:
    _, _, m = _sweep(get, notes)
    return mag.calibrate_ellipsoid(m, check="off")


def _turns(get, notes: list[str]) -> Recording:
    r, part = get(notes)
    _needs_reference(r)
    return _longest_referenced(_role(r, part, "yaw_turns", notes), notes)


def key_06(rec: Recording) -> dict[str, Answer]:
    """Lesson 06: heading error with and without tilt compensation, with the accelerometer's tilt, the offset's move."""
    _recording(rec)
    get = _chooser(rec)

    def by_tilt(res) -> dict[float, tuple[float, int]]:
        out = {}
        for c in (0.0, 15.0, 30.0):
            try:
                out.update(hd.error_by_tilt(res, (c,)))
            except IMULabError:  # no samples at this tilt in this recording
                pass
        return out

    def q1(notes):
        cal = _calibration(get, notes)
        turns = _turns(get, notes)
        res_true = hd.recording_heading(turns, cal, tilt="true")
        res_none = hd.recording_heading(turns, cal, tilt="none")
        e_true, e_none = _deg(hd.rms(res_true["error"])), _deg(hd.rms(res_none["error"]))
        lines = [f"{len(res_true['t'])} magnetometer samples; RMS heading error, full calibration, true tilt: "
                 f"{e_true:.2f} deg; not tilt-compensated: {e_none:.2f} deg"]
        values = {"n": len(res_true["t"]), "rms_true_deg": float(e_true), "rms_none_deg": float(e_none)}
        for label, res in (("true tilt", res_true), ("no tilt compensation", res_none)):
            parts = by_tilt(res)
            if parts:
                lines.append(f"{label:21s}: " + ", ".join(f"at {c:.0f} deg tilt {_deg(e):5.2f} deg"
                                                         for c, (e, _) in parts.items()))
                key = "true" if label == "true tilt" else "none"
                values.update({f"rms_{key}_{c:g}_deg": float(_deg(e)) for c, (e, _) in parts.items()})
        return lines, values

    def q2(notes):
        cal = _calibration(get, notes)
        turns = _turns(get, notes)
        res_acc = hd.recording_heading(turns, cal, tilt="accelerometer")
        res_true = hd.recording_heading(turns, cal, tilt="true")
        idx, _, _ = mag.distinct_samples(turns)
        phi_a, theta_a = tilt_exact(turns.acc[idx])
        e_roll, e_pitch = _deg(hd.rms(phi_a - res_acc["phi"])), _deg(hd.rms(theta_a - res_acc["theta"]))
        e_acc, e_true = hd.rms(res_acc["error"]), hd.rms(res_true["error"])
        added = float(np.sqrt(max(e_acc**2 - e_true**2, 0.0)))
        lines = [f"accelerometer tilt error: roll RMS {e_roll:.2f} deg, pitch RMS {e_pitch:.2f} deg",
                 f"RMS heading error with the accelerometer's tilt: {_deg(e_acc):.2f} deg (true tilt: "
                 f"{_deg(e_true):.2f} deg); added in quadrature: {_deg(added):.2f} deg"]
        return lines, {"tilt_rms_roll_deg": float(e_roll), "tilt_rms_pitch_deg": float(e_pitch),
                       "rms_acc_deg": float(_deg(e_acc)), "rms_true_deg": float(_deg(e_true)),
                       "added_deg": float(_deg(added))}

    def q3(notes):
        h = _calibration(get, notes).h
        lines, values = [], {}
        for name, (p, t) in {"level": (0, 0), "roll 15 deg": (15, 0), "pitch 30 deg": (0, 30)}.items():
            h_h = Ry(np.radians(t)) @ Rx(np.radians(p)) @ h
            moved = float(np.hypot(*(h_h - h)[:2]))
            lines.append(f"{name:12s}: R_y R_x h = {_fmt3(h_h, '6.1f')} uT; horizontal part moved by {moved:4.1f} uT")
            values[f"moved_{name.split()[0]}_uT"] = moved
        lines.append("the hard iron turns with the sensor: an offset found on tilt-corrected readings holds at one "
                     "tilt only, so calibrate in the sensor frame first")
        return lines, values

    return {"Q1": _answer("Heading error with and without tilt compensation", q1),
            "Q2": _answer("Heading with the accelerometer's tilt", q2),
            "Q3": _answer("Why calibrate before tilt-correcting", q3)}


# --------------------------------------------------------------------------------------
# 07 The complementary filter
# --------------------------------------------------------------------------------------
#: Lesson 07's crossover grids (s): its trade-off sweep, and the exercise's finer sweep.
TAUS_07 = np.geomspace(0.1, 30.0, 14)
TAUS_07_FINE = np.geomspace(1.0, 4.0, 13)
#: The exercise's limits on the roll RMS error without the bias removed (deg), per group of segments.
LIMITS_07 = fusion.CROSSOVER_LIMITS_DEG
#: How long each move of the course session's accelerating segment lasts (s, simulate.course_script):
#: the acceleration leak v / (g tau) assumes a longer tau.
MOVE_07_S = 1.0
#: The gyro bias of the lesson's first-order table (deg/s: the y axis of the simulated session's gyro).
BIAS_07_DPS = 0.3


def key_07(rec: Recording) -> dict[str, Answer]:
    """Lesson 07: the crossover, what tau trades, each sensor against the filter, the best tau, the bias, the exercise.

    The filter is the lesson's (``fusion.on_recording``: tau = ``fusion.TAU`` for roll and pitch,
    ``fusion.TAU_HEADING`` for heading, the gyro bias from the opening rest), on the recording and
    segments :func:`imu_lab.lessons.choose` gives, the magnetometer calibrated by the ellipsoid fit
    on the sweep (lesson 05). Errors are RMS against the reference, in degrees.
    """
    _recording(rec)
    get = _chooser(rec)
    done: dict[str, object] = {}

    def once(name: str, make: Callable[[], object]):
        if name not in done:
            done[name] = make()
        return done[name]

    def calibration(notes, required: bool = True) -> mag.Calibration | None:
        """The lesson's calibration; ``required=False``: None (noted) where the lesson's cell would stop."""
        r, part = get(notes)
        if r.mag is None:
            notes.append("no magnetometer: roll and pitch only, the heading from the gyro alone")
            return None

        def make():
            _, _, m8 = mag.distinct_samples(_role(r, part, "sweep", notes))
            return mag.calibrate_ellipsoid(m8, field_uT=_said(notes, lessons.field_strength, r, m8))

        try:
            return once("cal", make)
        except IMULabError as err:
            if required:
                raise
            notes.append(f"the magnetometer calibration failed ({err}); roll and pitch only")
            return None

    def curves(notes) -> dict[str, dict]:
        r, part = get(notes)
        _needs_reference(r)
        return once("curves", lambda: {
            "raw gyro": fusion.tradeoff(r, TAUS_07, bias=None, groups=part.groups),
            "bias from the opening rest removed": fusion.tradeoff(r, TAUS_07, bias="rest", groups=part.groups)})

    def q1(notes):
        tau = fusion.TAU
        wc, fc = fusion.crossover(tau), fusion.crossover_hz(tau)
        resp = fusion.pair_response(tau, np.array([0.1, 1.0, 10.0]) / tau)
        lp_db, hp_db = 20 * np.log10(resp["lp"]), 20 * np.log10(resp["hp"])
        lines = [f"tau = {tau:g} s: crossover w_c = 1/tau = {wc:.2f} rad/s, f_c = 1/(2 pi tau) = {fc:.4f} Hz"]
        for i, w in enumerate(resp["omega"]):
            lines.append(f"omega = {w:5.2f} rad/s: |LP| = {lp_db[i]:6.2f} dB ({resp['lp_phase'][i]:6.1f} deg), "
                         f"|HP| = {hp_db[i]:6.2f} dB ({resp['hp_phase'][i]:5.1f} deg), "
                         f"|LP + HP| = {resp['sum'][i]:.6f}")
        move = {t: float(fusion.pair_response(t, [2 * np.pi])["lp"][0]) for t in (0.5, tau)}
        k = 1.0 - np.exp(-1.0 / (tau * rec.fs))
        lines += ["at the crossover LP and HP are both at -3 dB, phases -45 and +45 deg; a decade away one passes and "
                  "the other is down 20 dB; their sum is 1 at every frequency, so the true angle passes unchanged",
                  f"a one-second move (omega = 2 pi rad/s) passes LP at {move[0.5]:.2f} for tau 0.5 s and "
                  f"{move[tau]:.3f} for tau {tau:g} s: that share of the accelerometer's error reaches the estimate",
                  f"at this recording's {rec.fs:.1f} Hz the recursive filter moves each angle k = 1 - exp(-dt/tau) "
                  f"= {k:.2e} of the way to the absolute one per sample"]
        return lines, {"tau_s": tau, "crossover_rad_s": wc, "crossover_hz": fc, "omega": resp["omega"],
                       "lp_db": lp_db, "hp_db": hp_db, "lp_phase_deg": resp["lp_phase"],
                       "hp_phase_deg": resp["hp_phase"], "sum": resp["sum"], "lp_move_0.5": move[0.5],
                       "lp_move_5": move[tau], "k_per_sample": float(k)}

    def q2(notes):
        r, part = get(notes)
        v = _said(notes, lessons.peak_speed, _role(r, part, "accelerating", notes))
        if v is not None:
            notes += [line for line in part.standins if line.startswith("linear acceleration:")]
        sigma = _said(notes, lessons.noise_density, r, part, "acc") * np.sqrt(r.fs) / G
        n_gyr = _said(notes, lessons.noise_density, r, part)
        taus = np.array([0.5, 1.0, 2.0, 5.0, 10.0])
        bias = np.array([fusion.bias_error(BIAS_07_DPS, t) for t in taus])  # deg/s times s: deg
        left = _deg([fusion.noise_left(sigma, r.fs, t) for t in taus])
        walk = _deg([fusion.random_walk_cap(n_gyr, t) for t in taus])
        leak = (_deg([fusion.acceleration_leak(v, t) if t >= MOVE_07_S else np.nan for t in taus])
                if v is not None else None)  # n/a where tau is shorter than the move
        lines = [(f"peak speed of the moves v = {v:.2f} m/s; " if v is not None else "")
                 + f"accelerometer tilt noise {_deg(sigma):.2f} deg per sample",
                 f"tau (s) | bias {BIAS_07_DPS:g} deg/s: b tau | tilt noise left | random walk cap | "
                 "acceleration leak v/(g tau)"]
        for i, t in enumerate(taus):
            lines.append(f"{t:7.1f} | {bias[i]:14.2f} deg | {left[i]:11.3f} deg | {walk[i]:11.3f} deg | "
                         + (f"{leak[i]:10.2f} deg" if leak is not None and np.isfinite(leak[i]) else "       n/a"))
        values = {"tau_s": taus, "speed_m_s": v, "tilt_noise_deg": float(_deg(sigma)), "bias_error_deg": bias,
                  "noise_left_deg": left, "random_walk_deg": walk, "leak_deg": leak}
        if v is not None:
            balance = float(np.sqrt(v / (G * np.radians(BIAS_07_DPS))))  # b tau = v / (g tau)
            lines.append(f"lowering tau lets the acceleration leak in (as 1/tau), raising it the bias (as tau); the "
                         f"two balance at tau = sqrt(v / (g b)) = {balance:.1f} s; noise and random walk stay below "
                         f"{max(left.max(), walk.max()):.2f} deg")
            values["balance_tau_s"] = balance
        return lines, values

    def q3(notes):
        r, part = get(notes)
        _needs_reference(r)
        cal = calibration(notes)
        comp = fusion.on_recording(r, cal, tau=fusion.TAU, tau_heading=fusion.TAU_HEADING, bias="rest")
        ests = [fusion.accelerometer_only(r, cal), fusion.gyro_only(r, cal, bias=None),
                fusion.gyro_only(r, cal, bias="rest"), comp]
        table = fusion.rms_table(ests, r, part.groups)
        acc, raw, c = table[ests[0].name], table[ests[1].name], table[comp.name]
        lines = fusion.format_table(table).split("\n") + [
            f"the filter (tau {fusion.TAU:g} s, bias from rest) over the whole recording: roll {c['all'][0]:.2f}, "
            f"pitch {c['all'][1]:.2f}, heading {c['all'][2]:.2f} deg RMS; while accelerating "
            f"{c['accelerating'][0]:.2f} / {c['accelerating'][1]:.2f} / {c['accelerating'][2]:.2f} deg",
            f"the accelerometer alone while accelerating: roll {acc['accelerating'][0]:.2f}, pitch "
            f"{acc['accelerating'][1]:.2f} deg (it reads the acceleration as tilt); the raw gyro over the recording: "
            f"heading {raw['all'][2]:.2f} deg (its bias integrates)"]
        if part.groups["quiet"] == part.groups["accelerating"]:
            notes.append(f"this recording's one motion segment ({part.accelerating!r}) stands for both groups, quiet "
                         "and accelerating")
        return lines, {"table": table, "names": [e.name for e in ests]}

    def q4(notes):
        r, part = get(notes)
        lines, values = [], {}
        for name, cv in curves(notes).items():
            worst = np.maximum(cv["quiet"], cv["accelerating"]).max(axis=1)
            i, k = int(np.argmin(worst)), int(np.argmin(np.abs(cv["tau"] - fusion.TAU)))
            lines += [f"{name:35s}: best tau on the grid {cv['tau'][i]:5.2f} s, worst RMS (roll or pitch, quiet or "
                      f"accelerating) {_deg(worst[i]):.2f} deg",
                      f"{'':35s}  at tau {cv['tau'][k]:.2f} s: quiet {_fmt3(_deg(cv['quiet'][k]), '.2f')}, "
                      f"accelerating {_fmt3(_deg(cv['accelerating'][k]), '.2f')} deg (roll, pitch)"]
            key = "raw" if name == "raw gyro" else "rest"
            values.update({f"best_tau_{key}_s": float(cv["tau"][i]), f"worst_{key}_deg": float(_deg(worst[i])),
                           f"tau_near_{key}_s": float(cv["tau"][k]), f"quiet_{key}_deg": _deg(cv["quiet"][k]),
                           f"accelerating_{key}_deg": _deg(cv["accelerating"][k]),
                           f"worst_{key}_curve_deg": _deg(worst)})
        rest, k = values["worst_rest_curve_deg"], int(np.argmin(np.abs(TAUS_07 - fusion.TAU)))
        cv = curves(notes)["bias from the opening rest removed"]
        tau_err = cv["tau"] * _deg(cv["accelerating"][:, 1])  # constant if the error fell as 1/tau
        values["tau_times_pitch_error_deg_s"] = tau_err
        lines += ["bias removed, accelerating pitch: tau times the RMS error (deg s) "
                  + ", ".join(f"{tau_err[k]:.2f} at {cv['tau'][k]:.2f} s" for k in (0, 5, 7, 9)),
                  f"left of the best tau the acceleration leak dominates (it falls as tau grows, though more slowly "
                  f"than the 1/tau of first-order theory: tau times it grows), right of it the gyro "
                  f"bias (b tau): with the raw gyro they balance at {values['best_tau_raw_s']:.2f} s",
                  f"with the bias removed: worst error {rest[k]:.2f} deg at {TAUS_07[k]:.2f} s, {rest[-1]:.2f} deg at "
                  f"{TAUS_07[-1]:g} s; " + ("the curve flattens, but a bias the rest missed, or one that wanders, "
                                            "would cost b tau" if rest[-1] < 1.5 * rest[k] else
                                            "it rises again: the bias measured at rest was not exact or wandered, and "
                                            "what is left of it costs b tau")
                  + f"; so the lesson takes tau = {fusion.TAU:g} s"]
        cal = calibration(notes, required=False)
        if cal is not None:
            for t_h in (1.0, 5.0, 20.0):
                e = fusion.on_recording(r, cal, tau_heading=t_h)
                values[f"heading_{t_h:g}_deg"] = psi = float(fusion.rms_table([e], r, part.groups)[e.name]["all"][2])
                lines.append(f"tau_heading {t_h:4.1f} s: heading RMS {psi:.2f} deg")
        return lines, values

    def q5(notes):
        r, part = get(notes)
        b = _deg(fusion.rest_bias(r.gyr, r.acc, r.t))
        lines = [f"gyro bias from the opening rest: {_fmt3(np.round(b, 3), '+.3f')} deg/s; left in, it costs about "
                 f"b tau = {abs(b[0]) * fusion.TAU:.2f} deg in roll and {abs(b[1]) * fusion.TAU:.2f} deg in pitch at "
                 f"tau {fusion.TAU:g} s (and b t without end in the gyro alone)"]
        values: dict[str, object] = {"rest_bias_dps": b}
        cal = calibration(notes, required=False)
        after = r.between(r.segments[part.rest][1], r.t[-1])  # as if there had been no rest at the start
        learned = fusion.on_recording(after, cal, bias=None, tau_bias=4 * fusion.TAU)
        values["learned_bias_dps"] = lb = _deg(learned.bias[-1])
        lines.append(f"learned without a rest (raw gyro from the end of the opening rest, {after.t[0]:.0f} s; "
                     f"tau_bias = 4 tau = {4 * fusion.TAU:g} s), at the end: "
                     f"{_fmt3(np.round(lb, 2), '+.2f')} deg/s (from the rest: {_fmt3(np.round(b, 2), '+.2f')})")
        if not part.truth:
            notes.append("no ground truth: the errors with and without the bias are left out")
            return lines, values
        data = fusion.prepare(r, part.groups)
        for t_, unbiased in ((0.1, True), (2.0, True), (5.0, True), (20.0, True), (1.0, False), (20.0, False)):
            res = fusion.crossover_study(data, t_, unbiased)
            rq, rm = _deg(res["rms"]["quiet"]), _deg(res["rms"]["accelerating"])
            how = "removed" if unbiased else "not removed"
            lines.append(f"tau {t_:4.1f} s, bias {how}: RMS roll / pitch quiet {rq[0]:.2f} / {rq[1]:.2f} deg, "
                         f"accelerating {rm[0]:.2f} / {rm[1]:.2f} deg")
            values[f"study_{t_:g}_{'removed' if unbiased else 'kept'}_deg"] = np.concatenate([rq, rm])
        end = {"rest_end": (part.rest_end,)} if part.rest_end else {}
        row = fusion.rms_table([learned], after, end)[learned.name]
        lines.append(f"raw gyro, bias learned: RMS roll / pitch / heading {row['all'][0]:.2f} / {row['all'][1]:.2f} / "
                     f"{row['all'][2]:.2f} deg from the end of the rest on"
                     + (f", {row['rest_end'][0]:.2f} / {row['rest_end'][1]:.2f} / {row['rest_end'][2]:.2f} deg at the "
                        "closing rest" if end else ""))
        lines.append("removing the bias measured at rest lets tau grow without the bias pulling the estimate off; "
                     "learning it (a PI filter) needs no rest, but takes a few tau_bias to settle")
        values["learned_deg"] = row
        return lines, values

    def q6(notes):
        r, part = get(notes)
        _needs_reference(r)
        limits = {g: np.radians(lim) for g, lim in LIMITS_07.items()}
        fine = fusion.tradeoff(r, TAUS_07_FINE, bias=None, groups=part.groups)
        ratio = np.maximum(fine["accelerating"][:, 0] / limits["accelerating"], fine["quiet"][:, 0] / limits["quiet"])
        i = int(np.argmin(ratio))
        tau = float(fine["tau"][i])
        acc, quiet = _deg(fine["accelerating"][i, 0]), _deg(fine["quiet"][i, 0])
        # the notebook's self-check on that tau: the filter run at it, against the limits
        verdict, detail = fusion.crossover_verdict(r, tau, LIMITS_07, part.groups)
        lines = [f"the worked solution's tau (the finer sweep, smallest error as a share of its limit): "
                 f"tau = {tau:.2f} s: roll RMS {acc:.2f} deg accelerating, {quiet:.2f} deg in quiet motion"
                 + ("" if ratio[i] < 1 else " (above a limit: no tau meets both here)"),
                 f"the self-check on it: [tau without a bias] {verdict}: {detail}",
                 f"any tau that keeps roll under {LIMITS_07['accelerating']:g} deg accelerating and "
                 f"{LIMITS_07['quiet']:g} deg quiet passes (the check runs the filter at the student's tau); too short "
                 "lets the accelerations in, too long lets the bias drift in (b tau): the answer is the window between "
                 "the two"]
        ok = ratio < 1
        if ok.any():
            lines.append(f"on the finer grid, tau from {fine['tau'][ok].min():.2f} to {fine['tau'][ok].max():.2f} s "
                         "meets both")
        values = {"tau_s": tau, "roll_accelerating_deg": float(acc), "roll_quiet_deg": float(quiet),
                  "meets": bool(ratio[i] < 1), "check_verdict": verdict, "check_detail": detail}
        return lines, values

    return {"Q1": _answer("The crossover of the lesson's tau", q1),
            "Q2": _answer("What lowering or raising tau trades (first-order theory, this sensor)", q2),
            "Q3": _answer("Each sensor alone and the filter against the reference", q3),
            "Q4": _answer("The best tau from the trade-off sweep, and why it sits there", q4),
            "Q5": _answer("What the gyro bias does, removed at rest or learned", q5),
            "Q6": _answer("A crossover without the bias (the exercise)", q6)}


# --------------------------------------------------------------------------------------
# 08 Your own recordings
# --------------------------------------------------------------------------------------
def key_08(rec: Recording) -> dict[str, Answer]:
    """Lesson 08: what the loader made of a recording, tilt at rest, and (with a reference) the frame check."""
    _recording(rec)

    def q1(notes):
        segs = {k: (round(a, 2), round(b, 2)) for k, (a, b) in rec.segments.items()}
        lines = [f"{len(rec)} samples, {rec.duration:.2f} s at {rec.fs:.1f} Hz"
                 + (f", magnetometer at {rec.mag_rate:.1f} Hz (held between its samples)" if rec.mag_rate else ""),
                 "segments (s): " + (", ".join(f"{k} {a:g}-{b:g}" for k, (a, b) in segs.items()) or "none"),
                 f"provenance: {rec.provenance}" if rec.provenance else "provenance: (none given)"]
        return lines, {"n": len(rec), "duration_s": rec.duration, "fs_hz": rec.fs, "mag_rate_hz": rec.mag_rate,
                       "segments": segs}

    def q2(notes):
        rest = _part(rec, "rest", notes, fallback=False)
        phi, theta = _deg(tilt_exact(rest.acc.mean(axis=0)))
        lines = [f"{rest.duration:.1f} s at rest: roll {phi:+.2f} deg, pitch {theta:+.2f} deg (exact form, mean "
                 "reading)"]
        return lines, {"rest_s": rest.duration, "roll_deg": float(phi), "pitch_deg": float(theta)}

    def q3(notes):
        _needs_reference(rec)
        _needs_mag(rec)
        _part(rec, "rest", notes, fallback=False)
        c = reference_check(rec)
        lines = [f"gravity at rest in the world frame: {_fmt3(np.round(c['gravity'], 2), '+.2f')} m/s^2 "
                 "(must point up)",
                 f"field in the world frame: {_fmt3(np.round(c['field'], 1), '+.1f')} uT, heading "
                 f"{c['heading_deg']:.1f} deg from north (must be near 0)",
                 f"rows without a reference: {100 * c['nan_fraction']:.1f} %"]
        return lines, {"gravity": c["gravity"], "field_uT": c["field"], "heading_deg": c["heading_deg"],
                       "nan_pct": 100 * c["nan_fraction"]}

    return {"Q1": _answer("What the loader made of the recording", q1),
            "Q2": _answer("Roll and pitch at rest", q2),
            "Q3": _answer("Is the reference in the course's frame?", q3)}


# --------------------------------------------------------------------------------------
# All lessons
# --------------------------------------------------------------------------------------
KEYS: dict[str, Callable[[Recording], dict[str, Answer]]] = {
    "00": key_00, "01": key_01, "02": key_02, "03": key_03, "04": key_04, "05": key_05, "06": key_06, "07": key_07,
    "08": key_08,
}


def lesson_id(lesson) -> str:
    """``"03"`` from 3, ``"3"``, ``"03"`` or ``"03_filter_bandwidth_bode"``; refuses a lesson without a key."""
    text = str(lesson).strip()
    head = text.split("_", 1)[0]
    lid = head.zfill(2) if head.isdigit() else text
    if lid not in KEYS:
        raise IMULabError(f"no answer key for lesson {lesson!r}; keys exist for lessons {', '.join(KEYS)}")
    return lid


def key(lesson, rec: Recording) -> dict[str, Answer]:
    """The answer key of ``lesson`` (for example ``"03"``) computed on ``rec``."""
    return KEYS[lesson_id(lesson)](rec)


def format_key(lesson, answers: dict[str, Answer], rec: Recording | None = None) -> str:
    """The key as text: one block per question, answers indented, missing answers said plainly."""
    lid = lesson_id(lesson)
    name, title = LESSONS[lid]
    out = [f"Answer key, lesson {lid} · {title}  (questions: labs/{name}.md)"]
    if rec is not None:
        out.append(f"recording: {rec!r}")
    for qid, a in answers.items():
        out.append(f"\n{qid}. {a.question}")
        if a.missing:
            out.append(f"    NOT AVAILABLE on this recording: {a.missing}")
        out += [f"    {line}" for line in a.lines]
        out += [f"    (note: {n})" for n in a.notes]
    return "\n".join(out)


def print_key(lesson, rec: Recording) -> None:
    """Compute and print the answer key of ``lesson`` on ``rec``."""
    print(format_key(lesson, key(lesson, rec), rec))
