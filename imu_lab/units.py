"""Units: what each channel is measured in, converted to the course's and checked.

Every loader returns a :class:`~imu_lab.recordings.recording.Recording` in the course's units
(m/s^2, rad/s, uT, s) with time starting at 0, so any lesson takes it with one changed line.
Units are converted where they are declared, and checked against what a body on Earth
measures, so that a file in the wrong unit stops with a message instead of giving nonsense:

=============  =====================================  ==================================
channel        statistic checked                      plausible range (course units)
=============  =====================================  ==================================
accelerometer  median of |a|                          5 to 20 m/s^2 (g = 9.81 m/s^2)
gyroscope      99th percentile of |w|                 at most 40 rad/s (2000 deg/s = 34.9)
magnetometer   median of |m|                          5 to 300 uT (the Earth: 25 to 65 uT)
time           median sample interval -> rate         1 Hz to 20 kHz
=============  =====================================  ==================================

So |a| near 1 means the file is in g, gyro values in the hundreds mean deg/s, |m| near 0.5
means gauss (1 gauss = 100 uT), and a time column stepping by 10 means milliseconds. With
``units="auto"`` (or one channel set to ``"auto"``) the loader picks the unit that fits and
says so in the provenance; with a declared unit that does not fit, it stops and names the
unit that would. ``check_units=False`` turns the checks off.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from .conventions import G
from .validate import IMULabError, UnitWarning

# --------------------------------------------------------------------------------------
# Units
# --------------------------------------------------------------------------------------
#: Factors to the course's units, by channel; keys are lower case.
UNIT_FACTORS: dict[str, dict[str, float]] = {
    "t": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9},
    "acc": {"m/s^2": 1.0, "g": G, "mg": G / 1000.0},
    "gyr": {"rad/s": 1.0, "deg/s": math.pi / 180.0},
    "mag": {"ut": 1.0, "gauss": 100.0, "mt": 1e3, "mg": 0.1, "nt": 1e-3, "t": 1e6},
}

#: The median |m| (uT) in which ``units="auto"`` takes a magnetometer to be in a unit other than uT:
#: narrower than a factor of 10, so that gauss (x 100 uT) and millitesla (x 1000 uT) cannot both
#: fit. uT itself, and a declared unit, are judged by the wider 5 to 300 uT (a board's hard iron
#: moves |m| a long way).
MAG_AUTO_UT = (15.0, 150.0)


_ALIASES = {
    "acc": {"m/s2": "m/s^2", "m/s**2": "m/s^2", "m s^-2": "m/s^2", "m/s/s": "m/s^2"},
    "gyr": {"dps": "deg/s", "°/s": "deg/s", "degree/s": "deg/s", "deg s^-1": "deg/s", "rad s^-1": "rad/s"},
    "mag": {"µt": "ut", "μt": "ut", "microtesla": "ut", "g": "gauss", "gs": "gauss", "milligauss": "mg", "mgauss": "mg",
            "tesla": "t", "millitesla": "mt"},
    "t": {"sec": "s", "second": "s", "seconds": "s", "µs": "us", "μs": "us"},
}


CHANNEL_NAMES = {"t": "time", "acc": "accelerometer", "gyr": "gyroscope", "mag": "magnetometer"}


COURSE_UNIT = {"t": "s", "acc": "m/s^2", "gyr": "rad/s", "mag": "ut"}


def unit_key(channel: str, unit: str) -> str:
    u = unit.strip().lower().replace("²", "^2").replace(" ", "")
    u = _ALIASES[channel].get(u, u)
    u = _ALIASES[channel].get(unit.strip().lower(), u)
    if u not in UNIT_FACTORS[channel] and u != "auto":
        known = ", ".join(repr(shown(k, channel)) for k in UNIT_FACTORS[channel])
        raise IMULabError(f"unknown {CHANNEL_NAMES[channel]} unit {unit!r}; use one of {known} or 'auto'")
    return u


def shown(unit: str, channel: str = "mag") -> str:
    """A unit key as people write it (the keys are lower case)."""
    if channel != "mag":
        return unit
    return {"ut": "uT", "nt": "nT", "t": "T", "mg": "mG", "mt": "mT"}.get(unit, unit)


def _statistic(channel: str, x: np.ndarray) -> float:
    """The number the unit check looks at, in the file's own unit."""
    with np.errstate(all="ignore"):
        if channel == "t":
            d = np.diff(x)
            d = d[np.isfinite(d) & (d > 0)]
            return float(np.median(d)) if d.size else math.nan
        n = np.linalg.norm(x, axis=1)
        n = n[np.isfinite(n)]
        if n.size == 0:
            return math.nan
        return float(np.percentile(n, 99) if channel == "gyr" else np.median(n))


def _plausible(channel: str, value_course_units: float) -> bool:
    v = value_course_units
    if not math.isfinite(v):
        return False
    if channel == "t":
        return v > 0 and 1.0 <= 1.0 / v <= 20000.0
    if channel == "acc":
        return 5.0 <= v <= 20.0
    if channel == "gyr":
        return v <= 40.0
    return 5.0 <= v <= 300.0


def _describe(channel: str, stat: float, unit: str) -> str:
    u = shown(unit, channel)
    if not math.isfinite(stat):
        return "it has no finite values to judge by" if channel != "t" else "its time column never increases"
    if channel == "t":
        return f"its time column steps by {stat:.3g} {u} (median)"
    if channel == "acc":
        return f"its median |a| is {stat:.3g} {u} (a body on Earth reads about 9.81 m/s^2 = 1 g on average)"
    if channel == "gyr":
        return f"its 99th-percentile |w| is {stat:.3g} {u} (hand motion stays below about 35 rad/s = 2000 deg/s)"
    return f"its median |m| is {stat:.3g} {u} (the Earth's field is 25 to 65 uT = 0.25 to 0.65 gauss)"


#: Hz: a time column that reads slower than this in seconds but 1 kHz or more in milliseconds is milliseconds
#: (a 1 kHz log stamped in ms steps by 1, which as seconds would be 1 Hz, slower than any IMU the lessons use).
IMU_MIN_RATE = 5.0


def _slow_ms(stat_s: float) -> bool:
    """True if a time step ``stat_s`` (read as s) is too slow for an IMU but fits a fast log in milliseconds."""
    return math.isfinite(stat_s) and stat_s > 0 and 1.0 / stat_s < IMU_MIN_RATE and 1000.0 <= 1e3 / stat_s <= 20000.0


def infer_unit(channel: str, x) -> str | None:
    """The first unit (course unit first) in which ``x`` looks like what the sensor measures on Earth.

    For time, a rate an IMU can have (``IMU_MIN_RATE`` Hz or more) comes first: a column stepping by 1 is a
    1 kHz log in milliseconds rather than a 1 Hz log in seconds.
    """
    stat = _statistic(channel, np.asarray(x, dtype=float))
    if channel == "t" and _slow_ms(stat):
        return "ms"
    for unit, factor in UNIT_FACTORS[channel].items():
        v = stat * factor
        if channel == "mag" and unit != "ut" and not MAG_AUTO_UT[0] <= v <= MAG_AUTO_UT[1]:
            continue
        if _plausible(channel, v):
            return unit
    return None


def convert_units(x, channel: str, unit: str = "auto", *, check: bool = True) -> tuple[np.ndarray, str]:
    """``x`` (in ``unit``, or ``"auto"``) in the course's units, and the unit it was taken to be in.

    ``channel`` is ``"t"``, ``"acc"``, ``"gyr"`` or ``"mag"``. With ``check`` a declared unit
    in which the data does not look like what the sensor measures on Earth raises
    :class:`IMULabError` naming the unit that fits (see the module docstring).
    """
    if channel not in UNIT_FACTORS:
        raise IMULabError(f"unknown channel {channel!r}; use one of {', '.join(UNIT_FACTORS)}")
    x = np.asarray(x, dtype=float)
    key = unit_key(channel, unit)
    if key == "auto":
        key = infer_unit(channel, x)
        if key is None:
            if check:
                raise IMULabError(_unit_error(channel, x, None))
            key = COURSE_UNIT[channel]
    elif check:
        stat = _statistic(channel, x)
        if not _plausible(channel, stat * UNIT_FACTORS[channel][key]) or (
                channel == "t" and key == "s" and _slow_ms(stat)):
            raise IMULabError(_unit_error(channel, x, key))
    return x * UNIT_FACTORS[channel][key], key


def _unit_error(channel: str, x: np.ndarray, declared: str | None) -> str:
    stat = _statistic(channel, x)
    fits = infer_unit(channel, x)
    if declared is None:
        head = f"the {CHANNEL_NAMES[channel]} data fits no unit: {_describe(channel, stat, 'file units')}"
    else:
        head = (f"the {CHANNEL_NAMES[channel]} data does not look like {shown(declared, channel)}: "
                f"{_describe(channel, stat, declared)}")
    if channel == "t" and declared == "s" and _slow_ms(stat):
        fix = (f": read as seconds that is {1 / stat:.3g} Hz, slower than any IMU the lessons can use, while as "
               f"milliseconds it is {1e3 / stat:.4g} Hz; the time stamps are milliseconds: declare "
               "units={'t': 'ms'} (or units='auto')")
    elif fits is not None and fits != declared:
        fit_shown = shown(fits, channel)
        fix = (f"; the numbers fit {fit_shown!r}: declare units={{{channel!r}: {fit_shown!r}}} "
               "(or units='auto' to let the loader convert)")
    elif channel == "acc" and math.isfinite(stat) and stat * UNIT_FACTORS["acc"][declared or "m/s^2"] < 5.0:
        fix = ("; if the values are near 0 the file holds acceleration *without* g (linear acceleration): "
               "record the accelerometer with g instead")
    elif channel == "mag" and math.isfinite(stat) and stat * UNIT_FACTORS["mag"][declared or "ut"] > 300.0:
        fix = "; a field this strong is a magnet or a large hard-iron offset near the sensor, or a wrong unit"
    elif channel == "mag" and declared is None:
        fix = (f"; units='auto' recognises a median |m| of 5 to 300 uT in uT, or of {MAG_AUTO_UT[0]:g} to "
               f"{MAG_AUTO_UT[1]:g} uT in gauss, mT, mG, nT or T: declare the unit (units={{'mag': ...}})")
    else:
        fix = ""
    return head + fix + ". If the data really is in the declared unit, pass check_units=False."


def rad_per_s(w: np.ndarray, name: str) -> np.ndarray:
    """Warn (:class:`UnitWarning`) when body rates look like deg/s rather than rad/s.

    The test of the loaders and the recording (:func:`infer_unit`): hand
    motion stays below about 35 rad/s, so a 99th-percentile ``|w|`` above 40 that fits
    deg/s is most likely deg/s. A warning, not an error: these functions also serve
    fast simulated spins, whose numbers are right.
    """
    if w.size == 0 or max(w.max(), -w.min()) * np.sqrt(w.shape[-1] if w.ndim > 1 else 1) <= 40.0:
        return w  # no |w| can exceed 40 rad/s: the common case, without any norm (or |w| array)
    rows = w.reshape(w.shape[0], -1) if w.ndim > 1 else w[:, np.newaxis]
    if infer_unit("gyr", rows) == "deg/s":
        p99 = float(np.percentile(np.linalg.norm(rows, axis=1), 99))
        warnings.warn(
            f"{name} looks like deg/s, not rad/s: its 99th-percentile |w| is {p99:.3g}, and hand motion stays "
            f"below about 35 rad/s (2000 deg/s). Convert with np.radians({name}) first (if the rates really are "
            "this fast, ignore imu_lab.UnitWarning)",
            UnitWarning, stacklevel=3,
        )
    return w
