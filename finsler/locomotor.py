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
from dataclasses import dataclass

import numpy as np

from .connection import PiecewiseConnection
from .dissipation import SOLVERS, ChannelDissipation, ChannelState
from .metric import PowerMetric
from .validation import as_float_array, broadcast_batch, check_choice

__all__ = ["AbstractDissipativeLocomotor", "AbstractLocomotor", "SolvedState", "check_locomotor"]

# States solved per block: small enough that every temporary stays in cache, large enough
# that numpy call overhead is negligible (measured by benchmarks/bench_core.py).
CHUNK = 8192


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


def check_locomotor(system, shape_dim: int | None = None):
    """Return ``system`` if it is an :class:`AbstractLocomotor` (of ``shape_dim``), else raise.

    Raises
    ------
    TypeError
        ``system`` is not an :class:`AbstractLocomotor`.
    ValueError
        ``shape_dim`` is given and differs from ``system.shape_dim``.
    """
    if not isinstance(system, AbstractLocomotor):
        raise TypeError(f"system must be an AbstractLocomotor, got {type(system).__name__}")
    if shape_dim is not None and system.shape_dim != shape_dim:
        raise ValueError(
            f"this needs a {shape_dim}-D shape space, the system has shape_dim={system.shape_dim}"
        )
    return system


@dataclass(frozen=True)
class SolvedState:
    """The exact solution at a batch of states.

    Attributes
    ----------
    body_velocity : ndarray, shape=[..., 3]
    rates : ndarray, shape=[..., K]
        Channel rates at the solution.
    power : ndarray, shape=[...]
    """

    body_velocity: np.ndarray
    rates: np.ndarray
    power: np.ndarray


class AbstractDissipativeLocomotor(AbstractLocomotor):
    """A locomotor whose dissipation is a sum of one-sided quadratic channels.

    Subclasses provide :attr:`shape_dim` and :meth:`dissipation`; body velocity, power,
    drag channels, the piecewise connection and the Finsler metric all follow. A subclass
    may also override :meth:`channel_state` with a faster direct construction.
    """

    @abc.abstractmethod
    def dissipation(self, alpha) -> ChannelDissipation:
        """The channels at shapes ``alpha`` (``shape=[N, m]``, validated), batch-last ``[.., N]``."""

    def channel_state(self, alpha, alpha_dot) -> ChannelState:
        """Channels at validated flat states ``alpha``, ``alpha_dot`` (``shape=[N, m]``)."""
        return self.dissipation(alpha).at(alpha_dot.T)

    def _solve(self, alpha, alpha_dot, solver, outputs):
        """Validate, then solve block by block; ``outputs`` names the arrays to return.

        Only the named outputs are allocated (the channel rates of 10^6 states of a long
        chain are hundreds of MB), and the body velocity alone skips the rates entirely.
        """
        alpha, alpha_dot, batch = self.check_state(alpha, alpha_dot)
        check_choice(solver, "solver", SOLVERS)
        m = self.shape_dim
        alpha, alpha_dot = alpha.reshape(-1, m), alpha_dot.reshape(-1, m)
        n = alpha.shape[0]
        out = {}
        for start in range(0, max(n, 1), CHUNK):
            block = slice(start, start + CHUNK)
            state = self.channel_state(alpha[block], alpha_dot[block])
            if outputs == ("body_velocity",):
                parts = {"body_velocity": state.body_velocity(solver).T}
            else:
                minimum = state.minimize(solver)
                parts = {
                    "body_velocity": minimum.body_velocity.T,
                    "rates": minimum.rates.T,
                    "power": minimum.power,
                }
            for name in outputs:
                part = parts[name]
                if name not in out:
                    out[name] = np.empty((n,) + part.shape[1:])
                out[name][block] = part
        return tuple(out[name].reshape(batch + out[name].shape[1:]) for name in outputs)

    def solve(self, alpha, alpha_dot, solver: str = "auto") -> SolvedState:
        """Exact minimiser of the dissipation at each state (see :class:`SolvedState`)."""
        return SolvedState(
            *self._solve(alpha, alpha_dot, solver, ("body_velocity", "rates", "power"))
        )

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
        return self._solve(alpha, alpha_dot, solver, ("body_velocity",))[0]

    def power(self, alpha, alpha_dot, solver: str = "auto"):
        r"""Dissipated power :math:`P = \sum_k c_k r_k^2 \ge 0` at the solution, ``shape=[...]``."""
        return self._solve(alpha, alpha_dot, solver, ("power",))[0]

    @property
    def connection(self):
        """The piecewise connection form of this system."""
        return PiecewiseConnection(self)
