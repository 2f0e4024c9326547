"""Extraction of gaits from the relaxed indicator (analysis.optimal.extract)."""

import numpy as np
import pytest

from analysis.optimal import ShapeGrid, level_set_loops, resample_closed
from analysis.optimal.extract import signed_area


def _field(grid, inside):
    c = grid.centres
    x, y = np.meshgrid(c, c, indexing="ij")
    u = inside(x, y).astype(float)
    u[[0, -1]] = 0.0
    u[:, [0, -1]] = 0.0
    return u


@pytest.mark.parametrize("orientation", ["ccw", "cw"])
def test_disc_level_set_is_a_circle_of_the_right_orientation(orientation):
    """Closed form: u = 1 on a disc of radius 1 -> at level 0.5 a loop of area pi (the
    contour passes midway between inside and outside cell centres), signed by orientation;
    lower levels lie further out."""
    grid = ShapeGrid(2, 2.0, 64)
    u = _field(grid, lambda x, y: x**2 + y**2 <= 1.0)
    loops = level_set_loops(u, grid, orientation, levels=(0.2, 0.5, 0.8))
    areas = [signed_area(gait.points[:-1]) for _, gait in loops]
    assert len(areas) == 3
    assert abs(areas[1]) == pytest.approx(np.pi, rel=0.02)
    assert abs(areas[0]) > abs(areas[1]) > abs(areas[2])
    assert all((a > 0) == (orientation == "ccw") for a in areas)


def test_annulus_gives_one_path_with_the_annulus_area():
    """Closed form: an annulus 0.6 <= r <= 1.5 has area pi (1.5^2 - 0.6^2). The bridged path
    (outer loop one way, inner loop the other, joined by a retraced bridge) encloses exactly
    that signed area: the bridge's two traversals cancel in the shoelace sum."""
    grid = ShapeGrid(2, 2.0, 96)
    u = _field(grid, lambda x, y: (x**2 + y**2 <= 1.5**2) & (x**2 + y**2 >= 0.6**2))
    loops = level_set_loops(u, grid, "ccw", levels=(0.5,))
    assert len(loops) == 2  # the outer loop alone, and the bridged path
    outer, bridged = (g.points for _, g in loops)
    assert signed_area(outer[:-1]) == pytest.approx(np.pi * 1.5**2, rel=0.03)
    assert signed_area(bridged[:-1]) == pytest.approx(np.pi * (1.5**2 - 0.6**2), rel=0.03)
    assert np.array_equal(bridged[0], bridged[-1])


def test_empty_field_gives_no_loops():
    grid = ShapeGrid(2, 1.0, 16)
    assert level_set_loops(np.zeros((16, 16)), grid, "ccw") == []


def test_resample_closed_keeps_the_polygon_closed_and_its_perimeter():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    pts = resample_closed(square, 40)
    assert np.array_equal(pts[0], pts[-1]) and pts.shape == (41, 2)
    assert np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)) == pytest.approx(4.0)
