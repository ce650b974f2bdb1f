"""The going-further notebook 02c, the gyro bias and temperature: its prints, figures and exercise.

The estimator (still stretches, the bias against temperature fitted by weighted least squares) is
:mod:`imu_lab.temperature`; this module shows it on a recording.
"""

from __future__ import annotations

import numpy as np

from .. import gyro
from ..recordings.recording import Recording
from ..rotations import quat_angle
from ..temperature import DATASHEET_TEMPCO, StillBiases, TempcoFit, fit_tempco, has_temperature, still_biases

# --------------------------------------------------------------------------------------
# The going-further notebook 02c: prints and figures on a recording
# --------------------------------------------------------------------------------------
_DEG = 180.0 / np.pi


def say_no_temperature(rec: Recording) -> bool:
    """Print one sentence and return True when ``rec`` has no gyroscope or no temperature channel."""
    if has_temperature(rec):
        return False
    what = ("no gyroscope" if rec.gyr is None else
            "no temperature channel (rec.extras['temp']; the BROAD trials and phone exports carry none)")
    print(f"{rec.label} has {what}, so the rest of this notebook prints nothing for it: run it on "
          "imu_lab.course_recording() to see the bias move with the temperature.")
    return True


def twin_tempco(rec: Recording) -> np.ndarray | None:
    """The simulated board's own k (rad/s per deg C) for a course session simulated with no options; else None."""
    import re

    from ..recordings.simulate import board_of

    m = re.search(r"simulate_course: .*; seed (\d+), fs [\d.]+ Hz; regenerate", rec.provenance)
    return board_of(int(m.group(1))).k_gyr if rec.simulated and m else None


def show_temperature(rec: Recording) -> StillBiases | None:
    """Print the temperature at the start and at the end, and how many still, level stretches there are."""
    if say_no_temperature(rec):
        return None
    T, st = rec.extras["temp"], still_biases(rec)
    print(f"{rec.label}: board temperature {T[:100].mean():.2f} deg C at the start, {T[-100:].mean():.2f} deg C "
          f"at the end ({rec.duration:.0f} s); {st.t0.size} still, level stretches")
    return st


def plot_temperature(rec: Recording):
    """The temperature against time, the still, level stretches shaded (a figure; None without a temperature)."""
    if not has_temperature(rec):
        return None
    import matplotlib.pyplot as plt

    st = still_biases(rec)
    fig, ax = plt.subplots(figsize=(8, 3))
    ax.plot(rec.t, rec.extras["temp"], lw=0.8, label="temperature sensor")
    for i, (a, b) in enumerate(zip(st.t0, st.t1, strict=True)):
        ax.axvspan(a, b, color="tab:green", alpha=0.25, label="still, level" if i == 0 else None)
    ax.set(xlabel="time (s)", ylabel="temperature (deg C)", title=rec.label)
    ax.legend(loc="lower right")
    return fig


def show_tempco(rec: Recording) -> TempcoFit | None:
    """Print each still stretch's bias and the fitted k per axis beside the datasheet's bound (and the twin's k)."""
    if not has_temperature(rec):
        return None
    st = still_biases(rec)
    fit = fit_tempco(st.temp, st.bias, st.n)
    print("stretch (s)     T (deg C)   bias x, y, z (deg/s)")
    for a, b, T, w in zip(st.t0, st.t1, st.temp, st.bias, strict=True):
        print(f"{a:6.1f}-{b:6.1f}   {T:7.2f}     " + "  ".join(f"{_DEG * v:+.4f}" for v in w))
    twin = twin_tempco(rec)
    for j, axis in enumerate("xyz"):
        line = f"gyro {axis}: k = {_DEG * fit.k[j]:+.4f} +/- {_DEG * fit.k_stderr[j]:.4f} deg/s per deg C"
        print(line + ("" if twin is None else f" (the simulated board's: {_DEG * twin[j]:+.4f})"))
    print(f"datasheet bound (ICM-20948, DS-000189): +/-{_DEG * DATASHEET_TEMPCO:.2f} deg/s per deg C")
    return fit


def plot_tempco(rec: Recording):
    """Bias against temperature per axis, with the fitted line (a figure; None without a temperature)."""
    if not has_temperature(rec):
        return None
    import matplotlib.pyplot as plt

    st = still_biases(rec)
    fit = fit_tempco(st.temp, st.bias, st.n)
    fig, axes = plt.subplots(1, 3, figsize=(10, 3), sharex=True)
    Tl = np.linspace(st.temp.min(), st.temp.max(), 2)
    for j, ax in enumerate(axes):
        ax.plot(st.temp, _DEG * st.bias[:, j], "o", ms=4)
        ax.plot(Tl, _DEG * fit.bias_at(Tl)[:, j], "-", label=f"k = {_DEG * fit.k[j]:+.4f} deg/s/deg C")
        ax.set(xlabel="temperature (deg C)", title=f"gyro {'xyz'[j]}")
        ax.legend(fontsize=8)
    axes[0].set_ylabel("bias (deg/s)")
    fig.tight_layout()
    return fig


def stale_bias(rec: Recording, verbose: bool = True) -> dict | None:
    """How a bias taken at power-on goes stale: its error at the end, k dT, and (with a reference) the attitude error
    of the gyro integral with that bias and with the fitted ``b(T(t))`` removed instead."""
    if not has_temperature(rec):
        return None
    st = still_biases(rec)
    fit = fit_tempco(st.temp, st.bias, st.n)
    dT = float(st.temp[-1] - st.temp[0])
    out = {"dT": dT, "measured": st.bias[-1] - st.bias[0], "predicted": fit.k * dT}
    if verbose:
        print(f"warming by {dT:.2f} deg C between the first and the last still stretch, the bias moved by "
              + ", ".join(f"{_DEG * v:+.4f}" for v in out["measured"]) + " deg/s (x, y, z); k dT gives "
              + ", ".join(f"{_DEG * v:+.4f}" for v in out["predicted"]))
    if rec.ref_quat is None:
        if verbose:
            print("no reference attitude in this recording: the attitude errors below are skipped")
        return out
    q0 = rec.ref_quat[0]
    for key, b in (("power_on", st.bias[0]), ("model", fit.bias_at(rec.extras["temp"]))):
        err = _DEG * quat_angle(gyro.integrate_quat(rec.gyr - b, rec.t, q0), rec.ref_quat)
        out[key] = float(err[-1])
    if verbose:
        print(f"attitude error at the end ({rec.duration:.0f} s): {out['power_on']:.2f} deg with the power-on bias, "
              f"{out['model']:.2f} deg with b(T(t)) = b_ref + k (T - T_ref) removed (k fitted on these same rests)")
    return out


def answers(rec: Recording) -> dict | None:
    """The computed answers to 02c's predict-then-check questions (printed); None without a temperature channel."""
    if not has_temperature(rec):
        return None
    out = stale_bias(rec, verbose=False)
    j = int(np.argmax(np.abs(out["predicted"])))
    print(f"(1) gyro {'xyz'[j]}, the axis with the largest k: the opening rest's bias is off by "
          f"{_DEG * out['measured'][j]:+.4f} deg/s at the last still stretch; k dT predicted "
          f"{_DEG * out['predicted'][j]:+.4f} deg/s ({out['dT']:.2f} deg C warmer)")
    if "power_on" in out:
        print(f"(2) the integral with the power-on bias removed ends {out['power_on']:.2f} deg off the reference; "
              f"(3) with b(T(t)) removed instead, {out['model']:.2f} deg: "
              f"{abs(out['power_on'] - out['model']):.2f} deg "
              + ("less" if out["model"] < out["power_on"] else "more")
              + ", the part of the drift that followed the temperature")
    return out


def tempco_reference(temp, bias, n) -> np.ndarray:
    """02c's exercise, the reference: k (rad/s per deg C, per axis) of :func:`fit_tempco`."""
    return fit_tempco(temp, bias, n).k


def fresh_stretches(count: int = 6, rng=None) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``count`` fresh ``(temp, bias, n)`` inputs for 02c's exercise, drawn anew each run unless ``rng`` is given.

    Each: 4 to 12 stretches at increasing temperatures between 15 and 40 deg C, a bias (rad/s, (m, 3)) on a line
    with k within the datasheet's bound and b_ref within +/-5 deg/s, plus noise that shrinks with the stretch's
    sample count n (100 to 3000).
    """
    rng = np.random.default_rng() if rng is None else rng
    out = []
    for _ in range(count):
        m = int(rng.integers(4, 13))
        T = np.sort(rng.uniform(15.0, 40.0, m))
        n = rng.integers(100, 3001, m)
        k, b_ref = rng.uniform(-1, 1, 3) * DATASHEET_TEMPCO, np.radians(rng.uniform(-5, 5, 3))
        noise = np.radians(0.2) / np.sqrt(n)[:, None] * rng.standard_normal((m, 3))
        out.append((T, b_ref + np.outer(T - 25.0, k) + noise, n))
    return out
