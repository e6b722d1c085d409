"""A voice profile from use (`agent.voice.usage`, `pga voice learning`): commands heard clearly
add statistics (no audio) to the speaker's in the memory, a profile is made from them after
`FIRST_SOLVE` commands and fits that voice better, an enrolment is added to rather than
replaced, and what should not be learned from (unsure, untrusted, unknown speakers, switched
off, damaged statistics) is not."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from agent.cli import main
from agent.intents import KnownObject
from agent.voice import adapt, usage
from memory import Memory
from tests.agent.test_voice_adapt import FIXTURE, needs_espeak, spoken

KNOWN = [
    KnownObject(1, "Anna", "sleeping pills", ("pills I take at night",)),
    KnownObject(2, "Anna", "wallet"),
    KnownObject(3, "Bob", "phone", ("mobile",)),
]
OWNERS = ["Anna", "Bob"]


@pytest.fixture
def mem_dir(tmp_path: Path) -> Path:
    dest = tmp_path / "memory"
    shutil.copytree(FIXTURE, dest)
    return dest


def heard(text: str, speech: np.ndarray, *, ok: bool = True, unsure: bool = False,
          denoised: bool = False) -> SimpleNamespace:  # fmt: skip
    """A transcript as the recogniser gives it (`agent.voice.Transcript`'s fields used)."""
    return SimpleNamespace(text=text, ok=ok, unsure=unsure, denoised=denoised, speech=speech)


@pytest.fixture(scope="module")
def commands() -> list[tuple[str, np.ndarray]]:
    """Sentences as the recogniser would have cut them out: en+m3 speaking."""
    from agent.voice.recognizer import speech_span

    n = max(usage.FIRST_SOLVE, 8 + usage.RESOLVE_EVERY) + 4
    texts = adapt.enrolment_prompts(KNOWN, OWNERS, "Anna", n=n, seed=5)
    return [(t, speech_span(spoken(t, speed=140 + 3 * i, seed=i))) for i, t in enumerate(texts)]


# -- the statistics ----------------------------------------------------------------------------
def test_statistics_survive_bytes_and_refuse_garbage() -> None:
    rng = np.random.default_rng(0)
    empty = adapt.Statistics.empty()
    s = adapt.Statistics(rng.normal(size=empty.g.shape), rng.normal(size=empty.k.shape), 700, 3)
    back = adapt.Statistics.from_bytes(s.to_bytes())
    assert np.array_equal(back.g, s.g) and np.array_equal(back.k, s.k)
    assert (back.frames, back.utterances) == (700, 3)
    total = back + s
    assert (total.frames, total.utterances) == (1400, 6)
    assert np.allclose(total.g, 2 * s.g)
    assert len(s.to_bytes()) < 100_000, "a few tens of KB, whatever the number of commands"
    bad_shape = adapt.Statistics(np.zeros((3, 13, 14, 13)), empty.k, 1, 1).to_bytes()
    inf = adapt.Statistics(empty.g + np.inf, empty.k, 1, 1).to_bytes()
    import io

    npy = io.BytesIO()
    np.save(npy, np.zeros(3))  # a single array, not the archive
    words = io.BytesIO()
    np.savez(words, version=1, g=np.full(empty.g.shape, "x"), k=empty.k, counts=np.array([1, 1]))
    for data in (b"", b"garbage", s.to_bytes()[:1000], bad_shape, inf, npy.getvalue(),
                 words.getvalue()):  # fmt: skip
        with pytest.raises(ValueError, match="adaptation statistics"):
            adapt.Statistics.from_bytes(data)
    with pytest.raises(adapt.AdaptationError):
        adapt.Statistics.empty().solve()  # no frames: nothing to solve from
    with pytest.raises(adapt.AdaptationError, match="no usable transform"):
        adapt.Statistics(empty.g, empty.k, 10_000, 9).solve()  # all zeros: singular


def test_statistics_that_would_take_all_the_memory_are_refused_unread() -> None:
    """Found by fuzzing: a 5 KB archive whose header declares 10**13 numbers made numpy ask
    for 73 TiB; a small archive can unpack to gigabytes; 1e308 passed every check and solved
    to NaN."""
    import io
    import zipfile

    from numpy.lib import format as npy

    empty = adapt.Statistics.empty()

    def archive(**arrays: bytes) -> bytes:
        members = {"version": np.array(1), "g": empty.g, "k": empty.k,
                   "counts": np.array([900, 3])}  # fmt: skip
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
            for name, value in members.items():
                if name in arrays:
                    zf.writestr(f"{name}.npy", arrays[name])
                    continue
                one = io.BytesIO()
                np.save(one, value)
                zf.writestr(f"{name}.npy", one.getvalue())
        return buf.getvalue()

    assert adapt.Statistics.from_bytes(archive()).frames == 900
    header = io.BytesIO()
    npy.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False,
                                        "shape": (10**13,)})  # fmt: skip
    huge = io.BytesIO()
    np.save(huge, np.zeros(3_000_000))  # 24 MB unpacked, a few KB packed
    absurd = io.BytesIO()
    np.save(absurd, empty.g + 1e308)
    bare = io.BytesIO()  # not an archive: one .npy, its header declaring 3e9 numbers
    npy.write_array_header_1_0(bare, {"descr": "<f8", "fortran_order": False,
                                      "shape": (3 * 10**9,)})  # fmt: skip
    for data in (archive(g=header.getvalue() + bytes(64)), archive(g=huge.getvalue()),
                 archive(g=absurd.getvalue()), b"\x93NUMPY" + bare.getvalue()[6:]):  # fmt: skip
        with pytest.raises(ValueError, match="adaptation statistics"):
            adapt.Statistics.from_bytes(data)


@needs_espeak
def test_statistics_of_commands_add_up_to_the_enrolment_s(commands) -> None:
    """The transform solved from per-utterance statistics summed is the one an enrolment
    solves from the same recordings at once."""
    some = commands[:6]
    stats = [adapt.utterance_statistics(pcm, t) for t, pcm in some]
    assert all(s is not None for s in stats)
    total = stats[0]
    for s in stats[1:]:
        total = total + s  # type: ignore[operator]
    assert total is not None and total.utterances == 6
    at_once = adapt._estimate(some, adapt.PRIOR)
    assert total.frames == at_once.statistics.frames
    assert np.allclose(total.g, at_once.statistics.g) and np.allclose(total.k, at_once.statistics.k)
    assert total.solve() == at_once.mllr
    assert adapt.utterance_statistics(some[0][1], "") is None
    assert adapt.utterance_statistics(np.zeros(100, np.int16), "get my wallet") is None


def voice_statistics(w: np.ndarray, frames: int, rng: np.random.Generator) -> adapt.Statistics:
    """Statistics of `frames` frames of speech whose best transform is `w` ([streams, 13, 14]:
    each row's A and b), as a command's would be: G per row positive definite, k = G w."""
    empty = adapt.Statistics.empty()
    m = rng.normal(size=empty.g.shape)
    g = frames * (m @ m.swapaxes(-1, -2) + m.shape[-1] * np.eye(m.shape[-1])) / 100
    return adapt.Statistics(g, np.einsum("fiab,fib->fia", g, w), frames, 1)


def transform(s: adapt.Statistics) -> np.ndarray:
    return np.array([[np.append(a[i], b[i]) for i in range(len(b))]
                     for a, b in adapt._solve(s.g, s.k, 0.0)])  # fmt: skip


def test_old_speech_fades_once_the_statistics_are_full() -> None:
    """Until the statistics hold `limit` frames they are plain sums (all an enrolment and the
    benchmark's 30 commands per voice ever reach); after that each command weighs the old
    down by its length, so a voice that changed is followed instead of averaged in."""
    rng = np.random.default_rng(3)
    shape = adapt.Statistics.empty().k.shape
    before, after = rng.normal(size=shape), rng.normal(size=shape)  # a voice, then a changed one
    limit, n = 4000, 200
    faded = summed = None
    for i in range(100):  # 20,000 frames of the first voice: 5 x the limit
        s = voice_statistics(before, n, rng)
        faded, summed = usage._plus(faded, s, limit), usage._plus(summed, s, 10**9)
        assert faded.frames <= limit
        if (i + 1) * n <= limit:
            assert np.array_equal(faded.g, summed.g), "nothing is forgotten before it is full"
    assert np.allclose(transform(faded), before) and faded.frames == limit
    for _ in range(60):  # then 3 x the limit of the changed voice
        s = voice_statistics(after, n, rng)
        faded, summed = usage._plus(faded, s, limit), usage._plus(summed, s, 10**9)
    assert faded is not None and summed is not None and faded.utterances == 160
    gap = np.linalg.norm(after - before)
    assert np.linalg.norm(transform(faded) - after) < 0.1 * gap, "it follows the new voice"
    assert np.linalg.norm(transform(summed) - after) > 0.3 * gap, "sums alone stay between"
    half = faded.scaled(0.5)
    assert np.allclose(half.g, faded.g / 2) and half.frames == limit // 2
    assert np.allclose(transform(half), transform(faded)), "scaling alone changes no transform"
    with pytest.raises(ValueError, match="0 to 1"):
        faded.scaled(1.5)


def fit(dec, pcm: np.ndarray, text: str) -> float | None:
    """The mean acoustic score per frame of `text` aligned to `pcm` (None: no alignment)."""
    try:
        return adapt._align_states(dec, pcm, text)[1]
    except RuntimeError:
        return None


# -- learning from use -------------------------------------------------------------------------
@needs_espeak
def test_commands_make_a_profile_that_fits_the_voice_better(
    mem_dir: Path, commands, capsys
) -> None:
    learn, held_out = commands[: usage.FIRST_SOLVE], commands[usage.FIRST_SOLVE :]
    with Memory.open(mem_dir) as mem:
        anna = mem.get_user("Anna")
        for i, (text, pcm) in enumerate(learn[:-1]):
            got = usage.learn_from(mem, "Anna", heard(text, pcm), np.random.default_rng(i))
            assert got is not None and got.commands == i + 1 and not got.updated
            assert got.message() is None
        assert mem.voice_profile(anna.id) is None, f"no profile before {usage.FIRST_SOLVE}"
        text, pcm = learn[-1]
        got = usage.learn_from(mem, "anna", heard(text, pcm))  # names as people type them
        assert got is not None and got.updated and got.commands == usage.FIRST_SOLVE
        assert "Anna's voice" in str(got.message())
        profile = mem.voice_profile(anna.id)
        assert profile is not None and profile.info["source"] == "use"
        assert profile.info["commands"] == usage.FIRST_SOLVE
        record = mem.voice_learning(anna.id)
        assert record is not None and record.solved_at == usage.FIRST_SOLVE
        paths = [mem.voice_profile_path(anna.id, d) for d in (False, True)]
        assert all(p is not None for p in paths)
        for p in paths:
            adapt.check_mllr(p.read_text())  # type: ignore[union-attr]
        assert mem.check() == []
        # sentences it never learned from are more likely with the profile than without
        before, after = adapt._aligner(), adapt._aligner(str(paths[0]))
        fits = [(fit(before, pcm, t), fit(after, pcm, t)) for t, pcm in held_out]
        fits = [(b, a) for b, a in fits if b is not None and a is not None]
        assert len(fits) >= 2, "the held-out sentences align"
        assert np.mean([a for _b, a in fits]) > np.mean([b for b, _a in fits])
        # the next solve comes RESOLVE_EVERY commands later, not at each one
        text, pcm = held_out[0]
        got = usage.learn_from(mem, "Anna", heard(text, pcm))
        assert got is not None and not got.updated
        assert mem.voice_profile(anna.id) == profile
    assert main(["voice", "status", "--memory", str(mem_dir)]) == 0
    line = capsys.readouterr().out.strip()
    assert f"from use ({usage.FIRST_SOLVE} commands)" in line, line
    assert f"; learned from {usage.FIRST_SOLVE + 1} commands" in line


@needs_espeak
def test_what_is_not_clear_or_not_wanted_is_not_learned(mem_dir: Path, commands) -> None:
    text, pcm = commands[0]
    with Memory.open(mem_dir) as mem:
        anna = mem.get_user("Anna")
        for t in (heard(text, pcm, unsure=True), heard(text, pcm, ok=False),
                  SimpleNamespace(text=text, ok=True, unsure=False, denoised=False)):  # fmt: skip
            assert usage.learn_from(mem, "Anna", t) is None
        assert usage.learn_from(mem, "Nobody", heard(text, pcm)) is None
        assert usage.learn_from(mem, None, heard(text, pcm)) is None
        assert usage.learn_from(None, "Anna", heard(text, pcm)) is None
        assert (
            usage.learn_from(mem, "Anna", heard("fetch my passport", pcm[:300])) is None
        )  # too short
        assert mem.voice_learning(anna.id) is None, "nothing stored for any of them"
        assert usage.set_learning(mem, anna.id, False)
        assert not usage.set_learning(mem, anna.id, False)
        assert usage.learn_from(mem, "Anna", heard(text, pcm)) is None
        record = mem.voice_learning(anna.id)
        assert record is not None and not record.enabled and record.commands == 0
        assert usage.set_learning(mem, anna.id, True)
        got = usage.learn_from(mem, "Anna", heard(text, pcm, denoised=True))
        assert got is not None and got.commands == 1
        record = mem.voice_learning(anna.id)
        assert record is not None and record.statistics is None, "denoised: the noisy side only"
        assert record.denoised_statistics is not None
        # forgetting deletes what was learned and keeps the switch
        usage.set_learning(mem, anna.id, False)
        assert mem.delete_voice_profile(anna.id)
        record = mem.voice_learning(anna.id)
        assert record is not None and not record.enabled
        assert (record.commands, record.denoised_statistics) == (0, None)
        assert not mem.delete_voice_profile(anna.id)


@needs_espeak
def test_damaged_statistics_start_again_and_a_failure_loses_no_command(
    mem_dir: Path, commands, caplog, monkeypatch
) -> None:
    text, pcm = commands[0]
    with Memory.open(mem_dir) as mem:
        anna = mem.get_user("Anna")
        mem.update_voice_learning(
            anna.id, lambda r: dataclasses.replace(r, commands=3, statistics=b"damaged")
        )
        got = usage.learn_from(mem, "Anna", heard(text, pcm))
        assert got is not None and got.commands == 1, "the counts start again with the sums"
        assert "unusable" in caplog.text
        record = mem.voice_learning(anna.id)
        assert record is not None and record.statistics is not None
        assert adapt.Statistics.from_bytes(record.statistics).utterances == 1
        assert (record.solved_at, record.from_enrolment) == (0, False)

        def broken(*_a, **_k):
            raise RuntimeError("the aligner broke")

        monkeypatch.setattr(adapt, "utterance_statistics", broken)
        assert usage.learn_quietly(mem, "Anna", heard(text, pcm)) is None
        assert "could not learn" in caplog.text
        assert mem.voice_learning(anna.id).commands == 1  # type: ignore[union-attr]
    with Memory.open(mem_dir) as mem, pytest.raises(ValueError, match="whole number"):
        mem.update_voice_learning(
            mem.get_user("Anna").id, lambda r: dataclasses.replace(r, commands=-1)
        )


@needs_espeak
def test_an_enrolment_is_added_to_not_replaced(mem_dir: Path, commands) -> None:
    enrolment, later = commands[:8], commands[8:]
    made = adapt.adapt(enrolment)
    assert made.statistics is not None and made.denoised_statistics is not None
    with Memory.open(mem_dir) as mem:
        anna = mem.get_user("Anna")
        with mem.transaction():
            mem.set_voice_profile(anna.id, made.mllr.encode(), made.summary(),
                                  str(made.denoised_mllr).encode())  # fmt: skip
            usage.start_from_enrolment(mem, anna.id, made)
        record = mem.voice_learning(anna.id)
        assert record is not None and record.from_enrolment and record.commands == 0
        updated = []
        for t, p in later:  # one that cannot be aligned counts for nothing
            got = usage.learn_from(mem, "Anna", heard(t, p))
            if got is not None:
                updated.append(got.updated)
            if len(updated) == usage.RESOLVE_EVERY:
                break
        assert updated == [False] * (usage.RESOLVE_EVERY - 1) + [True], "solved after 10, not 20"
        assert got is not None and "from the enrolment and 10 commands" in str(got.message())
        profile = mem.voice_profile(anna.id)
        assert profile is not None and profile.info["source"] == "enrolment and use"
        stats = adapt.Statistics.from_bytes(mem.voice_learning(anna.id).statistics)  # type: ignore[arg-type, union-attr]
        assert stats.utterances == made.recordings + usage.RESOLVE_EVERY


@needs_espeak
def test_a_full_profile_keeps_its_size_and_says_so(
    mem_dir: Path, commands, monkeypatch, capsys
) -> None:
    """Through `learn_from` and the memory: the stored statistics stop growing at
    `REMEMBER_FRAMES`, the profile is still solved from them, `pga voice status` says the
    latest speech counts most."""
    monkeypatch.setattr(usage, "REMEMBER_FRAMES", 1000)  # about five commands
    with Memory.open(mem_dir) as mem:
        anna = mem.get_user("Anna")
        learned = [usage.learn_from(mem, "Anna", heard(t, p), np.random.default_rng(i))
                   for i, (t, p) in enumerate(commands[: usage.FIRST_SOLVE])]  # fmt: skip
        assert learned[-1] is not None and learned[-1].updated
        record = mem.voice_learning(anna.id)
        assert record is not None and usage.fading(record)
        for blob in (record.statistics, record.denoised_statistics):
            stats = adapt.Statistics.from_bytes(blob)  # type: ignore[arg-type]
            assert 999 <= stats.frames <= 1000 and stats.utterances > 5
        assert mem.voice_profile(anna.id) is not None
    assert main(["voice", "status", "--memory", str(mem_dir)]) == 0
    assert "(the last 10 s of speech count most)" in capsys.readouterr().out
    monkeypatch.setattr(usage, "REMEMBER_FRAMES", 10**6)
    assert not usage.fading(record)
    assert not usage.fading(dataclasses.replace(record, statistics=b"damaged"))


# -- where commands are heard, and the command line --------------------------------------------
def test_push_to_talk_and_remote_audio_learn_after_the_command(monkeypatch) -> None:
    from agent.remote import server as remote
    from tui.voice import PushToTalk

    learned: list = []
    clear = SimpleNamespace(text="get my wallet", ok=True, unsure=False)
    unsure = SimpleNamespace(text="bring me my wallet", ok=True, unsure=True)

    def learn_from_use(memory, speaker, t, confirmed=False):
        learned.append((memory, speaker, t.text, confirmed))
        return "(I now know Kim's voice a little better)"

    voice = SimpleNamespace(transcribe=lambda audio, sample_rate, memory=None, speaker=None:
                            clear, learn_from_use=learn_from_use)  # fmt: skip
    ptt = PushToTalk(voice, None)
    assert ptt.take_heard() is None, "nothing heard yet"
    ptt.hear(np.zeros(10, np.int16), [], "MEM", "Kim")
    assert ptt.take_heard() is clear and ptt.take_heard() is None, "once"
    assert ptt.learn("MEM", "Kim", clear) == "(I now know Kim's voice a little better)"
    assert learned == [("MEM", "Kim", "get my wallet", False)]
    ptt.learn("MEM", "Kim", unsure, confirmed=True)
    assert learned[-1] == ("MEM", "Kim", "bring me my wallet", True)
    assert ptt.learn(None, "Kim", clear) is None and ptt.learn("MEM", None, clear) is None

    import agent.voice

    monkeypatch.setattr(agent.voice, "learn_from_use", learn_from_use)
    confirmed: list = [None]
    dialogue = SimpleNamespace(take_heard_confirmed=lambda: confirmed.pop() if confirmed else None)
    server = remote.RemoteServer(
        SimpleNamespace(memory="MEM", dialogue=dialogue), remote.ServeConfig()
    )
    learned.clear()
    server._learn("Kim", clear)
    assert learned == [("MEM", "Kim", "get my wallet", False)]
    server._learn("Kim", unsure)  # asked about: kept for Kim's next request
    assert len(learned) == 1
    confirmed.append("Bring me my  wallet")  # Kim's next request said yes to it
    server._learn("Kim", None)
    assert learned[-1] == ("MEM", "Kim", "bring me my wallet", True)
    server._learn("Kim", unsure)
    confirmed.append(None)  # answered no: nothing confirmed
    server._learn("Kim", None)
    assert len(learned) == 2 and server._awaiting_yes == {}


class _Chat:
    """Just enough of the chat for its push-to-talk bookkeeping (`tui.workers.ChatWorkers`):
    a dialogue whose turns say what they confirmed and who is speaking after them."""

    def __init__(self) -> None:
        from tui.workers import ChatWorkers

        self.learned: list = []
        self.notes: list = []
        self.confirmed: str | None = None
        self.dialogue = SimpleNamespace(speaker="Kim", take_heard_confirmed=self._take)
        self.service = SimpleNamespace(dialogue=self.dialogue)
        self.post_message = lambda m: self.notes.append(m)
        self._heard = None
        self._awaiting_yes = ()
        self.ptt = SimpleNamespace(
            take_heard=lambda: self.next_heard,
            learn=self._learn,
        )
        self.next_heard = None
        self._keep = lambda: ChatWorkers._keep_heard(self, self.ptt, "MEM", "Kim")  # type: ignore[arg-type]
        self._after = lambda text, unsure, confirmed=None, speaker="Kim": self._turn(
            ChatWorkers._learn_after_turn, text, unsure, confirmed, speaker
        )

    def _learn(self, memory, who, t, confirmed=False) -> None:
        if confirmed or not t.unsure:  # as `agent.voice.usage.learn_from` decides
            self.learned.append((who, t.text, confirmed))

    def _take(self) -> str | None:
        words, self.confirmed = self.confirmed, None
        return words

    def _turn(self, fn, text, unsure, confirmed, speaker) -> None:
        self.confirmed, self.dialogue.speaker = confirmed, speaker
        fn(self, text, unsure)

    def talk(self, text: str, unsure: bool = False, ok: bool = True) -> None:
        self.next_heard = SimpleNamespace(text=text, ok=ok, unsure=unsure)
        self._keep()


def test_the_chat_learns_after_the_turn_and_from_a_spoken_yes() -> None:
    chat = _Chat()
    chat.talk("get my wallet")
    chat._after("get my wallet", False)
    assert chat.learned == [("Kim", "get my wallet", False)]
    # heard unsurely, asked about; the "yes" is heard unsurely too, and confirms it
    chat.talk("bring me my wallet", unsure=True)
    chat._after("bring me my wallet", True)  # "Did you say …?"
    chat.talk("yes", unsure=True)
    chat._after("yes", True, confirmed="bring me my wallet")
    assert chat.learned[-1] == ("Kim", "bring me my wallet", True)
    assert sum(c for _w, _t, c in chat.learned) == 1
    # answered no: nothing confirmed, and a later yes to other words learns nothing of it
    chat.talk("bring me my keys", unsure=True)
    chat._after("bring me my keys", True)
    chat.talk("no")
    chat._after("no", False)
    assert chat._awaiting_yes == ()
    chat._after("yes", False, confirmed="bring me my keys")
    assert sum(c for _w, _t, c in chat.learned) == 1
    # "this is Bob": the speaker changed in that turn, so it is not Kim's voice to learn
    before = len(chat.learned)
    chat.talk("this is bob")
    chat._after("this is bob", False, speaker="Bob")
    assert len(chat.learned) == before
    # what was heard but not sent (not caught), then a typed turn: nothing learned
    chat.talk("get my phone", ok=False)
    chat._after("where is my phone", False, speaker="Kim")
    assert len(chat.learned) == before


def test_learning_is_switched_off_and_on_from_the_command_line(mem_dir: Path, capsys) -> None:
    with pytest.raises(SystemExit):
        main(["voice", "learning", "--help"])
    said = " ".join(capsys.readouterr().out.split())
    want = f"after {usage.FIRST_SOLVE} commands, then every {usage.RESOLVE_EVERY}, the profile"
    assert want in said, "the help's numbers are the code's"
    assert f"The last {usage.REMEMBER_FRAMES // 100} s of speech count most" in said
    base = ["voice", "learning", "--memory", str(mem_dir)]
    assert main([*base, "--user", "Anna", "off"]) == 0
    assert "No longer learning Anna's voice" in capsys.readouterr().out
    assert main([*base, "--user", "Anna", "off"]) == 0
    assert "Already not learning" in capsys.readouterr().out
    assert main(["voice", "status", "--memory", str(mem_dir)]) == 0
    assert "Anna: no profile yet; not learning from use now" in capsys.readouterr().out
    assert main([*base, "--user", "Anna", "on"]) == 0
    assert "Learning Anna's voice" in capsys.readouterr().out
    assert main([*base, "--user", "Nobody", "on"]) == 2
    err = capsys.readouterr().err
    assert "Nobody is not in this memory" in err and "--add-user" not in err, "none to offer"
    assert main([*base, "--user", "Anna", "OFF"]) == 0  # as people type it
    assert "No longer learning" in capsys.readouterr().out
    assert main([*base, "--user", "Anna", "on"]) == 0
    with pytest.raises(SystemExit) as refused:
        main([*base, "--user", "Anna", "maybe"])
    assert refused.value.code == 2
    with Memory.open(mem_dir) as mem:
        anna = mem.get_user("Anna").id
        record = mem.voice_learning(anna)
        assert record is not None and record.enabled
        mem.update_voice_learning(anna, lambda r: dataclasses.replace(r, commands=3))
    forget = ["voice", "forget", "--user", "Anna", "--memory", str(mem_dir)]
    assert main(forget) == 0
    assert "had no voice profile yet; deleted what had been learned" in capsys.readouterr().out
    assert main(forget) == 0
    assert "Anna has no voice profile" in capsys.readouterr().out
    assert main([*forget[:3], "Anan", *forget[4:]]) == 2  # a typo: refused, not "done"
    err = capsys.readouterr().err
    assert "Anan is not in this memory (it knows: " in err and "Anna" in err


def test_the_words_confirmed_are_compared_as_words() -> None:
    assert usage.same_words("Bring me my  wallet", "bring me my wallet")
    assert not usage.same_words("bring me my keys", "bring me my wallet")
    assert not usage.same_words(None, "bring me my wallet")


def test_an_enrolment_without_statistics_is_replaced_only_after_as_many_commands() -> None:
    """A profile enrolled before profiles grew from use kept no statistics: commands replace
    it only once there are as many as an enrolment reads."""
    from agent.voice.adapt import N_PROMPTS

    record = SimpleNamespace(from_enrolment=False, commands=usage.FIRST_SOLVE, solved_at=0)
    assert usage.due(record)
    assert not usage.due(record, replaces_enrolment=True)
    record.commands = max(usage.FIRST_SOLVE, N_PROMPTS)
    assert usage.due(record, replaces_enrolment=True)
    enrolled = SimpleNamespace(from_enrolment=True, commands=usage.RESOLVE_EVERY, solved_at=0)
    assert usage.due(enrolled, replaces_enrolment=True)
    enrolled.solved_at = usage.RESOLVE_EVERY
    assert not usage.due(enrolled)


def test_pga_say_audio_learns_for_the_user_it_names_after_the_replies(monkeypatch, capsys) -> None:
    import agent.voice
    from agent.talk_cli import _learn_voice

    learned: list = []
    monkeypatch.setattr(agent.voice, "learn_from_use",
                        lambda m, who, t: learned.append((m, who)) or "(better now)")  # fmt: skip
    svc = SimpleNamespace(memory="MEM", dialogue=SimpleNamespace(speaker="Kim"))
    _learn_voice(svc, "kim", SimpleNamespace(text="get my wallet"))
    assert learned == [("MEM", "kim")] and "(better now)" in capsys.readouterr().out
    svc.dialogue.speaker = "Bob"  # "this is Bob": not Kim's voice to learn
    _learn_voice(svc, "Kim", SimpleNamespace(text="this is bob"))
    assert len(learned) == 1
