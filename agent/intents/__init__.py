"""Utterance -> typed `Intent`: rules for the clear forms, a sentence-encoder fallback.

    from agent.intents import KnownObject, parse
    known = [KnownObject(1, "Alex", "sleeping pills", ("pills I take at night",))]
    parse("bring me the pills I take at night", speaker="Alex", known=known)
    # Intent(kind=fetch, object_phrase="pills i take at night", owner="Alex",
    #        match=ObjectMatch(1, "Alex", "sleeping pills", 1.0, how=paraphrase), ...)

Importing this package loads no torch: the encoder (skills.text) is imported on first use.
"""

from agent.intents.config import DEFAULT_CONFIG, IntentConfig
from agent.intents.parser import parse
from agent.intents.types import (
    Intent,
    IntentKind,
    KnownObject,
    MatchHow,
    ObjectId,
    ObjectMatch,
    Question,
    TextEncoder,
)

__all__ = [
    "DEFAULT_CONFIG",
    "Intent",
    "IntentConfig",
    "IntentKind",
    "KnownObject",
    "MatchHow",
    "ObjectId",
    "ObjectMatch",
    "Question",
    "TextEncoder",
    "parse",
]
