"""Clean utterance -> the lower-case form the grammar reads.

Apostrophes and dashes unified, sentence punctuation turned into clause commas, casual
spellings expanded, typos of key words corrected ("brng" -> "bring"), politeness dropped
("could you please grab ..." -> "grab ...").
"""

from __future__ import annotations

import functools
import logging
import re
from collections.abc import Iterable

from agent.intents import lexicon
from agent.intents.config import IntentConfig

log = logging.getLogger(__name__)

_APOSTROPHES = str.maketrans({"’": "'", "‘": "'", "`": "'", "´": "'", "ʼ": "'", "′": "'"})
_CLAUSE_BREAK = re.compile(r"\s+[-–—]+\s+|[–—]+|\.\.+|[.!?;:]+(?=\s|$)|[!?;:]+")
_NOT_WORD = re.compile(r"[^\w\s',-]+")
_COMMA = re.compile(r"\s*,[\s,]*")


def fold(text: str) -> str:
    """Lower case, one kind of apostrophe, clause breaks as ', ', no other punctuation."""
    s = text.lower().translate(_APOSTROPHES)
    s = _CLAUSE_BREAK.sub(" , ", s)
    s = _NOT_WORD.sub(" ", s)
    s = re.sub(r"(?<![a-z])'|'(?![a-z])", " ", s)  # quotes, not apostrophes: 'coffee mug'
    s = re.sub(r"(?<=\s)-+|-+(?=\s)|^-+|-+$", " ", s)
    s = _COMMA.sub(" , ", f" {s} ")
    return " ".join(s.split()).strip(" ,")


def edits(a: str, b: str) -> int:
    """Optimal-string-alignment distance (Levenshtein plus adjacent transpositions)."""
    prev2: list[int] = []
    prev = list(range(len(b) + 1))
    for i in range(1, len(a) + 1):
        cur = [i] + [0] * len(b)
        for j in range(1, len(b) + 1):
            cost = a[i - 1] != b[j - 1]
            cur[j] = min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost)
            if i > 1 and j > 1 and a[i - 1] == b[j - 2] and a[i - 2] == b[j - 1]:
                cur[j] = min(cur[j], prev2[j - 2] + 1)
        prev2, prev = prev, cur
    return prev[-1]


@functools.cache
def english_words() -> frozenset[str]:
    """Whole words of the sentence model's vocabulary (30k): real words are never 'typos'.

    Read once, lazily, from the model package's vocab.txt; empty (only the built-in
    PROTECTED list then guards real words) where that package is missing.
    """
    try:
        from skills.text import model_dir

        lines = (model_dir() / "vocab.txt").read_text(encoding="utf-8").split()
    except (ImportError, OSError) as exc:
        log.warning("no vocabulary for typo correction (%s); using the built-in list", exc)
        return frozenset()
    return frozenset(w for w in lines if w.isalpha() and w.isascii())


def correct_word(word: str, protected: frozenset[str], config: IntentConfig) -> str:
    """The key word `word` is a typo of, or `word` itself.

    Real words (`english_words`, PROTECTED, the known names) are left alone. Others of at
    least `typo_min_len` letters may become a key word with the same first letter (or the
    first two swapped: "gte"): three-letter words only by a swap or a missing letter
    ("wht" -> "what"), longer ones by one edit, from `typo_two_edits_len` letters by two.
    """
    if len(word) < config.typo_min_len or not word.isalpha() or word in protected:
        return word
    if word in english_words():
        return word
    allowed = 2 if len(word) >= config.typo_two_edits_len else 1
    best, best_d = word, allowed + 1
    for key in lexicon.KEYWORDS:
        if abs(len(key) - len(word)) > allowed:
            continue
        if key[0] != word[0] and not (len(word) > 1 and key[:2] == word[1::-1]):
            continue
        if len(word) == 3 and len(key) == 3 and sorted(key) != sorted(word):
            continue  # three letters: a swap only ("gte"), never a substitution ("set")
        d = edits(word, key)
        if d < best_d:
            best, best_d = key, d
    return best if best_d <= allowed else word


def _strip_phrases(s: str, phrases: Iterable[str], *, leading: bool) -> str:
    changed = True
    while changed and s:
        changed = False
        for p in phrases:
            if leading and (s == p or s.startswith(p + " ")):
                rest = s[len(p) :].lstrip(" ,")
                if rest:
                    s, changed = rest, True
                    break
            if not leading and (s.endswith(" " + p) or s.endswith("," + p)):
                rest = s[: -len(p)].rstrip(" ,")
                if rest:
                    s, changed = rest, True
                    break
    return s


def _strip_polite(s: str) -> str:
    for _ in range(4):
        for p in lexicon.POLITE_PREFIXES:
            if s.startswith(p + " "):
                rest = s[len(p) + 1 :].lstrip(" ,")
                rest = _strip_phrases(rest, ("please", "just", "quickly"), leading=True)
                if rest.split(" ", 1)[0] in lexicon.ACTION_VERBS:
                    s = rest
                    break
        else:
            return s
    return s


def normalise(text: str, protected: frozenset[str], config: IntentConfig) -> str:
    """The grammar's view of an utterance (see the module docstring)."""
    words: list[str] = []
    for w in fold(text).split():
        w = lexicon.SLANG.get(w, w)
        words.extend(correct_word(x, protected, config) for x in w.split())
    kept = [w for w in words if w not in lexicon.FILLER_WORDS] or words
    s = " ".join(kept)
    s = re.sub(r"(?:\s*,\s*)+", " , ", s).strip(" ,")
    s = _strip_phrases(s, lexicon.LEADING_FILLERS, leading=True)
    s = _strip_phrases(s, lexicon.TRAILING_FILLERS, leading=False)
    return _strip_polite(s)
