"""Category designs of the catalog: how each kind of object is built from primitives, and the
looks (colours, logos, printed text, shape variants) of its instances and look-alike groups.

Sizes are in metres, in the object's body frame (origin at the bottom centre of its resting
pose, z up). `world.catalog` turns these tables into `Instance`s; nothing here runs at import
beyond defining constants.
"""

from __future__ import annotations

import math

from world.catalog import Builder, Group, Look, Part, ink, rgb, rgba
from world.textures import Stripe, TextureSpec

Parts = tuple[Part, ...]


def _cyl(
    r: float,
    h: float,
    z0: float,
    colour: str,
    textured: bool = False,
    x: float = 0.0,
    y: float = 0.0,
) -> Part:
    """An upright cylinder of radius r and height h whose bottom is at z0."""
    return Part("cylinder", (r, h / 2), (x, y, z0 + h / 2), rgba=rgba(colour), textured=textured)


def _box(
    sx: float,
    sy: float,
    sz: float,
    x: float,
    y: float,
    z0: float,
    colour: str,
    textured: bool = False,
    yaw: float = 0.0,
) -> Part:
    """A box of full sizes (sx, sy, sz) centred on (x, y), bottom at z0, turned by yaw [rad]."""
    quat = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
    return Part("box", (sx / 2, sy / 2, sz / 2), (x, y, z0 + sz / 2), quat, rgba(colour), textured)


def _wrap(
    look: Look,
    seed: int,
    r: float,
    h: float,
    *,
    stripes: tuple[tuple[float, float], ...] = (),
    print_z: float | None = None,
    text_h: float = 0.009,
) -> TextureSpec:
    """A label around a cylinder: accent stripes at (centre, width) heights, logo + text."""
    return TextureSpec(
        layout="wrap",
        dims=(2 * math.pi * r, h),
        base=rgb(look.colour),
        seed=seed,
        stripes=tuple(Stripe(c, w, rgb(look.accent)) for c, w in stripes),
        text=look.text,
        text_height=text_h,
        text_rgb=ink(look.colour),
        logo=look.logo,
        logo_rgb=ink(look.colour),
        print_centre=print_z,
    )


def _net(
    look: Look,
    seed: int,
    dims: tuple[float, float, float],
    *,
    stripes: tuple[tuple[float, float], ...] = (),
    text_h: float = 0.009,
    side_text: bool = False,
    noise: float = 0.0,
    logo_size: float = 0.018,
) -> TextureSpec:
    """A print on a box: accent ribbons at (y centre, width), logo + text on the top face."""
    return TextureSpec(
        layout="box",
        dims=dims,
        base=rgb(look.colour),
        seed=seed,
        stripes=tuple(Stripe(c, w, rgb(look.accent)) for c, w in stripes),
        text=look.text,
        text_height=text_h,
        text_rgb=ink(look.colour),
        logo=look.logo,
        logo_size=logo_size,
        logo_rgb=ink(look.colour),
        side_text=side_text,
        noise=noise,
    )


# --- builders, one per category ---------------------------------------------------------------


def _bottle(look: Look, seed: int) -> tuple[Parts, TextureSpec]:
    """Water/soda bottle: body + shoulder + neck + cap."""
    r, h = ((0.033, 0.15), (0.029, 0.17), (0.036, 0.125))[look.form]
    parts = (
        _cyl(r, h, 0.0, look.colour, textured=True),
        _cyl(0.72 * r, 0.018, h, look.colour),
        _cyl(0.013, 0.022, h + 0.018, "white"),
        _cyl(0.015, 0.016, h + 0.04, look.accent),
    )
    return parts, _wrap(look, seed, r, h, stripes=((0.75 * h, 0.012),), print_z=0.45 * h)


def _pill_bottle(look: Look, seed: int) -> tuple[Parts, TextureSpec]:
    """Pill bottle: body + cap (form 1: taller and thinner; form 2: squat, flat wide cap)."""
    r, h, cap_r, cap_h = (
        (0.022, 0.075, 0.0235, 0.02),
        (0.019, 0.09, 0.0205, 0.022),
        (0.025, 0.066, 0.0265, 0.011),
    )[look.form]
    parts = (
        _cyl(r, h, 0.0, look.colour, textured=True),
        _cyl(cap_r, cap_h, h, look.accent),
    )
    tex = _wrap(look, seed, r, h, stripes=((h - 0.007, 0.008),), print_z=0.42 * h, text_h=0.008)
    return parts, tex


def _mug(look: Look, seed: int) -> tuple[Parts, TextureSpec]:
    """Mug: body + dark inside + a C-shaped handle of three boxes on +x."""
    r, h = ((0.04, 0.095), (0.036, 0.11), (0.044, 0.082))[look.form]
    top, bottom = h - 0.018, 0.02
    parts = (
        _cyl(r, h, 0.0, look.colour, textured=True),
        _cyl(r - 0.005, 0.002, h, "dark"),
        _box(0.024, 0.014, 0.01, r + 0.008, 0.0, top - 0.01, look.colour),
        _box(0.024, 0.014, 0.01, r + 0.008, 0.0, bottom, look.colour),
        _box(0.01, 0.014, top - bottom, r + 0.017, 0.0, bottom, look.colour),
    )
    return parts, _wrap(look, seed, r, h, stripes=((h - 0.012, 0.008),), print_z=0.45 * h)


def _cup(look: Look, seed: int) -> tuple[Parts, TextureSpec]:
    """Plastic cup: body + accent rim + light inside."""
    r, h = ((0.035, 0.09), (0.031, 0.11), (0.04, 0.07))[look.form]
    parts = (
        _cyl(r, h - 0.006, 0.0, look.colour, textured=True),
        _cyl(r + 0.0015, 0.006, h - 0.006, look.accent),
        _cyl(r - 0.003, 0.001, h, "inner"),
    )
    return parts, _wrap(look, seed, r, h - 0.006, stripes=((0.012, 0.006),))


def _wallet(look: Look, seed: int) -> tuple[Parts, TextureSpec]:
    """Wallet lying flat: body + accent strap over the +x edge + snap button."""
    x, y, z = ((0.105, 0.085, 0.02), (0.12, 0.075, 0.016), (0.09, 0.08, 0.026))[look.form]
    parts = (
        _box(x, y, z, 0.0, 0.0, 0.0, look.colour, textured=True),
        _box(0.03, 0.034, 0.003, x / 2 - 0.015, 0.0, z, look.accent),
        _cyl(0.0055, 0.002, z + 0.003, "metal", x=x / 2 - 0.012),
    )
    return parts, _net(look, seed, (x, y, z), stripes=((-y / 2 + 0.008, 0.004),))


def _phone(look: Look, seed: int) -> tuple[Parts, TextureSpec]:
    """Phone lying screen down: case back (printed) + camera bump + lens."""
    x, y, z = ((0.074, 0.15, 0.009), (0.078, 0.163, 0.009), (0.07, 0.14, 0.011))[look.form]
    cx, cy = -x / 2 + 0.018, y / 2 - 0.018
    bump = (
        _cyl(0.013, 0.002, z, "dark", x=cx, y=cy)
        if look.form == 2
        else _box(0.026, 0.026, 0.002, cx, cy, z, "dark")
    )
    parts = (
        _box(x, y, z, 0.0, 0.0, 0.0, look.colour, textured=True),
        bump,
        _cyl(0.005, 0.0015, z + 0.002, "black", x=cx, y=cy),
    )
    return parts, _net(look, seed, (x, y, z), stripes=((-0.045, 0.01),), text_h=0.008)


def _remote(look: Look, seed: int) -> tuple[Parts, TextureSpec]:
    """TV remote lying flat: body + accent power button + d-pad + keypad."""
    x, y, z = ((0.048, 0.19, 0.022), (0.04, 0.2, 0.018), (0.054, 0.16, 0.025))[look.form]
    parts = (
        _box(x, y, z, 0.0, 0.0, 0.0, look.colour, textured=True),
        _cyl(0.0055, 0.003, z, look.accent, y=y / 2 - 0.014),
        _cyl(0.013, 0.003, z, "grey", y=y / 2 - 0.05),
        _box(0.7 * x, 0.05, 0.002, 0.0, -y / 2 + 0.04, z, "grey"),
    )
    return parts, _net(look, seed, (x, y, z), stripes=((y / 2 - 0.028, 0.004),), text_h=0.008)


def _glasses_case(look: Look, seed: int) -> tuple[Parts, TextureSpec]:
    """Glasses case lying flat: printed middle box, round ends, accent clasp on -y."""
    x, y, z = ((0.11, 0.06, 0.04), (0.12, 0.05, 0.034), (0.1, 0.066, 0.046))[look.form]
    parts = (
        _box(x, y, z, 0.0, 0.0, 0.0, look.colour, textured=True),
        # The round ends sit 0.8 mm lower so their tops do not flicker against the print.
        _cyl(y / 2, z - 0.0008, 0.0, look.colour, x=-x / 2),
        _cyl(y / 2, z - 0.0008, 0.0, look.colour, x=x / 2),
        _box(0.016, 0.004, 0.012, 0.0, -y / 2 - 0.0015, z - 0.016, look.accent),
    )
    return parts, _net(look, seed, (x, y, z), stripes=((-0.4 * y, 0.004),), text_h=0.008)


def _book(look: Look, seed: int) -> tuple[Parts, TextureSpec]:
    """Pocket book lying flat: bottom cover + cream pages + printed top cover + spine."""
    x, y, t = ((0.088, 0.135, 0.022), (0.089, 0.14, 0.032), (0.082, 0.128, 0.014))[look.form]
    c = 0.0015  # cover thickness
    # The spine stands 0.3 mm proud of the covers' edge and 0.4 mm below the top cover, so no
    # two faces of different colour share a plane (they would flicker).
    parts = (
        _box(x, y, c, 0.0, 0.0, 0.0, look.colour),
        _box(x - 0.006, y - 0.004, t - 2 * c, 0.001, 0.0, c, "cream"),
        _box(x, y, c, 0.0, 0.0, t - c, look.colour, textured=True),
        _box(0.003, y, t - 0.0004, -x / 2 + 0.0012, 0.0, 0.0, look.colour),
    )
    return parts, _net(look, seed, (x, y, c), stripes=((-0.035, 0.012),), text_h=0.01)


def _tennis_ball(look: Look, seed: int) -> tuple[Parts, TextureSpec]:
    """Tennis ball: one felt sphere with a seam."""
    r = 0.0335
    tex = TextureSpec(
        layout="sphere",
        dims=(r,),
        base=rgb(look.colour),
        seed=seed,
        text=look.text,
        text_height=0.007,
        text_rgb=ink(look.colour),
        logo=look.logo,
        logo_size=0.012,
        logo_rgb=ink(look.colour),
        noise=8.0,
        seam_rgb=rgb("white") if look.colour != "white" else rgb(look.accent),
    )
    return (Part("sphere", (r,), (0.0, 0.0, r), rgba=rgba(look.colour), textured=True),), tex


def _toothbrush(look: Look, seed: int) -> tuple[Parts, TextureSpec]:
    """Toothbrush lying flat along x: printed handle + neck + head + bristles on top."""
    hx, hy, hz = ((0.15, 0.017, 0.012), (0.15, 0.021, 0.015), (0.16, 0.013, 0.01))[look.form]
    length = hx + 0.03 + 0.026
    x0 = -length / 2
    parts = (
        _box(hx, hy, hz, x0 + hx / 2, 0.0, 0.0, look.colour, textured=True),
        _box(0.03, 0.008, 0.007, x0 + hx + 0.015, 0.0, 0.0, look.colour),
        _box(0.026, 0.013, 0.007, x0 + hx + 0.043, 0.0, 0.0, look.colour),
        _box(0.022, 0.011, 0.011, x0 + hx + 0.043, 0.0, 0.007, "white"),
    )
    # The handle is ~17 mm wide: a 15 mm logo and a thin stripe keep the body colour dominant.
    tex = _net(look, seed, (hx, hy, hz), stripes=((0.0, 0.003),), text_h=0.007, logo_size=0.015)
    return parts, tex


def _cosmetics_tube(look: Look, seed: int) -> tuple[Parts, TextureSpec]:
    """Tube standing on its cap: cap + printed body + crimped end (form 2: flip-top cap)."""
    r, h, cap_r = ((0.02, 0.11, 0.016), (0.017, 0.125, 0.014), (0.022, 0.1, 0.0))[look.form]
    cap_h = 0.02
    cap = (
        _box(0.036, 0.026, cap_h, 0.0, 0.0, 0.0, look.accent)
        if look.form == 2
        else _cyl(cap_r, cap_h, 0.0, look.accent)
    )
    parts = (
        cap,
        _cyl(r, h, cap_h, look.colour, textured=True),
        _box(2 * r + 0.004, 0.008, 0.012, 0.0, 0.0, cap_h + h, look.colour),
    )
    return parts, _wrap(look, seed, r, h, stripes=((0.012, 0.006),), print_z=0.55 * h)


def _keys(look: Look, seed: int) -> tuple[Parts, TextureSpec]:
    """Keys lying flat: a printed leather fob (base plate), a ring and two flat keys on it."""
    x, y, z = 0.07, 0.04, 0.004
    parts = (
        _box(x, y, z, 0.0, 0.0, 0.0, look.colour, textured=True),
        _cyl(0.012, 0.0025, z, "metal", x=-0.022),
        _box(0.045, 0.016, 0.002, 0.0, 0.007, z, "metal", yaw=0.2),
        _box(0.045, 0.016, 0.002, 0.0, -0.007, z + 0.0004, look.accent, yaw=-0.2),  # on top
    )
    return parts, _net(look, seed, (x, y, z), text_h=0.007)


def _box_item(look: Look, seed: int) -> tuple[Parts, TextureSpec]:
    """Small printed carton (tea, pills, a gift box) + a tuck flap on top."""
    x, y, z = ((0.07, 0.11, 0.05), (0.08, 0.08, 0.08), (0.085, 0.14, 0.035))[look.form]
    parts = (
        _box(x, y, z, 0.0, 0.0, 0.0, look.colour, textured=True),
        _box(x, 0.015, 0.0015, 0.0, -y / 2 + 0.0075, z, look.accent),
    )
    tex = _net(look, seed, (x, y, z), stripes=((0.6 * y / 2, 0.012),), text_h=0.011, side_text=True)
    return parts, tex


def _can(look: Look, seed: int) -> tuple[Parts, TextureSpec]:
    """Drink can: metal bottom rim + printed body + metal top rim + pull tab."""
    r, h = ((0.033, 0.11), (0.029, 0.135), (0.034, 0.085))[look.form]
    parts = (
        _cyl(r - 0.003, 0.006, 0.0, "metal"),
        _cyl(r, h, 0.006, look.colour, textured=True),
        _cyl(r - 0.003, 0.006, h + 0.006, "metal"),
        _box(0.018, 0.01, 0.001, 0.006, 0.0, h + 0.012, "metal"),
    )
    stripes = ((0.2 * h, 0.01), (0.8 * h, 0.006))
    return parts, _wrap(look, seed, r, h, stripes=stripes, text_h=0.012)


def _sponge(look: Look, seed: int) -> tuple[Parts, TextureSpec]:
    """Kitchen sponge: foam block (printed, speckled) + accent scrub layer on top."""
    x, y, z = 0.09, 0.06, 0.022
    parts = (
        _box(x, y, z, 0.0, 0.0, 0.0, look.colour, textured=True),
        _box(x, y, 0.006, 0.0, 0.0, z, look.accent),
    )
    return parts, _net(look, seed, (x, y, z), text_h=0.007, side_text=True, noise=10.0)


def _jar(look: Look, seed: int) -> tuple[Parts, TextureSpec]:
    """Jar: printed body + neck + accent lid."""
    r, h = ((0.037, 0.085), (0.033, 0.105), (0.042, 0.065))[look.form]
    parts = (
        _cyl(r, h, 0.0, look.colour, textured=True),
        _cyl(r - 0.004, 0.004, h, "inner"),
        _cyl(r + 0.002, 0.016, h + 0.004, look.accent),
    )
    return parts, _wrap(look, seed, r, h, stripes=((0.85 * h, 0.008),), text_h=0.01)


BUILDERS: dict[str, Builder] = {
    "bottle": Builder(_bottle, density=850.0, friction=0.7),
    "pill_bottle": Builder(_pill_bottle, density=480.0, friction=0.8),
    "mug": Builder(_mug, density=640.0, friction=0.8),
    "cup": Builder(_cup, density=150.0, friction=0.7),
    "wallet": Builder(_wallet, density=520.0, friction=0.9),
    "phone": Builder(_phone, density=1800.0, friction=0.8),
    "remote": Builder(_remote, density=600.0, friction=0.8),
    "glasses_case": Builder(_glasses_case, density=250.0, friction=0.8),
    "book": Builder(_book, density=700.0, friction=0.7),
    "tennis_ball": Builder(_tennis_ball, density=370.0, friction=0.9),
    "toothbrush": Builder(_toothbrush, density=700.0, friction=0.8),
    "cosmetics_tube": Builder(_cosmetics_tube, density=550.0, friction=0.7),
    "keys": Builder(_keys, density=3000.0, friction=0.9),
    "box": Builder(_box_item, density=380.0, friction=0.7),
    "can": Builder(_can, density=900.0, friction=0.6),
    "sponge": Builder(_sponge, density=160.0, friction=1.1),
    "jar": Builder(_jar, density=1000.0, friction=0.7),
}


# --- looks --------------------------------------------------------------------------------------


def _g(name: str, ref: Look, *variants: tuple[str, object]) -> Group:
    return Group(name, ref, variants)


def _l(colour: str, accent: str, logo: str | None, *text: str, form: int = 0) -> Look:
    return Look(colour, accent, logo, text, form)


# Look-alike groups. The first ten are meant for the evaluation homes, the rest for pre-training;
# the household files decide (and a test checks the two sets of homes share no instance).
GROUPS: dict[str, tuple[Group, ...]] = {
    "pill_bottle": (
        _g(
            "white_pill_bottles",
            _l("white", "blue", "disc", "MELATONIN", "3 mg · 60 tablets"),
            ("colour", "red"),
            ("colour", "green"),
            ("pattern", "triangle"),
            ("shape", 1),
            ("text", ("ZOLPIDEM", "10 mg · 30 tablets")),
        ),
        _g(
            "orange_pill_bottles",
            _l("orange", "white", "cross", "IBUPROFEN", "200 mg"),
            ("colour", "black"),
            ("pattern", "ring"),
            ("pattern", "star"),
            ("shape", 2),
            ("text", ("ASPIRIN", "81 mg")),
        ),
    ),
    "mug": (
        _g(
            "white_mugs",
            _l("white", "red", "star", "GOOD MORNING"),
            ("colour", "blue"),
            ("pattern", "ring"),
            ("pattern", "square"),
            ("shape", 1),
            ("text", ("BEST DAD",)),
        ),
        _g(
            "black_mugs",
            _l("black", "yellow", "star", "COFFEE"),
            ("colour", "green"),
            ("pattern", "zigzag"),
            ("shape", 2),
            ("text", ("OFFICE",)),
        ),
    ),
    "can": (
        _g(
            "red_cans",
            _l("red", "white", "bars", "COLA", "classic"),
            ("colour", "yellow"),
            ("pattern", "zigzag"),
            ("shape", 1),
            ("text", ("COLA", "zero")),
        ),
        _g(
            "grey_cans",
            _l("grey", "blue", "triangle", "FIZZ"),
            ("colour", "orange"),
            ("pattern", "disc"),
            ("shape", 2),
            ("text", ("SELTZER",)),
        ),
    ),
    "cosmetics_tube": (
        _g(
            "white_tubes",
            _l("white", "purple", "disc", "HAND CREAM", "shea"),
            ("colour", "pink"),
            ("pattern", "cross"),
            ("shape", 2),
            ("text", ("FACE CREAM", "SPF 30")),
        ),
        _g(
            "pink_tubes",
            _l("pink", "white", "star", "LIP BALM"),
            ("colour", "purple"),
            ("pattern", "square"),
            ("shape", 1),
        ),
    ),
    "book": (
        _g(
            "blue_books",
            _l("blue", "yellow", "square", "NOTES"),
            ("colour", "red"),
            ("pattern", "triangle"),
            ("shape", 1),
            ("text", ("RECIPES",)),
        ),
        _g(
            "green_books",
            _l("green", "white", "ring", "ATLAS"),
            ("colour", "black"),
            ("pattern", "zigzag"),
            ("text", ("POEMS",)),
        ),
    ),
    "wallet": (
        _g(
            "black_wallets",
            _l("black", "brown", "ring", "ATLAS"),
            ("colour", "red"),
            ("pattern", "bars"),
            ("shape", 1),
            ("text", ("NOMAD",)),
        ),
    ),
    "phone": (
        _g(
            "black_phones",
            _l("black", "grey", "disc", "NOVA"),
            ("colour", "blue"),
            ("pattern", "square"),
            ("shape", 2),
            ("text", ("ORBIT",)),
        ),
    ),
    "glasses_case": (
        _g(
            "brown_glasses_cases",
            _l("brown", "yellow", "ring", "OPTIK"),
            ("colour", "green"),
            ("pattern", "star"),
            ("shape", 1),
        ),
        _g(
            "black_glasses_cases",
            _l("black", "grey", "square", "VISTA"),
            ("colour", "red"),
            ("pattern", "disc"),
            ("shape", 2),
        ),
    ),
    "remote": (
        _g(
            "black_remotes",
            _l("black", "red", "triangle", "TV"),
            ("colour", "green"),
            ("pattern", "cross"),
            ("text", ("AUDIO",)),
        ),
    ),
    "toothbrush": (
        _g(
            "blue_toothbrushes",
            _l("blue", "white", "disc", "SMILE"),
            ("colour", "yellow"),
            ("pattern", "bars"),
            ("shape", 2),
        ),
    ),
    "bottle": (
        _g(
            "blue_bottles",
            _l("blue", "white", "ring", "SPRING WATER"),
            ("colour", "red"),
            ("pattern", "triangle"),
            ("shape", 1),
        ),
    ),
    "box": (
        _g(
            "white_boxes",
            _l("white", "red", "cross", "TEA", "green"),
            ("colour", "green"),
            ("pattern", "star"),
            ("text", ("TEA", "mint")),
        ),
    ),
    "jar": (
        _g(
            "red_jars",
            _l("red", "yellow", "disc", "JAM", "strawberry"),
            ("colour", "white"),
            ("pattern", "bars"),
            ("shape", 2),
        ),
    ),
}

# Instances without look-alikes, numbered after the groups of their category.
SINGLES: dict[str, tuple[Look, ...]] = {
    "bottle": (
        _l("green", "white", "star", "LIME SODA"),
        _l("white", "blue", "disc", "MILK", form=2),
        _l("orange", "black", "zigzag", "JUICE"),
        _l("purple", "white", "square", "SHAMPOO", form=1),
    ),
    "pill_bottle": (
        _l("brown", "white", "square", "IRON", "65 mg"),
        _l("blue", "white", "ring", "VITAMIN C", form=1),
    ),
    "mug": (
        _l("red", "white", "disc", "TEA TIME"),
        _l("blue", "white", "triangle", "HELLO", form=1),
        _l("yellow", "black", "ring", "SUNNY", form=2),
    ),
    "cup": (
        _l("white", "red", None, "CAFE"),
        _l("red", "white", "disc", form=1),
        _l("blue", "white", "star", "KIDS", form=2),
        _l("green", "white", "square", "ECO"),
        _l("yellow", "green", "ring", "LEMON", form=1),
        _l("pink", "white", "triangle", "PARTY"),
    ),
    "wallet": (
        _l("brown", "black", "square", "TRAVEL"),
        _l("red", "black", "star", "CHERRY", form=2),
        _l("blue", "grey", "cross", "DENIM", form=1),
    ),
    "phone": (
        _l("white", "grey", "ring", "PIXEL"),
        _l("red", "black", "triangle", "FLIP", form=1),
        _l("green", "white", "star", "LEAF"),
    ),
    "remote": (
        _l("grey", "red", "disc", "STREAM"),
        _l("white", "blue", "square", "FAN", form=2),
        _l("black", "orange", "ring", "MEDIA", form=1),
    ),
    "glasses_case": (
        _l("red", "white", "triangle", "SUN"),
        _l("blue", "white", "cross", "READ", form=2),
    ),
    "book": (
        _l("red", "white", "star", "NOVEL"),
        _l("yellow", "black", "bars", "GUIDE", form=1),
        _l("black", "red", "triangle", "DIARY", form=2),
        _l("orange", "white", "disc", "PUZZLES"),
    ),
    "tennis_ball": (
        _l("yellow", "white", None, "PRO 1"),
        _l("green", "white", None, "CLUB"),
        _l("pink", "white", "star", "DOG"),
        _l("orange", "white", None, "JUNIOR"),
    ),
    "toothbrush": (
        _l("green", "white", "ring", "FRESH"),
        _l("pink", "white", "star", "KIDS", form=2),
        _l("white", "blue", "square", "SOFT", form=1),
        _l("orange", "white", "triangle", "TRAVEL"),
    ),
    "cosmetics_tube": (
        _l("blue", "white", "triangle", "TOOTHPASTE"),
        _l("green", "white", "ring", "ALOE GEL", form=1),
        _l("orange", "white", "bars", "SUNSCREEN", form=2),
    ),
    "keys": (
        _l("brown", "brass", "ring", "HOME"),
        _l("black", "metal", "square", "CAR"),
        _l("red", "brass", "star", "OFFICE"),
        _l("blue", "metal", "disc", "BIKE"),
        _l("green", "brass", "triangle", "GARDEN"),
        _l("yellow", "metal", "cross", "SPARE"),
    ),
    "box": (
        _l("blue", "white", "disc", "CEREAL", form=2),
        _l("yellow", "red", "zigzag", "CRACKERS"),
        _l("red", "yellow", "star", "GIFT", form=1),
        _l("green", "white", "square", "MATCHES", form=2),
    ),
    "can": (
        _l("green", "white", "star", "LIME"),
        _l("blue", "white", "disc", "ENERGY", form=1),
        _l("orange", "white", "ring", "ORANGE", form=2),
        _l("black", "red", "cross", "COFFEE", form=1),
    ),
    "sponge": (
        _l("yellow", "green", None, "SCRUB"),
        _l("blue", "grey", None, "SOFT"),
        _l("pink", "white", None, "BATH"),
        _l("green", "yellow", None, "KITCHEN"),
        _l("orange", "green", None, "DISH"),
    ),
    "jar": (
        _l("brown", "yellow", "ring", "HONEY"),
        _l("white", "blue", "square", "YOGURT", form=1),
        _l("orange", "green", "star", "MARMALADE", form=2),
    ),
}
