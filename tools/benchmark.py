"""The course's benchmark: throughput of each estimator step and each notebook's run time.

    .venv/bin/python tools/benchmark.py                 # everything
    .venv/bin/python tools/benchmark.py --no-notebooks  # package steps only
    .venv/bin/python tools/benchmark.py --no-steps --no-browser --before 1cc6ff6  # sliders, before and after

Each case in ``benchmarks/bench_*.py`` (a ``cases()`` generator of ``(name, run, n_samples)``)
runs ``--repeat`` times; the table shows the median time and samples per second, and the
ratio to the first case of its file (its baseline). Notebooks are executed once each in a
fresh kernel (kernel start included). Results go to stdout as a Markdown table and to
``--json`` (default ``bench-results/benchmark.json``, outside ``data/``).

``--before REV`` also runs the notebooks (and their sliders) of git revision REV, taken with
``git archive`` into a temporary folder (the checkout is not touched) and imported from there
(PYTHONPATH), and prints each slider's time before and after side by side, from the same run.
"""

import argparse
import importlib.util
import io
import json
import platform
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


# The course's targets, by the start of a case's name: (kind, bound). "ratio" is the time
# over the file's baseline, "rate" samples per second, "time" seconds per run.
TARGETS = {
    "tilt: imu_lab.tilt_exact": ("ratio", 1.5),
    "filters: lowpass_filter": ("rate", 10e6),
    "filters: filtered_derivative": ("rate", 10e6),
    "fusion: imu_lab linear": ("rate", 10e6),
    "fusion: imu_lab tilt_linear": ("rate", 20e6),
    "gyro: integrate_quat": ("time", 0.06),  # before "gyro: integrate", which would match it too
    "gyro: integrate": ("time", 0.1),
    "noise: allan_deviation": ("time", 0.1),
    "filters: slider": ("time", 0.04),
    # BROAD: all 39 trials (about 2 million samples) scored in under 60 s on two cores
    "scoring: BROAD, course's complementary": ("rate", 2e6 / 60),
}
NOTEBOOK_S, SLIDER_S, BROWSER_S = 10.0, 0.040, 0.150


def verdict(name, t, rate, ratio):
    for prefix, (kind, bound) in TARGETS.items():
        if name.startswith(prefix):
            value = {"ratio": ratio, "rate": rate, "time": t}[kind]
            ok = value >= bound if kind == "rate" else value <= bound
            label = {"ratio": f"<= {bound:g}x", "rate": f">= {bound / 1e6:g} M/s",
                     "time": f"<= {bound * 1e3:g} ms"}[kind]
            return f"{label}: {'met' if ok else 'MISSED'}"
    return ""


def mark(seconds, bound):
    return f"{seconds * 1e3:.0f}" + ("" if seconds <= bound else " (MISSED)")


def load_cases(only=None):
    """``(group, cases)`` per benchmark file, and lesson 09's scoring; with ``only``, only the groups its name's
    first word (before any ":") names."""
    group = only.split(":")[0].strip() if only else None
    for path in sorted((ROOT / "benchmarks").glob("bench_*.py")):
        if group and group not in path.stem:
            continue
        spec = importlib.util.spec_from_file_location(path.stem, path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        yield path.stem, list(mod.cases())
    if not group or group in "scoring":
        yield "scoring", list(scoring_cases())


def ahrs_madgwick(gyr, acc, mag, fs):
    """The ``ahrs`` package's Madgwick filter (9D), for its run time beside the course's (its frame is its own)."""
    from ahrs.filters import Madgwick

    return Madgwick(gyr=gyr, acc=acc, mag=mag, frequency=fs, gain=0.12).Q


def ahrs_mahony(gyr, acc, mag, fs):
    """The ``ahrs`` package's Mahony filter (9D), timed as :func:`ahrs_madgwick`."""
    from ahrs.filters import Mahony

    return Mahony(gyr=gyr, acc=acc, mag=mag, frequency=fs, k_P=0.74, k_I=0.0012).Q


def scoring_cases():
    """Lesson 09: filters run and scored on the BROAD trials at hand (``../shared/reference-data/broad``, else the
    user's cache), the trials in two worker processes (``imu_lab.scoring.run``), as a TAGP search runs them."""
    from imu_lab import scoring
    from imu_lab.recordings import datasets

    shared = ROOT.parent / "shared" / "reference-data" / "broad"
    paths = sorted(shared.glob("[0-9][0-9]_*.mat")) or [datasets.broad_path(k) for k in scoring.cached_trials()]
    if not paths:
        print("(scoring rows left out: no BROAD trial in ../shared or in the cache; python course.py fetch-broad)")
        return
    n = sum(len(scoring.from_broad(p).gyr) for p in paths)
    for label, entry in (("course's complementary (tau 5 s)", scoring.Entry("complementary")),
                         ("vqf VQF (C++)", scoring.Entry("vqf")),
                         ("imu_lab madgwick (beta 0.12)", scoring.Entry("madgwick", params=[{"beta": 0.12}])),
                         ("ahrs Madgwick (beta 0.12; time only)", scoring.Entry("ahrs", function=ahrs_madgwick)),
                         ("ahrs Mahony (Kp 0.74; time only)", scoring.Entry("ahrs", function=ahrs_mahony))):
        yield (f"scoring: BROAD, {label}, {len(paths)} trials on 2 processes",
               lambda e=entry: scoring.run(paths, [e], workers=2), n)


def time_case(run, repeat):
    run()  # warm-up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


# Appended to a notebook after it has run: moves every slider of every interactive figure
# MOVES times in the kernel (each move runs the callback: compute and draw the PNG) and
# prints the median seconds per slider as JSON.
SLIDER_PROBE = """
import json as _json, statistics as _st, time as _time
_probe_t0 = _time.perf_counter()
import ipywidgets as _w
from ipywidgets.widgets.widget import _instances as _inst
_res = []
for _i, _box in enumerate([w for w in list(_inst.values()) if isinstance(w, _w.interactive)]):
    for _s in _box.kwargs_widgets:
        if not hasattr(_s, "step"):
            continue
        _v0, _times = _s.value, []
        for _k in range({moves}):
            _t = _time.perf_counter()
            _s.value = _v0 + _s.step if _k % 2 == 0 else _v0
            _times.append(_time.perf_counter() - _t)
        _res.append({{"widget": _i, "slider": _s.description, "median_s": _st.median(_times)}})
import sys as _sys
_pkg = getattr(_sys.modules.get("imu_lab"), "__file__", None)
print("SLIDERS" + _json.dumps({{"sliders": _res, "probe_s": _time.perf_counter() - _probe_t0, "package": _pkg}}))
"""


def time_notebooks(moves=20, root=ROOT):
    """Run each notebook of ``root``/notebooks with the package of ``root``; yield (name, seconds, sliders)."""
    import os

    import nbformat

    from imu_lab.notebook_client import notebook_client

    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep))
    for path in sorted((root / "notebooks").glob("*.ipynb")):
        nb = nbformat.read(path, as_version=4)
        nb.cells.append(nbformat.v4.new_code_cell(SLIDER_PROBE.format(moves=moves)))
        client = notebook_client(nb, timeout=300, cwd=path.parent)
        t0 = time.perf_counter()
        client.execute(env=env)
        total = time.perf_counter() - t0
        text = "".join(o.get("text", "") for o in nb.cells[-1].outputs if o.get("output_type") == "stream")
        probe = json.loads(text.split("SLIDERS", 1)[1])
        if probe["package"] and not Path(probe["package"]).resolve().is_relative_to(root.resolve()):
            raise RuntimeError(f"{path.name} imported imu_lab from {probe['package']}, not from {root}")
        # the notebook's own run time, kernel start included, without the probe cell
        yield path.name, total - probe["probe_s"], probe["sliders"]


@contextmanager
def revision(rev):
    """The tracked files of git revision ``rev`` in a temporary folder (``git archive``; the checkout is untouched)."""
    tmp = Path(tempfile.mkdtemp(prefix="imu-lab-before-"))
    try:
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", rev], check=True,
                                 capture_output=True).stdout
        with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
            tar.extractall(tmp, filter="data")
        yield tmp
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def browser_latency(presses=10):
    """Key press to new image in JupyterLab in Chromium, median over ``presses`` per slider."""
    from tools import browser

    if browser.find_chromium() is None:
        print("\n(browser latency not measured: " + browser.INSTALL_HINT + ")")
        return []
    out = []
    notebooks = sorted((ROOT / "notebooks").glob("*.ipynb"))
    with browser.jupyterlab(notebooks) as (base, token), browser.chromium() as ctx:
        for nb in notebooks:
            res = browser.run_notebook(ctx, base, token, nb.name, presses=presses)
            out += [{"notebook": nb.name, **s} for s in res["sliders"]]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--no-notebooks", action="store_true")
    ap.add_argument("--no-browser", action="store_true")
    ap.add_argument("--no-steps", action="store_true", help="skip the package steps")
    ap.add_argument("--only", metavar="TEXT", help="run only the steps whose name contains TEXT, e.g. scoring")
    ap.add_argument("--before", metavar="REV", help="also time the sliders of git revision REV, e.g. 1cc6ff6")
    ap.add_argument("--json", type=Path, default=ROOT / "bench-results" / "benchmark.json")
    args = ap.parse_args()
    result = {"python": sys.version.split()[0], "machine": platform.machine(), "steps": [], "notebooks": []}
    print("| step | samples | median time (ms) | samples/s | vs. baseline | target |")
    print("|---|---:|---:|---:|---:|---|")
    for _group, cases in ([] if args.no_steps else load_cases(args.only)):
        base = None
        for name, run, n in cases:
            if args.only and args.only not in name:
                continue
            t = time_case(run, args.repeat)
            base = base or t
            rate = n / t
            row = {"name": name, "samples": n, "median_s": t, "samples_per_s": rate, "ratio": t / base}
            result["steps"].append(row)
            row["target"] = verdict(name, t, rate, t / base)
            print(f"| {name} | {n:,} | {t * 1e3:.1f} | {rate / 1e6:.2f} M | {t / base:.2f}x | {row['target']} |",
                  flush=True)
    if not args.no_notebooks:
        print(f"\n| notebook | run time (s), target {NOTEBOOK_S:g} | sliders | "
              f"slider compute+redraw, median of 20 moves (ms), target {SLIDER_S * 1e3:g} |")
        print("|---|---:|---:|---|")
        total = 0.0
        for name, t, sliders in time_notebooks():
            total += t
            result["notebooks"].append({"name": name, "seconds": t, "sliders": sliders})
            lat = ", ".join(mark(s["median_s"], SLIDER_S) for s in sliders) or "-"
            over = "" if t <= NOTEBOOK_S else " (MISSED)"
            print(f"| {name} | {t:.1f}{over} | {len(sliders)} | {lat} |", flush=True)
        print(f"| **all notebooks** | **{total:.1f}** | | |")
    if args.before and not args.no_notebooks:
        with revision(args.before) as old:
            before = {name: sliders for name, _, sliders in time_notebooks(root=old)}
        result["before"] = {"revision": args.before, "sliders": before}
        print(f"\n| notebook | slider | compute+redraw before ({args.before}), ms | after, ms | "
              f"target {SLIDER_S * 1e3:g} ms |\n|---|---|---:|---:|---|")
        for nb in result["notebooks"]:
            old_by = {(s["widget"], s["slider"]): s["median_s"] for s in before.get(nb["name"], [])}
            for s in nb["sliders"]:
                b = old_by.get((s["widget"], s["slider"]))
                was = f"{b * 1e3:.0f}" if b is not None else "-"
                ok = "met" if s["median_s"] <= SLIDER_S else "MISSED"
                print(f"| {nb['name']} | {s['slider']} | {was} | {s['median_s'] * 1e3:.0f} | {ok} |", flush=True)
    if not args.no_browser:
        lat = browser_latency()
        result["browser"] = lat
        if lat:
            print(f"\n| notebook | key press to new image in the browser, median of 10 per slider (ms), "
                  f"target {BROWSER_S * 1e3:g} |\n|---|---|")
            by_nb = {}
            for s in lat:
                by_nb.setdefault(s["notebook"], []).append(mark(s["median_s"], BROWSER_S))
            for nb, marks in by_nb.items():
                print(f"| {nb} | {', '.join(marks)} |")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=2))
    print(f"\nwritten: {args.json}")


if __name__ == "__main__":
    main()
