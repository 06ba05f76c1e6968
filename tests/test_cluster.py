"""The Dask cluster of the parallel commands: the local cluster's workers and
their environment, and what goes wrong before the first task (a scheduler
that never answers, a malformed Dask configuration, no temporary folder, a
signal) as one line and exit 2 or 130, nothing left behind."""

import glob
import json
import os
import resource
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import dask
import pytest

from planner.cluster import dask_client
from planner.errors import InputError

ROOT = Path(__file__).resolve().parent.parent
SEC7 = str(ROOT / "problems" / "p2p_single_sec7.yaml")
SWEEP = str(ROOT / "docs" / "studies" / "radius_mass_sec7.yaml")


def _environ():
    return {k: os.environ.get(k) for k in ("MALLOC_TRIM_THRESHOLD_", "OMP_NUM_THREADS")}


def test_a_local_cluster_has_its_workers_without_dasks_malloc_trim_threshold(tmp_path):
    with dask.config.set({"temporary-directory": str(tmp_path)}):
        with dask_client(workers=1) as client:
            seen = client.run(_environ)
            threads = {w["nthreads"] for w in client.scheduler_info()["workers"].values()}
            assert len(os.listdir(tmp_path)) == 1          # its scratch folder
    assert len(seen) == 1 and threads == {1}
    (env,) = seen.values()
    # Unset (glibc's dynamic mmap threshold), unless this process has it set.
    assert env["MALLOC_TRIM_THRESHOLD_"] == os.environ.get("MALLOC_TRIM_THRESHOLD_")
    assert env["OMP_NUM_THREADS"] == os.environ.get("OMP_NUM_THREADS", "1")   # Dask's kept
    assert os.listdir(tmp_path) == []                      # removed with the cluster


# ------------------------------------------------------------------ helpers
def _env(**extra):
    """This environment without Dask configuration, plus ``extra``."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("DASK_")}
    return {**env, "PYTHONPATH": str(ROOT), **extra}


def _preexec(file_size=None):
    """SIGINT as at a terminal (a background job would have it ignored);
    a file size limit (``ulimit -f``) when given."""
    def setup():
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        if file_size is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE,
                               (file_size, resource.getrlimit(resource.RLIMIT_FSIZE)[1]))
    return setup


def _planner(*args, env=None, file_size=None, timeout=120):
    """``python -m planner ARGS`` run to its end: (exit code, stdout, stderr)."""
    res = subprocess.run([sys.executable, "-m", "planner", *map(str, args)], cwd=ROOT,
                         capture_output=True, text=True, env=env or _env(),
                         preexec_fn=_preexec(file_size), timeout=timeout)
    return res.returncode, res.stdout, res.stderr


@pytest.fixture(scope="module")
def csv(quick_csv):
    """A CSV to certify: the plan of problems/p2p_single_sec7.yaml (planned
    once for the run, conftest; this module's copy)."""
    return str(quick_csv)


def _command(name, csv, tmp_path):
    """The arguments of ``sweep``, ``certify`` or ``reach``, small."""
    return {"sweep": ["sweep", SWEEP, "-o", tmp_path / "s.csv"],
            "certify": ["certify", SEC7, csv, "--runs", "8"] if csv else None,
            "reach": ["reach", SEC7, "--step", "0.2", "--extent", "0.2",
                      "-o", tmp_path / "r.csv"]}[name]


# ------------------------------------------------------------------ a silent scheduler
@pytest.fixture
def silent_scheduler():
    """The address of a server that accepts every connection and never says a word."""
    server = socket.create_server(("127.0.0.1", 0))
    server.settimeout(0.1)
    stop, accepted = threading.Event(), []

    def serve():
        while not stop.is_set():
            try:
                accepted.append(server.accept()[0])
            except OSError:              # the timeout: look at stop again
                pass

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    stop.set()
    thread.join()
    for conn in accepted:
        conn.close()
    server.close()


def test_a_scheduler_that_never_answers_is_bad_input_after_the_connect_timeout(
        silent_scheduler):
    """Dask's own connect timeout bounds the TCP connection, not the handshake."""
    start = time.monotonic()
    with pytest.raises(InputError) as err:
        with dask_client(silent_scheduler, connect_timeout=1):
            pass
    assert time.monotonic() - start < 30                   # does not hang
    assert err.value.key == ("--scheduler",) and err.value.value == silent_scheduler
    assert "cannot reach the Dask scheduler: no answer within 1 s" in str(err.value)


@pytest.mark.parametrize("command", ["sweep", "certify"])
def test_sweep_and_certify_exit_2_on_a_scheduler_that_never_answers(silent_scheduler, csv,
                                                                     tmp_path, command):
    code, out, err = _planner(*_command(command, csv, tmp_path), "--scheduler",
                              silent_scheduler, "--connect-timeout", "1", timeout=60)
    assert code == 2, (out, err)
    assert err.splitlines() == [f"planner: --scheduler = '{silent_scheduler}': cannot reach "
                                "the Dask scheduler: no answer within 1 s (--connect-timeout)"]


def test_the_connect_timeout_is_bounded(tmp_path):
    code, out, err = _planner(*_command("sweep", None, tmp_path), "--connect-timeout", "0")
    assert code == 2 and len(err.splitlines()) == 1 and "--connect-timeout" in err


# ------------------------------------------------------------------ Dask's configuration
@pytest.mark.parametrize("command", ["sweep", "certify", "reach"])
def test_a_malformed_dask_configuration_file_is_one_line_naming_it(csv, tmp_path, command):
    folder = tmp_path / "dask"
    folder.mkdir()
    (folder / "bad.yaml").write_text("distributed:\n  a: [\n")
    code, out, err = _planner(*_command(command, csv, tmp_path), "--json",
                              env=_env(DASK_CONFIG=str(folder)))
    assert code == 2, (out, err)
    (line,) = err.splitlines()
    assert line.startswith(f"planner: {folder / 'bad.yaml'}:3: malformed Dask configuration "
                           "file: "), line
    assert "fix it or remove it" in line
    error = json.loads(out)["error"]
    assert error["file"] == str(folder / "bad.yaml") and error["line"] == 3


def test_a_dask_configuration_file_of_no_mapping_is_one_line_naming_it(tmp_path):
    folder = tmp_path / "dask"
    folder.mkdir()
    (folder / "list.yaml").write_text("- 1\n")
    code, out, err = _planner(*_command("reach", None, tmp_path),
                              env=_env(DASK_CONFIG=str(folder)))
    assert code == 2, (out, err)
    assert err.splitlines() == [f"planner: {folder / 'list.yaml'}: malformed Dask "
                                "configuration file: config files must have a dict as the top "
                                "level object, got a list instead; fix it or remove it (Dask "
                                "reads every .yaml, .yml and .json file of $DASK_CONFIG, "
                                "~/.config/dask and /etc/dask)"]


@pytest.mark.parametrize("name, value", [
    ("DASK_DISTRIBUTED__ADMIN__TICK__LIMIT", "soon"),              # read by import
    ("DASK_DISTRIBUTED__WORKER__MULTIPROCESSING_METHOD", "magic"),  # by the start
])
def test_a_dask_variable_dask_cannot_use_is_one_line_naming_it(tmp_path, name, value):
    code, out, err = _planner(*_command("reach", None, tmp_path), env=_env(**{name: value}))
    assert code == 2, (out, err)
    (line,) = err.splitlines()
    assert line.endswith(f"(check the Dask configuration of {name})"), line


def test_a_value_of_a_dask_configuration_file_dask_cannot_use_is_one_line_naming_it(tmp_path):
    folder = tmp_path / "dask"
    folder.mkdir()
    (folder / "ok.yaml").write_text("distributed:\n  worker:\n    memory:\n      pause: 0.9\n")
    (folder / "method.yaml").write_text("distributed:\n  worker:\n"
                                        "    multiprocessing-method: magic\n")
    code, out, err = _planner(*_command("reach", None, tmp_path),
                              env=_env(DASK_CONFIG=str(folder)))
    assert code == 2, (out, err)
    assert err.splitlines() == ["planner: the local Dask cluster could not start: cannot find "
                                "context for 'magic' (check the Dask configuration of "
                                f"{folder / 'method.yaml'})"]


# ------------------------------------------------------------------ no temporary folder
@pytest.mark.parametrize("command", ["sweep", "certify"])
def test_no_usable_temporary_folder_is_one_line(csv, tmp_path, command):
    """``ulimit -f 0``: no file can be written, the system's temporary folder
    is none Python can use."""
    code, out, err = _planner(*_command(command, csv, tmp_path), file_size=0)
    assert code == 2, (out, err)
    (line,) = err.splitlines()
    assert line.startswith("planner: the local Dask cluster could not start: no usable "
                           "temporary folder (No usable temporary directory found in "), line


def test_an_unusable_dask_temporary_directory_is_bad_input(tmp_path):
    (tmp_path / "file").write_text("")
    with dask.config.set({"temporary-directory": str(tmp_path / "file" / "x")}):
        with pytest.raises(InputError, match="no usable temporary folder .*Not a directory"):
            with dask_client(workers=1):
                pass


# ------------------------------------------------------------------ signals
@pytest.mark.parametrize("sig, group", [(signal.SIGTERM, False), (signal.SIGINT, True)],
                         ids=["SIGTERM", "SIGINT-to-the-group"])
def test_a_signal_closes_the_local_cluster_and_leaves_nothing(tmp_path, sig, group):
    """SIGTERM to the command, or a Ctrl-C (SIGINT to its process group,
    workers included) while the workers plan: exit 130, the JSON and one
    line, and nothing later (the workers' semaphores, which the resource
    tracker of multiprocessing warned about a dozen seconds after, and
    their scratch folder).  The pipes close when the last process holding
    them (the tracker) ends: everything any of them printed is read."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    proc = subprocess.Popen(
        [sys.executable, "-m", "planner", "reach", SEC7, "--step", "0.2", "--extent", "1",
         "--workers", "2", "-o", str(tmp_path / "r.csv"), "--json"], cwd=ROOT,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env(TMPDIR=str(tmp)),
        preexec_fn=_preexec(), start_new_session=True)
    workers = str(tmp / "planner-dask-*" / "dask-scratch-space" / "worker-*")
    start = time.monotonic()
    while (sum(map(os.path.isdir, glob.glob(workers))) < 2 and proc.poll() is None
           and time.monotonic() - start < 90):
        time.sleep(0.1)
    time.sleep(3)                        # the workers plan (and ignore SIGINT)
    assert proc.poll() is None, proc.communicate()
    if group:
        os.killpg(proc.pid, sig)
    else:
        proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, (stdout, stderr)
    text = f"interrupted ({sig.name}): nothing written"
    assert stderr.splitlines() == [f"planner: {text}"]
    data = json.loads(stdout)
    assert data["exit"] == 130 and data["error"]["message"] == text
    assert os.listdir(tmp) == []
