"""Certified bounds across scales, uncertified results flagged, the gap named for what it compares.

Tolerance stated: a certified 2-D bound is an upper bound on the first-order objective of
every gait *on the grid*; against the extracted (continuous) gait it carries the grid's
discretisation error, which for the displacement of a reversible system (no length margin,
docs/math.md §6) is about 1 % on the coarse grids used here (measured: -0.9 % for Purcell's
displacement at 16², -1.7 % at 12²; the efficiency objectives have a positive length
margin). So whenever certified:
``first_order_value <= bound + DISCRETISATION * |bound|`` with ``DISCRETISATION = 0.015``.
"""

import warnings

import numpy as np
import pytest

from analysis.optimal import CERTIFICATE_TOL, optimize_gait
from systems import LinkChain, ScaledDrag, ViscousDrag, scaled_two_link

DISCRETISATION = 0.015


def _three_link(size, drag):
    return LinkChain([size / 3] * 3, drag)


def _bounded(r):
    assert r.certified, r.certificate_reason
    assert r.first_order_value <= r.bound + DISCRETISATION * abs(r.bound)


@pytest.fixture(scope="module")
def budgets():
    """Displacement of the scaled three-link swimmer under Finsler-length budgets 1e-8 .. 1e3."""
    system = _three_link(1.0, ScaledDrag(forward=1.0, backward=4.0, lateral=2.0))
    return {
        b: optimize_gait(system, "displacement", max_length=b, grid=12, refine=False)
        for b in (1e-8, 1e-6, 1e-3, 1.0, 1e3)
    }


def test_budget_scales_are_certified_and_bound_the_extracted_gait(budgets):
    for r in budgets.values():
        _bounded(r)


def test_small_budgets_are_exactly_homogeneous(budgets):
    """Reference: homogeneity. The relaxation is positively homogeneous in (u, mu, budget)
    while the box u <= 1 is inactive (a small budget), and a retraced stroke's displacement is
    linear in its length, so bound / budget and first-order value / budget must not depend on
    the budget (before normalisation the 1e-8 bound came out 4x below the gait it bounds)."""
    small = [budgets[b] for b in (1e-8, 1e-6, 1e-3)]
    per = [r.bound / b for r, b in zip(small, (1e-8, 1e-6, 1e-3), strict=True)]
    assert np.ptp(per) <= 1e-6 * per[0]
    achieved = [r.first_order_value / b for r, b in zip(small, (1e-8, 1e-6, 1e-3), strict=True)]
    assert np.ptp(achieved) <= 1e-3 * achieved[0]


@pytest.mark.parametrize("size", [1e-8, 1e-4, 1.0, 1e3])
def test_systems_scaled_in_size(size):
    """Reference: dimensional analysis. Scaling every link by s scales body velocities by s and
    the dissipated power by s^3 (drag per length times length times speed squared), so the
    Finsler metric by s^1.5: the efficiency optimum scales as s^-0.5 and the displacement
    optimum (Purcell, reversible, no budget) as s. Compared with the unit-size system."""
    scaled = ScaledDrag(forward=1.0, backward=4.0, lateral=2.0)
    viscous = ViscousDrag(longitudinal=1.0, lateral=2.0)
    eff = optimize_gait(_three_link(size, scaled), "efficiency", grid=12, refine=False)
    disp = optimize_gait(_three_link(size, viscous), "displacement", grid=16, refine=False)
    _bounded(eff)
    _bounded(disp)
    if size != 1.0:
        eff1 = optimize_gait(_three_link(1.0, scaled), "efficiency", grid=12, refine=False)
        disp1 = optimize_gait(_three_link(1.0, viscous), "displacement", grid=16, refine=False)
        assert eff.bound * np.sqrt(size) == pytest.approx(eff1.bound, rel=1e-6)
        assert disp.bound / size == pytest.approx(disp1.bound, rel=1e-6)


def test_each_solve_carries_its_check(budgets):
    """The dual objective of the returned duals matches the primal value (the duality gap),
    and the residuals are within the certificate tolerance, for every step."""
    for r in budgets.values():
        for step in r.history:
            c = step.certificate
            assert c.certified and c.reason == "certified"
            assert max(c.primal_residual, c.dual_residual, c.gap) <= CERTIFICATE_TOL


def test_an_inaccurate_solve_is_flagged_not_reported_as_a_bound(monkeypatch, capsys):
    """Clarabel stopped after 3 iterations returns a point that is not certified: the result
    says so (and why), and the command prints NOT CERTIFIED instead of an upper bound."""
    import cvxpy as cp

    solve = cp.Problem.solve

    def stopped(self, *args, **kwargs):
        return solve(self, *args, max_iter=3, **kwargs)

    monkeypatch.setattr(cp.Problem, "solve", stopped)
    system = _three_link(1.0, ViscousDrag(longitudinal=1.0, lateral=2.0))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # cvxpy's own "may be inaccurate"
        r = optimize_gait(system, "displacement", grid=12, refine=False)
    assert not r.certified
    assert "not certified" in r.certificate_reason and "status" in r.certificate_reason

    from analysis.app.cli import main

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["optimize", "purcell", "--objective", "displacement", "--grid", "12",
                     "--no-refine"]) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert "NOT CERTIFIED" in out and "upper bound" not in out


def test_one_dimensional_results_are_certified():
    """The 1-D optimum is exact (no solver): certified, and its bound is the first-order value
    of its own gait (the same integral by two quadratures)."""
    r = optimize_gait(scaled_two_link(), "efficiency", joint_limit=1.0, min_amplitude=0.2)
    assert r.certified and "exact" in r.certificate_reason
    assert r.first_order_value == pytest.approx(r.bound, rel=1e-9)


def test_the_gap_is_named_for_what_it_compares():
    """gap_first_order is (bound - first-order value) / |bound|; the exact value is compared
    with the first-order one separately; the old name warns and gives the same number."""
    r = optimize_gait(scaled_two_link(), "displacement", joint_limit=1.0)
    assert r.gap_first_order == pytest.approx((r.bound - r.first_order_value) / abs(r.bound))
    assert r.exact_vs_first_order == pytest.approx(
        (r.value - r.first_order_value) / abs(r.first_order_value)
    )
    with pytest.warns(DeprecationWarning, match="gap has been renamed gap_first_order"):
        assert r.gap == r.gap_first_order


def test_cli_labels_the_exact_value_and_the_first_order_gap(capsys):
    from analysis.app.cli import main

    assert main(["optimize", "scaled_two_link", "--joint-limit", "1.0"]) == 0
    out = capsys.readouterr().out
    assert "value (exact):" in out and "not what the bound bounds" in out
    assert "gap_first_order:" in out and "(bound vs first-order value)" in out
    assert "upper bound:" in out and "(on the first-order value)" in out
