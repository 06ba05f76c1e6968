"""``planner plan ... --format FORMAT`` (issue 28): the export of ``planner
export`` written beside the CSV, by the same code (the same bytes), checked
before planning (exit 2, one line naming the key, nothing written, not even
the CSV), and put in place with the CSV or not at all (a PVT table that the
elastic gate refuses: exit 1, nothing written)."""

import hashlib
import importlib
import json
import os
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from planner.cli import main
from planner.export.export import read_csv
from planner.export import formats
from planner.export.formats import FORMATS, export_request
from planner.errors import InputError

QUICK = "problems/p2p_single_sec7.yaml"        # ~3 s to plan
solving = importlib.import_module("planner.solve")      # planner.solve is also the function


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def sha256(path) -> str:
    return "sha256:" + hashlib.sha256(Path(path).read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def solved(quick_solved):
    """The plan of QUICK, made once for the run (conftest): the planning is
    the same with any --format."""
    return quick_solved


@pytest.fixture(scope="module")
def planned_pvt(solved, tmp_path_factory):
    """``plan --format pvt --json``: the folder, the JSON."""
    folder = tmp_path_factory.mktemp("plan_pvt")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(solving, "solve", lambda prob, **kw: solved)
        res = run("plan", QUICK, "-o", folder / "p.csv", "--format", "pvt", "--json")
    assert res.exit_code == 0, res.output
    return folder, json.loads(res.stdout)


@pytest.fixture
def quick_solve(solved, monkeypatch):
    """``plan`` without planning again (plan_to_files looks solve up when called)."""
    monkeypatch.setattr(solving, "solve", lambda prob, **kw: solved)


def test_pvt_beside_the_csv_is_the_export_of_the_csv(planned_pvt, tmp_path):
    folder, data = planned_pvt
    assert sorted(os.listdir(folder)) == ["p.csv", "p.csv.json", "p.pvt.csv",
                                          "p.pvt.csv.json"]
    csv, pvt = folder / "p.csv", folder / "p.pvt.csv"
    assert data["csv"] == str(csv) and data["sidecar"] == str(csv) + ".json"
    export = data["export"]
    assert export["format"] == "pvt" and export["output"] == str(pvt)
    assert export["sidecar"] == str(pvt) + ".json" and export["simulation"]["ok"]
    assert export["points"] <= export["rows"] / 10 == len(read_csv(csv)["t"]) / 10
    # the same code path as planner export: the same table, byte for byte
    again = tmp_path / "again.pvt.csv"
    res = run("export", QUICK, csv, "--format", "pvt", "-o", again, "-q")
    assert res.exit_code == 0, res.output
    assert again.read_bytes() == pvt.read_bytes()
    # its sidecar names the CSV in place and the hash of its bytes
    side = json.loads(Path(str(pvt) + ".json").read_text())
    assert side["csv"] == str(csv) and side["csv_hash"] == sha256(csv)


def test_the_default_output_is_beside_the_csv():
    names = {name: FORMATS[name].beside("out/p2p.csv") for name in FORMATS}
    assert names == {"csv": "out/p2p.csv", "pvt": "out/p2p.pvt.csv",
                     "ros2-mcap": "out/p2p.mcap", "ros2-bag": "out/p2p_bag"}
    assert FORMATS["pvt"].beside("traj") == "traj.pvt.csv"
    assert FORMATS["ros2-mcap"].beside("a/B.CSV") == "a/B.mcap"


def test_a_bag_beside_the_csv_and_an_mcap_in_a_new_folder(quick_solve, tmp_path):
    pytest.importorskip("rosbags")
    from rosbags.highlevel import AnyReader
    csv = tmp_path / "q.csv"
    res = run("plan", QUICK, "-o", csv, "--format", "ros2-bag", "--side", "motor",
              "--topic", "/t", "--json")
    assert res.exit_code == 0, res.output
    export = json.loads(res.stdout)["export"]
    bag = tmp_path / "q_bag"
    assert export["output"] == str(bag) and export["side"] == "motor"
    assert sorted(os.listdir(bag)) == ["metadata.yaml", "q_bag.db3"]
    with AnyReader([bag]) as reader:
        (connection,) = reader.connections
        (_, _, raw), = list(reader.messages())
        msg = reader.deserialize(raw, connection.msgtype)
    assert connection.topic == "/t"
    assert len(msg.points) == len(read_csv(csv)["t"]) == export["points"]
    mcap = tmp_path / "new" / "q.mcap"
    res = run("plan", QUICK, "-o", tmp_path / "r.csv", "--format", "ros2-mcap",
              "--export-output", mcap, "-q")
    assert res.exit_code == 0, res.output
    assert mcap.is_file() and (tmp_path / "r.csv").is_file()
    assert not any(n.endswith((".tmp", ".lock")) for n in os.listdir(tmp_path))


def test_a_refused_export_writes_nothing_not_even_the_csv(quick_solve, tmp_path,
                                                          monkeypatch):
    """A table 0.1 rad loose rings the cables: the elastic gate refuses it
    (as planner export does; one fit here, not four), and the plan leaves
    no file."""
    monkeypatch.setattr(formats, "PVT_TRIES", 1)
    folder = tmp_path / "out"
    res = run("plan", QUICK, "-o", folder / "p.csv", "--plot", folder / "p.png",
              "--format", "pvt", "--tolerance", "0.1", "--json")
    assert res.exit_code == 1, res.output
    assert "does not hold on elastic cables" in res.stderr
    assert "not the CSV either" in res.stderr and res.stderr.count("\n") == 1
    data = json.loads(res.stdout)
    assert data["csv"] is None and data["plot"] is None
    assert data["export"]["output"] is None and data["export"]["fits"] == 1
    assert data["success"] is True          # the plan was fine: its export was not
    assert not folder.exists() and os.listdir(tmp_path) == []


@pytest.fixture
def artifacts(tmp_path):
    """A folder with a problem file, an earlier CSV and its sidecar, a
    symbolic link and a device-like target."""
    problem = tmp_path / "p.yaml"
    problem.write_text(Path(QUICK).read_text())
    (tmp_path / "old.csv").write_text("t\n0\n")
    (tmp_path / "old.csv.json").write_text("{}\n")
    os.symlink("old.csv", tmp_path / "link.pvt.csv")
    return tmp_path


BAD = [
    (["--format", "nope"], "--format", "is not an export format"),
    (["--format", "PVT"], "--format", "is not an export format"),
    (["--format", "pvt", "--tolerance", "0"], "--tolerance", "range"),
    (["--format", "pvt", "--tolerance", "-1"], "--tolerance", "range"),
    (["--format", "pvt", "--tolerance", "nan"], "--tolerance", "not a finite number"),
    (["--format", "pvt", "--tolerance", "inf"], "--tolerance", "not a finite number"),
    (["--format", "ros2-mcap", "--tolerance", "1e-4"], "--tolerance", "not an option"),
    (["--tolerance", "1e-4"], "--tolerance", "not an option of --format csv"),
    (["--format", "pvt", "--topic", "/x"], "--topic", "not an option"),
    (["--format", "pvt", "--frame-id", "base"], "--frame-id", "not an option"),
    (["--format", "csv", "--export-output", "x.csv"], "--export-output", "--format csv"),
    (["--format", "pvt", "--export-output", "p.yaml"], "--export-output",
     "is the problem file"),
    (["--format", "pvt", "--export-output", "new/x.csv"], "--export-output", "same file"),
    (["--format", "pvt", "--export-output", "new/x.csv.json"], "--export-output",
     "sidecar"),
    (["--format", "ros2-mcap", "--export-output", "new/x.csv.json"], "--export-output",
     "sidecar"),
    (["--format", "pvt", "--export-output", "link.pvt.csv"], "--export-output",
     "symbolic link"),
    (["--format", "pvt", "--export-output", "/dev/null"], "--export-output",
     "character device"),
    (["--format", "ros2-bag", "--export-output", "."], "--export-output", "folder"),
    (["--format", "pvt", "--export-output", "no/such/x.pvt.csv"], "--export-output",
     "does not exist"),
    (["--format", "pvt", "--export-output", "-"], "--export-output", "goes to a file"),
    (["--format", "pvt", "--force"], "--force", "cannot be combined"),
    (["--format", "ros2-bag", "--export-output", "old.csv"], "--export-output",
     "exists already"),
]


@pytest.mark.parametrize("args, key, words", BAD, ids=lambda x: " ".join(x)
                         if isinstance(x, list) else None)
def test_bad_input_is_exit_2_one_line_and_nothing_written(artifacts, args, key, words):
    before = {n: (artifacts / n).read_bytes() for n in ("p.yaml", "old.csv", "old.csv.json")}
    cwd = os.getcwd()
    os.chdir(artifacts)
    try:
        res = run("plan", "p.yaml", "-o", "new/x.csv", *args)
    finally:
        os.chdir(cwd)
    assert res.exit_code == 2, res.output
    assert res.stderr.startswith("planner: ") and res.stderr.count("\n") == 1, res.stderr
    assert key in res.stderr and words in res.stderr, res.stderr
    assert sorted(os.listdir(artifacts)) == ["link.pvt.csv", "old.csv", "old.csv.json",
                                             "p.yaml"]
    assert {n: (artifacts / n).read_bytes() for n in before} == before


@pytest.mark.parametrize("onto", ["old.csv", "old.csv.json"])
def test_an_export_onto_the_csv_written_or_its_sidecar_is_exit_2(artifacts, onto):
    """-o old.csv and the export onto it or its sidecar: the CSV and the
    sidecar that plan would write, both refused before planning."""
    res = run("plan", artifacts / "p.yaml", "-o", artifacts / "old.csv", "--format", "pvt",
              "--export-output", artifacts / onto)
    assert res.exit_code == 2 and res.stderr.count("\n") == 1, res.output
    assert "--export-output" in res.stderr
    assert (artifacts / "old.csv").read_text() == "t\n0\n"


def test_a_stdout_csv_cannot_be_exported(tmp_path):
    res = run("plan", QUICK, "-o", "-", "--format", "pvt", "--export-output",
              tmp_path / "x.pvt.csv")
    assert res.exit_code == 2 and res.stderr.count("\n") == 1, res.output
    assert "--output = '-'" in res.stderr and os.listdir(tmp_path) == []


def test_joint_names_of_the_wrong_length_are_exit_2_before_planning(tmp_path):
    text = Path(QUICK).read_text().replace(
        "    drum_radius: 0.05 ", "    joint_names: [a, b]\n    drum_radius: 0.05 ", 1)
    problem = tmp_path / "p.yaml"
    problem.write_text(text)
    res = run("plan", problem, "-o", tmp_path / "out" / "p.csv", "--format", "ros2-mcap")
    assert res.exit_code == 2 and res.stderr.count("\n") == 1, res.output
    assert "robot.winch.joint_names" in res.stderr and "at least 3" in res.stderr
    assert os.listdir(tmp_path) == ["p.yaml"]


def test_the_request_is_checked_by_the_library_too():
    request = export_request("pvt", None, {"tolerance": 1e-4, "side": "motor", "topic": None})
    assert request.options == {"tolerance": 1e-4, "side": "motor"}
    assert request.path_for("a/b.csv") == "a/b.pvt.csv"
    for bad in (0.0, -1.0, float("nan"), float("inf"), "1e-4"):
        with pytest.raises(InputError, match="--tolerance"):
            export_request("pvt", None, {"tolerance": bad})
    with pytest.raises(InputError, match="--side"):
        export_request("csv", None, {"side": "drum"}, given=["side"])
    with pytest.raises(InputError, match="--side.*drum, motor"):
        export_request("ros2-mcap", None, {"side": "left"})


@pytest.mark.parametrize("fmt", ["ros2-mcap", "ros2-bag"])
def test_a_ros2_format_without_rosbags_is_exit_2_before_planning(tmp_path, monkeypatch, fmt):
    monkeypatch.setitem(sys.modules, "rosbags", None)
    for argv in (["plan", QUICK, "-o", tmp_path / "p.csv"],
                 ["export", QUICK, tmp_path / "p.csv", "-o", tmp_path / "p.mcap"]):
        res = run(*argv, "--format", fmt)
        assert res.exit_code == 2 and res.stderr.count("\n") == 1, res.output
        assert "--format" in res.stderr and "cspr-planner[ros2]" in res.stderr
    assert os.listdir(tmp_path) == []


def test_export_never_writes_a_bag_over_a_file(artifacts):
    """planner export --format ros2-bag onto a regular file: refused naming
    --output, before the CSV is read (as plan refuses --export-output)."""
    res = run("export", artifacts / "p.yaml", artifacts / "old.csv", "--format", "ros2-bag",
              "-o", artifacts / "old.csv.json")
    assert res.exit_code == 2 and res.stderr.count("\n") == 1, res.output
    assert "it would be overwritten" in res.stderr
    (artifacts / "mine.txt").write_text("mine\n")
    res = run("export", artifacts / "p.yaml", artifacts / "old.csv", "--format", "ros2-bag",
              "-o", artifacts / "mine.txt")
    assert res.exit_code == 2 and res.stderr.count("\n") == 1, res.output
    assert "--output" in res.stderr and "exists already" in res.stderr
    assert (artifacts / "mine.txt").read_text() == "mine\n"
