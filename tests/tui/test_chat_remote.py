"""The chat attached to a remote agent (`pga chat --agent …`, `tui.remote`): a real
`RemoteServer` on loopback with user/password logins and the echo agent, the app driven by
textual's Pilot. Turns, events (another client's reply, an image, a fetch's progress, the
memory), stop, the sim commands that the remote API does not offer, and a service that is down
or goes away."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from agent.events import GraspResult, Motion, Progress
from agent.remote.client import RemoteClient
from agent.remote.echo import EchoAgent
from agent.remote.security import Login, resolve
from agent.remote.server import RemoteServer, ServeConfig
from agent.remote.users import UserStore
from agent.simproc import free_port
from tests.conftest import PASSWORDS
from tests.tui.conftest import until
from tui import cli
from tui.app import ChatApp
from tui.remote import RemoteChatService
from tui.widgets import CameraPane, ChatMessage, MemoryPanel, ProgressPanel, PromptInput

SIZE = (150, 45)

NOT_REMOTE = "not available when attached to a remote agent"
STEP_S = 0.02  # [s] between the scripted fetch's events


class FetchingEcho(EchoAgent):
    """The echo agent, plus "get my NAME": a fetch's events with short pauses."""

    def _handle(self, text: str, who: str) -> list[str]:
        if not text.lower().startswith("get my "):
            return super()._handle(text, who)
        name = text[len("get my ") :]
        self.bus.publish(Motion("moving", f"fetching {name}", turn=self.turn))
        for fraction in (0.3, 0.7):
            self.bus.publish(Progress("fetch", fraction, "on the way", turn=self.turn))
            time.sleep(STEP_S)
        self.bus.publish(GraspResult(True, name, attempts=1, turn=self.turn))
        self.bus.publish(Motion("idle", turn=self.turn))
        return [f"Here's your {name}."]


def _serve(
    auth_dir: Path, memory_dir: Path, endpoint: str | None = None
) -> Iterator[tuple[str, RemoteServer]]:
    from memory import Memory

    endpoint = endpoint or f"tcp/127.0.0.1:{free_port()}"
    security = resolve([endpoint], UserStore(auth_dir))
    with (
        Memory.open(memory_dir) as memory,
        RemoteServer(
            FetchingEcho(memory), ServeConfig(listen=(endpoint,), security=security)
        ) as server,
    ):
        yield endpoint, server


@pytest.fixture(scope="module")
def served(tmp_path_factory, auth_dir) -> Iterator[str]:
    """A service for the module: its endpoint."""
    for endpoint, _ in _serve(auth_dir, tmp_path_factory.mktemp("memory")):
        yield endpoint


def _service(endpoint: str, user: str = "Alex", password: str | None = None) -> RemoteChatService:
    return RemoteChatService(endpoint, Login(user, password or PASSWORDS[user]))


@pytest.fixture
def alex(served) -> Iterator[RemoteChatService]:
    service = _service(served)
    yield service
    service.close()


def texts(app: ChatApp, kind: str | None = None) -> list[str]:
    return [m.source for m in app.query(ChatMessage) if kind is None or m.has_class(kind)]


async def say(pilot, text: str) -> None:
    pilot.app.query_one("#prompt", PromptInput).value = text
    await pilot.press("enter")


async def shown(pilot, kind: str, fragment: str, timeout: float = 5.0) -> None:
    """Until a message of `kind` contains `fragment` (Markdown sets its source a little after
    it is mounted)."""
    await until(pilot, lambda: any(fragment in t for t in texts(pilot.app, kind)), timeout)


async def ready(pilot) -> None:
    await until(pilot, lambda: pilot.app.ready)
    await pilot.app.workers.wait_for_complete()
    await pilot.pause()


def _app(service) -> ChatApp:
    return ChatApp(service, choices=[])


# -- turns and events --------------------------------------------------------------------------
@pytest.mark.asyncio
async def test_a_turn_goes_to_the_remote_agent_and_its_reply_and_memory_come_back(alex) -> None:
    app = _app(alex)
    async with app.run_test(size=SIZE) as pilot:
        await ready(pilot)
        await shown(pilot, "note", "Connected to the agent on tcp/127.0.0.1")
        assert app.status.robot == "connected" and app.status.speaker == "Alex"
        await say(pilot, "hello there")
        await shown(pilot, "agent", "Alex said: hello there")
        await pilot.app.workers.wait_for_complete()
        await pilot.pause(0.2)
        assert texts(app, "agent").count("Alex said: hello there") == 1  # events + answer: once
        assert not app.busy

        await say(pilot, "this is my umbrella")  # the speaker is the login: Alex's
        panel = app.query_one(MemoryPanel)
        await until(pilot, lambda: "Alex's umbrella" in panel.names)
        await shown(pilot, "agent", "OK Alex, that is your umbrella.")


@pytest.mark.asyncio
async def test_events_reach_the_ui_images_progress_and_other_peoples_turns(alex, served) -> None:
    app = _app(alex)
    async with app.run_test(size=SIZE) as pilot:
        await ready(pilot)
        camera = app.query_one(CameraPane)
        await say(pilot, "show")  # the echo agent's camera image event
        await until(pilot, lambda: camera.query_one("#camera-image").image is not None)
        assert "a dot" in str(camera.query_one("#camera-caption").render())

        await say(pilot, "get my keys")
        progress = app.query_one(ProgressPanel)
        await until(pilot, lambda: "Here's your keys." in texts(app, "agent"))
        await until(pilot, lambda: progress.fraction("fetch") == 1.0)
        assert app.status.arm == "still" and not app.status.holding

        # Sam speaks from another client: everyone watching sees the reply
        with RemoteClient(served, Login("Sam", PASSWORDS["Sam"])) as sam:
            sam.say("hi from the kitchen")
        await until(pilot, lambda: "Sam said: hi from the kitchen" in texts(app, "agent"))


@pytest.mark.asyncio
async def test_escape_stops_a_busy_remote_agent_ahead_of_the_queue(alex) -> None:
    app = _app(alex)
    async with app.run_test(size=SIZE) as pilot:
        await ready(pilot)
        await say(pilot, "slow 5")
        await until(pilot, lambda: app.busy)
        await pilot.pause(0.3)  # the service is running it
        t0 = time.monotonic()
        await pilot.press("escape")
        await until(pilot, lambda: "Stopped." in texts(app, "agent"), timeout=4.0)
        assert time.monotonic() - t0 < 3.0  # not the 5 s of the turn
        await until(pilot, lambda: not app.busy)
        assert "Stopping the arm." in texts(app, "note")
        assert not texts(app, "error")


@pytest.mark.asyncio
async def test_sim_commands_say_they_are_not_available_remotely(alex) -> None:
    app = _app(alex)
    async with app.run_test(size=SIZE) as pilot:
        await ready(pilot)
        for command in ("/show mug_01", "/arrange cluttered", "/camera"):
            await say(pilot, command)
        await pilot.press("ctrl+o")
        await shown(pilot, "error", "Picking an object to show is")
        errors = texts(app, "error")
        assert len(errors) == 4 and all(NOT_REMOTE in e for e in errors)
        assert errors[0].startswith("`/show` is") and errors[2].startswith("`/camera` is")
        with pytest.raises(Exception, match=NOT_REMOTE):
            alex.robot.sim_place("mug_01", spot="show")  # the stand-in says so too


@pytest.mark.asyncio
async def test_a_viewer_watches_but_is_told_clearly_it_may_not_speak(served) -> None:
    service = _service(served, "Vic")
    try:
        app = _app(service)
        async with app.run_test(size=SIZE) as pilot:
            await ready(pilot)
            await say(pilot, "get my wallet")
            await shown(pilot, "error", "may not speak")
            assert not app.busy
    finally:
        service.close()


# -- a service that is down, or goes away -------------------------------------------------------
@pytest.mark.asyncio
async def test_no_service_is_a_clear_message_in_the_chat() -> None:
    service = _service(f"tcp/127.0.0.1:{free_port()}")
    app = _app(service)
    async with app.run_test(size=SIZE) as pilot:
        await shown(pilot, "error", "no pga agent is answering")
        assert app.status.robot == "unavailable"
    service.close()


@pytest.mark.asyncio
async def test_the_service_going_away_is_a_clear_message(auth_dir, tmp_path) -> None:
    serving = _serve(auth_dir, tmp_path / "memory")
    endpoint, _ = next(serving)
    service = _service(endpoint)
    try:
        app = _app(service)
        async with app.run_test(size=SIZE) as pilot:
            await ready(pilot)
            serving.close()  # the service stops
            await until(pilot, lambda: app.status.robot == "unavailable")
            await shown(pilot, "error", "The agent went away")
            await say(pilot, "hello")
            await shown(pilot, "error", "no pga agent is answering")
            assert not app.busy
            serving = _serve(auth_dir, tmp_path / "memory", endpoint)  # back on the same port
            next(serving)
            await until(pilot, lambda: app.status.robot == "connected")
            await shown(pilot, "note", "The agent is back.")
            await say(pilot, "hello again")
            await shown(pilot, "agent", "Alex said: hello again")
    finally:
        serving.close()
        service.close()


# -- the command line ---------------------------------------------------------------------------
def _run(monkeypatch, *argv: str) -> int:
    monkeypatch.setattr(cli, "_log_to_file", lambda path, verbose: None)
    return cli.main(["chat", *argv])


def test_the_cli_attaches_and_closes(monkeypatch, served, tmp_path) -> None:
    secret = tmp_path / "password"
    secret.write_text(PASSWORDS["Alex"] + "\n")
    ran: list = []
    monkeypatch.setattr(ChatApp, "run", lambda self: ran.append(self))
    argv = ("--agent", served, "--user", "Alex", "--password-file", str(secret))
    assert _run(monkeypatch, *argv) == 0
    [app] = ran
    service = app.service
    assert isinstance(service, RemoteChatService) and service.client is not None
    assert app.remote == f"{served} as Alex"
    assert service.client.session.is_closed()  # closed after the chat


def test_the_cli_says_clearly_when_the_login_fails_or_nothing_answers(
    monkeypatch, served, tmp_path, capsys
) -> None:
    wrong = tmp_path / "wrong"
    wrong.write_text("not-the-password\n")
    monkeypatch.setattr(ChatApp, "run", lambda self: pytest.fail("the chat must not start"))
    argv = ("--user", "Alex", "--password-file", str(wrong))
    assert _run(monkeypatch, "--agent", served, *argv) == 2
    assert "pga: no pga agent is answering" in capsys.readouterr().err
    assert _run(monkeypatch, "--agent", f"tcp/127.0.0.1:{free_port()}", "--user", "Alex") == 2
    assert "is `pga serve` running there?" in capsys.readouterr().err
    assert _run(monkeypatch, "--agent", served) == 2
    assert "--agent needs --user" in capsys.readouterr().err
    assert _run(monkeypatch, "--agent", served, "--user", "Alex", "--connect", "tcp/x:1") == 2
    assert "--connect names the robot node" in capsys.readouterr().err
    assert _run(monkeypatch, "--agent", served, "--user", "Alex", "--ca", "nowhere.pem") == 2
    assert "TLS needs all three" in capsys.readouterr().err
