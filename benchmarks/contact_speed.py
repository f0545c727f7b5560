"""Cartilage contact benchmarks (SPEC §6): cost of one contact evaluation against the element
count (cap search vs all elements), accuracy against an adaptive quadrature, the static
equilibria of docs/contact.md, the contact damping ratio, and the cost of a simulation step.
Prints the tables of docs/contact.md and writes benchmarks/figures/contact_speed.png.

Run: python benchmarks/contact_speed.py
"""

import os

# one BLAS thread: on a shared 2-core machine OpenBLAS threads on the all-elements variant's
# long products stall in 4 ms scheduler slices and would time the machine, not the method
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import tempfile  # noqa: E402
import time as clock  # noqa: E402
from pathlib import Path  # noqa: E402

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from scipy.optimize import brentq  # noqa: E402

from shoulder_mj.forward.contact import (ContactParameters, HumeralHeadContact, axisymmetric_force,
                                         fossa_energy)
from shoulder_mj.export import MJCF_GH6_FILE, export_model  # noqa: E402
from shoulder_mj.forward.forward_dynamics import ForwardSimulation, PrescribedMotion, welded_model  # noqa: E402
from shoulder_mj.model.definition import load_model  # noqa: E402
from shoulder_mj.names import COORDINATES  # noqa: E402

FIGURE = Path(__file__).parent / "figures" / "contact_speed.png"
ELEMENTS = (5_000, 10_000, 20_000, 40_000, 80_000)
LOADS = (35.7, 200.0, 660.0)  # arm weight; mid; thesis peak contact force at 90° (ch. 3)


class AllElements(HumeralHeadContact):
    """The same contact scanning every element (no cap search), for comparison."""

    def sums(self, translation, rotation=None, velocity=None, angular_velocity=None,
             search=True):
        return super().sums(translation, rotation, velocity, angular_velocity, search=False)


def microseconds(function, repeat: int = 300) -> float:
    """Best of 5 mean wall times of `function()` [µs]."""
    best = np.inf
    for _ in range(5):
        start = clock.perf_counter()
        for _ in range(repeat):
            function()
        best = min(best, (clock.perf_counter() - start) / repeat)
    return best * 1e6


def equilibrium_depth(contact: HumeralHeadContact, load: float) -> float:
    """Penetration [m] where the element model's normal force equals `load` (head centred)."""
    return brentq(lambda x: -contact.evaluate([0.0, 0.0, x]).force[2] - load, 1e-6, 3e-3,
                  xtol=1e-12)


def cost_table(glenoid) -> list[tuple]:
    rows = []
    reference = HumeralHeadContact(glenoid)
    depths = [equilibrium_depth(reference, load) for load in LOADS]
    arm_depth = depths[0]
    exact = axisymmetric_force(reference.layer, arm_depth, *head_and_glenoid(glenoid))
    for n in ELEMENTS:
        contact = HumeralHeadContact(glenoid, ContactParameters(elements=n))
        brute = AllElements(glenoid, ContactParameters(elements=n))
        velocity, omega = np.array([1e-3, 0.0, 1e-3]), np.array([0.1, 0.2, 0.3])
        costs, elements = [], []
        for depth in depths:
            state = ([0.3e-3, -0.2e-3, depth], None, velocity, omega)
            costs.append(microseconds(lambda: contact.evaluate(*state)))
            elements.append(contact.evaluate(*state).elements)
        state = ([0.3e-3, -0.2e-3, depths[1]], None, velocity, omega)
        brute_cost = microseconds(lambda: brute.evaluate(*state), repeat=50)
        error = -contact.evaluate([0.0, 0.0, arm_depth]).force[2] / exact - 1.0
        rows.append((n, contact.surface.areas.size, *costs, brute_cost, *elements, error))
    return rows


def head_and_glenoid(glenoid) -> tuple[float, float]:
    return glenoid.humeral_head_radius, glenoid.glenoid_radius


def quadrature_depth(contact: HumeralHeadContact, load: float) -> float:
    """Penetration [m] where -dV/dδ of `fossa_energy` equals `load`."""
    h = 1e-8
    return brentq(lambda x: (fossa_energy(contact, x + h) - fossa_energy(contact, x - h))
                  / (2 * h) - load, 1e-5, 2e-3, xtol=1e-11)


def static_table(glenoid) -> list[tuple]:
    """Head centred, load along the fossa normal: the element model's equilibrium against the
    adaptive axisymmetric quadrature (patch inside the fossa) and the fine fossa quadrature."""
    contact = HumeralHeadContact(glenoid)
    rows = []
    for load in LOADS:
        depth = equilibrium_depth(contact, load)
        result = contact.evaluate([0.0, 0.0, depth])
        radii = head_and_glenoid(glenoid)
        axisymmetric = brentq(lambda x: axisymmetric_force(contact.layer, x, *radii) - load,
                              1e-6, 3e-3, xtol=1e-12)
        rows.append((load, -result.force[2], depth, quadrature_depth(contact, load),
                     axisymmetric, result.max_strain, result.max_pressure, result.area))
    return rows


def damping_ratio(glenoid, mass: float) -> float:
    """ζ = C / (2 √(k m)) of the head on the layer under the arm weight, k and C by finite
    differences of the normal force in penetration and in penetration rate."""
    contact = HumeralHeadContact(glenoid)
    depth = equilibrium_depth(contact, LOADS[0])
    h = 1e-7
    k = (contact.evaluate([0, 0, depth - h]).force[2]
         - contact.evaluate([0, 0, depth + h]).force[2]) / (2 * h)
    c = (contact.evaluate([0, 0, depth], velocity=[0, 0, -1e-3]).force[2]
         - contact.evaluate([0, 0, depth], velocity=[0, 0, 1e-3]).force[2]) / 2e-3
    return c / (2.0 * np.sqrt(k * mass))


def step_costs(model) -> list[tuple]:
    """Wall time per step [ms] with 200 N pressing the head in: translations alone with RK4
    (5 contact evaluations a step) and the whole gh6 model with 11 prescribed rotations,
    implicitfast (2 a step)."""
    contact = HumeralHeadContact(model.glenoid)
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        path = export_model(model, folder)[MJCF_GH6_FILE]
        welded = welded_model(path)
        welded.opt.integrator, welded.opt.timestep = mujoco.mjtIntegrator.mjINT_RK4, 5e-4
        full = mujoco.MjModel.from_xml_path(str(path))
        for label, mj_model, motion in (
                ("translations only, RK4, 0.5 ms", welded, None),
                ("full gh6, 11 prescribed rotations, implicitfast, 1 ms", full,
                 PrescribedMotion.hold(COORDINATES, np.zeros(11), 1.0))):
            simulation = ForwardSimulation(mj_model, contact, motion)
            mj_model.opt.gravity[:] = 0.0
            simulation.reset(translation=(0.0, 0.0, 0.4e-3))
            mujoco.mj_forward(mj_model, simulation.data)
            cf = simulation.contact_force
            normal = simulation.data.xmat[cf.scapula].reshape(3, 3) @ cf.glenoid_axes[:, 2]
            simulation.data.xfrc_applied[cf.humerus, :3] = LOADS[1] * normal  # 200 N pressing
            start = clock.perf_counter()
            simulation.run(0.2, record_every=1000)
            steps = round(0.2 / mj_model.opt.timestep)
            rows.append((label, (clock.perf_counter() - start) / steps * 1e3))
    return rows


def figure(glenoid, rows: list[tuple]) -> None:
    contact = HumeralHeadContact(glenoid)
    depths = np.linspace(0.01e-3, 1.2e-3, 60)
    elements = [-contact.evaluate([0.0, 0.0, d]).force[2] for d in depths]
    radii = head_and_glenoid(glenoid)
    quadrature = [axisymmetric_force(contact.layer, d, *radii) for d in depths]
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    left.plot(depths * 1e3, quadrature, "k--", label="no fossa limit (quadrature)")
    left.plot(depths * 1e3, elements, label="fossa window, 20 000 elements")
    left.set(xlabel="penetration [mm]", ylabel="contact force [N]",
             title="Layer model, head centred")
    left.legend()
    n = [r[1] for r in rows]
    for i, load in enumerate(LOADS):
        right.loglog(n, [r[2 + i] for r in rows], "o-", label=f"cap search, {load:g} N")
    right.loglog(n, [r[5] for r in rows], "s--", label="all elements, 200 N")
    right.set(xlabel="head elements", ylabel="µs per evaluation", title="Contact cost")
    right.minorticks_off()
    right.set_xticks(n, [f"{round(x / 1000)}k" for x in n])
    right.legend()
    fig.tight_layout()
    FIGURE.parent.mkdir(exist_ok=True)
    fig.savefig(FIGURE, dpi=120)


def main() -> None:
    model = load_model()
    glenoid = model.glenoid
    rows = cost_table(glenoid)
    print("| elements | µs at 35.7 N | µs at 200 N | µs at 660 N | µs all elements (200 N) "
          "| in contact (35.7 / 200 / 660 N) | force error at 35.7 N |")
    print("|---|---|---|---|---|---|---|")
    for n, actual, c1, c2, c3, brute, e1, e2, e3, error in rows:
        print(f"| {actual} | {c1:.0f} | {c2:.0f} | {c3:.0f} | {brute:.0f} | {e1} / {e2} / {e3} "
              f"| {100 * error:+.2f} % |")
    print("\n| load [N] | contact force [N] | penetration, elements [mm] | fossa quadrature "
          "[mm] | no fossa limit [mm] | max strain | max pressure [MPa] | area [mm²] |")
    print("|---|---|---|---|---|---|---|---|")
    for load, force, depth, fossa, unlimited, strain, pressure, area in static_table(glenoid):
        print(f"| {load:g} | {force:.2f} | {depth * 1e3:.4f} | {fossa * 1e3:.4f} "
              f"| {unlimited * 1e3:.4f} | {100 * strain:.1f} % | {pressure / 1e6:.3f} "
              f"| {area * 1e6:.0f} |")
    mass = sum(model.segments[b].mass for b in ("humerus", "ulna", "radius"))
    print(f"\ndamping ratio of the {mass:.2f} kg arm on the layer at 35.7 N: "
          f"{damping_ratio(glenoid, mass):.2f}")
    for label, ms in step_costs(model):
        print(f"step cost, {label}: {ms:.2f} ms")
    figure(glenoid, rows)
    print(f"wrote {FIGURE}")


if __name__ == "__main__":
    main()
