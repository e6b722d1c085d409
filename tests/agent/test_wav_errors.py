"""A WAV file that cannot be used is refused naming the file and saying why (never an empty
reason), for `pga say --audio`, `pga remote say --audio` and `pga voice enrol`."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agent.voice.audio import AudioError, read_wav, to_wav_bytes


@pytest.mark.parametrize(
    ("data", "why"),
    [
        (b"RIFF", "it ends before its header does"),  # cut off: a bare EOFError inside
        (b"RIFF\x10\x00\x00\x00WAVEfmt ", "fmt chunk and/or data chunk missing"),
        (b"\x00\x01" * 500, "file does not start with RIFF id"),
        (b"RIFF1234WAVEjunkjunk", "a chunk runs past the end of the file"),  # a bare RuntimeError
    ],
    ids=["cut-off", "no-chunks", "not-riff", "chunk-past-end"],
)
def test_a_bad_wav_names_the_file_and_the_reason(tmp_path: Path, data: bytes, why: str) -> None:
    wav = tmp_path / "trunc.wav"
    wav.write_bytes(data)
    with pytest.raises(AudioError) as exc:
        read_wav(wav)
    message = str(exc.value)
    assert str(wav) in message and f"not a PCM WAV file ({why})" in message
    assert "()" not in message


def test_a_missing_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(AudioError, match=r"cannot read .*nonexist\.wav: No such file"):
        read_wav(tmp_path / "nonexist.wav")


def test_a_good_wav_still_reads(tmp_path: Path) -> None:
    wav = tmp_path / "ok.wav"
    wav.write_bytes(to_wav_bytes((1000 * np.sin(np.arange(1600) / 5)).astype(np.int16)))
    assert len(read_wav(wav)) == 1600


def test_a_bad_wav_sent_to_the_remote_server_is_a_clear_bad_request() -> None:
    """The server decodes the bytes it was sent: the refusal says why, and names no
    temporary file (it used to write one and show its name)."""
    from agent.remote.errors import BadRequest
    from agent.remote.server import transcribe_with_voice

    with pytest.raises(BadRequest) as exc:
        transcribe_with_voice(b"RIFF\x10\x00\x00\x00WAVEfmt ")
    message = str(exc.value)
    assert "the audio cannot be used: not a PCM WAV file" in message
    assert "/tmp" not in message and "cannot use" not in message  # no file name


def _with(header_field: str, value: int) -> bytes:
    import struct

    data = bytearray(to_wav_bytes(np.zeros(1600, dtype=np.int16)))
    offset, fmt = {"channels": (22, "<H"), "rate": (24, "<I")}[header_field]
    struct.pack_into(fmt, data, offset, value)
    return bytes(data)


@pytest.mark.parametrize(
    ("field", "value", "why"),
    [("rate", 1, "a WAV at 1 Hz; 8000-192000 Hz expected"),
     ("rate", 0, "a WAV at 0 Hz"), ("rate", 2**31 - 1, "Hz expected"),
     ("channels", 0, "channels"), ("channels", 300, "a WAV with 300 channels; 1 to 8")],
)  # fmt: skip
def test_a_made_up_header_is_refused_before_anything_is_built(
    tmp_path: Path, field: str, value: int, why: str
) -> None:
    """A 1 Hz "rate" used to make the resampler build 16,000 samples for each one sent: a
    request of 1 MB to the remote server took all the memory there was."""
    wav = tmp_path / "made-up.wav"
    wav.write_bytes(_with(field, value))
    with pytest.raises(AudioError, match=why):
        read_wav(wav)


def test_damaged_wavs_are_refused_with_an_audio_error_only() -> None:
    """Headers damaged at random (a seeded few hundred): each one reads, or is refused with
    an AudioError; nothing else escapes, nothing huge is built."""
    import random

    from agent.voice.audio import from_wav_bytes

    good = to_wav_bytes(np.arange(16000, dtype=np.int16))
    rng = random.Random(0)
    for _ in range(600):
        data = bytearray(good[: rng.randint(0, 400)])
        for _ in range(rng.randint(1, 6)):
            if data:
                data[rng.randrange(min(len(data), 60))] = rng.randrange(256)
        try:
            out = from_wav_bytes(bytes(data))
        except AudioError as exc:
            assert str(exc)
        else:
            assert out.dtype == np.int16 and len(out) < 200_000


def test_a_wav_at_an_odd_rate_is_resampled_without_a_huge_filter(tmp_path: Path) -> None:
    """191,999 Hz shares no factor with 16 kHz: the polyphase filter took 285 MB."""
    from agent.voice.audio import resample

    one_second = (1000 * np.sin(np.arange(191_999) / 7)).astype(np.int16)
    assert len(resample(one_second, 191_999)) == 16_000
    assert len(resample(one_second[:44_100], 44_100)) == 16_000  # the usual rates as before
