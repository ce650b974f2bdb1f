"""Score an attitude filter on the BROAD benchmark (Laidig et al., Data 6(7):72, 2021).

BROAD's trials hold a real IMU recording and an optical reference ``q_ref`` (Hamilton
``[w, x, y, z]``, body -> East-North-Up, heading from magnetic north; NaN where the cameras
lost the body). An estimate ``q_est`` must be in the same frame (body -> ENU). The error is
taken in the earth frame (the rotation that takes the reference attitude to the estimate,
written in ENU axes, so its z part is a rotation about the vertical)::

    q_err = q_est (x) q_ref*        (normalised)

and split into the rotation angle about the vertical (heading) and the rest (inclination)::

    total error        e_tot = 2 acos |w_err|                      (rad)
    heading error      e_hdg = 2 atan(|z_err| / |w_err|)
    inclination error  e_inc = 2 acos sqrt(w_err^2 + z_err^2)

Each is summarised as an RMSE over the trial's movement phase (``movement == 1``) with the
reference gaps left out::

    RMSE = sqrt( mean over k in movement, q_ref[k] finite of e[k]^2 ),   reported in deg

A 6D filter (gyroscope + accelerometer, no magnetometer) has no heading reference: its
heading drifts by design, so it is scored on the inclination error only
(``BroadScore.inclination_only``; ``total_deg`` and ``heading_deg`` are ``None``).

Over several trials a filter's parameters are compared by the mean total RMSE. BROAD's TAGP
is the lowest mean error a filter reaches with one common parameter set for all trials: the
parameter set with the lowest mean total RMSE over the trials considered (BROAD: all 39),
:func:`tagp`; :func:`group_means` averages per group of ``trials.json``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.io

from .validate import IMULabError

METRICS = ("total_rmse_deg", "heading_rmse_deg", "inclination_rmse_deg")


@dataclass(frozen=True)
class BroadData:
    """A BROAD trial's raw arrays in BROAD's own frames and units (nothing converted).

    ``acc`` (N, 3) m/s^2, ``gyr`` (N, 3) rad/s, ``mag`` (N, 3) uT, all in the sensor frame;
    ``opt_quat`` (N, 4) body -> ENU reference, NaN rows where lost; ``movement`` (N,) bool;
    ``fs`` Hz; ``name`` the file's stem (e.g. ``"02_undisturbed_slow_rotation_B"``).
    """

    name: str
    acc: np.ndarray
    gyr: np.ndarray
    mag: np.ndarray
    opt_quat: np.ndarray
    movement: np.ndarray
    fs: float


def read_trial(path) -> BroadData:
    """Read a BROAD ``.mat`` trial as :class:`BroadData` (ENU reference, as BROAD scores it).

    (:func:`imu_lab.load_broad` gives the same trial as a course ``Recording`` in NWU instead.)
    """
    path = Path(path)
    if not path.exists():
        raise IMULabError(f"no BROAD trial at {path}; fetch it with imu_lab.fetch_broad or check the path")
    d = scipy.io.loadmat(path, squeeze_me=True)
    missing = [k for k in ("imu_acc", "imu_gyr", "imu_mag", "opt_quat", "movement", "sampling_rate") if k not in d]
    if missing:
        raise IMULabError(f"{path.name} is not a BROAD trial: it lacks {', '.join(missing)}")
    keys = ("imu_acc", "imu_gyr", "imu_mag", "opt_quat")
    arr = {k: np.ascontiguousarray(np.asarray(d[k], dtype=float)) for k in keys}
    n = len(arr["imu_acc"])
    for k, w in (("imu_acc", 3), ("imu_gyr", 3), ("imu_mag", 3), ("opt_quat", 4)):
        if arr[k].shape != (n, w):
            raise IMULabError(f"{path.name}: {k} has shape {arr[k].shape}, BROAD's structure has ({n}, {w})")
    movement = np.asarray(d["movement"]).ravel() != 0
    if movement.size != n:
        raise IMULabError(f"{path.name}: movement has {movement.size} entries for {n} samples")
    return BroadData(name=path.stem, acc=arr["imu_acc"], gyr=arr["imu_gyr"], mag=arr["imu_mag"],
                     opt_quat=arr["opt_quat"], movement=movement, fs=float(np.asarray(d["sampling_rate"]).ravel()[0]))


def _quats(q, name: str) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[1] != 4:
        raise IMULabError(f"{name} must have shape (N, 4) ([w, x, y, z] per row); got {q.shape}")
    return q


def error_quat(q_est, q_ref) -> np.ndarray:
    """Earth-frame error ``q_err = q_est (x) q_ref*`` (both normalised first), shape (N, 4)."""
    a = _quats(q_est, "q_est")
    b = _quats(q_ref, "q_ref")
    if a.shape != b.shape:
        raise IMULabError(f"q_est and q_ref must have the same number of rows; got {a.shape} and {b.shape}")
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    b = b / np.linalg.norm(b, axis=1, keepdims=True)
    aw, ax, ay, az = a.T
    bw, bx, by, bz = b.T * np.array([[1.0], [-1.0], [-1.0], [-1.0]])  # conjugate of q_ref
    e = np.column_stack([aw * bw - ax * bx - ay * by - az * bz,
                         aw * bx + ax * bw + ay * bz - az * by,
                         aw * by - ax * bz + ay * bw + az * bx,
                         aw * bz + ax * by - ay * bx + az * bw])
    return e / np.linalg.norm(e, axis=1, keepdims=True)


def errors(q_est, q_ref) -> dict[str, np.ndarray]:
    """Per-sample total, heading and inclination errors (rad), NaN where ``q_ref`` is NaN."""
    e = error_quat(q_est, q_ref)
    w, z = np.abs(e[:, 0]), np.abs(e[:, 3])
    with np.errstate(divide="ignore", invalid="ignore"):
        heading = 2 * np.arctan(z / w)  # w = 0 gives atan(inf) = pi/2: a 180 deg heading error
    return {"total": 2 * np.arccos(np.clip(w, 0.0, 1.0)),
            "heading": heading,
            "inclination": 2 * np.arccos(np.clip(np.sqrt(w ** 2 + z ** 2), 0.0, 1.0))}


@dataclass(frozen=True)
class BroadScore:
    """RMSE (deg) over the movement phase; ``None`` where the metric does not apply (6D filter)."""

    total_deg: float | None
    heading_deg: float | None
    inclination_deg: float
    inclination_only: bool
    samples: int  # samples scored: movement phase with a valid reference

    def as_dict(self) -> dict:
        return {"total_rmse_deg": self.total_deg, "heading_rmse_deg": self.heading_deg,
                "inclination_rmse_deg": self.inclination_deg}

    def __str__(self) -> str:
        if self.inclination_only:
            return f"inclination {self.inclination_deg:.2f} deg (6D: heading not scored), {self.samples} samples"
        return (f"total {self.total_deg:.2f} deg, heading {self.heading_deg:.2f} deg, "
                f"inclination {self.inclination_deg:.2f} deg, {self.samples} samples")


def score(q_est, q_ref, movement, uses_magnetometer: bool = True) -> BroadScore:
    """BROAD's RMSE of ``q_est`` against ``q_ref`` (both body -> ENU, (N, 4)) over ``movement``.

    Samples outside the movement phase and samples with a NaN reference are left out. A NaN
    estimate inside the scored samples is refused (a filter that lost its state must say so).
    ``uses_magnetometer=False`` scores a 6D filter on the inclination error only.
    """
    movement = np.asarray(movement).ravel()
    if movement.dtype != bool:
        movement = movement != 0
    q_est = _quats(q_est, "q_est")
    if movement.size != len(q_est):
        raise IMULabError(f"movement has {movement.size} entries for {len(q_est)} estimates")
    keep = movement & np.all(np.isfinite(_quats(q_ref, "q_ref")), axis=1)
    if not keep.any():
        raise IMULabError("no sample to score: the movement phase has no valid reference")
    bad = keep & ~np.all(np.isfinite(q_est), axis=1)
    if bad.any():
        raise IMULabError(f"q_est is not finite at {int(bad.sum())} scored samples (first: row "
                          f"{int(np.flatnonzero(bad)[0])}); the filter lost its state there")
    e = errors(q_est[keep], np.asarray(q_ref, dtype=float)[keep])
    rmse = {k: float(np.degrees(np.sqrt(np.mean(v ** 2)))) for k, v in e.items()}
    if uses_magnetometer:
        return BroadScore(rmse["total"], rmse["heading"], rmse["inclination"], False, int(keep.sum()))
    return BroadScore(None, None, rmse["inclination"], True, int(keep.sum()))


def score_trial(q_est, trial: BroadData, uses_magnetometer: bool = True) -> BroadScore:
    """:func:`score` against a trial's ``opt_quat`` and ``movement``."""
    return score(q_est, trial.opt_quat, trial.movement, uses_magnetometer)


def trial_groups(trials_json) -> dict[str, list[str]]:
    """Group name -> trial names, from BROAD's ``trials.json`` (a path or its parsed dict).

    The file holds ``groups`` (a list of ``{"name", "level", "category"}``) and ``trials``
    (trial name -> ``{"description", "groups": [...]}``); ``"all_trials"`` holds all 39.
    """
    info = trials_json if isinstance(trials_json, dict) else json.loads(Path(trials_json).read_text())
    out = {g["name"]: [] for g in info["groups"]}
    for name, t in info["trials"].items():
        for g in t["groups"]:
            out.setdefault(g, []).append(name)
    return out


def group_means(per_trial: dict[str, dict], trials_json, metrics=METRICS) -> dict[str, dict]:
    """Mean of each metric over every group's trials, for the trials present in ``per_trial``.

    ``per_trial`` maps trial name -> ``{metric: value or array over a parameter grid}`` (e.g.
    ``BroadScore.as_dict()``). Returns group -> ``{metric: mean, "trials": count}``, and only
    groups with at least one scored trial; a group is complete when its count equals the
    number of its trials in ``trials.json``. Metrics that are ``None`` (6D) stay ``None``.
    """
    out = {}
    for group, names in trial_groups(trials_json).items():
        have = [n for n in names if n in per_trial]
        if not have:
            continue
        row = {"trials": len(have), "of": len(names)}
        for m in metrics:
            vals = [per_trial[n][m] for n in have]
            row[m] = None if any(v is None for v in vals) else np.mean(np.asarray(vals, dtype=float), axis=0)
        out[group] = row
    return out


def tagp(per_trial_total: dict[str, np.ndarray], params: dict[str, np.ndarray], trials=None):
    """The parameter set with the lowest mean total RMSE over ``trials`` (default: all given).

    ``per_trial_total`` maps trial name -> total RMSE (deg) over a grid of shape
    ``tuple(len(v) for v in params.values())`` (one axis per parameter, in ``params`` order).
    Returns ``(best, index, mean_total_deg)``: ``best`` maps parameter name -> value.
    """
    names = list(per_trial_total) if trials is None else list(trials)
    missing = [n for n in names if n not in per_trial_total]
    if missing:
        raise IMULabError(f"no total RMSE for {', '.join(missing)}")
    shape = tuple(len(v) for v in params.values())
    grids = [np.asarray(per_trial_total[n], dtype=float).reshape(shape) for n in names]
    mean = np.mean(grids, axis=0)
    idx = np.unravel_index(int(np.argmin(mean)), shape)
    best = {k: float(np.asarray(v)[i]) for (k, v), i in zip(params.items(), idx, strict=True)}
    return best, tuple(int(i) for i in idx), float(mean[idx])


def published_results(path) -> tuple[dict[str, dict[str, np.ndarray]], dict[str, np.ndarray]]:
    """Read a BROAD results file (``results_madgwick.mat``, ``results_mahony.mat``).

    Returns ``(per_trial, params)``: trial name -> ``{metric: RMSE grid (deg)}`` and parameter
    name -> grid values (e.g. ``{"beta": [0.01, ..., 0.30]}`` or ``{"Kp": ..., "Ki": ...}``).
    """
    d = scipy.io.loadmat(Path(path), squeeze_me=True)
    names = np.atleast_1d(d["param_names"])
    params = {str(n): np.atleast_1d(d["param_values"][str(n)].item()).astype(float) for n in names}
    per_trial = {}
    for key in d["total_rmse_deg"].dtype.names:
        trial = key[len("trial_"):]
        per_trial[trial] = {m: np.asarray(d[m][key].item(), dtype=float) for m in METRICS}
    return per_trial, params
