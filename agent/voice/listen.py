"""Streams of audio -> transcripts: a raw PCM stream (tests, files, sockets) or the microphone.

`listen(chunks, recognizer)` runs the endpointer over the chunks and decodes each utterance
when it ends, whole (the `decode_s` of each transcript: from the last chunk fed to the final
hypothesis).
"""

from __future__ import annotations

import logging
import queue
from collections.abc import Iterable, Iterator
from typing import Any

import numpy as np

from agent.voice.audio import SAMPLE_RATE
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
    utt: Utterance | None = None
    try:
        for chunk in chunks:
            for step in ep.push(chunk):
                if step.started:
                    utt = recognizer.utterance()
                if utt is not None and step.audio is not None:
                    utt.feed(step.audio)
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
