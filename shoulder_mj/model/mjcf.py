"""MJCF export: hinge joints named as the coordinates, one spatial tendon and one tension (or
MuJoCo muscle) actuator per string, landmark sites, ribcage ellipsoids, keyframe `rest` (issue 2,
DESIGN.md), and the elements that make the file simulate on its own in plain MuJoCo (issue 13):
the scapulothoracic gliding as two tendon equalities, limited GH slides, the passive joint stops
as soft joint limits (issue 11), bone meshes."""

from __future__ import annotations

import copy
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from shoulder_mj.errors import ModelDataError
from shoulder_mj.model.definition import BODIES, PARENT, Coordinate, ShoulderModel
from shoulder_mj.model.passive import JointStop
from shoulder_mj.model.strings import muscle_strings

# The GH hinges' armature keeps forward dynamics regular at the Z-Y-Z singularity (arm hanging,
# elevation 0). 1e-6 (issue 13) left that mode almost massless: under random tensions held 20 ms
# (issue 27) plane and axial rotation spun against each other at up to 10² rad/s and jerked the
# girdle off the ribcage (|Φ| 0.063 at 0.2 s, seed 0) or diverged (bad QACC); 1e-4 (3 % of the
# humerus' axial inertia 3.2e-3 kg m²) holds them (benchmarks/mjcf_held_controls.txt) and moves
# a passive drop of the arm from 90° elevation by 0.007° at 0.25 s.
GH_ARMATURE = 1e-4  # [kg m²]
# Near the Z-Y-Z singularities (elevation 0 and 180°) plane and axial rotation turn the humerus
# about nearly one axis: their difference has little more than the armature's inertia, and under
# random controls it spun at 10³ rad/s (a radian per step) until the step diverged (bad QACC in
# 7 of 20 seeds of the 3-DOF file's 10 s random-control test, 10 of 20 of the gh6 file's, seed 0
# passing by chance). A viscous 0.003 N m s/rad on those two hinges, integrated implicitly,
# damps that mode (0 of 50 seeds fail in either file; 0.001 still failed 4 of 20) and costs
# 0.015 N m at 5 rad/s; more delays the MuJoCo-muscle file's girdle settling (1.2 mm off the
# ribcage after 1 s at 0.01). The package's own simulations zero it (forward.package_dynamics).
GH_SINGULAR_DAMPING = 0.003  # [N m s/rad] on gh_plane_of_elevation and gh_axial_rotation
GH_SINGULAR_HINGES = ("gh_plane_of_elevation", "gh_axial_rotation")
# The passive stops (shoulder_mj.model.passive) as MuJoCo soft joint limits at the stops' angles. A
# limit violated by r > 0 and at rest carries f = k d(r)² r / (dmax² (1 - d(r)) w0) (MuJoCo's
# soft-constraint equilibrium: f = K_ref d r / R with K_ref = k / dmax², R = (1 - d) w0 / d, w0 =
# dof_invweight0), where solref = (-k, -b) sets k and b directly and solimp shapes the impedance
# d(r) from d0 to dmax over the stop's transition w. With k = K (1 - dmax) w0 the moment is the
# stop's K r beyond w; within w, MuJoCo's impedance sigmoid with STOP_IMPEDANCE_SHAPE follows
# the quintic step to 0.7 % of K w (fitted once; docs/passive.md). A small dmax keeps the limit a
# spring (the constraint takes only the fraction d of a sudden load rigidly). w0 is the written
# file's: a model edited afterwards (joints welded, a mass added) has its stop stiffness scaled by
# its new w0 / this w0 (MuJoCo scales soft constraints by the inverse inertia).
STOP_IMPEDANCE = (1e-4, 0.05)  # d0 (MuJoCo's smallest), dmax
STOP_IMPEDANCE_SHAPE = (0.2256, 2.3335)  # sigmoid midpoint, power
STOP_DAMPING_RATIO = 1.0  # of the limit's reference dynamics r'' = -b r' - k r
BONE_SEGMENTS = {  # visual capsules between landmarks (simple shapes)
    "thorax": [("IJ", "PX"), ("C7", "T8")],
    "clavicle": [("SC", "AC")],
    "scapula": [("AA", "TS"), ("TS", "AI"), ("AI", "GC"), ("AC", "AA")],
    "humerus": [("GH", "HU"), ("EM", "EL")],
    "ulna": [("HU", "US")],
    "radius": [("EL", "RS")],
}


# Scapulothoracic gliding in plain MuJoCo (issue 13). MuJoCo has no "point on an ellipsoid"
# equality, and contacts only push (with zero controls the scapula leaves the ribcage: Φ_AI =
# +0.18 after 3 s with TS/AI sphere–ellipsoid contact pairs). A tendon equality is bilateral: the
# spatial tendon `scapulothoracic_<L>` from a thorax site to landmark_<L> keeps a fixed length, so
# L stays on a sphere fitted to its dilated ellipsoid over the patch within SCAPULOTHORACIC_PATCH
# of the rest landmark (the standard motions move TS 4.1 cm and AI 5.8 cm), through the rest
# position exactly; on the patch the sphere is within |Φ| 0.022 (TS) and 0.034 (AI) of it.
# Held random tensions (issue 27) pushed the scapula far beyond the patch (TS and AI up to 28 and
# 31 cm from rest, |Φ| to 0.1 and more) and stretched the soft equality by up to 3.7 mm: a reach
# limit, the tendon `scapulothoracic_<L>_reach` from a thorax site REACH_STANDOFF outside the
# sphere above the rest landmark (its length grows monotonically with the distance along the
# sphere), keeps L on the patch, and the equality is made stiff (RIGID_SOLIMP).
# The equality in the time-constant form (2 timesteps) still stretched 1.8-3.2 mm when the girdle
# whipped (AI at 16.6 m/s, |Φ| 0.054, 3-DOF file, 20 ms hold, seed 19): MuJoCo's constraint sets
# the tendon's J q'' and leaves out J' q', for a point moving at v on the sphere the centripetal
# v² / R, which only the position feedback k r answers: r = v² / (R k), k = 1 / (dmax τ)² =
# 2.5e5 s⁻². In MuJoCo's direct form, stiffness 1 / timestep² and damping 1 / timestep (a
# stretch and its rate gone in one step, as the GH slide limits), k is 1e6 s⁻² and the stretch a
# quarter. The reach limit at 5 ms and MuJoCo's default impedance let TS or AI run 5-12 mm past
# the patch at 5-8 m/s, where the sphere leaves the ellipsoid (|Φ| 0.060, six-DOF, 20 ms hold,
# seed 12): 2 timesteps and RIGID_SOLIMP hold it (the direct form stops the landmark in one step
# and its 2.8 kN jerk threw the GH head 2.8 mm past its limits).
SCAPULOTHORACIC_PATCH = 0.07  # [m] fitted patch and reach limit about the rest landmark
REACH_STANDOFF = 0.05  # [m] the reach tendon's thorax site above the rest landmark
REACH_SOLREF = (0.002, 1.0)  # [s, -] time constant (2 timesteps), damping ratio
TIMESTEP = 0.001  # [s] the files' MuJoCo timestep
EQUALITY_SOLREF = (-1.0 / TIMESTEP**2, -1.0 / TIMESTEP)  # [1/s², 1/s] direct form
# near-rigid impedance (MuJoCo's default 0.9, 0.95) of the equalities, slide limits, backstops
RIGID_SOLIMP = (0.99, 0.999, 0.001, 0.5, 2)
# Bony backstops 10° beyond the passive stops (issue 27): the stops' spring (286 N m/rad at the
# elbow) lets held random tensions push the elbow 25° past its stop (the flexors' and extensors'
# full moments exceed 70 N m); a stiff fixed-tendon limit `<coordinate>_backstop` at 10° holds it.
BACKSTOP = np.radians(10.0)  # [rad] past the stop's angle
BACKSTOP_SOLREF = (0.002, 1.0)  # [s, -]
# the elbow hit its backstop at up to 77 rad/s under held random tensions and went 15.3° past its
# stop (1 of 20 runs, 4 seeds x 5 s): a brake `<coordinate>_backstop_brake` (as the GH slides')
# before the backstop, over the 10° from the stop on (a margin of half the backstop's range would
# brake the elbow within the stops). It was 5°, but the forearm's axial inertia is 0.002 kg m²
# (the mass matrix at rest) and the pronators' and supinators' full tensions turn it with 24 and
# 14 N m: held 20-50 ms they spin it to 245 rad/s, 14° a step, and it crossed 5° in a third of a
# step (16.1° past the stop, six-DOF file, 50 ms hold, seed 4). A passive drop of the arm takes
# the elbow 2.34° past its stop (2.43° with 5°).
BACKSTOP_BRAKE_MARGIN = BACKSTOP  # [rad]
# name endings of the tendons whose limits are for plain MuJoCo only (forward.package_dynamics)
PLAIN_MUJOCO_LIMITS = ("_reach", "_backstop", "_brake")
SCAPULOTHORACIC_LANDMARKS = ("TS", "AI")
# GH slide limits [m] (glenoid axes inferior→superior, posterior→anterior, lateral→medial): the
# head centre stays inside the fossa (half-height 19.5, half-width 14.5 mm), separates at most
# 5 mm laterally (capsule laxity) and sinks at most 3 mm into the glenoid (cartilage). The
# capsule is the spring below; the limits are walls (stopped in one step, GH_SLIDE_LIMIT_SOLREF).
# The cartilage contact itself is the package's callback.
GH_SLIDE_RANGES = {"gh_tx": (-0.01, 0.01), "gh_ty": (-0.01, 0.01), "gh_tz": (-0.005, 0.003)}
GH_SLIDE_STIFFNESS = 2000.0  # [N/m] capsule-like spring about the centred head
GH_SLIDE_DAMPING = 100.0  # [N s/m]
# Held random tensions (issue 27) drive the head across its nearly free range (the capsule spring
# holds 20 N at 10 mm; the muscles' resultant is kN on a head of effective mass 0.24-0.44 kg,
# dof_invweight0 2.3-4.2 /kg) into its limits at 3-8 m/s. A limit acts only once crossed, one
# step's travel (3-8 mm) late, and then relaxes with its reference dynamics (2 timesteps, the
# least MuJoCo allows in the time-constant form, adds about v τ / e): the head went 4.3-7.7 mm
# beyond the limits in 4 of 4 seeds (benchmarks/mjcf_held_controls.txt). Two changes hold it:
# - a brake, the fixed tendon `<slide>_brake` limited at the slide's range with a margin of
#   half the range (from the centre on): zero stiffness, damping 1 / timestep (an approach speed
#   gone in one step), its impedance rising from 1e-4 at the centre to near-rigid at the limit,
#   so it slows the head's approach to the limit and does not hold it off (a passive drop of the
#   arm from 90°, elbow 90°: over 1 s the head reaches 9.1 mm of the inferior-superior 10 mm,
#   was 10.2, and 4.5 mm of the lateral 5 mm, was 5.1; humerothoracic elevation at 0.25 s 0.65°
#   lower, assets/README.md; a margin of 8 mm let the head 1.3 mm past in one 60 s run);
# - the limits in MuJoCo's direct form, stiffness 1 / timestep², damping 1 / timestep: a
#   penetration and its speed gone in one step (the time-constant form's 2-step floor does not
#   apply); with the brakes and 2 ms limits the head went up to 0.97 mm beyond them (4 seeds
#   x 5 s per hold), with these 0.81 mm.
GH_SLIDE_LIMIT_SOLREF = (-1.0 / TIMESTEP**2, -1.0 / TIMESTEP)  # [1/s², 1/s] direct form
BRAKE_SOLREF = (0.0, -1.0 / TIMESTEP)  # [1/s², 1/s] direct form: damping only
BRAKE_IMPEDANCE = (1e-4, 0.999, 0.5, 2.0)  # d at the margin's edge, at the limit; midpoint, power
# The files' integrator. implicitfast steps v' = v + h (M + h D)^-1 M a, D the velocity
# derivative of the smooth forces (here mostly the tension actuators' force-velocity slope,
# Σ ctrl / v_max Jᵀ J), while the constraint solve finds a for M alone (MuJoCo docs, "Numerical
# integration"): a limit's one-step stop is diluted by m / (m + h D) along its row. Along the GH
# slides (six-DOF) the head's effective mass is 0.42-0.44 kg, 1.6-2.8 kg with h D (h D on the
# gh_tz diagonal 1.1-3.0 kg) under random tensions, so the medial (cartilage) limit removed about
# 1/6 of the head's approach speed per step and let it creep 1.1 mm past (held random controls,
# 1 ms, seed 19, 9 ms after the start).
# MuJoCo's `discrete` integrator solves the constraints in the same metric M + h D (+ h² K) that
# performs the update: 0.04 mm there (a passive drop of the arm: elevation at 0.25 s 0.045°
# lower, the head 0.04 mm further inferior, assets/README.md). It sets a limit's impedance
# against its row's effective joint inertia (joint damping and stiffness; the stopped joints
# have none, so the stops' static moments are unchanged). The 3-DOF and muscle files keep
# implicitfast (no light limited DOF; 0 of 100 held-control runs fail there). The package's own
# simulations step with implicitfast (forward.package_dynamics).
INTEGRATOR = "implicitfast"
SLIDE_INTEGRATOR = "discrete"
# Passive girdle tissues for plain MuJoCo: without them zero controls let the girdle fall to its
# joint limits (13 cm, off the fitted patch). A spring of 50 N m/rad about the rest posture holds
# it within 6° under the arm's weight; 0.5 N m s/rad damps it. The package's own simulations
# prescribe the girdle and switch these off (forward.package_dynamics).
GIRDLE_STIFFNESS = 50.0  # [N m/rad]
GIRDLE_DAMPING = 0.5  # [N m s/rad]
# The tension actuators' force-velocity relation (issue 27): a tension source that keeps its
# commanded tension at any shortening speed puts unbounded power into the light girdle (scapula
# 0.7 kg): held 100 ms, random tensions whipped it to 50 rad/s, AI hit its reach limit at 19 m/s
# (10.8 mm past it in one step), and the limit's 3 kN stop threw the GH head across its slides
# at 9 m/s, 3.7 mm past the far limit (six-DOF file, seed 11, 1.008 s). A muscle's tension falls
# with its shortening speed to 0 at v_max (Hill); the files' tension is ctrl (1 - v / v_max),
# clamped to [0, F_max], v the string's shortening speed and v_max the MuJoCo-muscle file's (the
# data's 10 l_opt/s in MuJoCo's optimal length l_opt cos α): the chord of Hill's curve, exact
# at rest (ctrl = tension, as before), zero with zero controls (a passive drop is unchanged).
# The package's own simulations command exact tensions (forward.package_dynamics).
ACTUATOR_KINDS = ("tension", "muscle")
MUSCLE_ACTIVATION_TIME = (0.01, 0.04)  # [s] activation, deactivation (MuJoCo's defaults)
MUSCLE_OPERATING_RANGE = (0.75, 1.05)  # [L0] MuJoCo's default `range`, used to place L0, LT


ROUND_OFF = 1e-10  # [SI: m, rad, kg, kg m²] magnitudes below this are written as 0
SIGNIFICANT_DIGITS = 10  # keeps the rest posture on both ellipsoids to < 1e-9


def num(values) -> str:
    """Numbers as machine-independent text: |v| < ROUND_OFF written as 0, others rounded to
    SIGNIFICANT_DIGITS (round-off of another CPU or BLAS kernel, ~1e-16 relative, does not reach
    the written digits)."""
    out = []
    for v in np.asarray(values, dtype=float).ravel().tolist():  # Python floats: 10x faster
        if not math.isfinite(v):
            raise ModelDataError(f"cannot export a non-finite number ({v})")
        out.append("0" if abs(v) < ROUND_OFF else f"{v:.{SIGNIFICANT_DIGITS}g}")
    return " ".join(out)


def quat_of(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix."""
    import mujoco

    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(rotation, dtype=float).ravel())
    return q


def scapulothoracic_sphere(model: ShoulderModel, label: str) -> tuple[np.ndarray, float]:
    """Centre [m, thorax] and radius [m] of the sphere that stands for landmark `label`'s dilated
    ellipsoid in the MJCF: least-squares centre of the ellipsoid points within
    SCAPULOTHORACIC_PATCH of the rest landmark (a 1° parametric grid), radius through it."""
    ellipsoid = model.ribcage_ts if label == "TS" else model.ribcage_ai
    rest = model.landmarks[label]
    u, v = np.meshgrid(np.radians(np.arange(-180, 181)), np.radians(np.arange(-90, 91)))
    unit = np.stack([np.cos(v) * np.cos(u), np.cos(v) * np.sin(u), np.sin(v)], axis=-1)
    points = ellipsoid.center + ellipsoid.semi_axes * unit.reshape(-1, 3)
    points = points[np.linalg.norm(points - rest, axis=1) < SCAPULOTHORACIC_PATCH]
    # |p|² = 2 c·p + k is linear in (c, k)
    system = np.column_stack([2 * points, np.ones(len(points))])
    center = np.linalg.lstsq(system, np.sum(points**2, axis=1), rcond=None)[0][:3]
    return center, float(np.linalg.norm(rest - center))


def mjcf_string(model: ShoulderModel, counts: dict[str, int], gh_translations: bool,
                actuators: str = "tension", mesh_dir: str | None = None) -> str:
    """The model as MJCF text; with `gh_translations`, slide joints gh_tx/ty/tz (glenoid axes);
    `actuators` "tension" (ctrl = tension [N]) or "muscle" (MuJoCo muscles, ctrl = excitation);
    with `mesh_dir` (relative to the file), bone meshes <body>.stl as visual geoms."""
    if actuators not in ACTUATOR_KINDS:
        raise ModelDataError(f"unknown actuator kind '{actuators}'; known: "
                             + ", ".join(ACTUATOR_KINDS))
    frames = model.frames
    name = {"tension": "shoulder_elbow_gh6" if gh_translations else "shoulder_elbow",
            "muscle": "shoulder_elbow_muscles"}[actuators]
    root = ET.Element("mujoco", model=name)
    compiler = ET.SubElement(root, "compiler", angle="radian", autolimits="true",
                             inertiafromgeom="false")
    if mesh_dir is not None:
        compiler.set("meshdir", mesh_dir)
        asset = ET.SubElement(root, "asset")
        for body in BODIES:
            ET.SubElement(asset, "mesh", name=f"{body}_mesh", file=f"{body}.stl")
    ET.SubElement(root, "option", timestep=num(TIMESTEP), gravity="0 0 -9.81",
                  integrator=SLIDE_INTEGRATOR if gh_translations else INTEGRATOR)
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "geom", contype="0", conaffinity="0", group="1")
    ET.SubElement(default, "site", size="0.003", group="2")
    ET.SubElement(default, "tendon", width="0.002", rgba="0.8 0.2 0.2 1")
    ET.SubElement(default, "joint", damping="0", armature="0")
    visual = ET.SubElement(root, "visual")
    ET.SubElement(visual, "global", offwidth="1280", offheight="960")
    world = ET.SubElement(root, "worldbody")
    elements: dict[str, ET.Element] = {}
    for body in BODIES:
        parent = world if body == "thorax" else elements[PARENT[body]]
        frame = frames[body]
        if body == "thorax":
            elem = ET.SubElement(parent, "body", name=body, pos=num(frame.origin))
        else:
            pf = frames[PARENT[body]]
            elem = ET.SubElement(parent, "body", name=body, pos=num(pf.to_local(frame.origin)),
                                 quat=num(quat_of(pf.rotation.T @ frame.rotation)))
            seg = model.segments[body]
            inertia = frame.rotation.T @ seg.inertia @ frame.rotation
            ET.SubElement(elem, "inertial", pos=num(frame.to_local(seg.com)), mass=num(seg.mass),
                          fullinertia=num([inertia[0, 0], inertia[1, 1], inertia[2, 2],
                                           inertia[0, 1], inertia[0, 2], inertia[1, 2]]))
            if body == "humerus" and gh_translations:
                axes = frame.rotation.T @ model.glenoid.axes
                for i, (slide, limits) in enumerate(GH_SLIDE_RANGES.items()):
                    ET.SubElement(elem, "joint", name=slide, type="slide", axis=num(axes[:, i]),
                                  range=num(limits), stiffness=num(GH_SLIDE_STIFFNESS),
                                  damping=num(GH_SLIDE_DAMPING),
                                  solreflimit=num(GH_SLIDE_LIMIT_SOLREF),
                                  solimplimit=num(RIGID_SOLIMP))
            for c in model.coordinates:
                if c.body == body:
                    joint = ET.SubElement(elem, "joint", name=c.name, type="hinge",
                                          axis=num(c.axis), range=num(joint_range(model, c)))
                    if c.name.startswith("gh_"):
                        # Z-Y-Z is singular with the arm hanging (plane and axial rotation share
                        # an axis): an armature keeps forward dynamics regular there.
                        joint.set("armature", num(GH_ARMATURE))
                    if c.name in GH_SINGULAR_HINGES:
                        joint.set("damping", num(GH_SINGULAR_DAMPING))
                    if body in ("clavicle", "scapula"):
                        joint.set("stiffness", num(GIRDLE_STIFFNESS))
                        joint.set("damping", num(GIRDLE_DAMPING))
        elements[body] = elem
        for a, b in BONE_SEGMENTS[body]:
            # the stick figure: hidden (group 4) where a bone mesh is drawn
            ET.SubElement(elem, "geom", name=f"{body}_bone_{a}_{b}", type="capsule", size="0.006",
                          fromto=num(np.concatenate([frame.to_local(model.landmarks[a]),
                                                     frame.to_local(model.landmarks[b])])),
                          rgba="0.9 0.87 0.78 1", group="1" if mesh_dir is None else "4")
        if mesh_dir is not None:
            # the mesh's vertices are thorax coordinates at the reference posture
            ET.SubElement(elem, "geom", name=f"{body}_bone_mesh", type="mesh",
                          mesh=f"{body}_mesh", pos=num(frame.to_local(np.zeros(3))),
                          quat=num(quat_of(frame.rotation.T)), rgba="0.9 0.87 0.78 1")
    _ribcage_and_joint_geoms(model, elements)
    for code, position in model.landmarks.items():
        body = model.landmark_bodies[code]
        ET.SubElement(elements[body], "site", name=f"landmark_{code}",
                      pos=num(frames[body].to_local(position)), rgba="0.1 0.3 0.9 1")
    for name, obs in model.obstacles.items():
        attrs = {"name": f"wrap_{name}", "type": obs.kind, "group": "3", "rgba": "0.2 0.8 0.8 0.25",
                 "pos": num(frames[obs.body].to_local(obs.center))}
        if obs.kind == "cylinder":
            attrs["size"] = num([obs.radius, obs.half_length])
            attrs["zaxis"] = num(frames[obs.body].rotation.T @ obs.axis)
        else:
            attrs["size"] = num(obs.radius)
        ET.SubElement(elements[obs.body], "geom", **attrs)

    tendon = ET.SubElement(root, "tendon")
    actuator = ET.SubElement(root, "actuator")
    shared_sites: set[str] = set()
    for string in muscle_strings(model, counts):
        group = string.group
        spatial = ET.SubElement(tendon, "spatial", name=string.name)
        _site(elements, frames, f"{string.name}_origin", group.origin.body, string.origin)
        ET.SubElement(spatial, "site", site=f"{string.name}_origin")
        for j, item in enumerate(string.path, start=1):
            if item.kind == "site":
                site = f"{group.name}_via{j}"
                if site not in shared_sites:
                    _site(elements, frames, site, item.body, item.point)
                    shared_sites.add(site)
                ET.SubElement(spatial, "site", site=site)
            else:
                attrs = {"geom": f"wrap_{item.obstacle}"}
                if item.sidesite is not None:
                    side = f"{group.name}_side{j}"
                    if side not in shared_sites:
                        body = model.obstacles[item.obstacle].body
                        _site(elements, frames, side, body, item.sidesite, group="4")
                        shared_sites.add(side)
                    attrs["sidesite"] = side
                ET.SubElement(spatial, "geom", **attrs)
        _site(elements, frames, f"{string.name}_insertion", group.insertion.body,
              string.insertion)
        ET.SubElement(spatial, "site", site=f"{string.name}_insertion")
        _actuator(actuator, string, actuators)
    _scapulothoracic_equalities(model, root, elements, tendon)
    _joint_stops(model, root)
    if gh_translations:
        for slide, limits in GH_SLIDE_RANGES.items():
            _brake(root.find("tendon"), slide, f"{slide}_brake", limits,
                   (limits[1] - limits[0]) / 2)
    keyframe = ET.SubElement(root, "keyframe")
    nq = len(model.coordinates) + (3 if gh_translations else 0)
    ET.SubElement(keyframe, "key", name="rest", qpos=num(np.zeros(nq)))
    ET.indent(root)
    header = ("<!-- Generated by shoulder_mj from "
              f"{Path(model.source).name}: regenerate, do not edit. -->\n")
    return header + ET.tostring(root, encoding="unicode") + "\n"


def _actuator(actuator: ET.Element, string, kind: str) -> None:
    """One actuator per string. "tension": gear -1, a positive command is a tension that pulls
    (TOOLCHAIN.md), falling with the string's shortening speed (ACTUATOR_KINDS comment).
    "muscle": MuJoCo's muscle with force = K·PCSA of the string; its length range is computed
    so that MuJoCo's optimal length L0 = l_opt cos α_opt and its tendon length LT = l_ts
    (MuJoCo: L0 = Δlengthrange / Δrange, LT = lengthrange₀ - range₀ L0), v_max in L0/s."""
    group = string.group
    optimal = group.optimal_fiber_length * np.cos(group.pennation_at_optimal)
    if kind == "tension":
        # force = ctrl (1 + gainprm[2] v_actuator), v_actuator = -dL/dt (gear -1) the
        # shortening speed: ctrl (1 - v / v_max) (ACTUATOR_KINDS comment)
        shortening_limit = group.max_contraction_velocity / group.optimal_fiber_length * optimal
        ET.SubElement(actuator, "general", name=string.name, tendon=string.name, gear="-1",
                      ctrlrange=num([0.0, string.max_force]), ctrllimited="true",
                      gaintype="affine", gainprm=num([1.0, 0.0, -1.0 / shortening_limit]),
                      biasprm="0 0 0", forcerange=num([0.0, string.max_force]),
                      forcelimited="true")
        return
    length_range = group.tendon_slack_length + optimal * np.array(MUSCLE_OPERATING_RANGE)
    ET.SubElement(actuator, "muscle", name=string.name, tendon=string.name,
                  ctrlrange="0 1", ctrllimited="true", force=num(string.max_force),
                  lengthrange=num(length_range), range=num(MUSCLE_OPERATING_RANGE),
                  timeconst=num(MUSCLE_ACTIVATION_TIME),
                  vmax=num(group.max_contraction_velocity / group.optimal_fiber_length))


def _scapulothoracic_equalities(model: ShoulderModel, root: ET.Element,
                                elements: dict[str, ET.Element], tendon: ET.Element) -> None:
    """Tendons `scapulothoracic_<L>` (after every muscle string) from a thorax site at the fitted
    sphere's centre to landmark_<L>, held at the sphere's radius by equality constraints of the
    same names (SCAPULOTHORACIC_PATCH comment)."""
    equality = ET.Element("equality")
    for label in SCAPULOTHORACIC_LANDMARKS:
        center, _ = scapulothoracic_sphere(model, label)
        name = f"scapulothoracic_{label}"
        ET.SubElement(elements["thorax"], "site", name=f"{name}_centre",
                      pos=num(model.frames["thorax"].to_local(center)),
                      group="5", size="0.002")
        spatial = ET.SubElement(tendon, "spatial", name=name, group="5")
        ET.SubElement(spatial, "site", site=f"{name}_centre")
        ET.SubElement(spatial, "site", site=f"landmark_{label}")
        # MuJoCo holds L - L(qpos0) = polycoef(...) = 0: the radius is the rest length
        ET.SubElement(equality, "tendon", name=name, tendon1=name, polycoef="0 0 0 0 0",
                      solref=num(EQUALITY_SOLREF), solimp=num(RIGID_SOLIMP))
        _, radius = scapulothoracic_sphere(model, label)
        rest = model.landmarks[label]
        site = center + (radius + REACH_STANDOFF) * (rest - center) / radius
        ET.SubElement(elements["thorax"], "site", name=f"{name}_reach",
                      pos=num(model.frames["thorax"].to_local(site)), group="5", size="0.002")
        reach = np.sqrt(REACH_STANDOFF**2 + (radius + REACH_STANDOFF) / radius
                        * SCAPULOTHORACIC_PATCH**2)
        spatial = ET.SubElement(tendon, "spatial", name=f"{name}_reach", group="5",
                                range=num([0.0, reach]), solreflimit=num(REACH_SOLREF),
                                solimplimit=num(RIGID_SOLIMP))
        ET.SubElement(spatial, "site", site=f"{name}_reach")
        ET.SubElement(spatial, "site", site=f"landmark_{label}")
    root.insert(list(root).index(tendon) + 1, equality)


def joint_range(model: ShoulderModel, coordinate: Coordinate) -> tuple[float, float]:
    """The exported joint range [rad] (MJCF `range`, URDF `<limit>`): a stopped coordinate's
    stop limits (shoulder_mj.model.passive), otherwise the coordinate's range."""
    for stop in model.joint_stops:
        if stop.coordinate == coordinate.name:
            return stop.lower, stop.upper
    return coordinate.range


def stop_limit_parameters(stop: JointStop, invweight: float) -> tuple[np.ndarray, np.ndarray]:
    """MJCF (solreflimit, solimplimit) of a stop's soft limit for a joint of MuJoCo weight
    `invweight` (dof_invweight0 [1/(kg m²)]): static moment K r beyond the transition (comment
    at STOP_IMPEDANCE). The stop's damping c is not written: the limit damps with its own b."""
    d0, dmax = STOP_IMPEDANCE
    k = stop.stiffness * (1.0 - dmax) * invweight
    solref = np.array([-k, -2.0 * STOP_DAMPING_RATIO * np.sqrt(k)])
    solimp = np.array([d0, dmax, stop.transition, *STOP_IMPEDANCE_SHAPE])
    return solref, solimp


def _joint_stops(model: ShoulderModel, root: ET.Element) -> None:
    """solreflimit/solimplimit of every stopped joint (the range is already the stop's); the
    joints' weights come from MuJoCo's compilation of the file without its meshes."""
    if not model.joint_stops:
        return
    import mujoco

    bare = copy.deepcopy(root)  # the meshes are files relative to the exported file
    for parent, child in [(p, c) for p in bare.iter() for c in p
                          if c.tag == "asset" or c.get("type") == "mesh"]:
        parent.remove(child)
    compiled = mujoco.MjModel.from_xml_string(ET.tostring(bare, encoding="unicode"))
    joints = {j.get("name"): j for j in root.iter("joint")}
    for stop in model.joint_stops:
        dof = compiled.jnt_dofadr[compiled.joint(stop.coordinate).id]
        solref, solimp = stop_limit_parameters(stop, float(compiled.dof_invweight0[dof]))
        joints[stop.coordinate].set("solreflimit", num(solref))
        joints[stop.coordinate].set("solimplimit", num(solimp))
    tendon = root.find("tendon")
    for stop in model.joint_stops:
        fixed = ET.SubElement(tendon, "fixed", name=f"{stop.coordinate}_backstop",
                              range=num([stop.lower - BACKSTOP, stop.upper + BACKSTOP]),
                              solreflimit=num(BACKSTOP_SOLREF), solimplimit=num(RIGID_SOLIMP))
        ET.SubElement(fixed, "joint", joint=stop.coordinate, coef="1")
        _brake(tendon, stop.coordinate, f"{stop.coordinate}_backstop_brake",
               [stop.lower - BACKSTOP, stop.upper + BACKSTOP], BACKSTOP_BRAKE_MARGIN)


def _brake(tendon: ET.Element, joint: str, name: str, limits, margin: float) -> None:
    """A fixed tendon `name` on `joint` limited at `limits` with `margin`, BRAKE_SOLREF and
    BRAKE_IMPEDANCE over the margin (GH_SLIDE_LIMIT_SOLREF comment): it slows the joint's
    approach to those limits."""
    fixed = ET.SubElement(tendon, "fixed", name=name, range=num(limits), margin=num(margin),
                          solreflimit=num(BRAKE_SOLREF),
                          solimplimit=num([*BRAKE_IMPEDANCE[:2], margin, *BRAKE_IMPEDANCE[2:]]))
    ET.SubElement(fixed, "joint", joint=joint, coef="1")


def _site(elements, frames, name, body, point, group="2") -> None:
    ET.SubElement(elements[body], "site", name=name, pos=num(frames[body].to_local(point)),
                  group=group, size="0.002")


def _ribcage_and_joint_geoms(model: ShoulderModel, elements: dict[str, ET.Element]) -> None:
    thorax = elements["thorax"]
    for label, ellipsoid in (("TS", model.ribcage_ts), ("AI", model.ribcage_ai)):
        ET.SubElement(thorax, "geom", name=f"thorax_ellipsoid_{label}", type="ellipsoid",
                      pos=num(ellipsoid.center), size=num(ellipsoid.semi_axes), group="3",
                      rgba="0.9 0.6 0.5 0.15")
    ET.SubElement(thorax, "geom", name="ribcage", type="ellipsoid", pos=num(model.ribcage.center),
                  size=num(model.ribcage.semi_axes), rgba="0.9 0.87 0.78 0.3")
    frames, gl = model.frames, model.glenoid
    ET.SubElement(elements["scapula"], "geom", name="glenoid_fossa", type="ellipsoid",
                  pos=num(frames["scapula"].to_local(gl.center)),
                  quat=num(quat_of(frames["scapula"].rotation.T @ gl.axes)),
                  size=num([gl.radius_inferior_superior, gl.radius_posterior_anterior, 0.001]),
                  rgba="0.3 0.5 0.9 0.8")
    ET.SubElement(elements["humerus"], "geom", name="humeral_head", type="sphere",
                  pos="0 0 0", size=num(gl.humeral_head_radius), rgba="0.9 0.87 0.78 0.6")


def scene_string(model_file: str) -> str:
    """A scene around an exported model file (floor, lights, camera facing the right shoulder),
    including it by its relative path."""
    root = ET.Element("mujoco", model="shoulder_elbow_scene")
    ET.SubElement(root, "include", file=model_file)
    ET.SubElement(root, "statistic", center="0.15 0 -0.2", extent="0.8")
    visual = ET.SubElement(root, "visual")
    ET.SubElement(visual, "headlight", diffuse="0.5 0.5 0.5", ambient="0.3 0.3 0.3")
    asset = ET.SubElement(root, "asset")
    ET.SubElement(asset, "texture", name="floor", type="2d", builtin="checker", width="512",
                  height="512", rgb1="0.75 0.78 0.8", rgb2="0.62 0.66 0.7")
    ET.SubElement(asset, "material", name="floor", texture="floor", texrepeat="4 4")
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "light", name="key", pos="1 -1.5 1.5", dir="-0.5 0.8 -0.6",
                  directional="true", diffuse="0.6 0.6 0.6")
    ET.SubElement(world, "light", name="fill", pos="-1 -1 1", dir="0.5 0.5 -0.5",
                  directional="true", diffuse="0.3 0.3 0.3")
    # IJ is 1.52 m above the floor for the 1.86 m generic subject (Table 2.1 proportions)
    ET.SubElement(world, "geom", name="floor", type="plane", size="2 2 0.05", pos="0 0 -1.52",
                  material="floor")
    ET.SubElement(world, "camera", name="front_right", pos="0.75 1.1 0.05",
                  xyaxes="-0.83 0.56 0 -0.1 -0.15 0.98", fovy="45")
    ET.indent(root)
    return ("<!-- Generated by shoulder_mj: regenerate, do not edit. -->\n"
            + ET.tostring(root, encoding="unicode") + "\n")
