"""The real `pga chat` in a real terminal (tmux): start, hand the robot the sleeping pills, teach
them, ask for them, quit. Slow: a sim node, the models and a small Reminiscence on this machine.

With PGA_UPDATE_SCREENSHOTS=1 the F12 screenshots of the teach and the fetch are copied to
docs/images/chat_teach.{svg,png} and docs/images/chat_fetch.{svg,png}.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
WIDTH, HEIGHT = 160, 50
CHAT_COLUMNS = WIDTH - 64  # the chat's side of the screen (the right column is 62 wide)
FETCH_TRIES = 8  # "still busy" while the service re-learns in the background: ask again
FAILURES = ("Traceback", "Something went wrong", "Sorry:", "robot isn't answering", "did not start")


def _chat_command() -> list[str]:
    """`python -m agent.cli chat` once `pga chat` is wired in, `python -m tui.cli chat` before."""
    from agent.cli import build_parser

    try:
        with contextlib.redirect_stderr(io.StringIO()):
            build_parser().parse_args(["chat"])
        module = "agent.cli"
    except SystemExit:
        module = "tui.cli"
    return [sys.executable, "-m", module, "chat"]


class Tmux:
    """One tmux server of our own (`-L`), so nobody else's sessions are touched."""

    def __init__(self, name: str) -> None:
        self.name = name

    def _tmux(self, *args: str, **kw) -> subprocess.CompletedProcess:
        return subprocess.run(["tmux", "-L", self.name, *args], **kw)

    def start(self, command: str) -> None:
        size = ["-x", str(WIDTH), "-y", str(HEIGHT)]
        self._tmux("new-session", "-d", "-s", self.name, *size, "sleep 2; " + command, check=True)
        self._tmux("resize-window", "-t", self.name, *size, check=True)  # -x/-y alone may not

    def size(self) -> str:
        fmt = "#{pane_width}x#{pane_height}"
        out = self._tmux("display", "-p", "-t", self.name, fmt, capture_output=True, text=True)
        return out.stdout.strip()

    def send(self, *keys: str) -> None:
        self._tmux("send-keys", "-t", self.name, *keys, check=True)

    def type(self, text: str) -> None:
        self.send("-l", text)
        time.sleep(0.3)
        self.send("Enter")

    def pane(self) -> str:
        out = self._tmux("capture-pane", "-p", "-t", self.name, capture_output=True, text=True)
        return out.stdout

    def chat(self) -> str:
        """The chat's messages only: the left column above the input line (whose placeholder
        quotes example sentences), so neither the panels nor the placeholder match."""
        lines = [line[:CHAT_COLUMNS] for line in self.pane().splitlines()]
        top = next((i for i, line in enumerate(lines) if "▊▔" in line), len(lines))
        return "\n".join(lines[:top])

    def wait_for(self, pattern: str, timeout: float, where: str = "pane", after: str = "") -> str:
        """Wait until `pattern` (a regex) shows; fail at once on a traceback or an error."""
        deadline = time.monotonic() + timeout
        text = ""
        while time.monotonic() < deadline:
            text = self.chat() if where == "chat" else self.pane()
            if after:
                text = text.rsplit(after, 1)[-1] if after in text else ""
            if re.search(pattern, text):
                return text
            bad = [f for f in FAILURES if f in text]
            assert not bad, f"{bad} in the chat:\n{self.pane()}"
            time.sleep(1.0)
        raise AssertionError(f"no {pattern!r} after {timeout:.0f} s; the screen:\n{self.pane()}")

    def kill(self) -> None:
        """Quit the chat (so it stops its sim nodes), then end the tmux server."""
        self._tmux("send-keys", "-t", self.name, "C-q", capture_output=True)
        deadline = time.monotonic() + 30
        while "PGA-CHAT-EXIT" not in self.pane() and time.monotonic() < deadline:
            time.sleep(0.5)
        socket = self._tmux("display", "-p", "#{socket_path}", capture_output=True, text=True)
        self._tmux("kill-server", capture_output=True)
        if socket.stdout.strip():
            Path(socket.stdout.strip()).unlink(missing_ok=True)


def _wait_for_file(path: Path, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while not (path.exists() and path.stat().st_size > 0):
        assert time.monotonic() < deadline, f"no {path} after {timeout:.0f} s"
        time.sleep(0.5)
    time.sleep(0.5)  # the PNG is written after the SVG; let it finish


@pytest.mark.slow
def test_real_chat_teach_and_fetch_in_tmux(tmp_path: Path) -> None:
    if shutil.which("tmux") is None:
        pytest.skip("tmux is not installed")
    shots = tmp_path / "shots"
    log = tmp_path / "chat.log"
    argv = [
        *_chat_command(), "--memory", str(tmp_path / "memory"), "--reminiscence", "20",
        "--fast", "--log", str(log),
    ]  # fmt: skip
    env = {"MUJOCO_GL": "egl", "PGA_SCREENSHOTS": str(shots), "PYTHONPATH": str(ROOT)}
    assignments = " ".join(f"{k}={shlex.quote(v)}" for k, v in env.items())
    command = (
        f"cd {shlex.quote(str(ROOT))} && env {assignments} {shlex.join(argv)}; "
        "echo PGA-CHAT-EXIT $?; sleep 60"
    )
    tmux = Tmux(f"pga-chat-smoke-{os.getpid()}")
    tmux.start(command)
    try:
        assert tmux.size() == f"{WIDTH}x{HEIGHT}"
        tmux.wait_for(r"starting the robot|Starting the robot", timeout=60)
        tmux.wait_for(r"The robot is ready\. Hello Alex", timeout=240)
        assert "robot connected" in tmux.pane()

        tmux.type("/show pill_bottle_03")
        tmux.wait_for(r"put pill_bottle_03 on the show spot", timeout=90, where="chat")
        tmux.wait_for(r"pill_bottle_03 on the show spot", timeout=30)  # the camera caption

        tmux.type("this is my sleeping pills")
        teach = tmux.wait_for(
            r"Got it — I('ve learned| found) your sleeping pills", timeout=600, where="chat",
            after="this is my sleeping pills",
        )  # fmt: skip
        assert "pictures" in teach
        pane = tmux.wait_for(r"Alex's sleeping pills", timeout=30)  # the memory panel
        assert re.search(r"10 views · found in \d+ places", pane), pane
        assert re.search(r"looking at it.*100%", pane), pane  # the capture bar went to the end
        tmux.send("F12")
        _wait_for_file(shots / "chat-01.png", timeout=30)

        for _ in range(FETCH_TRIES):
            tmux.type("bring me my sleeping pills")
            fetch = tmux.wait_for(
                r"(still busy|your sleeping pills)", timeout=400, where="chat",
                after="bring me my sleeping pills",
            )  # fmt: skip
            if "still busy" not in fetch:
                break
            time.sleep(15)  # the service re-learns in the background once the Reminiscence is in
        assert "your sleeping pills" in fetch, fetch
        pane = tmux.wait_for(r"say something", timeout=60)  # the prompt is free again
        assert re.search(r"(fetching your|no) sleeping pills", pane), pane  # the camera caption
        print("fetch reply:", " ".join(fetch.split())[:300])
        tmux.send("F12")
        _wait_for_file(shots / "chat-02.png", timeout=30)

        tmux.send("C-c")  # stops the arm, and says how to quit
        tmux.wait_for(r"Press Ctrl\+C again to quit", timeout=30, where="chat")
        tmux.send("C-c")
        tmux.wait_for(r"PGA-CHAT-EXIT 0", timeout=120)
    finally:
        tmux.kill()
    for n in ("01", "02"):
        assert (shots / f"chat-{n}.svg").stat().st_size > 10_000
        assert (shots / f"chat-{n}.png").stat().st_size > 10_000
    if os.environ.get("PGA_UPDATE_SCREENSHOTS") == "1":
        images = ROOT / "docs" / "images"
        images.mkdir(parents=True, exist_ok=True)
        for n, name in (("01", "chat_teach"), ("02", "chat_fetch")):
            for ext in ("svg", "png"):
                shutil.copyfile(shots / f"chat-{n}.{ext}", images / f"{name}.{ext}")
