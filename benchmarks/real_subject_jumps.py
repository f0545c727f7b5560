"""Why the GH joint reaction jumps between frames on the real trials (issue 24: no jump > 5 %BW
between frames): where the inertial load comes from, how much of the marker data's spectrum
above a cut-off is movement, what the load sharing makes of a unit arm moment, and SLS with
the speeds and accelerations from q at 6, 5, 4 and 3 Hz (q itself at 6 Hz).

Data: ../shared/data/seth2019 (CC BY 4.0). Seth A, Dong M, Matias R, Delp S (2019) Front.
Neurorobot. 13:90; Belli I et al. (2023) PLoS ONE 18(11): e0295003.

    OPENBLAS_NUM_THREADS=1 python benchmarks/real_subject_jumps.py [--work DIR] [TRIAL ...]

--work: benchmarks/real_subject.py's folder (the subjects `ik --scale auto` fitted); this
script runs `ik --subject` of them twice more per trial into DIR/jumps/: with the markers
unfiltered and q unsmoothed (the spectra), and with the markers filtered as `ik` does and q
unsmoothed (the cut-off sweep smooths that q with `smooth_motion`).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

import real_subject as rs
from shoulder_mj.cli.common import model_from_args
from shoulder_mj.cli.main import main as cli
from shoulder_mj.dynamics.loadsharing import LoadSharing
from shoulder_mj.io.emg import process_emg, read_channel_mapping, read_emg
from shoulder_mj.io.markers import read_trc
from shoulder_mj.kinematics.motion import Motion, read_motion, smooth_motion
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.workflows.analysis import analyze, muscle_paths

OUT = Path(__file__).with_name("real_subject_jumps.txt")
MARKER_SET = rs.ROOT / "examples" / "marker_sets" / "seth2019.toml"
BANDS = ((2.0, 4.0), (4.0, 6.0), (8.0, 20.0))  # the last: no voluntary movement there
DERIVATIVE_CUTOFFS = (6.0, 5.0, 4.0, 3.0)
PROBES = (("ABD22", 450), ("FLX23", 553))  # frames of the largest jumps (6 Hz derivatives)
ARM, SCAPULA = ("EpL", "centelbow"), ("aa", "ts", "ai")


def density(x: np.ndarray, rate: float = 100.0, integrate: bool = False) -> np.ndarray:
    """Amplitude spectral density [unit/√Hz] of the columns of x (detrended by a cubic, Hann
    window, one-sided), root-sum-square over the columns, averaged in each band of BANDS;
    integrate: of the integral of x (the density over 2πf)."""
    t = np.arange(x.shape[0])
    x = x - np.column_stack([np.polyval(np.polyfit(t, c, 3), t) for c in x.T])
    window = np.hanning(t.size)[:, None]
    power = 2 * np.abs(np.fft.rfft(x * window, axis=0)) ** 2 / (rate * np.sum(window**2))
    f = np.fft.rfftfreq(t.size, 1 / rate)
    if integrate:
        power[1:] /= (2 * np.pi * f[1:, None]) ** 2
    return np.sqrt([power[(f >= a) & (f < b)].sum(axis=1).mean() for a, b in BANDS])


def ratios(x: np.ndarray, integrate: bool = False) -> tuple[float, float]:
    """Density in 2-4 and 4-6 Hz over the 8-20 Hz level."""
    d = density(x, integrate=integrate)
    return d[0] / d[2], d[1] / d[2]


def quiet_ik(trc: Path, subject: Path, out: Path, *options: str) -> None:
    argv = ["ik", str(trc), "--mapping", str(MARKER_SET), "--weights", str(MARKER_SET),
            "--subject", str(subject), "--smooth", "0", "--no-plots", "--out", str(out), *options]
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        if cli(argv):
            raise SystemExit(f"ik failed: {' '.join(argv)}")


def humerus_angular_velocity(skeleton: Skeleton, motion: Motion) -> np.ndarray:
    """ω of the humerus in the thorax [rad/s] (n, 3) from q, q̇."""
    model, data = skeleton.pin_model, skeleton.pin_data
    joint = model.getJointId("gh_axial_rotation")
    out = np.empty((motion.time.size, 3))
    for i, (q, qdot) in enumerate(zip(motion.q, motion.qdot)):
        pin.computeJointJacobians(model, data, skeleton.to_pinocchio(q))
        jac = pin.getJointJacobian(model, data, joint, pin.LOCAL_WORLD_ALIGNED)[3:]
        out[i] = jac @ skeleton.to_pinocchio(qdot)
    return out


def spectra_row(trial: str, skeleton: Skeleton, unfiltered: Motion) -> str:
    markers = read_trc(rs.DATA / "markers" / f"{trial}.trc")
    cells = []
    for names in (ARM, SCAPULA):
        pairs = [ratios(markers.marker(n)) for n in names]
        cells.append("{:.1f} / {:.1f}".format(*np.mean(pairs, axis=0)))
    for columns in (slice(1, 6), slice(6, 9)):  # sc_axial_rotation: no marker sees it
        pairs = [ratios(unfiltered.q[:, [j]]) for j in range(11)[columns]]
        cells.append("{:.1f}-{:.1f}".format(*(min(p[1] for p in pairs),
                                              max(p[1] for p in pairs))))
    omega = humerus_angular_velocity(skeleton, unfiltered)
    cells.append("{:.1f} / {:.1f}".format(*ratios(omega, integrate=True)))
    return f"| {trial} | " + " | ".join(cells) + " |"


def sweep_rows(trial: str, model, raw: Motion, envelope: dict, groups: dict) -> list[str]:
    rows = []
    sharing = LoadSharing(model, muscle_paths(model), hand_load_kg=rs.load_kg(trial))
    for cutoff in DERIVATIVE_CUTOFFS:
        motion = smooth_motion(sharing.skeleton, raw.time, raw.q, 6.0, cutoff)
        result = analyze(model, motion, load_kg=rs.load_kg(trial)).result
        jrf = np.linalg.norm(result.joint_reaction, axis=1)
        jumps = np.abs(np.diff(jrf)) / result.body_weight
        activation = rs.channel_activation(result, model, groups)
        r = rs.median_r(rs.agreement(motion.time, activation[c], envelope[c]) for c in groups)
        still = Motion(motion.time, motion.q, 0 * motion.qdot, 0 * motion.qddot)
        inertial = (sharing.dynamics.along(motion.time, motion.q, motion.qdot,
                                           motion.qddot).torques
                    - sharing.dynamics.along(still.time, still.q, still.qdot,
                                             still.qddot).torques)
        peak = 100 * np.nanmax(jrf) / result.body_weight
        rows.append(f"| {trial} | {cutoff:g} | {int(np.sum(jumps > rs.JUMP_BW))} | "
                    f"{100 * np.nanmax(jumps):.1f} | {peak:.0f} | {r:.3f} | "
                    f"{np.isfinite(jrf).sum()}/{jrf.size} | "
                    f"{np.sqrt(np.mean(inertial[:, :6] ** 2)):.2f} / "
                    f"{np.sqrt(np.mean(inertial[:, 6:9] ** 2)):.2f} | "
                    f"{np.abs(inertial[:, :9]).max():.1f} |")
    return rows


def probe_lines(trial: str, frame: int, model, motion: Motion) -> list[str]:
    """At one frame (q̇ = q̈ = 0 there, then unit loads): the clavicle's spin about SC-AC with the
    scapula held (the one girdle motion the ribcage and the scapula leave to clavicle muscles
    alone), the part of the inertial torques that is the arm's wrench at GH, and ΔJRF per unit
    moment on the arm (physically consistent: J_GHᵀ w), with every string's force-length
    strength and with the trapezius parts at full strength."""
    lines = [f"{trial} frame {frame}:"]
    skeleton = Skeleton(model)
    sharing = LoadSharing(model, muscle_paths(model), skeleton, hand_load_kg=rs.load_kg(trial))
    one = slice(frame, frame + 1)
    arrays = (motion.time[one], motion.q[one], motion.qdot[one], motion.qddot[one])
    dynamic = sharing.mechanics(*arrays)
    still = sharing.mechanics(*arrays[:2], 0 * arrays[2], 0 * arrays[3])
    pm, pd = skeleton.pin_model, skeleton.pin_data
    pin.computeJointJacobians(pm, pd, skeleton.to_pinocchio(motion.q[frame]))
    jac = {b: skeleton.from_pinocchio(pin.getJointJacobian(
        pm, pd, pm.getJointId(j), pin.LOCAL_WORLD_ALIGNED).T).T
        for b, j in (("scapula", "ac_protraction"), ("clavicle", "sc_protraction"),
                     ("arm", "gh_axial_rotation"))}
    spin = np.zeros(11)
    spin[:6] = np.linalg.svd(jac["scapula"][:, :6])[2][-1]
    spin /= np.linalg.norm(jac["clavicle"][3:] @ spin)  # 1 rad/s of the clavicle
    torque = still.dynamics.torques[0]
    inertial = dynamic.dynamics.torques[0] - torque
    wrench = np.concatenate([dynamic.dynamics.arm_force[0] - still.dynamics.arm_force[0],
                             dynamic.dynamics.arm_moment[0] - still.dynamics.arm_moment[0]])
    arms = spin @ still.moment_arms[0]
    top = np.argsort(-np.abs(arms))[:4]
    lines.append(
        f"  clavicle spin (scapula held): τ_ID {spin @ torque:+.4f} N m static, "
        f"{spin @ inertial:+.4f} N m inertial; ribcage constraints' share "
        f"{np.abs(still.constraint_jacobian[0] @ spin).max():.0e}; moment arms [mm]: "
        + ", ".join(f"{sharing.string_names[k]} {1e3 * arms[k]:+.1f}" for k in top))
    rest = inertial[:9] - (jac["arm"].T @ wrench)[:9]
    lines.append(f"  girdle inertial torque {np.abs(inertial[:6]).max():.2f} N m (largest); "
                 f"not the arm's wrench: {np.abs(rest[:6]).max():.3f} N m")
    for label, strength in (("force-length strength", None), ("trapezius at full strength",
                                                               "trapezius")):
        sharing.string_strength = _strength(sharing, strength)
        still = sharing.mechanics(*arrays[:2], 0 * arrays[2], 0 * arrays[3])
        p = sharing.frame_qp(still, 0)
        base = np.linalg.norm(_jrf(sharing, p))
        cells = []
        for name, w in (("+M_x", np.eye(6)[3]), ("+M_y", np.eye(6)[4]), ("+M_z", np.eye(6)[5]),
                        ("the arm's inertial wrench", wrench)):
            moved = dataclasses.replace(p, torques=p.torques + jac["arm"].T @ w,
                                        jrf_offset=p.jrf_offset + w[:3])
            cells.append(f"{name} {np.linalg.norm(_jrf(sharing, moved)) - base:+.0f} N")
        lines.append(f"  ΔJRF, {label} (static JRF {100 * base / sharing.body_weight:.0f} %BW): "
                     + ", ".join(cells))
    return lines


def _strength(sharing: LoadSharing, prefix: str | None):
    method = LoadSharing.string_strength.__get__(sharing)
    if prefix is None:
        return method
    full = np.array([s.startswith(prefix) for s in sharing.string_names])
    return lambda lengths: np.where(full, 1.0, method(lengths))


def _jrf(sharing: LoadSharing, p) -> np.ndarray:
    x, status, active = sharing._solver(warm_start=False).solve(p)
    if status != "solved":
        raise SystemExit(f"probe QP: {status}")
    x = p.polished(x, active)
    return p.jrf_matrix @ x + p.jrf_offset


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("trials", nargs="*", default=list(rs.TRIALS))
    parser.add_argument("--work", default="/tmp/shoulder_mj_real_subject",
                        help="benchmarks/real_subject.py's --work folder")
    args = parser.parse_args()
    work = Path(args.work)
    folder = work / "jumps"
    folder.mkdir(parents=True, exist_ok=True)
    mapping = read_channel_mapping(rs.CHANNEL_MAP)
    recordings = {t: read_emg(rs.DATA / "emg" / f"{t.lower()}.exp") for t in rs.TRIALS}
    spectra, sweep, probes = [], [], []
    for trial in args.trials:
        subject = work / f"{trial}_subject.toml"
        model = model_from_args(argparse.Namespace(model=None, subject=str(subject)))
        skeleton = Skeleton(model)
        trc = rs.DATA / "markers" / f"{trial}.trc"
        quiet_ik(trc, subject, folder / f"{trial}_unfiltered.mot", "--filter", "none")
        quiet_ik(trc, subject, folder / f"{trial}_raw.mot")
        unfiltered = read_motion(folder / f"{trial}_unfiltered.mot", skeleton, cutoff=0)
        raw = read_motion(folder / f"{trial}_raw.mot", skeleton, cutoff=0)
        spectra.append(spectra_row(trial, skeleton, unfiltered))
        others = [r for name, r in recordings.items() if name != trial]
        storage = process_emg([recordings[trial]], None, mapping.groups, raw.time,
                              lowpass_hz=rs.LOWPASS_HZ, peak_over=others).to_storage()
        envelope = {c: storage.column(g[0]) for c, g in mapping.groups.items()}
        sweep += sweep_rows(trial, model, raw, envelope, mapping.groups)
        for name, frame in PROBES:
            if name == trial:
                probes += probe_lines(trial, frame, model,
                                      smooth_motion(skeleton, raw.time, raw.q, 6.0, 6.0))
        print(f"{trial}: done", flush=True)
    title, data = __doc__.split("\n\n")[:2]
    lines = [title, "", data, "", "Amplitude spectral density of the unfiltered data in 2-4 Hz and "
             "4-6 Hz over its level in 8-20 Hz (no voluntary movement there; 1 = at that floor). "
             "Markers: the mean of the ratios of EpL, centelbow (arm) and aa, ts, ai (scapula); "
             "coordinates: IK of the unfiltered markers, 4-6 Hz, the range over the girdle's 5 "
             "measured ones (not sc_axial_rotation, set by the rhythm) and GH's 3; humerus: its "
             "orientation in the thorax (its angular velocity's density over 2πf).", "",
             "| trial | arm markers 2-4 / 4-6 Hz | scapula markers 2-4 / 4-6 Hz | girdle q 4-6 Hz "
             "| GH q 4-6 Hz | humerus 2-4 / 4-6 Hz |", "|" + "---|" * 6, *spectra, "",
             "SLS with q at 6 Hz (the default) and q̇, q̈ from q at the cut-off (`smooth_motion`'s "
             "derivative_cutoff); median r over the 14 channels (6 Hz envelopes, as "
             "real_subject.py); inertial torque = τ_ID minus τ_ID with q̇ = q̈ = 0.", "",
             "| trial | q̇, q̈ cut-off [Hz] | frames with a JRF jump > 5 %BW | largest jump "
             "[%BW] | JRF peak [%BW] | median r | solved | inertial torque RMS girdle / GH "
             "[N m] | largest inertial torque [N m] |", "|" + "---|" * 9, *sweep, "",
             "The largest jumps' frames, q̇ and q̈ from q at 6 Hz:", "", *probes]
    OUT.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
