"""The procedural catalog of household objects: shapes from primitives, a printed texture, words.

Each category has a builder that turns a `Look` (main colour, accent colour, logo mark, printed
text, shape variant) into primitive `Part`s and a `TextureSpec`. Look-alike groups are built
from one reference look and variants that each change exactly one graded cue
(shared/ref/stack-notes.md, section 6):

* ``colour``: the accent colour (stripe, cap, strap, button);
* ``pattern``: the logo mark, about 1.5–2.5 cm (disc, triangle, square, cross, ...);
* ``shape``: cap shape or proportions (the textured body changes size too);
* ``text``: printed text only.

Every variant keeps the group's main colour and noun, so "the white pill bottle" is ambiguous
within a group, as intended. Instance names are ``<category>_<two-digit index>``, groups first.
"""

from __future__ import annotations

import functools
import math
import zlib
from collections.abc import Callable
from dataclasses import dataclass, replace

from world.exceptions import UnknownInstanceError
from world.textures import LOGOS, RGB, Stripe, TextureSpec

SHAPES = ("box", "cylinder", "sphere", "capsule", "ellipsoid")
TEXTURED_SHAPES = ("box", "cylinder", "sphere")  # shapes that objects.py can UV-map
CUES = ("colour", "pattern", "shape", "text")
_SIZE_LEN = {"box": 3, "cylinder": 2, "sphere": 1, "capsule": 2, "ellipsoid": 3}

# Limits every instance must meet (the robot must be able to pick it).
MASS_RANGE = (0.02, 0.6)  # [kg]
FRICTION_RANGE = (0.5, 1.2)
MAX_HEIGHT = 0.25  # [m]
MAX_GRIP_WIDTH = 0.09  # [m] narrowest horizontal size; the Gen3 Lite gripper opens 111 mm

# Colour names a person would use, with the sRGB base colour that is rendered for each.
PALETTE: dict[str, RGB] = {
    "white": (238, 238, 234),
    "black": (28, 28, 30),
    "grey": (128, 130, 134),
    "red": (200, 32, 38),
    "orange": (236, 124, 24),
    "yellow": (240, 204, 36),
    "green": (44, 150, 64),
    "blue": (36, 84, 196),
    "purple": (122, 58, 160),
    "pink": (236, 120, 170),
    "brown": (120, 72, 40),
}
_SHADES: dict[str, RGB] = {  # materials that are not a body colour
    "metal": (176, 178, 184),
    "brass": (190, 160, 80),
    "dark": (42, 34, 30),
    "cream": (236, 230, 210),
    "inner": (214, 214, 210),
}

CATEGORIES = (
    "bottle",
    "pill_bottle",
    "mug",
    "cup",
    "wallet",
    "phone",
    "remote",
    "glasses_case",
    "book",
    "tennis_ball",
    "toothbrush",
    "cosmetics_tube",
    "keys",
    "box",
    "can",
    "sponge",
    "jar",
)
NOUNS = {c: c.replace("_", " ") for c in CATEGORIES} | {"keys": "keys", "box": "box"}


@dataclass(frozen=True)
class Part:
    """One primitive in the object's body frame (origin at the bottom centre, z up).

    MuJoCo geom size conventions [m]: box half sizes, cylinder/capsule (radius, half length),
    sphere (radius,), ellipsoid semi-axes.
    """

    shape: str
    size: tuple[float, ...]
    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    rgba: tuple[float, float, float, float] = (1, 1, 1, 1)
    textured: bool = False  # True: carries the instance texture instead of flat rgba

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ValueError(f"unknown part shape {self.shape!r}; expected one of {SHAPES}")
        if len(self.size) != _SIZE_LEN[self.shape] or min(self.size) <= 0:
            raise ValueError(f"{self.shape} needs {_SIZE_LEN[self.shape]} positive sizes")
        if self.textured and self.shape not in TEXTURED_SHAPES:
            raise ValueError(f"a {self.shape} part cannot be textured ({TEXTURED_SHAPES} can)")

    @property
    def volume(self) -> float:
        """[m³]"""
        s = self.size
        if self.shape == "box":
            return 8 * s[0] * s[1] * s[2]
        if self.shape == "cylinder":
            return math.pi * s[0] ** 2 * 2 * s[1]
        if self.shape == "capsule":
            return math.pi * s[0] ** 2 * 2 * s[1] + 4 / 3 * math.pi * s[0] ** 3
        if self.shape == "sphere":
            return 4 / 3 * math.pi * s[0] ** 3
        return 4 / 3 * math.pi * s[0] * s[1] * s[2]

    @property
    def half_extents(self) -> tuple[float, float, float]:
        """Half sizes of the part's axis-aligned bounding box in the body frame [m]."""
        rot = _quat_to_mat(self.quat)
        s = self.size
        out = []
        for i in range(3):
            row = rot[i]
            if self.shape == "box":
                out.append(sum(abs(row[j]) * s[j] for j in range(3)))
            elif self.shape in ("cylinder", "capsule"):
                radial = s[0] * math.sqrt(max(0.0, 1 - row[2] ** 2))
                cap = s[0] if self.shape == "capsule" else 0.0
                out.append(s[1] * abs(row[2]) + radial + cap)
            elif self.shape == "sphere":
                out.append(s[0])
            else:
                out.append(math.sqrt(sum((row[j] * s[j]) ** 2 for j in range(3))))
        return out[0], out[1], out[2]

    def footprint_radius(self) -> float:
        """Radius of the circle around the body origin (xy) that holds this part [m]."""
        x, y, _ = self.pos
        if self.shape == "box":
            rot = _quat_to_mat(self.quat)
            best = 0.0
            for sx in (-1, 1):
                for sy in (-1, 1):
                    for sz in (-1, 1):
                        c = (sx * self.size[0], sy * self.size[1], sz * self.size[2])
                        px = x + sum(rot[0][j] * c[j] for j in range(3))
                        py = y + sum(rot[1][j] * c[j] for j in range(3))
                        best = max(best, math.hypot(px, py))
            return best
        ex, ey, _ = self.half_extents
        return math.hypot(x, y) + max(ex, ey)


@dataclass(frozen=True)
class Instance:
    """One concrete object of the catalog: geometry, physics, texture and the words for it."""

    name: str
    category: str
    noun: str  # what a person calls it: "pill bottle"
    colour: str  # name of the main body colour, a PALETTE key: "white"
    parts: tuple[Part, ...]
    mass: float  # [kg]
    friction: float  # sliding friction coefficient
    texture: TextureSpec
    lookalike_group: str | None = None
    cue: str | None = None  # what tells it from its group's reference; None for the reference
    accent: str | None = None  # accent colour name (stripe, cap, strap)
    logo: str | None = None  # logo mark printed on it
    label: str = ""  # the main printed text, e.g. "MELATONIN"
    text: tuple[str, ...] = ()  # all printed lines

    def __post_init__(self) -> None:
        if self.category not in CATEGORIES:
            raise ValueError(f"{self.name}: unknown category {self.category!r}")
        if self.colour not in PALETTE:
            raise ValueError(f"{self.name}: colour {self.colour!r} is not in PALETTE")
        if self.cue is not None and (self.cue not in CUES or self.lookalike_group is None):
            raise ValueError(f"{self.name}: cue {self.cue!r} needs a group and one of {CUES}")
        if not MASS_RANGE[0] <= self.mass <= MASS_RANGE[1]:
            raise ValueError(f"{self.name}: mass {self.mass} kg outside {MASS_RANGE}")
        if not FRICTION_RANGE[0] <= self.friction <= FRICTION_RANGE[1]:
            raise ValueError(f"{self.name}: friction {self.friction} outside {FRICTION_RANGE}")
        (x0, y0, z0), (x1, y1, _) = self.bounds
        if self.height > MAX_HEIGHT or min(x1 - x0, y1 - y0) > MAX_GRIP_WIDTH:
            raise ValueError(f"{self.name}: too big to pick ({self.bounds})")
        if abs(z0) > 1e-9:
            raise ValueError(f"{self.name}: the lowest part must touch z = 0, not {z0}")

    @property
    def bounds(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(min, max) corners of the axis-aligned box around every part, body frame [m]."""
        lo = [math.inf] * 3
        hi = [-math.inf] * 3
        for p in self.parts:
            e = p.half_extents
            for i in range(3):
                lo[i] = min(lo[i], p.pos[i] - e[i])
                hi[i] = max(hi[i], p.pos[i] + e[i])
        return (lo[0], lo[1], lo[2]), (hi[0], hi[1], hi[2])

    @property
    def height(self) -> float:
        """Top of the highest part above the resting plane [m]."""
        return self.bounds[1][2]

    @property
    def footprint_radius(self) -> float:
        """Radius of the circle around the origin (xy) that contains every part [m]."""
        return max(p.footprint_radius() for p in self.parts)

    @property
    def half_extents(self) -> tuple[float, float, float]:
        """Half sizes (x, y, z) of a box centred on the origin's vertical axis that holds every
        part, its bottom on the resting plane (its centre is at z = height / 2) [m]."""
        (x0, y0, _), (x1, y1, _) = self.bounds
        return max(-x0, x1), max(-y0, y1), self.height / 2

    @property
    def phrase(self) -> str:
        """The plain description a person would use: "white pill bottle"."""
        return f"{self.colour} {self.noun}"


def catalog() -> dict[str, Instance]:
    """Every instance by name (built on first use, then cached)."""
    return dict(_catalog())


def instance(name: str) -> Instance:
    """One instance by name; `UnknownInstanceError` (a KeyError) lists close matches."""
    cat = _catalog()
    try:
        return cat[name]
    except KeyError:
        raise UnknownInstanceError(name, cat) from None


def lookalike_groups() -> dict[str, tuple[str, ...]]:
    """Group name -> instance names in it, the reference first."""
    return dict(_groups())


@functools.cache
def _groups() -> dict[str, tuple[str, ...]]:
    cat = _catalog()
    groups: dict[str, list[str]] = {}
    for inst in cat.values():
        if inst.lookalike_group is not None:
            groups.setdefault(inst.lookalike_group, []).append(inst.name)
    return {g: tuple(sorted(ns, key=lambda n: cat[n].cue is not None)) for g, ns in groups.items()}


def lookalikes(name: str) -> tuple[str, ...]:
    """The other instances in `name`'s look-alike group (empty if it has none)."""
    inst = instance(name)
    if inst.lookalike_group is None:
        return ()
    return tuple(n for n in _groups()[inst.lookalike_group] if n != name)


# --- building -------------------------------------------------------------------------------


@dataclass(frozen=True)
class Look:
    """What varies between instances of one category."""

    colour: str  # main body colour
    accent: str  # accent colour (stripe, cap, strap, button)
    logo: str | None  # one of LOGOS
    text: tuple[str, ...]
    form: int = 0  # shape variant: 0 default proportions, 1 taller / thinner, 2 other cap / squat


@dataclass(frozen=True)
class Group:
    """A look-alike group: a reference look and variants that each change one cue."""

    name: str
    ref: Look
    variants: tuple[tuple[str, object], ...]  # (cue, new value of that cue)

    def __post_init__(self) -> None:
        if not 3 <= len(self.variants) <= 5:
            raise ValueError(f"group {self.name}: 4-6 members wanted, got {len(self.variants) + 1}")
        for cue, value in self.variants:
            if cue not in CUES:
                raise ValueError(f"group {self.name}: unknown cue {cue!r}; expected {CUES}")
            if _vary(self.ref, cue, value) == self.ref:
                raise ValueError(f"group {self.name}: the {cue} variant equals the reference")


def _vary(ref: Look, cue: str, value: object) -> Look:
    """`ref` with one cue changed: colour -> accent, pattern -> logo, shape -> form, text."""
    if cue == "colour" and isinstance(value, str):
        return replace(ref, accent=value)
    if cue == "pattern" and isinstance(value, str):
        return replace(ref, logo=value)
    if cue == "shape" and isinstance(value, int):
        return replace(ref, form=value)
    if cue == "text" and isinstance(value, tuple):
        return replace(ref, text=value)
    raise ValueError(f"cannot vary {cue!r} to {value!r}")


@functools.cache
def _catalog() -> dict[str, Instance]:
    from world.designs import GROUPS, SINGLES  # the tables import this module's types

    out: dict[str, Instance] = {}
    for category in CATEGORIES:
        looks: list[tuple[Look, str | None, str | None]] = []
        for g in GROUPS.get(category, ()):
            looks.append((g.ref, g.name, None))
            looks.extend((_vary(g.ref, cue, v), g.name, cue) for cue, v in g.variants)
        looks.extend((look, None, None) for look in SINGLES.get(category, ()))
        for i, (look, group, cue) in enumerate(looks, start=1):
            name = f"{category}_{i:02d}"
            out[name] = _make(name, category, look, group, cue)
    return out


def _make(name: str, category: str, look: Look, group: str | None, cue: str | None) -> Instance:
    from world.designs import BUILDERS

    b = BUILDERS[category]
    parts, tex = b.build(look, zlib.crc32(name.encode()))
    volume = sum(p.volume for p in parts)
    mass = round(min(MASS_RANGE[1], max(MASS_RANGE[0], b.density * volume)), 3)
    return Instance(
        name=name,
        category=category,
        noun=NOUNS[category],
        colour=look.colour,
        parts=parts,
        mass=mass,
        friction=b.friction,
        texture=tex,
        lookalike_group=group,
        cue=cue,
        accent=look.accent,
        logo=look.logo,
        label=look.text[0] if look.text else "",
        text=look.text,
    )


@dataclass(frozen=True)
class Builder:
    """How one category is made: geometry + texture from a look, and its material."""

    build: Callable[[Look, int], tuple[tuple[Part, ...], TextureSpec]]
    density: float  # effective [kg/m³] over the parts' volume (contents included)
    friction: float


def rgba(name: str, alpha: float = 1.0) -> tuple[float, float, float, float]:
    """RGBA in [0, 1] of a palette colour or a shade name."""
    r, g, b = PALETTE.get(name) or _SHADES[name]
    return (r / 255, g / 255, b / 255, alpha)


def rgb(name: str) -> RGB:
    """sRGB of a palette colour or a shade name."""
    return PALETTE.get(name) or _SHADES[name]


def ink(colour: str) -> RGB:
    """A print colour that reads on `colour`: near-black on light, near-white on dark."""
    r, g, b = rgb(colour)
    return (24, 24, 24) if 0.299 * r + 0.587 * g + 0.114 * b > 110 else (245, 245, 245)


def _quat_to_mat(q: tuple[float, float, float, float]) -> list[list[float]]:
    w, x, y, z = q
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]


__all__ = [
    "CATEGORIES",
    "CUES",
    "LOGOS",
    "PALETTE",
    "Builder",
    "Instance",
    "Look",
    "Part",
    "Stripe",
    "catalog",
    "instance",
    "lookalike_groups",
    "lookalikes",
]
