"""agsim_sim.motoman: motoman_driver's acceptance rules, ROS-free, against the upstream texts and numbers."""
import pytest

from agsim_sim import motoman as mr

CFG = mr.load_config()
N = list(CFG.controller_joint_names)
Q0 = [0.0, 0.9494, 0.0, 2.3, 0.0, -1.5, 0.0]
CUR = (N, Q0, 100.0)


def traj(n=3, dq=0.1, vel=True, times=None):
    times = times or [0.5 * k for k in range(n)]
    pts = []
    for k, t in enumerate(times):
        q = [v + dq * k / max(1, n - 1) for v in Q0]
        pts.append(mr.Point(q, [0.05] * 7 if vel else [], [], t))
    return pts


def decide(points, names=N, state=mr.IDLE, enabled=True, current=CUR, command=None):
    return mr.on_trajectory(CFG, state, enabled, list(names), points, current, command, 100.0)


def test_config_numbers_are_upstreams():
    assert CFG.start_pos_tol == 1e-4 and CFG.pos_stale_time == 1.0 and CFG.goal_threshold == 0.01
    assert CFG.max_trajectory_time == 14400.0 and CFG.max_joints_per_point == 10 and CFG.min_buffer_size == 1
    assert N == ["joint_s", "joint_l", "joint_e", "joint_u", "joint_r", "joint_b", "joint_t"]
    assert CFG.velocity_limits["joint_t"] == pytest.approx(6.9813)


def test_config_refuses_bad_values_naming_them(tmp_path):
    with pytest.raises(ValueError, match="start_pos_tol must be finite and > 0"):
        mr.load_config(overrides={"start_pos_tol": -1.0})
    with pytest.raises(ValueError, match="unknown keys bogus"):
        mr.load_config(overrides={"bogus": 1})


def test_within_range_is_half_the_full_range():
    # isWithinRange: |a - b| <= full_range / 2 (utils.cpp:57)
    assert mr.within_range(["a"], [0.0], ["a"], [0.5e-4], 1e-4)
    assert not mr.within_range(["a"], [0.0], ["a"], [0.51e-4], 1e-4)
    assert not mr.within_range(["a", "b"], [0, 0], ["a", "c"], [0, 0], 1.0)       # not the same joint set
    assert mr.within_range(["a", "b"], [1, 2], ["b", "a"], [2, 1], 1e-9)          # order does not matter


def test_accepts_a_valid_trajectory_in_controller_order():
    pts = traj()
    d = decide(pts)
    assert d.action == "execute" and d.log == [] and len(d.points) == 3
    rev = list(reversed(N))
    pr = [mr.Point(list(reversed(p.positions)), list(reversed(p.velocities)), [], p.time) for p in pts]
    d2 = decide(pr, names=rev)
    assert d2.action == "execute" and [p.positions for p in d2.points] == [p.positions for p in pts]


def test_start_tolerance():
    pts = traj()
    pts[0].positions[3] += 0.4e-4        # within 5e-5
    assert decide(pts).action == "execute"
    pts[0].positions[3] += 0.2e-4        # 6e-5 > 5e-5
    d = decide(pts)
    assert d.action == "refuse" and d.log == [
        ("error", "Validation failed: Trajectory doesn't start at current position.")]


def test_missing_velocity_names_the_point():
    pts = traj()
    pts[1].velocities = []
    assert mr.first_error(decide(pts).log) == "Validation failed: Missing velocity data for trajectory pt 1"
    assert mr.first_error(decide(traj(vel=False)).log) == "Validation failed: Missing velocity data for trajectory pt 0"


def test_zero_time_after_the_first_point():
    pts = traj(times=[0.0, 0.5, 0.0])
    assert mr.first_error(decide(pts).log) == "Validation failed: Missing valid timestamp data for trajectory pt 2"


def test_time_not_after_previous_is_dropped_with_the_controller_warning():
    pts = traj(times=[0.0, 1.0, 0.8, 2.0], n=4)
    d = decide(pts)
    assert d.action == "execute" and [p.time for p in d.points] == [0.0, 1.0, 2.0]
    assert d.log == [("warn", "Warning: Group 0 - Time difference between endTrajData (800) and startTrajData (1000) "
                      "is 0 or less.")]


def test_velocity_limit_is_the_urdf_limit():
    pts = traj()
    pts[2].velocities[6] = 6.9813         # == limit: accepted (|v| > limit refuses)
    assert decide(pts).action == "execute"
    pts[2].velocities[6] = 6.99
    assert mr.first_error(decide(pts).log) == \
        "Validation failed: Max velocity exceeded for trajectory pt 2, joint 'joint_t'"


def test_order_of_checks_velocity_limit_before_missing_velocity():
    pts = traj()
    pts[0].velocities = []
    pts[2].velocities[0] = 3.0
    assert mr.first_error(decide(pts).log) == \
        "Validation failed: Max velocity exceeded for trajectory pt 2, joint 'joint_s'"


def test_nine_joint_trajectory_does_not_start_at_current_position():
    # the 9-joint plan sent to the arm's driver: the joint sets differ, so isWithinRange fails first
    names = ["xgantry_baselink", "ytrackplate_xgantry"] + N
    pts = [mr.Point([1.0, -0.25] + p.positions, [0.0, 0.0] + p.velocities, [], p.time) for p in traj()]
    assert mr.first_error(decide(pts, names=names).log) == mr.MSG_START


def test_not_enabled():
    d = decide(traj(), enabled=False)
    assert d.action == "refuse" and mr.first_error(d.log) == (
        "Failed to initialize MotoRos motion, trajectory execution ABORTED. If safe, call the 'robot_enable' service "
        "to (re-)enable Motoplus motion and retry.")


def test_streaming_refuses_a_new_trajectory_with_a_stop():
    d = decide(traj(), state=mr.STREAMING)
    assert d.action == "stop" and d.log == [
        ("error", "Trajectory splicing not yet implemented, stopping current motion.")]
    d = decide([], state=mr.STREAMING)
    assert d.action == "stop" and d.log == [("info", "Empty trajectory received, canceling current trajectory")]
    d = decide([])
    assert d.action == "ignore" and d.log == [
        ("info", "Empty trajectory received while in IDLE state, nothing is done")]


def test_moving_command_position_gives_3011():
    # the ROS side passes (start == feedback), the controller compares with its command: 3011
    cmd = [q + 0.01 for q in Q0]
    d = decide(traj(), command=cmd)
    assert d.action == "refuse" and d.log == [("error", "Aborting Trajectory.  Failed to send point (#0): Invalid "
                                               "message (3) : Trajectory start position doesn't match current robot "
                                               "position (3011)")]


def test_time_limit_3016_runs_the_accepted_prefix():
    pts = traj(n=4, times=[0.0, 1.0, 2.0, 14400.0])
    d = decide(pts)
    assert d.action == "execute" and len(d.points) == 3
    assert mr.first_error(d.log) == ("Aborting Trajectory.  Failed to send point (#3): Invalid message (3) : Invalid "
                                     "time data: exceeded maximum trajectory duration of 14400 sec "
                                     "(ros-industrial/motoman#244) (3016)")


def test_stale_check_as_upstream_writes_it():
    # (stamp - now) > pos_stale_time: only a FUTURE stamp fires (joint_trajectory_streamer.cpp:591)
    assert decide(traj(), current=(N, Q0, 50.0)).action == "execute"
    assert mr.first_error(decide(traj(), current=(N, Q0, 101.5)).log) == \
        "Validation failed: Can't get current robot position."


def test_missing_joint():
    names = N[:6] + ["other"]
    cur = (names, Q0, 100.0)
    assert mr.first_error(decide(traj(), names=names, current=cur).log) == \
        "Expected joint (joint_t) not found in JointTrajectory.  Aborting command."


def test_robot_status():
    st = mr.robot_status(False, "running", 0, False, 0.0, False, CFG)
    assert st == dict(mode=2, e_stopped=0, drives_powered=0, motion_possible=0, in_motion=0, in_error=0, error_code=0)
    st = mr.robot_status(True, "running", 0, True, 0.0, False, CFG)
    assert st["motion_possible"] == 1 and st["in_motion"] == 1 and st["drives_powered"] == 1
    assert mr.robot_status(True, "running", 0, False, 2e-3, False, CFG)["in_motion"] == 1
    assert mr.robot_status(True, "paused", 0, False, 0.0, False, CFG)["motion_possible"] == 0
    st = mr.robot_status(True, "fault", 17, False, 0.0, False, CFG)
    assert st["in_error"] == 1 and st["error_code"] == 17 and st["motion_possible"] == 0


def test_action_rules():
    a = mr.ActionRules(CFG)
    v, code, text, _ = a.goal("g0", N, traj(), 0.0, False, False, 0.0)
    assert (v, code, text) == ("reject", -1, "Waiting for (initial) feedback from controller")
    assert not a.feedback(N, Q0, mr.FALSE, 0.0)
    v, code, text, _ = a.goal("g1", N[:6], traj(), 0.0, False, False, 0.0)
    assert (v, code, text) == ("reject", -2, "Joint names do not match")
    v, code, text, _ = a.goal("g2", N, [], 0.0, False, False, 0.0)
    assert (v, code, text) == ("reject", -1, "Empty trajectory")
    v, _, _, log = a.goal("g3", N, traj(), 0.5, True, True, 0.0)
    assert v == "accept" and [t for _, t in log] == [
        "Ignoring goal time tolerance in action goal, may be supported in the future",
        "Ignoring goal tolerance in action, using paramater tolerance of 0.01 instead",
        "Ignoring goal path tolerance, option not supported by ROS-Industrial drivers"]
    last = traj()[-1].positions
    assert not a.feedback(N, last, mr.FALSE, 0.1)          # before half the duration, not moved yet
    a.status(mr.TRUE)
    assert not a.feedback(N, last, mr.TRUE, 0.2)           # still moving
    off = list(last)
    off[0] += 0.0051                                        # > goal_threshold / 2
    assert not a.feedback(N, off, mr.FALSE, 0.3)
    assert a.feedback(N, last, mr.FALSE, 0.4) and a.active is None
    v, _, _, log = a.goal("g4", N, traj(), 0.0, False, False, 0.5)
    v, _, _, log = a.goal("g5", N, traj(), 0.0, False, False, 0.5)
    assert log == [("warn", "Received new goal, canceling current goal")]
    assert not a.cancel("g4") and a.cancel("g5")
    a.goal("g6", N, traj(), 0.0, False, False, 0.5)
    assert a.watchdog(1.0) is None
    assert a.watchdog(1.6) == "Aborting goal because we haven't heard from the controller in 1 seconds"
    assert not a.controller_alive and a.active is None
    # with wall time given: both clocks must have run watchdog_period without feedback
    a.feedback(N, Q0, mr.FALSE, 2.0, wall=10.0)
    a.goal("g7", N, traj(), 0.0, False, False, 2.0)
    assert a.watchdog(3.5, wall=10.1) is None and a.active == "g7"
    assert a.watchdog(3.5, wall=11.2) == "Aborting goal because we haven't heard from the controller in 1 seconds"


def test_enable_disable_texts():
    assert mr.enable_reply(True) == (True, "Motoman robot is now enabled and will accept motion commands.")
    assert mr.enable_reply(False) == (False, "Motoman robot was NOT enabled. Please re-examine and retry.")
    assert mr.disable_reply(True) == (True, "Motoman robot is now disabled and will NOT accept motion commands.")
