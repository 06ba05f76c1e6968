"""Compiled stage derivatives (planner.optimize.compiled): the same doubles as CasADi's
virtual machine, compiled only when asked, cached on disk, and a plain
fallback when there is no compiler."""

import os
import shutil

import casadi as ca
import numpy as np
import pytest

from planner.optimize import compiled
from planner.optimize.compiled import compile_functions, compiling
from planner.motions.point_to_point import PointToPointProblem, swing_guess
from planner.optimize.stagewise import Stagewise

from conftest import START

needs_cc = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")


@pytest.fixture(autouse=True)
def own_cache(tmp_path, monkeypatch):
    """Each test compiles into its own cache, with no failure remembered."""
    monkeypatch.setenv(compiled.CACHE, str(tmp_path / "compiled"))
    monkeypatch.delenv(compiled.SWITCH, raising=False)
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(compiled, "_failed", None)


def program(robot, nodes=6):
    """A min-time program of the swing to (0.7, 0, -1.2) m, and its guess."""
    problem = PointToPointProblem(robot, START, [[0.7, 0.0, -1.2]])
    tr = problem.transcription.with_options(nodes_per_segment=nodes,
                                            fine_groups=("tension",))
    prog = problem.program(tr)
    problem.set_objective(prog, "min-time")
    guess, legs = swing_guess(robot, problem.plan_stops, 1, False)
    return prog, prog.guess_from(guess, legs)


def stage_values(core, rng):
    """Every stage Jacobian and Hessian of ``core`` at random inputs."""
    out = []
    for s, fj, fh in zip(core.stages, core._jac, core._hess):
        w = rng.standard_normal((s.inputs.shape[0], 7))
        weights = rng.standard_normal((s.rows.shape[0], 7))
        out.append(np.array(fj.map(7)(w)))
        out.append(np.array(fh.map(7)(w, weights)))
    return out


@needs_cc
def test_compiled_derivatives_are_the_virtual_machines_doubles(sec7):
    prog, _ = program(sec7)
    z = ca.vertcat(*[v[1] for v in prog._vars])
    plain, fast = Stagewise(z, prog._stages), Stagewise(z, prog._stages, compiled=True)
    assert fast.compiled and not plain.compiled
    assert all(f.class_name() == "External" for f in fast._jac + fast._hess)
    for a, b in zip(stage_values(plain, np.random.default_rng(3)),
                    stage_values(fast, np.random.default_rng(3))):
        assert a.shape == b.shape and a.size
        np.testing.assert_array_equal(a, b)


@needs_cc
def test_a_program_compiles_from_its_nth_solve_and_solves_the_same(sec7):
    prog, z0 = program(sec7)
    twin, _ = program(sec7)
    with compiling():
        runs = [prog.solve(z0) for _ in range(compiled.COMPILE_AFTER)]
        assert prog.compiled
    plain = [twin.solve(z0) for _ in range(compiled.COMPILE_AFTER)]
    assert not twin.compiled
    for a, b in zip(runs, plain):
        assert a.success and a.iterations == b.iterations
        np.testing.assert_array_equal(a.z, b.z)
    # a compiled program that changes compiles again on its next build
    prog.minimize(prog._objective)
    assert prog._nlp is None
    with compiling():
        prog.solve(z0)
        assert prog.compiled


@needs_cc
def test_no_compiling_outside_the_block_or_when_switched_off(sec7, monkeypatch):
    prog, z0 = program(sec7)
    for _ in range(compiled.COMPILE_AFTER + 1):
        prog.solve(z0)
    assert not prog.compiled and not compiled.wanted()
    monkeypatch.setenv(compiled.SWITCH, "0")
    other, _ = program(sec7)
    with compiling():
        assert not compiled.wanted()
        for _ in range(compiled.COMPILE_AFTER + 1):
            other.solve(z0)
    assert not other.compiled


def square():
    x = ca.SX.sym("x", 2)
    return {"sq": ca.Function("sq", [x], [x * x])}


@needs_cc
def test_a_stored_library_is_loaded_without_a_compiler(monkeypatch, tmp_path):
    first = compile_functions(square())
    assert first is not None
    libraries = list((tmp_path / "compiled").glob("*.so"))
    assert len(libraries) == 1 and not list((tmp_path / "compiled").glob(".build-*"))
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))      # no cc to be found
    again = compile_functions(square())
    assert again is not None and float(again["sq"]([3.0, 1.0])[0]) == 9.0


def cube():
    x = ca.SX.sym("x", 2)
    return {"cube": ca.Function("cube", [x], [x * x * x])}


@needs_cc
def test_the_cache_keeps_its_size_by_removing_the_libraries_used_longest_ago(
        monkeypatch, tmp_path):
    folder = tmp_path / "compiled"
    compile_functions(square())
    (first,) = folder.glob("*.so")
    monkeypatch.setattr(compiled, "CACHE_BYTES", first.stat().st_size + 1)
    os.utime(first, (1e9, 1e9))                      # used long ago
    compile_functions(cube())
    (second,) = folder.glob("*.so")
    assert second != first
    os.utime(second, (1e9, 1e9))
    assert compile_functions(cube()) is not None     # loaded from the cache: used now
    assert second.stat().st_mtime > 1e9
    again = compile_functions(square())              # compiled anew; the cube removed
    assert again is not None and float(again["sq"]([3.0, 1.0])[0]) == 9.0
    assert list(folder.glob("*.so")) == [first]


@needs_cc
def test_the_cache_removes_only_the_libraries_it_wrote(monkeypatch, tmp_path):
    folder = tmp_path / "compiled"
    folder.mkdir(mode=0o700)
    foreign = folder / "libimportant.so"
    foreign.write_bytes(b"\x7fELF user's own library" * 1000)
    os.utime(foreign, (1e9, 1e9))                    # older than anything of the cache
    named = folder / ("0" * 64 + ".so")              # our name, a marker that lies
    named.write_bytes(b"not ours")
    (folder / (named.name + compiled.MARKER)).write_text(
        f"{compiled.MARKER_TAG} {len(b'not ours')} {'0' * 64}\n")
    os.utime(named, (1e9, 1e9))
    compile_functions(square())
    (first,) = (p for p in folder.glob("*.so") if p not in (foreign, named))
    assert (folder / (first.name + compiled.MARKER)).is_file()
    monkeypatch.setattr(compiled, "CACHE_BYTES", 1)   # everything over budget
    os.utime(first, (1e9, 1e9))
    assert compile_functions(cube()) is not None
    assert foreign.read_bytes().startswith(b"\x7fELF user's") and named.read_bytes() == b"not ours"
    assert not first.exists() and not (folder / (first.name + compiled.MARKER)).exists()


@pytest.mark.parametrize("how", ["no compiler", "compiler fails", "cache unwritable",
                                 "cache writable by others"])
def test_without_a_working_compiler_the_functions_stay_as_they_are(how, monkeypatch,
                                                                    tmp_path, caplog, sec7):
    if how == "no compiler":
        monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    elif how == "compiler fails":
        monkeypatch.setenv("CC", shutil.which("false") or "false")
    elif how == "cache unwritable":
        (tmp_path / "file").write_text("")
        monkeypatch.setenv(compiled.CACHE, str(tmp_path / "file" / "compiled"))
    else:
        (tmp_path / "shared").mkdir()
        (tmp_path / "shared").chmod(0o777)
        monkeypatch.setenv(compiled.CACHE, str(tmp_path / "shared"))
    with compiling():
        assert compiled.wanted()
        assert compile_functions(square()) is None
        assert not compiled.wanted()                 # not tried again in this process
    assert "stay uncompiled" in caplog.text
    prog, z0 = program(sec7)
    z = ca.vertcat(*[v[1] for v in prog._vars])
    assert not Stagewise(z, prog._stages, compiled=True).compiled


def test_the_compiler_s_temporaries_stay_in_the_cache_s_build_folder(monkeypatch, tmp_path):
    """A compiler killed half-way (a Ctrl-C to the process group) leaves its
    temporaries where it wrote them: it runs with TMPDIR in the build
    folder, which the cache removes, never in the user's TMPDIR."""
    user = tmp_path / "user-tmp"
    user.mkdir()
    fake = tmp_path / "cc"
    fake.write_text('#!/bin/sh\necho half > "$TMPDIR/cc1half.s"\nexit 1\n')
    fake.chmod(0o755)
    monkeypatch.setenv("CC", str(fake))
    monkeypatch.setenv("TMPDIR", str(user))
    assert compile_functions(square()) is None
    assert os.listdir(user) == []
    assert not list((tmp_path / "compiled").glob(".build-*"))
