"""What a rule or the semantic fallback hands to the parser before slots are resolved."""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from agent.intents.config import IntentConfig
from agent.intents.owners import People
from agent.intents.types import IntentKind, KnownObject, Question, Source


@dataclass(frozen=True)
class Draft:
    kind: IntentKind
    question: Question | None = None
    obj: str | None = None  # the object phrase as said, possessive included ("my wallet")
    owner: str | None = None  # an owner named outside the phrase ("which one is Sam's?")
    general_indicator: str | None = None
    new_name: str | None = None
    speaker: str | None = None
    confidence: float = 1.0
    source: Source = "rule"
    reason: str | None = None


@dataclass(frozen=True)
class Context:
    """What rules may consult besides the normalised utterance."""

    people: People
    original: str  # the cleaned utterance in the person's casing
    known: Sequence[KnownObject]
    config: IntentConfig

    def capitalised(self, word: str) -> bool:
        """Whether `word` was written with a capital letter ("I'm Tom")."""
        m = re.search(rf"(?<![\w']){re.escape(word)}(?![\w])", self.original, re.IGNORECASE)
        return m is not None and m.group(0)[:1].isupper()


def phrases_regex(phrases: Iterable[str]) -> re.Pattern[str]:
    """One or more of `phrases`, separated by spaces or commas, and nothing else."""
    alt = "|".join(re.escape(p) for p in sorted(set(phrases), key=len, reverse=True))
    return re.compile(rf"^(?:{alt})(?:(?: ,)? (?:{alt}))*$")


def first_match(patterns: Sequence[re.Pattern[str]], s: str) -> re.Match[str] | None:
    for p in patterns:
        m = p.match(s)
        if m:
            return m
    return None


def compile_all(*patterns: str) -> tuple[re.Pattern[str], ...]:
    return tuple(re.compile(p) for p in patterns)


# Fragments shared by the rules.
DET = (
    r"(?:this one|that one|these ones|this thing|that thing|this object|this item|this here"
    r"|these here|that there|this|that|these|those|it)"
)
BE = r"(?:'s|'re| is| are| was| were)"
