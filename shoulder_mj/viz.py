"""Browser view with meshcat: bones, landmarks, ribcage ellipsoids, glenoid and every string along
its wrapped path (issue 2, item 7)."""

from __future__ import annotations

from pathlib import Path

import meshcat
import meshcat.geometry as g
import meshcat.transformations as tf
import mujoco
import numpy as np

from .names import COORDINATES

BONE = 0xE6DDC6
STRING = 0xCC3333
LANDMARK = 0x1A4DE6


def _pose(xpos: np.ndarray, xmat: np.ndarray) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = xmat.reshape(3, 3)
    pose[:3, 3] = xpos
    return pose


def draw_posture(vis: meshcat.Visualizer, mj_model: mujoco.MjModel, q: np.ndarray) -> None:
    """Draw the model at posture q (COORDINATES order [rad]) into `vis["shoulder"]`, centred
    between IJ and the elbow, with the camera in front of the right shoulder."""
    root = vis["shoulder"]
    root.set_transform(tf.translation_matrix([-0.1, 0.0, 0.15]))
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    # meshcat's camera frame is y-up: (x, y, z)_camera = (x, z, -y)_thorax
    vis["/Cameras/default/rotated/<object>"].set_property("position", [0.45, 0.25, -0.95])
    data = mujoco.MjData(mj_model)
    for i, name in enumerate(COORDINATES):
        data.qpos[mj_model.joint(name).qposadr[0]] = q[i]
    mujoco.mj_forward(mj_model, data)
    for gid in range(mj_model.ngeom):
        geom = mj_model.geom(gid)
        if geom.name.startswith("wrap_"):
            continue
        size = mj_model.geom_size[gid]
        kind = mj_model.geom_type[gid]
        rgba = mj_model.geom_rgba[gid]
        color = int(rgba[0] * 255) << 16 | int(rgba[1] * 255) << 8 | int(rgba[2] * 255)
        material = g.MeshLambertMaterial(color=color, opacity=float(rgba[3]),
                                         transparent=bool(rgba[3] < 1))
        pose = _pose(data.geom_xpos[gid], data.geom_xmat[gid])
        if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
            shape = g.Cylinder(2 * size[1], size[0])
            pose = pose @ tf.rotation_matrix(np.pi / 2, [1, 0, 0])  # meshcat cylinders along y
        elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            shape = g.Sphere(size[0])
        elif kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            shape = g.Ellipsoid(size)
        else:
            continue
        root["bones"][geom.name].set_object(shape, material)
        root["bones"][geom.name].set_transform(pose)
    for sid in range(mj_model.nsite):
        name = mj_model.site(sid).name
        if name.startswith("landmark_"):
            root["landmarks"][name].set_object(g.Sphere(0.005),
                                               g.MeshLambertMaterial(color=LANDMARK))
            root["landmarks"][name].set_transform(tf.translation_matrix(data.site_xpos[sid]))
    for t in range(mj_model.ntendon):
        start, count = data.ten_wrapadr[t], data.ten_wrapnum[t]
        points = data.wrap_xpos.reshape(-1, 3)[start:start + count]  # (nwrap, 6) in MuJoCo
        kept = points[np.any(points != 0, axis=1)]  # MuJoCo pads path breaks with zeros
        if len(kept) < 2:
            continue
        segments = np.repeat(kept, 2, axis=0)[1:-1].T
        root["strings"][mj_model.tendon(t).name].set_object(
            g.LineSegments(g.PointsGeometry(segments), g.LineBasicMaterial(color=STRING)))


def view(mjcf_path: str | Path, q: np.ndarray, html: str | Path | None = None) -> str:
    """Start meshcat, draw the model; write a self-contained HTML file when `html` is given.
    Returns the viewer URL (or the HTML path)."""
    vis = meshcat.Visualizer()
    try:
        draw_posture(vis, mujoco.MjModel.from_xml_path(str(mjcf_path)), q)
        if html is not None:
            Path(html).write_text(vis.static_html(), encoding="utf-8")
            return str(html)
        return vis.url()
    finally:
        if html is not None:
            vis.window.server_proc.terminate()
