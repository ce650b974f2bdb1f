import numpy as np
import pytest

from imu_lab.lessons.selfcheck import function_verdict as check_function
from imu_lab.lessons.selfcheck import verdict as check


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


def test_function_feedback_names_the_mistake(capsys):
    def ref(a):
        return np.arctan2(a[1], a[2]), np.arctan2(-a[0], np.hypot(a[1], a[2]))

    reading = [[-1.0, 2.0, 9.0]]

    def no_return(a):
        ref(a)

    def degrees(a):
        return np.degrees(ref(a))

    def swapped(a):
        return ref(a)[::-1]

    def flipped(a):
        p, t = ref(a)
        return p, -t

    for f in (no_return, degrees, swapped, flipped):
        assert check_function("f", f, ref, reading, tol=1e-9) == "not yet"
    assert check_function("f", lambda a: ..., ref, reading, tol=1e-9) == "not done yet"
    out = capsys.readouterr().out.splitlines()
    assert "forget the return" in out[0]
    assert "57.3 times too large" in out[1]
    assert "wrong order" in out[2]
    assert "output 2 of 2 has the wrong sign" in out[3]
    assert "not done yet" in out[4]
    # the right answer is never printed
    assert "0.21" not in " ".join(out) and "-0.11" not in " ".join(out)


def test_text_answer_is_refused(capsys):
    assert check("a", "9.81", 9.81, tol=0.1) == "not yet"
    assert "text" in capsys.readouterr().out


def test_wrong_shapes_units_and_scales_are_named(capsys):
    assert check("wn", [10.0, 20.0, 30.0], 95.0, tol=10.0) == "not yet"
    assert check("h", 2.0, [1.0, 2.0, 3.0], tol=0.01) == "not yet"
    assert check("h", [[1.0], [2.0], [3.0]], [1.0, 2.0, 3.0], tol=0.01) == "correct"  # a column is the same numbers
    assert check("spread", 1.66, 0.0166, tol=1e-4) == "not yet"
    assert check("spread %", 0.0166, 1.66, tol=0.01) == "not yet"
    assert check("angle", 30.0, np.radians(30.0), tol=1e-3) == "not yet"
    assert check("angle deg", np.radians(30.0), 30.0, tol=0.1) == "not yet"
    assert check("far off", 7.0, 3.0, tol=0.1) == "not yet"
    out = capsys.readouterr().out.splitlines()
    assert "expected one number; your answer has 3 values (shape (3,))" in out[0]
    assert "expected 3 values (shape (3,)); your answer has one number" in out[1]
    assert "correct" in out[2]
    assert "a percentage where a fraction is expected" in out[3]
    assert "a fraction where a percentage is expected" in out[4]
    assert "in degrees where radians are expected" in out[5]
    assert "in radians where degrees are expected" in out[6]
    assert "too large" in out[7] and "looks" not in out[7]


def test_function_checks_of_angles_name_a_missing_wrap_a_half_turn_and_a_wrong_shape(capsys):
    def ref(x):
        return np.arctan2(-x[1], x[0])

    tests = [np.array([1.0, 1.0]), np.array([-1.0, -0.2])]
    assert check_function("h", lambda x: ref(x) % (2 * np.pi), ref, tests, tol=1e-9, angle=True) == "not yet"
    assert check_function("h", lambda x: np.arctan2(x[1], -x[0]), ref, tests, tol=1e-9, angle=True) == "not yet"
    assert check_function("h", lambda x: np.array([x[0], x[1], 0.0]), ref, tests, tol=1e-9) == "not yet"
    assert check_function("h", lambda x: ref(x) + 0.01, ref, tests, tol=1e-9, unit="rad") == "not yet"
    assert check_function("h", ref, ref, tests, tol=1e-9, angle=True) == "correct"
    out = capsys.readouterr().out.splitlines()
    assert "plus or minus a full turn" in out[0] and "wrap_angle" in out[0]
    assert "half a turn" in out[1]
    assert "returns 3 values (shape (3,)); expected one number" in out[2]
    assert "too large by 0.01 rad" in out[3]


def test_swapped_entries_signs_g_and_an_invalid_reference_are_named(capsys):
    assert check("pair", [1.05, 0.90], [0.90, 1.05], tol=0.01) == "not yet"
    assert check("a_z", -9.81, 9.81, tol=0.05) == "not yet"
    assert check("a_z", 1.0, 9.81, tol=0.01) == "not yet"
    assert check("second", 1.0, np.array([np.nan, np.nan]).mean(), tol=0.01) == "not yet"
    assert check("mixed", [2.0, 0.0, 1.0], [1.0, 1.0, 1.0], tol=0.1) == "not yet"
    out = capsys.readouterr().out.splitlines()
    assert "the right numbers in the wrong order" in out[0]
    assert "right but for its sign" in out[1]
    assert "in g where m/s^2 are expected" in out[2]
    assert "needs your earlier answers first" in out[3]
    assert "2 of 3 entries (1 too large; 1 too small)" in out[4]


def test_slips_are_offered_for_the_answers_unit_only(capsys):
    assert check("wn", 80 / (2 * np.pi), 80.0, tol=1.0, unit="rad/s") == "not yet"
    assert check("wn", np.radians(80.0), 80.0, tol=1.0, unit="rad/s") == "not yet"
    assert check("ratio", 680.0, 6.8, tol=0.1) == "not yet"
    out = capsys.readouterr().out.splitlines()
    assert "in Hz where rad/s are expected: multiply by 2 pi" in out[0]
    assert "looks" not in out[1]  # radians of a frequency in rad/s: no degrees hint
    assert "percentage" not in out[2]  # 6.8 is not a fraction


def test_a_function_returning_nan_is_told_so(capsys):
    import imu_lab

    def bad_tilt(acc):
        return np.arcsin(acc[0] / 9.0), np.arcsin(acc[1] / 9.0)  # arcsin beyond +/-1 gives NaN

    readings = [np.array([9.5, 0.0, 1.0]), np.array([0.0, 0.0, 9.8])]
    with pytest.warns(RuntimeWarning, match="invalid value encountered in arcsin"):  # numpy's, as a student sees it
        assert check_function("my_tilt", bad_tilt, imu_lab.tilt_exact, readings, tol=1e-6) == "not yet"
    out = capsys.readouterr().out
    assert "test 1 of 2: your function returned NaN or inf at entry 1 of 2" in out and "nan rad" not in out


def test_a_long_result_names_the_entry_that_differs(capsys):
    inputs = [np.arange(10.0)]
    assert check_function("f", lambda x: x * 1.0 + (x == 7), lambda x: x * 1.0, inputs, tol=1e-9) == "not yet"
    assert "entry 8 of the 10 values returned is too large by 1" in capsys.readouterr().out
