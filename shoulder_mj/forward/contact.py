"""Deformable glenohumeral cartilage contact (SPEC §6, thesis Eq 3.5; docs/contact.md).

A rigid humeral head sphere (radius r_h) sits in the concavity of a glenoid sphere (radius
r_g > r_h) covered by a deformable layer of thickness b. A head surface element i at
ˢh_i (from the glenoid-sphere centre, glenoid frame) penetrates the layer by
u_i = |ˢh_i| - r_g > 0: the head is inside the glenoid sphere, so penetration happens where a
head point lies FARTHER from the glenoid-sphere centre than r_g (SPEC §6, thesis 3.2.2). The
layer pushes the head back towards that centre with the pressure of Blankevoort et al. (1991),
p = -s ln(1 - u/b), plus a viscous pressure c u̇ whose sign dissipates (the printed sign of
Eq 3.5 injects energy). A C¹ smooth step switches both on, and a smooth elliptical window
restricts contact to the glenoid socket: the fossa continued by the glenoid labrum, the same
layer law over a ring of the glenoid sphere beyond the bony rim out to the depth of the
glenoid-labral socket (`ContactParameters.socket_depth`). The elastic part derives from a
potential, so the contact is exactly conservative without damping, including where the patch
overlaps the rim. The capsule strings (`forward.capsule`) act on the head centre as well;
`HumeralHeadContact.evaluate` returns both.

Everything is in the glenoid frame: axes inferior→superior, posterior→anterior, lateral→medial
(`Glenoid.axes`), origin at the reference head centre (GH with zero GH translations), so the
glenoid-sphere centre is (0, 0, -(r_g - r_h)), (r_g - r_h) lateral of GH (thesis 3.2.4).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from shoulder_mj.forward.capsule import Capsule, CapsuleParameters, CapsuleResult
from shoulder_mj.forward.contact_kernel import (GAUSS_NODES, GAUSS_WEIGHTS, cap_rings, contact_sums,
                                                layer_array, rising_energy, window_array)
from shoulder_mj.errors import InvalidParameterError
from shoulder_mj.model.definition import Glenoid

@dataclass(frozen=True)
class ContactParameters:
    """Layer constants and discretisation (defaults and sources: docs/contact.md).

    aggregate_modulus s [Pa] and layer_thickness b [m] (humeral + glenoid cartilage) are
    derived from the thesis's own results (ch. 3: 31 % strain ≈ 1.1 mm, 1.15 MPa peak pressure);
    damping c [Pa s/m] is a viscous pressure per unit penetration rate; elements: humeral head
    surface elements on the whole sphere; switch_width ε [m]: the smooth step rises over
    0 ≤ u ≤ ε; strain_limit: beyond u/b = strain_limit the pressure continues linearly (C¹) so
    that a crushed layer does not stop the integrator; rim_width: the socket window falls from 1
    to 0 over this fraction of the socket radii; socket_depth (inferior–superior,
    posterior–anterior) [m]: depth of the glenoid-labral socket, 9 and 5 mm (Howell & Galinat
    1989, Clin Orthop 243:122), to which the labrum continues the fossa on the glenoid sphere
    (None: the bony fossa alone, no labrum); capsule: the capsule strings (None: no capsule).
    """

    aggregate_modulus: float = 3.1e6
    layer_thickness: float = 3.5e-3
    damping: float = 5.0e6
    elements: int = 20_000
    switch_width: float = 1e-5
    strain_limit: float = 0.9
    rim_width: float = 0.1
    socket_depth: tuple[float, float] | None = (9.0e-3, 5.0e-3)
    capsule: CapsuleParameters | None = CapsuleParameters()

    def __post_init__(self):
        for name in ("aggregate_modulus", "layer_thickness", "switch_width", "rim_width"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise InvalidParameterError(f"ContactParameters.{name} must be positive, "
                                            f"got {value!r}")
        if not (np.isfinite(self.damping) and self.damping >= 0):
            raise InvalidParameterError(f"ContactParameters.damping must be >= 0 [Pa s/m], "
                                        f"got {self.damping!r}")
        if isinstance(self.elements, bool) or not (isinstance(self.elements, (int, np.integer))
                                                   and self.elements >= 100):
            raise InvalidParameterError(f"ContactParameters.elements must be an integer >= 100, "
                                        f"got {self.elements!r}")
        if not 0 < self.strain_limit < 1:
            raise InvalidParameterError(f"ContactParameters.strain_limit must be in (0, 1), "
                                        f"got {self.strain_limit!r}")
        if self.switch_width >= self.strain_limit * self.layer_thickness:
            raise InvalidParameterError(
                f"ContactParameters.switch_width {self.switch_width} m must be below "
                f"strain_limit × layer_thickness = {self.strain_limit * self.layer_thickness} m")
        if self.socket_depth is not None and not (
                len(self.socket_depth) == 2 and all(np.isfinite(d) and d > 0
                                                    for d in self.socket_depth)):
            raise InvalidParameterError(f"ContactParameters.socket_depth must be two positive "
                                        f"depths [m] or None, got {self.socket_depth!r}")
        if self.rim_width >= 1:
            raise InvalidParameterError(f"ContactParameters.rim_width must be below 1 (a "
                                        f"fraction of the fossa radii), got {self.rim_width!r}")


class CartilageLayer:
    """Constitutive law of the deformable layer (SPEC §6, Eq 3.5; Blankevoort et al. 1991):
    pressure p(u) = H(u/ε) · (-s ln(1 - u/b)) [Pa] at penetration u [m], continued linearly
    (C¹) beyond u = strain_limit · b, and the stored energy W(u) = ∫₀ᵘ p [J/m²]."""

    def __init__(self, parameters: ContactParameters):
        self.modulus = parameters.aggregate_modulus
        self.thickness = parameters.layer_thickness
        self.switch_width = parameters.switch_width
        self.limit = parameters.strain_limit * parameters.layer_thickness
        self.limit_pressure = -self.modulus * np.log1p(-parameters.strain_limit)
        self.limit_stiffness = self.modulus / (self.thickness - self.limit)
        # W(ε) from the smooth step's range, then the closed form s[(b - v) ln(1 - v/b) + v]
        eps, b = self.switch_width, self.thickness
        offset = self.modulus * ((b - eps) * np.log1p(-eps / b) + eps) - rising_energy(
            eps, self.modulus, b, eps, GAUSS_NODES, GAUSS_WEIGHTS)
        self.law = np.array([self.modulus, b, eps, self.limit, self.limit_pressure,
                             self.limit_stiffness, offset])
        """(s, b, ε, u_limit, p_limit, k_limit, W offset): the constants of
        `contact_kernel.layer_scalar`."""

    def pressure(self, u: np.ndarray) -> np.ndarray:
        return self.pressure_and_energy(u)[0]

    def energy(self, u: np.ndarray) -> np.ndarray:
        return self.pressure_and_energy(u)[1]

    def pressure_and_energy(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """p(u) [Pa], W(u) [J/m²] and the smooth step H(u/ε), all 0 for u ≤ 0 (W by 6-point
        Gauss–Legendre below ε, where the integrand is a cubic times a log; closed form
        above)."""
        u = np.asarray(u, dtype=float)
        values = layer_array(u.ravel(), self.law, GAUSS_NODES, GAUSS_WEIGHTS)
        return tuple(v.reshape(u.shape) for v in values)


@dataclass(frozen=True)
class HeadSurface:
    """The humeral head sphere (humerus frame, centre at the origin) cut into K iso-latitude
    rings of equal polar width π/K; ring k holds m_k ≈ 2K sin θ_k near-square elements that
    share the band's exact area (midpoint rule), so that the elements of any spherical cap are
    found ring by ring in closed form."""

    radius: float
    ring_cos: np.ndarray  # cos θ_k of the ring centres
    ring_sin: np.ndarray
    ring_count: np.ndarray  # m_k
    ring_start: np.ndarray  # index of the first element of ring k
    normals: np.ndarray  # (3, n) unit outward normals (humerus frame), one per column
    areas: np.ndarray  # (n,) [m²]

    @classmethod
    def build(cls, radius: float, elements: int) -> HeadSurface:
        """About `elements` elements: K = √(π n / 4) rings, near-square elements."""
        rings = max(2, round(np.sqrt(np.pi * elements / 4.0)))
        edges = np.linspace(0.0, np.pi, rings + 1)
        theta = 0.5 * (edges[:-1] + edges[1:])
        counts = np.maximum(1, np.round(2.0 * rings * np.sin(theta))).astype(int)
        band_area = 2.0 * np.pi * radius**2 * (np.cos(edges[:-1]) - np.cos(edges[1:]))
        ring = np.repeat(np.arange(rings), counts)
        start = np.concatenate([[0], np.cumsum(counts)[:-1]])
        phi = 2.0 * np.pi * (np.arange(counts.sum()) - start[ring] + 0.5) / counts[ring]
        normals = np.array([np.sin(theta[ring]) * np.cos(phi),
                            np.sin(theta[ring]) * np.sin(phi), np.cos(theta[ring])])
        return cls(radius, np.cos(theta), np.sin(theta), counts, start, normals,
                   (band_area / counts)[ring])

    def cap(self, axis: np.ndarray, cos_half_angle: float) -> np.ndarray:
        """Indices of the elements whose normal n satisfies n·axis > cos_half_angle (unit axis),
        found ring by ring in closed form (`contact_kernel.cap_rings`)."""
        first, lo, count = cap_rings(self.ring_cos, self.ring_sin, self.ring_count,
                                     np.ascontiguousarray(axis, dtype=float), cos_half_angle)
        rings = np.arange(first, first + count.size)
        within = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        return np.repeat(self.ring_start[rings], count) \
            + (np.repeat(lo, count) + within) % np.repeat(self.ring_count[rings], count)


NO_CAPSULE = CapsuleResult(np.zeros(3), 0.0, 0.0, 0)
"""The capsule state of a contact without capsule strings."""
_IDENTITY, _ZERO = np.eye(3), np.zeros(3)


@dataclass(frozen=True)
class ContactResult:
    """Contact state at one instant; vectors in the glenoid frame.

    force [N] and moment [N m] (about the head centre) act on the humerus (the scapula gets
    the opposite); area [m²]: window-weighted head area in contact; max_pressure [Pa]: largest
    elastic + viscous pressure; center_of_pressure [m]: the glenoid-surface point in the
    pressure-weighted mean direction of the contact; peak_pressure_point [m]: where
    max_pressure acts (glenoid frame);
    penetration [m] and max_strain: largest u and u/b in the socket; elastic_energy [J] stored
    in the layer; dissipation [W] ≥ 0: power taken by the damping (the layer's and the
    capsule's); elements: elements in
    contact; capsule: the capsule strings' state (`shoulder_mj.forward.capsule`; zero without one).
    The cartilage and labrum make `force`; the humerus feels `passive_force`, both.
    """

    force: np.ndarray
    moment: np.ndarray
    area: float
    max_pressure: float
    center_of_pressure: np.ndarray
    peak_pressure_point: np.ndarray
    penetration: float
    max_strain: float
    elastic_energy: float
    dissipation: float
    elements: int
    capsule: CapsuleResult = NO_CAPSULE

    @classmethod
    def untouched(cls, capsule: CapsuleResult = NO_CAPSULE) -> ContactResult:
        """No cartilage or labrum contact (no pressure point: NaN), the capsule as given."""
        return cls(np.zeros(3), np.zeros(3), 0.0, 0.0, np.full(3, np.nan), np.full(3, np.nan),
                   0.0, 0.0, 0.0, capsule.dissipation, 0, capsule)

    @property
    def passive_force(self) -> np.ndarray:
        """Cartilage, labrum and capsule force on the humerus [N] (glenoid frame)."""
        return self.force + self.capsule.force

    @property
    def stored_energy(self) -> float:
        """Elastic energy of the layer and the capsule [J]."""
        return self.elastic_energy + self.capsule.energy


class HumeralHeadContact:
    """Contact of the humeral head with the cartilage-covered glenoid (SPEC §6, Eq 3.5)."""

    def __init__(self, glenoid: Glenoid, parameters: ContactParameters | None = None):
        self.parameters = ContactParameters() if parameters is None else parameters
        self.head_radius = glenoid.humeral_head_radius
        self.glenoid_radius = glenoid.glenoid_radius
        if not self.glenoid_radius > self.head_radius:
            raise InvalidParameterError(
                f"glenoid radius {self.glenoid_radius} m must exceed the humeral head radius "
                f"{self.head_radius} m: the contact model puts the head inside the concavity")
        self.fossa_radii = np.array([glenoid.radius_inferior_superior,
                                     glenoid.radius_posterior_anterior])
        if np.any(self.fossa_radii >= self.glenoid_radius):
            raise InvalidParameterError(f"fossa radii {self.fossa_radii} m must be smaller than "
                                        f"the glenoid radius {self.glenoid_radius} m")
        self.glenoid_center = np.array([0.0, 0.0, self.head_radius - self.glenoid_radius])
        self.socket_radii = self.fossa_radii.copy()
        depth = self.parameters.socket_depth
        if depth is not None:
            if np.any(np.asarray(depth) <= self.fossa_depth) or np.any(
                    np.asarray(depth) >= self.glenoid_radius):
                raise InvalidParameterError(
                    f"socket depth {depth} m must exceed the fossa's own depth "
                    f"{tuple(np.round(self.fossa_depth, 6))} m on the glenoid sphere and stay "
                    f"below its radius {self.glenoid_radius} m")
            # the full layer (window 1) reaches the socket depth; the window's fall-off lies
            # beyond it, on the labrum's outer slope
            depth = np.asarray(depth, dtype=float)
            self.socket_radii = np.sqrt(depth * (2.0 * self.glenoid_radius - depth)) \
                / (1.0 - self.parameters.rim_width)
            if np.any(self.socket_radii >= self.glenoid_radius):
                raise InvalidParameterError(
                    f"socket depth {depth} m with rim_width {self.parameters.rim_width}: the "
                    f"socket radii {self.socket_radii} m reach the glenoid radius")
        self.layer = CartilageLayer(self.parameters)
        capsule = self.parameters.capsule
        self.capsule = None if capsule is None else Capsule(
            capsule, self.socket_radii, self.glenoid_center, self.glenoid_radius)

    @property
    def fossa_depth(self) -> np.ndarray:
        """Depth [m] of the bony fossa's rim ellipse on the glenoid sphere (IS, PA)."""
        r_g = self.glenoid_radius
        return r_g - np.sqrt(r_g**2 - self.fossa_radii**2)

    @property
    def labrum_height(self) -> np.ndarray:
        """How much the labrum deepens the socket beyond the fossa [m] (IS, PA; 0 without):
        the depth where the full layer ends, less the fossa's."""
        if self.parameters.socket_depth is None:
            return np.zeros(2)
        return np.asarray(self.parameters.socket_depth) - self.fossa_depth

    @cached_property
    def surface(self) -> HeadSurface:
        return HeadSurface.build(self.head_radius, self.parameters.elements)

    def fossa_window(self, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Window w ∈ [0, 1] of unit directions ê (3, n) from the glenoid-sphere centre, and
        ∂w/∂ê (2, n: its inferior–superior and posterior–anterior rows; the third is zero).

        ρ² = (r_g ê_IS / a_IS)² + (r_g ê_PA / a_PA)² (the point's glenoid-plane position over
        the socket ellipse radii: the fossa's, widened by the labrum); w = 1 for
        ρ ≤ 1 - rim_width, a smooth step down to 0 at ρ = 1, and 0 on the lateral half
        (ê_LM ≤ 0), where ρ > 1 anyway."""
        return window_array(np.ascontiguousarray(directions, dtype=float), self._scale,
                            self.parameters.rim_width)

    @cached_property
    def _scale(self) -> np.ndarray:
        return self.glenoid_radius / self.socket_radii

    def evaluate(self, translation: np.ndarray, rotation: np.ndarray | None = None,
                 velocity: np.ndarray | None = None,
                 angular_velocity: np.ndarray | None = None) -> ContactResult:
        """Contact at one state, everything in the glenoid frame (SPEC §6, Eq 3.5).

        translation [m]: head centre (0 at the reference, so gh_tx, gh_ty, gh_tz);
        rotation: humerus axes (columns) in the glenoid frame (identity by default);
        velocity [m/s] and angular_velocity [rad/s]: of the humerus relative to the scapula.
        Per element: pressure w (p(u) + c H(u) u̇) along -ê (Eq 3.5 with a dissipative damping
        sign) plus the rim term -W(u) ∇w, so that the elastic force is -∇ of the stored energy.
        """
        translation = np.asarray(translation, dtype=float)
        capsule = NO_CAPSULE if self.capsule is None \
            else self.capsule.evaluate(translation, velocity)
        return self.result(*self.sums(translation, rotation, velocity, angular_velocity),
                           capsule)

    def result(self, values: np.ndarray, status: int, capsule: CapsuleResult) -> ContactResult:
        """The ContactResult of the kernel's sums and status (`sums`) and the capsule state."""
        if status < 2:  # no penetration, or only outside the socket
            return ContactResult.untouched(capsule)
        return ContactResult(
            force=values[:3], moment=values[32:35], area=float(values[12]),
            max_pressure=float(values[13]), center_of_pressure=values[26:29],
            peak_pressure_point=values[29:32], penetration=float(values[21]),
            max_strain=float(values[21]) / self.parameters.layer_thickness,
            elastic_energy=float(values[22]),
            dissipation=float(values[23]) + capsule.dissipation,
            elements=int(values[24]), capsule=capsule)

    def sums(self, translation: np.ndarray, rotation: np.ndarray | None = None,
             velocity: np.ndarray | None = None, angular_velocity: np.ndarray | None = None,
             search: bool = True) -> tuple[np.ndarray, int]:
        """The cartilage and labrum sums of `evaluate` (arguments as there) from the compiled
        kernel `contact_kernel.contact_sums` (its docstring lists the values), and its status:
        0 no penetration, 1 penetration outside the socket only, 2 contact. search False: sum
        over every head element instead of the cap that can touch (for comparison)."""
        return contact_sums(
            self.kernel_surface,
            _IDENTITY if rotation is None else np.ascontiguousarray(rotation, dtype=float),
            np.asarray(translation, dtype=float) - self.glenoid_center,
            _ZERO if velocity is None else np.ascontiguousarray(velocity, dtype=float),
            _ZERO if angular_velocity is None
            else np.ascontiguousarray(angular_velocity, dtype=float),
            self.kernel_constants, search)

    @cached_property
    def kernel_surface(self) -> tuple:
        """The head surface as `contact_kernel.contact_sums` takes it."""
        s = self.surface
        return s.ring_cos, s.ring_sin, s.ring_count, s.ring_start, s.normals, s.areas

    @cached_property
    def kernel_constants(self) -> tuple:
        """The layer, window and geometry constants as `contact_kernel.contact_sums` takes
        them."""
        p = self.parameters
        return (self.head_radius, self.glenoid_radius, self._cos_fossa_cone, p.damping,
                self.layer.law, GAUSS_NODES, GAUSS_WEIGHTS, self._scale, p.rim_width,
                self.glenoid_center)

    @cached_property
    def kernel_capsule(self) -> tuple:
        """The capsule strings as `contact_kernel.capsule_sums` takes them (no strings without
        a capsule)."""
        if self.capsule is None:
            return np.zeros((3, 0)), np.zeros(0), np.zeros(0), 0.0, 1.0, 0.0
        c, p = self.capsule, self.capsule.parameters
        return c.anchors, c.rest_length, c.stiffness, p.slack, p.toe, p.damping

    @cached_property
    def _cos_fossa_cone(self) -> float:
        return float(np.sqrt(1.0 - (self.socket_radii.max() / self.glenoid_radius) ** 2))


def axisymmetric_force(layer: CartilageLayer, depth: float, head_radius: float,
                       glenoid_radius: float) -> float:
    """Normal force [N] of the head pushed `depth` [m] into the layer along the fossa axis, the
    patch inside the fossa (window 1): ∫ p(u(t)) (ê·axis) 2π r_h² sin t dt over the polar angle t
    with u = |c + r_h n(t)| - r_g, by adaptive quadrature. Independent of the element mesh: the
    reference the element model is checked against."""
    from scipy.integrate import quad

    r_h, r_g = head_radius, glenoid_radius
    d = depth + r_g - r_h

    def integrand(t: float) -> float:
        radius = np.sqrt(d * d + r_h * r_h + 2.0 * d * r_h * np.cos(t))
        return layer.pressure(np.array([radius - r_g]))[0] * (d + r_h * np.cos(t)) / radius \
            * 2.0 * np.pi * r_h**2 * np.sin(t)

    edge = np.arccos((r_g**2 - d * d - r_h**2) / (2.0 * d * r_h))
    return quad(integrand, 0.0, edge, epsabs=0.0, epsrel=1e-11, limit=200)[0]


def fossa_energy(contact: HumeralHeadContact, depth: float) -> float:
    """Stored energy [J] at penetration `depth` [m] along the fossa axis, fossa window included:
    Gauss–Legendre in the polar angle × midpoint in azimuth on the head, independent of the
    element rings (the reference for the windowed contact; its -dV/dδ is the normal force)."""
    r_h, r_g = contact.head_radius, contact.glenoid_radius
    d = depth + r_g - r_h
    edge = np.arccos((r_g**2 - d * d - r_h**2) / (2.0 * d * r_h))
    nodes, weights = np.polynomial.legendre.leggauss(160)
    theta, phi = 0.5 * edge * (nodes + 1.0), (np.arange(960) + 0.5) * 2.0 * np.pi / 960
    t, f = np.meshgrid(theta, phi, indexing="ij")
    points = np.array([r_h * np.sin(t) * np.cos(f), r_h * np.sin(t) * np.sin(f),
                       d + r_h * np.cos(t)]).reshape(3, -1)
    radius = np.linalg.norm(points, axis=0)
    window = contact.fossa_window(points / radius)[0]
    area = (r_h**2 * np.sin(t) * 0.5 * edge * weights[:, None] * 2.0 * np.pi / 960).ravel()
    return float(np.sum(window * contact.layer.energy(np.maximum(radius - r_g, 0.0)) * area))

