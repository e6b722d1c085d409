"""Voice: speak to the robot and hear it answer, offline (pocketsphinx in, espeak-ng out).

    from agent.voice import Recognizer, transcribe_wav, speak
    rec = Recognizer(known_objects, owners)       # grammar from the memory's names
    rec.transcribe(samples)                       # Transcript(text, confidence, in_grammar)
    transcribe_wav("get_my_wallet.wav", memory=mem)
    for t in listen(pcm_chunks(raw_bytes), rec): ...   # endpointed stream
    h = hearing(memory=mem, speaker="Alex")       # push-to-talk: feed() while recording,
    h.feed(block); ...; h.finish()                # finish() when the person is done
    speak("I've put your wallet on the table.")   # nothing (False) without an audio device

A transcript that is not `ok` (outside the grammar, or unclear) must not be acted on: say
`ASK_AGAIN` instead. Importing this package loads neither pocketsphinx nor sounddevice; the
module-level functions share one recogniser, made on first use.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Iterable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from agent.voice.audio import SAMPLE_RATE, AudioError, read_wav, synthesize
from agent.voice.config import EndpointConfig, RecognizerConfig
from agent.voice.endpoint import Endpointer, segments
from agent.voice.grammar import COMMAND_FORMS, Grammar, Vocabulary, build_grammar
from agent.voice.listen import (
    NO_MICROPHONE,
    Hearing,
    NoMicrophone,
    listen,
    listen_microphone,
    microphone_chunks,
    pcm_chunks,
)
from agent.voice.recognizer import ASK_AGAIN, Recognizer, Transcript, Utterance
from agent.voice.speech import Speaker, short_version

__all__ = [
    "ASK_AGAIN",
    "COMMAND_FORMS",
    "NO_MICROPHONE",
    "SAMPLE_RATE",
    "AudioError",
    "EndpointConfig",
    "Endpointer",
    "Grammar",
    "Hearing",
    "NoMicrophone",
    "Recognizer",
    "RecognizerConfig",
    "Speaker",
    "Transcript",
    "Utterance",
    "Vocabulary",
    "build_grammar",
    "default_recognizer",
    "hearing",
    "learn_from_use",
    "listen",
    "listen_microphone",
    "microphone_chunks",
    "pcm_chunks",
    "read_wav",
    "segments",
    "short_version",
    "speak",
    "stop",
    "synthesize",
    "transcribe",
    "transcribe_wav",
    "vocabulary_of_memory",
    "voice_profile_of",
]

log = logging.getLogger(__name__)
_lock = threading.Lock()
_recognizer: Recognizer | None = None
MAX_RECOGNIZERS = 3  # one per voice profile in use (about 145 MB each), the latest kept
_by_profile: dict[tuple[str | None, str | None], Recognizer] = {}
_speaker: Speaker | None = None


def vocabulary_of_memory(memory: Any) -> tuple[list[Any], list[str]]:
    """(known objects, owners) of a `memory.Memory`, as the agent sees them."""
    from agent.intents import KnownObject

    users = {u.id: u.name for u in memory.list_users()}
    objects = [
        KnownObject(o.id, users.get(o.owner, "?"), o.name, tuple(o.paraphrases))
        for o in memory.list_objects()
    ]
    return objects, list(users.values())


def voice_profile_of(memory: Any, speaker: str | None) -> tuple[str, str | None] | None:
    """The files of `speaker`'s voice profile in `memory` (`pga voice enrol`): the adaptation
    for speech as it is and the one for denoised speech (None if it has none); None: no such
    user, no profile, or a profile that is not a valid adaptation (logged; the model as
    shipped is used then)."""
    if memory is None or not speaker:
        return None
    from agent.voice.adapt import check_mllr
    from memory import UnknownRecordError

    try:
        user = memory.get_user(speaker)
    except UnknownRecordError:
        return None
    paths = [memory.voice_profile_path(user.id), memory.voice_profile_path(user.id, True)]
    if paths[0] is None:
        return None
    for path in paths:
        if path is None:
            continue
        try:
            check_mllr(Path(path).read_text())
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            log.warning("%s's voice profile %s is unusable (%s); recognising without it",
                        speaker, path, exc)  # fmt: skip
            return None
    return str(paths[0]), None if paths[1] is None else str(paths[1])


def default_recognizer(
    objects: Iterable[Any] | None = None,
    owners: Iterable[str] | None = None,
    memory: Any = None,
    speaker: str | None = None,
) -> Recognizer:
    """The shared recogniser, its grammar brought up to date with what is given (objects and
    owners, or a memory to read them from); with nothing given, the last vocabulary stays.
    With a memory and a `speaker`, it uses that person's voice profile, if they have one
    (and the model as shipped otherwise)."""
    global _recognizer
    if memory is not None:
        objects, owners = vocabulary_of_memory(memory)
    profile = voice_profile_of(memory, speaker) if memory is not None else None
    mllr, denoised = profile if profile is not None else (None, None)
    with _lock:
        current = None if _recognizer is None else _recognizer.config
        # a memory gives the whole vocabulary, so a new speaker's recogniser starts complete
        if current is None or (
            memory is not None and (current.mllr, current.denoised_mllr) != (mllr, denoised)
        ):
            key = (mllr, denoised)
            cached = _by_profile.pop(key, None)  # speakers taking turns: no rebuild each time
            if cached is None:
                cfg = replace(RecognizerConfig(), mllr=mllr, denoised_mllr=denoised)
                cached = Recognizer(objects or (), owners or (), cfg)
            _by_profile[key] = cached  # the most recent last
            while len(_by_profile) > MAX_RECOGNIZERS:
                _by_profile.pop(next(iter(_by_profile)))
            _recognizer = cached
    if objects is not None:
        objs = list(objects)
        people = list(owners) if owners is not None else sorted({o.owner for o in objs})
        _recognizer.update_vocabulary(objs, people)
    return _recognizer


def transcribe(
    audio: np.ndarray,
    sample_rate: int = SAMPLE_RATE,
    objects: Sequence[Any] | None = None,
    owners: Sequence[str] | None = None,
    memory: Any = None,
    speaker: str | None = None,
) -> Transcript:
    """One utterance (int16 mono) with the shared recogniser (`speaker`'s voice profile in
    `memory`, when they have one)."""
    rec = default_recognizer(objects, owners, memory, speaker)
    return rec.transcribe(audio, sample_rate)


def hearing(
    objects: Sequence[Any] | None = None,
    owners: Sequence[str] | None = None,
    memory: Any = None,
    speaker: str | None = None,
) -> Hearing:
    """A recording to be heard as it is made, with the shared recogniser (as `transcribe`:
    `speaker`'s voice profile in `memory`, when they have one): `feed` it the microphone's
    audio at SAMPLE_RATE, then `finish()` for the transcript `transcribe` would give."""
    return Hearing(default_recognizer(objects, owners, memory, speaker))


def transcribe_wav(
    path: str | Path,
    objects: Sequence[Any] | None = None,
    owners: Sequence[str] | None = None,
    memory: Any = None,
    speaker: str | None = None,
) -> Transcript:
    """One utterance from a WAV file (any rate; converted to 16 kHz mono)."""
    return transcribe(read_wav(path), SAMPLE_RATE, objects, owners, memory, speaker)


def learn_from_use(
    memory: Any, speaker: str | None, transcript: Transcript, confirmed: bool = False
) -> str | None:
    """After a command heard from `speaker` was acted on: add it to what their voice profile
    learns from (`agent.voice.usage`; commands trusted without asking, or `confirmed` with a
    "yes" to "Did you say …?"); a line for the person when their profile was made again, else
    None. Never raises."""
    from agent.voice.usage import learn_quietly

    learned = learn_quietly(memory, speaker, transcript, confirmed)
    return None if learned is None else learned.message()


def _shared_speaker() -> Speaker:
    global _speaker
    with _lock:
        if _speaker is None:
            _speaker = Speaker()
        return _speaker


def speak(text: str) -> bool:
    """Say the short version of a reply; False (and silence) when there is no audio device."""
    return _shared_speaker().speak(text)


def stop() -> None:
    """Stop speaking now (the person said or typed "stop")."""
    if _speaker is not None:
        _speaker.stop()
