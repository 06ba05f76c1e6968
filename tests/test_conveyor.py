"""The conveyor demo (docs/online.md, ``benchmarks/conveyor.py``) in short:
4 picks on the belt, 1 shifted mid-approach, driven through ``planner
stream`` in a pipe; the run it writes passes ``planner check`` and plays
without slack at both ends of the damping range."""

import importlib.util
import sys

from conftest import ROOT


def conveyor():
    spec = importlib.util.spec_from_file_location("conveyor", ROOT / "benchmarks" / "conveyor.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["conveyor"] = module              # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_a_short_conveyor_run_passes_check_and_plays_without_slack(tmp_path):
    demo = conveyor().run_demo(tmp_path / "legs", targets=4, retargets=1, seed=27,
                               damping=(0.0, 0.2))
    kinds = [kind for _, kind, _, answer in demo.asked if answer["ok"]]
    assert kinds.count("append") >= 3 and "retarget" in kinds, demo.asked
    assert demo.check.returncode == 0, demo.check.stdout + demo.check.stderr
    assert "columns consistent; feasible" in demo.check.stdout
    for zeta in (0.0, 0.2):
        played = demo.simulated[zeta]
        assert played["ok"] and played["slack_event_count"] == 0, (zeta, played["message"])
        assert played["max_error"] <= 2e-3
    assert demo.legs and all(ok for _, ok, _ in demo.legs), demo.legs
    reached = sorted({i for i, _, _, answer in demo.asked if answer["ok"]})
    assert [r.item for r in demo.targets] == reached        # one figure a reached target
