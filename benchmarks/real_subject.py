"""A real subject end to end (issue 24): the 12 trials of Seth et al. (2019) through `ik --scale
auto`, EMG processing without MVC, SLS and EALS on the subject ik fitted, beside OpenSim Static
Optimization + JointReaction of the subject-scaled TSM on the same trials
(benchmarks/real_subject_opensim.py, OpenSim venv).

Data: ../shared/data/seth2019 (CC BY 4.0). Seth A, Dong M, Matias R, Delp S (2019) Front.
Neurorobot. 13:90; Belli I et al. (2023) PLoS ONE 18(11): e0295003.

    python benchmarks/real_subject.py [--trials ABD02,ABD03]  # per trial, cached in --work
    python benchmarks/real_subject.py --diagnose              # the diagnosis readings
    python benchmarks/real_subject.py --report               # table + figures from the cache

The chain is the one a user runs: `shoulder-mj ik TRIAL.trc --mapping/--weights
examples/marker_sets/seth2019.toml --scale auto` (benchmarks/real_subject_ik.py's run, which also
times it), then SLS and EALS on the subject it wrote, loaded as `--subject` is, and on its motion
as written (analyze's checks, no projection); 2 kg in the hand in the 2x trials.

Agreement: per channel, the model's activation of the channel's muscle groups (Σ f / Σ f_max over
their strings) against the channel's normalised EMG envelope (30 Hz high-pass, rectified, 6 Hz
low-pass, normalised by the channel's peak over the 12 trials: no MVC in this set), both on the
motion's frames: Pearson r, and the onset lag t_model - t_EMG [s], onset = first frame above 25 %
of the signal's own range. A muscle the solution never loads has no r (counted as 0).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from real_subject_ik import ours as ik_chain  # `ik --scale auto` timed, its figures

from shoulder_mj.cli.common import model_from_args, motion_from_argument
from shoulder_mj.dynamics.loadsharing import group_of
from shoulder_mj.io.emg import process_emg, read_channel_mapping, read_emg
from shoulder_mj.io.figures import pyplot, save_figure
from shoulder_mj.kinematics.motion import Motion
from shoulder_mj.model.definition import ShoulderModel
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.workflows.analysis import analyze

ROOT = Path(__file__).resolve().parents[1]
DATA = next((p / "shared" / "data" / "seth2019" for p in (ROOT.parent, ROOT.parent.parent)
             if (p / "shared").is_dir()), ROOT.parent / "shared" / "data" / "seth2019")
TRIALS = ("ABD02", "ABD03", "ABD22", "ABD23", "FLX02", "FLX03", "FLX22", "FLX23",
          "SHRUG02", "SHRUG03", "SHRUG22", "SHRUG23")
CHANNEL_MAP = ROOT / "examples" / "emg_maps" / "seth2019_noraxon.toml"
OPENSIM = Path(__file__).with_name("real_subject_opensim.txt")
OUT = Path(__file__).with_name("real_subject.txt")
FIGURES = Path(__file__).with_name("figures")
LOWPASS_HZ = 6.0  # EMG envelope; the same cut-off OpenSim's AnalyzeTool applies to the IK
ONSET_LEVEL = 0.25  # fraction of a signal's own range
JUMP_BW = 0.05  # issue 24: no JRF jump between frames above 5 % BW
EALS_STEP = 1  # EALS on every frame, as SLS (an LP and a QP per frame: 9-27 s a trial); its
# jumps are then between frames 10 ms apart, as SLS's (every 10th frame before, as OpenSim's SO)
GOOD_R = 0.5
OPENSIM_SOLVED = 1e-2  # SO's reported constraint violation below which a frame counts as solved


def load_kg(trial: str) -> float:
    """2 kg in the hand in the trials numbered 2x (Seth 2019 README)."""
    return 2.0 if trial[-2] == "2" else 0.0


def subject_motion(trial: str, work: Path) -> tuple[ShoulderModel, Motion, dict]:
    """The chain a user runs: `shoulder-mj ik --scale auto` on the trial's markers
    (real_subject_ik.ours: residuals, scapula turn, CPU frames/s; cached in work/), then the
    subject it wrote loaded as `--subject` of analyze loads it and its motion read as analyze
    reads it, unchanged (analyze refuses a motion outside the ranges or off the thorax)."""
    info_path = work / f"{trial}_ik.json"
    if not info_path.exists():
        row = ik_chain(trial, work, False, DATA)
        if row["ik"]:
            raise SystemExit(f"{trial}: ik exit code {row['ik']}")
        info_path.write_text(json.dumps(row))
    model = model_from_args(argparse.Namespace(model=None,
                                               subject=str(work / f"{trial}_subject.toml")))
    motion = motion_from_argument(str(work / f"{trial}.mot"), Skeleton(model))
    return model, motion, json.loads(info_path.read_text())


def channel_activation(result, model, groups: dict[str, tuple[str, ...]]) -> dict[str, np.ndarray]:
    """Σ f / Σ f_max over the strings of each channel's muscle groups (n,)."""
    owner = [group_of(s) for s in result.string_names]
    max_force = np.array([model.specific_tension * model.muscles[g].pcsa_cm2 / owner.count(g)
                          for g in owner])
    out = {}
    for channel, names in groups.items():
        k = np.isin(owner, names)
        out[channel] = result.forces[:, k].sum(axis=1) / max_force[k].sum()
    return out


def onset(t: np.ndarray, x: np.ndarray) -> float:
    """First time x rises above ONSET_LEVEL of its range [s] (NaN for a constant x)."""
    span = np.ptp(x)
    return float(t[np.argmax(x >= x.min() + ONSET_LEVEL * span)]) if span > 0 else float("nan")


def agreement(t: np.ndarray, activation: np.ndarray, envelope: np.ndarray) -> tuple[float, float]:
    """(Pearson r, onset lag t_model - t_EMG [s]) over the frames with a solution; r NaN when
    the model's signal is constant there."""
    solved = np.isfinite(activation)
    t, activation, envelope = t[solved], activation[solved], envelope[solved]
    if activation.size < 3 or np.ptp(activation) <= 1e-9 * max(np.max(activation), 1e-12):
        return float("nan"), float("nan")
    r = float(np.corrcoef(activation, envelope)[0, 1])
    return r, onset(t, activation) - onset(t, envelope)


def run_trial(trial: str, work: Path, recordings: dict, mapping) -> None:
    model, motion, info = subject_motion(trial, work)
    others = [r for name, r in recordings.items() if name != trial]
    excitations = process_emg([recordings[trial]], None, mapping.groups, motion.time,
                              lowpass_hz=LOWPASS_HZ, peak_over=others).to_storage()
    envelope = {c: excitations.column(g[0]) for c, g in mapping.groups.items()}
    out = {"trial": trial, "load_kg": load_kg(trial), "ik": info,
           "time": motion.time.tolist(), "emg": {c: e.tolist() for c, e in envelope.items()}}
    every = {"sls": 1, "eals": EALS_STEP}
    for method, emg in (("sls", None), ("eals", excitations)):
        step = every[method]
        frames = Motion(motion.time[::step], motion.q[::step], motion.qdot[::step],
                        motion.qddot[::step])
        start = time.perf_counter()
        analysis = analyze(model, frames, method=method, emg=emg, load_kg=load_kg(trial))
        seconds = time.perf_counter() - start
        r = analysis.result
        jrf = np.linalg.norm(r.joint_reaction, axis=1)
        activation = channel_activation(r, model, mapping.groups)
        jumps = np.abs(np.diff(jrf)) / r.body_weight
        out[method] = {
            "seconds": seconds, "solved": int(np.isfinite(jrf).sum()), "frames": int(jrf.size),
            "failures": [list(f) for f in r.failures],
            "jrf_n": jrf.tolist(), "elevation_deg": np.degrees(r.elevation).tolist(),
            "body_weight_n": r.body_weight, "jumps_over": int(np.sum(jumps > JUMP_BW)),
            "max_jump_bw": float(np.nanmax(jumps)),
            "epsilon": None if r.epsilon is None else float(np.max(r.epsilon)),
            "time": frames.time.tolist(),
            "activation": {c: a.tolist() for c, a in activation.items()},
            "agreement": {c: agreement(frames.time, activation[c], envelope[c][::step])
                          for c in mapping.groups},
        }
        print(f"{trial} {method}: {out[method]['solved']}/{jrf.size} solved, peak JRF "
              f"{np.nanmax(jrf) / r.body_weight:.2f} BW, {seconds:.0f} s", flush=True)
    (work / f"{trial}.json").write_text(json.dumps(out))


def diagnose_trial(trial: str, work: Path, recordings: dict, mapping) -> None:
    """Readings beside the agreement (issue 24: why is r low?): SLS with q̇ = q̈ = 0 on the same
    postures (the motion's accelerations), SLS with every string's strength constant (not
    f_L(l̃_M) cos α at its length: which frames the force-length strength makes infeasible),
    envelopes of other low-pass cut-offs, the best lag within ±0.5 s, the EMG's own correlation
    with elevation, and the GH plane-of-elevation swings of the fitted motion near elevation 0
    (the Euler angles' singular axis)."""
    model, motion, _ = subject_motion(trial, work)
    static = analyze(model, Motion(motion.time, motion.q, 0 * motion.qdot, 0 * motion.qddot),
                     load_kg=load_kg(trial)).result
    jrf = np.linalg.norm(static.joint_reaction, axis=1)
    activation = channel_activation(static, model, mapping.groups)
    others = [r for name, r in recordings.items() if name != trial]
    out = {"static": {"solved": int(np.isfinite(jrf).sum()),
                      "jumps_over": int(np.sum(np.abs(np.diff(jrf)) / static.body_weight
                                               > JUMP_BW)),
                      "jrf_peak_bw": float(np.nanmax(jrf) / static.body_weight)}}
    constant = analyze(model, motion, load_kg=load_kg(trial), strength="constant").result
    out["constant_strength_solved"] = int(np.isfinite(constant.joint_reaction[:, 0]).sum())
    dynamic = json.loads((work / f"{trial}.json").read_text())["sls"]["activation"]
    for cutoff in (2.0, LOWPASS_HZ, None):
        storage = process_emg([recordings[trial]], None, mapping.groups, motion.time,
                              lowpass_hz=cutoff, peak_over=others).to_storage()
        envelope = {c: storage.column(g[0]) for c, g in mapping.groups.items()}
        key = "residual analysis" if cutoff is None else f"{cutoff:g} Hz"
        out[key] = {c: agreement(motion.time, np.array(dynamic[c]), envelope[c])[0]
                    for c in mapping.groups}
        if cutoff == LOWPASS_HZ:
            out["static_r"] = {c: agreement(motion.time, activation[c], envelope[c])[0]
                               for c in mapping.groups}
            out["lag"] = {c: best_lag(motion.time, np.array(dynamic[c]), envelope[c])
                          for c in mapping.groups}
            elevation = static.elevation
            out["emg_vs_elevation"] = {c: float(np.corrcoef(elevation, envelope[c])[0, 1])
                                       for c in mapping.groups}
    plane = np.degrees(np.abs(np.diff(motion.coordinate("gh_plane_of_elevation"))))
    low = np.degrees(motion.coordinate("gh_elevation"))[1:] < 15.0
    out["plane_swings"] = int(np.sum((plane > 2.0) & low))
    out["qddot_max"] = float(np.max(np.abs(motion.qddot)))
    (work / f"{trial}_diagnosis.json").write_text(json.dumps(out))
    print(f"{trial}: diagnosed", flush=True)


def best_lag(t: np.ndarray, activation: np.ndarray, envelope: np.ndarray) -> tuple[float, float]:
    """(lag [s], r) of the shift of the model's signal within ±0.5 s that best matches the EMG."""
    step = float(np.mean(np.diff(t)))
    best = (0.0, float("nan"))
    for shift in range(-int(0.5 / step), int(0.5 / step) + 1, max(1, int(0.05 / step))):
        a = activation[max(shift, 0):activation.size + min(shift, 0)]
        e = envelope[max(-shift, 0):envelope.size + min(-shift, 0)]
        r = agreement(t[:a.size], a, e)[0]
        if np.isfinite(r) and not r <= best[1]:
            best = (shift * step, r)
    return best


def read_opensim() -> dict[str, dict]:
    """Per trial: time, JRF magnitude [N], SO constraint violation and activation per channel
    from benchmarks/real_subject_opensim.txt (absent: {})."""
    if not OPENSIM.exists():
        return {}
    lines = [line for line in OPENSIM.read_text().splitlines() if not line.startswith("#")]
    header = lines[0].split("\t")
    rows = [line.split("\t") for line in lines[1:]]
    trials: dict[str, dict] = {}
    for name in dict.fromkeys(row[0] for row in rows):
        table = np.array([[float(v) for v in row[1:]] for row in rows if row[0] == name])
        trials[name] = {h: table[:, k] for k, h in enumerate(header[1:])}
    return trials


def median_r(pairs) -> float:
    return float(np.median([0.0 if not np.isfinite(r) else r for r, _ in pairs]))


def report(work: Path) -> None:
    results = {t: json.loads((work / f"{t}.json").read_text()) for t in TRIALS
               if (work / f"{t}.json").exists()}
    for res in results.values():  # from the stored series (the rule of agreement())
        t = np.array(res["time"])
        for method in ("sls", "eals"):
            frames = np.array(res[method]["time"]) if "time" in res[method] else t
            rows = np.searchsorted(t, frames)
            res[method]["agreement"] = {
                c: agreement(frames, np.array(a, dtype=float), np.array(res["emg"][c])[rows])
                for c, a in res[method]["activation"].items()}
    opensim = read_opensim()
    mapping = read_channel_mapping(CHANNEL_MAP)
    channels = tuple(mapping.groups)
    title, data = __doc__.split("\n\n")[:2]
    lines = [title, "", data, "", f"trials run: {len(results)} of {len(TRIALS)}; "
             f"OpenSim results: {len(opensim)} trials", ""]
    lines += ["| trial | kg | IK RMS residual per marker [mm] | scapula turn [°] | ik frames/s "
              "(CPU, with the fit) | ik frames not converged | solved SLS / "
              "EALS / OpenSim SO | JRF peak SLS / EALS / OpenSim JR [%BW] | frames with a JRF "
              "jump > 5 %BW SLS / EALS | median r SLS / EALS / OpenSim SO | channels r ≥ 0.5 "
              "SLS / EALS / OpenSim SO | EALS ε |", "|" + "---|" * 12]
    for trial, res in results.items():
        ik, sls, eals = res["ik"], res["sls"], res["eals"]
        bw = sls["body_weight_n"]
        o = opensim.get(trial)
        o_r = opensim_agreement(o, res, channels) if o else None
        o_solved = (f"{int(np.sum(o['violation'] < OPENSIM_SOLVED))}/{o['violation'].size} "
                    f"(median violation {np.median(o['violation']):.2g})" if o else "–")
        o_peak = f"{100 * np.max(o['jrf_n']) / bw:.0f}" if o else "–"
        good = [sum(r >= GOOD_R for r, _ in pairs) for pairs in (
            sls["agreement"].values(), eals["agreement"].values(),
            o_r.values() if o_r else [])]
        rms = ", ".join(f"{k} {v:.0f}" for k, v in ik["rms"].items())
        lines.append(
            f"| {trial} | {res['load_kg']:g} | {rms} | {ik['turn']:.1f} | {ik['fps_fit'][0]:.0f} "
            f"| {ik['not_converged']}/{ik['frames']} | "
            f"{sls['solved']}/{sls['frames']} / {eals['solved']}/{eals['frames']} / {o_solved} | "
            f"{100 * np.nanmax(sls['jrf_n']) / bw:.0f} / {100 * np.nanmax(eals['jrf_n']) / bw:.0f}"
            f" / {o_peak} | {sls['jumps_over']} / {eals['jumps_over']} | "
            f"{median_r(sls['agreement'].values()):.2f} / "
            f"{median_r(eals['agreement'].values()):.2f} / "
            f"{median_r(o_r.values()) if o_r else float('nan'):.2f} | "
            f"{good[0]} / {good[1]} / {good[2] if o_r else '–'} | {eals['epsilon']:.2f} |")
    both = [t for t in results if t in opensim]
    if both:
        medians = {name: np.median([median_r(f(t).values()) for t in both]) for name, f in (
            ("SLS", lambda t: results[t]["sls"]["agreement"]),
            ("EALS", lambda t: results[t]["eals"]["agreement"]),
            ("OpenSim SO", lambda t: opensim_agreement(opensim[t], results[t], channels)))}
        lines += ["", f"Over the {len(both)} trials with both tools, the median of the trials' "
                  "median r: " + ", ".join(f"{k} {v:.2f}" for k, v in medians.items())
                  + f" (goal: SLS above OpenSim SO: "
                  f"{'met' if medians['SLS'] > medians['OpenSim SO'] else 'not met'})"]
    lines += ["", "Per channel: r SLS / EALS / OpenSim SO (onset lag model - EMG [s], SLS)", "",
              "| trial | " + " | ".join(channels) + " |", "|" + "---|" * (len(channels) + 1)]
    for trial, res in results.items():
        o = opensim.get(trial)
        o_r = opensim_agreement(o, res, channels) if o else {}
        cells = []
        for c in channels:
            r_s, lag = res["sls"]["agreement"][c]
            r_e = res["eals"]["agreement"][c][0]
            r_o = o_r[c][0] if c in o_r else float("nan")
            cells.append(f"{r_s:.2f} / {r_e:.2f} / {r_o:.2f} ({lag:+.1f})")
        lines.append(f"| {trial} | " + " | ".join(cells) + " |")
    lines += diagnosis_table(work, results, opensim, channels)
    OUT.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    figures(results, opensim, channels)


def opensim_agreement(o: dict, res: dict, channels, kind: str = "a"
                      ) -> dict[str, tuple[float, float]]:
    """OpenSim SO activations (kind "a"; "f": force / max isometric force) against the same
    envelopes, on OpenSim's frames."""
    t = np.array(res["time"])
    out = {}
    for c in channels:
        envelope = np.interp(o["time"], t, res["emg"][c])
        out[c] = agreement(o["time"], o[f"{kind}_{c}"], envelope)
    return out


def diagnosis_table(work: Path, results: dict, opensim: dict, channels) -> list[str]:
    """Median r over the channels under each change of one step (diagnose_trial)."""
    lines = ["", "Diagnosis: median r over the 14 channels when one step changes (SLS unless "
             "named); quasi-static = SLS with q̇ = q̈ = 0 on the same postures", "",
             "| trial | SLS, 6 Hz envelope | 2 Hz | residual-analysis cut-offs | best lag "
             "within ±0.5 s (median lag [s]) | quasi-static SLS | quasi-static solved / jumps "
             "> 5 %BW / JRF peak [%BW] | EMG vs elevation | OpenSim SO activation / force | "
             "GH plane swings > 2°/frame below 15° elevation | max |q̈| [rad/s²] | SLS solved: "
             "force-length strength / constant strength | channels SLS never loads | SLS "
             "activation vs elevation |", "|" + "---|" * 14]
    quasi_static = []
    for trial, res in results.items():
        path = work / f"{trial}_diagnosis.json"
        if not path.exists():
            continue
        d = json.loads(path.read_text())
        med = lambda values: median_r((v, None) for v in values)  # noqa: E731
        lags = [lag for lag, _ in d["lag"].values()]
        o = opensim.get(trial)
        o_text = "–"
        if o:
            o_text = " / ".join(f"{median_r(opensim_agreement(o, res, channels, k).values()):.2f}"
                                for k in ("a", "f"))
        s, sls = d["static"], res["sls"]
        lines.append(
            f"| {trial} | {med(d['6 Hz'].values()):.2f} | {med(d['2 Hz'].values()):.2f} | "
            f"{med(d['residual analysis'].values()):.2f} | "
            f"{med(r for _, r in d['lag'].values()):.2f} ({np.median(lags):+.2f}) | "
            f"{med(d['static_r'].values()):.2f} | {s['solved']} / {s['jumps_over']} / "
            f"{100 * s['jrf_peak_bw']:.0f} | {med(d['emg_vs_elevation'].values()):.2f} | "
            f"{o_text} | {d['plane_swings']} | {d['qddot_max']:.0f} | "
            f"{sls['solved']} / {d['constant_strength_solved']} of {sls['frames']} | "
            f"{', '.join(unloaded(sls)) or '–'} | {med(follows_elevation(sls)):.2f} |")
        quasi_static.append(med(d["static_r"].values()))
    if quasi_static:
        lines += ["", "Median over the trials of the quasi-static SLS's median r (a reading, not "
                  f"issue 24's target): {np.median(quasi_static):.2f}. Pearson r does not change "
                  "when an envelope is scaled: the normalisation (peak over the 12 trials) "
                  "changes EALS's input (so its r), never SLS's or OpenSim SO's r."]
    return lines


def unloaded(sls: dict) -> list[str]:
    """The channels whose muscles carry no force in any solved frame (Σ f / Σ f_max < 1e-4)."""
    return [c for c, a in sls["activation"].items() if not np.nanmax(np.array(a, float)) > 1e-4]


def follows_elevation(sls: dict) -> list[float]:
    """Pearson r of each channel's activation with the humerothoracic elevation (solved frames):
    the same reading as the EMG's in the diagnosis table."""
    elevation = np.array(sls["elevation_deg"], float)
    out = []
    for a in sls["activation"].values():
        a = np.array(a, float)
        ok = np.isfinite(a) & np.isfinite(elevation)
        out.append(float(np.corrcoef(a[ok], elevation[ok])[0, 1]) if np.ptp(a[ok]) > 1e-9
                   else float("nan"))
    return out


def figures(results: dict, opensim: dict, channels) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(3, 4, figsize=(16, 10), sharey=True)
    for ax, (trial, res) in zip(axes.flat, results.items(), strict=False):
        bw = res["sls"]["body_weight_n"]
        for method, style in (("sls", "-"), ("eals", "--")):
            ax.plot(res[method]["elevation_deg"], 100 * np.array(res[method]["jrf_n"]) / bw,
                    style, label=method.upper())
        if trial in opensim:
            o = opensim[trial]  # at our fit's elevation of the same instants
            elevation = np.interp(o["time"], res["time"], res["sls"]["elevation_deg"])
            ax.plot(elevation, 100 * o["jrf_n"] / bw, ".", label="OpenSim SO+JR")
        ax.set_title(f"{trial} ({res['load_kg']:g} kg)")
        ax.set_xlabel("humerothoracic elevation [°]")
    axes[0, 0].set_ylabel("GH joint reaction [% BW]")
    axes[0, 0].legend()
    save_figure(fig, FIGURES / "real_subject_jrf.png")
    for trial in ("ABD02", "FLX02", "SHRUG02"):
        if trial not in results:
            continue
        res = results[trial]
        t = np.array(res["time"])
        fig, axes = plt.subplots(4, 4, figsize=(16, 12), sharex=True)
        for ax, c in zip(axes.flat, channels, strict=False):
            ax.plot(t, res["emg"][c], "k", label="EMG envelope (peak-normalised)")
            for method in ("sls", "eals"):
                ax.plot(res[method]["time"], res[method]["activation"][c], label=method.upper())
            if trial in opensim:
                ax.plot(opensim[trial]["time"], opensim[trial][f"a_{c}"], ".",
                        label="OpenSim SO")
            ax.set_title(c)
        for ax in axes.flat[len(channels):]:
            ax.axis("off")
        axes[0, 0].legend(fontsize=7)
        fig.suptitle(f"{trial}: activation (Σf / Σf_max; OpenSim: SO activation) and EMG")
        save_figure(fig, FIGURES / f"real_subject_emg_{trial}.png")


def cli() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", default=",".join(TRIALS))
    parser.add_argument("--work", default="/tmp/shoulder_mj_real_subject",
                        help="folder for the per-trial files (ik output, results)")
    parser.add_argument("--report", action="store_true", help="table and figures from --work")
    parser.add_argument("--diagnose", action="store_true",
                        help="the readings of diagnose_trial for trials already run")
    args = parser.parse_args()
    work = Path(args.work)
    if args.report:
        report(work)
        return 0
    if not DATA.exists():
        print(f"skipped: {DATA} is absent", file=sys.stderr)
        return 0
    work.mkdir(parents=True, exist_ok=True)
    mapping = read_channel_mapping(CHANNEL_MAP)
    recordings = {t: read_emg(DATA / "emg" / f"{t.lower()}.exp") for t in TRIALS}
    for trial in args.trials.split(","):
        if args.diagnose:
            if (work / f"{trial}.json").exists():
                diagnose_trial(trial, work, recordings, mapping)
        elif not (work / f"{trial}.json").exists():
            run_trial(trial, work, recordings, mapping)
    return 0


if __name__ == "__main__":
    sys.exit(cli())
