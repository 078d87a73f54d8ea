"""The sim node's own JointState serialisation (sim_node.JointStateOut) against genpy's of the same message."""
import io

import numpy as np
import rospy
from sensor_msgs.msg import JointState

from agsim_sim.sim_node import JointStateOut

NAMES = ["xgantry_baselink", "ytrackplate_xgantry", "joint_s", "joint_l", "joint_e", "joint_u", "joint_r",
         "joint_b", "joint_t"]


def _bytes(msg):
    b = io.BytesIO()
    msg.serialize(b)
    return b.getvalue()


def test_joint_state_bytes_are_genpys():
    rng = np.random.default_rng(5)
    fast = JointStateOut(NAMES)
    for k, frame in enumerate(("", "world", "wörld")):
        q, qd, tau = rng.normal(size=(3, len(NAMES))) * [[1.0], [1e-3], [1e3]]
        fast.header.seq, fast.header.frame_id = 7 + k, frame
        fast.header.stamp = rospy.Time(12 + k, 345678901)
        fast.position, fast.velocity, fast.effort = q, qd, tau
        ref = JointState(name=list(NAMES), position=q.tolist(), velocity=qd.tolist(), effort=tau.tolist())
        ref.header.seq, ref.header.stamp, ref.header.frame_id = fast.header.seq, fast.header.stamp, frame
        data = _bytes(fast)
        assert data == _bytes(ref)
        back = JointState().deserialize(data)
        assert back.name == NAMES and back.header.stamp == fast.header.stamp
        np.testing.assert_array_equal(back.position, q)
        np.testing.assert_array_equal(back.effort, tau)
    # empty arrays (a message with names only) too
    fast.position = fast.velocity = fast.effort = np.zeros(0)
    assert _bytes(fast) == _bytes(JointState(header=fast.header, name=list(NAMES)))
