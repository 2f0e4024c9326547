"""The absolute error floor of net_displacement (a body that does not move must converge)."""

import numpy as np
import pytest

from analysis import SineGait, net_displacement, trajectory
from systems import LinkChain, ViscousDrag, scaled_two_link


def test_motionless_body_converges_to_zero():
    # Closed form (see test_invariants): isotropic drag on two equal links keeps the com-mean
    # frame fixed, so every sample of xi is rounding noise; the floor lets it converge.
    chain = LinkChain([0.5, 0.5], ViscousDrag(1.0, 1.0))
    run = trajectory(chain, SineGait(0.8, offset=0.3), n_samples=9)
    np.testing.assert_allclose(run.g, 0.0, atol=1e-13)


def test_floor_does_not_loosen_a_moving_body():
    # The floor is 1e-14 absolute: far below this gait's displacement (~0.06), so the result
    # equals a run whose floor is 100x smaller to the relative target.
    g = net_displacement(scaled_two_link(), SineGait(1.0))
    g_tight = net_displacement(scaled_two_link(), SineGait(1.0), atol=1e-16)
    np.testing.assert_allclose(g, g_tight, rtol=0, atol=1e-10 * np.abs(g).max())


@pytest.mark.parametrize("atol", [-1e-12, np.nan, "small"])
def test_bad_atol_is_named(atol):
    with pytest.raises((ValueError, TypeError), match="atol"):
        net_displacement(scaled_two_link(), SineGait(1.0), atol=atol)
