"""Arm-gantry kinematic model (5.1.1-5.1.8): q_{t+1} = q_t + h u_t, u = joint velocities.

A_t = I (5.1.4), a_t = 0 (5.1.5), B_t = h I (5.1.6 in discrete form, so u is a velocity),
Q_t = <dxi dxi^T> (5.1.7, 0 by default: the plan is deterministic), H_t = H (5.1.8, I by default).
State bounds are the joint limits (clamped in x_hat).
"""
import numpy as np

from agsim_aico.model import Model


class ArmKinematicModel(Model):
    """Joint-velocity-controlled arm; ``lower``/``upper``/``velocity_limit`` from the robot model."""

    linear = True

    def __init__(self, n=9, h=0.05, H=None, Q=None, lower=None, upper=None, velocity_limit=None):
        super().__init__(n, n, h, Q, H)
        self.lower = None if lower is None else np.asarray(lower, float)
        self.upper = None if upper is None else np.asarray(upper, float)
        self.velocity_limit = None if velocity_limit is None else np.asarray(velocity_limit, float)

    @classmethod
    def from_robot(cls, robot, h=0.05, H=None, Q=None):
        """Build from an ``agsim_description.RobotModel`` (limits from the URDF)."""
        return cls(robot.n, h, H, Q, robot.lower, robot.upper, robot.velocity_limit)

    def f(self, X, U):
        return np.asarray(U, float).copy()

    def jacobians(self, X, U):
        N = len(X)
        return np.zeros((N, self.n, self.n)), np.broadcast_to(np.eye(self.n), (N, self.n, self.n))

    def linearize(self, X):
        N = len(np.atleast_2d(X))
        return (np.broadcast_to(np.eye(self.n), (N, self.n, self.n)), np.zeros((N, self.n)),
                np.broadcast_to(self.h * np.eye(self.n), (N, self.n, self.n)))

    def controls(self, X):
        """Joint velocities (q_{t+1} - q_t) / h."""
        return np.diff(np.asarray(X, float), axis=0) / self.h
