"""agsim_aico: Approximate Inference Control (AICO) and constrained AICO's control inference, ROS-free.

>>> from agsim_description import load_model
>>> from agsim_aico import AICO, arm
>>> robot = load_model()
>>> prob = arm.reach_problem(robot, robot.config.goal_position, T=100, h=0.1)
>>> res = AICO(prob, alpha=0.8).solve()
>>> res.status, robot.fk(res.trajectory[-1])

Notation follows the thesis (Ch. III): forward messages (s, S), backward (v, V), task (r, R),
belief (b, B); models give A_t, a_t, B_t, Q_t, H_t (3.1.13-3.1.15).
"""
from pkgutil import extend_path

# the compiled modules live in the devel (or install) space's portion of this package: found from the bare sources
# too (a process that inherited catkin's relays' sys.path, such as a spawned Dask worker, imports them first)
__path__ = extend_path(__path__, __name__)

from agsim_aico import compiled, numpy_loop  # noqa: F401  (the backends register with agsim_aico.loop, in this order)
from agsim_aico.arm_model import ArmKinematicModel
from agsim_aico.control import FeedbackLaw, feedback_law, rollout
from agsim_aico.exact import exact_optimum
from agsim_aico.model import GenericModel, LinearModel, Model
from agsim_aico.problem import Problem, reach_precision
from agsim_aico.result import Result
from agsim_aico.solver import AICO, Options, solve
from agsim_aico.task import JointLimits, LinearTask, Task, state_select
from agsim_aico.unicycle_model import UnicycleModel
from agsim_aico.unicycle_tasks import CircleCollision, OmegaBound, position_task, speed_task

__all__ = [
    "AICO", "ArmKinematicModel", "CircleCollision", "FeedbackLaw", "GenericModel", "JointLimits", "LinearModel",
    "LinearTask", "Model", "OmegaBound", "Options", "Problem", "Result", "Task", "UnicycleModel", "exact_optimum",
    "feedback_law", "position_task", "reach_precision", "rollout", "solve", "speed_task", "state_select",
]
