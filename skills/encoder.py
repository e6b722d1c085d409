"""Crop -> embedding: the `Encoder` seam, its backends and `load_encoder`.

    enc = load_encoder()            # EfficientNet-Lite0 ImageNet + HSV histogram
    vecs = enc.embed(rgb, boxes)    # (N, enc.dim) float32, unit rows
    enc.encoder_id                  # "effnet-lite0-imagenet+hsv12x4x4/letterbox224-pad10/v1"

Specs for `load_encoder`:

| spec | encoder | dim |
|---|---|---|
| "default", "effnet-hsv" | EfficientNet-Lite0 avg-pool + HSV 12×4×4, equal weight | 1472 |
| "effnet" | EfficientNet-Lite0 avg-pool only | 1280 |
| "transformers:PATH" | a local `transformers` vision model (DINOv2…): CLS/pooled | model's |
| "transformers-hsv:PATH" | the same + HSV histogram | model's + 192 |

Why EfficientNet + colour: frozen ImageNet features barely see the small differences between
look-alikes, a colour histogram solves colour cues outright, and together they were much better
than either (`shared/ref/stack-notes.md` §6); printed text stays invisible to all of them, which
is what `ProjectedEncoder` (a trained linear head) is the hook for. The crop preprocessing
(margin, letterbox, neutral fill) is explained in `skills.encoders.preprocess`.

Every encoder is deterministic, runs on the CPU (threads are the caller's:
`torch.set_num_threads`), batches internally (`CropConfig.batch_size`) and caches by
(image hash, box, encoder id) in memory, and on disk when given an `EmbeddingCache(directory=…)`.
Importing this module does not import torch; the backends load their models on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from skills.encoders.base import (
    DEFAULT_BATCH_SIZE,
    DEFAULT_COLOUR_WEIGHT,
    CropConfig,
    CropEncoder,
    Encoder,
)
from skills.encoders.cache import EmbeddingCache
from skills.encoders.exceptions import EncoderInputError, EncoderLoadError
from skills.encoders.preprocess import (
    DEFAULT_HSV_BINS,
    DEFAULT_MARGIN,
    PREPROCESS_VERSION,
    hsv_histogram,
    letterbox_crop,
)
from skills.encoders.projection import ProjectedEncoder

if TYPE_CHECKING:
    from skills.encoders.effnet import EfficientNetEncoder, load_effnet_lite0
    from skills.encoders.hf import TransformersEncoder

__all__ = [
    "DEFAULT_BATCH_SIZE",
    "DEFAULT_COLOUR_WEIGHT",
    "DEFAULT_ENCODER_ID",
    "DEFAULT_HSV_BINS",
    "DEFAULT_MARGIN",
    "PREPROCESS_VERSION",
    "SPECS",
    "CropConfig",
    "CropEncoder",
    "EfficientNetEncoder",
    "EmbeddingCache",
    "Encoder",
    "EncoderInputError",
    "EncoderLoadError",
    "ProjectedEncoder",
    "TransformersEncoder",
    "hsv_histogram",
    "letterbox_crop",
    "load_effnet_lite0",
    "load_encoder",
]

# The id `load_encoder()` gives (a test checks the two agree); memory rows carry it.
DEFAULT_ENCODER_ID = "effnet-lite0-imagenet+hsv12x4x4/letterbox224-pad10/v1"
SPECS = ("default", "effnet", "effnet-hsv", "transformers:PATH", "transformers-hsv:PATH")

_LAZY = {
    "EfficientNetEncoder": "skills.encoders.effnet",
    "load_effnet_lite0": "skills.encoders.effnet",
    "TransformersEncoder": "skills.encoders.hf",
}


def __getattr__(name: str) -> Any:
    """The torch-backed names, imported on first access (keeps `import skills.encoder` light)."""
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def load_encoder(
    spec: str = "default",
    *,
    cache: EmbeddingCache | None = None,
    batch_size: int = DEFAULT_BATCH_SIZE,
) -> Encoder:
    """The encoder a spec names (table in the module docstring); models load on first use.

    `cache`: share one `EmbeddingCache` (e.g. with a directory) instead of a private LRU.
    """
    spec = spec.strip()
    if spec in ("default", "effnet-hsv", "effnet"):
        from skills.encoders.effnet import EfficientNetEncoder

        weight = 0.0 if spec == "effnet" else DEFAULT_COLOUR_WEIGHT
        return EfficientNetEncoder(CropConfig(colour_weight=weight, batch_size=batch_size), cache)
    kind, sep, path = spec.partition(":")
    if sep and kind in ("transformers", "transformers-hsv") and path:
        from skills.encoders.hf import TransformersEncoder

        weight = DEFAULT_COLOUR_WEIGHT if kind == "transformers-hsv" else 0.0
        config = CropConfig(colour_weight=weight, batch_size=batch_size)
        return TransformersEncoder(path, config=config, cache=cache)
    raise ValueError(f"unknown encoder spec {spec!r}; valid: {', '.join(SPECS)}")
