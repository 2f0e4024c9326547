"""
A parameter sweep on Dask
=========================

The net forward displacement of a sine gait of a two-link swimmer against the strength of its
scales (backward/forward drag) and the lateral drag ratio, computed by
:func:`analysis.sweep.sweep` on a local Dask cluster. Any ``concurrent.futures.Executor`` runs
the same sweep: here one in-process worker (``processes=False``, quick); for a real cluster
pass ``distributed.Client(address).get_executor()``. Without scales the swimmer goes nowhere
(scallop theorem).
"""

import logging
import os
from pathlib import Path

import distributed
import numpy as np
from matplotlib.figure import Figure

from analysis import SineGait, net_displacement
from analysis.sweep import sweep
from analysis.sysplotter import link_chain_from_sysplotter

OUT = Path(os.environ.get("FINSLER_GALLERY_OUT", "out/gallery"))
OUT.mkdir(parents=True, exist_ok=True)


def forward_step(drag_ratio, drag_bw_ratio):
    """Net x displacement per cycle of the sine gait of amplitude 1 rad."""
    system = link_chain_from_sysplotter([1, 1], drag_ratio=drag_ratio, drag_bw_ratio=drag_bw_ratio)
    return {"x": float(net_displacement(system, SineGait(1.0))[0])}


# Dask reports at INFO level wherever the root logger is set up to show it (as in the docs build).
logging.getLogger("distributed").setLevel(logging.WARNING)
grid = {"drag_ratio": [2.0, 4.0], "drag_bw_ratio": np.linspace(1.0, 8.0, 8).tolist()}
with (
    distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        dashboard_address=None,
    ) as cluster,
    distributed.Client(cluster) as client,
):
    table = sweep(forward_step, grid, executor=client.get_executor(), progress=False)
table.to_csv(OUT / "sweep.csv")

fig = Figure(figsize=(6, 3.6), layout="constrained")
ax = fig.subplots()
for ratio in grid["drag_ratio"]:
    rows = table.where(drag_ratio=ratio)
    ax.plot(
        rows.column("drag_bw_ratio"), rows.column("x"), "o-", label=f"lateral/forward {ratio:g}"
    )
ax.set_xlabel("backward / forward drag (drag_bw_ratio)")
ax.set_ylabel("net x per cycle")
ax.legend(fontsize=8)
fig.savefig(OUT / "sweep.png", dpi=90)
print(table.records()[:2])
