"""A dissipation of homogeneity degree 1, defined here, runs through the unchanged framework.

``EuclideanDissipation`` is :math:`D(\\xi; \\dot\\alpha) = \\lVert T\\xi + W\\dot\\alpha\\rVert_2`:
convex and positively 1-homogeneous (a stand-in for rate-independent friction, for which
:math:`F = P`). Its minimiser is the least-squares body velocity. Reference values: the
residual norm of ``numpy.linalg.lstsq`` on the dense system of each state, built here.
"""

import numpy as np
from reference_systems import Slider

from finsler.testing import check_system

SYSTEM = Slider()


def test_passes_the_degree_aware_conformance_check():
    report = check_system(SYSTEM, n_states=10)
    assert report.passed, report


def test_norm_is_the_power_and_both_are_the_least_squares_residual():
    rng = np.random.default_rng(2)
    alpha, v = rng.uniform(-1, 1, (6, 2)), rng.normal(size=(6, 2))
    diss = SYSTEM.dissipation(alpha)
    expected = []
    for i in range(6):
        t, w = diss.body_map[:, :, i], diss.shape_map[:, :, i] @ v[i]
        _, residual, _, _ = np.linalg.lstsq(t, -w, rcond=None)
        expected.append(np.sqrt(residual[0]))
    np.testing.assert_allclose(SYSTEM.power(alpha, v), expected, rtol=1e-12)
    np.testing.assert_allclose(SYSTEM.metric.norm(alpha, v), expected, rtol=1e-12)  # F = P
    np.testing.assert_array_equal(
        SYSTEM.metric.norm_of_power(SYSTEM.power(alpha, v)), SYSTEM.power(alpha, v)
    )
    np.testing.assert_allclose(SYSTEM.power(alpha, 3.0 * v), 3.0 * np.array(expected), rtol=1e-12)


class WrongDegree(Slider):
    """Claims quadratic power while its dissipation is 1-homogeneous."""

    homogeneity = 2


def test_a_wrong_homogeneity_claim_is_caught():
    report = check_system(WrongDegree(), n_states=6, raise_on_failure=False)
    failed = {r.name: r.message for r in report.failures}
    assert "power must be positively 2-homogeneous" in failed["physics"]
    assert "dissipation homogeneity 1 differs from the system's 2" in failed["dissipation_layout"]
