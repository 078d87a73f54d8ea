"""Tow-tank water (ROS-free, off by default): a first-order model, not CFD.

For every collision primitive (sphere, cylinder, box) of the robot's links (not the tank), each physics
step: the submerged fraction ``s`` of its vertical extent below the free surface ``level``, buoyancy
``rho g V s`` upward and quadratic drag ``-1/2 rho C_d A s |v_r| v_r`` with ``v_r`` the velocity of its
centre relative to the towing current and ``A`` its area projected on the plane normal to ``v_r``;
both act at the centre (applyExternalForce, WORLD_FRAME). Constants: agsim_description
``config/water.yaml``. No added mass, waves, wake or shielding.
"""
import os
from dataclasses import dataclass

import numpy as np
import pybullet as pb
import yaml

from agsim_description import config_dir

TANK = "tank"


@dataclass
class WaterParams:
    enabled: bool = False
    level: float = 1.286
    density: float = 1000.0
    cd_sphere: float = 0.47
    cd_cylinder: float = 1.0
    cd_box: float = 1.05
    current: tuple = (0.0, 0.0, 0.0)
    g: float = 9.81

    @classmethod
    def load(cls, path=None, **overrides):
        """From water.yaml (agsim_description's by default), with keyword overrides (e.g. enabled=True)."""
        path = path or os.path.join(config_dir(), "water.yaml")
        with open(path, encoding="utf-8") as f:
            w = (yaml.safe_load(f) or {}).get("water", {})
        cd = w.get("drag_coefficient", {})
        p = cls(bool(w.get("enabled", False)), float(w.get("level", 1.286)), float(w.get("density", 1000.0)),
                float(cd.get("sphere", 0.47)), float(cd.get("cylinder", 1.0)), float(cd.get("box", 1.05)),
                tuple(float(x) for x in w.get("current", (0.0, 0.0, 0.0))))
        for k, v in overrides.items():
            if not hasattr(p, k):
                raise ValueError(f"water: unknown parameter '{k}'")
            setattr(p, k, v)
        if not (p.density > 0.0 and np.all(np.isfinite(p.current)) and len(p.current) == 3):
            raise ValueError(f"water: density must be > 0 and current a finite 3-vector (got {p.density}, "
                             f"{p.current})")
        return p


def volume(kind, size):
    if kind == "sphere":
        return 4.0 / 3.0 * np.pi * size[0] ** 3
    if kind == "cylinder":
        return np.pi * size[0] ** 2 * size[1]
    return float(np.prod(size))


def half_height(kind, size, R):
    """Half of the primitive's vertical (world z) extent; R: its world rotation."""
    if kind == "sphere":
        return size[0]
    if kind == "cylinder":
        c = abs(R[2, 2])
        return c * size[1] / 2.0 + size[0] * np.sqrt(max(0.0, 1.0 - c * c))
    return 0.5 * float(np.abs(R[2, :]) @ np.asarray(size))


def projected_area(kind, size, R, u):
    """Area projected on the plane normal to the unit vector ``u``."""
    if kind == "sphere":
        return np.pi * size[0] ** 2
    if kind == "cylinder":
        r, L = size
        c = abs(float(R[:, 2] @ u))
        return 2.0 * r * L * np.sqrt(max(0.0, 1.0 - c * c)) + np.pi * r * r * c
    a, b, h = size
    return float(np.abs(R.T @ u) @ np.array([b * h, a * h, a * b]))


def primitive_force(kind, size, R, centre, v, p):
    """World force (3,) of the water on one primitive at ``centre`` moving at ``v`` (WaterParams ``p``)."""
    hz = half_height(kind, size, R)
    s = float(np.clip((p.level - (centre[2] - hz)) / (2.0 * hz), 0.0, 1.0))
    if s == 0.0:
        return np.zeros(3)
    f = np.array([0.0, 0.0, p.density * p.g * volume(kind, size) * s])
    vr = np.asarray(v, float) - np.asarray(p.current, float)
    speed = float(np.linalg.norm(vr))
    if speed > 0.0:
        cd = {"sphere": p.cd_sphere, "cylinder": p.cd_cylinder}.get(kind, p.cd_box)
        f -= 0.5 * p.density * cd * projected_area(kind, size, R, vr / speed) * s * speed * vr
    return f


class Water:
    """Applies the water forces to a ``physics.Physics`` body before each step (``Physics.water``)."""

    def __init__(self, physics, urdf, params):
        self.p = params
        self.prims = []     # (link index, kind, size, 4x4 link->primitive)
        for name, link in urdf.links.items():
            if name == TANK or name not in physics.link_index or physics.link_index[name] < 0:
                continue
            for g in link.collisions:
                if g.kind in ("sphere", "cylinder", "box"):
                    self.prims.append((physics.link_index[name], g.kind, tuple(g.size), g.origin.matrix()))
        self.last_forces = []   # (link, world point, world force) of the last step

    def apply(self, physics):
        c, b, p = physics.client, physics.body, self.p
        out = []
        states = {}
        for link, kind, size, T in self.prims:
            if link not in states:
                st = pb.getLinkState(b, link, computeLinkVelocity=1, computeForwardKinematics=1, physicsClientId=c)
                Rl = np.array(pb.getMatrixFromQuaternion(st[5])).reshape(3, 3)
                states[link] = (np.array(st[0]), np.array(st[4]), Rl, np.array(st[6]), np.array(st[7]))
            com, org, Rl, v_com, w = states[link]
            R = Rl @ T[:3, :3]
            centre = org + Rl @ T[:3, 3]
            if centre[2] - half_height(kind, size, R) >= p.level:
                continue
            v = v_com + np.cross(w, centre - com)
            f = primitive_force(kind, size, R, centre, v, p)
            pb.applyExternalForce(b, link, f.tolist(), centre.tolist(), pb.WORLD_FRAME, physicsClientId=c)
            out.append((link, centre, f))
        self.last_forces = out
