"""Any `transformers` vision backbone from a local directory (or the local HF cache).

For a DINOv2 (the paper uses DINO) or similar checkpoint the person downloaded themselves:
`TransformersEncoder("/models/dinov2-small")`. Nothing is downloaded: everything is loaded with
`local_files_only=True`; a hub name ("facebook/dinov2-small") is looked up in the local HF
cache only.

Preprocessing is the same contract as every `CropEncoder` (margin, letterbox, neutral fill,
square resize), not the processor's own resize/centre-crop, which would cut the letterbox. The
`AutoImageProcessor` supplies the numbers: input size (its centre-crop size, else its resize
size, else the config's `image_size`), mean/std and rescale factor; the fill is the mean.

Features (`pooling`): "auto" takes `pooler_output` where the model has one (DINOv2: the
layer-normed CLS token; conv nets: the pooled map), else the CLS token of
`last_hidden_state`, or the spatial mean of a (B, C, H, W) map; "cls" and "pooled" force one.
Models whose forward needs more than `pixel_values` (CLIP-style text+image models) are not
supported: point at a vision-only checkpoint.

`encoder_id`: "hf-<model_type>-<hash>-<pooling>/letterbox<S>-pad<m>/v1", the hash over the
config (minus volatile keys such as `transformers_version`), the preprocessing numbers and
the weight files' contents — a fine-tuned checkpoint with the same config gets its own id.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch

from skills.encoders.base import CropConfig, CropEncoder
from skills.encoders.cache import EmbeddingCache
from skills.encoders.exceptions import EncoderLoadError
from skills.encoders.torch_utils import deterministic_torch, to_input

log = logging.getLogger(__name__)

POOLINGS = ("auto", "cls", "pooled")
# config keys that change with the library or the save, not with the model
VOLATILE_CONFIG_KEYS = frozenset(
    {"transformers_version", "_name_or_path", "_commit_hash", "dtype", "torch_dtype"}
)
WEIGHT_SUFFIXES = (".safetensors", ".bin", ".pt", ".pth")
IMAGENET_MEAN = (0.485, 0.456, 0.406)  # used when a processor names no mean/std
IMAGENET_STD = (0.229, 0.224, 0.225)
DEFAULT_INPUT_SIZE = 224  # [px] when neither the processor nor the config names one
NO_COLOUR = CropConfig(colour_weight=0.0)  # default: the backbone alone, as the paper's DINO


def resolve_model_dir(path: str | Path) -> Path:
    """A local directory with a config.json: `path` itself, or a hub name in the local cache."""
    candidate = Path(path).expanduser()
    if candidate.is_dir():
        directory = candidate
    elif not candidate.exists() and str(path).count("/") == 1 and not str(path).startswith("."):
        from huggingface_hub import snapshot_download
        from huggingface_hub.errors import HFValidationError, LocalEntryNotFoundError

        try:
            directory = Path(snapshot_download(str(path), local_files_only=True))
        except (LocalEntryNotFoundError, HFValidationError) as exc:
            raise EncoderLoadError(
                f"{path!r} is neither a directory nor a model in the local Hugging Face cache; "
                f"download it yourself (huggingface-cli download {path} --local-dir DIR) "
                "and pass the directory"
            ) from exc
    else:
        raise EncoderLoadError(f"{path} is not a directory with a transformers model")
    if not (directory / "config.json").is_file():
        raise EncoderLoadError(f"{directory} has no config.json: not a transformers model folder")
    return directory


def _field(obj: Any, name: str) -> Any:
    """`obj[name]` or `obj.name` (processors hold sizes as dicts or SizeDicts), else None."""
    if obj is None:
        return None
    if isinstance(obj, Mapping):
        return obj.get(name)
    return getattr(obj, name, None)


def _file_digest(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class TransformersEncoder(CropEncoder):
    """A `transformers` vision model as an `Encoder` (see the module docstring).

    The config, processor and weight digests are read when the encoder is made (the id needs
    them); the model itself loads on the first `embed` (or `dim`).
    """

    def __init__(
        self,
        path: str | Path,
        *,
        pooling: str = "auto",
        input_size: int | None = None,
        config: CropConfig | None = None,
        cache: EmbeddingCache | None = None,
    ) -> None:
        super().__init__(config or NO_COLOUR, cache)
        if pooling not in POOLINGS:
            raise ValueError(f"pooling must be one of {POOLINGS}, got {pooling!r}")
        os.environ.setdefault("HF_HUB_OFFLINE", "1")
        os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")
        self.path = resolve_model_dir(path)
        self.pooling = pooling
        raw = json.loads((self.path / "config.json").read_text())
        self.model_type = str(raw.get("model_type") or "unknown")
        self._read_processor(raw, input_size)
        weights = sorted(p for p in self.path.iterdir() if p.suffix in WEIGHT_SUFFIXES)
        if not weights:
            raise EncoderLoadError(f"{self.path} has no weight file ({', '.join(WEIGHT_SUFFIXES)})")
        canonical = {
            "config": {k: v for k, v in raw.items() if k not in VOLATILE_CONFIG_KEYS},
            "preprocess": [self._size, self._mean, self._std],
            "weights": [[p.name, _file_digest(p)] for p in weights],
        }
        blob = json.dumps(canonical, sort_keys=True, default=str).encode()
        self.config_hash = hashlib.sha256(blob).hexdigest()[:12]
        self._model: Any = None
        self._dim: int | None = None

    def _read_processor(self, raw: Mapping[str, Any], input_size: int | None) -> None:
        from transformers import AutoImageProcessor

        try:
            proc: Any = AutoImageProcessor.from_pretrained(str(self.path), local_files_only=True)
        except (OSError, ValueError) as exc:
            log.warning("no image processor in %s (%s); ImageNet mean/std", self.path, exc)
            proc = None
        size = input_size
        if size is None and _field(proc, "do_center_crop"):
            crop = _field(proc, "crop_size")
            size = _field(crop, "height") or _field(crop, "shortest_edge")
        if size is None:
            resize = _field(proc, "size")
            size = _field(resize, "height") or _field(resize, "shortest_edge")
        self._size = int(size or raw.get("image_size") or DEFAULT_INPUT_SIZE)
        rescale = float(_field(proc, "rescale_factor") or 1 / 255)
        if proc is not None and _field(proc, "do_rescale") is False:
            rescale = 1.0
        if proc is not None and _field(proc, "do_normalize") is False:
            mean, std = (0.0, 0.0, 0.0), (1.0, 1.0, 1.0)
        else:
            mean = tuple(_field(proc, "image_mean") or IMAGENET_MEAN)
            std = tuple(_field(proc, "image_std") or IMAGENET_STD)
        # in 0..255 units: (u8 * rescale - mean) / std == (u8 - mean / rescale) / (std / rescale)
        self._mean = [float(m) / rescale for m in mean]
        self._std = [float(s) / rescale for s in std]
        fill = [min(max(round(m), 0), 255) for m in self._mean]
        self._fill = (fill[0], fill[1], fill[2]) if any(self._mean) else (127, 127, 127)

    @property
    def backbone_id(self) -> str:
        return f"hf-{self.model_type}-{self.config_hash}-{self.pooling}"

    @property
    def input_size(self) -> int:
        return self._size

    @property
    def fill(self) -> tuple[int, int, int]:
        return self._fill

    @property
    def backbone_dim(self) -> int:
        if self._dim is None:
            probe = np.full((1, self._size, self._size, 3), self._fill, dtype=np.uint8)
            with self._lock:
                self._dim = int(self._features(probe).shape[1])
        return self._dim

    def _load(self) -> Any:
        if self._model is None:
            from transformers import AutoModel

            try:
                model = AutoModel.from_pretrained(str(self.path), local_files_only=True)
            except (OSError, ValueError) as exc:
                raise EncoderLoadError(f"cannot load the model in {self.path}: {exc}") from exc
            model.float().eval()
            for p in model.parameters():
                p.requires_grad_(False)
            self._model = model
        return self._model

    def _features(self, crops: np.ndarray) -> np.ndarray:
        model = self._load()
        x = to_input(crops, self._mean, self._std)
        with torch.inference_mode(), deterministic_torch():
            out = model(pixel_values=x)
        feats = self._pool(out).numpy().astype(np.float32)
        if self._dim is None:
            self._dim = int(feats.shape[1])
        return feats

    def _pool(self, out: Any) -> torch.Tensor:
        pooled = getattr(out, "pooler_output", None)
        hidden = getattr(out, "last_hidden_state", None)
        if self.pooling in ("auto", "pooled") and pooled is not None:
            return pooled.flatten(2).mean(-1) if pooled.ndim > 2 else pooled
        if self.pooling == "pooled":
            raise EncoderLoadError(f"{self.path}: the model has no pooler_output; use 'cls'")
        if hidden is None:
            raise EncoderLoadError(f"{self.path}: the model returns no last_hidden_state")
        if hidden.ndim == 3:  # (B, tokens, C): the CLS token
            return hidden[:, 0]
        if hidden.ndim == 4 and self.pooling == "auto":  # (B, C, H, W): average over space
            return hidden.flatten(2).mean(-1)
        raise EncoderLoadError(
            f"{self.path}: cannot take a {self.pooling!r} vector from an output of shape "
            f"{tuple(hidden.shape)}"
        )
