"""
A locomotor of your own
=======================

An inchworm defined outside the packages: two feet on a telescoping body (shape = extension),
each foot sliding ``backward`` times harder backward than forward. Only its dissipation is
written; the exact body velocity, the drag pattern, the trajectory and the drawing follow. The
feet alternately grip, so the worm moves forward whichever way its body changes length, at
speed ``|alpha_dot| (backward - forward) / (2 (backward + forward))`` (both feet longitudinal:
the two channels share the body's x velocity).
"""

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from analysis import SineGait, trajectory
from finsler import AbstractDissipativeLocomotor, ChannelDissipation
from finsler.testing import check_system

OUT = Path(os.environ.get("FINSLER_GALLERY_OUT", "out/gallery"))
OUT.mkdir(parents=True, exist_ok=True)


@dataclass(frozen=True)
class GrippingInchworm(AbstractDissipativeLocomotor):
    """Two feet at x = ∓(1 + alpha)/2 on the body axis, body frame at the midpoint."""

    forward: float = 1.0
    backward: float = 4.0
    lateral: float = 2.0
    shape_dim = 1

    def dissipation(self, alpha):
        """Channels: longitudinal tail and head foot, lateral tail and head foot."""
        n = alpha.shape[0]
        half = (1.0 + alpha[:, 0]) / 2
        one, zero = np.ones(n), np.zeros(n)
        body_map = np.array(
            [[one, zero, zero], [one, zero, zero], [zero, one, -half], [zero, one, half]]
        )
        shape_map = np.array([[-0.5 * one], [0.5 * one], [zero], [zero]])
        forward = np.array([self.forward, self.forward, self.lateral, self.lateral])
        backward = np.array([self.backward, self.backward, self.lateral, self.lateral])
        return ChannelDissipation(body_map, shape_map, forward, backward)

    def body_points(self, alpha):
        """Tail foot, middle, head foot, in the body frame."""
        half = (1.0 + np.asarray(alpha, dtype=float)[..., 0]) / 2
        x = np.stack([-half, 0 * half, half], axis=-1)
        return np.stack([x, 0 * x], axis=-1)


worm = GrippingInchworm()
print(check_system(worm))  # the conformance check: shapes, homogeneity, minimality, ...

gait = SineGait(amplitude=0.3, offset=0.2)
run = trajectory(worm, gait, n_samples=201)
speed = (worm.backward - worm.forward) / (2 * (worm.backward + worm.forward))
closed_form = speed * 4 * 0.3  # integral of |alpha_dot| over one period = 4 * amplitude
assert abs(run.g[-1, 0] - closed_form) < 1e-9

fig = Figure(figsize=(9, 3.2), layout="constrained")
x_ax, grip_ax = fig.subplots(1, 2)
x_ax.plot(run.t, run.g[:, 0], label="exact")
x_ax.plot(run.t, speed * np.cumsum(np.abs(run.alpha_dot[:, 0]) * np.gradient(run.t)), "--")
x_ax.set(xlabel="t", ylabel="x of the midpoint", title="forward both ways (dashed: closed form)")
grip_ax.step(run.t, run.pattern[:, 0], label="tail foot slides backward")
grip_ax.step(run.t, run.pattern[:, 1] + 0.02, label="head foot slides backward")
grip_ax.set(xlabel="t", title="which foot slips backward (1) or grips", yticks=[0, 1])
grip_ax.legend(fontsize=8)
fig.savefig(OUT / "inchworm.png", dpi=90)
