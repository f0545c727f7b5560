"""The multi-segment IK (Eq 4.6) and the subject fit give what they gave before their speed-up
(main at c23fa11), on the real excerpt (tests/data/seth2019_excerpt, Seth et al. 2019, CC BY
4.0): q within Q_TOLERANCE, marker residuals within RESIDUAL_TOLERANCE, every frame converged
as before, |Φ| at the constraint tolerance.

The reference (tests/data/ik_reference/excerpt.npz) was written by the code before the change:
    PYTHONPATH=<checkout of c23fa11> python tests/test_ik_reference.py --write
"""

import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
TRC = ROOT / "tests" / "data" / "seth2019_excerpt" / "ABD02_excerpt.trc"
MARKER_SET = ROOT / "examples" / "marker_sets" / "seth2019.toml"
REFERENCE = ROOT / "tests" / "data" / "ik_reference" / "excerpt.npz"
Q_TOLERANCE = 1e-9
"""[rad] the new solver's q against the old one's: both take the same iterates up to rounding
(seen: 7e-13), so every frame stops at the same iterate."""
RESIDUAL_TOLERANCE = 1e-7
"""[m] marker residuals against the old ones."""
FACTOR_TOLERANCE = 1e-6
"""Subject fit's factors and ribcage [-, m] against the old ones (its outer least squares
differences the inner IK's residuals with steps of 1e-3, so rounding grows by about 1e3; seen:
1.4e-8), and the IK of the fitted model: q [rad] within the same, residuals within 1e-7 m."""


def _solve() -> dict[str, np.ndarray]:
    """Both paths of `ik` on the excerpt as the command takes them: the generic model (a given
    subject) and the subject fit (`--scale auto`, whose inner IK holds sc_axial_rotation at 0)
    with the IK of the fitted model; sc_axial_rotation from the rhythm (`ik`'s default)."""
    from shoulder_mj.io.markers import marker_definitions, read_marker_mapping, read_markers
    from shoulder_mj.kinematics.motion_capture import read_weights
    from shoulder_mj.kinematics.multisegment_ik import IK_LANDMARKS, humerothoracic_elevation
    from shoulder_mj.kinematics.reconstruction import prepare_markers, reconstruct
    from shoulder_mj.kinematics.rhythm import clavicle_axial_rotation
    from shoulder_mj.kinematics.subject_fit import fit_subject
    from shoulder_mj.model.definition import load_model
    from shoulder_mj.model.skeleton import Skeleton

    mapping = read_marker_mapping(MARKER_SET)
    markers = read_markers(TRC, mapping)
    weights = read_weights(MARKER_SET, (*IK_LANDMARKS, *marker_definitions(markers.names,
                                                                             mapping)))
    model = load_model()
    out = {}

    def ik(skeleton, prepared):
        rotation = clavicle_axial_rotation(skeleton, humerothoracic_elevation(
            prepared.landmarks, skeleton))
        return reconstruct(prepared, skeleton, weights=weights,
                           clavicle_axial_rotation=rotation).result

    generic = Skeleton(model)
    prepared = prepare_markers(markers, generic, mapping=mapping)
    result = ik(generic, prepared)
    out.update(q=result.q, residuals=result.residuals, converged=result.converged,
               constraint=result.constraint)
    fit = fit_subject(model, prepared.lab.subset(tuple(n for n in markers.names
                                                        if n in prepared.lab.names)),
                      mapping, weights)
    subject = fit.subject
    out["fit_factors"] = np.concatenate([np.asarray(subject.segment_factors[b], dtype=float)
                                         for b in sorted(subject.segment_factors)])
    out["fit_ribcage"] = np.r_[subject.ribcage.center, subject.ribcage.semi_axes]
    fitted = Skeleton(fit.scaling.model)
    result = ik(fitted, prepare_markers(markers, fitted, mapping=mapping))
    out.update(fit_q=result.q, fit_residuals=result.residuals, fit_converged=result.converged)
    return out


@pytest.fixture(scope="module")
def solved() -> dict[str, np.ndarray]:
    return _solve()


def test_generic_model_ik_is_unchanged(solved):
    reference = np.load(REFERENCE)
    np.testing.assert_allclose(solved["q"], reference["q"], rtol=0, atol=Q_TOLERANCE)
    np.testing.assert_allclose(solved["residuals"], reference["residuals"], rtol=0,
                               atol=RESIDUAL_TOLERANCE)
    np.testing.assert_array_equal(solved["converged"], reference["converged"])
    assert solved["converged"].all()
    assert solved["constraint"].max() < 1e-10


def test_subject_fit_and_its_ik_are_unchanged(solved):
    reference = np.load(REFERENCE)
    np.testing.assert_allclose(solved["fit_factors"], reference["fit_factors"], rtol=0,
                               atol=FACTOR_TOLERANCE)
    np.testing.assert_allclose(solved["fit_ribcage"], reference["fit_ribcage"], rtol=0,
                               atol=FACTOR_TOLERANCE)
    np.testing.assert_allclose(solved["fit_q"], reference["fit_q"], rtol=0,
                               atol=FACTOR_TOLERANCE)
    np.testing.assert_allclose(solved["fit_residuals"], reference["fit_residuals"], rtol=0,
                               atol=RESIDUAL_TOLERANCE)
    np.testing.assert_array_equal(solved["fit_converged"], reference["fit_converged"])


if __name__ == "__main__" and sys.argv[1:] == ["--write"]:
    REFERENCE.parent.mkdir(parents=True, exist_ok=True)
    np.savez(REFERENCE, **_solve())
    print(f"wrote {REFERENCE}")
