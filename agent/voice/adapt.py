"""Speaker adaptation: the acoustic model fitted to one person's voice from a few sentences.

A person reads `enrolment_prompts` aloud (`pga voice enrol`); `adapt` estimates one affine
transform of the model's Gaussian means (MLLR, mean only, one class, a block per feature stream:
cepstra, deltas, double deltas) that makes the recordings most likely, and returns it in the
file format pocketsphinx loads with its `mllr` option (`RecognizerConfig.mllr`). The bundled
en-us model is used as shipped otherwise; nothing is downloaded, nothing is retrained.

How: each recording is force-aligned to its text down to HMM states (senones) with
pocketsphinx; the features pocketsphinx decodes (13 MFCC with its own noise removal, batch
cepstral mean, deltas) are recomputed here with the same front end (`cepstra`, a port of
pocketsphinx's `fe_sigproc.c` / `fe_noise.c` defaults for this model: 25 filters 130-6800 Hz,
DCT-II, lifter 22); each frame's posterior over its senone's 128 Gaussians per stream gives
the occupancies, and each row of the transform is the weighted least-squares solution of
Leggetter & Woodland (1995) with diagonal covariances. `prior` can pull it towards the
identity (a share of the statistics' own weight); it is 0 by default, since 20 prompts give
some 4,000 frames for 546 numbers (a pull has not been tried on held-out voices). Silence frames
count like speech (the transform is global, and silence carries the microphone too).

A second transform for denoised speech comes from noisy copies of the same recordings (see
`adapt`); a voice profile is the two files (`memory.voices`).
"""

from __future__ import annotations

import math
import struct
import tempfile
import threading
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from agent.voice.audio import SAMPLE_RATE

N_PROMPTS = 20  # sentences a person reads for an enrolment
MIN_RECORDINGS = 5  # fewer aligned recordings than this: no adaptation
MIN_FRAMES = 500  # [10 ms frames] of aligned speech and silence, at least
PRIOR = 0.0  # the pull towards the identity (see `_solve`); none by default
NOISE_SNR_DB = (5.0, 15.0)  # the noisy copies' SNR range (`noisy_copy`)
_DETERMINERS = ("my", "the", "a", "an", "your", "our", "his", "her", "their")
MAX_MISMATCH = 0.5  # a recording heard with more of its words wrong than this is skipped

# the model's front end (feat.params of pocketsphinx's en-us model; fe defaults otherwise)
_SHIFT, _FRAME, _NFFT, _NFILT, _NCEP = 160, 410, 512, 25, 13
_LOWERF, _UPPERF, _LIFTER, _ALPHA = 130.0, 6800.0, 22, 0.97
_STREAMS = 3  # -svspec 0-12/13-25/26-38
_LOG_FLOOR = 1e-4
_LOG_BASE = 1.0001  # pocketsphinx's logmath base
_SENSCR_SHIFT = 10  # mixture weights are stored >> this


class AdaptationError(ValueError):
    """The recordings cannot give an adaptation (too few match their text, or too short);
    `skipped`: index of each recording not used -> why."""

    def __init__(self, message: str, skipped: dict[int, str] | None = None) -> None:
        super().__init__(message)
        self.skipped = dict(skipped or {})


@dataclass(frozen=True)
class Adaptation:
    """An estimated speaker adaptation: `mllr` is the file pocketsphinx loads."""

    mllr: str
    recordings: int  # recordings used
    skipped: tuple[str, ...]  # texts of the recordings not used (`skipped_why` says why)
    frames: int
    fit_before: float  # mean acoustic score per frame of the aligned recordings, as shipped
    fit_after: float  # the same with the adaptation (higher is better)
    info: dict[str, Any] = field(default_factory=dict)
    denoised_mllr: str | None = None  # the transform for denoised speech (`adapt`)
    skipped_why: dict[int, str] = field(default_factory=dict)  # index -> why not used
    # what the transforms were solved from: a profile from use adds to them
    statistics: Statistics | None = None
    denoised_statistics: Statistics | None = None

    def summary(self) -> dict[str, Any]:
        return {
            "recordings": self.recordings,
            "skipped": list(self.skipped),
            "frames": self.frames,
            "fit_before": round(self.fit_before, 3),
            "fit_after": round(self.fit_after, 3),
            **self.info,
        }


# -- the model's files -------------------------------------------------------------------------
def model_dir() -> Path:
    import pocketsphinx

    return Path(pocketsphinx.get_model_path()) / "en-us" / "en-us"


def _read_s3_header(f: Any) -> None:
    if f.readline().strip() != b"s3":
        raise ValueError("not a Sphinx-3 parameter file")
    while f.readline().strip() != b"endhdr":
        pass
    (magic,) = struct.unpack("<I", f.read(4))
    if magic != 0x11223344:
        raise ValueError("unexpected byte order in a Sphinx-3 parameter file")


def _read_gauden(path: Path) -> list[np.ndarray]:
    """means or variances: per stream [codebook, density, dims]."""
    with open(path, "rb") as f:
        _read_s3_header(f)
        n_mgau, n_feat, n_density = struct.unpack("<3i", f.read(12))
        veclen = struct.unpack(f"<{n_feat}i", f.read(4 * n_feat))
        (n,) = struct.unpack("<i", f.read(4))
        data = np.frombuffer(f.read(4 * n), dtype="<f4").astype(np.float64)
    if n != n_mgau * n_density * sum(veclen):
        raise ValueError(f"{path}: size does not match its header")
    rows = data.reshape(n_mgau, -1)
    out, offset = [], 0
    for v in veclen:
        out.append(rows[:, offset : offset + n_density * v].reshape(n_mgau, n_density, v))
        offset += n_density * v
    return out


def _read_sendump(path: Path) -> np.ndarray:
    """ln of the mixture weights, [stream, density, senone] (8-bit, unclustered dump)."""
    with open(path, "rb") as f:
        for _ in range(2):  # title, header
            (n,) = struct.unpack("<i", f.read(4))
            f.read(n)
        info: dict[str, str] = {}
        while True:
            (n,) = struct.unpack("<i", f.read(4))
            if n == 0:
                break
            key, _, value = f.read(n).rstrip(b"\0").decode().partition(" ")
            info[key] = value
        if int(info.get("cluster_count", "0")) != 0:
            raise ValueError(f"{path}: clustered mixture weights are not supported")
        rows, cols = struct.unpack("<2i", f.read(8))
        q = np.frombuffer(f.read(), dtype=np.uint8)
    n_feat = int(info.get("feature_count", "1"))
    q = q.reshape(n_feat, rows, cols)
    lw = -q.astype(np.float64) * (1 << _SENSCR_SHIFT) * math.log(_LOG_BASE)
    return lw - np.log(np.exp(lw).sum(axis=1, keepdims=True))  # undo the truncation


@dataclass(frozen=True)
class _Model:
    means: list[np.ndarray]
    variances: list[np.ndarray]
    log_weights: np.ndarray
    ciphones: dict[str, int]
    log_norms: list[np.ndarray]  # per stream [codebook, density]: -0.5 ln|2 pi var|


@cache
def _model() -> _Model:
    d = model_dir()
    variances = [np.maximum(v, 1e-4) for v in _read_gauden(d / "variances")]  # varfloor
    means = _read_gauden(d / "means")
    if len(means) != _STREAMS or any(m.shape[-1] != _NCEP for m in means):
        raise ValueError(f"{d}: expected {_STREAMS} streams of {_NCEP}")
    # PTM: one codebook per CI phone, in the model's (sorted) phone order
    names = _ciphones(d / "mdef")
    if len(names) != means[0].shape[0]:
        raise ValueError(f"{d}: {len(names)} phones but {means[0].shape[0]} codebooks")
    norms = [-0.5 * np.log(2 * np.pi * v).sum(-1) for v in variances]
    return _Model(
        means, variances, _read_sendump(d / "sendump"), {p: i for i, p in enumerate(names)},
        norms,
    )  # fmt: skip


def _ciphones(mdef: Path) -> list[str]:
    """The CI phones of a binary mdef ("BMDF"), in their id order."""
    data = mdef.read_bytes()
    if not data.startswith(b"BMDF"):
        raise ValueError(f"{mdef}: not a binary model definition")
    # header: "BMDF", version, a format description string, then 10 int32 counts
    pos = 4 + 4
    (n,) = struct.unpack("<i", data[pos : pos + 4])
    pos += 4 + n
    pos = (pos + 3) // 4 * 4
    counts = struct.unpack("<10i", data[pos : pos + 40])
    n_ciphone = counts[0]
    pos += 40
    names = []
    for _ in range(n_ciphone):
        end = data.index(b"\0", pos)
        names.append(data[pos:end].decode())
        pos = end + 1
    return names


# -- the front end -----------------------------------------------------------------------------
@cache
def _filterbank() -> np.ndarray:
    def mel(f: float) -> float:
        return 2595.0 * math.log10(1.0 + f / 700.0)

    def melinv(m: float) -> float:
        return 700.0 * (10 ** (m / 2595.0) - 1.0)

    lo, hi = mel(_LOWERF), mel(_UPPERF)
    width = (hi - lo) / (_NFILT + 1)
    step = SAMPLE_RATE / _NFFT
    fb = np.zeros((_NFILT, _NFFT // 2 + 1))
    for i in range(_NFILT):
        left, centre, right = (
            int(melinv((i + j) * width + lo) / step + 0.5) * step for j in range(3)
        )
        for j in range(_NFFT // 2):
            hz = j * step
            if hz < left:
                continue
            if hz > right:
                break
            area = 2.0 / (right - left)  # unit area
            fb[i, j] = min((hz - left) / (centre - left), (right - hz) / (right - centre)) * area
    return fb


@cache
def _dct() -> np.ndarray:
    i = np.arange(_NCEP)[:, None]
    j = np.arange(_NFILT)[None, :]
    m = np.cos(math.pi / _NFILT * i * (j + 0.5))
    m[0] *= math.sqrt(1.0 / _NFILT)
    m[1:] *= math.sqrt(2.0 / _NFILT)
    lifter = 1 + _LIFTER / 2 * np.sin(np.arange(_NCEP) * math.pi / _LIFTER)
    return m * lifter[:, None]


def _remove_noise(mf: np.ndarray) -> np.ndarray:
    """pocketsphinx's noise removal on the mel spectrum (fe_noise.c, floating point)."""
    lam_p, lam_a, lam_b, lam_t, mu_t, max_gain = 0.7, 0.995, 0.5, 0.85, 0.2, 20.0
    idx = np.arange(_NFILT)
    lo, hi = np.maximum(idx - 4, 0), np.minimum(idx + 4, _NFILT - 1)

    def envelope(buf: np.ndarray, floor: np.ndarray) -> np.ndarray:
        return np.where(buf >= floor, lam_a * floor + (1 - lam_a) * buf,
                        lam_b * floor + (1 - lam_b) * buf)  # fmt: skip

    out = np.empty_like(mf)
    power, noise, floor, peak = mf[0].copy(), mf[0] / max_gain, mf[0] / max_gain, np.zeros(_NFILT)
    for t, frame in enumerate(mf):
        power = lam_p * power + (1 - lam_p) * frame
        noise = envelope(power, noise)
        signal = np.maximum(power - noise, 1.0)
        floor = envelope(signal, floor)
        before = signal
        peak = peak * lam_t
        signal = np.where(signal < lam_t * peak, peak * mu_t, signal)
        peak = np.where(before > peak, before, peak)
        signal = np.maximum(signal, floor)
        with np.errstate(divide="ignore", invalid="ignore"):  # digital silence: power 0
            gain = np.where(signal < max_gain * power, signal / power, max_gain)
        gain = np.maximum(gain, 1.0 / max_gain)
        c = np.concatenate([[0.0], np.cumsum(gain)])
        out[t] = frame * (c[hi + 1] - c[lo]) / (hi - lo + 1)
    return out


def cepstra(pcm: np.ndarray) -> np.ndarray:
    """[frames, 13] MFCC of int16 audio at 16 kHz, as pocketsphinx computes them for this
    model (without dither), before the cepstral mean."""
    x = np.asarray(pcm, dtype=np.float64).reshape(-1)
    if x.size == 0:
        return np.zeros((0, _NCEP))
    y = np.empty_like(x)
    y[0] = x[0]
    y[1:] = x[1:] - _ALPHA * x[:-1]
    n = 1 + max(0, len(y) - _FRAME) // _SHIFT
    frames = np.zeros((n + 1, _FRAME))
    for i in range(n):
        seg = y[i * _SHIFT : i * _SHIFT + _FRAME]
        frames[i, : len(seg)] = seg
    rest = y[n * _SHIFT :] if len(y) > (n - 1) * _SHIFT + _FRAME else y[:0]
    frames[n, : len(rest)] = rest  # the leftover samples, zero padded (fe_end_utt)
    if not len(rest):
        frames = frames[:n]
    window = 0.54 - 0.46 * np.cos(2 * np.pi * np.arange(_FRAME) / (_FRAME - 1))
    spec = np.abs(np.fft.rfft(frames * window, _NFFT)) ** 2
    mel = _remove_noise(spec @ _filterbank().T)
    return np.log(mel + _LOG_FLOOR) @ _dct().T


def features(cep: np.ndarray) -> list[np.ndarray]:
    """The three streams pocketsphinx scores (1s_c_d_dd, batch CMN): cepstra, deltas, double
    deltas."""
    c = cep - cep.mean(axis=0)
    p = np.concatenate([c[:1].repeat(3, 0), c, c[-1:].repeat(3, 0)])
    n = len(c)

    def at(k: int) -> np.ndarray:
        return p[3 + k : 3 + k + n]

    return [c, at(2) - at(-2), (at(3) - at(-1)) - (at(1) - at(-3))]


# -- alignment and estimation ------------------------------------------------------------------
def _aligner(mllr: str | None = None) -> Any:
    from pocketsphinx import Decoder

    options: dict[str, Any] = {"mllr": mllr} if mllr else {}
    # wide beams and no lattice pass: they align right sentences the stock settings fail on
    # (docs/voice.md, "Trust"); it still finds no path now and then
    return Decoder(samprate=SAMPLE_RATE, lm=None, dither=False, cmn="batch", bestpath=False,
                   beam=1e-60, pbeam=1e-60, wbeam=1e-60, loglevel="FATAL", **options)  # fmt: skip


def _align_states(
    dec: Any, pcm: np.ndarray, text: str
) -> tuple[list[tuple[int, int, int, int]], float]:
    """[(start, frames, senone, codebook)] of `text` aligned to `pcm`, and the mean acoustic
    score per frame; RuntimeError when it cannot be aligned."""
    from agent.voice.pronounce import pronounce

    for word, phones in pronounce(sorted(set(text.split())), dec.lookup_word).items():
        dec.add_word(word, phones, True)
    dec.set_align_text(text)
    raw = pcm.astype(np.int16).tobytes()
    dec.start_utt()
    dec.process_raw(raw, False, True)
    dec.end_utt()
    dec.set_alignment()  # the word alignment, refined to phones and states
    dec.start_utt()
    dec.process_raw(raw, False, True)
    dec.end_utt()
    al = dec.get_alignment()
    if al is None:
        raise RuntimeError("no alignment")
    cbs = _model().ciphones
    states, score, frames = [], 0, 0
    for phone in al.phones():
        cb = cbs[phone.name]
        for st in phone:
            states.append((st.start, st.duration, int(st.name), cb))
            score += st.score
            frames += st.duration
    return states, score / max(1, frames)


def _accumulate(
    stats: list[list[np.ndarray]],
    feats: list[np.ndarray],
    states: Iterable[tuple[int, int, int, int]],
) -> int:
    m = _model()
    used = 0
    for start, dur, sen, cb in states:
        end = min(start + dur, len(feats[0]))
        if end <= start:
            continue
        used += end - start
        for f in range(_STREAMS):
            o = feats[f][start:end]  # [T, 13]
            mu, var = m.means[f][cb], m.variances[f][cb]  # [128, 13]
            ll = (
                m.log_weights[f, :, sen][None, :]
                + m.log_norms[f][cb][None, :]
                - 0.5 * (((o[:, None, :] - mu[None]) ** 2) / var[None]).sum(-1)
            )
            g = np.exp(ll - ll.max(axis=1, keepdims=True))
            g /= g.sum(axis=1, keepdims=True)  # [T, 128]
            stats[f][0][cb] += g.sum(0)
            stats[f][1][cb] += g.T @ o
    return used


def _row_statistics(stats: list[list[np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """Occupancies and first-order sums per Gaussian -> (G, k) per stream and row of the
    transform (Leggetter & Woodland 1995, diagonal covariances): [streams, 13, 14, 14] and
    [streams, 13, 14]."""
    m = _model()
    g = np.zeros((_STREAMS, _NCEP, _NCEP + 1, _NCEP + 1))
    k = np.zeros((_STREAMS, _NCEP, _NCEP + 1))
    for f in range(_STREAMS):
        occ = stats[f][0].reshape(-1)
        first = stats[f][1].reshape(-1, _NCEP)
        mu = m.means[f].reshape(-1, _NCEP)
        var = m.variances[f].reshape(-1, _NCEP)
        xi = np.hstack([mu, np.ones((len(mu), 1))])
        for i in range(_NCEP):
            g[f, i] = (xi * (occ / var[:, i])[:, None]).T @ xi
            k[f, i] = ((first[:, i] / var[:, i])[:, None] * xi).sum(0)
    return g, k


def _solve(g: np.ndarray, k: np.ndarray, prior: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per stream (A, b) with new means A mu + b, from `_row_statistics`."""
    out = []
    for f in range(_STREAMS):
        a, b = np.eye(_NCEP), np.zeros(_NCEP)
        for i in range(_NCEP):
            identity = np.zeros(_NCEP + 1)
            identity[i] = 1.0
            lam = prior * np.trace(g[f, i]) / (_NCEP + 1)
            w = np.linalg.solve(
                g[f, i] + (lam + 1e-9 * np.trace(g[f, i])) * np.eye(_NCEP + 1),
                k[f, i] + lam * identity,
            )
            a[i], b[i] = w[:_NCEP], w[_NCEP]
        out.append((a, b))
    return out


_STATS_VERSION = 1
_MAX_STATS_BYTES = 1 << 20  # all of a statistics archive's arrays (g is about 60 KB)
_MAX_SUM = 1e15  # one command's sums reach some 3e3 (measured), a lifetime of them 1e9; more
# is damage (1e308 made the solve give NaN)


def _check_sizes(data: bytes) -> None:
    """ValueError when an npz archive's arrays, by their headers, would take more than
    `_MAX_STATS_BYTES`, before any is read: a header can declare any shape, and numpy
    allocates it first (a 5 KB file declaring 10**13 numbers asked for 73 TiB)."""
    import io
    import zipfile

    from numpy.lib import format as npy

    def declared(f: Any) -> int:  # the bytes an .npy header says its array takes
        major, _minor = npy.read_magic(f)
        read = npy.read_array_header_1_0 if major == 1 else npy.read_array_header_2_0
        shape, _fortran, dtype = read(f)
        return int(np.prod(shape, dtype=np.float64)) * dtype.itemsize

    if data.startswith(b"\x93NUMPY"):  # a bare .npy: its one header
        size = declared(io.BytesIO(data))
        if size > _MAX_STATS_BYTES:
            raise ValueError(f"an array of {size} bytes declared")
        return
    if not data.startswith(b"PK"):
        return  # neither: np.load says what it is
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        total = 0
        for info in zf.infolist():
            if info.file_size > _MAX_STATS_BYTES:
                raise ValueError(f"{info.filename} is {info.file_size} bytes unpacked")
            with zf.open(info) as f:
                total += declared(f)
            if total > _MAX_STATS_BYTES:
                raise ValueError(f"arrays of {total} bytes declared")


@dataclass(frozen=True, eq=False)
class Statistics:
    """What an adaptation is solved from, summed over utterances: per feature stream and row
    of the transform, G and k of Leggetter & Woodland (1995). About 64 KB, whatever the number
    of utterances, and no audio: a voice profile can grow from use (`agent.voice.usage`)
    without keeping recordings. Statistics of different utterances add up."""

    g: np.ndarray  # [streams, 13, 14, 14]
    k: np.ndarray  # [streams, 13, 14]
    frames: int = 0  # aligned 10 ms frames
    utterances: int = 0

    @classmethod
    def empty(cls) -> Statistics:
        return cls(np.zeros((_STREAMS, _NCEP, _NCEP + 1, _NCEP + 1)),
                   np.zeros((_STREAMS, _NCEP, _NCEP + 1)))  # fmt: skip

    def __add__(self, other: Statistics) -> Statistics:
        return Statistics(self.g + other.g, self.k + other.k, self.frames + other.frames,
                          self.utterances + other.utterances)  # fmt: skip

    def scaled(self, factor: float) -> Statistics:
        """These statistics counting for `factor` (0 to 1) of what they did: the sums and the
        frames scaled, the utterances still counted (`agent.voice.usage` lets old speech
        fade this way)."""
        if not 0.0 <= factor <= 1.0:
            raise ValueError(f"a scale of {factor}; 0 to 1 expected")
        return Statistics(self.g * factor, self.k * factor, round(self.frames * factor),
                          self.utterances)  # fmt: skip

    def solve(self, prior: float = PRIOR) -> str:
        """The MLLR file these statistics give; AdaptationError with too few frames."""
        if self.frames < MIN_FRAMES:
            raise AdaptationError(
                f"{self.frames / 100:.1f} s of speech; at least {MIN_FRAMES / 100:.0f} s needed"
            )
        try:
            text = mllr_text(_solve(self.g, self.k, prior))
            check_mllr(text)
        except (np.linalg.LinAlgError, ValueError) as exc:  # damaged sums: singular, not finite
            raise AdaptationError(f"these statistics give no usable transform ({exc})") from None
        return text

    def to_bytes(self) -> bytes:
        import io

        buf = io.BytesIO()
        np.savez(buf, version=_STATS_VERSION, g=self.g, k=self.k,
                 counts=np.array([self.frames, self.utterances]))  # fmt: skip
        return buf.getvalue()

    @classmethod
    def from_bytes(cls, data: bytes) -> Statistics:
        """ValueError, saying what is wrong, unless `data` is `to_bytes` of statistics."""
        import io
        import zipfile

        try:
            _check_sizes(data)
            with np.load(io.BytesIO(data), allow_pickle=False) as z:  # a .npy: no `with`
                version, g, k, counts = (z[n] for n in ("version", "g", "k", "counts"))
            version = int(version)
        except (OSError, ValueError, KeyError, EOFError, TypeError, AttributeError,
                MemoryError, NotImplementedError, RuntimeError,
                zipfile.BadZipFile) as exc:  # fmt: skip
            raise ValueError(f"not adaptation statistics ({exc})") from None
        if version != _STATS_VERSION:
            raise ValueError(f"adaptation statistics of version {version}, not "
                             f"{_STATS_VERSION}")  # fmt: skip
        if (
            g.shape != (_STREAMS, _NCEP, _NCEP + 1, _NCEP + 1)
            or k.shape != (_STREAMS, _NCEP, _NCEP + 1)
            or counts.shape != (2,)
        ):
            raise ValueError("adaptation statistics of the wrong shape for this model")
        if g.dtype.kind not in "fiu" or k.dtype.kind not in "fiu" or counts.dtype.kind not in "iu":
            raise ValueError("adaptation statistics that are not numbers")
        if (
            not (np.isfinite(g).all() and np.isfinite(k).all())
            or (counts < 0).any()
            or max(np.abs(g).max(), np.abs(k).max()) > _MAX_SUM
        ):
            raise ValueError("adaptation statistics that hold impossible numbers")
        return cls(g.astype(np.float64), k.astype(np.float64), int(counts[0]), int(counts[1]))


def mllr_text(transform: Sequence[tuple[np.ndarray, np.ndarray]]) -> str:
    """pocketsphinx's MLLR file: classes, streams, then per stream its length, A, b and the
    variance scale (1: means only)."""
    lines = ["1", str(len(transform))]
    for a, b in transform:
        lines.append(str(len(b)))
        lines += [" ".join(f"{v:.7g}" for v in row) for row in a]
        lines.append(" ".join(f"{v:.7g}" for v in b))
        lines.append(" ".join("1" for _ in b))
    return "\n".join(lines) + "\n"


def check_mllr(text: str) -> None:
    """ValueError unless `text` is an MLLR file this model can load (one class, its streams)."""
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        raise ValueError("not an MLLR file: it holds something other than numbers") from None
    if len(values) < 2 or values[0] != 1 or values[1] != _STREAMS:
        raise ValueError(f"not an MLLR file for this model (1 class, {_STREAMS} streams)")
    want = 2 + _STREAMS * (1 + _NCEP * _NCEP + 2 * _NCEP)
    if len(values) != want or any(
        values[2 + s * (1 + _NCEP * _NCEP + 2 * _NCEP)] != _NCEP for s in range(_STREAMS)
    ):
        raise ValueError(
            f"not an MLLR file for this model ({len(values)} numbers, {want} expected)"
        )
    if not all(math.isfinite(v) for v in values):
        raise ValueError("the MLLR file holds a number that is not finite")


@dataclass(frozen=True)
class _Estimate:
    mllr: str
    kept: list[tuple[int, str, np.ndarray]]  # (index, words, speech) of the recordings used
    skipped: dict[int, str]  # index -> why it was not used
    frames: int
    fit_before: float
    fit_after: float
    statistics: Statistics


def word_mismatch(heard: str, said: str) -> float:
    """Word error rate of `heard` against `said` (edits / words said)."""
    a, b = said.split(), heard.split()
    row = list(range(len(b) + 1))
    for i, wa in enumerate(a, 1):
        prev, row[0] = row[0], i
        for j, wb in enumerate(b, 1):
            prev, row[j] = row[j], min(row[j] + 1, row[j - 1] + 1, prev + (wa != wb))
    return row[len(b)] / max(1, len(a))


def _estimate(
    recordings: Sequence[tuple[str, np.ndarray]],
    prior: float,
    heard: Callable[[np.ndarray, str], str | None] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> _Estimate:
    """One transform from (words, speech) recordings; those that cannot be aligned to their
    words, or that `heard` hears as something else, are skipped. AdaptationError when too few
    remain."""
    m = _model()
    stats = [[np.zeros(m.means[f].shape[:2]), np.zeros(m.means[f].shape)] for f in range(_STREAMS)]
    dec = _aligner()
    kept: list[tuple[int, str, np.ndarray]] = []
    skipped: dict[int, str] = {}
    frames = 0
    fits: dict[int, float] = {}
    for i, (words, pcm) in enumerate(recordings):
        if progress is not None:
            progress(i + 1, len(recordings))
        if not words:
            skipped[i] = "no sentence given"
            continue
        if len(pcm) < _FRAME:
            skipped[i] = "no speech in it"
            continue
        got = heard(pcm, words) if heard is not None else None
        if got is not None and word_mismatch(got, words) > MAX_MISMATCH:
            skipped[i] = f"heard as {got!r}" if got else "heard nothing clear in it"
            continue
        try:
            states, fit = _align_states(dec, pcm, words)
        except (RuntimeError, KeyError):
            skipped[i] = "could not be aligned to its sentence"
            continue
        frames += _accumulate(stats, features(cepstra(pcm)), states)
        kept.append((i, words, pcm))
        fits[i] = fit
    if len(kept) < MIN_RECORDINGS:
        raise AdaptationError(
            f"{len(kept)} of {len(recordings)} recordings matched their sentences; at least "
            f"{MIN_RECORDINGS} are needed",
            skipped,
        )
    if frames < MIN_FRAMES:
        raise AdaptationError(
            f"the {len(kept)} recordings hold {frames / 100:.1f} s of speech; at least "
            f"{MIN_FRAMES / 100:.0f} s are needed — read more of the prompts, or longer ones",
            skipped,
        )
    statistics = Statistics(*_row_statistics(stats), frames, len(kept))
    text = statistics.solve(prior)
    with tempfile.NamedTemporaryFile("w", suffix=".mllr") as fh:
        fh.write(text)
        fh.flush()
        after = _aligner(fh.name)
        fits_after: dict[int, float] = {}
        for i, words, pcm in kept:
            try:
                fits_after[i] = _align_states(after, pcm, words)[1]
            except RuntimeError:
                continue
    # before and after over the same recordings: those that still align after it
    both = list(fits_after) or list(fits)
    before = float(np.mean([fits[i] for i in both]))
    after_fit = float(np.mean([fits_after[i] for i in both])) if fits_after else before
    return _Estimate(text, kept, skipped, frames, before, after_fit, statistics)


_shared: dict[str, Any] = {}
_shared_lock = threading.Lock()


def utterance_statistics(speech: np.ndarray, words: str) -> Statistics | None:
    """The adaptation statistics of one utterance (int16 speech at 16 kHz, as the recogniser
    decoded it) aligned to `words`; None when it cannot be aligned to them. Thread-safe: one
    aligner, made on first use, serves all callers."""
    words = " ".join(str(words).lower().split())
    pcm = np.asarray(speech, dtype=np.int16).reshape(-1)
    if not words or len(pcm) < _FRAME:
        return None
    m = _model()
    stats = [[np.zeros(m.means[f].shape[:2]), np.zeros(m.means[f].shape)] for f in range(_STREAMS)]
    with _shared_lock:
        if "aligner" not in _shared:
            _shared["aligner"] = _aligner()
        try:
            states, _fit = _align_states(_shared["aligner"], pcm, words)
        except (RuntimeError, KeyError):
            return None
    frames = _accumulate(stats, features(cepstra(pcm)), states)
    return Statistics(*_row_statistics(stats), frames, 1) if frames else None


def pink_noise(n: int, rng: np.random.Generator) -> np.ndarray:
    """`n` samples of unit-variance 1/f noise."""
    spectrum = np.fft.rfft(rng.normal(size=n))
    f = np.fft.rfftfreq(n)
    f[0] = f[1] if n > 2 else 1.0
    x = np.fft.irfft(spectrum / np.sqrt(f), n)
    return x / (x.std() or 1.0)


def noisy_copy(pcm: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """`pcm` with pink noise at a random SNR in `NOISE_SNR_DB`, then denoised as the
    recogniser denoises it: what a noisy room makes of the same speech."""
    from agent.voice.audio import add_noise, suppress_noise
    from agent.voice.config import RecognizerConfig

    snr = rng.uniform(*NOISE_SNR_DB)
    noisy = add_noise(pcm, snr, rng, noise=pink_noise(pcm.size, rng))
    cfg = RecognizerConfig()
    return suppress_noise(noisy, cfg.denoise_over, cfg.denoise_floor)


def speech_of(audio: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The speech of a recording as the recogniser cuts it out, with quiet around it first
    (a file that starts with the first word leaves the endpointer no pre-roll, and the
    aligner no silence to start from)."""
    from agent.voice.audio import pad
    from agent.voice.recognizer import speech_span

    x = np.asarray(audio, dtype=np.int16).reshape(-1)
    return speech_span(pad(x, 0.3, 0.45, level=2.0, rng=rng))


def adapt(
    recordings: Sequence[tuple[str, np.ndarray]],
    prior: float = PRIOR,
    progress: Callable[[str, int, int], None] | None = None,
    denoised: bool = True,
    seed: int = 0,
    heard: Callable[[np.ndarray, str], str | None] | None = None,
) -> Adaptation:
    """The adaptation for (text, int16 audio at 16 kHz) recordings of one person.

    Each recording's speech is cut out by the endpointer as for recognition. One is skipped,
    with the reason in `Adaptation.skipped_why`, when it cannot be aligned to its text (a cut
    recording, silence, a sentence far from what was said) or when `heard(speech, words)` (the
    recogniser as shipped, `recogniser_check`; None: it cannot judge) hears more than half its
    words differently — a misread prompt, or a text that belongs to another recording.
    AdaptationError when fewer than `MIN_RECORDINGS` remain.
    With `denoised`, a second transform for denoised speech is estimated from copies of the
    same recordings with pink noise added and taken out again (`noisy_copy`, seeded by
    `seed`): the recogniser subtracts noise from speech under 20 dB SNR, and what that leaves
    of a voice differs from the voice itself. `progress(phase, done, total)`."""
    rng = np.random.default_rng(seed)
    given = [(" ".join(str(text).lower().split()), speech_of(a, rng)) for text, a in recordings]

    def step(phase: str) -> Callable[[int, int], None] | None:
        return None if progress is None else (lambda done, n: progress(phase, done, n))

    clean = _estimate(given, prior, heard, step("your voice"))
    info: dict[str, Any] = {"prior": prior}
    noisy = None
    if denoised:
        copies = [(words, noisy_copy(pcm, rng)) for _i, words, pcm in clean.kept]
        try:
            noisy = _estimate(copies, prior, None, step("your voice in noise"))
        except AdaptationError:
            noisy = None  # the clean transform alone; denoised speech keeps the model
        if noisy is not None:
            info.update(denoised_fit_before=round(noisy.fit_before, 3),
                        denoised_fit_after=round(noisy.fit_after, 3))  # fmt: skip
    return Adaptation(
        clean.mllr, len(clean.kept), tuple(str(recordings[i][0]) for i in clean.skipped),
        clean.frames, clean.fit_before, clean.fit_after, info,
        denoised_mllr=None if noisy is None else noisy.mllr,
        skipped_why=dict(clean.skipped), statistics=clean.statistics,
        denoised_statistics=None if noisy is None else noisy.statistics,
    )  # fmt: skip


def recogniser_check(
    objects: Sequence[Any], owners: Sequence[str]
) -> Callable[[np.ndarray, str], str | None]:
    """`adapt`'s check that a recording is its sentence: what the recogniser as shipped hears
    in it, over the memory's grammar (None for a sentence that grammar does not have: it
    could not hear it)."""
    from agent.voice.config import RecognizerConfig
    from agent.voice.recognizer import Recognizer

    rec = Recognizer(objects, owners, RecognizerConfig(fallback_lm=False))

    def heard(speech: np.ndarray, words: str) -> str | None:
        assert rec.grammar is not None
        return rec.transcribe(speech).text if rec.grammar.accepts(words) else None

    return heard


def enrolment_prompts(
    objects: Sequence[Any], owners: Sequence[str], speaker: str, n: int = N_PROMPTS, seed: int = 0
) -> list[str]:
    """`n` sentences for `speaker` to read: the grammar's command forms (every kind) over the
    memory's object names and owners, the speaker's own things as "my" — the words the
    recogniser will hear from them. Without objects, the teachable household names."""
    from agent.voice.grammar import COMMAND_FORMS, phrase_of
    from agent.voice.names import TEACHABLE_NAMES

    rng = np.random.default_rng(seed)
    names = [(getattr(o, "owner", speaker), t) for o in objects for t in o.texts()]
    if not names:
        names = [(speaker, t) for t in TEACHABLE_NAMES]
    others = [o for o in owners if o.lower() != speaker.lower()]  # for "{owner} here"
    # mostly the commands with a name in them (more words, the names), one in five another
    # kind; no renames (they repeat a name)
    shorter = [k for k in COMMAND_FORMS if k not in ("teach", "inspect", "fetch", "rename")]
    prompts: list[str] = []
    for _ in range(50 * n):
        if len(prompts) >= n:
            break
        kind = ("fetch", "inspect", "teach", "fetch", "other")[len(prompts) % 5]
        if kind == "other":
            kind = str(rng.choice(shorter))
        forms = [f for f in COMMAND_FORMS[kind] if others or "{owner}" not in f]
        if not forms:
            continue
        form = str(rng.choice(forms))
        owner, name = names[int(rng.integers(len(names)))]
        words = phrase_of(name).split()
        if words and (words[0] in _DETERMINERS or words[0].endswith("'s")):
            phrase = " ".join(words)  # "my purse", "the brown wallet": it has its own
        else:
            det = "my" if str(owner).lower() == speaker.lower() else f"{str(owner).lower()}'s"
            phrase = " ".join([det, *words])
        text = form.replace("{obj}", phrase).replace("{new}", phrase).replace("{mine}", "mine")
        if "{owner}" in text:
            text = text.replace("{owner}", phrase_of(str(rng.choice(others))))
        if text not in prompts:
            prompts.append(text)
    return prompts
