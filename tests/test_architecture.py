"""docs/architecture.md's layers against the code: every module is in one
layer, its top-of-file imports come from its own layer or below, and the
package's import graph (every import, at the top of a file or inside a
function) has no cycle."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PKG = ROOT / "planner"
DOC = ROOT / "docs" / "architecture.md"


def module_name(path: Path) -> str:
    """``planner/motions/warmstart.py`` -> ``motions.warmstart``; a package's
    ``__init__.py`` is the package (``planner/plots/__init__.py`` -> ``plots``,
    the top one ``""``)."""
    parts = list(path.relative_to(PKG).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layers() -> dict:
    """Module name (``motions.warmstart``) -> layer index, from the doc's table."""
    out = {}
    rows = [line for line in DOC.read_text().splitlines() if line.startswith("| ")]
    for k, line in enumerate(rows[1:]):                     # below the header
        for name in re.findall(r"`([\w/]+\.py)`", line.split("|")[2]):
            out[module_name(PKG / name)] = k
    return out


def modules() -> dict:
    """Module name -> its file, for every module of the package but its top."""
    return {module_name(f): f for f in PKG.rglob("*.py") if f != PKG / "__init__.py"}


def imported(name: str, path: Path, nodes) -> set:
    """The package's modules that the ``from . import`` statements among
    ``nodes`` of module ``name`` (file ``path``) import."""
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    package = [p for p in package if p]
    found = set()
    for node in nodes:
        if isinstance(node, ast.ImportFrom) and node.level:
            base = package[:len(package) - node.level + 1]
            base = ".".join(base + ([node.module] if node.module else []))
            if node.module:
                found.add(base)
            # a submodule named among the imported names (from ..files import schema)
            found.update(sub for sub in (".".join(filter(None, [base, a.name]))
                                         for a in node.names) if _is_module(sub)
                         or not node.module)
    return found


def _is_module(name: str) -> bool:
    """Whether ``name`` (``files.schema``) is a module or package of planner."""
    path = PKG.joinpath(*name.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def top_imports(name: str, path: Path) -> set:
    """The package's modules that ``name`` imports at the top of its file."""
    return imported(name, path, ast.parse(path.read_text()).body)


def all_imports(name: str, path: Path) -> set:
    """Every package module that ``name`` imports, anywhere in its file but
    under ``if TYPE_CHECKING:``."""
    tree = ast.parse(path.read_text())
    hidden = {id(n) for node in ast.walk(tree) if isinstance(node, ast.If)
              and "TYPE_CHECKING" in ast.unparse(node.test) for n in ast.walk(node)}
    return imported(name, path, [n for n in ast.walk(tree) if id(n) not in hidden])


def graph(imports=all_imports) -> dict:
    """Module -> the package modules it imports, by ``imports(name, path)``
    (:func:`all_imports`, or :func:`top_imports`); a name that is an
    attribute of a package, such as ``from . import __version__``, is the
    package."""
    files = dict(modules(), **{"": PKG / "__init__.py"})
    edges = {}
    for name, path in files.items():
        deps = set()
        for dep in imports(name, path):
            while dep not in files:
                dep = dep.rpartition(".")[0]
            if dep != name:
                deps.add(dep)
        edges[name] = deps
    return edges


def cycles(edges: dict) -> list:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def test_every_module_is_in_a_layer():
    assert set(modules()) == set(layers())


def test_imports_go_down_the_layers():
    layer = layers()
    up = [f"{name} -> {dep}" for name, path in modules().items()
          for dep in top_imports(name, path) if dep in layer and layer[dep] > layer[name]]
    assert not up


def test_cycles_are_found():
    """The cycle finder on a graph with a known cycle and a tail."""
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_the_graph_sees_every_kind_of_import():
    top = graph(top_imports)
    assert "feasibility.verify" in top["motions.periodic"]
    assert "files.schema" in top["robot.robot"]             # from ..files import schema
    assert "optimize.transcription.rows" in top["optimize.transcription.program"]  # a sibling
    assert "optimize.transcription.options" not in graph()["optimize.transcription.program"]
    assert "motions.point_to_point" in top and "feasibility.constraints" in top
    assert "solve" in graph()["export.planfiles"] and "solve" not in top["export.planfiles"]


def test_package_has_no_import_cycle():
    assert cycles(graph(top_imports)) == []
    assert cycles(graph()) == []


def test_at_most_twelve_modules_sit_directly_in_the_package():
    """The rest live in the folders of docs/architecture.md, one a layer."""
    top = sorted(f.name for f in PKG.glob("*.py"))
    assert len(top) <= 12, top


#: The size limits of issue 26: lines of a module, lines of a function or
#: method (``end_lineno - lineno + 1``, its docstring included).
MAX_MODULE_LINES, MAX_FUNCTION_LINES = 500, 60


def test_no_module_over_500_lines_and_no_function_over_60():
    long = []
    for path in sorted(PKG.rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        name = str(path.relative_to(ROOT))
        if len(text.splitlines()) > MAX_MODULE_LINES:
            long.append(f"{name}: {len(text.splitlines())} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                size = node.end_lineno - node.lineno + 1
                if size > MAX_FUNCTION_LINES:
                    long.append(f"{name}:{node.lineno} {node.name}: {size} lines")
    assert not long, long
