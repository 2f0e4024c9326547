"""The one drag-pattern type: conversions, the locomotor's direction-dependent channels, cone maps.

Reference values: codes and labels are written out by hand or built with Python's own
binary formatting; patterns are compared with the signs of independently solved rates.
"""

import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from analysis.output.plots import pattern_label
from finsler import AbstractDissipativeLocomotor, DragPattern
from systems import LinkChain, ScaledDrag, ViscousDrag, scaled_three_link, scaled_two_link

THREE = scaled_three_link()
MIXED = LinkChain([0.3, 0.5, 0.4], [ScaledDrag(1, 4, 2), ViscousDrag(1, 2), ScaledDrag(2, 1, 3)])


def test_labels_and_codes_of_two_channels_by_hand():
    """Bit j of the code is channel j; the label lists channel 0 first."""
    table = {0: "SS", 1: "RS", 2: "SR", 3: "RR"}
    p = DragPattern.from_code(np.arange(4), 2)
    assert p.label.tolist() == [table[c] for c in range(4)]
    assert p.code.tolist() == [0, 1, 2, 3]
    assert DragPattern.from_label("SR").backward.tolist() == [False, True]
    assert str(DragPattern([True, False, True]).label) == "RSR"


@given(st.integers(1, 10), st.data())
def test_code_bools_and_labels_round_trip(n, data):
    """Against Python's binary formatting of the code (reversed: channel 0 is bit 0)."""
    codes = np.array(data.draw(st.lists(st.integers(0, 2**n - 1), min_size=1, max_size=6)))
    p = DragPattern.from_code(codes, n)
    bits = [[ch == "1" for ch in format(int(c), f"0{n}b")[::-1]] for c in codes]
    assert p.backward.tolist() == bits
    np.testing.assert_array_equal(p.code, codes)
    back = DragPattern.from_label(p.label)
    np.testing.assert_array_equal(back.backward, p.backward)


def test_patterns_compare_by_value():
    a, b = DragPattern.from_label(["SR", "RR"]), DragPattern([[False, True], [True, True]])
    assert a == b and hash(a) == hash(b) and len({a, b}) == 1
    assert a != DragPattern.from_label(["SR", "RS"]) and a != DragPattern.from_label("SR")
    assert not a.backward.flags.writeable  # frozen all the way down


def test_pattern_label_delegates_to_the_type():
    pats = np.array([[False, True], [True, True]])
    np.testing.assert_array_equal(pattern_label(pats), DragPattern(pats).label)
    assert pattern_label(pats).tolist() == ["SR", "RR"]
    with pytest.raises(TypeError, match="pattern must be a bool array"):
        pattern_label(np.array([1, 0]))


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda: DragPattern(np.array([1, 0])), TypeError, "backward must be a bool array"),
        (lambda: DragPattern(np.bool_(True)), ValueError, "backward must be a bool array"),
        (lambda: DragPattern.from_code(4, 2), ValueError, r"code must be in \[0, 3\]"),
        (lambda: DragPattern.from_code(1.0, 2), TypeError, "code must be an integer array"),
        (lambda: DragPattern.from_label("SX"), ValueError, "label must be strings"),
        (lambda: DragPattern.from_label(["S", "SR"]), ValueError, "equal length"),
        (lambda: DragPattern.from_label(3), TypeError, "label must be a string"),
    ],
)
def test_bad_patterns_are_refused(call, error, match):
    with pytest.raises(error, match=match):
        call()


def test_direction_dependent_channels_of_a_mixed_chain():
    """Scaled links 0 and 2 of three: longitudinal channels 0 and 2 (channel order: lon, lat,
    rot); LinkChain's cheap override equals the generic default read from the dissipation."""
    np.testing.assert_array_equal(MIXED.direction_dependent, [0, 2])
    generic = AbstractDissipativeLocomotor.direction_dependent.fget(MIXED)
    np.testing.assert_array_equal(generic, MIXED.direction_dependent)
    assert scaled_two_link().direction_dependent.tolist() == [0, 1]


def test_system_pattern_is_the_sign_of_the_solved_rates():
    rng = np.random.default_rng(4)
    a, ad = rng.uniform(-1.5, 1.5, (50, 2)), rng.normal(size=(50, 2))
    rates = MIXED.solve(a, ad).rates
    np.testing.assert_array_equal(MIXED.pattern(a, ad), rates[:, [0, 2]] < 0)
    np.testing.assert_array_equal(MIXED.connection.pattern(a, ad), rates[:, [0, 2]] < 0)
    np.testing.assert_array_equal(MIXED.drag_pattern(a, ad), rates[:, :3] < 0)
    with pytest.raises(ValueError, match=r"channels must be indices in \[0, 8\]"):
        MIXED.pattern(a, ad, channels=[9])


def test_cone_map_takes_the_type_and_the_old_dissipation_cone_map_warns():
    rng = np.random.default_rng(5)
    a, ad = rng.uniform(-1, 1, (20, 2)), rng.normal(size=(20, 2))
    bools = THREE.connection.pattern(a, ad)
    by_type = THREE.connection.cone_map(a, DragPattern(bools))
    np.testing.assert_array_equal(by_type, THREE.connection.cone_map(a, bools))
    diss = THREE.dissipation(a)
    with pytest.warns(DeprecationWarning, match="connection.cone_map"):
        old = diss.cone_map(diss.backward_mask(bools))  # [3, m, N]
    np.testing.assert_array_equal(np.moveaxis(old, -1, 0), by_type)
    # The solution's own pattern reproduces the solved body velocity (independent solve).
    np.testing.assert_allclose(
        np.einsum("nij,nj->ni", by_type, ad), THREE.body_velocity(a, ad), atol=1e-13
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        THREE.connection.cone_map(a, bools)  # the one public API does not warn
