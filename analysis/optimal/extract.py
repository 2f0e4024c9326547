r"""From the relaxed indicator ``u`` to closed gaits (MATH.md §6: thresholding).

The level sets :math:`\{u \ge \theta\}` of the relaxed solution are candidate regions; their
boundaries, traversed in the relaxation's orientation, are candidate gaits. Each is resampled
at equal arclength into a closed :class:`~analysis.gaits.WaypointGait`. A retraced stroke (the
degenerate optimum of non-reversible systems, invisible in ``u``) is extracted separately.
"""

from __future__ import annotations

import contourpy
import numpy as np

from analysis.gaits import FourierGait, WaypointGait

from .problem import ShapeGrid

__all__ = ["level_set_loops", "resample_closed", "stroke_gait"]

#: Thresholds tried on ``u / max(u)``.
LEVELS = (0.2, 0.35, 0.5, 0.65, 0.8)


def _signed_area(points):
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def resample_closed(points, n_points: int):
    """Resample a closed polyline ``[k, 2]`` at ``n_points`` equal arclength steps (closed output)."""
    pts = np.asarray(points, dtype=float)
    if not np.array_equal(pts[0], pts[-1]):
        pts = np.vstack([pts, pts[:1]])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    t = np.linspace(0.0, s[-1], n_points + 1)
    out = np.stack([np.interp(t, s, pts[:, i]) for i in range(pts.shape[1])], axis=-1)
    out[-1] = out[0]
    return out


def level_set_loops(u, grid: ShapeGrid, orientation: str, levels=LEVELS, n_points: int = 96):
    r"""Closed boundaries of :math:`\{u/\max u \ge \theta\}` as gaits of the given orientation.

    Parameters
    ----------
    u : ndarray, shape=[n, n]
        Relaxed indicator on the cells of ``grid`` (``ij`` order), 0 on the outer ring.
    grid : ShapeGrid
    orientation : {"ccw", "cw"}
    levels : sequence of float
        Thresholds in ``(0, 1)``.
    n_points : int
        Waypoints per loop.

    Returns
    -------
    list of (float, WaypointGait)
        ``(level, gait)``, the largest loop of every level that has one.
    """
    top = float(np.max(u))
    if top <= 0:
        return []
    c = grid.centres
    gen = contourpy.contour_generator(c, c, u.T / top, line_type="Separate")
    out = []
    for level in levels:
        loops = [ln for ln in gen.lines(level) if ln.shape[0] >= 4]
        if not loops:
            continue
        best = max(loops, key=lambda ln: abs(_signed_area(ln)))
        if abs(_signed_area(best)) < (0.5 * grid.spacing) ** 2:
            continue
        pts = resample_closed(best, n_points)
        if (_signed_area(pts) > 0) != (orientation == "ccw"):
            pts = pts[::-1]
        out.append((level, WaypointGait(pts)))
    return out


def stroke_gait(centre, direction, half_length: float) -> FourierGait:
    r"""A retraced stroke :math:`\alpha(t) = c + \tfrac{\ell}{2}\,\tau\cos t` through ``centre``."""
    direction = np.asarray(direction, dtype=float)
    return FourierGait(np.asarray(centre, float), (half_length * direction)[None], np.zeros((1, 2)))
