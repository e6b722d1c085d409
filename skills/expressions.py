"""Generic referring expressions, GVCCI-style: "the red mug on the left", "the object in front".

Given the objects of one scene with their attributes (a category noun, a colour name, where
they stand), write expressions that pick out exactly one of them, and a few about objects
that are not there (their right answer is "not here"). The attributes come from whoever
labels the scene: for the generic pre-training they are the simulation's labels of
*pre-training* households only; nothing here knows where they came from.

Spatial words follow the camera's (the robot's) view: "left" is the image's left (world +y),
"in front" is nearer the camera (smaller x), "behind" farther.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

# Other words people use for each category noun.
SYNONYMS: dict[str, tuple[str, ...]] = {
    "bottle": ("bottle", "water bottle", "drink bottle"),
    "pill bottle": ("pill bottle", "medicine bottle", "pill container", "pills"),
    "mug": ("mug", "coffee mug", "cup"),
    "cup": ("cup", "paper cup", "beaker"),
    "wallet": ("wallet", "purse"),
    "phone": ("phone", "cell phone", "smartphone", "mobile"),
    "remote": ("remote", "remote control", "tv remote"),
    "glasses case": ("glasses case", "spectacle case", "case"),
    "book": ("book", "paperback"),
    "tennis ball": ("tennis ball", "ball"),
    "toothbrush": ("toothbrush", "brush"),
    "cosmetics tube": ("tube", "cream tube", "lotion", "cosmetics tube"),
    "keys": ("keys", "key ring", "bunch of keys"),
    "box": ("box", "carton", "package"),
    "can": ("can", "soda can", "tin"),
    "sponge": ("sponge", "scrubber"),
    "jar": ("jar", "glass jar"),
}


PLACES = {
    "left": "on the left",
    "right": "on the right",
    "front": "in front",
    "back": "at the back",
}


@dataclass(frozen=True)
class SceneObject:
    """One object as the expression writer sees it."""

    noun: str  # category noun, e.g. "pill bottle"
    colour: str  # main colour name, e.g. "white"
    x: float  # [m] world frame (camera looks along +x)
    y: float  # [m] (+y = image left)


@dataclass(frozen=True)
class Expression:
    text: str
    target: int  # index into the scene's objects, or -1 for "not here"
    kind: str  # "category", "colour", "spatial", "relation", "absent"


def _synonym(noun: str, rng: np.random.Generator) -> str:
    options = SYNONYMS.get(noun, (noun,))
    # The plain noun half the time, so the canonical word is always well represented.
    return noun if rng.random() < 0.5 else options[int(rng.integers(len(options)))]


def _extreme(objs: Sequence[SceneObject], idx: Sequence[int], axis: str) -> dict[str, int]:
    """Which of `idx` is leftmost / rightmost / frontmost / backmost, when clearly so."""
    out: dict[str, int] = {}
    if len(idx) < 2:
        return out
    vals = np.array([objs[i].y if axis == "y" else objs[i].x for i in idx])
    order = np.argsort(vals)
    gap = 0.04  # [m] the extreme object must stand out by this much
    lo, hi = order[0], order[-1]
    if vals[order[1]] - vals[lo] > gap:
        out["right" if axis == "y" else "front"] = idx[int(lo)]
    if vals[hi] - vals[order[-2]] > gap:
        out["left" if axis == "y" else "back"] = idx[int(hi)]
    return out


def generate(
    objects: Sequence[SceneObject],
    rng: np.random.Generator,
    absent: Sequence[tuple[str, str]] = (),
    per_object: int = 2,
) -> list[Expression]:
    """Unambiguous expressions for the objects of one scene (and `absent` (noun, colour)
    pairs not in it). At most `per_object` expressions per object."""
    out: list[Expression] = []
    nouns = Counter(o.noun for o in objects)
    pairs = Counter((o.colour, o.noun) for o in objects)
    colours = Counter(o.colour for o in objects)
    everything = list(range(len(objects)))
    extremes_all = _extreme(objects, everything, "y") | _extreme(objects, everything, "x")
    for i, o in enumerate(objects):
        cands: list[Expression] = []
        same = [j for j in everything if objects[j].noun == o.noun]
        if nouns[o.noun] == 1:
            cands.append(Expression(f"the {_synonym(o.noun, rng)}", i, "category"))
        if pairs[(o.colour, o.noun)] == 1:
            cands.append(Expression(f"the {o.colour} {_synonym(o.noun, rng)}", i, "colour"))
        if colours[o.colour] == 1:
            cands.append(Expression(f"the {o.colour} object", i, "colour"))
        ext = _extreme(objects, same, "y") | _extreme(objects, same, "x")
        for where, j in ext.items():
            if j == i:
                phrase = PLACES[where]
                cands.append(Expression(f"the {_synonym(o.noun, rng)} {phrase}", i, "spatial"))
        for where, j in extremes_all.items():
            if j == i:
                cands.append(Expression(f"the object {PLACES[where]}", i, "spatial"))
        # Relation to the nearest other object, when that neighbour's noun is unique.
        others = [j for j in everything if j != i]
        if others and nouns[o.noun] == 1:
            d = [np.hypot(objects[j].x - o.x, objects[j].y - o.y) for j in others]
            k = others[int(np.argmin(d))]
            n = objects[k]
            if nouns[n.noun] == 1 and min(d) < 0.2:
                dy, dx = o.y - n.y, o.x - n.x
                if abs(dy) > abs(dx):
                    rel = "left of" if dy > 0 else "right of"
                    text = f"the {_synonym(o.noun, rng)} to the {rel} the {_synonym(n.noun, rng)}"
                else:
                    rel = "behind" if dx > 0 else "in front of"
                    text = f"the {_synonym(o.noun, rng)} {rel} the {_synonym(n.noun, rng)}"
                cands.append(Expression(text, i, "relation"))
                cands.append(Expression(f"the {o.noun} next to the {n.noun}", i, "relation"))
        if cands:
            pick = rng.permutation(len(cands))[:per_object]
            out += [cands[int(p)] for p in pick]
    present = {(o.colour, o.noun) for o in objects}
    for colour, noun in absent:
        if (colour, noun) not in present:
            if noun in nouns:  # the noun is there in another colour: name the colour
                out.append(Expression(f"the {colour} {_synonym(noun, rng)}", -1, "absent"))
            else:
                out.append(Expression(f"the {_synonym(noun, rng)}", -1, "absent"))
    return out
