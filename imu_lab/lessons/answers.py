"""The shape of an answer key: each answer computed from the recording, with what it could not use."""

from __future__ import annotations

import contextlib
import io
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..recordings.recording import Recording
from ..validate import IMULabError
from . import parts as lessons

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
def _key_recording(rec) -> None:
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
