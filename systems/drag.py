"""Resistive drag models for slender links, per unit length.

Each link of length ``L`` gets three channels in its own frame: longitudinal
(coefficient ``L·forward`` when sliding toward its head, ``L·backward`` toward its tail),
lateral (``L·lateral``) and rotational (``lateral·L³/12``, sysplotter's low-Reynolds model).
"""

from __future__ import annotations

from dataclasses import dataclass

from finsler.validation import as_positive_scalar

__all__ = ["ScaledDrag", "ViscousDrag"]


@dataclass(frozen=True)
class ViscousDrag:
    """Reversible viscous drag: the classical low-Reynolds swimmer.

    Parameters
    ----------
    longitudinal : float
        Drag per unit length along the link, > 0 (sysplotter's ``drag_coefficient``).
    lateral : float
        Drag per unit length across the link, > 0 (``drag_ratio·drag_coefficient``).
    """

    longitudinal: float = 1.0
    lateral: float = 2.0

    def __post_init__(self):
        for name in ("longitudinal", "lateral"):
            object.__setattr__(self, name, as_positive_scalar(getattr(self, name), name))

    @property
    def forward(self) -> float:
        """Longitudinal drag toward the head."""
        return self.longitudinal

    @property
    def backward(self) -> float:
        """Longitudinal drag toward the tail (equal to forward: reversible)."""
        return self.longitudinal


@dataclass(frozen=True)
class ScaledDrag:
    """Direction-dependent (scaled) drag: sliding backward costs more than forward.

    Parameters
    ----------
    forward : float
        Longitudinal drag per unit length toward the head (smooth), > 0.
    backward : float
        Longitudinal drag per unit length toward the tail (rough), > 0
        (sysplotter-style ``drag_bw_ratio = backward / forward``).
    lateral : float
        Lateral drag per unit length, > 0.
    """

    forward: float = 1.0
    backward: float = 4.0
    lateral: float = 2.0

    def __post_init__(self):
        for name in ("forward", "backward", "lateral"):
            object.__setattr__(self, name, as_positive_scalar(getattr(self, name), name))
