"""Where model and recording disagree: marker (span) × axis × phase, vs the noise floor (SPEC §11 (1)).

Input: the systematic residual ``bias = model − cycle mean`` at each sample
(n, M, 3), the sample phases τ, the per-marker/axis scatter σ (single samples
about the cycle mean) and the τ of phases A–D. Output: a :class:`Localisation`
with the RMS bias per (marker, axis, phase window) and per (marker, axis, fine
bin), its ratio to σ ("× the noise floor") and its significance against the
standard error of the cycle mean in that cell, plus a one-line summary such
as "outboard markers (S420, S500), z, at both stroke transitions, 3.1× the noise floor".

Phase windows: each of A (mid-upstroke), B (UDT), C (mid-downstroke), D (DUT)
owns the quarter of the cycle centred on it (±1/8 cycle).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Localisation", "localise", "PHASE_WORDS"]

PHASE_WORDS = {"A": "mid-upstroke", "B": "the upstroke-to-downstroke transition",
               "C": "mid-downstroke", "D": "the downstroke-to-upstroke transition"}
_AXES = ("x", "y", "z")


@dataclass(frozen=True, eq=False)
class Localisation:
    """The mismatch broken down (module docstring). Arrays are (M, 3, 4) for windows A–D and (M, 3, F) fine.

    rms_window_m, ratio_window (rms/σ), z_window (rms / the RMS a perfect model would show, from the cycle mean's own noise);
    rms_fine_m, ratio_fine; labels; distance_m; overall_ratio: RMS bias over everything / RMS σ;
    markers, axis, phases: the dominant ones; summary: one line; significant: any cell above 3 s.e.
    """

    labels: tuple[str, ...]
    distance_m: np.ndarray
    rms_window_m: np.ndarray
    ratio_window: np.ndarray
    z_window: np.ndarray
    rms_fine_m: np.ndarray
    ratio_fine: np.ndarray
    fine_edges: np.ndarray
    overall_ratio: float
    markers: tuple[str, ...]
    axis: str
    phases: tuple[str, ...]
    peak_ratio: float
    significant: bool
    summary: str

    def to_dict(self) -> dict:
        return {"summary": self.summary, "markers": list(self.markers), "axis": self.axis,
                "phases": list(self.phases), "peak_ratio_to_noise": self.peak_ratio,
                "overall_ratio_to_noise": self.overall_ratio, "significant": self.significant,
                "ratio_by_window": {lab: {ax: {ph: float(self.ratio_window[j, a, p]) for p, ph in enumerate("ABCD")}
                                          for a, ax in enumerate(_AXES)} for j, lab in enumerate(self.labels)}}


def _windows(tau: np.ndarray, phase_tau: dict) -> np.ndarray:
    """Window index 0..3 (A..D) of each τ: the nearest phase event on the circle."""
    ev = np.array([phase_tau[k] for k in "ABCD"])
    d = np.abs(((tau[:, None] - ev[None, :]) + 0.5) % 1.0 - 0.5)
    return np.argmin(d, axis=1)


def _span_words(distance: np.ndarray, chosen: np.ndarray) -> str:
    lo, hi = float(np.min(distance)), float(np.max(distance))
    span = max(hi - lo, 1e-9)
    pos = (distance[chosen] - lo) / span
    if chosen.all():
        return "all markers"
    if np.all(pos >= 0.5):
        return "outboard markers"
    if np.all(pos <= 0.5):
        return "inboard markers"
    return "markers"


def _phase_words(phases: tuple[str, ...]) -> str:
    s = set(phases)
    if s == {"A", "B", "C", "D"}:
        return "through the whole cycle"
    if s == {"B", "D"}:
        return "at both stroke transitions"
    if s == {"A", "C"}:
        return "at mid-stroke in both strokes"
    return "at " + " and ".join(PHASE_WORDS[p] for p in sorted(s))


def localise(bias_m: np.ndarray, tau: np.ndarray, sigma_m: np.ndarray, phase_tau: dict,
             labels: tuple[str, ...], distance_m: np.ndarray, *, fine_bins: int = 20,
             share: float = 0.5, mean_params: int = 51) -> Localisation:
    """Break down ``bias_m`` (n, M, 3; NaN = no sample) by marker, axis and phase (module docstring).

    ``mean_params``: coefficients of the cycle-mean fit per marker/axis (2H + 1).
    ``share``: a marker / phase window counts as "where" if its mean-square bias on
    the dominant axis is at least this fraction of the largest one.
    """
    bias = np.asarray(bias_m, float)
    tau = np.asarray(tau, float) % 1.0
    sigma = np.asarray(sigma_m, float)
    if bias.ndim != 3 or bias.shape[2] != 3 or bias.shape[0] != tau.size:
        raise ValueError(f"bias_m has shape {bias.shape}; expected (n_samples={tau.size}, n_markers, 3)")
    if sigma.shape != bias.shape[1:]:
        raise ValueError(f"sigma_m has shape {sigma.shape}; expected {bias.shape[1:]}")
    if np.any(~np.isfinite(sigma)) or np.any(sigma <= 0):
        raise ValueError("sigma_m must be finite and positive (the cycle-to-cycle scatter per marker and axis)")
    M = bias.shape[1]
    win = _windows(tau, phase_tau)
    fine = np.minimum((tau * fine_bins).astype(int), fine_bins - 1)
    ms_w = np.zeros((M, 3, 4))
    cnt_w = np.zeros((M, 3, 4))
    ms_f = np.zeros((M, 3, fine_bins))
    cnt_f = np.zeros((M, 3, fine_bins))
    for j in range(M):
        for a in range(3):
            v = bias[:, j, a]
            ok = np.isfinite(v)
            ms_w[j, a] = np.bincount(win[ok], weights=v[ok] ** 2, minlength=4)
            cnt_w[j, a] = np.bincount(win[ok], minlength=4)
            ms_f[j, a] = np.bincount(fine[ok], weights=v[ok] ** 2, minlength=fine_bins)
            cnt_f[j, a] = np.bincount(fine[ok], minlength=fine_bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        rms_w = np.sqrt(ms_w / cnt_w)
        rms_f = np.sqrt(ms_f / cnt_f)
    rms_w = np.nan_to_num(rms_w)
    rms_f = np.nan_to_num(rms_f)
    ratio_w = rms_w / sigma[:, :, None]
    ratio_f = rms_f / sigma[:, :, None]
    # significance: the cycle mean is a fit with ``mean_params`` coefficients per marker and axis, so
    # a perfect model's bias has RMS ≈ σ·sqrt(p/n) in every cell (n valid samples of that marker/axis)
    n_ma = np.maximum(cnt_w.sum(axis=2), 1)
    expected = sigma * np.sqrt(mean_params / n_ma)
    z_w = rms_w / expected[:, :, None]
    ok_all = np.isfinite(bias)
    overall = math.sqrt(float(np.mean(bias[ok_all] ** 2))) / math.sqrt(float(np.mean(sigma ** 2)))
    # dominant axis: largest total mean-square ratio
    energy_axis = np.sum(ratio_w ** 2, axis=(0, 2))
    a_dom = int(np.argmax(energy_axis))
    e_marker = np.sum(ratio_w[:, a_dom, :] ** 2, axis=1)
    chosen = e_marker >= share * e_marker.max() if e_marker.max() > 0 else np.ones(M, bool)
    e_phase = np.sum(ratio_w[chosen, a_dom, :] ** 2, axis=0)
    ph_sel = tuple("ABCD"[p] for p in range(4) if e_phase[p] >= share * e_phase.max()) if e_phase.max() > 0 \
        else tuple("ABCD")
    peak = float(np.max(ratio_w[chosen][:, a_dom, [("ABCD").index(p) for p in ph_sel]]))
    significant = bool(np.any(z_w > 3.0))
    mk = tuple(lab for lab, c in zip(labels, chosen) if c)
    dist = np.asarray(distance_m, float)
    where = _span_words(dist, chosen)
    summary = (f"{where} ({', '.join(mk)}), {_AXES[a_dom]}, {_phase_words(ph_sel)}, "
               f"{peak:.1f}× the noise floor")
    if not significant:
        summary = f"no single phase window stands out from the noise (largest: {summary})"
    return Localisation(tuple(labels), dist, rms_w, ratio_w, z_w, rms_f, ratio_f,
                        np.linspace(0, 1, fine_bins + 1), overall, mk, _AXES[a_dom], ph_sel, peak,
                        significant, summary)
