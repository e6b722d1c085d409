"""Propagation through Reminiscence: label propagation over the memory graph (paper Sec. III-C).

The graph's nodes are object crops (their encoder embeddings, L2-normalised rows); its edges are
cosine similarities φ (Eq. 1), a dot product here. O^K, the nodes that carry a personal
indicator, starts as the seed the person gave (the taught image and the rotate-and-capture views
of each object, plus corrections): `fixed` nodes, whose label propagation never changes. Every
other node o is scored against each indicator u (Algorithm 1, lines 7-20):

    S(o, u) = Σ_k w_k φ(o, k) / Σ_k w_k   over the nodes k ≠ o currently labelled u,

w_k = 11 for the initial taught image of an object and 1 otherwise (the released PGA code weighs
the taught image ×11). o takes argmax_u S if that maximum is above the threshold, otherwise it
stays (or becomes) unlabelled; labelled nodes join O^K, and the pass repeats until fewer than
10 % of O^R (the non-fixed nodes) changed label in a pass, or for at most 3 passes.

Decision rule, shared by both implementations so that they agree exactly: scores closer than
`score_tol` count as equal. A node's candidate is the lowest label index whose score is
≥ best − score_tol, where best is its highest score (ties go to the lower index); it takes that
label iff best > limit + score_tol, where the limit is the threshold or, when the config gives
per-label thresholds (`label_thresholds`), the larger of the threshold and that label's own; its
confidence is that label's mean similarity S. A label with no nodes (other than o itself) is no
candidate for o.

* `propagate_reference` follows Algorithm 1 with plain Python loops, in either order: "batch"
  (every node sees the labels as they were at the start of the pass: Jacobi) or "inplace" (the
  released code's order: nodes in index order, later ones see this pass's labels: Gauss-Seidel).
* `propagate` is the real one (batch order): φ is a dot product of unit vectors, so
  S(o, u) = o · M_u / W_u with M_u = Σ w_k e_k; one (N × D)·(D × U) product per pass instead of
  N × K similarities, chunked over rows (never N × N, never N × K). The product runs in float32
  with a rigorous rounding-error bound; the few nodes whose decision the bound leaves open are
  rescored in float64, so its labels equal the float64 reference's, not just nearly.

A fixed node with label −1 (a person's "that is none of mine") stays unlabelled and counts for
nothing. `propagation_metrics` scores a result against sim truth (benchmarks only).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

SOURCE = "propagated"  # the source a memory label gets when propagation assigned it

# -- defaults of PropagationConfig, each with where it comes from ---------------------------
# The paper says only "above the certain threshold". 0.7 is an unmeasured placeholder on the
# cosine scale (our encoder's features are post-ReLU, so unrelated crops do not score near 0):
# calibrate it per encoder and household with `suggest_threshold` before trusting it.
DEFAULT_THRESHOLD = 0.7
TAUGHT_WEIGHT = 11.0  # weight of an object's initial taught image in the mean: released PGA code
MAX_ITERATIONS = 3  # passes at most: DESIGN.md (skills/propagate.py); the paper gives no cap
STOP_FRACTION = 0.10  # stop once fewer than this fraction of O^R changed: Algorithm 1, l. 20
CHUNK_ROWS = 16384  # rows per product: scratch <= 16384 x D float64 (168 MB at D = 1280)
# Scores this close count as equal (ties, threshold boundary). 1e-9 is ~1e4 x the float64
# rounding of a mean over 10^6 nodes and far below any similarity difference that means much.
SCORE_TOL = 1e-9
NORM_TOL = 1e-3  # rows must have |‖e‖² − 1| <= this: float32 normalisation errs by ~1e-7
_U32 = 2.0**-24  # float32 unit roundoff


@dataclass(frozen=True)
class PropagationConfig:
    threshold: float = DEFAULT_THRESHOLD  # a node is labelled only if its best S exceeds this
    # Optional per-label bars (label index -> similarity): a node whose best label is u is
    # labelled only if its S also exceeds label_thresholds[u]. The product's calibration gives
    # each object its own (`agent.learning.calibrated_thresholds`); the paper has one.
    label_thresholds: tuple[float, ...] | None = None
    taught_weight: float = TAUGHT_WEIGHT  # weight of `initial` nodes in the mean (others: 1)
    max_iterations: int = MAX_ITERATIONS
    stop_fraction: float = STOP_FRACTION
    chunk_rows: int = CHUNK_ROWS  # memory bound of `propagate`; does not change the result
    score_tol: float = SCORE_TOL

    def __post_init__(self) -> None:
        if not math.isfinite(self.threshold):
            raise ValueError(f"threshold must be a finite similarity, got {self.threshold}")
        if self.label_thresholds is not None and not all(
            math.isfinite(t) for t in self.label_thresholds
        ):
            raise ValueError(f"label_thresholds must be finite, got {self.label_thresholds}")
        if not self.taught_weight > 0:
            raise ValueError(f"taught_weight must be > 0, got {self.taught_weight}")
        if self.max_iterations < 1:
            raise ValueError(f"max_iterations must be >= 1, got {self.max_iterations}")
        if not 0.0 <= self.stop_fraction <= 1.0:
            raise ValueError(f"stop_fraction must be in [0, 1], got {self.stop_fraction}")
        if self.chunk_rows < 1:
            raise ValueError(f"chunk_rows must be >= 1, got {self.chunk_rows}")
        if not 0.0 <= self.score_tol < 1e-3:
            raise ValueError(f"score_tol must be in [0, 1e-3), got {self.score_tol}")


Order = Literal["batch", "inplace"]


@dataclass(frozen=True, eq=False)
class PropagationResult:
    labels: NDArray[np.int64]  # (N,) object index, −1 unlabelled; fixed nodes as given
    confidence: NDArray[np.float64]  # (N,) winning mean similarity S; NaN where not propagated
    iterations: int  # passes run
    changed: tuple[int, ...]  # per pass: non-fixed nodes whose label changed
    order: Order
    n_free: int  # |O^R|: the non-fixed nodes, the denominator of the stopping rule

    def __post_init__(self) -> None:
        if self.labels.shape != self.confidence.shape or self.labels.ndim != 1:
            raise ValueError("labels and confidence must be (N,) arrays of one length")
        if len(self.changed) != self.iterations:
            raise ValueError("one `changed` count per iteration")
        if self.order not in ("batch", "inplace"):
            raise ValueError(f"order must be 'batch' or 'inplace', got {self.order!r}")

    @property
    def propagated(self) -> NDArray[np.bool_]:
        """Nodes whose label propagation assigned (source "propagated")."""
        return ~np.isnan(self.confidence)


class _Inputs(NamedTuple):
    e: NDArray[np.float32]
    labels: NDArray[np.int64]
    fixed: NDArray[np.bool_]
    weight: NDArray[np.float64]
    n_labels: int


def _inputs(
    embeddings: ArrayLike,
    labels: ArrayLike,
    fixed: ArrayLike,
    initial: ArrayLike | None,
    config: PropagationConfig,
) -> _Inputs:
    e = np.asarray(embeddings, dtype=np.float32)
    if e.ndim != 2 or e.shape[0] == 0 or e.shape[1] == 0:
        raise ValueError(f"embeddings must be a non-empty (N, D) array, got shape {e.shape}")
    n = e.shape[0]
    lab = np.asarray(labels)
    if lab.shape != (n,) or not np.issubdtype(lab.dtype, np.integer):
        raise ValueError(f"labels must be ({n},) integers (−1 = unlabelled), got {lab.shape}")
    lab = lab.astype(np.int64)
    if lab.size and lab.min() < -1:
        raise ValueError("labels must be object indices >= 0 or −1 for unlabelled")
    fix = np.asarray(fixed)
    if fix.shape != (n,) or fix.dtype != np.bool_:
        raise ValueError(f"fixed must be a ({n},) bool array, got {fix.dtype} {fix.shape}")
    init = np.zeros(n, bool) if initial is None else np.asarray(initial)
    if init.shape != (n,) or init.dtype != np.bool_:
        raise ValueError(f"initial must be a ({n},) bool array, got {init.dtype} {init.shape}")
    if np.any(init & ~(fix & (lab >= 0))):
        raise ValueError("initial (taught) images must be fixed and labelled: set fixed[i] too")
    weight = np.where(init, config.taught_weight, 1.0)
    n_labels = int(lab.max()) + 1 if n else 0
    per_label = config.label_thresholds
    if per_label is not None and len(per_label) < n_labels:
        raise ValueError(f"label_thresholds has {len(per_label)} bars for {n_labels} labels")
    return _Inputs(e, lab, fix.copy(), weight, n_labels)


def label_limits(config: PropagationConfig, n_labels: int) -> NDArray[np.float64]:
    """(U,) the score each label's candidates must exceed (before score_tol)."""
    limits = np.full(n_labels, float(config.threshold))
    if config.label_thresholds is not None:
        limits = np.maximum(limits, np.asarray(config.label_thresholds[:n_labels], np.float64))
    return limits


def _self_dots(e: NDArray[np.float32], chunk: int) -> NDArray[np.float32]:
    """‖e_i‖² per row (float32), checking that rows are unit vectors."""
    out = np.empty(e.shape[0], np.float32)
    for s in range(0, e.shape[0], chunk):
        x = e[s : s + chunk]
        out[s : s + chunk] = np.einsum("ij,ij->i", x, x)
    bad = ~(np.abs(out - 1.0) <= NORM_TOL)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{int(bad.sum())} embedding rows are not L2-normalised (row {i}: ‖e‖² = {out[i]}); "
            "pass e / np.linalg.norm(e, axis=1, keepdims=True) and drop all-zero rows"
        )
    return out


def _pick(scores: list[float], limits: list[float], tol: float) -> tuple[int, float]:
    """The decision rule on one node's scores (−inf: no candidate) and the labels' limits:
    (label or −1, confidence)."""
    best = max(scores, default=-math.inf)
    if best == -math.inf:
        return -1, math.nan
    u = next(u for u, s in enumerate(scores) if s >= best - tol)
    if not best > limits[u] + tol:
        return -1, math.nan
    return u, scores[u]


def propagate_reference(
    embeddings: ArrayLike,
    labels: ArrayLike,
    fixed: ArrayLike,
    initial: ArrayLike | None = None,
    config: PropagationConfig | None = None,
    *,
    order: Order = "batch",
) -> PropagationResult:
    """Algorithm 1, lines 7-20, line by line (slow: O(N² D) per pass; for tests and baselines)."""
    cfg = config or PropagationConfig()
    if order not in ("batch", "inplace"):
        raise ValueError(f"order must be 'batch' or 'inplace', got {order!r}")
    inp = _inputs(embeddings, labels, fixed, initial, cfg)
    _self_dots(inp.e, cfg.chunk_rows)
    e64 = inp.e.astype(np.float64)
    n, n_u = len(inp.labels), inp.n_labels
    weight = inp.weight.tolist()
    limits = label_limits(cfg, n_u).tolist()
    current = inp.labels.tolist()
    confidence = [math.nan] * n
    o_r = [i for i in range(n) if not inp.fixed[i]]  # O^R: every node propagation may label
    changed_log: list[int] = []
    for _ in range(cfg.max_iterations if o_r else 0):  # Repeat
        # batch: scores read the labels of the pass start; inplace: the live labels
        seen = current if order == "inplace" else list(current)
        changed = 0
        for o in o_r:  # for o^R in O^R
            phi = (e64 @ e64[o]).tolist()  # edges φ(o^K, o^R) from o, Eq. 1 (unit rows)
            s_u, n_u_w, count = [0.0] * n_u, [0.0] * n_u, [0] * n_u  # ∀u: S_u = 0, N_u = 0
            for k in range(n):  # for o^K in O^K (o itself excluded)
                u = seen[k]
                if u < 0 or k == o:
                    continue
                s_u[u] += weight[k] * phi[k]  # S_u += φ, weighted mean (taught image ×11)
                n_u_w[u] += weight[k]  # N_u += 1
                count[u] += 1
            scores = [s_u[u] / n_u_w[u] if count[u] else -math.inf for u in range(n_u)]
            label, conf = _pick(scores, limits, cfg.score_tol)  # argmax if > its limit
            if label != current[o]:
                changed += 1
            current[o], confidence[o] = label, conf  # O^K gains (or loses) o
        changed_log.append(changed)
        if changed < cfg.stop_fraction * len(o_r):  # Until ratio of changed < 10 %
            break
    return PropagationResult(
        labels=np.array(current, np.int64),
        confidence=np.array(confidence, np.float64),
        iterations=len(changed_log),
        changed=tuple(changed_log),
        order=order,
        n_free=len(o_r),
    )


class _Sums:
    """Per-label weighted sums M_u = Σ w_k e_k, W_u = Σ w_k and counts over O^K (float64)."""

    def __init__(self, n_labels: int, dim: int) -> None:
        self.m = np.zeros((n_labels, dim))
        self.w = np.zeros(n_labels)
        self.count = np.zeros(n_labels, np.int64)

    def add(
        self, inp: _Inputs, idx: NDArray[np.intp], labels: NDArray[np.int64], sign: int, chunk: int
    ) -> None:
        keep = labels >= 0
        idx, labels = idx[keep], labels[keep]
        if not len(idx):
            return
        order = np.argsort(labels, kind="stable")
        idx, labels = idx[order], labels[order]
        bounds = np.flatnonzero(np.r_[True, labels[1:] != labels[:-1], True])
        for a, b in itertools.pairwise(bounds):
            u = labels[a]
            for s in range(a, b, chunk):
                ii = idx[s : min(b, s + chunk)]
                w, x = inp.weight[ii], inp.e[ii]
                if np.all(w == 1.0):  # float64 accumulation without a float64 copy
                    part = x.sum(axis=0, dtype=np.float64)
                else:
                    part = w @ x.astype(np.float64)
                self.m[u] += sign * part
                self.w[u] += sign * w.sum()
                self.count[u] += sign * len(ii)


class _Table(NamedTuple):
    """What one pass scores against, from the sums at the pass start."""

    mean32_t: NDArray[np.float32]  # (D, U) M_u / W_u, float32, for the fast product
    m64_t: NDArray[np.float64]  # (D, U) M_u, for the exact rescoring
    w: NDArray[np.float64]  # (U,) W_u
    counts: NDArray[np.int64]  # (U,)
    norm_m: NDArray[np.float64]  # (U,) ‖M_u‖
    mean_norm_max: float  # max_u ‖M_u‖ / W_u


def _table(sums: _Sums) -> _Table:
    live = sums.count > 0
    mean = np.zeros_like(sums.m)
    mean[live] = sums.m[live] / sums.w[live, None]
    norms = np.linalg.norm(mean, axis=1)
    return _Table(
        np.ascontiguousarray(mean.T, np.float32),
        np.ascontiguousarray(sums.m.T),
        sums.w.copy(),
        sums.count.copy(),
        np.linalg.norm(sums.m, axis=1),
        float(norms.max(initial=0.0)),
    )


def _scores_exact(
    x: NDArray[np.float32], own: NDArray[np.int64], w_own: NDArray[np.float64], t: _Table
) -> NDArray[np.float64]:
    """S(o, u) in float64 for rows x whose current labels are `own` (self excluded)."""
    x64 = x.astype(np.float64)
    num = x64 @ t.m64_t
    den = np.broadcast_to(t.w, num.shape).copy()
    cnt = np.broadcast_to(t.counts, num.shape).copy()
    r = np.flatnonzero(own >= 0)
    u = own[r]
    num[r, u] -= w_own[r] * np.einsum("ij,ij->i", x64[r], x64[r])
    den[r, u] -= w_own[r]
    cnt[r, u] -= 1
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(cnt > 0, num / den, -np.inf)


def _decide(
    x: NDArray[np.float32],
    self_dot: NDArray[np.float32],
    own: NDArray[np.int64],
    w_own: NDArray[np.float64],
    t: _Table,
    cfg: PropagationConfig,
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Labels and confidences of rows x: float32 scores, float64 where the bound says so."""
    if not len(t.counts):  # no label anywhere: nothing to propagate
        return np.full(len(x), -1, np.int64), np.full(len(x), np.nan)
    rows = np.arange(len(x))
    s = x @ t.mean32_t  # (c, U) o · m_u: S(o, u) for every label o does not hold itself
    s[:, t.counts == 0] = -np.inf
    # |fl32(x · m) − x · m| <= (D + 2) u ‖x‖ ‖m‖ (inner product, rounding of m); 2x for slack
    k = 2.0 * (x.shape[1] + 3) * _U32 * (1.0 + NORM_TOL)
    err = np.full(len(x), k * t.mean_norm_max)
    r = np.flatnonzero(own >= 0)
    if len(r):
        u, w = own[r], w_own[r]
        den = t.w[u] - w
        alone = t.counts[u] <= 1
        with np.errstate(divide="ignore", invalid="ignore"):
            s_own = (s[r, u].astype(np.float64) * t.w[u] - w * self_dot[r]) / den
            e_own = k * (t.norm_m[u] + w) / den
        s[r, u] = np.where(alone, -np.inf, s_own)
        err[r] = np.maximum(err[r], np.where(alone, 0.0, e_own))
    arg = s.argmax(axis=1)
    best = s[rows, arg].astype(np.float64)
    s[rows, arg] = -np.inf
    second = s.max(axis=1).astype(np.float64)
    lim = label_limits(cfg, len(t.counts)) + cfg.score_tol
    limit = lim[arg]
    above = best > limit
    with np.errstate(invalid="ignore"):
        near_limit = np.abs(best - limit) <= 2 * err
        # With per-label limits a near tie decides the limit too, labelled or not.
        tied = best - second <= cfg.score_tol + 2 * err
        near_tie = tied if cfg.label_thresholds is not None else above & tied
    unsure = near_limit | near_tie
    labels = np.where(above, arg, -1).astype(np.int64)
    conf = np.where(above, best, np.nan)
    redo = np.flatnonzero(unsure)
    if len(redo):
        exact = _scores_exact(x[redo], own[redo], w_own[redo], t)
        top = exact.max(axis=1)
        win = np.argmax(exact >= (top - cfg.score_tol)[:, None], axis=1)
        ok = top > lim[win]
        labels[redo] = np.where(ok, win, -1)
        conf[redo] = np.where(ok, exact[np.arange(len(redo)), win], np.nan)
    return labels, conf


def propagate(
    embeddings: ArrayLike,
    labels: ArrayLike,
    fixed: ArrayLike,
    initial: ArrayLike | None = None,
    config: PropagationConfig | None = None,
) -> PropagationResult:
    """Label propagation, batch order, vectorised: same labels as `propagate_reference`.

    Per pass: one chunked float32 product (N × D)·(D × U) and O(changed · D) float64 work to
    keep M_u up to date; memory beyond the input is O(N + chunk_rows · (D + U) + U · D).
    """
    cfg = config or PropagationConfig()
    inp = _inputs(embeddings, labels, fixed, initial, cfg)
    n, dim = inp.e.shape
    chunk = cfg.chunk_rows
    self_dot = _self_dots(inp.e, chunk)
    free = ~inp.fixed
    n_free = int(free.sum())
    lab = inp.labels.copy()
    conf = np.full(n, np.nan)
    sums = _Sums(inp.n_labels, dim)
    sums.add(inp, np.arange(n), lab, +1, chunk)
    changed_log: list[int] = []
    for _ in range(cfg.max_iterations if n_free else 0):
        t = _table(sums)
        new = lab.copy()
        for s in range(0, n, chunk):
            sl = slice(s, min(n, s + chunk))
            f = np.flatnonzero(free[sl])
            if not len(f):
                continue
            x = inp.e[sl] if len(f) == sl.stop - s else inp.e[sl][f]
            got, c = _decide(x, self_dot[sl][f], lab[sl][f], inp.weight[sl][f], t, cfg)
            new[s + f], conf[s + f] = got, c
        moved = np.flatnonzero(new != lab)
        sums.add(inp, moved, lab[moved], -1, chunk)
        sums.add(inp, moved, new[moved], +1, chunk)
        lab = new
        changed_log.append(len(moved))
        if len(moved) < cfg.stop_fraction * n_free:
            break
    return PropagationResult(lab, conf, len(changed_log), tuple(changed_log), "batch", n_free)


def best_scores(
    embeddings: ArrayLike,
    labels: ArrayLike,
    fixed: ArrayLike,
    initial: ArrayLike | None = None,
    config: PropagationConfig | None = None,
) -> NDArray[np.float64]:
    """Each non-fixed node's highest S(o, u) against the labels as given (NaN for fixed nodes).

    float64; −inf where no label has a node. Costs about one `propagate` pass (in float64).
    """
    cfg = config or PropagationConfig()
    inp = _inputs(embeddings, labels, fixed, initial, cfg)
    _self_dots(inp.e, cfg.chunk_rows)
    out = np.where(inp.fixed, np.nan, -np.inf)
    if inp.n_labels == 0:
        return out
    sums = _Sums(inp.n_labels, inp.e.shape[1])
    sums.add(inp, np.arange(len(out)), inp.labels, +1, cfg.chunk_rows)
    t = _table(sums)
    for s in range(0, len(out), cfg.chunk_rows):
        f = s + np.flatnonzero(~inp.fixed[s : s + cfg.chunk_rows])
        if len(f):
            out[f] = _scores_exact(inp.e[f], inp.labels[f], inp.weight[f], t).max(axis=1)
    return out


def suggest_threshold(
    embeddings: ArrayLike,
    labels: ArrayLike,
    fixed: ArrayLike,
    initial: ArrayLike | None = None,
    config: PropagationConfig | None = None,
    *,
    bins: int = 256,
) -> float:
    """A threshold from the graph itself: Otsu's cut of the non-fixed nodes' best seed scores.

    The best scores of a Reminiscence are bimodal: appearances of a taught object score high,
    everything else (other objects, background, merged boxes) low; Otsu's method puts the cut
    where the two groups' between-class variance is largest. Uses no truth. With one mode only
    (nothing in the Reminiscence looks like any taught object) the cut is meaningless: check it.
    """
    s = best_scores(embeddings, labels, fixed, initial, config)
    s = s[np.isfinite(s)]
    if len(s) < 2 or s.min() == s.max():
        raise ValueError("need at least two distinct scores of non-fixed nodes to calibrate")
    hist, edges = np.histogram(s, bins=bins)
    p = hist / hist.sum()
    centres = (edges[:-1] + edges[1:]) / 2
    w0 = np.cumsum(p)[:-1]
    mu0 = np.cumsum(p * centres)[:-1]
    mu_t = float((p * centres).sum())
    with np.errstate(divide="ignore", invalid="ignore"):
        between = (mu_t * w0 - mu0) ** 2 / (w0 * (1.0 - w0))
    return float(edges[1:][int(np.nanargmax(between))])


@dataclass(frozen=True)
class PropagationMetrics:
    accuracy: float  # propagated nodes whose label is their true object (NaN: none propagated)
    coverage: dict[int, float]  # per object: its non-fixed true appearances that got its label
    coverage_mean: float  # mean over the objects with at least one non-fixed appearance
    invalid_rate: float  # propagated labels on boxes that are no object (background, merged)
    n_propagated: int

    def flat(self) -> dict[str, float]:
        """The benchmark-file form: flat name -> number."""
        return {
            "accuracy": self.accuracy,
            "coverage_mean": self.coverage_mean,
            "invalid_rate": self.invalid_rate,
            "n_propagated": float(self.n_propagated),
        }


def propagation_metrics(
    pred_labels: ArrayLike,
    true_labels: ArrayLike,
    is_object_box: ArrayLike,
    propagated_mask: ArrayLike,
    fixed: ArrayLike,
) -> PropagationMetrics:
    """Score propagated labels against truth (sim truth, benchmarks only; paper Tab. III style).

    true_labels: the object each node shows (−1: none of the taught objects); is_object_box:
    whether the box holds one whole object at all; fixed: the seed, excluded from coverage.
    """
    pred, true = np.asarray(pred_labels), np.asarray(true_labels)
    valid, prop, fix = (np.asarray(a, bool) for a in (is_object_box, propagated_mask, fixed))
    if not pred.shape == true.shape == valid.shape == prop.shape == fix.shape:
        raise ValueError("all arrays must be (N,) of one length")
    n_prop = int(prop.sum())
    accuracy = float(np.mean(pred[prop] == true[prop])) if n_prop else math.nan
    invalid = float(np.mean(~valid[prop])) if n_prop else math.nan
    candidates = ~fix
    coverage = {}
    for u in np.unique(true[candidates & (true >= 0)]):
        mine = candidates & (true == u)
        coverage[int(u)] = float(np.mean(pred[mine] == u))
    mean = float(np.mean(list(coverage.values()))) if coverage else math.nan
    return PropagationMetrics(accuracy, coverage, mean, invalid, n_prop)
