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
    ],
    ids=["cut-off", "no-chunks", "not-riff"],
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
