"""Training the instance encoder (`skills.encoders.instance`): `pga train instance`.

Data: proposal crops of the *pre-training* households (`pretrain_a`, `pretrain_b`) and of the
*synthetic* ones (`synthetic_a`..`c`: the catalog's randomly drawn look-alike groups,
`world.designs.synthetic_groups`) at native resolution, each named by the sim object its box
matches (IoU ≥ 0.5; that truth is used only for these non-evaluation homes), `scenes` seeded
tables per household of every arrangement kind. The synthetic homes take the identities from
69 to 225, most of them in groups of six that differ by one cue.
Training: the supervised contrastive loss (SupCon, temperature 0.1) over batches of 32
objects × 8 crops drawn *by look-alike group* (a group's members come together, so most
negatives in a batch are the look-alikes the encoder must tell apart, not a mug against a
book), with shifts, mirror images and brightness/contrast jitter — never a hue change, since
colour is one of the cues that tell look-alikes apart. One-cycle AdamW, `epochs` passes.
Every run is seeded; the weights and a JSON record of the run go to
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
# world.household's PRETRAIN_HOUSEHOLDS + SYNTHETIC_HOUSEHOLDS (the agent does not import world/)
INSTANCE_HOUSEHOLDS = ("pretrain_a", "pretrain_b", "synthetic_a", "synthetic_b", "synthetic_c")


def collect_crops(
    scenes: int, progress: Progress | None = None, synthetic_scenes: int | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(crops (N, STORE, STORE, 3) uint8, object names (N,), look-alike groups (N,)) from the
    training homes, `scenes` tables of each pre-training home and `synthetic_scenes` (default:
    as many) of each synthetic one; an object without look-alikes is its own group."""
    from agent.simproc import start_sim
    from agent.training import KINDS, match_truth
    from skills.proposals import propose
    from skills.robot import RobotClient

    say = progress or (lambda _f, _m: None)
    xs, ys, gs = [], [], []
    counts = [scenes if h.startswith("pretrain") else synthetic_scenes or scenes
              for h in INSTANCE_HOUSEHOLDS]  # fmt: skip
    done, total = 0, sum(counts)
    for h, house in enumerate(INSTANCE_HOUSEHOLDS):
        with (
            start_sim("--fast", "--household", house, robot="instance") as node,
            RobotClient("instance", [node.endpoint]) as robot,
        ):
            robot.wait_until_ready()
            for s in range(counts[h]):
                robot.sim_reset(KINDS[s % len(KINDS)], FIRST_SEED + 10_000 * h + s, household=house)
                frame = robot.camera()
                boxes = [list(p.box) for p in propose(frame)]
                truth = [o for o in robot.sim_objects(boxes=True) if o["on_table"] and "box" in o]
                for box, t in zip(boxes, match_truth(boxes, truth), strict=True):
                    if t >= 0:
                        xs.append(letterbox(frame.rgb, box))
                        ys.append(f"{house}/{truth[t]['name']}")
                        gs.append(f"{house}/{truth[t].get('group') or truth[t]['name']}")
                done += 1
                say(done / total, f"{house}: table {s + 1}/{counts[h]}")
    return np.stack(xs), np.array(ys), np.array(gs)


def batch_classes(class_group: np.ndarray, per_batch: int, rng: np.random.Generator) -> np.ndarray:
    """`per_batch` distinct classes for one batch, drawn by group: whole look-alike groups in a
    random order (the last one cut to fit), so a batch's negatives are mostly look-alikes.
    `class_group`: (C,) the group index of each class."""
    chosen: list[int] = []
    for g in rng.permutation(int(class_group.max()) + 1):
        members = np.flatnonzero(class_group == g)
        chosen.extend(int(c) for c in rng.permutation(members)[: per_batch - len(chosen)])
        if len(chosen) >= per_batch:
            break
    return np.array(chosen, dtype=np.int64)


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
    groups: np.ndarray | None = None,
):
    """The trained network (eval mode) on (crops, names). Where `groups` (one per crop) is
    given, half of each batch's classes are whole look-alike groups (`batch_classes`) and half
    any others; without it all are drawn at random."""
    import torch

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    classes, yi = np.unique(names, return_inverse=True)
    members = [np.flatnonzero(yi == c) for c in range(len(classes))]
    per_batch = min(CLASSES_PER_BATCH, len(classes))
    class_group = None
    if groups is not None:
        first = np.array([m[0] for m in members])
        class_group = np.unique(np.asarray(groups)[first], return_inverse=True)[1]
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
            if class_group is not None:  # half by group, the rest any other classes
                half = batch_classes(class_group, per_batch // 2, rng)
                rest = rng.permutation(np.setdiff1d(np.arange(len(classes)), half))
                chosen = np.concatenate([half, rest[: per_batch - len(half)]])
            idx = np.concatenate(
                [rng.choice(members[c], CROPS_PER_CLASS, replace=len(members[c]) < CROPS_PER_CLASS)
                 for c in chosen]
            )  # fmt: skip
            loss = supcon(net(_augment(crops[idx], rng)), torch.from_numpy(yi[idx]))
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            total += float(loss.detach())
        say((epoch + 1) / epochs, f"epoch {epoch + 1}/{epochs}, loss {total / steps:.3f}")
    return net.eval()


def train_instance(
    out: Path = WEIGHTS_PATH,
    scenes: int = 500,
    epochs: int = 12,
    synthetic_scenes: int = 300,
    seed: int = 0,
    progress: Progress | None = None,
) -> dict:
    """Collect, train, check on held-out tables, save. Returns the stats."""
    import torch

    from agent.head import retrieval_accuracy
    from skills.encoders.instance import InstanceEncoder

    t0 = time.monotonic()
    crops, names, groups = collect_crops(
        scenes, lambda f, m: (progress or (lambda *_: None))(f / 2, m), synthetic_scenes
    )
    collect_s = time.monotonic() - t0
    order = np.random.default_rng(seed).permutation(len(crops))
    cut = int(0.9 * len(crops))
    tr, va = order[:cut], order[cut:]
    t1 = time.monotonic()
    say = progress or (lambda *_: None)
    net = train(crops[tr], names[tr], epochs, seed, lambda f, m: say(0.5 + f / 2, m), groups[tr])
    train_s = time.monotonic() - t1
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.stem + ".tmp.pt")
    torch.save(net.state_dict(), tmp)
    tmp.replace(out)
    enc = InstanceEncoder(out)
    stats = {
        "crops": len(crops),
        "objects": len(np.unique(names)),
        "households": list(INSTANCE_HOUSEHOLDS),
        "heldout_retrieval": round(
            retrieval_accuracy(enc.embed_crops(crops[va]), names[va], None), 4
        ),
        "collect_seconds": round(collect_s, 1),
        "train_seconds": round(train_s, 1),
        "encoder_id": enc.encoder_id,
        "command": f"pga train instance --scenes {scenes} --synthetic-scenes {synthetic_scenes} "
        f"--epochs {epochs} --seed {seed}",
    }
    out.with_suffix(".json").write_text(json.dumps(stats, indent=2) + "\n")
    return stats
