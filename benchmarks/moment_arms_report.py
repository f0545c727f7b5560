"""Moment arms of the main muscles beside the published bands, the largest moment-arm jump and
the string clearances along the standard motions (issue 2).

    python benchmarks/moment_arms_report.py
"""

from __future__ import annotations

import numpy as np

from shoulder_mj.anatomy_checks import check_paths
from shoulder_mj.export import MJCF_FILE, export_model
from shoulder_mj.model import load_model
from shoulder_mj.muscle_paths import MusclePaths
from shoulder_mj.names import COORDINATES
from shoulder_mj.rhythm import preset_motion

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


def main() -> None:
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


if __name__ == "__main__":
    main()
