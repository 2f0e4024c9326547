"""A dissipation that does not determine the body velocity raises one clear ValueError.

The systems here forget their lateral channels (everywhere, or at the shapes where a
coefficient-like factor vanishes), so some body velocity dissipates nothing: by
construction the base normal matrix is singular exactly at those states, which gives the
expected count and first index.
"""

import warnings

import numpy as np
import pytest

from finsler import AbstractDissipativeLocomotor, ChannelDissipation, UndeterminedBodyVelocity
from finsler.locomotor import CHUNK
from finsler.testing import check_system


class FeetOnly(AbstractDissipativeLocomotor):
    """The README's inchworm without its lateral channels: v_y and omega are free."""

    shape_dim = 1

    def dissipation(self, alpha):
        n = alpha.shape[0]
        one, zero = np.ones(n), np.zeros(n)
        body_map = np.array([[one, zero, zero], [one, zero, zero]])
        shape_map = np.array([[-0.5 * one], [0.5 * one]])
        return ChannelDissipation(body_map, shape_map, np.array([1.0, 1.0]), np.array([4.0, 4.0]))


class SometimesSlippery(AbstractDissipativeLocomotor):
    """Lateral channels whose body-map rows vanish where alpha_0 = 0."""

    shape_dim = 1

    def dissipation(self, alpha):
        n = alpha.shape[0]
        half = (1.0 + alpha[:, 0]) / 2
        one, zero, grip = np.ones(n), np.zeros(n), alpha[:, 0]
        body_map = np.array(
            [
                [one, zero, zero],
                [one, zero, zero],
                [zero, grip, -half * grip],
                [zero, grip, half * grip],
            ]
        )
        shape_map = np.array([[-0.5 * one], [0.5 * one], [zero], [zero]])
        forward, backward = np.array([1.0, 1.0, 2.0, 2.0]), np.array([4.0, 4.0, 2.0, 2.0])
        return ChannelDissipation(body_map, shape_map, forward, backward)


@pytest.mark.parametrize("solver", ["auto", "enumerate", "newton"])
def test_one_clear_error_and_no_numpy_warning(solver):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no divide-by-zero RuntimeWarning on the way
        with pytest.raises(ValueError, match=r"does not determine the body velocity at 3 of 3"):
            FeetOnly().body_velocity([[0.1], [0.2], [0.3]], [[1.0], [-1.0], [0.5]], solver)


def test_count_and_first_index_across_solver_blocks():
    """Singular only where alpha_0 = 0: indices 5 and CHUNK + 7 of CHUNK + 20 states."""
    n = CHUNK + 20
    alpha = np.full((n, 1), 0.3)
    alpha[[5, CHUNK + 7]] = 0.0
    # Solving stops in the first block with a bad state; the message says how far it got.
    first = rf"at 1 of the first {CHUNK} of {n} state\(s\) solved before stopping \(first: flat index 5\)"
    with pytest.raises(UndeterminedBodyVelocity, match=first) as info:
        SometimesSlippery().power(alpha, np.ones((n, 1)))
    assert info.value.indices.tolist() == [5]
    alpha[5] = 0.3
    with pytest.raises(
        UndeterminedBodyVelocity, match=rf"at 1 of {n} state\(s\) \(first: flat index {CHUNK + 7}\)"
    ):
        SometimesSlippery().solve(alpha, np.ones((n, 1)))
    assert np.all(np.isfinite(SometimesSlippery().power(np.full((4, 1), 0.3), np.ones((4, 1)))))


def test_the_error_says_what_to_check():
    with pytest.raises(ValueError, match="check that the channels' body_map constrains every body"):
        FeetOnly().solve([0.1], [1.0])


def test_check_system_reports_one_failure():
    report = check_system(FeetOnly(), raise_on_failure=False)
    assert [r.name for r in report.failures] == ["determined"]
    assert "does not determine the body velocity" in report.failures[0].message
    assert len(report.results) == 1
