"""Link kinematics and drag forces built from scratch, independently of the core's solver.

Forward kinematics chains the links joint by joint (tail first, docs/math.md §7) and places the
body frame by its definition; velocities are central finite differences of world poses
along a short motion; drag forces follow the seed paper's eq. (1) per link, in the world
frame. Nothing here uses ChannelDissipation or the locomotor's channel maps.
"""

import numpy as np

from finsler import se2


def tail_frame_poses(lengths, alpha):
    """Link centre poses ``[..., N, 3]`` in the tail link's frame, by chaining joints."""
    alpha = np.asarray(alpha, dtype=float)
    theta = [np.zeros(alpha.shape[:-1])]
    centre = [np.zeros(alpha.shape[:-1] + (2,))]
    for k in range(len(lengths) - 1):
        joint = centre[k] + lengths[k] / 2 * np.stack([np.cos(theta[k]), np.sin(theta[k])], -1)
        theta.append(theta[k] + alpha[..., k])
        direction = np.stack([np.cos(theta[k + 1]), np.sin(theta[k + 1])], -1)
        centre.append(joint + lengths[k + 1] / 2 * direction)
    return np.stack(
        [np.concatenate([c, t[..., None]], -1) for c, t in zip(centre, theta, strict=True)], -2
    )


def frame_pose(lengths, alpha, frame):
    """Pose of the body frame in the tail link's frame, from the frame's definition."""
    poses = tail_frame_poses(lengths, alpha)
    lengths = np.asarray(lengths, dtype=float)
    n = lengths.size
    if frame == "com-mean":
        w = lengths / lengths.sum()
        return np.einsum("i,...ij->...j", w, poses)
    if frame == "centered" and n % 2 == 0:
        c = n // 2 - 1
        joint = se2.compose(poses[..., c, :], np.array([lengths[c] / 2, 0.0, 0.0]))
        angle = 0.5 * (poses[..., c, 2] + poses[..., c + 1, 2])
        return np.concatenate([joint[..., :2], angle[..., None]], -1)
    k = {"centered": (n - 1) // 2, "tail": 0, "head": n - 1}.get(frame, frame)
    return poses[..., k, :]


def body_frame_poses(lengths, alpha, frame):
    """Link poses in the body frame, ``[..., N, 3]``."""
    inv = se2.inverse(frame_pose(lengths, alpha, frame))[..., None, :]
    return se2.compose(inv, tail_frame_poses(lengths, alpha))


def link_world_velocities(lengths, frame, alpha, alpha_dot, xi, eps=1e-3):
    """World poses ``[..., N, 3]`` at t = 0 and link velocities (x', y', theta') in the world.

    The body starts at the identity and moves as ``g(t) = exp(t xi)`` while the shape moves
    as ``alpha + t alpha_dot``; velocities are fourth-order central differences of the link
    world poses (error ~ eps^4 relative to the speed).
    """

    def world(t):
        g = se2.exp(np.asarray(xi) * t)[..., None, :]
        return se2.compose(
            g, body_frame_poses(lengths, np.asarray(alpha) + t * np.asarray(alpha_dot), frame)
        )

    deriv = (8 * (world(eps) - world(-eps)) - (world(2 * eps) - world(-2 * eps))) / (12 * eps)
    return world(0.0), deriv


def link_frame_velocities(poses, velocities):
    """World link velocities expressed in each link's own frame: (lon, lat, omega)."""
    c, s = np.cos(poses[..., 2]), np.sin(poses[..., 2])
    vx, vy = velocities[..., 0], velocities[..., 1]
    return np.stack([c * vx + s * vy, -s * vx + c * vy, velocities[..., 2]], -1)


def drag_wrenches(lengths, drags, poses, velocities):
    """World force (Fx, Fy) and moment about the world origin of each link's drag, ``[..., N, 3]``."""
    local = link_frame_velocities(poses, velocities)
    lengths = np.asarray(lengths, dtype=float)
    fw = np.array([d.forward for d in drags])
    bw = np.array([d.backward for d in drags])
    lat = np.array([d.lateral for d in drags])
    mu_lon = np.where(local[..., 0] >= 0, fw, bw)
    f_lon = -lengths * mu_lon * local[..., 0]
    f_lat = -lengths * lat * local[..., 1]
    torque = -lat * lengths**3 / 12 * local[..., 2]
    c, s = np.cos(poses[..., 2]), np.sin(poses[..., 2])
    fx, fy = c * f_lon - s * f_lat, s * f_lon + c * f_lat
    moment = poses[..., 0] * fy - poses[..., 1] * fx + torque
    return np.stack([fx, fy, moment], -1)


def link_jacobians(lengths, frame, alpha):
    """Each link's twist in its own frame per unit (xi, alpha_dot): ``J [N, 3, 3 + m]``.

    The paper's Jacobians J_i (Sec. 2.1), column by column: the link velocities of a motion
    with one unit component of (xi, alpha_dot), by the finite differences above (the map
    is linear; the differences are exact up to ~eps^4). Single state ``alpha [m]``.
    """
    alpha = np.asarray(alpha, dtype=float)
    m = alpha.size
    columns = []
    for j in range(3 + m):
        unit = np.zeros(3 + m)
        unit[j] = 1.0
        poses, vel = link_world_velocities(lengths, frame, alpha, unit[3:], unit[:3])
        columns.append(link_frame_velocities(poses, vel))
    return np.stack(columns, -1)


def paper_body_velocities(lengths, drags, frame, alpha, alpha_dot):
    """The seed paper's construction, by brute force over the 2^N rough/smooth patterns.

    For each pattern (True = rough = backward coefficient) the reversible swimmer's drag
    matrices D_i = -L diag(mu_lon, mu_lat, mu_lat L^2 / 12) (eq. 1) give the force map
    Omega = sum J_i^T D_i J_i, and xi = -Omega_g^-1 Omega_alpha alpha_dot (eqs. 2-6). A pattern is
    consistent when the links it calls rough move backward (longitudinal velocity <= 0) and
    the smooth ones forward (>= 0), as in eq. (uLon). Returns a list of (pattern, xi,
    link velocities [N, 3]) for the consistent patterns; nothing here uses the library's
    solver, channels or cone maps.
    """
    lengths = np.asarray(lengths, dtype=float)
    alpha_dot = np.asarray(alpha_dot, dtype=float)
    jac = link_jacobians(lengths, frame, alpha)
    n = lengths.size
    consistent = []
    for code in range(2**n):
        rough = np.array([(code >> i) & 1 == 1 for i in range(n)])
        mu = np.array([d.backward if r else d.forward for d, r in zip(drags, rough, strict=True)])
        lat = np.array([d.lateral for d in drags])
        diag = -lengths[:, None] * np.stack([mu, lat, lat * lengths**2 / 12], -1)  # [N, 3]
        omega = np.einsum("nia,ni,nib->ab", jac, diag, jac)  # [3 + m, 3 + m]
        xi = -np.linalg.solve(omega[:3, :3], omega[:3, 3:] @ alpha_dot)
        vel = jac @ np.concatenate([xi, alpha_dot])  # [N, 3]
        tol = 1e-9 * (np.abs(vel).max() + 1e-300)
        lon = vel[:, 0]
        if np.all(np.where(rough, lon <= tol, lon >= -tol)):
            consistent.append((rough, xi, vel))
    return consistent
