"""Exact optimum of a linear-Gaussian / quadratic problem, for checking the message passing.

For A_t, a_t, W_t = Q + B_t H^-1 B_t^T and task messages (r_t, R_t) that do not depend on x, the
posterior mode minimises sum_t (1/2 x_t^T R_t x_t - r_t^T x_t) + 1/2 sum_t |x_{t+1} - A_t x_t - a_t|^2_{W_t^-1}
with x_0 fixed; its normal equations are block tridiagonal in x_{1:T} and are solved here directly.
"""
import numpy as np
from scipy.linalg import solveh_banded


def exact_optimum(problem):
    """The minimiser x_{0:T} (T+1, n) of the quadratic problem (linear model, linear tasks)."""
    m, T, n = problem.model, problem.T, problem.model.n
    X = np.tile(problem.x0, (T + 1, 1))
    A, a, B = m.linearize(X)
    Winv = np.linalg.inv(m.W(B))
    r, R = problem.task_messages(X, np.arange(T + 1))
    N = T * n
    Hd = np.zeros((N, N))
    g = np.zeros(N)
    for t in range(1, T + 1):
        i = slice((t - 1) * n, t * n)
        Hd[i, i] += R[t] + Winv[t - 1]
        g[i] += r[t] + Winv[t - 1] @ a[t - 1]
        if t == 1:
            g[i] += Winv[0] @ A[0] @ problem.x0
        else:
            j = slice((t - 2) * n, (t - 1) * n)
            Hd[j, j] += A[t - 1].T @ Winv[t - 1] @ A[t - 1]
            Hd[i, j] -= Winv[t - 1] @ A[t - 1]
            Hd[j, i] -= A[t - 1].T @ Winv[t - 1]
            g[j] -= A[t - 1].T @ Winv[t - 1] @ a[t - 1]
    # banded storage (upper form) for LAPACK pbsv: bandwidth 2n - 1
    u = 2 * n - 1
    ab = np.zeros((u + 1, N))
    for k in range(u + 1):
        ab[u - k, k:] = np.diagonal(Hd, k)
    X[1:] = solveh_banded(ab, g).reshape(T, n)
    return X
