"""A linear head on top of any encoder: `ProjectedEncoder(base, weights)`.

The hook for a head trained contrastively on views of non-evaluation objects (or on the
owner's own taught views, never on evaluation truth; DESIGN.md, skills/encoder.py): the base
embedding `e` (unit, `dim_in`) becomes `normalise(e @ W)` (`dim_out`). Caching stays in the
base encoder, so a cached crop costs one small matrix product.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np

from skills.encoders.base import Encoder
from skills.encoders.preprocess import l2_normalise


class ProjectedEncoder:
    """`base` followed by `x -> normalise(x @ weights)`; weights (base.dim, dim_out).

    `name` labels the head in the id ("proj" by default); the id also carries a hash of the
    weights, so two heads never share embeddings: "<base id>/proj-<hash12>".
    """

    def __init__(self, base: Encoder, weights: Any, name: str = "proj") -> None:
        w = np.asarray(weights, dtype=np.float32)
        if w.ndim != 2 or w.shape[0] != base.dim or w.shape[1] < 1:
            raise ValueError(
                f"projection weights must have shape ({base.dim}, dim_out) for base encoder "
                f"{base.encoder_id!r}, got {w.shape}"
            )
        if not np.all(np.isfinite(w)):
            raise ValueError("projection weights contain NaN or inf")
        self.base = base
        self.weights = np.ascontiguousarray(w)
        self.weights.setflags(write=False)
        digest = hashlib.sha256(self.weights.tobytes()).hexdigest()[:12]
        self._id = f"{base.encoder_id}/{name}-{digest}"

    @classmethod
    def from_npy(cls, base: Encoder, path: str | Path, name: str = "proj") -> ProjectedEncoder:
        """Weights from a `.npy` file (as `np.save` writes a (dim_in, dim_out) array)."""
        return cls(base, np.load(Path(path), allow_pickle=False), name=name)

    @property
    def encoder_id(self) -> str:
        return self._id

    @property
    def dim(self) -> int:
        return int(self.weights.shape[1])

    def embed(self, image: np.ndarray, boxes: Any) -> np.ndarray:
        base = self.base.embed(image, boxes)
        if len(base) == 0:
            return np.zeros((0, self.dim), dtype=np.float32)
        return l2_normalise(base @ self.weights)
