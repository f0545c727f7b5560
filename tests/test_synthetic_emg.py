"""Synthetic excitations (issue 5, item 7): labelled synthetic, in [0, 1], reproducible, and the
Hill inversion gives back the SLS tensions of the active muscles it was built from."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from shoulder_mj.errors import InvalidParameterError
from shoulder_mj.export import MJCF_FILE, export_model
from shoulder_mj.dynamics.loadsharing import (LoadSharing, emg_tendon_forces, group_of,
                                              string_lengths)
from shoulder_mj.model.muscle_paths import MusclePaths
from shoulder_mj.names import EMG_MUSCLES
from shoulder_mj.kinematics.rhythm import preset_motion
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.workflows.synthetic_emg import (SYNTHETIC_NAME, string_activation,
                                                 synthetic_excitations)


@pytest.fixture(scope="module")
def sls_case(generic_model, tmp_path_factory):
    paths = MusclePaths.from_file(
        export_model(generic_model, tmp_path_factory.mktemp("m"), 1)[MJCF_FILE])
    skeleton = Skeleton(generic_model)
    motion = preset_motion("sagittal-flexion", duration=3.0, samples=61, skeleton=skeleton)
    result = LoadSharing(generic_model, paths, skeleton).sls(
        motion.time, motion.q, motion.qdot, motion.qddot)
    return result, paths, string_lengths(paths, motion.q)


def test_labelled_bounded_and_reproducible(generic_model, sls_case):
    result, _, lengths = sls_case
    a = synthetic_excitations(result, generic_model, lengths, seed=4)
    b = synthetic_excitations(result, generic_model, lengths, seed=4)
    assert a.name == SYNTHETIC_NAME and a.metadata["synthetic"] == "yes"
    assert a.columns == ("time", *EMG_MUSCLES, *(f"{g}_std" for g in EMG_MUSCLES))
    values = a.data[:, 1:1 + len(EMG_MUSCLES)]
    assert values.min() >= 0.0 and values.max() <= 1.0
    np.testing.assert_array_equal(a.data, b.data)
    assert not np.array_equal(a.data, synthetic_excitations(result, generic_model, lengths,
                                                            seed=5).data)


def test_hill_model_gives_back_the_sls_tensions(generic_model, sls_case):
    """Without co-contraction and noise, the excitations drive the Hill model to the SLS
    tensions of the strings that carry load, wherever the Hill muscle can carry them (activation
    demand above 0: the SLS force above the passive one; and below 0.95: SLS bounds force by
    K · PCSA alone, the Hill model also by its force-length curve), within 15 %."""
    result, paths, lengths = sls_case
    exc = synthetic_excitations(result, generic_model, lengths, co_contraction=0.0, noise=0.0)
    u = {g: exc.column(g) for g in ("brachialis", "deltoid_clavicular", "biceps_long")}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        tendon = emg_tendon_forces(generic_model, result.time, paths.string_names, lengths, u)
    middle = slice(10, -10)  # away from the differentiated ends
    checked = 0
    for k, name in enumerate(tendon.strings):
        column = paths.string_names.index(name)
        sls = result.forces[middle, column]
        demand = string_activation(generic_model.muscles[group_of(name)],
                                   result.forces[:, column], result.time, lengths[:, column])
        # activation needed (demand > 0): with the elbow on its stop, SLS leaves deltoid
        # clavicular, biceps long and brachialis below their passive Hill force early in the
        # flexion (21 N against 73 N passive, measured), which no excitation can lower
        loaded = (sls > 20.0) & (demand[middle] > 0.0) & (demand[middle] < 0.95)
        if loaded.any():
            checked += 1
            error = np.abs(tendon.forces[middle, k][loaded] - sls[loaded]) / sls[loaded]
            assert error.max() < 0.15, (name, error.max())
    assert checked >= 2


def test_bad_options(generic_model, sls_case):
    result, _, lengths = sls_case
    with pytest.raises(InvalidParameterError, match="co_contraction must be in"):
        synthetic_excitations(result, generic_model, lengths, co_contraction=0.9)
    with pytest.raises(InvalidParameterError, match="no SLS forces for muscle groups nope"):
        synthetic_excitations(result, generic_model, lengths, groups=("nope",))
    assert group_of("deltoid_acromial_3") == "deltoid_acromial"
