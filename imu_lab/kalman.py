"""One angle, three views: the complementary filter's step, its steady-state Kalman filter, the bias loop (07, 07b).

The complementary filter's update step
--------------------------------------
One angle ``theta`` (rad), the gyro's rate ``omega`` about its axis (rad/s) and the angle the
accelerometer gives, ``theta_acc`` (rad), every ``dt`` seconds (:func:`complementary_step`)::

    theta_k = a (theta_{k-1} + omega dt) + (1 - a) theta_acc,      a = tau / (tau + dt)

predict with the gyro, then move the fraction ``1 - a`` of the way to the accelerometer's
angle. It is the discrete low-pass ``LP(s) = 1 / (tau s + 1)`` of ``y + tau omega`` by the
backward difference ``s -> (1 - z^-1) / dt``; :mod:`imu_lab.complementary` takes the pole
``a = exp(-dt / tau)`` instead (zero-order hold), the same to first order in ``dt / tau``.

The steady-state Kalman filter of the same angle
------------------------------------------------
Model the angle as driven by the gyro and measured by the accelerometer::

    theta_k = theta_{k-1} + omega_k dt + w_k,    w_k ~ N(0, Q),  Q = N_g^2 dt
    y_k     = theta_k + v_k,                     v_k ~ N(0, R),  R = sigma_acc^2

``N_g`` the gyro's white-noise density (rad/s/sqrt(Hz)): integrated over ``dt`` it adds an
angle variance ``N_g^2 dt`` per step (the angle random walk). ``sigma_acc`` the accelerometer
angle's noise per sample (rad), e.g. its standard deviation at rest. For this scalar system
(``A = C = 1``) the predicted variance ``P`` of the steady state solves the discrete
algebraic Riccati equation ``P = P - P^2 / (P + R) + Q``, i.e. ``P^2 - Q P - Q R = 0``::

    P = (Q + sqrt(Q^2 + 4 Q R)) / 2,      K = P / (P + R)

(:func:`steady_state_gain`; :func:`dlqe_gain` gets the same ``K`` from python-control's
``control.dlqe``). The filter's update ``theta_k = theta^- + K (y_k - theta^-)`` with
``theta^- = theta_{k-1} + omega_k dt`` **is** the complementary step with ``a = 1 - K``:
its crossover is (:func:`crossover_tau`)::

    tau = dt (1 - K) / K

For ``Q << R``, ``K ~ sqrt(Q / R)`` and ``tau ~ (sigma_acc sqrt(dt)) / N_g``: the ratio of the
accelerometer angle's noise density to the gyro's, independent of the sample rate
(:func:`noise_crossover_tau`). The model knows white noise only: linear acceleration and
gyro bias, which decide the crossover on a moving body (lesson 07), are not in it.

The bias-learning loop (a PI complementary filter)
--------------------------------------------------
:mod:`imu_lab.complementary` can learn a gyro bias: ``b <- b - (1 / tau_bias) k e``. Near a
steady state, with ``x`` the angle error and ``beta`` the bias error (rad/s), the loop is, in
continuous time, ``x' = -beta - x / tau``, ``beta' = x / (tau tau_bias)``::

    s^2 + s / tau + 1 / (tau tau_bias) = 0,   w_n = 1 / sqrt(tau tau_bias),   zeta = sqrt(tau_bias / tau) / 2

so ``zeta >= 1`` (two real poles, no overshoot) exactly when ``tau_bias >= 4 tau``, and the loop
rings below it. :func:`bias_loop` gives the discrete loop's poles, sample by sample, and the
damping ratio they imply.

Units: angles rad, rates rad/s, ``tau``, ``tau_bias``, ``dt`` s, ``Q`` and ``P`` rad^2,
``R`` rad^2. Arrays broadcast in :func:`complementary_step`.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np

from .validate import IMULabError, finite, numbers, positive


def complementary_step(theta_prev, rate, theta_acc, tau: float, dt: float):
    """One update of the complementary filter: ``a (theta_prev + rate dt) + (1 - a) theta_acc``, ``a = tau/(tau + dt)``.

    ``theta_prev`` the last estimate (rad), ``rate`` the gyro (rad/s), ``theta_acc`` the
    accelerometer's angle (rad): numbers or arrays of one shape; ``tau``, ``dt`` in s.
    """
    a = tau / (tau + dt)
    return a * (np.asarray(theta_prev, float) + np.asarray(rate, float) * dt) + (1.0 - a) * np.asarray(theta_acc,
                                                                                                        float)


def complementary_run(rates, angles, tau: float, dt: float, theta0: float | None = None, step=complementary_step):
    """:func:`complementary_step` (or ``step``, same arguments) along sequences of rates and accelerometer angles.

    Starts at ``theta0`` (default the first accelerometer angle); returns the (N,) estimates.
    """
    w, y = finite(numbers(rates, "rates"), "rates"), finite(numbers(angles, "angles"), "angles")
    if w.ndim != 1 or w.shape != y.shape:
        raise IMULabError(f"rates and angles must be 1-D sequences of one length; got {w.shape} and {y.shape}")
    out = np.empty(w.size)
    theta = float(y[0]) if theta0 is None else float(theta0)
    for k in range(w.size):
        theta = float(step(theta, w[k], y[k], tau, dt))
        out[k] = theta
    return out


def process_noise(gyro_density: float, dt: float) -> float:
    """``Q = N_g^2 dt`` (rad^2): the angle variance the gyro's white noise adds in one step of ``dt`` s."""
    n = float(finite(numbers(gyro_density, "gyro_density"), "gyro_density"))
    if n < 0:
        raise IMULabError("gyro_density must be >= 0 (rad/s/sqrt(Hz))")
    return n * n * positive(dt, "dt", "s")


def steady_state_gain(q: float, r: float) -> tuple[float, float]:
    """``(K, P)`` of the scalar steady-state Kalman filter: ``P = (Q + sqrt(Q^2 + 4QR)) / 2``, ``K = P / (P + R)``."""
    q, r = positive(q, "q", "rad^2"), positive(r, "r", "rad^2")
    p = 0.5 * (q + math.sqrt(q * q + 4.0 * q * r))
    return p / (p + r), p


def dlqe_gain(q: float, r: float) -> tuple[float, float]:
    """``(K, P)`` from python-control's ``dlqe`` for ``A = G = C = 1`` (its ``L`` is ``A P C' (C P C' + R)^-1``)."""
    q, r = positive(q, "q", "rad^2"), positive(r, "r", "rad^2")
    one = np.eye(1)
    try:
        L, P, _ = ct.dlqe(one, one, one, q * one, r * one)
    except np.linalg.LinAlgError as err:  # a Q/R ratio too extreme for the numerical Riccati solver
        raise IMULabError(f"dlqe found no finite solution for Q = {q:.3g}, R = {r:.3g} rad^2 ({err}); "
                          "use steady_state_gain(q, r), the closed form") from None
    return float(np.asarray(L).ravel()[0]), float(np.asarray(P).ravel()[0])


def crossover_tau(gain: float, dt: float) -> float:
    """The complementary filter's ``tau = dt (1 - K) / K`` (s) for the blend gain ``K = 1 - a``, ``0 < K < 1``."""
    k = float(gain)
    if not 0.0 < k < 1.0:
        raise IMULabError(f"the gain K must lie between 0 and 1; got {k!r}")
    return positive(dt, "dt", "s") * (1.0 - k) / k


def noise_crossover_tau(acc_angle_noise: float, gyro_density: float, dt: float) -> float:
    """The small-gain limit ``tau ~ sigma_acc sqrt(dt) / N_g`` (s) of :func:`crossover_tau` of the Kalman gain."""
    return (positive(acc_angle_noise, "acc_angle_noise", "rad") * math.sqrt(positive(dt, "dt", "s"))
            / positive(gyro_density, "gyro_density", "rad/s/sqrt(Hz)"))


def bias_loop(tau: float, tau_bias: float, dt: float) -> dict:
    """The bias-learning loop of :mod:`imu_lab.complementary`, linearised: poles and damping.

    State ``[x, beta]`` (angle error rad, bias error rad/s), one sample with ``k = 1 - exp(-dt/tau)``::

        x^- = x - beta dt,   x <- (1 - k) x^-,   beta <- beta + (k / tau_bias) x^-

    Returns ``matrix`` (2, 2), ``poles`` (z, complex), ``s = ln(z) / dt`` (the equivalent continuous
    poles, 1/s), ``zeta = -(s1 + s2) / (2 sqrt(s1 s2))`` and ``wn = sqrt(s1 s2)`` (for a complex pair
    the usual damping ratio, for two real poles a value >= 1), ``oscillates`` (a complex pair), and the
    continuous theory's ``zeta_theory = sqrt(tau_bias / tau) / 2``, ``wn_theory = 1 / sqrt(tau tau_bias)``.
    """
    tau, tau_bias, dt = positive(tau, "tau", "s"), positive(tau_bias, "tau_bias", "s"), positive(dt, "dt", "s")
    k = 1.0 - math.exp(-dt / tau)
    kb = k / tau_bias
    m = np.array([[1.0 - k, -(1.0 - k) * dt], [kb, 1.0 - kb * dt]])
    z = np.linalg.eigvals(m).astype(complex)
    s = np.log(z) / dt
    wn = math.sqrt(abs(s[0] * s[1]))  # |s1 s2| = wn^2 for a conjugate pair and for two real poles alike
    zeta = float(-(s[0] + s[1]).real / (2.0 * wn))
    return {"matrix": m, "poles": z, "s": s, "zeta": zeta, "wn": wn,
            "oscillates": bool(np.any(np.abs(z.imag) > 1e-12)),
            "zeta_theory": 0.5 * math.sqrt(tau_bias / tau), "wn_theory": 1.0 / math.sqrt(tau * tau_bias)}
