"""The README's analysis tour runs as written (its own asserts: forward motion, no net turn
for a centred gait by the mirror symmetry of Fig. 4(a), and the trajectory's end equal to the
net displacement within the integration tolerance: both are independent runs, each accurate to
rtol 1e-10 of the path length)."""

from readme_examples import readme_example


def test_readme_analysis_tour_runs():
    exec(readme_example("analysis tour"), {})
