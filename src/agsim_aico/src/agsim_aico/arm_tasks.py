"""Arm-gantry task variables: end-effector position (5.1.2, 5.1.9-5.1.10) and tank-wall collision danger."""
import numpy as np
import PyKDL as kdl

from agsim_aico.kinematics import ChainKinematics
from agsim_aico.task import Task


class EndEffectorPosition(Task):
    """y_1 = fwd_kin(q) (5.1.2) with J_1 the position Jacobian, from the KDL chain.

    ``batched=True`` (default) evaluates many time steps at once with ChainKinematics (the same
    kinematics as KDL) and single time steps with KDL's solvers; ``batched=False`` calls the robot
    model's KDL FK and Jacobian once per time step (the straightforward way).
    """

    dim = 3
    name = "ee_position"

    def __init__(self, robot, batched=True):
        self.robot = robot
        self.kin = ChainKinematics(robot.chain) if batched else None
        n = robot.n
        self._fk = kdl.ChainFkSolverPos_recursive(robot.chain)
        self._jac = kdl.ChainJntToJacSolver(robot.chain)
        self._q, self._f, self._J = kdl.JntArray(n), kdl.Frame(), kdl.Jacobian(n)
        self._idx = [(i, k) for i in range(3) for k in range(n)]

    def _kdl(self, q):
        qa = self._q
        for i, v in enumerate(q.tolist()):
            qa[i] = v
        self._fk.JntToCart(qa, self._f)
        self._jac.JntToJac(qa, self._J)
        p, J = self._f.p, self._J
        return [p[0], p[1], p[2]], [J[ik] for ik in self._idx]

    def evaluate(self, X, ts):
        if self.kin is None:
            return (np.array([self.robot.fk(X[t]) for t in ts]), np.array([self.robot.jacobian(X[t]) for t in ts]))
        if len(ts) > 2:
            return self.kin.fk_jac(X[ts])
        out = [self._kdl(X[t]) for t in ts]
        n = X.shape[1]
        return np.array([o[0] for o in out]), np.array([o[1] for o in out]).reshape(len(ts), 3, n)


def box_signed_distance(P, lo, hi):
    """Signed distance (N,) of points P (N, 3) to an axis-aligned box (negative inside) and its gradient (N, 3)."""
    c, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    q = P - c
    a = np.abs(q) - half
    outside = np.maximum(a, 0.0)
    dout = np.linalg.norm(outside, axis=1)
    inside = np.max(a, axis=1)
    d = np.where(dout > 0, dout, inside)
    g_out = np.sign(q) * outside / np.maximum(dout, 1e-12)[:, None]
    k = np.argmax(a, axis=1)
    g_in = np.zeros_like(P)
    g_in[np.arange(len(P)), k] = np.sign(q[np.arange(len(P)), k])
    return d, np.where((dout > 0)[:, None], g_out, g_in)


class TankCollision(Task):
    """Collision danger with the tow tank (5.2.13 applied to a box): y = sum_k (d_k - eps)^2 over d_k < eps.

    d_k is the signed distance of point k (the end effector and the given segment-tip origins) to
    the tank's outer box (treated as solid, so the planner keeps the arm above and outside it).
    Target 0.
    """

    dim = 1
    name = "tank_collision"

    def __init__(self, robot, box_lo, box_hi, eps=0.1, segments=None):
        self.kin = ChainKinematics(robot.chain)
        nseg = len(self.kin.segments)
        self.segments = [nseg - 1] if segments is None else list(segments)
        self.lo, self.hi, self.eps = np.asarray(box_lo, float), np.asarray(box_hi, float), float(eps)

    def distances(self, X):
        """Signed distances (N, k) of the points to the box."""
        P, _ = self.kin.points_jac(X, self.segments)
        return np.stack([box_signed_distance(P[:, i], self.lo, self.hi)[0] for i in range(P.shape[1])], 1)

    def evaluate(self, X, ts):
        P, JP = self.kin.points_jac(X[ts], self.segments)
        phi = np.zeros((len(ts), 1))
        J = np.zeros((len(ts), 1, X.shape[1]))
        for i in range(P.shape[1]):
            d, g = box_signed_distance(P[:, i], self.lo, self.hi)
            act = d < self.eps
            phi[:, 0] += np.where(act, (d - self.eps) ** 2, 0.0)
            J[:, 0] += np.where(act, 2 * (d - self.eps), 0.0)[:, None] * np.einsum("kj,kjn->kn", g, JP[:, i])
        return phi, J
