"""Synthetic EMG excitations, for users without measurements, to demonstrate EALS (issue 5,
item 7). Clearly labelled synthetic: the storage's name and metadata say so.

Construction, per EMG muscle group g (SPEC §2: the 15 muscles with EMG in the thesis):
1. the activation each string needs to carry its SLS tension with the Hill model (SPEC §5): the
   tendon length from the inverse tendon curve, the fibre length and pennation from the
   constant-height geometry (Eq 5.2-5.3), the fibre velocity from its time derivative, then
   a = (f_T / cos α - f_P) / (f_L f_V) (Eq 5.4), clipped to [0, 1]; the group's activation is
   the mean over its strings;
2. the excitation that gives this activation through the activation dynamics (Eq 5.1):
   u = a + τ(a, u) da/dt;
3. a co-contraction floor c added to every group (antagonists such as biceps and triceps long
   are both active in real recordings; the SLS optimum has none);
4. noise: seeded Gaussian, low-passed at `noise_cutoff_hz` (a slowly wandering envelope error
   like the trial-to-trial spread of processed EMG), amplitude `noise` (fraction of MVC);
5. clipped to [0, 1]. The `<group>_std` columns carry the noise level as the ±1σ band.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from shoulder_mj.dynamics import musculotendon as mt
from shoulder_mj.errors import InvalidParameterError
from shoulder_mj.model.definition import MuscleGroup, ShoulderModel
from shoulder_mj.names import EMG_MUSCLES
from shoulder_mj.io.storage import Storage

if TYPE_CHECKING:  # the run-time imports are in the functions: `import shoulder_mj` stays light
    from shoulder_mj.workflows.analysis import Analysis
    from shoulder_mj.dynamics.loadsharing import LoadSharingResult

SYNTHETIC_NAME = "SYNTHETIC EMG (not a measurement)"


def synthetic_excitations(result: LoadSharingResult, model: ShoulderModel,
                          lengths: np.ndarray, *, groups: tuple[str, ...] = EMG_MUSCLES,
                          co_contraction: float = 0.05, noise: float = 0.02,
                          noise_cutoff_hz: float = 2.0, seed: int = 0,
                          activation_time: float = 0.015, deactivation_time: float = 0.050,
                          ) -> Storage:
    """Excitations in [0, 1] on the SLS result's time base (construction in the module doc);
    `lengths` (n, n_strings) [m] are the result's string lengths along the motion."""
    from shoulder_mj.io.filtering import lowpass
    from shoulder_mj.dynamics.loadsharing import group_of

    for name, value in (("co_contraction", co_contraction), ("noise", noise)):
        if not (np.isfinite(value) and 0.0 <= value <= 0.5):
            raise InvalidParameterError(f"{name} must be in [0, 0.5], got {value}")
    unknown = [g for g in groups if g not in result.groups]
    if unknown:
        raise InvalidParameterError(f"no SLS forces for muscle groups {', '.join(unknown)}; "
                                    f"the result has {', '.join(result.groups)}")
    if result.failures:
        raise InvalidParameterError(f"the SLS result failed at {len(result.failures)} frames "
                                    f"(first at t = {result.failures[0][1]:g} s): synthetic EMG "
                                    "needs every frame solved")
    time = result.time
    activation = np.column_stack([
        np.mean([string_activation(model.muscles[g], result.forces[:, k] * count, time,
                                   lengths[:, k])
                 for k in columns], axis=0)
        for g in groups
        for columns in [[k for k, s in enumerate(result.string_names) if group_of(s) == g]]
        for count in [len(columns)]])
    rate = np.gradient(activation, time, axis=0)
    tau = np.where(rate > 0, activation_time * (0.5 + 1.5 * activation),
                   deactivation_time / (0.5 + 1.5 * activation))
    excitation = activation + tau * rate  # Eq 5.1 solved for u
    rng = np.random.default_rng(seed)
    sampling = (time.size - 1) / (time[-1] - time[0])
    wander = rng.normal(size=excitation.shape)
    if time.size > 30 and noise_cutoff_hz < sampling / 2:
        wander = lowpass(wander, sampling, noise_cutoff_hz).data
    wander *= noise / max(float(wander.std()), 1e-12)
    excitation = np.clip(excitation + co_contraction + wander, 0.0, 1.0)
    columns = ("time", *groups, *(f"{g}_std" for g in groups))
    data = np.column_stack([time, excitation, np.full(excitation.shape, noise)])
    metadata = {"synthetic": "yes", "source": f"{result.method} solution inverted through the "
                f"Hill model + co-contraction {co_contraction} + noise {noise} (seed {seed})",
                "units": "fraction of MVC"}
    return Storage(columns, data, False, SYNTHETIC_NAME, metadata)


def synthetic_emg(analysis: Analysis, *, co_contraction: float = 0.05, noise: float = 0.02,
                  seed: int = 0) -> Storage:
    """SYNTHETIC excitations of the EMG_MUSCLES from an SLS `analyze` result (construction in
    the module doc): co_contraction and noise as fractions of MVC, seeded noise."""
    from shoulder_mj.workflows.analysis import muscle_paths
    from shoulder_mj.dynamics.loadsharing import string_lengths

    lengths = string_lengths(muscle_paths(analysis.model, analysis.strings), analysis.result.q)
    return synthetic_excitations(analysis.result, analysis.model, lengths,
                                 co_contraction=co_contraction, noise=noise, seed=seed)


def string_activation(group: MuscleGroup, tension: np.ndarray, time: np.ndarray,
                      mt_length: np.ndarray) -> np.ndarray:
    """Activation a(t) in [0, 1] with which a Hill muscle of `group`'s parameters carries the
    group-scale tension [N] (a string's tension times the group's string count) at the
    musculotendon length l_MT(t) [m] (SPEC §5, Eq 5.2-5.4 solved for a)."""
    force = np.clip(tension / group.max_isometric_force, 0.0, None)
    table = np.linspace(0.9, 1.2, 3001)  # tendon strain -10 % .. 20 %: f_T monotone there
    tendon = np.interp(force, mt.tendon_force_length(table), table)
    fiber_along = np.maximum(mt_length - tendon * group.tendon_slack_length, 1e-6)
    height = group.optimal_fiber_length * np.sin(group.pennation_at_optimal)
    fiber = np.hypot(fiber_along, height) / group.optimal_fiber_length
    cos_pennation = fiber_along / (fiber * group.optimal_fiber_length)
    velocity = np.gradient(fiber, time) * group.optimal_fiber_length \
        / group.max_contraction_velocity
    active = mt.active_force_length(fiber) * mt.force_velocity(velocity)
    demand = force / cos_pennation - mt.passive_force_length(fiber)
    return np.clip(demand / np.maximum(active, 1e-6), 0.0, 1.0)
