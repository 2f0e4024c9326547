"""Concrete locomotors: planar link chains with any drag model per link, and presets.

A new system is a subclass of :class:`finsler.AbstractDissipativeLocomotor` (or of
:class:`finsler.AbstractLocomotor`); see the README.
"""

from .chain import FRAMES, LinkChain
from .drag import AbstractLinkDrag, ScaledDrag, ViscousDrag
from .presets import purcell, scaled_three_link, scaled_two_link, viscous_two_link

__all__ = [
    "FRAMES",
    "AbstractLinkDrag",
    "LinkChain",
    "ScaledDrag",
    "ViscousDrag",
    "purcell",
    "scaled_three_link",
    "scaled_two_link",
    "viscous_two_link",
]
