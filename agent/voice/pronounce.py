"""Pronunciations for words the recogniser's dictionary lacks ("djokovic", "ottolenghi").

pocketsphinx has no grapheme-to-phoneme model, so a missing word gets its phones from
espeak-ng (`espeak-ng -q --ipa=3`, the same voice engine that speaks the replies), mapped from
IPA to the CMU ARPAbet of the acoustic model. Possessives of known words are built from the
base word ("luis's" = "luis" + IH Z). Where espeak-ng is missing or fails, a small
letter-to-sound rule set gives a rough guess, which is better than a word that cannot be heard.
"""

from __future__ import annotations

import logging
import re
import shutil
import subprocess
import unicodedata
from collections.abc import Callable, Iterable, Sequence

log = logging.getLogger(__name__)

Lookup = Callable[[str], str | None]  # word -> its ARPAbet phones, or None if not in the dict

# The phones of the pocketsphinx en-us acoustic model (the CMU set without stress digits).
ARPABET = frozenset(
    "AA AE AH AO AW AY B CH D DH EH ER EY F G HH IH IY JH K L M N NG OW OY P R S SH T TH "
    "UH UW V W Y Z ZH".split()
)
ESPEAK_TIMEOUT_S = 10.0
ZWJ = "\u200d"  # espeak --ipa=3 joins the letters of one phoneme with a zero-width joiner
_SYLLABIC = "\u0329"  # combining vertical line below: n̩, l̩

# espeak-ng IPA (en-us and en-gb voices) -> ARPAbet. Keys are phonemes with ZWJs removed and
# length marks kept; a flap and a glottal stop are a T as in cmudict ("water" W AO T ER).
IPA_TO_ARPABET: dict[str, tuple[str, ...]] = {
    # vowels and diphthongs
    "ɑː": ("AA",), "ɑ": ("AA",), "ɒ": ("AA",), "æ": ("AE",), "a": ("AE",), "aː": ("AA",),
    "ʌ": ("AH",), "ə": ("AH",), "ɐ": ("AH",), "ᵻ": ("IH",), "ɔː": ("AO",), "ɔ": ("AO",),
    "aʊ": ("AW",), "aɪ": ("AY",), "ɛ": ("EH",), "e": ("EH",), "ɜː": ("ER",), "ɜ": ("ER",),
    "ɚ": ("ER",), "ɝ": ("ER",), "eɪ": ("EY",), "ɪ": ("IH",), "iː": ("IY",), "i": ("IY",),
    "oʊ": ("OW",), "əʊ": ("OW",), "o": ("OW",), "oː": ("AO",), "ɔɪ": ("OY",), "ʊ": ("UH",),
    "uː": ("UW",), "u": ("UW",), "əl": ("AH", "L"), "ɪə": ("IH", "R"), "eə": ("EH", "R"),
    "ʊə": ("UH", "R"), "ɛə": ("EH", "R"), "ɔːɹ": ("AO", "R"), "ɑːɹ": ("AA", "R"),
    "ɛɹ": ("EH", "R"), "ɪɹ": ("IH", "R"), "ʊɹ": ("UH", "R"), "aɪɚ": ("AY", "ER"),
    "aʊɚ": ("AW", "ER"), "y": ("UW",), "ø": ("ER",), "œ": ("ER",),
    # consonants
    "p": ("P",), "b": ("B",), "t": ("T",), "d": ("D",), "k": ("K",), "ɡ": ("G",), "g": ("G",),
    "f": ("F",), "v": ("V",), "θ": ("TH",), "ð": ("DH",), "s": ("S",), "z": ("Z",),
    "ʃ": ("SH",), "ʒ": ("ZH",), "h": ("HH",), "m": ("M",), "n": ("N",), "ŋ": ("NG",),
    "l": ("L",), "ɫ": ("L",), "ɹ": ("R",), "r": ("R",), "ɾ": ("T",), "ʔ": ("T",), "j": ("Y",),
    "w": ("W",), "ʍ": ("W",), "tʃ": ("CH",), "dʒ": ("JH",), "x": ("K",), "ç": ("HH",),
    "ɬ": ("L",), "n" + _SYLLABIC: ("AH", "N"), "l" + _SYLLABIC: ("AH", "L"),
    "m" + _SYLLABIC: ("AH", "M"),
}  # fmt: skip
_IGNORED = set("ˈˌ.-_ |‖'") | {"\u0303", "\u032f", "\u0361", "\u035c"}  # stress, ties, nasal

_AFFRICATES = {("D", "ZH"): "JH", ("T", "SH"): "CH"}
_SIBILANTS = frozenset({"S", "Z", "SH", "ZH", "CH", "JH"})
_VOICELESS = frozenset({"P", "T", "K", "F", "TH"})


def ipa_to_arpabet(ipa: str) -> list[str]:
    """One word of espeak-ng `--ipa=3` output -> ARPAbet phones (unknown symbols skipped)."""
    text = unicodedata.normalize("NFC", ipa.strip())
    # Units: runs joined by ZWJ, a letter with its length mark or syllabic stroke.
    units: list[str] = []
    joined = False
    for ch in text:
        if ch == ZWJ:
            joined = bool(units)
            continue
        if ch in _IGNORED:
            joined = False
            continue
        if (ch in ("ː", _SYLLABIC) or joined) and units:
            units[-1] += ch
        else:
            units.append(ch)
        joined = False
    phones: list[str] = []
    for unit in units:
        mapped = IPA_TO_ARPABET.get(unit)
        if mapped is None:  # an unusual diphthong or a length mark we don't know: split it
            mapped = tuple(p for ch in unit for p in IPA_TO_ARPABET.get(ch, ()))
            if not mapped:
                log.debug("no ARPAbet phone for IPA %r in %r", unit, ipa)
        phones.extend(mapped)
    # an affricate written without its joiner ("dʒ", "tʃ"): one phone
    merged: list[str] = []
    for p in phones:
        pair = (merged[-1], p) if merged else None
        if pair in _AFFRICATES:
            merged[-1] = _AFFRICATES[pair]
        else:
            merged.append(p)
    # "ʊ‍ɹɹ" and the like: one phone, not two
    return [p for i, p in enumerate(merged) if i == 0 or p != merged[i - 1]]


def espeak_ipa(words: Sequence[str], voice: str = "en-us") -> list[str] | None:
    """espeak-ng's IPA for each word (one call for all), or None where espeak-ng fails."""
    exe = shutil.which("espeak-ng")
    if exe is None or not words:
        return None
    text = "".join(f"{w}.\n" for w in words)  # one sentence per word: one output line each
    try:
        out = subprocess.run(
            [exe, "-q", "--ipa=3", "-v", voice, "--stdin"],
            input=text,
            capture_output=True,
            text=True,
            timeout=ESPEAK_TIMEOUT_S,
            check=True,
        ).stdout
    except (OSError, subprocess.SubprocessError) as exc:
        log.warning("espeak-ng could not give pronunciations (%s); using letter-to-sound", exc)
        return None
    lines = [ln.strip() for ln in out.splitlines() if ln.strip()]
    if len(lines) != len(words):
        if len(words) == 1:
            return [" ".join(lines)] if lines else None
        # espeak-ng joined or split sentences: ask word by word
        per_word = [espeak_ipa([w], voice) for w in words]
        if any(p is None for p in per_word):
            return None
        return [p[0] for p in per_word if p is not None]
    return lines


# --- letter-to-sound fallback ----------------------------------------------------------------

# Longest spelling first; a rough English reading, good enough for a grammar with few words.
_LTS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("tch", ("CH",)), ("sch", ("SH",)), ("igh", ("AY",)), ("ough", ("AO",)),
    ("ch", ("CH",)), ("sh", ("SH",)), ("th", ("TH",)), ("ph", ("F",)), ("ng", ("NG",)),
    ("ck", ("K",)), ("qu", ("K", "W")), ("wh", ("W",)), ("kn", ("N",)), ("gh", ("G",)),
    ("ee", ("IY",)), ("ea", ("IY",)), ("oo", ("UW",)), ("ou", ("AW",)), ("ow", ("OW",)),
    ("oa", ("OW",)), ("ai", ("EY",)), ("ay", ("EY",)), ("ey", ("EY",)), ("ie", ("IY",)),
    ("ei", ("EY",)), ("oi", ("OY",)), ("oy", ("OY",)), ("au", ("AO",)), ("aw", ("AO",)),
    ("ue", ("UW",)), ("ew", ("UW",)), ("er", ("ER",)), ("ir", ("ER",)), ("ur", ("ER",)),
    ("ar", ("AA", "R")), ("or", ("AO", "R")),
    ("a", ("AE",)), ("b", ("B",)), ("d", ("D",)), ("e", ("EH",)), ("f", ("F",)),
    ("g", ("G",)), ("h", ("HH",)), ("i", ("IH",)), ("j", ("JH",)), ("k", ("K",)),
    ("l", ("L",)), ("m", ("M",)), ("n", ("N",)), ("o", ("AA",)), ("p", ("P",)),
    ("r", ("R",)), ("s", ("S",)), ("t", ("T",)), ("u", ("AH",)), ("v", ("V",)),
    ("w", ("W",)), ("x", ("K", "S")), ("z", ("Z",)),
)  # fmt: skip
_DIGIT_PHONES = (
    "Z IY R OW|W AH N|T UW|TH R IY|F AO R|F AY V|S IH K S|S EH V AH N|EY T|N AY N".split("|")
)


def letter_to_sound(word: str) -> list[str]:
    """A rough ARPAbet guess from the spelling ("nivea" -> N IH V IY AE)."""
    w = re.sub(r"[^a-z0-9]", "", word.lower())
    if len(w) > 2 and w.endswith("e") and w[-2] not in "aeiouy":
        w = w[:-1]  # silent final e: "cake"
    phones: list[str] = []
    i = 0
    while i < len(w):
        ch = w[i]
        if ch.isdigit():
            phones.extend(_DIGIT_PHONES[int(ch)].split())
            i += 1
            continue
        if ch == "c":  # soft before e, i, y
            phones.append("S" if w[i + 1 : i + 2] in ("e", "i", "y") else "K")
            i += 1
            continue
        if ch == "y":  # a consonant at the start, a vowel elsewhere
            phones.append("Y" if i == 0 else "IY")
            i += 1
            continue
        for spelling, sound in _LTS:
            if w.startswith(spelling, i):
                if not (phones and len(sound) == 1 and phones[-1] == sound[0]):  # "ll", "ss"
                    phones.extend(sound)
                i += len(spelling)
                break
        else:
            i += 1
    return phones or ["AH"]


# --- the public entry ------------------------------------------------------------------------


def possessive(phones: Sequence[str]) -> list[str]:
    """ "luis" -> "luis's": IH Z after a sibilant, S after a voiceless sound, Z otherwise."""
    last = phones[-1] if phones else ""
    if last in _SIBILANTS:
        return [*phones, "IH", "Z"]
    return [*phones, "S" if last in _VOICELESS else "Z"]


def pronounce(words: Iterable[str], lookup: Lookup, voice: str = "en-us") -> dict[str, str]:
    """Phones (space-separated ARPAbet) for each word that `lookup` does not know.

    Words `lookup` knows are left out of the result. Possessives of known words are derived
    from the base word; the rest come from espeak-ng, else from `letter_to_sound`.
    """
    missing = [w for w in dict.fromkeys(words) if w and lookup(w) is None]
    out: dict[str, str] = {}
    rest: list[str] = []
    for w in missing:
        base = w[:-2] if w.endswith("'s") else None
        known = lookup(base) if base else None
        if known:
            out[w] = " ".join(possessive(known.split()))
        else:
            rest.append(w)
    ipa = espeak_ipa(rest, voice) if rest else None
    for i, w in enumerate(rest):
        phones = ipa_to_arpabet(ipa[i]) if ipa is not None else []
        if not phones:
            phones = letter_to_sound(w)
            log.info("letter-to-sound pronunciation for %r: %s", w, " ".join(phones))
        out[w] = " ".join(p for p in phones if p in ARPABET)
    return out
