"""Image of the executed end-effector path in RViz, offscreen (agsim_description.offscreen: Xvfb + RViz).

A private rosmaster (never someone else's), robot_state_publisher with the robot at the plan's last
configuration, and a MarkerArray on /agsim/markers: the planned EE path (blue), the executed one
(orange), start/end, collisions (red), workspace bounds and obstacles. When RViz cannot run (no
Xvfb, no display tools, no offscreen module), falls back to the matplotlib 3D view.
"""
import os
import sys
import tempfile
import threading

import numpy as np
import yaml


def ee_path_image(rep, path, model, timeout=60.0):
    """Write the image; returns how it was made ('rviz' or 'matplotlib 3D (reason)')."""
    from agsim_sim.validate.plot import plot_ee_path
    try:
        _rviz_image(rep, path, model, timeout)
        return "rviz (offscreen)"
    except Exception as e:  # any failure of the external tools: still give the user a picture
        plot_ee_path(rep, path)
        return f"matplotlib 3D (RViz unavailable: {type(e).__name__}: {e})"


def _markers(rep):
    from geometry_msgs.msg import Point
    from std_msgs.msg import ColorRGBA
    from visualization_msgs.msg import Marker, MarkerArray
    out = MarkerArray()

    def marker(mid, mtype, rgba, scale, ns="validate"):
        m = Marker()
        m.header.frame_id = "world"
        m.ns, m.id, m.type, m.action = ns, mid, mtype, Marker.ADD
        m.pose.orientation.w = 1.0
        m.scale.x, m.scale.y, m.scale.z = scale
        m.color = ColorRGBA(*rgba)
        return m

    def pts(arr):
        return [Point(float(x), float(y), float(z)) for x, y, z in arr if np.all(np.isfinite((x, y, z)))]

    ee = rep.samples["ee"]
    m = marker(0, Marker.LINE_STRIP, (0.2, 0.5, 1.0, 1.0), (0.03, 0, 0))
    m.points = pts(ee[:: max(1, len(ee) // 2000)])
    out.markers.append(m)
    if rep.sim and "ee" in rep.sim:
        m = marker(1, Marker.LINE_STRIP, (1.0, 0.55, 0.0, 1.0), (0.02, 0, 0))
        m.points = pts(rep.sim["ee"])
        out.markers.append(m)
    for mid, p, rgba in ((2, ee[0], (0.1, 0.9, 0.1, 1.0)), (3, ee[-1], (1.0, 1.0, 1.0, 1.0))):
        m = marker(mid, Marker.SPHERE, rgba, (0.06, 0.06, 0.06))
        m.pose.position = Point(*map(float, p))
        out.markers.append(m)
    bad = [v for v in rep.violations if v.check in ("collision", "workspace", "contact") and v.time is not None]
    if bad:
        m = marker(4, Marker.SPHERE_LIST, (1.0, 0.1, 0.1, 1.0), (0.08, 0.08, 0.08))
        m.points = pts([ee[int(np.argmin(np.abs(rep.samples["t"] - v.time)))] for v in bad])
        out.markers.append(m)
    ws = rep.options.get("workspace")
    if ws:
        m = marker(5, Marker.LINE_LIST, (0.8, 0.3, 1.0, 1.0), (0.01, 0, 0))
        x, y, z = ws[0:2], ws[2:4], ws[4:6]
        c = [(a, b, d) for a in x for b in y for d in z]
        edges = [(i, j) for i in range(8) for j in range(i + 1, 8) if sum(c[i][k] != c[j][k] for k in range(3)) == 1]
        m.points = pts([c[k] for e in edges for k in e])
        out.markers.append(m)
    for i, ob in enumerate(rep.options.get("obstacles") or []):
        # agsim_motion.obstacles.Obstacle.to_dict(): dimensions in SolidPrimitive order, any pose
        kind = {"box": Marker.CUBE, "sphere": Marker.SPHERE, "cylinder": Marker.CYLINDER}[ob["kind"]]
        s = ob["dimensions"]
        scale = tuple(s) if ob["kind"] == "box" else ((2 * s[0],) * 3 if ob["kind"] == "sphere"
                                                      else (2 * s[1], 2 * s[1], s[0]))
        m = marker(10 + i, kind, (0.6, 0.4, 0.2, 0.7), scale)
        m.pose.position = Point(*map(float, ob["position"]))
        o = m.pose.orientation
        o.x, o.y, o.z, o.w = map(float, ob["orientation"])
        out.markers.append(m)
    return out


def _rviz_config(rep, base_config):
    """show.rviz with the view centred on the path."""
    with open(base_config, encoding="utf-8") as f:
        cfg = yaml.safe_load(f)
    ee = rep.samples["ee"]
    ok = ee[np.all(np.isfinite(ee), axis=1)]
    if ok.size:
        lo, hi = ok.min(axis=0), ok.max(axis=0)
        c = (lo + hi) / 2
        view = cfg["Visualization Manager"]["Views"]["Current"]
        view["Focal Point"] = {"X": float(c[0]), "Y": float(c[1]), "Z": float(c[2])}
        view["Distance"] = float(np.clip(1.6 * np.linalg.norm(hi - lo) + 2.5, 3.0, 8.0))
        # from the -y side, a little -x, just above the path: under the gantry bridge, which would hide it
        view["Pitch"], view["Yaw"] = 0.12, 4.35
    fd, path = tempfile.mkstemp(prefix="agsim_validate_", suffix=".rviz")
    with os.fdopen(fd, "w") as f:
        yaml.safe_dump(cfg, f)
    return path


def _rviz_image(rep, out_png, model, timeout):
    from agsim_description import package_dir, urdf_path
    from agsim_description.offscreen import RViz, Xvfb
    from agsim_description.procs import ProcessGroup, start_master
    if not rep.samples:
        raise RuntimeError("nothing to draw")
    group = ProcessGroup()
    stop = threading.Event()
    config = None
    try:
        start_master(group)  # private: do not draw on (or disturb) anyone else's ROS graph
        import rospy
        from sensor_msgs.msg import JointState
        from visualization_msgs.msg import MarkerArray
        rospy.init_node("agsim_validate_image", anonymous=True, disable_signals=True)
        with open(urdf_path(), encoding="utf-8") as f:
            rospy.set_param("/robot_description", f.read())
        group.start(["rosrun", "robot_state_publisher", "robot_state_publisher"], name="robot_state_publisher")
        q = rep.sim["q"][-1] if rep.sim and "q" in rep.sim else rep.samples["q"][-1]
        if not np.all(np.isfinite(q)):
            q = rep.samples["P"][0]
        pub_m = rospy.Publisher("/agsim/markers", MarkerArray, queue_size=1, latch=True)
        markers = _markers(rep)

        def publish():
            pub_js = rospy.Publisher("/joint_states", JointState, queue_size=1, latch=True)
            rate = rospy.Rate(10)
            while not stop.is_set() and not rospy.is_shutdown():
                msg = JointState(name=list(model.joint_names), position=[float(x) for x in q])
                msg.header.stamp = rospy.Time.now()
                pub_js.publish(msg)
                pub_m.publish(markers)
                rate.sleep()
        threading.Thread(target=publish, daemon=True).start()
        config = _rviz_config(rep, os.path.join(package_dir(), "rviz", "show.rviz"))
        xvfb = Xvfb(group)
        rviz = RViz(group, xvfb, config, name="validate_rviz")
        os.makedirs(os.path.dirname(os.path.abspath(out_png)), exist_ok=True)
        rviz.capture(out_png, settle=5.0, timeout=timeout)
    finally:
        stop.set()
        group.close()
        if config:
            os.unlink(config)
        if "rospy" in sys.modules:
            import rospy
            rospy.signal_shutdown("image captured")
