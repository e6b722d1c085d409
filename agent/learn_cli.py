"""`pga remember`, `pga teach`, `pga train generic|personal`: learning from the command line."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable

from agent.runtime import GENERIC_CHECKPOINT, load_generic, memory_path, robot_connection

# Rotate-and-capture spins the object within +-2.4 rad (skills.capture.SPIN_RANGE): at 60 views
# its spins are under 0.12 rad apart, near-duplicates that only make the teach slower.
MAX_VIEWS = 60


def _bar(fraction: float, message: str) -> None:
    width = 30
    done = round(max(0.0, min(1.0, fraction)) * width)
    end = "\n" if fraction >= 1.0 else ""
    print(
        f"\r[{'#' * done}{'.' * (width - done)}] {fraction:4.0%} {message[:60]:<60}",
        end=end,
        file=sys.stderr,
        flush=True,
    )


def whole_number(low: int, high: int | None = None) -> Callable[[str], int]:
    """An argparse `type`: an int from `low` (to `high`), refused while parsing otherwise."""

    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if n < low or (high is not None and n > high):
            span = f"from {low} to {high}" if high is not None else f"{low} or more"
            raise argparse.ArgumentTypeError(f"must be {span}, not {n}")
        return n

    return parse


def _memory_name(what: str, strip_my: bool = False) -> Callable[[str], str]:
    """An argparse `type`: a name the memory accepts (not empty, not overlong)."""

    def parse(text: str) -> str:
        from memory.base import clean_name

        try:
            clean_name(_name(text) if strip_my else text, what)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
        return text

    return parse


def add_parsers(sub: argparse._SubParsersAction, endpoint: str, robot: str) -> None:
    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument(
            "--memory", help="memory folder (default $PGA_MEMORY, else ~/.local/share/pga/memory)"
        )
        p.add_argument(
            "--connect",
            default=endpoint,
            help="robot node endpoint; a sim node is started if none answers there",
        )
        p.add_argument("--robot", default=robot)
        p.add_argument("--household", default="demo", help="household of the started sim")

    r = sub.add_parser("remember", help="collect the Reminiscence: pictures of the home's tables")
    common(r)
    r.add_argument("-n", type=whole_number(1), default=400, help="number of tables (default 400)")
    r.add_argument("--seed", type=whole_number(0), default=0)
    r.set_defaults(func=_remember)

    t = sub.add_parser("teach", help="learn the object on the show spot as a personal object")
    common(t)
    t.add_argument(
        "--name",
        required=True,
        type=_memory_name("object name", strip_my=True),
        help='e.g. "my sleeping pills" or "sleeping pills"',
    )
    t.add_argument(
        "--owner",
        default="Alex",
        type=_memory_name("owner name"),
        help="whose object it is (default Alex)",
    )
    t.add_argument("--paraphrase", action="append", default=[], help="another way to say it")
    t.add_argument(
        "--show",
        metavar="INSTANCE",
        help="sim only: put this object on the show spot first (e.g. pill_bottle_03)",
    )
    t.add_argument(
        "--views",
        type=whole_number(1, MAX_VIEWS),
        default=10,
        help=f"A, views in rotate-and-capture (1 to {MAX_VIEWS}, default 10)",
    )
    t.add_argument("--no-train", action="store_true", help="skip propagation and fine-tuning")
    t.set_defaults(func=_teach)

    tr = sub.add_parser("train", help="train the grounding model")
    trs = tr.add_subparsers(dest="train_command", required=True, metavar="WHAT")
    g = trs.add_parser("generic", help="pre-train on the pre-training households (GVCCI-style)")
    g.add_argument("--out", default=str(GENERIC_CHECKPOINT))
    g.add_argument("--scenes", type=int, default=150, help="tables per pre-training household")
    g.add_argument("--epochs", type=int, default=20)
    g.add_argument("--seed", type=int, default=0)
    g.set_defaults(func=_train_generic)
    hd = trs.add_parser("head", help="train the instance head on the pre-training households")
    hd.add_argument("--scenes", type=int, default=150, help="tables per pre-training household")
    hd.add_argument("--seed", type=int, default=0)
    hd.set_defaults(func=_train_head)
    ins = trs.add_parser(
        "instance", help="train the instance encoder (a small CNN) on the pre-training households"
    )
    ins.add_argument("--scenes", type=int, default=500, help="tables per pre-training household")
    ins.add_argument("--epochs", type=int, default=12)
    ins.add_argument("--seed", type=int, default=0)
    ins.set_defaults(func=_train_instance)
    p = trs.add_parser("personal", help="propagate and fine-tune on the memory's objects")
    p.add_argument("--memory")
    p.set_defaults(func=_train_personal)


def _open_memory(args: argparse.Namespace):
    """The memory to learn into, made if new (the first `pga remember` makes it)."""
    from memory import Memory

    return Memory.open(memory_path(args.memory))


def _existing_memory(args: argparse.Namespace):
    """The memory to train from; a folder without one is refused (as `pga memory` does)
    rather than made: a mistyped --memory must not leave an empty memory behind."""
    from agent.talk_cli import _open as open_existing

    return open_existing(args)


def _check_household(name: str) -> None:
    """An unknown household is refused before anything is started or made (the sim would
    refuse it later, leaving a new empty memory behind)."""
    from world.household import load_household

    load_household(name)  # UnknownHouseholdError (a PgaError) lists the households


def _remember(args: argparse.Namespace) -> int:
    from agent.learning import remember
    from skills.encoder import load_encoder

    _check_household(args.household)
    encoder = load_encoder()
    with (
        _open_memory(args) as mem,
        robot_connection(args.connect, args.robot, args.household) as robot,
    ):
        stats = remember(
            robot, mem, encoder, args.household, n=args.n, seed=args.seed, progress=_bar
        )
    print(
        f"Reminiscence: {stats.tables} new tables ({stats.skipped} already known), "
        f"{stats.nodes} object nodes, {stats.seconds:.0f} s"
    )
    return 0


def _name(text: str) -> str:
    """The object's name without the "my" a person says it with ("my" alone: no name)."""
    t = text.strip()
    return t[2:].strip() if t.lower() == "my" or t.lower().startswith("my ") else t


def _teach(args: argparse.Namespace) -> int:
    from agent.learning import rollback_on_error, run_propagation, teach
    from agent.personal import train_personal
    from skills.encoder import load_encoder
    from skills.text import shared_text_encoder

    _check_household(args.household)
    encoder = load_encoder()
    name = _name(args.name)
    t0 = time.monotonic()
    with robot_connection(args.connect, args.robot, args.household) as robot:
        if args.show:  # an unknown instance is refused here, before the memory is opened
            robot.sim_place(args.show, spot="show")
        with _open_memory(args) as mem, rollback_on_error(mem, _not_learned(args.owner, name)):
            result = teach(
                robot,
                mem,
                encoder,
                args.owner,
                name,
                args.paraphrase,
                n_views=args.views,
                progress=_bar,
            )
            print(f"learned {args.owner}'s {name}: 1 shown image + {result.views} views")
            if not args.no_train:
                stats = run_propagation(mem, encoder.encoder_id)
                found = stats.propagated.get(result.object_id, 0)
                tables = mem.stats().images.get("reminiscence", 0)
                print(f"found it in {found} places among my {tables} pictures")
                mem.advance_teach(result.teach_id, "propagated")
                train_personal(
                    mem, load_generic(), encoder.encoder_id, shared_text_encoder(),
                    progress=_bar, likely=stats.likely,
                )  # fmt: skip
                mem.advance_teach(result.teach_id, "finetuned")
            mem.advance_teach(result.teach_id, "done")
    print(f"ready in {time.monotonic() - t0:.0f} s")
    return 0


def _not_learned(owner: str, name: str) -> Callable[[], None]:
    """What a failed or interrupted teach prints once it is rolled back."""

    def say() -> None:
        print(file=sys.stderr)  # end the progress bar's line
        print(
            f"pga: {owner}'s {name} was not learned; what this teach stored is undone",
            file=sys.stderr,
        )

    return say


def _train_generic(args: argparse.Namespace) -> int:
    from agent.training import train_generic

    stats = train_generic(
        args.out,
        scenes_per_household=args.scenes,
        epochs=args.epochs,
        seed=args.seed,
        progress=_bar,
    )
    for k, v in stats.items():
        print(f"{k:>16}: {v}")
    return 0


def _train_head(args: argparse.Namespace) -> int:
    from agent.head import train_head

    stats = train_head(scenes=args.scenes, seed=args.seed, progress=_bar)
    for k, v in stats.items():
        print(f"{k:>16}: {v}")
    return 0


def _train_instance(args: argparse.Namespace) -> int:
    import torch

    from agent.instance import train_instance

    torch.set_num_threads(2)
    stats = train_instance(scenes=args.scenes, epochs=args.epochs, seed=args.seed, progress=_bar)
    for k, v in stats.items():
        print(f"{k:>18}: {v}")
    return 0


def _train_personal(args: argparse.Namespace) -> int:
    from agent.learning import run_propagation
    from agent.personal import train_personal
    from skills.encoder import load_encoder
    from skills.text import shared_text_encoder

    with _existing_memory(args) as mem:
        encoder = load_encoder()
        stats = run_propagation(mem, encoder.encoder_id)
        print(
            f"propagation: {sum(stats.propagated.values())} nodes labelled, "
            f"{stats.iterations} iterations"
        )
        model = train_personal(
            mem, load_generic(), encoder.encoder_id, shared_text_encoder(), progress=_bar,
            likely=stats.likely,
        )  # fmt: skip
    print(f"personal model trained on {model.meta.get('examples')} examples")
    return 0
