"""Start the sim robot node (`pga sim`) as its own process, as the agent does.

The agent never imports `world`: it launches the node and talks to it over Zenoh. Tests and
benchmarks use the same launcher.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from skills.errors import PgaError

START_TIMEOUT = 90.0  # [s] building the scene and the GL context takes a few seconds


class SimStartError(PgaError):
    """The sim node did not come up; the message carries its log."""


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class SimProcess:
    """A running `pga sim`; a context manager that stops it on exit."""

    proc: subprocess.Popen
    endpoint: str
    robot: str
    log: Path

    def __enter__(self) -> SimProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    @property
    def running(self) -> bool:
        return self.proc.poll() is None

    def kill(self) -> None:
        """SIGKILL, as a crash would."""
        if self.running:
            self.proc.kill()
            self.proc.wait(timeout=10)

    def stop(self, timeout: float = 10.0) -> None:
        """SIGTERM, then SIGKILL if it does not exit in `timeout` seconds."""
        if self.running:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.kill()


def start_sim(
    *args: str,
    robot: str = "sim",
    endpoint: str | None = None,
    log_dir: Path | None = None,
    timeout: float = START_TIMEOUT,
) -> SimProcess:
    """Start `pga sim` listening on `endpoint` (default: a free loopback port) and wait until
    it serves. `args` are extra `pga sim` options (`--fast`, `--household kim`, …)."""
    endpoint = endpoint or f"tcp/127.0.0.1:{free_port()}"
    log_dir = Path(log_dir or tempfile.mkdtemp(prefix="pga-sim-"))
    log_dir.mkdir(parents=True, exist_ok=True)
    tag = endpoint.rsplit(":", 1)[-1]
    ready = log_dir / f"sim-{tag}.ready"
    log = log_dir / f"sim-{tag}.log"
    ready.unlink(missing_ok=True)
    env = dict(os.environ)
    env.setdefault("MUJOCO_GL", "egl")
    cmd = [sys.executable, "-m", "agent.cli", "sim", "--listen", endpoint, "--robot", robot,
           "--ready-file", str(ready), "--parent-pid", str(os.getpid()), *args]  # fmt: skip
    with log.open("w") as out:
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=env)
    deadline = time.monotonic() + timeout
    while not ready.exists():
        if proc.poll() is not None:
            raise SimStartError(f"the sim robot node exited while starting:\n{log.read_text()}")
        if time.monotonic() > deadline:
            proc.kill()
            raise SimStartError(
                f"the sim robot node did not start in {timeout:.0f} s:\n{log.read_text()}"
            )
        time.sleep(0.05)
    return SimProcess(proc, endpoint, robot, log)
