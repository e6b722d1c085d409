"""Where the agent's pieces come from: the memory, the robot (a running node, or a sim node
started for the occasion), the encoders and the grounders. Shared by the CLI, the dialogue
manager and the chat UI."""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

log = logging.getLogger(__name__)

GENERIC_CHECKPOINT = (
    Path(__file__).resolve().parents[1] / "skills" / "assets" / "generic_grounder.pt"
)


def memory_path(arg: str | None = None) -> Path | None:
    """`--memory` wins, then $PGA_MEMORY; None means the memory package's default."""
    return (
        Path(arg)
        if arg
        else (Path(os.environ["PGA_MEMORY"]) if os.environ.get("PGA_MEMORY") else None)
    )


@contextmanager
def robot_connection(
    connect: str | None,
    robot: str = "sim",
    household: str = "demo",
    fast: bool = True,
    start: bool = True,
) -> Iterator:
    """A RobotClient to the node at `connect`; if none answers there and `start` is set, a
    sim node is started for the duration (in its own process, as always)."""
    from agent.simproc import start_sim
    from skills.robot import RobotClient, RobotUnavailable

    if connect:
        client = RobotClient(robot, [connect])
        try:
            client.wait_until_ready(timeout=3.0)
        except RobotUnavailable:
            client.close()
            if not start:
                raise
        else:
            try:
                yield client
            finally:
                client.close()
            return
    args = ["--household", household] + (["--fast"] if fast else [])
    with start_sim(*args, robot=robot) as node, RobotClient(robot, [node.endpoint]) as client:
        client.wait_until_ready()
        yield client


def load_generic(path: Path | None = None):
    """The generic grounder: the committed checkpoint (`pga train generic` rebuilds it)."""
    from skills.errors import PgaError
    from skills.ground import Grounder

    path = path or GENERIC_CHECKPOINT
    if not path.exists():
        raise PgaError(
            f"no generic grounding model at {path}; "
            "build it with `pga train generic` (about 10 minutes)"
        )
    return Grounder.from_bytes(path.read_bytes())


def load_personal(memory, generic):
    """The newest personal grounder in memory (trained for the current objects), or the
    generic one when none fits."""
    from skills.ground import Grounder

    record = memory.latest_model("personal")
    if record is None:
        return generic
    model = Grounder.from_bytes(memory.model_bytes(record.id))
    if model.meta.get("encoder_id") != generic.meta.get("encoder_id"):
        log.warning("personal model made with another encoder; using the generic model")
        return generic
    return model
