"""Compiled per-element arithmetic of the cartilage contact (shoulder_mj.forward.contact; SPEC §6,
Eq 3.5; docs/contact.md). numba-compiled scalar laws — the smooth step, the layer's pressure and
energy, the socket window — used both by the array functions behind `CartilageLayer` and
`HumeralHeadContact.fossa_window` and by `contact_sums`, the whole evaluation behind
`HumeralHeadContact.evaluate` (the cap search `cap_rings`, the loop over the cap's elements),
and the capsule strings' law (`capsule_string`, `capsule_sums` behind `Capsule.evaluate`): one
definition of each law, no per-call numpy overhead (a step of the scenario evaluated the contact
in ~250 µs with numpy array expressions, most of it fixed cost; compiled, ~20 µs). Compiled on
first use and cached on disk; no fastmath, so the arithmetic is IEEE's, operation by operation.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

GAUSS_NODES, GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(6)


@njit(cache=True, error_model="numpy")
def smooth_step_scalar(t: float) -> tuple[float, float]:
    """C¹ Heaviside approximation 3t² - 2t³ on [0, 1] (0 below, 1 above) and its derivative."""
    t = min(max(t, 0.0), 1.0)
    return t * t * (3.0 - 2.0 * t), 6.0 * t * (1.0 - t)


@njit(cache=True, error_model="numpy")
def rising_energy(u: float, modulus: float, thickness: float, switch_width: float,
                  nodes: np.ndarray, weights: np.ndarray) -> float:
    """∫₀ᵘ p for 0 ≤ u ≤ ε by 6-point Gauss–Legendre: the integrand is a cubic times a log
    analytic for |v| < b ≫ ε, so this is round-off accurate."""
    total = 0.0
    for k in range(nodes.size):
        v = 0.5 * u * (nodes[k] + 1.0)
        total += weights[k] * (-modulus * smooth_step_scalar(v / switch_width)[0]
                               * math.log1p(-v / thickness))
    return 0.5 * u * total


@njit(cache=True, error_model="numpy")
def layer_scalar(u: float, law: np.ndarray, nodes: np.ndarray, weights: np.ndarray
                 ) -> tuple[float, float, float]:
    """p(u) [Pa], W(u) [J/m²] and H(u/ε) of the layer; law = (s, b, ε, u_limit, p_limit,
    k_limit, W offset) (`CartilageLayer.law`)."""
    s, b, eps, limit = law[0], law[1], law[2], law[3]
    limit_pressure, limit_stiffness, offset = law[4], law[5], law[6]
    clamped = min(u, limit)
    log = math.log1p(-clamped / b)
    beyond = max(u - limit, 0.0)
    switch = smooth_step_scalar(u / eps)[0]
    pressure = switch * (limit_stiffness * beyond - s * log)
    if u <= 0.0:
        energy = 0.0
    elif u < eps:
        energy = rising_energy(u, s, b, eps, nodes, weights)
    else:
        energy = s * ((b - clamped) * log + clamped) - offset \
            + beyond * (limit_pressure + 0.5 * limit_stiffness * beyond)
    return pressure, energy, switch


@njit(cache=True, error_model="numpy")
def layer_array(u: np.ndarray, law: np.ndarray, nodes: np.ndarray, weights: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    out = np.empty((3, u.size))
    for i in range(u.size):
        out[0, i], out[1, i], out[2, i] = layer_scalar(u[i], law, nodes, weights)
    return out[0], out[1], out[2]


@njit(cache=True, error_model="numpy")
def window_scalar(e0: float, e1: float, e2: float, scale0: float, scale1: float,
                  width: float) -> tuple[float, float, float]:
    """Socket window w of the unit direction (e0, e1, e2) and ∂w/∂ê (IS, PA rows);
    scale = r_g / socket radii (`HumeralHeadContact.fossa_window`)."""
    scaled0, scaled1 = e0 * scale0, e1 * scale1
    rho = math.sqrt(scaled0 * scaled0 + scaled1 * scaled1)
    window, slope = smooth_step_scalar((1.0 - rho) / width)
    if not e2 > 0.0:
        window = 0.0
    factor = -slope / (width * max(rho, 1.0 - width))
    return window, factor * scaled0 * scale0, factor * scaled1 * scale1


@njit(cache=True, error_model="numpy")
def window_array(directions: np.ndarray, scale: np.ndarray, width: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    n = directions.shape[1]
    window, gradient = np.empty(n), np.empty((2, n))
    for i in range(n):
        window[i], gradient[0, i], gradient[1, i] = window_scalar(
            directions[0, i], directions[1, i], directions[2, i], scale[0], scale[1], width)
    return window, gradient


@njit(cache=True, error_model="numpy")
def cap_rings(ring_cos: np.ndarray, ring_sin: np.ndarray, ring_count: np.ndarray,
              axis: np.ndarray, cos_half_angle: float) -> tuple[int, np.ndarray, np.ndarray]:
    """The head elements whose normal n satisfies n·axis > cos_half_angle (unit axis at polar
    angle α, azimuth φ₀), ring by ring (`HeadSurface`): only the rings within α ± the cap's
    half-angle, and on each, cos θ_k cos α + sin θ_k sin α cos(φ - φ₀) > κ bounds φ to one arc
    in closed form. Returns (first ring, lo, count): ring first + k holds the elements
    (lo[k] + j) mod m_k, j < count[k], of that ring. Cost O(rings + elements in the cap)."""
    rings = ring_count.size
    polar = math.acos(min(max(axis[2], -1.0), 1.0))
    half_angle = math.acos(min(max(cos_half_angle, -1.0), 1.0))
    first = max(0, int((polar - half_angle) * rings / math.pi))
    last = min(rings, math.ceil((polar + half_angle) * rings / math.pi) + 1)
    size = max(last - first, 0)
    lo, count = np.empty(size, np.intp), np.zeros(size, np.intp)
    pole = math.sin(polar) < 1e-12  # axis at a pole: whole rings or nothing
    cos_polar, sin_polar = math.cos(polar), math.sin(polar)
    phi0 = math.atan2(axis[1], axis[0])
    for k in range(size):
        ring = first + k
        m = ring_count[ring]
        if pole:
            bound = -2.0 if ring_cos[ring] * axis[2] > cos_half_angle else 2.0
        else:
            bound = (cos_half_angle - ring_cos[ring] * cos_polar) / (ring_sin[ring] * sin_polar)
        # half-width of the arc; beyond π (whole ring) or negative (none) where |bound| ≥ 1
        arc = 4.0 if bound <= -1.0 else (-1.0 if bound >= 1.0 else math.acos(bound))
        low = math.ceil(m * (phi0 - arc) / (2.0 * math.pi) - 0.5)  # φ_j = 2π (j + ½) / m_k
        high = math.floor(m * (phi0 + arc) / (2.0 * math.pi) - 0.5)
        lo[k] = low
        count[k] = min(max(high - low + 1, 0), m)
    return first, lo, count


@njit(cache=True, error_model="numpy")
def capsule_string(extension: float, stiffness: float, toe: float) -> tuple[float, float]:
    """Tension T [N] and energy V [J] of a capsule string at extension e = L - L₀ - slack [m]
    beyond its slack (`shoulder_mj.forward.capsule`): 0 for e ≤ 0; the toe k e²/(2t), V = k e³/(6t)
    for e < t; k (e - t/2), V = k (e²/2 - t e/2 + t²/6) beyond."""
    e = max(extension, 0.0)
    if e < toe:
        return stiffness * e * e / (2.0 * toe), stiffness * e**3 / (6.0 * toe)
    return stiffness * (e - 0.5 * toe), stiffness * (0.5 * e * e - 0.5 * toe * e + toe**2 / 6.0)


@njit(cache=True, error_model="numpy")
def capsule_sums(anchors: np.ndarray, rest_length: np.ndarray, stiffness: np.ndarray,
                 slack: float, toe: float, translation: np.ndarray, velocity: np.ndarray,
                 damping: float) -> np.ndarray:
    """The capsule strings pulling the head centre at `translation` [m], moving at `velocity`
    [m/s], towards their anchors (3, n) (glenoid frame): (force on the humerus (3) [N], energy
    [J], largest tension [N], taut strings, dissipation [W]). A taut string adds the viscous
    tension damping · min(e/toe, 1) · ė (ė its elongation rate), cut where it would push."""
    out = np.zeros(7)
    for j in range(rest_length.size):
        s0 = anchors[0, j] - translation[0]
        s1 = anchors[1, j] - translation[1]
        s2 = anchors[2, j] - translation[2]
        length = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
        extension = length - rest_length[j] - slack
        tension, energy = capsule_string(extension, stiffness[j], toe)
        if extension > 0.0 and damping > 0.0:
            rate = -(velocity[0] * s0 + velocity[1] * s1 + velocity[2] * s2) / length
            total = max(tension + damping * min(extension / toe, 1.0) * rate, 0.0)
            out[6] += (total - tension) * rate
            tension = total
        out[0] += s0 * tension / length
        out[1] += s1 * tension / length
        out[2] += s2 * tension / length
        out[3] += energy
        out[4] = max(out[4], tension)
        if extension > 0.0:
            out[5] += 1.0
    return out


@njit(cache=True, error_model="numpy")
def contact_sums(surface: tuple, rotation: np.ndarray, center: np.ndarray, velocity: np.ndarray,
                 omega: np.ndarray, constants: tuple, search: bool) -> tuple[np.ndarray, int]:
    """Sums over the head elements that can touch the socket (`HumeralHeadContact.evaluate` for
    the formulas), head centre at `center` from the glenoid-sphere centre. The elements
    searched are the smaller of two caps (axis in the humerus frame, cos of the half-angle)
    holding every element in contact (search False: every element) — the penetration cap |c + r_h n|
    > r_g ⇔ n·ĉ > (r_g² - d² - r_h²) / (2 d r_h), and the socket cap: a point within the socket cone
    (cos of its half-angle `cos_socket_cone`) at |x| ≥ r_g has n·e_LM ≥ (r_g cos β - c·e_LM) / r_h.
    Returns (values, status): status 0 no penetration, 1 penetration only outside the socket,
    2 contact; values = force (3), Σ a fᵀ (9, row-major), area, peak pressure, peak direction
    (3), load-weighted direction sum (3), total load, deepest window·u, elastic energy,
    dissipation, element count, elements searched, and with contact the glenoid-surface points
    (`on_glenoid`) of the centre of pressure (3) and of the peak pressure (3), and the moment
    about the head centre (3), the antisymmetric part of Σ a fᵀ.

    surface = (ring_cos, ring_sin, ring_count, ring_start, normals, areas) of the head
    (`HeadSurface`); constants = (head_radius, glenoid_radius, cos_socket_cone, damping, law,
    nodes, weights, scale, width, glenoid_center) (`HumeralHeadContact.kernel_constants`);
    rotation, center, velocity, omega: the humerus axes, the head centre from the
    glenoid-sphere centre [m], its velocity [m/s] and angular velocity [rad/s], glenoid frame."""
    ring_cos, ring_sin, ring_count, ring_start, normals, areas = surface
    head_radius, glenoid_radius, cos_socket_cone, damping, law, nodes, weights, scale, width, \
        glenoid_center = constants
    out = np.zeros(35)
    distance = math.sqrt(center[0] * center[0] + center[1] * center[1] + center[2] * center[2])
    if distance + head_radius <= glenoid_radius:
        return out, 0
    cos_penetration = (glenoid_radius**2 - distance**2 - head_radius**2) \
        / (2.0 * distance * head_radius)
    cos_socket = (glenoid_radius * cos_socket_cone - center[2]) / head_radius
    axis = np.empty(3)
    if not search:
        axis[0], axis[1], axis[2] = 0.0, 0.0, 1.0
        cos_half_angle = -2.0
    elif cos_socket > cos_penetration:  # e_LM in the humerus frame: row 2 of the rotation
        axis[0], axis[1], axis[2] = rotation[2, 0], rotation[2, 1], rotation[2, 2]
        cos_half_angle = cos_socket
    else:  # the centre's direction in the humerus frame
        for r in range(3):
            axis[r] = (rotation[0, r] * center[0] + rotation[1, r] * center[1]
                       + rotation[2, r] * center[2]) / distance
        cos_half_angle = cos_penetration
    first, lo, count = cap_rings(ring_cos, ring_sin, ring_count, axis, cos_half_angle)
    c0, c1, c2 = center[0], center[1], center[2]
    w0 = c1 * omega[2] - c2 * omega[1]  # c × ω
    w1 = c2 * omega[0] - c0 * omega[2]
    w2 = c0 * omega[1] - c1 * omega[0]
    r00, r01, r02 = rotation[0, 0], rotation[0, 1], rotation[0, 2]
    r10, r11, r12 = rotation[1, 0], rotation[1, 1], rotation[1, 2]
    r20, r21, r22 = rotation[2, 0], rotation[2, 1], rotation[2, 2]
    v0, v1, v2 = velocity[0], velocity[1], velocity[2]
    any_u, any_contact = False, False
    # bounds of the cheap test below, with a margin far beyond rounding: |p|² below this
    # means |p| < r_g; ρ² |p|² above beyond · |p|² means ρ > 1 (window_scalar)
    inside_square, beyond = glenoid_radius**2 * (1.0 - 1e-9), 1.0 + 1e-9
    scale0, scale1 = scale[0], scale[1]
    peak = -np.inf
    out[25] = count.sum()
    for k in range(count.size):
        m, start = ring_count[first + k], ring_start[first + k]
        j = lo[k] % m  # the ring's elements j, j + 1, ... wrapping at m
        for _ in range(count[k]):
            i = start + j
            j = j + 1 if j + 1 < m else 0
            n0, n1, n2 = normals[0, i], normals[1, i], normals[2, i]
            a0 = head_radius * (r00 * n0 + r01 * n1 + r02 * n2)  # arm: centre -> element
            a1 = head_radius * (r10 * n0 + r11 * n1 + r12 * n2)
            a2 = head_radius * (r20 * n0 + r21 * n1 + r22 * n2)
            p0, p1, p2 = a0 + c0, a1 + c1, a2 + c2  # from the glenoid-sphere centre
            square = p0 * p0 + p1 * p1 + p2 * p2
            inside = square < inside_square  # certainly u = 0
            if inside or (scale0 * p0) ** 2 + (scale1 * p1) ** 2 > beyond * square:
                # certainly no force (u = 0, or ρ > 1: window and its gradient 0): the
                # exact path's bookkeeping without its arithmetic
                if not (inside or any_u) and math.sqrt(square) > glenoid_radius:
                    any_u = True
                if peak < 0.0:
                    radius = math.sqrt(square)
                    peak = 0.0
                    out[14], out[15], out[16] = p0 / radius, p1 / radius, p2 / radius
                continue
            radius = math.sqrt(square)
            u = max(radius - glenoid_radius, 0.0)
            e0, e1, e2 = p0 / radius, p1 / radius, p2 / radius
            if u == 0.0:  # no penetration: nothing to add, but pressure 0 may be the peak
                if peak < 0.0:
                    peak = 0.0
                    out[14], out[15], out[16] = e0, e1, e2
                continue
            any_u = True
            window, g0, g1 = window_scalar(e0, e1, e2, scale[0], scale[1], width)
            if window == 0.0 and g0 == 0.0 and g1 == 0.0:  # beyond the socket: no force
                if peak < 0.0:
                    peak = 0.0
                    out[14], out[15], out[16] = e0, e1, e2
                continue
            area = areas[i]
            elastic, energy, switch = layer_scalar(u, law, nodes, weights)
            rate = (v0 * p0 + v1 * p1 + v2 * p2 + w0 * a0 + w1 * a1 + w2 * a2) / radius
            viscous = damping * switch * rate
            pressure = window * (elastic + viscous)
            radial = g0 * e0 + g1 * e1
            rim = area * energy / radius
            normal = rim * radial - area * pressure
            f0 = normal * e0 - rim * g0
            f1 = normal * e1 - rim * g1
            f2 = normal * e2
            out[0] += f0
            out[1] += f1
            out[2] += f2
            out[3] += a0 * f0
            out[4] += a0 * f1
            out[5] += a0 * f2
            out[6] += a1 * f0
            out[7] += a1 * f1
            out[8] += a1 * f2
            out[9] += a2 * f0
            out[10] += a2 * f1
            out[11] += a2 * f2
            load = area * max(pressure, 0.0)
            weight = area * window
            out[12] += weight
            if pressure > peak:
                peak = pressure
                out[14], out[15], out[16] = e0, e1, e2
            out[17] += e0 * load
            out[18] += e1 * load
            out[19] += e2 * load
            out[20] += load
            out[21] = max(out[21], window * u)
            out[22] += weight * energy
            out[23] += weight * viscous * rate
            if window * u != 0.0:
                out[24] += 1.0
                any_contact = True
    out[13] = peak
    if not any_contact:
        return out, (1 if any_u else 0)
    on_glenoid(out[14:17], glenoid_center, glenoid_radius, out[29:32])
    if out[20] > 0.0:
        on_glenoid(out[17:20], glenoid_center, glenoid_radius, out[26:29])
    else:
        out[26:29] = out[29:32]
    out[32] = out[8] - out[10]  # af[1, 2] - af[2, 1], af = Σ a fᵀ
    out[33] = out[9] - out[5]
    out[34] = out[4] - out[6]
    return out, 2


@njit(cache=True, error_model="numpy")
def on_glenoid(direction: np.ndarray, glenoid_center: np.ndarray, glenoid_radius: float,
               point: np.ndarray) -> None:
    """Into `point`: the glenoid-surface point in `direction` from the glenoid-sphere centre."""
    norm = math.sqrt(direction[0] ** 2 + direction[1] ** 2 + direction[2] ** 2)
    for r in range(3):
        point[r] = glenoid_center[r] + glenoid_radius * direction[r] / norm
