"""The thesis's six-DOF scenario (SPEC §6, ch. 3) held by the passive stabilisers (labrum and
capsule, forward.contact / forward.capsule) without the controller's stability cone:
head translations, contact force, pressure, strain and area at 30/60/90/120/150° beside the
thesis, the 3-DOF comparison, the joint load's tilt from the glenoid normal against the
socket's balance-stability angles, and the sensitivity to the labrum and capsule parameters.
Prints benchmarks/README_passive.md's tables.

Run: OPENBLAS_NUM_THREADS=1 taskset -c 0 python benchmarks/passive_stabilisers.py  (about 2 min)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import dataclasses  # noqa: E402

import numpy as np  # noqa: E402

from shoulder_mj.forward.capsule import CapsuleParameters  # noqa: E402
from shoulder_mj.forward.contact import HumeralHeadContact  # noqa: E402
from shoulder_mj.errors import SolverError  # noqa: E402
from shoulder_mj.model.definition import load_model  # noqa: E402
from shoulder_mj.forward.simulate import (REPORT_DEG, SCENARIO_CONTACT, ScenarioOptions,
                                          at_elevations, simulate)
from shoulder_mj.forward.tracking import seat_head  # noqa: E402

THESIS = {  # SPEC §6 (thesis ch. 3); None: not given
    "force": {"30": None, "60": None, "90": 660.0, "120": None, "150": None},
    "pressure": {"30": 0.50, "60": 0.93, "90": 1.15, "120": None, "150": None},
    "strain": {"30": None, "60": None, "90": 31.0, "120": None, "150": 24.0},
}


def fmt(value, scale=1.0, digits=2):
    return "—" if value is None else f"{value * scale:.{digits}f}"


def load_tilt(passive_force: np.ndarray) -> np.ndarray:
    """Angles [deg] of the joint load (minus the passive force on the humerus, glenoid frame)
    from the glenoid normal, towards superior and anterior."""
    load = -np.asarray(passive_force)
    return np.degrees(np.arctan2(load[:, :2], load[:, 2:3]))


def head_angle(contact: HumeralHeadContact, translation: np.ndarray) -> np.ndarray:
    """Angles [deg] of the line glenoid-sphere centre → head centre from the glenoid normal."""
    offset = np.asarray(translation) - contact.glenoid_center
    return np.degrees(np.arctan2(offset[:, :2], offset[:, 2:3]))


def balance_stability_angles(model) -> None:
    """The largest joint-load tilt the socket holds statically (no capsule), per direction and
    compression: `seat_head` at tilts growing by 1° until it finds no seat."""
    print("| socket (no capsule) | compression [N] | superior | anterior | inferior | posterior |")
    print("|---|---|---|---|---|---|")
    for label, depth in (("labrum: socket 9 / 5 mm", SCENARIO_CONTACT.socket_depth),
                         ("bony fossa", None)):
        contact = HumeralHeadContact(model.glenoid, dataclasses.replace(
            SCENARIO_CONTACT, damping=0.0, capsule=None, socket_depth=depth))
        for compression in (50.0, 150.0, 300.0):
            angles = []
            for direction in ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)):
                held = 0
                for degrees in range(1, 60):
                    tangential = compression * np.tan(np.radians(degrees)) * np.array(direction)
                    try:
                        seat_head(contact, -np.array([*tangential, compression]), 80)
                    except SolverError:
                        break
                    held = degrees
                angles.append(f"{held}° ({np.tan(np.radians(held)):.2f})")
            print(f"| {label} | {compression:.0f} | " + " | ".join(angles) + " |")
    print()


def scenario_table(runs, model):
    six, three = runs["6dof"], runs.get("3dof")
    r = six.result
    contact = HumeralHeadContact(model.glenoid, SCENARIO_CONTACT)
    print(f"Socket radii {np.round(contact.socket_radii * 1e3, 2)} mm (fossa "
          f"{np.round(contact.fossa_radii * 1e3, 2)}), labrum height "
          f"{np.round(contact.labrum_height * 1e3, 2)} mm (IS, PA); capsule string stiffness "
          f"{contact.capsule.stiffness.mean() / 1e3:.1f} N/mm, rest length "
          f"{contact.capsule.rest_length.mean() * 1e3:.1f} mm.\n")
    tilt = load_tilt(r.contact_force + r.capsule_force)
    values = {
        "HHT inferior→superior [mm]": (r.gh_translation[:, 0], 1e3, None),
        "HHT posterior→anterior [mm]": (r.gh_translation[:, 1], 1e3, None),
        "HHT lateral→medial [mm]": (r.gh_translation[:, 2], 1e3, None),
        "contact force 6-DOF [N]": (np.linalg.norm(r.contact_force, axis=1), 1.0, "force"),
        "capsule force [N]": (np.linalg.norm(r.capsule_force, axis=1), 1.0, None),
        "joint load tilt inferior→superior [deg]": (tilt[:, 0], 1.0, None),
        "joint load tilt posterior→anterior [deg]": (tilt[:, 1], 1.0, None),
        "max pressure [MPa]": (r.max_pressure, 1e-6, "pressure"),
        "max strain [%]": (r.max_strain, 100.0, "strain"),
        "contact area [cm²]": (r.contact_area, 1e4, None),
    }
    values["joint force 6-DOF (cartilage, labrum, capsule) [N]"] = (
        np.linalg.norm(six.joint_force, axis=1), 1.0, None)
    if three is not None:
        values["joint force 3-DOF [N]"] = (np.linalg.norm(three.joint_force, axis=1), 1.0,
                                            None)
    degrees = [f"{d:g}" for d in REPORT_DEG]
    print("| quantity | " + " | ".join(f"{d}°" for d in degrees) + " | thesis |")
    print("|---|" + "---|" * (len(degrees) + 1))
    for name, (series, scale, key) in values.items():
        at = at_elevations(six if "3-DOF" not in name else three, series, REPORT_DEG)
        thesis = "" if key is None else ", ".join(
            f"{fmt(v, 1.0, 2 if key == 'pressure' else 0)} at {d}°"
            for d, v in THESIS[key].items() if v is not None)
        print(f"| {name} | " + " | ".join(fmt(at[d], scale) for d in degrees)
              + f" | {thesis} |")
    if three is not None:
        a = at_elevations(six, np.linalg.norm(six.joint_force, axis=1), REPORT_DEG)
        b = at_elevations(three, np.linalg.norm(three.joint_force, axis=1), REPORT_DEG)
        print("| 3-DOF vs 6-DOF [%] | " + " | ".join(
            "—" if a[d] is None else f"{100 * (b[d] - a[d]) / a[d]:+.1f}" for d in degrees)
            + " | within 6 % (of the joint forces) |")
    hht = np.ptp(r.gh_translation, axis=0) * 1e3
    cartilage = load_tilt(r.contact_force)
    loaded = np.linalg.norm(r.contact_force, axis=1) > 100.0
    print(f"\nLargest tilt of the load the cartilage and labrum carry (above 100 N): inferior→"
          f"superior {cartilage[loaded, 0].min():.1f} / {cartilage[loaded, 0].max():.1f}°, "
          f"posterior→anterior {cartilage[loaded, 1].min():.1f} / "
          f"{cartilage[loaded, 1].max():.1f}°; head centre to the glenoid-sphere centre "
          f"posterior→anterior {head_angle(contact, r.gh_translation)[:, 1].min():.0f}° at most.")
    print(f"\nHHT ranges IS / PA / ML: {hht[0]:.2f} / {hht[1]:.2f} / {hht[2]:.2f} mm (thesis "
          "≈ 2.5 / < 0.5 / < 1.2 mm; in vivo 2.5 mm SI, 6.0 mm AP, Massimini et al. 2012); "
          f"peak contact force {np.linalg.norm(r.contact_force, axis=1).max():.0f} N; "
          f"real-time factor 6-DOF {six.real_time_factor:.2f}"
          + ("" if three is None else f", 3-DOF {three.real_time_factor:.2f}") + ".\n")


def labrum_scaled(factor: float) -> tuple[float, float]:
    """Socket depth [m] with the labrum's height (beyond the bony fossa rim) times `factor`."""
    contact = HumeralHeadContact(load_model().glenoid, SCENARIO_CONTACT)
    return tuple(contact.fossa_depth + factor * contact.labrum_height)


VARIANTS = (
    ("defaults: socket 9 / 5 mm, capsule E 50 MPa, slack 1 mm, damping 360 N s/m", {}, {}),
    ("labrum height × 0.8", {"socket_depth": labrum_scaled(0.8)}, {}),
    ("labrum height × 1.2", {"socket_depth": labrum_scaled(1.2)}, {}),
    ("no labrum (bony fossa), capsule", {"socket_depth": None}, {}),
    ("capsule slack 0.5 mm", {}, {"slack": 0.5e-3}),
    ("capsule slack 2 mm", {}, {"slack": 2.0e-3}),
    ("capsule stiffness × 0.5 (E 25 MPa)", {}, {"modulus": 25e6}),
    ("capsule stiffness × 2 (E 100 MPa)", {}, {"modulus": 100e6}),
    ("capsule damping 0 (elastic strings)", {}, {"damping": 0.0}),
    ("capsule damping × 0.5 (180 N s/m)", {}, {"damping": 180.0}),
    ("capsule damping × 2 (720 N s/m)", {}, {"damping": 720.0}),
    ("no capsule, labrum", {"capsule": None}, None),
)


def sensitivity(model):
    """One six-DOF run per variant: completed or where lost, the HHT ranges, the centre of
    pressure's largest radius over the socket's (the full layer ends at 0.9) and the head
    centre's largest distance from its reference, forces and strain."""
    print("| variant | completed | HHT range IS / PA / ML [mm] | CoP / socket radius, max | "
          "max head offset [mm] | contact force 90° [N] | peak contact force [N] | "
          "max strain 90° [%] | peak capsule force [N] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for label, contact_changes, capsule_changes in VARIANTS:
        contact = dataclasses.replace(SCENARIO_CONTACT, **contact_changes)
        if capsule_changes:
            contact = dataclasses.replace(contact, capsule=dataclasses.replace(
                CapsuleParameters(), **capsule_changes))
        options = ScenarioOptions(gh="6dof", contact=contact)
        try:
            run = simulate(options, model)["6dof"]
        except SolverError as exc:
            failed = getattr(exc, "partial", None)
            when = "at the start" if failed is None else f"at t = {failed.time[-1]:.2f} s"
            print(f"| {label} | no: {type(exc).__name__} {when} | | | | | | | |")
            continue
        r = run.result
        force = np.linalg.norm(r.contact_force, axis=1)
        hht = np.ptp(r.gh_translation, axis=0) * 1e3
        socket = HumeralHeadContact(model.glenoid, contact).socket_radii
        cop = np.nanmax(np.linalg.norm(r.center_of_pressure[:, :2] / socket, axis=1))
        print(f"| {label} | yes | {hht[0]:.2f} / {hht[1]:.2f} / {hht[2]:.2f} | {cop:.2f} | "
              f"{1e3 * np.linalg.norm(r.gh_translation, axis=1).max():.2f} | "
              f"{at_elevations(run, force, (90.0,))['90']:.0f} | {force.max():.0f} | "
              f"{100 * at_elevations(run, r.max_strain, (90.0,))['90']:.1f} | "
              f"{np.linalg.norm(r.capsule_force, axis=1).max():.0f} |")


ORIENTATIONS = (  # (label, α_GI, α_GV) [deg] in this model's convention (docs/scaling.md)
    ("generic (issue 11 landmarks)", None, None),
    ("α_GI −4.5°: the published ~4–5° superior tilt", -4.5, None),
    ("α_GI −7°: the thesis's 7° superior tilt", -7.0, None),
    ("α_GV −1.5°: the previous glenoid's version", None, -1.52),
    ("α_GV −10°", None, -10.0),
)


def orientation_table(model) -> None:
    """The scenario on the model scaled to other glenoid angles (`scale_model`, Eq 2.16; the
    GH coordinates, hence the arm, turn with the glenoid), with damped and elastic capsule
    strings: HHT ranges, the largest posterior and superior tilt of the load on the cartilage
    (above 100 N), or where the run is lost."""
    from shoulder_mj.kinematics.scaling import glenoid_angles, scale_model
    from shoulder_mj.workflows.study import generic_subject

    print("| glenoid | α_GI / α_GV [deg] | capsule strings | completed | HHT range IS / PA / ML "
          "[mm] | load tilt posterior / superior, max [deg] |")
    print("|---|---|---|---|---|---|")
    for label, inclination, version in ORIENTATIONS:
        subject = generic_subject(model)
        if inclination is not None:
            subject = dataclasses.replace(subject, glenoid_inclination=np.radians(inclination))
        if version is not None:
            subject = dataclasses.replace(subject, glenoid_version=np.radians(version))
        scaled = scale_model(model, subject)
        angles = np.degrees([glenoid_angles(scaled.landmarks).inclination,
                             glenoid_angles(scaled.landmarks).version])
        for strings, damping in (("damped", CapsuleParameters().damping), ("elastic", 0.0)):
            contact = dataclasses.replace(SCENARIO_CONTACT, capsule=dataclasses.replace(
                CapsuleParameters(), damping=damping))
            row = f"| {label} | {angles[0]:.1f} / {angles[1]:.1f} | {strings} |"
            try:
                r = simulate(ScenarioOptions(gh="6dof", contact=contact), scaled)["6dof"].result
            except SolverError as exc:
                failed = getattr(exc, "partial", None)
                when = "at the start" if failed is None else f"at t = {failed.time[-1]:.2f} s"
                print(f"{row} no: {when} | | |")
                continue
            hht = np.ptp(r.gh_translation, axis=0) * 1e3
            tilt = load_tilt(r.contact_force)[np.linalg.norm(r.contact_force, axis=1) > 100.0]
            print(f"{row} yes | {hht[0]:.2f} / {hht[1]:.2f} / {hht[2]:.2f} | "
                  f"{-tilt[:, 1].min():.1f} / {tilt[:, 0].max():.1f} |")
    print()


def main():
    model = load_model()
    load = os.getloadavg()
    print(f"Load average at start: {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} (2 cores)\n")
    scenario_table(simulate(ScenarioOptions(), model), model)
    balance_stability_angles(model)
    orientation_table(model)
    sensitivity(model)


if __name__ == "__main__":
    main()
