"""The robot description as plain data, read strictly from ``configs/robots/aero.yaml``.

A bad key or value raises :class:`~tamp_chairs.errors.ConfigError` naming the file, the key
path and the line.  The dataclasses here know nothing of pinocchio; :mod:`tamp_chairs.robot.urdf`
turns them into a URDF.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from tamp_chairs.config import YNode, read_yaml
from tamp_chairs.errors import ConfigError
from tamp_chairs.robot.modes import GraspMode

__all__ = [
    "SIDES",
    "CollisionBox",
    "GraspSpec",
    "HandSpec",
    "JointSpec",
    "RobotConfig",
    "default_config_path",
    "read_robot_config",
]

#: the hands
SIDES: tuple[str, ...] = ("left", "right")
#: the joint types the URDF writer knows
JOINT_TYPES: tuple[str, ...] = ("fixed", "revolute", "prismatic")

Vec3 = tuple[float, float, float]


def default_config_path() -> Path:
    """The robot config shipped with the package (``tamp_chairs/robot/data/aero.yaml``).

    ``configs/robots/aero.yaml`` in the repository is an identical copy.
    """
    return Path(str(resources.files("tamp_chairs.robot") / "data" / "aero.yaml"))


@dataclass(frozen=True)
class JointSpec:
    """One joint: the child frame's origin in the parent link, ``xyz`` [m] and ``rpy``
    (roll-pitch-yaw) [rad], unit ``axis``, position limits ``lower``..``upper`` [rad or m] and
    ``velocity`` [rad/s or m/s]; a fixed joint has no axis or limits."""

    name: str
    type: str
    parent: str
    child: str
    xyz: Vec3
    rpy: Vec3
    axis: Vec3 = (0.0, 0.0, 1.0)
    lower: float = 0.0
    upper: float = 0.0
    velocity: float = 0.0

    @property
    def movable(self) -> bool:
        """Whether the joint has a degree of freedom."""
        return self.type != "fixed"


@dataclass(frozen=True)
class CollisionBox:
    """A box of ``size`` (x, y, z) [m] centred at ``xyz`` with orientation ``rpy`` [rad] in
    ``link``."""

    name: str
    link: str
    size: Vec3
    xyz: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class HandSpec:
    """A hand: its ``hand`` link and its ``grasp`` (tool) frame, x along the fingers."""

    side: str
    hand: str
    grasp: str


@dataclass(frozen=True)
class GraspSpec:
    """Where the hands take the chair's backrest (see :mod:`tamp_chairs.robot.grasp`).

    Attributes:
        base_in_chair: base pose ``(x [m], y [m], yaw [rad])`` in the chair frame per grasp
            mode (``two_arm`` = p1, ``right`` = p2, ``left`` = p3).
        two_arm_half_span: ``|y|`` of each hand on the top edge in the two-arm grasp [m].
        two_arm_below_top: the two-arm grasp points below the backrest's top [m].
        two_arm_rpy: orientation (roll, pitch, yaw) [rad] of the left hand's grasp frame in
            the chair frame in the two-arm grasp; the right hand's is its mirror image.
        one_arm_edge_inset: the one-arm grasp point inside the backrest's side edge [m].
        one_arm_below_top: the one-arm grasp point below the backrest's top [m].
        one_arm_rpy: orientation [rad] of the right hand in mode ``right`` (``left``: mirror).
        push_below_top: the push point on the rear face below the backrest's top [m].
        extra_stances: more base poses ``(x [m], y [m], yaw [rad])`` in the chair frame per
            grasp mode, with the same hand targets on the backrest; tried after the nominal one
            where it collides or its motion fails (a chair against a wall or a table).
    """

    base_in_chair: dict[str, Vec3]
    two_arm_half_span: float = 0.17
    two_arm_below_top: float = 0.05
    two_arm_rpy: Vec3 = (0.0, 0.0, 0.0)
    one_arm_edge_inset: float = 0.02
    one_arm_below_top: float = 0.24
    one_arm_rpy: Vec3 = (0.0, 0.0, 0.0)
    push_below_top: float = 0.24
    extra_stances: dict[str, tuple[Vec3, ...]] = field(default_factory=dict)


@dataclass(frozen=True)
class RobotConfig:
    """The whole robot description (see ``tamp_chairs/robot/data/aero.yaml``).

    Attributes:
        reset_steps: the whole-body steps of the hands' return to the ``reset`` posture after
            a release (each lasts the solver's step time, or longer where a joint would exceed
            its velocity limit).
    """

    name: str
    base_link: str
    footprint: tuple[float, float]
    joints: tuple[JointSpec, ...]
    groups: dict[str, tuple[str, ...]]
    hands: dict[str, HandSpec]
    reset: dict[str, float]
    collision_boxes: tuple[CollisionBox, ...]
    planning_boxes: tuple[str, ...]
    grasp: GraspSpec
    reset_steps: int = 10
    file: str = "<code>"

    @property
    def links(self) -> tuple[str, ...]:
        """Every link, the base link first, in tree order."""
        return (self.base_link, *(j.child for j in self.joints))

    @property
    def movable_joints(self) -> tuple[JointSpec, ...]:
        """The joints with a degree of freedom, in file order."""
        return tuple(j for j in self.joints if j.movable)


def _vec3(node: YNode | None, default: Vec3 = (0.0, 0.0, 0.0)) -> Vec3:
    if node is None:
        return default
    a, b, c = node.floats(3)
    return (a, b, c)


def _joint(node: YNode) -> JointSpec:
    name = node.req("name").as_str()
    jtype = node.req("type").as_str(JOINT_TYPES)
    parent = node.req("parent").as_str()
    child = node.req("child").as_str()
    xyz = _vec3(node.get("xyz"))
    rpy = _vec3(node.get("rpy"))
    if jtype == "fixed":
        node.check_keys({"name", "type", "parent", "child", "xyz", "rpy"})
        return JointSpec(name, jtype, parent, child, xyz, rpy)
    axis_node = node.req("axis")
    axis = _vec3(axis_node)
    norm = math.sqrt(sum(a * a for a in axis))
    if abs(norm - 1.0) > 1e-4:
        raise axis_node.fail(f"axis must be a unit vector, got norm {norm:.6f}")
    limit = node.req("limit")
    lower = limit.req("lower").as_float()
    upper_node = limit.req("upper")
    upper = upper_node.as_float()
    if not upper > lower:
        raise upper_node.fail(f"upper limit must exceed lower ({lower:g}), got {upper:g}")
    velocity = limit.req("velocity").as_float(positive=True)
    limit.check_keys()
    node.check_keys({"name", "type", "parent", "child", "xyz", "rpy", "axis", "limit"})
    axis = (axis[0] / norm, axis[1] / norm, axis[2] / norm)
    return JointSpec(name, jtype, parent, child, xyz, rpy, axis, lower, upper, velocity)


def _box(node: YNode) -> CollisionBox:
    name = node.req("name").as_str()
    link = node.req("link").as_str()
    size_node = node.req("size")
    size = _vec3(size_node)
    if min(size) <= 0:
        raise size_node.fail(f"box sizes must be positive, got {list(size)}")
    box = CollisionBox(name, link, size, _vec3(node.get("xyz")), _vec3(node.get("rpy")))
    node.check_keys()
    return box


def _grasp_mode(mode: str, node: YNode) -> str:
    """``mode`` if it names a grasp mode, else the error at ``node``."""
    names = [m.value for m in GraspMode]
    if mode not in names:
        raise node.fail(f"unknown grasp mode; expected one of: {', '.join(names)}")
    return mode


def _grasp(node: YNode) -> GraspSpec:
    placements_node = node.req("base_in_chair")
    placements: dict[str, Vec3] = {}
    for mode, value in placements_node.items():
        placements[_grasp_mode(mode, value)] = _vec3(value)
    missing = [m.value for m in GraspMode if m.value not in placements]
    if missing:
        raise placements_node.fail(f"missing grasp modes: {', '.join(missing)}")
    lengths: dict[str, float] = {}
    for key in (
        "two_arm_half_span",
        "two_arm_below_top",
        "one_arm_edge_inset",
        "one_arm_below_top",
        "push_below_top",
    ):
        item = node.get(key)
        if item is not None:
            lengths[key] = item.as_float(minimum=0.0)
    extra: dict[str, tuple[Vec3, ...]] = {}
    extra_node = node.get("extra_stances")
    if extra_node is not None:
        for mode, value in extra_node.items():
            extra[_grasp_mode(mode, value)] = tuple(_vec3(v) for v in value.seq())
    spec = GraspSpec(
        placements,
        two_arm_rpy=_vec3(node.get("two_arm_rpy")),
        one_arm_rpy=_vec3(node.get("one_arm_rpy")),
        extra_stances=extra,
        **lengths,
    )
    node.check_keys()
    return spec


def read_robot_config(path: str | Path | None = None) -> RobotConfig:
    """Read and check a robot config; ``None`` reads the one shipped with the package.

    Raises:
        ConfigError: an unknown or missing key, a bad value, a joint tree that does not hang
            together, or a group/hand/box that names an unknown joint or link; the message
            names the file, the key and the line.
    """
    file = default_config_path() if path is None else Path(path)
    top = read_yaml(file, ConfigError)
    name = top.req("name").as_str()
    base_link = top.req("base_link").as_str()
    fp_node = top.req("footprint")
    length, width = fp_node.floats(2)
    if not (length > 0 and width > 0):
        raise fp_node.fail(f"footprint sizes must be positive, got {length} x {width}")

    joints_node = top.req("joints")
    joints: list[JointSpec] = []
    links = {base_link}
    names: set[str] = set()
    for jnode in joints_node.seq():
        joint = _joint(jnode)
        if joint.name in names:
            raise jnode.fail(f"duplicate joint name {joint.name!r}")
        if joint.parent not in links:
            raise jnode.fail(
                f"parent link {joint.parent!r} is not defined by an earlier joint "
                f"(or the base link {base_link!r})"
            )
        if joint.child in links:
            raise jnode.fail(f"child link {joint.child!r} already has a parent")
        names.add(joint.name)
        links.add(joint.child)
        joints.append(joint)
    movable = {j.name for j in joints if j.movable}

    groups: dict[str, tuple[str, ...]] = {}
    for gname, gnode in top.req("groups").items():
        members = tuple(m.as_str() for m in gnode.seq())
        for m, mnode in zip(members, gnode.seq(), strict=True):
            if m not in movable:
                raise mnode.fail(f"unknown movable joint {m!r}")
        groups[gname] = members

    hands: dict[str, HandSpec] = {}
    hands_node = top.req("hands")
    for side, hnode in hands_node.items():
        if side not in SIDES:
            raise hnode.fail(f"unknown hand; expected one of: {', '.join(SIDES)}")
        hand = hnode.req("hand").as_str()
        grasp_link = hnode.req("grasp").as_str()
        hnode.check_keys()
        for link_name, key in ((hand, "hand"), (grasp_link, "grasp")):
            if link_name not in links:
                raise hnode.req(key).fail(f"unknown link {link_name!r}")
        hands[side] = HandSpec(side, hand, grasp_link)
    if set(hands) != set(SIDES):
        raise hands_node.fail(f"expected both hands: {', '.join(SIDES)}")

    reset: dict[str, float] = {}
    by_name = {j.name: j for j in joints}
    reset_node = top.get("reset")
    if reset_node is not None:
        for jname, vnode in reset_node.items():
            if jname not in movable:
                raise vnode.fail(f"unknown movable joint {jname!r}")
            j = by_name[jname]
            reset[jname] = vnode.as_float(minimum=j.lower, maximum=j.upper)
    steps_node = top.get("reset_steps")
    reset_steps = 10 if steps_node is None else steps_node.as_int(minimum=1, maximum=1000)

    boxes: list[CollisionBox] = []
    box_names: set[str] = set()
    for bnode in top.req("collision_boxes").seq():
        box = _box(bnode)
        if box.link not in links:
            raise bnode.req("link").fail(f"unknown link {box.link!r}")
        if box.name in box_names:
            raise bnode.req("name").fail(f"duplicate box name {box.name!r}")
        box_names.add(box.name)
        boxes.append(box)
    planning: list[str] = []
    for pnode in top.req("planning_boxes").seq():
        pname = pnode.as_str()
        if pname not in box_names:
            raise pnode.fail(f"unknown collision box {pname!r}")
        planning.append(pname)

    grasp = _grasp(top.req("grasp"))
    top.check_keys()
    return RobotConfig(
        name=name,
        base_link=base_link,
        footprint=(length, width),
        joints=tuple(joints),
        groups=groups,
        hands=hands,
        reset=reset,
        collision_boxes=tuple(boxes),
        planning_boxes=tuple(planning),
        grasp=grasp,
        reset_steps=reset_steps,
        file=str(file),
    )
