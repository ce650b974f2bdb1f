import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from imu_lab import IMULabError, wrap_angle
from imu_lab.rotations import (
    Rx,
    Ry,
    Rz,
    euler_to_matrix,
    euler_to_quat,
    matrix_to_euler,
    matrix_to_quat,
    quat_angle,
    quat_conj,
    quat_from_rotvec,
    quat_multiply,
    quat_normalize,
    quat_rotate,
    quat_to_euler,
    quat_to_matrix,
)

rng = np.random.default_rng(7)
N = 200
PHI = rng.uniform(-np.pi, np.pi, N)
THETA = rng.uniform(-np.pi / 2 + 0.01, np.pi / 2 - 0.01, N)
PSI = rng.uniform(-np.pi, np.pi, N)


def test_elementary_rotations_turn_axes_right_handed():
    a = np.pi / 2
    # +90 deg about x takes y to z; about y takes z to x; about z takes x to y
    np.testing.assert_allclose(Rx(a) @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(Ry(a) @ [0, 0, 1], [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(Rz(a) @ [1, 0, 0], [0, 1, 0], atol=1e-15)


def test_elementary_rotations_match_course_matrices():
    p = 0.3
    np.testing.assert_allclose(Rx(p), [[1, 0, 0], [0, np.cos(p), -np.sin(p)], [0, np.sin(p), np.cos(p)]])
    np.testing.assert_allclose(Ry(p), [[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])


def test_vectorised_shapes():
    assert Rx(PHI).shape == (N, 3, 3)
    assert euler_to_matrix(PHI, THETA, PSI).shape == (N, 3, 3)
    assert euler_to_quat(PHI, THETA, PSI).shape == (N, 4)
    assert euler_to_matrix(0.1, 0.2).shape == (3, 3)


def test_euler_to_matrix_is_intrinsic_zyx_like_scipy():
    R = euler_to_matrix(PHI, THETA, PSI)
    ref = Rotation.from_euler("ZYX", np.column_stack([PSI, THETA, PHI])).as_matrix()
    np.testing.assert_allclose(R, ref, atol=1e-12)


def test_matrix_euler_round_trip():
    phi, theta, psi = matrix_to_euler(euler_to_matrix(PHI, THETA, PSI))
    np.testing.assert_allclose(phi, PHI, atol=1e-9)
    np.testing.assert_allclose(theta, THETA, atol=1e-9)
    np.testing.assert_allclose(wrap_angle(psi - PSI), 0, atol=1e-9)


def test_gimbal_lock_returns_an_equivalent_attitude():
    for theta in (np.pi / 2, -np.pi / 2):
        R = euler_to_matrix(0.4, theta, 1.1)
        phi2, theta2, psi2 = matrix_to_euler(R)
        assert phi2 == 0.0
        np.testing.assert_allclose(euler_to_matrix(phi2, theta2, psi2), R, atol=1e-7)


def test_quaternion_matches_scipy_and_matrix():
    q = euler_to_quat(PHI, THETA, PSI)
    ref = Rotation.from_euler("ZYX", np.column_stack([PSI, THETA, PHI])).as_quat(scalar_first=True)
    np.testing.assert_allclose(quat_normalize(q), quat_normalize(ref), atol=1e-12)
    np.testing.assert_allclose(quat_to_matrix(q), euler_to_matrix(PHI, THETA, PSI), atol=1e-12)
    np.testing.assert_allclose(quat_normalize(matrix_to_quat(quat_to_matrix(q))), quat_normalize(q), atol=1e-9)


def test_quat_to_euler_round_trip():
    phi, theta, psi = quat_to_euler(euler_to_quat(PHI, THETA, PSI))
    np.testing.assert_allclose(phi, PHI, atol=1e-9)
    np.testing.assert_allclose(theta, THETA, atol=1e-9)


def test_known_quaternion_rotates_body_into_world():
    # yaw +90 deg: the body x axis points west (world +y in NWU)
    q = euler_to_quat(0.0, 0.0, np.pi / 2)
    np.testing.assert_allclose(q, [np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)], atol=1e-15)
    np.testing.assert_allclose(quat_rotate(q, [1, 0, 0]), [0, 1, 0], atol=1e-15)


def test_hamilton_product_composes_rotations():
    q1 = euler_to_quat(PHI, THETA, PSI)
    q2 = euler_to_quat(PSI, THETA / 2, PHI)
    R12 = quat_to_matrix(quat_multiply(q1, q2))
    np.testing.assert_allclose(R12, quat_to_matrix(q1) @ quat_to_matrix(q2), atol=1e-12)
    ident = quat_multiply(q1, quat_conj(q1))
    np.testing.assert_allclose(ident, np.tile([1, 0, 0, 0], (N, 1)), atol=1e-12)


def test_rotvec_quaternion():
    np.testing.assert_allclose(quat_from_rotvec([0, 0, 0]), [1, 0, 0, 0])
    rv = rng.normal(size=(50, 3))
    ref = Rotation.from_rotvec(rv).as_quat(scalar_first=True)
    np.testing.assert_allclose(quat_normalize(quat_from_rotvec(rv)), quat_normalize(ref), atol=1e-12)


def test_quat_angle():
    q1 = euler_to_quat(0.0, 0.0, 0.0)
    q2 = euler_to_quat(0.0, 0.0, np.radians(30))
    assert quat_angle(q1, q2) == pytest.approx(np.radians(30))
    assert quat_angle(q2, -q2) == pytest.approx(0.0, abs=1e-7)


def test_wrap_angle_half_open_interval():
    np.testing.assert_allclose(wrap_angle(np.array([np.pi, -np.pi, 3 * np.pi, 0.5, -4.0])),
                               [np.pi, np.pi, np.pi, 0.5, -4.0 + 2 * np.pi])
    assert wrap_angle(-np.pi) == np.pi


def test_bad_quaternion_input_is_explained():
    with pytest.raises(IMULabError, match="transposed"):
        quat_to_matrix(np.ones((4, 10)))
    with pytest.raises(IMULabError, match="zero-length"):
        quat_to_matrix([0, 0, 0, 0])
    with pytest.raises(IMULabError, match=r"\(3, 3\)"):
        matrix_to_euler(np.eye(4))
