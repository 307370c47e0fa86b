"""Offset sensors as nodes: a member carrying a sensor away from its joint is split there,
so that every model (exact, FE) reads the sensor as a joint DOF."""

from __future__ import annotations

from dataclasses import replace

from waveabsorb.structure.bounds import split_elements
from waveabsorb.structure.description import Node, Structure


def with_sensor_nodes(structure: Structure) -> tuple[Structure, tuple[str, ...]]:
    """The structure with a node inserted at each offset sensor, and each actuator's sensor node.

    A member carrying an offset sensor is split in two at the sensor point (elements shared
    in proportion, at least one each); a collocated sensor's node is the actuator's node.
    """
    members = list(structure.members)
    nodes = list(structure.nodes)
    taken = {n.id for n in nodes} | {m.id for m in members}
    sensors = []
    actuators = []
    for k, actuator in enumerate(structure.actuators):
        if actuator.sensor_offset_m == 0.0:
            sensors.append(actuator.node)
            actuators.append(actuator)
            continue
        member = next(m for m in members if m.id == actuator.member)
        length = structure.member_length_m(member)
        far = member.end if actuator.node == member.start else member.start
        a, b = structure.node(actuator.node), structure.node(far)
        t = actuator.sensor_offset_m / length
        sensor = Node(
            _unused(f"{actuator.node}~s{k}", taken),
            a.x_m + t * (b.x_m - a.x_m),
            a.y_m + t * (b.y_m - a.y_m),
            z_m=a.z_m + t * (b.z_m - a.z_m),
        )
        nodes.append(sensor)
        near_elements, far_elements = split_elements(member.elements, t)
        near = replace(
            member, start=actuator.node, end=sensor.id, elements=near_elements, id=member.id
        )
        rest = replace(
            member,
            start=sensor.id,
            end=far,
            elements=far_elements,
            id=_unused(f"{member.id}~{k}", taken),
        )
        members[members.index(member)] = near
        members.append(rest)
        sensors.append(sensor.id)
        actuators.append(replace(actuator, sensor_offset_m=0.0))  # the sensor is a node now
    split = Structure(
        structure.name, tuple(nodes), tuple(members), structure.lumped_masses, tuple(actuators)
    )
    return split, tuple(sensors)


def _unused(name: str, taken: set[str]) -> str:
    """``name``, or ``name~1``, ``name~2``, … : the first not in ``taken`` (then taken)."""
    candidate, k = name, 0
    while candidate in taken:
        k += 1
        candidate = f"{name}~{k}"
    taken.add(candidate)
    return candidate
