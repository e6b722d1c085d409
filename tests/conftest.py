"""Shared fixtures: a sim robot node in its own process on a free loopback port, and the
remote service's test users."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest

from agent.simproc import SimProcess, start_sim

os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture(scope="module")
def sim_node(tmp_path_factory) -> Iterator[SimProcess]:
    """One fast sim node (demo household) shared by a test module."""
    with start_sim("--fast", log_dir=tmp_path_factory.mktemp("node")) as node:
        yield node


# The remote service's test users (tests/agent/test_remote.py, tests/tui/test_chat_remote.py).
PASSWORDS = {"Alex": "alex-secret-1", "Sam": "sam-secret-1", "Vic": "vic-secret-1"}
ROLES = {"Alex": "owner", "Sam": "owner", "Vic": "viewer"}


@pytest.fixture(scope="module")
def auth_dir(tmp_path_factory) -> Path:
    """A user store with PASSWORDS and ROLES."""
    from agent.remote.users import UserStore

    root = tmp_path_factory.mktemp("auth")
    store = UserStore(root)
    for name, password in PASSWORDS.items():
        store.add(name, ROLES[name], password)
    return root
