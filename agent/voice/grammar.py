"""The JSGF grammar the recogniser listens with, generated from the dialogue's command forms and
the memory's vocabulary (object names, paraphrases, owners).

The general n-gram model hears almost nothing of espeak-like or noisy speech (9.5 % word
accuracy, shared/ref/stack-notes.md section 4), while a grammar built from the known names
gets 94 %. The same structure renders to JSGF for pocketsphinx and to a regular expression, so
a hypothesis can be checked: the FSG search returns a *partial* path when no final state is
reached ("get my water" for "get my water bottle"), and that must not pass as a command.

Only teaching may name something the memory does not know yet, so the teach forms take the
known names *and* a list of common household things (`agent.voice.names`); asking for or
fetching an object takes the known names only. Speech outside the grammar is caught by the
recogniser (partial path, low acoustic score), not here: a phone loop inside the grammar was
tried and made decoding 50 times slower while swallowing real commands in noise.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Protocol


class NamedObject(Protocol):
    """What the grammar needs of an object: `agent.intents.KnownObject`, a household's
    `PersonalObject` or anything else with these three attributes."""

    @property
    def owner(self) -> str: ...
    @property
    def name(self) -> str: ...
    @property
    def paraphrases(self) -> Sequence[str]: ...


# The command forms, by intent kind (each one parses to that intent with agent/intents; the
# voice tests check it). {obj}: a known object with an optional possessor ("my", "the",
# "anna's"); {new}: the same over known and teachable names; {owner}: a person; {mine}:
# "mine" or a possessive.
COMMAND_FORMS: dict[str, tuple[str, ...]] = {
    "teach": ("this is {new}", "these are {new}", "remember this as {new}"),
    "inspect": (
        "where is {obj}",
        "where are {obj}",
        "where's {obj}",
        "is {obj} here",
        "are {obj} here",
        "do you see {obj}",
        "can you see {obj}",
        "find {obj}",
        "is this {obj}",
        "what is this",
        "what's this",
        "which one is {mine}",
        "what do you know about {obj}",
    ),
    "fetch": (
        "get {obj}",
        "bring me {obj}",
        "give me {obj}",
        "hand me {obj}",
        "fetch {obj}",
        "pick up {obj}",
    ),
    "list": ("what do you know", "what do you know about {owner}", "list everything"),
    "forget": ("forget {obj}",),
    "rename": ("rename {obj} to {new}",),
    "correct": ("wrong one", "the other one", "no the other one"),
    "stop": ("stop", "stop now", "halt"),
    "cancel": ("cancel", "never mind", "forget it"),
    "yes": ("yes", "yes please", "yeah", "that's right"),
    "no": ("no", "no thanks", "nope"),
    "help": ("help", "what can you do"),
    "identify": ("this is {owner}", "my name is {owner}", "{owner} here"),
}
_SLOT = re.compile(r"\{(obj|new|owner|mine)\}")
_NOT_WORD = re.compile(r"[^a-z0-9']+")


def words_of(text: str) -> list[str]:
    """Grammar words of a name: lower case, letters, digits and inner apostrophes only."""
    return [w.strip("'") for w in _NOT_WORD.split(text.lower()) if w.strip("'")]


def phrase_of(text: str) -> str:
    return " ".join(words_of(text))


@dataclass(frozen=True)
class Vocabulary:
    """The names the grammar is built from (already in grammar words)."""

    objects: tuple[str, ...]  # names, paraphrases and head nouns of every known object
    owners: tuple[str, ...]
    teachable: tuple[str, ...] = ()  # names a teach may give besides the known ones

    @classmethod
    def of(
        cls,
        objects: Iterable[NamedObject],
        owners: Iterable[str] = (),
        teachable: Iterable[str] = (),
    ) -> Vocabulary:
        phrases: dict[str, None] = {}
        people: dict[str, None] = {}
        for o in objects:
            for text in (o.name, *o.paraphrases):
                p = phrase_of(text)
                if p:
                    phrases[p] = None
            head = words_of(o.name)
            if len(head) > 1:  # "my keys" for "house keys": the parser matches head nouns
                phrases[head[-1]] = None
            people[phrase_of(o.owner)] = None
        for name in owners:
            people[phrase_of(name)] = None
        extra = {p: None for p in map(phrase_of, teachable) if p and p not in phrases}
        return cls(
            tuple(sorted(phrases)), tuple(sorted(p for p in people if p)), tuple(sorted(extra))
        )


@dataclass(frozen=True)
class Grammar:
    """A generated grammar: its JSGF text, its words and a matcher for complete sentences."""

    jsgf: str
    words: frozenset[str]  # every word a hypothesis can contain
    sentence: re.Pattern[str]

    def accepts(self, text: str) -> bool:
        """Whether `text` is a complete sentence of the grammar (not a partial path)."""
        return self.sentence.fullmatch(" ".join(text.split())) is not None


def _weight(w: float) -> str:
    """A JSGF weight: plain decimals (pocketsphinx's parser takes no exponent, as "1.2e+04")."""
    return f"{w:.6f}".rstrip("0").rstrip(".") or "0"


def _alt(items: Iterable[str]) -> str:
    return " | ".join(items)


def _regex_alt(items: Iterable[str]) -> str:
    ordered = sorted(set(items), key=len, reverse=True)
    return "(?:" + "|".join(re.escape(i) for i in ordered) + ")" if ordered else "(?!)"


_ONE_SLOT = re.compile(r"^(.*?)\s*(<\w+>)\s*([^<>]*)$")


def _factored(
    sentences: list[str], weights: list[float], rules: dict[str, str]
) -> list[tuple[str, float]]:
    """The command alternatives with the sentences that differ only in their opening words
    ("get <obj>", "bring me <obj>", "fetch <obj>", ...) merged into one alternative whose
    openings are a weighted alternation (a new rule in `rules`) in front of one shared slot.

    The language and every sentence's probability stay the same (the merged alternative
    weighs the sum, each opening its own share), but pocketsphinx compiles a JSGF rule
    reference by copying the rule, so each sentence used to carry its own copy of every
    object name: merging cuts the search graph, and the decoding time, several fold.
    """
    groups: dict[tuple[str, str], list[tuple[int, str]]] = {}  # (slot, tail) -> (i, opening)
    for i, sentence in enumerate(sentences):
        m = _ONE_SLOT.match(sentence)
        if m and m.group(1) and "<" not in m.group(1):
            groups.setdefault((m.group(2), m.group(3)), []).append((i, m.group(1)))
    out: list[tuple[str, float]] = []
    merged: set[int] = set()
    for (slot, tail), openings in groups.items():
        if len(openings) < 2:
            continue
        members = [i for i, _ in openings]
        name = f"lead{sum(r.startswith('lead') for r in rules)}"
        rules[name] = _alt(f"/{_weight(weights[i])}/ {lead}" for i, lead in openings)
        out.append((f"<{name}> {slot} {tail}".strip(), sum(weights[i] for i in members)))
        merged.update(members)
    out += [
        (s, w) for i, (s, w) in enumerate(zip(sentences, weights, strict=True)) if i not in merged
    ]
    return out


def build_grammar(
    vocabulary: Vocabulary,
    slot_weight: float = 0.5,
    forms: dict[str, tuple[str, ...]] = COMMAND_FORMS,
) -> Grammar:
    """The grammar of `forms` over `vocabulary`.

    A form's prior is (number of sentences it stands for) ** `slot_weight`: 0 makes every
    form equally likely, so each sentence with a slot is unlikely next to "stop"; 1 makes
    every sentence equally likely, so short commands become too unlikely to be heard. The
    square root between the two did best on the voice benchmark.
    """
    objects = vocabulary.objects or ("thing",)  # an empty memory still has a valid grammar
    new = tuple(sorted({*objects, *vocabulary.teachable}))
    owners = vocabulary.owners
    possessives = [f"{o}'s" for o in owners]
    det = ["my", "the", *possessives]
    mine = ["mine", *possessives]

    sizes = {
        "obj": len(objects) * (len(det) + 1),
        "new": len(new) * (len(det) + 1),
        "owner": len(owners),
        "mine": len(mine),
    }
    rules: dict[str, str] = {
        "name": _alt(objects),
        "newname": _alt(new),
        "obj": f"/1/ <name> | /{len(det)}/ <det> <name>",
        "new": f"/1/ <newname> | /{len(det)}/ <det> <newname>",
        "det": _alt(det),
        "mine": _alt(mine),
    }
    if owners:
        rules["owner"] = _alt(owners)
    regex_parts = {
        "obj": rf"(?:{_regex_alt(det)} )?{_regex_alt(objects)}",
        "new": rf"(?:{_regex_alt(det)} )?{_regex_alt(new)}",
        "mine": _regex_alt(mine),
        "owner": _regex_alt(owners),
    }
    sentences: list[str] = []
    weights: list[float] = []
    regexes: list[str] = []
    for templates in forms.values():
        for t in templates:
            if "{owner}" in t and not owners:
                continue
            sentences.append(_SLOT.sub(lambda m: f"<{m.group(1)}>", t))
            size = math.prod(sizes[slot] for slot in set(_SLOT.findall(t)))
            weights.append(size**slot_weight)
            pieces = _SLOT.split(t)  # literal, slot, literal, slot, ...
            regexes.append(
                "".join(regex_parts[p] if i % 2 else re.escape(p) for i, p in enumerate(pieces))
            )
    rules["command"] = _alt(
        f"/{_weight(w)}/ ( {s} )" for s, w in _factored(sentences, weights, rules)
    )
    lines = ["#JSGF V1.0;", "grammar pga;", "public <utterance> = <command>;"]
    lines += [f"<{name}> = {body};" for name, body in rules.items()]
    words = {
        w
        for body in (*sentences, *new, *det, *mine, *owners)
        for w in body.split()
        if not w.startswith("<")
    }
    return Grammar(
        jsgf="\n".join(lines) + "\n",
        words=frozenset(words),
        sentence=re.compile("|".join(f"(?:{r})" for r in regexes)),
    )
