"""`pga bench voice`: spoken commands -> the right intent and object, and how fast.

Utterances are generated from the command forms of `agent.voice.grammar` over the personal
objects of the demo and kim households (names and paraphrases, "my" / "Sam's" / "the"), plus
three objects whose names the pronunciation dictionary lacks ("djokovic", "ottolenghi",
"nivea"), spoken by espeak-ng in several voices and speeds. Each is decoded twice as a stream
(30 ms chunks through the endpointer, silence or noise around it): clean, and with white noise
at 10 dB SNR over the whole stream.

A command counts as right when the transcript is `ok` and the intent parser gives the same
intent kind, question, object and owner for it as for the text that was spoken. A transcript
that is not `ok` makes the agent ask again: a miss, but not a wrong action (counted apart).
A trusted action (fetch, teach, forget, rename, correct) under `RecognizerConfig.confirm_below`
is asked about first ("Did you say …?"): counted as right or wrong as above, and apart as
*confirmed first*; *wrong act unconfirmed* is what is wrong, heard as such an action and done
without asking (the arm moved or the memory changed wrongly).
Latency: in real time (`RealTime`: chunks arrive every 30 ms and wait while the listener is
busy), from the end of the endpointer's tail to the final hypothesis; the grammar search starts
before it (`RecognizerConfig.search_ahead_s`), and what is left after the last chunk alone is
`finish_ms_p90`. The `ptt_` metrics say the same utterances into push-to-talk
(`push_to_talk`: `agent.voice.Hearing` as the chat uses it, the key pressed `PTT_AFTER_S`
after the clip), timed from the key press.
Speech outside the grammar ("play some music") is decoded too: the share rejected is reported.

Then the same again with each voice enrolled (`enrol_voices`, as `pga voice enrol` does it) and
heard with its voice profile: the `*_enrolled` metrics (`--no-enrol` skips them). And with a
profile each voice never enrolled for but grew from use (`learn_voices`: `USE_COMMANDS`
commands of another seed, every other one at 10 dB SNR, each heard with the profile as it was
then and learned from as `agent.voice.usage` does after a command): the `*_from_use` metrics
(`--no-use` skips them).
"""

from __future__ import annotations

import argparse
import math
import statistics
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from benchmarks import results
from benchmarks.cli import command_line
from benchmarks.common import progress

VOICES = ("en-us", "en", "en+m3", "en+f2", "en-us+f3")  # espeak-ng voices and variants
SPEEDS = (130, 185)  # [words/min] uniform range
SNR_DB = 10.0
HOUSEHOLDS = ("demo", "kim")
SPEAKER = "Alex"
# objects whose names are missing from cmudict-en-us: their pronunciations come from espeak-ng
NOT_IN_DICTIONARY = (
    ("Alex", "djokovic tennis ball", ("signed tennis ball",)),
    ("Sam", "ottolenghi cookbook", ("recipe book",)),
    ("Kim", "nivea hand cream", ()),
)
INTENT_SHARE = {"teach": 0.25, "inspect": 0.3, "fetch": 0.3, "other": 0.15}
OTHER_KINDS = ("stop", "cancel", "yes", "no", "help", "list", "correct", "identify", "forget")
OUT_OF_GRAMMAR = (
    "play some music please", "what's the weather like today", "turn on the lights",
    "call my mother", "how old are you", "set an alarm for seven", "tell me a joke",
    "open the window", "i am hungry", "what time is it",
)  # fmt: skip
PAD_BEFORE_S, PAD_AFTER_S = 0.5, 1.0
# `--calibrate`: the trust score's centres (agent/voice/config.py) come from utterances that
# are not the benchmark's: commands of seed 7 and these off-topic phrases, twice each.
CALIBRATION_SEED, CALIBRATION_UTTERANCES = 7, 120
CALIBRATION_OFF_TOPIC = (
    "play some jazz", "what's for dinner tonight", "switch off the radio", "read me the news",
    "how are you doing", "remind me to call bob", "the cat is sleeping", "is it going to rain",
    "order more milk", "turn the music down", "where did i park the car", "good morning robot",
    "the kids are at school", "can you hear me", "i need a coffee", "close the curtains",
    "that was a long day", "what is on television", "water the plants", "thank you so much",
    "lock the front door", "my back hurts today", "the bus is late again", "goodnight",
    # added in the tenth session: 24 phrases made the 5 % tail the third-highest of 48 scores
    "put the kettle on", "did you feed the dog", "the game starts at eight",
    "let's go for a walk", "it's really cold in here", "who left the door open",
    "we need to buy bread", "the baby is finally asleep", "what are we doing this weekend",
    "grandma is coming on sunday", "i love this song", "can we eat at seven",
    "the washing machine is done", "hurry up we are late", "i'm going to bed now",
    "that movie was great", "pass the salt please", "the garden looks lovely",
    "have you seen the news", "my head hurts a little", "let me think about it",
    "see you tomorrow", "how was school today", "the heating is broken",
    "i'll be back in ten minutes", "did anyone call", "we should paint the kitchen",
    "the neighbours are noisy", "it smells like rain", "happy birthday",
    "turn left at the corner", "the train was delayed", "put on your shoes",
    "dinner is ready", "i don't feel like cooking", "what a beautiful morning",
)  # fmt: skip
MAX_OFF_TOPIC_ACTED = 0.05  # the centre: the lowest at which at most this share is acted on
# Enrolled: each voice reads `agent.voice.adapt.enrolment_prompts` (its own prompt seed, not a
# benchmark or calibration seed) once, clean, at a random speed, and its utterances are then
# decoded with its adaptation (`RecognizerConfig.mllr`) — `pga voice enrol` for that person.
ENROLMENT_SEED = 3
# From use: each voice gives this many commands of its own (seed `USE_SEED`, not a benchmark,
# calibration or enrolment seed), alternately clean and at `SNR_DB`, before it is measured.
USE_COMMANDS, USE_SEED = 30, 21


class _FlatEncoder:
    """The parser's semantic fallback is never needed on grammar sentences; this keeps the
    sentence encoder (torch) out of the benchmark."""

    def embed(self, texts: Sequence[str]) -> np.ndarray:
        out = np.zeros((len(texts), 8), dtype=np.float32)
        out[:, 0] = 1.0
        return out


@dataclass(frozen=True)
class Case:
    text: str
    kind: str
    voice: str
    speed: int


def vocabulary() -> tuple[list[Any], list[str]]:
    from agent.intents import KnownObject
    from world.household import load_household

    objects: list[Any] = []
    owners: list[str] = []
    for name in HOUSEHOLDS:
        h = load_household(name)
        owners += [o.name for o in h.owners]
        for p in h.personal_objects:
            objects.append(KnownObject(len(objects) + 1, p.owner, p.name, p.paraphrases))
    for owner, name, paraphrases in NOT_IN_DICTIONARY:
        objects.append(KnownObject(len(objects) + 1, owner, name, paraphrases))
    return objects, sorted(set(owners))


def make_cases(n: int, objects: list[Any], owners: list[str], seed: int) -> list[Case]:
    from agent.voice.grammar import COMMAND_FORMS, phrase_of

    rng = np.random.default_rng(seed)
    kinds = list(INTENT_SHARE)
    probs = np.array(list(INTENT_SHARE.values()))
    cases = []
    for i in range(n):
        kind = str(rng.choice(kinds, p=probs / probs.sum()))
        if kind == "other":
            kind = str(rng.choice(OTHER_KINDS))
        forms = [f for f in COMMAND_FORMS[kind] if not f.startswith("rename")]
        form = str(rng.choice(forms))
        obj = objects[int(rng.integers(len(objects)))]
        texts = obj.texts()
        phrase = phrase_of(texts[0] if rng.random() < 0.7 or len(texts) == 1 else rng.choice(texts))
        if obj.owner == SPEAKER or rng.random() < 0.3:
            det = "my" if obj.owner == SPEAKER else "the"
        else:
            det = f"{obj.owner.lower()}'s"
        others = [o for o in owners if o != SPEAKER]
        text = (
            form.replace("{obj}", f"{det} {phrase}")
            .replace("{new}", f"{det} {phrase}")
            .replace("{owner}", str(rng.choice(others)).lower())
            .replace("{mine}", "mine")
        )
        voice = VOICES[i % len(VOICES)]
        cases.append(Case(text, kind, voice, int(rng.integers(SPEEDS[0], SPEEDS[1] + 1))))
    return cases


def intent_key(text: str, objects: list[Any], owners: list[str]) -> tuple:
    from agent.intents import parse

    it = parse(text, SPEAKER, objects, owners, encoder=_FlatEncoder())
    obj = it.match.object_id if it.match is not None else it.object_phrase
    return (str(it.kind), str(it.question or ""), obj, it.owner)


def snr_noise_std(audio: np.ndarray) -> float:
    """The white noise's standard deviation that puts `audio` at `SNR_DB`."""
    from agent.voice.audio import speech_power

    return float(np.sqrt(speech_power(audio) / 10 ** (SNR_DB / 10)))


def recorded(audio: np.ndarray, noise_std: float, rng: np.random.Generator) -> np.ndarray:
    """`audio` as the benchmark's microphone gives it: quiet before and after, and white
    noise of `noise_std` over all of it (0: the least a real microphone has)."""
    from agent.voice.audio import pad

    x = pad(audio, PAD_BEFORE_S, PAD_AFTER_S)
    if noise_std:
        noisy = x.astype(np.float64) + rng.normal(0.0, noise_std, x.size)
        return np.clip(np.round(noisy), -32768, 32767).astype(np.int16)
    # espeak's pauses are exact zeros
    x = np.clip(x.astype(np.float64) + rng.normal(0.0, 2.0, x.size), -32768, 32767)
    return x.astype(np.int16)


class RealTime:
    """Chunks as a microphone gives them, one every `frame_s`, for a listener that works on
    them one at a time: each chunk waits until the listener is done with the ones before it.
    Times the listener's work on each, so `lag()` — called when it hands over a transcript —
    says how long after the last chunk's audio arrived that transcript would have been ready
    (work done while the audio was still coming counts only where it fell behind)."""

    def __init__(self, chunks: Sequence[np.ndarray], frame_s: float,
                 clock: Any = time.perf_counter) -> None:  # fmt: skip
        self._chunks, self._frame_s, self._clock = chunks, frame_s, clock
        self._free = 0.0  # [s] when the listener would be done with the chunks so far
        self._arrived = self._start = self._t0 = 0.0

    def __iter__(self):
        for i, chunk in enumerate(self._chunks):
            self._arrived = (i + 1) * self._frame_s
            self._start = max(self._free, self._arrived)
            self._t0 = self._clock()
            yield chunk
            self._free = self._start + self._clock() - self._t0

    def lag(self) -> float:
        return self._start + self._clock() - self._t0 - self._arrived


def stream(audio: np.ndarray, rec: Any, noise_std: float, rng: np.random.Generator,
           lags: list[float] | None = None) -> list:  # fmt: skip
    """The transcripts of `audio` as the benchmark's microphone gives it, streamed through
    the endpointer in 30 ms chunks; each one's real-time latency (`RealTime.lag`) appended
    to `lags` if given."""
    from agent.voice import listen

    x = recorded(audio, noise_std, rng)
    clock = RealTime([x[i : i + 480] for i in range(0, len(x), 480)], 480 / 16000)
    heard = []
    for t in listen(clock, rec):
        if lags is not None:
            lags.append(clock.lag())
        heard.append(t)
    return heard


PTT_AFTER_S = 0.25  # [s] push-to-talk: the key is pressed this long after espeak's clip ends


def push_to_talk(audio: np.ndarray, rec: Any, noise_std: float, rng: np.random.Generator
                 ) -> tuple[Any, float]:  # fmt: skip
    """`audio` said into push-to-talk as the chat hears it (`agent.voice.Hearing`, fed the
    microphone's blocks as they come), the key pressed `PTT_AFTER_S` after the clip ends:
    the transcript, and its real-time latency from the key press (`RealTime`)."""
    from agent.voice import Hearing

    x = recorded(audio, noise_std, rng)[: round((PAD_BEFORE_S + PTT_AFTER_S) * 16000) + len(audio)]
    clock = RealTime([x[i : i + 480] for i in range(0, len(x), 480)], 480 / 16000)
    hearing = Hearing(rec)
    try:
        for block in clock:
            hearing.feed(block)
    except BaseException:
        hearing.cancel()
        raise
    transcript = hearing.finish()  # the key: right after the last block
    return transcript, clock.lag()


def _push_to_talk_metrics(cases: Sequence[Case], rec: Any, seed: int, objects: list[Any],
                          owners: list[str]) -> dict[str, float]:  # fmt: skip
    """The same utterances said into push-to-talk (`push_to_talk`), noise of their own."""
    from agent.voice import synthesize

    rng = np.random.default_rng(seed + 2)
    lags: list[float] = []
    right = {"clean": 0, "noisy": 0}
    for i, case in enumerate(cases):
        progress(i + 1, len(cases), "push-to-talk")
        audio = synthesize(case.text, case.voice, case.speed)
        want = intent_key(case.text, objects, owners)
        for cond in right:
            std = snr_noise_std(audio) if cond == "noisy" else 0.0
            t, lag = push_to_talk(audio, rec, std, rng)
            lags.append(1000 * lag)
            right[cond] += t.ok and intent_key(t.text, objects, owners) == want
    return {
        "ptt_command_accuracy_clean": round(right["clean"] / len(cases), 4),
        "ptt_command_accuracy_noisy": round(right["noisy"] / len(cases), 4),
        "ptt_latency_ms_median": round(statistics.median(lags), 2),
        "ptt_latency_ms_p90": round(float(np.percentile(lags, 90)), 2),
        "ptt_latency_ms_max": round(max(lags), 2),
    }


def enrol_voices(
    objects: list[Any], owners: list[str], folder: str
) -> dict[str, tuple[str, str | None]]:
    """Each of `VOICES` enrolled as `pga voice enrol` would: {voice: (its MLLR file, the one
    for denoised speech)}, written in `folder`."""
    from pathlib import Path

    from agent.voice import synthesize
    from agent.voice.adapt import adapt, recogniser_check

    out: dict[str, tuple[str, str | None]] = {}
    rng = np.random.default_rng(ENROLMENT_SEED)
    check = recogniser_check(objects, owners)  # as `pga voice enrol` checks each recording
    for i, voice in enumerate(VOICES):
        recordings = []
        for text in enrolment_prompts_for(objects, owners, ENROLMENT_SEED + i):
            speed = int(rng.integers(SPEEDS[0], SPEEDS[1] + 1))
            recordings.append((text, recorded(synthesize(text, voice, speed), 0.0, rng)))
        adaptation = adapt(recordings, seed=ENROLMENT_SEED + i, heard=check)
        path = Path(folder) / f"{voice.replace('+', '_')}.mllr"
        path.write_text(adaptation.mllr)
        denoised = None
        if adaptation.denoised_mllr is not None:
            denoised = path.with_suffix(".denoised.mllr")
            denoised.write_text(adaptation.denoised_mllr)
        out[voice] = (str(path), None if denoised is None else str(denoised))
        s = adaptation.summary()
        print(f"  enrolled {voice}: {s['recordings']} recordings, fit {s['fit_before']} -> "
              f"{s['fit_after']}, not used: {adaptation.skipped_why}")  # fmt: skip
    return out


def learn_voices(
    objects: list[Any],
    owners: list[str],
    folder: str,
    rng: np.random.Generator,
    commands: int = USE_COMMANDS,
) -> tuple[
    dict[str, tuple[str | None, str | None]], dict[str, int], dict[str, int], dict[str, set[str]]
]:
    """Each of `VOICES` as a person who never enrolled, after `commands` commands: each
    heard (a stream, as in `_decode_rows`) with the profile the memory holds for them then,
    and learned from with `agent.voice.usage.learn_from`, as `pga chat --voice` does after a
    push-to-talk command. The profile learns from what was heard, not from what was said; what
    was said is used only as the person would use it, to answer "Did you say …?" about an
    action heard unsurely (yes when it is right: then it is learned from, as the chat does).
    Unlike the chat, an identifying command heard from a voice ("this is Kim") is learned from
    too: there is no dialogue here whose speaker it would change (4 of the 150 commands said).
    ({voice: (its MLLR file, the one for denoised speech; None: none made)}, {voice: commands
    learned from}, {voice: of those, confirmed with yes}, {voice: the sentences it said});
    the memory is made in `folder`."""
    from dataclasses import replace
    from pathlib import Path

    from agent.dialogue import CONFIRM_HEARD
    from agent.voice import Recognizer, RecognizerConfig, synthesize
    from agent.voice.usage import learn_from
    from memory import Memory

    cfg = RecognizerConfig(fallback_lm=False)
    recs: dict[tuple[str | None, str | None], Any] = {}
    cases = make_cases(commands * len(VOICES) * 4, objects, owners, USE_SEED)
    profiles: dict[str, tuple[str | None, str | None]] = {}
    learned: dict[str, int] = {}
    confirmed: dict[str, int] = {}
    spoken: dict[str, set[str]] = {}
    with Memory.open(Path(folder) / "memory") as mem:
        for i, voice in enumerate(VOICES):
            user = mem.ensure_user(f"Voice {i + 1}")
            learned[voice] = confirmed[voice] = 0
            mine = [c for c in cases if c.voice == voice][:commands]
            spoken[voice] = {c.text for c in mine}
            for j, case in enumerate(mine):
                plain, noisy = (mem.voice_profile_path(user.id, d) for d in (False, True))
                key = (None if plain is None else str(plain), None if noisy is None else str(noisy))
                if key not in recs:
                    adapted = replace(cfg, mllr=key[0], denoised_mllr=key[1])
                    recs[key] = Recognizer(objects, owners, adapted)
                audio = synthesize(case.text, voice, case.speed)
                std = snr_noise_std(audio) if j % 2 else 0.0
                for t in stream(audio, recs[key], std, rng):
                    got = learn_from(mem, user.name, t, rng)
                    if got is None and t.ok and t.unsure:
                        # an action heard unsurely is asked about ("Did you say …?"); the
                        # person says yes when it is what they said, and a yes teaches
                        heard = intent_key(t.text, objects, owners)
                        if heard[0] in CONFIRM_HEARD and heard == intent_key(
                            case.text, objects, owners
                        ):
                            got = learn_from(mem, user.name, t, rng, confirmed=True)
                            confirmed[voice] += got is not None
                    if got is not None:
                        learned[voice] = got.commands
            keep = []
            for d in (False, True):
                path = mem.voice_profile_path(user.id, d)
                keep.append(None if path is None else str(path))
            profiles[voice] = (keep[0], keep[1])
            print(f"  {voice}: learned from {learned[voice]} of {len(mine)} commands "
                  f"({confirmed[voice]} confirmed with yes), profile "
                  f"{'made' if keep[0] else 'not made'}")  # fmt: skip
    return profiles, learned, confirmed, spoken


def enrolment_prompts_for(objects: list[Any], owners: list[str], seed: int) -> list[str]:
    from agent.voice.adapt import enrolment_prompts

    return enrolment_prompts(objects, owners, SPEAKER, seed=seed)


def centre_for(
    off_topic: Sequence[float], share: float = MAX_OFF_TOPIC_ACTED, unscored: int = 0
) -> float:
    """The lowest score centre at which at most `share` of the off-topic utterances' scores
    (those the grammar took a sentence from) reach it; the lowest seen where none is scored.
    `unscored`: further off-topic utterances without a score (never acted on)."""
    scores = sorted([*off_topic, *[-math.inf] * unscored], reverse=True)
    k = int(share * len(scores))  # this many may be acted on
    return scores[k] + 1e-6 if k < len(scores) else -math.inf


def calibrate() -> int:
    """`pga bench voice --calibrate`: decode the held-out commands and off-topic phrases,
    clean and at 10 dB SNR, and print for plain and denoised utterances the centre
    (`centre_for`) and how many commands it trusts right and wrong, beside the configured
    centre's. Reproduces the comment of `RecognizerConfig.score_centre`. Then, with each voice
    enrolled, the same for adapted speech: `adapted_score_centre`, and the trust model for
    adapted denoised speech (`adapted_denoised_trust`), its threshold also held to the shipped
    model's count of misheard commands trusted."""
    from dataclasses import replace

    from agent.voice import Recognizer, RecognizerConfig, synthesize

    objects, owners = vocabulary()
    # min_confidence 0: every sentence of the grammar counts as acted on, so every denoised
    # one gets the recogniser's second decode (`recheck_over`) and its `rechecked` answer
    cfg = RecognizerConfig(fallback_lm=False, min_confidence=0.0)
    rec = Recognizer(objects, owners, cfg)
    cases = make_cases(CALIBRATION_UTTERANCES, objects, owners, CALIBRATION_SEED)
    spoken = [(c.text, c.voice, c.speed, False) for c in cases] + [
        (text, VOICES[i % len(VOICES)], 160, True)
        for i, text in enumerate(CALIBRATION_OFF_TOPIC * 2)
    ]
    rng = np.random.default_rng(CALIBRATION_SEED + 1)
    audio = [synthesize(text, voice, speed) for text, voice, speed, _off in spoken]
    rows = _calibration_rows(rec, spoken, audio, ("clean", "noisy"), rng, objects, owners)
    for denoised, configured in ((False, cfg.score_centre), (True, cfg.denoised_score_centre)):
        _print_centre([r for r in rows if r[0] == denoised],
                      "denoised" if denoised else "plain", configured)  # fmt: skip
    base_wrong = print_trust_model([r for r in rows if r[0]], cfg.denoised_trust)
    # enrolled: each voice's utterances with its adaptations (plain and denoised)
    with tempfile.TemporaryDirectory(prefix="pga-enrol-") as tmp:
        adapted: list[tuple] = []
        for voice, (path, denoised) in enrol_voices(objects, owners, tmp).items():
            mine = [i for i, item in enumerate(spoken) if item[1] == voice]
            arec = Recognizer(objects, owners, replace(cfg, mllr=path, denoised_mllr=denoised))
            adapted += _calibration_rows(arec, [spoken[i] for i in mine], [audio[i] for i in mine],
                                         ("clean", "noisy"), rng, objects, owners)  # fmt: skip
    _print_centre([r for r in adapted if not r[0]], "adapted", cfg.adapted_score_centre)
    # a voice profile must not make the robot act on more misheard commands than the model
    # as shipped does: the threshold is also held to the configured model's wrong count
    print(f"adapted, denoised speech (RecognizerConfig.adapted_denoised_trust; at most "
          f"{base_wrong} trusted wrong, as without a profile):")  # fmt: skip
    print_trust_model([r for r in adapted if r[0]], cfg.adapted_denoised_trust, base_wrong)
    return 0


def _calibration_rows(rec: Any, spoken: Sequence[tuple], audio: Sequence[np.ndarray],
                      conds: Sequence[str], rng: np.random.Generator, objects: list[Any],
                      owners: list[str]) -> list[tuple]:  # fmt: skip
    """(denoised, off-topic, right, score, alignment features, heard the same when decoded
    again) of each spoken (text, voice, speed, off-topic) item in each condition."""
    rows: list[tuple] = []
    for i, ((text, _voice, _speed, off), clip) in enumerate(zip(spoken, audio, strict=True)):
        want = None if off else intent_key(text, objects, owners)
        for cond in conds:
            std = snr_noise_std(clip) if cond == "noisy" else 0.0
            heard = stream(clip, rec, std, rng)
            scored = [t for t in heard if t.score is not None] or heard
            if not scored:  # nothing heard at all: never acted on
                rows.append((False, off, False, None, None, True))
                continue
            t = scored[0]  # the first sentence of the grammar heard in it
            right = not off and t.in_grammar and intent_key(t.text, objects, owners) == want
            rows.append((t.denoised, off, right, t.score, t.features, t.rechecked is not False))
        progress(i + 1, len(spoken), "utterances")
    return rows


def _print_centre(rs: list[tuple], what: str, configured: float) -> None:
    """The calibrated centre of these rows (`centre_for`) beside the configured one: what
    each trusts."""
    off_scores = [r[3] for r in rs if r[1] and r[3] is not None]
    n_off = sum(r[1] for r in rs)
    centre = centre_for(off_scores, unscored=n_off - len(off_scores))
    cmds = [r for r in rs if not r[1]]
    for name, c in (("calibrated", centre), ("configured", configured)):
        trusted = [r for r in cmds if r[3] is not None and r[3] >= c]
        acted = sum(x >= c for x in off_scores)
        print(
            f"{what:>8} {name}: centre {c:.4f}: "
            f"{len(cmds)} commands, trusted right {sum(r[2] for r in trusted)}, "
            f"trusted wrong {sum(not r[2] for r in trusted)}; "
            f"off-topic acted on {acted} of {n_off}"
        )


def print_trust_model(rows: list, configured: Any, max_wrong: int | None = None) -> int:
    """Fit `agent.voice.trust.TrustModel` on the denoised rows of `calibrate` (right against
    everything else), its threshold the lowest at which at most `MAX_OFF_TOPIC_ACTED` of the
    off-topic ones are acted on — of those the second decode heard the same, when the
    recogniser rechecks (`RecognizerConfig.recheck_over`) — and, with `max_wrong`, at which
    at most that many commands are trusted wrong; print it as `RecognizerConfig` takes it,
    and what it and the configured model trust. Returns how many commands the configured
    model trusts wrong."""
    from dataclasses import replace

    from agent.voice.trust import fit

    fitted = [r for r in rows if r[4] is not None]
    model = fit(np.array([r[4] for r in fitted]), np.array([r[2] for r in fitted]))
    r4 = lambda v: tuple(round(float(x), 4) for x in v)  # noqa: E731
    # rounded as printed, so that the threshold below is the printed model's own
    model = replace(model, mean=r4(model.mean), scale=r4(model.scale),
                    weights=r4(model.weights), bias=round(model.bias, 4))  # fmt: skip
    scored = [r for r in fitted if r[5]]  # the ones a confidence is computed for
    off = [model.score(np.array(r[4])) for r in scored if r[1]]
    n_off = sum(r[1] for r in rows)
    threshold = centre_for(off, unscored=n_off - len(off))
    if max_wrong is not None:  # no more misheard commands acted on than that
        wrong = sorted((model.score(np.array(r[4])) for r in scored if not r[1] and not r[2]),
                       reverse=True)  # fmt: skip
        if len(wrong) > max_wrong:
            threshold = max(threshold, wrong[max_wrong] + 1e-6)
    model = replace(model, threshold=threshold)
    wrong_configured = 0
    for name, m in (("fitted", model), ("configured", configured)):
        if m is None:
            print(f"denoised trust model {name}: none")
            continue
        trusted = [r for r in scored if m.confidence(np.array(r[4])) >= 0.5]
        if name == "configured":
            wrong_configured = sum(not r[2] and not r[1] for r in trusted)
        print(
            f"denoised trust model {name}: {sum(not r[1] for r in rows)} commands, trusted "
            f"right {sum(r[2] for r in trusted)}, trusted wrong "
            f"{sum(not r[2] and not r[1] for r in trusted)}; off-topic acted on "
            f"{sum(r[1] for r in trusted)} of {n_off}"
        )
    t = model.threshold  # printed rounded up, never below what was calibrated
    threshold = math.ceil(t * 1e6) / 1e6 if math.isfinite(t) else t
    print(
        f"TrustModel(mean={model.mean}, scale={model.scale},\n"
        f"           weights={model.weights}, bias={model.bias}, threshold={threshold})"
    )
    return wrong_configured


def _decode_rows(
    cases: Sequence[Case],
    recognizer_for: Any,
    rng: np.random.Generator,
    objects: list[Any],
    owners: list[str],
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Each case decoded clean and noisy with `recognizer_for(voice)`, and the off-topic
    phrases: (rows, out-of-grammar rows)."""
    from agent.dialogue import CONFIRM_HEARD
    from agent.voice import synthesize

    rows: list[dict[str, Any]] = []
    for case in cases:
        rec = recognizer_for(case.voice)
        audio = synthesize(case.text, case.voice, case.speed)
        want = intent_key(case.text, objects, owners)
        for cond in ("clean", "noisy"):
            std = snr_noise_std(audio) if cond == "noisy" else 0.0
            lags: list[float] = []
            heard = stream(audio, rec, std, rng, lags)
            ok = [t for t in heard if t.ok]
            t = ok[0] if ok else (heard[0] if heard else None)
            got = intent_key(ok[0].text, objects, owners) if ok else None
            right = got == want
            # the agent asks "Did you say …?" first (agent.dialogue.CONFIRM_HEARD)
            acts = got is not None and got[0] in CONFIRM_HEARD  # heard as an action
            confirm = acts and ok[0].unsure
            rows.append(
                {
                    "cond": cond,
                    "text": case.text,
                    "kind": case.kind,
                    "voice": case.voice,
                    "speed": case.speed,
                    "heard": t.text if t else "",
                    "ok": bool(ok),
                    "confidence": round(t.confidence, 3) if t else 0.0,
                    "right": right,
                    "acts": acts,
                    "confirm": confirm,
                    "segments": len(heard),
                    "decode_ms": round(1000 * t.decode_s, 2) if t else None,
                    # in real time: from the end of the endpointer's tail to the transcript
                    "latency_ms": (
                        round(1000 * lags[[u is t for u in heard].index(True)], 2) if t else None
                    ),
                }
            )
    oog: list[dict[str, Any]] = []
    for i, text in enumerate(OUT_OF_GRAMMAR * 2):
        voice = VOICES[i % len(VOICES)]
        audio = synthesize(text, voice, 160)
        for cond in ("clean", "noisy"):
            std = snr_noise_std(audio) if cond == "noisy" else 0.0
            heard = stream(audio, recognizer_for(voice), std, rng)
            acted = [t.text for t in heard if t.ok]
            oog.append({"cond": cond, "text": text, "voice": voice, "acted_on": acted})
    return rows, oog


def _heard_with(
    profiles: dict[str, tuple[str | None, str | None]],
    cfg: Any,
    cases: Sequence[Case],
    seed: int,
    objects: list[Any],
    owners: list[str],
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """`_decode_rows` with each voice heard with its own profile ({voice: (MLLR file, the one
    for denoised speech)}), on the same noise as the rows without one."""
    from dataclasses import replace

    from agent.voice import Recognizer

    recs = {
        v: Recognizer(objects, owners, replace(cfg, mllr=p, denoised_mllr=d))
        for v, (p, d) in profiles.items()
    }
    return _decode_rows(cases, recs.__getitem__, np.random.default_rng(seed + 1), objects, owners)


def _accuracy_without(
    rows: list[dict[str, Any]], seen: dict[str, set[str]], suffix: str
) -> dict[str, float]:
    """Command accuracy per condition over the rows whose sentence their voice had not
    spoken before (`seen`: voice -> sentences it read at enrolment or said in use)."""
    out = {}
    for cond in ("clean", "noisy"):
        rs = [r for r in rows if r["cond"] == cond and r["text"] not in seen[r["voice"]]]
        out[f"command_accuracy_{cond}_{suffix}"] = round(
            sum(r["right"] for r in rs) / max(1, len(rs)), 4
        )
    return out


def _metrics(rows: list[dict[str, Any]], oog: list[dict[str, Any]], suffix: str = "") -> dict:
    metrics: dict[str, float] = {}
    for cond in ("clean", "noisy"):
        rs = [r for r in rows if r["cond"] == cond]
        key = f"{cond}{suffix}"
        metrics[f"command_accuracy_{key}"] = round(sum(r["right"] for r in rs) / len(rs), 4)
        wrong = sum(r["ok"] and not r["right"] for r in rs)
        metrics[f"wrong_action_rate_{key}"] = round(wrong / len(rs), 4)
        metrics[f"asked_again_rate_{key}"] = round(sum(not r["ok"] for r in rs) / len(rs), 4)
        metrics[f"confirmed_first_rate_{key}"] = round(sum(r["confirm"] for r in rs) / len(rs), 4)
        unasked = sum(r["acts"] and not r["right"] and not r["confirm"] for r in rs)
        metrics[f"wrong_act_unconfirmed_rate_{key}"] = round(unasked / len(rs), 4)
    if not suffix:
        for kind in ("teach", "inspect", "fetch"):
            rs = [r for r in rows if r["kind"] == kind]
            metrics[f"accuracy_{kind}"] = round(sum(r["right"] for r in rs) / max(1, len(rs)), 4)
        oov = [r for r in rows if any(w in r["text"] for w in ("djokovic", "ottolenghi", "nivea"))]
        metrics["accuracy_not_in_dictionary"] = round(
            sum(r["right"] for r in oov) / max(1, len(oov)), 4
        )
        lat = [r["latency_ms"] for r in rows if r["latency_ms"] is not None]
        metrics["decode_latency_ms_median"] = round(statistics.median(lat), 2)
        metrics["decode_latency_ms_p90"] = round(float(np.percentile(lat, 90)), 2)
        metrics["decode_latency_ms_max"] = round(max(lat), 2)
        # the work left after the last chunk alone (what the latency was before the search
        # started early: then all of it)
        fin = [r["decode_ms"] for r in rows if r["decode_ms"] is not None]
        metrics["finish_ms_p90"] = round(float(np.percentile(fin, 90)), 2)
    rejected = sum(not r["acted_on"] for r in oog) / len(oog)
    metrics[f"out_of_grammar_rejected{suffix}"] = round(rejected, 4)
    return metrics


def main(argv: Sequence[str]) -> int:
    parser = argparse.ArgumentParser(prog="pga bench voice", description=__doc__)
    parser.add_argument("--utterances", type=int, default=320)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-write", action="store_true", help="print only (for tuning)")
    parser.add_argument(
        "--calibrate", action="store_true",
        help="print the trust score centres the held-out utterances give (writes nothing)",
    )  # fmt: skip
    parser.add_argument(
        "--no-enrol", action="store_true", help="skip the enrolled rows (each voice adapted)"
    )
    parser.add_argument(
        "--no-use", action="store_true", help="skip the rows of profiles grown from use"
    )
    parser.add_argument(
        "--use-commands", type=int, default=USE_COMMANDS, metavar="N",
        help=f"commands each voice gives before the from-use rows (default {USE_COMMANDS})",
    )  # fmt: skip
    args = parser.parse_args(argv)
    if args.use_commands < 1:
        parser.error(f"--use-commands must be at least 1, not {args.use_commands}")
    if args.calibrate:
        return calibrate()

    from agent.voice import Recognizer, RecognizerConfig

    objects, owners = vocabulary()
    t0 = time.perf_counter()
    # The general-LM pass only makes the text shown for a rejected utterance; it changes no
    # decision, so it is off here (it would add about 0.3 s to rejected utterances only).
    cfg = RecognizerConfig(fallback_lm=False)
    rec = Recognizer(objects, owners, cfg)
    build_s = time.perf_counter() - t0
    missing = [w for w in ("djokovic", "ottolenghi", "nivea") if w not in rec.added_words]
    if missing:
        raise SystemExit(f"expected {missing} to be missing from the dictionary")
    cases = make_cases(args.utterances, objects, owners, args.seed)
    rng = np.random.default_rng(args.seed + 1)
    rows, oog = _decode_rows(cases, lambda _voice: rec, rng, objects, owners)
    metrics: dict[str, float] = {"utterances": len(cases), "voices": len(set(VOICES))}
    metrics.update(_metrics(rows, oog))
    metrics.update(_push_to_talk_metrics(cases, rec, args.seed, objects, owners))
    metrics["grammar_build_s"] = round(build_s, 3)
    enrolled_rows: list[dict[str, Any]] = []
    if not args.no_enrol:
        # the same utterances (the same noise), each voice heard with its own adaptation
        with tempfile.TemporaryDirectory(prefix="pga-enrol-") as tmp:
            t0 = time.perf_counter()
            profiles = enrol_voices(objects, owners, tmp)
            metrics["enrolment_s_per_voice"] = round((time.perf_counter() - t0) / len(VOICES), 2)
            enrolled_rows, enrolled_oog = _heard_with(profiles, cfg, cases, args.seed, objects,
                                                      owners)  # fmt: skip
        metrics.update(_metrics(enrolled_rows, enrolled_oog, "_enrolled"))
        # utterances whose sentence their voice read at enrolment, and the accuracy without them
        read = {
            v: set(enrolment_prompts_for(objects, owners, ENROLMENT_SEED + i))
            for i, v in enumerate(VOICES)
        }
        metrics["utterances_read_at_enrolment"] = sum(c.text in read[c.voice] for c in cases)
        metrics.update(_accuracy_without(enrolled_rows, read, "enrolled_unread"))
    use_rows: list[dict[str, Any]] = []
    if not args.no_use:
        # the same utterances again, each voice heard with the profile its use grew
        with tempfile.TemporaryDirectory(prefix="pga-use-") as tmp:
            t0 = time.perf_counter()
            grown, learned, confirmed, said = learn_voices(
                objects, owners, tmp, np.random.default_rng(USE_SEED), args.use_commands
            )
            metrics["use_s_per_voice"] = round((time.perf_counter() - t0) / len(VOICES), 2)
            metrics["use_commands_per_voice"] = args.use_commands
            metrics["use_commands_learned_from"] = sum(learned.values())
            metrics["use_commands_confirmed_with_yes"] = sum(confirmed.values())
            metrics["use_profiles_made"] = sum(p[0] is not None for p in grown.values())
            use_rows, use_oog = _heard_with(grown, cfg, cases, args.seed, objects, owners)
        metrics.update(_metrics(use_rows, use_oog, "_from_use"))
        # utterances whose sentence their voice had said in use, and the accuracy without them
        metrics["utterances_said_in_use"] = sum(c.text in said[c.voice] for c in cases)
        metrics.update(_accuracy_without(use_rows, said, "from_use_unheard"))
    targets = {
        "command_accuracy_clean": results.Target(">=", 0.95),
        "command_accuracy_noisy": results.Target(">=", 0.85),
        "decode_latency_ms_p90": results.Target("<=", 300.0),
        "ptt_latency_ms_p90": results.Target("<=", 300.0),
    }
    if enrolled_rows:
        targets["command_accuracy_clean_enrolled"] = results.Target(">=", 0.95)
        targets["command_accuracy_noisy_enrolled"] = results.Target(">=", 0.85)
    if use_rows:
        targets["command_accuracy_clean_from_use"] = results.Target(">=", 0.95)
        targets["command_accuracy_noisy_from_use"] = results.Target(">=", 0.85)
    misses = [r for r in rows if not r["right"]]
    for k, v in metrics.items():
        print(f"{k:>32}: {v}")
    for r in misses[:40]:
        print(f"  miss [{r['cond']} {r['voice']} {r['speed']}] {r['text']!r} -> {r['heard']!r}"
              f" ok={r['ok']} conf={r['confidence']}")  # fmt: skip
    if args.no_write:
        return 0
    notes = (
        f"{len(cases)} utterances generated from the command forms over the demo and kim "
        f"households' objects (plus {len(NOT_IN_DICTIONARY)} with names missing from the "
        f"dictionary), seed {args.seed}, espeak-ng voices {', '.join(VOICES)} at "
        f"{SPEEDS[0]}–{SPEEDS[1]} words/min; each decoded as a 30 ms-chunk stream through the "
        f"endpointer, clean and with white noise at {SNR_DB:g} dB SNR. Right = transcript "
        "trusted and the intent parser gives the same intent, question, object and owner as for "
        "the spoken text; *asked again* = transcript not trusted (the agent asks again); *wrong "
        "action* = trusted but wrong; *confirmed first* = trusted, under the confirmation bar "
        'and an action (the agent asks "Did you say …?" before it acts; right or wrong); '
        "*wrong act unconfirmed* = trusted, wrong, heard as one of those actions and done "
        "without asking (a wrongly heard question only gets a wrong answer). "
        "Latency: in real time, from the end of the endpointer's 450 ms quiet tail (the last "
        "chunk's audio arriving; chunks come every 30 ms and wait while the listener is busy) "
        "to the final hypothesis; the grammar search starts when 300 ms of the tail are left "
        "(`RecognizerConfig.search_ahead_s`), and the work left after the last chunk alone is "
        "`finish_ms_p90`. *ptt_*: the same utterances (noise of their own) said into "
        "push-to-talk as the chat hears it (`agent.voice.Hearing`, fed the blocks as they "
        f"come), the key pressed {PTT_AFTER_S:g} s after espeak's clip ends (its own trailing "
        "quiet included); latency from the key press to the transcript, in real time. "
        "Out-of-grammar: share of "
        f"{len(oog)} off-topic utterances not acted on. *_enrolled*: the same utterances with "
        "each voice enrolled first (`pga voice enrol`: the 20 prompts of "
        "`agent.voice.adapt.enrolment_prompts`, its own prompt seed, read once clean) and heard "
        "with its voice profile: one transform for speech as it is, one for denoised speech "
        "(estimated on pink-noise copies of the enrolment; the benchmark's noise is white). "
        f"*_from_use*: the same utterances, each voice never enrolled but heard with the "
        f"profile grown from {args.use_commands} commands of its own (seed {USE_SEED}, every other "
        f"one at {SNR_DB:g} dB SNR), learned from as heard "
        "(`agent.voice.usage`: those trusted without asking, and actions asked about that the "
        "simulated person confirmed, saying yes only when what was heard meant what was said). "
        "Synthetic "
        "speech is far easier than real voices: these numbers are an upper bound for a person "
        "at a microphone."
    )
    res = results.BenchResult(
        "voice",
        args.seed,
        metrics,
        targets,
        notes=notes,
        details={
            "misses": misses,
            "out_of_grammar": oog,
            "misses_enrolled": [r for r in enrolled_rows if not r["right"]],
            "misses_from_use": [r for r in use_rows if not r["right"]],
        },
    )
    path = results.write(res, command_line("voice", argv))
    print(f"wrote {path}")
    return 0
