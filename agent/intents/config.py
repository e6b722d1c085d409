"""Every threshold of intent parsing, in one place, with where its value comes from.

The semantic thresholds were calibrated on tests/agent/intents_table.yaml with the shipped
MiniLM encoder (skills.text); the table test fails if a change here costs accuracy.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class IntentConfig:
    # Input checks.
    max_chars: int = 500  # longer is `invalid` ("too long"): no utterance is a page long
    max_junk_fraction: float = 0.1  # control / replacement / unassigned characters vs all
    min_junk: int = 3  # fewer junk characters are just stripped ("get my\x00 wallet")
    min_letter_fraction: float = 0.4  # letters among non-space characters ("!!!?" is junk)

    # Key-verb typos ("brng", "gte", "whre"): edits allowed by word length.
    typo_min_len: int = 3  # shorter words are never corrected
    typo_two_edits_len: int = 7  # from this length two edits are allowed

    # Object matching.
    fuzzy_min_ratio: float = 0.8  # difflib ratio; "walet"/"wallet" is 0.91, "mug"/"rug" 0.67
    fuzzy_word_ratio: float = 0.8  # every word's ratio ("pils"/"pills" 0.89, "cup"/"mug" 0.33)
    fuzzy_joined_ratio: float = 0.9  # words split or merged: "housekeys"/"house keys" 1.0
    partial_score: float = 0.9  # score of a head-noun match ("keys" -> "house keys")
    # cosine; on the table, paraphrases score >= 0.68 ("the stuff that helps me sleep"), other
    # objects <= 0.62 ("reading glasses" ~ "glasses case")
    semantic_min: float = 0.65
    # modifiers of one head meaning the same: spectacles/glasses 0.74, home/house 0.80, while
    # tea/coffee 0.62, car/house 0.46 ("car keys" are not the "house keys")
    synonym_min: float = 0.7
    semantic_margin: float = 0.04  # best minus second below this: ambiguous
    tie_margin: float = 0.02  # lexical scores closer than this: ambiguous

    # Intent fallback (nearest prototypes).
    intent_top_k: int = 3  # prototypes averaged per kind
    intent_min: float = 0.55  # cosine below this: `unknown`
    intent_margin: float = 0.02  # best kind minus runner-up below this: `unknown`


DEFAULT_CONFIG = IntentConfig()
