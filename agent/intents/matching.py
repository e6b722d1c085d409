"""Object phrase -> the known personal object it names: by name, paraphrase, typo or meaning.

Only the resolved owner's objects can match; another owner's object that fits is reported
separately (`other_owner_match`), so "my vitamins" from Alex never becomes Sam's vitamins.
Without an owner ("get the wallet") the speaker's objects come first, then everyone's.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from agent.intents.config import IntentConfig
from agent.intents.lexicon import word_set
from agent.intents.normalise import edits, english_words, fold
from agent.intents.types import KnownObject, MatchHow, ObjectMatch, TextEncoder

_DROP = frozenset({"the", "a", "an", "some", "my", "own", "your", "his", "her", "their", "our"})
# Words that describe how an object looks or lies, not which one it is: "my blue mug" may be
# the coffee mug ("blue" is a general indicator), "my lucky mug" may not.
DESCRIPTORS = word_set(
    """
    red blue green yellow white black brown grey gray pink purple orange silver gold dark light
    big small large little tiny tall short long old new left right front back middle other near
    far round square plastic metal wooden
    """
)


def _stem(word: str) -> str:
    """Plural to singular, roughly ("keys" -> "key", "glasses" -> "glass", "boxes" -> "box")."""
    if len(word) <= 3 or word.endswith("ss"):
        return word
    if word.endswith("ies"):
        return word[:-3] + "y"
    if re.search(r"(?:ss|x|ch|sh)es$", word):
        return word[:-2]
    return word[:-1] if word.endswith("s") else word


def words_of(text: str) -> tuple[str, ...]:
    """Comparable words: folded, articles and possessive determiners dropped."""
    words = [w for w in fold(text).replace(",", " ").split() if w not in _DROP]
    return tuple(w for w in words if not w.endswith("'s") or len(w) <= 2)


def _key(words: tuple[str, ...]) -> tuple[str, ...]:
    return tuple(_stem(w) for w in words)


def _ratio(a: str, b: str) -> float:
    return difflib.SequenceMatcher(None, a, b).ratio()


def _typo_of(a: str, b: str, config: IntentConfig) -> bool:
    """Word `a` is `b` mistyped: close by difflib, or one edit off and not a real word."""
    if _ratio(a, b) >= config.fuzzy_word_ratio:
        return True
    return len(a) >= 4 and edits(a, b) <= 1 and a not in english_words()


def _lexical_one(
    phrase: tuple[str, ...], text: str, config: IntentConfig
) -> tuple[float, str] | None:
    """(score, "exact" | "partial" | "fuzzy" | "fuzzy-partial") for one text, or None."""
    words = words_of(text)
    if not words or not phrase:
        return None
    pk, tk = _key(phrase), _key(words)
    if pk == tk:
        return 1.0, "exact"
    if len(tk) <= 3 and len(pk) <= 3 and pk[-1] == tk[-1]:
        pm, tm = set(pk[:-1]) - DESCRIPTORS, set(tk[:-1])
        if pm <= tm or tm <= pm:  # "keys" ~ "house keys", "my blue coffee mug" ~ "coffee mug"
            return config.partial_score, "partial"
    r = _ratio("".join(phrase), "".join(words))  # spaces out: "housekeys" is "house keys"
    if (r >= config.fuzzy_min_ratio or len(phrase) == len(words)) and (
        all(_typo_of(a, b, config) for a, b in zip(phrase, words, strict=True))
        if len(phrase) == len(words)
        else r >= config.fuzzy_joined_ratio
    ):  # a typo in each word, never another word ("coffee cup" is not "coffee mug")
        return min(r, 0.99) * config.partial_score, "fuzzy"
    if (
        len(tk) <= 3
        and len(pk) <= 3
        and _typo_of(phrase[-1], words[-1], config)
        and all(any(_typo_of(a, b, config) for b in words[:-1]) for a in phrase[:-1])
    ):  # "sleeping pils", "my mugg", "keyz"
        return _ratio(phrase[-1], words[-1]) * config.partial_score * 0.95, "fuzzy-partial"
    return None


def lexical_match(
    phrase: str, obj: KnownObject, config: IntentConfig, *, strict: bool = False
) -> ObjectMatch | None:
    """The best name / paraphrase / typo match of `phrase` with `obj`, or None.

    `strict`: whole names only (exact or a typo of one), no head-noun matches.
    """
    words = words_of(phrase)
    best: ObjectMatch | None = None
    for i, text in enumerate(obj.texts()):
        hit = _lexical_one(words, text, config)
        if hit is None:
            continue
        score, tag = hit
        if strict and tag not in ("exact", "fuzzy"):
            continue
        exact = tag in ("exact", "partial")
        how = (MatchHow.NAME if i == 0 else MatchHow.PARAPHRASE) if exact else MatchHow.FUZZY
        if best is None or score > best.score:
            best = ObjectMatch(obj.id, obj.owner, obj.name, round(score, 4), how, text)
    return best


@dataclass(frozen=True)
class Resolution:
    match: ObjectMatch | None = None
    candidates: tuple[ObjectMatch, ...] = ()
    other_owner_match: ObjectMatch | None = None


def _decide(ranked: list[ObjectMatch], margin: float) -> Resolution:
    close = tuple(m for m in ranked if m.score >= ranked[0].score - margin)
    return Resolution(match=close[0] if len(close) == 1 else None, candidates=close)


def names_a_part(phrase: tuple[str, ...], text: str) -> bool:
    """ "glasses" vs "glasses case", "coffee" vs "coffee mug": the phrase only repeats a modifier.

    The encoder scores these high (shared words) though they name different things.
    """
    words = _key(words_of(text))
    return bool(words) and set(_key(phrase)) <= set(words) and words[-1] not in _key(phrase)


def sibling_modifiers(phrase: tuple[str, ...], text: str) -> tuple[str, str] | None:
    """ "lucky mug" vs "coffee mug" -> ("lucky", "coffee"): the same head, other modifiers.

    Such a pair is the same kind of thing with another name unless the modifiers themselves
    mean the same ("spectacles case" / "glasses case"); the caller asks the encoder.
    """
    pk, tk = _key(phrase), _key(words_of(text))
    if not pk or not tk or pk[-1] != tk[-1]:
        return None
    pm, tm = set(pk[:-1]) - DESCRIPTORS, set(tk[:-1])
    if not pm or not tm or pm <= tm or tm <= pm:
        return None
    return " ".join(w for w in phrase[:-1] if _stem(w) in pm), " ".join(
        w for w in words_of(text)[:-1] if _stem(w) in tm
    )


def _semantic(
    phrase: str, objects: Sequence[KnownObject], encoder: TextEncoder, config: IntentConfig
) -> list[ObjectMatch]:
    texts = [t for o in objects for t in o.texts()]
    words = words_of(phrase)
    siblings = [sibling_modifiers(words, t) for t in texts]
    extra = sorted({m for pair in siblings if pair for m in pair})
    query = " ".join(words) or phrase
    vectors = np.asarray(encoder.embed([query, *texts, *extra]), dtype=np.float32)
    sims = vectors[1 : 1 + len(texts)] @ vectors[0]
    modifier = dict(zip(extra, vectors[1 + len(texts) :], strict=True))
    for k, text in enumerate(texts):
        pair = siblings[k]
        if names_a_part(words, text) or (
            pair and float(modifier[pair[0]] @ modifier[pair[1]]) < config.synonym_min
        ):
            sims[k] = 0.0
    out: list[ObjectMatch] = []
    i = 0
    for obj in objects:
        n = len(obj.texts())
        j = int(np.argmax(sims[i : i + n]))
        score = float(np.clip(sims[i + j], 0.0, 1.0))
        if score >= config.semantic_min:
            how, text = MatchHow.SEMANTIC, obj.texts()[j]
            out.append(ObjectMatch(obj.id, obj.owner, obj.name, round(score, 4), how, text))
        i += n
    return sorted(out, key=lambda m: -m.score)


def resolve(
    phrase: str,
    owner: str | None,
    speaker: str,
    known: Sequence[KnownObject],
    encoder: Callable[[], TextEncoder | None],
    config: IntentConfig,
    *,
    strict: bool = False,
) -> Resolution:
    """Which known object `phrase` names (see the module docstring).

    `strict` (teaching a name): only the same name or a typo of it, never by meaning.
    """
    if not words_of(phrase) or not known:
        return Resolution()
    mine = (owner or speaker).lower()
    own = [o for o in known if o.owner.lower() == mine]
    others = [o for o in known if o.owner.lower() != mine]

    def lexical(pool: list[KnownObject]) -> list[ObjectMatch]:
        hits = (lexical_match(phrase, o, config, strict=strict) for o in pool)
        return sorted((h for h in hits if h is not None), key=lambda m: -m.score)

    own_hits, other_hits = lexical(own), lexical(others)
    margin = config.tie_margin
    if not own_hits and not other_hits and not strict:
        enc = encoder()
        if enc is None:
            return Resolution()
        ranked = _semantic(phrase, [*own, *others], enc, config)
        own_hits = [m for m in ranked if m.owner.lower() == mine]
        other_hits = [m for m in ranked if m.owner.lower() != mine]
        margin = config.semantic_margin
    if own_hits:
        return _decide(own_hits, margin)
    if not other_hits:
        return Resolution()
    if owner is None:  # nobody named: anyone's object will do
        return _decide(other_hits, margin)
    return Resolution(other_owner_match=other_hits[0])
