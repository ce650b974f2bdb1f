"""Recordings and where they come from.

Every source becomes one :class:`~imu_lab.recordings.recording.Recording` (time in s,
accelerometer m/s^2, gyroscope rad/s, magnetometer uT, in the course's frames), so every
lesson takes any of them:

==================  ============================================================
module              what it holds
==================  ============================================================
``recording``       the ``Recording`` shape and the course's ``.npz`` file format
``phyphox``         phyphox phone exports (zip or folder), and writing that format
``files``           generic CSV and MATLAB files, with a column map and units
``sensorlogger``    Sensor Logger phone exports (zip or folder), and writing that format
``frames``          axis maps, reference frames (NWU, ENU, NED), the gravity and gyro-unit checks
``datasets``        the BROAD benchmark: download, hash check, ``.mat`` reader
``simulate``        the course's digital twin (a simulated ICM-20948)
``sensor_errors``   the twin's board errors: scale factor, cross-axis, g-sensitivity, temperature drift,
                    asymmetric soft iron (each with its datasheet or literature figure)
``tables``          reading delimited text (separators, decimal commas, encodings)
``timing``          time lines, resampling, sample rates and segments
``live``            live data from a phone running phyphox (its remote interface, over Wi-Fi)
``fake_phone``      a fake phyphox server replaying a recording (demos without a phone, tests)
==================  ============================================================

Units and their checks are in :mod:`imu_lab.units`. Nothing here imports an estimator:
recordings are data, the estimators are mathematics on arrays.
"""

from .datasets import load_broad, read_broad_mat
from .files import load_csv, load_mat
from .live import PhyphoxLive
from .phyphox import load_phyphox
from .recording import Recording, load_recording
from .sensorlogger import load_sensorlogger

__all__ = ["PhyphoxLive", "Recording", "load_broad", "load_csv", "load_mat", "load_phyphox", "load_recording",
           "load_sensorlogger", "read_broad_mat"]
