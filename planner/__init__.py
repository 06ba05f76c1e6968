"""planner: dynamically feasible trajectories for purely translational
cable-suspended parallel robots (Mottola, Gosselin, Carricato 2019)."""

from .errors import InputError
from .export import InfeasibleError, export_csv, forward_kinematics, read_csv
from .problem import Problem, load_problem
from .robot import Limits, Robot, Winch, triangle_hexagon_layout
from .solve import Result, solve
from .sweep import Sweep, load_sweep
from .trajectory import Sampled, Samples, Trajectory, read_trajectory
from .verify import ConstraintResult, Report, verify

__version__ = "0.1.0"

__all__ = ["InputError", "InfeasibleError", "export_csv", "forward_kinematics", "read_csv",
           "Problem", "load_problem", "Result", "solve", "Limits", "Robot", "Winch", "triangle_hexagon_layout",
           "Sampled", "Samples", "Trajectory", "read_trajectory", "Sweep", "load_sweep",
           "ConstraintResult", "Report", "verify", "__version__"]
