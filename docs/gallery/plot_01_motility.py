"""
The seed swimmer's motility curves A⁺ and A⁻
============================================

The scaled two-link swimmer of the seed paper: the body velocity per unit joint speed while the
joint opens (A⁺, red) and while it closes (A⁻, black). With scales the x and θ curves split
(direction-dependent drag), while the lateral y curves coincide.
"""

import os
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from analysis import motility
from analysis.output.plots import plot_motility
from systems import scaled_two_link

OUT = Path(os.environ.get("FINSLER_GALLERY_OUT", "out/gallery"))
OUT.mkdir(parents=True, exist_ok=True)

swimmer = scaled_two_link()
alpha = np.linspace(-2.5, 2.5, 101)
a_plus, a_minus = motility(swimmer, alpha[:, None])  # each (101, 3): x, y, theta

fig = Figure(figsize=(10, 3.2), layout="constrained")
plot_motility(fig.subplots(1, 3), alpha, a_plus, a_minus)
fig.savefig(OUT / "motility.png", dpi=90)

# %%
# Without scales (``viscous_two_link``) the two curves are one, A⁺ = A⁻ (scallop theorem: a
# one-joint gait then goes nowhere). With scales the x parts of A⁺ and A⁻ are equal and
# opposite, so a back-and-forth stroke moves the swimmer forward both ways.
print(f"A+_x(1) = {a_plus[60, 0]:.4f}, A-_x(1) = {a_minus[60, 0]:.4f}")
