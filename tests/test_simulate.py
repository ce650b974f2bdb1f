"""The simulator: its noise, biases, distortions and ground truth are what its docstrings say."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.signal import welch

from imu_lab import IMULabError, load_recording
from imu_lab.conventions import G
from imu_lab.recordings import sensor_errors as se
from imu_lab.recordings import simulate as sim
from imu_lab.rotations import quat_angle, quat_from_rotvec, quat_rotate, quat_to_euler

DATA = Path(__file__).resolve().parent.parent / "data" / "sim_course.npz"
SEGMENTS = ["rest", "tilts", "accelerating", "yaw_turns", "figure8", "rest_end"]
FS = 200.0


@pytest.fixture(scope="module")
def course():
    return sim.simulate_course(seed=1)


@pytest.fixture(scope="module")
def quiet_stationary():
    """Ten minutes at rest, ideal board, bias instability off: white noise and quantisation only."""
    imu = sim.IMUSpec(
        gyro=sim.GyroSpec(bias_instability=0.0),
        accel=sim.AccelSpec(bias_instability=0.0),
    )
    return sim.simulate_stationary(600.0, FS, seed=3, imu=imu, ideal=True)


def _density_from_differences(y, fs):
    # var(y[k+1] - y[k]) = 2 sigma^2 for white noise of per-sample std sigma = N sqrt(fs)
    return np.diff(y, axis=0).std(axis=0) / math.sqrt(2.0 * fs)


def _density_from_welch(y, fs):
    # A one-sided PSD of white noise with per-sample std N sqrt(fs) is 2 N^2.
    f, p = welch(y - y.mean(axis=0), fs=fs, nperseg=4096, axis=0)
    band = (f > 1.0) & (f < 0.45 * fs)
    return np.sqrt(p[band].mean(axis=0) / 2.0)


@pytest.mark.parametrize("channel, spec", [("gyr", sim.GyroSpec()), ("acc", sim.AccelSpec())])
def test_white_noise_density_matches_the_datasheet(quiet_stationary, channel, spec):
    y = getattr(quiet_stationary, channel)
    # Quantisation adds LSB^2 / 12 per sample; here it is well below 1 % of the noise variance.
    assert spec.lsb**2 / 12 < 0.01 * spec.noise_density**2 * FS
    for estimate in (_density_from_differences(y, FS), _density_from_welch(y, FS)):
        np.testing.assert_allclose(estimate, spec.noise_density, rtol=0.10)


def test_noise_density_survives_the_default_bias_instability():
    rec = sim.simulate_stationary(300.0, FS, seed=4)
    np.testing.assert_allclose(
        _density_from_differences(rec.gyr, FS), sim.GyroSpec().noise_density, rtol=0.10
    )


def test_gauss_markov_has_the_stated_sigma_and_correlation():
    rng = np.random.default_rng(11)
    sigma, tau, fs = 2.0, 0.5, 100.0
    b = sim.gauss_markov(200_000, sigma, tau, fs, rng)
    np.testing.assert_allclose(b.std(axis=0), sigma, rtol=0.05)
    lag1 = np.mean(b[1:] * b[:-1], axis=0) / b.var(axis=0)
    np.testing.assert_allclose(lag1, math.exp(-1 / (fs * tau)), atol=0.01)
    assert np.all(sim.gauss_markov(10, 0.0, tau, fs, rng) == 0)


def test_explicit_bias_is_used_and_leaves_the_noise_unchanged():
    bias = (0.01, -0.02, 0.03)
    quiet = dict(bias_instability=0.0)
    fixed = sim.IMUSpec(gyro=sim.GyroSpec(bias=bias, **quiet))
    zero = sim.IMUSpec(gyro=sim.GyroSpec(bias=(0.0, 0.0, 0.0), **quiet))
    a = sim.simulate_stationary(60.0, FS, seed=5, imu=fixed, with_mag=False, ideal=True)
    b = sim.simulate_stationary(60.0, FS, seed=5, imu=zero, with_mag=False, ideal=True)
    np.testing.assert_allclose(a.gyr.mean(axis=0), bias, atol=5e-4)
    lsb = sim.GyroSpec().lsb
    assert np.abs((a.gyr - b.gyr) - np.array(bias)).max() <= lsb  # same noise, shifted by the bias


def test_drawn_bias_respects_the_tolerance():
    spec = sim.GyroSpec()
    draws = np.array([sim.constant_bias(spec, np.random.default_rng(s)) for s in range(300)])
    assert np.abs(draws).max() <= spec.bias_tolerance
    np.testing.assert_allclose(draws.std(), spec.bias_tolerance / 3, rtol=0.15)


def test_saturation_clips_at_the_last_codes():
    spec = sim.AccelSpec(range_g=2, noise_density=0.0, bias=(0.0, 0.0, 0.0), bias_instability=0.0)
    ramp = np.linspace(-5 * G, 5 * G, 1001)[:, None] * np.ones(3)
    y = sim.inertial_sensor(ramp, spec, FS, np.random.default_rng(0))
    assert y.max() == pytest.approx(32767 * spec.lsb) and y.min() == pytest.approx(-32768 * spec.lsb)
    assert y.max() == pytest.approx(2 * G, rel=1e-4)
    inside = np.abs(ramp) < 1.9 * G
    assert np.abs(y[inside] - ramp[inside]).max() <= spec.lsb / 2 + 1e-12
    gyro = sim.GyroSpec(range_dps=250)
    assert gyro.lsb * 32767 == pytest.approx(gyro.full_scale, rel=1e-3)


def test_quantisation_puts_every_value_on_the_lsb_grid(course):
    for values, lsb in (
        (course.gyr, sim.GyroSpec().lsb),
        (course.acc, sim.AccelSpec().lsb),
        (course.mag, 0.15),
    ):
        codes = values / lsb
        assert np.abs(codes - np.round(codes)).max() < 1e-6
    assert np.unique(np.round(course.gyr[:, 0] / sim.GyroSpec().lsb)).size > 100  # not stuck


def test_segments_have_the_course_names_in_order(course):
    assert list(course.segments) == SEGMENTS
    spans = list(course.segments.values())
    assert spans[0][0] == 0.0 and spans[-1][1] == pytest.approx(course.t[-1])
    assert all(a[1] == b[0] for a, b in zip(spans[:-1], spans[1:], strict=True))
    assert course.segments["rest"] == (0.0, 10.0)
    assert spans[-1][1] - spans[-1][0] == pytest.approx(5.0)
    assert 120.0 <= course.duration <= 160.0
    assert course.simulated and course.mag_rate == 100.0
    assert course.name == "course session" and course.label == "course session (simulated)"
    for word in ("ICM-20948", "seed 1", "python -m imu_lab.recordings simulate --seed 1 --out data/sim_course.npz"):
        assert word in course.provenance


def test_the_motion_covers_what_the_segments_promise(course):
    lin = np.linalg.norm(course.extras["lin_acc"], axis=1)
    a, b = course.segments["accelerating"]
    assert 3.0 <= lin.max() <= 5.0
    assert lin[(course.t < a) | (course.t > b)].max() == 0.0  # the sensor translates only here
    roll, pitch, _ = quat_to_euler(course.segment("tilts").ref_quat)
    assert np.degrees(np.abs(roll).max()) == pytest.approx(40, abs=0.5)
    assert np.degrees(np.abs(pitch).max()) == pytest.approx(40, abs=0.5)
    for s in ("rest", "rest_end"):
        assert np.abs(course.segment(s).extras["true_gyr"]).max() < 1e-6
    # smooth: no jumps in rate between samples (angular acceleration stays below 10 rad/s^2)
    assert np.abs(np.diff(course.extras["true_gyr"], axis=0)).max() * FS < 10.0
    assert np.degrees(np.abs(course.extras["true_gyr"]).max()) < 0.5 * sim.GyroSpec().range_dps


def test_specific_force_at_rest_is_gravity_up(course):
    for s in ("rest", "rest_end"):
        seg = course.segment(s)
        world = quat_rotate(seg.ref_quat, seg.extras["true_acc"])
        np.testing.assert_allclose(world, np.tile([0.0, 0.0, G], (len(seg), 1)), atol=1e-9)
    # and everywhere: R f - g is the linear acceleration
    world = quat_rotate(course.ref_quat, course.extras["true_acc"])
    np.testing.assert_allclose(world - [0.0, 0.0, G], course.extras["lin_acc"], atol=1e-9)


def _integrate(q0, omega, dt):
    """q[k+1] = q[k] * exp(0.5 omega[k] dt), body rates, Hamilton product written out."""
    dq = quat_from_rotvec(omega * dt)
    out = np.empty((len(omega) + 1, 4))
    a, b, c, d = out[0] = q0
    for k, (e, f, g, h) in enumerate(dq, start=1):
        a, b, c, d = (
            a * e - b * f - c * g - d * h,
            a * f + b * e + c * h - d * g,
            a * g - b * h + c * e + d * f,
            a * h + b * g - c * f + d * e,
        )
        out[k] = a, b, c, d
    return out


def test_integrating_the_true_rates_reproduces_the_reference(course):
    w, q, dt = course.extras["true_gyr"], course.ref_quat, 1.0 / FS
    left = _integrate(q[0], w[:-1], dt)  # rate at the start of each step: O(dt) error
    mid = _integrate(q[0], 0.5 * (w[1:] + w[:-1]), dt)  # mean rate over the step: O(dt^2)
    assert np.degrees(quat_angle(left, q)).max() < 0.5
    assert np.degrees(quat_angle(mid, q)).max() < 0.05


def test_true_field_has_the_configured_magnitude(course):
    np.testing.assert_allclose(
        np.linalg.norm(course.extras["true_mag"], axis=1), sim.BERLIN.total_uT, atol=1e-9
    )
    m = sim.BERLIN.world
    assert np.degrees(math.atan2(-m[2], m[0])) == pytest.approx(68.0)
    rest = course.segment("rest")
    np.testing.assert_allclose(rest.extras["true_mag"], np.tile(m, (len(rest), 1)), atol=1e-9)


def test_hard_iron_offset_sits_in_the_sensor_frame(course):
    spec = sim.MagSpec()
    rest = course.segment("rest")
    offset = (rest.mag - rest.extras["true_mag"] @ spec.D.T).mean(axis=0)
    np.testing.assert_allclose(offset, spec.h, atol=0.2)
    fig = course.segment("figure8").mag
    np.testing.assert_allclose((fig.max(axis=0) + fig.min(axis=0)) / 2, spec.h, atol=4.0)


def test_magnetometer_is_sampled_at_100_hz_and_held(course):
    changed = np.any(np.diff(course.mag, axis=0) != 0, axis=1)
    assert not changed[0::2].any()  # row 2k+1 repeats row 2k
    assert changed[1::2].mean() > 0.99
    ideal = sim.MagSpec(noise_std=0.0, hard_iron=(0.0, 0.0, 0.0), soft_iron=np.eye(3).tolist())
    src = sim.hold_indices(len(course), FS, ideal.rate)
    held = sim.magnetometer(course.extras["true_mag"], ideal, FS, np.random.default_rng(0))
    np.testing.assert_allclose(held, course.extras["true_mag"][src], atol=0.075 + 1e-9)


def test_figure8_covers_the_sphere(course):
    fig = course.segment("figure8")
    assert sim.sphere_coverage(fig.extras["true_mag"]) > 0.80
    assert sim.sphere_coverage(course.segment("rest").extras["true_mag"]) < 0.02


def test_same_seed_same_arrays_other_seed_other_noise(course):
    again = sim.simulate_course(seed=1)
    other = sim.simulate_course(seed=2)
    for ch in ("acc", "gyr", "mag", "ref_quat"):
        np.testing.assert_array_equal(getattr(again, ch), getattr(course, ch))
    for k, v in course.extras.items():
        np.testing.assert_array_equal(again.extras[k], v)
        if k != "temp":  # a measurement, with its own noise
            np.testing.assert_array_equal(other.extras[k], v)  # the truth does not depend on the seed
    pairs = [(getattr(other, ch), getattr(course, ch)) for ch in ("acc", "gyr", "mag")]
    for a, b in pairs + [(other.extras["temp"], course.extras["temp"])]:
        assert np.mean(a != b) > 0.5


def test_overrides_replace_one_sensor_and_unknown_ones_are_refused():
    gyro = sim.GyroSpec(noise_density=0.0, bias=(0.0, 0.0, 0.0), bias_instability=0.0)
    rec = sim.simulate_course(seed=1, gyro=gyro, ideal=True)
    assert np.abs(rec.gyr - rec.extras["true_gyr"]).max() <= gyro.lsb / 2 + 1e-12
    assert "cannot repeat" in rec.provenance
    with pytest.raises(IMULabError, match="unknown simulation option.*'noise'"):
        sim.simulate_course(noise=0)
    with pytest.raises(IMULabError, match="range_dps must be one of"):
        sim.GyroSpec(range_dps=300)
    sim.MagSpec(soft_iron=((1, 0.1, 0), (0, 1, 0), (0, 0, 1)))  # general soft iron: not symmetric, allowed
    with pytest.raises(IMULabError, match="cannot mirror"):
        sim.MagSpec(soft_iron=((-1, 0, 0), (0, 1, 0), (0, 0, 1)))
    with pytest.raises(IMULabError, match="unknown board error"):
        se.BoardErrors().without("nonlinearity")
    with pytest.raises(IMULabError, match="cannot exceed"):
        sim.hold_indices(10, 50.0, 100.0)
    assert dataclasses.is_dataclass(sim.ICM20948) and sim.ICM20948.gyro.range_dps == 500


def test_stationary_is_fast_level_and_labelled():
    import time

    t0 = time.perf_counter()
    rec = sim.simulate_stationary(30 * 60.0, FS, seed=1)
    assert time.perf_counter() - t0 < 1.5
    assert len(rec) == 30 * 60 * 200 + 1 and rec.simulated and list(rec.segments) == ["rest"]
    bias = sim.AccelSpec().bias_tolerance
    np.testing.assert_allclose(rec.acc.mean(axis=0), [0, 0, G], atol=bias + 0.01)
    tilted = sim.simulate_stationary(1.0, FS, seed=1, attitude_deg=(30.0, 0.0, 0.0))
    np.testing.assert_allclose(tilted.extras["true_acc"][0], [0, G / 2, G * math.sqrt(3) / 2], atol=1e-12)


def test_regenerated_file_matches_the_shipped_one(tmp_path, capsys):
    out = sim.main(["--seed", "1", "--out", str(tmp_path / "sim_course.npz")])
    assert "wrote" in capsys.readouterr().out
    fresh, shipped = load_recording(out), load_recording(DATA)
    assert shipped.simulated and fresh.provenance == shipped.provenance
    assert fresh.segments == shipped.segments and fresh.mag_rate == shipped.mag_rate == 100.0
    np.testing.assert_array_equal(fresh.t, shipped.t)
    for ch in ("acc", "gyr", "mag", "ref_quat"):
        np.testing.assert_allclose(getattr(fresh, ch), getattr(shipped, ch), rtol=0, atol=1e-9)
    assert sorted(fresh.extras) == sorted(shipped.extras) == ["lin_acc", "temp", "true_acc", "true_gyr", "true_mag"]
    for k in fresh.extras:
        np.testing.assert_allclose(fresh.extras[k], shipped.extras[k], rtol=0, atol=1e-9)
    assert DATA.stat().st_size < 6e6


# --------------------------------------------------------------------------------------
# The board's errors (sensor_errors): the realistic twin
# --------------------------------------------------------------------------------------
_SILENT = dict(noise_density=0.0, bias=(0.0, 0.0, 0.0), bias_instability=0.0)


def test_ideal_board_repeats_the_earlier_twin_and_the_realistic_one_differs(course):
    ideal = sim.simulate_course(seed=1, ideal=True)
    by_errors = sim.simulate_course(seed=1, errors=se.IDEAL, mag=sim.MagSpec(soft_iron=se.SOFT_IRON_SYMMETRIC))
    for ch in ("acc", "gyr", "mag"):
        np.testing.assert_array_equal(getattr(ideal, ch), getattr(by_errors, ch))
        assert np.mean(getattr(ideal, ch) != getattr(course, ch)) > 0.5
    # with no noise and no bias, the ideal gyro reads the true rate to half an LSB
    quiet = sim.simulate_course(seed=1, ideal=True, gyro=sim.GyroSpec(**_SILENT))
    assert np.abs(quiet.gyr - quiet.extras["true_gyr"]).max() <= sim.GyroSpec().lsb / 2 + 1e-12


def test_realistic_readings_follow_the_board_equations(course):
    """x_in = M omega + G f + k (T - T_ref) for the gyro, M f + k (T - T_ref) for the accelerometer."""
    rec = sim.simulate_course(seed=1, gyro=sim.GyroSpec(**_SILENT), accel=sim.AccelSpec(**_SILENT))
    b = sim.board_of(1)
    dT = se.board_temperature(rec.t, b.warmup)[:, None] - b.warmup.reference
    w, f = rec.extras["true_gyr"], rec.extras["true_acc"]
    gyr = w @ b.M_gyr.T + f @ b.G_gyr.T + dT * b.k_gyr
    acc = f @ b.M_acc.T + dT * b.k_acc
    assert np.abs(rec.gyr - gyr).max() <= sim.GyroSpec().lsb / 2 + 1e-12
    assert np.abs(rec.acc - acc).max() <= sim.AccelSpec().lsb / 2 + 1e-12
    # and the errors are there: the ideal reading is off by more than a few LSB somewhere
    assert np.abs(rec.gyr - w).max() > 20 * sim.GyroSpec().lsb
    assert np.abs(rec.acc - f).max() > 20 * sim.AccelSpec().lsb


def test_drawn_board_errors_respect_the_datasheet_bounds():
    gyro, accel = se.GYRO_ERRORS, se.ACCEL_ERRORS
    assert gyro.scale_tolerance == 0.015 and accel.scale_tolerance == 0.005  # DS-000189 tables 1 and 2
    assert gyro.cross_axis == accel.cross_axis == 0.02
    assert np.degrees(gyro.tempco) == pytest.approx(0.05)  # dps per deg C
    assert accel.tempco / (1e-3 * G) == pytest.approx(0.80)  # mg per deg C
    assert np.degrees(gyro.g_sensitivity) * G == pytest.approx(0.1)  # dps per g (MPU-6050's figure)
    boards = [se.draw_board(se.BoardErrors(), np.random.default_rng(s)) for s in range(400)]
    s_g = np.array([np.diag(b.M_gyr) - 1 for b in boards])
    off = ~np.eye(3, dtype=bool)
    c_a = np.array([b.M_acc[off] for b in boards])
    k_g = np.array([b.k_gyr for b in boards])
    G_g = np.array([b.G_gyr for b in boards])
    for x, bound in ((s_g, gyro.scale_tolerance), (c_a, accel.cross_axis), (k_g, gyro.tempco),
                     (G_g, gyro.g_sensitivity)):
        assert np.abs(x).max() <= bound * (1 + 1e-9)
        np.testing.assert_allclose(x.std(), bound / 3, rtol=0.1)  # the 3-sigma reading


def test_board_errors_can_be_switched_off_one_at_a_time():
    rng = np.random.default_rng
    full = se.draw_board(se.BoardErrors(), rng(7))
    warm = se.draw_board(se.BoardErrors().without("temperature"), rng(7))
    assert np.all(warm.k_gyr == 0) and np.all(warm.k_acc == 0)
    np.testing.assert_array_equal(warm.M_gyr, full.M_gyr)  # the other errors unchanged
    np.testing.assert_array_equal(warm.G_gyr, full.G_gyr)
    flat = se.draw_board(se.BoardErrors().without("scale", "cross_axis", "g_sensitivity"), rng(7))
    np.testing.assert_array_equal(flat.M_gyr, np.eye(3))
    np.testing.assert_array_equal(flat.G_gyr, np.zeros((3, 3)))
    np.testing.assert_array_equal(flat.k_gyr, full.k_gyr)
    pinned = se.BoardErrors(gyro=dataclasses.replace(se.GYRO_ERRORS, tempco_value=(0.001, 0.0, -0.001)))
    np.testing.assert_array_equal(se.draw_board(pinned, rng(7)).k_gyr, [0.001, 0.0, -0.001])


def test_temperature_channel_warms_up_on_the_imu_time_base(course, tmp_path):
    T, w = course.extras["temp"], se.Warmup()
    assert T.shape == course.t.shape
    codes = T / w.lsb
    assert np.abs(codes - np.round(codes)).max() < 1e-6  # 333.87 LSB per deg C
    truth = se.board_temperature(course.t, w)
    assert truth[0] == w.ambient
    np.testing.assert_allclose(truth[-1], w.ambient + w.rise * (1 - math.exp(-course.t[-1] / w.time_constant)))
    np.testing.assert_allclose((T - truth).std(), w.noise, rtol=0.05)
    assert abs((T - truth).mean()) < 0.001
    assert course.segment("rest_end").extras["temp"].mean() - course.segment("rest").extras["temp"].mean() > 5.0
    back = load_recording(course.save(tmp_path / "c.npz"))  # saved as extra_temp and loaded back
    np.testing.assert_array_equal(back.extras["temp"], T)
    np.testing.assert_array_equal(back.segment("rest").extras["temp"], course.segment("rest").extras["temp"])


def test_gyro_bias_follows_the_temperature_with_the_drawn_coefficient():
    rec = sim.simulate_stationary(900.0, FS, seed=2, with_mag=False,
                                  imu=sim.IMUSpec(gyro=sim.GyroSpec(bias_instability=0.0)))
    b = sim.board_of(2)
    first, last = rec.between(0, 20), rec.between(880, 900)
    dT = last.extras["temp"].mean() - first.extras["temp"].mean()
    assert dT > 7.0
    drift = last.gyr.mean(axis=0) - first.gyr.mean(axis=0)
    # noise on each 20 s mean: 0.015 dps/sqrt(Hz) / sqrt(20 s); two of them
    np.testing.assert_allclose(drift, b.k_gyr * dT, atol=5 * math.sqrt(2 / 20) * sim.GyroSpec().noise_density)
    flat = sim.simulate_stationary(900.0, FS, seed=2, with_mag=False, ideal=True,
                                   imu=sim.IMUSpec(gyro=sim.GyroSpec(bias_instability=0.0)))
    still = flat.between(880, 900).gyr.mean(axis=0) - flat.between(0, 20).gyr.mean(axis=0)
    assert np.abs(still).max() < 5 * math.sqrt(2 / 20) * sim.GyroSpec().noise_density


def test_soft_iron_is_general_and_an_ellipsoid_fit_leaves_its_rotation(course):
    from imu_lab.magnetometer import calibrate_ellipsoid

    D = sim.MagSpec().D
    assert not np.allclose(D, D.T)
    R, P = se.polar_parts(D)
    np.testing.assert_allclose(P, se.SOFT_IRON_SYMMETRIC, atol=1e-4)  # the earlier twin's symmetric D
    assert se.rotation_deg(R) == pytest.approx(np.linalg.norm(se.SOFT_IRON_ROTATION_DEG), abs=0.01)
    cal = calibrate_ellipsoid(course.segment("figure8").mag, sim.BERLIN.total_uT, check="off")
    Q = cal.S @ D  # what the fit leaves of the distortion: a rotation, and it is R
    np.testing.assert_allclose(Q @ Q.T, np.eye(3), atol=0.01)
    assert se.rotation_deg(se.polar_parts(Q)[0] @ R.T) < 0.3
    np.testing.assert_allclose(cal.S, cal.S.T, atol=1e-9)  # the fit's S is symmetric; D^-1 is not
