"""A small, strict URDF reader (links, joints, inertials, collision primitives).

Only what agsim needs; no ROS imports. Errors name the element at fault.
"""
import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

from agsim_description.errors import URDFError

JOINT_TYPES = ("fixed", "revolute", "continuous", "prismatic")


def rpy_to_matrix(rpy):
    """URDF fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


@dataclass
class Origin:
    xyz: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: Tuple[float, float, float] = (0.0, 0.0, 0.0)

    def matrix(self):
        """4x4 homogeneous transform."""
        T = np.eye(4)
        T[:3, :3] = rpy_to_matrix(self.rpy)
        T[:3, 3] = self.xyz
        return T


@dataclass
class Inertial:
    mass: float
    origin: Origin
    inertia: Tuple[float, float, float, float, float, float]  # ixx ixy ixz iyy iyz izz


@dataclass
class Geometry:
    kind: str  # box | cylinder | sphere | mesh
    size: Tuple[float, ...]  # box (x, y, z); cylinder (radius, length); sphere (radius,)
    origin: Origin


@dataclass
class Link:
    name: str
    inertial: Optional[Inertial] = None
    collisions: List[Geometry] = field(default_factory=list)
    visuals: List[Geometry] = field(default_factory=list)


@dataclass
class Joint:
    name: str
    type: str
    parent: str
    child: str
    origin: Origin
    axis: Tuple[float, float, float] = (1.0, 0.0, 0.0)
    lower: float = -math.inf
    upper: float = math.inf
    velocity: float = math.inf
    effort: float = math.inf

    @property
    def movable(self):
        return self.type != "fixed"


@dataclass
class Urdf:
    name: str
    links: Dict[str, Link]
    joints: Dict[str, Joint]
    root: str
    source: str = "<string>"

    def joint_by_child(self, child):
        for j in self.joints.values():
            if j.child == child:
                return j
        return None

    def path(self, base, tip):
        """Joints from base link to tip link, in order; URDFError if tip is not below base."""
        for name in (base, tip):
            if name not in self.links:
                raise URDFError(f"{self.source}: no link named '{name}' (links: {', '.join(sorted(self.links))})")
        chain = []
        link = tip
        while link != base:
            j = self.joint_by_child(link)
            if j is None:
                raise URDFError(f"{self.source}: link '{tip}' is not a descendant of '{base}'")
            chain.append(j)
            link = j.parent
        return list(reversed(chain))


def _floats(text, n, where):
    try:
        vals = tuple(float(v) for v in text.split())
    except (AttributeError, ValueError):
        raise URDFError(f"{where}: expected {n} numbers, got {text!r}") from None
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise URDFError(f"{where}: expected {n} finite numbers, got {text!r}")
    return vals


def _origin(el, where):
    o = el.find("origin") if el is not None else None
    if o is None:
        return Origin()
    return Origin(_floats(o.get("xyz", "0 0 0"), 3, where + "/origin@xyz"),
                  _floats(o.get("rpy", "0 0 0"), 3, where + "/origin@rpy"))


def _geometry(el, where):
    g = el.find("geometry")
    if g is None or len(g) == 0:
        raise URDFError(f"{where}: missing <geometry>")
    shape = g[0]
    if shape.tag == "box":
        size = _floats(shape.get("size"), 3, where + "/box@size")
    elif shape.tag == "cylinder":
        size = (_floats(shape.get("radius"), 1, where + "/cylinder@radius")[0],
                _floats(shape.get("length"), 1, where + "/cylinder@length")[0])
    elif shape.tag == "sphere":
        size = _floats(shape.get("radius"), 1, where + "/sphere@radius")
    elif shape.tag == "mesh":
        size = ()
    else:
        raise URDFError(f"{where}: unknown geometry <{shape.tag}>")
    return Geometry(shape.tag, size, _origin(el, where))


def _link(el, where):
    name = el.get("name")
    link = Link(name)
    ine = el.find("inertial")
    if ine is not None:
        m = ine.find("mass")
        i = ine.find("inertia")
        if m is None or i is None:
            raise URDFError(f"{where}/inertial: needs <mass> and <inertia>")
        mass = _floats(m.get("value"), 1, where + "/mass@value")[0]
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        try:
            inertia = tuple(float(i.get(k)) for k in keys)
        except (TypeError, ValueError):
            raise URDFError(f"{where}/inertia: needs numeric {', '.join(keys)}") from None
        link.inertial = Inertial(mass, _origin(ine, where + "/inertial"), inertia)
    for k, c in enumerate(el.findall("collision")):
        link.collisions.append(_geometry(c, f"{where}/collision[{k}]"))
    for k, v in enumerate(el.findall("visual")):
        link.visuals.append(_geometry(v, f"{where}/visual[{k}]"))
    return link


def _joint(el, where):
    name, jtype = el.get("name"), el.get("type")
    if jtype not in JOINT_TYPES:
        raise URDFError(f"{where}: joint type {jtype!r} not supported ({', '.join(JOINT_TYPES)})")
    parent, child = el.find("parent"), el.find("child")
    if parent is None or child is None or not parent.get("link") or not child.get("link"):
        raise URDFError(f"{where}: needs <parent link=...> and <child link=...>")
    j = Joint(name, jtype, parent.get("link"), child.get("link"), _origin(el, where))
    ax = el.find("axis")
    if ax is not None:
        a = np.array(_floats(ax.get("xyz"), 3, where + "/axis@xyz"))
        n = np.linalg.norm(a)
        if n == 0:
            raise URDFError(f"{where}/axis: zero axis")
        j.axis = tuple(a / n)
    lim = el.find("limit")
    if jtype in ("revolute", "prismatic"):
        if lim is None:
            raise URDFError(f"{where}: {jtype} joint needs <limit>")
        for attr in ("lower", "upper", "velocity", "effort"):
            if lim.get(attr) is None:
                raise URDFError(f"{where}/limit: missing @{attr}")
            setattr(j, attr, _floats(lim.get(attr), 1, f"{where}/limit@{attr}")[0])
        if j.lower > j.upper:
            raise URDFError(f"{where}/limit: lower {j.lower} > upper {j.upper}")
    return j


def parse_urdf(source):
    """Parse a URDF from a file path or an XML string; raises URDFError saying what is wrong."""
    if isinstance(source, str) and source.lstrip().startswith("<"):
        text, where = source, "<urdf string>"
    else:
        where = str(source)
        if not os.path.isfile(where):
            raise URDFError(f"URDF file not found: {where}")
        with open(where, encoding="utf-8") as f:
            text = f.read()
    try:
        root = ET.fromstring(text)
    except ET.ParseError as e:
        raise URDFError(f"{where}: malformed XML: {e}") from None
    if root.tag != "robot":
        raise URDFError(f"{where}: root element is <{root.tag}>, expected <robot>")
    links, joints = {}, {}
    for el in root.findall("link"):
        name = el.get("name")
        if not name:
            raise URDFError(f"{where}: <link> without a name")
        if name in links:
            raise URDFError(f"{where}: duplicate link '{name}'")
        links[name] = _link(el, f"{where}: link '{name}'")
    for el in root.findall("joint"):
        name = el.get("name")
        if not name:
            raise URDFError(f"{where}: <joint> without a name")
        if name in joints:
            raise URDFError(f"{where}: duplicate joint '{name}'")
        j = _joint(el, f"{where}: joint '{name}'")
        for end in (j.parent, j.child):
            if end not in links:
                raise URDFError(f"{where}: joint '{name}' refers to unknown link '{end}'")
        joints[name] = j
    if not links:
        raise URDFError(f"{where}: no links")
    children = {j.child for j in joints.values()}
    roots = [n for n in links if n not in children]
    if len(roots) != 1:
        raise URDFError(f"{where}: expected one root link, found {roots}")
    return Urdf(root.get("name", ""), links, joints, roots[0], where)
