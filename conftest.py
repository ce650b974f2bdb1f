"""Suite-wide guard: a run that executed no notebook or no unit test fails.

pytest counts every passed cell of every notebook (nbval) and every unit test; if
either count is zero, for example because the notebooks were not collected, the
run is not a pass. Runs that select tests on purpose (``-k``, a file or node id
on the command line) are exempt.
"""

import pytest

_passed = {"notebook": 0, "unit": 0}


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
