"""`pga voice …`: a person's voice profile (speaker adaptation of the recogniser).

pga voice prompts --user Alex [--out DIR]     the sentences to read (DIR: one .txt each)
pga voice enrol --user Alex                   read them into the microphone
pga voice enrol --user Alex --recordings DIR  or from recordings: DIR/NAME.wav + NAME.txt
pga voice status                              who has a profile, and what it learned from use
pga voice learning --user Alex off|on         stop (or restart) learning from Alex's commands
pga voice forget --user Alex                  back to the model as shipped
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

MAX_NAME = 200  # characters, as the memory allows


def add_parsers(sub: argparse._SubParsersAction) -> None:
    voice = sub.add_parser(
        "voice",
        help="your voice profile: the recogniser adapted to how you speak",
        description="Teach the speech recogniser your voice: read a few sentences aloud once "
        "(`pga voice enrol`), and `pga chat --voice`, push-to-talk, `pga say --audio` and "
        "remote audio hear you with that adaptation from then on. It also learns from the "
        "commands you give (`pga voice learning`). Nothing leaves this machine.",
    )
    vsub = voice.add_subparsers(dest="voice_command", required=True, metavar="WHAT")

    def sub_parser(name: str, user: bool = True, **kw) -> argparse.ArgumentParser:
        p = vsub.add_parser(name, **kw)
        p.add_argument("--memory", help="memory folder (default ~/.local/share/pga/memory)")
        if user:
            p.add_argument("--user", required=True, help="whose voice, e.g. Alex")
        return p

    prompts = sub_parser("prompts", help="the sentences to read for an enrolment")
    prompts.add_argument("--out", help="write them to this new folder, one NN.txt each")
    prompts.add_argument("--count", type=int, default=None, help="how many (default 20)")
    prompts.set_defaults(func=_prompts)
    enrol = sub_parser("enrol", help="make (or replace) a voice profile")
    enrol.add_argument(
        "--recordings",
        help="a folder of NAME.wav files, each with NAME.txt holding what was said "
        "(default: read the prompts into the microphone)",
    )
    enrol.add_argument(
        "--count", type=int, default=None, help="prompts to read into the microphone (default 20)"
    )
    enrol.add_argument(
        "--add-user", action="store_true", help="add --user to the memory if it is not there yet"
    )
    enrol.set_defaults(func=_enrol)
    sub_parser("status", user=False, help="who has a voice profile").set_defaults(func=_status)
    sub_parser("forget", help="delete a voice profile and what it learned").set_defaults(
        func=_forget
    )
    learning = sub_parser(
        "learning",
        help="learn (or not) from the commands a person gives",
        description="Each command heard clearly from a person adds to what their voice profile "
        # the numbers are agent.voice.usage's FIRST_SOLVE, RESOLVE_EVERY and REMEMBER_FRAMES
        # (a test holds them equal): importing it here would load the voice package for
        # `pga --help`
        "is made from (statistics, no audio), and after 10 commands, then every 10, the "
        "profile is made again from them: someone who never enrolled is heard better "
        "after a few days. The last 200 s of speech count most, so a voice that changes is "
        "followed. On for everyone unless switched off here.",
    )
    learning.add_argument(
        "state", type=str.lower, choices=("on", "off"), metavar="on|off", help="on or off"
    )
    learning.set_defaults(func=_learning)


def _open(args: argparse.Namespace):
    from agent.talk_cli import _open as open_existing

    return open_existing(args)


def _name(args: argparse.Namespace) -> str:
    """--user, checked before any work is done."""
    from skills.errors import PgaError

    name = " ".join(str(args.user).split())
    if not name:
        raise PgaError("--user must name someone, e.g. --user Alex")
    if len(name) > MAX_NAME:
        raise PgaError(f"--user is {len(name)} characters long; a name has at most {MAX_NAME}")
    return name


def _known_user(mem, name: str, add: bool = False, can_add: bool = True):
    """The memory's user `name`, or None when they are not there and may be added (`add`:
    the caller adds them with what it stores); PgaError listing who is known otherwise (a
    typo must not make a new person; `can_add`: the command has an --add-user to offer)."""
    from memory import UnknownRecordError
    from skills.errors import PgaError

    try:
        return mem.get_user(name)
    except UnknownRecordError:
        if add:
            return None
        known = ", ".join(u.name for u in mem.list_users()) or "nobody yet"
        how = ", or pass --add-user to add them" if can_add else ""
        raise PgaError(
            f"{name} is not in this memory (it knows: {known}); check the spelling{how}"
        ) from None


def _count(args: argparse.Namespace) -> int:
    from agent.voice.adapt import MIN_RECORDINGS, N_PROMPTS
    from skills.errors import PgaError

    n = N_PROMPTS if args.count is None else args.count
    if not MIN_RECORDINGS <= n <= 200:
        raise PgaError(f"--count must be between {MIN_RECORDINGS} and 200, not {n}")
    return n


def _prompt_list(mem, user: str, n: int) -> list[str]:
    from agent.voice import vocabulary_of_memory
    from agent.voice.adapt import enrolment_prompts

    objects, owners = vocabulary_of_memory(mem)
    prompts = enrolment_prompts(objects, owners, user, n)
    if len(prompts) < n:
        print(f"(only {len(prompts)} different sentences can be made from this memory's "
              "names)", file=sys.stderr)  # fmt: skip
    return prompts


def _prompts(args: argparse.Namespace) -> int:
    from skills.errors import PgaError

    name, n = _name(args), _count(args)
    with _open(args) as mem:
        prompts = _prompt_list(mem, name, n)
        if _known_user(mem, name, add=True) is None:  # the enrolment will ask for --add-user
            print(f"(note: {name} is not in this memory yet: enrol with --add-user, or check "
                  "the spelling)", file=sys.stderr)  # fmt: skip
    if not args.out:
        for i, text in enumerate(prompts, 1):
            print(f"{i:2d}. {text}")
        return 0
    out = Path(args.out).expanduser()
    try:
        if out.exists() and (not out.is_dir() or any(out.iterdir())):
            raise PgaError(f"{out} is not a new, empty folder: give one for the prompts")
        out.mkdir(parents=True, exist_ok=True)
        for i, text in enumerate(prompts, 1):
            (out / f"{i:02d}.txt").write_text(text + "\n")
    except OSError as exc:
        raise PgaError(f"cannot write the prompts to {out}: {exc.strerror or exc}") from None
    print(
        f"wrote {len(prompts)} prompts to {out}/ — record each as NN.wav beside its NN.txt "
        f"(16-bit WAV, any rate), then: pga voice enrol --user {name} --recordings {out}"
    )
    return 0


def read_recordings(folder: str | Path) -> list[tuple[str, np.ndarray, str]]:
    """(text, int16 audio at 16 kHz, file name) of each NAME.wav in `folder` with a NAME.txt
    beside it; PgaError, saying which file, for anything unreadable."""
    from agent.voice.audio import read_wav
    from skills.errors import PgaError

    root = Path(folder).expanduser()
    if not root.is_dir():
        raise PgaError(f"{root} is not a folder of recordings (NAME.wav with NAME.txt)")
    wavs = sorted(p for p in root.iterdir() if p.suffix.lower() == ".wav" and p.is_file())
    if not wavs:
        raise PgaError(f"no .wav files in {root}: record each prompt as NAME.wav beside NAME.txt")
    out = []
    for wav in wavs:
        txt = wav.with_suffix(".txt")
        if not txt.is_file():
            raise PgaError(f"{wav.name} has no {txt.name} saying what was said in it")
        try:
            text = " ".join(txt.read_text().split())
        except (OSError, UnicodeDecodeError) as exc:
            raise PgaError(f"cannot read {txt}: {exc}") from None
        if not text:
            raise PgaError(f"{txt} is empty: it should hold the sentence spoken in {wav.name}")
        audio = read_wav(wav)  # 16 kHz mono; AudioError (a PgaError) names the file
        out.append((text, audio, wav.name))
    return out


def _record_prompts(prompts: list[str]) -> list[tuple[str, np.ndarray, str]]:
    """Each prompt shown, then the person's next utterance from the microphone (NoMicrophone
    before the first prompt when there is none)."""
    from agent.voice.endpoint import segments
    from agent.voice.listen import microphone_chunks, open_microphone

    open_microphone()  # no microphone: say so before showing anything to read
    out = []
    print("Read each sentence aloud when it appears, in your normal voice; a pause ends it. "
          "Ctrl+C stops.")  # fmt: skip
    chunks = microphone_chunks()  # a generator: closing it closes the microphone
    try:
        utterances = segments(chunks)
        for i, text in enumerate(prompts, 1):
            print(f"\n{i:2d}/{len(prompts)}  {text}", flush=True)
            audio = next(utterances, None)
            if audio is None:
                break
            out.append((text, audio, f"sentence {i}"))
            print("     ✓", flush=True)
    finally:
        chunks.close()  # type: ignore[attr-defined]
    return out


def _enrol(args: argparse.Namespace) -> int:
    from agent.voice import vocabulary_of_memory
    from agent.voice.adapt import AdaptationError, adapt, recogniser_check
    from agent.voice.listen import NoMicrophone
    from agent.voice.usage import start_from_enrolment
    from skills.errors import PgaError

    name = _name(args)
    if args.recordings and args.count is not None:
        raise PgaError("--count is for reading into the microphone; with --recordings every "
                       "recording in the folder is used")  # fmt: skip
    with _open(args) as mem:
        user = _known_user(mem, name, add=args.add_user)  # None: added below, on success
        speaker = name if user is None else user.name
        if args.recordings:
            recordings = read_recordings(args.recordings)
        else:
            prompts = _prompt_list(mem, speaker, _count(args))
            try:
                recordings = _record_prompts(prompts)
            except NoMicrophone:
                raise PgaError(
                    "no microphone found: record the prompts elsewhere (`pga voice prompts "
                    f"--user {speaker} --out DIR`) and give them with --recordings DIR"
                ) from None
        objects, owners = vocabulary_of_memory(mem)
        files = [r[2] for r in recordings]

        def progress(phase: str, done: int, total: int) -> None:
            print(f"\rfitting {phase}: {done}/{total} recordings   ", end="", file=sys.stderr)

        try:
            adaptation = adapt([(t, a) for t, a, _ in recordings], progress=progress,
                               heard=recogniser_check(objects, owners))  # fmt: skip
        except AdaptationError as exc:
            print(file=sys.stderr)
            why = "".join(f"\n  {files[i]}: {reason}" for i, reason in exc.skipped.items())
            raise PgaError(f"no voice profile made: {exc}.{why}\nRead each sentence as it is "
                           "written, in a quiet room, and try again.") from None  # fmt: skip
        print(file=sys.stderr)
        had = user is not None and mem.voice_profile(user.id) is not None
        denoised = adaptation.denoised_mllr
        with mem.transaction():  # a new user only with their profile
            user = user or mem.ensure_user(name)
            mem.set_voice_profile(user.id, adaptation.mllr.encode(), adaptation.summary(),
                                  None if denoised is None else denoised.encode())  # fmt: skip
            # commands from now on add to this enrolment (`agent.voice.usage`)
            start_from_enrolment(mem, user.id, adaptation)
    s = adaptation.summary()
    print(f"{'Replaced' if had else 'Made'} {user.name}'s voice profile from {s['recordings']} "
          f"recordings ({s['frames'] / 100:.0f} s). How well the model fits them (acoustic "
          f"score per 10 ms, higher is better): {s['fit_before']:.1f} before, "
          f"{s['fit_after']:.1f} now.")  # fmt: skip
    if denoised is None:
        print("Noisy rooms keep the model as shipped: too little of the recordings survived "
              "noise to adapt it for them.")  # fmt: skip
    if adaptation.skipped_why:
        why = adaptation.skipped_why
        print(f"Not used ({len(why)}):" + "".join(f"\n  {files[i]}: {w}" for i, w in why.items()))
    return 0


def _status(args: argparse.Namespace) -> int:
    import datetime as dt

    from agent.voice import voice_profile_of
    from agent.voice.usage import FIRST_SOLVE, REMEMBER_FRAMES, fading

    with _open(args) as mem:
        users = {u.id: u.name for u in mem.list_users()}
        profiles = {p.user_id: p for p in mem.voice_profiles()}
        usable = {u: voice_profile_of(mem, users.get(u)) for u in profiles}
        # what is worth a line: commands learned from, or learning switched off
        learning = {r.user_id: r for r in mem.voice_learnings() if r.commands or not r.enabled}
    if not profiles:
        print("no voice profiles yet (`pga voice enrol --user NAME` makes one; commands "
              f"heard clearly make one too, after {FIRST_SOLVE})")  # fmt: skip
    for uid in sorted(set(profiles) | set(learning), key=lambda u: users.get(u, "?").lower()):
        who = users.get(uid, "?")
        p, r = profiles.get(uid), learning.get(uid)
        if p is not None:
            when = dt.datetime.fromtimestamp(p.created).strftime("%Y-%m-%d %H:%M")
            if p.info.get("source") in ("use", "enrolment and use"):
                n = p.info.get("commands", "?")
                made = f"made {when} from {p.info['source']} ({n} commands)"
            else:
                made = f"enrolled {when} from {p.info.get('recordings', '?')} recordings"
            state = "" if usable[uid] else " — UNUSABLE (damaged file): enrol again"
            line = f"{who}: {made}{state}"
        else:
            line = f"{who}: no profile yet"
        if r is not None and r.commands:
            n = f"{r.commands} command{'s' if r.commands != 1 else ''}"
            line += f"; learned from {n}" + (" since the enrolment" if r.from_enrolment else "")
            if fading(r):
                line += f" (the last {REMEMBER_FRAMES // 100} s of speech count most)"
        if r is not None and not r.enabled:
            line += f"; not learning from use now (`pga voice learning --user {who} on`)"
        print(line)
    return 0


def _learning(args: argparse.Namespace) -> int:
    from agent.voice.usage import set_learning

    name, on = _name(args), args.state == "on"
    with _open(args) as mem:
        user = _known_user(mem, name, can_add=False)
        assert user is not None
        changed = set_learning(mem, user.id, on)
    if on:
        print(f"Learning {user.name}'s voice from their commands." if changed
              else f"Already learning {user.name}'s voice from their commands.")  # fmt: skip
    else:
        print(f"No longer learning {user.name}'s voice from their commands (what was learned "
              "stays; `pga voice forget` deletes it)." if changed
              else f"Already not learning {user.name}'s voice from their commands.")  # fmt: skip
    return 0


def _forget(args: argparse.Namespace) -> int:
    name = _name(args)
    with _open(args) as mem:
        user = _known_user(mem, name, can_add=False)  # a typo is refused, with who is known
        had = mem.voice_profile(user.id) is not None
        gone = mem.delete_voice_profile(user.id)
    if had:
        print(f"Deleted {user.name}'s voice profile and what it learned from their commands.")
    elif gone:
        print(f"{user.name} had no voice profile yet; deleted what had been learned from "
              f"{user.name}'s commands towards one.")  # fmt: skip
    else:
        print(f"{user.name} has no voice profile")
    return 0
