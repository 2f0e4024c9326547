import numpy as np

from systems import scaled_two_link


def test_single_state_shape():
    assert scaled_two_link().body_velocity(np.array([0.3]), np.array([1.0])).shape == (3,)
