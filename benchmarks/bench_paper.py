"""Time the seed-paper reproduction (`make demo`) stage by stage, and the rerun recorder.

Run: .venv/bin/python benchmarks/bench_paper.py
"""

import tempfile
import time
from pathlib import Path

from analysis import SineGait, record_trajectory, trajectory
from analysis.demo import load_paper
from systems import scaled_two_link


def timed(fn, repeat=3):
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main():
    run = load_paper("scales_and_locomotion")
    scaled, viscous = scaled_two_link(), run.viscous_two_link()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        t_rows, rows = timed(lambda: run.displacement_table(scaled))
        t_claims, claims = timed(lambda: run.check_claims(scaled, viscous, rows))
        t_figs, _ = timed(lambda: run.make_figures(tmp / "figs", scaled, viscous), repeat=2)
        t_write, _ = timed(lambda: run.write_claims(tmp / "CLAIMS.md", claims, rows))
        t_rec, _ = timed(lambda: run.record(tmp / "demo.rrd", scaled))
        size = (tmp / "demo.rrd").stat().st_size
        traj = trajectory(scaled, SineGait(1.0), n_samples=1001)
        t_one, _ = timed(lambda: record_trajectory(traj, scaled, tmp / "one.rrd"), repeat=5)
        t_main, _ = timed(
            lambda: run.main(
                [
                    "--out",
                    str(tmp / "m"),
                    "--claims",
                    str(tmp / "C.md"),
                    "--recording",
                    str(tmp / "m.rrd"),
                ]
            ),
            repeat=2,
        )
    print("| stage | best time [s] |")
    print("|---|---:|")
    print(f"| displacement table ({len(rows)} gaits, exact + predicted) | {t_rows:.2f} |")
    print(f"| {len(claims)} claims | {t_claims:.2f} |")
    print(f"| 6 figures | {t_figs:.2f} |")
    print(f"| CLAIMS.md | {t_write:.3f} |")
    print(f"| recording: 2 gaits × 4 periods × 240 samples ({size / 1e6:.2f} MB) | {t_rec:.2f} |")
    print(f"| `record_trajectory`, 1001 samples, one period | {t_one:.3f} |")
    print(f"| whole `run.main` (what `make demo` runs, in-process) | {t_main:.2f} |")


if __name__ == "__main__":
    main()
