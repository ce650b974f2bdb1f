
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from helpers import fibonacci_sphere
from scipy.optimize import least_squares

import imu_lab
from imu_lab import IMULabError, coverage, evaluate
from imu_lab import magnetometer as mg
from imu_lab.lessons import lesson05
from imu_lab.recordings import timing
from imu_lab.recordings.simulate import BERLIN, ICM20948, hold_indices, sphere_coverage
from imu_lab.rotations import euler_to_matrix, quat_to_euler

SPEC = ICM20948.mag  # the distortion the course recording was made with (simulate_course defaults)
F = BERLIN.total_uT
S_TRUE = np.linalg.inv(SPEC.D)  # the correction that undoes it: m_cal = S (m_raw - h)
# D is general (D = R P, R a rotation of about 2 deg): a fit of |m| alone can only find the symmetric S with S D a
# rotation, S = (D D^T)^(-1/2) = R P^-1 R^T; it leaves the field turned by R (sensor_errors.polar_parts).
_w, _V = np.linalg.eigh(SPEC.D @ SPEC.D.T)
S_REACHABLE = _V @ np.diag(_w**-0.5) @ _V.T


@pytest.fixture(scope="module")
def sweep(rec):
    """The figure-8 calibration sweep: (segment, distinct indices, distinct raw readings)."""
    f8 = rec.segment("figure8")
    idx, _, m = evaluate.distinct_samples(f8)
    return f8, idx, m


@pytest.fixture(scope="module")
def hemisphere(sweep):
    """The sweep's readings whose true body field points to +z only: one half of the sphere."""
    f8, idx, m = sweep
    return m[f8.extras["true_mag"][idx, 2] > 0]


# --- the data -------------------------------------------------------------------------
@pytest.mark.parametrize("fs, rate", [(200.0, 100.0), (250.0, 100.0), (100.0, 100.0), (400.0, 30.0)])
def test_distinct_indices_are_the_simulators_read_instants(fs, rate):
    n = 1000
    t = np.arange(n) / fs
    np.testing.assert_array_equal(timing.distinct_indices(t, rate), np.unique(hold_indices(n, fs, rate)))


def test_recording_holds_each_reading_twice_and_distinct_samples_drop_the_copies(sweep):
    f8, idx, m = sweep
    assert f8.mag_rate == 100.0 and len(f8.t) == 8001
    assert len(idx) == 4001
    held = np.setdiff1d(np.arange(len(f8.t)), idx)
    np.testing.assert_array_equal(f8.mag[held], f8.mag[held - 1])  # the copies repeat the reading before
    # a few true readings repeat the one before (quantised to 0.15 uT), so the read instants come from the
    # clock, not from spotting changes: 3 of 4000 here
    same = np.all(np.diff(m, axis=0) == 0, axis=1)
    assert 0 < same.sum() < 10


def test_recording_is_the_simulators_distortion_of_the_true_field(sweep):
    f8, idx, m = sweep
    resid = m - (f8.extras["true_mag"][idx] @ SPEC.D.T + SPEC.h)
    # what is left is the sensor noise (0.4 uT) and the 0.15 uT quantisation
    assert 0.35 < resid.std() < 0.45
    assert abs(resid.mean()) < 0.05


# --- the ellipsoid fit ----------------------------------------------------------------
def test_ellipsoid_fit_is_exact_on_a_noise_free_ellipsoid():
    R = euler_to_matrix(0.4, -0.7, 1.1)
    D = R @ np.diag([1.35, 0.9, 1.1]) @ R.T  # symmetric, axes 1.5 : 1 apart, turned
    h = np.array([-31.0, 12.5, 44.0])
    m = mg.distort(fibonacci_sphere(400, F), h, D)
    cal = mg.calibrate_ellipsoid(m, field_uT=F)
    np.testing.assert_allclose(cal.h, h, atol=1e-8)
    np.testing.assert_allclose(cal.S, np.linalg.inv(D), atol=1e-10)
    np.testing.assert_allclose(np.linalg.norm(cal.apply(m), axis=1), F, rtol=1e-10)
    # with no stated field the scale is the radius of the sphere of equal volume
    free = mg.calibrate_ellipsoid(m)
    np.testing.assert_allclose(free.S, np.linalg.det(D) ** (1 / 3) * np.linalg.inv(D), rtol=1e-9)


def test_ellipsoid_fit_agrees_with_a_geometric_least_squares_fit(sweep):
    _, _, m = sweep
    cal = mg.calibrate_ellipsoid(m, field_uT=F)

    def residual(p):
        S = np.array([[p[3], p[4], p[5]], [p[4], p[6], p[7]], [p[5], p[7], p[8]]])
        return np.linalg.norm((m - p[:3]) @ S.T, axis=1) - F

    p0 = np.r_[m.mean(axis=0), 1, 0, 0, 1, 0, 1]
    sol = least_squares(residual, p0)
    S_geo = np.array([[sol.x[3], sol.x[4], sol.x[5]], [sol.x[4], sol.x[6], sol.x[7]], [sol.x[5], sol.x[7], sol.x[8]]])
    assert np.linalg.norm(cal.h - sol.x[:3]) < 0.05  # uT
    assert coverage.soft_iron_error(cal.S, S_geo) < 2e-3


def test_ellipsoid_fit_recovers_the_course_distortion(sweep):
    _, _, m = sweep
    cal = mg.calibrate_ellipsoid(m, field_uT=F)
    assert coverage.offset_error(cal.h, SPEC.h, F) < 0.01
    assert coverage.soft_iron_error(cal.S, S_REACHABLE) < 0.005  # all that |m| can tell
    # but not D^-1: the rotation R of the soft iron (2 deg, 3.4 % of S) is out of any ellipsoid fit's reach
    assert 0.02 < coverage.soft_iron_error(cal.S, S_TRUE) < 0.04
    assert cal.n_rejected == 0 and cal.n_samples == 4001
    # after calibration |m| varies only by the noise, 0.4 uT of 50 (0.8 %); raw it varies by tens of percent
    assert coverage.magnitude_spread(cal.apply(m)) < 0.012
    assert coverage.magnitude_spread(m) > 0.2


def test_dip_angle_is_constant_after_calibration(sweep):
    f8, idx, m = sweep
    phi, theta, _ = quat_to_euler(f8.ref_quat[idx])
    cal = mg.calibrate_ellipsoid(m, field_uT=F)
    dip = coverage.dip_angle(cal.apply(m), phi, theta)
    assert np.degrees(dip.mean()) == pytest.approx(BERLIN.dip_deg, abs=0.2)
    # the soft iron's rotation R, which the fit leaves, tilts the calibrated field by up to 2 deg as the body turns:
    # the dip spreads by over 1 deg; with the exact S = D^-1 the spread is the noise's
    assert 1.0 < np.degrees(coverage.dip_spread(cal.apply(m), phi, theta)) < 2.0
    exact = mg.apply_calibration(m, mg.Calibration(h=SPEC.h, S=S_TRUE, method="exact"))
    assert np.degrees(coverage.dip_spread(exact, phi, theta)) < 1.0
    hard_only = mg.apply_calibration(m, mg.Calibration(h=SPEC.h, S=np.eye(3), method="true h only"))
    assert np.degrees(coverage.dip_spread(hard_only, phi, theta)) > 2.0
    assert np.degrees(coverage.dip_spread(m, phi, theta)) > 20.0


# --- min/max ----------------------------------------------------------------------------
def test_minmax_recovers_the_offset_with_good_coverage(sweep):
    _, _, m = sweep
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", coverage.CoverageWarning)  # the sweep misses +y by 29 deg: min/max warns
        cal = mg.calibrate_minmax(m, field_uT=F)
    assert coverage.offset_error(cal.h, SPEC.h, F) < 0.05
    # on readings that reach all six axis directions it does better still
    rng = np.random.default_rng(5)
    full = mg.distort(fibonacci_sphere(4000, F), SPEC.h, SPEC.D) + rng.normal(0, SPEC.noise_std, (4000, 3))
    assert coverage.offset_error(mg.calibrate_minmax(full).h, SPEC.h, F) < 0.02


def test_course_soft_iron_formula_on_an_axis_aligned_ellipsoid():
    semi = np.array([40.0, 50.0, 60.0])
    h = np.array([5.0, -7.0, 9.0])
    m = mg.distort(fibonacci_sphere(2000), h, np.diag(semi))
    np.testing.assert_allclose(mg.hard_iron_minmax(m), h, atol=0.05)
    cal = mg.calibrate_minmax(m, check="off")
    peak = np.abs(m - cal.h).max(axis=0)
    r = np.sqrt(np.sum(peak**2))
    np.testing.assert_allclose(np.diag(cal.S), r / peak)
    assert r == pytest.approx(np.sqrt(np.sum(semi**2)), rel=1e-3)
    # the course's r makes the sphere about sqrt(3) times the field; field_uT scales it to the field
    np.testing.assert_allclose(np.linalg.norm(cal.apply(m), axis=1), r, rtol=2e-3)
    scaled = mg.calibrate_minmax(m, field_uT=F, check="off")
    np.testing.assert_allclose(np.linalg.norm(scaled.apply(m), axis=1), F, rtol=2e-3)


def test_minmax_cannot_undo_a_turned_soft_iron_but_the_fit_can(sweep):
    _, _, m = sweep
    mm = mg.calibrate_minmax(m, field_uT=F, check="off")
    el = mg.calibrate_ellipsoid(m, field_uT=F)
    assert coverage.soft_iron_error(mm.S, S_TRUE) > 0.03  # the off-diagonal terms are out of its reach
    assert coverage.magnitude_spread(mm.apply(m)) > 3 * coverage.magnitude_spread(el.apply(m))


def test_one_outlier_ruins_minmax_but_not_the_fit(sweep):
    _, _, m = sweep
    bad = m.copy()
    bad[1234] = SPEC.h + [150.0, 0.0, 0.0]  # one glitch, 150 uT off on x
    mm = mg.calibrate_minmax(bad, field_uT=F, check="off")
    assert coverage.offset_error(mm.h, SPEC.h, F) > 0.5
    el = mg.calibrate_ellipsoid(bad, field_uT=F)
    assert el.n_rejected == 1
    assert coverage.offset_error(el.h, SPEC.h, F) < 0.01
    assert coverage.soft_iron_error(el.S, S_REACHABLE) < 0.005
    plain = mg.calibrate_ellipsoid(bad, field_uT=F, reject_outliers=False)
    assert coverage.soft_iron_error(plain.S, S_REACHABLE) > 3 * coverage.soft_iron_error(el.S, S_REACHABLE)


def test_poor_coverage_ruins_minmax_more_than_the_fit(hemisphere):
    with pytest.warns(coverage.CoverageWarning, match=r"cover 49% .*-z by 90 deg"):
        mm = mg.calibrate_minmax(hemisphere, field_uT=F)
    assert coverage.offset_error(mm.h, SPEC.h, F) > 0.3
    el = mg.calibrate_ellipsoid(hemisphere, field_uT=F)  # 49 % is enough for a fit: no warning
    assert coverage.offset_error(el.h, SPEC.h, F) < 0.02
    assert coverage.soft_iron_error(el.S, S_REACHABLE) < 0.02


# --- coverage -----------------------------------------------------------------------------
def test_coverage_of_the_full_sphere_and_of_one_hemisphere():
    full = coverage.coverage(fibonacci_sphere(5000, F) + SPEC.h)
    assert full.fraction == 1.0 and full.missing == ()
    np.testing.assert_allclose(full.center, SPEC.h, atol=1e-9)
    assert max(full.pole_gap_deg.values()) < 2.0
    u = fibonacci_sphere(5000, F)
    half = coverage.coverage(u[u[:, 2] > 0] + SPEC.h)
    assert 0.5 < half.fraction < 0.6  # the equator's band of bins is half in
    assert half.regions["+z"] == 1.0 and half.regions["-z"] == 0.0
    assert "-z" in half.missing and "+z" not in half.missing
    assert half.pole_gap_deg["-z"] > 89.0
    np.testing.assert_allclose(half.center, SPEC.h, atol=1e-6)  # the sphere fit finds the centre from one side


def test_coverage_agrees_with_the_simulators_binning(sweep):
    f8, idx, m = sweep
    true_dirs = f8.extras["true_mag"][idx]
    assert coverage.coverage(true_dirs, center=np.zeros(3)).fraction == pytest.approx(sphere_coverage(true_dirs))
    assert coverage.coverage(m).fraction == pytest.approx(0.91, abs=0.01)


def test_coverage_check_warns_raises_or_stays_quiet(hemisphere):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        coverage.check_coverage(hemisphere, "ellipsoid")  # good enough for a fit
        coverage.check_coverage(hemisphere, "minmax", action="off")
    with pytest.raises(IMULabError, match="min/max"):
        coverage.check_coverage(hemisphere, "minmax", action="raise")
    assert coverage.coverage_problem(coverage.coverage(fibonacci_sphere(5000, F)), "minmax") == ""


def test_a_level_turn_is_too_little_for_either_method(rec):
    # a level turn: the readings draw one circle, on one plane
    _, _, ring = evaluate.distinct_samples(rec.between(69.0, 78.0))
    cov = coverage.coverage(ring)
    assert cov.fraction < 0.2 and cov.thickness < 0.05
    with pytest.raises(IMULabError, match=r"cover 17% .*close to one plane"):
        mg.calibrate_ellipsoid(ring, field_uT=F)
    # min/max warns about the coverage and refuses to scale z, along which the circle hardly varies (issue 16:
    # it scaled z by 13, read from 2 uT of wobble)
    with pytest.warns(coverage.CoverageWarning, match="min/max needs readings near all six axis directions"):
        with pytest.raises(IMULabError, match=r"hardly vary along axis z: they reach 1\.8 uT"):
            mg.calibrate_minmax(ring)


def test_a_circle_of_readings_is_refused_by_the_fit():
    a = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    ring = np.column_stack([18.7 * np.cos(a), 18.7 * np.sin(a), np.full(a.size, -46.4)]) + SPEC.h
    with pytest.raises(IMULabError, match="close to one plane"):
        mg.calibrate_ellipsoid(ring, field_uT=F)


# --- input and helpers ----------------------------------------------------------------------
def test_bad_input_is_refused_with_a_hint():
    with pytest.raises(IMULabError, match="transposed"):
        mg.hard_iron_minmax(np.zeros((3, 50)))
    m = fibonacci_sphere(100)
    m[7, 1] = np.nan
    with pytest.raises(IMULabError, match="NaN"):
        mg.calibrate_ellipsoid(m)
    with pytest.raises(IMULabError, match="at least 10"):
        mg.fit_ellipsoid(fibonacci_sphere(9))
    with pytest.raises(IMULabError, match="action"):
        coverage.check_coverage(fibonacci_sphere(100), "minmax", action="loud")


def test_apply_undoes_distort():
    D = np.array([[1.1, 0.05, 0.0], [0.05, 0.95, -0.02], [0.0, -0.02, 1.0]])
    h = np.array([1.0, 2.0, 3.0])
    m = fibonacci_sphere(50, F)
    cal = mg.Calibration(h=h, S=np.linalg.inv(D), method="exact")
    np.testing.assert_allclose(cal.apply(mg.distort(m, h, D)), m, atol=1e-12)
    np.testing.assert_allclose(mg.apply_calibration(mg.distort(m[0], h, D), cal), m[0], atol=1e-12)


def test_distortion_demo_defaults():
    d = lesson05.distortion_demo()
    np.testing.assert_allclose(d["calibration"].h, d["h"], atol=1e-9)  # no shear: the circles reach every pole
    assert d["spread_minmax"] < 1e-3 < d["spread_raw"]
    sheared = lesson05.distortion_demo(shear_xy=0.2)
    assert sheared["spread_minmax"] > 0.05  # per-axis scaling cannot undo a shear


def test_a_sensor_that_was_not_turned_is_refused_not_counted_as_covered(rec):
    # at rest the readings are the noise around one point; seen from their own centre they point every way
    _, _, still = evaluate.distinct_samples(rec.segment("rest"))
    cov = coverage.coverage(still)
    assert cov.spread_uT < 1.0 and cov.fraction > 0.9  # the binning alone would call it covered
    assert "hardly change" in cov.summary() and "%" not in cov.summary()
    for calibrate in (mg.calibrate_minmax, mg.calibrate_ellipsoid):
        with pytest.raises(IMULabError, match=r"hardly change .*not turned. Is this the rest segment"):
            calibrate(still, field_uT=F)
    assert coverage.coverage(fibonacci_sphere(2000, 25.0)).spread_uT > 5.0  # the weakest Earth field, swept


@pytest.mark.parametrize(
    ("make", "shown", "fix"),
    [
        (lambda f8, idx, m: f8.gyr[idx], r"mean \|m\| is 1\.68", r"gyro data \(rad/s\).*pass the magnetometer channel"),
        (lambda f8, idx, m: f8.acc[idx], r"mean \|m\| is 9\.8[01]?,", r"accelerometer data in m/s\^2.*not rec\.acc"),
        (lambda f8, idx, m: m / 100, r"mean \|m\| is 0\.676", r"gauss .*multiply by 100"),
        (lambda f8, idx, m: m * 1000, r"mean \|m\| is 6\.76e\+04", r"nanotesla .*divide by 1000"),
    ],
    ids=["gyro", "accelerometer", "gauss", "nT"],
)
def test_readings_in_another_unit_or_from_another_sensor_warn(sweep, make, shown, fix):
    f8, idx, m = sweep
    x = make(f8, idx, m)
    for calibrate in (mg.calibrate_ellipsoid, mg.calibrate_minmax):
        with pytest.warns(imu_lab.UnitWarning, match=rf"does not look like a magnetometer in uT: its {shown}.*"
                                                      rf"It looks like {fix}.*ignore imu_lab\.validate\.UnitWarning"):
            calibrate(x, check="off")


def test_readings_in_uT_do_not_warn_even_with_a_large_hard_iron(sweep):
    m = sweep[2]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for x in (m, m + [300.0, 0.0, 0.0]):  # mean |m| about 300 uT, but a sphere of radius 51 uT: hard iron
            mg.calibrate_ellipsoid(x, F, check="off")
            mg.calibrate_minmax(x, check="off")


def test_dip_angle_in_degrees_warns_and_names_the_fix(sweep):
    f8, idx, m = sweep
    cal = mg.calibrate_ellipsoid(m, F, check="off")
    phi, theta, _ = quat_to_euler(f8.ref_quat[idx])
    with pytest.warns(imu_lab.UnitWarning) as caught:
        wrong = coverage.dip_angle(cal.apply(m), np.degrees(phi), np.degrees(theta))
    for name in ("phi", "theta"):
        assert any(re.search(rf"{name} looks like degrees, not rad: \|{name}\| reaches .*more than 2 pi rad "
                             rf"\(a full turn\).*pass np\.radians\({name}\)", str(w.message)) for w in caught)
        assert all(w.filename == __file__ for w in caught)  # the warning points at the caller's line
    assert abs(np.degrees(wrong.mean()) - 68.0) > 30  # what it would silently have given
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        right = coverage.dip_angle(cal.apply(m), phi, theta)
    assert np.degrees(right.mean()) == pytest.approx(BERLIN.dip_deg, abs=0.5)


def test_circle_shapes_of_the_slider_questions():
    d = lesson05.distortion_demo(hx=40.0, hy=-10.0, scale_x=1.3, scale_y=1.0)
    raw, cal = lesson05.circle_shapes(d["raw"]), lesson05.circle_shapes(d["minmax"])
    # scale x stretches the two curves that have an x axis, along x only; h moves them, the y-z one along y only
    assert np.allclose(raw["x-y"]["centre"], [40, -10]) and np.allclose(raw["x-y"]["half_width"], [65, 50], atol=0.01)
    assert np.allclose(raw["z-x"]["centre"], [0, 40]) and np.allclose(raw["z-x"]["half_width"], [50, 65], atol=0.01)
    assert np.allclose(raw["y-z"]["centre"], [-10, 0]) and np.allclose(raw["y-z"]["half_width"], [50, 50], atol=0.01)
    for s in cal.values():  # min/max undoes an axis-aligned distortion: circles of 50 uT about the origin
        assert np.allclose(s["centre"], 0, atol=1e-9) and np.allclose(s["half_width"], 50, atol=0.01)
    with pytest.raises(IMULabError, match=r"circles must have shape \(3, n, 3\)"):
        lesson05.circle_shapes(np.zeros((10, 3)))


@pytest.mark.parametrize("axes", [(0.45, 1.0, 1.0), (0.3, 1.0, 1.0), (0.2, 1.0, 3.0)])
def test_the_ellipsoid_fit_is_exact_beyond_an_axis_ratio_of_two(axes):
    # Li & Griffiths' constraint alone guarantees an ellipsoid only when the short axis is at least half the
    # long one; beyond it, it returns a wrong one (11 % error in S for 0.45, 42 % for 0.3). The fit must not.
    rng = np.random.default_rng(3)
    u = rng.normal(size=(2000, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    D, h = np.diag(axes), np.array([10.0, -20.0, 5.0])
    m = 50.0 * u @ D.T + h
    cal = mg.calibrate_ellipsoid(m, field_uT=50.0, check="off")
    assert coverage.soft_iron_error(cal.S, np.linalg.inv(D)) < 1e-9
    np.testing.assert_allclose(cal.h, h, atol=1e-9)
    assert coverage.magnitude_spread(cal.apply(m)) < 1e-12


def test_the_ellipsoid_fit_recovers_any_positive_definite_soft_iron():
    rng = np.random.default_rng(4)
    u = rng.normal(size=(500, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    worst = 0.0
    for _ in range(200):
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        D = Q @ np.diag(rng.uniform(0.5, 1.5, 3)) @ Q.T
        cal = mg.calibrate_ellipsoid(50.0 * u @ D.T + rng.normal(size=3) * 20, field_uT=50.0, check="off")
        worst = max(worst, coverage.soft_iron_error(cal.S, np.linalg.inv(D)))
    assert worst < 1e-9


BROAD = Path(__file__).resolve().parents[2] / "shared" / "reference-data" / "broad"


def _broad_sweep(name):
    path = BROAD / f"{name}.mat"
    if not path.exists():
        pytest.skip(f"the BROAD trial {name} is not in ../shared/reference-data/broad (only CI and the developers "
                    "have it)")
    rec = imu_lab.recordings.read_broad_mat(path)
    idx = timing.distinct_indices(rec.t, rec.mag_rate)
    return rec.t[idx], rec.mag[idx]


def test_a_magnet_attached_for_a_while_is_named_with_its_time_spans():
    # BROAD trial 33: a magnet rides 2 cm from the IMU during part of the motion (a second hard iron)
    t, m = _broad_sweep("33_disturbed_attached_magnet_2cm")
    with pytest.warns(coverage.DisturbanceWarning, match=r"do not fit one calibration: in 4\d\.\d-9\d\.\d s"):
        cal = mg.calibrate_ellipsoid(m, t=t)
    assert cal.disturbed and 38.0 < cal.disturbed[0][0] < 45.0 and 95.0 < cal.disturbed[-1][1] < 101.0
    assert all(off < -0.1 or off > 0.1 for _, _, off in cal.disturbed)
    calm = (t < 38.0) | (t > 130.0)  # before the magnet comes and after it has gone (|m| by 10 s bins)
    # the undisturbed readings are round again, as round as on the undisturbed trial 02 (1.7 %)
    assert coverage.magnitude_spread(cal.apply(m[calm])) < 0.025
    with pytest.warns(coverage.DisturbanceWarning, match=r"lie off the fitted ellipsoid and were dropped: more than "
                                                         r"one distortion.*Pass t="):
        mg.calibrate_ellipsoid(m)  # without times the dropped share is said, not hidden


def test_an_undisturbed_trial_has_no_disturbed_span():
    t, m = _broad_sweep("02_undisturbed_slow_rotation_B")
    with warnings.catch_warnings():
        warnings.simplefilter("error", coverage.DisturbanceWarning)
        cal = mg.calibrate_ellipsoid(m, t=t)
    assert cal.disturbed == () and cal.n_rejected < 0.01 * len(m)


# --------------------------------------------------------------------------------------
# Lesson 05's exercise: the course's min/max, checked on fresh random sweeps
# --------------------------------------------------------------------------------------
def _typical_wrong_answers():
    def half_range(m):  # (max - min) / 2: the radius, not the centre
        h = (m.max(axis=0) - m.min(axis=0)) / 2
        p = np.abs(m - h).max(axis=0)
        return h, np.sqrt(np.sum(p**2)) / p

    def inverted(m):  # max|m_iH| / r: the distortion, not its correction
        h = (m.max(axis=0) + m.min(axis=0)) / 2
        p = np.abs(m - h).max(axis=0)
        return h, p / np.sqrt(np.sum(p**2))

    def raw_peaks(m):  # the peaks of the raw readings, before the hard iron is taken off
        h = (m.max(axis=0) + m.min(axis=0)) / 2
        p = np.abs(m).max(axis=0)
        return h, np.sqrt(np.sum(p**2)) / p

    def mean_radius(m):  # r the mean of the three peaks
        h = (m.max(axis=0) + m.min(axis=0)) / 2
        p = np.abs(m - h).max(axis=0)
        return h, p.mean() / p

    return half_range, inverted, raw_peaks, mean_radius


@pytest.mark.parametrize("seed", range(40))
def test_fresh_sweeps_reach_every_axis_extreme_and_the_reference_passes(seed, capsys):
    rng = np.random.default_rng(seed)
    sweeps = lesson05.fresh_sweeps(rng=rng)
    assert len(sweeps) == 6 and len({len(m) for m in sweeps}) > 1  # sizes differ from sweep to sweep
    for m, h, half in lesson05.fresh_sweeps(rng=np.random.default_rng(seed), truth=True):
        # every axis's extremes are reached: h +/- the half-width along each axis, to the noise
        np.testing.assert_allclose(m.max(axis=0), h + half, atol=1.5)
        np.testing.assert_allclose(m.min(axis=0), h - half, atol=1.5)
    imu_lab.check_function("my_minmax", lesson05.course_minmax, lesson05.course_minmax, sweeps, tol=1e-6)
    assert capsys.readouterr().out == "[my_minmax] correct: all 6 tests agree to within 1e-06\n"


@pytest.mark.parametrize("seed", range(40))
def test_typical_wrong_minmax_answers_fail_on_fresh_sweeps(seed, capsys):
    sweeps = lesson05.fresh_sweeps(rng=np.random.default_rng(1000 + seed))
    for wrong in _typical_wrong_answers():
        imu_lab.check_function("my_minmax", wrong, lesson05.course_minmax, sweeps, tol=1e-6)
        assert "not yet" in capsys.readouterr().out, wrong.__name__


def test_fresh_sweeps_are_new_at_every_call():
    a, b = lesson05.fresh_sweeps(), lesson05.fresh_sweeps()
    assert not any(x.shape == y.shape and np.allclose(x, y) for x, y in zip(a, b, strict=True))


def test_course_minmax_is_the_package_calibration():
    m = lesson05.fresh_sweeps(1, rng=np.random.default_rng(3))[0]
    h, s = lesson05.course_minmax(m)
    cal = mg.calibrate_minmax(m, check="off")
    np.testing.assert_array_equal(h, cal.h)
    np.testing.assert_array_equal(np.diag(s), cal.S)


def test_against_wmm_names_the_simulators_field_and_the_model(rec, capsys):
    from imu_lab import lessons

    r, part = lessons.choose(rec, verbose=False)
    f8 = r.segment(part.sweep)
    _, t, m = evaluate.distinct_samples(f8)
    check = lesson05.check_sweep(t, m, r, verbose=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = mg.calibrate_ellipsoid(m, t=t, check="off")
    capsys.readouterr()
    lesson05.against_wmm(r, part, check, fit, m, 52.51, 13.33, "TU Berlin")
    out = capsys.readouterr().out
    assert "WMM-2025 at 52.51 deg N, 13.33 deg E" in out and "the simulator's setting" in out
    assert "dip at rest" in out and "median |m| over the sweep" in out
    assert "steel" not in out and "((" not in out and "))" not in out  # a simulation has no building
    sw = lesson05.Sweep(f8, np.arange(len(t)), t, m, check)  # the notebook's form: the sweep as one object
    lesson05.against_wmm(r, part, sw, fit, 52.51, 13.33, "TU Berlin")
    assert capsys.readouterr().out == out


def test_the_sweep_is_one_call_for_the_samples_and_their_check(rec, capsys):
    from imu_lab import lessons

    r, part = lessons.choose(rec, verbose=False)
    sw = lesson05.the_sweep(r, part)  # one object (a named tuple: it still unpacks)
    assert isinstance(sw, lesson05.Sweep)
    sweep, idx, t, m, check = sw
    assert sw.m is m and sw.t is t and sw.check is check and sw.segment is sweep
    i2, t2, m2 = evaluate.distinct_samples(r.segment(part.sweep))
    np.testing.assert_array_equal(idx, i2)
    np.testing.assert_array_equal(m, m2)
    assert check.sweep and "A calibration sweep" in capsys.readouterr().out
    assert lesson05.place_label(BERLIN) == "set near the WMM's values for Berlin"
