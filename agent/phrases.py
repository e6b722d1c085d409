"""How the agent puts things into words: where an object stands, which one is which, help."""

from __future__ import annotations

import math

import numpy as np

HELP = """Here is what you can say:

* **Teach** — put a thing on the show spot and say *"this is my sleeping pills"*, or describe
  it: *"the blue mug on the left is my coffee mug"*.
* **Fetch** — *"bring me my wallet"*, *"get the pills I take at night"*, *"hand me Sam's phone"*.
* **Ask** — *"where is my wallet?"*, *"do you see my keys?"*, *"what is this?"*,
  *"which one is mine?"*, *"what do you know about my glasses case?"*
* **Memory** — *"what do you know?"*, *"forget my wallet"*, *"rename my mug to coffee mug"*.
* **Correct me** — *"no, that's not my wallet — it's the other one"*.
* **Who is talking** — *"this is Anna"*.
* **Stop** — *"stop"* halts the arm at once.
"""

_HUES = (  # hue [deg] -> name, for saturated colours
    (15, "red"), (40, "orange"), (70, "yellow"), (165, "green"), (255, "blue"),
    (290, "purple"), (340, "pink"), (361, "red"),
)  # fmt: skip


def colour_word(geometry_row: np.ndarray) -> str:
    """A colour name from the grounder's colour features (see skills.ground.geometry_features)."""
    cos_h, sin_h, sat, val = (float(v) for v in geometry_row[12:16])
    if sat < 0.22:
        return "white" if val > 0.62 else "grey" if val > 0.3 else "black"
    hue = math.degrees(math.atan2(sin_h, cos_h)) % 360
    if 15 <= hue < 45 and val < 0.55:
        return "brown"
    return next(name for limit, name in _HUES if hue < limit)


def place_words(x: float, y: float) -> str:
    """Where on the table (camera's view: +y = left, small x = front)."""
    side = "on the left" if y > 0.1 else "on the right" if y < -0.1 else "in the middle"
    depth = "at the front" if x < 0.22 else "at the back" if x > 0.4 else ""
    return f"{side}{' ' + depth if depth else ''}"


def describe_proposal(obs, i: int, others: list[int]) -> str:
    """Words that tell proposal i from `others`: its colour if that differs, else its place."""
    geo = np.asarray(obs.features.geometry)
    mine = colour_word(geo[i])
    if all(colour_word(geo[j]) != mine for j in others):
        return f"the {mine} one"
    c = obs.proposals[i].centroid
    cs = [obs.proposals[j].centroid for j in others]
    if all(abs(c[1] - o[1]) > 0.04 for o in cs):
        if all(c[1] > o[1] for o in cs):
            return "the one on the left"
        if all(c[1] < o[1] for o in cs):
            return "the one on the right"
    if all(c[0] < o[0] for o in cs):
        return "the one in front"
    if all(c[0] > o[0] for o in cs):
        return "the one at the back"
    return f"the one {place_words(c[0], c[1])}"


def teach_summary(whose: str, name: str, found: int, tables: int) -> str:
    """The reply that ends a teach: in how many of the Reminiscence's pictures the object was
    found (`whose` is `owner_phrase`'s "your" or "Sam's")."""
    if not tables:
        return (f"Got it — I've learned {whose} {name}. I have no pictures of the home yet; "
                "I'll look for it in them as I take them.")  # fmt: skip
    if not found:  # no picture showed it surely (look-alikes, or it is in none of them)
        mine = "yours" if whose == "your" else whose
        return (
            f"Got it — I've learned {whose} {name}. I couldn't pick it out for sure in my "
            f"{tables} pictures, so when I'm unsure which one is {mine}, I'll ask."
        )
    tail = ""
    if tables < 400:
        tail = f" I've looked at {tables} pictures so far — I'll keep learning it as I see more."
    return f"Got it — I found {whose} {name} in {found} of my {tables} pictures.{tail}"


def owner_phrase(owner: str, speaker: str) -> str:
    """ "your" when the owner is the speaker, else "Sam's"."""
    return "your" if owner.lower() == speaker.lower() else f"{owner}'s"
