"""Self-checks for the exercises: one short, deterministic verdict and a hint.

A check never prints the expected answer; it says whether yours is right and,
if not, in which direction it is off and where to look. An exercise cell the
student has not filled in yet holds ``...`` (Ellipsis) or ``None``; the check then
says "not done yet" instead of failing.

Example::

    my_pitch_deg = ...          # your answer
    check("pitch at rest", my_pitch_deg, expected=12.3, tol=0.5, unit="deg",
          hint="use tilt_exact on the mean of the rest segment")
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np

PASS = "correct"
FAIL = "not yet"
NOT_DONE = "not done yet"


def is_todo(answer) -> bool:
    """True while an exercise's answer is still the stub's ``...`` (or ``None``)."""
    return answer is None or answer is Ellipsis


def say(name: str, verdict: str, detail: str = "") -> str:
    """Print one verdict line, ``[name] verdict: detail``, and return the verdict (for lesson-specific checks too)."""
    line = f"[{name}] {verdict}" + (f": {detail}" if detail else "")
    print(line)
    return verdict


def check(name: str, answer, expected, tol: float, unit: str = "", hint: str = "") -> None:
    """Compare a number (or array) with the expected one to within ``tol``; print the verdict.

    The verdict is one line: ``[name] correct``, ``[name] not yet: ...`` (which way
    the answer is off, and the hint) or ``[name] not done yet`` while the answer is
    still ``...``. Use :func:`verdict` to get it as a string instead.
    """
    verdict(name, answer, expected, tol, unit, hint)


def _slips(unit: str, expected: np.ndarray) -> list[tuple[float, str]]:
    """The usual slips for an answer in ``unit``: (factor on the expected value, what it looks like)."""
    u = unit.strip()
    slips = [(-1.0, "right but for its sign")]
    if u in ("", "%") and np.all(np.abs(expected) <= 1.0):
        slips.append((100.0, "a percentage where a fraction is expected: divide by 100"))
    if u in ("", "%") and np.all(np.abs(expected) <= 100.0):
        slips.append((0.01, "a fraction where a percentage is expected: multiply by 100"))
    if u in ("", "rad", "rad/s"):
        slips.append((180 / np.pi, f"in degrees where {u or 'radians'} are expected: use np.radians"))
    if u in ("", "deg", "deg/s"):
        slips.append((np.pi / 180, f"in radians where {u or 'degrees'} are expected: use np.degrees"))
    if u == "rad/s":
        slips.append((1 / (2 * np.pi), "in Hz where rad/s are expected: multiply by 2 pi"))
    if u == "Hz":
        slips.append((2 * np.pi, "in rad/s where Hz are expected: divide by 2 pi"))
    if u in ("", "m/s^2"):
        slips.append((1 / 9.80665, "in g where m/s^2 are expected: multiply by g = 9.81"))
    return slips


def _values(shape) -> str:
    """'one number' or 'N values (shape S)', for messages."""
    n = int(np.prod(shape)) if shape else 1
    return "one number" if shape == () else f"{n} value{'s' if n != 1 else ''} (shape {tuple(shape)})"


def check_function(name: str, func, reference, inputs, tol: float, hint: str = "", unit: str = "",
                   angle: bool = False) -> None:
    """Run the student's function against the reference on each input; print the verdict.

    See :func:`function_verdict`.
    """
    function_verdict(name, func, reference, inputs, tol, hint, unit, angle)


def verdict(name: str, answer, expected, tol: float, unit: str = "", hint: str = "") -> str:
    """Compare a number (or array) with the expected one to within ``tol``.

    Prints one line and returns the verdict: ``"correct"``, ``"not yet"`` or
    ``"not done yet"``.
    """
    if is_todo(answer):
        return say(name, NOT_DONE, "replace the ... in the exercise cell with your answer, then run this check again")
    if isinstance(answer, (str, bytes)):
        return say(name, FAIL, f"your answer is text ({answer!r}); give a number, without quotes")
    try:
        a = np.asarray(answer, dtype=float)
        e = np.asarray(expected, dtype=float)
    except (TypeError, ValueError):
        return say(name, FAIL, f"expected {_values(np.shape(expected))}; got {answer!r}")
    if a.shape != e.shape:
        if a.size != e.size:
            return say(name, FAIL, f"expected {_values(e.shape)}; your answer has {_values(a.shape)}"
                        + (f"; hint: {hint}" if hint else ""))
        a = a.reshape(e.shape)  # a row for a column, a list for an array: the same numbers
    a_b, e_b = a, e
    if not np.all(np.isfinite(a_b)):
        return say(name, FAIL, "your answer contains NaN or inf" + (f"; hint: {hint}" if hint else ""))
    if not np.all(np.isfinite(e_b)):  # the reference depends on an earlier answer that is not valid yet
        return say(name, FAIL, "this check needs your earlier answers first: fix the one checked above, then "
                    "run this check again")
    diff = a_b - e_b
    if np.all(np.abs(diff) <= tol):
        return say(name, PASS, f"within {tol:g} {unit}".rstrip())
    for factor, what in _slips(unit, e_b):
        if np.any(e_b != 0) and np.all(np.abs(a_b - factor * e_b) <= abs(factor) * tol):
            return say(name, FAIL, f"your answer looks {what}")
    if a_b.size > 1 and np.all(np.abs(np.sort(a_b, axis=None) - np.sort(e_b, axis=None)) <= tol):
        return say(name, FAIL, "the right numbers in the wrong order" + (f"; hint: {hint}" if hint else ""))
    if a_b.ndim == 0:
        where = "too large" if diff > 0 else "too small"
    else:
        off = np.abs(diff) > tol
        where = "; ".join(f"{int(np.sum(off & (diff > 0 if big else diff < 0)))} too {'large' if big else 'small'}"
                          for big in (True, False) if np.any(off & (diff > 0 if big else diff < 0)))
        where = f"{int(off.sum())} of {diff.size} entries ({where})"
    return say(name, FAIL, f"off by more than {tol:g} {unit}".rstrip() + f": {where}"
                + (f"; hint: {hint}" if hint else ""))


def function_verdict(
    name: str,
    func: Callable | None,
    reference: Callable,
    inputs: Iterable,
    tol: float,
    hint: str = "",
    unit: str = "",
    angle: bool = False,
) -> str:
    """Call the student's ``func`` and the ``reference`` on each input; compare the results.

    ``unit`` is named in the messages; ``angle=True`` (results in radians) also recognises
    an answer that is the right angle plus or minus full turns (not wrapped into (-pi, pi])
    or off by exactly half a turn.

    A ``func`` that is ``...``/``None`` or still returns ``...`` (the stub's
    ``return ...``) gives "not done yet"; one that returns ``None`` is reminded of
    ``return``. A wrong result is described: which output differs, by how much and
    in which direction, and whether it is off by the factor 180/pi (degrees for
    radians). An exception is reported by type and message.
    """
    if is_todo(func):
        return say(name, NOT_DONE, "write the function in the exercise cell, then run this check again")
    inputs = list(inputs)
    for k, x in enumerate(inputs):
        args = x if isinstance(x, tuple) else (x,)
        try:
            got = func(*args)
        except Exception as exc:  # the student's code: report, don't crash the notebook
            return say(name, FAIL, f"your function raised {type(exc).__name__}: {exc}")
        if got is Ellipsis:
            return say(name, NOT_DONE, "your function still returns ...; write its body, then run this check again")
        if got is None:
            return say(name, FAIL, "your function returns None: did you forget the return statement?")
        want = reference(*args)
        try:
            g, w = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
        except (TypeError, ValueError):
            return say(name, FAIL, f"test {k + 1}: expected {_values(np.shape(want))}; got {got!r}")
        if g.shape != w.shape:
            if g.size != w.size:
                return say(name, FAIL, f"test {k + 1}: your function returns {_values(g.shape)}; "
                            f"expected {_values(w.shape)}" + (f"; hint: {hint}" if hint else ""))
            g = g.reshape(w.shape)
        if not np.all(np.isfinite(g)) and np.all(np.isfinite(w)):
            bad = int(np.flatnonzero(~np.isfinite(g.ravel()))[0])
            where = "" if g.ndim == 0 else f" at entry {bad + 1} of {g.size}"
            return say(name, FAIL, f"test {k + 1} of {len(inputs)}: your function returned NaN or inf{where} "
                        "(a square root or arcsin of a number out of range, or a division by zero?)"
                        + (f"; hint: {hint}" if hint else ""))
        diff = g - w
        if np.all(np.abs(diff) <= tol):
            continue
        if angle:
            turns = np.round(diff / (2 * np.pi))
            if np.all(np.abs(diff - 2 * np.pi * turns) <= tol):
                return say(name, FAIL, f"test {k + 1} of {len(inputs)}: the right angle plus or minus a full turn: "
                            "give it in (-pi, pi], for example with imu_lab.wrap_angle")
            if np.all(np.abs(np.abs(diff - 2 * np.pi * turns) - np.pi) <= tol):
                return say(name, FAIL, f"test {k + 1} of {len(inputs)}: off by exactly half a turn (180 deg): "
                            "is the sign of an axis flipped?" + (f"; hint: {hint}" if hint else ""))
        return say(name, FAIL, f"test {k + 1} of {len(inputs)}: {_describe(g, w, diff, unit)}"
                    + (f"; hint: {hint}" if hint else ""))
    return say(name, PASS, f"all {len(inputs)} tests agree to within {tol:g}")


def _describe(got: np.ndarray, want: np.ndarray, diff: np.ndarray, unit: str = "") -> str:
    """Say how a wrong result is off, without giving the right one away."""
    i = int(np.argmax(np.abs(diff)))
    part = "the result" if got.ndim == 0 else (f"output {i + 1} of {got.size}" if got.size <= 6
                                                 else f"entry {i + 1} of the {got.size} values returned")
    gi, wi = float(got.flat[i]), float(want.flat[i])
    if wi != 0 and abs(gi / wi - np.degrees(1.0)) < 1e-3 * np.degrees(1.0):
        return f"{part} is 57.3 times too large: degrees instead of radians?"
    if gi != 0 and abs(gi + wi) < 1e-9 * max(1.0, abs(wi)):
        return f"{part} has the wrong sign"
    if got.size > 1 and np.allclose(np.sort(got.ravel()), np.sort(want.ravel())):
        return "the right numbers in the wrong order"
    by = f"{abs(float(diff.flat[i])):.3g} {unit}".rstrip()
    return f"{part} is {'too large' if diff.flat[i] > 0 else 'too small'} by {by}"
