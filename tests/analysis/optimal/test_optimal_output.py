"""Figures and the rerun log of an optimisation are written (smoke, on a coarse grid)."""

import numpy as np
import pyarrow as pa
import pytest
import rerun as rr

from analysis.optimal import optimize_gait
from analysis.output.optimal_figures import plot_optimal_gait
from analysis.output.optimal_recording import record_optimisation
from systems import purcell, scaled_two_link


@pytest.fixture(scope="module")
def result():
    return optimize_gait(purcell(), "efficiency", joint_limit=2.0, grid=16, refine_iterations=1)


def test_figure_and_recordings_are_written(result, tmp_path):
    png = tmp_path / "opt.png"
    plot_optimal_gait(result, png, title="purcell")
    assert png.stat().st_size > 10_000
    files = record_optimisation(result, purcell(), tmp_path / "opt.rrd", tmp_path / "motion.rrd")
    assert [f.name for f in files] == ["opt.rrd", "motion.rrd"]
    assert all(f.stat().st_size > 1_000 for f in files)
    batches = {}
    for chunk in rr.chunk.RrdReader(files[0]).stream():
        batches.setdefault(chunk.entity_path, []).append(chunk.to_record_batch())
    for entity in (
        "optimisation/lambda",
        "optimisation/bound",
        "shape_space/u",
        "shape_space/height",
    ):
        assert f"/{entity}" in batches
    table = pa.Table.from_batches(batches["/optimisation/lambda"])
    logged = np.array([v[0] for v in table.column("Scalars:scalars").to_pylist()])
    order = np.argsort(table.column("step").to_numpy())
    assert np.allclose(logged[order], [h.lam for h in result.history])


def test_output_rejects_1d_results_and_bad_paths(result, tmp_path):
    one_d = optimize_gait(scaled_two_link(), "displacement", grid=64)
    with pytest.raises(ValueError, match="2-D result"):
        plot_optimal_gait(one_d, tmp_path / "x.png")
    with pytest.raises(ValueError, match="2-D result"):
        record_optimisation(one_d, scaled_two_link(), tmp_path / "x.rrd")
    with pytest.raises(ValueError, match=".rrd"):
        record_optimisation(result, purcell(), tmp_path / "x.txt")
