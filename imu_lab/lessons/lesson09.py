"""Lesson 09: your filter on the BROAD benchmark (the paper's metric, table and TAGP)."""

from __future__ import annotations

import contextlib
import io
import time

import matplotlib.pyplot as plt
import numpy as np

from .. import broad, complementary, scoring
from ..recordings import datasets
from ..recordings.recording import Recording
from ..rotations import euler_to_matrix, euler_to_quat, quat_multiply
from ..validate import IMULabError
from . import parts as lessons
from .answers import Answer, _Missing, _needs_reference, answer_key
from .lesson07 import calibration
from .selfcheck import check, function_verdict

#: BROAD's published TAGP (Laidig et al. 2021, all 39 trials): Madgwick and Mahony, total RMSE (deg).
MADGWICK_TAGP_DEG, MADGWICK_BETA = 4.96, 0.12
MAHONY_TAGP_DEG, MAHONY_KP, MAHONY_KI = 7.49, 0.74, 0.0012
#: The lesson's search grid for the complementary filter's crossovers (s).
TAUS = (2.0, 5.0, 10.0, 20.0)
TAU_HEADINGS = (5.0, 20.0)
#: The bias crossover: None keeps the bias from the opening rest; 120 s also learns it while moving
#: (``complementary.recursive`` needs tau_bias >= 4 tau, so one value above 4 x 20 s serves every tau).
TAU_BIASES = (None, 120.0)


def recording_trial(rec: Recording) -> scoring.Trial | None:
    """The chosen recording as a :class:`imu_lab.scoring.Trial`, and one line on what it is.

    A BROAD trial is taken as the benchmark takes it (its magnetometer as it comes, its movement
    phase); another recording gets the lesson's magnetometer calibration (lesson 07) and is
    scored after its opening rest. None (said so) without a gyroscope.
    """
    if not isinstance(rec, Recording):
        raise IMULabError(f"rec must be an imu_lab.Recording; got {type(rec).__name__}")
    if rec.gyr is None:
        print(f"{rec.label}: no gyroscope, so no attitude filter can run on it; record with the gyroscope on.")
        return None
    cal = None
    if "movement" not in rec.extras and rec.mag is not None:
        rec2, part = lessons.choose(rec)
        cal = calibration(rec2, part)
    trial = scoring.from_recording(rec, cal)
    what = "simulated" if rec.simulated else "real"
    ref = ("its reference (ground truth) is exact" if rec.simulated else "its reference comes from optical motion "
           "capture") if trial.q_ref is not None else "it has no reference, so nothing on it can be scored"
    scored = (f", {int(trial.movement.sum())} in the scored phase" if trial.q_ref is not None else "")
    print(f"{rec.label}: {what}, {len(rec)} samples at {rec.fs:.1f} Hz{scored}; {ref}.")
    return trial


def entries(trial: scoring.Trial | None, my_filter=None, who: str = "") -> list[scoring.Entry]:
    """The filters of the lesson's table, each at one parameter set (and yours, body -> NWU, if given).

    Madgwick and Mahony start as BROAD started them on a BROAD trial; elsewhere from the first
    samples by TRIAD (BROAD's start holds only for its trials' starting pose).
    """
    start = {} if trial is None or trial.groups[:1] == ["all_trials"] else {"start": "triad"}
    out = [scoring.Entry("complementary", params=[{"tau": complementary.TAU}]),
           scoring.Entry("complementary 6D", scoring.course_complementary, [{"tau": complementary.TAU}],
                         uses_magnetometer=False),
           scoring.Entry("vqf"),
           scoring.Entry("madgwick", params=[{"beta": MADGWICK_BETA, **start}]),
           scoring.Entry("mahony", params=[{"Kp": MAHONY_KP, "Ki": MAHONY_KI, **start}])]
    if my_filter is not None:
        out.insert(0, scoring.Entry("your filter", my_filter, [{}], frame="NWU", who=who))
    return out


def total_deg(my_filter, trial: scoring.Trial | None) -> float | None:
    """The total RMSE (deg) of ``my_filter`` (body -> NWU) on ``trial``; None, with the reason printed, if none."""
    if trial is None:
        return None
    row = scoring.score(trial, scoring.Entry("your filter", my_filter, frame="NWU"))
    if row["total_deg"] is None and "no quaternions" not in row["error"]:
        print(f"Your filter's RMSE cannot be computed on this recording: {row['error']}.")
    return row["total_deg"]


def score_recording(trial: scoring.Trial | None, filters) -> list[dict]:
    """Every filter on the chosen recording, one line each (or the sentence that says why not)."""
    if trial is None:
        print("No gyroscope: no filter runs on this recording.")
        return []
    rows = [scoring.score(trial, e, p) for e in filters for p in e.params]
    if trial.q_ref is None:
        print(f"{trial.name} has no reference (ground truth): the filters ran, but there is nothing to score them "
              "against. Use a BROAD trial (imu_lab.load_broad(2)) or the simulated session for the table.")
        return rows
    print(f"{'filter':40s} {'parameters':24s} total heading inclination (RMSE, deg)")
    for r in rows:
        label = r["filter"] + (" [6D: inclination only]" if r["inclination_only"] else "")
        if r["error"]:
            print(f"{label:40s} {scoring.params_text(r['params'])[:24]:24s} not scored: {r['error'][:90]}")
            continue
        tot = "    -" if r["total_deg"] is None else f"{r['total_deg']:5.2f}"
        hdg = "    -" if r["heading_deg"] is None else f"{r['heading_deg']:5.2f}"
        inc = r["inclination_deg"]
        print(f"{label:40s} {scoring.params_text(r['params'])[:24]:24s} {tot}   {hdg}       {inc:5.2f}")
    return rows


def cached_sources(cache_dir=None, trial: scoring.Trial | None = ...) -> list:
    """The BROAD trials in your cache (hash-checked, no download), said in one line.

    ``trial``: the chosen recording (:func:`recording_trial`), on which the benchmark table is made
    when the cache is empty; that sentence then says whether it can be (it needs a reference).
    """
    found = scoring.cached_trials(cache_dir)
    folder = datasets.broad_folder(cache_dir)
    if not found:
        if trial is ...:
            instead = "the benchmark table below is made on the chosen recording, if it has a reference"
        elif trial is None or trial.q_ref is None:
            instead = ("the chosen recording has " + ("no gyroscope" if trial is None else "no reference (ground "
                       "truth)") + ", so no benchmark table can be made on it")
        else:
            instead = "the benchmark table below is the chosen recording's"
        print(f"No BROAD trial is in your cache ({folder}); {instead}. Fetch the trials once (next cell) to score "
              "the filters on them.")
        return []
    print(f"{len(found)} of {len(datasets.BROAD_TRIALS)} BROAD trials in your cache ({folder}): "
          + ", ".join(f"{n:02d}" for n in found))
    return [datasets.broad_path(n, cache_dir) for n in found]


def benchmark(sources, trial, my_filter=None, who: str = "", workers: int = 2) -> list[dict]:
    """The lesson's filters (:func:`entries`) on the cached trials (or, with none, on the chosen recording)."""
    if not sources and (trial is None or trial.q_ref is None):
        print("Neither a cached BROAD trial nor a reference in this recording: no benchmark table to make.")
        return []
    t0 = time.perf_counter()
    filters = entries(None if sources else trial, my_filter, who)
    rows = scoring.run(sources or [trial], filters, workers=workers)
    n = len(sources) if sources else 1
    what = f"{n} cached BROAD trial{'s' if n > 1 else ''} (real)" if sources else (
        f"the chosen recording, {trial.name}" + (" (simulated)" if trial.simulated else ""))
    print(f"Table of {what}: {len(rows)} runs in {time.perf_counter() - t0:.1f} s")
    return rows


def bar_chart(board, title: str = ""):
    """Grouped bars: total RMSE per group for each filter (6D filters: inclination, hatched)."""
    groups = list(dict.fromkeys(r["group"] for r in board))
    names = list(dict.fromkeys(r["filter"] + (f" ({r['who']})" if r["who"] else "") for r in board))
    fig, ax = plt.subplots(figsize=(9, 3.6))
    width = 0.8 / max(1, len(names))
    for j, name in enumerate(names):
        for i, g in enumerate(groups):
            r = next((r for r in board if r["group"] == g and r["filter"] + (f" ({r['who']})" if r["who"] else "")
                      == name), None)
            if r is None:
                continue
            v = r["inclination_deg"] if r["inclination_only"] else r["total_deg"]
            ax.bar(i + (j - (len(names) - 1) / 2) * width, v, width, color=f"C{j}", hatch="//" if r["inclination_only"]
                   else None, label=name + (" (6D: inclination)" if r["inclination_only"] else "") if i == 0 else None)
    ax.set_xticks(range(len(groups)), [f"{g} ({max(r['trials'] for r in board if r['group'] == g)})"
                                       for g in groups], fontsize=8, rotation=25, ha="right")
    ax.set_ylabel("RMSE (deg): total, 6D inclination")
    ax.set_title(title or "BROAD's metric per group (trials in brackets)", fontsize=10)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return fig


def tau_search(sources, trial, taus=TAUS, tau_headings=TAU_HEADINGS, tau_biases=TAU_BIASES,
               workers: int = 2) -> list[dict]:
    """The complementary filter over a grid of ``tau`` x ``tau_heading`` x ``tau_bias`` on the cached trials (or
    the recording)."""
    if not sources and (trial is None or trial.q_ref is None):
        print("Nothing to search on: no cached BROAD trial and no reference in this recording.")
        return []
    entry = scoring.Entry("complementary", params=scoring.grid(tau=list(taus), tau_heading=list(tau_headings),
                                                               tau_bias=list(tau_biases)))
    return scoring.run(sources or [trial], [entry], workers=workers)


def tagp_report(search: list[dict], table: list[dict]) -> dict | None:
    """The complementary filter's TAGP on these trials beside Madgwick's (beta 0.12) on the same ones."""
    if not search:
        return None
    params, mean, used, failed = scoring.tagp(search, "complementary")
    lost = sorted({r["trial"] for r in failed} - set(used))
    if lost:
        print(f"The complementary filter fails at every setting on {', '.join(lost)} (gimbal lock: pitch +/-90 deg, "
              f"where Euler angles fail); left out of the comparison below.")
    if params is None:
        others = sorted({r["filter"] for r in table if not r["error"] and r["filter"] not in
                         ("complementary", "complementary 6D", "your filter")})
        ran = f"; the other filters ({', '.join(others)}) did run: the table above" if others else ""
        if not used:
            print(f"The complementary filter's grid ({len({scoring.params_text(r['params']) for r in search})} "
                  f"settings of tau, tau_heading, tau_bias) ran on none of these trials, so it has no TAGP here{ran}.")
        else:
            print("No setting of the complementary filter's grid ran on every trial, so it has no TAGP here" + ran
                  + ".")
        return None
    bad = sorted({scoring.params_text(r["params"]) for r in failed if r["trial"] not in lost})
    if bad:
        print(f"Settings left out because they fail on some trial (gimbal lock): {'; '.join(bad)}")
    mad = [r["total_deg"] for r in table if r["filter"] == "madgwick" and r["trial"] in used and not r["error"]]
    print(f"complementary filter, best single setting ({scoring.params_text(params)}): mean total RMSE {mean:.2f} "
          f"deg over {len(used)} trial{'s' if len(used) > 1 else ''}")
    out = {"params": params, "mean_deg": mean, "trials": used, "lost": lost}
    if len(mad) == len(used):
        out["madgwick_deg"] = float(np.mean(mad))
        print(f"Madgwick (beta {MADGWICK_BETA}) on the same trial{'s' if len(used) > 1 else ''}: "
              f"{out['madgwick_deg']:.2f} deg")
    if len(used) < len(datasets.BROAD_TRIALS):
        these = f"these {len(used)} are not a fair sample" if len(used) > 1 else "one recording is no sample"
        print(f"(BROAD's {MADGWICK_TAGP_DEG} deg for Madgwick is the mean over all {len(datasets.BROAD_TRIALS)} "
              f"trials; {these} of them: compare on the same trials.)")
    return out


# --------------------------------------------------------------------------------------
# The exercise on fresh inputs, and the notebook's one-call cells
# --------------------------------------------------------------------------------------
_ENU_TO_NWU = np.array([np.sqrt(0.5), 0.0, 0.0, -np.sqrt(0.5)])  # q_z(-90 deg)


def course_filter_nwu(gyr, acc, mag, fs, tau: float = 5.0) -> np.ndarray:
    """The reference for ``my_filter``: :func:`imu_lab.scoring.course_complementary` (bias from the opening
    rest, ``tau`` s), turned from body -> ENU back to body -> NWU. (N, 4) quaternions [w, x, y, z], each
    with w >= 0 (q and -q are one attitude; :func:`up_to_sign` makes yours comparable)."""
    return _w_positive(quat_multiply(_ENU_TO_NWU, scoring.course_complementary(gyr, acc, mag, fs, tau=tau)))


def up_to_sign(my_filter):
    """``my_filter`` with each returned quaternion taken with w >= 0, as :func:`course_filter_nwu` gives them
    (``...`` and None pass through, so that the self-check can say "not done yet")."""
    if my_filter is None or my_filter is Ellipsis or not callable(my_filter):
        return my_filter

    def signed(*args):
        q = my_filter(*args)
        return q if q is None or q is Ellipsis else _w_positive(q)

    return signed


def worked_filter(gyr, acc, mag, fs, tau: float = 5.0) -> np.ndarray:
    """The notebook's worked solution of ``my_filter``: the bias from the rest, the recursive filter, quaternions.

    Unlike :func:`imu_lab.scoring.course_complementary` it takes every magnetometer sample for a new reading
    (a held copy too), as the exercise asks."""
    bias = complementary.rest_bias(gyr, acc, np.arange(len(gyr)) / fs)
    est = complementary.recursive(acc, gyr, fs, tau, mag=mag, bias=bias)
    return euler_to_quat(est.phi, est.theta, est.psi)


def _w_positive(q):
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[-1] != 4:
        return q
    return np.where(q[:, :1] < 0, -q, q)


def fresh_imu(n: int = 3, rng=None) -> list[tuple]:
    """``n`` short random IMU recordings ``(gyr, acc, mag, fs)``, drawn anew on every call (unseeded unless ``rng``).

    Each: a rate of 50 to 200 Hz, 3 s at rest, then 12 s of smooth random roll and pitch (up to 50 deg) and yaw
    (up to 120 deg, so that every attitude's quaternion has w > 0 and a student's needs no choice of sign);
    a gyro bias of up to 1 deg/s per axis and white noise; the accelerometer reads
    ``R^T [0, 0, g]``, the magnetometer ``R^T m`` (field 20 uT north, 45 uT down), both with noise, every sample
    a new magnetometer reading. SIMULATED, for the self-check only.
    """
    rng = np.random.default_rng() if rng is None else rng
    out = []
    for _ in range(n):
        fs = float(rng.uniform(50.0, 200.0))
        t = np.arange(int(15.0 * fs)) / fs
        ramp = np.clip((t - 3.0) / 2.0, 0.0, 1.0)
        angles = []
        for amp in (np.radians(25), np.radians(25), np.radians(60)):  # |yaw| <= 120 deg: w > 0 (no sign to pick)
            f = rng.uniform(0.05, 0.4, 2)
            ph = rng.uniform(0, 2 * np.pi, 2)
            angles.append(ramp * amp * 0.5 * (np.sin(2 * np.pi * f[0] * (t - 3.0) + ph[0]) - np.sin(ph[0])
                                              + np.sin(2 * np.pi * f[1] * (t - 3.0) + ph[1]) - np.sin(ph[1])))
        phi, theta, psi = angles
        R = euler_to_matrix(phi, theta, psi)  # body -> NWU
        dR = np.gradient(R, 1.0 / fs, axis=0)
        W = np.einsum("nji,njk->nik", R, dR)  # R^T dR/dt = [w]x, the body rate
        w = np.column_stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]])
        gyr = w + rng.uniform(-1, 1, 3) * np.radians(1.0) + rng.normal(0, 0.003, w.shape)
        acc = np.einsum("nji,j->ni", R, [0.0, 0.0, 9.81]) + rng.normal(0, 0.03, w.shape)
        mag = np.einsum("nji,j->ni", R, [20.0, 0.0, -45.0]) + rng.normal(0, 0.3, w.shape)
        out.append((gyr, acc, mag, fs))
    return out


def check_filter(my_filter, inputs=None, n: int = 3) -> None:
    """The self-check of ``my_filter``: on fresh random recordings (``inputs``, else ``n`` of :func:`fresh_imu`),
    against :func:`course_filter_nwu` (the package's filter), to 1e-6 in every quaternion component, each
    quaternion taken with w >= 0 first (:func:`up_to_sign`: q and -q are one attitude)."""
    function_verdict("my_filter", up_to_sign(my_filter), course_filter_nwu, fresh_imu(n) if inputs is None else inputs,
                     tol=1e-6, hint="three steps: remove the gyro bias of the opening rest, run lesson 07's recursive "
                                    "filter (read its signature: help(complementary.recursive)), turn its Euler angles "
                                    "into body -> NWU quaternions")


def check_total(answer, my_filter, trial: scoring.Trial | None) -> None:
    """The self-check of ``my_total_deg`` on the chosen recording, or one sentence on why it cannot be scored."""
    if answer is None or answer is Ellipsis or my_filter is None or my_filter is Ellipsis:
        check("total RMSE of your filter", answer, expected=0.0, tol=0.01, unit="deg")  # says "not done yet"
        return
    if trial is None or trial.q_ref is None:
        print("[total RMSE of your filter] not checked: this recording has no reference (ground truth) to score "
              "against; use the simulated session or a BROAD trial.")
        return
    expected = total_deg(my_filter, trial) if callable(my_filter) else None
    if expected is None:
        print("[total RMSE of your filter] not checked: your filter gives no score on this recording (above).")
        return
    check("total RMSE of your filter", answer, expected=expected, tol=0.01, unit="deg",
          hint="score my_filter on trial with scoring.score and a scoring.Entry that says its frame is NWU; the "
               "row it returns holds the total RMSE in degrees")


def metric_check(trial: scoring.Trial | None) -> None:
    """The metric on the reference itself, turned 10 deg about the vertical and tilted 4 deg about east."""
    if trial is None or trial.q_ref is None:
        print("This recording has no reference: the metric needs one (use the simulated session or a BROAD trial).")
        return
    q = trial.q_ref
    turn, tilt = np.radians(10.0), np.radians(4.0)
    q_hdg = quat_multiply([np.cos(turn / 2), 0, 0, np.sin(turn / 2)], q)  # about the vertical (earth frame)
    q_tlt = quat_multiply([np.cos(tilt / 2), np.sin(tilt / 2), 0, 0], q)  # about east
    for label, est in (("reference itself", q), ("turned 10 deg", q_hdg), ("tilted 4 deg", q_tlt)):
        print(f"{label:17s}:", broad.score(est, trial.q_ref, trial.movement))


def say_rest_bias(trial: scoring.Trial | None) -> None:
    """The gyro bias over the recording's opening rest, the one the course's filter removes before it starts."""
    if trial is None:
        return
    try:
        b = complementary.rest_bias(trial.gyr, trial.acc, np.arange(len(trial.gyr)) / trial.fs)
    except IMULabError as e:
        print(f"No gyro bias from an opening rest here: {str(e).split(';')[0]}.")
        return
    print(f"gyro bias over the opening rest: {', '.join(f'{v:+.3f}' for v in np.degrees(b))} deg/s (x, y, z); "
          f"|b| = {np.degrees(np.linalg.norm(b)):.3f} deg/s")


def save_results(rows: list[dict], who: str = "me") -> None:
    """Save the benchmark rows for the class leaderboard (CSV and JSON), or say there is nothing to save."""
    if not rows:
        print("No benchmark rows to save.")
        return
    saved = scoring.save(rows, datasets.data_dir() / "results" / who)
    print("saved:", *saved)


def chart(board):
    """:func:`bar_chart`, or one sentence when there is no table."""
    if not board:
        print("No table, so no chart.")
        return None
    return bar_chart(board)


# --------------------------------------------------------------------------------------
# 09 Your filter on the benchmark: the answer key
# --------------------------------------------------------------------------------------
def _trial_of(ask) -> scoring.Trial:
    def make():
        with contextlib.redirect_stdout(io.StringIO()):
            return recording_trial(ask.rec)

    trial = ask.once("trial", make)
    if trial is None:
        raise IMULabError("the recording has no gyroscope, so no attitude filter runs on it")
    return trial


def _q1_metric(ask):
    _needs_reference(ask.rec)
    trial = _trial_of(ask)
    q = trial.q_ref
    turn, tilt = np.radians(10.0), np.radians(4.0)
    hdg = broad.score(quat_multiply([np.cos(turn / 2), 0, 0, np.sin(turn / 2)], q), q, trial.movement)
    tlt = broad.score(quat_multiply([np.cos(tilt / 2), np.sin(tilt / 2), 0, 0], q), q, trial.movement)
    lines = [f"turned 10 deg about the vertical: total {hdg.total_deg:.2f}, heading {hdg.heading_deg:.2f}, inclination "
             f"{hdg.inclination_deg:.2f} deg", f"tilted 4 deg about east: total {tlt.total_deg:.2f}, heading "
             f"{tlt.heading_deg:.2f}, inclination {tlt.inclination_deg:.2f} deg", f"{hdg.samples} samples scored"]
    return lines, {"turn_total_deg": hdg.total_deg, "turn_heading_deg": hdg.heading_deg,
                   "turn_incl_deg": hdg.inclination_deg, "tilt_total_deg": tlt.total_deg,
                   "tilt_heading_deg": tlt.heading_deg, "tilt_incl_deg": tlt.inclination_deg, "samples": hdg.samples}


def _q2_frames(ask):
    _needs_reference(ask.rec)
    trial = _trial_of(ask)
    nwu = ask.rec.ref_quat if len(ask.rec.ref_quat) == len(trial.q_ref) else None
    if nwu is None:
        raise IMULabError("the recording's reference and the scored trial differ in length")
    left_out = broad.score(nwu, trial.q_ref, trial.movement)
    back = broad.score(scoring.nwu_to_enu(nwu), trial.q_ref, trial.movement)
    lines = ["q_ENU = q_z(+90 deg) (x) q_NWU, q_z(+90 deg) = [cos 45 deg, 0, 0, sin 45 deg], multiplied on the left "
             "(a turn of the earth frame, not of the body)",
             f"the reference in NWU scored against itself in ENU, conversion left out: total {left_out.total_deg:.2f}, "
             f"heading {left_out.heading_deg:.2f}, inclination {left_out.inclination_deg:.2f} deg",
             f"with the conversion: total {back.total_deg:.2f} deg"]
    return lines, {"left_out_total_deg": left_out.total_deg, "left_out_heading_deg": left_out.heading_deg,
                   "left_out_incl_deg": left_out.inclination_deg, "converted_total_deg": back.total_deg}


def _q3_five_filters(ask):
    _needs_reference(ask.rec)
    trial = _trial_of(ask)
    rows = [scoring.score(trial, e, p) for e in entries(trial, worked_filter) for p in e.params]
    lines, values = [], {}
    for r in rows:
        if r["error"]:
            lines.append(f"{r['filter']}: not scored ({r['error'][:80]})")
            continue
        tot = "-" if r["total_deg"] is None else f"{r['total_deg']:.2f}"
        hdg = "-" if r["heading_deg"] is None else f"{r['heading_deg']:.2f}"
        lines.append(f"{r['filter']} ({scoring.params_text(r['params'])}): total {tot}, heading {hdg}, inclination "
                     f"{r['inclination_deg']:.2f} deg" + (" (the worked solution: the exercise's RMSE)"
                                                          if r["filter"] == "your filter" else ""))
        values[r["filter"]] = {k: r[k] for k in ("total_deg", "heading_deg", "inclination_deg")}
    six, nine = values.get("complementary 6D"), values.get("complementary")
    if six and nine:
        same = abs(six["inclination_deg"] - nine["inclination_deg"]) < 0.005
        lines.append(f"6D inclination {six['inclination_deg']:.2f} deg, 9D {nine['inclination_deg']:.2f} deg"
                     + (": the same, since in the course's filter the magnetometer feeds the heading only" if same else
                        ": they differ here"))
    try:
        b = complementary.rest_bias(trial.gyr, trial.acc, np.arange(len(trial.gyr)) / trial.fs)
        values["rest_bias_dps"] = np.degrees(b)
        lines.append(f"gyro bias over the opening rest: |b| = {np.degrees(np.linalg.norm(b)):.3f} deg/s (the course's "
                     "filter removes it before it starts; VQF clips its estimate at 2 deg/s, Madgwick has none)")
    except IMULabError:
        pass
    scored = {k: v["total_deg"] for k, v in values.items() if isinstance(v, dict) and v["total_deg"] is not None}
    if scored:
        best = min(scored, key=scored.get)
        lines.append(f"lowest total RMSE here: {best}")
        values["best"] = best
    return lines, values


def _q4_fails(ask):
    _needs_reference(ask.rec)
    trial = _trial_of(ask)
    row = scoring.score(trial, next(e for e in entries(trial) if e.name == "complementary"))
    pitch = float(np.degrees(np.nanmax(np.abs(np.arcsin(np.clip(
        2 * (ask.rec.ref_quat[:, 0] * ask.rec.ref_quat[:, 2] - ask.rec.ref_quat[:, 3] * ask.rec.ref_quat[:, 1]),
        -1, 1))))))
    lines = [f"largest |pitch| of the reference: {pitch:.1f} deg",
             ("the course's filter fails here: " + row["error"][:120]) if row["error"] else
             "the course's filter runs on this recording (its pitch stays away from +/-90 deg, where Euler angles "
             "fail; no tau changes that)",
             "the repair: a quaternion (or rotation-matrix) state instead of Euler angles"]
    return lines, {"max_pitch_deg": pitch, "fails": bool(row["error"])}


def _q5_beat_madgwick(ask):
    _needs_reference(ask.rec)
    trial = _trial_of(ask)
    search = [scoring.score(trial, e, p) for e in [scoring.Entry("complementary", params=scoring.grid(
        tau=list(TAUS), tau_heading=list(TAU_HEADINGS), tau_bias=list(TAU_BIASES)))] for p in e.params]
    ok = [r for r in search if not r["error"] and r["total_deg"] is not None]
    if not ok:
        raise _Missing("the complementary filter runs at no setting of the search grid on this recording (Q4: gimbal "
                       "lock), so it has no best setting here")
    best = min(ok, key=lambda r: r["total_deg"])
    mad = scoring.score(trial, next(e for e in entries(trial) if e.name == "madgwick"))
    lines = [f"on this one recording: the complementary filter's best setting ({scoring.params_text(best['params'])})"
             f" gives {best['total_deg']:.2f} deg total, Madgwick (beta {MADGWICK_BETA}) {mad['total_deg']:.2f} deg",
             f"BROAD's published TAGP for Madgwick over all 39 trials: {MADGWICK_TAGP_DEG} deg (a fair comparison "
             "needs the same trials: run the notebook's search on the BROAD trials)"]
    return lines, {"best_params": best["params"], "best_total_deg": best["total_deg"],
                   "madgwick_total_deg": mad["total_deg"]}


QUESTIONS = (("BROAD's metric: a 10 deg turn about the vertical and a 4 deg tilt", _q1_metric),
             ("From NWU to ENU, and what leaving the conversion out does", _q2_frames),
             ("The filters on the recording; 6D against 9D inclination", _q3_five_filters),
             ("Where the course's complementary filter fails", _q4_fails),
             ("Can a complementary filter beat Madgwick with one setting?", _q5_beat_madgwick))


def key(rec: Recording) -> dict[str, Answer]:
    """Lesson 09: the metric, the frames, the filters (your filter's RMSE among them), where the course's filter
    fails, and its best single setting against Madgwick's, all on the one recording given."""
    return answer_key(rec, QUESTIONS)
