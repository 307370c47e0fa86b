"""Zero-frequency modes of a planar structure from its topology, geometry and supports:
rigid-body motions the supports leave free and mechanisms, without any frequency.

A member's static stiffness (the ω → 0 limit of its exact dynamic stiffness, and its FE
stiffness) vanishes on its own rigid motions and on nothing else (EI, EA > 0), and its mass
is positive; so the joint stiffness at ω → 0 is singular exactly on the motions in which
every member moves rigidly, and those are the zero-frequency modes of both models. Their
number is found here by counting: members joined at rigid joints move as one body (they
share the joint's translation and rotation, and a planar rigid motion is fixed by both at
one point); bodies meeting at a joint share its translation; a ``pinned`` or ``clamped``
support fixes the translation of the bodies at its node, a ``clamped`` one their rotation
too (at a pinned joint every member end's, as :func:`waveabsorb.structure.dofs.joint_dofs`
numbers it). The count is 3 per body less the rank of these constraint rows.

The rank takes numpy's default tolerance (max(rows, columns)·ε of the largest singular
value) on coordinates measured from the nodes' centre and scaled by the structure's radius,
so that every entry is at most 1 wherever the structure lies (coordinates reach 1e6 m,
members may be 1e-6 m long): the rank depends on the shape, not on where it sits. A shape
within rounding of a degenerate one (three hinges in line to 1e-16 of the size) counts as
the mechanism it is to first order. Checked against the nullity of the exact model's static
stiffness on 1,852 random small frames (tests/test_structure_refusal.py does it on 200).

Plain functions of the nodes and members (anything with the description's field names), so
that :mod:`waveabsorb.structure.description` uses them without an import circle.
"""

from __future__ import annotations

from collections.abc import Sequence

from waveabsorb.structure.bounds import MAX_FREE_BODIES


def _scaled(nodes: Sequence) -> dict[str, tuple[float, float]]:
    """Node coordinates from their centre over the largest distance from it (> 0: every
    member has a nonzero length), by node id."""
    import numpy as np  # here, not at the top: ``import waveabsorb`` loads no NumPy

    xy = np.array([[n.x_m, n.y_m] for n in nodes], dtype=float)
    xy -= xy.mean(axis=0)
    xy /= np.hypot(xy[:, 0], xy[:, 1]).max()
    return {n.id: (float(x), float(y)) for n, (x, y) in zip(nodes, xy, strict=True)}


def _translation(point: tuple[float, float]):
    """``[[1, 0, −y], [0, 1, x]]``: the translation (U, V) at scaled ``point`` of the rigid
    motion (a, b, c) — translation (a, b) at the centre, rotation c over the radius."""
    import numpy as np

    x, y = point
    return np.array([[1.0, 0.0, -y], [0.0, 1.0, x]])


def rigid_body_modes(nodes: Sequence) -> int:
    """Rigid-body motions the supports of ``nodes`` leave free (0, 1, 2 or 3): 3 less the
    rank of the support constraints on one rigid motion of the whole structure."""
    import numpy as np

    points = _scaled(nodes)
    rows = []
    for node in nodes:
        if node.support in ("clamped", "pinned"):
            rows.append(_translation(points[node.id]))
        if node.support == "clamped":
            rows.append(np.array([[0.0, 0.0, 1.0]]))
    return 3 - (int(np.linalg.matrix_rank(np.concatenate(rows))) if rows else 0)


def bodies(nodes: Sequence, members: Sequence) -> list[int]:
    """For each member, the body it belongs to (0, 1, …): members that share a rigid joint
    are one body, however many joints apart (union–find)."""
    rigid = {n.id for n in nodes if n.joint == "rigid"}
    parent = list(range(len(members)))

    def root(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    first: dict[str, int] = {}
    for k, member in enumerate(members):
        for end in (member.start, member.end):
            if end not in rigid:
                continue
            if end in first:
                parent[root(k)] = root(first[end])
            else:
                first[end] = k
    roots: dict[int, int] = {}
    return [roots.setdefault(root(k), len(roots)) for k in range(len(members))]


def zero_frequency_modes(nodes: Sequence, members: Sequence, name: str = "structure") -> int:
    """Independent motions of the structure that deform no member (module docstring): its
    free rigid-body motions plus its mechanisms; 0 when every mode is elastic.

    A body at a clamped node, or at pinned supports in two places, cannot move and is left
    out of the rank (the rows that hold it have rank 3 on its own motion).

    Raises
    ------
    ValueError
        More than :data:`~waveabsorb.structure.bounds.MAX_FREE_BODIES` bodies free to move.
    """
    import numpy as np

    body = bodies(nodes, members)
    at: dict[str, set[int]] = {n.id: set() for n in nodes}
    for k, member in enumerate(members):
        at[member.start].add(body[k])
        at[member.end].add(body[k])
    held_at: dict[int, set] = {}
    for node in nodes:
        if node.support != "free":
            where = "clamped" if node.support == "clamped" else (node.x_m, node.y_m)
            for b in at[node.id]:
                held_at.setdefault(b, set()).add(where)
    fixed = {b for b, where in held_at.items() if "clamped" in where or len(where) > 1}
    free = sorted(set(body) - fixed)
    if len(free) > MAX_FREE_BODIES:
        raise ValueError(
            f"structure {name!r} has {len(free):,} parts free to turn against each other at "
            f"pinned joints (at most {MAX_FREE_BODIES:,}: each has a joint DOF of its own, "
            "and the exact model takes 1,500)"
        )
    column = {b: 3 * k for k, b in enumerate(free)}
    points = _scaled(nodes)
    rows = []
    for node in nodes:
        moving = sorted(at[node.id] - fixed)
        if not moving:
            continue
        translation = _translation(points[node.id])
        # Held (a support, or a fixed body at the joint): each moving body's point stays;
        # else every other body moves the joint's point as the first one does.
        held = node.support != "free" or bool(at[node.id] & fixed)
        for k, b in enumerate(moving):
            if not held and k == 0:
                continue
            block = np.zeros((2, 3 * len(free)))
            block[:, column[b] : column[b] + 3] = translation
            if not held:
                block[:, column[moving[0]] : column[moving[0]] + 3] -= translation
            rows.append(block)
    rank = int(np.linalg.matrix_rank(np.concatenate(rows))) if rows else 0
    return 3 * len(free) - rank
