"""Helpers that more than one test file uses (plain functions; the shared fixtures are in conftest.py)."""

import numpy as np


def fibonacci_sphere(n: int, radius: float = 1.0) -> np.ndarray:
    """``n`` points spread evenly over a sphere of ``radius`` (the Fibonacci lattice), (n, 3)."""
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    a = np.pi * (1 + 5**0.5) * k
    r = np.sqrt(1 - z * z)
    return radius * np.column_stack([r * np.cos(a), r * np.sin(a), z])
