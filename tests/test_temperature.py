"""The gyro bias against temperature (imu_lab.temperature): the fit recovers the simulated board's coefficient."""

import dataclasses
import math

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest

matplotlib.use("Agg")

import imu_lab
from imu_lab import IMULabError
from imu_lab import temperature as tp
from imu_lab.lessons import lesson02c
from imu_lab.recordings import sensor_errors as se
from imu_lab.recordings import simulate as sim

N_GYRO = sim.GyroSpec().noise_density  # rad/s/sqrt(Hz)


@pytest.fixture(scope="module")
def warming():
    """Fifteen minutes still and level while the board warms by 8 deg C (seed 4), with the default bias wander."""
    return sim.simulate_stationary(900.0, 100.0, seed=4, with_mag=False)


def test_the_fit_recovers_the_boards_coefficient_on_a_temperature_ramp(warming):
    st = tp.still_biases(warming, window_s=30.0)
    assert st.t0.size == 30 and np.all(st.n == 3001)
    assert st.temp[-1] - st.temp[0] > 6.5  # the board warms from 23 towards 31 deg C
    fit = tp.fit_tempco(st.temp, st.bias, st.n)
    k_true = sim.board_of(4).k_gyr
    assert np.abs(k_true).max() > 10 * np.radians(0.001)  # a coefficient to find (0.001 deg/s per deg C)
    # within noise: the reported standard error is honest (3 sigma), and it is small against the datasheet's bound
    assert np.all(np.abs(fit.k - k_true) < 3 * fit.k_stderr), (np.degrees(fit.k), np.degrees(k_true))
    assert np.all(fit.k_stderr < 0.05 * tp.DATASHEET_TEMPCO)
    np.testing.assert_allclose(fit.k, k_true, atol=np.radians(0.002))
    # b_ref is the bias at 25 deg C: b0 plus the g-sensitivity to gravity (level: G_g [0, 0, g])
    b = sim.board_of(4)
    b_ref = sim.constant_bias(sim.GyroSpec(), np.random.default_rng(np.random.SeedSequence(4).spawn(5)[0]).spawn(3)[0])
    np.testing.assert_allclose(fit.b_ref, b_ref + b.G_gyr @ [0.0, 0.0, imu_lab.G], atol=np.radians(0.01))


def test_an_ideal_board_has_no_coefficient(warming):
    flat = sim.simulate_stationary(900.0, 100.0, seed=4, with_mag=False, ideal=True)
    fit = tp.fit_tempco(*tp.still_biases(flat, window_s=30.0)[2:4], tp.still_biases(flat, window_s=30.0).n)
    assert np.all(np.abs(fit.k) < 3 * fit.k_stderr + 1e-12)
    assert np.all(np.abs(fit.k) < np.radians(0.002))


def test_the_line_fit_is_least_squares_with_weights():
    rng = np.random.default_rng(0)
    T = np.linspace(20.0, 30.0, 12)
    k, b_ref = np.radians([0.01, -0.03, 0.0]), np.radians([0.2, -1.0, 3.0])
    bias = b_ref + np.outer(T - 25.0, k)
    exact = tp.fit_tempco(T, bias)
    np.testing.assert_allclose(exact.k, k, atol=1e-15)
    np.testing.assert_allclose(exact.b_ref, b_ref, atol=1e-15)
    np.testing.assert_allclose(exact.k_stderr, 0.0, atol=1e-15)
    np.testing.assert_allclose(exact.bias_at([25.0, 30.0]), [b_ref, b_ref + 5 * k], atol=1e-15)
    # weights: a heavily weighted point pulls the line; numpy's polyfit with w = sqrt(n) agrees
    noisy = bias + np.radians(0.01) * rng.standard_normal(bias.shape)
    n = rng.integers(100, 3000, T.size)
    fit = tp.fit_tempco(T, noisy, n, T_ref=20.0)
    for j in range(3):
        slope, icpt = np.polyfit(T - 20.0, noisy[:, j], 1, w=np.sqrt(n))
        assert fit.k[j] == pytest.approx(slope, rel=1e-9) and fit.b_ref[j] == pytest.approx(icpt, rel=1e-9)
    with pytest.raises(IMULabError, match="at least 3 stretches at different temperatures"):
        tp.fit_tempco([25.0, 25.0, 25.0], np.zeros((3, 3)))
    with pytest.raises(IMULabError, match="at least 3"):
        tp.fit_tempco([24.0, 25.0], np.zeros((2, 3)))


def test_on_the_course_session_the_stretches_are_still_level_and_warming(capsys):
    rec = imu_lab.course_recording()
    st = tp.still_biases(rec)
    assert st.t0[0] == 0.0 and st.t1[-1] == pytest.approx(rec.t[-1])  # the opening rest and rest_end
    assert np.all(np.diff(st.temp) > 0) and st.temp[-1] - st.temp[0] > 5.0
    fit = lesson02c.show_tempco(rec)
    figs = [lesson02c.plot_temperature(rec), lesson02c.plot_tempco(rec)]
    assert all(f is not None and f.axes for f in figs)
    for f in figs:
        plt.close(f)
    np.testing.assert_allclose(fit.k, lesson02c.twin_tempco(rec), atol=np.radians(0.002))
    out = lesson02c.stale_bias(rec, verbose=False)
    np.testing.assert_allclose(out["measured"], out["predicted"], atol=np.radians(0.015))
    assert out["power_on"] > 3.0 > out["model"] / 1.5 and out["model"] < out["power_on"]
    assert "datasheet bound (ICM-20948, DS-000189): +/-0.05 deg/s per deg C" in capsys.readouterr().out


def test_a_recording_without_a_temperature_says_so_in_one_sentence(capsys):
    rec = imu_lab.course_recording()
    bare = dataclasses.replace(rec, extras={k: v for k, v in rec.extras.items() if k != "temp"}, name="bare")
    assert not tp.has_temperature(bare)
    shown = (lesson02c.show_temperature, lesson02c.show_tempco, lesson02c.stale_bias, lesson02c.plot_temperature,
             lesson02c.plot_tempco, lesson02c.answers)
    assert all(f(bare) is None for f in shown)
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and "no temperature channel" in out and out.count(". ") == 0
    with pytest.raises(IMULabError, match="no temperature channel"):
        tp.still_biases(bare)
    assert lesson02c.twin_tempco(sim.simulate_course(seed=1, ideal=True)) is None  # options: not the default board
    assert lesson02c.twin_tempco(bare) is not None
    assert lesson02c.twin_tempco(dataclasses.replace(bare, simulated=False)) is None


def test_the_datasheet_bound_is_the_boards():
    assert tp.DATASHEET_TEMPCO == se.GYRO_ERRORS.tempco == pytest.approx(math.radians(0.05))
    assert N_GYRO == pytest.approx(math.radians(0.015))


def _unweighted(temp, bias, n):  # a slip: every stretch counts the same
    A = np.column_stack([np.ones(len(temp)), np.asarray(temp) - 25.0])
    return np.linalg.lstsq(A, np.asarray(bias), rcond=None)[0][1]


def _intercept(temp, bias, n):  # a slip: the other row of the solution
    return tp.fit_tempco(temp, bias, n).b_ref


def _weighted(temp, bias, n):  # the worked solution, T_ref = 0: the slope is the same
    A = np.column_stack([np.ones(len(temp)), np.asarray(temp)])
    w = np.asarray(n, dtype=float)[:, None]
    return np.linalg.solve(A.T @ (w * A), A.T @ (w * np.asarray(bias)))[1]


@pytest.mark.parametrize("seed", range(30))
def test_the_exercise_passes_the_solution_and_fails_the_slips(seed):
    from imu_lab.lessons import selfcheck

    inputs = lesson02c.fresh_stretches(rng=np.random.default_rng(seed))
    ok = selfcheck.function_verdict
    assert ok("k", _weighted, lesson02c.tempco_reference, inputs, tol=1e-9) == selfcheck.PASS
    assert ok("k", _unweighted, lesson02c.tempco_reference, inputs, tol=1e-9) == selfcheck.FAIL
    assert ok("k", _intercept, lesson02c.tempco_reference, inputs, tol=1e-9) == selfcheck.FAIL
    for T, b, n in inputs:
        assert np.all(np.diff(T) > 0) and b.shape == (T.size, 3) and 4 <= T.size <= 12 and n.min() >= 100
