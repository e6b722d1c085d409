"""A sim node started by an agent does not outlive it, even when the agent is killed -9."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

CHILD = """
import sys, time
from agent.simproc import start_sim
node = start_sim("--fast")
print(node.proc.pid, flush=True)
time.sleep(600)
"""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # A zombie is gone too (its parent, the killed agent, cannot reap it).
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_the_sim_node_stops_when_the_agent_that_started_it_is_killed() -> None:
    agent = subprocess.Popen([sys.executable, "-c", CHILD], stdout=subprocess.PIPE, text=True)
    try:
        assert agent.stdout is not None
        sim_pid = int(agent.stdout.readline())
        assert _alive(sim_pid)
        agent.send_signal(signal.SIGKILL)
        agent.wait(timeout=10)
        deadline = time.monotonic() + 15
        while _alive(sim_pid) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not _alive(sim_pid), "the sim node outlived the agent that started it"
    finally:
        agent.kill()
