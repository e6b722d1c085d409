"""Crop preprocessing shared by every backend: input checks, letterbox crops, colour histogram.

Why the crop is made this way (each choice is part of `PREPROCESS_VERSION`):

* **Margin** (`DEFAULT_MARGIN`, 10 % of the box's width on the left and right, of its height
  on top and bottom): proposals from depth clusters clip an object's rim by a few pixels and
  jitter from frame to frame; a margin keeps the whole object in the crop and makes a
  box that is a few pixels off give nearly the same crop. It also gives the CNN a little
  context (the table under the object) at the cost of a few percent of the crop.
* **Letterbox, not stretch**: the expanded box is scaled so its longer side fills the square
  and the shorter side is padded. Stretching a tall pill bottle to a square turns it into a
  fat one, and cost ~20 points of look-alike accuracy in the encoder probe
  (`shared/ref/stack-notes.md` §6); proportions are one of the catalog's cues.
* **Neutral fill**: the padding (and any part of the expanded box outside the image) is
  filled with the backbone's normalisation mean, so it becomes exactly 0 after normalisation —
  the value that carries the least signal into the first convolution — rather than black or a
  border copy (which would invent an edge or smear the object).
* **Resize**: PIL bicubic on the source sub-region (antialiased when shrinking, sub-pixel box
  coordinates), to the backbone's input size (224 for EfficientNet-Lite0).
* **Colour** is measured on the box itself (no margin, no padding): an HSV histogram,
  `DEFAULT_HSV_BINS` = 12 hue × 4 saturation × 4 value bins (hue is finest because hue is what
  names a colour; 4 S/V levels separate white/grey/black and pale/saturated), turned into a
  unit vector by the square root of the bin frequencies, so the dot product of two histograms
  is their Bhattacharyya coefficient (1 = same colour distribution, 0 = disjoint).

Box convention: `(x1, y1, x2, y2)` in pixels, floats allowed, x2/y2 exclusive (a box of width
`x2 - x1`), as `skills.proposals` produces them. A box partly outside the image is clipped;
a box that is empty, not finite or entirely outside the image is an `EncoderInputError`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from PIL import Image

from skills.encoders.exceptions import EncoderInputError

# Bump when any crop or histogram code below changes what an embedding is: it is part of
# every encoder id, so embeddings stored under the old id are never mixed with new ones.
PREPROCESS_VERSION = "v1"
DEFAULT_MARGIN = 0.10  # fraction of the box side added on each side (see the module docstring)
DEFAULT_HSV_BINS = (12, 4, 4)  # hue × saturation × value: 192 bins, as in the encoder probe
RESAMPLE = Image.Resampling.BICUBIC
MIN_REGION_PX = 1.0  # [px] the part of a box inside the image must be at least this wide/high


def check_image(image: Any) -> np.ndarray:
    """The image as a C-contiguous (H, W, 3) uint8 array, or an `EncoderInputError`."""
    if not isinstance(image, np.ndarray):
        raise EncoderInputError(
            f"image must be a numpy array (H, W, 3) uint8 RGB, got {type(image).__name__}"
        )
    if image.dtype != np.uint8:
        raise EncoderInputError(
            f"image must be uint8 RGB (0..255), got dtype {image.dtype}; "
            "convert with (img * 255).clip(0, 255).astype(np.uint8) if it is 0..1 floats"
        )
    if image.ndim != 3 or image.shape[2] != 3:
        raise EncoderInputError(
            f"image must have shape (H, W, 3) RGB, got {image.shape}; "
            "drop an alpha channel with img[..., :3], stack a grey image to 3 channels"
        )
    if image.shape[0] < 1 or image.shape[1] < 1:
        raise EncoderInputError(f"image is empty: shape {image.shape}")
    return np.ascontiguousarray(image)


def check_boxes(boxes: Any, width: int, height: int) -> np.ndarray:
    """Boxes as an (N, 4) float64 array of x1, y1, x2, y2 [px], or an `EncoderInputError`.

    Each box must be finite, non-empty (x2 > x1, y2 > y1) and overlap the `width` × `height`
    image by at least `MIN_REGION_PX` in each direction; it may stick out of the image.
    """
    try:
        arr = np.asarray(boxes, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise EncoderInputError(f"boxes must be numbers, shape (N, 4): {exc}") from exc
    if arr.ndim != 2 or arr.shape[1] != 4:
        raise EncoderInputError(
            f"boxes must have shape (N, 4) as x1, y1, x2, y2 [px], got {arr.shape}; "
            "wrap a single box as [box]"
        )
    for i, (x1, y1, x2, y2) in enumerate(arr):
        if not np.all(np.isfinite((x1, y1, x2, y2))):
            raise EncoderInputError(f"box {i} {arr[i].tolist()} is not finite")
        if x2 <= x1 or y2 <= y1:
            raise EncoderInputError(
                f"box {i} {arr[i].tolist()} is empty: need x2 > x1 and y2 > y1 "
                "(boxes are x1, y1, x2, y2, not x, y, w, h)"
            )
        if min(x2, width) - max(x1, 0.0) < MIN_REGION_PX or (
            min(y2, height) - max(y1, 0.0) < MIN_REGION_PX
        ):
            raise EncoderInputError(
                f"box {i} {arr[i].tolist()} lies outside the {width}×{height} image"
            )
    return arr


def expand_box(box: np.ndarray, margin: float) -> tuple[float, float, float, float]:
    """The box grown by `margin` × its width left and right, × its height top and bottom."""
    x1, y1, x2, y2 = (float(v) for v in box)
    dx, dy = margin * (x2 - x1), margin * (y2 - y1)
    return x1 - dx, y1 - dy, x2 + dx, y2 + dy


def letterbox_crop(
    image: np.ndarray | Image.Image,
    box: np.ndarray,
    *,
    size: int,
    margin: float = DEFAULT_MARGIN,
    fill: tuple[int, int, int] = (127, 127, 127),
) -> np.ndarray:
    """The box (grown by `margin`) scaled into a `size` × `size` uint8 square, aspect kept.

    The longer side of the expanded box spans the square; the rest, and any part of the
    expanded box outside the image, is `fill`. `image` may be a PIL image already made from
    the array (saves the conversion when many boxes share one image).
    """
    pil = image if isinstance(image, Image.Image) else Image.fromarray(image)
    width, height = pil.size
    ex1, ey1, ex2, ey2 = expand_box(np.asarray(box, dtype=np.float64), margin)
    side = max(ex2 - ex1, ey2 - ey1)
    scale = size / side
    ox = (ex1 + ex2) / 2.0 - side / 2.0  # the square's top-left corner in image pixels
    oy = (ey1 + ey2) / 2.0 - side / 2.0
    # the part of the expanded box that is inside the image
    ix1, iy1 = max(ex1, 0.0), max(ey1, 0.0)
    ix2, iy2 = min(ex2, float(width)), min(ey2, float(height))
    canvas = Image.new("RGB", (size, size), tuple(int(c) for c in fill))
    if ix2 > ix1 and iy2 > iy1:
        dx1 = min(max(round((ix1 - ox) * scale), 0), size - 1)
        dy1 = min(max(round((iy1 - oy) * scale), 0), size - 1)
        dx2 = min(max(round((ix2 - ox) * scale), dx1 + 1), size)
        dy2 = min(max(round((iy2 - oy) * scale), dy1 + 1), size)
        patch = pil.resize((dx2 - dx1, dy2 - dy1), RESAMPLE, box=(ix1, iy1, ix2, iy2))
        canvas.paste(patch, (dx1, dy1))
    return np.asarray(canvas, dtype=np.uint8)


def box_region(image: np.ndarray, box: np.ndarray) -> np.ndarray:
    """The pixels the box covers (clipped to the image; partial pixels count)."""
    height, width = image.shape[:2]
    x1 = min(max(math.floor(box[0]), 0), width - 1)
    y1 = min(max(math.floor(box[1]), 0), height - 1)
    x2 = min(max(math.ceil(box[2]), x1 + 1), width)
    y2 = min(max(math.ceil(box[3]), y1 + 1), height)
    return image[y1:y2, x1:x2]


def hsv_histogram(pixels: np.ndarray, bins: tuple[int, int, int] = DEFAULT_HSV_BINS) -> np.ndarray:
    """(prod(bins),) float32 unit vector: sqrt of the HSV bin frequencies of RGB `pixels`.

    The dot product of two such vectors is the Bhattacharyya coefficient of the histograms.
    """
    nh, ns, nv = bins
    hsv = np.asarray(Image.fromarray(np.ascontiguousarray(pixels)).convert("HSV"), np.int64)
    h = (hsv[..., 0] * nh) >> 8  # PIL's H, S, V are all 0..255
    s = (hsv[..., 1] * ns) >> 8
    v = (hsv[..., 2] * nv) >> 8
    counts = np.bincount(((h * ns + s) * nv + v).ravel(), minlength=nh * ns * nv)
    return np.sqrt(counts / counts.sum()).astype(np.float32)


def l2_normalise(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """Rows scaled to unit length (an all-zero row stays zero)."""
    norm = np.linalg.norm(x, axis=axis, keepdims=True)
    return (x / np.maximum(norm, 1e-12)).astype(np.float32)
