"""
Cone fans of the three-link scaled swimmer
==========================================

At a shape, the connection of a system with scales is linear on each cone (sector) of shape
velocities with one drag pattern. ``system.connection.fan(alpha)`` computes the sectors
exactly; each wedge is one sector, labelled by its pattern (tail link first, S sliding forward
and R backward), and the black curve is the x body velocity in each direction.
"""

import os
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Wedge

from analysis.output.plots import pattern_label
from systems import scaled_three_link

OUT = Path(os.environ.get("FINSLER_GALLERY_OUT", "out/gallery"))
OUT.mkdir(parents=True, exist_ok=True)

swimmer = scaled_three_link()
shapes = [(0.5, 0.5), (0.8, -0.4), (-1.2, 1.0)]
fig = Figure(figsize=(11, 3.9), layout="constrained")
colours = [f"C{i}" for i in range(8)]
for ax, alpha in zip(fig.subplots(1, len(shapes)), shapes, strict=True):
    fan = swimmer.connection.fan(np.array(alpha))
    for sector in fan.sectors:
        code = int(np.dot(sector.pattern, 1 << np.arange(sector.pattern.size)))
        lo, hi = np.degrees(sector.start), np.degrees(sector.stop)
        ax.add_patch(Wedge((0, 0), 1.0, lo, hi, color=colours[code], alpha=0.7))
        mid = 0.5 * (sector.start + sector.stop)
        ax.text(0.65 * np.cos(mid), 0.65 * np.sin(mid), str(pattern_label(sector.pattern)))
    phi = np.linspace(0, 2 * np.pi, 361)
    directions = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    v_x = swimmer.body_velocity(np.broadcast_to(alpha, directions.shape), directions)[:, 0]
    r = 1.0 + 0.3 * v_x / np.max(np.abs(v_x))
    ax.plot(r * directions[:, 0], r * directions[:, 1], "k-", lw=1)
    ax.set(xlim=(-1.4, 1.4), ylim=(-1.4, 1.4), aspect="equal")
    ax.set_title(f"alpha = {alpha}: {len(fan.sectors)} sectors", fontsize=9)
    ax.set_xlabel(r"$\dot\alpha_1$")
    ax.set_ylabel(r"$\dot\alpha_2$")
fig.savefig(OUT / "cone_fans.png", dpi=90)

# %%
# Within a sector the body velocity is the sector's linear map times the shape velocity:
fan = swimmer.connection.fan(np.array(shapes[1]))
sector = fan.sectors[0]
direction = np.array([np.cos(sector.start + 1e-3), np.sin(sector.start + 1e-3)])
assert np.allclose(swimmer.body_velocity(shapes[1], direction), sector.linear_map @ direction)
print(f"{len(fan.sectors)} sectors, boundaries (rad): {fan.boundaries.round(3)}")
