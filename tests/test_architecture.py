"""The package's layers (README, "Architecture"): what may import what, and no import circles.

Read from the source with ``ast``, so a function-level import counts as much as one at the top.
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "imu_lab"

CORE = {"imu_lab.validate", "imu_lab.units", "imu_lab.conventions", "imu_lab.rotations"}
ESTIMATORS = {f"imu_lab.{m}" for m in (
    "tilt", "gyro", "drift", "noise", "filters", "frequency", "magnetometer", "coverage", "heading", "fusion",
    "complementary", "attitude_filters", "kalman", "earth_field")}


def _module(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _layer(mod: str) -> str:
    if mod in CORE:
        return "core"
    if mod in ESTIMATORS:
        return "estimators"
    if mod.startswith("imu_lab.recordings"):
        return "recordings"
    # estimators run on recordings, and scored
    if mod in ("imu_lab.evaluate", "imu_lab.broad", "imu_lab.scoring", "imu_lab.temperature"):
        return "evaluate"
    if mod.startswith("imu_lab.lessons"):
        return "lessons"
    return "package"


#: Which layers each layer may import from (besides itself).
ALLOWED = {
    "core": {"core"},
    "estimators": {"core", "estimators"},
    "recordings": {"core", "recordings"},
    "evaluate": {"core", "estimators", "recordings", "evaluate"},  # scoring applies broad's metric
    "lessons": {"core", "estimators", "recordings", "evaluate", "lessons"},
    "package": {"core", "estimators", "recordings", "evaluate", "lessons"},
}

MODULES = {_module(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _imports(path: Path) -> set[str]:
    """The imu_lab modules that ``path`` imports, anywhere in the file."""
    me = _module(path)
    base = me if path.name == "__init__.py" else me.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                parts = base.split(".")
                parts = parts[: len(parts) - (node.level - 1)]
                mod = ".".join(parts + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            for alias in node.names:
                sub = f"{mod}.{alias.name}"
                out.add(sub if sub in MODULES else mod)
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
    return {m for m in out if m in MODULES and m != me}


GRAPH = {m: _imports(p) for m, p in MODULES.items()}


@pytest.mark.parametrize("mod", sorted(GRAPH))
def test_each_module_imports_only_from_the_layers_below(mod):
    layer = _layer(mod)
    bad = sorted(d for d in GRAPH[mod] if _layer(d) not in ALLOWED[layer] and not d.startswith(mod + "."))
    assert not bad, f"{mod} ({layer}) imports {bad}; a {layer} module may import only from {sorted(ALLOWED[layer])}"


def test_no_import_circles():
    state: dict[str, int] = {}
    circles = []

    def visit(m, path):
        state[m] = 1
        for d in sorted(GRAPH[m]):
            if d.startswith(m + "."):  # a package's __init__ importing its own submodules is not a circle
                continue
            if state.get(d) == 1:
                circles.append(path[path.index(d):] + [d] if d in path else path + [d])
            elif not state.get(d):
                visit(d, path + [d])
        state[m] = 2

    for m in sorted(GRAPH):
        if not state.get(m):
            visit(m, [m])
    assert not circles, f"import circles: {circles}"


@pytest.mark.parametrize("mod", sorted(m for m in GRAPH if _layer(m) in ("core", "estimators")))
def test_estimator_modules_are_mathematics(mod):
    """No figures, sliders or recordings in an estimator module: arrays in, arrays out."""
    tree = ast.parse(MODULES[mod].read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and not node.level:
            names.add((node.module or "").split(".")[0])
    shown = sorted(names & {"matplotlib", "ipywidgets", "IPython"})
    assert not shown, f"{mod} imports {shown}: figures and sliders belong in imu_lab.lessons"


@pytest.mark.parametrize("mod", sorted(m for m in GRAPH if _layer(m) == "estimators"))
def test_estimator_modules_read_in_one_sitting(mod):
    n = len(MODULES[mod].read_text(encoding="utf-8").splitlines())
    assert n <= 400, f"{mod} has {n} lines; an estimator module is meant to be read in one sitting (at most 400)"
