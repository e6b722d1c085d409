"""The chat's parts without the app: commands, stop words, boxes drawn on pictures, the status
line, the household picker list, the memory summary (against a real memory), screenshots,
push-to-talk with a fake recogniser and microphone."""

from __future__ import annotations

import threading
import time
import wave
from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image

from agent.events import GraspResult, MemoryChanged, Motion, Progress, Status
from tui.commands import Arrange, CommandError, Show, Simple, is_stop, parse_command
from tui.household import household_objects
from tui.images import BOX_COLOURS, draw_boxes, thumbnail
from tui.status import StatusView


def test_commands_parse_and_bad_ones_say_how() -> None:
    assert parse_command("bring me my wallet") is None
    assert parse_command("/show pill_bottle_03") == Show("pill_bottle_03")
    assert parse_command("/show") == Show(None)
    assert parse_command("/arrange Cluttered 7") == Arrange("cluttered", 7)
    assert parse_command("/arrange sparse") == Arrange("sparse", None)
    assert parse_command("/HELP") == Simple("help")
    with pytest.raises(CommandError, match="sparse, heterogeneous, homogeneous, cluttered"):
        parse_command("/arrange messy")
    with pytest.raises(CommandError, match="whole number"):
        parse_command("/arrange sparse x")
    with pytest.raises(CommandError, match="/show, /arrange"):
        parse_command("/dance")
    with pytest.raises(CommandError):
        parse_command("/")


def test_stop_words() -> None:
    assert is_stop("stop") and is_stop("Stop!") and is_stop(" halt ") and is_stop("stop it")
    assert not is_stop("stop bringing me things tomorrow") and not is_stop("bring my stopwatch")


def test_boxes_are_drawn_with_their_labels() -> None:
    image = Image.new("RGB", (200, 150), (10, 10, 10))
    out = draw_boxes(image, [((50, 60, 120, 140), "your pills"), ((5, 5, 40, 40), "")])
    assert image.getpixel((50, 100)) == (10, 10, 10)  # the input is left alone
    assert out.getpixel((50, 100)) == BOX_COLOURS[0]  # left edge of the first box
    assert out.getpixel((5, 20)) == BOX_COLOURS[1]
    tag = np.asarray(out)[35:58, 52:100]  # the label's tag, above the first box
    assert (tag == BOX_COLOURS[0]).all(axis=-1).mean() > 0.5 and (tag == 0).any()
    assert thumbnail(out, (50, 60, 120, 140)).size[1] <= 64


def test_status_view_follows_the_events() -> None:
    view = StatusView(reminiscence_goal=400)
    assert "robot starting" in view.render()
    view = view.apply(Status("busy", speaker="Anna", reminiscence=120))
    assert (view.state, view.speaker, view.reminiscence) == ("busy", "Anna", 120)
    view = view.apply(Motion("moving", "fetching wallet"))
    view = view.apply(GraspResult(True, "wallet"))
    assert view.arm == "moving" and view.holding
    assert "holding something" in view.render() and "busy" in view.render()
    view = view.apply(Motion("idle"))
    assert view.arm == "still" and not view.holding
    view = view.apply(Progress("finetune", 0.4, ""))
    assert view.model == "training"
    view = view.apply(MemoryChanged("model"))
    assert view.model == "ready"
    view = view.apply(Progress("reminiscence", 0.5, ""))
    assert view.reminiscence == 200 and "200/400 tables" in view.render()
    assert view.with_robot_state(moving=True, holding=False).arm == "moving"


def test_household_objects_list_the_demo_home_and_survive_a_missing_one() -> None:
    demo = household_objects("demo")
    names = [c.instance for c in demo]
    assert names[0] == "pill_bottle_03" and demo[0].hint == "Alex's sleeping pills"
    assert "wallet_01" in names and len(names) == len(set(names))
    assert household_objects("no_such_home") == []


def test_memory_summary_reads_a_real_memory(tmp_path) -> None:
    import io

    from memory import Memory
    from tui.memory_view import summarise

    buf = io.BytesIO()
    rgb = np.zeros((120, 160, 3), dtype=np.uint8)
    rgb[40:80, 60:100] = (250, 0, 0)  # the object, red
    Image.fromarray(rgb).save(buf, format="PNG")
    with Memory.open(tmp_path / "mem") as mem:
        user = mem.ensure_user("Alex")
        obj = mem.add_object(user.id, "sleeping pills")
        for _ in range(3):
            image = mem.add_image("view", buf.getvalue(), 160, 120, object_id=obj.id)
            mem.add_nodes(
                image.id, [[60, 40, 100, 80]], np.ones((1, 8), np.float32), "enc",
                labels=[obj.id], source="view",
            )  # fmt: skip
        [summary] = summarise(mem)
    assert (summary.owner, summary.name, summary.views, summary.propagated) == (
        "Alex", "sleeping pills", 3, 0,
    )  # fmt: skip
    assert summary.thumb is not None
    centre = summary.thumb.getpixel((summary.thumb.width // 2, summary.thumb.height // 2))
    assert centre == (250, 0, 0)  # cropped to the object's box, not the whole frame


class _FakeStream:
    def __init__(self, callback, **_kw) -> None:
        self.callback = callback

    def __enter__(self):
        self.callback(np.full((1600, 1), 7, dtype=np.int16), 1600, None, None)
        return self

    def __exit__(self, *exc) -> None:
        pass


def test_push_to_talk_records_and_transcribes_with_what_agent_voice_offers(tmp_path) -> None:
    from tui.voice import SAMPLE_RATE, PushToTalk

    sd = SimpleNamespace(InputStream=_FakeStream, PortAudioError=OSError)
    heard: list = []

    def transcribe(audio, sample_rate):
        heard.append((audio.shape, sample_rate))
        return SimpleNamespace(text=" bring me my wallet ", ok=True)

    ptt = PushToTalk(SimpleNamespace(transcribe=transcribe), sd)
    stop = threading.Event()
    stop.set()
    audio = ptt.record(stop)
    assert audio.shape == (1600,) and audio.dtype == np.int16
    assert ptt.transcribe(audio) == "bring me my wallet"
    assert heard == [((1600,), SAMPLE_RATE)]

    unsure = PushToTalk(
        SimpleNamespace(transcribe=lambda a: SimpleNamespace(text="x", ok=False)), sd
    )
    assert unsure.transcribe(audio) == ""

    def transcribe_wav(path):
        with wave.open(path) as w:
            assert (w.getframerate(), w.getnframes()) == (SAMPLE_RATE, 1600)
        return "get my keys"

    assert PushToTalk(SimpleNamespace(transcribe_wav=transcribe_wav), sd).transcribe(audio) == (
        "get my keys"
    )


def test_push_to_talk_hears_while_it_records_when_agent_voice_offers_it() -> None:
    from tui.voice import PushToTalk

    sd = SimpleNamespace(InputStream=_FakeStream, PortAudioError=OSError)
    events: list = []

    class Hearing:
        def feed(self, block) -> None:
            events.append(("feed", len(block)))

        def finish(self):
            events.append("finish")
            return SimpleNamespace(text=" get my keys ", ok=True, unsure=True)

        def cancel(self) -> None:
            events.append("cancel")

    def hearing(memory=None, speaker=None):
        events.append(("hearing", memory, speaker))
        return Hearing()

    class Talking:  # a microphone that gives three blocks, 20 ms apart, then the key
        def __init__(self, callback, **_kw) -> None:
            self.callback = callback

        def __enter__(self):
            events.append("recording")

            def talk() -> None:
                for n in (1600, 800, 480):
                    time.sleep(0.02)
                    self.callback(np.full((n, 1), 7, dtype=np.int16), n, None, None)
                stop.set()

            threading.Thread(target=talk).start()
            return self

        def __exit__(self, *exc) -> None:
            pass

    ptt = PushToTalk(SimpleNamespace(hearing=hearing), SimpleNamespace(
        InputStream=Talking, PortAudioError=OSError))  # fmt: skip
    stop = threading.Event()
    assert ptt.listen(stop, memory="the memory", speaker="Alex") == ("get my keys", True)
    # recording before the recogniser loads; every block heard, in order
    assert events[:2] == ["recording", ("hearing", "the memory", "Alex")]
    assert events[2:] == [("feed", 1600), ("feed", 800), ("feed", 480), "finish"]
    assert ptt.take_heard().text == " get my keys "  # for the voice profile to learn from

    events.clear()
    stop.set()  # ended at once: the block the microphone gave is still heard
    quick = PushToTalk(SimpleNamespace(hearing=hearing), sd)
    assert quick.listen(stop, memory="the memory", speaker="Alex") == ("get my keys", True)
    assert events == [("hearing", "the memory", "Alex"), ("feed", 1600), "finish"]

    class Broken(Hearing):
        def feed(self, block) -> None:
            raise RuntimeError("decoder failed")

    events.clear()
    broken = PushToTalk(SimpleNamespace(hearing=lambda: Broken()), sd)
    with pytest.raises(RuntimeError, match="decoder failed"):
        broken.listen(stop)
    assert events == ["cancel"]  # the recogniser is let go

    heard: list = []  # without `hearing`: recorded first, then transcribed
    older = PushToTalk(SimpleNamespace(transcribe=lambda a: heard.append(len(a)) or "hi"), sd)
    assert older.listen(stop) == ("hi", False) and heard == [1600]


def test_the_png_screenshot_draws_cells_and_half_blocks() -> None:
    from rich.segment import Segment
    from rich.style import Style

    from tui.screenshot import CELL, render_lines

    line = [Segment("▀", Style(color="#ff0000", bgcolor="#0000ff")), Segment("a_", Style())]
    image = render_lines([line], 3)
    cw, ch = CELL
    assert image.size == (3 * cw, ch)
    assert image.getpixel((cw // 2, 2)) == (255, 0, 0)  # top half: the foreground
    assert image.getpixel((cw // 2, ch - 2)) == (0, 0, 255)  # bottom half: the background
    assert len(np.unique(np.asarray(image)[:, cw:].reshape(-1, 3), axis=0)) > 1  # glyphs drawn
