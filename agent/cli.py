"""`pga`: the command line. Sub-commands import their heavy dependencies only when run."""

from __future__ import annotations

import argparse
import logging
import os
import sys
from collections.abc import Callable, Sequence

Handler = Callable[[argparse.Namespace], int]

DEFAULT_ROBOT = "sim"  # the same as skills.protocol (not imported here: keep `pga --help` light)
DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
KINDS = ("sparse", "heterogeneous", "homogeneous", "cluttered")  # world.sampler.KINDS
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")  # what `pga sim snapshot` writes


def _offscreen_gl() -> None:
    """MuJoCo renders offscreen through EGL on a machine without a display."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])


def _image_path(path: str, option: str) -> None:
    """Refuse, before rendering, an image path that cannot be written: a folder, a name
    without an image suffix, or a folder to make where a file is in the way."""
    from pathlib import Path

    from skills.errors import PgaError

    p = Path(path)
    if p.is_dir():
        raise PgaError(f"{option} {path} is a folder: give a file name ending in .png or .jpg")
    if p.suffix.lower() not in IMAGE_SUFFIXES:
        raise PgaError(f"{option} {path}: give a file name ending in .png or .jpg")
    for parent in p.parents:  # the nearest one that exists must be a folder
        if parent.exists():
            if not parent.is_dir():
                raise PgaError(
                    f"{option} {path}: the folder {p.parent} cannot be made, {parent} is a file"
                )
            break


def _sim_snapshot(args: argparse.Namespace) -> int:
    _image_path(args.out, "--out")
    if args.depth is not None:
        _image_path(args.depth, "--depth")
    _offscreen_gl()
    from world.snapshot import snapshot

    written = snapshot(
        household=args.household,
        kind=args.kind,
        seed=args.seed,
        out=args.out,
        depth_out=args.depth,
        noise=args.noise,
    )
    for path in written:
        print(f"wrote {path}")
    return 0


def _sim_node(args: argparse.Namespace) -> int:
    _offscreen_gl()
    from world.node import NodeConfig, serve

    cfg = NodeConfig(
        robot=args.robot,
        listen=args.listen or [DEFAULT_ENDPOINT],
        connect=args.connect or [],
        household=args.household,
        kind=args.kind,
        seed=args.seed,
        fast=args.fast,
        depth_noise=not args.no_noise,
    )
    serve(cfg, ready_file=args.ready_file, parent_pid=args.parent_pid)
    return 0


def _bench(args: argparse.Namespace) -> int:
    _offscreen_gl()
    from benchmarks.cli import run

    return run(args.name, args.bench_args)


def build_parser() -> argparse.ArgumentParser:
    from agent.learn_cli import whole_number

    parser = argparse.ArgumentParser(
        prog="pga",
        description="pga: a home robot that learns your own things from one conversation.",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    sim = sub.add_parser(
        "sim",
        help="run the sim robot node (or: pga sim snapshot …)",
        description="Run the simulated Gen3 Lite robot node, serving the robot over Zenoh.",
    )
    sim.add_argument("--robot", default=DEFAULT_ROBOT, help="robot name in the keys pga/<robot>/…")
    sim.add_argument(
        "--listen",
        action="append",
        help=f"Zenoh endpoint to listen on (default {DEFAULT_ENDPOINT})",
    )
    sim.add_argument("--connect", action="append", help="Zenoh endpoint to connect to")
    sim.add_argument("--household", default="demo", help="household name (default: demo)")
    sim.add_argument(
        "--kind", default="heterogeneous", choices=KINDS, help="first table's arrangement kind"
    )
    sim.add_argument("--seed", type=whole_number(0), default=0, help="first table's seed")
    sim.add_argument("--fast", action="store_true", help="step physics as fast as possible")
    sim.add_argument("--no-noise", action="store_true", help="perfect depth (no D435 noise)")
    sim.add_argument("--ready-file", help=argparse.SUPPRESS)
    sim.add_argument("--parent-pid", type=int, help=argparse.SUPPRESS)  # stop when it is gone
    sim.set_defaults(func=_sim_node)
    sim_sub = sim.add_subparsers(dest="sim_command", required=False, metavar="SIM_COMMAND")
    snap = sim_sub.add_parser("snapshot", help="write the table camera's image of a scene")
    snap.add_argument("--household", default="demo", help="household name (default: demo)")
    snap.add_argument(
        "--kind",
        default="heterogeneous",
        choices=KINDS,
        help="arrangement kind",
    )
    snap.add_argument("--seed", type=whole_number(0), default=0, help="arrangement seed")
    snap.add_argument("--out", default="table.png", help="colour image path (PNG)")
    snap.add_argument("--depth", default=None, help="also write a colourised depth PNG here")
    snap.add_argument("--noise", action="store_true", help="D435-like depth noise")
    snap.set_defaults(func=_sim_snapshot)

    from agent import learn_cli, remote_cli, robot_cli, talk_cli, voice_cli

    robot_cli.add_parser(sub, DEFAULT_ENDPOINT, DEFAULT_ROBOT)
    learn_cli.add_parsers(sub, DEFAULT_ENDPOINT, DEFAULT_ROBOT)
    talk_cli.add_parsers(sub, DEFAULT_ENDPOINT, DEFAULT_ROBOT)
    voice_cli.add_parsers(sub)
    remote_cli.add_parsers(sub, DEFAULT_ENDPOINT, DEFAULT_ROBOT)
    from tui import cli as tui_cli

    tui_cli.add_parser(sub)

    bench = sub.add_parser("bench", help="run a benchmark; results go to benchmarks/results/")
    from benchmarks.cli import BENCHMARKS  # names only: the modules load when one is run

    bench.add_argument("name", help=f"benchmark name: {', '.join(BENCHMARKS)}")
    bench.add_argument("bench_args", nargs=argparse.REMAINDER, help="options of that benchmark")
    bench.set_defaults(func=_bench)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    if args.command in ("robot", "remember", "teach", "train", "say", "script", "chat", "serve"):
        _offscreen_gl()
    handler: Handler = args.func
    from memory.errors import MemoryStoreError  # light: no heavy imports
    from skills.errors import PgaError

    try:
        return handler(args)
    except (PgaError, MemoryStoreError) as exc:  # a damaged or newer memory: say so, exit
        print(f"pga: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except OSError as exc:  # a file or folder the command could not use: one line, no traceback
        print(f"pga: {os_error_line(exc)}", file=sys.stderr)
        return 2


def os_error_line(exc: OSError) -> str:
    """`cannot go on: File exists: /tmp/x` from an OSError."""
    files = [str(f) for f in (exc.filename, exc.filename2) if f is not None]
    return ": ".join(["cannot go on", exc.strerror or str(exc) or type(exc).__name__, *files])


if __name__ == "__main__":
    sys.exit(main())
