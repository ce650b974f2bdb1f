"""The Earth's magnetic field expected at a place: strength, dip and declination from the WMM.

A magnetometer calibration can be judged without any reference instrument: once calibrated,
the length of the reading should be the strength of the local geomagnetic field, and the angle
of the field below the horizontal (the dip, or inclination) should be the local one. Both are
predicted by the **World Magnetic Model** (NOAA NCEI and the British Geological Survey; the
current model is WMM2025, valid 2025.0-2030.0), evaluated here with the ``ahrs`` package.

The model's figures, in the north-east-down frame of geomagnetism:

* ``X`` north, ``Y`` east, ``Z`` down components, in microtesla (the WMM works in nanotesla);
* ``H = sqrt(X^2 + Y^2)`` horizontal strength, ``F = sqrt(H^2 + Z^2)`` total strength;
* ``I = atan2(Z, H)`` dip, positive when the field points down (the northern hemisphere);
* ``D = atan2(Y, X)`` **declination**, the angle from true (geographic) north to magnetic north,
  positive east. A compass *bearing* b_m (clockwise from magnetic north, as a map reads it) is the
  true bearing ``b_true = b_m + D`` (:func:`true_heading`); the course's *yaw* psi (world frame NWU,
  positive to the left, so psi = -b) is ``psi_true = psi_m - D`` (:func:`true_yaw`).

Indoors, steel in the building changes the field by several microtesla and the dip by degrees:
a reading that differs from the model by that much is not necessarily a bad calibration; the
model's own uncertainty (a fraction of a microtesla and of a degree away from the magnetic poles,
stated in the WMM technical report) is far smaller.

Example::

    f = expected_field(50.78, 6.06)          # Aachen, today
    f.total_uT, f.dip_deg, f.declination_deg  # about 49.2 uT, 66.3 deg, +3.1 deg
"""

from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass

import numpy as np

from .validate import IMULabError


@dataclass(frozen=True)
class EarthField:
    """The geomagnetic field the WMM predicts at one place and date (microtesla and degrees)."""

    north_uT: float
    east_uT: float
    down_uT: float
    total_uT: float
    horizontal_uT: float
    dip_deg: float
    declination_deg: float
    latitude_deg: float
    longitude_deg: float
    date: _dt.date
    model: str

    def __str__(self) -> str:
        return (f"{self.model} at {self.latitude_deg:.2f} deg N, {self.longitude_deg:.2f} deg E on {self.date}: "
                f"|B| = {self.total_uT:.1f} uT, horizontal {self.horizontal_uT:.1f} uT, dip {self.dip_deg:.1f} deg, "
                f"declination {self.declination_deg:+.1f} deg (east of true north)")


def expected_field(latitude_deg: float, longitude_deg: float, height_m: float = 0.0,
                   date: _dt.date | None = None) -> EarthField:
    """The WMM's field at ``latitude_deg`` (north positive), ``longitude_deg`` (east positive),
    ``height_m`` above the WGS-84 ellipsoid, on ``date`` (default today)."""
    for name, v, lim in (("latitude_deg", latitude_deg, 90.0), ("longitude_deg", longitude_deg, 180.0)):
        try:
            v = float(v)
        except (TypeError, ValueError):
            raise IMULabError(f"{name} must be a number of degrees; got {v!r}") from None
        if not np.isfinite(v) or abs(v) > lim:
            raise IMULabError(f"{name} must lie within +/-{lim:g} deg; got {v!r} (west and south are negative)")
    if not -1000.0 <= float(height_m) <= 850e3:
        raise IMULabError(f"height_m is metres above the ellipsoid, -1 km to 850 km for the WMM; got {height_m!r}")
    date = date or _dt.date.today()
    if not isinstance(date, _dt.date):
        raise IMULabError(f"date must be a datetime.date; got {date!r}")
    if not _dt.date(2025, 1, 1) <= date < _dt.date(2030, 1, 1):
        raise IMULabError(f"the WMM2025 model holds from 2025 to 2029; {date} lies outside it")
    from ahrs.utils import WMM

    w = WMM(date)  # then the field explicitly: ahrs 0.4 computes none at a latitude or longitude of exactly 0
    w.magnetic_field(float(latitude_deg), float(longitude_deg), float(height_m) / 1000.0, date=date)
    return EarthField(north_uT=w.X / 1000, east_uT=w.Y / 1000, down_uT=w.Z / 1000, total_uT=w.F / 1000,
                      horizontal_uT=w.H / 1000, dip_deg=float(w.I), declination_deg=float(w.D),
                      latitude_deg=float(latitude_deg), longitude_deg=float(longitude_deg), date=date,
                      model=str(w.model))


def true_heading(magnetic_bearing, declination_deg: float):
    """Bearing from true north (rad, clockwise, wrapped to (-pi, pi]) from a clockwise bearing from
    magnetic north (rad): b + D. For the course's yaw use :func:`true_yaw`."""
    b = np.asarray(magnetic_bearing, dtype=float) + np.radians(declination_deg)
    return np.angle(np.exp(1j * b))


def true_yaw(magnetic_yaw, declination_deg: float):
    """The course's yaw from true north (rad, NWU: positive to the left, wrapped to (-pi, pi]) from its
    yaw from magnetic north (rad): psi - D (an east declination turns true north to the left of magnetic)."""
    psi = np.asarray(magnetic_yaw, dtype=float) - np.radians(declination_deg)
    return np.angle(np.exp(1j * psi))
