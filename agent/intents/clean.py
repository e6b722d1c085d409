"""From raw input to a clean utterance, or the reason it is not one.

Never raises: whatever comes in (bytes, None, a megabyte of binary) leaves as either a cleaned
string or a reason for an `invalid` intent.
"""

from __future__ import annotations

import re
import unicodedata
from dataclasses import dataclass

from agent.intents.config import IntentConfig

_ANSI = re.compile(r"\x1b\[[0-?]*[ -/]*[@-~]|\x1b[@-_]")  # terminal escape sequences
_SPACE_LIKE = {"\t", "\n", "\r", "\v", "\f", "\x85", "\u2028", "\u2029"}
_JUNK_CATEGORIES = {"Cc", "Cs", "Co", "Cn"}  # control, surrogate, private use, unassigned
_KEYBOARD_ROWS = ("qwertyuiop", "asdfghjkl", "zxcvbnm", "1234567890")
_VOWELS = set("aeiouy")


@dataclass(frozen=True)
class Cleaned:
    text: str  # NFKC, controls removed, whitespace collapsed; the person's casing
    reason: str | None  # set when the input is `invalid`


def clean(raw: object, config: IntentConfig) -> Cleaned:
    if isinstance(raw, bytes | bytearray):
        raw = bytes(raw).decode("utf-8", errors="replace")
    if not isinstance(raw, str):
        return Cleaned("", f"not text ({type(raw).__name__})")
    if len(raw) > 4 * config.max_chars:  # don't normalise a novel just to reject it
        return Cleaned(raw[: config.max_chars], "too long")
    text = unicodedata.normalize("NFKC", _ANSI.sub("", raw))
    kept: list[str] = []
    junk = 0
    for ch in text:
        if ch in _SPACE_LIKE:
            kept.append(" ")
            continue
        category = unicodedata.category(ch)
        if category in _JUNK_CATEGORIES or ch == "\ufffd":
            junk += 1
        elif category != "Cf":  # format characters (zero-width space, BOM) vanish silently
            kept.append(ch)
    text = " ".join("".join(kept).split())
    if junk >= config.min_junk and junk > config.max_junk_fraction * len(raw):
        return Cleaned(text[: config.max_chars], "binary data or control characters")
    if not text:
        return Cleaned("", "empty")
    if len(text) > config.max_chars:
        return Cleaned(text[: config.max_chars], "too long")
    visible = [ch for ch in text if not ch.isspace()]
    letters = sum(ch.isalpha() for ch in visible)
    if letters == 0:
        return Cleaned(text, "no words")
    if letters < config.min_letter_fraction * len(visible):
        return Cleaned(text, "mostly symbols")
    if is_gibberish(text):
        return Cleaned(text, "no recognisable words")
    return Cleaned(text, None)


def _word_like(word: str) -> bool:
    """A Latin-letter token that could be an English word (or a name)."""
    if len(word) > 24:
        return False
    if len(word) >= 4 and any(word in row for row in _KEYBOARD_ROWS):
        return False
    if re.search(r"(.)\1\1", word):  # "aaaa", "zzz"
        return False
    if not _VOWELS & set(word) and len(word) > 3:  # "hmm", "pls", "thx" pass; "sdfg" not
        return False
    return not re.search(r"[^aeiouy]{6,}", word)  # "strengths" has 5 (ngths)


def is_gibberish(text: str) -> bool:
    """Mostly keyboard mashing: judged on ASCII-letter words only (other scripts pass)."""
    words = re.findall(r"[a-z]+", text.lower())
    if not words or any(ord(ch) > 127 and ch.isalpha() for ch in text):
        return False
    return sum(_word_like(w) for w in words) < 0.5 * len(words)
