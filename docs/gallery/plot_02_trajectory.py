"""
A gait's trajectory and its rerun recording
===========================================

One cycle of an offset sine gait of the scaled two-link swimmer, integrated exactly between
drag-pattern switches: the body frame's path in the world with snapshots of the links, and
the body velocity over time. The same run is written to a rerun recording.
"""

import os
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from analysis import SineGait, net_displacement, trajectory
from analysis.output.plots import world_link_segments
from analysis.output.recording import record_trajectory
from systems import scaled_two_link

OUT = Path(os.environ.get("FINSLER_GALLERY_OUT", "out/gallery"))
OUT.mkdir(parents=True, exist_ok=True)

swimmer = scaled_two_link()
gait = SineGait(amplitude=0.75, offset=0.75)  # alpha in [0, 1.5], the paper's Fig. 4 gait
run = trajectory(swimmer, gait, n_samples=121)
assert np.allclose(run.g[-1], net_displacement(swimmer, gait), atol=1e-9)

fig = Figure(figsize=(10, 3.6), layout="constrained")
path_ax, xi_ax = fig.subplots(1, 2)
for k in range(0, run.t.size, 20):
    for tail, head in world_link_segments(swimmer, run.alpha[k], run.g[k]):
        path_ax.plot(*np.transpose([tail, head]), color=str(0.75 - 0.6 * k / run.t.size), lw=2)
path_ax.plot(run.g[:, 0], run.g[:, 1], "tab:red", label="body frame")
path_ax.set_aspect("equal")
path_ax.set_title("world path over one cycle (grey: links, later darker)")
path_ax.legend(fontsize=8)
for c, name in enumerate(("$v_x$", "$v_y$", r"$\omega$")):
    xi_ax.plot(run.t, run.body_velocity[:, c], label=name)
for t_switch in run.switch_times:
    xi_ax.axvline(t_switch, color="0.6", ls=":", lw=1)
xi_ax.set_xlabel("t")
xi_ax.set_title("body velocity (dotted: drag-pattern switches)")
xi_ax.legend(fontsize=8)
fig.savefig(OUT / "trajectory.png", dpi=90)

# %%
# The recording holds the links in the world frame, the body path, the body velocity, the
# power and the drag pattern on a ``t`` timeline: open it with ``rerun gait.rrd``. The
# build writes it next to the page: `gait.rrd <../gallery_output/gait.rrd>`_.
record_trajectory(run, swimmer, OUT / "gait.rrd")
print(f"net displacement per cycle: {run.g[-1].round(5)}; switches at {run.switch_times.round(3)}")
