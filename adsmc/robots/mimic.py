"""Mimic joints: a URDF joint that follows another, ``q_follower = multiplier q_leader +
offset`` (a gripper's second finger, a linkage), modelled as Pinocchio's mimic joints.

A follower has no coordinate of its own: the robot's q, v and torques are those of its
independent joints (the Panda with both fingers free has nq = nv = 8 for its 9 joints),
while the follower's body moves with its leader, so M(q), C(q, v) and G(q) are the
reduced-coordinate dynamics ``G^T M_full G`` etc. of the full model with the linear map
``G`` of the mimic relations. What the file says of a follower is folded onto its leader
(:func:`fold_followers`): its position and velocity limits become limits of the leader
(the tighter of the two), its damping acts on the leader scaled by multiplier², its
Coulomb friction by |multiplier|; the leader's effort limit stays its own (the follower
is driven through it).

A follower of a follower is resolved to the first leader, multipliers and offsets
composed; where a follower comes before its leader in the tree (Pinocchio builds a
mimic joint after its leader), the relation is inverted, so that the joint first in
Pinocchio's order leads its group. Refused, by name: a mimic of a joint the URDF does not have, of itself, a
loop of mimics, a mimic of a fixed joint, and a mimic between a continuous joint and a
revolute or prismatic one (their configurations have different sizes).
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from typing import NamedTuple

import numpy as np

from ..checks import shown
from ..errors import ModelError

__all__ = ["Mimic", "fold_followers", "read_mimics", "with_leaders", "written_as"]

_ONE_DOF = ("revolute", "prismatic")


class Mimic(NamedTuple):
    """A follower's relation to its leader, and what its file says of the follower."""

    leader: str
    multiplier: float
    offset: float  #: [rad, m]
    lower: float = -np.inf  #: the follower's position limits [rad, m]
    upper: float = np.inf
    velocity: float = np.inf  #: [rad/s, m/s]
    damping: float = 0.0  #: [N·m·s/rad, N·s/m]
    friction: float = 0.0  #: [N·m, N]


def read_mimics(urdf, joints, number, order=None) -> dict:
    """The mimic relations of the URDF ``urdf``'s ``joints`` (its ``<joint>`` elements,
    their numbers checked; ``number(element, attribute, default)`` reads one), each
    follower resolved to the first leader: {follower name: :class:`Mimic`}. With
    ``order`` ({joint name: its index in Pinocchio's model}), each group's leader is its
    member first in that order, the relations inverted where the file's leader comes
    later (Pinocchio builds a mimic joint after its leader).

    Raises
    ------
    ModelError
        A relation adsmc cannot model (module doc), named.
    """
    by_name = {joint.get("name"): joint for joint in joints}
    direct = {}
    for joint in joints:
        mimic, elements = joint.find("mimic"), len(joint.findall("mimic"))
        if mimic is None or joint.get("type") == "fixed":  # a fixed joint follows nothing
            continue
        name, leader = joint.get("name"), mimic.get("joint")
        if elements > 1:
            raise ModelError(f"{urdf}: joint {shown(name)} has {elements} <mimic> elements; a joint follows one leader "
                             "(keep one)")
        if leader not in by_name:
            raise ModelError(f"{urdf}: joint {shown(name)} mimics joint {shown(leader)}, which the URDF does not have")
        if leader == name:
            raise ModelError(f"{urdf}: joint {shown(name)} mimics itself")
        kinds = [by_name[leader].get("type"), joint.get("type")]
        if kinds[0] == "fixed":
            raise ModelError(f"{urdf}: joint {shown(name)} mimics the fixed joint {shown(leader)}; a mimic follows a movable "
                             "joint (remove the <mimic> element, or make the follower fixed)")
        if (kinds[0] == "continuous") != (kinds[1] == "continuous"):
            raise ModelError(f"{urdf}: joint {shown(name)} ({kinds[1]}) mimics joint {shown(leader)} ({kinds[0]}); Pinocchio "
                             "models a mimic between joints of one kind of configuration: make both continuous, or both "
                             "revolute or prismatic")
        direct[name] = _relation(joint, leader, number(mimic, "multiplier", 1.0), number(mimic, "offset", 0.0), number)
    resolved = {}
    for name, relation in direct.items():
        chain = [name]
        while relation.leader in direct:  # a follower of a follower: compose the two relations
            if relation.leader in chain:
                raise ModelError(f"{urdf}: joints {', '.join(map(shown, chain))} mimic one another in a loop")
            chain.append(relation.leader)
            upper = direct[relation.leader]
            relation = relation._replace(leader=upper.leader, multiplier=relation.multiplier * upper.multiplier,
                                         offset=relation.multiplier * upper.offset + relation.offset)
        resolved[name] = relation
    return resolved if order is None else _led_by_first(urdf, resolved, by_name, order, number)


def _relation(joint, leader: str, multiplier: float, offset: float, number) -> Mimic:
    """``joint`` following ``leader``, with what its element says of its limits and dynamics."""
    limit, dynamics = joint.find("limit"), joint.find("dynamics")
    bounded = joint.get("type") in _ONE_DOF and limit is not None
    return Mimic(leader, multiplier, offset, number(limit, "lower", 0.0) if bounded else -np.inf,
                 number(limit, "upper", 0.0) if bounded else np.inf,
                 number(limit, "velocity", 0.0) or np.inf if limit is not None else np.inf,
                 number(dynamics, "damping", 0.0), number(dynamics, "friction", 0.0))


def _led_by_first(urdf, mimics: dict, by_name: dict, order: dict, number) -> dict:
    """``mimics`` with each group led by its member first in ``order``: where that is a
    follower F (q_F = s q_L + o), q_L = (q_F - o) / s, and every other follower k
    (q_k = s_k q_L + o_k) follows F with s_k / s and o_k - s_k o / s."""
    groups = {}
    for name, relation in mimics.items():
        groups.setdefault(relation.leader, []).append(name)
    led = {}
    for leader, followers in groups.items():
        first = min([leader, *followers], key=lambda name: order[name])
        if first == leader:
            led.update({name: mimics[name] for name in followers})
            continue
        s, o = mimics[first].multiplier, mimics[first].offset
        if s == 0:
            raise ModelError(f"{urdf}: joint {shown(first)} mimics joint {shown(leader)} with multiplier 0 and comes before it "
                             "in the tree, where Pinocchio needs the leader: move the <mimic> element to the other joint")
        led[leader] = _relation(by_name[leader], first, 1.0 / s, -o / s, number)
        for name in followers:
            if name != first:
                k = mimics[name]
                led[name] = k._replace(leader=first, multiplier=k.multiplier / s, offset=k.offset - k.multiplier * o / s)
    return led


def written_as(root, mimics: dict) -> bool:
    """Whether the ``<mimic>`` elements of the URDF tree ``root`` are ``mimics`` as
    Pinocchio reads them: each follower names its group's leader, and no other joint has one."""
    for joint in root.findall("joint"):
        element, relation = joint.find("mimic"), mimics.get(joint.get("name"))
        if (element is None) != (relation is None) or relation is not None and element.get("joint") != relation.leader:
            return False
    return True


def with_leaders(root, mimics: dict) -> None:
    """Give the URDF tree ``root`` the ``<mimic>`` elements of ``mimics`` (of
    :func:`read_mimics`), each follower's naming its group's leader with the composed
    multiplier and offset, and no other: Pinocchio models one level of mimic, each
    follower after its leader."""
    for joint in root.findall("joint"):
        for element in joint.findall("mimic"):
            joint.remove(element)
        relation = mimics.get(joint.get("name"))
        if relation is not None:
            ElementTree.SubElement(joint, "mimic", joint=relation.leader, multiplier=repr(relation.multiplier),
                                   offset=repr(relation.offset))


def fold_followers(urdf, model, mimics: dict) -> None:
    """Fold what the URDF ``urdf`` says of each follower onto its leader in Pinocchio's
    mimic ``model`` (module doc): position and velocity limits, damping and friction. A
    follower's position limits that leave it no room (lower = upper, urdfdom's reading
    of a ``<limit>`` without ``lower`` and ``upper``) and a velocity limit of 0 are no
    limits, as MuJoCo reads them.

    Raises
    ------
    ModelError
        No position of the leader keeps both within their limits, or a follower held at
        its offset (multiplier 0) outside its own limits; the message gives the numbers.
    """
    for name, relation in mimics.items():
        leader = model.joints[model.getJointId(relation.leader)]
        q, v, s, o = leader.idx_q, leader.idx_v, relation.multiplier, relation.offset
        bounded = relation.lower < relation.upper
        if s == 0 and bounded and not relation.lower <= o <= relation.upper:
            raise ModelError(f"{urdf}: joint {shown(name)} mimics joint {shown(relation.leader)} with multiplier 0: it stays at "
                             f"its offset {o:g}, outside its limits [{relation.lower:g}, {relation.upper:g}]")
        if leader.nq == 1 and s != 0 and bounded:
            low, high = sorted(((relation.lower - o) / s, (relation.upper - o) / s))
            own = model.lowerPositionLimit[q], model.upperPositionLimit[q]
            if max(own[0], low) > min(own[1], high):
                raise ModelError(f"{urdf}: joint {shown(name)} = {s:g} x {shown(relation.leader)} + {o:g} must stay within "
                                 f"[{relation.lower:g}, {relation.upper:g}], which takes {shown(relation.leader)} in "
                                 f"[{low:g}, {high:g}], outside its own limits [{own[0]:g}, {own[1]:g}]")
            model.lowerPositionLimit[q], model.upperPositionLimit[q] = max(own[0], low), min(own[1], high)
        if s != 0 and 0 < relation.velocity < np.inf:
            own = model.velocityLimit[v] if model.velocityLimit[v] > 0 else np.inf  # 0: no limit
            model.lowerVelocityLimit[v] = model.upperVelocityLimit[v] = min(own, relation.velocity / abs(s))
        model.damping[v] += s * s * relation.damping
        model.upperDryFrictionLimit[v] += abs(s) * relation.friction
        model.lowerDryFrictionLimit[v] = -model.upperDryFrictionLimit[v]
