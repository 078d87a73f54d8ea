"""Vectorised PID like control_toolbox::Pid (the one effort_controllers' JTC runs per joint).

control_toolbox semantics (computeCommand(error, error_dot, dt)):
    p_term = p * error
    i_error += dt * error;  i_term = clamp(i * i_error, -|i_clamp|, |i_clamp|)
    d_term = d * error_dot
    command = p_term + i_term + d_term
The integral state itself is not clamped (no anti-windup, control_toolbox's default), only its
contribution, so ``i_clamp: 0`` disables the integral term just as in control_toolbox.
"""
import numpy as np


class PID:
    """PID over a vector of joints; gains are arrays (or scalars) of the same length."""

    def __init__(self, p, i, d, i_clamp):
        self.p = np.asarray(p, dtype=float).copy()
        self.i = np.asarray(i, dtype=float).copy()
        self.d = np.asarray(d, dtype=float).copy()
        self.i_max = np.abs(np.asarray(i_clamp, dtype=float))
        self.i_error = np.zeros_like(self.p)
        self._use_i = bool(np.any((self.i != 0.0) & (self.i_max != 0.0)))

    @classmethod
    def from_gains(cls, joint_names, gains):
        """From control_toolbox-style ``gains/<joint>: {p, i, d, i_clamp}`` dicts."""
        g = [gains[j] for j in joint_names]
        return cls([x.get("p", 0.0) for x in g], [x.get("i", 0.0) for x in g],
                   [x.get("d", 0.0) for x in g], [x.get("i_clamp", 0.0) for x in g])

    @property
    def uses_integral(self):
        """Whether the integral term can act (some joint has both i and i_clamp non-zero)."""
        return self._use_i

    def reset(self):
        self.i_error[:] = 0.0

    def command(self, error, error_dot, dt):
        """Effort for position error ``error`` and its derivative ``error_dot`` over ``dt`` s."""
        u = self.p * error + self.d * error_dot
        if self._use_i and dt > 0.0:
            self.i_error += dt * error
            u += np.clip(self.i * self.i_error, -self.i_max, self.i_max)
        return u
