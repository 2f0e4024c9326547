r"""Locomotor systems on a shape space of dimension ``m``.

:class:`AbstractLocomotor` is the interface every analysis uses: the exact body velocity
:math:`\xi(\alpha, \dot\alpha)` and the dissipated power :math:`P(\alpha, \dot\alpha)`. Its
Finsler metric :math:`F = \sqrt P` is derived, never re-implemented.

:class:`AbstractDissipativeLocomotor` derives both from one primitive, the
:class:`~finsler.dissipation.ChannelDissipation` at a shape: the body velocity is the unique
minimiser of the dissipation, found by the framework. Its piecewise connection (cones and
their linear maps) is derived from the same primitive.
"""

from __future__ import annotations

import abc

import numpy as np

from ._validation import as_float_array, broadcast_batch
from .dissipation import ChannelDissipation, DissipationMinimum

__all__ = ["AbstractDissipativeLocomotor", "AbstractLocomotor", "SolvedState"]


class AbstractLocomotor(abc.ABC):
    """A drag-dominated locomotor: shape velocities in, body velocities out.

    Subclasses provide :attr:`shape_dim`, :meth:`body_velocity` and :meth:`power`.
    Inputs are ``alpha`` and ``alpha_dot`` of ``shape=[..., m]`` with broadcasting batch
    dimensions; a single state ``(m,)`` gives an unbatched result.
    """

    @property
    @abc.abstractmethod
    def shape_dim(self) -> int:
        """Dimension ``m`` of the shape space."""

    @abc.abstractmethod
    def body_velocity(self, alpha, alpha_dot):
        r"""Body velocity :math:`\xi = (v_x, v_y, \omega)` in the body frame, ``shape=[..., 3]``."""

    @abc.abstractmethod
    def power(self, alpha, alpha_dot):
        """Dissipated power, ``shape=[...]``; positively 2-homogeneous in ``alpha_dot``."""

    @property
    def metric(self):
        r"""The Finsler metric :math:`F = \sqrt{P}` induced by dissipation."""
        from .metric import PowerMetric

        return PowerMetric(self)

    def check_state(self, alpha, alpha_dot):
        """Validate and broadcast a state; returns ``(alpha, alpha_dot, batch_shape)``."""
        m = self.shape_dim
        alpha = as_float_array(alpha, "alpha", trailing=m)
        alpha_dot = as_float_array(alpha_dot, "alpha_dot", trailing=m)
        (alpha, alpha_dot), batch = broadcast_batch(
            ("alpha", alpha, 1), ("alpha_dot", alpha_dot, 1)
        )
        return alpha, alpha_dot, batch


class SolvedState:
    """The exact solution at a batch of states, with its batch shape restored.

    Attributes
    ----------
    body_velocity : ndarray, shape=[..., 3]
    rates : ndarray, shape=[..., K]
        Channel rates at the solution.
    power : ndarray, shape=[...]
    """

    __slots__ = ("body_velocity", "power", "rates")

    def __init__(self, minimum: DissipationMinimum, batch: tuple):
        self.body_velocity = np.moveaxis(minimum.body_velocity, 0, -1).reshape(batch + (3,))
        self.rates = np.moveaxis(minimum.rates, 0, -1).reshape(batch + (-1,))
        self.power = minimum.power.reshape(batch)


class AbstractDissipativeLocomotor(AbstractLocomotor):
    """A locomotor whose dissipation is a sum of one-sided quadratic channels.

    Subclasses provide :attr:`shape_dim` and :meth:`dissipation`; body velocity, power,
    drag channels, the piecewise connection and the Finsler metric all follow.
    """

    @abc.abstractmethod
    def dissipation(self, alpha) -> ChannelDissipation:
        """The channels at shapes ``alpha`` (``shape=[N, m]``, validated), batch-last ``[.., N]``."""

    def solve(self, alpha, alpha_dot, solver: str = "auto") -> SolvedState:
        """Exact minimiser of the dissipation at each state (see :class:`SolvedState`)."""
        alpha, alpha_dot, batch = self.check_state(alpha, alpha_dot)
        m = self.shape_dim
        flat_alpha = alpha.reshape(-1, m)
        diss = self.dissipation(flat_alpha)
        minimum = diss.minimize(alpha_dot.reshape(-1, m).T, solver=solver)
        return SolvedState(minimum, batch)

    def body_velocity(self, alpha, alpha_dot, solver: str = "auto"):
        r"""Exact body velocity :math:`\xi^* = \arg\min_\xi D(\xi; \alpha, \dot\alpha)`.

        Parameters
        ----------
        alpha, alpha_dot : array_like, shape=[..., m]
            Shapes and shape velocities; batch dimensions broadcast.
        solver : {"auto", "enumerate", "newton"}
            See :mod:`finsler.dissipation`; all give the same exact answer.

        Returns
        -------
        ndarray, shape=[..., 3]
        """
        return self.solve(alpha, alpha_dot, solver).body_velocity

    def power(self, alpha, alpha_dot, solver: str = "auto"):
        r"""Dissipated power :math:`P = \sum_k c_k r_k^2 \ge 0` at the solution, ``shape=[...]``."""
        return self.solve(alpha, alpha_dot, solver).power

    @property
    def connection(self):
        """The piecewise connection form of this system."""
        from .connection import PiecewiseConnection

        return PiecewiseConnection(self)
