"""The built wheel: what it holds, and the getting-started commands run from
an install of it outside the repository (not the source tree)."""

import re
import shlex
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import planner

ROOT = Path(__file__).resolve().parent.parent

pytestmark = pytest.mark.slow        # a build, an install and a plan: ~15 s


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    """The wheel built from a copy of the sources (no build/ or egg-info of
    an earlier build can leak in, none is left in the repository)."""
    src = tmp_path_factory.mktemp("src")
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, src / name)
    skip = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")
    for name in ("planner", "problems"):
        shutil.copytree(ROOT / name, src / name, ignore=skip)
    out = tmp_path_factory.mktemp("dist")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                    "--no-cache-dir", "-q", "-w", str(out), str(src)],
                   check=True, capture_output=True, text=True)
    (path,) = out.glob("*.whl")
    return path


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory):
    """The folder the wheel is installed into (``pip install --target``)."""
    target = tmp_path_factory.mktemp("site")
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-cache-dir", "-q",
                    "--target", str(target), str(wheel)], check=True, capture_output=True)
    return target


def test_the_wheel_is_cspr_planner_with_license_types_examples_and_templates(wheel):
    assert wheel.name == f"cspr_planner-{planner.__version__}-py3-none-any.whl"
    names = set(zipfile.ZipFile(wheel).namelist())
    info = f"cspr_planner-{planner.__version__}.dist-info"
    meta = zipfile.ZipFile(wheel).read(f"{info}/METADATA").decode()
    assert "\nName: cspr-planner\n" in meta and f"\nVersion: {planner.__version__}\n" in meta
    assert "\nLicense-Expression: BSD-3-Clause\n" in meta
    assert f"{info}/licenses/LICENSE" in names and "planner/py.typed" in names
    for url in ("Homepage", "Source", "Issues"):
        assert f"Project-URL: {url}, https://" in meta
    assert "Requires-Dist: scipy" in meta
    examples = {f"planner/examples/{p.name}" for p in (ROOT / "problems").glob("*.yaml")}
    templates = {f"planner/templates/{p.name}" for p in (ROOT / "planner" / "templates").glob("*")}
    modules = {p.relative_to(ROOT).as_posix() for p in (ROOT / "planner").rglob("*.py")}
    assert examples and templates
    missing = (examples | templates | modules) - names
    assert not missing, sorted(missing)


def _wheel_commands():
    """The console block of getting-started's section on installing without
    the repository: its `planner` lines."""
    text = (ROOT / "docs" / "getting-started.md").read_text()
    section = text.split("## Without the repository", 1)[1].split("\n## ", 1)[0]
    (block,) = re.findall(r"```console\n(.*?)```", section, flags=re.S)
    return [line for line in block.splitlines() if line.startswith("planner ")]


def test_getting_started_runs_from_the_installed_wheel(installed, tmp_path):
    env = {"PATH": "/usr/bin:/bin", "PYTHONPATH": str(installed), "MPLBACKEND": "Agg",
           "HOME": str(tmp_path), "PYTHONNOUSERSITE": "1"}
    work = tmp_path / "work"
    work.mkdir()

    def run(args, stdout=None):
        return subprocess.run([sys.executable, "-m", "planner", *args], cwd=work, env=env,
                              stdout=stdout or subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, timeout=300)

    where = subprocess.run([sys.executable, "-c", "import planner; print(planner.__file__)"],
                           cwd=work, env=env, capture_output=True, text=True, check=True)
    assert Path(where.stdout.strip()).is_relative_to(installed)
    res = run(["--version"])
    assert res.returncode == 0 and res.stdout == (f"planner {planner.__version__} "
                                                  "(distribution cspr-planner)\n")
    script = subprocess.run([str(installed / "bin" / "planner"), "--version"], cwd=work,
                            env=env, capture_output=True, text=True)
    assert script.returncode == 0 and script.stdout == res.stdout

    commands = _wheel_commands()
    assert any(c.startswith("planner init --example") for c in commands)
    assert any(c.startswith("planner plan ") for c in commands)
    for command in commands:
        args = shlex.split(command)[1:]
        target = None
        if ">" in args:
            args, target = args[:args.index(">")], args[args.index(">") + 1]
        res = run(args)
        assert res.returncode == 0, (command, res.stderr)
        if target:
            (work / target).write_text(res.stdout)
    name = next(c.split()[3] for c in commands if c.startswith("planner init --example"))
    assert (work / f"{name}.yaml").read_text() == (ROOT / "problems" / f"{name}.yaml").read_text()
    assert (work / "out" / f"{name}.csv").stat().st_size > 0
    assert (work / "out" / f"{name}.csv.json").exists()
    assert (work / "out" / f"{name}.png").stat().st_size > 0
    # An unknown example: exit 2, one line naming the value and the examples.
    res = run(["init", "--example", "nope"])
    assert res.returncode == 2 and res.stdout == ""
    assert res.stderr.count("\n") == 1 and "'nope'" in res.stderr and name in res.stderr
