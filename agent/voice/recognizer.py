"""Speech to text with pocketsphinx over the generated command grammar.

One `Recognizer` holds a pocketsphinx `Decoder` (the bundled en-us acoustic model and
dictionary, nothing downloaded) searching the JSGF grammar of `agent.voice.grammar`. Words the
dictionary lacks get pronunciations from `agent.voice.pronounce` when the vocabulary is set.

An utterance's audio is collected as it arrives and decoded whole when it ends (with the
cepstral mean of the utterance itself: `RecognizerConfig.cmn`); a running mean carried over
from earlier speech made the result depend on what had been said before, and on the length of
the leading silence. A hypothesis is trusted only when the grammar accepts the whole of it (the
FSG search returns a partial path when it reaches no final state) and its acoustic confidence
— the mean score per frame of the hypothesis force-aligned to the audio, or for denoised
speech a model of the alignment's shape (`agent.voice.trust`) — is high enough;
anything else is decoded once more with the general language model, so the person sees what
was heard, and marked not `ok`: the agent asks again rather than guessing.
"""

from __future__ import annotations

import contextlib
import logging
import math
import threading
import time
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from agent.voice.audio import (
    SAMPLE_RATE,
    NoiseSuppressor,
    noise_spectrum,
    resample,
    snr_db,
    suppress_noise,
    with_quiet_around,
)
from agent.voice.config import RecognizerConfig
from agent.voice.grammar import Grammar, NamedObject, Vocabulary, build_grammar
from agent.voice.names import TEACHABLE_NAMES
from agent.voice.pronounce import pronounce
from agent.voice.trust import Segment, alignment_features

log = logging.getLogger(__name__)

ASK_AGAIN = "Sorry, I didn't catch that — could you say it again?"
_LOG_FLOOR = -745.0  # ln of the smallest double: a segment score that underflowed to 0


@dataclass(frozen=True)
class Transcript:
    """What was heard. `ok`: a command of the grammar, heard clearly enough to act on."""

    text: str  # the grammar's sentence, or the general model's guess when not in_grammar
    confidence: float  # 0..1
    in_grammar: bool
    min_confidence: float = RecognizerConfig.min_confidence
    decode_s: float = 0.0  # [s] from the last audio fed to this result
    # the aligned mean log score per frame the confidence came from (None: not scored), and
    # whether noise was subtracted first (which centre applies): for calibration
    score: float | None = None
    denoised: bool = False
    features: tuple[float, ...] | None = None  # agent.voice.trust.FEATURES of the alignment
    # denoised speech decoded again with stronger subtraction: whether it was heard the same
    # (None: not rechecked)
    rechecked: bool | None = None
    confirm_below: float = RecognizerConfig.confirm_below
    # the speech as it was decoded (int16 at 16 kHz, denoised when `denoised`): what a voice
    # profile learns from (`agent.voice.usage`); None when there was none
    speech: np.ndarray | None = field(default=None, repr=False, compare=False)

    @property
    def ok(self) -> bool:
        return self.in_grammar and bool(self.text) and self.confidence >= self.min_confidence

    @property
    def unsure(self) -> bool:
        """Trusted, but not by much: an action heard so is confirmed before it is done."""
        return self.ok and self.confidence < self.confirm_below


class Utterance:
    """One utterance: `feed(...)` its audio as it arrives, then `finish()`.

    Holds the recogniser for itself until finished (or cancelled): use it as a context
    manager, or call `finish` / `cancel` in a `finally`. With `cmn="batch"` (the default) the
    grammar search starts once the utterance may be over — `feed(..., ends_in=...)` says when
    the endpointer's quiet tail has `RecognizerConfig.search_ahead_s` or less to run — and goes
    on as the tail arrives, so `finish` has little left to do; without such hints the audio is
    decoded whole in `finish`. With `cmn="live"`, as it arrives.
    """

    def __init__(self, recognizer: Recognizer) -> None:
        self._rec = recognizer
        self._chunks: list[np.ndarray] = []
        self._open = True
        self._live = recognizer.config.cmn == "live"
        self._ahead: _Ahead | None = None  # the search started before the end
        self._samples = 0  # fed so far
        self._was_quiet = False  # the last feed was inside the tail's last part
        self.restarts = 0  # searches started early and begun again on a longer head
        recognizer._lock.acquire()
        if self._live:
            try:
                recognizer._decoder.start_utt()
            except Exception:
                recognizer._lock.release()
                raise

    def feed(self, audio: np.ndarray, ends_in: int | None = None) -> None:
        """int16 mono samples at SAMPLE_RATE; `ends_in`: how many more samples of quiet would
        end the utterance (`agent.voice.endpoint.Step.ends_in`; None: not known)."""
        if not self._open:
            raise RuntimeError("this utterance is finished")
        pcm = np.ascontiguousarray(audio, dtype=np.int16)
        self._chunks.append(pcm)
        rec = self._rec
        if self._live:
            rec._decoder.process_raw(pcm.tobytes(), False, False)
            return
        early = rec._ahead_samples
        quiet = early is not None and ends_in is not None and ends_in <= early
        self._samples += len(pcm)
        if quiet and not self._was_quiet and self._ahead is not None:
            # A new pause after speech went on: the search goes on with the head it has,
            # unless the utterance has since grown to RESTART_GROWTH times that head — then
            # it starts again on all of it (so a long recording is searched at most about
            # twice over, not once per pause).
            if self._samples >= RESTART_GROWTH * len(self._ahead.head):
                self._ahead.cancel()
                self._ahead = None
                self.restarts += 1
            else:
                self._ahead.feed(pcm)
        elif self._ahead is not None:
            self._ahead.feed(pcm)
        if quiet and self._ahead is None:
            self._ahead = _Ahead(rec, np.concatenate(self._chunks), recheck=True)
        self._was_quiet = quiet

    @property
    def searching(self) -> bool:
        """Whether the grammar search has started (before `finish`)."""
        return self._ahead is not None or (self._live and self._open)

    def finish(self) -> Transcript:
        if not self._open:
            raise RuntimeError("this utterance is finished")
        t0 = time.perf_counter()
        rec = self._rec
        try:
            if self._live:
                rec._decoder.end_utt()
                result = rec._result(rec._decoder, self._chunks)
            elif self._ahead is not None:
                ahead, self._ahead = self._ahead, None
                result = rec._conclude(ahead)
            else:
                result = rec._decode(self._chunks)
        finally:
            self._close()
        return _with_time(result, time.perf_counter() - t0)

    def cancel(self) -> None:
        if self._open:
            try:
                if self._live:
                    self._rec._decoder.end_utt()
                elif self._ahead is not None:
                    self._ahead.cancel()
            finally:
                self._ahead = None
                self._close()

    def _close(self) -> None:
        self._open = False
        self._rec._lock.release()

    def __enter__(self) -> Utterance:
        return self

    def __exit__(self, *exc: object) -> None:
        self.cancel()


_PIECE = 4800  # samples searched per call (0.3 s of audio, some 30 ms of work)
# an utterance that goes on after its search started is searched again from the start at a
# pause once it is this many times as long as the head the search had
RESTART_GROWTH = 2.0
_MIN_MEAN = 1600  # [samples] a head shorter than this (0.1 s) has no cepstral mean of its own


class _Search:
    """One grammar search fed as an utterance arrives: its decoder subtracts the cepstral mean
    of the utterance's head (what had arrived when it started; `RecognizerConfig.cmn` "batch"),
    and for denoised speech the audio first has the head's noise subtracted
    (`agent.voice.audio.NoiseSuppressor`, the same as `suppress_noise` over the whole)."""

    def __init__(
        self,
        rec: Recognizer,
        dec,
        head: np.ndarray,
        noise: np.ndarray | None = None,
        over: float = 0.0,
        floor: float = 0.0,
    ) -> None:
        self.dec = dec
        self._filter = None if noise is None else NoiseSuppressor(noise, over, floor)
        self._given: list[np.ndarray] = []  # what the decoder was fed
        self._cmn: str | None = None
        if rec._batch_mean and len(head) >= _MIN_MEAN:
            shown = head if noise is None else suppress_noise(head, over, floor, noise)
            self._cmn = rec._cepstral_mean(shown)
            dec.set_cmn(self._cmn)
        dec.start_utt()
        self._running = True
        try:
            self.feed(head)
        except BaseException:
            self.cancel()
            raise

    def feed(self, pcm: np.ndarray) -> None:
        self._give(pcm if self._filter is None else self._filter.push(pcm))

    def _give(self, pcm: np.ndarray) -> None:
        if len(pcm):
            pcm = np.ascontiguousarray(pcm, dtype=np.int16)
            self._given.append(pcm)
            # in pieces: the bindings hold the interpreter lock while they search, and a
            # microphone's callback needs it (a head of seconds is searched at once)
            for i in range(0, len(pcm), _PIECE):
                if self._cmn is not None:
                    # set again before each piece: the live normalisation would move its
                    # mean once 300 frames had passed since it was set (cmn_live.c)
                    self.dec.set_cmn(self._cmn)
                self.dec.process_raw(pcm[i : i + _PIECE].tobytes(), False, False)

    def finish(self) -> np.ndarray:
        """Ends the search (its hypothesis is the decoder's); the audio it searched."""
        if self._filter is not None:
            self._give(self._filter.flush())
        self._running = False
        self.dec.end_utt()
        return np.concatenate(self._given) if self._given else np.zeros(0, dtype=np.int16)

    def cancel(self) -> None:
        if self._running:
            self._running = False
            self.dec.end_utt()


class _Ahead:
    """The searches of one utterance, started on its head: the grammar search of the speech as
    it is, or of the denoised speech when the head's SNR is low (and then, with `recheck`, the
    second search with stronger subtraction as well, `RecognizerConfig.recheck_over`)."""

    def __init__(self, rec: Recognizer, head: np.ndarray, recheck: bool) -> None:
        cfg = rec.config
        self.head = head
        self.rest: list[np.ndarray] = []
        self.noise = rec._noise_of(head)
        self.denoised = self.noise is not None
        self.recheck: _Search | None = None
        if self.noise is None:
            self.main = _Search(rec, rec._decoder, head)
            return
        self.main = _Search(rec, rec._denoised_decoder, head, self.noise,
                            cfg.denoise_over, cfg.denoise_floor)  # fmt: skip
        if recheck and cfg.recheck_over is not None:
            try:
                self.recheck = _Search(rec, rec._recheck_decoder, head, self.noise,
                                       cfg.recheck_over, cfg.recheck_floor)  # fmt: skip
            except BaseException:
                self.main.cancel()
                raise

    def feed(self, pcm: np.ndarray) -> None:
        self.rest.append(pcm)
        self.main.feed(pcm)
        if self.recheck is not None:
            self.recheck.feed(pcm)

    def cancel(self) -> None:
        try:
            self.main.cancel()
        finally:
            if self.recheck is not None:
                self.recheck.cancel()


NO_SPEECH_RANGE_DB = 6.0  # a clip whose 30 ms loudness varies less than this holds no speech


def speech_span(pcm: np.ndarray) -> np.ndarray:
    """The utterances the endpointer finds in `pcm`, joined (with their pre-roll and tail);
    all of `pcm` when it finds none (no quiet to learn the noise floor from) — or nothing
    when none is found and the loudness hardly changes (silence, steady noise)."""
    from agent.voice.endpoint import segments

    found = list(segments(pcm[i : i + 480] for i in range(0, len(pcm), 480)))
    if found:
        return np.concatenate(found)
    return pcm if loudness_range_db(pcm) >= NO_SPEECH_RANGE_DB else pcm[:0]


def loudness_range_db(pcm: np.ndarray, frame: int = 480) -> float:
    """How much the loudness of 30 ms frames varies (95th minus 10th percentile, dB): speech
    goes from syllables to gaps and stops (tens of dB), silence and steady noise hardly move."""
    n = len(pcm) // frame * frame
    if n == 0:
        return 0.0
    x = np.asarray(pcm[:n], dtype=np.float64).reshape(-1, frame)
    db = 10.0 * np.log10((x**2).mean(axis=1) + 1.0)
    return float(np.percentile(db, 95) - np.percentile(db, 10))


_means: dict[bool, Any] = {}  # one features-only decoder per dither setting, for all
_means_lock = threading.RLock()


def cepstral_mean(pcm: np.ndarray, dither: bool = True) -> str:
    """The cepstral mean of `pcm` (int16 at SAMPLE_RATE) as pocketsphinx's batch normalisation
    computes it, in the form `Decoder.set_cmn` takes: from a decoder that computes the
    features and scores one frame in 1000 (a few ms per second of audio), shared by every
    recogniser (each would otherwise hold another copy of the acoustic model)."""
    with _means_lock:
        mean = _mean_decoder(dither)
        mean.start_utt()
        try:
            mean.process_raw(np.ascontiguousarray(pcm, dtype=np.int16).tobytes(), True, True)
            return str(mean.get_cmn(False))
        finally:
            mean.end_utt()


def _mean_decoder(dither: bool) -> Any:
    from pocketsphinx import Decoder

    with _means_lock:
        mean = _means.get(dither)
        if mean is None:
            mean = Decoder(samprate=SAMPLE_RATE, lm=None, dither=dither, cmn="batch", ds=1000,
                           topn=1, loglevel="FATAL")  # fmt: skip
            mean.add_jsgf_string("mean", "#JSGF V1.0;\ngrammar mean;\npublic <s> = yes;\n")
            mean.activate_search("mean")
            _means[dither] = mean
        return mean


def _hypothesis(decoder) -> str:
    """The decoder's best hypothesis after end_utt, its words single-spaced ("" for none)."""
    hyp = decoder.hyp()
    return " ".join(hyp.hypstr.split()) if hyp is not None else ""


def _with_time(t: Transcript, seconds: float) -> Transcript:
    return replace(t, decode_s=seconds)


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
        self.config = cfg = config or RecognizerConfig()

        # "batch": each utterance's own cepstral mean, set on the search before it starts
        # (`_cepstral_mean`), so the search can run as the audio arrives (`_Search`)
        search_cmn = "live" if cfg.cmn == "batch" else cfg.cmn

        def search(topn: int, mllr: str | None):
            return Decoder(
                samprate=SAMPLE_RATE,
                lm=None,
                dither=cfg.dither,
                cmn=search_cmn,
                bestpath=cfg.bestpath,
                beam=cfg.beam,
                pbeam=cfg.beam,
                wbeam=cfg.beam,
                topn=topn,
                loglevel="FATAL",  # "final result does not match the grammar": handled below
                **({"mllr": mllr} if mllr else {}),
                **dict(cfg.decoder_options),
            )

        def aligner(mllr: str | None):
            # Forced alignment for the confidence: its own decoder, with the lattice pass (the
            # segment scores need it) and the same normalisation.
            return Decoder(
                samprate=SAMPLE_RATE,
                lm=None,
                dither=cfg.dither,
                cmn=cfg.cmn,
                loglevel="FATAL",
                **({"mllr": mllr} if mllr else {}),
            )

        # The grammar search: one for speech as it is, one for denoised speech (and its second
        # decode) when their `topn` or their speaker adaptation differs: a speaker's
        # adaptation was estimated on clean speech (`mllr`) or on denoised copies of it
        # (`denoised_mllr`), each used for its own (docs/voice.md, "Speaker adaptation").
        self._decoder = search(cfg.topn, cfg.mllr)
        self._aligner = aligner(cfg.mllr)
        if cfg.denoised_topn == cfg.topn and cfg.denoised_mllr == cfg.mllr:
            self._denoised_decoder = self._decoder
        else:
            self._denoised_decoder = search(cfg.denoised_topn, cfg.denoised_mllr)
        # the second search of denoised speech runs beside the first when both start early
        self._recheck_decoder = self._denoised_decoder
        if cfg.recheck_over is not None and cfg.search_ahead_s is not None:
            self._recheck_decoder = search(cfg.denoised_topn, cfg.denoised_mllr)
        if cfg.denoised_mllr == cfg.mllr:
            self._denoised_aligner = self._aligner
        else:
            self._denoised_aligner = aligner(cfg.denoised_mllr)
        self._batch_mean = cfg.cmn == "batch"  # `_cepstral_mean` set on each search
        if self._batch_mean:
            _mean_decoder(cfg.dither)  # loaded now, not inside the first utterance's tail
        self._ahead_samples = (
            None if cfg.search_ahead_s is None else round(cfg.search_ahead_s * SAMPLE_RATE)
        )
        self._lm: object | None = None  # the general-LM decoder, made on first need
        self._lock = threading.RLock()
        self._added: dict[str, str] = {}  # words given pronunciations at run time
        self._phones: dict[str, int] = {}  # phones per word, for the alignment's features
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
            searches = list({id(d): d for d in (self._decoder, self._denoised_decoder,
                                                 self._recheck_decoder)}.values())  # fmt: skip
            aligners = list({id(d): d for d in (self._aligner, self._denoised_aligner)}.values())
            new = pronounce(sorted(grammar.words), self._decoder.lookup_word)
            for dec in [*searches, *aligners]:
                for word, phones in new.items():
                    dec.add_word(word, phones, False)
            self._added.update(new)
            if new:
                log.info("pronunciations added: %s", ", ".join(f"{w}={p}" for w, p in new.items()))
            old = f"cmd{self._searches}" if self._searches else None
            self._searches += 1
            name = f"cmd{self._searches}"
            for dec in searches:
                dec.add_jsgf_string(name, grammar.jsgf)
                dec.activate_search(name)
                if old is not None:
                    dec.remove_search(old)
            self.vocabulary, self.grammar = vocabulary, grammar
        return True

    def denoised(self, pcm: np.ndarray) -> tuple[np.ndarray, bool]:
        """The utterance with steady noise suppressed when its SNR is below
        `config.denoise_below_db`, and whether it was (judged on the whole of it; a search
        judges on its head, `_noise_of`)."""
        noise = self._noise_of(pcm)
        if noise is None:
            return pcm, False
        return suppress_noise(pcm, self.config.denoise_over, self.config.denoise_floor, noise), True

    def _noise_of(self, pcm: np.ndarray) -> np.ndarray | None:
        """The noise spectrum to subtract from an utterance whose head is `pcm`: when its SNR
        is below `config.denoise_below_db` (clean speech is left alone: subtraction would dent
        it); None when it is left as it is."""
        cfg = self.config
        if cfg.denoise_below_db is None or snr_db(pcm) >= cfg.denoise_below_db:
            return None
        return noise_spectrum(pcm)

    def _cepstral_mean(self, pcm: np.ndarray) -> str:
        return cepstral_mean(pcm, self.config.dither)

    @property
    def ahead_samples(self) -> int | None:
        """`config.search_ahead_s` in samples (None: no search ahead)."""
        return self._ahead_samples

    @property
    def added_words(self) -> dict[str, str]:
        """Words the dictionary lacked, with the phones they were given."""
        return dict(self._added)

    # -- decoding ----------------------------------------------------------------------------
    def utterance(self) -> Utterance:
        return Utterance(self)

    def transcribe(self, audio: np.ndarray, sample_rate: int = SAMPLE_RATE) -> Transcript:
        """A whole utterance (int16 mono; resampled to 16 kHz if need be). The speech is cut
        out by the endpointer first, as from a stream: long silences around it would weigh
        on the utterance's cepstral mean. Quiet is put around the clip before
        (`audio.with_quiet_around`), so one cut tight to the speech keeps its first word."""
        pcm = speech_span(with_quiet_around(resample(np.asarray(audio).reshape(-1), sample_rate)))
        utt = self.utterance()
        try:
            utt.feed(pcm)
        except BaseException:
            utt.cancel()
            raise
        return utt.finish()

    def _decode(self, chunks: list[np.ndarray]) -> Transcript:
        """Decode a whole utterance (the caller holds the recogniser): as if its search had
        started `config.search_ahead_s` before its end, so a clip is heard as its stream is."""
        if not sum(len(c) for c in chunks):  # no audio at all (pocketsphinx fails on it)
            return Transcript("", 0.0, False, self.config.min_confidence)
        raw = np.concatenate(chunks)
        cut = len(raw) - (self._ahead_samples or 0)
        cut = max(cut, (len(raw) + 1) // 2)  # a short clip: its first half at least
        ahead = _Ahead(self, raw[:cut], recheck=False)
        try:
            if cut < len(raw):
                ahead.feed(raw[cut:])
        except BaseException:
            ahead.cancel()
            raise
        return self._conclude(ahead)

    def _conclude(self, ahead: _Ahead) -> Transcript:
        """The transcript of an utterance whose searches have been fed all of it."""
        try:
            return self._concluded(ahead)
        except BaseException:
            ahead.cancel()  # no search is left running on a decoder
            raise

    def _concluded(self, ahead: _Ahead) -> Transcript:
        cfg = self.config
        speech = ahead.main.finish()
        result = self._result(ahead.main.dec, [speech], ahead.denoised)
        if not (ahead.denoised and cfg.recheck_over is not None):
            return result
        if not result.ok:
            if ahead.recheck is not None:
                ahead.recheck.cancel()
            return result
        # Decoded again with stronger subtraction: a command is heard the same, speech forced
        # into the grammar often not (docs/voice.md, "Trust"). Only what would be acted on:
        # the recheck can take trust away, never give it.
        recheck = ahead.recheck
        if recheck is None:  # not started early: now, over the same head and the rest
            assert ahead.noise is not None
            over, floor = cfg.recheck_over, cfg.recheck_floor
            recheck = _Search(self, self._recheck_decoder, ahead.head, ahead.noise, over, floor)
            ahead.recheck = recheck
            for pcm in ahead.rest:
                recheck.feed(pcm)
        recheck.finish()
        if _hypothesis(recheck.dec) != result.text:
            return replace(result, confidence=0.0, rechecked=False)
        return replace(result, rechecked=True)

    def _result(self, dec, chunks: list[np.ndarray], denoised: bool = False) -> Transcript:
        """After `dec`'s end_utt: its hypothesis, scored and checked (lock held)."""
        cfg = self.config
        text = _hypothesis(dec)
        assert self.grammar is not None
        if text and self.grammar.accepts(text):
            speech = np.concatenate(chunks)
            score, features = self._align(speech, text, denoised)
            if denoised:
                centre = cfg.denoised_score_centre
            elif cfg.mllr is not None:
                centre = cfg.adapted_score_centre
            else:
                centre = cfg.score_centre
            trust = cfg.denoised_trust
            if cfg.denoised_mllr is not None:  # adapted: its own model (same calibration)
                trust = cfg.adapted_denoised_trust
            if score is None:
                confidence = 0.0
            elif denoised and trust is not None:
                confidence = trust.confidence(features)
            else:
                confidence = 1.0 / (1.0 + math.exp(-cfg.score_slope * (score - centre)))
            kept = None if features is None else tuple(float(f) for f in features)
            return Transcript(text, confidence, True, cfg.min_confidence, score=score,
                              denoised=denoised, features=kept,
                              confirm_below=cfg.confirm_below,
                              speech=speech)  # fmt: skip
        guess = self._general_lm(chunks) if cfg.fallback_lm else text
        return Transcript(guess, 0.0, False, cfg.min_confidence)

    def _align(
        self, speech: np.ndarray, text: str, denoised: bool = False
    ) -> tuple[float | None, np.ndarray | None]:
        """`text` force-aligned to the audio: the mean acoustic log score per speech frame
        and the alignment's `agent.voice.trust.FEATURES` (None, None when it cannot be
        aligned). The FSG search's own segment scores are not used: without the lattice pass
        (`bestpath`) it gives none."""
        al = self._denoised_aligner if denoised else self._aligner
        started = False
        try:
            al.set_align_text(text)
            al.start_utt()
            started = True
            al.process_raw(speech.tobytes(), False, True)
            al.end_utt()
            segments = [
                Segment(seg.word, seg.end_frame - seg.start_frame + 1,
                        math.log(seg.ascore) if seg.ascore > 0 else _LOG_FLOOR)
                for seg in al.seg() or ()
            ]  # fmt: skip
        except RuntimeError as exc:  # a word the aligner does not know, no path found
            log.debug("could not align %r: %s", text, exc)
            if started:  # ended, ready for the next utterance (if it was not yet)
                with contextlib.suppress(RuntimeError):
                    al.end_utt()
            return None, None
        features = alignment_features(segments, self._phone_count)
        return (None, None) if features is None else (float(features[0]), features)

    def _phone_count(self, word: str) -> int:
        if word not in self._phones:
            self._phones[word] = len((self._aligner.lookup_word(word) or "").split())
        return self._phones[word]

    def _general_lm(self, chunks: list[np.ndarray]) -> str:
        """What the general language model hears (a guess to show, never acted on)."""
        if not chunks:
            return ""
        from pocketsphinx import Decoder

        if self._lm is None:
            self._lm = Decoder(
                samprate=SAMPLE_RATE, dither=self.config.dither, loglevel="FATAL",
                **({"mllr": self.config.mllr} if self.config.mllr else {}),
            )  # fmt: skip
        lm = self._lm
        lm.start_utt()  # type: ignore[attr-defined]
        lm.process_raw(np.concatenate(chunks).tobytes(), False, True)  # type: ignore[attr-defined]
        lm.end_utt()  # type: ignore[attr-defined]
        return _hypothesis(lm)
