"""How far to trust a hypothesis, from its forced alignment to the audio.

The plain trust score is the mean acoustic log score per speech frame (`Recognizer`). In
noise that has been subtracted (`RecognizerConfig.denoise_below_db`) every frame fits the
model better, right or wrong, and the mean alone tells commands from off-topic speech
poorly; there the alignment's shape says more: a sentence forced onto speech that is not it
has a word that fits badly, words stretched or squeezed far from their phones' length, and
silence where speech was. `TrustModel` is a logistic model over those features
(`alignment_features`), fitted on held-out utterances by `pga bench voice --calibrate`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

NON_WORDS = ("<s>", "</s>", "<sil>", "[")  # segment words that are not speech
FEATURES = (
    "mean score per frame",
    "worst word's score per frame",
    "spread of the words' scores per frame",
    "log frames per phone, longest word",
    "log frames per phone, shortest word",
    "words",
    "share of silence",
)


@dataclass(frozen=True)
class Segment:
    word: str  # as the aligner names it, alternates included ("the(2)")
    frames: int
    log_score: float  # acoustic log score of the segment


def alignment_features(
    segments: Sequence[Segment], phones: Callable[[str], int]
) -> np.ndarray | None:
    """The `FEATURES` of one alignment (None when it has no speech segment). `phones(word)`:
    how many phones the dictionary gives the word."""
    speech = [s for s in segments if not s.word.startswith(NON_WORDS)]
    if not speech:
        return None
    frames = np.array([max(1, s.frames) for s in speech], dtype=float)
    per_frame = np.array([s.log_score for s in speech]) / frames
    n_phones = np.array([max(1, phones(s.word.split("(")[0])) for s in speech], dtype=float)
    per_phone = frames / n_phones
    silence = sum(max(1, s.frames) for s in segments if s.word.startswith(NON_WORDS))
    return np.array(
        [
            float(sum(s.log_score for s in speech) / frames.sum()),
            float(per_frame.min()),
            float(per_frame.std()),
            math.log(float(per_phone.max())),
            math.log(float(per_phone.min())),
            float(len(speech)),
            silence / (silence + frames.sum()),
        ]
    )


@dataclass(frozen=True)
class TrustModel:
    """A logistic model over standardised `FEATURES`; `threshold` on its score is where the
    confidence is 0.5 (the recogniser's `min_confidence`)."""

    mean: tuple[float, ...]
    scale: tuple[float, ...]
    weights: tuple[float, ...]
    bias: float
    threshold: float

    def __post_init__(self) -> None:
        n = len(FEATURES)
        if not len(self.mean) == len(self.scale) == len(self.weights) == n:
            raise ValueError(f"a trust model needs {n} means, scales and weights")
        if min(self.scale) <= 0:
            raise ValueError("scales must be positive")

    def score(self, features: np.ndarray) -> float:
        z = (np.asarray(features, dtype=float) - self.mean) / np.asarray(self.scale)
        return float(z @ np.asarray(self.weights) + self.bias)

    def confidence(self, features: np.ndarray | None) -> float:
        if features is None:
            return 0.0
        return 1.0 / (1.0 + math.exp(-(self.score(features) - self.threshold)))


def fit(
    features: np.ndarray, right: np.ndarray, l2: float = 1e-2, steps: int = 3000, lr: float = 0.1
) -> TrustModel:
    """Logistic regression of `right` (the hypothesis was the command spoken) on `features`
    (one row per utterance), by gradient descent from zero: deterministic. The threshold is
    left at 0; `with_threshold` sets it."""
    x = np.asarray(features, dtype=float)
    y = np.asarray(right, dtype=float)
    mean, scale = x.mean(axis=0), x.std(axis=0) + 1e-9
    z = (x - mean) / scale
    w, b = np.zeros(z.shape[1]), 0.0
    for _ in range(steps):
        p = 1.0 / (1.0 + np.exp(-(z @ w + b)))
        g = p - y
        w -= lr * (z.T @ g / len(y) + l2 * w)
        b -= lr * float(g.mean())
    return TrustModel(
        tuple(map(float, mean)), tuple(map(float, scale)), tuple(map(float, w)), float(b), 0.0
    )
