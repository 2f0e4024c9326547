"""The 2-D grid relaxation (analysis.optimal.relaxation): closed-form optimum and optimality checks."""

import numpy as np
import pytest

from analysis.gaits import FourierGait
from analysis.optimal import (
    GridRelaxation,
    RelaxationData,
    ShapeGrid,
    first_order_objective,
    maximise_ratio,
    sample_relaxation_data,
)
from analysis.optimal.problem import unit_directions
from analysis.optimal.relaxation import _difference_maps, _opposite
from systems import purcell, scaled_three_link


def _curl_data(n, curl=1.0, n_dir=16, limit=1.0):
    """a = w . tau with w = curl/2 (-y, x) (constant height function), F = |tau| times the chord factor."""
    grid = ShapeGrid(2, limit, n)
    tau = unit_directions(n_dir)
    inner = grid.edges[1:-1]
    corners = np.stack(np.meshgrid(inner, inner, indexing="ij"), axis=-1)
    p = corners.reshape(-1, 2)
    w = 0.5 * curl * np.stack([-p[:, 1], p[:, 0]], axis=-1)
    a = w @ tau.T
    # cos(pi/J) |tau| has chords below |tau|: the data sample_relaxation_data would build
    F = np.full_like(a, np.cos(np.pi / n_dir))
    return RelaxationData(grid, tau, corners, a, F, True)


@pytest.mark.parametrize("n", [16, 24])
def test_constant_curvature_efficiency_is_the_cheeger_ratio(n):
    """Closed form: with a constant height function c and F = |tau|, X/l = c A/P is maximised by
    the Cheeger set of the square (side s): corners rounded with radius r, A/P = r = s/(2+sqrt(pi)).
    The relaxation's bound lies between r and r / cos(pi/J) (its length correction), and its
    super-level set has the Cheeger set's area s^2 (1 - (4 - pi) / (2 + sqrt(pi))^2)."""
    data = _curl_data(n)
    s = 2.0 - 2 * data.grid.spacing  # the box inside the fixed outer ring of cells
    r = s / (2 + np.sqrt(np.pi))
    bound, sol, history = maximise_ratio(GridRelaxation(data, "ccw"))
    assert r * (1 - 2e-3) <= bound <= r / np.cos(np.pi / 16) * (1 + 1e-3)
    area = (sol.u / sol.u.max() > 0.5).sum() * data.grid.spacing**2
    assert area == pytest.approx(s**2 * (1 - (4 - np.pi) / (2 + np.sqrt(np.pi)) ** 2), rel=0.05)
    # the wrong orientation moves backward: nothing beats staying still
    bound_cw, _, _ = maximise_ratio(GridRelaxation(data, "cw"))
    assert bound_cw == pytest.approx(0.0, abs=1e-9)
    # Dinkelbach increases lambda monotonically and ends at Phi ~ 0
    lams = [h.lam for h in history]
    assert np.all(np.diff(lams) >= -1e-12)
    assert history[-1].phi <= 1e-6 * bound * max(history[-1].length, 1e-9)


def test_constant_curvature_displacement_fills_the_box():
    """Closed form: with curl c > 0 everywhere, the displacement optimum is the whole box, c s^2."""
    data = _curl_data(16)
    sol = GridRelaxation(data, "ccw").solve(0.0)
    s = 2.0 - 2 * data.grid.spacing
    assert np.allclose(sol.u[1:-1, 1:-1], 1.0, atol=1e-6)
    assert sol.value == pytest.approx(s**2, rel=1e-6)  # discrete Stokes is exact for linear w
    # the certificate holds, and its dual objective is the same closed-form optimum
    assert sol.certificate.certified and sol.bound == pytest.approx(s**2, rel=1e-6)


@pytest.mark.parametrize("scale", [1e-9, 1e6])
def test_constant_curvature_with_a_budget_is_certified_at_every_scale(scale):
    """Curl c = 1 and F = cos(pi/J)|tau| under a length budget B. Feasible point: the square of
    side S = B / (4 cos(pi/J)) (on the grid, relaxed perimeter 4 S cos(pi/J) = B) encloses S^2,
    so the optimum is at least S^2. Homogeneity: multiplying a and F by `scale` and the budget
    alike multiplies the optimum by `scale` (1e-9 lost it before the problem was solved
    normalised), so the scaled bound over scale equals the unit one."""

    def solve(k):
        d = _curl_data(16)
        d = type(d)(d.grid, d.directions, d.corners, k * d.a, k * d.F, d.reversible)
        return GridRelaxation(d, "ccw", length_budget=True).solve(0.0, max_length=k * budget)

    h = _curl_data(16).grid.spacing
    side = 8 * h
    budget = 4 * side * np.cos(np.pi / 16)
    unit, scaled = solve(1.0), solve(scale)
    assert unit.certificate.certified and scaled.certificate.certified
    assert unit.bound >= side**2 * (1 - 1e-6)
    assert scaled.bound / scale == pytest.approx(unit.bound, rel=1e-6)


def _envelope_value(data, u, orientation, lam):
    """Independent evaluation of the relaxed objective at a fixed u: at each corner the best
    decomposition of R g into two sampled directions (the LP's basic solutions), by enumeration."""
    gx, gy = _difference_maps(data.grid.n)
    ui = u[1:-1, 1:-1].ravel()
    target = np.stack([gy @ ui, -(gx @ ui)], axis=-1)
    tau = data.directions if orientation == "ccw" else -data.directions
    psi = data.a - lam * data.F
    best = np.where(np.linalg.norm(target, axis=1) < 1e-14, 0.0, -np.inf)
    J = tau.shape[0]
    for k in range(J):
        for j in range(k + 1, J):
            m = np.array([tau[k], tau[j]]).T
            if abs(np.linalg.det(m)) < 1e-12:
                continue
            mu = np.linalg.solve(m, target.T).T
            ok = np.all(mu >= -1e-12, axis=1)
            val = mu[:, 0] * psi[:, k] + mu[:, 1] * psi[:, j]
            best = np.where(ok, np.maximum(best, val), best)
    return data.grid.spacing * best.sum()


@pytest.mark.parametrize("system_factory", [purcell, scaled_three_link])
def test_relaxed_optimum_is_feasible_and_beats_random_sets(system_factory):
    """Optimality check: constraints hold at the cvxpy solution, and no random binary region
    (discs and rectangles) scores more under an independent evaluation of the same objective."""
    data = sample_relaxation_data(system_factory(), ShapeGrid(2, 2.0, 14))
    lam = float(data.stroke_ratio.max()) + 0.05  # a cost that makes the problem bounded
    rng = np.random.default_rng(1)
    for orientation in ("ccw", "cw"):
        sol = GridRelaxation(data, orientation).solve(lam)
        u = sol.u
        assert u.min() >= -1e-9 and u.max() <= 1 + 1e-9
        assert np.all(u[0] == 0) and np.all(u[-1] == 0) and np.all(u[:, 0] == 0)
        assert sol.mu.min() >= -1e-9
        gx, gy = _difference_maps(data.grid.n)
        ui = u[1:-1, 1:-1].ravel()
        tau = data.directions if orientation == "ccw" else -data.directions
        resid = sol.mu @ tau - np.stack([gy @ ui, -(gx @ ui)], axis=-1)
        assert np.max(np.abs(resid)) < 1e-6
        # the LP's value at its own u is the envelope value (inner maximisation is exact)
        assert _envelope_value(data, u, orientation, lam) == pytest.approx(sol.value, abs=1e-6)
        c = data.grid.centres
        X, Y = np.meshgrid(c, c, indexing="ij")
        for _ in range(15):
            x0, y0 = rng.uniform(-1.2, 1.2, 2)
            rad = rng.uniform(0.2, 0.9)
            trial = ((X - x0) ** 2 + (Y - y0) ** 2 <= rad**2).astype(float)
            trial[[0, -1]] = 0.0
            trial[:, [0, -1]] = 0.0
            assert _envelope_value(data, trial, orientation, lam) <= sol.value + 1e-7


@pytest.mark.parametrize("system_factory", [purcell, scaled_three_link])
def test_bound_exceeds_random_smooth_gaits(system_factory):
    """The efficiency bound is >= the first-order efficiency of random Fourier loops in the box."""
    system = system_factory()
    data = sample_relaxation_data(system, ShapeGrid(2, 2.0, 16))
    bound = max(maximise_ratio(GridRelaxation(data, o))[0] for o in ("ccw", "cw"))
    rng = np.random.default_rng(7)
    for _ in range(12):
        cos = rng.normal(scale=0.4, size=(2, 2))
        sin = rng.normal(scale=0.4, size=(2, 2))
        gait = FourierGait(rng.uniform(-0.5, 0.5, 2), cos, sin)
        if np.max(np.abs(gait(np.linspace(0, 2 * np.pi, 200)))) > 1.75:
            continue
        for g in (gait, gait.reversed()):
            assert first_order_objective(system, g, "efficiency") <= bound


def test_sampled_integrands_are_corrected_to_chords():
    """Independent finer directions (7 per arc): chord of corrected F <= F, chord of corrected a >= a.

    The correction is checked at 3 interior directions per arc only, so between them a small
    excess remains (measured 0.19% on this grid at 25 directions per arc); 0.5% is allowed."""
    system = scaled_three_link()
    data = sample_relaxation_data(system, ShapeGrid(2, 2.0, 10))
    J = data.directions.shape[0]
    step = 2 * np.pi / J
    frac = np.linspace(0.05, 0.95, 7)
    nxt = np.roll(np.arange(J), -1)
    th = (np.arange(J)[:, None] + frac) * step
    tau = np.stack([np.cos(th), np.sin(th)], axis=-1).reshape(-1, 2)
    state = system.solve(data.corners.reshape(-1, 1, 2), tau)
    a_true = state.body_velocity[..., 0].reshape(-1, J, frac.size)
    f_true = np.sqrt(state.power).reshape(-1, J, frac.size)
    w0, w1 = np.sin((1 - frac) * step) / np.sin(step), np.sin(frac * step) / np.sin(step)
    chord_f = w0 * data.F[:, :, None] + w1 * data.F[:, nxt, None]
    chord_a = w0 * data.a[:, :, None] + w1 * data.a[:, nxt, None]
    scale = np.abs(a_true).max()
    assert np.all(chord_f <= f_true * (1 + 5e-3))
    assert np.mean(chord_a >= a_true - 1e-3 * scale) > 0.99
    assert np.all(chord_a >= a_true - 0.02 * scale)


def test_opposite_directions():
    tau = unit_directions(16)
    assert np.allclose(tau[_opposite(16)], -tau)


@pytest.mark.parametrize("system_factory", [purcell, scaled_three_link])
def test_feasible_ratio_is_below_the_bound(system_factory):
    """feasible_ratio is the ratio of a feasible point: never above the relaxed optimum."""
    from analysis.optimal import feasible_ratio

    data = sample_relaxation_data(system_factory(), ShapeGrid(2, 2.0, 14))
    c = data.grid.centres
    X, Y = np.meshgrid(c, c, indexing="ij")
    for orientation in ("ccw", "cw"):
        bound, _, _ = maximise_ratio(GridRelaxation(data, orientation))
        for rad in (0.5, 0.9, 1.4):
            u = (X**2 + Y**2 <= rad**2).astype(float)
            assert feasible_ratio(data, u, orientation) <= bound + 1e-9


@pytest.mark.parametrize("system_factory", [purcell, scaled_three_link])
@pytest.mark.parametrize("orientation", ["ccw", "cw"])
def test_kkt_conditions_from_the_duals(system_factory, orientation):
    """KKT on the cvxpy solution, from the duals y of the decomposition constraints:
    dual feasibility h(a - lambda F)_ck <= y_c . tau_k, complementary slackness on mu, the
    box conditions on the reduced gradient rho = Gy^T y1 - Gx^T y2 of u, and strong duality
    (the dual objective sum max(rho, 0) equals the primal value). With dual feasibility, that
    dual objective bounds every feasible (u, mu), independently of the primal solution.
    The problem is solved with the samples divided by max|a| (no budget: no variable scale),
    so the duals in the original units are max|a| times cvxpy's."""
    data = sample_relaxation_data(system_factory(), ShapeGrid(2, 2.0, 14))
    lam = float(data.stroke_ratio.max()) + 0.03
    relax = GridRelaxation(data, orientation)
    sol = relax.solve(lam)
    y1, y2 = (np.abs(data.a).max() * c.dual_value for c in relax.problem.constraints[:2])
    tau = data.directions if orientation == "ccw" else -data.directions
    h = data.grid.spacing
    r = h * (data.a - lam * data.F) - (y1[:, None] * tau[:, 0] + y2[:, None] * tau[:, 1])
    scale = h * np.abs(data.a).max()
    assert r.max() <= 1e-7 * scale
    assert np.abs(sol.mu * r).max() <= 1e-7 * scale
    gx, gy = _difference_maps(data.grid.n)
    rho = gy.T @ y1 - gx.T @ y2
    ui = sol.u[1:-1, 1:-1].ravel()
    assert np.all(rho[ui > 1 - 1e-6] >= -1e-4 * scale)
    assert np.all(rho[ui < 1e-6] <= 1e-4 * scale)
    interior = (ui > 1e-4) & (ui < 1 - 1e-4)
    assert np.all(np.abs(rho[interior]) <= 1e-4 * scale)
    assert np.maximum(rho, 0).sum() == pytest.approx(sol.value, abs=1e-6 * max(1.0, sol.value))
