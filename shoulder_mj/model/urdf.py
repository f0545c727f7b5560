"""URDF export: the same tree and inertias as the MJCF (one massless link between successive
hinges), landmarks as fixed links `landmark_<CODE>`, and the muscle data in a `<shoulder_mj>`
extension element that standard URDF parsers ignore (documented in docs/model.md)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from shoulder_mj.model.definition import BODIES, PARENT, ShoulderModel
from shoulder_mj.model.mjcf import joint_range, num
from shoulder_mj.model.strings import muscle_strings

EXTENSION_VERSION = "1"
# Intermediate links between successive hinges are massless in the model; URDF tools need a valid
# inertial on every moving link (MuJoCo's import rejects mass or inertia < 1e-15, pybullet gives
# a link without one 1 kg). These are negligible (< 1e-9 N m of gravity torque, 1e-8 of the
# smallest mass-matrix entries) and the smallest values `num` writes (ROUND_OFF).
TINY_MASS = 1e-10  # [kg]
TINY_INERTIA = 1e-10  # [kg m²]
LIMITATIONS = """
  What this URDF cannot express (URDF is a tree of rigid links):
  - the closed loops: the scapulothoracic constraints (TS and AI on their ribcage ellipsoids) and
    the GH joint's cartilage contact;
  - the muscles: their strings, via points, wrapping obstacles and Hill parameters are in the
    <shoulder_mj version="1"> element below, which standard parsers ignore;
  - the passive end stops' moments: the elbow and forearm <limit>s are the stops' angles, the
    stops' springs beyond them are soft joint limits in the MJCF files.
  For them, load the MJCF files next to this one (shoulder_elbow.xml: tendon equalities on the
  ribcage, spatial tendons and tension actuators; shoulder_elbow_muscles.xml: MuJoCo muscles;
  shoulder_elbow_gh6.xml: GH translations) or use the shoulder_mj package (pip install
  shoulder_mj; shoulder_mj.model_files() returns every file's path).
"""


def rpy_of(rotation: np.ndarray) -> np.ndarray:
    """URDF roll-pitch-yaw (R = Rz(y) Ry(p) Rx(r), fixed axes X-Y-Z) of one rotation (3, 3) or
    many (n, 3, 3)."""
    return Rotation.from_matrix(rotation).as_euler("xyz")


def body_placements(model: ShoulderModel) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each moving body's first joint in its parent's frame: its origin (xyz [m]) and rotation
    (URDF roll-pitch-yaw [rad]); the body's further joints sit at that same place."""
    frames = model.frames
    turns = rpy_of(np.array([frames[PARENT[body]].rotation.T @ frames[body].rotation
                             for body in BODIES[1:]]))  # one scipy call: 0.2 ms each
    return {body: (frames[PARENT[body]].to_local(frames[body].origin), turn)
            for body, turn in zip(BODIES[1:], turns)}


def body_inertial(model: ShoulderModel, body: str) -> tuple[np.ndarray, float, np.ndarray]:
    """The body's centre of mass [m], mass [kg] and inertia about the centre [kg m²], all in
    its frame."""
    frame, seg = model.frames[body], model.segments[body]
    return frame.to_local(seg.com), seg.mass, frame.rotation.T @ seg.inertia @ frame.rotation


def landmark_origin(model: ShoulderModel, code: str) -> np.ndarray:
    """The landmark in its body's frame [m]."""
    return model.frames[model.landmark_bodies[code]].to_local(model.landmarks[code])


def urdf_string(model: ShoulderModel, counts: dict[str, int], mesh_dir: str | None = None,
                tool_inertials: bool = True, extension: bool = True) -> str:
    """The model as URDF text; with `mesh_dir` (relative to the file), `<visual>` bone meshes;
    `tool_inertials`: tiny valid inertials on the massless links for other URDF tools (the
    package's own Pinocchio model, Skeleton, keeps them massless: exactly the MJCF's tree);
    `extension`: the <shoulder_mj> element (Skeleton's Pinocchio, which ignores it, goes
    without: its muscle strings are most of the text's cost)."""
    tiny = _tiny_inertial if tool_inertials else (lambda link, inertia=0.0: None)
    robot = ET.Element("robot", name="shoulder_elbow")
    if mesh_dir is not None:
        # MuJoCo's URDF import: keep the relative mesh paths and the visual geoms
        mujoco_ext = ET.SubElement(robot, "mujoco")
        ET.SubElement(mujoco_ext, "compiler", strippath="false", discardvisual="false")
    thorax = ET.SubElement(robot, "link", name="thorax")
    tiny(thorax)  # the fixed base: pybullet would give it 1 kg
    _visual(thorax, model, "thorax", mesh_dir)
    placements = body_placements(model)
    for body in BODIES[1:]:
        joints = [c for c in model.coordinates if c.body == body]
        parent = PARENT[body]
        for i, c in enumerate(joints):
            child = body if i == len(joints) - 1 else f"{body}_{c.name}_link"
            if child != body:
                tiny(ET.SubElement(robot, "link", name=child))
            joint = ET.SubElement(robot, "joint", name=c.name, type="revolute")
            if i == 0:
                xyz, rpy = placements[body]
                ET.SubElement(joint, "origin", xyz=num(xyz), rpy=num(rpy))
            else:
                ET.SubElement(joint, "origin", xyz="0 0 0", rpy="0 0 0")
            ET.SubElement(joint, "parent", link=parent)
            ET.SubElement(joint, "child", link=child)
            ET.SubElement(joint, "axis", xyz=num(c.axis))
            lower, upper = joint_range(model, c)  # a stopped joint: its stops' angles
            ET.SubElement(joint, "limit", lower=num(lower), upper=num(upper),
                          effort="1000", velocity="20")
            parent = child
        link = ET.SubElement(robot, "link", name=body)
        com, mass, inertia = body_inertial(model, body)
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz=num(com), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=num(mass))
        ET.SubElement(inertial, "inertia", ixx=num(inertia[0, 0]), iyy=num(inertia[1, 1]),
                      izz=num(inertia[2, 2]), ixy=num(inertia[0, 1]), ixz=num(inertia[0, 2]),
                      iyz=num(inertia[1, 2]))
        _visual(link, model, body, mesh_dir)
    for code in model.landmarks:
        body = model.landmark_bodies[code]
        # fixed: only pybullet needs a mass (MuJoCo fuses it, Pinocchio adds it to the body)
        tiny(ET.SubElement(robot, "link", name=f"landmark_{code}"), inertia=0.0)
        joint = ET.SubElement(robot, "joint", name=f"landmark_{code}_joint", type="fixed")
        ET.SubElement(joint, "origin", xyz=num(landmark_origin(model, code)), rpy="0 0 0")
        ET.SubElement(joint, "parent", link=body)
        ET.SubElement(joint, "child", link=f"landmark_{code}")
    robot.insert(0, ET.Comment(LIMITATIONS))
    if extension:
        robot.append(_extension(model, counts))
    ET.indent(robot)
    header = ("<?xml version=\"1.0\"?>\n<!-- Generated by shoulder_mj from "
              f"{Path(model.source).name}: regenerate, do not edit. -->\n")
    return header + ET.tostring(robot, encoding="unicode") + "\n"


def _tiny_inertial(link: ET.Element, inertia: float = TINY_INERTIA) -> None:
    """A negligible valid inertial on a link the model has as massless (TINY_MASS comment)."""
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=num(TINY_MASS))
    ET.SubElement(inertial, "inertia", ixx=num(inertia), iyy=num(inertia), izz=num(inertia),
                  ixy="0", ixz="0", iyz="0")


def _visual(link: ET.Element, model: ShoulderModel, body: str, mesh_dir: str | None) -> None:
    """The body's bone mesh (thorax coordinates at the reference posture) in its link frame."""
    if mesh_dir is None:
        return
    frame = model.frames[body]
    visual = ET.SubElement(link, "visual", name=f"{body}_bone_mesh")
    ET.SubElement(visual, "origin", xyz=num(frame.to_local(np.zeros(3))),
                  rpy=num(rpy_of(frame.rotation.T)))
    ET.SubElement(ET.SubElement(visual, "geometry"), "mesh",
                  filename=f"{mesh_dir}/{body}.stl")
    ET.SubElement(visual, "material", name="bone").append(
        ET.Element("color", rgba="0.9 0.87 0.78 1"))


def _extension(model: ShoulderModel, counts: dict[str, int]) -> ET.Element:
    """<shoulder_mj>: ribcage ellipsoids, glenoid, obstacles and strings, in link frames."""
    frames = model.frames
    ext = ET.Element("shoulder_mj", version=EXTENSION_VERSION,
                     specific_tension_n_per_cm2=num(model.specific_tension))
    for label, e in (("base", model.ribcage), ("TS", model.ribcage_ts), ("AI", model.ribcage_ai)):
        ET.SubElement(ext, "ellipsoid", name=f"thorax_ellipsoid_{label}", link="thorax",
                      center=num(e.center), semi_axes=num(e.semi_axes))
    gl = model.glenoid
    ET.SubElement(ext, "glenoid", link="scapula", humeral_head_radius=num(gl.humeral_head_radius),
                  glenoid_radius=num(gl.glenoid_radius),
                  radius_inferior_superior=num(gl.radius_inferior_superior),
                  radius_posterior_anterior=num(gl.radius_posterior_anterior))
    for name, obs in model.obstacles.items():
        attrs = {"name": name, "type": obs.kind, "link": obs.body, "radius": num(obs.radius),
                 "xyz": num(frames[obs.body].to_local(obs.center))}
        if obs.kind == "cylinder":
            attrs["axis"] = num(frames[obs.body].rotation.T @ obs.axis)
            attrs["half_length"] = num(obs.half_length)
        ET.SubElement(ext, "obstacle", **attrs)
    for s in muscle_strings(model, counts):
        g = s.group
        elem = ET.SubElement(ext, "muscle", name=s.name, group=g.name, pcsa_cm2=num(s.pcsa_cm2),
                             max_force=num(s.max_force),
                             optimal_fiber_length=num(g.optimal_fiber_length),
                             tendon_slack_length=num(g.tendon_slack_length),
                             pennation=num(g.pennation_at_optimal),
                             max_contraction_velocity=num(g.max_contraction_velocity))
        ET.SubElement(elem, "point", kind="origin", link=g.origin.body,
                      xyz=num(frames[g.origin.body].to_local(s.origin)))
        for item in s.path:
            if item.kind == "site":
                ET.SubElement(elem, "point", kind="via", link=item.body,
                              xyz=num(frames[item.body].to_local(item.point)))
            else:
                wrap = ET.SubElement(elem, "wrap", obstacle=item.obstacle)
                if item.sidesite is not None:
                    body = model.obstacles[item.obstacle].body
                    wrap.set("sidesite", num(frames[body].to_local(item.sidesite)))
        ET.SubElement(elem, "point", kind="insertion", link=g.insertion.body,
                      xyz=num(frames[g.insertion.body].to_local(s.insertion)))
    return ext
