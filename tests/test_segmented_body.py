"""Drawing and recording need a body made of segments; anything else is refused clearly."""

import numpy as np
import pytest

from analysis import SineGait, record_trajectory, trajectory
from analysis.output.plots import SegmentedBody, world_link_segments
from finsler import AbstractDissipativeLocomotor, ChannelDissipation
from systems import purcell, scaled_two_link


class PointPair(AbstractDissipativeLocomotor):
    """Two scaled feet on a telescoping axis (the README's inchworm): no segments to draw."""

    shape_dim = 1

    def dissipation(self, alpha):
        n = alpha.shape[0]
        half = (1.0 + alpha[:, 0]) / 2
        one, zero = np.ones(n), np.zeros(n)
        body_map = np.array(
            [[one, zero, zero], [one, zero, zero], [zero, one, -half], [zero, one, half]]
        )
        shape_map = np.array([[-0.5 * one], [0.5 * one], [zero], [zero]])
        return ChannelDissipation(
            body_map, shape_map, np.array([1.0, 1.0, 2.0, 2.0]), np.array([4.0, 4.0, 2.0, 2.0])
        )


def test_link_chains_are_segmented_bodies():
    assert isinstance(scaled_two_link(), SegmentedBody)
    assert isinstance(purcell(), SegmentedBody)
    assert not isinstance(PointPair(), SegmentedBody)


def test_segments_of_a_chain_have_the_link_lengths():
    # Independent of the drawing code: each segment's end-to-end distance is its link length.
    chain = purcell()
    seg = world_link_segments(chain, np.array([[0.4, -0.7]]), g=np.array([[1.0, 2.0, 0.3]]))
    lengths = np.linalg.norm(seg[..., 1, :] - seg[..., 0, :], axis=-1)
    np.testing.assert_allclose(lengths[0], chain.link_lengths, rtol=1e-14)
    # Consecutive links share their joint.
    np.testing.assert_allclose(seg[0, 1:, 0], seg[0, :-1, 1], atol=1e-14)


def test_drawing_a_body_without_segments_names_the_interface(tmp_path):
    body = PointPair()
    with pytest.raises(TypeError, match="system must provide n_links"):
        world_link_segments(body, np.array([[0.2]]))
    run = trajectory(body, SineGait(0.3, offset=0.5), n_samples=11)
    with pytest.raises(TypeError, match="SegmentedBody"):
        record_trajectory(run, body, tmp_path / "run.rrd")
    assert not (tmp_path / "run.rrd").exists()
