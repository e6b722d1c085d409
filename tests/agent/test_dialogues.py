"""Every dialogue script in tests/dialogues/ runs against an embedded agent in the sim."""

from __future__ import annotations

from pathlib import Path

import pytest

from agent.script import load_script, run_script

SCRIPTS = sorted((Path(__file__).parents[1] / "dialogues").glob("*.yaml"))


def test_there_are_enough_scripts() -> None:
    assert len(SCRIPTS) >= 20
    for path in SCRIPTS:
        load_script(path)  # every file is a valid script


@pytest.mark.slow
@pytest.mark.parametrize("path", SCRIPTS, ids=[p.stem for p in SCRIPTS])
def test_script(path: Path) -> None:
    lines: list[str] = []
    results = run_script(path, echo=lines.append)
    failed = [r for r in results if r.failures]
    assert not failed, "\n".join(lines)
    assert len(results) == len(load_script(path)["turns"]), "\n".join(lines)
