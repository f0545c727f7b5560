"""OpenSim 4.x export (issue 14): the same bodies, coordinates, landmarks and muscle strings as the
MJCF, as an ``.osim`` model that OpenSim's IK, Static Optimization, CMC and Moco can run.

- Bodies carry our body frames (``ShoulderModel.frames``); the thorax is welded to ground.
- Each body's coordinates are the rotations of one CustomJoint about the same axes in the same
  intrinsic order as ours (SPEC §1: SC and AC X-Y-Z, GH Z-Y-Z, elbow and forearm hinges); axes a
  body does not use are constant rotations of 0.
- The 21 landmarks are markers with their DESIGN.md codes, each at the subject's skin-marker
  point where it has one (``ShoulderModel.marker_offsets``, a subject file's [marker_points]).
- The elbow and forearm stops (shoulder_mj.model.passive) are CoordinateLimitForces.
- Every string is a DeGrooteFregly2016Muscle with its group's l_MO, l_TS, α_O and v_max and
  1/n of F_max, its path points and wrap objects. A MuJoCo sidesite picks the side a string
  wraps on; where it changes MuJoCo's path, OpenSim's quadrant does the same: the wrap object's
  x axis points at the sidesite (for a cylinder, its component across the axis) and the quadrant
  is "+x". A sidesite inside its obstacle makes MuJoCo pull the path through one point of the
  surface; with the obstacle and both neighbouring points on one body that point is fixed there,
  and the .osim has a path point at it (the wrist tori).
- The scapulothoracic constraints Φ_TS = Φ_AI = 0 (SPEC §1, Eq 2.10) hold exactly: OpenSim has
  no point-on-ellipsoid constraint, so each of TS and AI is tied by a PointConstraint to a
  near-massless ``Glider`` body whose CustomJoint from the thorax moves it over its ellipsoid (two
  angle coordinates, the ellipsoid's parametric point as ExpressionBasedFunctions). Motion files
  for the .osim carry the gliders' coordinates too (``glider_coordinates``).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shoulder_mj.errors import SolverError
from shoulder_mj.kinematics.motion import DEPENDENT
from shoulder_mj.model.definition import BODIES, PARENT, Ellipsoid, ShoulderModel
from shoulder_mj.model.passive import JointStop
from shoulder_mj.model.mjcf import mjcf_string, num
from shoulder_mj.model.strings import muscle_strings

OSIM_FILE = "shoulder_elbow.osim"
GLIDED_LANDMARKS = ("TS", "AI")  # held on the ribcage ellipsoids (SPEC §1, Eq 2.10)
GLIDER_MASS = 1e-6  # [kg]: a massless terminal body leaves Simbody's mass matrix singular
WRAP_CYLINDER_LENGTH = 1.0  # [m]: MuJoCo wraps on infinite cylinders


@dataclass(frozen=True)
class Glider:
    """A near-massless body (GLIDER_MASS) that slides on a ribcage ellipsoid: a CustomJoint
    from the thorax whose two coordinates are the longitude λ and latitude φ of the ellipsoid's
    parametric point c + (e_i cos φ cos λ, e_j cos φ sin λ, e_k sin φ) (i, j, k a cyclic order
    of the thorax axes, k the pole), written as ExpressionBasedFunctions of the translations.
    A PointConstraint holds the scapula's landmark on it, so Φ = 0 exactly (Eq 2.10)."""

    landmark: str
    ellipsoid: Ellipsoid
    pole: int  # the thorax axis through the poles (φ = ±90°): the one farthest from the
    # landmark at rest, so that the parametrisation stays regular where the scapula glides

    @property
    def body(self) -> str:
        return f"{self.landmark}_glider"

    @property
    def coordinates(self) -> tuple[str, str]:
        return (f"{self.landmark}_glider_longitude", f"{self.landmark}_glider_latitude")

    @property
    def axes(self) -> tuple[int, int, int]:
        return ((self.pole + 1) % 3, (self.pole + 2) % 3, self.pole)

    def angles(self, points: np.ndarray) -> np.ndarray:
        """(λ, φ) [rad] (..., 2) of points (..., 3) on the ellipsoid, thorax frame [m]."""
        i, j, k = self.axes
        d = (np.asarray(points) - self.ellipsoid.center) / self.ellipsoid.semi_axes
        return np.stack([np.arctan2(d[..., j], d[..., i]),
                         np.arcsin(np.clip(d[..., k], -1.0, 1.0))], axis=-1)

    def point(self, angles: np.ndarray) -> np.ndarray:
        """The ellipsoid's point (..., 3) [m] at (λ, φ) (..., 2) [rad]."""
        i, j, k = self.axes
        longitude, latitude = np.moveaxis(np.asarray(angles), -1, 0)
        d = np.empty(longitude.shape + (3,))
        d[..., i] = np.cos(latitude) * np.cos(longitude)
        d[..., j] = np.cos(latitude) * np.sin(longitude)
        d[..., k] = np.sin(latitude)
        return self.ellipsoid.center + self.ellipsoid.semi_axes * d

    def expressions(self) -> tuple[str, str, str]:
        """The point's offset from the centre along thorax x, y, z as OpenSim (Lepton)
        expressions of ``lon`` and ``lat``."""
        i, j, k = self.axes
        e = self.ellipsoid.semi_axes
        out = [""] * 3
        out[i] = f"{num(e[i])}*cos(lat)*cos(lon)"
        out[j] = f"{num(e[j])}*cos(lat)*sin(lon)"
        out[k] = f"{num(e[k])}*sin(lat)"
        return tuple(out)


def gliders(model: ShoulderModel) -> tuple[Glider, ...]:
    """The gliders of TS (on the ribcage dilated through TS) and AI (SPEC §3)."""
    out = []
    for landmark, ellipsoid in zip(GLIDED_LANDMARKS, (model.ribcage_ts, model.ribcage_ai)):
        rest = (model.landmarks[landmark] - ellipsoid.center) / ellipsoid.semi_axes
        out.append(Glider(landmark, ellipsoid, int(np.argmin(np.abs(rest)))))
    return tuple(out)


def glider_coordinates(model: ShoulderModel, q: np.ndarray) -> dict[str, np.ndarray]:
    """The gliders' coordinate values [rad] (n,) at postures q (n, 11) [rad] with the scapula on
    the ribcage (e.g. from solve_dependent or ik): what a motion file for the .osim carries
    beside the 11 coordinates, so that it meets the file's constraints."""
    from shoulder_mj.model.skeleton import Skeleton

    skeleton = Skeleton(model)
    positions = [skeleton.landmark_positions(p, GLIDED_LANDMARKS) for p in np.atleast_2d(q)]
    out = {}
    for glider in gliders(model):
        angles = glider.angles(np.array([p[glider.landmark] for p in positions]))
        out |= dict(zip(glider.coordinates, angles.T))
    return out


def osim_string(model: ShoulderModel, counts: dict[str, int]) -> str:
    """The model as OpenSim 4 XML (``.osim``)."""
    frames = model.frames
    document = ET.Element("OpenSimDocument", Version="40600")
    root = ET.SubElement(document, "Model", name="shoulder_elbow")
    _text(root, "credits", "shoulder_mj generic shoulder-elbow model; anatomy sources in NOTICE")
    _text(root, "gravity", num([0.0, 0.0, -9.81]))
    _text(root, "length_units", "meters")
    _text(root, "force_units", "N")
    ET.SubElement(root, "Ground", name="ground")
    bodies = ET.SubElement(ET.SubElement(root, "BodySet", name="bodyset"), "objects")
    wraps = _wrap_objects(model, counts)
    for name in BODIES:
        body = ET.SubElement(bodies, "Body", name=name)
        if wraps[name]:
            objects = ET.SubElement(ET.SubElement(body, "WrapObjectSet", name="wrapobjectset"),
                                    "objects")
            objects.extend(wraps[name])
        if name == "thorax":
            _text(body, "mass", "0")
            continue
        segment, frame = model.segments[name], frames[name]
        inertia = frame.rotation.T @ segment.inertia @ frame.rotation
        _text(body, "mass", num(segment.mass))
        _text(body, "mass_center", num(frame.to_local(segment.com)))
        _text(body, "inertia", num([inertia[0, 0], inertia[1, 1], inertia[2, 2],
                                    inertia[0, 1], inertia[0, 2], inertia[1, 2]]))
    joints = ET.SubElement(ET.SubElement(root, "JointSet", name="jointset"), "objects")
    weld = ET.SubElement(joints, "WeldJoint", name="ground_thorax")
    _joint_frames(weld, "/ground", "/bodyset/thorax", np.zeros(3), np.eye(3))
    for name in BODIES[1:]:
        _custom_joints(joints, bodies, model, name)
    _scapulothoracic_constraints(root, bodies, joints, model)
    forces = ET.SubElement(ET.SubElement(root, "ForceSet", name="forceset"), "objects")
    contacts = _inside_wrap_points(model, counts)
    for string in muscle_strings(model, counts):
        _muscle(forces, model, string, contacts)
    for stop in model.joint_stops:
        _coordinate_limit_force(forces, stop)
    markers = ET.SubElement(ET.SubElement(root, "MarkerSet", name="markerset"), "objects")
    for code, position in model.landmarks.items():
        body = model.landmark_bodies[code]
        marker = ET.SubElement(markers, "Marker", name=code)
        _text(marker, "socket_parent_frame", f"/bodyset/{body}")
        _text(marker, "location", num(frames[body].to_local(position)
                                      + model.marker_offsets.get(code, np.zeros(3))))
        _text(marker, "fixed", "true")
    ET.indent(document)
    header = (f'<?xml version="1.0" encoding="UTF-8" ?>\n<!-- Generated by shoulder_mj from '
              f"{Path(model.source).name}: regenerate, do not edit. Scapulothoracic constraints: "
              f"TS and AI held on their ribcage ellipsoids by PointConstraints to the bodies "
              f"TS_glider and AI_glider, which slide on them (motion files also give the "
              f"gliders' coordinates: shoulder_mj.export.osim.glider_coordinates). -->\n")
    return header + ET.tostring(document, encoding="unicode") + "\n"


def _coordinate_limit_force(forces: ET.Element, stop: JointStop) -> None:
    """A joint stop (shoulder_mj.model.passive) as OpenSim's CoordinateLimitForce, whose form it
    follows (stiffness switched on by a smooth step over the transition; units per degree)."""
    force = ET.SubElement(forces, "CoordinateLimitForce", name=f"{stop.coordinate}_stops")
    per_degree = np.radians(1.0)  # [rad/deg]
    _text(force, "coordinate", stop.coordinate)
    _text(force, "upper_stiffness", num(stop.stiffness * per_degree))
    _text(force, "upper_limit", num(np.degrees(stop.upper)))
    _text(force, "lower_stiffness", num(stop.stiffness * per_degree))
    _text(force, "lower_limit", num(np.degrees(stop.lower)))
    _text(force, "damping", num(stop.damping * per_degree))
    _text(force, "transition", num(np.degrees(stop.transition)))


def _text(parent: ET.Element, tag: str, text: str) -> ET.Element:
    element = ET.SubElement(parent, tag)
    element.text = text
    return element


def _xyz_body_fixed(rotation: np.ndarray) -> np.ndarray:
    """OpenSim orientation: body-fixed X-Y-Z angles [rad] of a rotation matrix."""
    from scipy.spatial.transform import Rotation  # only where an .osim is written

    return Rotation.from_matrix(rotation).as_euler("XYZ")


def _joint_frames(joint: ET.Element, parent: str, child: str, translation: np.ndarray,
                  rotation: np.ndarray) -> None:
    """Parent offset frame at the child's origin and orientation, child offset frame = body."""
    name = joint.get("name")
    _text(joint, "socket_parent_frame", f"{name}_parent_offset")
    _text(joint, "socket_child_frame", f"{name}_child_offset")
    frames = ET.SubElement(joint, "frames")
    for label, socket, t, r in (("parent", parent, translation, rotation),
                                ("child", child, np.zeros(3), np.eye(3))):
        frame = ET.SubElement(frames, "PhysicalOffsetFrame", name=f"{name}_{label}_offset")
        _text(frame, "socket_parent", socket)
        _text(frame, "translation", num(t))
        _text(frame, "orientation", num(_xyz_body_fixed(r)))


def _coordinate_runs(coordinates: list) -> list[list]:
    """Successive coordinates split where an axis repeats an earlier one of its run (GH Z-Y-Z):
    OpenSim rejects a CustomJoint with collinear axes, so each run is one joint."""
    runs: list[list] = [[]]
    for c in coordinates:
        axes = [d.axis for d in runs[-1]] + [c.axis]
        if np.linalg.matrix_rank(np.vstack(axes), tol=1e-6) < len(axes):
            runs.append([])
        runs[-1].append(c)
    return runs


def _custom_joints(joints: ET.Element, bodies: ET.Element, model: ShoulderModel,
                   body: str) -> None:
    """The body's coordinates as one CustomJoint, or a chain of them through massless bodies
    `<body>_<coordinate>_link` where an axis repeats (the URDF's naming)."""
    frame, parent_frame = model.frames[body], model.frames[PARENT[body]]
    runs = _coordinate_runs([c for c in model.coordinates if c.body == body])
    parent = PARENT[body]
    for k, run in enumerate(runs):
        child = body if k == len(runs) - 1 else f"{body}_{run[-1].name}_link"
        if child != body:
            link = ET.SubElement(bodies, "Body", name=child)
            _text(link, "mass", "0")
        joint = ET.SubElement(joints, "CustomJoint", name=f"{parent}_{child}")
        if k == 0:
            _joint_frames(joint, f"/bodyset/{parent}", f"/bodyset/{child}",
                          parent_frame.to_local(frame.origin),
                          parent_frame.rotation.T @ frame.rotation)
        else:
            _joint_frames(joint, f"/bodyset/{parent}", f"/bodyset/{child}", np.zeros(3),
                          np.eye(3))
        _spatial_transform(joint, run)
        parent = child


def _spatial_transform(joint: ET.Element, coordinates: list) -> None:
    """Rotations about the coordinates' axes (body-fixed, in order), spare rotation axes
    constant 0, no translation."""
    coordinate_set = ET.SubElement(joint, "coordinates")
    for c in coordinates:
        element = ET.SubElement(coordinate_set, "Coordinate", name=c.name)
        _text(element, "default_value", "0")
        _text(element, "range", num(c.range))
        _text(element, "clamped", "false")
        if c.name in DEPENDENT:  # OpenSim's assembly moves them onto the ribcage
            _text(element, "is_free_to_satisfy_constraints", "true")
    transform = ET.SubElement(joint, "SpatialTransform")
    axes = [c.axis / np.linalg.norm(c.axis) for c in coordinates]
    for spare in np.eye(3):  # constant axes completing an independent set
        if len(axes) < 3 and np.linalg.matrix_rank(np.vstack(axes + [spare]), tol=1e-6) \
                == len(axes) + 1:
            axes.append(spare)
    for i, axis in enumerate(axes):
        transform_axis = ET.SubElement(transform, "TransformAxis", name=f"rotation{i + 1}")
        _text(transform_axis, "coordinates", coordinates[i].name if i < len(coordinates) else "")
        _text(transform_axis, "axis", num(axis))
        if i < len(coordinates):
            _text(ET.SubElement(transform_axis, "LinearFunction", name="function"),
                  "coefficients", "1 0")
    for i, axis in enumerate(np.eye(3)):
        transform_axis = ET.SubElement(transform, "TransformAxis", name=f"translation{i + 1}")
        _text(transform_axis, "coordinates", "")
        _text(transform_axis, "axis", num(axis))


def _scapulothoracic_constraints(root: ET.Element, bodies: ET.Element, joints: ET.Element,
                                 model: ShoulderModel) -> None:
    """Each glider (``Glider``) as a body of GLIDER_MASS on a CustomJoint from the thorax (parent
    frame at the ellipsoid's centre, thorax axes; the coordinates' defaults put it at the
    landmark at rest), and a PointConstraint from the scapula's landmark to it. The dependent
    girdle coordinates and the gliders' are free to satisfy the constraints when OpenSim
    assembles."""
    constraints = ET.SubElement(ET.SubElement(root, "ConstraintSet", name="constraintset"),
                                "objects")
    for glider in gliders(model):
        body = ET.SubElement(bodies, "Body", name=glider.body)
        _text(body, "mass", num(GLIDER_MASS))
        joint = ET.SubElement(joints, "CustomJoint", name=f"thorax_{glider.body}")
        thorax = model.frames["thorax"]
        _joint_frames(joint, "/bodyset/thorax", f"/bodyset/{glider.body}",
                      thorax.to_local(glider.ellipsoid.center), thorax.rotation.T)
        coordinate_set = ET.SubElement(joint, "coordinates")
        rest = glider.angles(model.landmarks[glider.landmark])
        for name, value, span in zip(glider.coordinates, rest, (np.pi, np.pi / 2)):
            element = ET.SubElement(coordinate_set, "Coordinate", name=name)
            _text(element, "default_value", num(value))
            _text(element, "range", num([-span, span]))
            _text(element, "clamped", "false")
            _text(element, "is_free_to_satisfy_constraints", "true")
        transform = ET.SubElement(joint, "SpatialTransform")
        for i, axis in enumerate(np.eye(3)):
            rotation = ET.SubElement(transform, "TransformAxis", name=f"rotation{i + 1}")
            _text(rotation, "coordinates", "")
            _text(rotation, "axis", num(axis))
        for i, (axis, expression) in enumerate(zip(np.eye(3), glider.expressions())):
            translation = ET.SubElement(transform, "TransformAxis", name=f"translation{i + 1}")
            _text(translation, "coordinates", " ".join(glider.coordinates))
            _text(translation, "axis", num(axis))
            function = ET.SubElement(translation, "ExpressionBasedFunction", name="function")
            _text(function, "expression", expression)
            _text(function, "variables", "lon lat")
        constraint = ET.SubElement(constraints, "PointConstraint",
                                   name=f"scapulothoracic_{glider.landmark}")
        _text(constraint, "socket_body_1", "/bodyset/scapula")
        _text(constraint, "socket_body_2", f"/bodyset/{glider.body}")
        _text(constraint, "location_body_1",
              num(model.frames["scapula"].to_local(model.landmarks[glider.landmark])))
        _text(constraint, "location_body_2", num(np.zeros(3)))


def _wrap_objects(model: ShoulderModel, counts: dict[str, int]) -> dict[str, list[ET.Element]]:
    """One OpenSim wrap object per (obstacle, sidesite) pair used by the strings: where the
    sidesite changes MuJoCo's path (``_constraining_sidesites``), x axis towards the sidesite
    (across a cylinder's axis) and quadrant "+x", the half-space MuJoCo's sidesite selects;
    elsewhere "all". The rigid inside wraps (``_inside_wrap_points``: path points) get none."""
    frames, out, seen = model.frames, {b: [] for b in BODIES}, set()
    constraining = _constraining_sidesites(model, counts)
    for group in model.muscles.values():
        for j, item in enumerate(group.path):
            if item.kind != "wrap" or (key := _wrap_name(group.name, item)) in seen \
                    or _rigid_inside_wrap(model, group, j):
                continue
            seen.add(key)
            obstacle = model.obstacles[item.obstacle]
            frame = frames[obstacle.body]
            axis = None if obstacle.axis is None else obstacle.axis / np.linalg.norm(obstacle.axis)
            side = _across(obstacle, item.sidesite) if (group.name, item.obstacle) \
                in constraining else None
            element = ET.Element("WrapCylinder" if obstacle.kind == "cylinder" else "WrapSphere",
                                 name=key)
            _text(element, "xyz_body_rotation",
                  num(_xyz_body_fixed(frame.rotation.T @ _wrap_rotation(axis, side))))
            _text(element, "translation", num(frame.to_local(obstacle.center)))
            _text(element, "quadrant", "all" if side is None else "+x")
            _text(element, "radius", num(obstacle.radius))
            if obstacle.kind == "cylinder":
                _text(element, "length", num(WRAP_CYLINDER_LENGTH))
            out[obstacle.body].append(element)
    return out


def _across(obstacle, sidesite: np.ndarray | None) -> np.ndarray | None:
    """The sidesite's offset from the obstacle's centre, across a cylinder's axis [m]; None
    without a sidesite."""
    if sidesite is None:
        return None
    side = sidesite - obstacle.center
    if obstacle.axis is not None:
        axis = obstacle.axis / np.linalg.norm(obstacle.axis)
        side = side - axis * (side @ axis)
    return side


def _rigid_inside_wrap(model: ShoulderModel, group, index: int) -> bool:
    """Whether path item ``index`` of ``group`` is a wrap whose sidesite lies inside its obstacle
    (MuJoCo then pulls the path through one point of the surface; OpenSim has no such wrap)
    with the obstacle and both neighbouring points on one body: MuJoCo's contact point is then
    fixed on that body and the wrap is exactly a path point there."""
    item = group.path[index]
    if item.kind != "wrap" or item.sidesite is None:
        return False
    obstacle = model.obstacles[item.obstacle]
    if np.linalg.norm(_across(obstacle, item.sidesite)) >= obstacle.radius:
        return False
    before = group.origin.body if index == 0 else group.path[index - 1].body
    after = group.insertion.body if index == len(group.path) - 1 else group.path[index + 1].body
    return before == after == obstacle.body


def _inside_wrap_points(model: ShoulderModel, counts: dict[str, int]
                        ) -> dict[tuple[str, int], np.ndarray]:
    """(string, path index) -> MuJoCo's contact point [thorax frame, reference posture] of each
    rigid inside wrap (``_rigid_inside_wrap``)."""
    import mujoco

    wanted = [(string, j) for string in muscle_strings(model, counts)
              for j in range(len(string.path)) if _rigid_inside_wrap(model, string.group, j)]
    if not wanted:
        return {}
    mj_model = mujoco.MjModel.from_xml_string(mjcf_string(model, counts, gh_translations=False))
    data = mujoco.MjData(mj_model)
    mujoco.mj_forward(mj_model, data)
    objects, points = data.wrap_obj.reshape(-1), data.wrap_xpos.reshape(-1, 3)
    out = {}
    for string, j in wanted:
        tendon = mj_model.tendon(string.name).id
        start, count = data.ten_wrapadr[tendon], data.ten_wrapnum[tendon]
        geom = mj_model.geom(f"wrap_{string.path[j].obstacle}").id
        contact = points[start:start + count][objects[start:start + count] == geom]
        if len(contact) == 0:
            raise SolverError(f"MuJoCo does not wrap string {string.name} over "
                              f"{string.path[j].obstacle} at the reference posture")
        out[(string.name, j)] = contact.mean(axis=0)
    return out


def _constraining_sidesites(model: ShoulderModel, counts: dict[str, int]
                            ) -> set[tuple[str, str]]:
    """The (group, obstacle) sidesite wraps that change MuJoCo's path: removing the sidesite
    changes a string length of the group along the standard motions. Elsewhere MuJoCo's path is
    the free (shortest) one and OpenSim's wrap stays unconstrained."""
    from shoulder_mj.kinematics.rhythm import PRESETS, preset_motion
    from shoulder_mj.model.skeleton import Skeleton

    text = mjcf_string(model, counts, gh_translations=False)
    skeleton = Skeleton(model)
    postures = np.vstack([preset_motion(name, samples=13, skeleton=skeleton).q
                          for name in PRESETS])
    reference = _tendon_lengths(text, postures)
    names = [s.name for s in muscle_strings(model, counts)]
    out = set()
    for group in model.muscles.values():
        rows = [t for t, n in enumerate(names) if n.rsplit("_", 1)[0] == group.name]
        for j, item in enumerate(group.path, start=1):
            if item.kind != "wrap" or item.sidesite is None \
                    or _rigid_inside_wrap(model, group, j - 1):
                continue
            free = text.replace(f' sidesite="{group.name}_side{j}"', "")
            if np.abs(_tendon_lengths(free, postures)[:, rows] - reference[:, rows]).max() > 1e-7:
                out.add((group.name, item.obstacle))
    return out


def _tendon_lengths(mjcf_text: str, postures: np.ndarray) -> np.ndarray:
    """MuJoCo string lengths (n_postures, n_strings) [m] of an MJCF text."""
    import mujoco

    from shoulder_mj.model.muscle_paths import MusclePaths

    paths = MusclePaths(mujoco.MjModel.from_xml_string(mjcf_text))
    return np.array([paths.lengths(q) for q in postures])


def _wrap_name(group: str, item) -> str:
    return item.obstacle if item.sidesite is None else f"{item.obstacle}_{group}"


def _wrap_rotation(axis: np.ndarray | None, side: np.ndarray | None) -> np.ndarray:
    """Wrap-object axes in the thorax frame: z along a cylinder's axis, x towards the sidesite
    (any perpendicular where there is none)."""

    def perpendicular(v: np.ndarray) -> np.ndarray:
        trial = np.eye(3)[np.argmin(np.abs(v))]
        w = trial - v * (trial @ v)
        return w / np.linalg.norm(w)

    has_side = side is not None and np.linalg.norm(side) > 1e-9
    if axis is None:  # sphere
        x = side / np.linalg.norm(side) if has_side else np.array([1.0, 0.0, 0.0])
        z = perpendicular(x)
    else:
        z = axis
        x = side / np.linalg.norm(side) if has_side else perpendicular(z)
    return np.column_stack([x, np.cross(z, x), z])


def _muscle(forces: ET.Element, model: ShoulderModel, string,
            contacts: dict[tuple[str, int], np.ndarray]) -> None:
    group, frames = string.group, model.frames
    muscle = ET.SubElement(forces, "DeGrooteFregly2016Muscle", name=string.name)
    _text(muscle, "max_isometric_force", num(string.max_force))
    _text(muscle, "optimal_fiber_length", num(group.optimal_fiber_length))
    _text(muscle, "tendon_slack_length", num(group.tendon_slack_length))
    _text(muscle, "pennation_angle_at_optimal", num(group.pennation_at_optimal))
    _text(muscle, "max_contraction_velocity",
          num(group.max_contraction_velocity / group.optimal_fiber_length))
    path = ET.SubElement(muscle, "GeometryPath", name="path")
    points = ET.SubElement(ET.SubElement(path, "PathPointSet"), "objects")
    wraps = ET.SubElement(ET.SubElement(path, "PathWrapSet"), "objects")

    def point(name: str, body: str, position: np.ndarray) -> None:
        element = ET.SubElement(points, "PathPoint", name=name)
        _text(element, "socket_parent_frame", f"/bodyset/{body}")
        _text(element, "location", num(frames[body].to_local(position)))

    point(f"{string.name}_origin", group.origin.body, string.origin)
    count = 1
    for j, item in enumerate(string.path, start=1):
        if item.kind == "site":
            point(f"{string.name}_via{j}", item.body, item.point)
            count += 1
        elif (string.name, j - 1) in contacts:
            point(f"{string.name}_contact{j}", model.obstacles[item.obstacle].body,
                  contacts[(string.name, j - 1)])
            count += 1
        else:  # between the path points that bracket it in the MJCF (count, count + 1)
            wrap = ET.SubElement(wraps, "PathWrap", name=f"{string.name}_wrap{j}")
            _text(wrap, "wrap_object", _wrap_name(group.name, item))
            _text(wrap, "method", "hybrid")
            _text(wrap, "range", f"{count} {count + 1}")
    point(f"{string.name}_insertion", group.insertion.body, string.insertion)
