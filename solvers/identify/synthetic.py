"""Synthetic recordings with known truth, for tests and examples (issue 7 item 5).

A steady flapping cycle (from the DSNM, or any function of normalised time τ)
is laid out as a benchtop recording the way a camera system would see it:

* cycle-to-cycle frequency jitter: cycle i lasts ``T_i = T (1 + jitter·ξ_i)``,
  ξ_i ~ N(0, 1), and inside it the steady cycle is replayed at τ = (t − t_i)/T_i
  (the time normalisation of §3.7.1 undoes exactly this);
* sampling at ``rate_hz`` (400 Hz, §3.6.3) from a random phase;
* marker noise: independent N(0, noise_m²) per axis (0.9 mm, §3.6.3);
* dropouts: each marker sample missing with probability ``dropout``, in short
  bursts (mean ``burst`` frames) as fast-moving small markers do.

The truth (start times, periods, driver) travels with the result so tests can
compare against it. :func:`write_recording_files` writes C3D and CSV.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from geometry.validate import check_positive, check_range
from solvers.kinematics.recording import Recording, write_c3d, write_long_csv, write_nexus_csv

__all__ = ["SyntheticRecording", "synthesize", "rigid_spar_cycle", "write_recording_files", "periodic_interpolator",
           "default_driver", "synthetic_benchtop"]


@dataclass(frozen=True, eq=False)
class SyntheticRecording:
    """A synthetic recording and its truth.

    ``starts_s`` are the true mid-upstroke instants (cycle boundaries, the
    instants where τ = 0), ``periods_s`` the true periods, ``frequency_hz`` the
    true mean frequency (cycles / total time), ``driver_of_tau`` the true
    driver φDr(τ) [rad] and ``clean`` the noise-free, dropout-free positions.
    """

    recording: Recording
    starts_s: np.ndarray
    periods_s: np.ndarray
    frequency_hz: float
    driver_of_tau: Callable[[np.ndarray], np.ndarray]
    cycle_of_tau: Callable[[np.ndarray], np.ndarray]
    clean_m: np.ndarray
    noise_m: float


def periodic_interpolator(tau_grid: np.ndarray, values: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """Periodic cubic-spline interpolation of samples on τ ∈ [0, 1) (last axis or first axis = τ)."""
    from scipy.interpolate import CubicSpline

    tau_grid = np.asarray(tau_grid, float)
    v = np.asarray(values, float)
    x = np.concatenate([tau_grid, [tau_grid[0] + 1.0]])
    vv = np.concatenate([v, v[:1]], axis=0)
    cs = CubicSpline(x, vv, axis=0, bc_type="periodic")
    return lambda tau: cs(np.asarray(tau, float) % 1.0)


def rigid_spar_cycle(marker_distance_m: dict[str, float], driver_of_tau: Callable[[np.ndarray], np.ndarray]
                     ) -> Callable[[np.ndarray], np.ndarray]:
    """Markers of a rigid straight spar along +y rotated about x by φDr(τ): (n, m, 3) [m]."""
    d = np.array(list(marker_distance_m.values()), float)

    def f(tau):
        phi = driver_of_tau(np.asarray(tau, float))
        out = np.zeros(np.shape(phi) + (d.size, 3))
        out[..., 1] = np.cos(phi)[..., None] * d
        out[..., 2] = np.sin(phi)[..., None] * d
        return out

    return f


def synthesize(cycle_of_tau: Callable[[np.ndarray], np.ndarray], labels: Sequence[str],
               driver_of_tau: Callable[[np.ndarray], np.ndarray], *, frequency_hz: float = 4.3,
               n_cycles: int = 10, rate_hz: float = 400.0, noise_m: float = 0.9e-3,
               dropout: float = 0.0, burst: float = 3.0, jitter: float = 0.0, seed: int = 0,
               source: str = "synthetic") -> SyntheticRecording:
    """Lay a steady cycle out as a recording (module docstring). Positions in m."""
    f0 = check_positive("frequency_hz", frequency_hz, "Hz")
    n_cycles = int(check_range("n_cycles", n_cycles, 1, 10000))
    rate = check_positive("rate_hz", rate_hz, "Hz")
    noise = check_positive("noise_m", noise_m, "m", allow_zero=True)
    dropout = check_range("dropout", dropout, 0.0, 0.5)
    jitter = check_range("jitter", jitter, 0.0, 0.2)
    rng = np.random.default_rng(seed)
    T0 = 1.0 / f0
    periods = T0 * (1.0 + jitter * rng.standard_normal(n_cycles))
    # start a little before a cycle boundary and end a little after, as a camera would
    lead = rng.uniform(0.05, 0.3) * T0
    starts = lead + np.concatenate([[0.0], np.cumsum(periods)])
    t_end = starts[-1] + rng.uniform(0.05, 0.3) * T0
    t = np.arange(0.0, t_end, 1.0 / rate)
    # τ of every sample (before the first start: the previous (nominal) cycle; after: the next)
    k = np.searchsorted(starts, t, side="right") - 1
    tau = np.empty_like(t)
    before = k < 0
    after = k >= n_cycles
    mid = ~before & ~after
    tau[mid] = (t[mid] - starts[k[mid]]) / periods[k[mid]]
    tau[before] = 1.0 + (t[before] - starts[0]) / T0
    tau[after] = (t[after] - starts[-1]) / T0
    clean = np.asarray(cycle_of_tau(tau), float)
    m = len(labels)
    if clean.shape != (t.size, m, 3):
        raise ValueError(f"cycle_of_tau returned shape {clean.shape}; expected {(t.size, m, 3)}")
    noisy = clean + noise * rng.standard_normal(clean.shape)
    if dropout > 0:
        p_start = dropout / max(burst, 1.0)
        for j in range(m):
            s = rng.random(t.size) < p_start
            lengths = rng.geometric(1.0 / max(burst, 1.0), size=t.size)
            miss = np.zeros(t.size, bool)
            for i in np.flatnonzero(s):
                miss[i:i + lengths[i]] = True
            noisy[miss, j, :] = np.nan
    rec = Recording(t, tuple(labels), noisy, source=source)
    return SyntheticRecording(rec, starts, periods, n_cycles / (starts[-1] - starts[0]), driver_of_tau,
                              cycle_of_tau, clean, noise)


def write_recording_files(rec: Recording, stem: str | Path, forms: Sequence[str] = ("c3d", "csv")) -> list[Path]:
    """Write ``stem.c3d`` (mm), ``stem.csv`` (long form) and/or ``stem.nexus.csv``."""
    stem = Path(stem)
    out = []
    for form in forms:
        if form == "c3d":
            out.append(write_c3d(rec, stem.with_suffix(".c3d")))
        elif form == "csv":
            out.append(write_long_csv(rec, stem.with_suffix(".csv")))
        elif form == "nexus":
            out.append(write_nexus_csv(rec, stem.parent / (stem.name + ".nexus.csv")))
        else:
            raise ValueError(f"forms contains {form!r}; choose from ['c3d', 'csv', 'nexus']")
    return out


def default_driver(frequency_hz: float = 4.3, amplitude_deg: float = 28.0, center_deg: float = -10.0,
                   second_harmonic_deg: float = 2.0):
    """A driver φDr(t) [rad] as a :class:`FourierSeries` with phase A (φ = 0, decreasing) at t = 0.

    ``center − amplitude·sin(ωt + ϕ0)`` (the DSNM default sinusoid, SPEC §6) plus a small second
    harmonic (a real crank-rocker is not a pure sinusoid; §3.7.1 "a sinusoidal input ... was unable to
    replicate the rich response"), re-phased so that t = 0 is the mid-upstroke crossing.
    """
    from scipy.optimize import brentq
    from solvers.kinematics.cycles import FourierSeries, fourier_fit

    c0, A, A2 = (math.radians(x) for x in (center_deg, amplitude_deg, second_harmonic_deg))
    if abs(c0) >= A:
        raise ValueError(f"center_deg = {center_deg:g} must be smaller in magnitude than amplitude_deg = {amplitude_deg:g}")
    g = lambda s: c0 - A * np.sin(2 * np.pi * s) + A2 * np.sin(4 * np.pi * s)  # noqa: E731
    ss = np.linspace(0, 1, 20001)
    gv = g(ss)
    i = np.flatnonzero((gv[:-1] >= 0) & (gv[1:] < 0))[0]
    s0 = brentq(g, ss[i], ss[i + 1])
    tau = np.arange(512) / 512
    a, b, _ = fourier_fit(tau, g(tau + s0), harmonics=2)
    return FourierSeries(float(frequency_hz), a, b)


def synthetic_benchtop(layout, params: dict | None = None, *, driver=None, n_cycles: int = 10,
                       rate_hz: float = 400.0, noise_m: float = 0.9e-3, dropout: float = 0.01,
                       jitter: float = 0.005, seed: int = 0, spar_flex: bool = True, extra_terms=(),
                       samples_per_cycle: int = 400, **simulate_kw) -> SyntheticRecording:
    """A benchtop recording from the DSNM with known parameters (and optional extra physics terms).

    ``layout``: a benchtop :class:`geometry.wing.WingLayout` (its markers are the recorded
    markers); ``params``: the true DSNM parameters (names of ``solvers.dsnm.PARAMETER_NAMES``);
    ``driver``: a :class:`FourierSeries` (default :func:`default_driver` at the layout's
    frequency); ``extra_terms``: load terms (or factories) added to the DSNM — physics the
    calibrated model may not have. Other arguments as :func:`synthesize`. The DSNM runs with
    :data:`~solvers.identify.dsnm_model.POLISH_SIM` up to 40 cycles (a real rig is in its
    steady state; ``simulate_kw`` override).
    """
    from .dsnm_model import POLISH_SIM, simulate_cycle

    simulate_kw = {**POLISH_SIM, "max_cycles": 40, **simulate_kw}

    drv = driver if driver is not None else default_driver(layout.driver.frequency_hz)
    grid = np.arange(samples_per_cycle) / samples_per_cycle
    labels, pos, info = simulate_cycle(layout, drv, grid, params=params, spar_flex=spar_flex,
                                       extra_terms=extra_terms, **simulate_kw)
    cyc = periodic_interpolator(grid, pos)
    T = 1.0 / drv.frequency_hz
    return synthesize(cyc, labels, lambda tau: drv(np.asarray(tau, float) * T), frequency_hz=drv.frequency_hz,
                      n_cycles=n_cycles, rate_hz=rate_hz, noise_m=noise_m, dropout=dropout, jitter=jitter,
                      seed=seed, source=f"synthetic DSNM {getattr(layout, 'name', '')} {dict(params or {})}")
