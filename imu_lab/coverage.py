"""Judging a magnetometer calibration: coverage of the sphere, the spread of |m|, the dip (lesson 05).

The calibrations of :mod:`imu_lab.magnetometer` need readings from every direction, and a calibration is judged by how
round it makes them.

Coverage and quality
--------------------
:func:`coverage` counts how many near-equal-area direction bins on the sphere the readings reach (seen from the centre
of a sphere fitted to them) and names the regions they miss; the calibrations of :mod:`imu_lab.magnetometer` warn
(:class:`CoverageWarning`) or refuse (:class:`~imu_lab.validate.IMULabError`) when it is too poor for their method
(:data:`COVERAGE_LIMITS`). Success is measured by :func:`magnitude_spread`, the relative spread ``std|m_cal| /
mean|m_cal|`` (0 for a perfect calibration, apart from noise), and, when roll and pitch are known, by the spread of
the dip angle (:func:`dip_angle`): the field's angle below the horizon is the same in every attitude.

Units: uT in, uT out; angles in rad. The calibrations warn (:class:`~imu_lab.validate.UnitWarning`) when the mean
``|m|`` is outside about 10 to 200 uT (:data:`PLAUSIBLE_UT`), naming the unit or the sensor the readings look like
(gauss, m/s^2 from the accelerometer, rad/s from the gyro); :func:`dip_angle` warns when an angle beyond 2 pi looks
like degrees.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import median_filter

from .rotations import Rx, Ry
from .validate import IMULabError, UnitWarning, finite, numbers, per_reading, positive, radians, vectors

#: Coverage limits per method: below ``warn`` a warning, below ``raise`` an error.
#: ``pole_gap_deg``: min/max also warns when any of the six axis directions is farther
#: than this from every reading (its max or min is then read short). ``thickness``: the
#: fit refuses readings flatter than this (:attr:`Coverage.thickness`): points near one
#: plane, such as a turn about one axis, lie on many ellipsoids.
COVERAGE_LIMITS = {
    "minmax": {"warn": 0.50, "raise": 0.05, "pole_gap_deg": 20.0},
    "ellipsoid": {"warn": 0.40, "raise": 0.10, "thickness": 0.10},
}


#: uT: readings that spread less than this along every direction come from a sensor that was not turned.
MIN_SPREAD_UT = 5.0


_POLES = {"+x": (1, 0, 0), "-x": (-1, 0, 0), "+y": (0, 1, 0), "-y": (0, -1, 0), "+z": (0, 0, 1), "-z": (0, 0, -1)}


class CoverageWarning(UserWarning):
    """The calibration readings cover too little of the sphere for the chosen method."""


class DisturbanceWarning(UserWarning):
    """The readings do not fit one calibration: the field around the sensor changed while it recorded."""


@dataclass(frozen=True, eq=False)
class Coverage:
    """How much of the sphere of directions a set of readings reaches.

    ``fraction`` of the ``n_bins`` direction bins hit (0..1); ``bin_deg`` their size; ``regions``: for each face of
    the cube around the sphere (+x, -x, +y, -y, +z, -z: the directions closest to that axis) the fraction of its bins
    hit; ``pole_gap_deg``: for each of the six axis directions the angle to the nearest reading; ``missing``: the
    faces with fewer than half their bins hit; ``center`` (uT): the point the directions are seen from; ``thickness``:
    the smallest over the largest standard deviation of the readings along their principal axes (about 1 for a full
    sphere, 0.5 for a hemisphere, near 0 for readings on one plane); ``spread_uT``: the largest of those standard
    deviations (a sweep of the Earth's field, 25 to 65 uT, spreads over tens of uT; a sensor that was not turned, over
    its noise). Below :data:`MIN_SPREAD_UT` the directions mean nothing: they are the noise seen from its own centre.
    """

    fraction: float
    n_bins: int
    bin_deg: float
    regions: dict
    pole_gap_deg: dict
    missing: tuple
    center: np.ndarray
    thickness: float
    spread_uT: float

    def summary(self) -> str:
        """One line: the fraction covered and the regions missed."""
        if self.spread_uT < MIN_SPREAD_UT:
            return (f"the readings hardly change (spread {self.spread_uT:.2g} uT): the sensor was not turned, "
                    "so they cover no directions")
        miss = ", ".join(self.missing) if self.missing else "none"
        return (f"{100 * self.fraction:.0f}% of {self.n_bins} direction bins ({self.bin_deg:g} deg) covered; "
                f"regions missing: {miss}")


# --------------------------------------------------------------------------------------
# Coverage
# --------------------------------------------------------------------------------------
def sphere_fit(m) -> tuple[np.ndarray, float]:
    """Centre (3,) and radius of the least-squares sphere ``|m - c|^2 = r^2`` (linear in c and r^2 - |c|^2)."""
    a = _mag(m, min_rows=4)
    design = np.column_stack([2 * a, np.ones(a.shape[0])])
    sol, *_ = np.linalg.lstsq(design, np.sum(a * a, axis=1), rcond=None)
    return sol[:3], float(np.sqrt(max(sol[3] + sol[:3] @ sol[:3], 0.0)))


def _bins(bin_deg: float):
    n_bands = max(1, round(180.0 / bin_deg))
    centres = (np.arange(n_bands) + 0.5) * np.pi / n_bands
    n_az = np.maximum(1, np.round(360.0 * np.sin(centres) / bin_deg)).astype(int)
    return n_bands, n_az, np.concatenate([[0], np.cumsum(n_az)])


def _bin_of(u: np.ndarray, bin_deg: float) -> np.ndarray:
    n_bands, n_az, start = _bins(bin_deg)
    colat = np.arccos(np.clip(u[:, 2], -1.0, 1.0))
    az = np.mod(np.arctan2(u[:, 1], u[:, 0]), 2 * np.pi)
    band = np.minimum((colat / np.pi * n_bands).astype(int), n_bands - 1)
    cell = (az / (2 * np.pi) * n_az[band]).astype(int) % n_az[band]
    return start[band] + cell


def _bin_centres(bin_deg: float) -> np.ndarray:
    n_bands, n_az, _ = _bins(bin_deg)
    out = []
    for b in range(n_bands):
        colat = (b + 0.5) * np.pi / n_bands
        az = (np.arange(n_az[b]) + 0.5) * 2 * np.pi / n_az[b]
        out.append(np.column_stack([np.sin(colat) * np.cos(az), np.sin(colat) * np.sin(az),
                                    np.full(az.size, np.cos(colat))]))
    return np.vstack(out)


def _face(u: np.ndarray) -> np.ndarray:
    k = np.argmax(np.abs(u), axis=1)
    pos = u[np.arange(u.shape[0]), k] > 0
    return 2 * k + np.where(pos, 0, 1)  # 0:+x 1:-x 2:+y 3:-y 4:+z 5:-z


def coverage(m, center=None, bin_deg: float = 20.0) -> Coverage:
    """How much of the sphere of directions the readings ``m`` (N, 3) reach, seen from ``center``.

    ``center`` (uT, 3,): the point to look from; None uses the centre of the least-squares sphere through the readings
    (:func:`sphere_fit`), which stays near the hard iron even when the readings cover one side only. The sphere is cut
    into bands of ``bin_deg`` colatitude, each band into about ``360 sin(colatitude) / bin_deg`` azimuth bins (near-
    equal area; ``bin_deg`` from 1 to 90); the fraction of bins hit is returned with the regions missed (see
    :class:`Coverage`).
    """
    a = _mag(m, min_rows=4, what="coverage")
    bin_deg = positive(bin_deg, "bin_deg", "deg")
    if bin_deg > 90:
        raise IMULabError(f"bin_deg must be at most 90 deg (bins narrower than a quarter turn); got {bin_deg:g}")
    if bin_deg < 1:
        raise IMULabError(f"bin_deg must be at least 1 deg; got {bin_deg:g}. The sphere holds about 41,000 / "
                          f"bin_deg^2 bins ({41253 / bin_deg**2:.3g} here, each held in memory), and a sweep of a few "
                          "thousand readings cannot fill more than a few thousand: the default 20 deg suits it")
    c = sphere_fit(a)[0] if center is None else finite(numbers(center, "center"), "center")
    v = a - c
    n = np.linalg.norm(v, axis=1)
    u = v[n > 0] / n[n > 0, None]
    if u.shape[0] == 0:
        raise IMULabError("every reading is the same point (all zero?), so they show no direction: "
                          "is the magnetometer switched on and the right channel loaded?")
    centres = _bin_centres(bin_deg)
    hit = np.zeros(centres.shape[0], dtype=bool)
    hit[np.unique(_bin_of(u, bin_deg))] = True
    face = _face(centres)
    names = list(_POLES)
    regions = {nm: float(hit[face == i].mean()) for i, nm in enumerate(names)}
    gaps = {nm: float(np.degrees(np.arccos(np.clip((u @ np.array(p, float)).max(), -1.0, 1.0))))
            for nm, p in _POLES.items()}
    missing = tuple(nm for nm in names if regions[nm] < 0.5)
    sv = np.linalg.svd(a - a.mean(axis=0), compute_uv=False)
    return Coverage(fraction=float(hit.mean()), n_bins=int(hit.size), bin_deg=float(bin_deg), regions=regions,
                    pole_gap_deg=gaps, missing=missing, center=c, thickness=float(sv[-1] / sv[0]) if sv[0] else 0.0,
                    spread_uT=float(sv[0] / np.sqrt(a.shape[0])))


def coverage_problem(cov: Coverage, method: str) -> str:
    """Why ``cov`` is too poor for ``method`` ("minmax" or "ellipsoid"), or "" when it is good enough.

    The text names the coverage, the limit (:data:`COVERAGE_LIMITS`), the regions missed and what to do;
    :func:`check_coverage` warns or raises with it.
    """
    if method not in COVERAGE_LIMITS:
        raise IMULabError(f"method must be one of {sorted(COVERAGE_LIMITS)}; got {method!r}")
    lim = COVERAGE_LIMITS[method]
    label = {"minmax": "min/max", "ellipsoid": "ellipsoid fit"}[method]
    if cov.spread_uT < MIN_SPREAD_UT:
        return (f"magnetometer calibration ({label}): the readings hardly change (they spread over "
                f"{cov.spread_uT:.2g} uT, where a sweep of the Earth's field spreads over tens of uT): the sensor was "
                "not turned. Is this the rest segment? Calibrate on the figure-8 sweep (turn the sensor every way)")
    problems = []
    if cov.fraction < lim["warn"]:
        problems.append(f"below the {100 * lim['warn']:.0f}% this method needs")
    if cov.thickness < lim.get("thickness", 0.0):
        problems.append(f"they lie close to one plane (thickness {cov.thickness:.2f}), as in a turn about one axis, "
                        "and many ellipsoids pass through them")
    if "pole_gap_deg" in lim:
        far = [f"{nm} by {g:.0f} deg" for nm, g in cov.pole_gap_deg.items() if g > lim["pole_gap_deg"]]
        if far:
            problems.append("min/max needs readings near all six axis directions; they miss " + ", ".join(far))
    if not problems:
        return ""
    return (f"magnetometer calibration ({label}): the readings cover {100 * cov.fraction:.0f}% of the sphere of "
            f"directions ({cov.bin_deg:g}-deg bins), " + "; ".join(problems)
            + f"; regions missing: {', '.join(cov.missing) or 'none'}. Record a figure-8 sweep while turning "
            "about the vertical so that the sensor points every way"
            + ("" if method == "ellipsoid" else ", or use calibrate_ellipsoid"))


def check_coverage(m, method: str, center=None, action: str = "warn", bin_deg: float = 20.0) -> Coverage:
    """Measure :func:`coverage` and act on it when it is too poor for ``method`` ("minmax" or "ellipsoid").

    ``action``: "warn" issues a :class:`CoverageWarning` below the method's ``warn`` limit (:data:`COVERAGE_LIMITS`;
    for min/max also when an axis direction is missed) and raises IMULabError below its ``raise`` limit; "raise"
    raises in both cases; "off" only measures. Returns the :class:`Coverage`.
    """
    if method not in COVERAGE_LIMITS:
        raise IMULabError(f"method must be one of {sorted(COVERAGE_LIMITS)}; got {method!r}")
    if action not in ("warn", "raise", "off"):
        raise IMULabError(f"action must be 'warn', 'raise' or 'off'; got {action!r}")
    cov = coverage(m, center, bin_deg)
    msg = coverage_problem(cov, method) if action != "off" else ""
    if not msg:
        return cov
    lim = COVERAGE_LIMITS[method]
    hopeless = cov.fraction < lim["raise"] or cov.thickness < lim.get("thickness", 0.0) or cov.spread_uT < MIN_SPREAD_UT
    if action == "raise" or hopeless:
        raise IMULabError(msg)
    warnings.warn(msg, CoverageWarning, stacklevel=3)
    return cov


# --------------------------------------------------------------------------------------
# Quality
# --------------------------------------------------------------------------------------
def magnitude_spread(m) -> float:
    """Relative spread of the field magnitude, ``std|m| / mean|m|`` (0 means every reading has one length)."""
    a = _mag(m, min_rows=2)
    r = np.linalg.norm(a, axis=1)
    if r.mean() == 0:
        raise IMULabError("all readings are zero; the spread of |m| is undefined")
    return float(r.std() / r.mean())


def dip_angle(m_cal, phi, theta) -> np.ndarray:
    """The field's dip below the horizon (rad), from calibrated readings and the known roll and pitch.

    The readings are turned into the horizon frame, ``m_H = Ry(theta) Rx(phi) m_cal`` (z up), and ``dip = atan2(-m_Hz,
    sqrt(m_Hx^2 + m_Hy^2))``: positive when the field points down (the northern hemisphere). A good calibration gives
    the same dip in every attitude. ``phi``, ``theta`` (rad) of shape () or (N,); an angle beyond 2 pi (more than a
    turn) looks like degrees and gives a :class:`~imu_lab.validate.UnitWarning`.
    """
    a, single = vectors(m_cal, "m_cal")
    phi, theta = per_reading(None if single else a.shape[0], phi=phi, theta=theta)
    radians(phi, "phi")
    radians(theta, "theta")
    R = Ry(theta) @ Rx(phi)
    mh = np.einsum("...ij,...j->...i", R, a[0] if single else a)
    dip = np.arctan2(-mh[..., 2], np.hypot(mh[..., 0], mh[..., 1]))
    return float(dip) if np.ndim(dip) == 0 else dip


def dip_spread(m_cal, phi, theta) -> float:
    """Standard deviation (rad) of :func:`dip_angle` over the readings."""
    return float(np.std(dip_angle(m_cal, phi, theta)))


def soft_iron_error(S_est, S_true) -> float:
    """Relative error of a soft-iron correction, ``||S_est - S_true||_F / ||S_true||_F``."""
    S_est, S_true = np.asarray(S_est, float), np.asarray(S_true, float)
    return float(np.linalg.norm(S_est - S_true) / np.linalg.norm(S_true))


def offset_error(h_est, h_true, field_uT: float) -> float:
    """Hard-iron error as a fraction of the field magnitude, ``|h_est - h_true| / F``."""
    return float(np.linalg.norm(np.asarray(h_est, float) - np.asarray(h_true, float)) / field_uT)


def _mag(m, name="mag", min_rows=1, what="this") -> np.ndarray:
    a, _ = vectors(m, name)
    finite(a, name)
    if a.shape[0] < min_rows:
        raise IMULabError(f"{what} needs at least {min_rows} readings ({name}, N x 3); got {a.shape[0]}. "
                          "Record a sweep that turns the sensor every way")
    return a


#: uT: the range of a magnetometer's mean |m| (the Earth's 25 to 65 uT, plus a board's hard iron) outside which
#: the calibrations warn that the readings look like another unit or another sensor.
PLAUSIBLE_UT = (10.0, 200.0)


def _likely_unit(mean: float) -> str:
    if 8.0 <= mean <= 12.0:
        return ("accelerometer data in m/s^2 (|a| is about g = 9.81): pass the magnetometer channel, rec.mag, "
                "not rec.acc")
    if 0.15 <= mean <= 1.0:
        return ("gauss (the Earth's field is 0.25 to 0.65 G; 1 G = 100 uT): multiply by 100. Or gyro data in rad/s "
                "or an accelerometer in g: pass rec.mag")
    if mean < PLAUSIBLE_UT[0]:
        return ("gyro data (rad/s) or an accelerometer in g, not a magnetometer in uT: pass the magnetometer "
                "channel, rec.mag")
    if 250.0 <= mean <= 7000.0:
        return "milligauss (1 mG = 0.1 uT): divide by 10"
    if mean >= 2e4:
        return "nanotesla (1 nT = 0.001 uT): divide by 1000"
    return "another unit than uT: convert the readings to uT"


def _unit_check(a: np.ndarray, name: str = "m") -> None:
    """Warn (:class:`~imu_lab.validate.UnitWarning`) when readings do not look like a magnetometer in uT.

    The mean ``|m|`` of a magnetometer in uT lies in :data:`PLAUSIBLE_UT`. Above it, a large
    hard iron is told apart from another unit by the radius of the sphere fitted through the
    readings (the field's own strength), which must be above the range too.
    """
    mean = float(np.mean(np.linalg.norm(a, axis=1)))
    lo, hi = PLAUSIBLE_UT
    if mean == 0 or lo <= mean <= hi or (mean > hi and a.shape[0] >= 4 and sphere_fit(a)[1] <= hi):
        return  # (all zeros are refused later, with their own message)
    warnings.warn(
        f"{name} does not look like a magnetometer in uT: its mean |m| is {mean:.3g}, where the Earth's field is "
        f"25 to 65 uT and a sensor on a board reads about {lo:g} to {hi:g} uT. It looks like {_likely_unit(mean)} "
        "(if these really are uT, ignore imu_lab.validate.UnitWarning)",
        UnitWarning, stacklevel=3,
    )


#: A span is disturbed where the calibrated |m| stays this far (a fraction) from its usual value ...
DISTURBED_FRACTION = 0.10
#: ... for at least this long (s).
DISTURBED_MIN_S = 1.0


def disturbed_spans(t, m_cal, fraction: float = DISTURBED_FRACTION, min_s: float = DISTURBED_MIN_S,
                    ref: float | None = None, also=None) -> list[tuple[float, float, float]]:
    """The time spans in which calibrated readings stop fitting the calibration: ``[(t0, t1, off), ...]``.

    After a calibration every reading's magnitude ``|m_cal|`` is the local field strength, in any attitude. Where it
    stays more than ``fraction`` away from its median for ``min_s`` seconds or longer (a median over 0.25 s smooths
    the noise first), the field around the sensor was not the one calibrated: a magnet or a piece of iron came near,
    or the sensor lay on a desk with a steel frame. ``off`` is the span's median relative departure (``|m_cal| /
    median - 1``). ``t`` (N,) s, increasing; ``m_cal`` (N, 3) uT. ``ref``, if given, is the usual ``|m_cal|`` (uT) in
    place of the median (that of the readings a calibration was fitted to); ``also`` (N,) bool marks readings known to
    be disturbed besides (:func:`field_states`' ``other``).
    """
    a = _mag(m_cal, "m_cal", min_rows=2, what="disturbed_spans")
    t = numbers(t, "t")
    if t.shape != (a.shape[0],) or np.any(np.diff(t) <= 0):
        raise IMULabError(f"t must hold one increasing time (s) per reading: got shape {t.shape} for {a.shape[0]} "
                          "readings")
    r = np.linalg.norm(a, axis=1)
    e = r / (np.median(r) if ref is None else positive(ref, "ref", "uT")) - 1.0
    width = max(1, int(round(0.25 / float(np.median(np.diff(t))))))
    bad = np.abs(median_filter(e, size=width, mode="nearest")) > positive(fraction, "fraction", "of |m|")
    bad |= False if also is None else np.asarray(also, dtype=bool)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], bad.astype(int), [0]])))
    return [(float(t[i0]), float(t[i1 - 1]), float(np.median(e[i0:i1])))
            for i0, i1 in zip(edges[::2], edges[1::2], strict=True) if t[i1 - 1] - t[i0] >= min_s]


def field_states(t, m, anchor=None, window_s: float = 10.0, fraction: float = DISTURBED_FRACTION):
    """``(seed, how, other)``: the readings of one hard iron, where it changed while recording (a magnet rode along).

    A sphere is fitted to ``m`` (N, 3) uT in each ``window_s`` window of ``t`` (N,) s (half overlapping) that turns
    the sensor enough; windows whose centres lie within 2.5 ``fraction`` of the radius saw one state. One state for all:
    ``seed`` is all readings, ``how`` "one". Else ``seed`` holds the state ``anchor`` (raw readings held still in the
    field wanted; by default a steady first 2 s) lies on alone ("anchor"), or the one most windows saw ("most": a
    magnet riding along moves the centre, not the radius, so the readings alone cannot tell which state is the
    sensor's own); ``other``: the readings seen in other states only.
    """
    a, t = np.asarray(m, float), np.asarray(t, float)
    first, fits = a[t < t[0] + 2.0], []
    if anchor is None and len(first) >= 10 and np.linalg.norm(first.std(0)) < 0.05 * np.linalg.norm(first, 1).mean():
        anchor = first
    for t0 in np.arange(t[0], max(t[-1] - window_s / 2, t[0] + 1e-9), window_s / 2):
        s = (t >= t0) & (t < t0 + window_s)
        if s.sum() >= 20:
            c, R = sphere_fit(a[s])
            r = np.linalg.norm(a[s] - c, axis=1)
            if np.std(r) < fraction * R and np.linalg.eigvalsh(np.cov(((a[s] - c) / r[:, None]).T))[0] > 0.02:
                fits.append((s, c, R))
    def same(f, g):
        return bool(np.linalg.norm(f[1] - g[1]) <= 2.5 * fraction * min(f[2], g[2]))  # soft iron moves it a bit
    votes = [sum(same(f, g) for g in fits) for f in fits]
    if not fits or min(votes) == len(fits):
        return np.ones(len(a), dtype=bool), "one", np.zeros(len(a), dtype=bool)
    best, how, r0 = fits[int(np.argmax(votes))], "most", np.median(a if anchor is None else anchor, axis=0)
    near = [f for f in fits if anchor is not None and abs(np.linalg.norm(r0 - f[1]) - f[2]) <= fraction * f[2]]
    if near and all(same(f, near[0]) for f in near):
        best, how = max(near, key=lambda f: sum(same(f, g) for g in fits)), "anchor"
    seed = np.any([f[0] for f in fits if same(f, best)], axis=0)
    return seed, how, np.any([f[0] for f in fits], axis=0) & ~seed


def describe_spans(spans) -> str:
    """Spans as people read them: ``"40.2-52.1 s (-48 %), 61.0-99.8 s (+12 %)"``; more than three in one phrase."""
    if len(spans) > 3:
        offs = [100 * off for _, _, off in spans]
        return (f"{len(spans)} spans between {spans[0][0]:.1f} and {spans[-1][1]:.1f} s ({min(offs):+.0f} to "
                f"{max(offs):+.0f} %)")
    return ", ".join(f"{t0:.1f}-{t1:.1f} s ({100 * off:+.0f} %)" for t0, t1, off in spans)
