"""The shape of an answer key: each answer computed from the recording, with what it could not use.

A lesson's key is a table of its questions, each the question's text and a function that
answers it from an :class:`Ask`, and one call that runs them::

    def _q1_at_rest(ask):
        rest = ask.role("rest")          # the segment the lessons use as the rest, its stand-in noted
        ...
        return lines, values

    QUESTIONS = (("Roll and pitch at rest", _q1_at_rest), ...)

    def key(rec):
        return answer_key(rec, QUESTIONS)   # {"Q1": Answer, "Q2": Answer, ...}

A question whose recording lacks something raises :class:`_Missing` (through ``ask``'s
methods or ``_needs_reference``); its answer then says so, and the other questions still run.
"""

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
# What a recording has, one question at a time, and the driver
# --------------------------------------------------------------------------------------
def _key_recording(rec) -> None:
    if not isinstance(rec, Recording):
        raise IMULabError(f"an answer key is computed from an imu_lab.Recording; got {type(rec).__name__} "
                          "(load one with imu_lab.course_recording(), load_recording, load_phyphox or load_broad)")


def _has(rec: Recording) -> str:
    return ", ".join(rec.segments) or "none"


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


class Ask:
    """What one question of a key works with; its methods say what the answer used in ``notes``.

    ``rec`` is the recording as given, ``given`` the key's other arguments (lesson 02's
    ``stretch``), ``notes`` the answer's notes. A method that finds the recording lacking
    raises :class:`_Missing`, which :func:`_answer` turns into the answer's ``missing``.
    """

    def __init__(self, rec: Recording, notes: list[str], get, done: dict, given: dict):
        self.rec, self.notes, self.given = rec, notes, given
        self._get, self._done = get, done

    def chosen(self, reference: bool = False) -> tuple[Recording, lessons.Parts]:
        """The recording and its parts as the lessons choose them (``reference``: the truth is needed)."""
        r, part = self._get(self.notes)
        if reference:
            _needs_reference(r)
        return r, part

    def role(self, role: str, reference: bool = False) -> Recording:
        """The segment that plays ``role`` in the lessons (``lessons.COURSE_NAMES``), its stand-in noted."""
        r, part = self.chosen(reference)
        name, course = getattr(part, role), lessons.COURSE_NAMES[role]
        if name is None:
            raise _Missing(f"needs a {lessons.WHAT[role]} segment ({course!r}); this recording has none "
                           f"(it has: {_has(r)}; name one with --segment {course}=T0:T1, times in s)")
        if name != course:
            self.notes.append(f"this recording has no {course!r} segment; the key used {name!r} in its place, "
                              "as the lesson does")
        return r.segment(name)

    def standins(self, kind: str) -> None:
        """Note what the lessons stood in for ``kind`` ("linear acceleration", "true body rate")."""
        self.notes += [line for line in self.chosen()[1].standins if line.startswith(f"{kind}:")]

    def segment(self, name: str) -> Recording:
        """Segment ``name`` of the recording as given (no stand-in), or :class:`_Missing`."""
        if name not in self.rec.segments:
            raise _Missing(f"needs a {name!r} segment; this recording has: {_has(self.rec)} "
                           f"(name one with --segment {name}=T0:T1, times in s)")
        return self.rec.segment(name)

    def said(self, fn: Callable, *args, **kwargs):
        """``fn(*args, **kwargs)`` for a lessons helper that prints its stand-ins: they become notes."""
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            result = fn(*args, **kwargs)
        self.notes += [line for line in out.getvalue().splitlines() if line.strip()]
        return result

    def once(self, name: str, make: Callable[[], object]):
        """``make()``, computed once for all the key's questions (a failure is not kept: it is raised each time)."""
        if name not in self._done:
            self._done[name] = make()
        return self._done[name]


#: One question of a key: its text (as on the lab sheet) and ``compute(ask) -> (lines, values)``.
Question = tuple[str, Callable[[Ask], tuple[list[str], dict]]]


def answer_key(rec: Recording, questions: tuple[Question, ...], **given) -> dict[str, Answer]:
    """The key of one lesson: ``{"Q1": Answer, ...}``, ``questions`` answered in order on ``rec``.

    The recording is chosen once for all of them (:func:`imu_lab.lessons.choose`); each question
    gets its own notes, and what it lacks makes it ``missing`` without stopping the others.
    """
    _key_recording(rec)
    get, done = _chooser(rec), {}
    return {f"Q{i}": _answer(text, lambda notes, compute=compute: compute(Ask(rec, notes, get, done, given)))
            for i, (text, compute) in enumerate(questions, 1)}


def _segments(rec: Recording) -> tuple[str, dict[str, tuple[float, float]]]:
    """The line that lists a recording's segments (s), and the segments rounded to 10 ms."""
    segs = {k: (round(a, 2), round(b, 2)) for k, (a, b) in rec.segments.items()}
    return "segments (s): " + (", ".join(f"{k} {a:g}-{b:g}" for k, (a, b) in segs.items()) or "none"), segs


def _deg(x) -> np.ndarray:
    return np.degrees(np.asarray(x, dtype=float))


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def _fmt3(v, fmt: str) -> str:
    return "[" + ", ".join(format(float(x), fmt) for x in v) + "]"
