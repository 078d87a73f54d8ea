"""Collision queries on the URDF in a private pybullet DIRECT client (robot vs tank, self, obstacles)."""
import contextlib
import itertools
import os
import threading
from dataclasses import dataclass
from typing import Tuple

import numpy as np

from agsim_sim.physics import quiet_stdout as _quiet_fd1


@dataclass
class Obstacle:
    """A fixed primitive in the world frame: box (full sizes x y z), sphere (radius), cylinder (radius, length;
    axis z)."""
    kind: str
    center: Tuple[float, float, float]
    size: Tuple[float, ...]
    name: str = ""

    def to_dict(self):
        return {"kind": self.kind, "center": list(self.center), "size": list(self.size), "name": self.name}


OBSTACLE_ARGS = {"box": 6, "sphere": 4, "cylinder": 5}


def parse_obstacle(text, index=0):
    """'box:x,y,z,sx,sy,sz' | 'sphere:x,y,z,r' | 'cylinder:x,y,z,r,length' (world frame, m); optional '@name'."""
    name = f"obstacle{index}"
    if "@" in text:
        text, name = text.split("@", 1)
    kind, _, rest = text.partition(":")
    kind = kind.strip().lower()
    if kind not in OBSTACLE_ARGS:
        raise ValueError(f"obstacle {text!r}: kind must be one of {', '.join(OBSTACLE_ARGS)} (e.g. box:x,y,z,sx,sy,sz)")
    try:
        vals = [float(v) for v in rest.split(",")]
    except ValueError:
        raise ValueError(f"obstacle {text!r}: expected numbers after '{kind}:'") from None
    if len(vals) != OBSTACLE_ARGS[kind]:
        raise ValueError(f"obstacle {text!r}: {kind} takes {OBSTACLE_ARGS[kind]} numbers, got {len(vals)}")
    if not all(np.isfinite(vals)) or any(v <= 0 for v in vals[3:]):
        raise ValueError(f"obstacle {text!r}: sizes must be finite and positive")
    return Obstacle(kind, tuple(vals[:3]), tuple(vals[3:]), name)


_STDOUT_LOCK = threading.RLock()


@contextlib.contextmanager
def quiet_stdout():
    """pybullet prints its loader warnings on the C stdout; keep them out of the validator's output."""
    with _STDOUT_LOCK:
        with _quiet_fd1():
            yield


class CollisionChecker:
    """Loads the URDF once; ``check(q, obstacles)`` lists contacts of non-allowed link pairs and obstacles."""

    def __init__(self, urdf_file, joint_names, allowed, clearance=0.0):
        self.lock = threading.Lock()
        with quiet_stdout():
            import pybullet as p
            self.p = p
            self.cid = p.connect(p.DIRECT)
            self.body = p.loadURDF(urdf_file, useFixedBase=True, physicsClientId=self.cid)
        self.link_name = {-1: p.getBodyInfo(self.body, physicsClientId=self.cid)[0].decode()}
        self.joint_index = {}
        has_shape = set()
        for i in range(p.getNumJoints(self.body, physicsClientId=self.cid)):
            info = p.getJointInfo(self.body, i, physicsClientId=self.cid)
            self.link_name[i] = info[12].decode()
            self.joint_index[info[1].decode()] = i
        for row in p.getCollisionShapeData(self.body, -1, physicsClientId=self.cid) or []:
            has_shape.add(-1)
        for i in range(p.getNumJoints(self.body, physicsClientId=self.cid)):
            if p.getCollisionShapeData(self.body, i, physicsClientId=self.cid):
                has_shape.add(i)
        self.joints = [self.joint_index[j] for j in joint_names]
        allowed = {frozenset(pr) for pr in allowed}
        self.pairs = [(a, b) for a, b in itertools.combinations(sorted(has_shape), 2)
                      if frozenset((self.link_name[a], self.link_name[b])) not in allowed]
        self.robot_links = [i for i in sorted(has_shape) if self.link_name[i] != "tank"]
        self.clearance = clearance
        self._obstacles = []

    def close(self):
        try:
            self.p.disconnect(physicsClientId=self.cid)
        except Exception:  # already gone
            pass

    def set_obstacles(self, obstacles):
        p = self.p
        for b, _ in self._obstacles:
            p.removeBody(b, physicsClientId=self.cid)
        self._obstacles = []
        for ob in obstacles:
            if ob.kind == "box":
                shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[s / 2 for s in ob.size],
                                               physicsClientId=self.cid)
            elif ob.kind == "sphere":
                shape = p.createCollisionShape(p.GEOM_SPHERE, radius=ob.size[0], physicsClientId=self.cid)
            else:
                shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=ob.size[0], height=ob.size[1],
                                               physicsClientId=self.cid)
            b = p.createMultiBody(0, shape, basePosition=list(ob.center), physicsClientId=self.cid)
            self._obstacles.append((b, ob.name or ob.kind))

    def check(self, q):
        """Contacts at configuration q: list of (link_a, link_b, distance, (x, y, z)); distance < 0 penetrates."""
        p = self.p
        for i, v in zip(self.joints, q):
            p.resetJointState(self.body, i, float(v), physicsClientId=self.cid)
        out = []
        d = self.clearance
        for a, b in self.pairs:
            pts = p.getClosestPoints(self.body, self.body, d, a, b, physicsClientId=self.cid)
            if pts:
                c = min(pts, key=lambda r: r[8])
                if c[8] < d - 1e-6:
                    la, lb = self.link_name[a], self.link_name[b]
                    if la == "tank":  # name the robot link first
                        la, lb = lb, la
                    out.append((la, lb, float(c[8]), tuple(c[5])))
        for ob, name in self._obstacles:
            for a in self.robot_links:
                pts = p.getClosestPoints(self.body, ob, d, a, -1, physicsClientId=self.cid)
                if pts:
                    c = min(pts, key=lambda r: r[8])
                    if c[8] < d - 1e-6:
                        out.append((self.link_name[a], name, float(c[8]), tuple(c[5])))
        return out


_CACHE = {}


def checker_for(urdf_file, joint_names, allowed, clearance=0.0):
    """One CollisionChecker per (URDF, clearance) per process."""
    key = (os.path.abspath(urdf_file), tuple(joint_names), clearance)
    if key not in _CACHE:
        _CACHE[key] = CollisionChecker(urdf_file, joint_names, allowed, clearance)
    return _CACHE[key]
