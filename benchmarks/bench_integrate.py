"""Net displacement of SineGait(1.0) on scaled_two_link(): ours vs scipy DOP853 (no switch handling).

Run: .venv/bin/python benchmarks/bench_integrate.py

The reference is established independently of both: DOP853 at rtol 1e-13 restarted at the
switch times known in closed form (the paper's quadrant structure: alpha = 0 or alpha_dot = 0,
i.e. t = k*pi/2), and checked against itself at rtol 1e-12.
"""

import numpy as np
from _timing import best_time  # benchmarks run as scripts: their folder is on sys.path

from analysis import SineGait, net_displacement, reference_displacement
from systems import scaled_two_link


def count_states(system, gait):
    """States evaluated by net_displacement and in how many batched calls (instance wrappers)."""
    counts = {"states": 0, "calls": 0}

    def wrap(method):
        def counted(alpha, *args, **kwargs):
            counts["states"] += int(np.prod(np.shape(alpha)[:-1]))
            counts["calls"] += 1
            return method(alpha, *args, **kwargs)

        return counted

    # Instance-level wrappers, set past the frozen dataclass: solve gives the exact solutions
    # (samples, quadrature nodes), cone_rates the rates on a cone (switch location).
    for name in ("solve", "cone_rates", "dissipation"):
        if hasattr(system, name):  # (an older checkout has no cone_rates)
            object.__setattr__(system, name, wrap(getattr(system, name)))
    net_displacement(system, gait, rtol=1e-10)
    return counts


def main():
    system, gait = scaled_two_link(), SineGait(1.0)
    switches = np.arange(5) * np.pi / 2
    ref = reference_displacement(system, gait, switches, rtol=1e-13, atol=1e-16).displacement
    ref12 = reference_displacement(system, gait, switches, rtol=1e-12, atol=1e-15).displacement
    scale = np.linalg.norm(ref)
    print(
        f"reference g(T) = {ref}  (self-check vs rtol 1e-12: {np.linalg.norm(ref - ref12) / scale:.1e})"
    )

    t_ours, ours = best_time(lambda: net_displacement(system, gait, rtol=1e-10), 10)
    t_sp, run = best_time(
        lambda: reference_displacement(system, gait, (), rtol=1e-10, atol=1e-12), 3
    )
    sp, nfev = run.displacement, run.n_evaluations
    counts = count_states(scaled_two_link(), gait)
    rows = [
        (
            "analysis.net_displacement (rtol 1e-10)",
            t_ours,
            ours,
            f"{counts['states']} in {counts['calls']} calls",
        ),
        ("scipy solve_ivp DOP853 rtol 1e-10 atol 1e-12", t_sp, sp, str(nfev)),
    ]
    print(f"{'method':48s} {'time [ms]':>10s} {'rel. error':>11s} {'states evaluated':>18s}")
    for name, t, g, n in rows:
        print(f"{name:48s} {t * 1e3:10.2f} {np.linalg.norm(g - ref) / scale:11.2e} {n:>18s}")
    print(f"speed-up: {t_sp / t_ours:.1f}x")


if __name__ == "__main__":
    main()
