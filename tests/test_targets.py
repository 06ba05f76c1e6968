"""planner.files.targets: output paths judged before any work, pictures written whole."""

import os
from pathlib import Path

import pytest

from planner.errors import InputError
from planner.files.targets import PathError, Target, validate_outputs, write_figure, write_plot


def refusal(target, inputs=None, others=()) -> str:
    with pytest.raises(PathError) as info:
        validate_outputs([*others, target], inputs=inputs)
    return str(info.value)


def test_a_new_file_and_a_missing_last_folder_pass(tmp_path):
    validate_outputs([Target(str(tmp_path / "x.csv"), ("--output",), explicit=True),
                   Target(str(tmp_path / "new" / "x.png"), ("--plot",), explicit=True)])
    assert os.listdir(tmp_path) == []                       # judged, nothing made


def test_the_refusals_name_the_key_and_the_whole_path(tmp_path):
    (tmp_path / "dir").mkdir()
    (tmp_path / "file").write_text("x")
    (tmp_path / "link").symlink_to(tmp_path / "file")
    os.mkfifo(tmp_path / "fifo")
    cases = {"dir": "is a folder, not a file", "link": "is a symbolic link",
             "fifo": "is a FIFO, not a regular file", "file/x.csv": "is a file, not a folder",
             "a/b/x.csv": "does not exist (only a missing last folder", "dir/": "names a folder"}
    for name, words in cases.items():
        path = str(tmp_path / name) + ("/" if name.endswith("/") else "")
        text = refusal(Target(path, ("--output",), explicit=True))
        assert text.startswith(f"--output = {path!r}: ") and words in text, text
    text = refusal(Target("a\0b", ("output", "csv"), file="p.yaml"))
    assert text == "p.yaml: output.csv = 'a\\x00b': contains a NUL byte"


def test_an_input_and_a_repeated_output_are_refused(tmp_path):
    problem = tmp_path / "p.yaml"
    problem.write_text("x")
    os.link(problem, tmp_path / "hard.yaml")
    text = refusal(Target(str(tmp_path / "hard.yaml"), ("--output",), explicit=True),
                   inputs={"the problem file": str(problem)})
    assert "is the problem file: it would be overwritten" in text
    csv = Target(str(tmp_path / "x.csv"), ("--output",), explicit=True)
    text = refusal(Target(str(tmp_path / "x.csv.json"), ("--plot",), explicit=True),
                   others=[csv, csv.sidecar()])
    assert "is the sidecar of --output" in text
    text = refusal(Target(str(tmp_path / "x.csv"), ("--plot",), explicit=True), others=[csv])
    assert "is the same file as --output" in text


def test_a_default_path_says_so_and_may_lack_several_folders(tmp_path):
    target = Target(str(tmp_path / "a" / "b" / "x.csv"), ("--output",), note="the default")
    validate_outputs([target])
    (tmp_path / "dir").mkdir()
    text = refusal(Target(str(tmp_path / "dir"), ("--output",), note="the default"))
    assert text.endswith("is a folder, not a file (the default)")


def test_a_picture_that_cannot_be_drawn_writes_nothing(tmp_path):
    def broken(fh):
        fh.write(b"half")
        raise RuntimeError("no font\nmore")

    with pytest.raises(InputError) as info:
        write_plot(str(tmp_path / "new" / "x.png"), broken)
    assert info.value.key == ("--plot",)
    assert str(info.value.message) == ("the picture could not be drawn: RuntimeError: no font; "
                                       "nothing written")
    assert os.listdir(tmp_path) == []                       # the folder made is gone too
    write_figure(str(tmp_path / "x.png"), lambda fh: fh.write(b"\x89PNG"))
    assert Path(tmp_path / "x.png").read_bytes() == b"\x89PNG"
