"""Small dense linear algebra for the per-time-step message updates.

LAPACK's Cholesky routines are called directly: for 4x4 to 9x9 matrices numpy's generic
``inv``/``solve`` spend most of their time in Python and ufunc overhead.
"""
import numpy as np
from scipy.linalg import lapack

_potrf = lapack.dpotrf
_potrs = lapack.dpotrs


def spd_solve(M, rhs):
    """Solve M X = rhs for symmetric positive definite M (Cholesky). Raises on a non-SPD M."""
    c, info = _potrf(M, lower=0, clean=0)
    if info != 0:
        raise np.linalg.LinAlgError(f"matrix not positive definite (potrf info {info})")
    x, info = _potrs(c, rhs, lower=0)
    return x


def spd_inv(M):
    """Inverse of a symmetric positive definite matrix."""
    return spd_solve(M, np.eye(M.shape[0]))


def sym(M):
    """Symmetric part (removes round-off asymmetry)."""
    return 0.5 * (M + np.swapaxes(M, -1, -2))
