"""A voice profile from use: the recogniser adapts to a person from the commands they give.

Each command heard from a known person and trusted without asking (`Transcript.ok` and not
`unsure`), or asked about ("Did you say …?") and confirmed with a yes, is force-aligned to
the words heard, and its adaptation statistics
(`agent.voice.adapt.Statistics`: some 64 KB whatever the number of commands, no audio) are
added to that person's in the memory (`Memory.update_voice_learning`). After `FIRST_SOLVE`
commands, and every `RESOLVE_EVERY` after that, their voice profile is solved again from them
(and from their enrolment's, when they enrolled since this existed) and stored as with
`pga voice enrol`: from the next command on they are heard with it. The statistics hold
about the last 200 s of speech (`REMEMBER_FRAMES`); older speech fades out. Speech that was
denoised adds to the transform for denoised speech; clean speech adds to both, the second
through a noisy copy (`agent.voice.adapt.noisy_copy`, as an enrolment does).

The words are the recogniser's own, so a few are wrong (6 of 100 in the what-if that led here,
docs/voice.md): a global transform estimated from thousands of frames is not bent much by
them. `pga voice learning --user NAME off` stops it for a person (`pga voice forget` deletes
what was learned); `pga bench voice` measures it (the `_from_use` rows).
"""

from __future__ import annotations

import dataclasses
import logging
import threading
from dataclasses import dataclass
from typing import Any

import numpy as np

log = logging.getLogger(__name__)

FIRST_SOLVE = 10  # commands before a profile is first made from use
RESOLVE_EVERY = 10  # commands between two solves after that
# [10 ms frames] What a profile is solved from holds at most this much speech: about 200 s,
# some 100 commands (an enrolment's 20 prompts are about 40 s). Once it is full, each command
# weighs the old down by its own length, so older speech fades exponentially (by 1/e over
# the next 200 s): a voice or microphone that changes, or a command heard wrongly, counts
# less and less instead of for ever.
REMEMBER_FRAMES = 20_000

_lock = threading.Lock()
_rng = np.random.default_rng()


@dataclass(frozen=True)
class Learned:
    """What one command did: `commands` learned from so far; `updated`: the profile was
    solved again from them (the next command is heard with it)."""

    user: str
    commands: int
    updated: bool = False
    enrolled: bool = False  # the profile began with an enrolment

    def message(self) -> str | None:
        """A line for the person when their profile changed."""
        if not self.updated:
            return None
        source = "the enrolment and " if self.enrolled else ""
        return (f"(I now know {self.user}'s voice a little better: adapted from {source}"
                f"{self.commands} commands)")  # fmt: skip


def _statistics(data: bytes | None, what: str, user: str) -> Any:
    from agent.voice.adapt import Statistics

    if data is None:
        return None
    try:
        return Statistics.from_bytes(data)
    except ValueError as exc:  # damaged: derived data, so it starts again from this command
        log.warning("%s's %s voice statistics are unusable (%s); starting them again",
                    user, what, exc)  # fmt: skip
        return None


def _plus(old: Any, new: Any, limit: int | None = None) -> Any:
    """`old + new`, with `old` weighted down so that the sum holds at most `limit` frames'
    worth (`REMEMBER_FRAMES`): the newest command always counts in full."""
    if new is None:
        return old
    if old is None:
        return new
    limit = REMEMBER_FRAMES if limit is None else limit
    room = max(limit - new.frames, 0)
    if old.frames > room:
        old = old.scaled(room / old.frames)
    return old + new


def fading(record: Any) -> bool:
    """Whether a learning record's statistics are full (`REMEMBER_FRAMES`), so that its
    oldest speech is fading out."""
    from agent.voice.adapt import Statistics

    if record.statistics is None:
        return False
    try:  # damaged ones are reported, and started again, by the next command's `learn_from`
        return Statistics.from_bytes(record.statistics).frames >= REMEMBER_FRAMES - 1
    except ValueError:
        return False


def due(record: Any, replaces_enrolment: bool = False) -> bool:
    """Whether a learning record has gathered enough new commands for a solve.
    `replaces_enrolment`: the person has an enrolled profile whose statistics were not kept
    (enrolled before profiles grew from use): it is replaced only by as many commands as an
    enrolment reads (`N_PROMPTS`)."""
    from agent.voice.adapt import N_PROMPTS

    if not record.from_enrolment:
        first = max(FIRST_SOLVE, N_PROMPTS) if replaces_enrolment else FIRST_SOLVE
        if record.commands < first:
            return False
    return record.commands - record.solved_at >= RESOLVE_EVERY


def learn_from(
    memory: Any,
    speaker: str | None,
    transcript: Any,
    rng: np.random.Generator | None = None,
    confirmed: bool = False,
) -> Learned | None:
    """Add a command heard from `speaker` to what their voice profile learns from, and solve
    the profile again when it is due; None when nothing was learned (not trusted enough, no
    such person, learning switched off, the audio cannot be aligned to the words).
    `confirmed`: the person said yes to "Did you say …?" about it, so an `unsure` transcript
    is learned from too."""
    from agent.voice.adapt import AdaptationError, noisy_copy, utterance_statistics
    from memory import UnknownRecordError

    speech = getattr(transcript, "speech", None)
    if memory is None or not speaker or speech is None:
        return None
    if not transcript.ok or (transcript.unsure and not confirmed):
        return None
    try:
        user = memory.get_user(speaker)
    except UnknownRecordError:
        return None
    stored = memory.voice_learning(user.id)
    if stored is not None and not stored.enabled:
        return None
    if transcript.denoised:
        plain, noisy = None, utterance_statistics(speech, transcript.text)
    else:
        plain = utterance_statistics(speech, transcript.text)
        with _lock:
            copy = noisy_copy(speech, rng or _rng)
        noisy = utterance_statistics(copy, transcript.text) if plain is not None else None
    if plain is None and noisy is None:
        log.debug("could not align %r to its audio: not learned from", transcript.text)
        return None

    def add(old: Any) -> Any:
        if not old.enabled:
            return None
        a = _statistics(old.statistics, "plain", user.name)
        b = _statistics(old.denoised_statistics, "denoised", user.name)
        if (a is None) != (old.statistics is None) or (b is None) != (
            old.denoised_statistics is None
        ):  # damaged: everything starts again, counts too (they count what the sums hold)
            old = dataclasses.replace(old, commands=0, solved_at=0, from_enrolment=False)
            a = b = None
        a, b = _plus(a, plain), _plus(b, noisy)
        return dataclasses.replace(
            old, commands=old.commands + 1, statistics=None if a is None else a.to_bytes(),
            denoised_statistics=None if b is None else b.to_bytes(),
        )  # fmt: skip

    with memory.transaction():
        record = memory.update_voice_learning(user.id, add)
        if not record.enabled:  # switched off meanwhile: nothing was added
            return None
        profile = memory.voice_profile(user.id)
        enrolled = profile is not None and profile.info.get("source") is None
        if not due(record, enrolled and not record.from_enrolment):
            return Learned(user.name, record.commands)
        a = _statistics(record.statistics, "plain", user.name)
        b = _statistics(record.denoised_statistics, "denoised", user.name)
        try:
            mllr = a.solve() if a is not None else None
        except AdaptationError:
            mllr = None  # too little clean speech yet: the next command tries again
        if mllr is None:
            return Learned(user.name, record.commands)
        try:
            denoised = b.solve() if b is not None else None
        except AdaptationError:
            denoised = None
        info = {
            "source": "enrolment and use" if record.from_enrolment else "use",
            "commands": record.commands,
            "frames": a.frames,
            "denoised_frames": 0 if b is None else b.frames,
        }
        memory.set_voice_profile(user.id, mllr.encode(), info,
                                 None if denoised is None else denoised.encode())  # fmt: skip
        memory.update_voice_learning(
            user.id, lambda r: dataclasses.replace(r, solved_at=r.commands)
        )
    log.info("%s's voice profile solved again from %d commands", user.name, record.commands)
    return Learned(user.name, record.commands, updated=True, enrolled=record.from_enrolment)


def start_from_enrolment(memory: Any, user_id: int, adaptation: Any) -> None:
    """After an enrolment (inside its transaction): what the profile learns from starts again
    from the enrolment's statistics, so commands add to the enrolment, not replace it."""

    def reset(old: Any) -> Any:
        a, b = adaptation.statistics, adaptation.denoised_statistics
        return dataclasses.replace(
            old, commands=0, solved_at=0, from_enrolment=a is not None,
            statistics=None if a is None else a.to_bytes(),
            denoised_statistics=None if b is None else b.to_bytes(),
        )  # fmt: skip

    memory.update_voice_learning(user_id, reset)


def set_learning(memory: Any, user_id: int, on: bool) -> bool:
    """Switch learning from use on or off for a user; whether it changed."""
    before = memory.voice_learning(user_id)
    was = True if before is None else before.enabled
    if was == on:
        return False
    memory.update_voice_learning(user_id, lambda r: dataclasses.replace(r, enabled=on))
    return True


def learn_quietly(
    memory: Any, speaker: str | None, transcript: Any, confirmed: bool = False
) -> Learned | None:
    """`learn_from`, for the places that hear commands: learning is a side matter, so a
    failure in it is logged and the command goes on as if nothing was learned."""
    try:
        return learn_from(memory, speaker, transcript, confirmed=confirmed)
    except Exception:
        log.exception("could not learn from %s's command", speaker)
        return None


def same_words(a: str | None, b: str | None) -> bool:
    """Whether two renderings of a sentence are the same words ("Did you say …?" quotes the
    transcript; case and spacing aside)."""
    return a is not None and b is not None and a.lower().split() == b.lower().split()
