"""
Optimal gaits with their bound
==============================

The efficiency-optimal gait of the scaled two-link swimmer (one joint: exact over intervals)
and of the scaled three-link swimmer (two joints: the convex relaxation on a coarse grid,
quick settings). For two joints the figure shows the height function with the extracted loop,
the relaxation's solution, the refined loop and the solver history; ``bound`` bounds the
first-order efficiency of loops drawn on the grid, and ``gap_first_order`` is how far the
gait found is from it. With scales the most efficient gait is a short back-and-forth stroke
(orientation ``"stroke"``), not a loop: scales let a stroke move the body both ways
(docs/optimal.md).
"""

import os
from pathlib import Path

from analysis import optimize_gait
from analysis.output.optimal_figures import plot_optimal_gait
from systems import scaled_three_link, scaled_two_link

OUT = Path(os.environ.get("FINSLER_GALLERY_OUT", "out/gallery"))
OUT.mkdir(parents=True, exist_ok=True)

one_joint = optimize_gait(scaled_two_link(), "efficiency", min_amplitude=0.5)
print(
    f"two links: efficiency {one_joint.value:.4f} at offset {one_joint.gait.offset[0]:.3f}, "
    f"amplitude {abs(one_joint.gait.amplitude[0]):.3f}"
)

two_joints = optimize_gait(scaled_three_link(), "efficiency", joint_limit=1.5, grid=16)
plot_optimal_gait(two_joints, OUT / "optimal_gait.png", title="scaled three-link, efficiency")
print(
    f"three links: efficiency {two_joints.value:.4f} (first order "
    f"{two_joints.first_order_value:.4f}), bound {two_joints.bound:.4f}, "
    f"gap {100 * two_joints.gap_first_order:.1f} %, certified: {two_joints.certified}, "
    f"orientation: {two_joints.orientation}"
)
