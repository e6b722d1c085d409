"""Streams of audio -> transcripts: a raw PCM stream (tests, files, sockets) or the microphone.

`listen(chunks, recognizer)` runs the endpointer over the chunks and decodes each utterance
as it goes: the grammar search starts when the utterance may be over (its quiet tail has
`RecognizerConfig.search_ahead_s` left to run) and the transcript comes when the tail is done
(the `decode_s` of each transcript: from the last chunk fed to the final hypothesis).
"""

from __future__ import annotations

import logging
import queue
from collections.abc import Iterable, Iterator
from typing import Any

import numpy as np

from agent.voice.audio import SAMPLE_RATE, starts_loud
from agent.voice.config import EndpointConfig
from agent.voice.endpoint import Endpointer
from agent.voice.recognizer import Recognizer, Transcript, Utterance
from skills.errors import PgaError

log = logging.getLogger(__name__)

NO_MICROPHONE = "no microphone found — type instead"
MIC_BLOCK = 480  # samples per callback: one 30 ms endpointer frame (stack notes, section 4)


class NoMicrophone(PgaError):
    """No input device (or no PortAudio library): the person has to type."""


def listen(
    chunks: Iterable[np.ndarray], recognizer: Recognizer, config: EndpointConfig | None = None
) -> Iterator[Transcript]:
    """One Transcript per utterance found in `chunks` (int16 mono at SAMPLE_RATE)."""
    ep = Endpointer(config)
    _check_ahead(recognizer, ep.config)
    utt: Utterance | None = None
    try:
        for chunk in chunks:
            for step in ep.push(chunk):
                if step.started:
                    utt = recognizer.utterance()
                if utt is not None and step.audio is not None:
                    utt.feed(step.audio, ends_in=step.ends_in)
                if step.ended and utt is not None:
                    if step.dropped:
                        utt.cancel()
                    else:
                        yield utt.finish()
                    utt = None
        if utt is not None:  # the stream ended inside speech
            yield utt.finish()
            utt = None
    finally:
        if utt is not None:
            utt.cancel()


def _check_ahead(recognizer: Recognizer, config: EndpointConfig) -> None:
    """The search must start inside the quiet tail, not with the speech: its estimates come
    from what came before."""
    ahead = recognizer.config.search_ahead_s
    if ahead is not None and ahead >= config.hangover_s:
        raise ValueError(
            f"search_ahead_s ({ahead} s) must be shorter than the endpointer's hangover_s "
            f"({config.hangover_s} s)"
        )


class Hearing:
    """A recording heard while it is made (push-to-talk): `feed` the audio as the microphone
    gives it, `finish()` when the person ends it. The transcript is the one
    `Recognizer.transcribe` gives for the whole recording — the endpointer's utterances in it,
    joined (when the person ends it after the endpointer's quiet tail has run; ended inside
    the tail, the search's estimates come from a little less of it) — but the grammar search
    is under way as soon as the person pauses, so little is left to do when they end it. A
    recording whose first 60 ms are already loud (talking when the key went down:
    `audio.starts_loud`) is heard again whole at `finish`, as `transcribe` hears it. The
    recogniser is held from the first speech to `finish` (or `cancel`)."""

    def __init__(self, recognizer: Recognizer, config: EndpointConfig | None = None) -> None:
        self._rec = recognizer
        self._ep = Endpointer(config)
        _check_ahead(recognizer, self._ep.config)
        self._all: list[np.ndarray] = []  # everything (for a recording with no speech found)
        self._kept: list[np.ndarray] = []  # the audio of the utterances found so far
        self._current: list[np.ndarray] = []  # and of the one going on
        self._utt: Utterance | None = None
        self._open = True

    def feed(self, chunk: np.ndarray) -> None:
        """int16 mono samples at SAMPLE_RATE, any number."""
        if not self._open:
            raise RuntimeError("this recording is finished")
        pcm = np.asarray(chunk, dtype=np.int16).reshape(-1)
        self._all.append(pcm)
        try:
            for step in self._ep.push(pcm):
                self._step(step)
        except BaseException:
            self.cancel()
            raise

    def _step(self, step: Any) -> None:
        if step.started and self._utt is None:
            self._utt = self._rec.utterance()
        if step.audio is not None and self._utt is not None:
            self._current.append(step.audio)
            self._utt.feed(step.audio, ends_in=step.ends_in)
        if step.ended:
            if step.dropped:  # a click, not speech: what came before it is heard without it
                if self._utt is not None:
                    self._utt.cancel()
                    self._utt = None
                if self._kept:  # searched ahead again, as a clip of them would be
                    self._utt = self._rec.utterance()
                    kept = np.concatenate(self._kept)
                    tail = min(self._rec.ahead_samples or 0, len(kept) // 2)
                    self._utt.feed(kept[: len(kept) - tail], ends_in=tail)
                    self._utt.feed(kept[len(kept) - tail :], ends_in=0)
            else:
                self._kept += self._current
            self._current = []

    def finish(self) -> Transcript:
        if not self._open:
            raise RuntimeError("this recording is finished")
        self._open = False
        audio = np.concatenate(self._all) if self._all else np.zeros(0, dtype=np.int16)
        if self._utt is not None and audio.size and starts_loud(audio):
            # speech from the first block on (the key pressed while already talking): the
            # endpointer learnt its floor from the first word, so it is heard again whole,
            # with quiet put before it, as `transcribe` hears such a clip
            self._utt.cancel()
            self._utt = None
        if self._utt is not None:
            utt, self._utt = self._utt, None
            return utt.finish()
        # no speech found, or heard again: as `transcribe` hears such a recording
        return self._rec.transcribe(audio)

    def cancel(self) -> None:
        self._open = False
        if self._utt is not None:
            utt, self._utt = self._utt, None
            utt.cancel()


def pcm_chunks(data: bytes, block: int = MIC_BLOCK) -> Iterator[np.ndarray]:
    """A raw PCM stream (16-bit little-endian mono at 16 kHz) in blocks of `block` samples."""
    pcm = np.frombuffer(data[: len(data) // 2 * 2], dtype="<i2").astype(np.int16)
    for i in range(0, len(pcm), block):
        yield pcm[i : i + block]


def open_microphone() -> Any:
    """The sounddevice module, checked to have an input device; NoMicrophone otherwise."""
    try:
        import sounddevice
    except (ImportError, OSError) as exc:  # OSError: the PortAudio library is missing
        raise NoMicrophone(f"{NO_MICROPHONE} ({exc})") from None
    try:
        sounddevice.query_devices(kind="input")
    except (ValueError, sounddevice.PortAudioError) as exc:
        raise NoMicrophone(f"{NO_MICROPHONE} ({exc})") from None
    return sounddevice


def microphone_chunks(stop: Any = None, block: int = MIC_BLOCK) -> Iterator[np.ndarray]:
    """Blocks of int16 samples from the default microphone until `stop` (an Event) is set."""
    sd = open_microphone()
    blocks: queue.Queue[np.ndarray] = queue.Queue()

    def on_audio(data: Any, frames: int, time_info: Any, status: Any) -> None:
        if status:
            log.debug("microphone: %s", status)
        blocks.put(np.frombuffer(bytes(data), dtype=np.int16).copy())

    try:
        with sd.RawInputStream(
            samplerate=SAMPLE_RATE, channels=1, dtype="int16", blocksize=block, callback=on_audio
        ):
            while stop is None or not stop.is_set():
                try:
                    yield blocks.get(timeout=0.1)
                except queue.Empty:
                    continue
    except sd.PortAudioError as exc:
        raise NoMicrophone(f"{NO_MICROPHONE} ({exc})") from None


def listen_microphone(recognizer: Recognizer, stop: Any = None) -> Iterator[Transcript]:
    """Transcripts of what is said into the microphone, until `stop` is set."""
    return listen(microphone_chunks(stop), recognizer)
