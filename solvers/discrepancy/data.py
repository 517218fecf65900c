"""Recorded samples organised by cycle and phase, with the noise floor (SPEC §7, §11 item 1).

A benchtop recording becomes :class:`CycleSamples`: every marker sample inside
a whole cycle (partial cycles at either end are dropped, so a recording may
start mid-cycle), its cycle index and its normalised time τ ∈ [0, 1) (cycles
split at the mid-upstroke crossings of the driver angle found as
:mod:`solvers.kinematics.cycles` does, smoothed by a quadratic in the cycle index), NaN for dropouts. The cycle mean is a
per-marker, per-axis periodic Fourier fit over all cycles; the noise floor is
the recording's own cycle-to-cycle scatter about that mean:

* ``sigma_m[m, a]``: RMS scatter of single samples (marker m, axis a) about the
  cycle mean, dof-corrected — the weight of each residual in χ²;
* ``noise_floor_m``: the eq. 3.34 RMSE (3-D distance, trapezoid along the
  spar) of single cycles against the mean — what a perfect model scores
  against raw samples; reported in % of the half span.

Held-out cycles: the odd-numbered whole cycles are held out, the even ones
are used for fitting (:meth:`CycleSamples.split`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from solvers.kinematics.cycles import (driver_angle, fourier_fit, mid_upstroke_crossings, trapezoid_weights,
                                       FourierSeries)
from solvers.kinematics.recording import Recording

__all__ = ["CycleSamples", "samples_from_recording", "fourier_design", "AXES"]

AXES = ("x", "y", "z")


def fourier_design(tau: np.ndarray, harmonics: int) -> np.ndarray:
    """Design matrix [1, cos 2πkτ, sin 2πkτ] (k = 1..H) for periodic least squares."""
    tau = np.asarray(tau, float)
    k = np.arange(1, harmonics + 1)
    arg = 2 * np.pi * np.multiply.outer(tau, k)
    return np.concatenate([np.ones((tau.size, 1)), np.cos(arg), np.sin(arg)], axis=1)


@dataclass(frozen=True, eq=False)
class CycleSamples:
    """Marker samples of whole cycles (SI, rig frame with the origin at the mean wing-root marker).

    tau: (n,) normalised time; cycle: (n,) whole-cycle index 0..n_cycles-1;
    y_m: (n, M, 3) positions (NaN = dropout); labels, distance_m: (M,) the spar
    markers compared with the model (the driver pair excluded); driver: the
    Fourier driver φD(t) [rad], t in s from phase A over the mean period;
    driver_cov: (2H+1, 2H+1) covariance of all its Fourier coefficients, ordered
    (c, a1..aH, b1..bH) as :func:`fourier_design` [rad²], from the driver-angle scatter —
    both from the training cycles only; driver_train_coef / driver_held_coef (2H+1,) and
    driver_held_cov: those coefficients measured on the training and on the held-out
    cycles; period_s, n_cycles;
    mean_m: (n, M, 3) the cycle mean at each sample's τ; sigma_m: (M, 3);
    noise_floor_m; reference_length_m (for %); phase_tau: τ of A, B, C, D;
    mean_harmonics, mean_coef (M, 3, 2H+1): the Fourier cycle mean.
    """

    tau: np.ndarray
    cycle: np.ndarray
    y_m: np.ndarray
    labels: tuple[str, ...]
    distance_m: np.ndarray
    driver: FourierSeries
    driver_cov: np.ndarray
    driver_train_coef: np.ndarray
    driver_held_coef: np.ndarray
    driver_held_cov: np.ndarray
    period_s: float
    n_cycles: int
    mean_m: np.ndarray
    sigma_m: np.ndarray
    noise_floor_m: float
    reference_length_m: float
    phase_tau: dict
    mean_harmonics: int
    mean_coef: np.ndarray

    @property
    def noise_floor_pct(self) -> float:
        return 100.0 * self.noise_floor_m / self.reference_length_m

    @property
    def valid(self) -> np.ndarray:
        return np.isfinite(self.y_m)

    def mean_at(self, tau: np.ndarray) -> np.ndarray:
        """The cycle mean (len(tau), M, 3) [m] at normalised times ``tau``."""
        X = fourier_design(np.asarray(tau, float) % 1.0, self.mean_harmonics)
        return np.einsum("np,map->nma", X, self.mean_coef)

    def split(self) -> tuple[np.ndarray, np.ndarray]:
        """Boolean sample masks (train, held_out): even cycles train, odd cycles are held out."""
        train = (self.cycle % 2) == 0
        return train, ~train

    def rmse_m(self, pred_m: np.ndarray, mask: np.ndarray | None = None, against_mean: bool = False) -> float:
        """Eq. 3.34 RMSE [m] of ``pred_m`` (n, M, 3) vs the samples (or the cycle mean).

        3-D distance per marker sample, mean over samples of each marker, trapezoid
        weights along the spar (``distance_m``)."""
        ref = self.mean_m if against_mean else self.y_m
        d2 = np.sum((pred_m - ref) ** 2, axis=-1)  # (n, M), NaN where any axis missing
        if mask is not None:
            d2 = d2[mask]
        per = np.nanmean(d2, axis=0)
        w = trapezoid_weights(self.distance_m)
        ok = np.isfinite(per)
        return math.sqrt(float(np.sum(w[ok] * per[ok]) / np.sum(w[ok])))

    def pct(self, metres: float) -> float:
        return 100.0 * metres / self.reference_length_m


def _phase_locked_starts(t: np.ndarray, phi: np.ndarray, raw: np.ndarray, channels: np.ndarray,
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


def samples_from_recording(rec: Recording, driver_pair: tuple[str, str], markers: dict[str, float], *,
                           reference_length_m: float, mean_harmonics: int = 25,
                           driver_harmonics: int | None = None) -> CycleSamples:
    """Organise ``rec`` into :class:`CycleSamples` (module docstring).

    ``markers``: label → distance along the spar [m]; the markers compared are
    those with distance > 0 other than the driver pair, present in ``rec``.
    """
    labels = [s for s, d in sorted(markers.items(), key=lambda kv: kv[1])
              if d > 0 and s not in driver_pair and s in rec.labels]
    if not labels:
        raise ValueError(f"recording: none of the rig's spar markers {sorted(markers)} (other than the driver "
                         f"pair {list(driver_pair)}) is in the recording, which has {list(rec.labels)}")
    t = rec.times_s
    phi = driver_angle(rec, driver_pair)
    raw_starts = mid_upstroke_crossings(t, phi)
    idx = [rec.index(s) for s in labels]
    chan = np.array(rec.positions_m[:, idx, 1:]).reshape(t.size, -1)
    starts = _phase_locked_starts(t, phi, raw_starts, chan)
    nc = starts.size - 1
    periods = np.diff(starts)
    T = float((starts[-1] - starts[0]) / nc)
    cyc = np.searchsorted(starts, t, side="right") - 1
    inside = (cyc >= 0) & (cyc < nc)
    ci = cyc[inside]
    tau = (t[inside] - starts[ci]) / periods[ci]
    root = rec.marker(driver_pair[0])
    origin = np.nanmean(root, axis=0)
    if not np.all(np.isfinite(origin)):
        raise ValueError(f"recording: wing-root marker {driver_pair[0]!r} has no valid sample")
    y = np.array(rec.positions_m[inside][:, idx, :]) - origin
    # driver: Fourier series of the driver angle (harmonics by BIC over all cycles unless given);
    # the model's driver comes from the training (even) cycles only, and the held-out (odd) cycles
    # give an independent measurement of its coefficients for the held-out check
    ph = phi[inside]
    a, b, H = fourier_fit(tau, ph, max_harmonics=30, harmonics=driver_harmonics)
    driver_all = FourierSeries(1.0 / T, a, b, 0.0)
    even = (ci % 2) == 0

    def part(sel):
        aa, bb, _ = fourier_fit(tau[sel], ph[sel], harmonics=H)
        ser = FourierSeries(1.0 / T, aa, bb, 0.0)
        ok = sel & np.isfinite(ph)
        res_ = ph[ok] - ser(tau[ok] * T)
        s_phi = float(np.sqrt(np.sum(res_ ** 2) / max(ok.sum() - (2 * H + 1), 1)))
        A = fourier_design(tau[ok], H)
        return ser, s_phi ** 2 * np.linalg.inv(A.T @ A)

    def coef(ser):
        return np.concatenate([[ser.a[0]], np.asarray(ser.a[1:H + 1], float), np.asarray(ser.b[1:H + 1], float)])

    driver, driver_cov = part(even)
    held_series, driver_held_cov = part(~even)
    driver_held_coef = coef(held_series)
    driver_train_coef = coef(driver)
    # cycle mean and scatter per marker/axis
    mean = np.full_like(y, np.nan)
    sigma = np.zeros((len(labels), 3))
    Hm = int(mean_harmonics)
    mean_coef = np.zeros((len(labels), 3, 2 * Hm + 1))
    for j in range(len(labels)):
        for ax in range(3):
            v = y[:, j, ax]
            okv = np.isfinite(v)
            if okv.sum() < 2 * Hm + 10:
                raise ValueError(f"recording: marker {labels[j]!r} has only {int(okv.sum())} valid samples "
                                 f"in whole cycles; at least {2 * Hm + 10} are needed")
            X = fourier_design(tau[okv], Hm)
            coef, *_ = np.linalg.lstsq(X, v[okv], rcond=None)
            mean[:, j, ax] = fourier_design(tau, Hm) @ coef
            mean_coef[j, ax] = coef
            r = v[okv] - X @ coef
            sigma[j, ax] = math.sqrt(float(np.sum(r ** 2) / (okv.sum() - X.shape[1])))
    # noise floor: eq. 3.34 RMSE of single samples vs the mean
    # dof-corrected like σ: the mean was fitted with 2H+1 coefficients per marker and axis
    r2 = np.sum((y - mean) ** 2, axis=-1)
    n_ok = np.sum(np.isfinite(r2), axis=0)
    d2 = np.nanmean(r2, axis=0) * n_ok / np.maximum(n_ok - (2 * Hm + 1), 1)
    dist = np.array([markers[s] for s in labels], float)
    w = trapezoid_weights(dist)
    noise = math.sqrt(float(np.sum(w * d2)))
    # phases from the driver: B = min, C = upward crossing of 0, D = max
    fine = np.linspace(0, 1, 4001)[:-1]
    fv = driver_all(fine * T)
    tb, td = float(fine[np.argmin(fv)]), float(fine[np.argmax(fv)])
    up = np.flatnonzero((fv[:-1] < 0) & (fv[1:] >= 0))
    tc = float(fine[up[0]]) if up.size else 0.5
    return CycleSamples(tau, ci.astype(int), y, tuple(labels), dist, driver, driver_cov, driver_train_coef,
                        driver_held_coef, driver_held_cov, T, nc, mean, sigma,
                        noise, float(reference_length_m), {"A": 0.0, "B": tb, "C": tc, "D": td}, Hm, mean_coef)
