"""Analyses of locomotor systems: connections, gaits, displacement, cost, optimal gaits, output."""

from .gaits import AbstractGait, FourierGait, SineGait, WaypointGait
from .integrate import GaitSolution, Trajectory, net_displacement, solve_gait, trajectory
from .motility import connection_fan, even_part, motility, motility_difference, odd_part

__all__: list[str] = [
    "AbstractGait",
    "FourierGait",
    "GaitSolution",
    "SineGait",
    "Trajectory",
    "WaypointGait",
    "connection_fan",
    "even_part",
    "motility",
    "motility_difference",
    "net_displacement",
    "odd_part",
    "solve_gait",
    "trajectory",
]
