"""Every dialogue script in tests/dialogues/ runs against an embedded agent in the sim."""

from __future__ import annotations

from pathlib import Path

import pytest

from agent.script import ScriptError, load_script, run_script

SCRIPTS = sorted((Path(__file__).parents[1] / "dialogues").glob("*.yaml"))


def test_there_are_enough_scripts() -> None:
    assert len(SCRIPTS) >= 20
    for path in SCRIPTS:
        load_script(path)  # every file is a valid script


def test_an_unquoted_yes_or_no_is_refused(tmp_path: Path) -> None:
    # YAML reads a bare `no` as False: the agent would hear "False".
    script = tmp_path / "bad.yaml"
    script.write_text("turns:\n  - say: no\n")
    with pytest.raises(ScriptError, match="quote it"):
        load_script(script)


def test_unsure_is_true_or_false(tmp_path: Path) -> None:
    script = tmp_path / "bad.yaml"
    script.write_text("turns:\n  - say: get my keys\n    unsure: maybe\n")
    with pytest.raises(ScriptError, match="`unsure` is true or false"):
        load_script(script)


@pytest.mark.slow
@pytest.mark.parametrize("path", SCRIPTS, ids=[p.stem for p in SCRIPTS])
def test_script(path: Path) -> None:
    limit = load_script(path).get("known_limit")
    lines: list[str] = []
    results = run_script(path, echo=lines.append)
    failed = [r for r in results if r.failures]
    if limit:  # strict: once the agent gets it right, the note must go
        if failed:
            pytest.xfail(f"known limit: {limit}\n" + "\n".join(lines))
        pytest.fail(f"{path.name} passes now: remove its `known_limit` ({limit})")
    assert not failed, "\n".join(lines)
    assert len(results) == len(load_script(path)["turns"]), "\n".join(lines)
