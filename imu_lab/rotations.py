"""Rotations: matrices, Euler angles and quaternions in the course's convention.

Convention (see :mod:`imu_lab.conventions`): body -> world,

    R = Rz(psi) @ Ry(theta) @ Rx(phi),        v_I = R @ v_B,

with roll ``phi``, pitch ``theta``, yaw ``psi`` in rad, and quaternions
``q = [w, x, y, z]`` (Hamilton, scalar first) with ``v_I = q v_B q*``.

Every function takes one attitude or N of them: angles of shape () or (N,),
matrices (3, 3) or (N, 3, 3), quaternions (4,) or (N, 4). A row of NaN (a reference
that was lost for a moment) gives a row of NaN; anything else that is not an attitude
(a matrix that is not a rotation, a zero quaternion, arrays of different lengths) is
refused with :class:`~imu_lab.validate.IMULabError`.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from .validate import IMULabError, broadcast, nonzero_norm, numbers, vectors


def Rx(phi):
    """Elementary rotation about x by ``phi`` (rad)::

    Rx = [[1, 0, 0], [0, cos phi, -sin phi], [0, sin phi, cos phi]]
    """
    c, s = np.cos(phi), np.sin(phi)
    o, z = np.ones_like(c), np.zeros_like(c)
    return np.stack([o, z, z, z, c, -s, z, s, c], axis=-1).reshape(np.shape(c) + (3, 3))


def Ry(theta):
    """Elementary rotation about y by ``theta`` (rad)::

    Ry = [[cos theta, 0, sin theta], [0, 1, 0], [-sin theta, 0, cos theta]]
    """
    c, s = np.cos(theta), np.sin(theta)
    o, z = np.ones_like(c), np.zeros_like(c)
    return np.stack([c, z, s, z, o, z, -s, z, c], axis=-1).reshape(np.shape(c) + (3, 3))


def Rz(psi):
    """Elementary rotation about z by ``psi`` (rad)::

    Rz = [[cos psi, -sin psi, 0], [sin psi, cos psi, 0], [0, 0, 1]]
    """
    c, s = np.cos(psi), np.sin(psi)
    o, z = np.ones_like(c), np.zeros_like(c)
    return np.stack([c, -s, z, s, c, z, z, z, o], axis=-1).reshape(np.shape(c) + (3, 3))


def euler_to_matrix(phi, theta, psi=0.0):
    """Body -> world matrix ``R = Rz(psi) Ry(theta) Rx(phi)`` (angles in rad)."""
    phi, theta, psi = broadcast(phi=phi, theta=theta, psi=psi)
    return Rz(psi) @ Ry(theta) @ Rx(phi)


def _matrices(R) -> np.ndarray:
    """``R`` as rotation matrices (..., 3, 3); refuses other shapes and matrices that are not rotations."""
    R = numbers(R, "R")
    if R.ndim < 2 or R.shape[-2:] != (3, 3):
        raise IMULabError(f"rotation matrices must have shape (3, 3) or (N, 3, 3); got {R.shape}")
    ok = np.all(np.isfinite(R), axis=(-2, -1))  # NaN matrices pass through as NaN
    Rf = np.where(ok[..., None, None], R, np.eye(3))
    off = np.abs(np.einsum("...ki,...kj->...ij", Rf, Rf) - np.eye(3)).max(axis=(-2, -1))
    det = np.linalg.det(Rf)
    bad = (off > 1e-6) | (det < 0)
    if np.any(bad):
        k = tuple(int(i) for i in np.argwhere(np.atleast_1d(bad))[0])
        which = "R" if R.ndim == 2 else f"R[{', '.join(map(str, k))}]"
        raise IMULabError(
            f"{which} is not a rotation matrix: R^T R differs from I by {np.atleast_1d(off)[k]:.2g} and "
            f"det R = {np.atleast_1d(det)[k]:.3g} (a rotation has R^T R = I and det R = +1); build it with "
            "euler_to_matrix or quat_to_matrix, or orthonormalise a measured one first"
        )
    return R


def matrix_to_euler(R):
    """Roll, pitch, yaw (rad) of a body -> world matrix ``R = Rz Ry Rx``.

    From the matrix entries::

        theta = -asin(R[2, 0]),  phi = atan2(R[2, 1], R[2, 2]),  psi = atan2(R[1, 0], R[0, 0])

    Pitch lies in [-pi/2, pi/2]; at gimbal lock (|theta| = pi/2) roll and yaw are
    not separable and roll is returned as 0.
    """
    return _euler(_matrices(R))


def _euler(R: np.ndarray):
    s = np.clip(-R[..., 2, 0], -1.0, 1.0)
    theta = np.arcsin(s)
    lock = np.abs(s) > 1 - 1e-12
    phi = np.where(lock, 0.0, np.arctan2(R[..., 2, 1], R[..., 2, 2]))
    psi = np.where(lock, np.arctan2(-R[..., 0, 1], R[..., 1, 1]), np.arctan2(R[..., 1, 0], R[..., 0, 0]))
    return phi, theta, psi


def _quats(q, name="q"):
    q, single = vectors(q, name, width=4)
    n = nonzero_norm(q, name, "quaternion")
    return q / n[:, None], single


def _out(a, single):
    return a[0] if single else a


def quat_normalize(q):
    """Unit quaternion(s) with a non-negative scalar part (q and -q are the same attitude)."""
    q, single = _quats(q)
    q = np.where(q[:, :1] < 0, -q, q)
    return _out(q, single)


def _last_axis(x, name: str, width: int = 4) -> np.ndarray:
    """``x`` as an array of shape (..., width): (width,) or (N, width), any leading shape."""
    a = numbers(x, name)
    if a.ndim == 0 or a.shape[-1] != width:
        hint = f". It looks transposed: pass {name}.T" if a.ndim == 2 and a.shape[0] == width else ""
        raise IMULabError(f"{name} must have shape (N, {width}) or ({width},); got {a.shape}{hint}")
    return a


def _same_count(a: tuple, b: tuple, names: str) -> None:
    """Refuse leading shapes ``a`` and ``b`` (of two inputs) that do not broadcast."""
    try:
        np.broadcast_shapes(a[:-1], b[:-1])
    except ValueError:
        raise IMULabError(
            f"{names} must hold one sample each, one and N, or the same number N; got shapes {a} and {b}"
        ) from None


def quat_conj(q):
    """Conjugate ``[w, -x, -y, -z]``: the inverse rotation of a unit quaternion."""
    return _last_axis(q, "q") * np.array([1.0, -1.0, -1.0, -1.0])


def quat_multiply(p, q):
    """Hamilton product ``p * q`` (apply q first, then p), for (4,) or (N, 4) inputs."""
    p = _last_axis(p, "p")
    q = _last_axis(q, "q")
    _same_count(p.shape, q.shape, "p and q")
    pw, px, py, pz = np.moveaxis(p, -1, 0)
    qw, qx, qy, qz = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ],
        axis=-1,
    )


def quat_to_matrix(q):
    """Body -> world rotation matrix of unit quaternion(s) ``[w, x, y, z]``."""
    q, single = _quats(q)
    w, x, y, z = q.T
    R = np.stack(
        [
            1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
        ],
        axis=-1,
    ).reshape(-1, 3, 3)
    return _out(R, single)


def matrix_to_quat(R):
    """Unit quaternion ``[w, x, y, z]`` (w >= 0) of rotation matrix(es), via scipy."""
    R = _matrices(R)
    ok = np.all(np.isfinite(R), axis=(-2, -1))
    q = Rotation.from_matrix(np.where(ok[..., None, None], R, np.eye(3))).as_quat(scalar_first=True)
    return quat_normalize(np.where(ok[..., None], q, np.nan))


def euler_to_quat(phi, theta, psi=0.0):
    """Quaternion ``q = qz(psi) * qy(theta) * qx(phi)`` of roll, pitch, yaw (rad)."""
    phi, theta, psi = broadcast(phi=phi, theta=theta, psi=psi)
    cf, sf = np.cos(phi / 2), np.sin(phi / 2)
    ct, st = np.cos(theta / 2), np.sin(theta / 2)
    cp, sp = np.cos(psi / 2), np.sin(psi / 2)
    return np.stack(
        [
            cp * ct * cf + sp * st * sf,
            cp * ct * sf - sp * st * cf,
            cp * st * cf + sp * ct * sf,
            sp * ct * cf - cp * st * sf,
        ],
        axis=-1,
    )


def quat_to_euler(q):
    """Roll, pitch, yaw (rad) of unit quaternion(s), Z-Y-X order (see :func:`matrix_to_euler`)."""
    return _euler(quat_to_matrix(q))


def quat_rotate(q, v):
    """Rotate body vectors into the world frame: ``v_I = q v_B q*``.

    ``q`` is (4,) or (N, 4), ``v`` is (3,) or (N, 3); they broadcast.
    """
    R = quat_to_matrix(q)
    v = _last_axis(v, "v", 3)
    _same_count(np.shape(q), v.shape, "q and v")
    return np.einsum("...ij,...j->...i", R, v)


def quat_from_rotvec(rotvec):
    """Quaternion of a rotation vector (axis * angle, rad): ``[cos(a/2), sin(a/2) * axis]``.

    This is ``exp(0.5 * rotvec)``; the zero vector gives the identity.
    """
    r, single = vectors(rotvec, "rotvec")
    angle = np.linalg.norm(r, axis=1)
    # sin(a/2)/a -> 1/2 as a -> 0; np.sinc(x) = sin(pi x)/(pi x)
    k = 0.5 * np.sinc(angle / (2 * np.pi))
    q = np.column_stack([np.cos(angle / 2), k[:, None] * r])
    return _out(q, single)


def quat_angle(q1, q2):
    """The angle (rad, in [0, pi]) of the rotation that takes attitude q2 to q1."""
    q1, s1 = _quats(q1, "q1")
    q2, s2 = _quats(q2, "q2")
    d = np.abs(np.sum(q1 * q2, axis=1))
    ang = 2 * np.arccos(np.clip(d, 0.0, 1.0))
    return ang[0] if (s1 and s2) else ang
