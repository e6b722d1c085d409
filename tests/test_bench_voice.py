"""`pga bench voice --calibrate`: the trust score's centre from held-out off-topic speech; and
the benchmark's options checked."""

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
