"""The lessons' apparatus: what each notebook uses beside the estimators.

One module per lesson holds that lesson's studies, figures, sliders, self-checks and answer
key (``lesson03`` for lesson 03); the rest is shared:

================  ================================================================
module            what it holds
================  ================================================================
``lessonNN``      lesson NN's studies, figures, sliders and answer key
``parts``         ``choose``: which part of any recording stands in for each of the
                  simulated session's segments, and what a truth-less recording skips
``selfcheck``     the exercises' self-checks (``imu_lab.check``)
``widgets``       the sliders' common shape
``figures``       colours and figure helpers the lessons share
``assess``        the answer keys of every lesson, by lesson number
================  ================================================================

Estimator modules never import from here.
"""

from .parts import (
    Parts,
    bias_lab,
    choose,
    field_strength,
    fill_reference_gaps,
    linear_acceleration,
    noise_density,
    peak_speed,
    reference_rates,
    simulator_calibration,
    tilt_at,
    true_distortion,
    z_up,
)

__all__ = [
    "Parts",
    "bias_lab",
    "choose",
    "field_strength",
    "fill_reference_gaps",
    "linear_acceleration",
    "noise_density",
    "peak_speed",
    "reference_rates",
    "simulator_calibration",
    "tilt_at",
    "true_distortion",
    "z_up",
]
