"""The generated control_msgs classes are md5-identical to upstream's (ROS 1 kinetic-devel line).

The expected sums are upstream's published ones (``rosmsg md5`` on an upstream install); a mismatch means a
field, a type or a constant differs and no upstream client (MoveIt, rqt_joint_trajectory_controller,
motoman_driver) could talk to agsim.
"""
import control_msgs.msg as m
import control_msgs.srv as s
import pytest

UPSTREAM = {
    m.FollowJointTrajectoryAction: "bc4f9b743838566551c0390c65f1a248",
    m.FollowJointTrajectoryActionGoal: "cff5c1d533bf2f82dd0138d57f4304bb",
    m.FollowJointTrajectoryActionResult: "c4fb3b000dc9da4fd99699380efcc5d9",
    m.FollowJointTrajectoryActionFeedback: "d8920dc4eae9fc107e00999cce4be641",
    m.JointTrajectoryControllerState: "10817c60c2486ef6b33e97dcd87f4474",
    m.JointTolerance: "f544fe9c16cf04547e135dd6063ff5be",
    s.QueryTrajectoryState: "ec93cdecbd8062d761aa52b7c90cd44b",
}


@pytest.mark.parametrize("cls", list(UPSTREAM), ids=lambda c: c._type)
def test_md5_equals_upstream(cls):
    assert cls._md5sum == UPSTREAM[cls]


def test_result_has_no_agsim_extension():
    """The result is exactly error_code + error_string (contacts are on /sim/contacts, not in the result)."""
    assert m.FollowJointTrajectoryResult.__slots__ == ["error_code", "error_string"]
    assert m.FollowJointTrajectoryResult.GOAL_TOLERANCE_VIOLATED == -5
