"""plan_to_files, the library side of `planner plan`: the default CSV path,
the output paths checked before planning, the winch check, MAX_ROWS, the
force rule, the files written together.  The planner is replaced by the
quick problem's plan (planned once), so that each test takes a fraction of
a second; `planner plan` itself is tested in test_cli, test_json and
test_output_paths."""

import importlib
import json
import re
from pathlib import Path

import pytest

from planner import InputError, load_problem

from planner.export import planfiles
from planner.export.export import export_csv
from planner import InfeasibleError
from planner.export.planfiles import plan_to_files
from planner.feasibility.result import Result

solving = importlib.import_module("planner.solve")      # planner.solve is also the function

ROOT = Path(__file__).resolve().parent.parent
QUICK = ROOT / "problems" / "p2p_single_sec7.yaml"


@pytest.fixture(scope="module")
def quick_result():
    return solving.solve(load_problem(QUICK), simulate=False)


@pytest.fixture
def planned(monkeypatch, quick_result, tmp_path):
    """In tmp_path, ``p.yaml`` (the quick problem without its output.csv),
    planned at once; ``calls`` counts the plans."""
    calls = []

    def solve(*args, **kwargs):
        calls.append(kwargs)
        return quick_result

    monkeypatch.setattr(solving, "solve", solve)
    monkeypatch.setattr(importlib.import_module("planner.plots"), "plot_plan",
                        lambda robot, samples, fh, **kw: fh.write(b"\x89PNG stand-in"))
    monkeypatch.chdir(tmp_path)
    text = QUICK.read_text()
    assert "  csv: out/p2p_single_sec7.csv" in text
    Path("p.yaml").write_text(text.replace("  csv: out/p2p_single_sec7.csv", ""))
    return calls


def listing(folder="."):
    return sorted(str(p.relative_to(folder)) for p in Path(folder).rglob("*"))


def test_the_default_csv_is_out_slash_the_problem_name(planned):
    files = plan_to_files("p.yaml", simulate=False)
    assert (files.csv, files.sidecar, files.plot) == ("out/p.csv", "out/p.csv.json", None)
    assert listing() == ["out", "out/p.csv", "out/p.csv.json", "p.yaml"]
    assert files.feasible and files.report.feasible and files.report.simulation is None
    assert files.result.success and planned == [{"progress": False, "simulate": False}]
    side = json.loads(Path("out/p.csv.json").read_text())
    assert side["source"] == "p.yaml" and side["feasible"] and not side["forced"]


def test_the_csv_is_what_export_csv_writes(planned, quick_result, tmp_path):
    files = plan_to_files("p.yaml", "x.csv", simulate=False)
    prob = load_problem("p.yaml")
    export_csv(prob.robot, quick_result.trajectory, "y.csv", rate=prob.output.rate,
               problem_hash=f"sha256:{prob.sha256}", source="p.yaml", simulate=False)
    assert Path(files.csv).read_bytes() == Path("y.csv").read_bytes()


def test_the_plot_and_the_files_keys_of_the_problem(planned):
    text = Path("p.yaml").read_text().replace("output:\n", "output:\n  csv: res/a.csv\n"
                                              "  plot: res/a.png\n")
    Path("q.yaml").write_text(text)
    files = plan_to_files("q.yaml", simulate=False)
    assert (files.csv, files.plot) == ("res/a.csv", "res/a.png")
    assert Path("res/a.png").read_bytes() == b"\x89PNG stand-in"
    files = plan_to_files("q.yaml", "b.csv", plot="b.png", simulate=False)
    assert (files.csv, files.plot) == ("b.csv", "b.png") and Path("b.png").is_file()


def test_bad_output_paths_are_refused_before_planning(planned):
    Path("folder").mkdir()
    for csv, plot, key in (("p.yaml", None, "--output"), ("folder", None, "--output"),
                           ("x.csv", "x.csv", "--plot"), ("x.csv", "x.csv.json", "--plot"),
                           ("a/b/x.csv", None, "--output")):
        with pytest.raises(InputError) as info:
            plan_to_files("p.yaml", csv, plot=plot, simulate=False)
        assert info.value.key == (key,), (csv, plot)
    assert planned == [] and listing() == ["folder", "p.yaml"]


def test_a_robot_without_a_winch_is_bad_input(planned):
    text = Path("p.yaml").read_text()
    winch = re.search(r"  winch:.*?\n\n", text, flags=re.S).group(0)
    Path("p.yaml").write_text(text.replace(winch, "\n"))
    with pytest.raises(InputError) as info:
        plan_to_files("p.yaml", simulate=False)
    assert info.value.key == ("robot", "winch") and info.value.file == "p.yaml"
    assert planned == [] and listing() == ["p.yaml"]


def test_a_csv_over_max_rows_is_bad_input_after_planning(planned, monkeypatch):
    monkeypatch.setattr(planfiles, "MAX_ROWS", 100)
    with pytest.raises(InputError, match="more than 1e[+]02 rows") as info:
        plan_to_files("p.yaml", simulate=False)
    assert info.value.key == ("output", "rate") and len(planned) == 1
    assert listing() == ["p.yaml"]


def test_an_infeasible_plan_is_written_only_with_force(planned, quick_result, monkeypatch):
    failed = Result(False, quick_result.trajectory, quick_result.report, "the swing is too slow",
                    quick_result.details)
    monkeypatch.setattr(solving, "solve", lambda *a, **k: failed)
    with pytest.raises(InfeasibleError, match="the swing is too slow") as info:
        plan_to_files("p.yaml", simulate=False)
    assert info.value.result is failed and info.value.gate is None
    assert listing() == ["p.yaml"]
    files = plan_to_files("p.yaml", force=True, simulate=False)
    assert files.result is failed and Path(files.csv).is_file()
    nothing = Result(False, None, None, "no motion at all", {})
    monkeypatch.setattr(solving, "solve", lambda *a, **k: nothing)
    with pytest.raises(InfeasibleError, match="no motion at all"):
        plan_to_files("p.yaml", "z.csv", force=True, simulate=False)
    assert not Path("z.csv").exists()


def test_on_solved_is_called_before_any_file_is_written(planned):
    seen = []
    files = plan_to_files("p.yaml", plot="a.png", simulate=False, progress=True,
                          on_solved=lambda result: seen.append((result.success, listing())))
    assert seen == [(True, ["p.yaml"])] and planned == [{"progress": True, "simulate": False}]
    assert Path(files.plot).is_file() and Path(files.csv).is_file()


def test_dash_writes_the_csv_to_stdout_without_a_sidecar(planned, capsys):
    files = plan_to_files("p.yaml", "-", simulate=False)
    assert (files.csv, files.sidecar) == ("-", None) and listing() == ["p.yaml"]
    assert capsys.readouterr().out.startswith("t,x,y,z,")


def test_a_failing_picture_writes_nothing(planned, monkeypatch):
    def broken(robot, samples, fh, **kw):
        raise RuntimeError("no font")

    monkeypatch.setattr(importlib.import_module("planner.plots"), "plot_plan", broken)
    with pytest.raises(InputError, match="the picture could not be drawn: RuntimeError: no font"):
        plan_to_files("p.yaml", plot="a.png", simulate=False)
    assert listing() == ["p.yaml"]
