"""Named systems from the literature, ready to use."""

from __future__ import annotations

from .chain import LinkChain
from .drag import ScaledDrag, ViscousDrag

__all__ = ["PRESETS", "purcell", "scaled_three_link", "scaled_two_link", "viscous_two_link"]


def scaled_two_link(frame="com-mean") -> LinkChain:
    """The seed paper's scaled two-link swimmer (Konyn & Hatton).

    Links 0.5 and 0.5 (total length 1); drag per unit length forward 1, backward 4,
    lateral 2.
    """
    return LinkChain([0.5, 0.5], ScaledDrag(forward=1.0, backward=4.0, lateral=2.0), frame)


def viscous_two_link(frame="com-mean") -> LinkChain:
    """The seed paper's two-link swimmer without scales: ``ViscousDrag(1, 2)``."""
    return LinkChain([0.5, 0.5], ViscousDrag(longitudinal=1.0, lateral=2.0), frame)


def purcell(frame="com-mean") -> LinkChain:
    """Purcell's three-link swimmer: three equal links of total length 1, ``ViscousDrag(1, 2)``."""
    return LinkChain([1 / 3, 1 / 3, 1 / 3], ViscousDrag(longitudinal=1.0, lateral=2.0), frame)


def scaled_three_link(frame="com-mean") -> LinkChain:
    """Three equal links of total length 1 with scales: ``ScaledDrag(1, 4, 2)``."""
    return LinkChain(
        [1 / 3, 1 / 3, 1 / 3], ScaledDrag(forward=1.0, backward=4.0, lateral=2.0), frame
    )


PRESETS = {
    "scaled_two_link": scaled_two_link,
    "viscous_two_link": viscous_two_link,
    "purcell": purcell,
    "scaled_three_link": scaled_three_link,
}
"""The presets by name (as the ``finsler`` command and config files spell them)."""
