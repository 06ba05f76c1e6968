"""Hostile problem files (issue 13): every one is refused with exit 2 and one
line naming the file, the line, the key and the value; never a traceback.

Each case runs through ``planner validate`` (click's CliRunner) and through
:func:`planner.load_problem`; a property test mutates the example problems
(random bytes and characters, deleted lines, values replaced by random
scalars, lists, mappings, deep nesting and huge numbers) and checks the
contract of ``validate`` on all of them.
"""

import contextlib
import math
import re
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planner import InputError, load_problem

from planner.files import bounds
from planner.cli import main
from planner.problem.problem import work_estimate

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = sorted((ROOT / "problems").glob("*.yaml"))
CIRCLE = (ROOT / "problems" / "circle_sec7.yaml").read_text()
P2P = (ROOT / "problems" / "p2p_single_sec7.yaml").read_text()
PATH = (ROOT / "problems" / "path_two_turns_sec7.yaml").read_text()
EIGHT = (ROOT / "problems" / "figure_eight_sec7.yaml").read_text()


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def edit(old, new, text=CIRCLE, count=1):
    """``text`` with ``old`` replaced by ``new`` (``old`` must be there)."""
    assert old in text, old
    return text.replace(old, new, count)


def deep(n, open_="[", close="]", inner=""):
    return open_ * n + inner + close * n


def with_elasticity(text, entry):
    return edit("    max_jerk: 2000000.0        # rad/s^3 at the motor",
                f"    max_jerk: 2000000.0\n  elasticity: {entry}", text)


def targets(n, text=P2P):
    points = "".join(f"    - {'[0.7, 0.0, -1.2]' if i % 2 == 0 else '[0.0, 0.0, -1.2]'}\n"
                     for i in range(n))
    return re.sub(r"  targets: \[\[0\.7, 0\.0, -1\.2\]\].*\n", "  targets:\n" + points, text)


def waypoints(n, stops=(), text=PATH):
    pts = [[round(0.1 * math.cos(2 * math.pi * k / n), 6),
            round(0.1 * math.sin(2 * math.pi * k / n), 6), -1.2] for k in range(n)]
    text = re.sub(r"  waypoints: .*\n", f"  waypoints: {pts}\n", text)
    return re.sub(r"  stops: .*\n", f"  stops: {list(stops)}\n", text)


def alias_bomb():
    lines = ['  a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]']
    for i in range(1, 7):
        lines.append(f"  a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    return edit("  cycles: 3", "\n".join(lines) + "\n  cycles: 3")


#: (id, file text or bytes, key as printed, line or None, words in the message).
CASES = [
    # --- unprintable characters anywhere, comments included
    ("nul", edit("mass: 2.0", "mass: 2.0\x00"), "robot.mass", 9, r"\x00 (NUL)"),
    ("bel-in-comment", edit("# kg, platform mass", "# kg\x07 platform mass"),
     "robot.mass", 9, r"\x07 (BEL)"),
    ("esc", edit("cycles: 3", "cycles: 3\x1b"), "motion.cycles", 44, r"\x1b (ESC)"),
    ("del", edit("cycles: 3", "cycles: 3\x7f"), "motion.cycles", 44, r"\x7f (DEL)"),
    ("u+fffe", edit("cycles: 3", "cycles: 3  # \ufffe"), "motion.cycles", 44, r"\ufffe"),
    ("c1-control", edit("cycles: 3", "cycles: 3  # \x9b"), "motion.cycles", 44, r"\x9b"),
    ("nel", edit("cycles: 3", "cycles: 3  # \x85"), "motion.cycles", 44, r"\x85 (NEL)"),
    ("zero-width-space", edit("cycles: 3", "cycles: 3\u200b"), "motion.cycles", 44,
     r"\u200b (ZERO WIDTH SPACE)"),
    ("line-separator", edit("# The experiment", "# The\u2028experiment"), "", 1, r"\u2028"),
    ("comment-line", edit("motion:\n", "motion:\n  # \x01\n"), "", 36, r"\x01"),
    ("tab-before-a-comment", edit("cycles: 3", "cycles: 3\t# three"), "", 44,
     "YAML syntax error at column 12"),
    ("not-utf8", edit("mass: 2.0", "mass: 2.0 # \udcff").encode("utf-8", "surrogateescape"),
     "", 9, "byte 0xff is not UTF-8"),
    ("too-large", CIRCLE + ("# " + "x" * 78 + "\n") * 14000, "", None, "larger than 1024 kB"),
    # --- tags
    ("float-abc", edit("mass: 2.0", "mass: !!float 'abc'"), "robot.mass = 'abc'", 9,
     "!!float cannot read"),
    ("int-x", edit("cycles: 3", "cycles: !!int 'x'"), "motion.cycles = 'x'", 44,
     "!!int cannot read"),
    ("bool-maybe", edit("cycles: 3", "cycles: !!bool 'maybe'"), "motion.cycles", 44,
     "!!bool cannot read"),
    ("timestamp", edit("mass: 2.0", "mass: !!timestamp 'x'"), "robot.mass", 9,
     "!!timestamp is not taken"),
    ("seq-on-mapping", edit("transition: {", "transition: !!seq {"), "motion.transition", 45,
     "!!seq marks a list, but the value is a mapping"),
    ("map-on-list", edit("center: [", "center: !!map ["), "motion.center", 40,
     "!!map marks a mapping, but the value is a list"),
    ("str-on-mapping", edit("transition: {", "transition: !!str {"), "motion.transition", 45,
     "marks a single value, but the value is a mapping"),
    ("python-object", edit("mass: 2.0", "mass: !!python/object:os.system 2"), "robot.mass", 9,
     "!!python/object:os.system is not taken"),
    ("python-object-on-mapping",
     edit("transition: {", "transition: !!python/object/apply:os.system {"),
     "motion.transition", 45, "is not taken"),
    ("unknown-tag", edit("mass: 2.0", "mass: !foo 2"), "robot.mass", 9, "!foo is not taken"),
    ("set", edit("mass: 2.0", "mass: !!set {a, b}"), "robot.mass", 9, "!!set is not taken"),
    ("binary", edit("mass: 2.0", "mass: !!binary 'AAAA'"), "robot.mass", 9,
     "!!binary is not taken"),
    # --- sizes of the document
    ("int-5000-digits", edit("cycles: 3", "cycles: " + "9" * 5000), "motion.cycles", 44,
     "5000 digits is too long"),
    ("int-400-digits-for-a-number", edit("mass: 2.0", "mass: " + "9" * 400), "robot.mass", 9,
     "too large"),
    ("deep-list", edit("cycles: 3", "cycles: " + deep(5000)), "motion.cycles[0][0][0][0]", 44,
     "nest more than 64 levels"),
    ("deep-mapping", edit("cycles: 3", "cycles: " + deep(3000, "{a: ", "}", "1")),
     "motion.cycles.a.a.a.a", 44, "nest more than 64 levels"),
    ("deep-block", edit("cycles: 3", "cycles:\n" + "".join(
        " " * (4 + 2 * i) + "- \n" for i in range(100))), "motion.cycles", None,
     "nest more than 64 levels"),
    ("deep-through-aliases", edit("cycles: 3", "c: &d " + deep(40) + "\n  nodes: "
                                  + deep(40, inner="*d")), "motion.nodes", 45,
     "through aliases"),
    ("alias-bomb", alias_bomb(), "motion", None, "more than 100000 values"),
    ("recursive-alias", edit("cycles: 3", "cycles: &r [*r]"), "motion.cycles", 44,
     "recursive alias"),
    # --- a list or mapping where one value is due
    ("type-list", edit("type: periodic", "type: [periodic]"), "motion.type = ['periodic']", 38,
     "not a list"),
    ("type-mapping", edit("type: periodic", "type: {periodic: 1}"), "motion.type", 38,
     "not a mapping"),
    ("type-number", edit("type: periodic", "type: 3"), "motion.type = 3", 38,
     "must be one of periodic, point-to-point, path"),
    ("type-misspelt", edit("type: periodic", "type: periodc"), "motion.type", 38,
     "did you mean `periodic`?"),
    ("shape-list", edit("shape: ellipse", "shape: [ellipse]"), "motion.shape", 39, "not a list"),
    ("mass-list", edit("mass: 2.0", "mass: [2.0]"), "robot.mass = [2.0]", 9,
     "valid number (one value), not a list"),
    ("mass-mapping", edit("mass: 2.0", "mass: {kg: 2.0}"), "robot.mass", 9, "not a mapping"),
    ("frequency-list", edit("frequency: natural", "frequency: [natural]"), "motion.frequency",
     43, "not a list"),
    # --- keys
    ("key-with-newline", edit("cycles: 3", '"cyc\\nles": 3'), r"motion.'cyc\nles'", 44,
     "unknown key"),
    ("key-with-esc", edit("cycles: 3", '"cyc\\x1bles": 3'), r"motion.'cyc\x1bles'", 44,
     "unknown key"),
    ("value-with-newline", edit("shape: ellipse", 'shape: "ell\\nipse"'),
     r"motion.shape = 'ell\nipse'", 39, "Input should be"),
    ("misspelt-and-missing", edit("mass: 2.0", "mas: 2.0"), "robot.mas", 9,
     "unknown key `mas` (did you mean `mass`?); and the required key `robot.mass` is missing"),
    ("misspelt-top-key", edit("motion:", "moton:"), "moton", 35,
     "unknown key `moton` (did you mean `motion`?); and the required key `motion` is missing"),
    ("misspelt-optional", edit("cycles: 3", "cycels: 3"), "motion.cycels", 44,
     "did you mean `cycles`?"),
    ("integer-key", edit("cycles: 3", "3: 3"), "motion.3", 44, "unknown key `3`"),
    ("null-key", edit("cycles: 3", "~: 3"), "motion.~", 44, "unknown key"),
    ("duplicate-key", edit("cycles: 3", "cycles: 3\n  cycles: 4"), "motion.cycles", 45,
     "duplicate key"),
    ("mapping-key", edit("cycles: 3", "? [a, b]\n  : 3"), "motion", 44, "plain names"),
    # --- huge and tiny numbers blame their key
    ("mass-1e308", edit("mass: 2.0", "mass: 1e308"), "robot.mass = 1e+308", 9,
     "less than or equal to 10000"),
    ("mass-tiny", edit("mass: 2.0", "mass: 1e-300"), "robot.mass", 9, "at least 0.001 kg"),
    ("gravity-1e308", edit("gravity: 9.81", "gravity: 1e308"), "robot.gravity", 10,
     "less than or equal to 1000"),
    ("gravity-tiny", edit("gravity: 9.81", "gravity: 1e-300"), "robot.gravity", 10,
     "at least 0.1"),
    ("frame-side-1e308", edit("frame_side: 1.6", "frame_side: 1e308"),
     "robot.layout.frame_side", 17, "less than or equal to 1000"),
    ("tension-1e308", edit("tension: [1.0, 150.0]", "tension: [1.0, 1e308]"),
     "robot.limits.tension[1]", 21, "less than or equal to 1000000000"),
    ("drum-1e308", edit("drum_radius: 0.05", "drum_radius: 1e308"), "robot.winch.drum_radius",
     27, "less than or equal to 1000"),
    ("drum-tiny", edit("drum_radius: 0.05", "drum_radius: 1e-300"), "robot.winch.drum_radius",
     27, "at least 0.0001 m"),
    ("gear-1e308", edit("gear_ratio: 10.0", "gear_ratio: 1e308"), "robot.winch.gear_ratio", 29,
     "less than or equal to 1000000"),
    ("jerk-1e308", edit("max_jerk: 2000000.0", "max_jerk: 1e308"), "robot.winch.max_jerk", 32,
     "less than or equal to 1000000000000"),
    ("center-1e308", edit("center: [0.0, 0.0, -1.2]", "center: [1e308, 0.0, -1.2]"),
     "motion.center[0] = 1e+308", 40, "less than or equal to 1000"),
    ("u-1e308", edit("u: [0.6, 0.0, 0.0]", "u: [1e308, 0.0, 0.0]"), "motion.u[0]", 41,
     "less than or equal to 1000"),
    ("frequency-1e308", edit("frequency: natural", "frequency: 1e308"), "motion.frequency", 43,
     "less than or equal to 1000"),
    ("target-1e308", edit("targets: [[0.7, 0.0, -1.2]]", "targets: [[1e308, 0.0, -1.2]]", P2P),
     "motion.targets[0][0]", 41, "less than or equal to 1000"),
    ("waypoint-1e308", edit("[0.33, 0.0, -1.2]", "[0.33, 1e308, -1.2]", PATH),
     "motion.waypoints[1][1]", 38, "less than or equal to 1000"),
    ("period-1e308", edit("period: [1.5, 4.0]", "period: [1.5, 1e308]", EIGHT),
     "motion.period", 43, "less than or equal to 1000"),
    ("stiffness-1e308", with_elasticity(CIRCLE, "{stiffness: 1e308}"),
     "robot.elasticity.stiffness = 1e+308", 33, "less than or equal to 1000000000000"),
    ("stiffness-1e12", with_elasticity(CIRCLE, "{stiffness: 1e12}"),
     "robot.elasticity.stiffness = 1000000000000.0", 33, "too much work: the elastic simulation"),
    # --- infeasible physics that the planner cannot even evaluate
    ("target-on-plane-pi", edit("targets: [[0.7, 0.0, -1.2]]", "targets: [[0.1, 0.0, 0.0]]", P2P),
     "motion.targets[0] = [0.1, 0.0, 0.0]", 41, "lies on plane Pi"),
    ("target-at-an-exit-point",
     edit("targets: [[0.7, 0.0, -1.2]]", "targets: [[0.9, -0.4618802153517006, 0.0]]", P2P),
     "motion.targets[0]", 41, "lies on plane Pi"),
    # --- bounded work, decided at validation
    ("51-targets", targets(51), "motion.targets", 41, "at most 50 items"),
    ("201-waypoints", waypoints(201), "motion.waypoints", 38, "at most 200 items"),
    ("stop-index-200", edit("stops: [1, 2]", "stops: [1, 200]", PATH), "motion.stops[1] = 200",
     39, "less than 200"),
    ("201-points", edit("shape: figure-eight", "shape: points\n  points: "
                        + str([[0.1 * math.cos(k / 30), 0.1 * math.sin(k / 30), -1.2]
                               for k in range(201)]), EIGHT),
     "motion.points", None, "at most 200 items"),
    ("1001-cycles", edit("cycles: 3", "cycles: 1001"), "motion.cycles = 1001", 44,
     "less than or equal to 1000"),
    ("1000-cycles", edit("cycles: 3", "cycles: 1000"), "motion.cycles = 1000", 44,
     "too much work"),
    ("rate-100k", edit("# rate: 1000 ", "rate: 100000 "), "output.rate = 100000.0", 48,
     "too much work"),
    ("rate-100k-point-to-point", edit("# rate: 1000", "rate: 100000", P2P), "output.rate", None,
     "too much work"),
    ("slow-ellipse", edit("frequency: natural", "frequency: 0.001"), "motion.frequency = 0.001",
     43, "too much work"),
    ("long-period", edit("period: [1.5, 4.0]", "period: [1.5, 1000]", EIGHT), "motion.period",
     43, "too much work"),
    ("every-waypoint-a-stop", waypoints(200, range(1, 199)), "motion.waypoints", 38,
     "too much work"),
    ("50-targets-at-20-khz", edit("# rate: 1000", "rate: 20000", targets(50)), "output.rate",
     None, "too much work"),
    ("stiff-cables", with_elasticity(CIRCLE, "{stiffness: 1.0e10}"),
     "robot.elasticity.stiffness = 10000000000.0", 33, "too much work: the elastic simulation"),
    ("tiny-inertia", edit("mass: 2.0 ", "mass: 2.0\n  inertia: [1e-300, 1, 1] "),
     "robot.inertia", 10, "too much work: the elastic simulation"),
    ("2001-nodes", edit("nodes: 100", "nodes: 2001", EIGHT), "motion.nodes", 44,
     "less than or equal to 2000"),
]


def write(tmp_path, name, content):
    path = tmp_path / f"{name}.yaml"
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    return path


@pytest.mark.parametrize("name, content, key, line, words", CASES, ids=[c[0] for c in CASES])
def test_validate_refuses_in_one_line(tmp_path, name, content, key, line, words):
    path = write(tmp_path, name, content)
    res = run("validate", path)
    assert res.exit_code == 2, (res.output, res.exception)
    assert res.stdout == ""
    lines = res.stderr.splitlines()
    assert len(lines) == 1 and res.stderr.endswith("\n"), res.stderr
    text = lines[0]
    assert text.startswith(f"planner: {path}:{'' if line is None else line}"), text
    assert "Traceback" not in text
    if key:
        assert f": {key}" in text, text
    assert words in text, text


@pytest.mark.parametrize("name, content, key, line, words", CASES, ids=[c[0] for c in CASES])
def test_load_problem_raises_input_error(tmp_path, name, content, key, line, words):
    path = write(tmp_path, name, content)
    with pytest.raises(InputError) as info:
        load_problem(path)
    err = info.value
    assert err.file == str(path)
    if line is not None:
        assert err.line == line, str(err)
    text = str(err)
    assert "\n" not in text and "\r" not in text and text.isprintable(), repr(text)
    assert words in text


@pytest.mark.parametrize("name", ["mass-1e308", "1000-cycles", "rate-100k", "stiff-cables",
                                  "target-on-plane-pi", "type-list"])
def test_plan_refuses_before_planning_and_writes_nothing(tmp_path, name):
    content = dict((c[0], c[1]) for c in CASES)[name]
    path = write(tmp_path, name, content)
    csv = tmp_path / "out.csv"
    res = run("plan", path, "-o", csv)
    assert res.exit_code == 2, res.output
    assert len(res.stderr.splitlines()) == 1 and "Traceback" not in res.output
    assert not csv.exists() and not Path(str(csv) + ".json").exists()


@pytest.mark.parametrize("content", [
    CIRCLE.replace("\n", "\r\n"),
    edit("# kg, platform mass", "# kg,\tplatform mass (a tab in a comment)"),
    edit("# kg, platform mass", "# kg, platform mass: µ, °, é are printable"),
    "\ufeff" + CIRCLE,
    edit("  csv: out/circle_sec7.csv", "  csv: 2024-01-31"),
], ids=["crlf", "tab", "non-ascii-comment", "byte-order-mark", "date-like-name"])
def test_harmless_text_is_accepted(tmp_path, content):
    path = write(tmp_path, "ok", content)
    res = run("validate", path)
    assert res.exit_code == 0, res.output


def test_input_error_is_always_one_line():
    err = InputError(("motion", "a\nb", 2), "bad\nthing\r\x1b", "x\ny", file="dir\n/f.yaml",
                     line=3)
    text = str(err)
    assert "\n" not in text and "\r" not in text and text.isprintable(), repr(text)
    assert r"motion.'a\nb'[2]" in text and r"bad\nthing\r\x1b" in text


# --------------------------------------------------------- the work estimate
def test_examples_validate_well_inside_the_budget():
    for problem in PROBLEMS:
        prob = load_problem(problem)
        work = work_estimate(prob.robot, prob.motion, prob.output)
        assert work["load"] < 0.5, (problem.name, work)


def test_the_estimate_covers_the_measured_durations():
    """Durations of the examples' plans (measured; `plan --json`) are below
    the estimate, which is what the budget is set against."""
    measured = {"circle_sec7": 19.8, "circle_sec7_in_band": 21.7, "ellipse_general_tilted": 18.5,
                "figure_eight_sec7": 31.6, "p2p_backswing_sec7": 2.5, "p2p_general": 3.2,
                "p2p_single_sec7": 2.4, "p2p_tour_sec7": 5.9, "path_general": 1.6,
                "path_two_turns_sec7": 2.5}
    for name, seconds in measured.items():
        prob = load_problem(ROOT / "problems" / f"{name}.yaml")
        duration = work_estimate(prob.robot, prob.motion, prob.output)["duration"]
        assert duration >= seconds, (name, duration)


def test_the_schema_constants_follow_the_planner():
    from importlib import import_module
    simulate, periodic, point_to_point, transcription = (import_module(
        "planner." + name) for name in ("simulate", "motions.periodic",
                                        "motions.point_to_point", "optimize.transcription"))
    JerkTranscription = transcription.JerkTranscription
    assert bounds.SIMULATION_STEP_FACTOR == simulate.STEP_FACTOR
    assert bounds.SWING_CYCLES_ESTIMATE in periodic.SWING_CYCLES
    assert bounds.MAX_LEG_SECONDS == pytest.approx(
        JerkTranscription.__dataclass_fields__["duration_bounds"].default[1]
        * point_to_point.TIME_FACTOR)


def test_the_limits_are_documented():
    text = (ROOT / "docs" / "problem-files.md").read_text()
    section = text[text.index("## Limits"):]
    names = [n for n in dir(bounds) if n.startswith(("MAX_", "MIN_"))]
    assert names
    for name in names:
        assert f"`{name}`" in section, name


# ------------------------------------------------------------ properties
#: Values a mutation writes in place of a value.
NASTY = ["1e308", "-1e308", "1e-308", ".nan", ".inf", "-.inf", "9" * 5000, "9" * 400, "0x1F",
         "1:30", "2024-13-45", "~", "null", "yes", "''", '""', "[]", "{}", "[1, 2, 3]",
         "{a: 1}", "[[1, 2], [3]]", "!!float abc", "!!int x", "!!seq {a: 1}", "!!map [1]",
         "!!timestamp x", "!!binary AAAA", "!!set {a}", "!python/object:os.system 1",
         "!foo bar", "&a [*a]", "*undefined", "&x 1", deep(70), deep(70, "{a: ", "}", "1"),
         "'\\x00'", '"\\x1b"', '"a\\nb"', "-", "?", ":", "|", ">", "%", "@", "`", "!!",
         "[periodic]", "{type: periodic}", "natural", "periodic", "point-to-point", "path"]
CHARS = ["\x00", "\x07", "\x1b", "\x7f", "\x85", "\x9b", "\ufffe", "\u2028", "\u200b", "\t",
         "\r", "\n", ":", "-", "[", "]", "{", "}", "#", "&", "*", "!", "'", '"', "\\", " ",
         "é", "\ufeff"]

scalars = st.one_of(
    st.sampled_from(NASTY),
    st.floats(-5.0, 5.0).map(lambda x: f"{x:.3g}"),
    st.lists(st.floats(-3.0, 3.0).map(lambda x: f"{x:.3g}"), min_size=3, max_size=3)
    .map(lambda xs: "[" + ", ".join(xs) + "]"),
    st.integers(min_value=-10 ** 30, max_value=10 ** 30).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.text(st.characters(codec="utf-8"), max_size=12).map(lambda s: repr(s)),
)
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4).map(lambda xs: "[" + ", ".join(xs) + "]"),
    st.dictionaries(st.sampled_from(["a", "mass", "type", "x y", "1"]), inner, max_size=3)
    .map(lambda d: "{" + ", ".join(f"{k}: {v}" for k, v in d.items()) + "}")), max_leaves=8)


@st.composite
def mutated(draw):
    """An example problem file with one to three random edits, as bytes."""
    text = Path(draw(st.sampled_from(PROBLEMS))).read_text(encoding="utf-8")
    for _ in range(draw(st.integers(1, 3))):
        lines = text.split("\n")
        i = draw(st.integers(0, len(lines) - 1))
        kind = draw(st.sampled_from(["value", "value", "value", "char", "delete", "duplicate",
                                     "bytes", "nest", "huge"]))
        if kind == "value":
            m = re.match(r"^(\s+-?\s*[A-Za-z_]+:)\s*(.*)$", lines[i])
            indent = re.match(r"^( +)[A-Za-z_]", lines[i])
            if m:
                lines[i] = m.group(1) + " " + draw(values)
            elif indent:                      # a new key beside the one of this line
                lines.insert(i, indent.group(1) + draw(st.sampled_from(
                    ["mass", "cycles", "rate", "u", "type", "x"])) + ": " + draw(values))
        elif kind == "char":
            j = draw(st.integers(0, len(lines[i])))
            lines[i] = lines[i][:j] + draw(st.sampled_from(CHARS)) + lines[i][j:]
        elif kind == "delete":
            del lines[i]
        elif kind == "duplicate":
            lines.insert(i, lines[i])
        elif kind == "nest":
            lines[i] = lines[i] + " " + deep(draw(st.integers(60, 3000)))
        elif kind == "huge":
            lines[i] = re.sub(r"-?\d+\.\d+", draw(st.sampled_from(["1e308", "9" * 4400,
                                                                    "-1e308", "1e-320"])),
                              lines[i], count=1)
        text = "\n".join(lines)
    raw = text.encode("utf-8", "surrogatepass")
    if draw(st.booleans()) and draw(st.booleans()):          # a few random raw bytes
        j = draw(st.integers(0, len(raw)))
        raw = raw[:j] + draw(st.binary(min_size=1, max_size=4)) + raw[j:]
    return raw


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    return tmp_path_factory.mktemp("hostile")


@settings(max_examples=400, derandomize=True, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                 HealthCheck.function_scoped_fixture])
@given(raw=mutated())
def test_validate_keeps_its_contract_on_mutated_files(scratch, raw):
    """Exit 0 or 2; on 2 exactly one line on stderr, "planner: FILE...";
    never a traceback."""
    path = scratch / "mutated.yaml"
    path.write_bytes(raw)
    res = run("validate", path)
    assert res.exit_code in (0, 2), (res.exception, res.output)
    assert "Traceback" not in res.output
    if res.exit_code == 2:
        lines = res.stderr.splitlines()
        assert len(lines) == 1, res.stderr
        assert lines[0].startswith("planner: ") and str(path) in lines[0], lines[0]
        assert lines[0].isprintable(), repr(lines[0])


@pytest.mark.parametrize("kind", ["fifo", "fifo being written", "device", "folder"])
def test_a_problem_file_that_is_no_regular_file_is_refused_at_once(tmp_path, kind):
    """Issue 25: only regular files are read (a FIFO once waited 5 s, or was
    read whole when written); /dev/zero, a FIFO, a folder: one line, exit 2."""
    import os
    import subprocess
    import sys
    import threading
    path = tmp_path / "problem.yaml"
    if kind.startswith("fifo"):
        os.mkfifo(path)
    elif kind == "device":
        path.symlink_to("/dev/zero")
    else:
        path.mkdir()
    writer = None
    if kind == "fifo being written":
        def write():
            try:
                fd = os.open(path, os.O_WRONLY)       # waits for the planner to open it
                os.write(fd, P2P.encode())
                os.close(fd)
            except OSError:
                pass
        writer = threading.Thread(target=write, daemon=True)
        writer.start()
    res = subprocess.run([sys.executable, "-m", "planner", "validate", str(path)],
                         capture_output=True, text=True, timeout=60,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert res.returncode == 2, res.stderr
    (line,) = res.stderr.splitlines()
    assert str(path) in line and ("not a regular file" in line or "is a directory" in line), line
    if writer is not None:                  # unblock the writer if it still waits
        with contextlib.suppress(OSError):
            os.close(os.open(path, os.O_RDONLY | os.O_NONBLOCK))


@pytest.mark.parametrize("old, new, key", [
    ("  type: point-to-point", "  Type: point-to-point", "Type"),
    ("  objective: min-time", "  objectiv: min-time", "objectiv"),
])
def test_a_misspelt_key_beside_a_missing_type_names_both(tmp_path, old, new, key):
    text = P2P.replace("  type: point-to-point", "", 1) if key != "Type" else P2P
    path = tmp_path / "p.yaml"
    path.write_text(text.replace(old, new, 1))
    res = run("validate", path)
    assert res.exit_code == 2
    line, = res.output.splitlines()
    assert f"motion.{key}: unknown key `{key}`" in line and "`motion.type`" in line, line
    assert f"(did you mean `{key.lower() if key == 'Type' else 'objective'}`?)" in line
