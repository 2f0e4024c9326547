"""Analyses of locomotor systems: connections, gaits, displacement, cost, optimal gaits, output."""

from .cost import GaitCost, gait_cost
from .gaits import AbstractGait, FourierGait, SineGait, WaypointGait
from .integrate import GaitSolution, Trajectory, net_displacement, solve_gait, trajectory
from .motility import connection_fan, even_part, motility, motility_difference, odd_part
from .prediction import Prediction, compare_prediction, motility_integral, predicted_displacement

__all__: list[str] = [
    "AbstractGait",
    "FourierGait",
    "GaitCost",
    "GaitSolution",
    "Prediction",
    "SineGait",
    "Trajectory",
    "WaypointGait",
    "compare_prediction",
    "connection_fan",
    "even_part",
    "gait_cost",
    "motility",
    "motility_difference",
    "motility_integral",
    "net_displacement",
    "odd_part",
    "predicted_displacement",
    "solve_gait",
    "trajectory",
]
