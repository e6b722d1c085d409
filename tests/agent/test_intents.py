"""Intent parsing: the utterance table with the real encoder, plus the behaviours around it."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from agent.intents import (
    Intent,
    IntentConfig,
    IntentKind,
    KnownObject,
    MatchHow,
    ObjectMatch,
    Question,
    parse,
)

TABLE = Path(__file__).with_name("intents_table.yaml")
MIN_ACCURACY = 0.97
_CHECKED = ("question", "object_phrase", "owner", "general_indicator", "new_name", "speaker")


def load_table() -> dict[str, Any]:
    return yaml.safe_load(TABLE.read_text(encoding="utf-8"))


def known_objects(table: dict[str, Any]) -> list[KnownObject]:
    return [
        KnownObject(k["id"], k["owner"], k["name"], tuple(k.get("paraphrases", ())))
        for k in table["known"]
    ]


def utterance(case: dict[str, Any]) -> str:
    say = case["say"]
    return say["repeat"] * say["times"] if isinstance(say, dict) else say


def _id(m: ObjectMatch | None) -> str | None:
    return None if m is None else str(m.object_id)


def mismatches(case: dict[str, Any], intent: Intent) -> list[str]:
    """What `intent` gets wrong against the table row (empty: fully correct)."""
    out = []

    def want(name: str, expected: Any, got: Any) -> None:
        if expected != got:
            out.append(f"{name}: want {expected!r}, got {got!r}")

    want("kind", case["kind"], str(intent.kind))
    want("match", case.get("match"), _id(intent.match))
    want("other", case.get("other"), _id(intent.other_owner_match))
    for slot in _CHECKED:
        if slot in case:
            got = getattr(intent, slot)
            want(slot, case[slot], None if got is None else str(got))
    if "candidates" in case:
        want("candidates", sorted(case["candidates"]), sorted(map(_id, intent.candidates)))
    if "how" in case:
        want("how", case["how"], intent.match and str(intent.match.how))
    if "reason" in case:
        want("reason", case["reason"], intent.reason)
    return out


class FakeEncoder:
    """Bag-of-words vectors: deterministic, no model; same words -> cosine 1."""

    def __init__(self) -> None:
        self.calls: list[list[str]] = []

    def embed(self, texts: Sequence[str]) -> np.ndarray:
        self.calls.append(list(texts))
        out = np.zeros((len(texts), 64), dtype=np.float32)
        for i, text in enumerate(texts):
            for word in text.lower().split():
                out[i, sum(map(ord, word)) % 64] += 1.0
        norms = np.linalg.norm(out, axis=1, keepdims=True)
        return out / np.where(norms == 0, 1.0, norms)


@pytest.fixture(scope="module")
def table() -> dict[str, Any]:
    return load_table()


@pytest.fixture(scope="module")
def known(table: dict[str, Any]) -> list[KnownObject]:
    return known_objects(table)


@pytest.fixture(scope="module")
def owners(table: dict[str, Any]) -> tuple[str, ...]:
    return tuple(table["owners"])


@pytest.fixture(scope="module")
def encoder() -> Iterator[Any]:
    """The real MiniLM. One utterance at a time runs fastest on one thread (4x on a busy box)."""
    import torch

    from skills.text import shared_text_encoder

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield shared_text_encoder()
    finally:
        torch.set_num_threads(threads)


# --- the table -------------------------------------------------------------------------------


def test_table_covers_every_kind_and_question(table: dict[str, Any]) -> None:
    cases = table["cases"]
    assert len(cases) >= 150
    assert {c["kind"] for c in cases} == {str(k) for k in IntentKind}
    assert {c["question"] for c in cases if "question" in c} == {str(q) for q in Question}


def test_table_accuracy_with_the_real_encoder(table, known, owners, encoder) -> None:
    failures = []
    for case in table["cases"]:
        intent = parse(
            utterance(case), case.get("as", table["speaker"]), known, owners, encoder=encoder
        )
        wrong = mismatches(case, intent)
        if wrong:
            failures.append(f"{utterance(case)[:60]!r} ({case.get('as', 'Alex')}): {wrong}")
    accuracy = 1 - len(failures) / len(table["cases"])
    print(f"\nintent table: {accuracy:.1%} of {len(table['cases'])} fully correct")
    for line in failures:
        print("  FAIL", line)
    assert accuracy >= MIN_ACCURACY, "\n".join(failures)


# --- owners ----------------------------------------------------------------------------------


def test_my_wallet_is_the_speakers_wallet(known, owners, encoder) -> None:
    for speaker in ("Alex", "Sam"):
        intent = parse("get my wallet", speaker, known, owners, encoder=encoder)
        assert intent.match is not None and intent.match.owner == speaker
        assert intent.match.object_id == f"{speaker.lower()}-wallet"


def test_another_owners_object_is_reported_not_matched(known, owners, encoder) -> None:
    intent = parse("bring me my vitamins", "Alex", known, owners, encoder=encoder)
    assert intent.kind is IntentKind.FETCH and intent.owner == "Alex"
    assert intent.match is None
    assert intent.other_owner_match is not None
    assert intent.other_owner_match.object_id == "sam-vitamins"
    assert intent.other_owner_match.owner == "Sam"


def test_no_paraphrase_reaches_another_owners_object(known, owners, encoder) -> None:
    """Sam's "the medicine that helps me sleep" never resolves to Alex's pills."""
    intent = parse("bring me the medicine that helps me sleep", "Sam", known, owners, encoder)
    assert intent.owner == "Sam" and intent.match is None
    assert _id(intent.other_owner_match) == "alex-pills"


def test_owner_names_are_case_insensitive(known, owners, encoder) -> None:
    for text in ("get ANNA'S keys", "get anna's keys", "get annas keys"):
        intent = parse(text, "Alex", known, owners, encoder=encoder)
        assert intent.owner == "Anna" and _id(intent.match) == "anna-keys", text


# --- matching --------------------------------------------------------------------------------


def test_match_kinds(known, owners, encoder) -> None:
    hows = {
        "get my wallet": MatchHow.NAME,
        "get my sleep medication": MatchHow.PARAPHRASE,
        "get my wallett": MatchHow.FUZZY,
        "get the medicine that helps me sleep": MatchHow.SEMANTIC,
    }
    for text, how in hows.items():
        intent = parse(text, "Alex", known, owners, encoder=encoder)
        assert intent.match is not None and intent.match.how is how, (text, intent.match)
        assert 0 < intent.match.score <= 1


def test_ambiguous_phrase_lists_candidates(known, owners, encoder) -> None:
    intent = parse("bring my mug", "Alex", known, owners, encoder=encoder)
    assert intent.ambiguous and intent.match is None
    assert {m.object_id for m in intent.candidates} == {"alex-coffee-mug", "alex-travel-mug"}


def test_unrelated_phrase_matches_nothing(known, owners, encoder) -> None:
    intent = parse("bring me my umbrella", "Alex", known, owners, encoder=encoder)
    assert intent.kind is IntentKind.FETCH and intent.object_phrase == "umbrella"
    assert intent.match is None and intent.other_owner_match is None and not intent.candidates


def test_a_modifier_is_not_the_object(known, owners, encoder) -> None:
    """ "my glasses" is not Sam's glasses case, "my coffee" is not the coffee mug."""
    assert parse("get my glasses", "Sam", known, owners, encoder=encoder).match is None
    assert parse("get my coffee", "Alex", known, owners, encoder=encoder).match is None


# --- robustness ------------------------------------------------------------------------------

JUNK: list[Any] = [
    "",
    " \t\n ",
    "\x00" * 50,
    "a" * 5000,
    "get my wallet " * 1000,
    bytes(range(256)).decode("latin-1"),
    bytes(range(256)),
    "\ud800\udfff",
    "🙂" * 300,
    "<script>alert(1)</script>",
    "'; DROP TABLE objects; --",
    "%s %d {0} {name}",
    "\u202eteg ym tellaw",
    "(((((((((((((((((((",
    "my " * 150,
    "the the the the the",
    "'s's's's",
    None,
    12345,
]


@pytest.mark.parametrize("text", JUNK, ids=range(len(JUNK)))
def test_junk_never_raises(text, known, owners) -> None:
    intent = parse(text, "Alex", known, owners, encoder=FakeEncoder())
    assert isinstance(intent, Intent)
    assert len(intent.text) <= IntentConfig().max_chars


def test_five_thousand_characters_are_invalid_and_cheap(known, owners) -> None:
    fake = FakeEncoder()
    intent = parse("where is my wallet " * 263, "Alex", known, owners, encoder=fake)
    assert intent.kind is IntentKind.INVALID and intent.reason == "too long"
    assert fake.calls == []


def test_binary_is_invalid(known, owners) -> None:
    intent = parse(bytes(range(256)).decode("latin-1"), "Alex", known, owners, FakeEncoder())
    assert intent.kind is IntentKind.INVALID and intent.reason


def test_control_characters_are_stripped(known, owners) -> None:
    intent = parse("\x1b[1mget\x00 my\x07 wal\u200blet\x1b[0m", "Alex", known, owners)
    assert intent.text == "get my wallet"
    assert intent.kind is IntentKind.FETCH and _id(intent.match) == "alex-wallet"


def test_original_text_keeps_its_case(known, owners) -> None:
    intent = parse("Where is my Wallet?", "Alex", known, owners, encoder=FakeEncoder())
    assert intent.text == "Where is my Wallet?"
    assert intent.object_phrase == "wallet"


# --- the encoder seam ------------------------------------------------------------------------


def test_rules_need_no_encoder(known, owners) -> None:
    fake = FakeEncoder()
    for text in ("get my wallet", "this is my sleeping pills", "stop", "where is my walet"):
        assert parse(text, "Alex", known, owners, encoder=fake).kind is not IntentKind.UNKNOWN
    assert fake.calls == []


def test_fallback_uses_the_injected_encoder(known, owners) -> None:
    fake = FakeEncoder()
    intent = parse("the weather is lovely in spring", "Alex", known, owners, encoder=fake)
    assert fake.calls, "the semantic fallback did not consult the injected encoder"
    assert intent.source == "semantic"


def test_intent_is_frozen_and_validated() -> None:
    intent = Intent(IntentKind.YES, "yes")
    with pytest.raises(AttributeError):
        intent.kind = IntentKind.NO  # type: ignore[misc]
    with pytest.raises(ValueError, match="question"):
        Intent(IntentKind.INSPECT, "where is it")
    with pytest.raises(ValueError, match="reason"):
        Intent(IntentKind.INVALID, "")


def test_import_loads_no_torch() -> None:
    code = (
        "import json, sys\nimport agent.intents\n"
        "agent.intents.parse('get my wallet', 'Alex', [], encoder=None)\n"
        "print(json.dumps([m for m in ('torch', 'transformers') if m in sys.modules]))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []
