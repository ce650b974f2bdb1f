"""Input checks shared by the package: clear errors instead of silent nonsense."""

from __future__ import annotations

import numpy as np


class IMULabError(ValueError):
    """Bad input to imu-lab. The message says what is wrong and what to do."""


def vectors(x, name: str, width: int = 3) -> tuple[np.ndarray, bool]:
    """Return ``x`` as a float array of shape (N, width) and whether it was one sample.

    Accepts one sample of shape (width,) or N samples of shape (N, width).
    A (width, N) array is refused with a hint to transpose it.
    """
    a = np.asarray(x, dtype=float)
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


def finite(a: np.ndarray, name: str) -> np.ndarray:
    """Refuse NaN or inf, naming how many and where the first one is."""
    bad = ~np.isfinite(a)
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
