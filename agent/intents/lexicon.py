"""Word lists: the key words the grammar is built on, and the words never 'corrected' into them."""

from __future__ import annotations


def word_set(text: str) -> frozenset[str]:
    return frozenset(text.split())


# Key words a typo is corrected to ("brng" -> "bring"), in priority order for ties.
KEYWORDS: tuple[str, ...] = (
    "where", "what", "which", "whose", "this", "these", "that", "those",
    "bring", "fetch", "grab", "get", "give", "hand", "pass", "pick", "retrieve",
    "see", "find", "locate", "know", "tell", "show", "describe", "recognise", "recognize",
    "remember", "learn", "call", "rename", "forget", "delete", "erase", "remove",
    "stop", "halt", "cancel", "help", "list", "everything", "things", "objects",
    "mine", "yes", "nope", "okay", "please", "speaking", "wrong", "other",
)  # fmt: skip

# Real words one edit away from a key word: never corrected.
PROTECTED: frozenset[str] = word_set(
    """
    a about above after again all also am an and any anything are around as at away back
    bag ball band bar be because bed been before being bell below best bet between big bin bit
    black blue book both bottle box brig brown but by can cap car case cat chat clock close cold
    come could cup cut day did do does dog done door down drink each eat eyes far fell few fill
    fin fine fit five flat for from full fund gave gel gem get gets glad go goes going gone good
    got green grey had half hall hand hang hard has hat have he held her here hers him his hit
    hold home hope hot how i if in into is it its just keep key keys kind know knew known last
    left lens less let lie like line list lit little look lost lot love made make man many may
    me mind mine more most much must my name need new next nice nine no none nope nose not note
    now of off ok okay old on once one only or other our out over own pack past pen pet phone
    pill pills place put red ring rope right rug said salt same saw say sea seed seen self sell
    set she shelf shoe shot should show sick side since slow small snow so some soon sorry spot
    step still such sure take talk tall tell than thank thanks that the their them then there
    these they thin thing things think this those though thus tie tin to too top try turn two
    under up us use very wait want was way we well went were wet what when where which while
    white who whole whose why will wine with would yes yet you your yours
    """
)

# Casual spellings, expanded before anything else (whole words only).
SLANG: dict[str, str] = {
    "r": "are", "u": "you", "ur": "your", "ya": "you", "yer": "your", "im": "i'm",
    "whats": "what's", "wheres": "where's", "thats": "that's", "dont": "don't",
    "cant": "can't", "isnt": "isn't", "ive": "i've", "gimme": "give me", "lemme": "let me",
    "wanna": "want to", "gotta": "got to", "pls": "please", "plz": "please", "plx": "please",
    "thx": "thanks", "ty": "thanks", "nvm": "never mind", "nevermind": "never mind",
    "k": "okay", "kk": "okay", "ok": "okay", "yea": "yeah", "whose's": "whose",
    "recognize": "recognise", "memorize": "memorise", "wat": "what", "wht": "what",
}  # fmt: skip

# Words that only make an utterance polite or loud; dropped wherever they stand.
FILLER_WORDS: frozenset[str] = word_set(
    "please kindly just um uh uhm erm er hmm hm oh pls quickly quick asap"
)
# Dropped at the very start of an utterance.
LEADING_FILLERS: tuple[str, ...] = (
    "hey robot", "hi robot", "hello robot", "ok robot", "okay robot", "robot", "hey", "hi",
    "hello", "okay so", "so", "well", "alright", "all right", "and", "now", "then",
)  # fmt: skip
# Dropped at the very end.
TRAILING_FILLERS: tuple[str, ...] = (
    "thank you", "thanks", "for me", "right now", "now", "robot", "again", "mate", "buddy",
    "if you can", "if you could", "would you", "will you", "could you", "for me thanks",
)  # fmt: skip
# "could you get ..." -> "get ...": wrappers dropped in front of an action verb.
POLITE_PREFIXES: tuple[str, ...] = (
    "would you be so kind as to", "would you mind", "i'd like you to", "i would like you to",
    "i want you to", "i need you to", "could you", "can you", "would you", "will you",
    "could u", "can u", "go and", "go ahead and", "try to", "please", "quickly", "go",
    "let's", "let us", "i want to", "i'd like to", "i would like to", "we should", "now",
)  # fmt: skip
ACTION_VERBS: frozenset[str] = word_set(
    """
    get bring fetch grab hand pass give pick retrieve find locate see spot tell show list
    forget delete erase remove rename call remember learn describe look point identify stop
    cancel help search check recognise memorise save store
    """
)

# Whole utterances (after fillers) that mean stop / cancel / yes / no / help.
STOP_PHRASES: tuple[str, ...] = (
    "stop", "halt", "freeze", "wait", "stop it", "stop that", "stop now", "stop moving",
    "stop right there", "stop everything", "don't move", "emergency stop", "abort", "whoa",
    "hold on", "hold it", "stop the arm", "stop right now", "e stop", "estop",
)  # fmt: skip
STOP_WORDS_ANYWHERE: frozenset[str] = frozenset({"stop", "halt", "freeze", "abort"})
CANCEL_PHRASES: tuple[str, ...] = (
    "cancel", "cancel that", "cancel it", "cancel this", "cancel the request", "never mind",
    "never mind that", "never mind it",
    "forget it", "forget about it", "scratch that", "not now", "leave it", "don't bother",
    "no need", "skip it", "skip that", "forget that request", "i changed my mind",
    "changed my mind", "don't worry about it", "don't worry", "undo", "cancel please",
    "don't do that", "don't do it", "that's all", "that's enough", "enough", "forget that",
)  # fmt: skip
YES_PHRASES: tuple[str, ...] = (
    "yes", "yeah", "yep", "yup", "sure", "okay", "correct", "right", "exactly", "affirmative",
    "please do", "go ahead", "do it", "that's right", "that's it", "that's correct",
    "that one", "absolutely", "definitely", "of course", "indeed", "y", "yes please",
    "sounds good", "perfect", "great", "good", "fine", "alright", "all right", "uh huh",
    "sure thing", "why not", "ja", "si", "oui", "yass", "yas", "aye", "certainly", "you bet",
    "that's the one", "that is right", "that is correct",
)  # fmt: skip
NO_PHRASES: tuple[str, ...] = (
    "no", "nope", "nah", "no thanks", "no thank you", "negative", "not really", "don't",
    "do not", "no way", "n", "nay", "not at all", "no no", "definitely not", "of course not",
    "not yet", "please don't", "i don't think so", "nein", "non",
)  # fmt: skip
HELP_PHRASES: tuple[str, ...] = (
    "help", "help me", "i need help", "what can you do", "what do you do", "how does this work",
    "how do i use you", "how do i use this", "what are your commands", "what are the commands",
    "commands", "what can i say", "instructions", "how do you work", "what are you able to do",
    "menu", "what can i ask", "what can i ask you", "what do i say", "how does it work",
    "what are you capable of", "what can you help with", "what can you help me with",
    "show me what you can do", "options", "what should i say", "tutorial", "usage", "?",
    "how can you help", "how can you help me", "what do you understand", "manual",
)  # fmt: skip

# Words that cannot be a person's name ("i'm back", "i'm sorry", "this is fine").
NOT_NAMES: frozenset[str] = PROTECTED | word_set(
    """
    back done ready sorry here home fine tired busy hungry lost confused looking trying going
    sure happy sad it this that these mine yours his hers ours theirs everyone nobody someone
    something nothing wrong right correct new speaking talking today yesterday tomorrow anyone
    anybody somebody else world
    """
)

# The general indicator a teach utterance without one gets (the paper's example).
IN_FRONT = "the object in front"
DEICTIC: frozenset[str] = frozenset(
    {
        "this", "that", "these", "those", "it", "them", "they", "this one", "that one",
        "these ones", "those ones", "this thing", "that thing", "this object", "this item",
        "this here", "that there", "these here", "here", "there", "the object", "the thing", "one",
        "anything", "something", "any of these", "any of them", "this stuff",
    }
)  # fmt: skip

ARTICLES: tuple[str, ...] = ("the", "a", "an", "some", "that", "this", "those", "these")
