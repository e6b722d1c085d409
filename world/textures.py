"""Deterministic texture images for catalog objects, generated with PIL and cached on disk.

A `TextureSpec` says what is printed on an object (base colour, stripes, label text, a logo
mark) and how the image is laid onto its geometry (`layout`):

* ``"wrap"``: the side of an upright cylinder; the image's width is the circumference, its
  height the cylinder's height (image top = cylinder top), plus a small pad strip of base colour
  at the bottom that the end caps sample. The print is repeated ``repeat`` times around so that
  it faces the camera at any yaw.
* ``"box"``: a cross-shaped net of a box: the top face in the middle, the four sides folded out
  around it, the bottom face sampling a corner. A stripe is a ribbon of constant y that runs
  over the top and down the two x-facing sides.
* ``"sphere"``: equirectangular (longitude across, north pole at the top row).

Images are cached as PNG under ``~/.cache/pga/textures`` (``$PGA_CACHE_DIR/textures`` when
that variable is set), named by a hash of the spec, `GENERATOR_VERSION` and the Pillow version.
Nothing is downloaded; the only font is PIL's bundled one (`ImageFont.load_default`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import itertools
import json
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import PIL
from PIL import Image, ImageDraw, ImageFont

# Bump whenever the drawing code changes what an existing spec looks like.
GENERATOR_VERSION = 1

LAYOUTS = ("wrap", "box", "sphere")
LOGOS = ("disc", "triangle", "square", "cross", "bars", "ring", "star", "zigzag")
CACHE_ENV = "PGA_CACHE_DIR"
DEFAULT_CACHE_ROOT = Path("~/.cache/pga")

PX_PER_M = 2000.0  # texture resolution [px/m]: about twice what the 640x480 camera sees at 0.6 m
MAX_SIDE_PX = 1024  # larger images are clamped (resolution drops a little on big objects)
WRAP_PAD_PX = 8  # base-colour strip under a wrap label, sampled by the cylinder's end caps

RGB = tuple[int, int, int]


@dataclass(frozen=True)
class Stripe:
    """A band of accent colour across the print.

    wrap: a horizontal ring at height `centre` [m] above the cylinder's bottom.
    box: a ribbon of constant y at `centre` [m] from the top face's centre, over the top and
    down the x-facing sides. sphere: a latitude band at `centre` [m] of arc from the equator.
    """

    centre: float  # [m]
    width: float  # [m]
    rgb: RGB


@dataclass(frozen=True)
class TextureSpec:
    """Everything that decides a texture image; two equal specs give identical bytes."""

    layout: str
    dims: tuple[float, ...]  # wrap: (circumference, height); box: (x, y, z); sphere: (radius,) [m]
    base: RGB
    seed: int = 0
    stripes: tuple[Stripe, ...] = ()
    text: tuple[str, ...] = ()  # printed lines, the first one large
    text_height: float = 0.009  # em size of the first line [m]; later lines are 70 %
    text_rgb: RGB = (20, 20, 20)
    logo: str | None = None  # one of LOGOS
    logo_size: float = 0.018  # [m] across
    logo_rgb: RGB = (20, 20, 20)
    print_centre: float | None = None  # wrap: height of the print [m] (None: mid-height)
    repeat: int = 2  # wrap/sphere: copies of the print around the object
    side_text: bool = False  # box: also print the first text line on the -y face
    noise: float = 0.0  # std of seeded per-pixel grey noise [0-255 levels] (felt, foam)
    seam_rgb: RGB | None = None  # sphere: draw a tennis-ball seam in this colour

    def __post_init__(self) -> None:
        if self.layout not in LAYOUTS:
            raise ValueError(f"unknown texture layout {self.layout!r}; expected one of {LAYOUTS}")
        want = {"wrap": 2, "box": 3, "sphere": 1}[self.layout]
        if len(self.dims) != want or min(self.dims) <= 0:
            raise ValueError(f"{self.layout} texture needs {want} positive dims, got {self.dims}")
        if self.logo is not None and self.logo not in LOGOS:
            raise ValueError(f"unknown logo {self.logo!r}; expected one of {LOGOS}")
        if self.repeat < 1:
            raise ValueError(f"repeat must be >= 1, got {self.repeat}")

    def key(self) -> str:
        """Cache key: hash of the spec, the generator version and the Pillow version."""
        payload = json.dumps(
            {"spec": dataclasses.asdict(self), "gen": GENERATOR_VERSION, "pil": PIL.__version__},
            sort_keys=True,
        )
        return hashlib.sha256(payload.encode()).hexdigest()[:24]


@dataclass(frozen=True)
class BoxNet:
    """Where each face of a box lies in its texture, as (u0, v0, u1, v1) fractions of the image.

    u runs right, v runs down (v = 0 is the image's top row, as MuJoCo samples it).
    `top` is oriented with +x to the right and +y up; the sides fold out from its edges.
    """

    top: tuple[float, float, float, float]
    front: tuple[float, float, float, float]  # the -y face, below the top
    back: tuple[float, float, float, float]  # the +y face, above the top
    right: tuple[float, float, float, float]  # the +x face, right of the top
    left: tuple[float, float, float, float]  # the -x face, left of the top
    bottom_uv: tuple[float, float]  # a point in an unused corner (base colour)


def box_net(dims: tuple[float, ...]) -> BoxNet:
    """The net layout of a box of full sizes `dims` = (x, y, z) [m]."""
    x, y, z = dims
    w, h = x + 2 * z, y + 2 * z
    u0, u1, u2, u3 = 0.0, z / w, (z + x) / w, 1.0
    v0, v1, v2, v3 = 0.0, z / h, (z + y) / h, 1.0
    return BoxNet(
        top=(u1, v1, u2, v2),
        front=(u1, v2, u2, v3),
        back=(u1, v0, u2, v1),
        right=(u2, v1, u3, v2),
        left=(u0, v1, u1, v2),
        bottom_uv=(0.5 * u1, 0.5 * v1),
    )


def texture_size(spec: TextureSpec) -> tuple[int, int]:
    """(width, height) of the image [px]."""
    if spec.layout == "wrap":
        w_m, h_m = spec.dims
        scale = _scale(w_m, h_m)
        return _px(w_m * scale), _px(h_m * scale) + WRAP_PAD_PX
    if spec.layout == "box":
        x, y, z = spec.dims
        scale = _scale(x + 2 * z, y + 2 * z)
        return _px((x + 2 * z) * scale), _px((y + 2 * z) * scale)
    (r,) = spec.dims
    scale = _scale(2 * math.pi * r, math.pi * r)
    return _px(2 * math.pi * r * scale), _px(math.pi * r * scale)


def wrap_label_fraction(spec: TextureSpec) -> float:
    """For a wrap texture: v of the label's bottom edge (below it lies the cap pad)."""
    _, h = texture_size(spec)
    return (h - WRAP_PAD_PX) / h


def wrap_pad_uv(spec: TextureSpec) -> tuple[float, float]:
    """For a wrap texture: the (u, v) that end caps sample (middle of the pad strip)."""
    _, h = texture_size(spec)
    return 0.5, (h - WRAP_PAD_PX / 2) / h


def render_texture(spec: TextureSpec) -> Image.Image:
    """Draw the texture (pure; no cache). Same spec -> same pixels."""
    w, h = texture_size(spec)
    img = Image.new("RGB", (w, h), spec.base)
    draw = ImageDraw.Draw(img)
    ppm = w / _width_m(spec)  # actual px per metre after clamping
    if spec.layout == "wrap":
        _draw_wrap(spec, draw, w, h - WRAP_PAD_PX, ppm)
    elif spec.layout == "box":
        _draw_box(spec, draw, ppm)
    else:
        _draw_sphere(spec, draw, w, h, ppm)
    if spec.noise > 0:
        rng = np.random.default_rng(spec.seed)
        arr = np.asarray(img, dtype=np.float32)
        arr += rng.normal(0.0, spec.noise, size=arr.shape[:2])[..., None]
        img = Image.fromarray(np.clip(arr, 0, 255).astype(np.uint8), "RGB")
    return img


def encode_png(img: Image.Image) -> bytes:
    """PNG bytes of an image, with no metadata (so equal pixels give equal bytes)."""
    buf = io.BytesIO()
    img.save(buf, format="PNG", optimize=False, compress_level=6)
    return buf.getvalue()


def cache_dir() -> Path:
    """Where textures are cached: $PGA_CACHE_DIR/textures, else ~/.cache/pga/textures."""
    root = os.environ.get(CACHE_ENV)
    base = Path(root) if root else DEFAULT_CACHE_ROOT.expanduser()
    return base / "textures"


def texture_path(spec: TextureSpec, directory: Path | None = None) -> Path:
    """Absolute path of the spec's PNG in the cache, generating it on the first call."""
    directory = (directory or cache_dir()).expanduser().resolve()
    path = directory / f"{spec.key()}.png"
    if path.is_file():
        return path
    data = encode_png(render_texture(spec))
    directory.mkdir(parents=True, exist_ok=True)
    # Write then rename, so a concurrent reader never sees half a file.
    fd, tmp = tempfile.mkstemp(dir=directory, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def texture_bytes(spec: TextureSpec, directory: Path | None = None) -> bytes:
    """The spec's PNG bytes, through the cache."""
    return texture_path(spec, directory).read_bytes()


# --- drawing --------------------------------------------------------------------------------


def _scale(w_m: float, h_m: float) -> float:
    """Factor <= 1 that keeps both image sides within MAX_SIDE_PX."""
    return min(1.0, MAX_SIDE_PX / (max(w_m, h_m) * PX_PER_M))


def _px(m: float) -> int:
    return max(8, round(m * PX_PER_M))


def _width_m(spec: TextureSpec) -> float:
    if spec.layout == "wrap":
        return spec.dims[0]
    if spec.layout == "box":
        return spec.dims[0] + 2 * spec.dims[2]
    return 2 * math.pi * spec.dims[0]


def _draw_wrap(spec: TextureSpec, draw: ImageDraw.ImageDraw, w: int, h: int, ppm: float) -> None:
    height_m = spec.dims[1]
    for s in spec.stripes:
        top = (height_m - s.centre - s.width / 2) * ppm
        draw.rectangle((0, top, w, top + s.width * ppm), fill=s.rgb)
    centre_m = height_m / 2 if spec.print_centre is None else spec.print_centre
    cy = (height_m - centre_m) * ppm
    for k in range(spec.repeat):
        _draw_print(spec, draw, (k + 0.5) * w / spec.repeat, cy, 0.9 * w / spec.repeat, ppm)


def _draw_box(spec: TextureSpec, draw: ImageDraw.ImageDraw, ppm: float) -> None:
    x, y, z = spec.dims
    # Stripes: rows of constant y across left side, top and right side.
    for s in spec.stripes:
        top = (z + y / 2 - s.centre - s.width / 2) * ppm
        draw.rectangle((0, top, (x + 2 * z) * ppm, top + s.width * ppm), fill=s.rgb)
    cx, cy = (z + x / 2) * ppm, (z + y / 2) * ppm
    _draw_print(spec, draw, cx, cy, 0.9 * x * ppm, ppm)
    if spec.side_text and spec.text and z >= 0.012:
        size = min(spec.text_height, 0.6 * z) * ppm
        _draw_text_block(draw, (spec.text[0],), cx, (1.5 * z + y) * ppm, 0.9 * x * ppm, size, spec)


def _draw_sphere(spec: TextureSpec, draw: ImageDraw.ImageDraw, w: int, h: int, ppm: float) -> None:
    (r,) = spec.dims
    for s in spec.stripes:
        top = (math.pi * r / 2 - s.centre - s.width / 2) * ppm
        draw.rectangle((0, top, w, top + s.width * ppm), fill=s.rgb)
    if spec.seam_rgb is not None:
        _draw_tennis_seam(draw, w, h, spec.seam_rgb, max(2, round(0.004 * ppm)))
    for k in range(spec.repeat):
        _draw_print(spec, draw, (k + 0.25) * w / spec.repeat, h / 2, 0.3 * w / spec.repeat, ppm)


def _draw_tennis_seam(
    draw: ImageDraw.ImageDraw, w: int, h: int, rgb: RGB, width: int, a: float = 0.72
) -> None:
    """The classic tennis-ball curve, projected to longitude/latitude."""
    b = 1 - a
    pts: list[tuple[float, float]] = []
    for i in range(721):
        t = 2 * math.pi * i / 720
        px = a * math.cos(t) + b * math.cos(3 * t)
        py = a * math.sin(t) - b * math.sin(3 * t)
        pz = 2 * math.sqrt(a * b) * math.sin(2 * t)
        n = math.sqrt(px * px + py * py + pz * pz)
        lon = math.atan2(py, px) % (2 * math.pi)
        lat = math.asin(pz / n)
        pts.append((lon / (2 * math.pi) * w, (0.5 - lat / math.pi) * h))
    for (u0, v0), (u1, v1) in itertools.pairwise(pts):
        if abs(u1 - u0) < w / 2:  # skip the segment that crosses the longitude seam
            draw.line((u0, v0, u1, v1), fill=rgb, width=width)


def _draw_print(
    spec: TextureSpec, draw: ImageDraw.ImageDraw, cx: float, cy: float, max_w: float, ppm: float
) -> None:
    """Logo and text side by side, centred on (cx, cy) [px], at most max_w wide."""
    logo_px = spec.logo_size * ppm if spec.logo else 0.0
    gap = 0.3 * logo_px if spec.logo and spec.text else 0.0
    text_w_max = max(1.0, max_w - logo_px - gap)
    size = spec.text_height * ppm
    text_w = _text_block_width(spec.text, size, text_w_max) if spec.text else 0.0
    total = logo_px + gap + text_w
    left = cx - total / 2
    if spec.logo:
        _draw_logo(draw, spec.logo, left + logo_px / 2, cy, logo_px, spec.logo_rgb)
    if spec.text:
        _draw_text_block(
            draw, spec.text, left + logo_px + gap + text_w / 2, cy, text_w_max, size, spec
        )


def _font(size_px: float) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    return ImageFont.load_default(size=max(6, round(size_px)))


def _fit(
    line: str, size: float, max_w: float
) -> tuple[ImageFont.FreeTypeFont | ImageFont.ImageFont, float]:
    """The font for `line` at `size` px, shrunk until it fits max_w; and the line's width."""
    while True:
        font = _font(size)
        left, _, right, _ = font.getbbox(line)
        if right - left <= max_w or size <= 6:
            return font, float(right - left)
        size *= 0.9


def _text_block_width(lines: tuple[str, ...], size: float, max_w: float) -> float:
    return max(
        _fit(line, size * (1.0 if i == 0 else 0.7), max_w)[1] for i, line in enumerate(lines)
    )


def _draw_text_block(
    draw: ImageDraw.ImageDraw,
    lines: tuple[str, ...],
    cx: float,
    cy: float,
    max_w: float,
    size: float,
    spec: TextureSpec,
) -> None:
    sizes = [size * (1.0 if i == 0 else 0.7) for i in range(len(lines))]
    heights = [s * 1.15 for s in sizes]
    y = cy - sum(heights) / 2
    for line, s, lh in zip(lines, sizes, heights, strict=True):
        font, _ = _fit(line, s, max_w)
        draw.text((cx, y + lh / 2), line, fill=spec.text_rgb, font=font, anchor="mm")
        y += lh


def _draw_logo(
    draw: ImageDraw.ImageDraw, shape: str, cx: float, cy: float, size: float, rgb: RGB
) -> None:
    """One logo mark `size` px across, centred on (cx, cy)."""
    r = size / 2
    if shape == "disc":
        draw.ellipse((cx - r, cy - r, cx + r, cy + r), fill=rgb)
    elif shape == "ring":
        draw.ellipse((cx - r, cy - r, cx + r, cy + r), outline=rgb, width=max(2, round(r / 3)))
    elif shape == "square":
        q = 0.85 * r
        draw.rectangle((cx - q, cy - q, cx + q, cy + q), fill=rgb)
    elif shape == "triangle":
        draw.polygon([(cx, cy - r), (cx + r, cy + 0.8 * r), (cx - r, cy + 0.8 * r)], fill=rgb)
    elif shape == "cross":
        t = 0.3 * r
        draw.rectangle((cx - r, cy - t, cx + r, cy + t), fill=rgb)
        draw.rectangle((cx - t, cy - r, cx + t, cy + r), fill=rgb)
    elif shape == "bars":
        bw = 0.4 * r
        for k in (-1, 0, 1):
            x = cx + k * 0.75 * r
            draw.rectangle((x - bw / 2, cy - r, x + bw / 2, cy + r), fill=rgb)
    elif shape == "star":
        pts = []
        for k in range(10):
            a = -math.pi / 2 + k * math.pi / 5
            rr = r if k % 2 == 0 else 0.42 * r
            pts.append((cx + rr * math.cos(a), cy + rr * math.sin(a)))
        draw.polygon(pts, fill=rgb)
    elif shape == "zigzag":
        xs = [cx - r + k * (2 * r / 4) for k in range(5)]
        ys = [cy + (0.6 * r if k % 2 else -0.6 * r) for k in range(5)]
        draw.line(
            list(zip(xs, ys, strict=True)), fill=rgb, width=max(2, round(r / 3)), joint="curve"
        )
    else:  # pragma: no cover - TextureSpec validates the name
        raise ValueError(f"unknown logo {shape!r}")
