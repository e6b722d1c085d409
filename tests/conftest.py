"""Shared fixtures: a sim robot node in its own process on a free loopback port."""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest

from agent.simproc import SimProcess, start_sim

os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture(scope="module")
def sim_node(tmp_path_factory) -> Iterator[SimProcess]:
    """One fast sim node (demo household) shared by a test module."""
    with start_sim("--fast", log_dir=tmp_path_factory.mktemp("node")) as node:
        yield node
