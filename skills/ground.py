"""Visual grounding: which proposal does an utterance mean — or is it not here?

Given one frame's proposals (a visual embedding, the box, where it stands, its colour) and an
utterance's sentence embedding, the grounder gives a probability over the proposals plus a
"not here" slot. It is a small torch model trained with the negative log-likelihood of the
right box over the candidate boxes of its image (the paper's Eq. 3), with the "not here"
slot as one more candidate so absent objects have a right answer too.

Scoring, per proposal i and utterance t:

    s_i = <P_v v_i, Q_v t> + <P_g g_i, Q_g t> + r(t, g_i)

where v_i is the visual embedding, g_i the geometry + colour features (box, position on the
table, height, rank from left to right and front to back among the proposals, mean colour),
and r a small MLP on both for relations like "on the left"; the "not here" logit is a
function of t alone. Everything is CPU-sized (a few hundred thousand parameters).
"""

from __future__ import annotations

import colorsys
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

NOT_HERE = -1  # index returned when the object is not among the proposals
GEOMETRY_DIM = 20  # see `geometry_features`


@dataclass(frozen=True)
class GrounderConfig:
    visual_dim: int
    text_dim: int = 384  # all-MiniLM-L6-v2
    geometry_dim: int = GEOMETRY_DIM
    joint_dim: int = 192  # shared space of the visual term
    geo_joint_dim: int = 32  # shared space of the geometry term
    hidden: int = 128  # relation MLP width
    dropout: float = 0.1


@dataclass(frozen=True, eq=False)
class FrameInput:
    """What the grounder sees of one frame: one row per proposal."""

    visual: np.ndarray  # (N, visual_dim) float32 unit rows
    geometry: np.ndarray  # (N, GEOMETRY_DIM) float32

    def __post_init__(self) -> None:
        if self.visual.ndim != 2 or self.geometry.ndim != 2:
            raise ValueError("visual and geometry must be 2-D")
        if len(self.visual) != len(self.geometry):
            raise ValueError("one geometry row per proposal")

    def __len__(self) -> int:
        return len(self.visual)


def geometry_features(
    boxes: np.ndarray,
    image_size: tuple[int, int],
    centroids: np.ndarray,
    heights: np.ndarray,
    rgb: np.ndarray,
    table_center: tuple[float, float] = (0.25, 0.0),
    table_half: tuple[float, float] = (0.30, 0.40),
) -> np.ndarray:
    """(N, 20) features of each proposal's place and colour, all roughly in [-1, 1].

    0-3 box corners / image size, 4 box area (sqrt), 5-6 table x / y of the centroid
    (relative to the table centre and half-size), 7 height [dm], 8-9 rank of the proposal
    from left to right and from front to back, 10 distance to the nearest other proposal,
    11 the number of proposals [scaled], 12-13 mean hue (cos / sin of 2π h, weighted by
    saturation) and 14-19 saturation / lightness statistics of the box's pixels.

    Spatial words are the camera's (the robot's) view, as in GVCCI's generated expressions:
    "left" is the image's left (world +y), "in front" is nearer the camera (smaller x).
    """
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    n = len(boxes)
    w, h = image_size
    out = np.zeros((n, GEOMETRY_DIM), dtype=np.float32)
    if n == 0:
        return out
    out[:, 0] = boxes[:, 0] / w
    out[:, 1] = boxes[:, 1] / h
    out[:, 2] = boxes[:, 2] / w
    out[:, 3] = boxes[:, 3] / h
    out[:, 4] = np.sqrt((boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1]) / (w * h))
    c = np.asarray(centroids, dtype=np.float64).reshape(n, -1)
    out[:, 5] = (c[:, 0] - table_center[0]) / table_half[0]
    out[:, 6] = (c[:, 1] - table_center[1]) / table_half[1]
    out[:, 7] = np.asarray(heights, dtype=np.float64) * 10.0
    if n > 1:
        out[:, 8] = _rank(-c[:, 1]) * 2 - 1  # -1 = leftmost in the image (largest y)
        out[:, 9] = _rank(c[:, 0]) * 2 - 1  # -1 = frontmost (nearest the camera, smallest x)
        d = np.linalg.norm(c[:, None, :2] - c[None, :, :2], axis=2) + np.eye(n) * 9.0
        out[:, 10] = np.minimum(d.min(axis=1), 0.5) * 4
    out[:, 11] = min(n, 16) / 16
    for i, (x1, y1, x2, y2) in enumerate(boxes.astype(int)):
        crop = rgb[max(y1, 0) : max(y2, y1 + 1), max(x1, 0) : max(x2, x1 + 1)]
        out[i, 12:20] = _colour_stats(crop)
    return out


def _rank(values: np.ndarray) -> np.ndarray:
    order = np.argsort(values, kind="stable")
    r = np.empty(len(values))
    r[order] = np.arange(len(values))
    return r / max(len(values) - 1, 1)


def _colour_stats(crop: np.ndarray) -> np.ndarray:
    if crop.size == 0:
        return np.zeros(8, dtype=np.float32)
    px = crop.reshape(-1, 3).astype(np.float64) / 255.0
    if len(px) > 400:
        px = px[:: len(px) // 400]
    hsv = np.array([colorsys.rgb_to_hsv(*p) for p in px])
    hue = hsv[:, 0] * 2 * math.pi
    sat, val = hsv[:, 1], hsv[:, 2]
    return np.array(
        [
            float(np.mean(np.cos(hue) * sat)),
            float(np.mean(np.sin(hue) * sat)),
            float(np.mean(sat)),
            float(np.mean(val)),
            float(np.std(val)),
            float(np.mean(val > 0.8)),
            float(np.mean(val < 0.25)),
            float(np.mean(sat > 0.5)),
        ],
        dtype=np.float32,
    )


@dataclass(frozen=True)
class Grounding:
    """The grounder's answer for one frame."""

    probs: np.ndarray  # (N + 1,) over proposals, then "not here"
    best: int  # index of the most likely proposal, or NOT_HERE
    confidence: float  # probability of `best`
    runner_up: int  # second most likely proposal (NOT_HERE when fewer than two)
    margin: float  # probability gap between best and runner-up
    # the proposal the grounder itself would have answered, and its probability then, when a
    # later check of what the object looks like turned the answer into NOT_HERE
    # (`agent.head.among_lookalikes`)
    doubted: int = NOT_HERE
    doubted_confidence: float = 0.0
    # where the answer is NOT_HERE and nothing was doubted: a proposal that looks like the
    # object usually does (`agent.head.looks_like_own`), worth asking about
    looks_like: int = NOT_HERE
    # `best` looks less like the object than 90 % of its own table appearances did
    # (`agent.head.among_lookalikes`): the agent asks before it acts on it
    unusual: bool = False

    @property
    def not_here(self) -> float:
        return float(self.probs[-1])


def grounding_from_probs(probs: np.ndarray, threshold: float) -> Grounding:
    """The answer for (N + 1,) probabilities: the best proposal, or NOT_HERE when the "not
    here" slot wins or the best is below `threshold`."""
    n = len(probs) - 1
    order = np.argsort(-probs[:n], kind="stable")
    best = int(order[0]) if n else NOT_HERE
    runner = int(order[1]) if n > 1 else NOT_HERE
    p_best = float(probs[best]) if n else float(probs[-1])
    p_run = float(probs[runner]) if runner != NOT_HERE else 0.0
    if n == 0 or probs[-1] >= p_best or p_best < threshold:
        return Grounding(probs, NOT_HERE, float(probs[-1]), best, p_best - p_run)
    return Grounding(probs, best, p_best, runner, p_best - p_run)


@dataclass
class TrainExample:
    """One Eq. 3 term: a frame's candidates, an utterance, and the right answer."""

    frame: FrameInput
    text: np.ndarray  # (text_dim,) unit vector
    target: int  # index into the frame's proposals, or NOT_HERE
    weight: float = 1.0
    group: str = field(default="")  # e.g. "generic" / "personal" for reporting
    soft: np.ndarray | None = None  # (N + 1,) target distribution instead of `target`
    # (distillation from another model: "learning without forgetting")


def _torch():
    import torch

    return torch


def build_model(cfg: GrounderConfig):
    """The torch module (kept in a function: importing this file loads no torch)."""
    torch = _torch()
    nn = torch.nn

    class GrounderNet(nn.Module):  # type: ignore[name-defined]
        def __init__(self) -> None:
            super().__init__()
            self.cfg = cfg
            self.v = nn.Sequential(nn.Linear(cfg.visual_dim, cfg.joint_dim))
            self.tv = nn.Sequential(
                nn.Linear(cfg.text_dim, cfg.joint_dim * 2), nn.GELU(),
                nn.Linear(cfg.joint_dim * 2, cfg.joint_dim),
            )  # fmt: skip
            self.g = nn.Sequential(nn.Linear(cfg.geometry_dim, cfg.geo_joint_dim))
            self.tg = nn.Linear(cfg.text_dim, cfg.geo_joint_dim)
            self.rel = nn.Sequential(
                nn.Linear(cfg.text_dim + cfg.geometry_dim, cfg.hidden), nn.GELU(),
                nn.Dropout(cfg.dropout), nn.Linear(cfg.hidden, 1),
            )  # fmt: skip
            self.null = nn.Sequential(
                nn.Linear(cfg.text_dim, cfg.hidden), nn.GELU(), nn.Linear(cfg.hidden, 1)
            )
            self.scale = nn.Parameter(torch.tensor(10.0))

        def forward(self, visual, geometry, text, mask):
            """visual (B, N, Dv), geometry (B, N, G), text (B, Dt), mask (B, N) bool.

            Returns logits (B, N + 1): the proposals, then "not here"."""
            vt = self.tv(text)  # (B, J)
            vv = self.v(visual)  # (B, N, J)
            s_vis = torch.einsum("bnj,bj->bn", nn.functional.normalize(vv, dim=-1),
                                 nn.functional.normalize(vt, dim=-1)) * self.scale  # fmt: skip
            s_geo = torch.einsum("bnj,bj->bn", self.g(geometry), self.tg(text))
            t_rep = text[:, None, :].expand(-1, visual.shape[1], -1)
            s_rel = self.rel(torch.cat([t_rep, geometry], dim=-1)).squeeze(-1)
            logits = s_vis + s_geo + s_rel
            logits = logits.masked_fill(~mask, -1e4)
            null = self.null(text)  # (B, 1)
            return torch.cat([logits, null], dim=1)

    return GrounderNet()


def _collate(examples: Sequence[TrainExample], cfg: GrounderConfig):
    torch = _torch()
    b = len(examples)
    n = max(1, max(len(e.frame) for e in examples))
    vis = np.zeros((b, n, cfg.visual_dim), dtype=np.float32)
    geo = np.zeros((b, n, cfg.geometry_dim), dtype=np.float32)
    mask = np.zeros((b, n), dtype=bool)
    text = np.stack([e.text for e in examples]).astype(np.float32)
    target = np.zeros((b, n + 1), dtype=np.float32)  # a distribution per example
    weight = np.array([e.weight for e in examples], dtype=np.float32)
    for i, e in enumerate(examples):
        k = len(e.frame)
        vis[i, :k] = e.frame.visual
        geo[i, :k] = e.frame.geometry
        mask[i, :k] = True
        if e.soft is not None:
            target[i, :k] = e.soft[:k]
            target[i, n] = e.soft[k]
        else:
            target[i, n if e.target == NOT_HERE else e.target] = 1.0
    return (torch.from_numpy(vis), torch.from_numpy(geo), torch.from_numpy(text),
            torch.from_numpy(mask), torch.from_numpy(target), torch.from_numpy(weight))  # fmt: skip


def eq3_loss(logits, target, weight=None):
    """The paper's Eq. 3: -log P(right box | image, utterance), averaged (weighted).

    `logits` (B, N + 1) include the "not here" slot last. `target` is either the index of
    the right answer (B,) or a target distribution (B, N + 1): one-hot rows are exactly
    Eq. 3, soft rows distil another model's answer."""
    torch = _torch()
    logp = torch.log_softmax(logits, dim=1)
    if target.dim() == 1:
        nll = -logp.gather(1, target[:, None]).squeeze(1)
    else:
        nll = -(target * logp).sum(1)
    if weight is None:
        return nll.mean()
    return (nll * weight).sum() / weight.sum().clamp(min=1e-9)


@dataclass
class TrainConfig:
    epochs: int = 30
    batch_size: int = 64
    lr: float = 2e-3
    weight_decay: float = 1e-4
    seed: int = 0
    anchor: float = 0.0  # L2 pull towards the starting weights (keeps generic grounding)
    max_seconds: float | None = None  # stop early when over this wall time


class Grounder:
    """A trained grounding model: `ground(frame, text)`; `fit` trains or fine-tunes it."""

    def __init__(self, cfg: GrounderConfig, model=None, threshold: float = 0.5) -> None:
        self.cfg = cfg
        self.model = model if model is not None else build_model(cfg)
        self.threshold = threshold  # below this confidence a proposal is "not here"
        self.meta: dict = {}

    # -- inference ---------------------------------------------------------------------------
    def probabilities(self, frame: FrameInput, text: np.ndarray) -> np.ndarray:
        torch = _torch()
        ex = TrainExample(frame, np.asarray(text, dtype=np.float32), NOT_HERE)
        vis, geo, txt, mask, _, _ = _collate([ex], self.cfg)
        self.model.eval()
        with torch.inference_mode():
            logits = self.model(vis, geo, txt, mask)[0]
        n = len(frame)
        logits = torch.cat([logits[:n], logits[-1:]])
        return torch.softmax(logits, dim=0).numpy()

    def ground(self, frame: FrameInput, text: np.ndarray) -> Grounding:
        return grounding_from_probs(self.probabilities(frame, text), self.threshold)

    # -- training ----------------------------------------------------------------------------
    def fit(
        self,
        examples: Sequence[TrainExample],
        cfg: TrainConfig | None = None,
        progress=None,
    ) -> list[float]:
        """Train on `examples` (Eq. 3); returns the mean loss per epoch."""
        import time

        torch = _torch()
        cfg = cfg or TrainConfig()
        if not examples:
            raise ValueError("no training examples")
        torch.manual_seed(cfg.seed)
        rng = np.random.default_rng(cfg.seed)
        anchor = [p.detach().clone() for p in self.model.parameters()] if cfg.anchor > 0 else None
        opt = torch.optim.AdamW(self.model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
        steps = cfg.epochs * math.ceil(len(examples) / cfg.batch_size)
        sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=cfg.lr, total_steps=max(steps, 1))
        losses: list[float] = []
        t0 = time.monotonic()
        self.model.train()
        for epoch in range(cfg.epochs):
            order = rng.permutation(len(examples))
            total, count = 0.0, 0
            for i in range(0, len(order), cfg.batch_size):
                batch = [examples[j] for j in order[i : i + cfg.batch_size]]
                vis, geo, txt, mask, target, weight = _collate(batch, self.cfg)
                loss = eq3_loss(self.model(vis, geo, txt, mask), target, weight)
                if anchor is not None:
                    drift = sum(
                        ((p - a) ** 2).sum()
                        for p, a in zip(self.model.parameters(), anchor, strict=True)
                    )
                    loss = loss + cfg.anchor * drift
                opt.zero_grad()
                loss.backward()
                opt.step()
                sched.step()
                total += float(loss.detach()) * len(batch)
                count += len(batch)
            losses.append(total / max(count, 1))
            if progress is not None:
                progress((epoch + 1) / cfg.epochs, f"epoch {epoch + 1}/{cfg.epochs}")
            if cfg.max_seconds is not None and time.monotonic() - t0 > cfg.max_seconds:
                break
        self.model.eval()
        return losses

    def calibrate(self, examples: Sequence[TrainExample], min_precision: float = 0.9) -> float:
        """Pick the confidence threshold on held-out examples: the lowest one whose accepted
        answers (best proposal over the threshold) are right at least `min_precision` of the
        time; absent-object examples (target NOT_HERE) count as errors when accepted."""
        scored = []
        for ex in examples:
            probs = self.probabilities(ex.frame, ex.text)
            n = len(ex.frame)
            best = int(np.argmax(probs[:n])) if n else NOT_HERE
            conf = float(probs[best]) if n and probs[best] > probs[-1] else 0.0
            scored.append((conf, best == ex.target))
        scored.sort(key=lambda s: -s[0])
        threshold, right = 0.99, 0
        for k, (conf, ok) in enumerate(scored, start=1):
            right += ok
            if right / k >= min_precision:
                threshold = conf
        self.threshold = float(min(max(threshold, 0.05), 0.99))
        return self.threshold

    # -- persistence -------------------------------------------------------------------------
    def to_bytes(self) -> bytes:
        torch = _torch()
        buf = io.BytesIO()
        state = {
            "config": self.cfg.__dict__,
            "threshold": self.threshold,
            "meta": self.meta,
            "weights": self.model.state_dict(),
        }
        torch.save(state, buf)
        return buf.getvalue()

    @classmethod
    def from_bytes(cls, data: bytes) -> Grounder:
        torch = _torch()
        state = torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)
        cfg = GrounderConfig(**state["config"])
        g = cls(cfg, threshold=float(state["threshold"]))
        g.model.load_state_dict(state["weights"])
        g.model.eval()
        g.meta = dict(state.get("meta", {}))
        return g

    def copy(self) -> Grounder:
        return Grounder.from_bytes(self.to_bytes())


def frame_input(frame, proposals, encoder) -> FrameInput:
    """The grounder's view of a frame: visual embeddings + geometry of its proposals.

    `proposals` is a `skills.proposals.Proposals` (or a sequence of proposals with `box`,
    `centroid` and `height`); `encoder` an `Encoder` (skills.encoder).
    """
    props = list(proposals)
    boxes = np.array([p.box for p in props], dtype=np.float64).reshape(-1, 4)
    if len(props) == 0:
        return FrameInput(
            np.zeros((0, encoder.dim), dtype=np.float32),
            np.zeros((0, GEOMETRY_DIM), dtype=np.float32),
        )
    visual = encoder.embed(frame.rgb, boxes)
    k = frame.intrinsics
    geometry = geometry_features(
        boxes,
        (k.width, k.height),
        np.array([p.centroid for p in props]),
        np.array([p.height for p in props]),
        frame.rgb,
    )
    return FrameInput(np.asarray(visual, dtype=np.float32), geometry)
