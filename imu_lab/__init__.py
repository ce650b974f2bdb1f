"""imu-lab: how an inertial measurement unit tells a body's attitude.

One small module per estimator step; read any of them from a notebook with
``imu_lab.tilt??``. The conventions every module follows are in
:mod:`imu_lab.conventions`.
"""

from pathlib import Path

from . import (
    conventions,
    coverage,
    drift,
    evaluate,
    filters,
    frequency,
    fusion,
    gyro,
    heading,
    lessons,
    magnetometer,
    noise,
    recordings,
    rotations,
    tilt,
    units,
)
from .conventions import G, deg, rad, wrap_angle
from .lessons.selfcheck import check, check_function
from .recordings import Recording, load_broad, load_csv, load_mat, load_phyphox, load_recording, load_sensorlogger
from .tilt import course_form_error, gravity_in_body, tilt_course, tilt_exact
from .validate import IMULabError, UnitWarning

__version__ = "0.1.0"

#: The folder of the shipped recordings (``data/`` in the checkout).
DATA_DIR = Path(__file__).resolve().parent.parent / "data"
COURSE_RECORDING = DATA_DIR / "sim_course.npz"


def course_recording() -> Recording:
    """The course's default recording (simulated; see ``data/README.md``)."""
    if not COURSE_RECORDING.exists():
        raise IMULabError(
            f"the course recording {COURSE_RECORDING} is missing; regenerate it from the course folder with "
            "`python -m imu_lab.recordings simulate --seed 1 --out data/sim_course.npz` (in the course's environment)"
        )
    return load_recording(COURSE_RECORDING)

__all__ = [
    "load_broad",
    "load_csv",
    "load_mat",
    "load_phyphox",
    "load_sensorlogger",
    "DATA_DIR",
    "G",
    "IMULabError",
    "Recording",
    "UnitWarning",
    "check",
    "check_function",
    "course_recording",
    "conventions",
    "coverage",
    "drift",
    "evaluate",
    "frequency",
    "course_form_error",
    "deg",
    "filters",
    "fusion",
    "gravity_in_body",
    "gyro",
    "heading",
    "lessons",
    "load_recording",
    "magnetometer",
    "noise",
    "rad",
    "rotations",
    "recordings",
    "units",
    "tilt",
    "tilt_course",
    "tilt_exact",
    "wrap_angle",
]
