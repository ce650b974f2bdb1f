"""Axes and frames of a file, brought to the course's (see :mod:`imu_lab.conventions`).

The course's body frame reads **+g on the up axis at rest** (the reaction to gravity, as
BROAD and an Android phone do), and its world frame is **North-West-Up** (NWU). Files from
elsewhere may differ in three ways, each fixed at the loader with one argument:

Axis map (``axes=``)
    Which file axis, with which sign, is each course axis: ``axes="x,y,-z"`` (course x =
    file x, course y = file y, course z = -file z), ``axes="y,x,-z"`` (a swap), or a 3x3
    matrix ``M`` with ``v_course = M @ v_file``. A dict gives one per sensor,
    ``axes={"acc": "-x,-y,-z"}`` (a logger that reports gravity instead of its reaction:
    the accelerometer's sign only, the gyroscope stays). A map of all the sensors that is a
    rotation (det +1) also turns a reference quaternion's body axes; a mirror (det -1) of
    the whole body cannot be a quaternion and is refused together with a reference.
Gravity check
    At an opening still stretch the loaders look at where gravity points. A body that
    starts level reads about +g on z; -g on z means the file reports gravity itself (not
    its reaction) or the sensor's z axis points down, and the warning names both fixes.
Reference frame (``ref_frame=``)
    A reference quaternion (ground truth) rotates body vectors into *some* world frame:
    ``"NWU"`` (the course's), ``"ENU"`` (BROAD, Android, VQF) or ``"NED"`` (aerospace).
    :func:`to_nwu` converts::

        q_NWU = q_z(-90 deg) (x) q_ENU          q_NWU = q_x(180 deg) (x) q_NED

    The loaders refuse a reference whose frame is not declared: a wrong guess is a 90 or
    180 deg error in every heading, and nothing in the numbers says so.

Units the magnitudes cannot tell apart
--------------------------------------
A gyroscope's 99th-percentile rate of 37 fits rad/s (a fast hand) and deg/s (a slow one)
alike. The accelerometer settles it: between two still stretches the gravity direction in
the body frame turns by some angle, and integrating the gyroscope over the motion between
them must predict the same turn. Read in the wrong unit the prediction is off by a factor
of 57 (or 1/57): :func:`gyro_unit_from_gravity` integrates
``q[k+1] = q[k] (x) exp(0.5 w dt)`` in each candidate unit and keeps the one whose
predicted gravity ``g2 = R^T g1`` lands nearer the measured one.

The guided frame check
----------------------
:func:`frame_check` takes three still poses (flat, on one edge, nose up) and one turn about
the vertical, and prints which sensor axis points up in each pose, the axis map that makes
the sensor the course's body, the sign of the turn, and (given an orientation the app
reports) which world frame (NWU, ENU, NED) and direction that quaternion uses.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..conventions import G
from ..rotations import quat_conj, quat_from_rotvec, quat_multiply, quat_normalize, quat_rotate
from ..validate import IMULabError, UnitWarning, caller_level

# --------------------------------------------------------------------------------------
# Axis maps
# --------------------------------------------------------------------------------------
_AXES = {"x": 0, "y": 1, "z": 2}
SENSORS = ("acc", "gyr", "mag")


def axis_matrix(spec, what: str = "axes") -> np.ndarray:
    """The 3x3 matrix ``M`` (``v_course = M @ v_file``) of an axis map such as ``"x,y,-z"`` or a matrix.

    Each entry of the text names the file axis (with an optional sign) that becomes the
    course's x, y and z in turn; every file axis is used once.
    """
    if isinstance(spec, str):
        parts = [p.strip().lower() for p in spec.replace(" ", "").split(",")]
        M = np.zeros((3, 3))
        ok = len(parts) == 3
        for i, p in enumerate(parts if ok else []):
            sign = -1.0 if p.startswith("-") else 1.0
            axis = p.lstrip("+-")
            if axis not in _AXES or np.any(M[:, _AXES[axis]]):
                ok = False
                break
            M[i, _AXES[axis]] = sign
        if not ok:
            raise IMULabError(
                f"{what}={spec!r} is not an axis map: give the file axis for the course's x, y and z in turn, each "
                "file axis once, with a sign where it is flipped, e.g. 'x,y,-z' or 'y,x,-z'"
            )
        return M
    try:
        M = np.asarray(spec, dtype=float)
    except (TypeError, ValueError):
        M = np.zeros(0)
    if M.shape != (3, 3) or not np.all(np.isfinite(M)):
        raise IMULabError(f"{what} must be text such as 'x,y,-z' or a 3x3 matrix (v_course = M @ v_file); "
                          f"got {spec!r}")
    if not np.allclose(M @ M.T, np.eye(3), atol=1e-6):
        raise IMULabError(f"{what}: the matrix must be orthonormal (a rotation or a mirror of the axes, "
                          "M @ M.T = I); a scale or a shear is a calibration, not an axis map")
    return M


def axis_maps(axes) -> dict[str, np.ndarray]:
    """``axes`` (None, one map, or {sensor: map}) as {sensor: matrix} for acc, gyr and mag."""
    if axes is None:
        return {k: np.eye(3) for k in SENSORS}
    if isinstance(axes, dict):
        unknown = set(axes) - set(SENSORS)
        if unknown:
            raise IMULabError(f"axes for unknown sensors {sorted(unknown)}; give maps for acc, gyr, mag")
        return {k: axis_matrix(axes[k], f"axes[{k!r}]") if k in axes else np.eye(3) for k in SENSORS}
    M = axis_matrix(axes)
    return dict.fromkeys(SENSORS, M)


def axis_text(M) -> str:
    """An axis-map matrix of signed unit rows as text (``"x,y,-z"``), or the matrix's repr."""
    M = np.asarray(M, dtype=float)
    rows = []
    for r in M:
        j = int(np.argmax(np.abs(r)))
        if not np.isclose(abs(r[j]), 1.0) or np.count_nonzero(np.round(r, 9)) != 1:
            return repr(np.round(M, 6).tolist())
        rows.append(("-" if r[j] < 0 else "") + "xyz"[j])
    return ",".join(rows)


def apply_axes(x, M) -> np.ndarray:
    """Rows of file vectors ``x`` (N, 3) in the course's axes: ``x @ M.T``."""
    return np.asarray(x, dtype=float) @ np.asarray(M, dtype=float).T


def map_reference(q, M) -> np.ndarray:
    """A reference (body -> world) for the remapped body: ``R_course = R_file M^T``, as quaternions."""
    M = np.asarray(M, dtype=float)
    if np.linalg.det(M) < 0:
        raise IMULabError(
            "the axis map mirrors the body (det -1), which no rotation and so no reference quaternion can follow; "
            "map the axes so that the body stays right-handed (flip two axes, or swap two and flip one), or give "
            "a per-sensor map (axes={'acc': ...}) when only one sensor's sign convention differs"
        )
    from ..rotations import matrix_to_quat

    qm = matrix_to_quat(M.T)
    return quat_multiply(np.asarray(q, dtype=float), np.broadcast_to(qm, np.shape(q)))


# --------------------------------------------------------------------------------------
# Still stretches from the accelerometer alone (no gyroscope needed, none trusted)
# --------------------------------------------------------------------------------------
def _moving_mean(x: np.ndarray, n: int) -> np.ndarray:
    c = np.cumsum(np.r_[np.zeros((1,) + x.shape[1:]), x], axis=0)
    lo = np.clip(np.arange(len(x)) - n // 2, 0, len(x))
    hi = np.clip(lo + n, 0, len(x))
    return (c[hi] - c[lo]) / (hi - lo).reshape((-1,) + (1,) * (x.ndim - 1))


def still_spans(t, acc, window_s: float = 0.25, threshold: float = 0.15, min_duration: float = 0.5
                ) -> list[tuple[int, int]]:
    """Still stretches as index pairs ``(start, stop)`` from the accelerometer alone.

    Still: over ``window_s`` the accelerometer's standard deviation (the norm over the
    axes, m/s^2) stays below ``threshold`` and its magnitude within 5 % of g, for at least
    ``min_duration`` s.
    """
    t = np.asarray(t, dtype=float)
    a = np.asarray(acc, dtype=float)
    if t.size < 4:
        return []
    dt = float(np.median(np.diff(t)))
    n = int(max(2, round(window_s / dt)))
    var = np.zeros(t.size)
    norm2 = np.zeros(t.size)
    for j in range(3):  # one axis at a time: memory of a few columns, not of (N, 3) copies
        m = _moving_mean(a[:, j], n)
        var += np.maximum(_moving_mean(a[:, j] ** 2, n) - m * m, 0.0)
        norm2 += m * m
    still = (np.sqrt(var) < threshold) & (np.abs(np.sqrt(norm2) - G) < 0.05 * G)
    del var, norm2
    d = np.diff(np.r_[0, still.astype(np.int8), 0])
    spans = list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))
    return [(int(s), int(e)) for s, e in spans if t[e - 1] - t[s] >= min_duration]


# --------------------------------------------------------------------------------------
# Gravity check
# --------------------------------------------------------------------------------------
def gravity_warning(t, acc, source: str, axes_given: bool = False) -> str | None:
    """The warning text when the opening still stretch reads gravity on -z (else None); see the module docstring."""
    t = np.asarray(t, dtype=float)
    head = int(np.searchsorted(t, t[0] + 15.0))  # the opening rest starts within 10 s: look no further
    spans = [s for s in still_spans(t[:head], np.asarray(acc)[:head]) if t[s[0]] - t[0] <= 10.0]
    if not spans:
        return None
    s, e = spans[0]
    g = np.mean(np.asarray(acc)[s:e], axis=0)
    cz = g[2] / np.linalg.norm(g)
    if cz > -0.9:
        return None
    given = " with the axis map given" if axes_given else ""
    return (
        f"{source}: at rest ({t[s]:.1f} s to {t[e - 1]:.1f} s) the accelerometer{given} reads {g[2]:+.2f} m/s^2 "
        "on z, gravity pointing the wrong way for the course (+g on the up axis at rest, a level body reads "
        "[0, 0, +9.81]). If the sensor lay face up, the file reports gravity itself, not its reaction: load it "
        "with axes={'acc': '-x,-y,-z'}; if the sensor's z axis points down (x forward, y right, z down), turn "
        "the whole body with axes='x,-y,-z'. If it really lay upside down, ignore this warning"
    )


def warn_gravity(t, acc, source: str, axes_given: bool = False) -> None:
    text = gravity_warning(t, acc, source, axes_given)
    if text:
        warnings.warn(text, UnitWarning, stacklevel=caller_level())


# --------------------------------------------------------------------------------------
# Reference frames
# --------------------------------------------------------------------------------------
_TO_NWU = {
    "NWU": np.array([1.0, 0.0, 0.0, 0.0]),
    "ENU": np.array([np.sqrt(0.5), 0.0, 0.0, -np.sqrt(0.5)]),  # q_z(-90 deg)
    "NED": np.array([0.0, 1.0, 0.0, 0.0]),  # q_x(180 deg)
}
FRAMES = tuple(_TO_NWU)


def frame_key(frame, what: str = "ref_frame") -> str:
    key = str(frame).strip().upper() if frame is not None else ""
    if key not in _TO_NWU:
        raise IMULabError(f"{what} must be one of {', '.join(map(repr, FRAMES))} (the world frame the quaternion "
                          f"rotates body vectors into); got {frame!r}")
    return key


def to_nwu(q, frame) -> np.ndarray:
    """Body -> ``frame`` quaternions [w, x, y, z] ((4,) or (N, 4)) as body -> NWU (see the module docstring)."""
    q = np.asarray(q, dtype=float)
    return quat_multiply(np.broadcast_to(_TO_NWU[frame_key(frame)], q.shape), q)


def from_nwu(q, frame) -> np.ndarray:
    """The inverse of :func:`to_nwu`: body -> NWU quaternions as body -> ``frame``."""
    q = np.asarray(q, dtype=float)
    return quat_multiply(np.broadcast_to(quat_conj(_TO_NWU[frame_key(frame)]), q.shape), q)


#: In each world frame: the unit vector of "up" and of (magnetic) north.
_UP = {"NWU": np.array([0.0, 0, 1]), "ENU": np.array([0.0, 0, 1]), "NED": np.array([0.0, 0, -1])}
_NORTH = {"NWU": np.array([1.0, 0, 0]), "ENU": np.array([0.0, 1, 0]), "NED": np.array([1.0, 0, 0])}


def quaternion_frame(acc, q, mag=None) -> list[dict]:
    """Which world frame and direction a quaternion uses, from still rows of acc (and mag).

    Tries each frame (NWU, ENU, NED) and each direction (``q`` rotates body -> world, or its
    conjugate does): the right one turns the accelerometer's reaction to gravity onto that
    frame's up axis and the horizontal field onto its north. Returns the candidates, best
    first, each with ``frame``, ``body_to_world`` (bool), ``up_deg`` (angle between the
    rotated gravity and up) and ``north_deg`` (heading of the rotated field from north, if mag).
    """
    a = np.asarray(acc, dtype=float)
    q = quat_normalize(np.asarray(q, dtype=float))
    ok = np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(a), axis=1)
    if mag is not None:
        ok &= np.all(np.isfinite(mag), axis=1)
    if ok.sum() < 1:
        raise IMULabError("no rows with both the quaternion and the accelerometer to compare")
    out = []
    for frame in FRAMES:
        for forward in (True, False):
            qq = q[ok] if forward else quat_conj(q[ok])
            g = quat_rotate(qq, a[ok]).mean(axis=0)
            up = float(np.degrees(np.arccos(np.clip(g @ _UP[frame] / np.linalg.norm(g), -1, 1))))
            row = {"frame": frame, "body_to_world": forward, "up_deg": up, "north_deg": None}
            score = up
            if mag is not None:
                m = quat_rotate(qq, np.asarray(mag, dtype=float)[ok]).mean(axis=0)
                up_v = _UP[frame]
                h = m - (m @ up_v) * up_v
                north = _NORTH[frame]
                east_or_west = np.cross(up_v, north)  # NWU, NED: west/east; the angle's sign is not needed here
                ang = float(np.degrees(np.arctan2(h @ east_or_west, h @ north)))
                row["north_deg"] = ang
                score += abs(ang)
            row["score"] = score
            out.append(row)
    return sorted(out, key=lambda r: r["score"])


# --------------------------------------------------------------------------------------
# Gyroscope unit from the accelerometer
# --------------------------------------------------------------------------------------
def _integrate(gyr: np.ndarray, dt: np.ndarray) -> np.ndarray:
    """The body rotation over the rows, ``q = prod q[k] (x) exp(0.5 w_k dt_k)``, from the identity."""
    q = quat_from_rotvec(gyr * dt[:, None]).reshape(-1, 4)
    while len(q) > 1:  # the ordered product by halving: (q0 q1)(q2 q3)...
        if len(q) % 2:
            q = np.vstack([q, [1.0, 0.0, 0.0, 0.0]])
        q = quat_normalize(quat_multiply(q[0::2], q[1::2]))
    return q[0] if len(q) else np.array([1.0, 0.0, 0.0, 0.0])


def gyro_unit_from_gravity(t, acc, gyr, min_error_deg: float = 10.0) -> dict | None:
    """Decide deg/s against rad/s from how the gyroscope predicts gravity's turn between still stretches.

    For each pair of neighbouring still stretches, gravity at the end of the first is
    carried through the motion by the integrated gyroscope in each unit and compared with
    gravity at the start of the second. Returns None when nothing can be said (fewer than
    two still stretches, or both units predict within ``min_error_deg`` or within a factor
    of 3 of each other: a turn about the vertical only, say); else ``unit`` (``"rad/s"`` or
    ``"deg/s"``), ``tilt_deg`` (the measured tilt change), ``predicted_deg`` (the tilt change
    each unit predicts), ``error_deg`` (each unit's miss) and ``ratio`` (wrong miss over right miss)
    of the clearest pair, and ``between_s`` (its span, s).
    """
    t = np.asarray(t, dtype=float)
    a = np.asarray(acc, dtype=float)
    w = np.asarray(gyr, dtype=float)
    spans = still_spans(t, a)
    best = None
    for (s1, e1), (s2, e2) in zip(spans[:-1], spans[1:], strict=True):
        g1 = a[s1:e1].mean(axis=0)
        g2 = a[s2:e2].mean(axis=0)
        g1, g2 = g1 / np.linalg.norm(g1), g2 / np.linalg.norm(g2)
        tilt = float(np.degrees(np.arccos(np.clip(g1 @ g2, -1, 1))))
        i0, i1 = e1 - 1, s2  # integrate from the end of the first stretch to the start of the second
        dt = np.diff(t[i0:i1 + 1])
        bias = np.vstack([w[s1:e1], w[s2:e2]]).mean(axis=0)  # at rest the gyroscope reads its bias
        errs = {}
        preds = {}
        for unit, f in (("rad/s", 1.0), ("deg/s", np.pi / 180.0)):
            q = _integrate((w[i0:i1] - bias) * f, dt)
            p = quat_rotate(quat_conj(q), g1)  # gravity's reaction stays put in the world: g_B2 = R^T g_B1
            errs[unit] = float(np.degrees(np.arccos(np.clip(p @ g2, -1, 1))))
            preds[unit] = float(np.degrees(np.arccos(np.clip(p @ g1, -1, 1))))
        right = min(errs, key=errs.get)
        wrong = "deg/s" if right == "rad/s" else "rad/s"
        ratio = errs[wrong] / max(errs[right], 1e-3)
        margin = errs[wrong] - errs[right]
        if best is None or margin > best["margin"]:
            best = {"unit": right, "tilt_deg": tilt, "predicted_deg": preds, "error_deg": errs, "ratio": ratio,
                    "between_s": (float(t[i0]), float(t[i1])), "margin": margin}
    if best is None or best["ratio"] < 3.0 or max(best["error_deg"].values()) < min_error_deg:
        return None
    del best["margin"]
    return best


# --------------------------------------------------------------------------------------
# The guided frame check
# --------------------------------------------------------------------------------------
_DIRS = {(0, 1): "forward", (0, -1): "back", (1, 1): "left", (1, -1): "right", (2, 1): "up", (2, -1): "down"}
_BODY_NAMES = {("forward", "left", "up"): "NWU-like (x forward, y left, z up: the course's)",
               ("right", "forward", "up"): "ENU-like (x right, y forward, z up: a phone's screen axes)",
               ("forward", "right", "down"): "NED-like (x forward, y right, z down: aerospace)"}


def _pose_axis(rows, name: str) -> tuple[int, float, np.ndarray]:
    g = np.mean(np.asarray(rows, dtype=float), axis=0)
    j = int(np.argmax(np.abs(g)))
    if abs(g[j]) < 0.8 * np.linalg.norm(g):
        raise IMULabError(f"in the {name} pose no axis is near the vertical (mean reading {np.round(g, 2)}); "
                          "hold the pose square to the table")
    return j, float(np.sign(g[j])), g


def frame_check(flat, left_up, nose_up, turn_left=None, *, quat=None, mag=None, verbose: bool = True) -> dict:
    """The sensor's axis map and frame from three still poses and a turn, and the frame of the app's orientation.

    The course's body: x forward (the "nose": choose one edge, for a phone the right edge),
    y to the left, z up when the body lies flat face up. Record, in the file's own axes:

    ``flat``     accelerometer rows (N, 3) lying flat, face up;
    ``left_up``  accelerometer rows standing on its right edge (left side up);
    ``nose_up``  accelerometer rows standing on its tail (nose up);
    ``turn_left`` gyroscope rows of a turn to the left (counter-clockwise seen from above)
                 while flat.

    The accelerometer's signs alone (the map that makes it read +g up in every pose) cannot
    tell a file that reports gravity itself from a sensor whose axes point the other way;
    the turn can, since a gyroscope turns the right way round about an axis that points up.
    ``quat`` (rows of the flat pose, [w, x, y, z]) is the orientation the app reports; with
    ``mag`` (magnetometer rows of the flat pose) its world frame is found as well
    (:func:`quaternion_frame`). Prints the findings and returns ``acc``, ``gyr`` and ``mag``
    (axis maps for the loaders' ``axes=``), ``body`` (the file's body frame in words),
    ``gravity_reported`` (True if the accelerometer reads gravity itself) and ``orientation``.
    """
    jz, sz, _ = _pose_axis(flat, "flat")
    jy, sy, _ = _pose_axis(left_up, "left side up")
    jx, sx, _ = _pose_axis(nose_up, "nose up")
    if len({jx, jy, jz}) < 3:
        raise IMULabError("two poses have the same file axis up; hold the three poses as described "
                          "(flat face up, left side up, nose up)")
    m_acc = np.zeros((3, 3))
    m_acc[0, jx], m_acc[1, jy], m_acc[2, jz] = sx, sy, sz
    lines = [f"up in each pose: flat {'+-'[sz < 0]}{'xyz'[jz]}, left side up {'+-'[sy < 0]}{'xyz'[jy]}, "
             f"nose up {'+-'[sx < 0]}{'xyz'[jx]} (accelerometer signs)"]
    right_handed = np.linalg.det(m_acc) > 0
    m_body = m_acc if right_handed else -m_acc
    gravity_reported = not right_handed
    if turn_left is not None:
        wz = float(np.sum(apply_axes(turn_left, m_body)[:, 2]))
        if wz < 0:  # the up axis the turn found is the other way: flip the geometric guess
            m_body = -m_body
            gravity_reported = not gravity_reported
        if np.linalg.det(m_body) < 0:
            lines.append("the gyroscope and the accelerometer disagree on handedness: the file's axes are "
                         "left-handed, or a pose was held wrong; check the poses")
        lines.append("the turn to the left reads positive about the course's z with the map below")
    else:
        lines.append("no turn given: assuming the file's axes are right-handed")
    if gravity_reported:
        lines.append("the accelerometer reports gravity itself (-g up at rest), not its reaction: its signs flip")
    names = tuple(_DIRS[(int(np.argmax(np.abs(m_body[:, j]))), int(np.sign(m_body[np.argmax(np.abs(m_body[:, j])),
                                                                               j])))] for j in range(3))
    body = _BODY_NAMES.get(names, f"x {names[0]}, y {names[1]}, z {names[2]}")
    lines.append(f"the file's axes: x points {names[0]}, y {names[1]}, z {names[2]}: {body}")
    result = {"acc": axis_text(-m_body if gravity_reported else m_body), "gyr": axis_text(m_body),
              "mag": axis_text(m_body), "body": body, "gravity_reported": gravity_reported, "orientation": None,
              "notes": lines}
    if quat is not None:
        flat_rows = np.asarray(flat, dtype=float)
        qf = np.asarray(quat, dtype=float)
        if qf.shape != (len(flat_rows), 4):
            raise IMULabError(f"quat must have one row [w, x, y, z] per row of the flat pose ({len(flat_rows)}); "
                              f"got {qf.shape}")
        # the app's quaternion rotates the file's body axes: compare it with the file's own readings
        a_file = flat_rows * (-1.0 if gravity_reported else 1.0)
        cands = quaternion_frame(a_file, qf, mag)
        c = result["orientation"] = cands[0]
        lines.append(f"the app's orientation: rotates body vectors into {c['frame']}" if c["body_to_world"] else
                     f"the app's orientation: rotates {c['frame']} vectors into the body (conjugate it)")
        lines.append("load it with ref_frame=" + repr(c["frame"]) + (" after conjugating" if not c["body_to_world"]
                                                                       else "") + " to compare")
    if verbose:
        for line in lines:
            print(line)
        print(f"axis map for the loaders: axes={{'acc': {result['acc']!r}, 'gyr': {result['gyr']!r}, "
              f"'mag': {result['mag']!r}}}")
    return result
