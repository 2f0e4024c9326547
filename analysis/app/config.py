r"""Systems and gaits from preset names or small TOML/JSON files, validated with clear messages.

A file holds a ``[system]`` table and optionally a ``[gait]`` table::

    # swimmer.toml
    [system]
    link_lengths = [0.5, 0.5]       # tail first
    frame = "com-mean"              # or "centered", "tail", "head", or a 0-based link index
    drag = { forward = 1.0, backward = 4.0, lateral = 2.0 }   # ScaledDrag
    # drag = { longitudinal = 1.0, lateral = 2.0 }            # ViscousDrag
    # drag = { forward = 0.11, backward = 0.14, lateral = 0.2, law = "associated" }  # CoulombDrag

    [gait]
    type = "sine"                   # "sine", "fourier" or "waypoint"
    amplitude = 1.0                 # per joint: a number or a list
    phase = 0.0
    period = 6.283185307179586

A system may instead name a preset (``preset = "scaled_two_link"``, optionally with
``frame``) or use sysplotter's names (``linklengths``, ``length``, ``drag_coefficient``,
``drag_ratio``, ``drag_bw_ratio``, ``baseframe`` with 1-based link numbers; see
:func:`analysis.sysplotter.link_chain_from_sysplotter`). JSON files have the same structure.
Every error is a :class:`ConfigError` (a ``ValueError``) that names the file and the key.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Mapping
from pathlib import Path

from analysis.gaits import FourierGait, SineGait, WaypointGait
from analysis.sysplotter import link_chain_from_sysplotter
from systems import CoulombDrag, LinkChain, ScaledDrag, ViscousDrag
from systems.presets import PRESETS

from .errors import ConfigError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on 3.10 only
    import tomli as tomllib

__all__ = [
    "GAIT_TYPES",
    "SYSTEM_PRESETS",
    "ConfigError",
    "gait_from_spec",
    "load_config",
    "system_from_spec",
]

SYSTEM_PRESETS = PRESETS
GAIT_TYPES = {"sine": SineGait, "fourier": FourierGait, "waypoint": WaypointGait}
_GAIT_KEYS = {
    "sine": {"amplitude", "offset", "period", "phase"},
    "fourier": {"offset", "cos", "sin", "period"},
    "waypoint": {"points", "period", "times"},
}
_NATIVE_KEYS = {"link_lengths", "drag", "frame"}
_SYSPLOTTER_KEYS = {
    "linklengths",
    "length",
    "drag_coefficient",
    "drag_ratio",
    "drag_bw_ratio",
    "baseframe",
}
_DRAG_KEYS = {"scaled": {"forward", "backward", "lateral"}, "viscous": {"longitudinal", "lateral"}}


def load_config(path) -> dict:
    """Read a ``.toml`` or ``.json`` file into a dict (``ConfigError`` if unreadable)."""
    path = Path(path)
    if path.suffix not in (".toml", ".json"):
        raise ConfigError(f"{path}: configuration files must end in .toml or .json")
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror or exc})") from None
    try:
        data = tomllib.loads(text) if path.suffix == ".toml" else json.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        raise ConfigError(f"{path}: not valid {path.suffix[1:].upper()} ({exc})") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: the top level must be a table/object")
    return data


def _check_keys(table, allowed, where):
    if not isinstance(table, Mapping):
        raise ConfigError(f"{where} must be a table, got {type(table).__name__}")
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {unknown}; allowed: {sorted(allowed)}")


def _build(factory, kwargs, where):
    """Call ``factory(**kwargs)`` and prefix any ValueError/TypeError with ``where``."""
    try:
        return factory(**kwargs)
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _preset(name, where, frame=None):
    if name not in SYSTEM_PRESETS:
        raise ConfigError(
            f"{where}: unknown system preset {name!r}; presets are {sorted(SYSTEM_PRESETS)} "
            f"(or give a .toml/.json file)"
        )
    return _build(SYSTEM_PRESETS[name], {} if frame is None else {"frame": frame}, where)


def _drag(spec, where):
    if isinstance(spec, list):
        return tuple(_drag(d, f"{where}[{i}]") for i, d in enumerate(spec))
    _check_keys(spec, _DRAG_KEYS["scaled"] | _DRAG_KEYS["viscous"] | {"law"}, where)
    if "law" in spec:  # dry friction: CoulombDrag (docs/friction.md)
        _check_keys(spec, _DRAG_KEYS["scaled"] | {"law"}, f"{where} (dry friction)")
        return _build(CoulombDrag, dict(spec), where)
    if "longitudinal" in spec:
        _check_keys(spec, _DRAG_KEYS["viscous"], f"{where} (viscous drag)")
        return _build(ViscousDrag, dict(spec), where)
    return _build(ScaledDrag, dict(spec), where)


def system_from_spec(spec, where="system"):
    """A locomotor from a preset name, a file path, or a mapping (see module docstring).

    Parameters
    ----------
    spec : str, Path or mapping
        A preset name, a ``.toml``/``.json`` file with a ``[system]`` table, or the table.
    where : str
        Label used in error messages.

    Returns
    -------
    LinkChain
    """
    if isinstance(spec, (str, Path)) and Path(spec).suffix in (".toml", ".json"):
        data = load_config(spec)
        if "system" not in data:
            raise ConfigError(f"{spec}: no [system] table")
        return system_from_spec(data["system"], f"{spec}: system")
    if isinstance(spec, str):
        return _preset(spec, where)
    _check_keys(spec, {"preset"} | _NATIVE_KEYS | _SYSPLOTTER_KEYS, where)
    keys = set(spec)
    if "preset" in keys:
        _check_keys(spec, {"preset", "frame"}, f"{where} (preset)")
        return _preset(spec["preset"], where, spec.get("frame"))
    if keys & _SYSPLOTTER_KEYS:
        if keys & _NATIVE_KEYS:
            raise ConfigError(
                f"{where}: mixes sysplotter names {sorted(keys & _SYSPLOTTER_KEYS)} with "
                f"{sorted(keys & _NATIVE_KEYS)}; use one naming scheme"
            )
        if "linklengths" not in keys:
            raise ConfigError(f"{where}: sysplotter-style systems need linklengths")
        return _build(link_chain_from_sysplotter, dict(spec), where)
    if "link_lengths" not in keys:
        raise ConfigError(
            f"{where}: give preset, link_lengths (with drag, frame) or sysplotter's linklengths"
        )
    kwargs = {"link_lengths": spec["link_lengths"], "frame": spec.get("frame", "com-mean")}
    if "drag" in spec:
        kwargs["drag"] = _drag(spec["drag"], f"{where}.drag")
    return _build(LinkChain, kwargs, where)


def gait_from_spec(spec, dim=None, where="gait"):
    """A gait from a mapping with ``type`` (default ``"sine"``) and its parameters.

    Parameters
    ----------
    spec : mapping
    dim : int, optional
        Required shape dimension (the system's ``shape_dim``); scalars of a sine gait are
        broadcast to it.
    where : str
        Label used in error messages.
    """
    _check_keys(spec, {"type"} | set().union(*_GAIT_KEYS.values()), where)
    kind = spec.get("type", "sine")
    if kind not in GAIT_TYPES:
        raise ConfigError(f"{where}.type must be one of {sorted(GAIT_TYPES)}, got {kind!r}")
    params = {k: v for k, v in spec.items() if k != "type"}
    _check_keys(params, _GAIT_KEYS[kind], f"{where} ({kind})")
    if kind == "sine":
        params.setdefault("amplitude", 1.0)
        if dim is not None:
            for key in ("amplitude", "offset", "phase"):
                if isinstance(params.get(key), (int, float)) and not isinstance(params[key], bool):
                    params[key] = [float(params[key])] * dim
    gait = _build(GAIT_TYPES[kind], params, where)
    if dim is not None and gait.dim != dim:
        raise ConfigError(f"{where}: the gait has {gait.dim} joint(s), the system has {dim}")
    return gait
