"""Rules for requests about objects: list, rename, forget, teach, inspect, fetch."""

from __future__ import annotations

import re

from agent.intents import lexicon
from agent.intents.draft import BE, DET, Context, Draft, compile_all, first_match
from agent.intents.matching import lexical_match
from agent.intents.owners import split_owner
from agent.intents.types import IntentKind, Question

_OWNERISH = r"(?:me|mine|my|us|everyone|everybody|[a-z]+'s|[a-z]+)"

# --- list ------------------------------------------------------------------------------------

_LIST = compile_all(
    r"^what (?:else )?(?:do|did) you (?:know|remember)(?: so far| already)?$",
    r"^what (?:do|did) you (?:know|remember) about (?P<who>me|us|everyone|everybody|everything"
    r"|my things|my stuff|[a-z]+'s things|[a-z]+'s stuff|[a-z]+)$",
    r"^what (?:things|objects|stuff|items)(?: do you know| have you learned| have you learnt"
    r"| do you remember| can you recognise| have you seen| did i show you| have i shown you"
    r"| did i teach you| have i taught you)(?: so far| about| already)?$",
    r"^what (?:have|did) (?:i|we) (?:shown|show|taught|teach|told|tell|given|give) you"
    r"(?: so far| already| before| about| yet)?$",
    rf"^(?:list|show|show me|tell me|name|enumerate|give me|what are|read out|say)"
    rf"(?: me)?(?: all)?(?: of)?(?: (?P<who>{_OWNERISH}))?(?: the)?"
    r" (?:things|objects|stuff|items|belongings|possessions|everything|all|memory|memories)"
    r"(?: you know| you remember| you've learned| you learned| i showed you| i've shown you"
    r"| you have| that you know| you know about| in memory| in your memory)?$",
    r"^list(?: (?P<who>everything|all|mine|my things|[a-z]+'s(?: things)?|[a-z]+'s stuff))?$",
    r"^what(?: is|'s| are) (?P<who>mine|[a-z]+'s)(?: here)?$",
    r"^what (?:do|does) (?P<who>i|[a-z]+) (?:own|have)(?: here)?$",
    r"^(?:what|which) (?:things|objects|items|stuff) (?:are|belong to|do|does)"
    rf" (?P<who>{_OWNERISH})(?: own| have)?$",
    r"^how many (?:things|objects|items)(?: do you know| have i shown you| do i have| are mine"
    r"| do you remember)?$",
    r"^(?:what's|what is) in (?:your|the) memory$|^(?:show|list|dump) (?:your )?memory$",
)


def rule_list(s: str, ctx: Context) -> Draft | None:
    m = first_match(_LIST, s)
    if not m:
        return None
    who = (m.groupdict().get("who") or "").removesuffix(" things").removesuffix(" stuff")
    if who in ("", "everything", "all", "everyone", "everybody", "us"):
        return Draft(IntentKind.LIST)
    owner, rest = split_owner(who, ctx.people)
    if who in ("i", "me"):
        owner = ctx.people.speaker
    if owner is None and rest and not ctx.people.is_known(rest):
        return None  # "what do you know about glasses": an object, not a person
    return Draft(IntentKind.LIST, owner=owner or ctx.people.canonical(rest))


# --- rename ----------------------------------------------------------------------------------

_FROM_NOW = re.compile(
    r"(?:^|\s)(?:, )?(?:from now on|from today|instead|henceforth|going forward"
    r"|in (?:the )?future|now on)(?: ,)?(?=\s|$)"
)
_RENAME = compile_all(
    r"^(?:rename|re name) (?P<a>.+?) (?:to|as|into) (?P<b>.+)$",
    r"^(?:change|update|set) (?:the )?name of (?P<a>.+?) to (?P<b>.+)$",
    r"^(?:change|update) (?P<a>.+?)(?:'s)? name to (?P<b>.+)$",
    r"^(?:refer to|call|name) (?P<a>.+?) as (?P<b>.+)$",
    r"^(?P<a>.+?) (?:is now called|should be called|will be called|shall be called"
    r"|is now named|should be named|is called) (?P<b>.+)$",
    r"^(?:i want to|i'd like to|let's|let us|can we|could we) (?:rename|call) (?P<a>.+?)"
    r" (?:to |as )?(?P<b>my .+|[a-z]+'s .+)$",
    r"^(?:rename) (?P<a>.+)$",
)
_CALL = re.compile(r"^(?:call|name) (?P<rest>.+)$")


def _split_call(rest: str, ctx: Context) -> tuple[str, str] | None:
    """ "my wallet my purse" -> ("my wallet", "my purse"): where the old name ends."""
    words = rest.split()
    for i in range(1, len(words)):
        if words[i] in ("my",) or words[i].endswith("'s"):
            return " ".join(words[:i]), " ".join(words[i:])
    best: tuple[float, int] | None = None
    for i in range(1, len(words)):
        a = " ".join(words[:i])
        hits = (lexical_match(a, o, ctx.config) for o in ctx.known)
        score = max((h.score for h in hits if h is not None), default=0.0)
        if score and (best is None or score > best[0]):
            best = (score, i)
    if best is not None:
        return " ".join(words[: best[1]]), " ".join(words[best[1] :])
    if len(words) >= 3 and (words[0] in ("my", "the") or words[0].endswith("'s")):
        return " ".join(words[:2]), " ".join(words[2:])
    return None


def _new_name(b: str, ctx: Context) -> str:
    _, name = split_owner(b.strip(" ,"), ctx.people)
    name = re.sub(r"^(?:the|a|an) ", "", name)
    return name.strip(" ,'\"") or b


def rule_rename(s: str, ctx: Context) -> Draft | None:
    t = _FROM_NOW.sub(" ", s).strip(" ,")
    t = " ".join(t.split())
    m = first_match(_RENAME, t)
    a: str | None = None
    b: str | None = None
    if m:
        a, b = m.group("a"), m.groupdict().get("b")
    else:
        c = _CALL.match(t)
        if not c:
            return None
        split = _split_call(c.group("rest"), ctx)
        if split is None:
            return None
        a, b = split
    if not t.startswith(("rename", "re name", "change", "update", "set")) and (
        re.fullmatch(DET, a) or a.split()[0] in ("this", "that", "it", "these", "those")
    ):
        return None  # "call this my lucky mug", "this is called X": teaching
    if a.split()[0] in ("me", "i"):
        return None  # "call me Tom"
    return Draft(IntentKind.RENAME, obj=a, new_name=_new_name(b, ctx) if b else None)


# --- forget ----------------------------------------------------------------------------------

_MEMORY = r"(?: from (?:your |the )?(?:memory|list|database|records|brain|mind))"
_FOREVER = r"(?: forever| completely| permanently| entirely| for good| anymore| any more)"
_FORGET = compile_all(
    r"^(?:forget|delete|erase|unlearn|wipe out|purge)(?: all| everything)?(?: about| of)?"
    rf" (?P<obj>.+?){_MEMORY}?{_FOREVER}?$",
    rf"^(?:remove|drop|clear) (?P<obj>.+?){_MEMORY}{_FOREVER}?$",
    rf"^(?:don't|do not|stop|no longer) remember(?:ing)? (?P<obj>.+?){_FOREVER}?$",
    rf"^(?:i|we) (?:don't|do not|no longer) (?:have|own) (?P<obj>.+?){_FOREVER}?$",
)


def rule_forget(s: str, ctx: Context) -> Draft | None:
    m = first_match(_FORGET, s)
    if not m:
        return None
    return Draft(IntentKind.FORGET, obj=m.group("obj"))


# --- teach -----------------------------------------------------------------------------------

_TEACH_PREFIX = re.compile(
    r"^(?:remember that|note that|just so you know|fyi|for the record|look ,|see ,|okay ,"
    r"|you should know that|i want you to know that|i'm telling you|i'm telling you that)\s*,?\s*"
)
_TEACH = compile_all(
    rf"^(?:{DET}|here){BE}(?: called| named)? (?P<obj>.+)$",
    r"^(?:here's|here is|here are|meet|say hello to|let me show you|i'm showing you"
    r"|i am showing you|i want to show you|i'll show you|i want you to meet|i'd like you to meet"
    r"|i'll introduce|let me introduce|i'd like to introduce|this here is) (?P<obj>.+)$",
    rf"^(?:remember|learn|save|store|memorise|note|record|keep in mind)(?: that)? {DET}"
    rf"(?: object| thing| one| item)?(?: is| are|'s| as| ,)? (?P<obj>.+)$",
    rf"^(?:i |we |let's |let us )?(?:call|name|label|tag) {DET} (?:as )?(?P<obj>.+)$",
    r"^(?:remember|learn|memorise) (?P<obj>(?:my|[a-z]+'s) .+)$",
)
_TEACH_GI = re.compile(r"^(?P<gi>(?:the|that|this|those|these) .+?) (?:is|are) (?P<obj>.+)$")
_TEACH_GI_REVERSE = re.compile(r"^(?P<obj>.+?) (?:is|are) (?P<gi>(?:the|this|that) .+)$")
_BELONGS = re.compile(rf"^{DET} (?:belongs|belong|goes) to (?P<who>.+)$")


def rule_teach(s: str, ctx: Context) -> Draft | None:
    s = _TEACH_PREFIX.sub("", s)
    m = _BELONGS.match(s)
    if m:
        owner, rest = split_owner(m.group("who"), ctx.people)
        return Draft(IntentKind.TEACH, owner=owner or ctx.people.canonical(rest))
    for pattern in (_TEACH_GI, _TEACH_GI_REVERSE):
        m = pattern.match(s)
        if m and split_owner(m.group("obj"), ctx.people)[0] is not None:
            gi = m.group("gi")  # "this object is my ring": no description beyond "this"
            gi = None if gi in lexicon.DEICTIC or gi.endswith(" here") else gi
            return Draft(IntentKind.TEACH, obj=m.group("obj"), general_indicator=gi)
    m = first_match(_TEACH, s)
    if not m:
        return None
    obj = m.group("obj").strip(" ,")
    owner, phrase = split_owner(obj, ctx.people)
    words = phrase.split()
    if owner is None and (
        not words
        or all(w in lexicon.NOT_NAMES for w in words)
        or words[0] in ("not", "wrong", "where", "what", "how", "why", "when", "who")
        or re.fullmatch(r"(?:the |a )?[a-z ]*\bones?$", phrase)
    ):
        return None
    return Draft(IntentKind.TEACH, obj=obj)


# --- inspect ---------------------------------------------------------------------------------

_HOLDING = r"(?: here| there| in front of you| i'm holding| i am holding| on the table| in my hand)"
_WHAT_IS_THIS = compile_all(
    rf"^(?:what|whose|who's|what kind of thing|what sort of thing)(?:'s| is| are|'re)? {DET}"
    rf"(?: thing| object| item| one)?{_HOLDING}?$",
    rf"^(?:who|whom) (?:does|do) {DET} belong to$|^who owns {DET}$|^whose {DET}$",
    r"^what (?:am i|i'm|do i have|have i got)(?: holding| showing you| showing| carrying"
    r"| holding up| got)?(?: here| in my hand| now)?$",
    r"^what(?:'s| is) (?:in front of you|in my hand|on the show spot|in your view|here)$",
    rf"^(?:do you know|can you tell(?: me)?|tell me|guess|any idea|do you recognise|you know)"
    rf" (?:what|whose) {DET} (?:is|are)$",
    rf"^(?:do you |can you |would you )?(?:recognise|identify|know) {DET}(?: object| thing| one)?$",
    rf"^what do you call {DET}$|^what (?:object|thing|item) is {DET}$",
    rf"^whose (?P<obj>.+?) (?:is|are) {DET}$",
    rf"^(?:is|are) {DET} (?P<obj>.+)$",
)
_WHICH = compile_all(
    r"^which (?:one|ones|of these|of them|of those|thing|things|object|objects|item|items"
    r"|of these things|of the objects)(?: here| on the table| there)?"
    r" (?:is|are|'s|'re|belongs to|belong to) (?P<obj>.+?)$",
    r"^which (?:is|are|'s) (?P<obj>.+?)$",
    r"^which (?P<obj>[a-z ]+?) (?:is|are|belongs to|belong to)"
    r" (?P<who>mine|yours|me|[a-z]+'s|[a-z]+)$",
    r"^what (?:here|on the table|of these|of this|of all this) (?:is|are|belongs to) (?P<obj>.+)$",
    r"^(?:show me|point to|point at|point out|tell me|find|guess) which (?:one |ones |thing "
    r"|object )?(?:is|are|belongs to) (?P<obj>.+)$",
    r"^(?:is|are) (?:any|anything|any of these|any of them|anything here|anything on the table)"
    r"(?: here| on the table)? (?P<obj>mine|[a-z]+'s)$",
    r"^(?:point to|point at|point out|show me) (?P<obj>mine)$",
)
_AT = r"(?: at| now| located| gone| hiding| kept| right now| currently| these days)?"
_WHERE = compile_all(
    r"^where (?:did|do|have|would|could|might|can|should) (?:i|you|we|someone|they|he|she)"
    r" (?:put|left|leave|place|placed|find|put down|keep|see|seen|last see|last saw|look for)"
    r" (?P<obj>.+?)$",
    r"^where'd (?P<obj>.+?) go$",
    r"^where (?:did|have|has|do|does) (?P<obj>.+?) (?:go|gone|get to|got to|end up|ended up"
    r"|disappear to|vanish to|get|usually go|live)$",
    r"^where (?:might|could|would|can|will|should) (?P<obj>.+?) be(?: now| hiding)?$",
    rf"^where(?:'s| is| are|'re| have| has)? (?P<obj>.+?)(?: gone| went| got to| be)?{_AT}$",
    r"^(?:find|locate|look for|search for|point to|point at|point out|track down|show me"
    r"|look around for|hunt for|i'm looking for|i am looking for|i can't find|i cannot find)"
    r" (?P<obj>.+?)(?: on the table| anywhere| around)?$",
    r"^(?:do you know|tell me|any idea|have you any idea|got any idea|show me|can you tell me"
    r"|you know|i wonder|i don't know) where (?P<obj>.+?) (?:is|are|went|has gone|have gone"
    r"|ended up|might be|could be|would be|is at|are at)$",
)
_PLACE = (
    r"(?:here|there|on the table|visible|around|in view|in sight|anywhere|on the desk"
    r"|in front of you|nearby|on the counter|in the scene|on there)"
)
_SEE = compile_all(
    rf"^(?:do|can|could) you (?:see|spot|notice|detect|make out) (?P<obj>.+?)(?: {_PLACE})?$",
    rf"^(?:see|spot|notice|detect) (?P<obj>.+?)(?: {_PLACE})?$",
    rf"^(?:is|are) there (?P<obj>.+?)(?: {_PLACE})?$",
    rf"^(?:is|are) (?P<obj>.+?) {_PLACE}$",
    r"^(?:have|did) you (?:seen|spotted|noticed|see|spot)"
    rf" (?P<obj>.+?)(?: {_PLACE}| lately| today)?$",
    r"^(?:any sign of|do you have eyes on|can you spot|check (?:if|whether) you (?:see|can see))"
    r" (?P<obj>.+?)$",
    rf"^(?:check|look) (?:if|whether) (?P<obj>.+?) (?:is|are) {_PLACE}$",
)
_KNOW = compile_all(
    r"^(?:what|how much) (?:do|did) you (?:know|remember|recall) about (?P<obj>.+)$",
    r"^what (?:have|did) you (?:learned|learnt|learn|remembered|stored|saved|seen|got)"
    r" (?:about|on|of) (?P<obj>.+)$",
    r"^(?:tell me|talk to me|tell me everything|tell me more|tell me what you know)"
    r" about (?P<obj>.+)$",
    r"^describe (?P<obj>.+)$",
    r"^(?:do you know|do you remember|do you recall|have you learned|have you learnt|did you learn"
    r"|have i shown you|did i show you|have i taught you|did i teach you|would you recognise"
    r"|can you recognise|do you recognise|have you met|do you have info on|you know)"
    r" (?P<obj>.+?)(?: yet| already)?$",
    r"^what (?:info|information|details|data) (?:do you have|have you got) (?:on|about|for)"
    r" (?P<obj>.+)$",
    r"^how many (?:pictures|views|images|photos|shots) (?:of|do you have of) (?P<obj>.+?)"
    r"(?: do you have)?$",
    r"^what (?:does|do) (?P<obj>.+?) look like$",
    rf"^what{BE} (?P<obj>(?:my|[a-z]+'s) .+)$",
)


def rule_inspect(s: str, ctx: Context) -> Draft | None:
    for question, patterns in (
        (Question.WHAT_IS_THIS, _WHAT_IS_THIS),
        (Question.WHICH_IS_MINE, _WHICH),
        (Question.WHERE, _WHERE),
        (Question.SEE, _SEE),
        (Question.WHAT_DO_YOU_KNOW, _KNOW),
    ):
        m = first_match(patterns, s)
        if not m:
            continue
        groups = m.groupdict()
        obj = groups.get("obj")
        owner = None
        if groups.get("who"):
            owner, rest = split_owner(groups["who"], ctx.people)
            if owner is None and ctx.people.is_known(rest):
                owner = ctx.people.canonical(rest)
            if owner is None:
                continue
        if question is Question.WHICH_IS_MINE and obj is not None:
            who, rest = split_owner(obj, ctx.people)
            if who is None and not rest.strip():
                continue
        if question is Question.WHAT_DO_YOU_KNOW and obj in lexicon.DEICTIC:
            question = Question.WHAT_IS_THIS
        return Draft(IntentKind.INSPECT, question=question, obj=obj, owner=owner)
    return None


# --- fetch -----------------------------------------------------------------------------------

_TO_ME = (
    r"(?: to me| over| over here| here| back| to my hand| up| from the table| off the table"
    r"| for me)"
)
_FETCH = compile_all(
    r"^(?:get|bring|fetch|grab|hand|pass|give|retrieve|deliver|carry|pick up|fetch|get hold of"
    r"|bring over|bring back|hand over|pass over)(?: me| us| over| back| here)?"
    rf" (?P<obj>.+?){_TO_ME}?$",
    r"^(?:pick|grab|bring|get|fetch|hand|pass) (?P<obj>.+?) (?:up|over|back|here|to me)$",
    r"^(?:i need|i want|i'd like|i would like|can i have|could i have|can i get|could i get"
    r"|may i have|i'll need|i'll have|i'll take|i must have|i require|i really need)"
    r" (?P<obj>.+?)(?: back| now| here)?$",
)


def rule_fetch(s: str, ctx: Context) -> Draft | None:
    m = first_match(_FETCH, s)
    if not m:
        return None
    obj = m.group("obj")
    if obj.startswith(("to ", "you ", "help", "a hand", "a break")):
        return None
    obj = re.sub(r"^me ", "", obj)
    return Draft(IntentKind.FETCH, obj=obj)


def rule_bare_object(s: str, ctx: Context) -> Draft | None:
    """ "my wallet!", "Anna's keys please": a bare personal indicator asks for the object."""
    owner, phrase = split_owner(s, ctx.people)
    if owner is None or not phrase or len(phrase.split()) > 5 or " , " in s:
        return None
    if phrase.split()[0] in ("is", "are", "was", "were", "has", "have", "own", "name"):
        return None
    return Draft(IntentKind.FETCH, obj=s, confidence=0.8)
