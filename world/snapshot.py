"""`pga sim snapshot`: render one seeded table so a person can look at the scene."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from world.household import load_household
from world.sampler import check_settled, lay, sample
from world.scene import CameraConfig, Scene, SceneConfig


def colourise_depth(depth: np.ndarray) -> Image.Image:
    """Depth [m] as a turbo-like colour image; pixels without a reading are black."""
    valid = depth > 0
    out = np.zeros((*depth.shape, 3), dtype=np.uint8)
    if valid.any():
        lo, hi = np.percentile(depth[valid], [1, 99])
        t = np.clip((depth - lo) / max(hi - lo, 1e-6), 0.0, 1.0)
        # A compact blue -> cyan -> yellow -> red ramp (near = red).
        t = 1.0 - t
        r = np.clip(1.5 - np.abs(4 * t - 3), 0, 1)
        g = np.clip(1.5 - np.abs(4 * t - 2), 0, 1)
        b = np.clip(1.5 - np.abs(4 * t - 1), 0, 1)
        rgb = (np.stack([r, g, b], -1) * 255).astype(np.uint8)
        out[valid] = rgb[valid]
    return Image.fromarray(out)


def snapshot(
    household: str,
    kind: str,
    seed: int,
    out: str | Path,
    depth_out: str | Path | None = None,
    noise: bool = False,
) -> list[Path]:
    """Lay the table, render it, write the PNG(s); returns the paths written."""
    home = load_household(household)
    cfg = SceneConfig(camera=CameraConfig(depth_noise=noise))
    with Scene(home.instances, cfg) as scene:
        arrangement = sample(home.instances, kind, seed)
        lay(scene, arrangement)
        problems = check_settled(scene, arrangement)
        frame = scene.render(np.random.default_rng(seed))
    if problems:
        raise RuntimeError("the scene did not settle: " + "; ".join(problems))
    written = [Path(out)]
    written[0].parent.mkdir(parents=True, exist_ok=True)  # a new folder for the pictures
    Image.fromarray(frame.rgb).save(written[0])
    if depth_out is not None:
        written.append(Path(depth_out))
        written[1].parent.mkdir(parents=True, exist_ok=True)
        colourise_depth(frame.depth).save(written[1])
    return written
