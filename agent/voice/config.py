"""The voice settings, with their defaults in one place (each says where it comes from)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class RecognizerConfig:
    # A hypothesis is trusted when the grammar accepts it and its confidence reaches this.
    min_confidence: float = 0.5
    # Confidence is a logistic of the mean acoustic log score per speech frame (pocketsphinx
    # scores are relative to the best senone of each frame, so 0 is a perfect fit). Centre and
    # slope calibrated on `pga bench voice`: commands heard right score -2.5 ... -5.5, speech
    # outside the grammar forced onto a command -5 ... -7.
    score_centre: float = -5.6
    score_slope: float = 3.0
    slot_weight: float = 0.5  # grammar prior, see grammar.build_grammar
    fallback_lm: bool = True  # decode rejected speech with the general LM, to show what was heard
    dither: bool = True  # espeak and digital silence have exact zeros; dither keeps log(0) out
    teachable: bool = True  # teach forms also take agent.voice.names.TEACHABLE_NAMES
    # extra pocketsphinx Decoder options, e.g. (("beam", 1e-60),)
    decoder_options: tuple[tuple[str, float | int | bool | str], ...] = ()

    def __post_init__(self) -> None:
        if not 0.0 <= self.min_confidence <= 1.0:
            raise ValueError(f"min_confidence must be in [0, 1], not {self.min_confidence}")
        if self.score_slope <= 0:
            raise ValueError("score_slope must be positive")


@dataclass(frozen=True)
class EndpointConfig:
    frame_s: float = 0.03  # [s] 480 samples at 16 kHz, the pocketsphinx Endpointer's frame
    start_db: float = 8.0  # [dB] above the noise floor: a frame that may start speech
    stay_db: float = 4.0  # [dB] above the floor: a frame that keeps speech going
    start_frames: int = 3  # loud frames in a row that start an utterance (90 ms)
    # [s] quiet after speech before the utterance ends; the quiet audio is fed to the decoder
    # as the tail (stack notes: the pocketsphinx Endpointer cut "get my wallet" to "get my"
    # until about 360 ms of post-roll was fed).
    hangover_s: float = 0.45
    preroll_s: float = 0.3  # [s] audio before the start, so the first consonant is kept
    min_speech_s: float = 0.2  # [s] shorter bursts (a click, a cough) are dropped
    max_speech_s: float = 15.0  # [s] an utterance is cut here
    floor_rise_db_per_s: float = 1.0  # the noise floor follows drops at once, rises slowly
    min_floor_db: float = -75.0  # [dBFS] the floor never goes below (digital silence)

    def __post_init__(self) -> None:
        if self.stay_db > self.start_db:
            raise ValueError("stay_db must not exceed start_db")
        if self.frame_s <= 0 or self.hangover_s < 0 or self.preroll_s < 0:
            raise ValueError("frame_s must be positive, hangover_s and preroll_s not negative")
