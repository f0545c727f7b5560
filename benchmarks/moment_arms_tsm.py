"""Side by side: moment arms about the humerothoracic axes in shoulder_mj and in the Seth et al.
2019 thoracoscapular model (TSM, OpenSim 4.6) over the standard motions (issue 11).

    python benchmarks/moment_arms_report.py --postures out/moment_arm_postures.json
    /work/venvs/opensim/bin/python benchmarks/moment_arms_tsm.py \
        out/moment_arm_postures.json ../shared/reference/opensim/ThoracoscapularShoulderModel.osim \
        > benchmarks/moment_arms_tsm.txt

Runs in the OpenSim venv (no shoulder_mj import): the first command writes our postures and
anatomical moment arms. The TSM is put in the same posture by its landmarks, least squares from
its default pose, in thorax axes (ours x lateral, y anterior, z up; OpenSim's thorax x anterior,
y up, z lateral): its clavicle coordinates turn SC→AC (its clavicle marker acc) onto ours, its
four scapula coordinates its AA/TS/AI frame (x AA - TS, y normal of the AA-TS-AI plane; of the
matching orientations, four coordinates for three degrees of freedom, the one with GH nearest
ours relative to SC: left to the start, the TSM's GH ended 65 mm lower than ours at 120°), its
three GH coordinates its humerus frame (z GH - HU, x EpL - EpM; GH = marker gu). The TSM's
elbow is locked extended, its forearm at its default.
A moment arm about a thorax axis u through GH is r = -dL/dθ for a rotation θ of the humerus
frame about u (the GH coordinates re-solved at ±1 mrad, central difference), the definition the
shoulder_mj report uses through virtual work (shoulder_mj.dynamics.humerothoracic).
"""

from __future__ import annotations

import json
import sys

import numpy as np
import opensim as osim
from scipy.optimize import least_squares

TSM_MUSCLES = {  # ours: the TSM's parts (mean)
    "deltoid_clavicular": ["DeltoideusClavicle_A"],
    "deltoid_acromial": ["DeltoideusScapula_M"],
    "deltoid_scapular": ["DeltoideusScapula_P"],
    "supraspinatus": ["Supraspinatus_P", "Supraspinatus_A"],
    "infraspinatus": ["Infraspinatus_I", "Infraspinatus_S"],
    "subscapularis": ["Subscapularis_S", "Subscapularis_M", "Subscapularis_I"],
    "teres_minor": ["TeresMinor"],
    "teres_major": ["TeresMajor"],
    "latissimus_dorsi_thoracic": ["LatissimusDorsi_S"],
    "latissimus_dorsi_lumbar": ["LatissimusDorsi_M"],
    "latissimus_dorsi_iliac": ["LatissimusDorsi_I"],
    "pectoralis_major_clavicular": ["PectoralisMajorClavicle_S"],
    "pectoralis_major_sternal": ["PectoralisMajorThorax_M"],
    "pectoralis_major_ribs": ["PectoralisMajorThorax_I"],
    "coracobrachialis": ["Coracobrachialis"],
    "biceps_long": ["BIC_long"],
    "biceps_short": ["BIC_brevis"],
    "triceps_long": ["TRIlong"],
}
CLAVICLE = ("clav_prot", "clav_elev")
SCAPULA = ("scapula_abduction", "scapula_elevation", "scapula_upward_rot", "scapula_winging")
GH = ("plane_elv", "shoulder_elv", "axial_rot")
STEP = 1e-3  # [rad] central-difference rotation
GH_WEIGHT = 1e-2  # [1/m] of the GH position against the scapula orientation (below)


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def frame(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Columns x, y (orthogonalised), x × y."""
    x = unit(x)
    y = unit(y - x * (x @ y))
    return np.column_stack([x, y, np.cross(x, y)])


def scapula_frame(p: dict) -> np.ndarray:
    return frame(p["AA"] - p["TS"], np.cross(p["AA"] - p["TS"], p["AI"] - p["TS"]))


def humerus_frame(p: dict) -> np.ndarray:
    hu = 0.5 * (p["EL"] + p["EM"])
    z = unit(p["GH"] - hu)
    x = unit(p["EL"] - p["EM"] - z * (z @ (p["EL"] - p["EM"])))
    return np.column_stack([x, np.cross(z, x), z])


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


class Tsm:
    MARKERS = {"SC": "sc", "AC": "acc", "AA": "aa", "TS": "ts", "AI": "ai", "GH": "gu",
               "EL": "EpL", "EM": "EpM"}

    def __init__(self, path: str):
        self.model = osim.Model(path)
        self.state = self.model.initSystem()
        self.thorax = self.model.getBodySet().get("thorax")
        self.coords = self.model.getCoordinateSet()
        self.markers = {k: self.model.getMarkerSet().get(v) for k, v in self.MARKERS.items()}
        self.default = {n: self.coords.get(n).getDefaultValue() for n in CLAVICLE + SCAPULA + GH}
        # scapula within 70° of its default (its coordinates are unbounded and a far branch
        # matches the orientation with the scapula elsewhere on the thorax); the GH coordinates
        # free (flexion beyond 60° needs axial_rot past its ±90° range)
        self.bounds = {n: (self.default[n] - 1.2, self.default[n] + 1.2) for n in SCAPULA}
        self.bounds.update({n: (-np.inf, np.inf) for n in CLAVICLE + GH})

    def set(self, names, values) -> None:
        for name, value in zip(names, values):
            self.coords.get(name).setValue(self.state, float(value), False)
        self.model.realizePosition(self.state)

    def get(self, names) -> np.ndarray:
        return np.array([self.coords.get(n).getValue(self.state) for n in names])

    def points(self) -> dict[str, np.ndarray]:
        """Marker positions in the thorax frame, in our axes (x lateral, y anterior, z up)."""
        out = {}
        for code, marker in self.markers.items():
            v = marker.findLocationInFrame(self.state, self.thorax)
            out[code] = np.array([v.get(2), v.get(0), v.get(1)])
        return out

    def solve(self, names, residual) -> float:
        def fun(x):
            self.set(names, x)
            return residual(self.points())
        low, high = np.array([self.bounds[n] for n in names]).T
        start = np.clip(self.get(names), low + 1e-9, high - 1e-9)
        fit = least_squares(fun, start, bounds=(low, high), xtol=1e-14, ftol=1e-14, gtol=1e-14)
        self.set(names, fit.x)
        return float(np.abs(fit.fun).max())

    def lengths(self) -> dict[str, float]:
        muscles = self.model.getMuscles()
        return {ours: float(np.mean([muscles.get(p).getLength(self.state) for p in parts]))
                for ours, parts in TSM_MUSCLES.items()}

    def pose(self, ours: dict) -> float:
        """Clavicle, scapula, humerus onto our landmark frames, from the TSM's default pose;
        the largest residual."""
        self.set(self.default, self.default.values())
        target_clavicle = unit(ours["AC"] - ours["SC"])
        errors = [self.solve(CLAVICLE, lambda p: unit(p["AC"] - p["SC"]) - target_clavicle)]
        target = scapula_frame(ours)
        errors.append(self.solve(SCAPULA, lambda p: (scapula_frame(p) - target).ravel()))
        # four coordinates for three orientation degrees of freedom: of the orientations that
        # match, the one with GH nearest ours relative to SC (weighted so little that the
        # orientation stays matched)
        gh = ours["GH"] - ours["SC"]
        self.solve(SCAPULA, lambda p: np.concatenate([(scapula_frame(p) - target).ravel(),
                                                      GH_WEIGHT * (p["GH"] - p["SC"] - gh)]))
        errors.append(float(np.abs(scapula_frame(self.points()) - target).max()))
        target = humerus_frame(ours)
        best = None  # GH from a few starts: the Y-X-Y GH has branches (negative elevation)
        for plane in (0.0, np.pi / 4, np.pi / 2):
            self.set(GH, (plane, 0.5, 0.0))
            error = self.turn_humerus(target)
            if best is None or error < best[0]:
                best = (error, self.get(GH))
        self.set(GH, best[1])
        return max(errors + [best[0]])

    def turn_humerus(self, target: np.ndarray) -> float:
        return self.solve(GH, lambda p: (humerus_frame(p) - target).ravel())

    def moment_arms(self, axis: np.ndarray | None) -> dict[str, float]:
        """r = -dL/dθ [mm] about `axis` (our axes) through GH; None: the shaft (internal +),
        reported as external rotation."""
        start, base = self.get(GH), humerus_frame(self.points())
        external = axis is None
        if external:
            axis = base[:, 2]
        lengths = []
        for sign in (1.0, -1.0):
            self.set(GH, start)
            self.turn_humerus(rotation(axis, sign * STEP) @ base)
            lengths.append(self.lengths())
        self.set(GH, start)
        return {m: (1.0 if external else -1.0) * (lengths[0][m] - lengths[1][m]) / (2 * STEP)
                * 1e3 for m in TSM_MUSCLES}


def main(postures: str, osim_path: str) -> None:
    tables = json.loads(open(postures).read())
    tsm = Tsm(osim_path)
    print("Moment arms [mm] about the humerothoracic axes, shoulder_mj | TSM (Seth et al. 2019, "
          "OpenSim 4.6), same landmark-frame postures; worst posture residual in the caption")
    worst_differences = {}
    for name, table in tables.items():
        results = []
        residual = 0.0
        for row in table["rows"]:
            residual = max(residual, tsm.pose({k: np.array(v) for k, v in row["posture"].items()}))
            results.append({"elevation": tsm.moment_arms(np.array(table["elevation_axis"])),
                            "external_rotation": tsm.moment_arms(None)})
        angles = "/".join(str(a) for a in table["angles"])
        for quantity in ("elevation", "external_rotation"):
            label = {"elevation": "abduction" if "abduction" in name else "flexion",
                     "external_rotation": "external rotation"}[quantity]
            print(f"\n{name}, {label}, humerothoracic {angles}° (posture residual "
                  f"{residual:.1e}): shoulder_mj | TSM | difference")
            for muscle in TSM_MUSCLES:
                ours = [row["anatomical"][muscle][quantity] for row in table["rows"]]
                theirs = [r[quantity][muscle] for r in results]
                diff = [a - b for a, b in zip(ours, theirs)]
                worst_differences[(name, quantity, muscle)] = max(abs(d) for d in diff)
                print(f"{muscle:28s} " + " ".join(f"{v:6.1f}" for v in ours) + " | "
                      + " ".join(f"{v:6.1f}" for v in theirs) + " | "
                      + " ".join(f"{v:+6.1f}" for v in diff))
    print("\nLargest |difference| > 10 mm:")
    for (name, quantity, muscle), value in sorted(worst_differences.items(), key=lambda i: -i[1]):
        if value > 10.0:
            print(f"  {muscle:28s} {name:20s} {quantity:18s} {value:5.1f} mm")


if __name__ == "__main__":
    main(*sys.argv[1:3])
