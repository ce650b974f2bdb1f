"""Assessment answer keys: each lesson's lab questions answered from the recording in use.

Every lesson has a lab sheet with assessment questions (``labs/NN_name.md``). The
instructor's answer key is computed by the lesson's module (``lesson03.key``), from whatever
recording the class used (the simulated session, a BROAD trial, a phone export), with the
same package functions and the same steps the lesson notebook uses, so it stays right on any
recording. This module finds a lesson's key by its number::

    from . import assess, lesson03
    key = lesson03.key(rec)            # {"Q1": Answer, "Q2": Answer, ...}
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

from collections.abc import Callable

from ..recordings.recording import Recording
from ..validate import IMULabError
from . import lesson00, lesson01, lesson02, lesson03, lesson04, lesson05, lesson06, lesson07, lesson08, lesson09
from .answers import Answer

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
    "09": ("09_your_filter_on_the_benchmark", "Your filter on the benchmark"),
}

# --------------------------------------------------------------------------------------
# All lessons
# --------------------------------------------------------------------------------------
KEYS: dict[str, Callable[[Recording], dict[str, Answer]]] = {
    "00": lesson00.key, "01": lesson01.key, "02": lesson02.key, "03": lesson03.key, "04": lesson04.key,
    "05": lesson05.key, "06": lesson06.key, "07": lesson07.key, "08": lesson08.key,
    "09": lesson09.key,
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
