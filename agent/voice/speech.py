"""Speech out: espeak-ng says a short version of a reply; `stop()` cuts it off at once.

The audio is made by espeak-ng and played through sounddevice. Where there is no output device
(a server, a container, PortAudio missing) `speak` says nothing and returns False: the replies
are still on the screen, so the chat goes on.
"""

from __future__ import annotations

import logging
import re
import threading
from typing import Any

import numpy as np

from agent.voice.audio import AudioError, espeak_wav, from_wav_bytes

log = logging.getLogger(__name__)

MAX_SPOKEN_CHARS = 160  # a spoken reply is its first sentences up to about this long
DEFAULT_VOICE = "en-us"
DEFAULT_SPEED = 165  # [words/min] espeak-ng's -s

_MARKUP = re.compile(r"[*_`#>]+|\[([^\]]*)\]\([^)]*\)")
_PARENS = re.compile(r"\s*\([^)]*\)")
_SENTENCE_END = re.compile(r"(?<=[.!?])\s+")


def short_version(text: str, max_chars: int = MAX_SPOKEN_CHARS) -> str:
    """A reply as it should be spoken: no Markdown, no asides, its first sentences only."""
    plain = _MARKUP.sub(lambda m: m.group(1) or "", text)
    plain = _PARENS.sub("", plain)
    plain = " ".join(plain.split())
    out = ""
    for sentence in _SENTENCE_END.split(plain):
        if out and len(out) + 1 + len(sentence) > max_chars:
            break
        out = f"{out} {sentence}".strip()
    if len(out) > max_chars:  # one long sentence: cut at a word
        out = out[:max_chars].rsplit(" ", 1)[0] + "…"
    return out


class Speaker:
    """Speech out through one output device. `speak` blocks until done or `stop()`ped."""

    def __init__(self, voice: str = DEFAULT_VOICE, speed: int = DEFAULT_SPEED) -> None:
        self.voice = voice
        self.speed = speed
        self._stopped = threading.Event()
        self._lock = threading.Lock()
        self._sd: Any = None
        self._available: bool | None = None

    def available(self) -> bool:
        """Whether an output device exists (checked once)."""
        if self._available is None:
            self._available = self._open()
        return self._available

    def _open(self) -> bool:
        try:
            import sounddevice
        except (ImportError, OSError) as exc:
            log.info("no speech out: %s", exc)
            return False
        try:
            sounddevice.query_devices(kind="output")
        except (ValueError, sounddevice.PortAudioError) as exc:
            log.info("no speech out: no output device (%s)", exc)
            return False
        self._sd = sounddevice
        return True

    def speak(self, text: str) -> bool:
        """Say the short version of `text`; False when nothing could be played."""
        words = short_version(text)
        if not words or not self.available():
            return False
        try:
            audio = from_wav_bytes(espeak_wav(words, self.voice, self.speed))
        except AudioError as exc:
            log.warning("could not speak: %s", exc)
            return False
        return self.play(audio)

    def play(self, audio: np.ndarray) -> bool:
        """int16 mono at 16 kHz, interruptible by `stop()`."""
        from agent.voice.audio import SAMPLE_RATE

        if not self.available():
            return False
        sd = self._sd
        with self._lock:  # one reply at a time; a stop() ends the one playing
            self._stopped.clear()
            try:
                sd.play(audio, SAMPLE_RATE)
                duration = len(audio) / SAMPLE_RATE
                if self._stopped.wait(timeout=duration + 0.2):
                    sd.stop()
                    return False
                sd.wait()
            except sd.PortAudioError as exc:
                log.warning("could not play speech: %s", exc)
                self._available = False
                return False
        return True

    def stop(self) -> None:
        """Cut off the reply being spoken (any thread)."""
        self._stopped.set()
        if self._sd is not None:
            try:
                self._sd.stop()
            except Exception as exc:  # noqa: BLE001 - stopping must never raise
                log.debug("sounddevice stop: %s", exc)
