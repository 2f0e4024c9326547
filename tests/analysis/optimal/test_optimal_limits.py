"""The physical default joint limit (links may not touch) and angles that look like degrees."""

import warnings

import numpy as np
import pytest

from analysis import joint_limits
from analysis.gaits import FourierGait, SineGait
from analysis.joint_limits import LINK_DIAMETER, chain_clearance, default_joint_limit
from analysis.local_optimizer import local_optimize
from analysis.optimal import optimize_gait
from systems import LinkChain, ViscousDrag, purcell, scaled_two_link


def _sampled_clearance(lengths, alpha, n=400):
    """Independent clearance: links as clouds of n points each, brute-force distances.

    Adjacent links: distance from each far end's point to the other link's points;
    others: smallest point-to-point distance. Accurate to about a link length / n."""
    heading = np.concatenate([[0.0], np.cumsum(alpha)])
    joints = np.concatenate(
        [
            [[0.0, 0.0]],
            np.cumsum(
                np.asarray(lengths)[:, None] * np.stack([np.cos(heading), np.sin(heading)], -1), 0
            ),
        ]
    )
    s = np.linspace(0.0, 1.0, n)[:, None]
    clouds = [joints[i] + s * (joints[i + 1] - joints[i]) for i in range(len(lengths))]
    best = np.inf
    for i in range(len(lengths)):
        for j in range(i + 1, len(lengths)):
            if j == i + 1:
                far_i, far_j = clouds[i][0], clouds[j][-1]
                d = min(
                    np.linalg.norm(clouds[j] - far_i, axis=1).min(),
                    np.linalg.norm(clouds[i] - far_j, axis=1).min(),
                )
            else:
                d = np.linalg.norm(clouds[i][:, None] - clouds[j][None], axis=-1).min()
            best = min(best, d)
    return best


def test_two_links_closed_form():
    """Reference: folded by |alpha|, the far end of one of two equal links is
    l sin(pi - |alpha|) from the other's axis; rods of diameter d = 0.1 l touch when that is d:
    |alpha| = pi - arcsin(0.1) = 3.04143."""
    assert default_joint_limit(scaled_two_link()) == pytest.approx(np.pi - np.arcsin(0.1), abs=1e-4)
    assert default_joint_limit(scaled_two_link()) < np.pi


def test_three_equal_links_close_into_a_triangle(monkeypatch):
    """Reference: three equal thin links close into an equilateral triangle at
    alpha_1 = alpha_2 = 2 pi / 3 (the tail link's end meets the head's), and no box below that
    lets them touch; with diameter -> 0 the default is 2 pi / 3."""
    monkeypatch.setattr(joint_limits, "LINK_DIAMETER", 1e-6)
    assert default_joint_limit(purcell()) == pytest.approx(2 * np.pi / 3, abs=2e-3)


@pytest.mark.parametrize(
    "lengths", [[1 / 3, 1 / 3, 1 / 3], [0.2, 0.5, 0.3], [0.25, 0.25, 0.25, 0.25]]
)
def test_default_box_is_clear_and_just_beyond_it_links_touch(lengths):
    """Reference: an independent point-cloud clearance. Every sampled shape in the box keeps
    the links a rod diameter apart (to the cloud's resolution); some shape within 0.02 rad
    outside the box brings two links closer than that."""
    system = LinkChain(lengths, ViscousDrag(1.0, 2.0))
    limit = default_joint_limit(system)
    d = LINK_DIAMETER * min(lengths)
    m = len(lengths) - 1
    rng = np.random.default_rng(0)
    inside = rng.uniform(-limit, limit, (300, m))
    corners = limit * np.array(np.meshgrid(*([[-1.0, 1.0]] * m))).reshape(m, -1).T
    res = max(lengths) / 400
    for alpha in np.concatenate([inside, corners]):
        assert _sampled_clearance(lengths, alpha) >= d - res
    axis = np.linspace(-limit - 0.02, limit + 0.02, 401 if m < 3 else 61)
    grid = np.stack(np.meshgrid(*([axis] * m), indexing="ij"), -1).reshape(-1, m)
    assert np.min(chain_clearance(lengths, grid)) < d
    near = grid[np.argmin(chain_clearance(lengths, grid))]
    assert _sampled_clearance(lengths, near) < d + res


def test_optimisers_default_to_it():
    """optimize_gait's grid box and the optimal Purcell loop stay inside the default limit
    (before: the full range pi, and loops through alpha_2 = -2.96 with folded links)."""
    system = purcell()
    limit = default_joint_limit(system)
    assert 2.0 < limit < 2.1
    r = optimize_gait(system, "efficiency", grid=16, refine=False)
    assert r.grid.limit == limit
    assert np.abs(r.gait.points).max() <= limit
    start = SineGait([2.5, 2.5], phase=[0.0, -1.5])
    loc = local_optimize(system, start, "efficiency", model="first_order", max_iterations=2)
    # imposed at 8 samples per harmonic (local_optimize), so between them within about 1 %
    t = np.linspace(0.0, loc.gait.period, 200)
    assert np.abs(loc.gait(t)).max() <= 1.01 * limit
    # systems without link geometry keep the full range (optimize_gait) / no limit (local)
    assert default_joint_limit(object()) is None


@pytest.mark.parametrize(
    ("make", "name"),
    [
        (lambda: SineGait(57.3), "amplitude"),
        (lambda: SineGait(1.0, offset=-90.0), "offset"),
        (lambda: FourierGait([0.0], [[45.0]], [[0.0]]), "cos"),
        (lambda: local_optimize(purcell(), SineGait([0.5, 0.5], phase=[0, 1]), "efficiency",
                                model="first_order", joint_limit=90.0, max_iterations=1),
         "joint_limit"),
    ],
)  # fmt: skip
def test_degrees_warn_naming_the_argument(make, name):
    with pytest.warns(UserWarning, match=rf"{name} has \|value\| > 2π.*degrees"):
        make()


def test_radians_do_not_warn_and_degree_limits_fail_clearly():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        SineGait(2 * np.pi, offset=-1.0)
        FourierGait([0.3, -0.2], [[1.0, 0.5]], [[0.0, 6.0]])
    with pytest.raises(ValueError, match=r"joint_limit must be in \(0, π\].*degrees"):
        optimize_gait(purcell(), "efficiency", joint_limit=90.0)
