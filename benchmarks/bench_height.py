"""Height functions, batched fans and the sysplotter-style local optimizer: wall time.

Run: .venv/bin/python benchmarks/bench_height.py

Times (best of 3) for fan_grid / height_functions of scaled_three_link() on n×n grids, and
one local_optimize run (efficiency, Purcell, joint limit 2) per model.
"""

import time

import numpy as np
from _timing import best_time  # benchmarks run as scripts: their folder is on sys.path

from analysis import SineGait, fan_grid, height_functions, local_optimize
from systems import purcell, scaled_three_link


def main():
    scaled = scaled_three_link()
    print("| grid | fan_grid (256 dirs) | height_functions (256 dirs, 64 tangents) |")
    print("|---|---|---|")
    for n in (17, 33, 65):
        a = np.linspace(-2.0, 2.0, n)
        mesh = np.stack(np.meshgrid(a, a, indexing="ij"), axis=-1)
        t_fan, _ = best_time(lambda mesh=mesh: fan_grid(scaled, mesh, 256), 3)
        t_h, _ = best_time(lambda a=a: height_functions(scaled, a, a, 256, 64), 1 if n > 33 else 3)
        print(f"| {n}×{n} | {t_fan:.2f} s | {t_h:.2f} s |")
    start = SineGait([1.0, 1.0], 0.0, 2 * np.pi, [0.0, np.pi / 2])
    print()
    print("| local_optimize (Purcell, efficiency, 4 harmonics) | time | evaluations | value |")
    print("|---|---|---|---|")
    for model in ("first_order", "exact"):
        t0 = time.perf_counter()
        res = local_optimize(purcell(), start, "efficiency", model=model, joint_limit=2.0)
        dt = time.perf_counter() - t0
        print(f"| {model} | {dt:.1f} s | {res.n_evaluations} | {res.value:.5f} |")


if __name__ == "__main__":
    main()
