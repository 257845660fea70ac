"""Which bodies of a model play the arm's roles (hand, humerus, forearm), and their joints."""

from __future__ import annotations

import opensim as osim
from armimpedance.errors import ModelError

__all__ = [
    "ROLE_CANDIDATES",
    "body_names",
    "distal_bodies",
    "find_roles",
    "joint_of",
    "local_origin",
]

#: body roles found by name (first match wins) unless ``PlantConfig.body_map`` names them
ROLE_CANDIDATES: dict[str, tuple[str, ...]] = {
    "hand": ("hand", "hand_r", "lunate", "lunate_r", "proximal_row", "proximal_row_r"),
    "humerus": ("humerus", "humerus_r"),
    "forearm": ("forearm", "ulna", "ulna_r"),
}


def body_names(model: osim.Model) -> list[str]:
    """The names of the model's bodies, in its order."""
    bs = model.getBodySet()
    return [bs.get(i).getName() for i in range(bs.getSize())]


def find_roles(
    model: osim.Model, body_map: tuple[tuple[str, str], ...], source: str
) -> dict[str, str]:
    """Role → body name; ``body_map`` (role, body) pairs override the candidates.

    A role no body plays is a ModelError that lists the model's bodies and the fix.
    """
    bodies = body_names(model)
    override = dict(body_map)
    unknown = sorted(set(override) - set(ROLE_CANDIDATES))
    if unknown:
        raise ModelError(
            f"body_map roles {unknown} are unknown; the roles are {sorted(ROLE_CANDIDATES)}"
        )
    roles, missing = {}, []
    for role, candidates in ROLE_CANDIDATES.items():
        wanted = (override[role],) if role in override else candidates
        found = next((b for b in wanted if b in bodies), None)
        if found is None:
            missing.append(f"{role} (looked for {', '.join(wanted)})")
        else:
            roles[role] = found
    if missing:
        kind = "bodies" if len(missing) > 1 else "body"
        raise ModelError(
            f"the OpenSim model {source} lacks the {'; '.join(missing)} {kind}; "
            f"its bodies are {', '.join(bodies) or 'none'}. "
            'Name them with --body-map role=body or [engine] body_map = {role = "body"}'
        )
    return roles


def joint_of(model: osim.Model, body: str, source: str) -> osim.Joint:
    """The joint whose child is ``body``."""
    js = model.getJointSet()
    for i in range(js.getSize()):
        j = js.get(i)
        if j.getChildFrame().findBaseFrame().getName() == body:
            return j
    raise ModelError(f"body {body!r} has no joint in {source}")


def local_origin(model: osim.Model, body: str, source: str) -> osim.Vec3:
    """The origin of ``body``'s joint frame (its child frame), in ``body``'s coordinates (m)."""
    frame = joint_of(model, body, source).getChildFrame()
    off = osim.PhysicalOffsetFrame.safeDownCast(frame)
    return off.get_translation() if off is not None else osim.Vec3(0)


def distal_bodies(model: osim.Model, root: str) -> list[str]:
    """``root`` and every body whose joint chain leads back to it."""
    js = model.getJointSet()
    children: dict[str, list[str]] = {}
    for i in range(js.getSize()):
        j = js.get(i)
        parent = j.getParentFrame().findBaseFrame().getName()
        children.setdefault(parent, []).append(j.getChildFrame().findBaseFrame().getName())
    out, todo = [], [root]
    while todo:
        b = todo.pop()
        out.append(b)
        todo.extend(children.get(b, []))
    return out
