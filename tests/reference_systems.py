"""Small systems built outside the packages, shared by tests in several folders.

``EuclideanDissipation`` is :math:`D(\\xi; \\dot\\alpha) = \\lVert T\\xi + W\\dot\\alpha\\rVert_2`:
convex and positively 1-homogeneous (a stand-in for rate-independent friction, for which
:math:`F = P`); its minimiser is the least-squares body velocity. ``Slider`` is a locomotor
on it. ``WarpedGait`` re-paces a gait without changing its path.
"""

from dataclasses import dataclass

import numpy as np

from analysis import AbstractGait
from finsler import (
    AbstractDissipation,
    AbstractDissipationState,
    AbstractDissipativeLocomotor,
    DissipationMinimum,
)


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


@dataclass(frozen=True, eq=False)
class WarpedGait(AbstractGait):
    """Same path as ``base``, re-paced: alpha(phi(t)), phi(t) = t + eps*T/(2 pi) sin(2 pi t/T)."""

    base: AbstractGait
    eps: float

    @property
    def dim(self):
        return self.base.dim

    @property
    def period(self):
        return self.base.period

    def _evaluate(self, t):
        w = 2 * np.pi / self.period
        phi = t + self.eps / w * np.sin(w * t)
        a, ad = self.base.state(phi)
        return a, ad * (1 + self.eps * np.cos(w * t))[..., None]

    def reversed(self):
        # phi is odd, so alpha(phi(-t)) = base.reversed()(phi(t))
        return WarpedGait(self.base.reversed(), self.eps)
