"""Crash safety and robot faults with the agent and the sim (`pga bench reliability` runs the
long versions: 50 kills, every fault several times)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from benchmarks.crash import crash_trials
from benchmarks.faults import FaultRig, gripper_drops, node_dies, node_hangs, object_moved


def test_kill_9_during_teach_and_fetch_loses_nothing() -> None:
    lines: list[str] = []
    result = crash_trials(3, seed=5, echo=lines.append, phases=("capture", "finetune", "fetch"))
    failures = [t["failures"] for t in result["trials"] if t["failures"]]
    assert not failures, "\n".join(lines)
    assert result["metrics"]["crash_kills_survived"] == 3


@pytest.fixture(scope="module")
def rig(tmp_path_factory) -> Iterator[FaultRig]:
    with FaultRig(tmp_path_factory.mktemp("faults")) as r:
        yield r


def test_robot_node_dies_mid_motion(rig) -> None:
    r = node_dies(rig)
    assert r.noticed, r.reply
    assert r.recovered, r.recovery_reply


def test_object_moved_between_grounding_and_grasp(rig) -> None:
    r = object_moved(rig)
    assert r.noticed, r.reply
    assert r.recovered, r.reply


def test_gripper_drops_the_object(rig) -> None:
    r = gripper_drops(rig)
    assert r.noticed, r.reply
    assert r.recovered, r.recovery_reply


@pytest.mark.slow
def test_robot_node_hangs_mid_motion(rig) -> None:
    r = node_hangs(rig)  # the agent gives up when the node's Zenoh lease expires (10 s)
    assert r.noticed, r.reply
    assert r.recovered, r.recovery_reply


@pytest.mark.slow
def test_soak_cycles_leak_nothing() -> None:
    from benchmarks.soak import soak

    result = soak(5, echo=lambda _line: None)
    m = result["metrics"]
    assert m["soak_cycles"] == 5
    assert m["soak_teach_ok"] == 1.0 and m["soak_forget_ok"] == 1.0, result["cycles"]
    assert m["soak_fd_growth"] <= 0 and m["soak_thread_growth"] <= 0, result["cycles"]
    assert m["soak_rss_growth"] <= 0.10, result["cycles"]
