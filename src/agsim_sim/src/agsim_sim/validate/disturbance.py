"""Disturbances for the validator's dynamic check: ``validate PLAN --disturbance FILE``.

FILE is YAML: a list of body wrenches (or a mapping with a ``wrenches:`` list), each with the fields of
Gazebo's ``gazebo_msgs/ApplyBodyWrench`` request, times in s from the plan's start (or ``{secs, nsecs}``
as ``rosservice call`` prints them)::

    wrenches:
      - body_name: arm_gantry::xystagelink_t      # a link, optionally model::link
        reference_frame: ""                       # "" / world / map: world axes; else a link's axes
        reference_point: {x: 0, y: 0, z: 0}       # m; reference_point x force adds torque
        wrench: {force: {x: 0, y: 0, z: -20}, torque: {x: 0, y: 0, z: 0}}
        start_time: 3.0                           # s (default 0: at once)
        duration: -1                              # s (< 0: to the end, 0: nothing, default -1)

The wrenches are applied by the ROS-free simulator's facility (``agsim_sim.physics.make_wrench`` /
``Physics.add_wrench``) with Gazebo's semantics, as ``/sim/apply_body_wrench`` applies them.
A bad file raises ``DisturbanceError`` naming the entry and the field.
"""
import math
from dataclasses import dataclass
from typing import Optional, Tuple

import yaml

WORLD_FRAMES = ("", "world", "map", "/map")   # as agsim_sim.wrench_service reads reference_frame
FIELDS = ("body_name", "reference_frame", "reference_point", "wrench", "start_time", "duration")


class DisturbanceError(ValueError):
    """A disturbance file that cannot be used; the message names the entry and the field."""


@dataclass
class WrenchSpec:
    """One body wrench of a disturbance file (world link names resolved later against the simulator)."""
    body_name: str
    reference_frame: str
    reference_point: Tuple[float, float, float]
    force: Tuple[float, float, float]
    torque: Tuple[float, float, float]
    start_time: float
    duration: float

    @property
    def link(self):
        return self.body_name.split("::", 1)[-1]

    @property
    def frame_link(self) -> Optional[str]:
        return None if self.reference_frame in WORLD_FRAMES else self.reference_frame.split("::", 1)[-1]

    def to_dict(self, dt=0.0):
        """JSON form: what pushed, and when it acts (``end_time`` None: to the end of the run)."""
        end = None if self.duration < 0 else self.start_time + max(self.duration, dt)
        return {"body_name": self.body_name, "reference_frame": self.reference_frame or "world",
                "reference_point": list(self.reference_point), "force": list(self.force),
                "torque": list(self.torque), "start_time": self.start_time, "duration": self.duration,
                "end_time": end, "active": self.duration != 0}


def _where(i, field):
    return f"wrenches[{i}].{field}"


def _number(v, where):
    if isinstance(v, dict):  # a rospy Time/Duration as rosservice prints it
        extra = set(v) - {"secs", "nsecs"}
        if extra:
            raise DisturbanceError(f"{where}: unknown key(s) {sorted(extra)} (a number of s, or secs/nsecs)")
        v = _number(v.get("secs", 0), where) + 1e-9 * _number(v.get("nsecs", 0), where)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise DisturbanceError(f"{where}: expected a number, got {v!r}")
    if not math.isfinite(v):
        raise DisturbanceError(f"{where}: must be finite (got {v})")
    return float(v)


def _vector(v, where):
    if v is None:
        return (0.0, 0.0, 0.0)
    if isinstance(v, (list, tuple)) and len(v) == 3:
        return tuple(_number(x, f"{where}[{k}]") for k, x in enumerate(v))
    if isinstance(v, dict):
        extra = set(v) - {"x", "y", "z"}
        if extra:
            raise DisturbanceError(f"{where}: unknown key(s) {sorted(extra)} (expected x, y, z)")
        return tuple(_number(v.get(k, 0.0), f"{where}.{k}") for k in "xyz")
    raise DisturbanceError(f"{where}: expected {{x, y, z}} or a list of 3 numbers, got {v!r}")


def parse(data, link_names=None, model_name="arm_gantry"):
    """WrenchSpec list from the parsed YAML; ``link_names``: the links a body or frame may name."""
    if isinstance(data, dict):
        extra = set(data) - {"wrenches"}
        if extra:
            raise DisturbanceError(f"unknown top-level key(s) {sorted(extra)} (expected 'wrenches')")
        data = data.get("wrenches")
    if not isinstance(data, list) or not data:
        raise DisturbanceError("wrenches: expected a non-empty list of body wrenches")
    out = []
    for i, e in enumerate(data):
        if not isinstance(e, dict):
            raise DisturbanceError(f"wrenches[{i}]: expected a mapping with {', '.join(FIELDS)}")
        extra = set(e) - set(FIELDS)
        if extra:
            raise DisturbanceError(f"{_where(i, sorted(extra)[0])}: unknown field (fields: {', '.join(FIELDS)})")
        names = {}
        for fld in ("body_name", "reference_frame"):
            v = e.get(fld, "" if fld == "reference_frame" else None)
            if not isinstance(v, str) or (fld == "body_name" and not v):
                raise DisturbanceError(f"{_where(i, fld)}: expected a link name, got {v!r}")
            if v and fld == "reference_frame" and v in WORLD_FRAMES:
                names[fld] = v
                continue
            if "::" in v:
                model, short = v.split("::", 1)
                if model != model_name:
                    raise DisturbanceError(f"{_where(i, fld)}: unknown model '{model}' (the model is '{model_name}')")
            else:
                short = v
            if link_names is not None and short and short not in link_names:
                raise DisturbanceError(f"{_where(i, fld)}: unknown body '{v}' (a link of {model_name}, e.g. "
                                       f"{model_name}::xystagelink_t)")
            names[fld] = v
        w = e.get("wrench")
        if not isinstance(w, dict) or not w or set(w) - {"force", "torque"}:
            raise DisturbanceError(f"{_where(i, 'wrench')}: expected a mapping with force and/or torque, got {w!r}")
        force = _vector(w.get("force"), _where(i, "wrench.force"))
        torque = _vector(w.get("torque"), _where(i, "wrench.torque"))
        point = _vector(e.get("reference_point"), _where(i, "reference_point"))
        start = _number(e.get("start_time", 0.0), _where(i, "start_time"))
        dur = _number(e.get("duration", -1.0), _where(i, "duration"))
        out.append(WrenchSpec(names["body_name"], names["reference_frame"], point, force, torque, start, dur))
    return out


def load(path, link_names=None, model_name="arm_gantry"):
    """WrenchSpec list from a YAML file; DisturbanceError (naming the field) when it is unusable."""
    try:
        with open(path, encoding="utf-8") as f:
            data = yaml.safe_load(f)
    except OSError as e:
        raise DisturbanceError(f"cannot read {path}: {e.strerror}") from None
    except yaml.YAMLError as e:
        raise DisturbanceError(f"not YAML: {e}".splitlines()[0]) from None
    return parse(data, link_names, model_name)


def apply(sim, specs):
    """Schedule ``specs`` on ``sim`` (agsim_sim.sim.Simulator) from its current time through the physics'
    wrench facility; returns the BodyWrenches (None where the duration is 0)."""
    from agsim_sim.physics import make_wrench
    ph = sim.physics
    out = []
    for s in specs:
        frame = None if s.frame_link is None else ph.link_index[s.frame_link]
        w = make_wrench(ph.link_index[s.link], s.force, s.torque, s.reference_point, sim.t_ns, sim.dt_ns,
                        sim.t_ns + int(round(s.start_time * 1e9)),
                        -1 if s.duration < 0 else int(round(s.duration * 1e9)), frame)
        ph.add_wrench(w)
        out.append(w)
    return out


def describe(specs):
    """One line per wrench: what pushes, where, and when."""
    lines = []
    for s in specs:
        d = s.to_dict()
        f = math.sqrt(sum(x * x for x in s.force))
        when = "until the end" if d["end_time"] is None else f"until t = {d['end_time']:g} s"
        if s.duration == 0:
            when = "duration 0: not applied"
        lines.append(f"{s.body_name}: force {list(s.force)} N (|F| {f:.3g} N), torque {list(s.torque)} N m at "
                     f"{list(s.reference_point)} in {s.reference_frame or 'world'}, from t = {s.start_time:g} s {when}")
    return lines
