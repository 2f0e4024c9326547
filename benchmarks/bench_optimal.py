"""Speed and gap of the 2-D optimal-gait relaxation over grid sizes.

    .venv/bin/python benchmarks/bench_optimal.py [--directions J] [n ...]
    (default 16 directions, grids 32 48 64 96 128)

For each grid: sampling the integrands, the Dinkelbach re-solves of both orientations
(Clarabel; problem built once per orientation with cvxpy Parameters), and the first-order gap
of the extracted gait. No refinement (that is exact integration, not the relaxation).
"""

import os
import sys
import time

import numpy as np

from analysis.optimal import (
    ShapeGrid,
    best_stroke,
    first_order_objective,
    level_set_loops,
    relative_gap,
    sample_relaxation_data,
    solve_orientations,
)
from systems import purcell, scaled_three_link


def run(system, n, directions=16, limit=2.0):
    t0 = time.perf_counter()
    data = sample_relaxation_data(system, ShapeGrid(2, limit, n), directions)
    t_sample = time.perf_counter() - t0
    t1 = time.perf_counter()
    bounds, solutions, hist = solve_orientations(data, "efficiency")
    t_relax = time.perf_counter() - t1
    steps = len(hist)
    fo = [
        first_order_objective(system, g, "efficiency")
        for o, sol in solutions.items()
        for _, g in level_set_loops(sol.u, data.grid, o)
    ]
    t_total = time.perf_counter() - t0
    fo.append(first_order_objective(system, best_stroke(system, data), "efficiency"))
    bound = max(bounds.values())
    best = max(fo)
    return t_sample, t_relax, t_total, steps, bound, best, relative_gap(bound, best)


def main():
    args = sys.argv[1:]
    directions = 16
    if args[:1] == ["--directions"]:
        directions, args = int(args[1]), args[2:]
    grids = [int(a) for a in args] or [32, 48, 64, 96, 128]
    print(f"load average {os.getloadavg()[0]:.1f}, {directions} directions")
    print(
        "| system | grid | sample [s] | relaxation, both orientations [s] | total [s] | solves "
        "| bound | extracted (1st order) | gap |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, factory in (("purcell", purcell), ("scaled_three_link", scaled_three_link)):
        for n in grids:
            ts, tr, tt, steps, bound, best, gap = run(factory(), n, directions)
            print(
                f"| {name} | {n}² | {ts:.2f} | {tr:.2f} | {tt:.2f} | {steps} "
                f"| {bound:.5f} | {best:.5f} | {100 * gap:.2f}% |",
                flush=True,
            )


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
