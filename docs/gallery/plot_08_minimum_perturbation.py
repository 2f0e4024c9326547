"""
Minimum-perturbation coordinates
================================

The body frame that makes the connection as small as possible over a grid of shapes
(:func:`analysis.minimum_perturbation_frame`, docs/math.md §9), for the scaled three-link
swimmer starting from its tail frame. Left: the optimal frame's angle relative to the tail
link. Right: the error of the first-order displacement estimate of circular gaits in three
frames; in the optimal one it is smallest (quick settings: a 15 × 15 grid).
"""

import os
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from analysis import FourierGait, compare_prediction, minimum_perturbation_frame
from systems import scaled_three_link

OUT = Path(os.environ.get("FINSLER_GALLERY_OUT", "out/gallery"))
OUT.mkdir(parents=True, exist_ok=True)

axis = np.linspace(-2.0, 2.0, 15)
tail = scaled_three_link("tail")
frame = minimum_perturbation_frame(tail, axis, axis, n_directions=64)
frames = {"tail": tail, "com-mean": scaled_three_link(), "optimal": tail.with_frame(frame)}

radii = np.array([0.25, 0.5, 1.0, 1.5])
errors = {name: [] for name in frames}
for radius in radii:
    gait = FourierGait([0.0, 0.0], [[radius, 0.0]], [[0.0, radius]])
    for name, system in frames.items():
        p = compare_prediction(system, gait)
        errors[name].append(np.hypot(*(p.pre_exponential[:2] - p.exact[:2])))

fig = Figure(figsize=(10, 3.8), layout="constrained")
angle_ax, error_ax = fig.subplots(1, 2)
image = angle_ax.imshow(frame.poses[..., 2].T, origin="lower", extent=[-2, 2, -2, 2], cmap="RdBu_r")
fig.colorbar(image, ax=angle_ax, label="frame angle (rad) in the tail frame")
angle_ax.set(xlabel=r"$\alpha_1$", ylabel=r"$\alpha_2$", title="optimal frame's orientation")
for name, values in errors.items():
    error_ax.semilogy(radii, values, "o-", label=name)
error_ax.set(xlabel="circle radius (rad)", ylabel="|first order - exact|, xy")
error_ax.set_title("first-order error of circular gaits")
error_ax.legend(fontsize=8)
fig.savefig(OUT / "minimum_perturbation.png", dpi=90)
print({name: np.round(values, 5).tolist() for name, values in errors.items()})
