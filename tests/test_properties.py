"""Property-based tests (hypothesis): each estimator inverts its model over the whole valid range.

Runs are bounded (``max_examples`` 60, no deadline) and write no example database.
"""

import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from imu_lab import G, IMULabError, Recording, coverage, tilt
from imu_lab import heading as hd
from imu_lab import magnetometer as mg
from imu_lab import rotations as rot
from imu_lab.conventions import wrap_angle
from imu_lab.recordings import files, tables

PROPS = settings(max_examples=60, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])

PI = np.pi
ANGLE = st.floats(-PI, PI)  # roll and yaw: the whole circle
PITCH = st.floats(-np.radians(89.0), np.radians(89.0))  # away from gimbal lock (+/-90 deg)
TILT = st.floats(-np.radians(80.0), np.radians(80.0))


def angle_gap(a, b):
    """|a - b| as angles (rad): 0 for pi and -pi."""
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b)))))


# --- rotation -> gravity -> tilt ------------------------------------------------------------------
@PROPS
@given(phi=ANGLE, theta=PITCH, psi=ANGLE, g=st.floats(0.1, 100.0))
def test_exact_tilt_recovers_roll_and_pitch_of_any_attitude(phi, theta, psi, g):
    a = tilt.gravity_in_body(phi, theta, psi, g=g)  # any unit: only the direction matters
    est_phi, est_theta = tilt.tilt_exact(a)
    assert angle_gap(est_phi, phi) < 1e-9  # upside down too: roll is atan2's full circle
    assert abs(est_theta - theta) < 1e-9


@PROPS
@given(st.lists(st.tuples(ANGLE, PITCH, ANGLE), min_size=1, max_size=20))
def test_exact_tilt_on_a_batch_equals_it_sample_by_sample(poses):
    phi, theta, psi = np.array(poses).T
    a = tilt.gravity_in_body(phi, theta, psi)
    batch = tilt.tilt_exact(a)
    for k in range(len(poses)):
        assert tilt.tilt_exact(a[k]) == (batch[0][k], batch[1][k])


@PROPS
@given(phi=st.floats(-np.radians(89.0), np.radians(89.0)), theta=PITCH)
def test_the_course_form_is_exact_for_the_order_it_was_derived_for(phi, theta):
    # the course's atan formulas invert R = Rx(phi) Ry(theta) wherever a_z > 0
    est_phi, est_theta = tilt.tilt_course(tilt.gravity_in_body(phi, theta, order="xy"))
    assert abs(est_phi - phi) < 1e-9 and abs(est_theta - theta) < 1e-9


# --- distort -> calibrate ---------------------------------------------------------------------------
def fibonacci_sphere(n):
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    a = PI * (1 + 5**0.5) * k
    r = np.sqrt(1 - z * z)
    return np.column_stack([r * np.cos(a), r * np.sin(a), z])


SPHERE = fibonacci_sphere(400)
VEC3 = st.tuples(st.floats(-60.0, 60.0), st.floats(-60.0, 60.0), st.floats(-60.0, 60.0))


@PROPS
@given(h=VEC3, scales=st.tuples(*[st.floats(0.7, 1.4)] * 3), axes=st.tuples(ANGLE, PITCH, ANGLE),
       field=st.floats(20.0, 70.0))
def test_the_ellipsoid_fit_undoes_any_hard_and_soft_iron(h, scales, axes, field):
    """m_raw = D m + h with D = U diag(s) U^T (symmetric positive definite, stretched 0.7-1.4 along
    random directions U) and h up to 60 uT: the fit finds h and S = D^-1, and |m| is one again."""
    U = rot.euler_to_matrix(*axes)
    D = U @ np.diag(scales) @ U.T
    raw = mg.distort(field * SPHERE, h, D)
    cal = mg.calibrate_ellipsoid(raw, field_uT=field)  # the full sphere: no coverage warning (pytest: error)
    np.testing.assert_allclose(cal.h, h, atol=1e-6 * field)
    np.testing.assert_allclose(cal.S, np.linalg.inv(D), atol=1e-7)
    assert cal.n_rejected == 0
    assert coverage.magnitude_spread(cal.apply(raw)) < 1e-9
    np.testing.assert_allclose(np.linalg.norm(cal.apply(raw), axis=1), field, rtol=1e-8)


# --- rotation conversions round-trip ------------------------------------------------------------------
@PROPS
@given(phi=ANGLE, theta=PITCH, psi=ANGLE)
def test_euler_matrix_and_quaternion_round_trip(phi, theta, psi):
    R = rot.euler_to_matrix(phi, theta, psi)
    q = rot.euler_to_quat(phi, theta, psi)
    np.testing.assert_allclose(rot.quat_to_matrix(q), R, atol=1e-12)
    for back in (rot.matrix_to_euler(R), rot.quat_to_euler(q)):
        assert angle_gap(back[0], phi) < 1e-9 and abs(back[1] - theta) < 1e-9 and angle_gap(back[2], psi) < 1e-9
    q2 = rot.matrix_to_quat(R)
    assert q2[0] >= 0 and abs(abs(q2 @ q) - 1.0) < 1e-12  # the same attitude (q and -q are one)


@PROPS
@given(st.tuples(*[st.floats(-1.0, 1.0)] * 4).filter(lambda v: np.linalg.norm(v) > 1e-3))
def test_any_quaternion_survives_matrix_and_euler_and_back(v):
    q = rot.quat_normalize(v)
    R = rot.quat_to_matrix(q)
    q2 = rot.matrix_to_quat(R)
    assert q2[0] >= 0 and abs(abs(q2 @ q) - 1.0) < 1e-12  # the same attitude (w = 0 leaves the sign open)
    phi, theta, psi = rot.quat_to_euler(q)
    if abs(theta) < np.radians(89.0):  # away from gimbal lock the angles give the attitude back
        assert abs(abs(rot.euler_to_quat(phi, theta, psi) @ q) - 1.0) < 1e-12
    np.testing.assert_allclose(rot.quat_multiply(q, rot.quat_conj(q)), [1.0, 0.0, 0.0, 0.0], atol=1e-12)


# --- heading across the whole circle ------------------------------------------------------------------------
@PROPS
@given(phi=TILT, theta=TILT, psi=ANGLE, dip=st.floats(-np.radians(80.0), np.radians(80.0)))
def test_tilt_compensated_heading_recovers_any_yaw(phi, theta, psi, dip):
    m_body = np.einsum("ji,j->i", rot.euler_to_matrix(phi, theta, psi), hd.field_world(dip, 50.0))
    est = hd.heading_from_body(m_body, phi, theta)
    assert -PI < est <= PI
    assert abs(hd.heading_error(est, psi)) < 1e-9


# --- wrap_angle -----------------------------------------------------------------------------------------------
@PROPS
@given(st.floats(allow_nan=False, allow_infinity=False))
def test_wrap_angle_lands_in_minus_pi_to_pi(a):
    w = wrap_angle(a)
    assert -PI < w <= PI
    if abs(a) < 1e6:  # the same direction (the rounding of a - 2 pi k grows with |a|)
        assert angle_gap(w, a) < 1e-15 * max(1.0, abs(a)) * 8


@PROPS
@given(st.lists(st.floats(-1e4, 1e4), min_size=1, max_size=50))
def test_wrap_angle_on_arrays_and_its_edges(values):
    w = wrap_angle(np.array(values + [PI, -PI, 3 * PI, np.nextafter(PI, 4.0)]))
    assert np.all((w > -PI) & (w <= PI))
    assert w[-4] == PI and w[-3] == PI


# --- the table reader: any table, any spreadsheet variant, reads back exactly ---------------------------------
FLOAT = st.one_of(st.floats(allow_nan=False, allow_infinity=False), st.floats(-20.0, 20.0), st.integers(-999, 999))
VARIANT = st.sampled_from([(",", "."), ("\t", "."), (";", "."), ("\t", ","), (";", ",")])


@PROPS
@given(variant=VARIANT, width=st.integers(2, 6), data=st.data())
def test_read_table_gives_back_every_number_and_blank(variant, width, data):
    sep, decimal = variant
    rows = data.draw(st.lists(st.lists(st.one_of(st.none(), FLOAT), min_size=width, max_size=width)
                              .filter(lambda r: any(v is not None for v in r)), min_size=1, max_size=30))
    want = np.array([[np.nan if v is None else float(v) for v in r] for r in rows])
    lines = [sep.join(f'"c{j}"' for j in range(width))]
    lines += [sep.join("" if v is None else repr(float(v)).replace(".", decimal) for v in r) for r in rows]
    text = "\n".join(lines) + "\n"
    header, got = tables.read_table(text)
    assert header == [f"c{j}" for j in range(width)]
    np.testing.assert_array_equal(got, want)
    with tempfile.TemporaryDirectory() as d:  # the file path reads the same (numpy's chunked reader when clean)
        path = Path(d) / "t.csv"
        path.write_text(text, encoding="utf-8")
        np.testing.assert_array_equal(tables.read_table(path)[1], want)


@pytest.mark.parametrize("n", [1, 2, 65_535, 65_536, 65_537])
def test_read_table_across_block_edges(n):
    # blank fields send the reader through its line-by-line path, which works in blocks of 65 536 lines
    x = np.arange(2.0 * n).reshape(n, 2)
    text = "a;b\n" + "\n".join(f"{a:g};" if k % 3 == 0 else f"{a:g};{b:g}" for k, (a, b) in enumerate(x)) + "\n"
    x[::3, 1] = np.nan
    np.testing.assert_array_equal(tables.read_table(text)[1], x)


# --- the CSV loader on damaged logs: a recording that is right, or the project's clear error -----------------
CELL = st.one_of(st.just("ok"), st.just("blank"), st.just("inf"), st.just("text"))


@PROPS
@given(variant=VARIANT, n=st.integers(1, 60), damage=st.lists(st.tuples(st.integers(0, 59), st.integers(0, 9), CELL),
                                                               max_size=8),
       swaps=st.lists(st.integers(0, 58), max_size=2))
def test_load_csv_on_damaged_logs_loads_right_or_refuses_clearly(variant, n, damage, swaps):
    sep, decimal = variant
    t = np.arange(n) / 100.0
    cells = np.column_stack([t, np.tile([0.1, -0.2, G, 0.01, 0.02, -0.03, 20.0, -3.0, -40.0], (n, 1)) + t[:, None]])
    text = cells.astype(object)
    for row, col, kind in damage:
        if row < n and kind != "ok":
            text[row, col] = {"blank": np.nan, "inf": np.inf, "text": "x"}[kind]
    for k in swaps:
        if k + 1 < n:
            text[[k, k + 1]] = text[[k + 1, k]]
    def cell(v):
        if isinstance(v, str):
            return v
        return "" if np.isnan(v) else repr(float(v)).replace(".", decimal)

    lines = [sep.join(["t", "ax", "ay", "az", "gx", "gy", "gz", "mx", "my", "mz"])]
    lines += [sep.join(cell(v) for v in r) for r in text]
    cols = {"t": "t", "acc": ["ax", "ay", "az"], "gyr": ["gx", "gy", "gz"], "mag": ["mx", "my", "mz"]}
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "log.csv"
        path.write_text("\n".join(lines) + "\n", encoding="utf-8")
        try:
            rec = files.load_csv(path, cols, max_gap=None)
        except IMULabError as e:
            assert str(e) and "Traceback" not in str(e)
            return
    assert isinstance(rec, Recording) and len(rec) >= 2
    assert np.all(np.diff(rec.t) > 0) and rec.t[0] == 0.0
    for ch in (rec.acc, rec.gyr, rec.mag):
        assert np.all(np.isfinite(ch))
    # every value is a reading or lies between two readings of the file (no invented numbers)
    lo, hi = cells[:, 1:].min(axis=0), cells[:, 1:].max(axis=0)
    got = np.column_stack([rec.acc, rec.gyr, rec.mag])
    assert np.all(got >= lo - 1e-9) and np.all(got <= hi + 1e-9)
