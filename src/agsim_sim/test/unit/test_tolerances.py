"""tolerances.py against ros_controllers' tolerances_test.cpp (its tolerances.yaml values) and the validator's use."""
import numpy as np
import pytest

from agsim_motion import trajectory as tj
from agsim_sim.tolerances import JointToleranceSpec, SegmentTolerances, violated

# the peer's test/tolerances.yaml
CONSTRAINTS = {"goal_time": 1.0, "stopped_velocity_tolerance": 0.02,
               "foo_joint": {"trajectory": 0.05, "goal": 0.03}, "bar_joint": {"goal": 0.01},
               "baz_joint": {"trajectory": 1.0, "goal": 2.0}}
JOINTS = ["foo_joint", "bar_joint"]


def test_get_segment_tolerances():
    """peer: getSegmentTolerances (baz_joint is not a controller joint: ignored; unspecified = 0)."""
    t = SegmentTolerances.from_config(CONSTRAINTS, JOINTS)
    assert t.goal_time == 1.0
    np.testing.assert_array_equal(t.path, [[0.05, 0.0], [0, 0], [0, 0]])
    np.testing.assert_array_equal(t.goal, [[0.03, 0.01], [0.02, 0.02], [0, 0]])
    d = SegmentTolerances.from_config({}, JOINTS)      # defaults: nothing enforced, stopped velocity 0.01
    assert d.goal_time == 0.0 and (d.path == 0).all() and (d.goal[1] == 0.01).all()


def test_check_state_tolerance():
    """peer: CheckStateTolerance: only enforced (> 0) tolerances fail, on |error| > tolerance."""
    tol = np.array([[0.1, 0.0], [0.2, 0.0], [0.3, 0.0]])
    assert not violated(np.array([[0.1, 5.0], [-0.2, 5.0], [0.3, 5.0]]), tol).any()
    for row in range(3):
        e = np.zeros((3, 2))
        e[row, 0] = -(tol[row, 0] + 1e-9)
        np.testing.assert_array_equal(violated(e, tol), [True, False])


def test_update_state_and_segment_tolerances():
    """peer: UpdateStateTolerances / UpdateSegmentTolerances: > 0 replaces, < 0 removes, 0 keeps; goal time
    > 0 replaces, < 0 means 0, 0 keeps."""
    t = SegmentTolerances.from_config(CONSTRAINTS, JOINTS)
    u = t.updated([JointToleranceSpec("foo_joint", 0.5, -1.0, 0.7)], [JointToleranceSpec("bar_joint", -1.0, 0.0, 0.1)],
                  0.0)
    np.testing.assert_array_equal(u.path[:, 0], [0.5, 0.0, 0.7])
    np.testing.assert_array_equal(u.goal[:, 1], [0.0, 0.02, 0.1])
    np.testing.assert_array_equal(u.goal[:, 0], t.goal[:, 0])       # not named: unchanged
    assert u.goal_time == 1.0
    assert t.updated(goal_time_tolerance=2.5).goal_time == 2.5
    assert t.updated(goal_time_tolerance=-1.0).goal_time == 0.0
    np.testing.assert_array_equal(t.path, [[0.05, 0.0], [0, 0], [0, 0]])   # the defaults are not modified


def test_refusals_name_field_and_bound():
    t = SegmentTolerances.from_config(CONSTRAINTS, JOINTS)
    with pytest.raises(tj.TrajectoryError) as e:
        t.updated(goal_tolerance=[JointToleranceSpec("nope", 1.0)])
    assert e.value.code == tj.INVALID_JOINTS and "goal_tolerance[0].name" in e.value.message
    with pytest.raises(tj.TrajectoryError) as e:
        t.updated(goal_time_tolerance=float("inf"))
    assert e.value.code == tj.INVALID_GOAL and "goal_time_tolerance" in e.value.message


def test_path_and_goal_checks_of_the_controller():
    t = SegmentTolerances.from_config(CONSTRAINTS, JOINTS)
    np.testing.assert_array_equal(t.path_violated(np.array([0.06, 9.0]), np.zeros(2)), [True, False])
    np.testing.assert_array_equal(t.goal_violated(np.array([0.0, 0.0]), np.array([0.03, 0.0])), [True, False])
    assert "foo_joint position error 0.06 (tolerance 0.05)" in t.describe("path", 0, [0.06, 0], [0, 0])


def test_the_validator_reads_the_same_object():
    from agsim_description import load_model
    from agsim_sim.validate.dynamic import controller_tolerances
    m = load_model()
    a = controller_tolerances(m)
    b = SegmentTolerances.from_config(m.config.controller["constraints"], m.joint_names)
    np.testing.assert_array_equal(a.path, b.path)
    np.testing.assert_array_equal(a.goal, b.goal)
    assert a.goal_time == b.goal_time == 3.0
