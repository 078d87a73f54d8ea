"""The one obstacle type: the command-line syntax (with rotations), dicts, and shape_msgs/geometry_msgs."""
import math

import numpy as np
import pytest

from agsim_motion.obstacles import BOX, CYLINDER, SPHERE, Obstacle, from_msg, parse, quat_to_matrix, rpy_to_quat


def test_parse_the_validator_syntax():
    b = parse("box:1,2,3,0.1,0.2,0.3@crate")
    assert (b.kind, b.type, b.dimensions, b.position, b.orientation, b.name) == \
        ("box", BOX, (0.1, 0.2, 0.3), (1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 1.0), "crate")
    s = parse("sphere:0,0,1,0.25", 3)
    assert s.type == SPHERE and s.dimensions == (0.25,) and s.name == "obstacle3"
    c = parse("cylinder:0,0,1,0.05,0.8")                   # the CLI's r, length -> SolidPrimitive's [height, radius]
    assert c.type == CYLINDER and c.dimensions == (0.8, 0.05)


def test_parse_rotations():
    r = parse("box:0,0,0,1,1,1:rpy=0,0,1.5707963267948966")
    assert np.allclose(quat_to_matrix(r.orientation) @ [1, 0, 0], [0, 1, 0])
    q = parse("box:0,0,0,1,1,1:quat=0,0,2,0")               # normalised
    assert np.allclose(q.orientation, (0, 0, 1, 0)) and q.rotated
    # rpy: fixed axes x-y-z, R = Rz Ry Rx (URDF)
    roll, pitch, yaw = 0.3, -0.4, 1.1
    Rx = np.array([[1, 0, 0], [0, math.cos(roll), -math.sin(roll)], [0, math.sin(roll), math.cos(roll)]])
    Ry = np.array([[math.cos(pitch), 0, math.sin(pitch)], [0, 1, 0], [-math.sin(pitch), 0, math.cos(pitch)]])
    Rz = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
    assert np.allclose(quat_to_matrix(rpy_to_quat(roll, pitch, yaw)), Rz @ Ry @ Rx)


@pytest.mark.parametrize("text,field", [
    ("box:1,2,3", "box takes 6 numbers"), ("cone:1,2,3,4", "kind"), ("sphere:0,0,0,-1", "r must be finite and > 0"),
    ("cylinder:0,0,0,0.1,nan", "length must be finite"), ("box:0,0,x,1,1,1", "z must be a number"),
    ("box:0,0,0,1,1,1:rpy=1,2", "rpy must be 3"), ("box:0,0,0,1,1,1:spin=1", "a rotation is"),
    ("box:0,0,0,1,1,1:quat=0,0,0,0", "quat must not be zero"), ("sphere:0,0,0,1@", "name after '@' is empty")])
def test_bad_text_is_refused_naming_the_field(text, field):
    with pytest.raises(ValueError, match=field):
        parse(text)


def test_dict_round_trip_and_refusals():
    o = Obstacle("cylinder", (0.8, 0.05), (1.0, -2.0, 1.5), (0.0, 0.6, 0.0, 0.8), name="post")
    assert Obstacle.from_dict(o.to_dict()) == o
    with pytest.raises(ValueError, match="unknown field"):
        Obstacle.from_dict({"kind": "box", "dimensions": [1, 1, 1], "centre": [0, 0, 0]})
    with pytest.raises(ValueError, match="dimensions.y"):
        Obstacle("box", (1, 0, 1))
    with pytest.raises(ValueError, match="type must be"):
        Obstacle(7, (1.0,))


def test_messages_round_trip():
    pytest.importorskip("shape_msgs.msg")
    o = Obstacle("box", (0.1, 0.2, 0.3), (1.0, 2.0, 3.0), (0.0, 0.0, 0.6, 0.8), name="crate")
    prim, pose = o.to_msg()
    assert prim.type == prim.BOX and list(prim.dimensions) == [0.1, 0.2, 0.3]
    back = from_msg(prim, pose, "crate")
    assert back.name == "crate" and np.allclose(back.orientation, o.orientation) and back.position == o.position
    pose.orientation.w = 0.0
    pose.orientation.z = 0.0
    assert from_msg(prim, pose).orientation == (0.0, 0.0, 0.0, 1.0)   # an unset Pose: identity
