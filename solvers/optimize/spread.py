"""Spread-rule convergence of the multi-objective GA (App. B, eq. B.10–B.16).

Clean forms implemented (the PDF text is garbled; decisions in docs/decisions.md):

* B.10  d_avg = sqrt( Σ_finite (d_i − d_mean)² / n_finite ), d_i the crowding
  distances (eq. B.9: summed over objectives, ``crowding_distance``) of the rank-1 designs that are finite (extremes have d = ∞).
* B.11  d_extreme = Σ_{n=1..n_obj} ‖ f_old^{min,n} − f_new^{min,n} ‖₂, with
  f^{min,n} the objective vector of the rank-1 design with the lowest objective n.
* B.12  s_gen = (d_extreme + d_avg) / (d_extreme + n_obj·d_avg)  (0/0 → 0).
* B.13–B.14  s_mean = mean of the last n_stall spreads.
* B.15  Δs = (1/n_stall) Σ_{i=1}^{n_stall−1} 0.5^{n_stall−i} |(s_{η(i)+1} − s_{η(i)}) / (1 + s_{η(i)})|.
* B.16  converged ⇔ Δs ≤ ε_spread and s_new ≤ s_mean.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = ["crowding_distance", "front_spread", "spread_change", "spread_converged", "rank1_mask"]


def rank1_mask(F: np.ndarray, cv: np.ndarray | None = None) -> np.ndarray:
    """Boolean mask of the rank-1 (non-dominated, feasible-first) rows of F."""
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
    F = np.asarray(F, float)
    idx = np.arange(len(F))
    if cv is not None:
        cv = np.asarray(cv, float).ravel()
        feas = cv <= 0
        if feas.any():
            idx = idx[feas]
        else:
            best = cv == cv.min()
            m = np.zeros(len(F), bool)
            m[best] = True
            return m
    fronts = NonDominatedSorting().do(F[idx], only_non_dominated_front=True)
    m = np.zeros(len(F), bool)
    m[idx[np.asarray(fronts, int)]] = True
    return m


def _extremes(F1: np.ndarray) -> np.ndarray:
    """Objective vectors of the designs with the lowest value of each objective (n_obj × n_obj)."""
    return np.array([F1[int(np.argmin(F1[:, n]))] for n in range(F1.shape[1])])


def crowding_distance(F: np.ndarray) -> np.ndarray:
    """Crowding distance (App. B eq. B.9, as MATLAB's gamultiobj): per objective the
    range-normalised gap between a design's neighbours, summed over objectives;
    the extreme designs of every objective get ∞."""
    F = np.asarray(F, float)
    n, m = F.shape
    d = np.zeros(n)
    if n <= 2:
        return np.full(n, np.inf)
    for j in range(m):
        order = np.argsort(F[:, j], kind="stable")
        f = F[order, j]
        rng = f[-1] - f[0]
        d[order[0]] = d[order[-1]] = np.inf
        if rng > 0:
            d[order[1:-1]] += (f[2:] - f[:-2]) / rng
    return d


def front_spread(F1: np.ndarray, prev_extremes: np.ndarray | None) -> tuple[float, np.ndarray]:
    """Spread s_gen of a rank-1 front F1 (eq. B.10–B.12); returns (s_gen, extremes).

    With no previous generation d_extreme = 0.
    """
    F1 = np.asarray(F1, float)
    n_obj = F1.shape[1]
    ext = _extremes(F1)
    d = crowding_distance(F1)
    fin = d[np.isfinite(d)]
    d_avg = float(np.sqrt(np.mean((fin - fin.mean()) ** 2))) if fin.size else 0.0
    d_ext = 0.0 if prev_extremes is None else float(np.sum(np.linalg.norm(prev_extremes - ext, axis=1)))
    den = d_ext + n_obj * d_avg
    s = (d_ext + d_avg) / den if den > 0 else 0.0
    return s, ext


def spread_change(history: Sequence[float], n_stall: int) -> float:
    """Δs of eq. B.15 over the last n_stall spreads (inf if fewer are available)."""
    if len(history) < n_stall:
        return float("inf")
    s = np.asarray(history[-n_stall:], float)
    total = 0.0
    for i in range(1, n_stall):           # i = 1 .. n_stall-1, s[i-1] = s_η(i)
        total += 0.5 ** (n_stall - i) * abs((s[i] - s[i - 1]) / (1.0 + s[i - 1]))
    return total / n_stall


def spread_converged(history: Sequence[float], n_stall: int, eps: float) -> bool:
    """Eq. B.16: Δs ≤ ε and the newest spread ≤ the mean of the last n_stall."""
    if len(history) < n_stall:
        return False
    s_mean = float(np.mean(history[-n_stall:]))
    return spread_change(history, n_stall) <= eps and history[-1] <= s_mean
