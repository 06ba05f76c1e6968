"""The cases of issue 28 (``planner export`` and ``planner plan --format``)
for benchmarks/hostile.py.

Each kind is a family of bad input the issue names -- an unknown format, a
tolerance <= 0 or not finite, options the format does not take, joint names
of the wrong length, an output onto an input or onto the CSV ``plan``
writes, special files and missing folders as outputs -- plus the one
refusal that is not bad input (a PVT table the elastic gate refuses: exit
1) and a few runs that must succeed.  The harness's contract does the rest:
exit 2 is one line naming the option or key, and a run that fails leaves
no new file (for ``plan``: not even the CSV).
"""

from __future__ import annotations

import os
from pathlib import Path

from hostile_cases import CSV, PROBLEM, Case, _special

SIDE = CSV + ".json"
SIDECAR = b'{"certificate": "keep me"}\n'
FORMATS = ("csv", "pvt", "ros2-mcap", "ros2-bag")


def _files(ctx, problem=None) -> dict:
    return {PROBLEM: problem or ctx["seeds"]["p2p_single_sec7"].encode(), CSV: ctx["csv"],
            SIDE: SIDECAR}


def _kept(*names):
    """An ``after`` check: each input file still holds what it held."""
    def after(folder):
        broken = []
        for name in names:
            path = Path(folder) / name
            if not path.exists():
                broken.append(f"{name} is gone")
            elif name == SIDE and path.read_bytes() != SIDECAR:
                broken.append(f"{name} was overwritten")
        return broken
    return after


def _export(fmt, out, *more):
    return ["export", PROBLEM, CSV, "--format", fmt, "-o", out, *more]


def _plan(*more, csv="x.csv"):
    return ["plan", PROBLEM, "-o", csv, "-q", *more]


def formats(ctx):
    """Unknown formats, for both commands: exit 2 naming --format."""
    for fmt in ("nope", "PVT", "", "csv,pvt", "ros2", "mcap", "pvt ", "\x1b[2J", "p" * 300):
        for argv in (_export(fmt, "x.out"), _plan("--format", fmt)):
            yield Case("r4-export-format", argv, _files(ctx), names=("--format",), codes=(2,),
                       timeout=120)


def tolerances(ctx):
    """--tolerance <= 0, not finite, not a number: exit 2 naming it."""
    for value in ("0", "-0", "-1", "-1e-9", "nan", "inf", "-inf", "1e400", "abc", "", "0x1"):
        for argv in (_export("pvt", "x.pvt.csv", "--tolerance", value),
                     _plan("--format", "pvt", "--tolerance", value)):
            yield Case("r4-export-tolerance", argv, _files(ctx), names=("--tolerance",),
                       codes=(2,), timeout=120)


def options(ctx):
    """An option the format does not take, and plan's own rules."""
    wrong = [("csv", "--side", "motor"), ("csv", "--tolerance", "1e-4"),
             ("pvt", "--topic", "/x"), ("pvt", "--frame-id", "base"),
             ("ros2-mcap", "--tolerance", "1e-4"), ("ros2-bag", "--tolerance", "1e-6")]
    for fmt, option, value in wrong:
        for argv in (_export(fmt, "x.out", option, value), _plan("--format", fmt, option, value)):
            yield Case("r4-export-options", argv, _files(ctx), names=(option,), codes=(2,),
                       timeout=120)
    for argv, names in ((_plan("--tolerance", "1e-4"), ("--tolerance",)),
                        (_plan("--format", "csv", "--export-output", "y.csv"),
                         ("--export-output",)),
                        (_plan("--format", "pvt", "--force"), ("--force",)),
                        (_plan("--format", "ros2-mcap", csv="-"), ("--output",)),
                        (_plan("--format", "pvt", "--side", "left"), ("--side",)),
                        (_export("pvt", "-"), ("--output",)),
                        (_plan("--format", "pvt", "--export-output", "-"),
                         ("--export-output",))):
        yield Case("r4-export-options", argv, _files(ctx), names=names, codes=(2,),
                   timeout=120)


def joint_names(ctx):
    """robot.winch.joint_names of the wrong length or repeated: exit 2 at
    the key when the problem file is read, before any work."""
    text = ctx["seeds"]["p2p_single_sec7"]
    anchor = "    drum_radius: 0.05 "
    for names in ("[a, b]", "[a, b, c, d]", "[]", "[a, a, b]", "[a, '', b]", "a",
                  "[a, b, [c]]"):
        problem = text.replace(anchor, f"    joint_names: {names}\n{anchor}", 1).encode()
        for argv in (_export("ros2-mcap", "x.mcap"), _export("ros2-bag", "x_bag"),
                     _plan("--format", "ros2-bag"), _plan("--format", "pvt")):
            yield Case("r4-export-joint-names", argv, _files(ctx, problem), key="joint_names",
                       codes=(2,), timeout=120)


def onto(ctx):
    """Outputs onto the problem file, the CSV and its sidecar (read by
    export, written by plan), through other spellings and links; plan's
    default export (beside its CSV) where a link or a folder stands."""
    def links(folder):
        f = Path(folder)
        os.link(f / CSV, f / "hard.csv")
        os.link(f / PROBLEM, f / "hardp.csv")
        os.symlink(PROBLEM, f / "toproblem.pvt.csv")
        os.symlink(CSV, f / "tocsv.mcap")
        os.symlink(PROBLEM, f / "z.pvt.csv")        # the defaults of plan -o z.csv
        os.symlink(CSV, f / "z.mcap")
        os.mkdir(f / "z_bag")
    names = ("--output", "--export-output")
    for fmt in FORMATS:
        for out in (PROBLEM, "./" + PROBLEM, CSV, "./" + CSV, SIDE, "hard.csv",
                    "toproblem.pvt.csv", "tocsv.mcap"):
            yield Case("r4-export-onto", _export(fmt, out), _files(ctx), setup=links,
                       names=names, codes=(2,), timeout=120, extra={"after": _kept(SIDE)})
    for fmt in FORMATS[1:]:
        for csv, out in ((CSV, CSV), (CSV, SIDE), ("y.csv", "y.csv"), ("y.csv", "y.csv.json"),
                         ("y.csv", PROBLEM), ("y.csv", "./" + PROBLEM),
                         ("y.csv", "toproblem.pvt.csv"), ("y.csv", "hardp.csv"),
                         ("z.csv", None)):
            more = [] if out is None else ["--export-output", out]
            yield Case("r4-export-onto", _plan("--format", fmt, *more, csv=csv), _files(ctx),
                       setup=links, names=names, codes=(2,), timeout=120,
                       extra={"after": _kept(SIDE)})
        # a file plan does not read (a link to the CSV it does not read) is
        # replaced like any earlier output; a bag is never written over a file
        yield Case("r4-export-onto", _plan("--format", fmt, "--export-output", "hard.csv",
                                           csv="y.csv"), _files(ctx), setup=links,
                   names=names, codes=(2,) if fmt == "ros2-bag" else (0,), timeout=120,
                   extra={"after": _kept(SIDE, CSV)})
    for fmt in ("ros2-bag",):
        for out in ("file.txt", "hard.csv", "d"):
            yield Case("r4-export-onto", _export(fmt, out), _files(ctx), setup=_special,
                       names=names, codes=(2,), timeout=120)


#: Outputs that are special files, missing folders or not file names.
SPECIAL = ["/dev/null", "nulldev", "zerodev", "fulldev", "/dev/stdout", "/dev/fd/1", "ff",
           "sock", "dangling.csv", "tofile.csv", "todir", "d", "d/", ".", "", " ",
           "new1/new2/x.out", "file.txt/x.out", "ro/x.out", "a" * 300 + ".out",
           "side.csv.json", "link.csv.json"]


def special(ctx):
    """Devices, a FIFO, a socket, links, folders, missing folders."""
    names = ("--output", "--export-output")
    for out in SPECIAL:
        for fmt in ("pvt", "ros2-mcap", "ros2-bag"):
            yield Case("r4-export-special", _export(fmt, out), _files(ctx), setup=_special,
                       names=names, timeout=120)
        yield Case("r4-export-special", _plan("--format", "pvt", "--export-output", out),
                   _files(ctx), setup=_special, names=names, timeout=120)


def refusals_and_runs(ctx):
    """A PVT table 0.1 rad loose (the gate refuses it: exit 1, nothing
    written, for plan not the CSV either), and runs that succeed."""
    for argv in (_export("pvt", "x.pvt.csv", "--tolerance", "0.1"),
                 _plan("--format", "pvt", "--tolerance", "0.1"),
                 _plan("--format", "pvt", "--tolerance", "0.1", "--plot", "x.png")):
        yield Case("r4-export-runs", argv, _files(ctx), codes=(1,), timeout=180)
    good = [_export("pvt", "x.pvt.csv"), _export("csv", "copy.csv"),
            _export("ros2-mcap", "new/x.mcap", "--side", "motor"),
            _export("ros2-bag", "x_bag", "--topic", "/t", "--frame-id", "base"),
            _plan("--format", "pvt"), _plan("--format", "ros2-bag", "--json"),
            _plan("--format", "ros2-mcap", "--export-output", "new/y.mcap"),
            _plan("--format", "csv")]
    for argv in good:
        yield Case("r4-export-runs", argv, _files(ctx), codes=(0,), timeout=180)


GENERATORS = {
    "r4-export-format": formats, "r4-export-tolerance": tolerances,
    "r4-export-options": options, "r4-export-joint-names": joint_names,
    "r4-export-onto": onto, "r4-export-special": special,
    "r4-export-runs": refusals_and_runs,
}
