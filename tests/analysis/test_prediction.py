"""The paper's first-order prediction exp(int A^± d alpha) and its error against the exact result."""

import numpy as np
import pytest
from scipy.integrate import quad_vec

from analysis import (
    FourierGait,
    SineGait,
    compare_prediction,
    motility_difference,
    motility_integral,
    net_displacement,
    predicted_displacement,
)
from finsler import se2
from systems import scaled_three_link, scaled_two_link, viscous_two_link


def quad_area(system, lo, hi):
    """Independent route: adaptive Gauss-Kronrod in alpha, split at the kink alpha = 0."""
    points = [0.0] if lo < 0 < hi else None
    value, _ = quad_vec(
        lambda a: motility_difference(system, a), lo, hi, points=points, epsabs=1e-14, epsrel=1e-12
    )
    return value


@pytest.mark.parametrize(("lo", "hi"), [(-1.0, 1.0), (0.0, 1.2), (-0.7, 0.3), (0.2, 0.9)])
def test_motility_integral_against_quadrature_in_alpha(lo, hi):
    system = scaled_two_link()
    assert np.allclose(motility_integral(system, lo, hi), quad_area(system, lo, hi), atol=1e-12)


def test_predicted_is_exp_of_area_for_sweeping_sine_gaits():
    system = scaled_two_link()
    for a, o in [(1.0, 0.0), (0.5, 0.5), (0.8, -0.3)]:
        expected = se2.exp(quad_area(system, o - a, o + a))
        assert np.allclose(
            predicted_displacement(system, SineGait(a, offset=o)), expected, atol=1e-12
        )


def test_loop_integral_counts_each_sweep():
    # sin(2 t) sweeps [-a, a] twice per period: the loop integral is twice the area.
    system = scaled_two_link()
    gait = FourierGait([0.0], [[0.0], [0.0]], [[0.0], [0.6]])
    pred = compare_prediction(system, gait)
    assert np.allclose(pred.pre_exponential, 2 * quad_area(system, -0.6, 0.6), atol=1e-12)


def test_prediction_error_is_higher_order():
    # First-order prediction: relative translation error -> 0 with the amplitude (roughly
    # linearly; require at least a factor 3 per factor 4 in amplitude).
    system = scaled_two_link()
    errs = [compare_prediction(system, SineGait(a, offset=0.3)).relative_error for a in (0.8, 0.2)]
    assert errs[1] < errs[0] / 3
    assert errs[0] < 0.05


def test_error_properties():
    system = scaled_two_link()
    gait = SineGait(0.7, offset=0.4)
    pred = compare_prediction(system, gait)
    assert np.allclose(pred.exact, net_displacement(system, gait), atol=1e-14)
    assert np.allclose(pred.error, pred.predicted - pred.exact)
    assert abs(pred.error[2]) < 1e-12  # rotation is exact (rotations commute)
    arc = pred.arc(11)
    assert arc.shape == (11, 3)
    assert np.allclose(arc[0], 0.0) and np.allclose(arc[-1], pred.predicted)


def test_reversible_system_predicts_no_motion():
    pred = compare_prediction(viscous_two_link(), SineGait(1.0, offset=0.2))
    assert np.allclose(pred.predicted, 0.0, atol=1e-12)
    assert np.allclose(pred.exact, 0.0, atol=1e-12)


def test_two_dimensional_loop_integral():
    # For m = 2 the prediction is exp(int xi dt); its rotation equals the exact rotation.
    system = scaled_three_link()
    gait = SineGait([0.6, 0.6], offset=[0.2, 0.0], phase=[0.0, 1.5])
    pred = compare_prediction(system, gait)
    assert abs(pred.error[2]) < 1e-11


def test_bad_input():
    system = scaled_two_link()
    with pytest.raises(ValueError, match="alpha_min"):
        motility_integral(system, 1.0, -1.0)
    with pytest.raises(
        ValueError, match="system must have a 1-D shape space for motility_integral"
    ):
        motility_integral(scaled_three_link(), -1.0, 1.0)
    with pytest.raises(ValueError, match="alpha_max"):
        motility_integral(system, 0.0, np.nan)
    with pytest.raises(
        ValueError, match="gait has dimension 2 but the system's shape space has dimension 1"
    ):
        predicted_displacement(system, SineGait([1.0, 1.0]))
    assert np.array_equal(motility_integral(system, 0.5, 0.5), np.zeros(3))
