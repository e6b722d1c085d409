"""Where speech starts and ends in a stream of audio (energy against a tracked noise floor).

A frame whose energy is `start_db` above the noise floor may start speech (`start_frames` in
a row do); speech goes on while frames stay `stay_db` above it, and ends after `hangover_s` of
quiet. The quiet tail is part of the utterance, so the decoder always gets the end of the last
word, and `preroll_s` of audio before the start is kept for the first one. The floor follows
the quietest frames at once and rises only slowly, so steady noise (a fan, the 10 dB SNR of the
benchmark) raises it and speech still stands out.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import numpy as np

from agent.voice.audio import SAMPLE_RATE
from agent.voice.config import EndpointConfig


@dataclass(frozen=True)
class Step:
    """What one frame did: audio to pass on (pre-roll and frame), and start/end flags."""

    audio: np.ndarray | None  # samples belonging to the current utterance, if any
    started: bool = False
    ended: bool = False
    dropped: bool = False  # ended, but too short to be speech: discard the utterance
    # in speech: samples still to come before the utterance ends if all of them are quiet (the
    # rest of the hangover; 0 on the frame that ends it), so a recogniser can start on it
    # early; None outside speech
    ends_in: int | None = None


class Endpointer:
    """Feed frames (`frame_samples` each) with `step`, or any chunks with `push`."""

    def __init__(self, config: EndpointConfig | None = None, rate: int = SAMPLE_RATE) -> None:
        self.config = cfg = config or EndpointConfig()
        self.rate = rate
        self.frame_samples = round(cfg.frame_s * rate)
        self._rise = cfg.floor_rise_db_per_s * cfg.frame_s
        self._hangover = max(1, round(cfg.hangover_s / cfg.frame_s))
        self._min_frames = max(1, round(cfg.min_speech_s / cfg.frame_s))
        self._max_frames = max(1, round(cfg.max_speech_s / cfg.frame_s))
        preroll = max(cfg.start_frames, round(cfg.preroll_s / cfg.frame_s))
        self._recent: deque[np.ndarray] = deque(maxlen=preroll)
        self._floor: float | None = None
        self._loud_run = 0
        self._quiet_run = 0
        self._speech_frames = 0
        self._preroll_frames = 0
        self._in_speech = False
        self._pending = np.zeros(0, dtype=np.int16)

    @property
    def in_speech(self) -> bool:
        return self._in_speech

    @property
    def floor_db(self) -> float | None:
        return self._floor

    def _level_db(self, frame: np.ndarray) -> float:
        x = frame.astype(np.float64)
        power = float(np.mean(x * x)) if x.size else 0.0
        return 10 * math.log10(power / 32768.0**2) if power > 0 else self.config.min_floor_db

    def step(self, frame: np.ndarray) -> Step:
        cfg = self.config
        level = max(self._level_db(frame), cfg.min_floor_db)
        floor = level if self._floor is None else min(self._floor + self._rise, level)
        floor = max(floor, cfg.min_floor_db)
        if not self._in_speech:
            self._floor = floor
            self._recent.append(frame)
            self._loud_run = self._loud_run + 1 if level >= floor + cfg.start_db else 0
            if self._loud_run >= cfg.start_frames:
                self._in_speech = True
                self._quiet_run = 0
                self._speech_frames = len(self._recent)
                self._preroll_frames = len(self._recent) - cfg.start_frames  # before the loud
                audio = np.concatenate(list(self._recent))
                self._recent.clear()
                return Step(audio, started=True, ends_in=self._ends_in())
            return Step(None)
        # in speech: the floor is not updated from speech frames
        self._speech_frames += 1
        self._quiet_run = (
            0 if level >= (self._floor or floor) + cfg.stay_db else self._quiet_run + 1
        )
        if self._quiet_run >= self._hangover or self._speech_frames >= self._max_frames:
            self._in_speech = False
            self._loud_run = 0
            # the pre-roll is not speech: a knock with its pre-roll and tail is still short
            short = self._speech_frames - self._preroll_frames - self._quiet_run < self._min_frames
            return Step(frame, ended=True, dropped=short, ends_in=0)
        return Step(frame, ends_in=self._ends_in())

    def _ends_in(self) -> int:
        frames = min(self._hangover - self._quiet_run, self._max_frames - self._speech_frames)
        return frames * self.frame_samples

    def push(self, chunk: np.ndarray) -> Iterator[Step]:
        """Any number of samples; yields one Step per whole frame."""
        data = np.concatenate([self._pending, np.asarray(chunk, dtype=np.int16).reshape(-1)])
        n = self.frame_samples
        whole = len(data) // n * n
        for i in range(0, whole, n):
            yield self.step(data[i : i + n])
        self._pending = data[whole:]


def segments(chunks: Iterable[np.ndarray], config: EndpointConfig | None = None) -> Iterator[
    np.ndarray
]:  # fmt: skip
    """The utterances in a stream, each with its pre-roll and tail (no recogniser)."""
    ep = Endpointer(config)
    current: list[np.ndarray] | None = None
    for chunk in chunks:
        for s in ep.push(chunk):
            if s.started:
                current = []
            if current is not None and s.audio is not None:
                current.append(s.audio)
            if s.ended and current is not None:
                if not s.dropped:
                    yield np.concatenate(current)
                current = None
    if current:
        yield np.concatenate(current)
