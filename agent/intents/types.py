"""The value objects of intent parsing: what the agent passes in and what it gets back."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Literal, Protocol

import numpy as np

ObjectId = int | str
Source = Literal["rule", "semantic", "check", "none"]  # check: rejected input; none: no encoder


class IntentKind(StrEnum):
    TEACH = "teach"  # "this is my sleeping pills"
    INSPECT = "inspect"  # "where is my wallet?" (see `Question`)
    FETCH = "fetch"  # "bring me the pills I take at night"
    LIST = "list"  # "what do you know?"
    FORGET = "forget"  # "forget my wallet"
    RENAME = "rename"  # "rename my mug to coffee mug"
    CORRECT = "correct"  # "no, that's not my wallet — it's the other one"
    CANCEL = "cancel"  # "never mind": drop the current request or question
    STOP = "stop"  # "stop!": halt the arm now (and drop the request)
    YES = "yes"
    NO = "no"
    HELP = "help"
    IDENTIFY = "identify"  # "this is Anna speaking": the speaker changes
    INVALID = "invalid"  # empty, too long, binary junk: `reason` says which
    UNKNOWN = "unknown"  # well-formed but not understood


class Question(StrEnum):
    """What an `inspect` intent asks."""

    WHERE = "where"  # "where is my wallet?"
    SEE = "see"  # "do you see my keys?"
    WHAT_IS_THIS = "what_is_this"  # "what is this?", "is this my wallet?"
    WHICH_IS_MINE = "which_is_mine"  # "which one is mine?"
    WHAT_DO_YOU_KNOW = "what_do_you_know"  # "what do you know about my glasses?"


class MatchHow(StrEnum):
    """How a phrase was resolved to a known object, from strictest to loosest."""

    NAME = "name"  # the object's name (or its head noun: "my keys" -> "house keys")
    PARAPHRASE = "paraphrase"  # one of the object's stored paraphrases
    FUZZY = "fuzzy"  # a typo of the name or a paraphrase ("walet")
    SEMANTIC = "semantic"  # sentence-encoder cosine ("the medicine that helps me sleep")


class TextEncoder(Protocol):
    """The seam to the sentence encoder (skills.text.TextEncoder is the real one)."""

    def embed(self, texts: Sequence[str]) -> np.ndarray:
        """(N, D) float32, unit rows."""
        ...


@dataclass(frozen=True)
class KnownObject:
    """A personal object the memory knows: its owner, its name and other ways to say it."""

    id: ObjectId
    owner: str
    name: str
    paraphrases: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not str(self.owner).strip():
            raise ValueError(f"KnownObject {self.id!r}: owner is empty")
        if not str(self.name).strip():
            raise ValueError(f"KnownObject {self.id!r}: name is empty")
        object.__setattr__(self, "paraphrases", tuple(self.paraphrases))

    def texts(self) -> tuple[str, ...]:
        """The name first, then the paraphrases."""
        return (self.name, *self.paraphrases)


@dataclass(frozen=True)
class ObjectMatch:
    """A known object an object phrase refers to, with the score [0, 1] and how it was found."""

    object_id: ObjectId
    owner: str
    name: str
    score: float
    how: MatchHow
    matched_text: str  # the name or paraphrase that matched

    def __post_init__(self) -> None:
        if not 0.0 <= self.score <= 1.0:
            raise ValueError(f"ObjectMatch score must be in [0, 1], got {self.score}")
        object.__setattr__(self, "how", MatchHow(self.how))


_QUESTION_KINDS = {IntentKind.INSPECT}
_NEW_NAME_KINDS = {IntentKind.RENAME}
_REASON_KINDS = {IntentKind.INVALID, IntentKind.UNKNOWN}


@dataclass(frozen=True)
class Intent:
    """One parsed utterance.

    `text` is the utterance after cleaning (NFKC, control characters removed), in the person's
    own casing. Slots are lower case except person names (`owner`, `speaker`), which take the
    spelling of the known owner they matched, else title case.

    * `owner`: the person the utterance names or implies ("my" -> the speaker, "Anna's" ->
      "Anna"); None when it names nobody ("get the wallet").
    * `match`: the known object of `owner` (or, without an owner, preferably the speaker's)
      that `object_phrase` refers to; None when nothing matches or several match equally well,
      in which case `candidates` holds the close alternatives (best first); a phrase naming
      several objects ("my wallet and my keys") lists each one found there, matching none.
    * `other_owner_match`: set when `owner` has no such object but someone else has one
      ("my vitamins" said by Alex while only Sam has vitamins).
    """

    kind: IntentKind
    text: str
    confidence: float = 1.0
    source: Source = "rule"
    question: Question | None = None
    object_phrase: str | None = None
    owner: str | None = None
    general_indicator: str | None = None
    new_name: str | None = None
    speaker: str | None = None  # identify: who is speaking now
    match: ObjectMatch | None = None
    candidates: tuple[ObjectMatch, ...] = ()
    other_owner_match: ObjectMatch | None = None
    reason: str | None = None  # invalid / unknown: why

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", IntentKind(self.kind))
        if self.question is not None:
            object.__setattr__(self, "question", Question(self.question))
        if self.kind in _QUESTION_KINDS and self.question is None:
            raise ValueError("an inspect intent needs a question")
        if self.kind not in _QUESTION_KINDS and self.question is not None:
            raise ValueError(f"a {self.kind} intent takes no question")
        if self.new_name is not None and self.kind not in _NEW_NAME_KINDS:
            raise ValueError(f"a {self.kind} intent takes no new_name")
        if self.kind is IntentKind.INVALID and not self.reason:
            raise ValueError("an invalid intent needs a reason")
        if self.reason is not None and self.kind not in _REASON_KINDS:
            raise ValueError(f"a {self.kind} intent takes no reason")
        if not 0.0 <= self.confidence <= 1.0:
            raise ValueError(f"confidence must be in [0, 1], got {self.confidence}")
        object.__setattr__(self, "candidates", tuple(self.candidates))

    @property
    def ambiguous(self) -> bool:
        """Several known objects fit the phrase and none clearly best: ask which one."""
        return self.match is None and len(self.candidates) >= 2
