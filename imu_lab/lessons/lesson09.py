"""Lesson 09: your filter on the BROAD benchmark (the paper's metric, table and TAGP)."""

from __future__ import annotations

import time

import matplotlib.pyplot as plt
import numpy as np

from .. import complementary, scoring
from ..recordings import datasets
from ..recordings.recording import Recording
from ..rotations import quat_multiply
from ..validate import IMULabError
from . import parts as lessons
from .lesson07 import calibration
from .selfcheck import FAIL, NOT_DONE, PASS, say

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


def _quat_angle_deg(p, q) -> np.ndarray:
    w = np.abs(np.sum(p * q, axis=1) / (np.linalg.norm(p, axis=1) * np.linalg.norm(q, axis=1)))
    return np.degrees(2 * np.arccos(np.clip(w, 0.0, 1.0)))


def check_my_filter(name: str, my_filter, trial: scoring.Trial | None, tol_deg: float = 0.1) -> None:
    """The student's filter against the course's recursive filter (tau 5 s, bias from rest) on ``trial``.

    Correct when the two attitudes differ by less than ``tol_deg`` (RMS angle): a check that
    needs no reference, so it runs on any recording with a gyroscope. Prints one verdict.
    """
    _verdict(name, my_filter, trial, tol_deg)


def _verdict(name, my_filter, trial, tol_deg) -> str | None:
    if trial is None:
        return say(name, NOT_DONE, "this recording has no gyroscope; choose one that has")
    try:
        ref = quat_multiply(np.array([np.sqrt(0.5), 0, 0, -np.sqrt(0.5)]),
                            scoring.course_complementary(trial.gyr, trial.acc, trial.mag, trial.fs))
    except IMULabError as e:
        print(f"[{name}] cannot be checked on this recording: the course's filter itself stops here "
              f"({str(e).split('. ')[0]}). Check yours on the simulated session or on BROAD trial 02.")
        return None
    try:
        q = my_filter(trial.gyr, trial.acc, trial.mag, trial.fs)
    except Exception as e:  # noqa: BLE001 - the student's code: say what went wrong
        return say(name, FAIL, f"your function raised {type(e).__name__}: {str(e).splitlines()[0][:200]}")
    if q is Ellipsis or q is None:
        return say(name, NOT_DONE, "replace the ... in my_filter, then run this check again")
    q = np.asarray(q, dtype=float)
    if q.shape != (len(trial.gyr), 4):
        return say(name, FAIL, f"my_filter must return ({len(trial.gyr)}, 4) quaternions; it returned shape "
                               f"{q.shape}. Use euler_to_quat(est.phi, est.theta, est.psi)")
    rms = float(np.sqrt(np.mean(_quat_angle_deg(q, ref) ** 2)))
    if rms < tol_deg:
        return say(name, PASS)
    enu = float(np.sqrt(np.mean(_quat_angle_deg(quat_multiply(np.array([np.sqrt(0.5), 0, 0, -np.sqrt(0.5)]), q),
                                                ref) ** 2)))
    hint = ("your quaternions look like body -> ENU: return them in the course's NWU frame" if enu < tol_deg else
            "run complementary.recursive(acc, gyr, fs, tau, mag=mag, bias=bias) (note the order: acc first) and "
            "turn est.phi, est.theta, est.psi into quaternions")
    return say(name, FAIL, f"your attitude differs from the course filter's by {rms:.2f} deg RMS; {hint}")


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
