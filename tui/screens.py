"""The help screen and the object picker (modal screens over the chat)."""

from __future__ import annotations

from typing import ClassVar

from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Vertical, VerticalScroll
from textual.screen import ModalScreen
from textual.widgets import Label, Markdown, OptionList
from textual.widgets.option_list import Option

from agent.phrases import HELP
from tui.commands import COMMANDS_HELP
from tui.household import Choice

KEYS_HELP = """| key | |
|---|---|
| `Enter` | say it |
| `↑` `↓` | what you said before |
| `Esc` | stop the arm |
| `Ctrl+C` | stop the arm; twice: quit |
| `Ctrl+O` | hand the robot an object (put it on the show spot) |
| `Ctrl+T` | push to talk: press, speak, press again |
| `F1` `?` | this help |
| `F12` | save a screenshot (SVG and PNG; folder: `$PGA_SCREENSHOTS`) |
| `Ctrl+Q` | quit |
"""


class HelpScreen(ModalScreen[None]):
    """What a person can say, the commands and the keys."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("escape,f1,q,question_mark", "dismiss", "Close", show=True),
    ]
    DEFAULT_CSS = """
    HelpScreen { align: center middle; }
    HelpScreen > VerticalScroll {
        width: 90; max-width: 95%; height: 85%; border: thick $primary; background: $surface;
        padding: 0 1;
    }
    """

    def compose(self) -> ComposeResult:
        with VerticalScroll(id="help"):
            yield Markdown(HELP, id="help-phrases")
            yield Markdown("## Commands\n\n" + COMMANDS_HELP, id="help-commands")
            yield Markdown("## Keys\n\n" + KEYS_HELP, id="help-keys")
            yield Label("[dim]Esc closes this screen[/dim]")

    def action_dismiss(self, result: None = None) -> None:  # type: ignore[override]
        self.dismiss(result)


class PickerScreen(ModalScreen[str | None]):
    """Choose a household object to put on the show spot; dismisses with its name or None."""

    BINDINGS: ClassVar[list[BindingType]] = [Binding("escape", "cancel", "Cancel", show=True)]
    DEFAULT_CSS = """
    PickerScreen { align: center middle; }
    PickerScreen > Vertical {
        width: 64; height: 80%; border: thick $primary; background: $surface; padding: 0 1;
    }
    PickerScreen OptionList { height: 1fr; }
    """

    def __init__(self, choices: list[Choice]) -> None:
        super().__init__()
        self.choices = choices

    def compose(self) -> ComposeResult:
        with Vertical():
            yield Label("[b]Hand the robot an object[/b] — it goes on the show spot")
            options = [
                Option(
                    f"{c.instance}  [dim]{c.hint}[/dim]" if c.hint else c.instance, id=c.instance
                )
                for c in self.choices
            ]
            yield OptionList(*options, id="picker")

    def on_mount(self) -> None:
        self.query_one(OptionList).focus()

    def on_option_list_option_selected(self, event: OptionList.OptionSelected) -> None:
        self.dismiss(event.option.id)

    def action_cancel(self) -> None:
        self.dismiss(None)
