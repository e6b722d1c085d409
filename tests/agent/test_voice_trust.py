"""The trust model over a hypothesis's forced alignment (agent/voice/trust.py)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from agent.voice.config import DENOISED_TRUST
from agent.voice.trust import FEATURES, Segment, TrustModel, alignment_features, fit

PHONES = {"get": 3, "my": 2, "wallet": 5, "the": 2}


def test_features_of_an_alignment() -> None:
    segs = [
        Segment("<sil>", 10, -1.0),
        Segment("get", 12, -24.0),  # -2 per frame
        Segment("my", 8, -8.0),  # -1 per frame
        Segment("the(2)", 4, -20.0),  # an alternate pronunciation: -5 per frame, the worst
        Segment("</s>", 6, -1.0),
    ]
    f = alignment_features(segs, PHONES.__getitem__)
    assert f is not None and len(f) == len(FEATURES)
    assert f[0] == pytest.approx(-52.0 / 24)  # the mean over speech frames only
    assert f[1] == pytest.approx(-5.0)
    assert f[3] == pytest.approx(math.log(4.0))  # "get": 12 frames over 3 phones
    assert f[4] == pytest.approx(math.log(2.0))  # "the(2)" is "the": 4 frames over 2 phones
    assert f[5] == 3
    assert f[6] == pytest.approx(16 / 40)


def test_an_alignment_without_speech_has_no_features() -> None:
    assert alignment_features([Segment("<sil>", 30, -2.0)], PHONES.__getitem__) is None
    assert DENOISED_TRUST.confidence(None) == 0.0


def test_a_fitted_model_trusts_what_looks_like_the_right_ones() -> None:
    rng = np.random.default_rng(0)
    right = rng.normal(0.0, 1.0, (60, len(FEATURES)))
    right[:, 0] += 2.0  # the right hypotheses fit better
    wrong = rng.normal(0.0, 1.0, (60, len(FEATURES)))
    model = fit(np.vstack([right, wrong]), np.r_[np.ones(60), np.zeros(60)])
    assert model.weights[0] > 0.5 and max(abs(w) for w in model.weights[1:]) < model.weights[0]
    good, bad = np.eye(len(FEATURES))[0] * 3.0, np.eye(len(FEATURES))[0] * -1.0
    assert model.confidence(good) > 0.5 > model.confidence(bad)
    stricter = replace(model, threshold=model.score(good) + 1.0)
    assert stricter.confidence(good) < 0.5  # the threshold is where confidence is one half


def test_a_malformed_model_is_refused() -> None:
    with pytest.raises(ValueError, match="means, scales and weights"):
        TrustModel((0.0,), (1.0,), (1.0,), 0.0, 0.0)
    n = len(FEATURES)
    with pytest.raises(ValueError, match="positive"):
        TrustModel((0.0,) * n, (0.0,) * n, (1.0,) * n, 0.0, 0.0)
