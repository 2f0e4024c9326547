"""gait_cost: energy and Finsler length against brute-force quadrature, invariances, reversal."""

import numpy as np
import pytest
from reference_systems import WarpedGait
from scipy.integrate import trapezoid

from analysis import SineGait, WaypointGait, gait_cost, net_displacement
from finsler import se2
from systems import scaled_three_link, scaled_two_link, viscous_two_link


def brute_force(system, gait, n=40001):
    """Trapezoid rule on a fine uniform grid, across the kinks (error O(h^2))."""
    t = np.linspace(0.0, gait.period, n)
    a, ad = gait.state(t)
    p = system.power(a, ad)
    return trapezoid(p, t), trapezoid(np.sqrt(np.maximum(p, 0.0)), t)


@pytest.mark.parametrize(
    ("system", "gait"),
    [
        (scaled_two_link(), SineGait(1.0)),
        (scaled_two_link(), SineGait(0.5, offset=0.5)),
        (scaled_three_link(), SineGait([0.8, 0.8], phase=[0.0, np.pi / 2])),
        (scaled_two_link(), WaypointGait([0.9, -0.6, 0.9])),
    ],
)
def test_energy_and_length_against_brute_force(system, gait):
    cost = gait_cost(system, gait)
    energy, length = brute_force(system, gait)
    assert cost.energy == pytest.approx(energy, rel=1e-7)
    assert cost.metric_length == pytest.approx(length, rel=1e-7)
    assert np.allclose(cost.displacement, net_displacement(system, gait), atol=1e-14)
    distance = np.hypot(*cost.displacement[:2])
    assert cost.cost_of_transport == pytest.approx(cost.energy / distance, rel=1e-14)
    assert cost.efficiency == pytest.approx(cost.displacement[0] / cost.metric_length, rel=1e-14)
    # Cauchy-Schwarz: E >= l^2 / T, strictly unless the power is constant
    assert cost.energy > cost.min_energy


def test_reversed_gait_costs_against_brute_force():
    system = scaled_three_link()
    gait = SineGait([0.8, 0.5], offset=[0.3, 0.0], phase=[0.0, 1.0])
    rev = gait_cost(system, gait).reversed
    energy, length = brute_force(system, gait.reversed())
    assert rev.energy == pytest.approx(energy, rel=1e-7)
    assert rev.metric_length == pytest.approx(length, rel=1e-7)
    assert rev.reversed is None
    # F is not reversible here: the brute-force lengths of the two directions differ by > 1%
    _, length_fwd = brute_force(system, gait)
    assert abs(length - length_fwd) > 0.01 * length_fwd
    assert gait_cost(system, gait).metric_length == pytest.approx(length_fwd, rel=1e-7)
    # non-reversible: running the loop backward does not undo it (unlike the viscous case)
    fwd = gait_cost(system, gait).displacement
    assert np.abs(rev.displacement - se2.inverse(fwd)).max() > 1e-3


def test_metric_length_is_invariant_under_repacing_energy_is_not():
    system, gait = scaled_two_link(), SineGait(0.9, offset=0.2)
    base, warped = gait_cost(system, gait), gait_cost(system, WarpedGait(gait, 0.6))
    assert warped.metric_length == pytest.approx(base.metric_length, rel=1e-9)
    assert warped.energy > base.energy * 1.05  # uneven pacing costs more energy


def test_slower_gait_halves_energy():
    # P is 2-homogeneous in alpha_dot: doubling the period halves the energy; the path, its
    # Finsler length and the displacement are unchanged.
    system = scaled_two_link()
    fast, slow = (
        gait_cost(system, SineGait(1.0)),
        gait_cost(system, SineGait(1.0, period=4 * np.pi)),
    )
    assert slow.energy == pytest.approx(fast.energy / 2, rel=1e-10)
    assert slow.metric_length == pytest.approx(fast.metric_length, rel=1e-10)
    assert np.allclose(slow.displacement, fast.displacement, atol=1e-12)


def test_viscous_two_link_goes_nowhere_at_a_price():
    cost = gait_cost(viscous_two_link(), SineGait(1.0, offset=0.3))
    assert cost.energy > 0 and cost.cost_of_transport == np.inf
    assert abs(cost.efficiency) < 1e-10
    # viscous P is a quadratic form in alpha_dot, so the reversed gait costs the same
    assert cost.reversed.energy == pytest.approx(cost.energy, rel=1e-10)


def test_bad_input():
    with pytest.raises(
        ValueError, match="gait has dimension 2 but the system's shape space has dimension 1"
    ):
        gait_cost(scaled_two_link(), SineGait([1.0, 1.0]))
    with pytest.raises(TypeError, match="gait"):
        gait_cost(scaled_two_link(), "sine")
