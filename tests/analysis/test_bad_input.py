"""Bad input fails at the boundary with a ValueError/TypeError naming the argument."""

import numpy as np
import pytest

from finsler import se2
from systems import LinkChain, ScaledDrag, ViscousDrag, scaled_three_link, scaled_two_link

TWO, THREE = scaled_two_link(), scaled_three_link()
METHODS = ["body_velocity", "power", "drag_pattern", "solve", "link_velocities"]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize(
    ("alpha", "alpha_dot", "error", "match"),
    [
        ([np.nan], [1.0], ValueError, r"alpha must be finite"),
        ([0.1], [np.inf], ValueError, r"alpha_dot must be finite"),
        ([0.1, 0.2], [1.0], ValueError, r"alpha must have shape \(\.\.\., 1\)"),
        ([0.1], np.ones((4, 2)), ValueError, r"alpha_dot must have shape \(\.\.\., 1\)"),
        (0.1, [1.0], ValueError, r"alpha must have shape \(\.\.\., 1\)"),
        (
            np.zeros((3, 1)),
            np.zeros((4, 1)),
            ValueError,
            r"batch shapes do not broadcast: alpha batch shape \(3,\), alpha_dot batch shape \(4,\)",
        ),
        (["a"], [1.0], TypeError, r"alpha must be an array of real numbers"),
        (None, [1.0], TypeError, r"alpha must be an array of real numbers"),
        ([0.1], "1.0", TypeError, r"alpha_dot must be an array of real numbers"),
        ([0.1], [1j], TypeError, r"alpha_dot must be an array of real numbers"),
        ([True], [1.0], TypeError, r"alpha must be an array of real numbers"),
        ([[0.1], [0.2, 0.3]], [1.0], TypeError, r"alpha must be an array of real numbers"),
        (np.array([object()]), [1.0], TypeError, r"alpha must be an array of real numbers"),
    ],
)
def test_bad_states(method, alpha, alpha_dot, error, match):
    with pytest.raises(error, match=match):
        getattr(TWO, method)(alpha, alpha_dot)


@pytest.mark.parametrize("method", ["body_velocity", "power", "solve", "drag_pattern"])
def test_unknown_solver(method):
    with pytest.raises(
        ValueError, match=r"solver must be one of \['auto', 'enumerate', 'newton'\]"
    ):
        getattr(TWO, method)([0.1], [1.0], solver="simplex")


@pytest.mark.parametrize(
    ("lengths", "error", "match"),
    [
        ([0.5], ValueError, r"link_lengths must name at least 2 links"),
        ([], ValueError, r"link_lengths must name at least 2 links"),
        ([0.5, 0.0], ValueError, r"link_lengths must all be > 0"),
        ([0.5, -1.0], ValueError, r"link_lengths must all be > 0"),
        ([0.5, np.inf], ValueError, r"link_lengths must be finite"),
        ([0.5, np.nan], ValueError, r"link_lengths must be finite"),
        ([[0.5, 0.5]], ValueError, r"link_lengths must be a 1-D sequence"),
        (["a", "b"], TypeError, r"link_lengths must be an array of real numbers"),
        (None, TypeError, r"link_lengths must be an array of real numbers"),
    ],
)
def test_bad_link_lengths(lengths, error, match):
    with pytest.raises(error, match=match):
        LinkChain(lengths, ScaledDrag())


@pytest.mark.parametrize(
    ("make", "error", "match"),
    [
        (lambda: ViscousDrag(0.0, 2.0), ValueError, r"longitudinal must be finite and > 0"),
        (lambda: ViscousDrag(1.0, -2.0), ValueError, r"lateral must be finite and > 0"),
        (lambda: ViscousDrag(np.nan, 2.0), ValueError, r"longitudinal must be finite and > 0"),
        (lambda: ScaledDrag(np.inf, 4.0, 2.0), ValueError, r"forward must be finite and > 0"),
        (lambda: ScaledDrag(1.0, 0.0, 2.0), ValueError, r"backward must be finite and > 0"),
        (lambda: ScaledDrag(1.0, 4.0, -np.inf), ValueError, r"lateral must be finite and > 0"),
        (lambda: ScaledDrag("1", 4.0, 2.0), TypeError, r"forward must be a real number"),
        (lambda: ScaledDrag(1.0, True, 2.0), TypeError, r"backward must be a real number"),
        (lambda: ViscousDrag(None, 2.0), TypeError, r"longitudinal must be a real number"),
    ],
)
def test_bad_drag(make, error, match):
    with pytest.raises(error, match=match):
        make()


@pytest.mark.parametrize(
    ("drag", "match"),
    [
        ("viscous", r"drag must be an AbstractLinkDrag \(e.g. ViscousDrag, ScaledDrag\)"),
        (1.0, r"drag must be an AbstractLinkDrag \(e.g. ViscousDrag, ScaledDrag\)"),
        ([ScaledDrag()], r"drag must be an AbstractLinkDrag or a sequence of 2 of them"),
        ([ScaledDrag(), 1.0], r"drag must be an AbstractLinkDrag or a sequence of 2 of them"),
    ],
)
def test_bad_drag_argument(drag, match):
    with pytest.raises(TypeError, match=match):
        LinkChain([0.5, 0.5], drag)


@pytest.mark.parametrize(
    ("frame", "error", "match"),
    [
        (
            "middle",
            ValueError,
            r"frame must be one of \['com-mean', 'centered', 'tail', 'head'\] or a link index",
        ),
        (2, ValueError, r"frame link index must be in \[0, 1\]"),
        (-1, ValueError, r"frame link index must be in \[0, 1\]"),
        (True, TypeError, r"frame must be a string in"),
        (0.5, TypeError, r"frame must be a string in"),
    ],
)
def test_bad_frame(frame, error, match):
    with pytest.raises(error, match=match):
        LinkChain([0.5, 0.5], ScaledDrag(), frame)


def test_bad_geometry_and_connection_input():
    with pytest.raises(ValueError, match=r"alpha must have shape \(\.\.\., 2\)"):
        THREE.link_poses([0.1])
    with pytest.raises(ValueError, match=r"alpha must be finite"):
        THREE.body_frame([0.1, np.nan])
    with pytest.raises(ValueError, match=r"tau must have shape \(\.\.\., 2\)"):
        THREE.connection.odd([0.1, 0.2], [1.0])
    with pytest.raises(ValueError, match=r"pattern must be a bool array of shape \(\.\.\., 3\)"):
        THREE.connection.cone_map([0.1, 0.2], np.array([True, False]))
    with pytest.raises(ValueError, match=r"v must have shape \(\.\.\., 2\)"):
        THREE.metric.fundamental_tensor([0.1, 0.2], [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match=r"batch shapes do not broadcast"):
        THREE.metric.fundamental_tensor(np.zeros((3, 2)), np.ones((2, 2)))


@pytest.mark.parametrize("fn", [se2.exp, se2.log, se2.inverse, se2.adjoint, se2.to_matrix])
def test_bad_se2_input(fn):
    with pytest.raises(ValueError, match=r"must have shape \(\.\.\., 3\)"):
        fn([1.0, 2.0])
    with pytest.raises(ValueError, match=r"must be finite"):
        fn([1.0, 2.0, np.nan])
    with pytest.raises(TypeError, match=r"must be an array of real numbers"):
        fn("pose")


def test_bad_compose_names_its_argument():
    with pytest.raises(ValueError, match=r"g2 must have shape"):
        se2.compose([0.0, 0.0, 0.0], [1.0])
    with pytest.raises(ValueError, match=r"points must have shape \(\.\.\., 2\)"):
        se2.transform_points([0.0, 0.0, 0.0], [1.0, 2.0, 3.0])


def test_metric_and_connection_reject_a_non_system():
    from finsler import PiecewiseConnection, PowerMetric

    with pytest.raises(TypeError, match="system must be an AbstractLocomotor"):
        PowerMetric("x")
    with pytest.raises(TypeError, match="system must be an AbstractDissipativeLocomotor"):
        PiecewiseConnection(object())


def test_n_directions_must_be_an_integer():
    """8.0 used to pass the multiple-of-8 check and fail later as an IndexError."""
    from analysis.optimal import optimize_gait

    with pytest.raises(TypeError, match="n_directions must be an integer, got float"):
        optimize_gait(THREE, "efficiency", n_directions=8.0, grid=8, refine=False)
    with pytest.raises(ValueError, match="n_directions must be a multiple of 8"):
        optimize_gait(THREE, "efficiency", n_directions=12, grid=8, refine=False)
