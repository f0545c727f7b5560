"""The choices and defaults the commands offer: motion presets, estimators, methods, the filter
and control defaults. Plain Python (no numerical library), so that the command line knows every
command and option without importing the stages that use them (``shoulder-mj --help`` starts
in a fraction of a second); those stages import them from here. Imports nothing of the package.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Preset:
    """A standard motion: humerothoracic elevation from the rest posture in a vertical plane at
    ``plane_of_elevation`` [rad] from the frontal plane toward anterior (None: the model's
    scapular plane), elbow extended, forearm neutral (`kinematics.rhythm.preset_motion`)."""

    name: str
    plane_of_elevation: float | None
    description: str


PRESETS: dict[str, Preset] = {p.name: p for p in (
    Preset("scapular-abduction", None, "elevation in the scapular plane (SPEC §4)"),
    Preset("frontal-abduction", 0.0, "abduction in the frontal plane"),
    Preset("sagittal-flexion", math.pi / 2, "forward flexion in the sagittal plane"),
)}

GH_ESTIMATORS: tuple[str, ...] = ("trial-model", "per-frame")
"""Estimators of a missing GH: the whole-trial model fit (``estimate_gh_trial``, default) and
Eq 4.3–4.5 frame by frame (``gh_estimation.estimate_gh``)."""

CLAVICLE_ROTATIONS: tuple[str, ...] = ("rhythm", "zero")
"""sc_axial_rotation in marker IK, which no marker sees: held at the Ludewig rhythm's value at
the measured humerothoracic elevation (the default, first) or at 0 (`kinematics.motion_capture`;
docs/kinematics.md "Identifiability": at 0 the acromioclavicular angles must undo the clavicle's
posterior rotation and reach their bounds above ~120° of elevation)."""

DEFAULT_CUTOFF = 6.0
"""[Hz] cut-off of ``smooth_motion`` (zero-phase 4th-order Butterworth, forward and backward):
the usual choice for human arm motion sampled at 100 Hz (Winter 2009, ch. 3: most movement
energy lies below 6 Hz)."""

DERIVATIVE_CUTOFF = 4.0
"""[Hz] cut-off of the q whose differences give ``smooth_motion``'s q̇ and q̈ (at most its q's
cut-off): differentiating twice weights a band by f⁴, and a lower cut-off for the derivatives
than for the positions is the strategy Giakas & Baltzopoulos (1997, J Biomech 30:851) found
optimal. On the 12 trials of Seth et al. (2019) the arm's inertial load above 4 Hz made most of
the frames with a GH-reaction jump > 5 %BW (169 → 48 without it) and agreed less with the EMG
than the rest (SLS's r rose on 7 trials without it, fell on 2); a fast movement needs more
(SHRUG23, a 0.2 s jerk of the arm: 6 Hz). docs/real_subject.md §5."""

METHODS: tuple[str, ...] = ("sls", "eals")
"""Load-sharing criteria: SLS (Eq 2.12) and EMG-assisted EALS (Eq 6.6)."""

STRENGTHS: tuple[str, ...] = ("force-length", "constant")
"""A string's strength in load sharing: K PCSA f_L cos α at its length, or K PCSA (Eq 2.12 as
the thesis prints it); s_k of `dynamics.loadsharing`'s docstring."""

GH_CHOICES: tuple[str, ...] = ("6dof", "3dof", "both")
"""GH joints of the muscle-driven scenario: six-DOF, ideal ball joint, or both."""

SCENARIO_ELEMENTS = 5000
"""Humeral head surface elements of the scenario's contact model (`forward.simulate`
SCENARIO_CONTACT: force error 0.33 % at the arm weight, 0.05 % at 370 N)."""

CONTROL_PERIOD = 1e-3
"""[s] between solves of the tension QP in the scenario (`MuscleTracking.control_period`):
every 1 ms step. Longer periods hold the tensions (zero-order) and run faster (six-DOF 1.8×
at 5 ms) but let the rotations drift: largest orientation error over the 7.2 s abduction
1.5e-3 rad at 1 ms, 2.2e-2 at 5 ms, 5.1e-2 at 10 ms, the contact force within 1 %
(benchmarks/README_simulate.md)."""
