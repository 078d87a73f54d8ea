"""The one obstacle type of agsim: a shape_msgs/SolidPrimitive in a world pose (ROS-free).

``Obstacle(kind, dimensions, position, orientation, name)``: kind ``box`` (dimensions [x, y, z], full sizes),
``sphere`` ([radius]) or ``cylinder`` ([height, radius], axis z of its pose), in SolidPrimitive's order; the
pose is a position and a unit quaternion (x, y, z, w) in the world frame. The kind may also be given as the
SolidPrimitive type number (BOX 1, SPHERE 2, CYLINDER 3). ``from_msg`` / ``to_msg`` read and write
shape_msgs/SolidPrimitive + geometry_msgs/Pose (the message modules are imported only there), ``parse`` reads
the command-line syntax (:data:`SYNTAX`).
"""
import math
from dataclasses import dataclass

import numpy as np

BOX, SPHERE, CYLINDER = 1, 2, 3  # shape_msgs/SolidPrimitive
KINDS = {"box": BOX, "sphere": SPHERE, "cylinder": CYLINDER}
_NAMES = {v: k for k, v in KINDS.items()}
#: the dimensions of each kind, in SolidPrimitive's order
DIMENSIONS = {"box": ("x", "y", "z"), "sphere": ("radius",), "cylinder": ("height", "radius")}
#: the command-line syntax (``validate --obstacle``, the validation service's ``obstacles`` parameter)
SYNTAX = ("'box:x,y,z,sx,sy,sz' | 'sphere:x,y,z,r' | 'cylinder:x,y,z,r,length' (world frame, m; the cylinder's "
          "axis is z), then optionally ':rpy=roll,pitch,yaw' (rad, fixed axes x-y-z as URDF) or "
          "':quat=x,y,z,w' for a rotated pose, and '@name'; e.g. 'box:1.9,-2,1.5,0.1,0.6,0.6:rpy=0,0,0.5@crate'")
_CLI_FIELDS = {"box": ("x", "y", "z", "sx", "sy", "sz"), "sphere": ("x", "y", "z", "r"),
               "cylinder": ("x", "y", "z", "r", "length")}


def quat_to_matrix(q):
    """Rotation matrix (3, 3) of a quaternion (x, y, z, w)."""
    x, y, z, w = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def rpy_to_quat(roll, pitch, yaw):
    """Quaternion (x, y, z, w) of fixed-axis roll, pitch, yaw (R = Rz(yaw) Ry(pitch) Rx(roll), as URDF)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


@dataclass
class Obstacle:
    """A fixed primitive in the world frame (see the module's docstring); checked on creation (ValueError naming
    the field)."""
    kind: object                   # 'box' | 'sphere' | 'cylinder' (or SolidPrimitive's BOX / SPHERE / CYLINDER)
    dimensions: tuple
    position: tuple = (0.0, 0.0, 0.0)
    orientation: tuple = (0.0, 0.0, 0.0, 1.0)
    name: str = ""

    def __post_init__(self):
        who = f"obstacle {self.name!r}" if self.name else "obstacle"
        kind = self.kind
        if isinstance(kind, (int, np.integer)) and not isinstance(kind, bool):
            if int(kind) not in _NAMES:
                raise ValueError(f"{who}: type must be 1 (BOX), 2 (SPHERE) or 3 (CYLINDER), got {kind}")
            kind = _NAMES[int(kind)]
        kind = str(kind).strip().lower()
        if kind not in KINDS:
            raise ValueError(f"{who}: kind must be one of box, sphere, cylinder (got {self.kind!r})")
        self.kind = kind
        fields = DIMENSIONS[kind]
        try:
            dims = np.asarray(self.dimensions, float).ravel()
        except (TypeError, ValueError):
            raise ValueError(f"{who}: dimensions must be numbers, got {self.dimensions!r}") from None
        if dims.size != len(fields):
            raise ValueError(f"{who}: a {kind} has {len(fields)} dimensions ({', '.join(fields)}), got {dims.size}")
        for f, v in zip(fields, dims):
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{who}: dimensions.{f} must be finite and > 0 (got {v:g})")
        try:
            pos = np.asarray(self.position, float).ravel()
            quat = np.asarray(self.orientation, float).ravel()
        except (TypeError, ValueError):
            raise ValueError(f"{who}: position and orientation must be numbers") from None
        if pos.size != 3:
            raise ValueError(f"{who}: position must have 3 values (x, y, z), got {pos.size}")
        for f, v in zip("xyz", pos):
            if not math.isfinite(v):
                raise ValueError(f"{who}: position.{f} must be finite (got {v:g})")
        if quat.size != 4 or not np.all(np.isfinite(quat)) or np.linalg.norm(quat) < 1e-9:
            raise ValueError(f"{who}: orientation must be a finite non-zero quaternion (x, y, z, w), got "
                             f"{quat.tolist()}")
        self.dimensions = tuple(float(v) for v in dims)
        self.position = tuple(float(v) for v in pos)
        self.orientation = tuple(float(v) for v in quat / np.linalg.norm(quat))

    @property
    def type(self):
        """shape_msgs/SolidPrimitive's type number."""
        return KINDS[self.kind]

    @property
    def rotation(self):
        """Rotation matrix (3, 3) of the pose."""
        return quat_to_matrix(self.orientation)

    @property
    def rotated(self):
        """True unless the orientation is the identity (within 1e-12)."""
        return abs(abs(self.orientation[3]) - 1.0) > 1e-12

    def to_dict(self):
        return {"kind": self.kind, "dimensions": list(self.dimensions), "position": list(self.position),
                "orientation": list(self.orientation), "name": self.name}

    @classmethod
    def from_dict(cls, d):
        """From :meth:`to_dict`'s form."""
        if not isinstance(d, dict):
            raise ValueError(f"obstacle: expected a mapping, got {type(d).__name__}")
        unknown = set(d) - {"kind", "type", "dimensions", "position", "orientation", "name"}
        if unknown:
            raise ValueError(f"obstacle: unknown field(s) {', '.join(sorted(unknown))}")
        for f in ("dimensions",):
            if f not in d:
                raise ValueError(f"obstacle: missing field {f}")
        return cls(d.get("kind", d.get("type")), d["dimensions"], d.get("position", (0.0, 0.0, 0.0)),
                   d.get("orientation", (0.0, 0.0, 0.0, 1.0)), d.get("name", ""))

    def to_msg(self):
        """(shape_msgs/SolidPrimitive, geometry_msgs/Pose)."""
        from geometry_msgs.msg import Point, Pose, Quaternion
        from shape_msgs.msg import SolidPrimitive
        x, y, z, w = self.orientation
        return (SolidPrimitive(type=self.type, dimensions=list(self.dimensions)),
                Pose(position=Point(*self.position), orientation=Quaternion(x, y, z, w)))


def from_msg(primitive, pose, name=""):
    """An Obstacle from a shape_msgs/SolidPrimitive and a geometry_msgs/Pose (or look-alikes); an all-zero
    orientation (an unset Pose) is the identity."""
    p, o = pose.position, pose.orientation
    quat = (o.x, o.y, o.z, o.w)
    if all(v == 0 for v in quat):
        quat = (0.0, 0.0, 0.0, 1.0)
    return Obstacle(int(primitive.type), tuple(primitive.dimensions), (p.x, p.y, p.z), quat, name)


def parse(text, index=0):
    """An Obstacle from the command-line syntax :data:`SYNTAX` (default name ``obstacle<index>``)."""
    src = str(text)
    name = f"obstacle{index}"
    if "@" in src:
        src, name = src.split("@", 1)
        name = name.strip()
        if not name:
            raise ValueError(f"obstacle {text!r}: the name after '@' is empty")
    kind, _, rest = src.partition(":")
    kind = kind.strip().lower()
    if kind not in KINDS:
        raise ValueError(f"obstacle {text!r}: kind must be one of box, sphere, cylinder (e.g. box:x,y,z,sx,sy,sz)")
    parts = rest.split(":")
    numbers, extras = parts[0], parts[1:]
    fields = _CLI_FIELDS[kind]
    vals = [v.strip() for v in numbers.split(",")] if numbers.strip() else []
    if len(vals) != len(fields):
        raise ValueError(f"obstacle {text!r}: {kind} takes {len(fields)} numbers ({','.join(fields)}), got "
                         f"{len(vals)}")
    nums = []
    for f, v in zip(fields, vals):
        try:
            x = float(v)
        except ValueError:
            raise ValueError(f"obstacle {text!r}: {f} must be a number (got {v!r})") from None
        if not math.isfinite(x) or (f not in "xyz" and x <= 0):
            raise ValueError(f"obstacle {text!r}: {f} must be finite" + ("" if f in "xyz" else " and > 0")
                             + f" (got {v})")
        nums.append(x)
    quat = (0.0, 0.0, 0.0, 1.0)
    if len(extras) > 1:
        raise ValueError(f"obstacle {text!r}: at most one rotation (':rpy=...' or ':quat=...')")
    for e in extras:
        key, eq, val = e.partition("=")
        key = key.strip().lower()
        n = {"rpy": 3, "quat": 4}.get(key)
        if not eq or n is None:
            raise ValueError(f"obstacle {text!r}: a rotation is ':rpy=roll,pitch,yaw' or ':quat=x,y,z,w' (got "
                             f"{e!r})")
        try:
            r = [float(v) for v in val.split(",")]
        except ValueError:
            raise ValueError(f"obstacle {text!r}: {key} must be {n} numbers (got {val!r})") from None
        if len(r) != n or not all(math.isfinite(v) for v in r):
            raise ValueError(f"obstacle {text!r}: {key} must be {n} finite numbers (got {val!r})")
        if key == "quat" and math.sqrt(sum(v * v for v in r)) < 1e-9:
            raise ValueError(f"obstacle {text!r}: quat must not be zero")
        quat = rpy_to_quat(*r) if key == "rpy" else tuple(r)
    size = nums[3:]
    dims = (size[1], size[0]) if kind == "cylinder" else tuple(size)   # SolidPrimitive: [height, radius]
    return Obstacle(kind, dims, tuple(nums[:3]), quat, name)
