"""Layering guard: the agent and memory layers import without torch, mujoco or textual.

Run in a fresh interpreter, so what other tests imported does not count (the harlequin
import-hygiene test is the model).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("torch", "mujoco", "textual", "open3d", "transformers")


def _loaded_after(statement: str) -> list[str]:
    code = (
        f"import json, sys\n{statement}\n"
        f"print(json.dumps(sorted(m for m in {list(HEAVY)!r} if m in sys.modules)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize(
    "statement",
    [
        "import agent",
        "import memory",
        "import agent.cli",
        "import skills.protocol",
        "import agent.cli; agent.cli.build_parser()",
    ],
)
def test_light_layers_import_without_heavy_dependencies(statement: str) -> None:
    assert _loaded_after(statement) == []


def test_the_guard_can_fail() -> None:
    """The check itself sees a heavy import when there is one."""
    assert _loaded_after("import mujoco") == ["mujoco"]
