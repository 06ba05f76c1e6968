"""docs/architecture.md's layers against the code: every module is in one
layer, and its top-of-file imports come from its own layer or below."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "architecture.md"


def layers() -> dict:
    """Module name (``motions.seed``) -> layer index, from the doc's table."""
    out = {}
    rows = [line for line in DOC.read_text().splitlines() if line.startswith("| ")]
    for k, line in enumerate(rows[1:]):                     # below the header
        cells = line.split("|")
        for name in re.findall(r"`([\w/]+)\.py`", cells[2]):
            out[name.replace("/", ".")] = k
    return out


def modules() -> dict:
    """Module name -> its file, for every module of the package."""
    pkg = ROOT / "planner"
    return {str(f.relative_to(pkg).with_suffix("")).replace("/", "."): f
            for f in pkg.rglob("*.py") if f.name != "__init__.py"}


def top_imports(name: str, path: Path) -> set:
    """The package's modules that ``name`` imports at the top of its file."""
    found = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.ImportFrom) and node.level:
            parts = name.split(".")[:len(name.split(".")) - node.level]
            base = ".".join(parts + ([node.module] if node.module else []))
            found.update([base] if node.module else
                         [".".join(filter(None, [base, a.name])) for a in node.names])
    return found


def test_every_module_is_in_a_layer():
    assert set(modules()) == set(layers())


def test_imports_go_down_the_layers():
    layer = layers()
    up = [f"{name} -> {dep}" for name, path in modules().items()
          for dep in top_imports(name, path) if dep in layer and layer[dep] > layer[name]]
    assert not up
