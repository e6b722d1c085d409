"""Small torch helpers shared by the backbones (this module imports torch)."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Sequence

import numpy as np
import torch


@contextlib.contextmanager
def deterministic_torch() -> Iterator[None]:
    """Deterministic algorithms for the duration, the caller's setting restored after."""
    enabled = torch.are_deterministic_algorithms_enabled()
    warn_only = torch.is_deterministic_algorithms_warn_only_enabled()
    torch.use_deterministic_algorithms(True)
    try:
        yield
    finally:
        torch.use_deterministic_algorithms(enabled, warn_only=warn_only)


def to_input(
    crops: np.ndarray, mean: float | Sequence[float], std: float | Sequence[float]
) -> torch.Tensor:
    """(B, S, S, 3) uint8 -> (B, 3, S, S) float32 `(x - mean) / std`, mean/std in 0..255 units."""
    x = torch.from_numpy(np.ascontiguousarray(crops)).permute(0, 3, 1, 2).to(torch.float32)
    mean_t = torch.as_tensor(mean, dtype=torch.float32).reshape(1, -1, 1, 1)
    std_t = torch.as_tensor(std, dtype=torch.float32).reshape(1, -1, 1, 1)
    return ((x - mean_t) / std_t).contiguous()
