"""The chat app against the scripted fake service: turns, images, memory, progress, stop,
errors, the robot commands and the help screen."""

from __future__ import annotations

import asyncio
import time

import pytest

from tests.tui.conftest import until
from tui.app import ChatApp
from tui.household import Choice
from tui.screens import HelpScreen, PickerScreen
from tui.widgets import CameraPane, ChatMessage, MemoryPanel, ProgressPanel, PromptInput

SIZE = (150, 45)
SHOW_BOX_EDGE = (290 + 1, 375)  # on the left edge of the box the fake grounds (SHOW_BOX)
CHOICES = [Choice("pill_bottle_03", "Alex's sleeping pills"), Choice("mug_01")]


def make_app(service, **kw) -> ChatApp:
    return ChatApp(service, choices=kw.pop("choices", CHOICES), **kw)


def texts(app: ChatApp, kind: str | None = None) -> list[str]:
    return [m.source for m in app.query(ChatMessage) if kind is None or m.has_class(kind)]


async def say(pilot, text: str) -> None:
    prompt = pilot.app.query_one("#prompt", PromptInput)
    prompt.value = text
    await pilot.press("enter")


async def settle(pilot) -> None:
    await pilot.app.workers.wait_for_complete()
    await pilot.pause()
    await pilot.pause()


@pytest.mark.asyncio
async def test_teach_then_fetch_shows_replies_the_image_and_the_memory(fake) -> None:
    app = make_app(fake)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        assert fake.started and app.ready
        assert app.query_one(MemoryPanel).names == []
        await pilot.click("#prompt")
        await pilot.press(*"this is my sleeping pills", "enter")
        await settle(pilot)
        assert fake.said == ["this is my sleeping pills"]
        assert texts(app, "user")[-1] == "this is my sleeping pills"
        assert "found your sleeping pills in 17" in texts(app, "agent")[-1]
        assert app.query_one(MemoryPanel).names == ["Alex's sleeping pills"]
        assert "10 views · found in 17 places" in str(app.query_one(".memory-row .facts").render())

        camera = app.query_one(CameraPane)
        before = camera.query_one("#camera-image").image
        await say(pilot, "bring me my sleeping pills")
        await settle(pilot)
        assert texts(app, "agent")[-1].startswith("Here's your sleeping pills")
        assert texts(app, "agent").count(texts(app, "agent")[-1]) == 1  # bus + return: once
        after = camera.query_one("#camera-image").image
        assert after is not None and after is not before
        # the grounded box is drawn on the picture in the first box colour
        assert after.getpixel(SHOW_BOX_EDGE) == (255, 64, 64)
        assert "fetching your sleeping pills" in str(camera.query_one("#camera-caption").render())
        assert app.status.holding is False and app.status.arm == "still"


@pytest.mark.asyncio
async def test_progress_bars_move_and_reach_100_percent(fake) -> None:
    app = make_app(fake)
    seen: list[float] = []
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        panel = app.query_one(ProgressPanel)
        assert panel.fraction("capture") == 0.0
        update = panel.update_task

        def spy(task: str, fraction: float, message: str = "") -> None:
            update(task, fraction, message)
            if task == "finetune":
                seen.append(panel.fraction("finetune"))

        panel.update_task = spy  # type: ignore[method-assign]
        await say(pilot, "this is my sleeping pills")
        await settle(pilot)
        assert panel.fraction("capture") == pytest.approx(1.0)
        assert panel.fraction("propagation") == pytest.approx(1.0)
        assert panel.fraction("finetune") == pytest.approx(1.0)
        assert seen == sorted(seen) and any(0.0 < f < 1.0 for f in seen), seen
        assert "fine-tuning" in str(app.query_one("#msg-finetune").render())


@pytest.mark.asyncio
@pytest.mark.parametrize("how", ["typed", "escape", "ctrl+c"])
async def test_stop_during_a_fetch_reaches_the_service_at_once(how: str, make_fake) -> None:
    fake = make_fake(block_fetch=True)
    app = make_app(fake)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        await say(pilot, "this is my sleeping pills")
        await settle(pilot)
        await say(pilot, "bring me my sleeping pills")
        await until(pilot, fake.fetch_started.is_set)
        assert app.busy and fake.stop_calls == []
        pressed = time.monotonic()
        if how == "typed":
            await say(pilot, "stop")
        else:
            await pilot.press(how)
        await until(pilot, lambda: bool(fake.stop_calls), timeout=1.0)
        assert fake.stop_calls[0] - pressed < 0.5
        await settle(pilot)
        assert not app.busy
        assert texts(app, "agent")[-1] == "Stopped."
        assert fake.said == ["this is my sleeping pills", "bring me my sleeping pills"]
        assert app.is_running  # one Ctrl+C stops, it does not quit


@pytest.mark.asyncio
async def test_a_second_ctrl_c_quits(fake) -> None:
    app = make_app(fake)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        await pilot.press("ctrl+c")
        await settle(pilot)
        assert app.is_running and fake.stop_calls
        assert "Ctrl+C" in texts(app, "note")[-1]
        await pilot.press("ctrl+c")
        await pilot.pause()
    assert app.return_code == 0


@pytest.mark.asyncio
async def test_typing_while_busy_is_refused_not_sent(fake) -> None:
    fake.block_fetch = True
    app = make_app(fake)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        await say(pilot, "this is my sleeping pills")
        await settle(pilot)
        await say(pilot, "bring me my sleeping pills")
        await until(pilot, fake.fetch_started.is_set)
        await say(pilot, "what do you know?")
        await pilot.pause()
        assert "still busy" in texts(app, "note")[-1]
        assert "what do you know?" not in fake.said
        fake.robot.calls.clear()
        await say(pilot, "/arrange cluttered")
        await pilot.pause()
        assert "wait until it's done" in texts(app, "note")[-1] and fake.robot.calls == []
        fake.stop()
        await settle(pilot)


@pytest.mark.asyncio
async def test_a_dead_robot_node_is_a_message_not_a_traceback(fake) -> None:
    app = make_app(fake)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        fake.robot.dead = True
        await say(pilot, "bring me my wallet")
        await settle(pilot)
        error = texts(app, "error")[-1]
        assert "robot isn't answering" in error and "pga sim" in error
        assert "Traceback" not in error
        assert not app.busy and app.is_running
        await say(pilot, "/arrange cluttered")
        await settle(pilot)
        assert "robot isn't answering" in texts(app, "error")[-1]


@pytest.mark.asyncio
async def test_a_service_that_does_not_start_says_why(fake) -> None:
    def broken() -> None:
        from agent.simproc import SimStartError

        raise SimStartError("the sim node did not come up; its log: /tmp/node.log")

    fake.start = broken  # type: ignore[method-assign]
    app = make_app(fake)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        assert "the sim node did not come up" in texts(app, "error")[-1]
        assert app.status.robot == "unavailable" and not app.ready
        await say(pilot, "bring me my wallet")
        await pilot.pause()
        assert "still starting" in texts(app, "note")[-1] and fake.said == []


@pytest.mark.asyncio
async def test_show_and_arrange_call_the_robot_and_refresh_the_camera(fake) -> None:
    app = make_app(fake)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        fake.robot.calls.clear()
        await say(pilot, "/show pill_bottle_03")
        await settle(pilot)
        assert fake.robot.calls == [("sim_place", "pill_bottle_03", "show"), ("camera",)]
        assert "on the show spot" in texts(app, "note")[-1]
        assert "pill_bottle_03 on the show spot" in str(app.query_one("#camera-caption").render())

        fake.robot.calls.clear()
        await say(pilot, "/arrange cluttered 7")
        await settle(pilot)
        assert fake.robot.calls == [("sim_reset", "cluttered", 7), ("camera",)]
        assert "cluttered" in texts(app, "note")[-1] and "7 things" in texts(app, "note")[-1]

        await say(pilot, "/arrange messy")
        await pilot.pause()
        assert "unknown arrangement 'messy'" in texts(app, "error")[-1]


@pytest.mark.asyncio
async def test_the_picker_puts_the_chosen_object_on_the_show_spot(fake) -> None:
    app = make_app(fake)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        fake.robot.calls.clear()
        await pilot.press("ctrl+o")
        await pilot.pause()
        assert isinstance(app.screen, PickerScreen)
        await pilot.press("down", "enter")  # the second choice: mug_01
        await settle(pilot)
        assert not isinstance(app.screen, PickerScreen)
        assert fake.robot.calls[0] == ("sim_place", "mug_01", "show")


@pytest.mark.asyncio
async def test_the_help_screen_opens_and_closes(fake) -> None:
    app = make_app(fake)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        await pilot.press("f1")
        await pilot.pause()
        assert isinstance(app.screen, HelpScreen)
        phrases = app.screen.query_one("#help-phrases").source
        assert "this is my sleeping pills" in phrases
        assert "/arrange" in app.screen.query_one("#help-commands").source
        await pilot.press("escape")
        await pilot.pause()
        assert not isinstance(app.screen, HelpScreen)
        await say(pilot, "/help")
        await pilot.pause()
        assert isinstance(app.screen, HelpScreen)


@pytest.mark.asyncio
async def test_input_history_walks_back_and_forth(fake) -> None:
    app = make_app(fake)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        for line in ("help", "what do you know?"):
            await say(pilot, line)
            await settle(pilot)
        prompt = app.query_one("#prompt", PromptInput)
        await pilot.press(*"q?")  # typed into the line: not quit, not help
        assert prompt.value == "q?" and app.is_running and not isinstance(app.screen, HelpScreen)
        prompt.value = ""
        await pilot.press(*"draft")
        await pilot.press("up")
        assert prompt.value == "what do you know?"
        await pilot.press("up", "up")
        assert prompt.value == "help"
        await pilot.press("down", "down")
        assert prompt.value == "draft"


@pytest.mark.asyncio
async def test_push_to_talk_without_a_microphone_says_type_instead(fake, monkeypatch) -> None:
    from tui import voice

    def no_voice() -> None:
        raise voice.VoiceUnavailable(voice.NO_MICROPHONE)

    monkeypatch.setattr(voice.PushToTalk, "open", staticmethod(no_voice))
    app = make_app(fake)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        await pilot.press("ctrl+t")
        await settle(pilot)
        assert texts(app, "error")[-1] == "no microphone found — type instead"
        assert app._talk_stop is None  # a second press starts again, it does not hang


@pytest.mark.asyncio
async def test_events_from_a_foreign_thread_reach_the_ui(fake) -> None:
    from agent.events import Progress

    app = make_app(fake)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        await asyncio.to_thread(fake.bus.publish, Progress("reminiscence", 0.5, "60 tables"))
        await pilot.pause()
        assert app.query_one(ProgressPanel).fraction("reminiscence") == pytest.approx(0.5)


@pytest.mark.asyncio
async def test_push_to_talk_missing_twice_suggests_a_voice_profile(fake) -> None:
    from tui.messages import Heard

    app = make_app(fake)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        app.post_message(Heard("", speaker="Alex", enrolled=False))
        await settle(pilot)
        assert "pga voice enrol" not in texts(app)[-1]
        app.post_message(Heard("", speaker="Alex", enrolled=False))
        await settle(pilot)
        assert "`pga voice enrol --user Alex`" in texts(app)[-1]
        app.post_message(Heard("", speaker="Kim", enrolled=True))  # has one: no tip
        app.post_message(Heard("", speaker="Kim", enrolled=True))
        await settle(pilot)
        assert "pga voice enrol" not in texts(app)[-1]
