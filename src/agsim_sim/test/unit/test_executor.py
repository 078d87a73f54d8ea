"""agsim_sim.executor's ROS-free parts: the controller list (MoveIt's format), splitting a plan across controllers
(with motoman_driver's exact-group rule) and the sub-trajectories; the shipped gantry + SIA10D configuration."""
import os

import pytest
import yaml

from agsim_sim import executor as ex

JOINTS = ["xgantry_baselink", "ytrackplate_xgantry", "joint_s", "joint_l", "joint_e", "joint_u", "joint_r",
          "joint_b", "joint_t"]
CONFIG = os.path.join(os.path.dirname(__file__), "..", "..", "config", "controllers_gantry_sia10d.yaml")


def pair():
    with open(CONFIG, encoding="utf-8") as f:
        return ex.parse_controller_list(yaml.safe_load(f)["controller_list"])


def test_default_is_the_sims_one_controller():
    (c,) = ex.default_controllers()
    assert c.action == ex.SIM_ACTION == "/arm_gantry_controller/follow_joint_trajectory"
    assert c.joints == JOINTS and c.default and c.semantics == "jtc"


def test_gantry_sia10d_config_splits_a_9_joint_plan():
    cs = pair()
    assert [c.action for c in cs] == ["/gantry_controller/follow_joint_trajectory", "/sia10d/joint_trajectory_action"]
    parts = ex.split_joints(cs, JOINTS)
    assert parts == {0: [0, 1], 1: [2, 3, 4, 5, 6, 7, 8]}
    # plan columns in another order go to the same controllers
    shuffled = JOINTS[::-1]
    parts = ex.split_joints(cs, shuffled)
    assert sorted(shuffled[k] for k in parts[0]) == sorted(JOINTS[:2])


def test_motoman_group_must_be_complete():
    with pytest.raises(ValueError, match="sia10d.*lacks joint_t"):
        ex.split_joints(pair(), JOINTS[:-1])
    # a gantry-only plan needs only the JTC
    assert ex.split_joints(pair(), JOINTS[:2]) == {0: [0, 1]}


def test_unserved_joint_and_default_preference():
    cs = ex.parse_controller_list([
        {"name": "a", "joints": JOINTS[:3]},
        {"name": "b", "joints": JOINTS, "default": True}])
    assert ex.split_joints(cs, JOINTS) == {1: list(range(9))}   # the default controller wins a shared joint
    with pytest.raises(ValueError, match="no controller serves joint_x"):
        ex.split_joints(cs, JOINTS[:2] + ["joint_x"])


@pytest.mark.parametrize("entries, needle", [
    ([], "non-empty list"),
    ([{"joints": JOINTS}], r"\[0\]\.name"),
    ([{"name": "a", "type": "GripperCommand", "joints": JOINTS}], r"\[0\]\.type"),
    ([{"name": "a", "joints": []}], r"\[0\]\.joints"),
    ([{"name": "a", "joints": ["j", "j"]}], "duplicates"),
    ([{"name": "a", "joints": JOINTS, "semantics": "ur"}], r"\[0\]\.semantics"),
])
def test_bad_controller_list_names_the_field(entries, needle):
    with pytest.raises(ValueError, match=needle):
        ex.parse_controller_list(entries)


def test_sub_trajectory_keeps_times_and_columns():
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    import rospy
    msg = JointTrajectory(joint_names=list(JOINTS))
    for k in range(3):
        msg.points.append(JointTrajectoryPoint(positions=[k + 0.1 * j for j in range(9)],
                                               velocities=[float(j) for j in range(9)],
                                               time_from_start=rospy.Duration.from_sec(0.5 * k)))
    sub = ex.sub_trajectory(msg, [2, 0])
    assert sub.joint_names == ["joint_s", "xgantry_baselink"]
    assert [p.time_from_start.to_sec() for p in sub.points] == [0.0, 0.5, 1.0]
    assert sub.points[2].positions == [2.2, 2.0] and sub.points[1].velocities == [2.0, 0.0]
    assert sub.points[0].accelerations == []


def test_outcome_summary_names_code_errors_and_parts():
    o = ex.Outcome(False, ex.PEER_DIED, "PEER_DIED", "simulator (/sim/status) silent for 3.1 s", duration=5.0,
                   parts=[ex.Part("arm_gantry_controller", ex.SIM_ACTION, JOINTS, "ACTIVE")])
    s = o.summary()
    assert s.startswith("FAILED PEER_DIED (simulator") and "arm_gantry_controller: ACTIVE" in s
    assert o.to_dict()["parts"][0]["state"] == "ACTIVE"
