"""Time the seed-paper reproduction (`make demo`) stage by stage, and the rerun recorder.

Run: .venv/bin/python benchmarks/bench_paper.py
"""

import tempfile
from pathlib import Path

from _timing import best_time  # benchmarks run as scripts: their folder is on sys.path

from analysis import SineGait, record_trajectory, trajectory
from analysis.app.demo import load_paper
from systems import scaled_two_link


def main():
    run = load_paper("scales_and_locomotion")
    scaled, viscous = scaled_two_link(), run.viscous_two_link()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        t_rows, rows = best_time(lambda: run.displacement_table(scaled))
        t_claims, claims = best_time(lambda: run.check_claims(scaled, viscous, rows))
        t_figs, _ = best_time(lambda: run.make_figures(tmp / "figs", scaled, viscous), repeat=2)
        t_write, _ = best_time(lambda: run.write_claims(tmp / "CLAIMS.md", claims, rows))
        t_rec, _ = best_time(lambda: run.record(tmp / "demo.rrd", scaled))
        size = (tmp / "demo.rrd").stat().st_size
        traj = trajectory(scaled, SineGait(1.0), n_samples=1001)
        t_one, _ = best_time(lambda: record_trajectory(traj, scaled, tmp / "one.rrd"), repeat=5)
        t_main, _ = best_time(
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
