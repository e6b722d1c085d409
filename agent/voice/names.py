"""Things a person may teach by voice before the memory knows them ("this is my umbrella").

The recogniser can only hear words of its grammar, so a teach by voice needs the new name in
advance. This is the list of common personal household things; a name outside it (and outside
the memory) has to be typed once, after which it is in the memory and can be said.
"""

from __future__ import annotations

TEACHABLE_NAMES: tuple[str, ...] = (
    "backpack", "bag", "book", "bottle", "bowl", "brush", "cap", "charger", "coffee mug",
    "comb", "cup", "diary", "earphones", "glasses", "glasses case", "gloves", "hairbrush",
    "hand cream", "handbag", "hat", "headphones", "inhaler", "jar", "key ring", "keys",
    "laptop", "lipstick", "medicine", "mobile", "mug", "notebook", "pen", "pencil case",
    "phone", "pills", "plate", "purse", "reading glasses", "remote", "ring", "scarf",
    "sleeping pills", "spectacles", "sunglasses", "tablet", "tea mug", "tennis ball",
    "toothbrush", "toothpaste", "towel", "tv remote", "umbrella", "vitamins", "wallet",
    "watch", "water bottle",
)  # fmt: skip
