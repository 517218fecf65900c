"""Cycle analysis of a benchtop recording (dissertation §3.7.1; SPEC §7).

Steps, as in §3.7.1:

1. Driver angle φDr(t) from the wing-root marker and the first spar marker:
   the rotation about +x of the line root→marker, ``atan2(Δz, Δy)`` (z down, so
   φDr > 0 is the wing below the horizontal). :func:`driver_angle`.
2. Mid-upstroke instants (phase A): φDr crosses 0 while decreasing (the wing
   moves up, −z). Each crossing is found by interpolation — a local quadratic
   least-squares fit of φDr(t) over ±1/8 period around the sign change, solved
   for its root — so camera noise does not bias it. :func:`mid_upstroke_crossings`.
3. Per-cycle period = next start − this start; mean frequency = cycles / span.
4. Each sample's time is normalised by its cycle's period (τ ∈ [0, 1)); all
   cycles are pooled and a moving average (window = number of cycles, at most
   ``window``) runs over the pooled samples in τ order. :func:`cycle_average`.
5. The driver angle is smoothed by a global Fourier series in τ (Klein &
   Morelli's global Fourier smoothing; the number of harmonics chosen by BIC),
   which gives analytic first and second derivatives and the twice-differentiable
   periodic driver function :class:`FourierSeries` for the DSNM.
6. Averaged positions and driver are resampled to 800 Hz over the mean period.
7. The CCM bending angle from the two markers either side of the CCM:
   :func:`ccm_angle`.
8. Cycle-to-cycle scatter (each cycle against the average) is the noise floor.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from geometry.validate import check_positive, check_range
from .recording import Recording

__all__ = [
    "FourierSeries", "CycleAverage", "driver_angle", "line_angle", "mid_upstroke_crossings", "refine_crossings",
    "fourier_fit", "fourier_design", "phase_locked_starts", "cycle_average", "ccm_angle", "ccm_marker_pairs",
    "PHASES",
]

PHASES = ("A", "B", "C", "D")


@dataclass(frozen=True, eq=False)
class FourierSeries:
    """A periodic, infinitely differentiable function of time.

    ``f(t) = a[0] + Σ_k a[k] cos(2πk f0 (t − t0)) + b[k] sin(2πk f0 (t − t0))``,
    k = 1..K, with ``f0 = frequency_hz``. Used as the DSNM driver φDr(t) [rad]
    (``__call__``, ``d1`` = dφ/dt [rad/s], ``d2`` = d²φ/dt² [rad/s²]).
    """

    frequency_hz: float
    a: np.ndarray
    b: np.ndarray
    t0_s: float = 0.0

    @property
    def harmonics(self) -> int:
        return int(len(self.a) - 1)

    def _basis(self, t):
        t = np.asarray(t, dtype=float)
        w = 2 * math.pi * self.frequency_hz
        k = np.arange(1, len(self.a))
        arg = np.multiply.outer(t - self.t0_s, w * k)
        return np.cos(arg), np.sin(arg), w * k

    def __call__(self, t):
        c, s, _ = self._basis(t)
        return self.a[0] + c @ self.a[1:] + s @ self.b[1:]

    def d1(self, t):
        c, s, wk = self._basis(t)
        return (-s * wk) @ self.a[1:] + (c * wk) @ self.b[1:]

    def d2(self, t):
        c, s, wk = self._basis(t)
        return (-c * wk**2) @ self.a[1:] + (-s * wk**2) @ self.b[1:]

    def triple(self, t: float) -> tuple[float, float, float]:
        """(φ, φ̇, φ̈) at one time t [s] — the DSNM driver-function signature (scalar, fast path)."""
        w = 2 * math.pi * self.frequency_hz
        x = w * (float(t) - self.t0_s)
        phi, d1, d2 = float(self.a[0]), 0.0, 0.0
        for k in range(1, len(self.a)):
            wk = w * k
            c, s = math.cos(k * x), math.sin(k * x)
            ak, bk = float(self.a[k]), float(self.b[k])
            phi += ak * c + bk * s
            d1 += wk * (bk * c - ak * s)
            d2 -= wk * wk * (ak * c + bk * s)
        return phi, d1, d2

    def as_driver(self):
        """A callable ``t -> (φ, φ̇, φ̈)`` for ``solvers.dsnm`` (custom driver)."""
        return self.triple

    def to_dict(self) -> dict:
        return {"frequency_hz": self.frequency_hz, "a": self.a.tolist(), "b": self.b.tolist(), "t0_s": self.t0_s}

    @classmethod
    def from_dict(cls, d: dict) -> "FourierSeries":
        a = np.asarray(d["a"], float)
        b = np.asarray(d["b"], float)
        if a.shape != b.shape or a.ndim != 1 or a.size < 1:
            raise ValueError("FourierSeries a and b must be equal-length 1-D lists")
        return cls(check_positive("frequency_hz", d["frequency_hz"], "Hz"), a, b, float(d.get("t0_s", 0.0)))


def line_angle(p_root: np.ndarray, p_out: np.ndarray) -> np.ndarray:
    """Rotation about +x [rad] of the line p_root→p_out: ``atan2(Δz, Δy)`` (z down)."""
    d = np.asarray(p_out, float) - np.asarray(p_root, float)
    return np.arctan2(d[..., 2], d[..., 1])


def driver_angle(rec: Recording, pair: tuple[str, str] = ("WR", "S020")) -> np.ndarray:
    """Driver angle φDr [rad] per frame from the wing-root marker and the first spar marker (§3.7.1)."""
    return line_angle(rec.marker(pair[0]), rec.marker(pair[1]))


def _local_root(t: np.ndarray, y: np.ndarray, i: int, half: int) -> float | None:
    """Root of a quadratic LSQ fit of y(t) on samples [i-half+1, i+half] that lies in [t[i], t[i+1]] ± 1 step."""
    lo, hi = max(0, i - half + 1), min(len(t), i + half + 1)
    tt, yy = t[lo:hi], y[lo:hi]
    ok = np.isfinite(yy)
    if ok.sum() < 5:
        return None
    tc = t[i]
    c = np.polyfit(tt[ok] - tc, yy[ok], 2)
    roots = np.roots(c)
    roots = roots[np.isreal(roots)].real
    dt = t[i + 1] - t[i]
    good = [r for r in roots if -3 * dt <= r <= 4 * dt and (2 * c[0] * r + c[1]) < 0]
    if not good:
        # fall back to linear interpolation of the raw sign change
        if np.isfinite(y[i]) and np.isfinite(y[i + 1]) and y[i] != y[i + 1]:
            return float(t[i] + y[i] / (y[i] - y[i + 1]) * dt)
        return None
    r = min(good, key=lambda r: abs(r - 0.5 * dt))
    return float(tc + r)


def mid_upstroke_crossings(t: np.ndarray, phi: np.ndarray, min_period_s: float | None = None) -> np.ndarray:
    """Times [s] at which φDr crosses 0 while decreasing (phase A, mid upstroke).

    Dropouts (NaN) are bridged by linear interpolation for detection only. A
    smoothed copy (moving mean over ~1/16 of the rough period) finds sign
    changes; crossings closer than half a period to the previous one are
    ignored; each crossing is refined on the raw samples by a local quadratic
    fit over ±1/8 of the period.
    """
    t = np.asarray(t, float)
    phi = np.asarray(phi, float)
    ok = np.isfinite(phi)
    if ok.sum() < 8:
        raise ValueError("driver angle: fewer than 8 valid samples; cannot find cycles")
    y = np.interp(t, t[ok], phi[ok])
    dt = float(np.median(np.diff(t)))
    yc = y - np.mean(y)
    # rough period from the spectrum of the driver
    spec = np.abs(np.fft.rfft(yc * np.hanning(len(yc))))
    freqs = np.fft.rfftfreq(len(yc), dt)
    spec[0] = 0
    f_rough = freqs[int(np.argmax(spec))] if len(spec) > 2 else 0.0
    T_rough = 1.0 / f_rough if f_rough > 0 else (t[-1] - t[0])
    if min_period_s is None:
        min_period_s = 0.5 * T_rough
    w = max(1, int(round(T_rough / 16 / dt)))
    ker = np.ones(w) / w
    ys = np.convolve(np.pad(y, (w // 2, w - 1 - w // 2), mode="edge"), ker, mode="valid")
    idx = np.flatnonzero((ys[:-1] >= 0) & (ys[1:] < 0))
    half = max(3, int(round(T_rough / 8 / dt)))
    out: list[float] = []
    for i in idx:
        # the raw sign change nearest the smoothed one
        j0, j1 = max(0, i - w), min(len(y) - 1, i + w)
        cand = [j for j in range(j0, j1) if y[j] >= 0 > y[j + 1]]
        j = min(cand, key=lambda j: abs(j - i)) if cand else i
        r = _local_root(t, phi, j, half)
        if r is None:
            continue
        if out and r - out[-1] < min_period_s:
            continue
        out.append(r)
    if len(out) < 2:
        raise ValueError(f"driver angle crosses the horizontal plane upward {len(out)} time(s); "
                         "at least 2 mid-upstroke crossings (one whole cycle) are needed")
    return np.asarray(out)


def _pooled_tau(t: np.ndarray, starts: np.ndarray):
    cyc = np.searchsorted(starts, t, side="right") - 1
    inside = (cyc >= 0) & (cyc < starts.size - 1)
    ci = cyc[inside]
    periods = np.diff(starts)
    return inside, (t[inside] - starts[ci]) / periods[ci]


def refine_crossings(t: np.ndarray, phi: np.ndarray, starts: np.ndarray, max_harmonics: int = 30,
                     iterations: int = 2) -> np.ndarray:
    """Refine mid-upstroke times by template matching (our addition to §3.7.1's interpolation).

    The cycle-averaged driver F(τ) (Fourier series, from the current starts) is
    the template; each crossing c is shifted by the Gauss–Newton least-squares
    δ minimising Σ (φ(t) − F((t − c − δ)/T))² over samples within ±T/4 of c,
    where the template's own zero crossing sits at τ = 0. Uses ~2× the samples
    of the local quadratic with one unknown instead of three, so the start
    times (and frequency) are less noisy. Crossings without enough samples
    around them are left as they are.
    """
    t = np.asarray(t, float)
    phi = np.asarray(phi, float)
    ok = np.isfinite(phi)
    starts = np.array(starts, float)
    for _ in range(iterations):
        inside, tau = _pooled_tau(t, starts)
        a, b, _K = fourier_fit(tau, phi[inside], max_harmonics=max_harmonics)
        T = float((starts[-1] - starts[0]) / (starts.size - 1))
        F = FourierSeries(1.0 / T, a, b)
        # template zero crossing nearest τ = 0 (decreasing)
        z = 0.0
        for _n in range(20):
            d = F.d1(z)
            if d == 0:
                break
            step = float(F(z) / d)
            z -= step
            if abs(step) < 1e-12:
                break
        if not abs(z) < 0.1 * T:
            z = 0.0
        new = starts.copy()
        for j, c in enumerate(starts):
            sel = ok & (np.abs(t - c) <= T / 4)
            if sel.sum() < 8:
                continue
            tt, yy = t[sel], phi[sel]
            delta = 0.0
            for _n in range(4):
                x = tt - c - delta + z
                r = yy - F(x)
                g = F.d1(x)  # ∂r/∂δ
                den = float(g @ g)
                if den <= 0:
                    break
                step = -float(g @ r) / den
                delta += step
                if abs(step) < 1e-9:
                    break
            if abs(delta) < T / 8:
                new[j] = c + delta
        starts = new
    return starts


def fourier_design(tau: np.ndarray, harmonics: int) -> np.ndarray:
    """Design matrix [1, cos 2πkτ, sin 2πkτ] (k = 1..H) for periodic least squares."""
    tau = np.asarray(tau, float)
    k = np.arange(1, harmonics + 1)
    arg = 2 * np.pi * np.multiply.outer(tau, k)
    return np.concatenate([np.ones((tau.size, 1)), np.cos(arg), np.sin(arg)], axis=1)


def phase_locked_starts(t: np.ndarray, phi: np.ndarray, raw: np.ndarray, channels: np.ndarray,
                         harmonics: int = 8) -> np.ndarray:
    """Cycle boundaries from one phase model fitted to the whole recording.

    Single crossings carry the driver marker's noise (≈1–3 ms at 20 mm from the root, i.e.
    millimetres at the tip), which would add cycle-to-cycle timing scatter. Instead one phase
    τ(t) = f·(t − t0) (one frequency for the recording) is fitted to the driver angle and to
    every spar-marker coordinate in ``channels`` (n, C) at once, each channel with its own
    Fourier series of ``harmonics`` in τ solved linearly inside (variable projection) and
    weighted by its own scatter; the spar markers fix the frequency far better than the
    20 mm driver line can. The origin τ = 0 is then put where the driver's fitted series
    crosses 0 downward (phase A), as the crossings define it. Period changes within the
    recording are left to the cycle-to-cycle scatter (the noise floor).
    """
    from scipy.optimize import least_squares

    raw = np.asarray(raw, float)
    channels = np.asarray(channels, float).reshape(len(t), -1)

    chans = [phi] + [channels[:, i] for i in range(channels.shape[1])]
    masks = [np.isfinite(c) for c in chans]
    # robust start: the median crossing interval, each crossing given its integer cycle index (a
    # missed or spurious crossing then does not shift the others), and a line through them
    f_med = float(1.0 / np.median(np.diff(raw)))
    k = np.round((raw - raw[0]) * f_med)
    keep = np.abs((raw - raw[0]) * f_med - k) < 0.25
    if keep.sum() >= 2 and np.ptp(k[keep]) > 0:
        slope, t00 = np.polyfit(k[keep], raw[keep], 1)
        f0 = float(1.0 / slope)
        t00 = float(t00)
    else:
        f0, t00 = f_med, float(raw[0])
    w = np.ones(len(chans))

    def per_channel(x):
        out = []
        for c, m in zip(chans, masks):
            X = fourier_design((x[1] * (t[m] - x[0])) % 1.0, harmonics)
            coef, *_ = np.linalg.lstsq(X, c[m], rcond=None)
            out.append((c[m] - X @ coef, coef))
        return out

    def resid(x):
        return np.concatenate([wi * r for wi, (r, _) in zip(w, per_channel(x))])

    T0 = 1.0 / f0
    x = np.array([t00, f0])
    x_init = x.copy()
    for _ in range(2):  # weights from each channel's scatter, then refit
        w = np.array([1.0 / max(float(np.std(r)), 1e-12) for r, _ in per_channel(x)])
        x_new = least_squares(resid, x, x_scale=np.array([1e-3 * T0, 1e-3 * f0]), method="lm").x
        # a phase model may only refine the crossings, never jump to another frequency
        if abs(x_new[1] / f0 - 1) < 0.01 and np.sum(resid(x_new) ** 2) <= np.sum(resid(x) ** 2):
            x = x_new
    if abs(x[1] / f0 - 1) >= 0.01:
        x = x_init
    coef = per_channel(x)[0][1]
    fine = np.linspace(0, 1, 20001)[:-1]
    v = fourier_design(fine, harmonics) @ coef
    down = np.flatnonzero((v >= 0) & (np.roll(v, -1) < 0))
    if down.size == 0:
        return raw
    i = int(down[np.argmin(np.abs(((fine[down] + 0.5) % 1.0) - 0.5))])
    off = fine[i] + v[i] / (v[i] - v[(i + 1) % v.size]) * (fine[1] - fine[0])
    t0, f = x
    ok = np.isfinite(phi)
    n_lo = int(math.ceil(f * (t[ok][0] - t0) - off))
    n_hi = int(math.floor(f * (t[ok][-1] - t0) - off))
    out = np.array([t0 + (off + n) / f for n in range(n_lo, n_hi + 1)])
    return out if out.size >= 2 else raw


def fourier_fit(tau: np.ndarray, y: np.ndarray, max_harmonics: int = 30,
                harmonics: int | None = None) -> tuple[np.ndarray, np.ndarray, int]:
    """Least-squares Fourier series in normalised time τ (period 1).

    Returns (a, b, K). K is ``harmonics`` if given, else the K ≤ max_harmonics
    minimising BIC = n ln(RSS/n) + (2K+1) ln n (the global Fourier smoothing
    cut-off: harmonics below the noise are dropped).
    """
    tau = np.asarray(tau, float)
    y = np.asarray(y, float)
    ok = np.isfinite(y)
    tau, y = tau[ok], y[ok]
    n = y.size
    kmax = int(min(max_harmonics, max(0, (n - 1) // 2 - 1)))
    k = np.arange(1, kmax + 1)
    arg = 2 * math.pi * np.multiply.outer(tau, k)
    A = np.concatenate([np.ones((n, 1)), np.cos(arg), np.sin(arg)], axis=1)

    def solve(K):
        cols = [0] + list(range(1, K + 1)) + list(range(kmax + 1, kmax + 1 + K))
        coef, *_ = np.linalg.lstsq(A[:, cols], y, rcond=None)
        rss = float(np.sum((A[:, cols] @ coef - y) ** 2))
        return coef, rss

    if harmonics is not None:
        K = int(min(harmonics, kmax))
        coef, _ = solve(K)
    else:
        best = None
        for K in range(0, kmax + 1):
            coef_k, rss = solve(K)
            bic = n * math.log(max(rss, 1e-300) / n) + (2 * K + 1) * math.log(n)
            if best is None or bic < best[0]:
                best = (bic, K, coef_k)
        _, K, coef = best
    a = np.concatenate([[coef[0]], coef[1:K + 1]])
    b = np.concatenate([[0.0], coef[K + 1:2 * K + 1]])
    return a, b, K


def _circular_moving_average(tau: np.ndarray, v: np.ndarray, window: int, grid: np.ndarray) -> np.ndarray:
    """Moving average of pooled samples (τ, v) over ``window`` neighbours in τ order (periodic), at ``grid``."""
    ok = np.isfinite(v)
    tau, v = tau[ok], v[ok]
    if tau.size < 2:
        return np.full(grid.shape, np.nan)
    o = np.argsort(tau, kind="stable")
    ts, vs = tau[o], v[o]
    n = ts.size
    w = int(max(1, min(window, n)))
    lo = w // 2
    ext_v = np.concatenate([vs[n - lo:] if lo else vs[:0], vs, vs[:w - 1 - lo]])
    ext_t = np.concatenate([ts[n - lo:] - 1 if lo else ts[:0], ts, ts[:w - 1 - lo] + 1])
    cs = np.concatenate([[0.0], np.cumsum(ext_v)])
    ct = np.concatenate([[0.0], np.cumsum(ext_t)])
    avg_v = (cs[w:] - cs[:-w]) / w
    avg_t = (ct[w:] - ct[:-w]) / w  # centroid of each window in τ
    return np.interp(grid, avg_t, avg_v, period=1.0)


def ccm_marker_pairs(markers: dict[str, float], center_m: float, length_m: float
                     ) -> tuple[tuple[str, str], tuple[str, str]]:
    """The two spar markers just inboard of the CCM and the two just outboard of it.

    Returns ((inner, near_inboard), (near_outboard, outer)); each pair runs root→tip.
    """
    inb = sorted(((d, k) for k, d in markers.items() if d <= center_m - length_m / 2 + 1e-9))
    outb = sorted(((d, k) for k, d in markers.items() if d >= center_m + length_m / 2 - 1e-9))
    if len(inb) < 2 or len(outb) < 2:
        raise ValueError(f"CCM angle needs two markers on each side of the CCM "
                         f"({center_m - length_m / 2:.4g}–{center_m + length_m / 2:.4g} m); "
                         f"found {len(inb)} inboard and {len(outb)} outboard")
    return (inb[-2][1], inb[-1][1]), (outb[0][1], outb[1][1])


def ccm_angle(positions: np.ndarray, labels: Sequence[str], inboard: tuple[str, str],
              outboard: tuple[str, str]) -> np.ndarray:
    """CCM bending angle φ [rad] (about x) = angle of the outboard line − angle of the inboard line."""
    ix = {s: i for i, s in enumerate(labels)}
    p = np.asarray(positions, float)
    a_in = line_angle(p[..., ix[inboard[0]], :], p[..., ix[inboard[1]], :])
    a_out = line_angle(p[..., ix[outboard[0]], :], p[..., ix[outboard[1]], :])
    return a_out - a_in


@dataclass(frozen=True, eq=False)
class CycleAverage:
    """The average flapping cycle of a recording (SI; frames as the recording).

    Attributes:
        frequency_hz, period_s: mean flapping frequency [Hz] and period [s].
        periods_s: (n_cycles,) each cycle's period [s].
        starts_s: (n_cycles + 1,) mid-upstroke crossing times [s] bounding the cycles.
        tau: (n,) normalised time of the 800 Hz grid, τ = t / period_s ∈ [0, 1).
        times_s: (n,) τ · period_s [s].
        labels, positions_m: averaged marker positions (n, m, 3) [m].
        marker_distance_m: (m,) distance of each marker from the wing root along
            the spar [m] (from the rig; NaN if unknown) — the Y of eq. 3.34.
        driver: Fourier driver function φDr(t) [rad] with t in s from phase A.
        driver_rad, driver_rate_rad_s, driver_acc_rad_s2: driver on the grid.
        driver_avg_rad: the moving-average driver on the grid (before smoothing).
        ccm_angle_rad: (n,) averaged CCM bending angle, or None without a CCM.
        phase_tau: τ of phases A (0), B (UDT, φDr min), C (φDr crosses 0 upward), D (DUT, φDr max).
        scatter_m: (n, m) RMS 3-D distance of the individual cycles from the average.
        noise_floor_m: cycle-to-cycle scatter as one number — the eq. 3.34 RMSE of a
            single cycle against the average, over all cycles (trapezoid along the spar).
        mean_uncertainty_m: noise_floor_m / sqrt(n_cycles), the standard error of the average.
        driver_scatter_rad: RMS scatter of single-cycle driver angles about the average.
        reference_length_m: length for "% of half span" (the rig's).
        sample_rate_hz: grid rate (800 Hz by default).
    """

    frequency_hz: float
    period_s: float
    periods_s: np.ndarray
    starts_s: np.ndarray
    tau: np.ndarray
    times_s: np.ndarray
    labels: tuple[str, ...]
    positions_m: np.ndarray
    marker_distance_m: np.ndarray
    driver: FourierSeries
    driver_rad: np.ndarray
    driver_rate_rad_s: np.ndarray
    driver_acc_rad_s2: np.ndarray
    driver_avg_rad: np.ndarray
    ccm_angle_rad: np.ndarray | None
    phase_tau: dict
    scatter_m: np.ndarray
    noise_floor_m: float
    mean_uncertainty_m: float
    driver_scatter_rad: float
    reference_length_m: float
    sample_rate_hz: float
    n_cycles: int
    ccm_pairs: tuple | None = None
    driver_pair: tuple | None = None
    pooled_tau: np.ndarray | None = None
    window_used: int = 1

    def apply_averaging(self, values: np.ndarray) -> np.ndarray:
        """Pass model values on the τ grid (n, ...) through this recording's averaging.

        The model is sampled where the recording was (the pooled τ of every
        sample), moving-averaged with the same window and put back on the grid,
        so model and recording are compared after the same smoothing (the
        moving average is a low-pass filter; comparing an unfiltered model with
        a filtered recording biases stiffness and contact parameters).
        """
        v = np.asarray(values, float)
        if self.pooled_tau is None or self.window_used <= 1:
            return v
        flat = v.reshape(v.shape[0], -1)
        out = np.empty_like(flat)
        x = np.concatenate([self.tau, [1.0]])
        for j in range(flat.shape[1]):
            col = np.concatenate([flat[:, j], flat[:1, j]])
            at = np.interp(self.pooled_tau, x, col)
            out[:, j] = _circular_moving_average(self.pooled_tau, at, self.window_used, self.tau)
        return out.reshape(v.shape)

    @property
    def noise_floor_pct(self) -> float:
        return 100.0 * self.noise_floor_m / self.reference_length_m

    def marker(self, label: str) -> np.ndarray:
        return self.positions_m[:, self.labels.index(label), :]

    def phase_of(self, tau) -> np.ndarray:
        """Phase segment name per τ: 'A-B', 'B-C', 'C-D', 'D-A'."""
        tau = np.asarray(tau, float) % 1.0
        b, c, d = self.phase_tau["B"], self.phase_tau["C"], self.phase_tau["D"]
        edges = sorted([(0.0, "A-B"), (b, "B-C"), (c, "C-D"), (d, "D-A")])
        names = np.empty(tau.shape, dtype=object)
        for i, (e, name) in enumerate(edges):
            hi = edges[i + 1][0] if i + 1 < len(edges) else 1.0 + 1e-12
            names[(tau >= e) & (tau < hi)] = name
        return names

    def summary(self) -> dict:
        return {"cycles": self.n_cycles, "frequency_hz": self.frequency_hz, "period_s": self.period_s,
                "noise_floor_pct": self.noise_floor_pct, "driver_harmonics": self.driver.harmonics,
                "driver_scatter_deg": math.degrees(self.driver_scatter_rad),
                "phase_tau": dict(self.phase_tau)}


def trapezoid_weights(y: np.ndarray) -> np.ndarray:
    """Weights w with Σ w f ≈ (1/(y_max − y_min)) ∫ f dY by the trapezoid rule on sorted stations y."""
    y = np.asarray(y, float)
    o = np.argsort(y)
    ys = y[o]
    w = np.zeros_like(ys)
    if ys.size == 1:
        w[:] = 1.0
    else:
        d = np.diff(ys)
        w[:-1] += d / 2
        w[1:] += d / 2
        w /= w.sum()
    out = np.empty_like(w)
    out[o] = w
    return out


def cycle_average(rec: Recording, driver_pair: tuple[str, str] = ("WR", "S020"),
                  marker_distance_m: dict[str, float] | None = None, *,
                  reference_length_m: float = 0.5, rate_hz: float = 800.0, window: int = 107,
                  ccm_center_m: float | None = None, ccm_length_m: float | None = None,
                  relative_to: str | None = None, max_harmonics: int = 30, refine: bool = True) -> CycleAverage:
    """Average the flapping cycle of ``rec`` (§3.7.1; module docstring).

    Args:
        driver_pair: (wing-root label, first spar marker label).
        marker_distance_m: label → distance along the spar [m]; markers not in
            it are averaged but carry NaN distance (not used by eq. 3.34).
        reference_length_m: length for % figures (half span; rig.reference_length_m).
        rate_hz: resampling rate of the averaged cycle (800 Hz, §3.7.1).
        window: cap on the moving-average window (107 = the solid-spar run).
        ccm_center_m, ccm_length_m: the CCM along the spar, for the CCM angle.
        relative_to: subtract this marker (e.g. "WR") frame by frame first
            (§3.7: "all experimental data ... relative to the wing root marker").
        refine: refine each crossing by fitting the cycle-average driver template
            around it (:func:`refine_crossings`).
    """
    check_range("rate_hz", rate_hz, 10.0, 1e5, "Hz")
    check_range("window", window, 1, 1e6)
    t = rec.times_s
    phi = driver_angle(rec, driver_pair)
    starts = mid_upstroke_crossings(t, phi)
    if refine:
        starts = refine_crossings(t, phi, starts, max_harmonics=max_harmonics)
    periods = np.diff(starts)
    nc = periods.size
    T = float((starts[-1] - starts[0]) / nc)
    f = 1.0 / T
    pos = np.array(rec.positions_m)
    if relative_to is not None:
        pos = pos - pos[:, rec.index(relative_to), :][:, None, :]
    # normalised time of every sample inside [starts[0], starts[-1])
    cyc = np.searchsorted(starts, t, side="right") - 1
    inside = (cyc >= 0) & (cyc < nc)
    ci = cyc[inside]
    tau_s = (t[inside] - starts[ci]) / periods[ci]
    n_grid = int(round(rate_hz * T))
    grid = np.arange(n_grid) / n_grid
    win = int(min(window, nc))
    m = len(rec.labels)
    P = pos[inside]
    avg = np.empty((n_grid, m, 3))
    for j in range(m):
        for a in range(3):
            avg[:, j, a] = _circular_moving_average(tau_s, P[:, j, a], win, grid)
    phi_in = phi[inside]
    drv_avg = _circular_moving_average(tau_s, phi_in, win, grid)
    a, b, K = fourier_fit(tau_s, phi_in, max_harmonics=max_harmonics)
    driver = FourierSeries(f, a, b, 0.0)
    times = grid * T
    drv = driver(times)
    # driver phases
    fine = np.linspace(0, 1, 4001)[:-1]
    fv = driver(fine * T)
    tauB = float(fine[int(np.argmin(fv))])
    tauD = float(fine[int(np.argmax(fv))])
    up = np.flatnonzero((fv[:-1] < 0) & (fv[1:] >= 0))
    tauC = float(fine[up[0]] + fv[up[0]] / (fv[up[0]] - fv[up[0] + 1]) * (fine[1] - fine[0])) if up.size else 0.5
    # scatter: each pooled sample against the average at its τ
    dist = np.full(m, np.nan)
    if marker_distance_m:
        for j, s in enumerate(rec.labels):
            if s in marker_distance_m:
                dist[j] = float(marker_distance_m[s])
    res2 = np.full((tau_s.size, m), np.nan)
    for j in range(m):
        for ax in range(3):
            ref = np.interp(tau_s, grid, avg[:, j, ax], period=1.0)
            d = (P[:, j, ax] - ref) ** 2
            res2[:, j] = d if ax == 0 else res2[:, j] + d
    bins = np.minimum((tau_s * n_grid).astype(int), n_grid - 1)
    scatter = np.full((n_grid, m), np.nan)
    for j in range(m):
        ok = np.isfinite(res2[:, j])
        cnt = np.bincount(bins[ok], minlength=n_grid)
        s2 = np.bincount(bins[ok], weights=res2[ok, j], minlength=n_grid)
        with np.errstate(invalid="ignore", divide="ignore"):
            scatter[:, j] = np.sqrt(s2 / cnt)
    per_marker_ms = np.nanmean(res2, axis=0)
    use = np.isfinite(dist) & np.isfinite(per_marker_ms)
    if use.sum() >= 1:
        w = trapezoid_weights(dist[use])
        noise = math.sqrt(float(np.sum(w * per_marker_ms[use])))
    else:
        noise = math.sqrt(float(np.nanmean(per_marker_ms)))
    drv_res = phi_in - driver(tau_s * T)
    drv_scatter = float(np.sqrt(np.nanmean(drv_res ** 2)))
    ccm = None
    pairs = None
    if ccm_center_m is not None and ccm_length_m is not None and marker_distance_m:
        present = {k: v for k, v in marker_distance_m.items() if k in rec.labels}
        pairs = ccm_marker_pairs(present, ccm_center_m, ccm_length_m)
        ccm = ccm_angle(avg, rec.labels, *pairs)
    return CycleAverage(
        frequency_hz=f, period_s=T, periods_s=periods, starts_s=starts, tau=grid, times_s=times,
        labels=rec.labels, positions_m=avg, marker_distance_m=dist, driver=driver, driver_rad=drv,
        driver_rate_rad_s=driver.d1(times), driver_acc_rad_s2=driver.d2(times), driver_avg_rad=drv_avg,
        ccm_angle_rad=ccm, phase_tau={"A": 0.0, "B": tauB, "C": tauC, "D": tauD}, scatter_m=scatter,
        noise_floor_m=noise, mean_uncertainty_m=noise / math.sqrt(nc), driver_scatter_rad=drv_scatter,
        reference_length_m=float(reference_length_m), sample_rate_hz=n_grid / T, n_cycles=nc, ccm_pairs=pairs,
        driver_pair=tuple(driver_pair), pooled_tau=tau_s, window_used=win)


def cycle_average_for_rig(rec: Recording, rig, **kw) -> CycleAverage:
    """:func:`cycle_average` with driver pair, marker distances, CCM and reference length from a :class:`Rig`."""
    if rig.label_map:
        rec = rec.relabel(rig.label_map)
    ccm_c = ccm_l = None
    if rig.ccm is not None:
        ccm_c, ccm_l = rig.ccm.center_frac * rig.spar_length_m, rig.ccm.length_m
    kw.setdefault("window", 107)
    return cycle_average(rec, rig.driver_pair(), rig.markers, reference_length_m=rig.reference_length_m,
                         ccm_center_m=ccm_c, ccm_length_m=ccm_l, **kw)
