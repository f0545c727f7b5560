"""Browser views of a posture or a whole motion with its forces (issue 15), in meshcat.

What the scene shows, all taken from an exported MJCF (so a scaled subject looks like itself):
- the bodies with their visual geoms (bone meshes where the file has them, capsules otherwise),
  the ribcage ellipsoids and the landmarks;
- every muscle string along its wrapped MuJoCo path, as a chain of thin cylinders, coloured by
  its tension over its maximal force f / F_max (a colour bar in the page);
- the GH joint reaction (the force of the scapula on the humerus, SPEC §2) as an arrow that ends
  where its line of action meets the glenoid plane, with a dot at that point;
- the humeral head translation of a six-DOF GH model, magnified on request.

A motion becomes a meshcat animation (time slider, play, pause in the page's "Animations"
controls): the body poses, the string segments and their colours as tracks, keyed at the
samples, less those the page's linear interpolation reproduces (`kept_keys`).
``AnimatedView.save_html`` writes one self-contained file that opens offline.
"""

from __future__ import annotations

import base64
import html as html_text
import json
from dataclasses import dataclass
from pathlib import Path

import meshcat
import meshcat.geometry as g
import meshcat.transformations as tf
import msgpack
import mujoco
import numpy as np
import umsgpack
from meshcat.animation import Animation, AnimationClip, AnimationTrack
from numba import njit

from shoulder_mj.errors import InvalidParameterError
from shoulder_mj.names import COORDINATES

STRING_RADIUS = 0.0012  # [m], drawn thickness of a string
REACTION_SCALE = 1e-4  # [m/N]: a 500 N reaction is drawn 5 cm long
IDLE_STRING = (0.55, 0.55, 0.6)  # strings without forces
GH_TRANSLATIONS = ("gh_tx", "gh_ty", "gh_tz")
BONE_STYLES = ("auto", "mesh", "stick")
KEYFRAMES_PER_SECOND = 30  # at least, and at most twice that: the page interpolates between
KEY_TOLERANCE = {"position": 1e-4, "quaternion": 1e-4, "scale": 1e-4, "material.color": 1 / 512}
"""How far [m; quaternion components; colour components in 0..1] the page's linear
interpolation may leave a sample when a track's keyframes are thinned (`kept_keys`): 0.1 mm
is a fifth of a pixel across a 1000-pixel view of the 0.6 m scene, 1/512 half a colour level."""
LONGEST_GAP = 64  # at most this many samples between kept keyframes (bounds kept_keys' cost)
BONE = 0xE6DDC6


@dataclass(frozen=True, eq=False)
class MotionScene:
    """What to show: time (n,) [s]; q (n, 11) [rad] in COORDINATES order; optionally string
    tensions (n, strings) [N] with their maximal forces (strings,) [N], named as the MJCF's
    tendons; the GH reaction on the humerus (n, 3) [N], thorax frame; the humeral head
    translation (n, 3) [m] along gh_tx, gh_ty, gh_tz (six-DOF GH models)."""

    time: np.ndarray
    q: np.ndarray
    string_names: tuple[str, ...] = ()
    string_forces: np.ndarray | None = None
    max_forces: np.ndarray | None = None
    reaction: np.ndarray | None = None
    translations: np.ndarray | None = None
    title: str = "shoulder_mj"

    def __post_init__(self) -> None:
        n = np.asarray(self.time).size
        for name, value, width in (("q", self.q, len(COORDINATES)),
                                   ("reaction", self.reaction, 3),
                                   ("translations", self.translations, 3),
                                   ("string_forces", self.string_forces,
                                    len(self.string_names))):
            if value is not None and np.shape(value) != (n, width):
                raise InvalidParameterError(f"view: {name} has shape {np.shape(value)}, "
                                            f"expected ({n}, {width}) for {n} frames")
        if (self.string_forces is None) != (self.max_forces is None):
            raise InvalidParameterError("view: string forces need their maximal forces")


class PageRecorder:
    """A meshcat window without a server: it keeps the last command of each kind for each scene
    node and writes them into one self-contained page (the viewer script of the meshcat wheel,
    then the commands through its public `handle_command_bytearray`). Packing uses the C
    msgpack (25× faster than meshcat's pure-Python packer on an animation), numbers as single
    floats (the viewer draws in single precision)."""

    def __init__(self):
        self.commands: dict[tuple, bytes] = {}

    def send(self, command) -> None:
        data = command.lower()
        key = (data["type"], data["path"], data.get("property"))
        self.commands.pop(key, None)
        self.commands[key] = msgpack.packb(data, default=_ext, use_single_float=True)

    def get_scene(self) -> str:
        viewer = (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text(
            encoding="utf-8")
        feed = "".join(
            f'fetch("data:application/octet-binary;base64,{base64.b64encode(c).decode()}")'
            ".then(r => r.arrayBuffer()).then(b => viewer.handle_command_bytearray("
            "new Uint8Array(b)));\n" for c in self.commands.values())
        return ("<!DOCTYPE html>\n<html><head><meta charset=utf-8><title>shoulder_mj</title>"
                "<style>body {margin: 0} #meshcat-pane {width: 100vw; height: 100vh; "
                "overflow: hidden}</style></head><body><div id=\"meshcat-pane\"></div>"
                f"<script>{viewer}</script><script>var viewer = new MeshCat.Viewer("
                f'document.getElementById("meshcat-pane"));\n{feed}</script></body></html>\n')


def _ext(value):
    """meshcat packs numpy arrays as u-msgpack Ext objects: the same extension for msgpack."""
    if isinstance(value, umsgpack.Ext):
        return msgpack.ExtType(value.type, value.data)
    raise TypeError(f"cannot pack {type(value).__name__}")


@dataclass
class AnimatedView:
    """A meshcat scene with its animation; ``save_html`` writes it, ``close`` stops a live
    server."""

    visualizer: meshcat.Visualizer
    frames: int
    title: str
    legend: str

    def url(self) -> str:
        return self.visualizer.url()

    def html(self) -> str:
        """The self-contained page with a legend and a machine-readable description
        (`<script id="shoulder-mj-view">`: frames and title)."""
        page = self.visualizer.static_html()
        about = json.dumps({"frames": self.frames, "title": self.title})
        overlay = (f'<div style="position:fixed;left:10px;top:10px;font:14px sans-serif;'
                   f'background:rgba(255,255,255,0.85);padding:6px 10px;border-radius:4px">'
                   f"<b>{html_text.escape(self.title)}</b><br>{self.legend}</div>"
                   f'<script type="application/json" id="shoulder-mj-view">{about}</script>')
        return page.replace("</body>", overlay + "</body>", 1)

    def save_html(self, path: str | Path) -> Path:
        path = Path(path)
        path.write_text(self.html(), encoding="utf-8")
        return path

    def close(self) -> None:
        if not isinstance(self.visualizer.window, PageRecorder):
            self.visualizer.window.server_proc.terminate()


def animate(mjcf_path: str | Path, scene: MotionScene, *, magnify: float = 1.0,
            live: bool = False, bones: str = "auto") -> AnimatedView:
    """Draw `scene` from the model in `mjcf_path` (the six-DOF GH file when the scene has
    translations); `magnify` multiplies the drawn head translation. One frame is a still.
    `live` serves the scene (meshcat server, browser URL) instead of only recording a page.
    `bones`: "mesh" (the bone meshes), "stick" (capsules between landmarks) or "auto" (meshes
    where the file has them)."""
    if bones not in BONE_STYLES:
        raise InvalidParameterError(f"view: bones must be one of {', '.join(BONE_STYLES)}, "
                                    f"got {bones!r}")
    scene = keyframes(scene)
    mj_model = mujoco.MjModel.from_xml_path(str(mjcf_path))
    qpos = _qpos_indices(mj_model, scene.translations is not None)
    columns = _string_columns(mj_model, scene)
    vis = meshcat.Visualizer() if live else meshcat.Visualizer(window=PageRecorder())
    root = vis["shoulder"]
    _set_camera(vis, root)
    _draw_bodies(root, mj_model, bones)
    frames = _sample_frames(mj_model, mujoco.MjData(mj_model), scene, qpos, magnify)
    colours, top = _string_colours(scene, columns)
    n = scene.time.size
    animation = Animation()
    times = scene.time - scene.time[0]  # [s]; the clips run at 1 key unit per second

    def place(path: str, positions, quaternions, lengths=None, rgb=None) -> None:
        """Keyframes (or, for a still, the transform) of one scene node."""
        node = vis[path]
        if n == 1:
            pose = tf.quaternion_matrix(quaternions[0])
            pose[:3, 3] = positions[0]
            if lengths is not None:
                pose = pose @ np.diag([1.0, lengths[0], 1.0, 1.0])
            node.set_transform(pose)
            return
        tracks = {"position": track("position", "vector3", positions),
                  "quaternion": track("quaternion", "quaternion", quaternions[:, [1, 2, 3, 0]])}
        if lengths is not None:
            scales = np.column_stack([np.ones(n), lengths, np.ones(n)])
            tracks["scale"] = track("scale", "vector3", scales)
        animation.clips[node.path] = AnimationClip(tracks, fps=1)
        if rgb is not None:
            colour = track("material.color", "color", rgb)
            animation.clips[node["<object>"].path] = AnimationClip({"material.color": colour},
                                                                    fps=1)

    def track(name: str, kind: str, values: np.ndarray) -> AnimationTrack:
        """A track of the keyframes that linear interpolation cannot skip (`kept_keys`)."""
        values = np.ascontiguousarray(values, dtype=float)
        kept = kept_keys(times, values, KEY_TOLERANCE[name], LONGEST_GAP)
        return AnimationTrack(name, kind, times[kept].tolist(), values[kept].tolist())

    for body, (positions, quaternions) in frames.bodies.items():
        place(f"shoulder/bodies/{body}", positions, quaternions)
    for t, ends in zip(frames.tendons, frames.strings):
        name = mj_model.tendon(t).name
        rgb = None if colours is None else colours[:, t]
        for k, (a, b) in enumerate(ends):
            first = IDLE_STRING if rgb is None else rgb[0]
            vis[f"shoulder/strings/{name}/{k}"].set_object(
                g.Cylinder(1.0, STRING_RADIUS), g.MeshLambertMaterial(color=_hex(first)))
            place(f"shoulder/strings/{name}/{k}", *_segments(a, b), rgb=rgb)
    if scene.reaction is not None:
        _draw_reaction_objects(root)
        start, force = frames.reaction_start, np.nan_to_num(scene.reaction)
        magnitude = np.linalg.norm(force, axis=1)
        direction = force / np.maximum(magnitude, 1e-9)[:, None]
        tip = start + REACTION_SCALE * magnitude[:, None] * direction
        place("shoulder/reaction/shaft", *_segments(start, tip))
        place("shoulder/reaction/head", *_segments(tip, tip + 1e-3 * direction)[:2])
        place("shoulder/reaction/point", start, np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)))
    if n > 1:
        vis.set_animation(animation, play=True, repetitions=0)
    return AnimatedView(vis, n, scene.title, _legend(scene, magnify, top))


@njit(cache=True)
def kept_keys(times: np.ndarray, values: np.ndarray, tolerance: float, longest: int
              ) -> np.ndarray:
    """Indices of the samples (n, components) at `times` to keep as keyframes, the first and
    the last among them, so that linear interpolation between kept ones reproduces every sample
    within `tolerance` in each component, with fewer than `longest` samples between kept ones:
    greedy, each kept key reaching as far as it can."""
    n, k = values.shape
    keep = np.zeros(n, np.bool_)
    keep[0] = keep[n - 1] = True
    start, end = 0, 2
    while end < n:
        fits = end - start <= longest
        for m in range(start + 1, end):
            if not fits:
                break
            w = (times[m] - times[start]) / (times[end] - times[start])
            for c in range(k):
                line = values[start, c] + w * (values[end, c] - values[start, c])
                if abs(line - values[m, c]) > tolerance:
                    fits = False
                    break
        if fits:
            end += 1
        else:
            keep[end - 1] = True
            start, end = end - 1, end + 1
    return np.flatnonzero(keep)


def keyframes(scene: MotionScene) -> MotionScene:
    """The scene thinned to every k-th sample (the last kept), k the largest that keeps at least
    KEYFRAMES_PER_SECOND keyframes per second of motion time."""
    n = scene.time.size
    if n < 3:
        return scene
    rate = (n - 1) / max(scene.time[-1] - scene.time[0], 1e-12)
    step = int(rate // KEYFRAMES_PER_SECOND)
    if step <= 1:
        return scene
    keep = np.unique(np.append(np.arange(0, n, step), n - 1))

    def pick(values):
        return None if values is None else np.asarray(values)[keep]

    return MotionScene(scene.time[keep], scene.q[keep], scene.string_names,
                       pick(scene.string_forces), scene.max_forces, pick(scene.reaction),
                       pick(scene.translations), scene.title)


@dataclass(frozen=True)
class _Frames:
    bodies: dict[str, tuple[np.ndarray, np.ndarray]]  # body -> positions (n, 3), quats (n, 4)
    tendons: np.ndarray  # the muscle strings' tendon ids (equality tendons are not drawn)
    strings: list[list[tuple[np.ndarray, np.ndarray]]]  # per string, per segment: ends (n, 3)
    reaction_start: np.ndarray | None  # (n, 3): where the reaction line meets the glenoid plane


def muscle_tendons(mj_model: mujoco.MjModel) -> np.ndarray:
    """Ids of the tendons an actuator pulls: the muscle strings (not the equality tendons that
    hold the scapula in plain MuJoCo)."""
    pulled = mj_model.actuator_trnid[mj_model.actuator_trntype == mujoco.mjtTrn.mjTRN_TENDON, 0]
    return np.unique(pulled)


def _qpos_indices(mj_model: mujoco.MjModel, translations: bool) -> np.ndarray:
    names = list(COORDINATES) + (list(GH_TRANSLATIONS) if translations else [])
    missing = [n for n in names if mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, n) < 0]
    if missing:
        raise InvalidParameterError(f"view: the model has no joint {', '.join(missing)}"
                                    + (" (head translations need the six-DOF GH model)"
                                       if translations else ""))
    return np.array([mj_model.joint(n).qposadr[0] for n in names])


def _string_columns(mj_model: mujoco.MjModel, scene: MotionScene) -> np.ndarray | None:
    """For each tendon of the model, its column in the scene's forces (-1: not given)."""
    if scene.string_forces is None:
        return None
    index = {name: k for k, name in enumerate(scene.string_names)}
    tendons = [mj_model.tendon(t).name for t in muscle_tendons(mj_model)]
    if not set(index) & set(tendons):
        raise InvalidParameterError("view: none of the force columns names a string of the "
                                    f"model (e.g. {scene.string_names[:1]} vs {tendons[:1]})")
    return np.array([index.get(name, -1) for name in tendons])


def _string_colours(scene: MotionScene, columns: np.ndarray | None
                    ) -> tuple[np.ndarray | None, float]:
    """(n, tendons, 3) RGB from f / F_max on a viridis scale from 0 to the motion's largest
    ratio (at least 0.05), idle grey where no force is given; and that top of the scale."""
    if columns is None:
        return None, 1.0
    from shoulder_mj.io.figures import colormap

    ratio = np.clip(np.nan_to_num(scene.string_forces / scene.max_forces), 0.0, 1.0)
    top = max(0.05, float(ratio.max()))
    out = np.empty((scene.time.size, columns.size, 3))
    out[:] = IDLE_STRING
    given = columns >= 0
    out[:, given] = colormap("viridis")(ratio[:, columns[given]] / top)[..., :3]
    return out, top


def _sample_frames(mj_model, data, scene: MotionScene, qpos: np.ndarray,
                   magnify: float) -> _Frames:
    """Body poses, string segment ends and reaction start points at every frame. A string has
    as many segments as its longest path; segments it does not use at a frame collapse onto
    its last point."""
    n = scene.time.size
    positions = np.empty((n, mj_model.nbody, 3))
    quaternions = np.empty((n, mj_model.nbody, 4))
    tendons = muscle_tendons(mj_model)
    points = np.empty((n, *data.wrap_xpos.reshape(-1, 3).shape))
    starts, counts = np.empty((n, tendons.size), int), np.empty((n, tendons.size), int)
    fossa = mj_model.geom("glenoid_fossa").id if scene.reaction is not None else -1
    humerus = mj_model.body("humerus").id
    centres, normals, heads = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    for i in range(n):
        data.qpos[:] = 0.0
        data.qpos[qpos] = scene.q[i] if scene.translations is None else np.concatenate(
            [scene.q[i], magnify * scene.translations[i]])
        mujoco.mj_fwdPosition(mj_model, data)
        positions[i], quaternions[i] = data.xpos, data.xquat
        points[i] = data.wrap_xpos.reshape(-1, 3)
        starts[i], counts[i] = data.ten_wrapadr[tendons], data.ten_wrapnum[tendons]
        if fossa >= 0:
            centres[i], normals[i] = data.geom_xpos[fossa], data.geom_xmat[fossa][2::3]
            heads[i] = data.xpos[humerus]
    bodies = {mj_model.body(b).name: (positions[:, b], quaternions[:, b])
              for b in range(1, mj_model.nbody)}
    strings = []
    for k in range(tendons.size):
        padded = _padded_paths(points, starts[:, k], counts[:, k])  # (n, count + 1, 3)
        strings.append([(padded[:, j], padded[:, j + 1]) for j in range(padded.shape[1] - 1)])
    reaction_start = None
    if fossa >= 0:
        force = np.nan_to_num(scene.reaction)
        along = _dot(force, normals)
        hit = np.zeros(n)
        crossing = np.abs(along) > 1e-9
        hit[crossing] = _dot(centres - heads, normals)[crossing] / along[crossing]
        reaction_start = heads + hit[:, None] * force
    return _Frames(bodies, tendons, strings, reaction_start)


def _padded_paths(points: np.ndarray, starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """One string's path points per frame (n, count + 1, 3): of points (n, P, 3), the rows
    starts[i] .. starts[i] + counts[i] that are not at the origin (MuJoCo's unused wrap
    points), in order, padded with the last one to the longest path's count + 1 points."""
    n, width = starts.size, max(int(counts.max()), 1)
    rows = np.minimum(starts[:, None] + np.arange(width), points.shape[1] - 1)
    path = points[np.arange(n)[:, None], rows]  # (n, width, 3)
    used = (np.arange(width) < counts[:, None]) & np.any(path != 0, axis=2)
    order = np.argsort(~used, axis=1, kind="stable")  # the used points first, in order
    kept = used.sum(axis=1)
    last = np.minimum(np.arange(kept.max()), kept[:, None] - 1)
    return path[np.arange(n)[:, None], np.take_along_axis(order, last, axis=1)]


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot products of (n, 3) arrays."""
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]


def _draw_bodies(root, mj_model: mujoco.MjModel, bones: str) -> None:
    """Each body's visual geoms (wrap obstacles left out; bone meshes or the stick capsules,
    `bones`) and landmarks, in the body frame."""
    meshes = mj_model.geom_type == mujoco.mjtGeom.mjGEOM_MESH
    sticks = np.array(["_bone_" in mj_model.geom(g).name and not meshes[g]
                       for g in range(mj_model.ngeom)], dtype=bool)
    use_sticks = bones == "stick" or (bones == "auto" and not meshes.any())
    for gid in range(mj_model.ngeom):
        geom = mj_model.geom(gid)
        shown = mj_model.geom_group[gid] <= 3
        wanted = sticks[gid] or (shown and not meshes[gid]) if use_sticks else shown
        if geom.name.startswith("wrap_") or not wanted:
            continue
        shape, correction = _shape(mj_model, gid)
        if shape is None:
            continue
        rgba = mj_model.geom_rgba[gid]
        material = g.MeshLambertMaterial(color=_hex(rgba[:3]), opacity=float(rgba[3]),
                                         transparent=bool(rgba[3] < 1))
        body = mj_model.body(int(mj_model.geom_bodyid[gid])).name
        node = root["bodies"][body][geom.name or f"geom{gid}"]
        node.set_object(shape, material)
        pose = tf.quaternion_matrix(mj_model.geom_quat[gid])
        pose[:3, 3] = mj_model.geom_pos[gid]
        node.set_transform(pose @ correction)
    for sid in range(mj_model.nsite):
        name = mj_model.site(sid).name
        if name.startswith("landmark_"):
            body = mj_model.body(int(mj_model.site_bodyid[sid])).name
            node = root["bodies"][body]["landmarks"][name]
            node.set_object(g.Sphere(0.004), g.MeshLambertMaterial(color=0x1A4DE6))
            node.set_transform(tf.translation_matrix(mj_model.site_pos[sid]))


def _shape(mj_model: mujoco.MjModel, gid: int):
    """meshcat geometry of a MuJoCo geom and the local correction of its axes."""
    kind, size = mj_model.geom_type[gid], mj_model.geom_size[gid]
    along_z = tf.rotation_matrix(np.pi / 2, [1, 0, 0])  # meshcat cylinders lie along y
    if kind == mujoco.mjtGeom.mjGEOM_MESH:
        mesh = int(mj_model.geom_dataid[gid])
        start, count = mj_model.mesh_vertadr[mesh], mj_model.mesh_vertnum[mesh]
        face, faces = mj_model.mesh_faceadr[mesh], mj_model.mesh_facenum[mesh]
        return g.TriangularMeshGeometry(mj_model.mesh_vert[start:start + count],
                                        mj_model.mesh_face[face:face + faces]), np.eye(4)
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return g.Cylinder(2 * size[1], size[0]), along_z
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return g.Cylinder(2 * size[1], size[0]), along_z
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return g.Sphere(size[0]), np.eye(4)
    if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        return g.Ellipsoid(size), np.eye(4)
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return g.Box(2 * size), np.eye(4)
    return None, np.eye(4)  # planes and the rest: not part of the body


def _segments(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For segments a → b (n, 3): midpoints, quaternions (w, x, y, z) turning a unit cylinder's
    y axis onto b - a (shortest arc (1 + y·d, y × d), normalised) and lengths [m]."""
    direction = b - a
    lengths = np.linalg.norm(direction, axis=1)
    d = direction / np.maximum(lengths, 1e-12)[:, None]
    d[lengths < 1e-12] = (0.0, 1.0, 0.0)
    q = np.column_stack([1.0 + d[:, 1], d[:, 2], np.zeros(len(d)), -d[:, 0]])
    q[q[:, 0] < 1e-9] = (0.0, 1.0, 0.0, 0.0)  # along -y: half a turn about x
    q /= np.linalg.norm(q, axis=1)[:, None]
    return 0.5 * (a + b), q, np.maximum(lengths, 1e-6)


def _draw_reaction_objects(root) -> None:
    red = g.MeshLambertMaterial(color=0xD62728)
    root["reaction"]["shaft"].set_object(g.Cylinder(1.0, 0.003), red)
    root["reaction"]["head"].set_object(g.Cylinder(0.012, radiusTop=0.0, radiusBottom=0.007), red)
    root["reaction"]["point"].set_object(g.Sphere(0.004), g.MeshLambertMaterial(color=0x000000))


def _legend(scene: MotionScene, magnify: float, top: float) -> str:
    lines = [f"{scene.time.size} frames, {scene.time[-1] - scene.time[0]:.3g} s"
             if scene.time.size > 1 else "posture"]
    if scene.string_forces is not None:
        from shoulder_mj.io.figures import colormap

        stops = ", ".join(f"rgb({r * 255:.0f},{gr * 255:.0f},{b * 255:.0f}) {100 * x:.0f}%"
                          for x, (r, gr, b, _) in ((x, colormap("viridis")(x))
                                                   for x in np.linspace(0, 1, 6)))
        lines.append('strings: tension / F<sub>max</sub> 0 <span style="display:inline-block;'
                     f'width:140px;height:10px;background:linear-gradient(to right, {stops})">'
                     f"</span> {top:.2f} (grey: no force given)")
    if scene.reaction is not None:
        centimetres = 100 * REACTION_SCALE * 100
        lines.append(f"red arrow: GH reaction on the humerus (100 N = {centimetres:g} cm), from "
                     "where its line of action meets the glenoid plane (black dot)")
    if scene.translations is not None:
        lines.append(f"humeral head translation magnified ×{magnify:g}")
    return "<br>".join(lines)


def _set_camera(vis: meshcat.Visualizer, root) -> None:
    """The model's shoulder at the origin of the view, seen from the front and the right."""
    root.set_transform(tf.translation_matrix([-0.17, 0.02, 0.0]))
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    # meshcat's camera frame is y-up: (x, y, z)_camera = (x, z, -y)_thorax
    vis["/Cameras/default/rotated/<object>"].set_property("position", [0.55, 0.15, -1.25])


def _hex(rgb) -> int:
    r, gr, b = (int(round(255 * float(c))) for c in rgb[:3])
    return r << 16 | gr << 8 | b
