"""Training the instance encoder (`skills.encoders.instance`): `pga train instance`.

Data: proposal crops of the *pre-training* households (`pretrain_a`, `pretrain_b`) at native
resolution, each named by the sim object its box matches (IoU ≥ 0.5; that truth is used only
for these non-evaluation homes), `scenes` seeded tables per household of every arrangement kind.
Training: the supervised contrastive loss (SupCon, temperature 0.1) over balanced batches
(32 objects × 8 crops), with shifts, mirror images and brightness/contrast jitter — never a
hue change, since colour is one of the cues that tell look-alikes apart. One-cycle AdamW,
`epochs` passes. Every run is seeded; the weights and a JSON record of the run go to
`skills/assets/instance_cnn.pt` / `.json`.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from skills.encoders.instance import SIZE, WEIGHTS_PATH, build_network, letterbox, to_tensor

Progress = Callable[[float, str], None]
FIRST_SEED = 300_000  # tables far from the generic-training and head seeds
CLASSES_PER_BATCH = 32
CROPS_PER_CLASS = 8
TEMPERATURE = 0.1


def collect_crops(scenes: int, progress: Progress | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(crops (N, STORE, STORE, 3) uint8, object names (N,)) from the pre-training homes."""
    from agent.simproc import start_sim
    from agent.training import KINDS, PRETRAIN_HOUSEHOLDS, match_truth
    from skills.proposals import propose
    from skills.robot import RobotClient

    say = progress or (lambda _f, _m: None)
    xs, ys = [], []
    for h, house in enumerate(PRETRAIN_HOUSEHOLDS):
        with (
            start_sim("--fast", "--household", house, robot="instance") as node,
            RobotClient("instance", [node.endpoint]) as robot,
        ):
            robot.wait_until_ready()
            for s in range(scenes):
                robot.sim_reset(KINDS[s % len(KINDS)], FIRST_SEED + 10_000 * h + s, household=house)
                frame = robot.camera()
                boxes = [list(p.box) for p in propose(frame)]
                truth = [o for o in robot.sim_objects(boxes=True) if o["on_table"] and "box" in o]
                for box, t in zip(boxes, match_truth(boxes, truth), strict=True):
                    if t >= 0:
                        xs.append(letterbox(frame.rgb, box))
                        ys.append(f"{house}/{truth[t]['name']}")
                n = len(PRETRAIN_HOUSEHOLDS)
                say((h + (s + 1) / scenes) / n, f"{house}: table {s + 1}/{scenes}")
    return np.stack(xs), np.array(ys)


def _augment(crops: np.ndarray, rng: np.random.Generator):
    import torch

    b = len(crops)
    out = np.empty((b, SIZE, SIZE, 3), dtype=np.uint8)
    room = crops.shape[1] - SIZE
    for i in range(b):
        ox, oy = rng.integers(0, room + 1, 2)
        c = crops[i, oy : oy + SIZE, ox : ox + SIZE]
        out[i] = c[:, ::-1] if rng.random() < 0.5 else c
    x = to_tensor(out)
    gain = torch.from_numpy(rng.uniform(0.85, 1.15, (b, 1, 1, 1))).float()
    shift = torch.from_numpy(rng.uniform(-0.15, 0.15, (b, 1, 1, 1))).float()
    return x * gain + shift


def supcon(z, labels, temperature: float = TEMPERATURE):
    """Supervised contrastive loss of unit rows `z` (B, D) with integer `labels` (B,)."""
    import torch

    sim = z @ z.T / temperature
    eye = torch.eye(len(z), dtype=torch.bool)
    sim = sim.masked_fill(eye, -1e9)
    pos = (labels[:, None] == labels[None, :]) & ~eye
    logp = torch.log_softmax(sim, dim=1)
    return (-(logp * pos).sum(1) / pos.sum(1).clamp(min=1)).mean()


def train(
    crops: np.ndarray,
    names: np.ndarray,
    epochs: int = 12,
    seed: int = 0,
    progress: Progress | None = None,
):
    """The trained network (eval mode) on (crops, names)."""
    import torch

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    classes, yi = np.unique(names, return_inverse=True)
    members = [np.flatnonzero(yi == c) for c in range(len(classes))]
    per_batch = min(CLASSES_PER_BATCH, len(classes))
    steps = max(1, len(crops) // (per_batch * CROPS_PER_CLASS))
    net = build_network()
    opt = torch.optim.AdamW(net.parameters(), 2e-3, weight_decay=1e-4)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, 3e-3, total_steps=epochs * steps)
    say = progress or (lambda _f, _m: None)
    for epoch in range(epochs):
        net.train()
        total = 0.0
        for _ in range(steps):
            chosen = rng.choice(len(classes), per_batch, replace=False)
            idx = np.concatenate(
                [rng.choice(members[c], CROPS_PER_CLASS, replace=len(members[c]) < CROPS_PER_CLASS)
                 for c in chosen]
            )  # fmt: skip
            loss = supcon(net(_augment(crops[idx], rng)), torch.from_numpy(yi[idx]))
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            total += float(loss)
        say((epoch + 1) / epochs, f"epoch {epoch + 1}/{epochs}, loss {total / steps:.3f}")
    return net.eval()


def train_instance(
    out: Path = WEIGHTS_PATH,
    scenes: int = 500,
    epochs: int = 12,
    seed: int = 0,
    progress: Progress | None = None,
) -> dict:
    """Collect, train, check on held-out tables, save. Returns the stats."""
    import torch

    from agent.head import retrieval_accuracy
    from skills.encoders.instance import InstanceEncoder

    t0 = time.monotonic()
    crops, names = collect_crops(scenes, lambda f, m: (progress or (lambda *_: None))(f / 2, m))
    collect_s = time.monotonic() - t0
    order = np.random.default_rng(seed).permutation(len(crops))
    cut = int(0.9 * len(crops))
    tr, va = order[:cut], order[cut:]
    t1 = time.monotonic()
    net = train(crops[tr], names[tr], epochs, seed,
                lambda f, m: (progress or (lambda *_: None))(0.5 + f / 2, m))  # fmt: skip
    train_s = time.monotonic() - t1
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.stem + ".tmp.pt")
    torch.save(net.state_dict(), tmp)
    tmp.replace(out)
    enc = InstanceEncoder(out)
    stats = {
        "crops": len(crops),
        "objects": len(np.unique(names)),
        "heldout_retrieval": round(
            retrieval_accuracy(enc.embed_crops(crops[va]), names[va], None), 4
        ),
        "collect_seconds": round(collect_s, 1),
        "train_seconds": round(train_s, 1),
        "encoder_id": enc.encoder_id,
        "command": f"pga train instance --scenes {scenes} --epochs {epochs} --seed {seed}",
    }
    out.with_suffix(".json").write_text(json.dumps(stats, indent=2) + "\n")
    return stats
