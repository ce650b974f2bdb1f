"""The conventions of imu-lab, stated once.

Every function in the package, every recording and every notebook uses these.
Data from elsewhere (a public dataset, a phone app, another library) is converted
to them when it is loaded, never later.

Frames
------
Body frame B
    Fixed to the sensor, right-handed. At rest the accelerometer reads +g on the
    axis that points **up** (it measures the specific force, the reaction to
    gravity), as in the course and in the BROAD dataset. A level sensor lying
    flat reads ``a = [0, 0, +9.81] m/s^2``.
Horizon frame H / world frame I
    Right-handed and inertial: x points to **magnetic north**, y to the **west**,
    z **up** (NWU). The horizon frame is the world frame turned about z to the
    body's current heading; roll and pitch are the same in both.

Attitude
--------
Angles: roll ``phi`` about x, pitch ``theta`` about y, yaw ``psi`` about z, all
right-handed (counter-clockwise seen from the tip of the axis). In radians
inside the package; degrees only for display. With z up this means: positive
roll lifts the body's y axis (the left side goes up), positive pitch lowers the
body's x axis (the nose goes down), positive yaw turns the nose to the left.

Rotation order (aerospace Z-Y-X, intrinsic)::

    R = Rz(psi) @ Ry(theta) @ Rx(phi)        # body -> world:  v_I = R @ v_B

The course prints the tilt part as ``Ry(theta) @ Rx(phi)``, which is this order
with ``psi = 0``.

Yaw ``psi = 0`` when the body x axis points to magnetic north; ``psi`` grows
when the body turns to the left (towards west), seen from above. A compass
heading (clockwise from north) is ``-psi``.

Quaternions: Hamilton, scalar first, ``q = [w, x, y, z]``; ``q`` rotates body
vectors into the world frame, ``v_I = q * v_B * conj(q)``, so it describes the
same rotation as ``R``. ``q`` and ``-q`` are the same attitude.

Units
-----
Accelerometer m/s^2, gyroscope rad/s (body rates p, q, r about body x, y, z),
magnetometer uT, time s, angles rad.
"""

from __future__ import annotations

import numpy as np

from .validate import IMULabError, numbers

#: Standard gravity, m/s^2 (the conventional value, ISO 80000-3).
G = 9.80665

#: Units used inside the package, by channel.
UNITS = {
    "t": "s",
    "acc": "m/s^2",
    "gyr": "rad/s",
    "mag": "uT",
    "ref_quat": "1 (unit quaternion [w, x, y, z], body -> world NWU)",
}

#: Gravity as the accelerometer reads it in the world frame at rest (+g on up).
GRAVITY_READING_WORLD = np.array([0.0, 0.0, G])

#: Axis names of the world frame, for labels.
WORLD_AXES = ("north", "west", "up")

#: The rotation order, for labels and checks.
ROTATION_ORDER = "R = Rz(psi) Ry(theta) Rx(phi), body -> world (intrinsic Z-Y-X)"

QUATERNION_ORDER = "[w, x, y, z] (Hamilton, scalar first)"


def deg(x):
    """Radians to degrees, for display only."""
    return np.degrees(x)


def rad(x):
    """Degrees to radians."""
    return np.radians(x)


def wrap_angle(angle):
    """Wrap angles (rad) to the half-open interval (-pi, pi].

    ``wrap_angle(np.pi) == np.pi`` and ``wrap_angle(-np.pi) == np.pi``. NaN stays NaN
    (a missing angle); an infinite angle is refused.
    """
    a = numbers(angle, "angle")
    if np.any(np.isinf(a)):
        raise IMULabError(f"angle has {int(np.isinf(a).sum())} infinite value(s), which have no direction; "
                          "check where they come from (a division by zero?)")
    wrapped = np.pi - np.mod(np.pi - a, 2 * np.pi)
    # np.mod can round up to exactly 2 pi (for a just above pi): that is -pi, which belongs to +pi
    wrapped = np.where(wrapped <= -np.pi, wrapped + 2 * np.pi, wrapped)
    return wrapped if wrapped.ndim else float(wrapped)
