"""The data file loads into typed objects; bad data fails with one clear error naming the item
and the file (issue 2, item 3); the anatomy is plausible (item 2)."""

from __future__ import annotations

import tomllib
from importlib import resources

import numpy as np
import pytest

from shoulder_mj.errors import ModelDataError
from shoulder_mj.model import dilation_through, load_model, model_from_dict
from shoulder_mj.names import COORDINATES, MUSCLE_GROUPS


@pytest.fixture()
def data():
    text = (resources.files("shoulder_mj") / "data" / "generic_model.toml").read_text()
    return tomllib.loads(text)


def test_generic_model_loads_everything(generic_model):
    assert tuple(generic_model.muscles) == MUSCLE_GROUPS
    assert generic_model.coordinate_names == COORDINATES
    assert len(generic_model.landmarks) == 21


def test_segment_masses_and_lengths_follow_table_2_1(generic_model):
    m = generic_model
    arm = sum(m.segments[b].mass for b in ("humerus", "ulna", "radius"))
    assert arm == pytest.approx(3.5055, abs=1e-9)  # SPEC §3 check
    assert m.segments["clavicle"].mass == pytest.approx(0.0018 * 85.5)
    assert m.segments["scapula"].mass == pytest.approx(0.0082 * 85.5)
    assert m.segment_length("humerus") == pytest.approx(27 / 177 * 1.86, abs=1e-6)
    assert m.segment_length("ulna") == pytest.approx(28.3 / 177 * 1.86, abs=1e-6)
    assert m.segment_length("radius") == pytest.approx(28.3 / 177 * 1.86, rel=0.02)


def test_humeral_head_seated_in_glenoid(generic_model):
    gl = generic_model.glenoid
    gap = np.linalg.norm(gl.center - generic_model.landmarks["GH"])
    assert abs(gap - gl.humeral_head_radius) < 0.005  # GC within 5 mm of the head sphere


def test_scapula_on_ribcage_at_rest(generic_model):
    m = generic_model
    assert m.ribcage_ts.level(m.landmarks["TS"]) == pytest.approx(0, abs=1e-12)
    assert m.ribcage_ai.level(m.landmarks["AI"]) == pytest.approx(0, abs=1e-12)
    # soft tissue under TS and AI: both dilations positive and below 6 cm
    for e in (m.ribcage_ts, m.ribcage_ai):
        assert 0 < (e.semi_axes - m.ribcage.semi_axes)[0] < 0.06


def test_dilation_root_against_bisection(generic_model):
    base, point = generic_model.ribcage, np.array([0.1, -0.2, -0.05])
    lo, hi = -base.semi_axes.min() + 1e-9, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if base.dilated(mid).level(point) > 0 else (lo, mid)
    assert dilation_through(base, point) == pytest.approx(lo, abs=1e-12)


def test_max_force_is_k_times_pcsa(generic_model):
    for g in generic_model.muscles.values():
        assert g.max_isometric_force == pytest.approx(33.011 * g.pcsa_cm2)
    assert generic_model.muscles["supraspinatus"].pcsa_cm2 == pytest.approx(20.84)


def _expect(data, match):
    with pytest.raises(ModelDataError, match=match) as info:
        model_from_dict(data, "bad_model.toml")
    assert "bad_model.toml" in str(info.value)


def test_missing_landmark(data):
    del data["landmarks"]["TS"]
    _expect(data, "missing 'TS'")


def test_unknown_body(data):
    data["landmarks"]["AC"]["body"] = "sternum"
    _expect(data, "unknown body 'sternum'")


def test_unknown_muscle(data):
    data["muscles"]["deltoid_mid"] = data["muscles"]["deltoid_acromial"]
    _expect(data, "unknown muscle group 'deltoid_mid'")


def test_negative_pcsa(data):
    data["muscles"]["teres_minor"]["pcsa_cm2"] = -1.0
    _expect(data, "muscle 'teres_minor'.*'pcsa_cm2' must be positive")


@pytest.mark.parametrize("count", [0, 21])
def test_string_count_outside_range(data, count):
    data["muscles"]["biceps_long"]["strings"] = count
    _expect(data, "muscle 'biceps_long'.*outside 1..20")


def test_duplicate_name_in_file(tmp_path):
    text = (resources.files("shoulder_mj") / "data" / "generic_model.toml").read_text()
    bad = tmp_path / "dup.toml"
    bad.write_text(text.replace("[muscles.teres_major]", "[muscles.teres_minor]"))
    with pytest.raises(ModelDataError, match="dup.toml"):
        load_model(bad)


def test_string_count_override_errors(generic_model):
    with pytest.raises(ModelDataError, match="unknown muscle group 'nope'"):
        generic_model.string_counts({"nope": 2})
    with pytest.raises(ModelDataError, match="outside 1..20"):
        generic_model.string_counts(25)
