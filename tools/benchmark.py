"""The course's benchmark: throughput of each estimator step and each notebook's run time.

    .venv/bin/python tools/benchmark.py                 # everything
    .venv/bin/python tools/benchmark.py --no-notebooks  # package steps only

Each case in ``benchmarks/bench_*.py`` (a ``cases()`` generator of ``(name, run, n_samples)``)
runs ``--repeat`` times; the table shows the median time and samples per second, and the
ratio to the first case of its file (its baseline). Notebooks are executed once each in a
fresh kernel (kernel start included). Results go to stdout as a Markdown table and to
``--json`` (default ``bench-results/benchmark.json``, outside ``data/``).
"""

import argparse
import importlib.util
import json
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def load_cases():
    for path in sorted((ROOT / "benchmarks").glob("bench_*.py")):
        spec = importlib.util.spec_from_file_location(path.stem, path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        yield path.stem, list(mod.cases())


def time_case(run, repeat):
    run()  # warm-up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def time_notebooks():
    import nbformat
    from nbclient import NotebookClient

    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        nb = nbformat.read(path, as_version=4)
        t0 = time.perf_counter()
        resources = {"metadata": {"path": str(path.parent)}}
        client = NotebookClient(nb, timeout=300, kernel_name="python3", resources=resources)
        client.execute()
        yield path.name, time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--no-notebooks", action="store_true")
    ap.add_argument("--json", type=Path, default=ROOT / "bench-results" / "benchmark.json")
    args = ap.parse_args()
    result = {"python": sys.version.split()[0], "machine": platform.machine(), "steps": [], "notebooks": []}
    print("| step | samples | median time (ms) | samples/s | vs. baseline |")
    print("|---|---:|---:|---:|---:|")
    for _group, cases in load_cases():
        base = None
        for name, run, n in cases:
            t = time_case(run, args.repeat)
            base = base or t
            rate = n / t
            row = {"name": name, "samples": n, "median_s": t, "samples_per_s": rate, "ratio": t / base}
            result["steps"].append(row)
            print(f"| {name} | {n:,} | {t * 1e3:.1f} | {rate / 1e6:.1f} M | {t / base:.2f}x |", flush=True)
    if not args.no_notebooks:
        print("\n| notebook | run time (s) |\n|---|---:|")
        total = 0.0
        for name, t in time_notebooks():
            total += t
            result["notebooks"].append({"name": name, "seconds": t})
            print(f"| {name} | {t:.1f} |", flush=True)
        print(f"| **all notebooks** | **{total:.1f}** |")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=2))
    print(f"\nwritten: {args.json}")


if __name__ == "__main__":
    main()
