"""What the derived objects need of a system, as runtime-checkable protocols.

:class:`~finsler.metric.PowerMetric` and :class:`~finsler.connection.PiecewiseConnection` are
built *from* a system and are also offered *by* it (``system.metric``, ``system.connection``
in :mod:`finsler.locomotor`). So that the module graph stays acyclic, they depend on these
structural descriptions, which live below both, and not on the abstract base classes:
:class:`~finsler.AbstractLocomotor` satisfies :class:`Locomotor` and
:class:`~finsler.AbstractDissipativeLocomotor` satisfies :class:`DissipativeLocomotor`.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

__all__ = ["DissipativeLocomotor", "Locomotor"]


@runtime_checkable
class Locomotor(Protocol):
    """A locomotor as analyses use it (see :class:`finsler.AbstractLocomotor`)."""

    @property
    def shape_dim(self) -> int:
        """Dimension ``m`` of the shape space."""

    @property
    def homogeneity(self) -> int:
        """Degree of positive homogeneity of the power in the shape velocity."""

    def body_velocity(self, alpha, alpha_dot):
        """Body velocity, ``shape=[..., 3]``."""

    def power(self, alpha, alpha_dot):
        """Dissipated power, ``shape=[...]``."""


@runtime_checkable
class DissipativeLocomotor(Locomotor, Protocol):
    """A locomotor given by a dissipation (see :class:`finsler.AbstractDissipativeLocomotor`)."""

    @property
    def direction_dependent(self):
        """Indices of the direction-dependent channels."""

    def dissipation(self, alpha):
        """The dissipation at validated flat shapes ``[N, m]``."""

    def solve(self, alpha, alpha_dot, solver: str = "auto"):
        """Body velocity, rates and power at each state."""

    def pattern(self, alpha, alpha_dot, solver: str = "auto", channels=None):
        """True where a channel runs backward, ``shape=[..., n]``."""
