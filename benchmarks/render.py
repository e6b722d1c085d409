"""`pga bench render`: RGB-D frames per second of the table camera at 640 x 480."""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Sequence

from benchmarks import results
from benchmarks.cli import command_line


def main(argv: Sequence[str]) -> int:
    parser = argparse.ArgumentParser(prog="pga bench render", description=__doc__)
    parser.add_argument("--household", default="demo")
    parser.add_argument("--kind", default="cluttered")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--frames", type=int, default=60, help="frames per repeat")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)

    from world.household import load_household
    from world.sampler import lay, sample
    from world.scene import Scene

    household = load_household(args.household)
    t0 = time.perf_counter()
    with Scene(household.instances) as scene:
        build_s = time.perf_counter() - t0
        lay(scene, sample(household.instances, args.kind, args.seed))
        t0 = time.perf_counter()
        scene.render()
        first_ms = (time.perf_counter() - t0) * 1000
        fps, rgb_ms, depth_ms = [], [], []
        r = scene.renderer
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            for _ in range(args.frames):
                scene.render()
            fps.append(args.frames / (time.perf_counter() - t0))
            t0 = time.perf_counter()
            for _ in range(args.frames):
                r.update_scene(scene.data, camera="camera")
                r.render()
            rgb_ms.append((time.perf_counter() - t0) * 1000 / args.frames)
            r.enable_depth_rendering()
            t0 = time.perf_counter()
            for _ in range(args.frames):
                r.update_scene(scene.data, camera="camera")
                r.render()
            depth_ms.append((time.perf_counter() - t0) * 1000 / args.frames)
            r.disable_depth_rendering()

    metrics = {
        "rgbd_fps_median": round(statistics.median(fps), 2),
        "rgbd_fps_min": round(min(fps), 2),
        "rgbd_fps_max": round(max(fps), 2),
        "rgb_ms_median": round(statistics.median(rgb_ms), 2),
        "depth_ms_median": round(statistics.median(depth_ms), 2),
        "first_frame_ms": round(first_ms, 1),
        "scene_build_s": round(build_s, 2),
        "objects_in_model": len(household.instances),
    }
    notes = (
        f"{args.repeats} repeats of {args.frames} frames, `{args.kind}` table of household "
        f"`{args.household}` (seed {args.seed}); one RGB-D frame = a colour render, a depth render "
        "and the copy into an `RGBDFrame`. Software rendering (Mesa llvmpipe through EGL), no GPU. "
        "The first frame includes creating the GL context."
    )
    res = results.BenchResult("render", args.seed, metrics, notes=notes)
    path = results.write(res, command_line("render", argv))
    for k, v in metrics.items():
        print(f"{k:>20}: {v}")
    print(f"wrote {path}")
    return 0
