"""The instance encoder: a small CNN on native-resolution crops that tells look-alikes apart.

The default encoder (EfficientNet-Lite0 + HSV) sees a crop upsampled from ~60 px to 224 px
through ImageNet features pooled over the whole crop: a blue stripe instead of a red one, or
a different logo, is a few percent of the pixels and barely moves the vector. This network
looks at the crop at about its native size (64 × 64) and is trained for exactly that question —
same object or another one — with a supervised contrastive loss on proposal crops of the
pre-training households (`agent.instance`, `pga train instance`); the evaluation households
share no object with them. On the `kim` home it lifts the mean average precision of finding
a taught object among the Reminiscence's crops from 0.38 (head) to 0.48 when the two are
used together (`instance_space`), mostly on colour cues; logos and printed text at this camera
resolution stay hard (docs/learning.md, "Known limits").

Its embeddings are stored beside the default encoder's, aligned row by row
(`memory` schema v2, `Memory.add_nodes(..., aligned=...)`), so the grounder and every stored
memory keep working; propagation and the look-alike check compare nodes in `instance_space`.

Crop: the box grown by `MARGIN` per side, then squared around its centre to its longer side
(so proportions survive; the square takes in a little of the surroundings rather than padding),
scaled to `STORE` px, bilinear, with a neutral grey where the square leaves the image; the
network sees the central `SIZE` px (training takes random `SIZE` crops of the `STORE` square,
a small shift augmentation). Importing this module does not import torch.
"""

from __future__ import annotations

import functools
import hashlib
import threading
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from skills.encoders.preprocess import check_boxes, check_image

WEIGHTS_PATH = Path(__file__).resolve().parents[1] / "assets" / "instance_cnn.pt"
SIZE = 64  # [px] what the network sees
STORE = 72  # [px] the letterboxed crop (training shifts a SIZE window inside it)
MARGIN = 0.10  # box growth per side, as the default encoder
FILL = (124, 116, 104)  # the ImageNet mean in 0..255: zero after normalisation
WIDTHS = (24, 48, 96, 128)  # channels of the four stages
DIM = 128
MEAN = (0.485, 0.456, 0.406)
STD = (0.229, 0.224, 0.225)
BATCH = 256


def letterbox(image: np.ndarray, box: Any, size: int = STORE) -> np.ndarray:
    """(size, size, 3) uint8: the square around the box grown by MARGIN (side = its longer
    side) scaled to `size`; FILL where the square leaves the image."""
    x1, y1, x2, y2 = (float(v) for v in box)
    w, h = x2 - x1, y2 - y1
    x1, x2, y1, y2 = x1 - MARGIN * w, x2 + MARGIN * w, y1 - MARGIN * h, y2 + MARGIN * h
    side = max(x2 - x1, y2 - y1)
    cx, cy = (x1 + x2) / 2, (y1 + y2) / 2
    extent = (cx - side / 2, cy - side / 2, cx + side / 2, cy + side / 2)
    out = Image.fromarray(image).transform(
        (size, size), Image.Transform.EXTENT, extent, Image.Resampling.BILINEAR, fillcolor=FILL
    )
    return np.asarray(out)


def centre(crops: np.ndarray, size: int = SIZE) -> np.ndarray:
    o = (crops.shape[1] - size) // 2
    return crops[:, o : o + size, o : o + size]


def build_network(widths: tuple[int, ...] = WIDTHS, dim: int = DIM):
    """The CNN: four stages of 3×3 conv + BN + ReLU (two per stage, one in the last) with
    2×2 max-pooling between, mean- and max-pooled, a linear map to `dim`, unit rows."""
    import torch
    from torch import nn

    def stage(c_in: int, c_out: int, n: int) -> list:
        layers: list = []
        for k in range(n):
            layers += [nn.Conv2d(c_in if k == 0 else c_out, c_out, 3, padding=1, bias=False),
                       nn.BatchNorm2d(c_out), nn.ReLU(inplace=True)]  # fmt: skip
        return layers

    class InstanceNet(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            a, b, c, d = widths
            self.features = nn.Sequential(
                *stage(3, a, 2), nn.MaxPool2d(2), *stage(a, b, 2), nn.MaxPool2d(2),
                *stage(b, c, 2), nn.MaxPool2d(2), *stage(c, d, 1),
            )  # fmt: skip
            self.project = nn.Linear(2 * d, dim)

        def forward(self, x):
            h = self.features(x)
            h = torch.cat([h.mean((2, 3)), h.amax((2, 3))], dim=1)
            return nn.functional.normalize(self.project(h), dim=1)

    return InstanceNet()


def to_tensor(crops: np.ndarray):
    """(B, S, S, 3) uint8 -> normalised (B, 3, S, S) float32."""
    from skills.encoders.torch_utils import to_input

    return to_input(crops, [255 * m for m in MEAN], [255 * s for s in STD])


class InstanceEncoder:
    """Crops -> (N, DIM) unit vectors from the trained CNN; deterministic, CPU, thread-safe."""

    def __init__(self, path: Path = WEIGHTS_PATH) -> None:
        import torch

        data = Path(path).read_bytes()
        state = torch.load(path, map_location="cpu", weights_only=True)
        self.net = build_network()
        self.net.load_state_dict(state)
        self.net.eval()
        self._id = f"instance-cnn{SIZE}/{hashlib.sha1(data).hexdigest()[:12]}"
        self._lock = threading.Lock()

    @property
    def encoder_id(self) -> str:
        return self._id

    @property
    def dim(self) -> int:
        return DIM

    def embed(self, image: np.ndarray, boxes: Any) -> np.ndarray:
        img = check_image(image)
        b = check_boxes(boxes, img.shape[1], img.shape[0])
        if len(b) == 0:
            return np.zeros((0, DIM), dtype=np.float32)
        return self.embed_crops(np.stack([letterbox(img, box) for box in b]))

    def embed_crops(self, crops: np.ndarray) -> np.ndarray:
        """(N, STORE, STORE, 3) letterboxed crops -> (N, DIM)."""
        import torch

        out = []
        with self._lock, torch.inference_mode():
            for i in range(0, len(crops), BATCH):
                x = to_tensor(np.ascontiguousarray(centre(crops[i : i + BATCH])))
                out.append(self.net(x).numpy())
        return np.concatenate(out).astype(np.float32) if out else np.zeros((0, DIM), np.float32)


@functools.cache
def shared_instance_encoder() -> InstanceEncoder | None:
    """The committed instance encoder, loaded once; None when its weights are not there."""
    return InstanceEncoder() if WEIGHTS_PATH.exists() else None


def instance_space(head_emb: np.ndarray, inst: np.ndarray | None) -> np.ndarray:
    """Where propagation and the look-alike check compare crops: the head-projected default
    embedding and the instance embedding side by side with equal weight (each unit, the pair
    scaled by 1/√2, so a dot product is the mean of the two cosines). Either alone was worse
    on the `kim` home (mean AP 0.38 head, 0.43 instance, 0.48 together)."""
    if inst is None:
        return np.asarray(head_emb, dtype=np.float32)
    z = np.concatenate([np.asarray(head_emb, np.float32), np.asarray(inst, np.float32)], axis=1)
    return (z / np.sqrt(2.0)).astype(np.float32)
