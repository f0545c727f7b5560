"""The cartilage contact model (SPEC §6, Eq 3.5) against quadratures, finite differences and the
thesis's own numbers; no MuJoCo here (tests/test_forward.py runs it in the simulation)."""

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.spatial.transform import Rotation

from shoulder_mj.forward.capsule import CapsuleParameters
from shoulder_mj.forward.contact import (ContactParameters, HeadSurface, HumeralHeadContact,
                                         axisymmetric_force)
from shoulder_mj.errors import InvalidParameterError

R_H, R_G = 0.030, 0.032


@pytest.fixture(scope="module")
def contact(generic_model):
    return HumeralHeadContact(generic_model.glenoid)


@pytest.fixture(scope="module")
def elastic(generic_model):
    return HumeralHeadContact(generic_model.glenoid, ContactParameters(
        damping=0.0, capsule=CapsuleParameters(damping=0.0)))


def test_layer_pressure_is_blankevoort_and_c1(contact):
    layer, p = contact.layer, contact.parameters
    s, b = p.aggregate_modulus, p.layer_thickness
    u = np.array([2e-5, 5e-4, 1e-3, 2e-3, 3e-3])
    assert np.allclose(layer.pressure(u), -s * np.log(1.0 - u / b), rtol=1e-13)
    assert np.all(layer.pressure(np.array([-1e-3, 0.0])) == 0.0)
    # C¹ at the smooth switch (u = 0 and ε) and at the strain limit: one-sided slopes agree
    h = 1e-4 * p.switch_width
    for knot in (0.0, p.switch_width, p.strain_limit * b):
        below, at, above = layer.pressure(knot + np.array([-h, 0.0, h]))
        left, right = (at - below) / h, (above - at) / h
        assert right == pytest.approx(left, rel=1e-3, abs=1e-6 * s / b)
    assert (layer.pressure(np.array([h]))[0] - 0.0) / h < 1e-6 * s / b  # H'(0) = 0


def test_layer_energy_integrates_pressure(contact):
    layer, p = contact.layer, contact.parameters
    limit = p.strain_limit * p.layer_thickness
    for u in (3e-6, 1e-5, 4e-4, 2.5e-3, 3.4e-3):
        reference = quad(lambda v: layer.pressure(np.array([v]))[0], 0.0, u,
                         points=[x for x in (p.switch_width, limit) if x < u], epsabs=0.0,
                         epsrel=1e-12, limit=200)[0]
        assert layer.energy(np.array([u]))[0] == pytest.approx(reference, rel=1e-10)


def test_default_layer_reproduces_the_thesis_strain_and_pressure(contact):
    """Thesis ch. 3 at 90° abduction: 31 % strain is about 1.1 mm of the layer, and the peak
    pressure is 130 % above 0.50 MPa, 1.15 MPa; the defaults b, s are derived from that pair."""
    b = contact.parameters.layer_thickness
    assert 0.31 * b == pytest.approx(1.1e-3, rel=0.02)
    assert contact.layer.pressure(np.array([0.31 * b]))[0] == pytest.approx(1.15e6, rel=0.01)


def test_surface_quadrature_moments():
    surface = HeadSurface.build(R_H, 5000)
    a, n = surface.areas, surface.normals
    assert a.sum() == pytest.approx(4 * np.pi * R_H**2, rel=1e-12)
    assert np.allclose(n @ a, 0.0, atol=1e-12 * a.sum())
    # ∫ n nᵀ dA = (4π r²/3) I on a sphere (midpoint rule in θ: O(1/K²))
    second_moment = (n * a) @ n.T
    assert np.allclose(second_moment, a.sum() / 3 * np.eye(3), rtol=0, atol=2e-4 * a.sum())
    assert np.allclose(np.linalg.norm(n, axis=0), 1.0)


def test_cap_search_matches_brute_force():
    rng = np.random.default_rng(7)
    for elements in (300, 20_000):
        surface = HeadSurface.build(R_H, elements)
        axes = [np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, -1.0])]
        axes += list(rng.normal(size=(200, 3)))
        for axis in axes:
            axis = axis / np.linalg.norm(axis)
            for cos_half in (-1.5, -0.3, 0.4, 0.95, 0.9999, 1.01):
                found = np.sort(surface.cap(axis, cos_half))
                assert np.array_equal(found, np.flatnonzero(surface.normals.T @ axis > cos_half))


@pytest.mark.parametrize("depth", [0.05e-3, 0.10e-3, 0.165e-3])
def test_force_matches_axisymmetric_quadrature(contact, depth):
    """Inside the fossa the normal force is the layer pressure integrated over the penetrating
    cap: the element sum agrees with an adaptive quadrature, whatever the humerus rotation."""
    reference = axisymmetric_force(contact.layer, depth, R_H, R_G)
    for seed in range(3):
        rotation = Rotation.random(random_state=seed).as_matrix()
        result = contact.evaluate([0.0, 0.0, depth], rotation)
        assert -result.force[2] == pytest.approx(reference, rel=6e-3)
        assert np.linalg.norm(result.force[:2]) < 3e-3 * reference
        assert np.linalg.norm(result.moment) < 1e-4 * reference * R_H
        # the deepest element centre lies within a fraction of the 0.75 mm spacing of the axis
        assert depth * 0.99 < result.penetration <= depth
        assert result.max_strain == result.penetration / contact.parameters.layer_thickness


def test_resolution_converges(generic_model):
    """The default element count against four times as many, at the arm-weight load."""
    coarse = HumeralHeadContact(generic_model.glenoid).evaluate([0.0, 0.0, 0.165e-3])
    fine = HumeralHeadContact(generic_model.glenoid,
                              ContactParameters(elements=80_000)).evaluate([0.0, 0.0, 0.165e-3])
    assert coarse.force[2] == pytest.approx(fine.force[2], rel=5e-3)
    assert coarse.area == pytest.approx(fine.area, rel=2e-2)


@pytest.mark.parametrize("translation", [[0.3e-3, -0.2e-3, 0.1e-3], [4e-3, 2e-3, 0.8e-3],
                                         [9e-3, -4e-3, 1.2e-3]])
def test_elastic_force_and_moment_are_minus_the_energy_gradient(elastic, translation):
    """Without damping the contact is conservative, also where the patch overlaps the fossa rim
    (the last two states): force = -∂V/∂translation, moment = -∂V/∂rotation (central
    differences of the stored energy V)."""
    rotation = Rotation.from_rotvec([0.3, -0.2, 0.5]).as_matrix()
    translation = np.array(translation)
    result = elastic.evaluate(translation, rotation)
    force, moment = np.zeros(3), np.zeros(3)
    for k in range(3):
        step = np.zeros(3)
        step[k] = 1e-8
        force[k] = -(elastic.evaluate(translation + step, rotation).elastic_energy
                     - elastic.evaluate(translation - step, rotation).elastic_energy) / 2e-8
        turn = Rotation.from_rotvec(step * 100.0).as_matrix()  # 1e-6 rad
        moment[k] = -(elastic.evaluate(translation, turn @ rotation).elastic_energy
                      - elastic.evaluate(translation, turn.T @ rotation).elastic_energy) / 2e-6
    assert np.allclose(result.force, force, rtol=1e-6, atol=1e-6 * np.linalg.norm(force))
    assert np.allclose(result.moment, moment, rtol=1e-4, atol=1e-4 * np.abs(moment).max())


def test_damping_dissipates(contact, elastic):
    """The viscous wrench's power is minus the reported dissipation, which is never negative:
    the damping sign of Eq 3.5 as printed would make this power positive."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        translation = np.array([*rng.uniform(-4e-3, 4e-3, 2), rng.uniform(0.05e-3, 0.8e-3)])
        rotation = Rotation.random(random_state=rng.integers(1 << 30)).as_matrix()
        velocity, omega = rng.normal(scale=0.02, size=3), rng.normal(scale=2.0, size=3)
        moving = contact.evaluate(translation, rotation, velocity, omega)
        still = elastic.evaluate(translation, rotation, velocity, omega)
        power = (moving.passive_force - still.passive_force) @ velocity \
            + (moving.moment - still.moment) @ omega
        assert moving.dissipation >= 0.0
        assert power == pytest.approx(-moving.dissipation, rel=1e-9, abs=1e-15)
    pressing = contact.evaluate([0.0, 0.0, 0.2e-3], velocity=[0.0, 0.0, 0.01])
    leaving = contact.evaluate([0.0, 0.0, 0.2e-3], velocity=[0.0, 0.0, -0.01])
    resting = contact.evaluate([0.0, 0.0, 0.2e-3])
    assert pressing.force[2] < resting.force[2] < leaving.force[2] < 0.0


def test_penetration_sign_and_fossa_restriction(contact):
    # the reference posture just touches: r_g - r_h between the centres, no force
    assert contact.evaluate([0.0, 0.0, 0.0]).elements == 0
    # head moved medially (into the fossa): the layer pushes it back laterally (-z)
    pushed = contact.evaluate([0.0, 0.0, 0.3e-3])
    assert pushed.force[2] < 0 and pushed.elements > 0
    assert pushed.center_of_pressure[2] == pytest.approx(R_H, abs=1e-4)  # on the fossa, medial
    # beyond the glenoid-sphere centre laterally, the mirror cap is not glenoid: no contact
    assert contact.evaluate([0.0, 0.0, -6e-3]).elements == 0
    # a head dislocated inferiorly and laterally touches nothing, although the mirror cap of
    # its penetration test (|ˢh| > r_g) is large: only the socket (fossa and labrum) counts
    assert contact.evaluate([-35e-3, 0.0, -10e-3]).elements == 0
    # elements searched stay within a few times those in contact, not the whole sphere
    searched = contact.sums(np.array([0, 0, 2.8e-3]) + contact.glenoid_center)[0][25]
    assert searched < 2 * contact.evaluate([0.0, 0.0, 0.8e-3]).elements
    assert searched < 0.2 * contact.surface.areas.size


def test_skipped_elements_leave_the_sums_as_every_element_gives(generic_model):
    """Issue 26: the element loop skips, by a squared-distance test, the searched elements
    certainly without force (|p| < r_g, or beyond the socket window); the scenario's states
    (the head off-centre by 2 mm, most of the penetrating cap beyond the socket) and a
    penetration outside the socket only give what the sum over every head element gives: the
    same elements, status and maxima exactly, the sums to round-off."""
    contact = HumeralHeadContact(generic_model.glenoid, ContactParameters(damping=1e6,
                                                                          elements=5000))
    rng = np.random.default_rng(11)
    states = [(-1.6e-3, 0.0, -0.3e-3), (0.3e-3, -2.1e-3, -0.1e-3), (1.9e-3, -0.3e-3, 0.0),
              (0.1e-3, 0.1e-3, 0.4e-3), (-35e-3, 0.0, -10e-3)]
    statuses = set()
    for t in states:
        rotation = Rotation.random(random_state=len(statuses)).as_matrix()
        v, w = rng.normal(scale=3e-3, size=3), rng.normal(scale=0.5, size=3)
        culled, status = contact.sums(t, rotation, v, w)
        every, every_status = contact.sums(t, rotation, v, w, search=False)
        assert status == every_status
        statuses.add(status)
        assert culled[25] < 0.3 * every[25]  # searched
        if status < 2:  # (the whole sphere's lateral half then adds rim terms: not searched)
            continue
        for k in (13, 21, 24):  # peak pressure, deepest window·u, elements in contact
            assert culled[k] == every[k]
        scale = np.abs(every[:12]).max()
        assert np.abs(culled[:12] - every[:12]).max() <= 1e-12 * scale
    assert statuses == {1, 2}


@pytest.mark.parametrize("field, value", [("aggregate_modulus", 0.0), ("layer_thickness", -1.0),
                                          ("damping", -1.0), ("elements", 10),
                                          ("elements", 2.5e4), ("strain_limit", 1.0),
                                          ("switch_width", 4e-3), ("rim_width", 1.5)])
def test_parameter_errors_name_the_field(field, value):
    with pytest.raises(InvalidParameterError, match=field):
        ContactParameters(**{field: value})


def test_head_must_fit_in_the_glenoid(generic_model):
    from dataclasses import replace

    with pytest.raises(InvalidParameterError, match="glenoid radius"):
        HumeralHeadContact(replace(generic_model.glenoid, glenoid_radius=0.029))


def test_without_labrum_and_capsule_equals_the_previous_model(generic_model):
    """socket_depth=None, capsule=None is the bony-fossa model as it was before the passive
    stabilisers: the same force, moment, area, peak pressure, energy and dissipation to 1e-9
    (reference values computed with that implementation, commit 3307aa5, 5000 elements)."""
    bony = HumeralHeadContact(generic_model.glenoid, ContactParameters(
        damping=1e6, elements=5000, socket_depth=None, capsule=None))
    states = [((0.2e-3, -0.1e-3, 0.35e-3), (0.1, 0.2, 0.3), (1e-3, -2e-3, 5e-3), (0.5, -0.3, 0.2)),
              ((1.5e-3, -1.2e-3, 0.1e-3), (-0.4, 0.9, 1.2), (-3e-3, 1e-3, 2e-3), (-0.2, 0.1, 0.7)),
              ((-1.0e-3, 0.8e-3, -0.2e-3), (0.7, -0.5, 2.0), (0.0, 0.0, -1e-3), (0.0, 0.0, 0.0))]
    reference = [
        ([-11.268809283834493, 3.69200228968714, -142.70149928055605],
         [-0.00033655091613934984, -9.191529372887253e-05, 2.8663884419969504e-05],
         0.0007741425651027296, 342078.02599360805, 0.017984194004274326,
         0.017813809065378373, 369),
        ([-40.969366619940274, 18.402269708447648, -142.70436398332916],
         [0.00024357322051538066, 0.002449833473722185, -0.0005603601344939396],
         0.0004188912356582434, 742777.9110667651, 0.03744810328170442,
         0.0006682590065845569, 208),
        ([5.182963586098937, -3.0452444444398497, -13.917486772250983],
         [0.0004126277396560296, 0.0003037366544442477, 8.380880261124948e-05],
         0.0001778708818232235, 174532.65661929615, 0.0009890345037811177,
         0.0001451859297408609, 92)]
    for (t, rv, v, w), (force, moment, area, peak, energy, dissipation, n) in zip(states,
                                                                                  reference):
        r = bony.evaluate(np.array(t), Rotation.from_rotvec(rv).as_matrix(), np.array(v),
                          np.array(w))
        assert r.force == pytest.approx(force, rel=1e-9, abs=1e-12)
        assert r.moment == pytest.approx(moment, rel=1e-9, abs=1e-15)
        for got, want in ((r.area, area), (r.max_pressure, peak), (r.elastic_energy, energy),
                          (r.dissipation, dissipation)):
            assert got == pytest.approx(want, rel=1e-9)
        assert r.elements == n
        assert np.all(r.capsule.force == 0.0) and r.passive_force == pytest.approx(force)


def per_element_contact(contact: HumeralHeadContact, t, rotation, v, w) -> dict:
    """The contact of `HumeralHeadContact.evaluate` written as array expressions over EVERY
    head element with the layer and window laws (`CartilageLayer.pressure_and_energy`,
    `fossa_window`): no cap search, no compiled loop; the oracle of the kernel."""
    surface, p = contact.surface, contact.parameters
    center = np.asarray(t) - contact.glenoid_center
    arm = contact.head_radius * rotation @ surface.normals
    points = arm + center[:, None]
    radius = np.linalg.norm(points, axis=0)
    u = np.maximum(radius - contact.glenoid_radius, 0.0)
    direction = points / radius
    window, gradient = contact.fossa_window(direction)
    elastic, energy, switch = contact.layer.pressure_and_energy(u)
    rate = (np.asarray(v) @ points + np.cross(center, w) @ arm) / radius
    pressure = window * (elastic + p.damping * switch * rate)
    area = surface.areas
    rim = area * energy / radius
    force = (rim * (gradient * direction[:2]).sum(0) - area * pressure) * direction
    force[:2] -= rim * gradient
    touching = (u > 0) & (window > 0)
    load = area * np.maximum(pressure, 0.0) * (u > 0)
    peak = np.argmax(np.where(u > 0, pressure, 0.0))
    cop = (direction * load).sum(1)
    return {"force": force.sum(1), "moment": np.cross(arm, force, axis=0).sum(1),
            "area": (area * window * (u > 0)).sum(), "max_pressure": pressure[peak],
            "peak_pressure_point": contact.glenoid_center + contact.glenoid_radius
            * direction[:, peak],
            "center_of_pressure": contact.glenoid_center + contact.glenoid_radius * cop
            / np.linalg.norm(cop),
            "penetration": (window * u).max(), "elastic_energy": (area * window * energy).sum(),
            "dissipation": (area * window * p.damping * switch * rate**2).sum(),
            "elements": int(np.count_nonzero(touching))}


@pytest.mark.parametrize("socket_depth", [(9.0e-3, 5.0e-3), None])
def test_compiled_evaluation_equals_the_per_element_laws(generic_model, socket_depth):
    """The compiled contact (cap search, element loop and result assembly in one kernel)
    against the per-element laws summed over the whole head in numpy, to 1e-9: inside the
    fossa, on the labrum (rim terms), with sliding and spinning, for the scenario's mesh."""
    contact = HumeralHeadContact(generic_model.glenoid, ContactParameters(  # the layer's only
        damping=1e6, elements=5000, socket_depth=socket_depth,
        capsule=CapsuleParameters(damping=0.0)))
    rng = np.random.default_rng(3)
    states = [((0.2e-3, -0.1e-3, 0.35e-3), (0.1, 0.2, 0.3)),
              ((1.5e-3, -1.2e-3, 0.1e-3), (-0.4, 0.9, 1.2)),
              ((3.1e-3, 0.4e-3, -0.6e-3), (0.7, -0.5, 2.0)),
              ((-2.4e-3, 1.9e-3, 0.2e-3), (2.0, 0.3, -1.0))]
    checked = 0
    for t, rv in states:
        rotation = Rotation.from_rotvec(rv).as_matrix()
        v, w = rng.normal(scale=3e-3, size=3), rng.normal(scale=0.5, size=3)
        result, want = contact.evaluate(t, rotation, v, w), per_element_contact(
            contact, t, rotation, v, w)
        if want["elements"] == 0:
            assert result.elements == 0
            continue
        checked += 1
        scale = np.abs(want["force"]).max()
        assert np.abs(result.force - want["force"]).max() <= 1e-9 * scale
        assert np.abs(result.moment - want["moment"]).max() <= 1e-9 * scale * R_H
        for name in ("area", "max_pressure", "penetration", "elastic_energy", "dissipation"):
            assert getattr(result, name) == pytest.approx(want[name], rel=1e-9), name
        for name in ("peak_pressure_point", "center_of_pressure"):
            assert getattr(result, name) == pytest.approx(want[name], rel=0, abs=1e-12), name
        assert result.elements == want["elements"]
    assert checked >= 3


def test_labrum_deepens_the_socket_to_the_cited_depth(generic_model):
    """Howell & Galinat (1989): 9 mm (IS) and 5 mm (PA) deep with the labrum. The full layer
    (window 1) reaches that depth on the glenoid sphere; the window falls to 0 beyond it."""
    contact = HumeralHeadContact(generic_model.glenoid)
    r_g = contact.glenoid_radius
    full = contact.socket_radii * (1.0 - contact.parameters.rim_width)
    assert r_g - np.sqrt(r_g**2 - full**2) == pytest.approx([9e-3, 5e-3], rel=1e-12)
    assert contact.labrum_height == pytest.approx(np.array([9e-3, 5e-3]) - contact.fossa_depth)
    assert np.all(contact.labrum_height > 1e-3)
    # a point on the fossa rim: outside the bony model's window, fully inside the labrum's
    rim = np.array([contact.fossa_radii[0], 0.0]) / r_g
    direction = np.array([[rim[0]], [0.0], [np.sqrt(1.0 - rim[0] ** 2)]])
    bony = HumeralHeadContact(generic_model.glenoid, ContactParameters(socket_depth=None))
    assert bony.fossa_window(direction)[0][0] == 0.0
    assert contact.fossa_window(direction)[0][0] == 1.0
    with pytest.raises(InvalidParameterError, match="socket depth"):
        HumeralHeadContact(generic_model.glenoid, ContactParameters(socket_depth=(3e-3, 5e-3)))
    with pytest.raises(InvalidParameterError, match="socket_depth"):
        ContactParameters(socket_depth=(9e-3, -1.0))


def test_capsule_is_slack_then_conservative(generic_model):
    """Capsule strings: no force within the slack, the force is minus the gradient of the
    stored energy (central differences), and it pulls the head back towards the centre."""
    contact = HumeralHeadContact(generic_model.glenoid)
    capsule = contact.capsule
    assert capsule.evaluate(np.zeros(3)).taut == 0
    assert np.all(capsule.evaluate([0.5e-3, -0.3e-3, 0.0]).force == 0.0)  # within 1 mm slack
    for t in ([-2.0e-3, 0.3e-3, -0.5e-3], [1.2e-3, 1.9e-3, -1.0e-3], [0.0, 0.0, -2.6e-3]):
        t = np.array(t)
        state = capsule.evaluate(t)
        assert state.taut > 0 and state.force @ t < 0.0  # restoring
        h = 1e-8
        gradient = [(capsule.evaluate(t + e).energy - capsule.evaluate(t - e).energy) / (2 * h)
                    for e in np.eye(3) * h]
        assert state.force == pytest.approx(-np.array(gradient), rel=1e-5, abs=1e-6)
    # k = E A / L0 with Bigliani's 50 MPa and 2.79 mm: tens of N/mm per string
    assert 20e3 < capsule.stiffness.min() and capsule.stiffness.max() < 60e3


def test_capsule_damping_dissipates_and_engages_with_the_string(generic_model):
    """Taut strings are viscous too (capsule.py): their force minus the elastic one has power
    minus the reported dissipation, never positive; slack strings (and the head at rest) add
    nothing; a string never pushes."""
    contact = HumeralHeadContact(generic_model.glenoid)
    capsule = contact.capsule
    rng = np.random.default_rng(5)
    for _ in range(20):
        t = rng.uniform(-2.5e-3, 2.5e-3, 3)
        v = rng.normal(scale=0.05, size=3)
        moving, still = capsule.evaluate(t, v), capsule.evaluate(t)
        assert moving.energy == still.energy and moving.dissipation >= 0.0
        assert (moving.force - still.force) @ v == pytest.approx(-moving.dissipation,
                                                                 rel=1e-9, abs=1e-15)
    slack = capsule.evaluate([0.5e-3, -0.3e-3, 0.0], [0.3, 0.2, 0.1])
    assert slack.dissipation == 0.0 and np.all(slack.force == 0.0)
    t, v = np.array([-2.0e-3, 0.3e-3, -0.5e-3]), np.array([0.0, 0.0, 0.0])
    state = capsule.evaluate(t, v)
    assert state.dissipation == 0.0 and state.force == pytest.approx(capsule.evaluate(t).force)
    # the contact reports the capsule's dissipation with the layer's (the head off the glenoid)
    off = contact.evaluate([0.0, 0.0, -3e-3], velocity=[0.0, 0.0, -0.2])
    assert off.elements == 0 and off.dissipation == off.capsule.dissipation > 0.0
    rushing_in = capsule.evaluate(t, 1e3 * t)  # shortening faster than the toe can take
    assert rushing_in.max_tension >= 0.0
    with pytest.raises(InvalidParameterError, match="damping"):
        CapsuleParameters(damping=-1.0)
