"""`pga say`, `pga script`, `pga memory …`: talking to the agent and editing its memory."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from agent.runtime import memory_path


def add_parsers(sub: argparse._SubParsersAction, endpoint: str, robot: str) -> None:
    say = sub.add_parser("say", help="one turn with an embedded agent (starts its own sim)")
    say.add_argument("text", nargs="?", help='what you say, e.g. "get my wallet"')
    say.add_argument("--audio", help="a WAV file to transcribe instead of text")
    say.add_argument("--user", default=None, help="who is speaking (default: the household's)")
    say.add_argument("--memory", help="memory folder")
    say.add_argument("--household", default="demo")
    say.add_argument("--connect", default=None, help="use a running robot node at this endpoint")
    say.set_defaults(func=_say)

    sc = sub.add_parser("script", help="run a dialogue script (YAML); non-zero exit on a miss")
    sc.add_argument("file")
    sc.add_argument("--json", action="store_true", help="one JSON record per turn")
    sc.set_defaults(func=_script)

    mem = sub.add_parser("memory", help="look at or edit the memory")
    mem.add_argument("--memory", help="memory folder (default ~/.local/share/pga/memory)")
    msub = mem.add_subparsers(dest="memory_command", required=True, metavar="WHAT")

    def sub_parser(name: str, **kw) -> argparse.ArgumentParser:  # `--memory` after WHAT too
        p = msub.add_parser(name, **kw)
        p.add_argument("--memory", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
        return p

    sub_parser("list", help="the personal objects").set_defaults(func=_mem_list)
    show = sub_parser("show", help="one object in detail")
    show.add_argument("name", help='"Alex\'s wallet" or "wallet"')
    show.set_defaults(func=_mem_show)
    forget = sub_parser("forget", help="forget an object and what was learned about it")
    forget.add_argument("name")
    forget.add_argument("--yes", action="store_true", help="do not ask")
    forget.set_defaults(func=_mem_forget)
    rename = sub_parser("rename", help="rename an object")
    rename.add_argument("name")
    rename.add_argument("new_name")
    rename.set_defaults(func=_mem_rename)
    exp = sub_parser("export", help="write the whole memory to one archive file")
    exp.add_argument("file")
    exp.add_argument("--force", action="store_true", help="replace an existing file")
    exp.set_defaults(func=_mem_export)
    imp = sub_parser("import", help="replace the memory with an exported archive")
    imp.add_argument("file")
    imp.add_argument("--force", action="store_true", help="replace an existing memory (kept aside)")
    imp.set_defaults(func=_mem_import)
    sub_parser("check", help="verify the database and its files").set_defaults(func=_mem_check)
    back = sub_parser("backup", help="copy the memory to a folder")
    back.add_argument("dest")
    back.set_defaults(func=_mem_backup)
    rest = sub_parser("restore", help="restore the memory from a backup folder")
    rest.add_argument("src")
    rest.add_argument(
        "--force", action="store_true", help="replace an existing memory (kept aside)"
    )
    rest.set_defaults(func=_mem_restore)
    del endpoint, robot


def _say(args: argparse.Namespace) -> int:
    from agent.service import AgentService, ServiceConfig

    text, unsure, transcript = args.text, False, None
    if args.audio and text:
        print("pga: give the words or --audio FILE.wav, not both", file=sys.stderr)
        return 2
    if args.audio:
        from agent.service import household_speaker
        from agent.voice import SAMPLE_RATE, read_wav, transcribe
        from memory import Memory

        audio = read_wav(args.audio)  # a file that cannot be used: refused before the memory
        speaker = args.user or household_speaker(args.household)
        with Memory.open(memory_path(args.memory)) as mem:  # the grammar hears its names
            # and the speaker's voice profile, when they have one (`pga voice enrol`)
            transcript = transcribe(audio, SAMPLE_RATE, memory=mem, speaker=speaker)
        if not transcript.text:
            print(f"pga: I heard no speech in {args.audio} — speak up, or type instead.")
            return 1
        print(f"(heard: {transcript.text!r}, confidence {transcript.confidence:.2f})")
        if not transcript.ok:
            print("pga: I didn't catch that clearly — please say it again.")
            return 1
        text, unsure = transcript.text, transcript.unsure
    if not text:
        print("pga: say what? Give the words, or --audio FILE.wav", file=sys.stderr)
        return 2
    cfg = ServiceConfig(
        household=args.household,
        memory=memory_path(args.memory),
        connect=args.connect,
        speaker=args.user,
        reminiscence=0,
    )
    with AgentService(cfg) as svc:
        # heard unsurely, an action is asked about ("Did you say …?"): this is one turn, so
        # the person answers by typing it (`pga say "…"`)
        replies = svc.say(text, unsure=unsure)
        for reply in replies:
            print(reply.text)
        if transcript is not None and args.user:
            _learn_voice(svc, args.user, transcript)
        if replies and replies[-1].asks:
            intent = getattr(getattr(svc, "dialogue", None), "last_intent", None)
            print(one_turn_hint(intent, text if unsure else None))
    return 0


def _learn_voice(svc, user: str, transcript) -> None:
    """After the replies: `--user`'s voice profile learns from the recording, if it was heard
    clearly and they are still the speaker ("this is Bob" is not Alex's voice). Only with
    `--user`: a file given without one may be anyone's."""
    from agent.voice import learn_from_use

    dialogue = getattr(svc, "dialogue", None)
    if dialogue is not None and str(dialogue.speaker).lower() != user.lower():
        return
    note = learn_from_use(getattr(svc, "memory", None), user, transcript)
    if note:
        print(note)


def one_turn_hint(intent, heard: str | None = None) -> str:
    """What to do about a question `pga say` cannot hear the answer to (it is one turn);
    `heard`: the transcript it asks about ("Did you say …?")."""
    if heard is not None:
        return f'(pga say is one turn: if that is what you said, type it: pga say "{heard}")'
    if intent is not None and str(intent.kind) == "forget":
        return (
            "(pga say is one turn, so it cannot hear your answer: to forget without being "
            'asked, run `pga memory forget "NAME" --yes`)'
        )
    return "(pga say is one turn, so it cannot hear your answer: answer it in `pga chat`)"


def _script(args: argparse.Namespace) -> int:
    from agent.script import run_script

    results = run_script(args.file, as_json=args.json)
    failed = [r for r in results if r.failures]
    if not args.json:
        print("FAILED" if failed else f"ok: {len(results)} turns")
    return 1 if failed else 0


def _open(args: argparse.Namespace):
    """The memory these commands look at or edit. A folder without one is refused rather
    than made: a mistyped --memory or $PGA_MEMORY must not look like an empty memory."""
    from memory import Memory
    from memory.paths import DB_NAME, default_memory_dir
    from skills.errors import PgaError

    path = memory_path(args.memory) or default_memory_dir()
    if not (path / DB_NAME).exists():
        raise PgaError(
            f"there is no memory in {path} (check --memory or $PGA_MEMORY). The agent makes "
            "one when it first starts (`pga chat`); `pga memory import ARCHIVE` or "
            "`pga memory restore FOLDER` makes one from a copy"
        )
    return Memory.open(path)


def _find(mem, name: str):
    """`Alex's wallet`, `wallet` (unique) -> the object record, or a clear error."""
    from skills.errors import PgaError

    owner, rest = _whose(name)
    objects = mem.list_objects()
    users = {u.id: u.name for u in mem.list_users()}
    if owner is not None:
        hits = [
            o
            for o in objects
            if users[o.owner].lower() == owner.lower() and o.name.lower() == rest.lower()
        ]
    else:
        hits = [o for o in objects if o.name.lower() == name.lower()]
    if len(hits) == 1:
        return hits[0], users
    if not hits:
        known = ", ".join(f"{users[o.owner]}'s {o.name}" for o in objects) or "nothing yet"
        raise PgaError(f"no object called {name!r}; I know: {known}")
    raise PgaError(f'{name!r} is ambiguous: say whose, e.g. "{users[hits[0].owner]}\'s {name}"')


def _mem_list(args: argparse.Namespace) -> int:
    with _open(args) as mem:
        users = {u.id: u.name for u in mem.list_users()}
        stats = {s.object_id: s for s in mem.stats().per_object}
        objects = mem.list_objects()
        if not objects:
            print("no personal objects yet")
        for o in objects:
            s = stats.get(o.id)
            views = s.view_images if s else 0
            prop = s.nodes.get("propagated", 0) if s else 0
            print(
                f"{users[o.owner]}'s {o.name}: {views} view{'s' * (views != 1)}, found in {prop} "
                f"place{'s' * (prop != 1)}"
                + (f" (also: {', '.join(o.paraphrases)})" if o.paraphrases else "")
            )
    return 0


def _mem_show(args: argparse.Namespace) -> int:
    with _open(args) as mem:
        obj, users = _find(mem, args.name)
        stats = {s.object_id: s for s in mem.stats().per_object}.get(obj.id)
        print(
            json.dumps(
                {
                    "id": obj.id,
                    "owner": users[obj.owner],
                    "name": obj.name,
                    "paraphrases": list(obj.paraphrases),
                    "views": stats.view_images if stats else 0,
                    "nodes": stats.nodes if stats else {},
                },
                indent=2,
            )
        )
    return 0


def _mem_forget(args: argparse.Namespace) -> int:
    from skills.errors import PgaError

    with _open(args) as mem:
        obj, users = _find(mem, args.name)
        label = f"{users[obj.owner]}'s {obj.name}"
        if not args.yes:
            if not sys.stdin.isatty():
                raise PgaError(f"not forgetting {label} without asking: pass --yes")
            try:
                answer = input(f"Forget {label} and everything learned about it? [y/N] ")
            except EOFError:
                answer = ""
            if answer.strip().lower() not in ("y", "yes"):
                print("kept")
                return 1
        report = mem.forget_object(obj.id)
        print(
            f"forgot {label}: {report.images_removed} images, {report.nodes_removed} nodes, "
            f"{report.labels_cleared} labels"
        )
    return 0


def _mem_rename(args: argparse.Namespace) -> int:
    from skills.errors import PgaError

    with _open(args) as mem:
        obj, users = _find(mem, args.name)
        new = _new_name(args.new_name, users[obj.owner], list(users.values()))
        try:
            mem.rename_object(obj.id, new)
        except ValueError as exc:
            raise PgaError(f"{exc}; nothing changed") from None
        print(f"{users[obj.owner]}'s {obj.name} is now {users[obj.owner]}'s {new}")
    return 0


def _new_name(text: str, owner: str, people: list[str]) -> str:
    """A new name as a person writes it: "purse", "my purse" or "Anna's purse" (the owner's
    own name only: renaming never gives an object to another of the memory's `people`).
    "Grandma's ring" stays a name when no Grandma is among them."""
    from skills.errors import PgaError

    name = text.strip()
    if name.lower().startswith("my "):
        name = name[3:].strip()
    whose, rest = _whose(name)
    if whose is not None and rest.strip():
        who = whose.strip().lower()
        if who == owner.lower():
            name = rest.strip()
        elif who in {p.lower() for p in people}:
            raise PgaError(
                f"a rename cannot give {owner}'s object to {whose.strip()}; nothing changed"
            )
    return name


def _whose(text: str) -> tuple[str | None, str]:
    """("Anna", "wallet") for "Anna's wallet"; (None, text) where no owner is written."""
    owner, _, rest = text.partition("'s ")
    return (owner, rest) if rest else (None, text)


def _mem_export(args: argparse.Namespace) -> int:
    from memory.errors import MemoryExistsError
    from skills.errors import PgaError

    with _open(args) as mem:
        try:
            print(f"wrote {mem.export(args.file, overwrite=args.force)}")
        except MemoryExistsError:
            raise PgaError(f"{args.file} exists; choose another name or pass --force") from None
    return 0


def _mem_import(args: argparse.Namespace) -> int:
    from memory import Memory

    with Memory.import_(args.file, memory_path(args.memory), overwrite=args.force) as mem:
        print(f"imported into {mem.root}")
    return 0


def _mem_check(args: argparse.Namespace) -> int:
    with _open(args) as mem:
        problems = mem.check() + _voice_problems(mem)
        print("memory ok" if not problems else "\n".join(problems))
    return 1 if problems else 0


def _voice_problems(mem) -> list[str]:
    """Voice profiles the recogniser cannot use (`pga voice status` flags them too). The
    memory only checks that their files are there and not empty: what a valid adaptation is,
    only the recogniser knows."""
    profiles = mem.voice_profiles()
    learnings = mem.voice_learnings()
    if not profiles and not learnings:
        return []
    from agent.voice.adapt import Statistics, check_mllr

    users = {u.id: u.name for u in mem.list_users()}
    problems = []
    for r in learnings:
        for what, data in (("", r.statistics), ("denoised ", r.denoised_statistics)):
            if data is None:
                continue
            try:
                Statistics.from_bytes(data)
            except ValueError as exc:
                who = users.get(r.user_id, f"user {r.user_id}")
                problems.append(
                    f"damaged {what}voice learning statistics ({who}): {exc}; they start again "
                    f"with {who}'s next command (`pga voice forget` clears them now)"
                )
    for p in profiles:
        for denoised in (False, True):
            path = mem.voice_profile_path(p.user_id, denoised)
            if path is None:
                continue
            try:
                text = path.read_text()
                if text:  # an empty one mem.check() reports
                    check_mllr(text)
            except OSError:
                continue  # missing or unreadable: mem.check() reports it
            except ValueError as exc:  # not text, or not an adaptation this model can load
                who = users.get(p.user_id, f"user {p.user_id}")
                problems.append(
                    f"damaged voice profile file: {path.relative_to(mem.root)} ({who}): {exc}; "
                    "enrol again (`pga voice enrol`)"
                )
    return problems


def _mem_backup(args: argparse.Namespace) -> int:
    with _open(args) as mem:
        print(f"backed up to {mem.backup(Path(args.dest))}")
    return 0


def _mem_restore(args: argparse.Namespace) -> int:
    from memory import Memory

    with Memory.restore(args.src, memory_path(args.memory), overwrite=args.force) as mem:
        print(f"restored into {mem.root}")
    return 0
