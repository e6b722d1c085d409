"""`pga voice …`: a person's voice profile (speaker adaptation of the recogniser).

pga voice prompts --user Alex [--out DIR]     the sentences to read (DIR: one .txt each)
pga voice enrol --user Alex                   read them into the microphone
pga voice enrol --user Alex --recordings DIR  or from recordings: DIR/NAME.wav + NAME.txt
pga voice status                              who has a profile
pga voice forget --user Alex                  back to the model as shipped
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


def add_parsers(sub: argparse._SubParsersAction) -> None:
    voice = sub.add_parser(
        "voice",
        help="your voice profile: the recogniser adapted to how you speak",
        description="Teach the speech recogniser your voice: read a few sentences aloud once "
        "(`pga voice enrol`), and `pga chat --voice`, push-to-talk and `pga say --audio` hear "
        "you with that adaptation from then on. Nothing leaves this machine.",
    )
    vsub = voice.add_subparsers(dest="voice_command", required=True, metavar="WHAT")

    def sub_parser(name: str, user: bool = True, **kw) -> argparse.ArgumentParser:
        p = vsub.add_parser(name, **kw)
        p.add_argument("--memory", help="memory folder (default ~/.local/share/pga/memory)")
        if user:
            p.add_argument("--user", required=True, help="whose voice, e.g. Alex")
        return p

    prompts = sub_parser("prompts", help="the sentences to read for an enrolment")
    prompts.add_argument("--out", help="write them to this folder, one NAME.txt each")
    prompts.add_argument("--count", type=int, default=None, help="how many (default 20)")
    prompts.set_defaults(func=_prompts)
    enrol = sub_parser("enrol", help="make (or replace) a voice profile")
    enrol.add_argument(
        "--recordings",
        help="a folder of NAME.wav files, each with NAME.txt holding what was said "
        "(default: read the prompts into the microphone)",
    )
    enrol.add_argument("--count", type=int, default=None, help="prompts to read (default 20)")
    enrol.set_defaults(func=_enrol)
    sub_parser("status", user=False, help="who has a voice profile").set_defaults(func=_status)
    sub_parser("forget", help="delete a voice profile").set_defaults(func=_forget)


def _open(args: argparse.Namespace):
    from agent.talk_cli import _open as open_existing

    return open_existing(args)


def _user(mem, name: str):
    """The user, added if the memory does not know them yet (their things come later)."""
    from memory import UnknownRecordError

    try:
        return mem.get_user(name)
    except UnknownRecordError:
        return mem.ensure_user(name)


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
    return enrolment_prompts(objects, owners, user, n)


def _prompts(args: argparse.Namespace) -> int:
    from skills.errors import PgaError

    n = _count(args)
    with _open(args) as mem:
        prompts = _prompt_list(mem, args.user, n)
    if args.out:
        out = Path(args.out)
        if out.exists() and any(out.iterdir()):
            raise PgaError(f"{out} is not empty: give a new folder for the prompts")
        out.mkdir(parents=True, exist_ok=True)
        for i, text in enumerate(prompts, 1):
            (out / f"{i:02d}.txt").write_text(text + "\n")
        print(f"wrote {len(prompts)} prompts to {out}/ — record each as NN.wav beside its "
              f"NN.txt, then: pga voice enrol --user {args.user} --recordings {out}")  # fmt: skip
        return 0
    for i, text in enumerate(prompts, 1):
        print(f"{i:2d}. {text}")
    return 0


def read_recordings(folder: str | Path) -> list[tuple[str, np.ndarray]]:
    """(text, int16 audio at 16 kHz) of each NAME.wav in `folder` with a NAME.txt beside it;
    PgaError, saying which file, for anything unreadable."""
    from agent.voice.audio import SAMPLE_RATE, AudioError, read_wav
    from skills.errors import PgaError

    root = Path(folder)
    if not root.is_dir():
        raise PgaError(f"{root} is not a folder of recordings (NAME.wav with NAME.txt)")
    wavs = sorted(root.glob("*.wav"))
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
        try:
            audio = read_wav(wav)
        except AudioError as exc:
            raise PgaError(f"cannot use {wav}: {exc}") from None
        assert SAMPLE_RATE == 16000  # read_wav converts to it
        out.append((text, audio))
    return out


def _record_prompts(prompts: list[str]) -> list[tuple[str, np.ndarray]]:
    """Each prompt shown, then the person's next utterance from the microphone."""
    from agent.voice.endpoint import segments
    from agent.voice.listen import microphone_chunks

    out = []
    print("Read each sentence aloud when it appears, in your normal voice; a pause ends it.")
    chunks = microphone_chunks()  # a generator: closing it closes the microphone
    utterances = segments(chunks)
    for i, text in enumerate(prompts, 1):
        print(f"\n{i:2d}/{len(prompts)}  {text}", flush=True)
        audio = next(utterances, None)
        if audio is None:
            break
        out.append((text, audio))
        print("     ✓", flush=True)
    chunks.close()  # type: ignore[attr-defined]
    return out


def _enrol(args: argparse.Namespace) -> int:
    from agent.voice.adapt import AdaptationError, adapt
    from agent.voice.listen import NoMicrophone
    from skills.errors import PgaError

    with _open(args) as mem:
        if args.recordings:
            recordings = read_recordings(args.recordings)
        else:
            prompts = _prompt_list(mem, args.user, _count(args))
            try:
                recordings = _record_prompts(prompts)
            except NoMicrophone as exc:
                raise PgaError(
                    f"{exc}: record the prompts elsewhere (`pga voice prompts --user "
                    f"{args.user} --out DIR`) and give them with --recordings DIR"
                ) from None

        def progress(done: int, total: int) -> None:
            print(f"\rfitting your voice: {done}/{total} recordings", end="", file=sys.stderr)

        try:
            adaptation = adapt(recordings, progress=progress)
        except AdaptationError as exc:
            print(file=sys.stderr)
            raise PgaError(f"no voice profile made: {exc}") from None
        print(file=sys.stderr)
        user = _user(mem, args.user)
        had = mem.voice_profile(user.id) is not None
        denoised = adaptation.denoised_mllr
        mem.set_voice_profile(user.id, adaptation.mllr.encode(), adaptation.summary(),
                              None if denoised is None else denoised.encode())  # fmt: skip
    s = adaptation.summary()
    print(f"{'Replaced' if had else 'Made'} {user.name}'s voice profile from {s['recordings']} "
          f"recordings ({s['frames'] / 100:.0f} s); the model fits them "
          f"{s['fit_before']} -> {s['fit_after']} per frame (higher is better).")  # fmt: skip
    if adaptation.skipped:
        print(f"Skipped {len(adaptation.skipped)} I could not match to their sentence (misread, "
              "cut off, or one the aligner could not follow): "
              + "; ".join(repr(t) for t in adaptation.skipped))  # fmt: skip
    return 0


def _status(args: argparse.Namespace) -> int:
    import datetime as dt

    with _open(args) as mem:
        users = {u.id: u.name for u in mem.list_users()}
        profiles = mem.voice_profiles()
    if not profiles:
        print("no voice profiles yet (`pga voice enrol --user NAME` makes one)")
    for p in profiles:
        when = dt.datetime.fromtimestamp(p.created).strftime("%Y-%m-%d %H:%M")
        print(f"{users.get(p.user_id, '?')}: enrolled {when} from "
              f"{p.info.get('recordings', '?')} recordings")  # fmt: skip
    return 0


def _forget(args: argparse.Namespace) -> int:
    from memory import UnknownRecordError

    with _open(args) as mem:
        try:
            user = mem.get_user(args.user)
        except UnknownRecordError:
            print(f"{args.user} has no voice profile")
            return 0
        gone = mem.delete_voice_profile(user.id)
    print(f"Deleted {user.name}'s voice profile." if gone else f"{user.name} has no voice profile")
    return 0
