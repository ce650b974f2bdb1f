"""The expected geomagnetic field (imu_lab.earth_field): the WMM's figures, consistent and in range."""

from __future__ import annotations

import datetime as dt

import numpy as np
import pytest

from imu_lab import earth_field
from imu_lab.validate import IMULabError

DAY = dt.date(2026, 6, 1)


PLACES = [(50.78, 6.06), (52.51, 13.33), (-33.9, 18.4), (0.0, -78.5), (0.0, 0.0), (64.1, -21.9)]


@pytest.mark.parametrize(("lat", "lon"), PLACES)
def test_the_figures_are_one_field(lat, lon):
    f = earth_field.expected_field(lat, lon, date=DAY)
    assert f.total_uT == pytest.approx(np.hypot(f.horizontal_uT, f.down_uT), rel=1e-9)
    assert f.horizontal_uT == pytest.approx(np.hypot(f.north_uT, f.east_uT), rel=1e-9)
    assert f.dip_deg == pytest.approx(np.degrees(np.arctan2(f.down_uT, f.horizontal_uT)), abs=1e-6)
    assert f.declination_deg == pytest.approx(np.degrees(np.arctan2(f.east_uT, f.north_uT)), abs=1e-6)
    assert 22.0 < f.total_uT < 67.0  # the geomagnetic field at the surface lies within about 22-67 uT


def test_the_field_dips_down_in_the_north_and_up_in_the_south():
    north, south = (earth_field.expected_field(lat, 15.0, date=DAY) for lat in (55.0, -45.0))
    assert north.dip_deg > 60 and south.dip_deg < -50
    berlin = earth_field.expected_field(52.51, 13.33, date=DAY)
    assert 0.0 < berlin.declination_deg < 10.0 and 45.0 < berlin.total_uT < 55.0
    assert "declination" in str(berlin)


def test_a_true_heading_adds_the_declination_and_wraps():
    psi = earth_field.true_heading(np.radians([179.0, 0.0, -90.0]), 3.0)
    assert np.degrees(psi) == pytest.approx([-178.0, 3.0, -87.0])
    # the course's yaw grows to the left (NWU): facing magnetic north with D = +3 deg is 3 deg right of true north
    assert np.degrees(earth_field.true_yaw(np.radians([0.0, -178.0]), 3.0)) == pytest.approx([-3.0, 179.0])


@pytest.mark.parametrize(("args", "match"), [((95.0, 0.0), "latitude_deg must lie within"),
                                              ((10.0, 200.0), "west and south are negative"),
                                              (("north", 0.0), "must be a number of degrees")])
def test_bad_places_are_named(args, match):
    with pytest.raises(IMULabError, match=match):
        earth_field.expected_field(*args, date=DAY)


def test_a_date_outside_the_model_is_refused():
    with pytest.raises(IMULabError, match="WMM2025 model holds from 2025 to 2029"):
        earth_field.expected_field(50.0, 6.0, date=dt.date(2031, 1, 1))
