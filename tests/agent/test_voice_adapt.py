"""Speaker adaptation (`agent.voice.adapt`, `pga voice …`): the front end is pocketsphinx's, an
enrolment makes the model fit that voice better on sentences it did not read, profiles live in
the memory per user and reach the recogniser, and bad recordings or files are refused clearly."""

from __future__ import annotations

import shutil
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from agent.cli import main
from agent.intents import KnownObject
from agent.voice import adapt
from agent.voice.audio import pad, to_wav_bytes
from memory import Memory, UnknownRecordError

needs_espeak = pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="no espeak-ng")
FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "memory_v1"
KNOWN = [
    KnownObject(1, "Alex", "sleeping pills", ("pills I take at night",)),
    KnownObject(2, "Alex", "wallet"),
    KnownObject(3, "Sam", "phone", ("mobile",)),
]
OWNERS = ["Alex", "Sam"]


def spoken(text: str, voice: str = "en+m3", speed: int = 150, seed: int = 0) -> np.ndarray:
    """espeak-ng speech with a microphone's noise floor around it."""
    from agent.voice import synthesize

    rng = np.random.default_rng(seed)
    x = pad(synthesize(text, voice, speed), 0.3, 0.5).astype(np.float64)
    return np.clip(x + rng.normal(0.0, 2.0, x.size), -32768, 32767).astype(np.int16)


@pytest.fixture(scope="module")
def enrolled() -> tuple[adapt.Adaptation, list[str]]:
    """en+m3 enrolled as `pga voice enrol` does (20 prompts); the prompts it read."""
    prompts = adapt.enrolment_prompts(KNOWN, OWNERS, "Alex")
    recordings = [(t, spoken(t, speed=140 + 4 * i, seed=i)) for i, t in enumerate(prompts)]
    return adapt.adapt(recordings), prompts


# -- the front end and the file format --------------------------------------------------------
@needs_espeak
def test_the_front_end_computes_what_pocketsphinx_decodes() -> None:
    """The same sentence force-aligned from pocketsphinx's own features and from ours: the
    same word boundaries and nearly the same score (the MLLR statistics need its features)."""
    from pocketsphinx import Decoder

    from agent.voice.recognizer import speech_span

    text = "bring me sam's phone"
    pcm = speech_span(spoken(text))

    def words(feed: str) -> list[tuple[str, int, int, int]]:
        d = Decoder(samprate=16000, lm=None, dither=False, cmn="batch", loglevel="FATAL")
        d.set_align_text(text)
        d.start_utt()
        if feed == "raw":
            d.process_raw(pcm.tobytes(), False, True)
        else:
            d.process_cep(adapt.cepstra(pcm).astype(np.float32).tobytes(), False, True)
        d.end_utt()
        return [(s.word, s.start_frame, s.end_frame, s.ascore) for s in d.seg()]

    theirs, ours = words("raw"), words("cep")
    assert [w[0] for w in theirs] == [w[0] for w in ours]
    assert all(
        abs(a[1] - b[1]) <= 1 and abs(a[2] - b[2]) <= 1 for a, b in zip(theirs, ours, strict=True)
    )
    total = sum(w[3] for w in theirs), sum(w[3] for w in ours)
    assert abs(total[0] - total[1]) <= 0.05 * abs(total[0]), total


def test_an_identity_transform_loads_and_changes_nothing(tmp_path: Path) -> None:
    identity = adapt.mllr_text([(np.eye(13), np.zeros(13))] * 3)
    adapt.check_mllr(identity)
    path = tmp_path / "identity.mllr"
    path.write_text(identity)
    from pocketsphinx import Decoder

    Decoder(samprate=16000, lm=None, mllr=str(path), loglevel="FATAL")  # loads


@pytest.mark.parametrize(
    "text",
    ["", "hello", "1\n3\n13\n1 2 3\n", "2\n3\n" + "0 " * 600, "nan " * 600],
)
def test_what_is_not_an_adaptation_is_refused(text: str) -> None:
    with pytest.raises(ValueError, match=r"MLLR|number"):
        adapt.check_mllr(text)
    with pytest.raises(ValueError):
        adapt.check_mllr(adapt.mllr_text([(np.eye(13), np.full(13, np.nan))] * 3))


# -- estimation -------------------------------------------------------------------------------
def test_prompts_name_the_memory_s_things_and_repeat_nothing() -> None:
    prompts = adapt.enrolment_prompts(KNOWN, OWNERS, "Alex", n=20)
    assert len(prompts) == len(set(prompts)) == 20
    assert sum("my sleeping pills" in p or "my wallet" in p for p in prompts) >= 3
    assert any("sam's" in p for p in prompts)
    assert not any(p.startswith("rename") for p in prompts)
    assert adapt.enrolment_prompts([], [], "Alex", n=5)  # an empty memory: teachable names


@needs_espeak
def test_an_enrolment_fits_the_voice_better_on_sentences_it_did_not_read(enrolled) -> None:
    from agent.voice import Recognizer, RecognizerConfig

    adaptation, prompts = enrolled
    # the aligner finds no path now and then even for a right reading (docs/voice.md)
    assert adaptation.recordings >= 18 and len(adaptation.skipped) == 20 - adaptation.recordings
    assert adaptation.fit_after > adaptation.fit_before
    assert adaptation.denoised_mllr is not None
    adapt.check_mllr(adaptation.denoised_mllr)
    info = adaptation.summary()
    assert info["denoised_fit_after"] > info["denoised_fit_before"]
    others = ["is my wallet here", "bring me the pills i take at night", "give me sam's mobile"]
    assert not set(others) & set(prompts)
    import tempfile

    with tempfile.NamedTemporaryFile("w", suffix=".mllr") as fh:
        fh.write(adaptation.mllr)
        fh.flush()
        base = Recognizer(KNOWN, OWNERS, RecognizerConfig(fallback_lm=False))
        mine = Recognizer(KNOWN, OWNERS, RecognizerConfig(fallback_lm=False, mllr=fh.name))
        gains = []
        for i, text in enumerate(others):
            audio = spoken(text, speed=160, seed=100 + i)
            before, after = base.transcribe(audio), mine.transcribe(audio)
            assert after.text == text, after
            assert before.score is not None and after.score is not None
            assert after.score > before.score, (text, before.score, after.score)
            gains.append(after.score - before.score)
        # on the whole by much: one sentence's alignment can land on a worse path with the
        # dither's noise (pocketsphinx's one random generator, shared by all its decoders)
        assert np.mean(gains) > 0.3, gains


@needs_espeak
def test_the_denoised_adaptation_fits_noisy_speech_better(enrolled) -> None:
    """Unread sentences with white noise at 10 dB SNR, denoised as the recogniser does (the
    copies the transform was estimated on had pink noise): aligned to their words, the model
    with the denoised adaptation fits them better on the whole than the model as shipped."""
    import tempfile

    from agent.voice import Recognizer
    from agent.voice.audio import add_noise
    from agent.voice.recognizer import speech_span

    adaptation, _ = enrolled
    assert adaptation.denoised_mllr is not None
    rec = Recognizer(KNOWN, OWNERS)
    texts = ["where is my wallet", "bring me the pills i take at night", "get sam's mobile",
             "is my wallet here", "hand me sam's phone", "where are my sleeping pills"]  # fmt: skip
    with tempfile.NamedTemporaryFile("w", suffix=".mllr") as fh:
        fh.write(adaptation.denoised_mllr)
        fh.flush()
        base, mine = adapt._aligner(), adapt._aligner(fh.name)
        fits = []
        for i, text in enumerate(texts):
            noisy = add_noise(spoken(text, speed=160, seed=200 + i), 10.0, np.random.default_rng(i))
            pcm, denoised = rec.denoised(speech_span(noisy))
            assert denoised
            fits.append((adapt._align_states(base, pcm, text)[1],
                         adapt._align_states(mine, pcm, text)[1]))  # fmt: skip
    before, after = np.mean(fits, axis=0)
    assert after > before + 0.5, fits


def test_pink_noise_has_more_power_low_than_high() -> None:
    x = adapt.pink_noise(16000, np.random.default_rng(0))
    assert x.std() == pytest.approx(1.0)
    power = np.abs(np.fft.rfft(x)) ** 2
    assert power[10:100].mean() > 10 * power[4000:8000].mean()


@needs_espeak
def test_too_few_or_wrong_recordings_make_no_adaptation() -> None:
    prompts = adapt.enrolment_prompts(KNOWN, OWNERS, "Alex", n=6)
    few = [(t, spoken(t)) for t in prompts[:3]]
    with pytest.raises(adapt.AdaptationError, match="at least 5"):
        adapt.adapt(few)
    silence = np.zeros(16000, dtype=np.int16)
    with pytest.raises(adapt.AdaptationError, match="0 of 6"):
        adapt.adapt([(t, silence) for t in prompts])


@needs_espeak
def test_a_recording_that_does_not_match_its_text_is_skipped(enrolled) -> None:
    _, prompts = enrolled
    recordings = [(t, spoken(t, seed=i)) for i, t in enumerate(prompts[:6])]
    recordings.append(("", spoken("stop")))
    recordings.append(("get my wallet", np.zeros(8000, dtype=np.int16)))
    result = adapt.adapt(recordings)
    assert result.recordings == 6
    assert set(result.skipped) == {"", "get my wallet"}


# -- profiles in the memory, and who gets which ----------------------------------------------
@pytest.fixture
def mem_dir(tmp_path: Path) -> Path:
    dest = tmp_path / "memory"
    shutil.copytree(FIXTURE, dest)
    return dest


def test_a_profile_is_kept_replaced_exported_and_deleted(mem_dir: Path, tmp_path: Path) -> None:
    with Memory.open(mem_dir) as mem:
        anna = mem.get_user("Anna")
        first = mem.set_voice_profile(anna.id, b"one", {"recordings": 20}, denoised=b"one-d")
        first_files = [mem_dir / first.path, mem_dir / str(first.denoised_path)]
        assert all(f.exists() for f in first_files)
        second = mem.set_voice_profile(anna.id, b"two", denoised=b"two-d")
        assert not any(f.exists() for f in first_files), "the replaced profile's files go"
        assert mem.voice_profile_path(anna.id).read_bytes() == b"two"  # type: ignore[union-attr]
        assert mem.voice_profile_path(anna.id, denoised=True).read_bytes() == b"two-d"  # type: ignore[union-attr]
        assert [p.path for p in mem.voice_profiles()] == [second.path]
        for data, denoised in ((b"", None), (b"x", b"")):
            with pytest.raises(ValueError):
                mem.set_voice_profile(anna.id, data, denoised=denoised)
        with pytest.raises(UnknownRecordError):
            mem.set_voice_profile(999, b"x")
        archive = mem.export(tmp_path / "anna.tar.gz")
        assert mem.check() == []
        assert mem.delete_voice_profile(anna.id)
        assert not mem.delete_voice_profile(anna.id)
        assert mem.voice_profile(anna.id) is None
        assert not (mem_dir / second.path).exists()
        assert not (mem_dir / str(second.denoised_path)).exists()
        only = mem.set_voice_profile(anna.id, b"three")
        assert only.denoised_path is None and mem.voice_profile_path(anna.id, True) is None
    with Memory.import_(archive, tmp_path / "imported") as copy:
        anna_id = copy.get_user("Anna").id
        assert copy.voice_profile_path(anna_id).read_bytes() == b"two"  # type: ignore[union-attr]
        assert copy.voice_profile_path(anna_id, True).read_bytes() == b"two-d"  # type: ignore[union-attr]
        assert copy.check() == []


def test_each_speaker_is_heard_with_their_own_profile(mem_dir: Path, caplog) -> None:
    import agent.voice as voice

    identity = adapt.mllr_text([(np.eye(13), np.zeros(13))] * 3)
    with Memory.open(mem_dir) as mem:
        anna = mem.get_user("Anna")
        bob = mem.ensure_user("Bob")
        mem.set_voice_profile(anna.id, identity.encode(), denoised=identity.encode())
        mem.set_voice_profile(bob.id, identity.encode(), denoised=b"not an adaptation")
        carl = mem.ensure_user("Carl")
        mem.set_voice_profile(carl.id, identity.encode())
        paths = (str(mem.voice_profile_path(anna.id)), str(mem.voice_profile_path(anna.id, True)))
        assert voice.voice_profile_of(mem, "Anna") == paths
        assert voice.voice_profile_of(mem, "anna") == paths  # names as people type them
        assert voice.voice_profile_of(mem, "Carl") == (str(mem.voice_profile_path(carl.id)), None)
        assert voice.voice_profile_of(mem, "Nobody") is None
        assert voice.voice_profile_of(mem, "Bob") is None  # unusable: logged, not used
        assert "unusable" in caplog.text
        cfg = voice.default_recognizer(memory=mem, speaker="Anna").config
        assert (cfg.mllr, cfg.denoised_mllr) == paths
        cfg = voice.default_recognizer(memory=mem, speaker="Bob").config
        assert (cfg.mllr, cfg.denoised_mllr) == (None, None)
        assert voice.default_recognizer(memory=mem, speaker="Anna").config.mllr == paths[0]


def test_push_to_talk_and_remote_audio_pass_the_speaker_on(monkeypatch) -> None:
    from agent.remote import server as remote
    from tui.voice import PushToTalk

    seen: list = []

    def transcribe(audio, sample_rate, memory=None, speaker=None):
        seen.append((memory, speaker))
        return SimpleNamespace(text="get my wallet", ok=True)

    profiles = {"Kim": ("kim.mllr", None)}
    voice = SimpleNamespace(
        transcribe=transcribe, voice_profile_of=lambda m, who: profiles.get(who)
    )
    ptt = PushToTalk(voice, None)
    assert ptt.hear(np.zeros(10, np.int16), [], "MEM", "Kim") == ("get my wallet", False)
    assert seen == [("MEM", "Kim")]
    assert (ptt.enrolled("MEM", "Kim"), ptt.enrolled("MEM", "Bob")) == (True, False)
    assert ptt.enrolled(None, "Kim") is None  # cannot tell: no tip either way

    monkeypatch.setattr(remote, "transcribe_with_voice", lambda wav, mem, who: (wav, mem, who))
    server = remote.RemoteServer(SimpleNamespace(memory="MEM"), remote.ServeConfig())
    assert server._transcribe(b"RIFF", "Kim") == (b"RIFF", "MEM", "Kim")
    custom = remote.RemoteServer(SimpleNamespace(), remote.ServeConfig(), transcribe=len)
    assert custom._transcribe(b"RIFF", "Kim") == 4  # a given transcriber gets the WAV only


# -- the command line -------------------------------------------------------------------------
def test_voice_commands_refuse_a_folder_without_a_memory(tmp_path: Path, capsys) -> None:
    typo = tmp_path / "nonexist"
    for what in (["status"], ["prompts", "--user", "Anna"], ["forget", "--user", "Anna"]):
        assert main(["voice", *what, "--memory", str(typo)]) == 2
        assert "there is no memory in" in capsys.readouterr().err
    assert not typo.exists()


def test_bad_recording_folders_are_refused_with_the_file_named(mem_dir: Path, tmp_path: Path,
                                                              capsys) -> None:  # fmt: skip
    rec = tmp_path / "rec"
    rec.mkdir()

    def enrol() -> str:
        args = ["voice", "enrol", "--user", "Anna", "--memory", str(mem_dir)]
        assert main([*args, "--recordings", str(rec)]) == 2
        return capsys.readouterr().err

    assert "no .wav files" in enrol()
    (rec / "01.wav").write_bytes(b"RIFF garbage")
    assert "01.wav has no 01.txt" in enrol()
    (rec / "01.txt").write_text("  \n")
    assert "01.txt is empty" in enrol()
    (rec / "01.txt").write_text("get my wallet")
    err = enrol()
    assert "cannot use" in err and "01.wav" in err
    with Memory.open(mem_dir) as mem:
        assert mem.voice_profiles() == []


@needs_espeak
def test_enrol_from_recordings_then_status_and_forget(mem_dir: Path, tmp_path: Path,
                                                      capsys) -> None:  # fmt: skip
    out = tmp_path / "prompts"
    assert main(["voice", "prompts", "--user", "Anna", "--count", "6", "--out", str(out),
                 "--memory", str(mem_dir)]) == 0  # fmt: skip
    assert "wrote 6 prompts" in capsys.readouterr().out
    for i, txt in enumerate(sorted(out.glob("*.txt"))):
        txt.with_suffix(".wav").write_bytes(to_wav_bytes(spoken(txt.read_text().strip(), seed=i)))
    assert main(["voice", "enrol", "--user", "Anna", "--recordings", str(out),
                 "--memory", str(mem_dir)]) == 0  # fmt: skip
    said = capsys.readouterr().out
    assert "Made Anna's voice profile from 6 recordings" in said
    assert main(["voice", "status", "--memory", str(mem_dir)]) == 0
    assert "Anna: enrolled" in capsys.readouterr().out
    with Memory.open(mem_dir) as mem:
        for denoised in (False, True):
            path = mem.voice_profile_path(mem.get_user("Anna").id, denoised)
            assert path is not None
            adapt.check_mllr(path.read_text())
    assert main(["voice", "forget", "--user", "Anna", "--memory", str(mem_dir)]) == 0
    assert "Deleted Anna's voice profile" in capsys.readouterr().out
    assert main(["voice", "status", "--memory", str(mem_dir)]) == 0
    assert "no voice profiles yet" in capsys.readouterr().out
    new = ["voice", "enrol", "--user", "Bob", "--recordings", str(out), "--memory", str(mem_dir)]
    assert main([*new, "--add-user"]) == 0
    assert "Made Bob's voice profile" in capsys.readouterr().out
    with Memory.open(mem_dir) as mem:
        assert mem.voice_profile(mem.get_user("Bob").id) is not None


# -- what a new user's review found -----------------------------------------------------------
def test_names_with_their_own_determiner_get_no_second_one() -> None:
    own = [KnownObject(1, "Anna", "my purse"), KnownObject(2, "Anna", "the brown wallet")]
    prompts = adapt.enrolment_prompts(own, ["Anna"], "Anna", n=30)
    assert prompts and not any(w in p for p in prompts for w in ("my my", "my the", "'s my"))
    assert not any("sam" in p for p in prompts), "no made-up people when nobody else is known"


@needs_espeak
def test_a_recording_heard_as_another_sentence_is_not_used(enrolled) -> None:
    """Texts shifted by one against their recordings (a folder renumbered, an endpointer that
    split a sentence): the recogniser's check keeps them out of the estimate."""
    _, prompts = enrolled
    long = [p for p in prompts if len(p.split()) >= 4][:8]
    audio = [spoken(t, seed=i) for i, t in enumerate(long)]
    shifted = [(long[(i + 1) % len(long)], a) for i, a in enumerate(audio)]
    check = adapt.recogniser_check(KNOWN, OWNERS)
    with pytest.raises(adapt.AdaptationError) as err:
        adapt.adapt(shifted, heard=check, denoised=False)
    assert len(err.value.skipped) >= len(long) - adapt.MIN_RECORDINGS + 1
    assert all("heard" in why or "aligned" in why for why in err.value.skipped.values())
    right = adapt.adapt(list(zip(long, audio, strict=True)), heard=check, denoised=False)
    assert right.recordings >= len(long) - 1


@needs_espeak
def test_a_file_that_starts_with_the_first_word_is_still_used() -> None:
    """espeak-ng's WAVs start speaking at once: without quiet before it the aligner failed on
    every "remember this as …"."""
    from agent.voice import synthesize

    texts = [
        "remember this as my wallet", "remember this as sam's phone", "get my wallet",
        "where is my wallet", "bring me sam's phone", "remember this as my sleeping pills",
    ]  # fmt: skip
    result = adapt.adapt([(t, synthesize(t, "en-us", 160)) for t in texts], denoised=False)
    assert result.recordings == len(texts), result.skipped_why


def test_who_enrols_is_checked_before_any_work(mem_dir: Path, tmp_path: Path, capsys) -> None:
    rec = tmp_path / "none"  # never read: the name is refused first
    base = ["voice", "enrol", "--memory", str(mem_dir), "--recordings", str(rec)]
    for user, says in (("", "must name someone"), ("   ", "must name someone"),
                       ("x" * 300, "at most 200"), ("Ana", "not in this memory")):  # fmt: skip
        assert main([*base, "--user", user]) == 2
        assert says in capsys.readouterr().err
    assert main([*base, "--user", "Anna", "--count", "6"]) == 2
    assert "--count is for reading into the microphone" in capsys.readouterr().err
    assert main([*base, "--user", "Bob", "--add-user"]) == 2  # added only once it works
    assert "is not a folder of recordings" in capsys.readouterr().err
    with Memory.open(mem_dir) as mem:
        assert [u.name for u in mem.list_users()] == ["Anna"] and mem.voice_profiles() == []


def test_prompts_out_refuses_what_is_not_a_new_folder(mem_dir: Path, tmp_path: Path,
                                                     capsys) -> None:  # fmt: skip
    afile = tmp_path / "afile"
    afile.write_text("x")
    base = ["voice", "prompts", "--user", "Anna", "--memory", str(mem_dir), "--out"]
    assert main([*base, str(afile)]) == 2
    assert "not a new, empty folder" in capsys.readouterr().err
    assert main([*base, "/proc/no/such"]) == 2
    assert "cannot write the prompts" in capsys.readouterr().err
    assert afile.read_text() == "x"


def test_prompts_for_someone_not_in_the_memory_say_so(mem_dir: Path, capsys) -> None:
    base = ["voice", "prompts", "--memory", str(mem_dir), "--count", "5", "--user"]
    assert main([*base, "Anna"]) == 0
    assert "not in this memory" not in capsys.readouterr().err
    assert main([*base, "Anan"]) == 0  # the prompts, and a note about the name
    out, err = capsys.readouterr()
    assert len(out.splitlines()) == 5 and "Anan is not in this memory yet" in err
    with Memory.open(mem_dir) as mem:
        assert [u.name for u in mem.list_users()] == ["Anna"]  # nobody added


def test_status_flags_a_damaged_profile(mem_dir: Path, capsys) -> None:
    with Memory.open(mem_dir) as mem:
        mem.set_voice_profile(mem.get_user("Anna").id, b"garbage")
    assert main(["voice", "status", "--memory", str(mem_dir)]) == 0
    assert "UNUSABLE" in capsys.readouterr().out


def test_speakers_taking_turns_reuse_their_recognisers(mem_dir: Path) -> None:
    import agent.voice as voice

    identity = adapt.mllr_text([(np.eye(13), np.zeros(13))] * 3)
    with Memory.open(mem_dir) as mem:
        mem.set_voice_profile(mem.get_user("Anna").id, identity.encode())
        mem.ensure_user("Bob")
        anna = voice.default_recognizer(memory=mem, speaker="Anna")
        bob = voice.default_recognizer(memory=mem, speaker="Bob")
        assert bob is not anna and bob.config.mllr is None
        assert voice.default_recognizer(memory=mem, speaker="Anna") is anna


@needs_espeak
def test_enrol_reads_the_prompts_from_the_microphone(mem_dir: Path, monkeypatch,
                                                     capsys) -> None:  # fmt: skip
    """The default path: each prompt shown, then heard from the microphone (here a fake one
    that speaks each prompt with a pause after it, as a person would)."""
    import importlib

    listen = importlib.import_module("agent.voice.listen")  # the package's `listen` is a function
    from agent.voice import vocabulary_of_memory

    with Memory.open(mem_dir) as mem:
        objects, owners = vocabulary_of_memory(mem)
    prompts = adapt.enrolment_prompts(objects, owners, "Anna", n=6)

    def microphone_chunks(stop=None, block=480):
        rng = np.random.default_rng(0)
        x = np.concatenate([pad(spoken(t, seed=i), 0.0, 0.8, level=2.0, rng=rng)
                            for i, t in enumerate(prompts)])  # fmt: skip
        for i in range(0, len(x), block):
            yield x[i : i + block]

    monkeypatch.setattr(listen, "open_microphone", lambda: None)
    monkeypatch.setattr(listen, "microphone_chunks", microphone_chunks)
    assert main(["voice", "enrol", "--user", "Anna", "--count", "6", "--memory", str(mem_dir)]) == 0
    out = capsys.readouterr().out
    assert all(p in out for p in prompts) and out.count("✓") == 6
    assert "Made Anna's voice profile from" in out


def test_enrol_without_a_microphone_says_how_to_record_elsewhere(mem_dir: Path, monkeypatch,
                                                                capsys) -> None:  # fmt: skip
    import importlib

    listen = importlib.import_module("agent.voice.listen")  # the package's `listen` is a function

    def none():
        raise listen.NoMicrophone("no microphone found — type instead")

    monkeypatch.setattr(listen, "open_microphone", none)
    assert main(["voice", "enrol", "--user", "Anna", "--memory", str(mem_dir)]) == 2
    captured = capsys.readouterr()
    assert "pga voice prompts --user Anna --out DIR" in captured.err
    assert "type instead" not in captured.err and "1/20" not in captured.out
