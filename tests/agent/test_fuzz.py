"""Bad input: random and malformed utterances and Zenoh payloads get a clear answer, nothing
crashes or hangs, and the memory stays exactly as it was (`pga bench reliability` runs
10,000+ of them; this runs 440: 200 utterances, 240 payloads)."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from benchmarks.crash import base_memory
from benchmarks.fuzz import (
    HUGE,
    DialogueAgent,
    agent_targets,
    fingerprint,
    fuzz_dialogue,
    fuzz_keys,
    node_targets,
    not_heard,
    utterances,
)
from skills import protocol as P


@pytest.fixture(scope="module")
def memory(tmp_path_factory) -> Iterator:
    from memory import Memory

    path = base_memory(Path(tmp_path_factory.mktemp("fuzz")) / "memory")
    with Memory.open(path) as mem:
        yield mem


def _session(endpoint: str):
    import zenoh

    return zenoh.open(zenoh.Config.from_json5(json.dumps(P.zenoh_config(connect=[endpoint]))))


def test_the_generator_covers_the_bad_cases() -> None:
    texts = list(utterances(np.random.default_rng(0), 1000))
    assert any(t == "" for t in texts)
    assert any("\x00" in t for t in texts)
    assert any(len(t) >= HUGE for t in texts)
    assert any(any(0xD800 <= ord(c) <= 0xDFFF for c in t) for t in texts)  # lone surrogates
    assert any(any(ord(c) < 32 and c not in "\t\n\r" for c in t) for t in texts)


def test_dialogue_fuzz_answers_everything_and_changes_nothing(memory) -> None:
    before = fingerprint(memory)
    stats = fuzz_dialogue(memory, 200, seed=1)
    assert stats.crashed == 0 and stats.hung == 0, stats.examples
    assert stats.answered == stats.inputs == 200, stats.examples
    assert fingerprint(memory) == before


def test_remote_keys_fuzz(memory) -> None:
    from agent.remote.server import RemoteServer, ServeConfig
    from agent.simproc import free_port

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    before = fingerprint(memory)
    agent = DialogueAgent(memory)
    with RemoteServer(agent, ServeConfig(listen=(endpoint,)), transcribe=not_heard) as server:
        session = _session(endpoint)
        try:
            stats = fuzz_keys(session, agent_targets(), 80, seed=2)
            ok = list(session.get(server.keys.say_as("Alex"), payload=b'{"text": "help"}',
                                  timeout=10.0))  # fmt: skip
        finally:
            session.close()
    assert stats.crashed == 0 and stats.hung == 0, stats.examples
    assert stats.answered == stats.inputs, stats.examples
    assert ok and ok[0].ok is not None, "the service stopped answering after the fuzz"
    assert fingerprint(memory) == before


def test_sim_node_keys_fuzz(sim_node) -> None:
    from skills.robot import RobotClient

    session = _session(sim_node.endpoint)
    try:
        stats = fuzz_keys(session, node_targets(), 160, seed=3)
    finally:
        session.close()
    assert stats.crashed == 0 and stats.hung == 0, stats.examples
    assert stats.answered == stats.inputs, stats.examples
    assert sim_node.running
    with RobotClient("sim", [sim_node.endpoint]) as robot:
        assert len(robot.state().q) == 6
        assert robot.camera().rgb.shape[2] == 3
