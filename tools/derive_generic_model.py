"""Derive the generic shoulder_mj model data file from openly licensed anatomy.

Reruns the derivation that produced ``shoulder_mj/data/generic_model.toml``. myo-sim 0.2.4 pins
mujoco < 4, so run it in its own virtual environment:

    python -m venv /tmp/derive
    /tmp/derive/bin/pip install myo-sim==0.2.4 scipy pin ezc3d matplotlib
    /tmp/derive/bin/python tools/derive_generic_model.py   # writes the data file (three passes)
    shoulder-mj export --out assets/tmp                     # then refresh assets/ (README)

Inputs (facts, not files, are carried over):
- MyoArm (myo-sim 0.2.4, Apache-2.0), itself converted from the MoBL-ARMS model (Holzbaur et al.
  2005, Ann Biomed Eng 33:829; Saul et al. 2015): bone meshes, joint centres, skin-marker sites,
  and the origin, via points and wrapping obstacles of the 29 glenohumeral and elbow muscle groups.
- Table 2.1 of the thesis (SPEC §3) for segment masses, lengths and inertias; de Leva 1996
  (J Biomech 29:1223) for the humerus centre of mass; Iannotti et al. 1992 for the glenoid size.
- Published musculotendon parameters (../shared/reference/muscle_parameters.md, sources per row).
- The MyoTorso spine of the same package (cervical spine, T1 and T8 vertebra meshes) for C7 and
  T8; the Seth et al. 2019 thoracoscapular model's scapula triangle for the scapula's size.
- Ludewig et al. 2009 (through kinematics.rhythm) for the reference posture of the girdle.
- Scapulothoracic muscle attachments (not in MoBL) placed on this model's own landmarks by the
  anatomical description of their attachments (Gray's Anatomy; Klein Breteler et al. 1999):
  the construction is the code below (``scapulothoracic_muscles``).

Frames: MoBL is y-up (x anterior, z lateral); this model's thorax frame is x lateral (to the
subject's right), y anterior, z up, origin at IJ (SPEC §1, DESIGN.md).
"""

from __future__ import annotations

import copy
import pathlib
import sys
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
OUT = REPO / "shoulder_mj" / "data" / "generic_model.toml"
MOBL_TO_THORAX = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
HEIGHT_M, WEIGHT_KG = 1.86, 85.5
HUMERUS_LENGTH = 27 / 177 * HEIGHT_M  # Table 2.1, male
FOREARM_LENGTH = 28.3 / 177 * HEIGHT_M  # Table 2.1, male (ulna = radius length)
MYO = "MyoArm/MoBL (myo-sim 0.2.4; Holzbaur et al. 2005)"

BODY_OF_MOBL = {
    "thorax_mobl": "thorax", "sc_holder": "thorax", "clavicle_r": "clavicle",
    "clavphant_r": "clavicle", "scapula_r": "scapula", "scapphant_r": "scapula",
    "humphant_r": "humerus", "humphant1_r": "humerus", "humerus_r": "humerus",
    "ulna_r": "ulna",
}  # every other MoBL body (radius, carpals, hand) is lumped into the radius


SPINE = {  # geom -> (mesh file, position, quaternion) in `torso` of myotorso_chain.xml
    "spine_cervical": ("hat_cervical.stl", (-0.005, -0.01, 0.0), "1 0 0 0"),  # body neck
    "spine_t1": ("thoracic1_s.stl", (-0.028, 0.375, 0.0), "0.988771 0 0 -0.149438"),
    "spine_t8": ("thoracic8_s.stl", (-0.045, 0.223, 0.0), "0.9998 0 0 -0.0199987"),
}
CHEST_IN_TORSO = np.array([0.02, 0.37, 0.0])  # chest_r (= thorax_mobl) in `torso`, no rotation


def compose_mobl(models: pathlib.Path) -> ET.Element:
    """MyoArm's right arm on its thorax (the torso's ``chest_r`` frame), as one MJCF tree."""
    torso = ET.parse(models / "torso/assets/myotorso_chain.xml").getroot()
    chest = torso.find(".//body[@name='chest_r']")
    spec = ET.Element("mujoco", model="mobl")
    for child in ET.parse(models / "arm/assets/myoarm_r_assets.xml").getroot():
        spec.append(child)
    spec.find("compiler").set("meshdir", str(models))
    thorax = ET.SubElement(ET.SubElement(spec, "worldbody"), "body", name="thorax_mobl")
    # myotorso_chain.xml: the ribcage mesh sits at (0.028, 0.365, 0) in `torso`, chest_r at
    # (0.02, 0.37, 0) with a net identity rotation; the arm attaches at site arm_attach_r.
    ET.SubElement(thorax, "geom", type="mesh", mesh="thorax_r", name="ribcage",
                  pos="0.008 -0.005 0")
    # The cervical spine and thoracic vertebrae of the same torso: their spinous processes
    # place C7 and T8 (extract_landmarks).
    asset = spec.find("asset")
    for name, (file, pos, quat) in SPINE.items():
        ET.SubElement(asset, "mesh", name=name, file=f"meshes/{file}")
        ET.SubElement(thorax, "geom", type="mesh", mesh=name, name=name, quat=quat,
                      pos=" ".join(str(v) for v in np.array(pos) - CHEST_IN_TORSO))
    for child in chest:
        if child.tag in ("geom", "site"):
            item = copy.deepcopy(child)
            item.attrib.pop("class", None)
            thorax.append(item)
    holder = ET.SubElement(thorax, "body", name="sc_holder", pos="0.008335 0.00693 0.025465")
    ET.SubElement(holder, "inertial", pos="0 0 0", mass="0.001", diaginertia="1e-6 1e-6 1e-6")
    for child in ET.parse(models / "arm/assets/myoarm_r_chain.xml").getroot():
        holder.append(child)
    for child in ET.parse(models / "arm/assets/myoarm_r_tendon.xml").getroot():
        spec.append(child)
    return spec


class Mobl:
    """World (thorax-frame) positions of MoBL items at its zero posture, before scaling."""

    def __init__(self, models: pathlib.Path):
        self.tree = compose_mobl(models)
        self.model = mujoco.MjModel.from_xml_string(ET.tostring(self.tree, encoding="unicode"))
        self.data = mujoco.MjData(self.model)
        mujoco.mj_forward(self.model, self.data)

    def _to_thorax(self, p: np.ndarray) -> np.ndarray:
        return p @ MOBL_TO_THORAX.T

    def body(self, name: str) -> np.ndarray:
        return self._to_thorax(self.data.xpos[self.model.body(name).id])

    def site(self, name: str) -> np.ndarray:
        return self._to_thorax(self.data.site_xpos[self.model.site(name).id])

    def joint_axis(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """A hinge's anchor and unit axis in the thorax frame."""
        j = self.model.joint(name).id
        return self._to_thorax(self.data.xanchor[j]), self._to_thorax(self.data.xaxis[j])

    def site_body(self, name: str) -> str:
        return self.model.body(self.model.site_bodyid[self.model.site(name).id]).name

    def geom(self, name: str) -> dict:
        g = self.model.geom(name)
        rot = MOBL_TO_THORAX @ self.data.geom_xmat[g.id].reshape(3, 3)
        kind = {mujoco.mjtGeom.mjGEOM_SPHERE: "sphere", mujoco.mjtGeom.mjGEOM_CYLINDER: "cylinder"}
        return {
            "type": kind[int(self.model.geom_type[g.id])],
            "center": self._to_thorax(self.data.geom_xpos[g.id]),
            "axis": rot[:, 2],
            "radius": float(self.model.geom_size[g.id][0]),
            "half_length": float(self.model.geom_size[g.id][1]),
            "mobl_body": self.model.body(self.model.geom_bodyid[g.id]).name,
        }

    def mesh_vertices(self, geom_name: str) -> np.ndarray:
        g = self.model.geom(geom_name)
        mesh = self.model.geom_dataid[g.id]
        start = self.model.mesh_vertadr[mesh]
        v = self.model.mesh_vert[start:start + self.model.mesh_vertnum[mesh]]
        world = v @ self.data.geom_xmat[g.id].reshape(3, 3).T + self.data.geom_xpos[g.id]
        return self._to_thorax(world)

    def tendon_path(self, muscle: str) -> list[tuple[str, str, str | None]]:
        spatial = self.tree.find(f".//spatial[@name='{muscle}_tendon']")
        return [("site", e.get("site"), None) if e.tag == "site"
                else ("wrap", e.get("geom"), e.get("sidesite")) for e in spatial]


# ---------------------------------------------------------------------------------------------
# landmarks


def extract_landmarks(mobl: Mobl) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """The 21 landmarks (unscaled, thorax frame with MoBL origin) and how each was found."""
    rib = mobl.mesh_vertices("ribcage")
    scap = mobl.mesh_vertices("scapula_r")
    midline = rib[np.abs(rib[:, 0]) < 0.012]
    anterior = midline[midline[:, 1] > 0.0]
    lm: dict[str, np.ndarray] = {}
    how: dict[str, str] = {}
    lm["IJ"] = anterior[np.argmax(anterior[:, 2])]
    how["IJ"] = "highest anterior midline vertex of the MoBL ribcage mesh (manubrium notch)"
    lm["PX"] = anterior[np.argmin(anterior[:, 2])]
    how["PX"] = "lowest anterior midline vertex of the ribcage mesh (xiphoid tip)"
    # C7 and T8 on the spinous-process tips (ISB, Wu et al. 2005) of the torso's own spine
    # (until 2026-12 they were put 1 cm behind the ribcage: C7-T8 was 234 mm, TSM 188 mm).
    t8 = mobl.mesh_vertices("spine_t8")
    lm["T8"] = t8[np.argmin(t8[:, 1])]
    how["T8"] = ("tip of the T8 spinous process: most posterior vertex of the MyoTorso T8 "
                 "vertebra (myo-sim 0.2.4 thoracic8_s.stl, placed as in myotorso_chain.xml)")
    cervical = mobl.mesh_vertices("spine_cervical")
    c7 = cervical[cervical[:, 2] < cervical[:, 2].min() + 0.03]
    lm["C7"] = c7[np.argmin(c7[:, 1])]
    how["C7"] = ("tip of the C7 spinous process (vertebra prominens): most posterior vertex of the "
                 "lowest 3 cm of the MyoTorso cervical spine (myo-sim 0.2.4 hat_cervical.stl), "
                 "just above the T1 spinous process")
    lm["SC"] = mobl.body("clavicle_r")
    how["SC"] = f"sternoclavicular joint centre of {MYO}"
    lm["AC"] = mobl.body("scapula_r")
    how["AC"] = f"acromioclavicular joint centre (scapula origin) of {MYO}"
    upper = scap[scap[:, 2] > -0.01]
    lm["AA"] = upper[np.argmax(upper[:, 0] - upper[:, 1])]
    how["AA"] = "most postero-lateral vertex of the acromion (scapula mesh, upper part)"
    lm["AI"] = scap[np.argmin(scap[:, 2])]
    how["AI"] = "lowest vertex of the scapula mesh"
    lm["TS"] = trigonum_spinae(scap, lm["AA"])
    how["TS"] = ("trigonum spinae: the medial-border vertex of the scapula mesh nearest the line "
                 "of the scapular spine's crest, where the spine meets the medial border")
    lm["GH"] = mobl.body("humerus_r")
    how["GH"] = f"glenohumeral rotation centre (humeral head sphere centre) of {MYO}"
    # The epicondyles lie on the humero-ulnar flexion axis within a few millimetres; putting
    # them on MoBL's axis makes this model's elbow hinge (through HU along EM->EL, Eq 2.1)
    # MoBL's, whose elbow muscle paths were built and validated about it (Holzbaur 2005).
    axis_point, axis = mobl.joint_axis("elbow_flexion_r")
    for code, marker, side in (("EL", "Elbow_Lateral_marker_r", "lateral"),
                               ("EM", "Elbow_Medial_marker_r", "medial")):
        p = mobl.site(marker)
        lm[code] = axis_point + axis * ((p - axis_point) @ axis)
        how[code] = (f"{side} epicondyle marker of {MYO} projected onto MoBL's elbow flexion "
                     "axis")
    lm["HU"] = 0.5 * (lm["EM"] + lm["EL"])
    how["HU"] = "midpoint of EM and EL (SPEC §1)"
    lm["US"] = mobl.site("Ulna_marker_r")
    how["US"] = f"ulnar styloid marker of {MYO}"
    lm["RS"] = mobl.site("Radius_marker_r")
    how["RS"] = f"radial styloid marker of {MYO}"
    glenoid_landmarks(scap, lm, how)
    return lm, how


def trigonum_spinae(scap: np.ndarray, aa: np.ndarray) -> np.ndarray:
    """TS, the root of the scapular spine on the medial border (ISB, Wu et al. 2005).

    The blade is the least-squares plane of the vertices medial to the glenoid neck (the 40 %
    of the mesh's width nearest the medial border); the spine's crest is the vertices more than
    6 mm behind it, medial to the acromion (the 70 % nearest the medial border) and above the
    blade's middle height; the crest's principal line is extended medially and TS is the
    medial-border vertex (the most medial vertex of each 5 mm height slice) nearest that line.
    Until 2026-12 TS was the most medial vertex above an arbitrary height, 4 cm below the spine
    root: TS-AI was 74 mm (TSM 117 mm)."""
    lo, hi = scap[:, 0].min(), scap[:, 0].max()
    blade = scap[scap[:, 0] < lo + 0.4 * (hi - lo)]
    centre = blade.mean(axis=0)
    normal = np.linalg.svd(blade - centre)[2][2]
    normal *= -np.sign(normal[1])  # posterior
    crest = scap[((scap - centre) @ normal > 0.006) & (scap[:, 0] < lo + 0.7 * (hi - lo))
                 & (scap[:, 2] > centre[2])]
    crest_centre = crest.mean(axis=0)
    direction = np.linalg.svd(crest - crest_centre)[2][0]
    slices = np.round(scap[:, 2] / 0.005)
    border = np.array([scap[slices == k][np.argmin(scap[slices == k][:, 0])]
                       for k in np.unique(slices)])
    offset = border - crest_centre
    distance = np.linalg.norm(offset - np.outer(offset @ direction, direction), axis=1)
    return border[np.argmin(distance)]


def glenoid_landmarks(scap: np.ndarray, lm: dict, how: dict) -> None:
    """GC, IG, SG, PG, AG, SN from the scapula mesh vertices of the glenoid fossa: those facing
    GH within a 35° cone about the fossa axis and within 5 mm of the closest of them (the
    articular surface, not the neck behind it); the axis starts as the mean direction of the
    medial-facing vertices near the head and is refined three times."""
    offset = scap - lm["GH"]
    distance = np.linalg.norm(offset, axis=1)
    direction = offset / distance[:, None]
    medial = (direction[:, 0] < -0.6) & (distance < 0.045)
    axis = direction[medial].mean(axis=0)
    for _ in range(3):
        axis /= np.linalg.norm(axis)
        cone = direction @ axis > np.cos(np.radians(35.0))
        fossa = cone & (distance < distance[cone].min() + 0.005)
        axis = scap[fossa].mean(axis=0) - lm["GH"]
    centre = scap[fossa].mean(axis=0)
    normal = (centre - lm["GH"]) / np.linalg.norm(centre - lm["GH"])  # head centre -> glenoid
    # superior: the thorax vertical in the fossa plane (the mesh vertices are too sparse to give
    # the fossa's long axis reliably)
    superior = np.array([0.0, 0.0, 1.0]) - normal[2] * normal
    superior /= np.linalg.norm(superior)
    anterior = np.cross(normal, superior)
    anterior *= np.sign(anterior[1])
    lm["GC"] = centre
    how["GC"] = ("centroid of the glenoid-fossa vertices of the scapula mesh (facing GH in a 35° "
                 "cone, within 5 mm of the closest)")
    # Fossa extent: Iannotti et al. 1992 (height 39 mm, width 29 mm), centred on GC.
    lm["SG"], lm["IG"] = centre + 0.0195 * superior, centre - 0.0195 * superior
    lm["AG"], lm["PG"] = centre + 0.0145 * anterior, centre - 0.0145 * anterior
    for code in ("SG", "IG", "AG", "PG"):
        how[code] = ("GC ± half the mean glenoid height 39 mm / width 29 mm (Iannotti et al. "
                     "1992) along the thorax vertical in the fossa plane and across it")
    lm["SN"] = centre + 0.015 * normal - 0.010 * anterior
    how["SN"] = ("GC moved 15 mm medially (away from the head) and 10 mm posteriorly: the base of "
                 "the scapular spine behind the glenoid neck")


# ---------------------------------------------------------------------------------------------
# scaling the MoBL anatomy to the generic subject


# The scapula triangle of the Seth et al. 2019 thoracoscapular model (TSM, opensim-core
# ThoracoscapularShoulderModel.osim) at its default pose, markers aa, ts, ai, measured with
# OpenSim 4.6 [m]. The MoBL scapula is smaller: scaled by the humerus factor alone its sides
# are AA-TS 107, TS-AI 113, AA-AI 152 mm (TSM 132, 117, 176 mm).
TSM_SCAPULA_TRIANGLE = {("AA", "TS"): 0.1321, ("TS", "AI"): 0.1172, ("AA", "AI"): 0.1763}
ARM = ("humerus", "ulna", "radius")


class Scaler:
    """MoBL point -> generic-model point: origin IJ, body scale; the scapula further scaled
    about AC to the TSM's triangle, the arm translated with the glenoid; then the forearm scale
    about HU."""

    def __init__(self, lm: dict[str, np.ndarray], posture: dict | None = None):
        self.posture = {}  # body -> (rotation, translation), applied last (main)
        self.origin = lm["IJ"].copy()
        self.body_scale = HUMERUS_LENGTH / np.linalg.norm(lm["GH"] - lm["HU"])
        self.scapula_scale, self.arm_shift, self.forearm_scale = 1.0, np.zeros(3), 1.0
        self.ac = self.body_scale * (lm["AC"] - self.origin)
        # The one scapula factor that makes the largest relative difference of the three sides
        # from the TSM's smallest: f = 2 / (min r + max r), r = side / TSM side. Scaling about
        # AC keeps the clavicle's joint; the glenoid moves by (f - 1)(GC - AC), and the arm
        # moves with it so the humeral head stays centred in the glenoid (GH - GC kept).
        ratios = [np.linalg.norm(self.point(lm[a], "scapula") - self.point(lm[b], "scapula"))
                  / side for (a, b), side in TSM_SCAPULA_TRIANGLE.items()]
        self.scapula_scale = 2.0 / (min(ratios) + max(ratios))
        glenoid = self.point(lm["GC"], "humerus")  # GC before the scapula scale
        self.arm_shift = (self.scapula_scale - 1.0) * (glenoid - self.ac)
        self.hu = self.point(lm["HU"], "humerus")
        self.forearm_scale = FOREARM_LENGTH / np.linalg.norm(self.point(lm["US"], "ulna")
                                                             - self.hu)
        self.posture = posture or {}

    def point(self, p: np.ndarray, body: str) -> np.ndarray:
        q = self.body_scale * (np.asarray(p) - self.origin)
        if body == "scapula":
            q = self.ac + self.scapula_scale * (q - self.ac)
        elif body in ARM:
            q = q + self.arm_shift
        if body in ("ulna", "radius"):
            q = self.hu + self.forearm_scale * (q - self.hu)
        if body in self.posture:
            rotation, translation = self.posture[body]
            q = rotation @ q + translation
        return q

    def direction(self, v: np.ndarray, body: str) -> np.ndarray:
        """A direction fixed in ``body``, moved with it."""
        return self.posture[body][0] @ v if body in self.posture else np.asarray(v)

    def length(self, value: float, body: str) -> float:
        factor = self.body_scale * (self.forearm_scale if body in ("ulna", "radius") else 1.0)
        return value * factor * (self.scapula_scale if body == "scapula" else 1.0)


LANDMARK_BODY = {
    "IJ": "thorax", "PX": "thorax", "C7": "thorax", "T8": "thorax", "SC": "clavicle",
    "AC": "scapula", "AA": "scapula", "TS": "scapula", "AI": "scapula", "GH": "humerus",
    "EM": "humerus", "EL": "humerus", "HU": "humerus", "US": "ulna", "RS": "radius",
    "GC": "scapula", "IG": "scapula", "SG": "scapula", "PG": "scapula", "AG": "scapula",
    "SN": "scapula",
}


# ---------------------------------------------------------------------------------------------
# ribcage ellipsoids (SPEC §1, §3)


def fit_axis_aligned_ellipsoid(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Geometric least-squares fit of an axis-aligned ellipsoid (centre, semi-axes), started
    from the bounding box: residual = (|(p - c) / e| - 1) · mean(e) per point."""
    from scipy.optimize import least_squares

    lo, hi = points.min(axis=0), points.max(axis=0)

    def residual(x: np.ndarray) -> np.ndarray:
        c, e = x[:3], x[3:]
        return (np.linalg.norm((points - c) / e, axis=1) - 1.0) * e.mean()

    fit = least_squares(residual, np.concatenate([(lo + hi) / 2, (hi - lo) / 2]))
    return fit.x[:3], fit.x[3:]


# ---------------------------------------------------------------------------------------------
# inertial parameters (SPEC §3, Table 2.1)


def mesh_inertia(mobl: Mobl, geom: str, mass: float, scaler: Scaler, body: str):
    """Centre of mass and inertia (about it, thorax axes) of a bone mesh as a uniform solid of the
    given mass (MuJoCo's exact mesh inertia), after scaling."""
    mesh = mobl.model.geom_dataid[mobl.model.geom(geom).id]
    start = mobl.model.mesh_vertadr[mesh]
    verts = mobl.model.mesh_vert[start:start + mobl.model.mesh_vertnum[mesh]]
    g = mobl.model.geom(geom)
    world = mobl._to_thorax(verts @ mobl.data.geom_xmat[g.id].reshape(3, 3).T
                            + mobl.data.geom_xpos[g.id])
    scaled = np.array([scaler.point(p, body) for p in world])
    faces = mobl.model.mesh_face[mobl.model.mesh_faceadr[mesh]:
                                 mobl.model.mesh_faceadr[mesh] + mobl.model.mesh_facenum[mesh]]
    spec = mujoco.MjSpec()
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_TRUE
    m = spec.add_mesh(name="bone", uservert=scaled.ravel().tolist(),
                      userface=faces.ravel().tolist())
    m.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_CONVEX
    b = spec.worldbody.add_body(name="bone")
    b.add_freejoint()
    b.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="bone", mass=mass)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    rot = data.ximat[1].reshape(3, 3)
    inertia = rot @ np.diag(model.body_inertia[1]) @ rot.T
    return data.xipos[1].copy(), inertia


def rod_inertia(mass: float, length: float, transverse: float, longitudinal: float,
                axis: np.ndarray) -> np.ndarray:
    """Table 2.1 inertia: radii of gyration as fractions of the segment length, about the COM."""
    it, il = (transverse * length) ** 2 * mass, (longitudinal * length) ** 2 * mass
    return it * (np.eye(3) - np.outer(axis, axis)) + il * np.outer(axis, axis)


# ---------------------------------------------------------------------------------------------
# muscles

K_SPECIFIC_TENSION = 33.011  # N/cm², SPEC §2
V_MAX = 10.0  # optimal fibre lengths per second (Zajac 1989; Thelen 2003)

# MoBL muscle -> (group, origin spread mm, insertion spread mm). Spreads are our estimates of the
# attachment extents across the muscle's width; strings are spread evenly along them.
MOBL_GROUPS = {
    "DELT1": ("deltoid_clavicular", 30, 10), "DELT2": ("deltoid_acromial", 30, 10),
    "DELT3": ("deltoid_scapular", 40, 10), "SUPSP": ("supraspinatus", 40, 10),
    "INFSP": ("infraspinatus", 60, 8), "SUBSC": ("subscapularis", 60, 15),
    "TMIN": ("teres_minor", 25, 8), "TMAJ": ("teres_major", 30, 20),
    "PECM1": ("pectoralis_major_clavicular", 50, 20), "PECM2": ("pectoralis_major_sternal", 80, 30),
    "PECM3": ("pectoralis_major_ribs", 60, 30), "LAT1": ("latissimus_dorsi_thoracic", 80, 20),
    "LAT2": ("latissimus_dorsi_lumbar", 80, 20), "LAT3": ("latissimus_dorsi_iliac", 80, 20),
    "CORB": ("coracobrachialis", 5, 20), "TRIlong": ("triceps_long", 15, 10),
    "TRIlat": ("triceps_lateral", 40, 10), "TRImed": ("triceps_medial", 40, 10),
    "BIClong": ("biceps_long", 5, 10), "BICshort": ("biceps_short", 5, 10),
    "BRA": ("brachialis", 40, 10), "BRD": ("brachioradialis", 30, 5),
    "SUP": ("supinator", 20, 15), "PT": ("pronator_teres", 15, 10),
    "ECRL": ("extensor_carpi_radialis_longus", 10, 5),
    "ECRB": ("extensor_carpi_radialis_brevis", 10, 5), "ECU": ("extensor_carpi_ulnaris", 10, 5),
    "FCR": ("flexor_carpi_radialis", 10, 5), "FCU": ("flexor_carpi_ulnaris", 10, 5),
}

SETH = "Seth et al. 2019 thoracoscapular model (van der Helm; Klein Breteler et al. 1999)"
HOLZ = "Holzbaur et al. 2005"
DAS = "Dynamic Arm Simulator, Chadwick et al. 2014 (Delft data)"
GP = "Garner & Pandy 2003"
# group -> (F_max N or None, PCSA cm² or None, L_opt cm, L_ts cm or None, pennation deg, source)
# PCSA = F_max / K when only F_max is published; L_ts None -> fibre at optimal length at rest.
# The published L_opt and L_ts belong to their models' paths: both are multiplied by one factor
# per group, l_MT,mid / (L_ts + L_opt cos α), so that the fibre is at its optimal length in the
# middle of the group's length range over the standard motions (mid_range_lengths), with the
# published tendon-to-fibre proportion (as OpenSim's scaling keeps that proportion).
# Groups in TSM_REST instead keep the TSM's own operating point at rest: the factor is our path
# length over the TSM's in the same posture (OpenSim's scaling rule, Delp et al. 2007): our rest
# path over the TSM's at its default pose, times SAME_POSTURE (below). The levator scapulae: the
# presets only lengthen it, so the mid-range rule put its rest at l̃_M 0.79 and (on its former
# origin) a shrug of the Seth 2019 trials at 0.34, where it cannot hold the scapula up (issue 24);
# the TSM has 0.92 at rest, 0.73-0.89 there.
PARAMETERS = {
    "subclavius": (None, 2.0, 8.0, 1.0, 0.0, "no published model has it: PCSA 2 cm² estimated "
                   "from its size relative to pectoralis minor (about 1/6 of its volume), L_opt "
                   "from its belly length at rest"),
    "serratus_anterior_upper": (388, None, 9.5, 0.5, 0.0, SETH + "; L_ts 0 in source, 0.5 cm used"),
    "serratus_anterior_middle": (508, None, 15.4, 1.2, 0.0, SETH),
    "serratus_anterior_lower": (430, None, 15.9, 0.5, 0.0,
                                SETH + "; L_ts 0 in source, 0.5 cm used"),
    "trapezius_c1_c6": (202, None, 11.3, 2.7, 0.0, SETH + " (trapezius clavicular)"),
    "trapezius_c7": (1043, None, 11.3, 2.7, 0.0, SETH + " (trapezius scapular superior)"),
    "trapezius_t1": (470, None, 8.3, 3.2, 0.0, SETH + " (trapezius scapular middle)"),
    "trapezius_t2_t7": (414, None, 12.6, 3.5, 0.0, SETH + " (trapezius scapular inferior)"),
    "levator_scapulae": (280, None, 15.8, 1.9, 0.0, SETH),
    "rhomboid_minor": (200, None, 9.9, 1.5, 0.0, SETH + " (rhomboid superior)"),
    "rhomboid_major_t1_t2": (203.5, None, 11.5, 2.8, 0.0, SETH + " (rhomboid inferior, half)"),
    "rhomboid_major_t3_t4": (203.5, None, 11.5, 2.8, 0.0, SETH + " (rhomboid inferior, half)"),
    "pectoralis_minor": (430, None, 11.8, 3.2, 0.0, SETH),
    "pectoralis_major_clavicular": (409, None, 10.9, 1.4, 0.0, SETH),
    "pectoralis_major_sternal": (683, None, 15.0, 2.6, 0.0, SETH + " (thoracic middle)"),
    "pectoralis_major_ribs": (571, None, 18.3, 4.3, 0.0, SETH + " (thoracic inferior)"),
    "latissimus_dorsi_thoracic": (202, None, 21.1, 8.1, 0.0, SETH + " (superior)"),
    "latissimus_dorsi_lumbar": (315, None, 26.6, 9.5, 0.0, SETH + " (middle)"),
    "latissimus_dorsi_iliac": (270, None, 30.6, 6.2, 0.0, SETH + " (inferior)"),
    "deltoid_clavicular": (708, None, 9.4, 8.8, 5.0, SETH + " (anterior)"),
    "deltoid_acromial": (2598, None, 7.5, 6.4, 5.0, SETH + " (middle)"),
    "deltoid_scapular": (1324, None, 9.5, 7.6, 5.0, SETH + " (posterior)"),
    "supraspinatus": (None, 20.84, 5.7, 2.8, 0.0, "PCSA: SPEC §1 (thesis 50 % reduction values); "
                      "L_opt, L_ts: mean of " + SETH + " anterior/posterior"),
    "infraspinatus": (None, 33.32, 6.9, 6.7, 0.0, "PCSA: SPEC §1; L_opt, L_ts: mean of " + SETH),
    "subscapularis": (None, 35.68, 7.1, 5.8, 5.0, "PCSA: SPEC §1; L_opt, L_ts: mean of " + SETH),
    "teres_minor": (None, 6.80, 5.5, 5.1, 0.0, "PCSA: SPEC §1; L_opt, L_ts: " + SETH),
    "teres_major": (851, None, 14.1, 0.6, 0.0, SETH),
    "coracobrachialis": (648, None, 6.8, 10.4, 0.0, SETH),
    "triceps_long": (798.5, None, 13.40, 14.30, 12.0, HOLZ),
    "triceps_medial": (624.3, None, 11.38, 9.08, 9.0, HOLZ),
    "triceps_lateral": (624.3, None, 11.38, 9.80, 9.0, HOLZ),
    "biceps_short": (435.6, None, 13.21, 19.23, 0.0, HOLZ),
    "biceps_long": (624.3, None, 11.57, 27.23, 0.0, HOLZ),
    "brachialis": (987.3, None, 8.58, 5.35, 0.0, HOLZ),
    "brachioradialis": (261.3, None, 17.26, 13.30, 0.0, HOLZ),
    "supinator": (838, None, 2.6, None, 0.0, DAS + "; L_ts from the rest posture"),
    "pronator_teres": (566.2, None, 4.92, 9.80, 10.0, HOLZ),
    "flexor_carpi_radialis": (408, None, 6.3, 24.4, 0.0, DAS),
    "flexor_carpi_ulnaris": (480, None, 5.1, 26.5, 0.0, DAS),
    "extensor_carpi_radialis_longus": (337, None, 8.1, 26.8, 0.0, DAS + "; L_ts " + GP),
    "extensor_carpi_radialis_brevis": (252, None, 5.9, 26.8, 0.0, DAS + "; L_ts " + GP),
    "extensor_carpi_ulnaris": (193, None, 6.2, 28.18, 0.0, DAS + "; L_ts " + GP),
}

DEFAULT_STRINGS = {  # strings per group at export unless overridden (1..20)
    "deltoid_acromial": 4, "deltoid_clavicular": 3, "deltoid_scapular": 4, "infraspinatus": 3,
    "subscapularis": 3, "supraspinatus": 2, "teres_major": 2, "pectoralis_major_sternal": 3,
    "pectoralis_major_ribs": 2, "latissimus_dorsi_thoracic": 2, "serratus_anterior_middle": 2,
    "serratus_anterior_lower": 2, "trapezius_t2_t7": 3,
}


def spread_region(end: np.ndarray, toward: np.ndarray, joint: np.ndarray, width_mm: float,
                  ) -> list[np.ndarray]:
    """Two points across the muscle's width: ⊥ to its line of action and to the joint lever."""
    line = toward - end
    lever = end - joint
    across = np.cross(line, lever)
    norm = np.linalg.norm(across)
    if width_mm == 0 or norm < 1e-9:
        return [end, end]
    across *= 0.5e-3 * width_mm / norm
    return [end - across, end + across]


CHAIN = ("thorax", "clavicle", "scapula", "humerus", "ulna", "radius")
# MoBL via points left out, with the reason. MoBL moves the scapula with the humerus by its
# rhythm; here the scapula has its own coordinates, and this scapula-fixed point above the head
# turned the supraspinatus into an adductor beyond 45° of glenohumeral elevation (moment arm
# -26 mm at 90°, against +10..+25 mm published): without it the string wraps the head sphere.
DROPPED_SITES = {"SUPSP_SUPSP-P2_r"}
# MoBL wraps left out: this humeral cylinder changed the infraspinatus moment arms by < 0.3 mm
# but switched on and off in sagittal flexion with 9 mm moment-arm jumps.
DROPPED_WRAPS = {"infsp_new_cylinder"}
# The humeral head as a wrapping sphere about GH (radius 22 mm: Iannotti et al. 1992 radius of
# curvature 24 ± 2.1 mm minus one SD, inside every cuff insertion). MoBL wraps these muscles
# over smaller or off-centre objects that left their strings up to 15 mm inside the head in the
# standard motions: the listed MoBL wrap is replaced by the head, or (None) the head is added
# just before the insertion.
HUMERAL_HEAD_RADIUS = 0.022
HEAD_WRAPS = {"DELT2": "Deltoid2_ellipsoid_DELT2", "DELT3": "delt3hum_ellipsoid_DELT3",
              "LAT1": "delt2hum_cylinder", "LAT2": "delt2hum_cylinder",
              "LAT3": "delt2hum_cylinder", "INFSP": None, "TMIN": None,
              "TMAJ": None}


# Humeral insertions put where the TSM has them (Seth et al. 2019, whose attachments are Klein
# Breteler et al. 1999's cadaver measurements), as positions [mm] in the humerus landmark frame
# (origin GH, z GH - HU, x EL - EM made normal to z, y = z × x), read from the TSM's .osim in
# OpenSim 4.6 through its markers gu/EpL/EpM (the humerus GH-HU is 284 mm in both models, so no
# scaling). MoBL's humeral via points and humeral wraps of these muscles are dropped (the TSM
# runs them straight to the insertion over thorax/scapula wraps; MoBL's other wraps are kept).
# A string's force on the arm acts at its first humeral point, so MoBL's via points, not its
# insertions, set these moment arms. Humerothoracic moment arms [mm] at 15/30/60/90/120° against
# the TSM (benchmarks/moment_arms_tsm.txt; tests/test_humerothoracic.py asserts ≤ 10 mm):
#   teres major: MoBL's via point 14 mm medial and 6 mm behind the shaft, about 53 mm below GH:
#     abduction -29/-37/-47/-49/-45 (TSM -29/-33/-36/-35/-29), flexion 12 mm too large from
#     90°; lifting MoBL's points to the TSM's 39 mm height alone gave -15 at 15°. Now within
#     1.3 mm of the TSM in abduction, flexion and rotation, over the humeral head (HEAD_WRAPS;
#     straight, the string crossed the head by 13 mm in flexion).
#   teres minor: abduction -17.6 at 15° (TSM -9.6), flexion 9.6 mm off at 120°; now within
#     2.2 mm. The TSM's point lies 21.3 mm from GH, inside this model's 22 mm head sphere: it
#     is moved radially to 1 mm outside it (on the greater tubercle's surface).
#   pectoralis major clavicular: MoBL's via point over the front of the head (20 mm anterior,
#     20 mm below GH): flexion 11.6/8.9/1.6 (TSM 26.2/24.1/13.8), abduction 12 mm too large at
#     15-30°; now within 5.2 mm.
#   pectoralis major sternal: MoBL's via point 39 mm below GH: flexion -31.6 at 90° (TSM
#     -12.7), rotation 10-12 mm too internal; now within 8.4 mm (its thoracic via point stays).
TSM_HUMERAL_INSERTIONS = {"TMAJ": (-0.2, 4.1, -39.1), "TMIN": (11.2, -15.9, -8.8),
                          "PECM1": (-1.0, 9.9, -42.3), "PECM2": (-2.1, 10.0, -26.4)}


# The biceps over the front of the elbow: a cylinder on the humerus about the elbow flexion axis
# (through HU along EL - EM) with a sidesite in front of it. Published biceps moment arms at full
# extension are 12-15 mm (Pigeon et al. 1996; Murray et al. 2000; tests/test_anatomy.py band): the
# tendon crosses the joint in front of the brachialis and capsule. MyoArm's long head has no
# elbow wrap (MoBL's conditional via point BIClong-P9 is not in the MJCF) and the short head's
# ellipsoid sits on the lateral epicondyle: -0.7 / -2.0 mm at extension, so the biceps' shoulder
# action cost nothing at the elbow (unloaded abduction recruited them to 91 / 58 N with every
# other elbow muscle at 0). The listed MoBL wrap is replaced (None: added before the forearm).
BICEPS_ELBOW_RADIUS = 0.0135  # [m] the middle of the 12-15 mm band
ELBOW_WRAPS = {"BIClong": None, "BICshort": "Elbow_BIC_BRD_ellipsoid_BICshort"}


def with_elbow_wrap(items: list[dict], replaced: str | None, obstacles: dict,
                    lm: dict) -> list[dict]:
    """The path over the anterior elbow cylinder (in place of `replaced`, or before the first
    forearm point)."""
    axis = (lm["EL"] - lm["EM"]) / np.linalg.norm(lm["EL"] - lm["EM"])
    front = humerus_landmark_point((0.0, 30.0, 0.0), lm) - lm["GH"]  # 30 mm anterior, ⊥ shaft
    obstacles["biceps_elbow"] = {
        "type": "cylinder", "body": "humerus", "center": lm["HU"], "axis": axis,
        "radius": BICEPS_ELBOW_RADIUS, "half_length": 0.03,
        "source": "cylinder about the elbow flexion axis, radius = biceps moment arm at full "
                  "extension 12-15 mm (Pigeon et al. 1996; Murray et al. 2000)"}
    wrap = {"type": "wrap", "obstacle": "biceps_elbow", "sidesite": lm["HU"] + front}
    kept = [i for i in items if i.get("obstacle") != (replaced or "").lower()]
    k = next(n for n, i in enumerate(kept) if i.get("body") in ("ulna", "radius"))
    return kept[:k] + [wrap] + kept[k:]


def humerus_landmark_point(local_mm, lm: dict) -> np.ndarray:
    """A point given [mm] in the humerus landmark frame (origin GH, z GH - HU, x EL - EM normal
    to z, y = z × x), in the generic frame [m]."""
    z = (lm["GH"] - lm["HU"]) / np.linalg.norm(lm["GH"] - lm["HU"])
    x = lm["EL"] - lm["EM"]
    x = (x - z * (x @ z)) / np.linalg.norm(x - z * (x @ z))
    return lm["GH"] + 1e-3 * np.column_stack([x, np.cross(z, x), z]) @ np.asarray(local_mm)


def with_tsm_insertion(items: list[dict], local_mm, lm: dict, obstacles: dict) -> list[dict]:
    """The path with the TSM's humeral insertion, without MoBL's humeral via points and wraps."""
    def on_humerus(item: dict) -> bool:
        body = item["body"] if item["type"] == "site" else obstacles[item["obstacle"]]["body"]
        return body == "humerus"
    path = [i for i in items[1:-1] if not on_humerus(i)]
    local = np.asarray(local_mm, float)
    outside = 1e3 * HUMERAL_HEAD_RADIUS + 1.0  # [mm] on the head's surface, not inside it
    if np.linalg.norm(local) < outside:
        local *= outside / np.linalg.norm(local)
    return [items[0], *path, dict(items[-1], point=humerus_landmark_point(local, lm))]


def with_head_wrap(items: list[dict], replaced: str | None, obstacles: dict,
                   gh: np.ndarray) -> list[dict]:
    """The path with the humeral-head sphere in place of the wrap `replaced` (None: added
    before the insertion); no sidesite, so MuJoCo takes the shorter way round."""
    obstacles["humeral_head"] = {
        "type": "sphere", "body": "humerus", "center": gh, "radius": HUMERAL_HEAD_RADIUS,
        "source": "sphere about GH, radius 24 ± 2.1 mm minus one SD (Iannotti et al. 1992)"}
    head = {"type": "wrap", "obstacle": "humeral_head"}
    if replaced is None:
        return items[:-1] + [head, items[-1]]
    return [head if item.get("obstacle") == replaced.lower() else item for item in items]


def mobl_muscles(mobl: Mobl, scaler: Scaler, lm: dict) -> tuple[dict, dict]:
    """The 29 MoBL-derived groups: regions, via points and obstacles in the generic frame."""
    muscles, obstacles = {}, {}
    joint_of = {"humerus": lm["GH"], "scapula": lm["GH"], "clavicle": lm["GH"],
                "thorax": lm["GH"], "ulna": lm["HU"], "radius": lm["HU"]}
    for mobl_name, (group, o_width, i_width) in MOBL_GROUPS.items():
        items = []
        for kind, name, side in mobl.tendon_path(mobl_name):
            if name in DROPPED_SITES | DROPPED_WRAPS:
                continue
            if kind == "site":
                body = BODY_OF_MOBL.get(mobl.site_body(name), "radius")
                items.append({"type": "site", "body": body,
                              "point": scaler.point(mobl.site(name), body)})
            else:
                geom = mobl.geom(name)
                body = BODY_OF_MOBL.get(geom["mobl_body"], "radius")
                key = name.lower()
                obstacles[key] = {
                    "type": geom["type"], "body": body,
                    "center": scaler.point(geom["center"], body),
                    "radius": scaler.length(geom["radius"], body),
                    "source": f"{MYO} wrap geom {name}",
                }
                if geom["type"] == "cylinder":
                    obstacles[key]["axis"] = scaler.direction(geom["axis"], body)
                    obstacles[key]["half_length"] = scaler.length(geom["half_length"], body)
                item = {"type": "wrap", "obstacle": key}
                if side:
                    sb = BODY_OF_MOBL.get(mobl.site_body(side), "radius")
                    item["sidesite"] = scaler.point(mobl.site(side), sb)
                items.append(item)
        if CHAIN.index(items[0]["body"]) > CHAIN.index(items[-1]["body"]):
            items.reverse()  # origin = the proximal attachment
        if mobl_name in TSM_HUMERAL_INSERTIONS:
            items = with_tsm_insertion(items, TSM_HUMERAL_INSERTIONS[mobl_name], lm, obstacles)
        if mobl_name in HEAD_WRAPS:
            items = with_head_wrap(items, HEAD_WRAPS[mobl_name], obstacles, lm["GH"])
        if mobl_name in ELBOW_WRAPS:
            items = with_elbow_wrap(items, ELBOW_WRAPS[mobl_name], obstacles, lm)
        first, last = items[0], items[-1]
        nxt = next(i for i in items[1:] if i["type"] == "site")
        prev = next(i for i in reversed(items[:-1]) if i["type"] == "site")
        muscles[group] = {
            "origin": {"body": first["body"], "points": spread_region(
                first["point"], nxt["point"], joint_of[first["body"]], o_width)},
            "insertion": {"body": last["body"], "points": spread_region(
                last["point"], prev["point"], joint_of[last["body"]], i_width)},
            "path": items[1:-1],
            "geometry_source": f"{MYO} muscle {mobl_name}; origin/insertion spread across "
                               f"{o_width}/{i_width} mm (our estimate of the attachment width)",
        }
    return muscles, obstacles


def lift_thoracic_attachments(muscles: dict, centre: np.ndarray, axes: np.ndarray,
                              clearance: float = 0.005) -> None:
    """Thorax points of MoBL paths that fall inside the fitted ribcage ellipsoid (MoBL's ribcage
    differs from the fit) are moved radially out to `clearance` outside it: muscles attach on
    the outer surface of the ribs."""
    target = 1.0 + clearance / axes.min()

    def lift(p: np.ndarray) -> np.ndarray:
        r = np.linalg.norm((p - centre) / axes)
        return p if r >= target else centre + (p - centre) * target / r

    for mus in muscles.values():
        for end in ("origin", "insertion"):
            if mus[end]["body"] == "thorax":
                mus[end]["points"] = [lift(p) for p in mus[end]["points"]]
        for item in mus["path"]:
            if item["type"] == "site" and item["body"] == "thorax":
                item["point"] = lift(item["point"])


def scapulothoracic_muscles(lm: dict, scap: np.ndarray, rib_centre: np.ndarray,
                            rib_axes: np.ndarray) -> tuple[dict, dict]:
    """The 13 groups MoBL lacks, placed on this model's landmarks from their anatomy."""
    up = np.array([0.0, 0.0, 1.0])
    ij, c7, t8 = lm["IJ"], lm["C7"], lm["T8"]

    def vertebra(level: float) -> np.ndarray:
        """Spinous process: C7 = 0, T8 = 8 (linear along C7-T8); negative = cervical, ~2 cm
        each, up and slightly forward along the neck."""
        if level >= 0:
            return c7 + level / 8 * (t8 - c7)
        return c7 + (-level) * 0.018 * up + (-level) * 0.004 * np.array([0, 1.0, 0])

    def rib_surface(height: float, azimuth_deg: float, offset: float = 0.008) -> np.ndarray:
        """A point `offset` outside the fitted ribcage at a height (m, thorax z) and azimuth
        (deg from lateral toward anterior), on the right side."""
        a, b, c = rib_axes
        k = np.sqrt(max(1 - ((height - rib_centre[2]) / c) ** 2, 0.05))
        phi = np.radians(azimuth_deg)
        p = np.array([rib_centre[0] + (a * k + offset) * np.cos(phi),
                      rib_centre[1] + (b * k + offset) * np.sin(phi), height])
        return p

    medial = scap[scap[:, 0] < lm["TS"][0] + 0.02]
    superior_angle = medial[np.argmax(medial[:, 2])]
    coracoid = lm["_coracoid"]
    ac, aa, ts, ai, sc = lm["AC"], lm["AA"], lm["TS"], lm["AI"], lm["SC"]
    clav = lambda f: sc + f * (ac - sc)  # noqa: E731  point along the clavicle
    spine = lambda f: aa + f * (ts - aa)  # noqa: E731  point along the scapular spine
    border = lambda f: superior_angle + f * (ai - superior_angle)  # noqa: E731 medial border
    z_ij = ij[2]
    obstacles = {}

    def serratus(part: str, heights, azimuth, insertion):
        """Strings from the ribs around a vertical cylinder touching the ribcage's cross-section
        ellipse (a k, b k) at its lateral vertex, k at the group's widest section. Its radius is
        the cross-section's b k, reduced until every insertion point (the medial border lies
        over the posterior ribs) is at least 1 cm outside it: MuJoCo does not wrap a string
        whose end is inside, and a string that starts wrapping mid-motion jumps in length.
        Origins on the cylinder, 5 mm out."""
        z = float(np.mean(heights))
        widest = float(np.clip(rib_centre[2], min(heights), max(heights)))  # largest section
        k = np.sqrt(1 - ((widest - rib_centre[2]) / rib_axes[2]) ** 2)
        vertex = rib_centre[0] + rib_axes[0] * k
        radius = rib_axes[1] * k

        def clearance(r: float) -> float:
            axis_point = np.array([vertex - r, rib_centre[1]])
            return min(np.linalg.norm(np.asarray(p)[:2] - axis_point) for p in insertion) - r

        while clearance(radius) < 0.01:
            radius *= 0.98
        centre = np.array([vertex - radius, rib_centre[1], z])
        name = f"ribcage_serratus_{part}"
        obstacles[name] = {
            "type": "cylinder", "body": "thorax", "center": centre, "axis": up,
            "radius": radius, "half_length": 0.1,
            "source": "vertical cylinder tangent to the fitted ribcage ellipsoid's cross-section "
                      "at its lateral vertex, at the widest section the origins span; radius "
                      "the section's antero-posterior semi-axis, reduced to keep the insertions "
                      "1 cm outside",
        }
        phi = np.radians(azimuth)
        origins = [centre + np.array([(radius + 0.005) * np.cos(phi),
                                      (radius + 0.005) * np.sin(phi), h - z]) for h in heights]
        side = centre + np.array([radius + 0.03, -0.03, 0.0])
        return {
            "origin": {"body": "thorax", "points": origins},
            "insertion": {"body": "scapula", "points": insertion},
            "path": [{"type": "wrap", "obstacle": name, "sidesite": side}],
        }

    anat = ("attachments from the anatomy (Gray's Anatomy; Klein Breteler et al. 1999) placed on "
            "this model's landmarks and fitted ribcage: ")
    muscles = {
        "subclavius": {"origin": {"body": "thorax", "points": [
            ij + np.array([0.035, 0.01, -0.025]), ij + np.array([0.045, 0.01, -0.03])]},
            "insertion": {"body": "clavicle", "points": [clav(0.35) - 0.008 * up,
                                                         clav(0.6) - 0.008 * up]},
            "path": [], "geometry_source": anat + "first costal cartilage -> inferior middle "
                                                  "third of the clavicle"},
        "serratus_anterior_upper": serratus(
            "upper", [z_ij - 0.03, z_ij - 0.06], 40.0,
            [superior_angle + 0.01 * np.array([0, 1.0, 0]), border(0.15)]),
        "serratus_anterior_middle": serratus("middle", [z_ij - 0.08, z_ij - 0.13], 45.0,
                                             [border(0.25), border(0.75)]),
        "serratus_anterior_lower": serratus("lower", [z_ij - 0.15, z_ij - 0.22], 40.0,
                                            [border(0.85), ai]),
        "trapezius_c1_c6": {"origin": {"body": "thorax", "points": [vertebra(-6), vertebra(-1)]},
                            "insertion": {"body": "clavicle", "points": [clav(0.65), clav(0.95)]},
                            "path": [], "geometry_source": anat + "ligamentum nuchae C1-C6 -> "
                                                                  "lateral third of the clavicle"},
        "trapezius_c7": {"origin": {"body": "thorax", "points": [vertebra(0), vertebra(0)]},
                         "insertion": {"body": "scapula", "points": [ac, 0.5 * (ac + aa)]},
                         "path": [], "geometry_source": anat + "C7 -> acromion"},
        "trapezius_t1": {"origin": {"body": "thorax", "points": [vertebra(1), vertebra(1)]},
                         "insertion": {"body": "scapula", "points": [spine(0.1), spine(0.45)]},
                         "path": [], "geometry_source": anat + "T1 -> lateral scapular spine"},
        "trapezius_t2_t7": {"origin": {"body": "thorax", "points": [vertebra(2), vertebra(7)]},
                            "insertion": {"body": "scapula", "points": [spine(0.6), spine(1.0)]},
                            "path": [], "geometry_source": anat + "T2-T7 -> medial scapular "
                                                                  "spine (trigonum spinae)"},
        # C1-C4 (vertebra levels -6..-3); the transverse processes 33 mm anterior of the spinous
        # tips, the depth of the TSM's levator origin (Seth et al. 2019: 54 mm anterior of C7's
        # tip at C2's height). Was levels -5..-2 (C2-C5) 10 mm anterior: the path was 65 % of
        # the TSM's, and a shrug shortened its fibre twice as much (issue 24).
        "levator_scapulae": {"origin": {"body": "thorax", "points": [
            vertebra(-6) + np.array([0.03, 0.033, 0]), vertebra(-3) + np.array([0.035, 0.033, 0])]},
            "insertion": {"body": "scapula", "points": [superior_angle, border(0.1)]},
            "path": [], "geometry_source": anat + "transverse processes C1-C4 -> superior angle"},
        "rhomboid_minor": {"origin": {"body": "thorax", "points": [vertebra(0), vertebra(1)]},
                           "insertion": {"body": "scapula", "points": [border(0.2), ts]},
                           "path": [], "geometry_source": anat + "C7-T1 -> medial border at the "
                                                                 "spine root"},
        "rhomboid_major_t1_t2": {"origin": {"body": "thorax", "points": [vertebra(1), vertebra(2)]},
                                 "insertion": {"body": "scapula", "points": [ts, border(0.6)]},
                                 "path": [], "geometry_source": anat + "T1-T2 -> upper medial "
                                                                       "border below the spine"},
        "rhomboid_major_t3_t4": {"origin": {"body": "thorax", "points": [vertebra(3), vertebra(4)]},
                                 "insertion": {"body": "scapula", "points": [border(0.6), ai]},
                                 "path": [], "geometry_source": anat + "T3-T4 -> lower medial "
                                                                       "border to the angle"},
        "pectoralis_minor": {"origin": {"body": "thorax", "points": [
            rib_surface(z_ij - 0.06, 75.0, 0.004), rib_surface(z_ij - 0.11, 70.0, 0.004)]},
            "insertion": {"body": "scapula", "points": [coracoid, coracoid]},
            "path": [], "geometry_source": anat + "ribs 3-5 near their cartilages -> coracoid "
                                                  "process (MoBL biceps-short origin)"},
    }
    for name in ("serratus_anterior_upper", "serratus_anterior_middle", "serratus_anterior_lower"):
        muscles[name]["geometry_source"] = anat + {
            "serratus_anterior_upper": "ribs 1-2 -> superior angle",
            "serratus_anterior_middle": "ribs 3-5 -> medial border",
            "serratus_anterior_lower": "ribs 6-9 -> inferior angle"}[name] + \
            "; wraps a ribcage cylinder"
    return muscles, obstacles


# ---------------------------------------------------------------------------------------------
# TOML writing (by hand: comments carry provenance)


def fmt(v) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(round(float(v), 12))
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {fmt(x)}" for k, x in v.items()) + " }"
    return "[" + ", ".join(fmt(x) for x in v) + "]"


def main(models: pathlib.Path) -> None:
    mobl = Mobl(models)
    raw, how = extract_landmarks(mobl)
    raw["_coracoid"] = mobl.site("BICshort_BICshort-P1_r")
    # The reference posture (q = 0) is the Ludewig et al. 2009 rhythm at 0° humerothoracic
    # elevation: the girdle closest to its absolute ISB angles on the ribcage (kinematics.rhythm,
    # from this model's own landmarks), arm hanging as in MoBL. Derive at MoBL's posture, find
    # that girdle on the model written, move clavicle and scapula there (rigidly; the arm
    # translated with GH) and derive again. Until 2026-12 q = 0 was MoBL's posture (scapular
    # upward rotation 21.6° with the old TS) and the rhythm was applied as changes from it.
    contents = derive(mobl, raw, dict(how), {})
    write_toml(*contents, {g: rest_length(m) for g, m in contents[6].items()})
    contents = derive(mobl, raw, dict(how), rest_posture_of_the_rhythm())
    write_toml(*contents, {g: rest_length(m) for g, m in contents[6].items()})
    write_toml(*contents, mid_range_lengths())  # last pass: on the model just written


def rest_posture_of_the_rhythm() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Rigid moves (rotation, translation; thorax frame) of clavicle, scapula and arm from the
    model just written to the rhythm's absolute girdle at 0° elevation."""
    import pinocchio as pin

    from shoulder_mj.model.definition import load_model
    from shoulder_mj.kinematics.rhythm import RhythmMapping
    from shoulder_mj.model.skeleton import Skeleton

    skeleton = Skeleton(load_model(OUT))
    rest = RhythmMapping(skeleton).girdle(0.0, absolute=True)
    model, data = skeleton.pin_model, skeleton.pin_data
    placements = []
    for q in (np.zeros_like(rest), rest):
        pin.framesForwardKinematics(model, data, skeleton.to_pinocchio(q))
        placements.append({b: data.oMf[model.getFrameId(b)].copy()
                           for b in ("clavicle", "scapula")})
    move = {}
    for body in ("clavicle", "scapula"):
        m = placements[1][body] * placements[0][body].inverse()
        move[body] = (m.rotation.copy(), m.translation.copy())
    gh = skeleton.landmark_positions(rest, ("GH",))["GH"] - skeleton.model.landmarks["GH"]
    for body in ARM:
        move[body] = (np.eye(3), gh)
    move["thorax"] = (np.eye(3), np.zeros(3))
    return move


def derive(mobl: Mobl, raw: dict, how: dict, posture: dict) -> tuple:
    """Everything the data file holds, with the bodies moved rigidly by ``posture``."""
    scaler = Scaler(raw, posture)
    lm = {k: scaler.point(v, LANDMARK_BODY.get(k, "scapula")) for k, v in raw.items()}
    rib = np.array([scaler.point(p, "thorax") for p in mobl.mesh_vertices("ribcage")])
    scap = np.array([scaler.point(p, "scapula") for p in mobl.mesh_vertices("scapula_r")])
    glenoid_landmarks(scap, lm, how)  # again on the scaled bone: the Iannotti sizes are in mm
    # The base ellipsoid stays the fit to the whole ribcage: with TS on the spine root the TS
    # dilation grew from 39 to 64 mm (the fit's dome is 48 mm below the first ribs), but a fit to
    # the posterior ribs above T8 (dilations 37 mm) let the girdle reach Ludewig's rhythm less
    # well (clavicle retraction 10°, scapular internal rotation 11° short, against 6° and 7°),
    # and the muscle wraps and thoracic attachments below need the anterior ribs too.
    rib_centre, rib_axes = fit_axis_aligned_ellipsoid(rib)

    mass = {"clavicle": 0.0018 * WEIGHT_KG, "scapula": 0.0082 * WEIGHT_KG,
            "humerus": 0.024 * WEIGHT_KG, "ulna": 0.62 * 0.017 * WEIGHT_KG,
            "radius": 0.38 * 0.017 * WEIGHT_KG}
    segments = {}
    for body, geom in (("clavicle", "clavicle_r"), ("scapula", "scapula_r")):
        com, inertia = mesh_inertia(mobl, geom, mass[body], scaler, body)
        segments[body] = (com, inertia, "mass: Table 2.1 (SPEC §3); centre of mass and inertia: "
                          f"the {MYO} {body} mesh's convex hull as a uniform solid of that mass")
    shaft = (lm["GH"] - lm["HU"]) / np.linalg.norm(lm["GH"] - lm["HU"])
    segments["humerus"] = (
        lm["GH"] + 0.5772 * (lm["HU"] - lm["GH"]),
        rod_inertia(mass["humerus"], HUMERUS_LENGTH, 0.315, 0.14, shaft),
        "mass, length, inertia: Table 2.1 male (SPEC §3); centre of mass 57.72 % of GH->HU "
        "(de Leva 1996, J Biomech 29:1223)")
    ulna_axis = (lm["HU"] - lm["US"]) / np.linalg.norm(lm["HU"] - lm["US"])
    segments["ulna"] = (0.5 * (lm["HU"] + lm["US"]),
                        rod_inertia(mass["ulna"], FOREARM_LENGTH, 0.275, 0.11, ulna_axis),
                        "Table 2.1 male; centre of mass HU-US midpoint (Eq 2.6)")
    radius_axis = (lm["EL"] - lm["RS"]) / np.linalg.norm(lm["EL"] - lm["RS"])
    segments["radius"] = (0.5 * (lm["EL"] + lm["RS"]),
                          rod_inertia(mass["radius"], FOREARM_LENGTH, 0.275, 0.11, radius_axis),
                          "Table 2.1 male (38 % of the forearm mass, the hand lumped in); centre "
                          "of mass EL-RS midpoint (Eq 2.6)")

    muscles, obstacles = mobl_muscles(mobl, scaler, lm)
    lift_thoracic_attachments(muscles, rib_centre, rib_axes)
    st_muscles, st_obstacles = scapulothoracic_muscles(lm, scap, rib_centre, rib_axes)
    muscles.update(st_muscles)
    obstacles.update(st_obstacles)
    used = {item["obstacle"] for mus in muscles.values() for item in mus["path"]
            if item["type"] == "wrap"}
    obstacles = {name: obs for name, obs in obstacles.items() if name in used}
    return lm, how, segments, mass, rib_centre, rib_axes, muscles, obstacles, scaler


def rest_length(mus: dict) -> float:
    """Polyline length [m] at rest: origin midpoint -> via points -> insertion midpoint (the
    model's `MuscleGroup.rest_path_length`)."""
    points = [np.mean(mus["origin"]["points"], axis=0)]
    points += [item["point"] for item in mus["path"] if item["type"] == "site"]
    points.append(np.mean(mus["insertion"]["points"], axis=0))
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))


# group -> the TSM muscle's musculotendon length [m] at the TSM's default pose
# (ThoracoscapularShoulderModel.osim, OpenSim 4.6: LevatorScapulae 0.163621, l̃_M 0.9165)
TSM_REST = {"levator_scapulae": 0.163621}
# group -> our path over the TSM's in one posture, relative to our q = 0 against the TSM's default:
# q = 0 is not the posture of the TSM's default (the Ludewig rest on our ribcage has the scapula
# upward rotated 10.3° ISB, the TSM's default 1.1° downward, and TS 27-32 mm lower than both
# models put it at the Seth et al. 2019 subject's rest), and our levator, on the superior angle,
# is 1.3-2.9 cm (9-20 %) shorter at that rest than at q = 0. Measured at the first frame (arm at
# the side) of the 12 Seth 2019 trials, each model posed by its own IK of the same markers (ours
# `ik --scale auto`, main 8300688; the TSM the authors' ik_opensim): l_MT / (l_TS + l̃_M,TSM
# l_M0) with our rest-rule parameters, median 0.8976 (0.877-0.919); with it our l̃_M at those
# frames is the TSM's (0.82-0.91; it was 0.71-0.82) and 1.03 at q = 0 (issue 24).
SAME_POSTURE = {"levator_scapulae": 0.8976}


def mid_range_lengths() -> dict[str, float]:
    """Per group, the middle of its mean string length's range over the standard motions
    (the three 0-150° presets on the Ludewig rhythm, and elbow flexion 0-140° at rest), in the
    model just written: the musculotendon length at which its fibre is optimal (TSM_REST
    groups: where it is optimal when l̃_M at rest is the TSM's, PARAMETERS' comment)."""
    import tempfile

    from shoulder_mj.export import MJCF_FILE, export_model
    from shoulder_mj.model.definition import load_model
    from shoulder_mj.model.muscle_paths import MusclePaths
    from shoulder_mj.names import COORDINATES
    from shoulder_mj.kinematics.rhythm import PRESETS, preset_motion
    from shoulder_mj.model.skeleton import Skeleton

    model = load_model(OUT)
    with tempfile.TemporaryDirectory() as folder:
        paths = MusclePaths.from_file(export_model(model, folder, 1)[MJCF_FILE])
    skeleton = Skeleton(model)
    postures = [preset_motion(name, samples=61, skeleton=skeleton).q for name in PRESETS]
    elbow = np.zeros((29, len(COORDINATES)))
    elbow[:, COORDINATES.index("elbow_flexion")] = np.radians(np.linspace(0, 140, 29))
    lengths = np.array([paths.lengths(q) for q in np.vstack(postures + [elbow])])
    rest = paths.lengths(np.zeros(len(COORDINATES)))
    out = {}
    for k, g in enumerate(s.rsplit("_", 1)[0] for s in paths.string_names):
        if g in TSM_REST:  # optimal where the TSM's would be at our rest length's scale
            l_opt, l_ts = PARAMETERS[g][2:4]
            out[g] = rest[k] * (l_ts + l_opt) / 100 / TSM_REST[g] * SAME_POSTURE[g]
        else:
            out[g] = 0.5 * (lengths[:, k].min() + lengths[:, k].max())
    return out


def write_toml(lm, how, segments, mass, rib_centre, rib_axes, muscles, obstacles, scaler,
               optimal_at: dict[str, float]):
    """`optimal_at`: per group the musculotendon length [m] at which its fibre is optimal."""
    from shoulder_mj.names import COORDINATES, MUSCLE_GROUPS

    lines = [
        "# The generic shoulder_mj model: the single source of truth (DESIGN.md).",
        "# Generated by tools/derive_generic_model.py from the sources it names; rerun it rather",
        "# than editing numbers by hand, or edit here and record the change in "
        "assets/CHANGELOG.md.",
        "# Frame: thorax, origin IJ, x lateral (subject's right), y anterior, z up; metres, kg.",
        "# Every position is at the reference posture (all coordinates zero).",
        "",
        "[model]",
        'name = "shoulder_mj generic (EPFL scaled-generic shoulder and elbow)"',
        'side = "right"',
        f"specific_tension_n_per_cm2 = {K_SPECIFIC_TENSION}  # K, SPEC §2",
        f"max_contraction_velocity_per_s = {V_MAX}  # in optimal fibre lengths/s, Zajac 1989",
        "",
        "[subject]",
        'gender = "male"  # SPEC §1',
        f"height_m = {HEIGHT_M}",
        f"weight_kg = {WEIGHT_KG}",
        "age_years = 29",
        f"shoulder_width_m = {fmt(2 * abs(lm['AA'][0]))}  # 2 |AA_x|: distance between both AA",
        "",
        f"# MoBL anatomy scaled by {scaler.body_scale:.6f} (humerus GH-HU = Table 2.1 length),",
        f"# the scapula by a further {scaler.scapula_scale:.6f} about AC (its AA-TS-AI triangle to "
        "the TSM's,",
        f"# Seth et al. 2019), the arm moved with the glenoid by {fmt(scaler.arm_shift)} m,",
        f"# the forearm by a further {scaler.forearm_scale:.6f} about HU "
        "(HU-US = Table 2.1 length).",
        "[landmarks]",
    ]
    for code in ("IJ", "PX", "C7", "T8", "SC", "AC", "AA", "TS", "AI", "GH", "EM", "EL", "HU",
                 "US", "RS", "GC", "IG", "SG", "PG", "AG", "SN"):
        lines.append(f"{code} = {{ body = {fmt(LANDMARK_BODY[code])}, position = {fmt(lm[code])},"
                     f" source = {fmt(how[code])} }}")
    lines += ["", "# Segment inertial parameters; inertia about the centre of mass in thorax axes",
              "# at the reference posture: [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] (kg m²)."]
    for body in ("clavicle", "scapula", "humerus", "ulna", "radius"):
        com, inertia, source = segments[body]
        lines += [f"[segments.{body}]", f"mass = {fmt(mass[body])}", f"com = {fmt(com)}",
                  "inertia = " + fmt([inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1],
                                      inertia[0, 2], inertia[1, 2]]),
                  f"source = {fmt(source)}", ""]
    lines += coordinate_lines(COORDINATES)
    lines += passive_limit_lines()
    lines += [
        "[ribcage]",
        "# Base ellipsoid: axis-aligned least-squares fit to the scaled MoBL ribcage mesh.",
        "# The TS and AI ellipsoids are it dilated by delta so that TS and AI lie on them",
        "# (SPEC §3, Eq 2.14); the model computes the dilations from these landmarks.",
        f"center = {fmt(rib_centre)}",
        f"semi_axes = {fmt(rib_axes)}",
        'source = "geometric least-squares fit of an axis-aligned ellipsoid to the vertices of the'
        ' MoBL ribcage mesh (myo-sim 0.2.4 thorax.stl), scaled"',
        "",
        "[glenoid]",
        "humeral_head_radius_m = 0.030  # SPEC §6 (thesis)",
        "glenoid_radius_m = 0.032  # SPEC §6 (thesis)",
        "fossa_radius_inferior_superior_m = 0.0195  # half of 39 mm height, Iannotti et al. 1992",
        "fossa_radius_posterior_anterior_m = 0.0145  # half of 29 mm width, Iannotti et al. 1992",
        "# The stability cone: apex GH, through the fossa ellipse (GC; IG-SG, PG-AG) (SPEC §2).",
        "",
    ]
    for key, obs in sorted(obstacles.items()):
        lines.append(f"[obstacles.{key}]")
        for field in ("type", "body", "center", "axis", "radius", "half_length", "source"):
            if field in obs:
                lines.append(f"{field} = {fmt(obs[field])}")
        lines.append("")
    for group in MUSCLE_GROUPS:
        mus = muscles[group]
        f_max, pcsa, l_opt, l_ts, penn, source = PARAMETERS[group]
        pcsa_value = pcsa if pcsa is not None else f_max / K_SPECIFIC_TENSION
        factor = 1.0 if l_ts is None else optimal_at[group] / (
            (l_ts + l_opt * np.cos(np.radians(penn))) / 100)
        lines += [f"[muscles.{group}]",
                  f"pcsa_cm2 = {fmt(pcsa_value)}"
                  + ("" if pcsa is not None else f"  # F_max {f_max} N / K"),
                  f"optimal_fiber_length_m = {fmt(factor * l_opt / 100)}"
                  + ("" if l_ts is None else f"  # {l_opt} cm x {factor:.4f}"),
                  "tendon_slack_length_m = " + ("\"rest\"" if l_ts is None else
                                                fmt(factor * l_ts / 100) + f"  # {l_ts} cm x "
                                                f"{factor:.4f}"),
                  f"pennation_deg = {fmt(penn)}",
                  f"strings = {DEFAULT_STRINGS.get(group, 1)}",
                  f"parameter_source = {fmt(source)}",
                  f"geometry_source = {fmt(mus['geometry_source'])}",
                  "origin = " + fmt({'body': mus['origin']['body'],
                                     'points': mus['origin']['points']}),
                  "insertion = " + fmt({'body': mus['insertion']['body'],
                                        'points': mus['insertion']['points']}),
                  "path = ["]
        for item in mus["path"]:
            entry = {k: v for k, v in item.items()}
            lines.append(f"  {fmt(entry)},")
        lines += ["]", ""]
    OUT.write_text("\n".join(lines) + "\n")
    print(f"wrote {OUT}")


COORDINATE_TABLE = [
    # name, body, axis in the body frame, range deg, meaning of positive
    ("sc_axial_rotation", "clavicle", [1, 0, 0], (-30, 60),
     "posterior (backward) rotation about the clavicle long axis x"),
    ("sc_elevation", "clavicle", [0, -1, 0], (-20, 50), "elevation of the lateral end (about -y)"),
    ("sc_protraction", "clavicle", [0, 0, 1], (-40, 40),
     "protraction: lateral end forward (about z)"),
    ("ac_tilt", "scapula", [1, 0, 0], (-40, 40), "posterior tilt (about the spine axis x)"),
    ("ac_upward_rotation", "scapula", [0, -1, 0], (-30, 70),
     "upward rotation: inferior angle lateral (about -y)"),
    ("ac_protraction", "scapula", [0, 0, 1], (-40, 40),
     "protraction: scapula turns forward about z"),
    ("gh_plane_of_elevation", "humerus", [0, 0, 1], (-90, 160),
     "plane of elevation: 0 = frontal (abduction), 90 deg = sagittal (flexion)"),
    ("gh_elevation", "humerus", [0, -1, 0], (-10, 170), "elevation of the humerus in that plane"),
    ("gh_axial_rotation", "humerus", [0, 0, 1], (-120, 90),
     "internal rotation about the shaft z (ISB); an untwisted arm has axial = -plane, "
     "so sagittal flexion needs about -100 deg"),
    ("elbow_flexion", "ulna", [1, 0, 0], (0, 150), "flexion about the ulna x axis (Eq 2.1, 2.3)"),
    ("forearm_pronation", "radius", [0, 0, 1], (-90, 90),
     "pronation about the radius z axis (Eq 2.2, 2.3); 0 = the neutral reference posture"),
]


def coordinate_lines(names) -> list[str]:
    lines = ["# The 11 coordinates (SPEC §1; order is the contract of DESIGN.md). Each is a hinge",
             "# about `axis` in its body's frame (frames built from landmarks,",
             "# shoulder_mj/model/definition.py);",
             "# zero = the reference posture of the landmarks above.", ""]
    assert [c[0] for c in COORDINATE_TABLE] == list(names)
    for name, body, axis, (lo, hi), meaning in COORDINATE_TABLE:
        lines += ["[[coordinates]]", f"name = {fmt(name)}", f"body = {fmt(body)}",
                  f"axis = {fmt(axis)}", f"range_deg = {fmt([float(lo), float(hi)])}",
                  f"positive = {fmt(meaning)}", ""]
    return lines


PASSIVE_LIMITS = {
    # coordinate: limits deg, stiffness N m/deg, transition deg, damping N m s/deg, source
    "elbow_flexion": (
        (0.0, 150.0), 5.0, 2.0, 0.0,
        "limits: full extension at the model's zero (the MoBL elbow hinge, Holzbaur et al. 2005, "
        "is built extended at 0) and flexion 150 deg, the AAOS normal range 0-150 deg (Greene & "
        "Heckman 1994, The Clinical Measurement of Joint Motion); stiffness and transition: our "
        "estimate of a bony and capsular stop, 10 N m within 2 deg beyond the limit, far stiffer "
        "than the muscles near full extension (flexor moment arms < 4 mm there); no damping: "
        "MuJoCo's limit has its own"),
    "forearm_pronation": (
        (-80.0, 80.0), 0.5, 5.0, 0.0,
        "limits: supination 80 deg and pronation 80 deg from neutral, the AAOS normal ranges "
        "(Greene & Heckman 1994); stiffness and transition: our estimate of the interosseous "
        "membrane and radio-ulnar capsules, 2.5 N m within 5 deg beyond the limit; no damping"),
}
"""GH and scapulothoracic coordinates get no stops: the GH capsule's limits depend on the
elevation and plane together (the Z-Y-Z axial coordinate is not the anatomical rotation), and the
scapula is held by the thorax constraints."""


def passive_limit_lines() -> list[str]:
    lines = ["# Passive joint stops (model/passive.py): beyond a limit a spring of the given",
             "# stiffness switched on by a smooth step over the transition (CoordinateLimitForce",
             "# form, OpenSim); a posture resting on a stop lets it carry any moment in its",
             "# direction in load sharing; MuJoCo simulates them as joint limits.", ""]
    for name, (limits, stiffness, transition, damping, source) in PASSIVE_LIMITS.items():
        lines += [f"[passive_limits.{name}]", f"limits_deg = {fmt(list(limits))}",
                  f"stiffness_nm_per_deg = {fmt(stiffness)}",
                  f"transition_deg = {fmt(transition)}",
                  f"damping_nms_per_deg = {fmt(damping)}", f"source = {fmt(source)}", ""]
    return lines


if __name__ == "__main__":
    sys.path.insert(0, str(REPO))
    import myo_sim  # noqa: F401  the derivation's input package

    main(pathlib.Path(myo_sim.__file__).parent / "models")
