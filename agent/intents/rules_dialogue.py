"""Rules for the dialogue's own moves: stop, cancel, yes, no, help, identify, correct."""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from typing import NamedTuple

from agent.intents import lexicon
from agent.intents.draft import DET, Context, Draft, compile_all, first_match, phrases_regex
from agent.intents.matching import lexical_match
from agent.intents.normalise import english_words
from agent.intents.owners import split_owner
from agent.intents.types import IntentKind

_STOP = phrases_regex(lexicon.STOP_PHRASES)
_STOP_CLAUSE = re.compile(
    r"^(?:stop|halt|freeze|abort)(?: (?:stop|halt|now|it|right now|immediately|moving))*$"
)
_CANCEL = phrases_regex((*lexicon.CANCEL_PHRASES, *lexicon.NO_PHRASES))
_CANCEL_ONLY = phrases_regex(lexicon.CANCEL_PHRASES)
_CANCEL_LEAD = re.compile(r"^(?:(?:actually|oh|no|nah|wait|hmm|sorry|ok|okay)(?: ,)? )+")
_YES = phrases_regex(lexicon.YES_PHRASES)
_NO = phrases_regex(lexicon.NO_PHRASES)
_HELP = phrases_regex(lexicon.HELP_PHRASES)
_HELP_MORE = compile_all(
    r"^how (?:do|can|should) i (?:teach|show|use|talk to|ask|tell) (?:you|this)\b.*$",
    r"^what (?:else )?(?:can|could) you do\b.*$",
    r"^what (?:kind of|sort of) (?:things|commands) (?:can|do) you\b.*$",
)


def rule_stop(s: str, ctx: Context) -> Draft | None:
    if _STOP.match(s) or any(_STOP_CLAUSE.match(c) for c in s.split(" , ")):
        return Draft(IntentKind.STOP)
    return None


def rule_cancel(s: str, ctx: Context) -> Draft | None:
    if _CANCEL.match(s) and any(_CANCEL_ONLY.match(c) for c in _pieces(s)):
        return Draft(IntentKind.CANCEL)
    if _CANCEL_ONLY.match(_CANCEL_LEAD.sub("", s)):  # "actually, don't do that"
        return Draft(IntentKind.CANCEL)
    return None


def _pieces(s: str) -> list[str]:
    """Comma clauses, and for "no never mind" the words after a leading no."""
    out = s.split(" , ")
    return [*out, *(c[3:] for c in out if c.startswith("no "))]


def rule_yes_no(s: str, ctx: Context) -> Draft | None:
    if _YES.match(s):
        return Draft(IntentKind.YES)
    if _NO.match(s):
        return Draft(IntentKind.NO)
    first = s.split(" , ", 1)[0]
    if " , " in s and _YES.match(first):  # "yes, that's the one I meant"
        return Draft(IntentKind.YES, confidence=0.9)
    return None


def rule_help(s: str, ctx: Context) -> Draft | None:
    if _HELP.match(s) or first_match(_HELP_MORE, s):
        return Draft(IntentKind.HELP)
    return None


_NAME = r"(?P<name>[a-z][a-z-]{1,30})"
_IDENTIFY_STRONG = compile_all(
    rf"^(?:this is|it's|it is|here is|here's|hi it's|hello it's) {_NAME}"
    r" (?:here|speaking|talking)(?: now)?$",
    rf"^{_NAME} (?:here|speaking|talking)(?: now)?$",
    rf"^{_NAME} is (?:speaking|talking)(?: now)?$",
    rf"^(?:my name is|my name's|the name is|name's|call me|i go by) {_NAME}$",
    rf"^(?:you're|you are) (?:talking|speaking) (?:to|with) {_NAME}(?: now)?$",
    rf"^(?:switch|change|set) (?:the )?(?:user|speaker|person|profile) to {_NAME}$",
    rf"^(?:it's|it is) me ,? {_NAME}$",
)
_IDENTIFY_WEAK = compile_all(
    rf"^(?:i'm|i am) {_NAME}(?: now| here)?$",
    rf"^(?:this is|it's|it is) {_NAME}$",
)


def rule_identify(s: str, ctx: Context) -> Draft | None:
    people = ctx.people
    m = first_match(_IDENTIFY_STRONG, s)
    if m and m.group("name") not in lexicon.NOT_NAMES:
        return Draft(IntentKind.IDENTIFY, speaker=people.canonical(m.group("name")))
    m = first_match(_IDENTIFY_WEAK, s)
    if not m:
        return None
    name = m.group("name")
    if name in lexicon.NOT_NAMES or any(lexical_match(name, o, ctx.config) for o in ctx.known):
        return None
    if people.is_known(name) or ctx.capitalised(name) or name not in english_words():
        return Draft(IntentKind.IDENTIFY, speaker=people.canonical(name))
    return None


# --- correct ---------------------------------------------------------------------------------

_CORRECT_START = re.compile(
    r"^(?:no no|uh no|hmm no|oh no|no wait|nope|nah|no|wrong|incorrect|not quite|oops|actually"
    r"|wait)(?: ,| |$)"
)
_CORRECT_WHOLE = compile_all(
    r"^(?:wrong|wrong one|wrong object|wrong thing|that's wrong|that is wrong|incorrect)$",
    rf"^not {DET}(?: one)?$",
    r"^(?:that's|that is|this is|it's|it is) not (?:it|right|the one|correct|the right one)$",
    r"^(?:the )?other one$|^the other$|^(?:try|look) again$",
    r"^(?:you got|you picked|you took|you grabbed|you brought|that's|that is|this is|it's"
    r"|it is) (?:the |a )?wrong(?: [a-z]+)?$",
    r"^the [a-z ]*one(?: on the [a-z]+)?$",
)
_NEGATIVE = re.compile(
    rf"^(?:{DET}(?:'s|'re| is| are)? not|{DET} (?:isn't|aren't|wasn't)|not|wrong|isn't|no)\b"
)
_LEAD = re.compile(
    r"^(?:(?:no|nope|wrong one|wrong|actually|i meant|i mean|i said|i wanted|i want|i asked for"
    r"|it should be|the right one is|i'm talking about|i was talking about|you want|get|bring"
    r"|grab|try|but|not|it's|it is|that's|that is|this is|those are|these are|they're|it was"
    r"|that one is|this one is|isn't|aren't|is not|are not|n't)(?: |$))+"
)
_GI_WORDS = re.compile(
    r"\b(?:one|ones|other|left|right|front|back|behind|middle|centre|center|top|bottom|near"
    r"|next|closest|nearest|farthest|furthest|biggest|smallest|big|small|large|tall|short"
    r"|red|blue|green|yellow|white|black|brown|grey|gray|pink|purple|orange)\b"
)


_DEICTIC_START = re.compile(rf"^{DET}(?:'s|'re| is| are)\b")
_SPLIT = re.compile(r" , | but | (?=it's |it is |i meant )|(?<=\S) (?=not )")


class _Clause(NamedTuple):
    """One clause of a correction: what it asserts or denies."""

    negative: bool
    owner: str | None = None
    phrase: str | None = None
    general_indicator: str | None = None


def _clause(c: str, ctx: Context) -> _Clause:
    negative = bool(_NEGATIVE.match(c))
    np = _LEAD.sub("", c).strip(" ,")
    np = re.sub(r"^(?:the )?(?:right|correct) one is ", "", np)
    if not np or np in lexicon.DEICTIC:
        return _Clause(negative)
    owner, phrase = split_owner(np, ctx.people)
    if owner is not None:
        return _Clause(negative, owner, phrase or None)
    if any(lexical_match(np, o, ctx.config) for o in ctx.known) and not _GI_WORDS.search(np):
        return _Clause(negative, phrase=np)
    if np.startswith(("the ", "that ", "this ", "one ", "other ")) or _GI_WORDS.search(np):
        gi = np if np.startswith(("the ", "that ", "this ")) else f"the {np}"
        return _Clause(negative, general_indicator=gi)
    return _Clause(negative, phrase=np)


def rule_correct(
    s: str, ctx: Context, content_rules: Sequence[Callable[[str, Context], Draft | None]] = ()
) -> Draft | None:
    """ "no, that's not my wallet — it's the other one", "that's Sam's, not mine".

    Slots come from the asserting clauses first ("it's the other one"), then the denying
    ones ("not my wallet"): `owner` is the owner asserted ("Sam's, not mine" -> Sam).
    A leading "no," followed by a new request ("no, bring my keys") is that request.
    """
    started = _CORRECT_START.match(s)
    rest = s[started.end() :].strip(" ,") if started else s
    if started and rest:
        for rule in content_rules:
            draft = rule(rest, ctx)
            if draft is not None:
                return draft
    clauses = [c for c in _SPLIT.split(rest) if c.strip(" ,")]
    whole = first_match(_CORRECT_WHOLE, s) or first_match(_CORRECT_WHOLE, rest)
    negated = bool(clauses) and (
        bool(_NEGATIVE.match(clauses[0]))
        or (bool(_DEICTIC_START.match(clauses[0])) and any(_NEGATIVE.match(c) for c in clauses))
    )
    if not (started and rest) and not whole and not negated:
        return None
    parts = [_clause(c, ctx) for c in clauses]
    ordered = [p for p in parts if not p.negative] + [p for p in parts if p.negative]
    phrase = next((p.phrase for p in ordered if p.phrase), None)
    owner = next((p.owner for p in ordered if p.owner), None)
    gi = next((p.general_indicator for p in ordered if p.general_indicator), None)
    return Draft(IntentKind.CORRECT, obj=phrase, owner=owner, general_indicator=gi, confidence=0.95)
