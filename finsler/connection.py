r"""The piecewise connection form of a dissipative locomotor (docs/math.md §3).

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

from .contract import DissipativeLocomotor
from .dissipation import ChannelDissipation
from .pattern import DragPattern, as_pattern_array
from .validation import as_float_array, as_int

# Bisection steps on each boundary bracket of width 2π/resolution: both end far below
# 1e-14 rad (one shape at the finer default resolution, grids at the cheaper one).
_FAN_BISECTIONS = 60
_GRID_BISECTIONS = 48

__all__ = ["ConeFan", "FanGrid", "PiecewiseConnection", "Sector"]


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
class FanGrid:
    r"""The fans of cones of a 2-D system at a batch of shapes.

    Sector ``i`` at a shape spans directions ``[boundaries[..., i], boundaries[..., i + 1]]``;
    sectors past ``n_sectors`` are padding of zero width (both ends ``boundaries[..., 0] + 2π``)
    that repeat the last pattern and map.

    Attributes
    ----------
    alpha : ndarray, shape=[..., 2]
    boundaries : ndarray, shape=[..., S + 1]
        Non-decreasing; ``boundaries[..., -1] = boundaries[..., 0] + 2π``.
    patterns : ndarray of bool, shape=[..., S, n_asym]
        Sign pattern of the asymmetric channels on each sector (True: backward).
    linear_maps : ndarray, shape=[..., S, 3, 2]
        :math:`A_s(\alpha)` on each sector.
    n_sectors : ndarray of int, shape=[...]
        Number of sectors found (1 when the pattern never changes, e.g. reversible drag).
    """

    alpha: np.ndarray
    boundaries: np.ndarray
    patterns: np.ndarray
    linear_maps: np.ndarray
    n_sectors: np.ndarray

    @property
    def widths(self):
        """Angular width of each sector, ``shape=[..., S]`` (0 for padding)."""
        return np.diff(self.boundaries, axis=-1)

    def pattern_measure(self):
        r"""Angular measure of the directions with each sign pattern, ``shape=[..., 2**n_asym]``.

        Pattern code ``c`` has channel ``j`` backward when bit ``j`` of ``c`` is set; the
        measures at a shape sum to :math:`2\pi`.
        """
        n_asym = self.patterns.shape[-1]
        codes = np.sum(self.patterns * (1 << np.arange(n_asym)), axis=-1)  # [..., S]
        onehot = codes[..., None] == np.arange(2**n_asym)
        return np.sum(onehot * self.widths[..., None], axis=-2)


def _unit(angles):
    return np.stack([np.cos(angles), np.sin(angles)], axis=-1)


@dataclass(frozen=True)
class PiecewiseConnection:
    """The connection of an :class:`~finsler.locomotor.AbstractDissipativeLocomotor`.

    Parameters
    ----------
    system : AbstractDissipativeLocomotor
    """

    system: DissipativeLocomotor

    def __post_init__(self):
        if not isinstance(self.system, DissipativeLocomotor):
            raise TypeError(
                "system must be an AbstractDissipativeLocomotor (the connection's cones come "
                f"from its dissipation channels), got {type(self.system).__name__}"
            )

    def __call__(self, alpha, alpha_dot):
        r"""Body velocity :math:`A(\alpha, \dot\alpha)`, ``shape=[..., 3]``."""
        return self.system.body_velocity(alpha, alpha_dot)

    def pattern(self, alpha, alpha_dot):
        """Drag pattern of the direction-dependent channels, bool ``shape=[..., n_asym]``.

        True where a channel runs backward: the :class:`~finsler.pattern.DragPattern` layout
        (``DragPattern(result)`` gives codes and labels); as ``system.pattern``.
        """
        return self.system.pattern(alpha, alpha_dot)

    def cone_map(self, alpha, pattern):
        r"""Linear map :math:`A_s(\alpha)` of a drag pattern, ``shape=[..., 3, m]``.

        The one cone-map API: on the cone of ``pattern`` the body velocity is
        :math:`\xi = A_s(\alpha)\dot\alpha`.

        Parameters
        ----------
        alpha : array_like, shape=[..., m]
        pattern : DragPattern or array_like of bool, shape=[..., n_asym]
            True where a direction-dependent channel runs backward; batch shapes broadcast.
        """
        m = self.system.shape_dim
        alpha = as_float_array(alpha, "alpha", trailing=m)
        asym = self.system.direction_dependent
        pattern = as_pattern_array(pattern, asym.size)
        batch = np.broadcast_shapes(alpha.shape[:-1], pattern.shape[:-1])
        alpha = np.broadcast_to(alpha, batch + (m,)).reshape(-1, m)
        diss = self.system.dissipation(alpha)
        if not isinstance(diss, ChannelDissipation):
            raise TypeError(
                "cone maps are the linear maps of quadratic channels: the system's dissipation "
                f"must be a ChannelDissipation, got {type(diss).__name__}"
            )
        pattern = DragPattern(np.broadcast_to(pattern, batch + (asym.size,)))
        a = diss._cone_map(pattern.channel_mask(asym, diss.n_channels))  # [3, m, N]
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
            Number of sampled directions, >= 8.
        """
        self._check_planar()
        alpha = as_float_array(alpha, "alpha", trailing=2)
        if alpha.ndim != 1:
            raise ValueError(f"alpha must be one shape of shape (2,), got {alpha.shape}")
        grid = self._fans(alpha[None], as_int(resolution, "resolution", 8), _FAN_BISECTIONS)
        b = grid.boundaries[0]
        sectors = tuple(
            Sector(float(b[i]), float(b[i + 1]), grid.patterns[0, i], grid.linear_maps[0, i])
            for i in range(int(grid.n_sectors[0]))
        )
        return ConeFan(alpha, sectors)

    def fan_grid(self, alpha, resolution: int = 256) -> FanGrid:
        """Fans of cones of a 2-D shape space at many shapes at once.

        Directions are sampled at ``resolution`` angles per shape; each interval where the
        pattern changes is bisected (all shapes together) to rounding. Sectors narrower than
        ``2π / resolution``, or two boundaries inside one sampling interval, can be missed.

        Parameters
        ----------
        alpha : array_like, shape=[..., 2]
        resolution : int
            Number of sampled directions, >= 8.

        Returns
        -------
        FanGrid
        """
        self._check_planar()
        resolution = as_int(resolution, "resolution", 8)
        alpha = as_float_array(alpha, "alpha", trailing=2)
        return self._fans(alpha, resolution, _GRID_BISECTIONS)

    def _check_planar(self):
        if self.system.shape_dim != 2:
            raise ValueError(
                f"system must have a 2-D shape space for cone fans, got m={self.system.shape_dim}"
            )

    def _fans(self, alpha, resolution, bisections):
        """The fans at validated shapes ``alpha`` (``shape=[..., 2]``)."""
        batch = alpha.shape[:-1]
        flat = alpha.reshape(-1, 2)
        n = flat.shape[0]
        step = 2 * np.pi / resolution
        angles = np.arange(resolution) * step
        pats = self.pattern(flat[:, None, :], _unit(angles)[None])  # [n, R, n_asym]
        change = np.any(pats != np.roll(pats, -1, axis=1), axis=-1)  # between sample j and j+1
        point, j = np.nonzero(change)
        lo, hi = angles[j], angles[j] + step
        left = pats[point, j]
        for _ in range(bisections if point.size else 0):  # all boundaries at once
            mid = 0.5 * (lo + hi)
            same = np.all(self.pattern(flat[point], _unit(mid)) == left, axis=-1)
            lo, hi = np.where(same, mid, lo), np.where(same, hi, mid)
        counts = np.bincount(point, minlength=n)
        n_sectors = np.maximum(counts, 1)
        s_max = int(n_sectors.max(initial=1))
        # Slot k of a shape holds its k-th boundary (sorted, since j is sorted within a shape).
        slot = np.arange(point.size) - np.concatenate([[0], np.cumsum(counts)[:-1]])[point]
        start = np.zeros(n)
        start[counts > 0] = 0.5 * (lo + hi)[slot == 0]
        bounds = np.repeat((start + 2 * np.pi)[:, None], s_max + 1, axis=1)
        bounds[point, slot] = 0.5 * (lo + hi)
        bounds[counts == 0, 0] = 0.0
        sector_pats = np.repeat(pats[:, :1], s_max, axis=1)  # constant fans: the only pattern
        sector_pats[point, slot] = pats[point, (j + 1) % resolution]
        last = np.maximum(counts - 1, 0)
        pad = np.arange(s_max)[None, :] > last[:, None]
        sector_pats = np.where(
            pad[..., None], sector_pats[np.arange(n), last][:, None], sector_pats
        )
        maps = self.cone_map(flat[:, None, :], sector_pats)  # [n, S, 3, 2]
        return FanGrid(
            alpha=alpha,
            boundaries=bounds.reshape(batch + (s_max + 1,)),
            patterns=sector_pats.reshape(batch + sector_pats.shape[1:]),
            linear_maps=maps.reshape(batch + maps.shape[1:]),
            n_sectors=n_sectors.reshape(batch),
        )
