"""Lesson 05, magnetometer calibration: the distortion slider, the circle and sphere figures, the methods compared."""

from __future__ import annotations

import numpy as np

from .. import coverage, evaluate
from .. import magnetometer as mag
from ..coverage import _mag, magnitude_spread, offset_error, soft_iron_error
from ..magnetometer import calibrate_ellipsoid, calibrate_minmax
from ..recordings.recording import Recording
from ..rotations import quat_to_euler
from ..validate import IMULabError, numbers
from .answers import Answer, _deg, _fmt3, _Missing, _needs_mag, _needs_reference, answer_key
from .figures import Live


def compare_methods(m, h_true, S_true, field_uT: float) -> dict:
    """Both calibrations on the same readings, held against a known distortion (a simulation's).

    ``m`` (N, 3) raw readings; ``h_true`` (3,) uT and ``S_true`` (3, 3) the correction
    that undoes the distortion; ``field_uT`` the field magnitude. Runs min/max (scaled to
    the field), the ellipsoid fit without and with outlier rejection, with the coverage
    check off. Returns ``{method: {"offset": ..., "soft": ..., "spread": ..., "cal": ...}}``:
    the offset error as a fraction of the field (:func:`offset_error`), the soft-iron
    error (:func:`soft_iron_error`) and the spread of ``|m|`` after calibration.
    """
    a = _mag(m, min_rows=10)
    cals = {
        "min/max": calibrate_minmax(a, field_uT=field_uT, check="off"),
        "fit, no rejection": calibrate_ellipsoid(a, field_uT, reject_outliers=False, check="off"),
        "fit": calibrate_ellipsoid(a, field_uT, check="off"),
    }
    return {k: {"offset": offset_error(c.h, h_true, field_uT), "soft": soft_iron_error(c.S, S_true),
                "spread": magnitude_spread(c.apply(a)), "cal": c} for k, c in cals.items()}


# --------------------------------------------------------------------------------------
# The slider experiment: add hard and soft iron to a simulated field
# --------------------------------------------------------------------------------------
def _great_circles(F: float, n: int = 181) -> np.ndarray:
    """The field turned once about each sensor axis: circles in the y-z, z-x and x-y planes, (3, n, 3)."""
    a = np.linspace(0, 2 * np.pi, n)
    c, s, z = np.cos(a), np.sin(a), np.zeros_like(a)
    return F * np.stack([np.column_stack([z, c, s]), np.column_stack([s, z, c]), np.column_stack([c, s, z])])


def distortion_demo(hx: float = 20.0, hy: float = -10.0, hz: float = 0.0, scale_x: float = 1.2,
                    scale_y: float = 0.9, shear_xy: float = 0.0, field_uT: float = 50.0) -> dict:
    """The numbers behind the distortion sliders.

    An ideal field of ``field_uT`` is turned once about each sensor axis (three circles)
    and distorted, ``m_raw = D m + h``, with ``h = [hx, hy, hz]`` uT and
    ``D = [[scale_x, shear_xy, 0], [shear_xy, scale_y, 0], [0, 0, 1]]``. The course's
    min/max calibration (scaled to the field) is run on the raw readings. Returns the
    circles (``"true"``, ``"raw"``, ``"minmax"``, each (3, n, 3), uT), ``h``, ``D``,
    the min/max ``calibration`` and the relative spread of ``|m|`` before and after it.
    """
    h = np.array([hx, hy, hz], float)
    D = np.array([[scale_x, shear_xy, 0.0], [shear_xy, scale_y, 0.0], [0.0, 0.0, 1.0]])
    if np.linalg.eigvalsh(D).min() <= 0:
        raise IMULabError("the soft-iron matrix must stay positive definite: lower the shear or raise the scales")
    true = _great_circles(field_uT)
    raw = true @ D.T + h
    flat = raw.reshape(-1, 3)
    cal = calibrate_minmax(flat, field_uT=field_uT, check="off")
    fixed = (raw - cal.h) @ cal.S.T
    return {"true": true, "raw": raw, "minmax": fixed, "h": h, "D": D, "calibration": cal,
            "spread_raw": magnitude_spread(flat), "spread_minmax": magnitude_spread(fixed.reshape(-1, 3))}


def circle_shapes(circles) -> dict:
    """Where each of :func:`distortion_demo`'s three curves lies in its own plane, and how wide it is.

    ``circles`` (3, n, 3), uT: the turns about x, y and z (``d["raw"]``, ``d["minmax"]`` or
    ``d["true"]``). Returns ``{"x-y": ..., "y-z": ..., "z-x": ...}``, each with ``centre``
    (2,) (the middle of the curve's extent) and ``half_width`` (2,) (half its extent along
    the plane's two axes), uT: equal half-widths for a circle, unequal for an ellipse along
    the axes.
    """
    c = numbers(circles, "circles")
    if c.ndim != 3 or c.shape[0] != 3 or c.shape[2] != 3:
        raise IMULabError(f"circles must have shape (3, n, 3), one curve per turn axis; got {c.shape}")
    out = {}
    for (i, j), k in zip(_PAIRS, (2, 0, 1), strict=True):  # the turn about axis k lies in the i-j plane
        p = c[k][:, [i, j]]
        lo, hi = p.min(axis=0), p.max(axis=0)
        out[f"{_AXES[i]}-{_AXES[j]}"] = {"centre": (hi + lo) / 2 + 0.0, "half_width": (hi - lo) / 2}
    return out


# --------------------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------------------
_PAIRS = ((0, 1), (1, 2), (2, 0))


_AXES = "xyz"


_STAGE_COLORS = ("tab:red", "tab:orange", "tab:blue", "tab:green", "tab:purple")


_TICKS = (-100, 0, 100)


def _ring(ax, F):
    a = np.linspace(0, 2 * np.pi, 181)
    ax.plot(F * np.cos(a), F * np.sin(a), "k--", lw=0.8)


def pair_plot(stages: dict, field_uT: float | None = None, title: str = ""):
    """The x-y, y-z and z-x pair plots of readings, one row per stage of calibration (up to five).

    ``stages`` maps a label to readings (N, 3) uT. Every panel has the same scale; a
    dashed circle of radius ``field_uT`` around the origin shows where the readings of a
    calibrated magnetometer lie.
    """
    import matplotlib.pyplot as plt

    if not 1 <= len(stages) <= len(_STAGE_COLORS):
        raise IMULabError(f"pair_plot draws 1 to {len(_STAGE_COLORS)} stages; got {len(stages)}")
    arrays = [np.asarray(m, float) for m in stages.values()]
    lim = 1.05 * max(float(np.abs(a).max()) for a in arrays)
    n = len(arrays)
    fig, axs = plt.subplots(n, 3, figsize=(10.5, 3.4 * n + 0.4), squeeze=False)
    for row, (label, m, col) in enumerate(zip(stages, arrays, _STAGE_COLORS[:n], strict=True)):
        for ax, (i, j) in zip(axs[row], _PAIRS, strict=True):
            ax.plot(m[:, i], m[:, j], ".", ms=1.2, color=col)
            if field_uT:
                _ring(ax, field_uT)
            ax.axhline(0, color="0.7", lw=0.5)
            ax.axvline(0, color="0.7", lw=0.5)
            ax.set_xlim(-lim, lim)
            ax.set_ylim(-lim, lim)
            ax.set_aspect("equal")
            ax.set_xlabel(f"m_{_AXES[i]} (uT)")
            ax.set_ylabel(f"m_{_AXES[j]} (uT)")
            ax.set_title(f"{label}: {_AXES[i]}-{_AXES[j]}", fontsize=9, color=col)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def sphere_view(stages: dict, field_uT: float | None = None, title: str = ""):
    """A 3D view of readings at several stages, with a wire sphere of radius ``field_uT`` at the origin."""
    if not 1 <= len(stages) <= len(_STAGE_COLORS):
        raise IMULabError(f"draws 1 to {len(_STAGE_COLORS)} stages; got {len(stages)}")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(6.5, 6))
    ax = fig.add_subplot(projection="3d")
    for (label, m), col in zip(stages.items(), _STAGE_COLORS[: len(stages)], strict=True):
        m = np.asarray(m, float)[::2]
        ax.plot(m[:, 0], m[:, 1], m[:, 2], ".", ms=1.2, color=col, label=label)
    if field_uT:
        u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 25), np.linspace(0, np.pi, 13))
        ax.plot_wireframe(field_uT * np.cos(u) * np.sin(v), field_uT * np.sin(u) * np.sin(v),
                          field_uT * np.cos(v), color="0.6", lw=0.4)
    allm = np.vstack([np.asarray(m, float) for m in stages.values()])
    lo, hi = allm.min(), allm.max()
    for setlim in (ax.set_xlim, ax.set_ylim, ax.set_zlim):
        setlim(lo, hi)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("m_x (uT)")
    ax.set_ylabel("m_y (uT)")
    ax.set_zlabel("m_z (uT)")
    ax.legend(loc="upper left", fontsize=8, markerscale=6)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig


def magnitude_plot(t, stages: dict, field_uT: float | None = None, title: str = ""):
    """The field magnitude ``|m|`` (uT) over time at several stages, and its histogram."""
    if not 1 <= len(stages) <= len(_STAGE_COLORS):
        raise IMULabError(f"draws 1 to {len(_STAGE_COLORS)} stages; got {len(stages)}")
    import matplotlib.pyplot as plt

    fig, (ax, axh) = plt.subplots(1, 2, figsize=(12, 3.6), width_ratios=(3, 1), sharey=True)
    for (label, m), col in zip(stages.items(), _STAGE_COLORS[: len(stages)], strict=True):
        r = np.linalg.norm(np.asarray(m, float), axis=1)
        ax.plot(t, r, lw=0.7, color=col, label=f"{label}: spread {100 * r.std() / r.mean():.1f} %")
        axh.hist(r, bins=60, orientation="horizontal", color=col, alpha=0.6)
    if field_uT:
        ax.axhline(field_uT, color="k", ls="--", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("|m| (uT)")
    axh.set_xlabel("readings")
    ax.legend(fontsize=8, loc="best")
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig


def show_distortion(hx: float = 20.0, hy: float = -10.0, hz: float = 0.0, scale_x: float = 1.2,
                    scale_y: float = 0.9, shear_xy: float = 0.0):
    """Draw :func:`distortion_demo`: the three circles true (dashed), raw (red) and after min/max (blue)."""
    return distortion_figure(hx, hy, hz, scale_x, scale_y, shear_xy).fig


def distortion_figure(hx: float = 20.0, hy: float = -10.0, hz: float = 0.0, scale_x: float = 1.2,
                      scale_y: float = 0.9, shear_xy: float = 0.0) -> Live:
    """:func:`show_distortion`'s figure, with an ``update(**values)`` for the sliders."""
    import matplotlib.pyplot as plt

    F = 50.0
    true = _great_circles(F)
    fig, axs = plt.subplots(1, 3, figsize=(11, 3.9))
    moving = []
    for ax, (i, j), k in zip(axs, _PAIRS, (2, 0, 1), strict=True):  # the circle about axis k lies in the i-j plane
        ax.plot(true[k][:, i], true[k][:, j], "k--", lw=0.8, label="true field")
        moving += ax.plot([], [], color="tab:red", lw=1.5, label="raw")
        moving += ax.plot([], [], color="tab:blue", lw=1.5, label="after min/max")
        moving += ax.plot([], [], "+", color="tab:red", ms=10, label="hard iron h (set)")
        ax.set_xlim(-115, 115)
        ax.set_ylim(-115, 115)
        ax.set_xticks(_TICKS)  # fixed ticks and layout keep a redraw fast (no tick search, no tight_layout)
        ax.set_yticks(_TICKS)
        ax.set_aspect("equal")
        ax.set_xlabel(f"m_{_AXES[i]} (uT)")
        ax.set_ylabel(f"m_{_AXES[j]} (uT)")
        ax.set_title(f"turn about {_AXES[k]}: {_AXES[i]}-{_AXES[j]} plane", fontsize=9)
    legend = axs[0].legend(fontsize=7, loc="lower left")
    title = fig.suptitle(" ", fontsize=9)
    fig.subplots_adjust(left=0.085, right=0.99, bottom=0.13, top=0.86, wspace=0.34)  # room for the y labels

    def update(hx, hy, hz, scale_x, scale_y, shear_xy):
        d = distortion_demo(hx, hy, hz, scale_x, scale_y, shear_xy, field_uT=F)
        for n, ((i, j), k) in enumerate(zip(_PAIRS, (2, 0, 1), strict=True)):
            raw, fixed, h = moving[3 * n: 3 * n + 3]
            raw.set_data(d["raw"][k][:, i], d["raw"][k][:, j])
            fixed.set_data(d["minmax"][k][:, i], d["minmax"][k][:, j])
            h.set_data([d["h"][i]], [d["h"][j]])
        h_est = d["calibration"].h
        title.set_text(f"hard iron set [{hx:.0f}, {hy:.0f}, {hz:.0f}] uT, min/max finds "
                       f"[{h_est[0]:.1f}, {h_est[1]:.1f}, {h_est[2]:.1f}] uT; spread of |m| "
                       f"{100 * d['spread_raw']:.1f} % raw, {100 * d['spread_minmax']:.1f} % after (field {F:g} uT)")

    update(hx, hy, hz, scale_x, scale_y, shear_xy)
    # the legend is drawn again over the curves that pass under it
    return Live(fig, update, moving=(*moving, legend, title))


def distortion_explorer():
    """Sliders for hard iron (three axes) and soft iron (two scales and a shear), drawing :func:`show_distortion`."""
    from .widgets import explorer, slider

    return explorer(
        distortion_figure,
        hx=slider(20.0, -60.0, 60.0, 1.0, "hard iron h_x", "uT"),
        hy=slider(-10.0, -60.0, 60.0, 1.0, "hard iron h_y", "uT"),
        hz=slider(0.0, -60.0, 60.0, 1.0, "hard iron h_z", "uT"),
        scale_x=slider(1.2, 0.6, 1.4, 0.02, "soft iron: scale x"),
        scale_y=slider(0.9, 0.6, 1.4, 0.02, "soft iron: scale y"),
        shear_xy=slider(0.0, -0.3, 0.3, 0.02, "soft iron: shear x-y"),
    )


# --------------------------------------------------------------------------------------
# 05 Magnetometer calibration
# --------------------------------------------------------------------------------------
def _sweep(ask):
    """The lessons' sweep (figure-8): the segment, the rows of its distinct magnetometer samples, those samples."""
    r, _ = ask.chosen()
    _needs_mag(r)
    sweep = ask.role("sweep")
    idx, _, m = evaluate.distinct_samples(sweep)
    return sweep, idx, m


def _stages(m) -> dict[str, tuple[str, np.ndarray]]:
    """The sweep's readings at each stage of calibration: ``{label: (name in values, readings)}``."""
    minmax = mag.calibrate_minmax(m, check="off")
    fit = mag.calibrate_ellipsoid(m, check="off")
    stages = {"raw": m, "hard iron only": m - minmax.h, "min/max": minmax.apply(m), "ellipsoid fit": fit.apply(m)}
    return {label: (label.replace(" ", "_").replace("/", ""), mc) for label, mc in stages.items()}


def _q1_coverage(ask):
    _, _, m = _sweep(ask)
    cov = coverage.coverage(m)
    worst = max(cov.pole_gap_deg, key=cov.pole_gap_deg.get)
    lines = [f"{len(m)} distinct readings; {cov.summary()}",
             f"the axis direction reached worst: {worst}, {cov.pole_gap_deg[worst]:.0f} deg from the nearest "
             "reading (min/max reads each axis's extremes, so it needs all six)",
             "min/max: " + (coverage.coverage_problem(cov, "minmax") or "good enough"),
             "ellipsoid fit: " + (coverage.coverage_problem(cov, "ellipsoid") or "good enough")]
    return lines, {"n": len(m), "fraction": cov.fraction, "pole_gap_deg": dict(cov.pole_gap_deg),
                   "worst_direction": worst}


def _q2_hard_iron(ask):
    _, _, m = _sweep(ask)
    h_mm = mag.calibrate_minmax(m, check="off").h
    h_fit = mag.calibrate_ellipsoid(m, check="off").h
    lines = [f"hard iron by min/max:   {_fmt3(np.round(h_mm, 2), '+.2f')} uT",
             f"hard iron by the fit:   {_fmt3(np.round(h_fit, 2), '+.2f')} uT",
             f"they differ by {np.linalg.norm(h_mm - h_fit):.2f} uT; min/max reads each axis from two samples"]
    return lines, {"h_minmax_uT": h_mm, "h_fit_uT": h_fit, "difference_uT": float(np.linalg.norm(h_mm - h_fit))}


def _q3_spread(ask):
    _, _, m = _sweep(ask)
    lines, values = [], {}
    for label, (name, mc) in _stages(m).items():
        s = 100 * coverage.magnitude_spread(mc)
        lines.append(f"{label:15s}: spread of |m| {s:5.2f} %")
        values[f"{name}_spread_pct"] = s
    lines.append("the spread std|m| / mean|m| is the measure of success: the true field has one length")
    return lines, values


def _q4_dip(ask):
    sweep, idx, m = _sweep(ask)
    _needs_reference(sweep)
    ok = np.all(np.isfinite(sweep.ref_quat[idx]), axis=1)
    if not ok.any():
        raise _Missing("no magnetometer sample in the sweep has a reference")
    if not ok.all():
        ask.notes.append(f"{int((~ok).sum())} readings without a reference left out of the dip")
    phi, theta, _ = quat_to_euler(sweep.ref_quat[idx[ok]])
    lines, values = [], {}
    for label, (name, mc) in _stages(m).items():
        dip = _deg(coverage.dip_angle(mc[ok], phi, theta))
        lines.append(f"{label:15s}: dip {dip.mean():5.1f} deg, spread {dip.std():5.2f} deg")
        values[f"{name}_dip_deg"], values[f"{name}_dip_spread_deg"] = float(dip.mean()), float(dip.std())
    lines.append("the dip is the same in every attitude, so a good calibration gives one dip")
    return lines, values


QUESTIONS = (("Did the sweep cover the sphere?", _q1_coverage),
             ("The hard-iron offset, by min/max and by the ellipsoid fit", _q2_hard_iron),
             ("How much calibration shrank the spread of |m|", _q3_spread),
             ("The dip angle after each calibration", _q4_dip))


def key(rec: Recording) -> dict[str, Answer]:
    """Lesson 05: coverage of the sweep, hard iron two ways, how much calibration shrank |m|, the dip angle."""
    return answer_key(rec, QUESTIONS)
