"""Any attitude filter on the BROAD benchmark, scored with the paper's metric (:mod:`imu_lab.broad`).

A filter here is a function with one signature::

    f(gyr, acc, mag, fs, **params) -> (N, 4) quaternions [w, x, y, z], body -> ENU

``gyr`` (N, 3) rad/s, ``acc`` (N, 3) m/s^2 (+g up at rest), ``mag`` (N, 3) uT, calibrated
(``None`` for a 6D filter), ``fs`` Hz. A filter that returns body -> NWU (the course's frame)
says so with ``frame="NWU"``; it is turned to ENU as ``q_ENU = q_z(+90 deg) (x) q_NWU``. A 6D
filter (``uses_magnetometer=False``) has no heading reference and is scored on the
inclination error only. The built-in ones (:data:`FILTERS`): ``"complementary"`` (the course's
recursive filter, :func:`imu_lab.complementary.recursive`, Euler angles turned into
quaternions), ``"vqf"``, ``"madgwick"`` and ``"mahony"`` (:mod:`imu_lab.attitude_filters`).

:func:`run` scores filters over parameter grids on trials (two worker processes) and gives one
row per trial x filter x parameter set (:data:`FIELDS`). A filter that fails on a trial (the
Euler filter's gimbal lock at pitch +/-90 deg) gives a row with ``error`` and no numbers.
:func:`save` writes rows as CSV and JSON; :func:`leaderboard` makes one table of groups x
filters, each at its TAGP, from the rows of a folder of such files (:func:`collect`).
"""

from __future__ import annotations

import csv
import itertools
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import attitude_filters, broad, complementary
from .recordings import datasets
from .rotations import euler_to_quat, quat_multiply
from .validate import IMULabError

FIELDS = ("filter", "params", "trial", "total_deg", "heading_deg", "inclination_deg", "samples", "seconds",
          "who", "error")


# ------------------------------------------------------------------ frames and groups
def nwu_to_enu(q) -> np.ndarray:
    """Body -> NWU quaternions (N, 4) to body -> ENU: ``q_z(+90 deg) (x) q_NWU``, scalar part >= 0."""
    q = quat_multiply(np.array(attitude_filters.Q_NWU_TO_ENU), np.asarray(q, dtype=float))
    return np.where(q[..., :1] < 0, -q, q)


def broad_groups(name: str) -> list[str]:
    """BROAD's groups of a trial, from its name (as ``trials.json`` has them; checked in the tests).

    A recording that is not a BROAD trial is its own group, named after it.
    """
    parts = name.split("_")
    if len(parts) < 3 or parts[1] not in ("undisturbed", "disturbed") or not parts[0].isdigit():
        return [name]
    if parts[1] == "undisturbed":
        motion = next(m for m in ("rotation", "translation", "combined") if m in parts)
        return ["all_trials", "undisturbed", motion, parts[2], "with_breaks" if "with_breaks" in name else "no_breaks"]
    kind = {"phone": "vibration", "office": "office_environment"}.get(parts[2], "_".join(parts[2:4]))
    return ["all_trials", "disturbed", kind if parts[2] not in ("tapping", "mixed") else parts[2]]


def trials_json() -> dict:
    """A ``trials.json``-like dict (``groups``, ``trials``) for all 39 trials, from their names."""
    trials = {tr.name: {"groups": broad_groups(tr.name)} for tr in datasets.BROAD_TRIALS}
    names = list(dict.fromkeys(g for t in trials.values() for g in t["groups"]))
    return {"groups": [{"name": g} for g in names], "trials": trials}


# ------------------------------------------------------------------ trials
@dataclass
class Trial:
    """What a filter runs on and is scored against: ``q_ref`` (N, 4) body -> ENU (NaN: no reference)."""

    name: str
    gyr: np.ndarray
    acc: np.ndarray
    mag: np.ndarray | None
    fs: float
    q_ref: np.ndarray | None
    movement: np.ndarray
    simulated: bool = False
    groups: list = field(default_factory=list)


def from_broad(path) -> Trial:
    """A BROAD ``.mat`` trial (:func:`imu_lab.broad.read_trial`)."""
    d = broad.read_trial(path)
    return Trial(d.name, d.gyr, d.acc, d.mag, d.fs, d.opt_quat, d.movement, False, broad_groups(d.name))


def from_recording(rec, cal=None) -> Trial:
    """A course :class:`~imu_lab.recordings.recording.Recording` (reference NWU -> ENU).

    Scored samples: BROAD's movement phase if the recording has one (``extras["movement"]``),
    else everything after the opening ``rest`` segment (all samples without one). ``cal``: a
    sensor-frame magnetometer calibration to apply (BROAD's readings are calibrated already).
    """
    if rec.gyr is None:
        raise IMULabError(f"recording {rec.name!r} has no gyroscope: no attitude filter can run on it")
    mag = rec.mag
    if mag is not None and cal is not None:
        mag = (mag - np.asarray(cal.h, float)) @ np.asarray(cal.S, float).T
    if "movement" in rec.extras:
        movement = np.asarray(rec.extras["movement"], bool)
    else:
        movement = rec.t > rec.segments["rest"][1] if "rest" in rec.segments else np.ones(len(rec), bool)
    q_ref = None if rec.ref_quat is None else nwu_to_enu(rec.ref_quat)
    name = rec.name.split(" (")[0].removeprefix("BROAD ")
    return Trial(name, rec.gyr, rec.acc, mag, rec.fs, q_ref, movement, rec.simulated, broad_groups(name))


def cached_trials(cache_dir=None) -> list[int]:
    """The numbers of the BROAD trials in the user's cache that pass the hash check (no download)."""
    def ok(tr):
        try:
            return datasets.fetch_broad(tr, download=False, cache_dir=cache_dir) is not None
        except IMULabError:  # not there, or not matching the manifest (fetch_broad removes such a file)
            return False
    return [tr.number for tr in datasets.BROAD_TRIALS if datasets.broad_path(tr, cache_dir).is_file() and ok(tr)]


def fetch_all(cache_dir=None, progress: bool = True) -> list[Path]:
    """Download every BROAD trial not yet in the cache (hash-checked; a progress bar per file)."""
    out = []
    for tr in datasets.BROAD_TRIALS:
        print(f"trial {tr.number} of {len(datasets.BROAD_TRIALS)}: {tr.name}", flush=True) if progress else None
        out.append(datasets.fetch_broad(tr, cache_dir=cache_dir, progress=progress))
    return out


# ------------------------------------------------------------------ the filters
def course_complementary(gyr, acc, mag, fs, tau=complementary.TAU, tau_heading=None, tau_bias=None, bias="rest"):
    """The course's recursive complementary filter (body -> ENU). Euler angles, so it fails at pitch +/-90 deg.

    ``bias="rest"``: the mean gyro reading over the opening rest (:func:`~imu_lab.complementary.rest_bias`);
    None for the raw gyro. ``tau``, ``tau_heading`` (default ``tau``) and ``tau_bias`` (s) as in
    :func:`~imu_lab.complementary.recursive`. A new magnetometer reading is one that differs from the last.
    """
    b = complementary.rest_bias(gyr, acc, np.arange(len(gyr)) / fs) if bias == "rest" else bias
    new = None if mag is None else np.r_[True, np.any(mag[1:] != mag[:-1], axis=1)]  # a reading unlike the last
    est = complementary.recursive(acc, gyr, fs, tau, mag=mag, mag_new=new, tau_heading=tau_heading, bias=b,
                                  tau_bias=tau_bias)
    return nwu_to_enu(euler_to_quat(est.phi, est.theta, 0.0 if est.psi is None else est.psi))


def vqf(gyr, acc, mag, fs, **params):
    """VQF (Laidig and Seel 2023, the ``vqf`` package), causal (``updateBatch``); its 9D frame is ENU."""
    from vqf import VQF
    f, g, a = VQF(1.0 / fs, **params), np.ascontiguousarray(gyr, float), np.ascontiguousarray(acc, float)
    return f.updateBatch(g, a)["quat6D"] if mag is None else f.updateBatch(g, a, np.ascontiguousarray(mag))["quat9D"]


def madgwick(gyr, acc, mag, fs, beta=0.1, start="broad"):
    """:func:`imu_lab.attitude_filters.madgwick`; ``start="broad"`` as BROAD started it, ``"triad"`` elsewhere."""
    return attitude_filters.madgwick(gyr, acc, mag, fs, beta=beta, start=start)


def mahony(gyr, acc, mag, fs, Kp=0.5, Ki=0.0, start="broad"):
    """:func:`imu_lab.attitude_filters.mahony`; ``start`` as for :func:`madgwick`."""
    return attitude_filters.mahony(gyr, acc, mag, fs, Kp=Kp, Ki=Ki, start=start)


FILTERS = {"complementary": course_complementary, "vqf": vqf, "madgwick": madgwick, "mahony": mahony}


@dataclass
class Entry:
    """A filter to score: ``function`` (or a name in :data:`FILTERS`), a list of parameter sets, its frame."""

    name: str
    function: object = None
    params: list = field(default_factory=lambda: [{}])
    uses_magnetometer: bool = True
    frame: str = "ENU"
    who: str = ""

    def __post_init__(self):
        self.function = self.function or FILTERS.get(self.name)
        if not callable(self.function):
            raise IMULabError(f"filter {self.name!r}: give its function (f(gyr, acc, mag, fs, **params) -> (N, 4) "
                              f"quaternions) or one of {', '.join(FILTERS)}")
        if self.frame not in ("ENU", "NWU"):
            raise IMULabError(f"frame must be 'ENU' or 'NWU' (the earth frame of the quaternions); got {self.frame!r}")
        self.params = [dict(p) for p in (self.params if isinstance(self.params, (list, tuple)) else [self.params])]


def grid(**values) -> list[dict]:
    """Every combination of the given parameter values: ``grid(tau=[1, 5], tau_heading=[5, 20])``."""
    combos = itertools.product(*(np.atleast_1d(v).tolist() for v in values.values()))
    return [dict(zip(values, c, strict=True)) for c in combos]


# ------------------------------------------------------------------ scoring
def score(trial: Trial, entry: Entry, params: dict | None = None) -> dict:
    """One row: ``entry`` with ``params`` on ``trial``, scored by :func:`imu_lab.broad.score`.

    A filter that raises gives a row with ``error`` (the message) and no numbers, as does a
    trial without a reference.
    """
    params = dict(entry.params[0] if params is None else params)
    row = {"filter": entry.name, "params": params, "trial": trial.name, "total_deg": None, "heading_deg": None,
           "inclination_deg": None, "samples": 0, "seconds": 0.0, "who": entry.who, "error": "",
           "inclination_only": not entry.uses_magnetometer, "simulated": trial.simulated}
    mag = trial.mag if entry.uses_magnetometer else None
    if entry.uses_magnetometer and mag is None:
        row["error"] = "the recording has no magnetometer: a 9D filter cannot run on it"
        return row
    t0 = time.perf_counter()
    try:
        q = entry.function(trial.gyr, trial.acc, mag, trial.fs, **params)
        if q is None or q is Ellipsis:
            raise IMULabError("the filter returned no quaternions (None or ...): finish it first")
        q = np.asarray(q, dtype=float)
        if q.shape != (len(trial.gyr), 4):
            raise IMULabError(f"the filter returned shape {q.shape}; it must return ({len(trial.gyr)}, 4)")
        q = nwu_to_enu(q) if entry.frame == "NWU" else q
        row["seconds"] = time.perf_counter() - t0
        if trial.q_ref is None:
            row["error"] = "no reference (ground truth) in this recording: nothing to score against"
            return row
        s = broad.score(q, trial.q_ref, trial.movement, entry.uses_magnetometer)
    except Exception as e:  # noqa: BLE001 - a student's filter may fail in any way: the row says how
        row["seconds"] = time.perf_counter() - t0
        row["error"] = f"{type(e).__name__}: " + str(e).split("\n")[0].split(". ")[0][:300]  # its first sentence
        return row
    row.update(total_deg=s.total_deg, heading_deg=s.heading_deg, inclination_deg=s.inclination_deg,
               samples=s.samples)
    return row


def _task(source, entries) -> list[dict]:
    trial = from_broad(source) if isinstance(source, (str, Path)) else source
    return [score(trial, e, p) for e in entries for p in e.params]


def run(trials, entries, workers: int = 2) -> list[dict]:
    """Score every entry x parameter set on every trial (paths of BROAD ``.mat`` files or :class:`Trial`).

    The trials go to ``workers`` processes; a filter that cannot be sent to another process
    (a function defined in a notebook on a system that spawns its workers) runs here instead.
    """
    entries = [e if isinstance(e, Entry) else Entry(e) for e in entries]
    trials = list(trials)
    if workers > 1 and len(trials) > 1:
        try:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                return [r for rows in pool.map(_task, trials, [entries] * len(trials)) for r in rows]
        except Exception:  # noqa: BLE001 - pickling or a broken pool: do it here, one trial after another
            pass
    return [r for t in trials for r in _task(t, entries)]


def params_text(params: dict) -> str:
    """``beta=0.12, ...`` (the parameters of a row, as the tables print them)."""
    return ", ".join(f"{k}={v:g}" if isinstance(v, (int, float)) else f"{k}={v}" for k, v in params.items()) or "-"


def tagp(rows, name: str, who: str | None = None):
    """The parameter set with the lowest mean total RMSE over the trials (inclination for a 6D filter).

    Trials on which every parameter set failed are left out (listed in ``failed``); of the rest,
    only parameter sets scored on every trial without an error take part. Returns
    ``(params, mean_deg, trials, failed)``: ``failed`` holds the rows with an error.
    """
    mine = [r for r in rows if r["filter"] == name and (who is None or r["who"] == who)]
    trials = sorted({r["trial"] for r in mine if not r["error"]})
    failed = [r for r in mine if r["error"]]
    key = "inclination_deg" if any(r.get("inclination_only") for r in mine) else "total_deg"
    by = {}
    for r in mine:
        if r["trial"] in trials:
            by.setdefault(json.dumps(r["params"], sort_keys=True), {})[r["trial"]] = r[key]
    full = {p: np.mean(list(v.values())) for p, v in by.items()
            if len(v) == len(trials) and all(x is not None for x in v.values())}
    if not full:
        return None, None, trials, failed
    best = min(full, key=full.get)
    return json.loads(best), float(full[best]), trials, failed


# ------------------------------------------------------------------ files and the leaderboard
def save(rows, path) -> tuple[Path, Path]:
    """Write ``rows`` to ``path`` with suffix ``.csv`` and ``.json`` (params as JSON text in the CSV)."""
    path = Path(path)
    csv_path, json_path = path.with_suffix(".csv"), path.with_suffix(".json")
    path.parent.mkdir(parents=True, exist_ok=True)
    json_path.write_text(json.dumps([{k: r.get(k) for k in (*FIELDS, "inclination_only")} for r in rows]) + "\n")
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=[*FIELDS, "inclination_only"])
        w.writeheader()
        for r in rows:
            w.writerow({**{k: r.get(k) for k in w.fieldnames}, "params": json.dumps(r["params"], sort_keys=True),
                        **{k: "" if r[k] is None else repr(float(r[k])) for k in FIELDS[3:6]}})
    return csv_path, json_path


def load(path) -> list[dict]:
    """Rows from a ``.json`` or ``.csv`` file written by :func:`save`."""
    path = Path(path)
    if path.suffix == ".json":
        rows = json.loads(path.read_text())
    else:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        for r in rows:
            r.update({k: float(r[k]) if r[k] not in ("", None) else None for k in FIELDS[3:6]},
                     params=json.loads(r["params"] or "{}"), samples=int(r["samples"] or 0),
                     seconds=float(r["seconds"] or 0), inclination_only=r.get("inclination_only") == "True")
    return [{**r, "who": r.get("who") or "", "error": r.get("error") or ""} for r in rows]


def collect(folder) -> list[dict]:
    """Every row of the result files in ``folder`` (a ``.json`` beside a ``.csv`` of the same name counts once)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise IMULabError(f"no folder {folder}: give the folder that holds the class's result files")
    files = sorted(folder.glob("*.json")) + [p for p in sorted(folder.glob("*.csv"))
                                             if not p.with_suffix(".json").exists()]
    return [r for p in files for r in load(p)]


def leaderboard(rows) -> list[dict]:
    """Groups x filters: each (filter, who) at its TAGP parameter set, averaged over each BROAD group.

    Returns rows ``group, trials, filter, who, params, total_deg, heading_deg, inclination_deg``,
    best first within a group (by total RMSE; 6D filters by inclination, after the 9D ones).
    """
    out = []
    for name, who in sorted({(r["filter"], r["who"]) for r in rows}):
        params, _, trials, _ = tagp(rows, name, who)
        if params is None:
            continue
        mine = {r["trial"]: r for r in rows if r["filter"] == name and r["who"] == who and r["params"] == params}
        groups = {}
        for t in trials:
            for g in broad_groups(t):
                groups.setdefault(g, []).append(mine[t])
        for g, rs in groups.items():
            mean = {k: None if rs[0][k] is None else float(np.mean([r[k] for r in rs]))
                    for k in ("total_deg", "heading_deg", "inclination_deg")}
            out.append({"group": g, "trials": len(rs), "filter": name, "who": who, "params": params, **mean,
                        "inclination_only": bool(rs[0].get("inclination_only"))})
    order = {g["name"]: i for i, g in enumerate(trials_json()["groups"])}
    out.sort(key=lambda r: (order.get(r["group"], -1), r["group"], r["inclination_only"],
                            r["total_deg"] if r["total_deg"] is not None else r["inclination_deg"]))
    return out


def format_table(board) -> str:
    """The leaderboard as text, one line per group x filter (6D filters: inclination only, marked)."""
    def num(v):
        return "    -" if v is None else f"{v:5.2f}"
    if not board:
        return "(no scored rows: no table)"
    lines = [f"{'group':19s} {'n':>2s}  {'filter':34s} {'parameters':27s} total heading incl. (RMSE, deg)"]
    last = None
    for r in board:
        label = r["filter"] + (f" ({r['who']})" if r["who"] else "") + (" [6D: incl. only]" if r["inclination_only"]
                                                                         else "")
        g = r["group"] if r["group"] != last else ""
        last = r["group"]
        lines.append(f"{g:19s} {r['trials']:2d}  {label:34s} {params_text(r['params'])[:27]:27s} "
                     f"{num(r['total_deg'])}   {num(r['heading_deg'])} {num(r['inclination_deg'])}")
    if len({(r["group"], r["trials"]) for r in board}) > len({r["group"] for r in board}):
        lines.append("(n differs within a group: a filter that failed on a trial is averaged over those it ran on)")
    return "\n".join(lines)


def errors_text(rows) -> str:
    """One line per row with an error (filter, parameters, trial, what went wrong), or ''."""
    return "\n".join(f"{r['filter']} ({params_text(r['params'])}) on {r['trial']}: not scored: {r['error']}"
                     for r in rows if r["error"])


def main(argv=None) -> int:
    """``python -m imu_lab.scoring leaderboard FOLDER`` or ``fetch-broad`` (as ``course.py`` runs them)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        if argv == ["fetch-broad"]:
            print(f"all {len(fetch_all())} BROAD trials are in {datasets.broad_folder()}, each checked")
            return 0
        if len(argv) == 2 and argv[0] == "leaderboard":
            rows = collect(argv[1])
            print(format_table(leaderboard(rows)) if rows else f"no result rows in {argv[1]}")
            print(errors_text(rows))
            return 0
    except IMULabError as e:
        print(e, file=sys.stderr)
        return 1
    print("usage: python -m imu_lab.scoring leaderboard FOLDER | fetch-broad", file=sys.stderr)
    return 2


if __name__ == "__main__":
    raise SystemExit(main())
