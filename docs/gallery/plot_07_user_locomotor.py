"""
A drag model of your own
========================

A drag model defined outside the packages: bristles that make a link slide sideways more easily
to its left than to its right (the lateral channel's forward and backward coefficients differ),
with ordinary reversible longitudinal drag. Only its channel coefficients are written; the
chain, its exact body velocity, the conformance check and every analysis follow. A two-link
swimmer with this drag flapping its one joint drifts sideways, by an amount that grows with
the left/right asymmetry; without asymmetry it goes nowhere (scallop theorem).
"""

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from analysis import SineGait, net_displacement, trajectory
from finsler.testing import check_system
from systems import AbstractLinkDrag, LinkChain

OUT = Path(os.environ.get("FINSLER_GALLERY_OUT", "out/gallery"))
OUT.mkdir(parents=True, exist_ok=True)


@dataclass(frozen=True)
class SidedBristles(AbstractLinkDrag):
    """Per unit length: longitudinal 1; lateral ``left`` sliding to the left, ``right`` to the right."""

    left: float = 2.0
    right: float = 6.0

    def channel_coefficients(self, length):
        """Rows longitudinal, lateral, rotational; columns forward (rate >= 0), backward."""
        rotational = 0.5 * (self.left + self.right) * length**3 / 12
        return np.array(
            [[length, length], [self.left * length, self.right * length], [rotational] * 2]
        )


swimmer = LinkChain([0.5, 0.5], SidedBristles())
print(check_system(swimmer))  # shapes, homogeneity, minimality of the dissipation, ...
print("direction-dependent channels:", swimmer.direction_dependent)  # the two lateral ones

ratios = np.linspace(1.0, 5.0, 9)
drift = {
    amplitude: [
        net_displacement(LinkChain([0.5, 0.5], SidedBristles(2.0, 2.0 * r)), SineGait(amplitude))
        for r in ratios
    ]
    for amplitude in (0.5, 1.0)
}
# Equal left and right drag is reversible: a one-joint gait goes nowhere (scallop theorem).
assert all(np.abs(d[0]).max() < 1e-12 for d in drift.values())

fig = Figure(figsize=(10, 3.6), layout="constrained")
path_ax, drift_ax = fig.subplots(1, 2)
run = trajectory(swimmer, SineGait(1.0), n_samples=201)
# x and theta stay at round-off level (printed below): the motion is sideways.
path_ax.plot(run.t, run.g[:, 1])
path_ax.set(xlabel="t", ylabel="y", title="body frame over one cycle, right/left = 3")
for amplitude, values in drift.items():
    drift_ax.plot(ratios, np.array(values)[:, 1], "o-", label=f"amplitude {amplitude} rad")
drift_ax.set(xlabel="right / left lateral drag", ylabel="net y per cycle")
drift_ax.set_title("sideways drift of a one-joint flap")
drift_ax.legend(fontsize=8)
fig.savefig(OUT / "sided_bristles.png", dpi=90)
print(f"net displacement per cycle (right/left = 3): {run.g[-1].round(6)}")
