"""Figure functions: what is drawn is what was asked for (read back from the artists).

References are independent: link geometry by hand (lengths, joint, angle), the paper's
V-shape of the x ramps (both arrows rise because A+_x > 0 > A-_x, checked on the system),
the shoelace area of the shaded polygon against a trapezoid integral of the same curve, and
SE(2) identities for the Fig. 4(c) arc.
"""

import matplotlib.image
import numpy as np
import pytest
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.quiver import Quiver

from analysis import SineGait, compare_prediction, fan_grid, motility, trajectory
from analysis.output import height_plots
from analysis.output.height_plots import FanMaps, fan_maps, plot_fan_maps
from analysis.output.plots import (
    pattern_label,
    plot_endpoint,
    plot_gait_area,
    plot_motility,
    plot_quadrant_map,
    plot_slope_field,
    world_link_segments,
)
from finsler import se2
from systems import (
    LinkChain,
    ScaledDrag,
    purcell,
    scaled_three_link,
    scaled_two_link,
    viscous_two_link,
)


def axes(n=1):
    fig = Figure()
    return fig.subplots(1, n) if n > 1 else fig.subplots()


def test_pattern_label():
    assert pattern_label(np.array([True, False])) == "RS"
    np.testing.assert_array_equal(
        pattern_label(np.array([[False, False, True], [True, True, True]])), ["SSR", "RRR"]
    )
    with pytest.raises(TypeError, match="pattern must be a bool array"):
        pattern_label(np.array([1, 0]))


def test_world_link_segments_geometry():
    system = LinkChain([0.3, 0.5, 0.2], ScaledDrag(), frame="com-mean")
    alpha = np.array([[0.4, -0.9], [1.1, 0.2]])
    g = np.array([[0.5, -1.0, 0.7], [0.0, 2.0, -2.0]])
    seg = world_link_segments(system, alpha, g)
    assert seg.shape == (2, 3, 2, 2)
    d = seg[..., 1, :] - seg[..., 0, :]
    np.testing.assert_allclose(np.hypot(d[..., 0], d[..., 1]), [[0.3, 0.5, 0.2]] * 2)
    np.testing.assert_allclose(seg[:, :-1, 1], seg[:, 1:, 0], atol=1e-12)  # joints shared
    theta = np.arctan2(d[..., 1], d[..., 0])
    np.testing.assert_allclose(se2.wrap_angle(np.diff(theta, axis=-1)), alpha, atol=1e-12)
    # Length-weighted centre and mean angle of the links are the com-mean body frame g.
    centre = np.einsum("i,nik->nk", [0.3, 0.5, 0.2], seg.mean(axis=2))
    np.testing.assert_allclose(centre, g[:, :2], atol=1e-12)
    body = world_link_segments(system, alpha)
    np.testing.assert_allclose(se2.transform_points(g[:, None, None], body), seg, atol=1e-12)


def test_plot_motility_draws_both_branches():
    system = scaled_two_link()
    alpha = np.linspace(-2, 2, 41)
    plus, minus = motility(system, alpha[:, None])
    ax = plot_motility(axes(3), alpha, plus, minus)
    for c, a in enumerate(ax):
        lines = [ln for ln in a.get_lines() if len(ln.get_xdata()) == alpha.size]
        np.testing.assert_array_equal(lines[0].get_ydata(), plus[:, c])
        np.testing.assert_array_equal(lines[1].get_ydata(), minus[:, c])
    (single,) = plot_motility([axes()], alpha, plus, components=[1])
    assert len([ln for ln in single.get_lines() if len(ln.get_xdata()) == alpha.size]) == 1


def test_slope_field_bends_x_ramps_into_vs():
    system = scaled_two_link()
    alpha = np.linspace(-2.5, 2.5, 10)
    plus, minus = motility(system, alpha[:, None])
    ax = plot_slope_field(axes(), alpha, plus, minus, component=0, half_width=0.2)
    right, left = [c for c in ax.collections if isinstance(c, Quiver)]
    np.testing.assert_allclose(right.U, 0.2)
    np.testing.assert_allclose(left.U, -0.2)
    np.testing.assert_allclose(right.V, 0.2 * plus[:, 0])
    np.testing.assert_allclose(left.V, -0.2 * minus[:, 0])
    assert np.all(right.V > 0) and np.all(left.V > 0)  # a V: up on both sides


def test_slope_field_reversible_arrows_are_straight():
    system = viscous_two_link()
    alpha = np.linspace(-2.5, 2.5, 10)
    a, _ = motility(system, alpha[:, None])
    ax = plot_slope_field(axes(), alpha, a, component=1)
    right, left = [c for c in ax.collections if isinstance(c, Quiver)]
    np.testing.assert_allclose(left.V, -right.V)  # one straight double-sided arrow


def test_gait_area_shades_the_swept_range():
    alpha = np.linspace(-3, 3, 601)
    curve = np.stack([np.sin(alpha) ** 2, np.zeros_like(alpha), alpha**3], axis=-1)
    ax = plot_gait_area(axes(), alpha, curve, -0.5, 1.25, component=0, area=0.5)
    (poly,) = [c for c in ax.collections if isinstance(c, PolyCollection)]
    xy = poly.get_paths()[0].vertices
    shoelace = 0.5 * abs(np.dot(xy[:-1, 0], xy[1:, 1]) - np.dot(xy[1:, 0], xy[:-1, 1]))
    inside = (alpha >= -0.5) & (alpha <= 1.25)
    ref = np.sum(0.5 * (curve[inside, 0][1:] + curve[inside, 0][:-1]) * np.diff(alpha[inside]))
    assert shoelace == pytest.approx(ref, rel=1e-9)
    assert "+0.5" in ax.get_legend().get_texts()[1].get_text()


def test_endpoint_arc_runs_from_start_to_prediction():
    system = scaled_two_link()
    gait = SineGait(0.75, offset=0.75)
    p = compare_prediction(system, gait)
    tr = trajectory(system, gait, n_samples=51)
    ax = plot_endpoint(axes(), tr.g, p, n_arc=30)
    arc = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"][0]
    x, y = arc.get_xdata(), arc.get_ydata()
    assert (x[0], y[0]) == (0.0, 0.0)
    np.testing.assert_allclose([x[-1], y[-1]], p.predicted[:2], atol=1e-12)
    # The arc is a circle through 0 (constant twist): |p - centre| is constant.
    v, w = p.pre_exponential[:2], p.pre_exponential[2]
    centre = np.array([-v[1], v[0]]) / w
    np.testing.assert_allclose(np.hypot(x - centre[0], y - centre[1]), np.hypot(*centre))


def test_quadrant_map_labels_and_sketches():
    system = scaled_two_link()
    ax = axes()
    quadrants = plot_quadrant_map(ax, system, resolution=20)
    # Independent check of each quadrant: sign of each link's own longitudinal velocity.
    for (sd, sa), label in quadrants.items():
        v = system.link_velocities([sa * 0.9], [float(sd)])[..., 0]
        assert label == "".join("R" if x < 0 else "S" for x in v)
    assert len(ax.child_axes) == 4
    assert len(ax.get_images()) == 1


def test_bad_input():
    alpha = np.linspace(-1, 1, 5)
    good = np.zeros((5, 3))
    with pytest.raises(ValueError, match="component"):
        plot_slope_field(axes(), alpha, good, component=3)
    with pytest.raises(ValueError, match="a_plus"):
        plot_motility([axes()], alpha, np.zeros((4, 3)), components=[0])
    with pytest.raises(ValueError, match="a_minus"):
        plot_motility([axes()], alpha, good, np.zeros((5, 2)), components=[0])
    with pytest.raises(ValueError, match="one axis per component"):
        plot_motility([axes()], alpha, good)
    with pytest.raises(ValueError, match="alpha_min < alpha_max"):
        plot_gait_area(axes(), alpha, good, 1.0, -1.0)
    with pytest.raises(ValueError, match="system must have one joint"):
        plot_quadrant_map(axes(), scaled_three_link())
    with pytest.raises(ValueError, match="a_plus must be finite"):
        plot_motility([axes()], alpha, np.full((5, 3), np.nan), components=[0])


# ---------------------------------------------------------------- fan maps over a shape grid
def test_pattern_label_without_direction_dependent_channels():
    assert pattern_label(np.zeros(0, dtype=bool)) == "-"
    np.testing.assert_array_equal(pattern_label(np.zeros((2, 3, 0), dtype=bool)), [["-"] * 3] * 2)


def test_fan_maps_of_a_reversible_chain_have_one_pattern():
    """Reversible drag: one cone everywhere, whose pattern every direction uses (fraction 1)."""
    axis = np.linspace(-1.0, 1.0, 5)
    grid = np.stack(np.meshgrid(axis, axis, indexing="ij"), axis=-1)
    fig = plot_fan_maps(fan_grid(purcell(), grid), axis, axis, title="purcell")
    first, second = [ax for ax in fig.axes if ax.get_images()]  # colour bars have none
    assert second.get_title() == "reversible (one pattern): fraction of directions"
    np.testing.assert_array_equal(second.get_images()[0].get_array(), np.ones((5, 5)))
    np.testing.assert_array_equal(first.get_images()[0].get_array(), np.ones((5, 5)))
    # A regular grid is drawn as an image whose pixels are centred on the grid points.
    np.testing.assert_allclose(first.get_images()[0].get_extent(), [-1.25, 1.25, -1.25, 1.25])


def test_fan_maps_in_blocks_equal_the_full_fan_grid(monkeypatch):
    """Reference: FanMaps of one full fan_grid call; fan_maps computes it in several blocks."""
    system = scaled_three_link()
    a1, a2 = np.linspace(-1.2, 1.0, 7), np.linspace(-0.9, 1.3, 4)
    grid = np.stack(np.meshgrid(a1, a2, indexing="ij"), axis=-1)
    full = FanMaps.of(fan_grid(system, grid))
    monkeypatch.setattr(height_plots, "_BLOCK_STATES", 2 * a2.size)  # 2 rows per block
    blocks = fan_maps(system, a1, a2)
    np.testing.assert_array_equal(blocks.n_sectors, full.n_sectors)
    np.testing.assert_allclose(blocks.fractions, full.fractions, atol=1e-15)
    np.testing.assert_allclose(blocks.fractions.sum(axis=-1), 1.0)
    assert blocks.n_asym == 3 and blocks.fractions.shape == (7, 4, 8)
    fig = plot_fan_maps(blocks, a1, a2)
    assert len([ax for ax in fig.axes if ax.get_images()]) == 9  # sectors + 8 patterns


def test_fan_maps_refuse_a_grid_too_large_before_computing():
    axis = np.linspace(-1, 1, 20000)
    with pytest.raises(
        ValueError, match=r"20000x20000 grid with 8 patterns would take about 28.8 GB"
    ):
        fan_maps(scaled_three_link(), axis, axis)
    with pytest.raises(TypeError, match="fan must be a FanGrid"):
        plot_fan_maps(np.zeros((3, 3)), axis[:3], axis[:3])


def test_cli_grid_plot_of_reversible_three_link_systems(tmp_path):
    """`finsler connection purcell --points 9 --grid-plot fan.png`, and a reversible file."""
    from analysis.app.cli import main

    config = tmp_path / "viscous.toml"
    config.write_text("[system]\nlink_lengths = [0.2, 0.5, 0.3]\n")  # viscous drag by default
    for system in ("purcell", str(config)):
        png = tmp_path / "fan.png"
        assert main(["connection", system, "--points", "9", "--grid-plot", str(png)]) == 0
        assert matplotlib.image.imread(png).ndim == 3
