"""Model and task Jacobians against central finite differences; batched kinematics against KDL."""
import numpy as np

from agsim_aico import CircleCollision, GenericModel, JointLimits, OmegaBound, UnicycleModel
from agsim_aico.arm import TANK_HI, TANK_LO
from agsim_aico.arm_tasks import EndEffectorPosition, TankCollision
from agsim_aico.kinematics import ChainKinematics


def fd_jacobian(fun, x, eps=1e-6):
    cols = []
    for i in range(len(x)):
        dx = np.zeros(len(x))
        dx[i] = eps
        cols.append((np.asarray(fun(x + dx)) - np.asarray(fun(x - dx))) / (2 * eps))
    return np.stack(cols, axis=-1)


def check_task(task, X, ts, tol=1e-5):
    phi, J = task.evaluate(X, np.asarray(ts))
    for k, t in enumerate(ts):
        def f(x, t=t):
            Y = X.copy()
            Y[t] = x
            return task.evaluate(Y, np.array([t]))[0][0]
        Jfd = fd_jacobian(f, X[t])
        assert np.allclose(J[k], Jfd, atol=tol, rtol=1e-5), (task.name, t, J[k], Jfd)


def test_chain_kinematics_equals_kdl(robot):
    kin = ChainKinematics(robot.chain)
    Q = np.random.default_rng(0).uniform(robot.lower, robot.upper, (20, robot.n))
    P, J = kin.fk_jac(Q)
    for i in range(len(Q)):
        assert np.allclose(P[i], robot.fk(Q[i]), atol=1e-12)
        assert np.allclose(J[i], robot.jacobian(Q[i]), atol=1e-12)


def test_fk_check_values(robot):
    kin = ChainKinematics(robot.chain)
    q = np.array(robot.config.named_states["thesis_start"])
    assert np.allclose(kin.fk(q)[0], [0.9868, -2.1101, 1.5580], atol=1e-3)


def test_ee_task_jacobian(robot):
    X = np.random.default_rng(1).uniform(robot.lower, robot.upper, (5, robot.n))
    check_task(EndEffectorPosition(robot), X, [0, 1, 2, 3, 4])  # batched path
    check_task(EndEffectorPosition(robot), X, [2])              # single-step KDL path
    check_task(EndEffectorPosition(robot, batched=False), X, [1])


def test_tank_collision_jacobian(robot):
    q = np.array(robot.config.named_states["thesis_start"], float)
    task = TankCollision(robot, TANK_LO, TANK_HI, eps=0.5)  # eps > clearance (0.27 m): active
    X = np.tile(q, (3, 1))
    X[1, 3] += 0.3
    X[2, 5] -= 0.2
    phi, _ = task.evaluate(X, np.arange(3))
    assert np.all(phi > 0)
    check_task(task, X, [0, 1, 2])


def test_joint_limit_task_jacobian(robot):
    task = JointLimits(robot.lower, robot.upper, margin=0.1)
    X = np.tile((robot.lower + robot.upper) / 2, (2, 1))
    X[1, 0] = robot.upper[0] - 0.01
    X[1, 3] = robot.lower[3] + 0.02
    phi, _ = task.evaluate(X, np.arange(2))
    assert phi[0].sum() == 0 and phi[1, 0] > 0 and phi[1, 3] < 0
    check_task(task, X, [0, 1])


def test_unicycle_linearisation_matches_fd():
    m = UnicycleModel(h=0.01, mu=1.5, gamma=-2.0)
    X = np.array([[1.0, 2.0, 0.3, 100.0], [-5.0, 3.0, -1.2, 80.0]])
    A, a, B = m.linearize(X)
    for k, x in enumerate(X):
        Afd = fd_jacobian(lambda z: m.step(z, [0.0]), x)
        Bfd = fd_jacobian(lambda u: m.step(x, u), np.array([0.0]))
        assert np.allclose(A[k], Afd, atol=1e-6)
        assert np.allclose(B[k], Bfd, atol=1e-9)
        # the affine model is exact at the linearisation point (3.1.12)
        assert np.allclose(A[k] @ x + a[k] + B[k] @ [0.7], m.step(x, [0.7]), atol=1e-9)


def test_generic_model_jacobians():
    def f(x, u):
        return np.array([x[1], -np.sin(x[0]) + u[0] * np.cos(x[0])])

    def fx(x, u):
        return np.array([[0, 1], [-np.cos(x[0]) - u[0] * np.sin(x[0]), 0]])

    def fu(x, u):
        return np.array([[0.0], [np.cos(x[0])]])

    exact = GenericModel(f, 2, 1, 0.05, fx, fu, Q=1e-4 * np.eye(2))
    approx = GenericModel(f, 2, 1, 0.05, Q=1e-4 * np.eye(2))
    X = np.array([[0.4, -0.2], [2.0, 1.0]])
    for A, B in zip(exact.linearize(X), approx.linearize(X)):
        assert np.allclose(A, B, atol=1e-7)
    A, a, B = exact.linearize(X)
    Afd = fd_jacobian(lambda z: exact.step(z, [0.0]), X[1])
    assert np.allclose(A[1], Afd, atol=1e-6)


def test_circle_collision_jacobian():
    task = CircleCollision([(0.0, 0.0), (5.0, 1.0)], [2.0, 1.0], eps=1.5)
    X = np.array([[2.5, 0.7, 0.1, 100], [4.0, 3.0, 0.0, 100], [10.0, 10.0, 0.0, 100]])
    phi, _ = task.evaluate(X, np.arange(3))
    assert phi[0, 0] > 0 and phi[1, 0] > 0 and phi[2, 0] == 0
    check_task(task, X, [0, 1, 2])


def test_omega_bound_jacobian():
    h = 0.01
    task = OmegaBound(h, -1.0, 1.0)
    X = np.zeros((4, 4))
    X[:, 2] = [0.0, 0.02, 0.025, 0.0]  # omega 2.0 (above), 0.5 (inside), -2.5 (below)
    phi, _ = task.evaluate(X, np.arange(4))
    assert np.allclose(phi[:, 0], [1.0, 0.0, 1.5, 0.0])
    check_task(task, X, [0, 1, 2])
