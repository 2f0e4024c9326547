"""
Height functions with a gait over them
======================================

For the three-link scaled swimmer on a coarse grid (quick settings): the curl dL of the 1-form
part of the connection, its Lie-bracket correction DA, the line density and the even part
that direction-dependent drag adds; over the first panel a circular gait. To first order a
counter-clockwise loop moves by the integral of dL over the area it encloses plus the line
integral of the line density.
"""

import os
from pathlib import Path

import numpy as np

from analysis import FourierGait, compare_prediction, height_functions
from analysis.output.height_plots import plot_height_functions
from systems import scaled_three_link

OUT = Path(os.environ.get("FINSLER_GALLERY_OUT", "out/gallery"))
OUT.mkdir(parents=True, exist_ok=True)

swimmer = scaled_three_link()
axis = np.linspace(-2.0, 2.0, 25)  # quick; the paper study uses finer grids
hf = height_functions(swimmer, axis, axis, n_directions=32)
gait = FourierGait([0.0, 0.0], [[1.0, 0.0]], [[0.0, 1.0]])  # circle of radius 1, ccw

fig = plot_height_functions(hf, component=0, title="scaled three-link swimmer, x component")
loop = gait(np.linspace(0, gait.period, 200))
fig.axes[0].plot(loop[:, 0], loop[:, 1], "k-", lw=1.5)
fig.savefig(OUT / "height_functions.png", dpi=70)

# %%
# The exact displacement of that loop against its first-order estimate:
prediction = compare_prediction(swimmer, gait)
print(f"exact x {prediction.exact[0]:.4f}, first order {prediction.pre_exponential[0]:.4f}")
