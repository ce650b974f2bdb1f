"""Input checks shared by the package: clear errors instead of silent nonsense."""

from __future__ import annotations

import os
import sys
import warnings

import numpy as np

_PACKAGE = os.path.dirname(os.path.abspath(__file__))


class IMULabError(ValueError):
    """Bad input to imu-lab. The message says what is wrong and what to do."""


def vectors(x, name: str, width: int = 3) -> tuple[np.ndarray, bool]:
    """Return ``x`` as a float array of shape (N, width) and whether it was one sample.

    Accepts one sample of shape (width,) or N samples of shape (N, width).
    A (width, N) array is refused with a hint to transpose it.
    """
    a = numbers(x, name)
    if a.ndim == 1 and a.shape[0] == width:
        return a[np.newaxis, :], True
    if a.ndim == 2 and a.shape[1] == width:
        return a, False
    if a.ndim == 2 and a.shape[0] == width:
        raise IMULabError(
            f"{name} must have shape (N, {width}), one row per sample; "
            f"got {a.shape}. It looks transposed: pass {name}.T"
        )
    raise IMULabError(
        f"{name} must have shape (N, {width}) or ({width},); got {a.shape}"
    )


def numbers(x, name: str) -> np.ndarray:
    """``x`` as a float array, or a clear error if it holds something else (text, None, ragged lists, complex)."""
    if getattr(getattr(x, "dtype", None), "kind", "") == "c":  # one attribute look-up: no cost on real arrays
        raise _complex(x, name)
    try:
        return np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        if _is_complex(x):
            raise _complex(x, name) from None
        raise IMULabError(f"{name} must be numbers (a float array); got {_short(x)}") from None


def _is_complex(x) -> bool:
    try:
        return bool(np.iscomplexobj(x))
    except (TypeError, ValueError):
        return False


def _complex(x, name: str) -> IMULabError:
    """The error for complex numbers: numpy would drop their imaginary parts with only a ComplexWarning."""
    return IMULabError(
        f"{name} holds complex numbers (got {_short(x)}); the sensors measure real numbers, and casting would "
        f"silently drop the imaginary parts. Pass np.real({name}) if they are only rounding noise (after an FFT "
        "round trip, say), or the magnitudes np.abs(...) if that is what you mean")


def _short(x) -> str:
    text = " ".join(repr(x).split())  # one line: an array's repr breaks its rows
    return text if len(text) <= 60 else text[:57] + "..."


def positive(x, name: str, unit: str = "", fix: str = "") -> float:
    """``x`` as a positive, finite float, or a clear error naming it, its unit and (if given) the fix."""
    value = _scalar(x)
    if not (np.isfinite(value) and value > 0):
        raise IMULabError(f"{name} must be a positive number{f' ({unit})' if unit else ''}; got {_short(x)}"
                          + (f". {fix}" if fix else ""))
    return value


def nonnegative(x, name: str, unit: str = "", fix: str = "") -> float:
    """``x`` as a finite float >= 0 (a standard deviation, a noise density), or a clear error."""
    value = _scalar(x)
    if not (np.isfinite(value) and value >= 0):
        raise IMULabError(f"{name} must be a number >= 0{f' ({unit})' if unit else ''}; got {_short(x)}"
                          + (f". {fix}" if fix else ""))
    return value


def _scalar(x) -> float:
    # one number (a size-1 array too); NaN for anything else, which the callers refuse
    if getattr(getattr(x, "dtype", None), "kind", "") == "c":
        return float("nan")  # complex: refused, not cast (a Python complex fails the cast below)
    try:
        a = np.asarray(x, dtype=float)
        return float(a.reshape(-1)[0]) if a.size == 1 else float("nan")
    except (TypeError, ValueError):
        return float("nan")


def _inside(filename: str) -> bool:
    """Whether ``filename`` is one of the package's own files (its subpackages included)."""
    path = os.path.abspath(filename)
    return path.startswith(_PACKAGE + os.sep)


class UnitWarning(UserWarning):
    """Numbers that fit another unit better than the course's (deg/s where rad/s is expected)."""


def caller_level() -> int:
    """The ``stacklevel`` of the first caller outside the package, so that a warning names the user's line."""
    frame, level = sys._getframe(1), 1
    while frame is not None and _inside(frame.f_code.co_filename):
        frame, level = frame.f_back, level + 1
    return level


def radians(x, name: str, limit: float = 2 * np.pi, what: str = "2 pi rad (a full turn)") -> None:
    """Warn (:class:`UnitWarning`) when angles ``x`` look like degrees: some finite ``|x|`` above ``limit`` rad.

    An attitude angle beyond a full turn, or a dip beyond pi/2 (``limit``, described by
    ``what``), is almost surely in degrees. A warning, not an error: the numbers may be right.
    """
    a = np.abs(numbers(x, name))
    a = a[np.isfinite(a)]
    if a.size and a.max() > limit:
        warnings.warn(
            f"{name} looks like degrees, not rad: |{name}| reaches {float(a.max()):.4g}, more than {what}. "
            f"Angles are in rad: pass np.radians({name}) (if these really are radians, ignore "
            "imu_lab.validate.UnitWarning)",
            UnitWarning, stacklevel=caller_level(),
        )


def broadcast(**arrays) -> tuple[np.ndarray, ...]:
    """The arrays broadcast to one shape (numpy's rules), or an error naming each one's shape."""
    a = [numbers(v, k) for k, v in arrays.items()]
    try:
        return np.broadcast_arrays(*a)
    except ValueError:
        shapes = ", ".join(f"{k} {v.shape}" for k, v in zip(arrays, a, strict=True))
        raise IMULabError(
            f"{', '.join(arrays)} must be scalars or arrays of one length (one value per sample); got {shapes}"
        ) from None


def per_reading(n: int | None, **angles) -> list[np.ndarray]:
    """Angles (rad) as scalars or (N,) arrays with one value per reading (``n`` readings; None: one).

    Refuses other shapes, arrays of different lengths, and NaN or inf.
    """
    out = []
    for name, x in angles.items():
        a = numbers(x, name)
        if a.ndim > 1 or (a.ndim == 1 and n is not None and a.size not in (1, n)):
            want = "a scalar or one value per reading" + (f" ({n})" if n is not None else "")
            raise IMULabError(f"{name} must be {want}, in rad; got shape {a.shape}")
        out.append(finite(a, name))
    sizes = {a.size for a in out if a.ndim == 1}
    if len(sizes) > 1:
        raise IMULabError(f"{', '.join(angles)} must have one length; got shapes {[a.shape for a in out]}")
    return out


def finite(a: np.ndarray, name: str) -> np.ndarray:
    """Refuse NaN or inf, naming how many and where the first one is."""
    with np.errstate(over="ignore", invalid="ignore"):
        total = np.sum(a)
    if np.isfinite(total):  # one NaN or inf makes the sum NaN or inf: one fast pass, no mask (3x faster)
        return a
    bad = ~np.isfinite(a)  # some are, or finite values overflowed the sum: look at each
    if bad.any() and np.ndim(a) == 0:
        raise IMULabError(f"{name} is {float(a)}; give a finite number")
    if bad.any():
        first = np.argwhere(bad)[0]
        raise IMULabError(
            f"{name} has {int(bad.sum())} NaN or inf values (first at index "
            f"{tuple(int(i) for i in first)}); drop or interpolate those samples first"
        )
    return a


def nonzero_norm(a: np.ndarray, name: str, what: str = "vector") -> np.ndarray:
    """Return the row norms of ``a`` and refuse rows of zero length."""
    n = np.linalg.norm(a, axis=-1)
    zero = n == 0
    if zero.any():
        raise IMULabError(
            f"{name} has {int(zero.sum())} zero-length {what}(s) (first at row "
            f"{int(np.argmax(zero))}); no direction can be read from them"
        )
    return n


def no_zero_rows(a: np.ndarray, name: str, what: str = "vector") -> np.ndarray:
    """Refuse rows that are all zero (no direction can be read from them); cheaper than a norm."""
    zero = ~np.any(a, axis=-1)
    if zero.any():
        raise IMULabError(
            f"{name} has {int(zero.sum())} zero-length {what}(s) (first at row "
            f"{int(np.argmax(zero))}); no direction can be read from them"
        )
    return a
