r"""Write gait runs to a rerun recording (``.rrd``) that a researcher can open and scrub.

``rerun out/scales_and_locomotion.rrd`` opens the file in the rerun viewer. One timeline,
``t`` (seconds of gait time), carries, for each run (under ``<run>/`` when several runs share
a file, see :func:`record_runs`):

``world/links``
    the swimmer's links as line strips in the world frame, coloured by drag (blue: the link
    slides forward, smooth; brown: backward, rough);
``world/body_path`` (static) and ``world/body_frame``
    the path of the body frame over the run and its pose (an arrow along its x-axis) at ``t``;
``body_velocity/{x,y,theta}``, ``power``, ``shape/alpha_{k}``, ``shape/alpha_dot_{k}``
    time series (Scalars); body velocity is in the body frame, as in the paper;
``drag_pattern/link_{i}`` (systems with scales)
    1 while link ``i`` slides backward (rough), 0 while forward;
``motility/{x,y,theta}`` (one-joint systems)
    the static curves :math:`A^+` (red), :math:`A^-` (black) and :math:`A^\pm = A^+ - A^-`
    (purple) over the swept range, with a point at :math:`(\alpha(t), A(\alpha(t)))` on the
    branch in use (:math:`A^+` while :math:`\dot\alpha \ge 0`). rerun's 2-D views keep a 1:1
    aspect, so each component is drawn stretched by the factor in its labels
    (``A+_x (×31.9)``: heights are 31.9 A);
``summary`` (static)
    a short text with the system, the run and the net displacement.
"""

from __future__ import annotations

import functools
import os
import re
import uuid
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from analysis.integrate import Trajectory
from analysis.motility import motility
from analysis.output.plots import check_segmented_body, world_link_segments
from finsler import se2

__all__ = ["RecordingError", "record_runs", "record_trajectory"]

_SMOOTH, _ROUGH = (31, 119, 180), (140, 86, 75)
_PLUS, _MINUS, _DIFF, _AXIS = (214, 39, 40), (20, 20, 20), (148, 103, 189), (150, 150, 150)
_COMPONENT_PATHS = ("x", "y", "theta")
_NAME = re.compile(r"[A-Za-z0-9_-]+")


class RecordingError(OSError):
    """The recording could not be written to ``path``; nothing computed was lost."""


def _check_target(path) -> Path:
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path must be a str or os.PathLike, got {type(path).__name__}")
    path = Path(path)
    if path.suffix != ".rrd":
        raise ValueError(f"path must end in .rrd (rerun's file format), got {str(path)!r}")
    if path.is_dir():
        raise RecordingError(f"cannot write the recording: {str(path)!r} is a directory")
    parent = path.parent
    if not parent.is_dir():
        raise RecordingError(
            f"cannot write the recording {str(path)!r}: directory {str(parent)!r} does not exist"
        )
    return path


def _check_trajectory(trajectory, system):
    if not isinstance(trajectory, Trajectory):
        raise TypeError(
            f"trajectory must be an analysis.integrate.Trajectory, got {type(trajectory).__name__}"
        )
    check_segmented_body(system)
    n = trajectory.t.shape[0]
    if n < 2:
        raise ValueError(f"trajectory must have at least 2 samples, got {n}")
    if trajectory.alpha.shape[-1] != system.shape_dim:
        raise ValueError(
            f"trajectory has shape dimension {trajectory.alpha.shape[-1]}, the system has "
            f"shape_dim={system.shape_dim}"
        )
    if trajectory.pattern.shape[-1] not in (0, system.n_links):
        raise ValueError(
            f"trajectory.pattern has {trajectory.pattern.shape[-1]} columns; expected one per "
            f"link ({system.n_links}) or none (reversible system)"
        )
    return trajectory


def _check_periods(periods):
    if isinstance(periods, bool) or not isinstance(periods, (int, np.integer)) or periods < 1:
        raise ValueError(f"periods must be an integer >= 1, got {periods!r}")
    return int(periods)


def _repeat(trajectory, periods):
    """``periods`` consecutive periods as one Trajectory, and the net displacement of one.

    The shape repeats; poses compose with the net displacement; each period's end sample
    opens the next.
    """
    tr = trajectory
    net = se2.compose(se2.inverse(tr.g[0]), tr.g[-1])
    starts = [tr.g[0]]
    for _ in range(periods - 1):
        starts.append(se2.compose(starts[-1], net))
    keep = [slice(0, -1)] * (periods - 1) + [slice(None)]
    span = tr.t[-1] - tr.t[0]
    local = se2.compose(se2.inverse(tr.g[0]), tr.g)

    def tile(a):
        return np.concatenate([a[k] for k in keep])

    run = Trajectory(
        t=np.concatenate([tr.t[k] + i * span for i, k in enumerate(keep)]),
        g=np.concatenate([se2.compose(g0, local[k]) for g0, k in zip(starts, keep, strict=True)]),
        alpha=tile(tr.alpha),
        alpha_dot=tile(tr.alpha_dot),
        body_velocity=tile(tr.body_velocity),
        pattern=tile(tr.pattern),
        power=tile(tr.power),
        switch_times=np.concatenate([tr.switch_times + i * span for i in range(periods)]),
    )
    return run, net


def _entity(prefix, path):
    return f"{prefix}/{path}" if prefix else path


def _blueprint(prefixes, has_motility):
    tabs = []
    for prefix in prefixes:
        e = functools.partial(_entity, prefix)
        series = [
            rrb.TimeSeriesView(origin=e("body_velocity"), name="body velocity (body frame)"),
            rrb.TimeSeriesView(origin=e("power"), name="power"),
            rrb.TimeSeriesView(origin=e("drag_pattern"), name="drag pattern (1 = rough)"),
            rrb.TimeSeriesView(origin=e("shape"), name="shape"),
        ]
        right = [rrb.Vertical(*series)]
        if has_motility:
            right.append(
                rrb.Vertical(
                    *(
                        rrb.Spatial2DView(origin=e(f"motility/{c}"), name=f"A {c}")
                        for c in _COMPONENT_PATHS
                    )
                )
            )
        world = rrb.Spatial2DView(origin=e("world"), name="swimmer (world frame)")
        tabs.append(rrb.Horizontal(world, *right, name=prefix or "run"))
    return rrb.Blueprint(rrb.Tabs(*tabs) if len(tabs) > 1 else tabs[0])


def _scalars(rec, entity, times, values):
    rec.send_columns(
        entity,
        indexes=[rr.TimeColumn("t", duration=times)],
        columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=np.float64)),
    )


def _log_motility(rec, e, system, run, n_curve):
    alpha = run.alpha[:, 0]
    grid = np.linspace(alpha.min(), alpha.max(), n_curve)
    plus, minus = motility(system, grid[:, None])
    now_plus, now_minus = motility(system, run.alpha)
    active = np.where(run.alpha_dot >= 0, now_plus, now_minus)
    span = grid[-1] - grid[0]
    for c, name in enumerate(_COMPONENT_PATHS):
        values = np.stack([plus[:, c], minus[:, c], plus[:, c] - minus[:, c]])
        peak = np.abs(values).max()
        # rerun's 2-D views keep a 1:1 aspect: stretch A to half the alpha span, say by how much.
        scale = 0.5 * span / peak if peak > 0 and span > 0 else 1.0
        rec.log(
            e(f"motility/{name}/curves"),
            rr.LineStrips2D(
                [np.c_[grid, scale * v] for v in values] + [[[grid[0], 0.0], [grid[-1], 0.0]]],
                colors=[_PLUS, _MINUS, _DIFF, _AXIS],
                labels=[f"{k}_{name} (×{scale:.4g})" for k in ("A+", "A-", "A±")] + ["0"],
            ),
            static=True,
        )
        rec.send_columns(
            e(f"motility/{name}/current"),
            indexes=[rr.TimeColumn("t", duration=run.t)],
            columns=rr.Points2D.columns(positions=np.c_[alpha, scale * active[:, c]]),
        )


def _log_run(rec, prefix, system, run, net, n_curve):
    e = functools.partial(_entity, prefix)
    n, n_links = run.t.size, system.n_links
    scaled = run.pattern.shape[-1] == n_links
    index = [rr.TimeColumn("t", duration=run.t)]
    segments = world_link_segments(system, run.alpha, run.g)  # [n, N, 2, 2]
    rough = run.pattern if scaled else np.zeros((n, n_links), dtype=bool)
    colours = np.where(rough[..., None], _ROUGH, _SMOOTH).astype(np.uint8)
    rec.send_columns(
        e("world/links"),
        indexes=index,
        columns=rr.LineStrips2D.columns(
            strips=list(segments.reshape(n * n_links, 2, 2)),
            colors=colours.reshape(n * n_links, 3),
        ).partition([n_links] * n),
    )
    rec.log(e("world/body_path"), rr.LineStrips2D([run.g[:, :2]]), static=True)
    heading = 0.2 * system.total_length
    rec.send_columns(
        e("world/body_frame"),
        indexes=index,
        columns=rr.Arrows2D.columns(
            origins=run.g[:, :2],
            vectors=heading * np.c_[np.cos(run.g[:, 2]), np.sin(run.g[:, 2])],
        ),
    )
    for c, comp in enumerate(_COMPONENT_PATHS):
        _scalars(rec, e(f"body_velocity/{comp}"), run.t, run.body_velocity[:, c])
    _scalars(rec, e("power"), run.t, run.power)
    for k in range(system.shape_dim):
        _scalars(rec, e(f"shape/alpha_{k}"), run.t, run.alpha[:, k])
        _scalars(rec, e(f"shape/alpha_dot_{k}"), run.t, run.alpha_dot[:, k])
    for i in range(n_links if scaled else 0):
        _scalars(rec, e(f"drag_pattern/link_{i}"), run.t, run.pattern[:, i])
    if system.shape_dim == 1:
        _log_motility(rec, e, system, run, n_curve)
    rec.log(
        e("summary"),
        rr.TextDocument(_summary(system, run, net), media_type="text/markdown"),
        static=True,
    )


def _summary(system, run, net):
    lines = [
        "# Gait run",
        f"- system: `{system!r}`",
        f"- samples: {run.t.size}, t from {run.t[0]:.6g} to {run.t[-1]:.6g} s",
        "- net displacement of one period (x, y, θ), body frame at its start: "
        f"({net[0]:+.6g}, {net[1]:+.6g}, {net[2]:+.6g})",
        "- body velocity components are (v_x, v_y, ω) in the body frame;",
        "  drag_pattern/link_i is 1 while link i slides backward (rough).",
    ]
    return "\n".join(lines)


def record_runs(
    runs,
    system,
    path,
    *,
    periods: int = 1,
    name: str = "gait",
    application_id: str = "finsler-locomotion",
    recording_id: str | None = None,
    n_curve: int = 201,
) -> Path:
    r"""Write several gait runs of one link chain to one rerun ``.rrd`` file.

    Each run goes under its own entity prefix (``<run>/world/links`` and so on, see the module
    docstring) and gets its own tab in the viewer. The file is written to a temporary name next
    to ``path`` and moved into place only when complete, so a failure never leaves a truncated
    recording behind.

    Parameters
    ----------
    runs : mapping of str to analysis.integrate.Trajectory
        Named runs (names are entity-path prefixes: letters, digits, ``_`` and ``-``).
        Each trajectory has times ``t`` (n,), world poses ``g`` (n, 3) of the body frame,
        ``alpha`` and ``alpha_dot`` (n, m), ``body_velocity`` (n, 3), ``pattern`` (n, N or 0)
        and ``power`` (n,), over one period.
    system : systems.LinkChain
        The system that produced them (link geometry and, for m = 1, the :math:`A^\pm` curves).
    path : str or os.PathLike
        Target file, ending in ``.rrd``; its directory must exist.
    periods : int
        Number of consecutive periods to show (the shape repeats; poses compose with the net
        displacement of one period).
    name : str
        Recording name shown in the viewer.
    application_id, recording_id : str
        rerun identifiers (a fresh recording id when omitted).
    n_curve : int
        Points on each static motility curve.

    Returns
    -------
    pathlib.Path
        The written file.

    Raises
    ------
    RecordingError
        When the file cannot be written (missing directory, no permission, disk full); the
        message names the path. The trajectories passed in are untouched.
    ValueError, TypeError
        For a path not ending in ``.rrd``, a bad run name, or a trajectory that does not fit
        the system.
    """
    target = _check_target(path)
    if not isinstance(runs, Mapping) or not runs:
        raise TypeError("runs must be a non-empty mapping of run name to Trajectory")
    for key in runs:
        if not isinstance(key, str) or (key and not _NAME.fullmatch(key)):
            raise ValueError(f"run names must match {_NAME.pattern!r}, got {key!r}")
    if "" in runs and len(runs) > 1:
        raise ValueError("the empty run name is only allowed for a single run")
    periods = _check_periods(periods)
    prepared = {k: _repeat(_check_trajectory(tr, system), periods) for k, tr in runs.items()}
    tmp = target.with_name(f".{target.name}.{uuid.uuid4().hex}.part")
    try:
        rec = rr.RecordingStream(application_id, recording_id=recording_id)
        rec.save(tmp, default_blueprint=_blueprint(list(prepared), system.shape_dim == 1))
        rec.send_recording_name(name)
        for prefix, (run, net) in prepared.items():
            _log_run(rec, prefix, system, run, net, n_curve)
        rec.flush()
        rec.disconnect()
        os.replace(tmp, target)
    except (OSError, RuntimeError) as exc:
        raise RecordingError(f"cannot write the recording {str(target)!r}: {exc}") from None
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return target


def record_trajectory(trajectory, system, path, **options) -> Path:
    """Write one gait run to a rerun ``.rrd`` file (entities without a run prefix).

    Parameters
    ----------
    trajectory : analysis.integrate.Trajectory
    system : systems.LinkChain
    path : str or os.PathLike
        Target file, ending in ``.rrd``.
    **options
        ``periods``, ``name``, ``application_id``, ``recording_id``, ``n_curve`` as in
        :func:`record_runs`.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    RecordingError
        When the file cannot be written; see :func:`record_runs`.
    """
    return record_runs({"": trajectory}, system, path, **options)
