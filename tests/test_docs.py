"""The docs do not rot: their code runs, their commands work, every key is documented."""

import os
import re
import shlex
import subprocess
from pathlib import Path

import pytest
from click.testing import CliRunner

from planner.files import schema
from planner.cli import main

ROOT = Path(__file__).resolve().parent.parent
DOCS = sorted((ROOT / "docs").glob("*.md")) + [ROOT / "README.md"]


def blocks(path, lang):
    return re.findall(rf"```{lang}\n(.*?)```", path.read_text(), flags=re.S)


@pytest.mark.parametrize("doc", [d for d in DOCS if blocks(d, "python")], ids=lambda d: d.name)
def test_python_blocks_run(doc, monkeypatch):
    monkeypatch.chdir(ROOT)
    namespace = {}
    for code in blocks(doc, "python"):
        exec(compile(code, str(doc), "exec"), namespace)


def commands(path):
    """Console blocks of commands (not sessions: see :func:`sessions`)."""
    return [b for b in blocks(path, "console") if not b.startswith("$ ")]


@pytest.mark.parametrize("doc", [d for d in DOCS if commands(d)], ids=lambda d: d.name)
def test_console_commands_work(doc, tmp_path, monkeypatch):
    """Every `planner ...` line of the doc's console blocks exits 0, in order."""
    monkeypatch.chdir(tmp_path)
    os.symlink(ROOT / "problems", tmp_path / "problems")
    runner = CliRunner()
    ran = 0
    for block in commands(doc):
        for line in block.splitlines():
            for command in line.split("&&"):
                command = command.strip()
                if not command.startswith("planner "):
                    continue
                target = None
                if ">" in command:
                    command, target = (x.strip() for x in command.split(">", 1))
                result = runner.invoke(main, shlex.split(command)[1:])
                assert result.exit_code == 0, (command, result.output)
                if target:
                    Path(target).write_text(result.output)
                ran += 1
    assert ran > 0


def sessions(path):
    """Console blocks written as a terminal session: ``$ command`` lines,
    each followed by what it prints; a list of (command, lines) per block."""
    out = []
    for block in blocks(path, "console"):
        if not block.startswith("$ "):
            continue
        steps = []
        for line in block.splitlines():
            if line.startswith("$ "):
                steps.append((line[2:], []))
            else:
                steps[-1][1].append(line)
        out.append(steps)
    return out


@pytest.mark.parametrize("doc", [d for d in DOCS if sessions(d)], ids=lambda d: d.name)
def test_refusals_shown_are_what_the_tool_prints(doc, tmp_path, monkeypatch):
    """Every session block (a refusal the docs promise) prints exactly what
    it shows and ends with the exit code it shows (``echo $?``), not 0.
    Other commands (``sed`` making a bad file) run in a shell and print
    nothing."""
    monkeypatch.chdir(tmp_path)
    os.symlink(ROOT / "problems", tmp_path / "problems")
    runner = CliRunner()
    for steps in sessions(doc):
        code = None
        for command, shown in steps:
            if command == "echo $?":
                assert shown == [str(code)], (command, code)
            elif command.startswith("planner "):
                res = runner.invoke(main, shlex.split(command)[1:])
                code = res.exit_code
                assert res.output.splitlines() == shown, (command, res.output)
            else:
                done = subprocess.run(command, shell=True, cwd=tmp_path, capture_output=True,
                                      text=True)
                assert done.returncode == 0 and done.stdout.splitlines() == shown, command
        assert steps[-1][0] == "echo $?" and code not in (None, 0), steps


def test_readme_gives_the_install_and_test_commands():
    text = (ROOT / "README.md").read_text()
    assert 'pip install -e ".[test]"' in text and "planner plan problems/" in text
    assert "python -m pytest -q" in text
    ci = (ROOT / ".ci" / "run").read_text()
    assert "python -m pytest -q" in ci and 'pip install --quiet -e ".[test]"' in ci


def _fields(model, seen=None):
    seen = set() if seen is None else seen
    for name, info in model.model_fields.items():
        seen.add(name)
        ann = info.annotation
        for sub in getattr(ann, "__args__", ()) + (ann,):
            if isinstance(sub, type) and issubclass(sub, schema.Spec):
                _fields(sub, seen)
            for inner in getattr(sub, "__args__", ()):
                if isinstance(inner, type) and issubclass(inner, schema.Spec):
                    _fields(inner, seen)
    return seen


def test_every_problem_file_key_is_documented():
    text = (ROOT / "docs" / "problem-files.md").read_text()
    models = [schema.RobotSpec, schema.OutputSpec, schema.UncertaintySpec,
              *schema.MOTIONS.values()]
    keys = set().union(*(_fields(m) for m in models))
    missing = sorted(k for k in keys if f"`{k}`" not in text)
    assert not missing, missing
