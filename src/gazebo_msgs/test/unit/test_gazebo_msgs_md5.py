"""The generated gazebo_msgs services are md5-identical to upstream's (ROS 1 noetic-devel).

The expected sums were computed with genmsg (gentools.compute_md5) from upstream's own
gazebo_msgs/srv/ApplyBodyWrench.srv and BodyRequest.srv (ros-simulation/gazebo_ros_pkgs, noetic-devel);
a mismatch means a field or a type differs and a Gazebo-era client could not call agsim.
"""
import gazebo_msgs.srv as s
import pytest

UPSTREAM = {
    s.ApplyBodyWrench: "585b9f9618aa0581b207e2f2d90866bc",
    s.BodyRequest: "5eade9afe7f232d78005bd0cafeab755",
}


@pytest.mark.parametrize("cls", list(UPSTREAM), ids=lambda c: c._type)
def test_md5_equals_upstream(cls):
    assert cls._md5sum == UPSTREAM[cls]


def test_fields():
    assert s.ApplyBodyWrenchRequest.__slots__ == ["body_name", "reference_frame", "reference_point", "wrench",
                                                  "start_time", "duration"]
    assert s.ApplyBodyWrenchResponse.__slots__ == ["success", "status_message"]
    assert s.BodyRequestRequest.__slots__ == ["body_name"]
