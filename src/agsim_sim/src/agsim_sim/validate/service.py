"""ROS adapter: the ``validate_trajectory`` service (agsim_msgs/ValidateTrajectory).

In the simulator node: ``ValidateService(current_positions=callable).advertise("~validate_trajectory")``;
standalone: ``rosrun agsim_sim validate --serve``. Parameters (under the node's private namespace):
``~validate/workspace`` (6 numbers), ``~validate/obstacles`` (list of 'box:...' strings,
agsim_motion.obstacles.SYNTAX: rotations too), ``~validate/max_jump``, ``~validate/clearance``. Every
request gets a response; bad trajectories come back as verdict INVALID with the field at fault in
``reasons[0]``. Validations run one at a time (a lock).
"""
import threading
import traceback

import numpy as np


class ValidateService:
    """Handles ValidateTrajectory requests with the ROS-free validator."""

    def __init__(self, model=None, current_positions=None, options=None):
        from agsim_sim.validate.validator import Options, default_model
        self.model = model or default_model()
        self.current_positions = current_positions  # callable -> joint positions in model order, or None
        self.base = options or Options()
        self.lock = threading.Lock()
        self.service = None

    def options(self, dynamic):
        from agsim_sim.validate.validator import Options
        opt = Options(**{k: v for k, v in self.base.__dict__.items()})
        opt.dynamic = bool(dynamic)
        if self.current_positions is not None:
            try:
                q = self.current_positions()
                opt.start = None if q is None else np.asarray(q, dtype=float)
            except Exception:  # the simulator state is unavailable: validate without it
                opt.start = None
        return opt

    def validate(self, trajectory, dynamic=False):
        """-> (passed, verdict, reasons, report_json); never raises."""
        from agsim_sim.validate.report import INVALID, Report
        from agsim_sim.validate.validator import validate_msg
        with self.lock:
            try:
                rep = validate_msg(trajectory, self.model, self.options(dynamic))
            except Exception as e:  # a bug must not take the node down; say so in the answer
                rep = Report(verdict=INVALID, reasons=[f"internal error: {type(e).__name__}: {e}"])
                rep.notes.append(traceback.format_exc(limit=5))
            try:
                text = rep.to_json(indent=None)
            except (TypeError, ValueError) as e:
                text = '{"verdict": "%s", "error": "report not serialisable: %s"}' % (rep.verdict, str(e)[:200])
            return rep.passed, rep.verdict, list(rep.reasons), text

    def handle(self, req):
        from agsim_msgs.srv import ValidateTrajectoryResponse
        passed, verdict, reasons, text = self.validate(req.trajectory, req.dynamic)
        return ValidateTrajectoryResponse(passed=passed, verdict=verdict, reasons=reasons, report_json=text)

    def advertise(self, name="~validate_trajectory"):
        import rospy
        from agsim_msgs.srv import ValidateTrajectory
        self._read_params()
        self.service = rospy.Service(name, ValidateTrajectory, self.handle)
        return self.service

    def _read_params(self):
        import rospy
        from agsim_motion.obstacles import parse as parse_obstacle
        p = rospy.get_param("~validate", {}) or {}
        if not isinstance(p, dict):
            rospy.logwarn("~validate must be a dict; ignored")
            return
        try:
            if p.get("workspace") is not None:
                ws = [float(v) for v in p["workspace"]]
                if len(ws) != 6:
                    raise ValueError("~validate/workspace needs 6 numbers (xmin,xmax,ymin,ymax,zmin,zmax)")
                self.base.workspace = ws
            self.base.obstacles = [parse_obstacle(s, i) for i, s in enumerate(p.get("obstacles") or [])]
            for k in ("max_jump", "clearance", "dt"):
                if k in p:
                    setattr(self.base, k, float(p[k]))
        except (TypeError, ValueError) as e:
            rospy.logerr(f"~validate parameters ignored: {e}")


def serve():
    """Standalone node offering ~validate_trajectory; the current state comes from /joint_states if published."""
    import rospy
    from sensor_msgs.msg import JointState
    rospy.init_node("validate")
    svc = ValidateService()
    latest = {}

    def on_state(msg):
        if len(msg.name) == len(msg.position):
            latest.update(zip(msg.name, msg.position))

    use_state = bool(rospy.get_param("~use_joint_states", False))
    if use_state:
        rospy.Subscriber("joint_states", JointState, on_state, queue_size=1)

        def current():
            if all(j in latest for j in svc.model.joint_names):
                return [latest[j] for j in svc.model.joint_names]
            return None
        svc.current_positions = current
    svc.advertise("~validate_trajectory")
    rospy.loginfo("validate: offering %s", svc.service.resolved_name)
    rospy.spin()
    return 0
