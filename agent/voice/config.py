"""The voice settings, with their defaults in one place (each says where it comes from)."""

from __future__ import annotations

from dataclasses import dataclass

from agent.voice.trust import TrustModel

# `pga bench voice --calibrate` prints it (features: agent.voice.trust.FEATURES)
DENOISED_TRUST = TrustModel(
    mean=(-2.4654, -4.1718, 1.008, 2.6198, 1.7604, 4.0606, 0.2541),
    scale=(0.8392, 1.983, 0.7495, 0.3233, 0.4124, 1.3211, 0.1144),
    weights=(1.5795, 0.1091, 0.0098, -0.3351, 0.6498, 0.886, 0.1835),
    bias=-0.9772,
    threshold=-0.136761,
)
# the same for denoised speech heard with a speaker's adaptation for it (`--calibrate` prints
# it after "adapted, denoised speech")
ADAPTED_DENOISED_TRUST = TrustModel(
    mean=(-2.39, -4.2483, 1.0717, 2.5709, 1.7546, 4.0696, 0.2626),
    scale=(0.8681, 2.2794, 0.8739, 0.3106, 0.4526, 1.4001, 0.1144),
    weights=(2.0995, 0.184, 0.3211, -0.456, 0.7271, 0.8205, 0.0892),
    bias=-0.6831,
    threshold=-0.038669,
)


@dataclass(frozen=True)
class RecognizerConfig:
    # A hypothesis is trusted when the grammar accepts it and its confidence reaches this.
    min_confidence: float = 0.5
    # A command that would move the arm or change the memory (fetch, teach, forget, rename,
    # correct), heard with a confidence under this, is confirmed first ("Did you say …?",
    # `DialogueManager.handle(unsure=True)`). On the held-out utterances (seeds 7 and 11)
    # 0.7 asks about 12 % of the right ones clean (27 % noisy) and catches 47 % of the wrong
    # ones clean (56 % noisy) and 8 of 10 off-topic ones acted on; 0.8 asks about 21 % / 54 %.
    confirm_below: float = 0.7
    # Confidence is a logistic of the mean acoustic log score per speech frame of the
    # hypothesis force-aligned to the utterance (pocketsphinx scores are relative to the best
    # senone of each frame, so 0 is a perfect fit). Centres from `pga bench voice
    # --calibrate`: 120 utterances of `benchmarks.voice.make_cases(..., seed=7)` and 120 of
    # off-topic phrases that are not the benchmark's (`CALIBRATION_OFF_TOPIC`, 60 spoken
    # twice; the benchmark uses seed 0), clean and at 10 dB SNR: the lowest centre at which at
    # most 5 % of the off-topic utterances are acted on, for utterances decoded as they are and
    # for denoised ones (subtraction brings every frame closer to the model, right or wrong).
    # Recalibrated after the beam change below (the old centres, -3.0 and -2.25, let 6 and 5
    # of 48 through), after `topn` 8 (-2.96 -> -3.038: trusted right 94 -> 99 of 120 clean)
    # and with 60 off-topic phrases instead of 24 (-3.038 -> -3.111: 6 of 121 acted on).
    score_centre: float = -3.111
    denoised_score_centre: float = -1.848
    # The centre for speech as it is with a speaker's adaptation loaded (`mllr`): adapted, the
    # right sentences fit better and so does off-topic speech of the same voice. Calibrated the
    # same way (`pga bench voice --calibrate`), each voice enrolled from 20 prompts
    # (`benchmarks.voice.ENROLMENT_SEED`) and its held-out utterances decoded with its
    # adaptation: of the clean ones trusted right 119 of 120, wrong 0, off-topic acted on 6 of
    # 122; without the adaptation (`score_centre`) 99, 6 and 6 of 121. Adapted speech needs
    # its own centre: in the first calibration the plain one let 18 of 120 off-topic through.
    adapted_score_centre: float = -2.8247
    score_slope: float = 3.0
    # Denoised utterances are trusted by a logistic model over the alignment's shape instead
    # of the mean score alone (agent/voice/trust.py; None: the mean score and the centre
    # above). Fitted by `pga bench voice --calibrate` on the same held-out utterances, its
    # threshold at the same 5 % of off-topic ones acted on (of those the recheck below lets
    # through): with 48 off-topic utterances, trusted right 50 -> 67 of 120 commands, trusted
    # wrong 17 -> 7 (the model alone: 68 and 14); with 120 that model let 9 through, the refit
    # 5, trusting 62 right and 8 wrong. On plain speech the same model did worse than the mean
    # score (95 -> 81 right), so plain speech keeps the mean score.
    denoised_trust: TrustModel | None = DENOISED_TRUST
    # The same for denoised speech heard with a speaker's adaptation for it (`denoised_mllr`):
    # fitted by `pga bench voice --calibrate` on the enrolled voices' noisy held-out
    # utterances, its threshold by the same 5 % rule and held to the shipped model's count of
    # misheard commands trusted (8: a profile must not make the robot act on more of them):
    # trusted right 78 of 120, wrong 8, off-topic acted on 4 of 118 (without the cap 78, 10
    # and 5; without the adaptation 62, 8 and 5 of 119). None: the mean
    # score and `denoised_score_centre`.
    adapted_denoised_trust: TrustModel | None = ADAPTED_DENOISED_TRUST
    # Each utterance is decoded whole once it has ended: cepstral mean normalisation over the
    # utterance itself ("batch"), not a running estimate carried over from earlier speech, and
    # the FSG search's Viterbi path without the lattice rescoring ("bestpath"), which on these
    # voices dropped or swapped words (docs/voice.md, "Decoding", has the measurements).
    cmn: str = "batch"
    bestpath: bool = False
    # The grammar search of an utterance starts before its end is known: once the endpointer's
    # quiet tail (`EndpointConfig.hangover_s`, 450 ms) has this long [s] left to run, and goes
    # on as the rest arrives, so most of the work is done while the person is quiet and the
    # transcript follows the end of the tail quickly (`Utterance.feed(..., ends_in=...)`).
    # The utterance's cepstral mean, SNR and noise spectrum are those of what came before that
    # last part of the tail (a clip decoded whole is treated the same, so it is heard as its
    # stream is); speech that goes on inside the tail starts the search again at its next
    # pause. None: the whole utterance is searched after its end.
    search_ahead_s: float | None = 0.3
    # Steady noise (a fan, the benchmark's white noise at 10 dB SNR) is subtracted from an
    # utterance whose SNR is below this [dB] (None: never); over-subtraction and gain floor of
    # agent.voice.audio.suppress_noise, chosen on held-out utterances (seed 7): at 10 dB SNR
    # heard right 62 % -> 88 %; on clean speech subtraction cost 8 points, hence the gate.
    denoise_below_db: float | None = 20.0
    denoise_over: float = 1.5
    denoise_floor: float = 0.2
    # A denoised hypothesis is trusted only when a second decode with this stronger
    # subtraction hears the same sentence (None: no second decode): a command is heard the
    # same, speech forced into the grammar often not. Chosen on the held-out utterances
    # (seed 7, with the trust model below refitted for it): trusted wrong 14 -> 7 of 120 noisy
    # commands, trusted right 68 -> 67; about 110 ms more decoding for noisy speech only.
    recheck_over: float | None = 2.5
    recheck_floor: float = 0.1
    slot_weight: float = 0.5  # grammar prior, see grammar.build_grammar
    fallback_lm: bool = True  # decode rejected speech with the general LM, to show what was heard
    dither: bool = True  # espeak and digital silence have exact zeros; dither keeps log(0) out
    teachable: bool = True  # teach forms also take agent.voice.names.TEACHABLE_NAMES
    # The FSG search's three pruning beams (frame, phone, word exit), all the same. The stock
    # word-exit beam (7e-29) is far tighter than the frame beam (1e-48): pocketsphinx's own
    # alignment defaults were separated from them for that reason (cmusphinx/pocketsphinx
    # PR 464: "asymmetric word vs frame beams ... could produce empty or broken word
    # segments"). On held-out utterances (seed 7, 120) one beam of 1e-60 took "heard right"
    # from 87.5 % to 88.3 % clean and 68.3 % to 71.7 % at 10 dB SNR (p90 decode 157 -> 191 ms);
    # 1e-48 and 1e-70 did no better (docs/voice.md, "Beams").
    beam: float = 1e-60
    # Gaussians per codebook the grammar search scores for each frame (pocketsphinx's stock
    # 4), for speech as it is and for denoised speech. On held-out utterances 8 took "heard
    # right" from 104 to 107 of 120 clean (seed 7) and 169 to 174 of 200 (seed 11), for about
    # 15 ms more at p90; 16 did no better. Denoised speech gained 2 of 120 and is decoded
    # twice (`recheck_over`): with 8 there the benchmark's p90 went 265 -> 307 ms (the target
    # is 300), so it keeps 4 — and the trust model calibrated for it.
    topn: int = 8
    denoised_topn: int = 4
    # extra pocketsphinx options of the grammar search (not the aligner), e.g. (("maxhmmpf",
    # -1),)
    decoder_options: tuple[tuple[str, float | int | bool | str], ...] = ()
    # A speaker's adaptation of the acoustic model (agent.voice.adapt, `pga voice enrol`;
    # None: the model as shipped): a file in pocketsphinx's MLLR format, for speech as it is;
    # `denoised_mllr` is the profile's transform for denoised speech (None: denoised speech is
    # heard with the model as shipped). docs/voice.md, "Speaker adaptation".
    mllr: str | None = None
    denoised_mllr: str | None = None

    def __post_init__(self) -> None:
        if not 0.0 <= self.min_confidence <= 1.0:
            raise ValueError(f"min_confidence must be in [0, 1], not {self.min_confidence}")
        if not 0.0 <= self.confirm_below <= 1.0:
            raise ValueError(f"confirm_below must be in [0, 1], not {self.confirm_below}")
        if self.score_slope <= 0:
            raise ValueError("score_slope must be positive")
        if self.topn < 1 or self.denoised_topn < 1:
            raise ValueError("topn and denoised_topn must be at least 1")
        if not 0.0 < self.beam < 1.0:
            raise ValueError(f"beam must be in (0, 1), not {self.beam}")
        if self.search_ahead_s is not None and self.search_ahead_s < 0:
            raise ValueError(f"search_ahead_s must not be negative, not {self.search_ahead_s}")
        if self.cmn not in ("batch", "live", "none"):
            raise ValueError(f"cmn must be batch, live or none, not {self.cmn!r}")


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
