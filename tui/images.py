"""Pictures for the terminal: camera frames with the grounded boxes drawn on, thumbnails.

PIL only; the widgets that show them live in `tui.widgets`.
"""

from __future__ import annotations

import io
from collections.abc import Sequence

from PIL import Image, ImageDraw, ImageFont

from agent.events import Box
from skills.protocol import MAX_FRAME_PIXELS

BOX_COLOURS = ((255, 64, 64), (64, 160, 255), (255, 200, 0), (80, 220, 120))  # 1st, 2nd, …
BOX_WIDTH = 4  # [px] on a 640×480 frame: still visible once scaled down to ~60 terminal cells
LABEL_SIZE = 22  # [px] label font size on a 640×480 frame
THUMB_SIZE = (64, 64)  # [px] memory panel thumbnails before the terminal scales them
THUMB_MARGIN = 0.15  # grow a node's box by this fraction each side so the object has context


def decode_png(png: bytes) -> Image.Image:
    """PNG bytes -> an RGB image (ValueError on anything that is not an image)."""
    try:
        with Image.open(io.BytesIO(png)) as im:
            if im.width * im.height > MAX_FRAME_PIXELS:  # a few KB can declare 13,000²
                raise ValueError(f"an image of {im.width} x {im.height} pixels is too large")
            return im.convert("RGB")
    except (OSError, SyntaxError, Image.DecompressionBombError) as exc:  # corrupt data
        raise ValueError(f"not a PNG image: {exc}") from None


def draw_boxes(image: Image.Image, boxes: Sequence[tuple[Box, str]]) -> Image.Image:
    """A copy of `image` with each (box, label) drawn: a thick frame and a filled label tag."""
    out = image.convert("RGB")
    draw = ImageDraw.Draw(out)
    font = ImageFont.load_default(size=LABEL_SIZE)
    for k, (box, label) in enumerate(boxes):
        colour = BOX_COLOURS[k % len(BOX_COLOURS)]
        x1, y1, x2, y2 = (int(v) for v in box)
        draw.rectangle((x1, y1, x2, y2), outline=colour, width=BOX_WIDTH)
        if not label:
            continue
        left, top, right, bottom = draw.textbbox((0, 0), label, font=font)
        w, h = right - left + 8, bottom - top + 6
        ty = y1 - h if y1 - h >= 0 else min(y2, out.height - h)  # above the box, else below
        tx = max(0, min(x1, out.width - w))
        draw.rectangle((tx, ty, tx + w, ty + h), fill=colour)
        draw.text((tx + 4 - left, ty + 3 - top), label, fill=(0, 0, 0), font=font)
    return out


def shown_image(png: bytes, boxes: Sequence[tuple[Box, str]]) -> Image.Image:
    """What the camera pane shows for an `ImageShown` event."""
    return draw_boxes(decode_png(png), boxes)


def thumbnail(image: Image.Image, box: Sequence[float] | None = None) -> Image.Image:
    """A small square picture of the object in `box` (or of the whole image)."""
    if box is not None:
        x1, y1, x2, y2 = (float(v) for v in box)
        mx, my = (x2 - x1) * THUMB_MARGIN, (y2 - y1) * THUMB_MARGIN
        crop = (
            max(0, int(x1 - mx)),
            max(0, int(y1 - my)),
            min(image.width, int(x2 + mx)),
            min(image.height, int(y2 + my)),
        )
        if crop[2] > crop[0] and crop[3] > crop[1]:
            image = image.crop(crop)
    out = image.convert("RGB")
    out.thumbnail(THUMB_SIZE)
    return out
