"""Independent references for dry friction at contact points, shared by several test folders.

The dissipation and its gradient written out per state, and a per-state second-order cone
program (cvxpy + Clarabel) for the associated law's minimiser.
"""

import numpy as np


def dissipation_and_gradient(x, tm, nm, t0, n0, fw, bw, lat):
    """D(xi) and its gradient at one state, written out directly."""
    a, b = tm @ x + t0, nm @ x + n0
    mu = np.where(a >= 0, fw, bw)
    d = np.hypot(mu * a, lat * b)
    return d.sum(), tm.T @ (mu**2 * a / d) + nm.T @ (lat**2 * b / d)


def clarabel(tm, nm, t0, n0, fw, bw, lat):
    """The SOCP min sum ||(fw a+ + bw a-, lat b)|| with a = a+ - a-, solved by Clarabel."""
    import cvxpy as cp

    k = t0.size
    x, ap, an = cp.Variable(3), cp.Variable(k, nonneg=True), cp.Variable(k, nonneg=True)
    b = nm @ x + n0
    cones = [cp.norm(cp.hstack([fw[j] * ap[j] + bw[j] * an[j], lat[j] * b[j]])) for j in range(k)]
    problem = cp.Problem(cp.Minimize(cp.sum(cp.hstack(cones))), [tm @ x + t0 == ap - an])
    problem.solve(solver="CLARABEL")
    return x.value, problem.value
