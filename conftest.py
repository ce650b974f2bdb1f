"""Suite-wide rules: how the tests share the two workers, and a guard against empty runs.

Workers: under pytest-xdist's ``--dist loadgroup`` (pyproject.toml) every test file is
one group and runs on one worker, as nbval needs (a notebook's cells share one kernel),
except the browser tests, the longest file, which are split into two groups so that
each worker takes half, and the lessons-on-real-recordings matrix, where every test (one
notebook run in its own kernel) is a group of its own.

Data folder: the tests never write into the user's imu-lab data folder (lesson 09 saves its
results there, a download caches a trial there): ``IMU_LAB_DATA`` points at a fresh temporary
folder for the run, removed at its end; ``IMU_LAB_USER_DATA`` keeps the user's own folder, where
tests may look for BROAD trials the user has already fetched.

Guard: pytest counts every passed cell of every notebook (nbval) and every unit test; if
either count is zero, for example because the notebooks were not collected, the
run is not a pass. Runs that select tests on purpose (``-k``, a file or node id
on the command line) are exempt.
"""

import os
import shutil
import tempfile

import pytest

_passed = {"notebook": 0, "unit": 0}
_SPLIT = "tests/test_browser.py"
_MATRIX = "tests/test_real_recordings.py"


def pytest_configure(config):
    if "IMU_LAB_USER_DATA" not in os.environ:  # the controlling process; the workers inherit both
        from imu_lab.recordings import datasets

        os.environ["IMU_LAB_USER_DATA"] = str(datasets.data_dir())
        os.environ[datasets.ENV_DATA] = config._imu_lab_tmp = tempfile.mkdtemp(prefix="imu-lab-test-data-")


def pytest_unconfigure(config):
    tmp = getattr(config, "_imu_lab_tmp", None)
    if tmp:
        shutil.rmtree(tmp, ignore_errors=True)


def pytest_collection_modifyitems(config, items):
    split = 0
    for item in items:
        group = item.nodeid.split("::")[0]
        if group == _SPLIT:
            group, split = f"{group}-{split % 2}", split + 1
        elif group == _MATRIX:  # one notebook run each: the two workers share them
            group = item.nodeid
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
