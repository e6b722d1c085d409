"""`pga bench voice --calibrate`: the trust score's centre from held-out off-topic speech; the
real-time clock its latency is measured with; and the benchmark's options checked."""

from __future__ import annotations

import math

import pytest

from benchmarks.voice import CALIBRATION_OFF_TOPIC, OUT_OF_GRAMMAR, centre_for


def test_the_centre_lets_at_most_the_share_of_off_topic_speech_through() -> None:
    scores = [-1.0, -2.0, -2.5, -3.0] + [-4.0] * 16  # 20 off-topic utterances: 1 may pass
    centre = centre_for(scores, share=0.05)
    assert sum(s >= centre for s in scores) == 1
    assert centre == pytest.approx(-2.0, abs=1e-5), "the lowest such centre"
    assert sum(s >= centre_for(scores, share=0.0) for s in scores) == 0


def test_unscored_off_topic_speech_counts_but_never_passes() -> None:
    # 10 utterances, 8 never scored (the grammar found no sentence in them): k = 0.
    scores = [-2.0, -3.0] + [-math.inf] * 8
    assert centre_for(scores, share=0.05) == pytest.approx(-2.0, abs=1e-5)
    assert centre_for([-math.inf] * 4, share=0.5) == -math.inf


def test_calibration_phrases_are_not_the_benchmarks() -> None:
    assert not set(CALIBRATION_OFF_TOPIC) & set(OUT_OF_GRAMMAR)


def test_use_commands_must_be_at_least_one(capsys) -> None:
    from benchmarks.voice import main

    with pytest.raises(SystemExit) as refused:
        main(["--use-commands", "0"])
    assert refused.value.code == 2
    assert "--use-commands must be at least 1" in capsys.readouterr().err


def test_latency_counts_work_done_while_audio_arrives_only_where_it_falls_behind() -> None:
    from benchmarks.voice import RealTime

    now = [0.0]
    chunks = list(range(6))  # one every 0.1 s
    work = {2: 0.25, 5: 0.05}  # [s] the listener's work on these chunks
    clock = RealTime(chunks, 0.1, clock=lambda: now[0])
    lags = []
    for c in clock:
        now[0] += work.get(c, 0.0)
        if c == 5:  # the transcript comes out of the last chunk's work
            lags.append(clock.lag())
    # chunk 2 arrives at 0.3 and keeps the listener busy until 0.55; chunks 3 and 4 (0.4,
    # 0.5) wait for it; chunk 5 arrives at 0.6, after it was done: only its own 0.05 counts
    assert lags == [pytest.approx(0.05)]
    now[0], clock = 0.0, RealTime(chunks, 0.1, clock=lambda: now[0])
    for c in clock:
        now[0] += {2: 0.45, 5: 0.05}.get(c, 0.0)  # busy until 0.75: chunk 5 waits 0.15
        if c == 5:
            lags.append(clock.lag())
    assert lags[1] == pytest.approx(0.2)


@pytest.mark.skipif(__import__("shutil").which("espeak-ng") is None, reason="no espeak-ng")
def test_push_to_talk_is_timed_from_the_key_press() -> None:
    import numpy as np

    from agent.intents import KnownObject
    from agent.voice import Recognizer, synthesize
    from benchmarks.voice import push_to_talk

    rec = Recognizer([KnownObject(1, "Alex", "sleeping pills")], ["Alex"])
    audio = synthesize("where are my sleeping pills", "en-us", 150)
    heard, lag = push_to_talk(audio, rec, 0.0, np.random.default_rng(0))
    assert heard.ok and heard.text == "where are my sleeping pills"
    assert 0.0 < lag < 5.0  # [s] the work after the key, plus any that had fallen behind
