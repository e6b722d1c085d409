"""Audio in memory: int16 mono arrays at the recogniser's rate, WAV files, and speech made with
espeak-ng (the tests' and the benchmark's voices; also what `speak` plays).

Everything here is numpy and subprocesses; nothing is downloaded.
"""

from __future__ import annotations

import io
import shutil
import subprocess
import wave
from pathlib import Path

import numpy as np

from skills.errors import PgaError

SAMPLE_RATE = 16_000  # [Hz] what pocketsphinx's en-us acoustic model expects
ESPEAK_TIMEOUT_S = 30.0


class AudioError(PgaError):
    """A WAV file that cannot be read, or espeak-ng missing."""


def snr_db(audio: np.ndarray, frame: int = 400) -> float:
    """Signal-to-noise ratio [dB] of an utterance with its quiet pre-roll and tail: the mean
    power of the loudest half of its 25 ms frames over that of the quietest fifth."""
    x = np.asarray(audio, dtype=np.float64).reshape(-1)
    n = len(x) // frame
    if n < 5:
        return float("inf")
    power = np.sort(np.mean(x[: n * frame].reshape(n, frame) ** 2, axis=1))
    noise = max(float(np.mean(power[: max(1, n // 5)])), 1e-3)
    speech = float(np.mean(power[n // 2 :]))
    return 10.0 * np.log10(max(speech - noise, 1e-3) / noise)


_NPERSEG, _NOVERLAP = 400, 240  # the subtraction's STFT: 25 ms frames every 10 ms
_HOP = _NPERSEG - _NOVERLAP


def noise_spectrum(audio: np.ndarray) -> np.ndarray | None:
    """The steady noise under an utterance: the mean power spectrum of the quietest fifth of
    its frames (the pre-roll and tail); None for a clip too short to tell."""
    from scipy.signal import stft

    x = np.asarray(audio, dtype=np.float64).reshape(-1)
    if len(x) < 2000:
        return None
    _, _, z = stft(x, fs=SAMPLE_RATE, nperseg=_NPERSEG, noverlap=_NOVERLAP)
    power = np.abs(z) ** 2
    energy = power.sum(axis=0)
    return np.asarray(power[:, energy <= np.percentile(energy, 20)].mean(axis=1, keepdims=True))


def suppress_noise(
    audio: np.ndarray, over: float = 1.5, floor: float = 0.2, noise: np.ndarray | None = None
) -> np.ndarray:
    """Spectral subtraction of steady noise: the noise spectrum (`noise_spectrum` of the clip
    itself unless given) is subtracted `over` times from each frame's power spectrum, never
    below `floor` of it (so the speech keeps its shape)."""
    from scipy.signal import istft, stft

    x = np.asarray(audio, dtype=np.float64).reshape(-1)
    if noise is None:
        noise = noise_spectrum(x)
    if noise is None or not len(x):  # too short to tell the noise from the speech
        return np.asarray(audio, dtype=np.int16)
    n = len(x)
    if n < _NPERSEG:  # shorter than a frame: padded with silence, as the transform pads ends
        x = np.concatenate([x, np.zeros(_NPERSEG - n)])
    _, _, z = stft(x, fs=SAMPLE_RATE, nperseg=_NPERSEG, noverlap=_NOVERLAP)
    power = np.abs(z) ** 2
    gain = np.maximum(1.0 - over * noise / np.maximum(power, 1e-12), floor)
    _, y = istft(np.sqrt(gain) * z, fs=SAMPLE_RATE, nperseg=_NPERSEG, noverlap=_NOVERLAP)
    return np.clip(np.round(y[:n]), -32768, 32767).astype(np.int16)


class NoiseSuppressor:
    """`suppress_noise` with a fixed noise spectrum over audio that arrives in pieces.

    `push(audio)` returns the samples now final: each output sample depends only on the STFT
    frames around it, so all but the last frame's worth are what `suppress_noise` over the whole
    would give; `flush()` returns the rest. Only the last few frames are transformed again on
    each push.
    """

    def __init__(self, noise: np.ndarray, over: float, floor: float) -> None:
        self._noise, self._over, self._floor = noise, over, floor
        self._audio = np.zeros(0, dtype=np.int16)
        self._done = 0  # samples returned so far

    def push(self, audio: np.ndarray) -> np.ndarray:
        self._audio = np.concatenate([self._audio, np.asarray(audio, dtype=np.int16).ravel()])
        return self._upto(len(self._audio) - _NPERSEG)

    def flush(self) -> np.ndarray:
        return self._upto(len(self._audio))

    def _upto(self, end: int) -> np.ndarray:
        if end <= self._done:
            return np.zeros(0, dtype=np.int16)
        # restart the transform a whole number of hops back, a frame before what is not done:
        # the samples after its first frame are those of the whole clip's transform
        start = max(0, (self._done - _NPERSEG) // _HOP * _HOP)
        y = suppress_noise(self._audio[start:], self._over, self._floor, self._noise)
        out = y[self._done - start : end - start]
        self._done = end
        return out


def resample(audio: np.ndarray, rate: int, target: int = SAMPLE_RATE) -> np.ndarray:
    """int16 mono at `rate` -> int16 mono at `target` (polyphase filter, no aliasing)."""
    if rate == target:
        return audio.astype(np.int16, copy=False)
    from math import gcd

    from scipy.signal import resample_poly

    g = gcd(rate, target)
    up, down = target // g, rate // g
    if max(up, down) > 1000:  # an odd rate (191,999 Hz): the polyphase filter would be
        # hundreds of MB; the FFT resampler needs only the clip
        from scipy.signal import resample as fft_resample

        out = fft_resample(audio.astype(np.float64), round(len(audio) * target / rate))
    else:
        out = resample_poly(audio.astype(np.float64), up, down)
    return np.clip(np.round(out), -32768, 32767).astype(np.int16)


def from_wav_bytes(data: bytes) -> np.ndarray:
    """A PCM WAV (any rate, mono or stereo, 8/16/32 bit) -> int16 mono at SAMPLE_RATE."""
    try:
        with wave.open(io.BytesIO(data), "rb") as w:
            rate, channels, width = w.getframerate(), w.getnchannels(), w.getsampwidth()
            frames = w.readframes(w.getnframes())
    except (wave.Error, EOFError, RuntimeError, ValueError, OverflowError) as exc:
        # a cut-off file: a bare EOFError; a chunk size past its end: wave's bare RuntimeError
        why = str(exc) or (
            "it ends before its header does" if isinstance(exc, EOFError)
            else "a chunk runs past the end of the file"
        )  # fmt: skip
        raise AudioError(
            f"not a PCM WAV file ({why}); convert it with: sox in.x -b 16 out.wav"
        ) from None
    dtype = {1: np.uint8, 2: np.int16, 4: np.int32}.get(width)
    if dtype is None:
        raise AudioError(f"{8 * width}-bit WAV is not supported; use 16-bit PCM")
    # a damaged or made-up header must not make the resampler build gigabytes (a 1 Hz "rate"
    # is 16,000 samples out for each one in)
    if not MIN_RATE <= rate <= MAX_RATE:
        raise AudioError(f"a WAV at {rate} Hz; {MIN_RATE}-{MAX_RATE} Hz expected "
                         f"(convert it with: sox in.wav -r 16000 out.wav)")  # fmt: skip
    if not 1 <= channels <= MAX_CHANNELS:
        raise AudioError(f"a WAV with {channels} channels; 1 to {MAX_CHANNELS} expected")
    frames = frames[: len(frames) // (width * channels) * (width * channels)]  # whole frames
    x = np.frombuffer(frames, dtype=dtype).astype(np.float64)
    if width == 1:
        x = (x - 128.0) * 256.0
    elif width == 4:
        x = x / 65536.0
    if channels > 1:
        x = x.reshape(-1, channels).mean(axis=1)
    return resample(np.clip(x, -32768, 32767).astype(np.int16), rate)


def read_wav(path: str | Path) -> np.ndarray:
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise AudioError(f"cannot read {path}: {exc.strerror or exc}") from None
    try:
        return from_wav_bytes(data)
    except AudioError as exc:  # say which file
        raise AudioError(f"cannot use {path}: {exc}") from None


def to_wav_bytes(audio: np.ndarray, rate: int = SAMPLE_RATE) -> bytes:
    buf = io.BytesIO()
    with wave.open(buf, "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes(audio.astype(np.int16).tobytes())
    return buf.getvalue()


def espeak_wav(text: str, voice: str = "en-us", speed: int = 160, pitch: int = 50) -> bytes:
    """espeak-ng's WAV (22.05 kHz) for `text`."""
    exe = shutil.which("espeak-ng")
    if exe is None:
        raise AudioError("espeak-ng is not installed: sudo apt-get install espeak-ng")
    try:
        return subprocess.run(
            [exe, "-v", voice, "-s", str(speed), "-p", str(pitch), "--stdout", text],
            capture_output=True,
            timeout=ESPEAK_TIMEOUT_S,
            check=True,
        ).stdout
    except (OSError, subprocess.SubprocessError) as exc:
        raise AudioError(f"espeak-ng failed on {text[:40]!r}: {exc}") from None


def synthesize(text: str, voice: str = "en-us", speed: int = 160, pitch: int = 50) -> np.ndarray:
    """`text` spoken by espeak-ng, int16 mono at SAMPLE_RATE."""
    return from_wav_bytes(espeak_wav(text, voice, speed, pitch))


def speech_power(audio: np.ndarray, floor: float = 100.0) -> float:
    """Mean power of the samples louder than `floor` (the speech, not espeak's pauses)."""
    x = audio.astype(np.float64)
    loud = x[np.abs(x) > floor]
    return float(np.mean((loud if loud.size else x) ** 2)) if x.size else 0.0


def add_noise(
    audio: np.ndarray,
    snr_db: float,
    rng: np.random.Generator,
    noise: np.ndarray | None = None,
) -> np.ndarray:
    """Noise at `snr_db` below the speech power: white Gaussian, or `noise` (unit-variance
    samples, one per sample of `audio`, e.g. `agent.voice.adapt.pink_noise`) scaled to it."""
    scale = np.sqrt(speech_power(audio) / 10 ** (snr_db / 10))
    added = rng.normal(0.0, scale, audio.size) if noise is None else scale * noise
    x = audio.astype(np.float64) + added
    return np.clip(np.round(x), -32768, 32767).astype(np.int16)


MIN_RATE, MAX_RATE = 8_000, 192_000  # [Hz] sample rates a WAV may have
MAX_CHANNELS = 8
QUIET_BEFORE_S, QUIET_AFTER_S = 0.3, 0.45  # the endpointer's pre-roll and quiet tail
LEAST_NOISE = 2.0  # [int16 std] the least a real microphone has


QUIET_DB = 4.0  # [dB] a frame within this of a clip's quietest is quiet


def _frame_levels(audio: np.ndarray, frame: int) -> tuple[np.ndarray, float]:
    """The RMS of each whole `frame` of a clip, and its quietest (at least `LEAST_NOISE`)."""
    x = np.asarray(audio, dtype=np.int16).reshape(-1)
    frames = x[: len(x) // frame * frame].astype(np.float64).reshape(-1, frame)
    rms = np.sqrt((frames * frames).mean(axis=1))
    return rms, max(LEAST_NOISE, float(rms.min())) if rms.size else LEAST_NOISE


def starts_loud(audio: np.ndarray, frames: int = 2, frame: int = 480) -> bool:
    """Whether the first `frames` 30 ms frames are all louder than `QUIET_DB` above the
    clip's quietest: talk already under way when the recording began (a click of a few ms,
    the key itself, fills one frame at most)."""
    rms, level = _frame_levels(audio, frame)
    if rms.size <= frames:
        return True  # too short to have quiet in it
    return bool((rms[:frames] >= level * 10 ** (QUIET_DB / 20)).all())


def quiet_ends(audio: np.ndarray, frame: int = 480) -> tuple[bool, bool, float]:
    """Whether a clip starts quiet (its first `QUIET_BEFORE_S`) and ends quiet (its last
    `QUIET_AFTER_S`) — every 30 ms frame there within `QUIET_DB` of its quietest — and the
    level [int16 std] of that quietest frame (at least `LEAST_NOISE`). A clip too short to
    tell does neither."""
    n_before, n_after = (round(s * SAMPLE_RATE / frame) for s in (QUIET_BEFORE_S, QUIET_AFTER_S))
    rms, level = _frame_levels(audio, frame)
    if rms.size < n_before + n_after:
        return False, False, LEAST_NOISE
    quiet = rms < level * 10 ** (QUIET_DB / 20)
    return bool(quiet[:n_before].all()), bool(quiet[-n_after:].all()), level


def with_quiet_around(audio: np.ndarray) -> np.ndarray:
    """A clip with noise as loud as its own quietest 30 ms put `QUIET_BEFORE_S` before it
    when it does not start quiet, and `QUIET_AFTER_S` after it when it does not end quiet
    (`quiet_ends`). A file cut tight to the speech (a synthesiser's, a sound editor's) leaves
    the endpointer no quiet to learn the floor from: it took the first word for the floor,
    and the search lost that word ("get my wallet" heard as "yeah"). A clip with quiet of
    its own is returned as it is. Seeded, so a clip is always heard the same."""
    x = np.asarray(audio, dtype=np.int16).reshape(-1)
    starts, ends, level = quiet_ends(x)
    if starts and ends:
        return x
    return pad(x, 0.0 if starts else QUIET_BEFORE_S, 0.0 if ends else QUIET_AFTER_S, level,
               np.random.default_rng(0))  # fmt: skip


def pad(audio: np.ndarray, before_s: float, after_s: float, level: float = 0.0,
        rng: np.random.Generator | None = None) -> np.ndarray:  # fmt: skip
    """Silence (or noise of std `level`) around `audio`."""
    rng = rng or np.random.default_rng(0)
    a = (
        rng.normal(0.0, level, int(before_s * SAMPLE_RATE))
        if level
        else np.zeros(int(before_s * SAMPLE_RATE))
    )
    b = (
        rng.normal(0.0, level, int(after_s * SAMPLE_RATE))
        if level
        else np.zeros(int(after_s * SAMPLE_RATE))
    )
    out = np.concatenate([a, audio.astype(np.float64), b])
    return np.clip(np.round(out), -32768, 32767).astype(np.int16)
