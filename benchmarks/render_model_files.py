"""Offscreen picture of the shipped scene.xml (bone meshes, strings, floor, lights, camera) with
MuJoCo's Renderer (issue 13). Needs an offscreen GL: MUJOCO_GL=egl (or osmesa).

    MUJOCO_GL=egl python benchmarks/render_model_files.py [--out benchmarks/figures/scene_rest.png]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from shoulder_mj.model.files import model_files  # noqa: E402


def render(width: int = 960, height: int = 720) -> np.ndarray:
    """RGB picture (height × width × 3) of the scene at the rest keyframe, camera front_right."""
    m = mujoco.MjModel.from_xml_path(str(model_files()["scene"]))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("rest").id)
    mujoco.mj_forward(m, d)
    with mujoco.Renderer(m, height, width) as renderer:
        renderer.update_scene(d, camera="front_right")
        return renderer.render().copy()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default=str(Path(__file__).parent / "figures" / "scene_rest.png"))
    args = parser.parse_args()
    import matplotlib.image

    picture = render()
    matplotlib.image.imsave(args.out, picture)
    print(f"{args.out}: {picture.shape[1]}×{picture.shape[0]}, pixel std {picture.std():.1f}")


if __name__ == "__main__":
    main()
