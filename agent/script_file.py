"""Reading and checking a dialogue script file (the format: `agent.script`): everything that
would fail, or be taken wrongly, once the sim is running is refused first, naming the file
and the field."""

from __future__ import annotations

import re
from pathlib import Path

import yaml

from skills.errors import PgaError

TURN_KEYS = {
    "say", "show", "arrange", "restart", "expect", "speaker", "remove", "stop_after", "unsure"
}  # fmt: skip
EXPECT_KEYS = {"reply", "no_reply", "intent", "grounded", "held", "speaker"}
TAUGHT_REQUIRED = {"owner", "name", "instance"}
TAUGHT_KEYS = TAUGHT_REQUIRED | {"paraphrases"}
_KIND_WORDS = {int: "a whole number", float: "a number", bool: "true or false", str: "text"}


class ScriptError(PgaError):
    """A script file that cannot be run as written."""


def load_script(path: str | Path) -> dict:
    """The script at `path`, checked field by field: ScriptError names the file and the field
    of anything that would fail (or be taken wrongly) once the sim is running."""
    try:
        data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise ScriptError(f"{path} is not a text file: a script is YAML text") from None
    except RecursionError:
        raise ScriptError(f"cannot read script {path}: nested too deeply") from None
    except (OSError, yaml.YAMLError) as exc:
        raise ScriptError(f"cannot read script {path}: {exc}") from None
    if not isinstance(data, dict) or not isinstance(data.get("turns"), list):
        raise ScriptError(f"{path}: a script is a mapping with a list of `turns`")
    _check_top(path, data)
    for i, turn in enumerate(data["turns"]):
        if not isinstance(turn, dict) or not set(turn) <= TURN_KEYS:
            raise ScriptError(f"{path}: turn {i + 1} must use only {sorted(TURN_KEYS)}")
        if "say" in turn and not isinstance(turn["say"], str):
            raise ScriptError(
                f"{path}: turn {i + 1}: `say` must be text — quote it (YAML reads "
                f'{turn["say"]!r} as a {type(turn["say"]).__name__}, e.g. say: "no")'
            )
        _check_turn(f"{path}: turn {i + 1}", turn)
    return data


def _check_top(path: str | Path, data: dict) -> None:
    from agent.core import AgentConfig
    from agent.learn_cli import MAX_VIEWS

    for key in ("seed", "reminiscence"):
        if key in data:
            _whole(f"{path}: `{key}`", data[key])
    for key in ("household", "speaker", "known_limit"):
        if key in data and not isinstance(data[key], str):
            raise ScriptError(f"{path}: `{key}` must be text, not {data[key]!r}")
    config = data.get("config") or {}
    if not isinstance(config, dict):
        raise ScriptError(f"{path}: `config` is a mapping, e.g. config: {{views: 4}}")
    defaults = vars(AgentConfig())  # each field's type is its default's
    for key, value in config.items():
        if key not in defaults:
            raise ScriptError(f"{path}: config: unknown key {key!r}; use {sorted(defaults)}")
        want = type(defaults[key])
        ok = isinstance(value, want) and (want is bool or not isinstance(value, bool))
        if want is float and isinstance(value, int) and not isinstance(value, bool):
            ok = True  # `finetune_seconds: 45` is 45.0
        if not ok:
            kind = _KIND_WORDS.get(want, want.__name__)
            raise ScriptError(f"{path}: config: `{key}` must be {kind}, not {value!r}")
    if "views" in config and not 1 <= config["views"] <= MAX_VIEWS:
        raise ScriptError(f"{path}: config: `views` must be from 1 to {MAX_VIEWS}")
    taught = data.get("taught") or []
    if not isinstance(taught, list):
        raise ScriptError(f"{path}: `taught` is a list of {{owner, name, instance}}")
    for k, t in enumerate(taught, start=1):
        where = f"{path}: taught {k}"
        if not isinstance(t, dict) or not TAUGHT_REQUIRED <= set(t) <= TAUGHT_KEYS:
            raise ScriptError(f"{where}: give {sorted(TAUGHT_REQUIRED)} (and `paraphrases`)")
        if not all(isinstance(t[key], str) and t[key].strip() for key in TAUGHT_REQUIRED):
            raise ScriptError(f"{where}: {sorted(TAUGHT_REQUIRED)} must be text")
        phrases = t.get("paraphrases", [])
        if not isinstance(phrases, list) or not all(isinstance(p, str) for p in phrases):
            raise ScriptError(f"{where}: `paraphrases` is a list of text")


def _check_turn(where: str, turn: dict) -> None:
    if "unsure" in turn and not isinstance(turn["unsure"], bool):
        raise ScriptError(f"{where}: `unsure` is true or false")
    if "restart" in turn and not isinstance(turn["restart"], bool):
        raise ScriptError(f"{where}: `restart` is true or false")
    for key in ("show", "remove", "speaker"):
        if key in turn and not isinstance(turn[key], str):
            raise ScriptError(f"{where}: `{key}` must be text, not {turn[key]!r}")
    if "stop_after" in turn:
        wait = turn["stop_after"]
        if isinstance(wait, bool) or not isinstance(wait, int | float) or not 0 <= wait < 600:
            raise ScriptError(f"{where}: `stop_after` is seconds (e.g. 0.3), not {wait!r}")
    if "arrange" in turn:
        _check_arrange(where, turn["arrange"])
    expect = turn.get("expect") or {}
    if not isinstance(expect, dict) or set(expect) - EXPECT_KEYS:
        raise ScriptError(f"{where}: expect keys are {sorted(EXPECT_KEYS)}")
    for key in ("reply", "no_reply"):
        if key in expect:
            if not isinstance(expect[key], str):  # a list of aliases of aliases is gigabytes
                raise ScriptError(f"{where}: expect `{key}` is a regex, text (quote it), not "
                                  f"a {type(expect[key]).__name__}")  # fmt: skip
            try:
                re.compile(expect[key])
            except re.error as exc:
                raise ScriptError(f"{where}: expect `{key}` is not a regex: {exc}") from None


def _check_arrange(where: str, spec) -> None:
    from agent.learning import KINDS

    spec = {"kind": spec} if isinstance(spec, str) else spec
    if not isinstance(spec, dict) or not set(spec) <= {"kind", "seed", "include"}:
        raise ScriptError(f"{where}: `arrange` is a kind or {{kind, seed, include}}")
    if spec.get("kind", "heterogeneous") not in KINDS:
        raise ScriptError(f"{where}: arrange: `kind` is one of {', '.join(KINDS)}")
    if "seed" in spec:
        _whole(f"{where}: arrange: `seed`", spec["seed"])
    include = spec.get("include", [])
    if not isinstance(include, list) or not all(isinstance(n, str) for n in include):
        raise ScriptError(f"{where}: arrange: `include` is a list of instance names")


def _whole(where: str, value) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ScriptError(f"{where} must be a whole number, 0 or more, not {value!r}")
