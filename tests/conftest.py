"""Fixtures shared by the unit tests: the shipped (simulated) course recording and its calibration."""

import pytest

import imu_lab
from imu_lab import evaluate
from imu_lab import magnetometer as mg
from imu_lab.recordings.simulate import BERLIN


@pytest.fixture(scope="module")
def rec():
    """The course's simulated session (data/sim_course.npz)."""
    return imu_lab.course_recording()


@pytest.fixture(scope="module")
def cal(rec):
    """The ellipsoid-fit calibration of its figure-8 sweep, scaled to the simulated field."""
    _, _, m = evaluate.distinct_samples(rec.segment("figure8"))
    return mg.calibrate_ellipsoid(m, field_uT=BERLIN.total_uT)
