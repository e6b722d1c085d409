"""Crash safety and robot faults with the agent and the sim (`pga bench reliability` runs the
long versions: 50 kills, every fault several times)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from benchmarks.crash import TEACH, Trial, after_kill, check_ready, crash_trials
from benchmarks.faults import FaultRig, gripper_drops, node_dies, node_hangs, object_moved


def test_kill_9_during_teach_and_fetch_loses_nothing() -> None:
    lines: list[str] = []
    result = crash_trials(3, seed=5, echo=lines.append, phases=("capture", "finetune", "fetch"))
    failures = [t["failures"] for t in result["trials"] if t["failures"]]
    assert not failures, "\n".join(lines)
    assert result["metrics"]["crash_kills_survived"] == 3


BASE = [{"id": 1, "name": "coffee mug", "owner": "Alex", "fixed_nodes": 5}]
BOOK = {"id": 5, "name": TEACH[1], "owner": "Alex", "fixed_nodes": 2}


def _ready(objects: list[dict], said: str = "") -> dict:
    return {"objects": objects, "first_replies": [said], "home_error": 0.0}


def test_a_teach_that_failed_before_the_kill_owes_no_object() -> None:
    # Crash trials 35 and 46: the grasp failed ("too wide"), the turn ended and wrote "done",
    # then the kill came. Nothing was learned, so nothing can be lost.
    lines = [
        {"ev": "action"},
        {"ev": "progress", "task": "capture", "message": "picking it up"},
        {"ev": "done", "replies": ["I couldn't look at it closely: …"], "objects": BASE},
    ]
    trial = Trial(35, "capture")
    pending, taught = after_kill(trial, "teach", lines, False)
    assert (pending, taught) == (None, False)
    assert trial.completed_before_kill and not trial.taught_before_kill
    assert trial.outcome == "failed before the kill" and trial.killed_in == "capture"
    assert check_ready(_ready(BASE), BASE, pending, taught) == ([], "")
    fails, _ = check_ready(_ready([*BASE, BOOK]), BASE, pending, taught)
    assert fails == [f"{TEACH[1]!r} is there, but was never learned or was forgotten"]


def test_a_finished_teach_must_survive_and_a_cut_off_one_is_resolved() -> None:
    got_it = {"ev": "done", "replies": ["Got it — …"], "objects": [*BASE, BOOK]}
    trial = Trial(2, "finetune")
    assert after_kill(trial, "teach", [{"ev": "action"}, got_it], False) == (None, True)
    fails, _ = check_ready(_ready(BASE), BASE, None, True)
    assert fails == [f"{TEACH[1]!r}, taught before the kill, is missing"]
    cut = [{"ev": "action"}, {"ev": "progress", "task": "finetune", "message": "learning: 1"}]
    trial = Trial(3, "finetune")
    pending, _ = after_kill(trial, "teach", cut, False)
    assert pending == TEACH[1] and trial.killed_in == "finetune"
    said = f"I was interrupted while learning your {TEACH[1]} — show it to me again?"
    assert check_ready(_ready(BASE, said), BASE, pending, False) == ([], "rolled back")
    # Killed during the forget before the teach: whether it reached the memory is not known.
    assert after_kill(Trial(4, "capture"), "teach", [], True) == (None, None)
    assert check_ready(_ready(BASE), BASE, None, None)[0] == []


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
    assert "soak_fetch_slowdown" in m, result["cycles"]  # some fetch moved the arm, timed


def test_soak_slowdown_compares_like_with_like() -> None:
    from benchmarks.soak import soak_metrics

    def row(k: int, moving: float | None, ok: bool, fetch_s: float) -> dict:
        return {"cycle": k, "teach_ok": True, "fetch_ok": ok, "forget_ok": True,
                "fetch_s": fetch_s, "moving_s": moving, "cycle_s": 10.0,
                "rss": 100, "fds": 10, "threads": 4}  # fmt: skip

    # fetches that ask back (never move, 0.5 s) are more frequent at the end: neither figure
    # may count them as faster or slower fetches
    rows = [row(k, 0.8, True, 12.0) for k in range(4)] + [row(4, None, False, 0.5)]
    rows += [row(5 + k, None, False, 0.5) for k in range(3)] + [row(8, 1.0, True, 12.0)]
    m = soak_metrics(rows)
    assert m["soak_fetch_first_s"] == 0.8 and m["soak_fetch_last_s"] == 0.9
    assert m["soak_fetch_slowdown"] == pytest.approx(0.125)
    assert m["soak_fetch_turn_slowdown"] == 0.0
    assert m["soak_fetch_ok"] == round(5 / 9, 3)
