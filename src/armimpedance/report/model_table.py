"""Two models' K/B/M-relevant properties side by side, as Markdown (``compare-engines --model``).

Renders :mod:`armimpedance.model.properties`: the muscles matched by name (F0 N, L0 m, L_s m,
wrapping surfaces and path sites), those only one model has, the sums of F0 and of F0/L0
(N/m, the scale of a fibre's short-range stiffness, k_f = γ·F/L0) and of F0/(vmax·L0) (N·s/m,
the scale of its force–velocity damping) over the muscles crossing
the shoulder and the elbow, the segments' masses and inertias, and the joint damping.
"""

from __future__ import annotations

from armimpedance.model.properties import (
    SEGMENTS,
    ModelProperties,
    group_forces,
    match_muscles,
)

__all__ = ["group_sums", "properties_markdown"]


def group_sums(first: ModelProperties, second: ModelProperties) -> dict[str, tuple[float, float]]:
    """Over the muscles both models have: Σ F0 (N) and Σ F0/L0 (N/m) of those crossing the
    shoulder and the elbow, ``first``'s and ``second``'s, and Σ F0/(vmax·L0) (N·s/m); Σ F0 over
    each model's own muscles;
    and the forearm + hand mass (kg)."""
    names = {a.name for a, _ in match_muscles(first, second).matched}

    def stiffness_scale(p: ModelProperties, joint: str) -> float:
        chosen = (m for m in p.muscles if m.name in names and joint in m.crosses)
        return sum(m.max_isometric_force / m.optimal_fibre_length for m in chosen)

    def damping_scale(p: ModelProperties, joint: str) -> float:
        chosen = (m for m in p.muscles if m.name in names and joint in m.crosses)
        return sum(
            m.max_isometric_force / (m.max_velocity * m.optimal_fibre_length) for m in chosen
        )

    f1, f2 = group_forces(first, names), group_forces(second, names)
    out: dict[str, tuple[float, float]] = {}
    for joint in ("shoulder", "elbow"):
        out[f"F0 {joint}"] = (f1[joint], f2[joint])
        out[f"F0/L0 {joint}"] = (stiffness_scale(first, joint), stiffness_scale(second, joint))
        out[f"F0/(vmax·L0) {joint}"] = (damping_scale(first, joint), damping_scale(second, joint))
    every = group_forces(first), group_forces(second)
    for joint in ("shoulder", "elbow"):
        out[f"F0 {joint}, all muscles"] = (every[0][joint], every[1][joint])
    whole = "forearm + hand"
    out[f"{whole} mass"] = (first.segments[whole].mass, second.segments[whole].mass)
    return out


def _ratio(a: float, b: float) -> str:
    return f"{a / b:.3f}" if b else "–"


def properties_markdown(first: ModelProperties, second: ModelProperties) -> str:
    """The Markdown tables of ``first`` vs ``second`` (units in the headers)."""
    a, b = first.label, second.label
    match = match_muscles(first, second)
    lines = [f"## Model properties: {a} vs {b}", ""]
    lines += [
        f"| muscle | crosses | F0 {a} (N) | F0 {b} (N) | L0 {a} (m) | L0 {b} (m) "
        f"| L_s {a} (m) | L_s {b} (m) | vmax {a} (L0/s) | vmax {b} (L0/s) "
        f"| wraps {a} | wraps {b} | sites {a} | sites {b} |",
        "|---|---|" + "---:|" * 12,
    ]
    for p, q in match.matched:
        lines.append(
            f"| {p.name} | {'+'.join(p.crosses) or '–'} "
            f"| {p.max_isometric_force:.1f} | {q.max_isometric_force:.1f} "
            f"| {p.optimal_fibre_length:.4f} | {q.optimal_fibre_length:.4f} "
            f"| {p.tendon_slack_length:.4f} | {q.tendon_slack_length:.4f} "
            f"| {p.max_velocity:g} | {q.max_velocity:g} "
            f"| {p.wrap_objects} | {q.wrap_objects} | {p.path_points} | {q.path_points} |"
        )
    lines += [
        "",
        f"Only in {a} ({len(match.only_first)}): {', '.join(match.only_first) or 'none'}.  ",
        f"Only in {b} ({len(match.only_second)}): {', '.join(match.only_second) or 'none'}.",
        "",
        f"| sum (over the {len(match.matched)} muscles both have, unless all) | {a} | {b} "
        f"| {a} / {b} |",
        "|---|---:|---:|---:|",
    ]
    units = {"F0": "N", "F0/L0": "N/m", "F0/(vmax·L0)": "N·s/m", "forearm": "kg"}
    for key, (x, y) in group_sums(first, second).items():
        unit = units[key.split()[0]]
        digits = 3 if unit == "kg" else 1
        lines.append(f"| {key} ({unit}) | {x:.{digits}f} | {y:.{digits}f} | {_ratio(x, y)} |")
    lines += [
        "",
        f"| segment | body {a} | body {b} | mass {a} (kg) | mass {b} (kg) "
        f"| principal inertia {a} (kg·m²) | principal inertia {b} (kg·m²) |",
        "|---|---|---|---:|---:|---|---|",
    ]
    for seg in SEGMENTS:
        if seg in first.segments and seg in second.segments:
            s, t = first.segments[seg], second.segments[seg]
            lines.append(
                f"| {seg} | {s.body} | {t.body} | {s.mass:.4f} | {t.mass:.4f} "
                f"| {', '.join(f'{v:.3g}' for v in s.moments)} "
                f"| {', '.join(f'{v:.3g}' for v in t.moments)} |"
            )
    lines += [
        "",
        f"| joint damping (N·m·s/rad) | {a} | {b} |",
        "|---|---:|---:|",
    ]
    other = {k.removesuffix("_r"): v for k, v in second.joint_damping.items()}
    mine = {k.removesuffix("_r"): v for k, v in first.joint_damping.items()}
    for name in dict.fromkeys([*mine, *other]):
        x, y = mine.get(name), other.get(name)
        lines.append(
            f"| {name} | {'–' if x is None else f'{x:.4g}'} | {'–' if y is None else f'{y:.4g}'} |"
        )
    lines.append("")
    for label, props in ((a, first), (b, second)):
        lines += [f"- {label}: {note}" for note in props.notes]
    return "\n".join(lines) + "\n"
