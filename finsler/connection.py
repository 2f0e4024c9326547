r"""The piecewise connection form of a dissipative locomotor (MATH.md §3).

On each cone :math:`K_s(\alpha)` of shape velocities with one sign pattern ``s`` of the
asymmetric channels, the body velocity is linear: :math:`\xi = A_s(\alpha)\dot\alpha`. The
connection is positively 1-homogeneous but not odd; its odd and even parts

.. math:: O(\alpha,\tau) = \tfrac12(A(\alpha,\tau) - A(\alpha,-\tau)),\qquad
          E(\alpha,\tau) = \tfrac12(A(\alpha,\tau) + A(\alpha,-\tau))

separate the reversible part from the part that lets a retraced path still move.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._validation import as_float_array, as_int

__all__ = ["ConeFan", "PiecewiseConnection", "Sector"]


@dataclass(frozen=True)
class Sector:
    r"""One sector of a 2-D shape-velocity fan.

    Attributes
    ----------
    start, stop : float
        Bounding angles of the sector in the :math:`(\dot\alpha_1, \dot\alpha_2)` plane,
        ``start < stop``, radians in ``[start, start + 2π)``.
    pattern : ndarray of bool, shape=[n_asym]
        True where an asymmetric channel runs backward.
    linear_map : ndarray, shape=[3, 2]
        :math:`A_s`: body velocity per unit shape velocity on this sector.
    """

    start: float
    stop: float
    pattern: np.ndarray
    linear_map: np.ndarray


@dataclass(frozen=True)
class ConeFan:
    """The fan of cones at one shape of a 2-D shape space, sectors in angular order."""

    alpha: np.ndarray
    sectors: tuple

    @property
    def boundaries(self):
        """Angles of the sector boundaries, ``shape=[n_sectors]``."""
        return np.array([s.start for s in self.sectors])


@dataclass(frozen=True)
class PiecewiseConnection:
    """The connection of an :class:`~finsler.locomotor.AbstractDissipativeLocomotor`.

    Parameters
    ----------
    system : AbstractDissipativeLocomotor
    """

    system: object

    def __call__(self, alpha, alpha_dot):
        r"""Body velocity :math:`A(\alpha, \dot\alpha)`, ``shape=[..., 3]``."""
        return self.system.body_velocity(alpha, alpha_dot)

    def _asymmetric(self):
        diss = self.system.dissipation(np.zeros((1, self.system.shape_dim)))
        return diss.asymmetric

    def pattern(self, alpha, alpha_dot):
        """Sign pattern of the asymmetric channels, bool ``shape=[..., n_asym]`` (True: backward)."""
        rates = self.system.solve(alpha, alpha_dot).rates
        return rates[..., self._asymmetric()] < 0

    def cone_map(self, alpha, pattern):
        r"""Linear map :math:`A_s(\alpha)` of a pattern, ``shape=[..., 3, m]``.

        Parameters
        ----------
        alpha : array_like, shape=[..., m]
        pattern : array_like of bool, shape=[..., n_asym]
        """
        m = self.system.shape_dim
        alpha = as_float_array(alpha, "alpha", trailing=m)
        asym = self._asymmetric()
        want = f"pattern must be a bool array of shape (..., {asym.size})"
        try:
            pattern = np.asarray(pattern)
        except ValueError as exc:  # ragged nested sequences
            raise TypeError(f"{want} ({exc})") from None
        if pattern.dtype != bool:
            raise TypeError(f"{want}, got dtype {pattern.dtype}")
        if pattern.shape[-1:] != (asym.size,):
            raise ValueError(f"{want}, got shape {pattern.shape}")
        batch = np.broadcast_shapes(alpha.shape[:-1], pattern.shape[:-1])
        alpha = np.broadcast_to(alpha, batch + (m,)).reshape(-1, m)
        diss = self.system.dissipation(alpha)
        mask = np.zeros((diss.n_channels, alpha.shape[0]), dtype=bool)
        mask[asym] = (
            np.broadcast_to(pattern, batch + (asym.size,)).reshape(alpha.shape[0], asym.size).T
        )
        a = diss.cone_map(mask)  # [3, m, N]
        return np.moveaxis(a, -1, 0).reshape(batch + (3, m))

    def odd(self, alpha, tau):
        r"""Odd part :math:`O(\alpha, \tau)`, ``shape=[..., 3]``."""
        tau = as_float_array(tau, "tau", trailing=self.system.shape_dim)
        return 0.5 * (self(alpha, tau) - self(alpha, -tau))

    def even(self, alpha, tau):
        r"""Even part :math:`E(\alpha, \tau)`, ``shape=[..., 3]``."""
        tau = as_float_array(tau, "tau", trailing=self.system.shape_dim)
        return 0.5 * (self(alpha, tau) + self(alpha, -tau))

    def fan(self, alpha, resolution: int = 2048) -> ConeFan:
        """The fan of cones at one shape of a 2-D shape space.

        Directions are sampled at ``resolution`` angles to find where the pattern
        changes; each boundary is then located by bisection to rounding. Sectors
        narrower than ``2π / resolution`` can be missed.

        Parameters
        ----------
        alpha : array_like, shape=[2]
        resolution : int
        """
        if self.system.shape_dim != 2:
            raise ValueError(
                f"fan needs a 2-D shape space, this system has m={self.system.shape_dim}"
            )
        alpha = as_float_array(alpha, "alpha", trailing=2)
        if alpha.ndim != 1:
            raise ValueError(f"alpha must be one shape of shape (2,), got {alpha.shape}")
        resolution = as_int(resolution, "resolution", 8)
        angles = np.linspace(0.0, 2 * np.pi, resolution, endpoint=False)
        pats = self._patterns_at(alpha, angles)
        change = np.flatnonzero(np.any(pats != np.roll(pats, -1, axis=0), axis=1))
        if change.size == 0:
            lin = self.cone_map(alpha, pats[0])
            return ConeFan(alpha, (Sector(0.0, 2 * np.pi, pats[0], lin),))
        lo, hi = angles[change], angles[change] + 2 * np.pi / resolution
        left = pats[change]
        for _ in range(60):  # bisection to rounding on all boundaries at once
            mid = 0.5 * (lo + hi)
            same = np.all(self._patterns_at(alpha, mid) == left, axis=1)
            lo, hi = np.where(same, mid, lo), np.where(same, hi, mid)
        bounds = 0.5 * (lo + hi)
        sectors = []
        for i, start in enumerate(bounds):
            stop = bounds[(i + 1) % bounds.size] + (2 * np.pi if i + 1 == bounds.size else 0.0)
            pat = self._patterns_at(alpha, np.array([0.5 * (start + stop)]))[0]
            sectors.append(Sector(float(start), float(stop), pat, self.cone_map(alpha, pat)))
        return ConeFan(alpha, tuple(sectors))

    def _patterns_at(self, alpha, angles):
        tau = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
        return self.pattern(alpha, tau)
