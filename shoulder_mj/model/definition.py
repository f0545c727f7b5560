"""Typed model objects, loaded and validated from the model data file (SPEC §1, DESIGN.md).

Everything in the data file is in the thorax frame at the reference posture (all coordinates
zero): x lateral (subject's right), y anterior, z up, origin IJ, metres and kilograms. This module
builds the body frames from the landmarks (SPEC §1, Eq 2.1–2.2) and expresses the rest in them.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from pathlib import Path

import numpy as np

from shoulder_mj.errors import ModelDataError
from shoulder_mj.io.textfiles import read_toml, toml_number
from shoulder_mj.names import COORDINATES, GLENOID_LANDMARKS, LANDMARKS, MUSCLE_GROUPS
from shoulder_mj.model.passive import JointStop

BODIES: tuple[str, ...] = ("thorax", "clavicle", "scapula", "humerus", "ulna", "radius")
PARENT: dict[str, str] = {"clavicle": "thorax", "scapula": "clavicle", "humerus": "scapula",
                          "ulna": "humerus", "radius": "ulna"}
MAX_STRINGS = 20
GENERIC_MODEL_FILE = "generic_model.toml"


@dataclass(frozen=True)
class Frame:
    """A body frame at the reference posture: origin [m] and rotation (columns = axes) in thorax."""

    origin: np.ndarray
    rotation: np.ndarray

    def to_local(self, point_in_thorax: np.ndarray) -> np.ndarray:
        return self.rotation.T @ (np.asarray(point_in_thorax) - self.origin)


@dataclass(frozen=True)
class Segment:
    """Inertial parameters: mass [kg], centre of mass and inertia about it, thorax axes."""

    name: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray  # 3x3 [kg m²]
    source: str


@dataclass(frozen=True)
class Coordinate:
    """A hinge about `axis` in its body's frame; range [rad] (SPEC §1)."""

    name: str
    body: str
    axis: np.ndarray
    range: tuple[float, float]
    positive: str


@dataclass(frozen=True)
class Ellipsoid:
    """(p - center)ᵀ diag(1/semi_axes²) (p - center) = 1, thorax frame (SPEC §1, Eq 2.10)."""

    center: np.ndarray
    semi_axes: np.ndarray

    def level(self, point: np.ndarray) -> np.ndarray:
        """Φ(p) = (p - c)ᵀ E (p - c) - 1 for one point (3,) or many (..., 3)."""
        return np.sum(((np.asarray(point) - self.center) / self.semi_axes) ** 2, axis=-1) - 1.0

    def dilated(self, delta: float) -> Ellipsoid:
        return Ellipsoid(self.center.copy(), self.semi_axes + delta)


def dilation_through(base: Ellipsoid, point: np.ndarray) -> float:
    """δ such that the base ellipsoid with semi-axes e + δ passes through `point` (SPEC §3,
    Eq 2.14): the root of f(δ) = Σ (d_k / (e_k + δ))² - 1 with every e_k + δ > 0, where f is
    decreasing and convex. It lies in [max |d_k| - e_k, |d| - min e] (f >= 0 at the left end,
    <= 0 at the right), so Newton steps from the left end rise to it monotonically."""
    d = np.abs(np.asarray(point, dtype=float) - base.center)
    e = np.asarray(base.semi_axes, dtype=float)
    if not np.any(d > 0):
        raise ModelDataError(f"ribcage dilation through {point}: the point is the ellipsoid's "
                             "centre")
    delta = float(np.max(d - e))
    for _ in range(100):
        s = e + delta
        f = float(np.sum((d / s) ** 2)) - 1.0
        step = f / float(np.sum(2 * d**2 / s**3))
        delta += step
        if step <= 1e-15 * max(1.0, abs(delta)):
            return delta
    raise ModelDataError(f"ribcage dilation through {point}: Newton steps did not settle")


@dataclass(frozen=True)
class Glenoid:
    """Glenoid geometry (SPEC §1, §2, §6): fossa ellipse, spheres, stability cone apex GH."""

    center: np.ndarray  # GC
    inferior: np.ndarray
    superior: np.ndarray
    posterior: np.ndarray
    anterior: np.ndarray
    notch: np.ndarray  # SN
    humeral_head_radius: float
    glenoid_radius: float
    radius_inferior_superior: float
    radius_posterior_anterior: float

    @property
    def axes(self) -> np.ndarray:
        """Glenoid frame axes (columns): inferior→superior, posterior→anterior, lateral→medial."""
        e_is = self.superior - self.inferior
        e_is /= np.linalg.norm(e_is)
        e_pa = self.anterior - self.posterior
        e_pa -= e_is * (e_pa @ e_is)
        e_pa /= np.linalg.norm(e_pa)
        return np.column_stack([e_is, e_pa, np.cross(e_is, e_pa)])


@dataclass(frozen=True)
class Obstacle:
    """A wrapping obstacle MuJoCo can wrap: sphere or cylinder (axis, half_length)."""

    name: str
    kind: str
    body: str
    center: np.ndarray
    radius: float
    axis: np.ndarray | None = None
    half_length: float = 0.0


@dataclass(frozen=True)
class PathItem:
    """A via point (`point` on `body`) or a wrap over `obstacle` (with optional sidesite)."""

    kind: str  # "site" or "wrap"
    body: str | None = None
    point: np.ndarray | None = None
    obstacle: str | None = None
    sidesite: np.ndarray | None = None


@dataclass(frozen=True)
class Region:
    """An attachment area: a polyline on `body` over which the strings are spread."""

    body: str
    points: np.ndarray  # (n, 3)

    def sample(self, n_strings: int) -> np.ndarray:
        """n points evenly along the polyline, at arc-length fractions (k - ½)/n."""
        seg = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        total = seg.sum()
        fractions = (np.arange(n_strings) + 0.5) / n_strings
        if total == 0.0:
            return np.repeat(self.points[:1], n_strings, axis=0)
        s = np.concatenate([[0.0], np.cumsum(seg)]) / total
        return np.column_stack([np.interp(fractions, s, self.points[:, i]) for i in range(3)])


@dataclass(frozen=True)
class MuscleGroup:
    """Musculotendon parameters (SI: N, m, rad, m/s) and geometry of one group (SPEC §1, §2)."""

    name: str
    pcsa_cm2: float
    max_isometric_force: float  # K · PCSA [N]
    optimal_fiber_length: float
    tendon_slack_length: float
    pennation_at_optimal: float
    max_contraction_velocity: float  # [m/s]
    strings: int
    origin: Region
    insertion: Region
    path: tuple[PathItem, ...]
    parameter_source: str
    geometry_source: str

    def rest_path_length(self) -> float:
        """Polyline origin → via points → insertion through the regions' midpoints [m], wraps
        ignored: the musculotendon length at the reference posture used for 'rest' slack lengths
        and length scaling."""
        return _polyline_length(self.origin, self.path, self.insertion)


def _polyline_length(origin: Region, path: tuple[PathItem, ...], insertion: Region) -> float:
    points = [origin.sample(1)[0]] + [p.point for p in path if p.kind == "site"] \
        + [insertion.sample(1)[0]]
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))


@dataclass(frozen=True)
class ShoulderModel:
    """The whole model, as loaded from one data file."""

    source: str
    subject: dict
    specific_tension: float  # K [N/cm²]
    landmarks: dict[str, np.ndarray]
    landmark_bodies: dict[str, str]
    segments: dict[str, Segment]
    coordinates: tuple[Coordinate, ...]
    ribcage: Ellipsoid
    glenoid: Glenoid
    obstacles: dict[str, Obstacle]
    muscles: dict[str, MuscleGroup]
    joint_stops: tuple[JointStop, ...] = ()  # passive end stops ([passive_limits])
    provenance: dict = field(default_factory=dict, repr=False)
    marker_offsets: dict[str, np.ndarray] = field(default_factory=dict)
    """Skin-marker points of a subject (``Subject.marker_points``): landmark code -> offset [m]
    of the marker from the landmark in its body's frame (``frames``); the IK's marker points."""

    @cached_property
    def frames(self) -> dict[str, Frame]:
        """Body frames at the reference posture (SPEC §1; ulna Eq 2.1, radius Eq 2.2)."""
        lm = self.landmarks
        up = np.array([0.0, 0.0, 1.0])

        def frame(origin, x=None, y=None, z=None) -> Frame:
            return Frame(np.asarray(origin, float).copy(), np.column_stack([x, y, z]))

        def unit(v):
            return v / np.linalg.norm(v)

        cx = unit(lm["AC"] - lm["SC"])
        cz = unit(up - cx * (up @ cx))
        sx = unit(lm["AA"] - lm["TS"])
        normal = np.cross(lm["AA"] - lm["TS"], lm["AI"] - lm["TS"])
        sy = unit(normal - sx * (normal @ sx))
        hz = unit(lm["GH"] - lm["HU"])
        lateral = lm["EL"] - lm["EM"]
        hx = unit(lateral - hz * (lateral @ hz))
        ux = unit(lm["EL"] - lm["HU"])
        uy = unit(np.cross(lm["US"] - lm["EL"], lm["EM"] - lm["EL"]))
        rz = unit(lm["EL"] - lm["US"])
        ry = unit(np.cross(lm["EL"] - lm["RS"], lm["RS"] - lm["US"]))
        return {
            "thorax": frame(lm["IJ"], [1.0, 0, 0], [0, 1.0, 0], up),
            "clavicle": frame(lm["SC"], cx, np.cross(cz, cx), cz),
            "scapula": frame(lm["AC"], sx, sy, np.cross(sx, sy)),
            "humerus": frame(lm["GH"], hx, np.cross(hz, hx), hz),
            "ulna": frame(lm["HU"], ux, uy, np.cross(ux, uy)),
            "radius": frame(lm["EL"], np.cross(ry, rz), ry, rz),
        }

    @cached_property
    def ribcage_ts(self) -> Ellipsoid:
        """Base ellipsoid dilated through TS (SPEC §3)."""
        return self.ribcage.dilated(dilation_through(self.ribcage, self.landmarks["TS"]))

    @cached_property
    def ribcage_ai(self) -> Ellipsoid:
        """Base ellipsoid dilated through AI (SPEC §3)."""
        return self.ribcage.dilated(dilation_through(self.ribcage, self.landmarks["AI"]))

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.coordinates)

    def segment_length(self, name: str) -> float:
        """Humerus GH–HU, ulna HU–US, radius EL–RS [m] (Table 2.1 lengths)."""
        a, b = {"humerus": ("GH", "HU"), "ulna": ("HU", "US"), "radius": ("EL", "RS"),
                "clavicle": ("SC", "AC")}[name]
        return float(np.linalg.norm(self.landmarks[a] - self.landmarks[b]))

    def string_counts(self, override: dict[str, int] | int | None = None) -> dict[str, int]:
        """Strings per group: the data file's, one number for all, or a partial mapping."""
        counts = {name: group.strings for name, group in self.muscles.items()}
        if isinstance(override, int):
            counts = dict.fromkeys(counts, override)
        elif override:
            for name, n in override.items():
                if name not in counts:
                    raise ModelDataError(f"unknown muscle group '{name}' in string counts; known: "
                                         + ", ".join(counts))
                counts[name] = n
        for name, n in counts.items():
            if not (isinstance(n, int) and 1 <= n <= MAX_STRINGS):
                raise ModelDataError(f"muscle group '{name}': string count {n!r} outside "
                                     f"1..{MAX_STRINGS}")
        return counts


def read_string_counts(path: str | Path) -> dict[str, int]:
    """A strings file: TOML ``group = n`` (optionally under ``[strings]``) of MUSCLE_GROUPS,
    n in 1..MAX_STRINGS."""
    table = read_toml(path, "strings file")
    table = table.get("strings", table)
    if not isinstance(table, dict):
        raise ModelDataError(f"{path}: 'strings' must be a table of group = number of strings")
    for group, n in table.items():
        if group not in MUSCLE_GROUPS:
            raise ModelDataError(f"{path}: unknown muscle group {group!r}; known: "
                                 + ", ".join(MUSCLE_GROUPS))
        toml_number(n, f"{path}: {group}", integer=True)
        if not 1 <= n <= MAX_STRINGS:
            raise ModelDataError(f"{path}: {group} = {n} strings is outside 1..{MAX_STRINGS}")
    return dict(table)


# ---------------------------------------------------------------------------------------------
# loading and validation


class _Reader:
    """Field access that names the item and the file in every error."""

    def __init__(self, path: str):
        self.path = path

    def fail(self, where: str, what: str) -> ModelDataError:
        return ModelDataError(f"{self.path}: {where}: {what}")

    def get(self, table: dict, key: str, where: str):
        if not isinstance(table, dict) or key not in table:
            raise self.fail(where, f"missing '{key}'")
        return table[key]

    def number(self, table: dict, key: str, where: str, positive: bool = False,
               non_negative: bool = False) -> float:
        value = self.get(table, key, where)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
            raise self.fail(where, f"'{key}' must be a number, got {value!r}")
        if positive and value <= 0:
            raise self.fail(where, f"'{key}' must be positive, got {value}")
        if non_negative and value < 0:
            raise self.fail(where, f"'{key}' must not be negative, got {value}")
        return float(value)

    def vector(self, value, where: str, n: int = 3) -> np.ndarray:
        arr = np.asarray(value, dtype=float) if _is_numeric_list(value) else None
        if arr is None or arr.shape != (n,) or not np.all(np.isfinite(arr)):
            raise self.fail(where, f"expected {n} numbers, got {value!r}")
        return arr

    def body(self, value, where: str) -> str:
        if value not in BODIES:
            raise self.fail(where, f"unknown body '{value}'; known: {', '.join(BODIES)}")
        return value


def _is_numeric_list(value) -> bool:
    return isinstance(value, list) and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)


def load_model(path: str | Path | None = None) -> ShoulderModel:
    """Load and validate a model data file; the built-in generic model when `path` is None."""
    if path is None:
        ref = resources.files("shoulder_mj") / "data" / GENERIC_MODEL_FILE
        text, name = ref.read_text(encoding="utf-8"), str(ref)
    else:
        path = Path(path)
        if not path.is_file():
            raise ModelDataError(f"{path}: model data file not found")
        try:
            text, name = path.read_text(encoding="utf-8"), str(path)
        except (OSError, UnicodeDecodeError) as exc:
            raise ModelDataError(f"{path}: cannot read the model data file (need TOML text): "
                                 f"{exc}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ModelDataError(f"{name}: not valid TOML: {exc}") from None
    return model_from_dict(data, name)


def model_from_dict(data: dict, name: str = "<model data>") -> ShoulderModel:
    """Build a validated model from the data file's tables (errors name the item and `name`)."""
    r = _Reader(name)
    model_table = r.get(data, "model", "top level")
    subject = dict(r.get(data, "subject", "top level"))
    k = r.number(model_table, "specific_tension_n_per_cm2", "[model]", positive=True)
    vmax = r.number(model_table, "max_contraction_velocity_per_s", "[model]", positive=True)

    lm_table = r.get(data, "landmarks", "top level")
    landmarks, landmark_bodies = {}, {}
    for code in LANDMARKS + GLENOID_LANDMARKS:
        entry = r.get(lm_table, code, "[landmarks]")
        landmarks[code] = r.vector(r.get(entry, "position", f"landmark {code}"),
                                   f"landmark {code} position")
        landmark_bodies[code] = r.body(r.get(entry, "body", f"landmark {code}"),
                                       f"landmark {code} body")
    for code in lm_table:
        if code not in landmarks:
            raise r.fail("[landmarks]", f"unknown landmark '{code}'; known: "
                         + ", ".join(LANDMARKS + GLENOID_LANDMARKS))

    seg_table = r.get(data, "segments", "top level")
    segments = {}
    for body in BODIES[1:]:
        entry = r.get(seg_table, body, "[segments]")
        where = f"segment {body}"
        ixx, iyy, izz, ixy, ixz, iyz = r.vector(r.get(entry, "inertia", where), where, 6)
        inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        if np.any(np.linalg.eigvalsh(inertia) <= 0):
            raise r.fail(where, "inertia is not positive definite")
        segments[body] = Segment(body, r.number(entry, "mass", where, positive=True),
                                 r.vector(r.get(entry, "com", where), where), inertia,
                                 str(entry.get("source", "")))
    for body in seg_table:
        r.body(body, "[segments]")

    coord_list = r.get(data, "coordinates", "top level")
    coordinates = []
    for i, entry in enumerate(coord_list):
        where = f"coordinate #{i + 1}"
        cname = r.get(entry, "name", where)
        where = f"coordinate '{cname}'"
        lo, hi = r.vector(r.get(entry, "range_deg", where), where, 2)
        if lo >= hi:
            raise r.fail(where, f"range_deg {lo}..{hi} is empty")
        axis = r.vector(r.get(entry, "axis", where), where)
        coordinates.append(Coordinate(cname, r.body(r.get(entry, "body", where), where),
                                      axis / np.linalg.norm(axis),
                                      (np.radians(lo), np.radians(hi)),
                                      str(entry.get("positive", ""))))
    names = tuple(c.name for c in coordinates)
    if names != COORDINATES:
        raise r.fail("[[coordinates]]", f"expected the coordinates {', '.join(COORDINATES)} in "
                     f"that order, got {', '.join(names)}")

    rib = r.get(data, "ribcage", "top level")
    ribcage = Ellipsoid(r.vector(r.get(rib, "center", "[ribcage]"), "[ribcage] center"),
                        r.vector(r.get(rib, "semi_axes", "[ribcage]"), "[ribcage] semi_axes"))
    if np.any(ribcage.semi_axes <= 0):
        raise r.fail("[ribcage]", "semi_axes must be positive")

    gl = r.get(data, "glenoid", "top level")
    glenoid = Glenoid(
        landmarks["GC"], landmarks["IG"], landmarks["SG"], landmarks["PG"], landmarks["AG"],
        landmarks["SN"],
        r.number(gl, "humeral_head_radius_m", "[glenoid]", positive=True),
        r.number(gl, "glenoid_radius_m", "[glenoid]", positive=True),
        r.number(gl, "fossa_radius_inferior_superior_m", "[glenoid]", positive=True),
        r.number(gl, "fossa_radius_posterior_anterior_m", "[glenoid]", positive=True))

    obstacles = {}
    for oname, entry in r.get(data, "obstacles", "top level").items():
        where = f"obstacle '{oname}'"
        kind = r.get(entry, "type", where)
        if kind not in ("sphere", "cylinder"):
            raise r.fail(where, f"type '{kind}' cannot be wrapped; use sphere or cylinder")
        axis = None
        half = 0.0
        if kind == "cylinder":
            axis = r.vector(r.get(entry, "axis", where), where)
            axis = axis / np.linalg.norm(axis)
            half = r.number(entry, "half_length", where, positive=True)
        obstacles[oname] = Obstacle(oname, kind, r.body(r.get(entry, "body", where), where),
                                    r.vector(r.get(entry, "center", where), where),
                                    r.number(entry, "radius", where, positive=True), axis, half)

    muscle_table = r.get(data, "muscles", "top level")
    muscles = {}
    for gname, entry in muscle_table.items():
        if gname not in MUSCLE_GROUPS:
            raise r.fail("[muscles]", f"unknown muscle group '{gname}'; known: "
                         + ", ".join(MUSCLE_GROUPS))
        muscles[gname] = _muscle(r, gname, entry, k, vmax, obstacles)
    missing = [g for g in MUSCLE_GROUPS if g not in muscles]
    if missing:
        raise r.fail("[muscles]", f"missing muscle groups: {', '.join(missing)}")
    muscles = {g: muscles[g] for g in MUSCLE_GROUPS}

    return ShoulderModel(name, subject, k, landmarks, landmark_bodies, segments,
                         tuple(coordinates), ribcage, glenoid, obstacles, muscles,
                         _joint_stops(r, data.get("passive_limits", {}), coordinates),
                         {"landmarks": {c: lm_table[c].get("source", "") for c in lm_table}})


def _joint_stops(r: _Reader, table: dict, coordinates: list[Coordinate]
                 ) -> tuple[JointStop, ...]:
    """[passive_limits.<coordinate>]: limits inside the coordinate's range, K > 0 [N m/deg],
    transition > 0 [deg], damping ≥ 0 [N m s/deg] (shoulder_mj.model.passive)."""
    if not isinstance(table, dict):
        raise r.fail("[passive_limits]", "must be a table of coordinates")
    ranges = {c.name: c.range for c in coordinates}
    stops = []
    for cname, entry in table.items():
        where = f"passive limits of '{cname}'"
        if cname not in ranges:
            raise r.fail(where, f"unknown coordinate; known: {', '.join(COORDINATES)}")
        lo, hi = np.radians(r.vector(r.get(entry, "limits_deg", where), where, 2))
        low, high = ranges[cname]
        slack = 1e-9  # [rad]: the limits may sit on the range's ends (round-off aside)
        if not low - slack <= lo < hi <= high + slack:
            raise r.fail(where, f"limits_deg {np.degrees(lo):g}..{np.degrees(hi):g} must be "
                         f"increasing and inside the range {np.degrees(low):g}.."
                         f"{np.degrees(high):g} deg")
        per_degree = np.degrees(1.0)  # [deg/rad]
        stops.append(JointStop(
            cname, float(lo), float(hi),
            r.number(entry, "stiffness_nm_per_deg", where, positive=True) * per_degree,
            np.radians(r.number(entry, "transition_deg", where, positive=True)),
            r.number(entry, "damping_nms_per_deg", where, non_negative=True) * per_degree,
            str(entry.get("source", ""))))
    return tuple(sorted(stops, key=lambda s: COORDINATES.index(s.coordinate)))


def _muscle(r: _Reader, gname: str, entry: dict, k: float, vmax: float,
            obstacles: dict[str, Obstacle]) -> MuscleGroup:
    where = f"muscle '{gname}'"
    pcsa = r.number(entry, "pcsa_cm2", where, positive=True)
    l_opt = r.number(entry, "optimal_fiber_length_m", where, positive=True)
    penn = np.radians(r.number(entry, "pennation_deg", where, non_negative=True))
    if penn >= np.pi / 2:
        raise r.fail(where, "pennation_deg must be below 90")
    strings = r.get(entry, "strings", where)
    if isinstance(strings, bool) or not isinstance(strings, int) or not 1 <= strings <= MAX_STRINGS:
        raise r.fail(where, f"strings = {strings!r} outside 1..{MAX_STRINGS}")

    def region(key: str) -> Region:
        table = r.get(entry, key, where)
        pts = r.get(table, "points", f"{where} {key}")
        if not isinstance(pts, list) or not pts:
            raise r.fail(f"{where} {key}", "needs at least one point")
        return Region(r.body(r.get(table, "body", f"{where} {key}"), f"{where} {key}"),
                      np.array([r.vector(p, f"{where} {key} point") for p in pts]))

    origin, insertion = region("origin"), region("insertion")
    path = []
    for j, item in enumerate(r.get(entry, "path", where)):
        w = f"{where} path item {j + 1}"
        kind = r.get(item, "type", w)
        if kind == "site":
            path.append(PathItem("site", body=r.body(r.get(item, "body", w), w),
                                 point=r.vector(r.get(item, "point", w), w)))
        elif kind == "wrap":
            obstacle = r.get(item, "obstacle", w)
            if obstacle not in obstacles:
                raise r.fail(w, f"unknown obstacle '{obstacle}'")
            side = item.get("sidesite")
            path.append(PathItem("wrap", obstacle=obstacle,
                                 sidesite=None if side is None else r.vector(side, w)))
        else:
            raise r.fail(w, f"type '{kind}' is neither 'site' nor 'wrap'")
    kinds = ["site"] + [p.kind for p in path] + ["site"]
    for a, b in zip(kinds, kinds[1:]):
        if a == b == "wrap":
            raise r.fail(where, "two wraps in a row: MuJoCo needs a site between wrap geoms")

    slack = r.get(entry, "tendon_slack_length_m", where)
    if slack == "rest":  # fibre at optimal length at the reference posture
        slack = _polyline_length(origin, tuple(path), insertion) - l_opt * np.cos(penn)
    else:
        slack = r.number(entry, "tendon_slack_length_m", where, positive=True)
    if slack <= 0:
        raise r.fail(where, f"tendon slack length {slack} must be positive")
    return MuscleGroup(gname, pcsa, k * pcsa, l_opt, float(slack), float(penn), vmax * l_opt,
                       strings, origin, insertion, tuple(path),
                       str(entry.get("parameter_source", "")),
                       str(entry.get("geometry_source", "")))
