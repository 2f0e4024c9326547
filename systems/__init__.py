"""Concrete locomotors: planar link chains and continuous curvature bodies, drag and dry friction.

A new system is a subclass of :class:`finsler.AbstractDissipativeLocomotor` (or of
:class:`finsler.AbstractLocomotor`); see the README.
"""

from .body import CurvatureBody
from .chain import FRAMES, LinkChain
from .drag import AbstractLinkDrag, CoulombDrag, ScaledDrag, ViscousDrag
from .presets import purcell, scaled_three_link, scaled_two_link, serpenoid_body, viscous_two_link

__all__ = [
    "FRAMES",
    "AbstractLinkDrag",
    "CoulombDrag",
    "CurvatureBody",
    "LinkChain",
    "ScaledDrag",
    "ViscousDrag",
    "purcell",
    "scaled_three_link",
    "scaled_two_link",
    "serpenoid_body",
    "viscous_two_link",
]
