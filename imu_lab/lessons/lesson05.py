"""Lesson 05, magnetometer calibration: the distortion slider, the circle and sphere figures, the methods compared."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from .. import coverage, evaluate
from .. import magnetometer as mag
from ..coverage import _mag, magnitude_spread, offset_error, soft_iron_error
from ..magnetometer import calibrate_ellipsoid, calibrate_minmax
from ..recordings.recording import Recording
from ..rotations import quat_to_euler
from ..validate import IMULabError, numbers
from . import parts as lessons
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
# Is there a calibration sweep in this recording? (said before any fit is trusted)
# --------------------------------------------------------------------------------------
_HOW = ("to record one, hold the sensor with z horizontal and sweep it in a sideways figure-8 for 30 to 60 s while "
        "slowly turning yourself about the vertical, so that every axis points up and down, away from iron and magnets")


def _spans_text(spans) -> str:
    return ", ".join(f"{t0:.1f}-{t1:.1f} s (|m| {100 * off:+.0f} %)" for t0, t1, off in spans)


@dataclass(frozen=True, eq=False)
class SweepCheck:
    """What :func:`check_sweep` found: can the readings be calibrated, and can the fit be trusted?

    ``sweep``: the sensor was turned enough for an ellipsoid fit at all; ``problem``: why the
    coverage is too poor for a fit to be trusted ("" when it is good enough); ``spans``: the time
    spans ``(t0, t1, off)`` whose readings do not fit one ellipsoid with the rest; ``as_they_came``:
    the calibration that changes nothing, for the readings as they came.
    """

    coverage: coverage.Coverage
    sweep: bool
    problem: str
    spans: tuple
    as_they_came: mag.Calibration
    simulated: bool = False
    calm: np.ndarray | None = None
    reference: str = ""  # the field the spans are judged against (coverage.field_states' how)
    anchor: np.ndarray | None = None  # the readings of the rest before the sweep, if any

    @property
    def clean(self) -> bool:
        """A sweep that covers the sphere well enough and fits one ellipsoid."""
        return self.sweep and not self.problem and not self.spans

    def why(self) -> str:
        """Why a fit of these readings is not to be trusted ("" when it is)."""
        if not self.sweep:
            return "this recording has no calibration sweep"
        if self.problem:
            return f"its readings cover only {100 * self.coverage.fraction:.0f} % of the sphere of directions"
        return "its readings do not fit one ellipsoid (disturbed spans)" if self.spans else ""

    def field_strength(self, rec: Recording, m) -> float:
        """F (uT): :func:`imu_lab.lessons.field_strength` for a sweep; without one, the mean ``|m|`` as they came."""
        if self.sweep or rec.simulated:
            return lessons.field_strength(rec, m)
        F = float(np.mean(np.linalg.norm(m, axis=1)))
        print(f"field strength F: not known for this recording, and no sphere can be fitted without a sweep; the "
              f"readings as they came give a mean |m| of {F:.1f} uT")
        return F

    def true_distortion(self, rec: Recording, m, F: float) -> tuple[np.ndarray, np.ndarray]:
        """:func:`imu_lab.lessons.true_distortion` for a sweep; without one, or with disturbed spans, none, said."""
        if self.spans and not rec.simulated:
            print("true distortion: not known for this recording, and with disturbed spans in the sweep no fit of the "
                  "whole sweep can stand in for it: the comparison of min/max with it is skipped")
            return self.as_they_came.h, self.as_they_came.S
        if self.sweep or rec.simulated:
            return lessons.true_distortion(rec, m, F)
        print("true distortion: not known for this recording, and without a sweep no fit can stand in for it")
        return self.as_they_came.h, self.as_they_came.S

    def against_none(self, m, fit, phi, theta) -> str:
        """:func:`against_none` on the sweep, and, with disturbed spans, on the readings outside them too."""
        said = against_none(m, fit, phi, theta, None if self.spans else _halves(m, fit.field_uT))
        if not self.spans or self.calm is None or self.calm.sum() < 10:
            return said
        c = self.calm
        if fit.method == "ellipsoid fit" and not same_spans(fit.disturbed, self.spans):
            said += (f"\n(the fit left out {_spans_text(fit.disturbed) or 'no span'}, not the spans named above: it "
                     "calibrates another field than the one taken as undisturbed; calibrate_ellipsoid(m, F, t=t, "
                     "anchor=check.anchor) fits that one)")
        return (f"{said}\noutside the disturbed spans ({int(c.sum())} of {len(c)} readings): "
                + against_none(m[c], fit, phi[c], theta[c], _halves(m[c], fit.field_uT)))

    def needs_sweep(self, what: str) -> bool:
        """True if the readings can be calibrated at all; otherwise print that ``what`` is skipped."""
        if not self.sweep:
            print(f"Skipped: {what}: this recording has no calibration sweep.")
        elif "true distortion" in what and self.spans and not self.simulated:
            print(f"Skipped: {what}: its readings do not fit one ellipsoid (disturbed spans), so there is no stand-in "
                  "for the true distortion to hold min/max against.")
            return False
        return self.sweep

    def needs_clean(self, what: str) -> bool:
        """True for a sweep that covers the sphere and fits one ellipsoid; otherwise print that ``what`` is skipped.

        For an ``what`` that ends in "experiment", on a real recording, it also says what the errors are against.
        """
        if not self.clean:
            print(f"Skipped: {what}: it holds a sweep against its own fit, and {self.why()}.")
        elif not self.simulated and what.endswith("experiment"):  # its errors are against a stand-in
            print(f"{what[0].upper()}{what[1:]}: on a real recording the errors are against the fit of the whole "
                  "sweep, which stands in for the true distortion; they show how far each method moves from that fit, "
                  "and the fit's own row (0.00 % where it lands on it) has nothing to be held against: its "
                  "uncertainty is how far the two halves of the sweep disagree (above)")
        return self.clean


def check_sweep(t, m, rec: Recording | None = None, verbose: bool = True) -> SweepCheck:
    """Judge the sweep's distinct readings ``m`` (N, 3) uT at times ``t`` (N,) s before any fit is trusted.

    Prints (``verbose``) one plain sentence per finding: no calibration sweep (the sensor was hardly
    turned, or about one axis only) and which motion is missing; a coverage too poor for an ellipsoid
    fit; time spans whose readings do not fit one ellipsoid with the rest
    (``calibrate_ellipsoid(..., t=t)``: a magnet or iron near the sensor); or that the sweep is good.
    ``rec``, the recording, tells a simulated one (with a true distortion to compare with) from a real one.
    """
    cov = coverage.coverage(m)
    lim = coverage.COVERAGE_LIMITS["ellipsoid"]
    flat = cov.thickness < lim["thickness"]
    sweep = cov.spread_uT >= coverage.MIN_SPREAD_UT and cov.fraction >= lim["raise"] and not flat
    problem = coverage.coverage_problem(cov, "ellipsoid") if sweep else "no sweep"
    spans, lines, calm, how, anchor = (), [], None, "one", None
    if not sweep:
        if cov.spread_uT < coverage.MIN_SPREAD_UT:
            what = (f"the magnetometer readings hardly change (they spread over {cov.spread_uT:.2g} uT, where a sweep "
                    "of the Earth's field spreads over tens of uT): the sensor was hardly turned")
        elif flat:
            what = (f"the readings lie close to one plane (thickness {cov.thickness:.2f}): the sensor turned about one "
                    "axis only")
        else:
            what = f"the readings cover only {100 * cov.fraction:.0f} % of the sphere of directions"
        lines.append(f"No calibration sweep in this recording: {what}. A calibration needs the sensor turned every "
                     f"way; {_HOW}. The lesson goes on with the readings as they came (no calibration), where that "
                     "makes sense, and skips what needs a sweep")
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            anchor = _rest_readings(rec)
            cal = mag.calibrate_ellipsoid(m, t=t, check="off", anchor=anchor)
            spans, how = cal.disturbed, cal.reference
        t = np.asarray(t, float)
        calm = np.ones(len(t), dtype=bool)
        for t0, t1, _ in spans:
            calm &= (t < t0) | (t > t1)
        if problem:
            miss = ", ".join(cov.missing) or "none"
            lines.append(f"Poor coverage: the readings cover {100 * cov.fraction:.0f} % of the sphere of directions, "
                         f"under the {100 * lim['warn']:.0f} % an ellipsoid fit needs (regions missing: {miss}); this "
                         f"is no full calibration sweep, and a fit of it is not to be trusted ({_HOW}). The lesson "
                         "fits it anyway, to show the method, and holds it against the readings as they came")
        if spans and how == "one":
            lines.append(f"Disturbed: the readings do not fit one ellipsoid. In {len(spans)} time span(s), "
                         f"{_spans_text(spans)}, their calibrated |m| departs from the rest's by more than 10 % (a "
                         "magnet or iron near the sensor). No fit of the whole recording is to be trusted; "
                         "calibrate_ellipsoid(m, F, t=t) leaves those spans out, and the spread of |m| after it "
                         "shows whether what is left is round")
        elif spans:
            ref = ("the field the sensor saw at the rest before the sweep" if how == "anchor" else
                   "the field most of the sweep saw")
            tip = "" if how == "anchor" else "; a rest recorded before the sweep, away from magnets, would"
            lines.append(f"Disturbed: the readings do not fit one ellipsoid: the hard iron changed during the sweep "
                         f"(a magnet or iron near the sensor). In {len(spans)} time span(s), {_spans_text(spans)}, "
                         f"they do not fit {ref}, taken here as the undisturbed one. The readings alone cannot tell "
                         "which field is undisturbed (a magnet that rides along moves the centre of the sphere, not "
                         f"its radius){tip}. "
                         "No fit of the whole recording is to be trusted; calibrate_ellipsoid(m, F, t=t, "
                         "anchor=rest readings) leaves those spans out")
        if not problem and not spans:
            lines.append(f"A calibration sweep: the readings cover {100 * cov.fraction:.0f} % of the sphere of "
                         "directions, enough for an ellipsoid fit, and fit one ellipsoid (no disturbed span)")
    if verbose:
        for line in lines:
            print(line)
    none = mag.Calibration(h=np.zeros(3), S=np.eye(3), method="none (the readings as they came)")
    return SweepCheck(coverage=cov, sweep=sweep, problem=problem, spans=tuple(spans), as_they_came=none,
                      simulated=bool(rec is not None and rec.simulated), calm=calm, reference=how, anchor=anchor)


def same_spans(a, b) -> bool:
    """Do two lists of spans ``(t0, t1, off)`` name the same times (to 0.1 s)?"""
    return [(round(t0, 1), round(t1, 1)) for t0, t1, _ in a] == [(round(t0, 1), round(t1, 1)) for t0, t1, _ in b]


def _rest_readings(rec: Recording | None) -> np.ndarray | None:
    """The magnetometer readings of the recording's rest (its segment "rest"), or None."""
    if rec is None or rec.mag is None or "rest" not in (rec.segments or {}):
        return None
    return rec.segment("rest").mag


def _halves(m, F) -> tuple | None:
    """The ellipsoid fits of the two halves of ``m`` (by time), or None when they cannot be fitted."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return tuple(mag.calibrate_ellipsoid(x, F, check="off") for x in (m[: len(m) // 2], m[len(m) // 2:]))
    except IMULabError:
        return None


#: The two halves of a good sweep, fitted apart, agree on the hard iron within this fraction of F, and on S.
HALVES_AGREE = 0.10


def against_truth(part, fit, minmax, h_true, S_true, F: float, t, m) -> None:
    """Print how the fit holds against the true distortion (a simulation's), or the real counterpart.

    A real recording has no true distortion: the ellipsoid fit stands in for it, so its own error
    would read 0. Printed instead: how far fits of the two halves of the sweep (by time) agree.
    """
    if part.simulated:
        print(f"hard-iron error   : {np.linalg.norm(fit.h - h_true):.2f} uT = "
              f"{100 * offset_error(fit.h, h_true, F):.2f} % of F")
        print("true S = D^-1    :", np.round(S_true, 3).tolist())
        print(f"soft-iron error: fit {100 * soft_iron_error(fit.S, S_true):.2f} %, "
              f"min/max {100 * soft_iron_error(minmax.S, S_true):.2f} %; readings dropped by the fit: {fit.n_rejected}")
        print(f"up to a rotation (S^T S against the true one, what magnitudes can see): fit "
              f"{100 * _metric_error(fit.S, S_true):.2f} %, min/max {100 * _metric_error(minmax.S, S_true):.2f} %")
        return
    print("no true distortion to hold the fit against on a real recording; the real counterpart:")
    half, halves = len(m) // 2, _halves(m, F)
    if halves is None:
        print("the two halves of the sweep cannot be fitted apart (each needs readings from every direction)")
    else:
        a, b = halves
        dh, dS = offset_error(a.h, b.h, F), soft_iron_error(a.S, b.S)
        verdict = (f"within {100 * HALVES_AGREE:.0f} %: the halves agree, as the fits of a good sweep do"
                   if max(dh, dS) <= HALVES_AGREE else
                   f"more than {100 * HALVES_AGREE:.0f} %: the halves disagree, so this is not one good sweep and no "
                   "fit of it is to be trusted")
        print(f"the two halves of the sweep ({t[0]:.0f}-{t[half - 1]:.0f} s and {t[half]:.0f}-{t[-1]:.0f} s), "
              f"fitted apart: hard irons {np.linalg.norm(a.h - b.h):.2f} uT apart ({100 * dh:.1f} % of F), soft "
              f"irons {100 * dS:.1f} % apart; {verdict}")
    left = f", and {len(fit.disturbed)} disturbed time span(s) left out" if fit.disturbed else ""
    print(f"min/max against the fit: soft iron {100 * soft_iron_error(minmax.S, fit.S):.2f} % apart; readings "
          f"dropped by the fit: {fit.n_rejected}{left}")


def against_none(m, fit, phi, theta, halves=None) -> str:
    """One sentence: is ``fit`` better than no calibration on the sweep (spread of |m| and of the dip)?

    ``halves``: the fits of the two halves of the sweep (:func:`_halves`); a correction smaller than
    their disagreement (hard iron as a fraction of F, soft iron as :func:`soft_iron_error` from I)
    is within the fit's own uncertainty, and no clear gain.
    """
    if fit.method.startswith("none"):
        return ("no fit (no calibration sweep): the readings as they came are all there is; min/max (and its hard "
                "iron alone) needs a sweep too, and on readings that were hardly turned it means nothing")
    s0, s1 = magnitude_spread(m), magnitude_spread(fit.apply(m))
    d0, d1 = (np.degrees(coverage.dip_spread(x, phi, theta)) for x in (m, fit.apply(m)))
    said = (f"the fit takes the spread of |m| from {100 * s0:.2f} % to {100 * s1:.2f} %, that of the dip from "
            f"{d0:.2f} to {d1:.2f} deg")
    rounder, steadier = s1 < s0, d1 <= d0 + 0.02
    if rounder and steadier and halves is not None and fit.field_uT:
        a, b = halves
        dh, dS = offset_error(a.h, b.h, fit.field_uT), soft_iron_error(a.S, b.S)
        ch, cS = offset_error(fit.h, np.zeros(3), fit.field_uT), soft_iron_error(fit.S, np.eye(3))
        if ch <= dh and cS <= dS:
            return (f"{said}: no clear gain over no calibration: the fit moves the readings less (hard iron "
                    f"{100 * ch:.1f} % of F, soft iron {100 * cS:.1f} % from none) than its two halves disagree "
                    f"({100 * dh:.1f} % and {100 * dS:.1f} %), so the gain is within the fit's own uncertainty")
    if rounder and steadier:
        return f"{said}: better than no calibration"
    if rounder or steadier:
        return (f"{said}: no clear gain over no calibration (the readings as they came), one measure better, the "
                "other worse; do not trust it for a heading without a check (lesson 06 shows the heading both ways)")
    return (f"{said}: on this recording it is worse than no calibration (the readings as they came); do not use it "
            "for a heading (lesson 06 shows the heading both ways)")


# --------------------------------------------------------------------------------------
# The slider experiment's answers (instructor version and answer key only)
# --------------------------------------------------------------------------------------
_SLIDER_SETTINGS = {"h_x 20, scales 1 and 1  ": {"hx": 20.0}, "h_x 40, scales 1 and 1  ": {"hx": 40.0},
                    "h_x 40, scales 1.3 and 1": {"hx": 40.0, "scale_x": 1.3}}


def _slider_lines() -> tuple[list[str], dict]:
    lines, values = [], {}
    for label, kw in _SLIDER_SETTINGS.items():
        d = distortion_demo(**{"scale_x": 1.0, "scale_y": 1.0, **kw})
        shapes = "; ".join(f"{plane} ({s['centre'][0]:+.0f}, {s['centre'][1]:+.0f}) {s['half_width'][0]:.0f} x "
                           f"{s['half_width'][1]:.0f}" for plane, s in circle_shapes(d["raw"]).items())
        lines.append(f"{label}: centre and half-widths (uT): {shapes}; after min/max spread "
                     f"{100 * d['spread_minmax']:.2f} %")
        values[label.strip()] = float(d["spread_minmax"])
    for kw in ({"shear_xy": s} for s in (0.0, 0.1, 0.2)):
        d = distortion_demo(**kw)
        err = np.linalg.norm(d["calibration"].h - d["h"])
        lines.append(f"shear {kw['shear_xy']:.1f} (scales 1.2 and 0.9): spread of |m| after min/max "
                     f"{100 * d['spread_minmax']:.2f} %, offset error {err:.2f} uT")
        values[f"shear_{kw['shear_xy']:.1f}_spread"] = float(d["spread_minmax"])
    d = distortion_demo(hx=40.0, scale_x=1.3, scale_y=1.0, shear_xy=0.2)
    lines.append(f"shear 0.2 with h_x 40 and scales 1.3 and 1: spread of |m| after min/max "
                 f"{100 * d['spread_minmax']:.2f} %")
    lines.append("(1) h_x moves the x-y and z-x curves along x, the y-z curve stays, no size changes; (2) scale x "
                 "stretches the same two curves along x into ellipses, min/max makes them round again; (3) a shear "
                 "turns the ellipse: a scale per axis cannot make it round, the offset is still found")
    return lines, values


def slider_answers() -> None:
    """Print the computed answers to the slider questions (the curves' centres and sizes, the spread after min/max)."""
    for line in _slider_lines()[0]:
        print(line)


# --------------------------------------------------------------------------------------
# The exercise: the course's min/max calibration, checked on fresh random sweeps
# --------------------------------------------------------------------------------------
def course_minmax(m) -> tuple[np.ndarray, np.ndarray]:
    """The exercise's reference: ``(h, s)``, the course's hard iron (uT, (3,)) and per-axis scale ``S_ii`` ((3,)),
    from :func:`imu_lab.magnetometer.calibrate_minmax`."""
    cal = calibrate_minmax(m, check="off")
    return cal.h, np.diag(cal.S).copy()


def fresh_sweeps(n: int = 6, rng=None, truth: bool = False) -> list:
    """``n`` simulated sweeps (N, 3) uT, new at every call (``rng``: a numpy Generator, unseeded if None).

    Each has its own field (25 to 65 uT), hard iron (up to 60 uT per axis), gain per axis (0.7 to 1.3), noise
    (0.3 uT) and number of readings (40 to 400) in directions bunched towards a random side of the sphere; the six
    axis directions are always among them, so every axis's extremes are reached, as min/max needs. ``truth``: each
    item is ``(m, h, half_widths)`` instead, with the true hard iron and ``F * gain`` per axis (uT), for tests.
    """
    rng = np.random.default_rng() if rng is None else rng
    out = []
    for _ in range(int(n)):
        F, h, gain = rng.uniform(25.0, 65.0), rng.uniform(-60.0, 60.0, 3), rng.uniform(0.7, 1.3, 3)
        k = int(rng.integers(40, 401))
        u = rng.standard_normal((k, 3)) + rng.uniform(-1.5, 1.5, 3)
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        u = np.insert(u, np.sort(rng.integers(0, k + 1, 6)), np.vstack([np.eye(3), -np.eye(3)]), axis=0)
        m = F * u * gain + h + rng.normal(0.0, 0.3, u.shape)
        out.append((m, h, F * gain) if truth else m)
    return out


# --------------------------------------------------------------------------------------
# The figure-8 sweep, drawn from the recording
# --------------------------------------------------------------------------------------
def sweep_motion(sweep, idx=None, m=None, title: str = ""):
    """``sweep`` is a :class:`Sweep` (then ``idx`` and ``m`` are taken from it) or the sweep's Recording.

    The sweep as a motion: the tips of the body's x and z axes in the world frame (from the reference attitude,
    or, without one, the vertical seen from the body, from the accelerometer) and the field's direction in the
    sensor frame (the readings seen from the centre of a sphere fitted to them), coloured by time."""
    import matplotlib.pyplot as plt

    from ..rotations import quat_to_matrix

    if isinstance(sweep, Sweep):
        sweep, idx, m = sweep.segment, sweep.idx, sweep.m
    idx = np.asarray(idx)
    t = sweep.t[idx] - sweep.t[idx][0]
    fig = plt.figure(figsize=(11, 5.2))
    ax1 = fig.add_subplot(1, 2, 1, projection="3d")
    ok = (np.all(np.isfinite(sweep.ref_quat[idx]), axis=1) if sweep.ref_quat is not None
          else np.zeros(len(idx), dtype=bool))
    if ok.sum() > 10:
        R = quat_to_matrix(sweep.ref_quat[idx[ok]])
        for col, name, c in ((0, "body x", "tab:red"), (2, "body z", "tab:blue")):
            ax1.plot(*R[:, :, col].T, lw=0.8, color=c, label=f"tip of {name}")
        ax1.set_title("the motion: body axes in the world frame (reference attitude)", fontsize=9)
        ax1.set_xlabel("north")
        ax1.set_ylabel("west")
        ax1.set_zlabel("up")
        ax1.legend(fontsize=8, loc="upper left")
    else:
        g = sweep.acc[idx] / np.linalg.norm(sweep.acc[idx], axis=1, keepdims=True)
        ax1.scatter(*g.T, c=t, s=2, cmap="viridis")
        ax1.set_title("the motion: the vertical seen from the body (accelerometer)", fontsize=9)
        ax1.set_xlabel("x")
        ax1.set_ylabel("y")
        ax1.set_zlabel("z")
    ax2 = fig.add_subplot(1, 2, 2, projection="3d")
    u = m - coverage.sphere_fit(m)[0]
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    sc = ax2.scatter(*u.T, c=t, s=2, cmap="viridis")
    ax2.set_title("the field's direction in the sensor frame filling the sphere", fontsize=9)
    ax2.set_xlabel("x")
    ax2.set_ylabel("y")
    ax2.set_zlabel("z")
    for ax in (ax1, ax2):
        for setlim in (ax.set_xlim, ax.set_ylim, ax.set_zlim):
            setlim(-1.05, 1.05)
        ax.set_box_aspect((1, 1, 1))
    fig.colorbar(sc, ax=ax2, shrink=0.6, label="time in the sweep (s)")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------------------
# The core lesson's calibration and its judgement
# --------------------------------------------------------------------------------------
def _metric_error(S_est, S_true) -> float:
    """How far ``S_est^T S_est`` is from ``S_true^T S_true`` (relative, Frobenius): the part of a soft-iron
    correction that field magnitudes can see (a rotation ``S -> R S`` leaves every ``|S (m - h)|`` unchanged)."""
    a, b = np.asarray(S_est, float), np.asarray(S_true, float)
    A, B = a.T @ a, b.T @ b
    return float(np.linalg.norm(A - B) / np.linalg.norm(B))


def calibrate(rec: Recording, check, m=None, t=None) -> tuple[mag.Calibration, mag.Calibration]:
    """Both calibrations of the sweep ``m`` (N, 3) uT at times ``t``, printed: ``(minmax, fit)``. ``check`` is a
    :class:`Sweep` (then ``m`` and ``t`` come from it) or its :class:`SweepCheck`.

    Min/max (:func:`~imu_lab.magnetometer.calibrate_minmax`, the course's r) and the ellipsoid fit
    (:func:`~imu_lab.magnetometer.calibrate_ellipsoid` with ``t``, no field given, so that the sensor's own scale is
    kept). Without a sweep both are the readings as they came. A simulated recording's true distortion is printed
    beside them; on a real one the fits of the two halves of the sweep stand in as the fit's uncertainty.
    """
    if isinstance(check, Sweep):
        check, m, t = check.check, check.m, check.t
    if not check.sweep:
        print("no calibration sweep: both calibrations are the readings as they came (none)")
        return check.as_they_came, check.as_they_came
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            minmax = calibrate_minmax(m, check="off")
        except IMULabError as err:
            print(f"min/max: {err}; it stands at the readings as they came")
            minmax = check.as_they_came
        fit = calibrate_ellipsoid(m, t=t, anchor=check.anchor, check="off")
    r_mm, r_fit = _minmax_radius(m, minmax), _fit_radius(m, fit)
    print(f"min/max: h = {_fmt3(minmax.h, '+.2f')} uT, S_ii = {_fmt3(np.diag(minmax.S), '.3f')} (at the course's "
          f"common radius r = {r_mm:.1f} uT; rescaled to the fit's radius {r_fit:.1f} uT: "
          f"{_fmt3(np.diag(minmax.S) * r_fit / r_mm, '.3f')})")
    print(f"fit    : h = {_fmt3(fit.h, '+.2f')} uT, S = {np.round(fit.S, 3).tolist()}")
    if rec.simulated:
        h_true, S_true = lessons.true_distortion(rec, m, 1.0)
        scale = float(np.linalg.det(S_true) ** (1 / 3)) / float(np.linalg.det(fit.S) ** (1 / 3))
        print(f"true (simulated): h = {_fmt3(h_true, '+.2f')} uT, S = D^-1 = {np.round(S_true, 3).tolist()}")
        print(f"hard-iron error: min/max {np.linalg.norm(minmax.h - h_true):.2f} uT, fit "
              f"{np.linalg.norm(fit.h - h_true):.2f} uT")
        print(f"soft iron against D^-1 (both at its scale): fit {100 * soft_iron_error(scale * fit.S, S_true):.2f} %, "
              f"up to a rotation {100 * _metric_error(scale * fit.S, S_true):.2f} % (a fit of magnitudes cannot see a "
              "rotation: it returns the symmetric S)")
    else:
        halves = _halves(m, None)
        if halves is None:
            print("the two halves of the sweep cannot be fitted apart (each needs readings from every direction)")
        else:
            a, b = halves
            print(f"no true distortion on a real recording; the two halves of the sweep, fitted apart: hard irons "
                  f"{np.linalg.norm(a.h - b.h):.2f} uT apart, soft irons {100 * soft_iron_error(a.S, b.S):.1f} % apart")
    if fit.disturbed:
        print(f"the fit left out {len(fit.disturbed)} disturbed time span(s): {_spans_text(fit.disturbed)}")
    return minmax, fit


def _minmax_radius(m, minmax) -> float:
    """The radius r min/max scales every axis's half-range to (the length of the vector of the half-ranges)."""
    peak = np.abs(np.asarray(m, float) - minmax.h).max(axis=0)
    return float(np.mean(np.diag(minmax.S) * peak))


def _fit_radius(m, fit) -> float:
    """The median |m| after the ellipsoid fit (the sensor's own scale)."""
    return float(np.median(np.linalg.norm(fit.apply(m), axis=1)))


def judge(sweep, idx=None, m=None, check=None, minmax=None, fit=None) -> None:
    """The spread of |m| and of the dip over the sweep after each calibration, and the verdict against none.
    ``judge(sw, minmax, fit)`` with a :class:`Sweep`, or ``judge(segment, idx, m, check, minmax, fit)``."""
    if isinstance(sweep, Sweep):
        minmax, fit = idx, m
        sweep, idx, m, check = sweep.segment, sweep.idx, sweep.m, sweep.check
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        phi, theta = lessons.tilt_at(sweep, idx)
    rows = [("raw", m)] + ([("hard iron only", m - minmax.h), ("min/max", minmax.apply(m)),
                            ("ellipsoid fit", fit.apply(m))] if check.sweep else [])
    for name, mc in rows:
        dip = np.degrees(coverage.dip_angle(mc, phi, theta))
        print(f"{name:15s}: spread of |m| {100 * magnitude_spread(mc):5.2f} %; "
              f"dip {dip.mean():5.1f} deg, spread {dip.std():5.2f} deg")
    if check.sweep:
        F = float(np.median(np.linalg.norm(fit.apply(m), axis=1)))
        print(check.against_none(m, replace(fit, field_uT=F), phi, theta))


#: Where the lesson judges a calibration against the World Magnetic Model unless the student says otherwise.
TU_BERLIN = (52.51, 13.33)


def against_wmm(rec: Recording, part, check, fit, m, latitude_deg: float, longitude_deg: float = None,
                place: str = "") -> None:
    """Print the calibrated ``|m|`` of the sweep and the dip at rest (accelerometer tilt) against the WMM's field.

    ``against_wmm(rec, part, sw, fit, LAT, LON, PLACE)`` with a :class:`Sweep` ``sw``, or
    ``against_wmm(rec, part, check, fit, m, LAT, LON, PLACE)`` with its check and readings.

    ``fit`` must keep the sensor's own scale (an ellipsoid fit without ``field_uT``); ``place`` names the location.
    """
    from ..earth_field import expected_field
    from ..tilt import tilt_exact

    if isinstance(check, Sweep):
        m, latitude_deg, longitude_deg, place = check.m, m, latitude_deg, (longitude_deg or place)
        check = check.check
    f = expected_field(latitude_deg, longitude_deg)
    print(f"the model at {place or 'the place set'}: {f}")
    calm = check.calm if check.spans and check.calm is not None and check.calm.sum() >= 10 else slice(None)
    r = float(np.median(np.linalg.norm(fit.apply(m[calm]), axis=1)))
    if rec.simulated:
        from ..recordings.simulate import BERLIN

        print(f"this recording is simulated: its field is the simulator's setting, |B| = {BERLIN.total_uT:g} uT, dip "
              f"{BERLIN.dip_deg:g} deg ({place_label(BERLIN)}), not the model's: the comparison below is against the "
              f"model all the same; against the setting, |m| is off by {r - BERLIN.total_uT:+.1f} uT")
    else:
        print("a real recording: the model is right for it only if it was made at the place set (change latitude and "
              "longitude to where it was made)")
    what = "calibrated (ellipsoid fit, the sensor's own scale)" if check.sweep else "as they came (no sweep)"
    what += ", outside the disturbed spans" if check.spans else ""
    print(f"median |m| over the sweep, {what}: {r:.1f} uT against the model's {f.total_uT:.1f} uT: "
          f"{r - f.total_uT:+.1f} uT ({100 * (r / f.total_uT - 1):+.0f} %)")
    rest = rec.segment(part.rest)
    i_r, _, m_r = evaluate.distinct_samples(rest)
    moving = float(np.degrees(np.linalg.norm(rest.gyr, axis=1).mean())) if rest.gyr is not None else 0.0
    phi, theta = tilt_exact(rest.acc[i_r].mean(axis=0))
    dip = float(np.degrees(coverage.dip_angle(fit.apply(m_r.mean(axis=0)), phi, theta)))
    still = "" if moving < 5 else (f" (the segment is not still: the gyro reads {moving:.0f} deg/s on average, so "
                                   "the accelerometer's tilt, and this dip, are off)")
    print(f"dip at rest ({part.rest}, tilt from the accelerometer): {dip:.1f} deg against the model's "
          f"{f.dip_deg:.1f} deg: {dip - f.dip_deg:+.1f} deg{still}")
    near = abs(r / f.total_uT - 1) <= 0.10 and abs(dip - f.dip_deg) <= 5 and not still
    if not check.sweep:
        print("no calibration here (no sweep): the readings as they came stand against the model, and a difference "
              "shows what a calibration would have to correct, not how good one is")
    elif not check.clean:
        print(f"the calibration itself is not to be trusted here ({check.why()}): whatever the numbers above, they do "
              "not judge it")
    elif rec.simulated:
        print(("within 10 % and 5 deg" if near else "more than 10 % or 5 deg") + " of the model: the simulated field "
              "was only set near the model's values, so this measures how far the setting lies from the model as "
              "much as the calibration; the difference from the setting, above, judges the calibration")
    elif near:
        print("within 10 % and 5 deg of the model: as near as a field indoors, bent by the building's steel, can be "
              "expected to come")
    else:
        print("more than 10 % or 5 deg from the model: the calibration's scale, the place set, or steel near the "
              "sensor (indoors it changes the field by several uT and the dip by degrees) is to blame; the model "
              "alone cannot tell which")


def place_label(field) -> str:
    """The simulator's place, readable inside parentheses: ``"Berlin (approximate WMM values)"`` becomes
    ``"set near the WMM's values for Berlin"``."""
    place = str(getattr(field, "place", "") or "")
    if "(" in place and "WMM" in place:
        return f"set near the WMM's values for {place.split('(')[0].strip()}"
    return place.replace("(", "").replace(")", "")


class Sweep(NamedTuple):
    """The figure-8 sweep as one object: ``segment`` (the Recording of ``part.sweep``), ``idx`` (the indices of its
    distinct magnetometer samples), ``t`` (their times, s), ``m`` (their readings (N, 3), uT) and ``check``
    (:func:`check_sweep`'s verdict). A named tuple, so ``segment, idx, t, m, check = the_sweep(...)`` works too."""

    segment: Recording
    idx: np.ndarray
    t: np.ndarray
    m: np.ndarray
    check: SweepCheck


def the_sweep(rec: Recording, part, verbose: bool = True) -> Sweep:
    """The figure-8 sweep of ``rec`` (``part.sweep``), its magnetometer's own samples and their check, in one call,
    as one :class:`Sweep` (a recording at the accelerometer's rate repeats each magnetometer sample; only the
    distinct ones are kept); :func:`check_sweep`'s verdict is printed."""
    sweep = rec.segment(part.sweep)
    idx, t8, m = evaluate.distinct_samples(sweep)
    return Sweep(sweep, idx, t8, m, check_sweep(t8, m, rec, verbose=verbose))


def _q5_slider(ask):
    return _slider_lines()


def _q6_exercise(ask):
    _, _, m = _sweep(ask)
    h, s = course_minmax(m)
    lines = [f"the course's min/max on the sweep: h = {_fmt3(np.round(h, 2), '+.2f')} uT, "
             f"S_ii = {_fmt3(np.round(s, 3), '.3f')}",
             "h_i = (max m_i + min m_i) / 2; S_ii = r / max|m_i - h_i|, r = sqrt(sum of the three max|m_i - h_i|^2)"]
    return lines, {"h_uT": h, "s": s}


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
             ("The dip angle after each calibration", _q4_dip),
             ("The slider experiment: the curves' centres and sizes, and the spread after min/max", _q5_slider),
             ("The exercise: the course's min/max hard iron and per-axis scale of the sweep", _q6_exercise))


def key(rec: Recording) -> dict[str, Answer]:
    """Lesson 05: coverage of the sweep, hard iron two ways, how much calibration shrank |m|, the dip angle, the
    slider experiment and the exercise."""
    return answer_key(rec, QUESTIONS)
