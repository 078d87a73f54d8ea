"""The generated industrial_msgs classes are md5-identical to upstream's (ROS-Industrial industrial_core 0.7.x).

The expected sums are those of upstream's definitions (genmsg's md5 of industrial_core's own .msg/.srv files);
a mismatch means a field, a type or a constant differs and motoman_driver's clients could not talk to agsim.
"""
import industrial_msgs.msg as m
import industrial_msgs.srv as s
import pytest

UPSTREAM = {
    m.RobotStatus: "b733cb45a38101840b75c4c0d6093d19",
    m.TriState: "deb03829f3c2d0f1b647fa38d7087952",
    m.RobotMode: "24ac279e988b6b3db836e437e6ed1ba0",
    m.ServiceReturnCode: "85a4e241266be66b1e1426b03083a412",
    s.StopMotion: "50b1f38f75f5677e5692f3b3e7e1ea48",
    s.CmdJointTrajectory: "94fdf82abbbb1071bc31be1a2aea4fcd",
}


@pytest.mark.parametrize("cls", list(UPSTREAM), ids=lambda c: c._type)
def test_md5_equals_upstream(cls):
    assert cls._md5sum == UPSTREAM[cls]


def test_constants():
    """The constants a driver client compares against (TriState, RobotMode, ServiceReturnCode)."""
    assert (m.TriState.UNKNOWN, m.TriState.TRUE, m.TriState.FALSE) == (-1, 1, 0)
    assert (m.RobotMode.UNKNOWN, m.RobotMode.MANUAL, m.RobotMode.AUTO) == (-1, 1, 2)
    assert (m.ServiceReturnCode.SUCCESS, m.ServiceReturnCode.FAILURE) == (1, -1)
