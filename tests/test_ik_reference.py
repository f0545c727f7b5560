"""The multi-segment IK (Eq 4.6) gives what it gave before its speed-up (main at c23fa11), and
the subject fit no worse than it did then, on the real excerpt (tests/data/seth2019_excerpt,
Seth et al. 2019, CC BY 4.0): q within Q_TOLERANCE, marker residuals within RESIDUAL_TOLERANCE,
every frame converged as before, |Φ| at the constraint tolerance; the fit (its outer Jacobian
since ik-real from the IK optimum's first-order move, not from re-solves) leaves weighted
residuals no larger than the old fit's.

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
WEIGHTS = {"AA": 0.5, "TS": 0.5, "AI": 0.5}
"""The marker set's weights (examples/marker_sets/seth2019.toml)."""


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
    assert result.markers == ("GH", "centelbow", "EL", "TS", "AA", "AI")  # _weighted_cost's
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


def _weighted_cost(residuals: np.ndarray) -> float:
    """Σ w d² [m²] over frames and markers (GH, centelbow, EL, TS, AA, AI) of the excerpt."""
    weights = np.array([WEIGHTS.get(m, 1.0) for m in ("GH", "centelbow", "EL", "TS", "AA",
                                                       "AI")])
    return float(np.sum(weights * residuals**2))


def test_subject_fit_is_no_worse_than_before(solved):
    """The IK of the fitted subject over the excerpt: weighted squared residuals at most the
    pre-change fit's (seen: 7 % lower: AA 9.8 mm against 9.6, AI 9.1 against 10.5), every frame
    converged as then."""
    reference = np.load(REFERENCE)
    assert _weighted_cost(solved["fit_residuals"]) <= _weighted_cost(reference["fit_residuals"])
    np.testing.assert_array_equal(solved["fit_converged"], reference["fit_converged"])


def test_optimum_change_matches_differences_of_solves():
    """``MultiSegmentIK.optimum_change`` (the subject fit's Jacobian) against central differences
    of solves converged tightly, on a frame of the excerpt, for a target moved (AA along x) and
    for the ribcage moved (its centre along y, both ellipsoids dilated through TS and AI as the
    model has them): within 1 % (seen: 0.003 %, 0.013 %)."""
    from dataclasses import replace

    from shoulder_mj.io.markers import read_marker_mapping, read_markers
    from shoulder_mj.kinematics.multisegment_ik import (DEFAULT_PRESCRIBED, THORAX_LANDMARKS,
                                                        MultiSegmentIK)
    from shoulder_mj.kinematics.reconstruction import prepare_markers
    from shoulder_mj.model.definition import Ellipsoid, load_model
    from shoulder_mj.model.skeleton import Skeleton

    mapping = read_marker_mapping(MARKER_SET)
    model = load_model()
    skeleton = Skeleton(model)
    prepared = prepare_markers(read_markers(TRC, mapping), skeleton, mapping=mapping)
    markers = {m: d for m, d in prepared.definitions.items()
               if not set(d) <= set(THORAX_LANDMARKS)}
    prescribed = (*DEFAULT_PRESCRIBED, "elbow_flexion", "forearm_pronation")

    def solver(skeleton: Skeleton) -> MultiSegmentIK:
        return MultiSegmentIK(skeleton, markers, WEIGHTS, prescribed, cost_tolerance=1e-15,
                              displacement_tolerance=1e-13, max_iterations=200)

    ik = solver(skeleton)
    targets = prepared.thorax.subset(tuple(markers)).positions[50]
    q, _, converged = ik.solve_frame(targets, np.zeros(11))
    assert converged
    base = ik.linearised(q, targets)
    aa = 3 * list(markers).index("AA")
    h = 1e-5

    def moved_target(sign: float) -> np.ndarray:
        shifted = targets.copy()
        shifted[aa // 3, 0] += sign * h
        return ik.linearised(ik.solve_frame(shifted, q)[0], shifted)[0]

    def ribcage(sign: float):
        rib = model.ribcage
        return replace(model, ribcage=Ellipsoid(rib.center + [0.0, sign * h, 0.0],
                                                rib.semi_axes))

    def moved_ribcage(sign: float) -> np.ndarray:
        other = solver(Skeleton(ribcage(sign)))
        return other.linearised(other.solve_frame(targets, q)[0], targets)[0]

    target_change = np.zeros(base[0].size)
    target_change[aa] = -1.0  # the residual x - m at fixed q when m moves by +1 along x
    shifted = ribcage(1.0)
    ellipsoids = (shifted.ribcage_ts, shifted.ribcage_ai)
    rib_change = [(u - v) / h for u, v in zip(ik.linearised(q, targets, ellipsoids), base)]
    predicted = ik.optimum_change(q, targets, [
        (target_change, np.zeros_like(base[1]), np.zeros(2), np.zeros_like(base[3])),
        tuple(rib_change)])
    for k, moved in enumerate((moved_target, moved_ribcage)):
        differences = (moved(1.0) - moved(-1.0)) / (2 * h)
        error = np.linalg.norm(predicted[:, k] - differences) / np.linalg.norm(differences)
        assert error < 0.01, k


if __name__ == "__main__" and sys.argv[1:] == ["--write"]:
    REFERENCE.parent.mkdir(parents=True, exist_ok=True)
    np.savez(REFERENCE, **_solve())
    print(f"wrote {REFERENCE}")
