"""planner init --list / --example: the example problem files that ship in
the package, one copy of each (the problems/ folder)."""

from pathlib import Path

from click.testing import CliRunner

from planner.cli import main
from planner.problem.shipped import example_names, example_summary

ROOT = Path(__file__).resolve().parent.parent
STEMS = sorted(p.stem for p in (ROOT / "problems").glob("*.yaml"))


def run(*args):
    return CliRunner().invoke(main, list(args))


def test_list_names_every_example_with_its_first_sentence():
    res = run("init", "--list")
    assert res.exit_code == 0 and example_names() == STEMS
    lines = res.stdout.splitlines()
    assert [line.split()[0] for line in lines] == STEMS
    assert dict(line.split(None, 1) for line in lines)["p2p_tour_sec7"] == "A pick-and-place tour"
    assert len({line.index(line.split()[1]) for line in lines}) == 1      # one column
    assert example_summary("circle_sec7_in_band") == "The circle of circle_sec7.yaml at 2.6 rad/s"


def test_example_prints_the_file_itself():
    for stem in STEMS:
        for name in (stem, stem + ".yaml"):
            res = run("init", "--example", name)
            assert res.exit_code == 0
            assert res.stdout == (ROOT / "problems" / f"{stem}.yaml").read_text()


def test_unknown_example_and_mixed_options_are_one_line_exit_2():
    res = run("init", "--example", "circle")
    assert res.exit_code == 2 and res.stdout == ""
    assert res.stderr == ("planner: --example = 'circle': is not an example; the examples: "
                          + ", ".join(STEMS) + "\n")
    res = run("init", "--example", "circle_sec7", "--layout", "general")
    assert res.exit_code == 2 and res.stderr.count("\n") == 1 and "--layout" in res.stderr
    res = run("init", "--list", "--example", "circle_sec7")
    assert res.exit_code == 2 and res.stderr.count("\n") == 1 and "--example" in res.stderr
    # The default layout given explicitly is still an option given.
    res = run("init", "--example", "circle_sec7", "--motion", "periodic")
    assert res.exit_code == 2 and "--motion" in res.stderr
