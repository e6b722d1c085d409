"""Shared fixtures: a sim robot node in its own process on a free loopback port."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class NodeProcess:
    proc: subprocess.Popen
    endpoint: str
    robot: str
    log: Path

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(timeout=10)

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.kill()


def start_node(
    tmp_path: Path, *args: str, robot: str = "sim", timeout: float = 60.0
) -> NodeProcess:
    """`pga sim` in a subprocess, listening on a fresh loopback port; waits until it serves."""
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    ready = tmp_path / f"node-{port}.ready"
    log = tmp_path / f"node-{port}.log"
    cmd = [sys.executable, "-m", "agent.cli", "sim", "--listen", endpoint, "--robot", robot,
           "--ready-file", str(ready), *args]  # fmt: skip
    with log.open("w") as out:
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + timeout
    while not ready.exists():
        if proc.poll() is not None:
            raise RuntimeError(f"pga sim exited early:\n{log.read_text()}")
        if time.monotonic() > deadline:
            proc.kill()
            raise RuntimeError(f"pga sim did not become ready:\n{log.read_text()}")
        time.sleep(0.05)
    return NodeProcess(proc, endpoint, robot, log)


@pytest.fixture(scope="module")
def sim_node(tmp_path_factory) -> Iterator[NodeProcess]:
    """One fast sim node (demo household) shared by a test module."""
    node = start_node(tmp_path_factory.mktemp("node"), "--fast")
    yield node
    node.stop()
