"""Whose object a phrase names: "my" -> the speaker, "Anna's" -> "Anna", "the keys of Tom"."""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass

from agent.intents import lexicon

FIRST_PERSON = frozenset({"my", "mine", "me", "myself", "i", "i'm", "i've", "my own"})
_FIRST_PERSON_DET = ("my own", "my")
_OTHER_DET = ("your", "yours", "his", "her", "hers", "their", "theirs", "our", "ours", "its")
_POSSESSIVE = re.compile(r"^([a-z][a-z-]*)(?:'s|s'|')$")
_TRAILING_OWNER = re.compile(r"^(.+?) (?:of|belonging to|that belongs to|owned by) ([a-z']+)$")


@dataclass(frozen=True)
class People:
    """The speaker and the known owners, for case-insensitive lookup of names."""

    speaker: str
    owners: tuple[str, ...]

    @classmethod
    def of(cls, speaker: str, owners: Iterable[str]) -> People:
        seen: dict[str, str] = {}
        for name in (speaker, *owners):
            if name and str(name).strip():
                seen.setdefault(str(name).strip().lower(), str(name).strip())
        return cls(speaker, tuple(seen.values()))

    def canonical(self, name: str) -> str:
        """The known spelling of `name`, else title case."""
        low = name.strip().lower()
        for known in self.owners:
            if known.lower() == low:
                return known
        return low.title()

    def is_known(self, name: str) -> bool:
        return name.strip().lower() in {o.lower() for o in self.owners}

    def owner_word(self, word: str) -> str | None:
        """The owner a single word names: "mine" -> speaker, "anna's" / "annas" -> "Anna"."""
        if word in ("my", "mine", "me", "myself", "i"):
            return self.speaker
        m = _POSSESSIVE.match(word)
        if m and m.group(1) not in lexicon.NOT_NAMES:
            return self.canonical(m.group(1))
        if word.endswith("s") and self.is_known(word[:-1]):  # "annas keys"
            return self.canonical(word[:-1])
        return None


def split_owner(phrase: str, people: People) -> tuple[str | None, str]:
    """("my sleeping pills") -> ("Alex", "sleeping pills"); no owner -> (None, phrase).

    Handles "my (own)", "Anna's", "annas" (a known owner), "mine", "the keys of Anna",
    and drops other possessive determiners ("your", "his") without an owner.
    """
    phrase = phrase.strip(" ,")
    words = phrase.split()
    if not words:
        return None, ""
    if phrase in ("my", "mine", "my own", "me", "myself", "my stuff", "my things"):
        return people.speaker, ""
    lead = 1 if words[0] in lexicon.ARTICLES[:3] and len(words) > 1 else 0
    head = words[lead]
    for det in _FIRST_PERSON_DET:
        if phrase.startswith(det + " "):
            return people.speaker, phrase[len(det) + 1 :]
    owner = people.owner_word(head) if head not in ("my", "me", "i") else None
    if owner is not None and (lead == 0 or people.is_known(owner)):  # not "a friend's keys"
        rest = " ".join(words[lead + 1 :])
        rest = rest[4:] if rest.startswith("own ") else rest
        return owner, rest
    if head in _OTHER_DET:
        return None, " ".join(words[lead + 1 :])
    m = _TRAILING_OWNER.match(phrase)
    if m:
        who = m.group(2)
        if who in ("me", "mine", "myself"):
            return people.speaker, m.group(1)
        name = who[:-2] if who.endswith("'s") else who
        if people.is_known(name):
            return people.canonical(name), m.group(1)
    if len(words) == 1 and people.is_known(words[0]):  # "which one is anna"? -> Anna
        return people.canonical(words[0]), ""
    return None, phrase


def mentions_speaker(phrase: str) -> bool:
    """ "the pills I take at night": the speaker's own, though no possessive says so."""
    return bool(FIRST_PERSON & set(phrase.split()))
