"""The fallback for casual phrasing: the nearest intent prototypes under the sentence encoder.

Slots are then filled without a grammar: a possessive phrase ("my keys") or the words that
name a known object, and a known owner's name for `identify`.
"""

from __future__ import annotations

import re

import numpy as np

from agent.intents.draft import Context, Draft
from agent.intents.lexicon import word_set
from agent.intents.matching import lexical_match
from agent.intents.owners import split_owner
from agent.intents.prototypes import PROTOTYPES
from agent.intents.types import IntentKind, Question, TextEncoder

_LABELS = tuple(label for label, texts in PROTOTYPES.items() for _ in texts)
_TEXTS = tuple(text for texts in PROTOTYPES.values() for text in texts)
_ROWS = {label: np.flatnonzero(np.array(_LABELS) == label) for label in PROTOTYPES}
_BOUNDARY = word_set(
    """
    is are was were be been please now here there for to from on in at with and or so because
    if when where back over right again anymore real quick today which who went gone go lying
    sitting could would can will do does did has have had around somewhere anywhere already
    yet too up down off out by , they them it that
    """
)
_TEACH_CUES = word_set(
    """
    this these that here here's learn remember memorise teach call name meet show look
    """
)
_POSSESSIVE_AT = re.compile(r"(?:^| )(?P<det>my|[a-z][a-z-]*'s|[a-z][a-z-]*s')(?= )")


def classify(s: str, encoder: TextEncoder, ctx: Context) -> tuple[str, float]:
    """(label, score): the best label by the mean cosine of its `intent_top_k` nearest."""
    vectors = np.asarray(encoder.embed([s, *_TEXTS]), dtype=np.float32)
    sims = vectors[1:] @ vectors[0]
    k = ctx.config.intent_top_k
    scores: dict[str, float] = {}
    for label in PROTOTYPES:
        scores[label] = float(np.sort(sims[_ROWS[label]])[::-1][:k].mean())
    ranked = sorted(scores.items(), key=lambda kv: -kv[1])
    (label, best), (_, second) = ranked[0], ranked[1]
    if best < ctx.config.intent_min or best - second < ctx.config.intent_margin:
        return "unknown", best
    return label, best


def spot_object(s: str, ctx: Context) -> str | None:
    """The object phrase of an utterance the grammar did not parse."""
    for m in _POSSESSIVE_AT.finditer(s):
        owner, _ = split_owner(s[m.start("det") :], ctx.people)
        if owner is None:
            continue
        words: list[str] = []
        for w in s[m.end("det") :].split():
            if w in _BOUNDARY:
                break
            words.append(w)
        if words:
            return f"{m.group('det')} {' '.join(words)}"
    tokens = s.replace(" , ", " ").split()
    best: tuple[float, str] | None = None
    for n in range(min(4, len(tokens)), 0, -1):
        for i in range(len(tokens) - n + 1):
            gram = " ".join(tokens[i : i + n])
            for obj in ctx.known:
                hit = lexical_match(gram, obj, ctx.config)
                if hit is not None and (best is None or hit.score > best[0]):
                    best = (hit.score, gram)
    return best[1] if best else None


def semantic_draft(s: str, encoder: TextEncoder | None, ctx: Context) -> Draft:
    if encoder is None:
        return Draft(IntentKind.UNKNOWN, confidence=0.0, source="none", reason="not understood")
    label, score = classify(s, encoder, ctx)
    confidence = float(np.clip(score, 0.0, 1.0))
    if label == "unknown":
        return Draft(
            IntentKind.UNKNOWN, confidence=confidence, source="semantic", reason="not understood"
        )
    kind, _, question = label.partition(":")
    if kind == IntentKind.TEACH and not _TEACH_CUES & set(s.split()):
        # teaching writes memory: a statement ("the mug is on the table") is not enough
        return Draft(
            IntentKind.UNKNOWN, confidence=confidence, source="semantic", reason="not understood"
        )
    if kind == IntentKind.IDENTIFY:
        said = set(s.split())
        name = next((o for o in ctx.people.owners if o.lower() in said), None)
        if name is None:
            return Draft(
                IntentKind.UNKNOWN,
                confidence=confidence,
                source="semantic",
                reason="who is speaking?",
            )
        return Draft(IntentKind.IDENTIFY, speaker=name, confidence=confidence, source="semantic")
    obj = spot_object(s, ctx)
    if kind == IntentKind.LIST and obj is None and {"mine", "my", "me"} & set(s.split()):
        obj = "mine"  # "what stuff of mine have you learned"
    return Draft(
        IntentKind(kind),
        question=Question(question) if question else None,
        obj=obj,
        confidence=confidence,
        source="semantic",
    )
