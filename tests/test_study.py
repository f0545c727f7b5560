"""The parameter study (thesis Fig 2.5, SPEC §3): tables and files, the physics of a weight change,
identity with a plain SLS run, the variants' subjects and bad values. Small runs: 31 frames and
one string per muscle group."""

from __future__ import annotations

import argparse
import csv
import json
import math

import numpy as np
import pytest

from shoulder_mj.cli.study import register
from shoulder_mj.errors import InvalidParameterError, ShoulderModelError
from shoulder_mj.export import MJCF_FILE, export_model
from shoulder_mj.dynamics.loadsharing import LoadSharing
from shoulder_mj.model.muscle_paths import MusclePaths
from shoulder_mj.kinematics.rhythm import preset_motion
from shoulder_mj.kinematics.scaling import glenoid_angles, scale_model
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.workflows.study import (PARAMETERS, REPORT_ELEVATIONS_DEG, run_study,
                                         variant_subject)

FRAMES = 31
DURATION = 5.0


def run_cli(*argv: str) -> None:
    parser = argparse.ArgumentParser(prog="shoulder-mj")
    register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    args.func(args)


@pytest.fixture(scope="module")
def weight_study(generic_model):
    return run_study("weight", [60, "100"], FRAMES, strings=1, model=generic_model)


def test_two_variant_study_gives_its_table_and_files(weight_study, tmp_path):
    rows = weight_study.table()
    assert [r["variant"] for r in rows] == ["60 kg", "100 kg"]
    assert all(r["failed_frames"] == 0 for r in rows)
    for variant, row in zip(weight_study.variants, rows):
        assert row["peak_n"] == pytest.approx(np.max(variant.jrf), rel=1e-12)
        assert row["peak_bw_percent"] == pytest.approx(
            100 * row["peak_n"] / (variant.subject.weight_kg * 9.81), rel=1e-12)
    files = weight_study.write(tmp_path)
    with files["csv"].open(encoding="utf-8") as handle:
        table = list(csv.DictReader(handle))
    assert [r["variant"] for r in table] == ["60 kg", "100 kg"]
    assert float(table[1]["jrf_90deg_n"]) == pytest.approx(rows[1]["jrf_90deg_n"], rel=1e-9)
    summary = json.loads(files["json"].read_text(encoding="utf-8"))
    assert summary["parameter"] == "weight" and summary["strings"] == 42
    assert [v["subject"]["weight_kg"] for v in summary["variants"]] == [60.0, 100.0]
    assert len(summary["variants"][0]["jrf_n"]) == FRAMES
    assert files["png"].stat().st_size > 20_000
    text = weight_study.format_table()
    assert "60 kg" in text and "100 kg" in text and "peak %BW" in text


def test_heavier_subject_has_higher_jrf_in_proportion_to_body_mass(weight_study):
    """Table 2.1 masses and inertias are fractions of m_B and the geometry does not depend on
    it, so τ_ID scales with m_B; the SLS QP is homogeneous (cone, equilibrium, JRF map) and the
    r_m change scales every PCSA alike, so with no string at its bound the JRF scales with m_B
    at every frame (up to the 1e-6 weight of λ)."""
    light, heavy = weight_study.variants
    assert heavy.peak[0] > light.peak[0]
    np.testing.assert_allclose(heavy.jrf / light.jrf, 100 / 60, rtol=1e-5)
    assert heavy.peak[1] == pytest.approx(light.peak[1])


def test_identity_variant_equals_a_plain_sls_run_on_the_generic_model(generic_model, tmp_path):
    study = run_study("height", [1.86], FRAMES, strings=1, model=generic_model)
    (variant,) = study.variants
    assert variant.generic and variant.label == "1.86 m"

    skeleton = Skeleton(generic_model)
    paths = MusclePaths.from_file(export_model(generic_model, tmp_path, 1)[MJCF_FILE])
    motion = preset_motion("scapular-abduction", DURATION, FRAMES, skeleton=skeleton)
    plain = LoadSharing(generic_model, paths, skeleton).sls(motion.time, motion.q, motion.qdot,
                                                            motion.qddot)
    np.testing.assert_allclose(variant.jrf, plain.jrf, rtol=0, atol=1e-9)

    # the abduction angle is the preset's rest-to-rest quintic 0 -> 150°
    s = motion.time / DURATION
    quintic = np.radians(150.0) * (10 * s**3 - 15 * s**4 + 6 * s**5)
    np.testing.assert_allclose(variant.elevation, quintic, atol=1e-9)
    row = variant.row()
    for angle in REPORT_ELEVATIONS_DEG:
        expected = np.interp(math.radians(angle), quintic, plain.jrf)
        assert row[f"jrf_{angle:g}deg_n"] == pytest.approx(expected, rel=1e-9)
    assert row["jrf_150deg_n"] == pytest.approx(plain.jrf[-1], rel=1e-9)


def test_rotator_cuff_variant_gives_the_thesis_pcsas(generic_model):
    """Thesis section 2.2.6: 50 % of the rotator cuff is 10.42, 16.66, 17.84, 3.40 cm²; the
    other muscles keep the generic PCSA (r_m ratio 1 for the generic body)."""
    model = scale_model(generic_model,
                        variant_subject(generic_model, PARAMETERS["rc-pcsa"], 50.0))
    thesis = {"supraspinatus": 10.42, "infraspinatus": 16.66, "subscapularis": 17.84,
              "teres_minor": 3.40}
    for group, muscle in model.muscles.items():
        expected = thesis.get(group, generic_model.muscles[group].pcsa_cm2)
        assert muscle.pcsa_cm2 == pytest.approx(expected, abs=5e-3), group
        assert muscle.max_isometric_force == pytest.approx(33.011 * muscle.pcsa_cm2)


def test_positive_inclination_change_turns_the_fossa_down(generic_model):
    """The defaults are the thesis's -7° and 15° (positive = superior tilt there): +14° and
    -8° in this model's α_GI, which grows as the glenoid's outward normal turns downward."""
    spec = PARAMETERS["glenoid-inclination"]
    assert spec.values == (14.0, 0.0, -8.0)
    assert spec.label(14.0) == "+14° (thesis -7°)"
    generic_normal = -generic_model.glenoid.axes[:, 2]
    before = glenoid_angles(generic_model.landmarks).inclination
    for change in (14.0, -8.0):
        model = scale_model(generic_model, variant_subject(generic_model, spec, change))
        normal = -model.glenoid.axes[:, 2]
        assert glenoid_angles(model.landmarks).inclination - before == pytest.approx(
            math.radians(change), abs=1e-12)
        assert np.sign(generic_normal[2] - normal[2]) == np.sign(change)
        assert math.degrees(math.acos(normal @ generic_normal)) == pytest.approx(abs(change),
                                                                                 abs=0.5)


@pytest.mark.parametrize("parameter, values, message", [
    ("height", ["tall"], "value 'tall' is not a number"),
    ("height", ["3.0"], "subject field 'height_m' = 3.0 m is outside (0, 2.5] m"),
    ("weight", ["60", "10"], "subject field 'weight_kg' = 10.0 kg is outside [20, 300] kg"),
    ("gender", ["male", "robot"], "unknown gender 'robot'; known: male, female"),
    ("rc-pcsa", ["0"], "subject field 'pcsa_cm2.supraspinatus': must be a positive number"),
    # generic α_GI 3.4° since the scapula landmarks of issue 11 (27.6° before): +90° leaves ±90°
    ("glenoid-inclination", ["90"], "subject field 'glenoid_inclination'"),
    ("weight", ["60", "60.0"], "60 kg given more than once"),
    ("age", ["30"], "unknown study parameter 'age'; known: gender, height, weight"),
])
def test_bad_values_are_clear_errors(generic_model, parameter, values, message):
    with pytest.raises(InvalidParameterError) as error:
        run_study(parameter, values, FRAMES, strings=1, model=generic_model)
    assert message in str(error.value)


def test_bad_values_through_the_command_line(tmp_path):
    with pytest.raises(ShoulderModelError, match="study height value '-1 m'"):
        run_cli("study", "--parameter", "height", "--values", "-1", "--out", str(tmp_path))
    assert not any(tmp_path.iterdir())


def test_command_prints_the_table_and_writes_the_files(tmp_path, capsys):
    run_cli("study", "--parameter", "gender", "--samples", "21", "--strings", "1",
            "--out", str(tmp_path))
    captured = capsys.readouterr()
    assert "male [generic]" in captured.out and "female" in captured.out
    assert "study [" not in captured.err  # the progress bar is drawn on terminals only
    for suffix in ("csv", "json", "png"):
        assert (tmp_path / f"study_gender.{suffix}").is_file()
    rows = list(csv.DictReader((tmp_path / "study_gender.csv").open(encoding="utf-8")))
    assert [r["variant"] for r in rows] == ["male", "female"]
    # Table 2.1: the female arm is lighter (2.99 vs 3.51 kg at 85.5 kg), so every JRF is lower
    assert all(float(rows[1][k]) < float(rows[0][k]) for k in rows[0] if k.startswith("jrf_"))
