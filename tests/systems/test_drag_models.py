"""Drag models own their channel arithmetic: a model written here, outside the packages, works.

Reference values: an equivalent built-in model (ScaledDrag, built by different arithmetic),
and for a free rotational coefficient the seed paper's construction
xi = -Omega_g^-1 Omega_alpha alpha_dot from link Jacobians obtained by finite differences of
independently chained link poses (tests/independent_kinematics.py), which uses no channel map.
"""

from dataclasses import dataclass

import numpy as np
import pytest
from independent_kinematics import link_jacobians
from readme_examples import readme_example

from finsler.testing import check_system
from systems import AbstractLinkDrag, LinkChain, ScaledDrag, ViscousDrag


@dataclass(frozen=True)
class PlateDrag(AbstractLinkDrag):
    """Quadratic drag per unit length with its own rotational coefficient (per unit length³)."""

    forward: float
    backward: float
    lateral: float
    rotational: float

    def channel_coefficients(self, length):
        return np.array(
            [
                [self.forward * length, self.backward * length],
                [self.lateral * length, self.lateral * length],
                [self.rotational * length**3, self.rotational * length**3],
            ]
        )


RNG = np.random.default_rng(11)
ALPHA = RNG.uniform(-1.5, 1.5, (40, 2))
ALPHA_DOT = RNG.normal(size=(40, 2))


def test_a_user_model_equal_to_scaled_drag_gives_the_same_chain():
    lengths = [0.3, 0.5, 0.4]
    mine = LinkChain(lengths, PlateDrag(1.0, 4.0, 2.0, 2.0 / 12))
    ref = LinkChain(lengths, ScaledDrag(1.0, 4.0, 2.0))
    for solver in ("enumerate", "newton"):
        np.testing.assert_allclose(
            mine.body_velocity(ALPHA, ALPHA_DOT, solver),
            ref.body_velocity(ALPHA, ALPHA_DOT, solver),
            rtol=1e-12,
            atol=1e-14,
        )
    np.testing.assert_array_equal(mine.direction_dependent, ref.direction_dependent)
    assert check_system(mine, n_states=8).passed


@pytest.mark.parametrize("frame", ["com-mean", "head"])
def test_a_free_rotational_coefficient_matches_the_independent_construction(frame):
    lengths = np.array([0.4, 0.7, 0.5])
    drag = PlateDrag(1.5, 1.5, 3.0, 0.9)  # reversible: one linear map, no pattern
    chain = LinkChain(lengths, drag, frame)
    for a, ad in zip(ALPHA[:5], ALPHA_DOT[:5], strict=True):
        jac = link_jacobians(lengths, frame, a)  # [N, 3, 3 + m]
        diag = np.stack([1.5 * lengths, 3.0 * lengths, 0.9 * lengths**3], -1)  # [N, 3]
        omega = np.einsum("nia,ni,nib->ab", jac, diag, jac)
        expected = -np.linalg.solve(omega[:3, :3], omega[:3, 3:] @ ad)
        np.testing.assert_allclose(chain.body_velocity(a, ad), expected, rtol=1e-8, atol=1e-10)


def test_models_mix_per_link():
    """Links 0 and 2 scaled (one by a user model), link 1 viscous: the same chain as the
    all-built-in one, and only links 0 and 2 are direction-dependent."""
    mixed = LinkChain(
        [0.3, 0.5, 0.4], [PlateDrag(1.0, 4.0, 2.0, 2.0 / 12), ViscousDrag(1, 2), ScaledDrag()]
    )
    ref = LinkChain([0.3, 0.5, 0.4], [ScaledDrag(), ViscousDrag(1, 2), ScaledDrag()])
    np.testing.assert_allclose(
        mixed.body_velocity(ALPHA, ALPHA_DOT), ref.body_velocity(ALPHA, ALPHA_DOT), atol=1e-13
    )
    assert mixed.direction_dependent.tolist() == [0, 2]


def test_builtin_coefficients_in_closed_form():
    """Resistive-force theory: (L f, L b), (L l, L l), (l L^3 / 12) twice."""
    np.testing.assert_allclose(
        ScaledDrag(1.0, 4.0, 2.0).channel_coefficients(0.5),
        [[0.5, 2.0], [1.0, 1.0], [2.0 * 0.125 / 12] * 2],
        rtol=1e-15,
    )
    np.testing.assert_allclose(
        ViscousDrag(3.0, 5.0).channel_coefficients(2.0), [[6.0, 6.0], [10.0, 10.0], [40 / 12] * 2]
    )


@dataclass(frozen=True)
class Counting(AbstractLinkDrag):
    calls: list

    def channel_coefficients(self, length):
        self.calls.append(length)
        return ScaledDrag().channel_coefficients(length)


def test_coefficients_are_asked_once_per_link_at_construction_only():
    calls = []
    chain = LinkChain([0.2, 0.3, 0.5], Counting(calls))
    assert calls == [0.2, 0.3, 0.5]
    chain.body_velocity(ALPHA, ALPHA_DOT)
    chain.dissipation(ALPHA)
    assert len(calls) == 3


@dataclass(frozen=True)
class Broken(AbstractLinkDrag):
    value: object

    def channel_coefficients(self, length):
        return self.value


@pytest.mark.parametrize("value", [np.ones(3), -np.ones((3, 2)), np.full((3, 2), np.nan)])
def test_a_model_breaking_the_contract_is_refused_at_construction(value):
    with pytest.raises(ValueError, match=r"Broken.channel_coefficients\(0.5\) must return finite"):
        LinkChain([0.5, 0.5], Broken(value))


def test_a_chain_too_long_for_its_frame_maps_is_refused_with_the_estimate():
    with pytest.raises(
        ValueError, match=r"link_lengths: a chain of 9000 links needs about 1236 MiB"
    ):
        LinkChain(np.full(9000, 1e-3), ScaledDrag())


def test_readme_drag_model_example_runs():
    """The README's drag model (its own assert: it equals the equivalent ScaledDrag chain)."""
    exec(readme_example("drag model"), {})
