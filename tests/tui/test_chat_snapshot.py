"""The main screen after a teach and a fetch, against a committed SVG snapshot
(`pytest tests/tui/test_chat_snapshot.py --snapshot-update` rewrites it after a deliberate
change; look at the SVG before committing it)."""

from __future__ import annotations

from tui.app import ChatApp
from tui.household import Choice
from tui.widgets import PromptInput

SIZE = (140, 42)


def test_main_screen_after_a_teach_and_a_fetch(snap_compare, fake) -> None:
    app = ChatApp(fake, choices=[Choice("pill_bottle_03")])

    async def run_before(pilot) -> None:
        prompt = pilot.app.query_one("#prompt", PromptInput)
        prompt.cursor_blink = False  # no blinking cursor: the same picture every time
        await pilot.app.workers.wait_for_complete()
        for text in ("this is my sleeping pills", "bring me my sleeping pills"):
            prompt.value = text
            await pilot.press("enter")
            await pilot.app.workers.wait_for_complete()
            await pilot.pause()
        await pilot.pause()

    assert snap_compare(app, terminal_size=SIZE, run_before=run_before)
