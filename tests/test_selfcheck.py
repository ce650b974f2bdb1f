import numpy as np

from imu_lab.selfcheck import function_verdict as check_function
from imu_lab.selfcheck import verdict as check


def test_check_verdicts(capsys):
    assert check("x", 1.02, 1.0, tol=0.05) == "correct"
    assert check("x", 1.2, 1.0, tol=0.05, hint="look again") == "not yet"
    out = capsys.readouterr().out
    assert "[x] correct" in out and "too large" in out and "hint: look again" in out
    assert "1.0" not in out.split("\n")[1]  # the expected value is never printed
    assert check("x", ..., 1.0, tol=0.05) == "not done yet"
    assert check("x", None, 1.0, tol=0.05) == "not done yet"
    assert check("x", "abc", 1.0, tol=0.05) == "not yet"
    assert check("x", np.nan, 1.0, tol=0.05) == "not yet"
    assert check("arr", [1.0, 2.5], [1.0, 2.0], tol=0.1) == "not yet"
    assert "1 of 2 entries" in capsys.readouterr().out


def test_check_function(capsys):
    ref = np.square
    assert check_function("f", np.square, ref, [1.0, 2.0, (3.0,)], tol=1e-9) == "correct"
    assert check_function("f", lambda x: x * 3, ref, [1.0, 2.0], tol=1e-9) == "not yet"
    assert check_function("f", lambda x: ..., ref, [1.0], tol=1e-9) == "not done yet"
    assert check_function("f", None, ref, [1.0], tol=1e-9) == "not done yet"
    assert check_function("f", lambda x: 1 / 0, ref, [1.0], tol=1e-9) == "not yet"
    out = capsys.readouterr().out
    assert "ZeroDivisionError" in out and "test 1 of 2" in out


def test_public_checks_print_and_return_nothing(capsys):
    from imu_lab import check as public_check
    from imu_lab import check_function as public_check_function

    assert public_check("y", 2.0, 2.0, tol=0.1) is None
    assert public_check_function("g", abs, abs, [-1.0], tol=0.0) is None
    lines = capsys.readouterr().out.splitlines()
    assert lines == ["[y] correct: within 0.1", "[g] correct: all 1 tests agree to within 0"]
