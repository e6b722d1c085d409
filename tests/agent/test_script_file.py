"""`load_script` refuses a script that would fail, or be taken wrongly, once the sim runs:
a ScriptError naming the file and the field, never a TypeError or a regex error."""

from __future__ import annotations

from pathlib import Path

import pytest

from agent.cli import main
from agent.script import ScriptError, load_script

GOOD = Path(__file__).parents[1] / "dialogues" / "restart_keeps_memory.yaml"


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("config: {bogus: 1}\nturns: []\n", "config: unknown key 'bogus'"),
        ("config: {views: four}\nturns: []\n", "config: `views` must be a whole number"),
        ("config: {views: 0}\nturns: []\n", "config: `views` must be from 1 to"),
        ("config: {hand_over: 1}\nturns: []\n", "config: `hand_over` must be true or false"),
        ("config: [views]\nturns: []\n", "`config` is a mapping"),
        ("reminiscence: abc\nturns: []\n", "`reminiscence` must be a whole number"),
        ("reminiscence: -5\nturns: []\n", "`reminiscence` must be a whole number, 0 or more"),
        ("seed: 1.5\nturns: []\n", "`seed` must be a whole number"),
        ("speaker: [Alex]\nturns: []\n", "`speaker` must be text"),
        ("taught: [{owner: Alex}]\nturns: []\n", "taught 1: give"),
        ("turns:\n  - say: hi\n    stop_after: abc\n", "turn 1: `stop_after` is seconds"),
        ("turns:\n  - say: hi\n    stop_after: -1\n", "turn 1: `stop_after` is seconds"),
        ('turns:\n  - say: hi\n    expect: {reply: "(["}\n', "turn 1: expect `reply` is not a"),
        ('turns:\n  - say: hi\n    expect: {no_reply: "*"}\n', "expect `no_reply` is not a"),
        ("turns:\n  - say: hi\n    expect: [reply]\n", "turn 1: expect keys are"),
        ("turns:\n  - arrange: messy\n", "turn 1: arrange: `kind` is one of"),
        ("turns:\n  - arrange: {kind: sparse, seed: x}\n", "arrange: `seed` must be a whole"),
        ("turns:\n  - show: 3\n", "turn 1: `show` must be text"),
        ("turns:\n  - restart: yes please\n", "turn 1: `restart` is true or false"),
        ("turns:\n  - say: hi\n    expect: {reply: [a, b]}\n", "expect `reply` is a regex, text"),
        ("turns:\n  - say: hi\n    expect: {reply: yes}\n", "(quote it), not a bool"),
        ("turns: " + "[" * 5000 + "]" * 5000 + "\n", "nested too deeply"),
    ],
)
def test_a_bad_field_is_named(tmp_path: Path, text: str, says: str) -> None:
    script = tmp_path / "bad.yaml"
    script.write_text(text)
    with pytest.raises(ScriptError) as exc:
        load_script(script)
    assert str(script) in str(exc.value) and says in str(exc.value)


def test_a_binary_file_is_not_a_script(tmp_path: Path) -> None:
    script = tmp_path / "noise.yaml"
    script.write_bytes(bytes(range(128, 256)) * 4)
    with pytest.raises(ScriptError, match="is not a text file"):
        load_script(script)


def test_pga_script_says_so_in_one_line(tmp_path: Path, capsys) -> None:
    script = tmp_path / "bad.yaml"
    script.write_text("config: {bogus: 1}\nturns: []\n")
    assert main(["script", str(script)]) == 2
    assert capsys.readouterr().err.startswith(f"pga: {script}: config: unknown key 'bogus'")


def test_the_written_forms_still_load() -> None:
    data = load_script(GOOD)
    assert data["config"] == {"views": 4, "finetune_epochs": 4}
    assert data["taught"][0]["instance"] == "pill_bottle_03"


def test_aliases_of_aliases_are_refused_before_they_are_expanded(tmp_path: Path) -> None:
    """ "Billion laughs": nine levels of aliases, each ten of the last, under a reply took
    92 s and 2.8 GB before a MemoryError (the regex check made a string of it)."""
    lines = ['a0: &a0 "lol"']
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, 10)]
    lines += ["turns:", "  - say: hi", "    expect: {reply: *a9}"]
    script = tmp_path / "laughs.yaml"
    script.write_text("\n".join(lines) + "\n")
    with pytest.raises(ScriptError, match="expect `reply` is a regex"):
        load_script(script)
