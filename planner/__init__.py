"""planner: dynamically feasible trajectories for purely translational
cable-suspended parallel robots (Mottola, Gosselin, Carricato 2019).

The names below are imported when first used (PEP 562), so that the
``planner`` command starts at once and handles SIGINT and SIGTERM from its
first moment (:mod:`planner.__main__`), not after seconds of imports.
"""

import importlib
import sys
import types

from .version import __version__

#: The public face: name -> the module that defines it.  A problem file to a
#: plan and its files; the robot; trajectories, the verifier and the CSV;
#: the elastic simulation of a CSV; studies; the two errors.  Everything
#: else is for advanced use, from its submodule (docs/api.md).
_EXPORTS = {
    "Problem": "problem.problem", "load_problem": "problem.problem",
    "problem_from_dict": "problem.problem",
    "Result": "solve", "solve": "solve",
    "PlanFiles": "export.planfiles", "plan_to_files": "export.planfiles",
    "Limits": "robot.robot", "Robot": "robot.robot", "Winch": "robot.robot",
    "triangle_hexagon_layout": "robot.robot",
    "Sampled": "feasibility.trajectory", "Trajectory": "feasibility.trajectory",
    "read_trajectory": "feasibility.trajectory",
    "Report": "feasibility.verify", "verify": "feasibility.verify",
    "export_csv": "export.export", "read_csv": "export.export",
    "simulate_csv": "simulate.csvfile",
    "Sweep": "studies.sweep", "load_sweep": "studies.sweep",
    "InfeasibleError": "errors", "InputError": "errors",
}

__all__ = [*_EXPORTS, "__version__"]

#: Public functions named like their module (planner.solve).
_SHADOWED = {name for name, module in _EXPORTS.items() if name == module}


class _Package(types.ModuleType):
    """This package: ``planner.solve`` stays the function when its module
    is imported (the import system sets the package's attribute to the
    submodule; the module is in ``sys.modules``)."""

    def __setattr__(self, name, value):
        if name in _SHADOWED and isinstance(value, types.ModuleType):
            value = getattr(value, name)
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


def __getattr__(name):
    """A public name (imported from its module now), or a submodule."""
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    if not name.startswith("__"):
        try:
            return importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted({*globals(), *__all__})
