"""Closed-form solves of many small symmetric 3×3 systems.

Arrays are component-first: a batch of symmetric matrices is ``(6, N)`` holding
``(m00, m01, m02, m11, m12, m22)``, a batch of vectors is ``(3, N)``. Each entry is a
contiguous length-``N`` array, so every step below is one vectorised numpy operation;
this beats ``np.linalg.solve`` on stacked 3×3 systems, which calls LAPACK once per matrix.
"""

from __future__ import annotations

import numpy as np

# (row, col) of each packed entry of a symmetric 3×3 matrix.
SYM_INDEX = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


def sym_outer(t):
    """Packed ``t tᵀ`` for ``t`` of shape ``(3, N)``: returns ``(6, N)``."""
    return np.stack([t[i] * t[j] for i, j in SYM_INDEX])


def sym_matvec(m, x):
    """``M x`` for packed ``m`` ``(6, N)`` and ``x`` ``(3, N)``."""
    a, b, c, d, e, f = m
    return np.stack(
        [
            a * x[0] + b * x[1] + c * x[2],
            b * x[0] + d * x[1] + e * x[2],
            c * x[0] + e * x[1] + f * x[2],
        ]
    )


def sym_solve(m, rhs):
    """Solve ``M x = rhs`` for packed symmetric ``m`` ``(6, N)``; ``rhs`` is ``(3, N)`` or ``(3, k, N)``.

    Uses the adjugate: exact up to rounding for the well-conditioned positive-definite
    matrices that drag produces.
    """
    a, b, c, d, e, f = m
    c00 = d * f - e * e
    c01 = c * e - b * f
    c02 = b * e - c * d
    c11 = a * f - c * c
    c12 = b * c - a * e
    c22 = a * d - b * b
    inv_det = 1.0 / (a * c00 + b * c01 + c * c02)
    r0, r1, r2 = rhs[0], rhs[1], rhs[2]
    return np.stack(
        [
            (c00 * r0 + c01 * r1 + c02 * r2) * inv_det,
            (c01 * r0 + c11 * r1 + c12 * r2) * inv_det,
            (c02 * r0 + c12 * r1 + c22 * r2) * inv_det,
        ]
    )
