"""Madgwick's and Mahony's attitude filters, written out sample by sample.

Both filters estimate the attitude ``q`` (Hamilton, ``[w, x, y, z]``, body -> earth,
``v_E = q v_B q*``) from the gyroscope ``omega`` (rad/s, body frame), the accelerometer
``a`` (any unit: it is normalised; at rest it points *up*, ``a ~ +g e_z``) and, in the 9D
(MARG) form, the magnetometer ``m`` (any unit: normalised).

Frames. The papers' equations use an earth frame with x toward magnetic north, z up and so
y west (North-West-Up). The functions here run those equations unchanged and hand back the
attitude in the East-North-Up frame of the BROAD benchmark::

    q_ENU = q_z(+90 deg) (x) q_NWU,        q_z(+90 deg) = [cos 45 deg, 0, 0, sin 45 deg]

(the earth-frame rotation that takes north ``[1, 0, 0]_NWU`` to ``[0, 1, 0]_ENU``). Heading is
measured from magnetic north; no declination is applied.

Time step. Every sample advances the state by the fixed ``dt = 1 / fs`` (s).

Sources of the equations:

* S. O. H. Madgwick, "An efficient orientation filter for inertial and inertial/magnetic
  sensor arrays", report, University of Bristol, 2010 (gradient-descent step, eqs. for
  ``f_g, J_g, f_b, J_b`` and the earth-field reference ``b = [0, b_x, 0, b_z]``).
* R. Mahony, T. Hamel, J.-M. Pflimlin, "Nonlinear complementary filters on the special
  orthogonal group", IEEE Trans. Automatic Control 53(5), 2008 (explicit complementary
  filter with proportional gain ``Kp`` and integral gain ``Ki``).

The inner loops use plain Python floats in double precision (no small numpy arrays): about
10^5 samples per second for Madgwick and 2 x 10^5 for Mahony on one core.
"""

from __future__ import annotations

import math

import numpy as np

#: Earth-frame rotation NWU -> ENU: ``q_ENU = Q_NWU_TO_ENU (x) q_NWU``.
Q_NWU_TO_ENU = (math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))


def _qmul(p, q):
    """Hamilton product ``p (x) q`` of two 4-tuples."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return (pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw)


def _quat_from_matrix(R):
    """Unit quaternion ``q`` with ``quat_to_matrix(q) == R`` (R a 3x3 rotation matrix)."""
    w = math.sqrt(max(0.0, 1 + R[0][0] + R[1][1] + R[2][2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + R[0][0] - R[1][1] - R[2][2])) / 2, R[2][1] - R[1][2])
    y = math.copysign(math.sqrt(max(0.0, 1 - R[0][0] + R[1][1] - R[2][2])) / 2, R[0][2] - R[2][0])
    z = math.copysign(math.sqrt(max(0.0, 1 - R[0][0] - R[1][1] + R[2][2])) / 2, R[1][0] - R[0][1])
    return (w, x, y, z)


def _unit(v):
    n = math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
    return (v[0] / n, v[1] / n, v[2] / n)


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def triad_start(acc, mag):
    """Body -> NWU attitude from one accelerometer and one magnetometer sample (TRIAD).

    The earth axes written in body coordinates are ``z = a/|a|`` (up), ``x`` = the part of
    ``m`` perpendicular to ``z``, normalised (magnetic north), ``y = z x x`` (west). They are the
    rows of ``R`` (``v_E = R v_B``), and the start is the quaternion of ``R``.
    """
    z = _unit(acc)
    m = tuple(float(c) for c in mag)
    mz = m[0] * z[0] + m[1] * z[1] + m[2] * z[2]
    x = _unit((m[0] - mz * z[0], m[1] - mz * z[1], m[2] - mz * z[2]))
    y = _cross(z, x)
    return _quat_from_matrix((x, y, z))


def tilt_start(acc):
    """Level start for a 6D filter: the smallest rotation taking ``a/|a|`` to up ``e_z``.

    ``q = [1 + a_z, a_y, -a_x, 0] / |.|`` for unit ``a`` (the rotation axis is ``a x e_z``).
    It has no heading information; a 6D filter is scored on inclination only.
    """
    ax, ay, az = _unit(acc)
    return (1.0 + az, ay, -ax, 0.0)


def broad_start(acc, mag):
    """The start that BROAD's published Madgwick/Mahony results used (body -> NWU for the filter).

    It forms ``z = a``, ``x = (z x (-m)) x z`` (the horizontal field reversed: magnetic south),
    ``y = z x x`` (east), and takes the matrix with these vectors as *columns* as the attitude.
    That matrix is the transpose of a TRIAD attitude in a South-East-Up frame, and it equals the
    NWU TRIAD start of :func:`triad_start` only for a sensor that starts level and facing
    +-90 deg from north (as the BROAD trials do, to within a few degrees; the filter removes the
    remaining start error as it converges). Use it to reproduce the published numbers,
    :func:`triad_start` otherwise.
    """
    z = tuple(float(c) for c in acc)
    x = _cross(_cross(z, tuple(-float(c) for c in mag)), z)
    y = _cross(z, x)
    x, y, z = _unit(x), _unit(y), _unit(z)
    return _quat_from_matrix(((x[0], y[0], z[0]), (x[1], y[1], z[1]), (x[2], y[2], z[2])))


def _start(acc, mag, q0, start):
    if q0 is not None:
        q = tuple(float(c) for c in q0)  # given in ENU: bring it to the filters' NWU frame
        w, x, y, z = _qmul((Q_NWU_TO_ENU[0], 0.0, 0.0, -Q_NWU_TO_ENU[3]), q)
    elif mag is None:
        w, x, y, z = tilt_start(acc[0])
    else:
        w, x, y, z = (broad_start if start == "broad" else triad_start)(acc[0], mag[0])
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return w / n, x / n, y / n, z / n


def _inputs(gyr, acc, mag, fs):
    gyr = np.asarray(gyr, dtype=float)
    acc = np.asarray(acc, dtype=float)
    if gyr.ndim != 2 or gyr.shape[1] != 3 or acc.shape != gyr.shape:
        raise ValueError(f"gyr and acc must both have shape (N, 3); got {gyr.shape} and {acc.shape}")
    if mag is not None:
        mag = np.asarray(mag, dtype=float)
        if mag.shape != gyr.shape:
            raise ValueError(f"mag must have shape {gyr.shape} like gyr; got {mag.shape}")
    if not (np.isfinite(fs) and fs > 0):
        raise ValueError(f"fs must be a positive sampling rate in Hz; got {fs}")
    return gyr, acc, mag, 1.0 / float(fs)


def _to_enu(out):
    """(N, 4) body -> NWU quaternions -> body -> ENU (``q_z(+90 deg) (x) q``), scalar part >= 0."""
    c = Q_NWU_TO_ENU[0]
    w, x, y, z = out.T
    enu = np.column_stack([c * (w - z), c * (x - y), c * (y + x), c * (z + w)])
    return np.where(enu[:, :1] < 0, -enu, enu)


def madgwick(gyr, acc, mag=None, fs=2000 / 7, beta=0.1, q0=None, start="broad", half_field=True):
    """Madgwick's gradient-descent attitude filter; returns (N, 4) body -> ENU quaternions.

    ``gyr`` (rad/s), ``acc``, ``mag`` (any units) have shape (N, 3); ``mag=None`` runs the 6D
    (IMU) form, which has no heading reference. ``beta`` (rad/s) is the gain of the correction
    step. Each sample (quaternions as ``[q1, q2, q3, q4] = [w, x, y, z]``, body -> NWU)::

        q_dot_omega = 1/2 q (x) [0, omega]
        f_g = [2(q2 q4 - q1 q3) - a_x,  2(q1 q2 + q3 q4) - a_y,  2(1/2 - q2^2 - q3^2) - a_z]
        J_g = [[-2q3, 2q4, -2q1, 2q2], [2q2, 2q1, 2q4, 2q3], [0, -4q2, -4q3, 0]]
        grad = J_g^T f_g                                         (6D)
        grad = J_g^T f_g + J_b^T f_b                             (9D)
        q <- q + (q_dot_omega - beta grad / |grad|) dt,  then q <- q / |q|

    with ``a`` and ``m`` normalised, and for 9D the earth field measured in the earth frame,
    ``h = q (x) [0, m] (x) q*``, used as the reference ``b = [0, b_x, 0, b_z]`` with
    ``b_x = sqrt(h_x^2 + h_y^2)``, ``b_z = h_z`` (so ``b`` lies in the north-up plane)::

        f_b = [2b_x(1/2 - q3^2 - q4^2) + 2b_z(q2 q4 - q1 q3) - m_x,
               2b_x(q2 q3 - q1 q4) + 2b_z(q1 q2 + q3 q4) - m_y,
               2b_x(q1 q3 + q2 q4) + 2b_z(1/2 - q2^2 - q3^2) - m_z]
        J_b = [[-2b_z q3,          2b_z q4,          -4b_x q3 - 2b_z q1, -4b_x q4 + 2b_z q2],
               [-2b_x q4 + 2b_z q2, 2b_x q3 + 2b_z q1,  2b_x q2 + 2b_z q4, -2b_x q1 + 2b_z q3],
               [ 2b_x q3,           2b_x q4 - 4b_z q2,  2b_x q1 - 4b_z q3,  2b_x q2]]

    ``half_field=True`` uses ``b / 2`` in ``f_b`` and ``J_b`` (the reference field at half the
    measured length), as the widely used C implementation of 2011/2012 does and as BROAD's
    published results do. The gradient still vanishes at the true attitude, but near it the
    magnetometer's part ``J_b^T f_b`` is about half as large relative to the accelerometer's
    part; since the step is normalised to the length ``beta``, less of it goes to heading: the
    heading is corrected more slowly and a disturbed field pulls the estimate less. On BROAD
    this changes the RMSE by up to several degrees (most at small ``beta``), so the two are
    different filters with the same ``beta``. ``half_field=False`` is the report's equations
    as written.

    Start: ``q0`` (body -> ENU) if given, else from the first accelerometer/magnetometer
    sample: ``start="broad"`` (:func:`broad_start`) or ``"triad"`` (:func:`triad_start`); the
    6D form starts level from the first accelerometer sample (:func:`tilt_start`).
    Samples whose accelerometer (or magnetometer) row is all zero or not finite skip that
    correction (gyroscope only, or the 6D step).
    """
    gyr, acc, mag, dt = _inputs(gyr, acc, mag, fs)
    q1, q2, q3, q4 = _start(acc, mag, q0, start)
    k = 0.5 if half_field else 1.0
    n = len(gyr)
    out = np.empty((n, 4))
    G, A = gyr.tolist(), acc.tolist()
    M = mag.tolist() if mag is not None else [None] * n
    for i in range(n):
        gx, gy, gz = G[i]
        ax, ay, az = A[i]
        # rate of change from the gyroscope: 1/2 q (x) [0, omega]
        d1 = 0.5 * (-q2 * gx - q3 * gy - q4 * gz)
        d2 = 0.5 * (q1 * gx + q3 * gz - q4 * gy)
        d3 = 0.5 * (q1 * gy - q2 * gz + q4 * gx)
        d4 = 0.5 * (q1 * gz + q2 * gy - q3 * gx)
        na = math.sqrt(ax * ax + ay * ay + az * az)
        if na > 0 and math.isfinite(na):
            ax, ay, az = ax / na, ay / na, az / na
            # f_g and J_g^T f_g
            f1 = 2 * (q2 * q4 - q1 * q3) - ax
            f2 = 2 * (q1 * q2 + q3 * q4) - ay
            f3 = 2 * (0.5 - q2 * q2 - q3 * q3) - az
            s1 = -2 * q3 * f1 + 2 * q2 * f2
            s2 = 2 * q4 * f1 + 2 * q1 * f2 - 4 * q2 * f3
            s3 = -2 * q1 * f1 + 2 * q4 * f2 - 4 * q3 * f3
            s4 = 2 * q2 * f1 + 2 * q3 * f2
            m = M[i]
            nm = math.sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]) if m is not None else 0.0
            if nm > 0 and math.isfinite(nm):
                mx, my, mz = m[0] / nm, m[1] / nm, m[2] / nm
                # earth-frame field h = q m q* (rows of the rotation matrix of q times m)
                hx = mx * (q1 * q1 + q2 * q2 - q3 * q3 - q4 * q4) + 2 * my * (q2 * q3 - q1 * q4) \
                    + 2 * mz * (q2 * q4 + q1 * q3)
                hy = 2 * mx * (q2 * q3 + q1 * q4) + my * (q1 * q1 - q2 * q2 + q3 * q3 - q4 * q4) \
                    + 2 * mz * (q3 * q4 - q1 * q2)
                hz = 2 * mx * (q2 * q4 - q1 * q3) + 2 * my * (q3 * q4 + q1 * q2) \
                    + mz * (q1 * q1 - q2 * q2 - q3 * q3 + q4 * q4)
                bx = k * math.sqrt(hx * hx + hy * hy)
                bz = k * hz
                # f_b and J_b^T f_b
                e1 = 2 * bx * (0.5 - q3 * q3 - q4 * q4) + 2 * bz * (q2 * q4 - q1 * q3) - mx
                e2 = 2 * bx * (q2 * q3 - q1 * q4) + 2 * bz * (q1 * q2 + q3 * q4) - my
                e3 = 2 * bx * (q1 * q3 + q2 * q4) + 2 * bz * (0.5 - q2 * q2 - q3 * q3) - mz
                s1 += -2 * bz * q3 * e1 + (-2 * bx * q4 + 2 * bz * q2) * e2 + 2 * bx * q3 * e3
                s2 += 2 * bz * q4 * e1 + (2 * bx * q3 + 2 * bz * q1) * e2 + (2 * bx * q4 - 4 * bz * q2) * e3
                s3 += (-4 * bx * q3 - 2 * bz * q1) * e1 + (2 * bx * q2 + 2 * bz * q4) * e2 \
                    + (2 * bx * q1 - 4 * bz * q3) * e3
                s4 += (-4 * bx * q4 + 2 * bz * q2) * e1 + (-2 * bx * q1 + 2 * bz * q3) * e2 + 2 * bx * q2 * e3
            ns = math.sqrt(s1 * s1 + s2 * s2 + s3 * s3 + s4 * s4)
            if ns > 0:
                b = beta / ns
                d1 -= b * s1
                d2 -= b * s2
                d3 -= b * s3
                d4 -= b * s4
        q1 += d1 * dt
        q2 += d2 * dt
        q3 += d3 * dt
        q4 += d4 * dt
        nq = math.sqrt(q1 * q1 + q2 * q2 + q3 * q3 + q4 * q4)
        q1, q2, q3, q4 = q1 / nq, q2 / nq, q3 / nq, q4 / nq
        out[i] = (q1, q2, q3, q4)
    return _to_enu(out)


def mahony(gyr, acc, mag=None, fs=2000 / 7, Kp=0.5, Ki=0.0, q0=None, start="broad"):
    """Mahony's explicit complementary filter; returns (N, 4) body -> ENU quaternions.

    ``gyr`` (rad/s), ``acc``, ``mag`` (any units) have shape (N, 3); ``mag=None`` runs the 6D
    form. ``Kp`` (rad/s) is the proportional gain and ``Ki`` (rad/s^2) the integral gain (the
    gyroscope-bias estimate). Each sample, with ``R`` the body -> NWU matrix of ``q``::

        v_hat = R^T [0, 0, 1]                   estimated "up" in the body frame
        w_hat = R^T [b_x, 0, b_z]               estimated field direction (9D), with
                                                h = R m, b_x = sqrt(h_x^2 + h_y^2), b_z = h_z
        e     = a x v_hat  (+ m x w_hat)        a, m normalised: the correction rate (rad/s)
        b_I  <- b_I + Ki e dt                   integral term (minus the bias estimate)
        omega_c = omega + Kp e + b_I
        q    <- q + 1/2 q (x) [0, omega_c] dt,  then q <- q / |q|

    With ``Ki = 0`` the integral term stays zero. Start and skipped corrections as in
    :func:`madgwick`.
    """
    gyr, acc, mag, dt = _inputs(gyr, acc, mag, fs)
    q1, q2, q3, q4 = _start(acc, mag, q0, start)
    n = len(gyr)
    out = np.empty((n, 4))
    G, A = gyr.tolist(), acc.tolist()
    M = mag.tolist() if mag is not None else [None] * n
    ix = iy = iz = 0.0
    for i in range(n):
        gx, gy, gz = G[i]
        ax, ay, az = A[i]
        na = math.sqrt(ax * ax + ay * ay + az * az)
        if na > 0 and math.isfinite(na):
            ax, ay, az = ax / na, ay / na, az / na
            # v_hat: third row of R
            vx = 2 * (q2 * q4 - q1 * q3)
            vy = 2 * (q1 * q2 + q3 * q4)
            vz = q1 * q1 - q2 * q2 - q3 * q3 + q4 * q4
            ex = ay * vz - az * vy
            ey = az * vx - ax * vz
            ez = ax * vy - ay * vx
            m = M[i]
            nm = math.sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]) if m is not None else 0.0
            if nm > 0 and math.isfinite(nm):
                mx, my, mz = m[0] / nm, m[1] / nm, m[2] / nm
                r11 = q1 * q1 + q2 * q2 - q3 * q3 - q4 * q4
                r12 = 2 * (q2 * q3 - q1 * q4)
                r13 = 2 * (q2 * q4 + q1 * q3)
                r21 = 2 * (q2 * q3 + q1 * q4)
                r22 = q1 * q1 - q2 * q2 + q3 * q3 - q4 * q4
                r23 = 2 * (q3 * q4 - q1 * q2)
                hx = r11 * mx + r12 * my + r13 * mz
                hy = r21 * mx + r22 * my + r23 * mz
                bx = math.sqrt(hx * hx + hy * hy)
                bz = vx * mx + vy * my + vz * mz  # h_z = (third row of R) . m
                # w_hat = R^T [b_x, 0, b_z]
                wx = bx * r11 + bz * vx
                wy = bx * r12 + bz * vy
                wz = bx * r13 + bz * vz
                ex += my * wz - mz * wy
                ey += mz * wx - mx * wz
                ez += mx * wy - my * wx
            if Ki > 0:
                ix += Ki * ex * dt
                iy += Ki * ey * dt
                iz += Ki * ez * dt
                gx, gy, gz = gx + ix, gy + iy, gz + iz
            gx += Kp * ex
            gy += Kp * ey
            gz += Kp * ez
        hx, hy, hz = 0.5 * dt * gx, 0.5 * dt * gy, 0.5 * dt * gz
        q1, q2, q3, q4 = (q1 - q2 * hx - q3 * hy - q4 * hz,
                          q2 + q1 * hx + q3 * hz - q4 * hy,
                          q3 + q1 * hy - q2 * hz + q4 * hx,
                          q4 + q1 * hz + q2 * hy - q3 * hx)
        nq = math.sqrt(q1 * q1 + q2 * q2 + q3 * q3 + q4 * q4)
        q1, q2, q3, q4 = q1 / nq, q2 / nq, q3 / nq, q4 / nq
        out[i] = (q1, q2, q3, q4)
    return _to_enu(out)
