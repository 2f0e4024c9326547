r"""Planar chains of rigid links with resistive, possibly direction-dependent, drag.

Conventions (sysplotter's, MATH.md §7): links are numbered tail (0) to head (N−1); each
link's x-axis points toward the head; joint ``k`` has angle
:math:`\alpha_k = \theta_{k+1} - \theta_k`. Body frames:

``"com-mean"``
    length-weighted centre of the link centres, at the length-weighted mean link angle;
``"centered"``
    the middle link's centre (odd N), or the middle joint at the mean angle of the two
    middle links (even N), as sysplotter's default;
``"tail"``, ``"head"``, or an ``int`` ``k``
    the centre of link ``k`` (0-based; sysplotter counts links from 1).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from finsler import AbstractDissipativeLocomotor, ChannelDissipation
from finsler._validation import as_float_array

from .drag import ScaledDrag, ViscousDrag

__all__ = ["FRAMES", "LinkChain", "LinkPoses"]

FRAMES = ("com-mean", "centered", "tail", "head")

_DRAG_TYPES = (ViscousDrag, ScaledDrag)


@dataclass(frozen=True)
class LinkPoses:
    """Link poses and their shape derivatives relative to the tail link, batch-last.

    Attributes
    ----------
    theta : ndarray, shape=[N, ...]
        Link angles.
    centre : ndarray, shape=[N, 2, ...]
        Link centres.
    joint : ndarray, shape=[N-1, 2, ...]
        Joint positions.
    """

    theta: np.ndarray
    centre: np.ndarray
    joint: np.ndarray


_S = np.array([[0.0, -1.0], [1.0, 0.0]])  # rotation by +90°


def _perp(p):
    """Rotate batch-last 2-vectors ``[2, ...]`` by +90°."""
    return np.stack([-p[1], p[0]])


class LinkChain(AbstractDissipativeLocomotor):
    """A planar chain of ``N ≥ 2`` links with per-unit-length drag.

    Parameters
    ----------
    link_lengths : array_like, shape=[N]
        Positive, finite link lengths, tail first.
    drag : ViscousDrag or ScaledDrag, or a sequence of N of them
        One drag model for every link, or one per link (tail first).
    frame : {"com-mean", "centered", "tail", "head"} or int
        Body frame (see module docstring).

    Examples
    --------
    >>> from systems import LinkChain, ScaledDrag
    >>> chain = LinkChain([0.5, 0.5], ScaledDrag(forward=1, backward=4, lateral=2))
    >>> chain.body_velocity([0.5], [1.0]).shape
    (3,)
    """

    def __init__(self, link_lengths, drag=None, frame="com-mean"):
        lengths = as_float_array(link_lengths, "link_lengths")
        if lengths.ndim != 1:
            raise ValueError(f"link_lengths must be a 1-D sequence, got shape {lengths.shape}")
        if lengths.size < 2:
            raise ValueError(f"link_lengths must name at least 2 links, got {lengths.size}")
        if np.any(lengths <= 0):
            raise ValueError("link_lengths must all be > 0")
        self.link_lengths = lengths
        self.link_lengths.setflags(write=False)
        n = lengths.size
        drag = ViscousDrag() if drag is None else drag
        if isinstance(drag, _DRAG_TYPES):
            drags = (drag,) * n
        elif isinstance(drag, Sequence) and not isinstance(drag, str):
            drags = tuple(drag)
            if len(drags) != n or not all(isinstance(d, _DRAG_TYPES) for d in drags):
                raise TypeError(
                    f"drag must be a ViscousDrag/ScaledDrag or a sequence of {n} of them"
                )
        else:
            raise TypeError(
                f"drag must be a ViscousDrag/ScaledDrag or a sequence of them, got "
                f"{type(drag).__name__}"
            )
        self.drag = drag
        self._drags = drags
        self.frame = self._check_frame(frame, n)
        L = lengths
        lat = np.array([d.lateral for d in drags])
        self._forward = np.concatenate([L * [d.forward for d in drags], L * lat, lat * L**3 / 12])
        self._backward = np.concatenate([L * [d.backward for d in drags], L * lat, lat * L**3 / 12])
        self._frame_weights = self._frame_spec(self.frame, lengths)

    # ------------------------------------------------------------------ set-up
    @staticmethod
    def _check_frame(frame, n):
        if isinstance(frame, str):
            if frame not in FRAMES:
                raise ValueError(
                    f"frame must be one of {list(FRAMES)} or a link index, got {frame!r}"
                )
            return frame
        if isinstance(frame, (int, np.integer)) and not isinstance(frame, bool):
            if not 0 <= frame < n:
                raise ValueError(f"frame link index must be in [0, {n - 1}], got {frame}")
            return int(frame)
        raise TypeError(
            f"frame must be a string in {list(FRAMES)} or an int, got {type(frame).__name__}"
        )

    @staticmethod
    def _frame_spec(frame, lengths):
        """Body frame as (position weights, offsets along each link, angle weights)."""
        n = lengths.size
        pos_w, offset, ang_w = np.zeros(n), np.zeros(n), np.zeros(n)
        if frame == "com-mean":
            pos_w[:] = ang_w[:] = lengths / lengths.sum()
        elif frame == "centered" and n % 2 == 0:
            c = n // 2 - 1  # the joint between links c and c+1
            pos_w[c], offset[c] = 1.0, lengths[c] / 2
            ang_w[c] = ang_w[c + 1] = 0.5
        else:
            k = {"centered": (n - 1) // 2, "tail": 0, "head": n - 1}.get(frame, frame)
            pos_w[k] = ang_w[k] = 1.0
        return pos_w, offset, ang_w

    # ------------------------------------------------------------------ geometry
    @property
    def shape_dim(self) -> int:
        """Number of joints, ``N − 1``."""
        return self.link_lengths.size - 1

    @property
    def n_links(self) -> int:
        """Number of links ``N``."""
        return self.link_lengths.size

    @property
    def total_length(self) -> float:
        """Sum of the link lengths."""
        return float(self.link_lengths.sum())

    @property
    def is_reversible(self) -> bool:
        """True when every link's forward and backward drag are equal."""
        return bool(np.all(self._forward == self._backward))

    def _tail_poses(self, alpha):
        """Link poses relative to the tail link's frame; ``alpha`` is ``[m, ...]``."""
        L = self.link_lengths
        zero = np.zeros(alpha.shape[1:])
        theta = np.concatenate([zero[None], np.cumsum(alpha, axis=0)])
        e = np.stack([np.cos(theta), np.sin(theta)], axis=1)  # [N, 2, ...]
        half = (L / 2).reshape((-1, 1) + (1,) * (alpha.ndim - 1)) * e
        joint = np.cumsum(2 * half, axis=0)[:-1] - half[0]  # tail link centred at the origin
        centre = np.concatenate([np.zeros_like(half[:1]), joint + half[1:]])
        return LinkPoses(theta, centre, joint)

    def body_frame(self, alpha):
        """Pose of the body frame in the tail link's frame, ``shape=[..., 3]``."""
        alpha = as_float_array(alpha, "alpha", trailing=self.shape_dim)
        a = np.moveaxis(alpha, -1, 0)
        poses = self._tail_poses(a)
        p, th = self._frame_pose(poses)
        return np.moveaxis(np.concatenate([p, th[None]]), 0, -1)

    def _frame_pose(self, poses):
        pos_w, offset, ang_w = self._frame_weights
        e = np.stack([np.cos(poses.theta), np.sin(poses.theta)], axis=1)
        points = poses.centre + offset.reshape((-1, 1) + (1,) * (e.ndim - 2)) * e
        p = np.tensordot(pos_w, points, axes=(0, 0))
        th = np.tensordot(ang_w, poses.theta, axes=(0, 0))
        return p, th

    def link_poses(self, alpha):
        """Pose of every link in the body frame, ``shape=[..., N, 3]`` (tail first)."""
        alpha = as_float_array(alpha, "alpha", trailing=self.shape_dim)
        a = np.moveaxis(alpha, -1, 0)
        poses = self._tail_poses(a)
        pb, thb = self._frame_pose(poses)
        c, s = np.cos(thb), np.sin(thb)
        d = poses.centre - pb[None]
        x = c * d[:, 0] + s * d[:, 1]
        y = -s * d[:, 0] + c * d[:, 1]
        out = np.stack([x, y, poses.theta - thb[None]])  # [3, N, ...]
        return np.moveaxis(out, (0, 1), (-1, -2))

    # ------------------------------------------------------------------ dissipation
    def dissipation(self, alpha) -> ChannelDissipation:
        """Channels of every link at shapes ``alpha`` (``[N_states, m]``).

        Channel order: longitudinal of links 0..N−1, then lateral, then rotational.
        """
        a = np.ascontiguousarray(alpha.T)  # [m, n]
        n_links, m = self.n_links, self.shape_dim
        poses = self._tail_poses(a)
        pos_w, offset, ang_w = self._frame_weights
        pb, thb = self._frame_pose(poses)
        cb, sb = np.cos(thb), np.sin(thb)
        e = np.stack([np.cos(poses.theta), np.sin(poses.theta)], axis=1)
        points = poses.centre + offset[:, None, None] * e

        # Shape derivatives: joint k rotates every link distal to it about the joint.
        dpb = np.zeros((m, 2) + a.shape[1:])  # ∂(frame position)/∂α_k, tail frame
        dthb = np.array([ang_w[k + 1 :].sum() for k in range(m)])
        for k in range(m):
            lever = points[k + 1 :] - poses.joint[k][None]
            dpb[k] = _perp(np.tensordot(pos_w[k + 1 :], lever, axes=(0, 0)))

        # Link centre relative to the body frame, in body coordinates: q_i.
        d = poses.centre - pb[None]
        qx = cb * d[:, 0] + sb * d[:, 1]
        qy = -sb * d[:, 0] + cb * d[:, 1]
        phi = poses.theta - thb[None]
        cphi, sphi = np.cos(phi), np.sin(phi)

        body_map = np.zeros((3, n_links, 3) + a.shape[1:])
        body_map[0] = np.stack([cphi, sphi, qx * sphi - qy * cphi], axis=1)
        body_map[1] = np.stack([-sphi, cphi, qx * cphi + qy * sphi], axis=1)
        body_map[2, :, 2] = 1.0

        shape_map = np.zeros((3, n_links, m) + a.shape[1:])
        for k in range(m):
            # ∂(link centre − frame)/∂α_k in the tail frame, then in body coordinates,
            # minus the frame's own rotation carried by q_i.
            distal = (np.arange(n_links) > k)[:, None, None]
            lever = _perp(np.moveaxis(poses.centre - poses.joint[k][None], 1, 0))
            dd = np.moveaxis(lever, 0, 1) * distal - dpb[k][None]
            ux = cb * dd[:, 0] + sb * dd[:, 1] + dthb[k] * qy
            uy = -sb * dd[:, 0] + cb * dd[:, 1] - dthb[k] * qx
            shape_map[0, :, k] = ux * cphi + uy * sphi
            shape_map[1, :, k] = -ux * sphi + uy * cphi
            shape_map[2, :, k] = distal[:, 0] - dthb[k]
        return ChannelDissipation(
            body_map.reshape((3 * n_links, 3) + a.shape[1:]),
            shape_map.reshape((3 * n_links, m) + a.shape[1:]),
            self._forward,
            self._backward,
        )

    # ------------------------------------------------------------------ link-level results
    def link_velocities(self, alpha, alpha_dot, solver: str = "auto"):
        """Each link's twist in its own frame at the solution, ``shape=[..., N, 3]``."""
        rates = self.solve(alpha, alpha_dot, solver).rates
        n = self.n_links
        return np.stack([rates[..., :n], rates[..., n : 2 * n], rates[..., 2 * n :]], axis=-1)

    def drag_pattern(self, alpha, alpha_dot, solver: str = "auto"):
        """True where a link slides backward (rough drag), bool ``shape=[..., N]``, tail first."""
        return self.solve(alpha, alpha_dot, solver).rates[..., : self.n_links] < 0

    def __repr__(self):
        return (
            f"LinkChain(link_lengths={self.link_lengths.tolist()}, drag={self.drag!r}, "
            f"frame={self.frame!r})"
        )
