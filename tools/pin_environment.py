"""Write environment.txt from the `pip freeze` of tested environments, one per Python.

Each tested environment is made from the same top-level list (see README,
"Updating the pinned environment"); newer Pythons get newer releases of a few
packages (numpy 2.3+ needs Python 3.11), so a pin that differs between them gets
a python_version marker:

    python tools/pin_environment.py 3.10=freeze-310.txt 3.11=freeze-311.txt > environment.txt
"""

import sys


def read(path):
    pins = {}
    for line in open(path, encoding="utf-8"):
        line = line.strip()
        if "==" in line and not line.startswith(("#", "-e")):
            name, ver = line.split("==", 1)
            pins[name.lower().replace("_", "-")] = (name, ver)
    return pins


def main(args):
    envs = sorted(((tuple(map(int, v.split("."))), read(p)) for v, p in (a.split("=", 1) for a in args)))
    names = sorted(set().union(*(pins for _, pins in envs)))
    print("# The exact versions the course was tested with. Written by tools/pin_environment.py;")
    tested = ", ".join(".".join(map(str, v)) for v, _ in envs)
    print(f"# tested on Python {tested} (newer Pythons take the last set).")
    for key in names:
        got = [pins.get(key) for _, pins in envs]
        if all(g == got[0] for g in got):
            print(f"{got[0][0]}=={got[0][1]}")
            continue
        for i, ((ver, _), g) in enumerate(zip(envs, got, strict=True)):
            if g is None:
                continue
            lo = f'python_version >= "{ver[0]}.{ver[1]}"' if i > 0 else ""
            hi = f'python_version < "{envs[i + 1][0][0]}.{envs[i + 1][0][1]}"' if i + 1 < len(envs) else ""
            marker = " and ".join(m for m in (lo, hi) if m)
            print(f"{g[0]}=={g[1]}" + (f"; {marker}" if marker else ""))


if __name__ == "__main__":
    main(sys.argv[1:])
