"""Push-to-talk for the chat: record from the microphone until the key is pressed again, and
turn the audio into text with whatever `agent.voice` offers — as it is recorded where it
offers `hearing` (the search under way once the person pauses), else after.

`agent.voice` is optional here: it is imported only when the person presses the talk key, and
anything missing (the module, its recogniser, a microphone) becomes a `VoiceUnavailable` whose
message tells the person to type instead.
"""

from __future__ import annotations

import inspect
import logging
import queue
import tempfile
import threading
import time
import wave
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from skills.errors import PgaError

log = logging.getLogger(__name__)

SAMPLE_RATE = 16_000  # [Hz] what pocketsphinx's en-us acoustic model expects
MAX_SECONDS = 15.0  # [s] a push-to-talk turn ends by itself after this long
NO_MICROPHONE = "no microphone found — type instead"


class VoiceUnavailable(PgaError):
    """Push-to-talk cannot work here (no recogniser, no microphone)."""


def _heard_of(result: Any) -> tuple[str, bool]:
    """A transcript object (`.text`, `.ok`, `.unsure`) or a plain string -> (the words, "" when
    not trusted; whether they were heard only just clearly enough: `Transcript.unsure`)."""
    if isinstance(result, str):
        return result.strip(), False
    if getattr(result, "ok", True) is False:
        return "", False
    words = str(getattr(result, "text", "") or "").strip()
    return words, bool(words) and getattr(result, "unsure", False) is True


def _accepts(fn: Callable[..., Any], name: str) -> bool:
    try:
        return name in inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return False


class PushToTalk:
    """One microphone and one recogniser. `record(stop)` blocks until `stop` is set."""

    def __init__(self, voice: Any, sounddevice: Any) -> None:
        self._voice = voice
        self._sd = sounddevice
        self._last: Any = None  # the last transcript `hear` got (`take_heard`)

    @classmethod
    def open(cls) -> PushToTalk:
        """Raises VoiceUnavailable with a message for the person when it cannot work."""
        try:
            import agent.voice as voice
        except ImportError as exc:
            raise VoiceUnavailable(f"{NO_MICROPHONE} (speech recognition missing: {exc})") from None
        if not any(hasattr(voice, n) for n in ("transcribe", "transcribe_wav")):
            raise VoiceUnavailable(f"{NO_MICROPHONE} (agent.voice cannot transcribe yet)")
        from agent.voice.listen import NoMicrophone, open_microphone

        try:
            sounddevice = open_microphone()
        except NoMicrophone as exc:
            raise VoiceUnavailable(str(exc)) from None
        return cls(voice, sounddevice)

    def record(self, stop: threading.Event, max_seconds: float = MAX_SECONDS) -> np.ndarray:
        """Mono int16 samples at SAMPLE_RATE from now until `stop` is set (or max_seconds)."""
        chunks: list[np.ndarray] = []
        try:
            with self._microphone(chunks.append):
                stop.wait(timeout=max_seconds)
        except self._sd.PortAudioError as exc:
            raise VoiceUnavailable(f"{NO_MICROPHONE} ({exc})") from None
        return np.concatenate(chunks) if chunks else np.zeros(0, dtype=np.int16)

    def _microphone(self, take: Callable[[np.ndarray], Any]) -> Any:
        """The microphone's input stream (a context manager), giving `take` each block of
        int16 samples at SAMPLE_RATE."""
        return self._sd.InputStream(
            samplerate=SAMPLE_RATE,
            channels=1,
            dtype="int16",
            callback=lambda data, *_: take(data[:, 0].copy()),
        )

    def listen(
        self,
        stop: threading.Event,
        objects: Sequence[Any] = (),
        memory: Any = None,
        speaker: str | None = None,
        max_seconds: float = MAX_SECONDS,
    ) -> tuple[str, bool]:
        """Record until `stop` is set (or max_seconds) and hear it: as `hear` of the
        recording, but heard while it is recorded when agent.voice offers `hearing`."""
        start = getattr(self._voice, "hearing", None)
        if start is None:
            return self.hear(self.record(stop, max_seconds), objects, memory, speaker)
        blocks: queue.Queue[np.ndarray] = queue.Queue()
        heard = None
        try:
            try:
                with self._microphone(blocks.put):
                    deadline = time.monotonic() + max_seconds
                    # recording already: the recogniser (grammar, voice profile) may take a
                    # second to load, and what is said meanwhile waits in `blocks`
                    heard = start(**self._vocabulary_kwargs(start, objects, memory, speaker))
                    while not stop.is_set() and time.monotonic() < deadline:
                        try:
                            heard.feed(blocks.get(timeout=0.05))
                        except queue.Empty:
                            continue
            except self._sd.PortAudioError as exc:
                raise VoiceUnavailable(f"{NO_MICROPHONE} ({exc})") from None
            while not blocks.empty():  # what the microphone gave before it was closed
                heard.feed(blocks.get_nowait())
            self._last = heard.finish()
        except BaseException:
            if heard is not None:
                heard.cancel()
            raise
        return _heard_of(self._last)

    def transcribe(self, audio: np.ndarray, objects: Sequence[Any] = ()) -> str:
        """The words in `audio` ("" when the recogniser was not sure)."""
        return self.hear(audio, objects)[0]

    def enrolled(self, memory: Any, speaker: str | None) -> bool | None:
        """Whether `speaker` has a usable voice profile in `memory` (None: cannot tell)."""
        fn = getattr(self._voice, "voice_profile_of", None)
        if fn is None or memory is None or not speaker:
            return None
        try:
            return fn(memory, speaker) is not None
        except Exception:  # noqa: BLE001 - a hint only; never break push-to-talk for it
            return None

    def hear(
        self,
        audio: np.ndarray,
        objects: Sequence[Any] = (),
        memory: Any = None,
        speaker: str | None = None,
    ) -> tuple[str, bool]:
        """(the words in `audio`, "" when the recogniser was not sure; whether an action
        in them should be confirmed first: `agent.voice.Transcript.unsure`). With a memory
        and a speaker, that person's voice profile is used, if they have one."""
        voice = self._voice
        fn = getattr(voice, "transcribe", None)
        if fn is not None:
            kwargs = self._vocabulary_kwargs(fn, objects, memory, speaker)
            if _accepts(fn, "sample_rate"):
                kwargs["sample_rate"] = SAMPLE_RATE
            self._last = fn(audio, **kwargs)
            return _heard_of(self._last)
        with tempfile.TemporaryDirectory(prefix="pga-talk-") as tmp:
            path = Path(tmp) / "talk.wav"
            with wave.open(str(path), "wb") as w:
                w.setnchannels(1)
                w.setsampwidth(2)
                w.setframerate(SAMPLE_RATE)
                w.writeframes(audio.astype(np.int16).tobytes())
            return _heard_of(voice.transcribe_wav(str(path)))

    @staticmethod
    def _vocabulary_kwargs(
        fn: Callable[..., Any], objects: Sequence[Any], memory: Any, speaker: str | None
    ) -> dict[str, Any]:
        """What `fn` takes of the grammar's sources: the memory (and the speaker, for their
        voice profile), or else the known objects."""
        kwargs: dict[str, Any] = {}
        if memory is not None and _accepts(fn, "memory"):
            kwargs["memory"] = memory  # the grammar from it, and the speaker's profile
            if speaker and _accepts(fn, "speaker"):
                kwargs["speaker"] = speaker
        elif objects and _accepts(fn, "objects"):
            kwargs["objects"] = list(objects)
        return kwargs

    def take_heard(self) -> Any:
        """The transcript the last `hear` got (once; None when there is none): its speaker's
        voice profile may `learn` from it once the turn it started is done."""
        transcript, self._last = self._last, None
        return transcript

    def learn(
        self, memory: Any, speaker: str | None, transcript: Any, confirmed: bool = False
    ) -> str | None:
        """Let the speaker's voice profile learn from `transcript` (`agent.voice.learn_from_use`:
        a command heard clearly, or one the person `confirmed` with "yes" to "Did you say
        …?"); a line for the person when their profile changed, else None."""
        fn = getattr(self._voice, "learn_from_use", None)
        if fn is None or transcript is None or memory is None or not speaker:
            return None
        if confirmed:
            note = fn(memory, speaker, transcript, confirmed)
        else:
            note = fn(memory, speaker, transcript)
        return note if isinstance(note, str) else None


def speak(text: str) -> None:
    """Say `text` aloud with agent.voice's speech out, if it has one (else nothing)."""
    try:
        import agent.voice as voice
    except ImportError:
        return
    fn = getattr(voice, "speak", None) or getattr(voice, "say", None)
    if callable(fn):
        try:
            fn(text)
        except (OSError, PgaError) as exc:
            log.warning("could not speak: %s", exc)


def stop_speaking() -> None:
    """Cut off the reply being spoken, if agent.voice is speaking one."""
    import sys

    voice = sys.modules.get("agent.voice")  # not imported: nothing is being spoken
    fn = getattr(voice, "stop", None)
    if callable(fn):
        fn()
