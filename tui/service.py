"""What the chat needs of the agent: `agent.service.AgentService`, or a fake in tests."""

from __future__ import annotations

from typing import Any, Protocol

from agent.events import EventBus, Reply
from memory.errors import MemoryStoreError
from skills.errors import PgaError

# Errors a person can act on: shown as a chat message, never as a traceback.
EXPECTED_ERRORS: tuple[type[Exception], ...] = (PgaError, MemoryStoreError)

# What the chat says of its sim commands when attached to a `pga serve` (tui.remote).
REMOTE_ONLY = (
    "not available when attached to a remote agent: it drives the sim directly, and "
    "`pga serve` offers only speaking, the events and the memory. Ask the agent instead, "
    "or run `pga chat` on the machine with the robot."
)


class ChatService(Protocol):
    """`start()` (optional, may block for seconds) is called from a worker thread; `say()`
    blocks while the robot works; `stop()` may be called from any thread at any time."""

    bus: EventBus
    robot: Any  # skills.robot.RobotClient (None until started)
    memory: Any  # memory.Memory (None until started)
    dialogue: Any  # agent.dialogue.DialogueManager: `.speaker`
    agent: Any  # agent.core.Agent: `known_objects()`, `warm_up()`

    def say(self, text: str, speaker: str | None = None, unsure: bool = False) -> list[Reply]: ...

    def stop(self) -> None: ...


def describe_error(exc: BaseException) -> str:
    """What to tell the person about an error (Markdown)."""
    from skills.robot import RobotUnavailable

    if isinstance(exc, RobotUnavailable):
        return (
            f"**The robot isn't answering** — {exc}. Is its node still running? "
            "Quit and start `pga chat` again, or check `pga sim`."
        )
    if isinstance(exc, EXPECTED_ERRORS):
        return f"**Sorry:** {exc}"
    return (
        f"**Something went wrong** ({type(exc).__name__}: {exc}). "
        "It's in the log; try again, or say *help*."
    )
