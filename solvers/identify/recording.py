"""Recorded samples organised by cycle and phase, with the noise floor (SPEC §7, §11 item 1).

A benchtop recording becomes :class:`CycleSamples`: every marker sample inside
a whole cycle (partial cycles at either end are dropped, so a recording may
start mid-cycle), its cycle index and its normalised time τ ∈ [0, 1) (cycles
split at the mid-upstroke crossings of the driver angle, phase-locked to one frequency by
:func:`solvers.kinematics.cycles.phase_locked_starts`), NaN for dropouts. The cycle mean is a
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

from solvers.kinematics.cycles import (FourierSeries, driver_angle, fourier_design, fourier_fit,
                                       mid_upstroke_crossings, phase_locked_starts, trapezoid_weights)
from solvers.kinematics.recording import Recording

__all__ = ["CycleSamples", "samples_from_recording", "fourier_design", "AXES"]

AXES = ("x", "y", "z")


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
    mean_harmonics, mean_coef (M, 3, 2H+1): the Fourier cycle mean;
    origin_train_m / origin_held_m (3,) and their standard errors: the wing-root marker's mean on the
    training / held-out cycles relative to ``origin`` (the diagnosis fits the frame origin as a
    nuisance with that prior, issue 16).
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
    #: the wing-root marker's mean over the training (even) and held-out (odd) whole cycles, relative
    #: to the origin above [m] (3,), and their standard errors (its own scatter / √n) [m] (3,): the
    #: origin is one noisy marker's mean, so the frame's origin is a nuisance parameter with this prior
    origin_train_m: np.ndarray = None
    origin_train_se_m: np.ndarray = None
    origin_held_m: np.ndarray = None
    origin_held_se_m: np.ndarray = None
    #: the driver marker's distance from the wing-root marker along the spar [m] (the driver angle is the
    #: angle of that line): what a translation of the hub does to the measured driver (effects.pivot)
    driver_arm_m: float = 0.02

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
    starts = phase_locked_starts(t, phi, raw_starts, chan)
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
    # the origin is the mean of one noisy marker (σ/√n ≈ 0.02 mm per axis at 0.9 mm, 25 cycles): its
    # error is common to every marker and the other markers resolve it, so the diagnosis fits the
    # origin as a nuisance with the prior these means give (train / held-out cycles apart)
    wr = root[inside] - origin
    even_wr = (ci % 2) == 0

    def _wr_mean(sel):
        v = wr[sel]
        n = np.sum(np.isfinite(v), axis=0)
        if np.any(n < 2):
            raise ValueError(f"recording: wing-root marker {driver_pair[0]!r} has fewer than 2 valid samples in "
                             "the training or held-out cycles")
        return np.nanmean(v, axis=0), np.nanstd(v, axis=0, ddof=1) / np.sqrt(n)

    o_tr, o_tr_se = _wr_mean(even_wr)
    o_h, o_h_se = _wr_mean(~even_wr)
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
                        noise, float(reference_length_m), {"A": 0.0, "B": tb, "C": tc, "D": td}, Hm, mean_coef,
                        o_tr, np.maximum(o_tr_se, 1e-9), o_h, np.maximum(o_h_se, 1e-9),
                        float(markers.get(driver_pair[1], 0.02) - markers.get(driver_pair[0], 0.0)))


class CycleRecording:
    """The one recording type of identification: a benchtop ``Recording`` with its ``rig/1``
    :class:`~solvers.kinematics.rig.Rig` (labels mapped by the rig), seen two ways:

    * :attr:`samples` — :class:`CycleSamples`: every sample of the whole cycles with its τ, the
      Fourier cycle mean, the scatter σ and the held-out split (what the diagnosis fits);
    * :attr:`average` — the cycle-average view, :class:`~solvers.kinematics.cycles.CycleAverage`
      on the 800 Hz grid (§3.7.1's moving average; what calibration's eq. 3.34 compares).

    Both are computed on first use (from :mod:`solvers.kinematics.cycles`) and kept.
    """

    def __init__(self, recording: Recording, rig):
        if getattr(rig, "kind", None) != "benchtop":
            raise ValueError(f"rig kind = {getattr(rig, 'kind', None)!r}: identification works on benchtop "
                             "recordings (clamped body, spar only); free-flight analysis is in "
                             "solvers.kinematics.freeflight")
        self.rig = rig
        self.recording = recording.relabel(rig.label_map) if rig.label_map else recording
        self._samples: CycleSamples | None = None
        self._average = None

    @property
    def samples(self) -> CycleSamples:
        if self._samples is None:
            self._samples = samples_from_recording(self.recording, self.rig.driver_pair(), self.rig.markers,
                                                   reference_length_m=self.rig.reference_length_m)
        return self._samples

    @property
    def average(self):
        if self._average is None:
            from solvers.kinematics.cycles import cycle_average_for_rig

            rig = self.rig
            if rig.label_map:      # already relabelled here
                from dataclasses import replace as _replace
                rig = _replace(rig, label_map={})
            self._average = cycle_average_for_rig(self.recording, rig)
        return self._average
