"""Glenohumeral capsule and ligaments as elastic strings on the head centre (docs/contact.md,
"Passive stabilisers"; a deviation from SPEC §6, whose cartilage covers the whole glenoid
sphere and needs no capsule).

`strings` strings run from anchors evenly spread around the glenoid socket's rim (the labrum's
outer edge, on the glenoid sphere) to the humeral head centre: each stands for the capsule
sector between the rim and the humeral neck, so together they restrain the head's translation
in every direction (superior strings hold the hanging arm, as the superior glenohumeral and
coracohumeral ligaments do; inferior ones catch the head in elevation, as the inferior
glenohumeral ligament does). A string of rest length L₀ (anchor to the reference head centre)
is slack up to L₀ + slack, then rises through a C¹ quadratic toe of length `toe` to its linear
stiffness k = E A / L₀: tension T(e) = k e²/(2 t) for 0 ≤ e ≤ t, k (e - t/2) beyond, with
e = L - L₀ - slack, from the potential V(e) = k e³/(6 t), resp. k (e²/2 - t e/2 + t²/6), so the
elastic part of the capsule is exactly conservative. A = thickness × rim arc per string. Each
taut string is also viscous (Kelvin–Voigt; ligaments are viscoelastic): a tension c w ė along
it, ė the string's elongation rate and w = min(e / toe, 1), so that it engages continuously with
the string, cut where the string would push (total tension ≥ 0); its power is never positive
(`CapsuleResult.dissipation`).

Sources: E = 5.5 MPa / 0.11 = 50 MPa and thickness 2.79 mm from Bigliani et al. (1992, J Orthop
Res 10:187, inferior glenohumeral ligament: stress at failure 5.5 MPa, midsubstance strain at
failure 11 %, superior band 2.79 mm thick), i.e. the secant modulus to failure; slack 1 mm: the
head moves about 2.5 mm superior–inferior over functional positions in vivo (Massimini et al.
2012, dual fluoroscopy), within which the capsule is lax; toe 0.5 mm and 16 strings are our
choices (sensitivity: benchmarks/README_passive.md). Damping c = 2 √(k m) = 360 N s/m with
m = 0.83 kg, the effective mass the head moves with in the muscle-driven scenario
(docs/contact.md): one taut string critically damps the head, the rule the cartilage damping
follows (the arm's contact mode near-critically damped, docs/contact.md). No published viscous
constant of the GH capsule at these rates was found, so the value is our choice: without it the
head's sliding on the posterior labrum against the anterior strings grows into a 40 Hz
oscillation with the tracking controller on issue 11's glenoid and the abduction is lost at
2.6 s; at 0.1 of it the oscillation persists (PA range 5 mm, contact force peaks 1070 N; at
0.5 it did before issue 11's muscle changes); 0.5 and 2 times it change the HHT ranges by < 4 %
(benchmarks/README_passive.md). The strings act on
the head centre only: the capsule's tightening with rotation (winding at the range ends of
axial rotation and elevation) is not modelled.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shoulder_mj.forward.contact_kernel import capsule_sums
from shoulder_mj.errors import InvalidParameterError


@dataclass(frozen=True)
class CapsuleParameters:
    """Capsule strings (module docstring): modulus E [Pa], thickness [m], slack [m] (string
    elongation before it engages), toe [m] (length of the quadratic toe), strings (count),
    damping c [N s/m] of each taut string (0: elastic only)."""

    modulus: float = 50e6
    thickness: float = 2.79e-3
    slack: float = 1.0e-3
    toe: float = 0.5e-3
    strings: int = 16
    damping: float = 360.0

    def __post_init__(self):
        if not (np.isfinite(self.damping) and self.damping >= 0):
            raise InvalidParameterError(f"CapsuleParameters.damping must be >= 0 [N s/m], "
                                        f"got {self.damping!r}")
        for name in ("modulus", "thickness", "toe"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise InvalidParameterError(f"CapsuleParameters.{name} must be positive, "
                                            f"got {value!r}")
        if not (np.isfinite(self.slack) and self.slack >= 0):
            raise InvalidParameterError(f"CapsuleParameters.slack must be >= 0 [m], "
                                        f"got {self.slack!r}")
        if isinstance(self.strings, bool) or not (isinstance(self.strings, (int, np.integer))
                                                  and self.strings >= 3):
            raise InvalidParameterError(f"CapsuleParameters.strings must be an integer >= 3, "
                                        f"got {self.strings!r}")


@dataclass(frozen=True)
class CapsuleResult:
    """Capsule state: force [N] on the humerus at the head centre (glenoid frame), stored
    energy [J], largest string tension [N] (elastic and viscous), the number of taut strings
    and the power taken by the strings' damping [W] (≥ 0)."""

    force: np.ndarray
    energy: float
    max_tension: float
    taut: int
    dissipation: float = 0.0


class Capsule:
    """The capsule strings of one glenoid (module docstring), in the glenoid frame (origin at
    the reference head centre)."""

    def __init__(self, parameters: CapsuleParameters, rim_radii: np.ndarray,
                 glenoid_center: np.ndarray, glenoid_radius: float):
        """rim_radii (a_IS, a_PA) [m]: the socket rim ellipse in the glenoid plane; the anchors
        lie on the glenoid sphere (centre glenoid_center, radius glenoid_radius [m]) above it."""
        self.parameters = parameters
        angle = 2.0 * np.pi * np.arange(parameters.strings) / parameters.strings
        in_plane = np.array([rim_radii[0] * np.cos(angle), rim_radii[1] * np.sin(angle)])
        depth = np.sqrt(glenoid_radius**2 - np.sum(in_plane**2, axis=0))
        self.anchors = np.vstack([in_plane, glenoid_center[2] + depth])  # (3, n)
        self.rest_length = np.linalg.norm(self.anchors, axis=0)
        # rim arc per string: the ellipse perimeter (Ramanujan) shared evenly
        a, b = rim_radii
        h = ((a - b) / (a + b)) ** 2
        perimeter = np.pi * (a + b) * (1.0 + 3.0 * h / (10.0 + np.sqrt(4.0 - 3.0 * h)))
        area = parameters.thickness * perimeter / parameters.strings
        self.stiffness = parameters.modulus * area / self.rest_length  # k = E A / L₀ [N/m]

    def evaluate(self, translation: np.ndarray,
                 velocity: np.ndarray | None = None) -> CapsuleResult:
        """Force, energy and tensions at head-centre translation [m] and velocity [m/s] (glenoid
        frame; None: at rest, elastic only); the string law is `contact_kernel.capsule_string`
        (module docstring)."""
        p = self.parameters
        values = capsule_sums(self.anchors, self.rest_length, self.stiffness, p.slack, p.toe,
                              np.ascontiguousarray(translation, dtype=float),
                              _AT_REST if velocity is None
                              else np.ascontiguousarray(velocity, dtype=float), p.damping)
        return CapsuleResult(force=values[:3], energy=float(values[3]),
                             max_tension=float(values[4]), taut=int(values[5]),
                             dissipation=float(values[6]))


_AT_REST = np.zeros(3)
