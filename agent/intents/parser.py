"""parse(): one utterance -> one `Intent`. Pure; the only side effect is loading the encoder."""

from __future__ import annotations

import logging
import re
from collections.abc import Sequence

from agent.intents import lexicon
from agent.intents.clean import clean
from agent.intents.config import DEFAULT_CONFIG, IntentConfig
from agent.intents.draft import Context, Draft
from agent.intents.matching import Resolution, resolve, words_of
from agent.intents.normalise import normalise
from agent.intents.owners import People, mentions_speaker, split_owner
from agent.intents.rules import match_rules
from agent.intents.semantic import semantic_draft
from agent.intents.types import (
    Intent,
    IntentKind,
    KnownObject,
    ObjectMatch,
    Question,
    TextEncoder,
)

log = logging.getLogger(__name__)

# Kinds whose object phrase is resolved against the known objects.
_MATCHED = {
    IntentKind.TEACH,
    IntentKind.INSPECT,
    IntentKind.FETCH,
    IntentKind.FORGET,
    IntentKind.RENAME,
    IntentKind.CORRECT,
}
_AND = re.compile(r" (?:and|&|plus|as well as) ")
_TRAILING = re.compile(
    r"(?: (?:please|now|again|for me|to me|here|there|right now|too|as well|real quick|ok|okay))+$"
)


class _LazyEncoder:
    """The encoder given, else the shared MiniLM, loaded on first need (or None if it can't)."""

    def __init__(self, encoder: TextEncoder | None) -> None:
        self._encoder = encoder
        self._tried = encoder is not None

    def __call__(self) -> TextEncoder | None:
        if not self._tried:
            self._tried = True
            try:
                from skills.text import shared_text_encoder

                self._encoder = shared_text_encoder()
            except (ImportError, OSError) as exc:  # no model package: rules only
                log.warning("intent parsing without the sentence encoder: %s", exc)
        return self._encoder


def _protected(known: Sequence[KnownObject], people: People) -> frozenset[str]:
    words = {w for o in known for t in o.texts() for w in words_of(t)}
    return lexicon.PROTECTED | words | {p.lower() for p in people.owners}


def _object_phrase(raw: str) -> str | None:
    phrase = re.sub(r"^(?:the|a|an|some|own) ", "", raw.strip(" ,'\""))
    phrase = _TRAILING.sub("", phrase).strip(" ,")
    if not phrase or phrase in lexicon.DEICTIC:
        return None
    return phrase


def parse(
    text: str,
    speaker: str,
    known: Sequence[KnownObject] = (),
    owners: Sequence[str] = (),
    encoder: TextEncoder | None = None,
    config: IntentConfig = DEFAULT_CONFIG,
) -> Intent:
    """Parse one utterance of `speaker`, resolving objects against `known`.

    `owners` are the people the memory knows (the owners of `known` count anyway); `encoder`
    embeds text for the semantic steps (default: skills.text's shared MiniLM, loaded lazily).
    Never raises on any input: junk becomes an `invalid` intent with a reason.
    """
    cleaned = clean(text, config)
    if cleaned.reason is not None:
        return Intent(IntentKind.INVALID, cleaned.text, source="check", reason=cleaned.reason)
    known = tuple(known)
    people = People.of(str(speaker), [*owners, *(o.owner for o in known)])
    lazy = _LazyEncoder(encoder)
    s = normalise(cleaned.text, _protected(known, people), config)
    ctx = Context(people, cleaned.text, known, config)
    draft = match_rules(s, ctx) if s else None
    if draft is None:
        draft = semantic_draft(s or cleaned.text.lower(), lazy(), ctx)
    return _finish(draft, cleaned.text, ctx, lazy)


def _resolve(
    phrase: str, owner: str | None, kind: IntentKind, ctx: Context, lazy: _LazyEncoder
) -> Resolution:
    """`resolve` the phrase; "my wallet and my keys" gives both as candidates, matching none.

    ("my wallet and be quick" names one object: the whole phrase decides.)
    """
    strict = kind is IntentKind.TEACH
    whole = resolve(phrase, owner, ctx.people.speaker, ctx.known, lazy, ctx.config, strict=strict)
    parts = [p for p in _AND.split(phrase) if p.strip()]
    if len(parts) < 2 or (whole.match is not None and whole.match.score == 1.0):
        return whole
    found: list[ObjectMatch] = []
    for part in parts:
        p_owner, rest = split_owner(part, ctx.people)
        r = resolve(rest, p_owner or owner, ctx.people.speaker, ctx.known, lazy, ctx.config)
        if r.match is not None:
            found.append(r.match)
    return Resolution(candidates=tuple(found)) if len(found) >= 2 else whole


def _finish(draft: Draft, text: str, ctx: Context, lazy: _LazyEncoder) -> Intent:
    people = ctx.people
    owner, phrase = draft.owner, None
    if draft.obj:
        said_owner, rest = split_owner(draft.obj, people)
        owner = owner or said_owner
        phrase = _object_phrase(rest)
        if owner is None and phrase and mentions_speaker(phrase):
            owner = people.speaker  # "the pills I take at night"
    kind, question = draft.kind, draft.question
    if kind is IntentKind.LIST:
        phrase = None
    gi = draft.general_indicator
    if kind is IntentKind.TEACH:
        owner = owner or people.speaker
        gi = gi or lexicon.IN_FRONT
    if question is Question.WHICH_IS_MINE and owner is None and phrase is None:
        owner = people.speaker
    resolution = Resolution()
    if phrase and kind in _MATCHED:
        resolution = _resolve(phrase, owner, kind, ctx, lazy)
    return Intent(
        kind=kind,
        text=text,
        confidence=round(draft.confidence, 4),
        source=draft.source,
        question=question,
        object_phrase=phrase,
        owner=owner,
        general_indicator=gi,
        new_name=draft.new_name,
        speaker=draft.speaker,
        match=resolution.match,
        candidates=resolution.candidates,
        other_owner_match=resolution.other_owner_match,
        reason=draft.reason,
    )
