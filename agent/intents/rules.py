"""The grammar: rules tried in order on the normalised utterance, first match wins."""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable

from agent.intents import lexicon
from agent.intents.draft import Context, Draft
from agent.intents.rules_dialogue import (
    rule_cancel,
    rule_correct,
    rule_help,
    rule_identify,
    rule_stop,
    rule_yes_no,
)
from agent.intents.rules_objects import (
    rule_bare_object,
    rule_fetch,
    rule_forget,
    rule_inspect,
    rule_list,
    rule_rename,
    rule_teach,
)

Rule = Callable[[str, Context], Draft | None]

# What may follow a leading "no," as a new request rather than a correction.
_AFTER_NO: tuple[Rule, ...] = (
    rule_identify,
    rule_list,
    rule_rename,
    rule_forget,
    rule_inspect,
    rule_fetch,
)
RULES: tuple[Rule, ...] = (
    rule_stop,  # first: "stop" must win over anything else in the utterance
    rule_cancel,
    rule_yes_no,
    rule_help,
    rule_identify,
    rule_list,
    rule_rename,
    rule_forget,
    functools.partial(rule_correct, content_rules=_AFTER_NO),
    rule_teach,
    rule_inspect,
    rule_fetch,
    rule_bare_object,
)
# Tried on each clause of a longer utterance ("i'm back, where's my wallet?").
_CLAUSE_RULES: tuple[Rule, ...] = (
    rule_list,
    rule_rename,
    rule_forget,
    rule_teach,
    rule_inspect,
    rule_fetch,
)
_CLAUSE_CONFIDENCE = 0.85


def match_rules(s: str, ctx: Context) -> Draft | None:
    for rule in RULES:
        draft = rule(s, ctx)
        if draft is not None:
            return draft
    clauses = [c for c in s.split(" , ") if c]
    if len(clauses) < 2:
        return None
    for clause in clauses:
        for rule in _CLAUSE_RULES:
            draft = rule(clause, ctx)
            if draft is None:
                continue
            if draft.obj is None or draft.obj in lexicon.DEICTIC:
                # "my keys, where are they?": the object is named in another clause
                named = [rule_bare_object(c, ctx) for c in clauses if c != clause]
                obj = next((d.obj for d in named if d is not None), draft.obj)
                draft = dataclasses.replace(draft, obj=obj)
            return dataclasses.replace(draft, confidence=_CLAUSE_CONFIDENCE)
    return None
