"""Speech to text with pocketsphinx over the generated command grammar.

One `Recognizer` holds a pocketsphinx `Decoder` (the bundled en-us acoustic model and
dictionary, nothing downloaded) searching the JSGF grammar of `agent.voice.grammar`. Words the
dictionary lacks get pronunciations from `agent.voice.pronounce` when the vocabulary is set.

A hypothesis is trusted only when the grammar accepts the whole of it (the FSG search returns a
partial path when it reaches no final state) and its acoustic confidence is high enough;
anything else is decoded once more with the general language model, so the person sees what
was heard, and marked not `ok`: the agent asks again rather than guessing.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from agent.voice.audio import SAMPLE_RATE, resample
from agent.voice.config import RecognizerConfig
from agent.voice.grammar import Grammar, NamedObject, Vocabulary, build_grammar
from agent.voice.names import TEACHABLE_NAMES
from agent.voice.pronounce import pronounce

log = logging.getLogger(__name__)

ASK_AGAIN = "Sorry, I didn't catch that — could you say it again?"
_NON_WORDS = ("<s>", "</s>", "<sil>", "[")  # segment words that are not speech
_LOG_FLOOR = -745.0  # ln of the smallest double: a segment score that underflowed to 0


@dataclass(frozen=True)
class Transcript:
    """What was heard. `ok`: a command of the grammar, heard clearly enough to act on."""

    text: str  # the grammar's sentence, or the general model's guess when not in_grammar
    confidence: float  # 0..1
    in_grammar: bool
    min_confidence: float = RecognizerConfig.min_confidence
    decode_s: float = 0.0  # [s] from the last audio fed to this result

    @property
    def ok(self) -> bool:
        return self.in_grammar and bool(self.text) and self.confidence >= self.min_confidence


class Utterance:
    """One utterance being decoded as its audio arrives: `feed(...)` then `finish()`.

    Holds the recogniser for itself until finished (or cancelled): use it as a context
    manager, or call `finish` / `cancel` in a `finally`.
    """

    def __init__(self, recognizer: Recognizer) -> None:
        self._rec = recognizer
        self._chunks: list[np.ndarray] = []
        self._open = True
        recognizer._lock.acquire()
        try:
            recognizer._decoder.start_utt()
        except Exception:
            recognizer._lock.release()
            raise

    def feed(self, audio: np.ndarray, whole: bool = False) -> None:
        """int16 mono samples at SAMPLE_RATE. `whole`: this is all of the utterance at once
        (cepstral mean normalisation then uses all of it, not a running estimate)."""
        if not self._open:
            raise RuntimeError("this utterance is finished")
        pcm = np.ascontiguousarray(audio, dtype=np.int16)
        self._chunks.append(pcm)
        self._rec._decoder.process_raw(pcm.tobytes(), False, whole)

    def finish(self) -> Transcript:
        if not self._open:
            raise RuntimeError("this utterance is finished")
        t0 = time.perf_counter()
        try:
            self._rec._decoder.end_utt()
            result = self._rec._result(self._chunks)
        finally:
            self._close()
        return _with_time(result, time.perf_counter() - t0)

    def cancel(self) -> None:
        if self._open:
            try:
                self._rec._decoder.end_utt()
            finally:
                self._close()

    def _close(self) -> None:
        self._open = False
        self._rec._lock.release()

    def __enter__(self) -> Utterance:
        return self

    def __exit__(self, *exc: object) -> None:
        self.cancel()


def _with_time(t: Transcript, seconds: float) -> Transcript:
    return Transcript(t.text, t.confidence, t.in_grammar, t.min_confidence, seconds)


class Recognizer:
    """pocketsphinx with the command grammar of a vocabulary. Thread-safe (one utterance at a
    time); `update_vocabulary` whenever the memory changes."""

    def __init__(
        self,
        objects: Iterable[NamedObject] = (),
        owners: Iterable[str] = (),
        config: RecognizerConfig | None = None,
    ) -> None:
        from pocketsphinx import Decoder, set_loglevel

        set_loglevel("FATAL")
        self.config = config or RecognizerConfig()
        self._decoder = Decoder(
            samprate=SAMPLE_RATE,
            lm=None,
            dither=self.config.dither,
            **dict(self.config.decoder_options),
        )
        self._lm: object | None = None  # the general-LM decoder, made on first need
        self._lock = threading.RLock()
        self._added: dict[str, str] = {}  # words given pronunciations at run time
        self._searches = 0
        self.vocabulary: Vocabulary | None = None
        self.grammar: Grammar | None = None
        self.update_vocabulary(objects, owners)

    # -- vocabulary --------------------------------------------------------------------------
    def update_vocabulary(self, objects: Iterable[NamedObject], owners: Iterable[str] = ()) -> bool:
        """Rebuild the grammar for these objects and owners; False when nothing changed."""
        teachable = TEACHABLE_NAMES if self.config.teachable else ()
        vocabulary = Vocabulary.of(list(objects), list(owners), teachable)
        if vocabulary == self.vocabulary:
            return False
        grammar = build_grammar(vocabulary, self.config.slot_weight)
        with self._lock:
            dec = self._decoder
            new = pronounce(sorted(grammar.words), dec.lookup_word)
            for word, phones in new.items():
                dec.add_word(word, phones, False)
            self._added.update(new)
            if new:
                log.info("pronunciations added: %s", ", ".join(f"{w}={p}" for w, p in new.items()))
            old = f"cmd{self._searches}" if self._searches else None
            self._searches += 1
            name = f"cmd{self._searches}"
            dec.add_jsgf_string(name, grammar.jsgf)
            dec.activate_search(name)
            if old is not None:
                dec.remove_search(old)
            self.vocabulary, self.grammar = vocabulary, grammar
        return True

    @property
    def added_words(self) -> dict[str, str]:
        """Words the dictionary lacked, with the phones they were given."""
        return dict(self._added)

    # -- decoding ----------------------------------------------------------------------------
    def utterance(self) -> Utterance:
        return Utterance(self)

    def transcribe(self, audio: np.ndarray, sample_rate: int = SAMPLE_RATE) -> Transcript:
        """A whole utterance (int16 mono; resampled to 16 kHz if need be)."""
        pcm = resample(np.asarray(audio).reshape(-1), sample_rate)
        utt = self.utterance()
        try:
            utt.feed(pcm, whole=True)
        except BaseException:
            utt.cancel()
            raise
        return utt.finish()

    def _result(self, chunks: list[np.ndarray]) -> Transcript:
        """After end_utt: the grammar's hypothesis, scored and checked (lock held)."""
        cfg, dec = self.config, self._decoder
        hyp = dec.hyp()
        text = " ".join(hyp.hypstr.split()) if hyp is not None else ""
        confidence = 0.0
        if text:
            frames = 0
            total = 0.0
            for seg in dec.seg():
                if seg.word.startswith(_NON_WORDS):
                    continue
                frames += seg.end_frame - seg.start_frame + 1
                total += math.log(seg.ascore) if seg.ascore > 0 else _LOG_FLOOR
            if frames:
                score = total / frames
                confidence = 1.0 / (1.0 + math.exp(-cfg.score_slope * (score - cfg.score_centre)))
        assert self.grammar is not None
        if text and self.grammar.accepts(text):
            return Transcript(text, confidence, True, cfg.min_confidence)
        guess = self._general_lm(chunks) if cfg.fallback_lm else text
        low = min(confidence, cfg.min_confidence / 2)
        return Transcript(guess, low, False, cfg.min_confidence)

    def _general_lm(self, chunks: list[np.ndarray]) -> str:
        """What the general language model hears (a guess to show, never acted on)."""
        if not chunks:
            return ""
        from pocketsphinx import Decoder

        if self._lm is None:
            self._lm = Decoder(samprate=SAMPLE_RATE, dither=self.config.dither)
        lm = self._lm
        lm.start_utt()  # type: ignore[attr-defined]
        lm.process_raw(np.concatenate(chunks).tobytes(), False, True)  # type: ignore[attr-defined]
        lm.end_utt()  # type: ignore[attr-defined]
        hyp = lm.hyp()  # type: ignore[attr-defined]
        return " ".join(hyp.hypstr.split()) if hyp is not None else ""
