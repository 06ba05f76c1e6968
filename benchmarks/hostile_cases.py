"""The cases of benchmarks/hostile.py: one generator per kind of hostile input.

Every generator takes the campaign's context (``seeds``: problem texts by
name, ``csv``: the bytes of a planned CSV, ``rng``: a seeded
:class:`random.Random`) and yields :class:`Case` objects.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"
#: The planner under test (its folder goes first on PYTHONPATH); --code sets it.
CODE = [ROOT]
#: Seconds a case may take unless it says otherwise.
TIMEOUT = 60.0
PROBLEM = "p.yaml"
CSV = "traj.csv"


@dataclass
class Case:
    """One hostile input.

    ``argv`` follows ``python -m planner`` (runner ``cli``, ``signal``,
    ``race``, ``pair``) or is the snippet (runner ``api``); ``files`` are
    written into the case's folder first (name -> bytes), ``setup(folder)``
    then makes what bytes cannot (FIFOs, sockets, links); on exit 2 the
    line must hold one of ``names`` and, if given, ``key``.  ``env`` sets
    environment variables (``{folder}`` is the case's folder);
    ``extra["after"](folder)`` returns what the run broke that only the
    files can show (a user's file removed, a sidecar overwritten).
    """

    kind: str
    argv: list
    files: dict = field(default_factory=dict)
    setup: object = None
    names: tuple = (PROBLEM,)
    key: str | None = None
    codes: tuple = (0, 1, 2)
    timeout: float = TIMEOUT
    runner: str = "cli"
    extra: dict = field(default_factory=dict)
    env: dict = field(default_factory=dict)


def seeds() -> dict:
    return {p.stem: p.read_text(encoding="utf-8") for p in sorted(PROBLEMS.glob("*.yaml"))}


def scalars(text):
    """(path, node) of every scalar value and every key of a YAML text."""
    found = []

    def walk(node, path):
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                found.append((path + (k.value,), k, "key"))
                walk(v, path + (k.value,))
        elif isinstance(node, yaml.SequenceNode):
            for i, v in enumerate(node.value):
                walk(v, path + (i,))
        else:
            found.append((path, node, "value"))
    walk(yaml.compose(text), ())
    return found


def splice(text, node, new):
    return text[:node.start_mark.index] + new + text[node.end_mark.index:]


def collections(text):
    """(path, node) of every list and mapping value of a YAML text."""
    found = []

    def walk(node, path):
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                if not isinstance(v, yaml.ScalarNode):
                    found.append((path + (k.value,), v))
                walk(v, path + (k.value,))
        elif isinstance(node, yaml.SequenceNode):
            for i, v in enumerate(node.value):
                walk(v, path + (i,))
    walk(yaml.compose(text), ())
    return found


def key_text(path) -> str:
    """The last named part of a key path (what the error must name)."""
    names = [p for p in path if isinstance(p, str)]
    return names[-1] if names else ""


def validate_case(kind, text, key=None, command="validate", **kw):
    data = text.encode("utf-8", "surrogatepass") if isinstance(text, str) else text
    return Case(kind, [command, PROBLEM], {PROBLEM: data}, key=key, **kw)




# ---------------------------------------------------------------- helpers
def pick(rng, seq):
    return seq[rng.randrange(len(seq))]


def values(text, numeric=None):
    """The scalar value nodes of a text (only numbers when ``numeric``)."""
    found = [(p, n) for p, n, what in scalars(text) if what == "value"]
    if numeric:
        found = [(p, n) for p, n in found if _is_number(n.value)]
    return found


def keys(text):
    return [(p, n) for p, n, what in scalars(text) if what == "key"]


def _is_number(text) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def mutate_value(ctx, kind, make, numeric=False, key_check=None, n=100):
    """``n`` cases: a random seed, one random scalar replaced by ``make(rng, old)``."""
    rng, texts = ctx["rng"], list(ctx["seeds"].values())
    for _ in range(n):
        text = pick(rng, texts)
        path, node = pick(rng, values(text, numeric))
        new = make(rng, node.value)
        key = key_text(path) if key_check is None or key_check(new) else None
        yield validate_case(kind, splice(text, node, new), key=key)


# ---------------------------------------------------------------- parser
UNPRINTABLE = ["\x00", "\x01", "\x07", "\x08", "\x0b", "\x0c", "\x1b", "\x7f", "\x85",
               "\x9b", "\u200b", "\u200e", "\u202e", "\u2028", "\u2029", "\ufeff",
               "\ufffe", "\uffff", "\ud800", "\U0001fffe", "\u2066", "\x1b[2J"]


def parser_unprintable(ctx):
    rng, texts = ctx["rng"], list(ctx["seeds"].values())
    for i in range(120):
        text = pick(rng, texts)
        ch = UNPRINTABLE[i % len(UNPRINTABLE)]
        if i % 3 == 0:                           # inside a comment
            starts = [k for k in range(len(text)) if text[k] == "#"]
            at = pick(rng, starts) + 2
        else:
            at = rng.randrange(len(text) + 1)
        yield validate_case("parser-unprintable", text[:at] + ch + text[at:])


TAGGED = ["!!float 'abc'", "!!timestamp 'x'", "!!timestamp 2001-12-14", "!!binary aGVsbG8=",
          "!!int 1.5", "!!int '0x'", "!!bool maybe", "!!null 3", "!!str 3",
          "!!python/object:os.system", "!!python/name:os.system", "!custom 3", "!!set {a}",
          "!!omap [a: 1]", "!!pairs [a: 1]", "!<tag:yaml.org,2002:float> abc",
          "!!float .nan", "!!float 1e999", "!!int 99999999999999999999999999", "!!merge 3",
          "!!value 3", "!!seq 3", "!!map 3", "!!str [1, 2]", "!!float [1.0]", "!<!> 3",
          "!e!x 3", "!!int 0b102", "!!int 0o9", "!!float 1e", "!!bool [true]"]


def parser_tags(ctx):
    rng, texts = ctx["rng"], list(ctx["seeds"].values())
    for i in range(80):
        text = pick(rng, texts)
        if i % 4 == 3:
            path, node = pick(rng, collections(text))
            tag = pick(rng, ["!!seq", "!!map", "!!str", "!!float", "!!set", "!!omap", "!x"])
            new = text[:node.start_mark.index] + tag + " " + text[node.start_mark.index:]
            yield validate_case("parser-tags", new)
        else:
            path, node = pick(rng, values(text))
            yield validate_case("parser-tags", splice(text, node, TAGGED[i % len(TAGGED)]))


def parser_bigint(ctx):
    def make(rng, old):
        digits = pick(rng, [20, 309, 400, 4299, 4300, 4301, 5000, 100_000])
        form = pick(rng, ["9" * digits, "-" + "9" * digits, "0x" + "f" * digits,
                          "0o" + "7" * digits, "0b" + "1" * digits, "1" + "0" * digits + ".0",
                          "1" + "_0" * digits, "1e" + "9" * min(digits, 50),
                          "0." + "0" * digits + "1", "+" + "1" * digits])
        return form
    yield from mutate_value(ctx, "parser-bigint", make, numeric=True, key_check=lambda _: False,
                            n=40)


def parser_nesting(ctx):
    rng, texts = ctx["rng"], list(ctx["seeds"].values())
    depths = [10, 63, 64, 65, 100, 1000, 10_000, 100_000]
    for i in range(40):
        text = pick(rng, texts)
        d = depths[i % len(depths)]
        form = i % 5
        if form == 4:                            # an alias bomb at the end of the file
            bomb = "bomb: &a0 [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
                f"b{k}: &a{k} [*a{k - 1}, *a{k - 1}, *a{k - 1}, *a{k - 1}, *a{k - 1}, "
                f"*a{k - 1}, *a{k - 1}, *a{k - 1}, *a{k - 1}, *a{k - 1}]\n" for k in range(1, 9))
            yield validate_case("parser-nesting", text + bomb)
            continue
        path, node = pick(rng, values(text))
        new = {0: "[" * d + "0" + "]" * d, 1: "{a: " * d + "0" + "}" * d,
               2: "[" * d + "]" * d, 3: "[{a: " * (d // 2) + "0" + "}]" * (d // 2)}[form]
        yield validate_case("parser-nesting", splice(text, node, new))


def parser_shape(ctx):
    """A list or a mapping where one value (or an enum) is due, and the reverse."""
    rng, texts = ctx["rng"], list(ctx["seeds"].values())
    enums = ("type", "shape", "objective", "frequency")
    for i in range(100):
        text = pick(rng, texts)
        if i % 4 == 3:                           # a list (e.g. a point) given as one value
            path, node = pick(rng, collections(text))
            new = pick(rng, ["3", "abc", "{x: 1}", "[1, 2]", "[1, 2, 3, 4]", "[[1, 2, 3]]",
                             "[a, b, c]", "[.nan, 0, 0]", "''", "[]", "{}", "true"])
            yield validate_case("parser-shape", splice(text, node, new))
            continue
        found = values(text)
        named = [(p, n) for p, n in found if p and p[-1] in enums]
        path, node = pick(rng, named if i % 2 and named else found)
        new = pick(rng, [f"[{node.value}]", f"{{{node.value}: 1}}", "[]", "{}",
                         f"[[{node.value}]]", f"- {node.value}"])
        key = key_text(path)
        if new.startswith("- "):                 # a block list: a syntax error in a flow one
            key = None if text[:node.start_mark.index].count("[") > \
                text[:node.start_mark.index].count("]") else key
            new = "\n" + " " * (node.start_mark.column + 2) + new
        yield validate_case("parser-shape", splice(text, node, new), key=key)


def parser_newline_keys(ctx):
    rng, texts = ctx["rng"], list(ctx["seeds"].values())
    escapes = ["\\n", "\\r", "\\e", "\\0", "\\a", "\\L", "\\P", "\\N", "\\x7f", "\\u202e",
               "\\x1b[31m", "\\t"]
    for i in range(40):
        text = pick(rng, texts)
        esc = escapes[i % len(escapes)]
        if i % 2:
            path, node = pick(rng, keys(text))
            name = node.value
            new = f'"{name[:len(name) // 2]}{esc}{name[len(name) // 2:]}"'
        else:                                    # the same in a text value
            strings = [(p, n) for p, n in values(text) if not _is_number(n.value)] \
                or values(text)
            path, node = pick(rng, strings)
            new = f'"{node.value}{esc}x"'
        yield validate_case("parser-newline-keys", splice(text, node, new))


REQUIRED = {"robot", "motion", "mass", "limits", "tension", "drum_radius", "frame_side",
            "platform_radius", "center", "start", "targets", "waypoints", "type"}


def _misspell(rng, name):
    k = rng.randrange(len(name))
    return pick(rng, [name[:k] + name[k + 1:], name[:k] + name[k] + name[k:],
                      name[:k] + chr(ord(name[k]) ^ 0x20) + name[k + 1:] if name[k].isalpha()
                      else name + "s", name[:-1], name + "_"])


def parser_misspelt(ctx):
    rng, texts = ctx["rng"], list(ctx["seeds"].values())
    made = 0
    while made < 80:
        text = pick(rng, texts)
        entries = keys(text)
        path, node = pick(rng, entries)
        if len(node.value) < 3:
            continue
        siblings = {p[-1] for p, _ in entries if p[:-1] == path[:-1]}
        wrong = _misspell(rng, node.value)
        if wrong in siblings or wrong == node.value:
            continue
        new = splice(text, node, wrong)
        others = [(p, n) for p, n in keys(new) if p[:-1] == path[:-1] and p[-1] in REQUIRED
                  and p[-1] != wrong]
        if made % 2 and others:                  # and a required key missing beside it
            _, gone = pick(rng, others)
            line_start = new.rfind("\n", 0, gone.start_mark.index) + 1
            line_end = new.find("\n", gone.start_mark.index)
            tail = new[line_end:]
            following = tail.split("\n")[1:2]
            indent = len(new[line_start:gone.start_mark.index])
            if following and len(following[0]) - len(following[0].lstrip()) > indent:
                continue                         # a block value: not one line
            new = new[:line_start] + new[line_end + 1:]
        made += 1
        yield validate_case("parser-misspelt", new, key=wrong)


HUGE = ["1e308", "-1e308", "1.7976931348623157e308", "1e309", "-1e309", ".inf", "-.inf",
        ".nan", "1e300", "2e154", "-3e102", "1.0e+200"]
TINY = ["5e-324", "-5e-324", "1e-308", "0", "-0.0", "1e-300", "2.2250738585072014e-308"]


def parser_huge_values(ctx):
    def make(rng, old):
        return pick(rng, HUGE + TINY)
    yield from mutate_value(ctx, "parser-huge-values", make, numeric=True,
                            key_check=lambda new: new in HUGE, n=120)


# ---------------------------------------------------------------- bounded work
def edited(ctx, seed, change) -> str:
    """The seed's data with ``change(data)`` applied, as YAML text (the
    loader reads 1e5 as a number, so dump floats with repr)."""
    data = yaml.safe_load(ctx["seeds"][seed])
    change(data)
    return yaml.safe_dump(data, sort_keys=False)


def _set(path, value):
    def change(data):
        node = data
        for part in path[:-1]:
            node = node.setdefault(part, {}) if isinstance(node, dict) else node[part]
        node[path[-1]] = value
    return change


def _both(*changes):
    def change(data):
        for c in changes:
            c(data)
    return change


def work_limits(ctx):
    """Motions the validator must refuse (or accept) before any allocation."""
    periodic = ["circle_sec7", "ellipse_general_tilted", "figure_eight_sec7"]
    specs = []
    for seed in periodic:
        for cycles in (1000, 1001, 10 ** 6, 10 ** 12, 2 ** 63, 0, -1):
            specs.append((seed, _set(("motion", "cycles"), cycles), "cycles"))
        for rate in (1e5, 100_001, 1e9, 9.99e4, 10, 9.99, 1e-300):
            specs.append((seed, _set(("output", "rate"), rate), "rate"))
        specs.append((seed, _both(_set(("motion", "cycles"), 1000),
                                  _set(("output", "rate"), 1e5)), None))
        for n in (10 ** 6, 10 ** 9, 2 ** 63, 4):
            specs.append((seed, _set(("motion", "nodes"), n), "nodes"))
    for period in ([1e-9, 1000], [0.001, 1e6], 1000, 1e-300, [5, 5], [1000, 1000]):
        specs.append(("figure_eight_sec7", _set(("motion", "period"), period), "period"))
    for f in (1e-300, 1e-6, 1e-3, 1e3, 1000.0001):
        specs.append(("circle_sec7", _set(("motion", "frequency"), f), "frequency"))
    for n in (50, 51, 1000, 10 ** 5):
        for seed in ("p2p_single_sec7", "p2p_general"):
            specs.append((seed, _set(("motion", "targets"),
                                     [[0.5, 0.0, -1.2], [-0.5, 0.0, -1.2]] * (n // 2)
                                     + [[0.5, 0.0, -1.2]] * (n % 2)), "targets"))
    for n in (200, 201, 10 ** 4):
        specs.append(("path_two_turns_sec7", _set(("motion", "waypoints"),
                     [[0.0, 0.0, -1.2], [0.3, 0.0, -1.2]] * (n // 2) + [[0.1, 0.1, -1.2]]),
                      "waypoints"))
        specs.append(("path_two_turns_sec7", _set(("motion", "stops"), list(range(n))),
                      "stops"))
        specs.append(("path_two_turns_sec7", _set(("motion", "stops"), [1] * n), "stops"))
    for ea in (1e12, 1e15, 1e300, [1e15] * 6):
        specs.append(("circle_sec7", _set(("robot", "elasticity", "stiffness"), ea), None))
    for inertia in ([1e-12, 1e-12, 1e-12], [[1e-9, 0, 0], [0, 1e-9, 0], [0, 0, 1e-9]]):
        specs.append(("circle_sec7", _set(("robot", "inertia"), inertia), "inertia"))
    specs.append(("circle_sec7", _both(_set(("robot", "mass"), 1e-3),
                                       _set(("robot", "elasticity", "stiffness"), 1e9)), None))
    for n in (201, 10 ** 4):
        pts = [[0.3 * (k % 2), 0.3 * ((k // 2) % 2), -1.2] for k in range(n)]
        specs.append(("figure_eight_sec7", _both(_set(("motion", "shape"), "points"),
                     _set(("motion", "points"), pts)), "points"))
    for seed, change, key in specs:
        text = edited(ctx, seed, change)
        big = len(text.encode()) > 1 << 20               # refused as a file too large
        yield validate_case("work-limits", text, key=None if big else key)


def _at_load(ctx, seed, path, values_, load=0.98):
    """The largest of ``values_`` for key ``path`` whose work estimate stays
    under ``load`` (a file the validator accepts near its limit)."""
    import sys
    sys.path.insert(0, str(CODE[0]))
    from planner.problem.problem import problem_from_dict, work_estimate
    from planner.errors import InputError
    best = None
    for v in values_:
        data = yaml.safe_load(edited(ctx, seed, _set(path, v)))
        try:
            prob = problem_from_dict(data)
        except InputError:
            continue
        if work_estimate(prob.robot, prob.motion, prob.output)["load"] <= load:
            best = v
    return best


def work_plan(ctx):
    """Files the validator accepts near the work limit: plan must stay
    within the memory limit and end (exit 0 or 1)."""
    wanted = [("circle_sec7", ("motion", "cycles"), [1, 3, 10, 30, 100, 300, 1000]),
              ("circle_sec7", ("output", "rate"), [1000, 5000, 20000, 50000, 100000]),
              ("figure_eight_sec7", ("motion", "period"), [[0.5, 2], [0.5, 10], [0.5, 100]]),
              ("p2p_tour_sec7", ("motion", "targets"),
               [[[0.3, 0.0, -1.2], [-0.3, 0.1, -1.2]] * k for k in (2, 5, 10, 25)]),
              ("path_two_turns_sec7", ("motion", "waypoints"),
               [[[0.0, 0.0, -1.2]] + [[0.2 * (k % 2) + 0.01 * k, 0.1, -1.2] for k in range(n)]
                + [[0.0, 0.0, -1.2]] for n in (10, 50, 198)])]
    for seed, path, options in wanted:
        value = _at_load(ctx, seed, path, options)
        if value is None:
            continue
        text = edited(ctx, seed, _set(path, value))
        yield Case("work-plan", ["plan", PROBLEM, "-o", "x.csv", "-q"],
                   {PROBLEM: text.encode()}, timeout=240)


def work_reach(ctx):
    steps = ["0", "-0.1", "nan", "inf", "-inf", "1e-300", "1e-6", "1e-3", "1e308", "abc", "",
             "5e-324", "0x10", "1e", " 0.1"]
    extents = ["1e308", "nan", "inf", "-1", "0", "1,0,0,1", "0,1e308,0,1", "a", "1,2,3", "",
               "1,,2,3", "1e-300", "-inf,inf,-inf,inf", "0,0,0,0", "1e3"]
    planes = ["z=nan", "z=1e308", "z=0", "z=", "x=1", "z=-1e-300", "z=5", "z=inf", "z=-1.2\n"]
    text = ctx["seeds"]["p2p_single_sec7"].encode()
    argvs = [["--step", s, "--extent", "0.1"] for s in steps]
    argvs += [["--extent", e, "--step", "0.1"] for e in extents]
    argvs += [["--plane", p, "--step", "1", "--extent", "0.1"] for p in planes]
    argvs.append(["--step", "1", "--extent", "0.1"])            # one point: it runs
    for extra in argvs:
        yield Case("work-reach", ["reach", PROBLEM, *extra, "-o", "r.csv", "--workers", "1"],
                   {PROBLEM: text}, names=(PROBLEM, "--step", "--extent", "--plane"),
                   timeout=180)


def work_sweep(ctx):
    base = ctx["seeds"]["p2p_single_sec7"].encode()
    varies = [
        "vary: {robot.mass: {from: 1, to: 4, num: 1000000000}}",
        "vary: {robot.mass: {from: 1, to: 4, num: 1e308}}",
        "vary: {robot.mass: {from: .nan, to: 4, num: 3}}",
        "vary: {robot.mass: {from: 1, to: .inf, num: 3}}",
        "vary: {robot.mass: {from: 1, to: 4, num: -1}}",
        "vary: {robot.mass: {from: 1, to: 4, num: 2.5}}",
        "vary: {robot.mass: {from: 1, to: 4}}",
        "vary: {robot.mass: [" + ", ".join(["2.0"] * 30000) + "]}",
        "vary: {robot.mass: {from: 1, to: 4, num: 30}, robot.gravity: {from: 9, to: 10, "
        "num: 30}, robot.limits.singularity_margin: {from: 0.1, to: 0.3, num: 30}}",
        "vary: {robot.mas: [1]}",
        "vary: {robot.mass: []}",
        "vary: {}",
        "vary: []",
        "vary: null",
        "vary: {robot.mass: [1e308]}",
        "vary: {robot.mass: [[1]]}",
        "vary: {robot.mass: [{a: 1}]}",
        "vary: {motion.targets.99: [[0, 0, -1]]}",
        "vary: {motion.targets.-1: [[0, 0, -1]]}",
        "vary: {motion.targets.0: [[0, 0]]}",
        "vary: {\"robot.ma\\nss\": [1]}",
        "vary: {robot..mass: [1]}",
        "vary: {'': [1]}",
        "vary: {robot: [1]}",
        "vary: {robot.mass: " + "[" * 200 + "1" + "]" * 200 + "}",
        "vary: {robot.mass: [true]}",
        "vary: {output.rate: [1e9]}",
        "vary: {motion.type: [periodic]}",
    ]
    bases = ["base: p.yaml", "base: nothere.yaml", "base: s.yaml", "base: .", "base: ''",
             "base: [p.yaml]", "base: \"p\\0.yaml\"", "base: /dev/zero", "base: 1e308"]
    for vary in varies:
        text = f"base: p.yaml\n{vary}\n"
        yield Case("work-sweep", ["sweep", "s.yaml", "-o", "s.csv", "--workers", "1"],
                   {PROBLEM: base, "s.yaml": text.encode()}, names=("s.yaml", PROBLEM),
                   timeout=180)
    for b in bases[1:]:
        text = f"{b}\nvary: {{robot.mass: [1, 2]}}\n"
        yield Case("work-sweep", ["sweep", "s.yaml", "-o", "s.csv", "--workers", "1"],
                   {PROBLEM: base, "s.yaml": text.encode()}, names=("s.yaml",), timeout=180)


# ---------------------------------------------------------------- output paths
def _special(folder):
    """Special files in a case folder: device nodes (copies of /dev/null,
    /dev/zero, /dev/full, made with mknod when allowed), a FIFO, a socket,
    links, a folder, a read-only folder, a file where a folder is due."""
    import os
    import socket
    import stat
    f = Path(folder)
    for name, minor in (("nulldev", 3), ("zerodev", 5), ("fulldev", 7)):
        try:
            os.mknod(f / name, stat.S_IFCHR | 0o666, os.makedev(1, minor))
        except OSError:
            pass
    os.mkfifo(f / "ff")
    s = socket.socket(socket.AF_UNIX)
    s.bind(str(f / "sock"))
    s.close()
    (f / "d").mkdir()
    (f / "ro").mkdir()
    (f / "file.txt").write_text("x\n")
    os.symlink("nowhere.csv", f / "dangling.csv")
    os.symlink("file.txt", f / "tofile.csv")
    os.symlink("d", f / "todir")
    os.symlink(PROBLEM, f / "toproblem.csv")
    os.symlink("loop2", f / "loop1")
    os.symlink("loop1", f / "loop2")
    os.link(f / PROBLEM, f / "hard.csv")
    (f / "side.csv.json").mkdir()
    os.symlink("file.txt", f / "link.csv.json")
    os.chmod(f / "ro", 0o555)


OUT_BAD = [PROBLEM, "./" + PROBLEM, "d/../" + PROBLEM, "hard.csv", "toproblem.csv", "d/", "",
           "out/", ".", "..", "/", "x.csv/", "new1/new2/x.csv", "file.txt/x.csv", "nulldev",
           "zerodev", "fulldev", "/dev/stdout", "/dev/fd/1", "/proc/self/fd/1", "ff", "sock",
           "dangling.csv", "tofile.csv", "todir", "todir/", "d", "loop1", "side.csv",
           "link.csv", "a" * 300 + ".csv", "d/" + "b" * 256, " ", "-/x.csv"]
OUT_GOOD = ["x.csv", "ro/x.csv", "new/x.csv", "a\nb.csv", "\x1b[2J.csv", "-", "file.txt",
            "d/x.csv", "todir/x.csv", "x y.csv", "ü.csv"]
PLOT_BAD = [PROBLEM, "x.csv", "x.csv.json", "-", "ff", "nulldev", "d", "", "x.foo", "x",
            "new1/new2/x.png", "tofile.csv", "x.txt", "x.png/", "fulldev"]


def out_plan(ctx):
    seed = ctx["seeds"]["p2p_single_sec7"].encode()
    names = ("--output", "--plot", "output.csv", PROBLEM)
    for o in OUT_BAD + OUT_GOOD:
        yield Case("out-plan", ["plan", PROBLEM, "-o", o, "-q"], {PROBLEM: seed},
                   setup=_special, names=names, timeout=120)
    for p in PLOT_BAD:
        yield Case("out-plan", ["plan", PROBLEM, "-o", "x.csv", "--plot", p, "-q"],
                   {PROBLEM: seed}, setup=_special, names=names, timeout=120)
    for o in OUT_BAD[:12]:
        yield Case("out-plan", ["plan", PROBLEM, "-o", o, "--json"], {PROBLEM: seed},
                   setup=_special, names=names, timeout=120)
    yield Case("out-plan", ["plan", PROBLEM, "-o", "-", "--json"], {PROBLEM: seed},
               names=names)
    yield Case("out-plan", ["plan", PROBLEM, "-o", "-", "--plot", "x.png", "-q"],
               {PROBLEM: seed}, names=names, timeout=120)


def out_file(ctx):
    """The output paths written in the problem file (output.csv, output.plot)."""
    names = ("output.csv", "output.plot", PROBLEM)
    entries = ['csv: "p.yaml"', 'csv: ""', 'csv: "/"', 'csv: "d/"', 'csv: "../p.yaml"',
               'csv: "x\\0.csv"', 'csv: "a\\nb.csv"', 'csv: fulldev', 'csv: ff', 'csv: sock',
               'csv: 12', 'csv: [a]', 'csv: {a: 1}', 'csv: todir', 'csv: hard.csv',
               'csv: x.csv, plot: x.csv', 'csv: x.csv, plot: p.yaml', 'plot: "x\\0.png"',
               'plot: ""', 'plot: ff', 'csv: x.csv, plot: x.csv.json', 'csv: "-"',
               'plot: "-"', 'csv: true', 'csv: null', 'csv: "\\e[2J.csv"',
               'csv: "d/' + "c" * 300 + '.csv"', 'csv: /proc/self/fd/1', 'csv: loop1',
               'csv: side.csv', 'csv: new1/new2/x.csv', 'csv: "x.csv\\u2028.csv"',
               'csv: "\\ud800.csv"', 'plot: x.nope', 'plot: x.png/', 'csv: file.txt/x.csv',
               'lead_in: "yes"', 'lead_in: [true]', 'rate: [1000]', 'rate: "1000"']
    text = ctx["seeds"]["p2p_single_sec7"]
    head = text[:text.index("\noutput:")]
    for entry in entries:
        body = f"{head}\noutput: {{rate: 1000, {entry}}}\n"
        yield Case("out-file", ["plan", PROBLEM, "-q"], {PROBLEM: body.encode()},
                   setup=_special, names=names, timeout=120)


def out_other(ctx):
    """The outputs of workspace --plot, animate -o, reach -o and sweep -o."""
    seed = ctx["seeds"]["p2p_single_sec7"].encode()
    files = {PROBLEM: seed, CSV: ctx["csv"],
             "s.yaml": b"base: p.yaml\nvary: {robot.mass: [2.0]}\n"}
    names = ("--output", "--plot", PROBLEM)
    for p in PLOT_BAD[:9] + [CSV]:
        yield Case("out-other", ["workspace", PROBLEM, "--plot", p, "-q"], files,
                   setup=_special, names=names, timeout=120)
    for o in OUT_BAD[:28] + [CSV, "x.avi", "x", "x.gif/", "-"]:
        yield Case("out-other", ["animate", PROBLEM, CSV, "-o", o, "-q"], files,
                   setup=_special, names=names, timeout=120)
    for o in OUT_BAD[:10] + ["-", CSV]:
        yield Case("out-other", ["reach", PROBLEM, "--step", "1", "--extent", "0.1", "-o", o,
                                 "--workers", "1", "-q"], files, setup=_special, names=names,
                   timeout=180)
    for o in [PROBLEM, "s.yaml", "", "d/", "ff", "nulldev", "toproblem.csv", "-", "x.nope"]:
        yield Case("out-other", ["sweep", "s.yaml", "-o", o, "--workers", "1", "-q"], files,
                   setup=_special, names=names + ("s.yaml",), timeout=180)


def signals(ctx):
    import signal
    seed = ctx["seeds"]["p2p_single_sec7"].encode()
    for i in range(16):
        sig = signal.SIGTERM if i % 2 else signal.SIGINT
        delay = 0.5 + 0.35 * i
        extra = ["--plot", "x.png"] if i % 4 >= 2 else []
        yield Case("signals", ["plan", PROBLEM, "-o", "x.csv", "-q", *extra], {PROBLEM: seed},
                   runner="signal", extra={"signal": sig, "delay": delay}, timeout=120)


def races(ctx):
    files = {PROBLEM: ctx["seeds"]["p2p_single_sec7"].encode(),
             "q.yaml": ctx["seeds"]["path_two_turns_sec7"].encode()}
    for delay in (0.0, 0.3, 1.0, 2.0, 3.0, 3.5):
        yield Case("races", ["plan", PROBLEM, "-o", "same.csv", "-q"], files, runner="race",
                   extra={"delay": delay, "other": ["plan", "q.yaml", "-o", "same.csv", "-q"]},
                   timeout=180)


# ---------------------------------------------------------------- physics
def physics(ctx):
    """Targets on plane Pi, at the frame's exit points, at 1e308: exit 1 or 2."""
    import sys
    sys.path.insert(0, str(CODE[0]))
    import numpy as np
    from planner import load_problem
    made = []
    for seed in ("p2p_single_sec7", "p2p_general", "path_two_turns_sec7", "circle_sec7"):
        robot = load_problem(PROBLEMS / f"{seed}.yaml").robot
        a, f = robot.astar, robot.frame
        normal = np.cross(a[1] - a[0], a[2] - a[0])
        normal /= np.linalg.norm(normal)
        centre = a.mean(axis=0)
        points = [a[0], a[1], a[2], (a[0] + a[1]) / 2, centre, f[0], f[3], f[5],
                  centre - 1e-12 * normal, centre + 0.5 * normal, centre - 0.1 * normal,
                  [1e308, 0, 0], [999.0, 0, -1.2], [0, 0, -999.0]]
        made += [(seed, [float(x) for x in p]) for p in points]
    for seed, point in made:
        if seed.startswith("p2p"):
            change = _set(("motion", "targets"), [point])
        elif seed.startswith("path"):
            def change(data, point=point):
                data["motion"]["waypoints"][1] = point
        else:
            def change(data, point=point):
                data["motion"]["u"] = [point[0] - data["motion"]["center"][0],
                                       point[1] - data["motion"]["center"][1],
                                       point[2] - data["motion"]["center"][2]]
        yield Case("physics", ["plan", PROBLEM, "-o", "x.csv", "-q"],
                   {PROBLEM: edited(ctx, seed, change).encode()}, timeout=240)
    for key in ("start", "end"):
        yield Case("physics", ["plan", PROBLEM, "-o", "x.csv", "-q"],
                   {PROBLEM: edited(ctx, "p2p_single_sec7",
                                    _set(("motion", key), [0.0, 0.0, 0.0])).encode()})


# ---------------------------------------------------------------- CSV input
def _csv_commands(rng, i):
    forms = [["check", PROBLEM, CSV, "--no-simulate"]] * 12 + [["check", PROBLEM, CSV]] * 4 \
        + [["simulate", PROBLEM, CSV]] * 3 + [["certify", PROBLEM, CSV, "--runs", "2",
                                                "--workers", "1"]]
    return forms[i % len(forms)]


def _csv_case(kind, rng, i, data, timeout=180):
    return Case(kind, _csv_commands(rng, i), {PROBLEM: CSV_PROBLEM[0], CSV: data},
                names=(CSV, PROBLEM), timeout=timeout)


CSV_PROBLEM = [b""]


def _lines(ctx):
    CSV_PROBLEM[0] = ctx["seeds"]["p2p_single_sec7"].encode()
    return ctx["csv"].decode().split("\n")


def csv_header(ctx):
    rng = ctx["rng"]
    lines = _lines(ctx)
    head = lines[0].split(",")
    ops = [lambda h: h[:3] + h[4:], lambda h: h[:-1],
           lambda h: [c if c != "t" else "time" for c in h], lambda h: h + ["t"],
           lambda h: [h[1], h[0]] + h[2:], lambda h: [c.upper() for c in h],
           lambda h: h + [""], lambda h: [" " + c for c in h], lambda h: [f'"{c}"' for c in h],
           lambda h: h[:1], lambda h: ["\ufeff" + h[0]] + h[1:], lambda h: ["t\x00"] + h[1:],
           lambda h: h + [f"c{k}" for k in range(100_000)], lambda h: h[:10] + h[10:][::-1],
           lambda h: [h[0], h[0]] + h[2:], lambda h: ["\x1b[2J"] + h[1:]]
    for i in range(50):
        op = ops[i % len(ops)]
        body = [",".join(op(list(head)))] + lines[1:]
        if i % 7 == 6:
            body = body[:1]
        if i == 10:
            body = [""]
        if i == 11:
            body = [lines[0]] + lines
        yield _csv_case("csv-header", rng, i, "\n".join(body).encode("utf-8", "surrogatepass"))


def csv_numbers(ctx):
    rng = ctx["rng"]
    lines = _lines(ctx)
    junk = ["nan", "NaN", "inf", "-inf", "1e308", "-1e308", "1e400", "", " ", "0x1p3", "1_0",
            "--1", "1e", "\u0661", "\uff11", "True", "+.5", "infinity", "nan(1)", "1e-400",
            "9" * 400, "1,5", "0." + "0" * 320 + "1", "-0", "1d3", "½"]
    for i in range(60):
        row = rng.randrange(1, len(lines) - 1)
        cells = lines[row].split(",")
        col = rng.randrange(len(cells)) if i % 3 else 0
        cells[col] = junk[i % len(junk)]
        body = lines[:row] + [",".join(cells)] + lines[row + 1:]
        yield _csv_case("csv-numbers", rng, i, "\n".join(body).encode())


def _time_tampered(lines, i, rng):
    rows = lines[1:-1] if lines[-1] == "" else lines[1:]
    k = rng.randrange(2, len(rows) - 2)
    t = lambda r: r.split(",", 1)                                    # noqa: E731
    op = i % 14
    if op == 0:
        rows = rows[:k] + [rows[k]] + rows[k:]
    elif op == 1:
        rows[k], rows[k + 1] = rows[k + 1], rows[k]
    elif op == 2:
        rows = rows[::-1]
    elif op == 3:
        rows[k] = f"{float(t(rows[k])[0]) + 0.0005!r}," + t(rows[k])[1]
    elif op == 4:
        rows[-1] = "1e308," + t(rows[-1])[1]
    elif op == 5:
        rows[0] = "-0.001," + t(rows[0])[1]
    elif op == 6:
        rows = [f"{0.5 + float(t(r)[0])!r}," + t(r)[1] for r in rows]
    elif op == 7:
        rows = [f"{2 * float(t(r)[0])!r}," + t(r)[1] for r in rows]
    elif op == 8:
        rows = rows[:k] + rows[k + 1:]
    elif op == 9:
        rows[k] = "nan," + t(rows[k])[1]
    elif op == 10:
        rows[k] = t(rows[k])[0] + "000000000000000000001," + t(rows[k])[1]
    elif op == 11:
        rows[-1] = "1e309," + t(rows[-1])[1]
    elif op == 12:
        rows[k] = "1e-400," + t(rows[k])[1]
    else:
        rows[k] = f"{float(t(rows[k])[0]) + 1e-7!r}," + t(rows[k])[1]
    return "\n".join([lines[0]] + rows) + "\n"


def csv_time(ctx):
    rng = ctx["rng"]
    lines = _lines(ctx)
    for i in range(56):
        yield _csv_case("csv-time", rng, i, _time_tampered(lines, i, rng).encode())


def csv_same_code(ctx):
    """check and simulate on the same malformed t: the same exit code."""
    rng = ctx["rng"]
    lines = _lines(ctx)
    for i in range(14):
        yield Case("csv-same-code", ["check", PROBLEM, CSV], {PROBLEM: CSV_PROBLEM[0],
                   CSV: _time_tampered(lines, i, rng).encode()}, names=(CSV, PROBLEM),
                   runner="pair", extra={"other": ["simulate", PROBLEM, CSV]}, timeout=180)


def csv_truncated(ctx):
    rng = ctx["rng"]
    raw = ctx["csv"]
    lines = _lines(ctx)
    for i in range(40):
        op = i % 6
        if op == 0:
            data = raw[:rng.randrange(len(raw))]
        elif op == 1:
            data = raw.rstrip(b"\n")
        elif op == 2:
            k = rng.randrange(1, len(lines) - 1)
            data = "\n".join(lines[:k] + [lines[k].rsplit(",", 3)[0]] + lines[k + 1:]).encode()
        elif op == 3:
            k = rng.randrange(1, len(lines) - 1)
            data = "\n".join(lines[:k] + [lines[k] + ",1"] + lines[k + 1:]).encode()
        elif op == 4:
            k = rng.randrange(1, len(lines) - 1)
            data = "\n".join(lines[:k] + [""] + lines[k:]).encode()
        else:
            data = "\n".join(lines[:rng.randrange(1, 4)]).encode()
        yield _csv_case("csv-truncated", rng, i, data)


def csv_junk(ctx):
    rng = ctx["rng"]
    raw = ctx["csv"]
    for i in range(50):
        op = i % 7
        at = rng.randrange(len(raw))
        if op == 0:
            data = raw[:at] + bytes(rng.randrange(256) for _ in range(rng.randrange(1, 50))) \
                + raw[at:]
        elif op == 1:
            data = raw[:at] + b"\x00" + raw[at:]
        elif op == 2:
            data = raw[:at] + b"\r" + raw[at:]
        elif op == 3:
            data = raw.decode().encode("utf-16")
        elif op == 4:
            import gzip
            data = gzip.compress(raw)
        elif op == 5:
            data = raw[:at] + b"\xff" + raw[at + 1:]
        else:
            data = raw[:at] + b"\n" + bytes(rng.randrange(256) for _ in range(1 << 20)) + raw[at:]
        yield _csv_case("csv-junk", rng, i, data)


def csv_huge(ctx):
    rng = ctx["rng"]
    lines = _lines(ctx)
    fields = ["1" * 10 ** 6, "1" * 10 ** 7, "0." + "0" * 10 ** 6 + "1", "-" + "9" * 10 ** 5,
              "1e" + "9" * 10 ** 5, " " * 10 ** 6 + "1"]
    for i in range(18):
        k = rng.randrange(1, len(lines) - 1)
        cells = lines[k].split(",")
        cells[i % len(cells)] = fields[i % len(fields)]
        data = "\n".join(lines[:k] + [",".join(cells)] + lines[k + 1:]).encode()
        yield _csv_case("csv-huge", rng, i, data)


# ---------------------------------------------------------------- library API
API_PRELUDE = """
import sys, math, numpy as np, planner
from pathlib import Path
prob = planner.load_problem('p.yaml')
robot = prob.robot
n = 100
t = np.linspace(0.0, 1.0, n)
p = np.tile(np.asarray(robot.home, float), (n, 1))
pdd = np.zeros((n, 3))
traj = planner.read_trajectory('traj.csv') if Path('traj.csv').exists() else None
"""

API_CALL = """
try:
{setup}
    value = {call}
except planner.InfeasibleError as exc:
    print('infeasible:', exc); sys.exit(0)     # a well-formed call, a motion refused
except (TypeError, ValueError) as exc:
    msg = str(exc).strip()
    if not msg or len(msg.splitlines()) != 1:
        print('unclear message:', repr(msg)); sys.exit(3)
    if {name!r} and {name!r} not in msg:
        print('the message does not name', {name!r}, ':', msg); sys.exit(5)
    print('refused:', type(exc).__name__, msg); sys.exit(0)
print('accepted'); sys.exit({accepted})
"""


def api_case(kind, ctx, call, setup="pass", name="", accept=False, planned=False):
    """A snippet calling the library; ``planned``: ``traj`` is a feasible plan."""
    prelude = API_PRELUDE + ("traj = planner.solve(prob, simulate=False).trajectory\n"
                             if planned else "")
    code = prelude + API_CALL.format(setup="    " + setup.replace("\n", "\n    "),
                                         call=call, name=name, accepted=0 if accept else 4)
    return Case(kind, code, {PROBLEM: ctx["seeds"]["p2p_single_sec7"].encode(),
                             CSV: ctx["csv"]}, runner="api", codes=(0,), timeout=120)


def api_solve(ctx):
    calls = ["planner.solve(None)", "planner.solve('p.yaml')", "planner.solve(Path('p.yaml'))",
             "planner.solve({})", "planner.solve(robot)", "planner.solve(42)",
             "planner.solve(prob.motion)", "planner.solve([prob])"]
    for c in calls:
        yield api_case("api-solve", ctx, c)
    setups = ["prob.motion = None", "prob.output = None", "prob.robot = None",
              "prob.output.rate = -1.0", "prob.output.rate = float('nan')",
              "prob.output.rate = 1e308", "prob.output.rate = '1000'",
              "prob.motion.targets = []", "prob.motion.targets = [[1e308, 0, 0]]",
              "prob.motion.targets = [[0, 0, 0]]", "prob.motion.targets = None",
              "prob.motion.start = [0, 0]", "prob.motion.start = 'x'",
              "prob.motion.objective = 'fastest'", "prob.motion.targets = [[0.5, 0, -1.2]] * 1000",
              "prob.motion.end = [float('inf'), 0, -1.2]", "prob.motion.type = 'periodic'",
              "prob.motion = planner.load_problem('p.yaml').output",
              "prob.output.lead_in = 'yes'", "prob.motion.targets = np.zeros((1, 3))",
              "prob.robot = planner.load_problem('p.yaml')"]
    for s in setups:
        yield api_case("api-solve", ctx, "planner.solve(prob)", setup=s)


def api_verify(ctx):
    bad = [("robot", "None"), ("robot", "'robot'"), ("robot", "prob"),
           ("t", "None"), ("t", "'t'"), ("t", "t[:-1]"), ("t", "t[::-1]"), ("t", "np.zeros(n)"),
           ("t", "np.full(n, np.nan)"), ("t", "t + 1j"),
           ("t", "t[:, None, None]"), ("t", "1.0"), ("t", "np.array(['a'] * n)"),
           ("t", "np.r_[t[:50], t[49:99]]"), ("t", "np.array([])"),
           ("p", "None"), ("p", "p.T"), ("p", "p[:, :2]"), ("p", "p[:-1]"), ("p", "p[:, :, None]"),
           ("p", "p + 1j"), ("p", "np.full((n, 3), np.nan)"),
           ("p", "'p'"), ("p", "p[0]"), ("p", "np.zeros((n, 4))"), ("p", "np.zeros((0, 3))"),
           ("p", "[[1, 2]] * n"), ("p", "np.full((n, 3), np.inf)"),
           ("pdd", "None"), ("pdd", "pdd.T"), ("pdd", "pdd[:1]"), ("pdd", "np.zeros((n, 2))"),
           ("pdd", "np.full((n, 3), np.nan)"), ("pdd", "{}"), ("pdd", "pdd + 1j"),
           ("pdd", "np.zeros((n, 3, 1))"), ("pdd", "'pdd'"), ]
    for name, expr in bad:
        args = {"robot": "robot", "t": "t", "p": "p", "pdd": "pdd", name: expr}
        call = f"planner.verify({args['robot']}, {args['t']}, {args['p']}, {args['pdd']})"
        check = name if name != "robot" else ""
        yield api_case("api-verify", ctx, call, name=check)
    for n_ in (1, 2, 3):
        yield api_case("api-verify", ctx, "planner.verify(robot, t[:k], p[:k], pdd[:k])",
                       setup=f"k = {n_}", accept=True)
    good = ["planner.verify(robot, t.tolist(), p.tolist(), pdd.tolist())",
            "planner.verify(robot, t, p.astype(np.float32), pdd)",
            "planner.verify(robot, t, p.astype(int), pdd)",
            "planner.verify(robot, t, p + 1e308, pdd)",
            "planner.verify(robot, t * 1e308, p, pdd)",
            "planner.verify(robot, t, p, pdd + 1e308)",
            "planner.verify(robot, t.astype(object), p.astype(object), pdd.astype(object))"]
    for call in good:
        yield api_case("api-verify", ctx, call, accept=True)


def api_export(ctx):
    calls = [("planner.export_csv(robot, traj, 'x.csv', rate={})", r)
             for r in ("0", "-1", "float('nan')", "float('inf')", "'1000'", "None", "1e9",
                       "True", "1e-300", "[1000]", "1j", "np.array([1000, 2000])")]
    calls += [("planner.export_csv(None, traj, 'x.csv')", None),
              ("planner.export_csv(robot, None, 'x.csv')", None),
              ("planner.export_csv(robot, 'traj.csv', 'x.csv')", None),
              ("planner.export_csv(robot, np.zeros((3, 3)), 'x.csv')", None),
              ("planner.export_csv(prob, traj, 'x.csv')", None),
              ("planner.export_csv(robot, traj, None)", None),
              ("planner.export_csv(robot, traj, 3)", None),
              ("planner.export_csv(robot, traj, '')", None),
              ("planner.export_csv(robot, traj, 'nothere/deep/x.csv')", None),
              ("planner.export_csv(robot, traj, 'x\\0.csv')", None),
              ("planner.export_csv(robot, traj, b'x.csv')", None),
              ("planner.export_csv(robot, traj, ['x.csv'])", None),
              ("planner.export_csv(robot, traj.evaluate, 'x.csv')", None),
              ("planner.export_csv(robot, traj, 'x.csv', force='no')", None)]
    for form, r in calls:
        yield api_case("api-export", ctx, form.format(r) if r else form, planned=True)
    accepted = ["planner.export_csv(robot, traj, 'x.csv', rate=10)",
                "planner.export_csv(robot, traj, 'x.csv', rate=100000, simulate=False)",
                "planner.export_csv(robot, traj, Path('y.csv'), simulate=False)"]
    for call in accepted:
        yield api_case("api-export", ctx, call, accept=True, planned=True)
    # a trajectory that is not at rest at its ends, one that leaves the workspace
    yield api_case("api-export", ctx, "planner.export_csv(robot, moved, 'x.csv')",
                   setup="moved = planner.Sampled(traj.knots, traj.p, traj.v + 0.1, traj.a)",
                   planned=False)
    yield api_case("api-export", ctx, "planner.export_csv(robot, moved, 'x.csv')",
                   setup="moved = planner.Sampled(traj.knots, traj.p * 100, traj.v, traj.a)")


def api_sample(ctx):
    rates = ["0", "-1", "float('nan')", "float('inf')", "-float('inf')", "None", "'x'",
             "[1000]", "1e12", "1j", "np.float64('nan')", "np.array([1, 2])",
             "{}", "b'1000'", "1e308", "5e-324"]
    for r in rates:
        yield api_case("api-sample", ctx, f"traj.sample({r})")
    yield api_case("api-sample", ctx, "traj.sample(True)")
    for arg in ("None", "'x'", "float('nan')", "[[0.1, 0.2]]", "np.zeros((2, 2))", "1j",
                "np.array([0.1, float('nan')])", "object()"):
        yield api_case("api-sample", ctx, f"traj({arg})")
    for arg in ("0.1", "1e308", "-1.0", "[0.0, 0.5]", "np.linspace(0, 1, 5)"):
        yield api_case("api-sample", ctx, f"traj({arg})", accept=True)
    for arg in ("10", "np.int64(1000)", "1000.0", "1e-300"):
        yield api_case("api-sample", ctx, f"traj.sample({arg})", accept=True)


# ---------------------------------------------------------------- names, init, usage
def names(ctx):
    """Problem files that are not what they seem, or have hostile names."""
    seed = ctx["seeds"]["p2p_single_sec7"]
    import codecs
    forms = {"nothere.yaml": None, "d": None, "ff": None, "sock": None, "zerodev": None,
             "nulldev": None, "loop1": None, "todir": None, "file.txt/p.yaml": None,
             "big.yaml": b"# " + b"x" * (2 << 20) + b"\n", "empty.yaml": b"",
             "comments.yaml": b"# nothing\n# here\n", "png.yaml": b"\x89PNG\r\n\x1a\n" * 10,
             "utf16.yaml": seed.encode("utf-16"), "bom.yaml": codecs.BOM_UTF8 + seed.encode(),
             "crlf.yaml": seed.replace("\n", "\r\n").encode(),
             "cr.yaml": seed.replace("\n", "\r").encode(), "p\nq.yaml": seed.encode(),
             "\x1b[2J.yaml": seed.encode(), "-": seed.encode(), "multi.yaml":
             (seed + "\n---\n" + seed).encode(), "scalar.yaml": b"3\n", "list.yaml": b"[1]\n",
             "nul.yaml": b"robot: {mass: 2}\x00\n", "latin1.yaml": "# caf\xe9\n".encode("latin-1")
             + seed.encode()}
    for name, data in forms.items():
        files = {PROBLEM: seed.encode()}
        if data is not None:
            files[name] = data
        shown = (name.encode("unicode_escape").decode(), repr(name)[1:-1], name[:8])
        for command in ("validate", "plan"):
            yield Case("names", [command, name, "-o", "x.csv", "-q"] if command == "plan"
                       else [command, name], files, setup=_special, names=shown, timeout=120)


def init_usage(ctx):
    """init's options and the usage errors of every command: one line on exit 2."""
    argvs = [["init", "--example", x] for x in ("", "../../etc/passwd", "nothere", "\x1b[2J",
                                                  "circle_sec7.yaml", "a" * 5000, "CIRCLE_SEC7",
                                                  " circle_sec7", "/etc/passwd", "__init__")]
    argvs += [["init", "--layout", "foo"], ["init", "--list", "--example", "x"],
              ["init", "--motion", "path", "--layout", "general"], ["init", "extra"],
              ["init", "--list", "--layout", "general"], ["plan"], ["plan", PROBLEM, "--bogus"],
              ["check", PROBLEM], ["validate"], ["validate", PROBLEM, PROBLEM],
              ["reach", PROBLEM, "--step", "abc"], ["reach", PROBLEM, "--workers", "0"],
              ["certify", PROBLEM, CSV, "--runs", "0"], ["certify", PROBLEM, CSV, "--seed", "-1"],
              ["simulate", PROBLEM, CSV, "--mass", "abc"], ["animate", PROBLEM, CSV],
              ["animate", PROBLEM, CSV, "-o", "x.gif", "--fps", "abc"], ["nothing"],
              ["plan", PROBLEM, "-o"], ["plan", "--json"], ["validate", "--json"],
              ["sweep", "s.yaml"], ["workspace"], ["--bogus"]]
    argvs += [["animate", PROBLEM, CSV, "-o", "x.html", "--fps", f, "--speed", s]
              for f, s in (("nan", "1"), ("inf", "1"), ("0", "1"), ("-1", "1"), ("1e308", "1"),
                           ("25", "nan"), ("25", "0"), ("25", "-1"), ("25", "1e-308"),
                           ("1e-308", "1"), ("25", "1e308"))]
    argvs += [["simulate", PROBLEM, CSV, opt, v] for opt, v in
              (("--mass", "nan"), ("--mass", "-1"), ("--mass", "1e308"), ("--lag", "inf"),
               ("--lag", "-1"), ("--damping", "nan"), ("--stiffness", "0"),
               ("--stiffness", "1,2"), ("--com-offset", "1e308,0,0"),
               ("--length-error", "nan,0,0,0,0,0"), ("--tolerance", "-1"),
               ("--stiffness", "1e308"))]
    files = {PROBLEM: ctx["seeds"]["p2p_single_sec7"].encode(), CSV: ctx["csv"]}
    for argv in argvs:
        yield Case("init-usage", argv, files, names=("planner", PROBLEM, CSV, "--"),
                   timeout=180)


GENERATORS = {
    "parser-unprintable": parser_unprintable, "parser-tags": parser_tags,
    "parser-bigint": parser_bigint, "parser-nesting": parser_nesting,
    "parser-shape": parser_shape, "parser-newline-keys": parser_newline_keys,
    "parser-misspelt": parser_misspelt, "parser-huge-values": parser_huge_values,
    "work-limits": work_limits, "work-plan": work_plan, "work-reach": work_reach,
    "work-sweep": work_sweep, "out-plan": out_plan, "out-file": out_file,
    "out-other": out_other, "signals": signals, "races": races, "physics": physics,
    "csv-header": csv_header, "csv-numbers": csv_numbers, "csv-time": csv_time,
    "csv-same-code": csv_same_code, "csv-truncated": csv_truncated, "csv-junk": csv_junk,
    "csv-huge": csv_huge, "api-solve": api_solve, "api-verify": api_verify,
    "api-export": api_export, "api-sample": api_sample, "names": names,
    "init-usage": init_usage,
}
