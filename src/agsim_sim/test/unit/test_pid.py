"""control_toolbox-like PID: P, D, integral with i_clamp."""
import numpy as np

from agsim_sim.pid import PID


def test_p_and_d_terms():
    pid = PID([2.0, 3.0], [0.0, 0.0], [0.5, 1.0], [0.0, 0.0])
    u = pid.command(np.array([1.0, -2.0]), np.array([4.0, 1.0]), 0.001)
    np.testing.assert_allclose(u, [2.0 + 2.0, -6.0 + 1.0])


def test_integral_is_clamped_and_zero_clamp_disables_it():
    pid = PID([0.0, 0.0], [10.0, 10.0], [0.0, 0.0], [0.5, 0.0])
    for _ in range(100):
        u = pid.command(np.array([1.0, 1.0]), np.zeros(2), 0.01)
    # i_error = 1.0 -> i*i_error = 10, clamped to 0.5; i_clamp 0 -> no integral contribution
    np.testing.assert_allclose(u, [0.5, 0.0])
    pid.reset()
    np.testing.assert_allclose(pid.command(np.array([1.0, 1.0]), np.zeros(2), 0.001), [0.01, 0.0])


def test_from_gains_dict():
    pid = PID.from_gains(["a", "b"], {"a": {"p": 1, "i": 0, "d": 2, "i_clamp": 0}, "b": {"p": 3, "d": 4}})
    np.testing.assert_allclose(pid.p, [1, 3])
    np.testing.assert_allclose(pid.d, [2, 4])
