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

#: Public name -> the module that defines it.
_EXPORTS = {
    "InputError": "errors",
    "InfeasibleError": "export", "export_csv": "export", "forward_kinematics": "export",
    "read_csv": "export",
    "PlanFiles": "planfiles", "plan_to_files": "planfiles",
    "Problem": "problem", "load_problem": "problem",
    "Limits": "robot", "Robot": "robot", "Winch": "robot",
    "triangle_hexagon_layout": "robot",
    "Result": "solve", "solve": "solve",
    "Sweep": "sweep", "load_sweep": "sweep",
    "Sampled": "trajectory", "Samples": "trajectory", "Trajectory": "trajectory",
    "read_trajectory": "trajectory",
    "ConstraintResult": "verify", "Report": "verify", "verify": "verify",
}

__all__ = [*_EXPORTS, "__version__"]

#: Public functions named like their module (planner.solve, planner.verify).
_SHADOWED = {name for name, module in _EXPORTS.items() if name == module}


class _Package(types.ModuleType):
    """This package: ``planner.solve`` and ``planner.verify`` stay the
    functions when their modules are imported (the import system sets the
    package's attribute to the submodule; the module is in ``sys.modules``)."""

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
