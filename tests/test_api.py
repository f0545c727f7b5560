"""The top-level API (`import shoulder_mj as smj`, issue 18): the whole pipeline through it, and
`Analysis.save` against `shoulder-mj analyze` on the same inputs."""

from __future__ import annotations

import json

import numpy as np
import pytest

import shoulder_mj as smj
from shoulder_mj.cli.main import main
from shoulder_mj.io.run_files import RUN_MANIFEST
from shoulder_mj.io.storage import read_storage

SUBJECT = dict(gender="female", height_m=1.65, weight_kg=62.0, shoulder_width_m=0.31)
RUN_DEPENDENT = ("seconds_per_frame",)  # wall time, differs between any two runs


def test_every_exported_name_exists_and_is_documented():
    for name in smj.__all__:
        value = getattr(smj, name)
        if callable(value) and not isinstance(value, type(smj.COORDINATES)):
            assert value.__doc__, name


def assert_same_values(a, b, where: str, rel: float = 1e-9) -> None:
    """JSON values equal: numbers to ``rel``, everything else (strings, lists of frames, None,
    nested tables) exactly, walking dicts and lists; pytest.approx takes flat numbers only
    (pytest 9 refuses dicts holding lists or strings)."""
    if isinstance(a, dict) and isinstance(b, dict):
        assert a.keys() == b.keys(), where
        for key in a:
            assert_same_values(a[key], b[key], f"{where}[{key!r}]", rel)
    elif isinstance(a, list) and isinstance(b, list):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same_values(x, y, f"{where}[{i}]", rel)
    elif isinstance(a, (int, float)) and not isinstance(a, bool) and isinstance(b, (int, float)):
        assert a == pytest.approx(b, rel=rel, abs=1e-12), where
    else:
        assert a == b, where


def test_assert_same_values_sees_a_changed_number_and_a_changed_string():
    summary = {"peak_n": 512.0, "failed_frames": [], "method": "sls", "by": {"x": [1.0, None]}}
    assert_same_values(summary, {**summary, "peak_n": 512.0 * (1 + 1e-12)}, "summary")
    with pytest.raises(AssertionError):
        assert_same_values(summary, {**summary, "peak_n": 512.1}, "summary")
    with pytest.raises(AssertionError):
        assert_same_values(summary, {**summary, "method": "eals"}, "summary")
    with pytest.raises(AssertionError):
        assert_same_values(summary, {**summary, "failed_frames": [3]}, "summary")


def _same_files(cli, api):
    """Every file of the CLI's folder is in the API's, equal to round-off; but the run
    manifest, the command's record of its command line and files (io/run_files.py)."""
    names = sorted(p.relative_to(cli) for p in cli.rglob("*")
                   if p.is_file() and p.name != RUN_MANIFEST)
    assert json.loads((cli / RUN_MANIFEST).read_text())["files"] == sorted(map(str, names))
    assert names == sorted(p.relative_to(api) for p in api.rglob("*") if p.is_file())
    for name in names:
        if name.suffix == ".sto":
            a, b = read_storage(cli / name), read_storage(api / name)
            assert a.columns == b.columns, name
            np.testing.assert_allclose(b.data, a.data, rtol=1e-9, atol=1e-9, err_msg=str(name))
        elif name.suffix == ".json":
            a, b = (json.loads((d / name).read_text()) for d in (cli, api))
            for key in RUN_DEPENDENT:
                a.pop(key), b.pop(key)
            assert_same_values(a, b, str(name))
        else:
            assert (cli / name).read_bytes() == (api / name).read_bytes(), name


def test_pipeline_through_the_top_level(tmp_path):
    """scale → motion → analyze → simulate → export → view, the top level only; res.save()
    writes what `shoulder-mj analyze` writes for the same subject file and motion file."""
    model = smj.load_model()
    toml = tmp_path / "subject.toml"
    toml.write_text("".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in SUBJECT.items()))
    subject = smj.read_subject(toml)
    assert subject == smj.Subject(**SUBJECT, source=subject.source)
    subj = smj.scale(model, subject)
    motion = smj.preset_motion("scapular-abduction", duration=1.0, samples=7, model=subj)
    smj.write_motion(tmp_path / "motion.mot", motion)
    motion = smj.read_motion(tmp_path / "motion.mot")

    calls = []
    res = smj.analyze(subj, motion, strings=1, progress=lambda done, total: calls.append(done))
    assert calls[-1] == 7 and not res.failures
    assert res.jrf.shape == (7, 3) and res.muscle_forces.shape == (7, len(res.string_names))
    assert res.summary["solved_frames"] == 7
    assert res.summary["body_weight_n"] == pytest.approx(62.0 * 9.81)
    np.testing.assert_allclose(np.linalg.norm(res.jrf, axis=1), res.result.jrf)
    res.save(tmp_path / "api", plots=False)
    assert main(["analyze", "--motion", str(tmp_path / "motion.mot"), "--subject", str(toml),
                 "--strings", "1", "--no-plots", "--out", str(tmp_path / "cli")]) == 0
    _same_files(tmp_path / "cli", tmp_path / "api")

    sim = smj.simulate_motion(subj, "scapular-abduction", duration=7.2, gh="6dof", strings=1,
                              elements=1000, window=(2.0, 2.04))
    assert sim.hht.shape == (sim.time.size, 3) and sim.time.size >= 4
    assert np.all(np.abs(sim.hht) < 5e-3)  # the head stays within 5 mm of its seat
    assert set(sim.save(tmp_path / "sim")) >= {"hht", "summary"}

    files = smj.export_model(subj, tmp_path / "model", strings=1)
    assert {p.name for p in files.values()} == {"shoulder_elbow.urdf", "shoulder_elbow.xml",
                                                "shoulder_elbow_gh6.xml",
                                                "shoulder_elbow_muscles.xml", "scene.xml"}
    with_forces = smj.view_model(subj, forces=res).save_html(tmp_path / "v.html").read_text()
    still = smj.view_model(subj).save_html(tmp_path / "rest.html").read_text()
    assert "<html" in with_forces.lower() and len(with_forces) > len(still) > 100_000

def test_eals_with_synthetic_emg_gives_sensitivity_bands(generic_model):
    motion = smj.preset_motion("sagittal-flexion", duration=1.0, samples=6, model=generic_model,
                               end_elevation=np.radians(90.0))
    sls = smj.analyze(generic_model, motion, strings=1)
    emg = smj.synthetic_emg(sls, seed=1)
    assert set(smj.EMG_MUSCLES) <= set(emg.columns)
    eals = smj.analyze(generic_model, motion, method="eals", emg=emg, strings=1)
    assert eals.summary["method"] == "EALS" and not eals.failures
    assert eals.jrf_sensitivity.shape == (6, 2)
    with pytest.raises(smj.InvalidParameterError, match="method eals needs EMG"):
        smj.analyze(generic_model, motion, emg=emg)


def test_view_needs_one_posture_source(generic_model):
    motion = smj.preset_motion("scapular-abduction", duration=1.0, samples=3)
    with pytest.raises(smj.InvalidParameterError, match="one of posture, motion or forces"):
        smj.view_model(generic_model, posture=np.zeros(11), motion=motion)
    with pytest.raises(smj.InvalidParameterError, match="posture must have 11"):
        smj.view_model(generic_model, posture=np.zeros(3))


def _api_verdict(call) -> str:
    """"accepted", or the message of the ShoulderModelError `call()` raises (one line)."""
    try:
        call()
    except smj.ShoulderModelError as exc:
        return " ".join(str(exc).split())
    return "accepted"


def _cli_verdict(argv: list[str], capsys) -> str:
    """"accepted", or the message of `shoulder-mj` argv's one error line (exit code 2)."""
    code = main(argv)
    err = capsys.readouterr().err
    if code == 0:
        return "accepted"
    assert code == 2, err
    return err.strip().removeprefix("shoulder-mj: error: ")


@pytest.fixture(scope="module")
def verdict_inputs(tmp_path_factory):
    """A subject file, the generic model's scapular abduction (off a scaled thorax: |Φ_TS| above
    the tolerance on the subject) and the same motion with the elbow beyond its range."""
    folder = tmp_path_factory.mktemp("verdicts")
    (folder / "subject.toml").write_text("height_m = 1.80\n")
    motion = smj.preset_motion("scapular-abduction", duration=1.0, samples=6)
    smj.write_motion(folder / "generic.mot", motion)
    q = np.array(motion.q)
    q[:, smj.COORDINATES.index("elbow_flexion")] = np.radians(160.0)
    smj.write_motion(folder / "elbow_160.mot", smj.Motion(motion.time, q, motion.qdot,
                                                          motion.qddot))
    return folder


@pytest.mark.parametrize("motion, subject, options, verdict", [
    ("generic.mot", True, {}, "the scapula leaves the thorax"),
    ("generic.mot", True, {"project": True}, "accepted"),
    ("elbow_160.mot", False, {}, "elbow_flexion"),
    ("generic.mot", False, {"method": "eals"}, "method eals needs EMG excitations"),
])
def test_a_command_and_the_api_give_the_same_verdict(verdict_inputs, tmp_path, capsys, motion,
                                                     subject, options, verdict):
    """One validation path (issue 23): `shoulder-mj analyze` and `smj.analyze` accept or refuse
    the same files with the same message; projected, they give the same forces."""
    folder = verdict_inputs
    path = folder / motion
    model = smj.load_model()
    if subject:
        model = smj.scale(model, smj.read_subject(folder / "subject.toml", model))
    api = _api_verdict(lambda: smj.analyze(model, smj.read_motion(path, model), strings=1,
                                           **options).save(tmp_path / "api", plots=False))
    argv = ["analyze", "--motion", str(path), "--strings", "1", "--no-plots",
            "--out", str(tmp_path / "cli")]
    argv += ["--subject", str(folder / "subject.toml")] if subject else []
    argv += ["--project"] if options.get("project") else []
    argv += ["--method", options["method"]] if "method" in options else []
    cli = _cli_verdict(argv, capsys)
    assert cli == api and verdict in api
    if verdict == "accepted":
        _same_files(tmp_path / "cli", tmp_path / "api")


def test_ik_and_motion_from_markers_give_the_same_verdict(tmp_path, capsys):
    """The low-pass cut-off is checked once (`prepare_markers`) for `ik --filter` and the API."""
    model = smj.load_model()
    motion = smj.preset_motion("sagittal-flexion", duration=1.0, samples=11)
    trc = tmp_path / "markers.trc"
    smj.write_trc(trc, smj.landmark_trajectories(model, motion, ("IJ", "PX", "C7", "T8", "SC",
                                                                 "AC", "AA", "EM", "EL")))
    api = _api_verdict(lambda: smj.motion_from_markers(model, trc, cutoff=0.0))
    cli = _cli_verdict(["ik", str(trc), "--filter", "0", "--out", str(tmp_path / "ik.mot")],
                       capsys)
    assert cli == api and api.startswith("cutoff 0.0 (ik --filter)")
