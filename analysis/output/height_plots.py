"""Figures of height functions and of cone-fan maps over a 2-D shape space (matplotlib)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure  # no pyplot: no global figure state, any backend

from analysis.height import HeightFunctions
from finsler import FanGrid

from .plots import pattern_label

__all__ = ["plot_fan_maps", "plot_height_functions"]


_COMPONENTS = ("x", "y", r"\theta")


def _image(ax, hf_axes, values, title, cmap="RdBu_r", symmetric=True):
    a1, a2 = hf_axes
    vmax = float(np.max(np.abs(values))) if symmetric else None
    kwargs = {"vmin": -vmax, "vmax": vmax} if symmetric and vmax > 0 else {}
    im = ax.pcolormesh(a1, a2, values.T, shading="auto", cmap=cmap, **kwargs)
    ax.set_xlabel(r"$\alpha_1$")
    ax.set_ylabel(r"$\alpha_2$")
    ax.set_title(title, fontsize=9)
    ax.set_aspect("equal")
    ax.figure.colorbar(im, ax=ax, shrink=0.8)


def plot_height_functions(hf: HeightFunctions, component: int = 0, title: str = ""):
    """Figure of one body component: curl :math:`dL`, total :math:`DA`, line densities.

    Panels: :math:`dL`, :math:`DA`, the direction-averaged line density, and the largest
    even part over directions.

    Parameters
    ----------
    hf : HeightFunctions
    component : int
        0 (x), 1 (y) or 2 (θ).
    title : str

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(hf, HeightFunctions):
        raise TypeError(f"hf must be HeightFunctions, got {type(hf).__name__}")
    if component not in (0, 1, 2):
        raise ValueError(f"component must be 0, 1 or 2, got {component!r}")
    c = _COMPONENTS[component]
    fig = Figure(figsize=(17, 4), layout="constrained")
    axes = fig.subplots(1, 4)
    axes_ = (hf.alpha1, hf.alpha2)
    _image(axes[0], axes_, hf.curl[..., component], rf"curl $dL_{{{c}}}$ (area density)")
    _image(axes[1], axes_, hf.total[..., component], rf"$DA_{{{c}}} = dL + [L_1, L_2]$")
    _image(
        axes[2],
        axes_,
        hf.mean_line_density[..., component],
        rf"mean line density $\bar N_{{{c}}}$",
    )
    _image(
        axes[3],
        axes_,
        np.max(hf.even[..., component], axis=-1),
        rf"$\max_\phi E_{{{c}}}(\alpha, e_\phi)$",
    )
    if title:
        fig.suptitle(title)
    return fig


def plot_fan_maps(fan: FanGrid, alpha1, alpha2, title: str = ""):
    """Maps of the fan over a 2-D grid: number of sectors, and where each pattern occurs.

    Parameters
    ----------
    fan : FanGrid
        Batch ``[n1, n2]`` on the grid ``alpha1 × alpha2``.
    alpha1, alpha2 : array_like
    title : str

    Returns
    -------
    matplotlib.figure.Figure
        First panel: sector count; then one panel per pattern with the fraction of
        shape-velocity directions that use it.
    """
    if not isinstance(fan, FanGrid):
        raise TypeError(f"fan must be a FanGrid, got {type(fan).__name__}")
    measure = fan.pattern_measure() / (2 * np.pi)
    n_asym = fan.patterns.shape[-1]
    n_pan = 1 + measure.shape[-1]
    cols = min(n_pan, 5)
    rows = -(-n_pan // cols)
    fig = Figure(figsize=(3.6 * cols, 3.2 * rows), layout="constrained")
    axes = fig.subplots(rows, cols)
    axes = np.atleast_1d(axes).ravel()
    axes_ = (np.asarray(alpha1), np.asarray(alpha2))
    _image(axes[0], axes_, fan.n_sectors, "number of sectors", cmap="viridis", symmetric=False)
    for code in range(measure.shape[-1]):
        bits = [(code >> j) & 1 for j in range(n_asym)]
        _image(
            axes[code + 1],
            axes_,
            measure[..., code],
            f"{pattern_label(np.array(bits, dtype=bool))}: fraction of directions",
            cmap="magma",
            symmetric=False,
        )
    for ax in axes[n_pan:]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title)
    return fig
