"""Moment arms of the main muscles beside the published bands, the largest moment-arm jump and
the string clearances along the standard motions (issue 2); moment arms about the
humerothoracic axes (issue 11), and the postures for the side-by-side with the TSM
(benchmarks/moment_arms_tsm.py).

    python benchmarks/moment_arms_report.py [--postures out/moment_arm_postures.json]

Anatomical moment arms: shoulder_mj.dynamics.humerothoracic (r_u = M_GH · u = -dL/dθ).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from shoulder_mj.model.anatomy_checks import check_paths
from shoulder_mj.export import MJCF_FILE, export_model
from shoulder_mj.dynamics.humerothoracic import HumerothoracicMomentArms, elevation_axis
from shoulder_mj.model.definition import load_model
from shoulder_mj.model.muscle_paths import MusclePaths
from shoulder_mj.names import COORDINATES
from shoulder_mj.kinematics.rhythm import preset_motion, scapular_plane
from shoulder_mj.model.skeleton import Skeleton

# (muscle, coordinate, sign, label, band at 0-30°, band at 60-90°) from
# ../shared/reference/moment_arms.md (mm; + = the named motion)
GH_ROWS = [
    ("deltoid_clavicular", "gh_elevation", 1, "abduction", "-5..+15", "+10..+35"),
    ("deltoid_acromial", "gh_elevation", 1, "abduction", "+5..+20", "+20..+40"),
    ("deltoid_scapular", "gh_elevation", 1, "abduction", "-25..0", "-10..+20"),
    ("supraspinatus", "gh_elevation", 1, "abduction", "+15..+30", "+10..+25"),
    ("infraspinatus", "gh_axial_rotation", -1, "external rotation", "+10..+25", "+10..+25"),
    ("subscapularis", "gh_axial_rotation", -1, "external rotation", "-25..-10", "-25..-10"),
    ("teres_minor", "gh_axial_rotation", -1, "external rotation", "+10..+25", "+10..+25"),
    ("latissimus_dorsi_thoracic", "gh_elevation", 1, "abduction", "-40..-10", "-40..-10"),
    ("latissimus_dorsi_lumbar", "gh_elevation", 1, "abduction", "-40..-10", "-40..-10"),
    ("latissimus_dorsi_iliac", "gh_elevation", 1, "abduction", "-40..-10", "-40..-10"),
    ("teres_major", "gh_elevation", 1, "abduction", "-35..-10", "-35..-5"),
    ("pectoralis_major_sternal", "gh_elevation", 1, "abduction", "-40..-5", "-40..0"),
    ("pectoralis_major_clavicular", "gh_elevation", 1, "abduction", "(none)", "(none)"),
    ("biceps_long", "gh_elevation", 1, "abduction", "(flexion +5..+25)", ""),
    ("triceps_long", "gh_elevation", 1, "abduction", "(flexion -30..-10)", ""),
]
ELBOW_ROWS = [
    ("biceps_long", "12-15 | 34-42 | 45-48"), ("biceps_short", "12-15 | 34-42 | 45-48"),
    ("brachialis", "5-16 | 19-23 | 27-30"), ("brachioradialis", "~20 | 36-52 | 54-69"),
    ("triceps_long", "-23..-25 | -22..-26 | -19..-22"),
    ("triceps_lateral", "-23..-25 | -22..-26 | -19..-22"),
    ("triceps_medial", "-23..-25 | -22..-26 | -19..-22"),
]


def frame_at(samples: int, degrees: float) -> int:
    """The sample of a 0→150° preset (rest-to-rest quintic in time) nearest `degrees`."""
    s = np.linspace(0.0, 1.0, samples)
    elevation = 150.0 * (10 * s**3 - 15 * s**4 + 6 * s**5)
    return int(np.argmin(np.abs(elevation - degrees)))


def group_arm(paths: MusclePaths, q: np.ndarray, muscle: str, coordinate: str) -> float:
    cols = [i for i, n in enumerate(paths.string_names) if n.rsplit("_", 1)[0] == muscle]
    return float(paths.moment_arms(q)[COORDINATES.index(coordinate), cols].mean() * 1e3)


HT_ANGLES = (15, 30, 60, 90, 120)  # humerothoracic elevations of the anatomical tables [deg]
HT_MUSCLES = ("deltoid_clavicular", "deltoid_acromial", "deltoid_scapular", "supraspinatus",
              "infraspinatus", "subscapularis", "teres_minor", "teres_major",
              "latissimus_dorsi_thoracic", "latissimus_dorsi_lumbar", "latissimus_dorsi_iliac",
              "pectoralis_major_clavicular", "pectoralis_major_sternal", "pectoralis_major_ribs",
              "coracobrachialis", "biceps_long", "biceps_short", "triceps_long")


class AnatomicalArms:
    """Group-mean moment arms [mm] about the humerothoracic axes (dynamics.humerothoracic)."""

    def __init__(self, paths: MusclePaths):
        self.paths = paths
        self.arms = HumerothoracicMomentArms(paths)
        self.groups = [n.rsplit("_", 1)[0] for n in paths.string_names]

    def __call__(self, q: np.ndarray, axis: np.ndarray) -> dict[str, dict[str, float]]:
        """{muscle: {"elevation": r, "external_rotation": r}} at posture q."""
        elevation, external = self.arms(q, axis)
        out = {}
        for muscle in HT_MUSCLES:
            rows = [k for k, g in enumerate(self.groups) if g == muscle]
            out[muscle] = {"elevation": float(elevation[rows].mean() * 1e3),
                           "external_rotation": float(external[rows].mean() * 1e3)}
        return out

    def posture(self, q: np.ndarray) -> dict[str, list]:
        """The landmarks that orient the clavicle, scapula and humerus [m, thorax], for the TSM."""
        self.paths.lengths(q)
        d, m = self.paths.mj_data, self.paths.mj_model
        return {code: d.site_xpos[m.site(f"landmark_{code}").id].tolist()
                for code in ("SC", "AC", "AA", "TS", "AI", "GH", "EL", "EM")}


def anatomical_tables(model, paths: MusclePaths) -> dict:
    """Per standard motion: HT_ANGLES, the axes, the postures, ours about the HT axes and about
    the coordinates (gh_elevation; gh_axial_rotation, sign turned to external)."""
    skeleton = Skeleton(model)
    arms = AnatomicalArms(paths)
    tables = {}
    for name, plane in (("scapular-abduction", scapular_plane(skeleton)),
                        ("sagittal-flexion", np.pi / 2)):
        motion = preset_motion(name, samples=151, skeleton=skeleton)
        axis = elevation_axis(plane)
        frames = [frame_at(151, a) for a in HT_ANGLES]
        rows = []
        for i in frames:
            q = motion.q[i]
            anatomical = arms(q, axis)
            coordinate = {m: {"elevation": group_arm(paths, q, m, "gh_elevation"),
                              "external_rotation": -group_arm(paths, q, m, "gh_axial_rotation")}
                          for m in HT_MUSCLES}
            rows.append({"anatomical": anatomical, "coordinate": coordinate,
                         "posture": arms.posture(q)})
        tables[name] = {"angles": list(HT_ANGLES), "elevation_axis": axis.tolist(),
                        "rows": rows}
    return tables


def print_anatomical(tables: dict) -> None:
    for name, table in tables.items():
        for quantity in ("elevation", "external_rotation"):
            label = {"elevation": "abduction" if "abduction" in name else "flexion",
                     "external_rotation": "external rotation"}[quantity]
            coordinate = "gh_elevation" if quantity == "elevation" else "-gh_axial_rotation"
            print(f"\n{name}: {label} moment arms [mm] about the humerothoracic axis (HT) | about "
                  f"the coordinate ({coordinate}), at humerothoracic "
                  f"{'/'.join(str(a) for a in table['angles'])}°")
            for muscle in HT_MUSCLES:
                ht = [row["anatomical"][muscle][quantity] for row in table["rows"]]
                co = [row["coordinate"][muscle][quantity] for row in table["rows"]]
                print(f"{muscle:30s} " + " ".join(f"{v:6.1f}" for v in ht) + "  | "
                      + " ".join(f"{v:6.1f}" for v in co))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--postures", type=Path, help="also write the anatomical tables and "
                        "postures as JSON (input of benchmarks/moment_arms_tsm.py)")
    args = parser.parse_args()
    model = load_model()
    paths = MusclePaths.from_file(export_model(model, "out/moment_arms_report")[MJCF_FILE])
    abduction = preset_motion("scapular-abduction", samples=151)  # 1° per sample
    flexion = preset_motion("sagittal-flexion", samples=151)
    print("Scapular-plane abduction (Ludewig rhythm), group-mean moment arms [mm] at "
          "humerothoracic 5/30/60/90° (at 0° the Z-Y-Z elevation axis is undefined)")
    print(f"{'muscle':30s} {'motion':18s} {'5':>6s} {'30':>6s} {'60':>6s} {'90':>6s}  bands")
    for muscle, coord, sign, label, early, late in GH_ROWS:
        values = [sign * group_arm(paths, abduction.q[frame_at(151, a)], muscle, coord)
                  for a in (5, 30, 60, 90)]
        print(f"{muscle:30s} {label:18s} " + " ".join(f"{v:6.1f}" for v in values)
              + f"  {early} | {late}")
    print("\nSagittal flexion, flexion moment arms [mm] at 5/30/60/90°")
    for muscle in ("deltoid_clavicular", "biceps_long", "triceps_long"):
        values = [group_arm(paths, flexion.q[frame_at(151, a)], muscle, "gh_elevation")
                  for a in (5, 30, 60, 90)]
        print(f"{muscle:30s} " + " ".join(f"{v:6.1f}" for v in values))
    print("\nElbow flexion (rest posture, forearm neutral) [mm] at 0/30/60/90/120°")
    for muscle, band in ELBOW_ROWS:
        values = []
        for angle in (0, 30, 60, 90, 120):
            q = np.zeros(11)
            q[COORDINATES.index("elbow_flexion")] = np.radians(angle)
            values.append(group_arm(paths, q, muscle, "elbow_flexion"))
        print(f"{muscle:30s} " + " ".join(f"{v:6.1f}" for v in values) + f"  (0|60|90: {band})")
    print("\nAlong the standard motions (301 samples, < 1° apart):")
    for name in ("scapular-abduction", "frontal-abduction", "sagittal-flexion"):
        c = check_paths(model, paths, preset_motion(name, samples=301).q)
        print(f"  {name:20s} largest jump {c.largest_jump * 1e3:5.2f} mm ({c.jump_string}); "
              f"deepest in ribcage {c.ribcage_depth * 1e3:5.2f} mm ({c.ribcage_string}); "
              f"in humeral head {c.head_depth * 1e3:5.2f} mm ({c.head_string})")
    tables = anatomical_tables(model, paths)
    print_anatomical(tables)
    if args.postures:
        args.postures.parent.mkdir(parents=True, exist_ok=True)
        args.postures.write_text(json.dumps(tables))


if __name__ == "__main__":
    main()
