"""The `Encoder` seam and `CropEncoder`, the machinery every image backbone shares.

`CropEncoder.embed` checks the input, looks every crop up in the cache, letterboxes the
missing ones (`skills.encoders.preprocess`), runs the backbone on them `batch_size` at a time,
L2-normalises the features, optionally concatenates the HSV colour histogram of the box, and
renormalises. A backbone only implements `_features` (uint8 crops -> float features) and names
itself (`backbone_id`, `input_size`, `fill`).

Colour weighting: with unit backbone features `f` and unit histogram `h`, the embedding is
`[f, w·h] / sqrt(1 + w²)`, so the cosine similarity of two embeddings is
`(cos_f + w²·cos_h) / (1 + w²)`: `w` = `colour_weight` = 1 (default) gives the colour
histogram the same share of the similarity as the backbone; 0 leaves colour out.
"""

from __future__ import annotations

import logging
import math
import threading
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from PIL import Image

from skills.encoders.cache import EmbeddingCache, crop_key, image_digest
from skills.encoders.preprocess import (
    DEFAULT_HSV_BINS,
    DEFAULT_MARGIN,
    PREPROCESS_VERSION,
    box_region,
    check_boxes,
    check_image,
    hsv_histogram,
    l2_normalise,
    letterbox_crop,
)

log = logging.getLogger(__name__)

# 1.0: backbone and colour histogram share the cosine equally, the "EfficientNet + HSV
# concatenated" row of the encoder probe (stack-notes §6), where each part was unit-normalised.
DEFAULT_COLOUR_WEIGHT = 1.0
# crops per forward pass: on the shared 2-core CPU, EfficientNet-Lite0 (channels-last) cost
# about the same per crop at 8 and 16 and ~1.8x less than one at a time (measured, 16 crops,
# interleaved runs); 8 halves the peak activation memory (~40 MB) of 16
DEFAULT_BATCH_SIZE = 8


@runtime_checkable
class Encoder(Protocol):
    """Crops of one image -> unit vectors. What memory, propagation and grounding rely on.

    `encoder_id` names everything that decides the numbers (backbone, weights, preprocessing
    version); embeddings are only ever compared under the same id.
    """

    @property
    def encoder_id(self) -> str: ...

    @property
    def dim(self) -> int: ...

    def embed(self, image: np.ndarray, boxes: Any) -> np.ndarray:
        """(N, dim) float32 L2-normalised rows for `boxes` (N, 4) x1, y1, x2, y2 [px]."""
        ...


@dataclass(frozen=True)
class CropConfig:
    """How crops are made and combined; everything but `batch_size` is part of the id."""

    margin: float = DEFAULT_MARGIN  # box growth per side, fraction of the box side
    colour_weight: float = DEFAULT_COLOUR_WEIGHT  # 0: no colour histogram
    hsv_bins: tuple[int, int, int] = DEFAULT_HSV_BINS  # hue × saturation × value bins
    batch_size: int = DEFAULT_BATCH_SIZE  # crops per forward pass (no effect on the numbers)

    def __post_init__(self) -> None:
        if not 0.0 <= self.margin <= 1.0:
            raise ValueError(f"margin must be in [0, 1] (a fraction of the box), got {self.margin}")
        if not (math.isfinite(self.colour_weight) and self.colour_weight >= 0.0):
            raise ValueError(f"colour_weight must be >= 0, got {self.colour_weight}")
        if len(self.hsv_bins) != 3 or not all(1 <= b <= 256 for b in self.hsv_bins):
            raise ValueError(f"hsv_bins must be 3 counts in 1..256, got {self.hsv_bins}")
        if self.batch_size < 1:
            raise ValueError(f"batch_size must be >= 1, got {self.batch_size}")

    @property
    def colour_dim(self) -> int:
        return math.prod(self.hsv_bins) if self.colour_weight > 0 else 0

    def colour_tag(self) -> str:
        if self.colour_weight == 0:
            return ""
        nh, ns, nv = self.hsv_bins
        weight = "" if self.colour_weight == 1.0 else f"-w{self.colour_weight:g}"
        return f"+hsv{nh}x{ns}x{nv}{weight}"


class CropEncoder(ABC):
    """An `Encoder` over a backbone that maps square uint8 crops to feature vectors.

    Thread-safe (one forward pass at a time per encoder). `cache`: an `EmbeddingCache` to use
    (shareable between encoders), or None for a private in-memory LRU.
    """

    def __init__(self, config: CropConfig | None = None, cache: EmbeddingCache | None = None):
        self.config = config or CropConfig()
        self.cache = cache if cache is not None else EmbeddingCache()
        self._lock = threading.Lock()
        self.crops_computed = 0  # crops that went through the backbone (cache misses)

    # -- what a backbone provides ---------------------------------------------------------------
    @property
    @abstractmethod
    def backbone_id(self) -> str:
        """Backbone + weights, e.g. "effnet-lite0-imagenet"."""

    @property
    @abstractmethod
    def input_size(self) -> int:
        """Side [px] of the square crop the backbone takes."""

    @property
    @abstractmethod
    def fill(self) -> tuple[int, int, int]:
        """RGB letterbox fill: the backbone's normalisation mean (0 after normalising)."""

    @property
    @abstractmethod
    def backbone_dim(self) -> int:
        """Length of the backbone's feature vector."""

    @abstractmethod
    def _features(self, crops: np.ndarray) -> np.ndarray:
        """(B, S, S, 3) uint8 crops -> (B, backbone_dim) float features (not normalised)."""

    # -- the Encoder interface ------------------------------------------------------------------
    @property
    def encoder_id(self) -> str:
        pad = f"{self.config.margin * 100:g}"
        return (
            f"{self.backbone_id}{self.config.colour_tag()}"
            f"/letterbox{self.input_size}-pad{pad}/{PREPROCESS_VERSION}"
        )

    @property
    def dim(self) -> int:
        return self.backbone_dim + self.config.colour_dim

    def crops(self, image: np.ndarray, boxes: Any) -> np.ndarray:
        """(N, S, S, 3) uint8: exactly what the backbone sees for each box (for inspection)."""
        image = check_image(image)
        arr = check_boxes(boxes, image.shape[1], image.shape[0])
        return self._crops(Image.fromarray(image), arr)

    def embed(self, image: np.ndarray, boxes: Any) -> np.ndarray:
        """(N, dim) float32 unit rows for `boxes` (N, 4) x1, y1, x2, y2 [px] of `image`.

        `image` is (H, W, 3) uint8 RGB. Cached crops cost a lookup; the rest run in batches of
        `config.batch_size` (the batch a crop lands in changes its numbers by < 1e-5, float
        rounding only). Bad input raises `EncoderInputError` (a `ValueError`).
        """
        image = check_image(image)
        arr = check_boxes(boxes, image.shape[1], image.shape[0])
        if len(arr) == 0:
            return np.zeros((0, self.dim), dtype=np.float32)
        encoder_id = self.encoder_id
        digest = image_digest(image)
        keys = [crop_key(encoder_id, digest, box) for box in arr]
        found: dict[str, np.ndarray] = {}
        todo: dict[str, np.ndarray] = {}  # key -> box; duplicates in one call computed once
        for key, box in zip(keys, arr, strict=True):
            if key in found or key in todo:
                continue
            vec = self.cache.get(key)
            if vec is None:
                todo[key] = box
            else:
                found[key] = vec
        if todo:
            found.update(self._compute(image, todo))
        return np.stack([found[k] for k in keys]).astype(np.float32, copy=False)

    # -- internals ------------------------------------------------------------------------------
    def _crops(self, pil: Image.Image, boxes: np.ndarray) -> np.ndarray:
        size, fill, margin = self.input_size, self.fill, self.config.margin
        return np.stack(
            [letterbox_crop(pil, b, size=size, margin=margin, fill=fill) for b in boxes]
        )

    def _compute(self, image: np.ndarray, todo: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        pil = Image.fromarray(image)
        keys = list(todo)
        boxes = np.stack([todo[k] for k in keys])
        out: dict[str, np.ndarray] = {}
        step = self.config.batch_size
        for start in range(0, len(keys), step):
            chunk = boxes[start : start + step]
            crops = self._crops(pil, chunk)
            with self._lock:
                feats = np.asarray(self._features(crops), dtype=np.float32)
                self.crops_computed += len(chunk)
            if feats.shape != (len(chunk), self.backbone_dim):
                raise RuntimeError(
                    f"{type(self).__name__}._features returned {feats.shape}, "
                    f"expected {(len(chunk), self.backbone_dim)}"
                )
            vecs = self._combine(l2_normalise(feats), image, chunk)
            for key, vec in zip(keys[start : start + step], vecs, strict=True):
                out[key] = self.cache.put(key, vec)
        return out

    def _combine(self, feats: np.ndarray, image: np.ndarray, boxes: np.ndarray) -> np.ndarray:
        weight = self.config.colour_weight
        if weight == 0:
            return feats
        hists = np.stack([hsv_histogram(box_region(image, b), self.config.hsv_bins) for b in boxes])
        return l2_normalise(np.concatenate([feats, weight * hists], axis=1))
