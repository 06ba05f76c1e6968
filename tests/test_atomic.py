"""The atomic writer (planner.files.atomic): all files or none, never a half-written
one, the refusals, and a run's files put in place together."""

import os

import pytest

from planner.files import atomic
from planner.files.atomic import GUARD, Outputs, atomic_write


def names(folder) -> list:
    return sorted(p.name for p in folder.iterdir())


def test_writes_every_file_and_leaves_no_temporary_one(tmp_path):
    atomic_write([(tmp_path / "a.txt", lambda fh: fh.write("a\n")),
                  (tmp_path / "b.txt", lambda fh: fh.write("b\n"))])
    assert names(tmp_path) == ["a.txt", "b.txt"]
    assert (tmp_path / "a.txt").read_text() == "a\n" and (tmp_path / "b.txt").read_text() == "b\n"
    atomic_write([(tmp_path / "c.bin", lambda fh: fh.write(b"\x00\x01"))], binary=True)
    assert (tmp_path / "c.bin").read_bytes() == b"\x00\x01"
    assert not GUARD.temps


def test_a_failing_writer_leaves_the_old_files_and_nothing_else(tmp_path):
    (tmp_path / "a.txt").write_text("old a\n")

    def half(fh):
        fh.write("half of b")
        raise RuntimeError("the writer failed")

    with pytest.raises(RuntimeError, match="the writer failed"):
        atomic_write([(tmp_path / "a.txt", lambda fh: fh.write("new a\n")),
                      (tmp_path / "b.txt", half)])
    assert names(tmp_path) == ["a.txt"] and (tmp_path / "a.txt").read_text() == "old a\n"


def test_a_failed_rename_puts_back_the_files_already_replaced(tmp_path, monkeypatch):
    (tmp_path / "a.txt").write_text("old a\n")
    real = os.replace

    def replace(src, dst):
        if str(dst).endswith("b.txt"):
            raise PermissionError(13, "Permission denied")
        real(src, dst)

    monkeypatch.setattr(atomic.os, "replace", replace)
    with pytest.raises(PermissionError) as info:
        atomic_write([(tmp_path / "a.txt", lambda fh: fh.write("new a\n")),
                      (tmp_path / "b.txt", lambda fh: fh.write("b\n"))])
    assert info.value.filename == str(tmp_path / "b.txt")      # the target, not a temp
    assert names(tmp_path) == ["a.txt"] and (tmp_path / "a.txt").read_text() == "old a\n"


def test_refuses_a_folder_a_link_and_a_fifo_before_writing_anything(tmp_path):
    (tmp_path / "a.txt").write_text("old\n")
    (tmp_path / "dir").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "a.txt")
    os.mkfifo(tmp_path / "fifo")
    for name, error in (("dir", IsADirectoryError), ("link", OSError), ("fifo", OSError)):
        with pytest.raises(error) as info:
            atomic_write([(tmp_path / "a.txt", lambda fh: fh.write("new\n")),
                          (tmp_path / name, lambda fh: fh.write("x"))])
        assert info.value.filename == str(tmp_path / name)
    assert (tmp_path / "a.txt").read_text() == "old\n"
    assert names(tmp_path) == ["a.txt", "dir", "fifo", "link"]


def test_inside_outputs_the_renames_wait_for_the_end_of_the_block(tmp_path):
    with Outputs() as outputs:
        outputs.folder(tmp_path / "new" / "x.txt")
        atomic_write([(tmp_path / "new" / "x.txt", lambda fh: fh.write("x\n"))])
        assert names(tmp_path / "new") != ["x.txt"]             # still a temporary file
    assert names(tmp_path / "new") == ["x.txt"]


def test_an_error_in_the_block_writes_nothing_and_removes_the_folders_made(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with Outputs() as outputs:
            outputs.folder(tmp_path / "new" / "x.txt")
            atomic_write([(tmp_path / "new" / "x.txt", lambda fh: fh.write("x\n"))])
            raise KeyboardInterrupt
    assert names(tmp_path) == [] and not GUARD.temps and not GUARD.dirs


def test_sidecar_target_folder_leaves_the_old_csv(tmp_path):
    """A folder where the sidecar goes is refused before anything is replaced."""
    target = tmp_path / "x.csv"
    target.write_text("old\n")
    (tmp_path / "x.csv.json").mkdir()
    with pytest.raises(IsADirectoryError):
        atomic_write([(target, lambda fh: fh.write("new\n")),
                      (tmp_path / "x.csv.json", lambda fh: fh.write("{}\n"))])
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.csv", "x.csv.json"]


@pytest.mark.parametrize("kind", ["dangling link", "link to a file", "fifo", "folder"])
def test_a_lock_name_that_is_no_regular_file_is_refused_and_nothing_is_made(tmp_path, kind):
    out, elsewhere = tmp_path / "out", tmp_path / "elsewhere"
    out.mkdir()
    elsewhere.mkdir()
    lock = out / ".x.csv.lock"
    if kind == "dangling link":
        lock.symlink_to(elsewhere / "made-by-the-lock")
    elif kind == "link to a file":
        (elsewhere / "user.txt").write_text("mine\n")
        lock.symlink_to(elsewhere / "user.txt")
    elif kind == "fifo":
        os.mkfifo(lock)
    else:
        lock.mkdir()
    with pytest.raises(OSError) as err:
        atomic_write([(out / "x.csv", lambda fh: fh.write("t\n"))])
    assert err.value.filename == str(out / "x.csv")
    assert names(out) == [".x.csv.lock"] and not GUARD.temps
    assert sorted(p.name for p in elsewhere.iterdir()) == (
        ["user.txt"] if kind == "link to a file" else [])
    if kind == "link to a file":
        assert (elsewhere / "user.txt").read_text() == "mine\n"


def test_a_held_lock_is_waited_for_then_refused_and_a_signal_ends_the_wait(tmp_path, monkeypatch):
    """The lock is a filelock.FileLock (flock): another holder (here a second
    descriptor) makes the commit wait LOCK_TIMEOUT, then a TimeoutError names
    the target; a signal that arrives meanwhile ends the wait at once."""
    import signal
    import threading
    target = tmp_path / "x.csv"
    held = atomic.take_lock(tmp_path / ".x.csv.lock", target)
    try:
        monkeypatch.setattr(atomic, "LOCK_TIMEOUT", 0.2)
        with pytest.raises(TimeoutError) as err:
            atomic_write([(target, lambda fh: fh.write("t\n"))])
        assert err.value.filename == str(target) and "held its lock .x.csv.lock" in str(err.value)
        monkeypatch.setattr(atomic, "LOCK_TIMEOUT", 30.0)
        timer = threading.Timer(0.2, lambda: GUARD.pending.append(signal.SIGTERM))
        timer.start()
        try:
            with pytest.raises(KeyboardInterrupt):
                atomic.take_lock(tmp_path / ".x.csv.lock", target)
        finally:
            timer.join()
            GUARD.pending.clear()
    finally:
        held.release()
    assert names(tmp_path) == [".x.csv.lock"] and not GUARD.temps
    atomic_write([(target, lambda fh: fh.write("t\n"))])       # the lock is removed after
    assert names(tmp_path) == ["x.csv"]


def _bag(target):
    """A folder built the way planner.export.ros2 builds a bag, committed
    onto ``target`` (:func:`planner.files.atomic.commit_folder`)."""
    with atomic.staging_folder(target) as staging:
        built = staging / target.name
        built.mkdir()
        (built / "bag.db3").write_text("rows\n")
        atomic.commit_folder(built, target, staging)


def test_a_new_folder_committed_inside_outputs_waits_for_the_block(tmp_path):
    """planner plan --format ros2-bag: the bag is put in place with the CSV."""
    target = tmp_path / "bag"
    with Outputs():
        _bag(target)
        assert not target.exists()
        atomic_write([(tmp_path / "a.csv", lambda fh: fh.write("a\n"))])
        staged = names(tmp_path)
        assert len(staged) == 2 and all(n.endswith(".tmp") for n in staged)
        assert any(n.startswith(".bag.") and (tmp_path / n / "bag.db3").is_file()
                   for n in staged)
    assert names(tmp_path) == ["a.csv", "bag"] and names(target) == ["bag.db3"]
    assert not GUARD.temps


def test_a_failing_block_leaves_no_part_of_a_folder_committed_inside_it(tmp_path):
    with pytest.raises(RuntimeError, match="the export failed"):
        with Outputs():
            atomic_write([(tmp_path / "a.csv", lambda fh: fh.write("a\n"))])
            _bag(tmp_path / "bag")
            raise RuntimeError("the export failed")
    assert names(tmp_path) == [] and not GUARD.temps


def test_a_failed_rename_removes_the_new_folder_again(tmp_path, monkeypatch):
    """The folder renamed first, then the CSV's rename fails: neither is left."""
    real = os.replace

    def failing(src, dst):
        if str(dst).endswith("a.csv"):
            raise OSError(28, "No space left on device")
        return real(src, dst)

    monkeypatch.setattr(atomic.os, "replace", failing)
    with pytest.raises(OSError, match="No space left"):
        with Outputs():
            _bag(tmp_path / "bag")
            atomic_write([(tmp_path / "a.csv", lambda fh: fh.write("a\n"))])
    assert names(tmp_path) == [] and not GUARD.temps
