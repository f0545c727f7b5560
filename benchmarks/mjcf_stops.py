"""The passive joint stops in the shipped MJCFs (issue 11, docs/passive.md "The stops in MuJoCo"):
MuJoCo's static limit moment beside model.passive's, and how many seeds of the plain-MuJoCo
random-control run (1 s of zero controls, then 10 s of new uniform random controls in
[0, ctrlrange] every 1 ms step, as tests/test_model_files.py runs seed 0) end in MuJoCo's
bad-QACC warning, with the files' GH singularity damping and with it zeroed in memory.

    python benchmarks/mjcf_stops.py [--seeds 20] > benchmarks/mjcf_stops.txt
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np

from shoulder_mj.model.files import model_files
from shoulder_mj.model.mjcf import GH_SINGULAR_HINGES
from shoulder_mj.model.definition import load_model

FILES = ("mjcf", "mjcf_gh6", "mjcf_muscles")
PAST_DEG = (0.5, 1.0, 2.0, 3.0, 5.0, 10.0)


def static_moment(m: mujoco.MjModel, joint: str, q: float) -> float:
    """MuJoCo's limit moment [N m] at rest at angle q: K·d·r / R of the limit row (the soft
    constraint's equilibrium force), from the model's own efc_KBIP and efc_R."""
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("rest").id)
    d.qpos[m.joint(joint).qposadr[0]] = q
    mujoco.mj_forward(m, d)
    rows = [i for i in range(d.nefc) if d.efc_id[i] == m.joint(joint).id
            and d.efc_type[i] == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT]
    if not rows:
        return 0.0
    k, _, impedance, _ = d.efc_KBIP[rows[0]]
    magnitude = k * impedance * -d.efc_pos[rows[0]] / d.efc_R[rows[0]]
    return float(magnitude if q < m.jnt_range[m.joint(joint).id, 0] else -magnitude)


def random_controls(m: mujoco.MjModel, seed: int) -> tuple[bool, np.ndarray]:
    """(finished without a warning, [deg] furthest past the elbow and forearm stops)."""
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("rest").id)
    for _ in range(1000):
        mujoco.mj_step(m, d)
    rng = np.random.default_rng(seed)
    low, high = m.actuator_ctrlrange.T
    joints = [m.joint(n) for n in ("elbow_flexion", "forearm_pronation")]
    qpos = [j.qposadr[0] for j in joints]
    ranges = np.array([m.jnt_range[j.id] for j in joints])
    past = np.zeros(2)
    for _ in range(10000):
        d.ctrl[:] = rng.uniform(low, high)
        mujoco.mj_step(m, d)
        if d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
            return False, np.degrees(past)
        q = d.qpos[qpos]
        past = np.maximum(past, np.maximum(ranges[:, 0] - q, q - ranges[:, 1]))
    return True, np.degrees(past)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    seeds = parser.parse_args().seeds
    stops = {s.coordinate: s for s in load_model().joint_stops}
    paths = model_files()
    print("Static moment past the stop [N m], model/passive.py | MuJoCo (limit K·d·r/R at rest)")
    for key in FILES[:2]:
        m = mujoco.MjModel.from_xml_path(str(paths[key]))
        for name, stop in stops.items():
            for side, limit, sign in (("lower", stop.lower, -1.0), ("upper", stop.upper, 1.0)):
                cells = []
                for past in PAST_DEG:
                    q = limit + sign * np.radians(past)
                    cells.append(f"{past:g}°: {float(stop.moment(q, 0.0)):.4f} | "
                                 f"{static_moment(m, name, q):.4f}")
                print(f"  {key:12s} {name:17s} {side}: " + "; ".join(cells))
    print(f"\nRandom-control runs, seeds 0..{seeds - 1}: failures (bad QACC) and the largest "
          "angle past the elbow / forearm stops [deg] over the runs that finished")
    for key in FILES:
        for damping in ("file", "zeroed"):
            m = mujoco.MjModel.from_xml_path(str(paths[key]))
            if damping == "zeroed":
                for hinge in GH_SINGULAR_HINGES:
                    m.dof_damping[m.joint(hinge).dofadr[0]] = 0.0
            results = [random_controls(m, seed) for seed in range(seeds)]
            failed = [s for s, (ok, _) in enumerate(results) if not ok]
            past = np.array([p for ok, p in results if ok]).reshape(-1, 2).max(axis=0,
                                                                             initial=0.0)
            print(f"  {key:12s} GH damping {damping:6s}: {len(failed)}/{seeds} fail {failed}; "
                  f"past the stops ≤ {past[0]:.1f} / {past[1]:.1f} deg")


if __name__ == "__main__":
    main()
