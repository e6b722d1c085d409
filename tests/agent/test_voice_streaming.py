"""Hearing speech while it arrives: the grammar search starts once the endpointer's quiet tail
has `RecognizerConfig.search_ahead_s` left, the noise subtraction runs on a stream, and a
stream (or a push-to-talk recording heard while it is made) is heard as the whole clip is."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from agent.intents import KnownObject
from agent.voice.audio import (
    SAMPLE_RATE,
    NoiseSuppressor,
    add_noise,
    noise_spectrum,
    pad,
    suppress_noise,
)
from agent.voice.config import EndpointConfig, RecognizerConfig
from agent.voice.endpoint import Endpointer
from agent.voice.recognizer import speech_span

needs_espeak = pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="no espeak-ng")

KNOWN = [
    KnownObject(1, "Alex", "sleeping pills", ("pills I take at night",)),
    KnownObject(2, "Alex", "wallet"),
    KnownObject(3, "Sam", "phone", ("mobile",)),
]
OWNERS = ["Alex", "Sam"]


def _noisy_clip(seconds: float = 2.5, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    n = int(seconds * SAMPLE_RATE)
    t = np.arange(n)
    tone = 4000 * np.sin(t * 0.05) * ((t > n // 4) & (t < 3 * n // 4))
    return np.clip(rng.normal(0, 600, n) + tone, -32768, 32767).astype(np.int16)


# -- the pieces (fast) ----------------------------------------------------------------------
@pytest.mark.parametrize("block", [7, 161, 480, 4000])
def test_noise_subtraction_on_a_stream_is_the_same_as_on_the_whole(block: int) -> None:
    x = _noisy_clip()
    noise = noise_spectrum(x[:20000])
    assert noise is not None
    whole = suppress_noise(x, 2.5, 0.1, noise)
    s = NoiseSuppressor(noise, 2.5, 0.1)
    parts = [s.push(x[:3000])] + [s.push(x[i : i + block]) for i in range(3000, len(x), block)]
    streamed = np.concatenate(parts + [s.flush()])
    assert len(streamed) == len(x)
    assert np.array_equal(streamed, whole)
    assert not np.array_equal(whole, x)  # it did subtract something


def test_noise_subtraction_of_a_clip_shorter_than_a_frame() -> None:
    x = _noisy_clip()
    noise = noise_spectrum(x)
    assert noise is not None
    s, whole = NoiseSuppressor(noise, 1.5, 0.2), NoiseSuppressor(noise, 1.5, 0.2)
    short = np.concatenate([s.push(x[:100]), s.push(x[100:300]), s.flush()])
    at_once = np.concatenate([whole.push(x[:300]), whole.flush()])
    assert short.dtype == np.int16 and len(short) == 300 and np.array_equal(short, at_once)
    assert not np.array_equal(short, x[:300])
    assert noise_spectrum(x[:1000]) is None  # too short to tell noise from speech


def test_the_endpointer_counts_down_the_quiet_tail() -> None:
    cfg = EndpointConfig()
    ep = Endpointer(cfg)
    n = ep.frame_samples
    quiet = np.zeros(n, dtype=np.int16) + 3
    loud = (8000 * np.sin(np.arange(n) * 0.3)).astype(np.int16)
    steps = [ep.step(quiet) for _ in range(10)]
    assert all(s.ends_in is None for s in steps)  # no speech yet
    steps = [ep.step(loud) for _ in range(10)]
    hangover = round(cfg.hangover_s / cfg.frame_s) * n
    assert steps[2].started and all(s.ends_in == hangover for s in steps[2:])
    tail = [ep.step(quiet) for _ in range(5)]
    assert [s.ends_in for s in tail] == [hangover - k * n for k in range(1, 6)]
    again = ep.step(loud)  # speech goes on: the whole tail is ahead again
    assert again.ends_in == hangover and not again.ended
    tail = []
    while not (tail and tail[-1].ended):
        tail.append(ep.step(quiet))
    assert tail[-1].ends_in == 0 and [s.ends_in for s in tail[-3:]] == [2 * n, n, 0]
    assert ep.step(quiet).ends_in is None


def test_search_ahead_must_not_be_negative() -> None:
    with pytest.raises(ValueError, match="search_ahead_s"):
        RecognizerConfig(search_ahead_s=-0.1)


def test_search_ahead_must_start_inside_the_quiet_tail() -> None:
    from types import SimpleNamespace

    from agent.voice import Hearing, listen

    late = SimpleNamespace(config=RecognizerConfig(search_ahead_s=0.45))  # the whole hangover
    with pytest.raises(ValueError, match="shorter than the endpointer's hangover_s"):
        list(listen([np.zeros(480, dtype=np.int16)], late))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="hangover_s"):
        Hearing(late)  # type: ignore[arg-type]


# -- the recogniser (espeak-ng speech) -------------------------------------------------------
@pytest.fixture(scope="module")
def rec():
    from agent.voice import Recognizer

    return Recognizer(KNOWN, OWNERS)


def _said(text: str, seed: int = 0, speed: int = 150) -> np.ndarray:
    from agent.voice import synthesize

    rng = np.random.default_rng(seed)
    return pad(synthesize(text, "en-us", speed), 0.5, 1.0, level=2.0, rng=rng)


def _streamed(rec, audio: np.ndarray, info: dict | None = None):
    """Through the endpointer in 30 ms blocks, as `listen` does it: (the transcript, whether
    the search had started before the end, how often it started again); `info` gets whether
    the recheck search had started too."""
    ep = Endpointer()
    utt = None
    for i in range(0, len(audio), 480):
        for step in ep.push(audio[i : i + 480]):
            if step.started:
                utt = rec.utterance()
            if utt is not None and step.audio is not None:
                utt.feed(step.audio, ends_in=step.ends_in)
            if step.ended and utt is not None:
                early, restarts = utt.searching, utt.restarts
                if info is not None:
                    info["recheck"] = early and utt._ahead.recheck is not None
                return utt.finish(), early, restarts
    raise AssertionError("the endpointer found no end")


@needs_espeak
def test_a_stream_is_searched_before_its_end_and_heard_as_the_clip_is(rec) -> None:
    audio = _said("where are my sleeping pills")
    streamed, early, restarts = _streamed(rec, audio)
    clip = rec.transcribe(audio)
    assert early and restarts == 0
    assert streamed.ok and clip.ok
    assert streamed.text == clip.text == "where are my sleeping pills"
    assert not streamed.denoised and not clip.denoised
    assert streamed.score is not None and clip.score is not None
    assert abs(streamed.score - clip.score) < 0.2  # the same alignment, up to the dither


@needs_espeak
def test_noisy_speech_is_denoised_and_rechecked_on_the_stream_too(rec) -> None:
    rng = np.random.default_rng(3)
    audio = add_noise(_said("where are my sleeping pills", seed=3), 10.0, rng)
    info: dict = {}
    streamed, early, _ = _streamed(rec, audio, info)
    clip = rec.transcribe(audio)
    assert early and info["recheck"], "both searches under way before the end"
    assert streamed.denoised and clip.denoised
    assert streamed.text == clip.text == "where are my sleeping pills"
    assert streamed.rechecked is True and clip.rechecked is True


def _with_a_pause(first: str, then: str, seed: int) -> np.ndarray:
    """`first`, 300 ms of quiet (longer than the wait before the search, shorter than the
    tail), then `then`."""
    from agent.voice import synthesize

    rng = np.random.default_rng(seed)
    gap = rng.normal(0.0, 2.0, int(0.3 * SAMPLE_RATE))
    words = [np.trim_zeros(synthesize(w, "en-us", 150)) for w in (first, then)]
    said = np.concatenate([words[0], gap, words[1]]).astype(np.int16)
    return pad(said, 0.5, 1.0, 2.0, rng)


@needs_espeak
def test_speech_that_goes_on_in_the_tail_keeps_its_search_or_starts_it_again(rec) -> None:
    # the search started at the pause goes on over the rest: the head it had is most of it
    streamed, early, restarts = _streamed(rec, _with_a_pause("where are my sleeping", "pills", 5))
    assert early and restarts == 0
    assert streamed.in_grammar and streamed.text == "where are my sleeping pills"
    # the utterance more than doubled after the first pause: searched again on all of it
    long = _with_a_pause("where are", "my pills i take at night", 6)
    streamed, early, restarts = _streamed(rec, long)
    assert early and restarts == 1
    assert streamed.in_grammar and streamed.text == "where are my pills i take at night"


@needs_espeak
def test_without_search_ahead_everything_is_searched_after_the_end() -> None:
    from agent.voice import Recognizer

    late = Recognizer(KNOWN, OWNERS, RecognizerConfig(search_ahead_s=None))
    streamed, early, _ = _streamed(late, _said("get my sleeping pills"))
    assert not early and streamed.ok and streamed.text == "get my sleeping pills"


@needs_espeak
def test_a_recording_heard_while_it_is_made_is_heard_as_the_whole(rec) -> None:
    from agent.voice import Hearing

    audio = _said("where is sam's phone", seed=7)
    hearing = Hearing(rec)
    for i in range(0, len(audio), 1024):  # the microphone's blocks need not be frames
        hearing.feed(audio[i : i + 1024])
    heard = hearing.finish()
    assert heard.ok and heard.text == rec.transcribe(audio).text == "where is sam's phone"
    with pytest.raises(RuntimeError):
        hearing.feed(audio[:480])


@needs_espeak
def test_a_recording_begun_while_talking_is_heard_as_the_clip_is(rec) -> None:
    """The key pressed as the first word starts: no quiet before it, so the endpointer's
    floor came from that word; `finish` hears the recording again whole, with quiet put
    before it (`audio.with_quiet_around`), the transcript `transcribe` gives."""
    from agent.voice import Hearing, synthesize

    said = synthesize("bring me my phone", "en+f2", 160)
    start = int(np.nonzero(said)[0][0])
    tail = np.random.default_rng(3).normal(0.0, 2.0, int(0.6 * SAMPLE_RATE))
    recording = np.concatenate([said[start:], tail]).astype(np.int16)
    hearing = Hearing(rec)
    for i in range(0, len(recording), 480):
        hearing.feed(recording[i : i + 480])
    heard = hearing.finish()
    assert heard.text == rec.transcribe(recording).text
    assert heard.ok and heard.text == "bring me my phone"


@needs_espeak
def test_a_knock_in_a_recording_is_left_out_and_silence_is_nothing(rec) -> None:
    from agent.voice import Hearing

    audio = _said("get my sleeping pills", seed=8)
    knock = np.random.default_rng(1).normal(0.0, 2.0, int(1.5 * SAMPLE_RATE))
    knock[4000:5920] += 9000 * np.sin(np.arange(1920) * 0.9)  # 120 ms, after the speech
    recording = np.concatenate([audio, knock]).astype(np.int16)
    hearing = Hearing(rec)
    for i in range(0, len(recording), 480):
        hearing.feed(recording[i : i + 480])
    heard = hearing.finish()
    assert heard.ok and heard.text == "get my sleeping pills"
    assert heard.speech is not None and len(heard.speech) == len(speech_span(audio))  # no knock
    assert rec.transcribe(recording).text == heard.text

    quiet = Hearing(rec)
    quiet.feed(np.random.default_rng(0).normal(0, 2.0, SAMPLE_RATE).astype(np.int16))
    nothing = quiet.finish()
    assert (nothing.ok, nothing.text) == (False, "")


@pytest.mark.parametrize(("ms", "kept"), [(120, False), (150, False), (250, True), (500, True)])
def test_a_burst_is_speech_from_200_ms_on(ms: int, kept: bool) -> None:
    """`EndpointConfig.min_speech_s` (200 ms) of loud frames, the pre-roll not counted: a
    knock is dropped, a quick "no" is not."""
    from agent.voice.endpoint import segments

    x = np.random.default_rng(2).normal(0.0, 30.0, 3 * SAMPLE_RATE)
    n = ms * SAMPLE_RATE // 1000
    x[SAMPLE_RATE : SAMPLE_RATE + n] += 9000 * np.sin(np.arange(n) * 0.9)
    assert len(list(segments([x.astype(np.int16)]))) == int(kept)


@needs_espeak
def test_a_cancelled_recording_lets_the_recogniser_go(rec) -> None:
    from agent.voice import Hearing

    audio = _said("get my sleeping pills", seed=9)
    hearing = Hearing(rec)
    for i in range(0, len(audio), 480):  # until the search is under way (inside the tail)
        hearing.feed(audio[i : i + 480])
        if hearing._utt is not None and hearing._utt.searching:
            break
    assert hearing._utt is not None and hearing._utt.searching
    hearing.cancel()
    import threading

    heard: list = []  # another thread: the recogniser's lock is re-entrant for this one
    other = threading.Thread(target=lambda: heard.append(rec.transcribe(audio)))
    other.start()
    other.join(timeout=60)
    assert not other.is_alive(), "the cancelled recording still holds the recogniser"
    assert heard[0].text == "get my sleeping pills"  # and it is heard as before


@needs_espeak
def test_a_failure_while_concluding_leaves_no_search_running(rec, monkeypatch) -> None:
    rng = np.random.default_rng(3)
    audio = add_noise(_said("where are my sleeping pills", seed=3), 10.0, rng)  # two searches

    def broken(*args, **kwargs):
        raise RuntimeError("the aligner failed")

    monkeypatch.setattr(rec, "_result", broken)
    with pytest.raises(RuntimeError, match="aligner failed"):
        _streamed(rec, audio)
    monkeypatch.undo()
    streamed, early, _ = _streamed(rec, audio)  # a search left running could not start again
    assert early and streamed.denoised and streamed.text == "where are my sleeping pills"
