"""Analyses of locomotor systems: connections, gaits, displacement, cost, optimal gaits, output."""

from .conformance import CheckResult, ConformanceError, ConformanceReport, check_system
from .cost import GaitCost, gait_cost
from .gaits import AbstractGait, FourierGait, SineGait, WaypointGait
from .height import FanGrid, HeightFunctions, fan_grid, first_harmonic, height_functions
from .integrate import (
    GaitSolution,
    ReferenceRun,
    Trajectory,
    net_displacement,
    reference_displacement,
    solve_gait,
    trajectory,
)
from .local_optimizer import LocalOptimum, fit_fourier, gait_objective, local_optimize
from .motility import connection_fan, even_part, motility, motility_difference, odd_part
from .optimal import OptimalGait, optimize_gait
from .prediction import Prediction, compare_prediction, motility_integral, predicted_displacement
from .recording import RecordingError, record_runs, record_trajectory
from .serpenoid import SerpenoidGait
from .sweep import SweepError, SweepTable  # sweep() itself: analysis.sweep.sweep
from .sysplotter import export_mat, link_chain_from_sysplotter, read_connection, read_system

__all__: list[str] = [
    "AbstractGait",
    "CheckResult",
    "ConformanceError",
    "ConformanceReport",
    "FanGrid",
    "FourierGait",
    "GaitCost",
    "GaitSolution",
    "HeightFunctions",
    "LocalOptimum",
    "OptimalGait",
    "Prediction",
    "ReferenceRun",
    "RecordingError",
    "SerpenoidGait",
    "SineGait",
    "SweepError",
    "SweepTable",
    "Trajectory",
    "WaypointGait",
    "check_system",
    "compare_prediction",
    "connection_fan",
    "even_part",
    "export_mat",
    "fan_grid",
    "first_harmonic",
    "fit_fourier",
    "gait_cost",
    "gait_objective",
    "height_functions",
    "link_chain_from_sysplotter",
    "local_optimize",
    "motility",
    "motility_difference",
    "motility_integral",
    "net_displacement",
    "odd_part",
    "optimize_gait",
    "predicted_displacement",
    "reference_displacement",
    "read_connection",
    "read_system",
    "record_runs",
    "record_trajectory",
    "solve_gait",
    "trajectory",
]
