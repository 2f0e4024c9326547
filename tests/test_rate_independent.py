"""A dissipation of homogeneity degree 1, defined here, runs through the unchanged framework.

``EuclideanDissipation`` is :math:`D(\\xi; \\dot\\alpha) = \\lVert T\\xi + W\\dot\\alpha\\rVert_2`:
convex and positively 1-homogeneous (a stand-in for rate-independent friction, for which
:math:`F = P`). Its minimiser is the least-squares body velocity. Reference values: the
residual norm of ``numpy.linalg.lstsq`` on the dense system of each state, built here.
"""

from dataclasses import dataclass

import numpy as np

from finsler import (
    AbstractDissipation,
    AbstractDissipationState,
    AbstractDissipativeLocomotor,
    DissipationMinimum,
)
from finsler.testing import check_system


@dataclass(frozen=True)
class EuclideanState(AbstractDissipationState):
    body_map: np.ndarray  # [K, 3, N]
    shape_rates: np.ndarray  # [K, N]

    def minimize(self, solver="auto"):
        t = np.moveaxis(self.body_map, -1, 0)  # [N, K, 3]
        w = self.shape_rates.T[..., None]  # [N, K, 1]
        xi = -np.linalg.solve(np.swapaxes(t, 1, 2) @ t, np.swapaxes(t, 1, 2) @ w)[..., 0]
        rates = np.einsum("kin,ni->kn", self.body_map, xi) + self.shape_rates
        return DissipationMinimum(xi.T, rates, power=np.sqrt(np.sum(rates**2, axis=0)))

    def body_velocity(self, solver="auto"):
        return self.minimize(solver).body_velocity


@dataclass(frozen=True)
class EuclideanDissipation(AbstractDissipation):
    body_map: np.ndarray  # [K, 3, N]
    shape_map: np.ndarray  # [K, m, N]

    homogeneity = 1
    asymmetric = np.zeros(0, dtype=int)

    @property
    def shape_dim(self):
        return self.shape_map.shape[1]

    @property
    def batch_shape(self):
        return self.body_map.shape[2:]

    def value(self, body_velocity, shape_velocity):
        r = np.einsum("kin,in->kn", self.body_map, body_velocity) + np.einsum(
            "kan,an->kn", self.shape_map, shape_velocity
        )
        return np.sqrt(np.sum(r**2, axis=0))

    def at(self, shape_velocity):
        return EuclideanState(
            self.body_map, np.einsum("kan,an->kn", self.shape_map, shape_velocity)
        )


class Slider(AbstractDissipativeLocomotor):
    """Two feet on a telescoping, bending body (the README inchworm's channels, plus a turn)."""

    shape_dim = 2
    homogeneity = 1

    def dissipation(self, alpha):
        n = alpha.shape[0]
        half = (1.0 + alpha[:, 0]) / 2
        c, s, one, zero = np.cos(alpha[:, 1]), np.sin(alpha[:, 1]), np.ones(n), np.zeros(n)
        body = np.array(
            [[one, zero, zero], [c, s, half * s], [zero, one, -half], [-s, c, half * c]]
        )
        shape = np.array([[-0.5 * one, zero], [0.5 * c, zero], [zero, zero], [0.5 * s, half]])
        return EuclideanDissipation(body, shape)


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
