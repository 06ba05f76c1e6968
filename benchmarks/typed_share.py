"""Share of the planner's public signatures that carry type annotations.

Reads the source of ``planner/`` with :mod:`ast` (nothing is imported) and
counts, over every public function and method, the parameters and returns
that are annotated.

Rules
-----
* A module is public when no part of its path below the repository starts
  with an underscore, except ``__init__.py`` (the package itself).
  ``__main__.py`` is not library API.
* A function is public when its name has no leading underscore and it is
  defined at module level or in a public class (a class without leading
  underscore, itself at module level or in a public class).  ``__init__``
  counts too (the constructor's signature), without its return (always
  None).  Functions nested in functions are not counted.
* Each parameter counts once (positional-only, ordinary, ``*args``,
  keyword-only, ``**kwargs``) except the first parameter of a method
  (``self`` / ``cls``; none for a ``staticmethod``); it is typed when
  annotated.  The return counts once; it is typed when annotated.
* Click commands (functions decorated with ``@<group>.command(...)``,
  ``@<group>.group(...)``, ``@click.*``) are left out: click fills their
  parameters from the command line; they are not library API.  The figure
  with them is printed too.

Usage
-----
``python benchmarks/typed_share.py [--by-file] [package folder]``
"""

from __future__ import annotations

import argparse
import ast
import sys
from collections.abc import Iterator
from pathlib import Path

HERE = Path(__file__).resolve().parent
CLICK_DECORATORS = ("command", "group", "option", "argument", "pass_context",
                    "version_option", "pass_obj")


def _is_click(func: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    """Whether ``func`` is a click command (see the module docstring)."""
    for dec in func.decorator_list:
        target = dec.func if isinstance(dec, ast.Call) else dec
        if isinstance(target, ast.Attribute):
            if target.attr in CLICK_DECORATORS:
                return True
            if isinstance(target.value, ast.Name) and target.value.id == "click":
                return True
    return False


def _is_static(func: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    """Whether ``func`` is decorated with ``staticmethod``."""
    return any(isinstance(d, ast.Name) and d.id == "staticmethod" for d in func.decorator_list)


def _public(name: str) -> bool:
    """Whether a function name is public (``__init__`` included)."""
    return not name.startswith("_") or name == "__init__"


def functions(tree: ast.Module) -> Iterator[tuple[ast.FunctionDef | ast.AsyncFunctionDef, bool]]:
    """The public functions of a module, each with whether it is a method.

    Parameters
    ----------
    tree : ast.Module
        The parsed module.

    Yields
    ------
    (ast.FunctionDef or ast.AsyncFunctionDef, bool)
        A public function and whether it is defined in a class.
    """
    def walk(body: list[ast.stmt], in_class: bool) -> Iterator[tuple[ast.FunctionDef
                                                                     | ast.AsyncFunctionDef,
                                                                     bool]]:
        for node in body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and _public(node.name):
                yield node, in_class
            elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                yield from walk(node.body, True)
    yield from walk(tree.body, False)


def count(func: ast.FunctionDef | ast.AsyncFunctionDef, method: bool) -> tuple[int, int]:
    """(typed, total) over the parameters and the return of one function.

    Parameters
    ----------
    func : ast.FunctionDef or ast.AsyncFunctionDef
        The function.
    method : bool
        Whether it is defined in a class (its first parameter is then not
        counted, unless it is a staticmethod).

    Returns
    -------
    (int, int)
        The number of annotated items and the number of items.
    """
    a = func.args
    params = [*a.posonlyargs, *a.args]
    if method and not _is_static(func) and params:
        params = params[1:]
    params += [*a.kwonlyargs, *([a.vararg] if a.vararg else []),
               *([a.kwarg] if a.kwarg else [])]
    typed = sum(p.annotation is not None for p in params)
    total = len(params)
    if func.name != "__init__":
        total += 1
        typed += func.returns is not None
    return typed, total


def modules(package: Path) -> Iterator[Path]:
    """The public modules below ``package`` (see the module docstring)."""
    for path in sorted(package.rglob("*.py")):
        parts = path.relative_to(package.parent).parts
        if path.name == "__main__.py":
            continue
        if any(p.startswith("_") and p != "__init__.py" for p in parts):
            continue
        yield path


def share(package: Path) -> dict[str, dict[str, tuple[int, int]]]:
    """Typed and total items of every public module, with and without click.

    Parameters
    ----------
    package : Path
        The package folder (``planner/``).

    Returns
    -------
    dict
        ``{module path: {"api": (typed, total), "click": (typed, total)}}``,
        ``api`` without the click commands, ``click`` over them alone.
    """
    out: dict[str, dict[str, tuple[int, int]]] = {}
    for path in modules(package):
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        api, cli = [0, 0], [0, 0]
        for func, method in functions(tree):
            typed, total = count(func, method)
            bucket = cli if _is_click(func) else api
            bucket[0] += typed
            bucket[1] += total
        out[str(path.relative_to(package.parent))] = {"api": (api[0], api[1]),
                                                      "click": (cli[0], cli[1])}
    return out


def main(argv: list[str] | None = None) -> int:
    """Print the typed share of the package's public signatures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("package", nargs="?", default=str(HERE.parent / "planner"))
    parser.add_argument("--by-file", action="store_true", help="one line per module too")
    args = parser.parse_args(argv)
    table = share(Path(args.package))
    if args.by_file:
        for name, row in table.items():
            typed, total = row["api"]
            if total:
                print(f"{name:<48} {typed:5d} / {total:5d}  {100 * typed / total:5.1f} %")
    typed = sum(r["api"][0] for r in table.values())
    total = sum(r["api"][1] for r in table.values())
    ctyped = typed + sum(r["click"][0] for r in table.values())
    ctotal = total + sum(r["click"][1] for r in table.values())
    print(f"typed public parameters + returns: {typed} / {total} = {100 * typed / total:.1f} % "
          f"(click commands included: {ctyped} / {ctotal} = {100 * ctyped / ctotal:.1f} %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
