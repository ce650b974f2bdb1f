"""Suite-wide rules: how the tests share the two workers, and a guard against empty runs.

Workers: under pytest-xdist's ``--dist loadgroup`` (pyproject.toml) every test file is
one group and runs on one worker, as nbval needs (a notebook's cells share one kernel),
except the browser tests, the longest file, which are split into two groups so that
each worker takes half.

Guard: pytest counts every passed cell of every notebook (nbval) and every unit test; if
either count is zero, for example because the notebooks were not collected, the
run is not a pass. Runs that select tests on purpose (``-k``, a file or node id
on the command line) are exempt.
"""

import pytest

_passed = {"notebook": 0, "unit": 0}
_SPLIT = "tests/test_browser.py"


def pytest_collection_modifyitems(config, items):
    split = 0
    for item in items:
        group = item.nodeid.split("::")[0]
        if group == _SPLIT:
            group, split = f"{group}-{split % 2}", split + 1
        item.add_marker(pytest.mark.xdist_group(group))


def _kind(nodeid: str) -> str:
    return "notebook" if ".ipynb::" in nodeid else "unit"


def pytest_runtest_logreport(report):
    # Runs in the controlling process, also under pytest-xdist.
    if report.when == "call" and report.passed:
        _passed[_kind(report.nodeid)] += 1


def _selective(config) -> bool:
    args = [a for a in config.invocation_params.args if not a.startswith("-")]
    return bool(config.getoption("keyword") or config.getoption("markexpr") or args)


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session, exitstatus):
    if hasattr(session.config, "workerinput") or _selective(session.config):
        return
    missing = [k for k, n in _passed.items() if n == 0]
    if missing and exitstatus == 0:
        reporter = session.config.pluginmanager.get_plugin("terminalreporter")
        msg = (f"imu-lab: no {' and no '.join(missing)} test passed in this run; "
               "the suite counts as failed (were the notebooks collected?)")
        if reporter:
            reporter.write_line(msg, red=True)
        session.exitstatus = 1
