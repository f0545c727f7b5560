"""GH, TS and AI from skin markers without scapula tracking (SPEC §4, thesis Eq 4.3–4.5).

GH belongs to the scapula and to the humerus, at fixed distances from AC and AA and from EM and
EL (the subject's distances: the model's at the reference posture). So GH lies on the circle
of points at those distances from AC and AA (the scapula circle, axis AC–AA: rotation β of
Eq 4.4) and on the circle at those distances from EM and EL (the humerus circle, axis EM–EL:
rotation α). Skin artefact splits the circles; Eq 4.5 closes the gap by shifting the epicondyle
axis by µ, |µ| ≤ C = 3 cm. For a translation µ the smallest shift that makes the circles meet
is the vector between their closest points, so GH is the scapula circle's point closest to the
humerus circle; when the gap exceeds C, GH is the midpoint of the two estimates left apart.
TS and AI then follow from the scapula frame built on AC, AA and GH (reference local
coordinates).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shoulder_mj.errors import InvalidParameterError
from shoulder_mj.kinematics.scaling import distance_factors
from shoulder_mj.model.definition import ShoulderModel

SHIFT_BOUND = 0.03
"""C of Eq 4.5 [m]: the largest epicondyle shift (thesis, after its ref. [168])."""

RAB_2002_OFFSET = 0.17
"""Rab, Petuskey & Bagley 2002 (Gait Posture 15:113–119): GH lies below the acromion marker
by 17 % of the distance between the two acromia, along the trunk's vertical axis."""

ON_AXIS = 1e-6
"""[m] GH closer than this to the AC–AA line leaves ``scapula_frame``'s y undefined."""

_GRID = 720  # samples of the scapula circle searched for local minima of the gap
_GOLDEN_STEPS = 60


@dataclass(frozen=True)
class SubjectGeometry:
    """The subject's constant distances [m] (SPEC §4), from the model at the reference posture:
    GH from AC, AA, EM, EL; TS and AI in the frame built on AC, AA, GH (``scapula_frame``)."""

    gh_from_ac: float
    gh_from_aa: float
    gh_from_em: float
    gh_from_el: float
    ts_in_frame: np.ndarray
    ai_in_frame: np.ndarray

    @classmethod
    def from_model(cls, model: ShoulderModel) -> SubjectGeometry:
        lm = model.landmarks
        frame = scapula_frame(lm["AC"], lm["AA"], lm["GH"])

        def distance(code: str) -> float:
            return float(np.linalg.norm(lm["GH"] - lm[code]))

        return cls(distance("AC"), distance("AA"), distance("EM"), distance("EL"),
                   frame.T @ (lm["TS"] - lm["AC"]), frame.T @ (lm["AI"] - lm["AC"]))


@dataclass(frozen=True, eq=False)
class Circle:
    """Circles in 3-D: centre (n, 3), unit normal (n, 3), radius (n,) [m]."""

    center: np.ndarray
    normal: np.ndarray
    radius: np.ndarray

    def points(self, angle: np.ndarray) -> np.ndarray:
        """Points at ``angle`` (n, k) [rad] from a reference direction → (n, k, 3)."""
        u = np.cross(self.normal, _least_aligned_axis(self.normal))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        v = np.cross(self.normal, u)
        return self.center[:, None] + self.radius[:, None, None] * (
            np.cos(angle)[..., None] * u[:, None] + np.sin(angle)[..., None] * v[:, None])

    def closest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distance from ``points`` (n, k, 3) to each frame's circle and the closest circle
        points: ((n, k), (n, k, 3))."""
        offset = points - self.center[:, None]
        height = np.einsum("nkj,nj->nk", offset, self.normal)
        radial = offset - height[..., None] * self.normal[:, None]
        length = np.linalg.norm(radial, axis=-1)
        direction = radial / np.where(length > 0, length, 1.0)[..., None]
        nearest = self.center[:, None] + self.radius[:, None, None] * direction
        return np.sqrt(height**2 + (length - self.radius[:, None]) ** 2), nearest


def sphere_intersection(center_a: np.ndarray, center_b: np.ndarray, radius_a: float,
                        radius_b: float) -> Circle:
    """The circle of points at ``radius_a`` from ``center_a`` and ``radius_b`` from
    ``center_b`` (n, 3). Spheres that do not meet (artefact) give the circle of radius 0 at the
    point of the axis where they come closest."""
    axis = center_b - center_a
    distance = np.linalg.norm(axis, axis=1)
    normal = axis / distance[:, None]
    along = (distance**2 + radius_a**2 - radius_b**2) / (2 * distance)
    radius = np.sqrt(np.maximum(radius_a**2 - along**2, 0.0))
    return Circle(center_a + along[:, None] * normal, normal, radius)


@dataclass(frozen=True, eq=False)
class GHEstimate:
    """Per frame (n): GH, TS, AI (n, 3) [m]; the scapula and humerus estimates of GH (n, 3);
    the epicondyle shift µ (n, 3) [m]; the gap between the circles before the shift (n,) [m];
    ``bound_active``: frames where |µ| reached C and the two estimates stay apart."""

    gh: np.ndarray
    ts: np.ndarray
    ai: np.ndarray
    scapula_estimate: np.ndarray
    humerus_estimate: np.ndarray
    shift: np.ndarray
    gap: np.ndarray
    bound_active: np.ndarray

    def summary(self) -> str:
        """One line for the `ik` report."""
        return (f"GH estimated frame by frame (Eq 4.3-4.5): circle gap mean "
                f"{1e3 * self.gap.mean():.1f} mm, max {1e3 * self.gap.max():.1f} mm; epicondyle "
                f"shift |µ| mean {1e3 * np.linalg.norm(self.shift, axis=1).mean():.1f} mm, at "
                f"its bound C in {int(self.bound_active.sum())} of {self.gap.size} frames")


def estimate_gh(ac: np.ndarray, aa: np.ndarray, em: np.ndarray, el: np.ndarray,
                geometry: SubjectGeometry, *, shift_bound: float = SHIFT_BOUND,
                first_guess: np.ndarray | None = None) -> GHEstimate:
    """GH, TS, AI from AC, AA, EM, EL trajectories (n, 3) [m], any common frame (Eq 4.3–4.5).

    Of the gap's local minima along the scapula circle, the one nearest the previous frame's
    GH is kept (frame 0: nearest ``first_guess``, else the deepest), so the estimate does not
    jump between the two places where the circles come close.
    """
    ac, aa, em, el = (np.atleast_2d(np.asarray(p, dtype=float)) for p in (ac, aa, em, el))
    if not ac.shape == aa.shape == em.shape == el.shape or ac.shape[1] != 3:
        raise InvalidParameterError(f"AC, AA, EM, EL must be (n_frames, 3) arrays of equal "
                                    f"shape, got {ac.shape}, {aa.shape}, {em.shape}, {el.shape}")
    if not np.all(np.isfinite(np.stack([ac, aa, em, el]))):
        raise InvalidParameterError("AC, AA, EM, EL contain NaN: fill the marker gaps first")
    if not shift_bound >= 0:
        raise InvalidParameterError(f"shift bound must be >= 0, got {shift_bound} m")
    scapula = sphere_intersection(ac, aa, geometry.gh_from_ac, geometry.gh_from_aa)
    humerus = sphere_intersection(em, el, geometry.gh_from_em, geometry.gh_from_el)
    angles = _gap_minima(scapula, humerus)  # (n, k) candidate angles, NaN-padded
    on_scapula = scapula.points(np.nan_to_num(angles))
    gap, on_humerus = humerus.closest(on_scapula)
    gap = np.where(np.isnan(angles), np.inf, gap)
    choice = _follow(on_scapula, gap, first_guess)
    rows = np.arange(ac.shape[0])
    scapula_gh, humerus_gh = on_scapula[rows, choice], on_humerus[rows, choice]
    gap = gap[rows, choice]
    scale = np.minimum(1.0, shift_bound / np.where(gap > 0, gap, 1.0))
    shift = (scapula_gh - humerus_gh) * scale[:, None]
    gh = 0.5 * (scapula_gh + humerus_gh + shift)
    ts, ai = scapula_landmarks(ac, aa, gh, geometry)
    return GHEstimate(gh, ts, ai, scapula_gh, humerus_gh + shift, shift, gap, gap > shift_bound)


def scapula_frame(ac: np.ndarray, aa: np.ndarray, gh: np.ndarray) -> np.ndarray:
    """Rotation(s) (…, 3, 3) of the frame on AC, AA, GH: x along AC→AA, y toward GH in their
    plane, z = x × y. Frames (n, 3) whose GH lies on the AC–AA line (within ``ON_AXIS``: the
    AC and AA spheres of ``estimate_gh`` did not meet, an artefact) leave the turn about that
    line undefined; they take y from the nearest frame in time where it is defined."""
    x = aa - ac
    x = x / np.linalg.norm(x, axis=-1, keepdims=True)
    y = gh - ac
    y = y - np.sum(y * x, axis=-1, keepdims=True) * x
    length = np.linalg.norm(y, axis=-1)
    defined = length > ON_AXIS
    if not np.all(defined):
        if y.ndim == 1 or not np.any(defined):
            raise InvalidParameterError(
                "GH lies on the AC-AA line in every frame: the scapula's turn about it, and "
                "so TS and AI, are undefined")
        known = np.flatnonzero(defined)
        later = np.minimum(np.searchsorted(known, np.arange(y.shape[0])), known.size - 1)
        earlier = np.maximum(later - 1, 0)
        closer = np.where(np.abs(known[earlier] - np.arange(y.shape[0]))
                          <= np.abs(known[later] - np.arange(y.shape[0])), earlier, later)
        borrowed = y[known[closer]]
        borrowed = borrowed - np.sum(borrowed * x, axis=-1, keepdims=True) * x
        y = np.where(defined[:, None], y, borrowed)
        length = np.linalg.norm(y, axis=-1)
    y = y / length[..., None]
    return np.stack([x, y, np.cross(x, y)], axis=-1)


def scapula_landmarks(ac: np.ndarray, aa: np.ndarray, gh: np.ndarray,
                      geometry: SubjectGeometry) -> tuple[np.ndarray, np.ndarray]:
    """TS and AI (n, 3) from AC, AA, GH through their reference local coordinates (SPEC §4)."""
    frame = scapula_frame(ac, aa, gh)
    return ac + frame @ geometry.ts_in_frame, ac + frame @ geometry.ai_in_frame


def predict_gh_rab(ac: np.ndarray, aa: np.ndarray, ij: np.ndarray, c7: np.ndarray,
                   px: np.ndarray, t8: np.ndarray, shoulder_width: float) -> np.ndarray:
    """Predictive GH without scapula tracking (the comparison method of scenario 1): Rab et al.
    2002, GH = acromion - 0.17 · shoulder width · trunk vertical. Acromion marker: midpoint of
    AC and AA; trunk vertical: ISB thorax Y axis, from the midpoint of PX and T8 to the midpoint
    of IJ and C7 (Wu et al. 2005); shoulder width [m]: the subject's AA–AA distance."""
    vertical = (ij + c7) / 2 - (px + t8) / 2
    vertical = vertical / np.linalg.norm(vertical, axis=-1, keepdims=True)
    return (ac + aa) / 2 - RAB_2002_OFFSET * shoulder_width * vertical


def scapula_point(aa: np.ndarray, ts: np.ndarray, ai: np.ndarray, model: ShoulderModel
                  ) -> np.ndarray:
    """The model's GH on the measured scapula (n, 3) [m]: the model's AA, TS, AI, GH scaled
    along the thorax axes to the trial's median AA–TS, AA–AI, TS–AI distances
    (``scaling.distance_factors``, the rule that scales a segment from its markers), then GH
    in the frame on TS, AA, AI (``scapula_frame``) carried onto the measured ones. A model
    scaled to these distances by that rule keeps its GH; one fitted for the ribcage (the
    subject fit's free scapula factors) has its GH put back on the scapula the markers show
    (benchmarks/README_kinematics.md, issue 28)."""
    lm = model.landmarks
    pairs = (("AA", "TS"), ("AA", "AI"), ("TS", "AI"))
    measured = {"AA": aa, "TS": ts, "AI": ai}
    factors, _ = distance_factors(
        np.array([np.median(np.linalg.norm(measured[a] - measured[b], axis=1))
                  for a, b in pairs]), np.array([lm[a] - lm[b] for a, b in pairs]))
    scaled = {code: factors * lm[code] for code in ("AA", "TS", "AI", "GH")}
    in_scapula = scapula_frame(scaled["TS"], scaled["AA"], scaled["AI"]).T @ (
        scaled["GH"] - scaled["TS"])
    return ts + scapula_frame(ts, aa, ai) @ in_scapula


def estimate_gh_tracked_scapula(aa: np.ndarray, ts: np.ndarray, ai: np.ndarray, em: np.ndarray,
                                el: np.ndarray, model: ShoulderModel,
                                humerus_distances: tuple[float, float] | None = None
                                ) -> np.ndarray:
    """GH (n, 3) [m] when the scapula is tracked (AA, TS, AI) and the humerus only by EM and EL
    (n, 3), any common frame: Eq 4.3–4.5 with the scapula circle replaced by the scapula's
    point (``scapula_point``: the model's GH on its scapula scaled to the measured TS, AA, AI
    distances, in the frame on them). GH is the point of the humerus circle closest to that
    point; the circle's GH–EM and GH–EL distances [m] are
    ``humerus_distances``, by default the trial's mean distances from EM and EL to the
    scapula's point (the subject's humerus, which the model's scaling may not know)."""
    aa, ts, ai, em, el = (np.atleast_2d(np.asarray(p, dtype=float)) for p in (aa, ts, ai, em, el))
    if not aa.shape == ts.shape == ai.shape == em.shape == el.shape or aa.shape[1] != 3:
        raise InvalidParameterError(f"AA, TS, AI, EM, EL must be (n_frames, 3) arrays of equal "
                                    f"shape, got {aa.shape}, {ts.shape}, {ai.shape}, {em.shape}, "
                                    f"{el.shape}")
    if not np.all(np.isfinite(np.stack([aa, ts, ai, em, el]))):
        raise InvalidParameterError("AA, TS, AI, EM, EL contain NaN: fill the marker gaps first")
    on_scapula = scapula_point(aa, ts, ai, model)
    if humerus_distances is None:
        humerus_distances = _mean_distances(on_scapula, em, el)
    elif not all(np.isfinite(d) and d > 0 for d in humerus_distances):
        raise InvalidParameterError(f"GH-EM, GH-EL distances must be positive, got "
                                    f"{humerus_distances} m")
    humerus = sphere_intersection(em, el, *humerus_distances)
    return humerus.closest(on_scapula[:, None])[1][:, 0]


def trial_humerus_distances(aa: np.ndarray, ts: np.ndarray, ai: np.ndarray, em: np.ndarray,
                            el: np.ndarray, model: ShoulderModel) -> tuple[float, float]:
    """The GH-EM, GH-EL distances [m] ``estimate_gh_tracked_scapula`` takes by default: the
    trial's mean distances from EM and EL (n, 3) to the scapula's point."""
    return _mean_distances(scapula_point(*(np.atleast_2d(np.asarray(p, dtype=float))
                                           for p in (aa, ts, ai)), model), em, el)


def _mean_distances(point: np.ndarray, em: np.ndarray, el: np.ndarray) -> tuple[float, float]:
    return tuple(float(np.mean(np.linalg.norm(np.atleast_2d(p) - point, axis=1)))
                 for p in (em, el))


def sphere_fit(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Functional centre: the one point (3,) [m] about which every marker of ``points``
    (n, k, 3) moves on a sphere, and the radii (k,) [m]; algebraic least squares
    (|p|² = 2 p·c + r² − |c|², linear in c and r² − |c|² per marker)."""
    points = np.asarray(points, dtype=float)
    n, k, _ = points.shape
    rows = np.zeros((n * k, 3 + k))
    rows[:, :3] = 2 * points.reshape(-1, 3)
    rows[np.arange(n * k), 3 + np.tile(np.arange(k), n)] = 1.0
    solution, *_ = np.linalg.lstsq(rows, np.sum(points**2, axis=2).ravel(), rcond=None)
    centre = solution[:3]
    return centre, np.sqrt(np.maximum(solution[3:] + centre @ centre, 0.0))


def soft_tissue_artefact(time: np.ndarray, n_markers: int, rng: np.random.Generator, *,
                         amplitude: tuple[float, float] = (0.01, 0.03),
                         frequency: tuple[float, float] = (0.0, 4.0)) -> np.ndarray:
    """Scenario 1's artefact (SPEC §4): a·sin(2π f t + φ) per marker and axis, (n, n_markers, 3)
    [m], with a uniform in ``amplitude`` [m], f uniform in ``frequency`` [Hz] (the thesis's
    "ω < 4 Hz": (0, 4); equal bounds give one frequency) and φ uniform in [0, 2π)."""
    shape = (n_markers, 3)
    a = rng.uniform(*amplitude, shape)
    f = rng.uniform(*frequency, shape)
    phase = rng.uniform(0.0, 2 * np.pi, shape)
    t = np.asarray(time, dtype=float)[:, None, None]
    return a * np.sin(2 * np.pi * f * t + phase)


def estimation_errors(truth: np.ndarray, estimate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance |GH_true - GH_est| (n,) [m] and NRMSE_k = 1 - |GH_true,k - GH_est,k| /
    |GH_true,k - mean(GH_true)| (n,) (thesis Eq 4.7: 1 is perfect, unbounded below)."""
    distance = np.linalg.norm(truth - estimate, axis=1)
    spread = np.linalg.norm(truth - truth.mean(axis=0), axis=1)
    return distance, 1.0 - distance / spread


def _gap_minima(scapula: Circle, humerus: Circle) -> np.ndarray:
    """Angles (n, k) of the local minima of the distance from the scapula circle to the
    humerus circle, refined by golden-section search; NaN where a frame has fewer minima."""
    grid = np.linspace(0.0, 2 * np.pi, _GRID, endpoint=False)
    n = scapula.center.shape[0]
    gap = humerus.closest(scapula.points(np.broadcast_to(grid, (n, _GRID))))[0]
    is_min = (gap <= np.roll(gap, 1, axis=1)) & (gap < np.roll(gap, -1, axis=1))
    is_min[~is_min.any(axis=1), 0] = True  # a circle shrunk to a point: the gap is constant
    counts = is_min.sum(axis=1)
    k = max(int(counts.max()), 1)
    order = np.argsort(~is_min, axis=1, kind="stable")[:, :k]  # minima first, grid order
    valid = np.arange(k)[None, :] < counts[:, None]
    step = grid[1]
    lo, hi = grid[order] - step, grid[order] + step
    golden = (np.sqrt(5) - 1) / 2

    def f(angle: np.ndarray) -> np.ndarray:
        return humerus.closest(scapula.points(angle))[0]

    for _ in range(_GOLDEN_STEPS):
        a, b = hi - golden * (hi - lo), lo + golden * (hi - lo)
        left = f(a) < f(b)
        hi, lo = np.where(left, b, hi), np.where(left, lo, a)
    return np.where(valid, (lo + hi) / 2, np.nan)


def _follow(candidates: np.ndarray, gap: np.ndarray, first_guess: np.ndarray | None
            ) -> np.ndarray:
    """Index of the chosen candidate per frame: nearest the previous choice (continuity)."""
    choice = np.empty(candidates.shape[0], dtype=int)
    previous = None if first_guess is None else np.asarray(first_guess, dtype=float)
    for i in range(candidates.shape[0]):
        finite = np.isfinite(gap[i])
        if previous is None:
            choice[i] = int(np.argmin(gap[i]))
        else:
            distance = np.linalg.norm(candidates[i] - previous, axis=1)
            choice[i] = int(np.argmin(np.where(finite, distance, np.inf)))
        previous = candidates[i, choice[i]]
    return choice


def _least_aligned_axis(normal: np.ndarray) -> np.ndarray:
    """Per row, the coordinate axis least aligned with ``normal`` (a safe cross-product
    partner)."""
    return np.eye(3)[np.argmin(np.abs(normal), axis=1)]
