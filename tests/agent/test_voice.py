"""Voice: the grammar, pronunciations, endpointing, the recogniser on espeak-ng speech, the
out-of-grammar fallback and speech out without an audio device."""

from __future__ import annotations

import re
import shutil

import numpy as np
import pytest

from agent.intents import KnownObject, parse
from agent.voice.audio import SAMPLE_RATE, add_noise, pad, snr_db, suppress_noise, to_wav_bytes
from agent.voice.config import EndpointConfig
from agent.voice.endpoint import segments
from agent.voice.grammar import COMMAND_FORMS, Vocabulary, build_grammar
from agent.voice.pronounce import ipa_to_arpabet, letter_to_sound, possessive, pronounce

needs_espeak = pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="no espeak-ng")

KNOWN = [
    KnownObject(1, "Alex", "sleeping pills", ("pills I take at night",)),
    KnownObject(2, "Alex", "wallet"),
    KnownObject(3, "Alex", "house keys", ("keys",)),
    KnownObject(4, "Sam", "djokovic tennis ball"),  # "djokovic" is not in the dictionary
    KnownObject(5, "Sam", "phone", ("mobile",)),
]
OWNERS = ["Alex", "Sam"]


class _Flat:
    def embed(self, texts):
        out = np.zeros((len(texts), 4), dtype=np.float32)
        out[:, 0] = 1.0
        return out


def intent_of(text: str) -> tuple:
    it = parse(text, "Alex", KNOWN, OWNERS, encoder=_Flat())
    return str(it.kind), it.match.name if it.match else None, it.owner


# -- grammar and pronunciations (fast) --------------------------------------------------------
def test_every_command_form_parses_to_its_intent() -> None:
    fill = {"{obj}": "my wallet", "{new}": "my wallet", "{owner}": "sam", "{mine}": "mine"}
    for kind, forms in COMMAND_FORMS.items():
        for form in forms:
            text = form
            for slot, value in fill.items():
                text = text.replace(slot, value)
            assert intent_of(text)[0] == kind, (form, text)


def test_grammar_accepts_whole_sentences_only() -> None:
    g = build_grammar(Vocabulary.of(KNOWN, OWNERS, teachable=["umbrella"]))
    assert g.accepts("bring me my wallet")
    assert g.accepts("get sam's djokovic tennis ball")
    assert g.accepts("where is the pills i take at night")
    assert g.accepts("get my keys")  # the head noun of "house keys"
    assert not g.accepts("get my djokovic")  # a partial path of the FSG search
    assert not g.accepts("bring me my umbrella")  # nobody's umbrella is known
    assert g.accepts("this is my umbrella")  # but it can be taught
    assert "djokovic" in g.words and "<obj>" in g.jsgf


def test_sentences_sharing_a_slot_share_one_copy_of_it() -> None:
    # pocketsphinx copies a rule at every reference: "get <obj>", "fetch <obj>", "where is
    # <obj>" ... must reference <obj> once, behind a weighted alternation of their openings,
    # with the weights they had as separate sentences.
    g = build_grammar(Vocabulary.of(KNOWN, OWNERS))
    command = next(line for line in g.jsgf.splitlines() if line.startswith("<command>"))
    assert command.count("<obj>") <= 3  # openings + <obj>, + <obj> here, rename <obj> to
    lead = next(line for line in g.jsgf.splitlines() if "bring me" in line)
    name = lead.split(" = ")[0]
    weights = [float(w) for w in re.findall(r"/([0-9.e+]+)/ ", lead)]
    assert len(set(weights)) == 1 and len(weights) >= 10
    merged = re.search(rf"/([0-9.e+]+)/ \( {re.escape(name)} <obj> \)", command)
    assert merged and float(merged.group(1)) == pytest.approx(sum(weights), rel=1e-3)
    for text in ("bring me my wallet", "fetch sam's phone", "is my wallet here", "stop"):
        assert g.accepts(text)


def test_empty_memory_still_builds_a_grammar() -> None:
    g = build_grammar(Vocabulary.of([], [], teachable=["wallet"]))
    assert g.accepts("what is this") and g.accepts("this is my wallet")
    assert not g.accepts("this is sam")  # no owners: no identify forms


def test_grammar_weights_are_plain_decimals_pocketsphinx_parses() -> None:
    # slot_weight 1 gives priors over 10^4: "1.2e+04" broke pocketsphinx's JSGF parser
    from pocketsphinx import Decoder

    from agent.voice.names import TEACHABLE_NAMES

    g = build_grammar(Vocabulary.of(KNOWN, OWNERS, TEACHABLE_NAMES), slot_weight=1.0)
    weights = re.findall(r"/([^/ ]+)/", g.jsgf)
    assert weights and all(re.fullmatch(r"\d+(\.\d+)?", w) for w in weights)
    assert max(float(w) for w in weights) > 1e4
    dec = Decoder(lm=None, loglevel="FATAL")
    for word in g.words:
        if dec.lookup_word(word) is None:
            dec.add_word(word, "AH", False)
    dec.add_jsgf_string("cmd", g.jsgf)  # raises ValueError when it cannot parse it


def test_ipa_maps_to_arpabet() -> None:
    assert ipa_to_arpabet("dʒˈɒkəvˌɪtʃ") == ["JH", "AA", "K", "AH", "V", "IH", "CH"]
    assert ipa_to_arpabet("w\u200dˈɔː\u200dl\u200dɪ\u200dt") == ["W", "AO", "L", "IH", "T"]
    assert possessive(["S", "AE", "M"]) == ["S", "AE", "M", "Z"]
    assert possessive(["L", "UW", "IH", "S"])[-2:] == ["IH", "Z"]
    assert letter_to_sound("nivea")[0] == "N"


def test_pronounce_only_missing_words() -> None:
    known = {"sam": "S AE M", "wallet": "W AO L AH T"}
    out = pronounce(["sam", "sam's", "wallet", "djokovic"], known.get)
    assert out["sam's"] == "S AE M Z"
    assert "wallet" not in out and "sam" not in out
    assert out["djokovic"].split()[0] == "JH"


# -- endpointing (fast) -----------------------------------------------------------------------
def _tone_burst(seconds: float, rng: np.random.Generator) -> np.ndarray:
    t = np.arange(int(seconds * SAMPLE_RATE)) / SAMPLE_RATE
    env = 0.6 + 0.4 * np.sin(2 * np.pi * 3 * t) ** 2  # syllable-like loudness
    x = 8000 * env * np.sin(2 * np.pi * 220 * t) + rng.normal(0, 300, t.size)
    return x.astype(np.int16)


def test_endpointer_finds_each_utterance_with_its_tail() -> None:
    rng = np.random.default_rng(0)
    speech = _tone_burst(1.0, rng)
    stream = np.concatenate(
        [pad(speech, 0.6, 0.8, level=30, rng=rng), pad(speech, 0.0, 1.0, level=30, rng=rng)]
    )
    chunks = [stream[i : i + 333] for i in range(0, len(stream), 333)]  # not frame-aligned
    found = list(segments(chunks))
    assert len(found) == 2
    cfg = EndpointConfig()
    for seg in found:  # all of the speech, plus pre-roll and the quiet tail
        assert len(seg) >= len(speech) + 0.8 * cfg.hangover_s * SAMPLE_RATE


def test_endpointer_ignores_steady_noise_and_clicks() -> None:
    rng = np.random.default_rng(1)
    noise = rng.normal(0, 2000, 3 * SAMPLE_RATE).astype(np.int16)
    noise[SAMPLE_RATE : SAMPLE_RATE + 80] = 20000  # a 5 ms click
    assert list(segments([noise])) == []


# -- the recogniser (espeak-ng speech) --------------------------------------------------------
@pytest.fixture(scope="module")
def recognizer():
    from agent.voice import Recognizer

    return Recognizer(KNOWN, OWNERS)


@needs_espeak
def test_names_missing_from_the_dictionary_get_pronunciations(recognizer) -> None:
    assert "djokovic" in recognizer.added_words
    assert recognizer.update_vocabulary(KNOWN, OWNERS) is False  # unchanged: no rebuild
    assert recognizer.update_vocabulary([*KNOWN, KnownObject(6, "Sam", "nivea cream")], OWNERS)
    assert "nivea" in recognizer.added_words
    recognizer.update_vocabulary(KNOWN, OWNERS)


@needs_espeak
def test_a_new_name_is_heard_in_noise_too() -> None:
    # speech as it is and denoised speech have their own searches (RecognizerConfig.topn and
    # denoised_topn): a vocabulary update must reach both
    from agent.voice import Recognizer, RecognizerConfig, synthesize

    cfg = RecognizerConfig(topn=8, denoised_topn=4, fallback_lm=False)
    rec = Recognizer(KNOWN, OWNERS, cfg)
    rec.update_vocabulary([KnownObject(1, "Alex", "zebra lamp")], OWNERS)
    rng = np.random.default_rng(5)
    heard = []
    for voice in ("en-us", "en+f2", "en-us+f3"):
        audio = pad(synthesize("get my zebra lamp", voice, 150), 0.3, 0.45, level=2.0, rng=rng)
        t = rec.transcribe(add_noise(audio, 10.0, rng))
        assert t.denoised
        heard.append(t.text)
    # "zebra" is in no sentence of the old grammar; noise makes every single hearing uncertain
    assert any("zebra" in h for h in heard), heard


# Measured on this grammar (pga bench voice has the full numbers): espeak-ng speech is heard
# right about two times in three; so these tests check that what is *trusted* is right and
# that most of each set is heard, not that every utterance is.
CASES = [
    ("this is my sleeping pills", "en-us", 150),
    ("bring me my wallet", "en-us", 150),
    ("where is my wallet", "en+m3", 150),
    ("get sam's djokovic tennis ball", "en+f2", 150),
    ("is my wallet here", "en-us", 140),
    ("what is this", "en+f2", 150),
    ("bring me the pills i take at night", "en", 150),
    ("give me sam's phone", "en+m3", 160),
]


@needs_espeak
def test_spoken_commands_give_the_right_intent_and_object(recognizer) -> None:
    from agent.voice import synthesize

    rng = np.random.default_rng(0)
    right = wrong = 0
    for text, voice, speed in CASES:
        audio = pad(synthesize(text, voice, speed), 0.2, 0.2, level=2.0, rng=rng)
        t = recognizer.transcribe(audio)
        if t.ok:
            if intent_of(t.text) == intent_of(text):
                right += 1
            else:
                wrong += 1
    assert wrong <= 1, "a trusted transcript led to the wrong intent or object"
    assert right >= len(CASES) // 2


@needs_espeak
def test_what_was_said_before_and_the_silence_around_do_not_change_what_is_heard(
    recognizer,
) -> None:
    """Each utterance is normalised by its own cepstral mean: a running mean carried over from
    another voice, or a long silence before and after, used to change the words heard."""
    from agent.voice import synthesize

    rng = np.random.default_rng(4)
    command = synthesize("bring me my wallet", "en-us", 150)
    first = recognizer.transcribe(pad(command, 0.3, 0.45, level=2.0, rng=rng))
    assert first.text == "bring me my wallet"
    for other, voice in (("help", "en+m3"), ("where is sam's phone", "en+f2")):
        recognizer.transcribe(pad(synthesize(other, voice, 180), 0.3, 0.45, level=2.0, rng=rng))
        again = recognizer.transcribe(pad(command, 0.3, 0.45, level=2.0, rng=rng))
        assert again.text == first.text
        assert abs(again.confidence - first.confidence) < 0.1  # only the dither differs
    padded = recognizer.transcribe(pad(command, 1.5, 2.5, level=2.0, rng=rng))
    assert padded.text == first.text
    assert abs(padded.confidence - first.confidence) < 0.1


def _padded_burst() -> np.ndarray:
    """A 1.2 s 'utterance' between 0.3 s and 0.45 s of quiet, as the endpointer cuts them."""
    return pad(_tone_burst(1.2, np.random.default_rng(7)), 0.3, 0.45)


def test_snr_is_measured_against_the_quiet_around_the_speech() -> None:
    rng = np.random.default_rng(0)
    burst = _padded_burst()
    for snr in (10.0, 20.0, 30.0):
        assert abs(snr_db(add_noise(burst, snr, rng)) - snr) < 3.0
    assert snr_db(burst) > 60.0


def test_noise_suppression_lowers_steady_noise_and_keeps_the_speech() -> None:
    rng = np.random.default_rng(1)
    burst = _padded_burst()
    noisy = add_noise(burst, 10.0, rng)
    clean = suppress_noise(noisy)
    assert clean.dtype == np.int16 and clean.shape == noisy.shape
    assert snr_db(clean) > snr_db(noisy) + 4.0  # the gain floor (0.2) caps it near 7 dB
    speech = slice(int(0.4 * SAMPLE_RATE), int(1.4 * SAMPLE_RATE))
    kept = np.corrcoef(clean[speech].astype(float), burst[speech].astype(float))[0, 1]
    assert kept > 0.9


@needs_espeak
def test_a_command_in_steady_noise_is_heard(recognizer) -> None:
    from agent.voice import synthesize

    # Heard: the grammar's sentence means what was said. Trusted: `ok` as well. How many of
    # the heard ones are trusted is measured on hundreds of utterances by `pga bench voice`;
    # on these eight the mean score trusted 5 right and 1 wrong, the denoised trust model with
    # its second decode 3 right and none wrong (it trusts more right ones
    # on the benchmark's 320 and on 200 of other households; docs/voice.md, "Trust").
    rng = np.random.default_rng(3)
    heard = trusted_right = trusted_wrong = 0
    for text, voice, speed in CASES:
        audio = pad(synthesize(text, voice, speed), 0.3, 0.45, level=2.0, rng=rng)
        t = recognizer.transcribe(add_noise(audio, 10.0, rng))
        same = t.in_grammar and intent_of(t.text) == intent_of(text)
        heard += same
        trusted_right += t.ok and same
        trusted_wrong += t.ok and not same
    assert heard >= len(CASES) // 2
    assert trusted_right >= 2
    assert trusted_wrong <= 1


@needs_espeak
def test_a_denoised_sentence_is_trusted_only_when_heard_the_same_again(
    recognizer, monkeypatch
) -> None:
    import agent.voice.recognizer as R
    from agent.voice import synthesize

    rng = np.random.default_rng(3)
    audio = pad(synthesize("bring me my wallet", "en-us", 150), 0.3, 0.45, level=2.0, rng=rng)
    audio = add_noise(audio, 10.0, rng)
    first = recognizer.transcribe(audio)
    assert first.denoised and first.in_grammar and first.rechecked is True

    cfg = recognizer.config
    assert cfg.recheck_over is not None and cfg.recheck_over != cfg.denoise_over

    class SilentSecondPass(R.NoiseSuppressor):  # the second decode hears nothing
        def __init__(self, noise, over, floor) -> None:
            super().__init__(noise, over, floor)
            self.silent = over != cfg.denoise_over

        def push(self, audio):
            out = super().push(audio)
            return 0 * out if self.silent else out

        def flush(self):
            out = super().flush()
            return 0 * out if self.silent else out

    monkeypatch.setattr(R, "NoiseSuppressor", SilentSecondPass)
    again = recognizer.transcribe(audio)
    assert again.in_grammar  # heard as a sentence of the grammar, but not the same twice
    assert again.rechecked is False and again.confidence == 0.0 and not again.ok


@needs_espeak
def test_out_of_grammar_speech_is_not_trusted(recognizer) -> None:
    from agent.voice import ASK_AGAIN, synthesize

    trusted = 0
    for text in ("play some music please", "what's the weather like today", "tell me a joke"):
        t = recognizer.transcribe(pad(synthesize(text), 0.2, 0.2, level=2.0))
        trusted += t.ok
        if not t.ok:
            assert t.confidence < recognizer.config.min_confidence or not t.in_grammar
    assert trusted <= 1
    assert "again" in ASK_AGAIN


@needs_espeak
def test_silence_is_not_a_command(recognizer) -> None:
    t = recognizer.transcribe(np.zeros(SAMPLE_RATE, dtype=np.int16))
    assert not t.ok
    for nothing in (np.zeros(0, dtype=np.int16), np.array([3], dtype=np.int16)):  # an empty WAV
        t = recognizer.transcribe(nothing)
        assert (t.ok, t.text) == (False, "")


def test_quiet_is_put_only_where_a_clip_has_none() -> None:
    from agent.voice.audio import QUIET_AFTER_S, QUIET_BEFORE_S, with_quiet_around

    rng = np.random.default_rng(4)
    t = np.arange(int(1.2 * SAMPLE_RATE)) / SAMPLE_RATE
    tone = (8000 * np.sin(2 * np.pi * 440 * t)).astype(np.int16)
    tone[int(0.5 * SAMPLE_RATE) : int(0.6 * SAMPLE_RATE)] = 0  # a pause between two words
    before, after = (int(s * SAMPLE_RATE) for s in (QUIET_BEFORE_S, QUIET_AFTER_S))
    tight = with_quiet_around(tone)  # starts and ends loud: quiet on both sides
    assert len(tight) == len(tone) + before + after
    assert np.array_equal(tight[before : before + len(tone)], tone)
    assert 1.0 < tight[:before].std() < 3.0, "as quiet as the quietest part (a microphone's least)"
    noise = lambda s: np.round(rng.normal(0, 30, int(s * SAMPLE_RATE))).astype(np.int16)  # noqa: E731
    recorded = np.concatenate([noise(0.5), tone + noise(1.2), noise(0.6)])
    kept = with_quiet_around(recorded)
    assert np.array_equal(kept, recorded), "a clip with quiet of its own is left as it is"
    cut_at_end = np.concatenate([noise(0.5), tone + noise(1.2)])
    out = with_quiet_around(cut_at_end)
    assert len(out) == len(cut_at_end) + after
    assert np.array_equal(out[: len(cut_at_end)], cut_at_end)
    assert 20 < out[-after:].std() < 40, "the quiet added is as loud as the clip's own"
    assert len(with_quiet_around(tone[:100])) == 100 + before + after  # too short to tell


def test_a_recording_starts_loud_only_when_talk_was_under_way() -> None:
    from agent.voice.audio import starts_loud

    rng = np.random.default_rng(5)
    quiet = np.round(rng.normal(0, 20, int(0.8 * SAMPLE_RATE)))
    t = np.arange(int(0.6 * SAMPLE_RATE)) / SAMPLE_RATE
    word = 8000 * np.sin(2 * np.pi * 300 * t)
    clicked = quiet.copy()
    clicked[:96] += 12000  # the key itself: 6 ms
    as_int = lambda x: np.clip(x, -32768, 32767).astype(np.int16)  # noqa: E731
    assert starts_loud(as_int(np.concatenate([word, quiet])))
    assert not starts_loud(as_int(np.concatenate([quiet, word])))
    assert not starts_loud(as_int(np.concatenate([clicked, word]))), "a click is not talk"


@needs_espeak
def test_a_clip_cut_tight_to_the_speech_keeps_its_first_words(recognizer, monkeypatch) -> None:
    """A synthesiser's or a sound editor's file starts with the first word: without quiet put
    before it the endpointer took that word for the noise floor ("bring me my phone" heard as
    "no", and trusted)."""
    import agent.voice.recognizer as rec_module
    from agent.voice import synthesize

    cases = [("bring me my phone", "en+f2"), ("this is my wallet", "en+m3"),
             ("where are my house keys", "en"), ("bring me my phone", "en-us"),
             ("bring me my phone", "en+m3"),
             ("give me the pills i take at night", "en+f2")]  # fmt: skip
    clips = []
    for text, voice in cases:
        audio = synthesize(text, voice, 160)
        speech = np.nonzero(audio)[0]
        clips.append((text, audio[speech[0] : speech[-1] + 1]))

    def heard(text: str, clip: np.ndarray) -> tuple[bool, bool]:
        t = recognizer.transcribe(clip)
        right = t.in_grammar and intent_of(t.text) == intent_of(text)
        return right, t.ok and right

    now = [heard(text, clip) for text, clip in clips]
    assert all(right for right, _ in now), now
    assert sum(trusted for _, trusted in now) >= 4, now
    monkeypatch.setattr(rec_module, "with_quiet_around", lambda clip: clip)
    before = [heard(text, clip) for text, clip in clips]
    assert sum(right for right, _ in before) <= 2, "what the quiet is for"


@needs_espeak
def test_stream_and_wav_file_inputs(recognizer, tmp_path) -> None:
    import agent.voice as voice
    from agent.voice import listen, pcm_chunks, synthesize

    rng = np.random.default_rng(2)
    one = pad(synthesize("bring me my wallet"), 0.5, 0.0, level=2.0, rng=rng)
    two = pad(synthesize("stop", "en+m3"), 0.8, 1.0, level=2.0, rng=rng)
    raw = np.concatenate([one, two]).astype("<i2").tobytes()
    heard = list(listen(pcm_chunks(raw), recognizer))
    assert len(heard) == 2
    assert all(h.decode_s < 2.0 for h in heard)
    wav = tmp_path / "get.wav"
    wav.write_bytes(to_wav_bytes(add_noise(synthesize("get my wallet"), 20.0, rng)))
    t = voice.transcribe_wav(wav, objects=KNOWN, owners=OWNERS)
    assert hasattr(t, "ok") and isinstance(t.text, str)


@pytest.mark.slow
@needs_espeak
def test_voices_speeds_and_noise(recognizer) -> None:
    from agent.voice import synthesize

    rng = np.random.default_rng(3)
    right = total = wrong = 0
    for text, _, _ in CASES:
        for voice in ("en-us", "en", "en+m3", "en+f2"):
            for speed, snr in ((130, None), (175, 10.0)):
                audio = synthesize(text, voice, speed)
                if snr is not None:
                    audio = add_noise(audio, snr, rng)
                t = recognizer.transcribe(pad(audio, 0.2, 0.2, level=2.0, rng=rng))
                total += 1
                ok_right = t.ok and intent_of(t.text) == intent_of(text)
                right += ok_right
                wrong += t.ok and not ok_right
    # A floor, not the target: `pga bench voice` measures ~71 % clean / 47 % noisy (targets
    # 95 / 85, missed, docs/benchmarks.md); these 64 get 53 % right, 12.5 % wrong at the
    # recalibrated centres (59 % / 14 % before; earlier runs of this test 39-50 % right); a broken
    # recogniser or grammar scores ~0. Acting on the wrong thing stays rare.
    assert right / total >= 0.3, f"{right}/{total} commands right"
    assert wrong / total <= 0.2, f"{wrong}/{total} commands acted on wrongly"


# -- speech out -------------------------------------------------------------------------------
def test_speak_without_an_audio_device_is_silent(monkeypatch) -> None:
    from agent.voice import Speaker, short_version

    s = Speaker()
    monkeypatch.setattr(s, "_open", lambda: False)
    assert s.speak("I've put **your wallet** on the table (left side).") is False
    s.stop()  # stopping with nothing playing is fine
    assert short_version("Found **it** (the blue one). It's here. " + "x " * 200).startswith(
        "Found it. It's here."
    )


def test_speak_here_does_not_raise() -> None:
    import agent.voice as voice

    assert voice.speak("hello") in (True, False)
    voice.stop()


def test_no_microphone_says_type_instead(monkeypatch) -> None:
    import importlib

    listen_mod = importlib.import_module("agent.voice.listen")

    class _SD:
        class PortAudioError(Exception):
            pass

        @staticmethod
        def query_devices(kind=None):
            raise ValueError("no input device")

    import sys

    monkeypatch.setitem(sys.modules, "sounddevice", _SD)
    with pytest.raises(listen_mod.NoMicrophone, match="type instead"):
        listen_mod.open_microphone()


def test_silence_and_steady_noise_are_heard_as_nothing(recognizer) -> None:
    noise = np.random.default_rng(3).normal(0, 300, SAMPLE_RATE).astype(np.int16)
    for audio in (np.zeros(SAMPLE_RATE, np.int16), noise):
        t = recognizer.transcribe(audio)
        assert t.text == "" and not t.ok  # not "no", which a question could take as an answer
