"""Execute notebooks and store only the outputs of their checked cells.

The course's output policy: a stored notebook keeps the outputs of the cells
marked ``# NBVAL_CHECK_OUTPUT`` (the numbers its text quotes, compared by nbval
on every test run) and nothing else. Run after editing a notebook:

    .venv/bin/python tools/refresh_outputs.py notebooks/01_tilt_from_gravity.ipynb
    .venv/bin/python tools/refresh_outputs.py --strip-only notebooks/*.ipynb
"""

import argparse
import sys
from pathlib import Path

import nbformat

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from imu_lab.notebook_client import notebook_client  # noqa: E402

MARK = "NBVAL_CHECK_OUTPUT"


def apply_policy(nb):
    nb.metadata.pop("widgets", None)  # saved widget state: large, and stale on the next run
    for cell in nb.cells:
        cell.metadata.pop("execution", None)
        if cell.cell_type != "code":
            continue
        if MARK in cell.source:
            cell.outputs = [o for o in cell.outputs if o.output_type in ("stream", "execute_result")]
            for o in cell.outputs:
                if o.output_type == "execute_result":
                    o.data = {k: v for k, v in o.data.items() if k == "text/plain"}
                    o.metadata = {}
        else:
            cell.outputs = []
            cell.execution_count = None
    return nb


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("notebooks", nargs="+", type=Path)
    ap.add_argument("--strip-only", action="store_true", help="apply the policy without executing")
    args = ap.parse_args()
    for path in args.notebooks:
        nb = nbformat.read(path, as_version=4)
        if not args.strip_only:
            notebook_client(nb, timeout=120, cwd=path.parent).execute()
        nbformat.write(apply_policy(nb), path)
        print(f"{path}: {'stripped' if args.strip_only else 'executed and stored checked outputs'}")


if __name__ == "__main__":
    main()
