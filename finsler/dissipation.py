r"""Direction-dependent dissipation as a sum of one-sided quadratic channels.

A locomotor's dissipative elements are described, at a shape :math:`\alpha`, by ``K`` scalar
*channels*. Channel ``k`` has the rate

.. math:: r_k(\xi, \dot\alpha) = T_k \xi + W_k \dot\alpha,

and dissipates :math:`\tfrac12 c_k r_k^2` with :math:`c_k = c_k^+` when :math:`r_k \ge 0` and
:math:`c_k^-` when :math:`r_k < 0`. The total

.. math:: D(\xi) = \tfrac12 \sum_k c_k(\operatorname{sign} r_k)\, r_k^2

is strictly convex and :math:`C^1` in the body velocity :math:`\xi` (both halves of a channel
have value and slope 0 at :math:`r=0`), so low-Reynolds force balance
:math:`\partial D/\partial\xi = 0` has exactly one solution, the minimiser of ``D``
(MATH.md §2). :class:`ChannelDissipation` finds it exactly, by either of two methods:

``"enumerate"``
    solve the linear system of every sign pattern of the asymmetric channels and keep the
    self-consistent one (:math:`2^n` solves; best for few asymmetric channels);
``"newton"``
    semismooth Newton with an Armijo line search on ``D``: each step is the exact solve of
    the current pattern, and it stops when that solve is self-consistent (finite
    termination; no enumeration, for long bodies).

Both return the solution of a self-consistent pattern's linear system, i.e. the exact
minimiser up to rounding. Layout: maps are *batch-last*, ``body_map`` of shape
``[K, 3, ...]`` and ``shape_map`` of shape ``[K, m, ...]``, so that the solver works on
contiguous per-component arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._linalg import SYM_INDEX, sym_matvec, sym_outer, sym_solve
from ._validation import check_choice

__all__ = ["SOLVERS", "ChannelDissipation", "DissipationMinimum"]

SOLVERS = ("auto", "enumerate", "newton")

# "auto" enumerates up to this many asymmetric channels (2**4 = 16 linear solves).
_ENUMERATE_MAX = 4
# A pattern is self-consistent when no rate has the wrong sign by more than this
# fraction of the state's rate scale (rounding at a switching surface, where both
# neighbouring patterns give the same velocity).
_CONSISTENCY_TOL = 1e-11
_NEWTON_MAX_ITER = 100


@dataclass(frozen=True)
class DissipationMinimum:
    """The exact minimiser of a :class:`ChannelDissipation`, batch-last.

    Attributes
    ----------
    body_velocity : ndarray, shape=[3, N]
    rates : ndarray, shape=[K, N]
        Channel rates at the solution.
    coefficients : ndarray, shape=[K, N]
        The coefficient each channel uses at the solution.
    """

    body_velocity: np.ndarray
    rates: np.ndarray
    coefficients: np.ndarray

    @property
    def power(self):
        r"""Dissipated power :math:`P = \sum_k c_k r_k^2 = 2D`, ``shape=[N]``."""
        return np.einsum("kn,kn->n", self.coefficients, self.rates**2)


@dataclass(frozen=True)
class ChannelDissipation:
    r"""Dissipation :math:`D = \tfrac12\sum_k c_k(\operatorname{sign} r_k) r_k^2` at a batch of shapes.

    Parameters
    ----------
    body_map : ndarray, shape=[K, 3, ...]
        :math:`T`: channel rates per unit body velocity.
    shape_map : ndarray, shape=[K, m, ...]
        :math:`W`: channel rates per unit shape velocity.
    forward : ndarray, shape=[K]
        :math:`c^+ > 0`, used where the rate is :math:`\ge 0`.
    backward : ndarray, shape=[K]
        :math:`c^- > 0`, used where the rate is :math:`< 0`.
    """

    body_map: np.ndarray
    shape_map: np.ndarray
    forward: np.ndarray
    backward: np.ndarray

    def __post_init__(self):
        t, w = np.asarray(self.body_map), np.asarray(self.shape_map)
        cf = np.asarray(self.forward, dtype=float)
        cb = np.asarray(self.backward, dtype=float)
        if t.ndim < 2 or t.shape[1] != 3:
            raise ValueError(f"body_map must have shape [K, 3, ...], got {t.shape}")
        if w.ndim < 2 or w.shape[0] != t.shape[0] or w.shape[2:] != t.shape[2:]:
            raise ValueError(
                f"shape_map must have shape [K, m, ...] matching body_map {t.shape}, got {w.shape}"
            )
        for name, c in (("forward", cf), ("backward", cb)):
            if c.shape != (t.shape[0],):
                raise ValueError(f"{name} must have shape ({t.shape[0]},), got {c.shape}")
            if not np.all(np.isfinite(c)) or np.any(c <= 0):
                raise ValueError(f"{name} coefficients must be finite and > 0")
        object.__setattr__(self, "forward", cf)
        object.__setattr__(self, "backward", cb)

    @property
    def n_channels(self) -> int:
        """Number of channels ``K``."""
        return self.body_map.shape[0]

    @property
    def shape_dim(self) -> int:
        """Shape-space dimension ``m``."""
        return self.shape_map.shape[1]

    @property
    def batch_shape(self) -> tuple:
        """Batch shape of the shapes this dissipation was built at."""
        return self.body_map.shape[2:]

    @property
    def asymmetric(self) -> np.ndarray:
        """Indices of the channels whose forward and backward coefficients differ."""
        return np.flatnonzero(self.forward != self.backward)

    # ------------------------------------------------------------------ evaluation
    def flat_maps(self):
        """Maps reshaped to one flat batch axis: ``([K, 3, N], [K, m, N])``."""
        k, m = self.n_channels, self.shape_dim
        n = int(np.prod(self.batch_shape, dtype=int))
        return self.body_map.reshape(k, 3, n), self.shape_map.reshape(k, m, n)

    def coefficients(self, rates):
        """Coefficient each channel uses at ``rates`` (``shape=[K, ...]``)."""
        fw = self.forward.reshape((-1,) + (1,) * (rates.ndim - 1))
        bw = self.backward.reshape(fw.shape)
        return np.where(rates >= 0, fw, bw)

    def rates(self, body_velocity, shape_velocity):
        r"""Channel rates :math:`T\xi + W\dot\alpha`, batch-last ``[K, ...]``.

        ``body_velocity`` is ``[3, ...]`` and ``shape_velocity`` is ``[m, ...]`` (batch-last).
        """
        return np.einsum("kj...,j...->k...", self.body_map, body_velocity) + np.einsum(
            "kj...,j...->k...", self.shape_map, shape_velocity
        )

    def value(self, body_velocity, shape_velocity):
        """Dissipation ``D`` at a body velocity (batch-last inputs), ``shape=[...]``."""
        r = self.rates(body_velocity, shape_velocity)
        return 0.5 * np.sum(self.coefficients(r) * r**2, axis=0)

    # ------------------------------------------------------------------ cones
    def pattern_coefficients(self, backward_mask):
        """Coefficients ``[K, ...]`` of a sign pattern: ``backward_mask`` is bool ``[K, ...]``."""
        return self.coefficients(np.where(backward_mask, -1.0, 1.0))

    def cone_map(self, backward_mask):
        r"""Linear map :math:`A_s = -M_s^{-1}B_s` of one sign pattern, ``shape=[3, m, ...]``.

        ``backward_mask`` (bool ``[K, ...]``, broadcastable) marks the channels taken with
        their backward coefficient.
        """
        t, w = self.flat_maps()
        n = t.shape[2]
        mask = np.broadcast_to(backward_mask, (self.n_channels,) + self.batch_shape)
        c = self.pattern_coefficients(mask.reshape(self.n_channels, n))
        m_s = np.einsum("kn,kin,kjn->ijn", c, t, t)
        packed = np.stack([m_s[i, j] for i, j in SYM_INDEX])
        b_s = np.einsum("kn,kin,kan->ian", c, t, w)
        a = -sym_solve(packed, b_s)
        return a.reshape((3, self.shape_dim) + self.batch_shape)

    # ------------------------------------------------------------------ minimiser
    def minimize(self, shape_velocity, solver: str = "auto") -> DissipationMinimum:
        r"""Exact body velocity :math:`\xi^* = \arg\min_\xi D(\xi)`, flattened batch-last.

        Parameters
        ----------
        shape_velocity : ndarray, shape=[m, ...]
            Batch-last shape velocities, same batch shape as the maps.
        solver : {"auto", "enumerate", "newton"}

        Returns
        -------
        DissipationMinimum
            With ``N = prod(batch_shape)`` columns.
        """
        check_choice(solver, "solver", SOLVERS)
        t, w = self.flat_maps()
        n = t.shape[2]
        ad = np.asarray(shape_velocity, dtype=float).reshape(self.shape_dim, n)
        wr = np.einsum("kan,an->kn", w, ad)  # rate of each channel due to shape change
        asym = self.asymmetric
        if solver == "auto":
            solver = "enumerate" if asym.size <= _ENUMERATE_MAX else "newton"
        problem = _Problem(t, wr, self.forward, self.backward, asym)
        xi = problem.enumerate() if solver == "enumerate" else problem.newton()
        r = np.einsum("kin,in->kn", t, xi) + wr
        return DissipationMinimum(xi, r, self.coefficients(r))


class _Problem:
    """One batch of minimisations, flat and component-first; split by channel symmetry."""

    def __init__(self, t, wr, forward, backward, asym):
        self.t, self.wr = t, wr
        self.asym = asym
        self.sym = np.setdiff1d(np.arange(t.shape[0]), asym)
        self.cf, self.cb = forward[asym], backward[asym]
        self.c_sym = forward[self.sym]
        ts, ws = t[self.sym], wr[self.sym]
        # Fixed part of the normal equations, from the symmetric channels.
        m0 = np.einsum("k,kin,kjn->ijn", self.c_sym, ts, ts)
        self.m0 = np.stack([m0[i, j] for i, j in SYM_INDEX])
        self.b0 = np.einsum("k,kin,kn->in", self.c_sym, ts, ws)
        self.ta, self.wa = t[asym], wr[asym]
        self.outer = [sym_outer(tj) for tj in self.ta]  # t_j t_jᵀ of each asymmetric channel
        self.scale = np.max(np.abs(wr), axis=0, initial=0.0)

    def _normal_equations(self, backward, cols):
        m = self.m0[:, cols].copy()
        b = self.b0[:, cols].copy()
        for j in range(self.asym.size):
            c = np.where(backward[j], self.cb[j], self.cf[j])
            m += c * self.outer[j][:, cols]
            b += c * self.ta[j][:, cols] * self.wa[j][cols]
        return m, b

    def _solve(self, backward, cols=slice(None)):
        """Exact minimiser of pattern ``backward`` (bool ``[n_asym, n]``) on columns ``cols``."""
        m, b = self._normal_equations(backward, cols)
        return -sym_solve(m, b)

    def _asym_rates(self, xi, cols=slice(None)):
        return np.einsum("jin,in->jn", self.ta[:, :, cols], xi) + self.wa[:, cols]

    @staticmethod
    def _violation(rates, backward):
        """Largest wrong-sign rate of a pattern (0 when self-consistent)."""
        wrong = np.where(backward, rates, -rates)
        return np.max(np.maximum(wrong, 0.0), axis=0, initial=0.0)

    def enumerate(self):
        n_asym, n = self.asym.size, self.t.shape[2]
        best = best_viol = None
        for code in range(2**n_asym):
            bits = np.array([(code >> j) & 1 for j in range(n_asym)], dtype=bool)
            backward = np.broadcast_to(bits[:, None], (n_asym, n))
            xi = self._solve(backward)
            viol = self._violation(self._asym_rates(xi), backward)
            if best is None:
                best, best_viol = xi, viol
            else:
                better = viol < best_viol
                best = np.where(better, xi, best)
                best_viol = np.minimum(viol, best_viol)
        return best

    def _value(self, xi, cols):
        """Dissipation ``D`` at ``xi`` on columns ``cols``."""
        r = np.einsum("kin,in->kn", self.t[:, :, cols], xi) + self.wr[:, cols]
        ra = r[self.asym]
        ca = np.where(ra < 0, self.cb[:, None], self.cf[:, None])
        return 0.5 * (self.c_sym @ r[self.sym] ** 2 + np.sum(ca * ra**2, axis=0))

    def _line_search(self, xi, xs, backward, cols):
        """Armijo backtracking from ``xi`` toward the pattern solution ``xs``."""
        m, b = self._normal_equations(backward, cols)
        d = xs - xi
        slope = np.sum((sym_matvec(m, xi) + b) * d, axis=0)  # < 0: d is a descent direction
        d0 = self._value(xi, cols)
        step = np.ones(xi.shape[1])
        pending = np.ones(xi.shape[1], dtype=bool)
        for _ in range(60):
            trial = xi + step * d
            ok = self._value(trial, cols) <= d0 + 1e-4 * step * slope
            pending &= ~ok
            if not pending.any():
                break
            step = np.where(pending, 0.5 * step, step)
        return xi + step * d

    def newton(self):
        n_asym, n = self.asym.size, self.t.shape[2]
        if n_asym == 0:
            return self._solve(np.zeros((0, n), dtype=bool))
        xi = self._solve(np.zeros((n_asym, n), dtype=bool))  # start: every channel forward
        out = np.empty_like(xi)
        active = np.arange(n)
        for _ in range(_NEWTON_MAX_ITER):
            backward = self._asym_rates(xi, active) < 0
            xs = self._solve(backward, active)
            viol = self._violation(self._asym_rates(xs, active), backward)
            done = viol <= _CONSISTENCY_TOL * self.scale[active]
            out[:, active[done]] = xs[:, done]
            keep = ~done
            if not keep.any():
                return out
            active, xi, xs, backward = active[keep], xi[:, keep], xs[:, keep], backward[:, keep]
            xi = self._line_search(xi, xs, backward, active)
        raise RuntimeError(
            f"semismooth Newton did not converge for {active.size} state(s) in "
            f"{_NEWTON_MAX_ITER} iterations; use solver='enumerate'"
        )
