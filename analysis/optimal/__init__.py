"""Optimal gaits by convex relaxation, with certified gaps (docs/math.md §5–6).

:func:`optimize_gait` is the entry point; the modules are the pieces: what the problem is
(:mod:`.problem`), the exact 1-D optimum (:mod:`.interval`), the 2-D grid relaxation
(:mod:`.relaxation`), extraction of gaits from it (:mod:`.extract`), local refinement on the
exact dynamics (:mod:`.refine`) and the result (:mod:`.result`).
"""

from .extract import best_stroke, level_set_loops, resample_closed, signed_area, stroke_gait
from .interval import IntervalOptimum, best_ratio_run, max_sum_run, optimize_interval
from .optimize import DEFAULT_GRID, first_order_objective, optimize_gait
from .problem import OBJECTIVES, ShapeGrid, first_order_integrals, interval_integrands
from .refine import Refinement, exact_objective, refine_gait
from .relaxation import (
    CERTIFICATE_TOL,
    ORIENTATIONS,
    Certificate,
    DinkelbachStep,
    GridRelaxation,
    RelaxationData,
    RelaxedSolution,
    feasible_ratio,
    maximise_ratio,
    sample_relaxation_data,
    solve_orientations,
)
from .result import OptimalGait, relative_gap

__all__ = [
    "CERTIFICATE_TOL",
    "DEFAULT_GRID",
    "OBJECTIVES",
    "ORIENTATIONS",
    "Certificate",
    "DinkelbachStep",
    "GridRelaxation",
    "IntervalOptimum",
    "OptimalGait",
    "RelaxationData",
    "RelaxedSolution",
    "Refinement",
    "ShapeGrid",
    "best_ratio_run",
    "best_stroke",
    "exact_objective",
    "feasible_ratio",
    "first_order_integrals",
    "first_order_objective",
    "interval_integrands",
    "level_set_loops",
    "max_sum_run",
    "maximise_ratio",
    "optimize_gait",
    "optimize_interval",
    "refine_gait",
    "relative_gap",
    "resample_closed",
    "sample_relaxation_data",
    "signed_area",
    "solve_orientations",
    "stroke_gait",
]
