"""A text summary of a model: coordinates, DOF, constraints, muscles, strings, masses, lengths."""

from __future__ import annotations

import numpy as np

from shoulder_mj.model.definition import ShoulderModel


def model_summary(model: ShoulderModel, counts: dict[str, int]) -> str:
    s = model.subject
    lines = [f"shoulder_mj model: {s.get('gender')} {s.get('height_m')} m {s.get('weight_kg')} kg",
             f"coordinates: {len(model.coordinates)}; constraints: 2 (TS and AI on the ribcage "
             f"ellipsoids); degrees of freedom: {len(model.coordinates) - 2}"]
    for c in model.coordinates:
        lo, hi = np.degrees(c.range)
        lines.append(f"  {c.name:24s} {c.body:9s} [{lo:6.1f}, {hi:6.1f}] deg  + = {c.positive}")
    lines.append(f"muscle groups: {len(model.muscles)}; strings: {sum(counts.values())}")
    lines.append("segments: mass [kg], length [m]")
    for name, seg in model.segments.items():
        length = model.segment_length(name) if name != "scapula" else float("nan")
        lines.append(f"  {name:9s} {seg.mass:7.4f}  {length:6.4f}")
    arm = sum(model.segments[b].mass for b in ("humerus", "ulna", "radius"))
    lines.append(f"  arm (humerus + forearm with hand): {arm:.4f} kg")
    dts = model.ribcage_ts.semi_axes[0] - model.ribcage.semi_axes[0]
    dai = model.ribcage_ai.semi_axes[0] - model.ribcage.semi_axes[0]
    lines.append(f"ribcage dilations: TS {dts * 1e3:.1f} mm, AI {dai * 1e3:.1f} mm")
    return "\n".join(lines)
