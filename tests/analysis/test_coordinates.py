"""Minimum-perturbation coordinates (analysis.coordinates), against independent references.

References: the energy summed triangle by triangle here, with each triangle's gradient from a
2×2 solve and the direction average from the body velocity on many directions (trapezoid rule,
exact for a linear connection); the flux of the discrete field through the median dual cells
(geometry built here) for the discrete Poisson equation and its natural boundary condition;
the five-point stencil written out; closed-form frame changes (constant offsets, linear
rotations) under which the discrete optimum moves exactly; the exact displacement
(net_displacement) for the first-order estimates.
"""

from dataclasses import replace

import numpy as np
import pytest
from reference_systems import Slider

from analysis import FourierGait, compare_prediction, height_functions
from analysis.coordinates import (
    angular_moments,
    minimum_perturbation_frame,
    perturbation_problem,
)
from finsler import AbstractLocomotor, se2
from finsler.frames import ConstantFrame, FunctionFrame, GridFrame
from systems import LinkChain, purcell, scaled_three_link

J = np.array([[0.0, -1.0], [1.0, 0.0]])
AXIS1 = np.array([-1.2, -0.7, -0.3, 0.0, 0.4, 0.9, 1.3])  # non-uniform on purpose
AXIS2 = np.array([-1.0, -0.5, 0.1, 0.6, 1.1, 1.4])


def _directions(n):
    phi = 2 * np.pi * np.arange(n) / n
    return np.stack([np.cos(phi), np.sin(phi)], -1)


def _brute_energy(system, problem, theta, r, n_dir):
    """E of a frame: Σ_T Σ_v (w_T/3) <(A_θ + Dθ e)² + |A_v + A_θ J r_v + Dr e|²>, by loops."""
    e = _directions(n_dir)
    pts = problem.points
    xi = system.body_velocity(pts[:, None, :], e)  # [n, n_dir, 3]
    theta, r = theta.ravel(), r.reshape(-1, 2)
    e_rot = e_tr = 0.0
    for tri, weight in zip(problem.triangles, problem.areas, strict=True):
        edges = np.array([pts[tri[1]] - pts[tri[0]], pts[tri[2]] - pts[tri[0]]])
        d_theta = np.linalg.solve(edges, theta[tri[1:]] - theta[tri[0]])
        d_r = np.linalg.solve(edges, r[tri[1:]] - r[tri[0]]).T  # [component, direction]
        for v in tri:
            e_rot += weight / 3 * np.mean((xi[v, :, 2] + e @ d_theta) ** 2)
            u = xi[v, :, :2] + xi[v, :, 2:3] * (J @ r[v]) + e @ d_r.T
            e_tr += weight / 3 * np.mean(np.sum(u**2, -1))
    return e_rot, e_tr


def _random_frame(seed):
    rng = np.random.default_rng(seed)
    shape = (AXIS1.size, AXIS2.size)
    return rng.normal(size=shape), 0.3 * rng.normal(size=shape + (2,))


def test_moments_from_fans_equal_the_quadrature_of_the_body_velocity():
    mesh = np.stack(np.meshgrid(AXIS1[::2], AXIS2[::2], indexing="ij"), -1)
    scaled = scaled_three_link()
    fan = angular_moments(scaled, mesh, "fan")
    quad = angular_moments(scaled, mesh, "quadrature", n_directions=8192)
    np.testing.assert_allclose(fan.first, quad.first, atol=1e-7)
    np.testing.assert_allclose(fan.second, quad.second, atol=1e-7)
    # a linear connection: the trapezoid rule on 5 directions is exact (degree-2 integrand)
    lin_fan = angular_moments(purcell(), mesh, "fan")
    lin_quad = angular_moments(purcell(), mesh, "quadrature", n_directions=5)
    np.testing.assert_allclose(lin_fan.second, lin_quad.second, atol=1e-13)
    np.testing.assert_allclose(lin_fan.first, lin_quad.first, atol=1e-13)


@pytest.mark.parametrize(
    ("system", "n_dir", "rtol"),
    [(purcell("tail"), 7, 1e-12), (scaled_three_link(), 4096, 1e-6)],
    ids=["purcell-exact", "scaled-quadrature"],
)
def test_assembled_energy_equals_the_energy_summed_by_triangles(system, n_dir, rtol):
    problem = perturbation_problem(system, AXIS1, AXIS2)
    for seed in (0, 1):
        theta, r = _random_frame(seed)
        ref_rot, ref_tr = _brute_energy(system, problem, theta, r, n_dir)
        assert problem.rotation_energy(theta) == pytest.approx(ref_rot, rel=rtol)
        assert problem.translation_energy(r) == pytest.approx(ref_tr, rel=rtol)


def test_rotation_solves_the_discrete_poisson_equation_with_natural_boundary_condition():
    """Zero net flux of Dθ + L̄_θ out of every node's median dual cell, none through ∂Ω."""
    system = scaled_three_link("tail")
    problem = perturbation_problem(system, AXIS1, AXIS2)
    theta = problem.solve_rotation().ravel()
    assert theta[problem.reference] == 0.0
    pts = problem.points
    lin = 2 * problem.moments.first[..., 2, :].reshape(-1, 2)  # L_θ at the nodes
    net = np.zeros(pts.shape[0])
    scale = 0.0
    for tri in problem.triangles:
        x = pts[tri]
        edges = np.array([x[1] - x[0], x[2] - x[0]])
        q = np.linalg.solve(edges, theta[tri[1:]] - theta[tri[0]]) + lin[tri].mean(axis=0)
        centroid = x.mean(axis=0)
        for k in range(3):
            for other in ((k + 1) % 3, (k + 2) % 3):
                mid = 0.5 * (x[k] + x[other])
                seg = centroid - mid
                normal = np.array([seg[1], -seg[0]])  # |seg| long, either side
                if normal @ (0.5 * (mid + centroid) - x[k]) < 0:
                    normal = -normal  # out of vertex k's sub-cell
                net[tri[k]] += q @ normal
                scale += abs(q @ normal)
    np.testing.assert_allclose(net, 0.0, atol=1e-12 * scale)
    k_mat, b, _ = problem.rotation_system()
    np.testing.assert_allclose(k_mat @ theta + b, 0.0, atol=1e-12 * np.abs(b).max())


def test_rotation_matrix_is_the_five_point_laplacian_and_singular_only_on_constants():
    h1, h2 = 0.3, 0.2
    axis1, axis2 = np.arange(6) * h1, np.arange(5) * h2
    problem = perturbation_problem(purcell(), axis1, axis2)
    k_mat = problem.rotation_system()[0].toarray()
    n2 = axis2.size
    for i in range(1, axis1.size - 1):
        for j in range(1, n2 - 1):
            row = np.zeros(k_mat.shape[0])
            row[i * n2 + j] = 2 * (h2 / h1 + h1 / h2)
            row[[(i - 1) * n2 + j, (i + 1) * n2 + j]] = -h2 / h1
            row[[i * n2 + j - 1, i * n2 + j + 1]] = -h1 / h2
            np.testing.assert_allclose(k_mat[i * n2 + j], row, atol=1e-14)
    eig = np.linalg.eigvalsh(k_mat)
    assert abs(eig[0]) < 1e-12 * eig[-1] and eig[1] > 1e-3 * eig[-1]


@pytest.mark.parametrize("make", [purcell, scaled_three_link], ids=["purcell", "scaled"])
def test_translation_is_the_unique_minimiser_of_the_brute_force_energy(make):
    system = make("tail")
    problem = perturbation_problem(system, AXIS1, AXIS2)
    h_mat = problem.translation_system()[0].toarray()
    np.testing.assert_allclose(h_mat, h_mat.T, atol=1e-13)
    eig = np.linalg.eigvalsh(h_mat)
    assert eig[0] > 1e-8 * eig[-1]  # positive definite: the minimiser is unique
    r = problem.solve_translation()
    theta = np.zeros(r.shape[:2])
    best = _brute_energy(system, problem, theta, r, 512)[1]
    rng = np.random.default_rng(3)
    for _ in range(3):
        delta = 1e-2 * rng.normal(size=r.shape)
        assert _brute_energy(system, problem, theta, r + delta, 512)[1] > best


def test_pinned_constant_is_the_only_freedom_of_the_rotation():
    problem = perturbation_problem(scaled_three_link(), AXIS1, AXIS2)
    theta = problem.solve_rotation()
    other = replace(problem, reference=0).solve_rotation()
    assert other.ravel()[0] == 0.0
    np.testing.assert_allclose(other - theta, (other - theta)[0, 0], atol=1e-12)


def test_constant_rotation_moves_the_discrete_optimum_exactly():
    """In frame β0 = (0, 0, φ0) the optimum is β0⁻¹β* re-pinned: r' = R(φ0)ᵀ r*, θ' = θ*.

    (A constant translation is not exact on the grid: in the rotated frame, where the
    translation is solved, it becomes a shape-dependent one; see the starting-frame test.)
    """
    system = scaled_three_link("tail")
    offset = np.array([0.0, 0.0, 0.6])
    best = perturbation_problem(system, AXIS1, AXIS2).solve()
    moved = perturbation_problem(system.with_frame(ConstantFrame(offset, 2)), AXIS1, AXIS2)
    expected = se2.compose(se2.inverse(offset), best)
    expected[..., 2] += offset[2]  # re-pinned: θ' = 0 at the reference node
    np.testing.assert_allclose(moved.solve(), expected, atol=1e-9)


def test_linear_rotation_frame_moves_the_discrete_rotation_exactly():
    """With θ_f = c·α, L'_θ = L_θ + c and P1 gradients of linear fields are exact: θ' = θ* − c·α (+ pin)."""
    system = scaled_three_link()
    c = np.array([0.7, -0.4])
    frame = FunctionFrame(lambda a: np.stack([0 * a[:, 0], 0 * a[:, 0], a @ c], -1), 2)
    problem = perturbation_problem(system, AXIS1, AXIS2)
    theta = problem.solve_rotation()
    moved = perturbation_problem(system.with_frame(frame), AXIS1, AXIS2).solve_rotation()
    shift = (problem.points @ c).reshape(theta.shape)
    expected = theta - shift + shift.ravel()[problem.reference]
    np.testing.assert_allclose(moved, expected, atol=1e-9)


def test_rotated_moments_are_the_moments_of_the_rotated_system():
    """Closed-form moment change vs. fans of system.with_frame(GridFrame(0, 0, θ))."""
    system = scaled_three_link("tail")
    problem = perturbation_problem(system, AXIS1, AXIS2)
    theta = problem.solve_rotation()
    poses = np.zeros(theta.shape + (3,))
    poses[..., 2] = theta
    turned = system.with_frame(GridFrame(AXIS1, AXIS2, poses))
    mesh = problem.points.reshape(theta.shape + (2,))
    ref = angular_moments(turned, mesh)
    got = problem.rotated(theta).moments
    np.testing.assert_allclose(got.first, ref.first, atol=1e-9)
    np.testing.assert_allclose(got.second, ref.second, atol=1e-9)


def test_optimum_does_not_depend_on_the_starting_frame():
    """From the tail and from com-mean, the same world frame, to O(h²) (measured: 7.9e-4 at h = 0.15)."""
    axis = np.linspace(-1.5, 1.5, 21)
    tail, com = scaled_three_link("tail"), scaled_three_link()
    mesh = np.stack(np.meshgrid(axis, axis, indexing="ij"), -1)
    from_tail = minimum_perturbation_frame(tail, axis, axis).poses
    from_com = se2.compose(com.body_frame(mesh), minimum_perturbation_frame(com, axis, axis).poses)
    diff = from_com - from_tail
    diff[..., 2] -= diff[10, 10, 2]
    assert np.abs(diff[..., 2]).max() < 1e-12  # com-mean's angle is linear in α: exact
    assert np.abs(diff[..., :2]).max() < 2e-3


@pytest.mark.slow
@pytest.mark.parametrize("make", [purcell, scaled_three_link], ids=["purcell", "scaled"])
def test_first_order_estimate_of_circles_is_best_in_the_optimal_frame(make):
    """|∮A − g(T)| in x, y for circles about the origin: optimal < com-mean < tail (measured)."""
    axis = np.linspace(-2.0, 2.0, 21)
    tail = make("tail")
    systems = [tail, make(), tail.with_frame(minimum_perturbation_frame(tail, axis, axis))]
    for radius in (0.5, 1.0, 1.5):
        gait = FourierGait([0.0, 0.0], [[radius, 0.0]], [[0.0, radius]])
        errors = []
        for system in systems:
            p = compare_prediction(system, gait, rtol=1e-9)
            errors.append(np.hypot(*(p.pre_exponential[:2] - p.exact[:2])))
        assert errors[2] < errors[1] < errors[0], (radius, errors)


def test_any_locomotor_by_quadrature_and_clear_errors():
    slider = Slider()
    axis = np.linspace(-0.8, 0.8, 5)
    problem = perturbation_problem(slider, axis, axis, n_directions=64)
    frame = minimum_perturbation_frame(slider, axis, axis, n_directions=64)
    zero_theta, zero_r = np.zeros((5, 5)), np.zeros((5, 5, 2))
    assert problem.rotation_energy(frame.poses[..., 2]) <= problem.rotation_energy(zero_theta)
    moved = perturbation_problem(slider.with_frame(frame), axis, axis, n_directions=64)
    assert moved.translation_energy(zero_r) < problem.translation_energy(zero_r)
    with pytest.raises(ValueError, match="method='fan' needs a dissipative system"):
        angular_moments(slider, np.zeros((1, 2)), "fan")
    with pytest.raises(ValueError, match="method must be one of"):
        minimum_perturbation_frame(purcell(), axis, axis, method="exact")
    with pytest.raises(ValueError, match="needs a 2-D shape space"):
        minimum_perturbation_frame(LinkChain([0.3, 0.3, 0.3, 0.3]), axis, axis)
    with pytest.raises(ValueError, match="alpha2 must be strictly increasing"):
        minimum_perturbation_frame(purcell(), axis, axis[::-1])
    with pytest.raises(TypeError, match="system must be an AbstractLocomotor"):
        minimum_perturbation_frame("purcell", axis, axis)


def test_height_functions_in_the_optimal_frame():
    """Downstream use: the rotation's curl height function is frame independent (curl ∇θ = 0).

    Reference: the tail frame's own height functions. height_functions takes the curl by
    second-order differences on a 13² grid (h = 0.2), where the difference of a gradient's
    curl from zero is O(h²): measured 0.009 against a largest value of 0.12.
    """
    axis = np.linspace(-1.5, 1.5, 31)
    tail = scaled_three_link("tail")
    optimal = tail.with_frame(minimum_perturbation_frame(tail, axis, axis))
    grid = np.linspace(-1.2, 1.2, 13)
    before, after = height_functions(tail, grid, grid), height_functions(optimal, grid, grid)
    scale = np.abs(before.curl[..., 2]).max()
    assert np.abs(after.curl[..., 2] - before.curl[..., 2]).max() < 0.1 * scale
    # the rotation row of the connection's 1-form part nearly vanishes in the optimal frame
    assert np.abs(after.linear[..., 2, :]).max() < 0.05 * np.abs(before.linear[..., 2, :]).max()


class _Still(AbstractLocomotor):
    """A body that never moves in its own frame: ξ = 0, power |α̇|²."""

    shape_dim = 2

    def body_velocity(self, alpha, alpha_dot):
        alpha, alpha_dot, batch = self.check_state(alpha, alpha_dot)
        return np.zeros(batch + (3,))

    def power(self, alpha, alpha_dot):
        return np.sum(np.asarray(alpha_dot, dtype=float) ** 2, axis=-1)


def test_a_pure_change_of_frame_is_undone_exactly():
    """Closed form: seen from β(α) (linear here), the still body's optimal frame is β⁻¹ β(α_ref).

    Its connection is pure gauge, ξ' = β⁻¹β̇; P1 fields reproduce linear poses exactly, and the
    body never turns in the rotated frame, so the translation is pinned at the reference node.
    """
    a_r, a_t = np.array([[0.2, -0.1], [0.05, 0.3]]), np.array([0.6, -0.4])

    def pose(a):
        return np.concatenate([a @ a_r.T + [0.1, -0.2], (a @ a_t)[..., None]], -1)

    def derivative(a):
        return np.broadcast_to(np.concatenate([a_r, a_t[None]]), a.shape[:-1] + (3, 2))

    seen = _Still().with_frame(FunctionFrame(pose, 2, derivative))
    problem = perturbation_problem(seen, AXIS1, AXIS2, n_directions=16)
    frame = GridFrame(AXIS1, AXIS2, problem.solve())
    ref = problem.points[problem.reference]
    expected = se2.compose(se2.inverse(pose(problem.points)), pose(ref))
    np.testing.assert_allclose(frame.poses.reshape(-1, 3), expected, atol=1e-12)
    # Between the nodes the bicubic spline of these (trigonometric) poses and its derivative
    # are accurate to O(h^3) or better, so what is left of the connection shrinks at least
    # 8-fold per halving of h (measured: 1.2e-4, 6.4e-6, 6.1e-7 on 9, 17, 33 nodes per axis).
    alpha, alpha_dot = np.random.default_rng(9).uniform(-0.9, 0.9, (2, 50, 2))
    left = []
    for n in (9, 17):
        axis = np.linspace(-1.2, 1.4, n)
        fine = minimum_perturbation_frame(seen, axis, axis, n_directions=16)
        left.append(np.abs(seen.with_frame(fine).body_velocity(alpha, alpha_dot)).max())
    assert left[1] < left[0] / 8, left


def test_dry_friction_gets_a_minimum_perturbation_frame():
    """Any dissipation (here dry friction, F = P): the frame comes from quadrature over
    directions of the body velocity. Independent check: the rotation rate of the framed
    system, solved at the grid's shapes and directions, is smaller in mean square than in the
    tail frame the problem started from, and than in sysplotter's com-mean frame."""
    from systems import CoulombDrag, LinkChain

    tail = LinkChain([1 / 3] * 3, CoulombDrag(), n_points=2, frame="tail")
    axis = np.linspace(-1.0, 1.0, 7)
    frame = minimum_perturbation_frame(tail, axis, axis, n_directions=16)
    phi = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    shapes = np.stack(np.meshgrid(axis, axis, indexing="ij"), -1).reshape(-1, 1, 2)
    directions = np.stack([np.cos(phi), np.sin(phi)], -1)[None]
    shapes, directions = np.broadcast_arrays(shapes, directions)

    def mean_square_rotation(system):
        return np.mean(system.body_velocity(shapes, directions)[..., 2] ** 2)

    optimal = mean_square_rotation(tail.with_frame(frame))  # measured: 0.0031
    assert optimal < 0.1 * mean_square_rotation(tail)  # 0.34
    assert optimal < 0.5 * mean_square_rotation(tail.with_frame("com-mean"))  # 0.019
