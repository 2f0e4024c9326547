"""papers/scales_and_locomotion: its claims, its CLAIMS.md and its end-to-end run.

The opening/closing finding is checked the paper's own way, independently of the convex
solver: build the four reversible swimmers (Smooth-Smooth … Rough-Rough, each link a plain
viscous link) and survey which one's link velocities are self-consistent in each quadrant.
"""

import re

import matplotlib.image
import numpy as np
import pytest

from analysis import SineGait, net_displacement
from analysis.app.demo import load_paper
from systems import LinkChain, ViscousDrag, scaled_two_link, viscous_two_link

run = load_paper("scales_and_locomotion")

SMOOTH, ROUGH = ViscousDrag(1.0, 2.0), ViscousDrag(4.0, 2.0)
REVERSIBLE = {
    a + b: LinkChain([0.5, 0.5], [{"S": SMOOTH, "R": ROUGH}[a], {"S": SMOOTH, "R": ROUGH}[b]])
    for a in "SR"
    for b in "SR"
}


def consistent(name, alpha, alpha_dot):
    """Does the reversible swimmer `name` slide each link the way its letters say?"""
    v = REVERSIBLE[name].link_velocities(alpha, alpha_dot)[..., 0]
    want_forward = np.array([c == "S" for c in name])
    return np.all(np.where(want_forward, v >= -1e-15, v <= 1e-15), axis=-1)


@pytest.mark.parametrize("sd", [-1.0, 1.0])
@pytest.mark.parametrize("sa", [-1.0, 1.0])
def test_smooth_rough_is_the_opening_swimmer(sd, sa):
    """Eq. (PiecewiseMotilityOne): SR while d|alpha|/dt > 0 (opening), RS while closing."""
    alpha = sa * np.linspace(0.05, 2.9, 40)[:, None]
    alpha_dot = np.full_like(alpha, sd)
    ok = {name: consistent(name, alpha, alpha_dot) for name in REVERSIBLE}
    opening = sa * sd > 0
    expected = "SR" if opening else "RS"
    assert ok[expected].all()
    assert not any(ok[n].any() for n in REVERSIBLE if n != expected)
    # ... and the consistent reversible swimmer moves exactly like the scaled one.
    np.testing.assert_allclose(
        REVERSIBLE[expected].body_velocity(alpha, alpha_dot),
        scaled_two_link().body_velocity(alpha, alpha_dot),
        atol=1e-14,
    )


@pytest.fixture(scope="module")
def rows():
    return run.displacement_table(scaled_two_link())


@pytest.fixture(scope="module")
def claims(rows):
    return run.check_claims(scaled_two_link(), viscous_two_link(), rows)


def test_table_rows_are_the_named_gaits(rows):
    row = next(r for r in rows if r.kind == "offset" and r.offset < 0)
    np.testing.assert_allclose(
        row.exact, net_displacement(scaled_two_link(), SineGait(0.5, offset=-0.5)), atol=1e-12
    )
    # Mirror symmetry (alpha -> -alpha flips y and theta) of the prediction, which depends
    # only on the swept range: the [-1, 0] gait predicts the mirror image of the [0, 1] gait.
    mirror = next(r for r in rows if r.kind == "offset" and r.offset == 0.5)
    np.testing.assert_allclose(row.predicted, mirror.predicted * [1, -1, -1], atol=1e-12)


def test_every_claim_is_filled_and_the_disagreements_are_named(claims):
    assert len(claims) >= 25
    for c in claims:
        assert c.where and c.paper and c.computed and c.verdict
    flagged = {c.where for c in claims if c.conflict}
    assert flagged == {"Sec. 2", "Sec. 2.1", "Sec. 3.1 vs Eq. (PiecewiseMotilityOne)", "Fig. 2(c)"}


def test_claims_markdown(tmp_path, claims, rows):
    path = tmp_path / "CLAIMS.md"
    run.write_claims(path, claims, rows)
    text = path.read_text(encoding="utf-8")
    claim_rows = [ln for ln in text.splitlines() if ln.startswith("| ") and ln[2].isdigit()]
    assert len(claim_rows) == len(claims)
    assert all(len(re.split(r"(?<!\\)\|", ln)) == 7 for ln in claim_rows)  # five cells
    assert text.count("\n| centred |") == 4 and text.count("\n| offset |") == 4
    assert "Where the paper's words disagree" in text


@pytest.mark.slow
def test_main_writes_figures_and_claims_even_when_the_recording_fails(tmp_path, capsys):
    out, claims = tmp_path / "figs", tmp_path / "CLAIMS.md"
    status = run.main(
        ["--out", str(out), "--claims", str(claims), "--recording", str(tmp_path / "no/x.rrd")]
    )
    assert status == 1
    err = capsys.readouterr().err
    assert "does not exist" in err and "Traceback" not in err
    assert claims.exists()
    names = sorted(p.name for p in out.glob("*.png"))
    assert names == [
        "fig2_no_scales.png",
        "fig3a_drag_patterns.png",
        "fig3b_motility.png",
        "fig3c_slope_fields.png",
        "fig4ab_area_prediction.png",
        "fig4c_endpoint.png",
    ]
    for p in out.glob("*.png"):
        image = matplotlib.image.imread(p)
        assert image.shape[0] > 400 and image.shape[1] > 800
        assert image[..., :3].std() > 0.05  # not blank


def test_committed_claims_are_what_the_code_computes(tmp_path, claims, rows):
    """papers/scales_and_locomotion/CLAIMS.md is not stale: regenerating it now gives the
    committed text exactly (every number in it was computed by the current code)."""
    from pathlib import Path

    path = tmp_path / "CLAIMS.md"
    run.write_claims(path, claims, rows)
    committed = Path(run.__file__).with_name("CLAIMS.md").read_text(encoding="utf-8")
    assert path.read_text(encoding="utf-8") == committed
