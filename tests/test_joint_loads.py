"""The GH joint reaction of the default model and preset within the band of in-vivo-validated
models (issue 25): unloaded scapular-plane abduction, elbow extended, default SLS; the strings'
strength at their length (loadsharing module docstring)."""

from __future__ import annotations

import numpy as np
import pytest

from shoulder_mj.dynamics.loadsharing import MIN_STRENGTH, LoadSharing
from shoulder_mj.dynamics.musculotendon import active_force_length
from shoulder_mj.kinematics.rhythm import preset_motion
from shoulder_mj.model.muscle_paths import MusclePaths
from shoulder_mj.model.skeleton import Skeleton


@pytest.fixture(scope="module")
def paths(exported):
    return MusclePaths.from_file(exported["mjcf"])


@pytest.fixture(scope="module")
def abduction(generic_model):
    motion = preset_motion("scapular-abduction", skeleton=Skeleton(generic_model))
    return motion.time, motion.q, motion.qdot, motion.qddot


@pytest.fixture(scope="module")
def unloaded(generic_model, paths, abduction):
    return LoadSharing(generic_model, paths).sls(*abduction)


def at(result, degrees: float) -> float:
    return float(np.interp(np.radians(degrees), result.elevation, result.jrf))


def test_reaction_at_90_degrees_within_40_to_80_percent_body_weight(unloaded):
    share = at(unloaded, 90.0) / unloaded.body_weight
    assert 0.40 <= share <= 0.80  # measured 59.5 % (constant strength: 34.0 %)


def test_reaction_peaks_above_100_degrees_and_holds_at_120(unloaded):
    peak = np.degrees(unloaded.elevation[np.argmax(unloaded.jrf)])
    assert peak >= 100.0  # measured 105.8° (constant strength: 80.9°)
    assert at(unloaded, 120.0) >= 0.8 * at(unloaded, 90.0)  # measured 0.99


def test_two_kilograms_solved_at_every_frame_without_reserves(generic_model, paths, abduction):
    loaded = LoadSharing(generic_model, paths, hand_load_kg=2.0, reserves=False)
    result = loaded.sls(*abduction)  # strict: raises on any failed frame
    assert result.status == ("solved",) * len(result.time)
    assert np.all(result.multipliers >= 0.0) and np.all(result.forces >= 0.0)


def test_strength_is_the_hill_fibre_at_its_length(generic_model, paths, abduction):
    """s_k = f_L(l̃_M) cos α with the fibre geometry of Eq 5.3 and a tendon at slack length:
    l̃_M cos α = (l_MT - l_TS) / l_MO, l̃_M sin α = sin α_O, checked on the pennation triangle."""
    sharing = LoadSharing(generic_model, paths)
    mechanics = sharing.mechanics(*abduction)
    groups = [s.rsplit("_", 1)[0] for s in sharing.string_names]
    k = groups.index("deltoid_acromial")
    muscle = generic_model.muscles["deltoid_acromial"]
    for i in (0, 75, 150):
        length = paths.lengths(abduction[1][i])[k]
        along = length - muscle.tendon_slack_length  # fibre projected on the tendon
        across = muscle.optimal_fiber_length * np.sin(muscle.pennation_at_optimal)
        fibre = np.hypot(along, across)
        expected = active_force_length(fibre / muscle.optimal_fiber_length) * along / fibre
        assert mechanics.strength[i, k] == pytest.approx(max(expected, MIN_STRENGTH), rel=1e-12)
    assert np.all(mechanics.strength >= MIN_STRENGTH)
    assert np.all(mechanics.strength <= 1.0011)  # De Groote's f_L peaks at 1.0011
    constant = LoadSharing(generic_model, paths, strength="constant").mechanics(*abduction)
    assert np.all(constant.strength == 1.0)  # Eq 2.12 as printed: K PCSA at any length


def test_strength_changes_the_solution_where_fibres_are_off_optimal(unloaded, generic_model,
                                                                     paths, abduction):
    """The acromial deltoid's fibres are long at 20° (l̃_M ≈ 1.3): with its strength there it
    carries less of the arm than with K PCSA, other muscles more, and the reaction rises."""
    constant = LoadSharing(generic_model, paths, strength="constant").sls(*abduction)
    assert at(unloaded, 90.0) > 1.3 * at(constant, 90.0)  # measured 499 vs 285 N
