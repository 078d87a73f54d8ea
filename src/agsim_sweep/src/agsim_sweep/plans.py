"""Plan files for Monte-Carlo checks: an AICO reach plan written as `rostopic echo` prints a
trajectory_msgs/JointTrajectory (what `rosrun agsim_sim validate` and a ``monte_carlo`` spec read)."""
import numpy as np

from agsim_sweep import jobs as J


def aico_plan_file(path, goal=None, start="thesis_start", T=100, h=0.1):
    """Plan a reach to ``goal`` (default: the thesis goal) with AICO, retime it, write it to ``path``."""
    from agsim_sim.validate.fuzz import yaml_text
    model = J.robot()
    goal = np.asarray(model.config.goal_position if goal is None else goal, float)
    q0 = model.config.named_states[start] if isinstance(start, str) else start
    opts = {"T": T, "h": h, "H": 1.0, "rho_path": 1e-3, "rho_final": 1e3, "max_sweeps": 50}
    _, t, X, V, A = J.plan_aico(model, goal, q0, opts)
    with open(path, "w", encoding="utf-8") as f:
        f.write(yaml_text(model.joint_names, t, X, V, A))
    return path


if __name__ == "__main__":
    import sys
    print(aico_plan_file(sys.argv[1] if len(sys.argv) > 1 else "plan.yaml"))
