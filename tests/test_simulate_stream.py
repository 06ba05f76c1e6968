"""The streamed elastic simulation (issue 13): a CSV integrated window by
window gives the run of one window, read from its file in chunks the run of
its columns in memory; a long run keeps exact figures and min/max envelopes
of its series; the reducers of planner.simulate.simrecord against plain numpy."""

import numpy as np
import pytest

from planner import load_problem

from planner.simulate import simrecord
from planner import simulate as sim
from planner.export.export import ALL_COLUMNS, csv_columns
from planner.feasibility.trajectory import Samples

PROBLEM = "problems/circle_sec7.yaml"
SERIES = ("p", "error", "quaternion", "rpy", "tilt", "angular_velocity", "tensions",
          "min_tension", "energy", "t", "p_plan", "tensions_plan")


@pytest.fixture(scope="module")
def robot():
    return load_problem(PROBLEM).robot


def bounce_rows(robot, rows=1500, rate=1000.0):
    """The platform at rest at home for ``rows`` rows (1.5 s at 1 kHz)."""
    p = np.tile(np.asarray(robot.home, float), (rows, 1))
    zero = np.zeros((rows, 3))
    return csv_columns(robot, Samples(np.arange(rows) / rate, p, zero, zero, zero))


@pytest.fixture(scope="module")
def cases(robot):
    """A kick up that slackens cables (slack runs), and a lagged winch with a
    CoM offset and a length mismatch (the lag filter's state)."""
    return [sim.Case.of(robot, initial_velocity=(0.0, 0.0, 0.4), damping=0.02),
            sim.Case.of(robot, lag=0.01, com_offset=(0.01, 0.0, 0.0),
                        length_error=(0.001, -0.001, 0, 0, 0, 0))]


@pytest.fixture(scope="module")
def whole(robot, cases):
    rows = bounce_rows(robot)
    return rows, sim.simulate_cases(robot, rows, cases, window_rows=2048)


def assert_same_run(a, b):
    for name in SERIES:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    sa, sb = a.summary(), b.summary()
    # a sum over the windows, in another order
    assert sa.pop("mean_error") == pytest.approx(sb.pop("mean_error"), rel=1e-12)
    assert sa == sb
    assert a.message == b.message and a.ok == b.ok


def test_many_small_windows_give_the_run_of_one_window(robot, cases, whole):
    rows, ref = whole
    assert len(rows["t"]) <= 2048 + 1                 # one window
    assert len(ref[0].slack) >= 2 and ref[1].settings["substeps"] == 2
    assert any(e.start < 0.256 * k < e.end for e in ref[0].slack for k in range(1, 6)), \
        "a slack run should straddle a window edge"
    small = sim.simulate_cases(robot, rows, cases, window_rows=256)
    for a, b in zip(ref, small):
        assert_same_run(a, b)


def test_a_window_must_be_a_multiple_of_the_renormalisation(robot, cases, whole):
    with pytest.raises(ValueError, match="multiple of 256"):
        sim.simulate_cases(robot, whole[0], cases, window_rows=100)


def test_a_file_read_in_chunks_gives_the_run_of_its_columns(tmp_path, robot, whole):
    rows, _ = whole
    path = write_csv(tmp_path / "rest.csv", rows)
    from planner.export.export import read_csv
    back = read_csv(path)
    ref = sim.simulate(robot, back, initial_velocity=(0.0, 0.0, 0.4))
    got = sim.simulate(robot, sim.csv_source(path, chunk_rows=97),
                       initial_velocity=(0.0, 0.0, 0.4))
    assert_same_run(ref, got)


def test_a_long_run_keeps_exact_figures_and_envelopes(robot, cases, whole, monkeypatch):
    rows, ref = whole
    monkeypatch.setattr(simrecord, "SERIES_ROWS", 400)
    monkeypatch.setattr(simrecord, "SERIES_BINS", 40)
    long = sim.simulate_cases(robot, rows, cases, window_rows=256)
    n, b = len(rows["t"]), int(np.ceil(len(rows["t"]) / 40))
    for full, env in zip(ref, long):
        assert env.bin_rows == b and full.bin_rows == 1
        assert env.message == full.message
        assert env.figures["mean_error"] == pytest.approx(full.figures["mean_error"], rel=1e-12)
        assert {k: v for k, v in env.figures.items() if k != "mean_error"} == \
            {k: v for k, v in full.figures.items() if k != "mean_error"}
        assert [vars(e) for e in env.slack] == [vars(e) for e in full.slack]
        starts = np.arange(0, n, b)
        for name in ("error", "tensions", "rpy", "p_plan"):
            x = getattr(full, name)
            y = getattr(env, name)
            assert np.array_equal(y[0::2], np.minimum.reduceat(x, starts, axis=0)), name
            assert np.array_equal(y[1::2], np.maximum.reduceat(x, starts, axis=0)), name
        assert np.array_equal(env.t[0::2], full.t[starts])
        assert np.array_equal(env.t[1::2], full.t[np.minimum(starts + b, n) - 1])
        assert env.max_error == full.error.max() and env.max_tilt == full.tilt.max()
    fig = sim.plot_simulation(long[0])
    assert f"{b} rows a point" in fig.texts[0].get_text()


def test_the_figures_are_those_of_the_whole_series(whole):
    """Figures streamed over windows against numpy over the full series."""
    _, ref = whole
    for r in ref:
        f = r.figures
        k = int(np.argmax(r.error))
        assert f["max_error"] == r.error[k] and f["max_error_time"] == r.t[k]
        assert f["mean_error"] == pytest.approx(np.mean(r.error), rel=1e-12)
        assert f["start_tilt"] == r.tilt[0] and f["max_tilt"] == r.tilt.max()
        i = int(np.argmin(r.min_tension))
        assert (f["min_tension"], f["min_tension_time"]) == (r.min_tension[i], r.t[i])
        assert f["min_tension_cable"] == int(np.argmin(r.tensions[i])) + 1
        assert f["max_tension_deviation"] == np.max(np.abs(r.tensions - r.tensions_plan))
        assert f["max_abs_rpy"] == np.max(np.abs(r.rpy), axis=0).tolist()
        rotation = 2 * np.arccos(np.clip(np.abs(r.quaternion[:, 0]), 0, 1))
        assert f["max_rotation"] == rotation.max()


def test_slack_runs_across_windows_are_those_of_one_pass():
    rng = np.random.default_rng(3)
    tension = np.where(rng.random((500, 6)) < 0.3, 0.0, 1.0)
    tension[-5:, 2] = 0.0                             # a run open at the end
    times = np.arange(500) * 0.01
    one = simrecord.SlackRuns(0.0)
    one.add(times, tension)
    split = simrecord.SlackRuns(0.0)
    for a, b in ((0, 7), (7, 8), (8, 250), (250, 500)):
        split.add(times[a:b], tension[a:b])
    events = one.finish()
    assert events == split.finish()
    # Against a direct scan of each cable.
    want = []
    for i in range(6):
        s = tension[:, i] <= 0
        j = 0
        while j < len(s):
            if s[j]:
                e = j
                while e < len(s) and s[e]:
                    e += 1
                want.append((i + 1, times[j], times[e] if e < len(s) else times[-1]))
                j = e
            else:
                j += 1
    assert events == sorted(want, key=lambda e: (e[1], e[0]))


def test_series_keep_every_row_or_envelopes(monkeypatch):
    data = np.arange(60.0).reshape(20, 3) ** 1.5 * np.array([1.0, -1.0, 0.5])
    t = np.arange(20.0)
    whole = simrecord.Series(20, 3)
    for a in range(0, 20, 6):
        whole.add(t[a:a + 6], data[a:a + 6])
    got_t, got = whole.finish()
    assert np.array_equal(got, data) and np.array_equal(got_t, t)
    monkeypatch.setattr(simrecord, "SERIES_ROWS", 10)
    monkeypatch.setattr(simrecord, "SERIES_BINS", 3)
    env = simrecord.Series(20, 3)                     # bins of 7 rows: 7, 7, 6
    for a in (0, 5, 9, 16):
        env.add(t[a:{0: 5, 5: 9, 9: 16, 16: 20}[a]], data[a:{0: 5, 5: 9, 9: 16, 16: 20}[a]])
    got_t, got = env.finish()
    assert env.bin == 7
    assert np.array_equal(got_t, [0, 6, 7, 13, 14, 19])
    for k, (a, b) in enumerate(((0, 7), (7, 14), (14, 20))):
        assert np.array_equal(got[2 * k], data[a:b].min(axis=0))
        assert np.array_equal(got[2 * k + 1], data[a:b].max(axis=0))


def write_csv(path, rows):
    with open(path, "w") as fh:
        fh.write(",".join(ALL_COLUMNS) + "\n")
        for k in range(len(rows["t"])):
            fh.write(",".join(repr(float(rows[c][k])) for c in ALL_COLUMNS) + "\n")
    return path


def test_the_memory_of_a_streamed_file_does_not_grow_with_its_rows(tmp_path, robot,
                                                                    monkeypatch):
    """Peak traced memory of the simulation of a file 4 times longer: about
    the same (the rows in memory would add 0.4 kB a row, 2.4 MB here)."""
    import tracemalloc
    monkeypatch.setattr(simrecord, "SERIES_ROWS", 500)
    monkeypatch.setattr(simrecord, "SERIES_BINS", 50)
    case = [sim.Case.of(robot)]
    peaks = []
    for n in (2000, 8000):
        path = write_csv(tmp_path / f"r{n}.csv", bounce_rows(robot, n))
        if not peaks:                   # warm up: imports, the compiled step map
            sim.simulate_stream(robot, sim.csv_source(path, 512), case, window_rows=256)
        tracemalloc.start()
        res = sim.simulate_stream(robot, sim.csv_source(path, 512), case, window_rows=256)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
        assert res[0].ok and len(res[0].t) <= 100
    assert peaks[1] < 1.3 * peaks[0] + 2e5, peaks


@pytest.mark.parametrize("playback", ["cubic", "linear"])
def test_a_run_resumed_from_a_checkpoint_goes_on_as_the_run(robot, cases, playback):
    """planner.simulate.checkpoint: a run given ``keep`` appends a
    checkpoint at every window's end; given ``since`` one of them and the
    rows from its row on, it integrates those rows exactly as the run over
    every row did (the kick, the lag's filter, the renormalisations), and
    its figures are those of the rows after the checkpoint."""
    rows = bounce_rows(robot)
    keep = []
    ref = sim.simulate_stream(robot, sim.array_source(rows), cases, window_rows=256,
                              keep=keep, playback=playback)
    assert [c.row for c in keep] == [256, 512, 768, 1024, 1280, 1499]
    for c in keep[1:4]:
        part = {k: v[c.row:] for k, v in rows.items()}
        got = sim.simulate_stream(robot, sim.array_source(part), cases, since=c,
                                  playback=playback)
        for a, b in zip(ref, got):
            assert np.array_equal(b.t, a.t[c.row + 1:])
            for name in ("p", "quaternion", "tensions", "angular_velocity"):
                assert np.array_equal(getattr(b, name), getattr(a, name)[c.row + 1:]), name
            assert b.figures["min_tension"] == a.tensions[c.row + 1:].min()
        again = sim.simulate_stream(robot, sim.array_source(part), cases, since=c,
                                    playback=playback)       # a checkpoint serves again
        assert np.array_equal(again[0].tensions, got[0].tensions)


def test_a_checkpoint_refuses_other_cases_and_another_step(robot, cases):
    from planner.simulate.checkpoint import StepChanged, last_before
    rows = bounce_rows(robot)
    keep = []
    sim.simulate_stream(robot, sim.array_source(rows), cases, window_rows=256, keep=keep)
    c = last_before(keep, 700)
    assert c.row == 512 and last_before(keep, 100) is None
    part = {k: v[c.row:] for k, v in rows.items()}
    with pytest.raises(ValueError, match="other cases"):
        sim.simulate_stream(robot, sim.array_source(part), cases[:1], since=c)
    with pytest.raises(ValueError, match="other cases"):
        sim.simulate_stream(robot, sim.array_source(part), cases, since=c, playback="linear")
    with pytest.raises(StepChanged, match="steps of"):         # the default step is coarser
        sim.simulate_stream(robot, sim.array_source(part), cases, since=c, dt=1e-5)
    shifted = dict(part, t=part["t"] + 1e-3)
    with pytest.raises(ValueError, match="t_k"):
        sim.simulate_stream(robot, sim.array_source(shifted), cases, since=c)


def test_runs_from_one_row_share_their_start_solves_to_the_bit(robot, whole, monkeypatch):
    """The start state and modes do not depend on the damping: cases that
    differ only there, and later runs from the same first row, reuse one
    equilibrium solve (planner.simulate.startstate), and a run with the
    remembered states is the run with new ones, to the bit."""
    from planner.simulate import startstate
    rows, _ = whole
    cases = [sim.Case.of(robot, damping=z) for z in (0.0, 0.05, 0.1)] + \
        [sim.Case.of(robot, com_offset=(0.01, 0.0, 0.0), damping=0.05)]
    solves = []
    real = startstate.equilibrium
    monkeypatch.setattr(startstate, "equilibrium",
                        lambda *a: solves.append(a[1]) or real(*a))
    startstate._CACHE.clear()
    fresh = sim.simulate_cases(robot, rows, cases)
    assert solves == [0, 3]                     # one for the three ratios, one for the offset
    again = sim.simulate_cases(robot, rows, cases)
    assert solves == [0, 3]
    for a, b in zip(fresh, again):
        assert_same_run(a, b)
        assert a.settings == b.settings
    p = np.tile(np.asarray(robot.home, float) + [0.01, 0.0, 0.0], (200, 1))
    zero = np.zeros((200, 3))
    moved = csv_columns(robot, Samples(np.arange(200) / 1000.0, p, zero, zero, zero))
    sim.simulate_cases(robot, moved, cases[:2])   # another first row: solved anew, once
    assert solves == [0, 3, 0]


def test_windows_of_growing_sizes_give_the_run_of_one_window(robot, cases, whole):
    """A run that may stop early reads windows of 256, 512, 1024 ... rows
    (up to the default); one that does not stop is the run of fixed windows,
    to the bit, and each window starts at the row the last one ended at."""
    from planner.simulate import rows as simrows
    from planner.simulate.stream import STOP_WINDOW_ROWS, _window_sizes
    assert _window_sizes(1536, True) == [256, 512, 1024, 1536]
    assert _window_sizes(1536, False) == 1536
    rows, runs = whole
    got = [(w["t"][0], len(w["t"]), after)
           for w, after in simrows.windows([rows], iter([256, 512]), ahead=1)]
    assert [n for _, n, _ in got] == [258, 514, 514, 220]      # + 1 row + the one after
    assert [t for t, _, _ in got] == pytest.approx(np.array([0, 256, 768, 1280]) / 1000.0)
    assert [a for _, _, a in got] == [True, True, True, False]
    grown = sim.simulate_stream(robot, sim.array_source(rows), cases, stop_below=-1.0)
    assert all("stopped_at" not in r.settings for r in grown)
    for a, b in zip(runs, grown):
        assert_same_run(a, b)
    assert STOP_WINDOW_ROWS == 256
