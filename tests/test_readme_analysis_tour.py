"""The README's analysis tour runs as written (its own asserts: forward motion, no net turn
for a centred gait by the mirror symmetry of Fig. 4(a), and the trajectory's end equal to the
net displacement within the integration tolerance: both are independent runs, each accurate to
rtol 1e-10 of the path length)."""

from pathlib import Path


def test_readme_analysis_tour_runs():
    text = (Path(__file__).parent.parent / "README.md").read_text()
    blocks = [b.split("```", 1)[0] for b in text.split("```python\n")[1:]]
    tour = [b for b in blocks if b.startswith("# README example: analysis tour")]
    assert len(tour) == 1
    exec(compile(tour[0], "README.md", "exec"), {})
